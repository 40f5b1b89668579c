//! `paper_claims`: every claim of the paper, evaluated under both readings
//! of R (`docs/model.md`, "The two readings of R"), with the numbers behind
//! each verdict. Verdicts are computed from those numbers by rules fixed
//! here in advance (stated in each claim's evidence), never decided by hand.

use super::figures::{grid_for, star_map, star_need};
use super::paper;
use super::sweep::{SweepPlan, SweepRow, argmax, check_designs, ratio_designs};
use super::{Common, Ctx, MapNeed, RunsOn, Shared, Spec, StudyError, StudyOutput, files, paper_of};
use crate::analysis::grid::{Grid, KappaMap, Matrix};
use crate::analysis::maps::{MapSet, PointResult, Search, kappa_star_at};
use crate::app::keys::{KeyError, MapRule, OrientationRule, Range, check_grid_cells, check_map_cost_of};
use crate::app::output::write_json;
use crate::kinematics::design::{Design, RReading};
use crate::kinematics::geometry::{Pose, V2};
use crate::kinematics::mode::WorkingMode;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

fn default_claims_sweep() -> Range {
    Range::Steps([0.25, 4.0, 0.05])
}

/// `kind = "paper_claims"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperClaims {
    /// R/r sweep for the index claims (default [0.25, 4.0, 0.05]).
    #[serde(default = "default_claims_sweep", rename = "R_over_r")]
    pub r_over_r: Range,
}

impl Spec for PaperClaims {
    const KIND: &'static str = "paper_claims";
    const SHARED: Shared = Shared {
        r_is: false,
        map: Some(MapRule {
            samples: false,
            ..super::sweep::SWEEP_MAP
        }),
        orientation: OrientationRule::None,
    };
    const RUNS_ON: RunsOn = RunsOn::Paper;

    fn validate(&self, common: &Common, design: &Design) -> Result<(), KeyError> {
        self.r_over_r.check("R_over_r")?;
        let p = paper_of(design);
        if let Some([lo, hi]) = p.stroke {
            return Err(KeyError::new(
                "kind",
                format!(
                    "paper_claims with design.stroke = [{lo}, {hi}] m: the paper's claims are about infinite rails (expected no stroke)"
                ),
            ));
        }
        let lr = p.l / p.r;
        let points: Vec<(f64, f64)> = self.r_over_r.values().iter().map(|&r| (r, lr)).collect();
        for reading in [RReading::Circumradius, RReading::Inradius] {
            let d = design
                .with_r_read_as(reading)
                .map_err(|e| KeyError::new("R_over_r", e.to_string()))?;
            check_designs("R_over_r", &d, &points)?;
        }
        // Per reading: the WM1 and WM2 maps of all three matrices, the
        // sweep of both modes, and the twice-finer checks (at most 3 of 2
        // designs each, 4 times the cells).
        let maps = 2.0 * (2.0 + 2.0 * points.len() as f64 + 3.0 * 2.0 * 4.0);
        let map = common.map();
        check_grid_cells(
            "resolution",
            2 * map.resolution,
            "the twice-finer check of a paper claim",
        )?;
        // The sweep's length weighs as much as the grid.
        let key = if points.len() > map.resolution {
            "R_over_r"
        } else {
            "resolution"
        };
        check_map_cost_of(map.samples_of(maps), key)
    }

    fn outputs(&self, common: &Common) -> Vec<String> {
        files(&common.name, &["json", "md"])
    }

    /// Per reading, its WM1 and WM2 maps and the means of its sweep, which
    /// earlier studies of the run (a `sweep`, `global_indices`) may already
    /// have computed.
    fn map_needs(&self, common: &Common) -> Vec<MapNeed> {
        let mut out = Vec::new();
        for reading in [RReading::Circumradius, RReading::Inradius] {
            let Ok(d) = common.design.with_r_read_as(reading) else {
                continue;
            };
            let lr = paper_of(&d).l / paper_of(&d).r;
            let points: Vec<(f64, f64)> = self.r_over_r.values().iter().map(|&r| (r, lr)).collect();
            let n = common.map().resolution;
            let grid = grid_for(&d, None, n);
            out.extend(
                WorkingMode::ALL[..2]
                    .iter()
                    .map(|&m| star_need(&d, m, grid, &Matrix::ALL, None)),
            );
            if let Ok(designs) = ratio_designs(&d, &points) {
                out.extend(claims_sweep(&designs, n).needs());
            }
        }
        out
    }

    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError> {
        run(ctx, common, self)
    }
}

