//! The workspace: the reachable orientations at a point, in closed form, for
//! every family; the workspace area and the default map box.
//!
//! **The paper's 3-PRR.** For P = (x, y) and orientation theta,
//! `h_i = n_i·(b_i - c_i) = g_i + r·cos(theta)` with `g_i = n_i·p - d`:
//! every `h_i` depends on theta only through cos(theta), and leg i reaches
//! iff `|g_i + r·cos(theta)| <= l`. The reachable orientations at P are
//! therefore the theta with `cos(theta)` in `[c_lo, c_hi]`,
//!
//! ```text
//! c_lo = max(-1, max_i (-l - g_i)/r),   c_hi = min(1, min_i (l - g_i)/r),
//! ```
//!
//! at most two intervals, symmetric about theta = 0, whose ends are exactly
//! where a leg reaches `|h_i| = l` (m_i = 0, a serial singularity). P is in
//! the workspace iff `c_lo <= c_hi`, i.e. iff the twelve linear inequalities
//! `(n_j - n_i)·p <= 2l`, `d - l - r <= n_i·p <= d + l + r` hold: the
//! workspace is a convex polygon, identical for every working mode, whose
//! area is computed exactly (`docs/model.md`, "Isoconditioning loci and
//! global indices").
//!
//! **Any design.** Each leg's reach at P is a band of a sinusoid in theta
//! ([`Band`]), `lo <= g + amp·cos(theta - phase) <= hi`: at most two arcs
//! with exact ends. The reachable orientations are the intersection of the
//! three legs' arcs. A 3-PRR stroke adds, per rail end rho_lim, the
//! orientations where the leg meets it, `|B_i - (c_i + rho_lim·e_i)| = l_i`
//! (again a sinusoid); between those, whether the stroke holds is constant,
//! and is decided by the inverse kinematics in the working mode at a point
//! in between: the reachable set then depends on the mode. The workspace is
//! then no polygon; its area is estimated on an adaptively refined grid,
//! with the error stated ([`area_estimate`]).

use crate::kinematics::design::{Design, Legs, Paper};
use crate::kinematics::geometry::{Pose, V2};
use crate::kinematics::legs::{Band, Leg};
use crate::kinematics::mode::WorkingMode;
use std::f64::consts::PI;

/// The reachable orientations at one point of the paper's 3-PRR: theta with
/// `cos theta` in `[c_lo, c_hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orientations {
    /// Lower bound on cos(theta).
    pub c_lo: f64,
    /// Upper bound on cos(theta).
    pub c_hi: f64,
}

/// A closed interval of orientations `[t0, t1]` (rad) in an unwrapped
/// coordinate (`t1` may exceed pi: the interval around theta = pi is
/// `[a, 2pi - a]`); `pinned` says whether each end is a leg limit (a
/// serial singularity or a stroke end) rather than a wrap-around.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Start (rad).
    pub t0: f64,
    /// End (rad), `t1 >= t0`.
    pub t1: f64,
    /// Whether t0 and t1 are leg limits.
    pub pinned: [bool; 2],
}

impl Orientations {
    /// The orientations reachable at (x, y) (m) of the paper's 3-PRR with
    /// infinite rails; None outside the workspace.
    #[inline]
    pub fn at(design: &Design, paper: &Paper, x: f64, y: f64) -> Option<Orientations> {
        let (l, r) = (paper.l, paper.r);
        let mut c_lo = -1.0f64;
        let mut c_hi = 1.0f64;
        for i in 0..3 {
            let g = design.rail_gap(paper, i, x, y);
            c_lo = c_lo.max((-l - g) / r);
            c_hi = c_hi.min((l - g) / r);
        }
        (c_lo <= c_hi).then_some(Orientations { c_lo, c_hi })
    }

    /// The reachable intervals: one around 0, one around pi, the whole
    /// circle, or the two symmetric ones `±[acos c_hi, acos c_lo]`.
    pub fn intervals(&self) -> Vec<Interval> {
        let a = self.c_hi.min(1.0).acos(); // smallest |theta|
        let b = self.c_lo.max(-1.0).acos(); // largest |theta|
        let pin_a = self.c_hi < 1.0;
        let pin_b = self.c_lo > -1.0;
        match (pin_a, pin_b) {
            (false, false) => vec![Interval {
                t0: -PI,
                t1: PI,
                pinned: [false, false],
            }],
            (false, true) => vec![Interval {
                t0: -b,
                t1: b,
                pinned: [true, true],
            }],
            (true, false) => vec![Interval {
                t0: a,
                t1: 2.0 * PI - a,
                pinned: [true, true],
            }],
            (true, true) => vec![
                Interval {
                    t0: -b,
                    t1: -a,
                    pinned: [true, true],
                },
                Interval {
                    t0: a,
                    t1: b,
                    pinned: [true, true],
                },
            ],
        }
    }

