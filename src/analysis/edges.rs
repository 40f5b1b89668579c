//! The cells of a map that the workspace's boundary crosses, with the area
//! of their part inside and the point at which that part is evaluated: the
//! boundary terms of the means' quadrature (`MapSet::mean_kappa_star`,
//! `docs/model.md`, "Isoconditioning loci and global indices").
//!
//! Where the workspace is the paper's polygon, each cut cell is clipped
//! against it exactly ([`polygon_cells`]). For a 3-RPR the boundary has
//! curved arcs, and each cell whose four corners and centre do not all
//! agree on reachability is sub-sampled on a [`SUB`]×[`SUB`] grid of points
//! ([`sampled_cells`]): the area is the reachable fraction of the cell, the
//! point the centroid of the reachable samples. There kappa* does not fall
//! to 0 at the boundary, and at coarse grids (51², 101²) the plain mean's
//! error is mostly the boundary cells' area. The other designs
//! (3-PRR but the paper's, 3-RRR) keep the plain mean, which was measured
//! closer there (`docs/model.md`, "Isoconditioning loci and global
//! indices": their boundary is a serial singularity, where kappa*(B) and
//! kappa*(Kbar) fall to 0 like a square root).

use crate::analysis::grid::Grid;
use crate::kinematics::design::{Design, Family};
use crate::kinematics::geometry::V2;
use crate::kinematics::mode::WorkingMode;
use crate::kinematics::workspace::{clip, polygon, reach_at};
use crate::parallel::Parallelism;

/// The boundary cells of the means' quadrature for `design` in `mode`:
/// clipped against the paper's polygon, sub-sampled for a 3-RPR, None
/// (the plain mean) otherwise.
pub(crate) fn boundary_cells(
    design: &Design,
    mode: WorkingMode,
    grid: &Grid,
    par: &Parallelism,
) -> Option<Vec<BoundaryCell>> {
    polygon_cells(design, grid)
        .or_else(|| (design.family() == Family::Rpr).then(|| sampled_cells(design, mode, grid, par)))
}

/// A cell the workspace's boundary crosses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BoundaryCell {
    /// Cell index in the grid.
    pub cell: usize,
    /// Area of its part inside the workspace (m²).
    pub area: f64,
    /// The point of that part at which kappa* is evaluated.
    pub at: V2,
}

/// Sub-samples per side of a cell in [`sampled_cells`]. For a straight
/// boundary the count misses a cell's area by at most one column of
/// samples, 1/SUB of the cell, and the misses of neighbouring cells differ
/// in sign: on the paper's design at 101² the workspace's area comes out
/// within 9e-5 of the exact one, relative (tested below), for 64
/// reachability tests per cut cell.
pub(crate) const SUB: usize = 8;

/// The cells of `grid` that the workspace's boundary crosses, with the
/// area and the centroid of their part inside it, clipped exactly, when the
/// workspace is a polygon (the paper's 3-PRR without a stroke); None
/// otherwise.
pub(crate) fn polygon_cells(design: &Design, grid: &Grid) -> Option<Vec<BoundaryCell>> {
    let paper = design.paper().filter(|p| p.stroke.is_none())?;
    let poly = polygon(design, paper);
    let n = poly.len();
    // Counter-clockwise polygon: inside is left of each edge, a·p <= b.
    let edges: Vec<(V2, f64)> = (0..n)
        .map(|k| {
            let (p, q) = (poly[k], poly[(k + 1) % n]);
            let a = V2::new(q.y - p.y, p.x - q.x);
            (a, a.dot(&p))
        })
        .collect();
    let full = grid.cell_area();
    let mut out = Vec::new();
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let (x0, y0) = (grid.x0 + i as f64 * grid.dx(), grid.y0 + j as f64 * grid.dy());
            let (x1, y1) = (x0 + grid.dx(), y0 + grid.dy());
            let corners = [V2::new(x0, y0), V2::new(x1, y0), V2::new(x1, y1), V2::new(x0, y1)];
            // Most cells are wholly inside (every corner within every edge)
            // or wholly outside one edge: no clipping for those.
            let side = |&(a, b): &(V2, f64)| corners.map(|c| a.dot(&c) - b);
            if edges.iter().all(|e| side(e).iter().all(|&f| f <= 0.0))
                || edges.iter().any(|e| side(e).iter().all(|&f| f > 0.0))
            {
                continue;
            }
            let mut part = corners.to_vec();
            for &(a, b) in &edges {
                part = clip(&part, a, b);
                if part.len() < 3 {
                    break;
                }
            }
            if part.len() < 3 {
                continue;
            }
            // Shoelace area and centroid.
            let (mut a2, mut cx, mut cy) = (0.0, 0.0, 0.0);
            for k in 0..part.len() {
                let (p, q) = (part[k], part[(k + 1) % part.len()]);
                let w = p.x * q.y - q.x * p.y;
                a2 += w;
                cx += (p.x + q.x) * w;
                cy += (p.y + q.y) * w;
            }
            let area = 0.5 * a2;
            if area > 0.0 && area < full * (1.0 - 1e-9) {
                out.push(BoundaryCell {
                    cell: grid.index(i, j),
                    area,
                    at: V2::new(cx / (3.0 * a2), cy / (3.0 * a2)),
                });
            }
        }
    }
    Some(out)
}

