//! Cable tension models (docs/model.md section 6): the unstretched (commanded) length,
//! elongation and axial stiffness of a cable from its geometric length and tension,
//! and the inverse law giving the tension at a fixed unstretched length.
//!
//! Submodules: [`dma`] reads and checks a table of dynamic moduli (docs/model.md section 7)
//! and [`stiffness`] builds the platform stiffness from the structure matrix and the
//! pulley kinematics (docs/model.md sections 2, 3 and 6).

pub mod catenary;
pub mod dma;
pub mod response;
pub mod stiffness;

use serde::Deserialize;
use thiserror::Error;

/// How a cable's tension depends on its geometric (stretched) length.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TensionModel {
    /// Inextensible cable: no unstretched length, elongation or axial stiffness.
    Rigid,
    /// Hooke's law on the engineering strain: `t = T_0 + E A_c (L - l) / l`.
    Linear,
    /// Logarithmic (true-strain) law of the paper's Eq. 18: `t = T_0 + E A_c ln(L / l)`.
    Log,
    /// Irvine's elastic catenary (docs/model.md 10): Hooke's law along a cable that sags
    /// under its weight `weight_per_length`; with no weight, the linear law exactly.
    /// Its per-cable formulas here are the straight linear cable's.
    Catenary,
}

// NB: every per-model formula lives in this impl, each a match without a wildcard arm,
// so a new model is one variant here plus its arms (and a config name in `name`).
impl TensionModel {
    /// Every model, in the order of their names in messages.
    pub const ALL: [TensionModel; 4] = [
        TensionModel::Rigid,
        TensionModel::Linear,
        TensionModel::Log,
        TensionModel::Catenary,
    ];

    /// The name used in configs.
    pub fn name(self) -> &'static str {
        match self {
            TensionModel::Rigid => "rigid",
            TensionModel::Linear => "linear",
            TensionModel::Log => "log",
            TensionModel::Catenary => "catenary",
        }
    }

    /// The model of a config name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Whether the cable stretches (has an unstretched length and an axial rigidity).
    pub fn is_elastic(self) -> bool {
        match self {
            TensionModel::Rigid => false,
            TensionModel::Linear | TensionModel::Log | TensionModel::Catenary => true,
        }
    }

    /// The strain `x = (t - T_0) / (E A_c)` at and below which the law has no
    /// unstretched length (excluded), if any.
    pub fn strain_floor(self) -> Option<f64> {
        match self {
            TensionModel::Linear | TensionModel::Catenary => Some(-1.0),
            TensionModel::Rigid | TensionModel::Log => None,
        }
    }

    /// Unstretched length `l` (m) of geometric length `L` at strain `x`: log
    /// `L e^-x`, linear `L / (1 + x)`; `None` for a rigid cable.
    pub fn unstretched_at_strain(self, length: f64, x: f64) -> Option<f64> {
        match self {
            TensionModel::Rigid => None,
            TensionModel::Log => Some(length * (-x).exp()),
            TensionModel::Linear | TensionModel::Catenary => Some(length / (1.0 + x)),
        }
    }

    /// Elongation `L - l` (m) at strain `x`; `None` for a rigid cable.
    pub fn elongation_at_strain(self, length: f64, x: f64) -> Option<f64> {
        // NB: computed without forming L - l, which cancels at the strains of
        // interest (~1e-3): log L (1 - e^-x) = -L expm1(-x), linear L x / (1 + x).
        match self {
            TensionModel::Rigid => None,
            TensionModel::Log => Some(-length * (-x).exp_m1()),
            TensionModel::Linear | TensionModel::Catenary => Some(length * x / (1.0 + x)),
        }
    }

    /// Axial stiffness `dt/dL` (N/m) at strain `x` for axial rigidity `ea`: log
    /// `E A_c / L`, linear `E A_c / l`; `None` for a rigid cable.
    pub fn stiffness_at_strain(self, ea: f64, length: f64, x: f64) -> Option<f64> {
        match self {
            TensionModel::Rigid => None,
            TensionModel::Log => Some(ea / length),
            // NB: E A_c / l with l = L / (1 + x), written without the division by l.
            TensionModel::Linear | TensionModel::Catenary => Some(ea * (1.0 + x) / length),
        }
    }

    /// Axial stiffness `dt/dL` (N/m) at geometric length `L` and unstretched length
    /// `l`; `None` for a rigid cable.
    pub fn stiffness_at_lengths(self, ea: f64, length: f64, l: f64) -> Option<f64> {
        match self {
            TensionModel::Rigid => None,
            TensionModel::Log => Some(ea / length),
            TensionModel::Linear | TensionModel::Catenary => Some(ea / l),
        }
    }

    /// Tension (N) at geometric length `L` and unstretched length `l` with reference
    /// tension `t0`; `None` for a rigid cable.
    pub fn tension_at_lengths(self, t0: f64, ea: f64, length: f64, l: f64) -> Option<f64> {
        match self {
            TensionModel::Rigid => None,
            // NB: ln(L / l) rather than ln L - ln l: one rounding, no cancellation.
            TensionModel::Log => Some(t0 + ea * (length / l).ln()),
            TensionModel::Linear | TensionModel::Catenary => Some(t0 + ea * (length - l) / l),
        }
    }
}

