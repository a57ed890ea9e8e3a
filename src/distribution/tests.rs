//! Tests of the tension distribution: invariants of feasible answers (residual, bounds,
//! KKT optimality, checked here independently of the code under test), constructed
//! infeasible cases, and the certificate checks.

use super::*;
use crate::config::Config;
use crate::kinematics::{structure_matrix, Pose};
use crate::wrench::{required_wrench, LoadCase};
use nalgebra::{DMatrix, DVector, Rotation3, Vector3, Vector6};
use proptest::prelude::*;

fn paper() -> Config {
    Config::load("configs/paper.toml".as_ref(), &[]).unwrap()
}

fn matrix_at(config: &Config, position: Vector3<f64>) -> Option<DMatrix<f64>> {
    let mut w = DMatrix::zeros(6, config.cable_count());
    let mut g = Vec::new();
    let pose = Pose {
        position,
        rotation: config.orientation,
    };
    structure_matrix(&config.routes, &pose, &mut w, &mut g).ok()?;
    Some(w)
}

/// Independent KKT check of `min |t|^2, W t = w, lo <= t <= hi` at `t`: with the bounds
/// active at `t`, stationarity `t = W^T mu + lambda_lo - lambda_up` must hold with
/// `lambda >= 0`. Returns `None` when too few free tensions determine `mu`.
fn kkt_violation(w_mat: &DMatrix<f64>, t: &[f64], lo: f64, hi: f64) -> Option<f64> {
    let n = t.len();
    let tol = 1e-6 * hi.max(1.0);
    let free: Vec<usize> = (0..n)
        .filter(|&i| t[i] > lo + tol && t[i] < hi - tol)
        .collect();
    if free.len() < 6 {
        return None;
    }
    // mu from the free components: W_free^T mu = t_free (least squares).
    let a = DMatrix::from_fn(free.len(), 6, |r, c| w_mat[(c, free[r])]);
    let b = DVector::from_iterator(free.len(), free.iter().map(|&i| t[i]));
    let svd = a.clone().svd(true, true);
    if svd.singular_values.min() < 1e-6 {
        return None;
    }
    let mu = svd.solve(&b, 1e-12).ok()?;
    let wt_mu = w_mat.transpose() * &mu;
    let scale = t.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let mut worst = 0.0f64;
    for i in 0..n {
        let g = t[i] - wt_mu[i];
        let v = if free.contains(&i) {
            g.abs() // must vanish
        } else if t[i] <= lo + tol {
            (-g).max(0.0) // lambda_lo = g >= 0
        } else {
            g.max(0.0) // lambda_up = -g >= 0
        };
        worst = worst.max(v / scale);
    }
    Some(worst)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Every feasible answer satisfies W t = w (1e-6 relative) and the bounds, and is
    /// the minimum-norm distribution (KKT); random poses, accelerations and limits.
    #[test]
    fn feasible_answers_hold_equalities_bounds_and_kkt(
        x in -0.3..0.3f64, y in -0.3..0.3f64, z in 0.1..0.7f64,
        ax in -100.0..100.0f64, ay in -100.0..100.0f64, az in -100.0..100.0f64,
        tmin in prop_oneof![Just(0.0), 0.0..50.0f64],
        tmax in prop_oneof![Just(4000.0), 100.0..4000.0f64],
    ) {
        let config = paper();
        let w_mat = matrix_at(&config, Vector3::new(x, y, z)).unwrap();
        let case = LoadCase::acceleration("c", Vector3::new(ax, ay, az));
        let w = required_wrench(&config.platform, &Rotation3::identity(), &config.gravity, &case);
        let limits = TensionLimits { min: tmin, max: tmax };
        let mut d = TensionDistributor::new(8, limits, SolverSettings::default());
        let mut t = vec![0.0; 8];
        let s = d.solve(&w_mat, &w, &mut t);
        prop_assert!(!matches!(s.outcome, Outcome::SolverError(_)), "{:?}", s);
        if s.outcome == Outcome::Feasible {
            let tv = DVector::from_column_slice(&t);
            let r = &w_mat * &tv - DVector::from_column_slice(w.as_slice());
            let scale = w.amax().max(tv.amax()).max(1.0);
            prop_assert!(r.amax() <= 1e-6 * scale, "residual {}", r.amax());
            prop_assert!(t.iter().all(|&v| v >= tmin && v <= tmax));
            if let Some(v) = kkt_violation(&w_mat, &t, tmin, tmax) {
                prop_assert!(v < 1e-6, "KKT violation {v}");
            }
        }
    }
}

