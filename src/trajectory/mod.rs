//! Inverse dynamics along a trajectory: per sample of a path (time, pose and, where
//! given, its derivatives) the Newton-Euler required wrench of docs/model.md section 4, its
//! certified tension verdict (section 5) with the tensions of the chosen
//! [`Distribution`], the commanded cable lengths under the cable model (section 6) and
//! the cable speeds.
//!
//! Derivatives the file leaves out come from the not-a-knot cubic spline through the
//! samples ([`spline`]); given ones are used as given. Orientation rates: with
//! `R = Rz(yaw) Ry(pitch) Rx(roll)`, the angular velocity (world frame) is
//! `omega = E q'` with `E = [Rz Ry x, Rz y, z]` and `q = (roll, pitch, yaw)`, and
//! `alpha = E q'' + pitch' (yaw' z x Rz y) + roll' ((yaw' z + pitch' Rz y) x Rz Ry x)`.
//!
//! Cable speed: `dL_i/dt = -u_i . (v + omega x R e_i)` (the gradient of the pulley
//! model's length with respect to the anchor is `-u_i`, docs/model.md 2), the rate of the
//! geometric length; under an elastic model the commanded length differs from it by
//! the elongation, whose rate is left out.

pub mod input;
pub mod spline;

use crate::config::Config;
use crate::distribution::{Distribution, Redistributor};
use crate::error::{Error, Result};
use crate::export::csv::push_number;
use crate::workspace::{Analysis, InfeasibleCause, PointEvaluator, PointStatus};
use crate::wrench::{required_wrench, LoadCase};
use input::RawPath;
use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
use serde::Serialize;
use spline::{spline_derivatives, Quintic};

/// `|cos(pitch)|` below which a given angular velocity has no angle rates (gimbal lock).
pub const GIMBAL_LOCK_COS: f64 = 1e-6;

/// Halvings `between` always makes, whatever the tensions at a segment's ends
/// (3 sub-samples at a quarter, half and three quarters of the segment).
pub const MIN_BETWEEN_DEPTH: u32 = 2;

/// Default largest depth of `between`'s halving of a segment (2^10 sub-segments).
pub const DEFAULT_BETWEEN_DEPTH: u32 = 10;

/// One sample of a trajectory, with every derivative known.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// Platform centre `G` (m).
    pub position: Vector3<f64>,
    /// Roll, pitch, yaw (rad): `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy: [f64; 3],
    /// Velocity of `G` (m/s).
    pub velocity: Vector3<f64>,
    /// Acceleration of `G` (m/s^2).
    pub acceleration: Vector3<f64>,
    /// Angular velocity, world frame (rad/s).
    pub angular_velocity: Vector3<f64>,
    /// Angular acceleration, world frame (rad/s^2).
    pub angular_acceleration: Vector3<f64>,
    /// Rates of roll, pitch, yaw (rad/s), for the path between samples.
    pub rpy_rate: [f64; 3],
    /// Second derivatives of roll, pitch, yaw (rad/s^2).
    pub rpy_acceleration: [f64; 3],
}

/// The columns of the angular rates `E = [Rz Ry x, Rz y, z]` at `rpy`.
fn rate_matrix(rpy: &[f64; 3]) -> Matrix3<f64> {
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    Matrix3::new(cy * cp, -sy, 0.0, sy * cp, cy, 0.0, -sp, 0.0, 1.0)
}

/// `alpha - E q''`: the part of the angular acceleration due to the rates alone.
fn rate_bias(rpy: &[f64; 3], rate: &[f64; 3]) -> Vector3<f64> {
    let e = rate_matrix(rpy);
    let (c_roll, c_pitch) = (e.column(0).into_owned(), e.column(1).into_owned());
    let z = Vector3::z();
    let w_zy = z * rate[2] + c_pitch * rate[1];
    (z * rate[2]).cross(&c_pitch) * rate[1] + w_zy.cross(&c_roll) * rate[0]
}