/// A verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// The numbers bear the claim out.
    Holds,
    /// The numbers contradict it.
    Fails,
    /// The study cannot decide (e.g. the claimed value is outside the range).
    Inconclusive,
}

/// One claim under one reading.
#[derive(Debug, Clone, Serialize)]
pub struct Claim {
    /// Short identifier.
    pub id: &'static str,
    /// The claim, in the paper's words where possible.
    pub claim: &'static str,
    /// `circumradius` or `inradius`.
    pub reading: &'static str,
    /// The verdict.
    pub verdict: Verdict,
    /// The numbers behind it, and the rule applied.
    pub evidence: Value,
}

fn verdict(ok: bool) -> Verdict {
    if ok { Verdict::Holds } else { Verdict::Fails }
}

/// The evidence of a claim that had nothing to be judged on (no reachable
/// point: an empty workspace): marked `no_data`, and the verdict is
/// inconclusive ([`judged`]).
fn no_data(mut ev: Value) -> Value {
    ev["no_data"] = json!(true);
    ev
}

/// `verdict` and `ev`, or inconclusive with the evidence marked
/// [`no_data`] when there was no data.
fn judged(data: bool, verdict: Verdict, ev: Value) -> (Verdict, Value) {
    if data {
        (verdict, ev)
    } else {
        (Verdict::Inconclusive, no_data(ev))
    }
}

fn wm(n: i64) -> WorkingMode {
    WorkingMode::new(n).expect("1..8")
}

/// Aspect ratio (sqrt of the eigenvalue ratio of the second moments),
/// centroid and number of the cells with kappa >= 0.9·max.
fn top_region(map: &KappaMap) -> (f64, [f64; 2], usize) {
    let top = map
        .kappa
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let mut pts = Vec::new();
    for j in 0..map.grid.ny {
        for i in 0..map.grid.nx {
            let v = map.kappa[map.grid.index(i, j)];
            if v.is_finite() && v >= 0.9 * top {
                pts.push(map.grid.centre(i, j));
            }
        }
    }
    let n = pts.len().max(1) as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in &pts {
        sxx += (p.0 - mx).powi(2) / n;
        syy += (p.1 - my).powi(2) / n;
        sxy += (p.0 - mx) * (p.1 - my) / n;
    }
    let tr = sxx + syy;
    let disc = ((sxx - syy).powi(2) + 4.0 * sxy * sxy).sqrt();
    let (l1, l2) = (0.5 * (tr + disc), 0.5 * (tr - disc));
    let aspect = if l2 > 0.0 { (l1 / l2).sqrt() } else { f64::INFINITY };
    (aspect, [mx, my], pts.len())
}

/// The accuracy kappa* is computed to (tests/maps.rs checks it against a
/// brute-force scan of 100 000 orientations); two maps that should be equal
/// are equal if they agree to this.
const MAP_TOL: f64 = 1e-6;

/// Cells per side of the fixed-orientation grids searched for det A = 0.
const SING_RES: usize = 201;

/// Relative tolerance under which two exact workspace areas are equal
/// (they are sums of a few hundred polygon terms: rounding is ~1e-15).
const S_TIE: f64 = 1e-9;

/// Fewer cells than this in the top region leave its shape undecided.
const MIN_REGION_CELLS: usize = 20;

/// Aspect at or below which a region counts as near-circular, and above
/// which as elliptical.
const ROUND: f64 = 1.2;

/// What every claim of one reading is judged on.
struct Judge<'a> {
    ctx: &'a Ctx<'a>,
    /// The design under the reading.
    d: Design,
    /// `circumradius` or `inradius`.
    rd: &'static str,
    /// The design's ratios, for the evidence.
    tag: Value,
    /// Cells per side.
    resolution: usize,
}

