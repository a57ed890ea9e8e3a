//! The tension distribution with bounds of each cable's own: what the catenary needs
//! (a cable whose catenary exists only above some tension, a pulley end that carries
//! more than the anchor). The exact null-space method solves it; its verdicts are
//! checked here as [`super::verify_feasible`] and [`super::verify_infeasible`] check
//! those of common bounds.

use super::{balances, NullspaceOutcome, Outcome, Solve, TensionDistributor};
use nalgebra::{DMatrix, Vector6};

/// The scale of a problem with bounds `lo`, `hi` per cable, as
/// [`super::problem_scale`] for common ones.
pub fn problem_scale_within(w: &Vector6<f64>, lo: &[f64], hi: &[f64], t: &[f64]) -> f64 {
    let t_inf = t.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let lo_inf = lo.iter().fold(0.0f64, |m, x| m.max(*x));
    let hi_neg = hi.iter().fold(0.0f64, |m, x| m.max(-*x));
    w.amax().max(t_inf).max(lo_inf).max(hi_neg)
}

/// [`super::verify_feasible`] with bounds `lo[j] <= t[j] <= hi[j]`: each missed by at
/// most `tol` of the problem's scale, `t` clamped into them, then the equality within
/// `tol` of the wrench.
pub fn verify_feasible_within(
    w_mat: &DMatrix<f64>,
    w: &Vector6<f64>,
    lo: &[f64],
    hi: &[f64],
    t: &mut [f64],
    tol: f64,
) -> bool {
    if t.iter().any(|x| !x.is_finite()) || lo.len() != t.len() || hi.len() != t.len() {
        return false;
    }
    let bound_tol = tol * problem_scale_within(w, lo, hi, t);
    if t.iter()
        .zip(lo.iter().zip(hi))
        .any(|(&x, (&l, &h))| x < l - bound_tol || x > h + bound_tol)
    {
        return false;
    }
    for (x, (&l, &h)) in t.iter_mut().zip(lo.iter().zip(hi)) {
        *x = x.clamp(l, h);
    }
    balances(w_mat, w, t, tol)
}

/// [`super::verify_infeasible`] for the box `lo <= t <= hi`: `y.w` outside the range
/// of `y.(W t)` over the box, by a margin far above rounding.
pub fn verify_infeasible_within(
    w_mat: &DMatrix<f64>,
    w: &Vector6<f64>,
    lo: &[f64],
    hi: &[f64],
    y: &[f64],
) -> bool {
    if y.len() != 6 || y.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let yw: f64 = (0..6).map(|i| y[i] * w[i]).sum();
    let yw_mag: f64 = (0..6).map(|i| (y[i] * w[i]).abs()).sum();
    let (mut low, mut high) = (0.0, 0.0);
    let (mut low_mag, mut high_mag) = (0.0, 0.0);
    for j in 0..w_mat.ncols() {
        let v: f64 = (0..6).map(|i| w_mat[(i, j)] * y[i]).sum();
        let (a, b) = (v * lo[j], v * hi[j]);
        low += a.min(b);
        high += a.max(b);
        low_mag += a.min(b).abs();
        high_mag += a.max(b).abs();
    }
    let (low_margin, high_margin) = (1e-9 * (yw_mag + low_mag), 1e-9 * (yw_mag + high_mag));
    (yw < low - low_margin && low_margin > 0.0) || (yw > high + high_margin && high_margin > 0.0)
}

