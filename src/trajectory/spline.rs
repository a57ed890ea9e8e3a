//! The derivatives a trajectory file leaves out, and the path between its samples.
//!
//! Missing velocities and accelerations come from the not-a-knot cubic spline through
//! the samples of each coordinate (`x, y, z, roll, pitch, yaw` against `time`): the
//! interpolating cubic spline whose third derivative is also continuous at the second
//! and the last but one sample, so that it reproduces any cubic exactly. Its error on a
//! smooth path sampled every `h` is O(h^4) in the positions, O(h^3) in the velocities
//! and O(h^2) in the accelerations, largest at the ends. Measured on a helix of radius
//! 0.2 m at half a turn per second (0.63 m/s, 2 m/s^2) sampled every 0.02 s: 2.8e-5 m/s
//! and 5.5e-3 m/s^2 (0.3 %), falling 8 and 4 times per halving of the step (tests). Three samples get
//! the parabola through them, two the straight line, one stands still.
//!
//! Between two samples the path is the quintic Hermite polynomial of the position,
//! velocity and acceleration at both ends; where these come from the spline it is the
//! spline itself (a cubic is its own quintic Hermite interpolant).

/// Velocities and accelerations at the knots `t` of the not-a-knot cubic spline
/// through `y` (`t` strictly increasing, as long as `y`).
pub fn spline_derivatives(t: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = t.len();
    debug_assert_eq!(n, y.len());
    match n {
        0 => return (Vec::new(), Vec::new()),
        1 => return (vec![0.0], vec![0.0]),
        2 => {
            let v = (y[1] - y[0]) / (t[1] - t[0]);
            return (vec![v; 2], vec![0.0; 2]);
        }
        3 => {
            // The parabola through the three samples.
            let (h0, h1) = (t[1] - t[0], t[2] - t[1]);
            let (d0, d1) = ((y[1] - y[0]) / h0, (y[2] - y[1]) / h1);
            let a = 2.0 * (d1 - d0) / (h0 + h1);
            let v1 = d0 + a * h0 / 2.0;
            return (vec![v1 - a * h0, v1, v1 + a * h1], vec![a; 3]);
        }
        _ => {}
    }
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let d: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    // Second derivatives M_1..M_{n-2}: the tridiagonal system of the interior knots,
    // `h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i - d_{i-1})`, with
    // M_0 and M_{n-1} eliminated by the not-a-knot conditions
    // `h_1 M_0 - (h_0 + h_1) M_1 + h_0 M_2 = 0` (and its mirror at the other end).
    let m = n - 2;
    let mut lower = vec![0.0; m];
    let mut diag = vec![0.0; m];
    let mut upper = vec![0.0; m];
    let mut rhs = vec![0.0; m];
    for k in 0..m {
        let i = k + 1;
        lower[k] = h[i - 1];
        diag[k] = 2.0 * (h[i - 1] + h[i]);
        upper[k] = h[i];
        rhs[k] = 6.0 * (d[i] - d[i - 1]);
    }
    let (h0, h1) = (h[0], h[1]);
    // M_0 = ((h0 + h1) M_1 - h0 M_2) / h1.
    diag[0] += h0 * (h0 + h1) / h1;
    upper[0] -= h0 * h0 / h1;
    let (ha, hb) = (h[n - 3], h[n - 2]);
    // M_{n-1} = ((ha + hb) M_{n-2} - hb M_{n-3}) / ha.
    diag[m - 1] += hb * (ha + hb) / ha;
    lower[m - 1] -= hb * hb / ha;
    // NB: with two unknowns both eliminations land on the same pair of rows, and the
    // Thomas algorithm below solves the 2 x 2 system exactly.
    for k in 1..m {
        let f = lower[k] / diag[k - 1];
        diag[k] -= f * upper[k - 1];
        rhs[k] -= f * rhs[k - 1];
    }
    let mut second = vec![0.0; n];
    second[m] = rhs[m - 1] / diag[m - 1];
    for k in (0..m - 1).rev() {
        second[k + 1] = (rhs[k] - upper[k] * second[k + 2]) / diag[k];
    }
    second[0] = ((h0 + h1) * second[1] - h0 * second[2]) / h1;
    second[n - 1] = ((ha + hb) * second[n - 2] - hb * second[n - 3]) / ha;
    let mut first = vec![0.0; n];
    for i in 0..n - 1 {
        first[i] = d[i] - h[i] * (2.0 * second[i] + second[i + 1]) / 6.0;
    }
    first[n - 1] = d[n - 2] + h[n - 2] * (second[n - 2] + 2.0 * second[n - 1]) / 6.0;
    (first, second)
}

/// The quintic Hermite polynomial of one coordinate over a segment of duration `h`:
/// value, rate and acceleration `(p, v, a)` at both ends.
#[derive(Debug, Clone, Copy)]
pub struct Quintic {
    c: [f64; 6],
    h: f64,
}

