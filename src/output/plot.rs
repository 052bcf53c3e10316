//! Line plots as PNG (plotters' bitmap backend, DejaVu Sans embedded so no system font is
//! needed) or, for a path ending in `.svg`, as SVG (vector, text as text).

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::output::OutputError;

static FONT: Once = Once::new();

pub(crate) fn ensure_font() {
    FONT.call_once(|| {
        // The embedded DejaVu Sans is a valid TrueType font; failure would leave text blank.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// A named series of (x, y) points.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

/// Axis labels and title of a plot.
pub struct PlotSpec<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// x-axis label with unit.
    pub x_label: &'a str,
    /// y-axis label with unit.
    pub y_label: &'a str,
}

fn range_of(series: &[Series<'_>], pick: impl Fn(&(f64, f64)) -> f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for p in &s.points {
            let v = pick(p);
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
        let pad = 0.5 * hi.abs().max(1e-12);
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// True when `path` asks for an SVG (its extension is `svg`), else a PNG is written.
pub fn is_svg(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
}

/// Renders `series` into a 1200×700 PNG or SVG (by [`is_svg`]) at `path`: see [`plot_on`].
macro_rules! plot_png {
    ($path:expr, $spec:expr, $series:expr, $x0:expr, $x1:expr, $y:expr) => {{
        let path: &Path = $path;
        if is_svg(path) {
            plot_on!(
                SVGBackend::new(path, (1200, 700)),
                path,
                $spec,
                $series,
                $x0,
                $x1,
                $y
            )
        } else {
            plot_on!(
                BitMapBackend::new(path, (1200, 700)),
                path,
                $spec,
                $series,
                $x0,
                $x1,
                $y
            )
        }
    }};
}

/// Renders `series` through the backend `$backend` (written to `path`) with the x range
/// `x0..x1` and the y coordinate `$y` (a plain or a log range): one body for both axis kinds
/// and both backends, whose chart types differ. Evaluates to `Result<(), OutputError>`.
macro_rules! plot_on {
    ($backend:expr, $path:expr, $spec:expr, $series:expr, $x0:expr, $x1:expr, $y:expr) => {{
        let (path, spec, series, x0, x1): (&Path, &PlotSpec<'_>, &[Series<'_>], f64, f64) =
            ($path, $spec, $series, $x0, $x1);
        ensure_font();
        let err = |e: String| OutputError::Plot {
            path: path.to_path_buf(),
            message: e,
        };
        let root = $backend.into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let root = &root;
        let mut chart = ChartBuilder::on(root)
            .caption(spec.title, ("sans-serif", 26))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, $y)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(spec.x_label)
            .y_desc(spec.y_label)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let colors = [
            BLUE,
            RED,
            GREEN,
            MAGENTA,
            BLACK,
            RGBColor(230, 140, 0),
            RGBColor(0, 160, 170),
            RGBColor(140, 90, 40),
        ];
        for (i, s) in series.iter().enumerate() {
            let c = colors[i % colors.len()];
            // Dense series are drawn one pixel wide: plotters' wide lines overshoot the plot
            // area at steep, narrow peaks (plotters issue #549).
            let width = if s.points.len() > 600 { 1 } else { 2 };
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    c.stroke_width(width),
                ))
                .map_err(|e| err(e.to_string()))?
                .label(s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        if series.len() > 1 || !series.first().map(|s| s.label.is_empty()).unwrap_or(true) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 16))
                .draw()
                .map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
        Ok::<(), OutputError>(())
    }};
}