/// The cable as configured, limits aside.
#[derive(Debug, Clone, PartialEq)]
pub struct CableProperties {
    /// Diameter (m).
    pub diameter: f64,
    /// Tension model.
    pub model: TensionModel,
    /// Elastic modulus `E` (Pa), when given.
    pub modulus: Option<f64>,
    /// Reference tension `T_0` at which unstretched lengths are measured (N).
    pub reference_tension: f64,
    /// Weight per unstretched length `w` (N/m, `[cable] weight_per_length`, 0 without):
    /// the catenary model hangs the cable by it; the straight laws do not use it, `fit`
    /// uses it in its first-order sag term and `simulate` in its truth.
    pub weight_per_length: f64,
}

/// Invalid input to, or result of, a cable law.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CableError {
    /// A cable parameter (modulus, diameter, reference tension) is out of range.
    #[error("cable parameter {name} = {value} is invalid: {requirement}")]
    InvalidParameter {
        /// Name of the parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What the value must satisfy.
        requirement: &'static str,
    },
    /// An argument (length, tension) is out of range.
    #[error("{name} = {value} is invalid: {requirement}")]
    InvalidInput {
        /// Name of the argument.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What the value must satisfy.
        requirement: &'static str,
    },
    /// An elastic model was configured without a modulus.
    #[error("the {} tension model needs an elastic modulus", model.name())]
    MissingModulus {
        /// The model configured.
        model: TensionModel,
    },
    /// The linear law has no unstretched length for `t - T_0 <= -E A_c`.
    #[error(
        "tension {tension} N is outside the linear model's range: t - T_0 must exceed -E A_c, \
         i.e. t > {limit} N"
    )]
    TensionBelowLinearLimit {
        /// The tension given (N).
        tension: f64,
        /// The lower bound `T_0 - E A_c` (N), excluded.
        limit: f64,
    },
    /// The result overflowed or is otherwise not a finite number.
    #[error("{quantity} is not finite for these inputs")]
    NonFinite {
        /// What was being computed.
        quantity: &'static str,
    },
}

/// The unstretched length, elongation and axial stiffness of one cable at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableState {
    /// Unstretched (commanded) length `l` (m): what the winch must pay out.
    pub unstretched_length: f64,
    /// Elongation `L - l` (m).
    pub elongation: f64,
    /// Axial stiffness `k = dt/dL` at constant unstretched length (N/m).
    pub axial_stiffness: f64,
}

/// A cable's constitutive law: tension model, Young's modulus `E` (Pa), diameter
/// `d` (m, cross-section `A_c = pi d^2 / 4`) and reference tension `T_0` (N) at which
/// the unstretched length is measured.
///
/// Every method validates its arguments and returns `Ok(None)` for a rigid cable,
/// an error for nonsense input, and never NaN. Negative tensions are accepted as
/// numbers (the law is then extrapolated into compression); keeping cables taut is
/// the tension distribution's job.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableLaw {
    model: TensionModel,
    youngs_modulus: f64,
    diameter: f64,
    reference_tension: f64,
}

fn require_positive(name: &'static str, value: f64) -> Result<f64, CableError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CableError::InvalidInput {
            name,
            value,
            requirement: "must be finite and positive",
        })
    }
}

fn require_finite(name: &'static str, value: f64) -> Result<f64, CableError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CableError::InvalidInput {
            name,
            value,
            requirement: "must be finite",
        })
    }
}

fn finite(quantity: &'static str, value: f64) -> Result<f64, CableError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CableError::NonFinite { quantity })
    }
}

