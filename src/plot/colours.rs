//! Colour maps (viridis for kappa, inferno for errors), the line palette
//! and the ink colour that reads on a given background.

use super::*;

/// viridis (matplotlib's default map, by van der Walt, Smith and Firing,
/// CC0): every 16th entry of its 256-entry table, plus the last.
pub(super) const VIRIDIS: [(f64, [f64; 3]); 17] = [
    (0.0, [0.267004, 0.004874, 0.329415]),
    (16.0, [0.282327, 0.094955, 0.417331]),
    (32.0, [0.278826, 0.175490, 0.483397]),
    (48.0, [0.258965, 0.251537, 0.524736]),
    (64.0, [0.229739, 0.322361, 0.545706]),
    (80.0, [0.199430, 0.387607, 0.554642]),
    (96.0, [0.172719, 0.448791, 0.557885]),
    (112.0, [0.149039, 0.508051, 0.557250]),
    (128.0, [0.127568, 0.566949, 0.550556]),
    (144.0, [0.120638, 0.625828, 0.533488]),
    (160.0, [0.157851, 0.683765, 0.501686]),
    (176.0, [0.246070, 0.738910, 0.452024]),
    (192.0, [0.369214, 0.788888, 0.382914]),
    (208.0, [0.515992, 0.831158, 0.294279]),
    (224.0, [0.678489, 0.863742, 0.189503]),
    (240.0, [0.845561, 0.887322, 0.099702]),
    (255.0, [0.993248, 0.906157, 0.143936]),
];

/// viridis at `t` in [0, 1] (clamped), linearly interpolated.
/// Fills the cells of `g` with `colour(cell index)` (None: white, the
/// background) as one raster image over the grid's pixel rectangle: a
/// 201² map is one PNG inside the SVG (plotters' `bitmap_encoder`), not
/// tens of thousands of rectangles. Each pixel takes the colour of the cell
/// under its centre.
pub(super) fn fill_cells<DB: DrawingBackend>(
    pen: &Pen<DB>,
    view: &View,
    g: &Grid,
    colour: impl Fn(usize) -> Option<RGBColor>,
) -> Result<(), PlotError> {
    let (px0, py0) = ipx(view.map((g.x0, g.y1)));
    let (px1, py1) = ipx(view.map((g.x1, g.y0)));
    if px1 <= px0 || py1 <= py0 || g.nx == 0 || g.ny == 0 {
        return Ok(());
    }
    let (w, h) = ((px1 - px0) as usize, (py1 - py0) as usize);
    // The cell column of each pixel column, the cell row of each pixel row
    // (pixel centres mapped back to data, y down in pixels).
    let cell = |px: f64, lo: f64, span: f64, n: usize| -> usize {
        (((px - lo) / span * n as f64).floor().max(0.0) as usize).min(n - 1)
    };
    let cols: Vec<usize> = (0..w).map(|k| cell(k as f64 + 0.5, 0.0, w as f64, g.nx)).collect();
    // One colour per cell (tens of thousands), not per pixel (a million).
    let colours: Vec<Option<RGBColor>> = (0..g.len()).map(&colour).collect();
    let mut buf = vec![255u8; w * h * 3];
    for (r, line) in buf.chunks_exact_mut(w * 3).enumerate() {
        let j = g.ny - 1 - cell(r as f64 + 0.5, 0.0, h as f64, g.ny);
        for (px, &i) in line.chunks_exact_mut(3).zip(&cols) {
            if let Some(c) = colours[g.index(i, j)] {
                px.copy_from_slice(&[c.0, c.1, c.2]);
            }
        }
    }
    let image = BitMapElement::with_owned_buffer((px0, py0), (w as u32, h as u32), buf)
        .ok_or_else(|| PlotError(format!("a {w}x{h} px heat map does not fit its buffer")))?;
    pen.root.draw(&image).map_err(de)
}

pub(super) fn viridis(t: f64) -> RGBColor {
    ramp(&VIRIDIS, t)
}

/// inferno (matplotlib's, by Smith and van der Walt, CC0): every 16th entry
/// of its 256-entry table, plus the last. The field (error) maps' colours.
pub(super) const INFERNO: [(f64, [f64; 3]); 17] = [
    (0.0, [0.001462, 0.000466, 0.013866]),
    (16.0, [0.042253, 0.028139, 0.141141]),
    (32.0, [0.129285, 0.047293, 0.290788]),
    (48.0, [0.238273, 0.036621, 0.396353]),
    (64.0, [0.341500, 0.062325, 0.429425]),
    (80.0, [0.441207, 0.099338, 0.431594]),
    (96.0, [0.540920, 0.134729, 0.415123]),
    (112.0, [0.640135, 0.171438, 0.381065]),
    (128.0, [0.735683, 0.215906, 0.330245]),
    (144.0, [0.822386, 0.275197, 0.266085]),
    (160.0, [0.894305, 0.353399, 0.193584]),
    (176.0, [0.946965, 0.449191, 0.115272]),
    (192.0, [0.978422, 0.557937, 0.034931]),
    (208.0, [0.987874, 0.675267, 0.065257]),
    (224.0, [0.974638, 0.797692, 0.206332]),
    (240.0, [0.947594, 0.917399, 0.410665]),
    (255.0, [0.988362, 0.998364, 0.644924]),
];

/// A 17-knot colour table at `t` in [0, 1] (clamped; NaN is 0), linearly
/// interpolated.
pub(super) fn ramp(table: &[(f64, [f64; 3]); 17], t: f64) -> RGBColor {
    let s = if t.is_finite() { t.clamp(0.0, 1.0) * 255.0 } else { 0.0 };
    let k = table
        .iter()
        .rposition(|(p, _)| *p <= s)
        .unwrap_or(0)
        .min(table.len() - 2);
    let ((p0, c0), (p1, c1)) = (table[k], table[k + 1]);
    let u = ((s - p0) / (p1 - p0)).clamp(0.0, 1.0);
    let ch = |i: usize| ((c0[i] + u * (c1[i] - c0[i])) * 255.0).round().clamp(0.0, 255.0) as u8;
    RGBColor(ch(0), ch(1), ch(2))
}

/// inferno at `t` in [0, 1] (clamped).
pub(super) fn inferno(t: f64) -> RGBColor {
    ramp(&INFERNO, t)
}

/// WCAG relative luminance of an sRGB colour.
pub(super) fn luminance(c: RGBColor) -> f64 {
    let lin = |v: u8| {
        let v = v as f64 / 255.0;
        if v <= 0.03928 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * lin(c.0) + 0.7152 * lin(c.1) + 0.0722 * lin(c.2)
}

/// Black or white, whichever has the higher contrast ratio on `bg`: the
/// colour of the kappa = v contour, which runs where the map is viridis(v).
pub(super) fn ink_on(bg: RGBColor) -> RGBColor {
    let l = luminance(bg);
    if (l + 0.05) / 0.05 >= 1.05 / (l + 0.05) {
        BLACK
    } else {
        WHITE
    }
}

/// Tableau 10: qualitative colours for curves and loci families.
pub(super) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub(super) const RAIL: RGBColor = RGBColor(90, 90, 90);
pub(super) const INK: RGBColor = RGBColor(20, 20, 20);
/// Claimed (rather than computed) values on line plots.
pub(super) const CLAIMED: RGBColor = RGBColor(190, 30, 45);
