//! Wrong numbers with exit 0: tolerances, certified answers, determinism.

use crate::cli::common::{cdpr, config, tempdir};
use cdpr_wfw::distribution::{Outcome, SolverMethod, SolverSettings, TensionDistributor};
use cdpr_wfw::kinematics::{structure_matrix_only, Pose};
use cdpr_wfw::wrench::{required_wrench, LoadCase};
use cdpr_wfw::Config;
use nalgebra::{DMatrix, DVector, Vector3, Vector6};
use std::path::Path;

/// The paper robot with `--set` overrides, its structure matrix at (0, 0, 0.4) and the
/// wrench of 10 m/s^2 along X (F = m (10, 0, 9.81)).
fn paper_centre(sets: &[&str]) -> (Config, DMatrix<f64>, Vector6<f64>) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let config = Config::load(&config("paper.toml"), &sets).unwrap();
    let pose = Pose {
        position: Vector3::new(0.0, 0.0, 0.4),
        rotation: config.orientation,
    };
    let mut w_mat = DMatrix::zeros(6, config.cable_count());
    structure_matrix_only(&config.routes, &pose, &mut w_mat).unwrap();
    let case = LoadCase::acceleration("x10", Vector3::new(10.0, 0.0, 0.0));
    let w = required_wrench(
        &config.platform,
        &config.orientation,
        &config.gravity,
        &case,
    );
    (config, w_mat, w)
}

/// The tensions of every method, asserted feasible, within the limits and balancing
/// the wrench to 1e-6 of |w| (docs/model.md section 5).
#[track_caller]
fn balanced_tensions(sets: &[&str]) -> Vec<(SolverMethod, Vec<f64>)> {
    let (config, w_mat, w) = paper_centre(sets);
    SolverMethod::ALL
        .into_iter()
        .map(|method| {
            let settings = SolverSettings {
                method,
                ..config.solver.clone()
            };
            let mut d = TensionDistributor::new(config.cable_count(), config.limits, settings);
            let mut t = vec![0.0; config.cable_count()];
            let s = d.solve(&w_mat, &w, &mut t);
            assert_eq!(s.outcome, Outcome::Feasible, "{sets:?} {method:?}");
            let r =
                &w_mat * DVector::from_column_slice(&t) - DVector::from_column_slice(w.as_slice());
            assert!(
                r.amax() <= 1e-6 * w.amax(),
                "{sets:?} {method:?}: |Wt - w| = {} of |w| = {}, t = {t:?}",
                r.amax(),
                w.amax()
            );
            let (lo, hi) = (config.limits.min, config.limits.max);
            assert!(t.iter().all(|&x| lo <= x && x <= hi), "{t:?}");
            (method, t)
        })
        .collect()
}

/// A `tension_max` far above every tension must not change them: tolerances taken
/// from it (1e-9 tension_max: 100 N at 1e11) rounded all eight tensions to 0 and
/// still reported "wrench-feasible". Also a platform of 1.7e-8 kg, whose wrench is
/// below the old absolute floor of the residual check: by homogeneity of the QP its
/// tensions are the 1 kg tensions times 1.7e-8.
#[test]
fn large_tension_max_keeps_wrench_balance() {
    let reference = balanced_tensions(&[]);
    let close = |a: &[f64], b: &[f64], scale: f64| {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-6 * scale)
    };
    for tmax in ["1e9", "1e11", "1e13", "1e15"] {
        let set = format!("cable.tension_max={tmax}");
        for ((method, t), (_, t0)) in balanced_tensions(&[&set]).iter().zip(&reference) {
            assert!(
                close(t, t0, 10.0),
                "{tmax} {method:?}: {t:?} against {t0:?}"
            );
        }
    }
    let tiny = balanced_tensions(&["platform.mass=1.7e-8", "cable.tension_max=2800"]);
    for ((method, t), (_, t0)) in tiny.iter().zip(&reference) {
        let scaled: Vec<f64> = t0.iter().map(|x| x * 1.7e-8).collect();
        assert!(
            close(t, &scaled, 1.7e-7),
            "{method:?}: {t:?} against {scaled:?}"
        );
    }

    // The command of the report: the printed tensions are those at the shipped limit.
    let tensions = |tmax: &str| {
        let out = cdpr([
            "pose",
            config("paper.toml").to_str().unwrap(),
            "--set",
            &format!("cable.tension_max={tmax}"),
            "--at",
            "0,0,0.4",
        ]);
        out.code(0);
        out.stdout
            .lines()
            .filter(|l| l.contains("tensions [N]"))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    let shipped = tensions("4000");
    assert_eq!(shipped.len(), 4, "{shipped:?}");
    for tmax in ["1e9", "1e11"] {
        assert_eq!(tensions(tmax), shipped, "tension_max = {tmax}");
    }
}

