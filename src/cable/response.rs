//! What the robot must do and suffer at one pose under one tension distribution
//! (docs/model.md 6): each winch's commanded (unstretched) length, each cable's elongation
//! and axial stiffness, and the platform stiffness `K = W diag(k) W^T` (plus, on
//! request, the geometric term).

use super::stiffness::{
    compliance_displacement, platform_stiffness, CableStiffnessInput, GeometricStiffness,
    InvalidCableInput, PulleySwivel, DEFAULT_SINGULAR_TOLERANCE,
};
use super::{CableLaw, CableState};
use crate::kinematics::{CableGeometry, CableRoute, Pose};
use nalgebra::{Matrix6, Vector3, Vector6};

/// The cable response at one pose and tension distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct CableResponse {
    /// Per cable: unstretched length, elongation, axial stiffness.
    pub states: Vec<CableState>,
    /// Platform stiffness (translation in m, rotation in rad).
    pub stiffness: Matrix6<f64>,
}

/// What the platform stiffness needs of a pose besides the cable directions and
/// lengths, the same for every load case there: each cable's moment arm `R e` and the
/// pulley frame of a pulley of positive radius (or why it has none).
#[derive(Debug, Clone)]
pub struct PoseFrames {
    arms: smallvec::SmallVec<[Vector3<f64>; 12]>,
    swivels: smallvec::SmallVec<[Result<Option<PulleySwivel>, InvalidCableInput>; 12]>,
}

