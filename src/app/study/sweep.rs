//! `sweep`: the workspace area S and the mean conditioning over a range of
//! designs, as the paper's Figs 9-12. Two forms:
//!
//! - `R_over_r` (and `l_over_r`): the paper's ratios, r and the R reading
//!   taken from the scenario's design (the paper's symmetric 3-PRR);
//! - `vary = { KEY = [start, stop, step], ... }`: one or two keys of a
//!   symmetric `[design]` of any family, written as the table writes them
//!   (`R`, `r`, `"lengths[0]"`, `offset_deg`, ...), the first on the x axis,
//!   the second one figure each (`docs/scenarios.md`, "sweep").

use super::figures::{coarser, md_images, written};
use super::kappa_map::STAR_MAP;
use super::kappa_map_panels::default_modes;
use super::paper;
pub(super) use super::sweep_rows::{SweepPlan, SweepRow};
use super::{Common, Ctx, MapNeed, RunsOn, Shared, Spec, StudyError, StudyOutput, check_family_modes, files};
use crate::analysis::grid::Matrix;
use crate::app::format::{MatrixKey, Mode};
use crate::app::keys::{KeyError, MapRule, OrientationRule, Range, check_map_cost, check_map_cost_of};
use crate::app::output::{Csv, num};
use crate::kinematics::design::{Design, DesignParams, Offset, Origin, Shorthand};
use crate::kinematics::error::DesignError;
use crate::kinematics::mode::WorkingMode;
use crate::kinematics::workspace::AREA_TOLERANCE;
use crate::plot::{self, Marker, Series};
use serde::Deserialize;

fn all_matrices() -> Vec<MatrixKey> {
    Matrix::ALL.map(MatrixKey).to_vec()
}

/// The `vary` table: design keys and their ranges, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary(pub Vec<(String, Range)>);

impl<'de> Deserialize<'de> for Vary {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Vary, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Vary;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a table { KEY = [start, stop, step], ... } of one or two design keys")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Vary, A::Error> {
                let mut out: Vec<(toml::Spanned<String>, Range)> = Vec::new();
                while let Some((k, v)) = map.next_entry::<toml::Spanned<String>, Range>()? {
                    out.push((k, v));
                }
                // The table is read sorted by key: put it back in file order.
                out.sort_by_key(|(k, _)| k.span().start);
                Ok(Vary(out.into_iter().map(|(k, v)| (k.into_inner(), v)).collect()))
            }
        }
        d.deserialize_map(V)
    }
}

/// `kind = "sweep"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// R/r values (R read as in the design; the paper's design).
    #[serde(rename = "R_over_r", default)]
    pub r_over_r: Option<Range>,
    /// l/r values (default: the design's).
    #[serde(default)]
    pub l_over_r: Option<Range>,
    /// One or two design keys and their values, instead of the ratios.
    #[serde(default)]
    pub vary: Option<Vary>,
    /// Working modes (default [1, 2]; [1] for a 3-RPR).
    #[serde(default)]
    pub modes: Option<Vec<Mode>>,
    /// Matrices (default all three).
    #[serde(default = "all_matrices")]
    pub matrices: Vec<MatrixKey>,
    /// Whether to estimate the means' errors from two coarser grids
    /// (default true; they cost 0.7 of the sweep's maps).
    #[serde(default = "yes")]
    pub error_estimate: bool,
}

fn yes() -> bool {
    true
}

/// The map keys of a sweep: the default box of each design.
pub(super) const SWEEP_MAP: MapRule = MapRule {
    bounds: false,
    ..STAR_MAP
};

/// One axis of a sweep: a key and its values.
#[derive(Debug, Clone)]
struct Axis {
    /// The key as a CSV column and in titles: `R_over_r`, `lengths[0]`.
    key: String,
    /// As a figure's axis label: `R/r`, `lengths[0] (m)`.
    label: String,
    values: Vec<f64>,
}

