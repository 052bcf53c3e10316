//! railvib's version of each figure of the study, drawn into `DIR/figures/` from the parts'
//! folders: overlays where the study compares models, copies of the pictures the commands
//! already draw (meshes, deflection shapes, contact pressure).

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::config::RunConfig;
use crate::output::compare::{read_csv, RunData};
use crate::output::plot::{line_plot, line_plot_log_y, PlotSpec, Series};
use crate::output::OutputError;

/// One image of the report.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Path relative to the study folder (`figures/<name>.png`).
    pub file: String,
    /// What it shows.
    pub caption: String,
}

/// Where the figures go: `DIR/figures/`.
pub struct Canvas {
    dir: PathBuf,
}

impl Canvas {
    /// `out/figures`, created.
    pub fn new(out: &Path) -> Result<Self, OutputError> {
        let dir = out.join("figures");
        std::fs::create_dir_all(&dir).map_err(|e| OutputError::Io {
            path: dir.clone(),
            source: e,
        })?;
        Ok(Self { dir })
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    fn figure(name: &str, caption: impl Into<String>) -> Figure {
        Figure {
            file: format!("figures/{name}"),
            caption: caption.into(),
        }
    }

    /// Copies `src` (a picture a command drew) to `figures/<name>`.
    pub fn copy(&self, src: &Path, name: &str, caption: &str) -> Option<Figure> {
        std::fs::copy(src, self.path(name)).ok()?;
        Some(Self::figure(name, caption))
    }

    /// A schematic of a beam model drawn from its config (Figs. 1 and 2).
    pub fn schematic(
        &self,
        name: &str,
        model: super::schematic::Model,
        cfg: &RunConfig,
        caption: &str,
    ) -> Result<Figure, OutputError> {
        super::schematic::draw(&self.path(name), model, cfg)?;
        Ok(Self::figure(name, caption))
    }

    /// Wheel speed against time for each config (Fig. 3).
    pub fn speed(&self, name: &str, cfgs: &[(&str, &RunConfig)]) -> Result<Figure, OutputError> {
        let series: Vec<Series<'_>> = cfgs
            .iter()
            .map(|(label, c)| {
                let m = crate::config::motion::Motion::from_config(&c.motion, 0.0);
                let n = 600;
                Series {
                    label,
                    points: (0..=n)
                        .map(|i| {
                            let t = c.motion.end_time * i as f64 / n as f64;
                            (t, m.velocity(t))
                        })
                        .collect(),
                }
            })
            .collect();
        line_plot(
            &self.path(name),
            &PlotSpec {
                title: "wheel speed against time",
                x_label: "time [s]",
                y_label: "speed [m/s]",
            },
            &series,
        )?;
        Ok(Self::figure(name, "wheel speed against time"))
    }

    /// Contact force (kN), its spectrum (log) or the wheel displacement (mm) of the given
    /// wheels of runs over each run's analysis window, on one plot.
    pub fn runs(
        &self,
        name: &str,
        what: RunSignal,
        runs: &[(String, &RunData, usize)],
        caption: &str,
    ) -> Result<Figure, OutputError> {
        let series: Vec<Series<'_>> = runs
            .iter()
            .map(|(label, r, w)| {
                let [w0, w1] = window(r);
                let points = match what {
                    RunSignal::Force | RunSignal::WheelZ => {
                        let (y, k) = match what {
                            RunSignal::Force => (&r.wheels[*w].force, 1e-3),
                            _ => (&r.wheels[*w].wheel_z, 1e3),
                        };
                        r.time
                            .iter()
                            .zip(y)
                            .filter(|(t, _)| **t >= w0 && **t < w1)
                            .map(|(t, v)| (*t, v * k))
                            .collect()
                    }
                    RunSignal::Spectrum => r
                        .frequency
                        .iter()
                        .copied()
                        .zip(r.amplitude[*w].iter().copied())
                        .skip(1)
                        .filter(|(f, _)| *f <= 2000.0)
                        .collect(),
                };
                Series { label, points }
            })
            .collect();
        let (title, x, y) = match what {
            RunSignal::Force => ("contact force over t₁–t₂", "time [s]", "contact force [kN]"),
            RunSignal::WheelZ => ("wheel displacement over t₁–t₂", "time [s]", "wheel z [mm]"),
            RunSignal::Spectrum => (
                "contact force spectrum over t₁–t₂",
                "frequency [Hz]",
                "amplitude [N]",
            ),
        };
        let spec = PlotSpec {
            title,
            x_label: x,
            y_label: y,
        };
        match what {
            RunSignal::Spectrum => line_plot_log_y(&self.path(name), &spec, &series)?,
            _ => line_plot(&self.path(name), &spec, &series)?,
        }
        Ok(Self::figure(name, caption))
    }

    /// Re of the rail acceleration under the sweep's force, receptance case `case`, of each
    /// receptance folder, up to `fmax` [Hz] (Figs. 13, 18).
    pub fn accelerance(
        &self,
        name: &str,
        case: &str,
        folders: &[(&str, &Path)],
        fmax: f64,
        caption: &str,
    ) -> Result<Figure, OutputError> {
        let mut series = Vec::new();
        for (label, dir) in folders {
            let p = dir.join(format!("receptance_{case}.csv"));
            let (h, c) = read_csv(&p)?;
            let col = |n: &str| {
                h.iter()
                    .position(|x| x == n)
                    .ok_or_else(|| OutputError::Read {
                        path: p.clone(),
                        message: format!("no column `{n}`"),
                    })
            };
            let (f, a) = (col("frequency [Hz]")?, col("acceleration_re [m/s^2]")?);
            series.push(Series {
                label,
                points: c[f]
                    .iter()
                    .copied()
                    .zip(c[a].iter().copied())
                    .filter(|(x, _)| *x <= fmax)
                    .collect(),
            });
        }
        let title = format!("rail acceleration at the load point, Re, case `{case}` (100 kN)");
        line_plot(
            &self.path(name),
            &PlotSpec {
                title: &title,
                x_label: "frequency [Hz]",
                y_label: "Re acceleration [m/s²]",
            },
            &series,
        )?;
        Ok(Self::figure(name, caption))
    }

    /// The ladder-shaped sections of the plane model: the rail's head, web and foot bands
    /// and the wheel's rim, web and hub, drawn as their widths over height (Fig. 6).
    pub fn sections(&self, name: &str, cfg: &RunConfig) -> Result<Figure, OutputError> {
        let path = self.path(name);
        let err = |e: String| OutputError::Plot {
            path: path.clone(),
            message: e,
        };
        crate::output::plot::ensure_font();
        let p = &cfg.track.plane;
        let w = &p.wheel;
        // Rail bands from the running surface down: (height, width).
        let rail = [
            ("head", p.head_height, p.head_width),
            ("web", p.web_height, p.web_width),
            ("foot", p.foot_height, p.foot_width),
        ];
        let wheel = [
            ("rim", w.rim_depth, w.rim_thickness),
            (
                "web",
                w.radius - w.rim_depth - w.hub_radius,
                w.web_thickness,
            ),
            ("hub", w.hub_radius - w.axle_radius, w.hub_thickness),
        ];
        let root = BitMapBackend::new(&path, (1200, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let (left, right) = root.split_horizontally(600);
        for (area, bands, title, top) in [
            (&left, &rail[..], "rail: bands (width × height)", 0.0),
            (
                &right,
                &wheel[..],
                "wheel: bands from the tread inwards",
                0.0,
            ),
        ] {
            let depth: f64 = bands.iter().map(|b| b.1).sum();
            let half = bands.iter().map(|b| b.2).fold(0.0, f64::max) * 0.5;
            let span = depth.max(2.0 * half) * 1e3 * 1.1;
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 22))
                .margin(20)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(-span / 2.0..span / 2.0, -span * 1.02..span * 0.08)
                .map_err(|e| err(e.to_string()))?;
            chart
                .configure_mesh()
                .x_desc("width [mm]")
                .y_desc("depth [mm]")
                .label_style(("sans-serif", 15))
                .draw()
                .map_err(|e| err(e.to_string()))?;
            let mut z = top;
            for (label, h, wd) in bands {
                let (x0, x1) = (-wd * 0.5e3, wd * 0.5e3);
                let (z0, z1) = (-(z + h) * 1e3, -z * 1e3);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, z0), (x1, z1)],
                        RGBColor(120, 140, 200).filled(),
                    )))
                    .map_err(|e| err(e.to_string()))?;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, z0), (x1, z1)],
                        BLACK.stroke_width(1),
                    )))
                    .map_err(|e| err(e.to_string()))?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{label}: {:.1} × {:.1} mm", wd * 1e3, h * 1e3),
                        (x1 + 2.0, 0.5 * (z0 + z1)),
                        ("sans-serif", 15),
                    )))
                    .map_err(|e| err(e.to_string()))?;
                z += h;
            }
        }
        root.present().map_err(|e| err(e.to_string()))?;
        Ok(Self::figure(
            name,
            "the plane model's sections: band widths over depth (the out-of-plane thickness of each band)",
        ))
    }
}

