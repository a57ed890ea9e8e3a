//! The robot model of `fit`: predicted encoder lengths from measured poses, and the
//! effect library that can be added to it.
//!
//! Predicted length of cable i at sample k (all effects present; absent ones drop out):
//!
//! ```text
//! G, R  = R_f G_m + t_f - R b, R_f R_m             (frame_offset: R_f = exp([w]x);
//!                                                      body_offset b)
//! L     = docs/model.md 2 length with pulley O_i + dO_i (pulley_position), anchor
//!         e_i + de_i (anchor_position) and radius r (pulley_radius, else the config's)
//! S     = L + w^2 h^2 L_c / (24 T^2)                 (cable_sag, w = rho |g|, see [`super::sag`])
//! l     = S exp(-(T - T_0) / EA)  or  S / (1 + (T - T_0) / EA)   (docs/model.md 6; elasticity)
//! l_enc = (1 + s_i) l + q_i l^2 + b_i + d_i time + z_i   (length_scale, length_poly,
//!                                       length_offset, drift, encoder_zero of relative
//!                                       encoders)
//! ```
//!
//! An effect that is absent takes the config's value where the config has one
//! (`[[cables]]` `length_offset`, `length_scale`, `length_poly`, `drift`, `[cable]
//! weight_per_length`, `[measurement]`; see [`crate::config::Calibration`]); an
//! effect that is fitted starts from it and replaces it.
//!
//! `T` is the measured tension, or where the file has none the statics of the declared
//! model at the measured pose (fewer than 7 cables: the least-squares tensions that
//! best balance the weight; otherwise the config's tension distribution).

use super::effects::{self, Contribution, FitEffect};
use super::measurements::{median_step, Measurements, MIN_NEIGHBOUR_STEP};
use super::selection::{Layout, Model};
use super::settings::FitSettings;
use super::structure::{findings, Finding};
use super::Param;
use crate::cable::TensionModel;
use crate::config::Config;
use crate::distribution::{Outcome, TensionDistributor};
use crate::kinematics::{cable_geometry, structure_matrix, CableRoute, Pose, Pulley};
use crate::wrench::{required_wrench, LoadCase};
use nalgebra::{DMatrix, DVector, Rotation3, Vector3};

/// The cable laws the `elasticity` effect tries, in order (the config's
/// `cable.model` names).
pub const ELASTICITY_LAWS: [TensionModel; 2] = [TensionModel::Log, TensionModel::Linear];

/// The elasticity law of a name (`None`: the first, log); `None` for a name that is
/// not an elastic law.
pub fn elasticity_law(name: Option<&str>) -> Option<TensionModel> {
    match name {
        None => Some(ELASTICITY_LAWS[0]),
        Some(n) => ELASTICITY_LAWS.into_iter().find(|m| m.name() == n),
    }
}

/// An effect of the library: a handle on its one implementation in [`super::effects`].
#[derive(Clone, Copy)]
pub struct Effect(&'static dyn FitEffect);

impl Effect {
    /// Every effect of the library, in the order they are tried.
    pub const ALL: [Effect; 16] = [
        Effect(&effects::PulleyRadius),
        Effect(&effects::PulleyRadii),
        Effect(&effects::Elasticity(ELASTICITY_LAWS[0])),
        Effect(&effects::Elasticity(ELASTICITY_LAWS[1])),
        Effect(&effects::PulleyPosition),
        Effect(&effects::LengthOffset),
        Effect(&effects::CableSag),
        Effect(&effects::LengthScale),
        Effect(&effects::FrameOffset),
        Effect(&effects::Drift),
        Effect(&effects::TimeLag),
        Effect(&effects::AnchorPosition),
        Effect(&effects::BodyOffset),
        Effect(&effects::LengthPoly),
        Effect(&effects::CableLag),
        Effect(&effects::DirectionOffset),
    ];

    /// The zero of relative encoders (a base effect, not a candidate).
    pub const ENCODER_ZERO: Effect = Effect(&effects::EncoderZero);

    /// The name in the report.
    pub fn name(self) -> &'static str {
        self.0.name()
    }

    /// The variant, for effects with alternative forms.
    pub fn variant(self) -> Option<&'static str> {
        self.0.variant()
    }

    /// The implementation.
    pub fn imp(self) -> &'static dyn FitEffect {
        self.0
    }
}

impl PartialEq for Effect {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name() && self.variant() == other.variant()
    }
}

impl std::fmt::Debug for Effect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.variant() {
            Some(v) => write!(f, "{}({v})", self.name()),
            None => f.write_str(self.name()),
        }
    }
}