/// Angular velocity and acceleration (world frame) of angles `rpy` with rates `rate`
/// and second derivatives `acc`.
pub fn angular_motion(
    rpy: &[f64; 3],
    rate: &[f64; 3],
    acc: &[f64; 3],
) -> (Vector3<f64>, Vector3<f64>) {
    let e = rate_matrix(rpy);
    let omega = e * Vector3::from(*rate);
    let alpha = e * Vector3::from(*acc) + rate_bias(rpy, rate);
    (omega, alpha)
}

/// The samples of a file read by [`input::read_path`], with every derivative: the
/// given ones as given, the others from the spline. `default_rpy` is the orientation
/// where the file has none.
pub fn complete(raw: &RawPath, default_rpy: [f64; 3]) -> Result<Vec<Sample>> {
    let n = raw.time.len();
    let column = |g: usize, k: usize| -> Vec<f64> {
        match &raw.groups[g] {
            Some(v) => v.iter().map(|x| x[k]).collect(),
            None if g == 1 => vec![default_rpy[k]; n],
            None => vec![0.0; n],
        }
    };
    // Spline derivatives of the six coordinates.
    let mut rate = [[0.0; 6]; 0].to_vec();
    rate.resize(n, [0.0; 6]);
    let mut accel = rate.clone();
    let mut coords = vec![[0.0; 6]; n];
    for c in 0..6 {
        let (g, k) = if c < 3 { (0, c) } else { (1, c - 3) };
        let y = column(g, k);
        let (v, a) = spline_derivatives(&raw.time, &y);
        for i in 0..n {
            coords[i][c] = y[i];
            rate[i][c] = v[i];
            accel[i][c] = a[i];
        }
    }
    let given = |g: usize, i: usize| raw.groups[g].as_ref().map(|v| Vector3::from(v[i]));
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let rpy = [coords[i][3], coords[i][4], coords[i][5]];
        let mut rpy_rate = [rate[i][3], rate[i][4], rate[i][5]];
        let mut rpy_acc = [accel[i][3], accel[i][4], accel[i][5]];
        let (spline_omega, spline_alpha) = angular_motion(&rpy, &rpy_rate, &rpy_acc);
        let omega = given(4, i).unwrap_or(spline_omega);
        let alpha = given(5, i).unwrap_or(spline_alpha);
        // NB: given angular rates are used as given at the sample; only the path
        // between samples needs them as angle rates.
        let singular = || {
            input::path_error(
                    &raw.file,
                    raw.lines[i],
                    "pitch",
                    format!(
                        "{} rad: at a pitch of +-pi/2 (within 1e-6) the angle rates of a given angular velocity are undefined (gimbal lock)",
                        rpy[1]
                    ),
                )
        };
        if raw.groups[4].is_some() || raw.groups[5].is_some() {
            // NB: det E = cos(pitch); near zero the angle rates of an angular velocity
            // are huge and meaningless, and LU would return them without a word.
            let lu = rate_matrix(&rpy).lu();
            if rpy[1].cos().abs() < GIMBAL_LOCK_COS {
                return Err(singular());
            }
            if raw.groups[4].is_some() {
                let r = lu.solve(&omega).ok_or_else(singular)?;
                rpy_rate = [r[0], r[1], r[2]];
            }
            let a = lu
                .solve(&(alpha - rate_bias(&rpy, &rpy_rate)))
                .ok_or_else(singular)?;
            if raw.groups[5].is_some() || raw.groups[4].is_some() {
                rpy_acc = [a[0], a[1], a[2]];
            }
        }
        out.push(Sample {
            time: raw.time[i],
            position: Vector3::new(coords[i][0], coords[i][1], coords[i][2]),
            rpy,
            velocity: given(2, i).unwrap_or(Vector3::new(rate[i][0], rate[i][1], rate[i][2])),
            acceleration: given(3, i).unwrap_or(Vector3::new(
                accel[i][0],
                accel[i][1],
                accel[i][2],
            )),
            angular_velocity: omega,
            angular_acceleration: alpha,
            rpy_rate,
            rpy_acceleration: rpy_acc,
        });
    }
    Ok(out)
}

