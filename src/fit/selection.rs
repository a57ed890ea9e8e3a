//! Forward stepwise selection of effects: at each step every remaining candidate is fitted
//! jointly with the effects already chosen; among those that pass the information
//! criterion the one with the best held-out improvement is kept. Stops when no candidate
//! passes.
//!
//! Criterion: the Bayesian information criterion on the training entries,
//! `BIC = n ln(SSR / n) + k ln n`; a candidate passes when it lowers the BIC by more
//! than [`BIC_MARGIN`] and lowers the held-out RMS (the held-out criterion decides:
//! the BIC counts correlated residual entries as independent). A candidate whose
//! parameters the data cannot see at all, or that the model refuses
//! ([`Model::check`]), is not accepted.

use super::lm::{levenberg_marquardt, LmFit};
use super::{Param, Step};
use rayon::prelude::*;

/// A candidate must lower the BIC by more than this to be accepted.
// NB: 10 is "very strong evidence" on the Kass-Raftery scale; with k ln n on top it
// keeps the rate of effects found in pure noise far below one per cent.
pub const BIC_MARGIN: f64 = 10.0;

/// Where the parameters of one effect start and how they are differentiated.
#[derive(Debug, Clone)]
pub struct Layout {
    /// Internal parameter names (for messages).
    pub names: Vec<String>,
    /// Starting values.
    pub initial: Vec<f64>,
    /// Forward-difference steps.
    pub steps: Vec<f64>,
}

/// A model whose residual the selection loop works on.
pub trait Model: Sync {
    /// One effect (a variant may be an alternative form of the same named effect).
    type Effect: Copy + PartialEq + std::fmt::Debug + Send + Sync;
    /// Effects that are always part of the model (not selected, not reported as steps).
    fn base(&self) -> Vec<Self::Effect>;
    /// The candidates, in a fixed order.
    fn candidates(&self) -> Vec<Self::Effect>;
    /// The effect's name in the report; alternatives share it.
    fn name(&self, e: Self::Effect) -> &'static str;
    /// The variant, for effects with alternatives (`"log"`, `"linear"`).
    fn variant(&self, _e: Self::Effect) -> Option<&'static str> {
        None
    }
    /// Parameters of the effect.
    fn layout(&self, e: Self::Effect) -> Layout;
    /// Bounds of the effect's parameters (default: none).
    fn bounds(&self, e: Self::Effect) -> Vec<(f64, f64)> {
        vec![(f64::NEG_INFINITY, f64::INFINITY); self.layout(e).initial.len()]
    }
    /// The effect's ranges with only what is physical kept (a radius >= 0, EA > 0):
    /// the fit that says what the data asks for where a bound stopped a parameter
    /// (default: none).
    fn unbounded(&self, e: Self::Effect) -> Vec<(f64, f64)> {
        vec![(f64::NEG_INFINITY, f64::INFINITY); self.layout(e).initial.len()]
    }
    /// The effect's parameters left out of every fit (held at their layout's initial
    /// values): those the measured poses cannot see, such as a planar robot's
    /// out-of-plane pulley coordinates (default: none).
    fn left_out(&self, e: Self::Effect) -> Vec<bool> {
        vec![false; self.layout(e).initial.len()]
    }
    /// Tikhonov weights of the effect's parameters around their layout's initial values
    /// (the prior's `noise / sigma` per parameter; `None`: no prior).
    fn prior(&self, _e: Self::Effect) -> Option<Vec<f64>> {
        None
    }
    /// Training masks of a blocked cross-validation (empty: [`Model::train`] alone).
    fn folds(&self) -> &[Vec<bool>] {
        &[]
    }
    /// Whether candidate `e` may be tried on top of `current` while `remaining` are
    /// still candidates (default: always); a refinement of another effect waits for it.
    fn ready(
        &self,
        _e: Self::Effect,
        _current: &[Self::Effect],
        _remaining: &[Self::Effect],
    ) -> bool {
        true
    }
    /// The most parameters a model may have: the distinct poses the training samples
    /// hold (default: no limit).
    fn max_parameters(&self) -> usize {
        usize::MAX
    }
    /// Why a fitted model is refused (`None`: acceptable).
    fn check(&self, _effects: &[(Self::Effect, &[f64])]) -> Option<String> {
        None
    }
    /// Number of residual entries.
    fn n_residuals(&self) -> usize;
    /// Which entries are fitted (`true`) and which are held out.
    fn train(&self) -> &[bool];
    /// Writes measured minus predicted into `out`; `false` if the model cannot be
    /// evaluated at these parameters.
    fn residuals(&self, effects: &[(Self::Effect, &[f64])], out: &mut [f64]) -> bool;
    /// The parameters as reported (units and transforms of the field).
    fn report_params(&self, e: Self::Effect, values: &[f64], stderr: &[f64]) -> Vec<Param>;
}

