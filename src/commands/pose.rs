//! `cdpr-wfw pose`: everything about one platform position: per cable the pulley
//! kinematics, per load case the required wrench and the tension distribution.
//!
//! An under-actuated robot (docs/model.md 11) gets its equilibrium at the position instead
//! of the load cases, and the cable geometry at the orientation it reaches. With an
//! `[orientation_set]` every orientation of the set gets its verdict, as `analyze`
//! evaluates the point.

use super::ConfigSource;
use crate::cable::stiffness::{
    compliance_displacement, smallest_eigen, DEFAULT_SINGULAR_TOLERANCE,
};
use crate::cable::{response::CableResponse, CableLaw};
use crate::config::Config;
use crate::distribution::Outcome;
use crate::error::{Error, Result};
use crate::interference::Hit;
use crate::kinematics::{CableGeometry, Pose};
use crate::workspace::{Analysis, InfeasibleCause};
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
    /// Whether the commanded lengths of the linear and log models are to be compared
    /// (refused for an under-actuated robot).
    pub compare_models: bool,
    /// The tension distribution of every feasible load case, and `weighted`'s
    /// reference tension (N; the mid-range when `None`).
    pub distribution: (crate::distribution::Distribution, Option<f64>),
}

/// The equilibrium of an under-actuated robot at the commanded position (docs/model.md 11).
#[derive(Debug, Clone, Serialize)]
pub struct EquilibriumReport {
    /// What is solved: `rigid_body` or `point_mass`.
    pub kind: &'static str,
    /// Number of cables.
    pub cable_count: usize,
    /// The coordinates held: the position, and the yaw (4 cables) and pitch (5).
    pub commanded: Vec<&'static str>,
    /// The angles that settle where the weight is balanced.
    pub free: Vec<&'static str>,
    /// Roll, pitch, yaw reached (rad); the last iterate without an equilibrium.
    #[serde(rename = "rpy_rad")]
    pub rpy: [f64; 3],
    /// Whether an equilibrium was found (the tensions and lengths are meaningful).
    pub found: bool,
    /// Tensions (N), config order; empty without an equilibrium.
    pub tensions: Vec<f64>,
    /// Cable lengths that command the pose (m); empty without an equilibrium.
    pub lengths: Vec<f64>,
    /// Whether the equilibrium is stable with the lengths held.
    pub stable: Option<bool>,
    /// Smallest eigenvalue of the reduced stiffness (none without a free direction).
    pub stiffness_min: Option<f64>,
    /// `|W t - w|` (N and N m).
    pub residual: f64,
    /// `feasible`, `infeasible` or `solver_error`, as in the equilibrium map.
    pub status: &'static str,
    /// `tension_min`, `tension_max`, `unstable` or `no_equilibrium`; none when feasible.
    pub cause: Option<&'static str>,
    /// A note on the solve, if any.
    pub detail: Option<String>,
}

/// One orientation of the set at the position.
#[derive(Debug, Clone, Serialize)]
pub struct OrientationReport {
    /// Roll, pitch, yaw (rad).
    #[serde(rename = "rpy_rad")]
    pub rpy: [f64; 3],
    /// `feasible`, `infeasible`, `invalid_pose`, `solver_error` or `interference`.
    pub status: &'static str,
    /// Why it is not feasible, when established.
    pub cause: Option<&'static str>,
    /// Largest tension over the load cases (N), when feasible.
    pub max_tension: Option<f64>,
    /// The evaluation's note (a failure's reason, a recovery), if any.
    pub detail: Option<String>,
}

