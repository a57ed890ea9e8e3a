//! The summary of a run: counts per status and cause, the largest tension and where it
//! occurred, the cable-model extremes, and the one-line text printed on stderr. Records
//! are counted in grid order, so the summary does not depend on the thread count.

use super::point::{Analysis, CablePoint, InfeasibleCause, PointRecord, PointStatus};
use super::refine::RefineStats;
use crate::cable::TensionModel;
use crate::distribution::Recovery;
use crate::margin::Closure;
use std::collections::BTreeMap;

/// Where the largest tension of a run occurred.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MaxTension {
    /// The tension (N).
    pub value: f64,
    /// The platform centre (m).
    pub position: [f64; 3],
    /// The load case.
    pub case: String,
    /// The cable.
    pub cable: String,
}

/// An extreme value of a cable quantity over a run and where it occurred.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Extreme {
    /// The value (SI units of the quantity).
    pub value: f64,
    /// The platform centre (m).
    pub position: [f64; 3],
    /// The load case, where it applies.
    pub case: Option<String>,
    /// The cable, where it applies.
    pub cable: Option<String>,
}

/// Cable-model figures of a run (docs/model.md 6), for an elastic tension model.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct CableSummary {
    /// The tension model.
    pub model: String,
    /// Largest elongation `L - l` (m).
    pub max_elongation: Option<Extreme>,
    /// Largest `|l_linear - l_log|` (m) between the two models at the same tensions.
    pub max_model_difference: Option<Extreme>,
    /// Smallest eigenvalue of the platform stiffness over feasible points (worst case).
    pub min_stiffness: Option<Extreme>,
    /// Largest translational compliance displacement `|K^-1 w_req|` (m).
    pub max_compliance_displacement: Option<Extreme>,
}

/// The volume of a run's workspaces (m^dimensions).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Volume {
    /// Axes with more than one grid point: 3 for a volume (m^3), 2 for an area (m^2).
    pub dimensions: usize,
    /// The volume of one voxel: the product of the steps of those axes.
    pub voxel: f64,
    /// The wrench-feasible workspace: feasible voxels times the voxel volume, or for a
    /// refined map its estimate from the leaf cells ([`RefineStats::feasible_volume`]).
    pub wrench_feasible: f64,
    /// For a refined map, a bracket of the WFW's volume: the leaf cells whose corners
    /// are all feasible (inside) and those with any feasible corner (outside).
    pub wrench_feasible_bracket: Option<[f64; 2]>,
    /// The wrench-closure workspace: closed voxels times the voxel volume.
    pub wrench_closure: Option<f64>,
}

/// What a run found under the calibration's uncertainty (`analyze --uncertainty`).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct RobustSummary {
    /// `sampled` or `linear`.
    pub method: String,
    /// Sampled: the number of parameter draws; linear: of perturbed configs (two per
    /// principal direction of the covariance).
    pub configs: usize,
    /// Sampled: the seed of the draws.
    pub seed: Option<u64>,
    /// Sampled: the criterion `p_feasible >= confidence`.
    pub confidence: Option<f64>,
    /// Linear: the sigmas of the worst case.
    pub k: Option<f64>,
    /// The report's parameters that perturb the config.
    pub parameters: Vec<String>,
    /// The report's parameters held at their fitted values (not in the analysis).
    pub held: Vec<String>,
    /// Robustly feasible points (when there is a criterion).
    pub robust: u64,
    /// Mean `p_feasible` over all points (sampled).
    pub mean_p_feasible: Option<f64>,
    /// The robust workspace's volume: robust voxels times the voxel volume.
    pub robust_volume: Option<f64>,
    /// `robust / feasible`: the robust workspace against the nominal one.
    pub robust_to_nominal: Option<f64>,
    #[serde(skip)]
    sum_p: f64,
    #[serde(skip)]
    criterion: bool,
}

