//! The largest tilt at a position: the largest angle `theta` such that the platform,
//! turned from the config's orientation by any angle up to `theta` about the chosen
//! axis (or any horizontal axis), is still feasible there. Found by bisection on
//! `[0, MAX_TILT]` to [`TILT_TOLERANCE`]; like every bisection it assumes that the
//! feasible angles form an interval around 0, and at each angle it checks both
//! directions (`+-theta`, or every azimuth of the cone).

use super::point::{PointEvaluator, PointStatus};
use nalgebra::{Rotation3, Unit, Vector3};

/// Bisection stops when the bracket is this narrow (rad).
pub const TILT_TOLERANCE: f64 = 1e-4;

/// The largest tilt searched (rad): a quarter turn.
pub const MAX_TILT: f64 = std::f64::consts::FRAC_PI_2;

/// Azimuths of the horizontal tilt axes checked for [`TiltAxis::Cone`].
pub const CONE_AZIMUTHS: usize = 8;

/// The axes of a tilt, world frame, through the platform centre.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TiltAxis {
    /// About x.
    Roll,
    /// About y.
    Pitch,
    /// About z.
    Yaw,
    /// About every horizontal axis (the cone of tilts of the vertical), checked at
    /// [`CONE_AZIMUTHS`] evenly spaced azimuths.
    Cone,
}

impl TiltAxis {
    /// Every value, in the order of the documentation.
    pub const ALL: [TiltAxis; 4] = [
        TiltAxis::Roll,
        TiltAxis::Pitch,
        TiltAxis::Yaw,
        TiltAxis::Cone,
    ];

    /// The name used in output.
    pub fn name(self) -> &'static str {
        match self {
            TiltAxis::Roll => "roll",
            TiltAxis::Pitch => "pitch",
            TiltAxis::Yaw => "yaw",
            TiltAxis::Cone => "cone",
        }
    }

    /// The rotation axes checked at each angle (both signs for one axis).
    fn axes(self) -> Vec<Unit<Vector3<f64>>> {
        let one = |a: Unit<Vector3<f64>>| vec![a, -a];
        match self {
            TiltAxis::Roll => one(Vector3::x_axis()),
            TiltAxis::Pitch => one(Vector3::y_axis()),
            TiltAxis::Yaw => one(Vector3::z_axis()),
            TiltAxis::Cone => (0..CONE_AZIMUTHS)
                .map(|k| {
                    let phi = std::f64::consts::TAU * k as f64 / CONE_AZIMUTHS as f64;
                    Unit::new_normalize(Vector3::new(phi.cos(), phi.sin(), 0.0))
                })
                .collect(),
        }
    }
}

/// The largest tilt (rad) about `axis` from `base` at `position`, within
/// [`TILT_TOLERANCE`] below the true value; `None` when `base` itself is not feasible.
pub fn largest_tilt(
    ev: &mut PointEvaluator<'_>,
    position: [f64; 3],
    base: &Rotation3<f64>,
    axis: TiltAxis,
) -> Option<f64> {
    let axes = axis.axes();
    let mut feasible_at = |theta: f64| {
        axes.iter().all(|a| {
            let r = Rotation3::from_axis_angle(a, theta) * base;
            // NB: one evaluation per orientation; a check of the pose belongs here.
            ev.evaluate_at(position, &r).status == PointStatus::Feasible
        })
    };
    if !feasible_at(0.0) {
        return None;
    }
    if feasible_at(MAX_TILT) {
        return Some(MAX_TILT);
    }
    let (mut lo, mut hi) = (0.0, MAX_TILT);
    while hi - lo > TILT_TOLERANCE {
        let mid = 0.5 * (lo + hi);
        if feasible_at(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}