/// The effects of a fitted model with their parameters.
#[derive(Debug, Clone)]
pub struct Fitted<E> {
    /// Effects in the order they were added (base first).
    pub effects: Vec<E>,
    /// Concatenated parameters.
    pub params: Vec<f64>,
    /// Their standard errors.
    pub stderr: Vec<f64>,
    /// Their covariance, row-major over `params` (see [`LmFit::covariance`]).
    pub covariance: Vec<f64>,
    /// Parameters per effect.
    pub sizes: Vec<usize>,
    /// Training RMS.
    pub rms: f64,
    /// Held-out RMS.
    pub holdout_rms: f64,
    /// Training SSR and count (for the criterion).
    pub ssr: f64,
    /// Number of training entries.
    pub n: usize,
    /// Directions dropped as unobservable.
    pub truncated: usize,
    /// Those directions: unit vectors over all parameters (scaled coordinates).
    pub undetermined: Vec<Vec<f64>>,
    /// Parameters the data cannot see (left at their start).
    pub unseen: Vec<bool>,
    /// Parameters at a bound.
    pub at_bound: Vec<bool>,
    /// Parameters left out of the fit ([`Model::left_out`]); also `unseen`.
    pub left_out: Vec<bool>,
    /// The residual over all entries.
    pub residual: Vec<f64>,
}

impl<E: Copy> Fitted<E> {
    /// Parameter slices per effect.
    pub fn blocks(&self) -> Vec<(E, &[f64], &[f64])> {
        let mut at = 0;
        self.effects
            .iter()
            .zip(&self.sizes)
            .map(|(e, &k)| {
                let b = (*e, &self.params[at..at + k], &self.stderr[at..at + k]);
                at += k;
                b
            })
            .collect()
    }

    /// Parameter slices per effect, without errors.
    pub fn param_blocks(&self) -> Vec<(E, &[f64])> {
        self.blocks().into_iter().map(|(e, p, _)| (e, p)).collect()
    }

    /// Names of all parameters: `effect.parameter` (the layout's names).
    pub fn names<M: Model<Effect = E>>(&self, model: &M) -> Vec<String> {
        self.effects
            .iter()
            .flat_map(|e| {
                let name = model.name(*e);
                model
                    .layout(*e)
                    .names
                    .into_iter()
                    .map(move |n| format!("{name}.{n}"))
            })
            .collect()
    }

    /// The BIC of this fit.
    pub fn bic(&self) -> f64 {
        let n = self.n.max(1) as f64;
        n * (self.ssr.max(1e-300) / n).ln() + self.adjusted() as f64 * n.ln()
    }

    /// The number of parameters the fit adjusts (those not left out).
    pub fn adjusted(&self) -> usize {
        self.left_out.iter().filter(|l| !**l).count()
    }
}

/// Fits `effects` jointly, each starting from `start` where given (else its layout),
/// within the model's bounds and with its priors.
pub fn fit_effects<M: Model>(
    model: &M,
    effects: &[M::Effect],
    start: &[Option<Vec<f64>>],
) -> Option<Fitted<M::Effect>> {
    fit_effects_relaxed(model, effects, start, None)
}

