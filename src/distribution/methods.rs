//! The tension distributions of the field besides the minimum-norm one (docs/model.md
//! section 5 names the objective as a choice). Whether tensions exist at all is never
//! decided here: the certified verdict of [`super::TensionDistributor`] decides it, and
//! a method only picks tensions where that verdict is feasible. A method that finds
//! none there (the closed forms are conservative, Dykstra's iteration may stop short)
//! says so; it never turns a feasible pose into an infeasible one, and every tension
//! vector it returns passes [`super::verify_feasible`] (equality and bounds).
//!
//! With `t_m = (t_min + t_max) / 2` and `W^+` the pseudo-inverse of the structure
//! matrix:
//!
//! - `min_norm`: `minimise sum t_i^2` (the default; the verdict's own tensions);
//! - `weighted`: `minimise sum ((t_i - t_ref) / t_scale)^2`, `t_ref` the mid-range by
//!   default (`t_scale`, common to all cables, does not move the optimum); solved by
//!   the exact null-space method on `s = t - t_ref`;
//! - `min_max`: minimise the largest tension (a linear program);
//! - `min_sum`: minimise the sum of the tensions (a linear program);
//! - `closed_form` (Pott, Bruckmann and Mikelsons 2009): `t = t_m + W^+ (w - W t_m)`,
//!   accepted only within the bounds;
//! - `improved_closed_form` (Pott 2013): the closed form, then repeatedly the cable
//!   furthest beyond a bound is fixed at that bound and the closed form solved for the
//!   others, while at least six cables are free;
//! - `puncture` (Mueller, Reichert and Bruckmann 2015): from `t_p = W^+ w` towards the
//!   closed form's tensions, the first point of that segment inside the bounds (the
//!   bounds on both sides are checked);
//! - `dykstra` (Hassan and Khajepour 2011): Dykstra's alternating projections of the
//!   origin onto `{W t = w}` and the box, stopped when `W t = w` holds within a
//!   hundredth of the verification tolerance; its iterate is always inside the box.

use super::{verify_feasible, NullspaceOutcome, NullspaceSolver, TensionLimits};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, Matrix6, Vector6};

/// A tension distribution: which of the tensions that balance the wrench within the
/// limits are reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Distribution {
    /// Minimise `sum t_i^2` (the default).
    MinNorm,
    /// Minimise `sum (t_i - t_ref)^2`, `t_ref` the mid-range unless given.
    Weighted,
    /// Minimise the largest tension.
    MinMax,
    /// Minimise the sum of the tensions.
    MinSum,
    /// Pott's closed form around the mid-range.
    ClosedForm,
    /// Pott's improved closed form.
    ImprovedClosedForm,
    /// The puncture method.
    Puncture,
    /// Dykstra's alternating projections.
    Dykstra,
}

impl Distribution {
    /// Every distribution, in the order of their names in messages.
    pub const ALL: [Distribution; 8] = [
        Distribution::MinNorm,
        Distribution::Weighted,
        Distribution::MinMax,
        Distribution::MinSum,
        Distribution::ClosedForm,
        Distribution::ImprovedClosedForm,
        Distribution::Puncture,
        Distribution::Dykstra,
    ];

    /// The name used in options and output.
    pub fn name(self) -> &'static str {
        match self {
            Distribution::MinNorm => "min_norm",
            Distribution::Weighted => "weighted",
            Distribution::MinMax => "min_max",
            Distribution::MinSum => "min_sum",
            Distribution::ClosedForm => "closed_form",
            Distribution::ImprovedClosedForm => "improved_closed_form",
            Distribution::Puncture => "puncture",
            Distribution::Dykstra => "dykstra",
        }
    }

    /// The distribution of a name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|d| d.name() == name)
    }
}

/// Most iterations of Dykstra's method.
pub const DYKSTRA_MAX_ITERATIONS: usize = 2_000_000;

/// Picks a distribution's tensions where the verdict is feasible; holds the buffers.
pub struct Redistributor {
    method: Distribution,
    limits: TensionLimits,
    reference: f64,
    verify_tol: f64,
    exact: NullspaceSolver,
    lo: Vec<f64>,
    hi: Vec<f64>,
    free: Vec<bool>,
    work: Vec<f64>,
    q: Vec<f64>,
}

