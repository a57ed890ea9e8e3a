//! Options that were silently ignored or printed something meaningless.

use crate::cli::common::{cdpr, cdpr_in, config, tempdir};
use cdpr_wfw::fit::{steps_table, Param, Step};

/// `pose --compare-models` on a rigid cable printed nothing where the comparison goes.
#[test]
fn pose_compare_models_on_a_rigid_cable_is_refused() {
    let paper = config("paper.toml");
    let out = cdpr([
        "pose",
        paper.to_str().unwrap(),
        "--at",
        "0,0,0.4",
        "--compare-models",
        "--set",
        "cable.model=\"rigid\"",
    ]);
    out.code(2)
        .stderr_has(&["--compare-models", "rigid", "cable.model"]);
    // An elastic model still compares.
    let out = cdpr([
        "pose",
        paper.to_str().unwrap(),
        "--at",
        "0,0,0.4",
        "--compare-models",
    ]);
    out.code(0).stdout_has(&["linear - log [um]"]);
}

/// `pose` with a pulley of radius 0 printed a wrap angle (there is no wrap), and its
/// JSON gave the angle in radians under a key without a unit while the table gives
/// degrees.
#[test]
fn pose_radius_zero_prints_no_wrap_angle_and_json_names_the_unit() {
    let paper = config("paper.toml");
    let p = paper.to_str().unwrap();
    let out = cdpr(["pose", p, "--at", "0,0,0.4", "--set", "pulley.radius=0"]);
    out.code(0);
    let rows: Vec<&str> = out
        .stdout
        .lines()
        .filter(|l| l.starts_with('P') && l.contains('('))
        .collect();
    assert_eq!(rows.len(), 8, "{}", out.stdout);
    for row in rows {
        let wrap = row.split_whitespace().nth(2).unwrap();
        assert_eq!(wrap, "-", "a radius-0 pulley has no wrap angle: {row}");
    }
    let json = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["pose", p, "--at", "0,0,0.4", "--json"];
        args.extend_from_slice(extra);
        let out = cdpr(args);
        out.code(0);
        serde_json::from_str(&out.stdout).expect("pose --json is JSON")
    };
    let flat = json(&["--set", "pulley.radius=0"]);
    let wrapped = json(&[]);
    for (v, radius0) in [(&flat, true), (&wrapped, false)] {
        for c in v["cables"].as_array().unwrap() {
            assert!(c.get("wrap_angle").is_none(), "unit-less key in {c}");
            let w = &c["wrap_angle_rad"];
            if radius0 {
                assert!(w.is_null(), "{c}");
            } else {
                let theta = w.as_f64().expect("a wrap angle in radians");
                assert!(theta > 0.0 && theta < std::f64::consts::PI, "{c}");
            }
        }
    }
}

/// `sweep --accel ... --accel-along ...` ignored `--accel` without a word.
#[test]
fn sweep_with_accel_and_accel_along_is_refused() {
    let paper = config("paper.toml");
    let out = cdpr([
        "sweep",
        paper.to_str().unwrap(),
        "--accel",
        "1,0,0",
        "--accel-along",
        "x",
        "--magnitudes",
        "0,10",
        "-o",
        "-",
    ]);
    out.code(2).stderr_has(&["--accel", "--accel-along"]);
    assert!(out.stdout.is_empty(), "nothing written: {}", out.stdout);
}

/// The fit table's columns slid right on a step marked `[removed]` (its name was
/// longer than the column).
#[test]
fn fit_table_stays_aligned_with_long_step_names() {
    let step = |effect: &str, variant: Option<&str>, removed: bool| Step {
        effect: effect.into(),
        variant: variant.map(Into::into),
        parameters: vec![Param::new("p", 1.0, 0.1)],
        rms_before: 2e-3,
        rms_after: 1e-3,
        holdout_rms_before: 2e-3,
        holdout_rms_after: 1e-3,
        delta_bic: -12.5,
        unobservable_directions: 0,
        alternatives: vec![],
        removed: removed.then(|| "no longer needed".to_string()),
        switched: None,
        at_bound: vec![],
        bounded: vec![],
        unseen: vec![],
        undetermined: vec![],
    };
    let steps = [
        step("time_lag", None, false),
        step("pulley_radius", Some("per_pulley"), true),
    ];
    let table = steps_table((3e-3, 3e-3), &steps, (1e-3, 1e-3), "mm", 1e3, false);
    let lines: Vec<&str> = table.lines().take(5).collect();
    assert!(lines[3].contains("[removed]"), "{table}");
    // Every row's held-out column ends at the same character as the header's.
    let end = |line: &str, field: &str| line.find(field).map(|i| i + field.len());
    let header_end = end(lines[0], "held-out mm").unwrap();
    for line in &lines[1..] {
        let fields: Vec<&str> = line.split_whitespace().collect();
        let i = fields.iter().position(|f| f.contains('.')).unwrap();
        // The second number of the row is the held-out RMS.
        let held = fields[i + 1];
        let at = line
            .match_indices(held)
            .nth(if fields[i] == held { 1 } else { 0 });
        let (pos, _) = at.unwrap();
        assert_eq!(pos + held.len(), header_end, "misaligned:\n{table}");
    }
}