/// [`fit_effects`] with the effect at index `relax` (if any) fitted within its
/// [`Model::unbounded`] ranges instead of its bounds.
pub fn fit_effects_relaxed<M: Model>(
    model: &M,
    effects: &[M::Effect],
    start: &[Option<Vec<f64>>],
    relax: Option<usize>,
) -> Option<Fitted<M::Effect>> {
    let layouts: Vec<Layout> = effects.iter().map(|e| model.layout(*e)).collect();
    let sizes: Vec<usize> = layouts.iter().map(|l| l.initial.len()).collect();
    let mut p0 = Vec::new();
    let mut steps = Vec::new();
    let mut bounds = Vec::new();
    // (parameter, centre, weight) of each prior row.
    let mut priors: Vec<(usize, f64, f64)> = Vec::new();
    let mut fixed: Vec<bool> = Vec::new();
    for (k, l) in layouts.iter().enumerate() {
        fixed.extend(model.left_out(effects[k]));
        let at = p0.len();
        match start.get(k).and_then(|s| s.as_ref()) {
            Some(s) => p0.extend_from_slice(s),
            None => p0.extend_from_slice(&l.initial),
        }
        steps.extend_from_slice(&l.steps);
        if relax == Some(k) {
            bounds.extend(model.unbounded(effects[k]));
        } else {
            bounds.extend(model.bounds(effects[k]));
        }
        if let Some(w) = model.prior(effects[k]) {
            priors.extend(
                w.iter()
                    .enumerate()
                    .map(|(j, w)| (at + j, l.initial[j], *w)),
            );
        }
    }
    let n_res = model.n_residuals();
    let f = |p: &[f64], out: &mut [f64]| {
        let mut blocks = Vec::with_capacity(effects.len());
        let mut at = 0;
        for (e, &k) in effects.iter().zip(&sizes) {
            blocks.push((*e, &p[at..at + k]));
            at += k;
        }
        for (q, &(j, c, w)) in priors.iter().enumerate() {
            out[n_res + q] = (p[j] - c) * w;
        }
        model.residuals(&blocks, &mut out[..n_res])
    };
    let with_priors = |mask: &[bool]| {
        let mut t = mask.to_vec();
        t.extend(std::iter::repeat_n(true, priors.len()));
        t
    };
    let n_all = n_res + priors.len();
    let LmFit {
        params,
        stderr,
        covariance,
        n,
        truncated,
        undetermined,
        unseen,
        at_bound,
        ..
    } = lm_with_fixed(
        &f,
        &p0,
        &steps,
        &bounds,
        &fixed,
        n_all,
        &with_priors(model.train()),
    )?;
    let mut all = vec![0.0; n_all];
    if !f(&params, &mut all) {
        return None;
    }
    let residual = all[..n_res].to_vec();
    let (rms, mut holdout_rms) = split_rms(&residual, model.train());
    // NB: the criterion's SSR and count are the data's, without the prior rows.
    let n = n - priors.len();
    let ssr = rms * rms * n as f64;
    if !model.folds().is_empty() {
        // Blocked cross-validation: each block's held-out RMS from a fit to the others,
        // started at the fit to all samples; the criterion is their mean.
        let folds = model.folds();
        let hold: Vec<f64> = folds
            .par_iter()
            .map(|mask| {
                let fit = lm_with_fixed(
                    &f,
                    &params,
                    &steps,
                    &bounds,
                    &fixed,
                    n_all,
                    &with_priors(mask),
                )?;
                let mut out = vec![0.0; n_all];
                f(&fit.params, &mut out).then(|| split_rms(&out[..n_res], mask).1)
            })
            .collect::<Option<Vec<f64>>>()?;
        holdout_rms = hold.iter().sum::<f64>() / hold.len() as f64;
    }
    Some(Fitted {
        effects: effects.to_vec(),
        params,
        stderr,
        covariance,
        sizes,
        rms,
        holdout_rms,
        ssr,
        n,
        truncated,
        undetermined,
        unseen,
        at_bound,
        left_out: fixed,
        residual,
    })
}

