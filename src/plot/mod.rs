//! Figures: kappa maps with labelled isoconditioning contours (the paper's
//! Figs 6-8), curves of a global index against a design parameter (Figs
//! 9-12) and singularity loci.
//!
//! The only home of `plotters`. Each figure is laid out once in
//! pixels and drawn by code generic over the plotters backend, into both
//! `stem.png` and `stem.svg`. Text is set in DejaVu Sans, bundled in
//! `assets/` and registered with plotters' ab_glyph renderer, so drawing needs
//! no system font; the SVG asks for `DejaVu Sans, sans-serif`, so a viewer
//! without DejaVu falls back to its own sans-serif face.
//!
//! Lengths are in metres (the design's unit), angles in radians unless a
//! label says degrees. Nothing here panics on odd data: a figure that cannot
//! be drawn is a [`PlotError`], and a NaN is a gap, not an error.

use crate::analysis::contour::{Polylines, contour_lines};
use crate::analysis::grid::{Grid, KappaMap};
use crate::kinematics::design::Design;
use crate::kinematics::geometry::V2;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::register_font;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod canvas;
mod colours;
mod curves;
mod field;
mod front;
mod legend;
mod loci;
mod map;
mod mechanism;
use canvas::*;
use colours::*;
use curves::*;
use field::*;
pub use front::Thumb;
use front::*;
use legend::*;
use loci::*;
use map::*;
use mechanism::*;

/// Why a figure could not be drawn or written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("plot: {0}")]
pub struct PlotError(pub String);

/// A named curve y(x) for [`curves`]; NaN or infinite points are gaps.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Abscissae, in the x axis' unit.
    pub x: Vec<f64>,
    /// Ordinates, in the y axis' unit; same length as `x`.
    pub y: Vec<f64>,
}

/// A shape drawn over a map (in metres): a closed outline (the regular
/// dexterous workspace), an open polyline, or one point (a cross).
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    /// Its points (m).
    pub points: Vec<V2>,
    /// Whether the last point joins the first.
    pub closed: bool,
    /// Drawn beside the first point (may be empty).
    pub label: String,
}

/// A vertical marker on a line plot: an optimum found by the computation, or
/// the one a source (the paper) claims; they are drawn in different styles.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Abscissa, in the x axis' unit.
    pub x: f64,
    /// Label drawn at the top of the line (may be empty).
    pub label: String,
    /// A claimed value (dotted, red) rather than a computed one (dashed, grey).
    pub claimed: bool,
}

// ---------------------------------------------------------------------------
// Public figures

/// Heat map of one kappa map with labelled isoconditioning contour lines, the
/// rails and the platform at the map's best cell.
///
/// Writes `stem.png` (1200 px wide) and `stem.svg`; returns their paths.
pub fn kappa_map(map: &KappaMap, title: &str, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let fig = MapFigure::new(&[map], &[], title)?;
    render(&fig, stem)
}

/// [`kappa_map`] with `overlays` drawn on top (the regular dexterous
/// workspace and its witness, say).
pub fn kappa_map_with(
    map: &KappaMap,
    overlays: &[Overlay],
    title: &str,
    stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let per_panel = [overlays.to_vec()];
    let mut fig = MapFigure::new(&[map], &[], title)?;
    fig.overlays = &per_panel;
    render(&fig, stem)
}

/// [`kappa_map_panels`] with `overlays[k]` drawn on panel k (the
/// representatives of a Pareto front, each with its RDW).
pub fn kappa_map_panels_with(
    maps: &[&KappaMap],
    panel_titles: &[String],
    overlays: &[Vec<Overlay>],
    title: &str,
    stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    if maps.is_empty() || panel_titles.len() != maps.len() {
        return Err(PlotError(format!(
            "kappa_map_panels_with: {} maps and {} panel titles",
            maps.len(),
            panel_titles.len()
        )));
    }
    let mut fig = MapFigure::new(maps, panel_titles, title)?;
    fig.overlays = overlays;
    render(&fig, stem)
}

/// Side-by-side kappa-map panels (e.g. WM1 | WM2, as the paper's Figs 6-8)
/// with one shared colour bar; `panel_titles` has one entry per map.
///
/// All panels share one length scale (pixels per metre).
pub fn kappa_map_panels(
    maps: &[&KappaMap],
    panel_titles: &[String],
    title: &str,
    stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    if maps.is_empty() {
        return Err(PlotError("kappa_map_panels: no maps to draw".into()));
    }
    if panel_titles.len() != maps.len() {
        return Err(PlotError(format!(
            "kappa_map_panels: {} maps but {} panel titles",
            maps.len(),
            panel_titles.len()
        )));
    }
    let fig = MapFigure::new(maps, panel_titles, title)?;
    render(&fig, stem)
}

