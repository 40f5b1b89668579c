//! `kind = "singularity_approach"`: probes on walks towards a parallel and
//! a serial singularity ([`crate::analysis::approach`]), with the validity
//! frontier of the simulation and the growth rates the statics predict.

use super::figures::{md_images, written};
use super::probing::{opt, probes, status_cell};
use super::{Agreement, Common, Ctx, RunsOn, Shared, Spec, StudyError, StudyOutput, design_tag, files};
use crate::analysis::approach::{Approach, Target, approach, check_direction, check_walk};
use crate::app::format::{Mode, ProbeSettingsDef, ProbeStatusDef, Ser, TargetDef, ser};
use crate::app::keys::{Fixed, KeyError, OrientationRule, ProbeKeys, Stiffness, check_pose, numbers};
use crate::app::output::{Csv, flag, num, write_json_sorted};
use crate::kinematics::design::{Design, Family};
use crate::kinematics::error::number;
use crate::kinematics::geometry::{Pose, Rows, V2, from_rows};
use crate::kinematics::mode::WorkingMode;
use crate::plot::{self, Series};
use crate::sim::{ProbeResult, ProbeSettings, ProbeStatus};
use serde::{Deserialize, Serialize};

fn default_leg() -> usize {
    1
}

fn default_kappa_min() -> f64 {
    1e-4
}

fn default_per_decade() -> usize {
    2
}

/// `kind = "singularity_approach"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SingularityApproach {
    /// Working mode 1..8.
    pub mode: Mode,
    /// Actuator stiffness (N/m).
    pub k: Stiffness,
    /// Start pose `[x, y, theta]` (default: the best-conditioned pose of the mode).
    #[serde(default)]
    pub start: Option<Fixed<3>>,
    /// Leg 1..3 of the serial approach (default 1).
    #[serde(default = "default_leg")]
    pub leg: usize,
    /// Direction `[dx, dy]` of the parallel approach (default: towards the
    /// nearest det A = 0 clear of serial singularities).
    #[serde(default)]
    pub direction: Option<Fixed<2>>,
    /// Where the walks stop (default 1e-4).
    #[serde(default = "default_kappa_min")]
    pub kappa_min: f64,
    /// Points per factor 10 of kappa (default 2).
    #[serde(default = "default_per_decade")]
    pub per_decade: usize,
    /// Solver and probe settings.
    #[serde(default)]
    pub sim: ProbeKeys,
}

impl Spec for SingularityApproach {
    const KIND: &'static str = "singularity_approach";
    const SHARED: Shared = Shared {
        r_is: false,
        map: None,
        orientation: OrientationRule::None,
    };
    const RUNS_ON: RunsOn = RunsOn::Any;

    fn validate(&self, _: &Common, design: &Design) -> Result<(), KeyError> {
        super::check_family_modes(design, "mode", [self.mode.0])?;
        if let Some(p) = &self.start {
            check_pose("start", None, p)?;
        }
        if !(1..=3).contains(&self.leg) {
            return Err(KeyError::new("leg", format!("{} (expected a leg 1..3)", self.leg)));
        }
        if let Some(d) = self.direction {
            check_direction(d.0).map_err(|m| KeyError::new("direction", m))?;
        }
        check_walk(self.kappa_min, self.per_decade).map_err(|m| {
            let key = if m.starts_with("kappa_min") {
                "kappa_min"
            } else {
                "per_decade"
            };
            KeyError::new(key, m)
        })?;
        // Two walks, each at most per_decade points per decade of kappa
        // from 1 down to kappa_min.
        let decades = (1.0 / self.kappa_min).log10();
        let points = 2.0 * (self.per_decade as f64 * decades).ceil() + 2.0;
        let count = if self.per_decade as f64 / default_per_decade() as f64 >= decades / 4.0 {
            "per_decade"
        } else {
            "kappa_min"
        };
        self.sim.check(self.k, points, count)?;
        self.check_start(design)
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        let name = &common.name;
        let mut out = files(name, &["csv", "json"]);
        out.extend(files(&format!("{name}_errors"), &["png", "svg"]));
        out.extend(files(&format!("{name}_growth"), &["png", "svg"]));
        out
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        run(ctx, &common.name, self)
    }
}

