//! `kind = "sim_trajectory"`: the simulated mechanism driven along a
//! Cartesian path, next to what the analysis says of that path.

use super::figures::{md_images, written};
use super::{Agreement, Common, Ctx, RunsOn, Shared, Spec, StudyError, StudyOutput, design_tag, files};
use crate::app::format::{Mode, PathDef, TrajectorySettingsDef, TrajectoryStatusDef};
use crate::app::keys::{ANGLE_LIMIT, COORDINATE_LIMIT, Fixed, KeyError, Stiffness, check_list, check_pose, sim_key};
use crate::app::output::{Csv, num, write_json_sorted};
use crate::kinematics::design::{Design, Family};
use crate::kinematics::error::number;
use crate::kinematics::geometry::{Pose, angle_diff, normalised_norm};
use crate::kinematics::mode::WorkingMode;
use crate::plot::{self, Series};
use crate::sim::{
    MassModel, Path, SimError, SimSettings, Trajectory, TrajectorySettings, TrajectoryStatus, drive, preflight,
};
use serde::{Deserialize, Serialize};

/// A straight path.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentKeys {
    /// Start pose `[x, y, theta]`.
    pub from: Fixed<3>,
    /// End pose `[x, y, theta]`.
    pub to: Fixed<3>,
}

/// A circular arc.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CircleKeys {
    /// Centre `[x, y]` (m).
    pub centre: Fixed<2>,
    /// Radius (m).
    pub radius: f64,
    /// Start angle on the circle (rad, default 0).
    #[serde(default)]
    pub start: f64,
    /// Signed swept angle (rad, default 2·pi).
    #[serde(default = "full_turn")]
    pub sweep: f64,
    /// Platform orientation along the arc (rad, default 0).
    #[serde(default)]
    pub theta: f64,
}

fn full_turn() -> f64 {
    2.0 * std::f64::consts::PI
}

/// Mechanism and driving settings: the optional `[study.sim]` table.
/// Unset keys take [`TrajectorySettings::default`]'s.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveKeys {
    /// `"spring"` (default) or `"kinematic"` (ideal actuators).
    pub actuation: Option<crate::app::format::ActuationKey>,
    /// Actuator damping (N·s/m).
    pub c: Option<f64>,
    /// Time step (s).
    pub dt: Option<f64>,
    /// Substeps per step.
    pub substeps: Option<usize>,
    /// PGS iterations per substep.
    pub pgs_iterations: Option<usize>,
    /// Tree / loop-closure split.
    pub topology: Option<crate::app::format::TopologyKey>,
    /// Slider mass (kg).
    pub slider_mass: Option<f64>,
    /// Link mass (kg).
    pub link_mass: Option<f64>,
    /// Platform mass (kg).
    pub platform_mass: Option<f64>,
    /// Duration of each velocity ramp (s).
    pub ramp_time: Option<f64>,
    /// Time held at the end with the targets fixed (s).
    pub hold: Option<f64>,
    /// Record every n-th step.
    pub record_every: Option<usize>,
}

/// `kind = "sim_trajectory"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimTrajectory {
    /// Working mode 1..8 the mechanism is assembled in.
    pub mode: Mode,
    /// A straight path; or `circle`, or `waypoints`.
    #[serde(default)]
    pub segment: Option<SegmentKeys>,
    /// A circular arc at constant orientation.
    #[serde(default)]
    pub circle: Option<CircleKeys>,
    /// Poses `[x, y, theta]` joined by straight segments.
    #[serde(default)]
    pub waypoints: Option<Vec<Fixed<3>>>,
    /// Cruise speed (m/s, default 0.1).
    #[serde(default)]
    pub speed: Option<f64>,
    /// Actuator stiffness (N/m, default 1e4).
    #[serde(default)]
    pub k: Option<Stiffness>,
    /// Mechanism and driving settings.
    #[serde(default)]
    pub sim: DriveKeys,
}