#[test]
fn centre_of_paper_robot_is_feasible_and_symmetric_enough() {
    let config = paper();
    let w_mat = matrix_at(&config, Vector3::new(0.0, 0.0, 0.4)).unwrap();
    let w = Vector6::new(0.0, 0.0, 9.81, 0.0, 0.0, 0.0);
    let mut d = TensionDistributor::new(8, config.limits, SolverSettings::default());
    let mut t = vec![0.0; 8];
    let s = d.solve(&w_mat, &w, &mut t);
    assert_eq!(s.outcome, Outcome::Feasible);
    // Holding 9.81 N needs at least 9.81 N of upward pull in total.
    let up: f64 = (0..8).map(|i| t[i] * w_mat[(2, i)]).sum();
    assert!((up - 9.81).abs() < 1e-6, "{up}");
}

/// At the centre, 100 m/s^2 along X needs about 72 N in the most loaded cable.
#[test]
fn tension_limit_makes_a_point_infeasible_by_tension_max() {
    let config = paper();
    let w_mat = matrix_at(&config, Vector3::new(0.0, 0.0, 0.4)).unwrap();
    let w = Vector6::new(100.0, 0.0, 9.81, 0.0, 0.0, 0.0);
    for method in [SolverMethod::Clarabel, SolverMethod::Auto] {
        let settings = SolverSettings {
            method,
            ..SolverSettings::default()
        };
        // t_max = 40 N: infeasible, but within 10 t_max it is feasible: the limit is the cause.
        let mut d = TensionDistributor::new(
            8,
            TensionLimits {
                min: 0.0,
                max: 40.0,
            },
            settings.clone(),
        );
        let mut t = vec![0.0; 8];
        assert_eq!(d.solve(&w_mat, &w, &mut t).outcome, Outcome::Infeasible);
        assert_eq!(
            d.solve_without_upper_limit(&w_mat, &w, &mut t).outcome,
            Outcome::Feasible
        );
        let most = t.iter().cloned().fold(0.0, f64::max);
        assert!(most > 40.0 && most <= 400.0, "{method:?}: {most}");
        // t_max = 1 N: even 10 N per cable cannot do it.
        let mut d = TensionDistributor::new(8, TensionLimits { min: 0.0, max: 1.0 }, settings);
        assert_eq!(d.solve(&w_mat, &w, &mut t).outcome, Outcome::Infeasible);
        assert_eq!(
            d.solve_without_upper_limit(&w_mat, &w, &mut t).outcome,
            Outcome::Infeasible
        );
    }
}

#[test]
fn wrench_no_cable_can_give_is_infeasible_by_tension_min() {
    // Only the four upper cables: they can pull up, never down.
    let config = paper();
    let full = matrix_at(&config, Vector3::new(0.0, 0.0, 0.4)).unwrap();
    let w_mat = full.columns(0, 4).into_owned();
    let w = Vector6::new(0.0, 0.0, -50.0, 0.0, 0.0, 0.0);
    let mut d = TensionDistributor::new(4, config.limits, SolverSettings::default());
    let mut t = vec![0.0; 4];
    assert_eq!(d.solve(&w_mat, &w, &mut t).outcome, Outcome::Infeasible);
    assert_eq!(
        d.solve_without_upper_limit(&w_mat, &w, &mut t).outcome,
        Outcome::Infeasible
    );
}

#[test]
fn hand_made_certificate_is_accepted_and_bogus_ones_rejected() {
    let config = paper();
    let full = matrix_at(&config, Vector3::new(0.0, 0.0, 0.4)).unwrap();
    let w_mat = full.columns(0, 4).into_owned();
    let limits = TensionLimits {
        min: 0.0,
        max: 4000.0,
    };
    let w = Vector6::new(0.0, 0.0, -50.0, 0.0, 0.0, 0.0);
    // y = e_z: y.(W t) = sum u_z t >= 0 over the box, but y.w = -50.
    let y = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    assert!((0..4).all(|i| w_mat[(2, i)] > 0.0));
    assert!(verify_infeasible(&w_mat, &w, &limits, &y));
    // Either sign of y proves it.
    let minus_y = [0.0, 0.0, -1.0, 0.0, 0.0, 0.0];
    assert!(verify_infeasible(&w_mat, &w, &limits, &minus_y));
    // The same y proves nothing about an upward wrench the cables can give...
    let up = Vector6::new(0.0, 0.0, 50.0, 0.0, 0.0, 0.0);
    assert!(!verify_infeasible(&w_mat, &up, &limits, &y));
    // ...unless it needs more than the limits allow: sum u_z t <= 4000 sum u_z.
    let uz: f64 = (0..4).map(|i| w_mat[(2, i)]).sum();
    let huge = Vector6::new(0.0, 0.0, 4000.0 * uz * 1.01, 0.0, 0.0, 0.0);
    assert!(verify_infeasible(&w_mat, &huge, &limits, &y));
    let edge = Vector6::new(0.0, 0.0, 4000.0 * uz * 0.999, 0.0, 0.0, 0.0);
    assert!(!verify_infeasible(&w_mat, &edge, &limits, &y));
    // Zero and non-finite multipliers prove nothing.
    assert!(!verify_infeasible(&w_mat, &w, &limits, &[0.0; 6]));
    let nan = [f64::NAN, 0.0, 1.0, 0.0, 0.0, 0.0];
    assert!(!verify_infeasible(&w_mat, &w, &limits, &nan));
}

