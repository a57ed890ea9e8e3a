//! Measurements whose truth is known: `simulate` draws poses in a box, computes the
//! cable lengths and tensions a robot with the declared truth effects would report and
//! adds noise; `simulate-dma` writes a DMA series (docs/model.md 7) with creep, harmonics
//! or hardening. The simulator computes the physics its own way (exact catenary for
//! sag, the poses moved into the measurement frame, the encoder errors on the reading)
//! and writes only the CSV: a fit never sees the truth.
//!
//! A truth file is a config, whose calibration keys (`[[cables]]` `length_offset`,
//! `length_scale`, `length_poly`, `anchor_offset`, `drift`, `[cable]
//! weight_per_length`, `[measurement]`: see [`crate::config::Calibration`]) are the
//! truth, as in the config `fit -o` writes, with an optional `[effects]` table (read
//! only here) for the rest; one effect given both ways is an error:
//!
//! ```toml
//! [effects]
//! pulley_radius = 0.02                      # m, every pulley
//! pulley_radii = { P2 = 0.01 }              # m, single pulleys
//! elasticity = { EA = 1.0e5, model = "log" }  # N; "log" or "linear"
//! pulley_position = { P1 = [0.01, 0.0, -0.005] }   # m, per cable
//! length_offset = { P1 = 0.003 }            # m
//! length_scale = { P2 = 0.002 }             # relative
//! cable_sag = { rho = 0.3 }                 # kg/m
//! frame_offset = { rotation = [0.0, 0.0, 0.01], translation = [0.01, 0.0, 0.0] }
//! drift = { P3 = 2e-5 }                     # m/s
//! periodic_length = { amplitude = 0.001, period = 30.0 }  # m, s: outside the library
//! quadratic_z = { coefficient = 0.002 }     # m/m^2: outside the library
//! box = { x = [-0.5, 0.5], y = [-0.5, 0.5], z = [0.2, 1.0] }   # else [grid]
//! time_step = 1.0                           # s between samples
//! path = "smooth"                           # continuous motion instead of random poses
//! time_lag = 0.03                           # s: encoders read the length of 30 ms earlier
//! anchor_position = { P1 = [0.01, 0.0, 0.0] }   # m, platform frame, per cable
//! body_offset = [0.0, 0.02, 0.05]           # m: the tracked body's origin, platform frame
//! length_poly = { P2 = 1e-3 }               # 1/m: q l^2 more on the encoder
//! tilt = 0.1                                # rad: roll, pitch, yaw vary by up to this
//! cable_lag = { P1 = 0.02 }                 # s: cable P1 read 20 ms later still (smooth path)
//! direction_offset = { P2 = 0.002 }         # m: +b paying out, -b reeling in (smooth path)
//! ```

use crate::cable::TensionModel;
use crate::config::Config;
use crate::distribution::TensionDistributor;
use crate::error::{ConfigIssue, Error, Result};
use crate::export::Output;
use crate::fit::robot::{elasticity_law, ELASTICITY_LAWS};
use crate::fit::sag::catenary_length;
use crate::kinematics::{cable_geometry, CableRoute, Pose};
use crate::random::SplitMix64;
use nalgebra::{Rotation3, Vector3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// `elasticity` truth.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthElasticity {
    /// Axial rigidity (N).
    #[serde(rename = "EA")]
    pub ea: f64,
    /// `log` or `linear`.
    pub model: Option<String>,
}

/// `frame_offset` truth.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthFrame {
    /// Rotation vector (rad).
    pub rotation: [f64; 3],
    /// Translation (m).
    pub translation: [f64; 3],
}

/// A periodic length error, outside the library.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthPeriodic {
    /// Amplitude (m).
    pub amplitude: f64,
    /// Period (s).
    pub period: f64,
}

/// A length error quadratic in z, outside the library.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthQuadratic {
    /// m per m^2 of (z - z_mid).
    pub coefficient: f64,
}

/// A box to draw poses from.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthBox {
    /// x range (m).
    pub x: [f64; 2],
    /// y range (m).
    pub y: [f64; 2],
    /// z range (m).
    pub z: [f64; 2],
}