impl SimTrajectory {
    /// The path, if exactly one of `segment`, `circle`, `waypoints` is given.
    pub fn path(&self) -> Option<Path> {
        let pose = |p: Fixed<3>| Pose::new(p[0], p[1], p[2]);
        match (&self.segment, &self.circle, &self.waypoints) {
            (Some(s), None, None) => Some(Path::Segment {
                from: pose(s.from),
                to: pose(s.to),
            }),
            (None, Some(c), None) => Some(Path::Circle {
                centre: c.centre.0,
                radius: c.radius,
                start: c.start,
                sweep: c.sweep,
                theta: c.theta,
            }),
            (None, None, Some(w)) => Some(Path::Waypoints {
                poses: w.iter().map(|&p| pose(p)).collect(),
            }),
            _ => None,
        }
    }

    /// The driving settings.
    pub fn settings(&self) -> TrajectorySettings {
        let d = TrajectorySettings::default();
        let k = &self.sim;
        TrajectorySettings {
            sim: SimSettings {
                topology: k.topology.map_or(d.sim.topology, |t| t.0),
                actuation: k.actuation.map_or(d.sim.actuation, |a| a.0),
                masses: MassModel {
                    slider_mass: k.slider_mass.unwrap_or(d.sim.masses.slider_mass),
                    link_mass: k.link_mass.unwrap_or(d.sim.masses.link_mass),
                    platform_mass: k.platform_mass.unwrap_or(d.sim.masses.platform_mass),
                    ..d.sim.masses
                },
                k: self.k.map_or(d.sim.k, Stiffness::values),
                c: k.c.map_or(d.sim.c, |c| [c; 3]),
                dt: k.dt.unwrap_or(d.sim.dt),
                substeps: k.substeps.unwrap_or(d.sim.substeps),
                pgs_iterations: k.pgs_iterations.unwrap_or(d.sim.pgs_iterations),
                ..d.sim
            },
            speed: self.speed.unwrap_or(d.speed),
            ramp_time: k.ramp_time.unwrap_or(d.ramp_time),
            hold: k.hold.unwrap_or(d.hold),
            record_every: k.record_every.unwrap_or(d.record_every),
            divergence: d.divergence,
        }
    }
}

impl Spec for SimTrajectory {
    const KIND: &'static str = "sim_trajectory";
    const SHARED: Shared = Shared::NONE;
    const RUNS_ON: RunsOn = RunsOn::Any;

    fn validate(&self, _: &Common, design: &Design) -> Result<(), KeyError> {
        super::check_family_modes(design, "mode", [self.mode.0])?;
        if let Some(k) = self.k {
            k.check()?;
        }
        let Some(path) = self.path() else {
            return Err(KeyError::new(
                "segment",
                "expected exactly one of segment = { from = [x, y, theta], to = [x, y, theta] }, circle = { centre = [x, y], radius = R, ... } or waypoints = [[x, y, theta], ...]",
            ));
        };
        let key = match path {
            Path::Segment { .. } => "segment",
            Path::Circle { .. } => "circle",
            Path::Waypoints { .. } => "waypoints",
        };
        match (&self.segment, &self.circle, &self.waypoints) {
            (Some(s), _, _) => {
                check_pose(key, None, &s.from)?;
                check_pose(key, None, &s.to)?;
            }
            (_, Some(c), _) => {
                let lengths_ok = c.centre.iter().all(|v| v.is_finite() && v.abs() <= COORDINATE_LIMIT)
                    && c.radius.is_finite()
                    && c.radius > 0.0
                    && c.radius <= COORDINATE_LIMIT;
                let angles_ok = [c.start, c.sweep, c.theta]
                    .iter()
                    .all(|v| v.is_finite() && v.abs() <= ANGLE_LIMIT);
                if !(lengths_ok && angles_ok) {
                    return Err(KeyError::new(
                        key,
                        format!(
                            "centre {:?}, radius {}, start {}, sweep {}, theta {} (expected a centre within ±{COORDINATE_LIMIT:e} m, a radius in (0, {COORDINATE_LIMIT:e}] m and angles within ±{ANGLE_LIMIT:e} rad)",
                            c.centre.0, c.radius, c.start, c.sweep, c.theta
                        ),
                    ));
                }
            }
            (_, _, Some(w)) => {
                if w.len() < 2 {
                    return Err(KeyError::new(
                        key,
                        format!(
                            "{} {} (expected at least 2 poses to move between)",
                            w.len(),
                            if w.len() == 1 { "entry" } else { "entries" }
                        ),
                    ));
                }
                check_list(key, w.len(), "[x, y, theta]")?;
                for (i, p) in w.iter().enumerate() {
                    check_pose(key, Some(i), p)?;
                }
            }
            _ => {}
        }
        path.check().map_err(|e| KeyError::new(key, e.to_string()))?;
        // Everything the drive checks before its first step: the settings,
        // the step limits and every commanded pose.
        match preflight(design, self.mode.0, &path, &self.settings()) {
            Ok(_) => Ok(()),
            Err(e @ (SimError::PathUnreachable { .. } | SimError::PathSingular { .. } | SimError::BadPath { .. })) => {
                Err(KeyError::new(key, e.to_string()))
            }
            // Too costly with every setting at or below its default cost:
            // the path is what is long.
            Err(SimError::BadSettings {
                field: "path",
                value,
                expected,
            }) => Err(KeyError::new(key, format!("{value} (expected {expected})"))),
            Err(e) => Err(sim_key(e)),
        }
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        let name = &common.name;
        let mut out = files(name, &["csv", "json"]);
        out.extend(files(&format!("{name}_tracking"), &["png", "svg"]));
        out.extend(files(&format!("{name}_forces"), &["png", "svg"]));
        out
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        run(ctx, &common.name, self)
    }
}

