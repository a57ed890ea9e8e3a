//! Platform stiffness of a cable robot (docs/model.md sections 2, 3 and 6).
//!
//! The stiffness is `K = -d(wrench)/d(pose)` at constant unstretched lengths, where the
//! cable wrench on the platform is `w = sum_i t_i [u_i; a_i x u_i]` (force; moment about
//! the platform centre `G`) and the pose is `(translation of G, small rotation vector)`
//! in the world frame, the rotation acting on the left: `R -> exp([dtheta]x) R`.
//! With `dL_i = -u_i . dA_i` (docs/model.md section 2) and `dt_i = k_i dL_i`, `K` splits into
//!
//! - the elastic term `K_e = W diag(k) W^T` (symmetric, positive semidefinite), and
//! - the geometric term from the change of `u_i` and of the moment arm `a_i = R e_i`
//!   at constant tension. With `J_i = du_i/dA_i` (symmetric), `[a]x` the cross-product
//!   matrix and `dA = dx - [a]x dtheta`, each cable adds
//!
//! ```text
//!   K_g,i = t_i [ -J            J [a]x                  ]
//!               [ -[a]x J       [a]x J [a]x - [u]x [a]x ]
//! ```
//!
//! `K_g` is returned exactly, not symmetrised: its only asymmetric part is in the
//! rotational block, `K_rr - K_rr^T = [m]x` with `m = sum_i t_i a_i x u_i` the cables'
//! moment about `G`, so `K` is symmetric exactly where that moment vanishes.
//!
//! `J_i`: point model (pulley radius 0) `J = -(I - u u^T) / L`. Pulley model (radius
//! `r > 0`, swivel axis `k`, swivel direction `s`, plane normal `b = k x s`, anchor at
//! distance `d_xy` from the swivel axis, free length `L_c`):
//!
//! ```text
//!   J = -(I - u u^T - b b^T) / L_c  +  (u . s) / d_xy  b b^T
//! ```
//!
//! In the pulley plane the tangent line turns about the tangent point at the rate
//! `delta / L_c` of the anchor's motion normal to the cable (motion along the cable
//! only changes `L_c`). Motion `delta` along `b` swivels the whole plane, rigidly to
//! first order, about the axis through `O` by `delta / d_xy`, turning `u` by
//! `(delta / d_xy) k x u = (delta / d_xy) (u . s) b`. With `r = 0`, `u . s = -d_xy / L`
//! and both reduce to the point model.

use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Vector3, Vector6};
use thiserror::Error;

/// Tolerance on unit vectors (direction, axis, swivel direction) and on their
/// orthogonality.
pub const UNIT_TOLERANCE: f64 = 1e-9;

/// Tolerance on `|u . b|`: the cable direction must lie in the pulley plane.
pub const IN_PLANE_TOLERANCE: f64 = 1e-8;

/// Default relative tolerance of [`compliance_displacement`]: `K` counts as singular
/// when its smallest singular value is at most this times its largest.
pub const DEFAULT_SINGULAR_TOLERANCE: f64 = 1e-12;

/// What the pulley's geometric term needs besides the cable direction and free length:
/// the pulley plane, from docs/model.md section 2's kinematics. The radius itself is not
/// needed: it enters through `u` and `L_c`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulleySwivel {
    /// Unit swivel axis `k` (world frame).
    pub axis: Vector3<f64>,
    /// Unit swivel direction `s = p / d_xy`, perpendicular to the axis, from the axis
    /// towards the anchor.
    pub swivel_direction: Vector3<f64>,
    /// Distance `d_xy` (m) of the anchor from the swivel axis; must be positive.
    pub axis_distance: f64,
}

impl PulleySwivel {
    /// The swivel of a pulley with point `O` and unit axis `k` for an anchor at `A`
    /// (all world frame): `s` and `d_xy` as in docs/model.md section 2. Fails on the axis.
    pub fn new(
        pulley_point: &Vector3<f64>,
        axis: &Vector3<f64>,
        anchor: &Vector3<f64>,
    ) -> Result<Self, InvalidCableInput> {
        if !is_unit(axis) {
            return Err(InvalidCableInput::AxisNotUnit);
        }
        let d = anchor - pulley_point;
        let p = d - axis * d.dot(axis);
        let axis_distance = p.norm();
        // NB: same test as the kinematics' "d_xy ~ 0" within rounding of the coordinates.
        if !(axis_distance.is_finite() && axis_distance > 1e-12 * d.norm().max(1.0)) {
            return Err(InvalidCableInput::OnSwivelAxis);
        }
        Ok(Self {
            axis: *axis,
            swivel_direction: p / axis_distance,
            axis_distance,
        })
    }
}

/// One cable's contribution to the platform stiffness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableStiffnessInput {
    /// Unit cable direction `u`, from the platform anchor towards the frame (towards
    /// the tangent point with a pulley).
    pub direction: Vector3<f64>,
    /// Moment arm `a = R e` (m, world frame): anchor relative to the platform centre.
    pub moment_arm: Vector3<f64>,
    /// Free length `L_c` (m): tangent point (or pulley point) to anchor.
    pub free_length: f64,
    /// Cable tension `t` (N).
    pub tension: f64,
    /// Axial stiffness `k = dt/dL` (N/m) at constant unstretched length; 0 gives the
    /// constant-tension (geometric-only) contribution.
    pub axial_stiffness: f64,
    /// The pulley plane for a pulley of positive radius; `None` for the point model.
    /// (`None` with the `u` and `L_c` of a pulley of radius `r` gives the point-model
    /// approximation, off in the out-of-plane term by about the tangent point's
    /// distance from the swivel axis, at most `2 r`, over `d_xy`.)
    pub pulley: Option<PulleySwivel>,
}

/// Why a cable's stiffness input was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InvalidCableInput {
    /// The pulley axis given to [`PulleySwivel::new`] is not a unit vector.
    #[error("pulley axis is not a unit vector")]
    AxisNotUnit,
    /// The anchor lies on the swivel axis: the swivel angle is undefined.
    #[error("anchor on the swivel axis: swivel angle undefined")]
    OnSwivelAxis,
    /// The cable direction is not a unit vector.
    #[error("direction {0:?} is not a unit vector")]
    DirectionNotUnit(Vector3<f64>),
    /// The moment arm has a NaN or infinite component.
    #[error("moment arm is not finite")]
    MomentArmNotFinite,
    /// The free length is not finite and positive.
    #[error("free length {0} must be finite and positive")]
    FreeLength(f64),
    /// The tension is NaN or infinite.
    #[error("tension {0} is not finite")]
    TensionNotFinite(f64),
    /// The axial stiffness is negative, NaN or infinite.
    #[error("axial stiffness {0} must be finite and non-negative")]
    AxialStiffness(f64),
    /// The pulley's axis or swivel direction is not a unit vector.
    #[error("pulley axis and swivel direction must be unit vectors")]
    PulleyFrameNotUnit,
    /// The swivel direction is not perpendicular to the axis.
    #[error("swivel direction is not perpendicular to the axis")]
    SwivelNotPerpendicular,
    /// The anchor's distance from the swivel axis is not positive.
    #[error("distance {0} of the anchor from the swivel axis must be positive (the swivel angle is undefined on the axis)")]
    AxisDistance(f64),
    /// The cable direction leaves the pulley plane.
    #[error("cable direction is not in the pulley plane")]
    DirectionOutOfPlane,
}

