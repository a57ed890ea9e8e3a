//! Inputs accepted that should have been refused, and messages that mislead.

use crate::cli::common::{analyze, analyze_ok, cdpr, fixture, simulate, tempdir, Outcome};
use std::path::{Path, PathBuf};

/// `tests/fixtures/small.toml` with `edit` applied to its text, written into `dir`.
fn small_with(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(fixture("small.toml")).unwrap();
    let path = dir.join("edited.toml");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// Runs `analyze` on `config` and asserts a config refusal naming every needle.
#[track_caller]
fn refused(config: &Path, extra: &[&str], needles: &[&str]) -> Outcome {
    let (out, csv) = analyze(config, extra);
    out.code(2).stderr_has(needles);
    assert!(csv.is_none(), "an output file was written");
    out
}

/// A three-value range in the file was read as its first two values.
#[test]
fn too_long_grid_range_in_the_file_is_refused() {
    let dir = tempdir();
    let cfg = small_with(dir.path(), |t| {
        t.replace("x = [-0.3, 0.3]", "x = [-0.3, 0.0, 0.3]")
    });
    refused(
        &cfg,
        &[],
        &["edited.toml:68", "`grid.x`", "invalid length 3", "length 2"],
    );
}

/// A pulley point of four values was accepted with the fourth dropped.
#[test]
fn too_long_pulley_point_in_the_file_is_refused() {
    let dir = tempdir();
    let cfg = small_with(dir.path(), |t| {
        t.replace(
            "pulley = [0.540, -0.455, 0.072]",
            "pulley = [0.540, -0.455, 0.072, 7.0]",
        )
    });
    refused(
        &cfg,
        &[],
        &[
            "edited.toml:56",
            "`cables[7].pulley`",
            "invalid length 4",
            "length 3",
        ],
    );
}

/// Every other fixed-length array of the schema is checked the same way.
#[test]
fn too_long_arrays_anywhere_in_the_file_are_refused() {
    let cases: [(&str, &str, &str); 6] = [
        (
            "gravity = [0.0, 0.0, -9.81]",
            "gravity = [0.0, 0.0, -9.81, 1.0]",
            "`gravity`",
        ),
        (
            "inertia = [0.011267, 0.011267, 0.011267]",
            "inertia = [[0.011267, 0, 0, 0], [0, 0.011267, 0], [0, 0, 0.011267]]",
            "`platform.inertia`",
        ),
        (
            "axis = [0.0, 0.0, 1.0]",
            "axis = [0.0, 0.0, 1.0, 0.0]",
            "`pulley.axis`",
        ),
        (
            "anchor = [-0.13, 0.13, -0.13]",
            "anchor = [-0.13, 0.13, -0.13, 1.0]",
            "`cables[0].anchor`",
        ),
        (
            "acceleration = [100.0, 0.0, 0.0]",
            "acceleration = [100.0, 0.0, 0.0]\nwrench = [0, 0, 0, 0, 0, 0, 1]",
            "`load_cases[0].wrench`",
        ),
        ("step = 0.3", "step = [0.3, 0.3, 0.3, 0.3]", "`grid.step`"),
    ];
    for (from, to, key) in cases {
        let dir = tempdir();
        let cfg = small_with(dir.path(), |t| t.replacen(from, to, 1));
        refused(&cfg, &[], &[key]);
    }
}

/// An unknown key was the only problem reported: the value errors of the same file
/// were hidden ("1 problem").
#[test]
fn unknown_key_does_not_hide_value_errors() {
    let dir = tempdir();
    let text = std::fs::read_to_string(fixture("many-errors.toml")).unwrap();
    let cfg = dir.path().join("unknown-and-values.toml");
    std::fs::write(
        &cfg,
        text.replace("mass = -1.0", "mass = -1.0\nmasss = 2.0"),
    )
    .unwrap();
    refused(
        &cfg,
        &[],
        &[
            "5 problems",
            "unknown-and-values.toml:8: `platform.masss`: unknown field",
            "unknown-and-values.toml:7: `platform.mass`: must be > 0",
            "`cable.tension_max`",
            "`cables[1].axis`",
            "`grid.step`",
        ],
    );
}

/// A step of 1e-12 reported the saturated integer 18446744073709551615 as its count.
#[test]
fn tiny_grid_step_reports_the_real_point_count() {
    let out = refused(
        &fixture("small.toml"),
        &["--set", "grid.step=1e-12"],
        &["about 2.16e35 points", "600000000001 x"],
    );
    assert!(
        !out.stderr.contains("18446744073709551615"),
        "{}",
        out.stderr
    );
}

/// A step of 1e-300 printed a number of some 300 digits.
#[test]
fn subnormal_grid_step_gives_a_short_message() {
    let out = refused(
        &fixture("small.toml"),
        &["--set", "grid.step=1e-300"],
        &["more than the limit"],
    );
    assert!(
        out.stderr.len() < 400,
        "{} bytes: {}",
        out.stderr.len(),
        out.stderr
    );
}

/// `grid.step = 2e15` escaped the 1e15 rule that every other number obeys.
#[test]
fn huge_grid_step_obeys_the_magnitude_limit() {
    refused(
        &fixture("small.toml"),
        &["--set", "grid.step=2e15"],
        &["`grid.step`", "at most 1e15"],
    );
}

/// `--set cable.tension_min=5000` blamed the file's `tension_max` line without saying
/// that the conflicting value came from `--set`.
#[test]
fn tension_conflict_from_set_names_the_set_value() {
    refused(
        &fixture("small.toml"),
        &["--set", "cable.tension_min=5000"],
        &[
            "`cable.tension_min`",
            "tension_max (4000",
            "(value from --set)",
        ],
    );
}

/// `axis = [0, 0, 1e-300]` was refused as "not non-zero": its norm underflowed.
#[test]
fn tiny_non_zero_axis_is_a_direction() {
    let (_, plain) = analyze_ok(&fixture("small.toml"), &[]);
    let (_, tiny) = analyze_ok(
        &fixture("small.toml"),
        &["--set", "pulley.axis=[0,0,1e-300]"],
    );
    assert_eq!(
        plain, tiny,
        "the axis [0, 0, 1e-300] is the direction [0, 0, 1]"
    );
}

/// 200k load cases on one point did not finish in 120 s: duplicate names were searched
/// for by a scan of every earlier name.
#[test]
fn many_load_cases_are_checked_in_linear_time() {
    let dir = tempdir();
    let cfg = small_with(dir.path(), |t| {
        let mut s = t.split("[[load_cases]]").next().unwrap().to_string();
        for i in 0..200_000 {
            s.push_str(&format!(
                "[[load_cases]]\nname = \"c{i}\"\nacceleration = [0.0, 0.0, {}]\n",
                (i % 100) as f64 / 10.0
            ));
        }
        s + "[grid]\nx = [0.0, 0.0]\ny = [0.0, 0.0]\nz = [0.4, 0.4]\nstep = 0.1\n"
    });
    let out = dir.path().join("out.csv");
    let started = std::time::Instant::now();
    let status = assert_cmd::Command::cargo_bin("cdpr-wfw")
        .unwrap()
        .args([
            "analyze".as_ref(),
            cfg.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ])
        .timeout(std::time::Duration::from_secs(60))
        .output()
        .unwrap()
        .status;
    assert!(
        status.success(),
        "{status:?} after {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

/// Runs `analyze --shard k/2` for k = 1, 2 and the unsharded run of `config` in `dir`;
/// returns the two parts and the unsharded CSV's path.
fn two_parts(dir: &Path, config: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let part = |k: u32| dir.join(format!("p{k}.csv"));
    for k in 1..=2 {
        let shard = format!("{k}/2");
        cdpr([
            "analyze".as_ref(),
            config.as_os_str(),
            "--shard".as_ref(),
            shard.as_ref(),
            "-o".as_ref(),
            part(k).as_os_str(),
        ])
        .code(0);
    }
    let all = dir.join("all.csv");
    cdpr([
        "analyze".as_ref(),
        config.as_os_str(),
        "-o".as_ref(),
        all.as_os_str(),
    ])
    .code(0);
    (part(1), part(2), all)
}

/// Runs `merge p1 p2 -o dir/merged.csv`.
fn merge(dir: &Path, p1: &Path, p2: &Path) -> (Outcome, PathBuf) {
    let merged = dir.join("merged.csv");
    let out = cdpr([
        "merge".as_ref(),
        p1.as_os_str(),
        p2.as_os_str(),
        "-o".as_ref(),
        merged.as_os_str(),
    ]);
    (out, merged)
}

/// A load-case name holding a newline made valid parts "incomplete": merge counted
/// lines, not CSV records.
#[test]
fn merge_counts_csv_records_not_lines() {
    let dir = tempdir();
    let cfg = small_with(dir.path(), |t| {
        t.replace("name = \"x100\"", "name = \"x\\n100\"")
    });
    let (p1, p2, all) = two_parts(dir.path(), &cfg);
    let (out, merged) = merge(dir.path(), &p1, &p2);
    out.code(0);
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(&all).unwrap(),
        "the merged parts are the unsharded run, byte for byte"
    );
}

/// Two data rows of a part swapped: merge accepted the part and wrote the rows out of
/// grid order.
#[test]
fn merge_refuses_reordered_rows() {
    let dir = tempdir();
    let (p1, p2, _) = two_parts(dir.path(), &fixture("small.toml"));
    let text = std::fs::read_to_string(&p1).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.swap(1, 2);
    std::fs::write(&p1, lines.join("\n") + "\n").unwrap();
    let (out, merged) = merge(dir.path(), &p1, &p2);
    out.code(2).stderr_has(&["p1.csv", "checksum", "reordered"]);
    assert!(!merged.exists(), "nothing is written");
}

/// A number changed in a part: merge accepted it as the analysis's answer.
#[test]
fn merge_refuses_edited_rows() {
    let dir = tempdir();
    let (p1, p2, _) = two_parts(dir.path(), &fixture("small.toml"));
    let text = std::fs::read_to_string(&p2).unwrap();
    let edited = text.replacen(",true,feasible,", ",false,feasible,", 1);
    assert_ne!(edited, text, "the part has a feasible row to edit");
    std::fs::write(&p2, edited).unwrap();
    let (out, merged) = merge(dir.path(), &p1, &p2);
    out.code(2).stderr_has(&["p2.csv", "checksum", "edited"]);
    assert!(!merged.exists(), "nothing is written");
}

/// Runs `fit configs/paper.toml MEAS` on a measurement file holding `text`, with a
/// time limit (the old code could run for minutes).
fn fit_on(dir: &Path, text: &str) -> Outcome {
    let meas = dir.join("meas.csv");
    std::fs::write(&meas, text).unwrap();
    let output = assert_cmd::Command::cargo_bin("cdpr-wfw")
        .unwrap()
        .arg("fit")
        .arg(crate::cli::common::config("paper.toml"))
        .arg(&meas)
        .timeout(std::time::Duration::from_secs(60))
        .output()
        .unwrap();
    Outcome {
        code: output.status.code(),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
    }
}

/// A measurement file with two `x` columns was read from the first, silently; the
/// other readers refuse a repeated column.
#[test]
fn fit_refuses_a_duplicate_column() {
    let dir = tempdir();
    let out = fit_on(
        dir.path(),
        "x,y,z,x,l1,l2,l3,l4,l5,l6,l7,l8\n0,0,0.4,9,1,1,1,1,1,1,1,1\n",
    );
    out.code(2)
        .stderr_has(&["meas.csv:1", "column `x`", "twice", "fields 1 and 4"]);
}

/// A file without `l3` was reported as a problem with `l8`.
#[test]
fn fit_names_the_missing_length_column() {
    let dir = tempdir();
    let out = fit_on(
        dir.path(),
        "x,y,z,l1,l2,l4,l5,l6,l7,l8\n0,0,0.4,1,1,1,1,1,1,1\n",
    );
    out.code(2)
        .stderr_has(&["meas.csv:1", "column `l3`", "missing"]);
    assert!(!out.stderr.contains("`l8`"), "{}", out.stderr);
}

/// 10^6 samples took 5.3 GB and printed nothing for 5 minutes: past the documented
/// limit, fit refuses at once and says how to subsample.
#[test]
fn fit_refuses_more_samples_than_its_limit() {
    let dir = tempdir();
    let n = cdpr_wfw::fit::measurements::MAX_FIT_SAMPLES + 1;
    let mut text = String::from("x,y,z,l1,l2,l3,l4,l5,l6,l7,l8\n");
    for i in 0..n {
        text.push_str(&format!("0,0,{},1,1,1,1,1,1,1,1\n", 0.3 + 1e-6 * i as f64));
    }
    let out = fit_on(dir.path(), &text);
    out.code(2)
        .stderr_has(&[&format!("{n} samples"), "limit", "subsample"]);
}

/// The DMA truth of the README's example, without creep.
const DMA_TRUTH: &str = "frequency = 1.0\nsample_length = 0.2\ndiameter = 0.006\n\
    complex_modulus = 100e9\nphase_deg = 7.0\nforce_mean = 1500.0\nforce_amplitude = 1000.0\n\
    duration = 20.0\nsample_rate = 50.0\n";

/// Writes `truth` and runs `simulate-dma` on it into `dir/dma.csv`.
fn simulate_dma(dir: &Path, truth: &str) -> (Outcome, PathBuf) {
    let truth_path = dir.join("truth.toml");
    std::fs::write(&truth_path, truth).unwrap();
    let csv = dir.join("dma.csv");
    let out = cdpr([
        "simulate-dma".as_ref(),
        truth_path.as_os_str(),
        "--seed".as_ref(),
        "3".as_ref(),
        "--noise-force".as_ref(),
        "1".as_ref(),
        "-o".as_ref(),
        csv.as_os_str(),
    ]);
    (out, csv)
}

/// Runs `dma SERIES --frequency F` with the README's sample length and diameter.
fn dma(series: &Path, frequency: &str) -> Outcome {
    cdpr([
        "dma".as_ref(),
        series.as_os_str(),
        "--frequency".as_ref(),
        frequency.as_ref(),
        "--sample-length".as_ref(),
        "0.2".as_ref(),
        "--diameter".as_ref(),
        "0.006".as_ref(),
    ])
}

/// A series whose times are all 0 gave "± NaN" and nulls in the JSON, exit 0.
#[test]
fn dma_refuses_times_that_do_not_increase() {
    let dir = tempdir();
    let (sim, csv) = simulate_dma(dir.path(), DMA_TRUTH);
    sim.code(0);
    let text = std::fs::read_to_string(&csv).unwrap();
    let zeroed: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| match (i, l.split_once(',')) {
            (0, _) | (_, None) => format!("{l}\n"),
            (_, Some((_, rest))) => format!("0,{rest}\n"),
        })
        .collect();
    std::fs::write(&csv, zeroed).unwrap();
    let out = dma(&csv, "1");
    out.code(2)
        .stderr_has(&["dma.csv", "column `time`", "increase"]);
    assert!(!out.stdout.contains("NaN") && !out.stderr.contains("NaN"));
}

/// `--frequency 1e6` on 50 samples a second gave E' = -5.9e11 Pa and delta = 180°.
#[test]
fn dma_refuses_a_frequency_above_the_nyquist_limit() {
    let dir = tempdir();
    let (sim, csv) = simulate_dma(dir.path(), DMA_TRUTH);
    sim.code(0);
    dma(&csv, "1e6")
        .code(2)
        .stderr_has(&["--frequency", "Nyquist limit of 25.0000 Hz", "dma.csv"]);
    // Below the limit the series is still fitted.
    dma(&csv, "1").code(0);
}

/// `simulate-dma` with `phase_deg = 200` wrote a series no cable can give.
#[test]
fn simulate_dma_refuses_a_phase_outside_0_to_90_degrees() {
    for phase in ["200", "-5", "90"] {
        let dir = tempdir();
        let truth = DMA_TRUTH.replace("phase_deg = 7.0", &format!("phase_deg = {phase}"));
        let (out, csv) = simulate_dma(dir.path(), &truth);
        out.code(2).stderr_has(&["phase_deg", "[0, 90)", phase]);
        assert!(!csv.exists(), "phase {phase}: a series was written");
    }
}

/// `sweep --magnitudes 1e308` escaped the 1e15 rule of the config and wrote a row.
#[test]
fn sweep_magnitudes_obey_the_magnitude_limit() {
    let dir = tempdir();
    let out_csv = dir.path().join("sweep.csv");
    let out = cdpr([
        "sweep".as_ref(),
        fixture("small.toml").as_os_str(),
        "--accel-along".as_ref(),
        "x".as_ref(),
        "--magnitudes".as_ref(),
        "0,1e308".as_ref(),
        "-o".as_ref(),
        out_csv.as_os_str(),
    ]);
    out.code(2).stderr_has(&["--magnitudes", "1e308", "1e15"]);
    assert!(!out_csv.exists(), "no sweep is written");
}

/// `plot --frame` drew a 3-cable config over an 8-cable map.
#[test]
fn plot_refuses_a_frame_of_another_robot() {
    let dir = tempdir();
    let three = small_with(dir.path(), |t| {
        let cables: Vec<&str> = t.split("[[cables]]").collect();
        let cases = &t[t.find("[[load_cases]]").unwrap()..];
        let mut s = cables[0].to_string();
        for c in &cables[1..4] {
            s.push_str("[[cables]]");
            s.push_str(c);
        }
        s + cases
    });
    let (_, map) = analyze_ok(&fixture("small.toml"), &[]);
    let map_path = dir.path().join("map.csv");
    std::fs::write(&map_path, map).unwrap();
    let png = dir.path().join("pic.png");
    let out = cdpr([
        "plot".as_ref(),
        map_path.as_os_str(),
        "-o".as_ref(),
        png.as_os_str(),
        "--frame".as_ref(),
        three.as_os_str(),
    ]);
    out.code(2).stderr_has(&[
        "--frame edited.toml",
        "3 cables (P1, P2, P3)",
        "map.csv has 8 (t1..t8)",
    ]);
    assert!(!png.exists(), "no picture is drawn");
}

/// Runs `fit CONFIG MEAS --report r.json -o f.toml EXTRA`; returns the outcome, the
/// report and the fitted config's path.
fn fit_report(
    dir: &Path,
    config: &Path,
    meas: &Path,
    extra: &[&str],
) -> (Outcome, serde_json::Value, PathBuf) {
    let json = dir.join("r.json");
    let fitted = dir.join("f.toml");
    let mut args: Vec<std::ffi::OsString> = vec![
        "fit".into(),
        config.into(),
        meas.into(),
        "--report".into(),
        json.clone().into(),
        "-o".into(),
        fitted.clone().into(),
    ];
    args.extend(extra.iter().map(Into::into));
    let out = cdpr(args);
    out.code(0);
    let r = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    (out, r, fitted)
}

/// Each length column of `csv` made relative to its first reading.
fn relative_lengths(csv: &str) -> String {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let mut out = header.join(",") + "\n";
    for r in &rows {
        let vals: Vec<String> = (0..r.len())
            .map(|j| {
                if header[j].starts_with('l') {
                    format!("{}", r[j] - rows[0][j])
                } else {
                    format!("{}", r[j])
                }
            })
            .collect();
        out.push_str(&(vals.join(",") + "\n"));
    }
    out
}

/// Readings of a relative encoder (starting at 0, going negative) were refused with
/// `length must be > 0`.
#[test]
fn fit_accepts_relative_encoder_readings() {
    let dir = tempdir();
    let meas = simulate(dir.path(), "fit4-truth.toml", 200, 5);
    let rel = relative_lengths(&std::fs::read_to_string(&meas).unwrap());
    assert!(rel.contains(",-"), "some readings are negative");
    std::fs::write(&meas, rel).unwrap();
    let (_, r, fitted) = fit_report(dir.path(), &fixture("fit4.toml"), &meas, &[]);
    assert_eq!(r["relative_encoders"], true);
    assert!(r["encoder_zero"]["C1"]["value"].as_f64().is_some(), "{}", r);
    analyze_ok(&fitted, &[]);
}

/// Every fifth row was held out by default: on a time series its neighbours are in the
/// training set, so the held-out error matched the training error and protected against
/// nothing. The default is now the last 20 % in time.
#[test]
fn fit_holds_out_the_end_of_a_time_series_by_default() {
    let dir = tempdir();
    let meas = simulate(dir.path(), "fit4-truth.toml", 200, 5);
    let (_, r, _) = fit_report(dir.path(), &fixture("fit4.toml"), &meas, &[]);
    assert_eq!(r["holdout"], "last:0.2", "{}", r["holdout"]);
}

/// The printed table's last row was the last step taken, which a backward pass could
/// have removed: it is now the final model.
#[test]
fn fit_table_ends_with_the_final_model() {
    let dir = tempdir();
    let meas = simulate(dir.path(), "fit4-truth.toml", 300, 5);
    let (out, r, _) = fit_report(dir.path(), &fixture("fit4.toml"), &meas, &[]);
    let last = out
        .stderr
        .lines()
        .take_while(|l| !l.starts_with("  ") && !l.starts_with("unexplained"))
        .last()
        .unwrap();
    assert!(last.starts_with("final"), "{}", out.stderr);
    let hold: f64 = last.split_whitespace().nth(2).unwrap().parse().unwrap();
    let expected = r["final"]["holdout_rms"].as_f64().unwrap() * 1e3;
    assert!((hold - expected).abs() < 1e-3, "{hold} vs {expected}");
}

/// Readings that do not follow the pose were fitted with a length scale of -1 and an
/// offset of the cable's length, and the fitted config carried impossible values; the
/// scale is now bounded and a model that no longer depends on the pose is refused.
#[test]
fn fit_keeps_no_parameter_outside_its_physical_bounds() {
    let dir = tempdir();
    let meas = simulate(dir.path(), "fit4-truth.toml", 200, 5);
    let text = std::fs::read_to_string(&meas).unwrap();
    // Lengths replaced by constants (plus a small pattern): no pose dependence.
    let flat: String = text
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == 0 {
                return l.to_string() + "\n";
            }
            let v: Vec<String> = l
                .split(',')
                .enumerate()
                .map(|(j, x)| {
                    if j >= 7 {
                        format!("{}", 9.0 + 1e-4 * ((k + j) % 3) as f64)
                    } else {
                        x.to_string()
                    }
                })
                .collect();
            v.join(",") + "\n"
        })
        .collect();
    std::fs::write(&meas, flat).unwrap();
    let (_, r, fitted) = fit_report(dir.path(), &fixture("fit4.toml"), &meas, &[]);
    for s in r["steps"].as_array().unwrap() {
        if s["effect"] == "length_scale" {
            for (_, p) in s["parameters"].as_object().unwrap() {
                let v = p["value"].as_f64().unwrap();
                assert!(v.abs() <= 0.05 + 1e-12, "scale {v}");
            }
        }
        if s["effect"] == "elasticity" {
            assert!(s["parameters"]["EA"]["value"].as_f64().unwrap() > 0.0);
        }
    }
    analyze_ok(&fitted, &[]);
}