/// A number as a JSON file holds it: non-finite values are null, and read
/// back as NaN.
fn as_stored(v: f64) -> f64 {
    if v.is_finite() { v } else { f64::NAN }
}

/// The assembly mode the simulated pose ends in.
#[derive(Serialize)]
struct SimulatedAssembly {
    #[serde(rename = "det_A")]
    det_a: f64,
    distance_to_simulated_pose: f64,
    mode: Mode,
    pose: [f64; 3],
    solution: usize,
}

/// The assembly mode the commanded pose ends in.
#[derive(Serialize)]
struct CommandedAssembly {
    #[serde(rename = "det_A")]
    det_a: f64,
    distance_to_commanded_pose: f64,
    mode: Mode,
    solution: usize,
}

/// The end of a run, matched to the direct kinematics of its joints.
#[derive(Serialize)]
struct FinalState {
    assembly_modes_of_final_rho: usize,
    commanded: [f64; 3],
    commanded_assembly: Option<CommandedAssembly>,
    #[serde(rename = "commanded_det_A")]
    commanded_det_a: Option<f64>,
    legs_at_serial_singularity: Option<Vec<usize>>,
    pose: [f64; 3],
    rho: [f64; 3],
    same_assembly_as_commanded: Option<bool>,
    simulated_assembly: Option<SimulatedAssembly>,
    t: f64,
    tracking_error: f64,
}

/// What the analysis says of the commanded path and what the simulated
/// mechanism did.
#[derive(Serialize)]
struct Assessment {
    #[serde(rename = "commanded_det_A_sign_changes_at_t")]
    commanded_det_a_sign_changes_at_t: Vec<f64>,
    commanded_min_abs_m: f64,
    #[serde(rename = "commanded_min_kappa_K")]
    commanded_min_kappa_k: f64,
    #[serde(rename = "commanded_min_kappa_K_at_t")]
    commanded_min_kappa_k_at_t: f64,
    duration: f64,
    #[serde(rename = "final")]
    final_state: Option<FinalState>,
    max_constraint_violation: f64,
    max_tracking_error: f64,
    message: Option<String>,
    peak_actuator_force: f64,
    #[serde(with = "TrajectoryStatusDef")]
    status: TrajectoryStatus,
    steps: u64,
}

/// `<name>.json` (its keys in alphabetical order, as written).
#[derive(Serialize)]
struct TrajectoryFile<'a> {
    mode: Mode,
    #[serde(with = "PathDef")]
    path: &'a Path,
    result: &'a Assessment,
    #[serde(with = "TrajectorySettingsDef")]
    settings: &'a TrajectorySettings,
}

