//! The dynamic modulus from a DMA series (docs/model.md 7) and the effects a plain sinusoid
//! lacks: creep (`drift`, linear or logarithmic in time), load-dependent stiffness
//! (`harmonics`, 2nd and 3rd) and hardening (`amplitude_trend`).
//!
//! The force is fitted with `a0 + a1 cos(w t) + a2 sin(w t)`, the elongation with
//! `c0 + c1 cos(w t) + c2 sin(w t)` plus the chosen effects (the selection of
//! [`super::selection`] on the elongation residual). With amplitudes `F_a`, `e_a` and
//! phases `phi = atan2(c2, c1)`: `sigma_max = F_a / A_c`, `epsilon_max = e_a / l_s`,
//! `delta = phi_e - phi_F` (strain behind stress), `E* = sigma_max / epsilon_max`,
//! `E' = E* cos delta`, `E'' = E* sin delta`, `eta = tan delta`.

use super::measurements::DmaSeries;
use super::selection::{fit_effects, select, Fitted, Layout, Model};
use super::{is_training, num, steps_table, Param, Step};
use crate::error::{Error, Result};
use serde_json::json;
use std::f64::consts::PI;

/// A term of the elongation model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DmaEffect {
    /// `c0 + c1 cos(w t) + c2 sin(w t)` (always present).
    Sinusoid,
    /// Creep `k t`.
    DriftLinear,
    /// Creep `k ln(1 + t / t0)` with `t0` fitted (as `ln t0`, which keeps it > 0),
    /// starting from one period.
    DriftLog,
    /// `c3 cos 2wt + c4 sin 2wt + c5 cos 3wt + c6 sin 3wt`.
    Harmonics,
    /// `(c7 cos wt + c8 sin wt) (t - t_mid)`: an amplitude that changes over the test.
    AmplitudeTrend,
}

/// The DMA series and its test settings.
pub struct DmaModel<'a> {
    series: &'a DmaSeries,
    omega: f64,
    tau: f64,
    t0: f64,
    t_mid: f64,
    train: Vec<bool>,
}

/// Test settings of a DMA series.
#[derive(Debug, Clone, Copy)]
pub struct DmaSettings {
    /// Test frequency `f` (Hz).
    pub frequency: f64,
    /// Sample length `l_s` (m).
    pub sample_length: f64,
    /// Cable diameter `d` (m).
    pub diameter: f64,
}

impl<'a> DmaModel<'a> {
    /// The model of `series` at `frequency`.
    pub fn new(series: &'a DmaSeries, frequency: f64) -> Self {
        let t0 = series.time.iter().copied().fold(f64::INFINITY, f64::min);
        let t1 = series
            .time
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        DmaModel {
            series,
            omega: 2.0 * PI * frequency,
            tau: 1.0 / frequency,
            t0,
            t_mid: 0.5 * (t0 + t1),
            train: (0..series.time.len()).map(is_training).collect(),
        }
    }
}

