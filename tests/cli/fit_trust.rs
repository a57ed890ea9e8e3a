//! `fit` as a user runs it with what they know: hold-outs, bounds, priors, noise, the
//! effect list; every fitted config then goes through `analyze`.

use super::common::{analyze_ok, cdpr, fixture, tempdir};

/// `poses` samples of the fixture `truth` (seed 3).
fn simulate(dir: &Path, truth: &str, poses: usize) -> std::path::PathBuf {
    super::common::simulate(dir, truth, poses, 3)
}
use std::path::Path;

fn report(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn fit_options_reach_the_fit_and_the_report() {
    let dir = tempdir();
    let meas = simulate(dir.path(), "fit4-truth.toml", 600);
    let fitted = dir.path().join("fitted.toml");
    let json = dir.path().join("report.json");
    let out = cdpr([
        "fit".as_ref(),
        fixture("fit4.toml").as_os_str(),
        meas.as_os_str(),
        "-o".as_ref(),
        fitted.as_os_str(),
        "--report".as_ref(),
        json.as_os_str(),
        "--holdout".as_ref(),
        "blocks:3".as_ref(),
        "--noise-length".as_ref(),
        "1e-4".as_ref(),
        "--bound".as_ref(),
        "pulley_radius=0:0.1".as_ref(),
        "--prior".as_ref(),
        "length_offset=0.01".as_ref(),
        "--exclude".as_ref(),
        "drift,frame_offset".as_ref(),
        "--fix".as_ref(),
        "pulley_position".as_ref(),
    ]);
    out.code(0);
    let r = report(&json);
    assert_eq!(r["holdout"], "blocks:3");
    assert_eq!(r["fixed"], serde_json::json!(["pulley_position"]));
    assert_eq!(r["priors"]["length_offset"], 0.01);
    assert_eq!(
        r["bounds"]["pulley_radius.common"]["radius"],
        serde_json::json!([0.0, 0.1])
    );
    assert!(r["noise"]["ratio"].as_f64().is_some(), "{}", r["noise"]);
    let steps: Vec<&str> = r["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["effect"].as_str().unwrap())
        .collect();
    assert!(
        steps.contains(&"time_lag") && steps.contains(&"pulley_radius"),
        "{steps:?}"
    );
    for e in ["drift", "frame_offset", "pulley_position"] {
        assert!(!steps.contains(&e), "{e} was tried: {steps:?}");
    }
    // The table's last row before the verdict is the final model.
    let last = out
        .stderr
        .lines()
        .take_while(|l| !l.starts_with("  ") && !l.starts_with("unexplained"))
        .last()
        .unwrap();
    assert!(last.starts_with("final"), "{}", out.stderr);
    analyze_ok(&fitted, &[]);
}

#[test]
fn the_config_fit_table_sets_the_defaults_and_the_command_line_wins() {
    let dir = tempdir();
    let meas = simulate(dir.path(), "fit4-truth.toml", 300);
    let text = std::fs::read_to_string(fixture("fit4.toml")).unwrap()
        + "\n[fit]\nholdout = \"every:4\"\nonly = [\"time_lag\", \"pulley_radius\"]\n";
    let config = dir.path().join("c.toml");
    std::fs::write(&config, text).unwrap();
    let json = dir.path().join("r.json");
    let fitted = dir.path().join("f.toml");
    let run = |extra: &[&str]| {
        let mut args: Vec<std::ffi::OsString> = vec![
            "fit".into(),
            config.clone().into(),
            meas.clone().into(),
            "--report".into(),
            json.clone().into(),
            "-o".into(),
            fitted.clone().into(),
        ];
        args.extend(extra.iter().map(Into::into));
        cdpr(args).code(0);
        report(&json)
    };
    let r = run(&[]);
    assert_eq!(r["holdout"], "every:4");
    assert_eq!(r["tried"], serde_json::json!(["pulley_radius", "time_lag"]));
    // The fitted config keeps the table, and analyze reads it.
    assert!(std::fs::read_to_string(&fitted).unwrap().contains("[fit]"));
    analyze_ok(&fitted, &[]);
    let r = run(&["--holdout", "last:0.3"]);
    assert_eq!(r["holdout"], "last:0.3");
}

#[test]
fn bad_fit_settings_are_refused_with_the_key() {
    let dir = tempdir();
    let meas = simulate(dir.path(), "fit4-truth.toml", 50);
    let config = fixture("fit4.toml");
    for (extra, needles) in [
        (vec!["--holdout", "some:3"], vec!["--holdout", "every:K"]),
        (
            vec!["--fix", "no_such_effect"],
            vec!["no_such_effect", "pulley_position"],
        ),
        (
            vec!["--prior", "pulley_radius=-1"],
            vec!["pulley_radius", "> 0"],
        ),
        (
            vec!["--bound", "pulley_radius=0.2:0.1"],
            vec!["pulley_radius", "min < max"],
        ),
        (vec!["--bound", "pulley_radius"], vec!["FAMILY=MIN:MAX"]),
    ] {
        let mut args: Vec<std::ffi::OsString> =
            vec!["fit".into(), config.clone().into(), meas.clone().into()];
        args.extend(extra.iter().map(Into::into));
        cdpr(args).code(2).stderr_has(&needles);
    }
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string(&config).unwrap() + "\n[fit]\nholdout = 5\n",
    )
    .unwrap();
    cdpr(["fit".as_ref(), bad.as_os_str(), meas.as_os_str()])
        .code(2)
        .stderr_has(&["bad.toml", "[fit] holdout"]);
}