/// Counts and extremes of a run, accumulated in grid order (so deterministic).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Points evaluated.
    pub points: u64,
    /// Points in the WFW.
    pub feasible: u64,
    /// Points proved outside the WFW.
    pub infeasible: u64,
    /// Infeasible points where only `tension_max` stands in the way.
    pub infeasible_tension_max: u64,
    /// Infeasible points where no tensions >= `tension_min` hold the platform.
    pub infeasible_tension_min: u64,
    /// Infeasible points of an under-actuated robot whose equilibrium is unstable
    /// (only written when there are some).
    #[serde(skip_serializing_if = "is_zero")]
    pub infeasible_unstable: u64,
    /// Points with an invalid pose.
    pub invalid_pose: u64,
    /// Points without a verdict.
    pub solver_error: u64,
    /// Points where a cable touches another, the platform or an obstacle (only
    /// written when there are some).
    #[serde(skip_serializing_if = "is_zero")]
    pub interference: u64,
    /// Those points by cause (`cable_cable`, `cable_platform`, `obstacle`).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub interference_causes: BTreeMap<String, u64>,
    /// `feasible / points`.
    pub feasible_fraction: f64,
    /// The largest tension over feasible points.
    pub max_tension: Option<MaxTension>,
    /// Mean over feasible points of the per-point largest tension (N).
    pub mean_max_tension: Option<f64>,
    /// Solves settled by each recovery step.
    pub recovered: BTreeMap<String, u64>,
    /// Reasons of `solver_error` points and their counts.
    pub solver_error_reasons: BTreeMap<String, u64>,
    /// Wall time of the evaluation and output (s).
    pub wall_seconds: f64,
    /// Points per second.
    pub points_per_second: f64,
    /// Threads used.
    pub threads: usize,
    /// Load cases (box vertices counted singly).
    pub load_cases: usize,
    /// Solver method.
    pub solver: String,
    /// Cable-model figures; `None` for a rigid cable.
    pub cable: Option<CableSummary>,
    /// What a boundary refinement evaluated (`analyze --refine`).
    pub refine: Option<RefineStats>,
    /// The workspace volume, where the points lie on a grid ([`Summary::set_volume`])
    /// with at least one axis of more than one point (a single point has none).
    pub volume: Option<Volume>,
    /// Points in the wrench-closure workspace, under `[analysis] condition =
    /// "wrench_closure"`.
    pub wrench_closure: Option<u64>,
    /// Under the calibration's uncertainty, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<RobustSummary>,
    #[serde(skip)]
    sum_max_tension: f64,
}

impl Summary {
    /// Counts `rec`, the next record in grid order, of `analysis`.
    pub(super) fn add(&mut self, rec: &PointRecord, analysis: &Analysis<'_>) {
        let config = analysis.config;
        self.points += 1;
        if let (Some(u), Some(r)) = (self.uncertainty.as_mut(), rec.robust) {
            u.sum_p += r.p_feasible.unwrap_or(0.0);
            u.robust += u64::from(r.robust == Some(true));
        }
        match rec.status {
            PointStatus::Feasible => {
                self.feasible += 1;
                self.sum_max_tension += rec.max_tension;
                if let (Some(cs), Some(cp)) = (self.cable.as_mut(), rec.cable.as_ref()) {
                    cs.add(rec.position, cp, analysis);
                }
                if self
                    .max_tension
                    .as_ref()
                    .is_none_or(|m| rec.max_tension > m.value)
                {
                    self.max_tension = Some(MaxTension {
                        value: rec.max_tension,
                        position: rec.position,
                        case: analysis.load_cases()[rec.worst_case].name.clone(),
                        cable: config.routes[rec.worst_cable].name.clone(),
                    });
                }
            }
            PointStatus::Infeasible => {
                self.infeasible += 1;
                match rec.cause {
                    Some(InfeasibleCause::TensionMax) => self.infeasible_tension_max += 1,
                    Some(InfeasibleCause::TensionMin) => self.infeasible_tension_min += 1,
                    _ => {}
                }
            }
            PointStatus::Interference => {
                self.interference += 1;
                if let Some(c) = rec.cause {
                    *self
                        .interference_causes
                        .entry(c.name().to_string())
                        .or_default() += 1;
                }
            }
            PointStatus::InvalidPose => self.invalid_pose += 1,
            PointStatus::SolverError => {
                self.solver_error += 1;
                *self
                    .solver_error_reasons
                    .entry(rec.detail.clone())
                    .or_default() += 1;
            }
        }
        if let Some(c) = rec.closure {
            *self.wrench_closure.get_or_insert(0) += u64::from(c == Closure::Closed);
        }
        for (k, &count) in rec.recoveries.iter().enumerate() {
            if count > 0 {
                let name = Recovery::ALL[k].name();
                *self.recovered.entry(name.to_string()).or_default() += u64::from(count);
            }
        }
    }

