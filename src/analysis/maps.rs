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
//! 2. each interval is scanned at [`Search::samples`] orientations (all
//!    three kappas from one inverse kinematics);
//! 3. every sampled local maximum that could beat the best sample (it is
//!    within twice the largest sample-to-sample change of it) is refined by
//!    Brent's method inside its bracketing cells, which also handles kinked
//!    maxima (where singular values cross) and the cusp next to an end.
//!
//! Ties (within 1e-12) go to the smallest |theta|, then the larger theta.
//! Rows of the grid are independent units of work: the result is the same
//! bit for bit whatever the number of threads.

use crate::analysis::grid::{Grid, KappaMap, Matrix};
use crate::analysis::optimize::brent_max;
use crate::kinematics::design::Design;
use crate::kinematics::error::DesignError;
use crate::kinematics::geometry::{Pose, wrap_angle};
use crate::kinematics::jacobian::Jacobians;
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
        // Measured against a 100 000-orientation reference: 48 samples keep
        // every local maximum's basin resolved on the paper's designs
        // (tests/maps.rs); Brent to 1e-10 rad leaves < 1e-9 in kappa even at
        // a kink.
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
    a < b - 1e-12 || ((a - b).abs() <= 1e-12 && cand.1 > best.1)
}

/// The three kappas at orientation `t` (unwrapped) of point (x, y).
#[inline]
fn kappas_at(design: &Design, mode: WorkingMode, x: f64, y: f64, t: f64, pin: f64) -> Option<[f64; 3]> {
    Some(
        design
            .jacobians_pinned(Pose::new(x, y, wrap_angle(t)), mode, pin)?
            .kappas(),
    )
}

/// One matrix's kappa at orientation `t` (the refinement's objective).
#[inline]
fn kappa_one(design: &Design, mode: WorkingMode, x: f64, y: f64, t: f64, pin: f64, m: Matrix) -> f64 {
    match design.jacobians_pinned(Pose::new(x, y, wrap_angle(t)), mode, pin) {
        Some(j) => match m {
            Matrix::A => j.kappa_a(),
            Matrix::B => j.kappa_b(),
            Matrix::K => j.kappa_k(),
        },
        None => f64::NAN,
    }
}

/// kappa* of all three matrices at (x, y) (m) in `mode`; None outside the
/// workspace.
pub fn kappa_star_at(design: &Design, mode: WorkingMode, x: f64, y: f64, search: &Search) -> Option<PointResult> {
    kappa_star_at_for(design, mode, x, y, search, [true; 3])
}

/// [`kappa_star_at`] refining only the matrices flagged in `which`
/// (`[Abar, B, Kbar]`); the others get NaN.
pub fn kappa_star_at_for(
    design: &Design,
    mode: WorkingMode,
    x: f64,
    y: f64,
    search: &Search,
    which: [bool; 3],
) -> Option<PointResult> {
    let o = reach_at(design, mode, x, y)?;
    // Interval ends come from acos of a bound: pin a leg that overshoots
    // |h_i| = l by a rounding error (~eps·scale) at the limit.
    let pin = 1e-12 * design.scale();
    let mut best = [(f64::NEG_INFINITY, f64::NAN); 3];
    let mut integral = [0.0; 3];
    let n = search.samples.max(2);
    let mut ts = Vec::with_capacity(n + 1);
    let mut vals: Vec<[f64; 3]> = Vec::with_capacity(n + 1);
    for iv in &o.intervals {
        scan(design, mode, x, y, iv, n, pin, &mut ts, &mut vals);
        let h = (iv.t1 - iv.t0) / n as f64;
        for s in 0..3 {
            // Trapezoid rule over the interval for the (x, y, theta) mean.
            let sum: f64 = vals.iter().map(|v| v[s]).sum::<f64>() - 0.5 * (vals[0][s] + vals[n][s]);
            integral[s] += sum * h;
            if !which[s] {
                continue;
            }
            refine(
                design,
                mode,
                x,
                y,
                pin,
                search,
                Matrix::ALL[s],
                &ts,
                &vals,
                &mut best[s],
            );
        }
    }
    let best = std::array::from_fn(|s| {
        if which[s] {
            (best[s].0, wrap_angle(best[s].1))
        } else {
            (f64::NAN, f64::NAN)
        }
    });
    Some(PointResult {
        best,
        integral,
        measure: o.measure,
    })
}

