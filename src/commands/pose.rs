//! `cdpr-wfw pose`: everything about one platform position: per cable the pulley
//! kinematics, per load case the required wrench and the tension distribution.

use super::ConfigSource;
use crate::cable::stiffness::{
    compliance_displacement, smallest_eigen, DEFAULT_SINGULAR_TOLERANCE,
};
use crate::cable::{response::CableResponse, CableLaw};
use crate::distribution::Outcome;
use crate::error::{Error, Result};
use crate::kinematics::Pose;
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
    /// Include the geometric term in the platform stiffness.
    pub geometric_stiffness: bool,
}

/// One cable under one load case's tensions (elastic tension models).
#[derive(Debug, Clone, Serialize)]
pub struct CableState {
    /// Cable name.
    pub name: String,
    /// Commanded (unstretched) length `l` (m).
    pub unstretched_length: f64,
    /// Elongation `L - l` (m).
    pub elongation: f64,
    /// Axial stiffness `k` (N/m).
    pub axial_stiffness: f64,
    /// Commanded length under the linear model at the same tension (m).
    pub unstretched_length_linear: Option<f64>,
    /// Commanded length under the log model at the same tension (m).
    pub unstretched_length_log: Option<f64>,
}

/// The cable response of one load case (elastic tension models).
#[derive(Debug, Clone, Serialize)]
pub struct CableCase {
    /// Per cable.
    pub cables: Vec<CableState>,
    /// Smallest eigenvalue of the platform stiffness.
    pub k_min: f64,
    /// Its unit eigenvector (translation, rotation).
    pub k_min_direction: [f64; 6],
    /// `K^-1 w_req` (translation m, rotation rad), when `K` is not singular.
    pub compliance_displacement: Option<[f64; 6]>,
}

/// One cable at the pose.
#[derive(Debug, Clone, Serialize)]
pub struct CableReport {
    /// Cable name.
    pub name: String,
    /// Free length `L_c` (m).
    pub free_length: f64,
    /// Wrap angle `theta` (rad); none for a pulley of radius 0, which has no wrap.
    #[serde(rename = "wrap_angle_rad")]
    pub wrap_angle: Option<f64>,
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
    /// Commanded lengths, elongations and stiffness, when feasible and elastic.
    pub cable: Option<CableCase>,
}

/// Everything `pose` reports.
#[derive(Debug, Clone, Serialize)]
pub struct PoseReport {
    /// Platform centre (m).
    pub position: [f64; 3],
    /// The cable tension model (`rigid`, `linear` or `log`).
    pub cable_model: &'static str,
    /// Per cable.
    pub cables: Vec<CableReport>,
    /// Per load case.
    pub load_cases: Vec<CaseReport>,
    /// True if every load case is feasible.
    pub feasible: bool,
}

