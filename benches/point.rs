//! Per-point costs on the paper robot (rigid cable, one load case, 100 m/s^2 along X):
//! kinematics and structure matrix (with the cable lengths, and without them as a rigid
//! cable's grid needs it), each tension-distribution method, and the whole per-point
//! work of the grid evaluation, and the capacity margin (8 and 12 cables, and what it
//! adds to a point).

use cdpr_wfw::distribution::{SolverMethod, SolverSettings, TensionDistributor};
use cdpr_wfw::kinematics::{structure_matrix, structure_matrix_only, Pose};
use cdpr_wfw::margin::MarginEvaluator;
use cdpr_wfw::workspace::Analysis;
use cdpr_wfw::Config;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, Vector3};
use std::hint::black_box;

fn paper(method: &str) -> Config {
    let sets = [
        "cable.model=rigid".to_string(),
        format!("solver.method=\"{method}\""),
    ];
    let src = std::fs::read_to_string("configs/paper.toml").expect("configs/paper.toml");
    Config::from_str_with_overrides(&src, "configs/paper.toml", &sets, Some([100.0, 0.0, 0.0]))
        .expect("configs/paper.toml")
}

/// A few positions spread over the paper grid, so no branch predictor learns one.
const POSITIONS: [[f64; 3]; 4] = [
    [0.1, -0.05, 0.35],
    [-0.2, 0.15, 0.55],
    [0.25, 0.2, 0.15],
    [0.0, 0.0, 0.4],
];

fn bench(c: &mut Criterion) {
    let config = paper("auto");
    let analysis = Analysis::new(&config);
    let n = config.cable_count();
    let mut w_mat = DMatrix::zeros(6, n);
    let mut geometry = Vec::with_capacity(n);
    let mut k = 0;
    c.bench_function("kinematics+structure_matrix", |b| {
        b.iter(|| {
            k = (k + 1) % POSITIONS.len();
            let pose = Pose {
                position: Vector3::from(POSITIONS[k]),
                rotation: config.orientation,
            };
            structure_matrix(&config.routes, &pose, &mut w_mat, &mut geometry).unwrap();
            black_box(&w_mat);
        })
    });

    let mut k = 0;
    c.bench_function("kinematics+structure_matrix_only", |b| {
        b.iter(|| {
            k = (k + 1) % POSITIONS.len();
            let pose = Pose {
                position: Vector3::from(POSITIONS[k]),
                rotation: config.orientation,
            };
            structure_matrix_only(&config.routes, &pose, &mut w_mat).unwrap();
            black_box(&w_mat);
        })
    });

    let matrices: Vec<DMatrix<f64>> = POSITIONS
        .iter()
        .map(|p| {
            let mut m = DMatrix::zeros(6, n);
            let pose = Pose {
                position: Vector3::from(*p),
                rotation: config.orientation,
            };
            structure_matrix(&config.routes, &pose, &mut m, &mut geometry).unwrap();
            m
        })
        .collect();
    let w = analysis.wrenches[0];
    for method in [
        SolverMethod::Nullspace,
        SolverMethod::Auto,
        SolverMethod::Clarabel,
    ] {
        let settings = SolverSettings {
            method,
            ..config.solver.clone()
        };
        let mut d = TensionDistributor::new(n, config.limits, settings);
        let mut t = vec![0.0; n];
        let mut k = 0;
        c.bench_function(&format!("distribution/{}", method.name()), |b| {
            b.iter(|| {
                k = (k + 1) % matrices.len();
                black_box(d.solve(&matrices[k], &w, &mut t));
            })
        });
    }

    // The capacity margin: 8 cables (C(8, 5) = 56 facet pairs), and a 12-cable robot
    // (C(12, 5) = 792) made of the paper's columns and four more, to see how it grows.
    let mut margin = MarginEvaluator::default();
    let mut k = 0;
    c.bench_function("margin/8_cables", |b| {
        b.iter(|| {
            k = (k + 1) % matrices.len();
            black_box(
                margin
                    .margin(&matrices[k], &config.limits, 1.0, &[w])
                    .unwrap(),
            );
        })
    });
    let twelve: Vec<DMatrix<f64>> = matrices
        .iter()
        .map(|m| {
            DMatrix::from_fn(6, 12, |r, c| {
                if c < 8 {
                    m[(r, c)]
                } else {
                    // A mirrored copy of four columns, rotated: independent of the rest.
                    let j = (c - 8) * 2;
                    -m[((r + 1) % 6, j)]
                }
            })
        })
        .collect();
    let mut k = 0;
    c.bench_function("margin/12_cables", |b| {
        b.iter(|| {
            k = (k + 1) % twelve.len();
            black_box(
                margin
                    .margin(&twelve[k], &config.limits, 1.0, &[w])
                    .unwrap(),
            );
        })
    });
    let with_margin = Analysis::new(&config).with_margin(true);
    let mut ev = with_margin.evaluator();
    let mut k = 0;
    c.bench_function("point/auto+margin", |b| {
        b.iter(|| {
            k = (k + 1) % POSITIONS.len();
            black_box(ev.evaluate(POSITIONS[k]));
        })
    });

    for method in ["auto", "clarabel"] {
        let config = paper(method);
        let analysis = Analysis::new(&config);
        let mut ev = analysis.evaluator();
        let mut k = 0;
        c.bench_function(&format!("point/{method}"), |b| {
            b.iter(|| {
                k = (k + 1) % POSITIONS.len();
                black_box(ev.evaluate(POSITIONS[k]));
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