/// The design keys a `vary` may name, per kind of symmetric design.
fn vary_keys(d: &Design) -> Vec<&'static str> {
    match d.origin() {
        Origin::Paper(p) => {
            let by = if matches!(p.given, Offset::D(_)) {
                "rail_offset"
            } else {
                "R"
            };
            let mut k = vec!["r", "l", by, "L"];
            if p.stroke.is_some() {
                k.extend(["stroke[0]", "stroke[1]"]);
            }
            k
        }
        Origin::Shorthand(Shorthand::Rpr { .. }) => vec!["r", "R", "stroke[0]", "stroke[1]", "offset_deg", "L"],
        Origin::Shorthand(Shorthand::Rrr { .. }) => vec!["r", "R", "lengths[0]", "lengths[1]", "offset_deg", "L"],
        Origin::Mechanism => Vec::new(),
    }
}

/// The unit of a design key, for axis labels.
fn unit_of(key: &str) -> &'static str {
    if key == "offset_deg" { "deg" } else { "m" }
}

/// The design `base` with `assign`ed keys (as `[design]` writes them).
/// L keeps the value the file gave it, or stays the default sqrt(2)·r of
/// each design.
pub(super) fn with_keys(base: &Design, assign: &[(&str, f64)]) -> Result<Design, DesignError> {
    match *base.origin() {
        Origin::Paper(p) => {
            let mut dp = DesignParams {
                r: p.r,
                l: p.l,
                offset: p.given,
                char_len: p.char_len,
                stroke: p.stroke,
            };
            for &(k, v) in assign {
                match k {
                    "r" => dp.r = v,
                    "l" => dp.l = v,
                    "R" => dp.offset = Offset::R(v, p.reading),
                    "rail_offset" => dp.offset = Offset::D(v),
                    "L" => dp.char_len = Some(v),
                    "stroke[0]" => dp.stroke = dp.stroke.map(|[_, b]| [v, b]),
                    "stroke[1]" => dp.stroke = dp.stroke.map(|[a, _]| [a, v]),
                    _ => unreachable!("vary keys are checked"),
                }
            }
            Design::build(&dp)
        }
        Origin::Shorthand(mut s) => {
            let (r, big_r, offset, char_len) = s.common_mut();
            for &(k, v) in assign {
                match k {
                    "r" => *r = v,
                    "R" => *big_r = v,
                    "offset_deg" => *offset = v.to_radians(),
                    "L" => *char_len = Some(v),
                    _ => {}
                }
            }
            match &mut s {
                Shorthand::Rpr { stroke, .. } => set_pair(stroke, "stroke", assign),
                Shorthand::Rrr { lengths, .. } => set_pair(lengths, "lengths", assign),
            }
            Design::symmetric(&s)
        }
        Origin::Mechanism => unreachable!("a sweep runs on a symmetric design"),
    }
}

/// Sets `key[0]` and `key[1]` of `pair` from `assign`.
fn set_pair(pair: &mut [f64; 2], key: &str, assign: &[(&str, f64)]) {
    for &(k, v) in assign {
        if k == format!("{key}[0]") {
            pair[0] = v;
        } else if k == format!("{key}[1]") {
            pair[1] = v;
        }
    }
}

impl Sweep {
    /// The x axis and the second axis (one figure per value; the design's
    /// l/r when the ratio form has no l_over_r).
    fn axes(&self, design: &Design) -> (Axis, Option<Axis>) {
        match &self.vary {
            Some(v) => {
                let axis = |(k, r): &(String, Range)| Axis {
                    key: k.clone(),
                    label: format!("{k} ({})", unit_of(k)),
                    // start + k·step carries the step's rounding
                    // (1.2000000000000002); the value a person wrote has at
                    // most 12 significant digits.
                    values: r.values().into_iter().map(round_12).collect(),
                };
                (axis(&v.0[0]), v.0.get(1).map(axis))
            }
            None => {
                let p = design.paper().expect("the ratio form runs on the paper's design");
                let rrs = self.r_over_r.map_or_else(Vec::new, |r| r.values());
                let lrs = self.l_over_r.map_or_else(|| vec![p.l / p.r], |r| r.values());
                (
                    Axis {
                        key: "R_over_r".into(),
                        label: "R/r".into(),
                        values: rrs,
                    },
                    Some(Axis {
                        key: "l_over_r".into(),
                        label: "l/r".into(),
                        values: lrs,
                    }),
                )
            }
        }
    }

