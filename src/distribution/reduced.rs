//! The tension distribution of a motion pattern ([`crate::motion`]) that balances only
//! some rows of the wrench. The exact solver and its certificates are written for six
//! rows of full rank; rather than a second solver, each row left out is replaced by a
//! virtual cable of its own, the unit column of that row, whose tension the wrench fixes
//! at `t_min`: `[W_r 0; 0 I] (t, v) = (w_r, t_min)`. The virtual tensions are constant,
//! so the optimum, a Farkas certificate and every check of the padded problem are those
//! of `W_r t = w_r` within the limits, certified as before.

use super::{Solve, TensionDistributor, TensionLimits};
use nalgebra::{DMatrix, Vector6};

/// The padded problem's buffers and the distributor of its `n + 6 - r` cables.
pub(super) struct Reduced {
    /// The rows left out, each given a virtual cable.
    dropped: Vec<usize>,
    n: usize,
    w_mat: DMatrix<f64>,
    t: Vec<f64>,
    pub(super) inner: TensionDistributor,
}

impl Reduced {
    /// For `n` cables balancing the rows `kept` (increasing, each < 6); `None` when they
    /// are all six.
    pub(super) fn new(
        n: usize,
        kept: &[usize],
        inner: impl Fn(usize) -> TensionDistributor,
    ) -> Option<Self> {
        let dropped: Vec<usize> = (0..6).filter(|r| !kept.contains(r)).collect();
        if dropped.is_empty() {
            return None;
        }
        let m = n + dropped.len();
        let mut w_mat = DMatrix::zeros(6, m);
        for (j, &r) in dropped.iter().enumerate() {
            w_mat[(r, n + j)] = 1.0;
        }
        Some(Reduced {
            dropped,
            n,
            w_mat,
            t: vec![0.0; m],
            inner: inner(m),
        })
    }

    /// The padded matrix and wrench of `w_mat` and `w`.
    fn pad(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        limits: &TensionLimits,
    ) -> Vector6<f64> {
        let n = self.n;
        self.w_mat.columns_mut(0, n).copy_from(w_mat);
        let mut wr = *w;
        for &r in &self.dropped {
            self.w_mat.row_mut(r).columns_mut(0, n).fill(0.0);
            wr[r] = limits.min;
        }
        wr
    }

    /// [`TensionDistributor::solve`] of the balanced rows; `t` gets the real cables'
    /// tensions.
    pub(super) fn solve(&mut self, w_mat: &DMatrix<f64>, w: &Vector6<f64>, t: &mut [f64]) -> Solve {
        let limits = *self.inner.limits();
        let wr = self.pad(w_mat, w, &limits);
        let s = self.inner.solve(&self.w_mat, &wr, &mut self.t);
        t.copy_from_slice(&self.t[..self.n]);
        s
    }

    /// [`TensionDistributor::solve_without_upper_limit`] of the balanced rows.
    pub(super) fn solve_without_upper_limit(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        t: &mut [f64],
    ) -> Solve {
        let limits = *self.inner.limits();
        let wr = self.pad(w_mat, w, &limits);
        let s = self
            .inner
            .solve_without_upper_limit(&self.w_mat, &wr, &mut self.t);
        t.copy_from_slice(&self.t[..self.n]);
        s
    }

    /// [`TensionDistributor::solve_within`] of the balanced rows: each virtual cable
    /// within the common limits (the wrench fixes it at `t_min`).
    pub(super) fn solve_within(
        &mut self,
        w_mat: &DMatrix<f64>,
        w: &Vector6<f64>,
        lo: &[f64],
        hi: &[f64],
        t: &mut [f64],
    ) -> Solve {
        let limits = *self.inner.limits();
        let wr = self.pad(w_mat, w, &limits);
        let extra = self.dropped.len();
        let lo_p: Vec<f64> = lo
            .iter()
            .copied()
            .chain(std::iter::repeat_n(limits.min, extra))
            .collect();
        let hi_p: Vec<f64> = hi
            .iter()
            .copied()
            .chain(std::iter::repeat_n(limits.max, extra))
            .collect();
        let s = self
            .inner
            .solve_within(&self.w_mat, &wr, &lo_p, &hi_p, &mut self.t);
        t.copy_from_slice(&self.t[..self.n]);
        s
    }
}
