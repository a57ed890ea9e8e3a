//! Recovery tests: data simulated with known effects, fitted from a config without them.
//! The fit sees only the CSV written by the simulator and the declared config.

use super::dma::{run_dma, DmaSettings};
use super::measurements::{read_dma_series, read_measurements};
use super::report::{run_fit, FitOutcome};
use super::Param;
use crate::config::Config;
use crate::simulate::{simulate, simulate_dma, truth_from_str, DmaTruth, SimulateOptions};
use std::path::PathBuf;

const ROBOT: &str = include_str!("test_robot.toml");
const NOISE: f64 = 1e-4;

pub(super) fn temp_file(tag: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cdpr-wfw-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(tag);
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs a fitted config through `analyze` on its grid: it must load and evaluate (a
/// fitted config always works).
pub(super) fn analyze_fitted(tag: &str, fitted: &str) -> crate::workspace::Summary {
    let config = temp_file(&format!("{tag}-fitted.toml"), fitted);
    let output = config.with_file_name(format!("{tag}-fitted-map.csv"));
    let opts = crate::commands::AnalyzeOptions {
        source: crate::commands::ConfigSource {
            path: config,
            sets: vec![],
            solver: None,
            accel: None,
            strict: false,
        },
        output,
        summary: None,
        threads: Some(1),
        cable_columns: false,
        geometric_stiffness: false,
        interference_columns: false,
        margin_columns: false,
        largest_tilt: None,
        extent: Default::default(),
        plot: None,
        uncertainty: None,
    };
    let out = crate::commands::analyze(&opts, &|_, _| {})
        .unwrap_or_else(|e| panic!("analyze refuses the fitted config: {e}\n{fitted}"));
    assert!(out.summary.points > 0);
    out.summary
}

/// Simulates `poses` measurements of the test robot with `effects` (TOML) and fits them
/// from the plain test robot.
fn run(tag: &str, effects: &str, seed: u64, poses: usize, tensions: bool) -> FitOutcome {
    let src = format!("{ROBOT}\n[effects]\n{effects}");
    let (truth, eff) = truth_from_str(&src, "truth.toml").unwrap();
    let opts = SimulateOptions {
        poses,
        seed,
        noise_length: NOISE,
        noise_tension: 0.5,
        tensions,
    };
    let csv = simulate(&truth, &eff, &opts).unwrap();
    let path = temp_file(&format!("{tag}-{seed}.csv"), &csv);
    let declared = Config::from_str_with_sets(ROBOT, "robot.toml", &[]).unwrap();
    let meas = read_measurements(&path, declared.cable_count()).unwrap();
    let out = run_fit(&declared, ROBOT, &meas, &Default::default()).unwrap();
    eprintln!("{tag} seed {seed}:\n{}", out.table);
    analyze_fitted(&format!("{tag}-{seed}"), &out.fitted_toml);
    out
}

fn param<'a>(out: &'a FitOutcome, effect: &str, name: &str) -> &'a Param {
    let step = out
        .steps
        .iter()
        .find(|s| s.effect == effect && s.removed.is_none())
        .unwrap_or_else(|| panic!("{effect} not found"));
    step.parameters
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("{effect} has no parameter {name}"))
}

fn within(out: &FitOutcome, effect: &str, name: &str, truth: f64, sigmas: f64) {
    let p = param(out, effect, name);
    assert!(
        (p.value - truth).abs() <= sigmas * p.stderr,
        "{effect}.{name} = {} ± {}, truth {truth}",
        p.value,
        p.stderr
    );
}

/// The effect is found first, and the held-out RMS falls to within 1.5x the noise.
fn found_first(out: &FitOutcome, effect: &str) {
    assert_eq!(
        out.steps.first().map(|s| s.effect.as_str()),
        Some(effect),
        "steps: {:?}",
        out.steps.iter().map(|s| &s.effect).collect::<Vec<_>>()
    );
    let hold = out.report["final"]["holdout_rms"].as_f64().unwrap();
    assert!(hold < 1.5 * NOISE, "held-out rms {hold}");
}

#[test]
fn finds_pulley_radius() {
    let out = run("radius", "pulley_radius = 0.03\n", 1, 300, true);
    found_first(&out, "pulley_radius");
    // One radius for all: the common form, the per-pulley form rejected by the BIC.
    assert_eq!(out.steps[0].variant.as_deref(), Some("common"));
    assert!(out.steps[0]
        .alternatives
        .iter()
        .any(|a| a.variant == "per_pulley" && a.delta_bic > 0.0));
    within(&out, "pulley_radius", "radius", 0.03, 3.0);
}

