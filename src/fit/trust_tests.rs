//! Recovery tests of what the user can tell `fit` (hold-outs, bounds, priors, noise,
//! the effect list, relative encoders) and of what it refuses to fit (parameters the
//! data cannot see, a model that no longer follows the pose). Every fitted config is
//! run through `analyze`.

use super::measurements::read_measurements;
use super::report::{run_fit, FitOutcome};
use super::settings::{FitSettings, Holdout};
use super::tests::{analyze_fitted, temp_file};
use crate::config::Config;
use crate::simulate::{simulate, truth_from_str, SimulateOptions};

const ROBOT: &str = include_str!("test_robot.toml");

/// A planar suspended robot: four pulleys above and the (point-mass) platform in the
/// plane y = 0.
pub(super) const PLANAR: &str = r#"
name = "planar4"
gravity = [0.0, 0.0, -9.81]
[platform]
mass = 2.0
inertia = [0.01, 0.01, 0.01]
[cable]
diameter = 0.002
tension_min = 0.0
tension_max = 1000.0
model = "rigid"
[pulley]
radius = 0.0
axis = [0.0, 0.0, 1.0]
[[cables]]
name = "A"
pulley = [-1.0, 0.0, 2.0]
anchor = [0.0, 0.0, 0.0]
[[cables]]
name = "B"
pulley = [1.0, 0.0, 2.0]
anchor = [0.0, 0.0, 0.0]
[[cables]]
name = "C"
pulley = [-0.5, 0.0, 2.2]
anchor = [0.0, 0.0, 0.0]
[[cables]]
name = "D"
pulley = [0.5, 0.0, 2.2]
anchor = [0.0, 0.0, 0.0]
[grid]
x = [-0.4, 0.4]
y = [0.0, 0.0]
z = [0.6, 1.4]
step = 0.2
"#;

/// Simulated measurements of `robot` with `effects`, as the CSV text.
pub(super) fn measure(robot: &str, effects: &str, seed: u64, poses: usize, noise: f64) -> String {
    let src = format!("{robot}\n[effects]\n{effects}");
    let (truth, eff) = truth_from_str(&src, "truth.toml").unwrap();
    let opts = SimulateOptions {
        poses,
        seed,
        noise_length: noise,
        noise_tension: 0.5,
        tensions: true,
    };
    simulate(&truth, &eff, &opts).unwrap()
}

/// Fits `csv` from the plain `robot` with `settings`, and runs the fitted config
/// through `analyze`.
pub(super) fn fit(tag: &str, robot: &str, csv: &str, settings: &FitSettings) -> FitOutcome {
    let path = temp_file(&format!("trust-{tag}.csv"), csv);
    let declared = Config::from_str_with_sets(robot, "robot.toml", &[]).unwrap();
    let meas = read_measurements(&path, declared.cable_count()).unwrap();
    let out = run_fit(&declared, robot, &meas, settings).unwrap();
    eprintln!("{tag}:\n{}", out.table);
    analyze_fitted(&format!("trust-{tag}"), &out.fitted_toml);
    out
}

pub(super) fn step<'a>(out: &'a FitOutcome, effect: &str) -> Option<&'a super::Step> {
    out.steps
        .iter()
        .find(|s| s.effect == effect && s.removed.is_none())
}

pub(super) fn value(out: &FitOutcome, effect: &str, name: &str) -> (f64, f64) {
    let s = step(out, effect).unwrap_or_else(|| panic!("{effect} not kept:\n{}", out.table));
    let p = s
        .parameters
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("{effect} has no {name}"));
    (p.value, p.stderr)
}

#[track_caller]
pub(super) fn near(out: &FitOutcome, effect: &str, name: &str, truth: f64, sigmas: f64) {
    let (v, se) = value(out, effect, name);
    assert!(
        se.is_finite() && (v - truth).abs() <= sigmas * se,
        "{effect}.{name} = {v} ± {se}, truth {truth}\n{}",
        out.table
    );
}

