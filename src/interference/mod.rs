//! Interference at one pose (docs/model.md 2 gives the free segments): whether two cables
//! come closer than their diameter plus a clearance, whether a cable passes through the
//! platform or an obstacle, and whether the platform overlaps an obstacle.
//!
//! A cable is its straight free segment, from the tangent point `C_i` where it leaves
//! its pulley to its anchor `A_i` (the wrap on the pulley is not checked). Shapes are
//! convex polytopes ([`ConvexPolytope`]): a box, or the convex hull of a vertex list
//! (computed here: the user lists points, not faces). Touching a shape's surface is not
//! interference, entering its interior is; so a cable anchored on the platform's surface
//! may leave it, and the platform and cables are treated as their centre lines and
//! given shapes (any margin is part of the shape).
//!
//! [`Interference::check`] takes one pose and its cable geometry, so it serves any
//! orientation.

mod polytope;
mod segment;

pub use polytope::{ConvexPolytope, HullError, MAX_HULL_VERTICES, SURFACE_EPS};
use segment::Prepared;
pub use segment::{segment_distance, Closest};

use crate::kinematics::{CableGeometry, CableRoute, Pose};
use nalgebra::Vector3;

/// A named world-frame obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Name used in output.
    pub name: String,
    /// Its shape (world frame, m).
    pub shape: ConvexPolytope,
}

/// What is checked, validated: built once per config.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Interference {
    /// Whether two cables closer than [`Interference::cable_limit`] make a point
    /// `interference`.
    pub cable_cable: bool,
    /// Cable diameter plus clearance (m): the closest two cable axes may come.
    pub cable_limit: f64,
    /// The platform's shape in the platform frame, if given.
    pub platform: Option<ConvexPolytope>,
    /// The obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Anchors `e_i` in the platform frame, in cable order.
    anchors: Vec<Vector3<f64>>,
    /// The cable pairs whose distance is measured: all but those that share an anchor
    /// or a pulley point, which meet there by construction.
    pairs: Vec<(usize, usize)>,
}

/// The first interference found at a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hit {
    /// Cables `i` and `j` (in cable order) at `distance` (m), below the limit.
    CableCable {
        /// First cable.
        i: usize,
        /// Second cable.
        j: usize,
        /// Their free segments' closest distance (m).
        distance: f64,
    },
    /// Cable `i` passes through the platform.
    CablePlatform {
        /// The cable.
        cable: usize,
    },
    /// Cable `i` passes through obstacle `k`.
    CableObstacle {
        /// The cable.
        cable: usize,
        /// The obstacle, in config order.
        obstacle: usize,
    },
    /// The platform overlaps obstacle `k`.
    PlatformObstacle {
        /// The obstacle, in config order.
        obstacle: usize,
    },
}

/// What [`Interference::check`] found at one pose.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Verdict {
    /// The smallest distance between checked cable pairs and the pair (m, `i < j`),
    /// when measured; `None` with fewer than two checked cables.
    pub min_cable_distance: Option<(f64, usize, usize)>,
    /// The first interference, in the order cable-cable, cable-platform, obstacles.
    pub hit: Option<Hit>,
}

/// The distance of one cable pair at a pose (for `pose`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairDistance {
    /// First cable.
    pub i: usize,
    /// Second cable.
    pub j: usize,
    /// Closest distance of their free segments (m).
    pub distance: f64,
}

impl Interference {
    /// The checks for `routes`: cable pairs closer than `cable_limit` (m) interfere when
    /// `cable_cable`; cables and the platform against `platform` (platform frame) and
    /// `obstacles` (world frame). Pairs of cables with a common anchor or pulley point
    /// (within 1e-9 m) are left out: they meet there whatever the pose.
    pub fn new(
        routes: &[CableRoute],
        cable_cable: bool,
        cable_limit: f64,
        platform: Option<ConvexPolytope>,
        obstacles: Vec<Obstacle>,
    ) -> Self {
        let n = routes.len();
        let mut pairs = Vec::with_capacity(n * n.saturating_sub(1) / 2);
        for i in 0..n {
            for j in i + 1..n {
                let (a, b) = (&routes[i], &routes[j]);
                let shared = (a.anchor - b.anchor).norm() <= 1e-9
                    || (a.pulley.point - b.pulley.point).norm() <= 1e-9;
                if !shared {
                    pairs.push((i, j));
                }
            }
        }
        Interference {
            cable_cable,
            cable_limit,
            platform,
            obstacles,
            anchors: routes.iter().map(|r| r.anchor).collect(),
            pairs,
        }
    }

    /// Whether any check can make a point `interference`.
    pub fn is_active(&self) -> bool {
        self.cable_cable || self.platform.is_some() || !self.obstacles.is_empty()
    }

