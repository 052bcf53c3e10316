//! One run of a case: set-up (models, handshake, static equilibrium), the lockstep loop, and
//! the run folder.
//!
//! ```text
//!   prepare(cfg) ──► Prepared ──run(progress, interrupt)──► Simulated ──write(folder)──► files
//!   (errors here leave no folder)      (folder marked INCOMPLETE while stepping)
//! ```

pub mod contact;
pub mod mesh;
mod plane_receptance;
pub mod processes;
pub mod receptance;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use crate::config::wheel_label;
use crate::config::RunConfig;
use crate::coupling::in_process::{connect, InProcess, RunEnd};
use crate::coupling::lockstep::run_track;
use crate::coupling::messages::{InterfaceForce, WheelState};
use crate::coupling::{TrackNode, VehicleNode};
use crate::error::{OutputError, RunError};
use crate::output::column;
use crate::output::plot::{line_plot, PlotSpec, Series};
use crate::output::recorder::{Recorder, TimeRow, VehicleRecorder};
use crate::output::run_folder::RunFolder;
use crate::output::spectrum::AmplitudeSpectrum;
use crate::output::summary::{wheel_summary, RunFigures, Summary};
use crate::telemetry::msgs::RunStatus;
use crate::telemetry::sample::TrackSampler;
use crate::telemetry::{Record, Role, Telemetry, TELEMETRY_MCAP};

/// Progress reporting; `()` reports nothing.
pub trait Progress {
    /// The run has `total` steps.
    fn start(&self, _total: u64) {}
    /// `done` steps are finished.
    fn update(&self, _done: u64) {}
    /// Stepping has ended.
    fn finish(&self) {}
}

impl Progress for () {}

/// A case ready to step: both nodes built and handshaken, static equilibrium found.
pub struct Prepared {
    cfg: RunConfig,
    track: TrackNode,
    vehicle: VehicleNode,
    setup_time: f64,
}

/// The result of stepping.
pub struct Simulated {
    /// The configuration that ran.
    pub cfg: RunConfig,
    /// Track-side signals, one recorder per wheel (leading wheel first).
    pub recorders: Vec<Recorder>,
    /// Vehicle signals, when the vehicle ran in this process.
    pub vehicle: Option<VehicleRecorder>,
    /// Contact-force spectrum of each wheel over the analysis window.
    pub spectra: Vec<AmplitudeSpectrum>,
    /// Summary figures.
    pub summary: Summary,
    /// How the loop ended.
    pub end: RunEnd,
}

/// The vehicle's own signals in the run folder.
pub const VEHICLE_CSV: &str = "vehicle.csv";

/// Track-side recording of one step for every wheel: the interface messages and the rail
/// acceleration.
#[inline]
pub(crate) fn record_track(
    recs: &mut [Recorder],
    n: u64,
    ws: &WheelState,
    f: &InterfaceForce,
    track: &TrackNode,
) {
    for (i, rec) in recs.iter_mut().enumerate() {
        rec.record(
            n,
            TimeRow {
                t: ws.time,
                x: ws.x[i],
                force: track.contact_force(i, f),
                z_wheel: ws.z[i],
                z_rail: f.z_rail[i],
                a_rail: track.rail_acceleration(i),
                in_contact: u8::from(track.in_contact(i, f)),
                contact_length: track.contact_length(i),
                peak_pressure: track.peak_pressure(i),
                tangential_force: track.tangential_force(i),
            },
        );
    }
}

/// One recorder per wheel of the handshake (keeping the contact geometry on the plane
/// track).
pub(crate) fn track_recorders(cfg: &RunConfig, track: &TrackNode) -> Vec<Recorder> {
    (0..track.n_wheels())
        .map(|_| {
            let r = Recorder::new(
                track.n_steps(),
                track.dt(),
                cfg.output.timeseries_rate,
                cfg.analysis_window(),
            );
            if track.plane().is_some() {
                r.with_contact_geometry()
            } else {
                r
            }
        })
        .collect()
}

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

/// What a track-side run knows about how it was run.
pub(crate) struct RunContext {
    pub(crate) end: RunEnd,
    pub(crate) wall: f64,
    pub(crate) setup_time: f64,
    pub(crate) transport: String,
}

