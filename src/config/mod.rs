//! Loading a robot and analysis from TOML: parse into raw structs (unknown keys and
//! arrays of the wrong length are errors), apply the overrides (`KEY=VALUE`), then validate into a
//! [`Config`] whose numbers are finite, axes unit, limits ordered. Every problem is
//! collected and reported at once (unknown keys are set aside so that the values of the
//! rest are still checked), each with its dotted key and, where the file has it, its line.

mod calibration;
mod interference;
mod motion;
mod orientation_set;
mod raw;
mod set;

pub use calibration::{Calibration, LengthCalibration, MeasurementSetup};
pub use set::parse_set;

use crate::cable::dma::{check_dma_rows, DmaColumn, DmaTable, DEFAULT_DMA_TOLERANCE};
use crate::cable::{CableLaw, CableProperties, TensionModel};
use crate::distribution::{SolverMethod, SolverSettings, TensionLimits};
use crate::error::{ConfigError, ConfigIssue, Error, Result};
use crate::grid::{Grid, MAX_GRID_POINTS};
use crate::kinematics::{CableRoute, Pulley};
use crate::wrench::{
    box_vertices, wrench_box_vertices, wrench_polytope_vertices, LoadCase, Platform,
};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3, Vector6};
use raw::*;
use serde::Deserialize;
use std::path::Path;

/// Largest magnitude accepted for any number in a config (SI units). Far beyond any
/// robot, and small enough that products of such numbers stay finite.
pub const MAX_MAGNITUDE: f64 = 1e15;

/// A validated robot and analysis. Every field holds what its doc says; nothing needs
/// checking again, and nothing changes it after validation: an analysis of other load
/// cases is built from it (`workspace::Analysis::with_load_cases`).
#[derive(Debug, Clone)]
pub struct Config {
    /// Optional name of the robot or study.
    pub name: Option<String>,
    /// Gravity `g` (m/s^2, world frame).
    pub gravity: Vector3<f64>,
    /// Mass, inertia and centre of mass of the platform.
    pub platform: Platform,
    /// Platform orientation `R = Rz(yaw) Ry(pitch) Rx(roll)`, fixed over the analysis.
    pub orientation: Rotation3<f64>,
    /// Roll, pitch and yaw as configured (rad).
    pub orientation_rpy: [f64; 3],
    /// The rows of the wrench the cables must balance (`platform.motion`).
    pub motion: crate::motion::MotionPattern,
    /// The orientations of `[orientation_set]`, analysed in place of `orientation`.
    pub orientation_set: Option<crate::orientation::OrientationSet>,
    /// Material and model of the cables.
    pub cable: CableProperties,
    /// Tension limits of every cable.
    pub limits: TensionLimits,
    /// The cables: pulley and anchor of each, in config order.
    pub routes: Vec<CableRoute>,
    /// The required wrench set, with acceleration boxes expanded into their vertices.
    pub load_cases: Vec<LoadCase>,
    /// Settings of the tension distribution.
    pub solver: SolverSettings,
    /// The analysis grid, if the config has one.
    pub grid: Option<Grid>,
    /// The interference checks: `[interference]`, `[platform.shape]`, `[[obstacles]]`.
    pub interference: crate::interference::Interference,
    /// `[metrics]`: how the capacity margin measures wrenches.
    pub metrics: Metrics,
    /// `[analysis] condition`: which workspace the run reports besides the WFW.
    pub condition: Condition,
    /// The tension law built from `cable` (rigid, or elastic with its modulus).
    pub cable_law: CableLaw,
    /// Where the modulus came from: `modulus`, or the DMA table at `cable.frequency`.
    pub modulus_source: Option<String>,
    /// Disagreements found in the `[[cable.dma]]` table (docs/model.md 7): warnings, or
    /// errors in strict mode.
    pub dma_issues: Vec<ConfigIssue>,
    /// Things worth saying that are not errors (for example a grid that does not reach
    /// its upper bound).
    pub warnings: Vec<String>,
    /// The effective config (the file with its overrides) re-serialised as
    /// TOML: what identifies a run's input, whatever the file's formatting.
    pub canonical: String,
    /// What calibration found: encoder length errors, anchor offsets, drift and the
    /// measurement setup (all zero without the keys).
    pub calibration: Calibration,
}

/// `[metrics]`: how the capacity margin (`crate::margin`) measures wrenches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// Moments are divided by this length (m, > 0; default 1) before forces and moments
    /// share one Euclidean norm.
    pub moment_scale: f64,
}

/// The `[metrics] moment_scale` a config may give (m), from a micrometre to a thousand
/// kilometres. Far beyond it the scaled moment rows are so much smaller (or larger) than
/// the force rows that the margin's pivot tolerance, relative to the largest entry,
/// takes one kind for zero: at 1e12 m every margin came out empty as rank-deficient.
pub const MOMENT_SCALE_RANGE: [f64; 2] = [1e-6, 1e6];

impl Default for Metrics {
    fn default() -> Self {
        Metrics { moment_scale: 1.0 }
    }
}

/// `[analysis] condition`: the workspace a run reports besides the wrench-feasible one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Condition {
    /// The wrench-feasible workspace alone (the default).
    #[default]
    WrenchFeasible,
    /// Also the wrench-closure workspace: `W` of rank 6 with a strictly positive vector
    /// in its null space.
    WrenchClosure,
}

/// Reads a config file's text, refusing one larger than
/// [`MAX_CONFIG_BYTES`](crate::export::MAX_CONFIG_BYTES) (a config is a few KB; reading
/// `/dev/zero` must not grow without end).
pub fn read_config(path: &Path) -> Result<String> {
    crate::export::read_limited(path, crate::export::MAX_CONFIG_BYTES, "config").map_err(
        |e| match e {
            Error::Io { path, source, .. } => Error::Io {
                action: "cannot read config",
                path,
                source,
            },
            e => e,
        },
    )
}

impl Config {
    /// Reads (within [`read_config`]'s limit), overrides (`sets`, as `KEY=VALUE`
    /// strings) and validates the config at `path`.
    pub fn load(path: &Path, sets: &[String]) -> Result<Config> {
        let src = read_config(path)?;
        Config::from_str_with_sets(&src, &path.display().to_string(), sets)
    }

    /// Parses and validates config text; `file` names it in messages.
    pub fn from_str_with_sets(src: &str, file: &str, sets: &[String]) -> Result<Config> {
        Config::from_str_with_overrides(src, file, sets, None)
    }

    /// [`Config::from_str_with_sets`], and with `accel` (m/s^2) one pure
    /// acceleration ([`acceleration_case`]) as the whole required wrench set. The
    /// canonical text records it, so that it identifies the run's input.
    pub fn from_str_with_overrides(
        src: &str,
        file: &str,
        sets: &[String],
        accel: Option<[f64; 3]>,
    ) -> Result<Config> {
        Config::from_str_with_choices(src, file, sets, None, accel)
    }