    /// Derives the fractions and rates once every record is counted, after `wall` s.
    pub(super) fn finish(&mut self, wall: f64) {
        self.feasible_fraction = if self.points > 0 {
            self.feasible as f64 / self.points as f64
        } else {
            0.0
        };
        self.mean_max_tension =
            (self.feasible > 0).then(|| self.sum_max_tension / self.feasible as f64);
        if let Some(u) = self.uncertainty.as_mut() {
            if u.method == crate::uncertainty::Method::Sampled.name() && self.points > 0 {
                u.mean_p_feasible = Some(u.sum_p / self.points as f64);
            }
            if u.criterion && self.feasible > 0 {
                u.robust_to_nominal = Some(u.robust as f64 / self.feasible as f64);
            }
        }
        self.wall_seconds = wall;
        self.points_per_second = if wall > 0.0 {
            self.points as f64 / wall
        } else {
            0.0
        };
    }

    /// Sets [`Summary::volume`] from the grid of the run's points (the config's grid;
    /// for a refinement, its leaf cells in [`Summary::refine`]).
    pub fn set_volume(&mut self, grid: &crate::grid::Grid) {
        let axes: Vec<usize> = (0..3).filter(|&a| grid.counts[a] > 1).collect();
        // NB: a single point has no extent; the empty product would call it 1 m^0.
        if axes.is_empty() && self.refine.is_none() {
            self.volume = None;
            return;
        }
        let voxel: f64 = axes.iter().map(|&a| grid.step[a]).product();
        let closure = self.wrench_closure.map(|n| n as f64 * voxel);
        if let Some(u) = self.uncertainty.as_mut().filter(|u| u.criterion) {
            u.robust_volume = Some(u.robust as f64 * voxel);
        }
        self.volume = Some(match &self.refine {
            Some(r) => Volume {
                dimensions: r.dimensions,
                voxel,
                wrench_feasible: r.feasible_volume,
                wrench_feasible_bracket: Some([r.inside_volume, r.outside_volume]),
                wrench_closure: None,
            },
            None => Volume {
                dimensions: axes.len(),
                voxel,
                wrench_feasible: self.feasible as f64 * voxel,
                wrench_feasible_bracket: None,
                wrench_closure: closure,
            },
        });
    }

