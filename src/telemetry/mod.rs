//! Telemetry: decimated samples of a run, handed by the solver loop to a telemetry thread
//! through a bounded channel, and written by that thread to its sinks (the run's MCAP log,
//! ROS 2 topics).
//!
//! ```text
//!   solver loop ── try_send(Record) ──► [bounded channel] ──► telemetry thread ──► sinks
//!        ▲ (full: the record is dropped and counted)                │               MCAP file
//!        └──────────── rail buffers come back (no allocation) ◄─────┘               ROS 2
//! ```
//! The loop never blocks on I/O and never allocates: records are plain values except the rail
//! profile, whose buffer is taken from a pool that the telemetry thread refills. Telemetry
//! only reads the solver state, so results are identical with it on or off.

pub mod foxglove;
pub mod inspect;
pub mod mcap_sink;
pub mod msgs;
pub mod ros_sink;
pub mod sample;

use std::path::Path;
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;

use serde::Serialize;

use crate::config::RunConfig;
pub use crate::coupling::sample::{VehicleLayout, VehicleSample, MAX_BODIES};
use msgs::{Clock, ContactState, RailProfile, RunStatus, Time, VehicleState};

/// File name of the run's MCAP log in the run folder.
pub const TELEMETRY_MCAP: &str = "telemetry.mcap";
/// File name of the vehicle process's MCAP log, merged into [`TELEMETRY_MCAP`] at the end.
pub const VEHICLE_MCAP: &str = "vehicle_telemetry.mcap";

/// How often the telemetry thread drains the channel.
const POLL: std::time::Duration = std::time::Duration::from_millis(5);

/// Rail profile buffers in the pool (profiles in flight at once).
const RAIL_POOL: usize = 64;

/// Telemetry failures. They never change the physics; at start they stop the run before
/// stepping, later they are reported in the summary.
#[derive(Debug, thiserror::Error)]
pub enum TelemetryError {
    /// The MCAP log could not be written.
    #[error("MCAP log `{path}`: {message}")]
    Mcap {
        /// File.
        path: String,
        /// What failed.
        message: String,
    },
    /// ROS 2 (DDS) could not be started or used.
    #[error("ROS 2 telemetry: {0}; run with --no-ros (or telemetry.ros.enabled = false) to do without it")]
    Ros(String),
    /// The telemetry thread could not be started or ended abnormally.
    #[error("telemetry thread: {0}")]
    Thread(String),
}

/// Who publishes: the node role decides the ROS node name and which samples exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Track and vehicle in one process (`coupling.transport = "in_process"`).
    Combined,
    /// The track process: contact, rail profile, status, clock.
    Track,
    /// The vehicle process: vehicle state.
    Vehicle,
}

impl Role {
    /// ROS node name.
    pub fn node_name(self) -> &'static str {
        match self {
            Role::Combined => "railvib",
            Role::Track => "track",
            Role::Vehicle => "vehicle",
        }
    }
}

/// One rail profile sample; `displacement` comes from [`Telemetry::rail_buffer`].
#[derive(Debug, Clone, PartialEq)]
pub struct RailSample {
    /// Step.
    pub step: u64,
    /// Simulation time [s].
    pub time: f64,
    /// First sample position [m].
    pub x_start: f64,
    /// Spacing [m].
    pub dx: f64,
    /// Wheel positions [m] (first `n_wheels` used).
    pub wheels: [f64; crate::config::MAX_WHEELS],
    /// Wheels used.
    pub n_wheels: usize,
    /// Rail displacement at each sample [m].
    pub displacement: Vec<f64>,
}

/// What the solver loop hands to the telemetry thread.
// Records are moved through the channel by value: boxing the large vehicle sample would
// allocate in the solver loop.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// One wheel's contact.
    Contact(ContactState),
    /// The vehicle's bodies.
    Vehicle(VehicleSample),
    /// A rail profile.
    Rail(RailSample),
    /// Run progress.
    Status(RunStatus),
    /// Simulation clock.
    Clock(Clock),
}

