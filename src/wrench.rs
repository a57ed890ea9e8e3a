//! Load cases and the wrench the cables must supply (docs/model.md section 4): Newton-Euler
//! for the platform with its centre of mass offset, angular velocity and external wrench.

use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};

/// Inertial properties of the platform (platform frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Platform {
    /// Mass `m` (kg, > 0).
    pub mass: f64,
    /// Inertia `I` about the centre of mass, platform frame (kg m^2).
    pub inertia: Matrix3<f64>,
    /// Offset `c` of the centre of mass from the platform centre `G`, platform frame (m).
    pub com: Vector3<f64>,
}

/// One required motion and load: `(a, alpha, omega, w_ext)`, world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadCase {
    /// Name in output, for example `accel_x_10` or `box[+x-y+z]`.
    pub name: String,
    /// Linear acceleration `a` of `G` (m/s^2).
    pub acceleration: Vector3<f64>,
    /// Angular acceleration `alpha` (rad/s^2).
    pub angular_acceleration: Vector3<f64>,
    /// Angular velocity `omega` (rad/s).
    pub angular_velocity: Vector3<f64>,
    /// External wrench on the platform: force (N), then moment about `G` (N m).
    pub external_wrench: Vector6<f64>,
}

impl LoadCase {
    /// A case with only a linear acceleration.
    pub fn acceleration(name: impl Into<String>, a: Vector3<f64>) -> Self {
        LoadCase {
            name: name.into(),
            acceleration: a,
            angular_acceleration: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            external_wrench: Vector6::zeros(),
        }
    }
}

/// The 8 (or fewer, where a half-width is 0) vertices `a + (±bx, ±by, ±bz)` of an
/// acceleration box, each a load case named `base[+x-y+z]` after its signs. Since the
/// wrenches the cables can produce at a pose form a convex set, the box is feasible iff
/// every vertex is (docs/model.md 4).
pub fn box_vertices(base: &LoadCase, half_widths: &Vector3<f64>) -> Vec<LoadCase> {
    let axes = ["x", "y", "z"];
    vertices(base, half_widths.as_slice(), &axes, |c, j, d| {
        c.acceleration[j] += d
    })
}

/// The 64 (or fewer, where a half-width is 0) vertices of a wrench box around `base`:
/// its required wrench plus `(±fx, ±fy, ±fz, ±mx, ±my, ±mz)`, each a load case named
/// `base[+fx-fy...]` after its signs. Like an acceleration box, the box is feasible iff
/// every vertex is (the available wrenches form a convex set).
pub fn wrench_box_vertices(base: &LoadCase, half_widths: &Vector6<f64>) -> Vec<LoadCase> {
    let axes = ["fx", "fy", "fz", "mx", "my", "mz"];
    // NB: w_req = ... - w_ext, so a wrench required on top is one taken off the
    // external wrench.
    vertices(base, half_widths.as_slice(), &axes, |c, j, d| {
        c.external_wrench[j] -= d
    })
}

/// The vertices of a box of `half_widths` along `axes` around `base`, `shift(case, j,
/// ±h_j)` moving a case along axis `j`; axes of half-width 0 are skipped. Vertices come
/// in sign order, `-` before `+`, the first axis slowest, named `base[+x-y...]`.
fn vertices(
    base: &LoadCase,
    half_widths: &[f64],
    axes: &[&str],
    shift: impl Fn(&mut LoadCase, usize, f64),
) -> Vec<LoadCase> {
    let mut cases = vec![(base.clone(), String::new())];
    for (j, axis) in axes.iter().enumerate() {
        if half_widths[j] == 0.0 {
            continue;
        }
        let mut next = Vec::with_capacity(cases.len() * 2);
        for (case, tag) in &cases {
            for sign in [-1.0, 1.0] {
                let mut c = case.clone();
                shift(&mut c, j, sign * half_widths[j]);
                let s = if sign < 0.0 { '-' } else { '+' };
                next.push((c, format!("{tag}{s}{axis}")));
            }
        }
        cases = next;
    }
    cases
        .into_iter()
        .map(|(mut c, tag)| {
            if !tag.is_empty() {
                c.name = format!("{}[{tag}]", base.name);
            }
            c
        })
        .collect()
}

/// The vertices of a polytopic wrench set around `base`: its required wrench plus each
/// of `offsets` (force N, moment N m), named `base[v1]`, `base[v2]`, ... The set (their
/// convex hull) is feasible iff every vertex is.
pub fn wrench_polytope_vertices(base: &LoadCase, offsets: &[Vector6<f64>]) -> Vec<LoadCase> {
    offsets
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let mut c = base.clone();
            c.external_wrench -= d;
            c.name = format!("{}[v{}]", base.name, k + 1);
            c
        })
        .collect()
}

