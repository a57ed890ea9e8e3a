//! Per-point costs on the paper robot (rigid cable, one load case, 100 m/s^2 along X):
//! kinematics and structure matrix (with the cable lengths, and without them as a rigid
//! cable's grid needs it), each tension-distribution method, and the whole per-point
//! work of the grid evaluation; the interference checks of one pose (8 cables, 28
//! pairs, a box platform) alone and as part of the per-point work; and the capacity
//! margin (8 and 12 cables, and what it adds to a point); every point of the paper grid
//! under the rigid cable and under the catenary.

use cdpr_wfw::distribution::{SolverMethod, SolverSettings, TensionDistributor};
use cdpr_wfw::kinematics::{structure_matrix, structure_matrix_only, Pose};
use cdpr_wfw::margin::MarginEvaluator;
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

/// The paper robot (rigid cable, its own four load cases) over its grid of 343 points,
/// at its fixed orientation, over a 3 x 3 roll-pitch set of +-5 degrees under
/// `require = "all"` (which stops at a position's first failing orientation) and
/// `"any"` (which evaluates all nine), and the nine orientations evaluated one by one:
/// the set's cost per point against the sum of its orientations'.
fn orientation_set(c: &mut Criterion) {
    let src = std::fs::read_to_string("configs/paper.toml").expect("configs/paper.toml");
    let free: String = src
        .lines()
        .filter(|l| !l.starts_with("orientation = "))
        .map(|l| format!("{l}\n"))
        .collect();
    let sets = ["cable.model=rigid".to_string()];
    let one = Config::from_str_with_sets(&src, "paper.toml", &sets).expect("paper.toml");
    let grid = one.grid.clone().expect("the paper grid");
    let points: Vec<[f64; 3]> = (0..grid.len()).map(|i| grid.point(i)).collect();
    let with_set = |require: &str| {
        let text = format!(
            "{free}\n[orientation_set]\nroll = [-0.0873, 0.0, 0.0873]\npitch = [-0.0873, 0.0, 0.0873]\nrequire = \"{require}\"\n"
        );
        Config::from_str_with_sets(&text, "paper.toml", &sets).expect("set")
    };
    let (all, any) = (with_set("all"), with_set("any"));
    for (name, config) in [
        ("orientation_set/1", &one),
        ("orientation_set/9-all", &all),
        ("orientation_set/9-any", &any),
    ] {
        let analysis = Analysis::new(config);
        let mut ev = analysis.evaluator();
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % points.len();
                black_box(ev.evaluate(points[k]));
            })
        });
    }
    let rotations = all.orientation_set.as_ref().expect("set").rotations.clone();
    let analysis = Analysis::new(&one);
    let mut ev = analysis.evaluator();
    let mut k = 0;
    c.bench_function("orientation_set/9-one-by-one", |b| {
        b.iter(|| {
            k = (k + 1) % points.len();
            for r in &rotations {
                black_box(ev.evaluate_at(points[k], r));
            }
        })
    });
}

/// The paper robot (rigid cable, its own four load cases) over its grid with the
/// largest-tilt search about x and about the cone of horizontal axes, against the plain
/// evaluation (`orientation_set/1`).
fn largest_tilt(c: &mut Criterion) {
    use cdpr_wfw::workspace::TiltAxis;
    let sets = ["cable.model=rigid".to_string()];
    let config = Config::load("configs/paper.toml".as_ref(), &sets).expect("paper.toml");
    let grid = config.grid.clone().expect("the paper grid");
    let points: Vec<[f64; 3]> = (0..grid.len()).map(|i| grid.point(i)).collect();
    for axis in [TiltAxis::Roll, TiltAxis::Cone] {
        let analysis = Analysis::new(&config).with_largest_tilt(Some(axis));
        let mut ev = analysis.evaluator();
        let mut k = 0;
        c.bench_function(&format!("largest_tilt/{}", axis.name()), |b| {
            b.iter(|| {
                k = (k + 1) % points.len();
                black_box(ev.evaluate(points[k]));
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

/// The paper config as shipped (log cable, four load cases): one point, and one point
/// with 64 parameter draws of `analyze --uncertainty` (2 mm on every pulley coordinate
/// and 1 mm on the radius); each draw is evaluated for its verdict only.
fn uncertainty(c: &mut Criterion) {
    use cdpr_wfw::uncertainty::{Method, Uncertainty};
    use cdpr_wfw::workspace::Robustness;
    let config = Config::load("configs/paper.toml".as_ref(), &[]).expect("paper.toml");
    let grid = config.grid.clone().expect("the paper grid");
    let points: Vec<[f64; 3]> = (0..grid.len()).map(|i| grid.point(i)).collect();
    let mut names: Vec<String> = (1..=8)
        .flat_map(|i| ["x", "y", "z"].map(|a| format!("pulley_position.P{i}.{a}")))
        .collect();
    names.push("pulley_radius.radius".into());
    let n = names.len();
    let matrix: Vec<Vec<f64>> = (0..n)
        .map(|a| {
            (0..n)
                .map(|b| match (a == b, a < 24) {
                    (true, true) => 4e-6,
                    (true, false) => 1e-6,
                    _ => 0.0,
                })
                .collect()
        })
        .collect();
    let report = serde_json::json!({"covariance": {"parameters": names, "matrix": matrix}});
    let unc = Uncertainty::from_report(&report.to_string(), "bench", &config).expect("report");
    let draws = unc.draws(&config, 64, 1).expect("draws");
    let rob = Robustness::new(Method::Sampled, &draws, Some(0.95), 3.0);
    for (name, r) in [
        ("uncertainty/nominal", None),
        ("uncertainty/64_draws", Some(&rob)),
    ] {
        let analysis = Analysis::new(&config).with_robustness(r);
        let mut ev = analysis.evaluator();
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % points.len();
                black_box(ev.evaluate(points[k]));
            })
        });
    }
}

/// Every point of the paper grid in turn, with all its load cases: the rigid cable
/// against the catenary at 0.2 N/m (`grid_point/*`; their ratio is the catenary's cost).
fn catenary_vs_rigid(c: &mut Criterion) {
    for (name, sets) in [
        (
            "grid_point/rigid",
            vec!["cable.model=\"rigid\"".to_string()],
        ),
        (
            "grid_point/catenary_0.2",
            vec![
                "cable.model=\"catenary\"".to_string(),
                "cable.weight_per_length=0.2".to_string(),
            ],
        ),
    ] {
        let config = Config::load("configs/paper.toml".as_ref(), &sets).expect("paper.toml");
        let grid = config.grid.clone().expect("the paper grid");
        let points: Vec<[f64; 3]> = (0..grid.len()).map(|i| grid.point(i)).collect();
        let analysis = Analysis::new(&config);
        let mut ev = analysis.evaluator();
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % points.len();
                black_box(ev.evaluate(points[k]));
            })
        });
    }
}

criterion_group!(
    benches,
    bench,
    catenary_vs_rigid,
    orientation_set,
    largest_tilt,
    bench_interference,
    uncertainty
);
criterion_main!(benches);
