//! Isoconditioning maps: `kappa*(x, y) = max over theta of kappa(M)`, over
//! the orientations at which (x, y) is reachable (`docs/model.md`,
//! "Isoconditioning loci and global indices"), with the maximising theta.
//!
//! The optimum must be right, not approximately right. kappa(theta) is
//! multi-modal, the reachable orientations are up to two intervals, and the
//! maximum often sits at an interval end, where a leg is at |h_i| = l and
//! kappa(Abar) has a square-root cusp (a sampled scan is biased low there by
//! ~sqrt(spacing)). So, per point:
//! 1. the intervals come in closed form ([`crate::kinematics::workspace`]) and their
//!    ends are evaluated exactly, with the limiting leg pinned (m_i = 0);
//! 2. each interval is scanned at [`Search::samples`] orientations (the
//!    kappas asked for from one inverse kinematics, several orientations
//!    per kernel call on the CPU's widest instruction set: `crate::cpu`);
//! 3. every sampled local maximum that could beat the best sample (it is
//!    within twice the largest sample-to-sample change of it) is refined by
//!    Brent's method inside its bracketing cells, which also handles kinked
//!    maxima (where singular values cross) and the cusp next to an end;
//! 4. the cells near the top are probed just inside both ends: a cell into
//!    which kappa rises from both ends holds a maximum, and is searched by
//!    Brent's method on its own if no bracket's search ended inside it. A
//!    sampled scan cannot see such a peak: near isotropy, singular values
//!    cross in kinks a few hundredths of a radian apart, and a peak can sit
//!    between two samples on its flanks (`docs/model.md`, "Search per
//!    point").
//!
//! The Brent searches of a grid row (steps 3 and 4) run in lock-step, one
//! per lane of the batch kernel ([`Brent`]); each takes the steps it would
//! take alone.
//!
//! Ties (within 1e-12) go to the smallest |theta|, then the larger theta.
//! Rows of the grid are independent units of work: the result is the same
//! bit for bit whatever the number of threads.

use crate::analysis::edges::boundary_cells;
use crate::analysis::grid::{Grid, KappaMap, Matrix};
use crate::analysis::optimize::Brent;
use crate::cpu::{Isa, multiversion};
use crate::kinematics::design::Design;
use crate::kinematics::error::DesignError;
use crate::kinematics::geometry::{Pose, wrap_angle};
use crate::kinematics::jacobian::kappas_chunked;
use crate::kinematics::mode::WorkingMode;
use crate::kinematics::workspace::{Interval, reach_at};
use crate::parallel::Parallelism;

/// How kappa* is searched over theta.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Search {
    /// Scan samples per reachable interval (ends included).
    pub samples: usize,
    /// Brent's interval width at convergence (rad).
    pub xtol: f64,
}

impl Default for Search {
    fn default() -> Self {
        // 48 samples with the probes of the cells near the top: every cell of
        // ten designs' 101² maps but one within 1e-6 of the same search at
        // 400 samples, and 160 random points within 1e-6 of a 100 000-
        // orientation brute force (tests/maps.rs; docs/model.md, "Search per
        // point"). More samples alone do not do it: without the probes, 96
        // still missed by 3.8e-5. Brent to 1e-10 rad leaves < 1e-9 in kappa
        // even at a kink.
        Search {
            samples: 48,
            xtol: 1e-10,
        }
    }
}

/// kappa* at one point for the three matrices: `(kappa, theta)` per
/// matrix in the order `[Abar, B, Kbar]`, and the integral of each kappa
/// over the reachable orientations with their measure (for the mean over
/// (x, y, theta)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointResult {
    /// `(kappa*, theta_opt)` for Abar, B, Kbar.
    pub best: [(f64, f64); 3],
    /// Integral over the reachable orientations of kappa (rad), per matrix.
    pub integral: [f64; 3],
    /// Measure of the reachable orientations (rad).
    pub measure: f64,
}

/// Tie margin between candidate optima.
const TIE: f64 = 1e-12;

/// Tie margin between the |theta| of tied optima: ten times Brent's
/// default tolerance (`Search::default`), so that two searches converging
/// on mirror peaks (±theta*, |theta| equal to within their tolerance) tie
/// and the positive angle wins, whatever order they come in.
const ANGLE_TIE: f64 = 1e-9;

