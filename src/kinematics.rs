//! Pulley-compensated inverse kinematics and the structure matrix (docs/model.md sections 2
//! and 3): for each cable, where it leaves its pulley, its length, its direction, and
//! the 6 x n matrix that maps cable tensions to the wrench on the platform.

use nalgebra::{DMatrix, Rotation3, Unit, Vector3};
use std::fmt;

/// Below this distance (m) a length counts as zero: the pose is invalid rather than
/// computed with a direction that rounding decides.
pub const GEOMETRY_EPS: f64 = 1e-9;

/// A swivelling pulley at the frame: where the cable enters it, its radius and axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Pulley {
    /// `O_i`: where the cable enters the pulley from the winch, on the swivel axis (world frame, m).
    pub point: Vector3<f64>,
    /// Pulley radius `r_i` (m, >= 0); 0 is the point model.
    pub radius: f64,
    /// Unit swivel axis `k_i`: the direction the cable travels along the axis as it arrives.
    pub axis: Unit<Vector3<f64>>,
}

/// One cable: its name, its pulley on the frame and its anchor on the platform.
#[derive(Debug, Clone, PartialEq)]
pub struct CableRoute {
    /// Name used in output and messages.
    pub name: String,
    /// The frame-side pulley.
    pub pulley: Pulley,
    /// `e_i`: the anchor on the platform, in the platform frame (m).
    pub anchor: Vector3<f64>,
}

/// Platform pose: centre `G` and orientation `R` (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Platform centre `G` (m).
    pub position: Vector3<f64>,
    /// Orientation `R` (platform to world).
    pub rotation: Rotation3<f64>,
}

/// Why a pose cannot be evaluated for one cable (docs/model.md 2, "Invalid poses").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InvalidPose {
    /// `D <= r`: the anchor lies inside (or on) the pulley.
    AnchorInsidePulley,
    /// `d_xy ~ 0` with `r > 0`: the anchor is on the swivel axis, the swivel angle is undefined.
    SwivelUndefined,
    /// `L_c ~ 0`: no free cable, the cable direction is undefined.
    ZeroFreeLength,
    /// The geometry is not finite (coordinates far beyond any robot).
    NonFinite,
}

impl fmt::Display for InvalidPose {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            InvalidPose::AnchorInsidePulley => "anchor inside the pulley (D <= r)",
            InvalidPose::SwivelUndefined => "anchor on the swivel axis (swivel angle undefined)",
            InvalidPose::ZeroFreeLength => "zero free cable length",
            InvalidPose::NonFinite => "geometry not finite (coordinates too large)",
        })
    }
}

/// The geometry of one cable at one pose (docs/model.md 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableGeometry {
    /// `L_c`: free cable length from the tangent point to the anchor (m).
    pub free_length: f64,
    /// `theta`: wrap angle on the pulley (rad).
    pub wrap_angle: f64,
    /// `L = L_c + r theta`: cable length from `O` to the anchor (m).
    pub length: f64,
    /// `u`: unit vector along the free cable, from the anchor towards the frame.
    pub unit: Vector3<f64>,
    /// `C`: where the cable leaves the pulley (world frame, m).
    pub tangent_point: Vector3<f64>,
    /// `M`: the pulley centre (world frame, m).
    pub pulley_centre: Vector3<f64>,
}

/// Inverse kinematics of one cable with pulley wrap, docs/model.md 2, for the anchor at
/// `anchor` (world frame).
///
/// The wrap angle uses the atan2 form, which is correct on both sides of `d_xy = r`
/// (the paper's acos form takes the wrong branch for `d_xy < r`). `r = 0` is the exact
/// point model.
///
/// ```
/// use cdpr_wfw::kinematics::{cable_geometry, Pulley};
/// use nalgebra::{Unit, Vector3};
///
/// let anchor = Vector3::new(0.0, 0.0, 0.0);
/// let mut pulley = Pulley {
///     point: Vector3::new(1.0, 0.0, 1.0),
///     radius: 0.0,
///     axis: Unit::new_normalize(Vector3::z()),
/// };
/// // The point model: the straight line from the anchor to the pulley point.
/// let g = cable_geometry(&pulley, &anchor).unwrap();
/// assert_eq!(g.length, 2f64.sqrt());
/// assert!((g.unit - Vector3::new(1.0, 0.0, 1.0) / 2f64.sqrt()).norm() < 1e-15);
/// // A pulley of radius r: the free segment plus the arc r theta on the pulley.
/// pulley.radius = 0.05;
/// let g = cable_geometry(&pulley, &anchor).unwrap();
/// assert!((g.length - (g.free_length + 0.05 * g.wrap_angle)).abs() < 1e-15);
/// assert!(g.free_length < 2f64.sqrt() && g.length > g.free_length);
/// ```
pub fn cable_geometry(
    pulley: &Pulley,
    anchor: &Vector3<f64>,
) -> Result<CableGeometry, InvalidPose> {
    let t = tangent(pulley, anchor)?;
    let (wrap_angle, length) = match t.wrap {
        // NB: the length is the free length so that r = 0 is the point model to the
        // last bit.
        Wrap::Point { cos } => (cos.clamp(-1.0, 1.0).acos(), t.free_length),
        // NB: gamma lies in (-pi, pi) whenever d_xy > 0, so atan2's branch is the
        // right one.
        Wrap::Pulley { sin, cos } => {
            let wrap_angle = std::f64::consts::PI - sin.atan2(cos);
            (wrap_angle, t.free_length + pulley.radius * wrap_angle)
        }
    };
    Ok(CableGeometry {
        free_length: t.free_length,
        wrap_angle,
        length,
        unit: t.unit,
        tangent_point: t.tangent_point,
        pulley_centre: t.pulley_centre,
    })
}

