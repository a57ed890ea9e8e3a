//! The per-point problem under the elastic catenary (docs/model.md 10): the cable's pull on
//! the platform turns with its tension, so the structure matrix depends on the
//! tensions. The tensions sought are the least-norm distribution's fixed point: `t`
//! solves the tension QP of docs/model.md 5 with the columns of `t`'s own catenaries.
//!
//! From the straight cable's distribution, Newton's method on the fixed point's
//! conditions with the QP's active bounds held (`t_j = c_j(t_j) . mu` for a free cable,
//! `sum_j t_j c_j(t_j) = w`), whose derivatives come from the catenary's
//! `d alpha / d T`; where the active bounds change (a free tension leaves its bounds)
//! the QP is solved again with the columns of the last tensions, and Newton goes on
//! from its answer. The answer is then checked against the columns of its own tensions.
//! Where no balance is found, the weight is put on in steps, then the tensions are kept
//! above multiples of each catenary's smallest; `infeasible` is proved on the
//! catenaries' own end forces or the point is `solver_error`.
//!
//! Each cable's bounds are its own: its anchor tension within the limits, its pulley-end
//! tension (which carries the cable's weight, or less of it for a pulley below the
//! anchor) within the limits, and at least the smallest tension of any catenary between
//! its ends (below it the cable cannot hang there at all).

use crate::cable::catenary::{CatenaryError, CatenaryState, ElasticCatenary};
use crate::config::Config;
use crate::distribution::{
    problem_scale_within, verify_feasible_within, Outcome, Solve, TensionDistributor,
};
use crate::kinematics::{CableGeometry, Pose};
use nalgebra::{DMatrix, Matrix6, Vector3, Vector6};
use smallvec::SmallVec;

/// Newton steps and QP solves, together, before a point is reported as not converged.
pub const MAX_ITERATIONS: usize = 400;

/// Times Newton's method may stumble (a step out of the bounds, a residual that grows,
/// a singular system, a tension below its catenary's smallest) before the plain fixed
/// point takes over.
pub const NEWTON_TROUBLES: usize = 4;

/// The fixed point's residual, relative to the problem's scale, at which it counts as
/// reached.
pub const CONVERGENCE: f64 = 1e-11;

/// The equality tolerance of the final check (docs/model.md 5: within 1e-6 relative).
pub const BALANCE_TOLERANCE: f64 = 1e-6;

/// The `solver_error` detail of a point whose fixed point was not reached.
pub const NOT_CONVERGED: &str = "catenary: the tensions did not converge";

/// The `solver_error` detail of a point where no tensions were found that balance the
/// wrench through their catenaries, and none were proved impossible.
pub const NO_ANSWER: &str = "catenary: no tensions found that balance the wrench through their catenaries, and infeasibility not proved";

/// Steps in which the weight is put on where the solve from the straight cable's
/// tensions fails.
pub const CONTINUATION_STEPS: usize = 6;

/// Where no balance is found from the straight cable's tensions, the solve is tried
/// again with every cable's tension kept at least these multiples of the smallest of
/// any catenary between its ends.
pub const FLOOR_FACTORS: [f64; 3] = [1.5, 4.0, 16.0];

/// Tensions per cable at which a certificate of infeasibility is checked on the
/// catenary's own end force (then refined around the worst).
pub const PROOF_SAMPLES: usize = 40;

/// The catenary of `config`'s cables, when its model is the catenary with a weight:
/// `None` for every other config (a weightless catenary is the linear cable, solved as
/// such, bit for bit).
pub fn catenary_of(config: &Config) -> Option<ElasticCatenary> {
    let c = &config.cable;
    if c.model != crate::cable::TensionModel::Catenary || c.weight_per_length <= 0.0 {
        return None;
    }
    let ea = config.cable_law.axial_rigidity()?;
    ElasticCatenary::new(c.weight_per_length, ea, c.reference_tension).ok()
}

/// Why `config` cannot be analysed under its catenary, if it cannot: the catenary with a
/// weight balances all six rows of the wrench, so a motion pattern that keeps fewer is
/// refused rather than answered in six rows.
pub fn unsupported(config: &Config) -> Option<String> {
    catenary_of(config)?;
    let motion = config.motion;
    (motion != crate::motion::MotionPattern::SixD).then(|| {
        format!(
            "the catenary with a weight (cable.weight_per_length > 0) is solved in all six rows of the wrench; platform.motion = \"{}\" balances fewer and cannot be combined with it (use motion = \"6D\" or a straight cable model)",
            motion.name()
        )
    })
}

/// One cable's catenary at its tension, with what the voxel map and `pose` report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CatenaryCable {
    /// The free span's catenary.
    pub state: CatenaryState,
    /// Unstretched length of the whole cable (m): the free span's plus the wrap's at
    /// the pulley-end tension.
    pub unstretched_length: f64,
    /// Angle between the catenary's tangent where it leaves the pulley and the straight
    /// cable's direction there, which the wrap on the pulley follows (rad): the size of
    /// the approximation that the cable leaves the pulley at the straight cable's
    /// tangent point.
    pub departure_angle: f64,
}

