//! Inverse kinematics of every family (`docs/model.md`, "Inverse
//! kinematics and working modes"; each leg's solution is in
//! [`crate::kinematics::legs`]).
//!
//! For a pose (x, y, theta) the platform points are
//! `B_i = P + radius_i·R(theta)·w_i`; each leg is solved for its B_i on the
//! branch the working mode gives it. For the paper's 3-PRR:
//! `h_i = n_i·(b_i - c_i)`, `s_i = e_i·(b_i - c_i)`; leg i reaches iff
//! `|h_i| <= l`; then `m_i = sigma_i·sqrt(l² - h_i²)` and `rho_i = s_i - m_i`,
//! so that `l_i = b_i - a_i = h_i·n_i + m_i·e_i`.

use crate::kinematics::design::{Design, Legs};
use crate::kinematics::error::Unreachable;
use crate::kinematics::geometry::{Pose, V2};
use crate::kinematics::legs::{Leg, LegState};
use crate::kinematics::mode::WorkingMode;

/// How far past a reach or stroke limit (relative to the design's scale) a
/// pose at a closed-form interval end may lie and still count as at the
/// limit: the maps' pin, and the simulator's, which probes map poses.
pub const PIN: f64 = 1e-12;

/// The full configuration of the mechanism at a reachable pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posture {
    /// The platform pose.
    pub pose: Pose,
    /// The working mode (signs of the b_i; WM1 for a 3-RPR).
    pub mode: WorkingMode,
    /// Actuated joint coordinates q_i: rho_i (m) for PRR and RPR, the
    /// proximal angles (rad, in (-pi, pi]) for RRR.
    pub q: [f64; 3],
    /// The base-side joint points A_i (m): the sliders of a 3-PRR, the base
    /// pivots of a 3-RPR or 3-RRR.
    pub a: [V2; 3],
    /// C_i, where the last link starts (m): the elbows of a 3-RRR, A_i
    /// otherwise.
    pub c: [V2; 3],
    /// Platform points B_i (m).
    pub b: [V2; 3],
    /// Unit vectors `R(theta)·w_i` from P towards B_i.
    pub u: [V2; 3],
    /// For a 3-PRR, the signed distance of B_i from rail i along n_i (m).
    pub h: [f64; 3],
    /// The diagonal of B: b_i (m_i = l_i·e_i for a 3-PRR, in m).
    pub diag_b: [f64; 3],
    /// The row vectors u_i of A: the leg vectors `l_i = b_i - a_i` of a
    /// 3-PRR, the distal links `B_i - C_i` of a 3-RRR, the unit leg
    /// directions of a 3-RPR.
    pub l: [V2; 3],
}

impl Posture {
    /// Row vector u_i (see [`Posture::l`]) of leg `i` (0-based).
    #[inline]
    pub fn leg(&self, i: usize) -> V2 {
        self.l[i]
    }
}

/// Per leg at a pose: the platform points B_i, the points C_i the actuated
/// joints place, and the leg states.
pub(crate) type LegsAt = ([V2; 3], [V2; 3], [LegState; 3]);

/// Platform unit vectors `u_i = R(theta)·w_i`, from `cos theta`, `sin theta`.
#[inline]
pub(crate) fn platform_dirs(design: &Design, cos_t: f64, sin_t: f64) -> [V2; 3] {
    let rot = |n: V2| V2::new(cos_t * n.x - sin_t * n.y, sin_t * n.x + cos_t * n.y);
    let w = &design.platform().dir;
    [rot(w[0]), rot(w[1]), rot(w[2])]
}

/// The three legs solved at the platform directions `u` (the one place the
/// inverse kinematics is assembled; `pin` as [`Leg::solve`]).
#[inline(always)]
pub(crate) fn solve_legs<L: Leg>(
    legs: &[L; 3],
    radius: &[f64; 3],
    p: V2,
    u: &[V2; 3],
    sigma: [f64; 3],
    pin: f64,
) -> Result<([V2; 3], [LegState; 3]), Unreachable> {
    let b = [p + u[0] * radius[0], p + u[1] * radius[1], p + u[2] * radius[2]];
    let g = [
        legs[0].solve(0, b[0], sigma[0], pin)?,
        legs[1].solve(1, b[1], sigma[1], pin)?,
        legs[2].solve(2, b[2], sigma[2], pin)?,
    ];
    Ok((b, g))
}

