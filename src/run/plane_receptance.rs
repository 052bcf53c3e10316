//! `railvib receptance` with `track.model = "plane"`: the plane track's harmonic response at
//! its running surface, and its deflection shapes as CSV, VTK and PNG.
//!
//! One sparse LU per frequency serves every case: a wheel attached at the loading point adds
//! the rank-one term `D(ω)·w wᵀ` (w the load weights), so by Sherman–Morrison each case's
//! response is the track's scaled by `1 / (1 + D α_track)`, exactly.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use rustfft::num_complex::Complex64 as C;

use crate::config::RunConfig;
use crate::error::RunError;
use crate::output::plot::{line_plot, PlotSpec, Series};
use crate::output::run_folder::RunFolder;
use crate::run::receptance::{attached, frequencies, wheel_of, CaseSweep, Sweep, SweptModel};
use crate::run::Progress;
use crate::track::plane::harmonic::{HarmonicSolver, PlaneHarmonic};
use crate::track::plane::track::{Part, PlaneTrack};

/// Shapes written as VTK per case: the configured frequencies and at most this many of the
/// largest magnitude peaks (each `.vtu` of the shape window is a few MB).
pub const MAX_PEAK_SHAPES: usize = 6;

/// Sweeps the plane track of a validated `cfg` over both cores.
pub fn sweep(
    cfg: &RunConfig,
    progress: &(dyn Progress + Sync),
    interrupt: &AtomicBool,
) -> Result<Sweep, RunError> {
    let plane = PlaneHarmonic::new(PlaneTrack::build(cfg)?)?;
    let freqs = frequencies(cfg);
    let load_x = plane.track.mesh.nodes[plane.track.surface_node_near(cfg.receptance_load_x())][0];
    let load = plane.surface_load(load_x)?;
    let points: Vec<Vec<(usize, f64)>> = cfg
        .receptance
        .response_points
        .iter()
        .map(|&x| plane.surface_load(x))
        .collect::<Result<_, _>>()?;
    let t0 = Instant::now();
    let threads = cfg.integration.threads.clamp(1, 8);
    let done = AtomicUsize::new(0);
    progress.start(freqs.len() as u64);
    let chunk = freqs.len().div_ceil(threads).max(1);
    let total = freqs.len();
    type Part = Result<(Vec<C>, Vec<Vec<C>>), RunError>;
    let parts: Vec<Part> = std::thread::scope(|s| {
        let handles: Vec<_> = freqs
            .chunks(chunk)
            .enumerate()
            .map(|(t, fs)| {
                let (plane, load, points, done) = (&plane, &load, &points, &done);
                s.spawn(move || -> Part {
                    let mut solver = HarmonicSolver::new(&plane.operator);
                    let mut alpha = Vec::with_capacity(fs.len());
                    let mut pts = vec![Vec::with_capacity(fs.len()); points.len()];
                    for &f in fs {
                        if interrupt.load(Ordering::Relaxed) {
                            return Err(RunError::SweepInterrupted {
                                done: done.load(Ordering::Relaxed),
                                total,
                            });
                        }
                        let omega = 2.0 * std::f64::consts::PI * f;
                        let x = solver.solve(omega, load, C::new(0.0, 0.0))?;
                        alpha.push(PlaneHarmonic::displacement(x, load));
                        for (j, w) in points.iter().enumerate() {
                            pts[j].push(PlaneHarmonic::displacement(x, w));
                        }
                        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                        if t == 0 {
                            progress.update(n as u64);
                        }
                    }
                    Ok((alpha, pts))
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a sweep thread panicked"))
            .collect()
    });
    progress.finish();
    let mut alpha_track = Vec::with_capacity(freqs.len());
    let mut points_track = vec![Vec::with_capacity(freqs.len()); points.len()];
    for p in parts {
        let (a, pts) = p?;
        alpha_track.extend(a);
        for (j, v) in pts.into_iter().enumerate() {
            points_track[j].extend(v);
        }
    }
    let cases = cfg
        .receptance
        .cases
        .iter()
        .map(|&case| {
            let wheel = wheel_of(cfg, case);
            let scale: Vec<C> = freqs
                .iter()
                .zip(&alpha_track)
                .map(|(&f, &a)| {
                    let d = attached(wheel, 2.0 * std::f64::consts::PI * f);
                    C::new(1.0, 0.0) / (C::new(1.0, 0.0) + d * a)
                })
                .collect();
            CaseSweep {
                case,
                wheel,
                alpha: alpha_track.iter().zip(&scale).map(|(a, s)| a * s).collect(),
                points: points_track
                    .iter()
                    .map(|p| p.iter().zip(&scale).map(|(a, s)| a * s).collect())
                    .collect(),
            }
        })
        .collect();
    Ok(Sweep {
        frequencies: freqs,
        load_x,
        cases,
        wall_time: t0.elapsed().as_secs_f64(),
        model: SweptModel::Plane(Box::new(plane)),
    })
}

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
pub fn write_shapes(
    cfg: &RunConfig,
    plane: &PlaneHarmonic,
    sw: &Sweep,
    cs: &CaseSweep,
    frequencies: &[f64],
    folder: &RunFolder,
) -> Result<(), RunError> {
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
    let mut solver = HarmonicSolver::new(&plane.operator);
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
            &folder.path(&format!("{name}.png")),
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
        }
    }
    Ok(())
}