/// Spectrum and summary of a track-side recording.
pub(crate) fn summarise(
    cfg: &RunConfig,
    track_node: &TrackNode,
    recs: &[Recorder],
    ctx: &RunContext,
) -> (Vec<AmplitudeSpectrum>, Summary) {
    let dt = track_node.dt();
    let n_steps = track_node.n_steps();
    let spectra: Vec<AmplitudeSpectrum> = recs
        .iter()
        .map(|r| AmplitudeSpectrum::of(&r.window_force, dt, cfg.analysis.spectrum_window))
        .collect();
    let rec = &recs[0];
    let spectrum = &spectra[0];
    let steps = track_node.step();
    let (w0, w1) = cfg.analysis_window();
    let speed = if rec.window_force.len() > 1 {
        (rec.window_x.1 - rec.window_x.0) / ((rec.window_force.len() - 1) as f64 * dt)
    } else {
        0.0
    };
    let track = track_node.figures();
    let d = track_node.sleeper_spacing();
    let h = track.element_size;
    let static_load = track_node.static_load(0);
    let wall = ctx.wall;
    let figures = RunFigures {
        status: match ctx.end {
            RunEnd::Completed => "complete".into(),
            RunEnd::Interrupted => "interrupted".into(),
        },
        case: cfg.name.clone(),
        steps,
        steps_planned: n_steps,
        time_step: dt,
        stable_time_step: track_node.dt_limit(),
        simulated_time: steps as f64 * dt,
        wall_time: wall,
        setup_time: ctx.setup_time,
        real_time_factor: if wall > 0.0 {
            steps as f64 * dt / wall
        } else {
            0.0
        },
        track,
        analysis_window: [w0, w1],
        speed_in_window: speed,
        sleeper_passing_frequency: speed / d,
        mesh_passing_frequency: speed / h,
        static_wheel_load: static_load,
        spectrum_resolution: spectrum.df,
        transport: ctx.transport.clone(),
        vehicle_model: track_node.vehicle_model().to_string(),
    };
    let n = recs.len();
    let wheels = recs
        .iter()
        .zip(&spectra)
        .enumerate()
        .map(|(i, (r, s))| {
            wheel_summary(
                i,
                &wheel_label(i, n),
                r,
                s,
                track_node.static_load(i),
                speed / d,
                speed / h,
                dt,
                &cfg.analysis,
            )
        })
        .collect();
    (
        spectra,
        Summary {
            run: figures,
            wheels,
            telemetry: None,
        },
    )
}

impl Prepared {
    /// Builds the models of a validated configuration and performs the handshake (Δt,
    /// static equilibrium). Nothing is written.
    pub fn new(cfg: &RunConfig) -> Result<Self, RunError> {
        cfg.validate()?;
        let t0 = Instant::now();
        let mut track = TrackNode::new(cfg)?;
        let mut vehicle = VehicleNode::new(cfg);
        connect(&mut track, &mut vehicle)?;
        Ok(Self {
            cfg: cfg.clone(),
            track,
            vehicle,
            setup_time: t0.elapsed().as_secs_f64(),
        })
    }

    /// Time step [s].
    pub fn dt(&self) -> f64 {
        self.track.dt()
    }

    /// Stable limit [s].
    pub fn dt_limit(&self) -> f64 {
        self.track.dt_limit()
    }

    /// Wall time of the set-up: model build, static solve and handshake [s].
    pub fn setup_time(&self) -> f64 {
        self.setup_time
    }

    /// Steps the run will take.
    pub fn n_steps(&self) -> u64 {
        self.track.n_steps()
    }

    /// The track node.
    pub fn track(&self) -> &TrackNode {
        &self.track
    }

    /// The vehicle node.
    pub fn vehicle(&self) -> &VehicleNode {
        &self.vehicle
    }

    /// Steps the case to its end (or until `interrupt` is raised) and computes the summary,
    /// without telemetry.
    pub fn run(
        self,
        progress: &dyn Progress,
        interrupt: &AtomicBool,
    ) -> Result<Simulated, RunError> {
        let mut tel = Telemetry::off();
        self.run_with(progress, interrupt, &mut tel)
    }

