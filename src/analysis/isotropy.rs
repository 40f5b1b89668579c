//! Isotropic configurations (the paper's §3.3–3.4): poses where
//! `kappa(Kbar) = 1`, or the best attainable and where.
//!
//! For each working mode, `1 - kappa(Kbar)` is minimised over (x, y, theta)
//! by Nelder–Mead from a grid of starts (P on a grid over the rail
//! triangle's incircle, theta every 30 degrees). kappa has a cone-shaped
//! maximum at an isotropic pose (all singular values meet), which the
//! simplex method handles well. At each optimum the angles
//! `gamma_i = angle A_i B_i P` are reported with the characteristic length
//! the paper's formula `L = sqrt(2)·r·sin(gamma)` gives there, and
//! `L = sqrt(-k_1 k_2 / l_1ᵀl_2)` from its eqs. (10d-f).

use crate::analysis::optimize::nelder_mead;
use crate::kinematics::design::{Design, Legs};
use crate::kinematics::geometry::{Pose, cross, wrap_angle};
use crate::kinematics::ik::Posture;
use crate::kinematics::jacobian::Jacobians;
use crate::kinematics::mode::WorkingMode;

/// Start points of the search: P on this grid, in units of the rail offset
/// d (so over the rail triangle's incircle).
const START_GRID: [f64; 3] = [-0.5, 0.0, 0.5];
/// Start orientations, evenly spaced over the circle (every 30°).
const START_ORIENTATIONS: usize = 12;
/// The start simplex: steps of this fraction of d in x and y …
const SIMPLEX_STEP: f64 = 0.05;
/// … and of this angle (rad) in theta.
const SIMPLEX_TURN: f64 = 0.1;
/// Objective evaluations per start at most.
const MAX_EVALS: usize = 4000;

/// kappa(Kbar) at or above which a pose counts as isotropic.
pub const ISOTROPIC_KAPPA: f64 = 1.0 - 1e-9;

/// The best conditioned pose found in one working mode.
#[derive(Debug, Clone, PartialEq)]
pub struct IsotropicPose {
    /// Working mode.
    pub mode: WorkingMode,
    /// The pose (theta in (-pi, pi]).
    pub pose: Pose,
    /// kappa(Kbar) there.
    pub kappa_k: f64,
    /// kappa(Abar) there.
    pub kappa_a: f64,
    /// kappa(B) there.
    pub kappa_b: f64,
    /// Whether kappa(Kbar) >= 1 - 1e-9.
    pub isotropic: bool,
    /// `gamma_i = angle A_i B_i P` (rad, in [0, pi]).
    pub gamma: [f64; 3],
    /// The paper's `sqrt(2)·r·|sin gamma_i|` for each leg (m).
    pub paper_l: [f64; 3],
    /// `sqrt(-k_i k_j / l_iᵀ l_j)` for the leg pairs (1,2), (1,3), (2,3) (m);
    /// None where the ratio is negative or undefined.
    pub pair_l: [Option<f64>; 3],
    /// Minimum over legs of `|m_i| / l`: 1 means every leg along its rail,
    /// the configuration furthest from serial singularities.
    pub serial_margin: f64,
}

/// Angle `C_i B_i P` (rad, [0, pi]) for each leg: between the last link
/// and the platform (`A_i B_i P` for the 3-PRR and 3-RPR).
pub fn gammas(q: &Posture) -> [f64; 3] {
    let p = q.pose.p();
    std::array::from_fn(|i| {
        let ba = q.c[i] - q.b[i];
        let bp = p - q.b[i];
        cross(ba, bp).atan2(ba.dot(&bp)).abs()
    })
}

/// How far a posture is from the serial singularities, in [0, 1]: the
/// smallest `|m_i|/l_i` of a 3-PRR (1 with every leg along its rail), the
/// smallest `|sin|` of the angle between the proximal and distal links of a
/// 3-RRR; 1 for a 3-RPR, which has none.
pub fn serial_margin(design: &Design, q: &Posture) -> f64 {
    match design.legs() {
        Legs::Prr(l) => (0..3).map(|i| q.diag_b[i].abs() / l[i].l).fold(f64::INFINITY, f64::min),
        Legs::Rrr(l) => (0..3)
            .map(|i| q.diag_b[i].abs() / (l[i].l1 * l[i].l2))
            .fold(f64::INFINITY, f64::min),
        Legs::Rpr(_) => 1.0,
    }
}