impl CableLaw {
    /// A law from its model and parameters. For [`TensionModel::Rigid`] the
    /// parameters are stored but not used nor validated; otherwise `E > 0`, `d > 0`
    /// and `T_0` finite are required.
    pub fn new(
        model: TensionModel,
        youngs_modulus: f64,
        diameter: f64,
        reference_tension: f64,
    ) -> Result<Self, CableError> {
        if model.is_elastic() {
            let positive = |name, value: f64| {
                if value.is_finite() && value > 0.0 {
                    Ok(())
                } else {
                    Err(CableError::InvalidParameter {
                        name,
                        value,
                        requirement: "must be finite and positive",
                    })
                }
            };
            positive("youngs_modulus", youngs_modulus)?;
            positive("diameter", diameter)?;
            if !reference_tension.is_finite() {
                return Err(CableError::InvalidParameter {
                    name: "reference_tension",
                    value: reference_tension,
                    requirement: "must be finite",
                });
            }
            let axial_rigidity = youngs_modulus * std::f64::consts::PI * diameter * diameter / 4.0;
            if !(axial_rigidity.is_finite() && axial_rigidity > 0.0) {
                return Err(CableError::InvalidParameter {
                    name: "youngs_modulus * cross_section_area",
                    value: axial_rigidity,
                    requirement: "must be finite and positive",
                });
            }
        }
        Ok(Self {
            model,
            youngs_modulus,
            diameter,
            reference_tension,
        })
    }

    /// The law of configured cable properties; an elastic model needs a modulus.
    pub fn from_properties(properties: &CableProperties) -> Result<Self, CableError> {
        match (properties.model.is_elastic(), properties.modulus) {
            (false, _) => Ok(Self::rigid()),
            (true, Some(e)) => Self::new(
                properties.model,
                e,
                properties.diameter,
                properties.reference_tension,
            ),
            (true, None) => Err(CableError::MissingModulus {
                model: properties.model,
            }),
        }
    }

    /// An inextensible cable.
    pub fn rigid() -> Self {
        Self {
            model: TensionModel::Rigid,
            youngs_modulus: f64::INFINITY,
            diameter: 0.0,
            reference_tension: 0.0,
        }
    }

    /// The tension model.
    pub fn model(&self) -> TensionModel {
        self.model
    }

    /// Young's modulus `E` (Pa) as given.
    pub fn youngs_modulus(&self) -> f64 {
        self.youngs_modulus
    }

    /// Cable diameter `d` (m) as given.
    pub fn diameter(&self) -> f64 {
        self.diameter
    }

    /// Reference tension `T_0` (N) as given.
    pub fn reference_tension(&self) -> f64 {
        self.reference_tension
    }

    /// Cross-section area `A_c = pi d^2 / 4` (m^2).
    pub fn cross_section_area(&self) -> f64 {
        std::f64::consts::PI * self.diameter * self.diameter / 4.0
    }

    /// Axial rigidity `E A_c` (N); `None` for a rigid cable.
    pub fn axial_rigidity(&self) -> Option<f64> {
        self.model
            .is_elastic()
            .then(|| self.youngs_modulus * self.cross_section_area())
    }

    /// Strain measure `x = (t - T_0) / (E A_c)` (log: true strain, linear:
    /// engineering strain) after validating the tension.
    fn strain(&self, tension: f64) -> Result<Option<(f64, f64)>, CableError> {
        require_finite("tension", tension)?;
        let Some(ea) = self.axial_rigidity() else {
            return Ok(None);
        };
        let x = finite("strain", (tension - self.reference_tension) / ea)?;
        if self.model.strain_floor().is_some_and(|floor| x <= floor) {
            return Err(CableError::TensionBelowLinearLimit {
                tension,
                limit: self.reference_tension - ea,
            });
        }
        Ok(Some((x, ea)))
    }

    /// Unstretched (commanded) length `l` (m) of a cable of geometric length `L` (m)
    /// carrying tension `t` (N).
    pub fn unstretched_length(
        &self,
        geometric_length: f64,
        tension: f64,
    ) -> Result<Option<f64>, CableError> {
        let length = require_positive("geometric_length", geometric_length)?;
        let Some((x, _)) = self.strain(tension)? else {
            return Ok(None);
        };
        let Some(l) = self.model.unstretched_at_strain(length, x) else {
            return Ok(None);
        };
        if !(l.is_finite() && l > 0.0) {
            return Err(CableError::NonFinite {
                quantity: "unstretched length",
            });
        }
        Ok(Some(l))
    }

