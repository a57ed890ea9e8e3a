//! The catenary cable model (`[cable] model = "catenary"`) on the command line: its
//! columns, its `pose` report, its config errors, and no weight as the linear cable.

use super::common::{analyze_ok, cdpr, fixture, VoxelMap};

const CRANE: &str = "crane-point-mass.toml";

fn catenary_sets(weight: &str) -> Vec<String> {
    [
        "cable.model=\"catenary\"".to_string(),
        format!("cable.weight_per_length={weight}"),
        "cable.modulus=7.4e8".to_string(),
    ]
    .into_iter()
    .flat_map(|s| ["--set".to_string(), s])
    .collect()
}

fn run(sets: &[String], columns: bool) -> VoxelMap {
    let mut args: Vec<&str> = sets.iter().map(String::as_str).collect();
    if columns {
        args.extend(["--columns", "cable"]);
    }
    let (_, csv) = analyze_ok(&fixture(CRANE), &args);
    VoxelMap::parse(&csv)
}

#[test]
fn cable_columns_add_pulley_tensions_and_sags() {
    let map = run(&catenary_sets("0.1035"), true);
    assert_eq!(map.feasible_count(), map.rows.len());
    for i in 1..=4 {
        for row in 0..map.rows.len() {
            let (t, tp) = (
                map.num(row, &format!("t{i}")),
                map.num(row, &format!("tp{i}")),
            );
            let sag = map.num(row, &format!("sag{i}"));
            // The pulley end also holds the cable's own weight, at most w times its length.
            let l = map.num(row, &format!("l{i}"));
            assert!(
                tp > t && tp - t <= 0.1035 * l * 1.0001,
                "row {row}: {t} {tp}"
            );
            assert!(sag > 0.0 && sag < 1.0, "row {row}: sag {sag}");
        }
    }
    // Without --columns cable the default columns only.
    let plain = run(&catenary_sets("0.1035"), false);
    assert!(!plain
        .header
        .iter()
        .any(|h| h.starts_with("tp") || h.starts_with("sag")));
}

#[test]
fn no_weight_is_the_linear_cable() {
    let lin = run(
        &[
            "--set".into(),
            "cable.model=\"linear\"".into(),
            "--set".into(),
            "cable.modulus=7.4e8".into(),
        ],
        true,
    );
    let cat = run(&catenary_sets("0"), true);
    for name in ["feasible", "t1", "t2", "t3", "t4", "l1", "l4", "k_min"] {
        let c = (lin.col(name), cat.col(name));
        for (a, b) in lin.rows.iter().zip(&cat.rows) {
            assert_eq!(a[c.0], b[c.1], "column {name}");
        }
    }
    for row in 0..cat.rows.len() {
        assert_eq!(cat.get(row, "tp1"), cat.get(row, "t1"));
        assert_eq!(cat.get(row, "sag2"), "0");
    }
}

#[test]
fn pose_reports_each_cables_catenary() {
    let mut args = vec![
        "pose".to_string(),
        fixture(CRANE).display().to_string(),
        "--at".into(),
        "0.5,-2,4".into(),
        "--json".into(),
    ];
    args.extend(catenary_sets("0.1035"));
    let out = cdpr(&args);
    out.code(0);
    let v: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
    let case = &v["load_cases"][0];
    let cats = case["catenary"].as_array().expect("a catenary per cable");
    assert_eq!(cats.len(), 4);
    for (c, t) in cats.iter().zip(case["tensions"].as_array().unwrap()) {
        assert_eq!(c["anchor_tension"], *t);
        assert!(c["pulley_tension"].as_f64().unwrap() > t.as_f64().unwrap());
        assert!(c["sag"].as_f64().unwrap() > 0.01);
    }
    // The commanded length is the catenary's.
    assert_eq!(
        case["cable"]["cables"][0]["unstretched_length"],
        cats[0]["unstretched_length"]
    );
}

#[test]
fn catenary_config_errors_name_the_key() {
    let crane = fixture(CRANE).display().to_string();
    let out = cdpr([
        "analyze",
        &crane,
        "--set",
        "cable.model=\"catenary\"",
        "--set",
        "cable.modulus=7.4e8",
        "-o",
        "-",
    ]);
    out.code(2)
        .stderr_has(&["cable.model", "weight_per_length"]);
    let mut args = vec![
        "analyze".to_string(),
        crane.clone(),
        "-o".into(),
        "-".into(),
    ];
    args.extend(catenary_sets("-0.1"));
    cdpr(&args)
        .code(2)
        .stderr_has(&["cable.weight_per_length", "-0.1", ">= 0"]);
    // Another model ignores the key, and says so.
    let out = cdpr([
        "analyze",
        &crane,
        "--set",
        "cable.weight_per_length=0.1",
        "-o",
        "-",
        "-q",
    ]);
    out.code(0)
        .stderr_has(&["weight_per_length", "catenary", "ignored"]);
}
