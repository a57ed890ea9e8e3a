//! The wrench-feasible workspace over a grid (MODEL.md sections 4 and 8): a point is in
//! the WFW iff every load case of the required wrench set can be balanced by tensions
//! within the limits there. Points are evaluated in parallel and handed on in grid
//! order (x fastest, then y, then z), chunk by chunk, so memory does not grow with the
//! grid and output does not depend on the thread count.

mod grid;
mod refine;
mod shard;

pub use grid::{Grid, COORDINATE_RESOLUTION, MAX_GRID_POINTS};
pub use refine::{fine_grid, refine, RefineStats, MAX_REFINE_LEVELS};
pub use shard::{RowsChecksum, Shard};

use crate::cable::response::CableResponse;
use crate::cable::stiffness::{
    compliance_displacement, smallest_eigen, GeometricStiffness, StiffnessEigen,
    DEFAULT_SINGULAR_TOLERANCE,
};
use crate::cable::{CableLaw, TensionModel};
use crate::config::Config;
use crate::distribution::{Outcome, Recovery, Solve, TensionDistributor};
use crate::error::{Error, Result};
use crate::kinematics::{
    structure_matrix, structure_matrix_only, CableGeometry, InvalidPose, Pose,
};
use crate::wrench::required_wrench;
use nalgebra::{DMatrix, Vector3, Vector6};
use rayon::prelude::*;
use smallvec::SmallVec;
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
    /// Tensions in `[t_min, 10 t_max]` balance the wrench, but some must pass `t_max`:
    /// a stronger cable (or a lighter load) would do.
    TensionMax,
    /// No tensions in `[t_min, 10 t_max]` balance the wrench: the cable directions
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

/// Cables whose tensions a [`PointRecord`] holds without a heap allocation.
// NB: the grid allocates records on the workers and drops them on the writer thread;
// a heap vector per point made the allocators' cross-thread frees a visible part of
// the parallel run.
pub const INLINE_CABLES: usize = 12;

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
    /// The worst case's tensions (N); empty unless feasible. Stored inline up to
    /// [`INLINE_CABLES`] cables.
    pub tensions: SmallVec<[f64; INLINE_CABLES]>,
    /// Index of the load case that made the point infeasible or failed.
    pub failed_case: Option<usize>,
    /// Why an infeasible point is infeasible, when that could be established.
    pub cause: Option<InfeasibleCause>,
    /// Reason for `invalid_pose` or `solver_error`.
    pub detail: String,
    /// Solves settled by a recovery step, per step of [`Recovery::ALL`].
    pub recoveries: [u32; 4],
    /// The cable response, for feasible points under an elastic tension model.
    pub cable: Option<CablePoint>,
}

/// The cable response at a feasible point (MODEL.md 6).
#[derive(Debug, Clone, PartialEq)]
pub struct CablePoint {
    /// Commanded (unstretched) lengths `l_i` under the worst case's tensions (m).
    pub unstretched: Vec<f64>,
    /// Elongations `L_i - l_i` under the worst case's tensions (m).
    pub elongation: Vec<f64>,
    /// Axial stiffnesses `k_i` under the worst case's tensions (N/m).
    pub axial_stiffness: Vec<f64>,
    /// Smallest eigenvalue of the platform stiffness (worst case).
    pub k_min: f64,
    /// Its unit eigenvector (translation, rotation).
    pub k_min_direction: [f64; 6],
    /// Largest elongation over cables and load cases (m) and its cable and case.
    pub max_elongation: (f64, usize, usize),
    /// Largest `|l_linear - l_log|` over cables and cases (m) and its cable and case.
    pub max_model_difference: (f64, usize, usize),
    /// Largest translational compliance displacement `|K^-1 w|` over cases (m) and its
    /// case; `None` where `K` is singular.
    pub max_compliance: Option<(f64, usize)>,
}

