//! `kind = "kappa_map_panels"`: the kappa* maps of one matrix in several
//! working modes side by side (the paper's Figs 6-8).

use super::figures::{describe, empty_map, grid_of, md_images, star_map, star_need, write_map_csv, written};
use super::kappa_map::STAR_MAP;
use super::poses::check_modes;
use super::{Common, Ctx, MapNeed, Shared, Spec, StudyError, StudyOutput, check_family_modes, design_tag, files};
use crate::analysis::grid::KappaMap;
use crate::app::format::{MatrixKey, Mode};
use crate::app::keys::{KeyError, OrientationRule, check_map_cost};
use crate::kinematics::design::Design;
use crate::kinematics::mode::WorkingMode;
use crate::plot;
use serde::Deserialize;

/// WM1 and WM2, as the paper's figures (WM1 alone for a 3-RPR).
pub(super) fn default_modes(design: &Design) -> Vec<WorkingMode> {
    design.modes().iter().copied().take(2).collect()
}

/// `kind = "kappa_map_panels"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KappaMapPanels {
    /// `"A"`, `"B"` or `"K"`.
    pub matrix: MatrixKey,
    /// Working modes, one panel each (default [1, 2], as the paper's Figs
    /// 6-8; [1] for a 3-RPR).
    #[serde(default)]
    pub modes: Option<Vec<Mode>>,
}

impl KappaMapPanels {
    fn modes(&self, design: &Design) -> Vec<WorkingMode> {
        match &self.modes {
            Some(m) => m.iter().map(|m| m.0).collect(),
            None => default_modes(design),
        }
    }
}

impl Spec for KappaMapPanels {
    const KIND: &'static str = "kappa_map_panels";
    const SHARED: Shared = Shared {
        r_is: true,
        map: Some(STAR_MAP),
        orientation: OrientationRule::None,
    };

    fn validate(&self, common: &Common, design: &Design) -> Result<(), KeyError> {
        if let Some(m) = &self.modes {
            // At most eight: a ninth would repeat one.
            check_modes(m)?;
            check_family_modes(design, "modes", m.iter().map(|m| m.0))?;
        }
        check_map_cost(common.map().samples_of(self.modes(design).len() as f64))
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        let name = &common.name;
        let mut out: Vec<String> = self
            .modes(&common.design)
            .iter()
            .map(|m| format!("{name}_wm{}.csv", m.number()))
            .collect();
        out.extend(files(name, &["png", "svg"]));
        out
    }

    fn map_needs(&self, common: &Common) -> Vec<MapNeed> {
        let keys = common.map();
        let grid = grid_of(&common.design, &keys);
        self.modes(&common.design)
            .into_iter()
            .map(|mode| star_need(&common.design, mode, grid, &[self.matrix.0], keys.samples))
            .collect()
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        let name = &common.name;
        let keys = common.map();
        let matrix = self.matrix.0;
        let grid = grid_of(ctx.design, &keys);
        let mut maps = Vec::new();
        let mut files = Vec::new();
        let mut summary = Vec::new();
        let mut warnings = Vec::new();
        for mode in self.modes(ctx.design) {
            let set = star_map(
                ctx,
                &format!("{name} WM{}", mode.number()),
                mode,
                grid,
                &[matrix],
                keys.samples,
            )?;
            let map = set.maps[matrix.slot()].clone();
            let csv = format!("{name}_wm{}.csv", mode.number());
            write_map_csv(&map, &ctx.dir.join(&csv))?;
            files.push(csv);
            summary.push(format!("WM{}: {}", mode.number(), describe(&map)));
            warnings.extend(empty_map(&map));
            maps.push(map);
        }
        let refs: Vec<&KappaMap> = maps.iter().collect();
        let titles: Vec<String> = maps
            .iter()
            .map(|m| format!("{}, {}", m.matrix.paper_name(), m.design.mode_label(m.mode)))
            .collect();
        let title = format!(
            "Isoconditioning loci of {} — {}",
            matrix.paper_name(),
            design_tag(ctx.design)
        );
        files.extend(written(
            plot::kappa_map_panels(&refs, &titles, &title, &ctx.dir.join(name)),
            ctx.dir,
        )?);
        let report = format!(
            "## {name} (kappa_map_panels)\n\nmax over theta of kappa({}), working modes side by side (as the paper's Figs 6-8).\n\n{}",
            matrix.paper_name(),
            md_images(&files, &title)
        );
        Ok(StudyOutput {
            agreement: Vec::new(),
            warnings,
            summary: summary.join("; "),
            files,
            report,
        })
    }
}
