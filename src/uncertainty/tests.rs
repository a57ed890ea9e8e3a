//! The draws, the report's reading, and the robust map against a known truth.

use super::*;
use crate::workspace::{Analysis, PointStatus, Robustness};

const PAPER: &str = "configs/paper.toml";

fn paper() -> Config {
    Config::load(PAPER.as_ref(), &["grid.step=0.1".to_string()]).unwrap()
}

/// A report over `names` with covariance `matrix` (row-major).
fn report(names: &[&str], matrix: &[f64]) -> String {
    let n = names.len();
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|a| matrix[a * n..(a + 1) * n].to_vec())
        .collect();
    serde_json::json!({"covariance": {"parameters": names, "matrix": rows}}).to_string()
}

#[test]
fn splitmix64_is_the_published_generator() {
    // The first outputs of SplitMix64 from seed 0 (the reference implementation's).
    let mut r = SplitMix64::new(0);
    assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
    assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    assert_eq!(r.next_u64(), 0x06C4_5D18_8009_454F);
}

#[test]
fn normals_have_zero_mean_and_unit_variance() {
    let mut r = SplitMix64::new(7);
    let n = 200_000;
    let xs: Vec<f64> = (0..n).map(|_| r.normal_cosine()).collect();
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    // 5 standard errors: sqrt(1/n) and sqrt(2/n).
    assert!(mean.abs() < 5.0 * (1.0 / n as f64).sqrt(), "{mean}");
    assert!((var - 1.0).abs() < 5.0 * (2.0 / n as f64).sqrt(), "{var}");
    let tail = xs.iter().filter(|x| x.abs() > 1.96).count() as f64 / n as f64;
    assert!((tail - 0.05).abs() < 0.003, "{tail}");
}

/// The draws' sample covariance is the report's (a correlated pair and an
/// independent one), and the parameters outside the analysis are held.
#[test]
fn draws_have_the_report_s_covariance() {
    let config = paper();
    let (s1, s2, rho, s3) = (0.002, 0.001, -0.6, 0.0005);
    let c12 = rho * s1 * s2;
    let text = report(
        &[
            "pulley_position.P1.x",
            "anchor_position.P3.z",
            "pulley_radius.radius",
            "length_offset.P1",
        ],
        &[
            s1 * s1,
            c12,
            0.0,
            0.0,
            c12,
            s2 * s2,
            0.0,
            0.0,
            0.0,
            0.0,
            s3 * s3,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0,
        ],
    );
    let unc = Uncertainty::from_report(&text, "r.json", &config).unwrap();
    assert_eq!(unc.held, ["length_offset.P1"]);
    let n = 20_000;
    let draws = unc.draws(&config, n, 3).unwrap();
    let d: Vec<[f64; 3]> = draws
        .iter()
        .map(|c| {
            [
                c.routes[0].pulley.point.x - config.routes[0].pulley.point.x,
                c.routes[2].anchor.z - config.routes[2].anchor.z,
                c.routes[5].pulley.radius - config.routes[5].pulley.radius,
            ]
        })
        .collect();
    let cov = |a: usize, b: usize| d.iter().map(|x| x[a] * x[b]).sum::<f64>() / n as f64;
    // Sample variances within 5 standard errors (sqrt(2/n) relative).
    let tol = 5.0 * (2.0 / n as f64).sqrt();
    assert!((cov(0, 0) / (s1 * s1) - 1.0).abs() < tol);
    assert!((cov(1, 1) / (s2 * s2) - 1.0).abs() < tol);
    assert!((cov(2, 2) / (s3 * s3) - 1.0).abs() < tol);
    assert!((cov(0, 1) / (s1 * s2) - rho).abs() < tol);
    assert!((cov(0, 2) / (s1 * s3)).abs() < tol);
    // The same seed gives the same draws; the anchor's calibration follows the anchor.
    let again = unc.draws(&config, 5, 3).unwrap();
    for (a, b) in again.iter().zip(&draws) {
        assert_eq!(a.routes[0].pulley.point, b.routes[0].pulley.point);
    }
    let a = &draws[0];
    let moved = a.calibration.anchor_offsets[2][2] - config.calibration.anchor_offsets[2][2];
    assert!((moved - (a.routes[2].anchor.z - config.routes[2].anchor.z)).abs() < 1e-15);
}