/// `cable_sag` truth.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthSag {
    /// Mass per length (kg/m).
    pub rho: f64,
}

/// The `[effects]` table of a truth file.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthEffects {
    /// Common pulley radius (m).
    pub pulley_radius: Option<f64>,
    /// Radii of single pulleys by cable name (m), over `pulley_radius`.
    #[serde(default)]
    pub pulley_radii: BTreeMap<String, f64>,
    /// Cable stretch.
    pub elasticity: Option<TruthElasticity>,
    /// Pulley offsets per cable name (m).
    #[serde(default)]
    pub pulley_position: BTreeMap<String, [f64; 3]>,
    /// Encoder offsets per cable name (m).
    #[serde(default)]
    pub length_offset: BTreeMap<String, f64>,
    /// Encoder scale errors per cable name.
    #[serde(default)]
    pub length_scale: BTreeMap<String, f64>,
    /// Cable sag.
    pub cable_sag: Option<TruthSag>,
    /// Measurement frame.
    pub frame_offset: Option<TruthFrame>,
    /// Drift per cable name (m/s).
    #[serde(default)]
    pub drift: BTreeMap<String, f64>,
    /// Periodic length error (not in the library).
    pub periodic_length: Option<TruthPeriodic>,
    /// Quadratic-in-z length error (not in the library).
    pub quadratic_z: Option<TruthQuadratic>,
    /// Where to draw poses (default: the config's grid box).
    #[serde(rename = "box")]
    pub pose_box: Option<TruthBox>,
    /// Time between samples (s, default 1).
    pub time_step: Option<f64>,
    /// `random` (independent poses, default) or `smooth` (a Lissajous motion through
    /// the box, samples where the statics fail are skipped).
    pub path: Option<String>,
    /// The encoders read the lengths of `time_lag` seconds before the pose (needs
    /// `path = "smooth"`).
    pub time_lag: Option<f64>,
    /// Anchor offsets per cable name (m, platform frame).
    #[serde(default)]
    pub anchor_position: BTreeMap<String, [f64; 3]>,
    /// The tracked body's origin in the platform frame (m).
    pub body_offset: Option<[f64; 3]>,
    /// Quadratic encoder length errors per cable name (1/m).
    #[serde(default)]
    pub length_poly: BTreeMap<String, f64>,
    /// Per-cable encoder lags (s, on top of `time_lag`; needs `path = "smooth"`).
    #[serde(default)]
    pub cable_lag: BTreeMap<String, f64>,
    /// Direction-dependent offsets per cable (m): `+b` while the cable's length grows,
    /// `-b` while it shrinks (needs `path = "smooth"`).
    #[serde(default)]
    pub direction_offset: BTreeMap<String, f64>,
    /// Roll, pitch and yaw each vary around the config's orientation by up to this
    /// (rad): uniformly for random poses, sinusoidally along a smooth path.
    pub tilt: Option<f64>,
}

/// Splits a truth file into the config (validated as usual) and its `[effects]`.
pub fn load_truth(path: &Path) -> Result<(Config, TruthEffects)> {
    let src = std::fs::read_to_string(path).map_err(|e| Error::io("cannot read", path, e))?;
    truth_from_str(&src, &path.display().to_string())
}

/// [`load_truth`] on text. Every problem of the file is reported at once: those of
/// the config and those of its `[effects]` (cable names, ranges, the pose box).
pub fn truth_from_str(src: &str, file: &str) -> Result<(Config, TruthEffects)> {
    let config_error = |issues| {
        Error::Config(crate::error::ConfigError {
            file: file.to_string(),
            issues,
        })
    };
    let mut table: toml::Table = toml::from_str(src)
        .map_err(|e| config_error(vec![ConfigIssue::new("", None, e.message().trim())]))?;
    let effects: TruthEffects = match table.remove("effects") {
        Some(v) => v.try_into().map_err(|e: toml::de::Error| {
            config_error(vec![ConfigIssue::new("effects", None, e.message().trim())])
        })?,
        None => TruthEffects::default(),
    };
    let rest = toml::to_string(&table).map_err(|e| Error::Internal(e.to_string()))?;
    match Config::from_str_with_sets(&rest, file, &[]) {
        Ok(config) => {
            let issues = effect_issues(Some(&config), &effects);
            if issues.is_empty() {
                Ok((config, effects))
            } else {
                Err(config_error(issues))
            }
        }
        // NB: the effects are checked too (all but their cable names, which need a
        // valid config), so that one run reports every problem of the file.
        Err(Error::Config(mut e)) => {
            e.issues.extend(effect_issues(None, &effects));
            Err(Error::Config(e))
        }
        Err(other) => Err(other),
    }
}

