//! `pose`: the kinematics and tensions at one platform position, as text and JSON, and
//! invalid poses; for an under-actuated robot, its equilibrium at the position.

use super::common::{analyze_ok, cdpr, config, fixture, paper_run, tempdir, VoxelMap};
use serde_json::Value;
use std::path::Path;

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

/// `pose CONFIG --at AT --json EXTRA...`, which must succeed, parsed.
fn pose_json_of(config: &Path, at: &str, extra: &[&str]) -> Value {
    let mut args = vec!["pose", config.to_str().unwrap(), "--at", at, "--json"];
    args.extend(extra);
    let out = cdpr(&args);
    out.code(0);
    serde_json::from_str(&out.stdout)
        .unwrap_or_else(|e| panic!("pose --json is not JSON ({e}):\n{}", out.stdout))
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("not a number: {x}")))
        .collect()
}

/// A CSV field that is empty or a number, as the JSON writes it (`null` or a number).
fn csv_number(map: &VoxelMap, row: usize, column: &str) -> Option<f64> {
    let s = map.get(row, column);
    (!s.is_empty()).then(|| map.num(row, column))
}

/// The rows of the equilibrium map worth a pose: the first and last of every
/// (status, cause, stable) class, and the most tilted.
fn sample_rows(map: &VoxelMap) -> Vec<usize> {
    let mut rows = Vec::new();
    let mut classes: Vec<(String, String, String)> = Vec::new();
    for r in 0..map.rows.len() {
        let class = (
            map.get(r, "status").to_string(),
            map.get(r, "cause").to_string(),
            map.get(r, "stable").to_string(),
        );
        if !classes.contains(&class) {
            classes.push(class.clone());
            rows.push(r);
            let last = (0..map.rows.len())
                .rev()
                .find(|&q| {
                    map.get(q, "status") == class.0
                        && map.get(q, "cause") == class.1
                        && map.get(q, "stable") == class.2
                })
                .unwrap();
            rows.push(last);
        }
    }
    let tilt = |r: usize| {
        csv_number(map, r, "roll").unwrap_or(0.0).abs()
            + csv_number(map, r, "pitch").unwrap_or(0.0).abs()
    };
    let most = (0..map.rows.len())
        .max_by(|&a, &b| tilt(a).total_cmp(&tilt(b)))
        .unwrap();
    rows.push(most);
    rows.sort_unstable();
    rows.dedup();
    rows
}