impl PoseFrames {
    /// The frames of every cable of `routes` at `pose`.
    pub fn new(routes: &[CableRoute], pose: &Pose) -> Self {
        let mut arms = smallvec::SmallVec::with_capacity(routes.len());
        let mut swivels = smallvec::SmallVec::with_capacity(routes.len());
        for route in routes {
            let arm = pose.rotation * route.anchor;
            swivels.push(if route.pulley.radius > 0.0 {
                let anchor = pose.position + arm;
                PulleySwivel::new(&route.pulley.point, route.pulley.axis.as_ref(), &anchor)
                    .map(Some)
            } else {
                Ok(None)
            });
            arms.push(arm);
        }
        PoseFrames { arms, swivels }
    }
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
        // NB: before any allocation: the rigid law is the grid's hot path.
        if !law.model().is_elastic() {
            return Ok(None);
        }
        let frames = PoseFrames::new(routes, pose);
        Self::at_frames(law, routes, &frames, geometry, tensions, geometric, None)
    }

    /// [`CableResponse::at`] with the pose's pulley frames made once for every load
    /// case, and optionally the stiffness of an earlier response at the same pose:
    /// `reuse = (k, K)` with `k` the axial stiffnesses `K` was built from. Without the
    /// geometric term, `K` depends on the tensions only through `k`, so where every `k_i`
    /// is the same to the bit (the log law's `E A_c / L`), `K` and its input checks are
    /// the same too and are not redone. The result is the same to the bit as
    /// [`CableResponse::at`]'s, errors included.
    pub fn at_frames(
        law: &CableLaw,
        routes: &[CableRoute],
        frames: &PoseFrames,
        geometry: &[CableGeometry],
        tensions: &[f64],
        geometric: GeometricStiffness,
        reuse: Option<(&[f64], &Matrix6<f64>)>,
    ) -> Result<Option<CableResponse>, String> {
        Self::at_frames_if(
            law, routes, frames, geometry, tensions, geometric, reuse, None,
        )
    }

    /// [`CableResponse::at_frames`] with, where `wanted` is given, a cable's
    /// unstretched length and elongation left out (NaN) where
    /// `wanted(cable, L, x)` at its geometric length `L` and strain `x` says they are
    /// not needed ([`CableLaw::state_if`]). Everything else, errors included, is the
    /// same to the bit.
    #[allow(clippy::too_many_arguments)]
    pub fn at_frames_if(
        law: &CableLaw,
        routes: &[CableRoute],
        frames: &PoseFrames,
        geometry: &[CableGeometry],
        tensions: &[f64],
        geometric: GeometricStiffness,
        reuse: Option<(&[f64], &Matrix6<f64>)>,
        mut wanted: Option<&mut dyn FnMut(usize, f64, f64) -> bool>,
    ) -> Result<Option<CableResponse>, String> {
        if !law.model().is_elastic() {
            return Ok(None);
        }
        let mut states = Vec::with_capacity(routes.len());
        for (i, (route, g)) in routes.iter().zip(geometry).enumerate() {
            let state = match &mut wanted {
                None => law.state(g.length, tensions[i]),
                Some(f) => law
                    .state_if(g.length, tensions[i], |x| f(i, g.length, x))
                    .map(|s| s.map(|s| s.0)),
            };
            let state = match state {
                Ok(Some(s)) => s,
                Ok(None) => return Ok(None),
                Err(e) => return Err(format!("cable {}: {e}", route.name)),
            };
            // NB: checked in the same order as one cable after the other would.
            if let Err(e) = &frames.swivels[i] {
                return Err(format!("cable {}: {e}", route.name));
            }
            states.push(state);
        }
        if let Some((k, stiffness)) = reuse {
            let same = geometric == GeometricStiffness::Exclude
                && k.len() == states.len()
                && tensions.iter().all(|t| t.is_finite())
                && k.iter()
                    .zip(&states)
                    .all(|(a, s)| a.to_bits() == s.axial_stiffness.to_bits());
            if same {
                return Ok(Some(CableResponse {
                    states,
                    stiffness: *stiffness,
                }));
            }
        }
        let stiffness =
            Self::stiffness_at_frames(routes, frames, geometry, tensions, geometric, |i| {
                states[i].axial_stiffness
            })?;
        Ok(Some(CableResponse { states, stiffness }))
    }

    /// The platform stiffness [`CableResponse::at_frames`] builds, from the cables'
    /// axial stiffnesses `axial(i)` alone (for cables whose states are not needed):
    /// the same `K`, to the bit, and the same errors where every state exists.
    pub fn stiffness_at_frames(
        routes: &[CableRoute],
        frames: &PoseFrames,
        geometry: &[CableGeometry],
        tensions: &[f64],
        geometric: GeometricStiffness,
        axial: impl Fn(usize) -> f64,
    ) -> Result<Matrix6<f64>, String> {
        // NB: on the stack: this runs for every point.
        let mut inputs: smallvec::SmallVec<[CableStiffnessInput; 12]> =
            smallvec::SmallVec::with_capacity(routes.len());
        for (i, (route, g)) in routes.iter().zip(geometry).enumerate() {
            let pulley = match &frames.swivels[i] {
                Ok(p) => *p,
                Err(e) => return Err(format!("cable {}: {e}", route.name)),
            };
            inputs.push(CableStiffnessInput {
                direction: g.unit,
                moment_arm: frames.arms[i],
                free_length: g.free_length,
                tension: tensions[i],
                axial_stiffness: axial(i),
                pulley,
            });
        }
        platform_stiffness(&inputs, geometric).map_err(|e| e.to_string())
    }

    /// Norm of the translational part of `K^-1 w` (m): how far the platform would move
    /// under `w` at constant commanded lengths, to first order; `None` if `K` is singular.
    pub fn compliance_displacement(&self, wrench: &Vector6<f64>) -> Option<f64> {
        compliance_displacement(&self.stiffness, wrench, DEFAULT_SINGULAR_TOLERANCE)
            .map(|d| d.fixed_rows::<3>(0).norm())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::kinematics::cable_geometry;
    use nalgebra::{Rotation3, Vector3};

    /// The cable wrench `sum t_i [u_i; (R e_i) x u_i]` at `pose` with the commanded
    /// lengths `l` held, through this crate's kinematics and tension law.
    fn wrench_at(config: &Config, pose: &Pose, l: &[f64]) -> Vector6<f64> {
        let mut w = Vector6::zeros();
        for (i, r) in config.routes.iter().enumerate() {
            let arm = pose.rotation * r.anchor;
            let g = cable_geometry(&r.pulley, &(pose.position + arm)).unwrap();
            let t = config.cable_law.tension(g.length, l[i]).unwrap().unwrap();
            let m = arm.cross(&g.unit);
            w += t * Vector6::new(g.unit.x, g.unit.y, g.unit.z, m.x, m.y, m.z);
        }
        w
    }

    /// K with the geometric term is -d(wrench)/d(pose) at constant commanded lengths,
    /// for the paper robot with and without pulleys, both elastic models (docs/model.md 6).
    #[test]
    fn stiffness_matches_finite_difference_of_wrench() {
        for (radius, model) in [(0.03, "log"), (0.0, "log"), (0.03, "linear")] {
            let sets = [
                format!("pulley.radius={radius}"),
                format!("cable.model={model}"),
            ];
            let config = Config::load("configs/paper.toml".as_ref(), &sets).unwrap();
            for (k, position) in [[0.1, -0.05, 0.35], [-0.2, 0.15, 0.55], [0.25, 0.2, 0.15]]
                .into_iter()
                .enumerate()
            {
                let rotation = Rotation3::from_euler_angles(0.05 * k as f64, -0.03, 0.1);
                let pose = Pose {
                    position: Vector3::from(position),
                    rotation,
                };
                let geometry: Vec<_> = config
                    .routes
                    .iter()
                    .map(|r| {
                        cable_geometry(&r.pulley, &(pose.position + rotation * r.anchor)).unwrap()
                    })
                    .collect();
                // Arbitrary positive tensions: K is the derivative wherever it is taken.
                let tensions: Vec<f64> = (0..8).map(|i| 50.0 + 37.0 * i as f64).collect();
                let resp = CableResponse::at(
                    &config.cable_law,
                    &config.routes,
                    &pose,
                    &geometry,
                    &tensions,
                    GeometricStiffness::Include,
                )
                .unwrap()
                .unwrap();
                let l: Vec<f64> = resp.states.iter().map(|s| s.unstretched_length).collect();
                let h = 1e-7;
                let mut fd = Matrix6::zeros();
                for j in 0..6 {
                    let shifted = |sign: f64| {
                        let mut p = pose;
                        if j < 3 {
                            p.position[j] += sign * h;
                        } else {
                            let mut axis = Vector3::zeros();
                            axis[j - 3] = sign * h;
                            // NB: a left (world-frame) rotation, as K's convention.
                            p.rotation = Rotation3::new(axis) * rotation;
                        }
                        wrench_at(&config, &p, &l)
                    };
                    let col = -(shifted(1.0) - shifted(-1.0)) / (2.0 * h);
                    fd.set_column(j, &col);
                }
                let err = (fd - resp.stiffness).amax() / resp.stiffness.amax();
                assert!(
                    err < 1e-5,
                    "r={radius} {model} pose {k}: relative error {err:e}"
                );
                // Without the geometric term the difference is that term: small but not zero.
                let elastic = CableResponse::at(
                    &config.cable_law,
                    &config.routes,
                    &pose,
                    &geometry,
                    &tensions,
                    GeometricStiffness::Exclude,
                )
                .unwrap()
                .unwrap();
                let sym = (elastic.stiffness - elastic.stiffness.transpose()).amax();
                assert!(
                    sym < 1e-9 * elastic.stiffness.amax(),
                    "W diag(k) W^T is symmetric"
                );
                assert!(
                    smallest_eigen_value(&elastic.stiffness) > -1e-9 * elastic.stiffness.amax()
                );
                // The geometric term is what makes K match: it is far above the FD error.
                assert!((fd - elastic.stiffness).amax() > 100.0 * (fd - resp.stiffness).amax());
            }
        }
    }

    fn smallest_eigen_value(k: &Matrix6<f64>) -> f64 {
        crate::cable::stiffness::smallest_eigen(k).unwrap().value
    }

    #[test]
    fn rigid_law_gives_no_response() {
        let config =
            Config::load("configs/paper.toml".as_ref(), &["cable.model=rigid".into()]).unwrap();
        let pose = Pose {
            position: Vector3::new(0.0, 0.0, 0.4),
            rotation: Rotation3::identity(),
        };
        let geometry: Vec<_> = config
            .routes
            .iter()
            .map(|r| cable_geometry(&r.pulley, &(pose.position + r.anchor)).unwrap())
            .collect();
        let r = CableResponse::at(
            &config.cable_law,
            &config.routes,
            &pose,
            &geometry,
            &[10.0; 8],
            GeometricStiffness::Exclude,
        );
        assert_eq!(r, Ok(None));
    }
}
