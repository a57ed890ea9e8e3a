//! What a newcomer sees on a first run: the paper's config quiet, one line about a DMA
//! table that disagrees with itself (and only when an elastic model reads it), the same
//! diagnosis under `--strict`, and advice for robots of fewer than 7 cables.

use super::common::{analyze, analyze_ok, config, fixture, paper_run, tempdir, VoxelMap};
use std::path::PathBuf;

/// `configs/paper.toml` with its `dma_known_inconsistent` mark removed and `edit`
/// applied, written to a temporary directory.
fn unmarked_paper(dir: &tempfile::TempDir, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(config("paper.toml")).unwrap();
    let mark = "dma_known_inconsistent = \"phase\"\n";
    assert!(
        text.contains(mark),
        "paper.toml marks its known inconsistency"
    );
    let path = dir.path().join("unmarked.toml");
    std::fs::write(&path, edit(text.replace(mark, ""))).unwrap();
    path
}

fn warning_lines(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.starts_with("warning"))
        .collect()
}

#[test]
fn paper_config_prints_only_the_summary() {
    let run = paper_run();
    let lines: Vec<&str> = run.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "one line, the summary:\n{}", run.stderr);
    assert!(lines[0].starts_with("343 points, "), "{}", run.stderr);
}

#[test]
fn unmarked_dma_table_warns_once_in_one_line() {
    let dir = tempdir();
    let path = unmarked_paper(&dir, |t| t);
    let (out, _) = analyze_ok(&path, &[]);
    let warnings = warning_lines(&out.stderr);
    assert_eq!(warnings.len(), 1, "{}", out.stderr);
    let w = warnings[0];
    for needle in [
        "rows 1, 2, 3, 4",
        "the phase column agrees with neither storage_modulus nor loss_factor",
        "cable.dma_known_inconsistent = \"phase\"",
    ] {
        assert!(w.contains(needle), "{needle:?} not in {w:?}");
    }
    assert!(w.len() < 300, "one short line, got {} characters", w.len());
    assert_eq!(
        out.stderr.lines().count(),
        2,
        "warning + summary:\n{}",
        out.stderr
    );
}

#[test]
fn dma_table_unused_by_a_rigid_cable_is_not_warned() {
    let dir = tempdir();
    let path = unmarked_paper(&dir, |t| t);
    let (out, _) = analyze_ok(&path, &["--set", "cable.model=\"rigid\""]);
    assert!(warning_lines(&out.stderr).is_empty(), "{}", out.stderr);
    let (strict, _) = analyze(&path, &["--set", "cable.model=\"rigid\"", "--strict"]);
    strict.code(0);
}

/// The mark silences the disagreement it names, not another one: a row whose stress
/// amplitude is also wrong is still reported, and only that row.
#[test]
fn known_inconsistent_column_silences_only_that_column() {
    let dir = tempdir();
    let path = unmarked_paper(&dir, |t| {
        t.replace("stress_amplitude = 53.474e6", "stress_amplitude = 63.474e6")
            .replace(
                "frequency = 1.0\n[[cable.dma]]",
                "frequency = 1.0\ndma_known_inconsistent = \"phase\"\n[[cable.dma]]",
            )
    });
    let (out, _) = analyze_ok(&path, &[]);
    let warnings = warning_lines(&out.stderr);
    assert_eq!(warnings.len(), 1, "{}", out.stderr);
    assert!(warnings[0].contains("row 3 (2 Hz)"), "{}", warnings[0]);
    assert!(!warnings[0].contains("row 1"), "{}", warnings[0]);
    let (strict, _) = analyze(&path, &["--strict"]);
    strict.code(2).stderr_has(&["1 problem", "cable.dma[2]"]);
}

/// `--strict` blames the column the warning names, in the warning's words.
#[test]
fn strict_and_warning_give_one_diagnosis() {
    let dir = tempdir();
    let path = unmarked_paper(&dir, |t| t);
    let (out, csv) = analyze(&path, &["--strict"]);
    out.code(2);
    assert!(csv.is_none(), "no output under --strict");
    let diagnosis = "the phase column agrees with neither storage_modulus nor loss_factor, which agree with each other";
    out.stderr_has(&["4 problems", diagnosis]);
    for row in 0..4 {
        out.stderr_has(&[&format!("`cable.dma[{row}].phase`")]);
    }
    assert!(
        !out.stderr.contains("].storage_modulus`") && !out.stderr.contains("].loss_factor`"),
        "{}",
        out.stderr
    );
    let (warned, _) = analyze_ok(&path, &[]);
    assert!(warned.stderr.contains(diagnosis), "{}", warned.stderr);
    // The marked file passes --strict.
    let (marked, _) = analyze(&config("paper.toml"), &["--strict"]);
    marked.code(0);
}