    /// [`Config::from_str_with_overrides`], with the tension-distribution method
    /// `solver` in place of the file's `solver.method` (after the overrides). The
    /// canonical text records it as the file's key, so a run identifies its input the
    /// same way whichever way the method was chosen.
    pub fn from_str_with_choices(
        src: &str,
        file: &str,
        sets: &[String],
        solver: Option<crate::distribution::SolverMethod>,
        accel: Option<[f64; 3]>,
    ) -> Result<Config> {
        let config_error = |issues| {
            Error::Config(ConfigError {
                file: file.to_string(),
                issues,
            })
        };
        let parse_issue = |e: &toml::de::Error| {
            let key = e
                .span()
                .and_then(|s| path_at_offset(src, s.start))
                .unwrap_or_default();
            let mut message = explain_parse_message(e.message(), &key);
            // NB: the parser's span of a duplicate key covers the key itself; name it.
            if message == "duplicate key" {
                if let Some(k) = e.span().and_then(|s| src.get(s)) {
                    message = format!("duplicate key `{}`: each key may be given once", k.trim());
                }
            }
            ConfigIssue::new(key, e.span().map(|s| line_of_offset(src, s.start)), message)
        };
        let mut doc =
            toml::de::DeTable::parse(src).map_err(|e| config_error(vec![parse_issue(&e)]))?;
        let mut table: toml::Table =
            toml::from_str(src).map_err(|e| config_error(vec![parse_issue(&e)]))?;
        // Unknown keys are reported and removed, so that the values of the rest are still
        // checked and every problem of the file is reported at once.
        let mut issues = Vec::new();
        let raw = loop {
            let e = match RawConfig::deserialize(toml::de::Deserializer::from(doc.clone())) {
                Ok(raw) => break raw,
                Err(e) => e,
            };
            // NB: serde stops at the first missing field; every required key the
            // file lacks is listed at once instead.
            if e.message().starts_with("missing field") {
                let missing = missing_required(doc.get_ref(), src);
                if !missing.is_empty() {
                    issues.extend(missing);
                    issues.sort_by_key(|i: &ConfigIssue| i.line);
                    return Err(config_error(issues));
                }
            }
            issues.push(parse_issue(&e));
            let removed = match e.span() {
                Some(span)
                    if e.message().starts_with("unknown field")
                        && issues.len() <= MAX_UNKNOWN_KEYS =>
                {
                    remove_key_at(doc.get_mut(), span.start)
                }
                _ => None,
            };
            match removed {
                Some(path) => remove_path(&mut table, &path),
                None => return Err(config_error(issues)),
            }
        };
        issues.sort_by_key(|i: &ConfigIssue| i.line);
        let mut set_keys = Vec::new();
        let mut raw = raw;
        for s in sets {
            let (key, value) = parse_set(s)?;
            set::apply(&mut table, &key, value).map_err(|m| Error::option("set", s, m))?;
            raw = toml::Value::Table(table.clone())
                .try_into()
                .map_err(|e: toml::de::Error| {
                    Error::option(
                        "set",
                        s,
                        format!("`{key}`: {}", explain_parse_message(e.message(), &key)),
                    )
                })?;
            set_keys.push(key);
        }
        if let Some(method) = solver {
            set::apply(
                &mut table,
                "solver.method",
                toml::Value::String(method.name().to_string()),
            )
            .map_err(|m| Error::option("solver", method.name(), m))?;
            raw = toml::Value::Table(table.clone())
                .try_into()
                .map_err(|e: toml::de::Error| {
                    Error::Internal(format!("solver.method: {}", e.message()))
                })?;
        }
        // NB: `[fit]` changes nothing `analyze` computes, so it is not part of a run's
        // identity (a fitted config hashes as its geometry does).
        let mut identity = table.clone();
        identity.remove("fit");
        let canonical = toml::to_string(&identity).map_err(|e| Error::Internal(e.to_string()))?;
        let mut v = Validator {
            src,
            issues,
            set_keys,
        };
        let mut config = v.config(&raw);
        config.canonical = canonical;
        if !v.issues.is_empty() {
            return Err(config_error(v.issues));
        }
        if let Some(a) = accel {
            if a.iter().any(|v| !v.is_finite()) {
                return Err(Error::option(
                    "accel",
                    format!("{a:?}"),
                    "expected finite values",
                ));
            }
            config.load_cases = vec![acceleration_case(a.into())];
            config
                .canonical
                // NB: not a message: this comment is part of the run hash of every
                // sidecar already written, so it keeps its bytes.
                .push_str(&format!("\n# --accel {},{},{}\n", a[0], a[1], a[2]));
        }
        Ok(config)
    }

    /// The number of cables.
    pub fn cable_count(&self) -> usize {
        self.routes.len()
    }
}

/// A warning for pulleys whose point lies inside the grid's box: the platform's
/// reference point passes through them, so cables there point every way and the
/// points around them are infeasible by `tension_min` for a reason the map cannot show.
fn pulleys_within_reach(routes: &[CableRoute], grid: &crate::grid::Grid) -> Option<String> {
    let hi: Vec<f64> = (0..3)
        .map(|a| grid.coordinate(a, grid.counts[a].saturating_sub(1)))
        .collect();
    let inside: Vec<&str> = routes
        .iter()
        .filter(|r| (0..3).all(|a| (grid.lo[a]..=hi[a]).contains(&r.pulley.point[a])))
        .map(|r| r.name.as_str())
        .collect();
    if inside.is_empty() {
        return None;
    }
    Some(format!(
        "the pulley point of cable(s) {} lies inside the grid's box: the platform reaches it, and positions near a pulley pull its cable in every direction (expect points infeasible by tension_min there); pulleys are usually outside the workspace",
        inside.join(", ")
    ))
}

/// A warning for angles of `key` (rad) above 2 pi in magnitude: degrees typed as
/// radians, most likely (`[0, 0, 90]` is 90 rad, 5157 degrees).
fn degrees_as_radians(key: &str, angles: &[f64]) -> Option<String> {
    let big: Vec<f64> = angles
        .iter()
        .copied()
        .filter(|a| a.is_finite() && a.abs() > std::f64::consts::TAU)
        .collect();
    let first = *big.first()?;
    Some(format!(
        "{key}: angles are in radians; {first} rad is {:.0} degrees (more than a full turn): if degrees were meant, {first} degrees is {:.6} rad",
        first.to_degrees(),
        first.to_radians()
    ))
}

