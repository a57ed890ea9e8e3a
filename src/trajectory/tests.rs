use super::*;

/// `R(t) = Rz(yaw) Ry(pitch) Rx(roll)` of angles that are polynomials of `t`.
fn angles(t: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let q = [
        0.3 + 0.7 * t - 0.2 * t * t,
        -0.4 + 0.5 * t * t,
        1.1 - 0.9 * t + 0.3 * t * t * t,
    ];
    let qd = [0.7 - 0.4 * t, t, -0.9 + 0.9 * t * t];
    let qdd = [-0.4, 1.0, 1.8 * t];
    (q, qd, qdd)
}

fn rotation(q: &[f64; 3]) -> Matrix3<f64> {
    *Rotation3::from_euler_angles(q[0], q[1], q[2]).matrix()
}

/// The angular velocity of `R' R^T = [omega]x` by central differences of the rotation.
fn omega_by_differences(t: f64, h: f64) -> Vector3<f64> {
    let d = (rotation(&angles(t + h).0) - rotation(&angles(t - h).0)) / (2.0 * h);
    let s = d * rotation(&angles(t).0).transpose();
    Vector3::new(
        s[(2, 1)] - s[(1, 2)],
        s[(0, 2)] - s[(2, 0)],
        s[(1, 0)] - s[(0, 1)],
    ) / 2.0
}

#[test]
fn angular_motion_is_the_derivative_of_the_rotation() {
    for t in [0.0, 0.4, 1.3] {
        let (q, qd, qdd) = angles(t);
        let (omega, alpha) = angular_motion(&q, &qd, &qdd);
        let h = 1e-5;
        let fd = omega_by_differences(t, h);
        assert!((omega - fd).amax() < 1e-8, "t = {t}: {omega} vs {fd}");
        // The angular acceleration: the derivative of omega (both by differences).
        let h2 = 1e-3;
        let wp = angular_motion(&angles(t + h2).0, &angles(t + h2).1, &angles(t + h2).2).0;
        let wm = angular_motion(&angles(t - h2).0, &angles(t - h2).1, &angles(t - h2).2).0;
        let fd = (wp - wm) / (2.0 * h2);
        assert!((alpha - fd).amax() < 1e-5, "t = {t}: {alpha} vs {fd}");
    }
}

fn raw(times: &[f64], positions: &[[f64; 3]]) -> RawPath {
    RawPath {
        file: "test.csv".into(),
        lines: (2..2 + times.len() as u64).collect(),
        time: times.to_vec(),
        groups: [Some(positions.to_vec()), None, None, None, None, None],
    }
}

/// The largest errors of the spline's velocity and acceleration on a helix (radius
/// 0.2 m, half a turn per second) sampled every `h` over 2 s.
fn helix_errors(h: f64) -> (f64, f64) {
    let (r, w) = (0.2, std::f64::consts::PI);
    let n = (2.0 / h).round() as usize + 1;
    let times: Vec<f64> = (0..n).map(|k| k as f64 * h).collect();
    let p: Vec<[f64; 3]> = times
        .iter()
        .map(|&t| [r * (w * t).cos(), r * (w * t).sin(), 0.3 + 0.1 * t])
        .collect();
    let samples = complete(&raw(&times, &p), [0.0; 3]).unwrap();
    let (mut ev, mut ea) = (0.0f64, 0.0f64);
    for s in &samples {
        let t = s.time;
        let v = Vector3::new(-r * w * (w * t).sin(), r * w * (w * t).cos(), 0.1);
        let a = Vector3::new(-r * w * w * (w * t).cos(), -r * w * w * (w * t).sin(), 0.0);
        ev = ev.max((s.velocity - v).amax());
        ea = ea.max((s.acceleration - a).amax());
        assert_eq!(s.angular_velocity, Vector3::zeros());
    }
    (ev, ea)
}

/// The spline's derivatives of a helix against the analytic ones: the errors the
/// module doc states (O(h^3) and O(h^2), largest at the ends) and their size at
/// 50 samples a second.
#[test]
fn spline_derivatives_of_a_helix_are_within_their_stated_error() {
    let (v1, a1) = helix_errors(0.02);
    let (v2, a2) = helix_errors(0.01);
    // NB: the speed is 0.63 m/s and the acceleration 2 m/s^2: at h = 0.02 s the
    // errors are 2.8e-5 m/s and 5.5e-3 m/s^2, falling 8 and 4 times per halving.
    assert!(v1 < 3e-5 && a1 < 6e-3, "h = 0.02: {v1:e} m/s, {a1:e} m/s^2");
    assert!(v1 / v2 > 7.0, "velocity order: {v1:e} / {v2:e}");
    assert!(a1 / a2 > 3.5, "acceleration order: {a1:e} / {a2:e}");
}

#[test]
fn given_derivatives_are_used_as_given() {
    let times = [0.0, 1.0, 2.0, 3.0];
    let p = [[0.0; 3], [1.0, 0.0, 0.0], [4.0, 0.0, 0.0], [9.0, 0.0, 0.0]];
    let mut path = raw(&times, &p);
    path.groups[2] = Some(vec![[7.0, 8.0, 9.0]; 4]);
    let s = complete(&path, [0.1, 0.2, 0.3]).unwrap();
    assert_eq!(s[1].velocity, Vector3::new(7.0, 8.0, 9.0));
    // x = t^2: the spline's acceleration is exact where none is given.
    assert!((s[2].acceleration - Vector3::new(2.0, 0.0, 0.0)).amax() < 1e-12);
    assert_eq!(s[3].rpy, [0.1, 0.2, 0.3]);
}

#[test]
fn interpolation_meets_both_samples() {
    let times = [0.0, 0.5, 1.2, 2.0];
    let p = [[0.0; 3], [0.1, 0.2, 0.0], [0.3, 0.1, 0.2], [0.0, 0.0, 0.4]];
    let s = complete(&raw(&times, &p), [0.0, 0.1, -0.2]).unwrap();
    let a = interpolate(&s[1], &s[2], 0.0);
    let b = interpolate(&s[1], &s[2], 1.0);
    assert!((a.position - s[1].position).amax() < 1e-15);
    assert!((b.position - s[2].position).amax() < 1e-14);
    assert!((b.velocity - s[2].velocity).amax() < 1e-12);
    assert!((b.time - 1.2).abs() < 1e-15);
}

#[test]
fn gimbal_lock_with_a_given_angular_velocity_is_an_error_naming_the_line() {
    let times = [0.0, 1.0];
    let mut path = raw(&times, &[[0.0; 3]; 2]);
    path.groups[1] = Some(vec![[0.0, std::f64::consts::FRAC_PI_2, 0.0]; 2]);
    path.groups[4] = Some(vec![[0.0, 0.0, 1.0]; 2]);
    let e = complete(&path, [0.0; 3]).unwrap_err().to_string();
    assert!(e.contains("test.csv:2") && e.contains("pitch"), "{e}");
}