impl Judge<'_> {
    fn claim(&self, id: &'static str, claim: &'static str, verdict: Verdict, evidence: Value) -> Claim {
        Claim {
            id,
            claim,
            reading: self.rd,
            verdict,
            evidence,
        }
    }

    /// A claim judged by [`judged`].
    fn claim_on(&self, id: &'static str, claim: &'static str, (verdict, evidence): (Verdict, Value)) -> Claim {
        self.claim(id, claim, verdict, evidence)
    }

    /// C1, C2: the isotropic configuration furthest from serial singularities.
    fn isotropy(&self, reading: RReading) -> [Claim; 2] {
        let d = &self.d;
        let tag = &self.tag;
        let iso = d.best_conditioned(wm(1));
        let r = paper_of(d).r;
        let needed = reading.big_r(r) / r; // R/r at which d = r (legs along the rails can be isotropic)
        let (iso_k, iso_a, margin) = iso.as_ref().map_or((f64::NAN, f64::NAN, f64::NAN), |i| {
            (i.kappa_k, i.kappa_a, i.serial_margin)
        });
        [
            self.claim_on(
                "isotropy_r_is_R_over_2",
                "The isotropic configuration furthest from serial singularities (legs along the rails) needs r = R/2",
                judged(iso.is_some(), verdict(
                    (needed - paper::ISOTROPIC_R_OVER_R).abs() < 1e-12 && iso_k >= 1.0 - 1e-9 && margin >= 1.0 - 1e-6,
                ),
                json!({
                    "design": tag,
                    "R_over_r_where_legs_along_rails_are_isotropic": needed,
                    "best_kappa_K_WM1": iso_k, "serial_margin_min_abs_m_over_l": margin,
                    "pose": iso.as_ref().map(|i| [i.pose.x, i.pose.y, i.pose.theta]),
                    "rule": "holds iff legs along the rails are isotropic exactly at R/r = 2 (d = r) and the isotropy search at the paper's R/r finds kappa(Kbar) >= 1 - 1e-9 with min|m_i|/l >= 1 - 1e-6",
                })),
            ),
            self.claim_on(
                "L_sqrt2_r_isotropic",
                "L = sqrt(2)·r makes Abar and Kbar isotropic at the isotropic configuration",
                judged(iso.is_some(), verdict(iso_a >= 1.0 - 1e-9 && iso_k >= 1.0 - 1e-9),
                json!({
                    "design": tag, "L": d.char_len(), "kappa_A": iso_a, "kappa_K": iso_k,
                    "gamma_deg": iso.as_ref().map(|i| i.gamma.map(f64::to_degrees)),
                    "paper_L_sqrt2_r_sin_gamma": iso.as_ref().map(|i| i.paper_l),
                    "rule": "holds iff kappa(Abar) and kappa(Kbar) >= 1 - 1e-9 at the best-conditioned WM1 pose",
                })),
            ),
        ]
    }

    /// The three maps of `mode` (from the run's cache when an earlier
    /// study computed them).
    fn maps(&self, grid: Grid, mode: WorkingMode) -> Result<MapSet, StudyError> {
        star_map(
            &self.ctx.with_design(&self.d),
            &format!("claims {} maps WM{}", self.rd, mode.number()),
            mode,
            grid,
            &Matrix::ALL,
            None,
        )
    }

    fn b_maps_identical(&self, m1: &MapSet, m2: &MapSet) -> Claim {
        let both: Vec<f64> = m1.maps[1]
            .kappa
            .iter()
            .zip(&m2.maps[1].kappa)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| (a - b).abs())
            .collect();
        let b_diff = both.iter().copied().fold(0.0, f64::max);
        self.claim_on(
            "B_maps_WM1_WM2_identical",
            "The isoconditioning loci of B are identical for WM1 and WM2",
            judged(
                !both.is_empty(),
                verdict(b_diff <= 1e-9),
                json!({"design": self.tag, "resolution": self.resolution, "max_abs_difference": b_diff, "rule": "holds iff max |kappa*_B(WM1) - kappa*_B(WM2)| <= 1e-9 over the grid"}),
            ),
        )
    }

    /// Symmetries at sample points of the workspace.
    fn mode_symmetries(&self, grid: Grid) -> Claim {
        let d = &self.d;
        let search = Search::default();
        let mut worst = [0.0f64; 3];
        let (s120, c120) = (2.0 * std::f64::consts::PI / 3.0).sin_cos();
        // Rotation by k·120° for k = ±1 (cos 240° = cos 120°, sin 240° = -sin 120°).
        let rot = |p: V2, k: f64| V2::new(c120 * p.x - k * s120 * p.y, k * s120 * p.x + c120 * p.y);
        let cmp = |r: Option<PointResult>, base: &PointResult| -> f64 {
            r.map_or(f64::INFINITY, |r| {
                (0..3).map(|s| (r.best[s].0 - base.best[s].0).abs()).fold(0.0, f64::max)
            })
        };
        let mut n_pts = 0;
        for j in (0..grid.ny).step_by((grid.ny / 9).max(1)) {
            for i in (0..grid.nx).step_by((grid.nx / 9).max(1)) {
                let (x, y) = grid.centre(i, j);
                let p = V2::new(x, y);
                let (Some(a1), Some(a2)) = (
                    kappa_star_at(d, wm(1), x, y, &search),
                    kappa_star_at(d, wm(2), x, y, &search),
                ) else {
                    continue;
                };
                n_pts += 1;
                worst[0] = worst[0].max(cmp(kappa_star_at(d, wm(5), -x, y, &search), &a1));
                let p3 = rot(p, 1.0);
                worst[1] = worst[1].max(cmp(kappa_star_at(d, wm(3), p3.x, p3.y, &search), &a2));
                let p4 = rot(p, -1.0);
                worst[2] = worst[2].max(cmp(kappa_star_at(d, wm(4), p4.x, p4.y, &search), &a2));
            }
        }
        self.claim_on(
            "mode_symmetries",
            "WM5 is WM1 mirrored; WM3 and WM4 are WM2 rotated by 120° and 240°",
            judged(n_pts > 0, verdict(worst.iter().all(|&w| w <= MAP_TOL)),
            json!({
                "design": self.tag, "points": n_pts,
                "max_diff_WM5_vs_mirrored_WM1": worst[0], "max_diff_WM3_vs_WM2_rotated_120": worst[1], "max_diff_WM4_vs_WM2_rotated_240": worst[2],
                "rule": format!("holds iff every kappa* (all three matrices) agrees to {MAP_TOL:e} (the accuracy the maps guarantee; a broken symmetry shows as O(0.1)) at the mirrored / rotated points"),
            })),
        )
    }

    /// For any orientation there is a (parallel) singular configuration.
    fn singularity_at_every_orientation(&self) -> Claim {
        let d = &self.d;
        let lgrid = grid_for(d, None, SING_RES);
        let (mut tested, mut with_sing) = (0, 0);
        let mut missing = Vec::new();
        for k in 0..SING_ORIENTATIONS {
            let theta = -std::f64::consts::PI + (k as f64 + 0.5) * std::f64::consts::PI / 36.0;
            let mut reachable = false;
            let mut singular = false;
            let mut closest = Vec::new();
            for mode in [wm(1), wm(2)] {
                let (mut pos, mut neg) = (false, false);
                let mut min_kappa_a = f64::INFINITY;
                for c in 0..lgrid.len() {
                    let (x, y) = lgrid.centre(c % lgrid.nx, c / lgrid.nx);
                    if let Some(j) = d.jacobians_at(Pose::new(x, y, theta), mode) {
                        let det = j.det_a();
                        pos |= det > 0.0;
                        neg |= det < 0.0;
                        min_kappa_a = min_kappa_a.min(j.kappas()[0]);
                    }
                }
                reachable |= pos || neg;
                singular |= pos && neg;
                if pos || neg {
                    closest.push(json!({"mode": mode.number(), "min_kappa_A": min_kappa_a}));
                }
            }
            if reachable {
                tested += 1;
                if singular {
                    with_sing += 1;
                } else {
                    missing.push(json!({"theta_deg": theta.to_degrees(), "closest": closest}));
                }
            }
        }
        self.claim_on(
            "singularity_at_every_orientation",
            "For any orientation of the end-effector there is a singular configuration",
            judged(tested > 0, verdict(with_sing == tested),
            json!({
                "design": self.tag, "grid": SING_RES, "orientations_reachable": tested, "with_parallel_singularity": with_sing, "without": missing,
                "rule": format!("72 orientations (5° apart): holds iff for each orientation reachable in WM1 or WM2, det A changes sign inside the fixed-orientation workspace of one of them ({SING_RES}² grid); serial singularities, on the workspace boundary, exist trivially and are not counted. 'without' lists the others with the smallest kappa(Abar) met there"),
            })),
        )
    }

    /// Shapes of the loci.
    fn loci_shapes(&self, m1: &MapSet, m2: &MapSet) -> Claim {
        let (a1, c_a1, n_a1) = top_region(&m1.maps[0]);
        let (a2, _, n_a2) = top_region(&m2.maps[0]);
        let (k1, c_k1, n_k1) = top_region(&m1.maps[2]);
        let (k2, _, n_k2) = top_region(&m2.maps[2]);
        let cells = [n_a1, n_k1, n_a2, n_k2];
        self.claim_on(
            "loci_shapes",
            "The WM1 loci of Abar and Kbar resemble concentric circles around the isotropic pose; those of WM2 resemble ellipses",
            judged(cells.iter().any(|&c| c > 0), if cells.iter().any(|&c| c < MIN_REGION_CELLS) {
                Verdict::Inconclusive
            } else {
                verdict(a1 <= ROUND && k1 <= ROUND && a2 > ROUND && k2 > ROUND)
            },
            json!({
                "design": self.tag, "resolution": self.resolution, "region_cells_A1_K1_A2_K2": cells,
                "aspect_A_WM1": a1, "aspect_K_WM1": k1, "aspect_A_WM2": a2, "aspect_K_WM2": k2,
                "centroid_A_WM1": c_a1, "centroid_K_WM1": c_k1,
                "rule": format!("aspect = sqrt(eigenvalue ratio) of the second moments of the region kappa* >= 0.9·max; holds iff WM1 <= {ROUND} (near-circular) and WM2 > {ROUND} (elliptical), for both matrices; inconclusive if a region has fewer than {MIN_REGION_CELLS} cells"),
            })),
        )
    }
}