/// The under-actuated `pose` at a grid point is the equilibrium map's row there: the
/// same orientation, tensions, commanding lengths, stability, residual, status and
/// cause, to the last digit the CSV prints (the shortest that reads back the same
/// number). SCAMPI (4 cables, a rigid body) and the 3-cable crane (a point mass), each
/// over a grid reaching above the pulleys, where the cables would push.
#[test]
fn underactuated_pose_is_the_equilibrium_map_row_at_that_point() {
    for (config, cables) in [
        (config("scampi.toml"), 4),
        (fixture("crane-3-point-mass.toml"), 3),
    ] {
        let (_, csv) = analyze_ok(
            &config,
            &[
                "--set",
                "grid.y=[-4.5, 0.0]",
                "--set",
                "grid.z=[2.0, 9.5]",
                "--set",
                "grid.step=1.5",
            ],
        );
        let map = VoxelMap::parse(&csv);
        assert_eq!(map.cables(), cables);
        let rows = sample_rows(&map);
        let statuses: Vec<&str> = rows.iter().map(|&r| map.get(r, "status")).collect();
        assert!(
            statuses.contains(&"feasible") && statuses.contains(&"infeasible"),
            "{}: the grid must hold both: {statuses:?}",
            config.display()
        );
        for r in rows {
            let at = format!(
                "{},{},{}",
                map.get(r, "x"),
                map.get(r, "y"),
                map.get(r, "z")
            );
            let what = format!("{} at {at}", config.display());
            let json = pose_json_of(&config, &at, &[]);
            assert_eq!(json["load_cases"], Value::Array(vec![]), "{what}");
            let e = &json["equilibrium"];
            assert_eq!(e["status"], map.get(r, "status"), "{what}: {e}");
            let cause = map.get(r, "cause");
            if cause.is_empty() {
                assert_eq!(e["cause"], Value::Null, "{what}: {e}");
            } else {
                assert_eq!(e["cause"], cause, "{what}: {e}");
            }
            assert_eq!(json["feasible"], map.feasible(r), "{what}");
            let stable = match map.get(r, "stable") {
                "" => Value::Null,
                s => Value::Bool(s == "true"),
            };
            assert_eq!(e["stable"], stable, "{what}: {e}");
            let rpy = numbers(&e["rpy_rad"]);
            for (k, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
                if let Some(a) = csv_number(&map, r, axis) {
                    assert_eq!(rpy[k], a, "{what}: {axis}");
                }
            }
            let tensions = numbers(&e["tensions"]);
            let lengths = numbers(&e["lengths"]);
            for i in 1..=cables {
                match csv_number(&map, r, &format!("t{i}")) {
                    Some(t) => assert_eq!(tensions[i - 1], t, "{what}: t{i}"),
                    None => assert!(tensions.is_empty(), "{what}: t{i}"),
                }
                match csv_number(&map, r, &format!("l{i}")) {
                    Some(l) => assert_eq!(lengths[i - 1], l, "{what}: l{i}"),
                    None => assert!(lengths.is_empty(), "{what}: l{i}"),
                }
            }
            assert_eq!(
                e["stiffness_min"].as_f64(),
                csv_number(&map, r, "stiffness_min"),
                "{what}"
            );
            assert_eq!(
                e["residual"].as_f64(),
                csv_number(&map, r, "residual"),
                "{what}"
            );
        }
    }
}

/// `R = Rz(yaw) Ry(pitch) Rx(roll)`, written out.
fn rotation([r, p, y]: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = r.sin_cos();
    let (sp, cp) = p.sin_cos();
    let (sy, cy) = y.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

fn apply(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|j| m[i][j] * v[j]).sum())
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: [f64; 3]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn triple(v: &toml::Value) -> [f64; 3] {
    let a: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_float().unwrap())
        .collect();
    [a[0], a[1], a[2]]
}

