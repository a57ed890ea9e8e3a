//! One grid point (docs/model.md sections 2 to 6): the pose's kinematics and structure
//! matrix, the tension distribution of every load case, the point's verdict and, under
//! an elastic cable, its cable response. [`PointEvaluator`] holds the buffers one
//! thread needs; [`PointRecord`] is what it returns.

use super::catenary::{catenary_of, solve_catenary, CatenaryCable};
use crate::cable::catenary::ElasticCatenary;
use crate::cable::response::{CableResponse, PoseFrames};
use crate::cable::stiffness::{
    compliance_displacement, eigenvalues_above, smallest_eigen, symmetric_eigenvalues_above,
    CompliancePrecheck, GeometricStiffness, StiffnessEigen, DEFAULT_SINGULAR_TOLERANCE,
};
use crate::cable::{elongation_bound, model_difference_bound, CableLaw, TensionModel};
use crate::config::{Condition, Config};
use crate::distribution::{Outcome, Solve, TensionDistributor};
use crate::interference::Hit;
use crate::kinematics::{
    structure_matrix, structure_matrix_only, CableGeometry, InvalidPose, Pose,
};
use crate::margin::{wrench_closure_in_rows, Closure, MarginEvaluator};
use crate::orientation::OrientationTally;
use crate::wrench::{required_wrench, LoadCase};
use nalgebra::{DMatrix, Matrix6, Rotation3, Vector3, Vector6};
use smallvec::SmallVec;
use std::sync::atomic::{AtomicU64, Ordering};

/// The overall status of a grid point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PointStatus {
    /// Every load case is balanced by tensions within the limits.
    Feasible,
    /// Some load case cannot be balanced within the limits (proved).
    Infeasible,
    /// The pose itself is invalid for some cable (docs/model.md 2).
    InvalidPose,
    /// No verdict could be established for some case, and none was proved infeasible.
    SolverError,
    /// The pose is valid, but a cable touches another, the platform or an obstacle
    /// (checked only when the config asks, before any load case).
    Interference,
}

impl PointStatus {
    /// The name used in output.
    pub fn name(self) -> &'static str {
        match self {
            PointStatus::Feasible => "feasible",
            PointStatus::Infeasible => "infeasible",
            PointStatus::InvalidPose => "invalid_pose",
            PointStatus::SolverError => "solver_error",
            PointStatus::Interference => "interference",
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
    /// Two cables closer than their diameter plus the clearance.
    CableCable,
    /// A cable passes through the platform.
    CablePlatform,
    /// A cable passes through an obstacle, or the platform overlaps one.
    Obstacle,
    /// Under the catenary: a cable's tension had to be raised to the smallest at which
    /// its catenary can hang between its ends, and then no tensions balance the wrench
    /// within the limits.
    CatenarySlack,
}

impl InfeasibleCause {
    /// The name used in output.
    pub fn name(self) -> &'static str {
        match self {
            InfeasibleCause::TensionMax => "tension_max",
            InfeasibleCause::TensionMin => "tension_min",
            InfeasibleCause::CableCable => "cable_cable",
            InfeasibleCause::CablePlatform => "cable_platform",
            InfeasibleCause::Obstacle => "obstacle",
            InfeasibleCause::CatenarySlack => "catenary_slack",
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
    /// Solves settled by a recovery step, per step of [`crate::distribution::Recovery::ALL`].
    pub recoveries: [u32; 4],
    /// The cable response, for feasible points under an elastic tension model.
    pub cable: Option<CablePoint>,
    /// How the position fared over the config's orientation set, when it has one.
    pub orientations: Option<OrientationTally>,
    /// The largest feasible tilt (rad), when asked for and the position is feasible.
    pub largest_tilt: Option<f64>,
    /// The smallest distance between two cables' free segments (m), when measured
    /// ([`Analysis::with_cable_distance`] or `[interference] cable_cable`) at a valid pose.
    pub min_cable_distance: Option<f64>,
    /// The capacity margin of the whole wrench set ([`crate::margin`]), when asked for
    /// and the pose is valid with a structure matrix of full rank.
    pub margin: Option<f64>,
    /// Wrench closure at a valid pose, under `[analysis] condition = "wrench_closure"`.
    pub closure: Option<Closure>,
    /// The verdict under the calibration's uncertainty, when asked for
    /// ([`Analysis::with_robustness`]).
    pub robust: Option<super::robust::RobustPoint>,
}

impl PointRecord {
    /// A record at `position` with `status` and nothing found yet: no tensions, the
    /// extremes at their neutral values, no case, cause, detail or recovery.
    pub fn blank(position: [f64; 3], status: PointStatus) -> Self {
        PointRecord {
            position,
            status,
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
            orientations: None,
            largest_tilt: None,
            min_cable_distance: None,
            margin: None,
            closure: None,
            robust: None,
        }
    }
}

/// The cable response at a feasible point (docs/model.md 6).
#[derive(Debug, Clone, PartialEq)]
pub struct CablePoint {
    /// Commanded (unstretched) lengths `l_i` under the worst case's tensions (m).
    pub unstretched: Vec<f64>,
    /// Elongations `L_i - l_i` under the worst case's tensions (m).
    pub elongation: Vec<f64>,
    /// Axial stiffnesses `k_i` under the worst case's tensions (N/m).
    pub axial_stiffness: Vec<f64>,
    /// Smallest eigenvalue of the platform stiffness (worst case). Under
    /// [`Analysis::with_point_stiffness`]`(false)`, `f64::INFINITY` where it was proved
    /// larger than another point's of the same run, so that it cannot be the run's
    /// smallest (then not computed).
    pub k_min: f64,
    /// Its unit eigenvector (translation, rotation); zero where `k_min` is not computed.
    pub k_min_direction: [f64; 6],
    /// Largest elongation over cables and load cases (m) and its cable and case.
    pub max_elongation: (f64, usize, usize),
    /// Largest `|l_linear - l_log|` over cables and cases (m) and its cable and case.
    pub max_model_difference: (f64, usize, usize),
    /// Largest translational compliance displacement `|K^-1 w|` over cases (m) and its
    /// case; `None` where `K` is singular. Under
    /// [`Analysis::with_point_stiffness`]`(false)`, over the cases where it was not
    /// proved smaller than another point's of the same run (`None` if there are none).
    pub max_compliance: Option<(f64, usize)>,
    /// The catenary model's per-cable figures under the worst case's tensions.
    pub catenary: Option<CatenaryColumns>,
}

/// Per cable, what the catenary model adds to a feasible point (docs/model.md 10): the
/// anchor's tension is the point's tension column.
#[derive(Debug, Clone, PartialEq)]
pub struct CatenaryColumns {
    /// Tension where the cable leaves the pulley (N).
    pub pulley_tension: Vec<f64>,
    /// Largest vertical distance of the cable below its chord (m).
    pub sag: Vec<f64>,
}

/// What one run evaluates: a validated config and its required wrench set, with the
/// wrench of every load case (constant over the grid because the orientation is fixed).
/// The config is never changed: an analysis of other load cases (a sweep's
/// accelerations) is built from the same config with [`Analysis::with_load_cases`].
pub struct Analysis<'a> {
    /// The validated config.
    pub config: &'a Config,
    /// The load cases: the config's, or those given to [`Analysis::with_load_cases`].
    load_cases: Vec<LoadCase>,
    /// `w_req` per load case (docs/model.md 4).
    pub wrenches: Vec<Vector6<f64>>,
    /// Whether the platform stiffness includes the geometric term.
    pub geometric_stiffness: GeometricStiffness,
    /// The linear and log laws with the config's modulus, to compare their commanded
    /// lengths; `None` for a rigid cable.
    pub model_pair: Option<(CableLaw, CableLaw)>,
    /// The cables' catenary, under the catenary model with a weight.
    pub catenary: Option<ElasticCatenary>,
    /// Also find each feasible position's largest tilt about this axis.
    pub largest_tilt: Option<super::TiltAxis>,
    /// Whether every valid pose's smallest cable distance is measured.
    pub cable_distance: bool,
    /// Whether each point gets its capacity margin.
    pub margin: bool,
    /// Only the verdict: no cable response (the analyses of parameter draws).
    pub verdict_only: bool,
    /// The analyses carrying the calibration's uncertainty to every point.
    pub robustness: Option<&'a super::robust::Robustness<'a>>,
    /// Whether every feasible point needs its own `k_min` and compliance (true), or
    /// only the run's extremes ([`Analysis::with_point_stiffness`]).
    pub point_stiffness: bool,
}

impl<'a> Analysis<'a> {
    /// Prepares the analysis of `config` with its own load cases.
    pub fn new(config: &'a Config) -> Self {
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
            load_cases: Vec::new(),
            wrenches: Vec::new(),
            geometric_stiffness: GeometricStiffness::Exclude,
            model_pair,
            catenary: catenary_of(config),
            largest_tilt: None,
            cable_distance: false,
            margin: false,
            verdict_only: false,
            robustness: None,
            point_stiffness: true,
        }
        .with_load_cases(config.load_cases.clone())
    }

