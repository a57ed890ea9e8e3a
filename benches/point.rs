//! Per-point costs on the paper robot (rigid cable, one load case, 100 m/s^2 along X):
//! kinematics and structure matrix (with the cable lengths, and without them as a rigid
//! cable's grid needs it), each tension-distribution method, and the whole per-point
//! work of the grid evaluation; and the interference checks of one pose (8 cables, 28
//! pairs, a box platform) alone and as part of the per-point work.

use cdpr_wfw::distribution::{SolverMethod, SolverSettings, TensionDistributor};
use cdpr_wfw::kinematics::{structure_matrix, structure_matrix_only, Pose};
use cdpr_wfw::workspace::Analysis;
use cdpr_wfw::Config;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, Vector3};
use std::hint::black_box;

fn paper(method: &str) -> Config {
    paper_with(method, "")
}

/// The paper robot with `extra` TOML appended (for the interference tables).
fn paper_with(method: &str, extra: &str) -> Config {
    let sets = [
        "cable.model=rigid".to_string(),
        format!("solver.method=\"{method}\""),
    ];
    let mut src = std::fs::read_to_string("configs/paper.toml").expect("configs/paper.toml");
    src.push_str(extra);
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

/// Every cable pair checked, and the cables against the 0.26 m cube platform.
const INTERFERENCE: &str = "
[interference]
cable_cable = true
[platform.shape]
box = [0.26, 0.26, 0.26]
";

/// As [`INTERFERENCE`], with a box obstacle below the platform's workspace centre.
const OBSTACLE: &str = "
[[obstacles]]
name = \"shelf\"
centre = [0.35, 0.3, 0.3]
size = [0.08, 0.08, 0.08]
";

fn bench_interference(c: &mut Criterion) {
    let config = paper_with("auto", INTERFERENCE);
    let n = config.cable_count();
    let mut w_mat = DMatrix::zeros(6, n);
    let poses: Vec<(Pose, Vec<_>)> = POSITIONS
        .iter()
        .map(|p| {
            let mut geometry = Vec::new();
            let pose = Pose {
                position: Vector3::from(*p),
                rotation: config.orientation,
            };
            structure_matrix(&config.routes, &pose, &mut w_mat, &mut geometry).unwrap();
            (pose, geometry)
        })
        .collect();
    for (name, extra) in [
        (
            "interference/cable_cable",
            "[interference]\ncable_cable = true\n".to_string(),
        ),
        ("interference/check", INTERFERENCE.to_string()),
        (
            "interference/check+obstacle",
            format!("{INTERFERENCE}{OBSTACLE}"),
        ),
    ] {
        let config = paper_with("auto", &extra);
        let checks = &config.interference;
        assert_eq!(checks.pairs().len(), 28);
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                let (pose, geometry) = &poses[k];
                black_box(checks.check(pose, geometry, true));
            })
        });
    }
    for (name, extra) in [
        ("point/auto+interference", INTERFERENCE.to_string()),
        (
            "point/auto+interference+obstacle",
            format!("{INTERFERENCE}{OBSTACLE}"),
        ),
    ] {
        let config = paper_with("auto", &extra);
        let analysis = Analysis::new(&config).with_cable_distance(true);
        let mut ev = analysis.evaluator();
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % POSITIONS.len();
                black_box(ev.evaluate(POSITIONS[k]));
            })
        });
    }
}

criterion_group!(benches, bench, bench_interference);
criterion_main!(benches);
