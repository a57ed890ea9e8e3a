//! Regression against the reference voxel maps in tests/reference/ (listed with their
//! commands in cases.txt): every case is run afresh and compared by `compare`, with
//! each solver method; a deliberately perturbed model must fail the comparison.

use super::common::{cdpr_in, root, tempdir};
use std::path::PathBuf;

/// (name, arguments) of every reference case.
fn cases() -> Vec<(String, Vec<String>)> {
    let text = std::fs::read_to_string(root().join("tests/reference/cases.txt")).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (name, args) = l.split_once('\t').expect("NAME<TAB>ARGS");
            (
                name.to_string(),
                args.split_whitespace().map(String::from).collect(),
            )
        })
        .collect()
}

fn reference(name: &str) -> PathBuf {
    root().join("tests/reference").join(format!("{name}.csv"))
}

/// Runs a case with extra arguments and compares it with its reference; returns the
/// compare outcome.
fn run_and_compare(name: &str, args: &[String], extra: &[&str]) -> super::common::Outcome {
    let dir = tempdir();
    let out = dir.path().join(format!("{name}.csv"));
    let mut all: Vec<String> = args.to_vec();
    all.extend(extra.iter().map(|s| s.to_string()));
    all.extend(["--quiet".into(), "-o".into(), out.display().to_string()]);
    cdpr_in(root(), &all).code(0);
    cdpr_in(
        root(),
        [
            "compare".to_string(),
            reference(name).display().to_string(),
            out.display().to_string(),
            "--tension-tol".into(),
            "1e-6".into(),
            "--rel-tol".into(),
            "1e-9".into(),
        ],
    )
}

#[test]
fn there_are_reference_cases() {
    let cases = cases();
    assert!(cases.len() >= 8, "{cases:?}");
    for (name, _) in &cases {
        assert!(reference(name).is_file(), "missing reference {name}.csv");
    }
}

#[test]
fn every_reference_case_is_reproduced() {
    for (name, args) in cases() {
        let c = run_and_compare(&name, &args, &[]);
        assert_eq!(
            c.code,
            Some(0),
            "{name} differs from its reference:\n{}",
            c.stdout
        );
    }
}

/// Every solver method reproduces the references (made with the default, `auto`):
/// feasibility identical, tensions within 1e-6 N (the agreement the default rests on).
#[test]
fn every_reference_case_is_reproduced_by_every_solver_method() {
    for method in ["clarabel", "nullspace"] {
        for (name, args) in cases() {
            let c = run_and_compare(&name, &args, &["--solver", method]);
            assert_eq!(c.code, Some(0), "{name} with {method}:\n{}", c.stdout);
        }
    }
}

/// A 1 mm change of pulley radius is a regression `compare` must catch.
#[test]
fn a_perturbed_model_fails_the_comparison() {
    let (name, args) = cases()
        .into_iter()
        .find(|(n, _)| n == "paper-x100")
        .unwrap();
    let c = run_and_compare(&name, &args, &["--set", "pulley.radius=0.031"]);
    assert_eq!(c.code, Some(1), "{}", c.stdout);
    assert!(c.stdout.contains("FAIL"), "{}", c.stdout);
}
