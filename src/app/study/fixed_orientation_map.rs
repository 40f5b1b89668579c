//! `kind = "fixed_orientation_map"`: kappa of one matrix over the plane at
//! one orientation.

use super::figures::{grid_of, map_files, single_map_output};
use super::{Common, Ctx, Shared, Spec, StudyError, StudyOutput, check_family_modes};
use crate::analysis::maps::fixed_orientation_maps;
use crate::app::format::{MatrixKey, Mode};
use crate::app::keys::{MAX_RESOLUTION, MapRule, OrientationRule};
use serde::Deserialize;

/// `kind = "fixed_orientation_map"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedOrientationMap {
    /// `"A"`, `"B"` or `"K"`.
    pub matrix: MatrixKey,
    /// Working mode 1..8.
    pub mode: Mode,
}

impl Spec for FixedOrientationMap {
    const KIND: &'static str = "fixed_orientation_map";
    const SHARED: Shared = Shared {
        r_is: true,
        map: Some(MapRule {
            resolution: 101,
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
        map_files(&common.name)
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        let grid = grid_of(ctx.design, &common.map());
        let theta = common.theta.unwrap_or(0.0);
        let maps = fixed_orientation_maps(ctx.design, self.mode.0, grid, theta, ctx.par);
        let map = &maps[self.matrix.0.slot()];
        let mut out = single_map_output(ctx, &common.name, Self::KIND, "", map)?;
        // A slice singular everywhere (a 3-RPR whose base and platform are
        // homothetic at this orientation) is rounding noise, as the loci say.
        if let Some((_, best)) = map.best()
            && best <= crate::kinematics::jacobian::SINGULAR_KAPPA
        {
            out.warnings.push(format!(
                "kappa is at most {best:.1e} at every reachable cell at theta = {:.3}°: the slice is singular everywhere, and the map shows rounding noise",
                theta.to_degrees()
            ));
        }
        Ok(out)
    }
}