/// The equilibrium pose reports balances the platform, checked from the config alone:
/// at the orientation reached, each cable's unit vector and length are those of the
/// straight line from its anchor to its pulley, and the tensions along them with the
/// weight at the centre of mass sum to no force and no moment. Tensions of a feasible
/// equilibrium are within the limits; a commanded yaw is kept.
#[test]
fn underactuated_pose_tensions_balance_the_weight_at_the_orientation_reached() {
    let cases: [(std::path::PathBuf, &str, &[&str]); 6] = [
        (config("scampi.toml"), "0.5,-2,4", &[]),
        (config("scampi.toml"), "-0.5,-4.5,2", &[]),
        (config("scampi.toml"), "1,0.5,5.5", &[]),
        (
            config("scampi.toml"),
            "0.3,-1,3",
            &["--set", "platform.orientation=[0.0, 0.0, 0.1]"],
        ),
        (fixture("crane-3-point-mass.toml"), "0.5,-2,4", &[]),
        (fixture("crane-3-point-mass.toml"), "-0.5,0.5,2", &[]),
    ];
    let mut tilted = false;
    for (path, at, extra) in cases {
        let what = format!("{} at {at} {extra:?}", path.display());
        let table: toml::Table = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let json = pose_json_of(&path, at, extra);
        let e = &json["equilibrium"];
        assert_eq!(e["found"], true, "{what}: {e}");
        let position = numbers(&json["position"]);
        let position = [position[0], position[1], position[2]];
        let rpy = numbers(&e["rpy_rad"]);
        let rpy = [rpy[0], rpy[1], rpy[2]];
        if extra.is_empty() {
            assert_eq!(rpy[2], 0.0, "{what}: the yaw is commanded");
        } else {
            assert_eq!(rpy[2], 0.1, "{what}: the yaw is commanded");
        }
        tilted |= rpy[0].abs() > 0.05 && rpy[1].abs() > 0.05;
        let rot = rotation(rpy);
        let platform = table["platform"].as_table().unwrap();
        let mass = platform["mass"].as_float().unwrap();
        let gravity = triple(&table["gravity"]);
        let weight = gravity.map(|g| mass * g);
        let com = apply(&rot, triple(&platform["com"]));
        let tensions = numbers(&e["tensions"]);
        let lengths = numbers(&e["lengths"]);
        let cables = table["cables"].as_array().unwrap();
        assert_eq!(tensions.len(), cables.len(), "{what}");
        let (mut force, mut moment) = (weight, cross(com, weight));
        for (i, (cable, reported)) in cables
            .iter()
            .zip(json["cables"].as_array().unwrap())
            .enumerate()
        {
            let arm = apply(&rot, triple(&cable["anchor"]));
            let pulley = triple(&cable["pulley"]);
            let line = [0, 1, 2].map(|k| pulley[k] - position[k] - arm[k]);
            let length = norm(line);
            let unit = line.map(|x| x / length);
            let u = numbers(&reported["unit"]);
            for k in 0..3 {
                assert!(
                    (u[k] - unit[k]).abs() <= 1e-12,
                    "{what}: cable {i} unit {u:?} vs {unit:?}"
                );
            }
            // NB: rigid cables without a pulley radius: the commanding length is the line's.
            assert!(
                (lengths[i] - length).abs() <= 1e-12 * length,
                "{what}: cable {i} length"
            );
            let pull = unit.map(|x| tensions[i] * x);
            let turn = cross(arm, pull);
            for k in 0..3 {
                force[k] += pull[k];
                moment[k] += turn[k];
            }
        }
        let scale = norm(weight);
        assert!(norm(force) <= 1e-9 * scale, "{what}: net force {force:?}");
        assert!(
            norm(moment) <= 1e-9 * scale,
            "{what}: net moment {moment:?}"
        );
        if e["status"] == "feasible" {
            let limits = table["cable"].as_table().unwrap();
            let (lo, hi) = (
                limits["tension_min"].as_float().unwrap(),
                limits["tension_max"].as_float().unwrap(),
            );
            for t in &tensions {
                assert!((lo..=hi).contains(t), "{what}: tension {t}");
            }
        }
    }
    assert!(
        tilted,
        "some equilibrium must be tilted about both free axes"
    );
}

/// Options about load cases, which an equilibrium of the weight at rest does not have,
/// are refused by name, with exit code 2 and nothing on standard output.
#[test]
fn underactuated_pose_refuses_the_load_case_options_by_name() {
    let dir = tempdir();
    let scampi = config("scampi.toml");
    let text = std::fs::read_to_string(&scampi).unwrap();
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with("orientation = "))
        .collect();
    let with_set = dir.path().join("scampi-set.toml");
    std::fs::write(
        &with_set,
        format!(
            "{}\n[orientation_set]\nroll = [0.0, 0.1]\n",
            kept.join("\n")
        ),
    )
    .unwrap();
    let crane = fixture("crane-3-point-mass.toml");
    let cases: [(&Path, &[&str], &[&str]); 5] = [
        (
            &scampi,
            &["--geometric-stiffness"],
            &["--geometric-stiffness", "under-actuated"],
        ),
        (
            &scampi,
            &["--compare-models"],
            &["--compare-models", "under-actuated"],
        ),
        (
            &crane,
            &["--compare-models"],
            &["--compare-models", "under-actuated", "3 cables"],
        ),
        (&with_set, &[], &["[orientation_set]", "under-actuated"]),
        (
            &scampi,
            &["--set", "analysis.condition=\"wrench_closure\""],
            &["wrench_closure", "under-actuated"],
        ),
    ];
    for (path, extra, needles) in cases {
        let mut args = vec!["pose", path.to_str().unwrap(), "--at", "0.5,-2,4"];
        args.extend(extra);
        let out = cdpr(&args);
        out.code(2).no_panic().stderr_has(needles);
        assert_eq!(out.stdout, "", "{extra:?}");
    }
    // The same position without them has its equilibrium.
    let out = cdpr(["pose", scampi.to_str().unwrap(), "--at", "0.5,-2,4"]);
    out.code(0).stdout_has(&[
        "equilibrium found, feasible",
        "commanded x, y, z, yaw; free roll, pitch",
    ]);
}