#[test]
fn known_inconsistent_must_name_a_column() {
    let (out, _) = analyze(
        &config("paper.toml"),
        &["--set", "cable.dma_known_inconsistent=\"phas\""],
    );
    out.code(2)
        .stderr_has(&["cable.dma_known_inconsistent", "\"phas\"", "loss_factor"]);
    // Without a table the mark is ignored with a warning, as `cable.frequency` is.
    let (out, _) = analyze_ok(
        &fixture("small.toml"),
        &["--set", "cable.dma_known_inconsistent=\"phase\""],
    );
    out.stderr_has(&["warning: cable.dma_known_inconsistent", "ignored"]);
}

/// A 4-cable robot whose anchors are apart is a rigid body that 4 cables cannot hold:
/// the message says why and what to do.
#[test]
fn rigid_body_with_four_cables_is_told_what_to_do() {
    let (out, csv) = analyze_ok(&config("scampi.toml"), &[]);
    let warnings = warning_lines(&out.stderr);
    assert_eq!(warnings.len(), 1, "{}", out.stderr);
    for needle in [
        "4 cables",
        "at least 7 cables",
        "point mass",
        "under-actuated",
    ] {
        assert!(
            warnings[0].contains(needle),
            "{needle:?} not in {}",
            warnings[0]
        );
    }
    let map = VoxelMap::parse(&csv);
    assert_eq!(map.rows.len(), 352);
}

/// A crane whose cables share one anchor is a point mass: its translational workspace
/// is meaningful, and it is not told that few points will be feasible.
#[test]
fn point_mass_crane_is_not_warned_generically() {
    let (out, csv) = analyze_ok(&fixture("crane-point-mass.toml"), &[]);
    let warnings = warning_lines(&out.stderr);
    assert_eq!(warnings.len(), 1, "{}", out.stderr);
    assert!(
        warnings[0].contains("point mass") && warnings[0].contains("translational workspace"),
        "{}",
        warnings[0]
    );
    assert!(!out.stderr.contains("few or no"), "{}", out.stderr);
    assert!(!out.stderr.contains("at least 7"), "{}", out.stderr);
    let map = VoxelMap::parse(&csv);
    let feasible = (0..map.rows.len())
        .filter(|&r| map.get(r, "status") == "feasible")
        .count();
    assert!(
        feasible > map.rows.len() / 2,
        "{feasible} of {}",
        map.rows.len()
    );
    // With the centre of mass away from the common anchor the weight has a moment no
    // cable can balance: that is a rigid body again, and told so.
    let (out, _) = analyze_ok(
        &fixture("crane-point-mass.toml"),
        &["--set", "platform.com=[0.0,0.0,-0.1]"],
    );
    out.stderr_has(&["at least 7 cables", "centre of mass"]);
}

/// The README's own-robot config is `configs/minimal.toml`, and analyze runs it.
#[test]
fn minimal_config_runs_and_is_the_one_in_the_readme() {
    let (out, csv) = analyze_ok(&config("minimal.toml"), &[]);
    assert!(warning_lines(&out.stderr).is_empty(), "{}", out.stderr);
    let map = VoxelMap::parse(&csv);
    assert_eq!(map.rows.len(), 343);
    assert_eq!(map.cables(), 8);
    let feasible = (0..343)
        .filter(|&r| map.get(r, "status") == "feasible")
        .count();
    assert!(feasible > 0, "the minimal robot has a workspace");
    let text = std::fs::read_to_string(config("minimal.toml")).unwrap();
    let readme = std::fs::read_to_string(super::common::root().join("README.md")).unwrap();
    assert!(
        readme.contains(&text),
        "README.md shows configs/minimal.toml verbatim"
    );
}

/// The stiffness eigenvalue mixes translations and rotations: the summary says so.
#[test]
fn summary_names_the_units_of_the_stiffness_eigenvalue() {
    let line = paper_run().stderr.lines().last().unwrap_or_default();
    assert!(
        line.contains(
            "smallest stiffness eigenvalue 2.6572e3 (mixed units: N/m for translations, N m/rad for rotations)"
        ),
        "{line}"
    );
}

/// A refined run's share of feasible points is not a share of the workspace: the
/// summary says "of the evaluated points" and gives the volume, which lies between the
/// feasible cells' and the whole box's.
#[test]
fn refine_summary_gives_the_volume_not_a_workspace_fraction() {
    let (out, _) = analyze_ok(
        &config("paper.toml"),
        &[
            "--refine",
            "2",
            "--accel",
            "100,0,0",
            "--set",
            "cable.model=\"rigid\"",
        ],
    );
    let line = out.stderr.lines().last().unwrap_or_default();
    assert!(line.contains("% of the evaluated points)"), "{line}");
    let volume: f64 = line
        .split("workspace volume ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no workspace volume in {line}"));
    assert!(line.contains(" m^3 "), "{line}");
    // The box is 0.6 x 0.6 x 0.6 m; 5 of 343 points are infeasible, all at the box's
    // edge, so the volume is a little below the box's.
    assert!(volume < 0.216 && volume > 0.9 * 0.216, "{volume}");
}
