//! The CSV does not depend on the number of worker threads.

use super::common::{analyze_ok, config, VoxelMap};
use std::path::Path;

#[track_caller]
fn same_with_one_and_two_threads(config: &Path, extra: &[&str]) -> String {
    let one: Vec<&str> = extra.iter().copied().chain(["--threads", "1"]).collect();
    let two: Vec<&str> = extra.iter().copied().chain(["--threads", "2"]).collect();
    let (_, a) = analyze_ok(config, &one);
    let (_, b) = analyze_ok(config, &two);
    if a != b {
        let line = a
            .lines()
            .zip(b.lines())
            .position(|(x, y)| x != y)
            .map_or_else(
                || "the line counts".to_string(),
                |i| format!("line {}", i + 1),
            );
        panic!(
            "{}: the CSV differs between 1 and 2 threads at {line}",
            config.display()
        );
    }
    a
}

#[test]
fn paper_csv_is_identical_with_one_and_two_threads() {
    let csv = same_with_one_and_two_threads(&config("paper.toml"), &[]);
    assert_eq!(VoxelMap::parse(&csv).rows.len(), 343);
}

#[test]
fn extended_csv_is_identical_with_one_and_two_threads() {
    let csv = same_with_one_and_two_threads(&config("paper-extended.toml"), &[]);
    // X, Y in [-0.4, 0.4], Z in [0.1, 0.8] at 0.1: 9 x 9 x 8.
    assert_eq!(VoxelMap::parse(&csv).rows.len(), 648);
}

#[test]
fn fine_grid_csv_is_identical_with_one_and_two_threads() {
    let csv = same_with_one_and_two_threads(&config("paper.toml"), &["--set", "grid.step=0.05"]);
    assert_eq!(VoxelMap::parse(&csv).rows.len(), 13 * 13 * 13);
}

/// Without `--columns cable` a point's `k_min`, compliance, largest elongation and
/// largest model difference are computed only where they could be the run's extremes:
/// the summary file is the same to the byte (its timing lines and thread count aside)
/// as with the columns (every point computed), on 1 and 2 threads, for the log and the
/// linear law (with and without the geometric term), over the paper config's four load
/// cases and over one; its smallest `k_min` is the smallest of the column, and its
/// largest elongation at least the largest of the worst cases' columns.
#[test]
fn summary_stiffness_is_the_same_with_and_without_the_cable_columns() {
    let dir = super::common::tempdir();
    let step = ["--set", "grid.step=0.05"];
    let linear = ["--set", "cable.model=\"linear\""];
    let one_case = [
        "--set",
        "load_cases=[{ name = \"x100\", acceleration = [100.0, 0.0, 0.0] }]",
    ];
    let runs: [Vec<&str>; 5] = [
        step.to_vec(),
        [&step[..], &linear[..]].concat(),
        [&step[..], &linear[..], &["--geometric-stiffness"][..]].concat(),
        [&step[..], &one_case[..]].concat(),
        [&step[..], &linear[..], &one_case[..]].concat(),
    ];
    for extra in &runs {
        let mut summaries = Vec::new();
        let mut k_least = f64::INFINITY;
        let mut dl_most = f64::NEG_INFINITY;
        for columns in [true, false] {
            for threads in ["1", "2"] {
                let path = dir.path().join(format!("s-{columns}-{threads}.json"));
                let mut args: Vec<&str> = extra.to_vec();
                args.extend(["--threads", threads, "--summary", path.to_str().unwrap()]);
                if columns {
                    args.extend(["--columns", "cable"]);
                }
                let (_, csv) = analyze_ok(&config("paper.toml"), &args);
                if columns {
                    let map = VoxelMap::parse(&csv);
                    for r in (0..map.rows.len()).filter(|&r| map.feasible(r)) {
                        k_least = k_least.min(map.num(r, "k_min"));
                        for i in 1..=map.cables() {
                            dl_most = dl_most.max(map.num(r, &format!("dl{i}")));
                        }
                    }
                }
                let text = std::fs::read_to_string(&path).unwrap();
                let json: serde_json::Value = serde_json::from_str(&text).unwrap();
                let timing = ["\"wall_seconds\"", "\"points_per_second\"", "\"threads\""];
                let kept: Vec<&str> = text
                    .lines()
                    .filter(|l| !timing.iter().any(|k| l.trim_start().starts_with(k)))
                    .collect();
                assert_eq!(kept.len() + 3, text.lines().count(), "{text}");
                summaries.push((kept.join("\n"), json));
            }
        }
        let cable = &summaries[0].1["cable"];
        assert_eq!(cable["min_stiffness"]["value"].as_f64(), Some(k_least));
        let dl = cable["max_elongation"]["value"].as_f64().unwrap();
        assert!(dl >= dl_most && dl_most > 0.0, "{dl} against {dl_most}");
        assert!(cable["max_model_difference"]["value"].as_f64().unwrap() > 0.0);
        assert!(
            cable["max_compliance_displacement"]["value"]
                .as_f64()
                .unwrap()
                > 0.0
        );
        for s in &summaries[1..] {
            assert_eq!(s.0, summaries[0].0, "{extra:?}");
        }
    }
}
