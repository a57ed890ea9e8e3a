//! Interference on the command line: `[interference]`, `[platform.shape]` and
//! `[[obstacles]]` in a config, the `interference` status and its causes,
//! `--columns interference`, `pose`'s pair distances, bad shapes, and the voxel map
//! read back by `compare` and `plot`.

use super::common::{analyze_ok, cdpr, config, paper_run, tempdir, VoxelMap};
use cdpr_wfw::kinematics::cable_geometry;
use cdpr_wfw::Config;
use nalgebra::Vector3;
use serde_json::Value;
use std::path::PathBuf;

/// A box obstacle on the straight line from cable P6's anchor, at the platform
/// position (0, 0, 0.4), to its pulley: the midpoint of (0.13, 0.13, 0.53) and
/// (0.540, 0.455, 0.071) is (0.335, 0.2925, 0.3005).
const SHELF: &str = "
[[obstacles]]
name = \"shelf\"
centre = [0.335, 0.2925, 0.3005]
size = [0.08, 0.08, 0.08]
";

/// `configs/paper.toml` with `extra` appended, written into `dir`.
fn paper_with(dir: &tempfile::TempDir, extra: &str) -> PathBuf {
    let mut src = std::fs::read_to_string(config("paper.toml")).unwrap();
    src.push_str(extra);
    let path = dir.path().join("paper.toml");
    std::fs::write(&path, src).unwrap();
    path
}

/// How deep `p` lies inside the axis-aligned box of `centre` and `size` (negative
/// outside): an independent test of the point against the obstacle.
fn depth_in_box(p: &Vector3<f64>, centre: [f64; 3], size: [f64; 3]) -> f64 {
    (0..3)
        .map(|k| size[k] / 2.0 - (p[k] - centre[k]).abs())
        .fold(f64::INFINITY, f64::min)
}

/// The deepest any cable's free segment goes into the box at the platform position
/// `g`, by sampling every segment at 1 mm or finer.
fn deepest_cable_in_box(config: &Config, g: [f64; 3], centre: [f64; 3], size: [f64; 3]) -> f64 {
    let mut deepest = f64::NEG_INFINITY;
    for r in &config.routes {
        let anchor = Vector3::from(g) + config.orientation * r.anchor;
        let geo = cable_geometry(&r.pulley, &anchor).unwrap();
        let steps = 2000;
        for k in 0..=steps {
            let p = geo.tangent_point + (k as f64 / steps as f64) * (anchor - geo.tangent_point);
            deepest = deepest.max(depth_in_box(&p, centre, size));
        }
    }
    deepest
}

#[test]
fn an_obstacle_removes_exactly_the_points_whose_cables_cross_it() {
    let dir = tempdir();
    let path = paper_with(&dir, SHELF);
    let (out, csv) = analyze_ok(&path, &["--columns", "interference"]);
    let map = VoxelMap::parse(&csv);
    let plain = &paper_run().map;
    assert_eq!(map.rows.len(), plain.rows.len());
    let cfg = Config::load(&path, &[]).unwrap();
    let (centre, size) = ([0.335, 0.2925, 0.3005], [0.08; 3]);
    let mut removed = 0;
    for r in 0..map.rows.len() {
        let g = [map.num(r, "x"), map.num(r, "y"), map.num(r, "z")];
        let status = map.get(r, "status");
        if status == "interference" {
            removed += 1;
            assert_eq!(map.get(r, "cause"), "obstacle", "row {r}");
            assert!(
                map.get(r, "detail")
                    .ends_with("passes through obstacle shelf"),
                "row {r}: {}",
                map.get(r, "detail")
            );
            assert_eq!(map.get(r, "feasible"), "false");
        } else {
            // Every other point is what it was without the obstacle.
            assert_eq!(status, plain.get(r, "status"), "row {r} at {g:?}");
            assert_eq!(map.get(r, "max_tension"), plain.get(r, "max_tension"));
        }
        // By independent geometry: a cable through the box iff the point is removed
        // (where sampling can tell).
        let deepest = deepest_cable_in_box(&cfg, g, centre, size);
        if deepest.abs() > 1e-3 {
            assert_eq!(
                status == "interference",
                deepest > 0.0,
                "row {r} at {g:?}: {deepest}"
            );
        }
        // The cables' distance is measured at every valid pose.
        assert!(map.num(r, "min_cable_distance") > 0.0, "row {r}");
    }
    assert!(removed > 0 && removed < map.rows.len(), "{removed} removed");
    out.stderr_has(&[&format!("{removed} interference ({removed} obstacle)")]);
    // By hand: at (0, 0, 0.4) the box sits on P6's line; at (-0.3, -0.3, 0.1) P6 runs
    // at z < 0.24 where it passes x = 0.3, below the box, and no other cable comes near.
    let centre_row = map.find([0.0, 0.0, 0.4]).unwrap();
    assert_eq!(map.get(centre_row, "status"), "interference");
    assert_eq!(
        map.get(centre_row, "detail"),
        "cable P6 passes through obstacle shelf"
    );
    let far = map.find([-0.3, -0.3, 0.1]).unwrap();
    assert_ne!(map.get(far, "status"), "interference");
}

