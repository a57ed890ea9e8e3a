//! Checking the model against measurement and finding what it lacks: predict the
//! measured cable lengths with the declared config (docs/model.md 2 geometry, docs/model.md 6
//! elongation), then add effects from a library one at a time while the data supports
//! them ([`selection`]), and test what remains for structure ([`structure`]). The DMA
//! counterpart (docs/model.md 7) is in [`dma`].
//!
//! Held-out samples: chosen by [`settings::Holdout`] (for `fit` by default the last
//! 20 % in time; for `dma` every fifth sample), held out of every fit and used only to
//! judge it.

pub mod dma;
pub mod effects;
pub mod lm;
pub mod measurements;
pub mod report;
pub mod robot;
pub mod sag;
pub mod selection;
pub mod settings;
pub mod structure;

#[cfg(test)]
mod findings_tests;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod trust_tests;

use serde::Serialize;

/// Every `HOLDOUT_EVERY`-th sample (the last of each group) is held out (`dma`).
pub const HOLDOUT_EVERY: usize = 5;

/// Twice the log-likelihood ratio above which two alternative forms of an effect (with
/// the same number of parameters) count as distinguishable: chi-squared, 1 degree of
/// freedom, p = 0.001.
pub const DISTINGUISH_CHI2: f64 = 10.83;

/// Whether sample `k` is used for fitting (`false`: held out).
pub fn is_training(k: usize) -> bool {
    k % HOLDOUT_EVERY != HOLDOUT_EVERY - 1
}

/// A fitted parameter with its standard error.
#[derive(Debug, Clone, Serialize)]
pub struct Param {
    /// Name as in the report (`radius`, `EA`, `P1.x`, `rho`, ...).
    pub name: String,
    /// Value (SI units).
    pub value: f64,
    /// Standard error (infinite, written as null, where the data cannot see it).
    pub stderr: f64,
    /// Whether the parameter ended at a bound of its range (then it is a fit, not a
    /// measurement).
    pub at_bound: bool,
    /// Whether the parameter was left out of the fit (the measured poses cannot see
    /// it; it keeps its declared value).
    pub left_out: bool,
}

impl Param {
    /// A parameter.
    pub fn new(name: impl Into<String>, value: f64, stderr: f64) -> Self {
        Param {
            name: name.into(),
            value,
            stderr,
            at_bound: false,
            left_out: false,
        }
    }
}

/// A parameter the fit held at a bound, and what the data asks for without it.
#[derive(Debug, Clone, Serialize)]
pub struct Bounded {
    /// Reported name (`C1`, `radius`, `P1.x`, ...).
    pub name: String,
    /// The bound it is held at (reported units).
    pub bound: f64,
    /// Its value in the same model fitted without the effect's range (only the
    /// physical floor kept, see [`effects::FitEffect::floor`]).
    pub unbounded: f64,
    /// That value's standard error.
    pub unbounded_stderr: f64,
}

/// An alternative form of a chosen effect and how it compares.
#[derive(Debug, Clone, Serialize)]
pub struct Alternative {
    /// Its variant (`linear`, `log`, ...).
    pub variant: String,
    /// Training RMS with the alternative in place of the chosen form.
    pub rms: f64,
    /// Held-out RMS with it.
    pub holdout_rms: f64,
    /// Log-likelihood of the chosen form minus that of the alternative.
    pub log_likelihood_ratio: f64,
    /// BIC of the alternative minus that of the chosen form.
    pub delta_bic: f64,
    /// Whether the data tells the two apart (same number of parameters:
    /// `2 ln LR > DISTINGUISH_CHI2`; otherwise a BIC difference above the margin).
    pub distinguishable: bool,
}

/// One step of the selection.
#[derive(Debug, Clone)]
pub struct Step {
    /// Effect name.
    pub effect: String,
    /// Variant of the effect, where it has alternatives.
    pub variant: Option<String>,
    /// Its parameters in the final joint fit.
    pub parameters: Vec<Param>,
    /// Training RMS before the step.
    pub rms_before: f64,
    /// Training RMS after.
    pub rms_after: f64,
    /// Held-out RMS before.
    pub holdout_rms_before: f64,
    /// Held-out RMS after.
    pub holdout_rms_after: f64,
    /// Change of the BIC (negative: better).
    pub delta_bic: f64,
    /// Parameter directions the data could not see (dropped by the SVD truncation).
    pub unobservable_directions: usize,
    /// The other forms of the same effect.
    pub alternatives: Vec<Alternative>,
    /// Why the effect was removed again by the backward pass (`None`: kept).
    pub removed: Option<String>,
    /// Why the backward pass switched the effect to another of its forms.
    pub switched: Option<String>,
    /// Parameters held at a physical bound (`effect.parameter`): the step is then a
    /// fit, not a finding.
    pub at_bound: Vec<String>,
    /// Those parameters with the values the data asks for without the bound.
    pub bounded: Vec<Bounded>,
    /// Parameters the data cannot see, left at their declared values.
    pub unseen: Vec<String>,
    /// Parameter combinations the data cannot determine (not adjusted).
    pub undetermined: Vec<String>,
}

