//! Physics model of every family (3-PRR of any geometry, 3-RPR, 3-RRR) in
//! rapier2d-f64: the only place the crate touches rapier. Every conversion
//! between rapier's glam types (`DVec2`, `Pose2`, `Rot2`) and the analytic
//! core's nalgebra types happens in `model.rs`; the public API speaks
//! [`Pose`], `[f64; 3]` and nalgebra. The tables below were measured on the
//! paper's 3-PRR; `docs/model.md`, "Every family", has the bodies, joints,
//! quasi-static masses, measured accuracy and rapier traps of the 3-RPR and
//! 3-RRR (`tests/sim_families.rs`).
//!
//! - [`Mechanism`] — the mechanism at one pose. 3-PRR: ground, three sliders
//!   on prismatic joints along the rails, three links of length l on
//!   revolutes at A_i, the platform on revolutes at B_i; 3-RPR: cylinders on
//!   base revolutes, pistons on actuated prismatics, platform revolutes;
//!   3-RRR: proximal links on actuated base revolutes, distal links on
//!   elbow revolutes, platform revolutes. Spring actuators or ideal
//!   (kinematic) ones; read-back of pose, joint coordinates q, actuator
//!   forces (generalised, along +q_i: N, or N·m for a 3-RRR,
//!   `docs/model.md`) and the closure-constraint violation (m).
//! - [`drive_joints`] — a joint-space path (the assembly-mode change).
//! - [`probe`] / [`probe_batch`] — static probes: compliance, force
//!   transmission, Jacobian and kappa(Kbar) measured by loading and settling,
//!   next to the analytic values (see `probe.rs` for the load scaling and
//!   the equilibrium criterion).
//! - [`drive`] — a Cartesian path (segment, arc, waypoints) followed through
//!   the inverse kinematics with velocity feed-forward (see `trajectory.rs`
//!   for when targets are sampled).
//!
//! # Topology: chosen by measurement
//!
//! rapier's multibodies (reduced coordinates) cannot close a loop, so the
//! closed chain is a tree plus loop-closing impulse joints. Three cuts are
//! built (`Topology`): the tree rooted at the platform
//! (platform→link_i→slider_i revolutes, the three motorised prismatic joints
//! slider_i–ground closing the loops); the tree rooted at the ground
//! (ground→slider_i prismatic, slider_i→link_i, link_1→platform; two
//! link–platform revolutes closing); and no tree (nine impulse joints).
//! Relative Frobenius errors of a probe (±loads, central differences) against
//! the analytic `C = J·diag(1/k)·Jᵀ` and `F = -K⁻ᵀ`, paper design
//! (r = 1, l = 2, d = 1), WM1, k = 1e4 N/m, at pose (a) (0.2, 0.1, 0.3),
//! kappa(Kbar) = 0.857, and at (0, -0.75, 1.1), kappa(Kbar) = 0.105.
//! "Physical": masses 0.5 / 0.2 / 1 kg (slider / link / platform),
//! c = 200 N·s/m, settled to a residual of 1e-10 or 20 000 steps;
//! "quasi-static": the probe's default mass model (below). N×P = substeps ×
//! PGS iterations.
//!
//! | topology | settings | C err (a) | C err (0.105) | F err (a) | F err (0.105) | µs/step |
//! |---|---|---|---|---|---|---|
//! | platform-rooted | quasi-static, 10 Hz, 1×32 | 1.4e-10 | 2.8e-9 | 5.1e-11 | 1.6e-9 | 14 |
//! | platform-rooted | physical, 240 Hz, 4×4 | 3.4e-9 | 1.4e-5 | 1.8e-10 | 9.8e-10 | 26 |
//! | platform-rooted | physical, 240 Hz, 4×16 | 2.7e-10 | 4.5e-9 | 1.8e-10 | 2.3e-9 | 33 |
//! | platform-rooted | physical, 1 kHz, 1×4 | 2.9e-9 | 1.2e-5 | 4.4e-10 | 2.6e-9 | 8 |
//! | ground-rooted | quasi-static, 10 Hz, 1×32 | 1.6e-6 | diverged | 6.1e-11 | diverged | 13 |
//! | ground-rooted | physical, 240 Hz, 4×4 | 1.5e-3 | 3.4e-3 | 8.2e-11 | 4.4e-9 | 21 |
//! | ground-rooted | physical, 240 Hz, 4×16 | 2.5e-7 | 9.8e-6 | 3.4e-10 | 4.4e-9 | 27 |
//! | ground-rooted | physical, 1 kHz, 1×4 | 1.3e-3 | 3.1e-3 | 1.0e-9 | 6.1e-8 | 7 |
//! | all impulse | quasi-static, 10 Hz, 1×32 | 1.6e2 | diverged | 4.8e-7 | diverged | 7 |
//! | all impulse | physical, 240 Hz, 4×4 | 1.0e-2 | 2.0e-2 | 2.0e-10 | 3.5e-9 | 7 |
//! | all impulse | physical, 240 Hz, 4×16 | 9.8e-5 | 1.5e-3 | 1.6e-10 | 1.9e-9 | 15 |
//! | all impulse | physical, 1 kHz, 1×4 | 9.5e-3 | 1.8e-2 | 1.2e-10 | 2.4e-8 | 3 |
//!
//! The forces come out right in every topology (they are fixed by the motor
//! springs balancing the load); the displacement is what suffers, because an
//! impulse joint that the PGS leaves unconverged in a step keeps a gap
//! proportional to the load, which reads as extra compliance. The
//! platform-rooted tree leaves only the three prismatic joints to the PGS and
//! is the most accurate at every setting, so it is the default. It is also
//! the only cut that takes the quasi-static mass model: there the very light
//! platform and links sit inside the reduced-coordinate tree, solved exactly,
//! while the two other cuts put them on impulse joints and blow up.
//!
//! **Quasi-static masses (probes only).** The static equilibrium does not
//! depend on the masses, so a probe simulates with sliders of mass
//! `k_i/omega²` and platform and links `1e-6` times lighter. The Cartesian
//! mass matrix is then `Kᵀ·diag(m)·K ≈ K_x/omega²`: every mode has the same
//! frequency omega whatever the pose, including near singularities where the
//! physical model has a soft, slow, barely damped mode (a throwaway
//! prototype measured 20 % error at cond(K) = 2000 from settling alone;
//! `docs/model.md`, "Simulator conventions"). With omega·dt = 3 the
//! implicit step divides the error by ~3 per step without any motor damping,
//! and a settle takes 19 to 44 steps at every pose measured with
//! kappa(Kbar) >= 3e-4.
//!
//! # Why f64 (rapier2d-f64, parry2d-f64)
//!
//! A probe moves the platform by `1e-6·scale` (4e-6 m on the paper design)
//! to stay linear; f32 resolves 6e-8 m at 1 m, 1.5 % of that displacement,
//! so no f32 probe can reach 1e-5. Not re-measured here (it needs a second
//! rapier build); a throwaway prototype measured (`docs/model.md`,
//! "rapier 0.36.1 traps"): f32 joint residuals bottom out near 5e-8 m, giving 5e-4 to
//! 7e-3 compliance error, against 2e-7 in f64.
//!
//! # Measured accuracy and cost of a probe
//!
//! Default [`ProbeSettings`], paper design, WM1, k = 1e4 N/m; relative
//! Frobenius errors, `|kappa_K_sim - kappa(Kbar)|`; wall time on one core of
//! an Intel Xeon (2-core KVM), whole probe (12 settles) and stiffness part
//! only (6 settles). `cargo test --release --test sim -- --ignored
//! --nocapture report` prints this table, 2026-12-15:
//!
//! | pose | kappa(Kbar) | C err | F err | J err | kappa err | steps (slowest) | ms (stiffness) |
//! |---|---|---|---|---|---|---|---|
//! | (a) (0.2, 0.1, 0.3) | 0.857 | 1.4e-10 | 5.1e-11 | 4.1e-10 | 5.2e-11 | 228 (19) | 3.3 (1.7) |
//! | (0, -0.75, 1.1) | 0.105 | 2.8e-9 | 1.6e-9 | 2.1e-10 | 2.0e-10 | 228 (19) | 3.3 (1.5) |
//! | (b) (-0.85, 0.45, 1.1) | 0.052 | 8.5e-9 | 4.5e-9 | 1.6e-9 | 1.6e-10 | 228 (19) | 3.1 (1.5) |
//! | (c) serial, m_1 = 0.02 l | 0.097 | 2.8e-9 | 1.3e-9 | 9.7e-10 | 4.2e-10 | 234 (20) | 3.3 (1.6) |
//! | (c) serial, m_1 = 1e-3 l | 0.0048 | 2.8e-9 | 1.4e-9 | 1.1e-9 | 6.4e-9 | 234 (20) | 3.2 (1.7) |
//! | parallel, beyond (b) | 1e-2 | 1.4e-7 | 8.6e-8 | 1.6e-8 | 1.3e-9 | 228 (19) | 3.1 (1.6) |
//! | parallel, beyond (b) | 1e-3 | 1.2e-5 | 7.8e-6 | 1.5e-6 | 7.1e-9 | 243 (23) | 3.4 (1.6) |
//! | parallel, beyond (b) | 3e-4 | 1.4e-4 | 8.6e-5 | 1.7e-5 | 4.9e-9 | 413 (44) | 9.4 (3.1) |
//! | parallel, beyond (b) | 1e-4 | 1.3e-3 | 7.8e-4 | 1.6e-4 | 2.2e-8 | not converged, 2000 | 160 (151) |
//!
//! ("serial" poses: x = 0, theta = -1.2, y such that h_1 = l·sqrt(1 - mu²);
//! "parallel": along (-0.85, 0.45) + s·(-0.25, 0.2) at theta = 1.1.)
//!
//! Near a parallel singularity the error is the third-order term of the
//! central difference, `≈ 12·(amplitude/kappa(Kbar))²` (it scales with the
//! amplitude squared at fixed pose and with 1/kappa² at fixed amplitude):
//! lower [`ProbeSettings::amplitude`] there, at the price of rounding noise
//! (amplitude 1e-8 puts that at ~1e-7). At kappa = 1e-4 the residual stalls
//! near 5e-6 and the probe says `not_converged`; it reports the numbers it
//! has, with its residual. Near a serial singularity nothing degrades: the
//! compliance stays finite and the actuator steps are capped at δ.
//!
//! # Traps of rapier 0.36.1 (verified here unless said otherwise)
//!
//! - A dynamic multibody root loses its initial rotation at the first step
//!   (built at 0.5 rad, reads 0 after one step; its translation is kept).
//!   Every body is built at rotation 0, and the platform angle is
//!   `theta0` + the root's rotation, unwrapped step by step.
//! - Multibody joint coordinates start at 0: the initial configuration is
//!   folded into the joint frames (the ground-rooted prismatic anchors the
//!   slider at `c_i - A_i`, so its coordinate is `rho_i - rho_i(build)`).
//! - Every multibody angular DoF, the free root's rotation included, gets a
//!   damping of 0.1; set to 0 after the build.
//! - Bodies fall asleep unless `can_sleep(false)`; user forces persist until
//!   reset ([`Mechanism::set_wrench`] resets them).
//! - A motor's `impulse` is the last substep's: the force on the slider is
//!   `-impulse/h`, `h = dt/substeps` (matches the motor law to 3e-10 at
//!   equilibrium). While moving with N > 1 substeps that impulse carries a
//!   lag force `k·v·dt·(N-1)/(2N)`, as the target stays fixed over the step.
//! - The motor row compares the target with the position at the *start* of
//!   each substep, so trajectory targets are sampled at
//!   `t_n + (N-1)/(2N)·dt`, not at mid-step (`trajectory.rs`).
//! - `warmstart_joints` does nothing for impulse joints attached to
//!   multibody links: those are "generic" joint constraints, which the staged
//!   solver never warm-starts (`dynamics/solver/staged_island_solver/solve.rs`)
//!   — so every substep restarts the prismatic rows from zero impulses.
//! - A one-sided load shows the second-order geometric terms (3e-5 of the
//!   response at 1 N on the paper design): probes use central differences.
//!
//! Trajectories at the defaults (1 kHz, 1 substep, k = 1e4 N/m, 0.1 m/s,
//! 0.5 s ramps): a 0.1 m segment at the isotropic pose tracks to 5.0e-5 m
//! (5.3e-5 m at 500 Hz, 4.9e-5 m at 240 Hz × 4: the inertial deflection of
//! the compliant actuators, not integration error), 4.7e-4 m at
//! kappa(Kbar) = 0.105; ideal actuators track to 4e-8 m and 4.5e-6 m.