#[test]
fn finds_per_pulley_radii() {
    // Two pulleys differ from the rest: the per-pulley form wins on BIC.
    let out = run(
        "radii",
        "pulley_radius = 0.03\npulley_radii = { P2 = 0.01, P7 = 0.05 }\n",
        15,
        300,
        true,
    );
    found_first(&out, "pulley_radius");
    assert_eq!(out.steps[0].variant.as_deref(), Some("per_pulley"));
    within(&out, "pulley_radius", "radius.P2", 0.01, 3.0);
    within(&out, "pulley_radius", "radius.P7", 0.05, 3.0);
    within(&out, "pulley_radius", "radius.P1", 0.03, 3.0);
}

#[test]
fn finds_elasticity() {
    let out = run(
        "ea",
        "elasticity = { EA = 2.0e5, model = \"log\" }\n",
        2,
        300,
        true,
    );
    found_first(&out, "elasticity");
    within(&out, "elasticity", "EA", 2.0e5, 3.0);
}

#[test]
fn finds_pulley_position() {
    let out = run(
        "pos",
        "pulley_position = { P1 = [0.01, -0.005, 0.008], P6 = [-0.006, 0.004, 0.003] }\n",
        3,
        300,
        true,
    );
    found_first(&out, "pulley_position");
    for (name, v) in [
        ("P1.x", 0.01),
        ("P1.y", -0.005),
        ("P1.z", 0.008),
        ("P6.x", -0.006),
        ("P6.y", 0.004),
        ("P6.z", 0.003),
        ("P3.x", 0.0),
        ("P8.z", 0.0),
    ] {
        within(&out, "pulley_position", name, v, 3.0);
    }
}

#[test]
fn finds_length_offset() {
    let out = run(
        "off",
        "length_offset = { P2 = 0.004, P7 = -0.003 }\n",
        4,
        300,
        true,
    );
    found_first(&out, "length_offset");
    within(&out, "length_offset", "P2", 0.004, 3.0);
    within(&out, "length_offset", "P7", -0.003, 3.0);
    within(&out, "length_offset", "P1", 0.0, 3.0);
}

#[test]
fn finds_cable_sag() {
    let out = run("sag", "cable_sag = { rho = 0.15 }\n", 5, 300, true);
    found_first(&out, "cable_sag");
    within(&out, "cable_sag", "rho", 0.15, 3.0);
}

#[test]
fn finds_length_scale() {
    let out = run(
        "scale",
        "length_scale = { P3 = 0.003, P5 = -0.002 }\n",
        6,
        300,
        true,
    );
    found_first(&out, "length_scale");
    within(&out, "length_scale", "P3", 0.003, 3.0);
    within(&out, "length_scale", "P5", -0.002, 3.0);
}

#[test]
fn finds_frame_offset() {
    let out = run(
        "frame",
        "frame_offset = { rotation = [0.002, -0.001, 0.003], translation = [0.005, -0.003, 0.002] }\n",
        7,
        300,
        true,
    );
    found_first(&out, "frame_offset");
    for (name, v) in [
        ("rx", 0.002),
        ("ry", -0.001),
        ("rz", 0.003),
        ("tx", 0.005),
        ("ty", -0.003),
        ("tz", 0.002),
    ] {
        within(&out, "frame_offset", name, v, 3.0);
    }
}

#[test]
fn finds_drift() {
    let out = run("drift", "drift = { P4 = 2e-5 }\n", 8, 300, true);
    found_first(&out, "drift");
    within(&out, "drift", "P4", 2e-5, 3.0);
    within(&out, "drift", "P1", 0.0, 3.0);
}

#[test]
fn finds_time_lag() {
    let out = run(
        "lag",
        "path = \"smooth\"\ntime_step = 0.25\ntime_lag = 0.04\n",
        13,
        300,
        true,
    );
    found_first(&out, "time_lag");
    within(&out, "time_lag", "tau", 0.04, 3.0);
}