impl Redistributor {
    /// For `n` cables within `limits`; `reference` is `weighted`'s `t_ref` (default the
    /// mid-range); `verify_tol` the relative tolerance of the check of every answer.
    pub fn new(
        method: Distribution,
        n: usize,
        limits: TensionLimits,
        reference: Option<f64>,
        verify_tol: f64,
    ) -> Self {
        Redistributor {
            method,
            limits,
            reference: reference.unwrap_or(0.5 * (limits.min + limits.max)),
            verify_tol,
            exact: NullspaceSolver::new(n),
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            free: vec![true; n],
            work: vec![0.0; n],
            q: vec![0.0; n],
        }
    }

    /// The method.
    pub fn method(&self) -> Distribution {
        self.method
    }

    /// Replaces the minimum-norm tensions `t` (of the feasible verdict at structure
    /// matrix `w_mat`, 6 x n of full rank, and wrench `w`) by the method's, checked by
    /// [`verify_feasible`]. `Err` says why the method has none; `t` is then undefined.
    pub fn distribute(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        t: &mut [f64],
    ) -> std::result::Result<(), String> {
        match self.method {
            Distribution::MinNorm => return Ok(()),
            Distribution::Weighted => self.weighted(w_mat, w, t)?,
            Distribution::MinMax => linear_program(w_mat, w, &self.limits, true, t)?,
            Distribution::MinSum => linear_program(w_mat, w, &self.limits, false, t)?,
            Distribution::ClosedForm => {
                self.free.fill(true);
                closed_form(w_mat, w, &self.limits, &self.free, t)
                    .ok_or("the structure matrix is rank deficient")?;
                check_bounds(t, &self.limits, "closed form")?;
            }
            Distribution::ImprovedClosedForm => self.improved_closed_form(w_mat, w, t)?,
            Distribution::Puncture => self.puncture(w_mat, w, t)?,
            Distribution::Dykstra => self.dykstra(w_mat, w, t)?,
        }
        if verify_feasible(w_mat, w, &self.limits, t, self.verify_tol) {
            Ok(())
        } else {
            Err(format!(
                "{}: its tensions fail the check of W t = w and the bounds",
                self.method.name()
            ))
        }
    }

    fn weighted(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        t: &mut [f64],
    ) -> std::result::Result<(), String> {
        let r = self.reference;
        self.lo.fill(self.limits.min - r);
        self.hi.fill(self.limits.max - r);
        let mut ws = [0.0; 6];
        for (i, wi) in ws.iter_mut().enumerate() {
            *wi = w[i] - r * w_mat.row(i).sum();
        }
        match self.exact.solve(w_mat.as_slice(), &ws, &self.lo, &self.hi) {
            NullspaceOutcome::Feasible => {
                for (tj, sj) in t.iter_mut().zip(self.exact.tensions()) {
                    *tj = sj + r;
                }
                Ok(())
            }
            NullspaceOutcome::Infeasible => Err(
                "weighted: the exact method found no tensions where the verdict has some".into(),
            ),
            NullspaceOutcome::Uncertified(why) => Err(format!("weighted: {why}")),
        }
    }

    fn improved_closed_form(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        t: &mut [f64],
    ) -> std::result::Result<(), String> {
        let n = t.len();
        let l = self.limits;
        self.free.fill(true);
        let mut fixed = vec![f64::NAN; n];
        loop {
            let mut rest = *w;
            for j in (0..n).filter(|&j| !self.free[j]) {
                rest -= w_mat.column(j) * fixed[j];
            }
            closed_form(w_mat, &rest, &l, &self.free, t).ok_or_else(|| {
                "improved closed form: the free cables' structure matrix is rank deficient"
                    .to_string()
            })?;
            for j in (0..n).filter(|&j| !self.free[j]) {
                t[j] = fixed[j];
            }
            let worst = (0..n)
                .filter(|&j| self.free[j])
                .map(|j| (j, (l.min - t[j]).max(t[j] - l.max)))
                .filter(|&(_, v)| v > 0.0)
                .fold(None, |m: Option<(usize, f64)>, x| match m {
                    Some(m) if m.1 >= x.1 => Some(m),
                    _ => Some(x),
                });
            let Some((j, _)) = worst else {
                return Ok(());
            };
            if self.free.iter().filter(|&&f| f).count() <= 6 {
                return check_bounds(t, &l, "improved closed form (six cables left)");
            }
            self.free[j] = false;
            fixed[j] = t[j].clamp(l.min, l.max);
        }
    }