/// A planar robot's pulley was moved out of the wall plane, which its in-plane motion
/// cannot see; it is now left where it was declared and reported as unseen.
#[test]
fn fit_does_not_move_a_planar_robots_pulley_out_of_its_plane() {
    let dir = tempdir();
    // Random in-plane poses; pulley A truly 1 cm along x and 2 cm off the plane.
    let pulleys = [
        [-0.99, 0.02, 2.0],
        [1.0, 0.0, 2.0],
        [-0.5, 0.0, 2.2],
        [0.5, 0.0, 2.2],
    ];
    let mut csv = String::from("x,y,z,l1,l2,l3,l4\n");
    for k in 0..300 {
        let u = |a: u64| ((k as u64 * a + 17) % 1000) as f64 / 1000.0;
        let (x, z) = (-0.4 + 0.8 * u(389), 0.6 + 0.8 * u(631));
        let l: Vec<String> = pulleys
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let d = ((p[0] - x).powi(2) + p[1] * p[1] + (p[2] - z).powi(2)).sqrt();
                format!("{}", d + 1e-4 * (u(97 + 13 * i as u64) - 0.5))
            })
            .collect();
        csv.push_str(&format!("{x},0,{z},{}\n", l.join(",")));
    }
    let meas = dir.path().join("meas.csv");
    std::fs::write(&meas, csv).unwrap();
    let (_, r, fitted) = fit_report(dir.path(), &fixture("planar4.toml"), &meas, &[]);
    let step = r["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["effect"] == "pulley_position")
        .expect("pulley_position found");
    for c in ["A", "B", "C", "D"] {
        assert_eq!(step["parameters"][format!("{c}.y")]["value"], 0.0, "{step}");
        assert!(step["parameters"][format!("{c}.y")]["stderr"].is_null());
    }
    // Each out-of-plane coordinate is either left out before the fit (planar motion,
    // said once in the report's `left_out`) or found unseen by it.
    let unseen = step["unseen"].as_array().unwrap();
    for c in ["A", "B", "C", "D"] {
        let left_out = step["parameters"][format!("{c}.y")]["left_out"] == true;
        let named = unseen
            .iter()
            .any(|u| u == &format!("pulley_position.{c}.y"));
        assert!(
            left_out != named,
            "{c}.y: left out {left_out}, unseen {named}: {step}"
        );
    }
    assert!(
        r["left_out"]
            .as_str()
            .unwrap()
            .contains("pulley_position.*.y"),
        "{r}"
    );
    let text = std::fs::read_to_string(&fitted).unwrap();
    let back = cdpr_wfw::Config::from_str_with_sets(&text, "f.toml", &[]).unwrap();
    assert!(back.routes.iter().all(|r| r.pulley.point.y == 0.0));
}