#[test]
fn smooth_motion_without_effects_adds_nothing() {
    let out = run(
        "smooth",
        "path = \"smooth\"\ntime_step = 0.25\n",
        14,
        300,
        true,
    );
    assert!(out.steps.is_empty(), "{}", out.table);
}

#[test]
fn finds_two_effects_at_once() {
    let out = run(
        "two",
        "pulley_radius = 0.02\nlength_offset = { P2 = 0.003 }\n",
        9,
        300,
        true,
    );
    let names: Vec<&str> = out
        .steps
        .iter()
        .filter(|s| s.removed.is_none())
        .map(|s| s.effect.as_str())
        .collect();
    assert_eq!(names, ["pulley_radius", "length_offset"], "kept steps");
    // A per-pulley radius can take up part of P2's offset; the other radii must agree.
    let radius_step = out
        .steps
        .iter()
        .find(|s| s.effect == "pulley_radius")
        .unwrap();
    if radius_step.variant.as_deref() == Some("common") {
        within(&out, "pulley_radius", "radius", 0.02, 3.0);
        within(&out, "length_offset", "P2", 0.003, 3.0);
    } else {
        for c in ["P1", "P3", "P4", "P5", "P6", "P7", "P8"] {
            within(&out, "pulley_radius", &format!("radius.{c}"), 0.02, 3.0);
        }
    }
    let hold = out.report["final"]["holdout_rms"].as_f64().unwrap();
    assert!(hold < 1.5 * NOISE, "held-out rms {hold}");
}

#[test]
fn elasticity_from_statics_without_tensions() {
    let out = run(
        "ea-statics",
        "elasticity = { EA = 1.0e5 }\n",
        10,
        200,
        false,
    );
    found_first(&out, "elasticity");
    within(&out, "elasticity", "EA", 1.0e5, 3.0);
    assert!(out.report["tensions"]
        .as_str()
        .unwrap()
        .contains("no tensions measured"));
}

#[test]
fn adds_nothing_to_data_without_effects() {
    // Over several seeds: the false-positive rate is the share of runs with any step.
    let seeds = 1..=6u64;
    let mut false_positives = 0;
    let runs = seeds.clone().count();
    for seed in seeds {
        let out = run("none", "", 100 + seed, 200, true);
        if !out.steps.is_empty() {
            false_positives += 1;
        }
        assert!(!out.unexplained, "seed {seed}: {}", out.report["evidence"]);
    }
    eprintln!("false positives: {false_positives} of {runs} runs");
    assert_eq!(false_positives, 0);
}

#[test]
fn periodic_error_is_unexplained() {
    let out = run(
        "periodic",
        "periodic_length = { amplitude = 0.001, period = 37.0 }\n",
        11,
        300,
        true,
    );
    assert!(out.unexplained, "{}", out.report["evidence"]);
    for s in &out.steps {
        let gain = 1.0 - s.holdout_rms_after / s.holdout_rms_before;
        assert!(
            gain < 0.2,
            "{} claimed a {:.0} % improvement",
            s.effect,
            100.0 * gain
        );
    }
}

#[test]
fn quadratic_z_error_is_unexplained() {
    let out = run(
        "quad",
        "quadratic_z = { coefficient = 0.01 }\n",
        12,
        300,
        true,
    );
    assert!(out.unexplained, "{}", out.report["evidence"]);
}

#[test]
fn dma_creep_is_found_and_corrected() {
    let truth = DmaTruth {
        frequency: 1.0,
        sample_length: 0.2,
        diameter: 0.006,
        complex_modulus: 100e9,
        phase_deg: 7.0,
        force_mean: 1500.0,
        force_amplitude: 1000.0,
        duration: 20.0,
        sample_rate: 50.0,
        drift_linear: Some(2e-6),
        ..DmaTruth::default()
    };
    let csv = simulate_dma(&truth, 3, 1.0, 2e-7).unwrap();
    let path = temp_file("dma-creep.csv", &csv);
    let series = read_dma_series(&path).unwrap();
    let settings = DmaSettings {
        frequency: 1.0,
        sample_length: 0.2,
        diameter: 0.006,
    };
    let out = run_dma(&series, &settings).unwrap();
    eprintln!("{}", out.table);
    assert_eq!(out.steps.first().map(|s| s.effect.as_str()), Some("drift"));
    assert_eq!(out.steps[0].variant.as_deref(), Some("linear"));
    let f = out.final_;
    assert!(
        (f.complex.0 - 100e9).abs() < 3.0 * f.complex.1,
        "{:?}",
        f.complex
    );
    assert!(
        (f.phase_deg.0 - 7.0).abs() < 3.0 * f.phase_deg.1,
        "{:?}",
        f.phase_deg
    );
    let n = out.naive;
    assert!(
        (n.complex.0 - 100e9).abs() > 5.0 * f.complex.1,
        "naive E* unbiased? {:?}",
        n.complex
    );
    assert!(n.residual_rms > 10.0 * f.residual_rms);
    assert!(f.residual_rms < 1.5 * 2e-7);
}