/// Measurements of the planar robot whose pulley A truly sits at `A + offset`: random
/// in-plane positions, straight-line lengths (rigid cables, no radius) with a
/// deterministic +-0.1 mm pattern of noise, no tensions.
pub(super) fn planar_csv(offset: [f64; 3], poses: usize) -> String {
    let pulleys = [
        [-1.0 + offset[0], offset[1], 2.0 + offset[2]],
        [1.0, 0.0, 2.0],
        [-0.5, 0.0, 2.2],
        [0.5, 0.0, 2.2],
    ];
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut csv = String::from("x,y,z,l1,l2,l3,l4\n");
    for _ in 0..poses {
        let (x, z) = (-0.4 + 0.8 * uniform(), 0.6 + 0.8 * uniform());
        let l: Vec<String> = pulleys
            .iter()
            .map(|p| {
                let d = ((p[0] - x).powi(2) + p[1].powi(2) + (p[2] - z).powi(2)).sqrt();
                format!("{}", d + 1e-4 * (2.0 * uniform() - 1.0) * 3f64.sqrt())
            })
            .collect();
        csv.push_str(&format!("{x},0,{z},{}\n", l.join(",")));
    }
    csv
}

#[test]
fn out_of_plane_pulley_of_a_planar_robot_is_unseen_and_not_moved() {
    // The true pulley A sits 1 cm along x and 2 cm off the wall plane: the in-plane
    // motion sees y only at second order (0.1 mm here, the noise).
    let csv = planar_csv([0.01, 0.02, 0.0], 300);
    let out = fit("planar", PLANAR, &csv, &FitSettings::default());
    let s = step(&out, "pulley_position").expect("pulley_position found");
    for c in ["A", "B", "C", "D"] {
        let (y, se) = value(&out, "pulley_position", &format!("{c}.y"));
        assert_eq!(y, 0.0, "{c}.y moved:\n{}", out.table);
        assert!(se.is_nan(), "{c}.y has an error {se}");
        // Left out before the fit (planar motion), said once, not per step.
        let p = s.parameters.iter().find(|p| p.name == format!("{c}.y"));
        assert!(p.is_some_and(|p| p.left_out), "{c}.y not left out");
        assert!(!s.unseen.contains(&format!("pulley_position.{c}.y")));
    }
    assert!(
        out.table
            .contains("planar motion: every measured pose lies in the plane y = 0.0000 m"),
        "{}",
        out.table
    );
    assert!(out
        .table
        .contains("left out pulley_position.*.y of 4 of 4 pulleys"));
    let (x, se) = value(&out, "pulley_position", "A.x");
    assert!(
        (x - 0.01).abs() < 1e-3 && se.is_finite(),
        "A.x = {x} ± {se}"
    );
    let json = &out.report["steps"][0]["parameters"]["A.y"]["left_out"];
    assert_eq!(json, true, "{}", out.report);
}

#[test]
fn parameter_beyond_its_bound_is_held_there_and_not_a_finding() {
    // A 0.3 m radius is above the 0.25 m bound: held at the bound and flagged; with the
    // bound widened in the settings it is recovered.
    let csv = measure(ROBOT, "pulley_radius = 0.3\n", 4, 300, 1e-4);
    let out = fit("bound", ROBOT, &csv, &FitSettings::default());
    let s = step(&out, "pulley_radius").expect("pulley_radius found");
    assert!(!s.is_finding(), "{}", out.table);
    assert!(!s.at_bound.is_empty(), "{}", out.table);
    let (r, _) = value(&out, "pulley_radius", "radius");
    assert!(r <= super::effects::MAX_RADIUS + 1e-12, "{r}");
    assert!(out.table.contains("[at bound]"), "{}", out.table);
    let wide = FitSettings {
        bounds: vec![("pulley_radius".into(), (0.0, 0.5))],
        ..Default::default()
    };
    let out = fit("bound-wide", ROBOT, &csv, &wide);
    near(&out, "pulley_radius", "radius", 0.3, 4.0);
    assert!(step(&out, "pulley_radius").unwrap().is_finding());
}

