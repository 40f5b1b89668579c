//! A joint-space drive: the actuator targets follow a path q(u) in joint
//! space, u from 0 to 1 on a minimum-jerk timing law (at rest at both
//! ends), and the simulated platform goes wherever the mechanism takes it.
//! This is how an assembly-mode change is shown in the simulator: the
//! platform is never commanded, only the joints, and which assembly mode it
//! ends in is read from the simulated pose (matched to the direct
//! kinematics by the caller).
//!
//! Targets are sampled as in [`super::drive`] (at `t_n + (N-1)/(2N)·dt`,
//! N substeps, with the velocity feed-forward `dq/du·du/dt`), and det A is
//! evaluated at the simulated pose after every step, so that a sign change
//! cannot hide between recorded rows.

use super::SimError;
use super::model::{Actuation, MAX_SIM_WORK, Mechanism, SimSettings, bad, count_in, in_range};
use super::trajectory::{TrajectoryStatus, divergence};
use crate::kinematics::design::{Design, Family};
use crate::kinematics::geometry::{Pose, angle_diff};
use crate::kinematics::mode::WorkingMode;

/// How a joint-space drive is run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointDriveSettings {
    /// The simulated mechanism.
    pub sim: SimSettings,
    /// Time to go along the path (s).
    pub duration: f64,
    /// Time held at the end of the path, targets fixed (s).
    pub hold: f64,
    /// Record one row every this many steps (and the last).
    pub record_every: usize,
    /// A constraint violation above `divergence·design.scale()` (m) stops
    /// the drive as diverged.
    pub divergence: f64,
}

impl Default for JointDriveSettings {
    /// The default mechanism (1 kHz, k = 1e4, c = 200, physical masses),
    /// 20 s along the path, 0.5 s hold, a row every 10 steps.
    fn default() -> Self {
        JointDriveSettings {
            sim: SimSettings::default(),
            duration: 20.0,
            hold: 0.5,
            record_every: 10,
            divergence: 1e-3,
        }
    }
}

impl JointDriveSettings {
    /// The steps of the drive (path and hold).
    pub fn steps(&self) -> u64 {
        ((self.duration + self.hold) / self.sim.dt - 1e-9).ceil().max(1.0) as u64
    }

    /// Checks every setting and the drive's cost.
    pub fn validate(&self) -> Result<(), SimError> {
        self.sim.validate()?;
        in_range("duration", self.duration, (1e-3, 1e5), "s")?;
        in_range("hold", self.hold, (0.0, 1e5), "s")?;
        in_range("divergence", self.divergence, (1e-9, 1.0), "")?;
        count_in("record_every", self.record_every, (1, 1_000_000))?;
        let work = self.steps() as f64 * self.sim.work_per_step();
        if work > MAX_SIM_WORK {
            return Err(bad(
                "duration",
                format!("{} steps, {work:.2e} solver units", self.steps()),
                &format!(
                    "at most {MAX_SIM_WORK:e} solver units, about an hour of one core: shorten duration or raise sim.dt"
                ),
            ));
        }
        Ok(())
    }
}

/// One recorded step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointRow {
    /// Time (s).
    pub t: f64,
    /// The path parameter of the targets.
    pub u: f64,
    /// Commanded joint coordinates (m or rad).
    pub commanded: [f64; 3],
    /// Simulated joint coordinates.
    pub q: [f64; 3],
    /// Simulated platform pose.
    pub pose: Pose,
    /// det A at the simulated pose (NaN where it cannot be assembled).
    pub det_a: f64,
    /// Actuator forces (N or N·m).
    pub forces: [f64; 3],
    /// Constraint violation (m).
    pub constraint_violation: f64,
}

/// What a joint-space drive did.
#[derive(Debug, Clone, PartialEq)]
pub struct JointDrive {
    /// Completed or diverged.
    pub status: TrajectoryStatus,
    /// Why it diverged.
    pub message: Option<String>,
    /// Recorded rows.
    pub rows: Vec<JointRow>,
    /// The pose the mechanism was built at.
    pub start: Pose,
    /// The simulated pose at the end.
    pub end: Pose,
    /// det A at the start, and its smallest and largest value over every step.
    pub det_a: [f64; 3],
    /// Steps where det A at the simulated pose had the other sign than at
    /// the start (or was not finite).
    pub det_a_sign_flips: u64,
    /// The largest |f_i| over every step (N or N·m).
    pub peak_force: f64,
    /// The largest |q_i - q_cmd,i| over every step (m or rad).
    pub max_joint_error: f64,
    /// The largest constraint violation over every step (m).
    pub max_constraint_violation: f64,
    /// Steps taken.
    pub steps: u64,
}

