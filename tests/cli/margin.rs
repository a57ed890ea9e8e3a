//! The capacity margin (`--columns margin`), polytopic wrench sets, wrench closure and
//! the workspace volume: the margin's sign against the certified QP verdict on random
//! poses and on every reference grid, and the columns and keys from the command line.

use super::common::{analyze, analyze_ok, cdpr_in, config, fixture, root, tempdir, VoxelMap};
use cdpr_wfw::distribution::{Outcome, TensionDistributor};
use cdpr_wfw::kinematics::{structure_matrix, Pose};
use cdpr_wfw::margin::MarginEvaluator;
use cdpr_wfw::wrench::{required_wrench, LoadCase};
use cdpr_wfw::Config;
use nalgebra::{DMatrix, Vector3};

/// SplitMix64, as in examples/agreement.rs.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// The sign of the margin against the QP's verdict.
#[derive(Default, Debug)]
struct Tally {
    feasible: u32,
    infeasible: u32,
    boundary: u32,
    disagreements: Vec<String>,
}

/// examples/agreement.rs's sampling: random positions in the grid box, an acceleration
/// of random direction with a log-uniform magnitude from 0.1 m/s^2 to 2 t_max / m and
/// an angular acceleration of up to that magnitude per metre; each case's QP verdict
/// against the sign of its margin.
fn agreement(config: &Config, n: u32, seed: u64) -> Tally {
    let grid = config.grid.clone().unwrap();
    let hi: Vec<f64> = (0..3)
        .map(|a| grid.coordinate(a, grid.counts[a] - 1))
        .collect();
    let a_max = 2.0 * config.limits.max / config.platform.mass;
    let cables = config.cable_count();
    let mut rng = Rng(seed);
    let mut qp = TensionDistributor::new(cables, config.limits, config.solver.clone());
    let mut margin = MarginEvaluator::default();
    let mut t = vec![0.0; cables];
    let mut w_mat = DMatrix::zeros(6, cables);
    let mut geometry = Vec::new();
    let mut tally = Tally::default();
    for _ in 0..n {
        let position = Vector3::new(
            rng.range(grid.lo[0], hi[0]),
            rng.range(grid.lo[1], hi[1]),
            rng.range(grid.lo[2], hi[2]),
        );
        let pose = Pose {
            position,
            rotation: config.orientation,
        };
        if structure_matrix(&config.routes, &pose, &mut w_mat, &mut geometry).is_err() {
            continue;
        }
        let magnitude = 0.1 * (a_max / 0.1).powf(rng.next());
        let direction = loop {
            let v = Vector3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            if v.norm() > 0.1 && v.norm() <= 1.0 {
                break v.normalize();
            }
        };
        let mut case = LoadCase::acceleration("random", magnitude * direction);
        let spin = magnitude * rng.next();
        case.angular_acceleration = Vector3::new(
            rng.range(-spin, spin),
            rng.range(-spin, spin),
            rng.range(-spin, spin),
        );
        let w = required_wrench(
            &config.platform,
            &config.orientation,
            &config.gravity,
            &case,
        );
        let m = margin
            .margin(&w_mat, &config.limits, config.metrics.moment_scale, &[w])
            .expect("a full-rank structure matrix")
            .value;
        let verdict = qp.solve(&w_mat, &w, &mut t).outcome;
        match (&verdict, m) {
            (_, 0.0) => tally.boundary += 1,
            (Outcome::Feasible, m) if m > 0.0 => tally.feasible += 1,
            (Outcome::Infeasible, m) if m < 0.0 => tally.infeasible += 1,
            (v, m) => tally
                .disagreements
                .push(format!("{position:?} {case:?}: QP {v:?}, margin {m:e}")),
        }
    }
    tally
}

#[test]
fn margin_sign_agrees_with_the_certified_verdict_on_random_poses() {
    for (name, seed) in [
        ("paper.toml", 1),
        ("paper-extended.toml", 2),
        ("cogiro.toml", 3),
        ("ipanema1.toml", 4),
        ("minimal.toml", 5),
    ] {
        let c = Config::load(&config(name), &[]).unwrap();
        let tally = agreement(&c, 4000, seed);
        assert!(
            tally.disagreements.is_empty(),
            "{name}: {} disagreements, first {:?}",
            tally.disagreements.len(),
            &tally.disagreements[..tally.disagreements.len().min(5)]
        );
        println!("{name}: {tally:?}");
        // Both verdicts occur often: the sample tests the sign, not one side of it.
        assert!(
            tally.feasible > 200 && tally.infeasible > 200,
            "{name}: {tally:?}"
        );
    }
}

