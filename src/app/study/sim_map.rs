//! `kind = "sim_map"`: the static probe at every reachable cell of a grid,
//! three simulated kappa(Kbar) (from the stiffness, the actuator forces and
//! the kinematic Jacobian, see [`super::probing`]) beside the analytic map,
//! error maps and statistics by band of analytic kappa.

use super::figures::{grid_of, md_images, star_map, star_need, written};
use super::probing::{opt, probes, sim_kappas, status_cell};
use super::{Agreement, Common, Ctx, MapNeed, RunsOn, Shared, Spec, StudyError, StudyOutput, design_tag, files};
use crate::analysis::grid::{Grid, KappaMap, Matrix};
use crate::analysis::maps::fixed_orientation_maps;
use crate::app::format::{Mode, ProbeSettingsDef};
use crate::app::keys::{KeyError, MapRule, OrientationRule, ProbeKeys, Stiffness};
use crate::app::output::{Csv, flag, num, write_json_sorted};
use crate::kinematics::design::Design;
use crate::kinematics::geometry::Pose;
use crate::kinematics::mode::WorkingMode;
use crate::plot::{self, FieldPanel};
use crate::sim::{ProbeResult, ProbeSettings};
use serde::{Deserialize, Serialize};

/// `kind = "sim_map"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimMap {
    /// Working mode 1..8.
    pub mode: Mode,
    /// Actuator stiffness (N/m): one value or three.
    pub k: Stiffness,
    /// Solver and probe settings.
    #[serde(default)]
    pub sim: ProbeKeys,
}

impl Spec for SimMap {
    const KIND: &'static str = "sim_map";
    const SHARED: Shared = Shared {
        r_is: true,
        map: Some(MapRule {
            resolution: 25,
            max_resolution: 401,
            per_cell: ": one probe per cell",
            bounds: true,
            samples: false,
        }),
        orientation: OrientationRule::Optional,
    };

    const RUNS_ON: RunsOn = RunsOn::Any;

    fn validate(&self, common: &Common, design: &Design) -> Result<(), KeyError> {
        super::check_family_modes(design, "mode", [self.mode.0])?;
        let n = common.map().resolution as f64;
        self.sim.check(self.k, n * n, "resolution")
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        let name = &common.name;
        let mut out = files(name, &["csv", "json", "png", "svg"]);
        out.extend(files(&format!("{name}_errors"), &["png", "svg"]));
        out
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        run(ctx, common, self)
    }

    fn map_needs(&self, common: &Common) -> Vec<MapNeed> {
        if common.theta.is_some() {
            return Vec::new();
        }
        let grid = grid_of(&common.design, &common.map());
        vec![star_need(&common.design, self.mode.0, grid, &[Matrix::K], None)]
    }
}

/// Bands of analytic kappa for the statistics.
const BANDS: [(f64, f64); 4] = [(0.0, 0.1), (0.1, 0.3), (0.3, 0.6), (0.6, 1.0 + 1e-12)];

/// Max, median, 95th percentile and count of some errors.
#[derive(Debug, Clone, Copy, Serialize)]
struct Stats {
    count: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    max: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    median: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    p95: Option<f64>,
}

impl Stats {
    /// The statistics of `v` (NaN-free).
    fn of(mut v: Vec<f64>) -> Stats {
        if v.is_empty() {
            return Stats {
                count: 0,
                max: None,
                median: None,
                p95: None,
            };
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
        Stats {
            count: v.len(),
            max: Some(v[v.len() - 1]),
            median: Some(q(0.5)),
            p95: Some(q(0.95)),
        }
    }

    /// max / median / p95 for the report.
    fn triple(&self) -> String {
        format!("{} / {} / {}", sci(self.max), sci(self.median), sci(self.p95))
    }
}

fn sci(v: Option<f64>) -> String {
    v.map_or("—".into(), |x| format!("{x:.2e}"))
}

/// The statistics of one band of analytic kappa (or of every cell).
#[derive(Debug, Clone, Copy, Serialize)]
struct Band {
    cells: usize,
    force: Stats,
    force_matrix_rel_err: Stats,
    jacobian: Stats,
    #[serde(skip_serializing_if = "Option::is_none")]
    kappa_from: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    kappa_to: Option<f64>,
    stiffness: Stats,
    unsettled: usize,
}

/// `<name>.json` (keys in alphabetical order, as written).
#[derive(Serialize)]
struct SimMapFile<'a> {
    by_band: &'a [Band],
    fixed_theta: Option<f64>,
    k: [f64; 3],
    mode: Mode,
    overall: &'a Band,
    resolution: usize,
    #[serde(with = "ProbeSettingsDef")]
    settings: &'a ProbeSettings,
}