    /// The cable pairs measured, `(i, j)` with `i < j`.
    pub fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// Cable `i`'s free segment at `pose`: its tangent point and its anchor (world frame).
    fn segment(&self, pose: &Pose, geometry: &[CableGeometry], i: usize) -> [Vector3<f64>; 2] {
        [
            geometry[i].tangent_point,
            pose.position + pose.rotation * self.anchors[i],
        ]
    }

    /// Checks one pose, whose cable geometry (in cable order) is `geometry`. The
    /// cable distances are measured when `cable_cable` is on or `measure` is asked.
    pub fn check(&self, pose: &Pose, geometry: &[CableGeometry], measure: bool) -> Verdict {
        let mut v = Verdict::default();
        let n = self.anchors.len().min(geometry.len());
        // NB: the segments are prepared once into a fixed buffer: an allocation per
        // point would cost as much as the pairs.
        let mut buf = [Prepared::default(); crate::workspace::INLINE_CABLES];
        let mut heap = Vec::new();
        let segments: &mut [Prepared] = if n <= buf.len() {
            &mut buf[..n]
        } else {
            heap.resize(n, Prepared::default());
            &mut heap
        };
        for (i, s) in segments.iter_mut().enumerate() {
            let [c, a] = self.segment(pose, geometry, i);
            *s = Prepared::new(&c, &a);
        }
        if self.cable_cable || measure {
            // NB: squared distances, one square root for the point.
            let mut best: Option<(f64, usize, usize)> = None;
            for &(i, j) in &self.pairs {
                let (p, q) = (&segments[i], &segments[j]);
                // NB: a pair whose bounding boxes are farther apart than the closest
                // pair so far cannot be closer.
                if best.is_some_and(|b| p.box_distance2(q) >= b.0) {
                    continue;
                }
                let d2 = segment::closest(p, q).0;
                if best.is_none_or(|b| d2 < b.0) {
                    best = Some((d2, i, j));
                }
            }
            let best = best.map(|(d2, i, j)| (d2.sqrt(), i, j));
            v.min_cable_distance = best;
            if let Some((distance, i, j)) =
                best.filter(|b| self.cable_cable && b.0 < self.cable_limit)
            {
                v.hit = Some(Hit::CableCable { i, j, distance });
                return v;
            }
        }
        if let Some(shape) = &self.platform {
            for (cable, e) in self.anchors.iter().enumerate().take(n) {
                // NB: in the platform frame, where the shape and the anchor are given.
                let c = pose
                    .rotation
                    .inverse_transform_vector(&(geometry[cable].tangent_point - pose.position));
                if shape.segment_enters(&c, e) {
                    v.hit = Some(Hit::CablePlatform { cable });
                    return v;
                }
            }
        }
        for (k, o) in self.obstacles.iter().enumerate() {
            for cable in 0..n {
                let [c, a] = self.segment(pose, geometry, cable);
                if o.shape.segment_enters(&c, &a) {
                    v.hit = Some(Hit::CableObstacle { cable, obstacle: k });
                    return v;
                }
            }
            if let Some(shape) = &self.platform {
                if shape.overlaps(&pose.position, &pose.rotation, &o.shape) {
                    v.hit = Some(Hit::PlatformObstacle { obstacle: k });
                    return v;
                }
            }
        }
        v
    }

    /// The distance of every measured cable pair at `pose`, in pair order.
    pub fn pair_distances(&self, pose: &Pose, geometry: &[CableGeometry]) -> Vec<PairDistance> {
        self.pairs
            .iter()
            .map(|&(i, j)| {
                let [a0, a1] = self.segment(pose, geometry, i);
                let [b0, b1] = self.segment(pose, geometry, j);
                PairDistance {
                    i,
                    j,
                    distance: segment_distance(&a0, &a1, &b0, &b1).distance,
                }
            })
            .collect()
    }
}

impl Hit {
    /// What the point's detail says, with cable and obstacle names.
    pub fn describe(&self, routes: &[CableRoute], obstacles: &[Obstacle], limit: f64) -> String {
        match *self {
            Hit::CableCable { i, j, distance } => format!(
                "cables {} and {}: {distance:.6} m apart, below diameter + clearance {limit} m",
                routes[i].name, routes[j].name
            ),
            Hit::CablePlatform { cable } => {
                format!("cable {} passes through the platform", routes[cable].name)
            }
            Hit::CableObstacle { cable, obstacle } => format!(
                "cable {} passes through obstacle {}",
                routes[cable].name, obstacles[obstacle].name
            ),
            Hit::PlatformObstacle { obstacle } => {
                format!(
                    "the platform overlaps obstacle {}",
                    obstacles[obstacle].name
                )
            }
        }
    }
}