    /// Every (x, z) of the sweep, z outermost (z is NaN without a second
    /// axis).
    fn points(&self, design: &Design) -> Vec<(f64, f64)> {
        let (x, z) = self.axes(design);
        let zs = z.map_or_else(|| vec![f64::NAN], |z| z.values);
        zs.iter().flat_map(|&z| x.values.iter().map(move |&x| (x, z))).collect()
    }

    /// The design at one point.
    fn design_at(&self, base: &Design, (x, z): (f64, f64)) -> Result<Design, StudyError> {
        match &self.vary {
            None => derived(base, x, z),
            Some(v) => {
                let mut assign = vec![(v.0[0].0.as_str(), x)];
                if let Some((k, _)) = v.0.get(1) {
                    assign.push((k.as_str(), z));
                }
                with_keys(base, &assign).map_err(|e| {
                    let at: Vec<String> = assign.iter().map(|(k, v)| format!("{k} = {v}")).collect();
                    StudyError::Invalid(format!("sweep point {}: {e}", at.join(", ")))
                })
            }
        }
    }

    fn modes(&self, design: &Design) -> Vec<WorkingMode> {
        match &self.modes {
            Some(m) => m.iter().map(|m| m.0).collect(),
            None => default_modes(design),
        }
    }

    /// Checks the form: the ratios (paper's design) or `vary` (one or two
    /// keys of a symmetric design).
    fn check_form(&self, design: &Design) -> Result<(), KeyError> {
        match (&self.vary, self.r_over_r) {
            (Some(_), Some(_)) => Err(KeyError::new(
                "vary",
                "given together with R_over_r (expected one form: the paper's ratios, or vary)",
            )),
            (None, None) => Err(KeyError::new(
                "R_over_r",
                "missing (expected R_over_r = [start, stop, step] and optionally l_over_r, or vary = { KEY = [start, stop, step] })",
            )),
            (None, Some(rr)) => {
                if design.paper().is_none() {
                    return Err(KeyError::new(
                        "R_over_r",
                        format!(
                            "R_over_r sweeps the paper's 3-PRR; the design is {} (expected vary = {{ KEY = [start, stop, step] }} over its keys: {})",
                            super::what_design(design),
                            vary_keys(design).join(", ")
                        ),
                    ));
                }
                rr.check("R_over_r")?;
                if let Some(l) = &self.l_over_r {
                    l.check("l_over_r")?;
                }
                Ok(())
            }
            (Some(v), None) => {
                if self.l_over_r.is_some() {
                    return Err(KeyError::new(
                        "l_over_r",
                        "given together with vary (expected the ratios or vary, not both)",
                    ));
                }
                let allowed = vary_keys(design);
                if v.0.is_empty() || v.0.len() > 2 {
                    return Err(KeyError::new(
                        "vary",
                        format!("{} keys (expected one or two of {})", v.0.len(), allowed.join(", ")),
                    ));
                }
                for (k, r) in &v.0 {
                    if !allowed.contains(&k.as_str()) {
                        return Err(KeyError::new(
                            "vary",
                            format!(
                                "{k:?} is not a key of this design (expected some of {}; an array element is written \"key[i]\")",
                                allowed.join(", ")
                            ),
                        ));
                    }
                    r.check_finite(k).map_err(|m| KeyError::new("vary", m))?;
                }
                if v.0.len() == 2 && v.0[0].0 == v.0[1].0 {
                    return Err(KeyError::new("vary", "the same key twice"));
                }
                Ok(())
            }
        }
    }
}

