//! The subcommands' logic, free of argument parsing: the binary turns its arguments
//! into these option structs and reports what they return.

mod analyze;
mod fit;
mod import;
mod merge;
mod plot;
mod pose;
mod sweep;
mod trajectory;

pub use analyze::{
    analyze, run_hash, thread_pool, AnalyzeOptions, AnalyzeOutcome, Extent, MAX_THREADS,
};
pub use fit::{dma, fit, simulate, simulate_dma, DmaOptions, FitOptions};
pub use import::{import_caspr, ImportCasprOptions, ImportOutcome};
pub use merge::{merge, MergeOptions};
pub use plot::{
    export, plot, plot_boxes, standard_set, standard_set_paths, BoxPlotOptions, ExportOptions,
    PlotOptions, StandardSet,
};
pub use pose::{pose, PoseOptions};
pub use sweep::{sweep, SweepOptions, SWEEP_HEADER};
pub use trajectory::{trajectory, TrajectoryOptions, TrajectoryOutcome};

use crate::config::Config;
use crate::error::{Error, Result};
use std::path::PathBuf;

pub use crate::config::read_config;

/// How a command gets its config: the file, overrides of its keys, the
/// tension-distribution method and one acceleration in place of its load cases.
#[derive(Debug, Clone, Default)]
pub struct ConfigSource {
    /// The TOML file.
    pub path: PathBuf,
    /// `KEY=VALUE` overrides (dotted key, TOML value), applied in order.
    pub sets: Vec<String>,
    /// The tension-distribution method, in place of the file's (after the overrides).
    pub solver: Option<crate::distribution::SolverMethod>,
    /// Replaces the load cases with one acceleration (m/s^2).
    pub accel: Option<[f64; 3]>,
    /// Makes a DMA table that disagrees with itself an error, not a warning.
    pub strict: bool,
}

impl ConfigSource {
    /// Loads and validates the config (at most [`MAX_CONFIG_BYTES`](crate::export::MAX_CONFIG_BYTES) of it), with the
    /// load case of `accel` in place of the file's.
    pub fn load(&self) -> Result<Config> {
        let src = read_config(&self.path)?;
        let config = Config::from_str_with_choices(
            &src,
            &self.path.display().to_string(),
            &self.sets,
            self.solver,
            self.accel,
        )?;
        if self.strict && !config.dma_issues.is_empty() {
            return Err(Error::Config(crate::error::ConfigError {
                file: self.path.display().to_string(),
                issues: config.dma_issues.clone(),
            }));
        }
        Ok(config)
    }
}
