//! Curves of y against x (linear or log axes) with markers.

use super::*;

pub(super) struct CurvesFigure<'a> {
    pub(super) series: &'a [Series],
    pub(super) x_label: &'a str,
    pub(super) y_label: &'a str,
    pub(super) title: &'a str,
    pub(super) markers: &'a [Marker],
    /// The series and markers hold log10 of the data on these axes (x, y).
    pub(super) log: (bool, bool),
    /// Points only, no lines (always with point markers).
    pub(super) points_only: bool,
    /// Half-widths of a shaded band about each series (empty: none).
    pub(super) bands: &'a [Vec<f64>],
}

impl<'a> CurvesFigure<'a> {
    /// Lines on linear axes, without bands.
    pub(super) fn plain(
        series: &'a [Series],
        x_label: &'a str,
        y_label: &'a str,
        title: &'a str,
        markers: &'a [Marker],
    ) -> CurvesFigure<'a> {
        CurvesFigure {
            series,
            x_label,
            y_label,
            title,
            markers,
            log: (false, false),
            points_only: false,
            bands: &[],
        }
    }

    /// The band's half-width of series `k` at point `i` (0 without one).
    fn band(&self, k: usize, i: usize) -> f64 {
        match self.bands.get(k).and_then(|b| b.get(i)) {
            Some(&w) if w.is_finite() && w > 0.0 => w,
            _ => 0.0,
        }
    }
}

impl Figure for CurvesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 820)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let pen = Pen { root };
        let (w, h) = self.size();
        title_band(&pen, self.title, w as f64, 0.0, TITLE_H as f64)?;
        let points = || {
            self.series
                .iter()
                .flat_map(|s| s.x.iter().copied().zip(s.y.iter().copied()))
        };
        let finite = |p: &Pt| p.0.is_finite() && p.1.is_finite();
        let marker_x = self.markers.iter().map(|m| m.x).filter(|x| x.is_finite());
        let xb = Bbox::of_points(
            points()
                .filter(finite)
                .map(|p| (p.0, 0.0))
                .chain(marker_x.map(|x| (x, 0.0))),
        );
        // The y range holds the bands.
        let banded = self.series.iter().enumerate().flat_map(|(k, s)| {
            (0..s.y.len()).flat_map(move |i| {
                let w = self.band(k, i);
                [(s.x[i], s.y[i] - w), (s.x[i], s.y[i] + w)]
            })
        });
        let yb = Bbox::of_points(banded.filter(finite).map(|p| (0.0, p.1)));
        let (x0, x1) = xb.map_or((0.0, 1.0), |b| padded_range(b.x0, b.x1, 0.02));
        let (y0, mut y1) = yb.map_or((0.0, 1.0), |b| padded_range(b.y0, b.y1, 0.06));
        // Head room for the marker labels.
        let marker_rows = self.markers.iter().filter(|m| m.x.is_finite()).count().min(4);
        if marker_rows > 0 {
            y1 += (y1 - y0) * 0.07 * marker_rows as f64;
        }
        let data = Bbox { x0, x1, y0, y1 };
        let area = root.clone().shrink((0, TITLE_H), (w, h - TITLE_H));
        let view = axes(
            &area,
            data,
            (120, 84, 12, 40),
            self.x_label,
            self.y_label,
            true,
            (10, 8),
            Some((
                if self.log.0 { Ticks::Log } else { Ticks::Linear(x0, x1) },
                if self.log.1 { Ticks::Log } else { Ticks::Linear(y0, y1) },
            )),
        )?;
        let plot = view.px;

        let label_boxes = self.markers(&pen, &view, (x0, x1, y0))?;
        let (all_px, entries) = self.curves(&pen, &view)?;
        if !entries.is_empty() {
            let size = legend_size(&pen, &entries)?;
            let at = legend_corner(&plot, size, &all_px, &label_boxes);
            draw_legend(&pen, &at, &entries)?;
        }
        pen.rect(&plot, rgba(INK, 1.0), false, 1)
    }
}

