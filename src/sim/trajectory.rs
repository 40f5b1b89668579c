//! Driving the simulated mechanism along a Cartesian path.
//!
//! A [`Path`] (straight segment, circular arc, or waypoints) is timed by a
//! rest-to-rest motion law with a cruise `speed` (m/s, along the normalised
//! path length `ds² = dx² + dy² + (L·dθ)²`) and cosine velocity ramps of
//! `ramp_time` seconds (peak acceleration `π·speed / (2·ramp_time)`).
//! Waypoint paths stop at every waypoint (a corner cannot be turned at
//! speed). The commanded pose is converted to actuator targets by the inverse
//! kinematics in the chosen working mode, with the velocity feed-forward
//! `rhodot = K·ẋ_d` (`K = B⁻¹·A`).
//!
//! **When targets are sampled.** rapier applies a motor target unchanged to
//! every substep of a step, and its motor row compares the target with the
//! joint position at the *start* of the substep (`rhs = (q - q_target)·erp/h
//! - v_target`, q not yet integrated). The substeps of step n start at
//! `t_n + (k-1)·h`, k = 1..N, h = dt/N, so the targets of step n are sampled
//! at the mean of those instants, `t_n + (N-1)/(2N)·dt`: the start of the
//! step for one substep, 3/8 of it for four. Measured on a 0.5 m segment
//! cruising at 0.1 m/s (`tests/sim.rs`): sampling at `t_n` with one substep at
//! 1 kHz leaves 1.5e-7 m of cruise error, at `t_n + dt/2` 5.0e-5 m, at
//! `t_{n+1}` 1.0e-4 m (= v·dt). With N > 1 the last substep's motor impulse,
//! which is what rapier reports, carries a lag force `k·v·dt·(N-1)/(2N)` while
//! moving (1.4 N at 240 Hz × 4 substeps, 0.1 m/s, k = 1e4 N/m), so
//! trajectories default to one substep per step. Kinematic sliders reach
//! their target exactly at the end of the step and are sampled at `t_{n+1}`.
//!
//! The whole path is checked before the first step: a commanded pose that
//! cannot be assembled, or whose feed-forward rate is not finite (a serial
//! singularity on the path), is an error naming the time and the pose.
//! While running, a non-finite state or a constraint violation above
//! `divergence·design.scale()` stops the run with a `Diverged` status and the
//! rows recorded so far.

use super::SimError;
use super::model::{Actuation, MAX_SIM_WORK, Mechanism, SUBSTEP_WORK, SimSettings, bad, count_in, in_range};
use crate::kinematics::design::Design;
use crate::kinematics::geometry::{Pose, normalised_norm};
use crate::kinematics::jacobian::Jacobians;
use crate::kinematics::mode::WorkingMode;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// A Cartesian path of the platform (m, m, rad).
#[derive(Debug, Clone, PartialEq)]
pub enum Path {
    /// Straight line in (x, y, theta) from one pose to another.
    Segment {
        /// Start pose.
        from: Pose,
        /// End pose.
        to: Pose,
    },
    /// Circular arc of P at constant orientation:
    /// `P(φ) = centre + radius·(cos φ, sin φ)`, φ from `start` to `start + sweep`.
    Circle {
        /// Centre (m).
        centre: [f64; 2],
        /// Radius (m), > 0.
        radius: f64,
        /// Start angle φ0 (rad).
        start: f64,
        /// Signed swept angle (rad); positive is counter-clockwise.
        sweep: f64,
        /// Platform orientation (rad), constant along the arc.
        theta: f64,
    },
    /// Straight segments through the poses, stopping at each one.
    Waypoints {
        /// At least two poses.
        poses: Vec<Pose>,
    },
}

/// How a path is driven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySettings {
    /// The simulated mechanism.
    pub sim: SimSettings,
    /// Cruise speed along the normalised path (m/s).
    pub speed: f64,
    /// Duration of each velocity ramp (s).
    pub ramp_time: f64,
    /// Time held at the end of the path, targets fixed (s).
    pub hold: f64,
    /// Record every n-th step (the last step is always recorded).
    pub record_every: usize,
    /// A constraint violation above `divergence·design.scale()` (m) stops
    /// the run as diverged.
    pub divergence: f64,
}