/// The sample at fraction `s` of the segment from `a` to `b`: the quintic Hermite
/// polynomial of every coordinate ([`spline::Quintic`]).
pub fn interpolate(a: &Sample, b: &Sample, s: f64) -> Sample {
    let h = b.time - a.time;
    let mut p = [0.0; 3];
    let mut v = [0.0; 3];
    let mut acc = [0.0; 3];
    let mut q = [0.0; 3];
    let mut qd = [0.0; 3];
    let mut qdd = [0.0; 3];
    for k in 0..3 {
        let r = Quintic::new(
            h,
            [a.position[k], a.velocity[k], a.acceleration[k]],
            [b.position[k], b.velocity[k], b.acceleration[k]],
        )
        .at(s);
        (p[k], v[k], acc[k]) = (r[0], r[1], r[2]);
        let r = Quintic::new(
            h,
            [a.rpy[k], a.rpy_rate[k], a.rpy_acceleration[k]],
            [b.rpy[k], b.rpy_rate[k], b.rpy_acceleration[k]],
        )
        .at(s);
        (q[k], qd[k], qdd[k]) = (r[0], r[1], r[2]);
    }
    let (omega, alpha) = angular_motion(&q, &qd, &qdd);
    Sample {
        time: a.time + s * h,
        position: Vector3::from(p),
        rpy: q,
        velocity: Vector3::from(v),
        acceleration: Vector3::from(acc),
        angular_velocity: omega,
        angular_acceleration: alpha,
        rpy_rate: qd,
        rpy_acceleration: qdd,
    }
}

/// A sample's status: the point statuses, and the verdict feasible with no tensions
/// from the chosen distribution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleStatus {
    /// The certified verdict of the point evaluation.
    Point(PointStatus),
    /// Tensions exist (the certified verdict is feasible), but the distribution found
    /// none: a conservative method's failure, not an infeasible pose.
    DistributionFailed,
}

impl SampleStatus {
    /// The name used in output.
    pub fn name(self) -> &'static str {
        match self {
            SampleStatus::Point(p) => p.name(),
            SampleStatus::DistributionFailed => "distribution_failed",
        }
    }
}

/// The result at one sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleRecord {
    /// Time (s).
    pub time: f64,
    /// Platform centre (m).
    pub position: [f64; 3],
    /// Roll, pitch, yaw (rad).
    pub rpy: [f64; 3],
    /// The certified verdict: tensions within the limits balance the wrench.
    pub feasible: bool,
    /// The status.
    pub status: SampleStatus,
    /// Why the pose is not feasible, when established.
    pub cause: Option<InfeasibleCause>,
    /// The distribution's tensions (N); empty unless feasible and distributed.
    pub tensions: Vec<f64>,
    /// Commanded lengths (m): the unstretched lengths under an elastic model, the
    /// geometric lengths of a rigid cable; empty where unknown (an invalid pose, an
    /// elastic cable without tensions).
    pub lengths: Vec<f64>,
    /// Rates of the geometric cable lengths (m/s); empty at an invalid pose.
    pub speeds: Vec<f64>,
    /// The capacity margin, when asked for.
    pub margin: Option<f64>,
    /// The evaluation's note (a failure's reason).
    pub detail: String,
}

impl SampleRecord {
    /// The largest tension (N), where there are tensions.
    pub fn max_tension(&self) -> Option<f64> {
        self.tensions.iter().copied().reduce(f64::max)
    }
}

/// What a trajectory run computes besides the verdicts.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The tension distribution.
    pub distribution: Distribution,
    /// `weighted`'s reference tension (N); the mid-range when `None`.
    pub reference_tension: Option<f64>,
    /// The capacity margin of every sample.
    pub margin: bool,
    /// Subdivide each segment until neighbouring tensions differ by less than this (N).
    pub between: Option<f64>,
    /// The largest depth of that halving.
    pub between_depth: u32,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            distribution: Distribution::MinNorm,
            reference_tension: None,
            margin: false,
            between: None,
            between_depth: DEFAULT_BETWEEN_DEPTH,
        }
    }
}

