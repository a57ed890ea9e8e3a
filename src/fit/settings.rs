//! What the user tells `fit`: the hold-out, bounds and priors per effect family, the
//! measurement noise, which effects to try, and whether the encoders are relative.
//! Read from the config's `[fit]` table and overridden by the caller (the command line).
//!
//! ```toml
//! [fit]
//! holdout = "last:0.2"          # every:K | last:F | blocks:K
//! noise_length = 1e-4           # m, 1 sigma
//! noise_tension = 0.5           # N, 1 sigma
//! only = ["pulley_radius", "elasticity"]
//! exclude = ["drift"]
//! fix = ["pulley_position"]     # measured: kept at the declared values
//! relative_encoders = true      # readings are lengths minus an unknown zero
//! [fit.bounds]
//! pulley_position = [-0.02, 0.02]   # reported units (m); EA in N for elasticity
//! [fit.priors]
//! pulley_position = 0.005           # 1 sigma, reported units
//! [fit.calibration]                 # how well each quantity was measured (1 sigma):
//! length_scale = 0.1                # range +-3 sigma and a prior of 1 sigma
//! ```

use crate::error::{Error, Result};

/// Which samples judge a fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Holdout {
    /// Every K-th sample in file order (index K-1, 2K-1, ...).
    Every(usize),
    /// The last fraction F of the samples in time (file order without a time column).
    Last(f64),
    /// K contiguous blocks in time, each held out once (blocked cross-validation); the
    /// criterion is the mean held-out RMS over the blocks.
    Blocks(usize),
}

impl Default for Holdout {
    /// The last 20 % in time: successive samples of a time series are correlated, so a
    /// sample between two training samples is nearly a training sample; the future is not.
    fn default() -> Self {
        Holdout::Last(0.2)
    }
}

impl std::fmt::Display for Holdout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Holdout::Every(k) => write!(f, "every:{k}"),
            Holdout::Last(x) => write!(f, "last:{x}"),
            Holdout::Blocks(k) => write!(f, "blocks:{k}"),
        }
    }
}

impl std::str::FromStr for Holdout {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let expect = "expected every:K (K >= 2), last:F (0 < F < 1) or blocks:K (K >= 2)";
        let (kind, v) = s
            .split_once(':')
            .ok_or_else(|| format!("\"{s}\": {expect}"))?;
        let int = || {
            v.trim()
                .parse::<usize>()
                .ok()
                .filter(|k| *k >= 2)
                .ok_or_else(|| format!("\"{s}\": {expect}"))
        };
        match kind.trim() {
            "every" => Ok(Holdout::Every(int()?)),
            "blocks" => Ok(Holdout::Blocks(int()?)),
            "last" => v
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|f| *f > 0.0 && *f < 1.0)
                .map(Holdout::Last)
                .ok_or_else(|| format!("\"{s}\": {expect}")),
            _ => Err(format!("\"{s}\": {expect}")),
        }
    }
}

impl Holdout {
    /// Training masks per sample for `m` samples at `time` (file order where `None`):
    /// one mask for `every` and `last`, K masks for `blocks`.
    pub fn masks(&self, m: usize, time: Option<&[f64]>) -> Vec<Vec<bool>> {
        let mut order: Vec<usize> = (0..m).collect();
        if let Some(t) = time {
            order.sort_by(|&a, &b| t[a].total_cmp(&t[b]));
        }
        // rank[k]: position of sample k in time.
        let mut rank = vec![0; m];
        for (pos, &k) in order.iter().enumerate() {
            rank[k] = pos;
        }
        match *self {
            Holdout::Every(k) => vec![(0..m).map(|j| j % k != k - 1).collect()],
            Holdout::Last(f) => {
                let held = ((m as f64 * f).round() as usize).clamp(1, m.saturating_sub(1));
                let cut = m - held;
                vec![(0..m).map(|j| rank[j] < cut).collect()]
            }
            Holdout::Blocks(k) => (0..k)
                .map(|b| {
                    (0..m)
                        .map(|j| rank[j] * k / m.max(1) != b)
                        .collect::<Vec<bool>>()
                })
                .collect(),
        }
    }

    /// A sentence for the report.
    pub fn describe(&self) -> String {
        match *self {
            Holdout::Every(k) => format!("every {k}th sample in file order is held out of every fit"),
            Holdout::Last(f) => format!("the last {:.0} % of the samples in time are held out of every fit", f * 100.0),
            Holdout::Blocks(k) => format!("blocked cross-validation: {k} contiguous blocks in time, each held out once; the held-out RMS is the mean over the blocks, the parameters come from the fit to all samples"),
        }
    }
}

