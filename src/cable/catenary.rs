//! The elastic catenary (docs/model.md 10, Irvine): a cable of weight `w` per unstretched
//! length and axial rigidity `E A_c` hanging from the platform anchor `A` (end 1) to
//! the point `C` where it leaves the pulley (end 2), `h >= 0` apart horizontally and
//! `v` apart vertically (`C` above `A` for `v > 0`).
//!
//! With `H` and `V` the horizontal and vertical components of the cable's pull on the
//! platform at `A`, `s` the unstretched arc length from `A` and `k = 1 - T_0 / (E A_c)`
//! (strain measured from the reference tension `T_0`, as in the linear law of docs/model.md 6):
//!
//! ```text
//! x(s) = H s / EA + k (H / w) [asinh((V + w s) / H) - asinh(V / H)]
//! z(s) = (V s + w s^2 / 2) / EA + k (H / w) [sqrt(1 + ((V + w s) / H)^2) - sqrt(1 + (V / H)^2)]
//! ```
//!
//! [`ElasticCatenary::solve`] finds, for a given tension `T = sqrt(H^2 + V^2)` at the
//! anchor, the direction of the pull and the unstretched length `L0` with
//! `x(L0) = h`, `z(L0) = v` (Newton on the angle and `L0`, from the straight cable).
//! `k = 1` and `w -> 0` give the straight linear cable `L0 = L / (1 + T / EA)`.

use thiserror::Error;

/// Why a catenary could not be solved.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CatenaryError {
    /// A parameter or an input is out of range.
    #[error("{name} = {value} is invalid: {requirement}")]
    InvalidInput {
        /// What the value is.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// Newton's method did not meet the end conditions.
    #[error("the catenary end conditions were not met within {iterations} iterations")]
    NotConverged {
        /// Iterations made.
        iterations: usize,
    },
    /// No catenary between the two ends pulls the anchor with so little tension: every
    /// cable of this weight hanging between them needs at least `minimum`.
    #[error("no catenary at {tension} N at the anchor: hanging between its ends the cable needs at least {minimum} N there")]
    Slack {
        /// The anchor tension asked for (N).
        tension: f64,
        /// The smallest anchor tension of any catenary between the ends (N), as found.
        minimum: f64,
    },
}

/// A cable's catenary at one tension: the end forces, its unstretched length and sag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CatenaryState {
    /// Horizontal component `H` of the pull on the platform (N), towards `C` in plan.
    pub horizontal_force: f64,
    /// Vertical component `V` of the pull on the platform (N), upwards.
    pub vertical_force: f64,
    /// Unstretched length `L0` of the free cable (m).
    pub unstretched_length: f64,
    /// Tension at the anchor, `sqrt(H^2 + V^2)` (N).
    pub anchor_tension: f64,
    /// Tension where the cable leaves the pulley, `sqrt(H^2 + (V + w L0)^2)` (N).
    pub pulley_tension: f64,
    /// Largest vertical distance of the cable below its chord (m).
    pub sag: f64,
    /// How fast the pull turns with the anchor tension at fixed ends: `d alpha / d T`
    /// (rad/N), `alpha = atan2(V, H)` the pull's angle above the horizontal.
    pub angle_rate: f64,
}

/// The elastic catenary of one cable: its weight per unstretched length, axial rigidity
/// and reference tension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticCatenary {
    weight: f64,
    axial_rigidity: f64,
    reference_tension: f64,
}

/// Newton iterations of [`ElasticCatenary::solve`] before it gives up.
pub const MAX_ITERATIONS: usize = 60;

fn invalid(name: &'static str, value: f64, requirement: &'static str) -> CatenaryError {
    CatenaryError::InvalidInput {
        name,
        value,
        requirement,
    }
}

