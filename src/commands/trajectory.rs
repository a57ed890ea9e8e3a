//! `cdpr-wfw trajectory`: inverse dynamics along a path ([`crate::trajectory`]): one
//! CSV row per sample and a summary.

use super::ConfigSource;
use crate::error::Result;
use crate::export::{check_distinct, write_json, Output, RunPath};
use crate::plot::trajectory::{write_trajectory_plot, TrajectoryPlotSpec};
use crate::trajectory::{self, input, Settings, TrajectorySummary};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options of `trajectory`.
#[derive(Debug, Clone)]
pub struct TrajectoryOptions {
    /// Where the config comes from.
    pub source: ConfigSource,
    /// The path CSV.
    pub path: PathBuf,
    /// The output CSV (`-` for standard output).
    pub output: PathBuf,
    /// Also write the summary as JSON here.
    pub summary: Option<PathBuf>,
    /// Also draw the tensions and cable speeds over time here (PNG or SVG).
    pub plot: Option<PathBuf>,
    /// What is computed.
    pub settings: Settings,
}

/// What a run returns to the caller.
#[derive(Debug, Clone)]
pub struct TrajectoryOutcome {
    /// The summary.
    pub summary: TrajectorySummary,
    /// Things worth saying that are not errors.
    pub warnings: Vec<String>,
}

/// Runs `trajectory`.
pub fn trajectory(opts: &TrajectoryOptions) -> Result<TrajectoryOutcome> {
    let mut paths = vec![
        RunPath::input("CONFIG", &opts.source.path),
        RunPath::input("PATH", &opts.path),
        RunPath::output("output", &opts.output),
    ];
    if let Some(p) = &opts.summary {
        paths.push(RunPath::output("summary", p));
    }
    if let Some(p) = &opts.plot {
        crate::plot::trajectory::plot_format(p)?;
        paths.push(RunPath::output("plot", p));
    }
    check_distinct(&paths)?;
    let config = opts.source.load()?;
    let mut warnings = config.warnings.clone();
    if config.orientation_set.is_some() {
        warnings.push(
            "the config's [orientation_set] is not used: every sample has its own orientation"
                .into(),
        );
    }
    if config.load_cases.iter().any(|c| {
        c.acceleration != nalgebra::Vector3::zeros()
            || c.angular_acceleration != nalgebra::Vector3::zeros()
            || c.angular_velocity != nalgebra::Vector3::zeros()
    }) {
        warnings.push("the config's load-case accelerations are not used: every sample's motion gives its own (the load cases' external wrench is applied)".into());
    }
    let raw = input::read_path(&opts.path)?;
    let samples = trajectory::complete(&raw, config.orientation_rpy)?;
    let run = trajectory::run(&config, &samples, &opts.settings)?;
    let n = config.cable_count();
    let margin = opts.settings.margin;
    let between = run.segments.is_some();
    let mut out = Output::create(&opts.output)?;
    let name = out.name();
    let werr = |e| crate::error::Error::io("cannot write output", Path::new(&name), e);
    out.write_all(trajectory::header(n, margin, between).as_bytes())
        .map_err(werr)?;
    for (k, r) in run.records.iter().enumerate() {
        let seg = run.segments.as_ref().and_then(|s| s.get(k));
        out.write_all(trajectory::row(r, n, margin, between, seg).as_bytes())
            .map_err(werr)?;
    }
    out.commit()?;
    if let Some(p) = &opts.summary {
        write_json(p, &run.summary)?;
    }
    if let Some(p) = &opts.plot {
        let spec = TrajectoryPlotSpec {
            title: format!(
                "{}: {} distribution",
                opts.path
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                run.summary.distribution
            ),
            limits: (config.limits.min, config.limits.max),
            size: crate::plot::DEFAULT_SIZE,
        };
        write_trajectory_plot(&run.records, run.segments.as_deref(), &spec, p)?;
    }
    Ok(TrajectoryOutcome {
        summary: run.summary,
        warnings,
    })
}
