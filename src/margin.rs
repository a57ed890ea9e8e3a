//! How far a pose is from failing: the capacity margin by hyperplane shifting (Bouchard,
//! Moore and Gosselin 2010; Guay et al. 2014), and the wrench-closure test built on it.
//!
//! At a pose the wrenches the cables can supply, `Z = {W t : t_min <= t <= t_max}`, form
//! a zonotope. Each of its facets is parallel to `n - 1` linearly independent columns of
//! `W` (n = 6 for a rigid body): the unit normal `c` of such a set gives the two facets
//! `+-c`, with offsets `+-c.W t_mid + r` where `r = sum_i |c.w_i| (t_max - t_min) / 2`.
//! The margin of a required wrench set is the smallest signed distance
//! `r - |c.(w_k - W t_mid)|` over those normals and the set's wrenches `w_k`: the radius
//! of the largest ball around every `w_k` inside `Z` when positive, minus the largest
//! facet violation when negative. It is positive exactly where every wrench is
//! available, which makes it an independent check of the tension QP's verdicts.
//!
//! Forces (N) and moments (N m) share one Euclidean norm; a moment scale `s` (m) divides
//! the moment rows of `W` and of every wrench first, so that moments count as forces
//! at an arm of `s`.
//!
//! A margin within [`MARGIN_ZERO_TOLERANCE`] of the wrench scale of zero is a point on
//! the boundary of `Z` up to rounding: it is returned as exactly 0, and a 0 agrees with
//! either verdict of the QP (whose own tolerances decide there).

use crate::distribution::TensionLimits;
use nalgebra::{DMatrix, Vector6};

/// A margin smaller in magnitude than this fraction of the wrench scale
/// `sum_i |w_i| (t_max - t_min) / 2` is rounding, and returned as 0.
pub const MARGIN_ZERO_TOLERANCE: f64 = 1e-9;

/// Largest dimension of the wrench space.
pub const MAX_DIMENSION: usize = 6;

/// The margin of a wrench set at one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margin {
    /// The smallest signed distance (N, with moments divided by the moment scale); 0 on
    /// the boundary within rounding.
    pub value: f64,
    /// Index of the wrench of the set that gives it.
    pub wrench: usize,
    /// The unit normal of the facet that gives it, oriented outwards from `Z` at that
    /// wrench: `r - normal.(w - W t_mid)` is the value.
    pub normal: [f64; MAX_DIMENSION],
}

/// Why a pose has no margin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarginError {
    /// The cable directions span less than the wrench space: `Z` is flat, and no
    /// wrench lies inside it.
    RankDeficient,
    /// Fewer cables than the dimension minus one, or no wrench to measure.
    TooFew,
}

impl std::fmt::Display for MarginError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            MarginError::RankDeficient => {
                "the structure matrix is rank-deficient: the available wrench set is flat, so it has no margin"
            }
            MarginError::TooFew => "too few cables or wrenches for a margin",
        })
    }
}