/// (name, arguments) of every reference case, from tests/reference/cases.txt.
fn reference_cases() -> Vec<(String, Vec<String>)> {
    let text = std::fs::read_to_string(root().join("tests/reference/cases.txt")).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (name, args) = l.split_once('\t').unwrap();
            (
                name.to_string(),
                args.split_whitespace().map(String::from).collect(),
            )
        })
        .collect()
}

/// Runs `args` with `--columns margin` (added to any other groups) into a map.
fn run_with_margin(args: &[String]) -> VoxelMap {
    let dir = tempdir();
    let out = dir.path().join("out.csv");
    let mut all: Vec<String> = Vec::new();
    let mut columns = vec!["margin".to_string()];
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--columns" {
            columns.push(it.next().unwrap().clone());
        } else {
            all.push(a.clone());
        }
    }
    all.extend([
        "--columns".into(),
        columns.join(","),
        "--quiet".into(),
        "-o".into(),
        out.display().to_string(),
    ]);
    cdpr_in(root(), &all).code(0);
    VoxelMap::parse(&std::fs::read_to_string(out).unwrap())
}

#[test]
fn margin_sign_agrees_with_every_reference_grid() {
    let cases = reference_cases();
    assert!(cases.len() >= 8);
    for (name, args) in cases {
        let map = run_with_margin(&args);
        let reference = VoxelMap::parse(
            &std::fs::read_to_string(root().join(format!("tests/reference/{name}.csv"))).unwrap(),
        );
        assert_eq!(map.rows.len(), reference.rows.len(), "{name}");
        let (mut pos, mut neg) = (0, 0);
        for r in 0..map.rows.len() {
            // The margin leaves the verdict alone.
            assert_eq!(
                map.get(r, "status"),
                reference.get(r, "status"),
                "{name} row {r}"
            );
            let status = map.get(r, "status");
            if status == "invalid_pose" {
                assert_eq!(map.get(r, "margin"), "", "{name} row {r}");
                continue;
            }
            let m = map.num(r, "margin");
            match status {
                "feasible" => assert!(m >= 0.0, "{name} row {r}: feasible with margin {m}"),
                "infeasible" => assert!(m <= 0.0, "{name} row {r}: infeasible with margin {m}"),
                other => panic!("{name} row {r}: status {other}"),
            }
            if m > 0.0 {
                pos += 1;
            } else if m < 0.0 {
                neg += 1;
            }
        }
        assert!(pos > 0, "{name}: no positive margin");
        println!("{name}: {pos} positive, {neg} negative");
    }
}