    fn puncture(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        t: &mut [f64],
    ) -> std::result::Result<(), String> {
        let l = self.limits;
        self.free.fill(true);
        let none = TensionLimits { min: 0.0, max: 0.0 };
        // t_p = W^+ w: the closed form around zero.
        closed_form(w_mat, w, &none, &self.free, &mut self.work)
            .ok_or("puncture: the structure matrix is rank deficient")?;
        if self.work.iter().all(|&x| x >= l.min && x <= l.max) {
            t.copy_from_slice(&self.work);
            return Ok(());
        }
        closed_form(w_mat, w, &l, &self.free, &mut self.q)
            .ok_or("puncture: the structure matrix is rank deficient")?;
        check_bounds(&self.q, &l, "puncture (its closed form)")?;
        // The smallest s in [0, 1] with t_p + s (t_cf - t_p) within every bound.
        let mut s = 0.0f64;
        for (p, c) in self.work.iter().zip(&self.q) {
            if *p < l.min {
                s = s.max((l.min - p) / (c - p));
            } else if *p > l.max {
                s = s.max((p - l.max) / (p - c));
            }
        }
        let s = s.min(1.0);
        for ((tj, p), c) in t.iter_mut().zip(&self.work).zip(&self.q) {
            *tj = p + s * (c - p);
        }
        Ok(())
    }

    fn dykstra(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        t: &mut [f64],
    ) -> std::result::Result<(), String> {
        let l = self.limits;
        let mut gram = Matrix6::<f64>::zeros();
        for j in 0..w_mat.ncols() {
            let c = w_mat.fixed_view::<6, 1>(0, j);
            gram += c * c.transpose();
        }
        let chol = gram
            .cholesky()
            .ok_or("dykstra: the structure matrix is rank deficient")?;
        let stop = 1e-2 * self.verify_tol * w.amax();
        // y: the box iterate, q: the box's correction; the affine set needs none.
        let y = &mut self.work;
        y.fill(0.0);
        self.q.fill(0.0);
        for _ in 0..DYKSTRA_MAX_ITERATIONS {
            let r = residual(w_mat, w, y);
            let mu = chol.solve(&r);
            // NB: the box iterate can stand still while the correction still moves
            // (the iteration is not at its end then); only both standing still is.
            let mut moved = false;
            for (j, (yj, qj)) in y.iter_mut().zip(self.q.iter_mut()).enumerate() {
                let a = *yj - w_mat.column(j).dot(&mu);
                let next = (a + *qj).clamp(l.min, l.max);
                let q_next = *qj + a - next;
                moved |= next != *yj || q_next != *qj;
                *qj = q_next;
                *yj = next;
            }
            let r = residual(w_mat, w, y);
            if r.amax() <= stop || !moved {
                break;
            }
        }
        t.copy_from_slice(y);
        let r = residual(w_mat, w, t);
        if r.amax() > self.verify_tol * w.amax() {
            return Err(format!(
                "dykstra: |W t - w| is still {:.3e} after its iterations (within the bounds), more than the tolerance",
                r.amax()
            ));
        }
        Ok(())
    }
}

/// `W t - w`.
fn residual(w_mat: &DMatrix<f64>, w: &Vector6<f64>, t: &[f64]) -> Vector6<f64> {
    let mut r = -w;
    for (j, tj) in t.iter().enumerate() {
        r += w_mat.fixed_view::<6, 1>(0, j) * *tj;
    }
    r
}

/// `t = t_m + W_F^+ (w - W_F t_m)` on the free cables `free` (`t_m` the mid-range of
/// `limits`); the other entries of `t` are left as they are. `None` where the free
/// cables' structure matrix is rank deficient.
fn closed_form(
    w_mat: &DMatrix<f64>,
    w: &Vector6<f64>,
    limits: &TensionLimits,
    free: &[bool],
    t: &mut [f64],
) -> Option<()> {
    let mid = 0.5 * (limits.min + limits.max);
    let mut gram = Matrix6::<f64>::zeros();
    let mut r = *w;
    for (j, _) in free.iter().enumerate().filter(|(_, &f)| f) {
        let c = w_mat.fixed_view::<6, 1>(0, j);
        gram += c * c.transpose();
        r -= c * mid;
    }
    let chol = gram.cholesky()?;
    // NB: a Gram matrix that Cholesky accepts but whose condition is hopeless gives
    // tensions that fail the check afterwards, never a silent answer.
    let mu = chol.solve(&r);
    for (j, _) in free.iter().enumerate().filter(|(_, &f)| f) {
        t[j] = mid + w_mat.fixed_view::<6, 1>(0, j).dot(&mu);
    }
    Some(())
}

