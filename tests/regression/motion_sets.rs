//! Motion patterns and orientation sets: the margin, the wrench closure and the
//! stiffness in the rows a motion pattern keeps, one answer for a whole orientation
//! set, and a largest tilt that does not step over infeasible angles. Each answer is
//! checked against a second computation made here: facets of the reduced wrench set by
//! brute force, an LP for closure, the stiffness from the cables' axial stiffnesses,
//! and runs at each orientation of a set on its own.

use crate::cli::common::{analyze_ok, cdpr, config, fixture, tempdir, VoxelMap};
use cdpr_wfw::kinematics::{structure_matrix_only, Pose};
use cdpr_wfw::wrench::required_wrench;
use cdpr_wfw::Config;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, SymmetricEigen, Vector3};
use std::path::{Path, PathBuf};

/// `--set` arguments for every `sets` entry.
fn set_args(sets: &[String]) -> Vec<String> {
    sets.iter()
        .flat_map(|s| ["--set".to_string(), s.clone()])
        .collect()
}

/// Runs `analyze` on `path` with `sets` and `extra`; returns the map and the config as
/// the run read it.
fn run(path: &Path, sets: &[String], extra: &[&str]) -> (VoxelMap, Config) {
    let mut args = set_args(sets);
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (_, csv) = analyze_ok(path, &args);
    let config = Config::load(path, sets).unwrap();
    (VoxelMap::parse(&csv), config)
}

/// The position of row `r`.
fn position(map: &VoxelMap, r: usize) -> [f64; 3] {
    [map.num(r, "x"), map.num(r, "y"), map.num(r, "z")]
}

/// The structure matrix (6 rows) of `config` with the platform at `p`, at the
/// config's fixed orientation.
fn structure(config: &Config, p: [f64; 3]) -> DMatrix<f64> {
    let pose = Pose {
        position: Vector3::from(p),
        rotation: config.orientation,
    };
    let mut w = DMatrix::zeros(6, config.cable_count());
    structure_matrix_only(&config.routes, &pose, &mut w).unwrap();
    w
}