/// Where the tensions used by elasticity and sag come from.
#[derive(Debug, Clone, PartialEq)]
pub enum TensionSource {
    /// The file's `f1..fN`.
    Measured,
    /// Least-squares tensions balancing the platform's weight (fewer than 7 cables).
    LeastSquaresStatics,
    /// The config's tension distribution at zero acceleration; `fallbacks` samples where
    /// it failed used least squares instead.
    Distribution {
        /// Samples where the distribution failed.
        fallbacks: usize,
    },
}

impl TensionSource {
    /// A sentence for the report.
    pub fn describe(&self) -> String {
        match self {
            TensionSource::Measured => "measured tensions f1..fN".into(),
            TensionSource::LeastSquaresStatics => "no tensions measured: elasticity and sag use the least-squares tensions that best balance the platform's weight at each measured pose under the declared model (fewer than 7 cables)".into(),
            TensionSource::Distribution { fallbacks } => format!("no tensions measured: elasticity and sag use the declared model's tension distribution at zero acceleration at each measured pose ({fallbacks} samples fell back to least squares)"),
        }
    }
}

/// The robot, its measurements and the tensions at each sample.
pub struct RobotModel<'a> {
    config: &'a Config,
    meas: &'a Measurements,
    rotations: Vec<Rotation3<f64>>,
    /// Tensions, sample-major (`k * n + i`).
    pub tensions: Vec<f64>,
    /// Where they came from.
    pub tension_source: TensionSource,
    train: Vec<bool>,
    folds: Vec<Vec<bool>>,
    settings: FitSettings,
    /// Whether the encoders are relative (an `encoder_zero` per cable in the base).
    pub relative: bool,
    zero_start: Vec<f64>,
    /// The declared model's predicted lengths (for the pose-dependence check).
    declared: Vec<f64>,
    /// The residual scale of the priors' Tikhonov rows (m): the stated length noise,
    /// else the declared model's training RMS.
    pub prior_scale: f64,
    g: f64,
    gdir: Vector3<f64>,
    /// Per sample: the previous and next sample in time and the time between them.
    neighbours: Vec<(usize, usize, f64)>,
    /// Whether the measured orientations change (by more than [`MIN_ROTATION`]).
    rotates: bool,
    /// The config's calibration values, as the effects' parameters.
    base: ConfigValues,
    /// The fewest distinct poses of a training set: no model may have more parameters.
    capacity: usize,
    /// Per effect name, the parameters the measured poses cannot see (left out).
    left_out: Vec<(&'static str, Vec<bool>)>,
    /// What was left out and why, in one line (`None`: nothing).
    pub span: Option<String>,
}

/// Poses whose spread along an axis is below this (m, standard deviation) lie in a
/// plane normal to it: a tracker's noise is below a millimetre.
pub const PLANE_SPREAD: f64 = 1e-3;

/// A plane's normal this close to a coordinate axis (cosine) is that axis: the
/// offsets are fitted per coordinate.
pub const PLANE_AXIS_COSINE: f64 = 0.999;

/// A pulley within this fraction of the robot's size of the plane lies in it: its
/// out-of-plane coordinate changes a length only at second order.
pub const PLANE_PULLEY_FRACTION: f64 = 0.01;

