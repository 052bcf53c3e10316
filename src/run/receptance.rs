//! `railvib receptance`: the frequency-domain response of the track (beam or plane model) to a
//! harmonic point force — receptance, mobility and accelerance at the loading point and at listed points, for
//! the track alone, with the wheel mass attached, and with the wheel on the linearised Hertz
//! spring — plus deflection shapes, a summary of peaks, and plots.

use std::path::Path;
use std::time::Instant;

use rustfft::num_complex::Complex64 as C;
use serde::Serialize;

use crate::config::{ReceptanceCase, RunConfig};
use crate::contact::Hertz;
use crate::error::{OutputError, RunError};
use crate::output::plot::{line_plot, PlotSpec, Series};
use crate::output::run_folder::RunFolder;
use crate::track::beam::harmonic::{wheel_stiffness, HarmonicSolver};
use crate::track::beam::BeamTrack;

/// The response of one case over the sweep.
#[derive(Debug, Clone)]
pub struct CaseSweep {
    /// Case.
    pub case: ReceptanceCase,
    /// Attached dynamic stiffness model: wheel mass [kg] and contact spring [N/m] if any.
    pub wheel: Option<(f64, Option<f64>)>,
    /// Receptance at the loading point per frequency [m/N].
    pub alpha: Vec<C>,
    /// Receptance at each listed response point per frequency [m/N].
    pub points: Vec<Vec<C>>,
}

/// A whole sweep.
pub struct Sweep {
    /// Frequencies [Hz].
    pub frequencies: Vec<f64>,
    /// Loading point [m].
    pub load_x: f64,
    /// Cases in config order.
    pub cases: Vec<CaseSweep>,
    /// Wall time of the sweep [s].
    pub wall_time: f64,
    /// The track that was solved.
    pub model: SweptModel,
}

/// The track model of a sweep.
pub enum SweptModel {
    /// Beam track.
    Beam(BeamTrack),
    /// Plane track, prepared for harmonic solves.
    Plane(Box<crate::track::plane::harmonic::PlaneHarmonic>),
}

impl SweptModel {
    /// Nodes of the model.
    pub fn nodes(&self) -> usize {
        match self {
            SweptModel::Beam(t) => t.n_nodes(),
            SweptModel::Plane(p) => p.track.mesh.nodes.len(),
        }
    }
}

/// A local extremum of a curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Extremum {
    /// Frequency [Hz].
    pub frequency: f64,
    /// Value (acceleration under the configured force) [m/s²].
    pub value: f64,
}

/// Peaks and troughs of one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseSummary {
    /// Case tag.
    pub case: String,
    /// Local maxima of |acceleration| under the configured force.
    pub magnitude_peaks: Vec<Extremum>,
    /// Local minima of |acceleration|.
    pub magnitude_troughs: Vec<Extremum>,
    /// Local maxima of Re(acceleration).
    pub real_maxima: Vec<Extremum>,
    /// Local minima of Re(acceleration).
    pub real_minima: Vec<Extremum>,
    /// Receptance at the lowest frequency [m/N] (the static compliance at 0 Hz).
    pub receptance_at_lowest_frequency: f64,
}

/// `summary.json` of a receptance run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReceptanceSummary {
    /// Case name.
    pub case: String,
    /// Loading point [m].
    pub load_x: f64,
    /// Amplitude of the harmonic force [N].
    pub force_amplitude: f64,
    /// Frequencies solved.
    pub frequencies: usize,
    /// Rail nodes.
    pub nodes: usize,
    /// Wall time of the sweep [s].
    pub wall_time: f64,
    /// Per case.
    pub cases: Vec<CaseSummary>,
}

/// The attached wheel of a case: mass [kg] and contact spring [N/m] if any.
pub(crate) fn wheel_of(cfg: &RunConfig, case: ReceptanceCase) -> Option<(f64, Option<f64>)> {
    let m = cfg.vehicle.wheel_mass;
    match case {
        ReceptanceCase::Track => None,
        ReceptanceCase::WheelMass => Some((m, None)),
        ReceptanceCase::Hertz => {
            let load = crate::coupling::vehicle_node::build_vehicle(cfg).static_wheel_loads()[0];
            let h = Hertz {
                constant: cfg.contact.hertz_constant,
            };
            Some((m, Some(h.stiffness(h.penetration(load)))))
        }
    }
}

/// Dynamic stiffness [N/m] of the attached wheel of a case at ω [rad/s].
pub(crate) fn attached(wheel: Option<(f64, Option<f64>)>, omega: f64) -> C {
    match wheel {
        None => C::new(0.0, 0.0),
        Some((m, k)) => wheel_stiffness(omega, m, k),
    }
}

