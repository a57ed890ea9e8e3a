//! Levenberg-Marquardt least squares with forward-difference Jacobians, solved through a
//! truncated SVD of the column-scaled Jacobian so that directions the data cannot see
//! are left alone instead of being fitted to noise.

use nalgebra::DMatrix;

/// Singular values below this fraction of the largest (of the column-scaled Jacobian)
/// count as directions the data cannot see.
// NB: forward differences carry a relative error of ~1e-8, so directions weaker than
// ~1e-7 are numerical noise; 1e-6 leaves a margin.
pub const RCOND: f64 = 1e-6;

/// The result of one least-squares fit.
#[derive(Debug, Clone)]
pub struct LmFit {
    /// Fitted parameters.
    pub params: Vec<f64>,
    /// Standard errors: `sqrt(diag(s^2 (J^T J)^+))` with `s^2 = SSR / (n - p)`.
    pub stderr: Vec<f64>,
    /// Sum of squared residuals over the fitted (training) entries.
    pub ssr: f64,
    /// Number of fitted residual entries.
    pub n: usize,
    /// Directions dropped by the SVD truncation at the solution.
    pub truncated: usize,
    /// Whether the iteration met its tolerance (rather than the iteration limit).
    pub converged: bool,
}

/// Minimises the sum of squares of the entries of `f(p)` selected by `train`, starting
/// at `p0`, with forward-difference steps `steps` (one per parameter). `f` writes all
/// residuals into its output and returns `false` where the model cannot be evaluated
/// (such a point counts as infinitely bad). Returns `None` if `f` fails at `p0`.
pub fn levenberg_marquardt(
    f: &dyn Fn(&[f64], &mut [f64]) -> bool,
    p0: &[f64],
    steps: &[f64],
    n_res: usize,
    train: &[bool],
) -> Option<LmFit> {
    let np = p0.len();
    let rows: Vec<usize> = (0..n_res).filter(|&i| train[i]).collect();
    let m = rows.len();
    let mut r = vec![0.0; n_res];
    if !f(p0, &mut r) {
        return None;
    }
    let ssr_of = |r: &[f64]| rows.iter().map(|&i| r[i] * r[i]).sum::<f64>();
    let mut p = p0.to_vec();
    let mut ssr = ssr_of(&r);
    if np == 0 {
        return Some(LmFit {
            params: p,
            stderr: vec![],
            ssr,
            n: m,
            truncated: 0,
            converged: true,
        });
    }
    let mut lambda = -1.0;
    let mut converged = false;
    let mut rt = vec![0.0; n_res];
    let mut jac = jacobian(f, &p, steps, &r, &rows, &mut rt);
    for _iter in 0..60 {
        let (scale, svd) = scaled_svd(&jac);
        let sv = &svd.singular_values;
        let smax = sv.max();
        if smax == 0.0 {
            converged = true;
            break;
        }
        if lambda < 0.0 {
            lambda = 1e-4 * smax * smax;
        }
        let u = svd.u.as_ref().expect("u requested");
        let vt = svd.v_t.as_ref().expect("v_t requested");
        let rv = nalgebra::DVector::from_iterator(m, rows.iter().map(|&i| r[i]));
        let utr = u.transpose() * &rv;
        let mut improved = false;
        for _try in 0..12 {
            // Damped step in scaled coordinates: -V diag(s / (s^2 + lambda)) U^T r.
            let mut z = nalgebra::DVector::zeros(np);
            for k in 0..sv.len() {
                if sv[k] > RCOND * smax {
                    let c = sv[k] / (sv[k] * sv[k] + lambda) * utr[k];
                    z -= vt.row(k).transpose() * c;
                }
            }
            let trial: Vec<f64> = (0..np).map(|j| p[j] + z[j] / scale[j]).collect();
            if f(&trial, &mut rt) {
                let s_new = ssr_of(&rt);
                if s_new.is_finite() && s_new < ssr {
                    let rel = (ssr - s_new) / ssr.max(1e-300);
                    p = trial;
                    std::mem::swap(&mut r, &mut rt);
                    ssr = s_new;
                    lambda = (lambda / 3.0).max(1e-12 * smax * smax);
                    improved = true;
                    if rel < 1e-12 {
                        converged = true;
                    }
                    break;
                }
            }
            lambda *= 4.0;
        }
        if !improved {
            // No downhill step at any damping: a minimum to working precision.
            converged = true;
        }
        jac = jacobian(f, &p, steps, &r, &rows, &mut rt);
        if converged {
            break;
        }
    }
    let (stderr, truncated) = standard_errors(&jac, ssr, m);
    Some(LmFit {
        params: p,
        stderr,
        ssr,
        n: m,
        truncated,
        converged,
    })
}