/// The end state: the simulated pose and the commanded one, each matched to
/// the nearest assembly mode of the final (simulated) joint coordinates.
/// The mechanism stayed on the commanded branch if both match the same
/// solution (or two that coincide, as at a serial singularity, where the
/// direct kinematics has a double root).
fn final_state(design: &Design, mode: WorkingMode, traj: &Trajectory) -> Option<FinalState> {
    let last = traj.rows.last()?;
    let (sim, cmd) = (last.pose, last.commanded);
    let dist =
        |a: Pose, b: Pose| normalised_norm(a.x - b.x, a.y - b.y, angle_diff(a.theta, b.theta), design.char_len());
    let sols = design.direct(last.rho).unwrap_or_default();
    let nearest = |p: Pose| {
        sols.iter()
            .enumerate()
            .min_by(|a, b| dist(a.1.pose, p).total_cmp(&dist(b.1.pose, p)))
            .map(|(i, s)| (i, *s))
    };
    let finite = sim.x.is_finite() && sim.y.is_finite() && sim.theta.is_finite();
    let sim_sol = if finite { nearest(sim) } else { None };
    let cmd_sol = nearest(cmd);
    let cmd_j = design.jacobians_at(cmd, mode);
    let same = match (sim_sol, cmd_sol) {
        (Some((i, a)), Some((j, b))) => Some(i == j || dist(a.pose, b.pose) < 1e-6 * design.scale()),
        _ => None,
    };
    Some(FinalState {
        t: last.t,
        pose: [sim.x, sim.y, sim.theta],
        commanded: [cmd.x, cmd.y, cmd.theta],
        tracking_error: last.tracking_error,
        rho: last.rho,
        assembly_modes_of_final_rho: sols.len(),
        simulated_assembly: sim_sol.as_ref().map(|(i, s)| SimulatedAssembly {
            solution: i + 1,
            pose: [s.pose.x, s.pose.y, s.pose.theta],
            mode: Mode(s.mode),
            det_a: s.det_a,
            distance_to_simulated_pose: dist(s.pose, sim),
        }),
        commanded_assembly: cmd_sol.as_ref().map(|(i, s)| CommandedAssembly {
            solution: i + 1,
            mode: Mode(s.mode),
            det_a: s.det_a,
            distance_to_commanded_pose: dist(s.pose, cmd),
        }),
        commanded_det_a: cmd_j.map(|j| j.det_a()),
        legs_at_serial_singularity: sim_sol.as_ref().map(|(_, s)| {
            (0..3)
                .filter(|&i| s.diag_b[i].abs() < 1e-6 * design.b_scale(i))
                .map(|i| i + 1)
                .collect()
        }),
        same_assembly_as_commanded: same,
    })
}

/// det A and kappa(Kbar) along the commanded poses, the assembly mode the
/// mechanism ends in (found by the direct kinematics of its final joint
/// coordinates), force peaks.
fn assess(design: &Design, mode: WorkingMode, traj: &Trajectory) -> Assessment {
    let mut min_kappa = f64::INFINITY;
    let mut min_kappa_t = f64::NAN;
    let mut det_sign_changes = Vec::new();
    let mut last_det: Option<f64> = None;
    let mut min_m = f64::INFINITY;
    for r in &traj.rows {
        if let Some(j) = design.jacobians_at(r.commanded, mode) {
            let k = j.kappas()[2];
            if k < min_kappa {
                min_kappa = k;
                min_kappa_t = r.t;
            }
            // Sign changes between the last non-zero values.
            let det = j.det_a();
            if det != 0.0 && det.is_finite() {
                if let Some(prev) = last_det
                    && prev.signum() != det.signum()
                {
                    det_sign_changes.push(r.t);
                }
                last_det = Some(det);
            }
            min_m = min_m.min(j.diag_b.iter().fold(f64::INFINITY, |a, m| a.min(m.abs())));
        }
    }
    let peak_force = traj
        .rows
        .iter()
        .flat_map(|r| r.forces.iter().map(|f| f.abs()))
        .filter(|f| f.is_finite())
        .fold(f64::NAN, f64::max);
    Assessment {
        status: traj.status,
        message: traj.message.clone(),
        steps: traj.steps,
        duration: traj.duration,
        max_tracking_error: traj.max_tracking_error,
        max_constraint_violation: traj.max_constraint_violation,
        peak_actuator_force: peak_force,
        commanded_min_kappa_k: min_kappa,
        commanded_min_kappa_k_at_t: min_kappa_t,
        commanded_min_abs_m: min_m,
        commanded_det_a_sign_changes_at_t: det_sign_changes,
        final_state: final_state(design, mode, traj),
    }
}

/// A JSON value's text, `null` when absent.
fn or_null<T: ToString>(v: Option<T>) -> String {
    v.map_or_else(|| "null".into(), |v| v.to_string())
}

