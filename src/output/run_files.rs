//! The files of a run folder: `timeseries.csv` (one row per recorded step, per-wheel columns),
//! `vehicle.csv`, `spectrum.csv`, the plots and `summary.json`.

use crate::config::{wheel_label, RunConfig};
use crate::contact::irregularity::RoughnessReport;
use crate::output::column;
use crate::output::excitation::write_roughness_csv;
use crate::output::plot::{band_plot, stacked_plot};
use crate::output::plot::{line_plot, PlotSpec, Series};
use crate::output::recorder::{Recorder, TimeRow, VehicleRecorder};
use crate::output::run_folder::RunFolder;
use crate::output::spectrum::AmplitudeSpectrum;
use crate::output::summary::Summary;
use crate::output::OutputError;

/// The vehicle's own signals in the run folder.
pub const VEHICLE_CSV: &str = "vehicle.csv";

/// Per-wheel columns of `timeseries.csv` on every track.
const TIMESERIES_COLUMNS: [&str; 6] = [
    "wheel_x [m]",
    "contact_force [N]",
    "wheel_z [m]",
    "rail_z [m]",
    "rail_acceleration [m/s^2]",
    "in_contact [-]",
];

/// Per-wheel columns of `timeseries.csv` on a track with contact geometry (the plane track),
/// appended for every wheel after all wheels' [`TIMESERIES_COLUMNS`].
const CONTACT_GEOMETRY_COLUMNS: [&str; 3] = [
    "contact_length [m]",
    "peak_pressure [Pa]",
    "tangential_force [N]",
];

/// What a run folder holds.
pub struct RunFiles<'a> {
    /// The resolved configuration.
    pub cfg: &'a RunConfig,
    /// One recorder per wheel.
    pub recorders: &'a [Recorder],
    /// The vehicle's signals, when recorded in this process.
    pub vehicle: Option<&'a VehicleRecorder>,
    /// One contact-force spectrum per wheel.
    pub spectra: &'a [AmplitudeSpectrum],
    /// The summary.
    pub summary: &'a Summary,
    /// Why the run is incomplete (`None`: it completed).
    pub incomplete: Option<String>,
    /// What each roughness entry synthesised (empty without roughness).
    pub roughness: &'a [RoughnessReport],
}

/// Most rows a recorder sampling at `rate` [Hz] keeps over `n_steps` steps of `dt` [s]: one
/// per step at most, and no more than one per whole number of steps in 1/rate (any sampling
/// rule that keeps samples at least 1/rate apart, rounded to whole steps, stays below it).
pub fn max_rows(n_steps: u64, dt: f64, rate: f64) -> u64 {
    let per = (1.0 / (rate * dt)).floor();
    let per = if per.is_finite() && per >= 1.0 {
        per as u64
    } else {
        1
    };
    (n_steps / per + 2).min(n_steps + 1)
}

/// Bytes a CSV of `rows` rows of `columns` values can take as railvib writes it: every value
/// in `{:.9e}` (at most 17 characters) and a separator, plus a header of at most 64 bytes a
/// column.
pub fn csv_bound(rows: u64, columns: usize) -> u64 {
    let columns = columns as u64;
    columns * 64 + rows.saturating_mul(columns * 18)
}

/// Columns of `timeseries.csv` for `n_wheels` wheels, with the plane track's contact geometry
/// and the excitation's irregularity if present.
pub fn timeseries_columns(n_wheels: usize, geometry: bool, excitation: bool) -> usize {
    let per_wheel = TIMESERIES_COLUMNS.len()
        + if geometry {
            CONTACT_GEOMETRY_COLUMNS.len()
        } else {
            0
        }
        + usize::from(excitation);
    1 + n_wheels * per_wheel
}

/// Sets aside the space of the track's `timeseries.csv` (see [`RunFolder::reserve`]) for a
/// run of `n_steps` steps of `dt` [s] and `n_wheels` wheels.
pub fn reserve_timeseries(
    folder: &RunFolder,
    cfg: &RunConfig,
    n_steps: u64,
    dt: f64,
    n_wheels: usize,
) -> Result<(), OutputError> {
    let rows = max_rows(n_steps, dt, cfg.output.timeseries_rate);
    let columns = timeseries_columns(
        n_wheels,
        cfg.track.model == crate::config::TrackModelKind::Plane,
        !cfg.excitation.is_empty(),
    );
    folder.reserve("timeseries.csv", csv_bound(rows, columns))
}

