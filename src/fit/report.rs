//! The `fit` loop end to end: declared model, selection, structure test, report and
//! fitted config.

use super::measurements::Measurements;
use super::robot::{fitted_config, Effect, RobotModel};
use super::selection::{fit_effects, select, Fitted, Model};
use super::settings::FitSettings;
use super::structure::{CORRELATION_Z, PERIODIC_FAP};
use super::{num, steps_table, Step};
use crate::config::Config;
use crate::error::{Error, Result};
use serde_json::json;

/// What `fit` produces.
#[derive(Debug, Clone)]
pub struct FitOutcome {
    /// The report (the keys and more).
    pub report: serde_json::Value,
    /// The human-readable table, one page: the steps, one line per left-out,
    /// at-bound or unseen parameter group, and the verdict.
    pub table: String,
    /// The table with every alternative form, undetermined combination and removal
    /// reason (`fit --verbose`).
    pub details: String,
    /// The fitted config text.
    pub fitted_toml: String,
    /// The steps, for callers that want them typed.
    pub steps: Vec<Step>,
    /// Whether structure remains.
    pub unexplained: bool,
}

fn summary(fit: &Fitted<Effect>, config: &Config, train: &[bool]) -> serde_json::Value {
    let n = config.cable_count();
    let m = fit.residual.len() / n.max(1);
    let mut per = serde_json::Map::new();
    for (i, r) in config.routes.iter().enumerate() {
        let (mut s0, mut n0, mut s1, mut n1, mut mx) = (0.0, 0, 0.0, 0, 0.0f64);
        for k in 0..m {
            let e = fit.residual[k * n + i];
            mx = mx.max(e.abs());
            if train[k * n + i] {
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
                   "holdout_rms": if n1 == 0 { serde_json::Value::Null } else { num((s1 / n1 as f64).sqrt()) },
                   "max": num(mx)}),
        );
    }
    let max = fit.residual.iter().fold(0.0f64, |a, e| a.max(e.abs()));
    json!({"rms": num(fit.rms), "holdout_rms": num(fit.holdout_rms), "max": num(max), "per_cable": per})
}

/// Twice-sided: a chi-square excess with `z` above this (p < 0.001, one-sided) calls the
/// residual larger than the stated noise.
pub const NOISE_Z: f64 = 3.09;

/// The final residual against the stated noise: `(ratio of the RMS to the expected
/// RMS, Wilson-Hilferty z of the chi-square)`; `None` without a stated noise.
fn noise_test(
    model: &RobotModel,
    fit: &Fitted<Effect>,
    meas: &Measurements,
    config: &Config,
    settings: &FitSettings,
) -> Option<(f64, f64, f64)> {
    let sl = settings.noise_length.unwrap_or(0.0);
    let st = settings.noise_tension.unwrap_or(0.0);
    if settings.noise_length.is_none() && settings.noise_tension.is_none() {
        return None;
    }
    // A tension error dT changes the stretched length by l dT / EA: the fitted 1/EA,
    // else the declared one.
    let c = fit
        .blocks()
        .iter()
        .find(|(e, _, _)| e.name() == "elasticity")
        .map(|(_, p, _)| p[0])
        .or_else(|| config.cable_law.axial_rigidity().map(|ea| 1.0 / ea))
        .unwrap_or(0.0);
    let n = config.cable_count();
    let train = model.train();
    let (mut chi2, mut count, mut var_sum) = (0.0, 0usize, 0.0);
    for (j, r) in fit.residual.iter().enumerate() {
        if !train[j] {
            continue;
        }
        let l = meas.samples[j / n].lengths[j % n].abs();
        let var = sl * sl + (st * l * c).powi(2);
        if var <= 0.0 {
            return None;
        }
        chi2 += r * r / var;
        var_sum += var;
        count += 1;
    }
    let dof = count.saturating_sub(fit.params.len()).max(1) as f64;
    let a = 2.0 / (9.0 * dof);
    let z = ((chi2 / dof).cbrt() - (1.0 - a)) / a.sqrt();
    let expected = (var_sum / count.max(1) as f64).sqrt();
    Some((fit.rms / expected, z, expected))
}