/// `<name>.csv`: one row per recorded step (the joint columns are
/// `rho1..3` for a 3-PRR, `q1..3` otherwise, as every per-pose output).
fn rows_csv(traj: &Trajectory, family: Family) -> Csv {
    let mut head = vec![
        "t",
        "x",
        "y",
        "theta",
        "x_cmd",
        "y_cmd",
        "theta_cmd",
        "rho1",
        "rho2",
        "rho3",
        "f1",
        "f2",
        "f3",
        "constraint_violation",
        "tracking_error",
    ];
    if family != Family::Prr {
        head[7..10].copy_from_slice(&["q1", "q2", "q3"]);
    }
    let mut csv = Csv::new(&head);
    for r in &traj.rows {
        let mut cells = vec![num(r.t), num(r.pose.x), num(r.pose.y), num(r.pose.theta)];
        cells.extend([r.commanded.x, r.commanded.y, r.commanded.theta].map(num));
        cells.extend(r.rho.iter().chain(&r.forces).map(|&v| num(v)));
        cells.extend([num(r.constraint_violation), num(r.tracking_error)]);
        csv.row(&cells);
    }
    csv
}

/// The tracking and force figures; returns the first's title.
fn figures(
    ctx: &Ctx,
    name: &str,
    mode: WorkingMode,
    traj: &Trajectory,
    files: &mut Vec<String>,
) -> Result<String, StudyError> {
    let t: Vec<f64> = traj.rows.iter().map(|r| r.t).collect();
    let title = format!("Tracking error, {mode} — {}", design_tag(ctx.design));
    files.extend(written(
        plot::curves_log(
            &[
                Series {
                    name: "|(dx, dy, L·dtheta)| (m)".into(),
                    x: t.clone(),
                    y: traj.rows.iter().map(|r| r.tracking_error).collect(),
                },
                Series {
                    name: "constraint violation (m)".into(),
                    x: t.clone(),
                    y: traj.rows.iter().map(|r| r.constraint_violation).collect(),
                },
            ],
            "t (s)",
            "error (m, log scale)",
            &title,
            &[],
            (false, true),
            &ctx.dir.join(format!("{name}_tracking")),
        ),
        ctx.dir,
    )?);
    if traj.rows.iter().any(|r| r.forces.iter().all(|f| f.is_finite())) {
        let series: Vec<Series> = (0..3)
            .map(|i| Series {
                name: format!("f{}", i + 1),
                x: t.clone(),
                y: traj.rows.iter().map(|r| r.forces[i]).collect(),
            })
            .collect();
        let y_label = format!("actuator force ({})", ctx.design.family().force_unit());
        files.extend(written(
            plot::curves(
                &series,
                "t (s)",
                &y_label,
                &format!("Actuator forces, {mode}"),
                &[],
                &ctx.dir.join(format!("{name}_forces")),
            ),
            ctx.dir,
        )?);
    }
    Ok(title)
}

/// Fewer steps than this cannot follow a path (the ramps alone take more).
const MIN_STEPS: u64 = 10;

/// A simulated pose that never got further from the start than this
/// fraction of the commanded path's reach did not follow it.
const MIN_TRAVEL: f64 = 0.5;

/// Warnings for a run that did not move: a path of zero length, too few
/// steps to follow the path, or a mechanism that stayed behind.
fn stillness(traj: &Trajectory, settings: &TrajectorySettings) -> Vec<String> {
    if traj.length == 0.0 {
        return vec![
            "the path has zero length (its poses coincide, or the arc sweeps 0 rad): the mechanism was not asked to move"
                .into(),
        ];
    }
    let mut out = Vec::new();
    if traj.steps < MIN_STEPS {
        out.push(format!(
            "only {} step(s) of dt = {} s for a path of {} s: too few to follow it (expected at least {MIN_STEPS}: lower sim.dt)",
            traj.steps,
            number(settings.sim.dt),
            number(traj.duration)
        ));
    }
    if traj.travel < MIN_TRAVEL * traj.commanded_reach {
        out.push(format!(
            "the mechanism did not follow the path: it got at most {:.3e} m from the start, where the commanded pose got {:.3e} m (too soft, too heavy or too slow to respond at this speed: raise k, lower the masses or the speed)",
            traj.travel, traj.commanded_reach
        ));
    }
    out
}