/// Frequencies of a configuration [Hz].
pub fn frequencies(cfg: &RunConfig) -> Vec<f64> {
    let r = &cfg.receptance;
    let n = ((r.frequency_max - r.frequency_min) / r.frequency_step + 1e-9).floor() as usize;
    (0..=n)
        .map(|k| r.frequency_min + k as f64 * r.frequency_step)
        .collect()
}

/// Runs the sweep of every configured case, over both halves of the frequencies in parallel.
pub fn sweep(cfg: &RunConfig) -> Result<Sweep, RunError> {
    sweep_with(cfg, &(), &std::sync::atomic::AtomicBool::new(false))
}

/// [`sweep`] reporting solved frequencies to `progress` and stopping with an error when
/// `interrupt` is raised.
pub fn sweep_with(
    cfg: &RunConfig,
    progress: &(dyn crate::run::Progress + Sync),
    interrupt: &std::sync::atomic::AtomicBool,
) -> Result<Sweep, RunError> {
    cfg.validate()?;
    if cfg.track.model == crate::config::TrackModelKind::Plane {
        return crate::run::plane_receptance::sweep(cfg, progress, interrupt);
    }
    let track = BeamTrack::from_run_config(cfg)?;
    let freqs = frequencies(cfg);
    let load_x = cfg.receptance_load_x();
    let mut load = Vec::new();
    track.contact_weights_into(load_x, 0.0, &mut load);
    let mut points_w = Vec::new();
    for &x in &cfg.receptance.response_points {
        let mut w = Vec::new();
        track.contact_weights_into(x, 0.0, &mut w);
        points_w.push(w);
    }
    let t0 = Instant::now();
    let threads = cfg.integration.threads.clamp(1, 8);
    let mut cases = Vec::new();
    for &case in &cfg.receptance.cases {
        let wheel = wheel_of(cfg, case);
        let chunk = freqs.len().div_ceil(threads);
        let parts: Vec<(Vec<C>, Vec<Vec<C>>)> = std::thread::scope(|s| {
            let handles: Vec<_> = freqs
                .chunks(chunk.max(1))
                .map(|fs| {
                    let (track, load, points_w) = (&track, &load, &points_w);
                    s.spawn(move || {
                        let mut solver = HarmonicSolver::new(track);
                        let mut alpha = Vec::with_capacity(fs.len());
                        let mut pts = vec![Vec::with_capacity(fs.len()); points_w.len()];
                        for &f in fs {
                            let omega = 2.0 * std::f64::consts::PI * f;
                            solver.solve(omega, load, attached(wheel, omega));
                            alpha.push(solver.displacement(load));
                            for (j, w) in points_w.iter().enumerate() {
                                pts[j].push(solver.displacement(w));
                            }
                        }
                        (alpha, pts)
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("a sweep thread panicked"))
                .collect()
        });
        let mut alpha = Vec::with_capacity(freqs.len());
        let mut points = vec![Vec::with_capacity(freqs.len()); points_w.len()];
        for (a, p) in parts {
            alpha.extend(a);
            for (j, v) in p.into_iter().enumerate() {
                points[j].extend(v);
            }
        }
        cases.push(CaseSweep {
            case,
            wheel,
            alpha,
            points,
        });
    }
    Ok(Sweep {
        frequencies: freqs,
        load_x,
        cases,
        wall_time: t0.elapsed().as_secs_f64(),
        model: SweptModel::Beam(track),
    })
}

/// Local extrema of `y` over `x` (interior points; plateaus count once).
fn extrema(x: &[f64], y: &[f64], maxima: bool) -> Vec<Extremum> {
    let mut out = Vec::new();
    for k in 1..y.len().saturating_sub(1) {
        let (a, b, c) = (y[k - 1], y[k], y[k + 1]);
        let hit = if maxima {
            b > a && b >= c
        } else {
            b < a && b <= c
        };
        if hit {
            out.push(Extremum {
                frequency: x[k],
                value: b,
            });
        }
    }
    out
}

impl Sweep {
    /// Acceleration under the force `f0` per frequency for case `k` [m/s²].
    pub fn acceleration(&self, k: usize, f0: f64) -> Vec<C> {
        self.frequencies
            .iter()
            .zip(&self.cases[k].alpha)
            .map(|(&f, &a)| {
                let w = 2.0 * std::f64::consts::PI * f;
                a * (-w * w * f0)
            })
            .collect()
    }

    /// Summary figures.
    pub fn summary(&self, cfg: &RunConfig, nodes: usize) -> ReceptanceSummary {
        let f0 = cfg.receptance.force_amplitude;
        let cases = (0..self.cases.len())
            .map(|k| {
                let acc = self.acceleration(k, f0);
                let mag: Vec<f64> = acc.iter().map(|a| a.norm()).collect();
                let re: Vec<f64> = acc.iter().map(|a| a.re).collect();
                CaseSummary {
                    case: self.cases[k].case.tag().into(),
                    magnitude_peaks: extrema(&self.frequencies, &mag, true),
                    magnitude_troughs: extrema(&self.frequencies, &mag, false),
                    real_maxima: extrema(&self.frequencies, &re, true),
                    real_minima: extrema(&self.frequencies, &re, false),
                    receptance_at_lowest_frequency: self.cases[k].alpha[0].re,
                }
            })
            .collect();
        ReceptanceSummary {
            case: cfg.name.clone(),
            load_x: self.load_x,
            force_amplitude: f0,
            frequencies: self.frequencies.len(),
            nodes,
            wall_time: self.wall_time,
            cases,
        }
    }
}

fn polar(z: C) -> (f64, f64, f64, f64) {
    (z.re, z.im, z.norm(), z.arg().to_degrees())
}

/// Writes the CSVs, deflection shapes, plots and `summary.json` of a sweep into `dir`.
pub fn write(cfg: &RunConfig, sw: &Sweep, dir: &Path) -> Result<ReceptanceSummary, RunError> {
    let folder = RunFolder::create(dir)?;
    folder.write("config.toml", cfg.to_toml().as_bytes())?;
    let f0 = cfg.receptance.force_amplitude;
    for (k, cs) in sw.cases.iter().enumerate() {
        let tag = cs.case.tag();
        let acc = sw.acceleration(k, f0);
        folder.write_with(&format!("receptance_{tag}.csv"), |w| {
            write!(
                w,
                "frequency [Hz],receptance_re [m/N],receptance_im [m/N],receptance_abs [m/N],receptance_phase [deg],\
mobility_re [m/(N s)],mobility_im [m/(N s)],mobility_abs [m/(N s)],mobility_phase [deg],\
accelerance_re [m/(N s^2)],accelerance_im [m/(N s^2)],accelerance_abs [m/(N s^2)],accelerance_phase [deg],\
acceleration_re [m/s^2],acceleration_im [m/s^2],acceleration_abs [m/s^2]"
            )?;
            for x in &cfg.receptance.response_points {
                write!(w, ",receptance_re_x{x} [m/N],receptance_im_x{x} [m/N],receptance_abs_x{x} [m/N]")?;
            }
            writeln!(w)?;
            for (i, &f) in sw.frequencies.iter().enumerate() {
                let om = 2.0 * std::f64::consts::PI * f;
                let a = cs.alpha[i];
                let y = a * C::new(0.0, om);
                let acc_n = a * (-om * om);
                let (r1, r2, r3, r4) = polar(a);
                let (m1, m2, m3, m4) = polar(y);
                let (a1, a2, a3, a4) = polar(acc_n);
                write!(
                    w,
                    "{f:.6},{r1:.9e},{r2:.9e},{r3:.9e},{r4:.6},{m1:.9e},{m2:.9e},{m3:.9e},{m4:.6},{a1:.9e},{a2:.9e},{a3:.9e},{a4:.6},{:.9e},{:.9e},{:.9e}",
                    acc[i].re,
                    acc[i].im,
                    acc[i].norm()
                )?;
                for p in &cs.points {
                    write!(w, ",{:.9e},{:.9e},{:.9e}", p[i].re, p[i].im, p[i].norm())?;
                }
                writeln!(w)?;
            }
            Ok(())
        })?;
        let plot = |name: &str, fmax: f64| -> Result<(), OutputError> {
            let pick = |g: &dyn Fn(C) -> f64| -> Vec<(f64, f64)> {
                sw.frequencies
                    .iter()
                    .zip(&acc)
                    .filter(|(f, _)| **f <= fmax)
                    .map(|(&f, &a)| (f, g(a)))
                    .collect()
            };
            let title = format!(
                "{} — rail acceleration at x = {:.4} m under {:.0} kN ({tag})",
                cfg.name,
                sw.load_x,
                f0 * 1e-3
            );
            line_plot(
                &folder.path(name),
                &PlotSpec {
                    title: &title,
                    x_label: "frequency [Hz]",
                    y_label: "acceleration [m/s²]",
                },
                &[
                    Series {
                        label: "Re",
                        points: pick(&|a| a.re),
                    },
                    Series {
                        label: "magnitude",
                        points: pick(&|a| a.norm()),
                    },
                ],
            )
        };
        plot(&format!("acceleration_{tag}.png"), f64::INFINITY)?;
        if cfg.receptance.frequency_max > 400.0 {
            plot(&format!("acceleration_{tag}_0-400Hz.png"), 400.0)?;
        }
    }
    let summary = sw.summary(cfg, sw.model.nodes());
    for (cs, cases) in sw.cases.iter().zip(&summary.cases) {
        // The configured frequencies and every magnitude peak of this case.
        let mut fs = cfg.receptance.shape_frequencies.clone();
        for p in &cases.magnitude_peaks {
            if !fs.iter().any(|&f| (f - p.frequency).abs() < 1e-9) {
                fs.push(p.frequency);
            }
        }
        match &sw.model {
            SweptModel::Beam(track) => write_shapes(cfg, track, sw, cs, &fs, &folder)?,
            SweptModel::Plane(plane) => {
                crate::run::plane_receptance::write_shapes(cfg, plane, sw, cs, &fs, &folder)?
            }
        }
    }
    let json = serde_json::to_string_pretty(&summary).map_err(|e| OutputError::Serialise {
        path: folder.path("summary.json"),
        message: e.to_string(),
    })?;
    folder.write("summary.json", json.as_bytes())?;
    folder.finish(true, "")?;
    Ok(summary)
}

fn write_shapes(
    cfg: &RunConfig,
    track: &BeamTrack,
    sw: &Sweep,
    cs: &CaseSweep,
    frequencies: &[f64],
    folder: &RunFolder,
) -> Result<(), OutputError> {
    let f0 = cfg.receptance.force_amplitude;
    let tag = cs.case.tag();
    let mut load = Vec::new();
    track.contact_weights_into(sw.load_x, 0.0, &mut load);
    let mut solver = HarmonicSolver::new(track);
    let half = cfg.receptance.shape_plot_bays as f64 * track.sleeper_spacing();
    for &f in frequencies {
        let omega = 2.0 * std::f64::consts::PI * f;
        solver.solve(omega, &load, attached(cs.wheel, omega));
        let name = format!("shape_{tag}_{f}Hz");
        let rail = solver.rail_deflection();
        folder.write_with(&format!("{name}.csv"), |w| {
            writeln!(w, "x [m],rail_re [m],rail_im [m]")?;
            for (i, z) in rail.iter().enumerate() {
                writeln!(
                    w,
                    "{:.6},{:.9e},{:.9e}",
                    track.node_x(i),
                    z.re * f0,
                    z.im * f0
                )?;
            }
            Ok(())
        })?;
        let sl = solver.sleeper_displacement();
        folder.write_with(&format!("{name}_sleepers.csv"), |w| {
            writeln!(w, "x [m],sleeper_re [m],sleeper_im [m]")?;
            for (s, z) in sl.iter().enumerate() {
                let x = track.node_x(track.sleeper_nodes()[s]);
                writeln!(w, "{x:.6},{:.9e},{:.9e}", z.re * f0, z.im * f0)?;
            }
            Ok(())
        })?;
        let near = |x: f64| (x - sw.load_x).abs() <= half;
        let rail_pts = |g: fn(C) -> f64| -> Vec<(f64, f64)> {
            rail.iter()
                .enumerate()
                .map(|(i, &z)| (track.node_x(i), g(z) * f0 * 1e3))
                .filter(|p| near(p.0))
                .collect()
        };
        let sl_pts = |g: fn(C) -> f64| -> Vec<(f64, f64)> {
            sl.iter()
                .enumerate()
                .map(|(s, &z)| (track.node_x(track.sleeper_nodes()[s]), g(z) * f0 * 1e3))
                .filter(|p| near(p.0))
                .collect()
        };
        let title = format!(
            "{} — deflection shape at {f} Hz under {:.0} kN ({tag})",
            cfg.name,
            f0 * 1e-3
        );
        line_plot(
            &folder.path(&format!("{name}.png")),
            &PlotSpec {
                title: &title,
                x_label: "x [m]",
                y_label: "displacement [mm]",
            },
            &[
                Series {
                    label: "rail Re",
                    points: rail_pts(|z| z.re),
                },
                Series {
                    label: "rail Im",
                    points: rail_pts(|z| z.im),
                },
                Series {
                    label: "sleepers Re",
                    points: sl_pts(|z| z.re),
                },
                Series {
                    label: "sleepers Im",
                    points: sl_pts(|z| z.im),
                },
            ],
        )?;
    }
    Ok(())
}
