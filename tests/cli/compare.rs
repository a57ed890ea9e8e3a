//! `compare`: exit 0 for the same map, 1 for a regression naming the column, 2 for maps
//! that cannot be compared.

use super::common::{analyze_ok, cdpr, fixture, tempdir, VoxelMap};
use std::path::Path;

fn compare(a: &Path, b: &Path) -> super::common::Outcome {
    cdpr(["compare", a.to_str().unwrap(), b.to_str().unwrap()])
}

#[test]
fn identical_maps_pass() {
    let dir = tempdir();
    let (_, csv) = analyze_ok(&fixture("small.toml"), &[]);
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    std::fs::write(&a, &csv).unwrap();
    std::fs::write(&b, &csv).unwrap();
    compare(&a, &b).code(0).stdout_has(&["PASS"]);
    compare(&a, &a).code(0);
}

/// One tension moved by 1 N is a regression, reported under its column.
#[test]
fn one_tension_changed_by_one_newton_fails() {
    let dir = tempdir();
    let (_, csv) = analyze_ok(&fixture("small.toml"), &[]);
    let map = VoxelMap::parse(&csv);
    // A feasible row and a tension that is not its max_tension (so only t_i changes).
    let (row, col) = (0..map.rows.len())
        .filter(|&r| map.feasible(r))
        .find_map(|r| {
            (1..=map.cables())
                .map(|i| format!("t{i}"))
                .find(|c| map.num(r, c) != map.num(r, "max_tension"))
                .map(|c| (r, c))
        })
        .expect("a feasible row with a tension below its maximum");
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    let mut fields: Vec<String> = lines[row + 1].split(',').map(str::to_string).collect();
    let ci = map.col(&col);
    fields[ci] = format!("{}", map.num(row, &col) + 1.0);
    lines[row + 1] = fields.join(",");
    let changed = lines.join("\n") + "\n";

    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    std::fs::write(&a, &csv).unwrap();
    std::fs::write(&b, &changed).unwrap();
    let out = compare(&a, &b);
    out.code(1).stdout_has(&["FAIL"]);
    let flagged: Vec<&str> = out
        .stdout
        .lines()
        .filter(|l| l.trim_end().ends_with("FAIL"))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(
        flagged,
        [col.as_str()],
        "only {col} is flagged\n{}",
        out.stdout
    );
    assert!(
        out.stdout
            .lines()
            .any(|l| l.starts_with("verdict") && l.contains(&col)),
        "the verdict names {col}\n{}",
        out.stdout
    );
}

#[test]
fn different_cable_counts_cannot_be_compared() {
    let dir = tempdir();
    let (_, eight) = analyze_ok(&fixture("small.toml"), &[]);
    let (_, four) = analyze_ok(&fixture("four-cables.toml"), &[]);
    let (a, b) = (dir.path().join("eight.csv"), dir.path().join("four.csv"));
    std::fs::write(&a, eight).unwrap();
    std::fs::write(&b, four).unwrap();
    compare(&a, &b)
        .code(2)
        .stderr_has(&["cable counts differ", "eight.csv", "four.csv", "8", "4"]);
}

#[test]
fn missing_map_cannot_be_compared() {
    let dir = tempdir();
    let missing = dir.path().join("nosuch.csv");
    compare(&missing, &missing)
        .code(2)
        .stderr_has(&["nosuch.csv", "cannot read"]);
}