fn describe(design: &Design, q: &Posture) -> IsotropicPose {
    let jac = Jacobians::new(q, design.char_len());
    let [kappa_a, kappa_b, kappa_k] = jac.kappas();
    let gamma = gammas(q);
    let k = jac.k();
    let leg: [_; 3] = std::array::from_fn(|i| q.leg(i));
    let pair = |i: usize, j: usize| {
        let v = -k[i] * k[j] / leg[i].dot(&leg[j]);
        (v.is_finite() && v >= 0.0).then(|| v.sqrt())
    };
    IsotropicPose {
        mode: q.mode,
        pose: q.pose.wrapped(),
        kappa_k,
        kappa_a,
        kappa_b,
        isotropic: kappa_k >= ISOTROPIC_KAPPA,
        gamma,
        paper_l: std::array::from_fn(|i| std::f64::consts::SQRT_2 * design.platform().radius[i] * gamma[i].sin().abs()),
        pair_l: [pair(0, 1), pair(0, 2), pair(1, 2)],
        serial_margin: serial_margin(design, q),
    }
}

impl Design {
    /// The best-conditioned pose (max kappa(Kbar)) in `mode`; ties between
    /// starts that reach the same kappa to 1e-12 are broken towards the
    /// larger serial margin, then the smaller |theta|.
    pub fn best_conditioned(&self, mode: WorkingMode) -> Option<IsotropicPose> {
        // The starts: for the paper's 3-PRR over its rail triangle's incircle
        // (radius d about O); for any other design over the middle half of
        // its default map box.
        let (cx, cy, d) = match self.paper() {
            Some(p) => (0.0, 0.0, p.d),
            None => {
                let [x0, x1, y0, y1] = crate::kinematics::workspace::default_box(self);
                (0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (x1 - x0))
            }
        };
        let objective = |x: &[f64; 3]| match self.inverse(Pose::new(x[0], x[1], x[2]), mode) {
            Ok(q) => 1.0 - Jacobians::new(&q, self.char_len()).kappa_k(),
            Err(_) => f64::INFINITY,
        };
        let mut best: Option<IsotropicPose> = None;
        // Orientations (t + 1/2)·2pi/n - pi, as (t + 1/2)·pi/(n/2) - pi.
        let half_n = START_ORIENTATIONS as f64 / 2.0;
        for gx in START_GRID {
            for gy in START_GRID {
                for t in 0..START_ORIENTATIONS {
                    let theta = -std::f64::consts::PI + (t as f64 + 0.5) * std::f64::consts::PI / half_n;
                    let x0 = [cx + gx * d, cy + gy * d, theta];
                    if !objective(&x0).is_finite() {
                        continue;
                    }
                    let m = nelder_mead(
                        objective,
                        x0,
                        [SIMPLEX_STEP * d, SIMPLEX_STEP * d, SIMPLEX_TURN],
                        1e-15,
                        1e-11,
                        MAX_EVALS,
                    );
                    let Ok(q) = self.inverse(Pose::new(m.x[0], m.x[1], wrap_angle(m.x[2])), mode) else {
                        continue;
                    };
                    let cand = describe(self, &q);
                    let better = match &best {
                        None => true,
                        Some(b) => {
                            if (cand.kappa_k - b.kappa_k).abs() > 1e-12 {
                                cand.kappa_k > b.kappa_k
                            } else if (cand.serial_margin - b.serial_margin).abs() > 1e-9 {
                                cand.serial_margin > b.serial_margin
                            } else {
                                cand.pose.theta.abs() < b.pose.theta.abs() - 1e-9
                            }
                        }
                    };
                    if better {
                        best = Some(cand);
                    }
                }
            }
        }
        best
    }

    /// [`Design::best_conditioned`] in every working mode.
    pub fn isotropy(&self) -> Vec<IsotropicPose> {
        WorkingMode::ALL
            .iter()
            .filter_map(|&m| self.best_conditioned(m))
            .collect()
    }
}