mod joint_drive;
mod model;
mod probe;
mod settings;
mod trajectory;

pub use joint_drive::{JointDrive, JointDriveSettings, JointRow, drive_joints};
pub use model::{Actuation, LIMITS, Limits, MAX_SIM_WORK, MassModel, Mechanism, SUBSTEP_WORK, SimSettings, Topology};
pub use probe::{
    PROBE_LIMITS, ProbeLimits, ProbeMasses, ProbeResult, ProbeSettings, ProbeStatus, ProbeTiming, Rows, probe,
    probe_batch,
};
pub use trajectory::{
    MAX_ROWS, Path, ROW_BYTES, Trajectory, TrajectoryRow, TrajectorySettings, TrajectoryStatus, drive, preflight,
};

use crate::kinematics::error::Unreachable;
use crate::kinematics::geometry::Pose;
use thiserror::Error;

/// Why a simulation could not be built or run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// The pose cannot be assembled in the requested working mode.
    #[error("pose unreachable: {0}")]
    Unreachable(#[from] Unreachable),
    /// A setting is out of range.
    #[error("sim setting {field} = {value}: expected {expected}")]
    BadSettings {
        /// The setting at fault.
        field: &'static str,
        /// Its value, as text.
        value: String,
        /// What would have been accepted.
        expected: String,
    },
    /// A path that cannot be driven as given.
    #[error("path {value}: expected {expected}")]
    BadPath {
        /// The path, as text.
        value: String,
        /// What would have been accepted.
        expected: String,
    },
    /// A commanded pose along the path cannot be assembled.
    #[error("path unreachable at t = {t:.6} s, pose ({x:.6}, {y:.6}, {th:.6}): {source}", x = pose.x, y = pose.y, th = pose.theta)]
    PathUnreachable {
        /// Time along the path (s).
        t: f64,
        /// The commanded pose (m, m, rad).
        pose: Pose,
        /// Why the inverse kinematics failed.
        source: Unreachable,
    },
    /// A commanded pose along the path is at a serial singularity while
    /// moving: the feed-forward joint rate is not finite.
    #[error("path crosses a serial singularity at t = {t:.6} s, pose ({x:.6}, {y:.6}, {th:.6}): m = {m:?} m", x = pose.x, y = pose.y, th = pose.theta)]
    PathSingular {
        /// Time along the path (s).
        t: f64,
        /// The commanded pose (m, m, rad).
        pose: Pose,
        /// m_i = l_i·e_i (m) there.
        m: [f64; 3],
    },
}