/// The part of a figure's file name that tells the second axis' values
/// apart (only when it has several): `_l2` for l/r, `_lengths1-0.8` for
/// `"lengths[1]" = -0.8`.
/// `v` to 12 significant digits.
fn round_12(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

fn figure_tag(z: &Option<Axis>, value: f64) -> String {
    match z {
        Some(a) if a.values.len() > 1 => {
            // `l1.5` for the paper's l/r; `lengths0_1.2` for a vary key
            // (a separator: the key may end in a digit).
            if a.key == "l_over_r" {
                format!("_l{value}")
            } else {
                let short: String = a
                    .key
                    .chars()
                    .filter(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                format!("_{short}_{value}")
            }
        }
        _ => String::new(),
    }
}

/// Every design of a sweep must exist (a range may start too low).
pub(super) fn check_designs(key: &'static str, base: &Design, points: &[(f64, f64)]) -> Result<(), KeyError> {
    for &(rr, lr) in points {
        if let Err(e) = derived(base, rr, lr) {
            return Err(KeyError::new(key, e.to_string()));
        }
    }
    Ok(())
}

impl Spec for Sweep {
    const KIND: &'static str = "sweep";
    const SHARED: Shared = Shared {
        r_is: true,
        map: Some(SWEEP_MAP),
        orientation: OrientationRule::None,
    };
    const RUNS_ON: RunsOn = RunsOn::Symmetric;

    fn validate(&self, common: &Common, design: &Design) -> Result<(), KeyError> {
        self.check_form(design)?;
        if let Some(m) = &self.modes {
            super::poses::check_modes(m)?;
            check_family_modes(design, "modes", m.iter().map(|m| m.0))?;
        }
        if self.matrices.is_empty() {
            return Err(KeyError::new(
                "matrices",
                "empty (expected some of \"A\", \"B\", \"K\")",
            ));
        }
        for (i, m) in self.matrices.iter().enumerate() {
            if self.matrices[..i].contains(m) {
                return Err(KeyError::new(
                    "matrices",
                    format!("\"{}\" is listed twice (expected each matrix once)", m.0),
                ));
            }
        }
        // The cost first, counted from the axes: a refused sweep must not
        // build its designs (two 10 001-value axes are 1e8 of them).
        let (x, z) = self.axes(design);
        let count = x.values.len() as f64 * z.as_ref().map_or(1.0, |z| z.values.len() as f64);
        // With the error estimates, each point's maps at the two coarser
        // resolutions too.
        let n = common.map().resolution as f64;
        let coarse: f64 = match coarser(common.map().resolution) {
            Some(ms) if self.error_estimate => ms.iter().map(|&m| (m * m) as f64 / (n * n)).sum(),
            _ => 0.0,
        };
        let maps = count * self.modes(design).len() as f64;
        check_map_cost(common.map().samples_of(maps))?;
        check_map_cost_of(common.map().samples_of(maps * (1.0 + coarse)), "error_estimate").map_err(|e| {
            KeyError::new(
                "error_estimate",
                format!(
                    "{} (with the error estimates' coarser maps; error_estimate = false leaves them out)",
                    e.message
                ),
            )
        })?;
        let key = if self.vary.is_some() { "vary" } else { "R_over_r" };
        for pt in self.points(design) {
            self.design_at(design, pt)
                .map_err(|e| KeyError::new(key, e.to_string()))?;
        }
        Ok(())
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        let name = &common.name;
        let (_, z) = self.axes(&common.design);
        let zs = z.as_ref().map_or_else(|| vec![f64::NAN], |a| a.values.clone());
        let mut out = vec![format!("{name}.csv")];
        for &v in &zs {
            let tag = figure_tag(&z, v);
            out.extend(files(&format!("{name}{tag}_S"), &["png", "svg"]));
            for m in &self.matrices {
                out.extend(files(&format!("{name}{tag}_kappa_{}", m.0), &["png", "svg"]));
            }
        }
        out
    }

    fn map_needs(&self, common: &Common) -> Vec<MapNeed> {
        let design = &common.design;
        // Points whose design cannot be built are refused by `validate`.
        let designs: Vec<(f64, f64, Design)> = self
            .points(design)
            .into_iter()
            .filter_map(|pt| Some((pt.0, pt.1, self.design_at(design, pt).ok()?)))
            .collect();
        let (modes, matrices) = (self.modes(design), self.matrix_list());
        self.plan(&designs, &modes, &matrices, common).needs()
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        run(ctx, common, self)
    }
}

impl Sweep {
    fn matrix_list(&self) -> Vec<Matrix> {
        self.matrices.iter().map(|m| m.0).collect()
    }

    /// The sweep's maps of `designs`.
    fn plan<'a>(
        &self,
        designs: &'a [(f64, f64, Design)],
        modes: &'a [WorkingMode],
        matrices: &'a [Matrix],
        common: &Common,
    ) -> SweepPlan<'a> {
        SweepPlan {
            designs,
            modes,
            matrices,
            resolution: common.map().resolution,
            samples: common.map().samples,
            estimate: self.error_estimate,
        }
    }
}