/// Errors of the platform stiffness.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StiffnessError {
    /// A cable's input is invalid.
    #[error("cable {index} (0-based): {source}")]
    InvalidCable {
        /// 0-based index of the cable in the input slice.
        index: usize,
        /// What is wrong with it.
        source: InvalidCableInput,
    },
}

/// Whether [`platform_stiffness`] adds the geometric-stiffness term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GeometricStiffness {
    /// Elastic term `W diag(k) W^T` only.
    Exclude,
    /// Elastic plus geometric term: the exact derivative `-dw/dpose`.
    Include,
}

fn is_unit(v: &Vector3<f64>) -> bool {
    // NB: |n^2 - 1| <= 1.9 tol puts |n - 1| within 0.95 tol plus a rounding or two, so
    // inside the test: the square root only where the squared norm does not decide.
    let n2 = v.norm_squared();
    if (n2 - 1.0).abs() <= 1.9 * UNIT_TOLERANCE {
        return true;
    }
    v.iter().all(|x| x.is_finite()) && (v.norm() - 1.0).abs() <= UNIT_TOLERANCE
}

impl CableStiffnessInput {
    /// Checks finiteness, unit vectors, positive lengths, a non-negative axial
    /// stiffness and, with a pulley, an orthonormal `(k, s)` and `u` in their plane.
    pub fn validate(&self) -> Result<(), InvalidCableInput> {
        use InvalidCableInput as Fail;
        if !is_unit(&self.direction) {
            return Err(Fail::DirectionNotUnit(self.direction));
        }
        if !self.moment_arm.iter().all(|x| x.is_finite()) {
            return Err(Fail::MomentArmNotFinite);
        }
        if !(self.free_length.is_finite() && self.free_length > 0.0) {
            return Err(Fail::FreeLength(self.free_length));
        }
        if !self.tension.is_finite() {
            return Err(Fail::TensionNotFinite(self.tension));
        }
        if !(self.axial_stiffness.is_finite() && self.axial_stiffness >= 0.0) {
            return Err(Fail::AxialStiffness(self.axial_stiffness));
        }
        if let Some(p) = &self.pulley {
            if !is_unit(&p.axis) || !is_unit(&p.swivel_direction) {
                return Err(Fail::PulleyFrameNotUnit);
            }
            if p.axis.dot(&p.swivel_direction).abs() > UNIT_TOLERANCE {
                return Err(Fail::SwivelNotPerpendicular);
            }
            if !(p.axis_distance.is_finite() && p.axis_distance > 0.0) {
                return Err(Fail::AxisDistance(p.axis_distance));
            }
            let normal = p.axis.cross(&p.swivel_direction);
            if self.direction.dot(&normal).abs() > IN_PLANE_TOLERANCE {
                return Err(Fail::DirectionOutOfPlane);
            }
        }
        Ok(())
    }

    /// The cable's column of the structure matrix, `[u; a x u]` (docs/model.md section 3).
    pub fn wrench_direction(&self) -> Vector6<f64> {
        let m = self.moment_arm.cross(&self.direction);
        Vector6::new(
            self.direction.x,
            self.direction.y,
            self.direction.z,
            m.x,
            m.y,
            m.z,
        )
    }

    /// `J = du/dA`, the derivative of the cable direction with respect to the anchor
    /// position (point or pulley model, see the module docs). Symmetric.
    pub fn direction_derivative(&self) -> Result<Matrix3<f64>, InvalidCableInput> {
        self.validate()?;
        let u = self.direction;
        let across = Matrix3::identity() - u * u.transpose();
        Ok(match &self.pulley {
            None => -across / self.free_length,
            Some(p) => {
                let b = p.axis.cross(&p.swivel_direction);
                let bb = b * b.transpose();
                // NB: I - uu^T - bb^T is the projector on the in-plane normal to u.
                -(across - bb) / self.free_length
                    + bb * (u.dot(&p.swivel_direction) / p.axis_distance)
            }
        })
    }

    /// This cable's geometric-stiffness term (see the module docs).
    pub fn geometric_stiffness(&self) -> Result<Matrix6<f64>, InvalidCableInput> {
        let j = self.direction_derivative()?;
        let ax = self.moment_arm.cross_matrix();
        let ux = self.direction.cross_matrix();
        let t = self.tension;
        let mut k = Matrix6::zeros();
        k.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-j * t));
        k.fixed_view_mut::<3, 3>(0, 3).copy_from(&(j * ax * t));
        k.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-ax * j * t));
        k.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&((ax * j * ax - ux * ax) * t));
        Ok(k)
    }
}

fn each_cable<F>(cables: &[CableStiffnessInput], mut f: F) -> Result<Matrix6<f64>, StiffnessError>
where
    F: FnMut(&CableStiffnessInput) -> Result<Matrix6<f64>, InvalidCableInput>,
{
    let mut k = Matrix6::zeros();
    for (index, cable) in cables.iter().enumerate() {
        k += f(cable).map_err(|source| StiffnessError::InvalidCable { index, source })?;
    }
    Ok(k)
}

/// Elastic stiffness `K_e = W diag(k) W^T` (symmetric, positive semidefinite).
// NB: summed in place, each cable's `(w_i w_j) k` in the order of `w w^T k`, over the
// lower triangle: `w_i w_j` is `w_j w_i` to the bit, so the mirror is exact.
#[allow(clippy::needless_range_loop)]
pub fn elastic_stiffness(cables: &[CableStiffnessInput]) -> Result<Matrix6<f64>, StiffnessError> {
    let mut k = [[0.0f64; 6]; 6];
    for (index, c) in cables.iter().enumerate() {
        c.validate()
            .map_err(|source| StiffnessError::InvalidCable { index, source })?;
        let w = c.wrench_direction();
        let a = c.axial_stiffness;
        for j in 0..6 {
            for i in j..6 {
                k[j][i] += w[i] * w[j] * a;
            }
        }
    }
    for j in 0..6 {
        for i in 0..j {
            k[j][i] = k[i][j];
        }
    }
    // NB: [[f64; 6]; 6] is column-major for Matrix6::from, as in `cholesky`.
    Ok(Matrix6::from(k))
}

/// Geometric stiffness `K_g` (exact, not symmetrised; see the module docs).
pub fn geometric_stiffness(cables: &[CableStiffnessInput]) -> Result<Matrix6<f64>, StiffnessError> {
    each_cable(cables, |c| c.geometric_stiffness())
}