/// The quantities whose growth near a singularity the statics predict, at
/// one point of a walk: `[analytic, simulated]` each.
#[derive(Debug, Clone, Copy)]
struct Quantities {
    /// |C| (Frobenius).
    c: [Option<f64>; 2],
    /// |F| (Frobenius).
    f: [Option<f64>; 2],
    /// |row i of F·T|: force of the walked leg per unit normalised wrench.
    f_leg: [Option<f64>; 2],
    /// Stiffness along the walked leg, rotation blocked (serial walks).
    k_leg: [Option<f64>; 2],
}

/// Selects one quantity of a point.
type Pick = fn(&Quantities) -> [Option<f64>; 2];

/// Least-squares slope of log|y| against log x over the points with x <= x_max.
fn slope(points: &[(f64, f64)], x_max: f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x <= x_max && *x > 0.0 && y.is_finite() && *y != 0.0)
        .map(|&(x, y)| (x.ln(), y.abs().ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The asymptotic regime for the growth-rate fits.
const ASYMPTOTIC: f64 = 1e-2;
/// Error thresholds of the validity frontier.
const FRONTIERS: [f64; 2] = [1e-3, 1e-1];

/// The largest analytic kappa, walking down, at which the simulated
/// compliance is off by more than `tol` (settled or not: an unsettled probe
/// still gives the simulator's best number) or could not be measured.
fn frontier(walk: &[(f64, &ProbeResult)], tol: f64) -> Option<f64> {
    walk.iter()
        .find(|(_, r)| r.compliance_rel_err.is_none_or(|e| e > tol))
        .map(|(k, _)| *k)
}

/// The largest analytic kappa, walking down, at which a probe did not settle.
fn unsettled_from(walk: &[(f64, &ProbeResult)]) -> Option<f64> {
    walk.iter().find(|(_, r)| !r.converged).map(|(k, _)| *k)
}

/// One probed point of a walk in `<name>.json`.
#[derive(Serialize)]
struct PointRecord<'a> {
    compliance_norm: Option<f64>,
    compliance_norm_sim: Option<f64>,
    compliance_rel_err: Option<f64>,
    converged: bool,
    #[serde(rename = "det_A")]
    det_a: f64,
    distance: f64,
    f_leg_norm: Option<f64>,
    f_leg_norm_sim: Option<f64>,
    force_norm: Option<f64>,
    force_norm_sim: Option<f64>,
    force_rel_err: Option<f64>,
    #[serde(rename = "kappa_K")]
    kappa_k: f64,
    #[serde(rename = "kappa_K_sim")]
    kappa_k_sim: Option<f64>,
    leg_stiffness: Option<f64>,
    leg_stiffness_sim: Option<f64>,
    m: [f64; 3],
    message: &'a Option<String>,
    pose: [f64; 3],
    status: Ser<'a, ProbeStatus, ProbeStatusDef>,
    steps: u64,
}

/// A fitted growth rate in `<name>.json`.
#[derive(Serialize)]
struct GrowthRecord {
    fit_below_kappa: f64,
    quantity: &'static str,
    slope_analytic: Option<f64>,
    slope_sim: Option<f64>,
}

/// One walk in `<name>.json`.
#[derive(Serialize)]
struct WalkRecord<'a> {
    approach: String,
    direction: [f64; 2],
    first_unsettled_kappa: Option<f64>,
    #[serde(rename = "frontier_1e-1")]
    frontier_1e_1: Option<f64>,
    #[serde(rename = "frontier_1e-3")]
    frontier_1e_3: Option<f64>,
    growth: Vec<GrowthRecord>,
    points: Vec<PointRecord<'a>>,
    singular_pose: [f64; 3],
    start: [f64; 3],
    started_beyond_parallel_crossing_at_distance: Option<f64>,
    #[serde(with = "TargetDef")]
    target: Target,
}