/// The config's external wrench for every sample: the one its load cases share.
fn external_wrench(config: &Config) -> Result<Vector6<f64>> {
    let first = config
        .load_cases
        .first()
        .map_or(Vector6::zeros(), |c| c.external_wrench);
    if config.load_cases.iter().any(|c| c.external_wrench != first) {
        return Err(Error::Unmet(
            "the config's load cases have different external wrenches, and a trajectory applies one: keep one load case (its wrench is applied at every sample; its accelerations are the samples')".into(),
        ));
    }
    Ok(first)
}

/// Evaluates samples of one trajectory; holds the buffers.
pub struct TrajectoryEvaluator<'a> {
    config: &'a Config,
    analysis: &'a Analysis<'a>,
    evaluator: PointEvaluator<'a>,
    redistributor: Redistributor,
    external: Vector6<f64>,
    /// `min_norm`: the record's tensions are the distribution's.
    min_norm: bool,
}

/// The distributor of `method` for `analysis` of `config`; `None` for `min_norm`
/// (the verdict's own tensions). Refused where the method cannot apply: a motion
/// pattern that balances fewer than six wrench rows, the catenary model (whose fixed
/// point is solved with min_norm).
pub fn redistributor_for(
    config: &Config,
    analysis: &Analysis<'_>,
    method: Distribution,
    reference: Option<f64>,
) -> Result<Option<Redistributor>> {
    if let Some(r) = reference {
        if method != Distribution::Weighted {
            return Err(Error::Combination {
                option: "reference-tension",
                other: "distribution",
                reason: format!(
                    "the reference tension is the weighted distribution's, and the distribution is {}",
                    method.name()
                ),
            });
        }
        if !(r.is_finite() && r.abs() <= crate::config::MAX_MAGNITUDE) {
            return Err(Error::Option {
                name: "reference-tension",
                value: r.to_string(),
                allowed: "a finite tension in N".into(),
            });
        }
    }
    if method == Distribution::MinNorm {
        return Ok(None);
    }
    if config.motion.rows().len() != 6 {
        return Err(Error::Unmet(format!(
            "the {} distribution balances all six wrench rows, and this robot's motion pattern {} balances fewer: use min_norm",
            method.name(),
            config.motion.name()
        )));
    }
    if analysis.catenary.is_some() {
        return Err(Error::Unmet(format!(
            "the catenary model's fixed point is solved with the min_norm distribution; the {} distribution is not available under it",
            method.name()
        )));
    }
    Ok(Some(Redistributor::new(
        method,
        config.cable_count(),
        config.limits,
        reference,
        config.solver.verify_tol,
    )))
}

/// The analysis a trajectory evaluates its samples with: one load case, whose motion
/// each sample replaces.
pub fn analysis_for<'a>(config: &'a Config, settings: &Settings) -> Result<Analysis<'a>> {
    let external = external_wrench(config)?;
    let mut case = LoadCase::acceleration("sample", Vector3::zeros());
    case.external_wrench = external;
    Ok(Analysis::new(config)
        .with_load_cases(vec![case])
        .with_margin(settings.margin))
}

impl<'a> TrajectoryEvaluator<'a> {
    /// An evaluator of `analysis` (made by [`analysis_for`] from `config`).
    pub fn new(
        config: &'a Config,
        analysis: &'a Analysis<'a>,
        settings: &Settings,
    ) -> Result<Self> {
        if crate::underactuated::Statics::new(config).is_some() {
            return Err(Error::Unmet(format!(
                "a trajectory needs a robot of at least 6 cables; this config's {} cables hold an under-actuated platform, whose equilibria `pose` and `analyze` compute",
                config.cable_count()
            )));
        }
        let min_norm = settings.distribution == Distribution::MinNorm;
        redistributor_for(
            config,
            analysis,
            settings.distribution,
            settings.reference_tension,
        )?;
        Ok(TrajectoryEvaluator {
            config,
            analysis,
            evaluator: analysis.evaluator(),
            redistributor: Redistributor::new(
                settings.distribution,
                config.cable_count(),
                config.limits,
                settings.reference_tension,
                config.solver.verify_tol,
            ),
            external: external_wrench(config)?,
            min_norm,
        })
    }

