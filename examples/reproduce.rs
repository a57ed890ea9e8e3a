//! The table behind docs/reproduction.md ("Feasible points and tensions"): the paper's grid and
//! its extended grid, pulley radius 0.03 m and 0, at 10 and 100 m/s^2 along X and Y
//! and for a +-10 m/s^2 acceleration box.
//!
//!     cargo run --release --example reproduce

use cdpr_wfw::config::acceleration_case;
use cdpr_wfw::workspace::{run_grid, Analysis};
use cdpr_wfw::Config;
use nalgebra::Vector3;

fn main() {
    println!("| grid | radius (m) | load case | points | feasible | infeasible: tension_max / tension_min | largest tension (N) | at (x, y, z), cable | mean per-point largest (N) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (grid, extended) in [("paper", false), ("extended", true)] {
        for radius in [0.03, 0.0] {
            let mut sets = vec![format!("pulley.radius={radius}")];
            if extended {
                sets.extend([
                    "grid.x=[-0.4,0.4]".into(),
                    "grid.y=[-0.4,0.4]".into(),
                    "grid.z=[0.1,0.8]".into(),
                ]);
            }
            let cases: [(&str, &str, Option<[f64; 3]>); 5] = [
                ("10 m/s^2 +X", "configs/paper.toml", Some([10.0, 0.0, 0.0])),
                (
                    "100 m/s^2 +X",
                    "configs/paper.toml",
                    Some([100.0, 0.0, 0.0]),
                ),
                ("10 m/s^2 +Y", "configs/paper.toml", Some([0.0, 10.0, 0.0])),
                (
                    "100 m/s^2 +Y",
                    "configs/paper.toml",
                    Some([0.0, 100.0, 0.0]),
                ),
                ("box +-10 m/s^2", "configs/paper-box.toml", None),
            ];
            for (name, path, accel) in cases {
                let config = Config::load(path.as_ref(), &sets).unwrap_or_else(|e| {
                    eprintln!("error: {e}");
                    std::process::exit(2);
                });
                let g = config.grid.clone().unwrap();
                let mut analysis = Analysis::new(&config);
                if let Some(a) = accel {
                    analysis = analysis.with_load_cases(vec![acceleration_case(Vector3::from(a))]);
                }
                let s = run_grid(&analysis, &g, 0..g.len(), |_| Ok(())).unwrap();
                let (max, at) = match &s.max_tension {
                    Some(m) => (
                        format!("{:.1}", m.value),
                        format!(
                            "({}, {}, {}), {}",
                            m.position[0], m.position[1], m.position[2], m.cable
                        ),
                    ),
                    None => ("-".into(), "-".into()),
                };
                println!(
                    "| {grid} | {radius} | {name} | {} | {} ({:.1} %) | {} / {} | {max} | {at} | {} |",
                    s.points,
                    s.feasible,
                    100.0 * s.feasible_fraction,
                    s.infeasible_tension_max,
                    s.infeasible_tension_min,
                    s.mean_max_tension.map_or("-".into(), |m| format!("{m:.1}")),
                );
            }
        }
    }
}
