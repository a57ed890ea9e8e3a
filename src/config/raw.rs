//! The config file as written: serde structs that mirror the TOML keys exactly. Unknown
//! keys are an error; values are checked afterwards, by the `Validator` in `mod.rs`.
//! Fixed-length arrays are [`Exact`]: the TOML reader would otherwise drop the values
//! past the length without a word.

use serde::de::{Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;
use std::marker::PhantomData;

/// An array of exactly `N` values: fewer or more is an error naming both lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exact<T, const N: usize>(pub [T; N]);

/// Three numbers, such as a point or an axis.
pub type V3 = Exact<f64, 3>;

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Exact<T, N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T, const N: usize>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>, const N: usize> Visitor<'de> for V<T, N> {
            type Value = Exact<T, N>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "an array of length {N}")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut items = Vec::with_capacity(N);
                while let Some(item) = seq.next_element()? {
                    items.push(item);
                }
                let len = items.len();
                items
                    .try_into()
                    .map(Exact)
                    .map_err(|_| serde::de::Error::invalid_length(len, &self))
            }
        }
        d.deserialize_seq(V::<T, N>(PhantomData))
    }
}

/// Top level of a config file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    pub name: Option<String>,
    pub gravity: Option<V3>,
    pub platform: RawPlatform,
    pub cable: RawCable,
    pub pulley: Option<RawPulley>,
    #[serde(default)]
    pub cables: Vec<RawCableEntry>,
    #[serde(default)]
    pub load_cases: Vec<RawLoadCase>,
    pub solver: Option<RawSolver>,
    pub grid: Option<RawGrid>,
    pub orientation_set: Option<RawOrientationSet>,
    pub interference: Option<RawInterference>,
    #[serde(default)]
    pub obstacles: Vec<RawObstacle>,
    /// `[fit]`: settings of `fit` only, read by `crate::fit::settings`.
    #[allow(dead_code)]
    pub fit: Option<toml::Table>,
    pub measurement: Option<RawMeasurement>,
    pub metrics: Option<RawMetrics>,
    pub analysis: Option<RawAnalysis>,
}

/// `[measurement]`: how the measurements of `fit` were taken (see `calibration.rs`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMeasurement {
    pub time_lag: Option<f64>,
    pub frame_rotation: Option<V3>,
    pub frame_translation: Option<V3>,
    pub body_offset: Option<V3>,
}

/// `[metrics]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMetrics {
    pub moment_scale: Option<f64>,
}

/// `[analysis]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAnalysis {
    pub condition: Option<String>,
}

/// `[platform]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPlatform {
    pub mass: f64,
    pub inertia: RawInertia,
    pub orientation: Option<V3>,
    pub com: Option<V3>,
    pub motion: Option<String>,
    pub shape: Option<RawShape>,
}

/// Inertia as 3 principal values or a full 3x3 matrix.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum RawInertia {
    Principal(V3),
    Matrix(Exact<V3, 3>),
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
    /// Weight per length (N/m).
    pub weight_per_length: Option<f64>,
}

/// `[pulley]`: defaults for every cable.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPulley {
    pub radius: Option<f64>,
    pub axis: Option<V3>,
}

/// One `[[cables]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCableEntry {
    pub name: String,
    pub pulley: V3,
    pub anchor: V3,
    pub radius: Option<f64>,
    pub axis: Option<V3>,
    pub length_offset: Option<f64>,
    pub length_scale: Option<f64>,
    pub length_poly: Option<f64>,
    pub anchor_offset: Option<V3>,
    pub drift: Option<f64>,
}

/// One `[[load_cases]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLoadCase {
    pub name: String,
    pub acceleration: V3,
    pub angular_acceleration: Option<V3>,
    pub angular_velocity: Option<V3>,
    pub wrench: Option<Exact<f64, 6>>,
    pub accel_box: Option<V3>,
    pub wrench_box: Option<Exact<f64, 6>>,
    pub wrench_vertices: Option<Vec<Exact<f64, 6>>>,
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
    pub x: Exact<f64, 2>,
    pub y: Exact<f64, 2>,
    pub z: Exact<f64, 2>,
    pub step: RawStep,
}

/// A grid step: one value for all axes or one per axis.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum RawStep {
    Uniform(f64),
    PerAxis(V3),
}

/// `[orientation_set]`: the product of three angle lists (rad) replaces
/// `platform.orientation`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOrientationSet {
    pub roll: Option<Vec<f64>>,
    pub pitch: Option<Vec<f64>>,
    pub yaw: Option<Vec<f64>>,
    pub require: Option<String>,
}

/// `[interference]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInterference {
    pub cable_cable: Option<bool>,
    pub clearance: Option<f64>,
}

/// `[platform.shape]`: a box centred on the platform frame or a vertex list.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawShape {
    #[serde(rename = "box")]
    pub cuboid: Option<V3>,
    pub vertices: Option<Vec<V3>>,
}

/// One `[[obstacles]]` entry: a box by centre and size, or a vertex list (world frame).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawObstacle {
    pub name: Option<String>,
    pub centre: Option<V3>,
    pub size: Option<V3>,
    pub vertices: Option<Vec<V3>>,
}
