//! The tension QP in clarabel's conic form, and the recovery chain for the points
//! clarabel does not settle on the first attempt.
//!
//! Clarabel solves `min 1/2 x'Px + q'x  s.t.  A x + s = b, s in K`. Here `x = t`,
//! `P = I`, `q = 0`, and the rows of `A` are `W` (zero cone: `W t = w`), then `I`
//! (`t <= t_max`) and `-I` (`-t <= -t_min`) in the non-negative cone.

use super::{
    polish, verify_feasible, verify_infeasible, Outcome, Recovery, Solve, SolverSettings,
    TensionLimits,
};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, Vector6};

/// The power of two nearest the scale of `w` and of the bounds no tension can avoid
/// (a positive `t_min`, a negative `t_max`); 1 for a zero problem. Dividing by it is
/// exact, and the certificate `y` of the scaled problem is one of the original.
fn problem_scale_pow2(w: &Vector6<f64>, limits: &TensionLimits) -> f64 {
    let s = w
        .amax()
        .max(limits.min.max(0.0))
        .max((-limits.max).max(0.0));
    if !(s.is_finite() && s > 0.0) {
        return 1.0;
    }
    // NB: clamped so that 1 / s stays a normal number.
    2f64.powi((s.log2().round() as i32).clamp(-1000, 1000))
}

/// Which bound rows a formulation keeps.
#[derive(Clone)]
struct Rows {
    upper: Vec<bool>,
    lower: Vec<bool>,
}

impl Rows {
    fn all(n: usize) -> Self {
        Rows {
            upper: vec![true; n],
            lower: vec![true; n],
        }
    }
}

/// The result of one clarabel run: status, last iterate, equality multipliers.
struct Attempt {
    status: SolverStatus,
    x: Vec<f64>,
    y: Vec<f64>,
}

/// The clarabel formulation of the tension QP. The primary formulation (every bound
/// row, the configured settings) keeps one solver and updates its data for each solve.
pub struct ClarabelQp {
    n: usize,
    p: CscMatrix<f64>,
    q: Vec<f64>,
    primary: Option<DefaultSolver<f64>>,
}

impl ClarabelQp {
    /// A formulation for `n` cables.
    pub fn new(n: usize) -> Self {
        ClarabelQp {
            n,
            p: CscMatrix::identity(n),
            q: vec![0.0; n],
            primary: None,
        }
    }

    fn settings(s: &SolverSettings, conservative: bool) -> DefaultSettings<f64> {
        let mut d = DefaultSettings::<f64> {
            // NB: clarabel prints by default, which also costs about half the time.
            verbose: false,
            tol_feas: s.tol_feas,
            tol_gap_abs: s.tol_gap_abs,
            tol_gap_rel: s.tol_gap_rel,
            max_iter: s.max_iter,
            max_threads: 1,
            ..DefaultSettings::default()
        };
        if conservative {
            d.max_iter = s.max_iter.max(500);
            d.max_step_fraction = 0.999;
        }
        d
    }