/// Writes `timeseries.csv`, `vehicle.csv` (if recorded here), `spectrum.csv`, the plots and
/// `summary.json` into `folder`, then marks it complete or, with `run.incomplete`, records why
/// not.
pub fn write_run(folder: &RunFolder, run: &RunFiles<'_>) -> Result<(), OutputError> {
    let n = run.recorders.len();
    let labels: Vec<String> = (0..n).map(|i| wheel_label(i, n)).collect();
    // The plane track appends its contact geometry, per wheel, after every wheel's common
    // columns (so those keep their positions); beam runs keep exactly their columns.
    let geometry = run.recorders.iter().any(|r| r.contact_geometry);
    // With `[[excitation]]`, the irregularity under each wheel comes last.
    let excitation = !run.cfg.excitation.is_empty();
    folder.write_with("timeseries.csv", |w| {
        write!(w, "time [s]")?;
        for l in &labels {
            for stem in TIMESERIES_COLUMNS {
                write!(w, ",{}", column(l, stem))?;
            }
        }
        if geometry {
            for l in &labels {
                for stem in CONTACT_GEOMETRY_COLUMNS {
                    write!(w, ",{}", column(l, stem))?;
                }
            }
        }
        if excitation {
            for l in &labels {
                write!(w, ",{}", column(l, "irregularity [m]"))?;
            }
        }
        writeln!(w)?;
        let rows = run.recorders[0].rows.len();
        for k in 0..rows {
            write!(w, "{:.9e}", run.recorders[0].rows[k].t)?;
            for rec in run.recorders {
                let r = &rec.rows[k];
                write!(
                    w,
                    ",{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{}",
                    r.x, r.force, r.z_wheel, r.z_rail, r.a_rail, r.in_contact
                )?;
            }
            if geometry {
                for rec in run.recorders {
                    let r = &rec.rows[k];
                    write!(
                        w,
                        ",{:.9e},{:.9e},{:.9e}",
                        r.contact_length, r.peak_pressure, r.tangential_force
                    )?;
                }
            }
            if excitation {
                for rec in run.recorders {
                    write!(w, ",{:.9e}", rec.rows[k].irregularity)?;
                }
            }
            writeln!(w)?;
        }
        Ok(())
    })?;
    if let Some(v) = &run.vehicle {
        folder.write_with(VEHICLE_CSV, |w| v.write_csv(w))?;
    }
    let s = &run.spectra[0];
    let kmax = if s.df > 0.0 {
        ((run.cfg.output.spectrum_max_frequency / s.df).floor() as usize)
            .min(s.amplitude.len().saturating_sub(1))
    } else {
        0
    };
    folder.write_with("spectrum.csv", |w| {
        write!(w, "frequency [Hz]")?;
        for l in &labels {
            write!(w, ",{}", column(l, "contact_force_amplitude [N]"))?;
        }
        writeln!(w)?;
        // Empty when the run stopped before the analysis window.
        for k in 0..(kmax + 1).min(s.amplitude.len()) {
            write!(w, "{:.6e}", s.frequency(k))?;
            for sp in run.spectra {
                write!(w, ",{:.9e}", sp.amplitude[k])?;
            }
            writeln!(w)?;
        }
        Ok(())
    })?;
    if !run.roughness.is_empty() {
        folder.write_with("roughness.csv", |w| write_roughness_csv(w, run.roughness))?;
    }
    if run.cfg.output.plots {
        plots(run, folder)?;
        if excitation {
            excitation_plots(run, folder, &labels)?;
        }
    }
    let json = serde_json::to_string_pretty(&run.summary).map_err(|e| OutputError::Serialise {
        path: folder.path("summary.json"),
        message: e.to_string(),
    })?;
    folder.write("summary.json", json.as_bytes())?;
    match &run.incomplete {
        None => folder.finish(true, ""),
        Some(why) => folder.finish(false, why),
    }
}