    /// Elongation `L - l` (m) of a cable of geometric length `L` (m) carrying
    /// tension `t` (N).
    pub fn elongation(
        &self,
        geometric_length: f64,
        tension: f64,
    ) -> Result<Option<f64>, CableError> {
        let length = require_positive("geometric_length", geometric_length)?;
        let Some((x, _)) = self.strain(tension)? else {
            return Ok(None);
        };
        let Some(e) = self.model.elongation_at_strain(length, x) else {
            return Ok(None);
        };
        finite("elongation", e).map(Some)
    }

    /// Axial stiffness `k = dt/dL` at constant unstretched length (N/m) of a cable of
    /// geometric length `L` (m) carrying tension `t` (N): log `E A_c / L`, linear
    /// `E A_c / l`.
    pub fn axial_stiffness(
        &self,
        geometric_length: f64,
        tension: f64,
    ) -> Result<Option<f64>, CableError> {
        let length = require_positive("geometric_length", geometric_length)?;
        let Some((x, ea)) = self.strain(tension)? else {
            return Ok(None);
        };
        let Some(k) = self.model.stiffness_at_strain(ea, length, x) else {
            return Ok(None);
        };
        finite("axial stiffness", k).map(Some)
    }

    /// Axial stiffness `k = dt/dL` (N/m) at geometric length `L` and unstretched
    /// length `l` (both m).
    pub fn axial_stiffness_at(
        &self,
        geometric_length: f64,
        unstretched_length: f64,
    ) -> Result<Option<f64>, CableError> {
        let length = require_positive("geometric_length", geometric_length)?;
        let l = require_positive("unstretched_length", unstretched_length)?;
        let Some(ea) = self.axial_rigidity() else {
            return Ok(None);
        };
        let Some(k) = self.model.stiffness_at_lengths(ea, length, l) else {
            return Ok(None);
        };
        finite("axial stiffness", k).map(Some)
    }

    /// Tension `t` (N) of a cable of geometric length `L` and unstretched length `l`
    /// (both m): the inverse of [`CableLaw::unstretched_length`].
    pub fn tension(
        &self,
        geometric_length: f64,
        unstretched_length: f64,
    ) -> Result<Option<f64>, CableError> {
        let length = require_positive("geometric_length", geometric_length)?;
        let l = require_positive("unstretched_length", unstretched_length)?;
        let Some(ea) = self.axial_rigidity() else {
            return Ok(None);
        };
        let Some(t) = self
            .model
            .tension_at_lengths(self.reference_tension, ea, length, l)
        else {
            return Ok(None);
        };
        finite("tension", t).map(Some)
    }

    /// Unstretched length, elongation and axial stiffness together.
    pub fn state(
        &self,
        geometric_length: f64,
        tension: f64,
    ) -> Result<Option<CableState>, CableError> {
        // NB: one strain for the three (this runs per cable, case and point): the checks
        // of unstretched_length, elongation and axial_stiffness one after the other, in
        // their order; their repeats could only pass again.
        let length = require_positive("geometric_length", geometric_length)?;
        let Some((x, ea)) = self.strain(tension)? else {
            return Ok(None);
        };
        self.state_at(length, x, ea)
    }

    /// [`CableLaw::state`] at a validated length and strain `x` of axial rigidity `ea`.
    fn state_at(&self, length: f64, x: f64, ea: f64) -> Result<Option<CableState>, CableError> {
        let Some(unstretched_length) = self.model.unstretched_at_strain(length, x) else {
            return Ok(None);
        };
        if !(unstretched_length.is_finite() && unstretched_length > 0.0) {
            return Err(CableError::NonFinite {
                quantity: "unstretched length",
            });
        }
        let elongation = match self.model.elongation_at_strain(length, x) {
            Some(e) => finite("elongation", e)?,
            None => 0.0,
        };
        let axial_stiffness = match self.model.stiffness_at_strain(ea, length, x) {
            Some(k) => finite("axial stiffness", k)?,
            None => 0.0,
        };
        Ok(Some(CableState {
            unstretched_length,
            elongation,
            axial_stiffness,
        }))
    }