/// `Err` naming the first cable of `t` outside `limits` (beyond rounding).
fn check_bounds(t: &[f64], limits: &TensionLimits, what: &str) -> std::result::Result<(), String> {
    let slack = 1e-12
        * t.iter()
            .fold(limits.max.abs().max(limits.min.abs()), |m, x| {
                m.max(x.abs())
            });
    match t
        .iter()
        .position(|&x| !(x >= limits.min - slack && x <= limits.max + slack))
    {
        None => Ok(()),
        Some(j) => Err(format!(
            "{what}: cable {} would need {:.6} N, outside [{}, {}] N",
            j + 1,
            t[j],
            limits.min,
            limits.max
        )),
    }
}

/// The power of two nearest `s` (1 for 0): an exact scale.
fn pow2_near(s: f64) -> f64 {
    if !(s.is_finite() && s > 0.0) {
        return 1.0;
    }
    2f64.powi((s.log2().round() as i32).clamp(-1000, 1000))
}

/// `minimise sum t` (or, with `min_max`, the largest `t_j`) subject to `W t = w` and the
/// limits, by clarabel; the answer is checked by the caller.
fn linear_program(
    w_mat: &DMatrix<f64>,
    w: &Vector6<f64>,
    limits: &TensionLimits,
    min_max: bool,
    t: &mut [f64],
) -> std::result::Result<(), String> {
    let n = t.len();
    // Variables: t (scaled by 1/s), and tau for min_max.
    let nv = if min_max { n + 1 } else { n };
    let s = pow2_near(w.amax().max(limits.min.abs()));
    let inv = 1.0 / s;
    let mut colptr = Vec::with_capacity(nv + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    // Rows: 6 equalities, n upper, n lower, (n rows t_j - tau <= 0).
    let (up, lo, cap) = (6, 6 + n, 6 + 2 * n);
    for j in 0..n {
        colptr.push(rowval.len());
        for i in 0..6 {
            rowval.push(i);
            nzval.push(w_mat[(i, j)]);
        }
        rowval.push(up + j);
        nzval.push(1.0);
        rowval.push(lo + j);
        nzval.push(-1.0);
        if min_max {
            rowval.push(cap + j);
            nzval.push(1.0);
        }
    }
    if min_max {
        colptr.push(rowval.len());
        for j in 0..n {
            rowval.push(cap + j);
            nzval.push(-1.0);
        }
    }
    colptr.push(rowval.len());
    let m = if min_max { 6 + 3 * n } else { 6 + 2 * n };
    let a = CscMatrix::new(m, nv, colptr, rowval, nzval);
    let mut b: Vec<f64> = w.iter().map(|x| x * inv).collect();
    b.extend(std::iter::repeat_n(limits.max * inv, n));
    b.extend(std::iter::repeat_n(-limits.min * inv, n));
    if min_max {
        b.extend(std::iter::repeat_n(0.0, n));
    }
    let q: Vec<f64> = if min_max {
        (0..nv).map(|j| if j == n { 1.0 } else { 0.0 }).collect()
    } else {
        vec![1.0; n]
    };
    let p = CscMatrix::zeros((nv, nv));
    let cones = [
        SupportedConeT::ZeroConeT(6),
        SupportedConeT::NonnegativeConeT(m - 6),
    ];
    let settings = DefaultSettings::<f64> {
        verbose: false,
        max_threads: 1,
        tol_feas: 1e-10,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        ..DefaultSettings::default()
    };
    let name = if min_max { "min_max" } else { "min_sum" };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| format!("{name}: the linear program cannot be set up: {e:?}"))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            for (tj, x) in t.iter_mut().zip(&solver.solution.x) {
                *tj = x * s;
            }
            Ok(())
        }
        other => Err(format!("{name}: the linear program ended {other:?}")),
    }
}

#[cfg(test)]
mod tests;