/// Load cases with their required wrenches: constant over the grid because the
/// orientation is fixed.
pub struct Analysis<'a> {
    /// The validated config.
    pub config: &'a Config,
    /// `w_req` per load case (MODEL.md 4).
    pub wrenches: Vec<Vector6<f64>>,
    /// Whether the platform stiffness includes the geometric term.
    pub geometric_stiffness: GeometricStiffness,
    /// The linear and log laws with the config's modulus, to compare their commanded
    /// lengths; `None` for a rigid cable.
    pub model_pair: Option<(CableLaw, CableLaw)>,
}

impl<'a> Analysis<'a> {
    /// Prepares the analysis of `config`.
    pub fn new(config: &'a Config) -> Self {
        let wrenches = config
            .load_cases
            .iter()
            .map(|c| required_wrench(&config.platform, &config.orientation, &config.gravity, c))
            .collect();
        let c = &config.cable;
        let model_pair = match (c.model, c.modulus) {
            (TensionModel::Rigid, _) | (_, None) => None,
            (_, Some(e)) => {
                let law = |m| CableLaw::new(m, e, c.diameter, c.reference_tension).ok();
                law(TensionModel::Linear).zip(law(TensionModel::Log))
            }
        };
        Analysis {
            config,
            wrenches,
            geometric_stiffness: GeometricStiffness::Exclude,
            model_pair,
        }
    }

    /// Includes the geometric term in the platform stiffness.
    pub fn with_geometric_stiffness(mut self, on: bool) -> Self {
        self.geometric_stiffness = if on {
            GeometricStiffness::Include
        } else {
            GeometricStiffness::Exclude
        };
        self
    }

    /// A per-thread evaluator with its own buffers and solver.
    pub fn evaluator(&self) -> PointEvaluator<'_> {
        let n = self.config.cable_count();
        PointEvaluator {
            analysis: self,
            pose: Pose {
                position: Vector3::zeros(),
                rotation: self.config.orientation,
            },
            w_mat: DMatrix::zeros(6, n),
            geometry: Vec::with_capacity(n),
            distributor: TensionDistributor::new(n, self.config.limits, self.config.solver.clone()),
            t: vec![0.0; n],
            spare: vec![0.0; n],
        }
    }
}