/// The load case of a single acceleration: one pure acceleration `a` (m/s^2), gravity added as for
/// every case, named after its components.
pub fn acceleration_case(a: Vector3<f64>) -> LoadCase {
    LoadCase::acceleration(format!("accel[{},{},{}]", a.x, a.y, a.z), a)
}

/// A point count for a message: exact while a float holds it exactly, else rounded.
fn approx_count(n: f64) -> String {
    if n < 2f64.powi(53) {
        format!("{n:.0}")
    } else if n.is_finite() {
        format!("about {n:.2e}")
    } else {
        "more than 1e308".into()
    }
}

/// Names for a message: `"a"`, `"a" or "b"`, `"a", "b" or "c"`.
pub(crate) fn one_of(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    match quoted.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// The required keys of the schema: the table (`""` for the top level, `cables[]` for
/// every entry of an array of tables) and its keys that have no default.
const REQUIRED: &[(&str, &[&str])] = &[
    ("", &["platform", "cable"]),
    ("platform", &["mass", "inertia"]),
    ("cable", &["diameter", "tension_min", "tension_max"]),
    ("cables[]", &["name", "pulley", "anchor"]),
    ("load_cases[]", &["name", "acceleration"]),
    ("grid", &["x", "y", "z", "step"]),
];

/// Every required key missing from the parsed file `doc` (of text `src`), each at the
/// line of the table that lacks it.
fn missing_required(doc: &toml::de::DeTable, src: &str) -> Vec<ConfigIssue> {
    use toml::de::DeValue;
    let mut issues = Vec::new();
    let mut check = |table: &toml::de::DeTable, name: &str, line: Option<usize>, keys: &[&str]| {
        for key in keys {
            if !table.contains_key(*key) {
                issues.push(ConfigIssue::new(
                    name.to_string(),
                    line,
                    format!("missing field `{key}`{}", unit_hint(key)),
                ));
            }
        }
    };
    for (table, keys) in REQUIRED {
        if table.is_empty() {
            check(doc, "", None, keys);
            continue;
        }
        let (name, entries) = match table.strip_suffix("[]") {
            Some(n) => (n, true),
            None => (*table, false),
        };
        let Some(value) = doc.get(name) else {
            continue;
        };
        let line = Some(line_of_offset(src, value.span().start));
        match value.get_ref() {
            DeValue::Table(t) if !entries => check(t, name, line, keys),
            DeValue::Array(a) if entries => {
                for (i, item) in a.iter().enumerate() {
                    if let DeValue::Table(t) = item.get_ref() {
                        let at = Some(line_of_offset(src, item.span().start));
                        check(t, &format!("{name}[{i}]"), at, keys);
                    }
                }
            }
            _ => {}
        }
    }
    issues
}

/// The unit a numeric key of the schema is given in, as a hint for a message.
fn unit_of(key: &str) -> Option<&'static str> {
    let last = key.rsplit('.').next().unwrap_or(key);
    Some(match last {
        "tension_min" | "tension_max" | "reference_tension" => "N",
        "diameter" | "radius" | "clearance" | "length_offset" | "moment_scale" | "step" => "m",
        "mass" => "kg",
        "modulus" => "Pa",
        "weight_per_length" => "N/m",
        "frequency" => "Hz",
        "time_lag" => "s",
        _ => return None,
    })
}

/// `" (a number in N)"` for a key with a unit, else nothing.
fn unit_hint(key: &str) -> String {
    unit_of(key).map_or_else(String::new, |u| format!(" (a number in {u})"))
}

/// Makes serde's messages say what is expected: untagged enums by their shapes, a wrong
/// type of a number `key` with its unit.
fn explain_parse_message(message: &str, key: &str) -> String {
    let m = message.trim();
    if let (Some(rest), Some(unit)) = (m.strip_prefix("invalid type: "), unit_of(key)) {
        if rest.ends_with("expected f64") {
            let got = rest
                .trim_end_matches("expected f64")
                .trim_end_matches([',', ' ']);
            return format!("expected a number in {unit}, got {got}");
        }
    }
    if m.contains("untagged enum RawInertia") {
        "expected 3 principal values [Ixx, Iyy, Izz] or a 3x3 matrix [[..], [..], [..]] (kg m^2)"
            .into()
    } else if m.contains("untagged enum RawStep") {
        "expected a number or 3 numbers [sx, sy, sz] (m)".into()
    } else {
        m.to_string()
    }
}

/// The dotted key path of the innermost key or value whose span contains `offset`.
fn path_at_offset(src: &str, offset: usize) -> Option<String> {
    use toml::de::{DeTable, DeValue};
    // NB: a table's own span need not cover its body (a `[header]` table), so the
    // search descends into every child rather than only into spans that contain it.
    fn in_value(v: &toml::Spanned<DeValue>, offset: usize) -> Option<String> {
        match v.get_ref() {
            DeValue::Table(t) => in_table(t, offset),
            DeValue::Array(a) => {
                a.iter()
                    .enumerate()
                    .find_map(|(i, item)| match in_value(item, offset) {
                        Some(sub) if sub.starts_with('[') => Some(format!("[{i}]{sub}")),
                        Some(sub) => Some(format!("[{i}].{sub}")),
                        None => item.span().contains(&offset).then(|| format!("[{i}]")),
                    })
            }
            _ => None,
        }
    }
    fn in_table(t: &DeTable, offset: usize) -> Option<String> {
        t.iter().find_map(|(k, v)| {
            let key = k.get_ref().as_ref();
            if k.span().contains(&offset) {
                return Some(key.to_string());
            }
            match in_value(v, offset) {
                Some(sub) if sub.starts_with('[') => Some(format!("{key}{sub}")),
                Some(sub) => Some(format!("{key}.{sub}")),
                None => v.span().contains(&offset).then(|| key.to_string()),
            }
        })
    }
    let doc = DeTable::parse(src).ok()?;
    in_table(doc.get_ref(), offset)
}

