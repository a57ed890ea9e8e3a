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
//! Under a motion pattern ([`crate::motion`]) only some rows of `W` and of the wrenches
//! are balanced: the margin and the closure test are then those of the projection of
//! `Z` on the `k` rows kept, a zonotope in `k` dimensions whose facets are parallel to
//! `k - 1` columns ([`MarginEvaluator::margin_in_rows`], [`wrench_closure_in_rows`]).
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
    /// wrench: `r - normal.(w - W t_mid)` is the value. Its first `n` entries are used
    /// (`n` the dimension, the rest 0), in the coordinates of the rows measured.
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
    hyperplane_margin_in(&mut Vec::new(), n, columns, lo, hi, wrenches)
}

/// [`hyperplane_margin`] with its working rows in `buf` (reused between calls).
fn hyperplane_margin_in(
    buf: &mut Vec<f64>,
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
    // NB: the sets of n - 1 columns are taken as a prefix of n - 2 (in lexicographic
    // order) and one more column: the prefix's 2-dimensional orthogonal complement,
    // spanned by y1 and y2, and the projections g1, g2 of every column on it give each
    // extension j the normal c = (y2.w_j) y1 - (y1.w_j) y2 and every c.w_i in a few
    // flops. The complement is carried down the tree of prefixes: a level holds a basis
    // y_b of the complement of the columns chosen so far, each row with its projections
    // on every column and every wrench (relative to the centre of Z); choosing one more
    // column eliminates it from the rows once for every prefix that shares the choice.
    // At the root the basis is the unit vectors, whose projections are the coordinates.
    let nw = wrenches.len();
    let stride = n + m + nw;
    let level = n * stride;
    let k2 = n - 2;
    buf.clear();
    buf.resize((k2 + 1) * level, 0.0);
    for b in 0..n {
        let row = &mut buf[b * stride..(b + 1) * stride];
        row[b] = 1.0;
        for (i, w) in columns.iter().enumerate() {
            row[n + i] = w[b];
        }
        for (k, w) in wrenches.iter().enumerate() {
            row[n + m + k] = w[b] - centre[b];
        }
    }
    let mut tree = Tree {
        n,
        m,
        nw,
        stride,
        level,
        k2,
        half,
        flat_tol: 1e-12 * scale,
        pivot_tol: 1e-12 * entry_max,
        best: None,
    };
    tree.descend(buf, 0, 0)?;
    let mut best = tree.best.ok_or(MarginError::RankDeficient)?;
    if best.value.abs() <= MARGIN_ZERO_TOLERANCE * scale {
        best.value = 0.0;
    }
    Ok(best)
}

/// The walk over the prefixes of [`hyperplane_margin_in`]: sizes, tolerances and the
/// smallest distance found so far.
struct Tree {
    n: usize,
    m: usize,
    nw: usize,
    stride: usize,
    level: usize,
    k2: usize,
    half: f64,
    flat_tol: f64,
    pivot_tol: f64,
    best: Option<Margin>,
}

impl Tree {
    /// The prefixes below level `d` (columns chosen so far: `d`, all before `first`),
    /// whose complement basis is the `n - d` rows of level `d` in `buf`.
    fn descend(&mut self, buf: &mut [f64], d: usize, first: usize) -> Result<(), MarginError> {
        if d == self.k2 {
            return self.extensions(&buf[d * self.level..(d + 1) * self.level], first);
        }
        let (n, stride, level) = (self.n, self.stride, self.level);
        let rows = n - d;
        // NB: prefix columns stop at m - 2, leaving room for an extension after them.
        let last = self.m - 1 - self.k2 + d;
        for i in first..=last {
            let (this, rest) = buf[d * level..].split_at_mut(level);
            let col = n + i;
            let mut pivot = 0;
            let mut pv = 0.0;
            for b in 0..rows {
                let x = this[b * stride + col].abs();
                if x > pv {
                    (pivot, pv) = (b, x);
                }
            }
            // NB: column i (nearly) in the span of the prefix: every set with it is
            // dependent.
            if pv <= self.pivot_tol {
                continue;
            }
            let prow = &this[pivot * stride..(pivot + 1) * stride];
            let inv = 1.0 / prow[col];
            for (out, b) in (0..rows).filter(|&b| b != pivot).enumerate() {
                let row = &this[b * stride..(b + 1) * stride];
                let f = row[col] * inv;
                let dst = &mut rest[out * stride..(out + 1) * stride];
                for ((x, &r), &p) in dst.iter_mut().zip(row).zip(prow) {
                    *x = r - f * p;
                }
            }
            self.descend(buf, d + 1, i + 1)?;
        }
        Ok(())
    }