impl TrajectorySettings {
    /// Checks the mechanism settings and the driving ones against their
    /// stated ranges.
    pub fn validate(&self) -> Result<(), SimError> {
        self.sim.validate()?;
        in_range("speed", self.speed, (1e-9, 1e3), "m/s")?;
        in_range("ramp_time", self.ramp_time, (1e-6, 1e4), "s")?;
        in_range("hold", self.hold, (0.0, 1e6), "s")?;
        in_range("divergence", self.divergence, (1e-9, 1.0), "")?;
        count_in("record_every", self.record_every, (1, 1_000_000))
    }
}

impl Default for TrajectorySettings {
    /// Default mechanism, 0.1 m/s, 0.5 s ramps (peak 0.31 m/s²), no hold,
    /// every step recorded.
    fn default() -> Self {
        TrajectorySettings {
            sim: SimSettings::default(),
            speed: 0.1,
            ramp_time: 0.5,
            hold: 0.0,
            record_every: 1,
            divergence: 1e-3,
        }
    }
}

/// One recorded step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryRow {
    /// Time at the end of the step (s).
    pub t: f64,
    /// Simulated platform pose (m, m, rad; theta continuous).
    pub pose: Pose,
    /// Commanded pose at `t`.
    pub commanded: Pose,
    /// Joint coordinates rho_1..3 (m).
    pub rho: [f64; 3],
    /// Actuator forces f_1..3 (N); NaN with kinematic actuators.
    pub forces: [f64; 3],
    /// Largest closure-constraint violation (m), see
    /// [`Mechanism::constraint_violation`].
    pub constraint_violation: f64,
    /// `|(dx, dy, L·dθ)|` between simulated and commanded pose (m).
    pub tracking_error: f64,
}

/// Outcome of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryStatus {
    /// The whole path (and the hold) was simulated.
    Completed,
    /// The run was stopped; see `message`.
    Diverged,
}

/// A simulated run along a path.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Outcome.
    pub status: TrajectoryStatus,
    /// Why the run stopped early, if it did.
    pub message: Option<String>,
    /// Recorded steps.
    pub rows: Vec<TrajectoryRow>,
    /// Steps simulated.
    pub steps: u64,
    /// Path duration without the hold (s).
    pub duration: f64,
    /// Largest tracking error over every simulated step (m).
    pub max_tracking_error: f64,
    /// Largest constraint violation over every simulated step (m).
    pub max_constraint_violation: f64,
    /// Normalised length of the path (m; 0 for a path that does not move).
    pub length: f64,
    /// Largest normalised distance of the commanded pose from the start,
    /// over every simulated step (m).
    pub commanded_reach: f64,
    /// Largest normalised distance of the simulated pose from the start,
    /// over every simulated step with a finite state (m): much less than
    /// `commanded_reach` means the mechanism did not follow.
    pub travel: f64,
}

/// Bytes of one recorded row in the CSV at most: 15 numbers of at most 24
/// characters (the longest shortest-round-trip f64) and their separators.
pub const ROW_BYTES: u64 = 15 * 25;
/// Most rows one run may record: a CSV of at most 375 MB
/// ([`ROW_BYTES`] each), as many points per plotted curve, and 120 B of
/// memory per row. The steps are bounded by the solver work
/// ([`super::MAX_SIM_WORK`], the bound probes share).
pub const MAX_ROWS: u64 = 1_000_000;

/// One rest-to-rest piece: a straight segment or an arc.
#[derive(Debug, Clone, Copy)]
enum Piece {
    Line {
        from: Pose,
        to: Pose,
    },
    Arc {
        centre: [f64; 2],
        radius: f64,
        start: f64,
        sweep: f64,
        theta: f64,
    },
}

impl Piece {
    /// Normalised length (m).
    fn length(&self, cl: f64) -> f64 {
        match *self {
            Piece::Line { from, to } => normalised_norm(to.x - from.x, to.y - from.y, to.theta - from.theta, cl),
            Piece::Arc { radius, sweep, .. } => radius * sweep.abs(),
        }
    }

    /// Pose and d(pose)/du at the fraction u in [0, 1] of the piece.
    fn at(&self, u: f64) -> (Pose, Vector3<f64>) {
        match *self {
            Piece::Line { from, to } => {
                let d = Vector3::new(to.x - from.x, to.y - from.y, to.theta - from.theta);
                (Pose::new(from.x + u * d.x, from.y + u * d.y, from.theta + u * d.z), d)
            }
            Piece::Arc {
                centre,
                radius,
                start,
                sweep,
                theta,
            } => {
                let (s, c) = (start + u * sweep).sin_cos();
                (
                    Pose::new(centre[0] + radius * c, centre[1] + radius * s, theta),
                    Vector3::new(-radius * s * sweep, radius * c * sweep, 0.0),
                )
            }
        }
    }
}

