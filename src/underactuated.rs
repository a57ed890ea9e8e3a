//! Under-actuated statics (docs/model.md 11): a robot of m < 6 cables commands m pose
//! coordinates and the other 6 - m angles settle where the platform is in equilibrium.
//!
//! Commanded: the position, and for 4 cables the yaw, for 5 the yaw and the pitch (the
//! config's `platform.orientation` gives them). Free: the remaining angles of
//! `R = Rz(yaw) Ry(pitch) Rx(roll)`. At a commanded position the unknowns are the m
//! tensions and the 6 - m free angles, the equations the 6 rows of
//! `W(R) t = w_req(R)` (docs/model.md 3-4; the weight's moment turns with the centre of
//! mass). A point mass (every anchor at the centre of mass, or `motion = "3T"`) with
//! 3 cables has no free angle: `W t = w` is a 3 x 3 system.
//!
//! The solve is Newton's method on all 6 unknowns at once, with a backtracking line
//! search on the residual norm, from the config's orientation and then a few other
//! starts. The Jacobian's tension columns are `W` itself; its angle columns are central
//! differences of the residual (the residual itself is exact, so the iteration still
//! converges to rounding).
//!
//! Which equilibrium: a platform can have several (a top-heavy one can also hang
//! flipped over, and with straight cables nothing stops it). The one reported is the
//! first with taut cables and stable found from the starts in order, the configured
//! orientation first and then small offsets of it; failing that, the first found. It
//! is the equilibrium near the configured orientation, not necessarily the one a real
//! robot reaches from its history.
//!
//! Interference: the checks of `[interference]`, `[platform.shape]` and `[[obstacles]]`
//! are made at the pose the platform settles in (its cables and platform there); an
//! equilibrium that interferes is reported as such, whatever its tensions.
//!
//! Stability: with the cable lengths held, the platform can move only along the null
//! space `N` of `W^T` (`dL = -W^T dpose`, docs/model.md 2-3). The equilibrium is stable when
//! `N^T K N` is positive definite, with `K` the stiffness at constant tension (the
//! geometric term `K_g` of [`crate::cable::stiffness`]) plus that of the weight, whose
//! moment `(R c) x m g` turns with the platform: `K_w = -[m g]x [R c]x` in the rotation
//! block. The elastic term `W diag(k) W^T` vanishes on `N`.

use crate::cable::stiffness::{geometric_stiffness, CableStiffnessInput, PulleySwivel};
use crate::config::Config;
use crate::kinematics::{structure_matrix, CableGeometry, CableRoute, Pose};
use crate::wrench::{required_wrench, LoadCase};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Rotation3, SymmetricEigen, Vector3};

/// Newton iterations per start.
pub const MAX_ITERATIONS: usize = 60;

/// Convergence: `|W t - w_req| <= RESIDUAL_TOLERANCE * |w_req|` (force in N, moment
/// in N m, one Euclidean norm).
pub const RESIDUAL_TOLERANCE: f64 = 1e-10;

/// Step of the central differences in the free angles (rad).
const ANGLE_STEP: f64 = 1e-6;

/// What the analysis solves for a config, if it is under-actuated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A rigid body (6 wrench rows) with `m` in 3..=5 cables: `6 - m` free angles.
    RigidBody {
        /// Number of free angles, `6 - m`.
        free: usize,
    },
    /// A point mass (3 force rows) held by exactly 3 cables: no free angle.
    PointMass,
}

impl Kind {
    /// The kind of under-actuated problem `config` poses, or `None` when the ordinary
    /// wrench-feasible analysis applies (6 or more cables, a redundant point mass, a
    /// planar motion pattern) or no geometrico-static problem is posed (fewer than 3
    /// cables).
    pub fn of(config: &Config) -> Option<Kind> {
        use crate::motion::MotionPattern;
        let m = config.cable_count();
        match config.motion {
            MotionPattern::ThreeT => (m == 3).then_some(Kind::PointMass),
            MotionPattern::SixD if is_point_mass(config) => (m == 3).then_some(Kind::PointMass),
            // NB: lazily: `6 - m` underflows for more than six cables.
            MotionPattern::SixD => (3..6).contains(&m).then(|| Kind::RigidBody { free: 6 - m }),
            _ => None,
        }
    }