/// Platform stiffness `K` (6x6; rows and columns: translation in m, then rotation in
/// rad; entries in N/m, N/rad and N m/rad), with or without the geometric term.
pub fn platform_stiffness(
    cables: &[CableStiffnessInput],
    geometric: GeometricStiffness,
) -> Result<Matrix6<f64>, StiffnessError> {
    let k = elastic_stiffness(cables)?;
    Ok(match geometric {
        GeometricStiffness::Exclude => k,
        GeometricStiffness::Include => k + geometric_stiffness(cables)?,
    })
}

/// The smallest eigenvalue of the symmetric part of a stiffness matrix and its unit
/// eigenvector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmallestEigen {
    /// Smallest eigenvalue of `(K + K^T) / 2`. Mixed units: compare only within a
    /// robot, the translational and rotational blocks differ by the square of a length.
    pub value: f64,
    /// Unit eigenvector (translation, rotation), signed so that its largest-magnitude
    /// component is positive.
    pub vector: Vector6<f64>,
}

/// Smallest eigenvalue and eigenvector of the symmetric part of `k`; `None` when `k`
/// has a non-finite entry.
pub fn smallest_eigen(k: &Matrix6<f64>) -> Option<SmallestEigen> {
    StiffnessEigen::new(k).map(|e| e.smallest())
}

/// The eigen-decomposition of the symmetric part of a stiffness matrix, made once for
/// its smallest eigenvalue and, when the matrix is symmetric (as `K` without the
/// geometric term is, exactly), for its compliance: a symmetric matrix's singular
/// values are its eigenvalues' magnitudes, so no SVD is needed.
#[derive(Debug, Clone)]
pub struct StiffnessEigen {
    eig: SymmetricEigen<f64, nalgebra::U6>,
    symmetric: bool,
}

impl StiffnessEigen {
    /// Decomposes `(k + k^T) / 2`; `None` when `k` has a non-finite entry.
    pub fn new(k: &Matrix6<f64>) -> Option<Self> {
        if !k.iter().all(|x| x.is_finite()) {
            return None;
        }
        let symmetric = *k == k.transpose();
        // NB: for a symmetric k, (k + k^T) / 2 is k to the last bit.
        Some(StiffnessEigen {
            eig: SymmetricEigen::new((k + k.transpose()) * 0.5),
            symmetric,
        })
    }

    /// The smallest eigenvalue and its eigenvector.
    pub fn smallest(&self) -> SmallestEigen {
        let (i, value) = (0..6)
            .map(|i| (i, self.eig.eigenvalues[i]))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("six eigenvalues");
        let mut vector: Vector6<f64> = self.eig.eigenvectors.column(i).into_owned();
        // NB: eigenvectors are defined up to sign; fix it for reproducible output.
        if vector[vector.iamax()] < 0.0 {
            vector = -vector;
        }
        SmallestEigen { value, vector }
    }

    /// [`compliance_displacement`] of `k`, the matrix this decomposes: from the
    /// eigen-decomposition when `k` is symmetric, by an SVD of `k` otherwise.
    pub fn compliance(
        &self,
        k: &Matrix6<f64>,
        wrench: &Vector6<f64>,
        relative_tolerance: f64,
    ) -> Option<Vector6<f64>> {
        if !self.symmetric {
            return compliance_by_svd(k, wrench, relative_tolerance);
        }
        if !wrench.iter().all(|x| x.is_finite()) {
            return None;
        }
        let lambda = &self.eig.eigenvalues;
        let s_max = lambda.iter().fold(0.0f64, |m, l| m.max(l.abs()));
        let s_min = lambda.iter().fold(f64::INFINITY, |m, l| m.min(l.abs()));
        if s_max <= 0.0 || s_min <= relative_tolerance * s_max {
            return None;
        }
        let v = &self.eig.eigenvectors;
        Some((0..6).fold(Vector6::zeros(), |x, i| {
            let vi = v.column(i);
            x + vi * (vi.dot(wrench) / lambda[i])
        }))
    }
}

/// Whether every eigenvalue of the symmetric part of `k` is certainly above `s`, without
/// an eigen-decomposition: a Cholesky factorisation of `(k + k^T) / 2 - s' I` succeeds,
/// with `s'` above `s` by 1e-9 of `k`'s Frobenius norm, a margin far above the rounding
/// of the factorisation and of [`StiffnessEigen`]'s eigenvalues (a few 1e-15 of the
/// norm), so that the smallest eigenvalue [`StiffnessEigen`] computes is then above `s`
/// too. `false` proves nothing (a non-finite `k` or `s` gives `false`).
pub fn eigenvalues_above(k: &Matrix6<f64>, s: f64) -> bool {
    if *k == k.transpose() {
        return symmetric_eigenvalues_above(k, k.norm(), s);
    }
    shifted_part_definite(k, s)
}

/// The general form of [`eigenvalues_above`]: `(k + k^T) / 2 - s' I`, as written.
fn shifted_part_definite(k: &Matrix6<f64>, s: f64) -> bool {
    if !(s.is_finite() && k.iter().all(|x| x.is_finite())) {
        return false;
    }
    let sym = (k + k.transpose()) * 0.5;
    let shift = s + 1e-9 * sym.norm();
    cholesky(&(sym - Matrix6::identity() * shift)).is_some()
}

/// [`eigenvalues_above`] for a symmetric `k` (`k == k^T`) of Frobenius norm `norm`
/// (`k.norm()`), made once for many proofs: the same verdict. Below `f64::MAX / 2`,
/// `(k + k^T) / 2` is `k` to the bit (`x + x` and its half are exact), and above it the
/// general form overflows and fails; off the diagonal `s' I` subtracts a zero, which
/// changes at most the sign of a zero, and no pivot (a diagonal entry less squares).
// NB: the indices are the factorisation's; iterators would hide them.
#[allow(clippy::needless_range_loop)]
pub fn symmetric_eigenvalues_above(k: &Matrix6<f64>, norm: f64, s: f64) -> bool {
    if !(s.is_finite() && k.iter().all(|x| x.abs() <= f64::MAX / 2.0)) {
        return false;
    }
    let shift = s + 1e-9 * norm;
    let mut a: [[f64; 6]; 6] = (*k).into();
    for j in 0..6 {
        a[j][j] -= shift;
    }
    cholesky_lower(&a).is_some()
}

/// The lower Cholesky factor of a symmetric 6 x 6 matrix (its lower triangle is read);
/// `None` where a pivot is not positive (or NaN).
fn cholesky(a: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    cholesky_lower(&(*a).into()).map(Matrix6::from)
}