    /// The required wrench of a sample (docs/model.md 4).
    pub fn wrench(&self, s: &Sample, rotation: &Rotation3<f64>) -> Vector6<f64> {
        let case = LoadCase {
            name: String::new(),
            acceleration: s.acceleration,
            angular_acceleration: s.angular_acceleration,
            angular_velocity: s.angular_velocity,
            external_wrench: self.external,
        };
        required_wrench(&self.config.platform, rotation, &self.config.gravity, &case)
    }

    /// Evaluates one sample.
    pub fn evaluate(&mut self, s: &Sample) -> SampleRecord {
        let rotation = Rotation3::from_euler_angles(s.rpy[0], s.rpy[1], s.rpy[2]);
        let w = self.wrench(s, &rotation);
        let position = [s.position[0], s.position[1], s.position[2]];
        let rec = self.evaluator.evaluate_wrench(position, &rotation, w);
        let mut out = SampleRecord {
            time: s.time,
            position,
            rpy: s.rpy,
            feasible: rec.status == PointStatus::Feasible,
            status: SampleStatus::Point(rec.status),
            cause: rec.cause,
            tensions: Vec::new(),
            lengths: Vec::new(),
            speeds: Vec::new(),
            margin: rec.margin,
            detail: rec.detail.clone(),
        };
        if rec.status == PointStatus::InvalidPose {
            return out;
        }
        if self.evaluator.geometry().is_empty() && self.evaluator.kinematics(position).is_err() {
            return out;
        }
        if out.feasible {
            let mut t = rec.tensions.to_vec();
            match self
                .redistributor
                .distribute(self.evaluator.structure_matrix(), &w, &mut t)
            {
                Ok(()) => out.tensions = t,
                Err(why) => {
                    out.status = SampleStatus::DistributionFailed;
                    out.detail = why;
                }
            }
        }
        let geometry = self.evaluator.geometry();
        let r = rotation.matrix();
        out.speeds = geometry
            .iter()
            .zip(&self.config.routes)
            .map(|(g, route)| {
                let arm = r * route.anchor;
                -g.unit.dot(&(s.velocity + s.angular_velocity.cross(&arm)))
            })
            .collect();
        let law = &self.config.cable_law;
        if !law.model().is_elastic() {
            out.lengths = geometry.iter().map(|g| g.length).collect();
        } else if !out.tensions.is_empty() {
            match (&rec.cable, self.min_norm) {
                // NB: the point evaluation's own lengths (the catenary's, where it applies).
                (Some(c), true) => out.lengths = c.unstretched.clone(),
                _ => {
                    let lengths: std::result::Result<Vec<f64>, String> = geometry
                        .iter()
                        .zip(&out.tensions)
                        .map(|(g, &t)| match law.unstretched_length(g.length, t) {
                            Ok(Some(l)) => Ok(l),
                            Ok(None) => Ok(g.length),
                            Err(e) => Err(e.to_string()),
                        })
                        .collect();
                    match lengths {
                        Ok(l) => out.lengths = l,
                        Err(e) => {
                            if out.detail.is_empty() {
                                out.detail = format!("cable model: {e}");
                            }
                        }
                    }
                }
            }
            if !(self.min_norm && rec.cable.is_some()) {
                self.config.calibration.commanded_lengths(&mut out.lengths);
            }
        }
        if !law.model().is_elastic() {
            self.config.calibration.commanded_lengths(&mut out.lengths);
        }
        out
    }

    /// The analysis evaluated.
    pub fn analysis(&self) -> &Analysis<'a> {
        self.analysis
    }
}

/// What `between` found in one segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SegmentCheck {
    /// Sub-samples evaluated inside the segment.
    pub sub_samples: usize,
    /// The time of the first sub-sample whose verdict is not feasible, if any.
    pub infeasible_at: Option<f64>,
    /// Whether the depth limit stopped the halving somewhere before the tolerance.
    pub depth_reached: bool,
}

/// The largest difference of two tension vectors (N); `None` if either has none.
fn tension_step(a: &[f64], b: &[f64]) -> Option<f64> {
    (!a.is_empty() && a.len() == b.len()).then(|| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    })
}