    /// The names of the free angles, in the order they are solved for.
    pub fn free_angles(self) -> &'static [&'static str] {
        match self {
            Kind::RigidBody { free: 1 } => &["roll"],
            Kind::RigidBody { free: 2 } => &["roll", "pitch"],
            Kind::RigidBody { .. } => &["roll", "pitch", "yaw"],
            Kind::PointMass => &[],
        }
    }
}

/// Every anchor at one point, and the centre of mass there too: moments vanish.
pub fn is_point_mass(config: &Config) -> bool {
    let Some(first) = config.routes.first().map(|r| r.anchor) else {
        return false;
    };
    // NB: a tolerance relative to the frame's size: anchors given as the same numbers
    // coincide exactly, a real platform's differ by millimetres.
    let scale = config
        .routes
        .iter()
        .map(|r| r.pulley.point.norm().max(r.anchor.norm()))
        .fold(1.0, f64::max);
    config
        .routes
        .iter()
        .all(|r| (r.anchor - first).norm() <= 1e-9 * scale)
        && (config.platform.com - first).norm() <= 1e-9 * scale
}

/// How one position came out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Equilibrium found, tensions within the limits, stable.
    Feasible,
    /// Equilibrium found, but some tension is below `tension_min` (a cable would go
    /// slack: the platform does not hang there).
    TensionMin,
    /// Equilibrium found, but some tension is above `tension_max`.
    TensionMax,
    /// Equilibrium found with tensions within the limits, but unstable.
    Unstable,
    /// No equilibrium found from any start.
    NoEquilibrium,
    /// The pose is invalid for some cable (docs/model.md 2).
    InvalidPose,
    /// Equilibrium found, but at the pose it reaches a cable comes too close to another,
    /// passes through the platform or an obstacle, or the platform overlaps an obstacle
    /// (`[interference]`, `[platform.shape]`, `[[obstacles]]`): the cause says which.
    Interference(crate::workspace::InfeasibleCause),
}

impl Outcome {
    /// The name written in the `cause` column (empty for a feasible point).
    pub fn cause(self) -> &'static str {
        match self {
            Outcome::Feasible => "",
            Outcome::TensionMin => "tension_min",
            Outcome::TensionMax => "tension_max",
            Outcome::Unstable => "unstable",
            Outcome::NoEquilibrium => "no_equilibrium",
            Outcome::InvalidPose => "invalid_pose",
            Outcome::Interference(cause) => cause.name(),
        }
    }

    /// The voxel-map status: `feasible`, `infeasible` (tension limits, unstable),
    /// `solver_error` (no equilibrium), `invalid_pose` or `interference`, so that every
    /// reader of voxel maps reads these too.
    pub fn status(self) -> crate::workspace::PointStatus {
        use crate::workspace::PointStatus as S;
        match self {
            Outcome::Feasible => S::Feasible,
            Outcome::TensionMin | Outcome::TensionMax | Outcome::Unstable => S::Infeasible,
            Outcome::NoEquilibrium => S::SolverError,
            Outcome::InvalidPose => S::InvalidPose,
            Outcome::Interference(_) => S::Interference,
        }
    }
}

