//! Field (error) maps in log scale, with flagged cells and a log colour bar.

use super::*;

/// Height of the two-line note under a field-map panel.
pub(super) const FIELD_FOOT_H: u32 = 60;
/// Length in pixels of a colour-bar end arrow (values clamped to the scale).
pub(super) const ARROW_H: f64 = 28.0;

/// A log10 colour scale: `[lo, hi]` in decades, and whether any value lies
/// below or above it (and so is drawn clamped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LogScale {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) below: bool,
    pub(super) above: bool,
}

impl LogScale {
    /// Position in [0, 1] of `v` on the scale; None for NaN (no data).
    /// Zero, negative and -inf values sit at 0, +inf at 1.
    pub(super) fn t(&self, v: f64) -> Option<f64> {
        if v.is_nan() {
            None
        } else if v <= 0.0 {
            Some(0.0)
        } else {
            Some(((v.log10() - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0))
        }
    }
}

/// A value in two significant digits: 3.2e-7, 0, inf.
pub(super) fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.is_finite() {
        format!("{v:.1e}")
    } else {
        format!("{v}")
    }
}

pub(super) struct FieldFigure<'a> {
    pub(super) design: &'a Design,
    pub(super) grid: &'a Grid,
    pub(super) panels: &'a [FieldPanel<'a>],
    pub(super) colour_label: &'a str,
    pub(super) title: &'a str,
    pub(super) scale: LogScale,
    /// Plot-area size in pixels of every panel.
    pub(super) plot: (u32, u32),
    pub(super) slot_w: u32,
    pub(super) slot_h: u32,
    pub(super) cbar_w: u32,
}

impl<'a> FieldFigure<'a> {
    pub(super) fn new(
        design: &'a Design,
        grid: &'a Grid,
        panels: &'a [FieldPanel<'a>],
        colour_label: &'a str,
        range: Option<(f64, f64)>,
        title: &'a str,
    ) -> Result<FieldFigure<'a>, PlotError> {
        let g = grid;
        if panels.is_empty() {
            return Err(PlotError("field_map_panels: no panels to draw".into()));
        }
        let finite = [g.x0, g.x1, g.y0, g.y1].iter().all(|v| v.is_finite());
        if !finite || g.x1 <= g.x0 || g.y1 <= g.y0 || g.is_empty() {
            return Err(PlotError(format!(
                "field_map_panels: grid box [{}, {}] x [{}, {}] m with {}x{} cells is empty or not finite",
                g.x0, g.x1, g.y0, g.y1, g.nx, g.ny
            )));
        }
        for (k, p) in panels.iter().enumerate() {
            if p.values.len() != g.len() {
                return Err(PlotError(format!(
                    "field_map_panels: panel {} ({:?}) has {} values for a grid of {}x{} cells",
                    k + 1,
                    p.title,
                    p.values.len(),
                    g.nx,
                    g.ny
                )));
            }
            if !p.flagged.is_empty() && p.flagged.len() != g.len() {
                return Err(PlotError(format!(
                    "field_map_panels: panel {} ({:?}) has {} flags for a grid of {}x{} cells",
                    k + 1,
                    p.title,
                    p.flagged.len(),
                    g.nx,
                    g.ny
                )));
            }
        }
        let values = || panels.iter().flat_map(|p| p.values.iter().copied());
        let scale = match range {
            Some((lo, hi)) => {
                if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
                    return Err(PlotError(format!(
                        "field_map_panels: colour range ({lo}, {hi}) is not 0 < lo < hi, both finite"
                    )));
                }
                LogScale {
                    lo: lo.log10(),
                    hi: hi.log10(),
                    below: values().any(|v| v < lo),
                    above: values().any(|v| v > hi),
                }
            }
            None => {
                let pos = values().filter(|v| v.is_finite() && *v > 0.0);
                let (min, max) = pos.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
                let (lo, hi) = if max > 0.0 {
                    let lo = min.log10().floor();
                    let hi = max.log10().ceil();
                    // A field of one power of ten sits mid-scale.
                    if hi > lo { (lo, hi) } else { (lo - 1.0, hi + 1.0) }
                } else {
                    (-16.0, 0.0)
                };
                LogScale {
                    lo,
                    hi,
                    below: values().any(|v| v <= 0.0),
                    above: values().any(|v| v == f64::INFINITY),
                }
            }
        };
        let n = panels.len();
        let (max_w, max_h) = match n {
            1 => (900.0, 900.0),
            2 => (640.0, 760.0),
            3 => (540.0, 640.0),
            _ => (460.0, 560.0),
        };
        let s = (max_w / (g.x1 - g.x0)).min(max_h / (g.y1 - g.y0));
        let plot = (
            ((g.x1 - g.x0) * s).round().clamp(40.0, max_w) as u32,
            ((g.y1 - g.y0) * s).round().clamp(40.0, max_h) as u32,
        );
        let slot_w = Y_AXIS_W + plot.0.max(380) + PLOT_RIGHT;
        let slot_h = PANEL_TITLE_H + PLOT_TOP + plot.1 + X_AXIS_H + FIELD_FOOT_H;
        // Gap, bar, tick, the widest decade label (~13 px a character at 20
        // px), gap, the rotated colour label, margin.
        let label_chars = [scale.lo, scale.hi]
            .iter()
            .map(|&d| tick_label(d.round(), Ticks::Log).chars().count())
            .max()
            .unwrap_or(5)
            .max(5);
        let cbar_w = 18 + 30 + 11 + 13 * label_chars as u32 + 20 + 30 + 16;
        Ok(FieldFigure {
            design,
            grid,
            panels,
            colour_label,
            title,
            scale,
            plot,
            slot_w,
            slot_h,
            cbar_w,
        })
    }
}