impl Step {
    /// Whether the step is a finding: kept, and no parameter at a bound.
    pub fn is_finding(&self) -> bool {
        self.removed.is_none() && self.at_bound.is_empty()
    }

    /// The step as a JSON object with the report's keys.
    pub fn to_json(&self) -> serde_json::Value {
        let mut params = serde_json::Map::new();
        for p in &self.parameters {
            params.insert(
                p.name.clone(),
                serde_json::json!({"value": num(p.value), "stderr": num(p.stderr), "at_bound": p.at_bound, "left_out": p.left_out}),
            );
        }
        let mut v = serde_json::json!({
            "effect": self.effect,
            "parameters": params,
            "rms_before": num(self.rms_before),
            "rms_after": num(self.rms_after),
            "holdout_rms_before": num(self.holdout_rms_before),
            "holdout_rms_after": num(self.holdout_rms_after),
            "delta_bic": num(self.delta_bic),
            "unobservable_directions": self.unobservable_directions,
        });
        v["kept"] = serde_json::json!(self.removed.is_none());
        v["finding"] = serde_json::json!(self.is_finding());
        v["at_bound"] = serde_json::json!(self.at_bound);
        if !self.bounded.is_empty() {
            v["bounded"] = serde_json::json!(self
                .bounded
                .iter()
                .map(
                    |b| serde_json::json!({"parameter": b.name, "bound": num(b.bound),
                    "unbounded": num(b.unbounded), "unbounded_stderr": num(b.unbounded_stderr)})
                )
                .collect::<Vec<_>>());
        }
        v["unseen"] = serde_json::json!(self.unseen);
        v["undetermined"] = serde_json::json!(self.undetermined);
        if let Some(why) = &self.removed {
            v["removed"] = serde_json::json!(why);
        }
        if let Some(why) = &self.switched {
            v["switched"] = serde_json::json!(why);
        }
        if let Some(var) = &self.variant {
            v["variant"] = serde_json::json!(var);
        }
        if !self.alternatives.is_empty() {
            v["alternatives"] = serde_json::to_value(
                self.alternatives
                    .iter()
                    .map(|a| {
                        serde_json::json!({"variant": a.variant, "rms": num(a.rms),
                            "holdout_rms": num(a.holdout_rms),
                            "log_likelihood_ratio": num(a.log_likelihood_ratio),
                            "delta_bic": num(a.delta_bic),
                            "distinguishable": a.distinguishable})
                    })
                    .collect::<Vec<_>>(),
            )
            .unwrap_or_default();
        }
        v
    }
}