/// A walk that could not be built.
#[derive(Serialize)]
struct FailedWalk<'a> {
    approach: &'a str,
    error: &'a str,
}

/// `<name>.json` (keys in alphabetical order, as written).
#[derive(Serialize)]
struct ApproachFile<'a> {
    failed_walks: Vec<FailedWalk<'a>>,
    k: [f64; 3],
    mode: Mode,
    #[serde(with = "ProbeSettingsDef")]
    settings: &'a ProbeSettings,
    walks: Vec<&'a WalkRecord<'a>>,
}

impl SingularityApproach {
    /// The start pose: the one given, or the best-conditioned pose of the
    /// mode (None: the mode has no reachable pose in this design).
    fn start_pose(&self, d: &Design) -> Option<Pose> {
        match self.start {
            Some(p) => Some(Pose::new(p[0], p[1], p[2])),
            None => d.best_conditioned(self.mode.0).map(|b| b.pose),
        }
    }

    /// What `run` depends on that the input decides: a given start must be
    /// reachable, well enough conditioned to walk down from, and at least
    /// one of the two walks must be buildable from it (or from the default
    /// start). A design whose mode has no pose at all is left to `run`,
    /// which warns.
    fn check_start(&self, d: &Design) -> Result<(), KeyError> {
        let mode = self.mode.0;
        if let Some(p) = self.start {
            let pose = Pose::new(p[0], p[1], p[2]);
            let j = d.jacobians_at(pose, mode).ok_or_else(|| {
                let why = d
                    .inverse(pose, mode)
                    .err()
                    .map_or_else(String::new, |e| format!(": {e}"));
                KeyError::new(
                    "start",
                    format!(
                        "{} is not reachable in {mode}{why} (expected a pose of the workspace to walk from)",
                        numbers(&p.0)
                    ),
                )
            })?;
            let kappa = j.kappas()[2];
            if kappa.is_nan() || kappa <= self.kappa_min {
                return Err(KeyError::new(
                    "start",
                    format!(
                        "{}: kappa(Kbar) there is {kappa:.3e}, not above kappa_min = {} (expected a pose better conditioned than where the walks stop; a singular pose has kappa 0)",
                        numbers(&p.0),
                        number(self.kappa_min)
                    ),
                ));
            }
        }
        let Some(start) = self.start_pose(d) else {
            return Ok(());
        };
        let (walks, failed) = walks_from(d, self, start);
        if walks.is_empty() {
            let why: Vec<String> = failed.iter().map(|(n, e)| format!("{n}: {e}")).collect();
            let from = match self.start {
                Some(p) => numbers(&p.0),
                None => format!(
                    "the default start ({}, the best-conditioned pose of {mode})",
                    numbers(&[start.x, start.y, start.theta])
                ),
            };
            return Err(KeyError::new(
                "start",
                format!(
                    "no walk can be built from {from} ({}; expected a start from which at least one walk reaches its singularity)",
                    why.join("; ")
                ),
            ));
        }
        Ok(())
    }
}

/// The walks that could be built, each with its name.
type Walks = Vec<(String, Approach)>;

