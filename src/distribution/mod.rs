//! The tension distribution (docs/model.md section 5): for a structure matrix `W`, a required
//! wrench `w` and tension limits, the tensions minimising `sum t_i^2` subject to
//! `W t = w` and `t_min <= t <= t_max`, or a proof that none exist.
//!
//! Every verdict is checked here, independently of the solver that produced it: a
//! feasible answer by its equality residual and bounds, an infeasible one by verifying
//! the Farkas certificate in exact arithmetic terms. What a solver cannot settle goes
//! through a recovery chain before it may become `solver_error`.

mod clarabel_qp;
mod methods;
mod nullspace;
mod per_cable;
mod reduced;

pub use clarabel_qp::ClarabelQp;
pub use methods::{Distribution, Redistributor, DYKSTRA_MAX_ITERATIONS};
pub use nullspace::{NullspaceOutcome, NullspaceSolver};
pub use per_cable::{problem_scale_within, verify_feasible_within, verify_infeasible_within};

use nalgebra::{DMatrix, Vector6};

/// Tension limits common to all cables (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TensionLimits {
    /// Smallest allowed tension (N).
    pub min: f64,
    /// Largest allowed tension (N).
    pub max: f64,
}

/// Which algorithm solves the tension QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverMethod {
    /// The clarabel interior-point solver, with its recovery chain and the exact
    /// method as the last resort; answers polished to the exact optimum.
    Clarabel,
    /// The exact null-space method alone: a solve it cannot certify is `solver_error`.
    Nullspace,
    /// The exact null-space method, falling back to clarabel (with its recovery chain)
    /// where it cannot certify its answer. The default.
    Auto,
}

impl SolverMethod {
    /// Every method, in the order of their names in messages.
    pub const ALL: [SolverMethod; 3] = [
        SolverMethod::Clarabel,
        SolverMethod::Nullspace,
        SolverMethod::Auto,
    ];

    /// The name used in configs and output.
    pub fn name(self) -> &'static str {
        match self {
            SolverMethod::Clarabel => "clarabel",
            SolverMethod::Nullspace => "nullspace",
            SolverMethod::Auto => "auto",
        }
    }

    /// The method of a config name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// Settings of the tension distribution (`[solver]` in the config).
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSettings {
    /// The algorithm.
    pub method: SolverMethod,
    /// Clarabel's primal/dual feasibility tolerance.
    pub tol_feas: f64,
    /// Clarabel's absolute duality-gap tolerance.
    pub tol_gap_abs: f64,
    /// Clarabel's relative duality-gap tolerance.
    pub tol_gap_rel: f64,
    /// Clarabel's iteration limit.
    pub max_iter: u32,
    /// Relative tolerance of the independent check of a feasible answer (docs/model.md 5: 1e-6).
    pub verify_tol: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            // NB: the exact method agrees with clarabel on every reference grid and on
            // 3x10^6 random cases of three robots (docs/solvers.md).
            method: SolverMethod::Auto,
            // NB: clarabel's own tolerances (1e-8) leave tensions off by ~3e-5 relative
            // where a bound is barely active; the active-set polish below restores the
            // exact optimum, so tighter tolerances (1e-10: 25 % more time) buy nothing.
            tol_feas: 1e-8,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            max_iter: 200,
            verify_tol: 1e-6,
        }
    }
}

/// How a verdict was reached when the first solve did not settle it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Recovery {
    /// Re-solved without the bound rows far from active (a relaxation: its optimum, when
    /// it satisfies every bound, is the optimum of the full problem; its infeasibility
    /// proves the full problem's).
    ReducedRows,
    /// Re-solved with more conservative solver settings.
    AltSettings,
    /// Settled by the exact null-space method after clarabel's chain failed.
    ExactMethod,
    /// The exact method could not certify; clarabel settled it (method `auto`).
    ClarabelFallback,
}

impl Recovery {
    /// Every recovery step, in the order of [`Recovery::index`].
    pub const ALL: [Recovery; 4] = [
        Recovery::ReducedRows,
        Recovery::AltSettings,
        Recovery::ExactMethod,
        Recovery::ClarabelFallback,
    ];

