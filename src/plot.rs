//! Figures with plotters, as PNG and SVG, with text in an embedded font (no system fonts needed).
//! Principal types: a figure is [`Panel`]s of [`Series`], each drawn in a [`Style`]; [`panels`]
//! writes them, [`residual_scatter`] draws the calibration's reprojection errors.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::error::{Error, Result};

static FONT: Once = Once::new();

/// Registers the embedded DejaVu Sans as "sans-serif" (once).
pub(crate) fn init_fonts() {
    FONT.call_once(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../assets/fonts/DejaVuSans.ttf"),
        )
        .map_err(|_| ())
        .expect("the embedded font is valid");
    });
}

/// Distinct colours for series.
pub(crate) fn palette(i: usize) -> RGBColor {
    const C: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    C[i % C.len()]
}

/// What a drawing step of plotters returns: its backend's error, boxed.
type DrawResult = std::result::Result<(), Box<dyn std::error::Error + Send + Sync>>;

fn err(path: &Path, e: Box<dyn std::error::Error + Send + Sync>) -> Error {
    Error::Plot {
        path: path.to_path_buf(),
        source: e,
    }
}

/// Scatter of reprojection residuals (du, dv) in px, coloured by view, with the RMS circle;
/// written to `stem.png` and `stem.svg`.
pub fn residual_scatter(stem: &Path, title: &str, points: &[(usize, f64, f64)], rms: f64) -> Result<()> {
    let lim = points
        .iter()
        .map(|p| p.1.abs().max(p.2.abs()))
        .fold(rms * 1.5, f64::max)
        * 1.1;
    write_png_svg(
        stem,
        (720, 720),
        |a| draw_scatter(a, title, points, rms, lim),
        |a| draw_scatter(a, title, points, rms, lim),
    )
}

type Area<DB> = DrawingArea<DB, plotters::coord::Shift>;

/// Draws a figure into `stem.png` and `stem.svg`: into temporary names, then moved into place.
fn write_png_svg(
    stem: &Path,
    size: (u32, u32),
    png_draw: impl FnOnce(Area<BitMapBackend>) -> DrawResult,
    svg_draw: impl FnOnce(Area<SVGBackend>) -> DrawResult,
) -> Result<()> {
    init_fonts();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    if let Some(d) = png.parent() {
        crate::files::create_dir_all(d)?;
    }
    // Hidden temporary names beside the targets (see files::TEMP_PREFIX), with the extensions
    // plotters picks the format from.
    let name = stem
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp_png = stem.with_file_name(format!("{}{name}.part.png", crate::files::TEMP_PREFIX));
    let tmp_svg = stem.with_file_name(format!("{}{name}.part.svg", crate::files::TEMP_PREFIX));
    let drawn = png_draw(BitMapBackend::new(&tmp_png, size).into_drawing_area())
        .map_err(|e| err(&png, e))
        .and_then(|_| svg_draw(SVGBackend::new(&tmp_svg, size).into_drawing_area()).map_err(|e| err(&svg, e)));
    if let Err(e) = drawn {
        // Nothing half-drawn stays behind (a full disk, a folder that cannot be written).
        let _ = std::fs::remove_file(&tmp_png);
        let _ = std::fs::remove_file(&tmp_svg);
        return Err(e);
    }
    crate::files::rename(&tmp_png, &png)?;
    crate::files::rename(&tmp_svg, &svg)?;
    Ok(())
}

