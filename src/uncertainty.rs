//! Calibration uncertainty carried into the workspace (`analyze --uncertainty`): the
//! covariance of a `fit --report` ([`crate::fit::report::covariance_json`]) read as a
//! Gaussian over the fitted parameters, applied to the analysed config as perturbations
//! of the geometry it describes.
//!
//! Parameters that enter the analysis: the pulley points (`pulley_position.C.x|y|z`),
//! the pulley radius (`pulley_radius.radius`, common, or `pulley_radius.C.radius` per
//! pulley) and the platform anchors (`anchor_position.C.x|y|z`). Every other fitted
//! parameter (encoder offsets, scales, drift, frame, lag, elasticity, sag, ...) is held
//! at its fitted value: the marginal of a Gaussian over a subset is the sub-matrix of
//! its covariance, so leaving them out changes nothing else. The perturbation is added
//! to the analysed config (the fitted one, `fit -o`): a draw is `config + L z`.
//!
//! Draws ([`Uncertainty::draws`]): `L = V sqrt(Lambda)` from the eigen-decomposition of
//! the covariance (a positive semi-definite matrix, singular where the fit truncated a
//! direction), `z` standard normal from [`SplitMix64`] and the Box-Muller transform:
//! the same seed gives the same draws on every platform and thread count. A draw that
//! would make a pulley radius negative is rejected and drawn again (the distribution
//! is the Gaussian truncated to radii >= 0).

use crate::config::Config;
use crate::error::{Error, Result};
use crate::random::SplitMix64;
use nalgebra::{DMatrix, DVector, Vector3};
use std::path::Path;

/// Draws per point by default.
pub const DEFAULT_SAMPLES: usize = 64;
/// The most draws a run accepts (each one costs about one point's evaluation).
pub const MAX_SAMPLES: usize = 100_000;
/// Rejected draws (a negative radius) allowed per accepted one before giving up.
pub const MAX_REJECTIONS: usize = 1000;

/// How the uncertainty is carried to each point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// `N` draws of the parameters, every point evaluated with each: `p_feasible`.
    #[default]
    Sampled,
    /// The first-order worst case of the capacity margin within `k` sigma.
    Linear,
}

impl Method {
    /// The name on the command line and in the summary.
    pub fn name(self) -> &'static str {
        match self {
            Method::Sampled => "sampled",
            Method::Linear => "linear",
        }
    }
}

/// What `analyze --uncertainty` was asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct UncertaintyOptions {
    /// The `fit --report` JSON.
    pub report: std::path::PathBuf,
    /// Draws (sampled method).
    pub samples: usize,
    /// Seed of the draws.
    pub seed: u64,
    /// A point is robust when `p_feasible >= confidence` (sampled method).
    pub confidence: Option<f64>,
    /// Sampled or linear.
    pub method: Method,
    /// Sigmas of the linear worst case.
    pub k: f64,
}

impl UncertaintyOptions {
    /// Checks the numbers: `samples` in `1..=MAX_SAMPLES`, `confidence` in `(0, 1]`,
    /// `k` finite and >= 0.
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_SAMPLES).contains(&self.samples) {
            return Err(Error::option(
                "samples",
                self.samples,
                format!("must be in 1..={MAX_SAMPLES}"),
            ));
        }
        if let Some(p) = self.confidence {
            if !(p > 0.0 && p <= 1.0) {
                return Err(Error::option(
                    "confidence",
                    p,
                    "must be a probability in (0, 1], e.g. 0.95",
                ));
            }
        }
        if !(self.k.is_finite() && self.k >= 0.0) {
            return Err(Error::option(
                "k",
                self.k,
                "must be a finite number of sigmas >= 0",
            ));
        }
        Ok(())
    }

    /// The text the run hash adds for these options (the report by its content).
    pub fn hash_text(&self, report_text: &str) -> String {
        let report = crate::export::meta::fnv1a64(report_text.as_bytes());
        match self.method {
            Method::Sampled => format!(
                "# uncertainty=sampled report={report:016x} samples={} seed={} confidence={:?}\n",
                self.samples, self.seed, self.confidence
            ),
            Method::Linear => format!("# uncertainty=linear report={report:016x} k={}\n", self.k),
        }
    }
}