/// The simulated estimates and their errors, per cell.
struct Measured {
    /// Simulated kappa(Kbar): stiffness, force, Jacobian.
    sim: [Vec<f64>; 3],
    /// |sim - reference| of each.
    err: [Vec<f64>; 3],
    /// F_sim against -K⁻ᵀ, relative Frobenius.
    force_err: Vec<f64>,
    /// Probes that did not settle.
    unsettled: Vec<bool>,
}

impl Measured {
    /// The statistics of the cells `in_band` selects.
    fn band(&self, cells: &[usize], in_band: impl Fn(usize) -> bool, range: Option<(f64, f64)>) -> Band {
        let pick = |v: &Vec<f64>| {
            Stats::of(
                cells
                    .iter()
                    .filter(|&&c| in_band(c))
                    .map(|&c| v[c])
                    .filter(|v| v.is_finite())
                    .collect(),
            )
        };
        Band {
            kappa_from: range.map(|r| r.0),
            kappa_to: range.map(|r| r.1.min(1.0)),
            cells: cells.iter().filter(|&&c| in_band(c)).count(),
            unsettled: cells.iter().filter(|&&c| in_band(c) && self.unsettled[c]).count(),
            stiffness: pick(&self.err[0]),
            force: pick(&self.err[1]),
            jacobian: pick(&self.err[2]),
            force_matrix_rel_err: pick(&self.force_err),
        }
    }
}

/// The CSV of the probed cells, and the simulated estimates and errors.
fn measure(
    ctx: &Ctx,
    k: [f64; 3],
    grid: &Grid,
    analytic: &KappaMap,
    cells: &[usize],
    results: &[ProbeResult],
) -> (Csv, Measured) {
    let n = grid.len();
    let mut m = Measured {
        sim: [vec![f64::NAN; n], vec![f64::NAN; n], vec![f64::NAN; n]],
        err: [vec![f64::NAN; n], vec![f64::NAN; n], vec![f64::NAN; n]],
        force_err: vec![f64::NAN; n],
        unsettled: vec![false; n],
    };
    let mut csv = Csv::new(&[
        "x",
        "y",
        "theta",
        "kappa_K",
        "kappa_K_sim_stiffness",
        "kappa_K_sim_force",
        "kappa_K_sim_jacobian",
        "converged",
        "compliance_rel_err",
        "force_rel_err",
        "jacobian_rel_err",
        "steps",
        "status",
    ]);
    // With unequal k_i the stiffness estimate is sqrt(kappa(Kbar_x)), not
    // kappa(Kbar): compare it with its own analytic value.
    let equal_k = k[0] == k[1] && k[1] == k[2];
    for (&c, r) in cells.iter().zip(results) {
        let ks = sim_kappas(r, ctx.design.char_len());
        let ka = analytic.kappa[c];
        let reference = [
            if equal_k {
                ka
            } else {
                r.kappa_kx_sqrt.unwrap_or(f64::NAN)
            },
            ka,
            ka,
        ];
        if r.converged {
            for e in 0..3 {
                if let Some(v) = ks[e] {
                    m.sim[e][c] = v;
                    m.err[e][c] = (v - reference[e]).abs();
                }
            }
            m.force_err[c] = r.forces_rel_err.unwrap_or(f64::NAN);
        } else {
            m.unsettled[c] = true;
        }
        let (x, y) = grid.centre(c % grid.nx, c / grid.nx);
        csv.row(&[
            num(x),
            num(y),
            num(r.pose.theta),
            num(ka),
            opt(ks[0]),
            opt(ks[1]),
            opt(ks[2]),
            flag(r.converged),
            opt(r.compliance_rel_err),
            opt(r.forces_rel_err),
            opt(r.jacobian_rel_err),
            r.steps.to_string(),
            status_cell(r),
        ]);
    }
    (csv, m)
}