impl TensionDistributor {
    /// Distributes `w` over the cables of `w_mat` with the bounds `lo[j] <= t[j] <=
    /// hi[j]` (each within the common limits or not), by the exact null-space method
    /// whatever the configured method; its verdict checked. A verdict it cannot
    /// certify, and a distributor that balances only some rows, is `solver_error`.
    pub fn solve_within(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        lo: &[f64],
        hi: &[f64],
        t: &mut [f64],
    ) -> Solve {
        let settled = |outcome| Solve {
            outcome,
            recovered_by: None,
        };
        if let Some(r) = self.reduced.as_mut() {
            return r.solve_within(w_mat, w, lo, hi, t);
        }
        let w6: [f64; 6] = [w[0], w[1], w[2], w[3], w[4], w[5]];
        match self.exact.solve(w_mat.as_slice(), &w6, lo, hi) {
            NullspaceOutcome::Feasible => {
                t.copy_from_slice(self.exact.tensions());
                if verify_feasible_within(w_mat, w, lo, hi, t, self.settings.verify_tol) {
                    settled(Outcome::Feasible)
                } else {
                    settled(Outcome::SolverError(
                        "exact method: solution failed the independent check".into(),
                    ))
                }
            }
            NullspaceOutcome::Infeasible => {
                let (y, _, _) = self.exact.farkas_certificate();
                if verify_infeasible_within(w_mat, w, lo, hi, y) {
                    settled(Outcome::Infeasible)
                } else {
                    settled(Outcome::SolverError(
                        "exact method: certificate failed the independent check".into(),
                    ))
                }
            }
            NullspaceOutcome::Uncertified(why) => self.solve_rescaled(w_mat, w, lo, hi, t, why),
        }
    }

    /// A direction `y` (the Farkas certificate's multipliers of the equalities) along
    /// which the exact null-space method finds `w` out of reach of the box `lo <= t <=
    /// hi`; `None` where it finds the problem feasible or cannot settle it. Unchecked:
    /// a caller proves infeasibility with it on the forces it really has.
    pub fn farkas_direction(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        lo: &[f64],
        hi: &[f64],
    ) -> Option<[f64; 6]> {
        let w6: [f64; 6] = [w[0], w[1], w[2], w[3], w[4], w[5]];
        match self.exact.solve(w_mat.as_slice(), &w6, lo, hi) {
            NullspaceOutcome::Infeasible => Some(*self.exact.farkas_certificate().0),
            _ => None,
        }
    }

    /// Where the exact method cannot certify: the same feasibility problem in the
    /// common limits, each cable's interval mapped onto them (`t_j = a_j + b_j s_j`,
    /// `b_j = (hi_j - lo_j) / (t_max - t_min)`), solved by the configured chain. Its
    /// verdicts are those of the bounds given (the map is one to one); its tensions
    /// minimise `sum s_j^2`, not `sum t_j^2`, and are checked against `lo`, `hi`.
    fn solve_rescaled(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        lo: &[f64],
        hi: &[f64],
        t: &mut [f64],
        why: &str,
    ) -> Solve {
        let limits = self.limits;
        let width = limits.max - limits.min;
        if !(width.is_finite() && width > 0.0) {
            return Solve {
                outcome: Outcome::SolverError(format!("exact method: {why}")),
                recovered_by: None,
            };
        }
        let mut scaled = w_mat.clone();
        let mut shifted = *w;
        let (mut a, mut b) = (Vec::with_capacity(t.len()), Vec::with_capacity(t.len()));
        for j in 0..t.len() {
            let bj = (hi[j] - lo[j]).max(0.0) / width;
            let aj = lo[j] - bj * limits.min;
            shifted -= w_mat.fixed_view::<6, 1>(0, j) * aj;
            scaled.column_mut(j).scale_mut(bj);
            a.push(aj);
            b.push(bj);
        }
        let mut s = vec![0.0; t.len()];
        let mut solve = self.solve(&scaled, &shifted, &mut s);
        if solve.outcome == Outcome::Feasible {
            for j in 0..t.len() {
                t[j] = a[j] + b[j] * s[j];
            }
            if !verify_feasible_within(w_mat, w, lo, hi, t, self.settings.verify_tol) {
                solve.outcome = Outcome::SolverError(
                    "per-cable bounds: the rescaled solution failed the independent check".into(),
                );
            }
        }
        solve
    }
}
