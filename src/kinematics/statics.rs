//! Statics with compliant actuators (`docs/model.md`, "Statics").
//!
//! Actuators are linear springs of stiffness `k_i` (N/m) along their rails;
//! everything else is rigid. For a wrench `w = (F_x, F_y, M_z)` (N, N, N·m) on
//! the platform at P: actuator forces `f = -K⁻ᵀ·w` (N, each the force the
//! actuator applies to its slider along +e_i, by virtual work:
//! `wᵀ·dx + fᵀ·drho = 0` with `drho = K·dx`), Cartesian stiffness
//! `K_x = Kᵀ·diag(k)·K`, compliance `C = K_x⁻¹ = J·diag(1/k)·Jᵀ` and the
//! small displacement `(dx, dy, dtheta) = C·w`.

use crate::kinematics::jacobian::Jacobians;
use nalgebra::{Matrix3, Vector3};

/// Static response of the mechanism at one posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Statics {
    /// Cartesian stiffness `K_x` (rows; N/m, N/rad, N·m/rad).
    pub stiffness: Matrix3<f64>,
    /// Compliance `C = K_x⁻¹` (rows; m/N, m/(N·m), rad/N, rad/(N·m)).
    pub compliance: Matrix3<f64>,
}

impl Statics {
    /// Stiffness and compliance for actuator stiffnesses `k` (N/m, each > 0);
    /// None at a serial or parallel singularity (no finite compliance).
    pub fn new(jac: &Jacobians, k: [f64; 3]) -> Option<Statics> {
        let kk = jac.k_matrix()?;
        let j = kk.try_inverse()?;
        let kd = Matrix3::from_diagonal(&Vector3::from(k));
        let kinv = Matrix3::from_diagonal(&Vector3::from(k.map(|v| 1.0 / v)));
        let stiffness = kk.transpose() * kd * kk;
        let compliance = j * kinv * j.transpose();
        Some(Statics { stiffness, compliance })
    }

    /// Platform displacement `C·w` (m, m, rad) under the wrench `w`.
    pub fn displacement(&self, w: Vector3<f64>) -> Vector3<f64> {
        self.compliance * w
    }
}

/// Actuator forces `f = -K⁻ᵀ·w` (N) balancing the wrench `w` at P; None at
/// a parallel singularity (A not invertible). At a serial singularity of
/// leg i, f_i = 0: the rail carries that leg's load.
pub fn actuator_forces(jac: &Jacobians, w: Vector3<f64>) -> Option<Vector3<f64>> {
    // K⁻ᵀ = (B⁻¹A)⁻ᵀ = B·A⁻ᵀ, which stays finite when some b_i = 0.
    let a_t = jac.a().transpose();
    let y = a_t.lu().solve(&w)?; // A⁻ᵀ w
    if !y.iter().all(|v| v.is_finite()) {
        return None;
    }
    Some(-Vector3::new(
        jac.diag_b[0] * y[0],
        jac.diag_b[1] * y[1],
        jac.diag_b[2] * y[2],
    ))
}

/// `T = diag(1, 1, L)` normalisation of a Cartesian stiffness:
/// `Kbar_x = T⁻¹·K_x·T⁻¹` (all entries N/m).
pub fn normalised_stiffness(stiffness: &Matrix3<f64>, char_len: f64) -> Matrix3<f64> {
    let t_inv = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / char_len));
    t_inv * stiffness * t_inv
}
