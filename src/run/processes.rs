//! The two node processes of a run: `railvib track` (owns the run folder, records the interface
//! signals, writes the summary) and `railvib vehicle` (records its own signals into
//! `vehicle.csv`), coupled over the iceoryx2 transport of [`crate::coupling::ipc`].
//!
//! ```text
//!   track                                       vehicle
//!   open services, wait for hello  ◄──hello──   open services, hello every 100 ms
//!   accept: Δt, static equilibrium
//!   create the run folder, config.toml
//!                                  ──welcome──► start from the static state
//!   for n: receive WheelState{n}   ◄──────────  send WheelState{n}
//!          contact, send force{n}  ──────────►  receive, advance
//!          advance the rail
//!   wait for the finish            ◄─finish───  write vehicle.csv, send finish
//!   answer it, write the outputs   ──finish───► exit 0
//! ```

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::config::{CorePlan, RunConfig};
use crate::coupling::in_process::RunEnd;
use crate::coupling::ipc::{IpcOptions, IpcTrack, IpcVehicle};
use crate::coupling::messages::{ControlKind, WheelState};
use crate::coupling::{TrackNode, VehicleNode};
use crate::error::{CouplingError, RunError};
use crate::output::recorder::{Recorder, VehicleRecorder};
use crate::output::run_folder::RunFolder;
use crate::run::{
    record_track, sample_track, summarise, track_recorders, Progress, RunContext, Simulated,
    PROGRESS_EVERY, VEHICLE_CSV,
};
use crate::telemetry::inspect::merge_into;
use crate::telemetry::msgs::RunStatus;
use crate::telemetry::sample::TrackSampler;
use crate::telemetry::{Record, Role, Telemetry, VehicleLayout, TELEMETRY_MCAP, VEHICLE_MCAP};
use crate::track::beam::explicit::ThreadLayout;

/// Steps between checks of the interrupt flag inside the loops.
const INTERRUPT_EVERY: u64 = 1024;

/// True when the error comes from the peer (so this side must not send an abort back).
fn peer_caused(e: &RunError) -> bool {
    matches!(
        e,
        RunError::Coupling(
            CouplingError::PeerAborted { .. }
                | CouplingError::PeerDied { .. }
                | CouplingError::PeerGone { .. }
                | CouplingError::PeerInterrupted { .. }
        )
    )
}

/// How a receive ended when it did not deliver a message but the run should stop cleanly.
fn interruption(e: &CouplingError) -> bool {
    matches!(
        e,
        CouplingError::Interrupted { .. } | CouplingError::PeerInterrupted { .. }
    )
}