/// The subspace the measured poses span and the parameters orthogonal to it: with one
/// orientation and every position in a plane normal to a coordinate axis `a` (spread
/// below [`PLANE_SPREAD`]), the `a` coordinate of each pulley lying in that plane, and,
/// when every pulley does, the frame's rotations about the in-plane axes and its
/// translation along `a`, change the lengths only at second order: left out (as the
/// anchor and body offsets are without rotation). Returns them per effect and a line.
fn span(
    config: &Config,
    meas: &Measurements,
    rotates: bool,
) -> (Vec<(&'static str, Vec<bool>)>, Option<String>) {
    let m = meas.samples.len() as f64;
    let mean = meas
        .samples
        .iter()
        .map(|s| s.position)
        .sum::<Vector3<f64>>()
        / m;
    let mut cov = nalgebra::Matrix3::zeros();
    for s in &meas.samples {
        let d = s.position - mean;
        cov += d * d.transpose() / m;
    }
    let eig = cov.symmetric_eigen();
    let (k, low) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(k, v)| (k, v.max(0.0).sqrt()))
        .unwrap_or((0, 0.0));
    if rotates || low >= PLANE_SPREAD {
        return (Vec::new(), None);
    }
    let normal = eig.eigenvectors.column(k).into_owned();
    let names = ["x", "y", "z"];
    let Some(a) = (0..3).find(|&a| normal[a].abs() >= PLANE_AXIS_COSINE) else {
        return (
            Vec::new(),
            Some(format!(
                "planar motion (spread {:.3} mm along ({:.3}, {:.3}, {:.3})) in a plane not normal to a coordinate axis: nothing left out",
                low * 1e3,
                normal[0],
                normal[1],
                normal[2]
            )),
        );
    };
    let n = config.cable_count();
    let tol = PLANE_PULLEY_FRACTION * effects::robot_extent(config);
    let level = mean[a];
    let in_plane: Vec<bool> = config
        .routes
        .iter()
        .map(|r| (r.pulley.point[a] - level).abs() <= tol)
        .collect();
    let mut xyz = vec![false; 3 * n];
    for (i, p) in in_plane.iter().enumerate() {
        xyz[3 * i + a] = *p;
    }
    let mut out = vec![("pulley_position", xyz.clone()), ("anchor_position", xyz)];
    let mut said = vec![format!(
        "pulley_position.*.{} of {} of {} pulleys (in the plane)",
        names[a],
        in_plane.iter().filter(|p| **p).count(),
        n
    )];
    if in_plane.iter().all(|p| *p) {
        let mut frame = vec![false; 6];
        let mut which = Vec::new();
        for b in (0..3).filter(|&b| b != a) {
            frame[b] = true;
            which.push(format!("r{}", names[b]));
        }
        frame[3 + a] = true;
        which.push(format!("t{}", names[a]));
        out.push(("frame_offset", frame));
        said.push(format!("frame_offset {}", which.join(", ")));
    }
    (
        out,
        Some(format!(
            "planar motion: every measured pose lies in the plane {} = {:.4} m (spread {:.3} mm) with one orientation: left out {}, which the poses see only at second order",
            names[a],
            level,
            low * 1e3,
            said.join(", ")
        )),
    )
}

/// Fewest training samples a hold-out may leave (the least `fit` reads at all).
pub const MIN_TRAINING_SAMPLES: usize = 10;

/// Poses closer than this in every coordinate (m, rad) count as one pose.
pub const SAME_POSE: f64 = 1e-6;

/// The number of distinct measured poses among the samples where `mask` is true.
pub fn distinct_poses(meas: &Measurements, mask: &[bool]) -> usize {
    let mut keys: Vec<[i64; 6]> = meas
        .samples
        .iter()
        .zip(mask)
        .filter(|(_, t)| **t)
        .map(|(s, _)| {
            let p = s.position;
            [p.x, p.y, p.z, s.rpy[0], s.rpy[1], s.rpy[2]].map(|v| (v / SAME_POSE).round() as i64)
        })
        .collect();
    keys.sort_unstable();
    keys.dedup();
    keys.len()
}

/// Refuses a hold-out that leaves no sample to judge a fit or too few to make one, and
/// a design whose training samples hold fewer than two distinct poses; returns the
/// fewest distinct poses of a training set (the most parameters a model may have).
fn check_design(
    meas: &Measurements,
    holdout: &super::settings::Holdout,
    masks: &[Vec<bool>],
) -> crate::Result<usize> {
    let m = meas.samples.len();
    let refuse = |what: String| Err(crate::Error::data(&meas.file, None, None, what, ""));
    let mut capacity = usize::MAX;
    for (b, mask) in masks.iter().enumerate() {
        let train = mask.iter().filter(|t| **t).count();
        let held = m - train;
        let which = if masks.len() > 1 {
            format!("block {} of {}", b + 1, masks.len())
        } else {
            "it".to_string()
        };
        if held == 0 {
            return refuse(format!(
                "holdout {holdout}: {which} holds out none of the {m} samples, so no fit could be judged (choose a hold-out with at least one sample in every held-out set, e.g. last:0.2)"
            ));
        }
        if train < MIN_TRAINING_SAMPLES {
            return refuse(format!(
                "holdout {holdout}: {which} leaves {train} of the {m} samples for fitting; at least {MIN_TRAINING_SAMPLES} are needed"
            ));
        }
        let poses = distinct_poses(meas, mask);
        if poses < 2 {
            return refuse(format!(
                "the {train} training samples hold {poses} distinct pose (poses within {SAME_POSE} m and rad count as one): nothing that depends on the pose can be fitted, and every model agrees with one pose as well as any other; measure the robot at poses that differ"
            ));
        }
        capacity = capacity.min(poses);
    }
    Ok(capacity)
}

/// The smallest change of the measured orientation (rad) that lets anchor and body
/// offsets be told from pulley offsets and a frame translation.
pub const MIN_ROTATION: f64 = 1e-3;