impl TrajectoryEvaluator<'_> {
    /// Halves the segment from `a` to `b` (their records `ra`, `rb`) until neighbouring
    /// tensions differ by less than `tol` N or `depth` halvings (at least
    /// [`MIN_BETWEEN_DEPTH`] of them, up to `depth`), in time order, and
    /// stops at the first sub-sample that is not feasible. A sub-sample without
    /// tensions of the distribution (distribution_failed) is not halved further.
    pub fn check_segment(
        &mut self,
        a: &Sample,
        b: &Sample,
        ra: &SampleRecord,
        rb: &SampleRecord,
        tol: f64,
        depth: u32,
    ) -> SegmentCheck {
        let mut check = SegmentCheck {
            sub_samples: 0,
            infeasible_at: None,
            depth_reached: false,
        };
        // Depth-first, earliest half first: (s0, s1, tensions at s0, at s1, depth).
        let mut stack = vec![(0.0, 1.0, ra.tensions.clone(), rb.tensions.clone(), 0u32)];
        while let Some((s0, s1, t0, t1, d)) = stack.pop() {
            match tension_step(&t0, &t1) {
                // NB: ends with alike tensions say nothing of the middle (a rest-to-rest
                // move has its largest accelerations inside), so the first halvings are
                // always made.
                Some(step) if step < tol && d >= MIN_BETWEEN_DEPTH.min(depth) => continue,
                None => continue,
                _ => {}
            }
            if d >= depth {
                check.depth_reached = true;
                continue;
            }
            let mid = 0.5 * (s0 + s1);
            let rec = self.evaluate(&interpolate(a, b, mid));
            check.sub_samples += 1;
            if !rec.feasible {
                check.infeasible_at = Some(rec.time);
                return check;
            }
            // NB: pushed later half first, so the earlier half is searched first.
            stack.push((mid, s1, rec.tensions.clone(), t1, d + 1));
            stack.push((s0, mid, t0, rec.tensions, d + 1));
        }
        check
    }
}

/// The largest of a quantity over a run: its value, the time and the cable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Largest {
    /// The value.
    pub value: f64,
    /// The time (s); for a change between two samples, the later one's.
    pub time: f64,
    /// The cable (1-based).
    pub cable: usize,
}

fn offer(slot: &mut Option<Largest>, value: f64, time: f64, cable: usize) {
    if value.is_finite() && slot.is_none_or(|l| value > l.value) {
        *slot = Some(Largest {
            value,
            time,
            cable: cable + 1,
        });
    }
}

/// The first sample that is not feasible.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FirstFailure {
    /// Its time (s).
    pub time: f64,
    /// Its status.
    pub status: &'static str,
    /// Why, when established.
    pub cause: Option<&'static str>,
    /// The evaluation's note.
    pub detail: String,
}

/// The summary of a trajectory run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrajectorySummary {
    /// The distribution.
    pub distribution: &'static str,
    /// Samples of the file.
    pub samples: usize,
    /// Samples whose certified verdict is feasible.
    pub feasible: usize,
    /// Feasible samples where the distribution found no tensions.
    pub distribution_failed: usize,
    /// The first sample that is not feasible.
    pub first_infeasible: Option<FirstFailure>,
    /// The first feasible sample where the distribution found no tensions, with why.
    pub first_distribution_failed: Option<FirstFailure>,
    /// The largest tension (N).
    pub max_tension: Option<Largest>,
    /// The largest cable speed |dL/dt| (m/s).
    pub max_cable_speed: Option<Largest>,
    /// The largest cable acceleration (m/s^2): |change of dL/dt| over the time
    /// between neighbouring samples.
    pub max_cable_acceleration: Option<Largest>,
    /// The largest change of one cable's tension between neighbouring samples (N).
    pub max_tension_jump: Option<Largest>,
    /// Segments halved by `between`, when asked for.
    pub segments_checked: Option<usize>,
    /// Sub-samples `between` evaluated.
    pub sub_samples: Option<usize>,
    /// Segments with a sub-sample that is not feasible.
    pub segments_infeasible: Option<usize>,
    /// The earliest such sub-sample's time (s).
    pub first_infeasible_between: Option<f64>,
    /// Segments where the depth limit stopped the halving before the tolerance.
    pub segments_at_depth: Option<usize>,
}

