//! The closest distance between two segments, in closed form (after Ericson, *Real-Time
//! Collision Detection*, 5.1.9): minimise `|P(s) - Q(t)|` over `s, t` in `[0, 1]`.

use nalgebra::Vector3;

/// The closest points of two segments: `P(s) = p0 + s (p1 - p0)` and
/// `Q(t) = q0 + t (q1 - q0)`, and their distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// `|P(s) - Q(t)|` (m), the smallest over both segments.
    pub distance: f64,
    /// Parameter of the closest point on the first segment, in `[0, 1]`.
    pub s: f64,
    /// Parameter of the closest point on the second segment, in `[0, 1]`.
    pub t: f64,
}

/// Below this squared length (relative to the other segment's, or 1e-300 absolute) a
/// segment counts as a point.
const DEGENERATE: f64 = 1e-24;

/// Below this `1 - cos^2` of their angle two segments count as nearly parallel: the
/// stationary point of the line problem is then ill-conditioned (its error grows like
/// `1 / angle^2`), so the four end-to-segment distances, exact on the boundary, are
/// taken too. NB: with both, the distance is within about `1e-8` of the segments'
/// length at any angle: the interior solution's error is at most `length * eps / angle`
/// above this angle, and below it the boundary's excess is at most `length * angle`.
const NEAR_PARALLEL: f64 = 1e-6;