#[test]
fn dma_without_effects_adds_nothing() {
    let truth: DmaTruth = toml::from_str(
        "frequency = 2.0\nsample_length = 0.2\ndiameter = 0.006\ncomplex_modulus = 90e9\nphase_deg = 10.0\nforce_mean = 1500.0\nforce_amplitude = 1000.0\nduration = 10.0\nsample_rate = 100.0\n",
    )
    .unwrap();
    for seed in 1..=3 {
        let csv = simulate_dma(&truth, seed, 1.0, 2e-7).unwrap();
        let path = temp_file(&format!("dma-plain-{seed}.csv"), &csv);
        let series = read_dma_series(&path).unwrap();
        let settings = DmaSettings {
            frequency: 2.0,
            sample_length: 0.2,
            diameter: 0.006,
        };
        let out = run_dma(&series, &settings).unwrap();
        assert!(out.steps.is_empty(), "seed {seed}: {}", out.table);
        let f = out.final_;
        assert!(
            (f.complex.0 - 90e9).abs() < 3.0 * f.complex.1,
            "{:?}",
            f.complex
        );
    }
}

#[test]
fn dma_harmonics_and_trend_are_found() {
    let truth: DmaTruth = toml::from_str(
        "frequency = 1.0\nsample_length = 0.2\ndiameter = 0.006\ncomplex_modulus = 100e9\nphase_deg = 7.0\nforce_mean = 1500.0\nforce_amplitude = 1000.0\nduration = 20.0\nsample_rate = 50.0\nharmonic2 = 5e-6\namplitude_trend = 0.01\n",
    )
    .unwrap();
    let csv = simulate_dma(&truth, 4, 1.0, 2e-7).unwrap();
    let path = temp_file("dma-harm.csv", &csv);
    let series = read_dma_series(&path).unwrap();
    let settings = DmaSettings {
        frequency: 1.0,
        sample_length: 0.2,
        diameter: 0.006,
    };
    let out = run_dma(&series, &settings).unwrap();
    let names: Vec<&str> = out.steps.iter().map(|s| s.effect.as_str()).collect();
    assert!(
        names.contains(&"harmonics") && names.contains(&"amplitude_trend"),
        "{names:?}"
    );
}

#[test]
fn bad_csv_names_file_line_and_column() {
    let cases = [
        (
            "x,y,l1,l2,l3,l4,l5,l6,l7,l8\n0,0,1,1,1,1,1,1,1,1\n",
            "column `z`",
        ),
        (
            "x,y,z,l1,l2,l3,l4,l5,l6,l7\n0,0,1,1,1,1,1,1,1,1\n",
            "8 cables",
        ),
        (
            "x,y,z,l1,l2,l3,l4,l5,l6,l7,l8\n0,0,1,1,1,1,1,1,1,1,1\n0,0,1,1,1,NaN,1,1,1,1,1\n",
            ":3: column `l3`",
        ),
        (
            "x,y,z,l1,l2,l3,l4,l5,l6,l7,l8\n0,0,1,1,1,1,1,1,1,abc,1\n",
            ":2: column `l7`",
        ),
    ];
    for (k, (text, expect)) in cases.iter().enumerate() {
        let path = temp_file(&format!("bad-{k}.csv"), text);
        let err = read_measurements(&path, 8).unwrap_err();
        let msg = err.to_string();
        assert_eq!(err.exit_code(), 2);
        assert!(msg.contains(expect), "{msg}");
        assert!(msg.contains(&format!("bad-{k}.csv")), "{msg}");
    }
}

/// The converter of `examples/scampi_to_csv.rs`, shared with this test.
#[allow(dead_code)]
#[path = "../../examples/scampi_to_csv.rs"]
mod scampi_converter;