    /// Total measure of the reachable orientations (rad).
    pub fn measure(&self) -> f64 {
        2.0 * (self.c_lo.max(-1.0).acos() - self.c_hi.min(1.0).acos())
    }
}

/// The reachable orientations at one point, in any mode of any design:
/// closed intervals with their ends, and their total measure (rad).
#[derive(Debug, Clone, PartialEq)]
pub struct Reach {
    /// The intervals, in increasing order.
    pub intervals: Vec<Interval>,
    /// Their total length (rad).
    pub measure: f64,
}

/// The reachable orientations at (x, y) (m) in `mode`; None outside the
/// workspace. The paper's 3-PRR with infinite rails takes the closed form
/// in cos(theta) ([`Orientations`]); every other design the intersection
/// of the legs' bands (module docs).
pub fn reach_at(design: &Design, mode: WorkingMode, x: f64, y: f64) -> Option<Reach> {
    if let Some(paper) = design.paper()
        && paper.stroke.is_none()
    {
        let o = Orientations::at(design, paper, x, y)?;
        return Some(Reach {
            intervals: o.intervals(),
            measure: o.measure(),
        });
    }
    let p = V2::new(x, y);
    let pl = design.platform();
    let bands: [Band; 3] = match design.legs() {
        Legs::Prr(l) => std::array::from_fn(|i| l[i].band(p, pl.radius[i], pl.dir[i])),
        Legs::Rpr(l) => std::array::from_fn(|i| l[i].band(p, pl.radius[i], pl.dir[i])),
        Legs::Rrr(l) => std::array::from_fn(|i| l[i].band(p, pl.radius[i], pl.dir[i])),
    };
    let mut set = vec![Interval {
        t0: -PI,
        t1: PI,
        pinned: [false, false],
    }];
    for band in &bands {
        set = intersect(&set, &band_arcs(band));
        if set.is_empty() {
            return None;
        }
    }
    let mut intervals = join_wrap(set);
    if design.has_prr_stroke() {
        intervals = stroke_split(design, mode, p, &intervals);
    }
    if intervals.is_empty() {
        return None;
    }
    let measure = intervals.iter().map(|iv| iv.t1 - iv.t0).sum();
    Some(Reach { intervals, measure })
}

/// The orientations of one band, as sorted disjoint intervals within
/// [-pi, pi] (a band's arc that crosses ±pi comes in two pieces, with
/// unpinned ends at ±pi).
fn band_arcs(b: &Band) -> Vec<Interval> {
    let full = || {
        vec![Interval {
            t0: -PI,
            t1: PI,
            pinned: [false, false],
        }]
    };
    // Also a NaN amplitude: no arc can be trusted.
    if b.amp.is_nan() || b.amp <= 0.0 {
        return if b.g >= b.lo && b.g <= b.hi { full() } else { Vec::new() };
    }
    let clo = (b.lo - b.g) / b.amp;
    let chi = (b.hi - b.g) / b.amp;
    if clo > 1.0 || chi < -1.0 || clo > chi {
        return Vec::new();
    }
    let a = chi.min(1.0).acos(); // smallest |theta - phase|
    let c = clo.max(-1.0).acos(); // largest |theta - phase|
    let (pin_a, pin_c) = (chi < 1.0, clo > -1.0);
    // Arcs relative to the phase.
    let arcs: Vec<(f64, f64)> = match (pin_a, pin_c) {
        (false, false) => return full(),
        (false, true) => vec![(-c, c)],
        (true, false) => vec![(a, 2.0 * PI - a)],
        (true, true) => vec![(-c, -a), (a, c)],
    };
    let mut out = Vec::new();
    for (s, e) in arcs {
        // Shift into [-pi, pi), splitting at pi.
        let mut t0 = b.phase + s;
        t0 -= 2.0 * PI * ((t0 + PI) / (2.0 * PI)).floor();
        let t1 = t0 + (e - s);
        if t1 <= PI {
            out.push(Interval {
                t0,
                t1,
                pinned: [true, true],
            });
        } else {
            out.push(Interval {
                t0,
                t1: PI,
                pinned: [true, false],
            });
            out.push(Interval {
                t0: -PI,
                t1: t1 - 2.0 * PI,
                pinned: [false, true],
            });
        }
    }
    out.sort_by(|x, y| x.t0.total_cmp(&y.t0));
    out
}

