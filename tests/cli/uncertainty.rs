//! `analyze --uncertainty`: the same bytes whatever the threads and shards, the summary
//! agrees with the rows, and the options refuse what they cannot do.

use super::common::{analyze, analyze_ok, cdpr, config, tempdir, VoxelMap};
use std::path::{Path, PathBuf};

/// A report whose covariance moves every pulley point of the paper robot by `sigma`
/// (independent axes) and holds an encoder offset.
fn report(dir: &Path, sigma: f64) -> PathBuf {
    let mut names: Vec<String> = (1..=8)
        .flat_map(|i| ["x", "y", "z"].map(|a| format!("pulley_position.P{i}.{a}")))
        .collect();
    names.push("length_offset.P1".into());
    let n = names.len();
    let matrix: Vec<Vec<f64>> = (0..n)
        .map(|a| {
            (0..n)
                .map(|b| if a == b { sigma * sigma } else { 0.0 })
                .collect()
        })
        .collect();
    let path = dir.join("report.json");
    let json = serde_json::json!({"covariance": {"parameters": names, "matrix": matrix}});
    std::fs::write(&path, json.to_string()).unwrap();
    path
}

const GRID: [&str; 6] = [
    "--set",
    "grid.step=0.1",
    "--set",
    "cable.tension_max=1500",
    "--samples",
    "16",
];

#[test]
fn rows_do_not_depend_on_threads_or_shards() {
    let dir = tempdir();
    let r = report(dir.path(), 0.01);
    let r = r.to_str().unwrap();
    let mut args: Vec<&str> = GRID.to_vec();
    args.extend(["--uncertainty", r, "--confidence", "0.9"]);
    let run = |out: &str, extra: &[&str]| {
        let path = dir.path().join(out);
        let mut a = vec![
            "analyze".to_string(),
            config("paper.toml").display().to_string(),
        ];
        a.extend(args.iter().chain(extra).map(|s| s.to_string()));
        a.extend(["--quiet".into(), "-o".into(), path.display().to_string()]);
        cdpr(&a).code(0);
        path
    };
    let one = std::fs::read(run("one.csv", &["--threads", "1", "--seed", "11"])).unwrap();
    let two = std::fs::read(run("two.csv", &["--threads", "2", "--seed", "11"])).unwrap();
    assert_eq!(one, two);
    let p1 = run("p1.csv", &["--shard", "1/2", "--seed", "11"]);
    let p2 = run("p2.csv", &["--shard", "2/2", "--seed", "11"]);
    let merged = dir.path().join("merged.csv");
    cdpr([
        "merge",
        p2.to_str().unwrap(),
        p1.to_str().unwrap(),
        "-o",
        merged.to_str().unwrap(),
    ])
    .code(0);
    assert_eq!(std::fs::read(&merged).unwrap(), one);
    // The map is not trivial: some points are feasible but not robustly.
    let map = VoxelMap::parse(&String::from_utf8(one).unwrap());
    let partial = (0..map.rows.len())
        .filter(|&i| map.feasible(i) && map.get(i, "robust") == "false")
        .count();
    assert!(partial > 0);
    // Another seed, other draws.
    let other = std::fs::read(run("other.csv", &["--seed", "12"])).unwrap();
    assert_ne!(other, std::fs::read(dir.path().join("one.csv")).unwrap());
}

