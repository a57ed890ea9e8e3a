//! Whole grids, serial and parallel: the paper's 343 points with each method, and a
//! 10^6-point grid with the exact method (rigid cable, one load case, 100 m/s^2 along
//! X, output discarded: BENCHMARKS.md times the CSV separately).

use cdpr_wfw::workspace::{run_grid, Analysis};
use cdpr_wfw::Config;
use criterion::{criterion_group, criterion_main, Criterion};

fn paper(method: &str, step: f64) -> Config {
    let sets = [
        "cable.model=rigid".to_string(),
        format!("solver.method=\"{method}\""),
        format!("grid.step={step}"),
    ];
    let src = std::fs::read_to_string("configs/paper.toml").expect("configs/paper.toml");
    Config::from_str_with_overrides(&src, "configs/paper.toml", &sets, Some([100.0, 0.0, 0.0]))
        .expect("configs/paper.toml")
}

fn run(config: &Config, threads: usize) -> u64 {
    run_analysis(&Analysis::new(config), threads)
}

fn run_analysis(analysis: &Analysis<'_>, threads: usize) -> u64 {
    let config = analysis.config;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let grid = config.grid.clone().unwrap();
    pool.install(|| run_grid(analysis, &grid, 0..grid.len(), |_| Ok(())))
        .unwrap()
        .feasible
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("grid343");
    g.sample_size(20);
    for method in ["auto", "clarabel"] {
        let config = paper(method, 0.1);
        for threads in [1, 2] {
            g.bench_function(format!("{method}/threads{threads}"), |b| {
                b.iter(|| run(&config, threads))
            });
        }
    }
    g.finish();

    // 101^3 = 1,030,301 points.
    let mut g = c.benchmark_group("grid1e6");
    g.sample_size(10);
    let config = paper("auto", 0.006);
    assert_eq!(config.grid.as_ref().unwrap().len(), 1_030_301);
    for threads in [1, 2] {
        g.bench_function(format!("auto/threads{threads}"), |b| {
            b.iter(|| run(&config, threads))
        });
    }
    g.finish();
}

/// The elastic overhead: the paper's 343 points (10 cm) and 2,197 points (5 cm) with
/// the log cable law (the paper's) against a rigid cable, one thread, the same
/// solver, as `analyze` runs them without the cable columns (only the summary's
/// stiffness extremes), and the log law with every point's stiffness figures
/// (`log+columns`, as `--columns cable`). The finer grid shows the pruning as a
/// larger run does: the more points, the fewer of them can set an extreme.
fn elastic(c: &mut Criterion) {
    for (group, step) in [("grid343_cable", "0.1"), ("grid2197_cable", "0.05")] {
        let mut g = c.benchmark_group(group);
        g.sample_size(20);
        for (name, model, every_point) in [
            ("rigid", "rigid", false),
            ("log", "log", false),
            ("log+columns", "log", true),
        ] {
            let sets = [
                format!("cable.model=\"{model}\""),
                format!("grid.step={step}"),
            ];
            let src = std::fs::read_to_string("configs/paper.toml").expect("configs/paper.toml");
            let config = Config::from_str_with_overrides(&src, "configs/paper.toml", &sets, None)
                .expect("configs/paper.toml");
            let analysis = Analysis::new(&config).with_point_stiffness(every_point);
            g.bench_function(name, |b| b.iter(|| run_analysis(&analysis, 1)));
        }
        g.finish();
    }
}

criterion_group!(benches, bench, elastic);
criterion_main!(benches);