#[test]
fn prior_pulls_towards_the_declared_value_and_is_reported() {
    let csv = measure(
        ROBOT,
        "pulley_position = { P1 = [0.01, -0.005, 0.008], P6 = [-0.006, 0.004, 0.003] }\n",
        5,
        300,
        1e-4,
    );
    let only = Some(vec!["pulley_position".to_string()]);
    let free = FitSettings {
        only: only.clone(),
        noise_length: Some(1e-4),
        ..Default::default()
    };
    let out = fit("prior-free", ROBOT, &csv, &free);
    near(&out, "pulley_position", "P1.x", 0.01, 4.0);
    // A prior of 1 um against 0.1 mm noise: the offset stays far below its truth.
    let tight = FitSettings {
        priors: vec![("pulley_position".into(), 1e-6)],
        ..free
    };
    let out = fit("prior-tight", ROBOT, &csv, &tight);
    if let Some(s) = step(&out, "pulley_position") {
        let x = s
            .parameters
            .iter()
            .find(|p| p.name == "P1.x")
            .unwrap()
            .value;
        assert!(x.abs() < 1e-3, "P1.x = {x} under a 1 um prior");
    }
    assert_eq!(out.report["priors"]["pulley_position"], 1e-6);
    assert_eq!(out.report["prior_scale"], 1e-4);
}

#[test]
fn residual_above_the_stated_noise_is_unexplained() {
    // 0.5 mm of noise: stated as 0.1 mm it is five times too large; stated right it
    // is explained.
    let csv = measure(ROBOT, "pulley_radius = 0.02\n", 6, 300, 5e-4);
    let told = |sigma| FitSettings {
        noise_length: Some(sigma),
        ..Default::default()
    };
    let out = fit("noise-low", ROBOT, &csv, &told(1e-4));
    assert!(out.unexplained, "{}", out.table);
    let ratio = out.report["noise"]["ratio"].as_f64().unwrap();
    assert!((4.0..6.0).contains(&ratio), "ratio {ratio}");
    assert_eq!(out.report["noise"]["unexplained"], true);
    let out = fit("noise-right", ROBOT, &csv, &told(5e-4));
    assert_eq!(out.report["noise"]["unexplained"], false, "{}", out.table);
    assert!(!out.unexplained, "{}", out.table);
}

#[test]
fn only_exclude_and_fix_restrict_the_library() {
    let csv = measure(
        ROBOT,
        "pulley_radius = 0.03\nlength_offset = { P2 = 0.004 }\n",
        7,
        300,
        1e-4,
    );
    let all = fit("lib-all", ROBOT, &csv, &FitSettings::default());
    assert!(step(&all, "pulley_radius").is_some() && step(&all, "length_offset").is_some());
    let only = FitSettings {
        only: Some(vec!["length_offset".into()]),
        ..Default::default()
    };
    let out = fit("lib-only", ROBOT, &csv, &only);
    assert!(
        out.steps.iter().all(|s| s.effect == "length_offset"),
        "{}",
        out.table
    );
    assert_eq!(out.report["tried"], serde_json::json!(["length_offset"]));
    let ex = FitSettings {
        exclude: vec!["pulley_radius".into()],
        fix: vec!["length_offset".into()],
        ..Default::default()
    };
    let out = fit("lib-exclude", ROBOT, &csv, &ex);
    assert!(
        out.steps
            .iter()
            .all(|s| s.effect != "pulley_radius" && s.effect != "length_offset"),
        "{}",
        out.table
    );
    assert_eq!(out.report["fixed"], serde_json::json!(["length_offset"]));
}

/// The CSV with each length column made relative to its first reading.
fn relative(csv: &str) -> (String, Vec<f64>) {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> = (0..header.len())
        .filter(|&j| header[j].starts_with('l'))
        .collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let first: Vec<f64> = cols.iter().map(|&j| rows[0][j]).collect();
    let mut out = header.join(",") + "\n";
    for r in &rows {
        let vals: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(j, v)| match cols.iter().position(|&c| c == j) {
                Some(i) => format!("{}", v - first[i]),
                None => format!("{v}"),
            })
            .collect();
        out.push_str(&(vals.join(",") + "\n"));
    }
    (out, first)
}