fn better(cand: (f64, f64), best: (f64, f64)) -> bool {
    if cand.0.is_nan() {
        return false;
    }
    if cand.0 > best.0 + TIE {
        return true;
    }
    if cand.0 < best.0 - TIE {
        return false;
    }
    let (a, b) = (cand.1.abs(), best.1.abs());
    a < b - ANGLE_TIE || ((a - b).abs() <= ANGLE_TIE && cand.1 > best.1)
}

/// kappa* of all three matrices at (x, y) (m) in `mode`; None outside the
/// workspace.
pub fn kappa_star_at(design: &Design, mode: WorkingMode, x: f64, y: f64, search: &Search) -> Option<PointResult> {
    kappa_star_at_for(design, mode, x, y, search, [true; 3])
}

/// [`kappa_star_at`] for the matrices flagged in `which` (`[Abar, B,
/// Kbar]`) only: the others' kappa*, theta and integral are NaN, and cost
/// nothing. Those asked for are the same bits whatever else is asked.
pub fn kappa_star_at_for(
    design: &Design,
    mode: WorkingMode,
    x: f64,
    y: f64,
    search: &Search,
    which: [bool; 3],
) -> Option<PointResult> {
    point_on(Isa::best(), design, mode, x, y, search, which)
}

multiversion!(fn point_on => point(design: &Design, mode: WorkingMode, x: f64, y: f64, search: &Search, which: [bool; 3]) -> Option<PointResult>);

/// [`kappa_star_at_for`] through [`points`].
#[inline(always)]
fn point<const P: usize, const L: usize>(
    design: &Design,
    mode: WorkingMode,
    x: f64,
    y: f64,
    search: &Search,
    which: [bool; 3],
) -> Option<PointResult> {
    points::<P, L>(design, mode, &[(x, y)], search, which)[0]
}

multiversion!(fn points_on => points(design: &Design, mode: WorkingMode, at: &[(f64, f64)], search: &Search, which: [bool; 3]) -> Vec<Option<PointResult>>);

/// A candidate for the maximum of one matrix at one point: a sample, and
/// the Brent search that refines it (an index into that matrix's
/// searches); or a cell whose search waits on the search of a bracket
/// around it (`Deferred`).
struct Candidate {
    point: usize,
    slot: usize,
    sample: (f64, f64),
    search: Option<usize>,
    deferred: Option<Deferred>,
}

/// A cell that holds a maximum inside a sampled maximum's bracket: searched
/// on its own only if the bracket's search ends outside it (a second
/// maximum beside the one the bracket's search found).
#[derive(Clone, Copy)]
struct Deferred {
    cell: (f64, f64),
    after: usize,
}

