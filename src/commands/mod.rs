//! The subcommands' logic, free of argument parsing: the binary turns its arguments
//! into these option structs and reports what they return.

mod analyze;
mod fit;
mod merge;
mod plot;
mod pose;
mod sweep;

pub use analyze::{analyze, run_hash, AnalyzeOptions, AnalyzeOutcome, MAX_THREADS};
pub use fit::{dma, fit, simulate, simulate_dma, DmaOptions, FitOptions};
pub use merge::{merge, MergeOptions};
pub use plot::{
    export, plot, standard_set, standard_set_paths, ExportOptions, PlotOptions, StandardSet,
};
pub use pose::{pose, PoseOptions};
pub use sweep::{sweep, SweepOptions, SWEEP_HEADER};

use crate::config::Config;
use crate::error::{Error, Result};
use std::path::PathBuf;

pub use crate::config::read_config;

/// How a command gets its config: the file, `--set` overrides, and `--accel`.
#[derive(Debug, Clone, Default)]
pub struct ConfigSource {
    /// The TOML file.
    pub path: PathBuf,
    /// `KEY=VALUE` overrides, applied in order.
    pub sets: Vec<String>,
    /// Replaces the load cases with one acceleration (m/s^2).
    pub accel: Option<[f64; 3]>,
    /// Makes a DMA table that disagrees with itself an error, not a warning.
    pub strict: bool,
}

impl ConfigSource {
    /// Loads and validates the config (at most [`MAX_CONFIG_BYTES`](crate::export::MAX_CONFIG_BYTES) of it), with the
    /// load case of `--accel` in place of the file's.
    pub fn load(&self) -> Result<Config> {
        let src = read_config(&self.path)?;
        let config = Config::from_str_with_overrides(
            &src,
            &self.path.display().to_string(),
            &self.sets,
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

/// Parses `X,Y,Z` (three finite numbers) for `--at` and `--accel`.
pub fn parse_triple(s: &str) -> std::result::Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected three comma-separated numbers X,Y,Z, got \"{s}\""
        ));
    }
    let mut v = [0.0; 3];
    for (k, p) in parts.iter().enumerate() {
        v[k] = p
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && x.abs() <= crate::config::MAX_MAGNITUDE)
            .ok_or_else(|| {
                format!(
                    "\"{p}\" is not a finite number of magnitude at most {:e} (in \"{s}\")",
                    crate::config::MAX_MAGNITUDE
                )
            })?;
    }
    Ok(v)
}
