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
use msgs::{Clock, ContactState, Header, RailProfile, RunStatus, Time, VehicleState, TRACK_FRAME};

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
            Msg::Contact(m) => m.header.stamp,
            Msg::Vehicle(m) => m.header.stamp,
            Msg::Rail(m) => m.header.stamp,
            Msg::Status(m) => m.header.stamp,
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
    /// The sampling of each topic (in `summary.json` under `sample_rates`, with the CSVs).
    #[serde(skip)]
    pub streams: Vec<StreamRate>,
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

/// How every sampled stream chooses its steps (the run's `sample_rates` in `summary.json`
/// and the MCAP metadata record [`mcap_sink::RATES_METADATA_NAME`] quote it).
pub const SAMPLING_RULE: &str = "step n (at n·Δt) is a sample when floor((n + 1/2)·rate·Δt) > \
floor((n − 1/2)·rate·Δt), in double precision as written: the step nearest to each k/rate, \
k = 0, 1, … (where k/rate falls halfway between two steps, the rounding of rate·Δt picks \
one), every step when rate·Δt ≥ 1; the mean rate is the configured rate exactly (1/Δt \
above it), each sample is within Δt/2 of k/rate, and samples are ⌊1/(rate·Δt)⌋ or \
⌈1/(rate·Δt)⌉ steps apart";

/// Which steps of a stepping with steps of Δt a signal sampled at a rate takes
/// ([`SAMPLING_RULE`]): the step nearest to each sample time k/rate, so the rate is exact on
/// average although Δt does not divide 1/rate (a whole number of steps between samples would
/// make 10 kHz at Δt = 7.6e-7 s 9 968 Hz). Deciding costs two multiplications and no state:
/// both processes and the in-process run take the same steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// rate·Δt: samples per step.
    per_step: f64,
    rate: f64,
    dt: f64,
}

impl Default for Schedule {
    /// [`Schedule::NEVER`].
    fn default() -> Self {
        Self::NEVER
    }
}

impl Schedule {
    /// No step is ever due.
    pub const NEVER: Self = Self {
        per_step: 0.0,
        rate: 0.0,
        dt: 0.0,
    };

    /// The schedule of `rate` [Hz] over steps of `dt` [s].
    pub fn new(rate: f64, dt: f64) -> Self {
        Self {
            per_step: rate * dt,
            rate,
            dt,
        }
    }

    /// True when step `n` is a sample.
    #[inline]
    pub fn due(self, n: u64) -> bool {
        let p = self.per_step;
        if p >= 1.0 {
            return true;
        }
        let x = n as f64;
        ((x + 0.5) * p).floor() > ((x - 0.5) * p).floor()
    }

    /// Samples among the steps 0 … `steps` − 1 (the same count as [`Schedule::due`] gives).
    pub fn count(self, steps: u64) -> u64 {
        let p = self.per_step;
        if steps == 0 || p.is_nan() || p <= 0.0 {
            0
        } else if p >= 1.0 {
            steps
        } else {
            // Σ over n of [floor((n+½)p) − floor((n−½)p)], each 0 or 1 for p < 1, telescopes.
            ((((steps - 1) as f64 + 0.5) * p).floor() as u64 + 1).min(steps)
        }
    }

    /// The configured rate [Hz].
    pub fn rate(self) -> f64 {
        self.rate
    }

    /// The step [s].
    pub fn dt(self) -> f64 {
        self.dt
    }

    /// The mean rate of the samples [Hz]: the configured rate, or 1/Δt when that is lower.
    pub fn actual_rate(self) -> f64 {
        if self.per_step >= 1.0 {
            1.0 / self.dt
        } else {
            self.rate
        }
    }

    /// The stream `name` sampled by this schedule, for reports.
    pub fn stream(self, name: impl Into<String>) -> StreamRate {
        StreamRate {
            stream: name.into(),
            configured_rate: self.rate,
            actual_rate: self.actual_rate(),
            step: self.dt,
            steps_per_sample: if self.per_step >= 1.0 {
                1.0
            } else {
                1.0 / self.per_step
            },
        }
    }
}