/// The cells of `grid` the boundary of the workspace of `design` in `mode`
/// crosses, by sub-sampling: every cell whose four corners and centre are
/// not all reachable or all unreachable is sampled at the centres of a
/// [`SUB`]×[`SUB`] grid of sub-cells. Its area is the reachable fraction
/// times the cell's area, its point the centroid of the reachable samples,
/// or, if that centroid is unreachable (a part that is not convex), the
/// reachable sample nearest it (the first in row order on a tie). A cell
/// no sample of which is reachable has area 0. Rows of corners and cells
/// are independent units of work on `par`: the same cells whatever the
/// threads. A part of the workspace thinner than a cell that passes
/// between the five points of a cell is missed, as by the map itself.
pub(crate) fn sampled_cells(design: &Design, mode: WorkingMode, grid: &Grid, par: &Parallelism) -> Vec<BoundaryCell> {
    let reachable = |x: f64, y: f64| reach_at(design, mode, x, y).is_some();
    let (dx, dy) = (grid.dx(), grid.dy());
    // Corner (i, j) is (x0 + i·dx, y0 + j·dy), i in 0..=nx, j in 0..=ny.
    let corners: Vec<Vec<bool>> = par.map(grid.ny + 1, |j| {
        (0..=grid.nx)
            .map(|i| reachable(grid.x0 + i as f64 * dx, grid.y0 + j as f64 * dy))
            .collect()
    });
    let rows: Vec<Vec<BoundaryCell>> = par.map(grid.ny, |j| {
        let mut out = Vec::new();
        for i in 0..grid.nx {
            let (cx, cy) = grid.centre(i, j);
            let five = [
                corners[j][i],
                corners[j][i + 1],
                corners[j + 1][i],
                corners[j + 1][i + 1],
                reachable(cx, cy),
            ];
            if five.iter().all(|&r| r == five[0]) {
                continue;
            }
            let (x0, y0) = (grid.x0 + i as f64 * dx, grid.y0 + j as f64 * dy);
            let mut inside = Vec::with_capacity(SUB * SUB);
            for b in 0..SUB {
                for a in 0..SUB {
                    let p = V2::new(
                        x0 + (a as f64 + 0.5) * dx / SUB as f64,
                        y0 + (b as f64 + 0.5) * dy / SUB as f64,
                    );
                    if reachable(p.x, p.y) {
                        inside.push(p);
                    }
                }
            }
            let area = grid.cell_area() * inside.len() as f64 / (SUB * SUB) as f64;
            let at = if inside.is_empty() {
                V2::new(cx, cy)
            } else {
                let c = inside.iter().fold(V2::zeros(), |s, p| s + p) / inside.len() as f64;
                if reachable(c.x, c.y) {
                    c
                } else {
                    let mut best = inside[0];
                    for p in &inside[1..] {
                        if (p - c).norm_squared() < (best - c).norm_squared() {
                            best = *p;
                        }
                    }
                    best
                }
            };
            out.push(BoundaryCell {
                cell: grid.index(i, j),
                area,
                at,
            });
        }
        out
    });
    rows.into_iter().flatten().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::design::RReading;
    use crate::kinematics::workspace::{default_box, exact_area};

    /// On the paper's design, whose cut cells can also be clipped exactly,
    /// each sub-sampled cell's area is within 1/SUB of a cell of its
    /// clipped area (a column of samples, for a straight edge), and the
    /// workspace's area within three standard deviations of the sum of N
    /// such errors, were they independent and uniform:
    /// 3·sqrt(N)·cell/(SUB·sqrt(12)) (measured at 101²: 1.4e-3 m² of 16.17,
    /// about one standard deviation). The same cells are found, but for
    /// those the polygon cuts by less than a sample's share.
    #[test]
    fn sampled_cells_reproduce_the_clipped_areas_of_the_paper_design() {
        let d = Design::with_big_r(1.0, 2.0, 2.0, RReading::Circumradius).unwrap();
        let [x0, x1, y0, y1] = default_box(&d);
        let grid = Grid::new(x0, x1, y0, y1, 101, 101);
        let par = Parallelism::threads(2).unwrap();
        let mode = WorkingMode::ALL[0];
        let exact = polygon_cells(&d, &grid).unwrap();
        let sampled = sampled_cells(&d, mode, &grid, &par);
        let full = grid.cell_area();
        let mut mixed = vec![false; grid.len()];
        for c in &sampled {
            mixed[c.cell] = true;
        }
        let mut area = sampled.iter().map(|c| c.area).sum::<f64>();
        for j in 0..grid.ny {
            for i in 0..grid.nx {
                let (x, y) = grid.centre(i, j);
                if !mixed[grid.index(i, j)] && reach_at(&d, mode, x, y).is_some() {
                    area += full;
                }
            }
        }
        let boundary: f64 = exact.iter().map(|c| c.area).sum();
        let s = exact_area(&d).unwrap();
        println!(
            "area {area} against {s}: {:.2e} of the boundary cells' area; {} sampled cells, {} clipped",
            (area - s).abs() / boundary,
            sampled.len(),
            exact.len()
        );
        let sd = (sampled.len() as f64).sqrt() * full / (SUB as f64 * 12f64.sqrt());
        assert!(
            (area - s).abs() <= 3.0 * sd,
            "area {area} against the exact {s} (sd {sd})"
        );
        let mut missed = 0;
        for e in &exact {
            match sampled.iter().find(|c| c.cell == e.cell) {
                Some(c) => assert!(
                    (c.area - e.area).abs() <= full / SUB as f64 + 1e-12 * full,
                    "cell {}: sampled {} against clipped {}",
                    e.cell,
                    c.area,
                    e.area
                ),
                None => {
                    missed += 1;
                    let part = e.area.min(full - e.area);
                    assert!(
                        part <= full / (SUB * SUB) as f64,
                        "cell {} missed, cut by {part}",
                        e.cell
                    );
                }
            }
        }
        println!("{missed} clipped cells not sampled");
    }
}