/// The closest distance between the segments `p0 p1` and `q0 q1`, robust for parallel,
/// collinear and degenerate (point) segments.
///
/// ```
/// use cdpr_wfw::interference::segment_distance;
/// use nalgebra::Vector3;
///
/// // Two crossing segments one unit apart along z.
/// let c = segment_distance(
///     &Vector3::new(-1.0, 0.0, 0.0), &Vector3::new(1.0, 0.0, 0.0),
///     &Vector3::new(0.0, -1.0, 1.0), &Vector3::new(0.0, 1.0, 1.0),
/// );
/// assert_eq!((c.distance, c.s, c.t), (1.0, 0.5, 0.5));
/// ```
pub fn segment_distance(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> Closest {
    let (p, q) = (Prepared::new(p0, p1), Prepared::new(q0, q1));
    let (d2, s, t) = closest(&p, &q);
    Closest {
        distance: d2.sqrt(),
        s,
        t,
    }
}

/// A segment with its direction and squared length, computed once for all its pairs.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Prepared {
    start: Vector3<f64>,
    direction: Vector3<f64>,
    length2: f64,
    /// `1 / length2` (infinite for a point): divisions are the slow part of a pair.
    inverse: f64,
    /// The corners of its bounding box, for a lower bound of a pair's distance.
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

impl Prepared {
    /// The segment from `a` to `b`.
    pub(crate) fn new(a: &Vector3<f64>, b: &Vector3<f64>) -> Self {
        let direction = b - a;
        let length2 = direction.norm_squared();
        Prepared {
            start: *a,
            direction,
            length2,
            inverse: 1.0 / length2,
            lo: a.inf(b),
            hi: a.sup(b),
        }
    }

    /// A lower bound of the squared distance to `other`: that of their bounding boxes.
    #[inline]
    pub(crate) fn box_distance2(&self, other: &Prepared) -> f64 {
        let gap = (other.lo - self.hi)
            .sup(&(self.lo - other.hi))
            .sup(&Vector3::zeros());
        gap.norm_squared()
    }
}

/// The squared closest distance of two prepared segments and its parameters `(s, t)`.
#[inline]
pub(crate) fn closest(p: &Prepared, q: &Prepared) -> (f64, f64, f64) {
    let (d1, d2) = (&p.direction, &q.direction);
    let r = p.start - q.start;
    let (a, e) = (p.length2, q.length2);
    let f = d2.dot(&r);
    let tiny = DEGENERATE * a.max(e) + 1e-300;
    let at = |s: f64, t: f64| ((r + s * d1) - t * d2).norm_squared();
    if a <= tiny && e <= tiny {
        return (at(0.0, 0.0), 0.0, 0.0);
    }
    if a <= tiny {
        let t = (f * q.inverse).clamp(0.0, 1.0);
        return (at(0.0, t), 0.0, t);
    }
    let c = d1.dot(&r);
    let (ia, ie) = (p.inverse, q.inverse);
    if e <= tiny {
        let s = (-c * ia).clamp(0.0, 1.0);
        return (at(s, 0.0), s, 0.0);
    }
    let b = d1.dot(d2);
    let denom = a * e - b * b;
    // The stationary point of the line problem, clamped to the first segment, then the
    // second's point closest to it, and the first's again if that was clamped.
    let s = if denom > 0.0 {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let t = (b * s + f) * ie;
    let (s, t) = if t < 0.0 {
        ((-c * ia).clamp(0.0, 1.0), 0.0)
    } else if t > 1.0 {
        (((b - c) * ia).clamp(0.0, 1.0), 1.0)
    } else {
        (s, t)
    };
    let best = (at(s, t), s, t);
    if denom > NEAR_PARALLEL * a * e {
        return best;
    }
    // NB: nearly parallel: an end of one against the other is exact on the boundary.
    let onto = |x: f64, inverse: f64| (x * inverse).clamp(0.0, 1.0);
    [
        (0.0, onto(f, ie)),
        (1.0, onto(f + b, ie)),
        (onto(-c, ia), 0.0),
        (onto(b - c, ia), 1.0),
    ]
    .into_iter()
    .map(|(s, t)| (at(s, t), s, t))
    .fold(best, |m, x| if x.0 < m.0 { x } else { m })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    fn dist(p0: [f64; 3], p1: [f64; 3], q0: [f64; 3], q1: [f64; 3]) -> Closest {
        segment_distance(&p0.into(), &p1.into(), &q0.into(), &q1.into())
    }

    #[test]
    fn crossing_segments_meet() {
        let c = dist(
            [-1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 1.0, 0.0],
        );
        assert_eq!((c.distance, c.s, c.t), (0.0, 0.5, 0.5));
    }

    #[test]
    fn skew_segments_by_hand() {
        // The lines x = 0 (along y, at z = 2) and y = 0 (along x): closest at their
        // common normal, 2 apart; the second segment stops short at x = -1.
        let c = dist(
            [0.0, -3.0, 2.0],
            [0.0, 1.0, 2.0],
            [-5.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
        );
        // Closest: (0, 0, 2) on P is not reachable by Q, whose nearest end is (-1, 0, 0).
        assert!((c.distance - 5f64.sqrt()).abs() < 1e-15, "{c:?}");
        assert!((c.s - 0.75).abs() < 1e-15 && c.t == 1.0, "{c:?}");
    }

    #[test]
    fn parallel_segments() {
        // Overlapping in x: the distance is the gap between the lines.
        let c = dist(
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [1.0, 0.5, 0.0],
            [3.0, 0.5, 0.0],
        );
        assert!((c.distance - 0.5).abs() < 1e-15, "{c:?}");
        // Not overlapping: end to end.
        let c = dist(
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [4.0, 4.0, 0.0],
            [5.0, 4.0, 0.0],
        );
        assert!((c.distance - 5.0).abs() < 1e-15, "{c:?}");
        assert_eq!((c.s, c.t), (1.0, 0.0));
        // Antiparallel and overlapping.
        let c = dist(
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [3.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
        );
        assert!((c.distance - 1.0).abs() < 1e-15, "{c:?}");
    }

    #[test]
    fn collinear_segments() {
        let c = dist(
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 1.0],
            [3.0, 3.0, 3.0],
            [2.0, 2.0, 2.0],
        );
        assert!((c.distance - 3f64.sqrt()).abs() < 1e-15, "{c:?}");
        assert_eq!((c.s, c.t), (1.0, 1.0));
        // Overlapping collinear segments meet.
        let c = dist(
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [5.0, 0.0, 0.0],
        );
        assert_eq!(c.distance, 0.0);
    }

    #[test]
    fn touching_at_an_end() {
        // The end of one on the interior of the other.
        let c = dist(
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 3.0, 0.0],
        );
        assert_eq!((c.distance, c.s, c.t), (0.0, 0.5, 0.0));
        // A common end point (two cables at one anchor).
        let c = dist(
            [0.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [0.0, 0.0, 0.0],
            [-1.0, 3.0, 2.0],
        );
        assert_eq!((c.distance, c.s, c.t), (0.0, 0.0, 0.0));
    }

    #[test]
    fn degenerate_segments_are_points() {
        let c = dist(
            [1.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
        );
        assert_eq!((c.distance, c.s, c.t), (1.0, 0.0, 0.5));
        let c = dist(
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [3.0, 4.0, 0.0],
            [3.0, 4.0, 0.0],
        );
        assert_eq!((c.distance, c.s, c.t), (4f64.hypot(1.0), 1.0, 0.0));
        let c = dist(
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [3.0, 4.0, 0.0],
            [3.0, 4.0, 0.0],
        );
        assert_eq!(c.distance, 5.0);
    }

    /// The distance from `p` to the segment `a b`, by its own closed form.
    fn point_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        let d = b - a;
        let t = if d.norm_squared() > 0.0 {
            ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p - (a + t * d)).norm()
    }

    fn arb_point() -> impl Strategy<Value = Vector3<f64>> {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| v(x, y, z))
    }

    /// A second segment: random, nearly parallel to the first, or collinear with it.
    fn arb_pair() -> impl Strategy<Value = [Vector3<f64>; 4]> {
        (
            arb_point(),
            arb_point(),
            arb_point(),
            arb_point(),
            0usize..4,
            -1e-9..1e-9f64,
            -2.0..2.0f64,
        )
            .prop_map(|(p0, p1, q0, q1, kind, wobble, shift)| {
                let d = p1 - p0;
                match kind {
                    0 => [p0, p1, q0, q1],
                    // Nearly parallel: q runs along d, tilted by `wobble`.
                    1 => [p0, p1, q0, q0 + shift * d + wobble * q1],
                    // Collinear.
                    2 => [p0, p1, p0 + shift * d, p0 + (shift + 0.7) * d],
                    // A point against a segment.
                    _ => [p0, p1, q0, q0],
                }
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// Against brute force: the closed form is never above a dense sampling of
        /// one segment against the exact point-segment distance to the other, and
        /// never below it by more than the sampling's resolution; its points are on
        /// the segments at the distance it reports.
        #[test]
        fn closed_form_matches_brute_force([p0, p1, q0, q1] in arb_pair()) {
            let c = segment_distance(&p0, &p1, &q0, &q1);
            prop_assert!((0.0..=1.0).contains(&c.s) && (0.0..=1.0).contains(&c.t));
            let gap = ((p0 + c.s * (p1 - p0)) - (q0 + c.t * (q1 - q0))).norm();
            prop_assert!((gap - c.distance).abs() <= 1e-15 * (1.0 + gap));
            let n = 2000;
            let mut brute = f64::INFINITY;
            for k in 0..=n {
                let s = k as f64 / n as f64;
                brute = brute.min(point_segment(&(p0 + s * (p1 - p0)), &q0, &q1));
            }
            for k in 0..=n {
                let t = k as f64 / n as f64;
                brute = brute.min(point_segment(&(q0 + t * (q1 - q0)), &p0, &p1));
            }
            // NB: the sampled minimum is within half a sample spacing along either
            // segment of the true one (the distance is 1-Lipschitz in each point).
            let length = (p1 - p0).norm().max((q1 - q0).norm());
            let resolution = 0.5 * length / n as f64;
            // NB: 1e-8 of the length is the accuracy at any angle (see NEAR_PARALLEL).
            prop_assert!(c.distance <= brute + 1e-12 + 1e-8 * length, "{:?} brute {}", c, brute);
            prop_assert!(c.distance >= brute - resolution - 1e-12, "{:?} brute {}", c, brute);
        }

        /// The distance is symmetric in the two segments and in their directions.
        #[test]
        fn symmetric([p0, p1, q0, q1] in arb_pair()) {
            let d = segment_distance(&p0, &p1, &q0, &q1).distance;
            for e in [
                segment_distance(&q0, &q1, &p0, &p1).distance,
                segment_distance(&p1, &p0, &q1, &q0).distance,
            ] {
                prop_assert!((d - e).abs() <= 2e-8, "{} vs {}", d, e);
            }
        }
    }
}