fn run(ctx: &Ctx, name: &str, s: &SimTrajectory) -> Result<StudyOutput, StudyError> {
    let mode = s.mode.0;
    let Some(path) = s.path() else {
        return Err(StudyError::Invalid("no path (segment, circle or waypoints)".into()));
    };
    let settings = s.settings();
    ctx.progress.start(name, 1);
    let traj = drive(ctx.design, mode, &path, &settings).map_err(|e| StudyError::Invalid(e.to_string()))?;
    ctx.progress.finish();
    let csv = rows_csv(&traj, ctx.design.family());
    let (csv_name, json_name) = (format!("{name}.csv"), format!("{name}.json"));
    csv.write(&ctx.dir.join(&csv_name))?;
    let assessment = assess(ctx.design, mode, &traj);
    write_json_sorted(
        &ctx.dir.join(&json_name),
        &TrajectoryFile {
            path: &path,
            settings: &settings,
            mode: s.mode,
            result: &assessment,
        },
    )?;
    let mut files = vec![csv_name, json_name];
    let title = figures(ctx, name, mode, &traj, &mut files)?;
    let status = match traj.status {
        TrajectoryStatus::Completed => "completed".to_string(),
        TrajectoryStatus::Diverged => format!("**diverged**: {}", traj.message.clone().unwrap_or_default()),
    };
    let fin = assessment.final_state.as_ref();
    let peak = as_stored(assessment.peak_actuator_force);
    let min_kappa = as_stored(assessment.commanded_min_kappa_k);
    let same = fin.and_then(|f| f.same_assembly_as_commanded);
    let fu = ctx.design.family().force_unit();
    let summary = format!(
        "{}; max tracking error {:.3e} m, max constraint violation {:.3e} m, peak force {:.3e} {}; commanded min kappa(Kbar) {:.3e}",
        if traj.status == TrajectoryStatus::Completed {
            "completed"
        } else {
            "diverged"
        },
        traj.max_tracking_error,
        traj.max_constraint_violation,
        peak,
        fu,
        min_kappa,
    );
    let report = format!(
        "## {name} (sim_trajectory)\n\nThe simulated mechanism driven along the path in {mode} ({} steps, {:.3} s): {status}. Largest tracking error {:.3e} m, largest constraint violation {:.3e} m, peak actuator force {:.3e} {}. Along the commanded path the analysis gives a smallest kappa(Kbar) of {:.3e} and det A changes sign at t = {}. At the end the simulated pose is assembly mode {} of the final joint coordinates (same assembly as commanded: {}).\n\n{}",
        traj.steps,
        traj.duration,
        traj.max_tracking_error,
        traj.max_constraint_violation,
        peak,
        fu,
        min_kappa,
        serde_json::to_string(&assessment.commanded_det_a_sign_changes_at_t).unwrap_or_default(),
        or_null(fin.and_then(|f| f.simulated_assembly.as_ref()).map(|a| a.solution)),
        or_null(same),
        md_images(&files, &title)
    );
    let agreement = vec![Agreement {
        study: name.to_string(),
        what: format!("trajectory tracking, {mode}"),
        range: format!("{:.2} s; commanded kappa(Kbar) ≥ {:.1e}", traj.duration, min_kappa),
        worst: format!(
            "tracking {:.1e} m, constraint {:.1e} m, peak force {:.2e} {}",
            traj.max_tracking_error, traj.max_constraint_violation, peak, fu
        ),
        frontier: match (traj.status, same) {
            (TrajectoryStatus::Diverged, _) => format!("diverged: {}", traj.message.clone().unwrap_or_default()),
            (_, Some(false)) => "ends in another assembly mode than commanded".into(),
            (_, Some(true)) => "completed in the commanded assembly mode".into(),
            (_, None) => "completed; final assembly mode unknown (no direct-kinematics match)".into(),
        },
    }];
    let mut warnings = match traj.status {
        TrajectoryStatus::Diverged => vec![format!(
            "the run diverged: {}",
            traj.message.clone().unwrap_or_default()
        )],
        TrajectoryStatus::Completed => Vec::new(),
    };
    warnings.extend(stillness(&traj, &settings));
    Ok(StudyOutput {
        warnings,
        files,
        summary,
        report,
        agreement,
    })
}