/// The config's calibration values laid out as the effects' parameters (`None`: zero).
#[derive(Default)]
struct ConfigValues {
    offset: Option<Vec<f64>>,
    scale: Option<Vec<f64>>,
    poly: Option<Vec<f64>>,
    drift: Option<Vec<f64>>,
    frame: Option<[f64; 6]>,
    body: Option<[f64; 3]>,
    lag: Option<f64>,
    sag: f64,
}

impl ConfigValues {
    fn new(config: &Config) -> Self {
        let cal = &config.calibration;
        let nonzero = |v: Vec<f64>| v.iter().any(|&x| x != 0.0).then_some(v);
        let lengths = |f: fn(&crate::config::LengthCalibration) -> f64| {
            nonzero(cal.lengths.iter().map(f).collect())
        };
        let m = &cal.measurement;
        let g = config.gravity.norm();
        let rho = if g > 0.0 {
            config.cable.weight_per_length / g
        } else {
            0.0
        };
        ConfigValues {
            offset: lengths(|c| c.offset),
            scale: lengths(|c| c.scale),
            poly: lengths(|c| c.poly),
            drift: nonzero(cal.drift.clone()),
            frame: m.frame.iter().any(|&x| x != 0.0).then_some(m.frame),
            body: m
                .body_offset
                .iter()
                .any(|&x| x != 0.0)
                .then_some(m.body_offset),
            lag: (m.time_lag != 0.0).then_some(m.time_lag),
            sag: rho * rho,
        }
    }

    fn contribution(&self) -> Contribution<'_> {
        Contribution {
            offset: self.offset.as_deref(),
            scale: self.scale.as_deref(),
            poly: self.poly.as_deref(),
            drift: self.drift.as_deref(),
            frame: self.frame.as_ref().map(|f| &f[..]),
            body: self.body.as_ref().map(|b| &b[..]),
            lag: self.lag,
            sag: self.sag,
            ..Contribution::default()
        }
    }
}

/// For each sample, its neighbours in time order (itself at the ends) and their time
/// difference. A sample closer in time than [`MIN_NEIGHBOUR_STEP`] of the median step
/// is passed over as a neighbour (its difference would be one of noise over nothing).
fn time_neighbours(meas: &Measurements) -> Vec<(usize, usize, f64)> {
    let m = meas.samples.len();
    let time: Vec<f64> = meas.samples.iter().map(|s| s.time.unwrap_or(0.0)).collect();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| time[a].total_cmp(&time[b]));
    let sorted: Vec<f64> = order.iter().map(|&k| time[k]).collect();
    let gap = MIN_NEIGHBOUR_STEP * median_step(&sorted);
    let mut out = vec![(0, 0, 0.0); m];
    for (pos, &k) in order.iter().enumerate() {
        let t = time[k];
        let prev = (0..pos)
            .rev()
            .find(|&q| t - sorted[q] > gap)
            .map_or(k, |q| order[q]);
        let next = (pos + 1..m)
            .find(|&q| sorted[q] - t > gap)
            .map_or(k, |q| order[q]);
        out[k] = (prev, next, time[next] - time[prev]);
    }
    out
}

/// Statics of the declared model at a pose: least-squares or distributed tensions.
/// Returns `None` where the pose is invalid.
pub fn statics(
    config: &Config,
    routes: &[CableRoute],
    pose: &Pose,
    distributor: Option<&mut TensionDistributor>,
) -> Option<(Vec<f64>, bool)> {
    let n = routes.len();
    let mut w = DMatrix::zeros(6, n);
    let mut geo = Vec::new();
    structure_matrix(routes, pose, &mut w, &mut geo).ok()?;
    let case = LoadCase::acceleration("static", Vector3::zeros());
    let wreq = required_wrench(&config.platform, &pose.rotation, &config.gravity, &case);
    if let Some(d) = distributor {
        let mut t = vec![0.0; n];
        if d.solve(&w, &wreq, &mut t).outcome == Outcome::Feasible {
            return Some((t, true));
        }
    }
    let svd = w.clone().svd(true, true);
    let t: DVector<f64> = svd
        .solve(&DVector::from_column_slice(wreq.as_slice()), 1e-12)
        .ok()?;
    Some((t.iter().copied().collect(), false))
}

