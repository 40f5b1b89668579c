//! `global_indices`: workspace area S and the mean conditioning, with the
//! resolution used and, on request, the same at twice the resolution.

use super::figures::{coarser, error_estimate, means_need, star_means};
use super::kappa_map::STAR_MAP;
use super::{Common, Ctx, MapNeed, Shared, Spec, StudyError, StudyOutput, check_family_modes, files};
use crate::analysis::grid::Matrix;
use crate::analysis::maps::Indices;
use crate::app::format::{IndicesDef, MatrixDef, MatrixKey, Mode, ModeDef};
use crate::app::keys::{KeyError, MapRule, OrientationRule, check_grid_cells, check_map_cost_of};
use crate::app::output::{Csv, num, write_json};
use crate::kinematics::design::Design;
use crate::kinematics::mode::WorkingMode;
use crate::kinematics::workspace::{AREA_TOLERANCE, AreaEstimate, area_estimate, exact_area};
use serde::{Deserialize, Serialize};

/// `kind = "global_indices"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GlobalIndices {
    /// `"A"`, `"B"` or `"K"`.
    pub matrix: MatrixKey,
    /// Working mode 1..8.
    pub mode: Mode,
    /// Also compute at twice the resolution and report the change.
    #[serde(default)]
    pub convergence: bool,
}

impl Spec for GlobalIndices {
    const KIND: &'static str = "global_indices";
    const SHARED: Shared = Shared {
        r_is: true,
        map: Some(MapRule {
            bounds: false,
            ..STAR_MAP
        }),
        orientation: OrientationRule::None,
    };

    fn validate(&self, common: &Common, design: &Design) -> Result<(), KeyError> {
        check_family_modes(design, "mode", [self.mode.0])?;
        let map = common.map();
        if self.convergence {
            check_grid_cells("resolution", 2 * map.resolution, "convergence = true")?;
        }
        // The map, the two coarser ones of the error estimates (a quarter
        // and four ninths of its cells), and the 2n one of `convergence`.
        let maps = if self.convergence { 5.7 } else { 1.7 };
        check_map_cost_of(map.samples_of(maps), map.cost_key())
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        files(&common.name, &["json", "csv"])
    }

    fn map_needs(&self, common: &Common) -> Vec<MapNeed> {
        let n = common.map().resolution;
        let mut sizes = if self.convergence { vec![n, 2 * n] } else { vec![n] };
        sizes.extend(coarser(n).into_iter().flatten());
        sizes
            .into_iter()
            .map(|n| means_need(&common.design, self.mode.0, n, &[self.matrix.0], common.map().samples))
            .collect()
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        run(ctx, common, self)
    }
}

/// The indices of `matrix` in `mode` at resolution `n`, with progress.
pub(super) fn indices(
    ctx: &Ctx,
    label: &str,
    matrix: Matrix,
    mode: WorkingMode,
    n: usize,
    samples: Option<usize>,
) -> Result<Indices, StudyError> {
    ctx.progress.start(label, (n * n) as u64);
    let means = star_means(ctx, ctx.design, mode, n, &[matrix], samples, &|c| {
        ctx.progress.advance(c as u64)
    })?;
    ctx.progress.finish();
    Ok(Indices {
        resolution: n,
        s_grid: means.s_grid,
        kappa_mean: means.kappa_star_of(matrix),
        kappa_mean_xyt: means.kappa_xyt_of(matrix),
    })
}

/// Estimated errors of the means at the study's resolution.
#[derive(Debug, Clone, Copy, Serialize)]
struct Errors {
    /// The coarser maps' resolutions.
    from_resolutions: [usize; 2],
    kappa_mean: f64,
    kappa_mean_xyt: f64,
}

#[derive(Serialize)]
struct Out {
    #[serde(with = "MatrixDef")]
    matrix: Matrix,
    #[serde(with = "ModeDef")]
    mode: WorkingMode,
    #[serde(rename = "S_exact", skip_serializing_if = "Option::is_none")]
    s_exact: Option<f64>,
    /// Where the area is not a polygon: its estimate and the bound on its
    /// error (m²).
    #[serde(rename = "S", skip_serializing_if = "Option::is_none")]
    s_estimate: Option<f64>,
    #[serde(rename = "S_error", skip_serializing_if = "Option::is_none")]
    s_error: Option<f64>,
    #[serde(with = "IndicesDef")]
    at: Indices,
    #[serde(serialize_with = "opt_indices")]
    at_double: Option<Indices>,
    change_kappa_mean: Option<f64>,
    change_kappa_mean_xyt: Option<f64>,
    change_s_grid: Option<f64>,
    /// Estimated errors of `at`'s means (None on a grid under 6 cells).
    error_estimate: Option<Errors>,
}

fn opt_indices<S: serde::Serializer>(v: &Option<Indices>, s: S) -> Result<S::Ok, S::Error> {
    v.as_ref().map(crate::app::format::ser::<IndicesDef, _>).serialize(s)
}