/// Runs the track node of a two-process run: waits for a vehicle on the run's services
/// (`announce` is called once the services are open), steps in lockstep, and writes the run
/// folder `dir` (marked incomplete if the run does not finish).
pub fn execute_track(
    cfg: &RunConfig,
    opts: &IpcOptions,
    dir: &Path,
    progress: &dyn Progress,
    interrupt: Arc<AtomicBool>,
    announce: &dyn Fn(),
) -> Result<Simulated, RunError> {
    cfg.validate()?;
    let plane = cfg.track.model == crate::config::TrackModelKind::Plane;
    let plan = cfg.coupling.core_plan(plane)?;
    let mut node_cfg = cfg.clone();
    node_cfg.integration.threads =
        cfg.coupling
            .resolved_track_threads(cfg.integration.threads, plane, plan);
    let mut track = TrackNode::new(&node_cfg)?;
    if let CorePlan::Shared { main, shared } = plan {
        track.set_thread_layout(ThreadLayout {
            main_share: Some(cfg.coupling.shared_core_main_share),
            cpus: Some((main, shared)),
            yield_after_range: true,
        });
    }
    let mut port = IpcTrack::open(opts, Arc::clone(&interrupt))?;
    announce();
    let hello = port.wait_hello()?;
    let t0 = Instant::now();
    let welcome = match track.accept(&hello) {
        Ok(w) => w,
        Err(e) => {
            let _ = port.refuse(track.refusal(&hello, &e.to_string()), &hello);
            return Err(e.into());
        }
    };
    let folder = RunFolder::create(dir)?;
    folder.write("config.toml", cfg.to_toml().as_bytes())?;
    let mcap = folder.path(TELEMETRY_MCAP);
    let mut tel = match Telemetry::start(
        cfg,
        Role::Track,
        track.dt(),
        Some(&mcap),
        &VehicleLayout::default(),
    ) {
        Ok(t) => t,
        Err(e) => {
            let msg = format!("the track's telemetry failed to start: {e}");
            let _ = port.refuse(track.refusal(&hello, &msg), &hello);
            let _ = folder.finish(false, &msg);
            return Err(e.into());
        }
    };
    port.send_welcome(welcome, &hello)?;
    let setup_time = t0.elapsed().as_secs_f64();

    let n_steps = track.n_steps();
    let dt = track.dt();
    let mut recs = track_recorders(cfg, &track);
    progress.start(n_steps);
    let sampler = TrackSampler::new(n_steps, dt);
    let t_loop = Instant::now();
    let stepped = track_loop(
        &mut track,
        &mut port,
        &mut recs,
        progress,
        &interrupt,
        (&sampler, &mut tel),
    );
    let wall = t_loop.elapsed().as_secs_f64();
    progress.update(track.step());
    progress.finish();
    let state = match &stepped {
        Ok(RunEnd::Completed) => RunStatus::STATE_COMPLETE,
        Ok(RunEnd::Interrupted) => RunStatus::STATE_INTERRUPTED,
        Err(_) => RunStatus::STATE_FAILED,
    };
    sampler.finish(&mut tel, track.step(), state);
    let mut report = tel.finish();
    let end = match stepped {
        Ok(end) => end,
        Err(e) => {
            if !peer_caused(&e) {
                port.stop(ControlKind::Abort, track.step(), &e.to_string());
            }
            let _ = folder.finish(false, &format!("run failed: {e}"));
            return Err(e);
        }
    };
    // The vehicle wrote its log before it said finish: fold it into the run's log.
    let merged = merge_vehicle_log(&folder);
    if let (Some(r), Some(n)) = (report.as_mut(), merged) {
        r.merged_vehicle_messages = n;
    }
    let ctx = RunContext {
        end,
        wall,
        setup_time,
        transport: format!("iceoryx2 processes ({:?} wait, {plan})", cfg.coupling.wait)
            .to_lowercase(),
    };
    let (spectra, mut summary) = summarise(cfg, &track, &recs, &ctx);
    summary.telemetry = report;
    let sim = Simulated {
        cfg: cfg.clone(),
        recorders: recs,
        vehicle: None,
        spectra,
        summary,
        end,
    };
    sim.write(&folder)?;
    Ok(sim)
}

/// Merges the vehicle process's MCAP log of `folder` (if it wrote a complete one) into the
/// run's `telemetry.mcap`; returns the messages merged. A failure leaves both files as they
/// are and is reported on stderr.
pub fn merge_vehicle_log(folder: &RunFolder) -> Option<u64> {
    let part = folder.path(VEHICLE_MCAP);
    let target = folder.path(TELEMETRY_MCAP);
    if !part.exists() || !target.exists() {
        return None;
    }
    match merge_into(&target, &part) {
        Ok(n) => Some(n),
        Err(e) => {
            eprintln!("railvib: could not merge {VEHICLE_MCAP} into {TELEMETRY_MCAP}: {e}");
            None
        }
    }
}

