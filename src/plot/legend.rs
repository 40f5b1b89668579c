//! Legends for the curve and loci figures, placed where they hide the least.

use super::*;

/// One legend entry: a line sample in `color` (none when `width` is 0), an
/// optional point marker.
pub(super) struct Entry {
    pub(super) name: String,
    pub(super) color: RGBColor,
    pub(super) width: u32,
    pub(super) marker: Option<usize>,
}

pub(super) const LEGEND_SIZE: f64 = 19.0;

/// Size in pixels of the legend box for `entries`.
pub(super) fn legend_size<DB: DrawingBackend>(pen: &Pen<DB>, entries: &[Entry]) -> Result<(f64, f64), PlotError> {
    let mut w: f64 = 0.0;
    for e in entries {
        w = w.max(pen.text_size(&e.name, LEGEND_SIZE)?.0);
    }
    Ok((w + 14.0 + 44.0 + 10.0 + 14.0, entries.len() as f64 * 28.0 + 16.0))
}

/// The corner of `plot` (pixels) whose legend box covers the fewest of
/// `points`, preferring the upper right.
pub(super) fn legend_corner(plot: &Bbox, size: (f64, f64), points: &[Pt], avoid: &[Bbox]) -> Bbox {
    let m = 12.0;
    let (w, h) = size;
    let corners = [
        (plot.x1 - m - w, plot.y0 + m),
        (plot.x0 + m, plot.y0 + m),
        (plot.x1 - m - w, plot.y1 - m - h),
        (plot.x0 + m, plot.y1 - m - h),
    ];
    let mut best = (usize::MAX, corners[0]);
    for c in corners {
        let b = Bbox {
            x0: c.0,
            x1: c.0 + w,
            y0: c.1,
            y1: c.1 + h,
        };
        let g = b.grown(6.0);
        let n =
            points.iter().filter(|&&p| g.contains(p)).count() + 1000 * avoid.iter().filter(|a| a.overlaps(&g)).count();
        if n < best.0 {
            best = (n, c);
        }
    }
    Bbox {
        x0: best.1.0,
        x1: best.1.0 + w,
        y0: best.1.1,
        y1: best.1.1 + h,
    }
}

pub(super) fn draw_legend<DB: DrawingBackend>(pen: &Pen<DB>, at: &Bbox, entries: &[Entry]) -> Result<(), PlotError> {
    pen.rect(at, rgba(WHITE, 0.9), true, 0)?;
    pen.rect(at, rgba(RGBColor(160, 160, 160), 1.0), false, 1)?;
    for (k, e) in entries.iter().enumerate() {
        let y = at.y0 + 8.0 + 14.0 + k as f64 * 28.0;
        let (x0, x1) = (at.x0 + 14.0, at.x0 + 14.0 + 44.0);
        if e.width > 0 {
            pen.path(&[(x0, y), (x1, y)], rgba(e.color, 1.0), e.width)?;
        }
        if let Some(shape) = e.marker {
            marker(pen, ((x0 + x1) / 2.0, y), shape, e.color)?;
        }
        pen.text(&e.name, (x1 + 10.0, y), LEGEND_SIZE, INK, HPos::Left, VPos::Center)?;
    }
    Ok(())
}

/// Point marker number `shape` (cycled): disc, square, triangle, diamond,
/// down triangle; white-edged so overlapping curves stay legible.
pub(super) fn marker<DB: DrawingBackend>(pen: &Pen<DB>, c: Pt, shape: usize, color: RGBColor) -> Result<(), PlotError> {
    let r = 6.0;
    let poly: Vec<Pt> = match shape % 5 {
        0 => return pen.circle(c, 5, color, WHITE),
        1 => vec![(-0.85, -0.85), (0.85, -0.85), (0.85, 0.85), (-0.85, 0.85)],
        2 => vec![(0.0, -1.15), (1.0, 0.65), (-1.0, 0.65)],
        3 => vec![(0.0, -1.2), (1.0, 0.0), (0.0, 1.2), (-1.0, 0.0)],
        _ => vec![(0.0, 1.15), (1.0, -0.65), (-1.0, -0.65)],
    }
    .into_iter()
    .map(|(u, v)| (c.0 + u * r, c.1 + v * r))
    .collect();
    pen.polygon(&poly, rgba(color, 1.0))?;
    let mut ring = poly.clone();
    ring.push(poly[0]);
    pen.path(&ring, rgba(WHITE, 1.0), 1)
}
