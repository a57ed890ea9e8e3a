//! Feasibility under the calibration's uncertainty at one point ([`crate::uncertainty`]):
//! the fraction of parameter draws feasible there (sampled), or the capacity margin's
//! first-order worst case within `k` sigma (linear).
//!
//! Sampled: each draw is a whole config evaluated for its verdict only (no cable
//! response, margin or tilt), the same draws at every point (common random numbers).
//! Linear: with `Sigma = sum sigma_k^2 v_k v_k^T`, the margin's standard deviation to
//! first order is `sqrt(g^T Sigma g) = sqrt(sum (sigma_k g.v_k)^2)`, each `sigma_k g.v_k`
//! the central difference `(m(theta + sigma_k v_k) - m(theta - sigma_k v_k)) / 2` (a
//! secant over one sigma, not an infinitesimal step: the margin is piecewise smooth).

use super::point::{Analysis, PointEvaluator, PointRecord, PointStatus};
use crate::uncertainty::Method;

/// What a run carries to every point.
pub struct Robustness<'a> {
    /// Sampled or linear.
    pub method: Method,
    /// Sampled: one analysis per draw. Linear: the analyses at `+sigma_k v_k` and
    /// `-sigma_k v_k`, in pairs.
    pub analyses: Vec<Analysis<'a>>,
    /// Sampled: robust when `p_feasible >= confidence`.
    pub confidence: Option<f64>,
    /// Linear: sigmas of the worst case.
    pub k: f64,
}

impl<'a> Robustness<'a> {
    /// The robustness of `method` over the perturbed configs `configs` (the draws, or
    /// the linear method's `+-sigma_k v_k` pairs): each evaluated for its verdict only,
    /// and under the linear method for its capacity margin.
    pub fn new(
        method: Method,
        configs: &'a [crate::config::Config],
        confidence: Option<f64>,
        k: f64,
    ) -> Self {
        Robustness {
            method,
            analyses: configs
                .iter()
                .map(|c| {
                    Analysis::new(c)
                        .with_verdict_only(true)
                        .with_margin(method == Method::Linear)
                })
                .collect(),
            confidence,
            k,
        }
    }
}

/// A point's verdict under the uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobustPoint {
    /// Sampled: the fraction of draws feasible at the point.
    pub p_feasible: Option<f64>,
    /// Linear: the margin's first-order standard deviation (N).
    pub margin_sigma: Option<f64>,
    /// Linear: `margin - k margin_sigma` (N).
    pub worst_margin: Option<f64>,
    /// Robustly feasible: sampled, `p_feasible >= confidence` (when given); linear, the
    /// point feasible and `worst_margin > 0`.
    pub robust: Option<bool>,
}

/// The point `rec` (the nominal verdict at `position`) under `r`, with one evaluator
/// per analysis of `r` in `evals`.
pub fn assess(
    r: &Robustness<'_>,
    evals: &mut [PointEvaluator<'_>],
    rec: &PointRecord,
    position: [f64; 3],
) -> RobustPoint {
    match r.method {
        Method::Sampled => {
            let feasible = evals
                .iter_mut()
                .map(|e| e.evaluate(position).status == PointStatus::Feasible)
                .filter(|&f| f)
                .count();
            let p = feasible as f64 / evals.len().max(1) as f64;
            RobustPoint {
                p_feasible: Some(p),
                robust: r.confidence.map(|c| p >= c),
                ..RobustPoint::default()
            }
        }
        Method::Linear => {
            let nominal = rec.margin;
            let mut var = 0.0;
            let mut defined = nominal.is_some();
            for pair in evals.chunks_mut(2) {
                let (plus, minus) = pair.split_at_mut(1);
                match (plus[0].margin_at(position), minus[0].margin_at(position)) {
                    (Some(a), Some(b)) => var += (0.5 * (a - b)).powi(2),
                    _ => defined = false,
                }
            }
            let sigma = defined.then(|| var.sqrt());
            let worst = nominal.zip(sigma).map(|(m, s)| m - r.k * s);
            RobustPoint {
                margin_sigma: sigma,
                worst_margin: worst,
                // NB: a point whose margin (or a perturbed one) is undefined is not
                // called robust.
                robust: Some(rec.status == PointStatus::Feasible && worst.is_some_and(|w| w > 0.0)),
                ..RobustPoint::default()
            }
        }
    }
}
