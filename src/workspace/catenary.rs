//! The per-point problem under the elastic catenary (MODEL.md 10): the cable's pull on
//! the platform turns with its tension, so the structure matrix depends on the
//! tensions. A fixed point from the straight cable: distribute the tensions with the
//! columns of the last tensions' catenaries, until the tensions stop changing; the
//! answer is then checked against the columns of its own tensions.

use crate::cable::catenary::{CatenaryState, ElasticCatenary};
use crate::config::Config;
use crate::distribution::{verify_feasible, Outcome, Solve, TensionDistributor};
use crate::kinematics::{CableGeometry, Pose};
use nalgebra::{DMatrix, Vector3, Vector6};

/// Fixed-point iterations before a point is reported as not converged.
pub const MAX_ITERATIONS: usize = 50;

/// Relative change of the tensions (to the problem's scale) at which the fixed point
/// counts as reached.
pub const CONVERGENCE: f64 = 1e-10;

/// The equality tolerance of the final check (MODEL.md 5: within 1e-6 relative).
pub const BALANCE_TOLERANCE: f64 = 1e-6;

/// The `solver_error` detail of a point whose fixed point was not reached.
pub const NOT_CONVERGED: &str = "catenary: the tensions did not converge";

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

/// One cable's catenary at its tension, with what the voxel map and `pose` report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CatenaryCable {
    /// The free span's catenary.
    pub state: CatenaryState,
    /// Unstretched length of the whole cable (m): the free span's plus the wrap's at
    /// the pulley-end tension.
    pub unstretched_length: f64,
}

/// Fills column `i` of `w_mat` with the catenary's unit pull at anchor tension
/// `tensions[i]` (MODEL.md 10) and returns the catenaries. An error names the cable.
/// A cable at zero tension pulls nothing: its column keeps the straight direction, and
/// it has no catenary (an error, for the cable columns only).
pub fn catenary_columns(
    cable: &ElasticCatenary,
    config: &Config,
    pose: &Pose,
    geometry: &[CableGeometry],
    tensions: &[f64],
    w_mat: &mut DMatrix<f64>,
    out: &mut Vec<CatenaryCable>,
) -> Result<(), String> {
    out.clear();
    let mut first_error = None;
    for (i, (route, g)) in config.routes.iter().zip(geometry).enumerate() {
        let arm = pose.rotation * route.anchor;
        let anchor = pose.position + arm;
        let d = g.tangent_point - anchor;
        let horizontal = Vector3::new(d.x, d.y, 0.0);
        let span = horizontal.norm();
        let t = tensions[i];
        let solved = if t > 0.0 {
            cable.solve(span, d.z, t).map_err(|e| e.to_string())
        } else {
            Err(format!("slack (tension {t} N at the anchor): no catenary"))
        };
        let unit = match &solved {
            Ok(s) if span > 0.0 => {
                let e_h = horizontal / span;
                (e_h * s.horizontal_force + Vector3::z() * s.vertical_force) / s.anchor_tension
            }
            _ => g.unit,
        };
        let m = arm.cross(&unit);
        let col = [unit.x, unit.y, unit.z, m.x, m.y, m.z];
        w_mat.column_mut(i).copy_from_slice(&col);
        match solved {
            Ok(state) => {
                let wrap = route.pulley.radius * g.wrap_angle;
                // NB: the wrapped cable at the pulley-end tension, linear law.
                let strain = (state.pulley_tension - config.cable.reference_tension)
                    / config.cable_law.axial_rigidity().unwrap_or(f64::INFINITY);
                out.push(CatenaryCable {
                    state,
                    unstretched_length: state.unstretched_length + wrap / (1.0 + strain),
                });
            }
            Err(why) => {
                if first_error.is_none() {
                    first_error = Some(format!("cable {}: {why}", route.name));
                }
            }
        }
    }
    match first_error {
        None => Ok(()),
        Some(e) => Err(e),
    }
}

/// What [`solve_catenary`] settled.
pub struct CatenaryOutcome {
    /// The verdict, as a tension distribution's.
    pub solve: Solve,
    /// The catenaries at the final tensions, when feasible; `Err` says why a cable has
    /// none (the verdict stands).
    pub cables: Result<Vec<CatenaryCable>, String>,
}

/// Solves one load case under the catenary: `w_mat` holds the straight structure
/// matrix on entry and the last iterate's on return, `t` the tensions.
///
/// `feasible` only when the tensions balance `w` through the catenary end forces of
/// those same tensions within [`BALANCE_TOLERANCE`] and the limits hold; `infeasible`
/// when the distribution is proved infeasible with the directions of the last
/// iterate's tensions (the straight ones at the first); `solver_error` with
/// [`NOT_CONVERGED`] when the fixed point is not reached in [`MAX_ITERATIONS`].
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
    let mut solve = distributor.solve(w_mat, w, t);
    let mut cables = Vec::with_capacity(t.len());
    let mut previous = vec![0.0; t.len()];
    for _ in 0..MAX_ITERATIONS {
        if solve.outcome != Outcome::Feasible {
            return CatenaryOutcome {
                solve,
                cables: Ok(Vec::new()),
            };
        }
        previous.copy_from_slice(t);
        let columns = catenary_columns(cable, config, pose, geometry, t, w_mat, &mut cables);
        let recovered = solve.recovered_by;
        solve = distributor.solve(w_mat, w, t);
        solve.recovered_by = solve.recovered_by.or(recovered);
        if solve.outcome != Outcome::Feasible {
            continue; // returned above
        }
        let scale = crate::distribution::problem_scale(w, distributor.limits(), t);
        let change = t
            .iter()
            .zip(&previous)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        if change <= CONVERGENCE * scale {
            // The final check: the columns of these very tensions.
            let columns = columns.and_then(|()| {
                catenary_columns(cable, config, pose, geometry, t, w_mat, &mut cables)
            });
            let limits = *distributor.limits();
            if !verify_feasible(w_mat, w, &limits, t, BALANCE_TOLERANCE) {
                solve.outcome = Outcome::SolverError(
                    "catenary: the converged tensions do not balance the wrench".into(),
                );
            }
            return CatenaryOutcome {
                solve,
                cables: columns.map(|()| cables),
            };
        }
    }
    if solve.outcome == Outcome::Feasible {
        solve.outcome = Outcome::SolverError(NOT_CONVERGED.into());
    }
    CatenaryOutcome {
        solve,
        cables: Ok(Vec::new()),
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

    /// MODEL.md 10: `w -> 0` is the straight linear cable. No weight takes the linear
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