/// The intersection of two sorted lists of disjoint intervals.
fn intersect(a: &[Interval], b: &[Interval]) -> Vec<Interval> {
    let mut out = Vec::new();
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        let (x, y) = (a[i], b[j]);
        let (t0, p0) = if x.t0 >= y.t0 {
            (x.t0, x.pinned[0])
        } else {
            (y.t0, y.pinned[0])
        };
        let (t1, p1) = if x.t1 <= y.t1 {
            (x.t1, x.pinned[1])
        } else {
            (y.t1, y.pinned[1])
        };
        if t0 <= t1 {
            out.push(Interval {
                t0,
                t1,
                pinned: [p0, p1],
            });
        }
        if x.t1 <= y.t1 {
            i += 1;
        } else {
            j += 1;
        }
    }
    out
}

/// Joins an interval that ends at pi unpinned with one that starts at -pi
/// unpinned into one unwrapped interval.
fn join_wrap(mut set: Vec<Interval>) -> Vec<Interval> {
    if set.len() >= 2 {
        let (first, last) = (set[0], set[set.len() - 1]);
        if first.t0 == -PI && !first.pinned[0] && last.t1 == PI && !last.pinned[1] {
            set.remove(0);
            let n = set.len() - 1;
            set[n] = Interval {
                t0: last.t0,
                t1: first.t1 + 2.0 * PI,
                pinned: [last.pinned[0], first.pinned[1]],
            };
        }
    }
    set
}

/// Splits the intervals where a 3-PRR leg meets a stroke end, and keeps the
/// pieces whose midpoint the inverse kinematics in `mode` accepts.
fn stroke_split(design: &Design, mode: WorkingMode, p: V2, set: &[Interval]) -> Vec<Interval> {
    let Legs::Prr(legs) = design.legs() else {
        return set.to_vec();
    };
    let pl = design.platform();
    let mut roots = Vec::new();
    for (i, g) in legs.iter().enumerate() {
        let Some(stroke) = g.stroke else { continue };
        for rho in stroke {
            // |p - A + radius·R(theta)·w|² = l² with A the rail end.
            let a = g.rail.point(rho);
            let d = p - a;
            let base = d.norm_squared() + pl.radius[i] * pl.radius[i];
            let (c, s) = (d.dot(&pl.dir[i]), crate::kinematics::geometry::cross(pl.dir[i], d));
            let amp = 2.0 * pl.radius[i] * c.hypot(s);
            if amp > 0.0 {
                let k = (g.l * g.l - base) / amp;
                if k.abs() <= 1.0 {
                    let phase = s.atan2(c);
                    let w = k.acos();
                    roots.push(phase - w);
                    roots.push(phase + w);
                }
            }
        }
    }
    let ok = |t: f64| design.legs_at(Pose::new(p.x, p.y, t), mode, 0.0).is_ok();
    let mut out: Vec<Interval> = Vec::new();
    for iv in set {
        let mut cuts: Vec<f64> = roots
            .iter()
            .map(|&r| r + 2.0 * PI * ((iv.t0 - r) / (2.0 * PI)).ceil())
            .filter(|&r| r > iv.t0 && r < iv.t1)
            .collect();
        cuts.sort_by(f64::total_cmp);
        let mut bounds = vec![(iv.t0, iv.pinned[0])];
        bounds.extend(cuts.iter().map(|&c| (c, true)));
        bounds.push((iv.t1, iv.pinned[1]));
        for w in bounds.windows(2) {
            let ((t0, p0), (t1, p1)) = (w[0], w[1]);
            if !ok(0.5 * (t0 + t1)) {
                continue;
            }
            match out.last_mut() {
                // A cut between two kept pieces is not a limit after all.
                Some(last) if last.t1 == t0 && cuts.contains(&t0) => {
                    last.t1 = t1;
                    last.pinned[1] = p1;
                }
                _ => out.push(Interval {
                    t0,
                    t1,
                    pinned: [p0, p1],
                }),
            }
        }
    }
    out
}