/// A config quantity a fitted parameter perturbs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// Coordinate `axis` of cable `cable`'s pulley point.
    Pulley {
        /// Cable index.
        cable: usize,
        /// 0, 1, 2 for x, y, z.
        axis: usize,
    },
    /// Coordinate `axis` of cable `cable`'s platform anchor (platform frame).
    Anchor {
        /// Cable index.
        cable: usize,
        /// 0, 1, 2 for x, y, z.
        axis: usize,
    },
    /// Every pulley's radius.
    CommonRadius,
    /// One pulley's radius.
    Radius {
        /// Cable index.
        cable: usize,
    },
}

/// The report's parameters that perturb the config, and their covariance.
#[derive(Debug, Clone)]
pub struct Uncertainty {
    /// The report's file name, for messages.
    pub file: String,
    /// The report's names of the targets, in order.
    pub names: Vec<String>,
    /// What each perturbs.
    pub targets: Vec<Target>,
    /// Their covariance (the report's sub-matrix).
    pub covariance: DMatrix<f64>,
    /// The report's parameters held at their fitted values (they do not enter the
    /// analysis).
    pub held: Vec<String>,
    /// The report's text (for the run hash).
    pub text: String,
}

/// Where a report's parameter `name` acts in `config`: `Ok(None)` for a parameter that
/// does not enter the analysis, `Err` for one naming a cable the config lacks.
fn target_of(config: &Config, name: &str) -> std::result::Result<Option<Target>, String> {
    let cable = |c: &str| {
        config
            .routes
            .iter()
            .position(|r| r.name == c)
            .ok_or_else(|| format!("names cable {c:?}, which the config does not have"))
    };
    let axis = |a: &str| match a {
        "x" => Ok(0),
        "y" => Ok(1),
        "z" => Ok(2),
        _ => Err(format!("axis {a:?} is not x, y or z")),
    };
    let Some((effect, rest)) = name.split_once('.') else {
        return Ok(None);
    };
    Ok(Some(match effect {
        "pulley_position" | "anchor_position" => {
            let (c, a) = rest
                .rsplit_once('.')
                .ok_or_else(|| "expected CABLE.x|y|z".to_string())?;
            let (cable, axis) = (cable(c)?, axis(a)?);
            if effect == "pulley_position" {
                Target::Pulley { cable, axis }
            } else {
                Target::Anchor { cable, axis }
            }
        }
        "pulley_radius" if rest == "radius" => Target::CommonRadius,
        "pulley_radius" => match rest.rsplit_once('.') {
            Some((c, "radius")) => Target::Radius { cable: cable(c)? },
            _ => return Err("expected radius or CABLE.radius".into()),
        },
        _ => return Ok(None),
    }))
}

/// A report's pulley points and anchors within this fraction of the robot's size of
/// the analysed config's are of the same robot: a fit moves them by centimetres, another
/// robot's differ by its size.
pub const SAME_GEOMETRY: f64 = 0.1;

/// Whether the report's `robot` block (name, cables, pulley points and anchors of the
/// declared robot of the fit) is the analysed `config`; `Err` says how it differs.
fn same_robot(robot: &serde_json::Value, config: &Config) -> std::result::Result<(), String> {
    let name = robot.get("name").and_then(|n| n.as_str());
    if let (Some(theirs), Some(ours)) = (name, config.name.as_deref()) {
        if theirs != ours {
            return Err(format!(
                "the report is of the robot {theirs:?}, the config of {ours:?}: a fit's covariance holds only for the robot it was fitted on"
            ));
        }
    }
    let cables: Option<Vec<&str>> = robot
        .get("cables")
        .and_then(|c| c.as_array())
        .map(|c| c.iter().filter_map(|v| v.as_str()).collect());
    let ours: Vec<&str> = config.routes.iter().map(|r| r.name.as_str()).collect();
    if let Some(theirs) = cables {
        if theirs != ours {
            return Err(format!(
                "the report's cables are {} and the config's {}: another robot",
                theirs.join(", "),
                ours.join(", ")
            ));
        }
    }
    let tol = SAME_GEOMETRY * crate::fit::effects::robot_extent(config);
    for (key, what) in [("pulleys", "pulley point"), ("anchors", "anchor")] {
        let Some(points) = robot.get(key).and_then(|p| p.as_array()) else {
            continue;
        };
        for (r, p) in config.routes.iter().zip(points) {
            let theirs: Option<Vec<f64>> = p
                .as_array()
                .filter(|a| a.len() == 3)
                .and_then(|a| a.iter().map(|v| v.as_f64()).collect());
            let Some(t) = theirs else {
                return Err(format!(
                    "`robot.{key}` of cable {} is not 3 numbers",
                    r.name
                ));
            };
            let ours = if key == "pulleys" {
                r.pulley.point
            } else {
                r.anchor
            };
            let d = (Vector3::new(t[0], t[1], t[2]) - ours).norm();
            if d > tol {
                return Err(format!(
                    "the {what} of cable {} is ({:.4}, {:.4}, {:.4}) m in the report and ({:.4}, {:.4}, {:.4}) m in the config, {d:.3} m apart (more than {SAME_GEOMETRY} of the robot's size, {tol:.3} m): a report of another robot",
                    r.name, t[0], t[1], t[2], ours.x, ours.y, ours.z
                ));
            }
        }
    }
    Ok(())
}