/// The R/r sweep behind the index claims of one reading.
struct Curves<'a, 'j> {
    judge: &'a Judge<'j>,
    rows: Vec<SweepRow>,
    /// The R/r values.
    rrs: Vec<f64>,
    /// The sweep's step.
    step: f64,
    /// l/r.
    lr: f64,
}

impl Curves<'_, '_> {
    fn series(&self, mode: i64, m: Matrix, f: fn(&SweepRow) -> f64) -> Vec<f64> {
        self.rows
            .iter()
            .filter(|r| r.mode.number() as i64 == mode && r.matrix == m)
            .map(f)
            .collect()
    }

    fn in_range(&self, v: f64) -> bool {
        v >= self.rrs[0] - 1e-9 && v <= self.rrs[self.rrs.len() - 1] + 1e-9
    }

    fn value_at(&self, ys: &[f64], x: f64) -> Option<f64> {
        self.rrs.iter().position(|&v| (v - x).abs() < 1e-9).map(|i| ys[i])
    }

    /// The mean of kappa* of (mode, matrix) at these R/r, at twice the
    /// sweep's resolution: a difference between two designs counts only if
    /// it survives the finer grid.
    fn fine(&self, xs: &[f64], mode: WorkingMode, m: Matrix) -> Result<Vec<f64>, StudyError> {
        let j = self.judge;
        let pts: Vec<(f64, f64)> = xs.iter().map(|&x| (x, self.lr)).collect();
        let label = format!("claims {} 2n check", j.rd);
        let designs = ratio_designs(&j.d, &pts)?;
        let plan = SweepPlan {
            designs: &designs,
            modes: &[mode],
            matrices: &[m],
            resolution: 2 * j.resolution,
            samples: None,
            estimate: false,
        };
        let rows = plan.rows(&j.ctx.with_design(&j.d), &label)?;
        Ok(rows.iter().map(|r| r.kappa_mean).collect())
    }