fn run(ctx: &Ctx, common: &Common, spec: &GlobalIndices) -> Result<StudyOutput, StudyError> {
    let name = &common.name;
    let keys = common.map();
    let (matrix, mode) = (spec.matrix.0, spec.mode.0);
    let s_exact = exact_area(ctx.design);
    let estimate: Option<AreaEstimate> = match s_exact {
        Some(_) => None,
        None => Some(area_estimate(ctx.design, mode, AREA_TOLERANCE)),
    };
    // The area in the CSV, the table and the summary: exact, or estimated.
    let s_best = s_exact.or(estimate.map(|e| e.area)).unwrap_or(f64::NAN);
    let s_label = if s_exact.is_some() {
        "S exact (m²)"
    } else {
        "S (m², ± S_error)"
    };
    let at = indices(ctx, name, matrix, mode, keys.resolution, keys.samples)?;
    let at_double = if spec.convergence {
        Some(indices(
            ctx,
            &format!("{name} (2n)"),
            matrix,
            mode,
            2 * keys.resolution,
            keys.samples,
        )?)
    } else {
        None
    };
    let errors = match coarser(keys.resolution) {
        Some(ms) => {
            let n = keys.resolution;
            let mut coarse = Vec::new();
            for m in ms {
                coarse.push((
                    m,
                    indices(ctx, &format!("{name} ({m}²)"), matrix, mode, m, keys.samples)?,
                ));
            }
            let of = |f: fn(&Indices) -> f64| -> Vec<(f64, usize)> { coarse.iter().map(|(m, i)| (f(i), *m)).collect() };
            Some(Errors {
                from_resolutions: ms,
                kappa_mean: error_estimate(at.kappa_mean, n, &of(|i| i.kappa_mean)),
                kappa_mean_xyt: error_estimate(at.kappa_mean_xyt, n, &of(|i| i.kappa_mean_xyt)),
            })
        }
        None => None,
    };
    let out = Out {
        error_estimate: errors,
        matrix,
        mode,
        s_exact,
        s_estimate: estimate.map(|e| e.area),
        s_error: estimate.map(|e| e.error),
        at,
        at_double,
        change_kappa_mean: at_double.map(|d| d.kappa_mean - at.kappa_mean),
        change_kappa_mean_xyt: at_double.map(|d| d.kappa_mean_xyt - at.kappa_mean_xyt),
        change_s_grid: at_double.map(|d| d.s_grid - at.s_grid),
    };
    let json = format!("{name}.json");
    write_json(&ctx.dir.join(&json), &out)?;
    // The paper's design: `S_exact`; any other: `S` and its `S_error`.
    let mut header = vec!["resolution", if s_exact.is_some() { "S_exact" } else { "S" }];
    if estimate.is_some() {
        header.push("S_error");
    }
    header.extend(["S_grid", "kappa_mean", "kappa_mean_xyt"]);
    let mut csv = Csv::new(&header);
    for i in std::iter::once(at).chain(at_double) {
        let mut cells = vec![i.resolution.to_string(), num(s_best)];
        if let Some(e) = estimate {
            cells.push(num(e.error));
        }
        cells.extend([num(i.s_grid), num(i.kappa_mean), num(i.kappa_mean_xyt)]);
        csv.row(&cells);
    }
    let csv_name = format!("{name}.csv");
    csv.write(&ctx.dir.join(&csv_name))?;
    let pm = |v: f64, e: Option<f64>| match e {
        Some(e) if e.is_finite() => format!("{v:.6} ± {e:.1e}"),
        _ => format!("{v:.6}"),
    };
    let mut table = format!(
        "| resolution | {s_label} | S grid (m²) | mean kappa* | mean kappa over (x, y, theta) |\n|---|---|---|---|---|\n| {} | {:.6} | {:.6} | {} | {} |\n",
        at.resolution,
        s_best,
        at.s_grid,
        pm(at.kappa_mean, errors.map(|e| e.kappa_mean)),
        pm(at.kappa_mean_xyt, errors.map(|e| e.kappa_mean_xyt))
    );
    if let Some(d) = at_double {
        table += &format!(
            "| {} | {:.6} | {:.6} | {:.6} | {:.6} |\n",
            d.resolution, s_best, d.s_grid, d.kappa_mean, d.kappa_mean_xyt
        );
    }
    if let Some(e) = errors {
        table += &format!(
            "\n± the estimated errors of the means at {0}×{0} from the (x, y) grid: the larger of |v({0}) − v(m)| / ({0}/m − 1) for the same mean at m = {1} and {2}; an indicator of its order, not a bound (on test designs below the error at one resolution in six, below a third of it at one in ninety; the orientation scan's own error is not in it).\n",
            at.resolution, e.from_resolutions[0], e.from_resolutions[1]
        );
    }
    if let Some(e) = estimate {
        table += &format!(
            "\nS is not a polygon for this design: estimated by refining the cells its boundary crosses ({0}×{0} cells, {1} levels), S = {2:.6} ± {3:.2e} m².\n",
            e.cells, e.levels, e.area, e.error
        );
    }
    let summary = match out.change_kappa_mean {
        Some(c) => format!(
            "S = {s_best:.6} m², mean kappa* = {:.6} (change at 2n: {c:.2e})",
            at.kappa_mean
        ),
        None => format!(
            "S = {s_best:.6} m², mean kappa* = {}",
            pm(at.kappa_mean, errors.map(|e| e.kappa_mean))
        ),
    };
    let report = format!(
        "## {name} (global_indices)\n\nWorkspace area and mean conditioning of {} in {}.\n\n{table}",
        matrix.paper_name(),
        mode
    );
    let mut warnings = Vec::new();
    if s_best == 0.0 {
        warnings.push(format!(
            "the workspace is empty: no point is reachable with {}",
            if s_exact.is_some() {
                "these r, l and rail offset"
            } else {
                "this design"
            }
        ));
    }
    if at.kappa_mean.is_nan() {
        warnings.push(format!(
            "no reachable cell on the {0}×{0} grid: the mean conditioning is undefined (NaN)",
            at.resolution
        ));
    }
    Ok(StudyOutput {
        agreement: Vec::new(),
        warnings,
        files: vec![json, csv_name],
        summary,
        report,
    })
}
