//! The three leg families of a planar three-leg mechanism (`docs/model.md`,
//! "Mechanism families"): what each leg does between the base and its
//! platform point B_i.
//!
//! Every leg carries, after its actuated joint, a point C_i and a distance
//! lambda_i with `|B_i - C_i| = lambda_i`:
//!
//! | leg | actuated q_i | C_i | lambda_i | branch sigma_i |
//! |---|---|---|---|---|
//! | [`PrrLeg`] | slider position rho_i on a rail (m) | `c_i + rho_i·e_i` | l_i | `sign(e_i·(B_i - C_i))` |
//! | [`RprLeg`] | leg length rho_i (m) | the base pivot A_i | rho_i | none |
//! | [`RrrLeg`] | proximal angle q_i from x (rad) | `A_i + l1_i·(cos q_i, sin q_i)` | l2_i | `sign((C_i - A_i) × (B_i - C_i))` |
//!
//! and one rule gives its row of A and its entry of B: differentiate the leg
//! constraint (`|B - C|² = lambda²` for PRR and RRR, `|B - A| = rho` for
//! RPR) along a motion. Row i of A is `[u_iᵀ, u_iᵀ·E·(B_i - P)]`, B =
//! diag(b_i), with u_i and b_i from [`LegState`].
//!
//! Each leg's reach, at a given P, is a band of a sinusoid in theta
//! ([`Band`]): `lo <= g + amp·cos(theta - phase) <= hi`.

use crate::kinematics::error::Unreachable;
use crate::kinematics::geometry::{Rail, V2, cross};

/// One leg solved at a platform point B_i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegState {
    /// The actuated coordinate q_i (m, or rad for a 3-RRR).
    pub q: f64,
    /// The base-side joint point: the slider (PRR) or the base pivot (RPR,
    /// RRR) A_i (m).
    pub a: V2,
    /// C_i, where the last link starts: A_i for PRR and RPR, the elbow for
    /// RRR (m).
    pub c: V2,
    /// u_i, the leg's row vector of A (m, or unit for RPR).
    pub u: V2,
    /// b_i, the leg's entry of B: m_i (PRR, m), 1 (RPR), `u·E(C - A)` (RRR, m²).
    pub b: f64,
    /// For a 3-PRR, `h_i = n_i·(B_i - c_i)`, the signed distance of B_i
    /// from the rail (m); 0 otherwise.
    pub h: f64,
}

/// A leg's reach at one point P: the orientations theta with
/// `lo <= g + amp·cos(theta - phase) <= hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Constant part.
    pub g: f64,
    /// Amplitude (>= 0).
    pub amp: f64,
    /// Phase (rad).
    pub phase: f64,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Whether the band's ends are serial singularities (b_i = 0 there, a
    /// square-root cusp of kappa), rather than stroke limits.
    pub serial: bool,
}

/// A leg of a 3-PRR: a rail, a slider on it (actuated) and a link of length
/// l to the platform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrrLeg {
    /// The rail: point c_i (rho = 0), direction e_i, normal n_i.
    pub rail: Rail,
    /// Link length l_i (m).
    pub l: f64,
    /// Stroke `[rho_min, rho_max]` (m), if limited.
    pub stroke: Option<[f64; 2]>,
}

/// A leg of a 3-RPR: a base pivot and a telescopic leg of actuated length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RprLeg {
    /// Base pivot A_i (m).
    pub a: V2,
    /// Stroke `[rho_min, rho_max]` (m), 0 < rho_min < rho_max.
    pub stroke: [f64; 2],
}

/// A leg of a 3-RRR: an actuated base revolute, a proximal link of length
/// l1 to the elbow C_i and a distal link of length l2 to B_i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrrLeg {
    /// Base pivot A_i (m).
    pub a: V2,
    /// Proximal length l1 = |A_i C_i| (m).
    pub l1: f64,
    /// Distal length l2 = |C_i B_i| (m).
    pub l2: f64,
}

/// What every leg family provides to the kinematics above it.
pub trait Leg: Copy {
    /// Solves the leg for platform point `b` on branch `sigma` (±1; ignored
    /// where the family has none). `pin` (m, >= 0) accepts a point that
    /// misses the reach by at most that much, as exactly at the limit: for
    /// the ends of the reachable orientation intervals, computed in closed
    /// form and possibly off by a rounding error. 0 everywhere else. `leg`
    /// is 0-based, for messages.
    fn solve(&self, leg: usize, b: V2, sigma: f64, pin: f64) -> Result<LegState, Unreachable>;

    /// The leg's reach at P for a platform point `b = p + radius·R(theta)·w`:
    /// its band in theta.
    fn band(&self, p: V2, radius: f64, w: V2) -> Band;

    /// Whether the leg checks a stroke that the band does not hold (a 3-PRR
    /// stroke, whose reach depends on the branch).
    fn has_stroke(&self) -> bool {
        false
    }

    /// The actuated coordinate range, if limited.
    fn stroke(&self) -> Option<[f64; 2]>;
}

/// `|d|²` of a platform point about a base point as a sinusoid in theta:
/// `|p - a + radius·R(theta)·w|² = g + amp·cos(theta - phase)`.
#[inline]
fn distance_band(p: V2, a: V2, radius: f64, w: V2) -> (f64, f64, f64) {
    let d = p - a;
    let g = d.norm_squared() + radius * radius;
    let (c, s) = (d.dot(&w), cross(w, d));
    // R(theta)·w = w cos + E·w sin; d·E·w = -cross(d, w) = cross(w, d).
    let amp = 2.0 * radius * c.hypot(s);
    (g, amp, s.atan2(c))
}