/// The hyperplane-shifting margin in `n` dimensions (`2 <= n <= 6`): `columns` are the
/// columns `w_i` of `W` (their first `n` entries), every cable's tension in `[lo, hi]`,
/// and `wrenches` the required set (first `n` entries). The work grows as
/// `C(m, n - 1)` for `m` columns.
pub fn hyperplane_margin(
    n: usize,
    columns: &[[f64; MAX_DIMENSION]],
    lo: f64,
    hi: f64,
    wrenches: &[[f64; MAX_DIMENSION]],
) -> Result<Margin, MarginError> {
    let m = columns.len();
    if !(2..=MAX_DIMENSION).contains(&n) || m < n - 1 || wrenches.is_empty() {
        return Err(MarginError::TooFew);
    }
    let half = 0.5 * (hi - lo);
    let mid = 0.5 * (hi + lo);
    let mut centre = [0.0; MAX_DIMENSION];
    let mut scale = 0.0;
    let mut entry_max: f64 = 0.0;
    for w in columns {
        for a in 0..n {
            centre[a] += mid * w[a];
            entry_max = entry_max.max(w[a].abs());
        }
        scale += half * norm(&w[..n]);
    }
    // The wrenches relative to the centre of Z.
    let rel: Vec<[f64; MAX_DIMENSION]> = wrenches
        .iter()
        .map(|w| {
            let mut u = [0.0; MAX_DIMENSION];
            for a in 0..n {
                u[a] = w[a] - centre[a];
            }
            u
        })
        .collect();
    let flat_tol = 1e-12 * scale;
    let pivot_tol = 1e-12 * entry_max;
    // NB: the sets of n - 1 columns are taken as a prefix of n - 2 (in lexicographic
    // order) and one more column: the prefix's 2-dimensional orthogonal complement,
    // spanned by y1 and y2, is found once, and each extension j then has the normal
    // c = (y2.w_j) y1 - (y1.w_j) y2, with c.w_i from the prefix's projections g1, g2
    // of every column. That is a few flops per column and extension instead of an
    // elimination per set.
    let k2 = n - 2;
    let mut prefix: Vec<usize> = (0..k2).collect();
    let mut g1 = vec![0.0; m];
    let mut g2 = vec![0.0; m];
    let mut h = vec![[0.0; 2]; rel.len()];
    let mut best: Option<Margin> = None;
    loop {
        if let Some((y1, y2)) = complement_pair(n, columns, &prefix, pivot_tol) {
            for (i, w) in columns.iter().enumerate() {
                g1[i] = dot(&y1[..n], &w[..n]);
                g2[i] = dot(&y2[..n], &w[..n]);
            }
            for (hk, u) in h.iter_mut().zip(&rel) {
                *hk = [dot(&y1[..n], &u[..n]), dot(&y2[..n], &u[..n])];
            }
            let (a11, a12, a22) = (
                dot(&y1[..n], &y1[..n]),
                dot(&y1[..n], &y2[..n]),
                dot(&y2[..n], &y2[..n]),
            );
            let first = prefix.last().map_or(0, |&l| l + 1);
            for j in first..m {
                let (p, q) = (g1[j], g2[j]);
                let len2 = q * q * a11 - 2.0 * p * q * a12 + p * p * a22;
                let len = len2.max(0.0).sqrt();
                // NB: w_j (nearly) in the prefix's span: no facet.
                if len <= 1e-12 * (p.abs() + q.abs()) * a11.max(a22).sqrt() || len == 0.0 {
                    continue;
                }
                let inv = 1.0 / len;
                let sum: f64 = g1.iter().zip(&g2).map(|(a, b)| (q * a - p * b).abs()).sum();
                let r = half * inv * sum;
                if r <= flat_tol {
                    // NB: a normal orthogonal to every column: W spans a hyperplane at most.
                    return Err(MarginError::RankDeficient);
                }
                for (k, hk) in h.iter().enumerate() {
                    let sk = inv * (q * hk[0] - p * hk[1]);
                    let value = r - sk.abs();
                    if best.is_none_or(|b| value < b.value) {
                        let sign = if sk < 0.0 { -inv } else { inv };
                        let mut normal = [0.0; MAX_DIMENSION];
                        for a in 0..n {
                            normal[a] = sign * (q * y1[a] - p * y2[a]);
                        }
                        best = Some(Margin {
                            value,
                            wrench: k,
                            normal,
                        });
                    }
                }
            }
        }
        if !next_combination(&mut prefix, m - 1) {
            break;
        }
    }
    let mut best = best.ok_or(MarginError::RankDeficient)?;
    if best.value.abs() <= MARGIN_ZERO_TOLERANCE * scale {
        best.value = 0.0;
    }
    Ok(best)
}

/// Buffers for the margin of a 6-row structure matrix, one per thread.
#[derive(Debug, Clone, Default)]
pub struct MarginEvaluator {
    columns: Vec<[f64; MAX_DIMENSION]>,
    wrenches: Vec<[f64; MAX_DIMENSION]>,
}