/// The minimum-jerk timing law: u(tau) and du/dtau.
fn timing(tau: f64) -> (f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    (
        t * t * t * (10.0 - 15.0 * t + 6.0 * t * t),
        30.0 * t * t * (1.0 - t) * (1.0 - t),
    )
}

/// Drives the mechanism of `design`, built at `start` in `mode` (whose
/// inverse kinematics must be `path(0)`), along the joint path `path(u)`.
pub fn drive_joints(
    design: &Design,
    mode: WorkingMode,
    start: Pose,
    path: &dyn Fn(f64) -> [f64; 3],
    s: &JointDriveSettings,
) -> Result<JointDrive, SimError> {
    s.validate()?;
    let mut mech = Mechanism::new(design, start, mode, &s.sim)?;
    let q_start = mech.targets();
    let p0 = path(0.0);
    let tol = 1e-9 * design.scale().max(1.0);
    if (0..3).any(|i| (p0[i] - q_start[i]).abs() > tol) {
        return Err(SimError::BadPath {
            value: format!("path(0) = {p0:?}"),
            expected: format!("the joint coordinates of the start pose, {q_start:?}"),
        });
    }
    let n_steps = s.steps();
    let dt = s.sim.dt;
    let sub = s.sim.substeps as f64;
    let lead = if s.sim.actuation == Actuation::Kinematic {
        1.0
    } else {
        (sub - 1.0) / (2.0 * sub)
    };
    let det_at = |p: Pose| design.jacobians_at(p, mode).map_or(f64::NAN, |j| j.det_a());
    let det0 = det_at(start);
    let limit = s.divergence * design.scale();
    // The feed-forward's central difference spans several steps of a
    // piecewise-linear retiming (`analysis::assembly::retime` interpolates
    // between 4000 to 8000 track steps), so the velocity does not jump at
    // each of them.
    let h = 1e-3;
    let rad = design.family() == Family::Rrr;
    let mut out = JointDrive {
        status: TrajectoryStatus::Completed,
        message: None,
        rows: Vec::with_capacity((n_steps as usize) / s.record_every + 1),
        start,
        end: start,
        det_a: [det0, det0, det0],
        det_a_sign_flips: 0,
        peak_force: 0.0,
        max_joint_error: 0.0,
        max_constraint_violation: 0.0,
        steps: 0,
    };
    for k in 0..n_steps {
        let ts = (k as f64 + lead) * dt;
        let (u, du) = timing(ts / s.duration);
        let q = path(u);
        let qd: [f64; 3] = if du == 0.0 {
            [0.0; 3]
        } else {
            let (a, b) = (path((u - h).max(0.0)), path((u + h).min(1.0)));
            let span = (u + h).min(1.0) - (u - h).max(0.0);
            std::array::from_fn(|i| (b[i] - a[i]) / span * du / s.duration)
        };
        mech.set_targets(q, qd);
        mech.step();
        let t = (k as f64 + 1.0) * dt;
        let pose = mech.pose();
        let viol = mech.constraint_violation();
        let forces = mech.actuator_forces();
        let qs = mech.q();
        let det = det_at(pose);
        let bad_state = !viol.is_finite() || !mech.is_finite();
        // Where the targets are at the end of the step.
        let u_end = timing(t / s.duration).0;
        let target = path(u_end);
        if !bad_state {
            out.max_constraint_violation = out.max_constraint_violation.max(viol);
            out.peak_force = forces.iter().fold(out.peak_force, |m, f| m.max(f.abs()));
            // Angles compared as angles (a 3-RRR's q wraps at ±pi).
            out.max_joint_error = (0..3).fold(out.max_joint_error, |m, i| {
                let gap = if rad {
                    angle_diff(qs[i], target[i])
                } else {
                    qs[i] - target[i]
                };
                m.max(gap.abs())
            });
        }
        if det.is_finite() {
            out.det_a[1] = out.det_a[1].min(det);
            out.det_a[2] = out.det_a[2].max(det);
        }
        if !(det.is_finite() && det.signum() == det0.signum()) {
            out.det_a_sign_flips += 1;
        }
        let stop = bad_state || viol > limit;
        if stop || k + 1 == n_steps || (k + 1) % s.record_every as u64 == 0 {
            out.rows.push(JointRow {
                t,
                u: u_end,
                commanded: target,
                q: qs,
                pose,
                det_a: det,
                forces,
                constraint_violation: viol,
            });
        }
        out.end = pose;
        if stop {
            out.status = TrajectoryStatus::Diverged;
            out.message = Some(divergence(t, k + 1, bad_state, viol, limit));
            break;
        }
    }
    out.steps = mech.steps();
    Ok(out)
}