#[test]
fn verify_feasible_checks_residual_and_bounds_and_clamps() {
    let w_mat = DMatrix::from_fn(6, 6, |i, j| if i == j { 1.0 } else { 0.0 });
    let w = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 0.0);
    let limits = TensionLimits {
        min: 0.0,
        max: 10.0,
    };
    let mut t = vec![1.0, 2.0, 3.0, 4.0, 5.0, -1e-9];
    assert!(verify_feasible(&w_mat, &w, &limits, &mut t, 1e-6));
    assert_eq!(
        t[5], 0.0,
        "a tiny violation within tolerance is clamped to the bound"
    );
    let mut off = vec![1.0, 2.0, 3.0, 4.0, 5.1, 0.0];
    assert!(!verify_feasible(&w_mat, &w, &limits, &mut off, 1e-6));
    let mut out = vec![1.0, 2.0, 3.0, 4.0, 5.0, -0.5];
    let w0 = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, -0.5);
    assert!(!verify_feasible(&w_mat, &w0, &limits, &mut out, 1e-6));
    let mut nan = vec![f64::NAN; 6];
    assert!(!verify_feasible(&w_mat, &w, &limits, &mut nan, 1e-6));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// The exact method agrees with clarabel: same verdict, tensions within 1e-6
    /// relative or 1e-6 N, over random poses, radii, accelerations and limits
    /// (including tight limits with active bounds and infeasible cases).
    #[test]
    fn exact_method_agrees_with_clarabel(
        x in -0.35..0.35f64, y in -0.35..0.35f64, z in 0.05..0.75f64,
        radius in prop_oneof![Just(0.0), 0.0..0.05f64],
        ax in -150.0..150.0f64, ay in -150.0..150.0f64, az in -150.0..150.0f64,
        tmin in prop_oneof![Just(0.0), 0.0..50.0f64],
        tmax in prop_oneof![Just(4000.0), 60.0..4000.0f64],
    ) {
        let config = Config::load("configs/paper.toml".as_ref(), &[format!("pulley.radius={radius}")]).unwrap();
        let Some(w_mat) = matrix_at(&config, Vector3::new(x, y, z)) else { return Ok(()) };
        let case = LoadCase::acceleration("c", Vector3::new(ax, ay, az));
        let w = required_wrench(&config.platform, &Rotation3::identity(), &config.gravity, &case);
        let limits = TensionLimits { min: tmin, max: tmax };
        let run = |method| {
            let settings = SolverSettings { method, ..SolverSettings::default() };
            let mut d = TensionDistributor::new(8, limits, settings);
            let mut t = vec![0.0; 8];
            let s = d.solve(&w_mat, &w, &mut t);
            (s, t)
        };
        let (sc, tc) = run(SolverMethod::Clarabel);
        let (se, te) = run(SolverMethod::Nullspace);
        prop_assert_eq!(&sc.outcome, &se.outcome);
        if sc.outcome == Outcome::Feasible {
            for i in 0..8 {
                let tol = 1e-6f64.max(1e-6 * tc[i].abs().max(te[i].abs()));
                prop_assert!((tc[i] - te[i]).abs() <= tol, "t{}: {} vs {}", i + 1, tc[i], te[i]);
            }
        }
    }
}

