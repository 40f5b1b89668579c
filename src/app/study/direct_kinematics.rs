//! `kind = "direct_kinematics"`: every assembly mode of listed joint vectors.

use super::{Common, Ctx, Shared, Spec, StudyError, StudyOutput, files};
use crate::app::format::AssemblyOut;
use crate::app::keys::{Fixed, KeyError, check_joints, check_list};
use crate::app::output::{Csv, num, write_json};
use crate::kinematics::design::{Design, Family};
use serde::{Deserialize, Serialize};

/// `kind = "direct_kinematics"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectKinematics {
    /// Joint vectors `[q_1, q_2, q_3]` (m, or rad for a 3-RRR).
    #[serde(default)]
    pub q: Option<Vec<Fixed<3>>>,
    /// The same as `q` (its older name, for PRR and RPR joint lengths).
    #[serde(default)]
    pub rho: Option<Vec<Fixed<3>>>,
}

impl DirectKinematics {
    /// The joint vectors and the key they were given as.
    fn joints(&self) -> (&'static str, &[Fixed<3>]) {
        match (&self.q, &self.rho) {
            (Some(q), _) => ("q", q),
            (None, Some(r)) => ("rho", r),
            (None, None) => ("q", &[]),
        }
    }
}

impl Spec for DirectKinematics {
    const KIND: &'static str = "direct_kinematics";
    const SHARED: Shared = Shared::NONE;

    fn validate(&self, _: &Common, design: &Design) -> Result<(), KeyError> {
        if self.q.is_some() && self.rho.is_some() {
            return Err(KeyError::new(
                "rho",
                "given together with q (expected one of them: rho is q's other name)",
            ));
        }
        let (key, joints) = self.joints();
        check_list(key, joints.len(), "[q_1, q_2, q_3]")?;
        for (i, q) in joints.iter().enumerate() {
            check_joints(key, Some(i), q, design.family())?;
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
struct Case {
    #[serde(skip_serializing_if = "Option::is_none")]
    rho: Option<[f64; 3]>,
    error: Option<String>,
    solutions: Vec<AssemblyOut>,
    q: [f64; 3],
}

fn run(ctx: &Ctx, name: &str, spec: &DirectKinematics) -> Result<StudyOutput, StudyError> {
    let (design, dir) = (ctx.design, ctx.dir);
    let family = design.family();
    // rho for the families whose joints are lengths; q and b for all.
    let rho_cols = family != Family::Rrr;
    let mut header = vec!["case"];
    if rho_cols {
        header.extend(["rho1", "rho2", "rho3"]);
    }
    header.extend([
        "solution", "x", "y", "theta", "mode", "det_A", "kappa_A", "residual", "q1", "q2", "q3", "b1", "b2", "b3",
    ]);
    let mut csv = Csv::new(&header);
    let mut cases = Vec::new();
    let mut counts = Vec::new();
    let q_name = if rho_cols { "rho" } else { "q (rad)" };
    let mut table = format!("| {q_name} | solutions | poses (x, y, theta; mode) |\n|---|---|---|\n");
    for (i, rho) in spec.joints().1.iter().enumerate() {
        let rho = &rho.0;
        let (solutions, error) = match design.direct(*rho) {
            Ok(s) => (s, None),
            Err(e) => (Vec::new(), Some(e.to_string())),
        };
        for (j, s) in solutions.iter().enumerate() {
            let mut cells = vec![(i + 1).to_string()];
            if rho_cols {
                cells.extend(rho.iter().map(|&v| num(v)));
            }
            cells.extend([(j + 1).to_string(), num(s.pose.x), num(s.pose.y), num(s.pose.theta)]);
            cells.extend([
                s.mode.number().to_string(),
                num(s.det_a),
                num(s.kappa_a),
                num(s.residual),
            ]);
            cells.extend(rho.iter().chain(&s.diag_b).map(|&v| num(v)));
            csv.row(&cells);
        }
        let listed: Vec<String> = solutions
            .iter()
            .map(|s| {
                format!(
                    "({:.4}, {:.4}, {:.4}; WM{})",
                    s.pose.x,
                    s.pose.y,
                    s.pose.theta,
                    s.mode.number()
                )
            })
            .collect();
        table += &format!(
            "| {:?} | {} | {} |\n",
            rho,
            error
                .as_deref()
                .map_or_else(|| solutions.len().to_string(), |e| format!("error: {e}")),
            listed.join(" ")
        );
        counts.push(solutions.len());
        cases.push(Case {
            rho: rho_cols.then_some(*rho),
            error,
            solutions: solutions.iter().map(|a| AssemblyOut::of(family, a)).collect(),
            q: *rho,
        });
    }
    let (csv_name, json_name) = (format!("{name}.csv"), format!("{name}.json"));
    csv.write(&dir.join(&csv_name))?;
    write_json(&dir.join(&json_name), &cases)?;
    Ok(StudyOutput {
        agreement: Vec::new(),
        warnings: counts
            .iter()
            .enumerate()
            .filter(|&(i, &n)| n == 0 && cases[i].error.is_none())
            .map(|(i, _)| {
                format!(
                    "case {}: no assembly mode (the platform cannot close on the legs at these joint coordinates)",
                    i + 1
                )
            })
            .collect(),
        files: vec![csv_name, json_name],
        summary: format!("assembly modes per {}: {counts:?}", if rho_cols { "rho" } else { "q" }),
        report: format!("## {name} (direct kinematics)\n\nEvery assembly mode of each joint vector.\n\n{table}"),
    })
}
