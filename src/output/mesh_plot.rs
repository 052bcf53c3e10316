//! PNG pictures of plane Q4 meshes: the whole model, zoomed views of the contact zone or of
//! the transition regions, and deflected shapes.
//!
//! The frame (title, axes, tick labels, legend) is drawn with `plotters`; the elements are
//! rasterised directly into the image buffer inside the plotting area, which clips them
//! exactly to the window and keeps ~10⁵ elements fast: fills sample pixel centres (adjacent
//! elements tile without seams), outlines are anti-aliased one-pixel lines, each shared edge
//! drawn once.

use std::path::Path;

use plotters::backend::DrawingBackend;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::output::plot::ensure_font;
use crate::output::OutputError;
use crate::track::plane::mesh::PlaneMesh;
use crate::track::plane::track::Part;

/// One mesh to draw: elements coloured by part, optionally displaced.
pub struct MeshLayer<'a> {
    /// The mesh (node coordinates x, z in metres).
    pub mesh: &'a PlaneMesh,
    /// Part of each element, one per element of `mesh`.
    pub parts: &'a [Part],
    /// Displacement (u, w) [m] of each node, one per node; drawn multiplied by
    /// [`View::scale`]. `None` draws the undeformed mesh.
    pub displacement: Option<&'a [[f64; 2]]>,
}

/// The window drawn.
pub struct View<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// Window along x, `(min, max)` [m].
    pub x: (f64, f64),
    /// Window along z, `(min, max)` [m].
    pub z: (f64, f64),
    /// Image width [px], 200 to 8000. The height follows from equal scale in x and z,
    /// clamped to 200..=4000 px; when clamped, the title says "(z exaggerated ×k)" or
    /// "(z compressed ×k)".
    pub width_px: u32,
    /// Displacement magnification.
    pub scale: f64,
}

const MIN_WIDTH: u32 = 200;
const MAX_WIDTH: u32 = 8000;
const MIN_HEIGHT: u32 = 200;
const MAX_HEIGHT: u32 = 4000;
const TITLE_BAND: u32 = 44;
const MARGIN: u32 = 15;
const MARGIN_RIGHT: u32 = 25;
const X_LABEL_AREA: u32 = 55;
const Y_LABEL_AREA: u32 = 90;
/// Elements with an edge shorter than this [px] are filled but not outlined.
const MIN_OUTLINE_PX: f64 = 1.5;
/// Outline colour and opacity; outlines of elements under `FULL_OUTLINE_PX` are fainter, so
/// that dense regions fade into their fill rather than turning black.
const EDGE_COLOUR: [u8; 3] = [40, 40, 48];
const EDGE_ALPHA: f64 = 0.9;
const FULL_OUTLINE_PX: f64 = 6.0;

const ALL_PARTS: [Part; 6] = Part::ALL;

/// Fill colour of a part.
fn part_colour(part: Part) -> [u8; 3] {
    match part {
        Part::RailLeft | Part::RailRight => [170, 196, 226],
        Part::RailMiddle => [198, 214, 242],
        Part::Pad => [250, 196, 130],
        Part::Sleeper => [200, 200, 200],
        Part::Wheel => [178, 218, 164],
    }
}

/// The largest of 1, 2, 5 × 10ᵏ that puts at most `max_ticks` ticks on `span`.
fn nice_step(span: f64, max_ticks: f64) -> f64 {
    let raw = span / max_ticks.max(1.0);
    let mag = 10_f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag)
}

/// The next smaller of 1, 2, 5 × 10ᵏ.
fn smaller_step(step: f64) -> f64 {
    let mag = 10_f64.powf(step.log10().floor());
    let m = step / mag;
    if m > 4.0 {
        2.0 * mag
    } else if m > 1.5 {
        mag
    } else {
        0.5 * mag
    }
}