/// A rank-deficient structure matrix (every moment row zero: rank 3)
/// cannot be certified by the exact method: `nullspace` says so, `auto` falls back.
#[test]
fn degenerate_structure_matrix_falls_back_to_clarabel() {
    // Eight cables meeting at the platform centre: no moments at all, rank 3.
    let config = paper();
    let mut w_mat = matrix_at(&config, Vector3::new(0.0, 0.0, 0.4)).unwrap();
    for j in 0..8 {
        for i in 3..6 {
            w_mat[(i, j)] = 0.0;
        }
    }
    let w = Vector6::new(0.0, 0.0, 9.81, 0.0, 0.0, 0.0);
    let mut t = vec![0.0; 8];
    let mut strict = TensionDistributor::new(
        8,
        config.limits,
        SolverSettings {
            method: SolverMethod::Nullspace,
            ..SolverSettings::default()
        },
    );
    assert!(matches!(
        strict.solve(&w_mat, &w, &mut t).outcome,
        Outcome::SolverError(_)
    ));
    let mut auto = TensionDistributor::new(
        8,
        config.limits,
        SolverSettings {
            method: SolverMethod::Auto,
            ..SolverSettings::default()
        },
    );
    let s = auto.solve(&w_mat, &w, &mut t);
    assert_eq!(s.outcome, Outcome::Feasible);
    assert_eq!(s.recovered_by, Some(Recovery::ClarabelFallback));
    // The fallback's answer holds the weight.
    let up: f64 = (0..8).map(|i| t[i] * w_mat[(2, i)]).sum();
    assert!((up - 9.81).abs() < 1e-6);
}

/// Cases of the scale property test: 48 in `cargo test`, more with
/// `PROPTEST_CASES=20000 cargo test --release --lib large_ratio`.
fn scale_cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(48)
}

/// KKT of `min |t|^2, W t = w, lo <= t <= hi` at a feasible `t`, every tolerance
/// relative to the problem's own numbers (|t|, |w|), not to the bounds: `mu` from the
/// free tensions (least squares), then `t - W^T mu` must vanish on free cables and
/// have the sign of a bound multiplier on held ones. `None` if fewer than six free
/// tensions of full rank determine `mu`.
fn kkt_violation_relative(
    w_mat: &DMatrix<f64>,
    w: &Vector6<f64>,
    t: &[f64],
    lo: f64,
    hi: f64,
) -> Option<f64> {
    let n = t.len();
    let scale = t.iter().fold(w.amax(), |m, x| m.max(x.abs()));
    // NB: a held bound is met exactly (solvers and the snap put it there).
    let free: Vec<usize> = (0..n).filter(|&i| t[i] > lo && t[i] < hi).collect();
    if free.len() < 6 {
        return None;
    }
    let a = DMatrix::from_fn(free.len(), 6, |r, c| w_mat[(c, free[r])]);
    let b = DVector::from_iterator(free.len(), free.iter().map(|&i| t[i]));
    let svd = a.svd(true, true);
    if svd.singular_values.min() < 1e-6 * svd.singular_values.max() {
        return None;
    }
    let mu = svd.solve(&b, 0.0).ok()?;
    let wt_mu = w_mat.transpose() * &mu;
    let mut worst = 0.0f64;
    for i in 0..n {
        let g = t[i] - wt_mu[i];
        let v = if free.contains(&i) {
            g.abs()
        } else if t[i] == lo {
            (-g).max(0.0)
        } else {
            g.max(0.0)
        };
        worst = worst.max(v / scale);
    }
    Some(worst)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(scale_cases()))]

    /// Tolerances follow the problem, not `tension_max`: for `tension_max / |w|` from 1
    /// to 1e15 (and platforms from 1e-8 to 100 kg), every method gives the same
    /// verdict; each feasible answer, as returned, balances the wrench to 1e-6 |w|,
    /// lies within its limits and is the optimum (KKT); the three answers agree.
    #[test]
    fn large_ratio_of_tension_max_to_wrench_keeps_answers_exact(
        x in -0.3..0.3f64, y in -0.3..0.3f64, z in 0.1..0.7f64,
        ax in -100.0..100.0f64, ay in -100.0..100.0f64, az in -100.0..100.0f64,
        log_mass in -8.0..2.0f64,
        log_ratio in 0.0..15.0f64,
        tmin_fraction in prop_oneof![Just(0.0), 0.0..0.2f64],
    ) {
        let config = paper();
        let w_mat = matrix_at(&config, Vector3::new(x, y, z)).unwrap();
        let mut platform = config.platform.clone();
        platform.mass = 10f64.powf(log_mass);
        let case = LoadCase::acceleration("c", Vector3::new(ax, ay, az));
        let w = required_wrench(&platform, &Rotation3::identity(), &config.gravity, &case);
        let limits = TensionLimits {
            min: tmin_fraction * w.amax(),
            max: 10f64.powf(log_ratio) * w.amax(),
        };
        let mut answers = Vec::new();
        for method in SolverMethod::ALL {
            let settings = SolverSettings { method, ..SolverSettings::default() };
            let mut d = TensionDistributor::new(8, limits, settings);
            let mut t = vec![0.0; 8];
            let s = d.solve(&w_mat, &w, &mut t);
            prop_assert!(!matches!(s.outcome, Outcome::SolverError(_)), "{:?}: {:?}", method, s);
            if s.outcome == Outcome::Feasible {
                let tv = DVector::from_column_slice(&t);
                let r = (&w_mat * &tv - DVector::from_column_slice(w.as_slice())).amax();
                prop_assert!(r <= 1e-6 * w.amax(), "{:?}: |Wt - w| = {} of {}", method, r, w.amax());
                prop_assert!(t.iter().all(|&v| v >= limits.min && v <= limits.max), "{:?}: {:?}", method, t);
                if let Some(v) = kkt_violation_relative(&w_mat, &w, &t, limits.min, limits.max) {
                    prop_assert!(v < 1e-6, "{:?}: KKT violation {}", method, v);
                }
            }
            answers.push((method, s.outcome, t));
        }
        let (_, o0, t0) = &answers[1];
        for (method, o, t) in &answers {
            prop_assert_eq!(o, o0, "{:?} against nullspace", method);
            if *o == Outcome::Feasible {
                let scale = t0.iter().fold(w.amax(), |m, x| m.max(x.abs()));
                for i in 0..8 {
                    prop_assert!((t[i] - t0[i]).abs() <= 1e-6 * scale,
                        "{:?} t{}: {} against {}", method, i + 1, t[i], t0[i]);
                }
            }
        }
    }
}

