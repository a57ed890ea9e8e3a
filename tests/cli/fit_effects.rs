//! The calibration keys on the command line: the commanded lengths of `analyze
//! --columns cable` and `pose` include them, and what `fit -o` writes, `analyze` loads
//! and `simulate` reads as truth.

use crate::cli::common::{cdpr, config, tempdir, VoxelMap};
use std::path::Path;

const ROBOT: &str = include_str!("../../src/fit/test_robot.toml");

fn p(path: &Path) -> String {
    path.display().to_string()
}

/// The paper's robot (log model) with and without encoder errors on P2 and an anchor
/// offset on P5: the commanded lengths move by exactly the encoder error, the
/// elongations do not, and the anchor offset changes the geometry.
#[test]
fn commanded_lengths_include_the_calibration_keys() {
    let dir = tempdir();
    let run = |name: &str, sets: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "analyze".to_string(),
            p(&config("paper.toml")),
            "--set".into(),
            "grid.step=0.2".into(),
            "--columns".into(),
            "cable".into(),
            "-o".into(),
            p(&out),
        ];
        for s in sets {
            args.extend(["--set".to_string(), s.to_string()]);
        }
        cdpr(&args).code(0);
        VoxelMap::parse(&std::fs::read_to_string(out).unwrap())
    };
    let plain = run("plain.csv", &[]);
    let cal = run(
        "cal.csv",
        &[
            "cables.P2.length_offset=0.003",
            "cables.P2.length_scale=0.002",
            "cables.P2.length_poly=0.001",
        ],
    );
    let mut compared = 0;
    for row in 0..plain.rows.len() {
        if !plain.feasible(row) {
            continue;
        }
        let l = plain.num(row, "l2");
        let expected = 1.002 * l + 0.001 * l * l + 0.003;
        assert!((cal.num(row, "l2") - expected).abs() < 1e-12, "row {row}");
        assert_eq!(cal.get(row, "l1"), plain.get(row, "l1"));
        assert_eq!(cal.get(row, "dl2"), plain.get(row, "dl2"));
        compared += 1;
    }
    assert!(compared > 10, "{compared}");
    let moved = run("anchor.csv", &["cables.P5.anchor_offset=[0.0,0.0,0.01]"]);
    let row = (0..plain.rows.len()).find(|&r| plain.feasible(r)).unwrap();
    assert_ne!(moved.get(row, "l5"), plain.get(row, "l5"));

    // `pose` says the same.
    let pose = |sets: &[&str]| {
        let mut args = vec![
            "pose".to_string(),
            p(&config("paper.toml")),
            "--at".into(),
            "0,0,0.4".into(),
            "--json".into(),
        ];
        for s in sets {
            args.extend(["--set".to_string(), s.to_string()]);
        }
        let o = cdpr(&args);
        o.code(0);
        let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
        v["load_cases"][0]["cable"]["cables"][1]["unstretched_length"]
            .as_f64()
            .unwrap_or_else(|| panic!("{}", o.stdout))
    };
    let l = pose(&[]);
    let lc = pose(&["cables.P2.length_offset=0.003"]);
    assert!((lc - l - 0.003).abs() < 1e-12, "{l} {lc}");
}

/// simulate -> fit -o -> analyze and simulate again: the fitted config carries the
/// calibration keys, `analyze` loads it, and `simulate` takes it as truth.
#[test]
fn fit_output_is_loaded_by_analyze_and_read_by_simulate() {
    let dir = tempdir();
    let d = dir.path();
    std::fs::write(d.join("robot.toml"), ROBOT).unwrap();
    std::fs::write(
        d.join("truth.toml"),
        format!("{ROBOT}\n[effects]\ntilt = 0.15\nbody_offset = [0.0, 0.0, 0.03]\n"),
    )
    .unwrap();
    let simulate = |truth: &str, csv: &str| {
        cdpr([
            "simulate",
            &p(&d.join(truth)),
            "--poses",
            "200",
            "--seed",
            "5",
            "--noise-length",
            "1e-4",
            "-o",
            &p(&d.join(csv)),
        ])
        .code(0);
    };
    simulate("truth.toml", "meas.csv");
    let fit = cdpr([
        "fit",
        &p(&d.join("robot.toml")),
        &p(&d.join("meas.csv")),
        "-o",
        &p(&d.join("fitted.toml")),
    ]);
    fit.code(0);
    let fitted = std::fs::read_to_string(d.join("fitted.toml")).unwrap();
    let table: toml::Table = toml::from_str(&fitted).unwrap();
    let b = table["measurement"]["body_offset"].as_array().unwrap();
    assert!((b[2].as_float().unwrap() - 0.03).abs() < 2e-3, "{fitted}");
    cdpr([
        "analyze",
        &p(&d.join("fitted.toml")),
        "-o",
        &p(&d.join("fitted.csv")),
    ])
    .code(0);
    // Truth keys twice (the fitted body offset and [effects]) are refused.
    std::fs::write(
        d.join("twice.toml"),
        format!("{fitted}\n[effects]\nbody_offset = [0.0, 0.0, 0.01]\n"),
    )
    .unwrap();
    cdpr([
        "simulate",
        &p(&d.join("twice.toml")),
        "--poses",
        "10",
        "-o",
        &p(&d.join("twice.csv")),
    ])
    .code(2)
    .stderr_has(&["[measurement] body_offset", "effects.body_offset"]);
    std::fs::write(
        d.join("again.toml"),
        format!("{fitted}\n[effects]\ntilt = 0.15\n"),
    )
    .unwrap();
    simulate("again.toml", "again.csv");
}