/// Close to the boundary, where rounding decides: on random poses, the wrench `s w0` is
/// scaled to where the margin changes sign (bisection), and the QP must agree just
/// inside (`s (1 - 1e-6)`) and just outside (`s (1 + 1e-6)`).
#[test]
fn margin_sign_agrees_with_the_verdict_next_to_the_boundary() {
    let c = Config::load(&config("paper-extended.toml"), &[]).unwrap();
    let cables = c.cable_count();
    let mut rng = Rng(77);
    let mut qp = TensionDistributor::new(cables, c.limits, c.solver.clone());
    let mut margin = MarginEvaluator::default();
    let mut t = vec![0.0; cables];
    let mut w_mat = DMatrix::zeros(6, cables);
    let mut geometry = Vec::new();
    let grid = c.grid.clone().unwrap();
    let (mut checked, mut ties, mut signed) = (0, 0, 0);
    for _ in 0..300 {
        let p = Vector3::new(
            rng.range(grid.lo[0], -grid.lo[0]),
            rng.range(grid.lo[1], -grid.lo[1]),
            rng.range(0.1, 0.7),
        );
        let pose = Pose {
            position: p,
            rotation: c.orientation,
        };
        if structure_matrix(&c.routes, &pose, &mut w_mat, &mut geometry).is_err() {
            continue;
        }
        let a = Vector3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
        let w0 = required_wrench(
            &c.platform,
            &c.orientation,
            &c.gravity,
            &LoadCase::acceleration("r", 1000.0 * a),
        );
        let mut at = |s: f64| {
            margin
                .margin(&w_mat, &c.limits, 1.0, &[s * w0])
                .unwrap()
                .value
        };
        if at(0.0) <= 0.0 || at(1e6) >= 0.0 {
            continue;
        }
        let (mut lo, mut hi) = (0.0, 1e6);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if at(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        // NB: a margin within rounding of 0 (returned as 0) agrees with either verdict.
        for d in [1e-7, 1e-6, 1e-5, 1e-4] {
            for s in [lo * (1.0 - d), hi * (1.0 + d)] {
                let m = at(s);
                let outcome = qp.solve(&w_mat, &(s * w0), &mut t).outcome;
                let expected = if m > 0.0 {
                    Outcome::Feasible
                } else if m < 0.0 {
                    Outcome::Infeasible
                } else {
                    ties += 1;
                    continue;
                };
                assert_eq!(
                    outcome,
                    expected,
                    "at {p:?}, wrench {:?}, margin {m:e}",
                    s * w0
                );
                signed += 1;
            }
        }
        checked += 1;
    }
    assert!(
        checked > 100 && signed > 4 * checked,
        "{checked} {signed} {ties}"
    );
    println!("{checked} boundaries, {signed} signed margins, {ties} ties");
}

#[test]
fn margin_columns_appear_only_when_asked_for() {
    let (_, plain) = analyze_ok(&config("minimal.toml"), &[]);
    assert!(!plain.lines().next().unwrap().contains("margin"));
    let (_, text) = analyze_ok(
        &config("minimal.toml"),
        &["--columns", "margin", "--set", "cable.tension_min=5"],
    );
    let map = VoxelMap::parse(&text);
    assert!(map
        .header
        .ends_with(&["margin".to_string(), "tension_factor".to_string()]));
    let n = map.cables();
    for r in 0..map.rows.len() {
        let m = map.num(r, "margin");
        if map.feasible(r) {
            assert!(m >= 0.0, "row {r}");
            let t: Vec<f64> = (1..=n).map(|i| map.num(r, &format!("t{i}"))).collect();
            let lo = t.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = t.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert!(
                (map.num(r, "tension_factor") - lo / hi).abs() < 1e-12,
                "row {r}"
            );
        } else {
            assert!(m <= 0.0, "row {r}");
            assert_eq!(map.get(r, "tension_factor"), "", "row {r}");
        }
    }
}

/// The paper robot's single acceleration with a wrench box, given once as a box and
/// once as the box's 64 vertices: the same margins and verdicts, and a box is never
/// easier than its centre.
#[test]
fn a_wrench_box_and_its_vertices_give_the_same_margin() {
    let dir = tempdir();
    let src = std::fs::read_to_string(config("minimal.toml")).unwrap();
    let h = [60.0, 60.0, 80.0, 6.0, 6.0, 4.0];
    let boxed = src.replace(
        "load_cases = [{ name = \"x5\", acceleration = [5.0, 0.0, 0.0] }]",
        &format!("load_cases = [{{ name = \"x5\", acceleration = [5.0, 0.0, 0.0], wrench_box = {h:?} }}]"),
    );
    assert_ne!(boxed, src);
    let mut vertices = Vec::new();
    for bits in 0..64 {
        let v: Vec<f64> = (0..6)
            .map(|j| {
                if bits >> (5 - j) & 1 == 1 {
                    h[j]
                } else {
                    -h[j]
                }
            })
            .collect();
        vertices.push(format!("{v:?}"));
    }
    let listed = src.replace(
        "load_cases = [{ name = \"x5\", acceleration = [5.0, 0.0, 0.0] }]",
        &format!(
            "load_cases = [{{ name = \"x5\", acceleration = [5.0, 0.0, 0.0], wrench_vertices = [{}] }}]",
            vertices.join(", ")
        ),
    );
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let run = |p: &std::path::Path| VoxelMap::parse(&analyze_ok(p, &["--columns", "margin"]).1);
    let centre = run(&config("minimal.toml"));
    let a = run(&write("box.toml", &boxed));
    let b = run(&write("vertices.toml", &listed));
    let (mut fewer, mut positive) = (0, 0);
    for r in 0..a.rows.len() {
        assert_eq!(a.get(r, "margin"), b.get(r, "margin"), "row {r}");
        assert_eq!(a.get(r, "status"), b.get(r, "status"), "row {r}");
        let (ma, mc) = (a.num(r, "margin"), centre.num(r, "margin"));
        assert!(ma <= mc, "row {r}: the box {ma} above its centre {mc}");
        assert_eq!(ma > 0.0, a.feasible(r), "row {r}: margin {ma}");
        fewer += usize::from(centre.feasible(r) && !a.feasible(r));
        positive += usize::from(ma > 0.0);
    }
    assert!(fewer > 0 && positive > 0, "{fewer} {positive}");
}

#[test]
fn new_keys_are_checked() {
    let (out, _) = analyze(
        &config("minimal.toml"),
        &[
            "--set",
            "metrics.moment_scale=0",
            "--set",
            "analysis.condition=\"closure\"",
            "--set",
            "load_cases.0.wrench_box=[1,1,1,1,1,-1]",
        ],
    );
    out.code(2).stderr_has(&[
        "metrics.moment_scale",
        "must be a length from 1e-6 to 1e6 m",
        "analysis.condition",
        "\"wrench_closure\"",
        "wrench_box",
        ">= 0",
    ]);
}

#[test]
fn wrench_closure_column_and_both_volumes_in_the_summary() {
    let dir = tempdir();
    let summary = dir.path().join("s.json");
    let (_, text) = analyze_ok(
        &config("minimal.toml"),
        &[
            "--set",
            "analysis.condition=\"wrench_closure\"",
            "--summary",
            summary.to_str().unwrap(),
        ],
    );
    let map = VoxelMap::parse(&text);
    let closed = (0..map.rows.len())
        .filter(|&r| map.get(r, "wrench_closure") == "closed")
        .count();
    for r in 0..map.rows.len() {
        assert!(
            ["closed", "open", "rank_deficient", "uncertain"]
                .contains(&map.get(r, "wrench_closure")),
            "row {r}"
        );
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let v = &s["volume"];
    let voxel = v["voxel"].as_f64().unwrap();
    assert!((voxel - 0.1f64.powi(3)).abs() < 1e-15, "{v}");
    let feasible = map.feasible_count() as f64;
    assert_eq!(v["wrench_feasible"].as_f64().unwrap(), feasible * voxel);
    assert_eq!(v["wrench_closure"].as_f64().unwrap(), closed as f64 * voxel);
    assert_eq!(s["wrench_closure"].as_u64().unwrap(), closed as u64);
    assert!(closed > 0);
}

#[test]
fn a_refined_volume_is_bracketed_by_its_cells() {
    let dir = tempdir();
    let summary = dir.path().join("s.json");
    analyze_ok(
        &fixture("../../configs/paper.toml"),
        &[
            "--accel",
            "100,0,0",
            "--refine",
            "2",
            "--summary",
            summary.to_str().unwrap(),
        ],
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let v = &s["volume"];
    let [lo, hi] = [0, 1].map(|i| v["wrench_feasible_bracket"][i].as_f64().unwrap());
    let est = v["wrench_feasible"].as_f64().unwrap();
    assert!(lo <= est && est <= hi && lo < hi, "{v}");
    // The box is 0.6 m wide: nothing can exceed it.
    assert!(hi <= 0.6f64.powi(3) + 1e-12, "{v}");
}

#[test]
fn plot_colours_by_margin_and_tension_factor() {
    let dir = tempdir();
    let csv = dir.path().join("m.csv");
    let (_, text) = analyze_ok(
        &config("minimal.toml"),
        &["--columns", "margin", "--set", "cable.tension_min=5"],
    );
    std::fs::write(&csv, text).unwrap();
    for color in ["margin", "tension_factor"] {
        let png = dir.path().join(format!("{color}.png"));
        cdpr_in(
            root(),
            [
                "plot",
                csv.to_str().unwrap(),
                "--color",
                color,
                "-o",
                png.to_str().unwrap(),
            ],
        )
        .code(0);
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    }
}