    /// Evaluates `cases` instead of the config's load cases.
    pub fn with_load_cases(mut self, cases: Vec<LoadCase>) -> Self {
        let config = self.config;
        self.wrenches = cases
            .iter()
            .map(|c| required_wrench(&config.platform, &config.orientation, &config.gravity, c))
            .collect();
        self.load_cases = cases;
        self
    }

    /// The load cases evaluated, in order; [`PointRecord::worst_case`] and
    /// [`PointRecord::failed_case`] index them.
    pub fn load_cases(&self) -> &[LoadCase] {
        &self.load_cases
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

    /// Also finds each feasible position's largest tilt about `axis` from the config's
    /// orientation ([`super::largest_tilt`]).
    pub fn with_largest_tilt(mut self, axis: Option<super::TiltAxis>) -> Self {
        self.largest_tilt = axis;
        self
    }

    /// Measures the smallest distance between cables at every valid pose
    /// ([`PointRecord::min_cable_distance`]), whether or not it is checked.
    pub fn with_cable_distance(mut self, on: bool) -> Self {
        self.cable_distance = on;
        self
    }

    /// Whether a point needs the interference checks.
    fn checks_interference(&self) -> bool {
        self.cable_distance || self.config.interference.is_active()
    }

    /// Computes the capacity margin of every valid pose ([`PointRecord::margin`]).
    pub fn with_margin(mut self, on: bool) -> Self {
        self.margin = on;
        self
    }

    /// Evaluates only each point's verdict (status, tensions, failed case): no cable
    /// response and no cause of infeasibility (a second solve).
    pub fn with_verdict_only(mut self, on: bool) -> Self {
        self.verdict_only = on;
        self
    }

    /// Also assesses every point under the calibration's uncertainty
    /// ([`PointRecord::robust`]) with the analyses of `r`.
    pub fn with_robustness(mut self, r: Option<&'a super::robust::Robustness<'a>>) -> Self {
        self.robustness = r;
        self
    }

    /// Whether every feasible point needs its own smallest stiffness eigenvalue and
    /// compliance ([`CablePoint::k_min`], [`CablePoint::max_compliance`]), as the cable
    /// columns do: the default. With `false`, a run of [`super::run_points`] computes
    /// them only where they could be the run's extremes (the summary's
    /// `min_stiffness` and `max_compliance_displacement`, which stay the same to the
    /// bit): a point is skipped where a Cholesky factorisation proves its value beyond
    /// one another point of the run already reached ([`StiffnessBound`]).
    pub fn with_point_stiffness(mut self, on: bool) -> Self {
        self.point_stiffness = on;
        self
    }

    /// A per-thread evaluator with its own buffers and solver.
    pub fn evaluator(&self) -> PointEvaluator<'_> {
        self.evaluator_with_bound(None)
    }

    /// [`Self::evaluator`] sharing the run's stiffness extremes so far, to skip what
    /// cannot change them (only when [`Self::with_point_stiffness`] is off).
    pub(super) fn evaluator_with_bound<'b>(
        &'b self,
        bound: Option<&'b StiffnessBound>,
    ) -> PointEvaluator<'b> {
        let n = self.config.cable_count();
        PointEvaluator {
            analysis: self,
            pose: Pose {
                position: Vector3::zeros(),
                rotation: self.config.orientation,
            },
            w_mat: DMatrix::zeros(6, n),
            geometry: Vec::with_capacity(n),
            distributor: TensionDistributor::new(n, self.config.limits, self.config.solver.clone())
                .with_rows(self.config.motion.rows()),
            t: vec![0.0; n],
            spare: vec![0.0; n],
            w_straight: DMatrix::zeros(6, n),
            catenary: Ok(Vec::new()),
            catenary_slack: false,
            wrenches: self.wrenches.clone(),
            margin: MarginEvaluator::default(),
            draws: self
                .robustness
                .map(|r| r.analyses.iter().map(|a| a.evaluator()).collect())
                .unwrap_or_default(),
            bound: bound.filter(|_| !self.point_stiffness),
            lengths_pruned: lengths_prunable(self),
        }
    }
}

/// Whether the bounds [`elongation_bound`] and [`model_difference_bound`] hold for the
/// cable states of `analysis`: a straight law (not the catenary, whose states are
/// replaced), and a model pair whose strain is the law's, bit for bit.
fn lengths_prunable(analysis: &Analysis<'_>) -> bool {
    let law = &analysis.config.cable_law;
    let straight = matches!(law.model(), TensionModel::Log | TensionModel::Linear);
    let same_strain = |p: &CableLaw| {
        p.reference_tension().to_bits() == law.reference_tension().to_bits()
            && p.axial_rigidity().map(f64::to_bits) == law.axial_rigidity().map(f64::to_bits)
    };
    straight
        && analysis
            .model_pair
            .as_ref()
            .is_none_or(|(lin, log)| same_strain(lin) && same_strain(log))
}

/// The smallest `k_min` and the largest compliance displacement of the feasible
/// points of one run found so far, shared by its threads. Every value in it is one a
/// record of the run carries, so a point proved beyond it cannot be the run's extreme:
/// which points are skipped depends on the schedule, the extremes do not.
#[derive(Debug)]
pub struct StiffnessBound {
    k_min: AtomicU64,
    compliance: AtomicU64,
    /// The largest elongation and the largest model difference so far.
    elongation: AtomicU64,
    difference: AtomicU64,
}

