//! `cdpr-wfw sweep`: one summary row per acceleration magnitude along a direction: how
//! the workspace shrinks and the tensions grow with acceleration.

use super::analyze::thread_pool;
use super::ConfigSource;
use crate::config::{acceleration_case, MAX_MAGNITUDE};
use crate::error::{Error, Result};
use crate::export::csv::{push_number, push_text};
use crate::export::{check_distinct, Output, RunPath};
use crate::workspace::{run_grid, Analysis};
use nalgebra::Vector3;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options of `sweep`.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Where the config comes from (its load cases are replaced).
    pub source: ConfigSource,
    /// The acceleration direction (normalised here).
    pub direction: [f64; 3],
    /// The magnitudes (m/s^2).
    pub magnitudes: Vec<f64>,
    /// The summary CSV (`-` for standard output).
    pub output: PathBuf,
    /// Worker threads.
    pub threads: Option<usize>,
}

/// The sweep CSV's header.
pub const SWEEP_HEADER: &str = "magnitude,ax,ay,az,points,feasible,feasible_fraction,infeasible,infeasible_tension_max,infeasible_tension_min,invalid_pose,solver_error,max_tension,max_x,max_y,max_z,max_cable,mean_max_tension";

/// Runs the sweep; returns the number of rows.
pub fn sweep(opts: &SweepOptions) -> Result<usize> {
    check_distinct(&[
        RunPath::input("CONFIG", &opts.source.path),
        RunPath::output("output", &opts.output),
    ])?;
    let d = Vector3::from(opts.direction);
    if !(d.norm().is_finite() && d.norm() > 0.0) {
        return Err(Error::option(
            "accel-along",
            format!("{:?}", opts.direction),
            "the direction must be non-zero",
        ));
    }
    let d = d.normalize();
    if opts.magnitudes.is_empty() || opts.magnitudes.iter().any(|m| !m.is_finite()) {
        return Err(Error::option(
            "magnitudes",
            "",
            "give one or more finite numbers, e.g. 0,10,20,50,100",
        ));
    }
    // NB: the rule every config number obeys, so that the wrench stays finite.
    if let Some(m) = opts.magnitudes.iter().find(|m| m.abs() > MAX_MAGNITUDE) {
        return Err(Error::option(
            "magnitudes",
            "",
            format!("{m:e} m/s^2 is more than {MAX_MAGNITUDE:e} in magnitude, the limit of every number in a config"),
        ));
    }
    let base = opts.source.load()?;
    let grid = super::analyze::required_grid(&base, &opts.source.path, "sweep")?;
    let pool = thread_pool(opts.threads)?;
    let mut out = Output::create(&opts.output)?;
    let name = out.name();
    let werr = |e| Error::io("cannot write output", Path::new(&name), e);
    writeln!(out, "{SWEEP_HEADER}").map_err(werr)?;
    let mut line = String::new();
    for &m in &opts.magnitudes {
        let analysis = Analysis::new(&base).with_load_cases(vec![acceleration_case(m * d)]);
        let s = pool.install(|| run_grid(&analysis, &grid, 0..grid.len(), |_| Ok(())))?;
        line.clear();
        let a = m * d;
        for v in [m, a.x, a.y, a.z] {
            push_number(&mut line, v);
            line.push(',');
        }
        line += &format!(
            "{},{},{},{},{},{},{},{},",
            s.points,
            s.feasible,
            s.feasible_fraction,
            s.infeasible,
            s.infeasible_tension_max,
            s.infeasible_tension_min,
            s.invalid_pose,
            s.solver_error
        );
        match &s.max_tension {
            Some(mt) => {
                push_number(&mut line, mt.value);
                for v in mt.position {
                    line.push(',');
                    push_number(&mut line, v);
                }
                line.push(',');
                push_text(&mut line, &mt.cable);
            }
            None => line.push_str(",,,,"),
        }
        line.push(',');
        if let Some(mean) = s.mean_max_tension {
            push_number(&mut line, mean);
        }
        writeln!(out, "{line}").map_err(werr)?;
    }
    out.commit()?;
    Ok(opts.magnitudes.len())
}
