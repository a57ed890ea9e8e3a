//! The effect library of `fit`, one implementation per effect: its name, parameters,
//! contribution to the predicted lengths, report and write-back into the config.
//!
//! A new effect is a type here implementing [`FitEffect`], its entry in
//! [`super::robot::Effect::ALL`], and, when it needs a new kind of term in the
//! prediction, a slot of [`Contribution`] used by [`super::robot::RobotModel::predict`].

use super::selection::Layout;
use super::Param;
use crate::cable::TensionModel;
use crate::config::Config;

/// What the effects of a model contribute to one prediction; absent ones stay `None`.
#[derive(Debug, Default, Clone, Copy)]
pub struct Contribution<'p> {
    /// A common pulley radius (m).
    pub radius: Option<f64>,
    /// One radius per pulley (m).
    pub radii: Option<&'p [f64]>,
    /// The elastic law and `1 / EA` (1/N).
    pub law: Option<(TensionModel, f64)>,
    /// Pulley point offsets, 3 per cable (m).
    pub pulley_offsets: Option<&'p [f64]>,
    /// Encoder offsets per cable (m).
    pub offset: Option<&'p [f64]>,
    /// Encoder scale errors per cable.
    pub scale: Option<&'p [f64]>,
    /// Encoder drift per cable (m/s).
    pub drift: Option<&'p [f64]>,
    /// The frame offset: rotation vector (rad) then translation (m).
    pub frame: Option<&'p [f64]>,
    /// The sag coefficient `rho^2` ((kg/m)^2), 0 without sag.
    pub sag: f64,
    /// The time lag (s).
    pub lag: Option<f64>,
    /// Quadratic encoder length errors per cable (1/m).
    pub poly: Option<&'p [f64]>,
    /// Platform anchor offsets, 3 per cable (m, platform frame).
    pub anchor_offsets: Option<&'p [f64]>,
    /// The tracked body's origin in the platform frame (m).
    pub body: Option<&'p [f64]>,
    /// The zero of relative encoders per cable (m, added to the reading's model).
    pub zero: Option<&'p [f64]>,
    /// Per-cable lags of the encoders (s), on top of `lag`.
    pub cable_lag: Option<&'p [f64]>,
    /// Direction-dependent offsets per cable (m): `+b` while the predicted length
    /// grows, `-b` while it shrinks.
    pub direction: Option<&'p [f64]>,
}

