//! What the map studies share, and the bridge from studies to
//! [`crate::plot`]: kappa* maps with progress, titles, file names, the CSV
//! and JSON forms of a map, and the files, summary and report section of a
//! single-map study.

use super::{Ctx, MapKey, MapNeed, Means, StudyError, StudyOutput, design_tag};
use crate::analysis::grid::{Grid, KappaMap, Matrix};
use crate::analysis::maps::{MapSet, Search, kappa_star_maps_for};
pub(super) use crate::analysis::maps::{coarser_resolutions as coarser, mean_error_estimate as error_estimate};
use crate::app::format::{GridDef, MatrixDef, ModeDef};
use crate::app::keys::MapKeys;
use crate::app::output::{Csv, IoError, num, write_json};
use crate::kinematics::design::Design;
use crate::kinematics::mode::WorkingMode;
use crate::kinematics::workspace::default_box;
use crate::plot::{self, PlotError};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// File names (relative to `dir`) of the plots written, or the plot error.
pub(super) fn written(r: Result<Vec<PathBuf>, PlotError>, dir: &Path) -> Result<Vec<String>, StudyError> {
    let paths = r.map_err(|e| StudyError::Plot(e.to_string()))?;
    Ok(paths
        .iter()
        .map(|p| p.strip_prefix(dir).unwrap_or(p).to_string_lossy().into_owned())
        .collect())
}

/// "kappa*(Kbar), WM1 (-,-,-) — R/r = 2, l/r = 2, R as circumradius".
pub(super) fn map_title(map: &KappaMap) -> String {
    let what = match map.fixed_theta {
        None => format!("max over theta of kappa({})", map.matrix.paper_name()),
        Some(t) => format!("kappa({}) at theta = {:.1}°", map.matrix.paper_name(), t.to_degrees()),
    };
    format!(
        "{what}, {} — {}",
        map.design.mode_label(map.mode),
        design_tag(&map.design)
    )
}

/// The grid of a map study: the given box or a square around the workspace.
pub(super) fn grid_for(design: &Design, bounds: Option<[f64; 4]>, n: usize) -> Grid {
    let [x0, x1, y0, y1] = bounds.unwrap_or_else(|| default_box(design));
    Grid::new(x0, x1, y0, y1, n, n)
}

/// The grid of a study's map keys.
pub(super) fn grid_of(design: &Design, keys: &MapKeys) -> Grid {
    grid_for(design, keys.bounds, keys.resolution)
}

/// `x,y,kappa,theta_opt`, one row per cell (NaN where unreachable).
pub(super) fn write_map_csv(map: &KappaMap, path: &Path) -> Result<(), IoError> {
    let g = &map.grid;
    let mut csv = Csv::new(&["x", "y", "kappa", "theta_opt"]);
    // A cell's x depends on its column only and its y on its row: each is
    // formatted once (the shortest round-trip digits cost ~150 ns a number;
    // the same text as formatting every cell's own).
    let xs: Vec<String> = (0..g.nx).map(|i| num(g.centre(i, 0).0)).collect();
    for j in 0..g.ny {
        let y = num(g.centre(0, j).1);
        for (i, x) in xs.iter().enumerate() {
            let k = g.index(i, j);
            csv.prefixed_nums(&[x, &y], &[map.kappa[k], map.theta[k]]);
        }
    }
    csv.write(path)
}

/// Markdown image lines for the PNGs among `files`.
pub(super) fn md_images(files: &[String], caption: &str) -> String {
    files
        .iter()
        .filter(|f| f.ends_with(".png"))
        .map(|f| format!("![{caption}]({f})\n\n"))
        .collect()
}

/// The orientation search of a study: its `samples`, or the default.
pub(super) fn search(samples: Option<usize>) -> Search {
    Search {
        samples: samples.unwrap_or(Search::default().samples),
        ..Search::default()
    }
}

/// What [`star_map`] asks the run's cache for.
pub(super) fn star_need(
    design: &Design,
    mode: WorkingMode,
    grid: Grid,
    matrices: &[Matrix],
    samples: Option<usize>,
) -> MapNeed {
    MapNeed {
        key: MapKey {
            design: design.clone(),
            mode,
            grid,
            search: search(samples),
        },
        which: Matrix::ALL.map(|m| matrices.contains(&m)),
        means_only: false,
    }
}

/// What [`star_means`] asks the run's cache for: the means of `design`'s
/// maps of `matrices` in `mode` on the default box at `n`×`n`.
pub(super) fn means_need(
    design: &Design,
    mode: WorkingMode,
    n: usize,
    matrices: &[Matrix],
    samples: Option<usize>,
) -> MapNeed {
    MapNeed {
        means_only: true,
        ..star_need(design, mode, grid_for(design, None, n), matrices, samples)
    }
}

/// The means of `design`'s kappa* maps of `matrices` (only) in `mode` on
/// the default box at `n`×`n`, from the run's cache when an earlier study
/// computed them, else computed (with what later studies will ask for at
/// the same key, kept for them); `advance` is told of every cell, computed
/// or not.
pub(super) fn star_means(
    ctx: &Ctx,
    design: &Design,
    mode: WorkingMode,
    n: usize,
    matrices: &[Matrix],
    samples: Option<usize>,
    advance: &(dyn Fn(usize) + Sync),
) -> Result<Means, StudyError> {
    let MapNeed { key, which, .. } = means_need(design, mode, n, matrices, samples);
    if let Some(m) = ctx.maps.get_means(&key, which) {
        ctx.maps.count(true);
        advance(key.grid.len());
        return Ok(m);
    }
    ctx.maps.count(false);
    let set = kappa_star_maps_for(
        design,
        mode,
        key.grid,
        &key.search,
        ctx.par,
        advance,
        ctx.maps.to_compute(&key, which),
    )
    .map_err(|e| StudyError::Invalid(e.to_string()))?;
    Ok(ctx.maps.keep_for_means(key, set, which))
}