/// One panel of [`field_map_panels`].
#[derive(Debug, Clone, PartialEq)]
pub struct FieldPanel<'a> {
    /// Panel title.
    pub title: String,
    /// Values in [`Grid::index`] order; NaN = no data (drawn as the
    /// background, not coloured).
    pub values: &'a [f64],
    /// Cells to mark with a small cross (e.g. probes that did not settle);
    /// as long as `values`, or empty for none.
    pub flagged: &'a [bool],
}

/// Side-by-side panels of positive fields on one grid (error maps such as
/// |kappa_sim - kappa|), in one shared log10 colour scale (inferno, so that
/// they are not mistaken for viridis kappa maps) with a colour bar labelled
/// 1e-k, the rails of `design` drawn in, axes in m at equal scales and
/// `title` on top. Cells are filled rectangles; flagged cells get a cross;
/// under each panel a note gives the max (and where), the median and the
/// counts of zero, missing and flagged cells.
///
/// The scale spans `[10^floor(log10 min), 10^ceil(log10 max)]` over the
/// finite positive values of all panels (at least one decade; 1e-16..1 if
/// there are none), or exactly `range = (lo, hi)` when given (0 < lo < hi).
/// Values below the scale, zero or negative (and -inf) are drawn in its
/// bottom colour, values above it (and +inf) in its top colour, and the
/// colour bar then ends in an arrow saying "< lo" or "> hi".
///
/// Writes `stem.png` and `stem.svg`; returns their paths. An empty panel
/// list, a `values` or `flagged` slice of the wrong length, an empty or
/// non-finite grid box or a bad `range` is a [`PlotError`].
pub fn field_map_panels(
    design: &Design,
    grid: &Grid,
    panels: &[FieldPanel],
    colour_label: &str,
    range: Option<(f64, f64)>,
    title: &str,
    stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let fig = FieldFigure::new(design, grid, panels, colour_label, range, title)?;
    render(&fig, stem)
}

/// Line plot (the paper's Figs 9-12): named curves y(x), and optional vertical
/// [`Marker`]s, e.g. the computed and the claimed optima.
///
/// Series with fewer than 60 points also get point markers (one shape per
/// series, so the curves stay apart in greyscale).
pub fn curves(
    series: &[Series],
    x_label: &str,
    y_label: &str,
    title: &str,
    markers: &[Marker],
    stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    curves_log(series, x_label, y_label, title, markers, (false, false), stem)
}

/// [`curves`] with a shaded band `y ± bands[k][i]` under each series k (a
/// mean and its estimated error, say): one half-width per point, NaN or
/// negative where there is none; `bands` is empty or has one entry per
/// series. The y axis holds the bands.
pub fn curves_with_bands(
    series: &[Series],
    bands: &[Vec<f64>],
    x_label: &str,
    y_label: &str,
    title: &str,
    markers: &[Marker],
    stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    if !bands.is_empty() && bands.len() != series.len() {
        return Err(PlotError(format!(
            "curves_with_bands: {} series but {} bands",
            series.len(),
            bands.len()
        )));
    }
    for (s, b) in series.iter().zip(bands) {
        if s.x.len() != s.y.len() || b.len() != s.y.len() {
            return Err(PlotError(format!(
                "curves_with_bands: series {:?} has {} x values, {} y values and {} band widths",
                s.name,
                s.x.len(),
                s.y.len(),
                b.len()
            )));
        }
    }
    let fig = CurvesFigure {
        bands,
        ..CurvesFigure::plain(series, x_label, y_label, title, markers)
    };
    render(&fig, stem)
}

/// [`curves`] with logarithmic axes where `log = (x, y)` says so: points
/// with a non-positive coordinate on a log axis are gaps; ticks read 1e-5,
/// 3.2e-5, ...
pub fn curves_log(
    series: &[Series],
    x_label: &str,
    y_label: &str,
    title: &str,
    markers: &[Marker],
    log: (bool, bool),
    stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let tr = |v: f64, on: bool| {
        if !on {
            v
        } else if v > 0.0 {
            v.log10()
        } else {
            f64::NAN
        }
    };
    let mut logged = Vec::with_capacity(series.len());
    for s in series {
        if s.x.len() != s.y.len() {
            return Err(PlotError(format!(
                "curves: series {:?} has {} x values but {} y values",
                s.name,
                s.x.len(),
                s.y.len()
            )));
        }
        logged.push(Series {
            name: s.name.clone(),
            x: s.x.iter().map(|&v| tr(v, log.0)).collect(),
            y: s.y.iter().map(|&v| tr(v, log.1)).collect(),
        });
    }
    let markers: Vec<Marker> = markers
        .iter()
        .map(|m| Marker {
            x: tr(m.x, log.0),
            ..m.clone()
        })
        .collect();
    let fig = CurvesFigure {
        log,
        ..CurvesFigure::plain(&logged, x_label, y_label, title, &markers)
    };
    render(&fig, stem)
}