/// What fixes the wrap angle: `acos` of a cosine for the point model, the tangent
/// point's angle `gamma` about the pulley centre (by its sine and cosine) otherwise.
#[derive(Debug, Clone, Copy)]
enum Wrap {
    Point { cos: f64 },
    Pulley { sin: f64, cos: f64 },
}

/// The geometry of one cable up to, not including, its wrap angle: everything the
/// structure matrix needs, and the same validity checks as [`cable_geometry`].
#[derive(Debug, Clone, Copy)]
struct Tangent {
    free_length: f64,
    unit: Vector3<f64>,
    tangent_point: Vector3<f64>,
    pulley_centre: Vector3<f64>,
    wrap: Wrap,
}

fn tangent(pulley: &Pulley, anchor: &Vector3<f64>) -> Result<Tangent, InvalidPose> {
    let k = pulley.axis.as_ref();
    let d = anchor - pulley.point;
    if !(d.norm().is_finite()) {
        return Err(InvalidPose::NonFinite);
    }
    let d_z = d.dot(k);
    let p = d - d_z * k;
    let d_xy = p.norm();
    let r = pulley.radius;

    if r == 0.0 {
        let length = d.norm();
        if length <= GEOMETRY_EPS {
            return Err(InvalidPose::ZeroFreeLength);
        }
        return Ok(Tangent {
            free_length: length,
            unit: -d / length,
            tangent_point: pulley.point,
            pulley_centre: pulley.point,
            wrap: Wrap::Point { cos: d_z / length },
        });
    }

    if d_xy <= GEOMETRY_EPS {
        return Err(InvalidPose::SwivelUndefined);
    }
    let s = p / d_xy;
    let centre = pulley.point + r * s;
    let big_d = ((d_xy - r).powi(2) + d_z * d_z).sqrt();
    if big_d - r <= GEOMETRY_EPS {
        return Err(InvalidPose::AnchorInsidePulley);
    }
    let free_length = ((big_d - r) * (big_d + r)).sqrt();
    if free_length <= GEOMETRY_EPS {
        return Err(InvalidPose::ZeroFreeLength);
    }
    // NB: phi = atan2(d_z, d_xy - r) and beta = acos(r/D) are known through their
    // sines and cosines, so gamma = phi + beta (the tangent point's angle about M)
    // needs no trigonometry; only the wrap angle pi - gamma takes an atan2.
    let (cos_phi, sin_phi) = ((d_xy - r) / big_d, d_z / big_d);
    let (cos_beta, sin_beta) = (r / big_d, free_length / big_d);
    let cos_gamma = cos_phi * cos_beta - sin_phi * sin_beta;
    let sin_gamma = sin_phi * cos_beta + cos_phi * sin_beta;
    let tangent_point = centre + r * (cos_gamma * s + sin_gamma * k);
    Ok(Tangent {
        free_length,
        unit: (tangent_point - anchor) / free_length,
        tangent_point,
        pulley_centre: centre,
        wrap: Wrap::Pulley {
            sin: sin_gamma,
            cos: cos_gamma,
        },
    })
}