fn track_loop(
    track: &mut TrackNode,
    port: &mut IpcTrack,
    recs: &mut [Recorder],
    progress: &dyn Progress,
    interrupt: &AtomicBool,
    (sampler, tel): (&TrackSampler, &mut Telemetry),
) -> Result<RunEnd, RunError> {
    let n_steps = track.n_steps();
    for n in 0..n_steps {
        if n % INTERRUPT_EVERY == 0 && interrupt.load(Ordering::Relaxed) {
            port.stop(
                ControlKind::Interrupted,
                n,
                "the track was interrupted (SIGINT/SIGTERM)",
            );
            return Ok(RunEnd::Interrupted);
        }
        let ws = match port.receive_wheel_state(n) {
            Ok(ws) => ws,
            Err(e @ CouplingError::Interrupted { .. }) => {
                port.stop(ControlKind::Interrupted, n, &e.to_string());
                return Ok(RunEnd::Interrupted);
            }
            Err(CouplingError::PeerInterrupted { .. }) => return Ok(RunEnd::Interrupted),
            Err(e) => return Err(e.into()),
        };
        let f = track.contact(&ws)?;
        // The force goes out from the beam's last rail thread at the start of its range
        // (under shared-core placement: on the vehicle's CPU, which reads it next), so the
        // send is off the main thread. The plane track sends first and then steps, so the
        // vehicle's step overlaps the plane's.
        let mut sent = Ok(());
        let sender = port.force_sender();
        track.advance_with(&mut || sent = sender.send(&f));
        sent?;
        if !f.finite() || !ws.finite() {
            return Err(RunError::Diverged {
                step: n,
                time: ws.time,
                what: "the contact force",
            });
        }
        record_track(recs, n, &ws, &f, track);
        sample_track(sampler, tel, &ws, &f, track);
        if (n + 1) % PROGRESS_EVERY == 0 {
            progress.update(n + 1);
        }
    }
    match port.finish(n_steps) {
        Ok(()) => Ok(RunEnd::Completed),
        Err(e) if interruption(&e) => Ok(RunEnd::Interrupted),
        Err(e) => Err(e.into()),
    }
}

/// How the vehicle node's run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleEnd {
    /// Completed or interrupted.
    pub end: RunEnd,
    /// Steps taken.
    pub steps: u64,
    /// Steps planned by the track.
    pub steps_planned: u64,
    /// Wall time of the stepping loop [s].
    pub wall: f64,
}