/// A growth quantity and its fitted slopes, analytic and simulated.
type Growth = (&'static str, Option<f64>, Option<f64>);

/// The walks asked for, and those that cannot be built with the reason (a
/// walk that cannot be built is reported, and the other still runs; that
/// one can be built is checked by `validate`).
fn walks_from(d: &Design, s: &SingularityApproach, start: Pose) -> (Walks, Vec<(String, String)>) {
    let mode = s.mode.0;
    let mut walks: Vec<(String, Approach)> = Vec::new();
    let mut failed: Vec<(String, String)> = Vec::new();
    for (name, target, dir) in [
        ("parallel".to_string(), Target::Parallel, s.direction.map(|d| d.0)),
        (format!("serial_leg{}", s.leg), Target::Serial { leg: s.leg - 1 }, None),
    ] {
        match approach(d, mode, start, target, dir, s.kappa_min, s.per_decade) {
            Ok(a) => walks.push((name, a)),
            Err(e) => failed.push((name, e.to_string())),
        }
    }
    (walks, failed)
}

/// The growth quantities of every probe of a walk.
fn quantities(
    d: &Design,
    mode: WorkingMode,
    leg: usize,
    walk: &Approach,
    start: Pose,
    results: &[ProbeResult],
) -> Vec<Quantities> {
    // Direction of leg `leg` (the load it carries at m_i = 0).
    let u: Option<V2> = d
        .inverse(walk.singular, mode)
        .or_else(|_| d.inverse(walk.points.last().map_or(start, |p| p.pose), mode))
        .map(|q| q.l[leg] / q.l[leg].norm())
        .ok();
    let serial = matches!(walk.target, Target::Serial { .. });
    let leg_stiffness = |c: &Rows| -> f64 {
        // Cartesian stiffness along the leg, the platform's rotation
        // blocked: [u, 0]ᵀ·K_x·[u, 0] with K_x = C⁻¹. It grows as
        // k_i·(l_i·u)²/m_i²; with the rotation free it would stay bounded
        // wherever the leg's line misses P. Meaningless on a parallel walk.
        let Some(u) = u.filter(|_| serial) else { return f64::NAN };
        from_rows(c).try_inverse().map_or(f64::NAN, |kx| {
            let v = nalgebra::Vector3::new(u.x, u.y, 0.0);
            (v.transpose() * kx * v)[(0, 0)]
        })
    };
    // |f_i| per unit normalised wrench: row i of F·T (N/N throughout).
    let row_norm = |f: &Rows| (f[leg][0].powi(2) + f[leg][1].powi(2) + (f[leg][2] * d.char_len()).powi(2)).sqrt();
    let norm = |m: &Rows| from_rows(m).norm();
    let pair = |an: Option<Rows>, sim: Option<Rows>, f: &dyn Fn(&Rows) -> f64| [an.map(|m| f(&m)), sim.map(|m| f(&m))];
    results
        .iter()
        .map(|r| Quantities {
            c: pair(r.compliance, r.compliance_sim, &norm),
            f: pair(r.forces, r.forces_sim, &norm),
            f_leg: pair(r.forces, r.forces_sim, &row_norm),
            k_leg: pair(r.compliance, r.compliance_sim, &leg_stiffness),
        })
        .collect()
}

/// What one probed walk contributes to the files, the figures and the report.
struct WalkOutcome<'a> {
    record: WalkRecord<'a>,
    table: String,
    agreement: Agreement,
    errors: Vec<Series>,
    growth: Vec<Series>,
}

/// The points of a walk as CSV rows and JSON records.
fn point_rows<'a>(
    name: &str,
    walk: &Approach,
    results: &'a [ProbeResult],
    qs: &[Quantities],
    csv: &mut Csv,
) -> Vec<PointRecord<'a>> {
    let mut pts = Vec::new();
    for ((p, r), q) in walk.points.iter().zip(results).zip(qs) {
        let ks = r.kappa_k_sim;
        csv.row(&[
            name.to_string(),
            num(p.pose.x),
            num(p.pose.y),
            num(p.pose.theta),
            num(p.distance),
            num(p.kappa_k),
            opt(ks),
            num(p.det_a),
            num(p.diag_b[0]),
            num(p.diag_b[1]),
            num(p.diag_b[2]),
            opt(q.c[0]),
            opt(q.c[1]),
            opt(r.compliance_rel_err),
            opt(q.f[0]),
            opt(q.f[1]),
            opt(r.forces_rel_err),
            opt(q.f_leg[0]),
            opt(q.f_leg[1]),
            opt(q.k_leg[0]),
            opt(q.k_leg[1]),
            r.steps.to_string(),
            flag(r.converged),
            status_cell(r),
        ]);
        pts.push(PointRecord {
            pose: [p.pose.x, p.pose.y, p.pose.theta],
            distance: p.distance,
            kappa_k: p.kappa_k,
            kappa_k_sim: ks,
            det_a: p.det_a,
            m: p.diag_b,
            compliance_norm: q.c[0],
            compliance_norm_sim: q.c[1],
            compliance_rel_err: r.compliance_rel_err,
            force_norm: q.f[0],
            force_norm_sim: q.f[1],
            force_rel_err: r.forces_rel_err,
            f_leg_norm: q.f_leg[0],
            f_leg_norm_sim: q.f_leg[1],
            leg_stiffness: q.k_leg[0],
            leg_stiffness_sim: q.k_leg[1],
            steps: r.steps,
            converged: r.converged,
            status: ser(&r.status),
            message: &r.message,
        });
    }
    pts
}