/// The analytic map: kappa* of Kbar with its maximising theta, or kappa at
/// the fixed theta.
fn analytic_map(
    ctx: &Ctx,
    name: &str,
    mode: WorkingMode,
    grid: Grid,
    fixed: Option<f64>,
) -> Result<KappaMap, StudyError> {
    Ok(match fixed {
        None => star_map(ctx, &format!("{name} analytic"), mode, grid, &[Matrix::K], None)?.maps[2].clone(),
        Some(theta) => fixed_orientation_maps(ctx.design, mode, grid, theta, ctx.par)[2].clone(),
    })
}

/// The figures: the analytic map and the three simulated ones side by
/// side, then the errors in log scale. Returns the first figure's title.
#[allow(clippy::too_many_arguments)]
fn figures(
    ctx: &Ctx,
    name: &str,
    mode: WorkingMode,
    grid: &Grid,
    analytic: &KappaMap,
    m: &Measured,
    orient: &str,
    files: &mut Vec<String>,
) -> Result<String, StudyError> {
    let as_map = |values: &Vec<f64>| KappaMap {
        kappa: values.clone(),
        ..analytic.clone()
    };
    let maps = [
        analytic.clone(),
        as_map(&m.sim[0]),
        as_map(&m.sim[1]),
        as_map(&m.sim[2]),
    ];
    let refs: Vec<&KappaMap> = maps.iter().collect();
    let titles = [
        "analytic kappa(Kbar)".to_string(),
        "sim: sqrt kappa(T C T)".to_string(),
        "sim: kappa(F T), forces".to_string(),
        "sim: kappa(T J), Jacobian".to_string(),
    ];
    let title = format!(
        "Simulated against analytic kappa(Kbar), {mode}, {orient} — {}",
        design_tag(ctx.design)
    );
    files.extend(written(
        plot::kappa_map_panels(&refs, &titles, &title, &ctx.dir.join(name)),
        ctx.dir,
    )?);
    let panel = |title: &str, values| FieldPanel {
        title: title.into(),
        values,
        flagged: &m.unsettled,
    };
    let panels: Vec<FieldPanel> = vec![
        panel("|stiffness − analytic|", &m.err[0]),
        panel("|forces − analytic|", &m.err[1]),
        panel("|Jacobian − analytic|", &m.err[2]),
        panel("F_sim vs −K⁻ᵀ, rel. Frobenius", &m.force_err),
    ];
    let etitle =
        format!("Errors of the simulated kappa(Kbar) and force transmission, {mode} (× = probe did not settle)");
    files.extend(written(
        plot::field_map_panels(
            ctx.design,
            grid,
            &panels,
            "error",
            None,
            &etitle,
            &ctx.dir.join(format!("{name}_errors")),
        ),
        ctx.dir,
    )?);
    Ok(title)
}

/// The report's table of the statistics by band.
fn band_table(by_band: &[Band], overall: &Band) -> String {
    let mut table = String::from(
        "| analytic kappa(Kbar) | cells | unsettled | stiffness: max / median / p95 | forces: max / median / p95 | Jacobian: max / median / p95 | F rel. err max |\n|---|---|---|---|---|---|---|\n",
    );
    let json_num = |v: f64| serde_json::to_string(&v).unwrap_or_default();
    for b in by_band.iter().chain(std::iter::once(overall)) {
        let range = match (b.kappa_from, b.kappa_to) {
            (Some(lo), Some(hi)) => format!("[{}, {})", json_num(lo), json_num(hi)),
            _ => "all".into(),
        };
        table += &format!(
            "| {range} | {} | {} | {} | {} | {} | {} |\n",
            b.cells,
            b.unsettled,
            b.stiffness.triple(),
            b.force.triple(),
            b.jacobian.triple(),
            sci(b.force_matrix_rel_err.max)
        );
    }
    table
}

