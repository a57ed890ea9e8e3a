//! The config file as written: serde structs that mirror the TOML keys exactly. Unknown
//! keys are an error; values are checked afterwards, in `validate`.

use serde::Deserialize;

/// Top level of a config file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    pub name: Option<String>,
    pub gravity: Option<[f64; 3]>,
    pub platform: RawPlatform,
    pub cable: RawCable,
    pub pulley: Option<RawPulley>,
    #[serde(default)]
    pub cables: Vec<RawCableEntry>,
    #[serde(default)]
    pub load_cases: Vec<RawLoadCase>,
    pub solver: Option<RawSolver>,
    pub grid: Option<RawGrid>,
}

/// `[platform]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPlatform {
    pub mass: f64,
    pub inertia: RawInertia,
    pub orientation: Option<[f64; 3]>,
    pub com: Option<[f64; 3]>,
}

/// Inertia as 3 principal values or a full 3x3 matrix.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum RawInertia {
    Principal([f64; 3]),
    Matrix([[f64; 3]; 3]),
}

/// `[cable]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCable {
    pub diameter: f64,
    pub tension_min: f64,
    pub tension_max: f64,
    pub model: Option<String>,
    pub modulus: Option<f64>,
    pub reference_tension: Option<f64>,
    pub frequency: Option<f64>,
    pub dma: Option<Vec<crate::cable::dma::DmaRow>>,
    pub dma_tolerance: Option<f64>,
    /// A `[[cable.dma]]` column known to disagree: its disagreement is not warned.
    pub dma_known_inconsistent: Option<String>,
}

/// `[pulley]`: defaults for every cable.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPulley {
    pub radius: Option<f64>,
    pub axis: Option<[f64; 3]>,
}

/// One `[[cables]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCableEntry {
    pub name: String,
    pub pulley: [f64; 3],
    pub anchor: [f64; 3],
    pub radius: Option<f64>,
    pub axis: Option<[f64; 3]>,
}

/// One `[[load_cases]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLoadCase {
    pub name: String,
    pub acceleration: [f64; 3],
    pub angular_acceleration: Option<[f64; 3]>,
    pub angular_velocity: Option<[f64; 3]>,
    pub wrench: Option<[f64; 6]>,
    pub accel_box: Option<[f64; 3]>,
}

/// `[solver]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSolver {
    pub method: Option<String>,
    pub tol_feas: Option<f64>,
    pub tol_gap_abs: Option<f64>,
    pub tol_gap_rel: Option<f64>,
    pub max_iter: Option<i64>,
    pub verify_tol: Option<f64>,
}

/// `[grid]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGrid {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub z: [f64; 2],
    pub step: RawStep,
}

/// A grid step: one value for all axes or one per axis.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum RawStep {
    Uniform(f64),
    PerAxis([f64; 3]),
}