/// The equilibrium at one commanded position.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// The commanded position (m).
    pub position: [f64; 3],
    /// What came out.
    pub outcome: Outcome,
    /// Roll, pitch, yaw reached (rad), each in `(-pi, pi]`; the commanded ones as
    /// configured. The last iterate when no equilibrium was found.
    pub rpy: [f64; 3],
    /// Cable tensions (N), config order.
    pub tensions: Vec<f64>,
    /// Cable lengths that command the pose (m): the geometric lengths (docs/model.md 2) of
    /// rigid cables, the unstretched ones of elastic cables (docs/model.md 6), each as its
    /// encoder reads it under the config's length calibration (`length_offset`,
    /// `length_scale`, `length_poly`); empty without an equilibrium.
    pub lengths: Vec<f64>,
    /// `|W t - w_req|` at the solution (N and N m).
    pub residual: f64,
    /// Newton iterations over all starts.
    pub iterations: usize,
    /// Whether `N^T K N` is positive definite (`None` without an equilibrium).
    pub stable: Option<bool>,
    /// Its smallest eigenvalue, `N` orthonormal in (m, rad) coordinates; `None` where
    /// there is no free direction or no equilibrium.
    pub stiffness_min: Option<f64>,
    /// What went wrong (`no_equilibrium`, `invalid_pose`, what interferes), or a note on
    /// the tensions.
    pub detail: String,
}

impl Equilibrium {
    /// The largest tension, 0 without cables.
    pub fn max_tension(&self) -> f64 {
        self.tensions.iter().copied().fold(0.0, f64::max)
    }
}

/// `W` and `w_req` on the balanced rows, and every cable's geometry.
type System = (DMatrix<f64>, DVector<f64>, Vec<CableGeometry>);

/// The under-actuated problem of a config, ready to solve at positions.
#[derive(Debug, Clone)]
pub struct Statics<'a> {
    config: &'a Config,
    kind: Kind,
    case: LoadCase,
    /// The wrench rows balanced: all 6, or the 3 force rows of a point mass.
    rows: &'static [usize],
}

/// Starting offsets (rad) of the free angles tried after the configured orientation.
const STARTS: [[f64; 3]; 7] = [
    [0.0, 0.0, 0.0],
    [0.3, 0.0, 0.0],
    [-0.3, 0.0, 0.0],
    [0.0, 0.3, 0.0],
    [0.0, -0.3, 0.0],
    [0.0, 0.0, 0.5],
    [0.0, 0.0, -0.5],
];

impl<'a> Statics<'a> {
    /// The problem of `config`, or `None` when it is not under-actuated ([`Kind::of`]).
    /// The load is the static one: the weight and no external wrench.
    pub fn new(config: &'a Config) -> Option<Self> {
        let kind = Kind::of(config)?;
        Some(Statics {
            config,
            kind,
            case: LoadCase::acceleration("static", Vector3::zeros()),
            rows: match kind {
                Kind::RigidBody { .. } => &[0, 1, 2, 3, 4, 5],
                Kind::PointMass => &[0, 1, 2],
            },
        })
    }

    /// What is solved.
    pub fn kind(&self) -> Kind {
        self.kind
    }

