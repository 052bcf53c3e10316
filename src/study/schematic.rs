//! Schematics of the two beam models (the study's Figs. 1 and 2), drawn from a part's config:
//! the rail on its discrete supports (pad, sleeper, ballast), the Hertz spring and the vehicle,
//! with the config's values written beside each element.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::config::RunConfig;
use crate::output::OutputError;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Which beam model a schematic shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// The stationary-load model: the wheel stands still over one span, the rail's response
    /// taken at `stationary_points` positions of the span (Fig. 1).
    Stationary,
    /// The moving-force model: the contact force moves with the wheel along the rail on its
    /// supports, with the primary suspension and the car body (Fig. 2).
    Moving,
}

const W: i32 = 1300;
const H: i32 = 760;
const RAIL_Y: i32 = 430;
const SLEEPER_Y: i32 = 540;
const GROUND_Y: i32 = 660;

struct Pen<'a, 'b> {
    area: &'b Area<'a>,
    path: &'b Path,
}

impl Pen<'_, '_> {
    fn err(&self, e: impl std::fmt::Display) -> OutputError {
        OutputError::Plot {
            path: self.path.to_path_buf(),
            message: e.to_string(),
        }
    }

    fn line(&self, pts: Vec<(i32, i32)>, style: ShapeStyle) -> Result<(), OutputError> {
        self.area
            .draw(&PathElement::new(pts, style))
            .map_err(|e| self.err(e))
    }

    fn rect(&self, a: (i32, i32), b: (i32, i32), fill: RGBColor) -> Result<(), OutputError> {
        self.area
            .draw(&Rectangle::new([a, b], fill.filled()))
            .map_err(|e| self.err(e))?;
        self.area
            .draw(&Rectangle::new([a, b], BLACK.stroke_width(2)))
            .map_err(|e| self.err(e))
    }

    fn text(&self, s: &str, at: (i32, i32), size: u32) -> Result<(), OutputError> {
        self.area
            .draw(&Text::new(s.to_string(), at, ("sans-serif", size)))
            .map_err(|e| self.err(e))
    }

    /// Lines of 15 px text, 18 px apart, the first at `at`.
    fn lines(&self, lines: &[String], at: (i32, i32)) -> Result<(), OutputError> {
        for (k, line) in lines.iter().enumerate() {
            self.text(line, (at.0, at.1 + 18 * k as i32), 15)?;
        }
        Ok(())
    }

    /// A vertical zig-zag spring from `top` down to `bottom` at x.
    fn spring(&self, x: i32, top: i32, bottom: i32) -> Result<(), OutputError> {
        let len = bottom - top;
        let lead = len / 6;
        let zig = 6;
        let mut pts = vec![(x, top), (x, top + lead)];
        let step = (len - 2 * lead) as f64 / (2 * zig) as f64;
        for k in 1..2 * zig {
            let dx = if k % 2 == 1 { 9 } else { -9 };
            pts.push((x + dx, top + lead + (k as f64 * step) as i32));
        }
        pts.push((x, bottom - lead));
        pts.push((x, bottom));
        self.line(pts, BLACK.stroke_width(2))
    }

    /// A vertical dashpot from `top` down to `bottom` at x.
    fn damper(&self, x: i32, top: i32, bottom: i32) -> Result<(), OutputError> {
        let mid = (top + bottom) / 2;
        let s = BLACK.stroke_width(2);
        self.line(vec![(x, top), (x, mid + 4)], s)?;
        self.line(vec![(x - 9, mid + 4), (x + 9, mid + 4)], s)?;
        self.line(
            vec![
                (x - 12, mid - 8),
                (x - 12, mid + 12),
                (x + 12, mid + 12),
                (x + 12, mid - 8),
            ],
            s,
        )?;
        self.line(vec![(x, mid + 12), (x, bottom)], s)
    }

    /// A spring and a dashpot side by side between two levels, centred on x.
    fn kelvin(&self, x: i32, top: i32, bottom: i32) -> Result<(), OutputError> {
        let s = BLACK.stroke_width(2);
        self.line(vec![(x - 14, top), (x + 14, top)], s)?;
        self.line(vec![(x - 14, bottom), (x + 14, bottom)], s)?;
        self.spring(x - 14, top, bottom)?;
        self.damper(x + 14, top, bottom)
    }