    /// Every set made of a full prefix, whose complement is spanned by the two rows of
    /// `rows`, and one more column from `first` on.
    fn extensions(&mut self, rows: &[f64], first: usize) -> Result<(), MarginError> {
        let (n, m, nw) = (self.n, self.m, self.nw);
        let (r1, r2) = rows[..2 * self.stride].split_at(self.stride);
        let (y1, g1, h1) = (&r1[..n], &r1[n..n + m], &r1[n + m..n + m + nw]);
        let (y2, g2, h2) = (&r2[..n], &r2[n..n + m], &r2[n + m..n + m + nw]);
        let (a11, a12, a22) = (dot(y1, y1), dot(y1, y2), dot(y2, y2));
        for j in first..m {
            let (p, q) = (g1[j], g2[j]);
            let len2 = q * q * a11 - 2.0 * p * q * a12 + p * p * a22;
            let len = len2.max(0.0).sqrt();
            // NB: w_j (nearly) in the prefix's span: no facet.
            if len <= 1e-12 * (p.abs() + q.abs()) * a11.max(a22).sqrt() || len == 0.0 {
                continue;
            }
            let inv = 1.0 / len;
            let sum: f64 = g1.iter().zip(g2).map(|(a, b)| (q * a - p * b).abs()).sum();
            let r = self.half * inv * sum;
            if r <= self.flat_tol {
                // NB: a normal orthogonal to every column: W spans a hyperplane at most.
                return Err(MarginError::RankDeficient);
            }
            for (k, (&u1, &u2)) in h1.iter().zip(h2).enumerate() {
                let sk = inv * (q * u1 - p * u2);
                let value = r - sk.abs();
                if self.best.is_none_or(|b| value < b.value) {
                    let sign = if sk < 0.0 { -inv } else { inv };
                    let mut normal = [0.0; MAX_DIMENSION];
                    for a in 0..n {
                        normal[a] = sign * (q * y1[a] - p * y2[a]);
                    }
                    self.best = Some(Margin {
                        value,
                        wrench: k,
                        normal,
                    });
                }
            }
        }
        Ok(())
    }
}

/// Buffers for the margin of a 6-row structure matrix, one per thread.
#[derive(Debug, Clone, Default)]
pub struct MarginEvaluator {
    columns: Vec<[f64; MAX_DIMENSION]>,
    wrenches: Vec<[f64; MAX_DIMENSION]>,
    rows: Vec<f64>,
}