/// What [`solve_catenary`] settled.
pub struct CatenaryOutcome {
    /// The verdict, as a tension distribution's.
    pub solve: Solve,
    /// The catenaries at the final tensions, when feasible; `Err` says why a cable has
    /// none (the verdict stands).
    pub cables: Result<Vec<CatenaryCable>, String>,
    /// Whether some cable's tension had to be raised to the smallest of any catenary
    /// between its ends: an infeasible verdict is then `catenary_slack`.
    pub slack: bool,
}

type Cables = SmallVec<[f64; 12]>;

/// The geometry of one cable's free span at the pose.
#[derive(Clone, Copy)]
struct Span {
    arm: Vector3<f64>,
    e_h: Vector3<f64>,
    span: f64,
    rise: f64,
}

impl Span {
    /// The unit pull and its derivative in the tension, as structure-matrix columns.
    fn columns(&self, s: &CatenaryState, straight: &Vector3<f64>) -> ([f64; 6], [f64; 6]) {
        let (unit, turn) = if self.span > 0.0 {
            let t = s.anchor_tension;
            let (c, sn) = (s.horizontal_force / t, s.vertical_force / t);
            (
                self.e_h * c + Vector3::z() * sn,
                (Vector3::z() * c - self.e_h * sn) * s.angle_rate,
            )
        } else {
            (*straight, Vector3::zeros())
        };
        let (m, dm) = (self.arm.cross(&unit), self.arm.cross(&turn));
        (
            [unit.x, unit.y, unit.z, m.x, m.y, m.z],
            [turn.x, turn.y, turn.z, dm.x, dm.y, dm.z],
        )
    }
}

/// Solves one load case under the catenary: `w_mat` holds the straight structure
/// matrix on entry and the columns of the last tensions' catenaries on return, `t` the
/// tensions.
///
/// `feasible` only when every cable's catenary exists at its tension, the tensions
/// balance `w` through the end forces of those catenaries within
/// [`BALANCE_TOLERANCE`] and both ends of every cable hold the limits; `infeasible`
/// when the distribution is proved infeasible with the columns of the last tensions
/// (the straight ones at the first) and the bounds of those catenaries; `solver_error`
/// with [`NOT_CONVERGED`] when the fixed point is not reached in [`MAX_ITERATIONS`].
#[allow(clippy::too_many_arguments)]
pub fn solve_catenary(
    cable: &ElasticCatenary,
    config: &Config,
    distributor: &mut TensionDistributor,
    pose: &Pose,
    geometry: &[CableGeometry],
    w_mat: &mut DMatrix<f64>,
    w: &Vector6<f64>,
    t: &mut [f64],
) -> CatenaryOutcome {
    let straight_w = w_mat.clone();
    let first = distributor.solve(w_mat, w, t);
    let spans: SmallVec<[Span; 12]> = config
        .routes
        .iter()
        .zip(geometry)
        .map(|(route, g)| {
            let arm = pose.rotation * route.anchor;
            let d = g.tangent_point - (pose.position + arm);
            let horizontal = Vector3::new(d.x, d.y, 0.0);
            let span = horizontal.norm();
            let e_h = if span > 0.0 {
                horizontal / span
            } else {
                Vector3::zeros()
            };
            Span {
                arm,
                e_h,
                span,
                rise: d.z,
            }
        })
        .collect();
    let straight_t: Cables = t.iter().copied().collect();
    let straight_feasible = first.outcome == Outcome::Feasible;
    let no_floor: Cables = SmallVec::from_elem(f64::NEG_INFINITY, spans.len());
    let recovered = first.recovered_by;
    let mut out = if straight_feasible {
        iterate(
            cable,
            config,
            distributor,
            &spans,
            geometry,
            w_mat,
            w,
            t,
            &no_floor,
            recovered,
        )
    } else {
        CatenaryOutcome {
            solve: first.clone(),
            cables: Ok(Vec::new()),
            slack: false,
        }
    };
    if out.solve.outcome == Outcome::Feasible {
        return out;
    }
    if straight_feasible {
        // NB: from the straight cable's tensions, a heavy cable's catenary can be far
        // from any balance (raised to its smallest tension, its pull points down): the
        // weight is then put on in steps, each solve starting from the last.
        w_mat.copy_from(&straight_w);
        t.copy_from_slice(&straight_t);
        let weight = cable.weight_per_length();
        for k in 1..=CONTINUATION_STEPS {
            let Ok(step) = cable.with_weight(weight * k as f64 / CONTINUATION_STEPS as f64) else {
                break;
            };
            let o = iterate(
                &step,
                config,
                distributor,
                &spans,
                geometry,
                w_mat,
                w,
                t,
                &no_floor,
                recovered,
            );
            if o.solve.outcome != Outcome::Feasible {
                break;
            }
            if k == CONTINUATION_STEPS {
                return o;
            }
        }
        // NB: at its smallest tension a catenary's pull turns infinitely fast with
        // the tension (the taut and the deep catenary meet), and the QP with the
        // columns there can be infeasible although a little more tension balances:
        // tensions kept above a floor are a balance all the same where found.
        let smallest: Cables = spans
            .iter()
            .map(|s| {
                if s.span > 0.0 {
                    cable
                        .minimum_tension(s.span, s.rise)
                        .map_or(f64::NEG_INFINITY, |(_, m)| m)
                } else {
                    f64::NEG_INFINITY
                }
            })
            .collect();
        for factor in FLOOR_FACTORS {
            let floor: Cables = smallest.iter().map(|m| factor * m).collect();
            w_mat.copy_from(&straight_w);
            t.copy_from_slice(&straight_t);
            let o = iterate(
                cable,
                config,
                distributor,
                &spans,
                geometry,
                w_mat,
                w,
                t,
                &floor,
                recovered,
            );
            if o.solve.outcome == Outcome::Feasible {
                return o;
            }
        }
    }
    // Not feasible: `infeasible` only where proved on the catenaries' own forces.
    let proved = (out.solve.outcome == Outcome::Infeasible
        || matches!(&out.solve.outcome, Outcome::SolverError(_)))
        && proved_infeasible(cable, distributor, &spans, geometry, &straight_w, w_mat, w);
    if proved {
        out.solve.outcome = Outcome::Infeasible;
    } else if out.solve.outcome == Outcome::Infeasible || straight_feasible {
        out.solve.outcome = Outcome::SolverError(match &out.solve.outcome {
            Outcome::SolverError(m) if m != NOT_CONVERGED => m.clone(),
            _ => NO_ANSWER.into(),
        });
        out.slack = false;
    }
    out
}

