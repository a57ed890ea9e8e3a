//! Convex polytopes as half-spaces `n . x <= d` (with their vertices and edge
//! directions): the hull of a vertex list, whether a segment enters the interior, and
//! whether two interiors overlap (the separating axis test).

use nalgebra::{Rotation3, Vector3};

/// The most vertices a hull is built from: the hull is found by testing every plane
/// through three of them (`O(n^4)`, about 0.1 s at this many).
pub const MAX_HULL_VERTICES: usize = 64;

/// Within this distance (m) of its surface a point counts as on the surface: touching is
/// not entering.
pub const SURFACE_EPS: f64 = 1e-9;

/// A bounded convex polytope with a non-empty interior.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexPolytope {
    /// Unit outward face normals `n_k`.
    normals: Vec<Vector3<f64>>,
    /// Face offsets `d_k`: the polytope is `n_k . x <= d_k` for every `k`.
    offsets: Vec<f64>,
    /// Its vertices (the extreme points of the input).
    vertices: Vec<Vector3<f64>>,
    /// Unit directions of its edges, one per parallel class.
    edges: Vec<Vector3<f64>>,
    /// The centre and radius of a sphere that holds it (for a quick rejection).
    centre: Vector3<f64>,
    radius: f64,
}

/// Why a vertex list has no hull with an interior.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HullError {
    /// Fewer than 4 vertices.
    TooFew,
    /// More than [`MAX_HULL_VERTICES`].
    TooMany,
    /// All vertices on one plane (or line, or point): no volume.
    Flat,
}

impl std::fmt::Display for HullError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HullError::TooFew => f.write_str("a convex hull needs at least 4 vertices"),
            HullError::TooMany => write!(f, "at most {MAX_HULL_VERTICES} vertices"),
            HullError::Flat => {
                f.write_str("the vertices lie in one plane, so their hull has no volume")
            }
        }
    }
}

impl ConvexPolytope {
    /// The box of edge lengths `size` (all > 0) centred on `centre`, axes along x, y, z.
    pub fn cuboid(centre: Vector3<f64>, size: Vector3<f64>) -> Result<Self, HullError> {
        let h = size / 2.0;
        let corners: Vec<Vector3<f64>> = (0..8)
            .map(|k| {
                let sign = |bit: usize| if k >> bit & 1 == 1 { 1.0 } else { -1.0 };
                centre + Vector3::new(sign(0) * h.x, sign(1) * h.y, sign(2) * h.z)
            })
            .collect();
        Self::hull(&corners)
    }

