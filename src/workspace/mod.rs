//! The wrench-feasible workspace over a grid (MODEL.md sections 4 and 8): a point is in
//! the WFW iff every load case of the required wrench set can be balanced by tensions
//! within the limits there. Points are evaluated in parallel and handed on in grid
//! order (x fastest, then y, then z), chunk by chunk, so memory does not grow with the
//! grid and output does not depend on the thread count.

mod grid;

pub use grid::{Grid, COORDINATE_RESOLUTION, MAX_GRID_POINTS};

use crate::config::Config;
use crate::distribution::{Outcome, Recovery, Solve, TensionDistributor};
use crate::error::{Error, Result};
use crate::kinematics::{structure_matrix, CableGeometry, Pose};
use crate::wrench::required_wrench;
use nalgebra::{DMatrix, Vector3, Vector6};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::time::Instant;

/// The overall status of a grid point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PointStatus {
    /// Every load case is balanced by tensions within the limits.
    Feasible,
    /// Some load case cannot be balanced within the limits (proved).
    Infeasible,
    /// The pose itself is invalid for some cable (MODEL.md 2).
    InvalidPose,
    /// No verdict could be established for some case, and none was proved infeasible.
    SolverError,
}

impl PointStatus {
    /// The name used in output.
    pub fn name(self) -> &'static str {
        match self {
            PointStatus::Feasible => "feasible",
            PointStatus::Infeasible => "infeasible",
            PointStatus::InvalidPose => "invalid_pose",
            PointStatus::SolverError => "solver_error",
        }
    }
}

/// Why an infeasible point is infeasible.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum InfeasibleCause {
    /// Tensions `>= t_min` exist that balance the wrench, but some must pass `t_max`.
    TensionMax,
    /// No tensions in `[t_min, 1000 t_max]` balance the wrench: the cable directions
    /// cannot hold the platform there at all.
    TensionMin,
}

impl InfeasibleCause {
    /// The name used in output.
    pub fn name(self) -> &'static str {
        match self {
            InfeasibleCause::TensionMax => "tension_max",
            InfeasibleCause::TensionMin => "tension_min",
        }
    }
}

/// The result at one grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRecord {
    /// Platform centre (m).
    pub position: [f64; 3],
    /// Overall status.
    pub status: PointStatus,
    /// Largest tension over all cables and load cases (N); feasible points only.
    pub max_tension: f64,
    /// Smallest tension over all cables and load cases (N); feasible points only.
    pub min_tension: f64,
    /// Index of the load case giving `max_tension`.
    pub worst_case: usize,
    /// Index of the cable carrying `max_tension`.
    pub worst_cable: usize,
    /// The worst case's tensions (N); empty unless feasible.
    pub tensions: Vec<f64>,
    /// Index of the load case that made the point infeasible or failed.
    pub failed_case: Option<usize>,
    /// Why an infeasible point is infeasible, when that could be established.
    pub cause: Option<InfeasibleCause>,
    /// Reason for `invalid_pose` or `solver_error`.
    pub detail: String,
    /// Solves settled by a recovery step, per step.
    pub recoveries: [u32; 2],
}

/// Load cases with their required wrenches: constant over the grid because the
/// orientation is fixed.
pub struct Analysis<'a> {
    /// The validated config.
    pub config: &'a Config,
    /// `w_req` per load case (MODEL.md 4).
    pub wrenches: Vec<Vector6<f64>>,
}

impl<'a> Analysis<'a> {
    /// Prepares the analysis of `config`.
    pub fn new(config: &'a Config) -> Self {
        let wrenches = config
            .load_cases
            .iter()
            .map(|c| required_wrench(&config.platform, &config.orientation, &config.gravity, c))
            .collect();
        Analysis { config, wrenches }
    }

    /// A per-thread evaluator with its own buffers and solver.
    pub fn evaluator(&self) -> PointEvaluator<'_> {
        let n = self.config.cable_count();
        PointEvaluator {
            analysis: self,
            w_mat: DMatrix::zeros(6, n),
            geometry: Vec::with_capacity(n),
            distributor: TensionDistributor::new(n, self.config.limits, self.config.solver.clone()),
            t: vec![0.0; n],
            spare: vec![0.0; n],
        }
    }
}

