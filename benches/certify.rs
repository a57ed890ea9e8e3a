//! The certified workspace against the point grid it replaces, on the paper's box
//! (configs/paper-box.toml: the 0.6 m cube, `tension_max = 1000`, one load case of
//! 100 m/s^2 along X, about 12 % of the cube infeasible): bisection to depth 15 and
//! 18 (leaves of about 2 and 1 cm), and the 1 cm grid's point verdicts, 2 threads.

use cdpr_wfw::certify::{certify, run::extent, Certifier, Volumes};
use cdpr_wfw::workspace::{run_grid, Analysis};
use cdpr_wfw::Config;
use criterion::{criterion_group, criterion_main, Criterion};

fn paper_box(step: f64) -> Config {
    let sets = [
        "cable.tension_max=1000".to_string(),
        format!("grid.step={step}"),
    ];
    let path = "configs/paper-box.toml";
    let src = std::fs::read_to_string(path).expect(path);
    Config::from_str_with_overrides(&src, path, &sets, Some([100.0, 0.0, 0.0])).expect(path)
}

fn pool() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
}

fn bench(c: &mut Criterion) {
    let config = paper_box(0.1);
    let certifier = Certifier::new(&config).unwrap();
    let root = extent(config.grid.as_ref().unwrap());
    let pool = pool();
    let mut g = c.benchmark_group("certify_paper_box_ax100");
    g.sample_size(10);
    for depth in [15, 18] {
        let leaves = pool.install(|| certify(&certifier, root, depth, &|_, _| {}).unwrap());
        eprintln!("depth {depth}: {:?}", Volumes::of(&leaves, &root));
        g.bench_function(format!("depth{depth}"), |b| {
            b.iter(|| {
                pool.install(|| certify(&certifier, root, depth, &|_, _| {}).unwrap())
                    .len()
            })
        });
    }
    let fine = paper_box(0.01);
    let grid = fine.grid.clone().unwrap();
    assert_eq!(grid.len(), 226_981);
    let analysis = Analysis::new(&fine).with_verdict_only(true);
    g.bench_function("grid_1cm", |b| {
        b.iter(|| {
            pool.install(|| run_grid(&analysis, &grid, 0..grid.len(), |_| Ok(())))
                .unwrap()
                .feasible
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