    fn ground(&self, x0: i32, x1: i32) -> Result<(), OutputError> {
        self.line(vec![(x0, GROUND_Y), (x1, GROUND_Y)], BLACK.stroke_width(2))?;
        let mut x = x0;
        while x < x1 {
            self.line(
                vec![(x, GROUND_Y), (x - 10, GROUND_Y + 12)],
                BLACK.stroke_width(1),
            )?;
            x += 16;
        }
        Ok(())
    }

    fn arrow_down(&self, x: i32, top: i32, bottom: i32) -> Result<(), OutputError> {
        let s = BLACK.stroke_width(3);
        self.line(vec![(x, top), (x, bottom)], s)?;
        self.line(
            vec![(x - 8, bottom - 14), (x, bottom), (x + 8, bottom - 14)],
            s,
        )
    }

    fn arrow_right(&self, x0: i32, x1: i32, y: i32) -> Result<(), OutputError> {
        let s = RGBColor(180, 40, 40).stroke_width(3);
        self.line(vec![(x0, y), (x1, y)], s)?;
        self.line(vec![(x1 - 14, y - 8), (x1, y), (x1 - 14, y + 8)], s)
    }
}

/// Draws the schematic of `model` with the values of `cfg` to `path` (a 1300 × 760 PNG).
pub fn draw(path: &Path, model: Model, cfg: &RunConfig) -> Result<(), OutputError> {
    crate::output::plot::ensure_font();
    let area = BitMapBackend::new(path, (W as u32, H as u32)).into_drawing_area();
    let pen = Pen { area: &area, path };
    area.fill(&WHITE).map_err(|e| pen.err(e))?;
    let s = &cfg.track.support;
    let r = &cfg.track.rail;
    let v = &cfg.vehicle;
    let steel = RGBColor(150, 160, 185);
    let wood = RGBColor(200, 170, 120);

    // The rail over the visible bays, with a break for the bays not drawn.
    let bays_shown = 6;
    let (x0, x1) = (90, W - 90);
    let bay = (x1 - x0) / bays_shown;
    pen.rect((x0 - 30, RAIL_Y - 10), (x1 + 30, RAIL_Y + 10), steel)?;
    for k in 0..=bays_shown {
        let x = x0 + k * bay;
        pen.kelvin(x, RAIL_Y + 10, SLEEPER_Y - 14)?;
        pen.rect((x - 34, SLEEPER_Y - 14), (x + 34, SLEEPER_Y + 14), wood)?;
        pen.kelvin(x, SLEEPER_Y + 14, GROUND_Y)?;
    }
    pen.ground(x0 - 50, x1 + 50)?;
    let total = s.bays;
    let title = match model {
        Model::Stationary => format!(
            "stationary-load beam model: the wheel stands over one span; the rail's response at {} points of the span",
            cfg.contact.stationary_points
        ),
        Model::Moving => format!(
            "moving-force beam model: the contact force moves with the wheel over {total} bays of rail"
        ),
    };
    pen.text(&title, (30, 20), 22)?;
    pen.text(
        &format!(
            "Timoshenko rail: E = {:.3e} Pa, G = {:.4e} Pa, ρ = {} kg/m³, A = {:.4e} m², I = {:.4e} m⁴, κ = {}",
            r.youngs_modulus, r.shear_modulus, r.density, r.area, r.second_moment, r.shear_coefficient
        ),
        (30, 52),
        17,
    )?;
    // Element values in the first bay, between its two supports.
    let lx = x0 + 32;
    pen.lines(
        &[
            "pad".to_string(),
            format!("{:.3e} N/m", s.pad_stiffness),
            format!("{:.3e} N·s/m", s.pad_damping),
        ],
        (lx, RAIL_Y + 24),
    )?;
    pen.text(
        &format!("sleeper {} kg", s.sleeper_mass),
        (lx + 8, SLEEPER_Y - 8),
        15,
    )?;
    pen.lines(
        &[
            "ballast".to_string(),
            format!("{:.3e} N/m", s.ballast_stiffness),
            format!("{:.3e} N·s/m", s.ballast_damping),
        ],
        (lx, SLEEPER_Y + 34),
    )?;
    pen.text(
        &format!("sleeper spacing d = {} m", s.sleeper_spacing),
        (x1 - 250, GROUND_Y + 30),
        16,
    )?;
    pen.text(
        &format!(
            "{total} bays, {} m of rail (6 drawn)",
            s.sleeper_spacing * total as f64
        ),
        (x0 - 40, GROUND_Y + 30),
        16,
    )?;

    // The wheel over the third bay, the Hertz spring between wheel and rail.
    let xw = x0 + 2 * bay + bay / 3;
    let wheel_r = 70;
    let wy = RAIL_Y - 60 - wheel_r;
    pen.line(
        vec![(xw, RAIL_Y - 10), (xw, RAIL_Y - 18)],
        BLACK.stroke_width(2),
    )?;
    pen.spring(xw, RAIL_Y - 60, RAIL_Y - 18)?;
    pen.text(
        &format!(
            "Hertz spring, C_H = {:.3e} N/m^1.5",
            cfg.contact.hertz_constant
        ),
        (xw + 24, RAIL_Y - 50),
        16,
    )?;
    area.draw(&Circle::new((xw, wy), wheel_r, steel.filled()))
        .map_err(|e| pen.err(e))?;
    area.draw(&Circle::new((xw, wy), wheel_r, BLACK.stroke_width(2)))
        .map_err(|e| pen.err(e))?;
    pen.text(&format!("M_w = {} kg", v.wheel_mass), (xw - 52, wy - 8), 17)?;
    match model {
        Model::Stationary => {
            // The span under the wheel, its load points.
            let n = cfg.contact.stationary_points.max(1) as i32;
            let (sx0, sx1) = (x0 + 2 * bay, x0 + 3 * bay);
            for k in 0..n {
                let x = sx0 + k * (sx1 - sx0) / n;
                area.draw(&Polygon::new(
                    vec![(x, RAIL_Y - 11), (x - 6, RAIL_Y - 24), (x + 6, RAIL_Y - 24)],
                    RGBColor(180, 40, 40).filled(),
                ))
                .map_err(|e| pen.err(e))?;
            }
            pen.text(
                &format!("{n} fixed load points in the span (▼);"),
                (x0 - 20, RAIL_Y - 82),
                16,
            )?;
            pen.text(
                "the rail's response interpolated at the wheel",
                (x0 - 20, RAIL_Y - 62),
                16,
            )?;
            pen.arrow_down(xw, wy - wheel_r - 90, wy - wheel_r - 4)?;
            pen.text(
                &format!("W = {} N on the wheel (railvib: the car body and primary suspension of the moving model)", v.dead_force()),
                (xw + 20, wy - wheel_r - 80),
                16,
            )?;
        }
        Model::Moving => {
            // The primary suspension and the car body above the wheel.
            let body_y = wy - wheel_r - 90;
            pen.kelvin(xw, body_y + 30, wy - wheel_r)?;
            pen.text(
                &format!(
                    "primary: {:.3e} N/m, {:.3e} N·s/m",
                    v.primary_stiffness, v.primary_damping
                ),
                (xw + 30, body_y + 45),
                16,
            )?;
            pen.rect(
                (xw - 110, body_y - 20),
                (xw + 110, body_y + 30),
                RGBColor(170, 190, 170),
            )?;
            pen.text(
                &format!("M_c = {} kg", v.sprung_mass()),
                (xw - 60, body_y - 5),
                17,
            )?;
            pen.arrow_down(xw - 160, body_y - 40, body_y + 4)?;
            pen.text(
                &format!("W = {} N", v.dead_force()),
                (xw - 290, body_y - 30),
                16,
            )?;
            pen.arrow_right(xw + 130, xw + 300, wy)?;
            pen.text(
                &format!(
                    "V, to {} m/s: the force moves with the wheel",
                    cfg.motion.speed
                ),
                (xw + 130, wy + 12),
                16,
            )?;
        }
    }
    area.present().map_err(|e| pen.err(e))
}
