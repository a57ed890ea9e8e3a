//! `fit`, `dma`, `simulate` and `simulate-dma`: the model-vs-measurement loop
//! (see [`crate::fit`] and [`crate::simulate`]).

use super::read_config;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::export::{
    check_distinct, commit_all, write_json_into, Output, RunPath, MAX_CONFIG_BYTES,
};
use crate::fit::dma::{run_dma, DmaOutcome, DmaSettings};
use crate::fit::measurements::{read_dma_series, read_measurements};
use crate::fit::report::{run_fit, FitOutcome};
use crate::simulate::{self, SimulateOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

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
    let mut paths = vec![
        RunPath::input("CONFIG", &opts.config),
        RunPath::input("MEASUREMENTS", &opts.measurements),
    ];
    if let Some(p) = &opts.output {
        paths.push(RunPath::output("output", p));
    }
    if let Some(p) = &opts.report {
        paths.push(RunPath::output("report", p));
    }
    check_distinct(&paths)?;
    // NB: both outputs are opened before the fit, so an unwritable one fails it early.
    let mut out = opts.output.as_deref().map(Output::create).transpose()?;
    let mut report = opts.report.as_deref().map(Output::create).transpose()?;
    let src = read_config(&opts.config)?;
    let config = Config::from_str_with_sets(&src, &opts.config.display().to_string(), &[])?;
    let meas = read_measurements(&opts.measurements, config.cable_count())?;
    let outcome = run_fit(&config, &src, &meas)?;
    if let (Some(p), Some(o)) = (&opts.output, out.as_mut()) {
        write_text_into(o, p, &outcome.fitted_toml)?;
    }
    if let (Some(p), Some(r)) = (&opts.report, report.as_mut()) {
        write_json_into(r, p, &outcome.report)?;
    }
    commit_all(out.into_iter().chain(report).collect())?;
    Ok(outcome)
}

fn write_text_into(out: &mut Output, path: &Path, text: &str) -> Result<()> {
    out.write_all(text.as_bytes())
        .map_err(|e| Error::io("cannot write", path, e))
}

/// Writes `text` to `path`, opened before the work (`out`) and committed now.
fn commit_text(mut out: Output, path: &Path, text: &str) -> Result<()> {
    write_text_into(&mut out, path, text)?;
    out.commit()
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
    let mut paths = vec![RunPath::input("SERIES", &opts.series)];
    if let Some(p) = &opts.report {
        paths.push(RunPath::output("report", p));
    }
    check_distinct(&paths)?;
    let mut report = opts.report.as_deref().map(Output::create).transpose()?;
    let series = read_dma_series(&opts.series)?;
    let outcome = run_dma(&series, &opts.settings)?;
    if let (Some(p), Some(r)) = (&opts.report, report.as_mut()) {
        write_json_into(r, p, &outcome.report)?;
    }
    commit_all(report.into_iter().collect())?;
    Ok(outcome)
}

/// Runs `simulate`: writes measurements of the truth config.
pub fn simulate(
    truth: &std::path::Path,
    opts: &SimulateOptions,
    output: &std::path::Path,
) -> Result<usize> {
    check_distinct(&[
        RunPath::input("TRUTH", truth),
        RunPath::output("output", output),
    ])?;
    let out = Output::create(output)?;
    let src = read_config(truth)?;
    let (config, effects) = simulate::truth_from_str(&src, &truth.display().to_string())?;
    let csv = simulate::simulate(&config, &effects, opts)?;
    commit_text(out, output, &csv)?;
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
    check_distinct(&[
        RunPath::input("TRUTH", truth),
        RunPath::output("output", output),
    ])?;
    let out = Output::create(output)?;
    let src = crate::export::read_limited(truth, MAX_CONFIG_BYTES, "truth file")?;
    let t: simulate::DmaTruth = toml::from_str(&src).map_err(|e| {
        Error::Config(crate::error::ConfigError {
            file: truth.display().to_string(),
            issues: vec![crate::error::ConfigIssue::new("", None, e.message().trim())],
        })
    })?;
    let csv =
        simulate::simulate_dma(&t, seed, noise_force, noise_elongation).map_err(|e| match e {
            Error::Config(mut c) => {
                c.file = truth.display().to_string();
                Error::Config(c)
            }
            other => other,
        })?;
    commit_text(out, output, &csv)
}