/// Multiples of `step` in `[lo, hi]`.
fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let eps = 1e-9 * step;
    let first = ((lo - eps) / step).ceil() as i64;
    let last = ((hi + eps) / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// A linear f64 axis with given tick positions (plotters' `WithKeyPoints` over f64 accepts
/// no label formatter).
struct TickAxis {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl TickAxis {
    fn new(lo: f64, hi: f64, step: f64) -> Self {
        Self {
            inner: (lo..hi).into(),
            ticks: ticks(lo, hi, step),
        }
    }
}

impl Ranged for TickAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// Tick label of `v` on an axis with ticks every `step`.
fn tick_label(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).clamp(0.0, 12.0) as usize;
    let v = if v.abs() < 1e-6 * step { 0.0 } else { v };
    format!("{v:.decimals$}")
}

/// Image size and plotting-area size [px]: equal x and z scales, height clamped.
fn frame_size(view: &View<'_>) -> (u32, u32, u32, u32) {
    let w = view.width_px;
    let plot_w = w - MARGIN - MARGIN_RIGHT - Y_LABEL_AREA;
    let (dx, dz) = (view.x.1 - view.x.0, view.z.1 - view.z.0);
    let plot_h = (f64::from(plot_w - 1) * dz / dx + 1.0).round();
    let band = TITLE_BAND + MARGIN + X_LABEL_AREA;
    let h = (plot_h + f64::from(band)).clamp(f64::from(MIN_HEIGHT), f64::from(MAX_HEIGHT)) as u32;
    (w, h, plot_w, h - band)
}

fn check_view(view: &View<'_>) -> Result<(), String> {
    let finite = [view.x.0, view.x.1, view.z.0, view.z.1]
        .iter()
        .all(|v| v.is_finite());
    if !finite {
        return Err(format!(
            "the window x = {:?}, z = {:?} is not finite",
            view.x, view.z
        ));
    }
    if view.x.0 >= view.x.1 {
        return Err(format!(
            "empty window along x: x.0 = {} m must be < x.1 = {} m",
            view.x.0, view.x.1
        ));
    }
    if view.z.0 >= view.z.1 {
        return Err(format!(
            "empty window along z: z.0 = {} m must be < z.1 = {} m",
            view.z.0, view.z.1
        ));
    }
    if !(MIN_WIDTH..=MAX_WIDTH).contains(&view.width_px) {
        return Err(format!(
            "width_px = {} is outside {MIN_WIDTH}..={MAX_WIDTH}",
            view.width_px
        ));
    }
    if !view.scale.is_finite() {
        return Err(format!("displacement scale {} is not finite", view.scale));
    }
    Ok(())
}

fn check_layers(layers: &[MeshLayer<'_>]) -> Result<(), String> {
    for (i, l) in layers.iter().enumerate() {
        if l.parts.len() != l.mesh.elements.len() {
            return Err(format!(
                "layer {i}: {} part tags for {} elements",
                l.parts.len(),
                l.mesh.elements.len()
            ));
        }
        if let Some(d) = l.displacement {
            if d.len() != l.mesh.nodes.len() {
                return Err(format!(
                    "layer {i}: {} displacements for {} nodes",
                    d.len(),
                    l.mesh.nodes.len()
                ));
            }
        }
        let n = l.mesh.nodes.len();
        if let Some((e, _)) = l
            .mesh
            .elements
            .iter()
            .enumerate()
            .find(|(_, el)| el.nodes.iter().any(|&k| k >= n))
        {
            return Err(format!(
                "layer {i}: element {e} refers to a node beyond the {n} nodes"
            ));
        }
    }
    Ok(())
}

/// Pixel rectangle `[x0, x1) × [y0, y1)` of the plotting area.
#[derive(Clone, Copy)]
struct PixelRect {
    x0: i64,
    x1: i64,
    y0: i64,
    y1: i64,
}

/// Metres to continuous pixel coordinates (pixel `i` spans `[i, i + 1)`), matching the
/// axes: the window's edges fall on the centres of the first and last pixel.
struct Mapping {
    x0: f64,
    z1: f64,
    sx: f64,
    sz: f64,
    px0: f64,
    py0: f64,
}

impl Mapping {
    fn new(view: &View<'_>, r: PixelRect) -> Self {
        Self {
            x0: view.x.0,
            z1: view.z.1,
            sx: (r.x1 - r.x0 - 1).max(1) as f64 / (view.x.1 - view.x.0),
            sz: (r.y1 - r.y0 - 1).max(1) as f64 / (view.z.1 - view.z.0),
            px0: r.x0 as f64 + 0.5,
            py0: r.y0 as f64 + 0.5,
        }
    }

    fn px(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.px0 + (p[0] - self.x0) * self.sx,
            self.py0 + (self.z1 - p[1]) * self.sz,
        ]
    }
}

/// An RGB image buffer with drawing restricted to a rectangle.
struct Canvas<'b> {
    buf: &'b mut [u8],
    stride: usize,
    clip: PixelRect,
}