fn run(ctx: &Ctx, common: &Common, s: &SimMap) -> Result<StudyOutput, StudyError> {
    let name = &common.name;
    let mode = s.mode.0;
    let resolution = common.map().resolution;
    let k = s.k.values();
    let settings = s.sim.settings(k);
    let grid = grid_of(ctx.design, &common.map());
    let fixed = common.theta;
    let analytic = analytic_map(ctx, name, mode, grid, fixed)?;
    let cells: Vec<usize> = (0..grid.len()).filter(|&c| analytic.kappa[c].is_finite()).collect();
    let poses: Vec<(Pose, WorkingMode)> = cells
        .iter()
        .map(|&c| {
            let (x, y) = grid.centre(c % grid.nx, c / grid.nx);
            (Pose::new(x, y, analytic.theta[c]), mode)
        })
        .collect();
    let results = probes(ctx, &format!("{name} probes"), &poses, &settings);
    let (csv, m) = measure(ctx, k, &grid, &analytic, &cells, &results);
    let csv_name = format!("{name}.csv");
    csv.write(&ctx.dir.join(&csv_name))?;

    // Statistics of |kappa_sim - kappa| by band of analytic kappa.
    let by_band: Vec<Band> = BANDS
        .iter()
        .map(|&(lo, hi)| {
            m.band(
                &cells,
                |c| analytic.kappa[c] >= lo && analytic.kappa[c] < hi,
                Some((lo, hi)),
            )
        })
        .collect();
    let overall = m.band(&cells, |_| true, None);
    let json_name = format!("{name}.json");
    write_json_sorted(
        &ctx.dir.join(&json_name),
        &SimMapFile {
            mode: s.mode,
            k,
            resolution,
            fixed_theta: fixed,
            settings: &settings,
            overall: &overall,
            by_band: &by_band,
        },
    )?;

    let orient = match fixed {
        None => "at the orientation maximising kappa(Kbar)".to_string(),
        Some(t) => format!("at theta = {:.1}°", t.to_degrees()),
    };
    let mut files = vec![csv_name, json_name];
    let title = figures(ctx, name, mode, &grid, &analytic, &m, &orient, &mut files)?;
    let table = band_table(&by_band, &overall);
    let worst = [overall.stiffness.max, overall.force.max, overall.jacobian.max]
        .iter()
        .map(|m| m.unwrap_or(f64::NAN))
        .fold(f64::NAN, f64::max);
    let summary = format!(
        "{} cells probed, {} unsettled; worst |kappa_sim - kappa| {:.2e} (stiffness {}, force {}, Jacobian {})",
        cells.len(),
        overall.unsettled,
        worst,
        sci(overall.stiffness.max),
        sci(overall.force.max),
        sci(overall.jacobian.max)
    );
    let report = format!(
        "## {name} (sim_map)\n\nThe static probe at every reachable cell of a {resolution}×{resolution} grid in {mode}, {orient}, k = {k:?} {}; three simulated estimates of kappa(Kbar) (from the stiffness, the actuator forces and the kinematic Jacobian) beside the analytic map, and their errors. Statistics of |kappa_sim - kappa| by band of analytic kappa:\n\n{table}\n{}",
        ctx.design.family().stiffness_unit(),
        md_images(&files, &title)
    );
    let agreement = vec![Agreement {
        study: name.clone(),
        what: format!("kappa(Kbar) map, {mode}"),
        range: format!(
            "{} cells, analytic kappa {:.1e}..{:.2}",
            cells.len(),
            cells.iter().map(|&c| analytic.kappa[c]).fold(f64::NAN, f64::min),
            cells.iter().map(|&c| analytic.kappa[c]).fold(f64::NAN, f64::max)
        ),
        worst: format!(
            "|Δkappa| ≤ {:.1e}; F rel. err ≤ {}",
            worst,
            sci(overall.force_matrix_rel_err.max)
        ),
        frontier: if cells.is_empty() {
            "no cell probed".into()
        } else if overall.unsettled == 0 {
            "every probe settled".into()
        } else {
            format!("{} probes did not settle", overall.unsettled)
        },
    }];
    let mut warnings = Vec::new();
    if cells.is_empty() {
        warnings.push(format!(
            "no reachable cell in the box [{}, {}] × [{}, {}] m: nothing was probed",
            grid.x0, grid.x1, grid.y0, grid.y1
        ));
    }
    if overall.unsettled > 0 {
        warnings.push(format!(
            "{} of {} probes did not settle",
            overall.unsettled,
            cells.len()
        ));
    }
    warnings.extend(super::sim_probe::measured_nothing(&results));
    Ok(StudyOutput {
        warnings,
        files,
        summary,
        report,
        agreement,
    })
}
