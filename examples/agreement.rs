//! Agreement of the exact null-space method with clarabel on random poses and load
//! cases: the evidence behind the default solver method.
//!
//!     cargo run --release --example agreement -- [N] CONFIG...
//!
//! For each config, N random platform positions inside its grid box with random load
//! cases: an acceleration of random direction whose magnitude is log-uniform between
//! 0.1 m/s^2 and 2 t_max / m (so that light, heavy and impossible loads all occur, with
//! upper bounds active), and an angular acceleration of up to that magnitude per metre;
//! solved by both methods. Prints the
//! counts of agreeing verdicts, disagreements, uncertified exact solves, clarabel
//! errors, the largest tension difference and the time per solve of each method.

use cdpr_wfw::distribution::{Outcome, SolverMethod, SolverSettings, TensionDistributor};
use cdpr_wfw::kinematics::{structure_matrix, Pose};
use cdpr_wfw::wrench::{required_wrench, LoadCase};
use cdpr_wfw::Config;
use nalgebra::{DMatrix, Vector3};
use rayon::prelude::*;
use std::time::Instant;

/// SplitMix64: a small, seeded generator, enough for sampling test inputs.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

#[derive(Default)]
struct Tally {
    cases: u64,
    feasible: u64,
    infeasible: u64,
    invalid_pose: u64,
    verdict_disagreements: u64,
    tension_disagreements: u64,
    uncertified: u64,
    clarabel_errors: u64,
    max_abs_diff: f64,
    max_rel_diff: f64,
    clarabel_seconds: f64,
    exact_seconds: f64,
}

impl Tally {
    fn merge(mut self, o: Tally) -> Tally {
        self.cases += o.cases;
        self.feasible += o.feasible;
        self.infeasible += o.infeasible;
        self.invalid_pose += o.invalid_pose;
        self.verdict_disagreements += o.verdict_disagreements;
        self.tension_disagreements += o.tension_disagreements;
        self.uncertified += o.uncertified;
        self.clarabel_errors += o.clarabel_errors;
        self.max_abs_diff = self.max_abs_diff.max(o.max_abs_diff);
        self.max_rel_diff = self.max_rel_diff.max(o.max_rel_diff);
        self.clarabel_seconds += o.clarabel_seconds;
        self.exact_seconds += o.exact_seconds;
        self
    }
}