/// A message as the sinks see it, with its topic.
#[derive(Debug, Clone, Copy)]
pub enum Msg<'a> {
    /// `<ns>/contact`.
    Contact(&'a ContactState),
    /// `<ns>/vehicle_state`.
    Vehicle(&'a VehicleState),
    /// `<ns>/rail_profile`.
    Rail(&'a RailProfile),
    /// `<ns>/status`.
    Status(&'a RunStatus),
    /// `/clock`.
    Clock(&'a Clock),
}

/// The topics, in a fixed order (index = [`Msg::topic_index`]).
pub const TOPICS: [&str; 5] = [
    "contact",
    "vehicle_state",
    "rail_profile",
    "status",
    "clock",
];

impl Msg<'_> {
    /// Index into [`TOPICS`].
    pub fn topic_index(&self) -> usize {
        match self {
            Msg::Contact(_) => 0,
            Msg::Vehicle(_) => 1,
            Msg::Rail(_) => 2,
            Msg::Status(_) => 3,
            Msg::Clock(_) => 4,
        }
    }

    /// Full topic name under `namespace` (`/clock` is global).
    pub fn topic(&self, namespace: &str) -> String {
        topic_name(namespace, self.topic_index())
    }

    /// Simulation time of the message [ns].
    pub fn stamp_nanos(&self) -> u64 {
        let t = match self {
            Msg::Contact(m) => m.stamp,
            Msg::Vehicle(m) => m.stamp,
            Msg::Rail(m) => m.stamp,
            Msg::Status(m) => m.stamp,
            Msg::Clock(m) => m.clock,
        };
        t.sec as u64 * 1_000_000_000 + t.nanosec as u64
    }
}

/// Full name of topic `index` of [`TOPICS`] under `namespace`.
pub fn topic_name(namespace: &str, index: usize) -> String {
    if index == 4 {
        return "/clock".into();
    }
    format!("{}/{}", namespace.trim_end_matches('/'), TOPICS[index])
}

/// A destination of telemetry messages, driven by the telemetry thread.
pub trait TelemetrySink: Send {
    /// Short name for reports (`"mcap"`, `"ros"`).
    fn name(&self) -> &'static str;
    /// True when the sink takes this kind of message (default: all).
    fn wants(&self, _msg: &Msg<'_>) -> bool {
        true
    }
    /// Writes one message. An error is counted; the sink stays in use.
    fn write(&mut self, msg: &Msg<'_>) -> Result<(), TelemetryError>;
    /// Flushes and closes (the MCAP log gets its summary and is renamed into place).
    fn finish(&mut self) -> Result<(), TelemetryError>;
}

/// What one sink did.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct SinkReport {
    /// `"mcap"` or `"ros"`.
    pub sink: String,
    /// Messages written.
    pub messages: u64,
    /// Messages that failed (e.g. a full DDS send window).
    pub failed: u64,
    /// First error, if any.
    pub error: Option<String>,
}

/// The telemetry part of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct TelemetryReport {
    /// Records handed to the telemetry thread.
    pub records: u64,
    /// Records dropped because the channel (or the rail-buffer pool) was full.
    pub dropped: u64,
    /// Per-sink counts.
    pub sinks: Vec<SinkReport>,
    /// Messages of the vehicle process's log merged into `telemetry.mcap`.
    pub merged_vehicle_messages: u64,
    /// CPU time the telemetry thread used [s] (encoding, compression, publishing).
    pub thread_cpu_time: f64,
}

/// CPU time of the calling thread [s].
fn thread_cpu_time() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes the timespec it is given.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc == 0 {
        ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
    } else {
        0.0
    }
}

/// Steps between samples of each signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Decimation {
    /// Contact.
    pub contact: u64,
    /// Vehicle.
    pub vehicle: u64,
    /// Rail profile.
    pub rail: u64,
    /// Status.
    pub status: u64,
    /// Clock.
    pub clock: u64,
}

/// Steps between samples for `rate` [Hz] at step `dt` [s] (at least 1).
fn every(dt: f64, rate: f64) -> u64 {
    ((1.0 / (rate * dt)).round() as u64).max(1)
}

impl Decimation {
    /// From the telemetry rates of `cfg` at step `dt`.
    pub fn new(cfg: &RunConfig, dt: f64) -> Self {
        let t = &cfg.telemetry;
        Self {
            contact: every(dt, t.contact_rate),
            vehicle: every(dt, t.vehicle_rate),
            rail: every(dt, t.rail_profile_rate),
            status: every(dt, t.status_rate),
            clock: every(dt, t.clock_rate),
        }
    }
}