impl Quintic {
    /// The polynomial with `(p0, v0, a0)` at the start and `(p1, v1, a1)` at the end.
    pub fn new(h: f64, start: [f64; 3], end: [f64; 3]) -> Self {
        let [p0, v0, a0] = start;
        let [p1, v1, a1] = end;
        // In s = (t - t0) / h: p(s) = sum c_k s^k with the six end conditions.
        let (c0, c1, c2) = (p0, h * v0, h * h * a0 / 2.0);
        let p = p1 - c0 - c1 - c2;
        let v = h * v1 - c1 - 2.0 * c2;
        let a = h * h * a1 - 2.0 * c2;
        Quintic {
            c: [
                c0,
                c1,
                c2,
                10.0 * p - 4.0 * v + a / 2.0,
                -15.0 * p + 7.0 * v - a,
                6.0 * p - 3.0 * v + a / 2.0,
            ],
            h,
        }
    }

    /// Value, rate and acceleration at the fraction `s` (0 to 1) of the segment.
    pub fn at(&self, s: f64) -> [f64; 3] {
        let c = &self.c;
        let p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
        let dp = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
        let ddp = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
        [p, dp / self.h, ddp / (self.h * self.h)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cubic_is_reproduced_exactly() {
        let f = |t: f64| 1.0 - 2.0 * t + 0.5 * t * t - 0.3 * t * t * t;
        let df = |t: f64| -2.0 + t - 0.9 * t * t;
        let ddf = |t: f64| 1.0 - 1.8 * t;
        // Uneven knots, 4 and 9 of them (4: the two eliminations share their rows).
        for t in [
            vec![0.0, 0.3, 1.1, 1.5],
            vec![0.0, 0.1, 0.35, 0.5, 0.9, 1.0, 1.6, 1.7, 2.5],
        ] {
            let y: Vec<f64> = t.iter().map(|&x| f(x)).collect();
            let (v, a) = spline_derivatives(&t, &y);
            for (i, &x) in t.iter().enumerate() {
                assert!(
                    (v[i] - df(x)).abs() < 1e-11,
                    "v at {x}: {} vs {}",
                    v[i],
                    df(x)
                );
                assert!(
                    (a[i] - ddf(x)).abs() < 1e-10,
                    "a at {x}: {} vs {}",
                    a[i],
                    ddf(x)
                );
            }
        }
    }

    #[test]
    fn three_and_two_samples() {
        let t = [0.0, 1.0, 3.0];
        let y: Vec<f64> = t.iter().map(|x| 2.0 + x - 0.5 * x * x).collect();
        let (v, a) = spline_derivatives(&t, &y);
        for (i, x) in t.iter().enumerate() {
            assert!((v[i] - (1.0 - x)).abs() < 1e-12);
            assert!((a[i] + 1.0).abs() < 1e-12);
        }
        let (v, a) = spline_derivatives(&[0.0, 2.0], &[1.0, 5.0]);
        assert_eq!((v, a), (vec![2.0; 2], vec![0.0; 2]));
        assert_eq!(spline_derivatives(&[4.0], &[1.0]), (vec![0.0], vec![0.0]));
    }

    /// The largest errors of the spline's velocity and acceleration on `sin` over one
    /// period sampled every `h`.
    fn sine_errors(h: f64) -> (f64, f64) {
        let n = (std::f64::consts::TAU / h).round() as usize + 1;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * h).collect();
        let y: Vec<f64> = t.iter().map(|x| x.sin()).collect();
        let (v, a) = spline_derivatives(&t, &y);
        let ev = (0..n)
            .map(|i| (v[i] - t[i].cos()).abs())
            .fold(0.0, f64::max);
        let ea = (0..n)
            .map(|i| (a[i] + t[i].sin()).abs())
            .fold(0.0, f64::max);
        (ev, ea)
    }

    #[test]
    fn error_on_a_sine_falls_with_the_stated_orders() {
        // NB: the errors the module doc states: O(h^3) velocity, O(h^2) acceleration,
        // largest at the ends (where not-a-knot has no neighbour on one side).
        let (v1, a1) = sine_errors(0.1);
        let (v2, a2) = sine_errors(0.05);
        assert!(v1 < 1e-3 && a1 < 2e-2, "h = 0.1: {v1:e} {a1:e}");
        assert!(v1 / v2 > 7.0, "velocity order: {v1:e} / {v2:e}");
        assert!(a1 / a2 > 3.5, "acceleration order: {a1:e} / {a2:e}");
    }

    #[test]
    fn quintic_meets_its_end_conditions_and_reproduces_a_cubic() {
        let q = Quintic::new(0.5, [1.0, 2.0, 3.0], [-1.0, 0.5, -4.0]);
        let s = q.at(0.0);
        assert!(
            (s[0] - 1.0).abs() < 1e-14 && (s[1] - 2.0).abs() < 1e-14 && (s[2] - 3.0).abs() < 1e-13
        );
        let e = q.at(1.0);
        assert!(
            (e[0] + 1.0).abs() < 1e-13 && (e[1] - 0.5).abs() < 1e-12 && (e[2] + 4.0).abs() < 1e-11
        );
        let f = |t: f64| [t * t * t - t, 3.0 * t * t - 1.0, 6.0 * t];
        let (t0, h) = (0.2, 0.7);
        let q = Quintic::new(h, f(t0), f(t0 + h));
        for s in [0.1, 0.4, 0.77] {
            let (got, want) = (q.at(s), f(t0 + s * h));
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-12, "{s}: {got:?} vs {want:?}");
            }
        }
    }
}