/// One effect of the library.
pub trait FitEffect: Sync {
    /// The name in the report (and the key of the truth file's `[effects]`).
    fn name(&self) -> &'static str;
    /// The variant, for effects with alternative forms.
    fn variant(&self) -> Option<&'static str> {
        None
    }
    /// Whether the effect needs the measurements' time column.
    fn needs_time(&self) -> bool {
        false
    }
    /// Whether the effect needs measured orientations that change: with one orientation
    /// it cannot be told from others (an anchor offset from a pulley offset, a body
    /// offset from a frame translation).
    fn needs_rotation(&self) -> bool {
        false
    }
    /// The effect this one refines: while that one is a candidate and not yet in the
    /// model, this one is not tried (per-cable lags would stand in for a common one).
    fn refines(&self) -> Option<&'static str> {
        None
    }
    /// Parameter names, initial values and difference steps.
    fn layout(&self, config: &Config) -> Layout;
    /// The physical bounds of the internal parameters (documented in docs/fit.md).
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)>;
    /// The internal bounds of a user's range `[lo, hi]` given in reported units
    /// (default: the same for every parameter).
    fn bounds_from(&self, config: &Config, lo: f64, hi: f64) -> Vec<(f64, f64)> {
        vec![(lo, hi); self.layout(config).initial.len()]
    }
    /// The default of how well a builder knows the quantity (1 sigma, reported units;
    /// `[fit.calibration]` replaces it): the range is then `±` [`CALIBRATION_SIGMAS`]
    /// times it. `None`: the family keeps its fixed range ([`FitEffect::bounds`]).
    fn calibration(&self, _config: &Config) -> Option<f64> {
        None
    }
    /// Whether [`FitEffect::calibration`] is `Some` (a `[fit.calibration]` key).
    fn calibrated(&self) -> bool {
        false
    }
    /// The physical floor of a user's range in reported units: `(floor, inclusive,
    /// why)`; a range reaching below it (or to it, where not inclusive) is refused.
    /// `None`: any finite range.
    fn floor(&self) -> Option<(f64, bool, &'static str)> {
        None
    }
    /// The internal ranges with only the physical floor kept (the fit that says what
    /// the data asks for where a bound stopped a parameter).
    fn unbounded(&self, config: &Config) -> Vec<(f64, f64)> {
        match self.floor() {
            Some((f, inclusive, _)) => {
                let lo = if inclusive {
                    f
                } else {
                    f + 1e-9 * f.abs().max(1.0)
                };
                self.bounds_from(config, lo, f64::INFINITY)
            }
            None => vec![(f64::NEG_INFINITY, f64::INFINITY); self.layout(config).initial.len()],
        }
    }
    /// The internal 1-sigma of a user's prior `sigma` given in reported units (default:
    /// the same for every parameter); `None` where it does not apply.
    fn prior_sigma(&self, config: &Config, sigma: f64) -> Option<Vec<f64>> {
        Some(vec![sigma; self.layout(config).initial.len()])
    }
    /// Its part of a prediction with parameters `p`.
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>);
    /// The reported parameters from the fitted values `v` and standard errors `se`
    /// (`g`: the magnitude of gravity).
    fn report(&self, config: &Config, g: f64, v: &[f64], se: &[f64]) -> Vec<Param>;
    /// Writes the fitted parameters `p` into the config table; effects the config
    /// cannot express leave it alone and say so in [`FitEffect::comment`].
    fn write_back(
        &self,
        _table: &mut toml::Table,
        _config: &Config,
        _p: &[f64],
        _comments: &mut Vec<String>,
    ) {
    }
    /// What the fitted config's comment says about the effect's parameters, for an
    /// effect the config cannot express.
    fn comment(&self) -> Option<&'static str> {
        None
    }
}

// NB: forward-difference steps of ~1e-6 of each parameter's natural scale (m, rad,
// relative); the lengths are nearly linear in every parameter, so the truncation
// error of the difference stays far below the rounding of metre-sized lengths.

/// The size of the robot: the largest distance between two pulley points (at least 1 m),
/// the scale of the bounds on offsets.
pub fn robot_extent(config: &Config) -> f64 {
    let pts: Vec<_> = config.routes.iter().map(|r| r.pulley.point).collect();
    let mut d = 1.0f64;
    for a in &pts {
        for b in &pts {
            d = d.max((a - b).norm());
        }
    }
    d
}

/// A stated (or default) calibration uncertainty `u` bounds its family at `±` this
/// many `u`: a quantity three sigmas from what the builder measured is a finding worth
/// a look, further is a model that lacks something.
pub const CALIBRATION_SIGMAS: f64 = 3.0;

/// Default pulley point uncertainty: 2 cm or 1 % of the robot's size (a pulley's
/// exit point is set by its wheel and swivel, located with a tape to centimetres).
pub fn pulley_uncertainty(config: &Config) -> f64 {
    (0.01 * robot_extent(config)).max(0.02)
}

/// Default platform anchor uncertainty: 5 mm or 0.25 % of the size (drawn on a part).
pub fn anchor_uncertainty(config: &Config) -> f64 {
    (0.0025 * robot_extent(config)).max(0.005)
}

/// Default encoder offset uncertainty: 2 cm or 2 % of the size (a homing position).
pub fn offset_uncertainty(config: &Config) -> f64 {
    (0.02 * robot_extent(config)).max(0.02)
}

/// Default encoder scale uncertainty (relative): a winch drum's effective radius with
/// its cable wound on is known to 5-10 %.
pub const SCALE_UNCERTAINTY: f64 = 0.05;

/// Largest pulley radius (m).
pub const MAX_RADIUS: f64 = 0.25;
/// Axial rigidity range (N): a 0.1 mm fibre to a 10 cm steel rope.
pub const EA_RANGE: (f64, f64) = (1e2, 1e10);
/// Largest frame rotation (rad, about 2.9 degrees).
pub const MAX_FRAME_ROTATION: f64 = 0.05;
/// Largest cable mass per length (kg/m).
pub const MAX_RHO: f64 = 1.0;
/// Largest encoder drift (m/s).
pub const MAX_DRIFT: f64 = 1e-3;
/// Largest time lag (s).
pub const MAX_LAG: f64 = 1.0;
/// Largest body offset as a fraction of the robot's size.
pub const MAX_BODY_FRACTION: f64 = 0.1;