/// Fills `w` (6 x n) with the structure matrix at `pose` (docs/model.md 3): column i is
/// `[u_i; (R e_i) x u_i]`, with the tangent-point direction `u_i` and the moment arm
/// `R e_i` (not a unit vector: the paper's `e_i x L_i` with unit vectors is
/// dimensionally wrong).
///
/// `geometry` receives each cable's geometry. On an invalid pose, returns the index of
/// the first offending cable and the reason.
pub fn structure_matrix(
    routes: &[CableRoute],
    pose: &Pose,
    w: &mut DMatrix<f64>,
    geometry: &mut Vec<CableGeometry>,
) -> Result<(), (usize, InvalidPose)> {
    debug_assert_eq!(w.ncols(), routes.len());
    geometry.clear();
    for (i, route) in routes.iter().enumerate() {
        let arm = pose.rotation * route.anchor;
        let anchor = pose.position + arm;
        let g = cable_geometry(&route.pulley, &anchor).map_err(|e| (i, e))?;
        fill_column(w, i, &arm, &g.unit);
        geometry.push(g);
    }
    Ok(())
}

/// [`structure_matrix`] without the cable lengths: the same matrix and the same
/// invalid poses, one inverse tangent per cable cheaper (for rigid cables, whose
/// analysis needs no lengths).
pub fn structure_matrix_only(
    routes: &[CableRoute],
    pose: &Pose,
    w: &mut DMatrix<f64>,
) -> Result<(), (usize, InvalidPose)> {
    debug_assert_eq!(w.ncols(), routes.len());
    for (i, route) in routes.iter().enumerate() {
        let arm = pose.rotation * route.anchor;
        let anchor = pose.position + arm;
        let t = tangent(&route.pulley, &anchor).map_err(|e| (i, e))?;
        fill_column(w, i, &arm, &t.unit);
    }
    Ok(())
}

/// Column `i` of the structure matrix: `[u; (R e) x u]`.
fn fill_column(w: &mut DMatrix<f64>, i: usize, arm: &Vector3<f64>, unit: &Vector3<f64>) {
    let moment = arm.cross(unit);
    let mut col = w.column_mut(i);
    col[0] = unit.x;
    col[1] = unit.y;
    col[2] = unit.z;
    col[3] = moment.x;
    col[4] = moment.y;
    col[5] = moment.z;
}