/// The problems of `effects` as issues of their `effects.*` keys; the cable names and
/// the pose box are checked against `config` when it is given.
pub fn effect_issues(config: Option<&Config>, effects: &TruthEffects) -> Vec<ConfigIssue> {
    let mut issues = Vec::new();
    let mut issue = |key: &str, message: String| {
        issues.push(ConfigIssue::new(format!("effects.{key}"), None, message))
    };
    if let Some(config) = config {
        let names: Vec<&str> = config.routes.iter().map(|r| r.name.as_str()).collect();
        for (key, map) in [
            (
                "pulley_position",
                effects.pulley_position.keys().collect::<Vec<_>>(),
            ),
            ("length_offset", effects.length_offset.keys().collect()),
            ("pulley_radii", effects.pulley_radii.keys().collect()),
            ("length_scale", effects.length_scale.keys().collect()),
            ("drift", effects.drift.keys().collect()),
            ("anchor_position", effects.anchor_position.keys().collect()),
            ("length_poly", effects.length_poly.keys().collect()),
            ("cable_lag", effects.cable_lag.keys().collect()),
            (
                "direction_offset",
                effects.direction_offset.keys().collect(),
            ),
        ] {
            for bad in map.iter().filter(|k| !names.contains(&k.as_str())) {
                issue(
                    key,
                    format!("no cable named \"{bad}\" (cables: {})", names.join(", ")),
                );
            }
        }
        if config.calibration.measurement.time_lag != 0.0
            && effects.path.as_deref() != Some("smooth")
        {
            issue(
                "path",
                "measurement.time_lag needs a continuous motion: set effects.path = \"smooth\""
                    .into(),
            );
        }
        for (key, twice) in truth_given_twice(config, effects) {
            issue(
                key,
                format!("the truth is given twice, by {twice} and here: give it once (the config's keys are what `fit -o` writes)"),
            );
        }
        if effects.pose_box.is_none() && config.grid.is_none() {
            issue(
                "box",
                "simulate needs a box to draw poses from: [grid] in the config or effects.box"
                    .into(),
            );
        }
    }
    if let Some(e) = &effects.elasticity {
        if !(e.ea.is_finite() && e.ea > 0.0) {
            issue("elasticity.EA", format!("must be > 0, got {}", e.ea));
        }
        if let Some(name) = e.model.as_deref() {
            if elasticity_law(Some(name)).is_none() {
                issue(
                    "elasticity.model",
                    format!(
                        "must be {}, got \"{name}\"",
                        crate::config::one_of(&ELASTICITY_LAWS.map(TensionModel::name))
                    ),
                );
            }
        }
    }
    if let Some(t) = effects
        .tilt
        .filter(|t| !(t.is_finite() && (0.0..=1.0).contains(t)))
    {
        issue("tilt", format!("must be in [0, 1] rad, got {t}"));
    }
    if let Some(r) = effects
        .pulley_radius
        .filter(|r| !(r.is_finite() && *r >= 0.0))
    {
        issue("pulley_radius", format!("must be >= 0, got {r}"));
    }
    if let Some(dt) = effects
        .time_step
        .filter(|dt| !(dt.is_finite() && *dt > 0.0))
    {
        issue("time_step", format!("must be finite and > 0, got {dt}"));
    }
    let smooth = match effects.path.as_deref() {
        None | Some("random") => false,
        Some("smooth") => true,
        Some(other) => {
            issue(
                "path",
                format!("must be \"random\" or \"smooth\", got \"{other}\""),
            );
            true
        }
    };
    if effects.time_lag.unwrap_or(0.0) != 0.0 && !smooth {
        issue(
            "time_lag",
            "needs a continuous motion: set effects.path = \"smooth\"".into(),
        );
    }
    for (key, map) in [
        ("cable_lag", &effects.cable_lag),
        ("direction_offset", &effects.direction_offset),
    ] {
        if map.values().any(|v| *v != 0.0) && !smooth {
            issue(
                key,
                "needs a continuous motion: set effects.path = \"smooth\"".into(),
            );
        }
        if let Some((c, v)) = map.iter().find(|(_, v)| !v.is_finite()) {
            issue(key, format!("{c} = {v} is not finite"));
        }
    }
    issues
}