/// One load case solved at one pose (for `pose` output).
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The solve's verdict and recovery.
    pub solve: Solve,
    /// Tensions (N) when feasible.
    pub tensions: Option<Vec<f64>>,
    /// Why it is infeasible, when infeasible and established.
    pub cause: Option<InfeasibleCause>,
}

/// Evaluates grid points; holds the buffers one thread needs.
pub struct PointEvaluator<'a> {
    analysis: &'a Analysis<'a>,
    w_mat: DMatrix<f64>,
    geometry: Vec<CableGeometry>,
    distributor: TensionDistributor,
    t: Vec<f64>,
    spare: Vec<f64>,
}

impl PointEvaluator<'_> {
    /// Kinematics and structure matrix at `position`; `Err` names the first cable whose
    /// pose is invalid.
    pub fn kinematics(&mut self, position: [f64; 3]) -> std::result::Result<(), String> {
        let config = self.analysis.config;
        let pose = Pose {
            position: Vector3::from(position),
            rotation: config.orientation,
        };
        structure_matrix(&config.routes, &pose, &mut self.w_mat, &mut self.geometry)
            .map_err(|(i, why)| format!("cable {}: {why}", config.routes[i].name))
    }

    /// The cable geometry of the last successful [`Self::kinematics`] call.
    pub fn geometry(&self) -> &[CableGeometry] {
        &self.geometry
    }

    /// The structure matrix of the last successful [`Self::kinematics`] call.
    pub fn structure_matrix(&self) -> &DMatrix<f64> {
        &self.w_mat
    }

    fn cause(&mut self, case: usize) -> Option<InfeasibleCause> {
        let w = &self.analysis.wrenches[case];
        match self
            .distributor
            .solve_without_upper_limit(&self.w_mat, w, &mut self.spare)
            .outcome
        {
            Outcome::Feasible => Some(InfeasibleCause::TensionMax),
            Outcome::Infeasible => Some(InfeasibleCause::TensionMin),
            Outcome::SolverError(_) => None,
        }
    }

    /// Solves every load case at the pose of the last [`Self::kinematics`] call.
    pub fn solve_cases(&mut self) -> Vec<CaseResult> {
        (0..self.analysis.wrenches.len())
            .map(|c| {
                let solve =
                    self.distributor
                        .solve(&self.w_mat, &self.analysis.wrenches[c], &mut self.t);
                let tensions = (solve.outcome == Outcome::Feasible).then(|| self.t.clone());
                let cause = if solve.outcome == Outcome::Infeasible {
                    self.cause(c)
                } else {
                    None
                };
                CaseResult {
                    solve,
                    tensions,
                    cause,
                }
            })
            .collect()
    }

    /// Evaluates one grid point over the whole required wrench set. Stops at the first
    /// infeasible case: it settles the point.
    pub fn evaluate(&mut self, position: [f64; 3]) -> PointRecord {
        let mut rec = PointRecord {
            position,
            status: PointStatus::Feasible,
            max_tension: f64::NEG_INFINITY,
            min_tension: f64::INFINITY,
            worst_case: 0,
            worst_cable: 0,
            tensions: Vec::new(),
            failed_case: None,
            cause: None,
            detail: String::new(),
            recoveries: [0; 2],
        };
        if let Err(why) = self.kinematics(position) {
            rec.status = PointStatus::InvalidPose;
            rec.detail = why;
            return rec;
        }
        let mut best: Option<Vec<f64>> = None;
        let mut error: Option<(usize, String)> = None;
        for c in 0..self.analysis.wrenches.len() {
            let solve =
                self.distributor
                    .solve(&self.w_mat, &self.analysis.wrenches[c], &mut self.t);
            if let Some(r) = solve.recovered_by {
                rec.recoveries[match r {
                    Recovery::ReducedRows => 0,
                    Recovery::AltSettings => 1,
                }] += 1;
            }
            match solve.outcome {
                Outcome::Feasible => {
                    let (imax, &tmax) =
                        self.t
                            .iter()
                            .enumerate()
                            .fold(
                                (0, &f64::NEG_INFINITY),
                                |a, b| if b.1 > a.1 { b } else { a },
                            );
                    let tmin = self.t.iter().fold(f64::INFINITY, |m, &x| m.min(x));
                    rec.min_tension = rec.min_tension.min(tmin);
                    if tmax > rec.max_tension {
                        rec.max_tension = tmax;
                        rec.worst_case = c;
                        rec.worst_cable = imax;
                        best.get_or_insert_with(Vec::new).clone_from(&self.t);
                    }
                }
                Outcome::Infeasible => {
                    rec.status = PointStatus::Infeasible;
                    rec.failed_case = Some(c);
                    rec.cause = self.cause(c);
                    return rec;
                }
                Outcome::SolverError(msg) => {
                    if error.is_none() {
                        error = Some((c, msg));
                    }
                }
            }
        }
        if let Some((c, msg)) = error {
            rec.status = PointStatus::SolverError;
            rec.failed_case = Some(c);
            rec.detail = msg;
            return rec;
        }
        rec.tensions = best.unwrap_or_default();
        rec
    }
}