    /// The R/r at which S attains its maximum (S is exact: within S_TIE).
    fn s_attains(&self) -> (Vec<f64>, f64) {
        let s = self.series(1, Matrix::A, |r| r.s);
        let s_max = s
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        let attains = self
            .rrs
            .iter()
            .zip(&s)
            .filter(|(_, v)| **v >= s_max * (1.0 - S_TIE))
            .map(|(&x, _)| x)
            .collect();
        (attains, s_max)
    }

    fn s_max(&self) -> Claim {
        let (rrs, step) = (&self.rrs, self.step);
        let s = self.series(1, Matrix::A, |r| r.s);
        let arg_s = argmax(rrs, &s);
        let (attains, s_max) = self.s_attains();
        let s_half = self.value_at(&s, paper::S_MAX_AT);
        self.judge.claim_on(
            "S_max_at_R_over_r_0.5",
            "The workspace area S(R/r) is maximal at R/r = 0.5 (l/r = 2)",
            judged(s_max > 0.0, match s_half {
                Some(v) if self.in_range(paper::S_MAX_AT) => verdict(v >= s_max * (1.0 - S_TIE)),
                _ => Verdict::Inconclusive,
            },
            json!({"l_over_r": self.lr, "S_max": s_max, "S_at_0.5": s_half, "first_argmax_R_over_r": arg_s,
                "max_attained_from_to": [attains.first(), attains.last()], "range": [rrs[0], rrs[rrs.len() - 1], step],
                "rule": format!("S is exact (polygon area, no grid); holds iff S(0.5) is the sweep's maximum to {S_TIE:e} relative (S may be flat over a range of R/r, reported as max_attained_from_to)")})),
        )
    }

