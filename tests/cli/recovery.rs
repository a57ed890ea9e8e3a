//! Clarabel's failures are caught and resolved: on the grid around the points where
//! clarabel ends in MaxIterations although they are strictly feasible (the paper robot,
//! radius 0, the extended box near x = -0.4, 10 m/s^2 along +X), no point is a
//! solver_error and every verdict and tension equals the exact method's.

use super::common::{cdpr, config, tempdir};

fn run(dir: &std::path::Path, solver: &str) -> Vec<Vec<String>> {
    let out = dir.join(format!("{solver}.csv"));
    let c = config("paper-extended.toml");
    cdpr([
        "analyze",
        c.to_str().unwrap(),
        "--solver",
        solver,
        "--accel",
        "10,0,0",
        "--quiet",
        "--set",
        "cable.model=rigid",
        "--set",
        "pulley.radius=0",
        "--set",
        "grid.x=[-0.4,-0.37]",
        "--set",
        "grid.y=[-0.08,0.08]",
        "--set",
        "grid.z=[0.2,0.3]",
        "--set",
        "grid.step=0.01",
        "-o",
        out.to_str().unwrap(),
    ])
    .code(0);
    let mut r = csv::ReaderBuilder::new().from_path(&out).unwrap();
    r.records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect()
}

#[test]
fn clarabel_failures_are_recovered_and_agree_with_the_exact_method() {
    let dir = tempdir();
    let clarabel = run(dir.path(), "clarabel");
    let exact = run(dir.path(), "nullspace");
    assert_eq!(clarabel.len(), 4 * 17 * 11);
    let recovered = clarabel
        .iter()
        .filter(|r| r[18].contains("recovered by"))
        .count();
    assert!(
        recovered >= 1,
        "the grid no longer contains a point that needs recovery; find the new ones with --solver clarabel and look for `recovered by` in the detail column"
    );
    for (c, e) in clarabel.iter().zip(&exact) {
        assert_eq!(&c[..3], &e[..3]);
        assert_ne!(c[4], "solver_error", "{c:?}");
        assert_eq!(c[4], e[4], "status at {:?}", &c[..3]);
        if c[4] == "feasible" {
            for i in 7..15 {
                let (a, b): (f64, f64) = (c[i].parse().unwrap(), e[i].parse().unwrap());
                assert!(
                    (a - b).abs() <= 1e-6f64.max(1e-6 * a.abs()),
                    "t{} at {:?}: {a} vs {b}",
                    i - 6,
                    &c[..3]
                );
            }
        }
    }
}