fn jacobian(
    f: &dyn Fn(&[f64], &mut [f64]) -> bool,
    p: &[f64],
    steps: &[f64],
    r: &[f64],
    rows: &[usize],
    buf: &mut [f64],
) -> DMatrix<f64> {
    let mut jac = DMatrix::zeros(rows.len(), p.len());
    let mut q = p.to_vec();
    for j in 0..p.len() {
        q[j] = p[j] + steps[j];
        if f(&q, buf) {
            for (row, &i) in rows.iter().enumerate() {
                jac[(row, j)] = (buf[i] - r[i]) / steps[j];
            }
        }
        q[j] = p[j];
    }
    jac
}

fn scaled_svd(jac: &DMatrix<f64>) -> (Vec<f64>, nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>) {
    let scale: Vec<f64> = (0..jac.ncols())
        .map(|j| {
            let s = jac.column(j).norm();
            if s > 0.0 {
                s
            } else {
                1.0
            }
        })
        .collect();
    let mut js = jac.clone();
    for (j, s) in scale.iter().enumerate() {
        js.column_mut(j).unscale_mut(*s);
    }
    (scale, js.svd(true, true))
}

/// Standard errors from the Jacobian at the solution and the residual variance; a
/// parameter whose column is zero (the data does not see it) gets an infinite error.
fn standard_errors(jac: &DMatrix<f64>, ssr: f64, m: usize) -> (Vec<f64>, usize) {
    let np = jac.ncols();
    let (scale, svd) = scaled_svd(jac);
    let sv = &svd.singular_values;
    let smax = sv.max();
    let vt = svd.v_t.as_ref().expect("v_t requested");
    let dof = m.saturating_sub(np).max(1);
    let s2 = ssr / dof as f64;
    let mut truncated = 0;
    let mut var = vec![0.0; np];
    for k in 0..sv.len() {
        if smax > 0.0 && sv[k] > RCOND * smax {
            for j in 0..np {
                var[j] += (vt[(k, j)] / sv[k]).powi(2);
            }
        } else {
            truncated += 1;
        }
    }
    let stderr = (0..np)
        .map(|j| {
            if jac.column(j).norm() == 0.0 {
                f64::INFINITY
            } else {
                (s2 * var[j]).sqrt() / scale[j]
            }
        })
        .collect();
    (stderr, truncated)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_an_exponential_with_errors() {
        // y = a exp(b x) + noise-free; the fit must find a, b exactly.
        let xs: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let ys: Vec<f64> = xs.iter().map(|x| 2.0 * (-0.7 * x).exp()).collect();
        let f = |p: &[f64], out: &mut [f64]| {
            for (k, x) in xs.iter().enumerate() {
                out[k] = ys[k] - p[0] * (p[1] * x).exp();
            }
            true
        };
        let fit = levenberg_marquardt(&f, &[1.0, 0.0], &[1e-7, 1e-7], 50, &[true; 50]).unwrap();
        assert!((fit.params[0] - 2.0).abs() < 1e-6, "{:?}", fit.params);
        assert!((fit.params[1] + 0.7).abs() < 1e-6, "{:?}", fit.params);
    }

    #[test]
    fn leaves_unseen_directions_alone() {
        // Only p0 + p1 is observable: the truncated step keeps p0 - p1 where it was.
        let f = |p: &[f64], out: &mut [f64]| {
            for (k, o) in out.iter_mut().enumerate() {
                *o = 3.0 + k as f64 * 0.0 - (p[0] + p[1]);
            }
            true
        };
        let fit = levenberg_marquardt(&f, &[0.5, 0.5], &[1e-6, 1e-6], 10, &[true; 10]).unwrap();
        assert!((fit.params[0] + fit.params[1] - 3.0).abs() < 1e-8);
        assert!((fit.params[0] - fit.params[1]).abs() < 1e-8);
        assert_eq!(fit.truncated, 1);
    }
}