/// The simulated error along a walk, settled probes only (or the unsettled
/// ones only), as a curve against analytic kappa.
fn error_series(
    label: String,
    walk: &Approach,
    results: &[ProbeResult],
    settled: bool,
    pick: fn(&ProbeResult) -> Option<f64>,
) -> Series {
    Series {
        name: label,
        x: walk.points.iter().map(|p| p.kappa_k).collect(),
        y: results
            .iter()
            .map(|r| {
                if r.converged == settled {
                    pick(r).unwrap_or(f64::NAN)
                } else {
                    f64::NAN
                }
            })
            .collect(),
    }
}

/// Growth rates against kappa in the asymptotic regime, analytic and
/// simulated (settled probes only); and their curves for the plot.
fn growth(name: &str, walk: &Approach, results: &[ProbeResult], qs: &[Quantities]) -> (Vec<Growth>, Vec<Series>) {
    let serial = matches!(walk.target, Target::Serial { .. });
    let picks: [(&'static str, &str, Pick); 2] = if serial {
        [
            ("|f_i| per unit wrench", "|f_i| per unit wrench", |q| q.f_leg),
            ("stiffness along leg i", "stiffness along leg (N/m)", |q| q.k_leg),
        ]
    } else {
        [
            ("|C| (compliance)", "|C| (m/N)", |q| q.c),
            ("|F| (actuator forces)", "|F| (N/N)", |q| q.f),
        ]
    };
    let x: Vec<f64> = walk.points.iter().map(|p| p.kappa_k).collect();
    let mut growth: Vec<Growth> = Vec::new();
    let mut growth_series = Vec::new();
    for (what, label, pick) in picks {
        let fit = |side: usize| -> Option<f64> {
            let pts: Vec<(f64, f64)> = x
                .iter()
                .zip(qs)
                .zip(results)
                .filter(|(_, r)| side == 0 || r.converged)
                .filter_map(|((&k, q), _)| pick(q)[side].map(|v| (k, v)))
                .collect();
            slope(&pts, ASYMPTOTIC)
        };
        growth.push((what, fit(0), fit(1)));
        for (side, tag) in [(0, "analytic"), (1, "sim")] {
            growth_series.push(Series {
                name: format!("{name}: {label}, {tag}"),
                x: x.clone(),
                y: qs.iter().map(|q| pick(q)[side].unwrap_or(f64::NAN)).collect(),
            });
        }
    }
    (growth, growth_series)
}

/// The walk's rows of the report's table: one per growth quantity, the
/// walk's own columns on the first.
fn table_rows(
    name: &str,
    walk: &Approach,
    growth: &[Growth],
    settled: usize,
    unsettled: Option<f64>,
    fr: &[Option<f64>],
    fmt_fr: &dyn Fn(&Option<f64>) -> String,
) -> String {
    let mut table = String::new();
    for (i, (what, a, b)) in growth.iter().enumerate() {
        let opt_s = |v: &Option<f64>| v.map_or("—".into(), |v| format!("{v:.3}"));
        let first = i == 0;
        let only_first = |v: String| if first { v } else { String::new() };
        table += &format!(
            "| {} | {} | {} | {} | {} | {} | {what} | {} | {} |\n",
            only_first(name.to_string()),
            only_first(walk.points.first().map_or("—".into(), |p| format!("{:.3}", p.kappa_k))),
            only_first(walk.points.len().to_string()),
            only_first(match unsettled {
                None => format!("all {settled}"),
                Some(k) => format!("{settled}; not from kappa = {k:.1e}"),
            }),
            only_first(fmt_fr(&fr[0])),
            only_first(fmt_fr(&fr[1])),
            opt_s(a),
            opt_s(b)
        );
    }
    table
}

/// Probes one walk and measures its frontier and growth rates.
fn probe_walk<'a>(
    ctx: &Ctx,
    study: &str,
    s: &SingularityApproach,
    (name, walk): &(String, Approach),
    start: Pose,
    results: &'a [ProbeResult],
    csv: &mut Csv,
) -> WalkOutcome<'a> {
    let d = ctx.design;
    let mode = s.mode.0;
    let qs = quantities(d, mode, s.leg - 1, walk, start, results);
    let pts = point_rows(name, walk, results, &qs, csv);
    let walk_pts: Vec<(f64, &ProbeResult)> = walk.points.iter().map(|p| p.kappa_k).zip(results).collect();
    let fr: Vec<Option<f64>> = FRONTIERS.iter().map(|&t| frontier(&walk_pts, t)).collect();
    let unsettled = unsettled_from(&walk_pts);
    let (growth, growth_series) = growth(name, walk, results, &qs);
    let settled = results.iter().filter(|r| r.converged).count();
    let last_kappa = walk.points.last().map_or(f64::NAN, |p| p.kappa_k);
    let fmt_fr = |f: &Option<f64>| match f {
        None => format!("never, down to {last_kappa:.1e}"),
        Some(k) => format!("from kappa = {k:.1e}"),
    };
    let table = table_rows(name, walk, &growth, settled, unsettled, &fr, &fmt_fr);
    let agreement = Agreement {
        study: study.to_string(),
        what: format!("compliance near the {name} singularity, {mode}"),
        range: format!(
            "kappa(Kbar) {:.1e}..{:.1e}",
            walk.points.first().map_or(f64::NAN, |p| p.kappa_k),
            last_kappa
        ),
        worst: format!(
            "rel. err ≤ {:.1e} where settled",
            results
                .iter()
                .filter(|r| r.converged)
                .filter_map(|r| r.compliance_rel_err)
                .fold(f64::NAN, f64::max)
        ),
        frontier: format!(
            "error > 1e-3 {}; > 1e-1 {}; {}",
            fmt_fr(&fr[0]),
            fmt_fr(&fr[1]),
            unsettled.map_or("every probe settled".into(), |k| format!(
                "probes stop settling at kappa = {k:.1e}"
            ))
        ),
    };
    let mut errors = vec![
        error_series(format!("{name}: compliance"), walk, results, true, |r| {
            r.compliance_rel_err
        }),
        error_series(format!("{name}: forces"), walk, results, true, |r| r.forces_rel_err),
    ];
    if results.iter().any(|r| !r.converged && r.compliance_rel_err.is_some()) {
        // What the probes that did not settle still measured.
        errors.push(error_series(
            format!("{name}: compliance, not settled"),
            walk,
            results,
            false,
            |r| r.compliance_rel_err,
        ));
    }
    let record = WalkRecord {
        approach: name.clone(),
        target: walk.target,
        start: [walk.start.x, walk.start.y, walk.start.theta],
        started_beyond_parallel_crossing_at_distance: walk.parallel_crossing,
        direction: walk.direction,
        singular_pose: [walk.singular.x, walk.singular.y, walk.singular.theta],
        frontier_1e_3: fr[0],
        frontier_1e_1: fr[1],
        first_unsettled_kappa: unsettled,
        growth: growth
            .iter()
            .map(|&(quantity, a, b)| GrowthRecord {
                quantity,
                slope_analytic: a,
                slope_sim: b,
                fit_below_kappa: ASYMPTOTIC,
            })
            .collect(),
        points: pts,
    };
    WalkOutcome {
        record,
        table,
        agreement,
        errors,
        growth: growth_series,
    }
}