/// The iteration of [`solve_catenary`] from tensions `t` that the distributor found for
/// the columns `w_mat`.
#[allow(clippy::too_many_arguments)]
fn iterate(
    cable: &ElasticCatenary,
    config: &Config,
    distributor: &mut TensionDistributor,
    spans: &[Span],
    geometry: &[CableGeometry],
    w_mat: &mut DMatrix<f64>,
    w: &Vector6<f64>,
    t: &mut [f64],
    floor: &[f64],
    recovered: Option<crate::distribution::Recovery>,
) -> CatenaryOutcome {
    let n = t.len();
    let limits = *distributor.limits();
    let fail = |solve: Solve, slack: bool| CatenaryOutcome {
        solve,
        cables: Ok(Vec::new()),
        slack,
    };
    let error = |msg: String, slack: bool| {
        fail(
            Solve {
                outcome: Outcome::SolverError(msg),
                recovered_by: None,
            },
            slack,
        )
    };
    let straight: SmallVec<[Vector3<f64>; 12]> = geometry.iter().map(|g| g.unit).collect();
    // Rows no cable and no wrench touch (the moments of a point mass) are balanced
    // whatever the tensions: Newton leaves them out (an identity row, `mu_r = 0`).
    let dead: SmallVec<[usize; 6]> = (0..6)
        .filter(|&r| w[r] == 0.0 && w_mat.row(r).iter().all(|&x| x == 0.0))
        .collect();
    let mut states: SmallVec<[Option<CatenaryState>; 12]> = SmallVec::from_elem(None, n);
    // The smallest tension of a catenary, per cable, once a tension below it was met.
    let mut slack_min: Cables = SmallVec::from_elem(f64::NEG_INFINITY, n);
    let (mut lo, mut hi): (Cables, Cables) = (
        floor.iter().map(|f| f.max(limits.min)).collect(),
        SmallVec::from_elem(limits.max, n),
    );
    // held[j]: -1 at lo, +1 at hi, 0 free.
    let mut held: SmallVec<[i8; 12]> = SmallVec::from_elem(0, n);
    let mut derivative: SmallVec<[[f64; 6]; 12]> = SmallVec::from_elem([0.0; 6], n);
    let mut mu = Vector6::zeros();
    let mut need_qp = floor.iter().any(|&f| f > limits.min);
    let mut fresh_qp = true;
    let mut last_norm = f64::INFINITY;
    let mut growing = 0;
    // Newton until it stumbles `NEWTON_TROUBLES` times, then the plain fixed point.
    let mut newton = true;
    let mut troubles = 0;
    let mut last_qp: Cables = t.iter().copied().collect();
    let mut qp_change = f64::INFINITY;
    for _ in 0..MAX_ITERATIONS {
        if need_qp {
            let solve = distributor.solve_within(w_mat, w, &lo, &hi, t);
            if solve.outcome != Outcome::Feasible {
                let slack = slack_min.iter().any(|m| m.is_finite());
                return fail(solve, slack);
            }
            // NB: the QP's answer within its tolerance of a bound is on it.
            for j in 0..n {
                t[j] = t[j].clamp(lo[j], hi[j].max(lo[j]));
            }
            qp_change = t
                .iter()
                .zip(&last_qp)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            last_qp.copy_from_slice(t);
            need_qp = false;
            fresh_qp = true;
        } else if (0..n).any(|j| t[j] < slack_min[j]) {
            // A Newton step took a tension below its catenary's smallest.
            troubles += 1;
            newton &= troubles < NEWTON_TROUBLES;
            need_qp = true;
            continue;
        }
        // The catenaries at t, with each cable's bounds.
        let mut raised = false;
        for j in 0..n {
            let s = &spans[j];
            let state = loop {
                match cable.solve_near(s.span, s.rise, t[j].max(0.0), states[j].as_ref()) {
                    Ok(state) => break state,
                    Err(CatenaryError::Slack { minimum, .. }) if slack_min[j] < minimum => {
                        slack_min[j] = minimum;
                        t[j] = minimum;
                        held[j] = -1;
                        raised = true;
                    }
                    Err(CatenaryError::InvalidInput { name, .. }) if t[j] <= 0.0 => {
                        // A tension of zero: raise it to the smallest catenary's.
                        let Some((_, minimum)) = cable.minimum_tension(s.span, s.rise) else {
                            return error(
                                format!(
                                    "catenary: cable {}: no catenary found between its ends ({name})",
                                    config.routes[j].name
                                ),
                                false,
                            );
                        };
                        if slack_min[j] >= minimum {
                            return error(
                                format!(
                                    "catenary: cable {}: no catenary at {minimum} N, the smallest tension found",
                                    config.routes[j].name
                                ),
                                true,
                            );
                        }
                        slack_min[j] = minimum;
                        t[j] = minimum;
                        held[j] = -1;
                        raised = true;
                    }
                    Err(e) => {
                        return error(
                            format!("catenary: cable {}: {e}", config.routes[j].name),
                            slack_min.iter().any(|m| m.is_finite()),
                        )
                    }
                }
            };
            states[j] = Some(state);
            // The pulley end carries `delta` more than the anchor (less where the pulley
            // is below it): both ends within the limits, and a catenary at all.
            let delta = state.pulley_tension - state.anchor_tension;
            lo[j] = limits
                .min
                .max(limits.min - delta)
                .max(slack_min[j])
                .max(floor[j]);
            hi[j] = limits.max.min(limits.max - delta);
            if lo[j] > hi[j] {
                let slack = slack_min[j].is_finite();
                return fail(
                    Solve {
                        outcome: Outcome::Infeasible,
                        recovered_by: recovered,
                    },
                    slack,
                );
            }
            let (col, dcol) = s.columns(&state, &straight[j]);
            w_mat.column_mut(j).copy_from_slice(&col);
            derivative[j] = dcol;
        }
        if raised {
            // NB: a tension raised to its catenary's smallest carries next to nothing,
            // and its pull turns far from the straight one there: the QP with that pull
            // can swing between sets of columns. Tensions that already balance through
            // their own catenaries settle the verdict.
            let scale = problem_scale_within(w, &lo, &hi, t);
            let within = (0..n).all(|j| t[j] >= lo[j] && t[j] <= hi[j]);
            if within && balanced(w_mat, w, t, CONVERGENCE * scale) {
                return certify(
                    cable,
                    config,
                    spans,
                    geometry,
                    &states,
                    w_mat,
                    w,
                    t,
                    (&lo, &hi),
                    &limits,
                    recovered,
                );
            }
            need_qp = true;
            continue;
        }
        if !newton {
            // The plain fixed point: done when the QP's answer stops changing.
            let scale = problem_scale_within(w, &lo, &hi, t);
            // NB: a cable held at its catenary's smallest tension carries next to
            // nothing, but its pull turns far from the straight one there, so the QP's
            // answer can swing between two sets of columns; tensions that balance
            // through their own catenaries settle the verdict all the same.
            if fresh_qp
                && (qp_change <= CONVERGENCE * scale || balanced(w_mat, w, t, CONVERGENCE * scale))
            {
                return certify(
                    cable,
                    config,
                    spans,
                    geometry,
                    &states,
                    w_mat,
                    w,
                    t,
                    (&lo, &hi),
                    &limits,
                    recovered,
                );
            }
            need_qp = true;
            continue;
        }
        let scale = problem_scale_within(w, &lo, &hi, t);
        // The active bounds of a fresh QP answer, and the bounds each holds.
        let snap = 1e-9 * scale;
        if fresh_qp {
            for j in 0..n {
                held[j] = if t[j] - lo[j] <= snap {
                    -1
                } else if hi[j] - t[j] <= snap {
                    1
                } else {
                    0
                };
            }
        }
        let mut moved = false;
        for j in 0..n {
            let b = match held[j] {
                -1 => lo[j],
                1 => hi[j],
                _ => continue,
            };
            moved |= (t[j] - b).abs() > 1e-13 * scale;
            t[j] = b;
        }
        if moved {
            // A held bound moved with its pulley end's weight: its catenary again.
            continue;
        }
        if fresh_qp {
            // mu of the least-norm tensions with these bounds held: W_F W_F^T mu = w - W_A t_A.
            let mut gram = Matrix6::zeros();
            let mut rhs = *w;
            for j in 0..n {
                let c = w_mat.fixed_view::<6, 1>(0, j);
                if held[j] == 0 {
                    gram += c * c.transpose();
                } else {
                    rhs -= c * t[j];
                }
            }
            for &r in &dead {
                gram[(r, r)] = 1.0;
                rhs[r] = 0.0;
            }
            match gram.cholesky() {
                Some(ch) => mu = ch.solve(&rhs),
                None => {
                    // Fewer than six free cables: the fixed point by the QP alone.
                    if balanced(w_mat, w, t, CONVERGENCE * scale) {
                        return certify(
                            cable,
                            config,
                            spans,
                            geometry,
                            &states,
                            w_mat,
                            w,
                            t,
                            (&lo, &hi),
                            &limits,
                            recovered,
                        );
                    }
                    newton = false;
                    need_qp = true;
                    continue;
                }
            }
            fresh_qp = false;
        }
        // The fixed point's residual: stationarity of the free cables and the balance.
        let mut e = -*w;
        let mut r: Cables = SmallVec::from_elem(0.0, n);
        let mut r_inf = 0.0f64;
        for j in 0..n {
            let c = w_mat.fixed_view::<6, 1>(0, j);
            e += c * t[j];
            if held[j] == 0 {
                r[j] = t[j] - c.dot(&mu);
                r_inf = r_inf.max(r[j].abs());
            }
        }
        let norm = r_inf.max(e.amax());
        if norm <= CONVERGENCE * scale {
            // NB: the held bounds' multipliers are not checked for their sign: a QP
            // solved again where one was wrong changed no tension of the paper grid
            // and cost a third of the time. The verdict rests on the balance alone.
            return certify(
                cable,
                config,
                spans,
                geometry,
                &states,
                w_mat,
                w,
                t,
                (&lo, &hi),
                &limits,
                recovered,
            );
        }
        if norm >= last_norm {
            growing += 1;
        } else {
            growing = 0;
        }
        last_norm = norm;
        // A free tension out of its bounds, or Newton not converging: the QP again.
        let out = (0..n).any(|j| held[j] == 0 && (t[j] < lo[j] || t[j] > hi[j]));
        if out || growing >= 3 {
            growing = 0;
            last_norm = f64::INFINITY;
            troubles += 1;
            newton &= troubles < NEWTON_TROUBLES;
            need_qp = true;
            continue;
        }
        // Newton on (t_F, mu), by the Schur complement on mu:
        // d_j dt_j - c_j . dmu = -r_j, sum_j f'_j dt_j = -e, d_j = 1 - c'_j . mu,
        // f'_j = c_j + t_j c'_j.
        let mut m = Matrix6::zeros();
        let mut rhs = -e;
        let mut ok = true;
        let mut d: Cables = SmallVec::from_elem(0.0, n);
        for j in 0..n {
            if held[j] != 0 {
                continue;
            }
            let c = w_mat.fixed_view::<6, 1>(0, j).into_owned();
            let dc = Vector6::from_column_slice(&derivative[j]);
            d[j] = 1.0 - dc.dot(&mu);
            if d[j].is_nan() || d[j].abs() <= 1e-12 {
                ok = false;
                break;
            }
            let fp = c + dc * t[j];
            m += fp * c.transpose() / d[j];
            rhs += fp * (r[j] / d[j]);
        }
        for &r in &dead {
            m[(r, r)] = 1.0;
            rhs[r] = 0.0;
        }
        let dmu = if ok { m.lu().solve(&rhs) } else { None };
        let Some(dmu) = dmu.filter(|x| x.iter().all(|v| v.is_finite())) else {
            troubles += 1;
            newton &= troubles < NEWTON_TROUBLES;
            need_qp = true;
            continue;
        };
        for j in 0..n {
            if held[j] == 0 {
                let c = w_mat.fixed_view::<6, 1>(0, j);
                t[j] += (c.dot(&dmu) - r[j]) / d[j];
            }
        }
        mu += dmu;
    }
    error(
        NOT_CONVERGED.into(),
        slack_min.iter().any(|m| m.is_finite()),
    )
}