#[test]
fn scampi_measurements() {
    // The data set is read from where it lies, relative to the repository root.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join(scampi_converter::SCAMPI_DIR);
    let Some((csv, pulleys)) = scampi_converter::convert_dir(&dir).unwrap() else {
        eprintln!(
            "skipped: {} is absent, so the SCAMPI measurements cannot be fitted here",
            scampi_converter::SCAMPI_DIR
        );
        return;
    };
    let src = std::fs::read_to_string(root.join("configs/scampi.toml")).unwrap();
    let config = Config::from_str_with_sets(&src, "configs/scampi.toml", &[]).unwrap();
    // The config holds the mean tracked pulley positions.
    for (route, p) in config.routes.iter().zip(pulleys) {
        for (a, pa) in p.iter().enumerate() {
            assert!((route.pulley.point[a] - pa).abs() < 1e-5, "{}", route.name);
        }
    }
    let path = temp_file("scampi.csv", &csv);
    let meas = read_measurements(&path, 4).unwrap();
    assert_eq!(meas.samples.len(), 1000);
    // The config's [fit] table fixes the tracked pulley points.
    let settings =
        super::settings::FitSettings::from_config_text(&src, "configs/scampi.toml").unwrap();
    assert_eq!(settings.fix, ["pulley_position"]);
    let out = run_fit(&config, &src, &meas, &settings).unwrap();
    eprintln!("{}", out.table);
    analyze_fitted("scampi", &out.fitted_toml);
    assert_eq!(out.report["holdout"], "last:0.2");
    let declared = out.report["declared"]["holdout_rms"].as_f64().unwrap();
    let fin = out.report["final"]["holdout_rms"].as_f64().unwrap();
    // The rigid straight-line model leaves about 14 mm on the last 20 % in time; the
    // fitted model at most 2.5 mm.
    assert!((0.010..0.016).contains(&declared), "declared {declared}");
    assert!(fin <= 2.5e-3, "final {fin}");
    // The encoders read about 34 ms ahead of the tracker: a common lag, or per-cable
    // lags that replace it (docs/scampi.md), each between -40 and -30 ms.
    let lags: Vec<f64> = out
        .steps
        .iter()
        .filter(|s| s.removed.is_none() && (s.effect == "time_lag" || s.effect == "cable_lag"))
        .flat_map(|s| s.parameters.iter().map(|p| p.value))
        .collect();
    assert!(!lags.is_empty(), "no lag kept:\n{}", out.table);
    assert!(
        lags.iter().all(|t| (-0.040..-0.030).contains(t)),
        "{lags:?}"
    );
    // No pulley offset of 5 cm or more, no parameter at a bound, none undetermined.
    let back = Config::from_str_with_sets(&out.fitted_toml, "fitted.toml", &[]).unwrap();
    for (a, b) in config.routes.iter().zip(&back.routes) {
        assert!(
            (a.pulley.point - b.pulley.point).norm() < 0.05,
            "{}",
            a.name
        );
    }
    for s in out.steps.iter().filter(|s| s.removed.is_none()) {
        assert!(
            s.at_bound.is_empty() && s.unseen.is_empty(),
            "{}",
            out.table
        );
        assert!(
            s.parameters.iter().all(|p| p.stderr.is_finite()),
            "{}",
            out.table
        );
    }
}

#[test]
fn fit_command_writes_a_config_that_analyze_reads() {
    let src = format!("{ROBOT}\n[effects]\npulley_radius = 0.02\nelasticity = {{ EA = 1.5e5 }}\n");
    let (truth, eff) = truth_from_str(&src, "truth.toml").unwrap();
    let opts = SimulateOptions {
        poses: 200,
        seed: 21,
        noise_length: NOISE,
        noise_tension: 0.5,
        tensions: true,
    };
    let meas = temp_file("cmd.csv", &simulate(&truth, &eff, &opts).unwrap());
    let config = temp_file("cmd-robot.toml", ROBOT);
    let fitted = meas.with_file_name("cmd-fitted.toml");
    let report = meas.with_file_name("cmd-report.json");
    let out = crate::commands::fit(&crate::commands::FitOptions {
        config,
        measurements: meas,
        output: Some(fitted.clone()),
        report: Some(report.clone()),
        settings: Default::default(),
    })
    .unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    for key in ["declared", "steps", "final", "unexplained", "evidence"] {
        assert!(json.get(key).is_some(), "report lacks {key}");
    }
    let radius = param(&out, "pulley_radius", "radius").value;
    let ea = param(&out, "elasticity", "EA").value;
    let back = Config::load(&fitted, &[]).unwrap();
    for r in &back.routes {
        assert_eq!(r.pulley.radius, radius);
    }
    let ea_back = back.cable_law.axial_rigidity().unwrap();
    assert!((ea_back / ea - 1.0).abs() < 1e-9, "{ea_back} vs {ea}");
}