/// A timed piece: starts at `t0`, cruise speed `v`, ramps of `tr`.
#[derive(Debug, Clone, Copy)]
struct Timed {
    piece: Piece,
    t0: f64,
    length: f64,
    v: f64,
    tr: f64,
    duration: f64,
}

impl Timed {
    fn new(piece: Piece, t0: f64, cl: f64, speed: f64, ramp: f64) -> Timed {
        let length = piece.length(cl);
        // Each ramp covers v·tr/2; without room to cruise, slow down.
        let v = speed.min(length / ramp);
        let duration = if length == 0.0 { 0.0 } else { length / v + ramp };
        Timed {
            piece,
            t0,
            length,
            v,
            tr: ramp,
            duration,
        }
    }

    /// Distance travelled and speed (m, m/s) at time `t` since the start.
    fn law(&self, t: f64) -> (f64, f64) {
        let (v, tr, big_t) = (self.v, self.tr, self.duration);
        if self.length == 0.0 || t <= 0.0 {
            return (0.0, 0.0);
        }
        if t >= big_t {
            return (self.length, 0.0);
        }
        // Ramp up: v(t) = v·(1 - cos(πt/tr))/2; ramp down mirrors it.
        let ramp_s = |t: f64| v * (t / 2.0 - tr / (2.0 * PI) * (PI * t / tr).sin());
        let ramp_v = |t: f64| v * (1.0 - (PI * t / tr).cos()) / 2.0;
        if t < tr {
            (ramp_s(t), ramp_v(t))
        } else if t <= big_t - tr {
            (v * tr / 2.0 + v * (t - tr), v)
        } else {
            let left = big_t - t;
            (self.length - ramp_s(left), ramp_v(left))
        }
    }

    /// Commanded pose and twist at absolute time `t`.
    fn command(&self, t: f64) -> (Pose, Vector3<f64>) {
        let (s, sd) = self.law(t - self.t0);
        let u = if self.length == 0.0 { 0.0 } else { s / self.length };
        let (pose, dpdu) = self.piece.at(u);
        let rate = if self.length == 0.0 { 0.0 } else { sd / self.length };
        (pose, dpdu * rate)
    }
}

/// The timed pieces of a path, or why the path is refused.
impl Path {
    /// Checks that the path can be timed: finite poses, a positive radius,
    /// at least two waypoints.
    pub fn check(&self) -> Result<(), SimError> {
        let bad = |value: String, expected: &str| {
            Err(SimError::BadPath {
                value,
                expected: expected.into(),
            })
        };
        let finite = |p: &Pose| p.x.is_finite() && p.y.is_finite() && p.theta.is_finite();
        match self {
            Path::Segment { from, to } if !finite(from) || !finite(to) => {
                bad(format!("segment {from:?} -> {to:?}"), "finite poses")
            }
            Path::Circle {
                centre,
                radius,
                start,
                sweep,
                theta,
            } if !centre.iter().chain([start, sweep, theta]).all(|v| v.is_finite())
                || !radius.is_finite()
                || *radius <= 0.0 =>
            {
                bad(
                    format!("circle centre {centre:?}, radius {radius}, start {start}, sweep {sweep}, theta {theta}"),
                    "finite numbers and a radius > 0 (m)",
                )
            }
            Path::Waypoints { poses } if poses.len() < 2 || !poses.iter().all(finite) => {
                bad(format!("{} waypoints", poses.len()), "at least two finite poses")
            }
            _ => Ok(()),
        }
    }
}

fn plan(path: &Path, design: &Design, speed: f64, ramp: f64) -> Result<Vec<Timed>, SimError> {
    path.check()?;
    let cl = design.char_len();
    let pieces: Vec<Piece> = match path {
        Path::Segment { from, to } => vec![Piece::Line { from: *from, to: *to }],
        Path::Circle {
            centre,
            radius,
            start,
            sweep,
            theta,
        } => vec![Piece::Arc {
            centre: *centre,
            radius: *radius,
            start: *start,
            sweep: *sweep,
            theta: *theta,
        }],
        Path::Waypoints { poses } => poses.windows(2).map(|w| Piece::Line { from: w[0], to: w[1] }).collect(),
    };
    let mut t0 = 0.0;
    let mut timed = Vec::with_capacity(pieces.len());
    for p in pieces {
        let tp = Timed::new(p, t0, cl, speed, ramp);
        t0 += tp.duration;
        timed.push(tp);
    }
    Ok(timed)
}

