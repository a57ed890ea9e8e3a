//! `[orientation_set]`: a position analysed over several platform orientations, on the
//! paper's robot (its grid of 343 points).

use super::common::{analyze, analyze_ok, cdpr, config, tempdir, VoxelMap};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Five degrees (rad), as the config gives it.
const FIVE_DEG: f64 = 0.0872664626;

/// The paper's config without its fixed orientation, with `table` appended, in `dir`.
fn paper_with(dir: &Path, table: &str) -> PathBuf {
    let text = std::fs::read_to_string(config("paper.toml")).unwrap();
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with("orientation = "))
        .collect();
    assert_eq!(kept.len() + 1, text.lines().count(), "one orientation line");
    let path = dir.join("robot.toml");
    std::fs::write(&path, format!("{}\n{table}\n", kept.join("\n"))).unwrap();
    path
}

/// The set of one axis at -5, 0 and +5 degrees.
fn set_of(axis: &str, require: &str) -> String {
    format!(
        "[orientation_set]\n{axis} = [{m}, 0.0, {FIVE_DEG}]\nrequire = \"{require}\"\n",
        m = -FIVE_DEG
    )
}

fn run(table: &str) -> VoxelMap {
    let dir = tempdir();
    let (_, csv) = analyze_ok(&paper_with(dir.path(), table), &[]);
    VoxelMap::parse(&csv)
}

/// The paper's robot at one fixed orientation (`--set platform.orientation`).
fn fixed(rpy: [f64; 3]) -> VoxelMap {
    let set = format!("platform.orientation=[{},{},{}]", rpy[0], rpy[1], rpy[2]);
    let (_, csv) = analyze_ok(&config("paper.toml"), &["--set", &set]);
    VoxelMap::parse(&csv)
}

fn rpy(axis: &str, angle: f64) -> [f64; 3] {
    let mut a = [0.0; 3];
    a[["roll", "pitch", "yaw"]
        .iter()
        .position(|&n| n == axis)
        .unwrap()] = angle;
    a
}

/// The paper's cables are nearly parallel in plan, so the platform resists a yaw
/// hardly at all: a yaw set of +-5 degrees is infeasible everywhere, by `tension_min`
/// (no tensions balance it), while roll and pitch sets of the same size keep most of
/// the workspace.
#[test]
fn the_paper_robot_is_singular_in_yaw_but_not_in_roll_or_pitch() {
    let yaw = run(&set_of("yaw", "all"));
    assert_eq!(yaw.rows.len(), 343);
    assert_eq!(yaw.feasible_count(), 0, "a yaw of 5 degrees anywhere");
    for r in 0..yaw.rows.len() {
        assert_eq!(yaw.get(r, "cause"), "tension_min", "row {r}");
        assert_eq!(yaw.num(r, "failed_roll"), 0.0);
        assert_eq!(yaw.num(r, "failed_pitch"), 0.0);
        assert_ne!(
            yaw.num(r, "failed_yaw"),
            0.0,
            "row {r}: yaw 0 is the paper's own orientation"
        );
    }
    for axis in ["roll", "pitch"] {
        let map = run(&set_of(axis, "all"));
        assert!(
            map.feasible_count() > 300,
            "{axis}: {} feasible",
            map.feasible_count()
        );
    }
}