    /// The one-line summary printed on stderr.
    pub fn line(&self) -> String {
        let mut s = format!(
            "{} point{}, {} feasible ({:.1} %{})",
            self.points,
            if self.points == 1 { "" } else { "s" },
            self.feasible,
            100.0 * self.feasible_fraction,
            // NB: a refinement evaluates the boundary densely: a fraction of its points
            // is not a fraction of the workspace.
            if self.refine.is_some() {
                " of the evaluated points"
            } else {
                ""
            }
        );
        if self.infeasible > 0 {
            s += &format!(
                ", {} infeasible ({} by tension_max, {} by tension_min",
                self.infeasible, self.infeasible_tension_max, self.infeasible_tension_min
            );
            if self.infeasible_unstable > 0 {
                s += &format!(", {} unstable", self.infeasible_unstable);
            }
            s.push(')');
        }
        if self.invalid_pose > 0 {
            s += &format!(", {} invalid_pose", self.invalid_pose);
        }
        if self.solver_error > 0 {
            s += &format!(", {} solver_error", self.solver_error);
        }
        if self.interference > 0 {
            let parts: Vec<String> = self
                .interference_causes
                .iter()
                .map(|(k, v)| format!("{v} {k}"))
                .collect();
            s += &format!(
                ", {} interference ({})",
                self.interference,
                parts.join(", ")
            );
        }
        match &self.max_tension {
            Some(m) => {
                s += &format!(
                    "; largest tension {:.1} N ({} at ({}, {}, {}), {})",
                    m.value, m.cable, m.position[0], m.position[1], m.position[2], m.case
                );
            }
            None => s += "; no feasible point",
        }
        if let Some(mean) = self.mean_max_tension {
            s += &format!("; mean per-point largest {mean:.1} N");
        }
        if let Some(c) = &self.cable {
            if let Some(e) = &c.max_elongation {
                s += &format!("; largest elongation {:.3} mm", 1e3 * e.value);
            }
            if let Some(k) = &c.min_stiffness {
                s += &format!(
                    "; smallest stiffness eigenvalue {:.4e} (mixed units: N/m for translations, N m/rad for rotations{})",
                    k.value,
                    // NB: a zero eigenvalue is a motion no cable resists, not a bug.
                    if k.value.abs() < 1e-9 {
                        "; 0: the platform can move in some direction without stretching a cable, as a crane swings"
                    } else {
                        ""
                    }
                );
            }
        }
        if !self.recovered.is_empty() {
            let parts: Vec<String> = self
                .recovered
                .iter()
                .map(|(k, v)| {
                    let what = crate::distribution::Recovery::ALL
                        .iter()
                        .find(|r| r.name() == k)
                        .map_or(k.as_str(), |r| r.description());
                    format!("{v} {} {what}", if *v == 1 { "point" } else { "points" })
                })
                .collect();
            s += &format!("; {}", parts.join(", "));
        }
        let extent = |dimensions: usize| Extent::of(dimensions);
        if let (Some(v), None) = (&self.volume, &self.refine) {
            if let Some(e) = extent(v.dimensions) {
                s += &format!("; workspace {} {:.6} {}", e.name, v.wrench_feasible, e.unit);
                if let Some(c) = v.wrench_closure {
                    s += &format!(", wrench-closure workspace {c:.6} {}", e.unit);
                }
            }
        }
        if let Some(u) = &self.uncertainty {
            s += &format!("; under the calibration's uncertainty ({}", u.method);
            if let Some(p) = u.mean_p_feasible {
                s += &format!(", {} draws: mean p_feasible {p:.4}", u.configs);
            }
            match (u.confidence, u.k) {
                (Some(c), _) => s += &format!(", robust at p_feasible >= {c}"),
                (None, Some(k)) => s += &format!(", robust at margin - {k} sigma > 0"),
                _ => {}
            }
            s += ")";
            if u.criterion {
                s += &format!(": {} robust points", u.robust);
                let dims = self.volume.as_ref().map_or(0, |v| v.dimensions);
                if let (Some(v), Some(e)) = (u.robust_volume, extent(dims)) {
                    s += &format!(", robust {} {v:.6} {}", e.name, e.unit);
                }
                if let Some(r) = u.robust_to_nominal {
                    s += &format!(" ({:.1} % of the nominal workspace)", 100.0 * r);
                }
            }
        }
        let refined = self.refine.as_ref().and_then(|r| extent(r.dimensions));
        if let (Some(v), Some(e)) = (
            self.volume.as_ref().and_then(|v| v.wrench_feasible_bracket),
            refined,
        ) {
            s += &format!(
                "; its leaf cells bracket the {} from {:.6} (all corners feasible) to {:.6} {} (any corner)",
                e.name, v[0], v[1], e.unit
            );
        }
        if let Some(r) = &self.refine {
            let evaluated: u64 = r.points_per_level.iter().sum();
            s += &format!(
                "; refined {} level{}: {} points evaluated, {:.3} % of the {} of the full grid at the finest step",
                r.points_per_level.len() - 1,
                if r.points_per_level.len() == 2 { "" } else { "s" },
                evaluated,
                100.0 * evaluated as f64 / r.full_fine_points as f64,
                r.full_fine_points,
            );
            if let Some(e) = refined {
                s += &format!(
                    "; workspace {} {:.6} {} (each leaf cell at its own size, times its share of feasible corners)",
                    e.name, r.feasible_volume, e.unit
                );
            }
        }
        s += &format!(
            "; {:.3} s, {:.0} points/s, {} thread{}",
            self.wall_seconds,
            self.points_per_second,
            self.threads,
            if self.threads == 1 { "" } else { "s" }
        );
        s
    }
}