/// The error and growth figures of the walks; returns the first's title.
fn figures(
    ctx: &Ctx,
    name: &str,
    mode: WorkingMode,
    walks: &[(String, Approach)],
    outcomes: &[WalkOutcome],
    files: &mut Vec<String>,
) -> Result<String, StudyError> {
    let d = ctx.design;
    let mut err_series: Vec<Series> = outcomes.iter().flat_map(|o| o.errors.clone()).collect();
    let growth_series: Vec<Series> = outcomes.iter().flat_map(|o| o.growth.clone()).collect();
    // The frontier thresholds, as flat lines across the walked range.
    let all_k: Vec<f64> = walks
        .iter()
        .flat_map(|(_, w)| w.points.iter().map(|p| p.kappa_k))
        .collect();
    let (k_lo, k_hi) = (
        all_k.iter().copied().fold(f64::NAN, f64::min),
        all_k.iter().copied().fold(f64::NAN, f64::max),
    );
    for t in FRONTIERS {
        err_series.push(Series {
            name: format!("threshold {t:.0e}"),
            x: vec![k_lo, k_hi],
            y: vec![t, t],
        });
    }
    let title = format!(
        "Simulated against analytic statics near singularities, {mode} — {}",
        design_tag(d)
    );
    files.extend(written(
        plot::curves_log(
            &err_series,
            "analytic kappa(Kbar)",
            "relative error (Frobenius)",
            &title,
            &[],
            (true, true),
            &ctx.dir.join(format!("{name}_errors")),
        ),
        ctx.dir,
    )?);
    let gtitle = format!("Growth near singularities, {mode} (analytic and simulated)");
    files.extend(written(
        plot::curves_log(
            &growth_series,
            "analytic kappa(Kbar)",
            "value (SI units)",
            &gtitle,
            &[],
            (true, true),
            &ctx.dir.join(format!("{name}_growth")),
        ),
        ctx.dir,
    )?);
    Ok(title)
}