impl Leg for PrrLeg {
    #[inline(always)]
    fn solve(&self, leg: usize, b: V2, sigma: f64, pin: f64) -> Result<LegState, Unreachable> {
        let rail = &self.rail;
        let l = self.l;
        let rel = b - rail.c;
        let mut h = rail.n.dot(&rel);
        let s = rail.e.dot(&rel);
        if h.abs() > l {
            if h.abs() - l > pin {
                return Err(Unreachable::TooFar {
                    leg: leg + 1,
                    h_abs: h.abs(),
                    l,
                    excess: h.abs() - l,
                });
            }
            h = l.copysign(h);
        }
        // (l - |h|)(l + |h|) keeps relative accuracy of m near |h| = l.
        let m = sigma * ((l - h.abs()) * (l + h.abs())).sqrt();
        let rho = s - m;
        if let Some(stroke) = self.stroke {
            check_stroke(leg, rho, stroke, pin)?;
        }
        let a = rail.point(rho);
        // l_i = b_i - a_i = h_i·n_i + m_i·e_i, without the cancellation of b - a.
        Ok(LegState {
            q: rho,
            a,
            c: a,
            u: rail.n * h + rail.e * m,
            b: m,
            h,
        })
    }

    fn band(&self, p: V2, radius: f64, w: V2) -> Band {
        // h = n·(p - c) + radius·n·R(theta)·w, n·R(theta)·w = (n·w) cos + (n·E·w) sin.
        let g = self.rail.n.dot(&(p - self.rail.c));
        let (c, s) = (self.rail.n.dot(&w), cross(w, self.rail.n));
        Band {
            g,
            amp: radius * c.hypot(s),
            phase: s.atan2(c),
            lo: -self.l,
            hi: self.l,
            serial: true,
        }
    }

    fn has_stroke(&self) -> bool {
        self.stroke.is_some()
    }

    fn stroke(&self) -> Option<[f64; 2]> {
        self.stroke
    }
}

/// Checks rho against a stroke, accepting `pin` of overshoot.
#[inline]
fn check_stroke(leg: usize, rho: f64, [lo, hi]: [f64; 2], pin: f64) -> Result<(), Unreachable> {
    if rho < lo - pin || rho > hi + pin {
        return Err(Unreachable::Stroke {
            leg: leg + 1,
            rho,
            min: lo,
            max: hi,
            excess: if rho < lo { lo - rho } else { rho - hi },
        });
    }
    Ok(())
}

impl Leg for RprLeg {
    #[inline(always)]
    fn solve(&self, leg: usize, b: V2, _sigma: f64, pin: f64) -> Result<LegState, Unreachable> {
        let d = b - self.a;
        let rho = d.norm();
        check_stroke(leg, rho, self.stroke, pin)?;
        Ok(LegState {
            q: rho,
            a: self.a,
            c: self.a,
            u: d / rho,
            b: 1.0,
            h: 0.0,
        })
    }

    fn band(&self, p: V2, radius: f64, w: V2) -> Band {
        let (g, amp, phase) = distance_band(p, self.a, radius, w);
        let [lo, hi] = self.stroke;
        Band {
            g,
            amp,
            phase,
            lo: lo * lo,
            hi: hi * hi,
            serial: false,
        }
    }

    fn stroke(&self) -> Option<[f64; 2]> {
        Some(self.stroke)
    }
}

impl Leg for RrrLeg {
    #[inline(always)]
    fn solve(&self, leg: usize, b: V2, sigma: f64, pin: f64) -> Result<LegState, Unreachable> {
        let (l1, l2) = (self.l1, self.l2);
        let d = b - self.a;
        let mut dist = d.norm();
        let (near, far) = ((l1 - l2).abs(), l1 + l2);
        if dist > far || dist < near {
            let excess = if dist > far { dist - far } else { near - dist };
            if excess > pin || dist == 0.0 {
                return Err(Unreachable::OutOfReach {
                    leg: leg + 1,
                    distance: dist,
                    min: near,
                    max: far,
                    excess,
                });
            }
            dist = dist.clamp(near, far);
        }
        // Only with l1 = l2 (near = 0) can B_i sit exactly on A_i.
        if d.norm() == 0.0 {
            return Err(Unreachable::OnPivot { leg: leg + 1 });
        }
        let dir = d / d.norm();
        // The elbow: `along` from A_i along A_iB_i, `off` across it.
        let along = (l1 * l1 - l2 * l2 + dist * dist) / (2.0 * dist);
        let off2 = ((l1 - along) * (l1 + along)).max(0.0);
        // (C - A) × (B - C) = -off·dist: sigma = -sign(off).
        let off = -sigma * off2.sqrt();
        let perp = V2::new(-dir.y, dir.x);
        let c = self.a + dir * along + perp * off;
        let ca = c - self.a;
        let u = b - c;
        Ok(LegState {
            q: ca.y.atan2(ca.x),
            a: self.a,
            c,
            u,
            b: cross(ca, u),
            h: 0.0,
        })
    }

    fn band(&self, p: V2, radius: f64, w: V2) -> Band {
        let (g, amp, phase) = distance_band(p, self.a, radius, w);
        let (near, far) = ((self.l1 - self.l2).abs(), self.l1 + self.l2);
        Band {
            g,
            amp,
            phase,
            lo: near * near,
            hi: far * far,
            serial: true,
        }
    }

    fn stroke(&self) -> Option<[f64; 2]> {
        None
    }
}