impl Design {
    /// The legs solved at `pose` on the branches of `mode`: platform points,
    /// platform directions and leg states.
    #[inline(always)]
    pub(crate) fn legs_at(&self, pose: Pose, mode: WorkingMode, pin: f64) -> Result<LegsAt, Unreachable> {
        if !(pose.x.is_finite() && pose.y.is_finite() && pose.theta.is_finite()) {
            return Err(Unreachable::NotFinite);
        }
        let (sin_t, cos_t) = pose.theta.sin_cos();
        let p = pose.p();
        let u = platform_dirs(self, cos_t, sin_t);
        let sigma = mode.signs();
        let radius = &self.platform().radius;
        let (b, g) = match self.legs() {
            Legs::Prr(l) => solve_legs(l, radius, p, &u, sigma, pin)?,
            Legs::Rpr(l) => solve_legs(l, radius, p, &u, sigma, pin)?,
            Legs::Rrr(l) => solve_legs(l, radius, p, &u, sigma, pin)?,
        };
        Ok((b, u, g))
    }

    /// Inverse kinematics of `pose` in working mode `mode`.
    ///
    /// Fails with the first leg that cannot reach (lowest index), saying by
    /// how much (`|h_i| - l`, the distance out of reach, or out of the
    /// stroke).
    #[inline]
    pub fn inverse(&self, pose: Pose, mode: WorkingMode) -> Result<Posture, Unreachable> {
        self.inverse_pinned(pose, mode, 0.0)
    }

    /// [`Design::inverse`], but a leg that misses its reach or stroke by at
    /// most `pin` (m, >= 0) is solved as exactly at the limit: for poses the
    /// maps place at closed-form interval ends ([`PIN`]·scale there), which
    /// may lie a rounding error outside.
    #[inline]
    pub fn inverse_pinned(&self, pose: Pose, mode: WorkingMode, pin: f64) -> Result<Posture, Unreachable> {
        let (b, u, g) = self.legs_at(pose, mode, pin)?;
        Ok(Posture {
            pose,
            mode,
            q: g.map(|s| s.q),
            a: g.map(|s| s.a),
            c: g.map(|s| s.c),
            b,
            u,
            h: g.map(|s| s.h),
            diag_b: g.map(|s| s.b),
            l: g.map(|s| s.u),
        })
    }

    /// Checks joint coordinate `q` of leg `i` (0-based) against its range,
    /// if it has one.
    #[inline]
    pub fn check_stroke(&self, i: usize, q: f64) -> Result<(), Unreachable> {
        match self.leg_stroke(i) {
            Some([lo, hi]) if !(lo..=hi).contains(&q) => Err(Unreachable::Stroke {
                leg: i + 1,
                rho: q,
                min: lo,
                max: hi,
                excess: if q < lo { lo - q } else { q - hi },
            }),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legs_have_length_l_and_a_lies_on_its_rail() {
        let d = Design::new(1.0, 2.0, 1.0).unwrap();
        let rails = d.rails().unwrap();
        for mode in WorkingMode::ALL {
            let q = d.inverse(Pose::new(0.2, -0.1, 0.3), mode).unwrap();
            for (i, &rail) in rails.iter().enumerate() {
                assert!((q.leg(i).norm() - 2.0).abs() < 1e-14);
                assert!(rail.n.dot(&(q.a[i] - rail.c)).abs() < 1e-14);
                assert!((q.leg(i).dot(&rail.e) - q.diag_b[i]).abs() < 1e-14);
                assert_eq!(q.diag_b[i].signum(), mode.signs()[i]);
            }
        }
    }

    #[test]
    fn unreachable_names_the_leg_and_the_excess() {
        let d = Design::new(1.0, 2.0, 1.0).unwrap();
        // P far below rail 1 (y = 1): B_1 = P + (0, 1) at y = -5, h_1 = -6.
        let e = d.inverse(Pose::new(0.0, -6.0, 0.0), WorkingMode::ALL[0]).unwrap_err();
        match e {
            Unreachable::TooFar { leg, excess, .. } => {
                assert_eq!(leg, 1);
                assert!((excess - 4.0).abs() < 1e-12);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn stroke_limits_are_enforced() {
        let d = Design::new(1.0, 2.0, 1.0)
            .unwrap()
            .with_stroke(Some([-0.5, 0.5]))
            .unwrap();
        // At the home pose in WM1, rho_i = +l = 2 > 0.5.
        let e = d.inverse(Pose::new(0.0, 0.0, 0.0), WorkingMode::ALL[0]).unwrap_err();
        assert!(matches!(e, Unreachable::Stroke { leg: 1, .. }), "{e:?}");
    }
}
