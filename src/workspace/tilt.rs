//! The largest tilt at a position: the largest angle `theta` such that the platform,
//! turned from the config's orientation by any angle up to `theta` about the chosen
//! axis (or any horizontal axis), is still feasible there. The feasible angles need
//! not form an interval: the search scans `0, s, 2 s, ...` at the resolution
//! `s =` [`TILT_SCAN_STEP`] up to the first angle that is not feasible, then bisects
//! between it and the last feasible one to [`TILT_TOLERANCE`]. At each angle it checks
//! both directions (`+-theta`, or every azimuth of the cone). A band of infeasible
//! angles narrower than the scan step that falls between two scanned angles is the one
//! thing it can miss.

use super::point::{PointEvaluator, PointStatus};
use nalgebra::{Rotation3, Unit, Vector3};

/// Bisection stops when the bracket is this narrow (rad).
pub const TILT_TOLERANCE: f64 = 1e-4;

/// The resolution of the scan before the bisection (rad): one degree.
pub const TILT_SCAN_STEP: f64 = std::f64::consts::PI / 180.0;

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

/// The largest tilt (rad) about `axis` from `base` at `position`: the largest angle up to
/// which every angle from 0 is feasible, scanned at [`TILT_SCAN_STEP`] and then found
/// within [`TILT_TOLERANCE`] below the first change; [`MAX_TILT`] when every scanned
/// angle is feasible; `None` when `base` itself is not feasible.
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
    scan_then_bisect(&mut feasible_at)
}

/// The search of [`largest_tilt`] over a predicate of the angle.
fn scan_then_bisect(feasible_at: &mut dyn FnMut(f64) -> bool) -> Option<f64> {
    if !feasible_at(0.0) {
        return None;
    }
    let steps = (MAX_TILT / TILT_SCAN_STEP).ceil() as usize;
    // NB: the angles as multiples of the step, the last one MAX_TILT itself.
    let angle = |k: usize| {
        if k >= steps {
            MAX_TILT
        } else {
            k as f64 * TILT_SCAN_STEP
        }
    };
    let Some(k) = (1..=steps).find(|&k| !feasible_at(angle(k))) else {
        return Some(MAX_TILT);
    };
    let (mut lo, mut hi) = (angle(k - 1), angle(k));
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Feasible on `[0, a]` and `[b, MAX_TILT]`, a band `(a, b)` between: the answer is
    /// `a` (from below, within the tolerance), whatever lies beyond the band.
    #[test]
    fn a_band_of_infeasible_angles_stops_the_search_below_it() {
        for (a, b) in [(1.46, 1.56), (0.3, 0.33), (0.05, 1.5), (1.0, MAX_TILT)] {
            let mut f = |t: f64| t <= a || t >= b;
            let got = scan_then_bisect(&mut f).unwrap();
            assert!(got <= a && got > a - TILT_TOLERANCE, "({a}, {b}): {got}");
        }
        assert_eq!(scan_then_bisect(&mut |_| true), Some(MAX_TILT));
        assert_eq!(scan_then_bisect(&mut |t| t > 0.1), None);
        // Infeasible from 0.7: an interval, as by bisection alone.
        let got = scan_then_bisect(&mut |t| t < 0.7).unwrap();
        assert!(got < 0.7 && got > 0.7 - TILT_TOLERANCE, "{got}");
    }
}
