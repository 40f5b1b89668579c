//! `kind = "kappa_map"`: the isoconditioning loci of one matrix in one
//! working mode (kappa* over the plane, with its maximising theta).

use super::figures::{grid_of, map_files, single_map_output, star_map, star_need};
use super::{Common, Ctx, MapNeed, Shared, Spec, StudyError, StudyOutput, check_family_modes};
use crate::app::format::{MatrixKey, Mode};
use crate::app::keys::{KeyError, MAX_RESOLUTION, MapRule, OrientationRule, check_map_cost_of};
use crate::kinematics::design::Design;
use serde::Deserialize;

/// The map keys of the kappa* maps: 101 cells per side by default, a box,
/// the orientation samples.
pub(super) const STAR_MAP: MapRule = MapRule {
    resolution: 101,
    max_resolution: MAX_RESOLUTION,
    per_cell: "",
    bounds: true,
    samples: true,
};

/// `kind = "kappa_map"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KappaMap {
    /// `"A"` (Abar), `"B"` or `"K"` (Kbar).
    pub matrix: MatrixKey,
    /// Working mode 1..8.
    pub mode: Mode,
}

impl Spec for KappaMap {
    const KIND: &'static str = "kappa_map";
    const SHARED: Shared = Shared {
        r_is: true,
        map: Some(STAR_MAP),
        orientation: OrientationRule::None,
    };

    fn validate(&self, common: &Common, design: &Design) -> Result<(), KeyError> {
        check_family_modes(design, "mode", [self.mode.0])?;
        let map = common.map();
        check_map_cost_of(map.samples_of(1.0), map.cost_key())
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        map_files(&common.name)
    }

    fn map_needs(&self, common: &Common) -> Vec<MapNeed> {
        let keys = common.map();
        let grid = grid_of(&common.design, &keys);
        vec![star_need(
            &common.design,
            self.mode.0,
            grid,
            &[self.matrix.0],
            keys.samples,
        )]
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        let keys = common.map();
        let matrix = self.matrix.0;
        let grid = grid_of(ctx.design, &keys);
        let set = star_map(ctx, &common.name, self.mode.0, grid, &[matrix], keys.samples)?;
        single_map_output(
            ctx,
            &common.name,
            Self::KIND,
            "Isoconditioning loci: ",
            &set.maps[matrix.slot()],
        )
    }
}
