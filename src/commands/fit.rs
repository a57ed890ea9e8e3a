//! `fit`, `dma`, `simulate` and `simulate-dma`: the model-vs-measurement loop
//! (see [`crate::fit`] and [`crate::simulate`]).

use crate::config::Config;
use crate::error::{Error, Result};
use crate::export::write_json;
use crate::fit::dma::{run_dma, DmaOutcome, DmaSettings};
use crate::fit::measurements::{read_dma_series, read_measurements};
use crate::fit::report::{run_fit, FitOutcome};
use crate::simulate::{self, write_text, SimulateOptions};
use std::path::PathBuf;

/// Options of `fit`.
#[derive(Debug, Clone)]
pub struct FitOptions {
    /// The declared config.
    pub config: PathBuf,
    /// The measurement CSV.
    pub measurements: PathBuf,
    /// Where the fitted config goes.
    pub output: Option<PathBuf>,
    /// Where the JSON report goes.
    pub report: Option<PathBuf>,
}

/// Runs `fit`: reads, fits, writes the fitted config and the report.
pub fn fit(opts: &FitOptions) -> Result<FitOutcome> {
    let src = std::fs::read_to_string(&opts.config)
        .map_err(|e| Error::io("cannot read config", &opts.config, e))?;
    let config = Config::from_str_with_sets(&src, &opts.config.display().to_string(), &[])?;
    let meas = read_measurements(&opts.measurements, config.cable_count())?;
    let outcome = run_fit(&config, &src, &meas)?;
    if let Some(p) = &opts.output {
        write_text(p, &outcome.fitted_toml)?;
    }
    if let Some(p) = &opts.report {
        write_json(p, &outcome.report)?;
    }
    Ok(outcome)
}

/// Options of `dma`.
#[derive(Debug, Clone)]
pub struct DmaOptions {
    /// The series CSV.
    pub series: PathBuf,
    /// Test settings.
    pub settings: DmaSettings,
    /// Where the JSON report goes.
    pub report: Option<PathBuf>,
}

/// Runs `dma`.
pub fn dma(opts: &DmaOptions) -> Result<DmaOutcome> {
    let series = read_dma_series(&opts.series)?;
    let outcome = run_dma(&series, &opts.settings)?;
    if let Some(p) = &opts.report {
        write_json(p, &outcome.report)?;
    }
    Ok(outcome)
}

/// Runs `simulate`: writes measurements of the truth config.
pub fn simulate(
    truth: &std::path::Path,
    opts: &SimulateOptions,
    output: &std::path::Path,
) -> Result<usize> {
    let (config, effects) = simulate::load_truth(truth)?;
    let csv = simulate::simulate(&config, &effects, opts)?;
    write_text(output, &csv)?;
    Ok(opts.poses)
}

/// Runs `simulate-dma`.
pub fn simulate_dma(
    truth: &std::path::Path,
    seed: u64,
    noise_force: f64,
    noise_elongation: f64,
    output: &std::path::Path,
) -> Result<()> {
    let src = std::fs::read_to_string(truth).map_err(|e| Error::io("cannot read", truth, e))?;
    let t: simulate::DmaTruth = toml::from_str(&src)
        .map_err(|e| Error::Usage(format!("{}: {}", truth.display(), e.message().trim())))?;
    let csv = simulate::simulate_dma(&t, seed, noise_force, noise_elongation)?;
    write_text(output, &csv)
}