/// The effects whose truth `effects` gives although the config's calibration keys
/// already do: `(effects key, config key)`.
fn truth_given_twice(config: &Config, effects: &TruthEffects) -> Vec<(&'static str, &'static str)> {
    fn any(v: impl IntoIterator<Item = f64>) -> bool {
        v.into_iter().any(|x| x != 0.0)
    }
    let cal = &config.calibration;
    let m = &cal.measurement;
    [
        (
            "length_offset",
            "[[cables]] length_offset",
            any(cal.lengths.iter().map(|c| c.offset)),
            !effects.length_offset.is_empty(),
        ),
        (
            "length_scale",
            "[[cables]] length_scale",
            any(cal.lengths.iter().map(|c| c.scale)),
            !effects.length_scale.is_empty(),
        ),
        (
            "length_poly",
            "[[cables]] length_poly",
            any(cal.lengths.iter().map(|c| c.poly)),
            !effects.length_poly.is_empty(),
        ),
        (
            "drift",
            "[[cables]] drift",
            any(cal.drift.iter().copied()),
            !effects.drift.is_empty(),
        ),
        (
            "cable_sag",
            "[cable] weight_per_length",
            config.cable.weight_per_length != 0.0,
            effects.cable_sag.is_some(),
        ),
        (
            "time_lag",
            "[measurement] time_lag",
            m.time_lag != 0.0,
            effects.time_lag.is_some(),
        ),
        (
            "frame_offset",
            "[measurement] frame_rotation and frame_translation",
            any(m.frame.iter().copied()),
            effects.frame_offset.is_some(),
        ),
        (
            "body_offset",
            "[measurement] body_offset",
            any(m.body_offset.iter().copied()),
            effects.body_offset.is_some(),
        ),
    ]
    .into_iter()
    .filter(|&(_, _, in_config, in_effects)| in_config && in_effects)
    .map(|(key, twice, _, _)| (key, twice))
    .collect()
}

/// The most poses `simulate` writes.
pub const MAX_POSES: usize = 1_000_000;

/// Options of `simulate`.
#[derive(Debug, Clone)]
pub struct SimulateOptions {
    /// Number of poses.
    pub poses: usize,
    /// Seed.
    pub seed: u64,
    /// Length noise (m, standard deviation).
    pub noise_length: f64,
    /// Tension noise (N, standard deviation).
    pub noise_tension: f64,
    /// Write `f1..fN`.
    pub tensions: bool,
}

