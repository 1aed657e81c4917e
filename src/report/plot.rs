//! Line plots for the report (plotters), written as PNG and SVG side by side: axis labels with
//! units, legends, log axes where the seed uses them, and line styles that survive black-and-
//! white printing (solid, dashed, dotted, like the seed's figures).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{Error, Result};

/// Line style of a series (the seed: ---, ..., and solid).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// ----
    Solid,
    /// - - -
    Dashed,
    /// . . .
    Dotted,
}

/// One curve.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates, aligned with `x`.
    pub y: Vec<f64>,
    /// Line style.
    pub dash: Dash,
    /// Line color.
    pub color: RGBColor,
}

/// One panel.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// Label of the x axis (with its unit).
    pub x_label: String,
    /// Label of the y axis (with its unit).
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The curves.
    pub series: Vec<Series>,
}

/// Colors used in order.
pub const COLORS: [RGBColor; 4] = [
    RGBColor(0, 0, 0),
    RGBColor(200, 30, 30),
    RGBColor(30, 80, 200),
    RGBColor(20, 140, 60),
];

/// Font files tried, in order (Debian's fonts-dejavu-core; `scripts/setup.sh` installs it).
const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// Register the sans-serif font with plotters' text renderer (once per process; plotters
/// keeps its font registry itself).
fn ensure_font() -> Result<()> {
    static FONT: std::sync::OnceLock<std::result::Result<(), String>> = std::sync::OnceLock::new();
    FONT.get_or_init(|| {
        let path = FONT_PATHS
            .iter()
            .find(|p| Path::new(p).exists())
            .ok_or_else(|| {
                format!(
                    "no DejaVuSans.ttf found (tried {}); install fonts-dejavu-core",
                    FONT_PATHS.join(", ")
                )
            })?;
        let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| format!("{path}: invalid font"))
    })
    .clone()
    .map_err(|e| Error::Io {
        path: "font".into(),
        reason: e,
    })
}

fn bounds(v: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite() && (!log || *x > 0.0)) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (if log { 1e-3 } else { 0.0 }, 1.0);
    }
    if log {
        (lo / 1.5, hi * 1.5)
    } else {
        let pad = ((hi - lo) * 0.05).max(1e-12 * hi.abs().max(1.0));
        (lo - pad, hi + pad)
    }
}

/// Upper right, unless the curves reach the top quarter of the plot in its right third (where
/// the legend would hide them, e.g. the high-frequency mu rise): then upper left.
fn legend_position(p: &Panel, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    let frac = |v: f64, lo: f64, hi: f64, log: bool| {
        if log {
            (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
        } else {
            (v - lo) / (hi - lo)
        }
    };
    let busy = p.series.iter().any(|s| {
        s.x.iter().zip(&s.y).any(|(&x, &y)| {
            x.is_finite()
                && y.is_finite()
                && (!p.log_x || x > 0.0)
                && (!p.log_y || y > 0.0)
                && frac(x, x0, x1, p.log_x) > 2.0 / 3.0
                && frac(y, y0, y1, p.log_y) > 0.75
        })
    });
    if busy {
        SeriesLabelPosition::UpperLeft
    } else {
        SeriesLabelPosition::UpperRight
    }
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: &dyn std::fmt::Display| Error::Io {
        path: p.title.clone(),
        reason: e.to_string(),
    };
    let (x0, x1) = bounds(p.series.iter().flat_map(|s| s.x.iter().copied()), p.log_x);
    let (y0, y1) = bounds(p.series.iter().flat_map(|s| s.y.iter().copied()), p.log_y);
    let mut b = ChartBuilder::on(area);
    b.caption(&p.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(p.x_label.as_str())
                .y_desc(p.y_label.as_str())
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(|e| err(&e))?;
            for s in &p.series {
                let pts: Vec<(f64, f64)> =
                    s.x.iter()
                        .zip(&s.y)
                        .filter(|(x, y)| {
                            x.is_finite()
                                && y.is_finite()
                                && (!p.log_x || **x > 0.0)
                                && (!p.log_y || **y > 0.0)
                        })
                        .map(|(x, y)| (*x, *y))
                        .collect();
                let style = ShapeStyle::from(&s.color).stroke_width(2);
                let color = s.color;
                let dash = s.dash;
                let anno = match s.dash {
                    Dash::Solid => chart.draw_series(LineSeries::new(pts, style)),
                    Dash::Dashed => chart.draw_series(DashedLineSeries::new(pts, 10, 6, style)),
                    Dash::Dotted => chart.draw_series(DashedLineSeries::new(pts, 2, 5, style)),
                }
                .map_err(|e| err(&e))?;
                anno.label(s.label.as_str()).legend(move |(x, y)| {
                    let st = ShapeStyle::from(&color).stroke_width(2);
                    let pts = vec![(x, y), (x + 30, y)];
                    match dash {
                        Dash::Solid => PathElement::new(pts, st).into_dyn(),
                        Dash::Dashed => PathElement::new(vec![(x, y), (x + 10, y)], st).into_dyn(),
                        Dash::Dotted => PathElement::new(vec![(x, y), (x + 3, y)], st).into_dyn(),
                    }
                });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .position(legend_position(p, (x0, x1), (y0, y1)))
                .draw()
                .map_err(|e| err(&e))?;
        }};
    }
    match (p.log_x, p.log_y) {
        (true, true) => body!(b
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| err(&e))?),
        (true, false) => body!(b
            .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
            .map_err(|e| err(&e))?),
        (false, true) => body!(b
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(|e| err(&e))?),
        (false, false) => body!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| err(&e))?),
    }
    Ok(())
}

fn draw_all<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    panels: &[Panel],
    path: &Path,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let io = |e: &dyn std::fmt::Display| Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    root.fill(&WHITE).map_err(|e| io(&e))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (a, p) in areas.iter().zip(panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(|e| io(&e))?;
    Ok(())
}

/// Write `panels` stacked vertically to `<stem>.png` and `<stem>.svg`.
pub fn write_figure(stem: &Path, panels: &[Panel]) -> Result<()> {
    ensure_font()?;
    let h = 420 * panels.len() as u32;
    let png = stem.with_extension("png");
    draw_all(
        BitMapBackend::new(&png, (900, h)).into_drawing_area(),
        panels,
        &png,
    )?;
    let svg = stem.with_extension("svg");
    draw_all(
        SVGBackend::new(&svg, (900, h)).into_drawing_area(),
        panels,
        &svg,
    )?;
    Ok(())
}

/// `n` log-spaced points over [lo, hi].
pub fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let (a, b) = (lo.log10(), hi.log10());
    (0..n)
        .map(|k| 10f64.powf(a + (b - a) * k as f64 / (n.max(2) - 1) as f64))
        .collect()
}