impl Default for StiffnessBound {
    fn default() -> Self {
        StiffnessBound {
            k_min: AtomicU64::new(f64::INFINITY.to_bits()),
            compliance: AtomicU64::new(f64::NEG_INFINITY.to_bits()),
            elongation: AtomicU64::new(f64::NEG_INFINITY.to_bits()),
            difference: AtomicU64::new(f64::NEG_INFINITY.to_bits()),
        }
    }
}

impl StiffnessBound {
    /// The smallest `k_min` and the largest compliance so far.
    fn get(&self) -> (f64, f64) {
        (
            f64::from_bits(self.k_min.load(Ordering::Relaxed)),
            f64::from_bits(self.compliance.load(Ordering::Relaxed)),
        )
    }

    /// The largest elongation and model difference so far.
    fn get_lengths(&self) -> (f64, f64) {
        (
            f64::from_bits(self.elongation.load(Ordering::Relaxed)),
            f64::from_bits(self.difference.load(Ordering::Relaxed)),
        )
    }

    /// Takes in the figures of `rec`, a record the run's summary counts.
    pub fn offer(&self, rec: &PointRecord) {
        let Some(cp) = rec
            .cable
            .as_ref()
            .filter(|_| rec.status == PointStatus::Feasible)
        else {
            return;
        };
        if cp.k_min.is_finite() {
            update(&self.k_min, cp.k_min, |new, old| new < old);
        }
        if let Some((d, _)) = cp.max_compliance.filter(|m| m.0.is_finite()) {
            update(&self.compliance, d, |new, old| new > old);
        }
        // NB: an infinite (-inf) figure was not computed: proved below another point's.
        if cp.max_elongation.0.is_finite() {
            update(&self.elongation, cp.max_elongation.0, |new, old| new > old);
        }
        if cp.max_model_difference.0.is_finite() {
            update(&self.difference, cp.max_model_difference.0, |new, old| {
                new > old
            });
        }
    }
}

/// Replaces the f64 in `cell` by `value` while `better(value, current)`.
fn update(cell: &AtomicU64, value: f64, better: impl Fn(f64, f64) -> bool) {
    let mut old = cell.load(Ordering::Relaxed);
    while better(value, f64::from_bits(old)) {
        match cell.compare_exchange_weak(old, value.to_bits(), Ordering::Relaxed, Ordering::Relaxed)
        {
            Ok(_) => return,
            Err(now) => old = now,
        }
    }
}

/// The detail of an invalid pose: the offending cable by name, and why.
fn invalid_pose(config: &Config, (cable, why): (usize, InvalidPose)) -> PoseFault {
    PoseFault {
        cable,
        name: config.routes[cable].name.clone(),
        why,
    }
}

/// Why a platform position cannot be evaluated: the first cable whose geometry is
/// undefined there. At a grid point this is data (status `invalid_pose`, the fault as
/// its detail), never an error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PoseFault {
    /// The cable's index (0-based).
    pub cable: usize,
    /// The cable's name.
    pub name: String,
    /// What is wrong with its geometry.
    pub why: InvalidPose,
}

impl std::fmt::Display for PoseFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cable {}: {}", self.name, self.why)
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
    /// Under the catenary model, each cable's catenary at these tensions, when feasible
    /// (`Err` says why a cable has none).
    pub catenary: Option<Result<Vec<CatenaryCable>, String>>,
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
    /// The straight-cable structure matrix, which every load case's catenary
    /// iteration starts from.
    w_straight: DMatrix<f64>,
    /// The last catenary solve's cables.
    catenary: Result<Vec<CatenaryCable>, String>,
    /// Whether the last catenary solve raised a tension to its catenary's smallest.
    catenary_slack: bool,
    /// `w_req` per load case at the orientation `pose.rotation`.
    wrenches: Vec<Vector6<f64>>,
    margin: MarginEvaluator,
    /// One evaluator per analysis of [`Analysis::robustness`].
    draws: Vec<PointEvaluator<'a>>,
    /// The run's stiffness extremes so far, when a point needs only to be compared
    /// with them.
    bound: Option<&'a StiffnessBound>,
    /// Whether, under a bound, the elongations and model differences are pruned too
    /// ([`lengths_prunable`]).
    lengths_pruned: bool,
}