/// Evaluates one pose. An invalid pose is an error of the position option (`at`),
/// naming the cable.
pub fn pose(opts: &PoseOptions) -> Result<PoseReport> {
    let config = opts.source.load()?;
    let analysis = Analysis::new(&config).with_geometric_stiffness(opts.geometric_stiffness);
    let mut ev = analysis.evaluator();
    ev.kinematics(opts.at).map_err(|fault| {
        Error::option(
            "at",
            format!("{},{},{}", opts.at[0], opts.at[1], opts.at[2]),
            format!("invalid pose: {fault}"),
        )
    })?;
    let cables = config
        .routes
        .iter()
        .zip(ev.geometry())
        .map(|(r, g)| CableReport {
            name: r.name.clone(),
            free_length: g.free_length,
            wrap_angle: (r.pulley.radius > 0.0).then_some(g.wrap_angle),
            length: g.length,
            unit: g.unit.into(),
            tangent_point: g.tangent_point.into(),
        })
        .collect();
    let results = ev.solve_cases();
    let pose = Pose {
        position: opts.at.into(),
        rotation: config.orientation,
    };
    let cable_case = |tensions: &[f64], w: &nalgebra::Vector6<f64>| -> Result<Option<CableCase>> {
        let Some(resp) = CableResponse::at(
            &config.cable_law,
            &config.routes,
            &pose,
            ev.geometry(),
            tensions,
            analysis.geometric_stiffness,
        )
        .map_err(|e| Error::Unmet(format!("cable model at this pose: {e}")))?
        else {
            return Ok(None);
        };
        let eig = smallest_eigen(&resp.stiffness)
            .ok_or_else(|| Error::Internal("platform stiffness is not finite".into()))?;
        let mut dir = [0.0; 6];
        dir.copy_from_slice(eig.vector.as_slice());
        let compliance = compliance_displacement(&resp.stiffness, w, DEFAULT_SINGULAR_TOLERANCE)
            .map(|d| {
                let mut a = [0.0; 6];
                a.copy_from_slice(d.as_slice());
                a
            });
        let cables = config
            .routes
            .iter()
            .zip(ev.geometry())
            .zip(&resp.states)
            .zip(tensions)
            .map(|(((r, g), s), &t)| {
                let pair = analysis.model_pair.as_ref();
                let l = |law: Option<&CableLaw>| {
                    law.and_then(|law| law.unstretched_length(g.length, t).ok().flatten())
                };
                CableState {
                    name: r.name.clone(),
                    unstretched_length: s.unstretched_length,
                    elongation: s.elongation,
                    axial_stiffness: s.axial_stiffness,
                    unstretched_length_linear: l(pair.map(|p| &p.0)),
                    unstretched_length_log: l(pair.map(|p| &p.1)),
                }
            })
            .collect();
        Ok(Some(CableCase {
            cables,
            k_min: eig.value,
            k_min_direction: dir,
            compliance_displacement: compliance,
        }))
    };
    let mut load_cases = Vec::with_capacity(results.len());
    for ((case, w), r) in analysis
        .load_cases()
        .iter()
        .zip(&analysis.wrenches)
        .zip(results)
    {
        let cable = match &r.tensions {
            Some(t) => cable_case(t, w)?,
            None => None,
        };
        load_cases.push({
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
                cable,
            }
        });
    }
    let feasible = load_cases.iter().all(|c| c.status == "feasible");
    Ok(PoseReport {
        position: opts.at,
        cable_model: config.cable_law.model().name(),
        cables,
        load_cases,
        feasible,
    })
}

impl PoseReport {
    /// A table for people; `compare_models` adds the commanded lengths under the linear
    /// and log models and their difference.
    pub fn to_text(&self, compare_models: bool) -> String {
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
            let wrap = match c.wrap_angle {
                Some(theta) => format!("{:.4}", theta.to_degrees()),
                None => "-".into(),
            };
            let _ = writeln!(
                s,
                "{:<8} {:>10.6} {:>10} {:>10.6}  ({:>7.4}, {:>7.4}, {:>7.4})  ({:>7.4}, {:>7.4}, {:>7.4})",
                c.name,
                c.free_length,
                wrap,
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
            if let Some(cc) = &case.cable {
                let _ = writeln!(
                    s,
                    "  {:<8} {:>14} {:>14} {:>14}",
                    "cable", "commanded [m]", "elongation [mm]", "k [N/m]"
                );
                for c in &cc.cables {
                    let _ = writeln!(
                        s,
                        "  {:<8} {:>14.9} {:>14.6} {:>14.6e}",
                        c.name,
                        c.unstretched_length,
                        1e3 * c.elongation,
                        c.axial_stiffness
                    );
                }
                let d = cc.k_min_direction;
                let _ = writeln!(
                    s,
                    "  smallest platform stiffness eigenvalue {:.6e} along ({:.3}, {:.3}, {:.3}, {:.3}, {:.3}, {:.3})",
                    cc.k_min, d[0], d[1], d[2], d[3], d[4], d[5]
                );
                if let Some(x) = cc.compliance_displacement {
                    let _ = writeln!(
                        s,
                        "  compliance displacement K^-1 w: ({:.3e}, {:.3e}, {:.3e}) m, ({:.3e}, {:.3e}, {:.3e}) rad",
                        x[0], x[1], x[2], x[3], x[4], x[5]
                    );
                }
                if compare_models {
                    let _ = writeln!(
                        s,
                        "  {:<8} {:>16} {:>16} {:>18}",
                        "cable", "linear l [m]", "log l [m]", "linear - log [um]"
                    );
                    for c in &cc.cables {
                        if let (Some(a), Some(b)) =
                            (c.unstretched_length_linear, c.unstretched_length_log)
                        {
                            let _ = writeln!(
                                s,
                                "  {:<8} {a:>16.12} {b:>16.12} {:>18.6}",
                                c.name,
                                1e6 * (a - b)
                            );
                        }
                    }
                }
            }
            if let Some(d) = &case.detail {
                let _ = writeln!(s, "  {d}");
            }
        }
        s
    }
}