/// Whether no tensions balance `w` through their catenaries within the limits, proved
/// by a direction `y`: `y.w` above the largest (or below the smallest) `y.(W(t) t)` over
/// every cable's admissible tensions, each cable's end force `t c_j(t)` being sampled
/// on its taut catenaries from the smallest tension of any catenary between its ends to
/// `t_max` ([`PROOF_SAMPLES`] tensions, geometric and linear, then refined by golden
/// section around the extreme), its pulley end within the limits. The candidates for
/// `y` are the distributor's certificates for the straight columns `straight_w` and for
/// the last columns `w_mat`.
fn proved_infeasible(
    cable: &ElasticCatenary,
    distributor: &mut TensionDistributor,
    spans: &[Span],
    geometry: &[CableGeometry],
    straight_w: &DMatrix<f64>,
    w_mat: &DMatrix<f64>,
    w: &Vector6<f64>,
) -> bool {
    let n = spans.len();
    let limits = *distributor.limits();
    let lo: Cables = spans
        .iter()
        .map(|s| {
            let floor = if s.span > 0.0 {
                cable
                    .minimum_tension(s.span, s.rise)
                    .map_or(limits.min, |(_, m)| m)
            } else {
                0.0
            };
            floor.max(limits.min).min(limits.max)
        })
        .collect();
    let hi: Cables = SmallVec::from_elem(limits.max, n);
    let common_lo: Cables = SmallVec::from_elem(limits.min, n);
    let mut candidates: SmallVec<[[f64; 6]; 2]> = SmallVec::new();
    if let Some(y) = distributor.farkas_direction(straight_w, w, &common_lo, &hi) {
        candidates.push(y);
    }
    if let Some(y) = distributor.farkas_direction(w_mat, w, &lo, &hi) {
        candidates.push(y);
    }
    candidates.iter().any(|y| {
        let y = Vector6::from_column_slice(y);
        let yw = y.dot(w);
        let (mut low, mut high, mut mag) = (0.0, 0.0, yw.abs());
        for j in 0..n {
            let Some((a, b)) = force_range(cable, &spans[j], &geometry[j].unit, &y, lo[j], &limits)
            else {
                return false;
            };
            low += a;
            high += b;
            mag += a.abs().max(b.abs());
        }
        let margin = 1e-6 * mag;
        margin > 0.0 && (yw > high + margin || yw < low - margin)
    })
}