    /// Name used in summaries.
    pub fn name(self) -> &'static str {
        match self {
            Recovery::ReducedRows => "reduced_rows",
            Recovery::AltSettings => "alt_settings",
            Recovery::ExactMethod => "exact_method",
            Recovery::ClarabelFallback => "clarabel_fallback",
        }
    }

    /// What the step did, in words for a summary line.
    pub fn description(self) -> &'static str {
        match self {
            Recovery::ReducedRows => "re-solved by clarabel without the bounds far from active",
            Recovery::AltSettings => "re-solved by clarabel with conservative settings",
            Recovery::ExactMethod => "settled by the exact method after clarabel failed",
            Recovery::ClarabelFallback => {
                "settled by clarabel where the exact method could not certify them"
            }
        }
    }

    /// Position in [`Recovery::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The outcome of one tension distribution.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Tensions found and verified: `W t = w` and the bounds hold within tolerance.
    Feasible,
    /// No tensions within the limits produce the wrench; a certificate was verified.
    Infeasible,
    /// Neither could be established; the reason says what was tried.
    SolverError(String),
}

/// A solve's outcome and, when the first attempt did not settle it, what did.
#[derive(Debug, Clone, PartialEq)]
pub struct Solve {
    /// The verdict.
    pub outcome: Outcome,
    /// The recovery step that reached the verdict, if any.
    pub recovered_by: Option<Recovery>,
}

/// Relative rounding allowed in `W t` beyond the tolerance on `|w|`: a sum of n
/// products carries about `n eps` of its terms' magnitudes, far below this.
pub const ROUNDING: f64 = 1e-12;

/// The scale of a distribution problem's own numbers: the largest of `|w|_inf`,
/// `|t|_inf` and the bound magnitudes a tension cannot avoid (a positive `t_min`, a
/// negative `t_max`). An upper limit that `t` does not reach is no scale of the
/// problem: tolerances taken from it let a `tension_max` of 1e11 N accept tensions
/// 10 N off a wrench of 14 N.
pub fn problem_scale(w: &Vector6<f64>, limits: &TensionLimits, t: &[f64]) -> f64 {
    let t_inf = t.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    w.amax()
        .max(t_inf)
        .max(limits.min.max(0.0))
        .max((-limits.max).max(0.0))
}

/// Whether `|W t - w|_inf <= tol |w|_inf + ROUNDING max_i sum_j |W_ij t_j|`: the
/// equality within `tol` of the wrench, up to the rounding of the products.
fn balances(w_mat: &DMatrix<f64>, w: &Vector6<f64>, t: &[f64], tol: f64) -> bool {
    // NB: over the column-major storage, one column per cable: this check runs for
    // every solve, and indexing by (row, column) costs it a bounds check per entry.
    debug_assert_eq!(w_mat.nrows(), 6);
    let mut r = [-w[0], -w[1], -w[2], -w[3], -w[4], -w[5]];
    for (col, tj) in w_mat.as_slice().chunks_exact(6).zip(t.iter()) {
        for (ri, a) in r.iter_mut().zip(col) {
            *ri += a * tj;
        }
    }
    let r_inf = r.iter().fold(0.0f64, |m, ri| m.max(ri.abs()));
    // NB: `<=` lets w = 0 with t = 0 pass; a NaN fails. The rounding allowance is
    // computed only where it can matter (tensions far above the wrench).
    let within = tol * w.amax();
    if r_inf <= within {
        return true;
    }
    let mut mag = [0.0f64; 6];
    for (col, tj) in w_mat.as_slice().chunks_exact(6).zip(t.iter()) {
        for (mi, a) in mag.iter_mut().zip(col) {
            *mi += (a * tj).abs();
        }
    }
    r_inf <= within + ROUNDING * mag.iter().fold(0.0f64, |m, x| m.max(*x))
}

/// Checks a feasible candidate `t` and puts it into the form it is reported in.
///
/// Every bound may be missed by at most `tol * s`, with `s` the problem's own scale
/// (see [`problem_scale`]); `t` is then clamped into the bounds, and tensions within
/// `1e-9 |w|_inf` of a bound are snapped onto it (an active bound reads as the bound,
/// not as solver residue; the snap moves `W t` by far less than the tolerance). The
/// tensions so written must give `|W t - w|_inf <= tol |w|_inf` (up to rounding, see
/// [`ROUNDING`]): the answer passes the check as it is reported, not as the solver
/// left it.
pub fn verify_feasible(
    w_mat: &DMatrix<f64>,
    w: &Vector6<f64>,
    limits: &TensionLimits,
    t: &mut [f64],
    tol: f64,
) -> bool {
    if t.iter().any(|x| !x.is_finite()) {
        return false;
    }
    let bound_tol = tol * problem_scale(w, limits, t);
    if t.iter()
        .any(|&x| x < limits.min - bound_tol || x > limits.max + bound_tol)
    {
        return false;
    }
    let snap = 1e-9 * w.amax();
    for x in t.iter_mut() {
        *x = x.clamp(limits.min, limits.max);
        if *x - limits.min < snap {
            *x = limits.min;
        } else if limits.max - *x < snap {
            *x = limits.max;
        }
    }
    balances(w_mat, w, t, tol)
}