impl Model for DmaModel<'_> {
    type Effect = DmaEffect;

    fn base(&self) -> Vec<DmaEffect> {
        vec![DmaEffect::Sinusoid]
    }

    fn candidates(&self) -> Vec<DmaEffect> {
        vec![
            DmaEffect::DriftLinear,
            DmaEffect::DriftLog,
            DmaEffect::Harmonics,
            DmaEffect::AmplitudeTrend,
        ]
    }

    fn name(&self, e: DmaEffect) -> &'static str {
        match e {
            DmaEffect::Sinusoid => "sinusoid",
            DmaEffect::DriftLinear | DmaEffect::DriftLog => "drift",
            DmaEffect::Harmonics => "harmonics",
            DmaEffect::AmplitudeTrend => "amplitude_trend",
        }
    }

    fn variant(&self, e: DmaEffect) -> Option<&'static str> {
        match e {
            DmaEffect::DriftLinear => Some("linear"),
            DmaEffect::DriftLog => Some("log"),
            _ => None,
        }
    }

    fn layout(&self, e: DmaEffect) -> Layout {
        let k = match e {
            DmaEffect::Sinusoid => 3,
            DmaEffect::DriftLinear => 1,
            DmaEffect::DriftLog => 2,
            DmaEffect::Harmonics => 4,
            DmaEffect::AmplitudeTrend => 2,
        };
        let mean = self.series.elongation.iter().sum::<f64>() / self.series.elongation.len() as f64;
        let mut initial = vec![0.0; k];
        if e == DmaEffect::Sinusoid {
            initial[0] = mean;
        }
        // NB: every term is linear in its parameters, so the step only sets rounding.
        let scale = self
            .series
            .elongation
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()))
            .max(1e-12);
        let mut steps = vec![1e-4 * scale; k];
        if e == DmaEffect::DriftLog {
            // NB: `ln t0` is the one nonlinear parameter: a relative step of t0.
            initial[1] = self.tau.ln();
            steps[1] = 1e-4;
        }
        Layout {
            names: (0..k).map(|j| format!("c{j}")).collect(),
            initial,
            steps,
        }
    }

    fn n_residuals(&self) -> usize {
        self.series.time.len()
    }

    fn train(&self) -> &[bool] {
        &self.train
    }

    fn residuals(&self, effects: &[(DmaEffect, &[f64])], out: &mut [f64]) -> bool {
        for (j, (&t, &e)) in self
            .series
            .time
            .iter()
            .zip(&self.series.elongation)
            .enumerate()
        {
            let wt = self.omega * t;
            let mut y = 0.0;
            for (eff, p) in effects {
                y += match eff {
                    DmaEffect::Sinusoid => p[0] + p[1] * wt.cos() + p[2] * wt.sin(),
                    DmaEffect::DriftLinear => p[0] * (t - self.t0),
                    DmaEffect::DriftLog => p[0] * (1.0 + (t - self.t0) * (-p[1]).exp()).ln(),
                    DmaEffect::Harmonics => {
                        p[0] * (2.0 * wt).cos()
                            + p[1] * (2.0 * wt).sin()
                            + p[2] * (3.0 * wt).cos()
                            + p[3] * (3.0 * wt).sin()
                    }
                    DmaEffect::AmplitudeTrend => {
                        (p[0] * wt.cos() + p[1] * wt.sin()) * (t - self.t_mid)
                    }
                };
            }
            out[j] = e - y;
        }
        true
    }

    fn report_params(&self, e: DmaEffect, v: &[f64], se: &[f64]) -> Vec<Param> {
        let names: &[&str] = match e {
            DmaEffect::Sinusoid => &["mean", "cos", "sin"],
            DmaEffect::DriftLinear => &["rate"],
            DmaEffect::DriftLog => &["log_coefficient"],
            DmaEffect::Harmonics => &["h2_cos", "h2_sin", "h3_cos", "h3_sin"],
            DmaEffect::AmplitudeTrend => &["cos_rate", "sin_rate"],
        };
        if e == DmaEffect::DriftLog {
            let t0 = v[1].exp();
            return vec![
                Param::new("log_coefficient", v[0], se[0]),
                Param::new("t0", t0, t0 * se[1]),
            ];
        }
        names
            .iter()
            .enumerate()
            .map(|(j, n)| Param::new(*n, v[j], se[j]))
            .collect()
    }
}

/// Moduli with standard errors.
#[derive(Debug, Clone, Copy)]
pub struct Moduli {
    /// `E*` (Pa) and its error.
    pub complex: (f64, f64),
    /// `E'` (Pa).
    pub storage: (f64, f64),
    /// `E''` (Pa).
    pub loss: (f64, f64),
    /// `delta` (degrees).
    pub phase_deg: (f64, f64),
    /// `eta = tan delta`.
    pub loss_factor: (f64, f64),
    /// Elongation residual RMS (m, training samples).
    pub residual_rms: f64,
    /// Held-out RMS (m).
    pub holdout_rms: f64,
}