/// The detail of an invalid pose: the offending cable by name, and why.
fn invalid_pose(config: &Config, (i, why): (usize, InvalidPose)) -> String {
    format!("cable {}: {why}", config.routes[i].name)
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
    pose: Pose,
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
        self.pose.position = Vector3::from(position);
        structure_matrix(
            &config.routes,
            &self.pose,
            &mut self.w_mat,
            &mut self.geometry,
        )
        .map_err(|e| invalid_pose(config, e))
    }

    /// [`Self::kinematics`] as [`Self::evaluate`] needs it: without the cable lengths
    /// (and with [`Self::geometry`] left empty) for a rigid cable, whose analysis uses
    /// only the structure matrix.
    fn kinematics_for_evaluation(&mut self, position: [f64; 3]) -> std::result::Result<(), String> {
        let config = self.analysis.config;
        if config.cable_law.model() != TensionModel::Rigid {
            return self.kinematics(position);
        }
        self.pose.position = Vector3::from(position);
        self.geometry.clear();
        structure_matrix_only(&config.routes, &self.pose, &mut self.w_mat)
            .map_err(|e| invalid_pose(config, e))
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
            tensions: SmallVec::new(),
            failed_case: None,
            cause: None,
            detail: String::new(),
            recoveries: [0; 4],
            cable: None,
        };
        if let Err(why) = self.kinematics_for_evaluation(position) {
            rec.status = PointStatus::InvalidPose;
            rec.detail = why;
            return rec;
        }
        let mut best: Option<SmallVec<[f64; INLINE_CABLES]>> = None;
        let mut error: Option<(usize, String)> = None;
        let mut cable = CableTracker::default();
        for c in 0..self.analysis.wrenches.len() {
            let solve =
                self.distributor
                    .solve(&self.w_mat, &self.analysis.wrenches[c], &mut self.t);
            if let Some(r) = solve.recovered_by {
                rec.recoveries[r.index()] += 1;
                // NB: say which solves needed a recovery; a failure's reason replaces it.
                if rec.detail.is_empty() {
                    rec.detail = format!(
                        "{}: recovered by {}",
                        self.analysis.config.load_cases[c].name,
                        r.name()
                    );
                }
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
                    let worst = tmax > rec.max_tension;
                    if worst {
                        rec.max_tension = tmax;
                        rec.worst_case = c;
                        rec.worst_cable = imax;
                        let b = best.get_or_insert_with(SmallVec::new);
                        b.clear();
                        b.extend_from_slice(&self.t);
                    }
                    if let Err(why) = self.track_cable(&mut cable, c, worst) {
                        // NB: the verdict stands; only the cable columns are missing.
                        if rec.detail.is_empty() {
                            rec.detail = format!("cable model: {why}");
                        }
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
        rec.cable = cable.finish();
        rec
    }

    /// Updates the point's cable response with load case `c`, whose tensions are in
    /// `self.t`; `worst` says whether `c` is now the worst case.
    fn track_cable(
        &self,
        tracker: &mut CableTracker,
        c: usize,
        worst: bool,
    ) -> std::result::Result<(), String> {
        let config = self.analysis.config;
        let Some(resp) = CableResponse::at(
            &config.cable_law,
            &config.routes,
            &self.pose,
            &self.geometry,
            &self.t,
            self.analysis.geometric_stiffness,
        )?
        else {
            return Ok(());
        };
        for (i, s) in resp.states.iter().enumerate() {
            if tracker.max_elongation.is_none_or(|m| s.elongation > m.0) {
                tracker.max_elongation = Some((s.elongation, i, c));
            }
        }
        if let Some((lin, log)) = &self.analysis.model_pair {
            for (i, g) in self.geometry.iter().enumerate() {
                let l_lin = lin.unstretched_length(g.length, self.t[i]);
                let l_log = log.unstretched_length(g.length, self.t[i]);
                if let (Ok(Some(a)), Ok(Some(b))) = (l_lin, l_log) {
                    let d = (a - b).abs();
                    if tracker.max_model_difference.is_none_or(|m| d > m.0) {
                        tracker.max_model_difference = Some((d, i, c));
                    }
                }
            }
        }
        // NB: one eigen-decomposition of a symmetric K serves both the compliance and,
        // for the worst case, the smallest eigenvalue (it replaces an SVD per case).
        let k = &resp.stiffness;
        let w = &self.analysis.wrenches[c];
        let eig = if *k == k.transpose() {
            StiffnessEigen::new(k)
        } else {
            None
        };
        let dx = match &eig {
            Some(e) => e.compliance(k, w, DEFAULT_SINGULAR_TOLERANCE),
            None => compliance_displacement(k, w, DEFAULT_SINGULAR_TOLERANCE),
        };
        if let Some(d) = dx.map(|x| x.fixed_rows::<3>(0).norm()) {
            if tracker.max_compliance.is_none_or(|m| d > m.0) {
                tracker.max_compliance = Some((d, c));
            }
        }
        if worst {
            tracker.worst = Some(resp);
            tracker.worst_eigen = eig;
        }
        Ok(())
    }
}

/// The cable response of one point, gathered over its load cases.
#[derive(Default)]
struct CableTracker {
    worst: Option<CableResponse>,
    /// The worst case's eigen-decomposition, when its stiffness is symmetric.
    worst_eigen: Option<StiffnessEigen>,
    max_elongation: Option<(f64, usize, usize)>,
    max_model_difference: Option<(f64, usize, usize)>,
    max_compliance: Option<(f64, usize)>,
}

impl CableTracker {
    fn finish(self) -> Option<CablePoint> {
        let worst = self.worst?;
        let eig = match &self.worst_eigen {
            Some(e) => e.smallest(),
            None => smallest_eigen(&worst.stiffness)?,
        };
        let mut dir = [0.0; 6];
        dir.copy_from_slice(eig.vector.as_slice());
        Some(CablePoint {
            unstretched: worst.states.iter().map(|s| s.unstretched_length).collect(),
            elongation: worst.states.iter().map(|s| s.elongation).collect(),
            axial_stiffness: worst.states.iter().map(|s| s.axial_stiffness).collect(),
            k_min: eig.value,
            k_min_direction: dir,
            max_elongation: self.max_elongation?,
            max_model_difference: self.max_model_difference.unwrap_or((0.0, 0, 0)),
            max_compliance: self.max_compliance,
        })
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

/// An extreme value of a cable quantity over a run and where it occurred.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Extreme {
    /// The value (SI units of the quantity).
    pub value: f64,
    /// The platform centre (m).
    pub position: [f64; 3],
    /// The load case, where it applies.
    pub case: Option<String>,
    /// The cable, where it applies.
    pub cable: Option<String>,
}

/// Cable-model figures of a run (MODEL.md 6), for an elastic tension model.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct CableSummary {
    /// The tension model.
    pub model: String,
    /// Largest elongation `L - l` (m).
    pub max_elongation: Option<Extreme>,
    /// Largest `|l_linear - l_log|` (m) between the two models at the same tensions.
    pub max_model_difference: Option<Extreme>,
    /// Smallest eigenvalue of the platform stiffness over feasible points (worst case).
    pub min_stiffness: Option<Extreme>,
    /// Largest translational compliance displacement `|K^-1 w_req|` (m).
    pub max_compliance_displacement: Option<Extreme>,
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
    /// Cable-model figures; `None` for a rigid cable.
    pub cable: Option<CableSummary>,
    /// What a boundary refinement evaluated (`analyze --refine`).
    pub refine: Option<RefineStats>,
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
                if let (Some(cs), Some(cp)) = (self.cable.as_mut(), rec.cable.as_ref()) {
                    cs.add(rec.position, cp, config);
                }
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
                let name = Recovery::ALL[k].name();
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
            "{} points, {} feasible ({:.1} %{})",
            self.points,
            self.feasible,
            100.0 * self.feasible_fraction,
            // NB: a refinement evaluates the boundary densely: a fraction of its points
            // is not a fraction of the workspace.
            if self.refine.is_some() {
                " of the evaluated points"
            } else {
                ""
            }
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
        if let Some(c) = &self.cable {
            if let Some(e) = &c.max_elongation {
                s += &format!("; largest elongation {:.3} mm", 1e3 * e.value);
            }
            if let Some(k) = &c.min_stiffness {
                s += &format!(
                    "; smallest stiffness eigenvalue {:.4e} (mixed units: N/m for translations, N m/rad for rotations)",
                    k.value
                );
            }
        }
        if !self.recovered.is_empty() {
            let parts: Vec<String> = self
                .recovered
                .iter()
                .map(|(k, v)| format!("{v} by {k}"))
                .collect();
            s += &format!("; recovered: {}", parts.join(", "));
        }
        if let Some(r) = &self.refine {
            let evaluated: u64 = r.points_per_level.iter().sum();
            s += &format!(
                "; refined {} level{}: {} points evaluated, {:.3} % of the {} of the full grid at the finest step; workspace volume {:.6} m^{} (each leaf cell at its own size, times its share of feasible corners)",
                r.points_per_level.len() - 1,
                if r.points_per_level.len() == 2 { "" } else { "s" },
                evaluated,
                100.0 * evaluated as f64 / r.full_fine_points as f64,
                r.full_fine_points,
                r.feasible_volume,
                r.dimensions
            );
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

impl CableSummary {
    fn add(&mut self, position: [f64; 3], cp: &CablePoint, config: &Config) {
        let extreme = |value, case: Option<usize>, cable: Option<usize>| Extreme {
            value,
            position,
            case: case.map(|c| config.load_cases[c].name.clone()),
            cable: cable.map(|i| config.routes[i].name.clone()),
        };
        let (e, i, c) = cp.max_elongation;
        if self.max_elongation.as_ref().is_none_or(|m| e > m.value) {
            self.max_elongation = Some(extreme(e, Some(c), Some(i)));
        }
        let (d, i, c) = cp.max_model_difference;
        if self
            .max_model_difference
            .as_ref()
            .is_none_or(|m| d > m.value)
        {
            self.max_model_difference = Some(extreme(d, Some(c), Some(i)));
        }
        if self
            .min_stiffness
            .as_ref()
            .is_none_or(|m| cp.k_min < m.value)
        {
            self.min_stiffness = Some(extreme(cp.k_min, None, None));
        }
        if let Some((d, c)) = cp.max_compliance {
            if self
                .max_compliance_displacement
                .as_ref()
                .is_none_or(|m| d > m.value)
            {
                self.max_compliance_displacement = Some(extreme(d, Some(c), None));
            }
        }
    }
}

fn new_summary(config: &Config) -> Summary {
    Summary {
        threads: rayon::current_num_threads(),
        load_cases: config.load_cases.len(),
        solver: config.solver.method.name().to_string(),
        cable: (config.cable.model != TensionModel::Rigid).then(|| CableSummary {
            model: config.cable.model.name().to_string(),
            ..CableSummary::default()
        }),
        ..Summary::default()
    }
}

/// Points per chunk: evaluated in parallel, then handed on in order.
pub const CHUNK: usize = 16384;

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
    let start = indices.start;
    run_points(
        analysis,
        indices.end - start,
        |i| grid.point(start + i),
        |_| String::new(),
        |records, _| sink(records),
    )
}

/// Evaluates the points `point_of(0..count)` in parallel and hands them to `sink` in
/// that order, chunk by chunk, on a separate thread (see [`run_grid`]). `format` turns
/// blocks of records into output text in parallel, in the pool, before they reach the
/// sink: the writer thread only writes, and never waits for the pool (which would
/// deadlock a one-thread pool whose thread is waiting for the writer).
pub fn run_points<P, T, F>(
    analysis: &Analysis<'_>,
    count: u64,
    point_of: P,
    format: T,
    mut sink: F,
) -> Result<Summary>
where
    P: Fn(u64) -> [f64; 3] + Sync,
    T: Fn(&[PointRecord]) -> String + Sync,
    F: FnMut(&[PointRecord], &[String]) -> Result<()> + Send,
{
    let start = Instant::now();
    let config = analysis.config;
    let mut summary = new_summary(config);
    std::thread::scope(|scope| -> Result<()> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<(Vec<PointRecord>, Vec<String>)>(2);
        let summary = &mut summary;
        let writer = scope.spawn(move || -> Result<()> {
            for (chunk, text) in rx {
                for rec in &chunk {
                    summary.add(rec, config);
                }
                sink(&chunk, &text)?;
            }
            Ok(())
        });
        let mut first = 0;
        while first < count {
            let last = (first + CHUNK as u64).min(count);
            // NB: leaves of at most MAX_LEAF points, so that the wait at the chunk's end
            // for the last leaf stays short.
            let records: Vec<PointRecord> = (0..(last - first) as usize)
                .into_par_iter()
                .with_max_len(MAX_LEAF)
                .map_init(
                    || analysis.evaluator(),
                    |ev, k| ev.evaluate(point_of(first + k as u64)),
                )
                .collect();
            let text: Vec<String> = records.par_chunks(FORMAT_BLOCK).map(&format).collect();
            if tx.send((records, text)).is_err() {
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

/// Largest number of points one parallel task evaluates.
const MAX_LEAF: usize = 512;

/// Records per block of output text formatted by one task.
pub const FORMAT_BLOCK: usize = 1024;

#[cfg(test)]
mod tests;