/// [`levenberg_marquardt`] over the parameters not `fixed` (those stay at `p0`); the
/// result over all parameters, a fixed one unseen with a NaN error, zero covariance and
/// no part in any undetermined direction.
fn lm_with_fixed(
    f: &super::lm::ResidualFn,
    p0: &[f64],
    steps: &[f64],
    bounds: &[(f64, f64)],
    fixed: &[bool],
    n_res: usize,
    train: &[bool],
) -> Option<LmFit> {
    if !fixed.iter().any(|x| *x) {
        return levenberg_marquardt(f, p0, steps, bounds, n_res, train);
    }
    let free: Vec<usize> = (0..p0.len()).filter(|&j| !fixed[j]).collect();
    let pick = |v: &[f64]| free.iter().map(|&j| v[j]).collect::<Vec<f64>>();
    let full = |q: &[f64]| {
        let mut p = p0.to_vec();
        for (a, &j) in free.iter().enumerate() {
            p[j] = q[a];
        }
        p
    };
    let g = |q: &[f64], out: &mut [f64]| f(&full(q), out);
    let fb: Vec<(f64, f64)> = free.iter().map(|&j| bounds[j]).collect();
    let fit = levenberg_marquardt(&g, &pick(p0), &pick(steps), &fb, n_res, train)?;
    let np = p0.len();
    let nf = free.len();
    let mut stderr = vec![f64::NAN; np];
    let mut covariance = vec![0.0; np * np];
    let mut unseen = vec![true; np];
    let mut at_bound = vec![false; np];
    for (a, &j) in free.iter().enumerate() {
        stderr[j] = fit.stderr[a];
        unseen[j] = fit.unseen[a];
        at_bound[j] = fit.at_bound[a];
        for (b, &k) in free.iter().enumerate() {
            covariance[j * np + k] = fit.covariance[a * nf + b];
        }
    }
    let undetermined = fit
        .undetermined
        .iter()
        .map(|d| {
            let mut v = vec![0.0; np];
            for (a, &j) in free.iter().enumerate() {
                v[j] = d[a];
            }
            v
        })
        .collect();
    Some(LmFit {
        params: full(&fit.params),
        stderr,
        covariance,
        undetermined,
        unseen,
        at_bound,
        ..fit
    })
}

/// RMS over training entries and over held-out entries.
pub fn split_rms(residual: &[f64], train: &[bool]) -> (f64, f64) {
    let (mut s0, mut n0, mut s1, mut n1) = (0.0, 0usize, 0.0, 0usize);
    for (r, &t) in residual.iter().zip(train) {
        if t {
            s0 += r * r;
            n0 += 1;
        } else {
            s1 += r * r;
            n1 += 1;
        }
    }
    (
        (s0 / n0.max(1) as f64).sqrt(),
        if n1 == 0 {
            f64::NAN
        } else {
            (s1 / n1 as f64).sqrt()
        },
    )
}

/// Alternatives of a chosen effect: (effect, training SSR, held-out RMS, BIC).
type Alternatives<E> = Vec<(E, f64, f64, f64)>;

/// A move of the backward pass: the effect's index, its replacement (`None`: removal)
/// and the fit after the move.
type Move<E> = (usize, Option<E>, Fitted<E>);

/// A candidate and its fit (`None`: it could not be fitted).
type Tried<E> = (E, Option<Fitted<E>>);

/// A passing candidate's fit and its alternatives.
type Candidate<E> = (Fitted<E>, Alternatives<E>);

/// The outcome of the selection.
#[derive(Debug, Clone)]
pub struct Selection<E> {
    /// The declared model (base effects only).
    pub declared: Fitted<E>,
    /// The steps taken.
    pub steps: Vec<Step>,
    /// The final joint fit.
    pub fitted: Fitted<E>,
    /// Candidates refused, with why.
    pub refused: Vec<(String, String)>,
}