    /// [`Prepared::run`] with telemetry samples handed to `tel` (which the caller finishes).
    pub fn run_with(
        mut self,
        progress: &dyn Progress,
        interrupt: &AtomicBool,
        tel: &mut Telemetry,
    ) -> Result<Simulated, RunError> {
        let cfg = self.cfg.clone();
        let dt = self.track.dt();
        let n_steps = self.track.n_steps();
        let rate = cfg.output.timeseries_rate;
        let mut recs = track_recorders(&cfg, &self.track);
        let mut vrec = VehicleRecorder::new(n_steps, dt, rate, self.vehicle.signal_names());
        progress.start(n_steps);
        let sampler = TrackSampler::new(n_steps, dt);
        let t0 = Instant::now();
        let mut port = InProcess::new(&mut self.vehicle, interrupt);
        let stepped = run_track(
            &mut self.track,
            &mut port,
            |s| {
                let n = s.wheel.step;
                let vehicle = s.peer.vehicle();
                sampler.after_step(tel, s.wheel, s.force, s.track);
                if Telemetry::due(n, tel.every.vehicle) {
                    tel.send(Record::Vehicle(vehicle.telemetry_sample()));
                }
                record_track(&mut recs, n, s.wheel, s.force, s.track);
                vrec.record(n, s.wheel.time, |row| vehicle.signals_into(row));
            },
            |done| progress.update(done),
        );
        let wall = t0.elapsed().as_secs_f64();
        let state = match &stepped {
            Ok(RunEnd::Completed) => RunStatus::STATE_COMPLETE,
            Ok(RunEnd::Interrupted) => RunStatus::STATE_INTERRUPTED,
            Err(_) => RunStatus::STATE_FAILED,
        };
        sampler.finish(tel, self.track.step(), state);
        let end = stepped?;
        progress.update(self.track.step());
        progress.finish();
        let ctx = RunContext {
            end,
            wall,
            setup_time: self.setup_time,
            transport: "in_process".into(),
        };
        let (spectra, summary) = summarise(&cfg, &self.track, &recs, &ctx);
        Ok(Simulated {
            cfg,
            recorders: recs,
            vehicle: Some(vrec),
            spectra,
            summary,
            end,
        })
    }
}