/// The wrench `w_req` the cables must supply, `W t = w_req` (docs/model.md 4):
///
/// `[ m (a_c - g) ; I_w alpha + omega x I_w omega + c_w x m (a_c - g) ] - w_ext`
///
/// with `c_w = R c`, `I_w = R I R^T`, `a_c = a + alpha x c_w + omega x (omega x c_w)`;
/// moments about the platform centre `G`.
pub fn required_wrench(
    platform: &Platform,
    rotation: &Rotation3<f64>,
    gravity: &Vector3<f64>,
    case: &LoadCase,
) -> Vector6<f64> {
    let r = rotation.matrix();
    let c_w = r * platform.com;
    let i_w = r * platform.inertia * r.transpose();
    let (alpha, omega) = (case.angular_acceleration, case.angular_velocity);
    let a_c = case.acceleration + alpha.cross(&c_w) + omega.cross(&omega.cross(&c_w));
    let force = platform.mass * (a_c - gravity);
    let moment = i_w * alpha + omega.cross(&(i_w * omega)) + c_w.cross(&force);
    let mut w = Vector6::zeros();
    w.fixed_rows_mut::<3>(0).copy_from(&force);
    w.fixed_rows_mut::<3>(3).copy_from(&moment);
    w - case.external_wrench
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Platform {
        Platform {
            mass: 1.0,
            inertia: Matrix3::from_diagonal_element(0.26f64.powi(2) / 6.0),
            com: Vector3::zeros(),
        }
    }

    #[test]
    fn static_weight_is_carried_upwards() {
        let g = Vector3::new(0.0, 0.0, -9.81);
        let w = required_wrench(
            &cube(),
            &Rotation3::identity(),
            &g,
            &LoadCase::acceleration("s", Vector3::zeros()),
        );
        assert_eq!(w, Vector6::new(0.0, 0.0, 9.81, 0.0, 0.0, 0.0));
    }

    #[test]
    fn acceleration_adds_inertial_force() {
        let g = Vector3::new(0.0, 0.0, -9.81);
        let w = required_wrench(
            &cube(),
            &Rotation3::identity(),
            &g,
            &LoadCase::acceleration("x", Vector3::new(100.0, 0.0, 0.0)),
        );
        assert_eq!(w, Vector6::new(100.0, 0.0, 9.81, 0.0, 0.0, 0.0));
    }

    #[test]
    fn com_offset_gives_gravity_moment() {
        // Centre of mass 0.1 m along +x: the weight pulls down there, so the cables must
        // supply a moment c x m(-g) = (0.1,0,0) x (0,0,9.81) = (0, -0.981, 0).
        let mut p = cube();
        p.com = Vector3::new(0.1, 0.0, 0.0);
        let g = Vector3::new(0.0, 0.0, -9.81);
        let w = required_wrench(
            &p,
            &Rotation3::identity(),
            &g,
            &LoadCase::acceleration("s", Vector3::zeros()),
        );
        assert!((w - Vector6::new(0.0, 0.0, 9.81, 0.0, -0.981, 0.0)).norm() < 1e-12);
        // Rotated by 90 deg about z the offset points along +y: moment (0.981, 0, 0).
        let r = Rotation3::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let w = required_wrench(&p, &r, &g, &LoadCase::acceleration("s", Vector3::zeros()));
        assert!((w - Vector6::new(0.0, 0.0, 9.81, 0.981, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn gyroscopic_term_and_external_wrench() {
        let p = Platform {
            mass: 2.0,
            inertia: Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)),
            com: Vector3::zeros(),
        };
        let mut case = LoadCase::acceleration("w", Vector3::zeros());
        case.angular_velocity = Vector3::new(1.0, 1.0, 0.0);
        case.external_wrench = Vector6::new(1.0, 2.0, 3.0, 0.5, 0.0, 0.0);
        let w = required_wrench(&p, &Rotation3::identity(), &Vector3::zeros(), &case);
        // omega x I omega = (1,1,0) x (1,2,0) = (0, 0, 1).
        assert!((w - Vector6::new(-1.0, -2.0, -3.0, -0.5, 0.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn box_has_named_vertices() {
        let base = LoadCase::acceleration("b", Vector3::new(10.0, 0.0, 0.0));
        let v = box_vertices(&base, &Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(v.len(), 8);
        assert_eq!(v[0].name, "b[-x-y-z]");
        assert_eq!(v[0].acceleration, Vector3::new(9.0, -2.0, -3.0));
        assert_eq!(v[7].name, "b[+x+y+z]");
        assert_eq!(v[7].acceleration, Vector3::new(11.0, 2.0, 3.0));
        let flat = box_vertices(&base, &Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(flat.len(), 2);
        assert_eq!(flat[1].name, "b[+x]");
    }

    #[test]
    fn wrench_box_adds_to_the_required_wrench() {
        let p = cube();
        let g = Vector3::new(0.0, 0.0, -9.81);
        let base = LoadCase::acceleration("b", Vector3::zeros());
        let h = Vector6::new(1.0, 2.0, 3.0, 0.1, 0.2, 0.3);
        let v = wrench_box_vertices(&base, &h);
        assert_eq!(v.len(), 64);
        assert_eq!(v[0].name, "b[-fx-fy-fz-mx-my-mz]");
        assert_eq!(v[63].name, "b[+fx+fy+fz+mx+my+mz]");
        let r = Rotation3::identity();
        let w0 = required_wrench(&p, &r, &g, &base);
        assert_eq!(required_wrench(&p, &r, &g, &v[63]), w0 + h);
        assert_eq!(required_wrench(&p, &r, &g, &v[0]), w0 - h);
        let flat = wrench_box_vertices(&base, &Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
        assert_eq!(flat.len(), 2);
        assert_eq!(flat[1].name, "b[+fz]");
        let d = Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
        let poly = wrench_polytope_vertices(&base, &[d, -d]);
        assert_eq!(poly[1].name, "b[v2]");
        assert_eq!(required_wrench(&p, &r, &g, &poly[0]), w0 + d);
    }
}
