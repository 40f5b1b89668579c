//! `kind = "assembly_mode_change"`: a cuspidal 3-RPR taken from one assembly
//! mode to another without crossing a parallel singularity, in the
//! simulator. The analysis finds the cusps of the singular curve in the
//! slice q_1 fixed (`analysis::assembly::cusps`), follows each joint-space
//! loop by continuation (`track`), and times the drive by the motion it
//! predicts (`retime`); the rapier model is then driven along each loop by
//! its joints alone (`sim::drive_joints`), and the assembly mode it ends in
//! is read from the simulated pose, matched to the direct kinematics of the
//! joint coordinates the loop returns to.

use super::figures::{md_images, written};
use super::{Agreement, Common, Ctx, RunsOn, Shared, Spec, StudyError, StudyOutput, files};
use crate::analysis::assembly::{Cusp, cusps, retime, singular_curve, track};
use crate::app::keys::{ANGLE_LIMIT, COORDINATE_LIMIT, Fixed, KeyError, Stiffness, check_joints, check_list};
use crate::app::output::{Csv, num, write_json_sorted};
use crate::kinematics::design::Design;
use crate::kinematics::geometry::{Pose, angle_diff, normalised_norm};
use crate::kinematics::mode::WorkingMode;
use crate::plot::{self, Series};
use crate::sim::{
    JointDrive, JointDriveSettings, MAX_ROWS, MAX_SIM_WORK, SimError, SimSettings, TrajectoryStatus, drive_joints,
};

/// The most loops one study drives.
const MAX_LOOPS: usize = 20;
use serde::{Deserialize, Serialize};

/// One joint-space loop: a circle in (q_2, q_3), q_1 fixed, through the
/// start, counter-clockwise about `centre`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopKeys {
    /// Centre `[q_2, q_3]` (m).
    pub centre: Fixed<2>,
}

/// `kind = "assembly_mode_change"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssemblyModeChange {
    /// Start and end of every loop, `[q_1, q_2, q_3]` (m).
    pub start: Fixed<3>,
    /// The start's assembly mode: the direct-kinematics solution at `start`
    /// whose orientation is nearest to this (rad).
    pub start_theta: f64,
    /// The loops driven, one after the other, each from the start.
    pub loops: Vec<LoopKeys>,
    /// Time along each loop (s, default 20).
    #[serde(default)]
    pub duration: Option<f64>,
    /// Time held at the end of each loop (s, default 0.5).
    #[serde(default)]
    pub hold: Option<f64>,
    /// Continuation steps along each loop (default 8000).
    #[serde(default)]
    pub track_steps: Option<usize>,
    /// Grid of the cusp search and of the singular curve (default 360).
    #[serde(default)]
    pub cusp_grid: Option<usize>,
    /// Actuator stiffness (N/m, default 1e4).
    #[serde(default)]
    pub k: Option<Stiffness>,
    /// Simulator time step (s, default 1e-3).
    #[serde(default)]
    pub dt: Option<f64>,
}

impl AssemblyModeChange {
    fn settings(&self) -> JointDriveSettings {
        let d = JointDriveSettings::default();
        JointDriveSettings {
            sim: SimSettings {
                k: self.k.map_or(d.sim.k, Stiffness::values),
                dt: self.dt.unwrap_or(d.sim.dt),
                ..d.sim
            },
            duration: self.duration.unwrap_or(d.duration),
            hold: self.hold.unwrap_or(d.hold),
            ..d
        }
    }

    fn track_steps(&self) -> usize {
        self.track_steps.unwrap_or(8000)
    }

    fn cusp_grid(&self) -> usize {
        self.cusp_grid.unwrap_or(360)
    }