/// `all` is the intersection and `any` the union of the runs at each fixed
/// orientation, point by point; `orientations_feasible` counts those runs' feasible
/// points (under `all`, up to the first failure, which is the first fixed run that
/// failed).
#[test]
fn all_is_the_intersection_and_any_the_union_of_fixed_orientation_runs() {
    for axis in ["roll", "pitch"] {
        let angles = [-FIVE_DEG, 0.0, FIVE_DEG];
        let singles: Vec<VoxelMap> = angles.iter().map(|&a| fixed(rpy(axis, a))).collect();
        let all = run(&set_of(axis, "all"));
        let any = run(&set_of(axis, "any"));
        assert!(all.header.contains(&"failed_roll".to_string()));
        assert!(!any.header.contains(&"failed_roll".to_string()));
        let (mut some_mixed, mut some_failing) = (false, false);
        for r in 0..all.rows.len() {
            let each: Vec<bool> = singles.iter().map(|m| m.feasible(r)).collect();
            let count = each.iter().filter(|&&f| f).count();
            assert_eq!(all.feasible(r), count == 3, "{axis}, row {r}: {each:?}");
            assert_eq!(any.feasible(r), count > 0, "{axis}, row {r}: {each:?}");
            assert_eq!(any.num(r, "orientations_feasible"), count as f64);
            let first_fail = each.iter().position(|f| !f);
            assert_eq!(
                all.num(r, "orientations_feasible"),
                first_fail.unwrap_or(3) as f64,
                "{axis}, row {r}"
            );
            match first_fail {
                Some(k) => {
                    some_failing = true;
                    assert_eq!(all.num(r, &format!("failed_{axis}")), angles[k]);
                    assert_eq!(all.get(r, "cause"), singles[k].get(r, "cause"));
                }
                None => {
                    assert_eq!(all.get(r, "failed_roll"), "");
                    // The worst orientation's largest tension.
                    let worst = singles
                        .iter()
                        .map(|m| m.num(r, "max_tension"))
                        .fold(f64::NEG_INFINITY, f64::max);
                    assert_eq!(all.num(r, "max_tension"), worst, "{axis}, row {r}");
                }
            }
            some_mixed |= count == 1 || count == 2;
        }
        assert!(
            some_mixed && some_failing,
            "{axis}: the sets must differ somewhere"
        );
    }
}

#[test]
fn an_orientation_set_beside_a_fixed_orientation_is_an_error() {
    let dir = tempdir();
    let path = dir.path().join("both.toml");
    let text = std::fs::read_to_string(config("paper.toml")).unwrap();
    std::fs::write(&path, format!("{text}\n{}", set_of("roll", "all"))).unwrap();
    let (out, csv) = analyze(&path, &[]);
    out.code(2)
        .no_panic()
        .stderr_has(&["orientation_set", "platform.orientation", "not both"]);
    assert!(csv.is_none());
}

#[test]
fn a_bad_orientation_set_names_its_key() {
    let dir = tempdir();
    for (table, needles) in [
        (
            "[orientation_set]\nroll = [0.0]\nrequire = \"most\"\n",
            &["orientation_set.require", "\"all\" or \"any\"", "most"][..],
        ),
        (
            "[orientation_set]\npitch = []\n",
            &["orientation_set.pitch", "at least one angle"][..],
        ),
        (
            "[orientation_set]\nroll = [0.0, nan]\n",
            &["orientation_set.roll", "finite"][..],
        ),
        (
            "[orientation_set]\nroll = [0.0]\ntilt = [0.1]\n",
            &["tilt"][..],
        ),
    ] {
        let (out, csv) = analyze(&paper_with(dir.path(), table), &[]);
        out.code(2).no_panic().stderr_has(needles);
        assert!(csv.is_none(), "{table}");
    }
}