/// kappa* maps of `matrices` (only) in `mode`, with progress: from the
/// run's cache when an earlier study computed them, else computed (with
/// what later studies will ask for at the same key, kept for them).
pub(super) fn star_map(
    ctx: &Ctx,
    label: &str,
    mode: WorkingMode,
    grid: Grid,
    matrices: &[Matrix],
    samples: Option<usize>,
) -> Result<MapSet, StudyError> {
    let MapNeed { key, which, .. } = star_need(ctx.design, mode, grid, matrices, samples);
    ctx.progress.start(label, grid.len() as u64);
    if let Some(set) = ctx.maps.get(&key, which) {
        ctx.maps.count(true);
        ctx.progress.advance(grid.len() as u64);
        ctx.progress.finish();
        return Ok(set);
    }
    ctx.maps.count(false);
    let set = kappa_star_maps_for(
        ctx.design,
        mode,
        grid,
        &key.search,
        ctx.par,
        &|n| ctx.progress.advance(n as u64),
        ctx.maps.to_compute(&key, which),
    )
    .map_err(|e| StudyError::Invalid(e.to_string()))?;
    ctx.progress.finish();
    Ok(ctx.maps.keep(key, set, which))
}

#[derive(Serialize)]
struct MapMeta {
    #[serde(with = "MatrixDef")]
    matrix: Matrix,
    #[serde(with = "ModeDef")]
    mode: WorkingMode,
    fixed_theta: Option<f64>,
    #[serde(with = "GridDef")]
    grid: Grid,
    best: Option<BestCell>,
    mean_kappa: f64,
    reachable_cells: usize,
}

#[derive(Serialize)]
struct BestCell {
    x: f64,
    y: f64,
    theta: f64,
    kappa: f64,
}

fn meta(map: &KappaMap) -> MapMeta {
    let vals: Vec<f64> = map.kappa.iter().copied().filter(|v| v.is_finite()).collect();
    MapMeta {
        matrix: map.matrix,
        mode: map.mode,
        fixed_theta: map.fixed_theta,
        grid: map.grid,
        best: map.best().map(|(p, k)| BestCell {
            x: p.x,
            y: p.y,
            theta: p.theta,
            kappa: k,
        }),
        mean_kappa: if vals.is_empty() {
            f64::NAN
        } else {
            vals.iter().sum::<f64>() / vals.len() as f64
        },
        reachable_cells: vals.len(),
    }
}

/// Writes one map: CSV, JSON metadata, PNG and SVG.
fn write_map(ctx: &Ctx, name: &str, map: &KappaMap) -> Result<Vec<String>, StudyError> {
    let csv = format!("{name}.csv");
    let json = format!("{name}.json");
    // The CSV and JSON on a thread of their own while the PNG and the SVG
    // are drawn (on two more): the CSV alone is a third of a map's writing.
    let (tables, plots) = std::thread::scope(|s| {
        let tables = s.spawn(|| -> Result<(), StudyError> {
            write_map_csv(map, &ctx.dir.join(&csv))?;
            write_json(&ctx.dir.join(&json), &meta(map))?;
            Ok(())
        });
        let plots = written(plot::kappa_map(map, &map_title(map), &ctx.dir.join(name)), ctx.dir);
        // A panic there is a bug: it goes on as the panic it was.
        let tables = tables.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
        (tables, plots)
    });
    tables?;
    let mut files = vec![csv, json];
    files.extend(plots?);
    Ok(files)
}

/// The warning for a map without a reachable cell.
pub(super) fn empty_map(map: &KappaMap) -> Option<String> {
    map.best().is_none().then(|| {
        format!(
            "{}: no reachable cell in the box [{}, {}] × [{}, {}] m, the map is empty",
            map.mode, map.grid.x0, map.grid.x1, map.grid.y0, map.grid.y1
        )
    })
}

/// The files of a map written by [`single_map_output`].
pub(super) fn map_files(name: &str) -> Vec<String> {
    super::files(name, &["csv", "json", "png", "svg"])
}

/// One line on a map: its best cell and mean.
pub(super) fn describe(map: &KappaMap) -> String {
    match map.best() {
        Some((p, k)) => {
            let m = meta(map);
            format!(
                "max {:.6} at (x, y, theta) = ({:.4}, {:.4}, {:.4}); mean {:.6} over {} reachable cells",
                k, p.x, p.y, p.theta, m.mean_kappa, m.reachable_cells
            )
        }
        None => "no reachable cell".into(),
    }
}

/// A single-map study's files, summary and report section: `lead` is the
/// sentence before the map's title.
pub(super) fn single_map_output(
    ctx: &Ctx,
    name: &str,
    kind: &str,
    lead: &str,
    map: &KappaMap,
) -> Result<StudyOutput, StudyError> {
    let files = write_map(ctx, name, map)?;
    let report = format!(
        "## {name} ({kind})\n\n{lead}{}.\n\n{}",
        map_title(map),
        md_images(&files, &map_title(map))
    );
    Ok(StudyOutput {
        agreement: Vec::new(),
        warnings: empty_map(map).into_iter().collect(),
        summary: describe(map),
        files,
        report,
    })
}
