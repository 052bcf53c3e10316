//! One run of a case: set-up (models, handshake, static equilibrium), the lockstep loop, and
//! the run folder.
//!
//! ```text
//!   prepare(cfg) ──► Prepared ──run(progress, interrupt)──► Simulated ──write(folder)──► files
//!   (errors here leave no folder)      (folder marked INCOMPLETE while stepping)
//! ```

pub mod cantilever;
pub mod contact;
pub mod energy;
pub mod mesh;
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
use crate::output::recorder::{Recorder, TimeRow, VehicleRecorder};
use crate::output::run_files::{reserve_timeseries, write_run, RunFiles};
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
pub use crate::output::run_files::VEHICLE_CSV;

/// Track-side recording of one step for every wheel: the interface messages, the track
/// node's contact samples and the rail acceleration.
#[inline]
pub(crate) fn record_track(
    recs: &mut [Recorder],
    n: u64,
    ws: &WheelState,
    f: &InterfaceForce,
    track: &TrackNode,
) {
    for ((i, rec), s) in recs.iter_mut().enumerate().zip(track.samples()) {
        rec.record(
            n,
            TimeRow {
                t: ws.time,
                x: ws.x[i],
                force: s.force,
                z_wheel: ws.z[i],
                z_rail: f.z_rail[i],
                a_rail: track.rail_acceleration(i),
                in_contact: u8::from(s.in_contact),
                contact_length: s.length,
                peak_pressure: s.peak_pressure,
                tangential_force: s.tangential_force,
                irregularity: s.irregularity,
            },
        );
    }
}

/// Track-side telemetry of one step from what the track node hands on: its contact samples
/// and, when one is due, the rail profile over the window the sampler asks for.
#[inline]
pub(crate) fn sample_track(
    sampler: &TrackSampler,
    tel: &mut Telemetry,
    ws: &WheelState,
    f: &InterfaceForce,
    track: &TrackNode,
) {
    sampler.after_step(tel, ws, f, track.samples());
    if let Some(w) = sampler.rail_window(tel, ws, track.rail_extent()) {
        sampler.send_rail(tel, ws, &w, |buf| track.rail_profile_into(&w, buf));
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
            let r = if track.has_contact_geometry() {
                r.with_contact_geometry()
            } else {
                r
            };
            if cfg.excitation.is_empty() {
                r
            } else {
                r.with_excitation()
            }
        })
        .collect()
}

/// What a track-side run knows about how it was run.
pub(crate) struct RunContext {
    pub(crate) end: RunEnd,
    pub(crate) wall: f64,
    pub(crate) setup_time: f64,
    pub(crate) transport: String,
    /// Wall time the track waited for the vehicle's messages [s].
    pub(crate) transport_wait: f64,
}

/// The part of the analysis window [w0, w1] that a run which stopped at `t_end` reached
/// (`RunFigures::analysis_window_covered`).
fn window_covered(w0: f64, w1: f64, t_end: f64) -> Option<[f64; 2]> {
    (t_end > w0).then(|| [w0, w1.min(t_end)])
}

