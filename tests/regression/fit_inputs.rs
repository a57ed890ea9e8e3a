//! `fit`, `dma` and `analyze --uncertainty` fed what is not a measurement, a design that
//! cannot be fitted, or settings that contradict themselves: each was answered with exit 0.

use crate::cli::common::{analyze, cdpr, config, fixture, tempdir, Outcome};
use std::path::{Path, PathBuf};

/// Simulates `poses` samples of `tests/fixtures/fit4-truth.toml` (a 30 ms time lag, a
/// 3 cm pulley radius, offsets) into `dir/meas.csv`.
fn simulate(dir: &Path, poses: usize) -> PathBuf {
    crate::cli::common::simulate(dir, "fit4-truth.toml", poses, 3)
}

/// The rows of a CSV (header first), each split into fields.
fn rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

/// Writes `rows` as CSV to `dir/name`.
fn write(dir: &Path, name: &str, rows: &[Vec<String>]) -> PathBuf {
    let path = dir.join(name);
    let text: Vec<String> = rows.iter().map(|r| r.join(",")).collect();
    std::fs::write(&path, text.join("\n") + "\n").unwrap();
    path
}

/// Runs `fit tests/fixtures/fit4.toml MEAS EXTRA...`.
fn fit(meas: &Path, extra: &[&str]) -> Outcome {
    let mut args = vec![
        "fit".to_string(),
        fixture("fit4.toml").display().to_string(),
        meas.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    cdpr(&args)
}

fn col(rows: &[Vec<String>], name: &str) -> usize {
    rows[0].iter().position(|h| h == name).unwrap()
}

/// A voxel map of `analyze` (commanded lengths) was fitted: "declared 0.0000 mm",
/// "unexplained: false".
#[test]
fn voxel_map_is_refused_as_measurements() {
    let (out, csv) = analyze(&config("scampi.toml"), &[]);
    out.code(0);
    let dir = tempdir();
    let vox = dir.path().join("scampi.csv");
    std::fs::write(&vox, csv.unwrap()).unwrap();
    let out = cdpr([
        "fit".as_ref(),
        config("scampi.toml").as_os_str(),
        vox.as_os_str(),
    ]);
    out.code(2)
        .stderr_has(&["scampi.csv", "voxel map", "`analyze`", "not measurements"]);
}

/// An equal timestamp gave 1.16 mm instead of 0.11 mm, silently.
#[test]
fn repeated_time_is_refused() {
    let dir = tempdir();
    let mut r = rows(&simulate(dir.path(), 300));
    let dup = r[101].clone();
    r.insert(102, dup);
    let out = fit(&write(dir.path(), "eq.csv", &r), &[]);
    out.code(2)
        .stderr_has(&["eq.csv", "column `time`", "not after", "increase strictly"]);
}

/// A sample 1e-9 s after the previous one made the time lag's rate a difference of noise
/// over 1e-9 s: the lag was lost (2.5 mm instead of 0.11 mm here), silently.
#[test]
fn near_duplicate_time_warns_and_keeps_the_lag() {
    let dir = tempdir();
    let mut r = rows(&simulate(dir.path(), 300));
    let t = col(&r, "time");
    let mut dup = r[101].clone();
    dup[t] = format!("{}", r[101][t].parse::<f64>().unwrap() + 1e-9);
    r.insert(102, dup);
    let meas = write(dir.path(), "dup.csv", &r);
    let json = dir.path().join("report.json");
    let out = fit(&meas, &["--report", json.to_str().unwrap()]);
    out.code(0)
        .stderr_has(&["warning", "dup.csv", "below 0.001 of the median step"]);
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(rep["warnings"].as_array().unwrap().len(), 1, "{rep}");
    let lag = rep["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["effect"] == "time_lag" && s["kept"] == true)
        .unwrap_or_else(|| panic!("no time lag: {}", out.stderr));
    let tau = &lag["parameters"]["tau"];
    let (v, se) = (
        tau["value"].as_f64().unwrap(),
        tau["stderr"].as_f64().unwrap(),
    );
    // The truth's lag (tests/fixtures/fit4-truth.toml) within 3 standard errors.
    assert!((v - 0.03).abs() < 3.0 * se, "tau = {v} ± {se}");
    // The simulated noise is 0.1 mm: the final model is near it, not mm off.
    assert!(
        rep["final"]["holdout_rms"].as_f64().unwrap() < 0.5e-3,
        "{rep}"
    );
}

/// One pose repeated 300 times: four pulley radii "fitted" at ± 0.0, "the data tells
/// them apart".
#[test]
fn one_pose_repeated_is_refused() {
    let dir = tempdir();
    let r = rows(&simulate(dir.path(), 300));
    let t = col(&r, "time");
    let mut one = vec![r[0].clone()];
    for k in 0..300 {
        let mut row = r[1].clone();
        row[t] = format!("{}", 0.05 * k as f64);
        one.push(row);
    }
    let out = fit(&write(dir.path(), "one.csv", &one), &[]);
    out.code(2)
        .stderr_has(&["one.csv", "1 distinct pose", "poses that differ"]);
}

/// `--holdout last:0.999` fitted 6 parameters on one sample; `every:1000` and
/// `blocks:1000` on 300 samples selected effects with no held-out error (blocks:1000
/// took minutes).
#[test]
fn holdouts_that_leave_too_little_are_refused() {
    let dir = tempdir();
    let meas = simulate(dir.path(), 300);
    fit(&meas, &["--holdout", "last:0.999"])
        .code(2)
        .stderr_has(&["last:0.999", "leaves 1 of the 300 samples", "at least 10"]);
    for h in ["every:1000", "blocks:1000"] {
        fit(&meas, &["--holdout", h])
            .code(2)
            .stderr_has(&[h, "holds out none of the 300 samples"]);
    }
}

/// A fit whose model has more parameters than the training samples have distinct poses
/// is refused, candidate by candidate (here: 8 training poses, each repeated).
#[test]
fn candidates_with_more_parameters_than_poses_are_refused() {
    let dir = tempdir();
    let r = rows(&simulate(dir.path(), 300));
    let t = col(&r, "time");
    let mut few = vec![r[0].clone()];
    for k in 0..300 {
        // 10 distinct poses, each held for 30 samples: 8 of them in the training 80 %.
        let mut row = r[1 + (k / 30) * 30].clone();
        row[t] = format!("{}", 0.05 * k as f64);
        few.push(row);
    }
    let json = dir.path().join("report.json");
    let out = fit(
        &write(dir.path(), "few.csv", &few),
        &["--report", json.to_str().unwrap()],
    );
    out.code(0)
        .stderr_has(&["pulley_position: refused", "more than the 8 distinct poses"]);
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let names = rep["covariance"]["parameters"].as_array().unwrap();
    assert!(names.len() <= 8, "{} parameters on 8 poses", names.len());
}

/// Lengths x 1e300: RMS "-" everywhere, "no structure", a fitted config written.
#[test]
fn values_beyond_the_config_cap_are_refused() {
    let dir = tempdir();
    let mut r = rows(&simulate(dir.path(), 100));
    let l1 = col(&r, "l1");
    for row in r.iter_mut().skip(1) {
        row[l1] = format!("{:e}", row[l1].parse::<f64>().unwrap() * 1e300);
    }
    let fitted = dir.path().join("fitted.toml");
    fit(
        &write(dir.path(), "big.csv", &r),
        &["-o", fitted.to_str().unwrap()],
    )
    .code(2)
    .stderr_has(&["big.csv", "column `l1`", "larger than 1e15"]);
    assert!(!fitted.exists(), "a fitted config was written");
}

/// A negative measured tension was used as it came.
#[test]
fn negative_measured_tension_is_refused() {
    let dir = tempdir();
    let mut r = rows(&simulate(dir.path(), 100));
    let f3 = col(&r, "f3");
    r[7][f3] = "-3.5".into();
    fit(&write(dir.path(), "neg.csv", &r), &[])
        .code(2)
        .stderr_has(&["neg.csv", "column `f3`", "negative", "only pulls"]);
}

/// `--bound pulley_radius=-1:0.1` was accepted (and a bound of EA at 0).
#[test]
fn bounds_below_the_physical_floor_are_refused() {
    let dir = tempdir();
    let meas = simulate(dir.path(), 100);
    for (bound, says) in [
        ("pulley_radius=-1:0.1", "a pulley radius (m) is >= 0"),
        ("elasticity=0:1e6", "EA (N) is > 0"),
        ("cable_sag=-0.1:0.1", "rho (kg/m) is >= 0"),
        ("length_scale=-2:0.1", "scale error is > -1"),
    ] {
        fit(&meas, &["--bound", bound])
            .code(2)
            .stderr_has(&[bound.split('=').next().unwrap(), says]);
    }
}

/// `--only X --exclude X` and `--fix X --only X` fitted nothing, silently.
#[test]
fn an_effect_both_tried_and_not_is_refused() {
    let dir = tempdir();
    let meas = simulate(dir.path(), 100);
    for (a, b, key) in [
        ("--only", "--exclude", "exclude"),
        ("--fix", "--only", "fix"),
    ] {
        fit(&meas, &[a, "time_lag,drift", b, "drift"])
            .code(2)
            .stderr_has(&["`drift`", "both in only", key]);
    }
}

/// A report naming an effect `fit` does not have (a typo: its parameters were held as
/// "not entering the analysis") or the same parameter twice was read.
#[test]
fn uncertainty_report_with_unknown_effect_or_repeated_name_is_refused() {
    let dir = tempdir();
    let write_report = |name: &str, names: &[&str]| {
        let n = names.len();
        let matrix: Vec<Vec<f64>> = (0..n)
            .map(|a| (0..n).map(|b| if a == b { 1e-6 } else { 0.0 }).collect())
            .collect();
        let path = dir.path().join(name);
        let json = serde_json::json!({"covariance": {"parameters": names, "matrix": matrix}});
        std::fs::write(&path, json.to_string()).unwrap();
        path
    };
    let typo = write_report(
        "typo.json",
        &["pulley_postion.P1.x", "pulley_position.P2.x"],
    );
    let twice = write_report(
        "twice.json",
        &["pulley_position.P1.x", "pulley_position.P1.x"],
    );
    let (out, csv) = analyze(
        &config("paper.toml"),
        &["--uncertainty", typo.to_str().unwrap(), "--samples", "2"],
    );
    out.code(2)
        .stderr_has(&["typo.json", "pulley_postion.P1.x", "an effect `fit` knows"]);
    assert!(csv.is_none());
    let (out, _) = analyze(
        &config("paper.toml"),
        &["--uncertainty", twice.to_str().unwrap(), "--samples", "2"],
    );
    out.code(2)
        .stderr_has(&["twice.json", "pulley_position.P1.x", "appears twice"]);
}

/// The DMA series shares the reader's cap: a constant force of 1e20 N gave
/// E* = 0.009 Pa and delta = -83 deg with exit 0.
#[test]
fn dma_force_beyond_the_cap_is_refused() {
    let dir = tempdir();
    let series = dma_series(dir.path());
    let mut r = rows(&series);
    let f = col(&r, "force");
    for row in r.iter_mut().skip(1) {
        row[f] = format!("{:e}", row[f].parse::<f64>().unwrap() + 1e20);
    }
    dma(&write(dir.path(), "f20.csv", &r)).code(2).stderr_has(&[
        "f20.csv",
        "column `force`",
        "larger than 1e15",
    ]);
}

/// A negated elongation gave E' < 0, delta = -173 deg and "unexplained: false".
#[test]
fn dma_loss_angle_outside_0_90_is_refused() {
    let dir = tempdir();
    let series = dma_series(dir.path());
    dma(&series).code(0);
    let mut r = rows(&series);
    let e = col(&r, "elongation");
    for row in r.iter_mut().skip(1) {
        row[e] = format!("{:e}", -row[e].parse::<f64>().unwrap());
    }
    dma(&write(dir.path(), "neg.csv", &r)).code(2).stderr_has(&[
        "neg.csv",
        "-173.0",
        "0 to 90 deg",
        "sign and units",
    ]);
}

/// A creep-free DMA series of a 100 GPa cable with a 7 deg loss angle.
fn dma_series(dir: &Path) -> PathBuf {
    let truth = dir.join("dma_truth.toml");
    std::fs::write(
        &truth,
        "frequency = 1.0\nsample_length = 0.2\ndiameter = 0.006\ncomplex_modulus = 100e9\nphase_deg = 7.0\nforce_mean = 1500.0\nforce_amplitude = 1000.0\nduration = 20.0\nsample_rate = 50.0\n",
    )
    .unwrap();
    let out = dir.join("dma.csv");
    cdpr([
        "simulate-dma".as_ref(),
        truth.as_os_str(),
        "--seed".as_ref(),
        "3".as_ref(),
        "--noise-force".as_ref(),
        "1".as_ref(),
        "--noise-elongation".as_ref(),
        "2e-7".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ])
    .code(0);
    out
}

fn dma(series: &Path) -> Outcome {
    cdpr([
        "dma".as_ref(),
        series.as_os_str(),
        "--frequency".as_ref(),
        "1".as_ref(),
        "--sample-length".as_ref(),
        "0.2".as_ref(),
        "--diameter".as_ref(),
        "0.006".as_ref(),
    ])
}

/// A fit report of another robot given to `analyze --uncertainty` ran: its covariance
/// was applied to pulleys it was never fitted on.
#[test]
fn uncertainty_report_of_another_robot_is_refused() {
    let dir = tempdir();
    let meas = simulate(dir.path(), 100);
    let fit4 = dir.path().join("fit4.json");
    fit(&meas, &["--report", fit4.to_str().unwrap()]).code(0);
    let (out, csv) = analyze(
        &config("paper.toml"),
        &["--uncertainty", fit4.to_str().unwrap(), "--samples", "2"],
    );
    out.code(2)
        .stderr_has(&["fit4.json", "robot \"fit4\"", "\"paper\""]);
    assert!(csv.is_none());
    // Same name and cables, but one pulley 2 m from the paper robot's.
    let names: Vec<String> = (1..=8).map(|i| format!("P{i}")).collect();
    let text = std::fs::read_to_string(config("paper.toml")).unwrap();
    let cfg: toml::Value = toml::from_str(&text).unwrap();
    let cables = cfg["cables"].as_array().unwrap();
    let point = |c: &toml::Value, k: &str| -> Vec<f64> {
        c[k].as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect()
    };
    let mut pulleys: Vec<Vec<f64>> = cables.iter().map(|c| point(c, "pulley")).collect();
    let anchors: Vec<Vec<f64>> = cables.iter().map(|c| point(c, "anchor")).collect();
    pulleys[2][0] += 2.0;
    let report = dir.path().join("moved.json");
    let json = serde_json::json!({
        "covariance": {"parameters": ["pulley_position.P1.x"], "matrix": [[1e-6]]},
        "robot": {"name": "paper", "cables": names, "pulleys": pulleys, "anchors": anchors},
    });
    std::fs::write(&report, json.to_string()).unwrap();
    let (out, _) = analyze(
        &config("paper.toml"),
        &["--uncertainty", report.to_str().unwrap(), "--samples", "2"],
    );
    out.code(2)
        .stderr_has(&["moved.json", "pulley point of cable P3", "another robot"]);
}

/// A calibration uncertainty of a family that has none, or one that is not a positive
/// number, is refused rather than ignored.
#[test]
fn calibration_of_an_unknown_quantity_or_not_positive_is_refused() {
    let dir = tempdir();
    let meas = simulate(dir.path(), 100);
    fit(&meas, &["--calibration", "time_lag=0.1"])
        .code(2)
        .stderr_has(&["calibration `time_lag`", "length_scale"]);
    fit(&meas, &["--calibration", "length_scale=0"])
        .code(2)
        .stderr_has(&["calibration of `length_scale`", "> 0"]);
}

/// `scampi_to_csv` without the data folder printed "not found ... nothing converted"
/// and exited 0.
#[test]
fn scampi_converter_without_data_exits_non_zero() {
    // NB: the example is built with the tests, next to their binary's folder.
    let exe = std::env::current_exe().unwrap();
    let example = exe
        .parent()
        .and_then(Path::parent)
        .map(|d| d.join("examples").join("scampi_to_csv"));
    let Some(example) = example.filter(|p| p.exists()) else {
        eprintln!("skipped: the scampi_to_csv example is not built next to the tests");
        return;
    };
    let dir = tempdir();
    let out = dir.path().join("out.csv");
    let run = std::process::Command::new(example)
        .arg(&out)
        .arg(dir.path().join("no-such-folder"))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2), "{run:?}");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("not found"), "{stderr}");
    assert!(!out.exists());
}