impl TrajectorySummary {
    /// The summary as a few lines of text.
    pub fn text(&self) -> String {
        use std::fmt::Write;
        let mut s = format!(
            "{} of {} samples feasible ({} distribution)",
            self.feasible, self.samples, self.distribution
        );
        if self.distribution_failed > 0 {
            let _ = write!(
                s,
                "; the distribution found no tensions at {} feasible samples (distribution_failed)",
                self.distribution_failed
            );
            if let Some(f) = &self.first_distribution_failed {
                let _ = write!(s, ", the first at t = {} s: {}", f.time, f.detail);
            }
        }
        if let Some(f) = &self.first_infeasible {
            let _ = write!(s, "\nfirst not feasible: t = {} s, {}", f.time, f.status);
            if let Some(c) = f.cause {
                let _ = write!(s, " ({c})");
            }
            if !f.detail.is_empty() {
                let _ = write!(s, ": {}", f.detail);
            }
        }
        let line = |s: &mut String, what: &str, l: &Option<Largest>, unit: &str| {
            if let Some(l) = l {
                let _ = write!(
                    s,
                    "\n{what}: {:.6} {unit}, cable {} at t = {} s",
                    l.value, l.cable, l.time
                );
            }
        };
        line(&mut s, "largest tension", &self.max_tension, "N");
        line(&mut s, "largest cable speed", &self.max_cable_speed, "m/s");
        line(
            &mut s,
            "largest cable acceleration",
            &self.max_cable_acceleration,
            "m/s^2",
        );
        line(&mut s, "largest tension jump", &self.max_tension_jump, "N");
        if let (Some(n), Some(sub), Some(bad)) = (
            self.segments_checked,
            self.sub_samples,
            self.segments_infeasible,
        ) {
            let _ = write!(
                s,
                "\nbetween the samples: {sub} sub-samples in {n} segments, {bad} segments not feasible"
            );
            if let Some(t) = self.first_infeasible_between {
                let _ = write!(s, ", the first at t = {t} s");
            }
            if let Some(d) = self.segments_at_depth.filter(|&d| d > 0) {
                let _ = write!(s, "; {d} segments reached the depth limit");
            }
        }
        s
    }
}

/// The records of every sample and, with `between`, the check of every segment.
#[derive(Debug, Clone)]
pub struct TrajectoryRun {
    /// One record per sample, in file order.
    pub records: Vec<SampleRecord>,
    /// One check per segment (between samples k and k+1), with `between`.
    pub segments: Option<Vec<SegmentCheck>>,
    /// The summary.
    pub summary: TrajectorySummary,
}

/// Evaluates every sample of `samples` (and with `settings.between` every segment).
pub fn run(config: &Config, samples: &[Sample], settings: &Settings) -> Result<TrajectoryRun> {
    if let Some(tol) = settings.between {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(Error::Option {
                name: "between",
                value: tol.to_string(),
                allowed: "a tension step in N, finite and > 0".into(),
            });
        }
    }
    let analysis = analysis_for(config, settings)?;
    let mut ev = TrajectoryEvaluator::new(config, &analysis, settings)?;
    let records: Vec<SampleRecord> = samples.iter().map(|s| ev.evaluate(s)).collect();
    let segments = settings.between.map(|tol| {
        samples
            .windows(2)
            .zip(records.windows(2))
            .map(|(s, r)| ev.check_segment(&s[0], &s[1], &r[0], &r[1], tol, settings.between_depth))
            .collect::<Vec<_>>()
    });
    let summary = summarise(&records, segments.as_deref(), settings.distribution);
    Ok(TrajectoryRun {
        records,
        segments,
        summary,
    })
}

