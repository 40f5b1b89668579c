//! One full evaluation of a pose: inverse kinematics, the Jacobians, the
//! kappas, the singularity flags and optionally the statics. This is what
//! `isoloci eval` prints and what a `poses` study writes: the serialised
//! shape of `eval --json` and of the `poses` JSON.

use crate::kinematics::design::{Design, Family};
use crate::kinematics::error::Unreachable;
use crate::kinematics::geometry::Pose;
use crate::kinematics::geometry::to_rows;
use crate::kinematics::ik::Posture;
use crate::kinematics::jacobian::Jacobians;
use crate::kinematics::mode::WorkingMode;
use crate::kinematics::statics::{Statics, actuator_forces};
use nalgebra::Vector3;
use serde::Serialize;

/// Loads for the statics part of an evaluation: the compliance needs `k`,
/// the actuator forces need `wrench`, the displacement needs both.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Load {
    /// Actuator stiffnesses (N/m).
    pub k: Option<[f64; 3]>,
    /// Wrench `(F_x, F_y, M_z)` at P (N, N, N·m).
    pub wrench: Option<[f64; 3]>,
}

/// The statics of an evaluated pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticsReport {
    /// Actuator stiffnesses (N/m, or N·m/rad for a 3-RRR), if given.
    pub k: Option<[f64; 3]>,
    /// Wrench at P (N, N, N·m), if given.
    pub wrench: Option<[f64; 3]>,
    /// Compliance C (rows; m/N, m/(N·m), rad/N, rad/(N·m)); None when singular.
    pub compliance: Option<[[f64; 3]; 3]>,
    /// Cartesian stiffness K_x (rows; N/m, N/rad, N·m/rad); None when singular.
    pub stiffness: Option<[[f64; 3]; 3]>,
    /// Actuator forces f = -K⁻ᵀ·w (N, or N·m for a 3-RRR); None at a
    /// parallel singularity.
    pub actuator_forces: Option<[f64; 3]>,
    /// Displacement C·w (m, m, rad); None when singular.
    pub displacement: Option<[f64; 3]>,
}

/// Everything known about a reachable pose in one working mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Always true (an unreachable pose gives [`Unreachable`] instead).
    pub reachable: bool,
    /// x of P (m).
    pub x: f64,
    /// y of P (m).
    pub y: f64,
    /// theta (rad).
    pub theta: f64,
    /// Working mode 1..8.
    #[serde(with = "crate::app::format::ModeDef")]
    pub mode: WorkingMode,
    /// The actuated coordinates q_i (m, or rad for a 3-RRR).
    pub q: [f64; 3],
    /// The diagonal of B: b_i (m for a 3-PRR, 1 for a 3-RPR, m² for a 3-RRR).
    #[serde(rename = "B_diag")]
    pub b_diag: [f64; 3],
    /// Joint coordinates rho_i (m): slider positions (3-PRR) or leg lengths
    /// (3-RPR); absent for a 3-RRR.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rho: Option<[f64; 3]>,
    /// The base-side joints A_i (m): sliders (3-PRR) or base pivots.
    pub a: [[f64; 2]; 3],
    /// The elbows C_i of a 3-RRR (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c: Option<[[f64; 2]; 3]>,
    /// Platform points B_i (m).
    pub b: [[f64; 2]; 3],
    /// m_i = l_i·e_i (m), for a 3-PRR.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub m: Option<[f64; 3]>,
    /// k_i = u_iᵀ·E·(P - B_i), the third entry of row i of A, u_i its first
    /// two (m², or m for the unit legs of a 3-RPR).
    pub k_i: [f64; 3],
    /// A (rows).
    #[serde(rename = "A")]
    pub matrix_a: [[f64; 3]; 3],
    /// Kbar = B⁻¹·Abar (rows); None at a serial singularity.
    #[serde(rename = "Kbar")]
    pub matrix_kbar: Option<[[f64; 3]; 3]>,
    /// det A (m⁴).
    #[serde(rename = "det_A")]
    pub det_a: f64,
    /// det B (m³).
    #[serde(rename = "det_B")]
    pub det_b: f64,
    /// kappa(Abar).
    #[serde(rename = "kappa_A")]
    pub kappa_a: f64,
    /// kappa(B).
    #[serde(rename = "kappa_B")]
    pub kappa_b: f64,
    /// kappa(Kbar).
    #[serde(rename = "kappa_K")]
    pub kappa_k: f64,
    /// Characteristic length used (m).
    #[serde(rename = "L")]
    pub char_len: f64,
    /// det A = 0 (kappa(Abar) <= 1e-9).
    pub parallel_singular: bool,
    /// Some b_i = 0 (kappa(B) <= 1e-9).
    pub serial_singular: bool,
    /// Statics, when loads were given.
    #[serde(skip_serializing_if = "Option::is_none", flatten)]
    pub statics: Option<StaticsReport>,
}

impl Evaluation {
    /// Evaluates the posture `q` (with loads, if any).
    pub fn of_posture(design: &Design, q: &Posture, load: Option<Load>) -> Evaluation {
        let jac = Jacobians::new(q, design.char_len());
        let family = design.family();
        let statics = load.filter(|ld| ld.k.is_some() || ld.wrench.is_some()).map(|ld| {
            let st = ld.k.and_then(|k| Statics::new(&jac, k));
            let w = ld.wrench.map(Vector3::from);
            StaticsReport {
                k: ld.k,
                wrench: ld.wrench,
                compliance: st.map(|s| to_rows(&s.compliance)),
                stiffness: st.map(|s| to_rows(&s.stiffness)),
                actuator_forces: w.and_then(|w| actuator_forces(&jac, w)).map(|f| [f[0], f[1], f[2]]),
                displacement: st.zip(w).map(|(s, w)| {
                    let d = s.displacement(w);
                    [d[0], d[1], d[2]]
                }),
            }
        });
        Evaluation {
            reachable: true,
            x: q.pose.x,
            y: q.pose.y,
            theta: q.pose.theta,
            mode: q.mode,
            q: q.q,
            b_diag: q.diag_b,
            rho: (family != Family::Rrr).then_some(q.q),
            a: q.a.map(|v| [v.x, v.y]),
            c: (family == Family::Rrr).then(|| q.c.map(|v| [v.x, v.y])),
            b: q.b.map(|v| [v.x, v.y]),
            m: (family == Family::Prr).then_some(q.diag_b),
            k_i: jac.k(),
            matrix_a: jac.a_rows,
            matrix_kbar: jac.kbar().map(|k| to_rows(&k)),
            det_a: jac.det_a(),
            det_b: jac.det_b(),
            kappa_a: jac.kappa_a(),
            kappa_b: jac.kappa_b(),
            kappa_k: jac.kappa_k(),
            char_len: design.char_len(),
            parallel_singular: jac.parallel_singular(),
            serial_singular: jac.serial_singular(),
            statics,
        }
    }
}

/// Inverse kinematics and the full evaluation of `pose` in `mode`.
pub fn evaluate(design: &Design, pose: Pose, mode: WorkingMode, load: Option<Load>) -> Result<Evaluation, Unreachable> {
    let q = design.inverse(pose, mode)?;
    Ok(Evaluation::of_posture(design, &q, load))
}