/// Runs the forward selection from the base effects.
pub fn select<M: Model>(model: &M) -> Option<Selection<M::Effect>> {
    let base = model.base();
    let declared = fit_effects(model, &base, &[])?;
    let mut current = declared.clone();
    let mut remaining = model.candidates();
    let mut steps = Vec::new();
    let mut refused: Vec<(String, String)> = Vec::new();
    let mut open = false;
    loop {
        let mut best: Option<Candidate<M::Effect>> = None;
        let mut tried: Vec<(M::Effect, Fitted<M::Effect>)> = Vec::new();
        // NB: a refinement waits for what it refines, unless nothing else passes
        // (then the round is tried again with it: lags of opposite signs per cable
        // need no common lag).
        let ready: Vec<M::Effect> = remaining
            .iter()
            .copied()
            .filter(|&c| open || model.ready(c, &current.effects, &remaining))
            .collect();
        let fits: Vec<Tried<M::Effect>> = ready
            .par_iter()
            .map(|&c| {
                let mut effects = current.effects.clone();
                effects.push(c);
                let mut start: Vec<Option<Vec<f64>>> = current
                    .blocks()
                    .iter()
                    .map(|(_, p, _)| Some(p.to_vec()))
                    .collect();
                start.push(None);
                (c, fit_effects(model, &effects, &start))
            })
            .collect();
        for (c, fit) in fits {
            let Some(fit) = fit else { continue };
            if fit.adjusted() > model.max_parameters() {
                note(
                    &mut refused,
                    model,
                    c,
                    format!(
                        "with it the model has {} parameters, more than the {} distinct poses of the training samples",
                        fit.adjusted(),
                        model.max_parameters()
                    ),
                );
                continue;
            }
            // The candidate's own parameters, all unseen: it adds nothing the data sees.
            let own = fit.sizes.last().copied().unwrap_or(0);
            if own > 0 && fit.unseen[fit.unseen.len() - own..].iter().all(|u| *u) {
                note(
                    &mut refused,
                    model,
                    c,
                    "the data cannot see any of its parameters".into(),
                );
                continue;
            }
            if let Some(why) = model.check(&fit.param_blocks()) {
                note(&mut refused, model, c, why);
                continue;
            }
            tried.push((c, fit));
        }
        for (_, fit) in &tried {
            let passes = fit.bic() < current.bic() - BIC_MARGIN
                && fit.holdout_rms.is_finite()
                && fit.holdout_rms < current.holdout_rms;
            let passes =
                passes || (!fit.holdout_rms.is_finite() && fit.bic() < current.bic() - BIC_MARGIN);
            if !passes {
                continue;
            }
            let better = match &best {
                None => true,
                Some((b, _)) => {
                    if fit.holdout_rms.is_finite() {
                        fit.holdout_rms < b.holdout_rms
                    } else {
                        fit.ssr < b.ssr
                    }
                }
            };
            if better {
                best = Some((fit.clone(), Vec::new()));
            }
        }
        let Some((mut fit, _)) = best else {
            if !open && ready.len() < remaining.len() {
                open = true;
                continue;
            }
            break;
        };
        open = false;
        // Among the forms of the chosen effect that pass, the one with the lowest BIC
        // (for forms with the same number of parameters: the better fit).
        let name = model.name(*fit.effects.last().expect("a candidate was added"));
        for (o, f) in &tried {
            if model.name(*o) == name && f.bic() < fit.bic() && f.bic() < current.bic() - BIC_MARGIN
            {
                fit = f.clone();
            }
        }
        let chosen = *fit.effects.last().expect("a candidate was added");
        let alts: Alternatives<M::Effect> = tried
            .iter()
            .filter(|(o, _)| *o != chosen && model.name(*o) == name)
            .map(|(o, f)| (*o, f.ssr, f.holdout_rms, f.bic()))
            .collect();
        let mut step = Step {
            effect: model.name(chosen).to_string(),
            variant: model.variant(chosen).map(str::to_string),
            parameters: Vec::new(),
            rms_before: current.rms,
            rms_after: fit.rms,
            holdout_rms_before: current.holdout_rms,
            holdout_rms_after: fit.holdout_rms,
            delta_bic: fit.bic() - current.bic(),
            unobservable_directions: fit.truncated,
            alternatives: Vec::new(),
            removed: None,
            switched: None,
            at_bound: Vec::new(),
            bounded: Vec::new(),
            unseen: Vec::new(),
            undetermined: Vec::new(),
        };
        {
            let blocks = fit.blocks();
            let (e, p, se) = blocks[blocks.len() - 1];
            step.parameters = model.report_params(e, p, se);
        }
        for (o, ssr, hold, bic) in alts {
            let lr = fit.n as f64 * (ssr / fit.ssr).ln();
            let same_size = model.layout(o).initial.len() == model.layout(chosen).initial.len();
            step.alternatives.push(super::Alternative {
                variant: model.variant(o).unwrap_or("").to_string(),
                rms: (ssr / fit.n.max(1) as f64).sqrt(),
                holdout_rms: hold,
                log_likelihood_ratio: lr / 2.0,
                delta_bic: bic - fit.bic(),
                // Same number of parameters: twice the log-likelihood ratio against
                // chi-squared; otherwise the BIC difference against the margin.
                distinguishable: if same_size {
                    lr > super::DISTINGUISH_CHI2
                } else {
                    bic - fit.bic() > BIC_MARGIN
                },
            });
        }
        remaining.retain(|c| model.name(*c) != model.name(chosen));
        current = fit;
        steps.push(step);
    }
    // Backward pass: an effect that no longer lowers the BIC by BIC_MARGIN given the
    // effects added after it is removed (it stood in for them), and an effect whose
    // other form now has the lower BIC is switched to it. The move with the lowest
    // BIC is made first; repeated until no move applies.
    let all = model.candidates();
    let mut switches = 0;
    loop {
        let base_len = base.len();
        // (index, replacement or None for removal, fit)
        let mut best: Option<Move<M::Effect>> = None;
        for j in base_len..current.effects.len() {
            let start_without: Vec<Option<Vec<f64>>> = current
                .blocks()
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != j)
                .map(|(_, (_, p, _))| Some(p.to_vec()))
                .collect();
            let mut effects = current.effects.clone();
            effects.remove(j);
            if let Some(fit) = fit_effects(model, &effects, &start_without) {
                // Removed when it no longer passes either test given the later steps.
                let held_no_worse = fit.holdout_rms.is_finite()
                    && current.holdout_rms.is_finite()
                    && fit.holdout_rms <= current.holdout_rms;
                if (fit.bic() < current.bic() + BIC_MARGIN || held_no_worse)
                    && best.as_ref().is_none_or(|(_, _, b)| fit.bic() < b.bic())
                {
                    best = Some((j, None, fit));
                }
            }
            // NB: bounded so that two forms cannot trade places for ever.
            if switches >= 2 * all.len() {
                continue;
            }
            let e = current.effects[j];
            for &alt in all
                .iter()
                .filter(|a| **a != e && model.name(**a) == model.name(e))
            {
                let mut effects = current.effects.clone();
                effects[j] = alt;
                let mut start: Vec<Option<Vec<f64>>> = current
                    .blocks()
                    .iter()
                    .map(|(_, p, _)| Some(p.to_vec()))
                    .collect();
                start[j] = None;
                if let Some(fit) = fit_effects(model, &effects, &start) {
                    if fit.bic() < current.bic()
                        && best.as_ref().is_none_or(|(_, _, b)| fit.bic() < b.bic())
                    {
                        best = Some((j, Some(alt), fit));
                    }
                }
            }
        }
        let Some((j, replacement, fit)) = best else {
            break;
        };
        let name = model.name(current.effects[j]);
        let dbic = current.bic() - fit.bic();
        let from = model.variant(current.effects[j]).unwrap_or("");
        if let Some(step) = steps
            .iter_mut()
            .find(|s| s.effect == name && s.removed.is_none())
        {
            match replacement {
                None => {
                    step.removed = Some(format!(
                        "removed after the later steps: with them in place it changes the BIC by {dbic:+.1} (an effect must lower it by more than {BIC_MARGIN}) and the held-out RMS from {:.6e} to {:.6e} without it (an effect must lower it)",
                        current.holdout_rms, fit.holdout_rms
                    ));
                }
                Some(alt) => {
                    switches += 1;
                    let to = model.variant(alt).unwrap_or("");
                    step.variant = Some(to.to_string());
                    // The step-time comparison no longer describes the chosen form.
                    step.alternatives.clear();
                    step.switched = Some(format!(
                        "switched from the {from} form after the later steps: the {to} form lowers the BIC by {dbic:.1} more"
                    ));
                }
            }
        }
        current = fit;
    }
    // Parameters of the kept steps as they stand in the final joint fit, with what the
    // identifiability analysis says about them.
    let names = current.names(model);
    let blocks = current.blocks();
    let mut at = 0;
    for (k, (e, p, s)) in blocks.iter().enumerate() {
        let range = at..at + current.sizes[k];
        at += current.sizes[k];
        if k < base.len() {
            continue;
        }
        if let Some(step) = steps
            .iter_mut()
            .find(|st| st.removed.is_none() && st.effect == model.name(*e))
        {
            step.parameters = model.report_params(*e, p, s);
            let flags = &current.at_bound[range.clone()];
            mark_at_bound(&mut step.parameters, flags);
            mark_left_out(&mut step.parameters, &current.left_out[range.clone()]);
            if flags.iter().any(|b| *b) {
                // NB: a bound is not an answer: the same model with this effect's range
                // opened up says what the data asks for.
                let start: Vec<Option<Vec<f64>>> =
                    blocks.iter().map(|(_, p, _)| Some(p.to_vec())).collect();
                if let Some(free) = fit_effects_relaxed(model, &current.effects, &start, Some(k)) {
                    let fb = free.blocks();
                    let (_, fp, fs) = fb[k];
                    let asked = model.report_params(*e, fp, fs);
                    step.bounded = step
                        .parameters
                        .iter()
                        .zip(&asked)
                        .filter(|(p, _)| p.at_bound)
                        .map(|(p, a)| super::Bounded {
                            name: p.name.clone(),
                            bound: p.value,
                            unbounded: a.value,
                            unbounded_stderr: a.stderr,
                        })
                        .collect();
                }
            }
            step.at_bound = range
                .clone()
                .filter(|&j| current.at_bound[j])
                .map(|j| names[j].clone())
                .collect();
            // NB: left-out parameters are said once for the whole fit, not per step.
            step.unseen = range
                .clone()
                .filter(|&j| current.unseen[j] && !current.left_out[j])
                .map(|j| names[j].clone())
                .collect();
            step.undetermined = current
                .undetermined
                .iter()
                .filter(|d| range.clone().any(|j| d[j].abs() > COMBINATION_SHOWN))
                .map(|d| combination(d, &names))
                .collect();
            step.unobservable_directions = step.undetermined.len();
        }
    }
    Some(Selection {
        declared,
        steps,
        fitted: current,
        refused,
    })
}