impl Moduli {
    fn to_json(self) -> serde_json::Value {
        json!({
            "complex_modulus": num(self.complex.0),
            "storage_modulus": num(self.storage.0),
            "loss_modulus": num(self.loss.0),
            "phase_deg": num(self.phase_deg.0),
            "loss_factor": num(self.loss_factor.0),
            "residual_rms": num(self.residual_rms),
            "holdout_rms": num(self.holdout_rms),
            "stderr": {
                "complex_modulus": num(self.complex.1),
                "storage_modulus": num(self.storage.1),
                "loss_modulus": num(self.loss.1),
                "phase_deg": num(self.phase_deg.1),
                "loss_factor": num(self.loss_factor.1),
            }
        })
    }
}

/// Amplitude and phase of `c1 cos + c2 sin` with errors (independent c1, c2).
// NB: over whole periods the cos and sin coefficients are uncorrelated, so their
// covariance is left out of the propagation.
fn amp_phase(c1: (f64, f64), c2: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let a = c1.0.hypot(c2.0);
    let phi = c2.0.atan2(c1.0);
    let sa = ((c1.0 * c1.1).powi(2) + (c2.0 * c2.1).powi(2)).sqrt() / a;
    let sphi = ((c2.0 * c1.1).powi(2) + (c1.0 * c2.1).powi(2)).sqrt() / (a * a);
    ((a, sa), (phi, sphi))
}

fn moduli(
    settings: &DmaSettings,
    force: &[(f64, f64)],
    elong: &[(f64, f64)],
    fit: &Fitted<DmaEffect>,
) -> Moduli {
    let area = PI * settings.diameter.powi(2) / 4.0;
    let ((fa, sfa), (pf, spf)) = amp_phase(force[1], force[2]);
    let ((ea, sea), (pe, spe)) = amp_phase(elong[1], elong[2]);
    let mut delta = pe - pf;
    while delta > PI {
        delta -= 2.0 * PI;
    }
    while delta <= -PI {
        delta += 2.0 * PI;
    }
    let sdelta = spf.hypot(spe);
    let e = (fa / area) / (ea / settings.sample_length);
    let se = e * (sfa / fa).hypot(sea / ea);
    let (c, s) = (delta.cos(), delta.sin());
    Moduli {
        complex: (e, se),
        storage: (e * c, (c * se).hypot(e * s * sdelta)),
        loss: (e * s, (s * se).hypot(e * c * sdelta)),
        phase_deg: (delta.to_degrees(), sdelta.to_degrees()),
        loss_factor: (delta.tan(), sdelta / (c * c)),
        residual_rms: fit.rms,
        holdout_rms: fit.holdout_rms,
    }
}

/// The final residual's RMS above this multiple of the noise estimated from the series
/// ([`noise_from_differences`]) is `unexplained`.
// NB: for white noise the ratio is 1 within about 1/sqrt(n) (0.03 for 1000 samples);
// 1.5 is "well above" for any series long enough to fit a sinusoid to.
pub const UNEXPLAINED_RATIO: f64 = 1.5;

/// The noise of a series estimated from its successive differences (von Neumann):
/// `sigma^2 = sum (r_{k+1} - r_k)^2 / (2 (n - 1))`, with `r` in time order. White noise
/// of variance `sigma^2` gives differences of variance `2 sigma^2`; structure that varies
/// slowly from one sample to the next (creep, drift, a missed slow term) hardly enters
/// the differences, so the estimate sees the noise and not the structure. `NaN` for
/// fewer than 2 values.
pub fn noise_from_differences(r: &[f64]) -> f64 {
    if r.len() < 2 {
        return f64::NAN;
    }
    let s: f64 = r.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
    (s / (2.0 * (r.len() - 1) as f64)).sqrt()
}