/// Verifies a Farkas certificate of infeasibility for
/// `{t : W t = w, t_min <= t <= t_max}`: a vector `y` (multipliers of the equalities)
/// such that `y.w` lies outside the range of `y.(W t)` over the box of bounds.
///
/// With `v = W^T y`, every `t` in the box has
/// `sum_j min(v_j t_min, v_j t_max) <= y.(W t) <= sum_j max(v_j t_min, v_j t_max)`,
/// so `y.w` below the first sum (or above the second) proves that no `t` in the box
/// gives `W t = w`. This is exact for a box: the best bound multipliers for a given
/// `y` are implied, so the solver's own (less accurate) ones are not needed. Both
/// signs of `y` are tried.
pub fn verify_infeasible(
    w_mat: &DMatrix<f64>,
    w: &Vector6<f64>,
    limits: &TensionLimits,
    y: &[f64],
) -> bool {
    if y.len() != 6 || y.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let n = w_mat.ncols();
    let yw: f64 = (0..6).map(|i| y[i] * w[i]).sum();
    let yw_mag: f64 = (0..6).map(|i| (y[i] * w[i]).abs()).sum();
    // NB: each side's margin scales with the terms of its own sum: a cable with
    // v_j < 0 adds exactly 0 (t_min = 0) to `high` whatever t_max is, so a t_max of
    // 1e15 must not widen the margin of a proof that never uses it.
    let (mut low, mut high) = (0.0, 0.0);
    let (mut low_mag, mut high_mag) = (0.0, 0.0);
    for j in 0..n {
        let v: f64 = (0..6).map(|i| w_mat[(i, j)] * y[i]).sum();
        let (a, b) = (v * limits.min, v * limits.max);
        low += a.min(b);
        high += a.max(b);
        low_mag += a.min(b).abs();
        high_mag += a.max(b).abs();
    }
    // NB: demand a margin far above the rounding of these sums.
    let (low_margin, high_margin) = (1e-9 * (yw_mag + low_mag), 1e-9 * (yw_mag + high_mag));
    (yw < low - low_margin && low_margin > 0.0) || (yw > high + high_margin && high_margin > 0.0)
}

/// Polishes an interior-point answer into the exact optimum by a short active-set
/// iteration that starts from the bounds active at `t` (within `1e-6` of the problem's
/// scale, [`problem_scale`]):
/// with those bounds held, the other tensions of least norm are `t_F = W_F^T mu` with
/// `W_F W_F^T mu = w - W_A t_A`; a held bound whose multiplier has the wrong sign is
/// released, a free tension outside its bounds is held, and so on. The result is
/// accepted only when the KKT conditions hold (free tensions within bounds, multipliers
/// of held bounds of the right sign), which makes it the unique optimum; otherwise `t`
/// is left as it was. Returns whether it was polished.
///
/// Interior-point solvers stop short of active bounds and do not resolve bounds that
/// are nearly active: at tolerances of 1e-10, clarabel's tensions were off by up to
/// 2e-3 N (3e-5 relative) on random cases, more than two correct solvers may differ.
pub fn polish(
    w_mat: &DMatrix<f64>,
    w: &Vector6<f64>,
    limits: &TensionLimits,
    t: &mut [f64],
) -> bool {
    const MAX_CABLES: usize = 64;
    let n = t.len();
    if n > MAX_CABLES || n != w_mat.ncols() {
        return false;
    }
    // NB: the problem's own scale, not t_max: with t_max = 1e15 N, 1e-6 t_max would
    // hold every tension of a 14 N wrench at a bound.
    let scale = problem_scale(w, limits, t);
    let near = 1e-6 * scale;
    // NB: multipliers and bound violations below this are rounding, not a wrong set.
    let eps = 1e-9 * scale;
    // held[j]: -1 at t_min, +1 at t_max, 0 free.
    let mut held = [0i8; MAX_CABLES];
    for (h, &tj) in held.iter_mut().zip(t.iter()) {
        if tj - limits.min < near {
            *h = -1;
        } else if limits.max - tj < near {
            *h = 1;
        }
    }
    let bound = |h: i8| if h < 0 { limits.min } else { limits.max };
    let mut wt_mu = [0.0f64; MAX_CABLES];
    for _ in 0..2 * n + 2 {
        let free = held[..n].iter().filter(|&&h| h == 0).count();
        if free < 6 {
            return false;
        }
        let mut rhs = *w;
        let mut gram = nalgebra::Matrix6::<f64>::zeros();
        for (j, &h) in held[..n].iter().enumerate() {
            let c = w_mat.fixed_view::<6, 1>(0, j);
            if h == 0 {
                gram += c * c.transpose();
            } else {
                rhs -= c * bound(h);
            }
        }
        let Some(chol) = gram.cholesky() else {
            return false;
        };
        let mu = chol.solve(&rhs);
        // The worst KKT violation: (size, cable, new state).
        let mut worst: Option<(f64, usize, i8)> = None;
        for j in 0..n {
            let v = w_mat.fixed_view::<6, 1>(0, j).dot(&mu);
            wt_mu[j] = v;
            // NB: stationarity t = W^T mu + lambda_lo - lambda_up with lambda >= 0.
            let (violation, next) = match held[j] {
                0 if v < limits.min => (limits.min - v, -1),
                0 if v > limits.max => (v - limits.max, 1),
                -1 => (v - limits.min, 0),
                1 => (limits.max - v, 0),
                _ => (0.0, 0),
            };
            if violation > eps && worst.is_none_or(|w| violation > w.0) {
                worst = Some((violation, j, next));
            }
        }
        match worst {
            Some((_, j, next)) => held[j] = next,
            None => {
                for j in 0..n {
                    t[j] = match held[j] {
                        0 => wt_mu[j].clamp(limits.min, limits.max),
                        h => bound(h),
                    };
                }
                return true;
            }
        }
    }
    false
}

