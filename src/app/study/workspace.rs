//! `kind = "workspace"`: the workspace with infinite rails in closed form,
//! its polygon (vertices, counter-clockwise) and its exact area S
//! (`docs/model.md`, "Isoconditioning loci and global indices").

use super::{Common, Ctx, RunsOn, Shared, Spec, StudyError, StudyOutput, files};
use crate::app::keys::KeyError;
use crate::app::output::{Csv, num, write_json};
use crate::kinematics::design::Design;
use crate::kinematics::workspace::{area, default_box, polygon};
use serde::{Deserialize, Serialize};

/// `kind = "workspace"`: no keys of its own.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Workspace {}

#[derive(Serialize)]
struct Out {
    #[serde(rename = "S")]
    s: f64,
    vertices: Vec<[f64; 2]>,
    #[serde(rename = "box")]
    bounds: [f64; 4],
}

impl Spec for Workspace {
    const KIND: &'static str = "workspace";
    const SHARED: Shared = Shared {
        r_is: true,
        ..Shared::NONE
    };

    const RUNS_ON: RunsOn = RunsOn::Paper;

    fn validate(&self, _: &Common, design: &Design) -> Result<(), KeyError> {
        match design.paper().and_then(|p| p.stroke) {
            Some([lo, hi]) => Err(KeyError::new(
                "kind",
                format!(
                    "workspace with design.stroke = [{lo}, {hi}] m: the workspace polygon assumes infinite rails (with a stroke the reach depends on the working mode: global_indices estimates its area)"
                ),
            )),
            None => Ok(()),
        }
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        files(&common.name, &["csv", "json"])
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        let name = &common.name;
        let paper = ctx
            .design
            .paper()
            .ok_or_else(|| StudyError::Invalid("workspace: not the paper's design".into()))?;
        let poly = polygon(ctx.design, paper);
        let s = area(&poly);
        let mut csv = Csv::new(&["vertex", "x", "y"]);
        for (i, v) in poly.iter().enumerate() {
            csv.row(&[(i + 1).to_string(), num(v.x), num(v.y)]);
        }
        let (csv_name, json_name) = (format!("{name}.csv"), format!("{name}.json"));
        csv.write(&ctx.dir.join(&csv_name))?;
        let out = Out {
            s,
            vertices: poly.iter().map(|v| [v.x, v.y]).collect(),
            bounds: default_box(ctx.design),
        };
        write_json(&ctx.dir.join(&json_name), &out)?;
        Ok(StudyOutput {
            agreement: Vec::new(),
            // The run's own warning when the study's design is the
            // scenario's (it is not said twice).
            warnings: crate::app::run::design_warnings(common.design_name.as_deref(), ctx.design),
            files: vec![csv_name, json_name],
            summary: format!("S = {s:.6} m², a polygon of {} vertices", poly.len()),
            report: format!(
                "## {name} (workspace)\n\nThe workspace with infinite rails is the convex polygon of the P reachable with at least one orientation: {} vertices, exact area S = {s:.6} m².\n",
                poly.len()
            ),
        })
    }
}