/// The smallest and largest `y . (t c(t))` of one cable over its taut catenaries at
/// anchor tensions from `lo` to `t_max` with the pulley end within the limits, sampled
/// and refined; `None` where a catenary is not found or no tension is admissible.
fn force_range(
    cable: &ElasticCatenary,
    s: &Span,
    straight: &Vector3<f64>,
    y: &Vector6<f64>,
    lo: f64,
    limits: &crate::distribution::TensionLimits,
) -> Option<(f64, f64)> {
    let hi = limits.max;
    let tol = BALANCE_TOLERANCE * hi.abs().max(1.0);
    let mut near: Option<CatenaryState> = None;
    let value = |t: f64, near: &mut Option<CatenaryState>| -> Option<Option<f64>> {
        if t <= 0.0 {
            // No tension: no force.
            return Some(Some(0.0));
        }
        if s.span <= 0.0 {
            let (col, _) = s.columns(
                &CatenaryState {
                    horizontal_force: 0.0,
                    vertical_force: t,
                    unstretched_length: 0.0,
                    anchor_tension: t,
                    pulley_tension: t,
                    sag: 0.0,
                    angle_rate: 0.0,
                },
                straight,
            );
            return Some(Some(t * Vector6::from_column_slice(&col).dot(y)));
        }
        let state = cable.solve_near(s.span, s.rise, t, near.as_ref()).ok()?;
        *near = Some(state);
        let tp = state.pulley_tension;
        if tp < limits.min - tol || tp > limits.max + tol {
            return Some(None);
        }
        let (col, _) = s.columns(&state, straight);
        Some(Some(t * Vector6::from_column_slice(&col).dot(y)))
    };
    let mut samples: SmallVec<[(f64, f64); 96]> = SmallVec::new();
    let base = lo.max(1e-9 * hi.max(1.0));
    for i in 0..PROOF_SAMPLES {
        let f = i as f64 / (PROOF_SAMPLES - 1) as f64;
        for t in [base * (hi / base).powf(f), lo + (hi - lo) * f] {
            if let Some(v) = value(t, &mut near)? {
                samples.push((t, v));
            }
        }
    }
    if lo <= 0.0 {
        samples.push((0.0, 0.0));
    }
    if samples.is_empty() {
        return None;
    }
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    let extreme = |sign: f64| -> Option<f64> {
        let k = (0..samples.len())
            .max_by(|&a, &b| (sign * samples[a].1).total_cmp(&(sign * samples[b].1)))?;
        let mut best = sign * samples[k].1;
        let (mut a, mut b) = (
            samples[k.saturating_sub(1)].0,
            samples[(k + 1).min(samples.len() - 1)].0,
        );
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let mut near = None;
        for _ in 0..40 {
            if b - a <= 1e-12 * b.abs().max(1.0) {
                break;
            }
            let (x1, x2) = (b - g * (b - a), a + g * (b - a));
            let f1 = value(x1, &mut near)?.map_or(f64::NEG_INFINITY, |v| sign * v);
            let f2 = value(x2, &mut near)?.map_or(f64::NEG_INFINITY, |v| sign * v);
            best = best.max(f1).max(f2);
            if f1 >= f2 {
                b = x2;
            } else {
                a = x1;
            }
        }
        Some(sign * best)
    };
    let high = extreme(1.0)?;
    let low = extreme(-1.0)?;
    Some((low, high))
}