/// Every effect of the library is a key of the truth file's `[effects]`, so `simulate`
/// can produce data with it: a wrong value is refused as a bad value, not as an
/// unknown key.
#[test]
fn every_fit_effect_is_a_truth_key() {
    for e in super::robot::Effect::ALL {
        let src = format!("{}= \"not a value\"", e.name());
        let err = toml::from_str::<crate::simulate::TruthEffects>(&src)
            .expect_err("a string is no effect's value");
        assert!(
            !err.message().contains("unknown field"),
            "{}: {}",
            e.name(),
            err.message()
        );
    }
    let err = toml::from_str::<crate::simulate::TruthEffects>("no_such_effect = 1").unwrap_err();
    assert!(err.message().contains("unknown field"), "{}", err.message());
}

/// The effects of the library are distinct, and each one's parameter layout and report
/// are consistent in size.
#[test]
fn effect_implementations_are_consistent() {
    let config = Config::from_str_with_sets(ROBOT, "test_robot.toml", &[]).unwrap();
    let all = super::robot::Effect::ALL;
    for (i, a) in all.iter().enumerate() {
        for b in &all[i + 1..] {
            assert_ne!(a, b);
        }
        let layout = a.imp().layout(&config);
        let k = layout.names.len();
        assert!(k > 0, "{a:?}");
        assert_eq!(layout.initial.len(), k, "{a:?}");
        assert_eq!(layout.steps.len(), k, "{a:?}");
        assert!(layout.steps.iter().all(|s| *s > 0.0), "{a:?}");
        let v = vec![0.25; k];
        let params = a.imp().report(&config, 9.81, &v, &vec![0.01; k]);
        assert!(!params.is_empty(), "{a:?}");
        assert!(params.iter().all(|p| p.value.is_finite()), "{a:?}");
    }
}

/// A sudden slip of the sample is outside the library: the residual stays well above
/// the noise the series shows in its successive differences, and the report says so;
/// the same series without the slip is explained.
#[test]
fn dma_slip_is_unexplained() {
    let base = "frequency = 1.0\nsample_length = 0.2\ndiameter = 0.006\ncomplex_modulus = 100e9\nphase_deg = 7.0\nforce_mean = 1500.0\nforce_amplitude = 1000.0\nduration = 20.0\nsample_rate = 50.0\n";
    let settings = DmaSettings {
        frequency: 1.0,
        sample_length: 0.2,
        diameter: 0.006,
    };
    for (tag, extra, expected) in [("plain", "", false), ("slip", "slip = 3e-6\n", true)] {
        let truth: DmaTruth = toml::from_str(&format!("{base}{extra}")).unwrap();
        let csv = simulate_dma(&truth, 5, 1.0, 2e-7).unwrap();
        let path = temp_file(&format!("dma-{tag}.csv"), &csv);
        let out = run_dma(&read_dma_series(&path).unwrap(), &settings).unwrap();
        eprintln!("{tag}:\n{}", out.table);
        assert_eq!(
            out.unexplained, expected,
            "{tag}: {}",
            out.report["evidence"]
        );
        assert_eq!(out.report["unexplained"], expected);
        // The noise estimate sees the noise, not the slip.
        assert!(
            (out.noise / 2e-7 - 1.0).abs() < 0.1,
            "{tag}: noise {}",
            out.noise
        );
    }
}

#[test]
fn noise_from_differences_of_white_noise_and_a_ramp() {
    let mut rng = crate::random::SplitMix64::new(9);
    let r: Vec<f64> = (0..20000).map(|_| 0.5 * rng.normal()).collect();
    let s = super::dma::noise_from_differences(&r);
    assert!((s - 0.5).abs() < 0.02, "{s}");
    // A slow ramp adds only its step to the differences.
    let ramp: Vec<f64> = r
        .iter()
        .enumerate()
        .map(|(k, x)| x + 1e-3 * k as f64)
        .collect();
    let s2 = super::dma::noise_from_differences(&ramp);
    assert!((s2 - 0.5).abs() < 0.02, "{s2}");
    assert!(super::dma::noise_from_differences(&[1.0]).is_nan());
}