/// The workspace polygon of the paper's 3-PRR with infinite rails
/// (counter-clockwise vertices, m); empty if the workspace is empty.
pub fn polygon(design: &Design, paper: &Paper) -> Vec<V2> {
    let (l, r, d) = (paper.l, paper.r, paper.d);
    let n: Vec<V2> = design
        .rails()
        .map_or_else(Vec::new, |rails| rails.iter().map(|rail| rail.n).collect());
    // Half-planes a·p <= b.
    let mut planes: Vec<(V2, f64)> = Vec::with_capacity(12);
    for i in 0..3 {
        planes.push((n[i], d + l + r));
        planes.push((-n[i], -(d - l - r)));
        for j in 0..3 {
            if i != j {
                planes.push((n[j] - n[i], 2.0 * l));
            }
        }
    }
    intersect_half_planes(&planes, 4.0 * design.scale())
}

/// The polygon where every half-plane `a·p <= b` holds, clipped from the
/// square of half-side `big` about O (counter-clockwise; empty if none).
pub(crate) fn intersect_half_planes(planes: &[(V2, f64)], big: f64) -> Vec<V2> {
    let mut poly = vec![
        V2::new(-big, -big),
        V2::new(big, -big),
        V2::new(big, big),
        V2::new(-big, big),
    ];
    for &(a, b) in planes {
        poly = clip(&poly, a, b);
        if poly.is_empty() {
            break;
        }
    }
    poly
}

/// Sutherland–Hodgman: the part of the convex polygon with `a·p <= b`.
pub(crate) fn clip(poly: &[V2], a: V2, b: f64) -> Vec<V2> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for k in 0..poly.len() {
        let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
        let (fp, fq) = (a.dot(&p) - b, a.dot(&q) - b);
        if fp <= 0.0 {
            out.push(p);
        }
        if (fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0) {
            out.push(p + (q - p) * (fp / (fp - fq)));
        }
    }
    out
}

/// Area of a simple polygon (m², shoelace).
pub fn area(poly: &[V2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|k| crate::kinematics::geometry::cross(poly[k], poly[(k + 1) % n]))
        .sum::<f64>()
        .abs()
        / 2.0
}

/// The exact workspace area S (m²) of the paper's 3-PRR with infinite
/// rails; None for other designs (see [`area_estimate`]).
pub fn exact_area(design: &Design) -> Option<f64> {
    let paper = design.paper().filter(|p| p.stroke.is_none())?;
    Some(area(&polygon(design, paper)))
}

/// Whether (x, y) is reachable in some working mode of the design.
pub fn reachable(design: &Design, x: f64, y: f64) -> bool {
    if design.has_prr_stroke() {
        design.modes().iter().any(|&m| reach_at(design, m, x, y).is_some())
    } else {
        reach_at(design, design.modes()[0], x, y).is_some()
    }
}

/// Cells per side of the scan that finds the box of a general design.
const BOX_SCAN: usize = 128;

/// A square box `[x0, x1] × [y0, y1]` (m) that contains the workspace,
/// centred on it, with a margin of 2% of its size: from the polygon for the
/// paper's 3-PRR, from a scan of the disc of radius `scale` about O
/// (grown by a scan cell) for every other design.
pub fn default_box(design: &Design) -> [f64; 4] {
    let s = design.scale();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    let mut add = |p: V2, pad: f64| {
        x0 = x0.min(p.x - pad);
        x1 = x1.max(p.x + pad);
        y0 = y0.min(p.y - pad);
        y1 = y1.max(p.y + pad);
    };
    if let Some(paper) = design.paper().filter(|p| p.stroke.is_none()) {
        for p in polygon(design, paper) {
            add(p, 0.0);
        }
    } else {
        let h = 2.0 * s / BOX_SCAN as f64;
        for j in 0..BOX_SCAN {
            for i in 0..BOX_SCAN {
                let (x, y) = (-s + (i as f64 + 0.5) * h, -s + (j as f64 + 0.5) * h);
                if reachable(design, x, y) {
                    add(V2::new(x, y), h);
                }
            }
        }
    }
    if !x0.is_finite() {
        return [-s, s, -s, s];
    }
    let half = 0.5 * (x1 - x0).max(y1 - y0) * 1.02;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    [cx - half, cx + half, cy - half, cy + half]
}