fn sym(b: f64, k: usize) -> Vec<(f64, f64)> {
    vec![(-b, b); k]
}

fn cable_names(config: &Config) -> Vec<&str> {
    config.routes.iter().map(|r| r.name.as_str()).collect()
}

fn per_cable(config: &Config, suffix: &str, initial: f64, step: f64) -> Layout {
    let n = config.cable_count();
    Layout {
        names: cable_names(config)
            .iter()
            .map(|c| format!("{c}{suffix}"))
            .collect(),
        initial: vec![initial; n],
        steps: vec![step; n],
    }
}

fn report_per_cable(config: &Config, v: &[f64], se: &[f64]) -> Vec<Param> {
    cable_names(config)
        .iter()
        .enumerate()
        .map(|(i, c)| Param::new(*c, v[i], se[i]))
        .collect()
}

fn cables_mut(table: &mut toml::Table) -> impl Iterator<Item = (usize, &mut toml::Table)> {
    table
        .get_mut("cables")
        .and_then(|c| c.as_array_mut())
        .into_iter()
        .flat_map(|a| a.iter_mut().enumerate())
        .filter_map(|(i, c)| c.as_table_mut().map(|t| (i, t)))
}

/// Sets `key` of every `[[cables]]` entry to its value in `p`.
fn write_per_cable(table: &mut toml::Table, key: &str, p: &[f64]) {
    for (i, c) in cables_mut(table) {
        if let Some(&v) = p.get(i) {
            c.insert(key.into(), toml::Value::Float(v));
        }
    }
}

/// Sets `key` of the `[measurement]` table (created if absent).
fn write_measurement(table: &mut toml::Table, key: &str, v: toml::Value) {
    let m = table
        .entry("measurement")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let Some(t) = m.as_table_mut() {
        t.insert(key.into(), v);
    }
}

fn floats(v: &[f64]) -> toml::Value {
    toml::Value::Array(v.iter().map(|&x| toml::Value::Float(x)).collect())
}

fn report_xyz(config: &Config, v: &[f64], se: &[f64]) -> Vec<Param> {
    cable_names(config)
        .iter()
        .enumerate()
        .flat_map(|(i, c)| {
            ["x", "y", "z"]
                .iter()
                .enumerate()
                .map(move |(a, ax)| (i * 3 + a, format!("{c}.{ax}")))
        })
        .map(|(j, name)| Param::new(name, v[j], se[j]))
        .collect()
}

fn xyz_layout(config: &Config) -> Layout {
    let n = config.cable_count();
    Layout {
        names: cable_names(config)
            .iter()
            .flat_map(|c| ["x", "y", "z"].map(|a| format!("{c}.{a}")))
            .collect(),
        initial: vec![0.0; 3 * n],
        steps: vec![1e-6; 3 * n],
    }
}

/// A common pulley radius (docs/model.md 2).
pub struct PulleyRadius;

impl FitEffect for PulleyRadius {
    fn name(&self) -> &'static str {
        "pulley_radius"
    }
    fn variant(&self) -> Option<&'static str> {
        Some("common")
    }
    fn layout(&self, config: &Config) -> Layout {
        let n = config.cable_count();
        let r0 = config.routes.iter().map(|r| r.pulley.radius).sum::<f64>() / n as f64;
        Layout {
            names: vec!["radius".into()],
            initial: vec![r0],
            steps: vec![1e-6],
        }
    }
    fn bounds(&self, _: &Config) -> Vec<(f64, f64)> {
        vec![(0.0, MAX_RADIUS)]
    }
    fn floor(&self) -> Option<(f64, bool, &'static str)> {
        Some((0.0, true, "a pulley radius (m) is >= 0"))
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.radius = Some(p[0].max(0.0));
    }
    fn report(&self, _: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        // NB: the model uses max(r, 0); a radius at the bound is reported as 0.
        vec![Param::new("radius", v[0].max(0.0), se[0])]
    }
    fn write_back(&self, table: &mut toml::Table, _: &Config, p: &[f64], _: &mut Vec<String>) {
        let pulley = table
            .entry("pulley")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(t) = pulley.as_table_mut() {
            t.insert("radius".into(), toml::Value::Float(p[0].max(0.0)));
        }
        for (_, c) in cables_mut(table) {
            c.remove("radius");
        }
    }
}