/// Renders `series` as lines into a 1200×700 PNG (or SVG, by [`is_svg`]) at `path`.
pub fn line_plot(
    path: &Path,
    spec: &PlotSpec<'_>,
    series: &[Series<'_>],
) -> Result<(), OutputError> {
    let (x0, x1) = range_of(series, |p| p.0);
    let (y0, y1) = range_of(series, |p| p.1);
    plot_png!(path, spec, series, x0, x1, y0..y1)
}

/// Renders `series` as lines into a 1200×700 PNG (or SVG) at `path` with a logarithmic y axis; points
/// with y ≤ 0 are left out (their neighbours are joined).
pub fn line_plot_log_y(
    path: &Path,
    spec: &PlotSpec<'_>,
    series: &[Series<'_>],
) -> Result<(), OutputError> {
    let positive: Vec<Series<'_>> = series
        .iter()
        .map(|s| Series {
            label: s.label,
            points: s.points.iter().copied().filter(|p| p.1 > 0.0).collect(),
        })
        .collect();
    let (x0, x1) = range_of(&positive, |p| p.0);
    let (lo, hi) = positive
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.1.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let (y0, y1) = if lo.is_finite() && hi > lo {
        (lo / 1.5, hi * 1.5)
    } else if lo.is_finite() {
        (lo / 10.0, lo * 10.0)
    } else {
        (1e-3, 1.0)
    };
    plot_png!(path, spec, &positive[..], x0, x1, (y0..y1).log_scale())
}

/// Colour of series `i` in the multi-panel plots.
fn colour(i: usize) -> RGBColor {
    [
        BLUE,
        RED,
        GREEN,
        MAGENTA,
        BLACK,
        RGBColor(230, 140, 0),
        RGBColor(0, 160, 170),
        RGBColor(140, 90, 40),
    ][i % 8]
}

/// Two panels on one x axis in a 1200×900 PNG (or SVG, by [`is_svg`]) at `path`: `top` above
/// `bottom`, each given as (y label, series).
pub fn stacked_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    top: (&str, &[Series<'_>]),
    bottom: (&str, &[Series<'_>]),
) -> Result<(), OutputError> {
    if is_svg(path) {
        let root = SVGBackend::new(path, (1200, 900)).into_drawing_area();
        stacked_on(root, path, title, x_label, top, bottom)
    } else {
        let root = BitMapBackend::new(path, (1200, 900)).into_drawing_area();
        stacked_on(root, path, title, x_label, top, bottom)
    }
}

fn stacked_on<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    path: &Path,
    title: &str,
    x_label: &str,
    top: (&str, &[Series<'_>]),
    bottom: (&str, &[Series<'_>]),
) -> Result<(), OutputError> {
    ensure_font();
    let err = |e: String| OutputError::Plot {
        path: path.to_path_buf(),
        message: e,
    };
    let (x0, x1) = {
        let (a0, a1) = range_of(top.1, |p| p.0);
        let (b0, b1) = range_of(bottom.1, |p| p.0);
        (a0.min(b0), a1.max(b1))
    };
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, ("sans-serif", 26))
        .map_err(|e| err(e.to_string()))?;
    let (upper, lower) = root.split_vertically(420);
    for (area, (y_label, series), last) in [(&upper, top, false), (&lower, bottom, true)] {
        let (y0, y1) = range_of(series, |p| p.1);
        let mut chart = ChartBuilder::on(area)
            .margin(15)
            .x_label_area_size(if last { 50 } else { 20 })
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(e.to_string()))?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(y_label)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18));
        if last {
            mesh.x_desc(x_label);
        }
        mesh.draw().map_err(|e| err(e.to_string()))?;
        for (i, s) in series.iter().enumerate() {
            let c = colour(i);
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(1)))
                .map_err(|e| err(e.to_string()))?
                .label(s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        if series.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 16))
                .draw()
                .map_err(|e| err(e.to_string()))?;
        }
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Band levels against a logarithmic frequency axis, lines with a dot per band, in a 1200×700
/// PNG (or SVG, by [`is_svg`]) at `path`.
pub fn band_plot(
    path: &Path,
    spec: &PlotSpec<'_>,
    series: &[Series<'_>],
) -> Result<(), OutputError> {
    if is_svg(path) {
        band_on(
            SVGBackend::new(path, (1200, 700)).into_drawing_area(),
            path,
            spec,
            series,
        )
    } else {
        band_on(
            BitMapBackend::new(path, (1200, 700)).into_drawing_area(),
            path,
            spec,
            series,
        )
    }
}

fn band_on<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    path: &Path,
    spec: &PlotSpec<'_>,
    series: &[Series<'_>],
) -> Result<(), OutputError> {
    ensure_font();
    let err = |e: String| OutputError::Plot {
        path: path.to_path_buf(),
        message: e,
    };
    let (x0, x1) = range_of(series, |p| p.0);
    let (x0, x1) = (x0.max(1.0) / 1.12, x1.max(2.0) * 1.12);
    let (y0, y1) = range_of(series, |p| p.1);
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(spec.title, ("sans-serif", 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc(spec.x_label)
        .y_desc(spec.y_label)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (i, s) in series.iter().enumerate() {
        let c = colour(i);
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
            .map_err(|e| err(e.to_string()))?
            .label(s.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart
            .draw_series(s.points.iter().map(|&p| Circle::new(p, 4, c.filled())))
            .map_err(|e| err(e.to_string()))?;
    }
    if series.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 16))
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