/// The solver loop's end of the telemetry: decimation, the channel, the rail-buffer pool.
pub struct Telemetry {
    tx: Option<SyncSender<Record>>,
    pool: Option<Receiver<Vec<f64>>>,
    pool_tx: Option<mpsc::Sender<Vec<f64>>>,
    thread: Option<JoinHandle<(Vec<SinkReport>, f64)>>,
    records: u64,
    dropped: u64,
    /// Steps between samples of each signal.
    pub every: Decimation,
    /// Samples per rail profile.
    pub rail_points: usize,
    /// Rail profile window length [m].
    pub rail_length: f64,
}

impl Telemetry {
    /// No telemetry: every call is a no-op and [`Telemetry::active`] is false.
    pub fn off() -> Self {
        Self {
            tx: None,
            pool: None,
            pool_tx: None,
            thread: None,
            records: 0,
            dropped: 0,
            every: Decimation {
                contact: u64::MAX,
                vehicle: u64::MAX,
                rail: u64::MAX,
                status: u64::MAX,
                clock: u64::MAX,
            },
            rail_points: 0,
            rail_length: 0.0,
        }
    }

    /// Starts the sinks `cfg` asks for and the telemetry thread. `mcap_path` is the MCAP log
    /// (None: no log); `layout` names the vehicle's bodies. Fails before any stepping if a
    /// sink cannot start.
    pub fn start(
        cfg: &RunConfig,
        role: Role,
        dt: f64,
        mcap_path: Option<&Path>,
        layout: &VehicleLayout,
    ) -> Result<Self, TelemetryError> {
        let mut sinks: Vec<Box<dyn TelemetrySink>> = Vec::new();
        if let (true, Some(p)) = (cfg.telemetry.mcap, mcap_path) {
            sinks.push(Box::new(mcap_sink::McapSink::create(p, cfg, role)?));
        }
        let view = cfg.telemetry.mcap && cfg.telemetry.rail_view && role != Role::Vehicle;
        if let (true, Some(p)) = (view, mcap_path) {
            sinks.push(Box::new(foxglove::FoxgloveSink::create(
                &p.with_file_name(foxglove::RAIL_VIEW_MCAP),
                cfg.telemetry.rail_view_scale,
            )?));
        }
        if cfg.telemetry.ros.enabled {
            sinks.push(Box::new(ros_sink::RosSink::start(
                &cfg.telemetry.ros,
                role,
            )?));
        }
        if sinks.is_empty() {
            return Ok(Self::off());
        }
        Self::with_sinks(cfg, dt, sinks, layout.clone())
    }

    /// Starts the telemetry thread on given sinks.
    pub fn with_sinks(
        cfg: &RunConfig,
        dt: f64,
        sinks: Vec<Box<dyn TelemetrySink>>,
        layout: VehicleLayout,
    ) -> Result<Self, TelemetryError> {
        let t = &cfg.telemetry;
        let (tx, rx) = mpsc::sync_channel::<Record>(t.channel_capacity);
        let (pool_tx, pool_rx) = mpsc::channel::<Vec<f64>>();
        for _ in 0..RAIL_POOL {
            let _ = pool_tx.send(Vec::with_capacity(t.rail_profile_points));
        }
        let back = pool_tx.clone();
        let thread = std::thread::Builder::new()
            .name("railvib-telemetry".into())
            .spawn(move || drain(rx, back, sinks, layout))
            .map_err(|e| TelemetryError::Thread(format!("cannot spawn: {e}")))?;
        Ok(Self {
            tx: Some(tx),
            pool: Some(pool_rx),
            pool_tx: Some(pool_tx),
            thread: Some(thread),
            records: 0,
            dropped: 0,
            every: Decimation::new(cfg, dt),
            rail_points: t.rail_profile_points,
            rail_length: t.rail_profile_length,
        })
    }

    /// True when records go anywhere.
    #[inline]
    pub fn active(&self) -> bool {
        self.tx.is_some()
    }

    /// True when step `n` is a sample of a signal sampled every `every` steps.
    #[inline]
    pub fn due(n: u64, every: u64) -> bool {
        n.is_multiple_of(every)
    }

    /// Hands a record to the telemetry thread without waiting; a full channel drops it.
    #[inline]
    pub fn send(&mut self, r: Record) {
        let Some(tx) = &self.tx else { return };
        self.records += 1;
        match tx.try_send(r) {
            Ok(()) => {}
            Err(TrySendError::Full(r)) | Err(TrySendError::Disconnected(r)) => {
                self.dropped += 1;
                if let Record::Rail(s) = r {
                    // Keep the buffer in circulation.
                    self.recycle(s.displacement);
                }
            }
        }
    }