fn run(config: &Config, n: u64) -> Tally {
    let grid = config
        .grid
        .clone()
        .expect("the config needs a [grid] for its box");
    let hi: Vec<f64> = (0..3)
        .map(|a| grid.coordinate(a, grid.counts[a] - 1))
        .collect();
    let a_max = 2.0 * config.limits.max / config.platform.mass;
    let chunks = 64u64;
    (0..chunks)
        .into_par_iter()
        .map(|chunk| {
            let mut rng = Rng(0x5EED ^ (chunk + 1).wrapping_mul(0x9E37_79B9));
            let cables = config.cable_count();
            let settings = |method| SolverSettings {
                method,
                ..config.solver.clone()
            };
            let mut clarabel =
                TensionDistributor::new(cables, config.limits, settings(SolverMethod::Clarabel));
            let mut exact =
                TensionDistributor::new(cables, config.limits, settings(SolverMethod::Nullspace));
            let (mut tc, mut te) = (vec![0.0; cables], vec![0.0; cables]);
            let mut w_mat = DMatrix::zeros(6, cables);
            let mut geometry = Vec::new();
            let mut tally = Tally::default();
            let count = n / chunks + u64::from(chunk < n % chunks);
            for _ in 0..count {
                let position = Vector3::new(
                    rng.range(grid.lo[0], hi[0]),
                    rng.range(grid.lo[1], hi[1]),
                    rng.range(grid.lo[2], hi[2]),
                );
                let pose = Pose {
                    position,
                    rotation: config.orientation,
                };
                tally.cases += 1;
                if structure_matrix(&config.routes, &pose, &mut w_mat, &mut geometry).is_err() {
                    tally.invalid_pose += 1;
                    continue;
                }
                let magnitude = 0.1 * (a_max / 0.1).powf(rng.next());
                let direction = loop {
                    let v = Vector3::new(
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                    );
                    if v.norm() > 0.1 && v.norm() <= 1.0 {
                        break v.normalize();
                    }
                };
                let mut case = LoadCase::acceleration("random", magnitude * direction);
                let spin = magnitude * rng.next();
                case.angular_acceleration = Vector3::new(
                    rng.range(-spin, spin),
                    rng.range(-spin, spin),
                    rng.range(-spin, spin),
                );
                let w = required_wrench(
                    &config.platform,
                    &config.orientation,
                    &config.gravity,
                    &case,
                );
                let t0 = Instant::now();
                let sc = clarabel.solve(&w_mat, &w, &mut tc);
                let t1 = Instant::now();
                let se = exact.solve(&w_mat, &w, &mut te);
                let t2 = Instant::now();
                tally.clarabel_seconds += (t1 - t0).as_secs_f64();
                tally.exact_seconds += (t2 - t1).as_secs_f64();
                if matches!(se.outcome, Outcome::SolverError(_)) {
                    tally.uncertified += 1;
                    continue;
                }
                if matches!(sc.outcome, Outcome::SolverError(_)) {
                    tally.clarabel_errors += 1;
                    continue;
                }
                if sc.outcome != se.outcome {
                    tally.verdict_disagreements += 1;
                    eprintln!(
                        "verdict differs at {position:?}, case {case:?}: clarabel {:?}, exact {:?}",
                        sc.outcome, se.outcome
                    );
                    continue;
                }
                match sc.outcome {
                    Outcome::Feasible => {
                        tally.feasible += 1;
                        let mut bad = false;
                        for (a, b) in tc.iter().zip(&te) {
                            let d = (a - b).abs();
                            let scale = a.abs().max(b.abs());
                            tally.max_abs_diff = tally.max_abs_diff.max(d);
                            if scale > 1.0 {
                                tally.max_rel_diff = tally.max_rel_diff.max(d / scale);
                            }
                            bad |= d > 1e-6f64.max(1e-6 * scale);
                        }
                        if bad {
                            tally.tension_disagreements += 1;
                            eprintln!(
                                "tensions differ at {position:?}: clarabel {tc:?}, exact {te:?}"
                            );
                        }
                    }
                    _ => tally.infeasible += 1,
                }
            }
            tally
        })
        .reduce(Tally::default, Tally::merge)
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let n = match args.first().and_then(|a| a.parse::<u64>().ok()) {
        Some(n) => {
            args.remove(0);
            n
        }
        None => 100_000,
    };
    if args.is_empty() {
        eprintln!("usage: agreement [N] CONFIG...");
        std::process::exit(2);
    }
    println!("| robot | cases | feasible | infeasible | invalid pose | verdicts differ | tensions differ | exact uncertified | clarabel errors | max |dt| (N) | max rel dt | clarabel us/solve | exact us/solve | ratio |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for path in &args {
        let config = match Config::load(path.as_ref(), &[]) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(2);
            }
        };
        let t = run(&config, n);
        let solved = (t.cases - t.invalid_pose) as f64;
        let (c_us, e_us) = (
            1e6 * t.clarabel_seconds / solved,
            1e6 * t.exact_seconds / solved,
        );
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2e} | {:.2e} | {:.1} | {:.2} | {:.0}x |",
            config.name.as_deref().unwrap_or(path),
            t.cases,
            t.feasible,
            t.infeasible,
            t.invalid_pose,
            t.verdict_disagreements,
            t.tension_disagreements,
            t.uncertified,
            t.clarabel_errors,
            t.max_abs_diff,
            t.max_rel_diff,
            c_us,
            e_us,
            c_us / e_us
        );
    }
}