/// What the window's figures of an interrupted run are (for `INCOMPLETE` and the console).
pub fn window_note(run: &crate::output::summary::RunFigures) -> String {
    let [w0, w1] = run.analysis_window;
    match run.analysis_window_covered {
        Some([_, b]) if b >= w1 => format!("the analysis window {w0} … {w1} s was complete"),
        Some([_, b]) => format!(
            "the analysis window {w0} … {w1} s is covered only to {b:.6} s: its statistics and \
             spectrum are partial figures of that part"
        ),
        None => format!(
            "it stopped before the analysis window {w0} … {w1} s: the window has no figures"
        ),
    }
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
        analysis_window_covered: window_covered(w0, w1, steps as f64 * dt),
        speed_in_window: speed,
        sleeper_passing_frequency: speed / d,
        mesh_passing_frequency: speed / h,
        static_wheel_load: static_load,
        spectrum_resolution: spectrum.df,
        transport: ctx.transport.clone(),
        vehicle_model: track_node.vehicle_model().to_string(),
        communication_step: track_node.communication_step(),
        interface: track_node.interface_kind().name().into(),
        exchanges: track_node.exchanges_done(),
        substeps_per_exchange: track_node.substeps(),
        transport_wait_share: if wall > 0.0 {
            ctx.transport_wait / wall
        } else {
            0.0
        },
    };
    let n = recs.len();
    let mut wheels: Vec<_> = recs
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
    if !cfg.excitation.is_empty() {
        let ectx = cfg.excitation_context();
        let radius = |e: &crate::config::excitation::Excitation| {
            e.wheel_radius().unwrap_or(ectx.wheel_radius)
        };
        for (i, (w, r)) in wheels.iter_mut().zip(recs).enumerate() {
            let start = ectx.paths.get(i).map_or(f64::NAN, |p| p.0);
            w.impacts =
                crate::output::excitation::impacts(r, dt, &cfg.excitation, i, n, start, &radius);
        }
    }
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
        let mut vrec = VehicleRecorder::new(
            self.track.n_exchanges(),
            self.track.communication_step(),
            rate,
            self.vehicle.signal_names(),
        );
        // The vehicle's telemetry in exchanges (it is sampled at the exchanges).
        let vehicle_every =
            crate::telemetry::Decimation::new(&cfg, self.track.communication_step()).vehicle;
        progress.start(n_steps);
        let sampler = TrackSampler::new(n_steps, dt);
        let t0 = Instant::now();
        let mut port = InProcess::new(&mut self.vehicle, interrupt);
        let stepped = run_track(
            &mut self.track,
            &mut port,
            |s| {
                let n = s.wheel.step;
                sample_track(&sampler, tel, s.wheel, s.force, s.track);
                let vehicle = s.peer.vehicle();
                if s.exchange_end && Telemetry::due(s.exchange, vehicle_every) {
                    tel.send(Record::Vehicle(vehicle.telemetry_sample()));
                }
                record_track(&mut recs, n, s.wheel, s.force, s.track);
                if s.exchange_end {
                    vrec.record(s.exchange, vehicle.record_time(), |row| {
                        vehicle.signals_into(row)
                    });
                }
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
            transport_wait: 0.0,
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
    /// marks it complete (or records why not): see [`crate::output::run_files`].
    pub fn write(&self, folder: &RunFolder) -> Result<(), OutputError> {
        let incomplete = match self.end {
            RunEnd::Completed => None,
            RunEnd::Interrupted => Some(format!(
                "interrupted after {} of {} steps; outputs cover t = 0 … {:.6} s; {}",
                self.summary.run.steps,
                self.summary.run.steps_planned,
                self.summary.run.simulated_time,
                window_note(&self.summary.run)
            )),
        };
        // The surfaces are rebuilt from the config; a CSV changed since the run costs
        // `roughness.csv` only, never the run's other files.
        let roughness = roughness_reports(&self.cfg).unwrap_or_else(|e| {
            eprintln!("railvib: roughness.csv not written: {e}");
            Vec::new()
        });
        write_run(
            folder,
            &RunFiles {
                roughness: &roughness,
                cfg: &self.cfg,
                recorders: &self.recorders,
                vehicle: self.vehicle.as_ref(),
                spectra: &self.spectra,
                summary: &self.summary,
                incomplete,
            },
        )
    }
}

/// What the roughness entries of `cfg` synthesise (the track builds the same surfaces, bit
/// for bit, from the same entries and wheel starts), for `roughness.csv`.
pub fn roughness_reports(
    cfg: &RunConfig,
) -> Result<Vec<crate::contact::irregularity::RoughnessReport>, String> {
    if !cfg
        .excitation
        .iter()
        .any(|e| matches!(e, crate::config::excitation::Excitation::Roughness(_)))
    {
        return Ok(Vec::new());
    }
    let ctx = cfg.excitation_context();
    let starts: Vec<f64> = ctx.paths.iter().map(|p| p.0).collect();
    let patch = match cfg.track.model {
        crate::config::TrackModelKind::Beam => cfg.contact.patch_length,
        crate::config::TrackModelKind::Plane => 0.0,
    };
    crate::contact::Surface::build(&cfg.excitation, &ctx, &starts, patch).map(|(_, r)| r)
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
    // The CSVs' space is set aside before the first step: a disk too full fails now.
    let reserved = reserve_timeseries(
        &folder,
        cfg,
        prepared.n_steps(),
        prepared.dt(),
        prepared.track().n_wheels(),
    )
    .and_then(|()| {
        let v = prepared.vehicle();
        let rows = crate::output::run_files::max_rows(
            v.n_steps(),
            v.communication_step(),
            cfg.output.timeseries_rate,
        );
        folder.reserve(
            VEHICLE_CSV,
            crate::output::run_files::csv_bound(rows, v.signal_names().len() + 1),
        )
    });
    if let Err(e) = reserved {
        let _ = folder.finish(false, &format!("run not started: {e}"));
        return Err(e.into());
    }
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