fn draw_scatter<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    points: &[(usize, f64, f64)],
    rms: f64,
    lim: f64,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(-lim..lim, -lim..lim)?;
    chart
        .configure_mesh()
        .x_desc("u residual (px)")
        .y_desc("v residual (px)")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    chart.draw_series(
        points
            .iter()
            .map(|&(v, du, dv)| Circle::new((du, dv), 2, palette(v).filled())),
    )?;
    let ring: Vec<(f64, f64)> = (0..=120)
        .map(|i| {
            let a = i as f64 / 120.0 * std::f64::consts::TAU;
            (rms * a.cos(), rms * a.sin())
        })
        .collect();
    chart
        .draw_series(LineSeries::new(ring, BLACK.stroke_width(2)))?
        .label(format!("RMS {rms:.3} px"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        // Residuals cluster round the origin: a corner is the emptiest place.
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(root.present()?)
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// A solid line.
    Line,
    /// A dashed line.
    Dashed,
    /// Markers with vertical error bars (the third value of each point is the half-height).
    Points,
    /// A thick line, for highlighting part of another series.
    Thick,
    /// Filled markers alone (the third value of each point is ignored).
    Markers,
    /// Hollow rings around points, to mark some of the points of other series.
    Rings,
}

/// One point of a series: (x, y, error).
pub type Point = (f64, f64, f64);

/// One series of a panel: (x, y, error) points.
#[derive(Debug, Clone)]
pub struct Series {
    /// The legend's label (empty: none).
    pub label: String,
    /// Its colour.
    pub colour: RGBColor,
    /// How it is drawn.
    pub style: Style,
    /// Its points (x, y, the error bar's half height).
    pub points: Vec<Point>,
}

impl Series {
    /// A series of `points` drawn in `style` and `colour`, labelled `label` in the legend.
    pub fn new(label: impl Into<String>, colour: RGBColor, style: Style, points: Vec<Point>) -> Self {
        Series {
            label: label.into(),
            colour,
            style,
            points,
        }
    }
}

/// One chart of a figure.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// The panel's title.
    pub title: String,
    /// The x axis's label.
    pub x_label: String,
    /// The y axis's label.
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
    /// Draw the y axis downwards (depth).
    pub y_down: bool,
    /// Keep a band along the top free for the legend, for data that fill every corner (a grid
    /// of candidate settings).
    pub legend_above: bool,
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-9 + (hi.abs() + lo.abs()) * 0.01);
    (lo - pad, hi + pad)
}

/// Draws panels in a grid of `cols` columns into `stem.png` and `stem.svg` (atomically).
pub fn panels(stem: &Path, title: &str, panels: &[Panel], cols: usize, panel_size: (u32, u32)) -> Result<()> {
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let size = (
        panel_size.0 * cols as u32,
        panel_size.1 * rows as u32 + if title.is_empty() { 0 } else { 40 },
    );
    write_png_svg(
        stem,
        size,
        |a| draw_panels(a, title, panels, rows, cols),
        |a| draw_panels(a, title, panels, rows, cols),
    )
}

/// The error of a drawing call, boxed for [`DrawResult`].
fn boxed<E: std::error::Error + Send + Sync + 'static>(
    x: plotters::drawing::DrawingAreaErrorKind<E>,
) -> Box<dyn std::error::Error + Send + Sync> {
    Box::new(x)
}

fn draw_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    panels: &[Panel],
    rows: usize,
    cols: usize,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(boxed)?;
    let area = if title.is_empty() {
        root.clone()
    } else {
        root.titled(title, ("sans-serif", 26)).map_err(boxed)?
    };
    let cells = area.split_evenly((rows, cols));
    for (p, cell) in panels.iter().zip(cells.iter()) {
        draw_panel(cell, p)?;
    }
    root.present().map_err(boxed)
}

/// The chart's ranges of a panel: x, and y widened above the data for a legend there.
fn panel_ranges(p: &Panel, cell_height_px: u32) -> ((f64, f64), (f64, f64)) {
    let (x0, x1) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)));
    let (y0, mut y1) = range(
        p.series
            .iter()
            .flat_map(|s| s.points.iter().flat_map(|q| [q.1 - q.2, q.1 + q.2])),
    );
    let (mut y0, labelled) = (y0, p.series.iter().filter(|s| !s.label.is_empty()).count());
    if p.legend_above {
        // The legend's height (a row of 13 px text per series, and its border) out of the
        // chart's (the cell less its caption, margins and axis labels), added above the data.
        let legend_px = 17.0 * labelled as f64 + 14.0;
        let chart_px = (f64::from(cell_height_px) - 100.0).max(2.0 * legend_px);
        let band = (y1 - y0) * legend_px / (chart_px - legend_px);
        if p.y_down {
            y0 -= band;
        } else {
            y1 += band;
        }
    }
    ((x0, x1), (y0, y1))
}

