//! The files of `railvib receptance`: the receptance, mobility and accelerance CSVs, the
//! acceleration plots, the deflection shapes (CSV and PNG for both track models; for the plane
//! track also `.vtu` and a picture of the deformed mesh) and `summary.json`.
//!
//! The shapes are the only model-specific outputs: [`write_shapes`] reaches the model behind
//! the [`HarmonicTrack`](crate::track::harmonic::HarmonicTrack) seam through its `as_any`.

use std::path::Path;

use rustfft::num_complex::Complex64 as C;
use serde::Serialize;

use crate::config::RunConfig;
use crate::output::plot::{line_plot, PlotSpec, Series};
use crate::output::run_folder::RunFolder;
use crate::output::OutputError;
use crate::track::beam::harmonic::HarmonicSolver;
use crate::track::beam::BeamTrack;
use crate::track::harmonic::{attached, CaseSweep, Sweep};
use crate::track::plane::harmonic::{self as plane_harmonic, PlaneHarmonic};
use crate::track::plane::track::{Part, PlaneError, PlaneTrack};
use crate::track::TrackError;

/// Failure while writing the receptance outputs: a file, or the solve of a deflection shape.
#[derive(Debug, thiserror::Error)]
pub enum ReceptanceOutputError {
    /// A file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A deflection shape could not be solved.
    #[error(transparent)]
    Track(#[from] TrackError),
}

impl From<PlaneError> for ReceptanceOutputError {
    /// A plane-model failure is a track failure.
    fn from(e: PlaneError) -> Self {
        Self::Track(e.into())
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

/// `summary.json` of a receptance run as written: the build's identity first, as the
/// time-domain runs' summary has it (`schema_version`, `railvib_version`, `git_commit`).
#[derive(Serialize)]
struct ReceptanceSummaryFile<'a> {
    schema_version: u32,
    railvib_version: &'a str,
    git_commit: &'a str,
    #[serde(flatten)]
    summary: &'a ReceptanceSummary,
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

/// The summary figures of a sweep (`summary.json`).
pub fn summarise(cfg: &RunConfig, sw: &Sweep) -> ReceptanceSummary {
    let f0 = cfg.receptance.force_amplitude;
    let cases = (0..sw.cases.len())
        .map(|k| {
            let acc = sw.acceleration(k, f0);
            let mag: Vec<f64> = acc.iter().map(|a| a.norm()).collect();
            let re: Vec<f64> = acc.iter().map(|a| a.re).collect();
            CaseSummary {
                case: sw.cases[k].case.tag().into(),
                magnitude_peaks: extrema(&sw.frequencies, &mag, true),
                magnitude_troughs: extrema(&sw.frequencies, &mag, false),
                real_maxima: extrema(&sw.frequencies, &re, true),
                real_minima: extrema(&sw.frequencies, &re, false),
                receptance_at_lowest_frequency: sw.cases[k].alpha[0].re,
            }
        })
        .collect();
    ReceptanceSummary {
        case: cfg.name.clone(),
        load_x: sw.load_x,
        force_amplitude: f0,
        frequencies: sw.frequencies.len(),
        nodes: sw.model.nodes(),
        wall_time: sw.wall_time,
        cases,
    }
}

fn polar(z: C) -> (f64, f64, f64, f64) {
    (z.re, z.im, z.norm(), z.arg().to_degrees())
}

/// Writes the CSVs, deflection shapes, plots and `summary.json` of a sweep into `dir`.
pub fn write(
    cfg: &RunConfig,
    sw: &Sweep,
    dir: &Path,
) -> Result<ReceptanceSummary, ReceptanceOutputError> {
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
        plot(
            &cfg.output.plot_name(&format!("acceleration_{tag}")),
            f64::INFINITY,
        )?;
        if cfg.receptance.frequency_max > 400.0 {
            plot(
                &cfg.output.plot_name(&format!("acceleration_{tag}_0-400Hz")),
                400.0,
            )?;
        }
    }
    let summary = summarise(cfg, sw);
    for (cs, cases) in sw.cases.iter().zip(&summary.cases) {
        // The configured frequencies and every magnitude peak of this case.
        let mut fs = cfg.receptance.shape_frequencies.clone();
        for p in &cases.magnitude_peaks {
            if !fs.iter().any(|&f| (f - p.frequency).abs() < 1e-9) {
                fs.push(p.frequency);
            }
        }
        write_shapes(cfg, sw, cs, &fs, &folder)?;
    }
    let file = ReceptanceSummaryFile {
        schema_version: crate::output::summary::SCHEMA_VERSION,
        railvib_version: crate::output::summary::RAILVIB_VERSION,
        git_commit: crate::output::summary::GIT_COMMIT,
        summary: &summary,
    };
    let json = serde_json::to_string_pretty(&file).map_err(|e| OutputError::Serialise {
        path: folder.path("summary.json"),
        message: e.to_string(),
    })?;
    folder.write("summary.json", json.as_bytes())?;
    folder.finish(true, "")?;
    Ok(summary)
}

/// Writes the deflection shapes of case `cs` at `frequencies` (the configured ones first, then
/// the peaks) for the model of the sweep; a model without shape outputs writes none.
pub fn write_shapes(
    cfg: &RunConfig,
    sw: &Sweep,
    cs: &CaseSweep,
    frequencies: &[f64],
    folder: &RunFolder,
) -> Result<(), ReceptanceOutputError> {
    let model = sw.model.as_any();
    if let Some(track) = model.downcast_ref::<BeamTrack>() {
        beam_shapes(cfg, track, sw, cs, frequencies, folder)?;
    } else if let Some(plane) = model.downcast_ref::<PlaneHarmonic>() {
        plane_shapes(cfg, plane, sw, cs, frequencies, folder)?;
    }
    Ok(())
}

/// Rail deflection and sleeper displacement of the beam track: CSVs and a line plot.
fn beam_shapes(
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
            &folder.path(&cfg.output.plot_name(&name)),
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

/// Shapes written as VTK per case: the configured frequencies and at most this many of the
/// largest magnitude peaks (each `.vtu` of the shape window is a few MB).
pub const MAX_PEAK_SHAPES: usize = 6;

/// Rail surface nodes (top z = 0 of all three parts) by increasing x.
fn rail_top(track: &PlaneTrack) -> Vec<usize> {
    let mut top: Vec<usize> = Vec::new();
    let mut seen = vec![false; track.mesh.nodes.len()];
    for (e, el) in track.mesh.elements.iter().enumerate() {
        if !matches!(
            track.parts[e],
            Part::RailLeft | Part::RailMiddle | Part::RailRight
        ) {
            continue;
        }
        for &n in &el.nodes {
            if !seen[n] && track.mesh.nodes[n][1].abs() < 1e-9 {
                seen[n] = true;
                top.push(n);
            }
        }
    }
    top.sort_by(|&a, &b| track.mesh.nodes[a][0].total_cmp(&track.mesh.nodes[b][0]));
    top
}

/// Writes the deflection shapes of case `cs` at `frequencies` (the configured ones first, then
/// the peaks): rail running surface and sleepers as CSV and a line plot, and, for the
/// configured frequencies and the largest [`MAX_PEAK_SHAPES`] peaks, the displacement field
/// of the window ±`shape_plot_bays` around the load as `.vtu` and a picture of the deformed
/// mesh (±1.2 bays, Re part, magnified so the largest displacement shows as 40 mm).
fn plane_shapes(
    cfg: &RunConfig,
    plane: &PlaneHarmonic,
    sw: &Sweep,
    cs: &CaseSweep,
    frequencies: &[f64],
    folder: &RunFolder,
) -> Result<(), ReceptanceOutputError> {
    let f0 = cfg.receptance.force_amplitude;
    let tag = cs.case.tag();
    let track = &plane.track;
    let load = plane.surface_load(sw.load_x)?;
    let top = rail_top(track);
    let d = cfg.track.support.sleeper_spacing;
    let half = cfg.receptance.shape_plot_bays as f64 * d;
    let near = |x: f64| (x - sw.load_x).abs() <= half;
    // Sleepers: element lists, for the mean vertical displacement of each.
    let mut sleeper_nodes: Vec<Vec<usize>> = vec![Vec::new(); cfg.track.support.bays + 1];
    for (e, el) in track.mesh.elements.iter().enumerate() {
        if track.parts[e] == Part::Sleeper {
            let x = track.mesh.nodes[el.nodes[0]][0];
            let k = ((x / d).round() as usize).min(cfg.track.support.bays);
            sleeper_nodes[k].extend_from_slice(&el.nodes);
        }
    }
    for v in &mut sleeper_nodes {
        v.sort_unstable();
        v.dedup();
    }
    let window: Vec<usize> = (0..track.mesh.elements.len())
        .filter(|&e| {
            track.mesh.elements[e]
                .nodes
                .iter()
                .all(|&n| near(track.mesh.nodes[n][0]))
        })
        .collect();
    let (sub, original) = track.mesh.submesh(&window);
    let sub_parts: Vec<f64> = window
        .iter()
        .map(|&e| track.parts[e] as u8 as f64)
        .collect();
    let n_configured = cfg.receptance.shape_frequencies.len();
    let mut peaks: Vec<(f64, usize)> = frequencies[n_configured.min(frequencies.len())..]
        .iter()
        .map(|&f| {
            let i = sw
                .frequencies
                .iter()
                .position(|&g| (g - f).abs() < 1e-9)
                .unwrap_or(0);
            (cs.alpha[i].norm() * f * f, i)
        })
        .collect();
    peaks.sort_by(|a, b| b.0.total_cmp(&a.0));
    let vtk_peaks: Vec<f64> = peaks
        .iter()
        .take(MAX_PEAK_SHAPES)
        .map(|&(_, i)| sw.frequencies[i])
        .collect();
    let mut solver = plane_harmonic::HarmonicSolver::new(&plane.operator);
    // The shapes written as .vtu, for their ParaView collection (frequency as its time).
    let mut collection: Vec<(f64, String)> = Vec::new();
    for (k, &f) in frequencies.iter().enumerate() {
        let omega = 2.0 * std::f64::consts::PI * f;
        let x = solver.solve(omega, &load, attached(cs.wheel, omega))?;
        let u = plane.expand(x);
        let name = format!("shape_{tag}_{f}Hz");
        folder.write_with(&format!("{name}.csv"), |w| {
            writeln!(
                w,
                "x [m],rail_re [m],rail_im [m],rail_u_re [m],rail_u_im [m]"
            )?;
            for &n in &top {
                let (wz, ux) = (u[2 * n + 1] * f0, u[2 * n] * f0);
                writeln!(
                    w,
                    "{:.6},{:.9e},{:.9e},{:.9e},{:.9e}",
                    track.mesh.nodes[n][0], wz.re, wz.im, ux.re, ux.im
                )?;
            }
            Ok(())
        })?;
        let sleeper_w: Vec<(f64, C)> = sleeper_nodes
            .iter()
            .enumerate()
            .map(|(s, nodes)| {
                let m = nodes.iter().map(|&n| u[2 * n + 1]).sum::<C>() / nodes.len().max(1) as f64;
                (s as f64 * d, m * f0)
            })
            .collect();
        folder.write_with(&format!("{name}_sleepers.csv"), |w| {
            writeln!(w, "x [m],sleeper_re [m],sleeper_im [m]")?;
            for (x, z) in &sleeper_w {
                writeln!(w, "{x:.6},{:.9e},{:.9e}", z.re, z.im)?;
            }
            Ok(())
        })?;
        let rail_pts = |g: fn(C) -> f64| -> Vec<(f64, f64)> {
            top.iter()
                .map(|&n| (track.mesh.nodes[n][0], g(u[2 * n + 1]) * f0 * 1e3))
                .filter(|p| near(p.0))
                .collect()
        };
        let sl_pts = |g: fn(C) -> f64| -> Vec<(f64, f64)> {
            sleeper_w
                .iter()
                .map(|&(x, z)| (x, g(z) * 1e3))
                .filter(|p| near(p.0))
                .collect()
        };
        let title = format!(
            "{} — plane track deflection at {f} Hz under {:.0} kN ({tag})",
            cfg.name,
            f0 * 1e-3
        );
        line_plot(
            &folder.path(&cfg.output.plot_name(&name)),
            &PlotSpec {
                title: &title,
                x_label: "x [m]",
                y_label: "displacement [mm]",
            },
            &[
                Series {
                    label: "rail top Re",
                    points: rail_pts(|z| z.re),
                },
                Series {
                    label: "rail top Im",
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
        if k < n_configured || vtk_peaks.iter().any(|&g| (g - f).abs() < 1e-9) {
            let re: Vec<[f64; 2]> = original
                .iter()
                .map(|&n| [u[2 * n].re * f0, u[2 * n + 1].re * f0])
                .collect();
            let im: Vec<[f64; 2]> = original
                .iter()
                .map(|&n| [u[2 * n].im * f0, u[2 * n + 1].im * f0])
                .collect();
            // The deformed mesh around the load (Re part, magnified).
            let full_re: Vec<[f64; 2]> = (0..track.mesh.nodes.len())
                .map(|n| [u[2 * n].re * f0, u[2 * n + 1].re * f0])
                .collect();
            let p = &cfg.track.plane;
            let bottom = -p.rail_height() - track.pad_height - p.sleeper_height;
            let x = (sw.load_x - 1.2 * d, sw.load_x + 1.2 * d);
            let peak = original
                .iter()
                .filter(|&&n| (track.mesh.nodes[n][0] - sw.load_x).abs() <= 1.2 * d)
                .map(|&n| full_re[n][0].hypot(full_re[n][1]))
                .fold(0.0, f64::max);
            let scale = if peak > 0.0 { 0.04 / peak } else { 1.0 };
            let title = format!(
                "{} — {f} Hz ({tag}), Re of the displacement under {:.0} kN, ×{scale:.0}",
                cfg.name,
                f0 * 1e-3
            );
            crate::output::mesh_plot::plot_mesh(
                &folder.path(&format!("{name}_mesh.png")),
                &[crate::output::mesh_plot::MeshLayer {
                    mesh: &track.mesh,
                    parts: &track.parts,
                    displacement: Some(&full_re),
                }],
                &crate::output::mesh_plot::View {
                    title: &title,
                    x,
                    z: (bottom - 0.06, 0.06),
                    width_px: 1600,
                    scale,
                },
            )?;
            folder.write_with(&format!("{name}.vtu"), |w| {
                crate::output::vtk::write_vtu(
                    &sub,
                    &[("displacement_re", &re), ("displacement_im", &im)],
                    &[("part", &sub_parts)],
                    w,
                )
            })?;
            collection.push((f, format!("{name}.vtu")));
        }
    }
    if !collection.is_empty() {
        // In frequency order: ParaView's time slider steps through the shapes.
        collection.sort_by(|a, b| a.0.total_cmp(&b.0));
        let entries: Vec<(f64, &str)> = collection.iter().map(|(f, n)| (*f, n.as_str())).collect();
        folder.write_with(&format!("shapes_{tag}.pvd"), |w| {
            crate::output::vtk::write_pvd(&entries, w)
        })?;
    }
    Ok(())
}
