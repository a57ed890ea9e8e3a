//! `analyze` options: `--summary`, `--accel`, `--set`.

use super::common::{analyze_ok, config, paper_run, tempdir, VoxelMap};

#[test]
fn summary_json_counts_match_the_csv() {
    let dir = tempdir();
    let summary = dir.path().join("summary.json");
    let (_, csv) = analyze_ok(
        &config("paper.toml"),
        &["--summary", summary.to_str().unwrap()],
    );
    let map = VoxelMap::parse(&csv);
    let text = std::fs::read_to_string(&summary).expect("the summary file is written");
    let json: serde_json::Value = serde_json::from_str(&text).expect("the summary is JSON");
    assert_eq!(
        json["points"].as_u64(),
        Some(map.rows.len() as u64),
        "{text}"
    );
    assert_eq!(json["points"].as_u64(), Some(343), "{text}");
    assert_eq!(
        json["feasible"].as_u64(),
        Some(map.feasible_count() as u64),
        "{text}"
    );
    let by_status: u64 = ["feasible", "infeasible", "invalid_pose", "solver_error"]
        .iter()
        .map(|k| {
            json[*k]
                .as_u64()
                .unwrap_or_else(|| panic!("no {k} in {text}"))
        })
        .sum();
    assert_eq!(
        by_status, 343,
        "the status counts add up to the points: {text}"
    );
    let infeasible = (0..map.rows.len())
        .filter(|&r| map.get(r, "status") == "infeasible")
        .count();
    assert_eq!(
        json["infeasible"].as_u64(),
        Some(infeasible as u64),
        "{text}"
    );
}

/// The paper config with its load cases reduced to the one named `keep`.
fn paper_with_only_case(keep: &str) -> String {
    let text = std::fs::read_to_string(config("paper.toml")).unwrap();
    let mut table: toml::Table = toml::from_str(&text).unwrap();
    let cases = table["load_cases"].as_array_mut().unwrap();
    cases.retain(|c| c["name"].as_str() == Some(keep));
    assert_eq!(cases.len(), 1, "configs/paper.toml has a load case {keep}");
    toml::to_string(&table).unwrap()
}

/// `--accel` replaces the load cases: the result is the config's own single-case result,
/// under the new case's name.
#[test]
fn accel_replaces_the_load_cases() {
    let (_, accel_csv) = analyze_ok(&config("paper.toml"), &["--accel", "100,0,0"]);
    let accel = VoxelMap::parse(&accel_csv);
    let dir = tempdir();
    let only = dir.path().join("paper-x100.toml");
    std::fs::write(&only, paper_with_only_case("x100")).unwrap();
    let (_, only_csv) = analyze_ok(&only, &[]);
    let only = VoxelMap::parse(&only_csv);

    assert_eq!(accel.rows.len(), 343);
    assert_eq!(accel.feasible_count(), only.feasible_count());
    let worst_names: std::collections::BTreeSet<&str> = (0..accel.rows.len())
        .filter(|&r| accel.feasible(r))
        .map(|r| accel.get(r, "worst_case"))
        .collect();
    assert_eq!(worst_names.len(), 1, "one load case: {worst_names:?}");
    let name = *worst_names.iter().next().unwrap();
    assert!(
        name.contains("100") && !["x10", "x100", "y10", "y100"].contains(&name),
        "worst_case {name:?} should name the --accel case"
    );
    for r in 0..accel.rows.len() {
        assert_eq!(accel.get(r, "status"), only.get(r, "status"), "row {r}");
        if accel.feasible(r) {
            for c in (1..=8).map(|i| format!("t{i}")) {
                let (a, b) = (accel.num(r, &c), only.num(r, &c));
                assert!(
                    (a - b).abs() <= 1e-9 * a.abs().max(1.0),
                    "row {r}, {c}: {a} vs {b}"
                );
            }
        }
    }
    // One case of the four is a weaker requirement.
    assert!(accel.feasible_count() >= paper_run().map.feasible_count());
}

#[test]
fn set_grid_step_changes_the_row_count() {
    let (_, csv) = analyze_ok(&config("paper.toml"), &["--set", "grid.step=0.2"]);
    let map = VoxelMap::parse(&csv);
    assert_eq!(map.rows.len(), 4 * 4 * 4);
    let xs: Vec<&str> = (0..4).map(|r| map.get(r, "x")).collect();
    assert_eq!(xs, ["-0.3", "-0.1", "0.1", "0.3"]);
    assert_eq!(map.get(63, "z"), "0.7");
}

/// A lower tension limit can only shrink the workspace, and it is respected.
#[test]
fn set_lower_tension_max_shrinks_the_workspace() {
    let (_, csv) = analyze_ok(&config("paper.toml"), &["--set", "cable.tension_max=2000"]);
    let map = VoxelMap::parse(&csv);
    assert_eq!(map.rows.len(), 343);
    let default = paper_run().map.feasible_count();
    assert!(
        map.feasible_count() <= default,
        "{} feasible at 2000 N, {default} at 4000 N",
        map.feasible_count()
    );
    for r in (0..map.rows.len()).filter(|&r| map.feasible(r)) {
        let t = map.num(r, "max_tension");
        assert!(t <= 2000.0, "row {r}: max_tension {t} above the limit set");
    }
}

/// Array entries can be addressed by name.
#[test]
fn set_addresses_a_cable_by_name() {
    let (_, a) = analyze_ok(&config("paper.toml"), &["--set", "cables.P1.radius=0.0"]);
    let (_, b) = analyze_ok(&config("paper.toml"), &["--set", "cables.0.radius=0.0"]);
    assert_eq!(a, b, "cables.P1 and cables.0 are the same cable");
    assert_ne!(a, paper_run().csv, "a point pulley changes the tensions");
}
