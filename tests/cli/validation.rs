//! Bad input is refused with exit code 2 and a message naming the file, the key, the
//! line where the file has it, what was wrong and what is expected.

use super::common::{analyze, cdpr, config, fixture, tempdir, Outcome};

/// Runs `analyze` on a fixture and asserts exit 2 with every needle on stderr.
#[track_caller]
fn refused(name: &str, needles: &[&str]) -> Outcome {
    let (out, csv) = analyze(&fixture(name), &[]);
    out.code(2).stderr_has(needles).stderr_has(&[name]);
    assert!(csv.is_none(), "{name}: an output file was written");
    out
}

/// Runs `analyze configs/paper.toml EXTRA...` and asserts exit 2 with every needle.
#[track_caller]
fn paper_refused(extra: &[&str], needles: &[&str]) -> Outcome {
    let (out, csv) = analyze(&config("paper.toml"), extra);
    out.code(2).stderr_has(needles);
    assert!(csv.is_none(), "{extra:?}: an output file was written");
    out
}

#[test]
fn unknown_top_level_key() {
    refused(
        "unknown-top.toml",
        &[
            "unknown-top.toml:3",
            "`colour`",
            "expected one of",
            "`platform`",
        ],
    );
}

#[test]
fn unknown_key_in_a_table() {
    refused(
        "unknown-in-table.toml",
        &[
            "unknown-in-table.toml:8",
            "`masss`",
            "expected one of",
            "`mass`",
        ],
    );
}

/// The message should give the full dotted key, not only the last segment.
#[test]
fn unknown_key_in_a_table_names_the_dotted_key() {
    refused("unknown-in-table.toml", &["platform.masss"]);
}

#[test]
fn no_cables() {
    refused("no-cables.toml", &["`cables`", "at least one"]);
}

#[test]
fn tension_min_not_below_tension_max() {
    refused(
        "tension-order.toml",
        &[
            "tension-order.toml:13",
            "`cable.tension_max`",
            "greater than tension_min",
            "5000",
        ],
    );
}

#[test]
fn nan_is_not_a_number_we_take() {
    refused(
        "nan.toml",
        &["nan.toml:7", "`platform.mass`", "finite", "NaN"],
    );
}

#[test]
fn inf_is_not_a_number_we_take() {
    refused(
        "inf.toml",
        &["inf.toml:13", "`cable.tension_max`", "finite", "inf"],
    );
}

#[test]
fn zero_pulley_axis() {
    refused(
        "zero-axis.toml",
        &["zero-axis.toml:23", "`cables[0].axis`", "non-zero"],
    );
}

#[test]
fn zero_step() {
    refused(
        "step-zero.toml",
        &["step-zero.toml:71", "`grid.step`", "> 0"],
    );
}

#[test]
fn negative_step() {
    refused(
        "step-negative.toml",
        &["step-negative.toml:71", "`grid.step`", "> 0", "-0.1"],
    );
}

#[test]
fn lower_bound_above_upper_bound() {
    refused(
        "lo-above-hi.toml",
        &["lo-above-hi.toml:70", "`grid.z`", "0.7", "above", "0.1"],
    );
}

/// The message gives the point count, so the user sees how far off the step is.
#[test]
fn absurd_grid_gives_the_point_count() {
    refused(
        "absurd-grid.toml",
        &[
            "absurd-grid.toml:67",
            "`grid`",
            "1000030000300001 points",
            "100001 x 100001 x 100001",
            "coarser step",
        ],
    );
}

#[test]
fn several_problems_are_reported_at_once() {
    let out = refused(
        "many-errors.toml",
        &[
            "4 problems",
            "many-errors.toml:7: `platform.mass`",
            "many-errors.toml:13: `cable.tension_max`",
            "many-errors.toml:28: `cables[1].axis`",
            "many-errors.toml:72: `grid.step`",
        ],
    );
    let issues = out
        .stderr
        .lines()
        .filter(|l| {
            l.split_once("many-errors.toml:")
                .is_some_and(|(_, rest)| rest.starts_with(|c: char| c.is_ascii_digit()))
        })
        .count();
    assert_eq!(issues, 4, "{}", out.stderr);
}

#[test]
fn wrong_type_names_the_key() {
    refused(
        "mass-string.toml",
        &[
            "mass-string.toml:7",
            "platform.mass",
            "expected a number in kg, got string",
        ],
    );
}

#[test]
fn wrong_array_length_names_the_key() {
    refused(
        "short-array.toml",
        &["short-array.toml:22", "cables[0].anchor", "length 3"],
    );
}

#[test]
fn missing_config_file() {
    let dir = tempdir();
    let missing = dir.path().join("nosuch.toml");
    let out = cdpr(["analyze", missing.to_str().unwrap(), "-o", "-"]);
    out.code(2).stderr_has(&["nosuch.toml", "cannot read"]);
    assert_eq!(out.stdout, "", "nothing on standard output");
}

#[test]
fn output_in_a_missing_directory() {
    let dir = tempdir();
    let out_path = dir.path().join("nosuch").join("out.csv");
    let out = cdpr([
        "analyze",
        config("paper.toml").to_str().unwrap(),
        "-o",
        out_path.to_str().unwrap(),
    ]);
    out.code(2)
        .stderr_has(&["cannot write output", "nosuch", "out.csv"]);
    assert!(!out_path.exists());
}

#[test]
fn output_that_is_a_directory() {
    let dir = tempdir();
    let out = cdpr([
        "analyze",
        config("paper.toml").to_str().unwrap(),
        "-o",
        dir.path().to_str().unwrap(),
    ]);
    out.code(2).stderr_has(&[
        "cannot write output",
        dir.path().to_str().unwrap(),
        "directory",
    ]);
    assert!(dir.path().is_dir());
    assert!(super::common::listing(dir.path()).is_empty());
}

#[test]
fn set_of_an_unknown_key_in_a_table() {
    paper_refused(
        &["--set", "grid.stepp=0.05"],
        &["grid.stepp", "`stepp`", "expected one of", "`step`"],
    );
}

#[test]
fn set_of_an_unknown_table() {
    paper_refused(
        &["--set", "nosuch.key=1"],
        &["nosuch.key", "`nosuch`", "expected one of", "`grid`"],
    );
}

#[test]
fn set_of_a_cable_that_does_not_exist() {
    paper_refused(
        &["--set", "cables.P9.radius=0"],
        &["cables.P9.radius", "P9"],
    );
}

#[test]
fn set_without_equals_sign() {
    paper_refused(
        &["--set", "grid.step"],
        &["--set grid.step", "expected KEY=VALUE"],
    );
}

/// A value out of range coming from `--set` is named as such.
#[test]
fn set_of_an_invalid_value() {
    paper_refused(
        &["--set", "grid.step=0"],
        &["`grid.step`", "> 0", "value from --set"],
    );
}

#[test]
fn set_of_a_value_of_the_wrong_type_says_what_is_expected() {
    paper_refused(&["--set", "grid.step=abc"], &["grid.step", "number"]);
}

#[test]
fn accel_with_two_numbers() {
    paper_refused(&["--accel", "1,2"], &["--accel", "three", "\"1,2\""]);
}

#[test]
fn accel_that_is_not_a_number() {
    paper_refused(
        &["--accel", "1,x,2"],
        &["--accel", "\"x\"", "finite number"],
    );
}

#[test]
fn accel_that_is_not_finite() {
    paper_refused(&["--accel", "nan,0,0"], &["--accel", "finite"]);
}

#[test]
fn zero_threads() {
    paper_refused(&["--threads", "0"], &["--threads", "at least 1"]);
}