/// A radius uncertainty as large as the radius: draws below zero are redrawn, so every
/// drawn radius is >= 0 and the draws are the truncated Gaussian (about half rejected:
/// the mean of a normal truncated at its mean is sigma sqrt(2 / pi) above it).
#[test]
fn negative_radii_are_drawn_again() {
    let mut config = paper();
    for r in &mut config.routes {
        r.pulley.radius = 0.0;
    }
    let s = 0.01;
    let unc = Uncertainty::from_report(&report(&["pulley_radius.radius"], &[s * s]), "r", &config)
        .unwrap();
    let n = 4000;
    let draws = unc.draws(&config, n, 1).unwrap();
    assert!(draws
        .iter()
        .all(|c| c.routes.iter().all(|r| r.pulley.radius >= 0.0)));
    let mean = draws.iter().map(|c| c.routes[0].pulley.radius).sum::<f64>() / n as f64;
    let want = s * (2.0 / std::f64::consts::PI).sqrt();
    assert!(
        (mean - want).abs() < 5.0 * s / (n as f64).sqrt(),
        "{mean} vs {want}"
    );
}

#[test]
fn a_bad_report_is_a_data_error() {
    let config = paper();
    let cases = [
        ("{}", "no `covariance`"),
        (
            r#"{"covariance": {"parameters": ["pulley_position.Q9.x"], "matrix": [[1e-6]]}}"#,
            "Q9",
        ),
        (
            r#"{"covariance": {"parameters": ["pulley_position.P1.w"], "matrix": [[1e-6]]}}"#,
            "axis",
        ),
        (
            r#"{"covariance": {"parameters": ["pulley_radius.radius"], "matrix": [[-1e-6]]}}"#,
            "negative",
        ),
        (
            r#"{"covariance": {"parameters": ["pulley_radius.radius"], "matrix": [[null]]}}"#,
            "finite",
        ),
        (
            r#"{"covariance": {"parameters": ["a.b", "c.d"], "matrix": [[1, 0.5], [0, 1]]}}"#,
            "symmetric",
        ),
        (
            r#"{"covariance": {"parameters": ["a.b"], "matrix": []}}"#,
            "rows",
        ),
        (
            r#"{"covariance": {"parameters": ["pulley_position.P1.x", "pulley_position.P1.y"], "matrix": [[1e-6, 2e-6], [2e-6, 1e-6]]}}"#,
            "semi-definite",
        ),
    ];
    for (text, says) in cases {
        match Uncertainty::from_report(text, "r.json", &config) {
            Err(e @ Error::Data { .. }) => assert!(e.to_string().contains(says), "{e}"),
            other => panic!("{text}: {other:?}"),
        }
    }
}

/// Every point of `config`'s grid: the nominal status and `p_feasible` under `unc`.
fn robust_map(
    config: &Config,
    unc: &Uncertainty,
    samples: usize,
    seed: u64,
) -> Vec<(PointStatus, f64)> {
    let draws = unc.draws(config, samples, seed).unwrap();
    let rob = Robustness::new(Method::Sampled, &draws, Some(0.9), 3.0);
    let analysis = Analysis::new(config).with_robustness(Some(&rob));
    let mut ev = analysis.evaluator();
    let grid = config.grid.clone().unwrap();
    (0..grid.len())
        .map(|i| {
            let rec = ev.evaluate(grid.point(i));
            let r = rec.robust.unwrap();
            assert_eq!(r.robust, Some(r.p_feasible.unwrap() >= 0.9));
            (rec.status, r.p_feasible.unwrap())
        })
        .collect()
}

/// Zero covariance, or no parameter that enters the analysis: every draw is the
/// nominal robot, so `p_feasible` is 0 or 1 and says what the nominal verdict says.
#[test]
fn without_uncertainty_p_feasible_is_the_nominal_verdict() {
    let config = Config::load(
        PAPER.as_ref(),
        &["grid.step=0.1".into(), "cable.tension_max=900".into()],
    )
    .unwrap();
    let zero = report(&["pulley_position.P1.x", "pulley_radius.radius"], &[0.0; 4]);
    let none = report(&[], &[]);
    let held = report(&["length_offset.P2"], &[1e-4]);
    for text in [zero, none, held] {
        let unc = Uncertainty::from_report(&text, "r", &config).unwrap();
        let map = robust_map(&config, &unc, 8, 5);
        assert!(map.iter().any(|m| m.0 == PointStatus::Feasible));
        assert!(map.iter().any(|m| m.0 != PointStatus::Feasible));
        for (status, p) in map {
            assert_eq!(
                p,
                if status == PointStatus::Feasible {
                    1.0
                } else {
                    0.0
                }
            );
        }
    }
}