/// Simulated measurements as CSV text.
pub fn simulate(config: &Config, effects: &TruthEffects, opts: &SimulateOptions) -> Result<String> {
    if !(opts.noise_length >= 0.0
        && opts.noise_tension >= 0.0
        && opts.noise_length.is_finite()
        && opts.noise_tension.is_finite())
    {
        return Err(Error::option(
            if opts.noise_length >= 0.0 && opts.noise_length.is_finite() {
                "noise-tension"
            } else {
                "noise-length"
            },
            if opts.noise_length >= 0.0 && opts.noise_length.is_finite() {
                opts.noise_tension
            } else {
                opts.noise_length
            },
            "noise levels must be finite and >= 0",
        ));
    }
    if opts.poses > MAX_POSES {
        return Err(Error::option(
            "poses",
            opts.poses,
            format!("at most {MAX_POSES}"),
        ));
    }
    // NB: effects that did not come through `truth_from_str` are checked here.
    let issues = effect_issues(Some(config), effects);
    if !issues.is_empty() {
        return Err(Error::Config(crate::error::ConfigError {
            file: "[effects]".into(),
            issues,
        }));
    }
    let n = config.cable_count();
    let (bx, by, bz) = match (&effects.pose_box, &config.grid) {
        (Some(b), _) => (b.x, b.y, b.z),
        (None, Some(g)) => {
            let r = |a: usize| {
                [
                    g.lo[a],
                    g.lo[a] + (g.counts[a].max(1) - 1) as f64 * g.step[a],
                ]
            };
            (r(0), r(1), r(2))
        }
        (None, None) => {
            return Err(Error::Internal(
                "no pose box, though the effects were checked".into(),
            ))
        }
    };
    let dt = effects.time_step.unwrap_or(1.0);
    // The true robot.
    let routes: Vec<CableRoute> = config
        .routes
        .iter()
        .map(|r| {
            let mut r = r.clone();
            if let Some(d) = effects.pulley_position.get(&r.name) {
                r.pulley.point += Vector3::from(*d);
            }
            if let Some(rad) = effects.pulley_radius {
                r.pulley.radius = rad;
            }
            if let Some(rad) = effects.pulley_radii.get(&r.name) {
                r.pulley.radius = rad.max(0.0);
            }
            if let Some(d) = effects.anchor_position.get(&r.name) {
                r.anchor += Vector3::from(*d);
            }
            r
        })
        .collect();
    // The encoder errors: the config's keys or [effects] (not both: truth_from_str).
    let cal = &config.calibration;
    let per_cable = |map: &BTreeMap<String, f64>, i: usize, cfg: f64| {
        map.get(&config.routes[i].name).copied().unwrap_or(cfg)
    };
    let body = Vector3::from(effects.body_offset.unwrap_or(cal.measurement.body_offset));
    let law = match &effects.elasticity {
        Some(e) => {
            let model = elasticity_law(e.model.as_deref()).unwrap_or(TensionModel::Log);
            let d = config.cable.diameter;
            let area = std::f64::consts::PI * d * d / 4.0;
            crate::cable::CableLaw::new(model, e.ea / area, d, config.cable.reference_tension)
                .map_err(|e| {
                    Error::Config(crate::error::ConfigError {
                        file: "[effects]".into(),
                        issues: vec![ConfigIssue::new("effects.elasticity", None, e.to_string())],
                    })
                })?
        }
        None => config.cable_law,
    };
    let (rf, tf) = match &effects.frame_offset {
        Some(f) => (
            Rotation3::new(Vector3::from(f.rotation)),
            Vector3::from(f.translation),
        ),
        None => {
            let f = cal.measurement.frame;
            (
                Rotation3::new(Vector3::new(f[0], f[1], f[2])),
                Vector3::new(f[3], f[4], f[5]),
            )
        }
    };
    let g = config.gravity.norm();
    let gdir = if g > 0.0 {
        config.gravity / g
    } else {
        -Vector3::z()
    };
    let w = effects
        .cable_sag
        .as_ref()
        .map(|s| s.rho * g)
        .unwrap_or(config.cable.weight_per_length);
    let mut dist =
        (n >= 7).then(|| TensionDistributor::new(n, config.limits, config.solver.clone()));
    let mut rng = SplitMix64::new(opts.seed);
    let zmid = 0.5 * (bz[0] + bz[1]);
    let mut csv = String::from("x,y,z,roll,pitch,yaw,time");
    for i in 1..=n {
        csv.push_str(&format!(",l{i}"));
    }
    if opts.tensions {
        for i in 1..=n {
            csv.push_str(&format!(",f{i}"));
        }
    }
    csv.push('\n');
    // NB: `effect_issues` refused any other path.
    let smooth = effects.path.as_deref() == Some("smooth");
    // NB: `effect_issues` refused a lag without a smooth path.
    let lag = effects.time_lag.unwrap_or(cal.measurement.time_lag);
    let tilt = effects.tilt.unwrap_or(0.0);
    let mut written = 0;
    let mut tries = 0;
    let rpy = config.orientation_rpy;
    let lerp = |r: [f64; 2], u: f64| r[0] + (r[1] - r[0]) * u;
    // The smooth path: the platform's position and orientation at time `t`.
    let path_at = |t: f64| {
        let c = |r: [f64; 2], period: f64, phase: f64| {
            lerp(
                r,
                0.5 + 0.5 * (2.0 * std::f64::consts::PI * t / period + phase).sin(),
            )
        };
        Vector3::new(
            c(bx, 167.0 * dt, 0.3),
            c(by, 229.0 * dt, 1.1),
            c(bz, 293.0 * dt, 2.0),
        )
    };
    let rot_at = |t: f64| {
        if tilt == 0.0 {
            return config.orientation;
        }
        let a = |period: f64, phase: f64| {
            tilt * (2.0 * std::f64::consts::PI * t / period + phase).sin()
        };
        Rotation3::from_euler_angles(
            rpy[0] + a(191.0 * dt, 0.4),
            rpy[1] + a(241.0 * dt, 1.7),
            rpy[2] + a(313.0 * dt, 2.9),
        )
    };
    // The straight length of cable `i` (no sag, no stretch) on the smooth path at `t`.
    let straight_at = |i: usize, t: f64| {
        let r = &routes[i];
        cable_geometry(&r.pulley, &(path_at(t) + rot_at(t) * r.anchor)).map(|g| g.length)
    };
    while written < opts.poses {
        tries += 1;
        if tries > 100 * opts.poses + 1000 {
            return Err(Error::Unmet(format!(
                "simulate: only {written} of {} poses with positive tensions found in the box",
                opts.poses
            )));
        }
        // `tracked`: where the platform is at the sample's time; `pos`: where it was
        // when the encoders read their lengths (tau earlier).
        let (tracked, pos) = if smooth {
            let t = (tries - 1) as f64 * dt;
            (path_at(t), path_at(t - lag))
        } else {
            let p = Vector3::new(
                lerp(bx, rng.uniform()),
                lerp(by, rng.uniform()),
                lerp(bz, rng.uniform()),
            );
            (p, p)
        };
        // The orientation when the encoders read and when the tracker did.
        let (rot_tracked, rot) = if tilt == 0.0 {
            (config.orientation, config.orientation)
        } else if smooth {
            let t = (tries - 1) as f64 * dt;
            (rot_at(t), rot_at(t - lag))
        } else {
            let mut a = || tilt * (2.0 * rng.uniform() - 1.0);
            let r = Rotation3::from_euler_angles(rpy[0] + a(), rpy[1] + a(), rpy[2] + a());
            (r, r)
        };
        let pose = Pose {
            position: pos,
            rotation: rot,
        };
        let Some((t, distributed)) =
            crate::fit::robot::statics(config, &routes, &pose, dist.as_mut())
        else {
            continue;
        };
        if (n >= 7 && !distributed)
            || t.iter()
                .any(|&x| x < 0.0 || (x <= 1e-3 && (w > 0.0 || n < 7)))
        {
            // NB: a slack cable (zero tension) has a length but no sag solution.

            continue;
        }
        let time = if smooth {
            (tries - 1) as f64 * dt
        } else {
            written as f64 * dt
        };
        let mut lengths = Vec::with_capacity(n);
        let mut ok = true;
        for (i, r) in routes.iter().enumerate() {
            let anchor = pos + rot * r.anchor;
            let Ok(geo) = cable_geometry(&r.pulley, &anchor) else {
                ok = false;
                break;
            };
            let mut s = geo.length;
            if w > 0.0 {
                let chord = geo.tangent_point - anchor;
                let v = chord.dot(&gdir);
                let h = (chord - v * gdir).norm();
                let big_h = t[i] * h / geo.free_length;
                s += catenary_length(w, big_h, h, v) - geo.free_length;
            }
            let mut l = match law.unstretched_length(s, t[i]) {
                Ok(Some(l)) => l,
                Ok(None) => s,
                Err(_) => {
                    ok = false;
                    break;
                }
            };
            let l0 = l;
            l *= 1.0 + per_cable(&effects.length_scale, i, cal.lengths[i].scale);
            let q = per_cable(&effects.length_poly, i, cal.lengths[i].poly);
            if q != 0.0 {
                l += q * l0 * l0;
            }
            l += per_cable(&effects.length_offset, i, cal.lengths[i].offset);
            l += per_cable(&effects.drift, i, cal.drift[i]) * time;
            // NB: a cable's own lag moves its straight length to that of tau_i earlier
            // (sag and stretch at the sample's tensions); its backlash follows the
            // direction its length moves at the time it is read.
            let tau_i = per_cable(&effects.cable_lag, i, 0.0);
            let b_i = per_cable(&effects.direction_offset, i, 0.0);
            if smooth && (tau_i != 0.0 || b_i != 0.0) {
                let at = time - lag - tau_i;
                let (Ok(now), Ok(then)) = (straight_at(i, time - lag), straight_at(i, at)) else {
                    ok = false;
                    break;
                };
                l += then - now;
                let h = 1e-4 * dt;
                if let (Ok(up), Ok(down)) = (straight_at(i, at + h), straight_at(i, at - h)) {
                    if up != down {
                        l += b_i * (up - down).signum();
                    }
                }
            }
            if let Some(p) = &effects.periodic_length {
                let phase = i as f64 * 0.7;
                l += p.amplitude * (2.0 * std::f64::consts::PI * time / p.period + phase).sin();
            }
            if let Some(q) = &effects.quadratic_z {
                l += q.coefficient * (pos.z - zmid).powi(2);
            }
            lengths.push(l);
        }
        if !ok {
            continue;
        }
        // The tracker reports its body's pose in its own frame:
        // G_m = R_f^T (G + R b - t_f).
        let pm = rf.inverse() * (tracked + rot_tracked * body - tf);
        let rm = rf.inverse() * rot_tracked;
        let (roll, pitch, yaw) = rm.euler_angles();
        let _ = rpy;
        csv.push_str(&format!(
            "{},{},{},{},{},{},{}",
            pm.x, pm.y, pm.z, roll, pitch, yaw, time
        ));
        for l in &lengths {
            csv.push_str(&format!(",{}", l + opts.noise_length * rng.normal()));
        }
        if opts.tensions {
            for x in &t {
                csv.push_str(&format!(",{}", x + opts.noise_tension * rng.normal()));
            }
        }
        csv.push('\n');
        written += 1;
    }
    Ok(csv)
}

