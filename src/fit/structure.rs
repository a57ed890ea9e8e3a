//! Tests of a residual for structure that no effect explained: correlation with
//! features (pose, time, length, their squares) and a periodic pattern in time
//! (Lomb-Scargle periodogram).
//!
//! Thresholds: a correlation counts when `|r| sqrt(n) > CORRELATION_Z` (4: under
//! independent noise each test fires with p ~ 6e-5, so dozens of tests stay below one
//! per cent together); a periodogram peak counts when its false-alarm probability
//! `1 - (1 - exp(-z))^M` over `M` independent frequencies is below `PERIODIC_FAP`.

/// `|r| sqrt(n)` above which a correlation is structure.
pub const CORRELATION_Z: f64 = 4.0;
/// False-alarm probability below which a periodogram peak is structure.
pub const PERIODIC_FAP: f64 = 1e-3;

/// Pearson correlation of two equally long series (0 if either is constant).
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 3 {
        return 0.0;
    }
    let ma = a[..n].iter().sum::<f64>() / n as f64;
    let mb = b[..n].iter().sum::<f64>() / n as f64;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let (x, y) = (a[k] - ma, b[k] - mb);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    if saa <= 0.0 || sbb <= 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// The strongest periodogram peak of `y(t)`: (frequency, normalised power, false-alarm
/// probability). Frequencies `k / (4 T)` for `k = 1..2n`, `T` the time span.
pub fn lomb_scargle_peak(t: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    let n = t.len().min(y.len());
    if n < 16 {
        return None;
    }
    let (tmin, tmax) = t[..n]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let span = tmax - tmin;
    if span <= 0.0 {
        return None;
    }
    let mean = y[..n].iter().sum::<f64>() / n as f64;
    let var = y[..n].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    if var <= 0.0 {
        return None;
    }
    // NB: the grid is oversampled 4x so that a peak between the independent
    // frequencies k / T is not missed; the false-alarm count still uses M = n / 2.
    let m = n / 2;
    let mut best = (0.0, 0.0);
    for k in 1..=(4 * m) {
        let w = 2.0 * std::f64::consts::PI * k as f64 / (4.0 * span);
        let (mut s2, mut c2) = (0.0, 0.0);
        for &tk in &t[..n] {
            let a = 2.0 * w * tk;
            s2 += a.sin();
            c2 += a.cos();
        }
        let tau = s2.atan2(c2) / (2.0 * w);
        let (mut yc, mut ys, mut cc, mut ss) = (0.0, 0.0, 0.0, 0.0);
        for j in 0..n {
            let a = w * (t[j] - tau);
            let (s, c) = a.sin_cos();
            let d = y[j] - mean;
            yc += d * c;
            ys += d * s;
            cc += c * c;
            ss += s * s;
        }
        let p = 0.5 * (yc * yc / cc.max(1e-300) + ys * ys / ss.max(1e-300)) / var;
        if p > best.1 {
            best = (k as f64 / (4.0 * span), p);
        }
    }
    let fap = 1.0 - (1.0 - (-best.1).exp()).powi(m as i32);
    Some((best.0, best.1, fap))
}

/// One finding of structure.
#[derive(Debug, Clone)]
pub struct Finding {
    /// What was found, for `evidence`.
    pub text: String,
    /// Its strength (z-score or -log10 of the false-alarm probability).
    pub strength: f64,
}

/// Tests `residual` (one series) against named features and, when `time` is given,
/// for periodicity. Returns every finding above the thresholds.
pub fn findings(
    label: &str,
    residual: &[f64],
    features: &[(&str, &[f64])],
    time: Option<&[f64]>,
) -> Vec<Finding> {
    let n = residual.len();
    let mut out = Vec::new();
    for (name, f) in features {
        let r = correlation(residual, f);
        let z = r.abs() * (n as f64).sqrt();
        if z > CORRELATION_Z {
            out.push(Finding {
                text: format!("{label}: correlation {r:.3} with {name} (|r| sqrt(n) = {z:.1} > {CORRELATION_Z})"),
                strength: z,
            });
        }
    }
    if let Some(t) = time {
        if let Some((freq, power, fap)) = lomb_scargle_peak(t, residual) {
            if fap < PERIODIC_FAP {
                out.push(Finding {
                    text: format!(
                        "{label}: periodic, period {:.4} s (Lomb-Scargle power {power:.1}, false-alarm probability {fap:.1e} < {PERIODIC_FAP})",
                        1.0 / freq
                    ),
                    strength: -fap.max(1e-300).log10(),
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_sine_and_not_noise() {
        let t: Vec<f64> = (0..400).map(|k| k as f64 * 0.5).collect();
        let mut rng = crate::random::SplitMix64::new(7);
        let noise: Vec<f64> = t.iter().map(|_| rng.normal()).collect();
        let y: Vec<f64> = t
            .iter()
            .zip(&noise)
            .map(|(tk, e)| 0.5 * (2.0 * std::f64::consts::PI * tk / 13.0).sin() + e)
            .collect();
        let (f, _, fap) = lomb_scargle_peak(&t, &y).unwrap();
        assert!((1.0 / f - 13.0).abs() < 0.5, "period {}", 1.0 / f);
        assert!(fap < 1e-6);
        let (_, _, fap0) = lomb_scargle_peak(&t, &noise).unwrap();
        assert!(fap0 > PERIODIC_FAP, "noise flagged: {fap0}");
    }
}