/// The design at (R/r, l/r) keeping r, L, the stroke and the R reading of
/// the paper's `base`.
pub(super) fn derived(base: &Design, r_over_r: f64, l_over_r: f64) -> Result<Design, StudyError> {
    let p = super::paper_of(base);
    Design::build(&DesignParams {
        r: p.r,
        l: l_over_r * p.r,
        offset: Offset::R(r_over_r * p.r, p.reading),
        char_len: p.char_len,
        stroke: p.stroke,
    })
    .map_err(|e| StudyError::Invalid(format!("sweep point R/r = {r_over_r}, l/r = {l_over_r}: {e}")))
}

/// The designs of a ratio sweep at `points` (R/r, l/r).
pub(super) fn ratio_designs(base: &Design, points: &[(f64, f64)]) -> Result<Vec<(f64, f64, Design)>, StudyError> {
    points
        .iter()
        .map(|&(rr, lr)| Ok((rr, lr, derived(base, rr, lr)?)))
        .collect()
}

/// The x value of the maximum of `y` (first one on ties).
pub(crate) fn argmax(x: &[f64], y: &[f64]) -> Option<f64> {
    let mut best: Option<(f64, f64)> = None;
    for (&a, &b) in x.iter().zip(y) {
        if b.is_finite() && best.is_none_or(|(_, v)| b > v) {
            best = Some((a, b));
        }
    }
    best.map(|(a, _)| a)
}

/// What the figures of one second-axis value add to the study's files,
/// report and summary.
#[derive(Default)]
struct Written {
    files: Vec<String>,
    report: String,
    summary: Vec<String>,
}

/// The rows of one second-axis value, for one mode and matrix.
fn select(rows: &[SweepRow], z: f64, mode: WorkingMode, m: Matrix) -> Vec<&SweepRow> {
    rows.iter()
        .filter(|r| (r.z == z || (r.z.is_nan() && z.is_nan())) && r.mode == mode && r.matrix == m)
        .collect()
}

/// How one figure of a sweep is labelled: its x axis, the second axis'
/// value (`l/r = 2`), and whether the paper's claims apply.
struct Labels<'a> {
    x: &'a Axis,
    /// `, l/r = 2` or empty.
    at: String,
    paper: bool,
}

/// The figure of S against x at one second-axis value, one curve per mode
/// where the modes' workspaces differ (a 3-PRR with a stroke), with where
/// S is maximal (an exact S can be flat over a range: marked where it is
/// within 1e-9, relative, of its maximum) and, for the paper's ratios at
/// its l/r, its claim.
fn s_figure(
    ctx: &Ctx,
    stem: &str,
    curves: &[(String, Vec<&SweepRow>)],
    lab: &Labels,
    out: &mut Written,
) -> Result<(), StudyError> {
    let first = &curves[0].1;
    let x: Vec<f64> = first.iter().map(|r| r.x).collect();
    let y: Vec<f64> = first.iter().map(|r| r.s).collect();
    let s_max = y
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let at_max: Vec<f64> = x
        .iter()
        .zip(&y)
        .filter(|(_, v)| **v >= s_max * (1.0 - 1e-9))
        .map(|(&a, _)| a)
        .collect();
    let xl = &lab.x.label;
    let mut markers: Vec<Marker> = Vec::new();
    match (at_max.first(), at_max.last()) {
        (Some(&a), Some(&b)) if b > a => {
            markers.push(Marker {
                x: a,
                label: format!("S maximal on [{a:.2}, {b:.2}]"),
                claimed: false,
            });
            markers.push(Marker {
                x: b,
                label: String::new(),
                claimed: false,
            });
        }
        (Some(&a), _) => markers.push(Marker {
            x: a,
            label: format!(
                "max at {} = {a:.2}",
                if lab.paper || lab.x.key == "R_over_r" {
                    "R/r"
                } else {
                    lab.x.key.as_str()
                }
            ),
            claimed: false,
        }),
        _ => {}
    }
    // The paper's claims are for l/r = 2 (its Figs 9-12).
    if lab.paper {
        markers.push(Marker {
            x: paper::S_MAX_AT,
            label: format!("paper: max at {}", paper::S_MAX_AT),
            claimed: true,
        });
    }
    let series: Vec<Series> = curves
        .iter()
        .map(|(name, rows)| Series {
            name: name.clone(),
            x: rows.iter().map(|r| r.x).collect(),
            y: rows.iter().map(|r| r.s).collect(),
        })
        .collect();
    let title = format!("Workspace area S against {}{}", short(lab.x), lab.at);
    let f = written(
        plot::curves(&series, xl, "S (m²)", &title, &markers, &ctx.dir.join(stem)),
        ctx.dir,
    )?;
    out.report += &md_images(&f, &format!("S against {}{}", short(lab.x), lab.at));
    out.files.extend(f);
    if let (Some(a), Some(b)) = (at_max.first(), at_max.last()) {
        let at = lab.at.trim_start_matches(", ");
        let name = if lab.x.key == "R_over_r" {
            "R/r"
        } else {
            lab.x.key.as_str()
        };
        // The paper's summary keeps its historical `a..b` form.
        let span = if a == b && !lab.paper {
            format!("{a:.2}")
        } else {
            format!("{a:.2}..{b:.2}")
        };
        out.summary.push(if at.is_empty() {
            format!("S max {s_max:.6} m² at {name} = {span}")
        } else {
            format!("S max {s_max:.6} m² at {name} = {span} ({at})")
        });
    }
    Ok(())
}