    /// The convex hull of `vertices`. Every plane through three of them that has all
    /// of them on one side is a face (within a tolerance relative to their spread);
    /// vertices inside the hull are dropped.
    pub fn hull(vertices: &[Vector3<f64>]) -> Result<Self, HullError> {
        if vertices.len() < 4 {
            return Err(HullError::TooFew);
        }
        if vertices.len() > MAX_HULL_VERTICES {
            return Err(HullError::TooMany);
        }
        let lo = vertices.iter().fold(vertices[0], |m, v| m.inf(v));
        let hi = vertices.iter().fold(vertices[0], |m, v| m.sup(v));
        let scale = (hi - lo).amax();
        if scale == 0.0 {
            return Err(HullError::Flat);
        }
        let tol = 1e-9 * scale;
        let n = vertices.len();
        let mut normals: Vec<Vector3<f64>> = Vec::new();
        let mut offsets: Vec<f64> = Vec::new();
        let mut faces: Vec<Vec<usize>> = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let (a, b, c) = (vertices[i], vertices[j], vertices[k]);
                    let normal = (b - a).cross(&(c - a));
                    // NB: a sliver triangle's normal is rounding; a wider triple on the
                    // same face gives the plane.
                    if normal.norm() <= 1e-9 * scale * scale {
                        continue;
                    }
                    let normal = normal.normalize();
                    let d = normal.dot(&a);
                    let (mut above, mut below) = (false, false);
                    for v in vertices {
                        let h = normal.dot(v) - d;
                        above |= h > tol;
                        below |= h < -tol;
                    }
                    let (normal, d) = match (above, below) {
                        (false, false) => return Err(HullError::Flat),
                        (false, true) => (normal, d),
                        (true, false) => (-normal, -d),
                        (true, true) => continue,
                    };
                    let known = normals
                        .iter()
                        .zip(&offsets)
                        .any(|(m, e)| m.dot(&normal) > 1.0 - 1e-12 && (e - d).abs() <= tol);
                    if !known {
                        faces.push(
                            (0..n)
                                .filter(|&v| (normal.dot(&vertices[v]) - d).abs() <= tol)
                                .collect(),
                        );
                        normals.push(normal);
                        offsets.push(d);
                    }
                }
            }
        }
        if normals.len() < 4 {
            return Err(HullError::Flat);
        }
        // The vertices: those on three faces or more (the input's extreme points).
        let mut keep: Vec<usize> = (0..n)
            .filter(|&v| faces.iter().filter(|f| f.contains(&v)).count() >= 3)
            .collect();
        keep.dedup_by(|a, b| (vertices[*a] - vertices[*b]).norm() <= tol);
        let kept: Vec<Vector3<f64>> = keep.iter().map(|&v| vertices[v]).collect();
        // An edge is where two faces meet: along the cross product of their normals.
        let mut edges: Vec<Vector3<f64>> = Vec::new();
        for f in 0..faces.len() {
            for g in f + 1..faces.len() {
                let shared = faces[f].iter().filter(|v| faces[g].contains(v)).count();
                if shared < 2 {
                    continue;
                }
                let e = normals[f].cross(&normals[g]);
                if e.norm() < 1e-12 {
                    continue;
                }
                let e = e.normalize();
                if !edges.iter().any(|x| x.dot(&e).abs() > 1.0 - 1e-12) {
                    edges.push(e);
                }
            }
        }
        let centre = kept.iter().sum::<Vector3<f64>>() / kept.len() as f64;
        let radius = kept.iter().map(|v| (v - centre).norm()).fold(0.0, f64::max);
        Ok(ConvexPolytope {
            normals,
            offsets,
            vertices: kept,
            edges,
            centre,
            radius,
        })
    }

    /// The vertices (extreme points).
    pub fn vertices(&self) -> &[Vector3<f64>] {
        &self.vertices
    }

    /// The faces as `(unit outward normal, offset)`: the polytope is `n . x <= d`.
    pub fn faces(&self) -> impl Iterator<Item = (&Vector3<f64>, f64)> {
        self.normals.iter().zip(self.offsets.iter().copied())
    }

    /// How far inside `p` lies: the smallest `d_k - n_k . p` (negative outside).
    pub fn depth(&self, p: &Vector3<f64>) -> f64 {
        self.faces()
            .map(|(n, d)| d - n.dot(p))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether the segment `a b` passes through the interior: some part of it deeper
    /// than [`SURFACE_EPS`] inside every face. A segment that only touches the surface
    /// (at an end, along a face or an edge) does not.
    pub fn segment_enters(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        // NB: a quick rejection by the bounding sphere: most segments pass far away.
        let d = b - a;
        let len2 = d.norm_squared();
        let t = if len2 > 0.0 {
            ((self.centre - a).dot(&d) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        if (a + t * d - self.centre).norm_squared() >= self.radius * self.radius {
            return false;
        }
        // Clip [0, 1] to the part of the segment inside every shrunk face (Liang-Barsky).
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (n, off) in self.faces() {
            let room = off - SURFACE_EPS - n.dot(a);
            let rate = n.dot(&d);
            if rate == 0.0 {
                if room <= 0.0 {
                    return false;
                }
            } else if rate > 0.0 {
                t1 = t1.min(room / rate);
            } else {
                t0 = t0.max(room / rate);
            }
            if t0 >= t1 {
                return false;
            }
        }
        true
    }

    /// Whether the interiors of `self` placed at `(position, rotation)` (its own frame
    /// to the world) and of `other` (world frame) overlap by more than [`SURFACE_EPS`]:
    /// no face normal of either and no cross product of their edge directions
    /// separates them.
    pub fn overlaps(
        &self,
        position: &Vector3<f64>,
        rotation: &Rotation3<f64>,
        other: &ConvexPolytope,
    ) -> bool {
        let centre = position + rotation * self.centre;
        let reach = self.radius + other.radius;
        if (centre - other.centre).norm_squared() >= reach * reach {
            return false;
        }
        // NB: projections of `self` are taken in its own frame (the axis rotated back),
        // so that its vertices are never moved.
        let separates = |axis: &Vector3<f64>| -> bool {
            let local = rotation.inverse_transform_vector(axis);
            let shift = axis.dot(position);
            let (a_lo, a_hi) = extent(&self.vertices, &local, shift);
            let (b_lo, b_hi) = extent(&other.vertices, axis, 0.0);
            a_hi <= b_lo + SURFACE_EPS || b_hi <= a_lo + SURFACE_EPS
        };
        if self.normals.iter().any(|n| separates(&(rotation * n))) {
            return false;
        }
        if other.normals.iter().any(&separates) {
            return false;
        }
        for e in &self.edges {
            let e = rotation * e;
            for f in &other.edges {
                let axis = e.cross(f);
                let norm = axis.norm();
                if norm > 1e-9 && separates(&(axis / norm)) {
                    return false;
                }
            }
        }
        true
    }
}

/// The interval `[min, max]` of `v . axis + shift` over `vertices`.
fn extent(vertices: &[Vector3<f64>], axis: &Vector3<f64>, shift: f64) -> (f64, f64) {
    vertices
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            let x = v.dot(axis) + shift;
            (lo.min(x), hi.max(x))
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    fn unit_cube() -> ConvexPolytope {
        ConvexPolytope::cuboid(Vector3::zeros(), v(2.0, 2.0, 2.0)).unwrap()
    }

    #[test]
    fn a_box_has_six_faces_eight_vertices_three_edge_directions() {
        let c = unit_cube();
        assert_eq!(c.faces().count(), 6);
        assert_eq!(c.vertices().len(), 8);
        assert_eq!(c.edges.len(), 3);
        for (n, d) in c.faces() {
            assert!(
                (d - 1.0).abs() < 1e-15 && (n.amax() - 1.0).abs() < 1e-15,
                "{n} {d}"
            );
        }
    }

    #[test]
    fn hull_drops_inner_vertices_and_finds_a_tetrahedron() {
        let t = [
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(0.0, 0.0, 1.0),
            v(0.1, 0.1, 0.1),
            v(0.5, 0.5, 0.0), // on an edge
        ];
        let h = ConvexPolytope::hull(&t).unwrap();
        assert_eq!(h.faces().count(), 4);
        assert_eq!(h.vertices().len(), 4);
        assert_eq!(h.edges.len(), 6);
        assert!((h.depth(&v(0.1, 0.1, 0.1)) - 0.1).abs() < 1e-12);
        assert!(h.depth(&v(0.5, 0.5, 0.5)) < 0.0);
    }

    #[test]
    fn flat_or_short_vertex_lists_are_refused() {
        let square = [
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(1.0, 1.0, 0.0),
        ];
        assert_eq!(ConvexPolytope::hull(&square), Err(HullError::Flat));
        assert_eq!(ConvexPolytope::hull(&square[..3]), Err(HullError::TooFew));
        assert_eq!(
            ConvexPolytope::hull(&[v(1.0, 1.0, 1.0); 5]),
            Err(HullError::Flat)
        );
        let line: Vec<_> = (0..5).map(|k| v(k as f64, 0.0, 0.0)).collect();
        assert_eq!(ConvexPolytope::hull(&line), Err(HullError::Flat));
        let many = vec![v(0.0, 0.0, 0.0); MAX_HULL_VERTICES + 1];
        assert_eq!(ConvexPolytope::hull(&many), Err(HullError::TooMany));
    }

    #[test]
    fn segments_through_touching_and_missing_a_box() {
        let c = unit_cube();
        // Straight through.
        assert!(c.segment_enters(&v(-3.0, 0.2, 0.1), &v(3.0, 0.0, 0.0)));
        // From a corner outwards, and from a corner along an edge: touching only.
        assert!(!c.segment_enters(&v(1.0, 1.0, 1.0), &v(2.0, 3.0, 4.0)));
        assert!(!c.segment_enters(&v(1.0, 1.0, 1.0), &v(1.0, 1.0, -5.0)));
        // Along a face.
        assert!(!c.segment_enters(&v(-3.0, 0.3, 1.0), &v(3.0, -0.2, 1.0)));
        // From a corner into the box (a cable pulled across its own platform).
        assert!(c.segment_enters(&v(1.0, 1.0, 1.0), &v(-2.0, -2.0, -1.5)));
        // Ending just inside; ending just short.
        assert!(c.segment_enters(&v(3.0, 0.0, 0.0), &v(0.999, 0.0, 0.0)));
        assert!(!c.segment_enters(&v(3.0, 0.0, 0.0), &v(1.001, 0.0, 0.0)));
        // Missing past a corner, inside the bounding sphere.
        assert!(!c.segment_enters(&v(1.05, 1.05, -3.0), &v(1.05, 1.05, 3.0)));
        // A point inside is a (degenerate) segment inside.
        assert!(c.segment_enters(&v(0.0, 0.0, 0.0), &v(0.0, 0.0, 0.0)));
    }

    #[test]
    fn boxes_overlap_touch_or_separate() {
        let a = unit_cube();
        let b = ConvexPolytope::cuboid(v(2.5, 0.0, 0.0), v(2.0, 2.0, 2.0)).unwrap();
        let id = Rotation3::identity();
        assert!(a.overlaps(&v(0.6, 0.0, 0.0), &id, &b));
        assert!(
            !a.overlaps(&v(0.5, 0.0, 0.0), &id, &b),
            "face to face touches"
        );
        assert!(!a.overlaps(&v(0.4, 0.0, 0.0), &id, &b));
        // Turned 45 degrees about z its reach along x is sqrt(2), not 1.
        let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_4);
        assert!(a.overlaps(&v(0.5 - (2f64.sqrt() - 1.0) + 0.01, 0.0, 0.0), &turn, &b));
        assert!(!a.overlaps(&v(0.5 - (2f64.sqrt() - 1.0) - 0.01, 0.0, 0.0), &turn, &b));
        // Edge against edge: two boxes turned about different axes, separated only by
        // the cross product of an edge of each.
        let ex = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_4);
        let ey = Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_4);
        let c = ConvexPolytope::hull(
            &b.vertices()
                .iter()
                .map(|p| ey * (p - v(2.5, 0.0, 0.0)))
                .collect::<Vec<_>>(),
        )
        .unwrap();
        // c is a cube turned about y, centred at the origin; a, turned about x, meets it
        // edge to edge along z at 2 sqrt(2) between centres.
        let gap = 2.0 * 2f64.sqrt();
        assert!(a.overlaps(&v(0.0, 0.0, gap - 0.01), &ex, &c));
        assert!(!a.overlaps(&v(0.0, 0.0, gap + 0.01), &ex, &c));
    }

    fn arb_point(scale: f64) -> impl Strategy<Value = Vector3<f64>> {
        (-scale..scale, -scale..scale, -scale..scale).prop_map(|(x, y, z)| v(x, y, z))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]

        /// A segment enters the hull exactly when a dense sampling of it finds a point
        /// inside, away from the surface; every input vertex is inside or on the hull.
        #[test]
        fn segment_enters_matches_sampling(
            pts in proptest::collection::vec(arb_point(1.0), 4..12),
            a in arb_point(2.0),
            b in arb_point(2.0),
        ) {
            let Ok(h) = ConvexPolytope::hull(&pts) else { return Ok(()); };
            for p in &pts {
                prop_assert!(h.depth(p) >= -1e-8);
            }
            let depths: Vec<f64> = (0..=4000)
                .map(|k| h.depth(&(a + (k as f64 / 4000.0) * (b - a))))
                .collect();
            let deepest = depths.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            // NB: undecided within a sample's reach of the surface.
            let reach = (b - a).norm() / 4000.0 + 1e-8;
            prop_assume!((deepest - SURFACE_EPS).abs() > reach);
            prop_assert_eq!(h.segment_enters(&a, &b), deepest > SURFACE_EPS);
        }

        /// Two hulls overlap exactly when a point lies deep in both: checked where
        /// sampling can tell (one placed at random against the other).
        #[test]
        fn overlap_is_symmetric_and_matches_vertices_inside(
            pa in proptest::collection::vec(arb_point(0.5), 4..9),
            pb in proptest::collection::vec(arb_point(0.5), 4..9),
            shift in arb_point(1.0),
            rot in arb_point(3.0),
        ) {
            let (Ok(a), Ok(b)) = (ConvexPolytope::hull(&pa), ConvexPolytope::hull(&pb)) else {
                return Ok(());
            };
            let r = Rotation3::new(rot);
            let o = a.overlaps(&shift, &r, &b);
            // The same pair seen from b's side.
            let back = r.inverse();
            let o2 = b.overlaps(&(back * -shift), &back, &a);
            prop_assert_eq!(o, o2);
            // A vertex of one deep inside the other proves an overlap.
            let placed: Vec<_> = a.vertices().iter().map(|p| shift + r * p).collect();
            if placed.iter().any(|p| b.depth(p) > 1e-6)
                || b.vertices().iter().any(|p| a.depth(&(r.inverse() * (p - shift))) > 1e-6)
            {
                prop_assert!(o);
            }
            // Every vertex of one outside a face of the other proves a separation.
            let outside_b = b.faces().any(|(n, d)| placed.iter().all(|p| n.dot(p) > d + 1e-6));
            if outside_b {
                prop_assert!(!o);
            }
        }
    }
}