/// [`kappa_star_at_for`] at every point of `at`, P orientations per kernel
/// call: first every point's scan, then the refinements of all of them,
/// one matrix at a time, their Brent searches in lock-step so that each
/// kernel call evaluates P of them (`lock_step`), then each point's
/// candidates in the order of the one-point algorithm. Each point's result
/// is the same bits whatever the other points (lanes never mix).
#[inline(always)]
fn points<const P: usize, const L: usize>(
    design: &Design,
    mode: WorkingMode,
    at: &[(f64, f64)],
    search: &Search,
    which: [bool; 3],
) -> Vec<Option<PointResult>> {
    // Interval ends come from acos of a bound: pin a leg that overshoots
    // |h_i| = l by a rounding error (~eps·scale) at the limit.
    let pin = crate::kinematics::ik::PIN * design.scale();
    let n = search.samples.max(2);
    let mut ts = Vec::with_capacity(n + P);
    let mut vals: Vec<[f64; 3]> = Vec::with_capacity(n + P);
    let mut probe = Probes::default();
    let mut out: Vec<Option<PointResult>> = Vec::with_capacity(at.len());
    let mut candidates: Vec<Candidate> = Vec::new();
    let mut searches: [Vec<(usize, Brent)>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for (ip, &(x, y)) in at.iter().enumerate() {
        let Some(o) = reach_at(design, mode, x, y) else {
            out.push(None);
            continue;
        };
        let mut integral = [f64::NAN; 3];
        for s in 0..3 {
            if which[s] {
                integral[s] = 0.0;
            }
        }
        for iv in &o.intervals {
            scan::<P, L>(design, mode, x, y, iv, n, pin, which, &mut ts, &mut vals);
            let h = (iv.t1 - iv.t0) / n as f64;
            for s in 0..3 {
                if !which[s] {
                    continue;
                }
                // Trapezoid rule over the interval for the (x, y, theta) mean.
                let sum: f64 = vals.iter().map(|v| v[s]).sum::<f64>() - 0.5 * (vals[0][s] + vals[n][s]);
                integral[s] += sum * h;
                let (cand, list) = (&mut candidates, &mut searches[s]);
                candidates_of::<P, L>(
                    design,
                    mode,
                    pin,
                    (x, y),
                    ip,
                    s,
                    &ts,
                    &vals,
                    search.xtol,
                    &mut probe,
                    cand,
                    list,
                );
            }
        }
        out.push(Some(PointResult {
            best: [(f64::NAN, f64::NAN); 3],
            integral,
            measure: o.measure,
        }));
    }
    for (s, list) in searches.iter_mut().enumerate() {
        lock_step::<P, L>(design, mode, pin, at, s, list);
    }
    // The deferred cells whose bracket's search ended outside them.
    let firsts = [searches[0].len(), searches[1].len(), searches[2].len()];
    for c in candidates.iter_mut() {
        if let Some(d) = c.deferred {
            let list = &mut searches[c.slot];
            let (t, _) = list[d.after].1.best();
            if !(t > d.cell.0 && t < d.cell.1) {
                list.push((
                    c.point,
                    Brent::new(d.cell.0, d.cell.1, c.sample.1, c.sample.0, search.xtol),
                ));
                c.search = Some(list.len() - 1);
            }
        }
    }
    for (s, list) in searches.iter_mut().enumerate() {
        lock_step::<P, L>(design, mode, pin, at, s, &mut list[firsts[s]..]);
    }
    let mut best = vec![[(f64::NEG_INFINITY, f64::NAN); 3]; at.len()];
    for c in &candidates {
        if c.deferred.is_some() && c.search.is_none() {
            continue;
        }
        let b = &mut best[c.point][c.slot];
        if better(c.sample, *b) {
            *b = c.sample;
        }
        if let Some(k) = c.search {
            let (t, v) = searches[c.slot][k].1.best();
            if better((v, t), *b) {
                *b = (v, t);
            }
        }
    }
    for (r, b) in out.iter_mut().zip(&best) {
        if let Some(r) = r {
            for s in (0..3).filter(|&s| which[s]) {
                r.best[s] = (b[s].0, wrap_angle(b[s].1));
            }
        }
    }
    out
}

/// How far inside a cell, as a fraction of its width, the probes look
/// whether kappa rises into it from its ends: far enough that kappa's change
/// there (~1e-6·h·|kappa'|) stands well above its rounding (~1e-15), near
/// enough that almost never does an extremum lie between.
const PROBE_STEP: f64 = 1e-6;

/// Samples the interval at n + 1 orientations (ends pinned), P per kernel
/// call; an unreachable sample (a rounding error past a pinned end) counts
/// as kappa = 0.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn scan<const P: usize, const L: usize>(
    design: &Design,
    mode: WorkingMode,
    x: f64,
    y: f64,
    iv: &Interval,
    n: usize,
    pin: f64,
    which: [bool; 3],
    ts: &mut Vec<f64>,
    vals: &mut Vec<[f64; 3]>,
) {
    ts.clear();
    vals.clear();
    let h = (iv.t1 - iv.t0) / n as f64;
    ts.extend((0..=n).map(|k| if k == n { iv.t1 } else { iv.t0 + k as f64 * h }));
    let zero = which.map(|w| if w { 0.0 } else { f64::NAN });
    kappas_chunked::<P, L>(
        design,
        mode,
        pin,
        ts.len(),
        |k| Pose::new(x, y, wrap_angle(ts[k])),
        which,
        |v| vals.push(v.unwrap_or(zero)),
    );
}

/// Scratch space of [`candidates_of`]'s probes.
#[derive(Default)]
struct Probes {
    cells: Vec<usize>,
    brackets: Vec<Option<usize>>,
    ts: Vec<f64>,
    vals: Vec<f64>,
}