/// `asinh(q + delta) - asinh(q)` for `delta >= 0`, without the cancellation of the
/// difference when `delta` is small (`delta` is given, not formed as a difference):
/// `ln((p + sqrt(1 + p^2)) / (q + sqrt(1 + q^2)))` written as a `ln_1p` of a ratio
/// whose numerator is a multiple of `delta`.
fn asinh_difference(q: f64, delta: f64) -> f64 {
    let p = q + delta;
    if q < 0.0 && p > 0.0 {
        return p.asinh() - q.asinh(); // opposite signs: no cancellation
    }
    // NB: asinh is odd: for p, q <= 0 use asinh(-q) - asinh(-p), whose lower end is >= 0.
    let (hi, lo) = if q >= 0.0 { (p, q) } else { (-q, -p) };
    let (s_hi, s_lo) = ((1.0 + hi * hi).sqrt(), (1.0 + lo * lo).sqrt());
    let root_difference = delta * (hi + lo) / (s_hi + s_lo);
    ((delta + root_difference) / (lo + s_lo)).ln_1p()
}

impl ElasticCatenary {
    /// A catenary of weight `w > 0` (N/m), axial rigidity `E A_c > 0` (N) and reference
    /// tension `T_0` (N, `|T_0| < E A_c`).
    pub fn new(
        weight_per_length: f64,
        axial_rigidity: f64,
        reference_tension: f64,
    ) -> Result<Self, CatenaryError> {
        if !(weight_per_length.is_finite() && weight_per_length > 0.0) {
            return Err(invalid(
                "weight_per_length",
                weight_per_length,
                "must be finite and positive",
            ));
        }
        if !(axial_rigidity.is_finite() && axial_rigidity > 0.0) {
            return Err(invalid(
                "axial rigidity",
                axial_rigidity,
                "must be finite and positive",
            ));
        }
        if !(reference_tension.is_finite() && reference_tension.abs() < axial_rigidity) {
            return Err(invalid(
                "reference_tension",
                reference_tension,
                "must be finite and smaller in magnitude than E A_c",
            ));
        }
        Ok(Self {
            weight: weight_per_length,
            axial_rigidity,
            reference_tension,
        })
    }

    /// Weight per unstretched length `w` (N/m).
    pub fn weight_per_length(&self) -> f64 {
        self.weight
    }

    /// The same cable with the weight per length `weight` (finite, positive).
    pub fn with_weight(&self, weight: f64) -> Result<Self, CatenaryError> {
        Self::new(weight, self.axial_rigidity, self.reference_tension)
    }

    fn k(&self) -> f64 {
        1.0 - self.reference_tension / self.axial_rigidity
    }

    /// The point `(x(s), z(s))` at unstretched arc length `s` from the anchor of the
    /// catenary with end forces `H > 0`, `V` at the anchor (Irvine's closed form).
    pub fn point(&self, horizontal_force: f64, vertical_force: f64, s: f64) -> (f64, f64) {
        let (h, v, w, ea, k) = (
            horizontal_force,
            vertical_force,
            self.weight,
            self.axial_rigidity,
            self.k(),
        );
        let ta = h.hypot(v);
        let tb = h.hypot(v + w * s);
        let d = asinh_difference(v / h, w * s / h);
        let x = h * s / ea + k * (h / w) * d;
        // NB: (H / w)(sqrt(1 + p^2) - sqrt(1 + q^2)) = (T_B - T_A) / w, written without
        // the difference: T_B^2 - T_A^2 = w s (2 V + w s).
        let z = (v * s + 0.5 * w * s * s) / ea + k * s * (2.0 * v + w * s) / (ta + tb);
        (x, z)
    }