/// The orientations vary by up to 0.15 rad, so that anchor and body offsets can be told
/// from pulley offsets and a frame translation.
const TILT: &str = "tilt = 0.15\n";

#[test]
fn finds_anchor_position() {
    let out = run(
        "anchor",
        &format!("{TILT}anchor_position = {{ P2 = [0.01, -0.008, 0.005], P5 = [-0.006, 0.004, 0.01] }}\n"),
        31,
        300,
        true,
    );
    found_first(&out, "anchor_position");
    for (name, v) in [
        ("P2.x", 0.01),
        ("P2.y", -0.008),
        ("P2.z", 0.005),
        ("P5.x", -0.006),
        ("P5.y", 0.004),
        ("P5.z", 0.01),
        ("P1.x", 0.0),
        ("P8.z", 0.0),
    ] {
        within(&out, "anchor_position", name, v, 3.0);
    }
}

#[test]
fn finds_body_offset() {
    let out = run(
        "body",
        &format!("{TILT}body_offset = [0.02, -0.01, 0.03]\n"),
        32,
        300,
        true,
    );
    found_first(&out, "body_offset");
    for (name, v) in [("bx", 0.02), ("by", -0.01), ("bz", 0.03)] {
        within(&out, "body_offset", name, v, 3.0);
    }
}

#[test]
fn finds_length_poly() {
    // 2e-3 / m on 1.5-2.5 m cables: 4.5 to 12.5 mm, nearly a scale error and an
    // offset; what they cannot take is its curvature.
    let out = run(
        "poly",
        "length_poly = { P3 = 2e-3, P6 = -1.5e-3 }\n",
        33,
        300,
        true,
    );
    within(&out, "length_poly", "P3", 2e-3, 3.0);
    within(&out, "length_poly", "P6", -1.5e-3, 3.0);
    within(&out, "length_poly", "P1", 0.0, 3.0);
    let hold = out.report["final"]["holdout_rms"].as_f64().unwrap();
    assert!(hold < 1.5 * NOISE, "held-out rms {hold}");
}

/// Anchor and body offsets are not candidates when the measured orientation never
/// changes: they would be pulley offsets and a frame translation under another name.
#[test]
fn constant_orientation_leaves_out_anchor_and_body_offsets() {
    let src = format!("{ROBOT}\n[effects]\nlength_offset = {{ P2 = 0.004 }}\n");
    let (truth, eff) = truth_from_str(&src, "truth.toml").unwrap();
    let opts = SimulateOptions {
        poses: 50,
        seed: 34,
        noise_length: NOISE,
        noise_tension: 0.5,
        tensions: true,
    };
    let path = temp_file("still.csv", &simulate(&truth, &eff, &opts).unwrap());
    let declared = Config::from_str_with_sets(ROBOT, "robot.toml", &[]).unwrap();
    let meas = read_measurements(&path, 8).unwrap();
    let model = super::robot::RobotModel::new(&declared, &meas, &Default::default()).unwrap();
    use super::selection::Model;
    let names: Vec<&str> = model.candidates().iter().map(|e| e.name()).collect();
    assert!(!names.contains(&"anchor_position"), "{names:?}");
    assert!(!names.contains(&"body_offset"), "{names:?}");
    assert!(names.contains(&"length_poly"), "{names:?}");
}