/// What `dma` produces.
#[derive(Debug, Clone)]
pub struct DmaOutcome {
    /// The report.
    pub report: serde_json::Value,
    /// The table for humans.
    pub table: String,
    /// The steps.
    pub steps: Vec<Step>,
    /// The plain sinusoid fit.
    pub naive: Moduli,
    /// The fit with the chosen effects.
    pub final_: Moduli,
    /// The final residual's RMS is more than [`UNEXPLAINED_RATIO`] times the noise
    /// estimated from it.
    pub unexplained: bool,
    /// The noise estimated from the final residual's successive differences (m).
    pub noise: f64,
}

/// Refuses a series the sinusoid cannot be fitted to: times that do not increase
/// strictly (all `time = 0` gave "± NaN"), and a test frequency at or above the Nyquist
/// limit of the sampling (1 MHz on 50 Hz samples gave a negative E' and delta = 180°).
pub fn check_sampling(series: &DmaSeries, frequency: f64) -> Result<()> {
    let t = &series.time;
    for (i, w) in t.windows(2).enumerate() {
        if w[1] <= w[0] {
            return Err(Error::data(
                &series.file,
                None,
                Some("time"),
                format!(
                    "sample {} (t = {} s) is not after sample {} (t = {} s)",
                    i + 2,
                    w[1],
                    i + 1,
                    w[0]
                ),
                "times that increase strictly",
            ));
        }
    }
    let n = t.len();
    if n < 2 {
        return Err(Error::data(
            &series.file,
            None,
            None,
            format!("{n} samples: a sinusoid needs at least 16"),
            "",
        ));
    }
    let span = t[n - 1] - t[0];
    let interval = span / (n - 1) as f64;
    let nyquist = 0.5 / interval;
    if frequency >= nyquist {
        return Err(Error::option(
            "frequency",
            format!("{frequency} Hz"),
            format!(
                "at or above the Nyquist limit of {:.4} Hz of {}: {n} samples over {:.4} s, one every {:.3e} s on average, cannot resolve it",
                nyquist, series.file, span, interval
            ),
        ));
    }
    Ok(())
}

/// Standard errors by which a loss angle may lie outside [0, 90) deg and still be
/// reported (noise around a nearly elastic material gives small negative estimates).
pub const PHASE_SIGMAS: f64 = 3.0;

/// Refuses moduli no cable can have: a loss angle outside [0, 90) deg by more than
/// [`PHASE_SIGMAS`] standard errors (then E' or E'' < 0: a negated elongation gave
/// delta = -173 deg, E' < 0 and "unexplained: false").
fn check_physical(series: &DmaSeries, m: &Moduli) -> Result<()> {
    let (delta, sd) = m.phase_deg;
    let slack = PHASE_SIGMAS * sd;
    if delta.is_finite() && sd.is_finite() && delta >= -slack && delta < 90.0 + slack {
        return Ok(());
    }
    Err(Error::data(
        &series.file,
        None,
        Some("elongation"),
        format!(
            "the elongation lags the force by {delta:.3} ± {sd:.3} deg, so E' = {:.4e} Pa and E'' = {:.4e} Pa: a cable's strain lags its stress by 0 to 90 deg (E', E'' >= 0); check the sign and units of the force and elongation columns",
            m.storage.0, m.loss.0
        ),
        "an elongation that follows the force with a lag in [0, 90) deg",
    ))
}