impl<'a> RobotModel<'a> {
    /// The model of `config` for `meas` under the user's `settings`; computes statics
    /// where no tensions were measured.
    pub fn new(
        config: &'a Config,
        meas: &'a Measurements,
        settings: &FitSettings,
    ) -> crate::Result<Self> {
        let n = config.cable_count();
        let rotations: Vec<Rotation3<f64>> = meas
            .samples
            .iter()
            .map(|s| Rotation3::from_euler_angles(s.rpy[0], s.rpy[1], s.rpy[2]))
            .collect();
        let mut tensions = Vec::with_capacity(meas.samples.len() * n);
        let tension_source = if meas.has_tensions {
            for s in &meas.samples {
                tensions.extend(s.tensions.as_ref().expect("has tensions"));
            }
            TensionSource::Measured
        } else {
            let mut dist =
                (n >= 7).then(|| TensionDistributor::new(n, config.limits, config.solver.clone()));
            let mut fallbacks = 0;
            for (k, s) in meas.samples.iter().enumerate() {
                let pose = Pose {
                    position: s.position,
                    rotation: rotations[k],
                };
                let (t, distributed) = statics(config, &config.routes, &pose, dist.as_mut())
                    .ok_or_else(|| {
                        crate::Error::data(
                            &meas.file,
                            None,
                            None,
                            format!(
                                "sample {} (data row {}): the pose is invalid for the declared geometry",
                                k + 1,
                                k + 1
                            ),
                            "",
                        )
                    })?;
                if dist.is_some() && !distributed {
                    fallbacks += 1;
                }
                tensions.extend(t);
            }
            if n >= 7 {
                TensionSource::Distribution { fallbacks }
            } else {
                TensionSource::LeastSquaresStatics
            }
        };
        let m = meas.samples.len();
        let time: Option<Vec<f64>> = meas
            .has_time
            .then(|| meas.samples.iter().map(|s| s.time.unwrap_or(0.0)).collect());
        let holdout = settings.holdout.unwrap_or_default();
        let per_entry = |mask: &[bool]| (0..m * n).map(|j| mask[j / n]).collect::<Vec<bool>>();
        let masks = holdout.masks(m, time.as_deref());
        let capacity = check_design(meas, &holdout, &masks)?;
        let (train, folds) = if masks.len() == 1 {
            (per_entry(&masks[0]), Vec::new())
        } else {
            (
                vec![true; m * n],
                masks.iter().map(|k| per_entry(k)).collect(),
            )
        };
        let relative = settings.relative_encoders.unwrap_or_else(|| {
            meas.samples
                .iter()
                .any(|s| s.lengths.iter().any(|l| *l <= 0.0))
        });
        let neighbours = time_neighbours(meas);
        let rotates = rotations
            .iter()
            .any(|r| r.rotation_to(&rotations[0]).angle() > MIN_ROTATION);
        let (left_out, span_line) = span(config, meas, rotates);
        let g = config.gravity.norm();
        let gdir = if g > 0.0 {
            config.gravity / g
        } else {
            -Vector3::z()
        };
        let mut model = RobotModel {
            config,
            meas,
            rotations,
            tensions,
            tension_source,
            train,
            folds,
            settings: settings.clone(),
            relative,
            zero_start: vec![0.0; n],
            declared: vec![0.0; m * n],
            prior_scale: settings.noise_length.unwrap_or(0.0),
            g,
            gdir,
            neighbours,
            rotates,
            base: ConfigValues::new(config),
            capacity,
            left_out,
            span: span_line,
        };
        let mut declared = vec![0.0; m * n];
        if !model.predict(&[], &mut declared) {
            return Err(crate::Error::Unmet(format!(
                "{}: the declared model cannot be evaluated at the measured poses (a cable's anchor is inside its pulley or on its swivel axis)",
                meas.file
            )));
        }
        if relative {
            // The zero starts at the mean reading minus the mean declared length.
            for i in 0..n {
                model.zero_start[i] = (0..m)
                    .map(|k| meas.samples[k].lengths[i] - declared[k * n + i])
                    .sum::<f64>()
                    / m as f64;
            }
        }
        model.declared = declared;
        Ok(model)
    }

    /// The user's settings.
    pub fn settings(&self) -> &FitSettings {
        &self.settings
    }

    /// The model's predictions of cable `i` against the declared model's, as the slope
    /// of a least-squares line over the samples (`None`: the declared length does not
    /// change).
    fn pose_slope(&self, pred: &[f64], i: usize) -> Option<f64> {
        let n = self.n();
        let m = self.meas.samples.len();
        let mean = |v: &dyn Fn(usize) -> f64| (0..m).map(v).sum::<f64>() / m as f64;
        let gm = mean(&|k| self.declared[k * n + i]);
        let pm = mean(&|k| pred[k * n + i]);
        let (mut sgg, mut sgp) = (0.0, 0.0);
        for k in 0..m {
            let g = self.declared[k * n + i] - gm;
            sgg += g * g;
            sgp += g * (pred[k * n + i] - pm);
        }
        (sgg > 1e-18 * m as f64).then(|| sgp / sgg)
    }