/// The final model's covariance as the report's `covariance` object: the internal
/// parameters by name (`effect.parameter`, the names `analyze --uncertainty` reads),
/// their values and standard errors, and the matrix `s^2 (J^T J)^+` (rows in the order
/// of the names). A parameter the data cannot see has a null standard error and zero
/// rows and columns; one at a bound keeps the error and covariance it would have free.
pub fn covariance_json(fit: &Fitted<Effect>, model: &RobotModel) -> serde_json::Value {
    let names = fit.names(model);
    let np = names.len();
    let matrix: Vec<Vec<serde_json::Value>> = (0..np)
        .map(|a| (0..np).map(|b| num(fit.covariance[a * np + b])).collect())
        .collect();
    json!({
        "parameters": names,
        "values": fit.params.iter().map(|&v| num(v)).collect::<Vec<_>>(),
        "stderr": fit.stderr.iter().map(|&v| num(v)).collect::<Vec<_>>(),
        "matrix": matrix,
        "at_bound": fit.at_bound,
        "unseen": fit.unseen,
        "left_out": fit.left_out,
        "description": "covariance s^2 (J^T J)^+ of the final model's internal parameters (units of `values`: m, rad, 1/N, ...), over the directions the data determines; sqrt of the diagonal is `stderr`; unseen parameters have zero rows and columns, parameters at a bound the covariance they would have free",
    })
}

/// The declared robot the fit started from: its name, cables, pulley points and
/// anchors (m), so that a report is not applied to another robot
/// (`analyze --uncertainty` checks it, [`crate::uncertainty::Uncertainty::from_report`]).
pub fn robot_json(config: &Config) -> serde_json::Value {
    let v = |p: &nalgebra::Vector3<f64>| json!([num(p.x), num(p.y), num(p.z)]);
    json!({
        "name": config.name,
        "cables": config.routes.iter().map(|r| r.name.clone()).collect::<Vec<_>>(),
        "pulleys": config.routes.iter().map(|r| v(&r.pulley.point)).collect::<Vec<_>>(),
        "anchors": config.routes.iter().map(|r| v(&r.anchor)).collect::<Vec<_>>(),
    })
}

/// The calibration uncertainty of every family that has one: the stated value or the
/// documented default, whether it was stated, and the range it gives (a stated
/// `bounds` replaces the range).
fn calibration_json(config: &Config, settings: &FitSettings) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    for e in Effect::ALL.iter().filter(|e| e.imp().calibrated()) {
        let stated = settings.calibration(e.name());
        let Some(u) = stated.or_else(|| e.imp().calibration(config)) else {
            continue;
        };
        let range = super::effects::CALIBRATION_SIGMAS * u;
        out.insert(
            e.name().to_string(),
            json!({"sigma": num(u), "stated": stated.is_some(), "range": [num(-range), num(range)],
                   "prior": stated.is_some()}),
        );
    }
    serde_json::Value::Object(out)
}