/// Whether the scan of [`default_box`] finds a reachable point of a design
/// other than the paper's with unlimited rails (always true for that one,
/// whose emptiness is decided by its polygon). When it does not, the
/// workspace is empty or thinner than a scan cell (2·scale/128): maps,
/// areas and indices then see nothing, and the run says so.
pub fn scan_finds_workspace(design: &Design) -> bool {
    if design.paper().is_some_and(|p| p.stroke.is_none()) {
        return true;
    }
    let s = design.scale();
    let h = 2.0 * s / BOX_SCAN as f64;
    (0..BOX_SCAN * BOX_SCAN).any(|k| {
        let (i, j) = (k % BOX_SCAN, k / BOX_SCAN);
        reachable(design, -s + (i as f64 + 0.5) * h, -s + (j as f64 + 0.5) * h)
    })
}

/// An estimated area and its estimated error (m²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AreaEstimate {
    /// The area.
    pub area: f64,
    /// Half the area of the cells the boundary still crosses at the finest
    /// level: the area is within this of the true one, unless a part of
    /// the workspace thinner than a cell of the first level hides between
    /// its sample points.
    pub error: f64,
    /// Cells per side of the first level.
    pub cells: usize,
    /// Refinement levels below it.
    pub levels: usize,
}

/// The relative accuracy the analyses ask of [`area_estimate`].
pub const AREA_TOLERANCE: f64 = 1e-3;

/// Refinement levels [`area_estimate`] may add below its first grid.
const MAX_LEVELS: u32 = 12;