/// The commanded pose and twist at time `t` (clamped to the path).
fn command(plan: &[Timed], t: f64) -> (Pose, Vector3<f64>) {
    let piece = plan
        .iter()
        .rev()
        .find(|p| t >= p.t0 && p.duration > 0.0)
        .or_else(|| plan.first())
        .expect("a plan has at least one piece");
    piece.command(t)
}

fn normalised_distance(a: Pose, b: Pose, cl: f64) -> f64 {
    normalised_norm(a.x - b.x, a.y - b.y, a.theta - b.theta, cl)
}

/// A path timed and checked for driving: every commanded pose can be
/// assembled and has a finite feed-forward, and the run fits the limits.
struct Plan<'a> {
    design: &'a Design,
    mode: WorkingMode,
    timed: Vec<Timed>,
    n_steps: u64,
    duration: f64,
    /// Targets of step k are sampled at `(k + lead)·dt`.
    lead: f64,
    dt: f64,
}

impl Plan<'_> {
    /// The actuator targets of step `k`: positions and rates.
    fn target(&self, k: u64) -> Result<([f64; 3], [f64; 3]), SimError> {
        let t = (k as f64 + self.lead) * self.dt;
        let (pose, twist) = command(&self.timed, t);
        let q = self
            .design
            .inverse(pose, self.mode)
            .map_err(|source| SimError::PathUnreachable { t, pose, source })?;
        let rho_dot = if twist.iter().all(|v| *v == 0.0) {
            [0.0; 3]
        } else {
            match Jacobians::new(&q, self.design.char_len()).k_matrix().map(|k| k * twist) {
                Some(r) if r.iter().all(|v| v.is_finite()) => [r[0], r[1], r[2]],
                _ => return Err(SimError::PathSingular { t, pose, m: q.diag_b }),
            }
        };
        Ok((q.q, rho_dot))
    }
}

/// Times `path` and checks everything [`drive`] checks before simulating:
/// the settings, the path, the step and row limits, and every commanded
/// pose (assembled, finite feed-forward). Returns the number of steps.
pub fn preflight(
    design: &Design,
    mode: WorkingMode,
    path: &Path,
    settings: &TrajectorySettings,
) -> Result<u64, SimError> {
    super::model::check_family(design, &settings.sim)?;
    Ok(prepare(design, mode, path, settings)?.n_steps)
}

/// The setting that makes a run too costly: the one furthest from its
/// default in the costly direction (a setting at its default was not
/// given), or `path` when every setting is at or below its default cost.
fn work_lever(s: &TrajectorySettings, duration: f64) -> &'static str {
    let d = TrajectorySettings::default();
    let ratios = [
        ("speed", d.speed / s.speed),
        ("dt", d.sim.dt / s.sim.dt),
        ("hold", (duration + s.hold) / (duration + d.hold).max(f64::MIN_POSITIVE)),
        ("substeps", s.sim.substeps as f64 / d.sim.substeps as f64),
        (
            "pgs_iterations",
            (s.sim.pgs_iterations as f64 + SUBSTEP_WORK) / (d.sim.pgs_iterations as f64 + SUBSTEP_WORK),
        ),
    ];
    ratios
        .iter()
        .filter(|(_, r)| *r > 1.0)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or("path", |(f, _)| f)
}