/// One radius per pulley (the same effect, for data that supports it).
pub struct PulleyRadii;

impl FitEffect for PulleyRadii {
    fn name(&self) -> &'static str {
        "pulley_radius"
    }
    fn variant(&self) -> Option<&'static str> {
        Some("per_pulley")
    }
    fn layout(&self, config: &Config) -> Layout {
        Layout {
            initial: config.routes.iter().map(|r| r.pulley.radius).collect(),
            ..per_cable(config, ".radius", 0.0, 1e-6)
        }
    }
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        vec![(0.0, MAX_RADIUS); config.cable_count()]
    }
    fn floor(&self) -> Option<(f64, bool, &'static str)> {
        Some((0.0, true, "a pulley radius (m) is >= 0"))
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.radii = Some(p);
    }
    fn report(&self, config: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        cable_names(config)
            .iter()
            .enumerate()
            .map(|(i, c)| Param::new(format!("radius.{c}"), v[i].max(0.0), se[i]))
            .collect()
    }
    fn write_back(&self, table: &mut toml::Table, _: &Config, p: &[f64], _: &mut Vec<String>) {
        for (i, c) in cables_mut(table) {
            c.insert("radius".into(), toml::Value::Float(p[i].max(0.0)));
        }
    }
}

/// Cable stretch with axial rigidity EA under an elastic law (docs/model.md 6).
pub struct Elasticity(pub TensionModel);

impl FitEffect for Elasticity {
    fn name(&self) -> &'static str {
        "elasticity"
    }
    fn variant(&self) -> Option<&'static str> {
        Some(self.0.name())
    }
    fn layout(&self, config: &Config) -> Layout {
        let c0 = config
            .cable_law
            .axial_rigidity()
            .map(|ea| 1.0 / ea)
            .unwrap_or(0.0);
        Layout {
            names: vec!["1/EA".into()],
            initial: vec![c0],
            steps: vec![1e-10],
        }
    }
    fn bounds(&self, _: &Config) -> Vec<(f64, f64)> {
        vec![(1.0 / EA_RANGE.1, 1.0 / EA_RANGE.0)]
    }
    /// The range is of EA (N, > 0).
    fn bounds_from(&self, _: &Config, lo: f64, hi: f64) -> Vec<(f64, f64)> {
        vec![(1.0 / hi, 1.0 / lo.max(1e-300))]
    }
    fn floor(&self) -> Option<(f64, bool, &'static str)> {
        Some((0.0, false, "an axial rigidity EA (N) is > 0"))
    }
    /// The sigma is relative to the declared EA; none for a rigid declared cable.
    fn prior_sigma(&self, config: &Config, sigma: f64) -> Option<Vec<f64>> {
        let c0 = config.cable_law.axial_rigidity().map(|ea| 1.0 / ea)?;
        Some(vec![sigma * c0])
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.law = Some((self.0, p[0]));
    }
    fn report(&self, _: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        let ea = 1.0 / v[0];
        vec![Param::new("EA", ea, se[0] / (v[0] * v[0]))]
    }
    fn write_back(
        &self,
        table: &mut toml::Table,
        config: &Config,
        p: &[f64],
        comments: &mut Vec<String>,
    ) {
        let law = self.0;
        let ea = 1.0 / p[0];
        let area = std::f64::consts::PI * config.cable.diameter.powi(2) / 4.0;
        if let Some(c) = table.get_mut("cable").and_then(|c| c.as_table_mut()) {
            c.insert("model".into(), toml::Value::String(law.name().into()));
            c.insert("modulus".into(), toml::Value::Float(ea / area));
            for k in [
                "dma",
                "frequency",
                "dma_tolerance",
                "dma_known_inconsistent",
            ] {
                if c.remove(k).is_some() {
                    comments.push(format!(
                        "# elasticity: `cable.{k}` removed: the fitted modulus replaces the DMA table."
                    ));
                }
            }
        }
        comments.push(format!(
            "# elasticity ({}): EA = {ea:.6e} N, modulus = EA / (pi d^2 / 4) = {:.6e} Pa.",
            law.name(),
            ea / area
        ));
    }
}