/// How far `solve_without_upper_limit` relaxes `t_max` when it proves infeasibility.
pub const RELAXED_LIMIT_FACTOR: f64 = 10.0;

/// Solves tension distributions for one robot; holds per-thread buffers.
pub struct TensionDistributor {
    limits: TensionLimits,
    settings: SolverSettings,
    clarabel: ClarabelQp,
    exact: NullspaceSolver,
    t_min: Vec<f64>,
    t_max: Vec<f64>,
    /// The padded problem, when only some rows are balanced.
    reduced: Option<Box<reduced::Reduced>>,
}

impl TensionDistributor {
    /// A distributor for `n` cables with the given limits and settings.
    pub fn new(n: usize, limits: TensionLimits, settings: SolverSettings) -> Self {
        TensionDistributor {
            limits,
            clarabel: ClarabelQp::new(n),
            exact: NullspaceSolver::new(n),
            t_min: vec![limits.min; n],
            t_max: vec![limits.max; n],
            settings,
            reduced: None,
        }
    }

    /// Balances only the rows `kept` (increasing indices into `(fx, fy, fz, mx, my, mz)`,
    /// as [`crate::motion::MotionPattern::rows`] gives them) of every wrench; the others
    /// are neither balanced nor required. Verdicts stay certified (see the `reduced`
    /// module).
    pub fn with_rows(mut self, kept: &[usize]) -> Self {
        let n = self.t_min.len();
        let (limits, settings) = (self.limits, self.settings.clone());
        self.reduced = reduced::Reduced::new(n, kept, |m| {
            TensionDistributor::new(m, limits, settings.clone())
        })
        .map(Box::new);
        self
    }

    /// The tension limits.
    pub fn limits(&self) -> &TensionLimits {
        &self.limits
    }

