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
/// the wrench to 1e-6 of |w| (MODEL.md section 5).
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
            .map(|l| l.split("; recovered").next().unwrap().to_string())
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