    fn recycle(&mut self, buf: Vec<f64>) {
        if let Some(p) = &self.pool_tx {
            let _ = p.send(buf);
        }
    }

    /// An empty rail profile buffer from the pool, or None (the sample is then dropped and
    /// counted) when every buffer is in flight.
    #[inline]
    pub fn rail_buffer(&mut self) -> Option<Vec<f64>> {
        let pool = self.pool.as_ref()?;
        match pool.try_recv() {
            Ok(mut b) => {
                b.clear();
                Some(b)
            }
            Err(_) => {
                self.records += 1;
                self.dropped += 1;
                None
            }
        }
    }

    /// Closes the channel, waits for the thread to write everything and close its sinks.
    /// None when telemetry was off.
    pub fn finish(mut self) -> Option<TelemetryReport> {
        self.tx.as_ref()?;
        self.tx = None;
        let (sinks, cpu) = match self.thread.take() {
            Some(h) => h.join().unwrap_or_else(|_| {
                let panicked = SinkReport {
                    sink: "thread".into(),
                    error: Some("the telemetry thread panicked".into()),
                    ..SinkReport::default()
                };
                (vec![panicked], 0.0)
            }),
            None => (Vec::new(), 0.0),
        };
        Some(TelemetryReport {
            records: self.records,
            dropped: self.dropped,
            sinks,
            merged_vehicle_messages: 0,
            thread_cpu_time: cpu,
        })
    }
}