/// The user's settings for `fit`; `None`/empty: the default.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FitSettings {
    /// The hold-out (default [`Holdout::Last`] 0.2).
    pub holdout: Option<Holdout>,
    /// Bounds per effect family, in reported units (`elasticity`: EA in N).
    pub bounds: Vec<(String, (f64, f64))>,
    /// 1-sigma priors per effect family around the declared values, reported units.
    pub priors: Vec<(String, f64)>,
    /// How well the builder knows each family's quantity (1 sigma, reported units):
    /// its range is `±` [`super::effects::CALIBRATION_SIGMAS`] times it and its prior
    /// this sigma, where `bounds` and `priors` do not say otherwise.
    pub calibration: Vec<(String, f64)>,
    /// Length noise, 1 sigma (m).
    pub noise_length: Option<f64>,
    /// Tension noise, 1 sigma (N).
    pub noise_tension: Option<f64>,
    /// Only these effects are tried.
    pub only: Option<Vec<String>>,
    /// These effects are not tried.
    pub exclude: Vec<String>,
    /// These effects stay at the declared values (the user measured them).
    pub fix: Vec<String>,
    /// Whether the encoders are relative (`None`: when a reading is <= 0).
    pub relative_encoders: Option<bool>,
}

fn bad(file: &str, key: &str, msg: impl std::fmt::Display) -> Error {
    Error::Unmet(format!("{file}: [fit] {key}: {msg}"))
}

fn names(file: &str, key: &str, v: &toml::Value) -> Result<Vec<String>> {
    v.as_array()
        .and_then(|a| {
            a.iter()
                .map(|x| x.as_str().map(str::to_string))
                .collect::<Option<Vec<_>>>()
        })
        .ok_or_else(|| bad(file, key, "expected an array of effect names"))
}

fn number(file: &str, key: &str, v: &toml::Value) -> Result<f64> {
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .ok_or_else(|| bad(file, key, "expected a number"))
}

impl FitSettings {
    /// Reads the `[fit]` table of the config text `src` (`file` for messages); no table:
    /// the defaults.
    pub fn from_config_text(src: &str, file: &str) -> Result<FitSettings> {
        let table: toml::Table =
            toml::from_str(src).map_err(|e| Error::Unmet(format!("{file}: {}", e.message())))?;
        let mut s = FitSettings::default();
        let Some(fit) = table.get("fit") else {
            return Ok(s);
        };
        let fit = fit
            .as_table()
            .ok_or_else(|| bad(file, "", "expected a table"))?;
        for (k, v) in fit {
            match k.as_str() {
                "holdout" => {
                    let text = v
                        .as_str()
                        .ok_or_else(|| bad(file, k, "expected a string such as \"last:0.2\""))?;
                    s.holdout = Some(text.parse().map_err(|e: String| bad(file, k, e))?);
                }
                "noise_length" => s.noise_length = Some(number(file, k, v)?),
                "noise_tension" => s.noise_tension = Some(number(file, k, v)?),
                "only" => s.only = Some(names(file, k, v)?),
                "exclude" => s.exclude = names(file, k, v)?,
                "fix" => s.fix = names(file, k, v)?,
                "relative_encoders" => {
                    s.relative_encoders =
                        Some(v.as_bool().ok_or_else(|| bad(file, k, "expected true or false"))?)
                }
                "bounds" => {
                    let t = v
                        .as_table()
                        .ok_or_else(|| bad(file, k, "expected a table of [min, max]"))?;
                    for (fam, b) in t {
                        let key = format!("bounds.{fam}");
                        let arr = b
                            .as_array()
                            .filter(|a| a.len() == 2)
                            .ok_or_else(|| bad(file, &key, "expected [min, max]"))?;
                        let lo = number(file, &key, &arr[0])?;
                        let hi = number(file, &key, &arr[1])?;
                        s.bounds.push((fam.clone(), (lo, hi)));
                    }
                }
                "calibration" => {
                    let t = v.as_table().ok_or_else(|| {
                        bad(file, k, "expected a table of 1-sigma uncertainties")
                    })?;
                    for (fam, u) in t {
                        s.calibration.push((
                            fam.clone(),
                            number(file, &format!("calibration.{fam}"), u)?,
                        ));
                    }
                }
                "priors" => {
                    let t = v
                        .as_table()
                        .ok_or_else(|| bad(file, k, "expected a table of 1-sigma values"))?;
                    for (fam, p) in t {
                        s.priors
                            .push((fam.clone(), number(file, &format!("priors.{fam}"), p)?));
                    }
                }
                _ => {
                    return Err(bad(
                        file,
                        k,
                        "unknown key (expected holdout, noise_length, noise_tension, only, exclude, fix, relative_encoders, bounds, priors, calibration)",
                    ))
                }
            }
        }
        s.check(file)?;
        Ok(s)
    }