#[test]
fn the_summary_counts_the_robust_rows() {
    let dir = tempdir();
    let r = report(dir.path(), 0.01);
    let summary = dir.path().join("summary.json");
    let mut args: Vec<&str> = GRID.to_vec();
    args.extend([
        "--uncertainty",
        r.to_str().unwrap(),
        "--confidence",
        "0.75",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    let (out, csv) = analyze_ok(&config("paper.toml"), &args);
    out.stderr_has(&["robust points", "of the nominal workspace"]);
    let map = VoxelMap::parse(&csv);
    let robust = (0..map.rows.len())
        .filter(|&i| map.get(i, "robust") == "true")
        .count();
    let p_ok = (0..map.rows.len()).all(|i| {
        let p = map.num(i, "p_feasible");
        (0.0..=1.0).contains(&p) && (map.get(i, "robust") == "true") == (p >= 0.75)
    });
    assert!(p_ok);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let u = &s["uncertainty"];
    assert_eq!(u["robust"].as_u64().unwrap() as usize, robust);
    assert_eq!(u["configs"].as_u64(), Some(16));
    assert_eq!(u["held"][0].as_str(), Some("length_offset.P1"));
    let voxel = s["volume"]["voxel"].as_f64().unwrap();
    let vol = u["robust_volume"].as_f64().unwrap();
    assert!((vol - robust as f64 * voxel).abs() <= 1e-12);
    let ratio = u["robust_to_nominal"].as_f64().unwrap();
    let feasible = s["feasible"].as_f64().unwrap();
    assert!((ratio - robust as f64 / feasible).abs() <= 1e-12);
}

#[test]
fn options_refuse_what_they_cannot_do() {
    let dir = tempdir();
    let r = report(dir.path(), 0.001);
    let r = r.to_str().unwrap();
    let c = config("paper.toml");
    let refused: [(&[&str], &[&str]); 7] = [
        (&["--samples", "8"], &["--samples", "--uncertainty"]),
        (&["--uncertainty", r, "--k", "2"], &["--k", "linear"]),
        (
            &[
                "--uncertainty",
                r,
                "--uncertainty-method",
                "linear",
                "--confidence",
                "0.9",
            ],
            &["--confidence", "sampled"],
        ),
        (&["--uncertainty", r, "--refine", "1"], &["--refine"]),
        (
            &["--uncertainty", r, "--samples", "0"],
            &["--samples", "1..="],
        ),
        (
            &["--uncertainty", r, "--confidence", "1.5"],
            &["--confidence", "(0, 1]"],
        ),
        (
            &["--uncertainty", "no-such-report.json"],
            &["no-such-report.json"],
        ),
    ];
    for (extra, says) in refused {
        let (out, _) = analyze(&c, extra);
        assert_ne!(out.code, Some(0), "{extra:?}");
        out.no_panic().stderr_has(says);
    }
    let old = dir.path().join("old.json");
    std::fs::write(&old, r#"{"steps": []}"#).unwrap();
    let (out, _) = analyze(&c, &["--uncertainty", old.to_str().unwrap()]);
    out.no_panic().stderr_has(&["old.json", "covariance"]);
}

#[test]
fn the_linear_method_writes_the_margin_s_worst_case() {
    let dir = tempdir();
    let r = report(dir.path(), 0.002);
    let (out, csv) = analyze_ok(
        &config("paper.toml"),
        &[
            "--set",
            "grid.step=0.1",
            "--set",
            "cable.tension_max=1500",
            "--uncertainty",
            r.to_str().unwrap(),
            "--uncertainty-method",
            "linear",
            "--k",
            "2",
        ],
    );
    out.stderr_has(&["linear", "margin - 2 sigma > 0", "robust points"]);
    let map = VoxelMap::parse(&csv);
    assert!(!map.header.contains(&"p_feasible".to_string()));
    let mut robust = 0;
    for i in 0..map.rows.len() {
        if map.get(i, "robust") == "true" {
            robust += 1;
            assert!(map.feasible(i));
            let (s, w) = (map.num(i, "margin_sigma"), map.num(i, "worst_margin"));
            assert!(s >= 0.0 && w > 0.0, "row {i}: {s} {w}");
        }
    }
    assert!(robust > 0 && robust < map.feasible_count(), "{robust}");
}

/// The binary end to end: simulate, fit with a report, analyze the fitted config under
/// the report's covariance. The geometry's parameters are drawn, the others held.
#[test]
fn a_fit_report_drives_the_analysis() {
    use super::common::fixture;
    let dir = tempdir();
    let d = |f: &str| dir.path().join(f).display().to_string();
    let truth = fixture("fit4-truth.toml").display().to_string();
    let declared = fixture("fit4.toml").display().to_string();
    cdpr([
        "simulate",
        &truth,
        "--poses",
        "300",
        "--seed",
        "5",
        "--noise-length",
        "1e-4",
        "-o",
        &d("meas.csv"),
    ])
    .code(0);
    cdpr([
        "fit",
        &declared,
        &d("meas.csv"),
        "-o",
        &d("fitted.toml"),
        "--report",
        &d("report.json"),
    ])
    .code(0);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d("report.json")).unwrap()).unwrap();
    let cov = &report["covariance"];
    let names = cov["parameters"].as_array().unwrap();
    for (i, se) in cov["stderr"].as_array().unwrap().iter().enumerate() {
        if let Some(se) = se.as_f64() {
            let v = cov["matrix"][i][i].as_f64().unwrap();
            assert!((v.sqrt() - se).abs() <= 1e-12 * se, "{}", names[i]);
        }
    }
    // NB: a 4-cable rigid body gets the equilibrium map, which takes no uncertainty;
    // as a point mass its translational workspace does.
    cdpr([
        "analyze",
        &d("fitted.toml"),
        "--set",
        "platform.motion=\"3T\"",
        "--uncertainty",
        &d("report.json"),
        "--samples",
        "8",
        "--confidence",
        "0.5",
        "--summary",
        &d("summary.json"),
        "-q",
        "-o",
        &d("map.csv"),
    ])
    .code(0);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d("summary.json")).unwrap()).unwrap();
    let u = &s["uncertainty"];
    let drawn: Vec<&str> = u["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let held: Vec<&str> = u["held"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(drawn.contains(&"pulley_radius.radius"), "{drawn:?}");
    assert!(held.contains(&"time_lag.tau"), "{held:?}");
    assert_eq!(drawn.len() + held.len(), names.len());
}