/// Runs the vehicle node of a two-process run: handshakes with the track on the run's
/// services, steps in lockstep, and writes `vehicle.csv` into `out` (if given) before saying
/// finish.
pub fn execute_vehicle(
    cfg: &RunConfig,
    opts: &IpcOptions,
    out: Option<&Path>,
    interrupt: Arc<AtomicBool>,
) -> Result<VehicleEnd, RunError> {
    cfg.validate()?;
    let plane = cfg.track.model == crate::config::TrackModelKind::Plane;
    let plan = cfg.coupling.core_plan(plane)?;
    let mut opts = opts.clone();
    opts.yield_while_spinning = matches!(plan, CorePlan::Shared { .. });
    let mut vehicle = VehicleNode::new(cfg);
    let mut port = IpcVehicle::open(&opts, Arc::clone(&interrupt))?;
    let welcome = port.handshake(vehicle.hello())?;
    vehicle.start(&welcome)?;
    let n_steps = vehicle.n_steps();
    let mcap = out.map(|d| d.join(VEHICLE_MCAP));
    let mut tel = match Telemetry::start(
        cfg,
        Role::Vehicle,
        welcome.dt,
        mcap.as_deref(),
        &vehicle.telemetry_layout(),
    ) {
        Ok(t) => t,
        Err(e) => {
            let msg = format!("the vehicle's telemetry failed to start: {e}");
            port.stop(ControlKind::Abort, 0, &msg);
            return Err(e.into());
        }
    };
    let mut rec = VehicleRecorder::new(
        n_steps,
        welcome.dt,
        cfg.output.timeseries_rate,
        vehicle.signal_names(),
    );
    if let CorePlan::Shared { shared, .. } = plan {
        // Only the stepping thread: the telemetry threads started above stay unpinned.
        if let Err(e) = crate::platform::pin_current_thread(shared) {
            eprintln!("railvib vehicle: cannot pin to CPU {shared} ({e}); it runs unpinned");
        }
    }
    let t0 = Instant::now();
    let stepped = vehicle_loop(&mut vehicle, &mut port, &mut rec, &interrupt, &mut tel);
    let wall = t0.elapsed().as_secs_f64();
    // The log is complete before the track hears finish (it merges the log then).
    let report = tel.finish();
    if let Some(r) = report.filter(|r| r.dropped > 0 || r.sinks.iter().any(|s| s.failed > 0)) {
        eprintln!(
            "railvib vehicle: telemetry dropped {} of {} records; sinks: {:?}",
            r.dropped, r.records, r.sinks
        );
    }
    // The vehicle's signals so far, whatever happened (the track marks the folder).
    let written = match out {
        Some(dir) => RunFolder::open_existing(dir)
            .and_then(|f| f.write_with(VEHICLE_CSV, |w| rec.write_csv(w)))
            .map_err(RunError::from),
        None => Ok(()),
    };
    let end = match stepped {
        Ok(end) => end,
        Err(e) => {
            if !peer_caused(&e) {
                port.stop(ControlKind::Abort, vehicle.step(), &e.to_string());
            }
            return Err(e);
        }
    };
    if let Err(e) = written {
        port.stop(ControlKind::Abort, vehicle.step(), &e.to_string());
        return Err(e);
    }
    let steps = vehicle.step();
    match end {
        RunEnd::Completed => match port.finish(steps) {
            Ok(()) => {}
            Err(e) if interruption(&e) => {
                return Ok(VehicleEnd {
                    end: RunEnd::Interrupted,
                    steps,
                    steps_planned: n_steps,
                    wall,
                })
            }
            Err(e) => return Err(e.into()),
        },
        RunEnd::Interrupted => {}
    }
    Ok(VehicleEnd {
        end,
        steps,
        steps_planned: n_steps,
        wall,
    })
}

fn vehicle_loop(
    vehicle: &mut VehicleNode,
    port: &mut IpcVehicle,
    rec: &mut VehicleRecorder,
    interrupt: &AtomicBool,
    tel: &mut Telemetry,
) -> Result<RunEnd, RunError> {
    let n_steps = vehicle.n_steps();
    let mut ws: WheelState = vehicle.wheel_state();
    if n_steps > 0 {
        port.send_wheel_state(&ws)?;
    }
    for n in 0..n_steps {
        if n % INTERRUPT_EVERY == 0 && interrupt.load(Ordering::Relaxed) {
            port.stop(
                ControlKind::Interrupted,
                n,
                "the vehicle was interrupted (SIGINT/SIGTERM)",
            );
            return Ok(RunEnd::Interrupted);
        }
        let f = match port.receive_force(n) {
            Ok(f) => f,
            Err(e @ CouplingError::Interrupted { .. }) => {
                port.stop(ControlKind::Interrupted, n, &e.to_string());
                return Ok(RunEnd::Interrupted);
            }
            Err(CouplingError::PeerInterrupted { .. }) => return Ok(RunEnd::Interrupted),
            Err(e) => return Err(e.into()),
        };
        vehicle.advance(&f)?;
        // The next state goes out before the bookkeeping: the track waits for it.
        let time = ws.time;
        if n + 1 < n_steps {
            ws = vehicle.wheel_state();
            port.send_wheel_state(&ws)?;
        }
        if Telemetry::due(n, tel.every.vehicle) {
            tel.send(Record::Vehicle(vehicle.telemetry_sample()));
        }
        rec.record(n, time, |row| vehicle.signals_into(row));
    }
    Ok(RunEnd::Completed)
}
