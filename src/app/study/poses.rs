//! `kind = "poses"`: every listed pose in every listed working mode.

use super::{Common, Ctx, Shared, Spec, StudyError, StudyOutput, check_family_modes, files};
use crate::app::eval::{Evaluation, Load, evaluate};
use crate::app::format::{Mode, ModeDef};
use crate::app::keys::{Fixed, KeyError, Stiffness, check_list, check_pose, check_wrench};
use crate::app::output::{Csv, flag, num, write_json};
use crate::kinematics::design::{Design, Family};
use crate::kinematics::geometry::Pose;
use crate::kinematics::mode::WorkingMode;
use serde::{Deserialize, Serialize};

/// `kind = "poses"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Poses {
    /// Poses `[x, y, theta]` (m, m, rad).
    pub poses: Vec<Fixed<3>>,
    /// Working modes to evaluate every pose in (default all the family
    /// has: eight, or one for a 3-RPR).
    #[serde(default)]
    pub modes: Option<Vec<Mode>>,
    /// Actuator stiffness for the compliance (N/m, or N·m/rad for a 3-RRR).
    #[serde(default)]
    pub k: Option<Stiffness>,
    /// Wrench `[F_x, F_y, M_z]` at P (N, N, N·m) for actuator forces and,
    /// with `k`, the displacement.
    #[serde(default)]
    pub wrench: Option<Fixed<3>>,
}

/// The modes listed, or every mode of the design's family, in order.
pub(super) fn modes_or_all(modes: &Option<Vec<Mode>>, design: &Design) -> Vec<WorkingMode> {
    match modes {
        Some(m) => m.iter().map(|m| m.0).collect(),
        None => design.modes().to_vec(),
    }
}

/// Checks a list of modes, if given: 1 to 8 of them, each once, each one
/// the design's family has.
pub(super) fn check_mode_list(modes: &Option<Vec<Mode>>, design: &Design) -> Result<(), KeyError> {
    if let Some(m) = modes {
        check_modes(m)?;
        check_family_modes(design, "modes", m.iter().map(|m| m.0))?;
    }
    Ok(())
}

/// Checks a list of poses: its length and every entry.
pub(super) fn check_poses(poses: &[Fixed<3>]) -> Result<(), KeyError> {
    check_list("poses", poses.len(), "[x, y, theta]")?;
    for (i, p) in poses.iter().enumerate() {
        check_pose("poses", Some(i), p)?;
    }
    Ok(())
}

/// Checks a list of modes: 1 to 8 of them, each once.
pub(super) fn check_modes(modes: &[Mode]) -> Result<(), KeyError> {
    if modes.is_empty() {
        return Err(KeyError::new("modes", "empty (expected working modes 1..8)"));
    }
    for (i, m) in modes.iter().enumerate() {
        if modes[..i].contains(m) {
            return Err(KeyError::new(
                "modes",
                format!("{} is listed twice (expected each working mode once)", m.0.number()),
            ));
        }
    }
    Ok(())
}

impl Spec for Poses {
    const KIND: &'static str = "poses";
    const SHARED: Shared = Shared::NONE;

    fn validate(&self, _: &Common, design: &Design) -> Result<(), KeyError> {
        check_poses(&self.poses)?;
        check_mode_list(&self.modes, design)?;
        if let Some(k) = self.k {
            k.check()?;
        }
        if let Some(w) = self.wrench {
            check_wrench("wrench", &w.0)?;
        }
        Ok(())
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        files(&common.name, &["csv", "json"])
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        run(ctx, &common.name, self)
    }
}

#[derive(Serialize)]
#[serde(untagged)]
enum Entry {
    Reached(Box<Evaluation>),
    Unreached {
        x: f64,
        y: f64,
        theta: f64,
        #[serde(with = "ModeDef")]
        mode: WorkingMode,
        reachable: bool,
        why: String,
    },
}