/// The point-mass crane's cables all end at its centre: placed on a pulley, a cable has
/// no length, and `pose` says so naming `--at` and the cable.
#[test]
fn underactuated_pose_at_an_invalid_position_names_at() {
    let out = cdpr([
        "pose",
        fixture("crane-3-point-mass.toml").to_str().unwrap(),
        "--at",
        "-1.98747,-8.31966,8.47185",
    ]);
    out.code(2).no_panic().stderr_has(&[
        "--at",
        "invalid pose",
        "cable C1",
        "zero free cable length",
    ]);
    assert_eq!(out.stdout, "");
}

/// The text gives the equilibrium's numbers as the JSON does, and the cable table at
/// the orientation reached.
#[test]
fn underactuated_pose_text_has_the_equilibrium() {
    let scampi = config("scampi.toml");
    let json = pose_json_of(&scampi, "-0.5,-4.5,2", &[]);
    let e = &json["equilibrium"];
    let out = cdpr(["pose", scampi.to_str().unwrap(), "--at", "-0.5,-4.5,2"]);
    out.code(0);
    let rpy = numbers(&e["rpy_rad"]);
    let t = numbers(&e["tensions"]);
    out.stdout_has(&[
        "pose (-0.5, -4.5, 2): equilibrium found, feasible",
        "under-actuated, 4 cables: commanded x, y, z, yaw; free roll, pitch",
        &format!("orientation reached: roll {:.6} rad", rpy[0]),
        &format!("pitch {:.6} rad", rpy[1]),
        &format!("tensions [N]: C1={:.3}  C2={:.3}", t[0], t[1]),
        "stable: smallest reduced stiffness eigenvalue",
        &format!(
            "cables at the equilibrium (roll {:.6}, pitch {:.6}",
            rpy[0], rpy[1]
        ),
    ]);
    let c1 = &json["cables"][0];
    let row = out
        .stdout
        .lines()
        .find(|l| l.starts_with("C1 "))
        .unwrap_or_else(|| panic!("no C1 row:\n{}", out.stdout));
    assert!(
        row.contains(&format!("{:.6}", c1["length"].as_f64().unwrap())),
        "{row}"
    );
}

/// docs/scampi.md shows `pose` at a corner of SCAMPI's grid: its lines are the output's
/// first lines, byte for byte (up to the `...` where the example stops).
#[test]
fn the_scampi_page_shows_the_pose_output() {
    let page = std::fs::read_to_string(super::common::root().join("docs/scampi.md")).unwrap();
    let command = "    $ cdpr-wfw pose configs/scampi.toml --at -0.5,-4.5,2";
    let start = page
        .lines()
        .position(|l| l == command)
        .expect("docs/scampi.md shows the pose command");
    let shown: Vec<&str> = page
        .lines()
        .skip(start + 1)
        .take_while(|l| *l != "    ...")
        .map(|l| l.strip_prefix("    ").unwrap_or(l))
        .collect();
    assert!(shown.len() > 10, "{shown:?}");
    let out = cdpr([
        "pose",
        config("scampi.toml").to_str().unwrap(),
        "--at",
        "-0.5,-4.5,2",
    ]);
    out.code(0);
    let printed: Vec<&str> = out.stdout.lines().take(shown.len()).collect();
    assert_eq!(printed, shown);
}