/// fit -> simulate -> fit: the fitted config written by the first fit is the truth of
/// a second simulation (its keys read as truth), and a fit of that data from the same
/// declared config finds the first fit's values again.
#[test]
fn fitted_config_round_trips_through_simulate() {
    let truth_effects = "pulley_radius = 0.02\nlength_offset = { P2 = 0.004 }\nlength_scale = { P4 = 0.003 }\ndrift = { P3 = 2e-5 }\n";
    let first = run("trip1", truth_effects, 35, 300, true);
    let fitted = first.fitted_toml.clone();
    // What fit writes, analyze loads, with the encoder errors as keys.
    let back = Config::from_str_with_sets(&fitted, "fitted.toml", &[]).unwrap();
    let declared = Config::from_str_with_sets(ROBOT, "robot.toml", &[]).unwrap();
    assert_eq!(
        back.calibration.lengths[1].offset,
        param(&first, "length_offset", "P2").value
    );
    assert_eq!(
        back.calibration.lengths[3].scale,
        param(&first, "length_scale", "P4").value
    );
    assert_eq!(
        back.calibration.drift[2],
        param(&first, "drift", "P3").value
    );
    // The fitted config is the truth; only the motion comes from [effects].
    let (truth, eff) =
        truth_from_str(&format!("{fitted}\n[effects]\n{TILT}"), "fitted.toml").unwrap();
    let opts = SimulateOptions {
        poses: 300,
        seed: 36,
        noise_length: 1e-6,
        noise_tension: 0.0,
        tensions: true,
    };
    let path = temp_file("trip2.csv", &simulate(&truth, &eff, &opts).unwrap());
    let meas = read_measurements(&path, 8).unwrap();
    let second = run_fit(&declared, ROBOT, &meas, &Default::default()).unwrap();
    eprintln!("second:\n{}", second.table);
    for step in first.steps.iter().filter(|s| s.removed.is_none()) {
        for p in &step.parameters {
            let q = param(&second, &step.effect, &p.name);
            assert!(
                (q.value - p.value).abs() <= 0.1 * p.stderr,
                "{}.{}: first {} ± {}, second {} ± {}",
                step.effect,
                p.name,
                p.value,
                p.stderr,
                q.value,
                q.stderr
            );
        }
    }
}

/// The anchor offsets a fit finds are written on top of the declared `anchor_offset`.
#[test]
fn anchor_position_writes_the_sum_of_the_offsets() {
    use super::effects::{AnchorPosition, FitEffect};
    let src = ROBOT.replacen(
        "anchor = [0.15, 0.15, 0.1]",
        "anchor = [0.15, 0.15, 0.1]\nanchor_offset = [0.001, 0.0, -0.002]",
        1,
    );
    let config = Config::from_str_with_sets(&src, "robot.toml", &[]).unwrap();
    let mut table: toml::Table = toml::from_str(&src).unwrap();
    let mut p = vec![0.0; 24];
    p[3] = 0.004; // P2.x
    p[5] = 0.001; // P2.z
    AnchorPosition.write_back(&mut table, &config, &p, &mut Vec::new());
    let text = toml::to_string(&table).unwrap();
    let back = Config::from_str_with_sets(&text, "fitted.toml", &[]).unwrap();
    assert_eq!(back.calibration.anchor_offsets[1], [0.005, 0.0, -0.001]);
    assert!((back.routes[1].anchor.x - 0.155).abs() < 1e-15);
    assert_eq!(back.calibration.anchor_offsets[0], [0.0; 3]);
}

/// The report's covariance: named like the internal parameters, symmetric, positive
/// semi-definite, its diagonal's square root the standard errors, and the radius's
/// entry the radius's reported error (the same parameter in reported units).
#[test]
fn report_covariance_is_consistent_with_the_errors() {
    let out = run("covariance", "pulley_radius = 0.03\n", 4, 300, true);
    let cov = &out.report["covariance"];
    let names: Vec<&str> = cov["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let np = names.len();
    let at = names
        .iter()
        .position(|n| *n == "pulley_radius.radius")
        .unwrap();
    let m = nalgebra::DMatrix::from_fn(np, np, |a, b| {
        cov["matrix"][a][b].as_f64().unwrap_or(f64::NAN)
    });
    assert!(m.iter().all(|x| x.is_finite()), "{m}");
    assert!((&m - m.transpose()).norm() <= 1e-12 * m.norm());
    let norm = m.norm();
    let eig = m.clone().symmetric_eigen();
    assert!(
        eig.eigenvalues.iter().all(|&e| e >= -1e-12 * norm),
        "{eig:?}"
    );
    for a in 0..np {
        let se = cov["stderr"][a].as_f64().unwrap();
        assert!((m[(a, a)].sqrt() - se).abs() <= 1e-12 * se, "{}", names[a]);
    }
    let r = param(&out, "pulley_radius", "radius");
    assert!((m[(at, at)].sqrt() - r.stderr).abs() <= 1e-12 * r.stderr);
    assert!(cov["values"][at].as_f64().unwrap() == r.value);
}
