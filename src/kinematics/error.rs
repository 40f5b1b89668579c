//! Error types of the library. Each carries the numbers that explain it.
//! A singularity met while mapping is data (NaN or a flag), not an error.

use thiserror::Error;

/// A number for a message: as written when of moderate size, in exponent
/// form when tiny or huge (1e-300, not three hundred zeros).
pub fn number(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A design that cannot exist: which parameter, what value, what was
/// expected.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{param} = {value}: expected {expected}")]
pub struct DesignError {
    /// The parameter at fault (`r`, `l`, `R`, `rail_offset`, `L`, `stroke`).
    pub param: &'static str,
    /// The offending value, as text.
    pub value: String,
    /// What would have been accepted.
    pub expected: String,
}

/// Why one leg cannot reach a pose.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum Unreachable {
    /// `|h_i| > l`: B_i is further from rail i than the leg is long.
    #[error("leg {leg} cannot reach: |h_{leg}| = {h_abs:.6e} m exceeds l = {l:.6e} m by {excess:.3e} m")]
    TooFar {
        /// Leg, 1-based.
        leg: usize,
        /// Distance |h_i| of B_i from rail i (m).
        h_abs: f64,
        /// Leg length (m).
        l: f64,
        /// `|h_i| - l` (m), > 0.
        excess: f64,
    },
    /// rho_i outside the stroke `[min, max]`.
    #[error("leg {leg} out of stroke: rho_{leg} = {rho:.6e} m outside [{min}, {max}] m by {excess:.3e} m")]
    Stroke {
        /// Leg, 1-based.
        leg: usize,
        /// The joint coordinate the pose needs (m).
        rho: f64,
        /// Stroke lower bound (m).
        min: f64,
        /// Stroke upper bound (m).
        max: f64,
        /// Distance from rho to the stroke (m), > 0.
        excess: f64,
    },
    /// A 3-RRR leg: |B_i - A_i| outside `[|l1 - l2|, l1 + l2]`.
    #[error(
        "leg {leg} cannot reach: |B_{leg} - A_{leg}| = {distance:.6e} m outside [{min:.6e}, {max:.6e}] m by {excess:.3e} m"
    )]
    OutOfReach {
        /// Leg, 1-based.
        leg: usize,
        /// |B_i - A_i| (m).
        distance: f64,
        /// |l1 - l2| (m).
        min: f64,
        /// l1 + l2 (m).
        max: f64,
        /// Distance to the nearer bound (m), > 0.
        excess: f64,
    },
    /// A 3-RRR leg with equal links whose platform point sits on its base
    /// pivot: the elbow may be anywhere on its circle (the leg has a
    /// self-motion), so the joint angle is undetermined.
    #[error(
        "leg {leg}: B_{leg} is on its base pivot and l1 = l2, so the proximal angle is undetermined (the leg can turn about its pivot)"
    )]
    OnPivot {
        /// Leg, 1-based.
        leg: usize,
    },
    /// A pose coordinate is NaN or infinite.
    #[error("pose is not finite")]
    NotFinite,
}

/// A working-mode number outside 1..=8.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("working mode {0} does not exist: expected 1..8")]
pub struct BadMode(pub i64);

/// An iterative method that stopped before it met its tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[error("{what} did not converge in {iters} iterations (residual {residual:.3e})")]
pub struct NotConverged {
    /// What was being solved.
    pub what: &'static str,
    /// Iterations spent.
    pub iters: usize,
    /// Residual reached.
    pub residual: f64,
}
