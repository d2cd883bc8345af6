//! Figures with plotters, as PNG and SVG, with text in an embedded font (no system fonts needed).

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::error::{Error, Result};

static FONT: Once = Once::new();

/// Registers the embedded DejaVu Sans as "sans-serif" (once).
pub fn init_fonts() {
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
pub fn palette(i: usize) -> RGBColor {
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

fn err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::file(path, format!("cannot draw the figure: {e}"))
}

/// Scatter of reprojection residuals (du, dv) in px, coloured by view, with the RMS circle;
/// written to `stem.png` and `stem.svg`.
pub fn residual_scatter(stem: &Path, title: &str, points: &[(usize, f64, f64)], rms: f64) -> Result<()> {
    init_fonts();
    let lim = points.iter().map(|p| p.1.abs().max(p.2.abs())).fold(rms * 1.5, f64::max) * 1.1;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    if let Some(d) = png.parent() {
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e.to_string()))?;
    }
    // Draw into temporary names, then move into place.
    let tmp_png = stem.with_extension("png.part.png");
    let tmp_svg = stem.with_extension("svg.part.svg");
    draw_scatter(BitMapBackend::new(&tmp_png, (720, 720)).into_drawing_area(), title, points, rms, lim).map_err(|e| err(&png, e))?;
    draw_scatter(SVGBackend::new(&tmp_svg, (720, 720)).into_drawing_area(), title, points, rms, lim).map_err(|e| err(&svg, e))?;
    std::fs::rename(&tmp_png, &png).map_err(|e| Error::io(&png, e.to_string()))?;
    std::fs::rename(&tmp_svg, &svg).map_err(|e| Error::io(&svg, e.to_string()))?;
    Ok(())
}

fn draw_scatter<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    points: &[(usize, f64, f64)],
    rms: f64,
    lim: f64,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(-lim..lim, -lim..lim)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("u residual (px)")
            .y_desc("v residual (px)")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(points.iter().map(|&(v, du, dv)| Circle::new((du, dv), 2, palette(v).filled())))
            .map_err(|e| e.to_string())?;
        let ring: Vec<(f64, f64)> = (0..=120).map(|i| {
            let a = i as f64 / 120.0 * std::f64::consts::TAU;
            (rms * a.cos(), rms * a.sin())
        }).collect();
        chart
            .draw_series(LineSeries::new(ring, BLACK.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(format!("RMS {rms:.3} px"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
}