/// The candidates for the maximum of matrix slot `s` at point `ip` = (x,
/// y) on one interval, from its scan (`ts`, `vals`: n + 1 samples).
///
/// Each sampled local maximum within twice the largest sample-to-sample
/// change of the best is a candidate itself (exact at a pinned end), with a
/// Brent search across its two cells: as before the probes.
///
/// The cells near the top, those whose better end lies within the largest
/// change between neighbouring samples (over the cell and the one on each
/// side) of the best sample, are probed just inside both ends
/// (`PROBE_STEP`). A cell into which kappa rises from both ends holds a
/// maximum inside: a Brent search in the cell, from its better end; when
/// the cell lies in a sampled maximum's bracket, that search is deferred
/// and run only if the bracket's search ended outside the cell. This finds
/// a peak that no sample shows (a kink where singular values cross, near
/// isotropy, between two samples on its flanks), and a second maximum
/// beside the one a bracket's search found (both found by comparing full
/// maps with a scan eight times denser). A maximum and a minimum in one
/// cell leave no sign at its ends; those the probes cannot find.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn candidates_of<const P: usize, const L: usize>(
    design: &Design,
    mode: WorkingMode,
    pin: f64,
    (x, y): (f64, f64),
    ip: usize,
    s: usize,
    ts: &[f64],
    vals: &[[f64; 3]],
    xtol: f64,
    probe: &mut Probes,
    candidates: &mut Vec<Candidate>,
    searches: &mut Vec<(usize, Brent)>,
) {
    let n = ts.len() - 1;
    let v = |k: usize| vals[k][s];
    let top = (0..=n).map(v).fold(f64::NEG_INFINITY, f64::max);
    let change = |c: usize| (v(c + 1) - v(c)).abs();
    let step = (0..n).map(change).fold(0.0, f64::max);
    let floor = top - (2.0 * step + 1e-9);
    // The cells near the top, probed at both ends.
    probe.cells.clear();
    probe.ts.clear();
    probe.vals.clear();
    for c in 0..n {
        let local = change(c)
            .max(if c > 0 { change(c - 1) } else { 0.0 })
            .max(if c + 1 < n { change(c + 1) } else { 0.0 });
        if v(c).max(v(c + 1)) + local + 1e-9 >= top {
            let d = PROBE_STEP * (ts[c + 1] - ts[c]);
            probe.cells.push(c);
            probe.ts.push(ts[c] + d);
            probe.ts.push(ts[c + 1] - d);
        }
    }
    let probe_ts = &probe.ts;
    kappa_of::<P, L>(
        design,
        mode,
        pin,
        s,
        probe_ts.len(),
        |k| Pose::new(x, y, wrap_angle(probe_ts[k])),
        &mut probe.vals,
    );
    // Whether cell c holds a maximum inside (kappa rises into it from both
    // ends); false for a cell not probed.
    let holds = |c: usize| match probe.cells.binary_search(&c) {
        Ok(q) => probe.vals[2 * q] > v(c) && probe.vals[2 * q + 1] > v(c + 1),
        Err(_) => false,
    };
    let mut push = |sample: (f64, f64), cell: Option<(f64, f64)>, deferred: Option<Deferred>| {
        let search = cell.filter(|(lo, hi)| hi > lo).map(|(lo, hi)| {
            searches.push((ip, Brent::new(lo, hi, sample.1, sample.0, xtol)));
            searches.len() - 1
        });
        candidates.push(Candidate {
            point: ip,
            slot: s,
            sample,
            search,
            deferred,
        });
        search
    };
    let local_max = |k: usize| v(k) >= floor && (k == 0 || v(k) >= v(k - 1)) && (k == n || v(k) >= v(k + 1));
    probe.brackets.clear();
    for k in 0..=n {
        let search = if local_max(k) {
            let bracket = (ts[k.saturating_sub(1)], ts[(k + 1).min(n)]);
            push((v(k), ts[k]), Some(bracket), None)
        } else {
            None
        };
        probe.brackets.push(search);
    }
    for c in 0..n {
        if !holds(c) {
            continue;
        }
        let start = if v(c + 1) > v(c) { c + 1 } else { c };
        let sample = (v(start), ts[start]);
        let cell = (ts[c], ts[c + 1]);
        match probe.brackets[c].or(probe.brackets[c + 1]) {
            Some(after) => {
                push(sample, None, Some(Deferred { cell, after }));
            }
            None => {
                push(sample, Some(cell), None);
            }
        }
    }
}