/// Offsets of the pulley points (3 per cable).
pub struct PulleyPosition;

impl FitEffect for PulleyPosition {
    fn name(&self) -> &'static str {
        "pulley_position"
    }
    fn layout(&self, config: &Config) -> Layout {
        xyz_layout(config)
    }
    /// [`CALIBRATION_SIGMAS`] times [`pulley_uncertainty`].
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        sym(
            CALIBRATION_SIGMAS * pulley_uncertainty(config),
            3 * config.cable_count(),
        )
    }
    fn calibration(&self, config: &Config) -> Option<f64> {
        Some(pulley_uncertainty(config))
    }
    fn calibrated(&self) -> bool {
        true
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.pulley_offsets = Some(p);
    }
    fn report(&self, config: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        report_xyz(config, v, se)
    }
    fn write_back(&self, table: &mut toml::Table, config: &Config, p: &[f64], _: &mut Vec<String>) {
        for (i, c) in cables_mut(table) {
            let pt = config.routes[i].pulley.point;
            c.insert(
                "pulley".into(),
                toml::Value::Array(
                    (0..3)
                        .map(|a| toml::Value::Float(pt[a] + p[3 * i + a]))
                        .collect(),
                ),
            );
        }
    }
}

/// A constant encoder offset per cable.
pub struct LengthOffset;

impl FitEffect for LengthOffset {
    fn name(&self) -> &'static str {
        "length_offset"
    }
    fn layout(&self, config: &Config) -> Layout {
        Layout {
            initial: config
                .calibration
                .lengths
                .iter()
                .map(|c| c.offset)
                .collect(),
            ..per_cable(config, "", 0.0, 1e-6)
        }
    }
    /// [`CALIBRATION_SIGMAS`] times [`offset_uncertainty`] (a relative encoder's
    /// unknown zero is `encoder_zero`, not this).
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        sym(
            CALIBRATION_SIGMAS * offset_uncertainty(config),
            config.cable_count(),
        )
    }
    fn calibration(&self, config: &Config) -> Option<f64> {
        Some(offset_uncertainty(config))
    }
    fn calibrated(&self) -> bool {
        true
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.offset = Some(p);
    }
    fn report(&self, config: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        report_per_cable(config, v, se)
    }
    fn write_back(&self, table: &mut toml::Table, _: &Config, p: &[f64], _: &mut Vec<String>) {
        write_per_cable(table, "length_offset", p);
    }
}

/// Sag of a cable of mass per length rho (first order in rho^2).
pub struct CableSag;

impl FitEffect for CableSag {
    fn name(&self) -> &'static str {
        "cable_sag"
    }
    fn layout(&self, config: &Config) -> Layout {
        let g = config.gravity.norm();
        let rho = if g > 0.0 {
            config.cable.weight_per_length / g
        } else {
            0.0
        };
        Layout {
            names: vec!["rho^2".into()],
            initial: vec![rho * rho],
            steps: vec![1e-6],
        }
    }
    fn bounds(&self, _: &Config) -> Vec<(f64, f64)> {
        vec![(0.0, MAX_RHO * MAX_RHO)]
    }
    /// The range is of rho (kg/m, >= 0).
    fn bounds_from(&self, _: &Config, lo: f64, hi: f64) -> Vec<(f64, f64)> {
        vec![(lo.max(0.0).powi(2), hi.max(0.0).powi(2))]
    }
    fn floor(&self) -> Option<(f64, bool, &'static str)> {
        Some((0.0, true, "a mass per length rho (kg/m) is >= 0"))
    }
    /// The sigma is of rho (kg/m) around 0: of rho^2, its square.
    fn prior_sigma(&self, _: &Config, sigma: f64) -> Option<Vec<f64>> {
        Some(vec![sigma * sigma])
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.sag = p[0];
    }
    fn write_back(&self, table: &mut toml::Table, config: &Config, p: &[f64], _: &mut Vec<String>) {
        // NB: the model takes rho^2 as fitted; a negative one (no sag the data can
        // see) is written as no weight.
        let w = p[0].max(0.0).sqrt() * config.gravity.norm();
        if let Some(c) = table.get_mut("cable").and_then(|c| c.as_table_mut()) {
            c.insert("weight_per_length".into(), toml::Value::Float(w));
        }
    }
    fn report(&self, _: &Config, g: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        let q = v[0];
        let (rho, srho) = if q > 0.0 {
            (q.sqrt(), se[0] / (2.0 * q.sqrt()))
        } else {
            (0.0, se[0].sqrt())
        };
        vec![
            Param::new("rho", rho, srho),
            Param::new("rho^2", q, se[0]),
            Param::new("weight_per_length", rho * g, srho * g),
        ]
    }
}