    /// [`CableLaw::state`] with the unstretched length and the elongation left out
    /// (NaN) where `wanted(x)` at the strain `x = (t - T_0) / (E A_c)` says they are not
    /// needed and they are proved to exist: the straight laws at `|x| <= 1/2` and a
    /// geometric length in `[1e-100, 1e100]`, where neither can fail. The result is
    /// otherwise [`CableLaw::state`]'s to the bit, errors included; the second value
    /// says whether the two were left out.
    pub fn state_if(
        &self,
        geometric_length: f64,
        tension: f64,
        wanted: impl FnOnce(f64) -> bool,
    ) -> Result<Option<(CableState, bool)>, CableError> {
        let length = require_positive("geometric_length", geometric_length)?;
        let Some((x, ea)) = self.strain(tension)? else {
            return Ok(None);
        };
        let straight = matches!(self.model, TensionModel::Log | TensionModel::Linear);
        // NB: l = L e^-x or L / (1 + x) is then within [L / 2, 2 L]: finite, positive.
        let proved = straight && x.abs() <= 0.5 && (1e-100..=1e100).contains(&length);
        if proved && !wanted(x) {
            let axial_stiffness = match self.model.stiffness_at_strain(ea, length, x) {
                Some(k) => finite("axial stiffness", k)?,
                None => 0.0,
            };
            let state = CableState {
                unstretched_length: f64::NAN,
                elongation: f64::NAN,
                axial_stiffness,
            };
            return Ok(Some((state, true)));
        }
        self.state_at(length, x, ea).map(|s| s.map(|s| (s, false)))
    }
}

/// An upper bound of the elongation `L - l` that [`CableLaw::state`] computes at
/// strain `x` (the same rounded `x`) and geometric length `L`, under the log or the
/// linear law at `|x| <= 1/2`: the exact elongation is at most `L x` for both
/// (`1 - e^-x <= x`, `x / (1 + x) <= x`), the computed one within a few roundings of it.
pub fn elongation_bound(length: f64, x: f64) -> f64 {
    let lx = length * x;
    // NB: the roundings are below 1e-15 |L x|; the margin is a thousand times that.
    lx + 1e-12 * lx.abs() + f64::MIN_POSITIVE
}