    fn run(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        limits: &TensionLimits,
        rows: &Rows,
        settings: DefaultSettings<f64>,
        reuse: bool,
    ) -> Attempt {
        let n = self.n;
        let n_up = rows.upper.iter().filter(|&&k| k).count();
        let n_lo = rows.lower.iter().filter(|&&k| k).count();
        let m = 6 + n_up + n_lo;
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::with_capacity(8 * n);
        let mut nzval = Vec::with_capacity(8 * n);
        // NB: clarabel solves for t / s, s the power of two nearest the problem's scale
        // (exact scaling): its gap and residual criteria are absolute below 1, so a
        // 1e-8 kg platform's optimum would be settled to 1e-8 N, a thousand times its
        // wrench.
        let s = problem_scale_pow2(w, limits);
        let inv = 1.0 / s;
        let mut b = Vec::with_capacity(m);
        b.extend(w.iter().map(|x| x * inv));
        let (mut up_row, mut lo_row) = (6, 6 + n_up);
        let mut up_index = vec![usize::MAX; n];
        let mut lo_index = vec![usize::MAX; n];
        for j in 0..n {
            if rows.upper[j] {
                up_index[j] = up_row;
                up_row += 1;
            }
            if rows.lower[j] {
                lo_index[j] = lo_row;
                lo_row += 1;
            }
        }
        for j in 0..n {
            colptr.push(rowval.len());
            for i in 0..6 {
                rowval.push(i);
                nzval.push(w_mat[(i, j)]);
            }
            if rows.upper[j] {
                rowval.push(up_index[j]);
                nzval.push(1.0);
            }
            if rows.lower[j] {
                rowval.push(lo_index[j]);
                nzval.push(-1.0);
            }
        }
        colptr.push(rowval.len());
        b.extend((0..n).filter(|&j| rows.upper[j]).map(|_| limits.max * inv));
        b.extend((0..n).filter(|&j| rows.lower[j]).map(|_| -limits.min * inv));
        let failed = |status| Attempt {
            status,
            x: vec![f64::NAN; n],
            y: vec![0.0; 6],
        };
        // NB: a reused solver keeps the equilibration of the data it was built with,
        // which made a point's answer depend on the first point its thread saw (the
        // last digits wherever the polish cannot finish, as for a rank-deficient W).
        // The reused solver is therefore built without equilibration: its state after
        // an update is this point's data alone, and a fresh build gives the same bits.
        // (The data is well scaled anyway: unit columns, identity bound rows, and b
        // divided by the problem's scale.) The recovery chain builds afresh.
        if reuse {
            if let Some(solver) = self.primary.as_mut() {
                if solver.update_A(&nzval).is_ok() && solver.update_b(&b).is_ok() {
                    solver.solve();
                    let sol = &solver.solution;
                    return Attempt {
                        status: sol.status,
                        x: sol.x.iter().map(|x| x * s).collect(),
                        y: sol.z[..6].to_vec(),
                    };
                }
                self.primary = None;
            }
        }
        let a = CscMatrix::new(m, n, colptr, rowval, nzval);
        let mut cones = vec![SupportedConeT::ZeroConeT(6)];
        if n_up + n_lo > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_up + n_lo));
        }
        let mut settings = settings;
        if reuse {
            // NB: data updates are refused while presolve is on.
            settings.presolve_enable = false;
            settings.equilibrate_enable = false;
        }
        let mut solver = match DefaultSolver::new(&self.p, &self.q, &a, &b, &cones, settings) {
            Ok(s) => s,
            Err(_) => return failed(SolverStatus::NumericalError),
        };
        solver.solve();
        let attempt = {
            let sol = &solver.solution;
            Attempt {
                status: sol.status,
                x: sol.x.iter().map(|x| x * s).collect(),
                y: sol.z[..6].to_vec(),
            }
        };
        if reuse {
            self.primary = Some(solver);
        }
        attempt
    }

    /// Reads a verdict off an attempt: a verified solution or a verified certificate.
    fn verdict(
        a: &Attempt,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        limits: &TensionLimits,
        verify_tol: f64,
        t: &mut [f64],
    ) -> Option<Outcome> {
        match a.status {
            SolverStatus::Solved => {
                t.copy_from_slice(&a.x);
                polish(w_mat, w, limits, t);
                verify_feasible(w_mat, w, limits, t, verify_tol).then_some(Outcome::Feasible)
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                verify_infeasible(w_mat, w, limits, &a.y).then_some(Outcome::Infeasible)
            }
            _ => None,
        }
    }

    /// Solves the full QP, recovering from unsettled statuses (see [`Recovery`]).
    pub fn solve(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        limits: &TensionLimits,
        settings: &SolverSettings,
        t: &mut [f64],
    ) -> Solve {
        let full = Rows::all(self.n);
        let first = self.run(
            w_mat,
            w,
            limits,
            &full,
            Self::settings(settings, false),
            true,
        );
        if let Some(outcome) = Self::verdict(&first, w_mat, w, limits, settings.verify_tol, t) {
            return Solve {
                outcome,
                recovered_by: None,
            };
        }

        // Recovery 1: drop the bound rows far from active at the last iterate. The reduced
        // problem is a relaxation: its optimum, if it satisfies every bound, is the full
        // problem's optimum; its (verified) infeasibility is the full problem's.
        let reduced = self.solve_reduced(w_mat, w, limits, settings, &first.x, t);
        if let Some(outcome) = reduced.0 {
            return Solve {
                outcome,
                recovered_by: Some(Recovery::ReducedRows),
            };
        }

        // Recovery 2: the full problem with conservative steps and more iterations.
        let alt = self.run(
            w_mat,
            w,
            limits,
            &full,
            Self::settings(settings, true),
            false,
        );
        if let Some(outcome) = Self::verdict(&alt, w_mat, w, limits, settings.verify_tol, t) {
            return Solve {
                outcome,
                recovered_by: Some(Recovery::AltSettings),
            };
        }
        Solve {
            outcome: Outcome::SolverError(format!(
                "clarabel {:?}; without far bounds {:?}; conservative settings {:?}",
                first.status, reduced.1, alt.status
            )),
            recovered_by: None,
        }
    }

    fn solve_reduced(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        limits: &TensionLimits,
        settings: &SolverSettings,
        iterate: &[f64],
        t: &mut [f64],
    ) -> (Option<Outcome>, SolverStatus) {
        let n = self.n;
        // NB: "far" is a quarter of the tension range from a bound; rows found violated
        // by the relaxed optimum are added back, so the margin only affects speed.
        let margin = 0.25 * (limits.max - limits.min);
        let finite = iterate.iter().all(|x| x.is_finite());
        let mut rows = Rows {
            upper: (0..n)
                .map(|j| !finite || iterate[j] > limits.max - margin)
                .collect(),
            lower: (0..n)
                .map(|j| !finite || iterate[j] < limits.min + margin)
                .collect(),
        };
        let mut status = SolverStatus::Unsolved;
        for _ in 0..4 {
            let a = self.run(
                w_mat,
                w,
                limits,
                &rows,
                Self::settings(settings, false),
                false,
            );
            status = a.status;
            match a.status {
                SolverStatus::Solved => {
                    t.copy_from_slice(&a.x);
                    let tol = settings.verify_tol;
                    let mut violated = false;
                    for (j, &tj) in t.iter().enumerate() {
                        if !rows.upper[j] && tj > limits.max {
                            rows.upper[j] = true;
                            violated = true;
                        }
                        if !rows.lower[j] && tj < limits.min {
                            rows.lower[j] = true;
                            violated = true;
                        }
                    }
                    if violated {
                        continue;
                    }
                    polish(w_mat, w, limits, t);
                    return (
                        verify_feasible(w_mat, w, limits, t, tol).then_some(Outcome::Feasible),
                        status,
                    );
                }
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                    let ok = verify_infeasible(w_mat, w, limits, &a.y);
                    return (ok.then_some(Outcome::Infeasible), status);
                }
                _ => return (None, status),
            }
        }
        (None, status)
    }
}