/// kappa of matrix slot `s` alone at the n poses `pose(0..n)`, appended to
/// `out` (NaN where unreachable): the probes' and the Brent searches'
/// evaluations, P per kernel call.
#[inline(always)]
fn kappa_of<const P: usize, const L: usize>(
    design: &Design,
    mode: WorkingMode,
    pin: f64,
    s: usize,
    n: usize,
    pose: impl Fn(usize) -> Pose,
    out: &mut Vec<f64>,
) {
    let which = [s == 0, s == 1, s == 2];
    kappas_chunked::<P, L>(design, mode, pin, n, pose, which, |v| {
        out.push(match v {
            Some(v) => v[s],
            None => f64::NAN,
        })
    });
}

/// Runs the Brent searches of matrix slot `s` (each with its point's index
/// into `at`) in lock-step to convergence: each round asks every search
/// still running for its next orientation and evaluates them all in one
/// batch, P per kernel call. Each search takes the steps it would take
/// alone, to the bit: kappa from a lane of the batch kernel is the bits of
/// the single-pose kappa (`Jacobians::kappas_many`), NaN where unreachable.
#[inline(always)]
fn lock_step<const P: usize, const L: usize>(
    design: &Design,
    mode: WorkingMode,
    pin: f64,
    at: &[(f64, f64)],
    s: usize,
    searches: &mut [(usize, Brent)],
) {
    let mut live: Vec<usize> = (0..searches.len()).collect();
    let mut asked: Vec<usize> = Vec::with_capacity(live.len());
    let mut poses: Vec<Pose> = Vec::with_capacity(live.len());
    let mut values: Vec<f64> = Vec::with_capacity(live.len());
    while !live.is_empty() {
        asked.clear();
        poses.clear();
        for &k in &live {
            let (ip, ref mut b) = searches[k];
            if let Some(u) = b.next_point() {
                let (x, y) = at[ip];
                poses.push(Pose::new(x, y, wrap_angle(u)));
                asked.push(k);
            }
        }
        values.clear();
        kappa_of::<P, L>(design, mode, pin, s, poses.len(), |k| poses[k], &mut values);
        for (&k, &f) in asked.iter().zip(&values) {
            searches[k].1.tell(f);
        }
        std::mem::swap(&mut live, &mut asked);
    }
}

