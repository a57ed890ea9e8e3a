//! Levenberg-Marquardt least squares with forward-difference Jacobians and box bounds,
//! solved through the eigen-decomposition of the column-scaled normal matrix (the SVD
//! of the scaled Jacobian) truncated so that directions the data cannot determine are
//! left alone instead of being fitted to noise.
//!
//! Bounds: a projected step (each trial is clipped into the box) with an active set (a
//! parameter at a bound whose gradient points out of the box is held there for the
//! step). Such a parameter is reported as at its bound, its standard error as if free.
//!
//! Covariance: `s^2 (J^T J)^+` over the determined directions, the same pseudo-inverse
//! whose diagonal gives the standard errors; a parameter the data cannot see has zero
//! rows and columns (its standard error is undefined), and a direction the data cannot
//! determine contributes nothing (it is not a measurement).

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// Singular values below this fraction of the largest (of the column-scaled Jacobian)
/// count as directions the data cannot determine: they are neither adjusted nor given
/// a standard error, and are reported with their parameter combination.
// NB: a direction 1000x weaker than the best-determined one (in the scaled Jacobian,
// where each parameter's column has norm 1) moves the prediction by 1/1000 of what the
// strongest does for the same relative change: on metre-sized lengths with mm noise
// that is a trade between parameters, not a measurement of each.
pub const RCOND: f64 = 1e-3;

/// A parameter whose whole range (half the width of its bounds, or 10^6 difference
/// steps where unbounded) changes the residual by less than this RMS per entry is one
/// the data cannot see: it is neither adjusted nor given an error.
// NB: in residual units (m for `fit`): 0.1 um, far below any encoder's resolution and
// far above the forward-difference bias of a parameter entering at second order
// (h / 2L ~ 1e-7 for h = 1e-6 and L ~ 1 m, times a range of 1 cm).
pub const UNSEEN_CHANGE: f64 = 1e-7;

/// The residual function: writes all residuals, `false` where it cannot be evaluated.
pub type ResidualFn<'a> = dyn Fn(&[f64], &mut [f64]) -> bool + Sync + 'a;

/// The result of one least-squares fit.
#[derive(Debug, Clone)]
pub struct LmFit {
    /// Fitted parameters.
    pub params: Vec<f64>,
    /// Standard errors: `sqrt(diag(s^2 (J^T J)^+))` over the determined directions, with
    /// `s^2 = SSR / (n - p)`.
    pub stderr: Vec<f64>,
    /// The covariance `s^2 (J^T J)^+` (row-major, `p x p`) over the determined
    /// directions: `sqrt` of its diagonal is `stderr` where that is defined; rows and
    /// columns of unseen parameters are zero.
    pub covariance: Vec<f64>,
    /// Sum of squared residuals over the fitted (training) entries.
    pub ssr: f64,
    /// Number of fitted residual entries.
    pub n: usize,
    /// Directions the data cannot determine at the solution.
    pub truncated: usize,
    /// Those directions: unit vectors over the parameters in scaled coordinates (each
    /// parameter's Jacobian column normalised).
    pub undetermined: Vec<Vec<f64>>,
    /// Parameters that lie (nearly) entirely in undetermined directions.
    pub unseen: Vec<bool>,
    /// Parameters at a bound at the solution.
    pub at_bound: Vec<bool>,
    /// Whether the iteration met its tolerance (rather than the iteration limit).
    pub converged: bool,
}

fn clamp(x: f64, (lo, hi): (f64, f64)) -> f64 {
    x.max(lo).min(hi)
}