impl MarginEvaluator {
    /// The margin of `wrenches` at a pose of structure matrix `w_mat` (6 rows), tensions
    /// within `limits`, moments divided by `moment_scale` (m, > 0).
    pub fn margin(
        &mut self,
        w_mat: &DMatrix<f64>,
        limits: &TensionLimits,
        moment_scale: f64,
        wrenches: &[Vector6<f64>],
    ) -> Result<Margin, MarginError> {
        let inv = 1.0 / moment_scale;
        let scaled = |v: &mut [f64; MAX_DIMENSION]| v[3..].iter_mut().for_each(|x| *x *= inv);
        self.columns.clear();
        for col in w_mat.column_iter() {
            let mut v = [0.0; MAX_DIMENSION];
            v.iter_mut().zip(col.iter()).for_each(|(a, b)| *a = *b);
            scaled(&mut v);
            self.columns.push(v);
        }
        self.wrenches.clear();
        for w in wrenches {
            let mut v: [f64; MAX_DIMENSION] = (*w).into();
            scaled(&mut v);
            self.wrenches.push(v);
        }
        hyperplane_margin(
            MAX_DIMENSION,
            &self.columns,
            limits.min,
            limits.max,
            &self.wrenches,
        )
    }
}

/// Wrench closure at a pose: `W` of rank 6 with a strictly positive vector in its null
/// space, so that tensions can balance any wrench once large enough. By Gordan's
/// alternative that holds iff the origin is inside the zonotope `W [0, 1]^m`, so the
/// test is the margin of the zero wrench over unit tensions; the certificate of a
/// failure is the facet normal `y` with `y.w_i <= 0` for every cable.
pub fn wrench_closure_margin(
    w_mat: &DMatrix<f64>,
    moment_scale: f64,
    evaluator: &mut MarginEvaluator,
) -> Result<Margin, MarginError> {
    let unit = TensionLimits { min: 0.0, max: 1.0 };
    evaluator.margin(w_mat, &unit, moment_scale, &[Vector6::zeros()])
}

/// The wrench-closure verdict at a pose, each with its certificate checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Closure {
    /// Tensions `t >= eps > 0` with `W t = 0` exist: found by the certified tension QP
    /// and verified.
    Closed,
    /// A direction `y` with `y.w_i <= 0` for every cable: no cable pulls along `y`.
    Open,
    /// `W` has rank below 6.
    RankDeficient,
    /// The two tests disagree or the QP gave no verdict (near the boundary).
    Uncertain,
}

impl Closure {
    /// The name used in output.
    pub fn name(self) -> &'static str {
        match self {
            Closure::Closed => "closed",
            Closure::Open => "open",
            Closure::RankDeficient => "rank_deficient",
            Closure::Uncertain => "uncertain",
        }
    }
}

/// Wrench closure at a pose of structure matrix `w_mat`: the margin of the zero wrench
/// over unit tensions decides, and each answer is certified. For `Closed`, a margin
/// `mu > 0` puts the ball of radius `mu` around 0 inside `W [0, 1]^m`, so tensions in
/// `[eps, 1]` with `eps |W 1| < (1 - eps) mu` balance the zero wrench; the tension QP
/// (`settings`) finds them and verifies them. For `Open`, the margin's facet normal `y`
/// must have `y.w_i <= 0` for every cable (Gordan's alternative).
pub fn wrench_closure(
    w_mat: &DMatrix<f64>,
    moment_scale: f64,
    settings: &crate::distribution::SolverSettings,
    evaluator: &mut MarginEvaluator,
) -> Closure {
    use crate::distribution::{Outcome, TensionDistributor};
    let m = match wrench_closure_margin(w_mat, moment_scale, evaluator) {
        Ok(m) => m,
        Err(_) => return Closure::RankDeficient,
    };
    let cols = &evaluator.columns;
    let scale: f64 = cols.iter().map(|w| norm(w)).sum();
    // NB: 0 = W 0 is a vertex of the zonotope, so the margin is >= 0, and 0 (within
    // rounding) when the origin is on its boundary: then the facet's normal y has
    // sum_i max(0, y.w_i) = 0 up to rounding, the certificate of an open pose.
    if m.value <= 0.0 {
        let worst = cols
            .iter()
            .map(|w| dot(&m.normal, w))
            .fold(f64::NEG_INFINITY, f64::max);
        return if worst <= 2.0 * MARGIN_ZERO_TOLERANCE * scale {
            Closure::Open
        } else {
            Closure::Uncertain
        };
    }
    let sum: f64 = {
        let mut s = [0.0; MAX_DIMENSION];
        for w in cols {
            for a in 0..MAX_DIMENSION {
                s[a] += w[a];
            }
        }
        norm(&s)
    };
    let eps = 0.5 * m.value / (sum + m.value);
    let limits = TensionLimits { min: eps, max: 1.0 };
    let mut qp = TensionDistributor::new(w_mat.ncols(), limits, settings.clone());
    let mut t = vec![0.0; w_mat.ncols()];
    match qp.solve(w_mat, &Vector6::zeros(), &mut t).outcome {
        Outcome::Feasible if t.iter().all(|&x| x > 0.0) => Closure::Closed,
        _ => Closure::Uncertain,
    }
}