impl PointEvaluator<'_> {
    /// Solves load case `c` into `self.t`: the tension distribution, or under the
    /// catenary model its fixed point (see [`super::catenary`]).
    fn solve_case(&mut self, c: usize) -> Solve {
        let w = &self.wrenches[c];
        let Some(cable) = &self.analysis.catenary else {
            return self.distributor.solve(&self.w_mat, w, &mut self.t);
        };
        // NB: every case starts from the straight cable, not the last case's answer.
        if c == 0 {
            self.w_straight.copy_from(&self.w_mat);
        } else {
            self.w_mat.copy_from(&self.w_straight);
        }
        let out = solve_catenary(
            cable,
            self.analysis.config,
            &mut self.distributor,
            &self.pose,
            &self.geometry,
            &mut self.w_mat,
            w,
            &mut self.t,
        );
        self.catenary = out.cables;
        self.catenary_slack = out.slack;
        out.solve
    }

    /// Kinematics and structure matrix at `position`; `Err` names the first cable whose
    /// pose is invalid.
    pub fn kinematics(&mut self, position: [f64; 3]) -> std::result::Result<(), PoseFault> {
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
    fn kinematics_for_evaluation(
        &mut self,
        position: [f64; 3],
    ) -> std::result::Result<(), PoseFault> {
        let config = self.analysis.config;
        // NB: the interference checks need the tangent points, which only the full
        // kinematics gives.
        // NB: so does the catenary, which starts from the straight cables' geometry.
        let response =
            config.cable_law.model() != TensionModel::Rigid && !self.analysis.verdict_only;
        if response || self.analysis.catenary.is_some() || self.analysis.checks_interference() {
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
        if self.analysis.catenary.is_some() && self.catenary_slack {
            return Some(InfeasibleCause::CatenarySlack);
        }
        let w = &self.wrenches[case];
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
        (0..self.wrenches.len())
            .map(|c| {
                let solve = self.solve_case(c);
                let feasible = solve.outcome == Outcome::Feasible;
                let catenary =
                    (feasible && self.analysis.catenary.is_some()).then(|| self.catenary.clone());
                let tensions = feasible.then(|| self.t.clone());
                let cause = if solve.outcome == Outcome::Infeasible {
                    self.cause(c)
                } else {
                    None
                };
                CaseResult {
                    solve,
                    tensions,
                    cause,
                    catenary,
                }
            })
            .collect()
    }

    /// Evaluates one grid point over the whole required wrench set, at the config's
    /// orientation or over its orientation set ([`crate::orientation`]). Stops at the
    /// first infeasible case: it settles the point.
    pub fn evaluate(&mut self, position: [f64; 3]) -> PointRecord {
        let mut rec = match &self.analysis.config.orientation_set {
            // NB: a tilt search leaves the platform turned; turn it back first.
            None if self.analysis.largest_tilt.is_some() => {
                self.evaluate_at(position, &self.analysis.config.orientation)
            }
            None => self.evaluate_pose(position),
            Some(set) => super::orientations::evaluate_set(self, position, set),
        };
        if let Some(axis) = self.analysis.largest_tilt {
            if rec.status == PointStatus::Feasible {
                let base = self.analysis.config.orientation;
                rec.largest_tilt = super::largest_tilt(self, position, &base, axis);
            }
        }
        if let Some(r) = self.analysis.robustness {
            rec.robust = Some(super::robust::assess(r, &mut self.draws, &rec, position));
        }
        rec
    }

    /// The capacity margin alone at `position` (the platform at its current
    /// orientation); `None` at an invalid pose or a rank-deficient structure matrix.
    pub fn margin_at(&mut self, position: [f64; 3]) -> Option<f64> {
        self.kinematics_for_evaluation(position).ok()?;
        let config = self.analysis.config;
        self.margin
            .margin_in_rows(
                &self.w_mat,
                config.motion.rows(),
                &config.limits,
                config.metrics.moment_scale,
                &self.wrenches,
            )
            .ok()
            .map(|m| m.value)
    }

    /// Whether each pose gets its capacity margin and its wrench-closure verdict.
    pub(super) fn measures(&self) -> (bool, bool) {
        (
            self.analysis.margin,
            self.analysis.config.condition == Condition::WrenchClosure,
        )
    }

    /// The capacity margin and the wrench-closure verdict alone (where asked for) at
    /// `position` with the platform at `rotation`, as [`Self::evaluate_at`] gives them:
    /// both `None` at an invalid pose, the margin `None` where it is undefined.
    pub(super) fn measures_at(
        &mut self,
        position: [f64; 3],
        rotation: &Rotation3<f64>,
    ) -> (Option<f64>, Option<Closure>) {
        self.orient(rotation);
        if self.kinematics_for_evaluation(position).is_err() {
            return (None, None);
        }
        let mut rec = PointRecord::blank(position, PointStatus::Feasible);
        self.margin_and_closure(&mut rec);
        (rec.margin, rec.closure)
    }

    /// [`Self::evaluate`] at `position` with the platform at `rotation`.
    pub fn evaluate_at(&mut self, position: [f64; 3], rotation: &Rotation3<f64>) -> PointRecord {
        self.orient(rotation);
        self.evaluate_pose(position)
    }

    /// Evaluates `position` with the platform at `rotation` under the one required
    /// wrench `w` in place of the load cases' (for an analysis of one load case, whose
    /// name the record's notes use): a trajectory's sample, whose motion gives the
    /// wrench. The same evaluation as [`Self::evaluate`] of a point, bit for bit.
    pub fn evaluate_wrench(
        &mut self,
        position: [f64; 3],
        rotation: &Rotation3<f64>,
        w: Vector6<f64>,
    ) -> PointRecord {
        debug_assert_eq!(self.analysis.load_cases.len(), 1);
        self.pose.rotation = *rotation;
        self.wrenches.clear();
        self.wrenches.push(w);
        self.evaluate_pose(position)
    }

    /// Turns the platform to `rotation`: the pose and the required wrenches.
    fn orient(&mut self, rotation: &Rotation3<f64>) {
        let config = self.analysis.config;
        self.pose.rotation = *rotation;
        for (w, case) in self.wrenches.iter_mut().zip(&self.analysis.load_cases) {
            *w = required_wrench(&config.platform, rotation, &config.gravity, case);
        }
    }

    /// Evaluates one position at the platform's current orientation.
    fn evaluate_pose(&mut self, position: [f64; 3]) -> PointRecord {
        let mut rec = PointRecord::blank(position, PointStatus::Feasible);
        if let Err(why) = self.kinematics_for_evaluation(position) {
            rec.status = PointStatus::InvalidPose;
            rec.detail = why.to_string();
            return rec;
        }
        // NB: the margin is for every valid pose, interfering or not.
        self.margin_and_closure(&mut rec);
        if self.analysis.checks_interference() && self.interference(&mut rec) {
            return rec;
        }
        let mut best: Option<SmallVec<[f64; INLINE_CABLES]>> = None;
        let mut error: Option<(usize, String)> = None;
        let mut cable = CableTracker {
            bound: self.bound.map(StiffnessBound::get),
            lengths_bound: self
                .bound
                .filter(|_| self.lengths_pruned)
                .map(StiffnessBound::get_lengths),
            ..CableTracker::default()
        };
        for c in 0..self.wrenches.len() {
            let solve = self.solve_case(c);
            if let Some(r) = solve.recovered_by {
                rec.recoveries[r.index()] += 1;
                // NB: say which solves needed a recovery; a failure's reason replaces it.
                if rec.detail.is_empty() {
                    rec.detail = format!(
                        "{}: recovered by {}",
                        self.analysis.load_cases[c].name,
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
                    if self.analysis.verdict_only {
                        continue;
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
                    // NB: the cause is a second solve; a draw's verdict does not need it.
                    if !self.analysis.verdict_only {
                        rec.cause = self.cause(c);
                    }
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
        // What the winches are commanded includes the encoders' calibrated length error.
        if let Some(c) = rec.cable.as_mut() {
            self.analysis
                .config
                .calibration
                .commanded_lengths(&mut c.unstretched);
        }
        rec
    }

    /// The interference checks at the pose of the last kinematics, into `rec`; true when
    /// they settle the point (`interference`), before any load case is solved.
    fn interference(&self, rec: &mut PointRecord) -> bool {
        let config = self.analysis.config;
        let checks = &config.interference;
        let v = checks.check(&self.pose, &self.geometry, self.analysis.cable_distance);
        rec.min_cable_distance = v.min_cable_distance.map(|m| m.0);
        let Some(hit) = v.hit else {
            return false;
        };
        rec.status = PointStatus::Interference;
        rec.cause = Some(match hit {
            Hit::CableCable { .. } => InfeasibleCause::CableCable,
            Hit::CablePlatform { .. } => InfeasibleCause::CablePlatform,
            Hit::CableObstacle { .. } | Hit::PlatformObstacle { .. } => InfeasibleCause::Obstacle,
        });
        rec.detail = hit.describe(&config.routes, &checks.obstacles, checks.cable_limit);
        true
    }

    /// The capacity margin and wrench closure at the pose of the last kinematics call,
    /// where asked for: measures independent of the tension QP's verdicts, both in the
    /// wrench rows the motion pattern keeps.
    fn margin_and_closure(&mut self, rec: &mut PointRecord) {
        let config = self.analysis.config;
        let scale = config.metrics.moment_scale;
        let rows = config.motion.rows();
        if self.analysis.margin {
            match self.margin.margin_in_rows(
                &self.w_mat,
                rows,
                &config.limits,
                scale,
                &self.wrenches,
            ) {
                Ok(m) => rec.margin = Some(m.value),
                Err(e) => rec.detail = format!("margin: {e}"),
            }
        }
        if config.condition == Condition::WrenchClosure {
            rec.closure = Some(wrench_closure_in_rows(
                &self.w_mat,
                rows,
                scale,
                &config.solver,
                &mut self.margin,
            ));
        }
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
        if !config.cable_law.model().is_elastic() {
            return Ok(());
        }
        let law = &config.cable_law;
        // NB: the pulley frames depend on the pose only: made once per point.
        let frames = tracker
            .frames
            .get_or_insert_with(|| PoseFrames::new(&config.routes, &self.pose));
        let reuse = tracker.last.as_ref().map(|e| (e.axial.as_slice(), &e.k));
        // NB: under a bound, a cable's elongation and model difference are computed
        // only where a proved upper bound reaches the run's largest so far or the
        // point's own (skipping values strictly below either changes no extreme, ties
        // included).
        let pair = self.analysis.model_pair.is_some();
        let thresholds = tracker.lengths_bound.map(|(e, d)| {
            (
                tracker.max_elongation.map_or(e, |m| m.0.max(e)),
                tracker.max_model_difference.map_or(d, |m| m.0.max(d)),
            )
        });
        let mut wanted = thresholds.map(|(e_most, d_most)| {
            move |_: usize, length: f64, x: f64| {
                elongation_bound(length, x) >= e_most
                    || (pair && model_difference_bound(length, x) >= d_most)
            }
        });
        // NB: a case that leaves out every cable gets from `at_frames_if` states that
        // are NaN but for the axial stiffnesses (the log law's E A_c / L, the same for
        // every case), and the K they make: the last case's, bit for bit, or at the
        // point's first case the K of those stiffnesses. Only that K, the compliance
        // and the worst case's bookkeeping are left, so they are done without the
        // states. Not under the catenary (whose states are replaced) nor with the
        // geometric term.
        let left_out = match thresholds {
            Some((e_most, d_most)) => {
                self.analysis.catenary.is_none()
                    && config.cable.model != TensionModel::Catenary
                    && self.analysis.geometric_stiffness == GeometricStiffness::Exclude
                    && all_left_out(
                        law,
                        &self.geometry,
                        &self.t,
                        tracker.last.as_ref().map(|e| e.axial.as_slice()),
                        (e_most, d_most, pair),
                    )
            }
            None => false,
        };
        if left_out {
            if tracker.last.is_none() {
                // NB: all_left_out checked these quotients, the states' stiffnesses.
                let ea = law.axial_rigidity().unwrap_or(f64::NAN);
                let axial: SmallVec<[f64; INLINE_CABLES]> =
                    self.geometry.iter().map(|g| ea / g.length).collect();
                let mut k = CableResponse::stiffness_at_frames(
                    &config.routes,
                    frames,
                    &self.geometry,
                    &self.t,
                    GeometricStiffness::Exclude,
                    |i| axial[i],
                )?;
                config.motion.restrict_stiffness(&mut k);
                // NB: no earlier K at this point: none for the worst case to keep.
                tracker.last = Some(StiffnessEntry::new(k, axial));
            }
            tracker.pruned = true;
            tracker.difference_pruned |= pair;
            track_compliance(
                tracker,
                &config.motion.restrict_wrench(&self.wrenches[c]),
                c,
            );
            if worst {
                // NB: its response is `last`'s stiffness with every state left out,
                // which under a bound `finish` does not read: not built.
                tracker.worst_left_out = true;
                tracker.worst_is_last = true;
                tracker.worst_entry = None;
                tracker.worst_catenary = None;
            }
            return Ok(());
        }
        let Some(mut resp) = CableResponse::at_frames_if(
            law,
            &config.routes,
            frames,
            &self.geometry,
            &self.t,
            self.analysis.geometric_stiffness,
            reuse,
            wanted
                .as_mut()
                .map(|f| f as &mut dyn FnMut(usize, f64, f64) -> bool),
        )?
        else {
            return Ok(());
        };
        // NB: the stiffness of the coordinates the motion keeps (idempotent, so a K
        // reused from `last` is unchanged).
        config.motion.restrict_stiffness(&mut resp.stiffness);
        let mut catenary = None;
        if self.analysis.catenary.is_some() {
            // NB: the commanded lengths are the catenaries'; the stiffness stays the
            // straight linear cable's (docs/model.md 10 gives no catenary stiffness).
            let cables = self.catenary.as_ref().map_err(Clone::clone)?;
            for ((s, cat), g) in resp.states.iter_mut().zip(cables).zip(&self.geometry) {
                s.unstretched_length = cat.unstretched_length;
                s.elongation = g.length - cat.unstretched_length;
            }
            catenary = Some(CatenaryColumns {
                pulley_tension: cables.iter().map(|c| c.state.pulley_tension).collect(),
                sag: cables.iter().map(|c| c.state.sag).collect(),
            });
        } else if config.cable.model == TensionModel::Catenary {
            // A weightless catenary is straight: no sag, one tension along it.
            catenary = Some(CatenaryColumns {
                pulley_tension: self.t.clone(),
                sag: vec![0.0; self.t.len()],
            });
        }
        for (i, s) in resp.states.iter().enumerate() {
            // NB: NaN: left out, proved below the largest so far.
            if s.unstretched_length.is_nan() {
                tracker.pruned = true;
                tracker.difference_pruned |= pair;
                continue;
            }
            if tracker.max_elongation.is_none_or(|m| s.elongation > m.0) {
                tracker.max_elongation = Some((s.elongation, i, c));
            }
        }
        if let Some((lin, log)) = &self.analysis.model_pair {
            // NB: where the config's law is one of the pair, its unstretched lengths
            // are the states' (the same function of the same numbers); not under the
            // catenary, whose states now hold the catenaries' lengths.
            let straight = config.cable.model != TensionModel::Catenary;
            let same_lin = straight && config.cable_law == *lin;
            let same_log = straight && config.cable_law == *log;
            for (i, g) in self.geometry.iter().enumerate() {
                let own = resp.states[i].unstretched_length;
                if own.is_nan() {
                    continue;
                }
                let l_lin = if same_lin {
                    Ok(Some(own))
                } else {
                    lin.unstretched_length(g.length, self.t[i])
                };
                let l_log = if same_log {
                    Ok(Some(own))
                } else {
                    log.unstretched_length(g.length, self.t[i])
                };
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
        let w = &config.motion.restrict_wrench(&self.wrenches[c]);
        // NB: under the log law (k = E A_c / L) K does not depend on the tensions, so
        // every load case has the same K: decompose it once, bit for bit the same.
        // NB: the decomposition stays in `last`, not copied per case: the worst case
        // borrows it there until a case with another K replaces it.
        if !matches!(&tracker.last, Some(e) if same_matrix(&e.k, k)) {
            let axial = resp.states.iter().map(|s| s.axial_stiffness).collect();
            let old = tracker.last.replace(StiffnessEntry::new(*k, axial));
            if tracker.worst_is_last {
                tracker.worst_is_last = false;
                tracker.worst_entry = old;
            }
        }
        track_compliance(tracker, w, c);
        if worst {
            tracker.worst = Some(resp);
            tracker.worst_left_out = false;
            tracker.worst_is_last = true;
            tracker.worst_entry = None;
            tracker.worst_catenary = catenary;
        }
        Ok(())
    }
}

/// Whether every cable of a load case with tensions `t` under the log law is left out
/// by `track_cable`'s predicate (elongation bound at least `e_most`, or with `pair`
/// the model-difference bound at least `d_most`; [`CableLaw::state_if`]), with a
/// finite axial stiffness `E A_c / L`; `axial`, where given, holds these stiffnesses
/// of the same cables (the point's first K was made from them). Then the case's
/// response is the states left out and the stiffness made from them. A sufficient test, for
/// one case at once: `elongation_bound` is a non-decreasing function of the rounded
/// `L x`, so its largest over the cables decides the elongations exactly;
/// `model_difference_bound` is non-decreasing in `L` and in `|x|`, so at the largest
/// of each it bounds every cable's. `false` where any cable might be kept (or its
/// state might fail, as `state_if` decides it).
fn all_left_out(
    law: &CableLaw,
    geometry: &[CableGeometry],
    t: &[f64],
    axial: Option<&[f64]>,
    (e_most, d_most, pair): (f64, f64, bool),
) -> bool {
    let Some(ea) = law.axial_rigidity() else {
        return false;
    };
    let n = geometry.len();
    if law.model() != TensionModel::Log || t.len() != n || axial.is_some_and(|a| a.len() != n) {
        return false;
    }
    let t0 = law.reference_tension();
    let (mut lx_most, mut a_most, mut length_most) = (f64::NEG_INFINITY, 0.0f64, 0.0f64);
    for (i, (g, &ti)) in geometry.iter().zip(t).enumerate() {
        let length = g.length;
        // NB: state_if's tests: a finite tension, a length in [1e-100, 1e100] (so
        // finite and positive), a strain of at most 1/2 (so finite); its strain, and
        // its stiffness E A_c / L under the log law, are these to the bit.
        let x = (ti - t0) / ea;
        if !(ti.is_finite() && (1e-100..=1e100).contains(&length) && x.abs() <= 0.5) {
            return false;
        }
        // NB: given, each stiffness is this quotient of the same numbers, made at the
        // point's first K: not divided again.
        match axial {
            Some(a) => debug_assert_eq!(a[i].to_bits(), (ea / length).to_bits()),
            None if !(ea / length).is_finite() => return false,
            None => {}
        }
        // NB: every value is finite here: plain comparisons serve as max.
        let lx = length * x;
        if lx > lx_most {
            lx_most = lx;
        }
        if x.abs() > a_most {
            a_most = x.abs();
        }
        if length > length_most {
            length_most = length;
        }
    }
    // NB: elongation_bound(L, x) is f(L x) rounded: the same f of the largest L x.
    let kept = elongation_bound(1.0, lx_most) >= e_most
        || (pair && model_difference_bound(length_most, a_most) >= d_most);
    !kept
}

/// Updates the point's largest compliance displacement with load case `c`, whose
/// wrench is `w`, at the stiffness in `tracker.last`.
fn track_compliance(tracker: &mut CableTracker, w: &Vector6<f64>, c: usize) {
    let bound = tracker.bound;
    let Some(entry) = tracker.last.as_mut() else {
        return;
    };
    // Skipped where a Cholesky solve proves it below the run's largest so far.
    let skip = match bound {
        Some((smallest, largest)) if largest > 0.0 && entry.symmetric => entry
            .precheck(smallest)
            .is_some_and(|p| p.below(w, largest)),
        _ => false,
    };
    if skip {
        return;
    }
    let k = entry.k;
    let dx = match entry.eigen() {
        Some(e) => e.compliance(&k, w, DEFAULT_SINGULAR_TOLERANCE),
        None => compliance_displacement(&k, w, DEFAULT_SINGULAR_TOLERANCE),
    };
    if let Some(d) = dx.map(|x| x.fixed_rows::<3>(0).norm()) {
        if tracker.max_compliance.is_none_or(|m| d > m.0) {
            tracker.max_compliance = Some((d, c));
        }
    }
}

/// One platform stiffness of a point, with its eigen-decomposition once made and what
/// Cholesky factorisations proved of its eigenvalues.
struct StiffnessEntry {
    k: Matrix6<f64>,
    /// The axial stiffnesses `K` was made from.
    axial: SmallVec<[f64; INLINE_CABLES]>,
    symmetric: bool,
    /// The Frobenius norm of `K`, for its proofs.
    norm: f64,
    /// `None` until made; then `None` inside for a non-symmetric or non-finite `K`.
    eig: Option<Option<StiffnessEigen>>,
    /// The same for the compliance's Cholesky precheck.
    precheck: Option<Option<CompliancePrecheck>>,
    /// Every eigenvalue is proved above this ...
    above: f64,
    /// ... and a proof failed at this.
    failed: f64,
}

impl StiffnessEntry {
    fn new(k: Matrix6<f64>, axial: SmallVec<[f64; INLINE_CABLES]>) -> Self {
        StiffnessEntry {
            symmetric: same_matrix(&k, &k.transpose()),
            norm: k.norm(),
            k,
            axial,
            eig: None,
            precheck: None,
            above: f64::NEG_INFINITY,
            failed: f64::INFINITY,
        }
    }

    /// The decomposition of a symmetric `K`, made on first use.
    fn eigen(&mut self) -> Option<&StiffnessEigen> {
        let (k, symmetric) = (&self.k, self.symmetric);
        self.eig
            .get_or_insert_with(|| {
                if symmetric {
                    StiffnessEigen::new(k)
                } else {
                    None
                }
            })
            .as_ref()
    }

    /// The compliance's precheck, made on first use. `smallest` is the run's smallest
    /// `k_min` so far: where it is above the precheck's floor, its proof (which
    /// [`CableTracker::finish`] needs at the worst case anyway) serves the precheck too.
    fn precheck(&mut self, smallest: f64) -> Option<&CompliancePrecheck> {
        if self.precheck.is_none() {
            // NB: only a finite smallest can be proved; past a failed proof, the
            // precheck proves its own floor.
            let floor = CompliancePrecheck::floor_of_norm(self.norm);
            let proved = smallest.is_finite() && smallest >= floor && self.proves_above(smallest);
            self.precheck = Some(if self.symmetric {
                CompliancePrecheck::of_symmetric(&self.k, self.norm, proved)
            } else {
                None
            });
        }
        self.precheck.as_ref().and_then(Option::as_ref)
    }

    /// Whether every eigenvalue is proved above `s` ([`eigenvalues_above`]).
    fn proves_above(&mut self, s: f64) -> bool {
        if s <= self.above {
            return true;
        }
        // NB: a larger s than one that failed would fail too.
        if s >= self.failed {
            return false;
        }
        let proved = if self.symmetric {
            symmetric_eigenvalues_above(&self.k, self.norm, s)
        } else {
            eigenvalues_above(&self.k, s)
        };
        if proved {
            self.above = s;
        } else {
            self.failed = s;
        }
        proved
    }
}

/// The cable response of one point, gathered over its load cases.
#[derive(Default)]
struct CableTracker {
    worst: Option<CableResponse>,
    /// The worst case's stiffness, when it is not the one in `last`.
    worst_entry: Option<StiffnessEntry>,
    /// The worst case's catenary figures, under the catenary model.
    worst_catenary: Option<CatenaryColumns>,
    /// The last case's stiffness, for the next case with the same.
    last: Option<StiffnessEntry>,
    /// Whether the worst case's stiffness is the one in `last`.
    worst_is_last: bool,
    /// Whether the worst case left out every cable's state (then `worst` is stale and
    /// its stiffness is the one in `last`).
    worst_left_out: bool,
    max_elongation: Option<(f64, usize, usize)>,
    max_model_difference: Option<(f64, usize, usize)>,
    max_compliance: Option<(f64, usize)>,
    /// The run's smallest `k_min` and largest compliance so far, when the point needs
    /// only to be compared with them.
    bound: Option<(f64, f64)>,
    /// The pose's pulley frames, made at the first case.
    frames: Option<PoseFrames>,
    /// The run's largest elongation and model difference so far, under a bound.
    lengths_bound: Option<(f64, f64)>,
    /// Whether some cable's elongation was left out ...
    pruned: bool,
    /// ... and its model difference with it.
    difference_pruned: bool,
}

/// `a == b`, entry by entry (as `Matrix6`'s `==`) over the contiguous storage.
fn same_matrix(a: &Matrix6<f64>, b: &Matrix6<f64>) -> bool {
    a.as_slice() == b.as_slice()
}

impl CableTracker {
    // NB: by reference: the tracker is a few kilobytes, not moved for every point.
    fn finish(&mut self) -> Option<CablePoint> {
        if self.worst.is_none() && !self.worst_left_out {
            return None;
        }
        let mut entry = if self.worst_is_last {
            self.last.as_mut()
        } else {
            self.worst_entry.as_mut()
        };
        // NB: a worst case left out has the stiffness in `last`.
        let worst = self.worst.as_ref().filter(|_| !self.worst_left_out);
        // NB: not decomposed yet only under a bound; skipped where K - k I is proved
        // positive definite for the run's smallest k so far.
        let proved = match (&mut entry, self.bound) {
            (Some(e), Some((smallest, _))) if e.eig.is_none() => e.proves_above(smallest),
            _ => false,
        };
        let (k_min, dir) = if proved {
            (f64::INFINITY, [0.0; 6])
        } else {
            let eig = match entry {
                Some(e) => match e.eigen() {
                    Some(eig) => eig.smallest(),
                    None => smallest_eigen(worst.map_or(&e.k, |w| &w.stiffness))?,
                },
                None => smallest_eigen(&worst?.stiffness)?,
            };
            let mut dir = [0.0; 6];
            dir.copy_from_slice(eig.vector.as_slice());
            (eig.value, dir)
        };
        // NB: under a bound only the summary's figures are written: no per-cable vectors.
        let column = |f: fn(&crate::cable::CableState) -> f64| -> Vec<f64> {
            match worst {
                Some(w) if self.bound.is_none() => w.states.iter().map(f).collect(),
                _ => Vec::new(),
            }
        };
        // NB: -inf where every value was left out: it cannot be the run's largest.
        let left_out = (f64::NEG_INFINITY, 0, 0);
        let max_elongation = match self.max_elongation {
            Some(m) => m,
            None if self.pruned => left_out,
            None => return None,
        };
        let max_model_difference = match self.max_model_difference {
            Some(m) => m,
            None if self.difference_pruned => left_out,
            None => (0.0, 0, 0),
        };
        Some(CablePoint {
            unstretched: column(|s| s.unstretched_length),
            elongation: column(|s| s.elongation),
            axial_stiffness: column(|s| s.axial_stiffness),
            k_min,
            k_min_direction: dir,
            max_elongation,
            max_model_difference,
            max_compliance: self.max_compliance,
            catenary: self.worst_catenary.take(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point mass `m` under four cables from pulleys at `(+-1, +-1, 1)`: at the origin
    /// each cable leaves at 54.7 degrees from the horizontal and, by symmetry, the
    /// minimum-norm tensions are equal, `t = m g sqrt(3) / 4`.
    fn point_mass(mass: f64, tension_max: f64) -> Config {
        let src = format!(
            r#"
gravity = [0.0, 0.0, -9.81]
cables = [
  {{ name = "C1", pulley = [1.0, 1.0, 1.0], anchor = [0.0, 0.0, 0.0] }},
  {{ name = "C2", pulley = [-1.0, 1.0, 1.0], anchor = [0.0, 0.0, 0.0] }},
  {{ name = "C3", pulley = [-1.0, -1.0, 1.0], anchor = [0.0, 0.0, 0.0] }},
  {{ name = "C4", pulley = [1.0, -1.0, 1.0], anchor = [0.0, 0.0, 0.0] }},
]
[platform]
mass = {mass:?}
inertia = [0.01, 0.01, 0.01]
com = [0.0, 0.0, 0.0]
[cable]
diameter = 0.004
tension_min = 0.0
tension_max = {tension_max:?}
"#
        );
        Config::from_str_with_sets(&src, "point-mass.toml", &[]).unwrap()
    }

    #[test]
    fn point_mass_on_symmetric_cables_shares_its_weight_equally() {
        let config = point_mass(2.0, 1000.0);
        let analysis = Analysis::new(&config);
        let rec = analysis.evaluator().evaluate([0.0, 0.0, 0.0]);
        assert_eq!(rec.status, PointStatus::Feasible, "{}", rec.detail);
        let t = 2.0 * 9.81 * 3f64.sqrt() / 4.0;
        assert_eq!(rec.tensions.len(), 4);
        for &ti in &rec.tensions {
            assert!((ti - t).abs() <= 1e-9 * t, "{ti} against {t}");
        }
        assert!((rec.max_tension - t).abs() <= 1e-9 * t);
        assert!((rec.min_tension - t).abs() <= 1e-9 * t);
        assert_eq!(
            (rec.worst_case, rec.failed_case, rec.cause),
            (0, None, None)
        );
    }

    #[test]
    fn point_mass_beyond_tension_max_is_infeasible_by_tension_max() {
        // 10 % below the tension the weight needs: a stronger cable would do.
        let t = 2.0 * 9.81 * 3f64.sqrt() / 4.0;
        let config = point_mass(2.0, 0.9 * t);
        let rec = Analysis::new(&config).evaluator().evaluate([0.0, 0.0, 0.0]);
        assert_eq!(rec.status, PointStatus::Infeasible);
        assert_eq!(rec.failed_case, Some(0));
        assert_eq!(rec.cause, Some(InfeasibleCause::TensionMax));
        assert!(rec.tensions.is_empty());
    }

    #[test]
    fn point_mass_falling_faster_than_gravity_is_infeasible_by_tension_min() {
        // Accelerating downwards at 2 g, faster than a fall: the cables would have to push.
        let config = point_mass(2.0, 1000.0);
        let up = crate::config::acceleration_case(Vector3::new(0.0, 0.0, -2.0 * 9.81));
        let analysis = Analysis::new(&config).with_load_cases(vec![up]);
        let rec = analysis.evaluator().evaluate([0.0, 0.0, 0.0]);
        assert_eq!(rec.status, PointStatus::Infeasible);
        assert_eq!(rec.cause, Some(InfeasibleCause::TensionMin));
    }

    #[test]
    fn anchor_on_a_pulley_is_an_invalid_pose_naming_the_cable() {
        let config = point_mass(2.0, 1000.0);
        let rec = Analysis::new(&config)
            .evaluator()
            .evaluate([-1.0, 1.0, 1.0]);
        assert_eq!(rec.status, PointStatus::InvalidPose);
        assert!(rec.detail.starts_with("cable C2: "), "{}", rec.detail);
    }

    #[test]
    fn other_load_cases_leave_the_config_alone() {
        let config = point_mass(2.0, 1000.0);
        let canonical = config.canonical.clone();
        let a = Vector3::new(3.0, 0.0, 0.0);
        let analysis =
            Analysis::new(&config).with_load_cases(vec![crate::config::acceleration_case(a)]);
        assert_eq!(analysis.load_cases()[0].name, "accel[3,0,0]");
        assert_eq!(analysis.wrenches.len(), 1);
        // The required force is m (a - g).
        let w = analysis.wrenches[0];
        assert!(
            (w[0] - 6.0).abs() < 1e-12 && (w[2] - 2.0 * 9.81).abs() < 1e-12,
            "{w}"
        );
        assert_eq!(config.load_cases.len(), 1);
        assert_eq!(config.load_cases[0].name, "static");
        assert_eq!(config.canonical, canonical);
    }

    /// The stiffness figures of a point are its worst case's, bit for bit, whatever
    /// cases come after it, and the compliance is the largest over the cases: under the
    /// linear law K changes with the tensions, so the cases here have different K.
    #[test]
    fn cable_figures_follow_the_worst_case_across_load_cases() {
        let config = Config::load(
            "configs/paper.toml".as_ref(),
            &["cable.model=linear".into()],
        )
        .unwrap();
        let case = |x: f64| crate::config::acceleration_case(Vector3::new(x, 0.0, 0.0));
        let p = [0.0, 0.0, 0.3];
        let alone = |x: f64| {
            let rec = Analysis::new(&config)
                .with_load_cases(vec![case(x)])
                .evaluator()
                .evaluate(p);
            assert_eq!(rec.status, PointStatus::Feasible, "{}", rec.detail);
            rec.cable.unwrap()
        };
        // Worst first, then a lighter case; lighter first, then the worst, then another.
        for xs in [vec![3.0, 0.5], vec![0.5, 3.0, 1.0], vec![1.0, 0.5, 3.0]] {
            let rec = Analysis::new(&config)
                .with_load_cases(xs.iter().map(|&x| case(x)).collect())
                .evaluator()
                .evaluate(p);
            assert_eq!(rec.status, PointStatus::Feasible, "{}", rec.detail);
            let worst = xs[rec.worst_case];
            assert_eq!(worst, 3.0, "{xs:?}");
            let cp = rec.cable.unwrap();
            let w = alone(worst);
            assert_eq!(cp.k_min.to_bits(), w.k_min.to_bits(), "{xs:?}");
            assert_eq!(cp.k_min_direction, w.k_min_direction, "{xs:?}");
            assert_eq!(cp.unstretched, w.unstretched, "{xs:?}");
            let (d, c) = cp.max_compliance.unwrap();
            let largest = xs
                .iter()
                .map(|&x| alone(x).max_compliance.unwrap().0)
                .fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(d.to_bits(), largest.to_bits(), "{xs:?}");
            assert_eq!(
                alone(xs[c]).max_compliance.unwrap().0.to_bits(),
                d.to_bits()
            );
        }
    }

    /// A straight cable of geometric length `length`, for the pruning tests.
    fn cable_of_length(length: f64) -> CableGeometry {
        CableGeometry {
            free_length: length,
            wrap_angle: 0.0,
            length,
            unit: Vector3::z(),
            tangent_point: Vector3::zeros(),
            pulley_centre: Vector3::zeros(),
        }
    }

    /// Whether `state_if` leaves out cable `length` at tension `t` under `track_cable`'s
    /// predicate, with the stiffness `E A_c / L`: `all_left_out`'s claim, cable by cable.
    fn state_if_leaves_out(
        law: &CableLaw,
        length: f64,
        t: f64,
        (e_most, d_most, pair): (f64, f64, bool),
    ) -> bool {
        let ea = law.axial_rigidity().unwrap();
        let wanted = |x: f64| {
            elongation_bound(length, x) >= e_most
                || (pair && model_difference_bound(length, x) >= d_most)
        };
        matches!(
            law.state_if(length, t, wanted),
            Ok(Some((s, true))) if s.axial_stiffness.to_bits() == (ea / length).to_bits()
        )
    }

    /// The cases `all_left_out` must refuse, one cable at a time, and the one it takes.
    #[test]
    fn all_left_out_refuses_what_state_if_keeps() {
        let law = CableLaw::new(TensionModel::Log, 75e9, 6e-3, 40.0).unwrap();
        let ea = law.axial_rigidity().unwrap();
        let lengths = [0.8, 1.1, 1.3];
        let geometry: Vec<_> = lengths.iter().map(|&l| cable_of_length(l)).collect();
        let axial: Vec<f64> = lengths.iter().map(|l| ea / l).collect();
        let t = [100.0, 250.0, 60.0];
        let limits = (1e-3, 1e-6, true);
        assert!(t
            .iter()
            .zip(&lengths)
            .all(|(&t, &l)| state_if_leaves_out(&law, l, t, limits)));
        assert!(all_left_out(&law, &geometry, &t, Some(&axial), limits));
        assert!(all_left_out(&law, &geometry, &t, None, limits));
        // One cable above the elongation threshold, or its model difference.
        let big = [100.0, 250.0, 40.0 + 2e-3 * ea];
        assert!(!all_left_out(&law, &geometry, &big, None, limits));
        assert!(!all_left_out(
            &law,
            &geometry,
            &t,
            None,
            (f64::NEG_INFINITY, 1e-6, false)
        ));
        assert!(!all_left_out(&law, &geometry, &t, None, (1e-3, 0.0, true)));
        // A tension or a strain state_if refuses to leave out, another law.
        for bad in [f64::NAN, f64::INFINITY, 40.0 + 0.6 * ea] {
            let tb = [100.0, bad, 60.0];
            assert!(!state_if_leaves_out(&law, 1.1, bad, limits));
            assert!(!all_left_out(&law, &geometry, &tb, None, limits));
        }
        let linear = CableLaw::new(TensionModel::Linear, 75e9, 6e-3, 40.0).unwrap();
        assert!(!all_left_out(&linear, &geometry, &t, None, limits));
        // Lengths state_if does not leave out.
        for l in [0.0, 1e-101, f64::NAN] {
            let g = [
                cable_of_length(0.8),
                cable_of_length(l),
                cable_of_length(1.3),
            ];
            assert!(!all_left_out(&law, &g, &t, None, limits));
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(5000))]

        /// Random cases of 1 to 8 cables: `all_left_out` is sufficient (every cable is
        /// one `state_if` leaves out, with the stiffness given) and, without a model
        /// pair, exact.
        #[test]
        fn all_left_out_agrees_with_state_if(
            cables in proptest::collection::vec((-2.0..1.5f64, -7.0..-0.2f64, proptest::bool::ANY), 1..9),
            t0 in -50.0..500.0f64,
            log_e in -7.0..0.0f64,
            log_d in -12.0..-3.0f64,
            pair: bool,
            given: bool,
        ) {
            let law = CableLaw::new(TensionModel::Log, 75e9, 6e-3, t0).unwrap();
            let ea = law.axial_rigidity().unwrap();
            let lengths: Vec<f64> = cables.iter().map(|c| 10f64.powf(c.0)).collect();
            let t: Vec<f64> = cables
                .iter()
                .map(|&(_, u, negative)| t0 + if negative { -1.0 } else { 1.0 } * 10f64.powf(u) * ea)
                .collect();
            let limits = (10f64.powf(log_e), 10f64.powf(log_d), pair);
            let geometry: Vec<_> = lengths.iter().map(|&l| cable_of_length(l)).collect();
            let axial: Vec<f64> = lengths.iter().map(|l| ea / l).collect();
            let every = lengths
                .iter()
                .zip(&t)
                .all(|(&l, &t)| state_if_leaves_out(&law, l, t, limits));
            let got = all_left_out(&law, &geometry, &t, given.then_some(&axial[..]), limits);
            proptest::prop_assert!(!got || every);
            if !pair {
                proptest::prop_assert_eq!(got, every);
            }
        }
    }
}