/// How the summary names the extent of a workspace of `dimensions` grid axes (those with
/// more than one point).
#[derive(Clone, Copy)]
struct Extent {
    /// `volume`, `area` or `length`.
    name: &'static str,
    /// Its unit.
    unit: &'static str,
}

impl Extent {
    /// The words for `dimensions` axes; `None` for a single point, which has no extent.
    fn of(dimensions: usize) -> Option<Extent> {
        let (name, unit) = match dimensions {
            0 => return None,
            1 => ("length", "m"),
            2 => ("area", "m^2"),
            _ => ("volume", "m^3"),
        };
        Some(Extent { name, unit })
    }
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

impl CableSummary {
    fn add(&mut self, position: [f64; 3], cp: &CablePoint, analysis: &Analysis<'_>) {
        let extreme = |value, case: Option<usize>, cable: Option<usize>| Extreme {
            value,
            position,
            case: case.map(|c| analysis.load_cases()[c].name.clone()),
            cable: cable.map(|i| analysis.config.routes[i].name.clone()),
        };
        let (e, i, c) = cp.max_elongation;
        if self.max_elongation.as_ref().is_none_or(|m| e > m.value) {
            self.max_elongation = Some(extreme(e, Some(c), Some(i)));
        }
        let (d, i, c) = cp.max_model_difference;
        if self
            .max_model_difference
            .as_ref()
            .is_none_or(|m| d > m.value)
        {
            self.max_model_difference = Some(extreme(d, Some(c), Some(i)));
        }
        // NB: an infinite k_min was not computed: proved above another point's.
        if cp.k_min.is_finite()
            && self
                .min_stiffness
                .as_ref()
                .is_none_or(|m| cp.k_min < m.value)
        {
            self.min_stiffness = Some(extreme(cp.k_min, None, None));
        }
        if let Some((d, c)) = cp.max_compliance {
            if self
                .max_compliance_displacement
                .as_ref()
                .is_none_or(|m| d > m.value)
            {
                self.max_compliance_displacement = Some(extreme(d, Some(c), None));
            }
        }
    }
}

impl Summary {
    /// An empty summary of a run of `analysis` in the current rayon pool.
    pub(super) fn start(analysis: &Analysis<'_>) -> Summary {
        let config = analysis.config;
        Summary {
            threads: rayon::current_num_threads(),
            load_cases: analysis.load_cases().len(),
            solver: config.solver.method.name().to_string(),
            cable: (config.cable.model != TensionModel::Rigid).then(|| CableSummary {
                model: config.cable.model.name().to_string(),
                ..CableSummary::default()
            }),
            uncertainty: analysis.robustness.map(|r| {
                let sampled = r.method == crate::uncertainty::Method::Sampled;
                RobustSummary {
                    method: r.method.name().to_string(),
                    configs: r.analyses.len(),
                    confidence: r.confidence.filter(|_| sampled),
                    k: (!sampled).then_some(r.k),
                    criterion: !sampled || r.confidence.is_some(),
                    ..RobustSummary::default()
                }
            }),
            ..Summary::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn minimal() -> Config {
        Config::load("configs/minimal.toml".as_ref(), &[]).unwrap()
    }

    fn record(status: PointStatus, position: [f64; 3]) -> PointRecord {
        PointRecord::blank(position, status)
    }

    fn feasible(position: [f64; 3], max: f64, cable: usize) -> PointRecord {
        PointRecord {
            max_tension: max,
            min_tension: 1.0,
            worst_cable: cable,
            ..record(PointStatus::Feasible, position)
        }
    }

    fn infeasible(cause: Option<InfeasibleCause>) -> PointRecord {
        PointRecord {
            cause,
            failed_case: Some(0),
            ..record(PointStatus::Infeasible, [0.0; 3])
        }
    }

    /// Hand-made records: two feasible (the larger tension on cable F), three infeasible
    /// (one per cause, one without), one invalid pose, two solver errors.
    fn records() -> Vec<PointRecord> {
        let mut recovered = feasible([0.0, 0.0, 0.5], 10.0, 2);
        recovered.recoveries = [0, 3, 0, 1];
        let error = PointRecord {
            detail: "no convergence".into(),
            ..record(PointStatus::SolverError, [0.0; 3])
        };
        vec![
            recovered,
            infeasible(Some(InfeasibleCause::TensionMax)),
            feasible([0.1, 0.0, 0.5], 20.0, 5),
            infeasible(Some(InfeasibleCause::TensionMin)),
            infeasible(None),
            record(PointStatus::InvalidPose, [0.0; 3]),
            error.clone(),
            error,
        ]
    }

    /// The summary of [`records`], finished as after 2 s.
    fn summed(analysis: &Analysis) -> Summary {
        let mut s = Summary::start(analysis);
        for r in &records() {
            s.add(r, analysis);
        }
        s.finish(2.0);
        s
    }

    #[test]
    fn counts_and_extremes_of_hand_made_records() {
        let config = minimal();
        let analysis = Analysis::new(&config);
        let s = summed(&analysis);
        assert_eq!(
            (
                s.points,
                s.feasible,
                s.infeasible,
                s.invalid_pose,
                s.solver_error
            ),
            (8, 2, 3, 1, 2)
        );
        assert_eq!((s.infeasible_tension_max, s.infeasible_tension_min), (1, 1));
        assert_eq!(s.feasible_fraction, 0.25);
        assert_eq!(s.mean_max_tension, Some(15.0));
        assert_eq!(s.points_per_second, 4.0);
        let m = s.max_tension.as_ref().unwrap();
        assert_eq!(
            (m.value, m.position, m.cable.as_str(), m.case.as_str()),
            (20.0, [0.1, 0.0, 0.5], "F", "x5")
        );
        assert_eq!(s.solver_error_reasons.get("no convergence"), Some(&2));
        assert_eq!(s.recovered.len(), 2);
        assert_eq!(s.recovered[Recovery::ALL[1].name()], 3);
        assert_eq!(s.recovered[Recovery::ALL[3].name()], 1);
        assert_eq!((s.load_cases, s.solver.as_str()), (1, "auto"));
        assert!(s.cable.is_none(), "a rigid cable has no cable figures");
    }

    #[test]
    fn the_line_says_every_count() {
        let config = minimal();
        let analysis = Analysis::new(&config);
        let mut s = summed(&analysis);
        s.threads = 1;
        // alt_settings (3 points) sorts before clarabel_fallback (1 point).
        let (first, second) = (Recovery::ALL[1], Recovery::ALL[3]);
        assert!(first.name() < second.name());
        assert_eq!(
            s.line(),
            format!(
                "8 points, 2 feasible (25.0 %), 3 infeasible (1 by tension_max, 1 by tension_min), \
                 1 invalid_pose, 2 solver_error; largest tension 20.0 N (F at (0.1, 0, 0.5), x5); \
                 mean per-point largest 15.0 N; 3 points {}, 1 point {}; \
                 2.000 s, 4 points/s, 1 thread",
                first.description(),
                second.description()
            )
        );
    }

    #[test]
    fn no_feasible_point_is_said_and_has_no_mean() {
        let config = minimal();
        let analysis = Analysis::new(&config);
        let mut s = Summary::start(&analysis);
        s.add(&infeasible(None), &analysis);
        s.finish(0.0);
        assert_eq!(s.mean_max_tension, None);
        assert_eq!(s.points_per_second, 0.0);
        s.threads = 2;
        assert_eq!(
            s.line(),
            "1 point, 0 feasible (0.0 %), 1 infeasible (0 by tension_max, 0 by tension_min); \
             no feasible point; 0.000 s, 0 points/s, 2 threads"
        );
    }

    /// Equal largest tensions: the first in grid order is kept, so the summary depends
    /// on the order of the records and on nothing else.
    #[test]
    fn a_tie_keeps_the_first_point_in_order() {
        let config = minimal();
        let analysis = Analysis::new(&config);
        let mut s = Summary::start(&analysis);
        s.add(&feasible([0.1, 0.0, 0.5], 20.0, 5), &analysis);
        s.add(&feasible([0.2, 0.0, 0.5], 20.0, 1), &analysis);
        let m = s.max_tension.unwrap();
        assert_eq!((m.position, m.cable.as_str()), ([0.1, 0.0, 0.5], "F"));
    }
}
