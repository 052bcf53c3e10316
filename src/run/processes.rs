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
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use crate::config::{CorePlan, RunConfig};
use crate::coupling::ipc::{IpcOptions, IpcTrack, IpcVehicle};
use crate::coupling::lockstep::{finish_vehicle, run_track, run_vehicle, RunEnd};
use crate::coupling::messages::ControlKind;
use crate::coupling::{CouplingError, TrackNode, VehicleNode};
use crate::error::RunError;
use crate::output::recorder::VehicleRecorder;
use crate::output::run_files::{csv_bound, max_rows, reserve_timeseries};
use crate::output::run_folder::RunFolder;
use crate::run::{
    record_track, sample_track, summarise, track_recorders, Progress, RunContext, Simulated,
    VEHICLE_CSV,
};
use crate::telemetry::inspect::merge_into;
use crate::telemetry::msgs::RunStatus;
use crate::telemetry::sample::TrackSampler;
use crate::telemetry::{Record, Role, Telemetry, VehicleLayout, TELEMETRY_MCAP, VEHICLE_MCAP};
use crate::track::beam::explicit::ThreadLayout;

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
    let plane = crate::track::steps_as_a_whole(cfg);
    let plan = cfg.coupling.core_plan(plane)?;
    let mut node_cfg = cfg.clone();
    node_cfg.integration.threads =
        cfg.coupling
            .resolved_track_threads(cfg.integration.threads, plane, plan);
    let mut track = TrackNode::new(&node_cfg)?;
    if let CorePlan::Shared { main, shared } = plan {
        // The rail thread hands its CPU to the vehicle after its (smaller) range, so that a
        // vehicle woken meanwhile runs at once (measured without the hand-over at a 20 µs
        // communication step: the track waits 58 % of the time).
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
    let dt = track.dt();
    // A folder that cannot be written refuses the vehicle at the handshake: it would
    // otherwise wait for a welcome that never comes.
    let folder = match RunFolder::create(dir) {
        Ok(f) => f,
        Err(e) => {
            let msg = format!("the track cannot write its run folder: {e}");
            let _ = port.refuse(track.refusal(&hello, &msg), &hello);
            return Err(e.into());
        }
    };
    // The space of timeseries.csv is set aside now: a disk too full for it fails here.
    let ready = folder
        .write("config.toml", cfg.to_toml().as_bytes())
        .and_then(|()| reserve_timeseries(&folder, cfg, track.n_steps(), dt, track.n_wheels()));
    if let Err(e) = ready {
        let msg = format!("the track cannot write its run folder: {e}");
        let _ = port.refuse(track.refusal(&hello, &msg), &hello);
        let _ = folder.finish(false, &format!("run not started: {e}"));
        return Err(e.into());
    }
    let mcap = folder.path(TELEMETRY_MCAP);
    let mut tel =
        match Telemetry::start(cfg, Role::Track, dt, Some(&mcap), &VehicleLayout::default()) {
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
    let mut recs = track_recorders(cfg, &track);
    progress.start(n_steps);
    let sampler = TrackSampler::new(n_steps, dt);
    let t_loop = Instant::now();
    let waited_before = port.waited();
    // On an error the loop has told the vehicle (unless the vehicle caused it).
    let stepped = run_track(
        &mut track,
        &mut port,
        |s| {
            let n = s.wheel.step;
            record_track(&mut recs, n, s.wheel, s.force, s.track);
            sample_track(&sampler, &mut tel, s.wheel, s.force, s.track);
        },
        |done| progress.update(done),
    );
    let wall = t_loop.elapsed().as_secs_f64();
    let transport_wait = port.waited() - waited_before;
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
            let e = RunError::from(e);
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
        transport_wait,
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
/// finish. With `track_pid` (the track process, when `railvib run` started both), a track
/// that dies before it answers ends the wait at once instead of after the connect timeout.
pub fn execute_vehicle(
    cfg: &RunConfig,
    opts: &IpcOptions,
    out: Option<&Path>,
    interrupt: Arc<AtomicBool>,
    track_pid: Option<u32>,
) -> Result<VehicleEnd, RunError> {
    cfg.validate()?;
    let plane = crate::track::steps_as_a_whole(cfg);
    let plan = cfg.coupling.core_plan(plane)?;
    let mut opts = opts.clone();
    opts.yield_while_spinning = matches!(plan, CorePlan::Shared { .. });
    let mut vehicle = VehicleNode::new(cfg);
    let mut port = IpcVehicle::open(&opts, Arc::clone(&interrupt))?;
    let welcome = port.handshake_with(vehicle.hello(), || match track_pid {
        Some(pid) if !crate::platform::process_alive(pid) => Err(CouplingError::PeerGone {
            peer: "track",
            pid,
            waiting_for: "the track's welcome",
            step: 0,
        }),
        _ => Ok(()),
    })?;
    vehicle.start(&welcome)?;
    if vehicle.track_substeps() > 1 && cfg.coupling.wait == crate::config::WaitStrategy::Hybrid {
        // Each answer is a whole interval of track steps away: sleep instead of spinning
        // through it on a CPU the rail threads need.
        port.set_spin(std::time::Duration::ZERO);
    }
    let n_steps = vehicle.n_steps();
    let h = vehicle.communication_step();
    let mcap = out.map(|d| d.join(VEHICLE_MCAP));
    let mut tel = match Telemetry::start(
        cfg,
        Role::Vehicle,
        h,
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
        h,
        cfg.output.timeseries_rate,
        vehicle.signal_names(),
    );
    // The space of vehicle.csv is set aside before the first step.
    let folder = match out.map(|dir| {
        let f = RunFolder::open_existing(dir)?;
        let rows = max_rows(n_steps, h, cfg.output.timeseries_rate);
        f.reserve(VEHICLE_CSV, csv_bound(rows, rec.width()))?;
        Ok::<_, crate::output::OutputError>(f)
    }) {
        None => None,
        Some(Ok(f)) => Some(f),
        Some(Err(e)) => {
            port.stop(
                ControlKind::Abort,
                0,
                &format!("the vehicle cannot write: {e}"),
            );
            return Err(e.into());
        }
    };
    if let CorePlan::Shared { shared, .. } = plan {
        // Only the stepping thread: the telemetry threads started above stay unpinned.
        if let Err(e) = crate::platform::pin_current_thread(shared) {
            eprintln!("railvib vehicle: cannot pin to CPU {shared} ({e}); it runs unpinned");
        }
    }
    let t0 = Instant::now();
    // On an error the loop has told the track (unless the track caused it).
    let stepped = run_vehicle(&mut vehicle, &mut port, |n, time, v| {
        if Telemetry::due(n, tel.every.vehicle) {
            tel.send(Record::Vehicle(v.telemetry_sample()));
        }
        rec.record(n, time, |row| v.signals_into(row));
    });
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
    let written = match &folder {
        Some(f) => f
            .write_with(VEHICLE_CSV, |w| rec.write_csv(w))
            .map_err(RunError::from),
        None => Ok(()),
    };
    let end = stepped?;
    if let Err(e) = written {
        port.stop(ControlKind::Abort, vehicle.step(), &e.to_string());
        return Err(e);
    }
    let steps = vehicle.step();
    let end = match end {
        // The outputs are complete: now the finish handshake.
        RunEnd::Completed => finish_vehicle(&mut port, steps)?,
        RunEnd::Interrupted => RunEnd::Interrupted,
    };
    Ok(VehicleEnd {
        end,
        steps,
        steps_planned: n_steps,
        wall,
    })
}