const CSV_HEADER: [&str; 24] = [
    "approach",
    "x",
    "y",
    "theta",
    "distance",
    "kappa_K",
    "kappa_K_sim",
    "det_A",
    "m1",
    "m2",
    "m3",
    "compliance_norm",
    "compliance_norm_sim",
    "compliance_rel_err",
    "force_norm",
    "force_norm_sim",
    "force_rel_err",
    "f_leg_norm",
    "f_leg_norm_sim",
    "leg_stiffness",
    "leg_stiffness_sim",
    "steps",
    "converged",
    "status",
];

/// The outcome of a study whose mode has no reachable pose to start from
/// (the design's workspace is empty in it): nothing to walk, said as a
/// warning; the files record the settings and the reason.
fn no_start(
    ctx: &Ctx,
    name: &str,
    s: &SingularityApproach,
    settings: &ProbeSettings,
) -> Result<StudyOutput, StudyError> {
    let mode = s.mode.0;
    let why = format!(
        "no reachable pose in {mode} to start from (the default start is the best-conditioned pose of the mode): no walk was built"
    );
    let csv_name = format!("{name}.csv");
    Csv::new(&CSV_HEADER).write(&ctx.dir.join(&csv_name))?;
    let json_name = format!("{name}.json");
    let names = ["parallel".to_string(), format!("serial_leg{}", s.leg)];
    let failed: Vec<FailedWalk> = names
        .iter()
        .map(|n| FailedWalk {
            approach: n,
            error: &why,
        })
        .collect();
    write_json_sorted(
        &ctx.dir.join(&json_name),
        &ApproachFile {
            mode: s.mode,
            k: s.k.values(),
            settings,
            walks: Vec::new(),
            failed_walks: failed,
        },
    )?;
    Ok(StudyOutput {
        warnings: vec![why.clone()],
        files: vec![csv_name, json_name],
        summary: "no walk: no start pose".into(),
        report: format!("## {name} (singularity_approach)\n\n**No walk:** {why}.\n"),
        agreement: Vec::new(),
    })
}