    /// Loop `i` as a function of u in [0, 1].
    fn circle(&self, i: usize) -> impl Fn(f64) -> [f64; 3] + use<> {
        let s = self.start.0;
        let c = self.loops[i].centre.0;
        let (dx, dy) = (s[1] - c[0], s[2] - c[1]);
        let (r, t0) = ((dx * dx + dy * dy).sqrt(), dy.atan2(dx));
        move |u: f64| {
            let t = t0 + 2.0 * std::f64::consts::PI * u;
            [s[0], c[0] + r * t.cos(), c[1] + r * t.sin()]
        }
    }
}

impl Spec for AssemblyModeChange {
    const KIND: &'static str = "assembly_mode_change";
    const SHARED: Shared = Shared::NONE;
    const RUNS_ON: RunsOn = RunsOn::Rpr;

    fn validate(&self, _: &Common, design: &Design) -> Result<(), KeyError> {
        check_joints("start", None, &self.start, design.family())?;
        if !(self.start_theta.is_finite() && self.start_theta.abs() <= ANGLE_LIMIT) {
            return Err(KeyError::new(
                "start_theta",
                format!("{} (expected an angle within ±{ANGLE_LIMIT:e} rad)", self.start_theta),
            ));
        }
        check_list("loops", self.loops.len(), "{ centre = [q_2, q_3] }")?;
        if self.loops.len() > MAX_LOOPS {
            return Err(KeyError::new(
                "loops",
                format!("{} loops (expected at most {MAX_LOOPS})", self.loops.len()),
            ));
        }
        for (i, l) in self.loops.iter().enumerate() {
            let c = l.centre.0;
            let r = (self.start[1] - c[0]).hypot(self.start[2] - c[1]);
            let inside = c.iter().all(|v| v.is_finite() && v.abs() <= COORDINATE_LIMIT) && r <= COORDINATE_LIMIT;
            if !(inside && r > 1e-9 * design.scale()) {
                return Err(KeyError::new(
                    "loops",
                    format!(
                        "loop {}: centre {c:?} (expected a centre within ±{COORDINATE_LIMIT:e} m, away from the start's (q_2, q_3), which the circle goes through)",
                        i + 1
                    ),
                ));
            }
            // The circle must stay inside the strokes (the simulator has no
            // stroke limits, the analysis does).
            let path = self.circle(i);
            for k in 0..720 {
                let q = path(k as f64 / 720.0);
                for (leg, &qj) in q.iter().enumerate() {
                    if let Err(e) = design.check_stroke(leg, qj) {
                        return Err(KeyError::new(
                            "loops",
                            format!(
                                "loop {}: leaves a stroke ({e}; expected a circle inside every leg's stroke)",
                                i + 1
                            ),
                        ));
                    }
                }
            }
        }
        if let Some(k) = self.k {
            k.check()?;
        }
        for (key, n, lo, hi) in [
            ("track_steps", self.track_steps(), 100, 100_000),
            ("cusp_grid", self.cusp_grid(), 16, 1000),
        ] {
            if !(lo..=hi).contains(&n) {
                return Err(KeyError::new(key, format!("{n} (expected {lo}..{hi})")));
            }
        }
        let s = self.settings();
        // The keys of this study are the settings' names; none sits in a
        // `sim` table here.
        s.validate().map_err(|e| match e {
            SimError::BadSettings { field, value, expected } => {
                KeyError::new(field, format!("{value} (expected {expected})"))
            }
            other => KeyError::new("k", other.to_string()),
        })?;
        // The whole study's solver work and rows, not one loop's.
        let steps = s.steps() * self.loops.len() as u64;
        let work = steps as f64 * s.sim.work_per_step();
        if work > MAX_SIM_WORK || steps / s.record_every as u64 > MAX_ROWS {
            return Err(KeyError::new(
                "duration",
                format!(
                    "{} loops of {} steps, {work:.2e} solver units and {} rows (expected at most {MAX_SIM_WORK:e} units, about an hour of one core, and {MAX_ROWS} rows: shorten duration or hold, raise dt, or drive fewer loops)",
                    self.loops.len(),
                    s.steps(),
                    steps / s.record_every as u64
                ),
            ));
        }
        match design.direct(self.start.0) {
            Ok(s) if !s.is_empty() => Ok(()),
            Ok(_) => Err(KeyError::new(
                "start",
                format!(
                    "{:?}: no assembly mode (expected joint coordinates the platform can close on)",
                    self.start.0
                ),
            )),
            Err(e) => Err(KeyError::new("start", e.to_string())),
        }
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        let name = &common.name;
        let mut out = files(name, &["csv", "json"]);
        out.extend(files(&format!("{name}_joint_space"), &["png", "svg"]));
        out.extend(files(&format!("{name}_platform"), &["png", "svg"]));
        out
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        run(ctx, &common.name, self)
    }
}