/// A scale error per cable (drum radius).
pub struct LengthScale;

impl FitEffect for LengthScale {
    fn name(&self) -> &'static str {
        "length_scale"
    }
    fn layout(&self, config: &Config) -> Layout {
        Layout {
            initial: config.calibration.lengths.iter().map(|c| c.scale).collect(),
            ..per_cable(config, "", 0.0, 1e-7)
        }
    }
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        sym(CALIBRATION_SIGMAS * SCALE_UNCERTAINTY, config.cable_count())
    }
    fn floor(&self) -> Option<(f64, bool, &'static str)> {
        Some((
            -1.0,
            false,
            "a scale error is > -1 (a scale of -1 reads every length as 0)",
        ))
    }
    fn calibration(&self, _: &Config) -> Option<f64> {
        Some(SCALE_UNCERTAINTY)
    }
    fn calibrated(&self) -> bool {
        true
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.scale = Some(p);
    }
    fn report(&self, config: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        report_per_cable(config, v, se)
    }
    fn write_back(&self, table: &mut toml::Table, _: &Config, p: &[f64], _: &mut Vec<String>) {
        write_per_cable(table, "length_scale", p);
    }
}

const FRAME_PARAMS: [&str; 6] = ["rx", "ry", "rz", "tx", "ty", "tz"];

/// A rigid transform from the measurement frame to the robot frame.
pub struct FrameOffset;

impl FitEffect for FrameOffset {
    fn name(&self) -> &'static str {
        "frame_offset"
    }
    fn layout(&self, config: &Config) -> Layout {
        Layout {
            names: FRAME_PARAMS.map(String::from).to_vec(),
            initial: config.calibration.measurement.frame.to_vec(),
            steps: vec![1e-7; 6],
        }
    }
    /// Rotation: the same range on each component (rad); translation: 5 % of the
    /// robot's size. A user's range applies to the rotation; the translation keeps its
    /// default.
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        let t = 0.05 * robot_extent(config);
        let mut b = sym(MAX_FRAME_ROTATION, 3);
        b.extend(sym(t, 3));
        b
    }
    fn bounds_from(&self, config: &Config, lo: f64, hi: f64) -> Vec<(f64, f64)> {
        let mut b = vec![(lo, hi); 3];
        b.extend_from_slice(&self.bounds(config)[3..]);
        b
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.frame = Some(p);
    }
    fn report(&self, _: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        FRAME_PARAMS
            .iter()
            .enumerate()
            .map(|(j, name)| Param::new(*name, v[j], se[j]))
            .collect()
    }
    fn write_back(&self, table: &mut toml::Table, _: &Config, p: &[f64], _: &mut Vec<String>) {
        write_measurement(table, "frame_rotation", floats(&p[..3]));
        write_measurement(table, "frame_translation", floats(&p[3..6]));
    }
}

/// A length change growing linearly with time, per cable.
pub struct Drift;

