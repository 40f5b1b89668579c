//! The computation of a sweep: its rows (S, the means and their estimated
//! errors per design, mode and matrix) from the run's cache of means.

use super::figures::{coarser, error_estimate, means_need, star_means};
use super::{Ctx, MapNeed, Means, StudyError};
use crate::analysis::grid::Matrix;
use crate::kinematics::design::Design;
use crate::kinematics::mode::WorkingMode;
use crate::kinematics::workspace::{AREA_TOLERANCE, area_estimate, exact_area};

/// One row of a sweep.
#[derive(Debug, Clone, Copy)]
pub struct SweepRow {
    /// The x-axis value (R/r in the ratio form).
    pub x: f64,
    /// The second axis' value (l/r in the ratio form; NaN without one).
    pub z: f64,
    /// Working mode.
    pub mode: WorkingMode,
    /// Matrix.
    pub matrix: Matrix,
    /// Workspace area (m²): exact for the paper's design without a stroke,
    /// estimated otherwise.
    pub s: f64,
    /// The bound on the error of `s` (m²; 0 when exact).
    pub s_error: f64,
    /// Mean kappa* over the workspace.
    pub kappa_mean: f64,
    /// Mean kappa over the (x, y, theta) set.
    pub kappa_mean_xyt: f64,
    /// Workspace area from the grid (m²).
    pub s_grid: f64,
    /// The estimated errors of `kappa_mean` and `kappa_mean_xyt` (from the
    /// grid; [`error_estimate`]), NaN when not estimated.
    pub errors: [f64; 2],
}

/// The workspace area of `d` in `mode` and the bound on its error: exact
/// (error 0) where it is a polygon, estimated to [`AREA_TOLERANCE`]
/// otherwise.
fn area_of(d: &Design, mode: WorkingMode) -> (f64, f64) {
    match exact_area(d) {
        Some(s) => (s, 0.0),
        None => {
            let e = area_estimate(d, mode, AREA_TOLERANCE);
            (e.area, e.error)
        }
    }
}

/// The maps of a sweep: of `designs` (each with its x and z) in `modes`,
/// for `matrices`, at `resolution` and, with `estimate`, at the coarser
/// resolutions of the means' error estimates ([`coarser`]).
pub(super) struct SweepPlan<'a> {
    pub designs: &'a [(f64, f64, Design)],
    pub modes: &'a [WorkingMode],
    pub matrices: &'a [Matrix],
    pub resolution: usize,
    pub samples: Option<usize>,
    pub estimate: bool,
}

impl SweepPlan<'_> {
    /// The resolutions of each design's maps, the sweep's first.
    fn resolutions(&self) -> Vec<usize> {
        let mut ns = vec![self.resolution];
        if self.estimate {
            ns.extend(coarser(self.resolution).into_iter().flatten());
        }
        ns
    }

    /// What the sweep asks the run's cache for: the means of every map.
    pub fn needs(&self) -> Vec<MapNeed> {
        let ns = self.resolutions();
        let mut out = Vec::new();
        for (_, _, d) in self.designs {
            for &mode in self.modes {
                for &n in &ns {
                    out.push(means_need(d, mode, n, self.matrices, self.samples));
                }
            }
        }
        out
    }

    /// Every (point, mode, matrix) row, with one progress bar over all
    /// maps; a map an earlier study of the run computed is not computed
    /// again (the run's cache).
    pub fn rows(&self, ctx: &Ctx, label: &str) -> Result<Vec<SweepRow>, StudyError> {
        let ns = self.resolutions();
        let cells: usize = ns.iter().map(|n| n * n).sum();
        ctx.progress
            .start(label, (self.designs.len() * self.modes.len() * cells) as u64);
        let advance = |n: usize| ctx.progress.advance(n as u64);
        let mut rows = Vec::new();
        for (x, z, d) in self.designs {
            for &mode in self.modes {
                let (s, s_error) = area_of(d, mode);
                let mut means = Vec::new();
                for &n in &ns {
                    means.push(star_means(ctx, d, mode, n, self.matrices, self.samples, &advance)?);
                }
                let at = means[0];
                for &m in self.matrices {
                    // The same mean at the coarser resolutions (none
                    // without `estimate`, or below 6 cells).
                    let coarse = |f: fn(&Means, Matrix) -> f64| -> Vec<(f64, usize)> {
                        means[1..].iter().zip(&ns[1..]).map(|(c, &n)| (f(c, m), n)).collect()
                    };
                    let err = |f: fn(&Means, Matrix) -> f64| error_estimate(f(&at, m), self.resolution, &coarse(f));
                    rows.push(SweepRow {
                        x: *x,
                        z: *z,
                        mode,
                        matrix: m,
                        s,
                        s_error,
                        kappa_mean: at.kappa_star_of(m),
                        kappa_mean_xyt: at.kappa_xyt_of(m),
                        s_grid: at.s_grid,
                        errors: [err(Means::kappa_star_of), err(Means::kappa_xyt_of)],
                    });
                }
            }
        }
        ctx.progress.finish();
        Ok(rows)
    }
}