/// Which signal of a run [`Canvas::runs`] draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunSignal {
    /// Contact force [kN].
    Force,
    /// Contact-force amplitude spectrum [N].
    Spectrum,
    /// Wheel displacement [mm].
    WheelZ,
}

/// A run's analysis window [s] from its summary.
pub fn window(r: &RunData) -> [f64; 2] {
    let w = &r.summary["analysis_window"];
    match (w[0].as_f64(), w[1].as_f64()) {
        (Some(a), Some(b)) => [a, b],
        _ => [f64::NEG_INFINITY, f64::INFINITY],
    }
}

/// The deflection-shape picture of a receptance folder nearest to `f` [Hz] for `case`
/// (`shape_<case>_<f>Hz_mesh.png` for the plane, `shape_<case>_<f>Hz.png` for the beam), with
/// its frequency.
pub fn nearest_shape(dir: &Path, case: &str, f: f64) -> Option<(PathBuf, f64)> {
    let prefix = format!("shape_{case}_");
    let mut best: Option<(PathBuf, f64)> = None;
    for e in std::fs::read_dir(dir).ok()?.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        let Some(rest) = name.strip_prefix(&prefix) else {
            continue;
        };
        let Some((num, tail)) = rest.split_once("Hz") else {
            continue;
        };
        if tail != ".png" && tail != "_mesh.png" {
            continue;
        }
        // Prefer the mesh picture where there is one.
        if tail == ".png" && dir.join(format!("{prefix}{num}Hz_mesh.png")).exists() {
            continue;
        }
        let Ok(fs) = num.parse::<f64>() else {
            continue;
        };
        if best
            .as_ref()
            .is_none_or(|b| (fs - f).abs() < (b.1 - f).abs())
        {
            best = Some((e.path(), fs));
        }
    }
    best
}
