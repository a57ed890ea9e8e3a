//! The under-actuated analysis: SCAMPI's grid (352 points, 4 cables, roll and pitch
//! free), one thread, against the wrench-feasible analysis of the same frame as a
//! point mass (`tests/fixtures/crane-point-mass.toml`, 352 points) for a ratio, and the
//! 3-cable point-mass crane (a 3 x 3 solve per point).

use cdpr_wfw::underactuated::{solve_all, Statics};
use cdpr_wfw::workspace::{run_grid, Analysis};
use cdpr_wfw::Config;
use criterion::{criterion_group, criterion_main, Criterion};

fn load(path: &str) -> Config {
    Config::load(path.as_ref(), &[]).expect(path)
}

fn equilibria(config: &Config) -> usize {
    let statics = Statics::new(config).expect("an under-actuated config");
    let grid = config.grid.clone().unwrap();
    let points: Vec<[f64; 3]> = (0..grid.len()).map(|i| grid.point(i)).collect();
    solve_all(&statics, &points).len()
}

fn bench(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("underactuated");
    g.sample_size(20);
    let scampi = load("configs/scampi.toml");
    g.bench_function("scampi_grid352", |b| {
        b.iter(|| pool.install(|| equilibria(&scampi)))
    });
    let crane3 = load("tests/fixtures/crane-3-point-mass.toml");
    g.bench_function("crane3_grid352", |b| {
        b.iter(|| pool.install(|| equilibria(&crane3)))
    });
    let crane4 = load("tests/fixtures/crane-point-mass.toml");
    g.bench_function("wfw_crane4_grid352", |b| {
        b.iter(|| {
            let analysis = Analysis::new(&crane4);
            let grid = crane4.grid.clone().unwrap();
            pool.install(|| run_grid(&analysis, &grid, 0..grid.len(), |_| Ok(())))
                .unwrap()
                .feasible
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