impl Figure for FieldFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (
            self.slot_w * self.panels.len() as u32 + self.cbar_w,
            TITLE_H + self.slot_h,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let pen = Pen { root };
        let (w, _) = self.size();
        let g = self.grid;
        title_band(&pen, self.title, w as f64, 0.0, TITLE_H as f64)?;
        let (pw, ph) = self.plot;
        let data = Bbox {
            x0: g.x0,
            x1: g.x1,
            y0: g.y0,
            y1: g.y1,
        };
        let mut first_view = None;
        for (k, panel) in self.panels.iter().enumerate() {
            let chart_w = Y_AXIS_W + pw + PLOT_RIGHT;
            let x_off = k as u32 * self.slot_w + (self.slot_w - chart_w) / 2;
            let y_off = TITLE_H + PANEL_TITLE_H;
            let chart_h = PLOT_TOP + ph + X_AXIS_H;
            let area = root.clone().shrink((x_off, y_off), (chart_w, chart_h));
            if !panel.title.is_empty() {
                let size = pen.fitting(&panel.title, 24.0, pw as f64)?;
                let cx = (x_off + Y_AXIS_W + pw / 2) as f64;
                let cy = (TITLE_H + PANEL_TITLE_H / 2) as f64 + 4.0;
                pen.text(&panel.title, (cx, cy), size, INK, HPos::Center, VPos::Center)?;
            }
            let view = axes(
                &area,
                data,
                (Y_AXIS_W, X_AXIS_H, PLOT_TOP, PLOT_RIGHT),
                "x (m)",
                "y (m)",
                false,
                (8, 8),
                None,
            )?;
            self.draw_panel(&pen, panel, &view)?;
            let lines = field_note(g, panel);
            let foot_y = (y_off + chart_h) as f64 + 4.0;
            for (m, line) in lines.iter().enumerate() {
                let size = pen.fitting(line, 17.0, self.slot_w as f64 - 20.0)?;
                pen.text(
                    line,
                    (view.px.x0 + view.px.width() / 2.0, foot_y + 12.0 + 24.0 * m as f64),
                    size,
                    INK,
                    HPos::Center,
                    VPos::Center,
                )?;
            }
            first_view.get_or_insert(view);
        }
        if let Some(view) = first_view {
            let x = (self.slot_w * self.panels.len() as u32) as f64 + 18.0;
            log_colour_bar(&pen, &self.scale, self.colour_label, x, view.px.y0, view.px.y1)?;
        }
        Ok(())
    }
}

