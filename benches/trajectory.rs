//! A trajectory sample against an `analyze` point on the paper robot (log cable model,
//! one load case, 100 m/s^2 along X): the same positions, each distribution's sample
//! (Newton-Euler wrench, verdict, tensions, commanded lengths, cable speeds).

use cdpr_wfw::distribution::Distribution;
use cdpr_wfw::trajectory::{analysis_for, Sample, Settings, TrajectoryEvaluator};
use cdpr_wfw::workspace::Analysis;
use cdpr_wfw::Config;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use std::hint::black_box;

/// A few positions spread over the paper grid, so no branch predictor learns one.
const POSITIONS: [[f64; 3]; 4] = [
    [0.1, -0.05, 0.35],
    [-0.2, 0.15, 0.55],
    [0.25, 0.2, 0.15],
    [0.0, 0.0, 0.4],
];

fn bench(c: &mut Criterion) {
    let src = std::fs::read_to_string("configs/paper.toml").expect("configs/paper.toml");
    let config =
        Config::from_str_with_overrides(&src, "configs/paper.toml", &[], Some([100.0, 0.0, 0.0]))
            .expect("configs/paper.toml");
    let analysis = Analysis::new(&config);
    let mut ev = analysis.evaluator();
    let mut k = 0;
    c.bench_function("analyze_point", |b| {
        b.iter(|| {
            k = (k + 1) % POSITIONS.len();
            black_box(ev.evaluate(POSITIONS[k]));
        })
    });
    let samples: Vec<Sample> = POSITIONS
        .iter()
        .map(|p| Sample {
            time: 0.0,
            position: Vector3::from(*p),
            rpy: [0.0; 3],
            velocity: Vector3::new(0.0, 0.3, 0.0),
            acceleration: Vector3::new(100.0, 0.0, 0.0),
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
            rpy_rate: [0.0; 3],
            rpy_acceleration: [0.0; 3],
        })
        .collect();
    for d in [
        Distribution::MinNorm,
        Distribution::Weighted,
        Distribution::MinMax,
        Distribution::ImprovedClosedForm,
        Distribution::Dykstra,
    ] {
        let settings = Settings {
            distribution: d,
            ..Settings::default()
        };
        let analysis = analysis_for(&config, &settings).unwrap();
        let mut ev = TrajectoryEvaluator::new(&config, &analysis, &settings).unwrap();
        let mut k = 0;
        c.bench_function(&format!("trajectory_sample_{}", d.name()), |b| {
            b.iter(|| {
                k = (k + 1) % samples.len();
                black_box(ev.evaluate(&samples[k]));
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
