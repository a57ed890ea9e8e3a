//! Shards and merge: the parts of a sharded run merge into the unsharded CSV byte for
//! byte; a missing, duplicated or foreign part is refused, naming it. Also `sweep`.

use super::common::{cdpr, config, tempdir};
use std::path::Path;

fn analyze(dir: &Path, name: &str, extra: &[&str]) -> std::path::PathBuf {
    let out = dir.join(name);
    let mut args = vec![
        "analyze".to_string(),
        config("paper.toml").display().to_string(),
        "--quiet".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    args.extend(["-o".into(), out.display().to_string()]);
    cdpr(&args).code(0);
    out
}

/// Uneven grids (7 x 5 x 3 = 105 points, 105 mod 2 and mod 7... and mod 3 = 0) and 1,
/// 2, 3, 7 parts.
#[test]
fn merged_shards_equal_the_unsharded_run() {
    let dir = tempdir();
    let grid = [
        "--set",
        "grid.y=[-0.3,0.1]",
        "--set",
        "grid.z=[0.2,0.4]",
        "--accel",
        "50,0,0",
    ];
    let full = analyze(dir.path(), "full.csv", &grid);
    let full_bytes = std::fs::read(&full).unwrap();
    for n in [1u32, 2, 3, 7, 16] {
        let mut parts = Vec::new();
        for k in (1..=n).rev() {
            let mut extra = grid.to_vec();
            let shard = format!("{k}/{n}");
            extra.extend(["--shard", &shard]);
            parts.push(
                analyze(dir.path(), &format!("part-{k}-of-{n}.csv"), &extra)
                    .display()
                    .to_string(),
            );
        }
        let merged = dir.path().join(format!("merged-{n}.csv"));
        let mut args = vec!["merge".to_string()];
        args.extend(parts);
        args.extend(["-o".into(), merged.display().to_string()]);
        cdpr(&args).code(0);
        assert_eq!(std::fs::read(&merged).unwrap(), full_bytes, "{n} parts");
    }
}

#[test]
fn merge_refuses_missing_duplicate_and_foreign_parts() {
    let dir = tempdir();
    let d = dir.path();
    let p = |k: u32| {
        analyze(d, &format!("p{k}.csv"), &["--shard", &format!("{k}/3")])
            .display()
            .to_string()
    };
    let (p1, p2, p3) = (p(1), p(2), p(3));
    let out = d.join("m.csv").display().to_string();
    cdpr(["merge", &p1, &p3, "-o", &out])
        .code(2)
        .stderr_has(&["missing shard", "2/3"]);
    cdpr(["merge", &p1, &p2, &p2, &p3, "-o", &out])
        .code(2)
        .stderr_has(&["given twice", "2/3"]);
    let foreign = analyze(
        d,
        "f2.csv",
        &["--shard", "2/3", "--set", "cable.tension_max=3000"],
    )
    .display()
    .to_string();
    cdpr(["merge", &p1, &foreign, &p3, "-o", &out])
        .code(2)
        .stderr_has(&["foreign shard", "f2.csv", "config hash"]);
    // A part without its sidecar.
    let lone = d.join("lone.csv");
    std::fs::copy(&p2, &lone).unwrap();
    cdpr(["merge", &p1, lone.to_str().unwrap(), &p3, "-o", &out])
        .code(2)
        .stderr_has(&["lone.csv", "sidecar"]);
    // A truncated part.
    let text = std::fs::read_to_string(&p2).unwrap();
    let cut: String = text.lines().take(5).map(|l| format!("{l}\n")).collect();
    std::fs::write(&p2, cut).unwrap();
    cdpr(["merge", &p1, &p2, &p3, "-o", &out])
        .code(2)
        .stderr_has(&["p2.csv", "rows"]);
    assert!(
        !Path::new(&out).exists(),
        "no merged file after a refused merge"
    );
}

#[test]
fn shard_needs_an_output_file_and_a_valid_spec() {
    let c = config("paper.toml").display().to_string();
    cdpr(["analyze", &c, "--shard", "1/2"])
        .code(2)
        .stderr_has(&["--shard needs -o"]);
    cdpr(["analyze", &c, "--shard", "3/2", "-o", "x.csv"])
        .code(2)
        .stderr_has(&["K/N"]);
}

/// The sweep's rows agree with separate analyze runs at each magnitude.
#[test]
fn sweep_rows_match_single_runs() {
    let dir = tempdir();
    let c = config("paper.toml").display().to_string();
    let sweep = dir.path().join("sweep.csv");
    cdpr([
        "sweep",
        &c,
        "--accel-along",
        "x",
        "--magnitudes",
        "0,10,100",
        "-o",
        sweep.to_str().unwrap(),
    ])
    .code(0);
    let text = std::fs::read_to_string(&sweep).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 3);
    for (row, a) in rows.iter().zip(["0,0,0", "10,0,0", "100,0,0"]) {
        let summary = dir.path().join("s.json");
        cdpr([
            "analyze",
            &c,
            "--accel",
            a,
            "-o",
            dir.path().join("a.csv").to_str().unwrap(),
            "--summary",
            summary.to_str().unwrap(),
        ])
        .code(0);
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[5], s["feasible"].to_string(), "{row}");
        let max: f64 = f[12].parse().unwrap();
        assert!(
            (max - s["max_tension"]["value"].as_f64().unwrap()).abs() < 1e-9,
            "{row}"
        );
    }
    cdpr(["sweep", &c, "--accel-along", "0,0,0", "--magnitudes", "1"])
        .code(2)
        .stderr_has(&["non-zero"]);
}