/// Where the largest tension of a run occurred.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MaxTension {
    /// The tension (N).
    pub value: f64,
    /// The platform centre (m).
    pub position: [f64; 3],
    /// The load case.
    pub case: String,
    /// The cable.
    pub cable: String,
}

/// Counts and extremes of a run, accumulated in grid order (so deterministic).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Points evaluated.
    pub points: u64,
    /// Points in the WFW.
    pub feasible: u64,
    /// Points proved outside the WFW.
    pub infeasible: u64,
    /// Infeasible points where only `tension_max` stands in the way.
    pub infeasible_tension_max: u64,
    /// Infeasible points where no tensions >= `tension_min` hold the platform.
    pub infeasible_tension_min: u64,
    /// Points with an invalid pose.
    pub invalid_pose: u64,
    /// Points without a verdict.
    pub solver_error: u64,
    /// `feasible / points`.
    pub feasible_fraction: f64,
    /// The largest tension over feasible points.
    pub max_tension: Option<MaxTension>,
    /// Mean over feasible points of the per-point largest tension (N).
    pub mean_max_tension: Option<f64>,
    /// Solves settled by each recovery step.
    pub recovered: BTreeMap<String, u64>,
    /// Reasons of `solver_error` points and their counts.
    pub solver_error_reasons: BTreeMap<String, u64>,
    /// Wall time of the evaluation and output (s).
    pub wall_seconds: f64,
    /// Points per second.
    pub points_per_second: f64,
    /// Threads used.
    pub threads: usize,
    /// Load cases (box vertices counted singly).
    pub load_cases: usize,
    /// Solver method.
    pub solver: String,
    #[serde(skip)]
    sum_max_tension: f64,
}

impl Summary {
    fn add(&mut self, rec: &PointRecord, config: &Config) {
        self.points += 1;
        match rec.status {
            PointStatus::Feasible => {
                self.feasible += 1;
                self.sum_max_tension += rec.max_tension;
                if self
                    .max_tension
                    .as_ref()
                    .is_none_or(|m| rec.max_tension > m.value)
                {
                    self.max_tension = Some(MaxTension {
                        value: rec.max_tension,
                        position: rec.position,
                        case: config.load_cases[rec.worst_case].name.clone(),
                        cable: config.routes[rec.worst_cable].name.clone(),
                    });
                }
            }
            PointStatus::Infeasible => {
                self.infeasible += 1;
                match rec.cause {
                    Some(InfeasibleCause::TensionMax) => self.infeasible_tension_max += 1,
                    Some(InfeasibleCause::TensionMin) => self.infeasible_tension_min += 1,
                    None => {}
                }
            }
            PointStatus::InvalidPose => self.invalid_pose += 1,
            PointStatus::SolverError => {
                self.solver_error += 1;
                *self
                    .solver_error_reasons
                    .entry(rec.detail.clone())
                    .or_default() += 1;
            }
        }
        for (k, &count) in rec.recoveries.iter().enumerate() {
            if count > 0 {
                let name = [Recovery::ReducedRows, Recovery::AltSettings][k].name();
                *self.recovered.entry(name.to_string()).or_default() += u64::from(count);
            }
        }
    }