/// Runs the loop on `meas` from the declared `config` (whose text is `src`) with the
/// user's `settings`.
pub fn run_fit(
    config: &Config,
    src: &str,
    meas: &Measurements,
    settings: &FitSettings,
) -> Result<FitOutcome> {
    let n = config.cable_count();
    if meas.samples.len() < 10 {
        return Err(Error::data(
            &meas.file,
            None,
            None,
            format!(
                "{} samples: at least 10 are needed (some are held out)",
                meas.samples.len()
            ),
            "",
        ));
    }
    let mut model = RobotModel::new(config, meas, settings)?;
    let holdout = settings.holdout.unwrap_or_default();
    let has_priors = !settings.priors.is_empty() || !settings.calibration.is_empty();
    if has_priors && settings.noise_length.is_none() {
        // NB: without a stated noise the priors weigh against the declared model's
        // residual: a prior of sigma then counts as much as one such residual entry
        // off by its RMS.
        let declared = fit_effects(&model, &model.base(), &[]).ok_or_else(|| {
            Error::Unmet(format!(
                "{}: the declared model cannot be evaluated at the measured poses",
                meas.file
            ))
        })?;
        model.prior_scale = declared.rms;
    }
    let sel = select(&model).ok_or_else(|| {
        Error::data(
            &meas.file,
            None,
            None,
            "the declared model cannot be evaluated at the measured poses (a cable's anchor is inside its pulley or on its swivel axis)",
            "",
        )
    })?;
    if let Some(why) = model.check(&sel.fitted.param_blocks()) {
        return Err(Error::Unmet(format!(
            "{}: the fitted model is refused: {why}",
            meas.file
        )));
    }
    let findings = model.structure(&sel.fitted.residual);
    let noise = noise_test(&model, &sel.fitted, meas, config, settings);
    let noise_unexplained = noise.is_some_and(|(_, z, _)| z > NOISE_Z);
    let unexplained = !findings.is_empty() || noise_unexplained;
    let mut sorted = findings.clone();
    sorted.sort_by(|a, b| b.strength.total_cmp(&a.strength));
    let mut evidence = if !findings.is_empty() {
        let shown: Vec<String> = sorted.iter().take(6).map(|f| f.text.clone()).collect();
        format!(
            "{} finding(s) in the final residual; strongest: {}",
            sorted.len(),
            shown.join("; ")
        )
    } else {
        format!("no structure: every cable's residual has |r| sqrt(n) <= {CORRELATION_Z} against x, y, z, time, measured length and the squared pose coordinates, and no periodogram peak with false-alarm probability < {PERIODIC_FAP}")
    };
    if let Some((ratio, z, expected)) = noise {
        evidence.push_str(&format!(
            "; noise: training RMS {:.4} mm is {ratio:.2} times the stated noise {:.4} mm (chi-square z = {z:.1}, {} {NOISE_Z})",
            sel.fitted.rms * 1e3,
            expected * 1e3,
            if z > NOISE_Z { ">" } else { "<=" }
        ));
    }
    let blocks = sel.fitted.blocks();
    let params: Vec<(Effect, Vec<crate::fit::Param>)> = blocks
        .iter()
        .map(|(e, p, se)| {
            let step = sel
                .steps
                .iter()
                .find(|s| s.removed.is_none() && s.effect == e.name());
            (
                *e,
                step.map(|s| s.parameters.clone())
                    .unwrap_or_else(|| model.report_params(*e, p, se)),
            )
        })
        .collect();
    let fitted_toml = fitted_config(src, config, &blocks, &params)
        .map_err(|e| Error::Internal(format!("cannot write the fitted config: {e}")))?;
    let zero = model.relative.then(|| {
        let (e, p, se) = blocks[0];
        let ps = model.report_params(e, p, se);
        serde_json::Value::Object(
            ps.iter()
                .map(|q| {
                    (
                        q.name.clone(),
                        json!({"value": num(q.value), "stderr": num(q.stderr)}),
                    )
                })
                .collect(),
        )
    });
    let tried: Vec<&str> = {
        let mut v: Vec<&str> = model.candidates().iter().map(|e| e.name()).collect();
        v.dedup();
        v
    };
    let bounds: serde_json::Map<String, serde_json::Value> = model
        .candidates()
        .iter()
        .chain(model.base().iter())
        .map(|e| {
            let b = model.bounds(*e);
            let names = model.layout(*e).names;
            (
                match e.variant() {
                    Some(v) => format!("{}.{v}", e.name()),
                    None => e.name().to_string(),
                },
                serde_json::Value::Object(
                    names
                        .iter()
                        .zip(b)
                        .map(|(n, (lo, hi))| (n.clone(), json!([num(lo), num(hi)])))
                        .collect(),
                ),
            )
        })
        .collect();
    let covariance = covariance_json(&sel.fitted, &model);
    let report = json!({
        "declared": summary(&sel.declared, config, model.train()),
        "steps": sel.steps.iter().map(Step::to_json).collect::<Vec<_>>(),
        "final": summary(&sel.fitted, config, model.train()),
        "unexplained": unexplained,
        "evidence": evidence,
        "noise": noise.map(|(ratio, z, expected)| json!({
            "expected_rms": num(expected), "ratio": num(ratio), "chi2_z": num(z),
            "unexplained": z > NOISE_Z,
        })),
        "samples": meas.samples.len(),
        "cables": n,
        "holdout": holdout.to_string(),
        "holdout_description": holdout.describe(),
        "criterion": format!("forward selection: a candidate must lower BIC = n ln(SSR/n) + k ln(n) on the training entries by more than {} and lower the held-out RMS; the best held-out improvement is kept", super::selection::BIC_MARGIN),
        "tensions": model.tension_source.describe(),
        "relative_encoders": model.relative,
        "encoder_zero": zero,
        "tried": tried,
        "fixed": settings.fix,
        "priors": settings.priors.iter().map(|(f, s)| (f.clone(), json!(s))).collect::<serde_json::Map<_, _>>(),
        "prior_scale": if has_priors { num(model.prior_scale) } else { serde_json::Value::Null },
        "calibration": calibration_json(config, settings),
        "bounds": bounds,
        "refused": sel.refused.iter().map(|(e, w)| json!({"effect": e, "why": w})).collect::<Vec<_>>(),
        "unit": "m",
        "warnings": meas.warnings,
        "left_out": model.span,
        "covariance": covariance,
        "robot": robot_json(config),
    });
    let mut table = format!(
        "fit: {} samples x {} cables, held out: {}; tensions: {}\n",
        meas.samples.len(),
        n,
        holdout.describe(),
        model.tension_source.describe()
    );
    for w in &meas.warnings {
        table.push_str(&format!("warning: {w}\n"));
    }
    if let Some(line) = &model.span {
        table.push_str(&format!("{line}\n"));
    }
    if let Some((e, _)) = params.first().filter(|_| model.relative) {
        let list: Vec<String> = params[0]
            .1
            .iter()
            .map(|p| format!("{} = {:.6e} ± {:.1e}", p.name, p.value, p.stderr))
            .collect();
        table.push_str(&format!(
            "relative encoders: {} fitted in every model (not a finding): {}\n",
            e.name(),
            list.join(", ")
        ));
    }
    if has_priors {
        let list: Vec<String> = settings
            .priors
            .iter()
            .chain(
                settings
                    .calibration
                    .iter()
                    .filter(|(f, _)| !settings.priors.iter().any(|(g, _)| g == f)),
            )
            .map(|(f, s)| format!("{f} = {s}"))
            .collect();
        table.push_str(&format!(
            "priors (1 sigma, Tikhonov rows weighted by {:.4} mm): {}\n",
            model.prior_scale * 1e3,
            list.join(", ")
        ));
    }
    // NB: one page by default (the table, a line per left-out, at-bound or unseen
    // group, the verdict); `details` adds every alternative, combination and reason.
    let page = |verbose: bool| {
        let mut t = table.clone();
        t.push_str(&steps_table(
            (sel.declared.rms, sel.declared.holdout_rms),
            &sel.steps,
            (sel.fitted.rms, sel.fitted.holdout_rms),
            "mm",
            1e3,
            verbose,
        ));
        for (e, why) in &sel.refused {
            t.push_str(&format!("  {e}: refused: {why}\n"));
        }
        t.push_str(&format!("unexplained: {unexplained}: {evidence}\n"));
        t
    };
    let details = page(true);
    let table = page(false);
    Ok(FitOutcome {
        report,
        table,
        details,
        fitted_toml,
        steps: sel.steps,
        unexplained,
    })
}