fn run(ctx: &Ctx, name: &str, s: &SingularityApproach) -> Result<StudyOutput, StudyError> {
    let d = ctx.design;
    let mode = s.mode.0;
    let k = s.k.values();
    let settings = s.sim.settings(k);
    let Some(start) = s.start_pose(d) else {
        return no_start(ctx, name, s, &settings);
    };
    let (walks, failed) = walks_from(d, s, start);
    if walks.is_empty() {
        // `validate` refuses this; kept as a failure, not a silent success.
        let why: Vec<String> = failed.iter().map(|(n, e)| format!("{n}: {e}")).collect();
        return Err(StudyError::Invalid(format!(
            "no walk could be built ({})",
            why.join("; ")
        )));
    }
    let results: Vec<Vec<ProbeResult>> = walks
        .iter()
        .map(|(walk_name, walk)| {
            let poses: Vec<(Pose, WorkingMode)> = walk.points.iter().map(|p| (p.pose, mode)).collect();
            probes(ctx, &format!("{name} {walk_name}"), &poses, &settings)
        })
        .collect();
    let mut csv = Csv::new(&CSV_HEADER);
    let outcomes: Vec<WalkOutcome> = walks
        .iter()
        .zip(&results)
        .map(|(w, r)| probe_walk(ctx, name, s, w, start, r, &mut csv))
        .collect();
    let csv_name = format!("{name}.csv");
    csv.write(&ctx.dir.join(&csv_name))?;
    let json_name = format!("{name}.json");
    write_json_sorted(
        &ctx.dir.join(&json_name),
        &ApproachFile {
            mode: s.mode,
            k,
            settings: &settings,
            walks: outcomes.iter().map(|o| &o.record).collect(),
            failed_walks: failed
                .iter()
                .map(|(n, e)| FailedWalk { approach: n, error: e })
                .collect(),
        },
    )?;
    let mut report = format!(
        "## {name} (singularity_approach)\n\nFrom ({:.4}, {:.4}, {:.4}) in {mode}, k = {k:?} {}, straight walks at fixed orientation towards a parallel singularity (det A = 0) and a serial singularity of leg {} ({}_{} = 0), {} points per decade of kappa(Kbar) down to {:.0e}, each probed.\n\n",
        start.x,
        start.y,
        start.theta,
        ctx.design.family().stiffness_unit(),
        s.leg,
        if ctx.design.family() == Family::Prr { "m" } else { "b" },
        s.leg,
        s.per_decade,
        s.kappa_min
    );
    for (n, e) in &failed {
        report += &format!("**The {n} walk could not be built:** {e}.\n\n");
    }
    let mut files = vec![csv_name, json_name];
    let title = figures(ctx, name, mode, &walks, &outcomes, &mut files)?;
    let mut table = String::from(
        "| approach | start kappa | points | settled | compliance error > 1e-3 | compliance error > 1e-1 | growth | analytic slope | simulated slope |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for o in &outcomes {
        table += &o.table;
    }
    report += &format!(
        "Validity frontier (the first kappa, walking down, at which the simulated compliance is off by more than the threshold; a probe that did not settle within the step limit still gives the simulator's best number, and where they stop settling is stated) and growth rates (log-log slopes against kappa(Kbar) below {ASYMPTOTIC}; the analysis predicts -2 for |C| and -1 for |F| near a parallel singularity, +1 for |f_i| and -2 for the stiffness along leg i near its serial singularity):\n\n{table}\n{}",
        md_images(&files, &title)
    );
    let json_num = |v: Option<f64>| serde_json::to_string(&v).unwrap_or_default();
    let summary = outcomes
        .iter()
        .map(|o| {
            format!(
                "{}: frontier 1e-3 at {}, 1e-1 at {}",
                o.record.approach,
                json_num(o.record.frontier_1e_3),
                json_num(o.record.frontier_1e_1)
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let warnings = failed
        .iter()
        .map(|(n, e)| format!("the {n} walk could not be built: {e}"))
        .collect();
    Ok(StudyOutput {
        warnings,
        files,
        summary,
        report,
        agreement: outcomes.into_iter().map(|o| o.agreement).collect(),
    })
}