    /// "increases with R": the largest drop from a running maximum, and
    /// whether it survives twice the resolution.
    fn increases(&self) -> Result<Claim, StudyError> {
        let ka1 = self.series(1, Matrix::A, |r| r.kappa_mean);
        let mut drawdown = (0.0, f64::NAN, f64::NAN); // (drop, peak R/r, trough R/r)
        let mut peak: Option<(f64, f64)> = None;
        for (&x, &y) in self.rrs.iter().zip(&ka1) {
            if !y.is_finite() {
                continue;
            }
            match peak {
                Some((py, px)) if y < py => {
                    if py - y > drawdown.0 {
                        drawdown = (py - y, px, x);
                    }
                }
                _ => peak = Some((y, x)),
            }
        }
        let empty_from = self.rrs.iter().zip(&ka1).find(|(_, y)| !y.is_finite()).map(|(&x, _)| x);
        let fine_drop = if drawdown.0 > 0.0 {
            let v = self.fine(&[drawdown.1, drawdown.2], wm(1), Matrix::A)?;
            Some(v[0] - v[1])
        } else {
            None
        };
        Ok(self.judge.claim_on(
            "mean_kappa_A_WM1_increases_with_R",
            "The mean of kappa*(Abar) in WM1 increases with R",
            judged(ka1.iter().any(|y| y.is_finite()), verdict(fine_drop.is_none_or(|f| f <= 0.0)),
            json!({"first": ka1.first(), "last": ka1.last(),
                "largest_drop": drawdown.0, "drop_from_R_over_r": drawdown.1, "drop_to_R_over_r": drawdown.2,
                "same_drop_at_2n": fine_drop, "resolution": self.judge.resolution, "workspace_empty_from_R_over_r": empty_from,
                "rule": "holds iff the curve never falls below an earlier value, a fall counting only if it is still there at twice the resolution; judged where the workspace exists"})),
        ))
    }

    /// A claimed optimum: holds if the sweep's argmax is within `tol` of it;
    /// otherwise fails if the argmax design is still better at twice the
    /// resolution, inconclusive if the finer grid reverses the order.
    fn optimum(&self, mode: i64, m: Matrix, claimed: f64, tol: f64) -> Result<(Verdict, Value), StudyError> {
        let ys = self.series(mode, m, |r| r.kappa_mean);
        let arg = argmax(&self.rrs, &ys);
        let mut ev = json!({"claimed_R_over_r": claimed, "argmax_R_over_r": arg, "max": arg.and_then(|a| self.value_at(&ys, a)),
            "at_claimed": self.value_at(&ys, claimed), "tolerance": tol, "resolution": self.judge.resolution,
            "rule": format!("holds iff the sweep's maximum is within {tol} of R/r = {claimed}; otherwise fails if the maximum still beats the claimed design at twice the resolution, inconclusive if it does not")});
        if !self.in_range(claimed) {
            return Ok((Verdict::Inconclusive, ev));
        }
        let Some(a) = arg else {
            return Ok((Verdict::Inconclusive, no_data(ev)));
        };
        if (a - claimed).abs() <= tol + 1e-9 {
            return Ok((Verdict::Holds, ev));
        }
        let v = self.fine(&[a, claimed], wm(mode), m)?;
        ev["at_2n"] = json!({"argmax": v[0], "claimed": v[1]});
        Ok((
            if v[0] > v[1] {
                Verdict::Fails
            } else {
                Verdict::Inconclusive
            },
            ev,
        ))
    }

