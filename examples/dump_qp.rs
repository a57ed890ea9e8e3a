//! Writes the tension-distribution problem of every point of a config's grid (first
//! load case) as CSV, for solving the same QPs with other tools (benches/peers.py):
//! `x,y,z,t_min,t_max,w1..w6,W11..W6n` (W column by column).
//!
//!     cargo run --release --example dump_qp -- CONFIG [--set KEY=VALUE]... [--accel AX,AY,AZ] > qp.csv
//!
//! With `--rate` it prints instead the cost of the whole per-point work on the same grid
//! (kinematics, structure matrix, distribution of every load case, the record; no
//! output), one thread, in seconds per point: the fastest of five passes over the grid.

use cdpr_wfw::kinematics::{structure_matrix, Pose};
use cdpr_wfw::workspace::Analysis;
use cdpr_wfw::Config;
use nalgebra::{DMatrix, Vector3};
use std::io::Write;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        eprintln!("usage: dump_qp CONFIG [--set KEY=VALUE]... [--accel AX,AY,AZ] [--rate]");
        std::process::exit(2);
    };
    let (mut sets, mut accel, mut rate) = (Vec::new(), None, false);
    let mut rest = args[1..].iter();
    while let Some(a) = rest.next() {
        match (a.as_str(), rest.as_slice().first()) {
            ("--set", Some(v)) => sets.push(v.clone()),
            ("--accel", Some(v)) => accel = Some(v.clone()),
            ("--rate", _) => {
                rate = true;
                continue;
            }
            _ => {
                eprintln!("error: unexpected argument {a:?}");
                std::process::exit(2);
            }
        }
        rest.next();
    }
    let config = Config::load(path.as_ref(), &sets).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2);
    });
    let mut analysis = Analysis::new(&config);
    if let Some(a) = accel {
        match parse_triple(&a) {
            Ok(v) => {
                analysis =
                    analysis.with_load_cases(vec![cdpr_wfw::config::acceleration_case(v.into())])
            }
            Err(e) => {
                eprintln!("error: --accel: {e}");
                std::process::exit(2);
            }
        }
    }
    let grid = config.grid.clone().expect("the config needs a [grid]");
    if rate {
        let mut ev = analysis.evaluator();
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let start = std::time::Instant::now();
            for i in 0..grid.len() {
                std::hint::black_box(ev.evaluate(grid.point(i)));
            }
            best = best.min(start.elapsed().as_secs_f64() / grid.len() as f64);
        }
        println!("{best:e}");
        return;
    }
    let n = config.cable_count();
    let (mut w_mat, mut geometry) = (DMatrix::zeros(6, n), Vec::new());
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let w = analysis.wrenches[0];
    for i in 0..grid.len() {
        let p = grid.point(i);
        let pose = Pose {
            position: Vector3::from(p),
            rotation: config.orientation,
        };
        if structure_matrix(&config.routes, &pose, &mut w_mat, &mut geometry).is_err() {
            continue;
        }
        let mut row = format!(
            "{},{},{},{},{}",
            p[0], p[1], p[2], config.limits.min, config.limits.max
        );
        for v in w.iter().chain(w_mat.iter()) {
            row.push_str(&format!(",{v}"));
        }
        if writeln!(out, "{row}").is_err() {
            return; // a closed pipe (e.g. `| head`) ends the dump
        }
    }
}

/// `X,Y,Z`: three finite numbers.
fn parse_triple(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>().map_err(|e| format!("{p:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([x, y, z]),
        _ => Err(format!("expected three finite numbers X,Y,Z, got {s:?}")),
    }
}
