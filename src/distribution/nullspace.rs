//! Exact tension distribution by null-space reduction (docs/model.md section 5).
//!
//! Solves `minimise sum t_i^2  s.t.  W t = w,  t_min <= t <= t_max` for a 6 x n
//! structure matrix `W` of full rank. With a pivoted Householder QR of `W^T`, every
//! solution is `t = t_p + N z`, where `t_p = W^+ w` and `N` is an orthonormal basis of
//! the null space of `W`; since `t_p` is orthogonal to `null(W)`, the problem becomes
//! the point of the polytope `{z : t_min - t_p <= N z <= t_max - t_p}` nearest the
//! origin, which a dual active-set method (Goldfarb-Idnani with identity Hessian)
//! solves exactly in finitely many steps for any null-space dimension `r = n - 6`.
//! Every answer is certified in the original tension coordinates: a feasible result by
//! its equality residual, its bounds and its KKT multipliers; an infeasible one by a
//! Farkas certificate. Anything that cannot be certified is reported as
//! [`NullspaceOutcome::Uncertified`] so that the caller can fall back to a general
//! solver.

// NB: index loops mirror the linear algebra (row i, column j) and keep bounds checks
// cheap to reason about; iterator chains would obscure the formulas.
// NB: acceptance tests are written `!(x <= tol)` on purpose, so that a NaN fails them.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