/// The minimal config without its `[grid]` table, written to `dir/nogrid.toml`.
fn config_without_grid(dir: &std::path::Path) -> std::path::PathBuf {
    let src = std::fs::read_to_string(config("minimal.toml")).unwrap();
    let cut = src.find("[grid]").expect("minimal.toml has a [grid] table");
    let path = dir.join("nogrid.toml");
    std::fs::write(&path, &src[..cut]).unwrap();
    path
}

/// A config without `[grid]` was a config error (key `grid`) in `analyze` but a
/// free-text usage message without the key in `sweep`.
#[test]
fn sweep_without_a_grid_is_the_config_error_of_analyze() {
    let dir = tempdir();
    let cfg = config_without_grid(dir.path());
    let c = cfg.to_str().unwrap();
    let analyze = cdpr(["analyze", c, "-o", "-", "--quiet"]);
    let sweep = cdpr([
        "sweep",
        c,
        "--accel-along",
        "x",
        "--magnitudes",
        "0,10",
        "-o",
        "-",
    ]);
    for (out, command) in [(&analyze, "analyze"), (&sweep, "sweep")] {
        out.code(2).stderr_has(&[
            "invalid config",
            "1 problem",
            "nogrid.toml: `grid`: ",
            &format!("{command} needs a [grid] table with x, y, z and step"),
        ]);
        assert!(out.stdout.is_empty(), "{command}: {}", out.stdout);
    }
}

/// `simulate` stopped at the first problem of the truth file's `[effects]`, so a
/// file with three mistakes took three runs to fix.
#[test]
fn simulate_reports_every_problem_of_the_truth_file() {
    let dir = tempdir();
    let src = std::fs::read_to_string(config("minimal.toml")).unwrap();
    let truth = format!(
        "{src}\n[effects]\npulley_radius = -0.01\ndrift = {{ Z = 1e-6 }}\npath = \"zigzag\"\n\n[effects.elasticity]\nEA = -5.0\n"
    );
    std::fs::write(dir.path().join("truth.toml"), truth).unwrap();
    let out = cdpr_in(
        dir.path(),
        ["simulate", "truth.toml", "--poses", "5", "-o", "m.csv"],
    );
    out.code(2).stderr_has(&[
        "invalid config truth.toml: 4 problems",
        "`effects.drift`: no cable named \"Z\"",
        "`effects.elasticity.EA`: must be > 0",
        "`effects.pulley_radius`: must be >= 0",
        "`effects.path`: must be \"random\" or \"smooth\"",
    ]);
    assert!(!dir.path().join("m.csv").exists(), "nothing is written");
}

/// Library errors spelled command-line flags (`--set nokey: ...`), so a program
/// using the library showed its users flags they never had; the flag is now added
/// by the binary only.
#[test]
fn library_errors_name_options_without_flag_syntax() {
    let src = std::fs::read_to_string(config("minimal.toml")).unwrap();
    let e =
        cdpr_wfw::Config::from_str_with_sets(&src, "minimal.toml", &["nokey".into()]).unwrap_err();
    let text = e.to_string();
    assert!(!text.contains("--"), "{text}");
    assert!(text.contains("nokey: expected KEY=VALUE"), "{text}");
    assert_eq!(e.exit_code(), 2);
    // The binary still says which flag.
    let out = cdpr([
        "pose",
        config("minimal.toml").to_str().unwrap(),
        "--at",
        "0,0,0.5",
        "--set",
        "nokey",
    ]);
    out.code(2)
        .stderr_has(&["error: --set nokey: expected KEY=VALUE"]);
}