impl FieldFigure<'_> {
    pub(super) fn draw_panel<DB: DrawingBackend>(
        &self,
        pen: &Pen<DB>,
        panel: &FieldPanel,
        view: &View,
    ) -> Result<(), PlotError> {
        let g = self.grid;
        let colour = |v: f64| self.scale.t(v).map(inferno);
        // The background where there is no data.
        fill_cells(pen, view, g, |c| colour(panel.values[c]))?;
        // Rails: dark on a light casing, legible on every colour of the map.
        for rail in self.design.rails().iter().flatten() {
            if let Some((a, b)) = line_across(rail.c, rail.e, &view.data) {
                let (pa, pb) = (view.map(a), view.map(b));
                pen.path(&[pa, pb], rgba(WHITE, 0.6), 4)?;
                pen.path(&[pa, pb], rgba(RAIL, 1.0), 2)?;
            }
        }
        draw_pivots(pen, view, self.design)?;
        // Flagged cells: a cross in the ink that reads on the cell's colour.
        if !panel.flagged.is_empty() {
            let cell_px = (view.px.width() / g.nx as f64).min(view.px.height() / g.ny as f64);
            let arm = (0.3 * cell_px).clamp(2.5, 8.0);
            let width = if arm >= 4.0 { 2 } else { 1 };
            for j in 0..g.ny {
                for i in 0..g.nx {
                    let k = g.index(i, j);
                    if !panel.flagged[k] {
                        continue;
                    }
                    let ink = colour(panel.values[k]).map_or(INK, ink_on);
                    let c = view.map(g.centre(i, j));
                    pen.path(&[(c.0 - arm, c.1 - arm), (c.0 + arm, c.1 + arm)], rgba(ink, 1.0), width)?;
                    pen.path(&[(c.0 - arm, c.1 + arm), (c.0 + arm, c.1 - arm)], rgba(ink, 1.0), width)?;
                }
            }
        }
        pen.rect(&view.px, rgba(INK, 1.0), false, 1)
    }
}

/// The two-line note under a field-map panel: the max and where, the
/// median; how many cells have data, are zero or negative, are flagged.
pub(super) fn field_note(g: &Grid, panel: &FieldPanel) -> [String; 2] {
    let mut with_data: Vec<(usize, f64)> = panel
        .values
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, v)| !v.is_nan())
        .collect();
    let n = with_data.len();
    let flagged = panel.flagged.iter().filter(|&&f| f).count();
    let flagged = (flagged > 0).then(|| format!("{flagged} flagged (\u{00d7})"));
    if n == 0 {
        return [
            format!("no data in any of the {} cells", g.len()),
            flagged.unwrap_or_default(),
        ];
    }
    let zeros = with_data.iter().filter(|(_, v)| *v == 0.0).count();
    let negative = with_data.iter().filter(|(_, v)| *v < 0.0).count();
    let counts: Vec<String> = [
        Some(format!("{n} of {} cells with data", g.len())),
        (zeros > 0).then(|| format!("{zeros} exactly 0")),
        (negative > 0).then(|| format!("{negative} negative")),
        flagged,
    ]
    .into_iter()
    .flatten()
    .collect();
    // The max at its lowest index; the median.
    let (k, max) = with_data.iter().copied().fold(
        with_data[0],
        |best, c| if c.1.total_cmp(&best.1).is_gt() { c } else { best },
    );
    with_data.sort_by(|a, b| a.1.total_cmp(&b.1));
    let median = if n % 2 == 1 {
        with_data[n / 2].1
    } else {
        // Halves first: no overflow near f64::MAX.
        with_data[n / 2 - 1].1 / 2.0 + with_data[n / 2].1 / 2.0
    };
    let (x, y) = g.centre(k % g.nx, k / g.nx);
    [
        format!("max {} at ({x:.3}, {y:.3}) m, median {}", sci(max), sci(median)),
        counts.join(", "),
    ]
}