/// The truth of a DMA series (a TOML file for `simulate-dma`).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DmaTruth {
    /// Test frequency (Hz).
    pub frequency: f64,
    /// Sample length (m).
    pub sample_length: f64,
    /// Cable diameter (m).
    pub diameter: f64,
    /// `E*` (Pa).
    pub complex_modulus: f64,
    /// `delta` (degrees).
    pub phase_deg: f64,
    /// Mean force (N).
    pub force_mean: f64,
    /// Force amplitude (N).
    pub force_amplitude: f64,
    /// Duration (s).
    pub duration: f64,
    /// Samples per second.
    pub sample_rate: f64,
    /// Creep `k t` (m/s).
    pub drift_linear: Option<f64>,
    /// Creep `k ln(1 + t / t0)` (m).
    pub drift_log: Option<f64>,
    /// `t0` of the log creep (s, default one period `1 / f`).
    pub drift_log_t0: Option<f64>,
    /// A sudden elongation (m) at `slip_time`: outside the library of `dma`.
    pub slip: Option<f64>,
    /// When the slip happens (s, default mid-test).
    pub slip_time: Option<f64>,
    /// 2nd harmonic amplitude of the elongation (m).
    pub harmonic2: Option<f64>,
    /// 3rd harmonic amplitude (m).
    pub harmonic3: Option<f64>,
    /// Relative change of the elongation amplitude per second.
    pub amplitude_trend: Option<f64>,
}