/// Two independent vectors orthogonal to the columns `idx` of `columns` (n - 2 of them,
/// in n dimensions), by Gaussian elimination with full pivoting: the two coordinates
/// left without a pivot are set to (1, 0) and (0, 1). `None` when the columns are
/// dependent.
fn complement_pair(
    n: usize,
    columns: &[[f64; MAX_DIMENSION]],
    idx: &[usize],
    pivot_tol: f64,
) -> Option<([f64; MAX_DIMENSION], [f64; MAX_DIMENSION])> {
    let k = n - 2;
    let mut a = [[0.0; MAX_DIMENSION]; MAX_DIMENSION - 2];
    for (r, &i) in idx.iter().enumerate() {
        a[r][..n].copy_from_slice(&columns[i][..n]);
    }
    // perm[j]: the original coordinate held in column j.
    let mut perm = [0usize; MAX_DIMENSION];
    for (j, p) in perm.iter_mut().enumerate().take(n) {
        *p = j;
    }
    for s in 0..k {
        let (mut pr, mut pc, mut pv) = (s, s, 0.0);
        for (r, row) in a.iter().enumerate().take(k).skip(s) {
            for (c, x) in row.iter().enumerate().take(n).skip(s) {
                if x.abs() > pv {
                    (pr, pc, pv) = (r, c, x.abs());
                }
            }
        }
        if pv <= pivot_tol {
            return None;
        }
        a.swap(s, pr);
        if pc != s {
            for row in a.iter_mut().take(k) {
                row.swap(s, pc);
            }
            perm.swap(s, pc);
        }
        let pivot_row = a[s];
        let inv = 1.0 / pivot_row[s];
        for row in a.iter_mut().take(k).skip(s + 1) {
            let f = row[s] * inv;
            if f != 0.0 {
                for c in s..n {
                    row[c] -= f * pivot_row[c];
                }
            }
        }
    }
    let solve = |free: [f64; 2]| {
        let mut y = [0.0; MAX_DIMENSION];
        y[k] = free[0];
        y[k + 1] = free[1];
        for s in (0..k).rev() {
            let mut acc = 0.0;
            for c in s + 1..n {
                acc += a[s][c] * y[c];
            }
            y[s] = -acc / a[s][s];
        }
        let mut out = [0.0; MAX_DIMENSION];
        for j in 0..n {
            out[perm[j]] = y[j];
        }
        out
    };
    Some((solve([1.0, 0.0]), solve([0.0, 1.0])))
}

/// The next `k`-combination of `0..m` in lexicographic order; `false` after the last.
fn next_combination(idx: &mut [usize], m: usize) -> bool {
    let k = idx.len();
    let mut i = k;
    while i > 0 {
        i -= 1;
        if idx[i] < m - k + i {
            idx[i] += 1;
            for j in i + 1..k {
                idx[j] = idx[j - 1] + 1;
            }
            return true;
        }
    }
    false
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `min t / max t` of a tension distribution: 1 for equal tensions, 0 where a cable is
/// slack; `None` when every tension is 0 or there are none.
pub fn tension_factor(tensions: &[f64]) -> Option<f64> {
    let max = tensions.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = tensions.iter().copied().fold(f64::INFINITY, f64::min);
    (max > 0.0).then(|| min / max)
}

#[cfg(test)]
mod tests;