/// The 4-cable crane is a point mass: as 6D its moment rows are zero, which the exact
/// method cannot certify, so every point falls back to clarabel; as 3T the exact
/// method answers alone, with the same verdicts and tensions.
#[test]
fn a_point_mass_crane_as_3t_matches_6d_without_a_fallback() {
    let crane = super::common::fixture("crane-point-mass.toml");
    let (six_out, six) = analyze_ok(&crane, &[]);
    let (three_out, three) = analyze_ok(&crane, &["--set", "platform.motion=\"3T\""]);
    six_out.stderr_has(&["settled by clarabel"]);
    assert!(
        !three_out.stderr.contains("settled by"),
        "{}",
        three_out.stderr
    );
    let (six, three) = (VoxelMap::parse(&six), VoxelMap::parse(&three));
    assert_eq!(six.header, three.header);
    assert_eq!(six.rows.len(), 352);
    for r in 0..six.rows.len() {
        assert_eq!(six.get(r, "status"), three.get(r, "status"), "row {r}");
        for i in 1..=4 {
            let (a, b) = (six.num(r, &format!("t{i}")), three.num(r, &format!("t{i}")));
            assert!(
                (a - b).abs() <= 1e-6 * a.abs().max(1.0),
                "row {r}, t{i}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn a_planar_robot_with_too_few_cables_is_told_how_many_it_needs() {
    let dir = tempdir();
    let path = dir.path().join("planar.toml");
    std::fs::write(
        &path,
        "[platform]\nmass = 1.0\ninertia = [0.01, 0.01, 0.01]\nmotion = \"1R2T\"\n\
         [cable]\ndiameter = 0.004\ntension_min = 0.0\ntension_max = 100.0\n\
         [[cables]]\nname = \"L\"\npulley = [-1.0, 0.0, 1.0]\nanchor = [-0.1, 0.0, 0.0]\n\
         [[cables]]\nname = \"R\"\npulley = [1.0, 0.0, 1.0]\nanchor = [0.1, 0.0, 0.0]\n\
         [grid]\nx = [-0.2, 0.2]\ny = [0.0, 0.0]\nz = [0.0, 0.4]\nstep = 0.2\n",
    )
    .unwrap();
    let (out, _) = analyze_ok(&path, &[]);
    out.stderr_has(&["2 cables for motion \"1R2T\"", "at least 4 cables"]);
}

/// The paper's robot, rigid cable, at `position` turned to `rpy`: is it feasible?
fn feasible_at(position: [f64; 3], rpy: [f64; 3]) -> bool {
    let orientation = format!("platform.orientation=[{},{},{}]", rpy[0], rpy[1], rpy[2]);
    let (_, csv) = analyze_ok(
        &config("paper.toml"),
        &["--set", "cable.model=\"rigid\"", "--set", &orientation],
    );
    let map = VoxelMap::parse(&csv);
    map.feasible(map.find(position).expect("a grid position"))
}

/// The largest tilt found by bisection brackets the true limit: the fixed-orientation
/// analysis is feasible both ways 2e-4 rad inside it and infeasible one way 2e-4 rad
/// outside it.
#[test]
fn the_largest_tilt_is_where_fixed_orientations_stop_being_feasible() {
    for (k, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
        let (_, csv) = analyze_ok(
            &config("paper.toml"),
            &["--set", "cable.model=\"rigid\"", "--largest-tilt", axis],
        );
        let map = VoxelMap::parse(&csv);
        for position in [[0.0, 0.0, 0.4], [0.1, -0.2, 0.2]] {
            let r = map.find(position).unwrap();
            let theta = map.num(r, "largest_tilt");
            assert!(
                theta > 0.01 && theta < 1.5,
                "{axis} at {position:?}: {theta}"
            );
            let turned = |a: f64| {
                let mut rpy = [0.0; 3];
                rpy[k] = a;
                rpy
            };
            let inside = theta - 2e-4;
            assert!(feasible_at(position, turned(inside)), "{axis} {inside}");
            assert!(feasible_at(position, turned(-inside)), "{axis} -{inside}");
            let outside = theta + 2e-4;
            assert!(
                !(feasible_at(position, turned(outside))
                    && feasible_at(position, turned(-outside))),
                "{axis} at {position:?}: feasible beyond {theta}"
            );
        }
    }
}

/// The tilt search turns the platform; the next position must be analysed at the
/// config's orientation again, with the verdicts and tensions of a run without it.
#[test]
fn the_largest_tilt_leaves_every_other_column_alone() {
    let (_, plain) = analyze_ok(&config("paper.toml"), &["--set", "cable.model=\"rigid\""]);
    for axis in ["roll", "cone"] {
        let (_, tilt) = analyze_ok(
            &config("paper.toml"),
            &["--set", "cable.model=\"rigid\"", "--largest-tilt", axis],
        );
        let (mut lines, mut with) = (plain.lines(), tilt.lines());
        let header = with.next().unwrap();
        assert_eq!(header, format!("{},largest_tilt", lines.next().unwrap()));
        for (a, b) in lines.zip(with) {
            let (kept, theta) = b.rsplit_once(',').unwrap();
            assert_eq!(kept, a);
            assert_eq!(theta.is_empty(), a.contains(",false,"), "{b}");
        }
    }
    let dir = tempdir();
    let (out, _) = analyze(
        &paper_with(dir.path(), &set_of("roll", "all")),
        &["--largest-tilt", "roll"],
    );
    out.code(2)
        .no_panic()
        .stderr_has(&["orientation_set", "largest tilt"]);
}

/// `pose CONFIG --at AT --json`, which must succeed, parsed.
fn pose_json(config: &Path, at: &str) -> Value {
    let out = cdpr(["pose", config.to_str().unwrap(), "--at", at, "--json"]);
    out.code(0);
    serde_json::from_str(&out.stdout)
        .unwrap_or_else(|e| panic!("pose --json is not JSON ({e}):\n{}", out.stdout))
}

/// `pose` over an orientation set gives, at a grid point, analyze's verdict and
/// `orientations_feasible` there, under `all` and `any`; each orientation's own verdict
/// is that of the run at that fixed orientation (also past the first failure, where
/// analyze stops); the first failing orientation, its cause, and the largest tension
/// (the worst orientation's under `all`, the least loaded feasible one's under `any`)
/// are the CSV's.
#[test]
fn pose_over_an_orientation_set_agrees_with_analyze_at_its_points() {
    let dir = tempdir();
    for axis in ["roll", "pitch"] {
        let angles = [-FIVE_DEG, 0.0, FIVE_DEG];
        let singles: Vec<VoxelMap> = angles.iter().map(|&a| fixed(rpy(axis, a))).collect();
        for require in ["all", "any"] {
            let path = paper_with(dir.path(), &set_of(axis, require));
            let (_, csv) = analyze_ok(&path, &[]);
            let map = VoxelMap::parse(&csv);
            // The first row of every orientations_feasible count, and the grid's centre.
            let mut rows = vec![map.find([0.0, 0.0, 0.4]).unwrap()];
            for n in 0..=3 {
                let count = |r: usize| map.num(r, "orientations_feasible") == n as f64;
                rows.extend((0..map.rows.len()).find(|&r| count(r)));
            }
            let counts: Vec<f64> = rows
                .iter()
                .map(|&r| map.num(r, "orientations_feasible"))
                .collect();
            assert!(
                counts.iter().any(|&c| c > 0.0 && c < 3.0),
                "{axis}, {require}: some point must be mixed: {counts:?}"
            );
            for r in rows {
                let at = format!(
                    "{},{},{}",
                    map.get(r, "x"),
                    map.get(r, "y"),
                    map.get(r, "z")
                );
                let what = format!("{axis}, {require}, at {at}");
                let json = pose_json(&path, &at);
                let set = &json["orientation_set"];
                assert_eq!(set["require"], require, "{what}");
                assert_eq!(json["feasible"], map.feasible(r), "{what}");
                assert_eq!(set["feasible"], map.feasible(r), "{what}");
                assert_eq!(
                    set["orientations_feasible"].as_f64(),
                    Some(map.num(r, "orientations_feasible")),
                    "{what}"
                );
                let each = set["orientations"].as_array().unwrap();
                assert_eq!(each.len(), 3, "{what}");
                for (k, o) in each.iter().enumerate() {
                    assert_eq!(
                        o["rpy_rad"][["roll", "pitch", "yaw"]
                            .iter()
                            .position(|&n| n == axis)
                            .unwrap()],
                        angles[k],
                        "{what}"
                    );
                    assert_eq!(o["status"], singles[k].get(r, "status"), "{what}, #{k}");
                    if o["status"] == "feasible" {
                        assert_eq!(
                            o["max_tension"].as_f64(),
                            Some(singles[k].num(r, "max_tension")),
                            "{what}, #{k}"
                        );
                    }
                }
                let feasible: Vec<f64> = each
                    .iter()
                    .filter(|o| o["status"] == "feasible")
                    .map(|o| o["max_tension"].as_f64().unwrap())
                    .collect();
                assert_eq!(set["feasible_count"].as_u64(), Some(feasible.len() as u64));
                let first = each.iter().position(|o| o["status"] != "feasible");
                assert_eq!(
                    set["first_failing"].as_u64(),
                    first.map(|k| k as u64),
                    "{what}"
                );
                match (require, first) {
                    ("all", Some(k)) => {
                        for (a, column) in ["failed_roll", "failed_pitch", "failed_yaw"]
                            .iter()
                            .enumerate()
                        {
                            assert_eq!(
                                each[k]["rpy_rad"][a].as_f64(),
                                Some(map.num(r, column)),
                                "{what}"
                            );
                        }
                        assert_eq!(
                            each[k]["cause"].as_str().unwrap_or(""),
                            map.get(r, "cause"),
                            "{what}"
                        );
                    }
                    ("all", None) => {
                        let worst = feasible.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                        assert_eq!(worst, map.num(r, "max_tension"), "{what}");
                    }
                    (_, _) if !feasible.is_empty() => {
                        let least = feasible.iter().copied().fold(f64::INFINITY, f64::min);
                        assert_eq!(least, map.num(r, "max_tension"), "{what}");
                    }
                    _ => {}
                }
            }
        }
    }
}

/// The paper's robot is singular in yaw: at the grid's centre a +-5 degree yaw set is
/// infeasible under `all` (at -5 and +5 degrees, by `tension_min`, feasible only at the
/// paper's own orientation), while a roll set of the same size is feasible there.
#[test]
fn pose_at_the_centre_fails_a_yaw_set_and_passes_a_roll_set() {
    let dir = tempdir();
    let yaw = pose_json(&paper_with(dir.path(), &set_of("yaw", "all")), "0,0,0.4");
    let set = &yaw["orientation_set"];
    assert_eq!(yaw["feasible"], false, "{set}");
    assert_eq!(set["orientations_feasible"], 0, "{set}");
    assert_eq!(set["first_failing"], 0, "{set}");
    let status: Vec<&str> = set["orientations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["status"].as_str().unwrap())
        .collect();
    assert_eq!(status, ["infeasible", "feasible", "infeasible"], "{set}");
    for k in [0, 2] {
        assert_eq!(set["orientations"][k]["cause"], "tension_min", "{set}");
    }
    let roll = pose_json(&paper_with(dir.path(), &set_of("roll", "all")), "0,0,0.4");
    assert_eq!(roll["feasible"], true, "{}", roll["orientation_set"]);
    assert_eq!(roll["orientation_set"]["orientations_feasible"], 3);
    // The text says the same.
    let out = cdpr([
        "pose",
        paper_with(dir.path(), &set_of("yaw", "all"))
            .to_str()
            .unwrap(),
        "--at",
        "0,0,0.4",
    ]);
    out.code(0).stdout_has(&[
        "pose (0, 0, 0.4): not wrench-feasible over the orientation set (1 of 3 orientations feasible, require = all)",
        "-5.0000  infeasible (tension_min)",
        "orientations_feasible (as in the voxel map): 0 (require = all stops at orientation #0)",
        "cables and load cases at roll = pitch = yaw = 0",
    ]);
}

/// A position invalid at the set's zero orientation is an error naming `--at`.
#[test]
fn pose_over_an_orientation_set_at_an_invalid_position_names_at() {
    let dir = tempdir();
    // P1's anchor on P1's pulley (see the pose tests).
    let out = cdpr([
        "pose",
        paper_with(dir.path(), &set_of("roll", "all"))
            .to_str()
            .unwrap(),
        "--at",
        "-0.325,0.41,1.014",
    ]);
    out.code(2)
        .no_panic()
        .stderr_has(&["--at", "invalid pose", "P1"]);
    assert_eq!(out.stdout, "");
}
