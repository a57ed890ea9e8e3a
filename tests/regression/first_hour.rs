//! What a new user typed and was not told about: config problems reported one at a time,
//! type errors in serde's words, a duplicate key without its name, degrees typed as
//! radians and a pulley inside the workspace answered without a hint.

use crate::cli::common::{analyze, config, tempdir};
use std::path::{Path, PathBuf};

/// `configs/paper.toml` with `edit` applied to its text, written into `dir`.
fn paper_edited(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(config("paper.toml")).unwrap();
    let path = dir.join("edited.toml");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// Drops the first line of `text` that starts with `key =`.
fn without_key(text: String, key: &str) -> String {
    let mut dropped = false;
    text.lines()
        .filter(|l| {
            let hit = !dropped && l.trim_start().starts_with(&format!("{key} ="));
            dropped |= hit;
            !hit
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// With `mass`, `tension_max` and `step` all missing only the first was reported.
#[test]
fn every_missing_required_key_is_reported_at_once() {
    let dir = tempdir();
    let path = paper_edited(dir.path(), |t| {
        without_key(without_key(without_key(t, "mass"), "tension_max"), "step")
    });
    let (out, csv) = analyze(&path, &[]);
    assert!(csv.is_none(), "no map from an invalid config");
    out.code(2).stderr_has(&[
        "3 problems",
        "missing field `mass` (a number in kg)",
        "missing field `tension_max` (a number in N)",
        "missing field `step` (a number in m)",
    ]);
}

/// `tension_max = "4000N"` said `invalid type: string "4000N", expected f64`.
#[test]
fn a_string_for_a_number_names_the_unit() {
    let dir = tempdir();
    let path = paper_edited(dir.path(), |t| {
        t.replacen("tension_max = 4000.0", "tension_max = \"4000N\"", 1)
    });
    let (out, _) = analyze(&path, &[]);
    out.code(2).stderr_has(&[
        "cable.tension_max",
        "expected a number in N, got string \"4000N\"",
    ]);
    assert!(!out.stderr.contains("f64"), "{}", out.stderr);
}

/// A key given twice was reported as `duplicate key` without its name.
#[test]
fn a_duplicate_key_is_named() {
    let dir = tempdir();
    let path = paper_edited(dir.path(), |t| {
        t.replacen("mass = 1.0", "mass = 1.0\nmass = 2.0", 1)
    });
    let (out, _) = analyze(&path, &[]);
    out.code(2).stderr_has(&["duplicate key `mass`"]);
}

/// `orientation = [0, 0, 90]` (degrees typed as radians) gave 0 feasible points and no hint.
#[test]
fn angles_above_a_full_turn_are_flagged_as_degrees() {
    let dir = tempdir();
    let path = paper_edited(dir.path(), |t| {
        t.replacen(
            "orientation = [0.0, 0.0, 0.0]",
            "orientation = [0.0, 0.0, 90]",
            1,
        )
    });
    let (out, _) = analyze(&path, &[]);
    out.code(0)
        .stderr_has(&["warning: platform.orientation", "radians", "1.570796 rad"]);
    // A config with sane angles says nothing of the kind.
    let (plain, _) = analyze(&config("paper.toml"), &[]);
    assert!(!plain.stderr.contains("radians"), "{}", plain.stderr);
}

/// A pulley inside the grid's box made 171 points infeasible by tension_min, silently.
#[test]
fn a_pulley_inside_the_grid_is_flagged() {
    let dir = tempdir();
    let path = paper_edited(dir.path(), |t| {
        t.replacen("pulley = [-0.455, 0.540, 0.884]", "pulley = [0, 0, 0.5]", 1)
    });
    let (out, _) = analyze(&path, &[]);
    out.code(0)
        .stderr_has(&["warning: the pulley point of cable(s) P1 lies inside the grid's box"]);
    let (plain, _) = analyze(&config("paper.toml"), &[]);
    assert!(!plain.stderr.contains("pulley point"), "{}", plain.stderr);
}