/// Sets [`super::Param::at_bound`] of reported parameters from the internal ones'
/// flags: one to one where the counts agree, else (one internal parameter reported in
/// several forms, as rho and rho^2) any flag marks them all.
fn mark_at_bound(params: &mut [super::Param], flags: &[bool]) {
    let any = flags.iter().any(|b| *b);
    let same = params.len() == flags.len();
    for (j, p) in params.iter_mut().enumerate() {
        p.at_bound = if same { flags[j] } else { any };
    }
}

/// Sets [`super::Param::left_out`] of reported parameters (one to one where the counts
/// agree; else only when every internal parameter is left out).
fn mark_left_out(params: &mut [super::Param], flags: &[bool]) {
    let all = flags.iter().all(|b| *b);
    let same = params.len() == flags.len();
    for (j, p) in params.iter_mut().enumerate() {
        p.left_out = if same { flags[j] } else { all };
    }
}

/// Components of an undetermined direction smaller than this are not shown.
pub const COMBINATION_SHOWN: f64 = 0.1;

/// An undetermined direction as text: `0.71 P1.x - 0.70 length_offset.P1`, largest
/// components first (scaled coordinates: each parameter in units of its effect on the
/// prediction).
pub fn combination(d: &[f64], names: &[String]) -> String {
    let mut terms: Vec<(f64, &String)> = d
        .iter()
        .zip(names)
        .filter(|(v, _)| v.abs() > COMBINATION_SHOWN)
        .map(|(v, n)| (*v, n))
        .collect();
    terms.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
    let sign = terms.first().map(|t| t.0.signum()).unwrap_or(1.0);
    let mut s = String::new();
    for (i, (v, n)) in terms.iter().enumerate() {
        let v = v * sign;
        if i == 0 {
            s.push_str(&format!("{v:.2} {n}"));
        } else {
            s.push_str(&format!(
                " {} {:.2} {n}",
                if v < 0.0 { '-' } else { '+' },
                v.abs()
            ));
        }
    }
    s
}

/// Records a refused candidate (once per effect and reason).
fn note<M: Model>(refused: &mut Vec<(String, String)>, model: &M, e: M::Effect, why: String) {
    let name = match model.variant(e) {
        Some(v) => format!("{} ({v})", model.name(e)),
        None => model.name(e).to_string(),
    };
    if !refused.iter().any(|(n, w)| *n == name && *w == why) {
        refused.push((name, why));
    }
}