    /// The end conditions' residual `(x(L0) - h, z(L0) - v)` and its Jacobian with
    /// respect to `(H, V, L0)`, as rows `[d/dH, d/dV, d/dL0]`.
    fn residual(
        &self,
        hf: f64,
        vf: f64,
        l0: f64,
        span: f64,
        rise: f64,
    ) -> ([f64; 2], [[f64; 3]; 2]) {
        let (w, ea, k) = (self.weight, self.axial_rigidity, self.k());
        let (x, z) = self.point(hf, vf, l0);
        let vb = vf + w * l0;
        let ta = hf.hypot(vf);
        let tb = hf.hypot(vb);
        let q = l0 * (2.0 * vf + w * l0) / (ta + tb); // (T_B - T_A) / w
                                                      // (V_B / T_B - V / T_A) / w, without the difference.
        let dsin = l0 * (ta - vf * (2.0 * vf + w * l0) / (ta + tb)) / (ta * tb);
        let d_over_w = asinh_difference(vf / hf, w * l0 / hf) / w;
        let cross = -k * hf * q / (ta * tb);
        let jac = [
            [
                l0 / ea + k * (d_over_w - dsin),
                cross,
                hf / ea + k * hf / tb,
            ],
            [cross, l0 / ea + k * dsin, vb / ea + k * vb / tb],
        ];
        ([x - span, z - rise], jac)
    }

    /// The catenary from the anchor to a point `span >= 0` away horizontally and `rise`
    /// above it, pulling the platform with tension `anchor_tension > 0`. Starts from the
    /// straight linear cable; a vertical span (`span` below `1e-12` of the chord) is the
    /// straight hanging cable (the pulley above the anchor only).
    ///
    /// Of the two catenaries that hang between the ends at one anchor tension (the
    /// taut one and a deeper one), the taut one: the branch on which the tension grows
    /// with the horizontal force, continuous with the straight cable as `w -> 0`. Below
    /// the smallest anchor tension of any catenary between the ends the error is
    /// [`CatenaryError::Slack`], naming that tension.
    pub fn solve(
        &self,
        span: f64,
        rise: f64,
        anchor_tension: f64,
    ) -> Result<CatenaryState, CatenaryError> {
        self.solve_near(span, rise, anchor_tension, None)
    }

    /// [`Self::solve`], with Newton's method started from `near` (a catenary of the
    /// same cable at nearby ends or tension) instead of the straight cable: the same
    /// answer, in fewer iterations where `near` is close.
    pub fn solve_near(
        &self,
        span: f64,
        rise: f64,
        anchor_tension: f64,
        near: Option<&CatenaryState>,
    ) -> Result<CatenaryState, CatenaryError> {
        let (w, ea, k) = (self.weight, self.axial_rigidity, self.k());
        let chord = span.hypot(rise);
        if !(span.is_finite() && span >= 0.0 && rise.is_finite() && chord > 0.0) {
            return Err(invalid(
                "span",
                span,
                "must be finite and >= 0, the chord positive",
            ));
        }
        if !(anchor_tension.is_finite() && anchor_tension > 0.0) {
            return Err(invalid(
                "anchor tension",
                anchor_tension,
                "must be finite and positive",
            ));
        }
        let t = anchor_tension;
        if span <= 1e-12 * chord {
            if rise < 0.0 {
                return Err(invalid(
                    "rise",
                    rise,
                    "must be positive for a vertical cable (the pulley above the anchor)",
                ));
            }
            // rise = (T L + w L^2 / 2) / EA + k L, the positive root in L.
            let b = t / ea + k;
            let l0 = 2.0 * rise / (b + (b * b + 2.0 * w * rise / ea).sqrt());
            return Ok(CatenaryState {
                horizontal_force: 0.0,
                vertical_force: t,
                unstretched_length: l0,
                anchor_tension: t,
                pulley_tension: t + w * l0,
                sag: 0.0,
                angle_rate: 0.0,
            });
        }
        let start = match near {
            Some(s) if s.horizontal_force > 0.0 && s.unstretched_length > 0.0 => (
                s.vertical_force.atan2(s.horizontal_force),
                s.unstretched_length,
            ),
            _ => (
                rise.atan2(span),
                chord / (1.0 + (t - self.reference_tension) / ea),
            ),
        };
        if let Some(s) = self.newton_at_tension(span, rise, t, start) {
            return Ok(s);
        }
        // NB: Newton from the straight cable fails near the smallest tension (where
        // the taut and the deep catenary meet) and below it: there the family of
        // catenaries by their horizontal force, whose tension is monotone on the
        // taut branch, settles it.
        let (h_star, t_min) =
            self.minimum_tension(span, rise)
                .ok_or(CatenaryError::NotConverged {
                    iterations: MAX_ITERATIONS,
                })?;
        if t < t_min {
            return Err(CatenaryError::Slack {
                tension: t,
                minimum: t_min,
            });
        }
        let tension_at = |hf: f64| {
            self.at_horizontal(span, rise, hf)
                .map(|(v, l)| (hf.hypot(v), v, l))
        };
        let (mut lo, mut hi) = (h_star, t.max(h_star));
        let (_, mut v, mut l0) = tension_at(h_star).ok_or(CatenaryError::NotConverged {
            iterations: MAX_ITERATIONS,
        })?;
        let mut hf = h_star;
        for _ in 0..200 {
            if hi - lo <= 1e-15 * hi {
                break;
            }
            let mid = 0.5 * (lo + hi);
            let Some((tm, vm, lm)) = tension_at(mid) else {
                return Err(CatenaryError::NotConverged {
                    iterations: MAX_ITERATIONS,
                });
            };
            if tm <= t {
                lo = mid;
                (hf, v, l0) = (mid, vm, lm);
            } else {
                hi = mid;
            }
        }
        // NB: polish at the exact tension from there where Newton can; near the fold
        // it cannot, and the bisection's catenary (its tension within rounding) stands.
        let alpha = v.atan2(hf);
        if let Some(s) = self.newton_at_tension(span, rise, t, (alpha, l0)) {
            return Ok(s);
        }
        let (rate, _) = self.rates(hf, v, l0, span, rise);
        Ok(self.state(t, alpha, l0, span, rise, rate))
    }