/// The summary of a run's records.
pub fn summarise(
    records: &[SampleRecord],
    segments: Option<&[SegmentCheck]>,
    distribution: Distribution,
) -> TrajectorySummary {
    let mut s = TrajectorySummary {
        distribution: distribution.name(),
        samples: records.len(),
        feasible: records.iter().filter(|r| r.feasible).count(),
        distribution_failed: records
            .iter()
            .filter(|r| r.status == SampleStatus::DistributionFailed)
            .count(),
        first_infeasible: records.iter().find(|r| !r.feasible).map(|r| FirstFailure {
            time: r.time,
            status: r.status.name(),
            cause: r.cause.map(InfeasibleCause::name),
            detail: r.detail.clone(),
        }),
        first_distribution_failed: records
            .iter()
            .find(|r| r.status == SampleStatus::DistributionFailed)
            .map(|r| FirstFailure {
                time: r.time,
                status: r.status.name(),
                cause: None,
                detail: r.detail.clone(),
            }),
        max_tension: None,
        max_cable_speed: None,
        max_cable_acceleration: None,
        max_tension_jump: None,
        segments_checked: segments.map(<[_]>::len),
        sub_samples: segments.map(|s| s.iter().map(|c| c.sub_samples).sum()),
        segments_infeasible: segments
            .map(|s| s.iter().filter(|c| c.infeasible_at.is_some()).count()),
        first_infeasible_between: segments.and_then(|s| s.iter().find_map(|c| c.infeasible_at)),
        segments_at_depth: segments.map(|s| s.iter().filter(|c| c.depth_reached).count()),
    };
    for (k, r) in records.iter().enumerate() {
        for (i, &t) in r.tensions.iter().enumerate() {
            offer(&mut s.max_tension, t, r.time, i);
        }
        for (i, &v) in r.speeds.iter().enumerate() {
            offer(&mut s.max_cable_speed, v.abs(), r.time, i);
        }
        if k == 0 {
            continue;
        }
        let p = &records[k - 1];
        let dt = r.time - p.time;
        if p.speeds.len() == r.speeds.len() {
            for (i, (a, b)) in p.speeds.iter().zip(&r.speeds).enumerate() {
                offer(&mut s.max_cable_acceleration, (b - a).abs() / dt, r.time, i);
            }
        }
        if p.tensions.len() == r.tensions.len() {
            for (i, (a, b)) in p.tensions.iter().zip(&r.tensions).enumerate() {
                offer(&mut s.max_tension_jump, (b - a).abs(), r.time, i);
            }
        }
    }
    s
}

/// The header of the trajectory CSV for `n` cables.
pub fn header(n: usize, margin: bool, between: bool) -> String {
    let mut h = String::from("time,x,y,z,roll,pitch,yaw,feasible,status,max_tension");
    for prefix in ["t", "l", "ldot"] {
        for i in 1..=n {
            h.push_str(&format!(",{prefix}{i}"));
        }
    }
    h.push_str(",cause");
    if margin {
        h.push_str(",margin");
    }
    if between {
        h.push_str(",segment_infeasible_at");
    }
    h.push('\n');
    h
}

/// One CSV row (with its newline) of a record; `segment` is the check of the segment
/// that starts at it (with `between`; `None` for the last sample).
pub fn row(
    r: &SampleRecord,
    n: usize,
    margin: bool,
    between: bool,
    segment: Option<&SegmentCheck>,
) -> String {
    let mut s = String::with_capacity(64 + 3 * 20 * n);
    let num = |s: &mut String, v: f64| {
        if v.is_finite() {
            push_number(s, v);
        }
    };
    for v in [r.time, r.position[0], r.position[1], r.position[2]]
        .into_iter()
        .chain(r.rpy)
    {
        num(&mut s, v);
        s.push(',');
    }
    s.push_str(if r.feasible { "true," } else { "false," });
    s.push_str(r.status.name());
    s.push(',');
    if let Some(m) = r.max_tension() {
        num(&mut s, m);
    }
    for values in [&r.tensions, &r.lengths, &r.speeds] {
        for i in 0..n {
            s.push(',');
            if let Some(&v) = values.get(i) {
                num(&mut s, v);
            }
        }
    }
    s.push(',');
    if let Some(c) = r.cause {
        s.push_str(c.name());
    }
    if margin {
        s.push(',');
        if let Some(m) = r.margin {
            num(&mut s, m);
        }
    }
    if between {
        s.push(',');
        if let Some(t) = segment.and_then(|c| c.infeasible_at) {
            num(&mut s, t);
        }
    }
    s.push('\n');
    s
}

#[cfg(test)]
mod tests;