/// Minimises the sum of squares of the entries of `f(p)` selected by `train`, starting
/// at `p0` (clipped into `bounds`), with forward-difference steps `steps` (one per
/// parameter). `f` writes all residuals into its output and returns `false` where the
/// model cannot be evaluated (such a point counts as infinitely bad). Returns `None` if
/// `f` fails at the start.
pub fn levenberg_marquardt(
    f: &ResidualFn,
    p0: &[f64],
    steps: &[f64],
    bounds: &[(f64, f64)],
    n_res: usize,
    train: &[bool],
) -> Option<LmFit> {
    let np = p0.len();
    let rows: Vec<usize> = (0..n_res).filter(|&i| train[i]).collect();
    let m = rows.len();
    let mut p: Vec<f64> = (0..np).map(|j| clamp(p0[j], bounds[j])).collect();
    let mut r = vec![0.0; n_res];
    if !f(&p, &mut r) {
        return None;
    }
    let ssr_of = |r: &[f64]| rows.iter().map(|&i| r[i] * r[i]).sum::<f64>();
    let mut ssr = ssr_of(&r);
    if np == 0 {
        return Some(LmFit {
            params: p,
            stderr: vec![],
            covariance: vec![],
            ssr,
            n: m,
            truncated: 0,
            undetermined: vec![],
            unseen: vec![],
            at_bound: vec![],
            converged: true,
        });
    }
    let mut lambda = -1.0;
    let mut converged = false;
    let mut rt = vec![0.0; n_res];
    let widths: Vec<f64> = (0..np)
        .map(|j| {
            let (lo, hi) = bounds[j];
            if lo.is_finite() && hi.is_finite() {
                0.5 * (hi - lo)
            } else {
                steps[j] * 1e6
            }
        })
        .collect();
    let mut jac = jacobian(f, &p, steps, bounds, &r, &rows);
    for _iter in 0..60 {
        let seen = visible(&jac, &widths);
        let rv = DVector::from_iterator(m, rows.iter().map(|&i| r[i]));
        // Descent of SSR is along -J^T r; a parameter at a bound with the descent
        // pointing out of the box is held (its column dropped for this step).
        let grad = jac.transpose() * &rv;
        let mut active = jac.clone();
        let mut held = vec![false; np];
        for j in 0..np {
            let (lo, hi) = bounds[j];
            if (p[j] <= lo && grad[j] > 0.0) || (p[j] >= hi && grad[j] < 0.0) || !seen[j] {
                active.column_mut(j).fill(0.0);
                held[j] = true;
            }
        }
        let dec = scaled_normal(&active);
        let smax = dec.smax();
        if smax == 0.0 {
            converged = true;
            break;
        }
        if lambda < 0.0 {
            lambda = 1e-4 * smax * smax;
        }
        // (J_s)^T r = V S U^T r: the projections of the residual on the directions.
        let jtr = dec.scaled_t(&active, &rv);
        let vtr = dec.v.transpose() * jtr;
        let mut improved = false;
        for _try in 0..12 {
            // Damped step in scaled coordinates: -V diag(1 / (s^2 + lambda)) V^T J_s^T r.
            let mut z = DVector::zeros(np);
            for k in 0..np {
                let s = dec.sv[k];
                if s > RCOND * smax {
                    z -= dec.v.column(k) * (vtr[k] / (s * s + lambda));
                }
            }
            // NB: a held parameter's step is zero up to rounding: made exact.
            let trial: Vec<f64> = (0..np)
                .map(|j| {
                    if held[j] {
                        p[j]
                    } else {
                        clamp(p[j] + z[j] / dec.scale[j], bounds[j])
                    }
                })
                .collect();
            if f(&trial, &mut rt) {
                let s_new = ssr_of(&rt);
                if s_new.is_finite() && s_new < ssr {
                    let rel = (ssr - s_new) / ssr.max(1e-300);
                    p = trial;
                    std::mem::swap(&mut r, &mut rt);
                    ssr = s_new;
                    lambda = (lambda / 3.0).max(1e-12 * smax * smax);
                    improved = true;
                    if rel < 1e-10 {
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
        if converged {
            break;
        }
        jac = jacobian(f, &p, steps, bounds, &r, &rows);
    }
    let at_bound: Vec<bool> = (0..np)
        .map(|j| {
            let (lo, hi) = bounds[j];
            let tol = 1e-9 * (hi - lo).min(1.0);
            p[j] <= lo + tol || p[j] >= hi - tol
        })
        .collect();
    let seen = visible(&jac, &widths);
    for (j, v) in seen.iter().enumerate() {
        if !v {
            jac.column_mut(j).fill(0.0);
        }
    }
    let (stderr, covariance, undetermined, unseen) = standard_errors(&jac, ssr, m);
    Some(LmFit {
        params: p,
        stderr,
        covariance,
        ssr,
        n: m,
        truncated: undetermined.len(),
        undetermined,
        unseen,
        at_bound,
        converged,
    })
}

/// Whether each parameter's range moves the residual by at least [`UNSEEN_CHANGE`].
fn visible(jac: &DMatrix<f64>, widths: &[f64]) -> Vec<bool> {
    let m = jac.nrows().max(1) as f64;
    (0..jac.ncols())
        .map(|j| jac.column(j).norm() / m.sqrt() * widths[j] >= UNSEEN_CHANGE)
        .collect()
}

/// The Jacobian of the training rows (columns in parallel); a step that would leave the
/// box is taken backwards.
fn jacobian(
    f: &ResidualFn,
    p: &[f64],
    steps: &[f64],
    bounds: &[(f64, f64)],
    r: &[f64],
    rows: &[usize],
) -> DMatrix<f64> {
    let cols: Vec<Vec<f64>> = (0..p.len())
        .into_par_iter()
        .map(|j| {
            let mut q = p.to_vec();
            let h = if p[j] + steps[j] > bounds[j].1 {
                -steps[j]
            } else {
                steps[j]
            };
            q[j] = p[j] + h;
            let mut buf = vec![0.0; r.len()];
            if f(&q, &mut buf) {
                rows.iter().map(|&i| (buf[i] - r[i]) / h).collect()
            } else {
                vec![0.0; rows.len()]
            }
        })
        .collect();
    DMatrix::from_fn(rows.len(), p.len(), |i, j| cols[j][i])
}

/// The eigen-decomposition of the column-scaled normal matrix `J_s^T J_s = V S^2 V^T`.
struct Scaled {
    scale: Vec<f64>,
    /// Singular values of `J_s`, one per column of `v`.
    sv: Vec<f64>,
    v: DMatrix<f64>,
}

impl Scaled {
    fn smax(&self) -> f64 {
        self.sv.iter().copied().fold(0.0, f64::max)
    }

    fn scaled_t(&self, jac: &DMatrix<f64>, r: &DVector<f64>) -> DVector<f64> {
        let mut g = jac.transpose() * r;
        for (j, s) in self.scale.iter().enumerate() {
            g[j] /= s;
        }
        g
    }
}

// NB: the normal matrix is p x p (p: tens of parameters) where the Jacobian is tens of
// thousands of rows: its eigen-decomposition costs nothing next to the SVD of the
// Jacobian, and squaring the condition number is harmless at RCOND = 1e-3 (1e-6 on the
// eigenvalues, far above rounding).
fn scaled_normal(jac: &DMatrix<f64>) -> Scaled {
    let np = jac.ncols();
    let scale: Vec<f64> = (0..np)
        .map(|j| {
            let s = jac.column(j).norm();
            if s > 0.0 {
                s
            } else {
                1.0
            }
        })
        .collect();
    let mut jtj = jac.transpose() * jac;
    for a in 0..np {
        for b in 0..np {
            jtj[(a, b)] /= scale[a] * scale[b];
        }
    }
    let eig = jtj.symmetric_eigen();
    let sv = eig.eigenvalues.iter().map(|e| e.max(0.0).sqrt()).collect();
    Scaled {
        scale,
        sv,
        v: eig.eigenvectors,
    }
}

/// Standard errors and the covariance (row-major) over the determined directions, the
/// undetermined directions, and which parameters lie (nearly) entirely in them.
type Errors = (Vec<f64>, Vec<f64>, Vec<Vec<f64>>, Vec<bool>);

fn standard_errors(jac: &DMatrix<f64>, ssr: f64, m: usize) -> Errors {
    let np = jac.ncols();
    let dec = scaled_normal(jac);
    let smax = dec.smax();
    let dof = m.saturating_sub(np).max(1);
    let s2 = ssr / dof as f64;
    let mut var = vec![0.0; np];
    // The scaled pseudo-inverse sum_k v_k v_k^T / s_k^2 over the determined directions.
    let mut inv = vec![0.0; np * np];
    let mut hidden = vec![0.0; np];
    let mut undetermined = Vec::new();
    for k in 0..np {
        let s = dec.sv[k];
        if smax > 0.0 && s > RCOND * smax {
            for (j, v) in var.iter_mut().enumerate() {
                *v += (dec.v[(j, k)] / s).powi(2);
            }
            for a in 0..np {
                for b in 0..np {
                    inv[a * np + b] += dec.v[(a, k)] * dec.v[(b, k)] / (s * s);
                }
            }
        } else {
            for (j, h) in hidden.iter_mut().enumerate() {
                *h += dec.v[(j, k)].powi(2);
            }
            let d: Vec<f64> = dec.v.column(k).iter().copied().collect();
            // A lone unseen parameter is reported as such, not as a combination.
            let lone = d
                .iter()
                .enumerate()
                .any(|(j, x)| x.abs() > 0.99 && jac.column(j).norm() == 0.0);
            if !lone {
                undetermined.push(d);
            }
        }
    }
    // NB: 0.9: a parameter mostly (not only) in the undetermined directions is one the
    // data cannot see; one sharing a direction with others is reported through it.
    let unseen: Vec<bool> = (0..np)
        .map(|j| hidden[j] > 0.9 || jac.column(j).norm() == 0.0)
        .collect();
    let stderr = (0..np)
        .map(|j| {
            if unseen[j] {
                f64::NAN
            } else {
                (s2 * var[j]).sqrt() / dec.scale[j]
            }
        })
        .collect();
    let mut covariance = vec![0.0; np * np];
    for a in 0..np {
        for b in 0..np {
            if !unseen[a] && !unseen[b] {
                // NB: the diagonal is `var`, summed as for the standard error: its
                // square root is that error up to the rounding of one division.
                let v = if a == b { var[a] } else { inv[a * np + b] };
                covariance[a * np + b] = s2 * v / (dec.scale[a] * dec.scale[b]);
            }
        }
    }
    (stderr, covariance, undetermined, unseen)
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
        let fit = levenberg_marquardt(
            &f,
            &[1.0, 0.0],
            &[1e-7, 1e-7],
            &[(f64::NEG_INFINITY, f64::INFINITY); 2],
            50,
            &[true; 50],
        )
        .unwrap();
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
        let fit = levenberg_marquardt(
            &f,
            &[0.5, 0.5],
            &[1e-6, 1e-6],
            &[(f64::NEG_INFINITY, f64::INFINITY); 2],
            10,
            &[true; 10],
        )
        .unwrap();
        assert!((fit.params[0] + fit.params[1] - 3.0).abs() < 1e-8);
        assert!((fit.params[0] - fit.params[1]).abs() < 1e-8);
        assert_eq!(fit.truncated, 1);
        // The direction is p0 - p1, and neither parameter alone is unseen.
        let d = &fit.undetermined[0];
        assert!((d[0] + d[1]).abs() < 1e-9 && (d[0].abs() - 0.5f64.sqrt()).abs() < 1e-9);
        assert_eq!(fit.unseen, [false, false]);
    }

    #[test]
    fn holds_a_parameter_at_its_bound() {
        // y = a + b x with a true a of -1 and a >= 0: a stays at 0, b takes up the rest
        // (the least squares of b alone), and a is reported at its bound.
        let xs: Vec<f64> = (0..20).map(|i| i as f64 * 0.1).collect();
        let f = |p: &[f64], out: &mut [f64]| {
            for (k, x) in xs.iter().enumerate() {
                out[k] = (-1.0 + 2.0 * x) - (p[0] + p[1] * x);
            }
            true
        };
        let b = [(0.0, 10.0), (f64::NEG_INFINITY, f64::INFINITY)];
        let fit = levenberg_marquardt(&f, &[0.5, 0.0], &[1e-7, 1e-7], &b, 20, &[true; 20]).unwrap();
        let sxy: f64 = xs.iter().map(|x| x * (-1.0 + 2.0 * x)).sum();
        let sxx: f64 = xs.iter().map(|x| x * x).sum();
        assert_eq!(fit.params[0], 0.0);
        assert!((fit.params[1] - sxy / sxx).abs() < 1e-6, "{:?}", fit.params);
        assert_eq!(fit.at_bound, [true, false]);
        assert!(fit.stderr.iter().all(|s| s.is_finite()));
    }

    #[test]
    fn an_unseen_parameter_is_not_moved() {
        // p1 does not enter the residual: it stays, is unseen, and has no error.
        let f = |p: &[f64], out: &mut [f64]| {
            for (k, o) in out.iter_mut().enumerate() {
                *o = k as f64 - p[0] * k as f64;
            }
            true
        };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let fit =
            levenberg_marquardt(&f, &[0.0, 0.3], &[1e-7, 1e-7], &[inf; 2], 8, &[true; 8]).unwrap();
        assert!((fit.params[0] - 1.0).abs() < 1e-8);
        assert_eq!(fit.params[1], 0.3);
        assert_eq!(fit.unseen, [false, true]);
        assert!(fit.stderr[1].is_nan());
    }

    /// `y = a + b x + c x^2` with a fixed pseudo-noise: linear least squares, whose
    /// covariance is `s^2 (X^T X)^-1` exactly (computed here from the design matrix,
    /// not from the fit's Jacobian).
    #[test]
    fn covariance_is_that_of_linear_least_squares() {
        let xs: Vec<f64> = (0..40).map(|i| i as f64 * 0.05).collect();
        let noise: Vec<f64> = (0..40)
            .map(|i| 0.01 * ((i * 7919 % 13) as f64 - 6.0))
            .collect();
        let ys: Vec<f64> = xs
            .iter()
            .zip(&noise)
            .map(|(x, e)| 1.0 - 0.5 * x + 0.25 * x * x + e)
            .collect();
        let f = |p: &[f64], out: &mut [f64]| {
            for (k, x) in xs.iter().enumerate() {
                out[k] = ys[k] - (p[0] + p[1] * x + p[2] * x * x);
            }
            true
        };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let fit =
            levenberg_marquardt(&f, &[0.0; 3], &[1e-6; 3], &[inf; 3], 40, &[true; 40]).unwrap();
        let x = DMatrix::from_fn(40, 3, |i, j| xs[i].powi(j as i32));
        let s2 = fit.ssr / 37.0;
        let want = (x.transpose() * &x).try_inverse().unwrap() * s2;
        for a in 0..3 {
            for b in 0..3 {
                let got = fit.covariance[a * 3 + b];
                let w = want[(a, b)];
                assert!(
                    (got - w).abs() <= 1e-6 * want[(a, a)].sqrt() * want[(b, b)].sqrt(),
                    "({a},{b}): {got} vs {w}"
                );
            }
            // The diagonal's square root is the standard error.
            let se = fit.covariance[a * 4].sqrt();
            assert!(
                (se - fit.stderr[a]).abs() <= 1e-12 * se,
                "{se} vs {}",
                fit.stderr[a]
            );
        }
    }

    /// A nonlinear model: the covariance against `s^2 (J^T J)^-1` from a central-
    /// difference Jacobian at the solution (a second way to differentiate), and positive
    /// semi-definite.
    #[test]
    fn covariance_matches_a_central_difference_jacobian() {
        let xs: Vec<f64> = (0..30).map(|i| i as f64 * 0.1).collect();
        let ys: Vec<f64> = xs
            .iter()
            .enumerate()
            .map(|(i, x)| 2.0 * (-0.7 * x).exp() + 0.3 + 0.02 * (i as f64 * 1.3).sin())
            .collect();
        let model = |p: &[f64], x: f64| p[0] * (p[1] * x).exp() + p[2];
        let f = |p: &[f64], out: &mut [f64]| {
            for (k, x) in xs.iter().enumerate() {
                out[k] = ys[k] - model(p, *x);
            }
            true
        };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let fit = levenberg_marquardt(
            &f,
            &[1.0, -0.1, 0.0],
            &[1e-7; 3],
            &[inf; 3],
            30,
            &[true; 30],
        )
        .unwrap();
        let p = &fit.params;
        let h = 1e-5;
        let jac = DMatrix::from_fn(30, 3, |i, j| {
            let (mut up, mut dn) = (p.clone(), p.clone());
            up[j] += h;
            dn[j] -= h;
            -(model(&up, xs[i]) - model(&dn, xs[i])) / (2.0 * h)
        });
        let want = (jac.transpose() * &jac).try_inverse().unwrap() * (fit.ssr / 27.0);
        for a in 0..3 {
            for b in 0..3 {
                let got = fit.covariance[a * 3 + b];
                let tol = 1e-4 * (want[(a, a)] * want[(b, b)]).sqrt();
                assert!(
                    (got - want[(a, b)]).abs() <= tol,
                    "({a},{b}): {got} vs {}",
                    want[(a, b)]
                );
            }
        }
        let c = DMatrix::from_row_slice(3, 3, &fit.covariance);
        assert!((&c - c.transpose()).norm() <= 1e-15 * c.norm());
        let norm = c.norm();
        let eig = c.symmetric_eigen();
        assert!(
            eig.eigenvalues.iter().all(|&e| e >= -1e-12 * norm),
            "{eig:?}"
        );
    }

    #[test]
    fn an_unseen_parameter_has_zero_covariance() {
        let f = |p: &[f64], out: &mut [f64]| {
            for (k, o) in out.iter_mut().enumerate() {
                *o = k as f64 + 0.1 * (k % 3) as f64 - p[0] * k as f64;
            }
            true
        };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let fit =
            levenberg_marquardt(&f, &[0.0, 0.3], &[1e-7, 1e-7], &[inf; 2], 8, &[true; 8]).unwrap();
        assert_eq!(fit.unseen, [false, true]);
        assert_eq!(&fit.covariance[1..], &[0.0, 0.0, 0.0]);
        assert!(fit.covariance[0] > 0.0);
    }
}