    /// The rotation for the free angles `phi`, the others those of `base`.
    fn rotation(&self, base: &[f64; 3], phi: &[f64]) -> Rotation3<f64> {
        let mut rpy = *base;
        rpy[..phi.len()].copy_from_slice(phi);
        Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2])
    }

    /// `W(R)` and `w_req(R)` on the balanced rows, with the cable geometry.
    fn system(&self, position: &Vector3<f64>, rotation: &Rotation3<f64>) -> Result<System, String> {
        let m = self.config.cable_count();
        let pose = Pose {
            position: *position,
            rotation: *rotation,
        };
        let mut w = DMatrix::zeros(6, m);
        let mut geometry = Vec::with_capacity(m);
        structure_matrix(&self.config.routes, &pose, &mut w, &mut geometry)
            .map_err(|(i, e)| format!("cable {}: {e}", self.config.routes[i].name))?;
        let req = required_wrench(
            &self.config.platform,
            rotation,
            &self.config.gravity,
            &self.case,
        );
        let rows = self.rows;
        let w = DMatrix::from_fn(rows.len(), m, |r, c| w[(rows[r], c)]);
        let req = DVector::from_fn(rows.len(), |r, _| req[rows[r]]);
        Ok((w, req, geometry))
    }

    /// The residual `W t - w_req` at free angles `phi` and tensions `t`.
    fn residual(
        &self,
        base: &[f64; 3],
        position: &Vector3<f64>,
        phi: &[f64],
        t: &DVector<f64>,
    ) -> Result<DVector<f64>, String> {
        let (w, req, _) = self.system(position, &self.rotation(base, phi))?;
        Ok(w * t - req)
    }

    /// Solves the equilibrium at the commanded `position`, the commanded angles (and
    /// the first start of the free ones) those of `platform.orientation`.
    pub fn solve(&self, position: [f64; 3]) -> Equilibrium {
        self.solve_from(position, &self.config.orientation_rpy)
    }

    /// Solves the equilibrium at the commanded `position` with the commanded angles of
    /// `base` (roll, pitch, yaw; rad), the free ones of `base` the first start.
    pub fn solve_from(&self, position: [f64; 3], base: &[f64; 3]) -> Equilibrium {
        let g = Vector3::from(position);
        let k = self.kind.free_angles().len();
        let start = *base;
        let mut best: Option<(Vec<f64>, DVector<f64>, f64)> = None;
        let mut iterations = 0;
        let mut detail = String::new();
        let mut found: Option<(Vec<f64>, DVector<f64>, f64, bool)> = None;
        let starts = if k == 0 { &STARTS[..1] } else { &STARTS[..] };
        for offset in starts {
            let phi0: Vec<f64> = (0..k).map(|j| start[j] + offset[j]).collect();
            match self.newton(base, &g, phi0, &mut iterations) {
                Ok((phi, t, res, converged)) => {
                    if converged {
                        let ok = t.iter().all(|&x| x >= self.config.limits.min)
                            && self
                                .stability(base, &g, &phi, &t)
                                .map(|s| s.0)
                                .unwrap_or(false);
                        // NB: a hanging platform has stable and unstable equilibria
                        // (upside down): keep looking until one is admissible.
                        if found.is_none() || ok {
                            found = Some((phi, t, res, ok));
                        }
                        if ok {
                            break;
                        }
                    } else if best.as_ref().is_none_or(|b| res < b.2) {
                        best = Some((phi, t, res));
                    }
                }
                Err(e) => {
                    // NB: an invalid pose at the start is the commanded position's own
                    // fault when there is nothing to turn.
                    if k == 0 {
                        return self.invalid(position, base, e, iterations);
                    }
                    detail = e;
                }
            }
        }
        let Some((phi, t, residual, _)) = found else {
            let had_best = best.is_some();
            let (rpy, tensions, residual) = match best {
                Some((phi, t, res)) => (self.rpy(base, &phi), t.iter().copied().collect(), res),
                None => (start, vec![0.0; self.config.cable_count()], f64::NAN),
            };
            if !had_best && !detail.is_empty() {
                return self.invalid(position, base, detail, iterations);
            }
            return Equilibrium {
                position,
                outcome: Outcome::NoEquilibrium,
                rpy,
                lengths: Vec::new(),
                tensions,
                residual: if residual.is_finite() { residual } else { 0.0 },
                iterations,
                stable: None,
                stiffness_min: None,
                detail: format!(
                    "no equilibrium from {} starts (smallest residual {:.3e})",
                    starts.len(),
                    residual
                ),
            };
        };
        let rotation = self.rotation(base, &phi);
        let (w, req, geometry) = match self.system(&g, &rotation) {
            Ok(s) => s,
            Err(e) => return self.invalid(position, base, e, iterations),
        };
        let mut lengths: Vec<f64> = geometry.iter().map(|c| c.length).collect();
        // NB: where W has not full column rank a family of tensions balances the
        // weight, and Newton stops at any member: report the minimum-norm one, and say
        // so.
        let mut detail = String::new();
        let sv = w.clone().svd(false, false).singular_values;
        let rank = sv.iter().filter(|&&x| x > 1e-9 * sv.max()).count();
        let (t, residual) = if rank < w.ncols() {
            detail = format!(
                "tensions not unique: W has rank {rank} < {} cables; the minimum-norm tensions are reported",
                w.ncols()
            );
            let t = least_squares(&w, &req);
            let r = (&w * &t - &req).norm();
            (t, r)
        } else {
            (t, residual)
        };
        let (stable, stiffness_min) = match self.stability(base, &g, &phi, &t) {
            Ok((s, e)) => (Some(s), e),
            Err(e) => return self.invalid(position, base, e, iterations),
        };
        // NB: an elastic cable is commanded by its unstretched length (docs/model.md 6);
        // where the law has none (a slack cable) the geometric one stays.
        for (l, &ti) in lengths.iter_mut().zip(t.iter()) {
            if let Ok(Some(state)) = self.config.cable_law.state(*l, ti) {
                *l = state.unstretched_length;
            }
        }
        // What the winches are commanded includes the encoders' calibrated length
        // error (`length_offset`, `length_scale`, `length_poly`), as in the ordinary map.
        self.config.calibration.commanded_lengths(&mut lengths);
        let limits = &self.config.limits;
        let outcome = if let Some(hit) = self.interference(&g, &rotation, &geometry) {
            // NB: as in the ordinary map, where the checks settle a point before any
            // load case: the pose the platform settles in is the one checked.
            let checks = &self.config.interference;
            let what = hit.describe(&self.config.routes, &checks.obstacles, checks.cable_limit);
            detail = if detail.is_empty() {
                what
            } else {
                format!("{what}; {detail}")
            };
            Outcome::Interference(interference_cause(hit))
        } else if t.iter().any(|&x| x < limits.min) {
            Outcome::TensionMin
        } else if t.iter().any(|&x| x > limits.max) {
            Outcome::TensionMax
        } else if stable == Some(false) {
            Outcome::Unstable
        } else {
            Outcome::Feasible
        };
        Equilibrium {
            position,
            outcome,
            rpy: self.rpy(base, &phi),
            tensions: t.iter().copied().collect(),
            lengths,
            residual,
            iterations,
            stable,
            stiffness_min,
            detail,
        }
    }

    /// The first interference of the configured checks at the equilibrium pose, if
    /// any check is configured and something interferes.
    fn interference(
        &self,
        position: &Vector3<f64>,
        rotation: &Rotation3<f64>,
        geometry: &[CableGeometry],
    ) -> Option<crate::interference::Hit> {
        let checks = &self.config.interference;
        if !checks.is_active() {
            return None;
        }
        let pose = Pose {
            position: *position,
            rotation: *rotation,
        };
        checks.check(&pose, geometry, false).hit
    }

    fn invalid(
        &self,
        position: [f64; 3],
        base: &[f64; 3],
        detail: String,
        iterations: usize,
    ) -> Equilibrium {
        Equilibrium {
            position,
            outcome: Outcome::InvalidPose,
            rpy: *base,
            tensions: vec![0.0; self.config.cable_count()],
            lengths: Vec::new(),
            residual: 0.0,
            iterations,
            stable: None,
            stiffness_min: None,
            detail,
        }
    }

    /// Roll, pitch, yaw of the solved rotation, each in `(-pi, pi]`.
    fn rpy(&self, base: &[f64; 3], phi: &[f64]) -> [f64; 3] {
        let mut rpy = *base;
        for (r, p) in rpy.iter_mut().zip(phi) {
            *r = wrap_angle(*p);
        }
        rpy
    }

    /// Newton's method from `phi` (tensions from least squares there): the free
    /// angles, tensions, residual norm and whether it converged.
    #[allow(clippy::type_complexity)]
    fn newton(
        &self,
        base: &[f64; 3],
        g: &Vector3<f64>,
        mut phi: Vec<f64>,
        iterations: &mut usize,
    ) -> Result<(Vec<f64>, DVector<f64>, f64, bool), String> {
        let k = phi.len();
        let m = self.config.cable_count();
        let (w, req, _) = self.system(g, &self.rotation(base, &phi))?;
        let mut t = least_squares(&w, &req);
        let scale = req.norm().max(f64::MIN_POSITIVE);
        let mut f = &w * &t - &req;
        let mut norm = f.norm();
        for _ in 0..MAX_ITERATIONS {
            if norm <= RESIDUAL_TOLERANCE * scale {
                return Ok((phi, t, norm, true));
            }
            *iterations += 1;
            let (w, _, _) = self.system(g, &self.rotation(base, &phi))?;
            let rows = self.rows.len();
            let mut jac = DMatrix::zeros(rows, k + m);
            for j in 0..k {
                let (mut p, mut q) = (phi.clone(), phi.clone());
                p[j] += ANGLE_STEP;
                q[j] -= ANGLE_STEP;
                let d = (self.residual(base, g, &p, &t)? - self.residual(base, g, &q, &t)?)
                    / (2.0 * ANGLE_STEP);
                jac.set_column(j, &d);
            }
            jac.view_mut((0, k), (rows, m)).copy_from(&w);
            let step = least_squares(&jac, &(-&f));
            // NB: backtracking: a full Newton step can overshoot by a turn of the
            // platform far from the solution.
            let mut lambda = 1.0;
            let mut accepted = false;
            for _ in 0..30 {
                let phi_new: Vec<f64> = (0..k).map(|j| phi[j] + lambda * step[j]).collect();
                let t_new = &t + lambda * step.rows(k, m);
                if let Ok(f_new) = self.residual(base, g, &phi_new, &t_new) {
                    let n = f_new.norm();
                    if n.is_finite() && n < norm * (1.0 - 1e-4 * lambda) {
                        phi = phi_new;
                        t = t_new;
                        f = f_new;
                        norm = n;
                        accepted = true;
                        break;
                    }
                }
                lambda *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        let converged = norm <= RESIDUAL_TOLERANCE * scale;
        Ok((phi, t, norm, converged))
    }

    /// Whether the equilibrium at free angles `phi`, tensions `t` is stable, and the
    /// smallest eigenvalue of the reduced stiffness (module docs).
    pub fn stability(
        &self,
        base: &[f64; 3],
        g: &Vector3<f64>,
        phi: &[f64],
        t: &DVector<f64>,
    ) -> Result<(bool, Option<f64>), String> {
        let k = phi.len();
        if k == 0 {
            // NB: the cable lengths fix the pose: no motion to be unstable in.
            return Ok((true, None));
        }
        let rotation = self.rotation(base, phi);
        let (_, _, geometry) = self.system(g, &rotation)?;
        let (k_full, w) = total_stiffness(self.config, g, &rotation, &geometry, t.as_slice())?;
        let n = length_null_space(&w, k);
        let kr = n.transpose() * k_full * &n;
        let kr = (&kr + kr.transpose()) * 0.5;
        let smallest = SymmetricEigen::new(kr)
            .eigenvalues
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        Ok((smallest > 0.0, Some(smallest)))
    }
}

/// The header line (with newline) of the equilibrium map of `m` cables: the voxel
/// map's leading columns (so that `compare` and `plot` read it), then the orientation
/// reached, the commanding lengths, stability and the residual.
pub fn header(m: usize) -> String {
    let mut h = String::from("x,y,z,feasible,status,max_tension,worst_case");
    for i in 1..=m {
        h += &format!(",t{i}");
    }
    h += ",roll,pitch,yaw";
    for i in 1..=m {
        h += &format!(",l{i}");
    }
    h += ",stable,stiffness_min,residual,cause,detail\n";
    h
}

/// One row of the equilibrium map (with newline), appended to `buf`. Tensions,
/// orientation and lengths are written wherever an equilibrium was found (feasible or
/// not), left empty otherwise; never a NaN.
pub fn format_row(buf: &mut String, e: &Equilibrium) {
    use crate::voxel_map::{push_number, push_text};
    let found = !matches!(e.outcome, Outcome::NoEquilibrium | Outcome::InvalidPose);
    for (i, v) in e.position.iter().enumerate() {
        if i > 0 {
            buf.push(',');
        }
        push_number(buf, *v);
    }
    let feasible = e.outcome == Outcome::Feasible;
    buf.push_str(if feasible { ",true," } else { ",false," });
    buf.push_str(e.outcome.status().name());
    buf.push(',');
    if found {
        push_number(buf, e.max_tension());
    }
    buf.push_str(",static");
    let number = |buf: &mut String, v: f64| {
        buf.push(',');
        if found && v.is_finite() {
            push_number(buf, v);
        }
    };
    for &t in &e.tensions {
        number(buf, t);
    }
    for &a in &e.rpy {
        number(buf, a);
    }
    for i in 0..e.tensions.len() {
        number(buf, e.lengths.get(i).copied().unwrap_or(f64::NAN));
    }
    buf.push(',');
    if let Some(s) = e.stable {
        buf.push_str(if s { "true" } else { "false" });
    }
    number(buf, e.stiffness_min.unwrap_or(f64::NAN));
    number(buf, e.residual);
    buf.push(',');
    buf.push_str(e.outcome.cause());
    buf.push(',');
    push_text(buf, &e.detail);
    buf.push('\n');
}

/// Solves every position of `points` in parallel (on the current rayon pool), in
/// order.
pub fn solve_all(statics: &Statics<'_>, points: &[[f64; 3]]) -> Vec<Equilibrium> {
    use rayon::prelude::*;
    points.par_iter().map(|p| statics.solve(*p)).collect()
}

/// Counts `equilibria` into a run summary (the voxel map's counts: unstable points
/// are infeasible, points without an equilibrium are solver errors).
pub fn summarise(
    equilibria: &[Equilibrium],
    config: &Config,
    wall_seconds: f64,
    threads: usize,
) -> crate::workspace::Summary {
    use crate::workspace::{MaxTension, Summary};
    let mut s = Summary::default();
    let mut sum_max = 0.0;
    for e in equilibria {
        s.points += 1;
        match e.outcome {
            Outcome::Feasible => {
                s.feasible += 1;
                let (i, t) = e
                    .tensions
                    .iter()
                    .copied()
                    .enumerate()
                    .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
                sum_max += t;
                if s.max_tension.as_ref().is_none_or(|m| t > m.value) {
                    s.max_tension = Some(MaxTension {
                        value: t,
                        position: e.position,
                        case: "static".into(),
                        cable: config.routes[i].name.clone(),
                    });
                }
            }
            Outcome::TensionMin => {
                s.infeasible += 1;
                s.infeasible_tension_min += 1;
            }
            Outcome::TensionMax => {
                s.infeasible += 1;
                s.infeasible_tension_max += 1;
            }
            Outcome::Unstable => {
                s.infeasible += 1;
                s.infeasible_unstable += 1;
            }
            Outcome::NoEquilibrium => {
                s.solver_error += 1;
                *s.solver_error_reasons
                    .entry("no_equilibrium".into())
                    .or_default() += 1;
            }
            Outcome::InvalidPose => s.invalid_pose += 1,
            Outcome::Interference(cause) => {
                s.interference += 1;
                *s.interference_causes
                    .entry(cause.name().to_string())
                    .or_default() += 1;
            }
        }
    }
    s.feasible_fraction = if s.points > 0 {
        s.feasible as f64 / s.points as f64
    } else {
        0.0
    };
    s.mean_max_tension = (s.feasible > 0).then(|| sum_max / s.feasible as f64);
    s.wall_seconds = wall_seconds;
    s.points_per_second = s.points as f64 / wall_seconds.max(1e-9);
    s.threads = threads;
    s.load_cases = 1;
    s.solver = "geometrico-static Newton".into();
    s
}

/// The stiffness at constant tension of cables and weight (module docs), and the full
/// 6 x m structure matrix.
pub fn total_stiffness(
    config: &Config,
    position: &Vector3<f64>,
    rotation: &Rotation3<f64>,
    geometry: &[CableGeometry],
    tensions: &[f64],
) -> Result<(Matrix6<f64>, DMatrix<f64>), String> {
    let m = config.cable_count();
    let mut w = DMatrix::zeros(6, m);
    let mut inputs = Vec::with_capacity(m);
    for (i, (route, geo)) in config.routes.iter().zip(geometry).enumerate() {
        let arm = rotation * route.anchor;
        let moment = arm.cross(&geo.unit);
        for r in 0..3 {
            w[(r, i)] = geo.unit[r];
            w[(r + 3, i)] = moment[r];
        }
        inputs.push(stiffness_input(route, position, &arm, geo, tensions[i])?);
    }
    let mut k = geometric_stiffness(&inputs).map_err(|e| e.to_string())?;
    let weight = config.platform.mass * config.gravity;
    let c_w = rotation * config.platform.com;
    let k_w: Matrix3<f64> = -weight.cross_matrix() * c_w.cross_matrix();
    let mut block = k.fixed_view_mut::<3, 3>(3, 3);
    block += k_w;
    Ok((k, w))
}

fn stiffness_input(
    route: &CableRoute,
    position: &Vector3<f64>,
    arm: &Vector3<f64>,
    geo: &CableGeometry,
    tension: f64,
) -> Result<CableStiffnessInput, String> {
    let pulley = if route.pulley.radius > 0.0 {
        Some(
            PulleySwivel::new(
                &route.pulley.point,
                route.pulley.axis.as_ref(),
                &(position + arm),
            )
            .map_err(|e| format!("cable {}: {e}", route.name))?,
        )
    } else {
        None
    };
    Ok(CableStiffnessInput {
        direction: geo.unit,
        moment_arm: *arm,
        free_length: geo.free_length,
        tension,
        axial_stiffness: 0.0,
        pulley,
    })
}

/// An orthonormal basis (6 x k) of the null space of `W^T`, `W` 6 x (6 - k): the
/// eigenvectors of `W W^T` of its k smallest eigenvalues.
pub fn length_null_space(w: &DMatrix<f64>, k: usize) -> DMatrix<f64> {
    let wwt = w * w.transpose();
    let eig = SymmetricEigen::new(wwt);
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    DMatrix::from_fn(6, k, |r, c| eig.eigenvectors[(r, order[c])])
}

/// The cause column's name of an interference.
fn interference_cause(hit: crate::interference::Hit) -> crate::workspace::InfeasibleCause {
    use crate::interference::Hit;
    use crate::workspace::InfeasibleCause as C;
    match hit {
        Hit::CableCable { .. } => C::CableCable,
        Hit::CablePlatform { .. } => C::CablePlatform,
        Hit::CableObstacle { .. } | Hit::PlatformObstacle { .. } => C::Obstacle,
    }
}

/// The least-squares (minimum-norm) solution of `a x = b`.
fn least_squares(a: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    let svd = a.clone().svd(true, true);
    let tol = 1e-13 * svd.singular_values.max().max(f64::MIN_POSITIVE);
    svd.solve(b, tol)
        .unwrap_or_else(|_| DVector::zeros(a.ncols()))
}

/// `a` in `(-pi, pi]`.
fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = a.rem_euclid(TAU);
    if r > PI {
        r - TAU
    } else {
        r
    }
}

#[cfg(test)]
mod tests;