impl Simulated {
    /// Writes `timeseries.csv`, `spectrum.csv`, the plots and `summary.json` into `folder`, then
    /// marks it complete (or records why not).
    pub fn write(&self, folder: &RunFolder) -> Result<(), OutputError> {
        let n = self.recorders.len();
        let labels: Vec<String> = (0..n).map(|i| wheel_label(i, n)).collect();
        // The plane track appends its contact geometry, per wheel, after every wheel's common
        // columns (so those keep their positions); beam runs keep exactly their columns.
        let geometry = self.recorders.iter().any(|r| r.contact_geometry);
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
            writeln!(w)?;
            let rows = self.recorders[0].rows.len();
            for k in 0..rows {
                write!(w, "{:.9e}", self.recorders[0].rows[k].t)?;
                for rec in &self.recorders {
                    let r = &rec.rows[k];
                    write!(
                        w,
                        ",{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{}",
                        r.x, r.force, r.z_wheel, r.z_rail, r.a_rail, r.in_contact
                    )?;
                }
                if geometry {
                    for rec in &self.recorders {
                        let r = &rec.rows[k];
                        write!(
                            w,
                            ",{:.9e},{:.9e},{:.9e}",
                            r.contact_length, r.peak_pressure, r.tangential_force
                        )?;
                    }
                }
                writeln!(w)?;
            }
            Ok(())
        })?;
        if let Some(v) = &self.vehicle {
            folder.write_with(VEHICLE_CSV, |w| v.write_csv(w))?;
        }
        let s = &self.spectra[0];
        let kmax = if s.df > 0.0 {
            ((self.cfg.output.spectrum_max_frequency / s.df).floor() as usize)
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
                for sp in &self.spectra {
                    write!(w, ",{:.9e}", sp.amplitude[k])?;
                }
                writeln!(w)?;
            }
            Ok(())
        })?;
        if self.cfg.output.plots {
            self.plots(folder)?;
        }
        let json =
            serde_json::to_string_pretty(&self.summary).map_err(|e| OutputError::Serialise {
                path: folder.path("summary.json"),
                message: e.to_string(),
            })?;
        folder.write("summary.json", json.as_bytes())?;
        match self.end {
            RunEnd::Completed => folder.finish(true, ""),
            RunEnd::Interrupted => folder.finish(
                false,
                &format!(
                    "interrupted after {} of {} steps; outputs cover t = 0 … {:.6} s",
                    self.summary.run.steps,
                    self.summary.run.steps_planned,
                    self.summary.run.simulated_time
                ),
            ),
        }
    }

    fn plots(&self, folder: &RunFolder) -> Result<(), OutputError> {
        let (w0, w1) = self.cfg.analysis_window();
        let n = self.recorders.len();
        let in_window = |rec: &Recorder, f: &dyn Fn(&TimeRow) -> f64| -> Vec<(f64, f64)> {
            rec.rows
                .iter()
                .filter(|r| r.t >= w0 && r.t < w1)
                .map(|r| (r.t, f(r)))
                .collect()
        };
        let labels: Vec<String> = (0..n).map(|i| wheel_label(i, n)).collect();
        let title = format!("{} — contact force", self.cfg.name);
        let force: Vec<Series> = self
            .recorders
            .iter()
            .zip(&labels)
            .map(|(rec, l)| Series {
                label: l,
                points: in_window(rec, &|r| r.force * 1e-3),
            })
            .collect();
        line_plot(
            &folder.path("contact_force.png"),
            &PlotSpec {
                title: &title,
                x_label: "time [s]",
                y_label: "contact force [kN]",
            },
            &force,
        )?;
        let fmax = self.cfg.output.spectrum_max_frequency.min(2000.0);
        let title = format!(
            "{} — contact force spectrum (window {:.3}–{:.3} s)",
            self.cfg.name, w0, w1
        );
        let spectra: Vec<Series> = self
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
            &folder.path("contact_force_spectrum.png"),
            &PlotSpec {
                title: &title,
                x_label: "frequency [Hz]",
                y_label: "amplitude [kN]",
            },
            &spectra,
        )?;
        let title = format!("{} — vertical displacement", self.cfg.name);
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
        for (rec, (wheel, rail)) in self.recorders.iter().zip(&names) {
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
            &folder.path("wheel_displacement.png"),
            &PlotSpec {
                title: &title,
                x_label: "time [s]",
                y_label: "displacement [mm]",
            },
            &disp,
        )?;
        Ok(())
    }
}

/// `runs/<name>-<UTC date-time>` (with a numeric suffix if taken).
pub fn default_run_dir(cfg: &RunConfig) -> PathBuf {
    default_dir(&cfg.name)
}

/// `runs/<name>-<UTC date-time>` (with a numeric suffix if taken) for any `name`.
pub fn default_dir(name: &str) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let stamp = format!(
        "{year:04}{month:02}{day:02}-{:02}{:02}{:02}",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    );
    let base = Path::new("runs").join(format!("{name}-{stamp}"));
    if !base.exists() {
        return base;
    }
    (1..)
        .map(|k| PathBuf::from(format!("{}-{k}", base.display())))
        .find(|p| !p.exists())
        .unwrap_or(base)
}

/// Prepares, creates the run folder (resolved config first), steps and writes the outputs.
pub fn execute(
    cfg: &RunConfig,
    dir: &Path,
    progress: &dyn Progress,
    interrupt: &AtomicBool,
) -> Result<Simulated, RunError> {
    let prepared = Prepared::new(cfg)?;
    let folder = RunFolder::create(dir)?;
    folder.write("config.toml", cfg.to_toml().as_bytes())?;
    let layout = prepared.vehicle().telemetry_layout();
    let mcap = folder.path(TELEMETRY_MCAP);
    let mut tel = match Telemetry::start(cfg, Role::Combined, prepared.dt(), Some(&mcap), &layout) {
        Ok(t) => t,
        Err(e) => {
            let _ = folder.finish(false, &format!("telemetry failed to start: {e}"));
            return Err(e.into());
        }
    };
    let stepped = prepared.run_with(progress, interrupt, &mut tel);
    let report = tel.finish();
    let mut sim = match stepped {
        Ok(sim) => sim,
        Err(e) => {
            let _ = folder.finish(false, &format!("run failed: {e}"));
            return Err(e);
        }
    };
    sim.summary.telemetry = report;
    sim.write(&folder)?;
    Ok(sim)
}