#[test]
fn relative_encoders_get_a_fitted_zero_that_is_not_a_finding() {
    let (csv, first) = relative(&measure(ROBOT, "pulley_radius = 0.03\n", 8, 300, 1e-4));
    assert!(csv.contains(",-"), "some readings are negative");
    let out = fit("relative", ROBOT, &csv, &FitSettings::default());
    assert_eq!(out.report["relative_encoders"], true);
    // reading = length + zero, and the first reading is 0: zero = -(first length).
    for (i, l0) in first.iter().enumerate() {
        let z = &out.report["encoder_zero"][format!("P{}", i + 1)];
        let (v, se) = (z["value"].as_f64().unwrap(), z["stderr"].as_f64().unwrap());
        assert!(
            (v + l0).abs() < 5e-4 && se.is_finite(),
            "P{}: {v} ± {se}, first {l0}",
            i + 1
        );
    }
    assert!(out.steps.iter().all(|s| s.effect != "length_offset"));
    assert!(out.steps.iter().all(|s| s.effect != "encoder_zero"));
    near(&out, "pulley_radius", "radius", 0.03, 4.0);
    assert!(
        out.fitted_toml.contains("encoder_zero"),
        "{}",
        out.fitted_toml
    );
}

#[test]
fn holdouts_every_last_and_blocks_recover_a_drift() {
    let csv = measure(
        ROBOT,
        "path = \"smooth\"\ntime_step = 0.25\ndrift = { P3 = 2e-5 }\n",
        9,
        300,
        1e-4,
    );
    for h in [Holdout::Every(5), Holdout::Last(0.2), Holdout::Blocks(4)] {
        let s = FitSettings {
            holdout: Some(h),
            ..Default::default()
        };
        let out = fit(&format!("holdout-{h}"), ROBOT, &csv, &s);
        assert_eq!(out.report["holdout"], h.to_string());
        near(&out, "drift", "P3", 2e-5, 4.0);
        let hold = out.report["final"]["holdout_rms"].as_f64().unwrap();
        assert!(hold < 1.5e-4, "{h}: held-out {hold}");
    }
}

#[test]
fn a_model_that_no_longer_follows_the_pose_is_refused() {
    // Readings that do not change with the pose: with the scale and offset bounds
    // opened, scale -1 and an offset of the length would fit them; refused instead.
    let csv = measure(ROBOT, "", 10, 200, 0.0);
    let flat: String = csv
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == 0 {
                return l.to_string() + "\n";
            }
            let v: Vec<String> = l
                .split(',')
                .enumerate()
                .map(|(j, x)| {
                    if (7..15).contains(&j) {
                        format!("{}", 1.5 + 1e-4 * ((k * 7 + j) % 5) as f64)
                    } else {
                        x.to_string()
                    }
                })
                .collect();
            v.join(",") + "\n"
        })
        .collect();
    let open = FitSettings {
        bounds: vec![
            ("length_scale".into(), (-2.0, 2.0)),
            ("length_offset".into(), (-10.0, 10.0)),
        ],
        only: Some(vec!["length_scale".into(), "length_offset".into()]),
        relative_encoders: Some(false),
        ..Default::default()
    };
    let path = temp_file("trust-flat.csv", &flat);
    let declared = Config::from_str_with_sets(ROBOT, "robot.toml", &[]).unwrap();
    let meas = read_measurements(&path, 8).unwrap();
    let out = run_fit(&declared, ROBOT, &meas, &open).unwrap();
    eprintln!("{}", out.table);
    // The scale stays near 0 (the prediction keeps following the pose); the offset
    // that would take it to -1 is refused.
    if let Some(s) = step(&out, "length_scale") {
        assert!(s.parameters.iter().all(|p| p.value > -0.5), "{}", out.table);
    }
    let refused = out.report["refused"].to_string();
    assert!(
        refused.contains("no longer depends on the pose"),
        "{refused}"
    );
}