/// A finite number as JSON, anything else as null.
pub fn num(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// Formats a length in mm for tables.
pub fn mm(x: f64) -> String {
    if x.is_finite() {
        format!("{:.4}", x * 1e3)
    } else {
        "-".into()
    }
}

/// The human-readable table of a selection (for standard error); its last row is the
/// final model (`fin`: training and held-out RMS).
pub fn steps_table(
    declared: (f64, f64),
    steps: &[Step],
    fin: (f64, f64),
    unit: &str,
    scale: f64,
    verbose: bool,
) -> String {
    let mut s = String::new();
    let f = |x: f64| {
        if x.is_finite() {
            format!("{:.4}", x * scale)
        } else {
            "-".into()
        }
    };
    // NB: a step's name grows with its variant and a removal mark: the column takes
    // the longest, so the numbers stay aligned.
    let names: Vec<String> = steps
        .iter()
        .map(|st| {
            let mut name = match &st.variant {
                Some(v) => format!("+{} ({v})", st.effect),
                None => format!("+{}", st.effect),
            };
            if st.removed.is_some() {
                name.push_str(" [removed]");
            } else if !st.at_bound.is_empty() {
                name.push_str(" [at bound]");
            }
            name
        })
        .collect();
    let w = names
        .iter()
        .map(|n| n.chars().count())
        .max()
        .unwrap_or(0)
        .max(18);
    s.push_str(&format!(
        "{:<w$} {:>12} {:>12} {:>10}  parameters\n",
        "step",
        format!("rms {unit}"),
        format!("held-out {unit}"),
        "dBIC"
    ));
    s.push_str(&format!(
        "{:<w$} {:>12} {:>12} {:>10}\n",
        "declared",
        f(declared.0),
        f(declared.1),
        ""
    ));
    for (st, name) in steps.iter().zip(&names) {
        let params: Vec<String> = st
            .parameters
            .iter()
            .filter(|p| !p.left_out)
            .map(|p| {
                if p.stderr.is_nan() {
                    format!("{} = {:.6e} (unseen)", p.name, p.value)
                } else {
                    format!("{} = {:.6e} ± {:.1e}", p.name, p.value, p.stderr)
                }
            })
            .collect();
        s.push_str(&format!(
            "{:<w$} {:>12} {:>12} {:>10.1}  {}\n",
            name,
            f(st.rms_after),
            f(st.holdout_rms_after),
            st.delta_bic,
            params.join(", ")
        ));
    }
    s.push_str(&format!(
        "{:<w$} {:>12} {:>12} {:>10}  the kept steps together\n",
        "final",
        f(fin.0),
        f(fin.1),
        ""
    ));
    for st in steps.iter().filter(|_| verbose) {
        for a in &st.alternatives {
            let chosen = st.variant.as_deref().unwrap_or("");
            // NB: the ratio is the chosen form's over the other's; a negative one means
            // the other fits the training samples better (it has more parameters).
            let favoured = if a.log_likelihood_ratio >= 0.0 {
                chosen
            } else {
                a.variant.as_str()
            };
            s.push_str(&format!(
                "  {} ({chosen}) vs ({}): log-likelihood ratio {:.2} in favour of ({favoured}), BIC {:+.1} for ({}): {}\n",
                st.effect,
                a.variant,
                a.log_likelihood_ratio.abs(),
                a.delta_bic,
                a.variant,
                if a.distinguishable {
                    "the data tells them apart"
                } else {
                    "the data cannot tell them apart"
                }
            ));
        }
    }
    for st in steps.iter().filter(|_| verbose) {
        if let Some(why) = &st.switched {
            s.push_str(&format!("  {}: {why}\n", st.effect));
        }
    }
    for st in steps.iter().filter(|st| st.removed.is_none()) {
        if !st.at_bound.is_empty() {
            let asks: Vec<String> = st
                .bounded
                .iter()
                .map(|b| {
                    format!(
                        "{} held at {:.4e} (without the bound {:.4e} ± {:.1e})",
                        b.name, b.bound, b.unbounded, b.unbounded_stderr
                    )
                })
                .collect();
            let what = if asks.is_empty() {
                st.at_bound.join(", ")
            } else {
                asks.join(", ")
            };
            s.push_str(&format!(
                "  {}: at a bound, a fit and not a finding: {what}; widen the range (--bound {}=MIN:MAX, [fit.calibration]) if the robot can be so far from its config, else the model lacks something\n",
                st.effect, st.effect
            ));
        }
        if !st.unseen.is_empty() {
            s.push_str(&format!(
                "  {}: the data cannot see {} (left at the declared values)\n",
                st.effect,
                st.unseen.join(", ")
            ));
        }
    }
    // NB: a combination touches every step whose parameters it holds: said once.
    let mut undetermined: Vec<(&str, Vec<&str>)> = Vec::new();
    for st in steps.iter().filter(|st| st.removed.is_none()) {
        for d in &st.undetermined {
            match undetermined.iter_mut().find(|(u, _)| u == d) {
                Some((_, effects)) => effects.push(&st.effect),
                None => undetermined.push((d, vec![&st.effect])),
            }
        }
    }
    if verbose {
        for (d, effects) in &undetermined {
            s.push_str(&format!(
                "  undetermined, not adjusted ({}): {d}\n",
                effects.join(", ")
            ));
        }
    } else if !undetermined.is_empty() {
        let mut effects: Vec<&str> = undetermined.iter().flat_map(|(_, e)| e.clone()).collect();
        effects.dedup();
        effects.sort_unstable();
        effects.dedup();
        s.push_str(&format!(
            "  {} parameter combination(s) of {} the data cannot determine, not adjusted (--verbose and the report's `undetermined` list them)\n",
            undetermined.len(),
            effects.join(", ")
        ));
    }
    let removed: Vec<&Step> = steps.iter().filter(|st| st.removed.is_some()).collect();
    if verbose {
        for st in &removed {
            s.push_str(&format!(
                "  {}: {}\n",
                st.effect,
                st.removed.as_deref().unwrap_or("")
            ));
        }
    } else if !removed.is_empty() {
        let names: Vec<&str> = removed.iter().map(|st| st.effect.as_str()).collect();
        s.push_str(&format!(
            "  removed after the later steps (no longer lower BIC and the held-out RMS): {}\n",
            names.join(", ")
        ));
    }
    s
}