    fn n(&self) -> usize {
        self.config.cable_count()
    }

    /// Predicted encoder lengths (sample-major) with `effects`; `None` where the model
    /// cannot be evaluated.
    pub fn predict(&self, effects: &[(Effect, &[f64])], out: &mut [f64]) -> bool {
        let n = self.n();
        let mut c = self.base.contribution();
        for (e, p) in effects {
            e.imp().contribute(p, &mut c);
        }
        let Contribution {
            radius,
            radii,
            law,
            pulley_offsets: dpos,
            offset,
            scale,
            drift,
            frame,
            sag: q,
            lag,
            poly,
            anchor_offsets,
            body,
            zero,
            cable_lag,
            direction,
        } = c;
        let declared = self.config.cable_law;
        let t0 = self.config.cable.reference_tension;
        let routes: Vec<Pulley> = self
            .config
            .routes
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let mut p = r.pulley.clone();
                if let Some(d) = dpos {
                    p.point += Vector3::new(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
                }
                if let Some(rad) = radius {
                    p.radius = rad;
                }
                if let Some(r) = radii {
                    p.radius = r[i].max(0.0);
                }
                p
            })
            .collect();
        let (rf, tf) = match frame {
            Some(f) => (
                Rotation3::new(Vector3::new(f[0], f[1], f[2])),
                Vector3::new(f[3], f[4], f[5]),
            ),
            None => (Rotation3::identity(), Vector3::zeros()),
        };
        let w2 = q * self.g * self.g;
        let b = body.map_or(Vector3::zeros(), |b| Vector3::new(b[0], b[1], b[2]));
        for (k, s) in self.meas.samples.iter().enumerate() {
            let rotation = rf * self.rotations[k];
            let position = rf * s.position + tf - rotation * b;
            for (i, route) in self.config.routes.iter().enumerate() {
                let e = match anchor_offsets {
                    Some(d) => route.anchor + Vector3::new(d[3 * i], d[3 * i + 1], d[3 * i + 2]),
                    None => route.anchor,
                };
                let anchor = position + rotation * e;
                let Ok(geo) = cable_geometry(&routes[i], &anchor) else {
                    return false;
                };
                let t = self.tensions[k * n + i];
                let mut len = geo.length;
                if w2 != 0.0 {
                    let chord = geo.tangent_point - anchor;
                    let v = chord.dot(&self.gdir);
                    let h = (chord - v * self.gdir).norm();
                    len += super::sag::sag_lengthening(1.0, t, h, geo.free_length) * w2;
                }
                let l = match law {
                    Some((model, c)) => {
                        let x = (t - t0) * c;
                        if model.strain_floor().is_some_and(|floor| x <= floor) {
                            return false;
                        }
                        model.unstretched_at_strain(len, x).unwrap_or(len)
                    }
                    None => match declared.unstretched_length(len, t) {
                        Ok(Some(l)) => l,
                        Ok(None) => len,
                        Err(_) => return false,
                    },
                };
                let l0 = l;
                let mut l = l;
                if let Some(sc) = scale {
                    l *= 1.0 + sc[i];
                }
                if let Some(qp) = poly {
                    l += qp[i] * l0 * l0;
                }
                if let Some(b) = offset {
                    l += b[i];
                }
                if let Some(d) = drift {
                    l += d[i] * s.time.unwrap_or(0.0);
                }
                if let Some(z) = zero {
                    l += z[i];
                }
                if !l.is_finite() {
                    return false;
                }
                out[k * n + i] = l;
            }
        }
        let base = if lag.is_some() || cable_lag.is_some() || direction.is_some() {
            out.to_vec()
        } else {
            Vec::new()
        };
        if let Some(b) = direction {
            // NB: the direction is that of the predicted length (from the measured
            // poses), not of the reading: a reading's own backlash jumps and noise
            // flip its differences at every reversal.
            for (k, &(prev, next, dt)) in self.neighbours.iter().enumerate() {
                for i in 0..n {
                    let d = base[next * n + i] - base[prev * n + i];
                    if dt > 0.0 && d != 0.0 {
                        out[k * n + i] += b[i] * d.signum();
                    }
                }
            }
        }
        if lag.is_some() || cable_lag.is_some() {
            let tau_of = |i: usize| lag.unwrap_or(0.0) + cable_lag.map_or(0.0, |c| c[i]);
            // NB: l(t - tau) = l - tau l' + tau^2 l'' / 2 with three-point differences
            // on the (possibly uneven) time grid; the rate's own error is
            // O((w dt)^2 / 6) relative for motion at angular frequency w.
            for (k, &(prev, next, _)) in self.neighbours.iter().enumerate() {
                let t = self.meas.samples[k].time.unwrap_or(0.0);
                let h1 = t - self.meas.samples[prev].time.unwrap_or(0.0);
                let h2 = self.meas.samples[next].time.unwrap_or(0.0) - t;
                for i in 0..n {
                    let tau = tau_of(i);
                    let (lp, l0, ln) = (base[prev * n + i], base[k * n + i], base[next * n + i]);
                    let (rate, curv) = if h1 > 0.0 && h2 > 0.0 {
                        let d1 = (l0 - lp) / h1;
                        let d2 = (ln - l0) / h2;
                        ((h2 * d1 + h1 * d2) / (h1 + h2), 2.0 * (d2 - d1) / (h1 + h2))
                    } else if h1 > 0.0 {
                        ((l0 - lp) / h1, 0.0)
                    } else if h2 > 0.0 {
                        ((ln - l0) / h2, 0.0)
                    } else {
                        (0.0, 0.0)
                    };
                    out[k * n + i] += -tau * rate + 0.5 * tau * tau * curv;
                }
            }
        }
        true
    }

    /// The rate of change of the measured length of cable `i` (m/s, central
    /// differences in time).
    fn length_rate(&self, i: usize) -> Vec<f64> {
        self.neighbours
            .iter()
            .map(|&(prev, next, dt)| {
                if dt > 0.0 {
                    (self.meas.samples[next].lengths[i] - self.meas.samples[prev].lengths[i]) / dt
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// The structure of a residual: correlations with pose, time, length and their
    /// squares, and periodicity in time (or in sample order without a time column).
    pub fn structure(&self, residual: &[f64]) -> Vec<Finding> {
        let n = self.n();
        let m = self.meas.samples.len();
        let col = |f: &dyn Fn(&super::measurements::Sample) -> f64| -> Vec<f64> {
            self.meas.samples.iter().map(f).collect()
        };
        let centred_sq = |v: Vec<f64>| {
            let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
            v.iter().map(|x| (x - mean).powi(2)).collect::<Vec<_>>()
        };
        let x = col(&|s| s.position.x);
        let y = col(&|s| s.position.y);
        let z = col(&|s| s.position.z);
        let time: Vec<f64> = self
            .meas
            .samples
            .iter()
            .enumerate()
            .map(|(k, s)| s.time.unwrap_or(k as f64))
            .collect();
        let (x2, y2, z2) = (
            centred_sq(x.clone()),
            centred_sq(y.clone()),
            centred_sq(z.clone()),
        );
        let mut out = Vec::new();
        for (i, route) in self.config.routes.iter().enumerate() {
            let r: Vec<f64> = (0..m).map(|k| residual[k * n + i]).collect();
            let l: Vec<f64> = self.meas.samples.iter().map(|s| s.lengths[i]).collect();
            let tname = if self.meas.has_time {
                "time"
            } else {
                "sample index"
            };
            let rate = self.length_rate(i);
            let mut feats: Vec<(&str, &[f64])> = vec![
                ("x", &x),
                ("y", &y),
                ("z", &z),
                (tname, &time),
                ("measured length", &l),
                ("(x - mean)^2", &x2),
                ("(y - mean)^2", &y2),
                ("(z - mean)^2", &z2),
            ];
            if self.meas.has_time {
                feats.push(("rate of the measured length", &rate));
            }
            out.extend(findings(
                &format!("cable {}", route.name),
                &r,
                &feats,
                Some(&time),
            ));
        }
        out
    }
}

impl Model for RobotModel<'_> {
    type Effect = Effect;

    fn base(&self) -> Vec<Effect> {
        if self.relative {
            vec![Effect::ENCODER_ZERO]
        } else {
            vec![]
        }
    }

    fn candidates(&self) -> Vec<Effect> {
        Effect::ALL
            .iter()
            .copied()
            .filter(|e| !e.imp().needs_time() || self.meas.has_time)
            .filter(|e| !e.imp().needs_rotation() || self.rotates)
            .filter(|e| self.settings.tries(e.name()))
            // NB: with an encoder zero in the model a length offset is the same thing.
            .filter(|e| !(self.relative && e.name() == "length_offset"))
            .collect()
    }

    fn bounds(&self, e: Effect) -> Vec<(f64, f64)> {
        // A stated range, else a stated calibration's, else the family's default.
        if let Some((lo, hi)) = self.settings.bound(e.name()) {
            return e.imp().bounds_from(self.config, lo, hi);
        }
        match self.settings.calibration(e.name()) {
            Some(u) => {
                let b = effects::CALIBRATION_SIGMAS * u;
                e.imp().bounds_from(self.config, -b, b)
            }
            None => e.imp().bounds(self.config),
        }
    }

    fn left_out(&self, e: Effect) -> Vec<bool> {
        self.left_out
            .iter()
            .find(|(name, _)| *name == e.name())
            .map(|(_, v)| v.clone())
            .unwrap_or_else(|| vec![false; self.layout(e).initial.len()])
    }

    fn unbounded(&self, e: Effect) -> Vec<(f64, f64)> {
        e.imp().unbounded(self.config)
    }

    fn prior(&self, e: Effect) -> Option<Vec<f64>> {
        let sigma = self.settings.prior(e.name())?;
        let s = e.imp().prior_sigma(self.config, sigma)?;
        Some(s.iter().map(|s| self.prior_scale / s).collect())
    }

    fn folds(&self) -> &[Vec<bool>] {
        &self.folds
    }

    fn max_parameters(&self) -> usize {
        self.capacity
    }

    fn ready(&self, e: Effect, current: &[Effect], remaining: &[Effect]) -> bool {
        match e.imp().refines() {
            Some(base) => {
                current.iter().any(|c| c.name() == base)
                    || !remaining.iter().any(|c| c.name() == base)
            }
            None => true,
        }
    }

    fn check(&self, effects: &[(Effect, &[f64])]) -> Option<String> {
        let mut pred = vec![0.0; self.n_residuals()];
        if !self.predict(effects, &mut pred) {
            return Some("the model cannot be evaluated at the measured poses".into());
        }
        // NB: a prediction that no longer follows the pose (a scale of -1 with a
        // length offset of the cable's length) can fit any reading: refused.
        for (i, r) in self.config.routes.iter().enumerate() {
            if let Some(slope) = self.pose_slope(&pred, i) {
                if slope < 0.5 {
                    return Some(format!(
                        "with it the predicted length of cable {} no longer depends on the pose (slope {slope:.3} against the declared model's length; 1 expected)",
                        r.name
                    ));
                }
            }
        }
        None
    }

    fn name(&self, e: Effect) -> &'static str {
        e.name()
    }

    fn variant(&self, e: Effect) -> Option<&'static str> {
        e.variant()
    }

    fn layout(&self, e: Effect) -> Layout {
        let mut l = e.imp().layout(self.config);
        if e == Effect::ENCODER_ZERO {
            l.initial = self.zero_start.clone();
        }
        l
    }

    fn n_residuals(&self) -> usize {
        self.meas.samples.len() * self.n()
    }

    fn train(&self) -> &[bool] {
        &self.train
    }

    fn residuals(&self, effects: &[(Effect, &[f64])], out: &mut [f64]) -> bool {
        if !self.predict(effects, out) {
            return false;
        }
        let n = self.n();
        for (k, s) in self.meas.samples.iter().enumerate() {
            for i in 0..n {
                out[k * n + i] = s.lengths[i] - out[k * n + i];
            }
        }
        true
    }

    fn report_params(&self, e: Effect, v: &[f64], se: &[f64]) -> Vec<Param> {
        e.imp().report(self.config, self.g, v, se)
    }
}