fn plots(run: &RunFiles<'_>, folder: &RunFolder) -> Result<(), OutputError> {
    let (w0, w1) = run.cfg.analysis_window();
    let n = run.recorders.len();
    let in_window = |rec: &Recorder, f: &dyn Fn(&TimeRow) -> f64| -> Vec<(f64, f64)> {
        rec.rows
            .iter()
            .filter(|r| r.t >= w0 && r.t < w1)
            .map(|r| (r.t, f(r)))
            .collect()
    };
    let labels: Vec<String> = (0..n).map(|i| wheel_label(i, n)).collect();
    let title = format!("{} — contact force", run.cfg.name);
    let force: Vec<Series> = run
        .recorders
        .iter()
        .zip(&labels)
        .map(|(rec, l)| Series {
            label: l,
            points: in_window(rec, &|r| r.force * 1e-3),
        })
        .collect();
    line_plot(
        &folder.path(&run.cfg.output.plot_name("contact_force")),
        &PlotSpec {
            title: &title,
            x_label: "time [s]",
            y_label: "contact force [kN]",
        },
        &force,
    )?;
    let fmax = run.cfg.output.spectrum_max_frequency.min(2000.0);
    let title = format!(
        "{} — contact force spectrum (window {:.3}–{:.3} s)",
        run.cfg.name, w0, w1
    );
    let spectra: Vec<Series> = run
        .spectra
        .iter()
        .zip(&labels)
        .map(|(s, l)| Series {
            label: l,
            points: (1..s.amplitude.len())
                .map(|k| (s.frequency(k), s.amplitude[k] * 1e-3))
                .take_while(|p| p.0 <= fmax)
                .collect(),
        })
        .collect();
    line_plot(
        &folder.path(&run.cfg.output.plot_name("contact_force_spectrum")),
        &PlotSpec {
            title: &title,
            x_label: "frequency [Hz]",
            y_label: "amplitude [kN]",
        },
        &spectra,
    )?;
    let title = format!("{} — vertical displacement", run.cfg.name);
    let names: Vec<(String, String)> = labels
        .iter()
        .map(|l| {
            if l.is_empty() {
                ("wheel".to_string(), "rail at contact".to_string())
            } else {
                (format!("{l} wheel"), format!("rail at {l} contact"))
            }
        })
        .collect();
    let mut disp = Vec::new();
    for (rec, (wheel, rail)) in run.recorders.iter().zip(&names) {
        disp.push(Series {
            label: wheel,
            points: in_window(rec, &|r| r.z_wheel * 1e3),
        });
        disp.push(Series {
            label: rail,
            points: in_window(rec, &|r| r.z_rail * 1e3),
        });
    }
    line_plot(
        &folder.path(&run.cfg.output.plot_name("wheel_displacement")),
        &PlotSpec {
            title: &title,
            x_label: "time [s]",
            y_label: "displacement [mm]",
        },
        &disp,
    )?;
    Ok(())
}

/// `excitation.png` (the irregularity under each wheel above the contact force, on one time
/// axis) and `band_levels.png` (the one-third-octave levels of the contact force).
fn excitation_plots(
    run: &RunFiles<'_>,
    folder: &RunFolder,
    labels: &[String],
) -> Result<(), OutputError> {
    let (w0, w1) = run.cfg.analysis_window();
    let name = |l: &String| {
        if l.is_empty() {
            "wheel".to_string()
        } else {
            l.clone()
        }
    };
    let names: Vec<String> = labels.iter().map(name).collect();
    let series = |f: &dyn Fn(&TimeRow) -> f64| -> Vec<Series<'_>> {
        run.recorders
            .iter()
            .zip(&names)
            .map(|(rec, l)| Series {
                label: l,
                points: rec
                    .rows
                    .iter()
                    .filter(|r| r.t >= w0 && r.t < w1)
                    .map(|r| (r.t, f(r)))
                    .collect(),
            })
            .collect()
    };
    let top = series(&|r| r.irregularity * 1e6);
    let bottom = series(&|r| r.force * 1e-3);
    let title = format!(
        "{} — irregularity under the wheel and contact force",
        run.cfg.name
    );
    stacked_plot(
        &folder.path(&run.cfg.output.plot_name("excitation")),
        &title,
        "time [s]",
        ("irregularity [µm]", &top),
        ("contact force [kN]", &bottom),
    )?;
    let bands: Vec<Series<'_>> = run
        .summary
        .wheels
        .iter()
        .zip(&names)
        .map(|(w, l)| Series {
            label: l,
            points: w
                .band_levels
                .contact_force
                .iter()
                .filter(|b| b.level.is_finite())
                .map(|b| (b.frequency, b.level))
                .collect(),
        })
        .collect();
    let title = format!(
        "{} — contact force, one-third-octave bands (window {:.3}–{:.3} s)",
        run.cfg.name, w0, w1
    );
    band_plot(
        &folder.path(&run.cfg.output.plot_name("band_levels")),
        &PlotSpec {
            title: &title,
            x_label: "band centre frequency [Hz]",
            y_label: "contact force level [dB re 1 N]",
        },
        &bands,
    )
}