/// A Pareto front, `y` against `x`: each series a polyline through its
/// points (a front of two objectives, sorted along x), or its points alone
/// where `points_only` (a projection of a front of three); the
/// [`Marker`]s at the representatives; and under it a strip with one
/// [`Thumb`] per representative, its mechanism and RDW.
#[allow(clippy::too_many_arguments)]
pub fn pareto_front(
    series: &[Series],
    x_label: &str,
    y_label: &str,
    title: &str,
    markers: &[Marker],
    points_only: bool,
    thumbs: &[Thumb],
    stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    if let Some(s) = series.iter().find(|s| s.x.len() != s.y.len()) {
        return Err(PlotError(format!(
            "pareto_front: series {:?} has {} x values but {} y values",
            s.name,
            s.x.len(),
            s.y.len()
        )));
    }
    let fig = FrontFigure {
        curves: CurvesFigure {
            points_only,
            ..CurvesFigure::plain(series, x_label, y_label, title, markers)
        },
        thumbs,
    };
    render(&fig, stem)
}

/// Singularity loci at a fixed orientation: polylines in the plane (x, y in
/// m), one colour and legend entry per family, over the three rails.
///
/// The plotted box holds every finite point and the rail triangle, with equal
/// scales on x and y.
pub fn loci(design: &Design, families: &[Polylines], title: &str, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let fig = LociFigure::new(design, families, title)?;
    render(&fig, stem)
}

// ---------------------------------------------------------------------------
// Rendering to both backends

/// Family name the bundled font is registered under; as an SVG `font-family`
/// value it is also a valid fallback list.
const FONT: &str = "DejaVu Sans, sans-serif";
static FONT_DATA: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the bundled font once (under [`FONT`] and under plotters' own
/// default name, `sans-serif`).
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        let a = register_font(FONT, FontStyle::Normal, FONT_DATA).is_ok();
        let b = register_font("sans-serif", FontStyle::Normal, FONT_DATA).is_ok();
        a && b
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError("the bundled DejaVu Sans font could not be parsed".into()))
    }
}

/// A figure: a pixel size and backend-generic drawing code.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>;
}

fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn de<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> PlotError {
    PlotError(format!("drawing failed: {e}"))
}

/// plotters 0.3.7 embeds images as `href="data:png;base64,…"`. A data URL
/// needs the media type `image/png`, and SVG 1.1 readers (Inkscape before
/// 1.3, QtSvg, older librsvg) know only `xlink:href`, which browsers read
/// too; the heat map's cells stay sharp when zoomed (`pixelated`).
fn fix_image_type(svg: &Path) -> Result<(), PlotError> {
    const WRONG: &str = "href=\"data:png;base64,";
    const RIGHT: &str =
        "image-rendering=\"optimizeSpeed\" style=\"image-rendering:pixelated\" xlink:href=\"data:image/png;base64,";
    const XLINK: &str = " xmlns:xlink=\"http://www.w3.org/1999/xlink\"";
    let text = std::fs::read_to_string(svg).map_err(|e| PlotError(format!("cannot read {}: {e}", svg.display())))?;
    if text.contains(WRONG) {
        let mut text = text.replace(WRONG, RIGHT);
        if !text.contains(XLINK)
            && let Some(at) = text.find("<svg ")
        {
            text.insert_str(at + "<svg".len(), XLINK);
        }
        std::fs::write(svg, text).map_err(|e| PlotError(format!("cannot write {}: {e}", svg.display())))?;
    }
    Ok(())
}

fn render(fig: &(impl Figure + Sync), stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    let (w, h) = fig.size();
    if w == 0 || h == 0 || w > 20_000 || h > 20_000 {
        return Err(PlotError(format!("figure size {w}x{h} px is out of range")));
    }
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| PlotError(format!("cannot create {}: {e}", dir.display())))?;
    }
    let png = with_ext(stem, "png");
    let svg = with_ext(stem, "svg");
    // The PNG and the SVG are drawn at the same time, on two threads.
    let draw_png = || -> Result<(), PlotError> {
        let root = BitMapBackend::new(&png, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(de)?;
        fig.draw(&root)?;
        root.present()
            .map_err(|e| PlotError(format!("cannot write {}: {e}", png.display())))
    };
    let draw_svg = || -> Result<(), PlotError> {
        {
            let root = SVGBackend::new(&svg, (w, h)).into_drawing_area();
            root.fill(&WHITE).map_err(de)?;
            fig.draw(&root)?;
            root.present()
                .map_err(|e| PlotError(format!("cannot write {}: {e}", svg.display())))?;
        }
        fix_image_type(&svg)
    };
    let drawn = std::thread::scope(|s| {
        let svg_done = s.spawn(draw_svg);
        let png_done = draw_png();
        // A panic there is a bug: it goes on as the panic it was.
        let svg_done = svg_done.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
        png_done.and(svg_done)
    });
    match drawn {
        Ok(()) => Ok(vec![png, svg]),
        Err(e) => {
            // A half-drawn figure must not pass for a result.
            let _ = std::fs::remove_file(&png);
            let _ = std::fs::remove_file(&svg);
            Err(e)
        }
    }
}
