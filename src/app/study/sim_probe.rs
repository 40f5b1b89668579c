//! `kind = "sim_probe"`: static probes of the simulated mechanism
//! (`crate::sim`) at listed poses, against the closed-form statics.

use super::poses::check_poses;
use super::probing::{opt, probes, status_cell};
use super::{Agreement, Common, Ctx, RunsOn, Shared, Spec, StudyError, StudyOutput, files};
use crate::app::format::{Mode, ModeDef, ProbeResultDef, Ser, ser};
use crate::app::keys::{Fixed, KeyError, OrientationRule, ProbeKeys, Stiffness};
use crate::app::output::{Csv, flag, num, write_json};
use crate::kinematics::design::Design;
use crate::kinematics::geometry::Pose;
use crate::kinematics::mode::WorkingMode;
use crate::sim::{ProbeResult, Rows};
use serde::{Deserialize, Serialize};

/// `kind = "sim_probe"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimProbe {
    /// Poses `[x, y, theta]` (m, m, rad).
    pub poses: Vec<Fixed<3>>,
    /// Working mode 1..8.
    pub mode: Mode,
    /// Actuator stiffness (N/m): one value or three.
    pub k: Stiffness,
    /// Solver and probe settings.
    #[serde(default)]
    pub sim: ProbeKeys,
}

impl Spec for SimProbe {
    const KIND: &'static str = "sim_probe";
    const SHARED: Shared = Shared {
        r_is: true,
        map: None,
        orientation: OrientationRule::None,
    };
    const RUNS_ON: RunsOn = RunsOn::Any;

    fn validate(&self, _: &Common, design: &Design) -> Result<(), KeyError> {
        super::check_family_modes(design, "mode", [self.mode.0])?;
        check_poses(&self.poses)?;
        self.sim.check(self.k, self.poses.len() as f64, "poses")
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        files(&common.name, &["csv", "json"])
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        run(ctx, &common.name, self)
    }
}

/// The per-pose record of `<name>.json`.
#[derive(Serialize)]
struct ProbeEntry<'a> {
    x: f64,
    y: f64,
    theta: f64,
    #[serde(with = "ModeDef")]
    mode: WorkingMode,
    converged: bool,
    /// Simulated compliance (rows; m/N, m/(N·m), rad/N, rad/(N·m)).
    compliance_sim: Option<Rows>,
    /// Simulated actuator forces per unit wrench: column j is f for the unit
    /// wrench along F_x, F_y, M_z.
    force_sim: Option<Rows>,
    /// Everything else the probe measured, with the analytic values.
    probe: Ser<'a, ProbeResult, ProbeResultDef>,
}

/// A warning for each probe that measured nothing (singular, unreachable,
/// diverged): its numbers are missing, not zero.
pub(super) fn measured_nothing(results: &[ProbeResult]) -> Vec<String> {
    use crate::sim::ProbeStatus::{Converged, NotConverged};
    results
        .iter()
        .filter(|r| !matches!(r.status, Converged | NotConverged))
        .map(|r| {
            format!(
                "the probe at ({}, {}, {}) measured nothing: {}",
                r.pose.x,
                r.pose.y,
                r.pose.theta,
                r.message.clone().unwrap_or_default()
            )
        })
        .collect()
}

/// `<name>.csv` and the report's table: one row per probe.
fn rows(results: &[ProbeResult]) -> (Csv, String) {
    let mut csv = Csv::new(&[
        "x",
        "y",
        "theta",
        "mode",
        "kappa_K",
        "kappa_K_sim",
        "compliance_rel_err",
        "force_rel_err",
        "jacobian_rel_err",
        "steps",
        "converged",
        "status",
        "steps_max_settle",
        "residual",
        "peak_constraint_violation",
        "wall_ms",
        "message",
    ]);
    let mut table = String::from(
        "| x | y | theta | kappa(Kbar) | kappa sim | compliance err | force err | Jacobian err | steps | settled |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        csv.row(&[
            num(r.pose.x),
            num(r.pose.y),
            num(r.pose.theta),
            r.mode.number().to_string(),
            opt(r.kappa_k),
            opt(r.kappa_k_sim),
            opt(r.compliance_rel_err),
            opt(r.forces_rel_err),
            opt(r.jacobian_rel_err),
            r.steps.to_string(),
            flag(r.converged),
            status_cell(r),
            r.steps_max.to_string(),
            num(r.residual),
            num(r.peak_constraint_violation),
            format!("{:.3}", r.timing.wall_s * 1e3),
            r.message.clone().unwrap_or_default().replace(',', ";"),
        ]);
        let e = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.2e}"));
        table += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.pose.x,
            r.pose.y,
            r.pose.theta,
            r.kappa_k.map_or("—".into(), |k| format!("{k:.6}")),
            r.kappa_k_sim.map_or("—".into(), |k| format!("{k:.6}")),
            e(r.compliance_rel_err),
            e(r.forces_rel_err),
            e(r.jacobian_rel_err),
            r.steps,
            if r.converged {
                "yes".to_string()
            } else {
                format!("**no**: {}", r.message.clone().unwrap_or_default())
            }
        );
    }
    (csv, table)
}