/// All three kappa* maps of one working mode, and the per-cell integrals
/// for the (x, y, theta) means, grid rows computed on `par`; `progress` is
/// told the number of cells after each grid row.
pub fn kappa_star_maps(
    design: &Design,
    mode: WorkingMode,
    grid: Grid,
    search: &Search,
    par: &Parallelism,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<MapSet, DesignError> {
    kappa_star_maps_for(design, mode, grid, search, par, progress, [true; 3])
}

/// [`kappa_star_maps`] for the matrices flagged in `which` only: the
/// others' maps and (x, y, theta) integrals are NaN, and cost nothing.
pub fn kappa_star_maps_for(
    design: &Design,
    mode: WorkingMode,
    grid: Grid,
    search: &Search,
    par: &Parallelism,
    progress: &(dyn Fn(usize) + Sync),
    which: [bool; 3],
) -> Result<MapSet, DesignError> {
    kappa_star_maps_on(Isa::best(), design, mode, grid, search, par, progress, which)
}

/// [`kappa_star_maps_for`] with the rows compiled for `isa` (the same bits
/// on every [`Isa`]; `crate::cpu`).
#[allow(clippy::too_many_arguments)]
pub fn kappa_star_maps_on(
    isa: Isa,
    design: &Design,
    mode: WorkingMode,
    grid: Grid,
    search: &Search,
    par: &Parallelism,
    progress: &(dyn Fn(usize) + Sync),
    which: [bool; 3],
) -> Result<MapSet, DesignError> {
    let rows = |j: usize| -> Vec<Option<PointResult>> {
        let out = row_on(isa, design, mode, &grid, j, search, which);
        progress(grid.nx);
        out
    };
    let cells: Vec<Vec<Option<PointResult>>> = par.map(grid.ny, rows);
    // Where the quadrature knows its boundary (`crate::analysis::edges`),
    // the cells it crosses are evaluated again at a point of their part
    // inside, weighted by that part's area (`MapSet::mean_kappa_star`).
    // In batches, so that their refinements share kernel calls (each
    // point's result is the same bits whatever the batch).
    const BATCH: usize = 64;
    let edges = boundary_cells(design, mode, &grid, par).map(|parts| {
        let batches = par.map(parts.len().div_ceil(BATCH), |b| {
            let part = &parts[b * BATCH..((b + 1) * BATCH).min(parts.len())];
            let at: Vec<(f64, f64)> = part.iter().map(|c| (c.at.x, c.at.y)).collect();
            let r = points_on(isa, design, mode, &at, search, which);
            part.iter()
                .zip(r)
                .map(|(c, r)| EdgeCell {
                    cell: c.cell,
                    area: c.area,
                    kappa: r.map_or([f64::NAN; 3], |r| r.best.map(|b| b.0)),
                })
                .collect::<Vec<_>>()
        });
        batches.into_iter().flatten().collect()
    });
    let mut set = MapSet::assemble(design, mode, grid, cells.into_iter().flatten().collect(), which);
    set.edges = edges;
    Ok(set)
}

/// A cell the workspace's boundary crosses: the area of its part inside
/// (m²) and kappa* at a point of that part (`[Abar, B, Kbar]`; NaN for a
/// matrix not computed, or if the point missed the workspace by a rounding
/// error). The point is the part's centroid where the part is clipped, the
/// centroid of its reachable samples where it is sub-sampled
/// (`crate::analysis::edges`).
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeCell {
    /// Cell index in the grid.
    pub cell: usize,
    /// Area of the part inside the workspace (m²).
    pub area: f64,
    /// kappa* at its centroid, per matrix.
    pub kappa: [f64; 3],
}

multiversion!(fn row_on => row(design: &Design, mode: WorkingMode, grid: &Grid, j: usize, search: &Search, which: [bool; 3]) -> Vec<Option<PointResult>>);

/// Grid row `j` of the kappa* maps, P orientations per kernel call.
#[inline(always)]
fn row<const P: usize, const L: usize>(
    design: &Design,
    mode: WorkingMode,
    grid: &Grid,
    j: usize,
    search: &Search,
    which: [bool; 3],
) -> Vec<Option<PointResult>> {
    let at: Vec<(f64, f64)> = (0..grid.nx).map(|i| grid.centre(i, j)).collect();
    points::<P, L>(design, mode, &at, search, which)
}

/// The three kappa* maps of one mode with the (x, y, theta) integrals.
#[derive(Debug, Clone)]
pub struct MapSet {
    /// Maps of Abar, B, Kbar.
    pub maps: [KappaMap; 3],
    /// Sum over reachable cells of the integral of kappa over theta (rad),
    /// per matrix.
    pub theta_integral: [f64; 3],
    /// Sum over reachable cells of the measure of reachable theta (rad).
    pub theta_measure: f64,
    /// The matrices computed (`[Abar, B, Kbar]`); the others' maps and
    /// integrals are NaN.
    pub which: [bool; 3],
    /// The cells the workspace's boundary crosses, evaluated at a point of
    /// their part inside, with its area: clipped exactly where the
    /// workspace is the paper's polygon, sub-sampled for a 3-RPR
    /// (`crate::analysis::edges`); None for the other designs.
    pub edges: Option<Vec<EdgeCell>>,
}

impl MapSet {
    fn assemble(
        design: &Design,
        mode: WorkingMode,
        grid: Grid,
        cells: Vec<Option<PointResult>>,
        which: [bool; 3],
    ) -> MapSet {
        let mut kappa = [
            vec![f64::NAN; grid.len()],
            vec![f64::NAN; grid.len()],
            vec![f64::NAN; grid.len()],
        ];
        let mut theta = kappa.clone();
        let mut theta_integral = [0.0; 3];
        let mut theta_measure = 0.0;
        // Sequential sums in cell order: the same bits whatever the threads.
        for (c, r) in cells.iter().enumerate() {
            if let Some(r) = r {
                for s in 0..3 {
                    kappa[s][c] = r.best[s].0;
                    theta[s][c] = r.best[s].1;
                    theta_integral[s] += r.integral[s];
                }
                theta_measure += r.measure;
            }
        }
        let [ka, kb, kk] = kappa;
        let [ta, tb, tk] = theta;
        let map = |matrix, kappa, theta| KappaMap {
            design: design.clone(),
            matrix,
            mode,
            grid,
            kappa,
            theta,
            fixed_theta: None,
        };
        MapSet {
            maps: [map(Matrix::A, ka, ta), map(Matrix::B, kb, tb), map(Matrix::K, kk, tk)],
            theta_integral,
            theta_measure,
            which,
            edges: None,
        }
    }

    /// Every number of the set (maps, theta maps, integrals, measure) as its
    /// bits: two computations are the same when these are equal.
    pub fn to_bits(&self) -> Vec<u64> {
        let mut v: Vec<u64> = self
            .maps
            .iter()
            .flat_map(|m| m.kappa.iter().chain(&m.theta).map(|x| x.to_bits()))
            .collect();
        v.extend(self.theta_integral.map(f64::to_bits));
        v.push(self.theta_measure.to_bits());
        for e in self.edges.iter().flatten() {
            v.push(e.cell as u64);
            v.push(e.area.to_bits());
            v.extend(e.kappa.map(f64::to_bits));
        }
        v
    }

    /// Whether matrix slot `m` (0 Abar, 1 B, 2 Kbar) was computed.
    pub fn has(&self, m: usize) -> bool {
        self.which[m]
    }

    /// The set as computing only `which` would give it: the other maps and
    /// integrals NaN (those of `which` must have been computed).
    pub fn only(&self, which: [bool; 3]) -> MapSet {
        self.clone().into_only(which)
    }

    /// [`MapSet::only`], in place.
    pub fn into_only(mut self, which: [bool; 3]) -> MapSet {
        debug_assert!((0..3).all(|m| !which[m] || self.which[m]));
        for m in (0..3).filter(|&m| !which[m]) {
            self.maps[m].kappa.fill(f64::NAN);
            self.maps[m].theta.fill(f64::NAN);
            self.theta_integral[m] = f64::NAN;
            for e in self.edges.iter_mut().flatten() {
                e.kappa[m] = f64::NAN;
            }
        }
        self.which = which;
        self
    }

    /// Mean of kappa* over the workspace (the paper's kappa-bar), per
    /// matrix.
    ///
    /// Where the workspace is a polygon (the paper's 3-PRR without a
    /// stroke), the midpoint rule on the cells inside it and, on each cell
    /// its boundary crosses, kappa* at the centroid of the part inside
    /// weighted by that part's area: second order in the cell size, where
    /// the plain mean over the cells whose centre is reachable is first
    /// order (its boundary cells count whole or not at all). For a 3-RPR
    /// the same with each cut cell's part sub-sampled
    /// (`crate::analysis::edges`). Elsewhere that plain mean, which was
    /// measured closer there (`docs/model.md`, "Means").
    pub fn mean_kappa_star(&self) -> [f64; 3] {
        std::array::from_fn(|s| {
            let kappa = &self.maps[s].kappa;
            let Some(edges) = &self.edges else {
                let v: Vec<f64> = kappa.iter().copied().filter(|k| k.is_finite()).collect();
                return if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                };
            };
            let mut edge = vec![false; kappa.len()];
            for e in edges {
                edge[e.cell] = true;
            }
            let full = self.maps[s].grid.cell_area();
            let (mut sum, mut weight) = (0.0, 0.0);
            for (c, &k) in kappa.iter().enumerate() {
                if !edge[c] && k.is_finite() {
                    sum += k * full;
                    weight += full;
                }
            }
            for e in edges.iter().filter(|e| e.kappa[s].is_finite()) {
                sum += e.kappa[s] * e.area;
                weight += e.area;
            }
            if weight > 0.0 { sum / weight } else { f64::NAN }
        })
    }

    /// Mean of kappa over the reachable (x, y, theta) set, per matrix.
    pub fn mean_kappa_xyt(&self) -> [f64; 3] {
        self.theta_integral.map(|s| {
            if self.theta_measure > 0.0 {
                s / self.theta_measure
            } else {
                f64::NAN
            }
        })
    }

    /// Workspace area estimated from the grid (m²): reachable cells × cell area.
    /// (A cell counts if any computed map has a value there: maps not asked
    /// for are NaN everywhere.)
    pub fn grid_area(&self) -> f64 {
        self.grid_area_of([true; 3])
    }

    /// [`MapSet::grid_area`] counting the maps of `which` only: what
    /// `self.only(which).grid_area()` gives.
    pub fn grid_area_of(&self, which: [bool; 3]) -> f64 {
        let reachable = (0..self.maps[0].kappa.len())
            .filter(|&c| (0..3).any(|m| which[m] && self.maps[m].kappa[c].is_finite()))
            .count();
        reachable as f64 * self.maps[0].grid.cell_area()
    }
}