/// The config text with the fitted effects written in: a radius, moved pulley points,
/// a modulus, the calibration keys ([`crate::config::Calibration`]); an effect the
/// config could not express would be written as a comment at the top.
pub fn fitted_config(
    src: &str,
    config: &Config,
    blocks: &[(Effect, &[f64], &[f64])],
    params: &[(Effect, Vec<Param>)],
) -> Result<String, String> {
    let mut table: toml::Table = toml::from_str(src).map_err(|e| e.to_string())?;
    let mut comments = vec![
        "# Fitted by `cdpr-wfw fit`: the input config with the effects the data supports"
            .to_string(),
        "# written in ([[cables]] length_offset, length_scale, length_poly and anchor_offset"
            .to_string(),
        "# enter the commanded lengths of `analyze`; drift and [measurement] describe the"
            .to_string(),
        "# measurements and are read by `fit` and `simulate`).".to_string(),
    ];
    for (e, p, _) in blocks {
        e.imp().write_back(&mut table, config, p, &mut comments);
    }
    for (e, ps) in params {
        let Some(what) = e.imp().comment() else {
            continue;
        };
        let list: Vec<String> = ps
            .iter()
            .map(|p| format!("{} = {:.6e} ± {:.1e}", p.name, p.value, p.stderr))
            .collect();
        comments.push(format!("# {what}: {}", list.join(", ")));
    }
    let body = toml::to_string(&table).map_err(|e| e.to_string())?;
    Ok(format!("{}\n\n{body}", comments.join("\n")))
}