/// Simulated measurements of a robot whose pulleys are off their declared points:
/// fit, then the robust workspace of the fitted robot (`p_feasible >= 0.9`) must lie
/// inside the truth's workspace at a rate of at least 0.9, over several seeds. The
/// rate counts every robust point, so it is also checked on the robust points where
/// the fitted robot is uncertain (`p_feasible < 1`), where it is not trivially met.
#[test]
fn the_truth_s_workspace_holds_the_robust_workspace_at_the_stated_rate() {
    truth_inside_robust(1..=3);
}

/// The same over 20 seeds (about a minute; `cargo test --release -- --ignored`).
#[test]
#[ignore]
fn the_truth_s_workspace_holds_the_robust_workspace_over_many_seeds() {
    truth_inside_robust(1..=20);
}

fn truth_inside_robust(seeds: std::ops::RangeInclusive<u64>) {
    use crate::fit::measurements::read_measurements;
    use crate::fit::report::run_fit;
    use crate::simulate::{simulate, truth_from_str, SimulateOptions};
    let robot = include_str!("../fit/test_robot.toml")
        .replace("tension_max = 3000.0", "tension_max = 1200.0")
        .replace("step = 0.1", "step = 0.05");
    let offsets = [
        ("P1", [0.012, -0.006, 0.009]),
        ("P6", [-0.008, 0.005, 0.004]),
    ];
    let table: Vec<String> = offsets
        .iter()
        .map(|(c, d)| format!("{c} = [{}, {}, {}]", d[0], d[1], d[2]))
        .collect();
    let src = format!(
        "{robot}\n[effects]\npulley_position = {{ {} }}\n",
        table.join(", ")
    );
    let (truth, effects) = truth_from_str(&src, "truth.toml").unwrap();
    let declared = Config::from_str_with_sets(&robot, "robot.toml", &[]).unwrap();
    let mut true_robot = declared.clone();
    for (c, d) in offsets {
        let i = true_robot.routes.iter().position(|r| r.name == c).unwrap();
        true_robot.routes[i].pulley.point += nalgebra::Vector3::from(d);
    }
    let truth_map: Vec<bool> = {
        let a = Analysis::new(&true_robot);
        let mut ev = a.evaluator();
        let grid = true_robot.grid.clone().unwrap();
        (0..grid.len())
            .map(|i| ev.evaluate(grid.point(i)).status == PointStatus::Feasible)
            .collect()
    };
    let outside = truth_map.iter().filter(|t| !**t).count();
    assert!(outside > 50 && outside < truth_map.len() - 50, "{outside}");
    let (mut robust, mut hits, mut uncertain, mut uncertain_hits) = (0, 0, 0, 0);
    for seed in seeds {
        // NB: few poses and a coarse encoder, so that the pulley points are uncertain
        // by millimetres and the robust set differs from the nominal one.
        let opts = SimulateOptions {
            poses: 60,
            seed,
            noise_length: 1e-3,
            noise_tension: 0.5,
            tensions: true,
        };
        let csv = simulate(&truth, &effects, &opts).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("measurements.csv");
        std::fs::write(&path, &csv).unwrap();
        let meas = read_measurements(&path, declared.cable_count()).unwrap();
        let out = run_fit(&declared, &robot, &meas, &Default::default()).unwrap();
        let fitted = Config::from_str_with_sets(&out.fitted_toml, "fitted.toml", &[]).unwrap();
        let unc =
            Uncertainty::from_report(&out.report.to_string(), "report.json", &fitted).unwrap();
        assert!(
            unc.names.iter().any(|n| n.starts_with("pulley_position")),
            "{:?}",
            unc.names
        );
        let map = robust_map(&fitted, &unc, 64, seed);
        for ((_, p), t) in map.iter().zip(&truth_map) {
            if *p >= 0.9 {
                robust += 1;
                hits += usize::from(*t);
                if *p < 1.0 {
                    uncertain += 1;
                    uncertain_hits += usize::from(*t);
                }
            }
        }
    }
    let rate = hits as f64 / robust as f64;
    eprintln!("robust points {robust}, truly feasible {hits} ({rate:.4}); uncertain robust {uncertain}, truly feasible {uncertain_hits}");
    assert!(robust > 100, "{robust}");
    assert!(rate >= 0.9, "{rate}");
    // Where the fitted robot is uncertain the truth is feasible at p >= 0.9 on average;
    // a tolerance of 0.15 for the few such points and their correlation.
    if uncertain >= 10 {
        let r = uncertain_hits as f64 / uncertain as f64;
        assert!(r >= 0.75, "{uncertain_hits} of {uncertain}");
    }
}