fn run(ctx: &Ctx, name: &str, s: &SimProbe) -> Result<StudyOutput, StudyError> {
    let mode = s.mode.0;
    let settings = s.sim.settings(s.k.values());
    let poses: Vec<(Pose, WorkingMode)> = s.poses.iter().map(|p| (Pose::new(p[0], p[1], p[2]), mode)).collect();
    let results = probes(ctx, name, &poses, &settings);
    let (csv, table) = rows(&results);
    let entries: Vec<ProbeEntry> = results
        .iter()
        .map(|r| ProbeEntry {
            x: r.pose.x,
            y: r.pose.y,
            theta: r.pose.theta,
            mode: r.mode,
            converged: r.converged,
            compliance_sim: r.compliance_sim,
            force_sim: r.forces_sim,
            probe: ser(r),
        })
        .collect();
    let (csv_name, json_name) = (format!("{name}.csv"), format!("{name}.json"));
    csv.write(&ctx.dir.join(&csv_name))?;
    write_json(&ctx.dir.join(&json_name), &entries)?;
    let settled = results.iter().filter(|r| r.converged).count();
    let worst = |f: fn(&ProbeResult) -> Option<f64>| {
        results
            .iter()
            .filter(|r| r.converged)
            .filter_map(f)
            .fold(f64::NAN, f64::max)
    };
    let summary = format!(
        "{settled} of {} probes settled; worst compliance error {:.2e}, force error {:.2e}, |kappa_sim - kappa| {:.2e}",
        results.len(),
        worst(|r| r.compliance_rel_err),
        worst(|r| r.forces_rel_err),
        worst(|r| r.kappa_k_abs_err)
    );
    let report = format!(
        "## {name} (sim_probe)\n\nStatic probes of the simulated mechanism (rapier2d-f64) in {mode}, k = {:?} {}: simulated against analytic compliance (relative Frobenius error), actuator forces per unit wrench against -K⁻ᵀ, the Jacobian from small actuator displacements against K⁻¹, and sqrt(kappa) of the normalised simulated stiffness against kappa(Kbar). Wall times are the only column that changes from run to run.\n\n{table}",
        s.k.values(),
        ctx.design.family().stiffness_unit()
    );
    let settled_k: Vec<f64> = results
        .iter()
        .filter(|r| r.converged)
        .filter_map(|r| r.kappa_k)
        .collect();
    let agreement = vec![Agreement {
        study: name.to_string(),
        what: format!("static probes, {mode}"),
        range: format!(
            "{} poses, kappa(Kbar) {:.1e}..{:.2}",
            results.len(),
            settled_k.iter().copied().fold(f64::NAN, f64::min),
            settled_k.iter().copied().fold(f64::NAN, f64::max)
        ),
        worst: format!(
            "compliance {:.1e}, forces {:.1e}, |Δkappa| {:.1e}",
            worst(|r| r.compliance_rel_err),
            worst(|r| r.forces_rel_err),
            worst(|r| r.kappa_k_abs_err)
        ),
        frontier: if settled == results.len() {
            "every probe settled".into()
        } else {
            format!("{} of {} probes did not settle", results.len() - settled, results.len())
        },
    }];
    Ok(StudyOutput {
        agreement,
        warnings: measured_nothing(&results),
        files: vec![csv_name, json_name],
        summary,
        report,
    })
}