/// The sampling of one stream (a CSV file or a topic), as `summary.json` and the MCAP
/// metadata report it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StreamRate {
    /// `timeseries.csv`, `vehicle.csv` or a topic name.
    pub stream: String,
    /// The configured rate [Hz].
    pub configured_rate: f64,
    /// The mean rate of the samples [Hz] ([`Schedule::actual_rate`]).
    pub actual_rate: f64,
    /// The step the stream is sampled over [s]: the solver step, or the communication step
    /// for the vehicle's streams.
    pub step: f64,
    /// Steps per sample on average (1/(rate·step), at least 1).
    pub steps_per_sample: f64,
}

/// The sampling of each telemetry signal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decimation {
    /// Contact.
    pub contact: Schedule,
    /// Vehicle.
    pub vehicle: Schedule,
    /// Rail profile.
    pub rail: Schedule,
    /// Status.
    pub status: Schedule,
    /// Clock.
    pub clock: Schedule,
}

impl Decimation {
    /// From the telemetry rates of `cfg` at step `dt`.
    pub fn new(cfg: &RunConfig, dt: f64) -> Self {
        let t = &cfg.telemetry;
        Self {
            contact: Schedule::new(t.contact_rate, dt),
            vehicle: Schedule::new(t.vehicle_rate, dt),
            rail: Schedule::new(t.rail_profile_rate, dt),
            status: Schedule::new(t.status_rate, dt),
            clock: Schedule::new(t.clock_rate, dt),
        }
    }

    /// Nothing is ever due.
    pub const NEVER: Self = Self {
        contact: Schedule::NEVER,
        vehicle: Schedule::NEVER,
        rail: Schedule::NEVER,
        status: Schedule::NEVER,
        clock: Schedule::NEVER,
    };
}

/// The communication step H of a run whose solver step is `dt` [s]: `m·dt` with m the
/// sub-steps per exchange (the track takes m = ⌈H/Δt⌉ steps of H/m), `dt` itself when
/// `coupling.communication_step` is 0 (and for the vehicle process, whose step is H).
pub fn exchange_step(cfg: &RunConfig, dt: f64) -> f64 {
    let h = cfg.coupling.communication_step;
    if h > 0.0 && dt > 0.0 {
        (h / dt).round().max(1.0) * dt
    } else {
        dt
    }
}