/// An axis as warnings and the report name it: `R/r`, `l/r`, or the key.
fn axis_text(a: &Axis) -> &str {
    match a.key.as_str() {
        "R_over_r" => "R/r",
        "l_over_r" => "l/r",
        k => k,
    }
}

/// The x axis as titles name it: `R/r`, or the key.
fn short(a: &Axis) -> &str {
    if a.key == "R_over_r" { "R/r" } else { &a.key }
}

/// The figure of the mean kappa* of `m` against x at one second-axis
/// value, one curve per mode, with each curve's maximum and, for the
/// paper's ratios at its l/r, its claim.
#[allow(clippy::too_many_arguments)]
fn kappa_figure(
    ctx: &Ctx,
    stem: &str,
    rows: &[SweepRow],
    z: f64,
    lab: &Labels,
    modes: &[WorkingMode],
    m: Matrix,
    out: &mut Written,
) -> Result<(), StudyError> {
    let series: Vec<Series> = modes
        .iter()
        .map(|&mode| {
            let rs = select(rows, z, mode, m);
            Series {
                name: format!("WM{}", mode.number()),
                x: rs.iter().map(|r| r.x).collect(),
                y: rs.iter().map(|r| r.kappa_mean).collect(),
            }
        })
        .collect();
    let mut markers: Vec<Marker> = series
        .iter()
        .filter_map(|se| {
            argmax(&se.x, &se.y).map(|v| Marker {
                x: v,
                label: format!("{} max at {v:.2}", se.name),
                claimed: false,
            })
        })
        .collect();
    if lab.paper && m != Matrix::B && modes.contains(&WorkingMode::ALL[1]) {
        markers.push(Marker {
            x: paper::WM2_OPTIMUM_AT,
            label: format!("paper: WM2 max at {}", paper::WM2_OPTIMUM_AT),
            claimed: true,
        });
    }
    let title = format!(
        "Mean of max over theta of kappa({}) against {}{}",
        m.paper_name(),
        short(lab.x),
        lab.at
    );
    // The estimated errors as a band, where they were estimated.
    let bands: Vec<Vec<f64>> = modes
        .iter()
        .map(|&mode| select(rows, z, mode, m).iter().map(|r| r.errors[0]).collect())
        .collect();
    let estimated = bands.iter().flatten().any(|e| e.is_finite());
    let y_label = if estimated {
        format!("mean kappa*({}), band: ± estimated error", m.paper_name())
    } else {
        format!("mean kappa*({})", m.paper_name())
    };
    let f = written(
        plot::curves_with_bands(
            &series,
            if estimated { &bands } else { &[] },
            &lab.x.label,
            &y_label,
            &title,
            &markers,
            &ctx.dir.join(stem),
        ),
        ctx.dir,
    )?;
    out.report += &md_images(&f, &title);
    out.files.extend(f);
    Ok(())
}