    fn b_same(&self) -> Claim {
        let kb1 = self.series(1, Matrix::B, |r| r.kappa_mean);
        let kb2 = self.series(2, Matrix::B, |r| r.kappa_mean);
        let both: Vec<f64> = kb1
            .iter()
            .zip(&kb2)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| (a - b).abs())
            .collect();
        let bd = both.iter().copied().fold(0.0, f64::max);
        self.judge.claim_on(
            "mean_kappa_B_same_WM1_WM2",
            "The mean of kappa*(B) is the same for WM1 and WM2 at every R/r",
            judged(
                !both.is_empty(),
                verdict(bd <= MAP_TOL),
                json!({"max_abs_difference": bd, "rule": format!("holds iff the two curves agree to {MAP_TOL:e} wherever both are defined")}),
            ),
        )
    }

    fn k_wm1_differs_from_s(&self) -> Claim {
        let kk1 = self.series(1, Matrix::K, |r| r.kappa_mean);
        let arg_k1 = argmax(&self.rrs, &kk1);
        let (attains, _) = self.s_attains();
        self.judge.claim_on(
            "WM1_kappa_K_optimum_differs_from_S_max",
            "For WM1 the optimum of the mean of kappa*(Kbar) and the maximum of S occur at different R/r (a compromise is needed)",
            judged(arg_k1.is_some(), match arg_k1 {
                Some(a) => verdict(!attains.iter().any(|&b| (a - b).abs() <= self.step / 2.0 + 1e-9)),
                None => Verdict::Inconclusive,
            },
            json!({"argmax_kappa_K_WM1": arg_k1, "S_max_attained_from_to": [attains.first(), attains.last()],
                "note": "the paper writes 'minimum value of kappa-bar(K1)': with kappa = sigma_min/sigma_max the optimum is the maximum",
                "rule": "holds iff the argmax of the mean of kappa*(Kbar) is more than half a step from every R/r at which S attains its maximum"})),
        )
    }

    /// The index claims, in the paper's order.
    fn claims(&self) -> Result<Vec<Claim>, StudyError> {
        let mut out = vec![self.s_max(), self.increases()?];
        let (v, ev) = self.optimum(2, Matrix::A, paper::WM2_OPTIMUM_AT, self.step / 2.0)?;
        out.push(self.judge.claim(
            "mean_kappa_A_WM2_max_at_2",
            "The mean of kappa*(Abar) in WM2 is maximal at R/r = 2",
            v,
            ev,
        ));
        out.push(self.b_same());
        out.push(self.k_wm1_differs_from_s());
        let (v, ev) = self.optimum(2, Matrix::K, paper::WM2_OPTIMUM_AT, 0.25)?;
        out.push(self.judge.claim(
            "WM2_kappa_K_optimum_near_2",
            "For WM2 the optimum of the mean of kappa*(Kbar) is close to R/r = 2",
            v,
            ev,
        ));
        Ok(out)
    }
}

/// Orientations tested for a parallel singularity, 5° apart.
const SING_ORIENTATIONS: usize = 72;

/// The sweep of the index claims over `designs`: both modes, the three
/// matrices, the default search, no error estimates.
fn claims_sweep(designs: &[(f64, f64, Design)], resolution: usize) -> SweepPlan<'_> {
    SweepPlan {
        designs,
        modes: &[WorkingMode::ALL[0], WorkingMode::ALL[1]],
        matrices: &Matrix::ALL,
        resolution,
        samples: None,
        estimate: false,
    }
}