/// [`cholesky`] on plain arrays (column-major, as the matrix: `a[column][row]`), so
/// that the loops have no bounds checks.
// NB: the indices are the factorisation's; iterators would hide them.
#[allow(clippy::needless_range_loop)]
fn cholesky_lower(a: &[[f64; 6]; 6]) -> Option<[[f64; 6]; 6]> {
    let mut l = [[0.0f64; 6]; 6];
    for j in 0..6 {
        let mut d = a[j][j];
        for p in 0..j {
            d -= l[p][j] * l[p][j];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        for i in j + 1..6 {
            let mut v = a[j][i];
            for p in 0..j {
                v -= l[p][i] * l[p][j];
            }
            l[j][i] = v / ljj;
        }
    }
    Some(l)
}

/// Largest condition number of `K` under which [`CompliancePrecheck`] answers.
const PRECHECK_CONDITION: f64 = 1e6;

/// A cheap, certified upper test of [`compliance_displacement`]'s translational norm for
/// a symmetric, well-conditioned `K`: a Cholesky solve instead of the
/// eigen-decomposition. Both solutions are backward stable (the triangular solves too,
/// with the diagonal's reciprocals for its quotients), so where the condition
/// number is proved at most 1e6 (every eigenvalue above 1e-6 of the Frobenius norm,
/// [`eigenvalues_above`]) they differ by under 1e-8 of `|K^-1 w|`: a margin of 1e-6 of
/// it covers that.
#[derive(Debug, Clone)]
pub struct CompliancePrecheck {
    /// The lower Cholesky factor of `K`, column-major (`l[column][row]`).
    l: [[f64; 6]; 6],
    /// The reciprocals of its diagonal: a product for each quotient of the solves,
    /// within the test's margin.
    inv_diag: [f64; 6],
}

impl CompliancePrecheck {
    /// `None` unless `k` is finite, symmetric and proved well-conditioned.
    pub fn new(k: &Matrix6<f64>) -> Option<Self> {
        Self::with_floor_proved(k, false)
    }

    /// The eigenvalue floor the precheck needs proved: every eigenvalue of `k` above
    /// it bounds the condition number by 1e6.
    pub fn floor(k: &Matrix6<f64>) -> f64 {
        Self::floor_of_norm(k.norm())
    }

    /// [`CompliancePrecheck::floor`] of a matrix of Frobenius norm `norm`.
    pub fn floor_of_norm(norm: f64) -> f64 {
        norm / PRECHECK_CONDITION
    }

    /// [`CompliancePrecheck::new`], where `proved` says that every eigenvalue of `k`
    /// was already proved above [`CompliancePrecheck::floor`] (by [`eigenvalues_above`]
    /// at that floor or above it), so that the proof is not made again.
    pub fn with_floor_proved(k: &Matrix6<f64>, proved: bool) -> Option<Self> {
        if *k != k.transpose() {
            return None;
        }
        Self::of_symmetric(k, k.norm(), proved)
    }

    /// [`CompliancePrecheck::with_floor_proved`] for a symmetric `k` (`k == k^T`) of
    /// Frobenius norm `norm` (`k.norm()`): the same answer.
    pub fn of_symmetric(k: &Matrix6<f64>, norm: f64, proved: bool) -> Option<Self> {
        if !(proved || symmetric_eigenvalues_above(k, norm, Self::floor_of_norm(norm))) {
            return None;
        }
        cholesky_lower(&(*k).into()).map(|l| CompliancePrecheck {
            inv_diag: std::array::from_fn(|i| 1.0 / l[i][i]),
            l,
        })
    }

    /// Whether the norm of the translational part of `K^-1 w`, as
    /// [`compliance_displacement`] computes it, is certainly below `limit`.
    pub fn below(&self, wrench: &Vector6<f64>, limit: f64) -> bool {
        if !wrench.iter().all(|x| x.is_finite()) {
            return false;
        }
        let l = &self.l;
        // L y = w, then L^T x = y.
        let mut y = *wrench;
        for i in 0..6 {
            for p in 0..i {
                y[i] -= l[p][i] * y[p];
            }
            y[i] *= self.inv_diag[i];
        }
        let mut x = y;
        for i in (0..6).rev() {
            for p in i + 1..6 {
                x[i] -= l[i][p] * x[p];
            }
            x[i] *= self.inv_diag[i];
        }
        x.fixed_rows::<3>(0).norm() + 1e-6 * x.norm() < limit
    }
}

/// Small pose change `K^-1 w` (translation, rotation vector) under an extra external
/// wrench `w` (force, moment about the platform centre) added at equilibrium, to first
/// order (`K dx = w`, since the cable wrench changes by `-K dx`). `None` when `k` or
/// `w` is not finite, or `k` is singular: its smallest
/// singular value is at most `relative_tolerance` (see [`DEFAULT_SINGULAR_TOLERANCE`])
/// times its largest, in SI units (`relative_tolerance >= 0`).
pub fn compliance_displacement(
    k: &Matrix6<f64>,
    wrench: &Vector6<f64>,
    relative_tolerance: f64,
) -> Option<Vector6<f64>> {
    if *k == k.transpose() {
        StiffnessEigen::new(k)?.compliance(k, wrench, relative_tolerance)
    } else {
        compliance_by_svd(k, wrench, relative_tolerance)
    }
}

fn compliance_by_svd(
    k: &Matrix6<f64>,
    wrench: &Vector6<f64>,
    relative_tolerance: f64,
) -> Option<Vector6<f64>> {
    if !k.iter().chain(wrench.iter()).all(|x| x.is_finite()) {
        return None;
    }
    let svd = k.svd(true, true);
    let (s_max, s_min) = (svd.singular_values.max(), svd.singular_values.min());
    // NB: entries are finite here, so are the singular values.
    if s_max <= 0.0 || s_min <= relative_tolerance * s_max {
        return None;
    }
    svd.solve(wrench, 0.0).ok()
}

#[cfg(test)]
mod tests {
    use super::super::{CableLaw, TensionModel};
    use super::*;

    /// The squared-norm shortcut of `is_unit` gives the plain test's verdict, at the
    /// tolerance's edge too.
    #[test]
    fn is_unit_is_the_norm_test() {
        let plain = |v: &Vector3<f64>| {
            v.iter().all(|x| x.is_finite()) && (v.norm() - 1.0).abs() <= UNIT_TOLERANCE
        };
        let mut seen = [0usize; 2];
        for dir in [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.3, -0.4, 0.5),
            Vector3::new(-2.0, 7.0, 1e-3),
        ] {
            let u = dir.normalize();
            for k in -3000..=3000 {
                let v = u * (1.0 + f64::from(k) * 1e-12);
                assert_eq!(is_unit(&v), plain(&v), "{v:?}");
                seen[usize::from(plain(&v))] += 1;
            }
        }
        assert!(seen[0] > 0 && seen[1] > 0, "{seen:?}");
        for v in [
            Vector3::new(f64::NAN, 0.0, 1.0),
            Vector3::new(f64::INFINITY, 0.0, 0.0),
            Vector3::zeros(),
        ] {
            assert!(!is_unit(&v) && !plain(&v));
        }
    }
    use nalgebra::Rotation3;
    use std::f64::consts::PI;

    type V3 = Vector3<f64>;

    /// A pulley as in docs/model.md section 2.
    #[derive(Clone, Copy)]
    struct Pulley {
        o: V3,
        r: f64,
        k: V3,
    }

    /// Output of docs/model.md section 2's kinematics for one cable.
    struct Kin {
        length: f64,
        free_length: f64,
        u: V3,
        s: V3,
        d_xy: f64,
    }

    /// docs/model.md section 2, written independently of the module.
    fn kinematics(p: &Pulley, a: V3) -> Kin {
        if p.r == 0.0 {
            let v = p.o - a;
            let l = v.norm();
            return Kin {
                length: l,
                free_length: l,
                u: v / l,
                s: V3::zeros(),
                d_xy: 0.0,
            };
        }
        let (o, r, k) = (p.o, p.r, p.k);
        let d = a - o;
        let d_z = d.dot(&k);
        let pv = d - k * d_z;
        let d_xy = pv.norm();
        let s = pv / d_xy;
        let m = o + s * r;
        let big_d = ((d_xy - r).powi(2) + d_z * d_z).sqrt();
        assert!(big_d > r && d_xy > 1e-9, "invalid test pose");
        let l_c = (big_d * big_d - r * r).sqrt();
        let phi = d_z.atan2(d_xy - r);
        let beta = (r / big_d).acos();
        let theta = PI - phi - beta;
        let c = m + (s * (phi + beta).cos() + k * (phi + beta).sin()) * r;
        Kin {
            length: l_c + r * theta,
            free_length: l_c,
            u: (c - a) / l_c,
            s,
            d_xy,
        }
    }

    /// The 8-cable test robot: pulley points and platform anchors (platform frame).
    fn robot(r: f64) -> (Vec<Pulley>, Vec<V3>) {
        let o = [
            [-0.455, 0.540, 0.884],
            [0.455, 0.540, 0.880],
            [-0.445, -0.540, 0.860],
            [0.455, -0.540, 0.881],
            [-0.540, 0.465, 0.075],
            [0.540, 0.455, 0.071],
            [-0.540, -0.455, 0.073],
            [0.540, -0.455, 0.072],
        ];
        let h = 0.13;
        let pulleys = o
            .iter()
            .map(|p| Pulley {
                o: V3::new(p[0], p[1], p[2]),
                r,
                k: V3::z(),
            })
            .collect();
        let anchors = o
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let z = if i < 4 { -h } else { h };
                V3::new(h * p[0].signum(), h * p[1].signum(), z)
            })
            .collect();
        (pulleys, anchors)
    }

    /// Small deterministic generator (xorshift64*), uniform in [lo, hi).
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let x = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
            lo + (hi - lo) * x
        }
        fn vec3(&mut self, lo: f64, hi: f64) -> V3 {
            V3::new(
                self.uniform(lo, hi),
                self.uniform(lo, hi),
                self.uniform(lo, hi),
            )
        }
    }

    struct Pose {
        g: V3,
        rot: Rotation3<f64>,
    }

    /// Stiffness inputs at a pose, with given tensions and the law's axial stiffness.
    fn inputs(
        pulleys: &[Pulley],
        anchors: &[V3],
        pose: &Pose,
        t: &[f64],
        law: &CableLaw,
    ) -> Vec<CableStiffnessInput> {
        pulleys
            .iter()
            .zip(anchors)
            .zip(t)
            .map(|((p, e), &t)| {
                let a = pose.rot * e;
                let kin = kinematics(p, pose.g + a);
                if p.r > 0.0 {
                    let sw = PulleySwivel::new(&p.o, &p.k, &(pose.g + a)).unwrap();
                    assert!((sw.swivel_direction - kin.s).norm() < 1e-15);
                    assert!((sw.axis_distance - kin.d_xy).abs() < 1e-15);
                }
                CableStiffnessInput {
                    direction: kin.u,
                    moment_arm: a,
                    free_length: kin.free_length,
                    tension: t,
                    axial_stiffness: law.axial_stiffness(kin.length, t).unwrap().unwrap(),
                    pulley: (p.r > 0.0).then_some(PulleySwivel {
                        axis: p.k,
                        swivel_direction: kin.s,
                        axis_distance: kin.d_xy,
                    }),
                }
            })
            .collect()
    }

    /// Cable wrench at a pose: tensions from the law at fixed unstretched lengths, or
    /// fixed tensions.
    fn wrench(
        pulleys: &[Pulley],
        anchors: &[V3],
        pose: &Pose,
        law: &CableLaw,
        unstretched: &[f64],
        fixed_tension: Option<&[f64]>,
    ) -> Vector6<f64> {
        let mut w = Vector6::zeros();
        for (i, (p, e)) in pulleys.iter().zip(anchors).enumerate() {
            let a = pose.rot * e;
            let kin = kinematics(p, pose.g + a);
            let t = match fixed_tension {
                Some(t) => t[i],
                None => law.tension(kin.length, unstretched[i]).unwrap().unwrap(),
            };
            let m = a.cross(&kin.u);
            w += Vector6::new(kin.u.x, kin.u.y, kin.u.z, m.x, m.y, m.z) * t;
        }
        w
    }

    /// `-dw/dpose` by central differences (translation of G, left rotation vector).
    fn fd_stiffness(mut w: impl FnMut(&Pose) -> Vector6<f64>, pose: &Pose, h: f64) -> Matrix6<f64> {
        let mut k = Matrix6::zeros();
        for j in 0..6 {
            let shifted = |sign: f64| {
                let mut d = V3::zeros();
                d[j % 3] = sign * h;
                if j < 3 {
                    Pose {
                        g: pose.g + d,
                        rot: pose.rot,
                    }
                } else {
                    Pose {
                        g: pose.g,
                        rot: Rotation3::new(d) * pose.rot,
                    }
                }
            };
            let col = -(w(&shifted(1.0)) - w(&shifted(-1.0))) / (2.0 * h);
            k.set_column(j, &col);
        }
        k
    }

    fn rel_err(a: &Matrix6<f64>, b: &Matrix6<f64>) -> f64 {
        (a - b).amax() / b.amax()
    }

    fn random_pose(rng: &mut Rng) -> Pose {
        Pose {
            g: V3::new(
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
                rng.uniform(0.3, 0.6),
            ),
            rot: Rotation3::new(rng.vec3(-0.2, 0.2)),
        }
    }

    fn paper_law(model: TensionModel) -> CableLaw {
        CableLaw::new(model, 75e9, 6e-3, 0.0).unwrap()
    }

    #[test]
    fn test_kinematics_length_gradient_is_minus_u() {
        // docs/model.md section 2: dL/dA = -u, also with a pulley.
        let mut rng = Rng(7);
        for r in [0.0, 0.03] {
            let (pulleys, anchors) = robot(r);
            for _ in 0..5 {
                let pose = random_pose(&mut rng);
                for (p, e) in pulleys.iter().zip(&anchors) {
                    let a = pose.g + pose.rot * e;
                    let kin = kinematics(p, a);
                    let h = 1e-6;
                    let grad = V3::from_fn(|i, _| {
                        let mut d = V3::zeros();
                        d[i] = h;
                        (kinematics(p, a + d).length - kinematics(p, a - d).length) / (2.0 * h)
                    });
                    assert!(
                        (grad + kin.u).norm() < 1e-8,
                        "r {r}: {grad:?} vs {:?}",
                        -kin.u
                    );
                }
            }
        }
    }

    #[test]
    fn direction_derivative_matches_finite_differences() {
        let mut rng = Rng(11);
        let mut cases: Vec<(Pulley, V3)> = Vec::new();
        for r in [0.0, 0.03] {
            let (pulleys, anchors) = robot(r);
            for _ in 0..5 {
                let pose = random_pose(&mut rng);
                for (p, e) in pulleys.iter().zip(&anchors) {
                    cases.push((*p, pose.g + pose.rot * e));
                }
            }
        }
        // Anchors close to the swivel axis (d_xy < r and d_xy < 2r), above and below.
        let p = Pulley {
            o: V3::new(0.1, -0.2, 0.8),
            r: 0.03,
            k: V3::new(0.0, 0.6, 0.8),
        };
        let (s0, b0) = (V3::x(), p.k.cross(&V3::x()));
        for (dxy, dz) in [(0.02, -0.5), (0.05, -0.4), (0.02, 0.3), (0.2, 0.01)] {
            cases.push((p, p.o + s0 * dxy + b0 * 0.0 + p.k * dz));
        }
        for (p, a) in cases {
            let kin = kinematics(&p, a);
            let input = CableStiffnessInput {
                direction: kin.u,
                moment_arm: V3::zeros(),
                free_length: kin.free_length,
                tension: 1.0,
                axial_stiffness: 0.0,
                pulley: (p.r > 0.0).then_some(PulleySwivel {
                    axis: p.k,
                    swivel_direction: kin.s,
                    axis_distance: kin.d_xy,
                }),
            };
            let j = input.direction_derivative().unwrap();
            let h = 1e-6;
            let mut fd = Matrix3::zeros();
            for c in 0..3 {
                let mut d = V3::zeros();
                d[c] = h;
                fd.set_column(
                    c,
                    &((kinematics(&p, a + d).u - kinematics(&p, a - d).u) / (2.0 * h)),
                );
            }
            let err = (j - fd).amax() / fd.amax();
            assert!(err < 1e-6, "r {}: relative error {err}\n{j}\n{fd}", p.r);
            if p.r > 0.0 {
                // The point model's derivative is measurably wrong here.
                let point = CableStiffnessInput {
                    pulley: None,
                    ..input
                };
                let err_point = (point.direction_derivative().unwrap() - fd).amax() / fd.amax();
                assert!(
                    err_point > 1e-3,
                    "point model indistinguishable: {err_point}"
                );
            }
        }
    }

    /// Tensions that leave no cable moment about G: t0 minus its projection on the
    /// row space of the moment rows of W.
    fn moment_free_tensions(cables: &[CableStiffnessInput], t0: &[f64]) -> Vec<f64> {
        let n = cables.len();
        let wm = nalgebra::DMatrix::from_fn(3, n, |r, c| cables[c].wrench_direction()[3 + r]);
        let t0 = nalgebra::DVector::from_column_slice(t0);
        let g = &wm * wm.transpose();
        let t = &t0 - wm.transpose() * g.lu().solve(&(&wm * &t0)).unwrap();
        t.iter().copied().collect()
    }

    #[test]
    fn elastic_stiffness_is_symmetric_psd_at_equilibrium() {
        let (pulleys, anchors) = robot(0.0);
        let law = paper_law(TensionModel::Log);
        let pose = Pose {
            g: V3::new(0.03, -0.04, 0.45),
            rot: Rotation3::new(V3::new(0.01, -0.02, 0.03)),
        };
        let base = inputs(&pulleys, &anchors, &pose, &[500.0; 8], &law);
        let t: Vec<f64> = moment_free_tensions(
            &base,
            &[600.0, 620.0, 580.0, 610.0, 590.0, 605.0, 615.0, 595.0],
        );
        assert!(t.iter().all(|&t| t > 0.0), "tensions {t:?}");
        let cables = inputs(&pulleys, &anchors, &pose, &t, &law);
        // Equilibrium: the cable wrench is a pure force, balanced by a load through G.
        let w: Vector6<f64> = cables
            .iter()
            .map(|c| c.wrench_direction() * c.tension)
            .sum();
        assert!(w.fixed_rows::<3>(3).norm() < 1e-9 * w.norm(), "moment {w}");
        let k = platform_stiffness(&cables, GeometricStiffness::Exclude).unwrap();
        assert!((k - k.transpose()).amax() <= 1e-12 * k.amax());
        let eig = smallest_eigen(&k).unwrap();
        // 8 cables of full rank: strictly positive, and far above rounding.
        assert!(
            eig.value > 1e-6 * k.amax(),
            "smallest eigenvalue {}",
            eig.value
        );
        let kv = k * eig.vector;
        assert!((kv - eig.vector * eig.value).norm() <= 1e-9 * k.amax());
        assert!((eig.vector.norm() - 1.0).abs() < 1e-12);
        let all = SymmetricEigen::new(k).eigenvalues;
        assert!(all.iter().all(|&l| l >= eig.value));
        // With the geometric term: symmetric where the cable moment vanishes.
        let kf = platform_stiffness(&cables, GeometricStiffness::Include).unwrap();
        assert!((kf - kf.transpose()).amax() <= 1e-9 * kf.amax());
        assert!((kf - k).amax() > 1e-6 * k.amax(), "geometric term missing");
    }

    fn check_against_fd(r: f64, seed: u64) {
        let (pulleys, anchors) = robot(r);
        let mut rng = Rng(seed);
        for model in [TensionModel::Log, TensionModel::Linear] {
            let law = paper_law(model);
            for _ in 0..4 {
                let pose = random_pose(&mut rng);
                let t: Vec<f64> = (0..8).map(|_| rng.uniform(50.0, 2000.0)).collect();
                let cables = inputs(&pulleys, &anchors, &pose, &t, &law);
                let unstretched: Vec<f64> = pulleys
                    .iter()
                    .zip(&anchors)
                    .zip(&t)
                    .map(|((p, e), &t)| {
                        let length = kinematics(p, pose.g + pose.rot * e).length;
                        law.unstretched_length(length, t).unwrap().unwrap()
                    })
                    .collect();
                let h = 1e-6;
                // Full K at constant unstretched lengths.
                let fd = fd_stiffness(
                    |q| wrench(&pulleys, &anchors, q, &law, &unstretched, None),
                    &pose,
                    h,
                );
                let k = platform_stiffness(&cables, GeometricStiffness::Include).unwrap();
                let err = rel_err(&k, &fd);
                assert!(
                    err < 1e-5,
                    "r {r} {model:?}: K relative error {err}\n{k}\n{fd}"
                );
                // Geometric term alone: derivative at constant tension, ~1e-3 of K.
                let fd_g = fd_stiffness(
                    |q| wrench(&pulleys, &anchors, q, &law, &unstretched, Some(&t)),
                    &pose,
                    h,
                );
                let kg = geometric_stiffness(&cables).unwrap();
                let err_g = rel_err(&kg, &fd_g);
                assert!(
                    err_g < 1e-5,
                    "r {r} {model:?}: K_g relative error {err_g}\n{kg}\n{fd_g}"
                );
                // Away from equilibrium the derivative is not symmetric: symmetrising
                // would fail the comparison; the skew part is [m]x in the rotation block.
                assert!((fd_g - fd_g.transpose()).amax() > 1e-3 * fd_g.amax());
                let m: Vector6<f64> = cables
                    .iter()
                    .map(|c| c.wrench_direction() * c.tension)
                    .sum();
                let skew = kg - kg.transpose();
                let expected = V3::new(m[3], m[4], m[5]).cross_matrix();
                assert!((skew.fixed_view::<3, 3>(3, 3) - expected).amax() <= 1e-9 * kg.amax());
                assert!(skew.fixed_view::<3, 3>(0, 0).amax() <= 1e-9 * kg.amax());
                assert!(skew.fixed_view::<3, 3>(0, 3).amax() <= 1e-9 * kg.amax());
                if r > 0.0 {
                    // The point-model derivative fails on the pulley robot.
                    let point: Vec<_> = cables
                        .iter()
                        .map(|c| CableStiffnessInput { pulley: None, ..*c })
                        .collect();
                    let err_point = rel_err(&geometric_stiffness(&point).unwrap(), &fd_g);
                    assert!(err_point > 1e-3, "pulley term not exercised: {err_point}");
                }
            }
        }
    }

    #[test]
    fn point_model_stiffness_matches_finite_differences() {
        check_against_fd(0.0, 3);
    }

    #[test]
    fn pulley_model_stiffness_matches_finite_differences() {
        check_against_fd(0.03, 5);
    }

    /// Without the geometric term K is exactly symmetric, and its compliance comes from
    /// the eigen-decomposition: it inverts K and agrees with the SVD's, at several poses
    /// and tensions; the smallest eigenvalue is the one `smallest_eigen` gives.
    #[test]
    fn symmetric_compliance_by_eigen_agrees_with_svd() {
        let (pulleys, anchors) = robot(0.03);
        let law = paper_law(TensionModel::Log);
        for (g, t) in [
            (V3::new(0.0, 0.0, 0.4), 400.0),
            (V3::new(0.2, -0.1, 0.3), 50.0),
            (V3::new(-0.25, 0.2, 0.6), 3000.0),
        ] {
            let pose = Pose {
                g,
                rot: Rotation3::new(V3::new(0.02, -0.01, 0.03)),
            };
            let cables = inputs(&pulleys, &anchors, &pose, &[t; 8], &law);
            let k = platform_stiffness(&cables, GeometricStiffness::Exclude).unwrap();
            assert_eq!(k, k.transpose());
            let x = Vector6::new(1e-4, -2e-4, 3e-4, 1e-3, 2e-3, -1e-3);
            let w = k * x;
            let eig = StiffnessEigen::new(&k).unwrap();
            let by_eigen = eig.compliance(&k, &w, DEFAULT_SINGULAR_TOLERANCE).unwrap();
            let by_svd = compliance_by_svd(&k, &w, DEFAULT_SINGULAR_TOLERANCE).unwrap();
            assert!(
                (by_eigen - x).norm() <= 1e-9 * x.norm(),
                "{by_eigen} vs {x}"
            );
            assert!((by_eigen - by_svd).norm() <= 1e-9 * x.norm());
            assert_eq!(
                compliance_displacement(&k, &w, DEFAULT_SINGULAR_TOLERANCE),
                Some(by_eigen)
            );
            assert_eq!(Some(eig.smallest()), smallest_eigen(&k));
            // A non-finite wrench has no compliance.
            let bad = Vector6::new(f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0);
            assert_eq!(eig.compliance(&k, &bad, DEFAULT_SINGULAR_TOLERANCE), None);
        }
    }

    #[test]
    fn compliance_inverts_stiffness_or_reports_singularity() {
        let (pulleys, anchors) = robot(0.03);
        let law = paper_law(TensionModel::Log);
        let pose = Pose {
            g: V3::new(0.0, 0.0, 0.4),
            rot: Rotation3::identity(),
        };
        let cables = inputs(&pulleys, &anchors, &pose, &[400.0; 8], &law);
        let k = platform_stiffness(&cables, GeometricStiffness::Include).unwrap();
        let x = Vector6::new(1e-4, -2e-4, 3e-4, 1e-3, 2e-3, -1e-3);
        let back = compliance_displacement(&k, &(k * x), DEFAULT_SINGULAR_TOLERANCE).unwrap();
        assert!((back - x).norm() <= 1e-9 * x.norm(), "{back} vs {x}");
        // Three cables span at most three directions: singular.
        let k3 = platform_stiffness(&cables[..3], GeometricStiffness::Exclude).unwrap();
        assert_eq!(
            compliance_displacement(&k3, &Vector6::repeat(1.0), DEFAULT_SINGULAR_TOLERANCE),
            None
        );
        assert_eq!(
            compliance_displacement(&Matrix6::zeros(), &Vector6::repeat(1.0), 1e-12),
            None
        );
        let mut bad = k;
        bad[(0, 0)] = f64::NAN;
        assert_eq!(
            compliance_displacement(&bad, &Vector6::repeat(1.0), 1e-12),
            None
        );
        assert_eq!(smallest_eigen(&bad), None);
    }

    /// A symmetric K = Q diag(lambda) Q^T with a random orthogonal Q (a rotation of
    /// each 3 x 3 block, then a mixing of the blocks) and eigenvalues spread over
    /// `spread` decades.
    fn known_spectrum(rng: &mut Rng, spread: f64) -> (Matrix6<f64>, Vector6<f64>) {
        let lambda = Vector6::from_fn(|_, _| 10f64.powf(rng.uniform(0.0, spread)) * 1e3);
        let r1 = Rotation3::new(rng.vec3(-3.0, 3.0));
        let r2 = Rotation3::new(rng.vec3(-3.0, 3.0));
        let mut q = Matrix6::zeros();
        q.fixed_view_mut::<3, 3>(0, 0).copy_from(r1.matrix());
        q.fixed_view_mut::<3, 3>(3, 3).copy_from(r2.matrix());
        // A Givens rotation between the blocks, so that no eigenvector stays in one.
        let (c, sn) = (0.6f64, 0.8f64);
        let mut g = Matrix6::identity();
        for i in 0..3 {
            g[(i, i)] = c;
            g[(i + 3, i + 3)] = c;
            g[(i, i + 3)] = -sn;
            g[(i + 3, i)] = sn;
        }
        let q = g * q;
        let k = q * Matrix6::from_diagonal(&lambda) * q.transpose();
        // Exactly symmetric, as W diag(k) W^T is.
        ((k + k.transpose()) * 0.5, lambda)
    }

    /// The Cholesky test proves an eigenvalue bound only where the decomposition's
    /// smallest eigenvalue is above it, and does prove bounds a little below it.
    #[test]
    fn eigenvalue_test_agrees_with_the_decomposition() {
        let mut rng = Rng(23);
        for _ in 0..200 {
            let (k, _) = known_spectrum(&mut rng, 4.0);
            let smallest = smallest_eigen(&k).unwrap().value;
            for f in [0.0, 0.5, 0.99, 0.999_999, 1.0, 1.000_001, 1.01, 2.0] {
                let s = f * smallest;
                if eigenvalues_above(&k, s) {
                    assert!(smallest > s, "{smallest} proved above {s}");
                }
            }
            assert!(eigenvalues_above(&k, 0.99 * smallest));
            assert!(!eigenvalues_above(&k, smallest));
            assert!(eigenvalues_above(&k, -1.0));
        }
        // Singular, indefinite and non-finite matrices prove nothing above 0.
        let mut k = Matrix6::from_diagonal(&Vector6::new(5.0, 3.0, 4.0, 0.0, 6.0, 7.0));
        assert!(!eigenvalues_above(&k, 0.0));
        k[(3, 3)] = -1.0;
        assert!(!eigenvalues_above(&k, -0.5));
        k[(3, 3)] = f64::NAN;
        assert!(!eigenvalues_above(&k, -10.0));
        assert!(!eigenvalues_above(&Matrix6::identity(), f64::NAN));
    }

    /// The precheck says "below" only where the eigen-decomposition's compliance is
    /// below, and says it for limits just above it; it declines ill-conditioned and
    /// non-symmetric matrices.
    #[test]
    fn compliance_precheck_agrees_with_the_decomposition() {
        let mut rng = Rng(29);
        let mut answered = 0;
        for _ in 0..200 {
            let (k, lambda) = known_spectrum(&mut rng, 7.0);
            let w = Vector6::from_fn(|_, _| rng.uniform(-100.0, 100.0));
            let exact = compliance_displacement(&k, &w, DEFAULT_SINGULAR_TOLERANCE)
                .unwrap()
                .fixed_rows::<3>(0)
                .norm();
            let condition = lambda.max() / lambda.min();
            let Some(p) = CompliancePrecheck::new(&k) else {
                assert!(condition > 1e5, "declined at condition {condition:e}");
                continue;
            };
            assert!(
                condition < 1e6 * 1.01,
                "answered at condition {condition:e}"
            );
            answered += 1;
            for f in [0.5, 0.999_999, 1.0, 1.000_000_1, 1.001, 2.0] {
                if p.below(&w, f * exact) {
                    assert!(exact < f * exact, "{exact:e} said below {:e}", f * exact);
                }
            }
            // Where the translational part is not tiny against the whole, a limit 0.1 %
            // above it is proved.
            let full = compliance_displacement(&k, &w, DEFAULT_SINGULAR_TOLERANCE)
                .unwrap()
                .norm();
            if exact > 1e-2 * full {
                assert!(p.below(&w, 1.001 * exact));
            }
            assert!(!p.below(&w, exact));
        }
        assert!(answered > 50, "{answered} answered");
        let mut skewed = Matrix6::identity();
        skewed[(0, 1)] = 0.1;
        assert!(CompliancePrecheck::new(&skewed).is_none());
        let singular = Matrix6::from_diagonal(&Vector6::new(5.0, 3.0, 4.0, 0.0, 6.0, 7.0));
        assert!(CompliancePrecheck::new(&singular).is_none());
    }

    #[test]
    fn smallest_eigen_of_a_known_matrix() {
        let k = Matrix6::from_diagonal(&Vector6::new(5.0, 3.0, 4.0, 2.0, 6.0, 7.0));
        let e = smallest_eigen(&k).unwrap();
        assert!((e.value - 2.0).abs() < 1e-12);
        assert!((e.vector - Vector6::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0)).norm() < 1e-12);
        // Only the symmetric part counts: an added skew part changes nothing.
        let mut skewed = k;
        skewed[(0, 1)] += 1.5;
        skewed[(1, 0)] -= 1.5;
        assert!((smallest_eigen(&skewed).unwrap().value - 2.0).abs() < 1e-12);
    }

    #[test]
    fn invalid_inputs_are_rejected() {
        let good = CableStiffnessInput {
            direction: V3::new(0.0, 0.6, 0.8),
            moment_arm: V3::new(0.1, 0.0, 0.0),
            free_length: 0.5,
            tension: 100.0,
            axial_stiffness: 1e6,
            pulley: Some(PulleySwivel {
                axis: V3::z(),
                swivel_direction: -V3::y(),
                axis_distance: 0.3,
            }),
        };
        assert!(good.validate().is_ok());
        assert!(PulleySwivel::new(&V3::zeros(), &V3::z(), &V3::new(0.0, 0.0, -1.0)).is_err());
        assert!(PulleySwivel::new(&V3::zeros(), &V3::new(0.0, 0.0, 2.0), &V3::x()).is_err());
        let bad = [
            CableStiffnessInput {
                direction: V3::new(0.0, 1.0, 1.0),
                ..good
            },
            CableStiffnessInput {
                free_length: 0.0,
                ..good
            },
            CableStiffnessInput {
                tension: f64::NAN,
                ..good
            },
            CableStiffnessInput {
                axial_stiffness: -1.0,
                ..good
            },
            CableStiffnessInput {
                pulley: Some(PulleySwivel {
                    axis: V3::z(),
                    swivel_direction: V3::x(),
                    axis_distance: 0.3,
                }),
                ..good
            },
            CableStiffnessInput {
                pulley: Some(PulleySwivel {
                    axis: V3::z(),
                    swivel_direction: -V3::y(),
                    axis_distance: 0.0,
                }),
                ..good
            },
        ];
        for (i, c) in bad.iter().enumerate() {
            assert!(c.validate().is_err(), "case {i}");
            let err = platform_stiffness(&[good, *c], GeometricStiffness::Include).unwrap_err();
            assert!(
                matches!(err, StiffnessError::InvalidCable { index: 1, .. }),
                "case {i}"
            );
        }
    }
}
