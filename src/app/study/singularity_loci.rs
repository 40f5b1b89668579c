//! `kind = "singularity_loci"`: the parallel (det A = 0) and serial
//! (b_i = 0: m_i = 0 for a 3-PRR) singularity curves at one orientation
//! (the paper's Figs 2-3).

use super::figures::{grid_of, md_images, written};
use super::{Common, Ctx, Shared, Spec, StudyError, StudyOutput, check_family_modes, design_tag, files};
use crate::analysis::loci::loci_curves;
use crate::app::format::Mode;
use crate::app::keys::{MAX_RESOLUTION, MapRule, OrientationRule};
use crate::app::output::{Csv, num};
use crate::kinematics::error::number;
use crate::kinematics::geometry::Pose;
use crate::kinematics::mode::WorkingMode;
use crate::plot;
use serde::Deserialize;

fn default_mode() -> Mode {
    Mode(WorkingMode::ALL[0])
}

/// `kind = "singularity_loci"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SingularityLoci {
    /// Working mode (default 1): the det A = 0 curves depend on it.
    #[serde(default = "default_mode")]
    pub mode: Mode,
}

impl Spec for SingularityLoci {
    const KIND: &'static str = "singularity_loci";
    const SHARED: Shared = Shared {
        r_is: true,
        map: Some(MapRule {
            resolution: 201,
            max_resolution: MAX_RESOLUTION,
            per_cell: "",
            bounds: true,
            samples: false,
        }),
        orientation: OrientationRule::Required,
    };

    fn validate(
        &self,
        _: &Common,
        design: &crate::kinematics::design::Design,
    ) -> Result<(), crate::app::keys::KeyError> {
        check_family_modes(design, "mode", [self.mode.0])
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        files(&common.name, &["csv", "png", "svg"])
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        let name = &common.name;
        let mode = self.mode.0;
        let grid = grid_of(ctx.design, &common.map());
        let theta = common.theta.unwrap_or(0.0);
        let loci = loci_curves(ctx.design, mode, grid, theta);
        let mut warnings = Vec::new();
        let mut families = loci.curves;
        if loci.singular_everywhere {
            families[0].lines.clear();
            warnings.push(format!(
                "det A vanishes at every reachable cell at theta = {:.3}°: the slice is singular everywhere \
                 (base and platform homothetic at this orientation), so no det A = 0 curve is drawn",
                theta.to_degrees()
            ));
        }
        let mut csv = Csv::new(&["curve", "segment", "x", "y"]);
        for f in &families {
            for (k, line) in f.lines.iter().enumerate() {
                for &(x, y) in line {
                    csv.row(&[f.name.clone(), (k + 1).to_string(), num(x), num(y)]);
                }
            }
        }
        let name_csv = format!("{name}.csv");
        csv.write(&ctx.dir.join(&name_csv))?;
        let title = format!(
            "Singularity loci at theta = {:.1}°, {} — {}",
            theta.to_degrees(),
            ctx.design.mode_label(mode),
            design_tag(ctx.design)
        );
        let mut files = vec![name_csv];
        files.extend(written(
            plot::loci(ctx.design, &families, &title, &ctx.dir.join(name)),
            ctx.dir,
        )?);
        let counts: Vec<String> = families
            .iter()
            .map(|f| format!("{}: {} curve(s)", f.name, f.lines.len()))
            .collect();
        let report = format!(
            "## {name} (singularity_loci)\n\nParallel (det A = 0) and serial ({}) singularity curves at a fixed orientation{}.\n\n{}",
            match ctx.design.family() {
                crate::kinematics::design::Family::Prr => "m_i = 0",
                crate::kinematics::design::Family::Rrr => "b_i = 0: proximal and distal links aligned",
                crate::kinematics::design::Family::Rpr => "none inside the stroke for a 3-RPR",
            },
            if ctx.design.paper().is_some() {
                " (the paper's Figs 2-3 describe them)"
            } else {
                ""
            },
            md_images(&files, &title)
        );
        // Curves need reachable cells: a box that misses the workspace, or
        // an empty workspace, gives none, and that is said.
        let reachable = (0..grid.len()).any(|c| {
            let (x, y) = grid.centre(c % grid.nx, c / grid.nx);
            ctx.design.inverse(Pose::new(x, y, theta), mode).is_ok()
        });
        if !reachable {
            warnings.push(format!(
                "{mode}: no reachable cell in the box [{}, {}] × [{}, {}] m at theta = {} rad, so there is no curve to draw",
                number(grid.x0),
                number(grid.x1),
                number(grid.y0),
                number(grid.y1),
                number(theta)
            ));
        }
        Ok(StudyOutput {
            agreement: Vec::new(),
            warnings,
            summary: counts.join("; "),
            files,
            report,
        })
    }
}