/// Samples the interval at n + 1 orientations (ends pinned).
#[allow(clippy::too_many_arguments)]
fn scan(
    design: &Design,
    mode: WorkingMode,
    x: f64,
    y: f64,
    iv: &Interval,
    n: usize,
    pin: f64,
    ts: &mut Vec<f64>,
    vals: &mut Vec<[f64; 3]>,
) {
    ts.clear();
    vals.clear();
    let h = (iv.t1 - iv.t0) / n as f64;
    ts.extend((0..=n).map(|k| if k == n { iv.t1 } else { iv.t0 + k as f64 * h }));
    let mut k = 0;
    while k + 1 < ts.len() {
        let p = [
            Pose::new(x, y, wrap_angle(ts[k])),
            Pose::new(x, y, wrap_angle(ts[k + 1])),
        ];
        match (
            design.jacobians_pinned(p[0], mode, pin),
            design.jacobians_pinned(p[1], mode, pin),
        ) {
            (Some(a), Some(b)) => {
                let [ka, kb] = Jacobians::kappas_pair(&a, &b);
                vals.push(ka);
                vals.push(kb);
            }
            (a, b) => {
                vals.push(a.map_or([0.0; 3], |j| j.kappas()));
                vals.push(b.map_or([0.0; 3], |j| j.kappas()));
            }
        }
        k += 2;
    }
    if k < ts.len() {
        vals.push(kappas_at(design, mode, x, y, ts[k], pin).unwrap_or([0.0; 3]));
    }
}

/// Refines the sampled local maxima of matrix `m` that could beat the best
/// sample, updating `best`.
#[allow(clippy::too_many_arguments)]
fn refine(
    design: &Design,
    mode: WorkingMode,
    x: f64,
    y: f64,
    pin: f64,
    search: &Search,
    m: Matrix,
    ts: &[f64],
    vals: &[[f64; 3]],
    best: &mut (f64, f64),
) {
    let s = m.slot();
    let n = ts.len() - 1;
    let v = |k: usize| vals[k][s];
    let top = (0..=n).map(v).fold(f64::NEG_INFINITY, f64::max);
    let step = (0..n).map(|k| (v(k + 1) - v(k)).abs()).fold(0.0, f64::max);
    let margin = 2.0 * step + 1e-9;
    for k in 0..=n {
        let vk = v(k);
        if vk < top - margin {
            continue;
        }
        let left_ok = k == 0 || vk >= v(k - 1);
        let right_ok = k == n || vk >= v(k + 1);
        if !(left_ok && right_ok) {
            continue;
        }
        // The sample itself (exact at the pinned ends) is a candidate.
        let cand = (vk, ts[k]);
        if better(cand, *best) {
            *best = cand;
        }
        let lo = ts[k.saturating_sub(1)];
        let hi = ts[(k + 1).min(n)];
        if hi > lo {
            let (t, k) = brent_max(
                |t| kappa_one(design, mode, x, y, t, pin, m),
                lo,
                hi,
                ts[k],
                vk,
                search.xtol,
            );
            if better((k, t), *best) {
                *best = (k, t);
            }
        }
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

/// [`kappa_star_maps`] for the matrices flagged in `which` only (the others'
/// maps are NaN; the (x, y, theta) integrals are computed for all three).
pub fn kappa_star_maps_for(
    design: &Design,
    mode: WorkingMode,
    grid: Grid,
    search: &Search,
    par: &Parallelism,
    progress: &(dyn Fn(usize) + Sync),
    which: [bool; 3],
) -> Result<MapSet, DesignError> {
    let rows = |j: usize| -> Vec<Option<PointResult>> {
        let out = (0..grid.nx)
            .map(|i| {
                let (x, y) = grid.centre(i, j);
                kappa_star_at_for(design, mode, x, y, search, which)
            })
            .collect();
        progress(grid.nx);
        out
    };
    let cells: Vec<Vec<Option<PointResult>>> = par.map(grid.ny, rows);
    Ok(MapSet::assemble(
        design,
        mode,
        grid,
        cells.into_iter().flatten().collect(),
    ))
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
}

impl MapSet {
    fn assemble(design: &Design, mode: WorkingMode, grid: Grid, cells: Vec<Option<PointResult>>) -> MapSet {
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
        }
    }

    /// Mean of kappa* over the reachable cells (the paper's kappa-bar), per
    /// matrix.
    pub fn mean_kappa_star(&self) -> [f64; 3] {
        self.maps.clone().map(|m| {
            let v: Vec<f64> = m.kappa.iter().copied().filter(|k| k.is_finite()).collect();
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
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
        let reachable = (0..self.maps[0].kappa.len())
            .filter(|&c| self.maps.iter().any(|m| m.kappa[c].is_finite()))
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
    Ok(Indices {
        resolution: n,
        s_grid: set.grid_area(),
        kappa_mean: set.mean_kappa_star()[matrix.slot()],
        kappa_mean_xyt: set.mean_kappa_xyt()[matrix.slot()],
    })
}

/// kappa of each matrix at a fixed orientation `theta` (rad) over the grid.
pub fn fixed_orientation_maps(
    design: &Design,
    mode: WorkingMode,
    grid: Grid,
    theta: f64,
    par: &Parallelism,
) -> [KappaMap; 3] {
    let cells: Vec<Option<[f64; 3]>> = par.map(grid.len(), |c| {
        let (x, y) = grid.centre(c % grid.nx, c / grid.nx);
        design.kappas(Pose::new(x, y, theta), mode)
    });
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
