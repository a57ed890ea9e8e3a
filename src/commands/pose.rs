//! `cdpr-wfw pose`: everything about one platform position: per cable the pulley
//! kinematics, per load case the required wrench and the tension distribution.

use super::ConfigSource;
use crate::distribution::Outcome;
use crate::error::{Error, Result};
use crate::workspace::Analysis;
use serde::Serialize;
use std::fmt::Write as _;

/// Options of `pose`.
#[derive(Debug, Clone)]
pub struct PoseOptions {
    /// Where the config comes from.
    pub source: ConfigSource,
    /// The platform centre (m).
    pub at: [f64; 3],
}

/// One cable at the pose.
#[derive(Debug, Clone, Serialize)]
pub struct CableReport {
    /// Cable name.
    pub name: String,
    /// Free length `L_c` (m).
    pub free_length: f64,
    /// Wrap angle `theta` (rad).
    pub wrap_angle: f64,
    /// Length `L = L_c + r theta` (m).
    pub length: f64,
    /// Unit vector `u`, anchor towards frame.
    pub unit: [f64; 3],
    /// Tangent point `C` (m).
    pub tangent_point: [f64; 3],
}

/// One load case at the pose.
#[derive(Debug, Clone, Serialize)]
pub struct CaseReport {
    /// Load case name.
    pub name: String,
    /// Required wrench (N, N m).
    pub required_wrench: [f64; 6],
    /// `feasible`, `infeasible` or `solver_error`.
    pub status: String,
    /// Tensions (N), when feasible.
    pub tensions: Option<Vec<f64>>,
    /// Cause of infeasibility (`tension_max` or `tension_min`), when established.
    pub cause: Option<String>,
    /// Solver error text or recovery step, if any.
    pub detail: Option<String>,
}

/// Everything `pose` reports.
#[derive(Debug, Clone, Serialize)]
pub struct PoseReport {
    /// Platform centre (m).
    pub position: [f64; 3],
    /// Per cable.
    pub cables: Vec<CableReport>,
    /// Per load case.
    pub load_cases: Vec<CaseReport>,
    /// True if every load case is feasible.
    pub feasible: bool,
}

/// Evaluates one pose. An invalid pose is a usage error naming the cable.
pub fn pose(opts: &PoseOptions) -> Result<PoseReport> {
    let config = opts.source.load()?;
    let analysis = Analysis::new(&config);
    let mut ev = analysis.evaluator();
    ev.kinematics(opts.at).map_err(|why| {
        Error::Usage(format!(
            "invalid pose at ({}, {}, {}): {why}",
            opts.at[0], opts.at[1], opts.at[2]
        ))
    })?;
    let cables = config
        .routes
        .iter()
        .zip(ev.geometry())
        .map(|(r, g)| CableReport {
            name: r.name.clone(),
            free_length: g.free_length,
            wrap_angle: g.wrap_angle,
            length: g.length,
            unit: g.unit.into(),
            tangent_point: g.tangent_point.into(),
        })
        .collect();
    let results = ev.solve_cases();
    let load_cases: Vec<CaseReport> = config
        .load_cases
        .iter()
        .zip(&analysis.wrenches)
        .zip(results)
        .map(|((case, w), r)| {
            let (status, detail) = match &r.solve.outcome {
                Outcome::Feasible => (
                    "feasible",
                    r.solve
                        .recovered_by
                        .map(|x| format!("recovered by {}", x.name())),
                ),
                Outcome::Infeasible => ("infeasible", None),
                Outcome::SolverError(m) => ("solver_error", Some(m.clone())),
            };
            let mut wr = [0.0; 6];
            wr.copy_from_slice(w.as_slice());
            CaseReport {
                name: case.name.clone(),
                required_wrench: wr,
                status: status.into(),
                tensions: r.tensions,
                cause: r.cause.map(|c| c.name().to_string()),
                detail,
            }
        })
        .collect();
    let feasible = load_cases.iter().all(|c| c.status == "feasible");
    Ok(PoseReport {
        position: opts.at,
        cables,
        load_cases,
        feasible,
    })
}

impl PoseReport {
    /// A table for people.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let [x, y, z] = self.position;
        let _ = writeln!(
            s,
            "pose ({x}, {y}, {z}): {}",
            if self.feasible {
                "wrench-feasible"
            } else {
                "not wrench-feasible"
            }
        );
        let _ = writeln!(
            s,
            "{:<8} {:>10} {:>10} {:>10}  {:>26}  {:>26}",
            "cable", "free [m]", "wrap [deg]", "length [m]", "unit vector", "tangent point [m]"
        );
        for c in &self.cables {
            let _ = writeln!(
                s,
                "{:<8} {:>10.6} {:>10.4} {:>10.6}  ({:>7.4}, {:>7.4}, {:>7.4})  ({:>7.4}, {:>7.4}, {:>7.4})",
                c.name,
                c.free_length,
                c.wrap_angle.to_degrees(),
                c.length,
                c.unit[0], c.unit[1], c.unit[2],
                c.tangent_point[0], c.tangent_point[1], c.tangent_point[2]
            );
        }
        for case in &self.load_cases {
            let w = case.required_wrench;
            let _ = writeln!(
                s,
                "\nload case {}: {} (required wrench F = ({:.3}, {:.3}, {:.3}) N, M = ({:.3}, {:.3}, {:.3}) N m)",
                case.name, case.status, w[0], w[1], w[2], w[3], w[4], w[5]
            );
            if let Some(t) = &case.tensions {
                let parts: Vec<String> = self
                    .cables
                    .iter()
                    .zip(t)
                    .map(|(c, v)| format!("{}={v:.3}", c.name))
                    .collect();
                let _ = writeln!(s, "  tensions [N]: {}", parts.join("  "));
            }
            if let Some(c) = &case.cause {
                let _ = writeln!(s, "  cause: {c}");
            }
            if let Some(d) = &case.detail {
                let _ = writeln!(s, "  {d}");
            }
        }
        s
    }
}