fn run(ctx: &Ctx, name: &str, spec: &Poses) -> Result<StudyOutput, StudyError> {
    let (design, dir) = (ctx.design, ctx.dir);
    let load = Some(Load {
        k: spec.k.map(|k| k.values()),
        wrench: spec.wrench.map(|w| w.0),
    });
    // rho for the families whose joints are lengths, m for the 3-PRR, q
    // and b (the diagonal of B) for every family.
    let family = design.family();
    let (rho_cols, m_cols) = (family != Family::Rrr, family == Family::Prr);
    let mut header = vec!["x", "y", "theta", "mode", "reachable"];
    if rho_cols {
        header.extend(["rho1", "rho2", "rho3"]);
    }
    if m_cols {
        header.extend(["m1", "m2", "m3"]);
    }
    header.extend([
        "det_A",
        "det_B",
        "kappa_A",
        "kappa_B",
        "kappa_K",
        "parallel_singular",
        "serial_singular",
        "why",
        "q1",
        "q2",
        "q3",
        "b1",
        "b2",
        "b3",
    ]);
    let mut csv = Csv::new(&header);
    let modes = modes_or_all(&spec.modes, design);
    let mut entries = Vec::new();
    let (mut reached, mut total) = (0, 0);
    let mut table = String::from(
        "| x | y | theta | mode | kappa(Abar) | kappa(B) | kappa(Kbar) |\n|---|---|---|---|---|---|---|\n",
    );
    for p in &spec.poses {
        let pose = Pose::new(p[0], p[1], p[2]);
        for &mode in &modes {
            total += 1;
            match evaluate(design, pose, mode, load) {
                Ok(ev) => {
                    reached += 1;
                    let mut cells = vec![
                        num(pose.x),
                        num(pose.y),
                        num(pose.theta),
                        mode.number().to_string(),
                        flag(true),
                    ];
                    cells.extend(ev.rho.iter().chain(&ev.m).flatten().map(|&v| num(v)));
                    cells.extend([ev.det_a, ev.det_b, ev.kappa_a, ev.kappa_b, ev.kappa_k].map(num));
                    cells.extend([flag(ev.parallel_singular), flag(ev.serial_singular), String::new()]);
                    cells.extend(ev.q.iter().chain(&ev.b_diag).map(|&v| num(v)));
                    csv.row(&cells);
                    table += &format!(
                        "| {} | {} | {} | {} | {:.6} | {:.6} | {:.6} |\n",
                        pose.x,
                        pose.y,
                        pose.theta,
                        mode.number(),
                        ev.kappa_a,
                        ev.kappa_b,
                        ev.kappa_k
                    );
                    entries.push(Entry::Reached(Box::new(ev)));
                }
                Err(why) => {
                    let mut cells = vec![
                        num(pose.x),
                        num(pose.y),
                        num(pose.theta),
                        mode.number().to_string(),
                        flag(false),
                    ];
                    let joints = 3 * (rho_cols as usize + m_cols as usize);
                    cells.extend(std::iter::repeat_n("NaN".to_string(), joints + 5));
                    cells.extend([flag(false), flag(false), why.to_string()]);
                    cells.extend(std::iter::repeat_n("NaN".to_string(), 6));
                    csv.row(&cells);
                    table += &format!(
                        "| {} | {} | {} | {} | unreachable | | |\n",
                        pose.x,
                        pose.y,
                        pose.theta,
                        mode.number()
                    );
                    entries.push(Entry::Unreached {
                        x: pose.x,
                        y: pose.y,
                        theta: pose.theta,
                        mode,
                        reachable: false,
                        why: why.to_string(),
                    });
                }
            }
        }
    }
    let (csv_name, json_name) = (format!("{name}.csv"), format!("{name}.json"));
    csv.write(&dir.join(&csv_name))?;
    write_json(&dir.join(&json_name), &entries)?;
    Ok(StudyOutput {
        agreement: Vec::new(),
        warnings: Vec::new(),
        files: vec![csv_name, json_name],
        summary: format!("{reached} of {total} pose/mode pairs reachable"),
        report: format!("## {name} (poses)\n\nEvery pose in every listed working mode.\n\n{table}"),
    })
}