/// The telemetry thread: turns records into messages and writes them to every sink.
fn drain(
    rx: Receiver<Record>,
    pool: mpsc::Sender<Vec<f64>>,
    mut sinks: Vec<Box<dyn TelemetrySink>>,
    layout: VehicleLayout,
) -> (Vec<SinkReport>, f64) {
    let mut reports: Vec<SinkReport> = sinks
        .iter()
        .map(|s| SinkReport {
            sink: s.name().into(),
            ..SinkReport::default()
        })
        .collect();
    let mut vehicle = VehicleState {
        body_names: layout.bodies.clone(),
        suspension_names: layout.suspensions.clone(),
        ..VehicleState::default()
    };
    let mut rail = RailProfile::default();
    let mut emit = |msg: Msg<'_>, sinks: &mut Vec<Box<dyn TelemetrySink>>| {
        for (s, r) in sinks.iter_mut().zip(reports.iter_mut()) {
            if !s.wants(&msg) {
                continue;
            }
            match s.write(&msg) {
                Ok(()) => r.messages += 1,
                Err(e) => {
                    r.failed += 1;
                    if r.error.is_none() {
                        r.error = Some(e.to_string());
                    }
                }
            }
        }
    };
    // Drain in batches every POLL instead of blocking in recv: a blocked receiver makes every
    // send a futex wake-up (a syscall on the solver thread, a context switch on a busy core).
    let mut batch = Vec::with_capacity(1024);
    let mut open = true;
    while open {
        loop {
            match rx.try_recv() {
                Ok(r) => batch.push(r),
                Err(mpsc::TryRecvError::Empty) => break,
                Err(mpsc::TryRecvError::Disconnected) => {
                    open = false;
                    break;
                }
            }
        }
        if batch.is_empty() && open {
            std::thread::sleep(POLL);
            continue;
        }
        for rec in batch.drain(..) {
            match rec {
                Record::Contact(m) => emit(Msg::Contact(&m), &mut sinks),
                Record::Status(m) => emit(Msg::Status(&m), &mut sinks),
                Record::Clock(m) => emit(Msg::Clock(&m), &mut sinks),
                Record::Vehicle(s) => {
                    let (nb, ns) = (layout.bodies.len(), layout.suspensions.len());
                    vehicle.stamp = Time::from_seconds(s.time);
                    vehicle.step = s.step;
                    vehicle.displacement.clear();
                    vehicle
                        .displacement
                        .extend_from_slice(&s.displacement[..nb]);
                    vehicle.velocity.clear();
                    vehicle.velocity.extend_from_slice(&s.velocity[..nb]);
                    vehicle.acceleration.clear();
                    vehicle
                        .acceleration
                        .extend_from_slice(&s.acceleration[..nb]);
                    vehicle.suspension_force.clear();
                    vehicle
                        .suspension_force
                        .extend_from_slice(&s.suspension_force[..ns]);
                    emit(Msg::Vehicle(&vehicle), &mut sinks);
                }
                Record::Rail(s) => {
                    rail.stamp = Time::from_seconds(s.time);
                    rail.step = s.step;
                    rail.x_start = s.x_start;
                    rail.dx = s.dx;
                    rail.wheel_positions.clear();
                    rail.wheel_positions
                        .extend_from_slice(&s.wheels[..s.n_wheels]);
                    // Swap the sample's buffer in and hand the previous one back to the pool.
                    let old = std::mem::replace(&mut rail.displacement, s.displacement);
                    emit(Msg::Rail(&rail), &mut sinks);
                    let _ = pool.send(old);
                }
            }
        }
    }
    for (s, r) in sinks.iter_mut().zip(reports.iter_mut()) {
        if let Err(e) = s.finish() {
            r.failed += 1;
            if r.error.is_none() {
                r.error = Some(e.to_string());
            }
        }
    }
    (reports, thread_cpu_time())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A sink that stores the topics and stamps it receives, and can be made slow.
    struct Probe {
        seen: Arc<Mutex<Vec<(usize, u64)>>>,
        delay: std::time::Duration,
    }

    impl TelemetrySink for Probe {
        fn name(&self) -> &'static str {
            "probe"
        }
        fn write(&mut self, msg: &Msg<'_>) -> Result<(), TelemetryError> {
            std::thread::sleep(self.delay);
            self.seen
                .lock()
                .unwrap()
                .push((msg.topic_index(), msg.stamp_nanos()));
            Ok(())
        }
        fn finish(&mut self) -> Result<(), TelemetryError> {
            Ok(())
        }
    }

    fn contact(step: u64) -> Record {
        Record::Contact(ContactState {
            stamp: Time::from_nanos(step),
            step,
            ..ContactState::default()
        })
    }

    #[test]
    fn every_record_arrives_in_order_when_the_channel_has_room() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let sink = Probe {
            seen: Arc::clone(&seen),
            delay: std::time::Duration::ZERO,
        };
        let cfg = RunConfig::default();
        let mut t =
            Telemetry::with_sinks(&cfg, 1e-6, vec![Box::new(sink)], VehicleLayout::default())
                .unwrap();
        for n in 0..1000 {
            t.send(contact(n));
            if n % 100 == 0 {
                let mut b = t.rail_buffer().unwrap();
                b.extend_from_slice(&[1.0, 2.0]);
                t.send(Record::Rail(RailSample {
                    step: n,
                    time: n as f64 * 1e-9,
                    x_start: 0.0,
                    dx: 1.0,
                    wheels: [0.0; 8],
                    n_wheels: 1,
                    displacement: b,
                }));
            }
        }
        let rep = t.finish().unwrap();
        assert_eq!(rep.records, 1010);
        assert_eq!(rep.dropped, 0);
        assert_eq!(rep.sinks[0].messages, 1010);
        let seen = seen.lock().unwrap();
        let contacts: Vec<u64> = seen.iter().filter(|s| s.0 == 0).map(|s| s.1).collect();
        assert_eq!(contacts, (0..1000).collect::<Vec<_>>());
        assert_eq!(seen.iter().filter(|s| s.0 == 2).count(), 10);
    }

    #[test]
    fn a_slow_sink_drops_records_and_counts_them_without_blocking() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let sink = Probe {
            seen: Arc::clone(&seen),
            delay: std::time::Duration::from_millis(2),
        };
        let mut cfg = RunConfig::default();
        cfg.telemetry.channel_capacity = 16;
        let mut t =
            Telemetry::with_sinks(&cfg, 1e-6, vec![Box::new(sink)], VehicleLayout::default())
                .unwrap();
        let t0 = std::time::Instant::now();
        for n in 0..500 {
            t.send(contact(n));
        }
        // 500 sends into a 2 ms/message sink: blocking would take ≥ 1 s.
        assert!(t0.elapsed() < std::time::Duration::from_millis(200));
        let rep = t.finish().unwrap();
        assert_eq!(rep.records, 500);
        assert!(rep.dropped > 400, "dropped {}", rep.dropped);
        assert_eq!(rep.sinks[0].messages + rep.dropped, 500);
        assert_eq!(seen.lock().unwrap().len() as u64, rep.sinks[0].messages);
    }

    #[test]
    fn decimation_follows_the_rates() {
        let cfg = RunConfig::default();
        let d = Decimation::new(&cfg, 7.6e-7);
        assert_eq!(d.contact, 132);
        assert_eq!(d.rail, 2632);
        assert_eq!(d.clock, 1316);
    }
}