/// The workspace area of `mode` to `rel` relative error (estimated):
/// quadtree refinement of the cells of a `cells`² grid over the default
/// box whose corners and centre disagree about reachability, until half
/// the area of the cells left undecided is below `rel·area` (at most
/// [`MAX_LEVELS`] levels). Each lattice point is evaluated once (corners are
/// shared between neighbouring cells and levels).
pub fn area_estimate(design: &Design, mode: WorkingMode, rel: f64) -> AreaEstimate {
    let [bx0, bx1, by0, by1] = default_box(design);
    let cells: u64 = 64;
    // Lattice coordinates at the finest level: a cell of level k spans
    // 2^(MAX_LEVELS - k) lattice steps; the centre of the finest cells
    // sits on the lattice of the next level, hence the extra factor 2.
    let unit = 1u64 << (MAX_LEVELS + 1);
    let n = cells * unit;
    let (hx, hy) = ((bx1 - bx0) / n as f64, (by1 - by0) / n as f64);
    let mut memo: std::collections::HashMap<(u64, u64), bool> = std::collections::HashMap::new();
    let mut inside = |i: u64, j: u64| -> bool {
        *memo
            .entry((i, j))
            .or_insert_with(|| reach_at(design, mode, bx0 + i as f64 * hx, by0 + j as f64 * hy).is_some())
    };
    // A cell (i0, j0, size) in lattice units: Some(inside) when its four
    // corners and centre agree.
    let mut classify = |i0: u64, j0: u64, size: u64| -> Option<bool> {
        let h = size / 2;
        let first = inside(i0, j0);
        let rest = [
            (i0 + size, j0),
            (i0, j0 + size),
            (i0 + size, j0 + size),
            (i0 + h, j0 + h),
        ];
        rest.iter().all(|&(i, j)| inside(i, j) == first).then_some(first)
    };
    let cell_area = |size: u64| (size as f64 * hx) * (size as f64 * hy);
    let mut size = unit;
    let mut mixed: Vec<(u64, u64)> = Vec::new();
    let mut sure = 0.0;
    for j in 0..cells {
        for i in 0..cells {
            match classify(i * unit, j * unit, size) {
                Some(true) => sure += cell_area(size),
                Some(false) => {}
                None => mixed.push((i * unit, j * unit)),
            }
        }
    }
    let mut levels = 0;
    loop {
        let undecided = mixed.len() as f64 * cell_area(size);
        let area = sure + 0.5 * undecided;
        if 0.5 * undecided <= rel * area || levels >= MAX_LEVELS as usize || mixed.is_empty() {
            return AreaEstimate {
                area,
                error: 0.5 * undecided,
                cells: cells as usize,
                levels,
            };
        }
        levels += 1;
        size /= 2;
        let mut next = Vec::with_capacity(mixed.len() * 2);
        for (i0, j0) in mixed {
            for (di, dj) in [(0, 0), (size, 0), (0, size), (size, size)] {
                match classify(i0 + di, j0 + dj, size) {
                    Some(true) => sure += cell_area(size),
                    Some(false) => {}
                    None => next.push((i0 + di, j0 + dj)),
                }
            }
        }
        mixed = next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::geometry::Pose;
    use crate::kinematics::mode::WorkingMode;

    #[test]
    fn interval_ends_are_leg_limits_and_inside_is_reachable() {
        let d = Design::new(1.0, 2.0, 1.0).unwrap();
        for (x, y) in [(0.3, 0.2), (1.5, -0.4), (-2.0, 1.0), (0.0, 0.0), (2.5, 0.1)] {
            let Some(o) = Orientations::at(&d, d.paper().unwrap(), x, y) else {
                continue;
            };
            for iv in o.intervals() {
                let mid = 0.5 * (iv.t0 + iv.t1);
                assert!(d.inverse(Pose::new(x, y, mid), WorkingMode::ALL[0]).is_ok());
                for (t, pinned) in [(iv.t0, iv.pinned[0]), (iv.t1, iv.pinned[1])] {
                    if pinned {
                        // Just outside the end one leg no longer reaches.
                        let out = if t == iv.t0 { t - 1e-7 } else { t + 1e-7 };
                        assert!(
                            d.inverse(Pose::new(x, y, out), WorkingMode::ALL[0]).is_err(),
                            "({x},{y}) t={t}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn polygon_matches_point_membership() {
        let d = Design::new(1.0, 2.0, 1.3).unwrap();
        let paper = d.paper().unwrap();
        let poly = polygon(&d, paper);
        assert!(poly.len() >= 3);
        // Points strictly inside every half-plane are reachable, and a grid
        // count converges to the polygon area.
        let n = 400;
        let [x0, x1, y0, y1] = default_box(&d);
        let (dx, dy) = ((x1 - x0) / n as f64, (y1 - y0) / n as f64);
        let mut count = 0;
        for j in 0..n {
            for i in 0..n {
                let (x, y) = (x0 + (i as f64 + 0.5) * dx, y0 + (j as f64 + 0.5) * dy);
                if Orientations::at(&d, paper, x, y).is_some() {
                    count += 1;
                }
            }
        }
        let grid_area = count as f64 * dx * dy;
        let exact = area(&poly);
        assert!((grid_area - exact).abs() < 0.01 * exact, "{grid_area} vs {exact}");
    }

    #[test]
    fn area_estimate_brackets_the_exact_area() {
        // The paper's design, whose area is exact: the estimate is within
        // its stated error of it, and the error is within the tolerance.
        for d in [Design::new(1.0, 2.0, 1.0).unwrap(), Design::new(1.0, 1.5, 1.6).unwrap()] {
            let exact = exact_area(&d).unwrap();
            for rel in [1e-2, 1e-3] {
                let e = area_estimate(&d, WorkingMode::ALL[0], rel);
                assert!((e.area - exact).abs() <= e.error, "{e:?} vs {exact}");
                assert!(e.error <= rel * e.area, "{e:?}");
            }
        }
    }

    #[test]
    fn area_estimates_of_a_stroked_design_depend_on_the_mode_and_converge() {
        let d = Design::new(1.0, 2.0, 1.0)
            .unwrap()
            .with_stroke(Some([-1.5, 2.5]))
            .unwrap();
        let coarse = area_estimate(&d, WorkingMode::ALL[0], 1e-2);
        let fine = area_estimate(&d, WorkingMode::ALL[0], 1e-4);
        assert!(
            (coarse.area - fine.area).abs() <= coarse.error + fine.error,
            "{coarse:?} {fine:?}"
        );
        // With a stroke the modes' workspaces differ (WM1 has every slider
        // beyond its foot, rho = s + |m|).
        let other = area_estimate(&d, WorkingMode::ALL[4], 1e-4);
        assert!(
            (other.area - fine.area).abs() > other.error + fine.error,
            "{other:?} {fine:?}"
        );
        // And a stroke only removes reach: below the unlimited area.
        let unlimited = exact_area(&Design::new(1.0, 2.0, 1.0).unwrap()).unwrap();
        assert!(fine.area < unlimited);
    }
}