#[test]
fn the_platform_overlapping_an_obstacle_is_interference() {
    // A pillar through the grid's column x = 0.3, y = 0.3: the 0.26 m platform there
    // overlaps it whatever the cables do.
    let dir = tempdir();
    let path = paper_with(
        &dir,
        "[platform.shape]\nbox = [0.26, 0.26, 0.26]\n[[obstacles]]\nname = \"pillar\"\nvertices = [[0.29, 0.29, 0.0], [0.31, 0.29, 0.0], [0.29, 0.31, 0.0], [0.31, 0.31, 0.0], [0.29, 0.29, 1.0], [0.31, 0.29, 1.0], [0.29, 0.31, 1.0], [0.31, 0.31, 1.0]]\n",
    );
    let (_, csv) = analyze_ok(&path, &[]);
    let map = VoxelMap::parse(&csv);
    for z in [0.1, 0.3, 0.5, 0.7] {
        let r = map.find([0.3, 0.3, z]).unwrap();
        assert_eq!(map.get(r, "status"), "interference", "z = {z}");
        assert_eq!(map.get(r, "cause"), "obstacle");
    }
    let r = map.find([0.3, 0.3, 0.5]).unwrap();
    // A cable may cross the pillar before the platform is checked against it.
    assert!(
        map.get(r, "detail") == "the platform overlaps obstacle pillar"
            || map
                .get(r, "detail")
                .ends_with("passes through obstacle pillar"),
        "{}",
        map.get(r, "detail")
    );
    // 0.44 m from the pillar's axis the platform (half-diagonal 0.18 m) cannot touch it.
    let r = map.find([-0.1, -0.1, 0.5]).unwrap();
    assert_ne!(
        map.get(r, "detail"),
        "the platform overlaps obstacle pillar"
    );
    assert!(!csv.lines().next().unwrap().contains("min_cable_distance"));
}

fn pose_json(path: &std::path::Path, at: &str) -> Value {
    let out = cdpr(["pose", path.to_str().unwrap(), "--at", at, "--json"]);
    out.code(0);
    serde_json::from_str(&out.stdout).unwrap()
}

#[test]
fn a_cable_forced_through_the_box_platform() {
    // At (-0.45, 0.5, 0.4) cable P1's anchor, the platform's bottom corner
    // (-0.13, 0.13, -0.13), sees its pulley at (-0.455, 0.540, 0.884) towards +x, -y
    // and +z: into the cube, so the cable runs through it.
    let dir = tempdir();
    let path = paper_with(&dir, "[platform.shape]\nbox = [0.26, 0.26, 0.26]\n");
    let json = pose_json(&path, "-0.45,0.5,0.4");
    assert_eq!(json["interference"]["cause"], "cable_platform", "{json}");
    assert_eq!(
        json["interference"]["detail"],
        "cable P1 passes through the platform"
    );
    // At the centre every cable leaves its corner outwards.
    let json = pose_json(&path, "0,0,0.4");
    assert_eq!(json["interference"]["cause"], Value::Null, "{json}");
    // And the grid marks the corner point.
    let (_, csv) = analyze_ok(
        &path,
        &[
            "--set",
            "grid.x=[-0.45,-0.45]",
            "--set",
            "grid.y=[0.5,0.5]",
            "--set",
            "grid.z=[0.4,0.4]",
        ],
    );
    let map = VoxelMap::parse(&csv);
    assert_eq!(map.get(0, "status"), "interference");
    assert_eq!(map.get(0, "cause"), "cable_platform");
}