/// An upper bound of `|l_linear - l_log|` as computed from the two laws' unstretched
/// lengths at the same strain `x`, `|x| <= 1/2`, and geometric length `L`: exactly
/// `L (1 / (1 + x) - e^-x) = L sum_(n>=2) (-x)^n (1 - 1/n!)`, at most
/// `L (x^2 / 2 + |x|^3 / (1 - |x|))`; each computed length is within a few roundings
/// of at most `2 L`, so `1e-13 L` more covers them.
pub fn model_difference_bound(length: f64, x: f64) -> f64 {
    let a = x.abs();
    let g = 0.5 * a * a + a * a * a / (1.0 - a);
    length * g * (1.0 + 1e-12) + 1e-13 * length + f64::MIN_POSITIVE
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 6 mm cable with E = 75 GPa: E A_c ~ 2.12 MN.
    fn law(model: TensionModel, t0: f64) -> CableLaw {
        CableLaw::new(model, 75e9, 6e-3, t0).unwrap()
    }

    #[test]
    fn axial_rigidity_of_the_papers_cable() {
        let ea = law(TensionModel::Log, 0.0).axial_rigidity().unwrap();
        let expected = 75e9 * std::f64::consts::PI * 36e-6 / 4.0;
        assert!((ea - expected).abs() <= 1e-9 * expected);
        assert!((ea - 2.1206e6).abs() < 1e2, "E A_c = {ea}");
        assert_eq!(law(TensionModel::Rigid, 0.0).axial_rigidity(), None);
    }

    #[test]
    fn log_and_linear_differ_by_the_second_order_term() {
        let length = 0.9;
        for eps in [1e-3, 1e-2] {
            let log = law(TensionModel::Log, 50.0);
            let lin = law(TensionModel::Linear, 50.0);
            let t = 50.0 + log.axial_rigidity().unwrap() * eps;
            let l_log = log.unstretched_length(length, t).unwrap().unwrap();
            let l_lin = lin.unstretched_length(length, t).unwrap().unwrap();
            // First order: both are L (1 - eps).
            assert!((l_log - length * (1.0 - eps)).abs() <= length * eps * eps);
            assert!((l_lin - length * (1.0 - eps)).abs() <= length * eps * eps);
            // Second order: l_lin - l_log = L (eps^2/2 - 5 eps^3/6 + 23 eps^4/24 ...).
            // The difference of elongations avoids the cancellation in l_lin - l_log.
            let diff = log.elongation(length, t).unwrap().unwrap()
                - lin.elongation(length, t).unwrap().unwrap();
            assert!((diff - (l_lin - l_log)).abs() <= 1e-12 * length);
            let ratio = diff / (length * eps * eps / 2.0);
            assert!((ratio - 1.0).abs() <= 2.0 * eps, "eps {eps}: ratio {ratio}");
            // Sharper: the O(eps) correction is -5 eps / 3, the next one 23 eps^2 / 12.
            assert!(
                (ratio - (1.0 - 5.0 * eps / 3.0)).abs() <= 2.0 * eps * eps,
                "eps {eps}: ratio {ratio}"
            );
        }
    }

    #[test]
    fn axial_stiffness_is_dt_dl_at_constant_unstretched_length() {
        for model in [TensionModel::Log, TensionModel::Linear] {
            let law = law(model, 20.0);
            for (length, t) in [(0.35, 100.0), (0.9, 1500.0), (1.2, 4000.0), (0.5, 5.0)] {
                let l = law.unstretched_length(length, t).unwrap().unwrap();
                let k = law.axial_stiffness(length, t).unwrap().unwrap();
                let k_at = law.axial_stiffness_at(length, l).unwrap().unwrap();
                assert!((k - k_at).abs() <= 1e-12 * k, "{model:?}: {k} vs {k_at}");
                let h = 1e-6 * length;
                let tp = law.tension(length + h, l).unwrap().unwrap();
                let tm = law.tension(length - h, l).unwrap().unwrap();
                let fd = (tp - tm) / (2.0 * h);
                // NB: truncation ~ k h^2 / L^2 ~ 1e-12 k; rounding ~ 1e-16 t / h.
                assert!(
                    (fd - k).abs() <= 1e-7 * k,
                    "{model:?} L {length}: fd {fd} k {k}"
                );
            }
        }
        // The models' stiffnesses differ: E A_c / L versus E A_c / l.
        let (log, lin) = (law(TensionModel::Log, 0.0), law(TensionModel::Linear, 0.0));
        let (k_log, k_lin) = (
            log.axial_stiffness(1.0, 4000.0).unwrap().unwrap(),
            lin.axial_stiffness(1.0, 4000.0).unwrap().unwrap(),
        );
        assert!(((k_lin - k_log) / k_log - 4000.0 / log.axial_rigidity().unwrap()).abs() < 1e-12);
    }

    #[test]
    fn tension_round_trip() {
        for model in [TensionModel::Log, TensionModel::Linear] {
            for t0 in [0.0, 1500.0] {
                let law = law(model, t0);
                for length in [0.1, 0.73, 2.5] {
                    for t in [-500.0, 0.0, 1.0, 250.0, 4000.0, 1e5] {
                        let l = law.unstretched_length(length, t).unwrap().unwrap();
                        let back = law.tension(length, l).unwrap().unwrap();
                        // NB: t is recovered from ln(L / l) times E A_c ~ 2e6 N, so the
                        // absolute error is a few ulps of E A_c.
                        assert!(
                            (back - t).abs() <= 1e-8,
                            "{model:?} {t0} {length} {t}: {back}"
                        );
                        let e = law.elongation(length, t).unwrap().unwrap();
                        assert!((e - (length - l)).abs() <= 1e-15 + 1e-12 * length);
                        let s = law.state(length, t).unwrap().unwrap();
                        assert_eq!(s.unstretched_length, l);
                        assert_eq!(s.elongation, e);
                    }
                }
            }
        }
    }

    #[test]
    fn rigid_cables_have_no_elastic_quantities() {
        for law in [CableLaw::rigid(), law(TensionModel::Rigid, 0.0)] {
            assert_eq!(law.unstretched_length(1.0, 100.0), Ok(None));
            assert_eq!(law.elongation(1.0, 100.0), Ok(None));
            assert_eq!(law.axial_stiffness(1.0, 100.0), Ok(None));
            assert_eq!(law.axial_stiffness_at(1.0, 0.9), Ok(None));
            assert_eq!(law.tension(1.0, 0.9), Ok(None));
            assert_eq!(law.state(1.0, 100.0), Ok(None));
            // Inputs are still validated.
            assert!(law.unstretched_length(-1.0, 100.0).is_err());
        }
    }

    #[test]
    fn nonsense_is_an_error_never_nan() {
        let lin = law(TensionModel::Linear, 100.0);
        let log = law(TensionModel::Log, 100.0);
        let ea = lin.axial_rigidity().unwrap();
        // The linear law has no unstretched length at t - T_0 <= -E A_c.
        for t in [100.0 - ea, 100.0 - 2.0 * ea] {
            assert!(matches!(
                lin.unstretched_length(1.0, t),
                Err(CableError::TensionBelowLinearLimit { .. })
            ));
            assert!(lin.elongation(1.0, t).is_err());
            assert!(lin.axial_stiffness(1.0, t).is_err());
        }
        // The log law overflows rather than failing in range: reported, not inf.
        assert!(matches!(
            log.unstretched_length(1.0, -1e4 * ea),
            Err(CableError::NonFinite { .. })
        ));
        for law in [lin, log] {
            for bad in [f64::NAN, f64::INFINITY, 0.0, -1.0] {
                assert!(law.unstretched_length(bad, 10.0).is_err());
                assert!(law.tension(bad, 0.5).is_err());
                assert!(law.tension(0.5, bad).is_err());
                assert!(law.axial_stiffness_at(0.5, bad).is_err());
            }
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                assert!(law.unstretched_length(1.0, bad).is_err());
                assert!(law.state(1.0, bad).is_err());
            }
        }
        for (e, d, t0) in [(0.0, 6e-3, 0.0), (75e9, -1.0, 0.0), (75e9, 6e-3, f64::NAN)] {
            assert!(CableLaw::new(TensionModel::Log, e, d, t0).is_err());
            assert!(CableLaw::new(TensionModel::Linear, e, d, t0).is_err());
            assert!(CableLaw::new(TensionModel::Rigid, e, d, t0).is_ok());
        }
    }

    #[test]
    fn law_from_configured_properties() {
        let props = |model, modulus| CableProperties {
            diameter: 6e-3,
            model,
            modulus,
            reference_tension: 10.0,
            weight_per_length: 0.0,
        };
        let law = CableLaw::from_properties(&props(TensionModel::Log, Some(75e9))).unwrap();
        assert_eq!(
            law,
            CableLaw::new(TensionModel::Log, 75e9, 6e-3, 10.0).unwrap()
        );
        assert_eq!(
            CableLaw::from_properties(&props(TensionModel::Linear, None)),
            Err(CableError::MissingModulus {
                model: TensionModel::Linear
            })
        );
        let rigid = CableLaw::from_properties(&props(TensionModel::Rigid, None)).unwrap();
        assert_eq!(rigid.model(), TensionModel::Rigid);
        for m in TensionModel::ALL {
            assert_eq!(m.name(), format!("{m:?}").to_lowercase());
        }
    }

    #[test]
    fn models_deserialize_from_lowercase_names() {
        use serde::de::value::{Error, StrDeserializer};
        use serde::de::IntoDeserializer;
        let parse = |s: &'static str| {
            let d: StrDeserializer<'_, Error> = s.into_deserializer();
            TensionModel::deserialize(d)
        };
        assert_eq!(parse("log").unwrap(), TensionModel::Log);
        assert_eq!(parse("linear").unwrap(), TensionModel::Linear);
        assert_eq!(parse("rigid").unwrap(), TensionModel::Rigid);
        assert!(parse("Log").is_err());
    }

    /// The state of one cable under `model` at geometric length `length` and strain
    /// about `x` through [`CableLaw::state_if`], with the strain it computed: `None`
    /// where it computed none (out of `|x| <= 1/2` after rounding) or failed.
    fn pruned_state(
        model: TensionModel,
        t0: f64,
        length: f64,
        x: f64,
        keep: bool,
    ) -> Option<(CableState, bool, f64)> {
        let law = law(model, t0);
        let tension = t0 + x * law.axial_rigidity().unwrap();
        let mut seen = None;
        let (state, left_out) = law
            .state_if(length, tension, |x| {
                seen = Some(x);
                keep
            })
            .ok()??;
        Some((state, left_out, seen?))
    }

    /// Checks both bounds and `state_if` against `state` at one (L, x): the bounds are
    /// at least the computed elongation and `|l_linear - l_log|` and within their
    /// second-order term of them (so that they can prune). False where the strain
    /// rounded out of `|x| <= 1/2` (nothing to check).
    fn check_bounds(t0: f64, length: f64, x: f64) -> bool {
        let mut differences = Vec::new();
        for model in [TensionModel::Log, TensionModel::Linear] {
            let Some((kept, false, xs)) = pruned_state(model, t0, length, x, true) else {
                return false;
            };
            let law = law(model, t0);
            let tension = t0 + x * law.axial_rigidity().unwrap();
            let full = law.state(length, tension).unwrap().unwrap();
            let bits = |s: &CableState| {
                [s.unstretched_length, s.elongation, s.axial_stiffness].map(f64::to_bits)
            };
            assert_eq!(
                bits(&kept),
                bits(&full),
                "{model:?} L = {length:e}, x = {xs:e}"
            );
            let (left, true, _) = pruned_state(model, t0, length, x, false).unwrap() else {
                panic!("{model:?} L = {length:e}, x = {xs:e}: not left out");
            };
            assert!(left.unstretched_length.is_nan() && left.elongation.is_nan());
            assert_eq!(
                left.axial_stiffness.to_bits(),
                full.axial_stiffness.to_bits()
            );
            let bound = elongation_bound(length, xs);
            assert!(
                bound >= full.elongation,
                "{model:?} L = {length:e}, x = {xs:e}: bound {bound:e} < {:e}",
                full.elongation
            );
            let slack = 2.0 * length * xs * xs + 1e-11 * (length * xs).abs() + 1e-300;
            assert!(
                bound - full.elongation <= slack,
                "{model:?} {length:e} {xs:e}"
            );
            differences.push((full.unstretched_length, xs));
        }
        let [(l_log, x_log), (l_lin, x_lin)] = differences[..] else {
            unreachable!("two models");
        };
        assert_eq!(x_log.to_bits(), x_lin.to_bits());
        let d = (l_lin - l_log).abs();
        let bound = model_difference_bound(length, x_log);
        assert!(
            bound >= d,
            "L = {length:e}, x = {x_log:e}: bound {bound:e} < {d:e}"
        );
        let a = x_log.abs();
        assert!(bound - d <= length * (1.5 * a * a + 1e-12) + 1e-300);
        true
    }

    /// Lengths and strains at the ends of the range where the bounds are used.
    #[test]
    fn length_bounds_hold_at_edge_values() {
        let tiny = [0.0, 5e-324, f64::MIN_POSITIVE, 1e-300, 1e-17, 1e-9, 1e-3];
        let strains: Vec<f64> = tiny
            .iter()
            .chain(&[0.1, 0.4999999999999999, 0.5])
            .flat_map(|&x| [x, -x])
            .collect();
        let lengths = [1e-100, 1e-30, 1e-3, 0.3, 1.0, 2.7, 1e3, 1e30, 1e100];
        let mut checked = 0;
        for t0 in [0.0, 50.0, -3.0] {
            for &length in &lengths {
                for &x in &strains {
                    checked += usize::from(check_bounds(t0, length, x));
                }
            }
        }
        // NB: only x = +-1/2 may round out of the range.
        let all = 3 * lengths.len() * strains.len();
        assert!(checked >= all - 3 * 2 * lengths.len(), "{checked} of {all}");
        // Beyond |x| = 1/2, or under the catenary, nothing is left out.
        for (model, x) in [
            (TensionModel::Log, 0.6),
            (TensionModel::Linear, -0.6),
            (TensionModel::Catenary, 1e-3),
        ] {
            let law = law(model, 0.0);
            let t = x * law.axial_rigidity().unwrap();
            let (s, left_out) = law.state_if(1.0, t, |_| false).unwrap().unwrap();
            assert!(!left_out && s.elongation.is_finite(), "{model:?}");
            assert_eq!(Some(s), law.state(1.0, t).unwrap());
        }
        let r = CableLaw::rigid().state_if(1.0, 10.0, |_| panic!("rigid"));
        assert_eq!(r, Ok(None));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(20000))]

        /// Random lengths over the whole range (log-uniform) and strains of every size
        /// and sign up to 0.49.
        #[test]
        fn length_bounds_hold_at_random_values(
            log_length in -100.0..100.0f64,
            log_strain in -20.0..-0.31f64,
            negative: bool,
            t0 in -100.0..1000.0f64,
        ) {
            let x = 10f64.powf(log_strain);
            let x = if negative { -x } else { x };
            proptest::prop_assert!(check_bounds(t0, 10f64.powf(log_length), x));
        }
    }
}