/// Relative size below which a singular value of the structure matrix counts as zero
/// in [`structure_rank`]: far above rounding (about 1e-16 of the largest), far below
/// any design a robot could be built to.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// The rank of the structure matrix `w` restricted to the wrench rows `rows` (a motion
/// pattern's, [`crate::motion::MotionPattern::rows`]): the number of its singular values
/// above [`RANK_TOLERANCE`] times the largest. Below `rows.len()` the cables cannot
/// produce every wrench of those rows at this pose, whatever their tensions.
pub fn structure_rank(w: &DMatrix<f64>, rows: &[usize]) -> usize {
    let kept = w.select_rows(rows);
    let sv = kept.singular_values();
    let largest = sv.iter().copied().fold(0.0, f64::max);
    if largest.is_nan() || largest <= 0.0 {
        return 0;
    }
    sv.iter().filter(|&&s| s > RANK_TOLERANCE * largest).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rank test that can fail both ways: cables whose lines all cross the z axis
    /// cannot make a moment about it (rank 5), one anchor moved off that pattern can.
    #[test]
    fn structure_rank_sees_a_missing_moment() {
        let mut w = DMatrix::zeros(6, 8);
        let pose = Pose {
            position: Vector3::new(0.1, -0.2, 1.0),
            rotation: Rotation3::identity(),
        };
        // NB: pulley points homothetic to the anchors about the centre's vertical: every
        // cable's line lies in a vertical plane through the platform centre.
        let corners = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)];
        let mut routes = Vec::new();
        for (k, z) in [(0.0, 0.0), (1.0, 0.3)] {
            for &(sx, sy) in &corners {
                let anchor = Vector3::new(0.1 * sx, 0.1 * sy, 0.1 * k - 0.05);
                let point = pose.position + Vector3::new(20.0 * anchor.x, 20.0 * anchor.y, 2.0 + z);
                routes.push(CableRoute {
                    name: format!("C{}", routes.len() + 1),
                    pulley: Pulley {
                        point,
                        radius: 0.0,
                        axis: Vector3::z_axis(),
                    },
                    anchor,
                });
            }
        }
        structure_matrix_only(&routes, &pose, &mut w).unwrap();
        assert_eq!(structure_rank(&w, &[0, 1, 2, 3, 4, 5]), 5);
        assert_eq!(structure_rank(&w, &[0, 1, 2]), 3);
        routes[0].anchor.y += 0.02;
        structure_matrix_only(&routes, &pose, &mut w).unwrap();
        assert_eq!(structure_rank(&w, &[0, 1, 2, 3, 4, 5]), 6);
        assert_eq!(structure_rank(&DMatrix::zeros(6, 8), &[0, 1]), 0);
    }
    use proptest::prelude::*;

    fn pulley(point: [f64; 3], radius: f64, axis: [f64; 3]) -> Pulley {
        Pulley {
            point: Vector3::from(point),
            radius,
            axis: Unit::new_normalize(Vector3::from(axis)),
        }
    }

    #[test]
    fn zero_radius_is_point_model_exactly() {
        let p = pulley([-0.455, 0.540, 0.884], 0.0, [0.0, 0.0, 1.0]);
        let a = Vector3::new(0.1, -0.2, 0.3);
        let g = cable_geometry(&p, &a).unwrap();
        let d = p.point - a;
        assert_eq!(g.length, d.norm());
        assert_eq!(g.free_length, d.norm());
        assert_eq!(g.unit, d / d.norm());
        assert_eq!(g.tangent_point, p.point);
    }

    #[test]
    fn small_radius_tends_to_point_model() {
        let a = Vector3::new(0.1, -0.2, 0.3);
        let g0 = cable_geometry(&pulley([-0.4, 0.5, 0.9], 0.0, [0.0, 0.0, 1.0]), &a).unwrap();
        let g = cable_geometry(&pulley([-0.4, 0.5, 0.9], 1e-7, [0.0, 0.0, 1.0]), &a).unwrap();
        assert!((g.length - g0.length).abs() < 1e-6);
        assert!((g.unit - g0.unit).norm() < 1e-6);
    }

    #[test]
    fn planar_case_by_hand() {
        // Pulley at the origin, axis +z, radius 1, anchor straight above the centre
        // M = (1, 0, 0): phi = 90 deg, D = 2, beta = acos(1/2) = 60 deg, so the cable
        // leaves at 150 deg about M after wrapping from 180 deg: 30 deg, L_c = sqrt(3).
        let p = pulley([0.0, 0.0, 0.0], 1.0, [0.0, 0.0, 1.0]);
        let g = cable_geometry(&p, &Vector3::new(1.0, 0.0, 2.0)).unwrap();
        let pi = std::f64::consts::PI;
        assert!((g.free_length - 3f64.sqrt()).abs() < 1e-12);
        assert!((g.wrap_angle - pi / 6.0).abs() < 1e-12);
        assert!((g.length - (3f64.sqrt() + pi / 6.0)).abs() < 1e-12);
        let c = Vector3::new(
            1.0 + (150f64).to_radians().cos(),
            0.0,
            (150f64).to_radians().sin(),
        );
        assert!((g.tangent_point - c).norm() < 1e-12);
    }

    #[test]
    fn invalid_poses_are_reported() {
        let p = pulley([0.0, 0.0, 0.0], 0.1, [0.0, 0.0, 1.0]);
        assert_eq!(
            cable_geometry(&p, &Vector3::new(0.0, 0.0, 1.0)),
            Err(InvalidPose::SwivelUndefined)
        );
        assert_eq!(
            cable_geometry(&p, &Vector3::new(0.15, 0.0, 0.01)),
            Err(InvalidPose::AnchorInsidePulley)
        );
        let p0 = pulley([0.0, 0.0, 0.0], 0.0, [0.0, 0.0, 1.0]);
        assert_eq!(
            cable_geometry(&p0, &Vector3::zeros()),
            Err(InvalidPose::ZeroFreeLength)
        );
    }

    /// The paper's Eq. 4 form of the wrap angle, valid only where `d_xy >= r`.
    fn paper_wrap_angle(p: &Pulley, a: &Vector3<f64>) -> f64 {
        let d = a - p.point;
        let d_z = d.dot(&p.axis);
        let d_xy = (d - d_z * p.axis.as_ref()).norm();
        let big_d = ((d_xy - p.radius).powi(2) + d_z * d_z).sqrt();
        let l_c = (big_d * big_d - p.radius * p.radius).sqrt();
        (l_c / big_d).acos() + (d_z / big_d).acos()
    }

    fn arb_vec(scale: f64) -> impl Strategy<Value = Vector3<f64>> {
        (-scale..scale, -scale..scale, -scale..scale).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    fn arb_axis() -> impl Strategy<Value = Unit<Vector3<f64>>> {
        arb_vec(1.0)
            .prop_filter("non-zero axis", |v| v.norm() > 0.1)
            .prop_map(Unit::new_normalize)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// The structure matrix without lengths is the structure matrix, bit for bit,
        /// and rejects the same poses for the same cable and reason; random pulleys
        /// (radius 0 included), anchors and orientations, invalid poses included.
        #[test]
        fn structure_matrix_only_is_structure_matrix(
            cables in proptest::collection::vec(
                (arb_vec(1.0), arb_axis(), prop_oneof![Just(0.0), 0.0..0.2f64], arb_vec(0.3)),
                6..10,
            ),
            g in arb_vec(1.0),
            rot in arb_vec(3.0),
            near in proptest::option::of(0usize..10),
        ) {
            let mut routes: Vec<CableRoute> = cables
                .iter()
                .enumerate()
                .map(|(i, (o, axis, r, e))| CableRoute {
                    name: format!("C{i}"),
                    pulley: Pulley { point: *o, radius: *r, axis: *axis },
                    anchor: *e,
                })
                .collect();
            let pose = Pose { position: g, rotation: Rotation3::new(rot) };
            // Now and then put an anchor on its pulley's axis or inside it.
            if let Some(k) = near.filter(|k| *k < routes.len()) {
                let route = &mut routes[k];
                route.pulley.point = pose.position + pose.rotation * route.anchor
                    + 0.5 * route.pulley.radius * route.pulley.axis.as_ref();
            }
            let n = routes.len();
            let (mut full, mut only) = (DMatrix::zeros(6, n), DMatrix::zeros(6, n));
            let mut geometry = Vec::new();
            let a = structure_matrix(&routes, &pose, &mut full, &mut geometry);
            let b = structure_matrix_only(&routes, &pose, &mut only);
            prop_assert_eq!(a, b);
            if a.is_ok() {
                prop_assert_eq!(full, only);
            }
        }

        /// dL/dA = -u (docs/model.md 2) by central finite differences, random pulleys.
        #[test]
        fn length_gradient_is_minus_unit(
            o in arb_vec(1.0), axis in arb_axis(), r in 0.0..0.1f64, a in arb_vec(1.0)
        ) {
            let p = Pulley { point: o, radius: r, axis };
            let g = cable_geometry(&p, &a);
            prop_assume!(g.is_ok());
            let g = g.unwrap();
            // Stay away from the invalid region so the finite difference is meaningful.
            prop_assume!(g.free_length > 0.05);
            let d = a - o;
            let d_xy = (d - d.dot(&axis) * axis.as_ref()).norm();
            prop_assume!(d_xy > 0.05);
            let h = 1e-6;
            for j in 0..3 {
                let mut e = Vector3::zeros();
                e[j] = h;
                let lp = cable_geometry(&p, &(a + e)).unwrap().length;
                let lm = cable_geometry(&p, &(a - e)).unwrap().length;
                let fd = (lp - lm) / (2.0 * h);
                prop_assert!((fd + g.unit[j]).abs() < 1e-7, "j={} fd={} u={}", j, fd, g.unit[j]);
            }
        }

        /// The atan2 wrap angle equals the paper's acos form wherever `d_xy >= r`.
        #[test]
        fn wrap_angle_matches_paper_where_valid(
            o in arb_vec(1.0), axis in arb_axis(), r in 0.001..0.1f64, a in arb_vec(1.0)
        ) {
            let p = Pulley { point: o, radius: r, axis };
            let d = a - o;
            let d_xy = (d - d.dot(&axis) * axis.as_ref()).norm();
            prop_assume!(d_xy >= r);
            let g = cable_geometry(&p, &a);
            prop_assume!(g.is_ok());
            let g = g.unwrap();
            prop_assume!(g.free_length > 1e-3);
            prop_assert!((g.wrap_angle - paper_wrap_angle(&p, &a)).abs() < 1e-9);
        }

        /// The tangent point lies on the pulley circle, the free cable is tangent to it,
        /// and L_c = |C - A|.
        #[test]
        fn tangent_point_is_tangent(
            o in arb_vec(1.0), axis in arb_axis(), r in 0.001..0.1f64, a in arb_vec(1.0)
        ) {
            let p = Pulley { point: o, radius: r, axis };
            let g = cable_geometry(&p, &a);
            prop_assume!(g.is_ok());
            let g = g.unwrap();
            let radial = g.tangent_point - g.pulley_centre;
            prop_assert!((radial.norm() - r).abs() < 1e-12);
            prop_assert!(radial.dot(&g.unit).abs() < 1e-9);
            prop_assert!(((g.tangent_point - a).norm() - g.free_length).abs() < 1e-12);
            prop_assert!(g.wrap_angle >= -1e-12 && g.wrap_angle <= 2.0 * std::f64::consts::PI);
        }
    }
}