    /// Newton's method on the angle of the pull and `L0` at anchor tension `t` from
    /// `start`; `None` where it does not meet the end conditions or lands on the deep
    /// branch.
    fn newton_at_tension(
        &self,
        span: f64,
        rise: f64,
        t: f64,
        start: (f64, f64),
    ) -> Option<CatenaryState> {
        let (mut alpha, mut l0) = start;
        let scale = span.hypot(rise).max(1e-3);
        let tol = 1e-13 * scale;
        let norm = |r: [f64; 2]| r[0].hypot(r[1]);
        let (mut r, mut jac) = self.residual(t * alpha.cos(), t * alpha.sin(), l0, span, rise);
        let mut converged = false;
        for _ in 0..MAX_ITERATIONS {
            if norm(r) <= tol {
                converged = true;
                break;
            }
            let (hf, vf) = (t * alpha.cos(), t * alpha.sin());
            // d/dalpha = -V d/dH + H d/dV.
            let a = [
                [-vf * jac[0][0] + hf * jac[0][1], jac[0][2]],
                [-vf * jac[1][0] + hf * jac[1][1], jac[1][2]],
            ];
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            if !(det.is_finite() && det != 0.0) {
                break;
            }
            let da = -(a[1][1] * r[0] - a[0][1] * r[1]) / det;
            let dl = -(-a[1][0] * r[0] + a[0][0] * r[1]) / det;
            // NB: halve the step until the residual falls and the pull keeps H > 0.
            let mut step = 1.0;
            let mut accepted = false;
            for _ in 0..30 {
                let (na, nl) = (alpha + step * da, l0 + step * dl);
                if na.abs() < std::f64::consts::FRAC_PI_2 && nl > 0.0 {
                    let (nr, nj) = self.residual(t * na.cos(), t * na.sin(), nl, span, rise);
                    if norm(nr) < norm(r) || norm(nr) <= tol {
                        (alpha, l0, r, jac) = (na, nl, nr, nj);
                        accepted = true;
                        break;
                    }
                }
                step *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        if !(converged || norm(r) <= tol) {
            return None;
        }
        let (rate, dt_dh) = self.rates_from(t * alpha.cos(), t * alpha.sin(), &jac);
        // NB: the deep catenary (the tension falls as H grows) is not the taut cable.
        if dt_dh.is_nan() || dt_dh <= 0.0 {
            return None;
        }
        Some(self.state(t, alpha, l0, span, rise, rate))
    }

    /// `(d alpha / d T, d T / d H)` of the catenary with end forces `hf`, `vf` and
    /// length `l0` between fixed ends: the first along the catenaries of one pair of
    /// ends by their anchor tension, the second along them by their horizontal force.
    fn rates(&self, hf: f64, vf: f64, l0: f64, span: f64, rise: f64) -> (f64, f64) {
        let (_, jac) = self.residual(hf, vf, l0, span, rise);
        self.rates_from(hf, vf, &jac)
    }

    fn rates_from(&self, hf: f64, vf: f64, jac: &[[f64; 3]; 2]) -> (f64, f64) {
        let t = hf.hypot(vf);
        let (c, s) = (hf / t, vf / t);
        // At fixed T: the residual's d/dalpha and d/dL0, and its d/dT at fixed alpha.
        let a = [
            [-vf * jac[0][0] + hf * jac[0][1], jac[0][2]],
            [-vf * jac[1][0] + hf * jac[1][1], jac[1][2]],
        ];
        let g = [c * jac[0][0] + s * jac[0][1], c * jac[1][0] + s * jac[1][1]];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let rate = -(a[1][1] * g[0] - a[0][1] * g[1]) / det;
        // At fixed H: d/dV and d/dL0; dV/dH from the residual's d/dH.
        let b_det = jac[0][1] * jac[1][2] - jac[0][2] * jac[1][1];
        let dv_dh = -(jac[1][2] * jac[0][0] - jac[0][2] * jac[1][0]) / b_det;
        (rate, (hf + vf * dv_dh) / t)
    }

    /// The catenary of horizontal force `hf > 0` between the ends: `(V, L0)`, from
    /// the inextensible catenary's closed form by Newton's method on the elastic one;
    /// `None` where it does not converge (or the cable would hang absurdly deep).
    fn at_horizontal(&self, span: f64, rise: f64, hf: f64) -> Option<(f64, f64)> {
        let w = self.weight;
        let d = w * span / hf;
        if !(d.is_finite() && d > 0.0 && d < 600.0) {
            return None;
        }
        // Inextensible: asinh((V + w L0) / H) - asinh(V / H) = d and
        // cosh(..) - cosh(..) = w rise / H, so their mean is asinh(w rise / (2 H sinh(d/2))).
        let sh = (0.5 * d).sinh();
        let m = (w * rise / (2.0 * hf * sh)).asinh();
        let mut vf = hf * (m - 0.5 * d).sinh();
        let mut l0 = 2.0 * hf / w * m.cosh() * sh;
        let tol = 1e-13 * span.hypot(rise).max(1e-3);
        let norm = |r: [f64; 2]| r[0].hypot(r[1]);
        let (mut r, mut jac) = self.residual(hf, vf, l0, span, rise);
        for _ in 0..MAX_ITERATIONS {
            if norm(r) <= tol {
                return Some((vf, l0));
            }
            let det = jac[0][1] * jac[1][2] - jac[0][2] * jac[1][1];
            if !(det.is_finite() && det != 0.0) {
                return None;
            }
            let dv = -(jac[1][2] * r[0] - jac[0][2] * r[1]) / det;
            let dl = -(-jac[1][1] * r[0] + jac[0][1] * r[1]) / det;
            let mut step = 1.0;
            let mut accepted = false;
            for _ in 0..30 {
                let (nv, nl) = (vf + step * dv, l0 + step * dl);
                if nl > 0.0 {
                    let (nr, nj) = self.residual(hf, nv, nl, span, rise);
                    if norm(nr) < norm(r) || norm(nr) <= tol {
                        (vf, l0, r, jac) = (nv, nl, nr, nj);
                        accepted = true;
                        break;
                    }
                }
                step *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        (norm(r) <= tol).then_some((vf, l0))
    }

    /// The smallest anchor tension of any catenary between the ends `span > 0` apart
    /// horizontally and `rise` vertically, with its horizontal force: `(H, T)`.
    ///
    /// `H` minimises the inextensible catenary's anchor tension `H cosh(asinh(V / H))`
    /// (closed form in `H`, golden section in `ln H`); `T` is the elastic catenary's
    /// tension at that `H`, so a catenary at `T` exists (the true elastic minimum lies
    /// below it by the second order of the elastic shift of `H`, about `(T / E A_c)^2`
    /// relative). `None` where the elastic catenary at that `H` is not found.
    pub fn minimum_tension(&self, span: f64, rise: f64) -> Option<(f64, f64)> {
        let w = self.weight;
        if !(span > 0.0 && span.is_finite() && rise.is_finite()) {
            return None;
        }
        let chord = span.hypot(rise);
        let inextensible = |u: f64| {
            let hf = u.exp();
            let d = w * span / hf;
            let m = (w * rise / (2.0 * hf * (0.5 * d).sinh())).asinh();
            hf * (m - 0.5 * d).cosh()
        };
        // NB: below H = w span / 500 the cable hangs 250 chords deep (T ~ e^250 H);
        // above 10 w chord it is nearly straight, past the minimum.
        let (mut a, mut b) = ((w * span / 500.0).ln(), (10.0 * w * chord).ln());
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut x1, mut x2) = (b - g * (b - a), a + g * (b - a));
        let (mut f1, mut f2) = (inextensible(x1), inextensible(x2));
        while b - a > 1e-8 {
            if f1 <= f2 {
                (b, x2, f2) = (x2, x1, f1);
                x1 = b - g * (b - a);
                f1 = inextensible(x1);
            } else {
                (a, x1, f1) = (x1, x2, f2);
                x2 = a + g * (b - a);
                f2 = inextensible(x2);
            }
        }
        let hf = (if f1 <= f2 { x1 } else { x2 }).exp();
        let (v, _) = self.at_horizontal(span, rise, hf)?;
        Some((hf, hf.hypot(v)))
    }

    fn state(
        &self,
        t: f64,
        alpha: f64,
        l0: f64,
        span: f64,
        rise: f64,
        angle_rate: f64,
    ) -> CatenaryState {
        let w = self.weight;
        let (hf, vf) = (t * alpha.cos(), t * alpha.sin());
        // The cable is parallel to the chord where (V + w s) / H = rise / span.
        let s_star = ((hf * rise / span - vf) / w).clamp(0.0, l0);
        let (x, z) = self.point(hf, vf, s_star);
        CatenaryState {
            horizontal_force: hf,
            vertical_force: vf,
            unstretched_length: l0,
            anchor_tension: t,
            pulley_tension: hf.hypot(vf + w * l0),
            sag: (rise / span * x - z).max(0.0),
            angle_rate,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The shape of a hanging elastic cable by integrating its ODE (RK4 in the
    /// unstretched arc length), independent of the closed form: with tension components
    /// `(H, V + w s)` the element `ds` stretches to `(1 + (T - T0) / EA) ds` along the
    /// tangent.
    fn shoot(w: f64, ea: f64, t0: f64, hf: f64, vf: f64, l0: f64) -> (f64, f64) {
        let f = |s: f64| {
            let (th, tv) = (hf, vf + w * s);
            let t = th.hypot(tv);
            let stretch = 1.0 + (t - t0) / ea;
            (stretch * th / t, stretch * tv / t)
        };
        let n = 4000;
        let ds = l0 / n as f64;
        let (mut x, mut z) = (0.0, 0.0);
        for i in 0..n {
            let s = i as f64 * ds;
            let k1 = f(s);
            let k2 = f(s + 0.5 * ds);
            let k4 = f(s + ds);
            x += ds / 6.0 * (k1.0 + 4.0 * k2.0 + k4.0);
            z += ds / 6.0 * (k1.1 + 4.0 * k2.1 + k4.1);
        }
        (x, z)
    }

    /// Shooting on the ODE: the angle of the pull above the horizontal and the
    /// unstretched length that put the cable's end on `(h, v)` at anchor tension `t`,
    /// by Newton iterations with a finite-difference Jacobian of the end point.
    pub(crate) fn shoot_solve(w: f64, ea: f64, t0: f64, h: f64, v: f64, t: f64) -> (f64, f64) {
        let mut alpha = v.atan2(h);
        let mut l0 = h.hypot(v);
        for _ in 0..50 {
            let end = |a: f64, l: f64| {
                let (x, z) = shoot(w, ea, t0, t * a.cos(), t * a.sin(), l);
                (x - h, z - v)
            };
            let r = end(alpha, l0);
            let e = 1e-7;
            let ra = end(alpha + e, l0);
            let rl = end(alpha, l0 + e);
            let j = [
                [(ra.0 - r.0) / e, (rl.0 - r.0) / e],
                [(ra.1 - r.1) / e, (rl.1 - r.1) / e],
            ];
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            alpha -= (j[1][1] * r.0 - j[0][1] * r.1) / det;
            l0 -= (-j[1][0] * r.0 + j[0][0] * r.1) / det;
        }
        (alpha, l0)
    }

    #[test]
    fn closed_form_matches_the_integrated_ode() {
        let cases = [
            // w, EA, T0, H, V, L0: SCAMPI-like, a slack one, an inclined downward one.
            (0.1035, 9.3e3, 0.0, 10.0, 12.0, 9.5),
            (0.5, 2.1e6, 0.0, 2.0, -1.0, 4.0),
            (2.0, 5e4, 100.0, 30.0, -20.0, 6.0),
        ];
        for (w, ea, t0, hf, vf, l0) in cases {
            let c = ElasticCatenary::new(w, ea, t0).unwrap();
            let (x, z) = c.point(hf, vf, l0);
            let (xs, zs) = shoot(w, ea, t0, hf, vf, l0);
            assert!(
                (x - xs).abs() < 1e-9 * l0 && (z - zs).abs() < 1e-9 * l0,
                "closed form ({x}, {z}) against ODE ({xs}, {zs})"
            );
        }
    }

    #[test]
    fn solve_meets_the_end_conditions_and_agrees_with_shooting() {
        for &(h, v, t, w, ea) in &[
            (6.9, 6.2, 16.0, 0.1035, 9.3e3), // a SCAMPI cable
            (2.0, 0.0, 3.0, 0.5, 1e5),       // horizontal, much sag
            (1.0, -3.0, 20.0, 0.3, 1e5),     // the pulley below the anchor
            (0.5, 0.6, 500.0, 0.05, 2.1e6),  // the paper's cable, taut
        ] {
            let c = ElasticCatenary::new(w, ea, 0.0).unwrap();
            let s = c.solve(h, v, t).unwrap();
            let (x, z) = c.point(s.horizontal_force, s.vertical_force, s.unstretched_length);
            assert!((x - h).abs() < 1e-11 && (z - v).abs() < 1e-11, "({x}, {z})");
            assert!((s.anchor_tension - t).abs() < 1e-12 * t);
            let (alpha, l0) = shoot_solve(w, ea, 0.0, h, v, t);
            assert!(
                (s.unstretched_length - l0).abs() < 1e-8 * l0,
                "L0 {} against shooting {l0}",
                s.unstretched_length
            );
            let a = s.vertical_force.atan2(s.horizontal_force);
            assert!(
                (a - alpha).abs() < 1e-8,
                "angle {a} against shooting {alpha}"
            );
            // The pulley end carries the weight of the cable on top of V.
            let tb = s
                .horizontal_force
                .hypot(s.vertical_force + w * s.unstretched_length);
            assert_eq!(s.pulley_tension, tb);
            assert!(s.sag > 0.0);
        }
    }

    /// The catenary's arc length over its chord is the first-order sag term of
    /// `fit::sag` (docs/model.md 10: "the sag term in fit is the first order of this in
    /// w^2"), up to the next order `(w L / T)^2`.
    #[test]
    fn lengthening_matches_the_first_order_sag_term() {
        let (h, v, t) = (6.9f64, 6.2f64, 16.0f64);
        let chord = h.hypot(v);
        // Nearly inextensible, so the arc length is the unstretched length.
        let ea = 1e12;
        for w in [0.1035, 0.05, 0.2] {
            let c = ElasticCatenary::new(w, ea, 0.0).unwrap();
            let s = c.solve(h, v, t).unwrap();
            let exact = s.unstretched_length * (1.0 + t / ea) - chord;
            // fit::sag takes the tension along the chord; here the anchor's tension.
            let first = crate::fit::sag::sag_lengthening(w, t, h, chord);
            let rel = (exact - first).abs() / first;
            assert!(
                rel < 2.0 * w * chord / t,
                "w {w}: exact {exact} first {first}"
            );
            // and the closed-form arc length of fit::sag, with this H, to rounding
            let arc = crate::fit::sag::catenary_length(w, s.horizontal_force, h, v);
            assert!((arc - chord - exact).abs() < 1e-9, "{arc} {exact}");
        }
    }

    #[test]
    fn light_cables_are_straight_linear_cables() {
        let (h, v, t, ea) = (0.4f64, 0.7f64, 800.0, 2.1e6);
        let chord = h.hypot(v);
        let c = ElasticCatenary::new(1e-9, ea, 0.0).unwrap();
        let s = c.solve(h, v, t).unwrap();
        let straight = chord / (1.0 + t / ea);
        assert!((s.unstretched_length - straight).abs() < 1e-12 * chord);
        let a = s.vertical_force.atan2(s.horizontal_force);
        assert!((a - v.atan2(h)).abs() < 1e-11);
        assert!(s.sag < 1e-12);
    }

    #[test]
    fn vertical_cables_hang_straight() {
        let c = ElasticCatenary::new(0.1, 1e4, 0.0).unwrap();
        let s = c.solve(0.0, 5.0, 20.0).unwrap();
        // rise = (T L + w L^2 / 2) / EA + L
        let l = s.unstretched_length;
        assert!(((20.0 * l + 0.05 * l * l) / 1e4 + l - 5.0).abs() < 1e-12);
        assert_eq!(s.pulley_tension, 20.0 + 0.1 * l);
        assert!(c.solve(0.0, -5.0, 20.0).is_err());
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(ElasticCatenary::new(0.0, 1e4, 0.0).is_err());
        assert!(ElasticCatenary::new(0.1, f64::NAN, 0.0).is_err());
        assert!(ElasticCatenary::new(0.1, 1e4, 2e4).is_err());
        let c = ElasticCatenary::new(0.1, 1e4, 0.0).unwrap();
        assert!(c.solve(1.0, 1.0, 0.0).is_err());
        assert!(c.solve(1.0, 1.0, f64::NAN).is_err());
        assert!(c.solve(-1.0, 1.0, 5.0).is_err());
        assert!(c.solve(0.0, 0.0, 5.0).is_err());
    }

    #[test]
    fn asinh_difference_is_the_difference() {
        for (q, delta) in [(1.0, 1.0), (-1e-3, 2e-3), (-3.0, 2.0), (-3.0, 4.0)] {
            let d: f64 = asinh_difference(q, delta);
            let naive = f64::asinh(q + delta) - f64::asinh(q);
            assert!((d - naive).abs() < 1e-15, "{q} {delta}: {d} {naive}");
        }
        // A tiny gap, where the naive difference has lost most digits: the derivative
        // 1 / sqrt(1 + q^2) with its second-order term.
        for q in [5.0f64, -5.0, 0.0] {
            let delta = 1e-9;
            let d = asinh_difference(q, delta);
            let s = (1.0 + q * q).sqrt();
            let taylor = delta / s - 0.5 * delta * delta * q / (s * s * s);
            assert!((d - taylor).abs() < 1e-15 * taylor, "{q}: {d} {taylor}");
        }
    }
}