#[derive(Serialize)]
struct CuspOut {
    q: [f64; 3],
    pose: [f64; 3],
    residual: [f64; 2],
}

#[derive(Serialize)]
struct LoopOut {
    centre: [f64; 2],
    radius: f64,
    encircles_cusps: Vec<usize>,
    /// The continuation: where it ends, among the DK solutions of `start`.
    analytic_end_solution: Option<usize>,
    analytic_min_abs_det_a: f64,
    status: String,
    message: Option<String>,
    start_solution: usize,
    end_solution: Option<usize>,
    end_pose: [f64; 3],
    end_distance_to_solution: f64,
    changed_assembly_mode: Option<bool>,
    #[serde(rename = "det_A")]
    det_a: [f64; 3],
    det_a_sign_flips: u64,
    min_abs_det_a: f64,
    peak_force: f64,
    max_joint_error: f64,
    max_constraint_violation: f64,
    steps: u64,
}

fn pose3(p: Pose) -> [f64; 3] {
    [p.x, p.y, p.theta]
}

fn run(ctx: &Ctx, name: &str, s: &AssemblyModeChange) -> Result<StudyOutput, StudyError> {
    let design = ctx.design;
    let mode = WorkingMode::ALL[0];
    let start_q = s.start.0;
    let settings = s.settings();
    let sols = design.direct(start_q).map_err(|e| StudyError::Invalid(e.to_string()))?;
    let dist =
        |a: Pose, b: Pose| normalised_norm(a.x - b.x, a.y - b.y, angle_diff(a.theta, b.theta), design.char_len());
    let nearest = |p: Pose| -> Option<(usize, f64)> {
        sols.iter()
            .enumerate()
            .map(|(i, sol)| (i, dist(sol.pose, p)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    };
    let start_idx = sols
        .iter()
        .enumerate()
        .min_by(|a, b| {
            angle_diff(a.1.pose.theta, s.start_theta)
                .abs()
                .total_cmp(&angle_diff(b.1.pose.theta, s.start_theta).abs())
        })
        .map(|(i, _)| i)
        .ok_or_else(|| StudyError::Invalid("no assembly mode at start".into()))?;
    let start = sols[start_idx].pose;
    ctx.progress.start(name, s.loops.len() as u64 + 1);
    let found: Vec<Cusp> = cusps(design, start_q[0], s.cusp_grid()).unwrap_or_default();
    let curve = singular_curve(design, start_q[0], s.cusp_grid()).unwrap_or_default();
    ctx.progress.advance(1);

    let mut csv = Csv::new(&[
        "loop",
        "t",
        "u",
        "q1_cmd",
        "q2_cmd",
        "q3_cmd",
        "q1",
        "q2",
        "q3",
        "x",
        "y",
        "theta",
        "det_A",
        "f1",
        "f2",
        "f3",
        "constraint_violation",
    ]);
    let mut loops = Vec::new();
    let mut runs: Vec<JointDrive> = Vec::new();
    let mut warnings = Vec::new();
    for i in 0..s.loops.len() {
        let path = s.circle(i);
        let c = s.loops[i].centre.0;
        let radius = (start_q[1] - c[0]).hypot(start_q[2] - c[1]);
        let inside: Vec<usize> = found
            .iter()
            .enumerate()
            .filter(|(_, k)| (k.q[1] - c[0]).hypot(k.q[2] - c[1]) < radius)
            .map(|(j, _)| j + 1)
            .collect();
        let tr = track(design, mode, start, &path, s.track_steps());
        type Timing = Box<dyn Fn(f64) -> f64>;
        let (timed_u, analytic_end, analytic_min): (Timing, Option<usize>, f64) = match &tr {
            Ok(t) => {
                let end = *t.poses.last().unwrap_or(&start);
                (
                    Box::new(retime(t, &path, design.char_len())),
                    nearest(end)
                        .filter(|(_, d)| *d < 1e-6 * design.scale())
                        .map(|(k, _)| k + 1),
                    t.min_abs_det(),
                )
            }
            Err(e) => {
                warnings.push(format!(
                    "loop {}: {e}; driven uniformly in u instead (the simulator may whip or jump there)",
                    i + 1
                ));
                (Box::new(|u: f64| u), None, f64::NAN)
            }
        };
        let timed = |sigma: f64| path(timed_u(sigma));
        let run =
            drive_joints(design, mode, start, &timed, &settings).map_err(|e| StudyError::Invalid(e.to_string()))?;
        for r in &run.rows {
            let mut cells = vec![(i + 1).to_string(), num(r.t), num(r.u)];
            cells.extend(r.commanded.iter().chain(&r.q).map(|&v| num(v)));
            cells.extend([num(r.pose.x), num(r.pose.y), num(r.pose.theta), num(r.det_a)]);
            cells.extend(r.forces.iter().map(|&v| num(v)));
            cells.push(num(r.constraint_violation));
            csv.row(&cells);
        }
        let end = nearest(run.end);
        let completed = run.status == TrajectoryStatus::Completed;
        // A diverged loop ends nowhere: no assembly mode is read off it.
        let matched = end.filter(|(_, d)| completed && *d < 1e-3 * design.scale());
        if !completed {
            warnings.push(format!(
                "loop {}: the simulation diverged ({}); no assembly mode is read from it",
                i + 1,
                run.message.clone().unwrap_or_default()
            ));
        } else if matched.is_none() {
            warnings.push(format!(
                "loop {}: the simulated end pose is {:.3e} m from every assembly mode of the start (not settled?)",
                i + 1,
                end.map_or(f64::NAN, |e| e.1)
            ));
        }
        if run.det_a_sign_flips > 0 {
            warnings.push(format!(
                "loop {}: det A at the simulated pose had the other sign at {} steps: the loop crossed a parallel singularity (or left the reach)",
                i + 1,
                run.det_a_sign_flips
            ));
        }
        let min_abs = run.det_a[1].abs().min(run.det_a[2].abs());
        let min_abs = if run.det_a[1].signum() != run.det_a[2].signum() {
            0.0
        } else {
            min_abs
        };
        loops.push(LoopOut {
            centre: c,
            radius,
            encircles_cusps: inside,
            analytic_end_solution: analytic_end,
            analytic_min_abs_det_a: analytic_min,
            status: format!("{:?}", run.status).to_lowercase(),
            message: run.message.clone(),
            start_solution: start_idx + 1,
            end_solution: matched.map(|(k, _)| k + 1),
            end_pose: pose3(run.end),
            end_distance_to_solution: end.map_or(f64::NAN, |e| e.1),
            changed_assembly_mode: matched.map(|(k, _)| k != start_idx),
            det_a: run.det_a,
            det_a_sign_flips: run.det_a_sign_flips,
            min_abs_det_a: min_abs,
            peak_force: run.peak_force,
            max_joint_error: run.max_joint_error,
            max_constraint_violation: run.max_constraint_violation,
            steps: run.steps,
        });
        runs.push(run);
        ctx.progress.advance(1);
    }
    ctx.progress.finish();

    let csv_name = format!("{name}.csv");
    csv.write(&ctx.dir.join(&csv_name))?;
    let json_name = format!("{name}.json");
    #[derive(Serialize)]
    struct Out<'a> {
        start: [f64; 3],
        start_pose: [f64; 3],
        start_solution: usize,
        assembly_modes_at_start: Vec<[f64; 3]>,
        cusps: Vec<CuspOut>,
        loops: &'a [LoopOut],
        duration: f64,
        hold: f64,
        k: [f64; 3],
        dt: f64,
    }
    write_json_sorted(
        &ctx.dir.join(&json_name),
        &Out {
            start: start_q,
            start_pose: pose3(start),
            start_solution: start_idx + 1,
            assembly_modes_at_start: sols.iter().map(|a| pose3(a.pose)).collect(),
            cusps: found
                .iter()
                .map(|c| CuspOut {
                    q: c.q,
                    pose: pose3(c.pose),
                    residual: c.residual,
                })
                .collect(),
            loops: &loops,
            duration: settings.duration,
            hold: settings.hold,
            k: settings.sim.k,
            dt: settings.sim.dt,
        },
    )?;
    let mut files_out = vec![csv_name, json_name];

    // Figures: the slice with its singular curve, cusps and loops; the
    // simulated platform paths.
    let mut joint_series = Vec::new();
    let (mut cx, mut cy) = (Vec::new(), Vec::new());
    for line in &curve {
        for &(a, b) in line {
            cx.push(a);
            cy.push(b);
        }
        cx.push(f64::NAN);
        cy.push(f64::NAN);
    }
    joint_series.push(Series {
        name: "det A = 0 (every assembly mode)".into(),
        x: cx,
        y: cy,
    });
    for (i, run) in runs.iter().enumerate() {
        joint_series.push(Series {
            name: format!("loop {} (simulated q)", i + 1),
            x: run.rows.iter().map(|r| r.q[1]).collect(),
            y: run.rows.iter().map(|r| r.q[2]).collect(),
        });
    }
    // Each cusp a lone point (NaN gaps: markers, no line between them).
    joint_series.push(Series {
        name: "cusps".into(),
        x: found.iter().flat_map(|c| [c.q[1], f64::NAN]).collect(),
        y: found.iter().flat_map(|c| [c.q[2], f64::NAN]).collect(),
    });
    joint_series.push(Series {
        name: "start".into(),
        x: vec![start_q[1]],
        y: vec![start_q[2]],
    });
    let title = format!("{name}: joint space, slice q1 = {}", num(start_q[0]));
    files_out.extend(written(
        plot::curves(
            &joint_series,
            "q2 (m)",
            "q3 (m)",
            &title,
            &[],
            &ctx.dir.join(format!("{name}_joint_space")),
        ),
        ctx.dir,
    )?);
    // The start first, so that loop i has the same colour in both figures
    // (there the singular curve comes first).
    let mut platform_series = vec![Series {
        name: "start".into(),
        x: vec![start.x],
        y: vec![start.y],
    }];
    for (i, run) in runs.iter().enumerate() {
        platform_series.push(Series {
            name: format!("loop {}", i + 1),
            x: run.rows.iter().map(|r| r.pose.x).collect(),
            y: run.rows.iter().map(|r| r.pose.y).collect(),
        });
    }
    // Each assembly mode a lone point (NaN gaps).
    platform_series.push(Series {
        name: "P of every assembly mode at the start's q".into(),
        x: sols.iter().flat_map(|a| [a.pose.x, f64::NAN]).collect(),
        y: sols.iter().flat_map(|a| [a.pose.y, f64::NAN]).collect(),
    });
    let title2 = format!("{name}: simulated platform path P(t)");
    files_out.extend(written(
        plot::curves(
            &platform_series,
            "x (m)",
            "y (m)",
            &title2,
            &[],
            &ctx.dir.join(format!("{name}_platform")),
        ),
        ctx.dir,
    )?);

    let mut table = String::from(
        "| loop | centre (q2, q3) | cusps inside | status | analytic end | simulated end | changed mode | det A range | sign flips | peak force (N) | joint error (m) | constraint (m) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut agreement = Vec::new();
    for (i, l) in loops.iter().enumerate() {
        let sol = |v: Option<usize>| v.map_or("—".to_string(), |k| format!("solution {k}"));
        table += &format!(
            "| {} | ({}, {}) | {:?} | {} | {} | {} | {} | [{:.3}, {:.3}] | {} | {:.3e} | {:.2e} | {:.2e} |\n",
            i + 1,
            num(l.centre[0]),
            num(l.centre[1]),
            l.encircles_cusps,
            l.status,
            sol(l.analytic_end_solution),
            sol(l.end_solution),
            l.changed_assembly_mode
                .map_or("—".into(), |b| if b { "yes" } else { "no" }.to_string()),
            l.det_a[1],
            l.det_a[2],
            l.det_a_sign_flips,
            l.peak_force,
            l.max_joint_error,
            l.max_constraint_violation
        );
        agreement.push(Agreement {
            study: name.to_string(),
            what: format!("assembly-mode change, loop {}", i + 1),
            range: format!(
                "{} cusp(s) inside; det A in [{:.2}, {:.2}]",
                l.encircles_cusps.len(),
                l.det_a[1],
                l.det_a[2]
            ),
            worst: format!(
                "end {} vs analytic {}; peak force {:.2e} N",
                sol(l.end_solution),
                sol(l.analytic_end_solution),
                l.peak_force
            ),
            frontier: if l.det_a_sign_flips == 0 {
                "det A kept its sign".into()
            } else {
                format!("det A changed sign at {} steps", l.det_a_sign_flips)
            },
        });
    }
    let cusp_list: Vec<String> = found
        .iter()
        .map(|c| format!("({:.5}, {:.5})", c.q[1], c.q[2]))
        .collect();
    let changed = loops.iter().filter(|l| l.changed_assembly_mode == Some(true)).count();
    let diverged = runs.iter().filter(|r| r.status != TrajectoryStatus::Completed).count();
    let summary = format!(
        "{} cusp(s) in the slice q1 = {}; {changed} of {} loops changed the assembly mode{}; det A sign flips {:?}",
        found.len(),
        num(start_q[0]),
        loops.len(),
        if diverged > 0 {
            format!(", {diverged} diverged")
        } else {
            String::new()
        },
        loops.iter().map(|l| l.det_a_sign_flips).collect::<Vec<_>>()
    );
    let report = format!(
        "## {name} (assembly_mode_change)\n\nThe 3-RPR driven by its joints alone around loops in the slice q1 = {} of joint space, from {:?} in assembly mode {} (pose ({:.6}, {:.6}, {:.6})), each loop timed by the motion the continuation predicts, {} s per loop at dt = {} s, k = {:?} N/m. Cusps of the singular curve in the slice: {}. The simulated end pose is matched to the direct-kinematics solutions of the start; det A is evaluated at the simulated pose after every step. The singular curve drawn in joint space is that of every assembly mode: a loop may cross branches that belong to other modes without meeting a singularity (the sign-flip column says whether the simulated one did).\n\n{table}\n{}",
        num(start_q[0]),
        start_q,
        start_idx + 1,
        start.x,
        start.y,
        start.theta,
        settings.duration,
        settings.sim.dt,
        settings.sim.k,
        cusp_list.join(", "),
        md_images(&files_out[2..4], &title) + &md_images(&files_out[4..], &title2)
    );
    Ok(StudyOutput {
        files: files_out,
        summary,
        report,
        warnings,
        agreement,
    })
}
