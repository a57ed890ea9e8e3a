//! The `fit` loop end to end: declared model, selection, structure test, report and
//! fitted config.

use super::measurements::Measurements;
use super::robot::{fitted_config, Effect, RobotModel};
use super::selection::{select, Fitted};
use super::structure::{CORRELATION_Z, PERIODIC_FAP};
use super::{num, steps_table, Step, HOLDOUT_EVERY};
use crate::config::Config;
use crate::error::{Error, Result};
use serde_json::json;

/// What `fit` produces.
#[derive(Debug, Clone)]
pub struct FitOutcome {
    /// The report (the keys and more).
    pub report: serde_json::Value,
    /// The human-readable table.
    pub table: String,
    /// The fitted config text.
    pub fitted_toml: String,
    /// The steps, for callers that want them typed.
    pub steps: Vec<Step>,
    /// Whether structure remains.
    pub unexplained: bool,
}

fn summary(fit: &Fitted<Effect>, config: &Config) -> serde_json::Value {
    let n = config.cable_count();
    let m = fit.residual.len() / n.max(1);
    let mut per = serde_json::Map::new();
    for (i, r) in config.routes.iter().enumerate() {
        let (mut s0, mut n0, mut s1, mut n1, mut mx) = (0.0, 0, 0.0, 0, 0.0f64);
        for k in 0..m {
            let e = fit.residual[k * n + i];
            mx = mx.max(e.abs());
            if super::is_training(k) {
                s0 += e * e;
                n0 += 1;
            } else {
                s1 += e * e;
                n1 += 1;
            }
        }
        per.insert(
            r.name.clone(),
            json!({"rms": num((s0 / n0.max(1) as f64).sqrt()),
                   "holdout_rms": num((s1 / n1.max(1) as f64).sqrt()), "max": num(mx)}),
        );
    }
    let max = fit.residual.iter().fold(0.0f64, |a, e| a.max(e.abs()));
    json!({"rms": num(fit.rms), "holdout_rms": num(fit.holdout_rms), "max": num(max), "per_cable": per})
}

/// Runs the loop on `meas` from the declared `config` (whose text is `src`).
pub fn run_fit(config: &Config, src: &str, meas: &Measurements) -> Result<FitOutcome> {
    let n = config.cable_count();
    if meas.samples.len() < 2 * HOLDOUT_EVERY {
        return Err(Error::data(
            &meas.file,
            None,
            None,
            format!(
                "{} samples: at least {} are needed (every {HOLDOUT_EVERY}th is held out)",
                meas.samples.len(),
                2 * HOLDOUT_EVERY
            ),
            "",
        ));
    }
    let model = RobotModel::new(config, meas)?;
    let sel = select(&model).ok_or_else(|| {
        Error::data(
            &meas.file,
            None,
            None,
            "the declared model cannot be evaluated at the measured poses (a cable's anchor is inside its pulley or on its swivel axis)",
            "",
        )
    })?;
    let findings = model.structure(&sel.fitted.residual);
    let unexplained = !findings.is_empty();
    let mut sorted = findings.clone();
    sorted.sort_by(|a, b| b.strength.total_cmp(&a.strength));
    let evidence = if unexplained {
        let shown: Vec<String> = sorted.iter().take(6).map(|f| f.text.clone()).collect();
        format!(
            "{} finding(s) in the final residual; strongest: {}",
            sorted.len(),
            shown.join("; ")
        )
    } else {
        format!("no structure: every cable's residual has |r| sqrt(n) <= {CORRELATION_Z} against x, y, z, time, measured length and the squared pose coordinates, and no periodogram peak with false-alarm probability < {PERIODIC_FAP}")
    };
    let blocks = sel.fitted.blocks();
    let params: Vec<(Effect, Vec<crate::fit::Param>)> = blocks
        .iter()
        .map(|(e, _, _)| {
            let step = sel
                .steps
                .iter()
                .find(|s| s.removed.is_none() && s.effect == e.name());
            (*e, step.map(|s| s.parameters.clone()).unwrap_or_default())
        })
        .collect();
    let fitted_toml = fitted_config(src, config, &blocks, &params)
        .map_err(|e| Error::Internal(format!("cannot write the fitted config: {e}")))?;
    let report = json!({
        "declared": summary(&sel.declared, config),
        "steps": sel.steps.iter().map(Step::to_json).collect::<Vec<_>>(),
        "final": summary(&sel.fitted, config),
        "unexplained": unexplained,
        "evidence": evidence,
        "samples": meas.samples.len(),
        "cables": n,
        "holdout": format!("every {HOLDOUT_EVERY}th sample in file order (0-based index 4, 9, 14, ...) is held out of every fit"),
        "criterion": format!("forward selection: a candidate must lower BIC = n ln(SSR/n) + k ln(n) on the training entries by more than {} and lower the held-out RMS; the best held-out improvement is kept", super::selection::BIC_MARGIN),
        "tensions": model.tension_source.describe(),
        "unit": "m",
    });
    let mut table = format!(
        "fit: {} samples x {} cables, held out every {HOLDOUT_EVERY}th; tensions: {}\n",
        meas.samples.len(),
        n,
        model.tension_source.describe()
    );
    table.push_str(&steps_table(
        (sel.declared.rms, sel.declared.holdout_rms),
        &sel.steps,
        "mm",
        1e3,
    ));
    table.push_str(&format!("unexplained: {unexplained}: {evidence}\n"));
    Ok(FitOutcome {
        report,
        table,
        fitted_toml,
        steps: sel.steps,
        unexplained,
    })
}