/// Every problem of a DMA truth, each as an issue of its key.
pub fn dma_truth_issues(truth: &DmaTruth) -> Vec<ConfigIssue> {
    let mut issues = Vec::new();
    for (k, v) in [
        ("frequency", truth.frequency),
        ("sample_length", truth.sample_length),
        ("diameter", truth.diameter),
        ("complex_modulus", truth.complex_modulus),
        ("duration", truth.duration),
        ("sample_rate", truth.sample_rate),
    ] {
        if !(v.is_finite() && v > 0.0) {
            issues.push(ConfigIssue::new(
                k,
                None,
                format!("must be finite and > 0, got {v}"),
            ));
        }
    }
    for (k, v) in [
        ("force_mean", truth.force_mean),
        ("force_amplitude", truth.force_amplitude),
    ] {
        if !v.is_finite() {
            issues.push(ConfigIssue::new(
                k,
                None,
                format!("must be finite, got {v}"),
            ));
        }
    }
    if let Some(t0) = truth
        .drift_log_t0
        .filter(|t0| !(t0.is_finite() && *t0 > 0.0))
    {
        issues.push(ConfigIssue::new(
            "drift_log_t0",
            None,
            format!("must be finite and > 0, got {t0}"),
        ));
    }
    if !(0.0..90.0).contains(&truth.phase_deg) {
        issues.push(ConfigIssue::new(
            "phase_deg",
            None,
            format!(
                "must be in [0, 90) degrees, got {}: the strain of a cable lags the stress by less than a quarter period (E' = E* cos delta > 0, E'' = E* sin delta >= 0)",
                truth.phase_deg
            ),
        ));
    }
    let count = truth.duration * truth.sample_rate;
    if count.is_finite() && count > 1e7 {
        issues.push(ConfigIssue::new(
            "duration",
            None,
            format!(
                "{} s at {} Hz is more than 1e7 samples",
                truth.duration, truth.sample_rate
            ),
        ));
    }
    issues
}