/// 1-based line of a byte offset.
fn line_of_offset(src: &str, offset: usize) -> usize {
    src.as_bytes()[..offset.min(src.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Unknown keys listed before the rest of the file is given up (each costs a parse).
const MAX_UNKNOWN_KEYS: usize = 100;

/// One step of a key path in a parsed document, owned.
#[derive(Debug, Clone, PartialEq)]
enum PathStep {
    Key(String),
    Index(usize),
}

/// Removes the entry whose key contains `offset` (the span of an "unknown field" error)
/// from `t`; returns its path, or `None` if no key is there.
fn remove_key_at(t: &mut toml::de::DeTable, offset: usize) -> Option<Vec<PathStep>> {
    use toml::de::DeValue;
    fn in_value(v: &mut DeValue, offset: usize) -> Option<Vec<PathStep>> {
        match v {
            DeValue::Table(t) => remove_key_at(t, offset),
            DeValue::Array(a) => a.iter_mut().enumerate().find_map(|(i, item)| {
                let mut path = in_value(item.get_mut(), offset)?;
                path.insert(0, PathStep::Index(i));
                Some(path)
            }),
            _ => None,
        }
    }
    if let Some(key) = t
        .keys()
        .find(|k| k.span().contains(&offset))
        .map(|k| k.get_ref().to_string())
    {
        t.remove(key.as_str());
        return Some(vec![PathStep::Key(key)]);
    }
    // NB: as in `path_at_offset`, a `[header]` table's span need not cover its body.
    t.iter_mut().find_map(|(k, v)| {
        let mut path = in_value(v.get_mut(), offset)?;
        path.insert(0, PathStep::Key(k.get_ref().to_string()));
        Some(path)
    })
}

/// Removes the value at `path` from `table`, if it is there.
fn remove_path(table: &mut toml::Table, path: &[PathStep]) {
    let Some((PathStep::Key(first), rest)) = path.split_first() else {
        return;
    };
    if rest.is_empty() {
        table.remove(first);
        return;
    }
    let mut value = match table.get_mut(first) {
        Some(v) => v,
        None => return,
    };
    for (i, step) in rest.iter().enumerate() {
        let last = i + 1 == rest.len();
        value = match (step, value) {
            (PathStep::Key(k), toml::Value::Table(t)) if last => {
                t.remove(k);
                return;
            }
            (PathStep::Key(k), toml::Value::Table(t)) => match t.get_mut(k) {
                Some(v) => v,
                None => return,
            },
            (PathStep::Index(j), toml::Value::Array(a)) if !last => match a.get_mut(*j) {
                Some(v) => v,
                None => return,
            },
            _ => return,
        };
    }
}

/// One step of a key path: a table key or an array index.
#[derive(Clone, Copy)]
enum Seg<'a> {
    Key(&'a str),
    Index(usize),
}

/// Finds the line of the value at `path` in the original source.
fn line_of_path(src: &str, path: &[Seg]) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let doc = DeTable::parse(src).ok()?;
    let mut span = doc.span();
    let mut table = Some(doc.get_ref());
    let mut array: Option<&[toml::Spanned<DeValue>]> = None;
    for seg in path {
        let value = match (*seg, table, array) {
            (Seg::Key(k), Some(t), _) => t.iter().find(|(key, _)| key.get_ref().as_ref() == k)?.1,
            (Seg::Index(i), _, Some(a)) => a.get(i)?,
            _ => return None,
        };
        span = value.span();
        table = None;
        array = None;
        match value.get_ref() {
            DeValue::Table(t) => table = Some(t),
            DeValue::Array(a) => array = Some(a),
            _ => {}
        }
    }
    Some(line_of_offset(src, span.start))
}

fn display_path(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Collects issues while turning raw structs into the validated model.
struct Validator<'a> {
    src: &'a str,
    issues: Vec<ConfigIssue>,
    set_keys: Vec<String>,
}

impl Validator<'_> {
    fn issue(&mut self, path: &[Seg], message: impl Into<String>) {
        let key = display_path(path);
        let dotted: String = path
            .iter()
            .map(|s| match s {
                Seg::Key(k) => k.to_string(),
                Seg::Index(i) => i.to_string(),
            })
            .collect::<Vec<_>>()
            .join(".");
        let from_set = self
            .set_keys
            .iter()
            .any(|k| dotted.starts_with(k.as_str()) || k.starts_with(&dotted));
        self.issues.push(ConfigIssue {
            line: line_of_path(self.src, path),
            key,
            message: message.into(),
            from_set,
        });
    }

    fn finite(&mut self, path: &[Seg], values: &[f64]) -> bool {
        if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
            self.issue(path, format!("must be a finite number, got {bad}"));
            false
        } else if let Some(big) = values.iter().find(|v| v.abs() > MAX_MAGNITUDE) {
            self.issue(
                path,
                format!("must be at most {MAX_MAGNITUDE:e} in magnitude (SI units), got {big:e}"),
            );
            false
        } else {
            true
        }
    }

    fn vec3(&mut self, path: &[Seg], v: Option<[f64; 3]>, default: [f64; 3]) -> Vector3<f64> {
        let v = v.unwrap_or(default);
        self.finite(path, &v);
        Vector3::from(v)
    }

    fn positive(&mut self, path: &[Seg], v: f64) {
        if self.finite(path, &[v]) && v <= 0.0 {
            self.issue(path, format!("must be > 0, got {v}"));
        }
    }

    /// A direction: any finite non-zero vector, normalised.
    fn axis(&mut self, path: &[Seg], v: [f64; 3]) -> Unit<Vector3<f64>> {
        let a = Vector3::from(v);
        if !self.finite(path, &v) {
            return Vector3::z_axis();
        }
        // NB: scaled by its largest component first, so that the norm of a tiny vector
        // such as [0, 0, 1e-300] does not underflow to zero.
        let scale = a.amax();
        if scale == 0.0 {
            self.issue(path, format!("must be a non-zero vector, got {v:?}"));
            return Vector3::z_axis();
        }
        Unit::new_normalize(a / scale)
    }

    /// True if `dotted` (for example `cable.tension_min`) was given by an override.
    fn given_by_set(&self, dotted: &str) -> bool {
        self.set_keys.iter().any(|k| k == dotted)
    }

    fn config(&mut self, raw: &RawConfig) -> Config {
        use Seg::{Index, Key};
        let gravity = self.vec3(
            &[Key("gravity")],
            raw.gravity.map(|v| v.0),
            [0.0, 0.0, -9.81],
        );

        // [platform]
        let p = &raw.platform;
        self.positive(&[Key("platform"), Key("mass")], p.mass);
        let inertia = match p.inertia {
            RawInertia::Principal(d) => Matrix3::from_diagonal(&Vector3::from(d.0)),
            RawInertia::Matrix(m) => Matrix3::from_fn(|i, j| m.0[i].0[j]),
        };
        let ipath = [Key("platform"), Key("inertia")];
        if self.finite(&ipath, inertia.as_slice()) {
            let asym = (inertia - inertia.transpose()).amax();
            if asym > 1e-9 * inertia.amax().max(1e-300) {
                self.issue(&ipath, "must be symmetric");
            } else if inertia.symmetric_eigenvalues().min() < -1e-12 * inertia.amax() {
                self.issue(
                    &ipath,
                    "must be positive semidefinite (principal values >= 0)",
                );
            }
        }
        let rpy = p.orientation.map_or([0.0; 3], |v| v.0);
        self.finite(&[Key("platform"), Key("orientation")], &rpy);
        // NB: from_euler_angles(roll, pitch, yaw) is R = Rz(yaw) Ry(pitch) Rx(roll).
        let orientation = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        let com = self.vec3(&[Key("platform"), Key("com")], p.com.map(|v| v.0), [0.0; 3]);
        let platform = Platform {
            mass: p.mass,
            inertia,
            com,
        };

        // [cable]
        let c = &raw.cable;
        self.positive(&[Key("cable"), Key("diameter")], c.diameter);
        let (tmin, tmax) = (c.tension_min, c.tension_max);
        let lim_ok = self.finite(&[Key("cable"), Key("tension_min")], &[tmin])
            & self.finite(&[Key("cable"), Key("tension_max")], &[tmax]);
        if lim_ok {
            if tmin < 0.0 {
                self.issue(
                    &[Key("cable"), Key("tension_min")],
                    format!("must be >= 0 (cables cannot push), got {tmin}"),
                );
            }
            if tmin >= tmax {
                // NB: blame the value that came from an override, and say so: the file's line
                // alone would point at a value the user did not change.
                let (min_set, max_set) = (
                    self.given_by_set("cable.tension_min"),
                    self.given_by_set("cable.tension_max"),
                );
                if min_set && !max_set {
                    self.issue(
                        &[Key("cable"), Key("tension_min")],
                        format!(
                            "must be less than tension_max ({tmax}, from the file), got {tmin}"
                        ),
                    );
                } else {
                    // NB: when both came from overrides, the issue of tension_max
                    // already says its value is one.
                    self.issue(
                        &[Key("cable"), Key("tension_max")],
                        format!("must be greater than tension_min ({tmin}), got {tmax}"),
                    );
                }
            }
        }
        let name = c.model.as_deref().unwrap_or(TensionModel::Rigid.name());
        let model = TensionModel::from_name(name).unwrap_or_else(|| {
            self.issue(
                &[Key("cable"), Key("model")],
                format!(
                    "must be {}, got \"{name}\"",
                    one_of(&TensionModel::ALL.map(TensionModel::name))
                ),
            );
            TensionModel::Rigid
        });
        let mut warnings = Vec::new();
        let mut dma_issues = Vec::new();
        let mut modulus_source = None;
        let modulus = match (c.modulus, &c.dma) {
            (Some(_), Some(_)) => {
                self.issue(
                    &[Key("cable"), Key("dma")],
                    "give either `cable.modulus` or a [[cable.dma]] table, not both",
                );
                None
            }
            (Some(e), None) => {
                self.positive(&[Key("cable"), Key("modulus")], e);
                modulus_source = Some(format!("cable.modulus = {e} Pa"));
                Some(e)
            }
            (None, Some(rows)) => {
                let tol = c.dma_tolerance.unwrap_or(DEFAULT_DMA_TOLERANCE);
                if !(tol.is_finite() && tol > 0.0 && tol < 1.0) {
                    self.issue(
                        &[Key("cable"), Key("dma_tolerance")],
                        format!("must be in (0, 1), got {tol}"),
                    );
                }
                let known = self.dma_known(c.dma_known_inconsistent.as_deref());
                self.dma(
                    rows,
                    c.frequency,
                    (tol, model.is_elastic(), known),
                    &mut warnings,
                    &mut dma_issues,
                    &mut modulus_source,
                )
            }
            (None, None) => {
                if model.is_elastic() {
                    self.issue(
                        &[Key("cable"), Key("model")],
                        format!(
                            "the {} model needs `cable.modulus` (Pa) or a [[cable.dma]] table",
                            model.name()
                        ),
                    );
                }
                None
            }
        };
        // NB: a warning, as for `frequency`: a config that `fit` wrote with a modulus in
        // place of the table may keep the mark.
        if c.dma_known_inconsistent.is_some() && c.dma.is_none() {
            warnings.push(
                "cable.dma_known_inconsistent is used only with a [[cable.dma]] table; ignored"
                    .into(),
            );
        }
        if c.frequency.is_some() && c.dma.is_none() {
            warnings
                .push("cable.frequency is used only with a [[cable.dma]] table; ignored".into());
        }
        let reference_tension = c.reference_tension.unwrap_or(0.0);
        self.finite(
            &[Key("cable"), Key("reference_tension")],
            &[reference_tension],
        );
        let weight_per_length = self.weight_per_length(c, model, &gravity, &mut warnings);
        let cable = CableProperties {
            diameter: c.diameter,
            model,
            modulus,
            reference_tension,
            weight_per_length,
        };
        // The properties were checked above; a law that still fails is reported once.
        let cable_law = match CableLaw::from_properties(&cable) {
            Ok(law) => law,
            Err(e) => {
                if self.issues.is_empty() {
                    self.issue(&[Key("cable")], e.to_string());
                }
                CableLaw::rigid()
            }
        };

        // [pulley] defaults
        let default_radius = raw.pulley.as_ref().and_then(|p| p.radius).unwrap_or(0.0);
        let default_axis = raw
            .pulley
            .as_ref()
            .and_then(|p| p.axis)
            .map_or([0.0, 0.0, 1.0], |v| v.0);
        if raw.pulley.as_ref().is_some_and(|p| p.radius.is_some()) {
            self.radius(&[Key("pulley"), Key("radius")], default_radius);
        }
        let default_axis_unit = if raw.pulley.as_ref().is_some_and(|p| p.axis.is_some()) {
            self.axis(&[Key("pulley"), Key("axis")], default_axis)
        } else {
            Vector3::z_axis()
        };

        // [[cables]]
        if raw.cables.is_empty() {
            self.issue(&[Key("cables")], "at least one [[cables]] entry is needed");
        }
        let mut routes = Vec::with_capacity(raw.cables.len());
        let mut calibration = Calibration::default();
        let mut names = std::collections::HashSet::new();
        for (i, e) in raw.cables.iter().enumerate() {
            let base = [Key("cables"), Index(i)];
            let at = |k| [base[0], base[1], Key(k)];
            if e.name.trim().is_empty() {
                self.issue(&at("name"), "must not be empty");
            } else if !names.insert(e.name.as_str()) {
                self.issue(&at("name"), format!("duplicate cable name \"{}\"", e.name));
            }
            self.finite(&at("pulley"), &e.pulley.0);
            self.finite(&at("anchor"), &e.anchor.0);
            let radius = match e.radius {
                Some(r) => {
                    self.radius(&at("radius"), r);
                    r
                }
                None => default_radius,
            };
            let axis = match e.axis {
                Some(a) => self.axis(&at("axis"), a.0),
                None => default_axis_unit,
            };
            let anchor_offset = self.calibration_keys(e, &base, &mut calibration);
            routes.push(CableRoute {
                name: e.name.clone(),
                pulley: Pulley {
                    point: Vector3::from(e.pulley.0),
                    radius,
                    axis,
                },
                anchor: Vector3::from(e.anchor.0) + anchor_offset,
            });
        }
        calibration.measurement = self.measurement(raw.measurement.as_ref());

        // [[load_cases]]
        let mut load_cases = Vec::new();
        // NB: a set, not a scan of the earlier names: 200k cases took quadratic time.
        let mut names = std::collections::HashSet::new();
        for (i, lc) in raw.load_cases.iter().enumerate() {
            let base = [Key("load_cases"), Index(i)];
            let at = |k| [base[0], base[1], Key(k)];
            if lc.name.trim().is_empty() {
                self.issue(&at("name"), "must not be empty");
            } else if !names.insert(lc.name.as_str()) {
                self.issue(
                    &at("name"),
                    format!("duplicate load case name \"{}\"", lc.name),
                );
            }
            let acceleration = self.vec3(&at("acceleration"), Some(lc.acceleration.0), [0.0; 3]);
            let angular_acceleration = self.vec3(
                &at("angular_acceleration"),
                lc.angular_acceleration.map(|v| v.0),
                [0.0; 3],
            );
            let angular_velocity = self.vec3(
                &at("angular_velocity"),
                lc.angular_velocity.map(|v| v.0),
                [0.0; 3],
            );
            let wrench = lc.wrench.map_or([0.0; 6], |v| v.0);
            self.finite(&at("wrench"), &wrench);
            let case = LoadCase {
                name: lc.name.clone(),
                acceleration,
                angular_acceleration,
                angular_velocity,
                external_wrench: Vector6::from_column_slice(&wrench),
            };
            let cases = match lc.accel_box.map(|v| v.0) {
                Some(b) => {
                    if self.finite(&at("accel_box"), &b) && b.iter().any(|&x| x < 0.0) {
                        self.issue(
                            &at("accel_box"),
                            format!("half-widths must be >= 0, got {b:?}"),
                        );
                    }
                    box_vertices(&case, &Vector3::from(b))
                }
                None => vec![case],
            };
            load_cases.extend(self.wrench_set(lc, &base, cases));
        }
        if load_cases.is_empty() {
            load_cases.push(LoadCase::acceleration("static", Vector3::zeros()));
        }

        warnings.extend(degrees_as_radians("platform.orientation", &rpy));
        if let Some(set) = &raw.orientation_set {
            for (key, list) in [
                ("roll", &set.roll),
                ("pitch", &set.pitch),
                ("yaw", &set.yaw),
            ] {
                let name = format!("orientation_set.{key}");
                warnings.extend(degrees_as_radians(&name, list.as_deref().unwrap_or(&[])));
            }
        }
        let (metrics, condition) = self.metrics_and_condition(raw);
        let solver = self.solver(raw.solver.as_ref());
        let grid = raw.grid.as_ref().and_then(|g| self.grid(g, &mut warnings));
        if let Some(g) = &grid {
            warnings.extend(pulleys_within_reach(&routes, g));
        }
        let orientation_set = self.orientation_set(raw);
        let motion = self.motion(raw, &routes, &platform, &gravity, grid.as_ref());
        let interference = self.interference(raw, &routes, &mut warnings);

        Config {
            name: raw.name.clone(),
            gravity,
            platform,
            orientation,
            orientation_rpy: rpy,
            orientation_set,
            motion,
            cable,
            limits: TensionLimits {
                min: tmin,
                max: tmax,
            },
            routes,
            load_cases,
            solver,
            grid,
            interference,
            metrics,
            condition,
            cable_law,
            modulus_source,
            dma_issues,
            warnings,
            canonical: String::new(),
            calibration,
        }
    }

    /// The calibration keys of one `[[cables]]` entry (at `base`) into `cal`; returns
    /// its anchor offset.
    fn calibration_keys(
        &mut self,
        e: &RawCableEntry,
        base: &[Seg<'static>; 2],
        cal: &mut Calibration,
    ) -> Vector3<f64> {
        let at = |k| [base[0], base[1], Seg::Key(k)];
        let mut value = |v: Option<f64>, key: &'static str| {
            let x = v.unwrap_or(0.0);
            if self.finite(&at(key), &[x]) {
                x
            } else {
                0.0
            }
        };
        let offset = value(e.length_offset, "length_offset");
        let scale = value(e.length_scale, "length_scale");
        let poly = value(e.length_poly, "length_poly");
        let drift = value(e.drift, "drift");
        if scale <= -1.0 {
            self.issue(
                &at("length_scale"),
                format!("must be > -1 (the encoder reads (1 + length_scale) times the length), got {scale}"),
            );
        }
        let offset3 = self.vec3(&at("anchor_offset"), e.anchor_offset.map(|v| v.0), [0.0; 3]);
        cal.lengths.push(LengthCalibration {
            offset,
            scale,
            poly,
        });
        cal.anchor_offsets.push(offset3.into());
        cal.drift.push(drift);
        offset3
    }

    /// `[measurement]`.
    fn measurement(&mut self, m: Option<&RawMeasurement>) -> MeasurementSetup {
        use Seg::Key;
        let Some(m) = m else {
            return MeasurementSetup::default();
        };
        let lag = m.time_lag.unwrap_or(0.0);
        self.finite(&[Key("measurement"), Key("time_lag")], &[lag]);
        let r = self.vec3(
            &[Key("measurement"), Key("frame_rotation")],
            m.frame_rotation.map(|v| v.0),
            [0.0; 3],
        );
        let t = self.vec3(
            &[Key("measurement"), Key("frame_translation")],
            m.frame_translation.map(|v| v.0),
            [0.0; 3],
        );
        let b = self.vec3(
            &[Key("measurement"), Key("body_offset")],
            m.body_offset.map(|v| v.0),
            [0.0; 3],
        );
        MeasurementSetup {
            time_lag: if lag.is_finite() { lag } else { 0.0 },
            frame: [r.x, r.y, r.z, t.x, t.y, t.z],
            body_offset: b.into(),
        }
    }

    /// A load case's `wrench_box` or `wrench_vertices` applied to each of `cases` (the
    /// case itself or its acceleration box's vertices).
    fn wrench_set(
        &mut self,
        lc: &RawLoadCase,
        base: &[Seg; 2],
        cases: Vec<LoadCase>,
    ) -> Vec<LoadCase> {
        use Seg::{Index, Key};
        let at = |k| [base[0], base[1], Key(k)];
        match (&lc.wrench_box, &lc.wrench_vertices) {
            (Some(_), Some(_)) => {
                self.issue(
                    &at("wrench_vertices"),
                    "give either wrench_box or wrench_vertices, not both",
                );
                cases
            }
            (Some(b), None) => {
                let b = b.0;
                if self.finite(&at("wrench_box"), &b) && b.iter().any(|&x| x < 0.0) {
                    self.issue(
                        &at("wrench_box"),
                        format!("half-widths [fx, fy, fz, mx, my, mz] must be >= 0, got {b:?}"),
                    );
                }
                let h = Vector6::from_column_slice(&b);
                cases
                    .iter()
                    .flat_map(|c| wrench_box_vertices(c, &h))
                    .collect()
            }
            (None, Some(vs)) => {
                if vs.is_empty() {
                    self.issue(
                        &at("wrench_vertices"),
                        "must list at least one wrench [fx, fy, fz, mx, my, mz]",
                    );
                }
                let mut offsets = Vec::with_capacity(vs.len());
                for (k, v) in vs.iter().enumerate() {
                    self.finite(&[base[0], base[1], Key("wrench_vertices"), Index(k)], &v.0);
                    offsets.push(Vector6::from_column_slice(&v.0));
                }
                cases
                    .iter()
                    .flat_map(|c| wrench_polytope_vertices(c, &offsets))
                    .collect()
            }
            (None, None) => cases,
        }
    }

    /// `[metrics]` and `[analysis]`.
    fn metrics_and_condition(&mut self, raw: &RawConfig) -> (Metrics, Condition) {
        use Seg::Key;
        let mut metrics = Metrics::default();
        if let Some(s) = raw.metrics.as_ref().and_then(|m| m.moment_scale) {
            let path = [Key("metrics"), Key("moment_scale")];
            let [lo, hi] = MOMENT_SCALE_RANGE;
            // NB: outside the range the moment rows are so much smaller or larger than
            // the force rows that the margin's pivot tolerance takes the cables for
            // rank-deficient (1e12: an empty margin), or the scaled rows overflow.
            if self.finite(&path, &[s]) && !(lo..=hi).contains(&s) {
                self.issue(
                    &path,
                    format!("must be a length from {lo:e} to {hi:e} m (moments are divided by it before they share a norm with forces), got {s:e}"),
                );
            }
            metrics.moment_scale = s;
        }
        let condition = match raw.analysis.as_ref().and_then(|a| a.condition.as_deref()) {
            None | Some("wrench_feasible") => Condition::WrenchFeasible,
            Some("wrench_closure") => Condition::WrenchClosure,
            Some(other) => {
                self.issue(
                    &[Key("analysis"), Key("condition")],
                    format!(
                        "unknown condition \"{other}\": expected {}",
                        one_of(&["wrench_feasible", "wrench_closure"])
                    ),
                );
                Condition::WrenchFeasible
            }
        };
        (metrics, condition)
    }

    /// `cable.dma_known_inconsistent`: the column it names.
    fn dma_known(&mut self, name: Option<&str>) -> Option<DmaColumn> {
        let name = name?;
        let column = DmaColumn::from_name(name);
        if column.is_none() {
            let names: Vec<&str> = DmaColumn::ALL.iter().map(|c| c.name()).collect();
            self.issue(
                &[Seg::Key("cable"), Seg::Key("dma_known_inconsistent")],
                format!(
                    "must name a [[cable.dma]] column ({}), got \"{name}\"",
                    names.join(", ")
                ),
            );
        }
        column
    }

    /// `cable.weight_per_length` (N/m): required, finite and >= 0 by the catenary model
    /// (docs/model.md 10), whose vertical is the world's z, so a weight needs gravity along -z;
    /// ignored, with a warning, by the other models.
    fn weight_per_length(
        &mut self,
        c: &raw::RawCable,
        model: TensionModel,
        gravity: &Vector3<f64>,
        warnings: &mut Vec<String>,
    ) -> f64 {
        use Seg::Key;
        let path = [Key("cable"), Key("weight_per_length")];
        match (model, c.weight_per_length) {
            (TensionModel::Catenary, None) => {
                self.issue(
                    &[Key("cable"), Key("model")],
                    "the catenary model needs `cable.weight_per_length` (N/m, 0 for a weightless cable)",
                );
                0.0
            }
            (_, Some(w)) if !(0.0..=MAX_MAGNITUDE).contains(&w) => {
                self.issue(
                    &path,
                    format!("must be a finite weight >= 0 (N/m), got {w}"),
                );
                0.0
            }
            (TensionModel::Catenary, Some(w)) => {
                if w > 0.0 && !(gravity.x == 0.0 && gravity.y == 0.0 && gravity.z < 0.0) {
                    self.issue(
                        &path,
                        format!(
                            "a cable weight needs gravity along -z (the catenary hangs in the world's z), got gravity [{}, {}, {}]",
                            gravity.x, gravity.y, gravity.z
                        ),
                    );
                }
                w
            }
            // NB: kept, not zeroed: `fit` (first-order sag) and `simulate` read it.
            (_, Some(w)) => {
                if w > 0.0 {
                    warnings.push(format!(
                        "cable.weight_per_length is used by the analysis only with model = \"catenary\" (this config's is \"{}\"): ignored by the analysis, read by fit and simulate",
                        model.name()
                    ));
                }
                w
            }
            (_, None) => 0.0,
        }
    }

    /// Reads the storage modulus at `cable.frequency` from the DMA table and checks the
    /// table (docs/model.md 7) with the relative `tolerance`. Only when an elastic model reads
    /// the table (`used`), rows that disagree and are not explained by the column known
    /// to disagree (`known`) become one warning line and `dma_issues` (one per row, for strict mode), in the
    /// same wording.
    fn dma(
        &mut self,
        rows: &[crate::cable::dma::DmaRow],
        frequency: Option<f64>,
        (tolerance, used, known): (f64, bool, Option<DmaColumn>),
        warnings: &mut Vec<String>,
        dma_issues: &mut Vec<ConfigIssue>,
        source: &mut Option<String>,
    ) -> Option<f64> {
        use Seg::{Index, Key};
        let table = match DmaTable::new(rows) {
            Ok(t) => t,
            Err(e) => {
                self.issue(&[Key("cable"), Key("dma")], e.to_string());
                return None;
            }
        };
        let check = check_dma_rows(rows, tolerance).ok().filter(|_| used);
        if let Some(check) = check {
            let known: Vec<DmaColumn> = known.into_iter().collect();
            warnings.extend(check.warning_line(&known));
            if let (Some(k), true) = (
                known.first(),
                check.rows.iter().all(|r| !r.explained_by(&known)),
            ) {
                warnings.push(format!(
                    "cable.dma_known_inconsistent = \"{k}\": that column alone explains no row's disagreement; the mark can go"
                ));
            }
            for row in check.unexplained(&known) {
                let mut path = vec![Key("cable"), Key("dma"), Index(row.row)];
                path.extend(row.blamed_column().map(|c| Key(c.name())));
                dma_issues.push(ConfigIssue::new(
                    display_path(&path),
                    line_of_path(self.src, &path),
                    row.detail(),
                ));
            }
        }
        let Some(f) = frequency else {
            self.issue(
                &[Key("cable"), Key("frequency")],
                "a [[cable.dma]] table needs `cable.frequency`, the motion frequency (Hz) the analysis is for",
            );
            return None;
        };
        match table.storage_modulus_at(f) {
            Ok(sm) => {
                if let Some(x) = sm.extrapolation.filter(|_| used) {
                    warnings.push(format!("cable.frequency: {x}"));
                }
                *source = Some(format!(
                    "storage modulus {} Pa at {f} Hz from [[cable.dma]]",
                    sm.value
                ));
                Some(sm.value)
            }
            Err(e) => {
                self.issue(&[Key("cable"), Key("frequency")], e.to_string());
                None
            }
        }
    }

    fn radius(&mut self, path: &[Seg], r: f64) {
        if self.finite(path, &[r]) && r < 0.0 {
            self.issue(path, format!("must be >= 0, got {r}"));
        }
    }

    fn solver(&mut self, raw: Option<&RawSolver>) -> SolverSettings {
        use Seg::Key;
        let mut s = SolverSettings::default();
        let Some(r) = raw else { return s };
        if let Some(name) = r.method.as_deref() {
            match SolverMethod::from_name(name) {
                Some(m) => s.method = m,
                None => self.issue(
                    &[Key("solver"), Key("method")],
                    format!(
                        "must be {}, got \"{name}\"",
                        one_of(&SolverMethod::ALL.map(SolverMethod::name))
                    ),
                ),
            }
        }
        for (key, value, target) in [
            ("tol_feas", r.tol_feas, &mut s.tol_feas),
            ("tol_gap_abs", r.tol_gap_abs, &mut s.tol_gap_abs),
            ("tol_gap_rel", r.tol_gap_rel, &mut s.tol_gap_rel),
            ("verify_tol", r.verify_tol, &mut s.verify_tol),
        ] {
            if let Some(v) = value {
                if !(v.is_finite() && v > 0.0 && v < 1.0) {
                    self.issue(
                        &[Key("solver"), Key(key)],
                        format!("must be in (0, 1), got {v}"),
                    );
                }
                *target = v;
            }
        }
        if let Some(m) = r.max_iter {
            if !(1..=100_000).contains(&m) {
                self.issue(
                    &[Key("solver"), Key("max_iter")],
                    format!("must be in 1..=100000, got {m}"),
                );
            } else {
                s.max_iter = m as u32;
            }
        }
        s
    }

    fn grid(&mut self, g: &RawGrid, warnings: &mut Vec<String>) -> Option<Grid> {
        use Seg::Key;
        let steps = match g.step {
            RawStep::Uniform(s) => [s; 3],
            RawStep::PerAxis(s) => s.0,
        };
        let mut ok = true;
        for s in steps {
            if !(s.is_finite() && s > 0.0) {
                self.issue(
                    &[Key("grid"), Key("step")],
                    format!("must be > 0 and finite, got {s}"),
                );
                ok = false;
                break;
            }
        }
        ok = ok && self.finite(&[Key("grid"), Key("step")], &steps);
        let ranges = [g.x.0, g.y.0, g.z.0];
        for (axis, r) in ["x", "y", "z"].iter().zip(ranges) {
            let path = [Key("grid"), Key(axis)];
            if !self.finite(&path, &r) {
                ok = false;
            } else if r[0] > r[1] {
                self.issue(
                    &path,
                    format!("lower bound {} is above upper bound {}", r[0], r[1]),
                );
                ok = false;
            }
        }
        if !ok {
            return None;
        }
        // NB: counted in floating point first: an integer count saturates (it printed
        // 18446744073709551615) and a step of 1e-300 has about 1e300 points.
        let counts: Vec<f64> = (0..3)
            .map(|a| ((ranges[a][1] - ranges[a][0]) / steps[a]).round() + 1.0)
            .collect();
        let total: f64 = counts.iter().product();
        if total.is_nan() || total > MAX_GRID_POINTS as f64 {
            self.issue(
                &[Key("grid")],
                format!(
                    "{} points ({} x {} x {}) is more than the limit of {}: use a coarser step or a smaller box",
                    approx_count(total),
                    approx_count(counts[0]),
                    approx_count(counts[1]),
                    approx_count(counts[2]),
                    MAX_GRID_POINTS
                ),
            );
            return None;
        }
        match Grid::new(ranges, steps) {
            Ok((grid, w)) => {
                warnings.extend(w);
                if grid.len() > MAX_GRID_POINTS {
                    self.issue(
                        &[Key("grid")],
                        format!(
                            "{} points ({} x {} x {}) is more than the limit of {}: use a coarser step or a smaller box",
                            grid.len(),
                            grid.counts[0],
                            grid.counts[1],
                            grid.counts[2],
                            MAX_GRID_POINTS
                        ),
                    );
                    return None;
                }
                Some(grid)
            }
            Err(m) => {
                self.issue(&[Key("grid")], m);
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = include_str!("../../configs/minimal.toml");

    /// The acceleration override is part of the validated input: the config holds its one load case, and
    /// the canonical text (hashed into a shard's sidecar) records it after the file's.
    #[test]
    fn accel_replaces_the_load_cases_and_is_recorded_in_the_canonical_text() {
        let plain = Config::from_str_with_sets(MINIMAL, "minimal.toml", &[]).unwrap();
        assert_eq!(plain.load_cases[0].name, "x5");
        let c =
            Config::from_str_with_overrides(MINIMAL, "minimal.toml", &[], Some([10.0, 0.0, -2.5]))
                .unwrap();
        assert_eq!(c.load_cases.len(), 1);
        assert_eq!(c.load_cases[0].name, "accel[10,0,-2.5]");
        assert_eq!(c.load_cases[0].acceleration, Vector3::new(10.0, 0.0, -2.5));
        assert_eq!(
            c.canonical,
            format!("{}\n# --accel 10,0,-2.5\n", plain.canonical)
        );
    }

    #[test]
    fn a_non_finite_accel_is_refused_after_the_config_errors() {
        let e = Config::from_str_with_overrides(
            MINIMAL,
            "minimal.toml",
            &[],
            Some([f64::NAN, 0.0, 0.0]),
        )
        .unwrap_err();
        assert!(matches!(&e, Error::Option { name: "accel", .. }), "{e}");
        let broken = MINIMAL.replace("mass = 1.0", "mass = -1.0");
        let e = Config::from_str_with_overrides(
            &broken,
            "minimal.toml",
            &[],
            Some([f64::NAN, 0.0, 0.0]),
        )
        .unwrap_err();
        assert!(matches!(&e, Error::Config(_)), "{e}");
    }
}