/// Vertical colour bar of a log scale at pixel x, from `top` to `bottom`,
/// with decade ticks (and minor ticks where there is room) and end arrows
/// where values were clamped.
pub(super) fn log_colour_bar<DB: DrawingBackend>(
    pen: &Pen<DB>,
    scale: &LogScale,
    label: &str,
    x: f64,
    top: f64,
    bottom: f64,
) -> Result<(), PlotError> {
    let bar_w = 30.0;
    let top_end = if scale.above { top + ARROW_H } else { top };
    let bottom_end = if scale.below { bottom - ARROW_H } else { bottom };
    let h = (bottom_end - top_end).max(1.0);
    let span = scale.hi - scale.lo;
    let y_of = |d: f64| bottom_end - (d - scale.lo) / span * h;
    let steps = 256;
    for s in 0..steps {
        let (t0, t1) = (s as f64 / steps as f64, (s + 1) as f64 / steps as f64);
        let b = Bbox {
            x0: x,
            x1: x + bar_w,
            y0: bottom_end - t1 * h,
            y1: bottom_end - t0 * h,
        };
        pen.rect(&b, rgba(inferno((t0 + t1) / 2.0), 1.0), true, 0)?;
    }
    let mut outline = vec![(x, top_end), (x + bar_w, top_end)];
    if scale.above {
        let tip = [(x, top_end), (x + bar_w / 2.0, top), (x + bar_w, top_end)];
        pen.polygon(&tip, rgba(inferno(1.0), 1.0))?;
        outline = vec![(x, top_end), (x + bar_w / 2.0, top), (x + bar_w, top_end)];
    }
    outline.push((x + bar_w, bottom_end));
    if scale.below {
        let tip = [(x + bar_w, bottom_end), (x + bar_w / 2.0, bottom), (x, bottom_end)];
        pen.polygon(&tip, rgba(inferno(0.0), 1.0))?;
        outline.push((x + bar_w / 2.0, bottom));
    }
    outline.push((x, bottom_end));
    outline.push(outline[0]);
    pen.path(&outline, rgba(INK, 1.0), 1)?;

    // Decade ticks, every 1, 2, 5, 10, 20, ... decades so that labels keep
    // 30 px apart; where a decade is tall, also 2·10^k and 5·10^k labelled
    // and the other integer multiples marked; if that still labels fewer
    // than two ticks, the ends of the scale as well.
    let px_per_decade = h / span;
    let step = nice_step(30.0 / px_per_decade);
    let mut labelled: Vec<f64> = Vec::new();
    let mut d = ((scale.lo - 1e-9) / step).ceil() * step;
    while d <= scale.hi + 1e-9 && labelled.len() < 400 {
        labelled.push(d);
        d += step;
    }
    if step == 1.0 && px_per_decade >= 60.0 {
        let mut dec = scale.lo.floor();
        while dec < scale.hi {
            for m in 2..10 {
                let v = dec + (m as f64).log10();
                if v > scale.lo + 1e-9 && v < scale.hi - 1e-9 {
                    if px_per_decade >= 150.0 && (m == 2 || m == 5) {
                        labelled.push(v);
                    } else {
                        let y = y_of(v);
                        pen.path(&[(x + bar_w, y), (x + bar_w + 4.0, y)], rgba(INK, 1.0), 1)?;
                    }
                }
            }
            dec += 1.0;
        }
    }
    if labelled.len() < 2 {
        for end in [scale.lo, scale.hi] {
            if labelled.iter().all(|&v| ((v - end) * px_per_decade).abs() > 26.0) {
                labelled.push(end);
            }
        }
    }
    let mut widest: f64 = 0.0;
    for &d in &labelled {
        let y = y_of(d);
        pen.path(&[(x + bar_w, y), (x + bar_w + 7.0, y)], rgba(INK, 1.0), 1)?;
        let s = tick_label(d, Ticks::Log);
        widest = widest.max(pen.text_size(&s, 20.0)?.0);
        pen.text(&s, (x + bar_w + 11.0, y), 20.0, INK, HPos::Left, VPos::Center)?;
    }
    // What the arrows stand for, beyond their tips.
    if scale.above {
        let s = format!("> {}", tick_label(scale.hi, Ticks::Log));
        pen.text(&s, (x, top - 15.0), 18.0, INK, HPos::Left, VPos::Center)?;
    }
    if scale.below {
        let s = format!("< {}", tick_label(scale.lo, Ticks::Log));
        pen.text(&s, (x, bottom + 15.0), 18.0, INK, HPos::Left, VPos::Center)?;
    }
    let size = pen.fitting(label, 23.0, bottom - top)?;
    pen.text_up(
        label,
        (x + bar_w + 11.0 + widest + 22.0, (top + bottom) / 2.0),
        size,
        INK,
    )
}

/// The smallest of 1, 2, 5, 10, 20, 50, ... that is at least `need`.
pub(super) fn nice_step(need: f64) -> f64 {
    let mut base = 1.0;
    while base < 1e6 {
        for m in [1.0, 2.0, 5.0] {
            if m * base >= need {
                return m * base;
            }
        }
        base *= 10.0;
    }
    base
}