/// The sampling of every topic `role` writes to its log (`Track` and `Combined`: all, the
/// vehicle's state at the communication step; `Vehicle`: the vehicle's state), its solver step
/// `dt` [s].
pub fn topic_rates(cfg: &RunConfig, role: Role, dt: f64) -> Vec<StreamRate> {
    let ns = &cfg.telemetry.ros.namespace;
    let d = Decimation::new(cfg, dt);
    let vehicle = Schedule::new(cfg.telemetry.vehicle_rate, exchange_step(cfg, dt));
    let all = [d.contact, vehicle, d.rail, d.status, d.clock];
    all.iter()
        .enumerate()
        .filter(|(i, _)| role != Role::Vehicle || *i == 1)
        .map(|(i, s)| s.stream(topic_name(ns, i)))
        .collect()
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
    /// The sampling of the topics, for the report.
    streams: Vec<StreamRate>,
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
            every: Decimation::NEVER,
            rail_points: 0,
            rail_length: 0.0,
            streams: Vec::new(),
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
        let streams = topic_rates(cfg, role, dt);
        if let (true, Some(p)) = (cfg.telemetry.mcap, mcap_path) {
            sinks.push(Box::new(mcap_sink::McapSink::create(
                p, cfg, role, &streams,
            )?));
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
        let mut t = Self::with_sinks(cfg, dt, sinks, layout.clone())?;
        t.streams = streams;
        Ok(t)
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
            streams: topic_rates(cfg, Role::Combined, dt),
        })
    }

    /// True when records go anywhere.
    #[inline]
    pub fn active(&self) -> bool {
        self.tx.is_some()
    }

    /// True when step `n` is a sample of a signal sampled on `every` ([`Schedule::due`]).
    #[inline]
    pub fn due(n: u64, every: Schedule) -> bool {
        every.due(n)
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
            streams: std::mem::take(&mut self.streams),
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
                    vehicle.header = Header::new(Time::from_seconds(s.time), TRACK_FRAME);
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
                    rail.header = Header::new(Time::from_seconds(s.time), TRACK_FRAME);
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
            header: msgs::Header::new(Time::from_nanos(step), msgs::TRACK_FRAME),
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
        // 500 sends into a 2 ms/message sink: blocking would take ≥ 1 s. The drop count below
        // is the proof that nothing blocked; the time only has to stay under that 1 s floor
        // (a few ms here; 0.95 s leaves room for a loaded host).
        assert!(t0.elapsed() < std::time::Duration::from_millis(950));
        let rep = t.finish().unwrap();
        assert_eq!(rep.records, 500);
        assert!(rep.dropped > 400, "dropped {}", rep.dropped);
        assert_eq!(rep.sinks[0].messages + rep.dropped, 500);
        assert_eq!(seen.lock().unwrap().len() as u64, rep.sinks[0].messages);
    }

    #[test]
    fn the_schedule_takes_the_step_nearest_to_each_sample_time() {
        let dt = 7.6e-7;
        for rate in [1e4, 2e4, 500.0, 1e3, 3e5, 1e6, 2e6] {
            let s = Schedule::new(rate, dt);
            let steps = 400_000u64;
            let due: Vec<u64> = (0..steps).filter(|&n| s.due(n)).collect();
            assert_eq!(due.len() as u64, s.count(steps), "{rate}");
            if rate * dt >= 1.0 {
                assert_eq!(due.len() as u64, steps);
                assert_eq!(s.actual_rate(), 1.0 / dt);
                continue;
            }
            // Sample k is the step nearest to k/rate: within half a step of it.
            for (k, &n) in due.iter().enumerate() {
                let err = (n as f64 * dt - k as f64 / rate).abs();
                assert!(
                    err <= 0.5 * dt * (1.0 + 1e-9),
                    "{rate}: sample {k} at step {n}"
                );
            }
            // The mean rate over the span is the configured one (to one sample).
            let span = (steps - 1) as f64 * dt;
            assert!(
                (due.len() as f64 - 1.0 - span * rate).abs() <= 1.0,
                "{rate}"
            );
            assert_eq!(s.actual_rate(), rate);
            let gaps: std::collections::BTreeSet<u64> =
                due.windows(2).map(|w| w[1] - w[0]).collect();
            let q = 1.0 / (rate * dt);
            assert!(gaps
                .iter()
                .all(|&g| g == q.floor() as u64 || g == q.ceil() as u64));
        }
        // 10 kHz at the default case's step: 10 000 samples per simulated second, where a whole
        // number of steps (132) gave 9 968.
        let s = Schedule::new(1e4, dt);
        let second = (1.0 / dt).round() as u64;
        assert_eq!(s.count(second), 10_000);
        // Where Δt divides 1/rate the samples are every 1/(rate·Δt) steps, as before.
        let s = Schedule::new(1e4, 1e-4 / 132.0);
        assert!((0..10_000u64).all(|n| s.due(n) == n.is_multiple_of(132)));
        let s = Schedule::new(2e4, 1e-4 / 132.0);
        assert!((0..10_000u64).all(|n| s.due(n) == n.is_multiple_of(66)));
        assert!(!(0..1000).any(|n| Schedule::NEVER.due(n)));
        assert_eq!(Schedule::NEVER.count(1000), 0);
    }

    #[test]
    fn a_faster_rate_that_is_a_multiple_takes_every_step_of_the_slower() {
        // Contact at 10 kHz falls on timeseries.csv rows at 20 kHz whatever the step.
        for dt in [7.6e-7, 7.123e-7, 3.3e-6, 1e-4 / 132.0] {
            let (a, b) = (Schedule::new(1e4, dt), Schedule::new(2e4, dt));
            assert!((0..300_000u64).all(|n| !a.due(n) || b.due(n)), "{dt}");
        }
    }

    #[test]
    fn the_topic_rates_name_every_topic_and_the_vehicle_at_the_exchange() {
        let mut cfg = RunConfig::default();
        cfg.coupling.communication_step = 1e-4;
        let dt = 1e-4 / 132.0;
        let r = topic_rates(&cfg, Role::Track, dt);
        let names: Vec<&str> = r.iter().map(|s| s.stream.as_str()).collect();
        assert_eq!(
            names,
            [
                "/railvib/contact",
                "/railvib/vehicle_state",
                "/railvib/rail_profile",
                "/railvib/status",
                "/clock"
            ]
        );
        assert!((r[1].step - 1e-4).abs() < 1e-18);
        assert_eq!(r[0].actual_rate, 1e4);
        assert!((r[0].steps_per_sample - 132.0).abs() < 1e-9);
        let v = topic_rates(&cfg, Role::Vehicle, 1e-4);
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].stream, "/railvib/vehicle_state");
        assert_eq!(v[0].steps_per_sample, 1.0);
    }
}