/// A simulated DMA series as CSV text (`time,force,elongation`). A truth with
/// problems is a config error listing them all (its file named `DMA truth`: the
/// caller that read it puts its path there).
pub fn simulate_dma(
    truth: &DmaTruth,
    seed: u64,
    noise_force: f64,
    noise_elongation: f64,
) -> Result<String> {
    for (name, v) in [
        ("noise-force", noise_force),
        ("noise-elongation", noise_elongation),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::option(
                name,
                v,
                "noise levels must be finite and >= 0",
            ));
        }
    }
    let issues = dma_truth_issues(truth);
    if !issues.is_empty() {
        return Err(Error::Config(crate::error::ConfigError {
            file: "DMA truth".into(),
            issues,
        }));
    }
    let area = std::f64::consts::PI * truth.diameter.powi(2) / 4.0;
    let compliance = truth.sample_length / (area * truth.complex_modulus);
    let delta = truth.phase_deg.to_radians();
    let omega = 2.0 * std::f64::consts::PI * truth.frequency;
    let count = (truth.duration * truth.sample_rate).round() as usize;
    let mut rng = SplitMix64::new(seed);
    let mut csv = String::from("time,force,elongation\n");
    let t_mid = 0.5 * truth.duration;
    for k in 0..count {
        let t = k as f64 / truth.sample_rate;
        let wt = omega * t;
        let force = truth.force_mean + truth.force_amplitude * wt.cos();
        let amp = compliance
            * truth.force_amplitude
            * (1.0 + truth.amplitude_trend.unwrap_or(0.0) * (t - t_mid));
        let mut e = compliance * truth.force_mean + amp * (wt - delta).cos();
        e += truth.drift_linear.unwrap_or(0.0) * t;
        if let Some(k) = truth.drift_log {
            // NB: `t f` without a t0, as before it could be given: the same bits.
            let x = match truth.drift_log_t0 {
                Some(t0) => t / t0,
                None => t * truth.frequency,
            };
            e += k * (1.0 + x).ln();
        }
        if let Some(jump) = truth.slip {
            if t >= truth.slip_time.unwrap_or(t_mid) {
                e += jump;
            }
        }
        e += truth.harmonic2.unwrap_or(0.0) * (2.0 * wt - 2.0 * delta).cos();
        e += truth.harmonic3.unwrap_or(0.0) * (3.0 * wt - 3.0 * delta).cos();
        csv.push_str(&format!(
            "{t},{},{}\n",
            force + noise_force * rng.normal(),
            e + noise_elongation * rng.normal()
        ));
    }
    Ok(csv)
}

/// Writes text to `path` through [`Output`] (temporary file, then rename).
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    let mut out = Output::create(path)?;
    out.write_all(text.as_bytes())
        .map_err(|e| Error::io("cannot write", path, e))?;
    out.commit()
}