/// Whether `|W t - w|_inf <= tol`.
fn balanced(w_mat: &DMatrix<f64>, w: &Vector6<f64>, t: &[f64], tol: f64) -> bool {
    let mut e = -*w;
    for (j, &tj) in t.iter().enumerate() {
        e += w_mat.fixed_view::<6, 1>(0, j) * tj;
    }
    e.amax() <= tol
}

/// The final check of converged tensions `t`, whose catenaries are `states` and columns
/// `w_mat`: the balance and the anchor limits ([`verify_feasible`], which may snap a
/// tension onto a bound: its catenary is then solved again), and the pulley ends within
/// the limits.
#[allow(clippy::too_many_arguments)]
fn certify(
    cable: &ElasticCatenary,
    config: &Config,
    spans: &[Span],
    geometry: &[CableGeometry],
    states: &[Option<CatenaryState>],
    w_mat: &mut DMatrix<f64>,
    w: &Vector6<f64>,
    t: &mut [f64],
    (lo, hi): (&[f64], &[f64]),
    limits: &crate::distribution::TensionLimits,
    recovered: Option<crate::distribution::Recovery>,
) -> CatenaryOutcome {
    let mut out = Vec::with_capacity(t.len());
    let before: Cables = t.iter().copied().collect();
    let mut ok = verify_feasible_within(w_mat, w, lo, hi, t, BALANCE_TOLERANCE);
    let mut states: SmallVec<[Option<CatenaryState>; 12]> = states.iter().copied().collect();
    for j in 0..t.len() {
        if ok && t[j] != before[j] {
            let s = &spans[j];
            match cable.solve_near(s.span, s.rise, t[j], states[j].as_ref()) {
                Ok(state) => {
                    let (col, _) = s.columns(&state, &geometry[j].unit);
                    w_mat.column_mut(j).copy_from_slice(&col);
                    states[j] = Some(state);
                }
                Err(_) => ok = false,
            }
        }
    }
    if ok && t != before.as_slice() {
        ok = verify_feasible_within(w_mat, w, lo, hi, t, BALANCE_TOLERANCE);
    }
    let scale = crate::distribution::problem_scale(w, limits, t);
    let bound_tol = BALANCE_TOLERANCE * scale;
    for (j, state) in states.iter().enumerate() {
        let Some(state) = state else {
            ok = false;
            continue;
        };
        let tp = state.pulley_tension;
        ok &= (state.anchor_tension - t[j]).abs() <= 1e-12 * scale
            && tp >= limits.min - bound_tol
            && tp <= limits.max + bound_tol;
        let (route, g) = (&config.routes[j], &geometry[j]);
        // NB: the wrapped cable at the pulley-end tension, linear law.
        let wrap = route.pulley.radius * g.wrap_angle;
        let strain = (tp - config.cable.reference_tension)
            / config.cable_law.axial_rigidity().unwrap_or(f64::INFINITY);
        let s = &spans[j];
        let end = s.e_h * state.horizontal_force
            + Vector3::z()
                * (state.vertical_force + cable.weight_per_length() * state.unstretched_length);
        let departure_angle = if s.span > 0.0 {
            end.angle(&g.unit)
        } else {
            0.0
        };
        out.push(CatenaryCable {
            state: *state,
            unstretched_length: state.unstretched_length + wrap / (1.0 + strain),
            departure_angle,
        });
    }
    let solve = Solve {
        outcome: if ok {
            Outcome::Feasible
        } else {
            Outcome::SolverError(
                "catenary: the converged tensions do not balance the wrench".into(),
            )
        },
        recovered_by: recovered,
    };
    CatenaryOutcome {
        solve,
        cables: Ok(out),
        slack: false,
    }
}