impl Canvas<'_> {
    fn index(&self, x: i64, y: i64) -> usize {
        3 * (y as usize * self.stride + x as usize)
    }

    /// Fills the pixels whose centres lie inside the polygon (even–odd, half-open edges).
    fn fill_polygon(&mut self, p: &[[f64; 2]; 4], c: [u8; 3]) {
        let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
        for q in p {
            ymin = ymin.min(q[1]);
            ymax = ymax.max(q[1]);
        }
        let r0 = ((ymin - 0.5).ceil().max(self.clip.y0 as f64)) as i64;
        let r1 = ((ymax - 0.5).ceil().min(self.clip.y1 as f64)) as i64;
        for row in r0..r1 {
            let yc = row as f64 + 0.5;
            let mut xs = [0.0_f64; 4];
            let mut n = 0;
            for k in 0..4 {
                let (a, b) = (p[k], p[(k + 1) % 4]);
                if (a[1] <= yc) != (b[1] <= yc) {
                    xs[n] = a[0] + (yc - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
                    n += 1;
                }
            }
            let xs = &mut xs[..n];
            xs.sort_unstable_by(f64::total_cmp);
            for pair in xs.chunks_exact(2) {
                let c0 = ((pair[0] - 0.5).ceil().max(self.clip.x0 as f64)) as i64;
                let c1 = ((pair[1] - 0.5).ceil().min(self.clip.x1 as f64)) as i64;
                if c1 > c0 {
                    let (i0, i1) = (self.index(c0, row), self.index(c1, row));
                    for px in self.buf[i0..i1].chunks_exact_mut(3) {
                        px.copy_from_slice(&c);
                    }
                }
            }
        }
    }

    fn blend(&mut self, x: i64, y: i64, c: [u8; 3], alpha: f64) {
        if x < self.clip.x0 || x >= self.clip.x1 || y < self.clip.y0 || y >= self.clip.y1 {
            return;
        }
        let i = self.index(x, y);
        for k in 0..3 {
            let old = f64::from(self.buf[i + k]);
            self.buf[i + k] = (old + alpha * (f64::from(c[k]) - old)).round() as u8;
        }
    }

    /// An anti-aliased one-pixel line (Wu), clipped to the rectangle first.
    fn line(&mut self, a: [f64; 2], b: [f64; 2], c: [u8; 3], alpha: f64) {
        let bounds = [
            self.clip.x0 as f64 - 1.0,
            self.clip.x1 as f64 + 1.0,
            self.clip.y0 as f64 - 1.0,
            self.clip.y1 as f64 + 1.0,
        ];
        let Some((a, b)) = clip_segment(a, b, bounds) else {
            return;
        };
        // Pixel centres at integer coordinates.
        let (mut x0, mut y0, mut x1, mut y1) = (a[0] - 0.5, a[1] - 0.5, b[0] - 0.5, b[1] - 0.5);
        let steep = (y1 - y0).abs() > (x1 - x0).abs();
        if steep {
            std::mem::swap(&mut x0, &mut y0);
            std::mem::swap(&mut x1, &mut y1);
        }
        if x0 > x1 {
            std::mem::swap(&mut x0, &mut x1);
            std::mem::swap(&mut y0, &mut y1);
        }
        let dx = x1 - x0;
        let gradient = if dx > 0.0 { (y1 - y0) / dx } else { 0.0 };
        for x in (x0.round() as i64)..=(x1.round() as i64) {
            let y = y0 + gradient * (x as f64 - x0);
            let yf = y.floor();
            let f = y - yf;
            let yi = yf as i64;
            if steep {
                self.blend(yi, x, c, alpha * (1.0 - f));
                self.blend(yi + 1, x, c, alpha * f);
            } else {
                self.blend(x, yi, c, alpha * (1.0 - f));
                self.blend(x, yi + 1, c, alpha * f);
            }
        }
    }
}