/// The paper robot with every platform anchor at the centre: the moment rows of W
/// vanish, the exact method cannot certify (rank 3), and every point goes through
/// clarabel (`clarabel_fallback`).
fn concurrent_anchor_config(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(config("paper.toml")).unwrap();
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("anchor = ") {
                "anchor = [0.0, 0.0, 0.0]"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.join("concurrent.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// One reused clarabel solver per thread kept the equilibration of the first point
/// it saw: answers depended on the schedule (runs, threads and shards gave different
/// last digits, and summaries named different cables).
#[test]
fn clarabel_fallback_output_independent_of_threads_and_shards() {
    let dir = tempdir();
    let d = dir.path();
    let cfg = concurrent_anchor_config(d);
    let run = |name: &str, extra: &[&str]| {
        let out = d.join(name);
        let mut args = vec![
            "analyze".to_string(),
            cfg.display().to_string(),
            "-o".into(),
            out.display().to_string(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        let o = cdpr(&args);
        o.code(0);
        // The summary without its timing: what it says about the workspace.
        let summary = o
            .stderr
            .lines()
            .find(|l| l.contains("points, "))
            .map(|l| l.split(" settled by").next().unwrap().to_string())
            .unwrap_or_else(|| panic!("no summary:\n{}", o.stderr));
        (std::fs::read(&out).unwrap(), summary)
    };
    let (one, one_summary) = run("one.csv", &["--threads", "1"]);
    let text = String::from_utf8_lossy(&one);
    assert!(
        text.lines()
            .skip(1)
            .all(|l| l.contains("clarabel_fallback")),
        "every point should need clarabel"
    );
    for k in 0..3 {
        let (two, summary) = run(&format!("two-{k}.csv"), &["--threads", "2"]);
        assert!(two == one, "run {k} with 2 threads differs from 1 thread");
        assert_eq!(summary, one_summary, "run {k}");
    }
    let mut args = vec!["merge".to_string()];
    for k in 1..=3 {
        let name = format!("part-{k}.csv");
        run(&name, &["--threads", "2", "--shard", &format!("{k}/3")]);
        args.push(d.join(name).display().to_string());
    }
    let merged = d.join("merged.csv");
    args.extend(["-o".into(), merged.display().to_string()]);
    cdpr(&args).code(0);
    assert!(
        std::fs::read(&merged).unwrap() == one,
        "3 shards merged differ from the unsharded run"
    );
}

/// Runs `simulate-dma` on `truth` (seed 1, 1 N and 0.2 um of noise) and `dma` on the
/// series at `frequency` with the sample of the README (0.2 m, 6 mm); returns the report.
fn dma_report(dir: &Path, truth: &str, frequency: &str) -> serde_json::Value {
    let truth_path = dir.join("truth.toml");
    std::fs::write(&truth_path, truth).unwrap();
    let csv = dir.join("dma.csv");
    let report = dir.join("dma.json");
    let p = |p: &Path| p.display().to_string();
    cdpr([
        "simulate-dma",
        &p(&truth_path),
        "--seed",
        "1",
        "--noise-force",
        "1",
        "--noise-elongation",
        "2e-7",
        "-o",
        &p(&csv),
    ])
    .code(0);
    let o = cdpr([
        "dma",
        &p(&csv),
        "--frequency",
        frequency,
        "--sample-length",
        "0.2",
        "--diameter",
        "0.006",
        "--report",
        &p(&report),
    ]);
    o.code(0);
    eprintln!("{}", o.stderr);
    serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap()
}

/// At 0.1 Hz a log creep `c ln(1 + t/t0)` with t0 = 30 s (three periods) was fitted with
/// t0 fixed at one period (10 s): the misfit leaked into the sinusoid and gave
/// delta = 8.23 deg for a truth of 7.95 deg, with `unexplained` not reported. t0 is now
/// fitted: delta = 7.955 +- 0.006 deg, t0 = 30.02 +- 0.02 s.
#[test]
fn dma_log_creep_fits_t0_at_0_1_hz() {
    let dir = tempdir();
    let truth = "frequency = 0.1\nsample_length = 0.2\ndiameter = 0.006\n\
        complex_modulus = 93.456e9\nphase_deg = 7.95\nforce_mean = 1500.0\n\
        force_amplitude = 1000.0\nduration = 200.0\nsample_rate = 10.0\n\
        drift_log = 1.2e-4\ndrift_log_t0 = 30.0\n";
    let r = dma_report(dir.path(), truth, "0.1");
    let phase = r["final"]["phase_deg"].as_f64().unwrap();
    let sphase = r["final"]["stderr"]["phase_deg"].as_f64().unwrap();
    assert!(
        (phase - 7.95).abs() < 3.0 * sphase && sphase < 0.02,
        "delta = {phase} +- {sphase} deg, truth 7.95"
    );
    let step = &r["steps"][0];
    assert_eq!(step["effect"], "drift");
    assert_eq!(step["variant"], "log");
    let t0 = &step["parameters"]["t0"];
    let (v, s) = (
        t0["value"].as_f64().unwrap(),
        t0["stderr"].as_f64().unwrap(),
    );
    assert!((v - 30.0).abs() < 3.0 * s, "t0 = {v} +- {s}, truth 30");
    assert_eq!(r["unexplained"], false, "{}", r["evidence"]);
}