    fn finish(&mut self, wall: f64) {
        self.feasible_fraction = if self.points > 0 {
            self.feasible as f64 / self.points as f64
        } else {
            0.0
        };
        self.mean_max_tension =
            (self.feasible > 0).then(|| self.sum_max_tension / self.feasible as f64);
        self.wall_seconds = wall;
        self.points_per_second = if wall > 0.0 {
            self.points as f64 / wall
        } else {
            0.0
        };
    }

    /// The one-line summary printed on stderr.
    pub fn line(&self) -> String {
        let mut s = format!(
            "{} points, {} feasible ({:.1} %)",
            self.points,
            self.feasible,
            100.0 * self.feasible_fraction
        );
        if self.infeasible > 0 {
            s += &format!(
                ", {} infeasible ({} by tension_max, {} by tension_min)",
                self.infeasible, self.infeasible_tension_max, self.infeasible_tension_min
            );
        }
        if self.invalid_pose > 0 {
            s += &format!(", {} invalid_pose", self.invalid_pose);
        }
        if self.solver_error > 0 {
            s += &format!(", {} solver_error", self.solver_error);
        }
        match &self.max_tension {
            Some(m) => {
                s += &format!(
                    "; largest tension {:.1} N ({} at ({}, {}, {}), {})",
                    m.value, m.cable, m.position[0], m.position[1], m.position[2], m.case
                );
            }
            None => s += "; no feasible point",
        }
        if let Some(mean) = self.mean_max_tension {
            s += &format!("; mean per-point largest {mean:.1} N");
        }
        if !self.recovered.is_empty() {
            let parts: Vec<String> = self
                .recovered
                .iter()
                .map(|(k, v)| format!("{v} by {k}"))
                .collect();
            s += &format!("; recovered: {}", parts.join(", "));
        }
        s += &format!(
            "; {:.3} s, {:.0} points/s, {} thread{}",
            self.wall_seconds,
            self.points_per_second,
            self.threads,
            if self.threads == 1 { "" } else { "s" }
        );
        s
    }
}

/// Points per chunk: evaluated in parallel, then handed on in order.
pub const CHUNK: usize = 4096;

/// Evaluates `indices` of `grid` in parallel and hands the records to `sink` in order,
/// chunk by chunk, on a separate thread so that evaluation and output overlap. Runs
/// in the current rayon pool.
pub fn run_grid<F>(
    analysis: &Analysis<'_>,
    grid: &Grid,
    indices: std::ops::Range<u64>,
    mut sink: F,
) -> Result<Summary>
where
    F: FnMut(&[PointRecord]) -> Result<()> + Send,
{
    let start = Instant::now();
    let config = analysis.config;
    let mut summary = Summary {
        threads: rayon::current_num_threads(),
        load_cases: config.load_cases.len(),
        solver: config.solver.method.name().to_string(),
        ..Summary::default()
    };
    std::thread::scope(|scope| -> Result<()> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<PointRecord>>(2);
        let summary = &mut summary;
        let writer = scope.spawn(move || -> Result<()> {
            for chunk in rx {
                for rec in &chunk {
                    summary.add(rec, config);
                }
                sink(&chunk)?;
            }
            Ok(())
        });
        let mut first = indices.start;
        while first < indices.end {
            let last = (first + CHUNK as u64).min(indices.end);
            let records: Vec<PointRecord> = (first..last)
                .into_par_iter()
                .map_init(|| analysis.evaluator(), |ev, i| ev.evaluate(grid.point(i)))
                .collect();
            if tx.send(records).is_err() {
                break; // the writer failed; its error is returned below
            }
            first = last;
        }
        drop(tx);
        writer
            .join()
            .map_err(|_| Error::Internal("output thread panicked".into()))?
    })?;
    summary.finish(start.elapsed().as_secs_f64());
    Ok(summary)
}

#[cfg(test)]
mod tests;
