//! `pose`: the kinematics and tensions at one platform position, as text and JSON, and
//! invalid poses.

use super::common::{cdpr, config, fixture, paper_run};
use serde_json::Value;

const CASES: [&str; 4] = ["x10", "x100", "y10", "y100"];

fn pose_json(at: &str) -> Value {
    let out = cdpr([
        "pose",
        config("paper.toml").to_str().unwrap(),
        "--at",
        at,
        "--json",
    ]);
    out.code(0);
    serde_json::from_str(&out.stdout)
        .unwrap_or_else(|e| panic!("pose --json is not JSON ({e}):\n{}", out.stdout))
}

#[test]
fn text_names_every_cable_and_load_case() {
    let out = cdpr([
        "pose",
        config("paper.toml").to_str().unwrap(),
        "--at",
        "0,0,0.4",
    ]);
    out.code(0);
    for i in 1..=8 {
        let name = format!("P{i}");
        assert!(
            out.stdout
                .lines()
                .any(|l| l.split_whitespace().next() == Some(&name)),
            "no row for cable {name}:\n{}",
            out.stdout
        );
    }
    for case in CASES {
        out.stdout_has(&[&format!("load case {case}:")]);
    }
}

#[test]
fn json_has_unit_directions_and_tensions() {
    let json = pose_json("0,0,0.4");
    let pos: Vec<f64> = json["position"]
        .as_array()
        .expect("position")
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(pos, [0.0, 0.0, 0.4]);
    let cables = json["cables"].as_array().expect("cables is an array");
    assert_eq!(cables.len(), 8);
    for (i, c) in cables.iter().enumerate() {
        assert_eq!(c["name"], format!("P{}", i + 1).as_str());
        let length = c["length"]
            .as_f64()
            .unwrap_or_else(|| panic!("cable {i}: {c}"));
        assert!(
            length.is_finite() && length > 0.0,
            "cable {i}: length {length}"
        );
        let u: Vec<f64> = c["unit"]
            .as_array()
            .unwrap_or_else(|| panic!("cable {i}: {c}"))
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(u.len(), 3);
        let norm = u.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() <= 1e-9, "cable {i}: |u| = {norm}");
    }
    let cases = json["load_cases"]
        .as_array()
        .expect("load_cases is an array");
    let names: Vec<&str> = cases.iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(names, CASES);
    for c in cases {
        let status = c["status"]
            .as_str()
            .unwrap_or_else(|| panic!("no status: {c}"));
        assert!(
            ["feasible", "infeasible", "solver_error"].contains(&status),
            "{c}"
        );
        if status == "feasible" {
            let t = c["tensions"].as_array().unwrap_or_else(|| panic!("{c}"));
            assert_eq!(t.len(), 8, "{c}");
            for v in t {
                let v = v.as_f64().unwrap();
                assert!((0.0..=4000.0).contains(&v), "tension {v}: {c}");
            }
        }
    }
    assert_eq!(
        json["feasible"], true,
        "the centre of the paper grid is feasible"
    );
}

/// `pose` and `analyze` agree at a grid point: the worst case's tensions are the same.
#[test]
fn pose_agrees_with_analyze_at_a_grid_point() {
    let map = &paper_run().map;
    let row = map
        .find([0.0, 0.0, 0.4])
        .expect("(0, 0, 0.4) is on the paper grid");
    assert!(map.feasible(row));
    let worst = map.get(row, "worst_case");
    let json = pose_json("0,0,0.4");
    let case = json["load_cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == worst)
        .unwrap_or_else(|| panic!("no load case {worst} in pose output"));
    let t = case["tensions"].as_array().unwrap();
    for (i, v) in t.iter().enumerate() {
        let (p, a) = (v.as_f64().unwrap(), map.num(row, &format!("t{}", i + 1)));
        assert!(
            (p - a).abs() <= 1e-9 * a.abs().max(1.0),
            "t{}: pose {p}, analyze {a}",
            i + 1
        );
    }
}

/// With the centre placed so that P1's anchor sits on P1's pulley, the pose is invalid.
#[test]
fn anchor_on_a_pulley_is_an_invalid_pose() {
    // P1: pulley (-0.455, 0.540, 0.884), anchor (-0.13, 0.13, -0.13) in the platform frame.
    let out = cdpr([
        "pose",
        config("paper.toml").to_str().unwrap(),
        "--at",
        "-0.325,0.41,1.014",
    ]);
    out.code(2).stderr_has(&["invalid pose", "P1"]);
}

#[test]
fn zero_cable_length_is_an_invalid_pose() {
    let out = cdpr([
        "pose",
        fixture("one-cable-origin.toml").to_str().unwrap(),
        "--at",
        "0.2,0.3,0.9",
    ]);
    out.code(2)
        .stderr_has(&["invalid pose", "cable C1", "zero free cable length"]);
    assert_eq!(out.stdout, "");
}

#[test]
fn malformed_at_is_refused() {
    let out = cdpr([
        "pose",
        config("paper.toml").to_str().unwrap(),
        "--at",
        "0,0",
    ]);
    out.code(2).stderr_has(&["--at", "three"]);
}

/// Far enough away the lengths overflow: report an invalid pose rather than nulls.
#[test]
fn pose_far_away_does_not_report_infinite_lengths() {
    let out = cdpr([
        "pose",
        config("paper.toml").to_str().unwrap(),
        "--at",
        "1e308,1e308,1e308",
        "--json",
    ]);
    out.no_panic();
    if out.code == Some(0) {
        let json: Value = serde_json::from_str(&out.stdout).unwrap();
        for c in json["cables"].as_array().unwrap() {
            assert!(c["length"].as_f64().is_some_and(f64::is_finite), "{c}");
        }
    } else {
        // Refused either as an invalid pose or, before any kinematics, as an --at value
        // beyond the largest magnitude accepted.
        out.code(2);
        assert!(
            out.stderr.contains("invalid pose") || out.stderr.contains("--at"),
            "{}",
            out.stderr
        );
    }
}