/// `<name>.csv`: one row per (point, mode, matrix); the point's columns are
/// the axes' keys (`R_over_r,l_over_r`, or the varied keys as written),
/// `S_error` appears when some S is estimated, and the means' estimated
/// errors (`kappa_mean_error`, `kappa_mean_xyt_error`) last with
/// `error_estimate` (NaN where there is no estimate: below 6 cells per
/// side, or where a mean is NaN).
fn write_rows(
    ctx: &Ctx,
    name: &str,
    axes: &[&Axis],
    rows: &[SweepRow],
    resolution: usize,
    errors: bool,
) -> Result<String, StudyError> {
    let estimated = rows.iter().any(|r| r.s_error != 0.0);
    let mut header: Vec<&str> = axes.iter().map(|a| a.key.as_str()).collect();
    header.extend(["mode", "matrix", "S"]);
    if estimated {
        header.push("S_error");
    }
    header.extend(["kappa_mean", "kappa_mean_xyt", "S_grid", "resolution"]);
    if errors {
        header.extend(["kappa_mean_error", "kappa_mean_xyt_error"]);
    }
    let mut csv = Csv::new(&header);
    for r in rows {
        let mut cells = vec![num(r.x)];
        if axes.len() > 1 {
            cells.push(num(r.z));
        }
        cells.extend([r.mode.number().to_string(), r.matrix.to_string(), num(r.s)]);
        if estimated {
            cells.push(num(r.s_error));
        }
        cells.extend([
            num(r.kappa_mean),
            num(r.kappa_mean_xyt),
            num(r.s_grid),
            resolution.to_string(),
        ]);
        if errors {
            cells.extend(r.errors.map(num));
        }
        csv.row(&cells);
    }
    let csv_name = format!("{name}.csv");
    csv.write(&ctx.dir.join(&csv_name))?;
    Ok(csv_name)
}

/// "Abar 3.1e-4 (R/r = 0.25, WM2), ...": the largest estimated error of
/// the mean kappa* of each matrix and where it is (None when not
/// estimated).
fn worst_errors(rows: &[SweepRow], matrices: &[Matrix], axes: &[&Axis]) -> Option<String> {
    let named = |a: &Axis, v: f64| format!("{} = {}", axis_text(a), round_12(v));
    let parts: Vec<String> = matrices
        .iter()
        .filter_map(|&m| {
            let of_m: Vec<&SweepRow> = rows
                .iter()
                .filter(|r| r.matrix == m && r.errors[0].is_finite())
                .collect();
            let top = of_m.iter().map(|r| r.errors[0]).fold(f64::NEG_INFINITY, f64::max);
            if of_m.is_empty() {
                return None;
            }
            if top == 0.0 {
                return Some(format!("{} 0 (the same mean at every resolution)", m.paper_name()));
            }
            // The first design where it is largest, with every mode that
            // has it there (B's maps are the same in WM1 and WM2).
            let first = of_m.iter().find(|r| r.errors[0] == top)?;
            let modes: Vec<String> = of_m
                .iter()
                .filter(|r| r.errors[0] == top && r.x == first.x && (r.z == first.z || r.z.is_nan()))
                .map(|r| format!("WM{}", r.mode.number()))
                .collect();
            let at = match axes {
                [x, z] => format!("{}, {}", named(x, first.x), named(z, first.z)),
                _ => named(axes[0], first.x),
            };
            Some(format!("{} {top:.1e} ({at}, {})", m.paper_name(), modes.join(", ")))
        })
        .collect();
    (!parts.is_empty()).then(|| parts.join(", "))
}