#[test]
fn cable_pairs_closer_than_the_limit_interfere() {
    // The paper grid's closest pairs are 12 to 26 mm apart: a limit of 22 mm splits it.
    let dir = tempdir();
    let path = paper_with(
        &dir,
        "[interference]\ncable_cable = true\nclearance = 0.016\n",
    );
    let (out, csv) = analyze_ok(&path, &["--columns", "interference"]);
    let map = VoxelMap::parse(&csv);
    let limit = 0.006 + 0.016;
    let mut hits = 0;
    for r in 0..map.rows.len() {
        let d = map.num(r, "min_cable_distance");
        if map.get(r, "status") == "interference" {
            hits += 1;
            assert_eq!(map.get(r, "cause"), "cable_cable");
            assert!(d < limit, "row {r}: {d}");
            let detail = map.get(r, "detail");
            assert!(
                detail.starts_with("cables P") && detail.contains(" apart"),
                "{detail}"
            );
        } else {
            assert!(
                d >= limit,
                "row {r}: {d} below the limit but {}",
                map.get(r, "status")
            );
        }
    }
    assert!(
        hits > 0 && hits < map.rows.len(),
        "{hits} of {}",
        map.rows.len()
    );
    out.stderr_has(&[&format!("{hits} interference ({hits} cable_cable)")]);
    // The column is the smallest of the 28 pair distances `pose` prints.
    let r = map.find([0.1, -0.2, 0.3]).unwrap();
    let json = pose_json(&path, "0.1,-0.2,0.3");
    let pairs = json["interference"]["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 28);
    let smallest = pairs
        .iter()
        .map(|p| p["distance"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(smallest, map.num(r, "min_cable_distance"));
}

#[test]
fn pose_prints_every_pair() {
    let out = cdpr([
        "pose",
        config("paper.toml").to_str().unwrap(),
        "--at",
        "0,0,0.4",
    ]);
    out.code(0);
    out.stdout_has(&[
        "cable pairs: closest distance of the free segments [m] (limit 0.006 m, not checked)",
    ]);
    let pairs = out
        .stdout
        .lines()
        .filter(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            w.len() >= 3 && w[0].starts_with('P') && w[1].starts_with('P')
        })
        .count();
    assert_eq!(pairs, 28, "{}", out.stdout);
}

#[test]
fn default_output_has_no_interference_column() {
    let header = paper_run().csv.lines().next().unwrap();
    assert!(!header.contains("min_cable_distance"), "{header}");
    assert!(!paper_run().csv.contains("interference"));
}

#[test]
fn bad_shapes_are_config_errors() {
    let cases = [
        ("[[obstacles]]\ncentre = [0.0, 0.0, 0.3]\n", "obstacles[0].size", "needs both `centre` and `size`"),
        (
            "[[obstacles]]\nvertices = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]]\n",
            "obstacles[0].vertices",
            "lie in one plane",
        ),
        ("[[obstacles]]\ncentre = [0.0, 0.0, 0.3]\nsize = [0.1, 0.0, 0.1]\n", "obstacles[0].size", "must be > 0"),
        ("[platform.shape]\nbox = [0.3, 0.3, 0.3]\n", "cables[0].anchor", "inside [platform.shape]"),
        ("[platform.shape]\n", "platform.shape", "give `box = [lx, ly, lz]`"),
        ("[interference]\nclearance = -0.001\n", "interference.clearance", "must be >= 0"),
    ];
    for (extra, key, message) in cases {
        let dir = tempdir();
        let path = paper_with(&dir, extra);
        let out = cdpr([
            "analyze",
            path.to_str().unwrap(),
            "-o",
            dir.path().join("o.csv").to_str().unwrap(),
        ]);
        out.code(2).stderr_has(&[key, message]);
    }
}

#[test]
fn compare_and_plot_read_the_interference_status() {
    let dir = tempdir();
    let path = paper_with(&dir, SHELF);
    let csv = dir.path().join("shelf.csv");
    cdpr([
        "analyze",
        path.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
        "--columns",
        "interference",
    ])
    .code(0);
    let plain = dir.path().join("plain.csv");
    std::fs::write(&plain, &paper_run().csv).unwrap();
    // Itself: no difference; against the map without the obstacle: the removed
    // points are flips out of the workspace or status changes, and compare fails.
    cdpr(["compare", csv.to_str().unwrap(), csv.to_str().unwrap()]).code(0);
    let out = cdpr(["compare", plain.to_str().unwrap(), csv.to_str().unwrap()]);
    out.code(1);
    let png = dir.path().join("slice.png");
    let out = cdpr([
        "plot",
        csv.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--slice",
        "z=0.3",
    ]);
    out.code(0);
    assert!(std::fs::metadata(&png).unwrap().len() > 0);
}

/// With an orientation set every orientation is checked for interference: a point whose
/// cable crosses the obstacle at the level orientation is never feasible under
/// `require = "all"` over a set holding that orientation (here second, after a slight
/// roll), and the set's first failing orientation is the level one wherever the roll
/// alone is feasible.
#[test]
fn every_orientation_of_a_set_is_checked_for_interference() {
    let dir = tempdir();
    let level = paper_with(&dir, SHELF);
    let (_, csv) = analyze_ok(&level, &[]);
    let plain = VoxelMap::parse(&csv);
    let src: String = std::fs::read_to_string(&level)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("orientation = "))
        .map(|l| format!("{l}\n"))
        .collect();
    let with_set = dir.path().join("set.toml");
    std::fs::write(
        &with_set,
        format!("{src}\n[orientation_set]\nroll = [0.02, 0.0]\nrequire = \"all\"\n"),
    )
    .unwrap();
    let (_, csv) = analyze_ok(&with_set, &[]);
    let set = VoxelMap::parse(&csv);
    assert_eq!(set.rows.len(), plain.rows.len());
    let mut level_failures = 0;
    let mut interfering = 0;
    for r in 0..plain.rows.len() {
        if plain.get(r, "status") != "interference" {
            continue;
        }
        interfering += 1;
        assert_ne!(set.get(r, "status"), "feasible", "row {r}");
        if set.get(r, "orientations_feasible") == "1" {
            assert_eq!(set.num(r, "failed_roll"), 0.0, "row {r}");
            level_failures += 1;
        }
    }
    assert!(interfering > 0);
    assert!(
        level_failures > 0,
        "some point must fail only at the level orientation"
    );
}