/// Every row of the wrench `(fx, fy, fz, mx, my, mz)`.
pub const ALL_ROWS: [usize; MAX_DIMENSION] = [0, 1, 2, 3, 4, 5];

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
        self.margin_in_rows(w_mat, &ALL_ROWS, limits, moment_scale, wrenches)
    }

    /// [`Self::margin`] in the wrench rows `rows` only (increasing indices into
    /// `(fx, fy, fz, mx, my, mz)`, as a motion pattern keeps them,
    /// [`crate::motion::MotionPattern::rows`]): the margin of the projections of the
    /// wrenches in the projection of `Z` on those rows, a zonotope of dimension
    /// `k = rows.len()` whose facets are parallel to `k - 1` columns. The rows left out
    /// are neither supplied nor required. The normal of the result is in the
    /// coordinates of `rows`: its entry `a` is along row `rows[a]`.
    pub fn margin_in_rows(
        &mut self,
        w_mat: &DMatrix<f64>,
        rows: &[usize],
        limits: &TensionLimits,
        moment_scale: f64,
        wrenches: &[Vector6<f64>],
    ) -> Result<Margin, MarginError> {
        debug_assert!(rows.len() <= MAX_DIMENSION && rows.windows(2).all(|p| p[0] < p[1]));
        let inv = 1.0 / moment_scale;
        // NB: rows 3..6 are moments, divided by the scale.
        let pick = |v: &mut [f64; MAX_DIMENSION], get: &dyn Fn(usize) -> f64| {
            for (a, &r) in rows.iter().enumerate() {
                v[a] = if r >= 3 { get(r) * inv } else { get(r) };
            }
        };
        self.columns.clear();
        for col in w_mat.column_iter() {
            let mut v = [0.0; MAX_DIMENSION];
            pick(&mut v, &|r| col[r]);
            self.columns.push(v);
        }
        self.wrenches.clear();
        for w in wrenches {
            let mut v = [0.0; MAX_DIMENSION];
            pick(&mut v, &|r| w[r]);
            self.wrenches.push(v);
        }
        hyperplane_margin_in(
            &mut self.rows,
            rows.len(),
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
    wrench_closure_margin_in_rows(w_mat, &ALL_ROWS, moment_scale, evaluator)
}

/// [`wrench_closure_margin`] in the wrench rows `rows` only
/// ([`MarginEvaluator::margin_in_rows`]): closure of the rows a motion pattern keeps.
pub fn wrench_closure_margin_in_rows(
    w_mat: &DMatrix<f64>,
    rows: &[usize],
    moment_scale: f64,
    evaluator: &mut MarginEvaluator,
) -> Result<Margin, MarginError> {
    let unit = TensionLimits { min: 0.0, max: 1.0 };
    evaluator.margin_in_rows(w_mat, rows, &unit, moment_scale, &[Vector6::zeros()])
}

/// The wrench-closure verdict at a pose, each with its certificate checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Closure {
    /// Tensions `t >= eps > 0` with `W t = 0` exist: found by the certified tension QP
    /// and verified.
    Closed,
    /// A direction `y` with `y.w_i <= 0` for every cable: no cable pulls along `y`.
    Open,
    /// `W` has rank below 6 (below the number of rows kept, under a motion pattern).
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
    wrench_closure_in_rows(w_mat, &ALL_ROWS, moment_scale, settings, evaluator)
}

/// [`wrench_closure`] in the wrench rows `rows` only (a motion pattern's,
/// [`crate::motion::MotionPattern::rows`]): `W` restricted to those rows of full row
/// rank `k = rows.len()` with a strictly positive vector in its null space, certified
/// the same way (the QP balances those rows only; the normal `y` of an open pose lies
/// in them). `RankDeficient` then means a rank below `k`.
pub fn wrench_closure_in_rows(
    w_mat: &DMatrix<f64>,
    rows: &[usize],
    moment_scale: f64,
    settings: &crate::distribution::SolverSettings,
    evaluator: &mut MarginEvaluator,
) -> Closure {
    use crate::distribution::{Outcome, TensionDistributor};
    let m = match wrench_closure_margin_in_rows(w_mat, rows, moment_scale, evaluator) {
        Ok(m) => m,
        Err(_) => return Closure::RankDeficient,
    };
    let k = rows.len();
    let cols = &evaluator.columns;
    let scale: f64 = cols.iter().map(|w| norm(&w[..k])).sum();
    // NB: 0 = W 0 is a vertex of the zonotope, so the margin is >= 0, and 0 (within
    // rounding) when the origin is on its boundary: then the facet's normal y has
    // sum_i max(0, y.w_i) = 0 up to rounding, the certificate of an open pose.
    if m.value <= 0.0 {
        let worst = cols
            .iter()
            .map(|w| dot(&m.normal[..k], &w[..k]))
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
            for a in 0..k {
                s[a] += w[a];
            }
        }
        norm(&s[..k])
    };
    let eps = 0.5 * m.value / (sum + m.value);
    let limits = TensionLimits { min: eps, max: 1.0 };
    let mut qp = TensionDistributor::new(w_mat.ncols(), limits, settings.clone()).with_rows(rows);
    let mut t = vec![0.0; w_mat.ncols()];
    match qp.solve(w_mat, &Vector6::zeros(), &mut t).outcome {
        Outcome::Feasible if t.iter().all(|&x| x > 0.0) => Closure::Closed,
        _ => Closure::Uncertain,
    }
}

/// The next `k`-combination of `0..m` in lexicographic order; `false` after the last.
/// NB: the tests enumerate sets with it, in the order the prefix tree visits them.
#[cfg(test)]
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