/// Fits the series: force sinusoid, naive elongation sinusoid, then the selection.
pub fn run_dma(series: &DmaSeries, settings: &DmaSettings) -> Result<DmaOutcome> {
    for (name, v) in [
        ("frequency", settings.frequency),
        ("sample-length", settings.sample_length),
        ("diameter", settings.diameter),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::option(name, v, "must be finite and > 0"));
        }
    }
    check_sampling(series, settings.frequency)?;
    let model = DmaModel::new(series, settings.frequency);
    // Force: the same sinusoid, fitted on its own.
    let force_series = DmaSeries {
        file: series.file.clone(),
        time: series.time.clone(),
        force: series.force.clone(),
        elongation: series.force.clone(),
    };
    let fmodel = DmaModel::new(&force_series, settings.frequency);
    let ffit = fit_effects(&fmodel, &[DmaEffect::Sinusoid], &[])
        .ok_or_else(|| Error::Internal("force fit failed".into()))?;
    let fc: Vec<(f64, f64)> = (0..3).map(|j| (ffit.params[j], ffit.stderr[j])).collect();
    if fc[1].0.hypot(fc[2].0) <= 0.0 {
        return Err(Error::data(
            &series.file,
            None,
            Some("force"),
            format!("the force has no component at {} Hz", settings.frequency),
            "",
        ));
    }
    let sel = select(&model).ok_or_else(|| Error::Internal("elongation fit failed".into()))?;
    let coef = |fit: &Fitted<DmaEffect>| -> Vec<(f64, f64)> {
        (0..3).map(|j| (fit.params[j], fit.stderr[j])).collect()
    };
    let naive = moduli(settings, &fc, &coef(&sel.declared), &sel.declared);
    let final_ = moduli(settings, &fc, &coef(&sel.fitted), &sel.fitted);
    check_physical(series, &final_)?;
    let rel = (naive.complex.0 - final_.complex.0) / final_.complex.0;
    let dphase = naive.phase_deg.0 - final_.phase_deg.0;
    // NB: the times increase strictly (check_sampling), so file order is time order.
    let r = &sel.fitted.residual;
    let noise = noise_from_differences(r);
    let rms_all = (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt();
    let ratio = rms_all / noise;
    let unexplained = ratio > UNEXPLAINED_RATIO;
    let evidence = format!(
        "final residual rms {rms_all:.3e} m is {ratio:.2} times the noise {noise:.3e} m estimated from its successive differences ({} {UNEXPLAINED_RATIO})",
        if unexplained { "above" } else { "at most" }
    );
    let report = json!({
        "naive": naive.to_json(),
        "steps": sel.steps.iter().map(Step::to_json).collect::<Vec<_>>(),
        "final": final_.to_json(),
        "naive_bias": {
            "complex_modulus_relative": num(rel),
            "phase_deg": num(dphase),
        },
        "samples": series.time.len(),
        "holdout": format!("every {}th sample (0-based index 4, 9, ...) is held out", super::HOLDOUT_EVERY),
        "frequency": settings.frequency,
        "sample_length": settings.sample_length,
        "diameter": settings.diameter,
        "unit": "m of elongation",
        "noise": num(noise),
        "noise_ratio": num(ratio),
        "unexplained": unexplained,
        "evidence": evidence,
    });
    let mut table = format!(
        "dma: {} samples at {} Hz, sample length {} m, diameter {} m\n",
        series.time.len(),
        settings.frequency,
        settings.sample_length,
        settings.diameter
    );
    table.push_str(&steps_table(
        (sel.declared.rms, sel.declared.holdout_rms),
        &sel.steps,
        (sel.fitted.rms, sel.fitted.holdout_rms),
        "um",
        1e6,
        true,
    ));
    for (label, m) in [("naive", &naive), ("final", &final_)] {
        table.push_str(&format!(
            "{label:<6} E* = {:.4e} ± {:.1e} Pa, E' = {:.4e} Pa, E'' = {:.4e} Pa, delta = {:.3} ± {:.3} deg, eta = {:.4}, residual rms = {:.3e} m\n",
            m.complex.0, m.complex.1, m.storage.0, m.loss.0, m.phase_deg.0, m.phase_deg.1, m.loss_factor.0, m.residual_rms
        ));
    }
    if !sel.steps.is_empty() {
        table.push_str(&format!(
            "the naive fit is off by {:+.2} % in E* and {:+.3} deg in delta\n",
            100.0 * rel,
            dphase
        ));
    }
    table.push_str(&format!("unexplained: {unexplained}: {evidence}\n"));
    Ok(DmaOutcome {
        report,
        table,
        steps: sel.steps,
        naive,
        final_,
        unexplained,
        noise,
    })
}