/// Liang–Barsky clipping of the segment a–b to `[xmin, xmax] × [ymin, ymax]`.
fn clip_segment(a: [f64; 2], b: [f64; 2], r: [f64; 4]) -> Option<([f64; 2], [f64; 2])> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a[0] - r[0]),
        (dx, r[1] - a[0]),
        (-dy, a[1] - r[2]),
        (dy, r[3] - a[1]),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((
        [a[0] + t0 * dx, a[1] + t0 * dy],
        [a[0] + t1 * dx, a[1] + t1 * dy],
    ))
}

/// Draws the layers' elements into the canvas, in order; returns which parts were drawn.
fn draw_layers(
    canvas: &mut Canvas<'_>,
    map: &Mapping,
    layers: &[MeshLayer<'_>],
    view: &View<'_>,
) -> [bool; 6] {
    let mut present = [false; 6];
    let mut edges: Vec<(usize, usize, f64)> = Vec::new();
    for layer in layers {
        let mesh = layer.mesh;
        let pos = |n: usize| -> [f64; 2] {
            let p = mesh.nodes[n];
            match layer.displacement {
                Some(d) => [p[0] + view.scale * d[n][0], p[1] + view.scale * d[n][1]],
                None => p,
            }
        };
        edges.clear();
        for (el, &part) in mesh.elements.iter().zip(layer.parts) {
            let pts = el.nodes.map(pos);
            let (mut x0, mut x1, mut z0, mut z1) = (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            );
            for p in &pts {
                x0 = x0.min(p[0]);
                x1 = x1.max(p[0]);
                z0 = z0.min(p[1]);
                z1 = z1.max(p[1]);
            }
            if !(x0.is_finite() && x1.is_finite() && z0.is_finite() && z1.is_finite()) {
                continue;
            }
            if x1 < view.x.0 || x0 > view.x.1 || z1 < view.z.0 || z0 > view.z.1 {
                continue;
            }
            present[part as usize] = true;
            let q = pts.map(|p| map.px(p));
            canvas.fill_polygon(&q, part_colour(part));
            let shortest = (0..4)
                .map(|k| {
                    let (a, b) = (q[k], q[(k + 1) % 4]);
                    (b[0] - a[0]).hypot(b[1] - a[1])
                })
                .fold(f64::INFINITY, f64::min);
            if shortest >= MIN_OUTLINE_PX {
                let t = ((shortest - MIN_OUTLINE_PX) / (FULL_OUTLINE_PX - MIN_OUTLINE_PX)).min(1.0);
                let alpha = EDGE_ALPHA * (0.3 + 0.7 * t);
                for k in 0..4 {
                    let (a, b) = (el.nodes[k], el.nodes[(k + 1) % 4]);
                    edges.push((a.min(b), a.max(b), alpha));
                }
            }
        }
        // Each shared edge once, as strong as its larger element wants it.
        edges.sort_unstable_by_key(|&(a, b, _)| (a, b));
        edges.dedup_by(|next, kept| {
            let same = (next.0, next.1) == (kept.0, kept.1);
            if same {
                kept.2 = kept.2.max(next.2);
            }
            same
        });
        for &(a, b, alpha) in &edges {
            canvas.line(map.px(pos(a)), map.px(pos(b)), EDGE_COLOUR, alpha);
        }
    }
    present
}

/// Draws `layers` (in order, later on top) in the window `view` into a PNG at `path`: each
/// element filled in its part's colour and, where its edges are at least 1.5 px long,
/// outlined; only elements whose bounding box meets the window are drawn. The x and z
/// scales are equal unless the height had to be clamped (then the title says so); tick
/// labels are in mm for windows narrower than 0.2 m, else in m. A legend lists the parts
/// drawn.
///
/// Errors: an empty or non-finite window, a width outside 200..=8000 px, a non-finite
/// scale, part tags or displacements that do not match the mesh, or a failure to render or
/// write the image ([`OutputError::Plot`]).
pub fn plot_mesh(
    path: &Path,
    layers: &[MeshLayer<'_>],
    view: &View<'_>,
) -> Result<(), OutputError> {
    let err = |message: String| OutputError::Plot {
        path: path.to_path_buf(),
        message,
    };
    check_view(view).map_err(err)?;
    check_layers(layers).map_err(err)?;
    ensure_font();

    let (w, h, plot_w, plot_h) = frame_size(view);
    let (unit, unit_name) = if view.x.1 - view.x.0 < 0.2 {
        (1000.0, "mm")
    } else {
        (1.0, "m")
    };
    // Ticks: the same step on both axes while the scales are equal.
    let (xs, zs) = (
        (view.x.0 * unit, view.x.1 * unit),
        (view.z.0 * unit, view.z.1 * unit),
    );
    let x_step = nice_step(xs.1 - xs.0, f64::from(plot_w) / 80.0);
    let equal = {
        let k = (f64::from(plot_h - 1) / (zs.1 - zs.0)) / (f64::from(plot_w - 1) / (xs.1 - xs.0));
        (k - 1.0).abs() < 0.005
    };
    let mut z_step = if equal {
        x_step
    } else {
        nice_step(zs.1 - zs.0, f64::from(plot_h) / 60.0)
    };
    // At least two z ticks, however low the window.
    for _ in 0..8 {
        if ticks(zs.0, zs.1, z_step).len() >= 2 {
            break;
        }
        z_step = smaller_step(z_step);
    }
    let mut img = vec![255_u8; 3 * w as usize * h as usize];

    // Frame: axes, tick labels and title.
    let rect = {
        let root = BitMapBackend::with_buffer(&mut img, (w, h)).into_drawing_area();
        let mut chart = ChartBuilder::on(&root)
            .margin_top(TITLE_BAND)
            .margin_bottom(MARGIN)
            .margin_left(MARGIN)
            .margin_right(MARGIN_RIGHT)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(
                TickAxis::new(xs.0, xs.1, x_step),
                TickAxis::new(zs.0, zs.1, z_step),
            )
            .map_err(|e| err(e.to_string()))?;
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let rect = PixelRect {
            x0: i64::from(xr.start),
            x1: i64::from(xr.end),
            y0: i64::from(yr.start),
            y1: i64::from(yr.end),
        };
        let (x_desc, z_desc) = (format!("x [{unit_name}]"), format!("z [{unit_name}]"));
        chart
            .configure_mesh()
            .disable_mesh()
            .x_label_formatter(&|v| tick_label(*v, x_step))
            .y_label_formatter(&|v| tick_label(*v, z_step))
            .x_desc(x_desc)
            .y_desc(z_desc)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(|e| err(e.to_string()))?;

        // The z scale relative to the x scale, from the plotting area actually obtained.
        let map = Mapping::new(view, rect);
        let k = map.sz / map.sx;
        let title = if k > 1.005 {
            format!("{} (z exaggerated ×{})", view.title, factor(k))
        } else if k < 0.995 {
            format!("{} (z compressed ×{})", view.title, factor(k))
        } else {
            view.title.to_string()
        };
        let style =
            TextStyle::from(("sans-serif", 24).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
        root.draw_text(&title, &style, (w as i32 / 2, 10))
            .map_err(|e| err(e.to_string()))?;
        root.present().map_err(|e| err(e.to_string()))?;
        rect
    };

    // Elements.
    let map = Mapping::new(view, rect);
    let present = {
        let mut canvas = Canvas {
            buf: &mut img,
            stride: w as usize,
            clip: rect,
        };
        draw_layers(&mut canvas, &map, layers, view)
    };

    // Legend and plot-area border on top.
    {
        let root = BitMapBackend::with_buffer(&mut img, (w, h)).into_drawing_area();
        let border =
            [(rect.x0, rect.y0), (rect.x1 - 1, rect.y1 - 1)].map(|(x, y)| (x as i32, y as i32));
        root.draw(&Rectangle::new(border, BLACK.stroke_width(1)))
            .map_err(|e| err(e.to_string()))?;
        draw_legend(&root, rect, &present).map_err(|e| err(e.to_string()))?;
        root.present().map_err(|e| err(e.to_string()))?;
    }

    let mut file = BitMapBackend::new(path, (w, h));
    file.blit_bitmap((0, 0), (w, h), &img)
        .map_err(|e| err(e.to_string()))?;
    file.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// A scale factor with two significant digits at least.
fn factor(k: f64) -> String {
    if k >= 10.0 {
        format!("{k:.0}")
    } else if k >= 1.0 {
        format!("{k:.1}")
    } else {
        format!("{k:.2}")
    }
}

/// The legend of the parts drawn: a column at the top right inside the plotting area; if
/// the area is too small for it, a row at the bottom right beside the x-axis label, or, if
/// that is too narrow as well, a row at the top right inside the plotting area; none if
/// even that does not fit.
fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    rect: PixelRect,
    present: &[bool; 6],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let parts: Vec<Part> = ALL_PARTS
        .iter()
        .copied()
        .filter(|&p| present[p as usize])
        .collect();
    if parts.is_empty() {
        return Ok(());
    }
    let style =
        TextStyle::from(("sans-serif", 16).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let mut widths = Vec::with_capacity(parts.len());
    for p in &parts {
        widths.push(root.estimate_text_size(p.name(), &style)?.0 as i32);
    }
    let (pad, row, swatch_w, swatch_h, gap, sep) = (8, 22, 26, 14, 8, 18);
    let (px0, px1, py0, py1) = (
        rect.x0 as i32,
        rect.x1 as i32,
        rect.y0 as i32,
        rect.y1 as i32,
    );
    let item_w = |t: i32| swatch_w + gap + t;
    let column_h = 2 * pad + row * (parts.len() as i32 - 1) + swatch_h + 4;
    let column_w = 2 * pad + item_w(widths.iter().copied().max().unwrap_or(0));
    let row_w = 2 * pad + widths.iter().map(|&t| item_w(t) + sep).sum::<i32>() - sep;
    let row_h = 2 * pad + swatch_h + 4;

    // Item origins (swatch left, row centre) and the box, if any.
    let (plot_w, plot_h) = (px1 - px0, py1 - py0);
    let column_fits = column_h + 20 <= plot_h && column_w + 20 <= plot_w;
    let beside_label = row_w <= plot_w / 2 - 50;
    if !column_fits && !beside_label && (row_w + 20 > plot_w || row_h + 20 > plot_h) {
        // No room: a legend would hide the mesh.
        return Ok(());
    }
    type Corners = [(i32, i32); 2];
    let (items, frame): (Vec<(i32, i32)>, Option<Corners>) = if column_fits {
        let (x0, y0) = (px1 - 10 - column_w, py0 + 10);
        let items = (0..parts.len() as i32)
            .map(|i| (x0 + pad, y0 + pad + 2 + swatch_h / 2 + row * i))
            .collect();
        (items, Some([(x0, y0), (px1 - 10, y0 + column_h)]))
    } else {
        let (x0, yc) = if beside_label {
            (px1 - row_w, py1 + X_LABEL_AREA as i32 - 11)
        } else {
            ((px1 - 10 - row_w).max(px0 + 2), py0 + 10 + row_h / 2)
        };
        let mut x = x0 + pad;
        let items = widths
            .iter()
            .map(|&t| {
                let at = (x, yc);
                x += item_w(t) + sep;
                at
            })
            .collect();
        let frame =
            (!beside_label).then_some([(x0, yc - row_h / 2), (x0 + row_w, yc - row_h / 2 + row_h)]);
        (items, frame)
    };
    if let Some(corners) = frame {
        root.draw(&Rectangle::new(corners, WHITE.mix(0.9).filled()))?;
        root.draw(&Rectangle::new(corners, BLACK.stroke_width(1)))?;
    }
    let [er, eg, eb] = EDGE_COLOUR;
    for (&p, &(x, yc)) in parts.iter().zip(&items) {
        let [r, g, b] = part_colour(p);
        let corners = [(x, yc - swatch_h / 2), (x + swatch_w, yc + swatch_h / 2)];
        root.draw(&Rectangle::new(corners, RGBColor(r, g, b).filled()))?;
        root.draw(&Rectangle::new(
            corners,
            RGBColor(er, eg, eb).stroke_width(1),
        ))?;
        root.draw_text(p.name(), &style, (x + swatch_w + gap, yc))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::plane::element::Material;

    fn steel() -> Material {
        Material {
            youngs_modulus: 210e9,
            poisson_ratio: 0.3,
            density: 7850.0,
        }
    }

    fn temp_png(tag: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!(
            "railvib_mesh_plot_{}_{}_{tag}.png",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_nanos())
                .unwrap_or(0)
        ))
    }

    fn assert_png(path: &Path) {
        let bytes = std::fs::read(path).expect("the PNG was written");
        assert!(bytes.len() > 8, "PNG is empty");
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }

    #[test]
    fn draws_meshes_and_refuses_degenerate_windows() {
        let mesh = PlaneMesh::grid(0.0, 0.0, 1.0, 4, &[(0.25, 1.0); 2], steel());
        let parts: Vec<Part> = (0..mesh.elements.len())
            .map(|e| {
                if e < 4 {
                    Part::Sleeper
                } else {
                    Part::RailMiddle
                }
            })
            .collect();
        let disp: Vec<[f64; 2]> = mesh
            .nodes
            .iter()
            .map(|p| [0.0, -1e-3 * (std::f64::consts::PI * p[0]).sin()])
            .collect();
        let view = View {
            title: "grid",
            x: (-0.1, 1.1),
            z: (-0.1, 0.6),
            width_px: 800,
            scale: 50.0,
        };

        let plain = temp_png("plain");
        let layer = MeshLayer {
            mesh: &mesh,
            parts: &parts,
            displacement: None,
        };
        plot_mesh(&plain, &[layer], &view).unwrap();
        assert_png(&plain);

        // Deflected over undeformed, an untitled zoom in mm, a flat window (z exaggerated).
        let deflected = temp_png("deflected");
        let layers = [
            MeshLayer {
                mesh: &mesh,
                parts: &parts,
                displacement: None,
            },
            MeshLayer {
                mesh: &mesh,
                parts: &parts,
                displacement: Some(&disp),
            },
        ];
        plot_mesh(&deflected, &layers, &view).unwrap();
        assert_png(&deflected);
        let zoom = View {
            title: "",
            x: (0.45, 0.55),
            z: (0.2, 0.3),
            width_px: 400,
            scale: 1.0,
        };
        plot_mesh(&deflected, &layers[1..], &zoom).unwrap();
        assert_png(&deflected);
        let flat = View {
            title: "flat",
            x: (-10.0, 10.0),
            z: (-0.1, 0.6),
            ..zoom
        };
        plot_mesh(&deflected, &layers, &flat).unwrap();
        assert_png(&deflected);

        // An empty mesh draws the frame only.
        let empty = PlaneMesh::default();
        let none = MeshLayer {
            mesh: &empty,
            parts: &[],
            displacement: None,
        };
        plot_mesh(&deflected, &[none], &view).unwrap();
        assert_png(&deflected);

        let bad = temp_png("bad");
        let degenerate = View {
            x: (1.0, 1.0),
            ..view
        };
        let e = plot_mesh(&bad, &layers, &degenerate).unwrap_err();
        assert!(e.to_string().contains("x.0"), "{e}");
        let reversed = View {
            z: (0.5, 0.0),
            ..view
        };
        assert!(plot_mesh(&bad, &layers, &reversed).is_err());
        let short = MeshLayer {
            mesh: &mesh,
            parts: &parts[1..],
            displacement: None,
        };
        assert!(plot_mesh(&bad, &[short], &view).is_err());
        assert!(!bad.exists());

        for p in [&plain, &deflected] {
            std::fs::remove_file(p).unwrap();
        }
    }
}