/// The global indices of one matrix and mode at one resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Indices {
    /// Cells per side.
    pub resolution: usize,
    /// Workspace area from the grid (m²).
    pub s_grid: f64,
    /// Mean of kappa* over the workspace (the paper's kappa-bar).
    pub kappa_mean: f64,
    /// Mean of kappa over the reachable (x, y, theta) set.
    pub kappa_mean_xyt: f64,
}

/// The global indices of `matrix` in `mode` on an `n`×`n` grid over the
/// default box ([`crate::kinematics::workspace::default_box`]).
pub fn global_indices(
    design: &Design,
    matrix: Matrix,
    mode: WorkingMode,
    n: usize,
    search: &Search,
    par: &Parallelism,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Indices, DesignError> {
    let [x0, x1, y0, y1] = crate::kinematics::workspace::default_box(design);
    let grid = Grid::new(x0, x1, y0, y1, n, n);
    let which = Matrix::ALL.map(|m| m == matrix);
    let set = kappa_star_maps_for(design, mode, grid, search, par, progress, which)?;
    Ok(Indices::of(&set, matrix))
}

impl Indices {
    /// The indices of `matrix` from its maps (on an n×n grid).
    pub fn of(set: &MapSet, matrix: Matrix) -> Indices {
        Indices {
            resolution: set.maps[0].grid.nx,
            s_grid: set.grid_area(),
            kappa_mean: set.mean_kappa_star()[matrix.slot()],
            kappa_mean_xyt: set.mean_kappa_xyt()[matrix.slot()],
        }
    }
}

/// The resolutions of the coarser maps of a mean's error estimate
/// ([`mean_error_estimate`]): about a half and
/// two thirds of `n` (None below 6 cells).
pub fn coarser_resolutions(n: usize) -> Option<[usize; 2]> {
    (n >= 6).then_some([n.div_ceil(2), (2 * n).div_ceil(3)])
}

/// The estimated error of a grid mean `v_n` at resolution `n` from the same
/// mean at coarser resolutions `m`: the larger of `|v_n − v_m| / (n/m −
/// 1)`, what an error `C·h` would give (`docs/model.md`, "Isoconditioning
/// loci and global indices": an indicator, not a bound; two coarser grids,
/// because one alone cancels by chance). NaN without a coarser mean, or
/// where a mean is not finite (an empty workspace at some resolution):
/// never an estimate from one coarser grid alone.
pub fn mean_error_estimate(v_n: f64, n: usize, coarse: &[(f64, usize)]) -> f64 {
    if coarse.is_empty() || !v_n.is_finite() || coarse.iter().any(|c| !c.0.is_finite()) {
        return f64::NAN;
    }
    coarse
        .iter()
        .map(|&(v_m, m)| (v_n - v_m).abs() / (n as f64 / m as f64 - 1.0))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// kappa of each matrix at a fixed orientation `theta` (rad) over the grid.
pub fn fixed_orientation_maps(
    design: &Design,
    mode: WorkingMode,
    grid: Grid,
    theta: f64,
    par: &Parallelism,
) -> [KappaMap; 3] {
    // A grid row per work item, through the dispatched batch kernel.
    let rows: Vec<Vec<Option<[f64; 3]>>> = par.map(grid.ny, |j| {
        let poses: Vec<Pose> = (0..grid.nx)
            .map(|i| {
                let (x, y) = grid.centre(i, j);
                Pose::new(x, y, theta)
            })
            .collect();
        design.kappas_batch(&poses, mode, [true; 3])
    });
    let cells: Vec<Option<[f64; 3]>> = rows.into_iter().flatten().collect();
    Matrix::ALL.map(|m| KappaMap {
        design: design.clone(),
        matrix: m,
        mode,
        grid,
        kappa: cells.iter().map(|c| c.map_or(f64::NAN, |k| k[m.slot()])).collect(),
        theta: cells
            .iter()
            .map(|c| if c.is_some() { theta } else { f64::NAN })
            .collect(),
        fixed_theta: Some(theta),
    })
}
