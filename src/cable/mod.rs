//! Cable material and tension model (MODEL.md section 6).

/// How tension relates to stretch (MODEL.md 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TensionModel {
    /// Inextensible cable: no elongation is computed.
    Rigid,
    /// Hooke's law on the engineering strain.
    Linear,
    /// The paper's Eq. 18, on the logarithmic strain.
    Log,
}

impl TensionModel {
    /// The name used in configs.
    pub fn name(self) -> &'static str {
        match self {
            TensionModel::Rigid => "rigid",
            TensionModel::Linear => "linear",
            TensionModel::Log => "log",
        }
    }
}

/// The cable as configured in `[cable]`, limits aside.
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
}