impl CurvesFigure<'_> {
    /// Vertical markers: dashed lines, labels along the top, staggered.
    /// Returns the label boxes (the legend avoids them).
    fn markers<DB: DrawingBackend>(
        &self,
        pen: &Pen<DB>,
        view: &View,
        (x0, x1, y0): (f64, f64, f64),
    ) -> Result<Vec<Bbox>, PlotError> {
        let plot = view.px;
        let mut label_boxes: Vec<Bbox> = Vec::new();
        let shown: Vec<&Marker> = self
            .markers
            .iter()
            .filter(|m| m.x.is_finite() && m.x >= x0 && m.x <= x1)
            .collect();
        // Lines first, then the labels over them.
        for m in &shown {
            let px = view.map((m.x, y0)).0;
            let ink = if m.claimed { CLAIMED } else { RGBColor(70, 70, 70) };
            if m.claimed {
                pen.dotted((px, plot.y1), (px, plot.y0), ink, 2)?;
            } else {
                pen.dashed((px, plot.y1), (px, plot.y0), ink, 2)?;
            }
        }
        for m in &shown {
            let label = &m.label;
            let px = view.map((m.x, y0)).0;
            if label.is_empty() {
                continue;
            }
            let (tw, th) = pen.text_size(label, 18.0)?;
            let left = px + 6.0 + tw + 6.0 <= plot.x1;
            let bx0 = if left { px + 4.0 } else { px - 4.0 - tw - 8.0 };
            let mut row = 0;
            let b = loop {
                let b = Bbox {
                    x0: bx0,
                    x1: bx0 + tw + 8.0,
                    y0: plot.y0 + 6.0 + row as f64 * (th + 10.0),
                    y1: plot.y0 + 6.0 + row as f64 * (th + 10.0) + th + 6.0,
                };
                if row >= 5 || !label_boxes.iter().any(|o| o.overlaps(&b.grown(2.0))) {
                    break b;
                }
                row += 1;
            };
            pen.rect(&b, rgba(WHITE, 0.85), true, 0)?;
            let text_ink = if m.claimed { CLAIMED } else { RGBColor(50, 50, 50) };
            pen.text(
                label,
                (b.x0 + 4.0, (b.y0 + b.y1) / 2.0),
                18.0,
                text_ink,
                HPos::Left,
                VPos::Center,
            )?;
            label_boxes.push(b);
        }

        Ok(label_boxes)
    }

    /// Series `k`'s band, translucent in its colour: one polygon per run
    /// of points with a finite value and a band.
    fn draw_band<DB: DrawingBackend>(
        &self,
        pen: &Pen<DB>,
        view: &View,
        k: usize,
        color: RGBColor,
    ) -> Result<(), PlotError> {
        let s = &self.series[k];
        let mut run: Vec<usize> = Vec::new();
        for i in 0..=s.y.len() {
            let on = i < s.y.len() && s.x[i].is_finite() && s.y[i].is_finite() && self.band(k, i) > 0.0;
            if on {
                run.push(i);
                continue;
            }
            if run.len() >= 2 {
                let upper = run.iter().map(|&j| view.map((s.x[j], s.y[j] + self.band(k, j))));
                let lower = run.iter().rev().map(|&j| view.map((s.x[j], s.y[j] - self.band(k, j))));
                pen.polygon(&upper.chain(lower).collect::<Vec<Pt>>(), rgba(color, 0.22))?;
            }
            run.clear();
        }
        Ok(())
    }

    /// The curves: one polyline per run of finite points. Returns the
    /// sampled pixels of the drawn lines and the legend entries.
    fn curves<DB: DrawingBackend>(&self, pen: &Pen<DB>, view: &View) -> Result<(Vec<Pt>, Vec<Entry>), PlotError> {
        let plot = view.px;
        let mut all_px: Vec<Pt> = Vec::new();
        let mut entries = Vec::new();
        // Every band under every line.
        for k in 0..self.series.len() {
            self.draw_band(pen, view, k, PALETTE[k % PALETTE.len()])?;
        }
        for (k, s) in self.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let n_finite =
                s.x.iter()
                    .zip(&s.y)
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .count();
            let with_markers = n_finite > 0 && (n_finite < 60 || self.points_only);
            let mut run: Vec<Pt> = Vec::new();
            let mut runs: Vec<Vec<Pt>> = Vec::new();
            for (&x, &y) in s.x.iter().zip(&s.y) {
                if x.is_finite() && y.is_finite() {
                    run.push(view.map((x, y)));
                } else if !run.is_empty() {
                    runs.push(std::mem::take(&mut run));
                }
            }
            if !run.is_empty() {
                runs.push(run);
            }
            for r in runs.iter().filter(|_| !self.points_only) {
                for part in clip_polyline(r, &plot) {
                    pen.path(&part, rgba(color, 1.0), 3)?;
                }
            }
            if with_markers {
                for p in runs.iter().flatten().filter(|&&p| plot.contains(p)) {
                    marker(pen, *p, k, color)?;
                }
            }
            // Sample the drawn lines so that the legend avoids them.
            for r in &runs {
                all_px.extend(r.iter().copied());
                for w in r.windows(2).filter(|_| !self.points_only) {
                    for t in 1..8 {
                        let t = t as f64 / 8.0;
                        all_px.push((w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1)));
                    }
                }
            }
            entries.push(Entry {
                name: s.name.clone(),
                color,
                width: if self.points_only { 0 } else { 3 },
                marker: with_markers.then_some(k),
            });
        }
        Ok((all_px, entries))
    }
}