    /// Distributes the wrench `w` over the cables of structure matrix `w_mat` (6 x n);
    /// on a feasible outcome `t` holds the tensions.
    ///
    /// Twelve cables pulling along `+-` each axis of the wrench space: the least-norm
    /// tensions within `t >= 0` pull only on the side of each component.
    ///
    /// ```
    /// use cdpr_wfw::distribution::{Outcome, SolverSettings, TensionDistributor, TensionLimits};
    /// use nalgebra::{DMatrix, Vector6};
    ///
    /// let mut w_mat = DMatrix::zeros(6, 12);
    /// for i in 0..6 {
    ///     w_mat[(i, i)] = 1.0;
    ///     w_mat[(i, 6 + i)] = -1.0;
    /// }
    /// let w = Vector6::new(1.0, -2.0, 3.0, 0.0, 0.5, 0.0);
    /// let limits = TensionLimits { min: 0.0, max: 100.0 };
    /// let mut d = TensionDistributor::new(12, limits, SolverSettings::default());
    /// let mut t = vec![0.0; 12];
    /// assert_eq!(d.solve(&w_mat, &w, &mut t).outcome, Outcome::Feasible);
    /// let expected = [1.0, 0.0, 3.0, 0.0, 0.5, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0];
    /// for (ti, ei) in t.iter().zip(expected) {
    ///     assert!((ti - ei).abs() < 1e-9, "{t:?}");
    /// }
    /// // A component beyond the limit on its side cannot be balanced.
    /// let too_much = Vector6::new(150.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    /// assert_eq!(d.solve(&w_mat, &too_much, &mut t).outcome, Outcome::Infeasible);
    /// ```
    pub fn solve(&mut self, w_mat: &DMatrix<f64>, w: &Vector6<f64>, t: &mut [f64]) -> Solve {
        if let Some(r) = self.reduced.as_mut() {
            return r.solve(w_mat, w, t);
        }
        let settled = |outcome| Solve {
            outcome,
            recovered_by: None,
        };
        match self.settings.method {
            SolverMethod::Clarabel => {
                let s = self
                    .clarabel
                    .solve(w_mat, w, &self.limits, &self.settings, t);
                let Outcome::SolverError(msg) = &s.outcome else {
                    return s;
                };
                match self.exact(w_mat, w, t) {
                    Ok(outcome) => Solve {
                        outcome,
                        recovered_by: Some(Recovery::ExactMethod),
                    },
                    Err(why) => {
                        settled(Outcome::SolverError(format!("{msg}; exact method: {why}")))
                    }
                }
            }
            SolverMethod::Nullspace => match self.exact(w_mat, w, t) {
                Ok(outcome) => settled(outcome),
                Err(why) => settled(Outcome::SolverError(format!("exact method: {why}"))),
            },
            SolverMethod::Auto => match self.exact(w_mat, w, t) {
                Ok(outcome) => settled(outcome),
                Err(why) => {
                    let s = self
                        .clarabel
                        .solve(w_mat, w, &self.limits, &self.settings, t);
                    match s.outcome {
                        Outcome::SolverError(msg) => {
                            settled(Outcome::SolverError(format!("exact method: {why}; {msg}")))
                        }
                        outcome => Solve {
                            outcome,
                            recovered_by: Some(Recovery::ClarabelFallback),
                        },
                    }
                }
            },
        }
    }

    /// The exact null-space method, its verdict checked here like any other solver's
    /// (residual and bounds; the certificate's `y`). `Err` says why there is none.
    fn exact(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        t: &mut [f64],
    ) -> std::result::Result<Outcome, &'static str> {
        let limits = self.limits;
        self.exact_within(w_mat, w, &limits, t)
    }

    /// [`Self::exact`] within other limits.
    fn exact_within(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        limits: &TensionLimits,
        t: &mut [f64],
    ) -> std::result::Result<Outcome, &'static str> {
        let w6: [f64; 6] = [w[0], w[1], w[2], w[3], w[4], w[5]];
        self.t_min.fill(limits.min);
        self.t_max.fill(limits.max);
        match self
            .exact
            .solve(w_mat.as_slice(), &w6, &self.t_min, &self.t_max)
        {
            NullspaceOutcome::Feasible => {
                t.copy_from_slice(self.exact.tensions());
                if verify_feasible(w_mat, w, limits, t, self.settings.verify_tol) {
                    Ok(Outcome::Feasible)
                } else {
                    Err("solution failed the independent check")
                }
            }
            NullspaceOutcome::Infeasible => {
                let (y, _, _) = self.exact.farkas_certificate();
                if verify_infeasible(w_mat, w, limits, y) {
                    Ok(Outcome::Infeasible)
                } else {
                    Err("certificate failed the independent check")
                }
            }
            NullspaceOutcome::Uncertified(why) => Err(why),
        }
    }

    /// Solves with the upper tension limit relaxed to `RELAXED_LIMIT_FACTOR * t_max`,
    /// to explain an infeasible point: `Feasible` means only `tension_max` stands in the
    /// way; `Infeasible` proves that no tensions in `[t_min, RELAXED_LIMIT_FACTOR t_max]`
    /// balance the wrench (no cable could hold the platform there). One definition for
    /// every method: `clarabel` asks clarabel, the others the exact method first.
    pub fn solve_without_upper_limit(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        t: &mut [f64],
    ) -> Solve {
        if let Some(r) = self.reduced.as_mut() {
            return r.solve_without_upper_limit(w_mat, w, t);
        }
        let wide = TensionLimits {
            min: self.limits.min,
            max: RELAXED_LIMIT_FACTOR * self.limits.max,
        };
        if self.settings.method != SolverMethod::Clarabel {
            if let Ok(outcome) = self.exact_within(w_mat, w, &wide, t) {
                return Solve {
                    outcome,
                    recovered_by: None,
                };
            }
        }
        self.clarabel.solve(w_mat, w, &wide, &self.settings, t)
    }
}

#[cfg(test)]
mod tests;