fn run(ctx: &Ctx, common: &Common, s: &Sweep) -> Result<StudyOutput, StudyError> {
    let name = &common.name;
    let resolution = common.map().resolution;
    let modes = s.modes(ctx.design);
    let matrices = s.matrix_list();
    let (x_axis, z_axis) = s.axes(ctx.design);
    let designs: Vec<(f64, f64, Design)> = s
        .points(ctx.design)
        .into_iter()
        .map(|pt| Ok((pt.0, pt.1, s.design_at(ctx.design, pt)?)))
        .collect::<Result<_, StudyError>>()?;
    let plan = s.plan(&designs, &modes, &matrices, common);
    let rows = plan.rows(ctx, name)?;
    let axes: Vec<&Axis> = std::iter::once(&x_axis).chain(z_axis.as_ref()).collect();
    let intro = match ctx.design.paper() {
        Some(p) if s.vary.is_none() => format!(
            "Workspace area S and mean conditioning against R/r ({} reading of R), as the paper's Figs 9-12",
            p.reading.as_str()
        ),
        _ => format!(
            "Workspace area S and mean conditioning against {}{}",
            x_axis.key,
            z_axis
                .as_ref()
                .map_or_else(String::new, |z| format!(", one figure per {}", z.key))
        ),
    };
    let mut out = Written {
        files: vec![write_rows(ctx, name, &axes, &rows, resolution, s.error_estimate)?],
        report: format!("## {name} (sweep)\n\n{intro}; {resolution}×{resolution} cells per map.\n\n"),
        summary: Vec::new(),
    };
    let mut warnings = Vec::new();
    match (s.error_estimate, coarser(resolution)) {
        (true, Some([m1, m2])) => {
            let worst = worst_errors(&rows, &matrices, &axes).unwrap_or_else(|| "none (no mean is finite)".to_string());
            out.report += &format!(
                "The CSV's kappa_mean_error and kappa_mean_xyt_error are the estimated errors of the means from the (x, y) grid: the larger of |v({resolution}) − v(m)| / ({resolution}/m − 1) for the same mean at m = {m1} and {m2}, NaN where a mean is NaN; an indicator of its order, not a bound, nor a confidence interval (the band about each curve is the same estimate), and kappa_mean_xyt_error leaves out the orientation scan's own error (docs/model.md, \"Estimated errors\"). The largest, per matrix: {worst}.\n\n"
            );
        }
        (true, None) => warnings.push(format!(
            "error_estimate: no estimate below 6 cells per side (resolution = {resolution}): the error columns are NaN"
        )),
        (false, _) => {}
    }
    if rows.iter().any(|r| r.s_error != 0.0) {
        out.report += &format!(
            "S is not a polygon for these designs: it is estimated to {AREA_TOLERANCE:e} relative (the bound on its error is the CSV's S_error).\n\n"
        );
    }
    // The workspaces of the modes differ only for a 3-PRR with a stroke.
    let per_mode = ctx.design.has_prr_stroke();
    let zs = z_axis.as_ref().map_or_else(|| vec![f64::NAN], |a| a.values.clone());
    for &z in &zs {
        let tag = figure_tag(&z_axis, z);
        let ratio = s.vary.is_none();
        let labels = Labels {
            x: &x_axis,
            at: match &z_axis {
                Some(a) if a.key == "l_over_r" => format!(", l/r = {z}"),
                Some(a) => format!(", {} = {z}", a.key),
                None => String::new(),
            },
            paper: ratio && (z - paper::L_OVER_R).abs() < 1e-9,
        };
        let curves: Vec<(String, Vec<&SweepRow>)> = if per_mode {
            modes
                .iter()
                .map(|&m| (format!("S, WM{}", m.number()), select(&rows, z, m, matrices[0])))
                .collect()
        } else {
            vec![("S".into(), select(&rows, z, modes[0], matrices[0]))]
        };
        s_figure(ctx, &format!("{name}{tag}_S"), &curves, &labels, &mut out)?;
        for &m in &matrices {
            kappa_figure(
                ctx,
                &format!("{name}{tag}_kappa_{m}"),
                &rows,
                z,
                &labels,
                &modes,
                m,
                &mut out,
            )?;
        }
    }
    out.report += &format!("Data: {}.\n", out.files[0]);
    let empty: Vec<String> = rows
        .iter()
        .filter(|r| r.mode == modes[0] && r.matrix == matrices[0] && r.kappa_mean.is_nan())
        .map(|r| {
            if r.z.is_nan() {
                format!("{}", r.x)
            } else {
                format!("{}/{}", r.x, r.z)
            }
        })
        .collect();
    let axes_text: Vec<&str> = axes.iter().map(|a| axis_text(a)).collect();
    if !empty.is_empty() {
        warnings.push(format!(
            "no reachable cell (empty workspace) at {} = {}: the mean conditioning there is undefined (NaN)",
            axes_text.join(" / "),
            empty.join(", ")
        ));
    }
    Ok(StudyOutput {
        agreement: Vec::new(),
        warnings,
        files: out.files,
        summary: out.summary.join("; "),
        report: out.report,
    })
}