/// A point's answer does not depend on what the reused clarabel solver saw before:
/// the same bits from a fresh distributor and from one that solved other points
/// first, on the normal clarabel path and on the fallback of a rank-deficient W.
#[test]
fn reused_clarabel_solver_carries_no_state_between_points() {
    let config = paper();
    let positions = [
        Vector3::new(0.1, -0.05, 0.35),
        Vector3::new(-0.2, 0.15, 0.55),
        Vector3::new(0.25, 0.2, 0.15),
        Vector3::new(0.0, 0.0, 0.4),
        Vector3::new(-0.3, -0.3, 0.1),
    ];
    let wrenches = [
        Vector6::new(100.0, 0.0, 9.81, 0.0, 0.0, 0.0),
        Vector6::new(0.0, -50.0, 30.0, 0.0, 0.0, 0.0),
        Vector6::new(3.0, 2.0, 9.81, 0.0, 0.0, 0.0),
    ];
    for concurrent in [false, true] {
        let problems: Vec<(DMatrix<f64>, Vector6<f64>)> = positions
            .iter()
            .flat_map(|p| {
                let mut m = matrix_at(&config, *p).unwrap();
                if concurrent {
                    // Every cable at the platform centre: rank 3, no polish.
                    m.rows_mut(3, 3).fill(0.0);
                }
                wrenches.iter().map(move |w| (m.clone(), *w))
            })
            .collect();
        for method in [SolverMethod::Clarabel, SolverMethod::Auto] {
            let settings = SolverSettings {
                method,
                ..SolverSettings::default()
            };
            let fresh: Vec<(Solve, Vec<f64>)> = problems
                .iter()
                .map(|(m, w)| {
                    let mut d = TensionDistributor::new(8, config.limits, settings.clone());
                    let mut t = vec![0.0; 8];
                    (d.solve(m, w, &mut t), t)
                })
                .collect();
            // One distributor, the problems in two different orders.
            for order in [false, true] {
                let mut d = TensionDistributor::new(8, config.limits, settings.clone());
                let mut idx: Vec<usize> = (0..problems.len()).collect();
                if order {
                    idx.reverse();
                }
                for i in idx {
                    let (m, w) = &problems[i];
                    let mut t = vec![0.0; 8];
                    let s = d.solve(m, w, &mut t);
                    assert_eq!(s, fresh[i].0, "{method:?} problem {i}");
                    let same = t
                        .iter()
                        .zip(&fresh[i].1)
                        .all(|(a, b)| a.to_bits() == b.to_bits());
                    assert!(
                        same,
                        "{method:?} concurrent={concurrent} problem {i}: {t:?} against {:?}",
                        fresh[i].1
                    );
                }
            }
        }
    }
}
