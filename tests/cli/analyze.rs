//! `analyze` on the paper's grid: the CSV's shape, order and contents, the summary
//! line, standard output, and a robot with too few cables.

use super::common::{analyze_ok, cdpr, fixture, paper_run, VoxelMap};

const PAPER_HEADER: &str = "x,y,z,feasible,status,max_tension,worst_case,t1,t2,t3,t4,t5,t6,t7,t8";
const PAPER_CASES: [&str; 4] = ["x10", "x100", "y10", "y100"];

/// The decimal `tenths / 10` as the tool must print it (`-0.2`, not `-0.19999999999999998`).
fn tenths(tenths: i64) -> String {
    format!("{}", tenths as f64 / 10.0)
}

#[test]
fn paper_grid_has_the_header_and_343_rows() {
    let run = paper_run();
    let first = run.csv.lines().next().unwrap_or_default();
    assert!(
        first.starts_with(PAPER_HEADER),
        "header is {first:?}, expected it to start with {PAPER_HEADER:?}"
    );
    assert_eq!(run.map.rows.len(), 343, "data rows of the paper grid");
    assert_eq!(run.map.cables(), 8);
    let width = run.map.header.len();
    for (i, row) in run.map.rows.iter().enumerate() {
        assert_eq!(row.len(), width, "row {i} has {} fields", row.len());
    }
}

#[test]
fn paper_rows_are_in_grid_order_x_fastest() {
    let map = &paper_run().map;
    let xyz = |r: usize| {
        [
            map.get(r, "x").to_string(),
            map.get(r, "y").to_string(),
            map.get(r, "z").to_string(),
        ]
    };
    assert_eq!(xyz(0), ["-0.3", "-0.3", "0.1"], "row 0");
    assert_eq!(xyz(1), ["-0.2", "-0.3", "0.1"], "row 1: x moves first");
    assert_eq!(xyz(7), ["-0.3", "-0.2", "0.1"], "row 7: then y");
    assert_eq!(xyz(49), ["-0.3", "-0.3", "0.2"], "row 49: then z");
    assert_eq!(xyz(342), ["0.3", "0.3", "0.7"], "row 342: the last corner");
    // Every row is lo + k*step for the k its index gives, written as the short decimal.
    for (r, _) in map.rows.iter().enumerate() {
        let (i, j, k) = ((r % 7) as i64, ((r / 7) % 7) as i64, (r / 49) as i64);
        let expected = [tenths(-3 + i), tenths(-3 + j), tenths(1 + k)];
        assert_eq!(xyz(r), expected, "row {r} (i={i}, j={j}, k={k})");
        for (axis, (lo, hi)) in [(-0.3, 0.3), (-0.3, 0.3), (0.1, 0.7)]
            .into_iter()
            .enumerate()
        {
            let v = map.num(r, ["x", "y", "z"][axis]);
            assert!(
                (lo..=hi).contains(&v),
                "row {r}: coordinate {v} outside [{lo}, {hi}]"
            );
        }
    }
}

/// The summary is one line, the last on stderr; only warnings come before it.
#[test]
fn paper_summary_line_gives_the_counts() {
    let run = paper_run();
    let feasible = run.map.feasible_count();
    let lines: Vec<&str> = run.stderr.lines().collect();
    let (summary, before) = lines.split_last().expect("a summary line on stderr");
    for l in before {
        assert!(
            l.starts_with("warning: "),
            "not a warning before the summary: {l:?}"
        );
    }
    for needle in ["343 points".to_string(), format!("{feasible} feasible")] {
        assert!(
            summary.contains(&needle),
            "summary {summary:?} lacks {needle:?}"
        );
    }
}