impl Uncertainty {
    /// The uncertainty of `config` from the report at `path` (its `covariance`).
    pub fn read(path: &Path, config: &Config) -> Result<Self> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::io("cannot read the uncertainty report", path, e))?;
        Self::from_report(&text, &file, config)
    }

    /// The uncertainty of `config` from a report's JSON `text` (`file` names it).
    pub fn from_report(text: &str, file: &str, config: &Config) -> Result<Self> {
        let bad = |what: String| {
            Error::data(
                file,
                None,
                Some("covariance"),
                what,
                "a `fit --report` JSON with a `covariance` object (parameters, matrix)",
            )
        };
        let json: serde_json::Value =
            serde_json::from_str(text).map_err(|e| bad(format!("not JSON: {e}")))?;
        if let Some(robot) = json.get("robot") {
            same_robot(robot, config).map_err(|why| {
                Error::data(
                    file,
                    None,
                    Some("robot"),
                    why,
                    "a `fit --report` of the robot being analysed (its fitted config, `fit -o`)",
                )
            })?;
        }
        let cov = json.get("covariance").ok_or_else(|| {
            bad("no `covariance` (a report of an older fit? run fit --report again)".into())
        })?;
        let names: Vec<String> = cov
            .get("parameters")
            .and_then(|p| p.as_array())
            .ok_or_else(|| bad("no `parameters` list".into()))?
            .iter()
            .map(|v| v.as_str().map(str::to_string))
            .collect::<Option<_>>()
            .ok_or_else(|| bad("`parameters` holds a non-string".into()))?;
        let np = names.len();
        let rows = cov
            .get("matrix")
            .and_then(|m| m.as_array())
            .ok_or_else(|| bad("no `matrix`".into()))?;
        if rows.len() != np {
            return Err(bad(format!(
                "`matrix` has {} rows for {np} parameters",
                rows.len()
            )));
        }
        let mut full = DMatrix::zeros(np, np);
        for (a, row) in rows.iter().enumerate() {
            let row = row
                .as_array()
                .filter(|r| r.len() == np)
                .ok_or_else(|| bad(format!("`matrix` row {a} is not {np} numbers")))?;
            for (b, v) in row.iter().enumerate() {
                // NB: null is the report's way of writing a non-finite number: an
                // unseen parameter's entries are zero, so null here is a broken matrix.
                let x = v
                    .as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad(format!("`matrix`[{a}][{b}] is not a finite number")))?;
                full[(a, b)] = x;
            }
        }
        for a in 0..np {
            if full[(a, a)] < 0.0 {
                return Err(bad(format!("the variance of {} is negative", names[a])));
            }
            for b in 0..a {
                let (x, y) = (full[(a, b)], full[(b, a)]);
                if (x - y).abs()
                    > 1e-9 * (full[(a, a)] * full[(b, b)]).sqrt().max(f64::MIN_POSITIVE)
                {
                    return Err(bad(format!(
                        "not symmetric: {} and {} have {x} and {y}",
                        names[a], names[b]
                    )));
                }
            }
        }
        // NB: a repeated name or an effect `fit` does not have was read (or held) as
        // it came, silently.
        for (j, n) in names.iter().enumerate() {
            if let Some(i) = names[..j].iter().position(|o| o == n) {
                return Err(bad(format!(
                    "parameter {n:?} appears twice in `parameters` (entries {} and {})",
                    i + 1,
                    j + 1
                )));
            }
            let effect = n.split_once('.').map(|(e, _)| e);
            let known = effect.is_some_and(|e| {
                crate::fit::robot::Effect::ALL
                    .iter()
                    .chain(std::iter::once(&crate::fit::robot::Effect::ENCODER_ZERO))
                    .any(|k| k.name() == e)
            });
            if !known {
                let mut list: Vec<&str> = crate::fit::robot::Effect::ALL
                    .iter()
                    .map(|e| e.name())
                    .collect();
                list.dedup();
                list.push(crate::fit::robot::Effect::ENCODER_ZERO.name());
                return Err(bad(format!(
                    "parameter {n:?} is not EFFECT.PARAMETER of an effect `fit` knows (one of {})",
                    list.join(", ")
                )));
            }
        }
        let mut keep = Vec::new();
        let mut targets = Vec::new();
        let mut held = Vec::new();
        for (j, n) in names.iter().enumerate() {
            match target_of(config, n).map_err(|why| bad(format!("parameter {n:?} {why}")))? {
                Some(t) => {
                    keep.push(j);
                    targets.push(t);
                }
                None => held.push(n.clone()),
            }
        }
        let covariance = DMatrix::from_fn(keep.len(), keep.len(), |a, b| {
            0.5 * (full[(keep[a], keep[b])] + full[(keep[b], keep[a])])
        });
        if keep.len() > 1 {
            let eig = covariance.clone().symmetric_eigen();
            let top = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
            let low = eig.eigenvalues.iter().copied().fold(0.0, f64::min);
            // NB: a covariance is positive semi-definite; rounding of the report's
            // digits leaves eigenvalues of about 1e-16 of the largest below zero.
            if low < -1e-9 * top {
                return Err(bad(format!(
                    "not positive semi-definite: an eigenvalue of {low:e} against the largest {top:e}"
                )));
            }
        }
        Ok(Uncertainty {
            file: file.to_string(),
            names: keep.iter().map(|&j| names[j].clone()).collect(),
            targets,
            covariance,
            held,
            text: text.to_string(),
        })
    }

    /// The principal directions of the covariance with a positive variance:
    /// `(sigma_k, v_k)`, `Sigma = sum sigma_k^2 v_k v_k^T`, largest first.
    pub fn principal(&self) -> Vec<(f64, DVector<f64>)> {
        let p = self.targets.len();
        if p == 0 {
            return Vec::new();
        }
        let eig = self.covariance.clone().symmetric_eigen();
        let top = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
        let mut dirs: Vec<(f64, DVector<f64>)> = (0..p)
            // NB: eigenvalues below rounding of the largest are the zero directions of
            // a singular covariance, not variances.
            .filter(|&k| eig.eigenvalues[k] > 1e-14 * top)
            .map(|k| {
                (
                    eig.eigenvalues[k].sqrt(),
                    eig.eigenvectors.column(k).into_owned(),
                )
            })
            .collect();
        dirs.sort_by(|a, b| b.0.total_cmp(&a.0));
        dirs
    }

    /// `config` perturbed by `delta` (one entry per target); `None` where a radius
    /// would be negative.
    pub fn apply(&self, config: &Config, delta: &[f64]) -> Option<Config> {
        let mut c = config.clone();
        for (t, &d) in self.targets.iter().zip(delta) {
            match *t {
                Target::Pulley { cable, axis } => c.routes[cable].pulley.point[axis] += d,
                Target::Anchor { cable, axis } => {
                    c.routes[cable].anchor[axis] += d;
                    c.calibration.anchor_offsets[cable][axis] += d;
                }
                Target::CommonRadius => c.routes.iter_mut().for_each(|r| r.pulley.radius += d),
                Target::Radius { cable } => c.routes[cable].pulley.radius += d,
            }
        }
        c.routes
            .iter()
            .all(|r| r.pulley.radius >= 0.0 && r.pulley.radius.is_finite())
            .then_some(c)
    }

    /// `samples` configs drawn from the distribution around `config`, with `seed`.
    pub fn draws(&self, config: &Config, samples: usize, seed: u64) -> Result<Vec<Config>> {
        let dirs = self.principal();
        let mut rng = SplitMix64::new(seed);
        let mut out = Vec::with_capacity(samples);
        let mut rejected = 0usize;
        while out.len() < samples {
            let mut delta = DVector::zeros(self.targets.len());
            for (s, v) in &dirs {
                delta += v * (s * rng.normal_cosine());
            }
            match self.apply(config, delta.as_slice()) {
                Some(c) => out.push(c),
                None => {
                    rejected += 1;
                    if rejected > MAX_REJECTIONS * samples.max(1) {
                        return Err(Error::data(
                            &self.file,
                            None,
                            Some("covariance"),
                            format!("{rejected} draws gave a negative pulley radius and only {} did not", out.len()),
                            "a radius uncertainty small against the radius",
                        ));
                    }
                }
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests;
