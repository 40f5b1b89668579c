//! Singularity loci at a fixed orientation: the parallel singularities
//! (det A = 0) and, per leg, the serial ones (m_i = 0), traced as zero
//! contours over a grid (the paper's Figs 2-3).

use crate::analysis::contour::{Polylines, contour_lines};
use crate::analysis::grid::Grid;
use crate::kinematics::design::{Design, Family, Legs};
use crate::kinematics::geometry::{Pose, V2};
use crate::kinematics::mode::WorkingMode;

/// The singularity loci at orientation `theta` in `mode`: the det A = 0
/// curves (traced as the zero contour of det A over the reachable cells)
/// and, per leg of a 3-PRR or 3-RRR, the b_i = 0 curves (the zero contour
/// of the leg's reach slack where the other two legs reach).
pub fn loci_curves(design: &Design, mode: WorkingMode, grid: Grid, theta: f64) -> Loci {
    let mut det = vec![f64::NAN; grid.len()];
    let mut slack = [
        vec![f64::NAN; grid.len()],
        vec![f64::NAN; grid.len()],
        vec![f64::NAN; grid.len()],
    ];
    let ct = theta.cos();
    let (mut reached, mut singular) = (0usize, 0usize);
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let (x, y) = grid.centre(i, j);
            let c = grid.index(i, j);
            if let Some(jac) = design.jacobians_at(Pose::new(x, y, theta), mode) {
                det[c] = jac.det_a();
                reached += 1;
                singular += usize::from(jac.parallel_singular());
            }
            let s = slack_at(design, x, y, theta, ct);
            for k in 0..3 {
                if s[(k + 1) % 3] >= 0.0 && s[(k + 2) % 3] >= 0.0 {
                    slack[k][c] = s[k];
                }
            }
        }
    }
    let mut out = vec![Polylines {
        name: "det A = 0 (parallel)".into(),
        lines: contour_lines(&grid, &det, 0.0),
    }];
    // The reach limits of a 3-RPR are its strokes, not singularities.
    if design.family() != Family::Rpr {
        for (k, field) in slack.iter().enumerate() {
            out.push(Polylines {
                name: format!(
                    "{}{} = 0 (serial, leg {})",
                    if design.family() == Family::Prr { "m" } else { "b" },
                    k + 1,
                    k + 1
                ),
                lines: contour_lines(&grid, field, 0.0),
            });
        }
    }
    Loci {
        curves: out,
        singular_everywhere: reached > 0 && singular == reached,
    }
}

/// The loci of one slice.
pub struct Loci {
    /// The det A = 0 curves first, then the serial curves per leg.
    pub curves: Vec<Polylines>,
    /// Every reachable cell is parallel-singular (kappa(Abar) at or below
    /// `SINGULAR_KAPPA`): det A vanishes on the whole slice, so its zero
    /// contour is rounding noise. This happens when the base and platform
    /// triangles are homothetic at this orientation: the three leg lines
    /// then all pass through the centre of the homothety.
    pub singular_everywhere: bool,
}

/// How far each leg is inside its reach at (x, y, theta) (m, >= 0 iff it
/// reaches): `l - |h_i|` for a 3-PRR (0 at its serial singularity),
/// the distance of |B_i - A_i| to the nearer of `|l1 - l2|`, `l1 + l2` for
/// a 3-RRR (also 0 at its serial singularities), to the nearer stroke end
/// for a 3-RPR.
fn slack_at(design: &Design, x: f64, y: f64, theta: f64, ct: f64) -> [f64; 3] {
    if let Some(p) = design.paper() {
        // h_i = g_i + r cos(theta).
        return std::array::from_fn(|k| p.l - design.h_at(p, k, x, y, ct).abs());
    }
    let (s, c) = theta.sin_cos();
    let u = crate::kinematics::ik::platform_dirs(design, c, s);
    let pl = design.platform();
    let b: [V2; 3] = std::array::from_fn(|i| V2::new(x, y) + u[i] * pl.radius[i]);
    match design.legs() {
        Legs::Prr(l) => std::array::from_fn(|i| l[i].l - l[i].rail.n.dot(&(b[i] - l[i].rail.c)).abs()),
        Legs::Rrr(l) => std::array::from_fn(|i| {
            let d = (b[i] - l[i].a).norm();
            (l[i].l1 + l[i].l2 - d).min(d - (l[i].l1 - l[i].l2).abs())
        }),
        Legs::Rpr(l) => std::array::from_fn(|i| {
            let d = (b[i] - l[i].a).norm();
            (l[i].stroke[1] - d).min(d - l[i].stroke[0])
        }),
    }
}