impl FitEffect for Drift {
    fn name(&self) -> &'static str {
        "drift"
    }
    fn needs_time(&self) -> bool {
        true
    }
    fn layout(&self, config: &Config) -> Layout {
        Layout {
            initial: config.calibration.drift.clone(),
            ..per_cable(config, "", 0.0, 1e-9)
        }
    }
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        sym(MAX_DRIFT, config.cable_count())
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.drift = Some(p);
    }
    fn report(&self, config: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        report_per_cable(config, v, se)
    }
    fn write_back(&self, table: &mut toml::Table, _: &Config, p: &[f64], _: &mut Vec<String>) {
        write_per_cable(table, "drift", p);
    }
}

/// Largest direction-dependent offset (m): a winch's backlash or hysteresis.
pub const MAX_DIRECTION_OFFSET: f64 = 0.02;

/// A lag of each cable's encoder behind the pose (s), on top of `time_lag`: cable
/// `i` reads its length of `tau_i` earlier (a per-winch filter or bus delay). With
/// `time_lag` kept, their sum is one undetermined direction.
pub struct CableLag;

impl FitEffect for CableLag {
    fn name(&self) -> &'static str {
        "cable_lag"
    }
    fn refines(&self) -> Option<&'static str> {
        Some("time_lag")
    }
    fn needs_time(&self) -> bool {
        true
    }
    fn layout(&self, config: &Config) -> Layout {
        per_cable(config, "", 0.0, 1e-4)
    }
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        sym(MAX_LAG, config.cable_count())
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.cable_lag = Some(p);
    }
    fn report(&self, config: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        report_per_cable(config, v, se)
    }
    fn comment(&self) -> Option<&'static str> {
        Some(
            "cable_lag (s per cable, on top of [measurement] time_lag; a config has no key for it)",
        )
    }
}

/// A direction-dependent offset per cable (m): the reading is `+b_i` off while the
/// measured length grows and `-b_i` while it shrinks (backlash, hysteresis at the
/// winch); the direction is the sign of the predicted length's central difference in
/// time.
pub struct DirectionOffset;

impl FitEffect for DirectionOffset {
    fn name(&self) -> &'static str {
        "direction_offset"
    }
    fn needs_time(&self) -> bool {
        true
    }
    fn layout(&self, config: &Config) -> Layout {
        per_cable(config, "", 0.0, 1e-6)
    }
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        sym(MAX_DIRECTION_OFFSET, config.cable_count())
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.direction = Some(p);
    }
    fn report(&self, config: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        report_per_cable(config, v, se)
    }
    fn comment(&self) -> Option<&'static str> {
        Some("direction_offset (m per cable, +b while paying out, -b while reeling in; a config has no key for it)")
    }
}

/// A time offset between the encoder and the pose measurement (s).
pub struct TimeLag;

impl FitEffect for TimeLag {
    fn name(&self) -> &'static str {
        "time_lag"
    }
    fn needs_time(&self) -> bool {
        true
    }
    fn layout(&self, config: &Config) -> Layout {
        Layout {
            names: vec!["tau".into()],
            initial: vec![config.calibration.measurement.time_lag],
            steps: vec![1e-4],
        }
    }
    fn bounds(&self, _: &Config) -> Vec<(f64, f64)> {
        vec![(-MAX_LAG, MAX_LAG)]
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.lag = Some(p[0]);
    }
    fn report(&self, _: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        vec![Param::new("tau", v[0], se[0])]
    }
    fn write_back(&self, table: &mut toml::Table, _: &Config, p: &[f64], _: &mut Vec<String>) {
        write_measurement(table, "time_lag", toml::Value::Float(p[0]));
    }
}

/// Offsets of the platform anchors (3 per cable, platform frame), on top of the
/// config's `anchor_offset`.
pub struct AnchorPosition;

impl FitEffect for AnchorPosition {
    fn name(&self) -> &'static str {
        "anchor_position"
    }
    fn needs_rotation(&self) -> bool {
        true
    }
    fn layout(&self, config: &Config) -> Layout {
        xyz_layout(config)
    }
    /// [`CALIBRATION_SIGMAS`] times [`anchor_uncertainty`].
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        sym(
            CALIBRATION_SIGMAS * anchor_uncertainty(config),
            3 * config.cable_count(),
        )
    }
    fn calibration(&self, config: &Config) -> Option<f64> {
        Some(anchor_uncertainty(config))
    }
    fn calibrated(&self) -> bool {
        true
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.anchor_offsets = Some(p);
    }
    fn report(&self, config: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        report_xyz(config, v, se)
    }
    fn write_back(&self, table: &mut toml::Table, config: &Config, p: &[f64], _: &mut Vec<String>) {
        for (i, c) in cables_mut(table) {
            let d0 = config.calibration.anchor_offsets[i];
            let d: Vec<f64> = (0..3).map(|a| d0[a] + p[3 * i + a]).collect();
            c.insert("anchor_offset".into(), floats(&d));
        }
    }
}