/// Feasible rows carry tensions within the limits whose largest is `max_tension`;
/// every other row carries none.
#[test]
fn paper_rows_carry_tensions_only_when_feasible() {
    let map = &paper_run().map;
    let tcols: Vec<String> = (1..=8).map(|i| format!("t{i}")).collect();
    let mut feasible = 0;
    for r in 0..map.rows.len() {
        let status = map.get(r, "status");
        if map.feasible(r) {
            feasible += 1;
            assert_eq!(status, "feasible", "row {r}");
            let t: Vec<f64> = tcols.iter().map(|c| map.num(r, c)).collect();
            for (i, &v) in t.iter().enumerate() {
                assert!(
                    (0.0..=4000.0).contains(&v),
                    "row {r}: t{} = {v} outside [0, 4000]",
                    i + 1
                );
            }
            let max = t.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(map.num(r, "max_tension"), max, "row {r}: max_tension");
            let worst = map.get(r, "worst_case");
            assert!(
                PAPER_CASES.contains(&worst),
                "row {r}: worst_case {worst:?} is not a load case of the config"
            );
        } else {
            assert_ne!(status, "feasible", "row {r}");
            assert!(!status.is_empty(), "row {r}: empty status");
            for c in tcols
                .iter()
                .map(String::as_str)
                .chain(["max_tension", "worst_case"])
            {
                assert_eq!(map.get(r, c), "", "row {r} is not feasible but has {c}");
            }
        }
    }
    assert!(feasible > 0, "the paper grid has feasible points");
    assert!(feasible < 343, "the 100 m/s^2 cases exclude some points");
}

#[test]
fn csv_on_standard_output_equals_the_file() {
    let out = cdpr([
        "analyze",
        fixture("small.toml").to_str().unwrap(),
        "-o",
        "-",
        "--quiet",
    ]);
    out.code(0);
    let (_, file) = analyze_ok(&fixture("small.toml"), &["--quiet"]);
    assert_eq!(out.stdout, file);
    assert_eq!(out.stderr, "", "--quiet prints no summary");
}

/// A robot that cannot be fully constrained still runs, with a warning that says why:
/// its equilibrium map, under the weight alone (the config's accelerations are not
/// statics, and the run says they are not used). Its centre of mass lies above the
/// anchors: some equilibria are unstable, and say so.
#[test]
fn fewer_than_seven_cables_warns_and_succeeds() {
    let (out, csv) = analyze_ok(&fixture("four-cables.toml"), &[]);
    out.stderr_has(&[
        "warning",
        "4 cables",
        "at least 6 cables",
        "equilibrium map",
        "2 load case(s) are not used",
        "unstable",
    ]);
    let map = VoxelMap::parse(&csv);
    assert_eq!(map.cables(), 4);
    assert!(map.header.iter().all(|h| h != "t5"));
    assert_eq!(map.rows.len(), 27);
    for r in 0..27 {
        let cause = map.get(r, "cause");
        match map.get(r, "status") {
            "feasible" => assert_eq!(map.get(r, "stable"), "true"),
            "infeasible" if cause == "unstable" => {
                assert_eq!(map.get(r, "stable"), "false");
                assert!(map.num(r, "stiffness_min") < 0.0);
            }
            "infeasible" => assert!(cause == "tension_min" || cause == "tension_max"),
            "solver_error" => assert_eq!(cause, "no_equilibrium"),
            other => panic!("row {r}: {other}"),
        }
    }
}

/// What the equilibrium map cannot do is refused before any work, naming the option.
#[test]
fn the_equilibrium_map_refuses_what_it_cannot_do() {
    // The report is never read: the refusal comes first.
    let dir = super::common::tempdir();
    let report = dir.path().join("report.json");
    std::fs::write(&report, "{}").unwrap();
    let report = report.to_str().unwrap();
    for extra in [
        &["--refine", "1"][..],
        &["--columns", "margin"][..],
        &["--columns", "cable"][..],
        &["--largest-tilt", "roll"][..],
        &["--uncertainty", report][..],
    ] {
        let (out, _) = super::common::analyze(&fixture("four-cables.toml"), extra);
        out.code(2)
            .stderr_has(&[extra[0], "not available for the under-actuated analysis"]);
    }
}

/// A design whose cables can make no moment about z anywhere (its pulley points are
/// homothetic to the anchors in plan) is named as singular, with the rank found.
#[test]
fn a_singular_design_is_named() {
    let dir = super::common::tempdir();
    let robot = dir.path().join("robot.toml");
    std::fs::write(&robot, include_str!("../../src/fit/test_robot.toml")).unwrap();
    let (out, _) = analyze_ok(&robot, &[]);
    out.stderr_has(&["warning: the structure matrix has rank 5", "motion \"6D\""]);
}

#[test]
fn eight_cables_give_no_warning() {
    let (out, _) = analyze_ok(&fixture("small.toml"), &[]);
    assert!(!out.stderr.contains("warning"), "{}", out.stderr);
}