/// The standard normal distribution function (Abramowitz and Stegun 7.1.26 for erf,
/// absolute error below 1.5e-7).
fn phi(z: f64) -> f64 {
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-x * x).exp();
    0.5 * (1.0 + z.signum() * erf)
}

/// The linear method against the draws on the paper robot with 1 mm on every pulley
/// coordinate: to first order the margin is normal with the linear sigma, so a point's
/// fraction of feasible draws is `Phi(m / sigma)`. Far from the boundary (|z| > 4) the
/// draws agree with the sign; near it, on at least 90 % of the points, within three
/// binomial standard errors of the draws plus 0.1 for the margin's curvature over a
/// few sigma (the margin is piecewise smooth, its secant over one sigma is not its
/// tangent).
#[test]
fn the_linear_worst_case_agrees_with_the_draws() {
    let config = Config::load(
        PAPER.as_ref(),
        &["grid.step=0.05".into(), "cable.tension_max=1500".into()],
    )
    .unwrap();
    let names: Vec<String> = (1..=8)
        .flat_map(|i| ["x", "y", "z"].map(|a| format!("pulley_position.P{i}.{a}")))
        .collect();
    let n = names.len();
    let s = 0.001;
    let cov: Vec<f64> = (0..n * n)
        .map(|k| if k / n == k % n { s * s } else { 0.0 })
        .collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let unc = Uncertainty::from_report(&report(&refs, &cov), "r", &config).unwrap();
    let samples = 256;
    let sampled = robust_map(&config, &unc, samples, 9);
    let mut plus_minus = Vec::new();
    for (sigma, v) in unc.principal() {
        for sign in [1.0, -1.0] {
            plus_minus.push(
                unc.apply(&config, (v.clone() * (sign * sigma)).as_slice())
                    .unwrap(),
            );
        }
    }
    assert_eq!(plus_minus.len(), 2 * n);
    let rob = Robustness::new(Method::Linear, &plus_minus, None, 2.0);
    let analysis = Analysis::new(&config)
        .with_margin(true)
        .with_robustness(Some(&rob));
    let mut ev = analysis.evaluator();
    let grid = config.grid.clone().unwrap();
    let (mut band, mut band_ok, mut far) = (0, 0, 0);
    for (i, (status, p)) in sampled.iter().enumerate() {
        let i = i as u64;
        let rec = ev.evaluate(grid.point(i));
        assert_eq!(rec.status, *status);
        let r = rec.robust.unwrap();
        let (Some(m), Some(sd)) = (rec.margin, r.margin_sigma) else {
            continue;
        };
        assert_eq!(
            m > 0.0,
            *status == PointStatus::Feasible,
            "{:?}",
            grid.point(i)
        );
        let worst = r.worst_margin.unwrap();
        assert!((worst - (m - 2.0 * sd)).abs() <= 1e-9 * m.abs().max(1.0));
        assert_eq!(
            r.robust,
            Some(worst > 0.0 && *status == PointStatus::Feasible)
        );
        let z = m / sd;
        if z.abs() > 4.0 {
            far += 1;
            assert!(
                if z > 0.0 { *p >= 0.98 } else { *p <= 0.02 },
                "z {z}, p {p}"
            );
        } else {
            band += 1;
            let want = phi(z);
            let tol = 3.0 * (want * (1.0 - want) / samples as f64).sqrt() + 0.1;
            band_ok += usize::from((p - want).abs() <= tol);
        }
    }
    eprintln!("far {far}, band {band}, agreeing {band_ok}");
    assert!(band >= 20 && far >= 100, "band {band}, far {far}");
    assert!(band_ok as f64 >= 0.9 * band as f64, "{band_ok} of {band}");
}
