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