#[cfg(test)]
mod tests {
    use crate::cable::catenary::tests::shoot_solve;
    use crate::config::Config;
    use crate::workspace::{Analysis, PointStatus};

    fn paper(weight: &str) -> Config {
        let sets = [
            "cable.model=\"catenary\"".to_string(),
            format!("cable.weight_per_length={weight}"),
        ];
        Config::load("configs/paper.toml".as_ref(), &sets).unwrap()
    }

    /// docs/model.md 10: `w -> 0` is the straight linear cable. No weight takes the linear
    /// model's path, so the verdicts and tensions are its own bit for bit; a weight of
    /// 1e-12 N/m goes through the fixed point and must land within 1e-9 of them.
    #[test]
    fn weightless_catenary_is_the_linear_cable() {
        let linear = Config::load(
            "configs/paper.toml".as_ref(),
            &["cable.model=\"linear\"".to_string()],
        )
        .unwrap();
        let (zero, light) = (paper("0"), paper("1e-12"));
        let grid = linear.grid.clone().unwrap();
        let (a_lin, a_zero, a_light) = (
            Analysis::new(&linear),
            Analysis::new(&zero),
            Analysis::new(&light),
        );
        assert!(a_zero.catenary.is_none() && a_light.catenary.is_some());
        let (mut e_lin, mut e_zero, mut e_light) =
            (a_lin.evaluator(), a_zero.evaluator(), a_light.evaluator());
        let mut feasible = 0;
        for i in 0..grid.len() {
            let p = grid.point(i);
            let (r_lin, r_zero, r_light) =
                (e_lin.evaluate(p), e_zero.evaluate(p), e_light.evaluate(p));
            assert_eq!(r_zero.status, r_lin.status, "at {p:?}");
            assert_eq!(r_zero.tensions, r_lin.tensions, "at {p:?}");
            assert_eq!(r_zero.max_tension, r_lin.max_tension);
            assert_eq!(
                r_zero.cable.as_ref().map(|c| &c.unstretched),
                r_lin.cable.as_ref().map(|c| &c.unstretched)
            );
            assert_eq!(r_light.status, r_lin.status, "at {p:?}: {}", r_light.detail);
            for (a, b) in r_light.tensions.iter().zip(&r_lin.tensions) {
                assert!(
                    (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                    "at {p:?}: {a} vs {b}"
                );
            }
            feasible += usize::from(r_lin.status == PointStatus::Feasible);
        }
        assert!(
            feasible > 100 && feasible < grid.len() as usize,
            "{feasible}"
        );
    }

    /// The crane of SCAMPI's frame with its real cable weight: at a feasible point the
    /// anchor tensions, each turned by its own catenary found by shooting on the ODE
    /// (independent of the closed form), balance the platform's weight.
    #[test]
    fn crane_tensions_balance_through_shot_catenaries() {
        let sets = [
            "cable.model=\"catenary\"".to_string(),
            "cable.weight_per_length=0.1035".to_string(),
            "cable.modulus=7.4e8".to_string(),
        ];
        let config = Config::load("tests/fixtures/crane-point-mass.toml".as_ref(), &sets).unwrap();
        let straight = Config::load(
            "tests/fixtures/crane-point-mass.toml".as_ref(),
            &["cable.model=\"linear\"".to_string(), sets[2].clone()],
        )
        .unwrap();
        let analysis = Analysis::new(&config);
        let mut ev = analysis.evaluator();
        let ea = config.cable_law.axial_rigidity().unwrap();
        for p in [[0.5, -2.0, 4.0], [-0.5, -4.5, 2.0], [1.0, 0.5, 5.5]] {
            let rec = ev.evaluate(p);
            assert_eq!(rec.status, PointStatus::Feasible, "{}", rec.detail);
            let mut force = nalgebra::Vector3::zeros();
            for (route, &t) in config.routes.iter().zip(&rec.tensions) {
                let d = route.pulley.point - nalgebra::Vector3::from(p);
                let span = d.x.hypot(d.y);
                let (alpha, _) = shoot_solve(0.1035, ea, 0.0, span, d.z, t);
                let e_h = nalgebra::Vector3::new(d.x / span, d.y / span, 0.0);
                force += t * (alpha.cos() * e_h + alpha.sin() * nalgebra::Vector3::z());
            }
            let weight = config.platform.mass * 9.81;
            let residual = (force - nalgebra::Vector3::new(0.0, 0.0, weight)).amax();
            assert!(residual < 1e-6 * weight, "at {p:?}: residual {residual} N");
            // The weight of the cables is carried: the tensions differ from straight ones.
            let rec_straight = Analysis::new(&straight).evaluator().evaluate(p);
            let sum = |r: &crate::workspace::PointRecord| r.tensions.iter().sum::<f64>();
            assert!(sum(&rec) > 1.01 * sum(&rec_straight));
            let cat = rec.cable.as_ref().unwrap().catenary.as_ref().unwrap();
            for (tp, t) in cat.pulley_tension.iter().zip(&rec.tensions) {
                assert!(tp > t, "the pulley end carries the cable's weight");
            }
            assert!(
                cat.sag.iter().all(|&s| s > 0.01 && s < 0.5),
                "{:?}",
                cat.sag
            );
        }
    }
}