    /// `self` with every setting `over` gives replacing it (lists: `over`'s entries
    /// added, and for bounds and priors replacing the same family).
    pub fn overridden_by(mut self, over: &FitSettings) -> FitSettings {
        if over.holdout.is_some() {
            self.holdout = over.holdout;
        }
        for (f, b) in &over.bounds {
            self.bounds.retain(|(g, _)| g != f);
            self.bounds.push((f.clone(), *b));
        }
        for (f, p) in &over.priors {
            self.priors.retain(|(g, _)| g != f);
            self.priors.push((f.clone(), *p));
        }
        for (f, u) in &over.calibration {
            self.calibration.retain(|(g, _)| g != f);
            self.calibration.push((f.clone(), *u));
        }
        self.noise_length = over.noise_length.or(self.noise_length);
        self.noise_tension = over.noise_tension.or(self.noise_tension);
        if over.only.is_some() {
            self.only = over.only.clone();
        }
        self.exclude.extend(over.exclude.iter().cloned());
        self.fix.extend(over.fix.iter().cloned());
        self.relative_encoders = over.relative_encoders.or(self.relative_encoders);
        self
    }

    /// Checks values and effect names (`what`: where they came from, for messages).
    pub fn check(&self, what: &str) -> Result<()> {
        let known = |n: &str| super::robot::Effect::ALL.iter().any(|e| e.name() == n);
        let list = || {
            let mut v: Vec<&str> = super::robot::Effect::ALL.iter().map(|e| e.name()).collect();
            v.dedup();
            v.join(", ")
        };
        let all = self
            .only
            .iter()
            .flatten()
            .chain(&self.exclude)
            .chain(&self.fix)
            .map(|s| ("effect", s.as_str()))
            .chain(self.bounds.iter().map(|(f, _)| ("bounds", f.as_str())))
            .chain(self.priors.iter().map(|(f, _)| ("priors", f.as_str())));
        for (key, name) in all {
            if !known(name) {
                return Err(Error::Unmet(format!(
                    "{what}: {key} `{name}`: no such effect (expected one of {})",
                    list()
                )));
            }
        }
        for (f, (lo, hi)) in &self.bounds {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(Error::Unmet(format!(
                    "{what}: bounds of `{f}`: [{lo}, {hi}] must be finite with min < max"
                )));
            }
            // NB: a range below the physical floor was accepted (pulley_radius=-1:0.1).
            let floor = super::robot::Effect::ALL
                .iter()
                .filter(|e| e.name() == f)
                .find_map(|e| e.imp().floor());
            if let Some((floor, inclusive, why)) = floor {
                if *lo < floor || (!inclusive && *lo <= floor) {
                    return Err(Error::Unmet(format!(
                        "{what}: bounds of `{f}`: [{lo}, {hi}] reaches below what is physical: {why}"
                    )));
                }
            }
        }
        // NB: `only X` with `exclude X` or `fix X` tried nothing, silently.
        for name in self.only.iter().flatten() {
            for (key, list) in [("exclude", &self.exclude), ("fix", &self.fix)] {
                if list.iter().any(|n| n == name) {
                    return Err(Error::Unmet(format!(
                        "{what}: effect `{name}` is both in only (try it) and in {key} (do not try it): give it in one of them"
                    )));
                }
            }
        }
        if self.only.as_ref().is_some_and(|o| o.is_empty()) {
            return Err(Error::Unmet(format!(
                "{what}: only is an empty list: no effect would be tried (leave it out to try every effect)"
            )));
        }
        for (f, u) in &self.calibration {
            let family = super::robot::Effect::ALL
                .iter()
                .any(|e| e.name() == f && e.imp().calibrated());
            if !family {
                let with: Vec<&str> = super::robot::Effect::ALL
                    .iter()
                    .filter(|e| e.imp().calibrated())
                    .map(|e| e.name())
                    .collect();
                return Err(Error::Unmet(format!(
                    "{what}: calibration `{f}`: not a quantity with a calibration uncertainty (expected one of {})",
                    with.join(", ")
                )));
            }
            if !(u.is_finite() && *u > 0.0) {
                return Err(Error::Unmet(format!(
                    "{what}: calibration of `{f}`: {u} must be finite and > 0 (1 sigma, reported units)"
                )));
            }
        }
        for (f, s) in &self.priors {
            if !(s.is_finite() && *s > 0.0) {
                return Err(Error::Unmet(format!(
                    "{what}: prior of `{f}`: sigma {s} must be finite and > 0"
                )));
            }
        }
        for (k, v) in [
            ("noise_length", self.noise_length),
            ("noise_tension", self.noise_tension),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(Error::Unmet(format!(
                        "{what}: {k} {v} must be finite and >= 0"
                    )));
                }
            }
        }
        if let Some(Holdout::Last(f)) = self.holdout {
            if !(f > 0.0 && f < 1.0) {
                return Err(Error::Unmet(format!("{what}: holdout last:{f}: 0 < F < 1")));
            }
        }
        Ok(())
    }

    /// Whether effect family `name` is tried.
    pub fn tries(&self, name: &str) -> bool {
        self.only
            .as_ref()
            .is_none_or(|o| o.iter().any(|n| n == name))
            && !self.exclude.iter().any(|n| n == name)
            && !self.fix.iter().any(|n| n == name)
    }

    /// The user's bounds of a family.
    pub fn bound(&self, name: &str) -> Option<(f64, f64)> {
        self.bounds.iter().find(|(f, _)| f == name).map(|(_, b)| *b)
    }

    /// The user's prior of a family: the stated prior, else the stated calibration.
    pub fn prior(&self, name: &str) -> Option<f64> {
        self.priors
            .iter()
            .find(|(f, _)| f == name)
            .map(|(_, s)| *s)
            .or_else(|| self.calibration(name))
    }

    /// The user's calibration uncertainty of a family.
    pub fn calibration(&self, name: &str) -> Option<f64> {
        self.calibration
            .iter()
            .find(|(f, _)| f == name)
            .map(|(_, u)| *u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holdout_parses_and_masks() {
        assert_eq!("every:5".parse::<Holdout>(), Ok(Holdout::Every(5)));
        assert_eq!("last:0.2".parse::<Holdout>(), Ok(Holdout::Last(0.2)));
        assert_eq!("blocks:4".parse::<Holdout>(), Ok(Holdout::Blocks(4)));
        for bad in ["every:1", "last:1.5", "last:0", "blocks:x", "some:3", "5"] {
            assert!(bad.parse::<Holdout>().is_err(), "{bad}");
        }
        let every = Holdout::Every(5).masks(10, None);
        assert_eq!(every[0].iter().filter(|t| !**t).count(), 2);
        assert!(!every[0][4] && !every[0][9]);
        // Times in reverse file order: the last in time are the first rows.
        let t: Vec<f64> = (0..10).map(|k| 10.0 - k as f64).collect();
        let last = Holdout::Last(0.2).masks(10, Some(&t));
        assert_eq!(
            last[0],
            [false, false, true, true, true, true, true, true, true, true]
        );
        let blocks = Holdout::Blocks(5).masks(10, None);
        assert_eq!(blocks.len(), 5);
        for k in 0..10 {
            // Every sample is held out exactly once.
            assert_eq!(blocks.iter().filter(|m| !m[k]).count(), 1);
        }
        assert!(!blocks[0][0] && !blocks[0][1] && blocks[0][2]);
    }

    #[test]
    fn fit_table_is_read_and_overridden() {
        let src = "[fit]\nholdout = \"blocks:3\"\nnoise_length = 1e-4\nfix = [\"pulley_position\"]\n[fit.bounds]\npulley_radius = [0.0, 0.1]\n[fit.priors]\nlength_offset = 0.01\n";
        let s = FitSettings::from_config_text(src, "c.toml").unwrap();
        assert_eq!(s.holdout, Some(Holdout::Blocks(3)));
        assert_eq!(s.bound("pulley_radius"), Some((0.0, 0.1)));
        assert_eq!(s.prior("length_offset"), Some(0.01));
        assert!(!s.tries("pulley_position") && s.tries("drift"));
        let over = FitSettings {
            holdout: Some(Holdout::Every(5)),
            bounds: vec![("pulley_radius".into(), (0.0, 0.2))],
            ..Default::default()
        };
        let m = s.overridden_by(&over);
        assert_eq!(m.holdout, Some(Holdout::Every(5)));
        assert_eq!(m.bound("pulley_radius"), Some((0.0, 0.2)));
        assert_eq!(m.noise_length, Some(1e-4));
        for (bad, what) in [
            ("[fit]\nholdout = \"last:2\"\n", "holdout"),
            ("[fit]\nfix = [\"no_such\"]\n", "no_such"),
            ("[fit]\nspeed = 1\n", "speed"),
            (
                "[fit.bounds]\npulley_radius = [0.1, 0.0]\n",
                "pulley_radius",
            ),
        ] {
            let e = FitSettings::from_config_text(bad, "c.toml").unwrap_err();
            assert!(
                e.to_string().contains(what) && e.to_string().contains("c.toml"),
                "{e}"
            );
        }
    }
}