/// Plain maximum. NB: callers only pass finite values or re-check with NaN-safe
/// comparisons, so the NaN handling of `f64::max` is not needed in the hot loops.
#[inline(always)]
fn fmax(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[inline(always)]
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Result of one tension distribution solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NullspaceOutcome {
    /// The optimal tension distribution was found and certified (equality, bounds, KKT).
    Feasible,
    /// No tension distribution exists; a Farkas certificate was verified.
    Infeasible,
    /// Neither outcome could be certified; the reason is a short static string.
    Uncertified(&'static str),
}

/// Rank tolerance: `|R_kk| <= RANK_TOL * |R_00|` declares the structure matrix rank
/// deficient.
// NB: with column pivoting |R_kk| is non-increasing, so the ratio estimates 1/cond(W);
// beyond 1e10 the null-space basis loses too many digits to certify at 1e-9 anyway.
const RANK_TOL: f64 = 1e-10;
/// Rows of the null-space basis shorter than this are treated as constant constraints.
// NB: a row of an orthonormal basis has norm <= 1; a cable whose tension is fixed by
// the wrench alone gives a row of norm ~1e-16 from rounding. Using it as a constraint
// normal would only feed noise to the active set, so such a bound is checked at its
// z-independent value instead.
const TINY_ROW: f64 = 1e-12;
/// Linear-dependence tolerance of a new active constraint (sine of its angle to the
/// span of the active normals).
// NB: a smaller sine would make the full primal step -s/|d|^2 explode; treating such a
// constraint as dependent is always safe because the result is certified afterwards.
const DEP_TOL: f64 = 1e-10;
/// Violation accepted by the active-set loop, relative to the problem's scale (the
/// tensions, see `solve_core`).
// NB: far below the 1e-9 certification tolerance, so that the final clamp onto the
// bounds changes `W t` by much less than what the equality check allows.
const VIOL_TOL: f64 = 1e-12;
/// Relative tolerance of every certification check.
// NB: every check is relative to the problem's own numbers (the wrench, the tensions
// found, the bounds they meet), never to a bound no tension reaches: a t_max of 1e15
// N made 1e-12 t_max a kilonewton.
const CERT_TOL: f64 = 1e-9;

/// Reusable per-thread workspace for the exact tension distribution: no heap
/// allocation per solve after [`NullspaceSolver::new`].
#[derive(Debug, Clone)]
pub struct NullspaceSolver {
    n: usize,
    /// `W^T` (n x 6, column-major), overwritten by its Householder QR: the vectors below
    /// the diagonal (with their first entry on it), `R` above it.
    qr: Vec<f64>,
    rdiag: [f64; 6],
    /// `1 / R_kk`. NB: substitutions multiply by it, keeping divisions off their chain.
    rinv: [f64; 6],
    beta: [f64; 6],
    /// Column permutation of the QR: column k of `W^T P` is row `perm[k]` of `W`.
    perm: [usize; 6],
    /// Minimum-norm particular solution `W^+ w`.
    tp: Vec<f64>,
    /// Rows of the null-space basis (n x r, row-major) and their squared norms.
    urow: Vec<f64>,
    nnorm: Vec<f64>,
    /// Bounds on `n_i . z`: `t_min - t_p` and `t_max - t_p`.
    zlo: Vec<f64>,
    zhi: Vec<f64>,
    z: Vec<f64>,
    /// Active set: constraint indices (2i upper, 2i+1 lower bound of cable i), dual
    /// multipliers, and the QR `N_A = Q_a R_a` of the active normals.
    act: Vec<usize>,
    nact: usize,
    is_act: Vec<bool>,
    uact: Vec<f64>,
    qa: Vec<f64>,
    ra: Vec<f64>,
    rainv: Vec<f64>,
    cp: Vec<f64>,
    dir: Vec<f64>,
    proj: Vec<f64>,
    rdir: Vec<f64>,
    /// n-vector scratch and an n x (1 + r) block for `t_p` and `N`.
    work: Vec<f64>,
    blk: Vec<f64>,
    t: Vec<f64>,
    lam_lo: Vec<f64>,
    lam_up: Vec<f64>,
    mu: [f64; 6],
    a_lo: Vec<f64>,
    a_up: Vec<f64>,
    y: [f64; 6],
}

/// What the active-set loop ended with.
enum ActiveSet {
    Optimal,
    /// Infeasible: constraint `p` is a non-negative combination of the active ones with
    /// the opposite sign (weights in `rdir`).
    Infeasible(usize),
    Failed(&'static str),
}

impl NullspaceSolver {
    /// Allocates the workspace for structure matrices with `n` cables (columns).
    pub fn new(n: usize) -> Self {
        let r = n.saturating_sub(6);
        NullspaceSolver {
            n,
            qr: vec![0.0; 6 * n],
            rdiag: [0.0; 6],
            rinv: [0.0; 6],
            beta: [0.0; 6],
            perm: [0, 1, 2, 3, 4, 5],
            tp: vec![0.0; n],
            urow: vec![0.0; n * r],
            nnorm: vec![0.0; n],
            zlo: vec![0.0; n],
            zhi: vec![0.0; n],
            z: vec![0.0; r],
            act: vec![0; r],
            nact: 0,
            is_act: vec![false; 2 * n],
            uact: vec![0.0; r],
            qa: vec![0.0; r * r],
            ra: vec![0.0; r * r],
            rainv: vec![0.0; r],
            cp: vec![0.0; r],
            dir: vec![0.0; r],
            proj: vec![0.0; r],
            rdir: vec![0.0; r],
            work: vec![0.0; n],
            blk: vec![0.0; n * (1 + r)],
            t: vec![0.0; n],
            lam_lo: vec![0.0; n],
            lam_up: vec![0.0; n],
            mu: [0.0; 6],
            a_lo: vec![0.0; n],
            a_up: vec![0.0; n],
            y: [0.0; 6],
        }
    }

    /// Number of cables this workspace was made for.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The tensions of the last [`NullspaceOutcome::Feasible`] solve (length n); only
    /// meaningful directly after a solve that returned `Feasible`.
    pub fn tensions(&self) -> &[f64] {
        &self.t
    }

    /// KKT multipliers of the last `Feasible` solve for the problem scaled as
    /// `minimise 1/2 sum t_i^2`: `(mu, lambda_lo, lambda_up)` with
    /// `t = W^T mu + lambda_lo - lambda_up`, `lambda >= 0`, each non-zero only on an
    /// active bound.
    pub fn kkt_multipliers(&self) -> (&[f64; 6], &[f64], &[f64]) {
        (&self.mu, &self.lam_lo, &self.lam_up)
    }

    /// Farkas certificate of the last `Infeasible` solve: `(y, a_lo, a_up)` with
    /// `a_lo, a_up >= 0`, `W^T y = a_up - a_lo` and
    /// `y.w - a_up.t_max + a_lo.t_min > 0`, normalised to `sum(a_lo + a_up) = 1`.
    pub fn farkas_certificate(&self) -> (&[f64; 6], &[f64], &[f64]) {
        (&self.y, &self.a_lo, &self.a_up)
    }

    /// Solves the tension distribution for the 6 x n structure matrix `w_mat`
    /// (column-major, as nalgebra's `DMatrix::as_slice` gives it, length 6n), the
    /// required wrench `w` and the tension bounds `t_min`, `t_max` (length n each).
    pub fn solve(
        &mut self,
        w_mat: &[f64],
        w: &[f64; 6],
        t_min: &[f64],
        t_max: &[f64],
    ) -> NullspaceOutcome {
        // NB: the common cable counts get their own copy of the solver with n known
        // at compile time, so that the short inner loops unroll (about a quarter
        // faster for n = 8); any other n takes the generic copy.
        match self.n {
            7 => self.solve_core(7, w_mat, w, t_min, t_max),
            8 => self.solve_core(8, w_mat, w, t_min, t_max),
            9 => self.solve_core(9, w_mat, w, t_min, t_max),
            10 => self.solve_core(10, w_mat, w, t_min, t_max),
            12 => self.solve_core(12, w_mat, w, t_min, t_max),
            n => self.solve_core(n, w_mat, w, t_min, t_max),
        }
    }

    #[inline(always)]
    fn solve_core(
        &mut self,
        n: usize,
        w_mat: &[f64],
        w: &[f64; 6],
        t_min: &[f64],
        t_max: &[f64],
    ) -> NullspaceOutcome {
        if w_mat.len() != 6 * n || t_min.len() != n || t_max.len() != n {
            return NullspaceOutcome::Uncertified("dimension mismatch");
        }
        if n < 6 {
            return NullspaceOutcome::Uncertified("rank-deficient structure matrix");
        }
        // NB: a non-short-circuit fold vectorises; the inputs are tiny anyway.
        let nonfinite = |v: &[f64]| v.iter().fold(false, |b, x| b | !x.is_finite());
        let bad = nonfinite(w_mat) | nonfinite(w) | nonfinite(t_min) | nonfinite(t_max);
        if bad {
            return NullspaceOutcome::Uncertified("non-finite input");
        }
        let mut bscale: f64 = 1.0;
        for i in 0..n {
            bscale = fmax(fmax(bscale, t_min[i].abs()), t_max[i].abs());
        }
        // A crossed bound pair is infeasible by itself (y = 0, a_lo_i = a_up_i = 1/2,
        // gap (t_min_i - t_max_i) / 2, exact). NB: the factor 2 makes the gap clear the
        // same margin as every other certificate; a smaller crossing goes the long way.
        for i in 0..n {
            if t_min[i] - t_max[i] > 2.0 * CERT_TOL * bscale {
                self.y = [0.0; 6];
                self.a_lo.fill(0.0);
                self.a_up.fill(0.0);
                self.a_lo[i] = 0.5;
                self.a_up[i] = 0.5;
                return NullspaceOutcome::Infeasible;
            }
        }
        if !self.factor(n, w_mat) {
            return NullspaceOutcome::Uncertified("rank-deficient structure matrix");
        }
        self.particular_and_null(n, w);

        // The problem's scale: the minimum-norm tensions and the bounds no tension can
        // avoid (the optimum's norm is at least either). Tolerances grow with the
        // tensions found from here (`active_set`, `certify_feasible`).
        let mut pscale: f64 = 0.0;
        for i in 0..n {
            pscale = fmax(pscale, self.tp[i].abs());
            pscale = fmax(fmax(pscale, t_min[i]), -t_max[i]);
        }
        // Bounds in null-space coordinates; constant rows checked directly.
        let ztol = VIOL_TOL * pscale;
        for i in 0..n {
            let lo = t_min[i] - self.tp[i];
            let hi = t_max[i] - self.tp[i];
            self.zlo[i] = lo;
            self.zhi[i] = hi;
            if self.nnorm[i] > TINY_ROW * TINY_ROW {
                continue;
            }
            // NB: infinite bounds take a constant row out of the active set without a
            // branch in its scan; its bound is checked here, at the value t_p_i.
            self.zlo[i] = f64::NEG_INFINITY;
            self.zhi[i] = f64::INFINITY;
            if hi < -ztol || lo > ztol {
                self.a_lo.fill(0.0);
                self.a_up.fill(0.0);
                if hi < -ztol {
                    self.a_up[i] = 1.0;
                } else {
                    self.a_lo[i] = 1.0;
                }
                return self.certify_infeasible(n, w_mat, w, t_min, t_max);
            }
        }

        match self.active_set(n, pscale) {
            ActiveSet::Optimal => self.certify_feasible(n, w_mat, w, t_min, t_max, pscale),
            ActiveSet::Infeasible(p) => {
                self.a_lo.fill(0.0);
                self.a_up.fill(0.0);
                self.add_weight(p, 1.0);
                for k in 0..self.nact {
                    let wk = (-self.rdir[k]).max(0.0);
                    self.add_weight(self.act[k], wk);
                }
                self.certify_infeasible(n, w_mat, w, t_min, t_max)
            }
            ActiveSet::Failed(why) => NullspaceOutcome::Uncertified(why),
        }
    }

    /// Adds weight `wn` of constraint `j` to the Farkas weights.
    fn add_weight(&mut self, j: usize, wn: f64) {
        let i = j / 2;
        let v = wn;
        if j % 2 == 0 {
            self.a_up[i] += v;
        } else {
            self.a_lo[i] += v;
        }
    }

    /// Pivoted Householder QR of `W^T`; false if the rank is below 6.
    #[inline(always)]
    fn factor(&mut self, n: usize, w_mat: &[f64]) -> bool {
        let a = &mut self.qr[..6 * n];
        for (i, col) in w_mat.chunks_exact(6).enumerate() {
            for j in 0..6 {
                a[j * n + i] = col[j];
            }
        }
        let mut norms = [0.0f64; 6];
        for (j, c) in a.chunks_exact(n).enumerate() {
            norms[j] = dot(c, c);
        }
        self.perm = [0, 1, 2, 3, 4, 5];
        for k in 0..6 {
            // NB: column pivoting on the largest remaining norm makes |R_kk| a reliable
            // rank indicator even though force and moment rows differ in scale. The
            // tail norms are recomputed (not downdated) with each update: that costs
            // flops but no latency, and gives sigma of the pivot exactly.
            let mut best = k;
            for j in k + 1..6 {
                if norms[j] > norms[best] {
                    best = j;
                }
            }
            if best != k {
                let (lo, hi) = a.split_at_mut(best * n);
                lo[k * n..(k + 1) * n].swap_with_slice(&mut hi[..n]);
                norms.swap(k, best);
                self.perm.swap(k, best);
            }
            let (head, tail) = a.split_at_mut((k + 1) * n);
            let v = &mut head[k * n + k..];
            let sigma = norms[k].sqrt();
            let x0 = v[0];
            if sigma == 0.0 {
                self.rdiag[k] = 0.0;
                self.rinv[k] = 0.0;
                self.beta[k] = 0.0;
                continue;
            }
            // NB: alpha takes the sign opposite to x0 so that v0 = x0 - alpha never
            // cancels.
            let alpha = if x0 > 0.0 { -sigma } else { sigma };
            v[0] = x0 - alpha;
            let beta = 1.0 / (sigma * (sigma + x0.abs()));
            self.rdiag[k] = alpha;
            self.rinv[k] = 1.0 / alpha;
            self.beta[k] = beta;
            let v = &*v;
            for (jj, col) in tail.chunks_exact_mut(n).enumerate() {
                let c = &mut col[k..];
                let s = dot(v, c) * beta;
                axpy(-s, v, c);
                norms[k + 1 + jj] = dot(&c[1..], &c[1..]);
            }
        }
        let r0 = self.rdiag[0].abs();
        r0 > 0.0 && self.rdiag.iter().all(|d| d.abs() > RANK_TOL * r0)
    }

    /// `x <- Q^T x` with the stored reflections (x of length n).
    #[inline(always)]
    fn apply_qt(qr: &[f64], beta: &[f64; 6], n: usize, x: &mut [f64]) {
        for k in 0..6 {
            let v = &qr[k * n + k..(k + 1) * n];
            let xs = &mut x[k..n];
            let s = dot(v, xs) * beta[k];
            axpy(-s, v, xs);
        }
    }

    /// `t_p = W^+ w = Q_1 R^{-T} P^T w` and the null-space basis `N = Q [0; I_r]`,
    /// stored by rows with their squared norms; both by one sweep of the reflections.
    #[inline(always)]
    fn particular_and_null(&mut self, n: usize, w: &[f64; 6]) {
        let r = n - 6;
        let blk = &mut self.blk[..n * (1 + r)];
        blk.fill(0.0);
        for k in 0..6 {
            let mut s = w[self.perm[k]];
            for m in 0..k {
                s -= self.qr[k * n + m] * blk[m];
            }
            blk[k] = s * self.rinv[k];
        }
        for j in 0..r {
            blk[(1 + j) * n + 6 + j] = 1.0;
        }
        for k in (0..6).rev() {
            let v = &self.qr[k * n + k..(k + 1) * n];
            let bk = self.beta[k];
            for col in blk.chunks_exact_mut(n) {
                let xs = &mut col[k..];
                let s = dot(v, xs) * bk;
                axpy(-s, v, xs);
            }
        }
        self.tp.copy_from_slice(&blk[..n]);
        for i in 0..n {
            let row = &mut self.urow[i * r..(i + 1) * r];
            for j in 0..r {
                row[j] = blk[(1 + j) * n + i];
            }
            self.nnorm[i] = dot(row, row);
        }
    }

    /// Solves `W^T y = d` in the least-squares sense (exact for d in range(W^T)):
    /// `y = P R^{-1} Q_1^T d`. `d` is taken from `self.work`, which is overwritten.
    #[inline(always)]
    fn range_coeffs(&mut self, n: usize) -> [f64; 6] {
        Self::apply_qt(&self.qr, &self.beta, n, &mut self.work);
        let mut v = [0.0; 6];
        for k in (0..6).rev() {
            let mut s = self.work[k];
            for m in k + 1..6 {
                s -= self.qr[m * n + k] * v[m];
            }
            v[k] = s * self.rinv[k];
        }
        let mut y = [0.0; 6];
        for k in 0..6 {
            y[self.perm[k]] = v[k];
        }
        y
    }

    /// Normal (">=" form) of constraint `j` into `cp`; returns its right-hand side.
    #[inline(always)]
    fn load_constraint(&mut self, r: usize, j: usize) -> f64 {
        let i = j / 2;
        let row = &self.urow[i * r..(i + 1) * r];
        if j % 2 == 0 {
            for k in 0..r {
                self.cp[k] = -row[k];
            }
            -self.zhi[i]
        } else {
            self.cp[..r].copy_from_slice(row);
            self.zlo[i]
        }
    }

    /// Projects `cp` onto the active normals: `proj = Q_a^T cp`, `dir = cp - Q_a proj`
    /// (re-orthogonalised when several normals are active), `rdir = R_a^{-1} proj`.
    #[inline(always)]
    fn project(&mut self, r: usize, nact: usize) {
        self.dir.copy_from_slice(&self.cp);
        self.proj[..nact].fill(0.0);
        // NB: Gram-Schmidt twice ("twice is enough") keeps dir orthogonal to the
        // active normals to rounding level; against a single normal once suffices.
        let passes = if nact > 1 { 2 } else { 1 };
        for _pass in 0..passes {
            for k in 0..nact {
                let q = &self.qa[k * r..(k + 1) * r];
                let s: f64 = (0..r).map(|m| q[m] * self.dir[m]).sum();
                self.proj[k] += s;
                for m in 0..r {
                    self.dir[m] -= s * q[m];
                }
            }
        }
        for k in (0..nact).rev() {
            let mut s = self.proj[k];
            for m in k + 1..nact {
                s -= self.ra[m * r + k] * self.rdir[m];
            }
            self.rdir[k] = s * self.rainv[k];
        }
    }

    /// Rebuilds the QR of the active normals after a drop.
    fn rebuild_active(&mut self, r: usize, nact: usize) {
        for k in 0..nact {
            self.load_constraint(r, self.act[k]);
            self.project(r, k);
            let d = self.dir.iter().map(|v| v * v).sum::<f64>().sqrt();
            for m in 0..k {
                self.ra[k * r + m] = self.proj[m];
            }
            self.ra[k * r + k] = d;
            let dinv = 1.0 / d;
            self.rainv[k] = dinv;
            for m in 0..r {
                self.qa[k * r + m] = self.dir[m] * dinv;
            }
        }
    }

    /// Builds `t = t_p + N z`, the bound multipliers and `mu`, and certifies them.
    #[inline(always)]
    fn certify_feasible(
        &mut self,
        n: usize,
        w_mat: &[f64],
        w: &[f64; 6],
        t_min: &[f64],
        t_max: &[f64],
        pscale: f64,
    ) -> NullspaceOutcome {
        let r = n - 6;
        let mut tfound: f64 = 0.0;
        for i in 0..n {
            let row = &self.urow[i * r..(i + 1) * r];
            let s: f64 = (0..r).map(|k| row[k] * self.z[k]).sum();
            self.t[i] = self.tp[i] + s;
            tfound = fmax(tfound, self.t[i].abs());
        }
        let btol = CERT_TOL * fmax(pscale, tfound);
        self.lam_lo.fill(0.0);
        self.lam_up.fill(0.0);
        for k in 0..self.nact {
            let j = self.act[k];
            let i = j / 2;
            let lam = self.uact[k];
            let bound = if j % 2 == 0 { t_max[i] } else { t_min[i] };
            if (self.t[i] - bound).abs() > btol {
                return NullspaceOutcome::Uncertified("active bound not attained");
            }
            // NB: an active cable is put exactly on its bound; the shift is rounding
            // level and is covered by the equality check below.
            self.t[i] = bound;
            if j % 2 == 0 {
                self.lam_up[i] = lam;
            } else {
                self.lam_lo[i] = lam;
            }
        }
        for i in 0..n {
            if self.t[i] > t_max[i] {
                if self.t[i] - t_max[i] > btol {
                    return NullspaceOutcome::Uncertified("bound violated");
                }
                self.t[i] = t_max[i];
            } else if self.t[i] < t_min[i] {
                if t_min[i] - self.t[i] > btol {
                    return NullspaceOutcome::Uncertified("bound violated");
                }
                self.t[i] = t_min[i];
            }
        }
        // Equality W t = w, in the original coordinates. NB: every acceptance test is
        // written as !(x <= tol) so that a NaN anywhere fails it.
        let mut tinf: f64 = 0.0;
        let mut tsum = 0.0;
        for i in 0..n {
            tinf = fmax(tinf, self.t[i].abs());
            tsum += self.t[i];
        }
        if !tsum.is_finite() {
            return NullspaceOutcome::Uncertified("non-finite tensions");
        }
        let mut wmax: f64 = 0.0;
        for v in w_mat {
            wmax = fmax(wmax, v.abs());
        }
        let mut acc = [0.0; 6];
        let mut winf: f64 = 0.0;
        for j in 0..6 {
            acc[j] = -w[j];
            winf = fmax(winf, w[j].abs());
        }
        for (col, &ti) in w_mat.chunks_exact(6).zip(&self.t) {
            for j in 0..6 {
                acc[j] += col[j] * ti;
            }
        }
        let etol = CERT_TOL * fmax(winf, tinf * wmax);
        if !acc.iter().all(|r| r.abs() <= etol) {
            return NullspaceOutcome::Uncertified("equality residual");
        }
        // KKT: t + lambda_up - lambda_lo = W^T mu, lambda >= 0, complementarity.
        let mut lmax: f64 = 0.0;
        for i in 0..n {
            let (lu, ll) = (self.lam_up[i], self.lam_lo[i]);
            if !(lu >= 0.0 && ll >= 0.0) {
                return NullspaceOutcome::Uncertified("multiplier sign");
            }
            if (lu > 0.0 && self.t[i] != t_max[i]) || (ll > 0.0 && self.t[i] != t_min[i]) {
                return NullspaceOutcome::Uncertified("complementarity");
            }
            lmax = fmax(fmax(lmax, lu), ll);
            self.work[i] = self.t[i] + lu - ll;
        }
        if !lmax.is_finite() {
            return NullspaceOutcome::Uncertified("non-finite multipliers");
        }
        // NB: mu first from the semi-normal equations R^T R mu = W g (cheap, no sweep
        // through the reflections); only if that misses the tolerance, which needs an
        // ill-conditioned W, from the orthogonal factors.
        let kscale = fmax(tinf, lmax);
        self.mu = self.seminormal(n, w_mat);
        if !self.kkt_ok(n, w_mat, kscale) {
            self.mu = self.range_coeffs(n);
            if !self.kkt_ok(n, w_mat, kscale) {
                return NullspaceOutcome::Uncertified("KKT residual");
            }
        }
        NullspaceOutcome::Feasible
    }

    /// Normalises the Farkas weights in `a_lo`, `a_up`, recovers `y` and checks it
    /// against the box of bounds in the original coordinates (see `farkas_ok`).
    fn certify_infeasible(
        &mut self,
        n: usize,
        w_mat: &[f64],
        w: &[f64; 6],
        t_min: &[f64],
        t_max: &[f64],
    ) -> NullspaceOutcome {
        let s: f64 = self.a_lo.iter().sum::<f64>() + self.a_up.iter().sum::<f64>();
        if !(s > 0.0 && s.is_finite()) {
            return NullspaceOutcome::Uncertified("infeasibility certificate failed");
        }
        for i in 0..n {
            self.a_lo[i] /= s;
            self.a_up[i] /= s;
            self.work[i] = self.a_up[i] - self.a_lo[i];
        }
        self.y = self.seminormal(n, w_mat);
        if self.farkas_ok(n, w_mat, w, t_min, t_max) {
            return NullspaceOutcome::Infeasible;
        }
        for i in 0..n {
            self.work[i] = self.a_up[i] - self.a_lo[i];
        }
        self.y = self.range_coeffs(n);
        if self.farkas_ok(n, w_mat, w, t_min, t_max) {
            NullspaceOutcome::Infeasible
        } else {
            NullspaceOutcome::Uncertified("infeasibility certificate failed")
        }
    }

    /// Checks that the current `y` proves infeasibility: with `v = W^T y`, every `t`
    /// in the box has `y.(W t) = v.t <= sum_i max(v_i t_min_i, v_i t_max_i)`, so `y.w`
    /// above that sum (by a margin over the rounding of the sum's own terms) leaves no
    /// `t` with `W t = w`.
    // NB: the box is evaluated exactly for the `v` computed here, instead of bounding
    // `|v - (a_up - a_lo)|_1 max|t|`: that term multiplied rounding by t_max, so a
    // t_max of 1e15 N rejected every proof. A bound a term does not use (v_i < 0 at
    // t_max) contributes nothing, whatever its size.
    #[inline(always)]
    fn farkas_ok(
        &self,
        n: usize,
        w_mat: &[f64],
        w: &[f64; 6],
        t_min: &[f64],
        t_max: &[f64],
    ) -> bool {
        let mut high = 0.0;
        let mut mag = 0.0;
        for i in 0..n {
            let col = &w_mat[i * 6..i * 6 + 6];
            let v = dot(col, &self.y);
            let term = fmax(v * t_min[i], v * t_max[i]);
            high += term;
            mag += term.abs();
        }
        let mut yw = 0.0;
        for j in 0..6 {
            yw += self.y[j] * w[j];
            mag += (self.y[j] * w[j]).abs();
        }
        let margin = CERT_TOL * mag;
        // NB: a zero margin means a zero y and weights: no proof.
        margin > 0.0 && yw - high > margin
    }

    /// Checks stationarity `W^T mu = t + lambda_up - lambda_lo` for the current `mu`.
    #[inline(always)]
    fn kkt_ok(&self, n: usize, w_mat: &[f64], kscale: f64) -> bool {
        for i in 0..n {
            let col = &w_mat[i * 6..i * 6 + 6];
            let wtmu = dot(col, &self.mu);
            let g = self.t[i] + self.lam_up[i] - self.lam_lo[i];
            if !((wtmu - g).abs() <= CERT_TOL * fmax(kscale, wtmu.abs())) {
                return false;
            }
        }
        true
    }

    /// Solves `W W^T y = W d` with `W W^T = P R^T R P^T`, for `d` in `self.work`
    /// (left intact).
    #[inline(always)]
    fn seminormal(&self, n: usize, w_mat: &[f64]) -> [f64; 6] {
        let mut b = [0.0; 6];
        for (col, &di) in w_mat.chunks_exact(6).zip(&self.work[..n]) {
            for j in 0..6 {
                b[j] += col[j] * di;
            }
        }
        let mut x = [0.0; 6];
        for k in 0..6 {
            let mut s = b[self.perm[k]];
            for m in 0..k {
                s -= self.qr[k * n + m] * x[m];
            }
            x[k] = s * self.rinv[k];
        }
        for k in (0..6).rev() {
            let mut s = x[k];
            for m in k + 1..6 {
                s -= self.qr[m * n + k] * x[m];
            }
            x[k] = s * self.rinv[k];
        }
        let mut y = [0.0; 6];
        for k in 0..6 {
            y[self.perm[k]] = x[k];
        }
        y
    }

    /// Dual active-set (Goldfarb-Idnani) method for `min 1/2 |z|^2` subject to
    /// `zlo_i <= n_i . z <= zhi_i`.
    ///
    /// `pscale` is the problem's scale; the violation accepted grows with `|z|_1`,
    /// which bounds how far the tensions have moved from `t_p`.
    #[inline(always)]
    fn active_set(&mut self, n: usize, pscale: f64) -> ActiveSet {
        let r = n - 6;
        self.z.fill(0.0);
        self.is_act.fill(false);
        let mut nact = 0usize;
        let cap = 8 * n + 32;
        let mut iter = 0usize;
        loop {
            // Step 1: the most violated constraint (violation in newtons), beyond
            // rounding of the tensions so far (|n_i . z| <= |z|_2 <= |z|_1: rows of
            // an orthonormal basis; the 1-norm needs no square root).
            let znorm = self.z.iter().fold(0.0, |m, v| m + v.abs());
            let mut p = usize::MAX;
            let mut smin = -VIOL_TOL * (pscale + znorm);
            for i in 0..n {
                let row = &self.urow[i * r..(i + 1) * r];
                let s: f64 = (0..r).map(|k| row[k] * self.z[k]).sum();
                let su = self.zhi[i] - s;
                if su < smin && !self.is_act[2 * i] {
                    smin = su;
                    p = 2 * i;
                }
                let sl = s - self.zlo[i];
                if sl < smin && !self.is_act[2 * i + 1] {
                    smin = sl;
                    p = 2 * i + 1;
                }
            }
            if p == usize::MAX {
                self.nact = nact;
                return ActiveSet::Optimal;
            }
            let mut up = 0.0;
            // Step 2: move until p becomes active, dropping constraints on the way.
            loop {
                iter += 1;
                if iter > cap {
                    return ActiveSet::Failed("active-set iteration limit");
                }
                let dp = self.load_constraint(r, p);
                self.project(r, nact);
                let d2: f64 = self.dir.iter().map(|v| v * v).sum();
                let mut t1 = f64::INFINITY;
                let mut kdrop = usize::MAX;
                for k in 0..nact {
                    if self.rdir[k] > 0.0 {
                        let ratio = self.uact[k] / self.rdir[k];
                        if ratio < t1 {
                            t1 = ratio;
                            kdrop = k;
                        }
                    }
                }
                let sp: f64 = (0..r).map(|k| self.cp[k] * self.z[k]).sum::<f64>() - dp;
                // NB: with r active normals the span is everything; never add an
                // (r+1)-th one whatever rounding left in `dir`.
                let t2 = if nact < r && d2 > DEP_TOL * DEP_TOL * self.nnorm[p / 2] {
                    (-sp / d2).max(0.0)
                } else {
                    f64::INFINITY
                };
                if t1.is_infinite() && t2.is_infinite() {
                    self.nact = nact;
                    return ActiveSet::Infeasible(p);
                }
                let t = t1.min(t2);
                if t2.is_finite() {
                    for k in 0..r {
                        self.z[k] += t * self.dir[k];
                    }
                }
                for k in 0..nact {
                    self.uact[k] = (self.uact[k] - t * self.rdir[k]).max(0.0);
                }
                up += t;
                if t2 <= t1 {
                    // Full step: p joins the active set.
                    let d = d2.sqrt();
                    for m in 0..nact {
                        self.ra[nact * r + m] = self.proj[m];
                    }
                    self.ra[nact * r + nact] = d;
                    let dinv = 1.0 / d;
                    self.rainv[nact] = dinv;
                    for m in 0..r {
                        self.qa[nact * r + m] = self.dir[m] * dinv;
                    }
                    self.act[nact] = p;
                    self.uact[nact] = up;
                    self.is_act[p] = true;
                    nact += 1;
                    break;
                }
                // Partial step: drop the constraint whose multiplier reached zero.
                self.is_act[self.act[kdrop]] = false;
                for k in kdrop..nact - 1 {
                    self.act[k] = self.act[k + 1];
                    self.uact[k] = self.uact[k + 1];
                }
                nact -= 1;
                self.rebuild_active(r, nact);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector, Matrix6, Vector3, Vector6};

    /// Small deterministic generator (splitmix64) so the tests need no extra crate.
    struct Rng(u64);
    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn unit(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, a: f64, b: f64) -> f64 {
            a + (b - a) * self.unit()
        }
    }

    /// A random cable robot pose: frame points on a 1 m cube, anchors within 0.15 m,
    /// platform centre inside; column i = [u_i; e_i x u_i]. With `corners`, cable i
    /// runs from near cube corner i mod 8 to the matching platform corner (the usual
    /// suspended-box layout, mostly wrench-feasible); otherwise everything is random.
    fn random_robot(rng: &mut Rng, n: usize, corners: bool) -> Vec<f64> {
        if !corners {
            return random_structure(rng, n);
        }
        let g = Vector3::new(
            rng.range(-0.2, 0.2),
            rng.range(-0.2, 0.2),
            rng.range(-0.2, 0.2),
        );
        let mut wm = vec![0.0; 6 * n];
        for i in 0..n {
            let k = i % 8;
            let sg = Vector3::new(
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            );
            let mut o = sg * 0.5;
            let face = (rng.next_u64() % 3) as usize;
            for c in 0..3 {
                if c != face {
                    o[c] -= sg[c] * rng.range(0.0, 0.15);
                }
            }
            // NB: crossing the x-anchors of the frame layout gives the usual
            // wrench-closure layout of eight-cable robots.
            let e = Vector3::new(
                -sg[0] * rng.range(0.05, 0.15),
                sg[1] * rng.range(0.05, 0.15),
                sg[2] * rng.range(0.05, 0.15),
            );
            let u = (o - (g + e)).normalize();
            wm[i * 6..i * 6 + 3].copy_from_slice(u.as_slice());
            wm[i * 6 + 3..i * 6 + 6].copy_from_slice(e.cross(&u).as_slice());
        }
        wm
    }

    /// Frame points anywhere on the cube and anchors anywhere in the 0.15 m box.
    fn random_structure(rng: &mut Rng, n: usize) -> Vec<f64> {
        let g = Vector3::new(
            rng.range(-0.3, 0.3),
            rng.range(-0.3, 0.3),
            rng.range(-0.3, 0.3),
        );
        let mut wm = vec![0.0; 6 * n];
        for i in 0..n {
            let face = (rng.next_u64() % 6) as usize;
            let mut o = Vector3::new(
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
            );
            o[face / 2] = if face % 2 == 0 { -0.5 } else { 0.5 };
            let e = Vector3::new(
                rng.range(-0.15, 0.15),
                rng.range(-0.15, 0.15),
                rng.range(-0.15, 0.15),
            );
            let u = (o - (g + e)).normalize();
            let m = e.cross(&u);
            wm[i * 6..i * 6 + 3].copy_from_slice(u.as_slice());
            wm[i * 6 + 3..i * 6 + 6].copy_from_slice(m.as_slice());
        }
        wm
    }

    /// w = [m (a - g); 0] with m = 1 kg and |a| <= 100 m/s^2.
    fn random_wrench(rng: &mut Rng) -> [f64; 6] {
        let a = loop {
            let v = Vector3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            if v.norm() <= 1.0 {
                break v * 100.0;
            }
        };
        let f = a - Vector3::new(0.0, 0.0, -9.81);
        [f[0], f[1], f[2], 0.0, 0.0, 0.0]
    }

    fn random_bounds(rng: &mut Rng, n: usize, kind: usize) -> (Vec<f64>, Vec<f64>) {
        let mut lo = vec![0.0; n];
        let mut hi = vec![4000.0; n];
        for i in 0..n {
            match kind {
                0 => {}
                1 => {
                    lo[i] = rng.range(0.0, 50.0);
                    hi[i] = rng.range(100.0, 4000.0);
                }
                2 => {
                    lo[i] = rng.range(0.0, 10.0);
                    hi[i] = rng.range(15.0, 150.0);
                }
                _ => {
                    // Two-sided bounds: the minimum-norm solution is often interior.
                    lo[i] = -4000.0;
                }
            }
        }
        (lo, hi)
    }

    fn mat(wm: &[f64], n: usize) -> DMatrix<f64> {
        DMatrix::from_column_slice(6, n, wm)
    }

    /// Independent exact reference: enumerate active sets (each cable free, at its lower
    /// or at its upper bound, at most n - 6 fixed) and return the first KKT point. For
    /// a strictly convex QP with full-rank free columns this is the unique optimum.
    fn reference(wm: &[f64], w: &[f64; 6], lo: &[f64], hi: &[f64]) -> Option<Vec<f64>> {
        let n = lo.len();
        let wmat = mat(wm, n);
        let wv = Vector6::from_column_slice(w);
        let bscale = lo.iter().chain(hi).fold(1.0f64, |m, v| m.max(v.abs()));
        let mut state = vec![0u8; n];
        let total = 3usize.pow(n as u32);
        for code in 0..total {
            let mut c = code;
            let mut fixed = 0;
            for s in state.iter_mut() {
                *s = (c % 3) as u8;
                c /= 3;
                if *s != 0 {
                    fixed += 1;
                }
            }
            if fixed + 6 > n {
                continue;
            }
            let mut rhs = wv;
            let mut m = Matrix6::<f64>::zeros();
            for i in 0..n {
                let col = wmat.column(i).into_owned();
                let col = Vector6::from_column_slice(col.as_slice());
                match state[i] {
                    0 => m += col * col.transpose(),
                    1 => rhs -= col * lo[i],
                    _ => rhs -= col * hi[i],
                }
            }
            let Some(mu) = m.lu().solve(&rhs) else {
                continue;
            };
            let wtmu = wmat.transpose() * DVector::from_column_slice(mu.as_slice());
            let mut t = vec![0.0; n];
            let mut ok = true;
            let tol = 1e-9 * bscale;
            for i in 0..n {
                t[i] = match state[i] {
                    0 => wtmu[i],
                    1 => lo[i],
                    _ => hi[i],
                };
                if t[i] < lo[i] - tol || t[i] > hi[i] + tol {
                    ok = false;
                }
                let lam = match state[i] {
                    0 => 0.0,
                    1 => t[i] - wtmu[i],
                    _ => wtmu[i] - t[i],
                };
                if lam < -1e-9 * bscale {
                    ok = false;
                }
            }
            if ok {
                let res = &wmat * DVector::from_column_slice(&t) - DVector::from_column_slice(w);
                if res.amax() <= 1e-8 * bscale {
                    return Some(t);
                }
            }
        }
        None
    }

    /// Checks a Farkas certificate with nalgebra, independently of the solver.
    fn check_farkas(s: &NullspaceSolver, wm: &[f64], w: &[f64; 6], lo: &[f64], hi: &[f64]) {
        let n = lo.len();
        let (y, a_lo, a_up) = s.farkas_certificate();
        assert!(
            a_lo.iter().chain(a_up).all(|&a| a >= 0.0),
            "negative Farkas weight"
        );
        let wty = mat(wm, n).transpose() * DVector::from_column_slice(y);
        let mut gap: f64 = (0..6).map(|j| y[j] * w[j]).sum();
        let mut res1 = 0.0;
        let mut tbox: f64 = 0.0;
        for i in 0..n {
            res1 += (wty[i] - (a_up[i] - a_lo[i])).abs();
            gap += a_lo[i] * lo[i] - a_up[i] * hi[i];
            tbox = tbox.max(lo[i].abs()).max(hi[i].abs());
        }
        // For t in the box: y.w = (W^T y).t <= a_up.t_max - a_lo.t_min + res1 * tbox.
        assert!(
            gap > res1 * tbox + 1e-9,
            "Farkas gap {gap} does not exceed residual term {}",
            res1 * tbox
        );
    }

    /// Checks bounds, equality and KKT of a feasible answer with nalgebra.
    fn check_kkt(s: &NullspaceSolver, wm: &[f64], w: &[f64; 6], lo: &[f64], hi: &[f64]) {
        let n = lo.len();
        let t = s.tensions();
        let wmat = mat(wm, n);
        let tv = DVector::from_column_slice(t);
        let scale = 1.0 + t.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let res = &wmat * &tv - DVector::from_column_slice(w);
        assert!(
            res.amax() <= 1e-9 * scale,
            "equality residual {}",
            res.amax()
        );
        let (mu, l_lo, l_up) = s.kkt_multipliers();
        let wtmu = wmat.transpose() * DVector::from_column_slice(mu);
        for i in 0..n {
            assert!(t[i] >= lo[i] && t[i] <= hi[i], "bound of cable {i}");
            assert!(l_lo[i] >= 0.0 && l_up[i] >= 0.0, "multiplier sign");
            assert!(l_lo[i] == 0.0 || t[i] == lo[i], "complementarity lo {i}");
            assert!(l_up[i] == 0.0 || t[i] == hi[i], "complementarity up {i}");
            let r = wtmu[i] + l_lo[i] - l_up[i] - t[i];
            assert!(r.abs() <= 1e-8 * scale, "stationarity {i}: {r}");
        }
    }

    /// W = [I_6 | e_1]: cables 1 and 7 share the x force; t_1 + t_7 = w_1.
    fn interval_case() -> (Vec<f64>, [f64; 6]) {
        let mut wm = vec![0.0; 42];
        for i in 0..6 {
            wm[i * 6 + i] = 1.0;
        }
        wm[36] = 1.0;
        (wm, [10.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    }

    #[test]
    fn interval_inside_bounds_gives_min_norm() {
        let (wm, w) = interval_case();
        let mut s = NullspaceSolver::new(7);
        let out = s.solve(&wm, &w, &[-100.0; 7], &[100.0; 7]);
        assert_eq!(out, NullspaceOutcome::Feasible);
        let expect = [5.0, 1.0, 2.0, 3.0, 4.0, 5.0, 5.0];
        for i in 0..7 {
            assert!((s.tensions()[i] - expect[i]).abs() < 1e-12, "cable {i}");
        }
        check_kkt(&s, &wm, &w, &[-100.0; 7], &[100.0; 7]);
    }

    #[test]
    fn interval_active_upper_bound() {
        let (wm, w) = interval_case();
        let mut hi = [100.0; 7];
        hi[6] = 2.0;
        let mut s = NullspaceSolver::new(7);
        assert_eq!(s.solve(&wm, &w, &[0.0; 7], &hi), NullspaceOutcome::Feasible);
        let t = s.tensions();
        assert!((t[0] - 8.0).abs() < 1e-12 && t[6] == 2.0, "{t:?}");
        let (mu, _, l_up) = s.kkt_multipliers();
        assert!((mu[0] - 8.0).abs() < 1e-12 && (l_up[6] - 6.0).abs() < 1e-12);
        check_kkt(&s, &wm, &w, &[0.0; 7], &hi);
    }

    #[test]
    fn interval_active_lower_bound() {
        let (wm, w) = interval_case();
        let mut lo = [0.0; 7];
        lo[6] = 8.0;
        let mut s = NullspaceSolver::new(7);
        assert_eq!(
            s.solve(&wm, &w, &lo, &[100.0; 7]),
            NullspaceOutcome::Feasible
        );
        let t = s.tensions();
        assert!((t[0] - 2.0).abs() < 1e-12 && t[6] == 8.0, "{t:?}");
        let (_, l_lo, _) = s.kkt_multipliers();
        assert!((l_lo[6] - 6.0).abs() < 1e-12);
        check_kkt(&s, &wm, &w, &lo, &[100.0; 7]);
    }

    #[test]
    fn interval_infeasible_with_certificate() {
        let (wm, w) = interval_case();
        let mut hi = [100.0; 7];
        hi[0] = 4.0;
        hi[6] = 4.0; // t_1 + t_7 <= 8 < 10
        let mut s = NullspaceSolver::new(7);
        assert_eq!(
            s.solve(&wm, &w, &[0.0; 7], &hi),
            NullspaceOutcome::Infeasible
        );
        check_farkas(&s, &wm, &w, &[0.0; 7], &hi);
    }

    #[test]
    fn min_norm_matches_pseudo_inverse() {
        let mut rng = Rng(7);
        let wm = random_structure(&mut rng, 8);
        let w = random_wrench(&mut rng);
        let (lo, hi) = (vec![-1e6; 8], vec![1e6; 8]);
        let mut s = NullspaceSolver::new(8);
        assert_eq!(s.solve(&wm, &w, &lo, &hi), NullspaceOutcome::Feasible);
        let tp = mat(&wm, 8).pseudo_inverse(1e-14).unwrap() * DVector::from_column_slice(&w);
        for i in 0..8 {
            assert!(
                (s.tensions()[i] - tp[i]).abs() < 1e-9 * (1.0 + tp.amax()),
                "cable {i}"
            );
        }
        assert!(s.kkt_multipliers().1.iter().all(|&l| l == 0.0));
    }

    #[test]
    fn pull_opposite_to_all_cables_is_infeasible() {
        // Every cable pulls upwards (frame points above the platform); a downward force
        // cannot be produced with non-negative tensions.
        let mut rng = Rng(11);
        let n = 8;
        let mut wm = vec![0.0; 6 * n];
        for i in 0..n {
            let o = Vector3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), 0.5);
            let e = Vector3::new(
                rng.range(-0.15, 0.15),
                rng.range(-0.15, 0.15),
                rng.range(-0.05, 0.05),
            );
            let u = (o - e).normalize();
            wm[i * 6..i * 6 + 3].copy_from_slice(u.as_slice());
            wm[i * 6 + 3..i * 6 + 6].copy_from_slice(e.cross(&u).as_slice());
        }
        let w = [0.0, 0.0, -50.0, 0.0, 0.0, 0.0];
        let (lo, hi) = (vec![0.0; n], vec![4000.0; n]);
        let mut s = NullspaceSolver::new(n);
        assert_eq!(s.solve(&wm, &w, &lo, &hi), NullspaceOutcome::Infeasible);
        check_farkas(&s, &wm, &w, &lo, &hi);
        assert_eq!(reference(&wm, &w, &lo, &hi), None);
    }

    #[test]
    fn determined_cable_out_of_bounds_is_infeasible() {
        // In W = [I_6 | e_1] the tension of cable 2 is w_2 whatever the null space.
        let (wm, w) = interval_case();
        let mut hi = [100.0; 7];
        hi[1] = 0.5;
        let mut s = NullspaceSolver::new(7);
        assert_eq!(
            s.solve(&wm, &w, &[0.0; 7], &hi),
            NullspaceOutcome::Infeasible
        );
        check_farkas(&s, &wm, &w, &[0.0; 7], &hi);
        assert!(
            s.farkas_certificate().2[1] > 0.0,
            "certificate must use cable 2"
        );
    }

    #[test]
    fn crossed_bounds_are_infeasible() {
        let (wm, w) = interval_case();
        let mut lo = [0.0; 7];
        lo[3] = 5.0;
        let mut hi = [100.0; 7];
        hi[3] = 4.0;
        let mut s = NullspaceSolver::new(7);
        assert_eq!(s.solve(&wm, &w, &lo, &hi), NullspaceOutcome::Infeasible);
        check_farkas(&s, &wm, &w, &lo, &hi);
    }

    #[test]
    fn square_structure_matrix() {
        let mut rng = Rng(3);
        let wm = random_structure(&mut rng, 6);
        let w = random_wrench(&mut rng);
        let t = mat(&wm, 6)
            .lu()
            .solve(&DVector::from_column_slice(&w))
            .unwrap();
        let mut s = NullspaceSolver::new(6);
        let (lo, hi) = (vec![-1e5; 6], vec![1e5; 6]);
        assert_eq!(s.solve(&wm, &w, &lo, &hi), NullspaceOutcome::Feasible);
        for i in 0..6 {
            assert!((s.tensions()[i] - t[i]).abs() < 1e-9 * (1.0 + t.amax()));
        }
        check_kkt(&s, &wm, &w, &lo, &hi);
        // Bounds that exclude W^-1 w: infeasible with a certificate.
        let k = (0..6)
            .max_by(|&a, &b| t[a].abs().total_cmp(&t[b].abs()))
            .unwrap();
        let mut hi2 = hi.clone();
        let mut lo2 = lo.clone();
        if t[k] > 0.0 {
            hi2[k] = 0.5 * t[k];
        } else {
            lo2[k] = 0.5 * t[k];
        }
        assert_eq!(s.solve(&wm, &w, &lo2, &hi2), NullspaceOutcome::Infeasible);
        check_farkas(&s, &wm, &w, &lo2, &hi2);
    }

    #[test]
    fn concurrent_cables_are_uncertified() {
        // All cables attached at the platform centre: the moment rows vanish, rank 3.
        let mut rng = Rng(5);
        let n = 8;
        let mut wm = random_structure(&mut rng, n);
        for i in 0..n {
            wm[i * 6 + 3..i * 6 + 6].fill(0.0);
        }
        let w = [1.0, 2.0, 3.0, 0.0, 0.0, 0.0];
        let mut s = NullspaceSolver::new(n);
        let out = s.solve(&wm, &w, &[0.0; 8], &[4000.0; 8]);
        assert!(matches!(out, NullspaceOutcome::Uncertified(_)), "{out:?}");
        // Rank 5: one moment row is a multiple of another.
        let mut wm5 = random_structure(&mut rng, n);
        for i in 0..n {
            wm5[i * 6 + 5] = 2.0 * wm5[i * 6 + 4];
        }
        let out = s.solve(&wm5, &w, &[0.0; 8], &[4000.0; 8]);
        assert!(matches!(out, NullspaceOutcome::Uncertified(_)), "{out:?}");
    }

    #[test]
    fn bad_input_is_uncertified() {
        let mut rng = Rng(9);
        let wm = random_structure(&mut rng, 8);
        let w = random_wrench(&mut rng);
        let mut s = NullspaceSolver::new(8);
        let (lo, hi) = (vec![0.0; 8], vec![4000.0; 8]);
        let mut bad = wm.clone();
        bad[13] = f64::NAN;
        assert!(matches!(
            s.solve(&bad, &w, &lo, &hi),
            NullspaceOutcome::Uncertified(_)
        ));
        let mut wi = w;
        wi[2] = f64::INFINITY;
        assert!(matches!(
            s.solve(&wm, &wi, &lo, &hi),
            NullspaceOutcome::Uncertified(_)
        ));
        let mut hinf = hi.clone();
        hinf[0] = f64::INFINITY;
        assert!(matches!(
            s.solve(&wm, &w, &lo, &hinf),
            NullspaceOutcome::Uncertified(_)
        ));
        assert!(matches!(
            s.solve(&wm[..42], &w, &lo, &hi),
            NullspaceOutcome::Uncertified(_)
        ));
        let mut s5 = NullspaceSolver::new(5);
        assert!(matches!(
            s5.solve(&wm[..30], &w, &lo[..5], &hi[..5]),
            NullspaceOutcome::Uncertified(_)
        ));
        // Huge but finite values must not panic either.
        let big: Vec<f64> = wm.iter().map(|v| v * 1e300).collect();
        let _ = s.solve(&big, &w, &lo, &hi);
    }

    /// Random robots against the enumeration reference for n = 7..10.
    fn agreement(n: usize, cases: usize, seed: u64) {
        let mut rng = Rng(seed);
        let mut s = NullspaceSolver::new(n);
        let (mut feas, mut infeas, mut unc, mut active, mut interior) = (0, 0, 0, 0, 0);
        for case in 0..cases {
            let wm = random_robot(&mut rng, n, case % 5 != 0);
            let w = random_wrench(&mut rng);
            let (lo, hi) = random_bounds(&mut rng, n, case % 4);
            let out = s.solve(&wm, &w, &lo, &hi);
            let refr = reference(&wm, &w, &lo, &hi);
            match (out, &refr) {
                (NullspaceOutcome::Feasible, Some(tr)) => {
                    check_kkt(&s, &wm, &w, &lo, &hi);
                    for i in 0..n {
                        let (a, b) = (s.tensions()[i], tr[i]);
                        assert!(
                            (a - b).abs() <= 1e-6 * b.abs().max(1.0),
                            "n={n} case {case} cable {i}: {a} vs reference {b}"
                        );
                    }
                    feas += 1;
                    let (_, l_lo, l_up) = s.kkt_multipliers();
                    if l_lo.iter().chain(l_up).any(|&l| l > 0.0) {
                        active += 1;
                    } else {
                        interior += 1;
                    }
                }
                (NullspaceOutcome::Infeasible, None) => {
                    check_farkas(&s, &wm, &w, &lo, &hi);
                    infeas += 1;
                }
                (NullspaceOutcome::Uncertified(_), _) => unc += 1,
                (o, r) => panic!("n={n} case {case}: solver {o:?}, reference {r:?}"),
            }
        }
        eprintln!("n={n}: feasible {feas} (active {active}, interior {interior}) infeasible {infeas} uncertified {unc}");
        assert!(unc * 50 <= cases, "n={n}: {unc} uncertified of {cases}");
        assert!(
            feas > cases / 10 && infeas > 0 && active > cases / 20 && interior > 0,
            "n={n}: weak coverage feasible {feas} (active {active}) infeasible {infeas}"
        );
    }

    #[test]
    fn agrees_with_enumeration_n7() {
        agreement(7, 600, 101);
    }

    #[test]
    fn agrees_with_enumeration_n8() {
        agreement(8, 600, 202);
    }

    #[test]
    fn agrees_with_enumeration_n9() {
        agreement(9, 300, 303);
    }

    #[test]
    fn agrees_with_enumeration_n10() {
        agreement(10, 150, 404);
    }

    #[test]
    fn agrees_with_enumeration_n11_generic_path() {
        // n = 11 is not among the specialised cable counts.
        agreement(11, 40, 505);
    }

    #[test]
    fn wild_input_never_panics() {
        // Magnitudes from 1e-150 to 1e150, zeros, crossed bounds: no panic, and a
        // feasible answer always respects its bounds.
        let mut rng = Rng(707);
        for case in 0..3000 {
            let n = 6 + case % 5;
            let val = |rng: &mut Rng| {
                if rng.unit() < 0.1 {
                    0.0
                } else {
                    rng.range(-1.0, 1.0) * 10f64.powf(rng.range(-150.0, 150.0))
                }
            };
            let wm: Vec<f64> = (0..6 * n).map(|_| val(&mut rng)).collect();
            let mut w = [0.0; 6];
            w.iter_mut().for_each(|x| *x = val(&mut rng));
            let lo: Vec<f64> = (0..n).map(|_| val(&mut rng)).collect();
            let hi: Vec<f64> = (0..n).map(|_| val(&mut rng)).collect();
            let mut s = NullspaceSolver::new(n);
            if s.solve(&wm, &w, &lo, &hi) == NullspaceOutcome::Feasible {
                for i in 0..n {
                    let t = s.tensions()[i];
                    assert!(t >= lo[i] && t <= hi[i], "case {case}: bound of cable {i}");
                }
            }
        }
    }

    #[test]
    fn near_degenerate_never_wrong() {
        // Structure matrices within 1e-12..1e-6 of rank 5: any outcome is allowed
        // except a wrong one.
        let mut rng = Rng(606);
        let n = 8;
        let mut s = NullspaceSolver::new(n);
        let mut unc = 0;
        for case in 0..200 {
            let mut wm = random_robot(&mut rng, n, true);
            let eps = 10f64.powf(rng.range(-12.0, -6.0));
            for i in 0..n {
                wm[i * 6 + 5] = 0.5 * wm[i * 6 + 4] + eps * rng.range(-1.0, 1.0);
            }
            let w = random_wrench(&mut rng);
            let (lo, hi) = random_bounds(&mut rng, n, case % 4);
            match s.solve(&wm, &w, &lo, &hi) {
                NullspaceOutcome::Feasible => check_kkt(&s, &wm, &w, &lo, &hi),
                NullspaceOutcome::Infeasible => check_farkas(&s, &wm, &w, &lo, &hi),
                NullspaceOutcome::Uncertified(_) => unc += 1,
            }
        }
        eprintln!("near-degenerate: {unc} of 200 uncertified");
        assert!(unc < 150, "near-degenerate: {unc} of 200 uncertified");
    }
}