/// The position over the config's orientation set.
#[derive(Debug, Clone, Serialize)]
pub struct OrientationSetReport {
    /// `all` or `any`: which orientations a feasible position needs.
    pub require: &'static str,
    /// Every orientation of the set, in the set's order, each evaluated.
    pub orientations: Vec<OrientationReport>,
    /// How many of them are feasible.
    pub feasible_count: usize,
    /// The index of the first orientation that is not feasible, if any.
    pub first_failing: Option<usize>,
    /// The voxel map's `orientations_feasible`: under `all` the feasible orientations
    /// before the first failure (where analyze stops), under `any` every feasible one.
    pub orientations_feasible: usize,
    /// The verdict under `require`.
    pub feasible: bool,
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

/// Each cable's geometry at the pose, as the report gives it.
fn cable_reports(config: &Config, geometry: &[CableGeometry]) -> Vec<CableReport> {
    config
        .routes
        .iter()
        .zip(geometry)
        .map(|(r, g)| CableReport {
            name: r.name.clone(),
            free_length: g.free_length,
            wrap_angle: (r.pulley.radius > 0.0).then_some(g.wrap_angle),
            length: g.length,
            unit: g.unit.into(),
            tangent_point: g.tangent_point.into(),
        })
        .collect()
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
    /// Per cable, its catenary, when feasible under the catenary model with a weight.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub catenary: Option<Vec<CatenaryReport>>,
}

/// One cable's catenary under one load case's tensions (docs/model.md 10).
#[derive(Debug, Clone, Serialize)]
pub struct CatenaryReport {
    /// Cable name.
    pub name: String,
    /// Tension at the platform anchor (N).
    pub anchor_tension: f64,
    /// Tension where the cable leaves the pulley (N).
    pub pulley_tension: f64,
    /// Horizontal and vertical components of the pull on the platform (N).
    pub anchor_force: [f64; 2],
    /// Largest vertical distance of the cable below its chord (m).
    pub sag: f64,
    /// Unstretched length of the whole cable (m): the commanded length.
    pub unstretched_length: f64,
    /// Angle between the catenary's tangent at the pulley and the straight cable's
    /// direction, which the wrap on the pulley follows (deg): the size of the
    /// approximation that the catenary leaves the pulley at the straight cable's
    /// tangent point.
    pub departure_angle_deg: f64,
}

/// The closest distance of one cable pair's free segments.
#[derive(Debug, Clone, Serialize)]
pub struct PairReport {
    /// The two cables, in config order.
    pub cables: [String; 2],
    /// Closest distance of their free segments, tangent point to anchor (m).
    pub distance: f64,
}

/// The interference checks at the pose.
#[derive(Debug, Clone, Serialize)]
pub struct InterferenceReport {
    /// Every measured cable pair (pairs with a common anchor or pulley point are left
    /// out).
    pub pairs: Vec<PairReport>,
    /// Cable diameter plus `[interference] clearance` (m).
    pub cable_limit: f64,
    /// Whether pairs below `cable_limit` make the pose `interference`.
    pub cable_cable: bool,
    /// `cable_cable`, `cable_platform` or `obstacle` when the configured checks find
    /// interference.
    pub cause: Option<String>,
    /// What interferes, when something does.
    pub detail: Option<String>,
}

/// Everything `pose` reports.
#[derive(Debug, Clone, Serialize)]
pub struct PoseReport {
    /// Platform centre (m).
    pub position: [f64; 3],
    /// The cable tension model (`rigid`, `linear`, `log` or `catenary`).
    pub cable_model: &'static str,
    /// Per cable.
    pub cables: Vec<CableReport>,
    /// Per load case.
    pub load_cases: Vec<CaseReport>,
    /// True if every load case is feasible; with an orientation set, its verdict; for an
    /// under-actuated robot, whether the equilibrium is feasible.
    pub feasible: bool,
    /// Cable distances and the configured interference checks.
    pub interference: InterferenceReport,
    /// The equilibrium, for an under-actuated robot (then `load_cases` is empty).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub equilibrium: Option<EquilibriumReport>,
    /// The verdict over the orientation set, when the config has one (then `feasible`
    /// is this set's verdict, and the cables and load cases are at zero roll, pitch and
    /// yaw, which the set replaces).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orientation_set: Option<OrientationSetReport>,
    /// What to tell the user on standard error.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// Evaluates one pose. An invalid pose is an error of the position option (`at`),
/// naming the cable.
pub fn pose(opts: &PoseOptions) -> Result<PoseReport> {
    let config = opts.source.load()?;
    if let Some(statics) = crate::underactuated::Statics::new(&config) {
        if opts.distribution.0 != crate::distribution::Distribution::MinNorm {
            return Err(Error::Unmet(format!(
                "the {} distribution picks among the tensions of a robot of at least 6 cables; this config's {} cables hold an under-actuated platform, whose equilibrium has one set of tensions",
                opts.distribution.0.name(),
                config.cable_count()
            )));
        }
        return pose_underactuated(opts, &config, &statics);
    }
    let analysis = Analysis::new(&config).with_geometric_stiffness(opts.geometric_stiffness);
    let mut ev = analysis.evaluator();
    ev.kinematics(opts.at).map_err(|fault| {
        Error::option(
            "at",
            format!("{},{},{}", opts.at[0], opts.at[1], opts.at[2]),
            format!("invalid pose: {fault}"),
        )
    })?;
    let cables = cable_reports(&config, ev.geometry());
    let results = ev.solve_cases();
    let pose = Pose {
        position: opts.at.into(),
        rotation: config.orientation,
    };
    let interference = interference_report(&config, &pose, ev.geometry());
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
        let mut resp = resp;
        // NB: the stiffness of the coordinates the motion keeps.
        config.motion.restrict_stiffness(&mut resp.stiffness);
        let w = &config.motion.restrict_wrench(w);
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
            .enumerate()
            .map(|(i, (((r, g), s), &t))| {
                let pair = analysis.model_pair.as_ref();
                // NB: commanded lengths include the encoder's calibrated length error.
                let cal = config.calibration.lengths[i];
                let l = |law: Option<&CableLaw>| {
                    law.and_then(|law| law.unstretched_length(g.length, t).ok().flatten())
                        .map(|l| cal.commanded(l))
                };
                CableState {
                    name: r.name.clone(),
                    unstretched_length: cal.commanded(s.unstretched_length),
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
    let (method, reference) = opts.distribution;
    let mut redistributor =
        crate::trajectory::redistributor_for(&config, &analysis, method, reference)?;
    let mut load_cases = Vec::with_capacity(results.len());
    for ((case, w), mut r) in analysis
        .load_cases()
        .iter()
        .zip(&analysis.wrenches)
        .zip(results)
    {
        // NB: the verdict stays the certified one; only the tensions reported change.
        let mut failed = None;
        if let (Some(t), Some(d)) = (r.tensions.as_mut(), redistributor.as_mut()) {
            if let Err(why) = d.distribute(ev.structure_matrix(), w, t) {
                failed = Some(why);
                r.tensions = None;
            }
        }
        let mut cable = match &r.tensions {
            Some(t) => cable_case(t, w)?,
            None => None,
        };
        let mut catenary_note = None;
        let catenary = match &r.catenary {
            Some(Ok(cats)) => {
                // NB: the commanded lengths are the catenaries', as in the voxel map.
                if let Some(cc) = cable.as_mut() {
                    for ((s, cat), g) in cc.cables.iter_mut().zip(cats).zip(ev.geometry()) {
                        s.unstretched_length = cat.unstretched_length;
                        s.elongation = g.length - cat.unstretched_length;
                    }
                }
                Some(
                    config
                        .routes
                        .iter()
                        .zip(cats)
                        .map(|(route, c)| CatenaryReport {
                            name: route.name.clone(),
                            anchor_tension: c.state.anchor_tension,
                            pulley_tension: c.state.pulley_tension,
                            anchor_force: [c.state.horizontal_force, c.state.vertical_force],
                            sag: c.state.sag,
                            unstretched_length: c.unstretched_length,
                            departure_angle_deg: c.departure_angle.to_degrees(),
                        })
                        .collect(),
                )
            }
            Some(Err(why)) => {
                catenary_note = Some(format!("catenary: {why}"));
                None
            }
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
            let (status, detail) = match failed {
                Some(why) => ("distribution_failed", Some(why)),
                None => (status, detail),
            };
            CaseReport {
                name: case.name.clone(),
                required_wrench: wr,
                status: status.into(),
                tensions: r.tensions,
                cause: r.cause.map(|c| c.name().to_string()),
                detail: detail.or(catenary_note),
                cable,
                catenary,
            }
        });
    }
    let orientation_set = config
        .orientation_set
        .as_ref()
        .map(|set| orientation_set_report(&analysis, opts.at, set));
    let feasible = match &orientation_set {
        Some(o) => o.feasible,
        None => load_cases
            .iter()
            .all(|c| c.status == "feasible" || c.status == "distribution_failed"),
    };
    Ok(PoseReport {
        position: opts.at,
        cable_model: config.cable_law.model().name(),
        cables,
        load_cases,
        feasible,
        interference,
        equilibrium: None,
        orientation_set,
        warnings: Vec::new(),
    })
}

/// Every orientation of `set` at `position`, each evaluated as `analyze` evaluates one
/// (the same evaluator), and the verdict under the set's `require`.
fn orientation_set_report(
    analysis: &Analysis<'_>,
    position: [f64; 3],
    set: &crate::orientation::OrientationSet,
) -> OrientationSetReport {
    use crate::orientation::Require;
    use crate::workspace::PointStatus;
    // NB: a fresh evaluator: turning one leaves its pose and wrenches turned.
    let mut ev = analysis.evaluator();
    let orientations: Vec<OrientationReport> = set
        .rpy
        .iter()
        .zip(&set.rotations)
        .map(|(rpy, rotation)| {
            let rec = ev.evaluate_at(position, rotation);
            let feasible = rec.status == PointStatus::Feasible;
            OrientationReport {
                rpy: *rpy,
                status: rec.status.name(),
                cause: rec.cause.map(InfeasibleCause::name),
                max_tension: feasible.then_some(rec.max_tension),
                detail: (!rec.detail.is_empty()).then(|| rec.detail.clone()),
            }
        })
        .collect();
    let is_feasible = |o: &OrientationReport| o.status == PointStatus::Feasible.name();
    let feasible_count = orientations.iter().filter(|o| is_feasible(o)).count();
    let first_failing = orientations.iter().position(|o| !is_feasible(o));
    let (orientations_feasible, feasible) = match set.require {
        Require::All => (
            first_failing.unwrap_or(orientations.len()),
            first_failing.is_none(),
        ),
        Require::Any => (feasible_count, feasible_count > 0),
    };
    OrientationSetReport {
        require: set.require.name(),
        orientations,
        feasible_count,
        first_failing,
        orientations_feasible,
        feasible,
    }
}

/// `pose` on an under-actuated robot: the equilibrium at the commanded position, the
/// cable geometry and pair distances at the orientation reached. Options that concern
/// the load cases are refused, as `analyze` refuses them for the equilibrium map.
fn pose_underactuated(
    opts: &PoseOptions,
    config: &crate::Config,
    statics: &crate::underactuated::Statics<'_>,
) -> Result<PoseReport> {
    use crate::underactuated::{Kind, Outcome as Eq};
    let m = config.cable_count();
    // NB: an option by its name (the caller spells it), a config key as written.
    let flag = |name: &'static str, why: &str| {
        Err(Error::option(
            name,
            "",
            format!("not available for the under-actuated pose of a robot of {m} cables (its equilibrium at the position): {why}"),
        ))
    };
    let key = |key: &str, why: &str| {
        Err(Error::Mismatch(format!(
            "{key} is not available for the under-actuated pose of a robot of {m} cables (its equilibrium at the position): {why}"
        )))
    };
    if opts.geometric_stiffness {
        return flag(
            "geometric-stiffness",
            "the stability of the equilibrium always includes the geometric term",
        );
    }
    if opts.compare_models {
        return flag(
            "compare-models",
            "the commanding lengths are those of the config's cable model; run pose once with cable.model = \"linear\" and once with \"log\" to compare them",
        );
    }
    if config.orientation_set.is_some() {
        return key(
            "an [orientation_set]",
            "the free angles settle where the weight is balanced, so the orientation is not the config's to set; remove the table",
        );
    }
    if config.condition == crate::config::Condition::WrenchClosure {
        return key(
            "[analysis] condition = \"wrench_closure\"",
            "the equilibrium balances the weight at rest, not a wrench set",
        );
    }
    let warnings = super::analyze::underactuated_warnings(config);
    let e = statics.solve(opts.at);
    let at = || format!("{},{},{}", opts.at[0], opts.at[1], opts.at[2]);
    if e.outcome == Eq::InvalidPose {
        return Err(Error::option(
            "at",
            at(),
            format!("invalid pose: {}", e.detail),
        ));
    }
    let found = e.outcome != Eq::NoEquilibrium;
    let kind = statics.kind();
    let free = kind.free_angles().to_vec();
    let commanded = ["x", "y", "z", "yaw", "pitch", "roll"]
        .into_iter()
        .filter(|c| !free.contains(c))
        .take(config.cable_count())
        .collect();
    let rpy = e.rpy;
    let pose = Pose {
        position: opts.at.into(),
        rotation: nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    };
    // NB: the geometry where the platform hangs; without an equilibrium there is no
    // such pose to describe.
    let mut geometry = Vec::new();
    if found {
        let mut w = nalgebra::DMatrix::zeros(6, config.cable_count());
        crate::kinematics::structure_matrix(&config.routes, &pose, &mut w, &mut geometry).map_err(
            |(i, why)| {
                Error::option(
                    "at",
                    at(),
                    format!(
                        "invalid pose at the orientation reached: cable {}: {why}",
                        config.routes[i].name
                    ),
                )
            },
        )?;
    }
    let cables = cable_reports(config, &geometry);
    let interference = if found {
        interference_report(config, &pose, &geometry)
    } else {
        InterferenceReport {
            pairs: Vec::new(),
            cable_limit: config.interference.cable_limit,
            cable_cable: config.interference.cable_cable,
            cause: None,
            detail: None,
        }
    };
    let equilibrium = EquilibriumReport {
        kind: match kind {
            Kind::RigidBody { .. } => "rigid_body",
            Kind::PointMass => "point_mass",
        },
        cable_count: config.cable_count(),
        commanded,
        free,
        rpy,
        found,
        tensions: if found {
            e.tensions.clone()
        } else {
            Vec::new()
        },
        lengths: e.lengths.clone(),
        stable: e.stable,
        stiffness_min: e.stiffness_min,
        residual: e.residual,
        status: e.outcome.status().name(),
        cause: (e.outcome != Eq::Feasible).then(|| e.outcome.cause()),
        detail: (!e.detail.is_empty()).then(|| e.detail.clone()),
    };
    Ok(PoseReport {
        position: opts.at,
        cable_model: config.cable_law.model().name(),
        cables,
        load_cases: Vec::new(),
        feasible: e.outcome == Eq::Feasible,
        interference,
        equilibrium: Some(equilibrium),
        orientation_set: None,
        warnings,
    })
}

/// Every cable pair's distance and the configured checks' verdict at `pose`.
fn interference_report(
    config: &crate::Config,
    pose: &Pose,
    geometry: &[CableGeometry],
) -> InterferenceReport {
    let checks = &config.interference;
    let name = |i: usize| config.routes[i].name.clone();
    let pairs = checks
        .pair_distances(pose, geometry)
        .into_iter()
        .map(|p| PairReport {
            cables: [name(p.i), name(p.j)],
            distance: p.distance,
        })
        .collect();
    let hit = checks.check(pose, geometry, false).hit;
    let cause = hit.map(|h| {
        match h {
            Hit::CableCable { .. } => InfeasibleCause::CableCable,
            Hit::CablePlatform { .. } => InfeasibleCause::CablePlatform,
            Hit::CableObstacle { .. } | Hit::PlatformObstacle { .. } => InfeasibleCause::Obstacle,
        }
        .name()
        .to_string()
    });
    InterferenceReport {
        pairs,
        cable_limit: checks.cable_limit,
        cable_cable: checks.cable_cable,
        cause,
        detail: hit.map(|h| h.describe(&config.routes, &checks.obstacles, checks.cable_limit)),
    }
}

impl PoseReport {
    /// A table for people; `compare_models` adds the commanded lengths under the linear
    /// and log models and their difference.
    pub fn to_text(&self, compare_models: bool) -> String {
        let mut s = String::new();
        let [x, y, z] = self.position;
        if let Some(e) = &self.equilibrium {
            e.write_text(&mut s, self);
            if self.cables.is_empty() {
                return s;
            }
            let [r, p, y] = e.rpy;
            let _ = writeln!(
                s,
                "\ncables at the equilibrium (roll {r:.6}, pitch {p:.6}, yaw {y:.6} rad):"
            );
        } else if let Some(o) = &self.orientation_set {
            let _ = writeln!(
                s,
                "pose ({x}, {y}, {z}): {} over the orientation set ({} of {} orientations feasible, require = {})",
                if o.feasible {
                    "wrench-feasible"
                } else {
                    "not wrench-feasible"
                },
                o.feasible_count,
                o.orientations.len(),
                o.require
            );
            o.write_text(&mut s);
            // NB: a config with a set has no `platform.orientation` (validation refuses
            // both): the details are at zero angles, which the set need not hold.
            let _ = writeln!(
                s,
                "\ncables and load cases at roll = pitch = yaw = 0 (the orientation_set replaces platform.orientation):"
            );
        } else {
            let _ = writeln!(
                s,
                "pose ({x}, {y}, {z}): {}",
                if self.feasible {
                    "wrench-feasible"
                } else {
                    "not wrench-feasible"
                }
            );
        }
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
            if let Some(cats) = &case.catenary {
                let _ = writeln!(
                    s,
                    "  {:<8} {:>14} {:>14} {:>12} {:>14} {:>14}",
                    "cable",
                    "anchor t [N]",
                    "pulley t [N]",
                    "sag [mm]",
                    "unstretched [m]",
                    "departure [deg]"
                );
                for c in cats {
                    let _ = writeln!(
                        s,
                        "  {:<8} {:>14.6} {:>14.6} {:>12.4} {:>14.9} {:>14.3}",
                        c.name,
                        c.anchor_tension,
                        c.pulley_tension,
                        1e3 * c.sag,
                        c.unstretched_length,
                        c.departure_angle_deg
                    );
                }
                let _ = writeln!(
                    s,
                    "  (the catenary leaves each pulley at the straight cable's tangent point; departure: its end slope's angle to the straight cable there)"
                );
            }
            if let Some(d) = &case.detail {
                let _ = writeln!(s, "  {d}");
            }
        }
        let i = &self.interference;
        let _ = writeln!(
            s,
            "\ncable pairs: closest distance of the free segments [m] (limit {} m, {})",
            i.cable_limit,
            if i.cable_cable {
                "checked"
            } else {
                "not checked"
            }
        );
        for p in &i.pairs {
            let mark = if p.distance < i.cable_limit {
                "  below the limit"
            } else {
                ""
            };
            let _ = writeln!(
                s,
                "  {:<8} {:<8} {:>10.6}{mark}",
                p.cables[0], p.cables[1], p.distance
            );
        }
        if let (Some(c), Some(d)) = (&i.cause, &i.detail) {
            let _ = writeln!(s, "interference ({c}): {d}");
        }
        s
    }
}

impl EquilibriumReport {
    /// The equilibrium section of [`PoseReport::to_text`].
    fn write_text(&self, s: &mut String, report: &PoseReport) {
        let [x, y, z] = report.position;
        // NB: an equilibrium with a tension below the limit is a solution of the
        // equations, not a place where the platform hangs: say "equilibrium found".
        let verdict = match (self.status, self.cause) {
            ("feasible", _) => "equilibrium found, feasible".to_string(),
            (_, Some("no_equilibrium")) => "no equilibrium found (solver_error)".to_string(),
            (status, Some(cause)) => format!("equilibrium found, {status} ({cause})"),
            (status, None) => status.to_string(),
        };
        let _ = writeln!(s, "pose ({x}, {y}, {z}): {verdict}");
        let what = match self.kind {
            "point_mass" => "a point mass".to_string(),
            _ => format!("free {}", self.free.join(", ")),
        };
        let _ = writeln!(
            s,
            "under-actuated, {} cables: commanded {}; {what}",
            self.cable_count,
            self.commanded.join(", "),
        );
        let name = |i: usize| {
            report
                .cables
                .get(i)
                .map_or_else(|| format!("#{}", i + 1), |c| c.name.clone())
        };
        let labels = ["roll", "pitch", "yaw"];
        let reached = if self.found {
            "orientation reached"
        } else {
            "last iterate"
        };
        let angles: Vec<String> = labels
            .iter()
            .zip(self.rpy)
            .map(|(l, a)| format!("{l} {a:.6} rad ({:.4} deg)", a.to_degrees()))
            .collect();
        let _ = writeln!(s, "  {reached}: {}", angles.join(", "));
        if self.found {
            let t: Vec<String> = self
                .tensions
                .iter()
                .enumerate()
                .map(|(i, v)| format!("{}={v:.3}", name(i)))
                .collect();
            let _ = writeln!(s, "  tensions [N]: {}", t.join("  "));
            let l: Vec<String> = self
                .lengths
                .iter()
                .enumerate()
                .map(|(i, v)| format!("{}={v:.6}", name(i)))
                .collect();
            let _ = writeln!(s, "  commanding lengths [m]: {}", l.join("  "));
        }
        match (self.stable, self.stiffness_min) {
            (Some(st), Some(k)) => {
                let _ = writeln!(
                    s,
                    "  {}: smallest reduced stiffness eigenvalue {k:.6e}",
                    if st { "stable" } else { "unstable" }
                );
            }
            (Some(st), None) => {
                let _ = writeln!(
                    s,
                    "  {} (no free direction: the cable lengths fix the pose)",
                    if st { "stable" } else { "unstable" }
                );
            }
            (None, _) => {}
        }
        let _ = writeln!(s, "  residual |W t - w|: {:.3e}", self.residual);
        let _ = writeln!(
            s,
            "  outcome: {}{}",
            self.status,
            self.cause.map(|c| format!(" ({c})")).unwrap_or_default()
        );
        if let Some(d) = &self.detail {
            let _ = writeln!(s, "  {d}");
        }
    }
}

impl OrientationSetReport {
    /// The per-orientation lines of [`PoseReport::to_text`].
    fn write_text(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "  {:>4} {:>10} {:>10} {:>10}  verdict",
            "#", "roll [deg]", "pitch [deg]", "yaw [deg]"
        );
        for (k, o) in self.orientations.iter().enumerate() {
            let [r, p, y] = o.rpy.map(f64::to_degrees);
            let verdict = match (o.cause, o.max_tension) {
                (Some(c), _) => format!("{} ({c})", o.status),
                (None, Some(t)) => format!("{} (max tension {t:.3} N)", o.status),
                (None, None) => o.status.to_string(),
            };
            let _ = writeln!(s, "  {k:>4} {r:>10.4} {p:>10.4} {y:>10.4}  {verdict}");
        }
        let _ = writeln!(
            s,
            "  orientations_feasible (as in the voxel map): {}{}",
            self.orientations_feasible,
            match (self.require, self.first_failing) {
                ("all", Some(k)) => format!(" (require = all stops at orientation #{k})"),
                _ => String::new(),
            }
        );
    }
}