fn claims_for(ctx: &Ctx, common: &Common, spec: &PaperClaims, reading: RReading) -> Result<Vec<Claim>, StudyError> {
    let base = ctx.design;
    let p = paper_of(base);
    let rr_paper = p.big_r() / p.r;
    let lr = p.l / p.r;
    let d = base
        .with_r_read_as(reading)
        .map_err(|e| StudyError::Invalid(format!("R read as the {}: {e}", reading.as_str())))?;
    let dp = *paper_of(&d);
    let resolution = common.map().resolution;
    let judge = Judge {
        ctx,
        tag: json!({"R_over_r": rr_paper, "l_over_r": lr, "rail_offset_over_r": dp.d / dp.r}),
        rd: reading.as_str(),
        resolution,
        d,
    };
    let mut out: Vec<Claim> = judge.isotropy(reading).into();
    // Maps of WM1, WM2 (and the symmetric modes at sample points).
    let grid = grid_for(&judge.d, None, resolution);
    let (m1, m2) = (judge.maps(grid, wm(1))?, judge.maps(grid, wm(2))?);
    out.push(judge.b_maps_identical(&m1, &m2));
    out.push(judge.mode_symmetries(grid));
    out.push(judge.singularity_at_every_orientation());
    out.push(judge.loci_shapes(&m1, &m2));

    // Index claims over an R/r sweep.
    let rrs = spec.r_over_r.values();
    let points: Vec<(f64, f64)> = rrs.iter().map(|&r| (r, lr)).collect();
    let designs = ratio_designs(&judge.d, &points)?;
    let rows =
        claims_sweep(&designs, resolution).rows(&ctx.with_design(&judge.d), &format!("claims {} sweep", judge.rd))?;
    let curves = Curves {
        judge: &judge,
        rows,
        rrs,
        step: spec.r_over_r.step(),
        lr,
    };
    out.extend(curves.claims()?);
    Ok(out)
}

fn run(ctx: &Ctx, common: &Common, spec: &PaperClaims) -> Result<StudyOutput, StudyError> {
    let name = &common.name;
    let mut all = Vec::new();
    for reading in [RReading::Circumradius, RReading::Inradius] {
        all.extend(claims_for(ctx, common, spec, reading)?);
    }
    let json_name = format!("{name}.json");
    write_json(&ctx.dir.join(&json_name), &all)?;
    let mut md = String::from("| claim | reading | verdict | evidence |\n|---|---|---|---|\n");
    for c in &all {
        let mut ev = c.evidence.clone();
        if let Some(o) = ev.as_object_mut() {
            o.remove("rule");
            o.remove("design");
        }
        md += &format!(
            "| {} | {} | **{}** | {} |\n",
            c.claim,
            c.reading,
            serde_json::to_value(c.verdict)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default(),
            ev.to_string().replace('|', "\\|")
        );
    }
    let md_name = format!("{name}.md");
    std::fs::write(ctx.dir.join(&md_name), &md).map_err(|error| crate::app::output::IoError {
        path: ctx.dir.join(&md_name),
        error,
    })?;
    let count = |r: &str, v: Verdict| all.iter().filter(|c| c.reading == r && c.verdict == v).count();
    let summary = format!(
        "circumradius: {} hold, {} fail, {} inconclusive; inradius: {} hold, {} fail, {} inconclusive",
        count("circumradius", Verdict::Holds),
        count("circumradius", Verdict::Fails),
        count("circumradius", Verdict::Inconclusive),
        count("inradius", Verdict::Holds),
        count("inradius", Verdict::Fails),
        count("inradius", Verdict::Inconclusive)
    );
    let report = format!(
        "## {name} (paper_claims)\n\nEach claim of the paper under both readings of R, with the numbers behind the verdict (rules in {json_name}).\n\n{md}"
    );
    // Verdicts drawn from no data are inconclusive, and said.
    let mut warnings = Vec::new();
    for reading in ["circumradius", "inradius"] {
        let ids: Vec<&str> = all
            .iter()
            .filter(|c| c.reading == reading && c.evidence.get("no_data").is_some())
            .map(|c| c.id)
            .collect();
        if !ids.is_empty() {
            warnings.push(format!(
                "R read as the {reading}: {} claim(s) had no reachable point to be judged on (an empty workspace), so they are inconclusive: {}",
                ids.len(),
                ids.join(", ")
            ));
        }
    }
    Ok(StudyOutput {
        agreement: Vec::new(),
        warnings,
        files: vec![json_name, md_name],
        summary,
        report,
    })
}
