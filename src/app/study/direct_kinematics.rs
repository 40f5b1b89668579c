//! `kind = "direct_kinematics"`: every assembly mode of listed joint vectors.

use super::{Common, Ctx, Shared, Spec, StudyError, StudyOutput, files};
use crate::app::format::{AssemblyDef, ser};
use crate::app::keys::{Fixed, KeyError, check_joints, check_list};
use crate::app::output::{Csv, num, write_json};
use crate::kinematics::design::Design;
use crate::kinematics::dk::Assembly;
use serde::{Deserialize, Serialize};

/// `kind = "direct_kinematics"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectKinematics {
    /// Joint vectors `[rho_1, rho_2, rho_3]` (m).
    pub rho: Vec<Fixed<3>>,
}

impl Spec for DirectKinematics {
    const KIND: &'static str = "direct_kinematics";
    const SHARED: Shared = Shared::NONE;

    fn validate(&self, _: &Common, _: &Design) -> Result<(), KeyError> {
        check_list("rho", self.rho.len(), "[rho_1, rho_2, rho_3]")?;
        for (i, q) in self.rho.iter().enumerate() {
            check_joints("rho", Some(i), q)?;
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
    rho: [f64; 3],
    error: Option<String>,
    #[serde(serialize_with = "assemblies")]
    solutions: Vec<Assembly>,
}

fn assemblies<S: serde::Serializer>(v: &[Assembly], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter().map(ser::<AssemblyDef, _>))
}

fn run(ctx: &Ctx, name: &str, spec: &DirectKinematics) -> Result<StudyOutput, StudyError> {
    let (design, dir) = (ctx.design, ctx.dir);
    let mut csv = Csv::new(&[
        "case", "rho1", "rho2", "rho3", "solution", "x", "y", "theta", "mode", "det_A", "kappa_A", "residual",
    ]);
    let mut cases = Vec::new();
    let mut counts = Vec::new();
    let mut table = String::from("| rho | solutions | poses (x, y, theta; mode) |\n|---|---|---|\n");
    for (i, rho) in spec.rho.iter().enumerate() {
        let rho = &rho.0;
        let (solutions, error) = match design.direct(*rho) {
            Ok(s) => (s, None),
            Err(e) => (Vec::new(), Some(e.to_string())),
        };
        for (j, s) in solutions.iter().enumerate() {
            let mut cells = vec![(i + 1).to_string()];
            cells.extend(rho.iter().map(|&v| num(v)));
            cells.extend([(j + 1).to_string(), num(s.pose.x), num(s.pose.y), num(s.pose.theta)]);
            cells.extend([
                s.mode.number().to_string(),
                num(s.det_a),
                num(s.kappa_a),
                num(s.residual),
            ]);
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
            rho: *rho,
            error,
            solutions,
        });
    }
    let (csv_name, json_name) = (format!("{name}.csv"), format!("{name}.json"));
    csv.write(&dir.join(&csv_name))?;
    write_json(&dir.join(&json_name), &cases)?;
    Ok(StudyOutput {
        agreement: Vec::new(),
        warnings: Vec::new(),
        files: vec![csv_name, json_name],
        summary: format!("assembly modes per rho: {counts:?}"),
        report: format!("## {name} (direct kinematics)\n\nEvery assembly mode of each joint vector.\n\n{table}"),
    })
}