fn prepare<'a>(
    design: &'a Design,
    mode: WorkingMode,
    path: &Path,
    settings: &TrajectorySettings,
) -> Result<Plan<'a>, SimError> {
    settings.validate()?;
    let s = settings;
    let timed = plan(path, design, s.speed, s.ramp_time)?;
    let duration: f64 = timed.iter().map(|p| p.duration).sum();
    let dt = s.sim.dt;
    let n_steps = ((duration + s.hold) / dt - 1e-9).ceil().max(1.0) as u64;
    let per_step = s.sim.work_per_step();
    let work = n_steps as f64 * per_step;
    if work > MAX_SIM_WORK {
        return Err(bad(
            work_lever(s, duration),
            format!("{n_steps} steps of {per_step} solver units each, {work:.2e} units"),
            &format!(
                "at most {MAX_SIM_WORK:e} solver units, about an hour of one core: raise speed or sim.dt, or lower sim.hold, sim.substeps or sim.pgs_iterations, or drive a shorter path"
            ),
        ));
    }
    let every = s.record_every as u64;
    let rows = n_steps.div_ceil(every);
    if rows > MAX_ROWS {
        return Err(bad(
            "record_every",
            format!("{every} ({n_steps} steps, {rows} recorded rows)"),
            &format!(
                "at least {} for at most {MAX_ROWS} recorded rows (a CSV of at most {} MB)",
                n_steps.div_ceil(MAX_ROWS),
                MAX_ROWS * ROW_BYTES / 1_000_000
            ),
        ));
    }
    let kinematic = s.sim.actuation == Actuation::Kinematic;
    let sub = s.sim.substeps as f64;
    let plan = Plan {
        design,
        mode,
        timed,
        n_steps,
        duration,
        lead: if kinematic { 1.0 } else { (sub - 1.0) / (2.0 * sub) },
        dt,
    };
    for k in 0..n_steps {
        plan.target(k)?;
    }
    Ok(plan)
}

/// Why a drive stopped at step `step` (time `t`): a non-finite state, or a
/// constraint violation `viol` beyond `limit` (m).
pub(super) fn divergence(t: f64, step: u64, bad_state: bool, viol: f64, limit: f64) -> String {
    if bad_state {
        format!("diverged at t = {t:.6} s (step {step}): the state became non-finite")
    } else {
        format!("diverged at t = {t:.6} s (step {step}): constraint violation {viol:.3e} m exceeds {limit:.3e} m")
    }
}

/// Drives the mechanism of `design`, assembled in `mode` at the start of
/// `path`, along the path (see the module docs).
///
/// Errors: refused settings or path, or a commanded pose along the path that
/// is unreachable or has no finite feed-forward (checked before simulating,
/// by [`preflight`]). A run that blows up is not an error: it comes back
/// with status [`TrajectoryStatus::Diverged`] and the rows recorded so far.
pub fn drive(
    design: &Design,
    mode: WorkingMode,
    path: &Path,
    settings: &TrajectorySettings,
) -> Result<Trajectory, SimError> {
    let plan = prepare(design, mode, path, settings)?;
    let s = settings;
    let (timed, n_steps, duration, dt) = (&plan.timed, plan.n_steps, plan.duration, plan.dt);
    let cl = design.char_len();
    let (start, _) = command(timed, 0.0);
    let mut mech = Mechanism::new(design, start, mode, &s.sim)?;
    let limit = s.divergence * design.scale();
    let mut rows = Vec::with_capacity((n_steps as usize) / s.record_every + 1);
    let mut max_err: f64 = 0.0;
    let mut max_viol: f64 = 0.0;
    let (mut reach, mut travel): (f64, f64) = (0.0, 0.0);
    let mut status = TrajectoryStatus::Completed;
    let mut message = None;
    for k in 0..n_steps {
        let (rho, rho_dot) = plan.target(k)?;
        mech.set_targets(rho, rho_dot);
        mech.step();
        let t = (k as f64 + 1.0) * dt;
        let pose = mech.pose();
        let (commanded, _) = command(timed, t);
        let viol = mech.constraint_violation();
        let err = normalised_distance(pose, commanded, cl);
        let bad_state = !viol.is_finite() || !err.is_finite() || !mech.is_finite();
        reach = reach.max(normalised_distance(commanded, start, cl));
        if !bad_state {
            max_err = max_err.max(err);
            max_viol = max_viol.max(viol);
            travel = travel.max(normalised_distance(pose, start, cl));
        }
        let last = k + 1 == n_steps;
        let stop = bad_state || viol > limit;
        if stop || last || (k + 1) % s.record_every as u64 == 0 {
            rows.push(TrajectoryRow {
                t,
                pose,
                commanded,
                rho: mech.q(),
                forces: mech.actuator_forces(),
                constraint_violation: viol,
                tracking_error: err,
            });
        }
        if stop {
            status = TrajectoryStatus::Diverged;
            message = Some(divergence(t, k + 1, bad_state, viol, limit));
            break;
        }
    }
    Ok(Trajectory {
        status,
        message,
        rows,
        steps: mech.steps(),
        duration,
        max_tracking_error: max_err,
        max_constraint_violation: max_viol,
        length: timed.iter().map(|p| p.length).sum(),
        commanded_reach: reach,
        travel,
    })
}