/// Column `i` of `w` in the wrench rows `rows`, moment rows divided by `scale`.
fn column(w: &DMatrix<f64>, i: usize, rows: &[usize], scale: f64) -> Vec<f64> {
    rows.iter()
        .map(|&r| if r >= 3 { w[(r, i)] / scale } else { w[(r, i)] })
        .collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The capacity margin of `wrench` in the zonotope `{sum_i t_i u_i : lo <= t_i <= hi}`
/// of `k = 2` or `3` dimensions, by brute force over the candidate facet normals (each
/// orthogonal to `k - 1` generators): the smallest `r(c) - |c.(wrench - centre)|`.
/// `None` when no normal spans a facet of positive width (a flat set).
fn brute_margin(cols: &[Vec<f64>], lo: f64, hi: f64, wrench: &[f64]) -> Option<f64> {
    let k = wrench.len();
    let mut normals = Vec::new();
    match k {
        2 => {
            for u in cols {
                normals.push(vec![-u[1], u[0]]);
            }
        }
        3 => {
            for (i, a) in cols.iter().enumerate() {
                for b in &cols[i + 1..] {
                    normals.push(vec![
                        a[1] * b[2] - a[2] * b[1],
                        a[2] * b[0] - a[0] * b[2],
                        a[0] * b[1] - a[1] * b[0],
                    ]);
                }
            }
        }
        _ => unreachable!("2 or 3 rows"),
    }
    let half = 0.5 * (hi - lo);
    let mid = 0.5 * (hi + lo);
    let centre: Vec<f64> = (0..k)
        .map(|a| mid * cols.iter().map(|u| u[a]).sum::<f64>())
        .collect();
    let offset: Vec<f64> = wrench.iter().zip(&centre).map(|(w, c)| w - c).collect();
    let mut best: Option<f64> = None;
    for c in normals {
        let len = dot(&c, &c).sqrt();
        if len < 1e-9 {
            continue;
        }
        let c: Vec<f64> = c.iter().map(|x| x / len).collect();
        let r = half * cols.iter().map(|u| dot(&c, u).abs()).sum::<f64>();
        if r < 1e-9 {
            return None;
        }
        let v = r - dot(&c, &offset).abs();
        best = Some(best.map_or(v, |b: f64| b.min(v)));
    }
    best
}

/// Checks every row's margin against [`brute_margin`] in the rows of the config's
/// motion pattern: the wrench set is the config's one load case. Returns how many
/// rows had a margin.
#[track_caller]
fn margins_agree(map: &VoxelMap, config: &Config) -> usize {
    let rows = config.motion.rows();
    let scale = config.metrics.moment_scale;
    let (lo, hi) = (config.limits.min, config.limits.max);
    assert_eq!(config.load_cases.len(), 1);
    let mut measured = 0;
    for r in 0..map.rows.len() {
        let p = position(map, r);
        let w_mat = structure(config, p);
        let cols: Vec<Vec<f64>> = (0..config.cable_count())
            .map(|i| column(&w_mat, i, rows, scale))
            .collect();
        let w = required_wrench(
            &config.platform,
            &config.orientation,
            &config.gravity,
            &config.load_cases[0],
        );
        let wrench: Vec<f64> = rows
            .iter()
            .map(|&a| if a >= 3 { w[a] / scale } else { w[a] })
            .collect();
        let want = brute_margin(&cols, lo, hi, &wrench)
            .unwrap_or_else(|| panic!("{p:?}: the reduced wrench set is flat"));
        let got = map.get(r, "margin");
        assert!(
            !got.is_empty(),
            "{p:?}: no margin ({})",
            map.get(r, "detail")
        );
        let got: f64 = got.parse().unwrap();
        let size: f64 = cols.iter().map(|u| dot(u, u).sqrt()).sum::<f64>() * 0.5 * (hi - lo);
        assert!(
            (got - want).abs() <= 1e-9 * size,
            "{p:?}: margin {got} where the facets of the {}-row wrench set give {want}",
            rows.len()
        );
        if map.feasible(r) {
            assert!(got >= 0.0, "{p:?}: feasible with margin {got}");
        }
        measured += 1;
    }
    measured
}

/// A point mass (`motion = "3T"`) balances forces only, so its margin is that of the
/// 3-row wrench set: it was measured over all six rows, where the minimal robot's
/// zonotope is thin in the moments (4.13 N where the force rows give 382.4 N), and a
/// 100 N m moment it never has to balance made 180 of its 343 feasible points
/// negative (-63.6 N at (-0.3, -0.3, 0.2)).
#[test]
fn a_point_mass_margin_is_that_of_its_force_rows() {
    let motion = r#"platform.motion="3T""#.to_string();
    for moment in ["100", "0"] {
        let case = format!(
            r#"load_cases=[{{name="m",acceleration=[0,0,0],wrench=[0,0,0,{moment},0,0]}}]"#
        );
        let sets = [motion.clone(), case];
        let (map, cfg) = run(&config("minimal.toml"), &sets, &["--columns", "margin"]);
        assert_eq!(map.rows.len(), 343);
        assert_eq!(map.feasible_count(), 343, "moment {moment}");
        assert_eq!(margins_agree(&map, &cfg), 343, "moment {moment}");
        let at = map.find([-0.3, -0.3, 0.2]).unwrap();
        assert!(map.num(at, "margin") > 300.0, "moment {moment}");
    }
}

/// The planar robot (`2T`: forces along x and z) got no margin at all: six rows asked
/// for five cables ("too few cables or wrenches"). In the plane its wrench set is a
/// zonogon with a facet along each cable. Under `1R2T` the margin is that of the
/// rows (fx, fz, my): with every cable at one anchor the moment row is 0, the set is
/// flat and the reason says so; with the anchors apart it is the 3-row margin.
#[test]
fn a_planar_robot_has_the_margin_of_its_plane() {
    let planar = fixture("planar4.toml");
    let two_t = [r#"platform.motion="2T""#.to_string()];
    let (map, cfg) = run(&planar, &two_t, &["--columns", "margin"]);
    assert_eq!(map.rows.len(), 25);
    assert_eq!(margins_agree(&map, &cfg), 25);

    let one_r = [r#"platform.motion="1R2T""#.to_string()];
    let (map, cfg) = run(&planar, &one_r, &["--columns", "margin"]);
    for r in 0..map.rows.len() {
        let w = structure(&cfg, position(&map, r));
        assert!(
            w.row(4).amax() < 1e-12,
            "the anchors meet: no moment about y"
        );
        assert_eq!(map.get(r, "margin"), "");
        assert!(
            map.get(r, "detail").contains("rank-deficient"),
            "{}",
            map.get(r, "detail")
        );
    }

    let mut apart = one_r.to_vec();
    for (c, anchor) in [
        ("A", "[-0.1,0,0]"),
        ("B", "[0.1,0,0]"),
        ("C", "[-0.05,0,0.05]"),
        ("D", "[0.05,0,0.05]"),
    ] {
        apart.push(format!("cables.{c}.anchor={anchor}"));
    }
    let (map, cfg) = run(&planar, &apart, &["--columns", "margin"]);
    assert_eq!(margins_agree(&map, &cfg), 25);
}

/// Whether some `t >= 1` has `sum_i t_i u_i = 0` (the columns `u_i` in the rows kept),
/// by an LP (clarabel: minimise `sum t` subject to the equalities and the bounds).
/// `None` when the LP ends without a verdict.
fn lp_closed(cols: &[Vec<f64>]) -> Option<bool> {
    let (k, n) = (cols[0].len(), cols.len());
    let (mut colptr, mut rowval, mut nzval) = (Vec::new(), Vec::new(), Vec::new());
    for (j, u) in cols.iter().enumerate() {
        colptr.push(rowval.len());
        for (a, &x) in u.iter().enumerate() {
            rowval.push(a);
            nzval.push(x);
        }
        rowval.push(k + j);
        nzval.push(-1.0);
    }
    colptr.push(rowval.len());
    let a = CscMatrix::new(k + n, n, colptr, rowval, nzval);
    let mut b = vec![0.0; k];
    b.extend(std::iter::repeat_n(-1.0, n));
    let cones = [
        SupportedConeT::ZeroConeT(k),
        SupportedConeT::NonnegativeConeT(n),
    ];
    let settings = DefaultSettings::<f64> {
        verbose: false,
        ..DefaultSettings::default()
    };
    let p = CscMatrix::zeros((n, n));
    let mut solver = DefaultSolver::new(&p, &vec![1.0; n], &a, &b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved => Some(true),
        SolverStatus::PrimalInfeasible => Some(false),
        _ => None,
    }
}

/// Checks the `wrench_closure` column against [`lp_closed`] in the rows of the
/// motion pattern; returns the number of closed and of not closed rows.
#[track_caller]
fn closure_agrees(map: &VoxelMap, config: &Config) -> (usize, usize) {
    let rows = config.motion.rows();
    let scale = config.metrics.moment_scale;
    let (mut closed, mut not) = (0, 0);
    for r in 0..map.rows.len() {
        let p = position(map, r);
        let w = structure(config, p);
        let cols: Vec<Vec<f64>> = (0..config.cable_count())
            .map(|i| column(&w, i, rows, scale))
            .collect();
        let want = lp_closed(&cols).unwrap_or_else(|| panic!("{p:?}: the LP has no verdict"));
        let got = map.get(r, "wrench_closure");
        if want {
            assert_eq!(got, "closed", "{p:?}: the LP finds t >= 1 with W t = 0");
            closed += 1;
        } else {
            assert_eq!(got, "open", "{p:?}: the LP finds no t >= 1 with W t = 0");
            not += 1;
        }
    }
    (closed, not)
}

/// Wrench closure was tested in six rows: a point mass (8 cables at one anchor, `3T`)
/// and a planar robot pulled from above and below (`2T`) were `rank_deficient`
/// everywhere. In the rows they keep, closure is a positive null vector of `W`.
#[test]
fn wrench_closure_is_that_of_the_rows_a_motion_keeps() {
    let mut point_mass: Vec<String> = ["A", "B", "C", "D", "E", "F", "G", "H"]
        .iter()
        .map(|c| format!("cables.{c}.anchor=[0,0,0]"))
        .collect();
    point_mass.push(r#"platform.motion="3T""#.into());
    point_mass.push(r#"analysis.condition="wrench_closure""#.into());
    // NB: the grid rises above the upper pulleys (z = 1), where nothing pulls up.
    point_mass.push("grid.z=[0.2,1.4]".into());
    let (map, cfg) = run(&config("minimal.toml"), &point_mass, &[]);
    let (closed, open) = closure_agrees(&map, &cfg);
    assert!(closed > 200 && open > 50, "{closed} closed, {open} open");

    let planar = [
        r#"platform.motion="2T""#.to_string(),
        r#"analysis.condition="wrench_closure""#.into(),
        "cables.C.pulley=[-0.5,0,-0.5]".into(),
        "cables.D.pulley=[0.5,0,-0.5]".into(),
        "grid.z=[0.6,2.4]".into(),
    ];
    let (map, cfg) = run(&fixture("planar4.toml"), &planar, &[]);
    let (closed, open) = closure_agrees(&map, &cfg);
    assert!(closed > 10 && open > 5, "{closed} closed, {open} open");
}

/// The smallest eigenvalue of the symmetric `k x k` matrix and its eigenvector.
fn smallest(k: DMatrix<f64>) -> (f64, Vec<f64>) {
    let eig = SymmetricEigen::new(k);
    let i = eig.eigenvalues.imin();
    (
        eig.eigenvalues[i],
        eig.eigenvectors.column(i).iter().copied().collect(),
    )
}

/// Checks `k_min` and its direction against `sum_i k_i u_i u_i^T` in the translations
/// the motion keeps (every anchor at the centre, no geometric term: the cables'
/// axial stiffnesses alone), the other coordinates of the direction 0.
#[track_caller]
fn stiffness_agrees(map: &VoxelMap, config: &Config) {
    let rows = config.motion.rows();
    let names = [
        "k_min_x", "k_min_y", "k_min_z", "k_min_rx", "k_min_ry", "k_min_rz",
    ];
    for r in 0..map.rows.len() {
        if !map.feasible(r) {
            continue;
        }
        let p = position(map, r);
        let w = structure(config, p);
        let n = rows.len();
        let mut k = DMatrix::zeros(n, n);
        for i in 0..config.cable_count() {
            let ki = map.num(r, &format!("k{}", i + 1));
            let u = column(&w, i, rows, 1.0);
            for a in 0..n {
                for b in 0..n {
                    k[(a, b)] += ki * u[a] * u[b];
                }
            }
        }
        let (want, dir) = smallest(k);
        let got = map.num(r, "k_min");
        assert!(
            (got - want).abs() <= 1e-9 * want.abs(),
            "{p:?}: k_min {got} where the kept translations give {want}"
        );
        let sign = if map.num(r, names[rows[0]]) * dir[0] < 0.0 {
            -1.0
        } else {
            1.0
        };
        for (c, name) in names.iter().enumerate() {
            let want = rows
                .iter()
                .position(|&q| q == c)
                .map_or(0.0, |a| sign * dir[a]);
            let got = map.num(r, name);
            assert!(
                (got - want).abs() <= 1e-9,
                "{p:?}: {name} {got}, want {want}"
            );
        }
    }
}

/// The platform stiffness under `3T` and `2T` was the 6x6 one: with every cable at one
/// anchor its rotations are free, and `k_min` was 0 (a rotation) or, in the plane,
/// the y translation no cable resists. The motion's own coordinates have a stiff
/// smallest eigenvalue, in `analyze` and in `pose`.
#[test]
fn stiffness_under_a_motion_pattern_is_that_of_its_coordinates() {
    let elastic = [
        r#"cable.model="linear""#.to_string(),
        "cable.modulus=1e10".into(),
    ];
    let mut point_mass: Vec<String> = ["A", "B", "C", "D", "E", "F", "G", "H"]
        .iter()
        .map(|c| format!("cables.{c}.anchor=[0,0,0]"))
        .collect();
    point_mass.push(r#"platform.motion="3T""#.into());
    point_mass.extend(elastic.iter().cloned());
    let (map, cfg) = run(
        &config("minimal.toml"),
        &point_mass,
        &["--columns", "cable"],
    );
    assert_eq!(map.feasible_count(), 343);
    stiffness_agrees(&map, &cfg);

    // `pose` reports the same eigenvalue (7 digits) and a compliance.
    let at = map.find([-0.3, -0.3, 0.2]).unwrap();
    let mut args = vec![
        "pose".to_string(),
        config("minimal.toml").display().to_string(),
    ];
    args.extend(set_args(&point_mass));
    args.extend(["--at".to_string(), "-0.3,-0.3,0.2".to_string()]);
    let out = cdpr(&args);
    out.code(0).stdout_has(&["compliance displacement"]);
    let line = out
        .stdout
        .lines()
        .find(|l| l.contains("smallest platform stiffness eigenvalue"))
        .expect("a stiffness line");
    let value: f64 = line
        .split_whitespace()
        .nth(4)
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no eigenvalue in {line:?}"));
    let want = map.num(at, "k_min");
    assert!(
        (value - want).abs() <= 1e-6 * want,
        "pose: {line}, analyze: {want}"
    );

    let mut planar = vec![r#"platform.motion="2T""#.to_string()];
    planar.extend(elastic.iter().cloned());
    let (map, cfg) = run(&fixture("planar4.toml"), &planar, &["--columns", "cable"]);
    assert!(map.feasible_count() > 20, "{}", map.feasible_count());
    stiffness_agrees(&map, &cfg);
}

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

/// The paper robot at one fixed orientation, with `sets` and `extra`.
fn paper_fixed(rpy: [f64; 3], sets: &[&str], extra: &[&str]) -> VoxelMap {
    let mut all = vec![format!(
        "platform.orientation=[{},{},{}]",
        rpy[0], rpy[1], rpy[2]
    )];
    all.extend(sets.iter().map(|s| s.to_string()));
    run(&config("paper.toml"), &all, extra).0
}

/// Under `require = "all"` the margin was one orientation's: over roll {-0.1, 0, 0.1}
/// x yaw {+-0.05} the paper robot reported 44.64 N at (-0.1, 0.1, 0.1), where one
/// orientation of the set has 1.41 N (23 of 65 feasible points overstated). The set's
/// margin is the smallest over the set, here compared with runs at each orientation.
#[test]
fn an_orientation_set_margin_is_the_smallest_over_the_set() {
    let dir = tempdir();
    let path = paper_with(
        dir.path(),
        "[orientation_set]\nroll = [-0.1, 0.0, 0.1]\nyaw = [-0.05, 0.05]\nrequire = \"all\"\n",
    );
    let (set, _) = run(&path, &[], &["--columns", "margin"]);
    let mut fixed = Vec::new();
    for roll in [-0.1, 0.0, 0.1] {
        for yaw in [-0.05, 0.05] {
            fixed.push(paper_fixed([roll, 0.0, yaw], &[], &["--columns", "margin"]));
        }
    }
    let mut compared = 0;
    for r in 0..set.rows.len() {
        let p = position(&set, r);
        let all_feasible = fixed.iter().all(|f| f.feasible(f.find(p).unwrap()));
        assert_eq!(set.feasible(r), all_feasible, "{p:?}");
        let margins: Option<Vec<f64>> = fixed
            .iter()
            .map(|f| {
                let s = f.get(f.find(p).unwrap(), "margin");
                (!s.is_empty()).then(|| s.parse().unwrap())
            })
            .collect();
        let got = set.get(r, "margin");
        match margins {
            Some(m) => {
                let want = m.iter().copied().fold(f64::INFINITY, f64::min);
                assert_eq!(got.parse::<f64>().unwrap(), want, "{p:?}: {m:?}");
                compared += 1;
            }
            None => assert_eq!(got, "", "{p:?}: an orientation has no margin"),
        }
    }
    assert_eq!(compared, 343);
    let at = set.find([-0.1, 0.1, 0.1]).unwrap();
    assert!((set.num(at, "margin") - 1.4097).abs() < 1e-3);
}

/// Under `require = "any"` with `condition = "wrench_closure"` over yaw {-0.6, 0, 0.6},
/// 5 points of the paper grid were `open` although closed at yaw 0, and their cause
/// (`tension_min` in `x10`) was that of an open orientation. The set's verdict is the
/// best over the set, its margin the largest, and the cause of a point with no feasible
/// orientation is that of an orientation with that verdict.
#[test]
fn any_orientation_closed_makes_the_set_closed() {
    let dir = tempdir();
    let path = paper_with(
        dir.path(),
        "[analysis]\ncondition = \"wrench_closure\"\n\n\
         [orientation_set]\nyaw = [-0.6, 0.0, 0.6]\nrequire = \"any\"\n",
    );
    let margin = ["--columns", "margin"];
    let (set, _) = run(&path, &[], &margin);
    let closure = [r#"analysis.condition="wrench_closure""#];
    let fixed: Vec<VoxelMap> = [-0.6, 0.0, 0.6]
        .iter()
        .map(|&yaw| paper_fixed([0.0, 0.0, yaw], &closure, &margin))
        .collect();
    let rank = |v: &str| match v {
        "closed" => 0,
        "uncertain" => 1,
        "open" | "rank_deficient" => 2,
        other => panic!("verdict {other:?}"),
    };
    let mut mixed = 0;
    for r in 0..set.rows.len() {
        let p = position(&set, r);
        let rows: Vec<usize> = fixed.iter().map(|f| f.find(p).unwrap()).collect();
        let verdicts: Vec<&str> = fixed
            .iter()
            .zip(&rows)
            .map(|(f, &q)| f.get(q, "wrench_closure"))
            .collect();
        let best = *verdicts.iter().min_by_key(|v| rank(v)).unwrap();
        let got = set.get(r, "wrench_closure");
        assert_eq!(rank(got), rank(best), "{p:?}: {verdicts:?}");
        let any_feasible = fixed.iter().zip(&rows).any(|(f, &q)| f.feasible(q));
        assert_eq!(set.feasible(r), any_feasible, "{p:?}");
        // NB: some orientation holds: the set's margin is the largest defined one.
        let largest = fixed
            .iter()
            .zip(&rows)
            .filter_map(|(f, &q)| f.get(q, "margin").parse::<f64>().ok())
            .reduce(f64::max);
        let got_margin = set.get(r, "margin").parse::<f64>().ok();
        assert_eq!(got_margin, largest, "{p:?}: the set's margin");
        if any_feasible {
            continue;
        }
        let cause = set.get(r, "cause");
        let from = fixed.iter().zip(&rows).any(|(f, &q)| {
            f.get(q, "cause") == cause && rank(f.get(q, "wrench_closure")) == rank(got)
        });
        assert!(from, "{p:?}: cause {cause} of no orientation {got}");
        if verdicts.iter().any(|v| rank(v) != rank(got)) {
            mixed += 1;
        }
    }
    assert!(mixed >= 5, "{mixed} infeasible points with mixed verdicts");
}

/// `--largest-tilt` bisected `[0, pi/2]` and returned pi/2 when both ends were
/// feasible: at (-0.1, 0, 0.3) of the paper robot at 10 m/s^2 along X it said
/// 1.5707963 while pitches of 1.46-1.56 rad are infeasible. The answer is the largest
/// angle with every pitch from 0 to it feasible, either way, at the stated resolution:
/// scanned every degree (`TILT_SCAN_STEP`), then bisected to `TILT_TOLERANCE`.
/// Checked here at a quarter of the scan step by an orientation set, and just above
/// the answer by a run at that pitch.
#[test]
fn the_largest_tilt_stops_below_an_infeasible_band() {
    use cdpr_wfw::workspace::{MAX_TILT, TILT_SCAN_STEP, TILT_TOLERANCE};
    assert_eq!(TILT_SCAN_STEP, std::f64::consts::PI / 180.0, "one degree");
    let point = ["grid.x=[-0.1,-0.1]", "grid.y=[0,0]", "grid.z=[0.3,0.3]"];
    let accel = ["--accel", "10,0,0"];
    let sets: Vec<String> = point.iter().map(|s| s.to_string()).collect();
    let mut extra = accel.to_vec();
    extra.extend(["--largest-tilt", "pitch"]);
    let (map, _) = run(&config("paper.toml"), &sets, &extra);
    assert_eq!(map.rows.len(), 1);
    let theta = map.num(0, "largest_tilt");
    assert!(theta < 1.46, "largest tilt {theta} over the band 1.46-1.56");
    assert!(theta < MAX_TILT);

    let fine = TILT_SCAN_STEP / 4.0;
    let mut angles: Vec<f64> = (0..)
        .map(|k| k as f64 * fine)
        .take_while(|&a| a < theta)
        .collect();
    angles.push(theta);
    let list: Vec<String> = angles
        .iter()
        .flat_map(|a| [format!("{a:?}"), format!("{:?}", -a)])
        .collect();
    let dir = tempdir();
    let table = format!(
        "[orientation_set]\npitch = [{}]\nrequire = \"all\"\n",
        list.join(", ")
    );
    let (below, _) = run(&paper_with(dir.path(), &table), &sets, &accel);
    assert!(
        below.feasible(0),
        "a pitch below {theta} is infeasible: {:?}",
        below.get(0, "failed_pitch")
    );

    let above = theta + TILT_TOLERANCE;
    let feasible_at = |a: f64| paper_fixed([0.0, a, 0.0], &point, &accel).feasible(0);
    assert!(
        !(feasible_at(above) && feasible_at(-above)),
        "{above} is feasible both ways: {theta} is not the largest"
    );
}
