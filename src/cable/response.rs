//! What the robot must do and suffer at one pose under one tension distribution
//! (MODEL.md 6): each winch's commanded (unstretched) length, each cable's elongation
//! and axial stiffness, and the platform stiffness `K = W diag(k) W^T` (plus, on
//! request, the geometric term).

use super::stiffness::{
    compliance_displacement, platform_stiffness, CableStiffnessInput, GeometricStiffness,
    PulleySwivel, DEFAULT_SINGULAR_TOLERANCE,
};
use super::{CableLaw, CableState};
use crate::kinematics::{CableGeometry, CableRoute, Pose};
use nalgebra::{Matrix6, Vector6};

/// The cable response at one pose and tension distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct CableResponse {
    /// Per cable: unstretched length, elongation, axial stiffness.
    pub states: Vec<CableState>,
    /// Platform stiffness (translation in m, rotation in rad).
    pub stiffness: Matrix6<f64>,
}

impl CableResponse {
    /// Computes the response; `None` for a rigid law. An error names the cable.
    pub fn at(
        law: &CableLaw,
        routes: &[CableRoute],
        pose: &Pose,
        geometry: &[CableGeometry],
        tensions: &[f64],
        geometric: GeometricStiffness,
    ) -> Result<Option<CableResponse>, String> {
        let mut states = Vec::with_capacity(routes.len());
        let mut inputs = Vec::with_capacity(routes.len());
        for (i, (route, g)) in routes.iter().zip(geometry).enumerate() {
            let state = match law.state(g.length, tensions[i]) {
                Ok(Some(s)) => s,
                Ok(None) => return Ok(None),
                Err(e) => return Err(format!("cable {}: {e}", route.name)),
            };
            let arm = pose.rotation * route.anchor;
            let pulley = if route.pulley.radius > 0.0 {
                let anchor = pose.position + arm;
                Some(
                    PulleySwivel::new(&route.pulley.point, route.pulley.axis.as_ref(), &anchor)
                        .map_err(|e| format!("cable {}: {e}", route.name))?,
                )
            } else {
                None
            };
            inputs.push(CableStiffnessInput {
                direction: g.unit,
                moment_arm: arm,
                free_length: g.free_length,
                tension: tensions[i],
                axial_stiffness: state.axial_stiffness,
                pulley,
            });
            states.push(state);
        }
        let stiffness = platform_stiffness(&inputs, geometric).map_err(|e| e.to_string())?;
        Ok(Some(CableResponse { states, stiffness }))
    }

    /// Norm of the translational part of `K^-1 w` (m): how far the platform would move
    /// under `w` at constant commanded lengths, to first order; `None` if `K` is singular.
    pub fn compliance_displacement(&self, wrench: &Vector6<f64>) -> Option<f64> {
        compliance_displacement(&self.stiffness, wrench, DEFAULT_SINGULAR_TOLERANCE)
            .map(|d| d.fixed_rows::<3>(0).norm())
    }
}