type Chart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// One panel in its cell: the axes, every series and the legend.
fn draw_panel<DB: DrawingBackend>(cell: &DrawingArea<DB, plotters::coord::Shift>, p: &Panel) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let ((x0, x1), (y0, y1)) = panel_ranges(p, cell.dim_in_pixel().1);
    let yr = if p.y_down { y1..y0 } else { y0..y1 };
    let mut chart = ChartBuilder::on(cell)
        .caption(&p.title, ("sans-serif", 19))
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(66)
        .build_cartesian_2d(x0..x1, yr)
        .map_err(boxed)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(boxed)?;
    for s in &p.series {
        draw_series(&mut chart, s)?;
    }
    if p.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 13))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .position(legend_position(p, (x0, x1), (y0, y1)))
            .draw()
            .map_err(boxed)?;
    }
    Ok(())
}

/// One series in its style, with its legend entry.
fn draw_series<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, s: &Series) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let c = s.colour;
    let pts: Vec<(f64, f64)> = s.points.iter().map(|q| (q.0, q.1)).collect();
    match s.style {
        Style::Line | Style::Thick => {
            let w = if s.style == Style::Thick { 5 } else { 2 };
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(w)))
                .map_err(boxed)?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(w)));
        }
        Style::Dashed => {
            // Short segments every other step along the curve.
            let segs: Vec<Vec<(f64, f64)>> = pts.windows(2).step_by(2).map(|w| w.to_vec()).collect();
            chart
                .draw_series(segs.into_iter().map(|seg| PathElement::new(seg, c.stroke_width(2))))
                .map_err(boxed)?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    // Two dashes with a gap, as the curve is drawn.
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (8, 0)], c.stroke_width(2))
                        + PathElement::new(vec![(14, 0), (22, 0)], c.stroke_width(2))
                });
        }
        Style::Markers => {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))
                .map_err(boxed)?
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 11, y), 4, c.filled()));
        }
        Style::Rings => {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 9, c.stroke_width(3))))
                .map_err(boxed)?
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 11, y), 7, c.stroke_width(3)));
        }
        Style::Points => {
            chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|&(x, y, h)| ErrorBar::new_vertical(x, y - h, y, y + h, c.stroke_width(2), 8)),
                )
                .map_err(boxed)?;
            chart
                .draw_series(s.points.iter().map(|&(x, y, _)| Circle::new((x, y), 4, c.filled())))
                .map_err(boxed)?
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 11, y), 4, c.filled()));
        }
    }
    Ok(())
}

/// The legend goes above the data where the panel asks for it, else into the corner with the
/// fewest data (the chart's ranges `x` and `y`).
fn legend_position(p: &Panel, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    if p.legend_above {
        return SeriesLabelPosition::UpperRight;
    }
    let corner = |right: bool, top: bool| {
        p.series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|q| {
                let sx = (q.0 - x0) / (x1 - x0);
                let sy = if p.y_down {
                    (q.1 - y0) / (y1 - y0)
                } else {
                    (y1 - q.1) / (y1 - y0)
                };
                (if right { sx > 0.5 } else { sx < 0.5 }) && (if top { sy < 0.4 } else { sy > 0.6 })
            })
            .count()
    };
    [
        (corner(true, true), SeriesLabelPosition::UpperRight),
        (corner(false, true), SeriesLabelPosition::UpperLeft),
        (corner(true, false), SeriesLabelPosition::LowerRight),
        (corner(false, false), SeriesLabelPosition::LowerLeft),
    ]
    .into_iter()
    .min_by_key(|c| c.0)
    .map(|c| c.1)
    .unwrap_or(SeriesLabelPosition::UpperRight)
}