/// The origin of the tracked body in the platform frame: the tracker reports
/// `G + R b`, not the platform centre `G`.
pub struct BodyOffset;

impl FitEffect for BodyOffset {
    fn name(&self) -> &'static str {
        "body_offset"
    }
    fn needs_rotation(&self) -> bool {
        true
    }
    fn layout(&self, config: &Config) -> Layout {
        Layout {
            names: ["bx", "by", "bz"].map(String::from).to_vec(),
            initial: config.calibration.measurement.body_offset.to_vec(),
            steps: vec![1e-6; 3],
        }
    }
    /// A tracked body on the platform: within 10 % of the robot's size (at least
    /// 10 cm) of the platform frame, or twice the declared offset.
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        let declared = config.calibration.measurement.body_offset;
        let b0 = declared.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        sym(
            (MAX_BODY_FRACTION * robot_extent(config))
                .max(0.1)
                .max(2.0 * b0),
            3,
        )
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.body = Some(p);
    }
    fn report(&self, _: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        ["bx", "by", "bz"]
            .iter()
            .enumerate()
            .map(|(j, name)| Param::new(*name, v[j], se[j]))
            .collect()
    }
    fn write_back(&self, table: &mut toml::Table, _: &Config, p: &[f64], _: &mut Vec<String>) {
        write_measurement(table, "body_offset", floats(p));
    }
}

/// A length error quadratic in the length per cable, `q l^2` (winch spooling: with
/// `length_offset` and `length_scale` the quadratic polynomial of a winch calibration).
pub struct LengthPoly;

impl FitEffect for LengthPoly {
    fn name(&self) -> &'static str {
        "length_poly"
    }
    fn layout(&self, config: &Config) -> Layout {
        Layout {
            initial: config.calibration.lengths.iter().map(|c| c.poly).collect(),
            ..per_cable(config, "", 0.0, 1e-7)
        }
    }
    /// `|q| L <= CALIBRATION_SIGMAS * SCALE_UNCERTAINTY` at the robot's size `L`: the
    /// quadratic adds at most the largest scale error there.
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        sym(
            CALIBRATION_SIGMAS * SCALE_UNCERTAINTY / robot_extent(config),
            config.cable_count(),
        )
    }
    fn calibration(&self, config: &Config) -> Option<f64> {
        Some(SCALE_UNCERTAINTY / robot_extent(config))
    }
    fn calibrated(&self) -> bool {
        true
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.poly = Some(p);
    }
    fn report(&self, config: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        report_per_cable(config, v, se)
    }
    fn write_back(&self, table: &mut toml::Table, _: &Config, p: &[f64], _: &mut Vec<String>) {
        write_per_cable(table, "length_poly", p);
    }
}

/// The unknown zero of relative encoders, per cable: always part of the model when the
/// encoders are relative (not a candidate, not a finding).
pub struct EncoderZero;

impl FitEffect for EncoderZero {
    fn name(&self) -> &'static str {
        "encoder_zero"
    }
    fn layout(&self, config: &Config) -> Layout {
        per_cable(config, "", 0.0, 1e-6)
    }
    /// Within ten times the robot's size.
    fn bounds(&self, config: &Config) -> Vec<(f64, f64)> {
        sym(10.0 * robot_extent(config), config.cable_count())
    }
    fn contribute<'p>(&self, p: &'p [f64], c: &mut Contribution<'p>) {
        c.zero = Some(p);
    }
    fn report(&self, config: &Config, _: f64, v: &[f64], se: &[f64]) -> Vec<Param> {
        report_per_cable(config, v, se)
    }
    fn comment(&self) -> Option<&'static str> {
        Some("encoder_zero (m, relative encoders: reading = length - zero)")
    }
}
