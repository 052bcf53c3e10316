//! Transport conformance: the same tests for every transport of the step protocol.
//!
//! TEST GOAL: every transport behind the lockstep loops (`coupling::lockstep`) ends a run the
//! same way: the handshake, a refusal, the step numbering, the finish, an abort and an
//! interruption. Each test below is written once (module `conformance`) and instantiated per
//! transport (after iceoryx2's `instantiate_conformance_tests`):
//!
//! ```text
//!   in_process   InProcess: the vehicle node called by the track's loop (one thread)
//!   local        IpcTrack / IpcVehicle over iceoryx2 local::Service, track and vehicle on two
//!                threads of this process
//!   ipc          the same over ipc::Service (shared memory), on two threads
//! ```
//!
//! What a side does wrong is scripted with thin adapters around the real transports: the track
//! side ([`ScriptedTrack`]) may fail at a step; the vehicle side ([`ScriptedVehicle`], iceoryx2
//! only) may fail at a step or send a wheel state with the wrong step number. In process there is
//! no vehicle side of its own: the vehicle's failure is the error the track's loop gets from its
//! transport, the wrong step number is put into the wheel state the transport hands over, and the
//! one interrupt flag is both sides' flag.
//!
//! Case: the default case on a coarse mesh (87.5 mm elements), constant speed, 40 ms
//! (a few thousand steps), one solver thread.

mod common;

use std::marker::PhantomData;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use railvib::config::{RunConfig, WaitStrategy, MAX_WHEELS};
use railvib::coupling::in_process::{connect, InProcess};
use railvib::coupling::ipc::{Flavour, IpcOptions, IpcTrack, IpcVehicle};
use railvib::coupling::lockstep::{finish_vehicle, run_track, run_vehicle, RunEnd};
use railvib::coupling::messages::{
    ControlKind, InterfaceForce, InterfaceKind, TrackWelcome, VehicleHello, WheelState,
};
use railvib::coupling::transport::{TrackTransport, VehicleTransport};
use railvib::coupling::{CouplingError, TrackNode, VehicleNode};

/// The test case (see the header).
fn case() -> RunConfig {
    common::case(&[
        "track.mesh.element_size=0.0875",
        "motion.profile=\"constant\"",
        "motion.end_time=0.04",
        "integration.threads=1",
        "output.plots=false",
        // The per-step lockstep: the suite counts steps, interrupt checks every 1024 steps
        // and stops between them (`tests/test_communication_step.rs` runs the exchanges).
        "coupling.communication_step=0.0",
        "coupling.interface=\"contact\"",
    ])
}

/// The plane smoke case (single wheel, the axle interface), for the refusals only the plane
/// track makes.
fn plane_case() -> RunConfig {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("launch_configs/plane_smoke_single.toml");
    RunConfig::from_file_with_overrides(&path, &["output.plots=false".to_string()])
        .expect("the plane smoke case")
}

/// Which side a script acts on.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Side {
    Track,
    Vehicle,
}

/// What goes wrong in a run.
#[derive(Debug, Clone, Copy)]
enum Script {
    /// Nothing.
    Honest,
    /// The vehicle's wheel state of step `at` carries step number `at + 1`.
    WrongStep { at: u64 },
    /// `side` fails at step `at` (a divergence of `what`) and stops with an abort.
    Fail {
        side: Side,
        at: u64,
        what: &'static str,
    },
    /// `side`'s interrupt flag goes up after step `at`.
    Interrupt { side: Side, at: u64 },
}

/// How one side's run ended.
#[derive(Debug)]
enum End {
    Completed,
    Interrupted,
    Failed(CouplingError),
}

impl From<Result<RunEnd, CouplingError>> for End {
    fn from(r: Result<RunEnd, CouplingError>) -> Self {
        match r {
            Ok(RunEnd::Completed) => End::Completed,
            Ok(RunEnd::Interrupted) => End::Interrupted,
            Err(e) => End::Failed(e),
        }
    }
}

/// Both sides of a run.
#[derive(Debug)]
struct Outcome {
    /// Steps of the handshake.
    n_steps: u64,
    /// How the track's loop ended.
    track: End,
    /// Steps the track took.
    track_steps: u64,
    /// How the vehicle's loop ended; `None` in process (its end is the track's).
    vehicle: Option<End>,
    /// Steps the vehicle took.
    vehicle_steps: u64,
}

/// Both sides of a handshake.
#[derive(Debug)]
struct Handshake {
    /// The track's answer (`accept`).
    track: Result<TrackWelcome, CouplingError>,
    /// The welcome the vehicle received and started from.
    vehicle: Result<TrackWelcome, CouplingError>,
    /// Steps planned by each side after the handshake.
    steps: (u64, u64),
}

/// A transport under test.
trait Harness {
    /// True when the vehicle side runs a loop of its own and talks through messages.
    const MESSAGES: bool;
    /// Handshake with the vehicle's hello changed by `tamper`.
    fn handshake(cfg: &RunConfig, tamper: fn(&mut VehicleHello)) -> Handshake;
    /// A whole run under `script`.
    fn run(cfg: &RunConfig, script: Script) -> Outcome;
}

/// A unique run id per test (tests run in parallel, also across test binaries).
fn run_id(tag: &str) -> String {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    format!(
        "conf-{tag}-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    )
}

/// The track transport `T` with a scripted failure, wrong step number or interrupt.
struct ScriptedTrack<T> {
    inner: T,
    /// Fail at this step with a divergence of this quantity.
    fail_at: Option<(u64, &'static str)>,
    /// Change the step number of this step's wheel state to step + 1.
    wrong_step_at: Option<u64>,
    /// Raise this flag after this step.
    interrupt_at: Option<(u64, Arc<AtomicBool>)>,
    /// What the track told the vehicle with `stop`.
    stops: Vec<(ControlKind, u64, String)>,
}

impl<T> ScriptedTrack<T> {
    fn new(inner: T) -> Self {
        Self {
            inner,
            fail_at: None,
            wrong_step_at: None,
            interrupt_at: None,
            stops: Vec::new(),
        }
    }
}

impl<T: TrackTransport> TrackTransport for ScriptedTrack<T> {
    fn receive_wheel_state(&mut self, step: u64) -> Result<WheelState, CouplingError> {
        if let Some((at, what)) = self.fail_at {
            if step == at {
                return Err(CouplingError::Diverged {
                    step,
                    time: 0.0,
                    what,
                });
            }
        }
        let mut ws = self.inner.receive_wheel_state(step)?;
        if self.wrong_step_at == Some(step) {
            ws.step += 1;
        }
        Ok(ws)
    }

    fn advance_and_deliver(
        &mut self,
        track: &mut TrackNode,
        force: &InterfaceForce,
    ) -> Result<(), CouplingError> {
        self.inner.advance_and_deliver(track, force)?;
        if let Some((at, flag)) = &self.interrupt_at {
            if force.step == *at {
                flag.store(true, Ordering::Relaxed);
            }
        }
        Ok(())
    }

    fn finish(&mut self, steps: u64) -> Result<(), CouplingError> {
        self.inner.finish(steps)
    }

    fn stop(&mut self, kind: ControlKind, step: u64, reason: &str) {
        self.stops.push((kind, step, reason.to_string()));
        self.inner.stop(kind, step, reason);
    }

    fn interrupted(&self) -> bool {
        self.inner.interrupted()
    }
}

/// The vehicle transport `V` with a scripted failure or wrong step number.
struct ScriptedVehicle<V> {
    inner: V,
    fail_at: Option<(u64, &'static str)>,
    wrong_step_at: Option<u64>,
}

impl<V: VehicleTransport> VehicleTransport for ScriptedVehicle<V> {
    fn send_wheel_state(&mut self, ws: &WheelState) -> Result<(), CouplingError> {
        let mut ws = *ws;
        if self.wrong_step_at == Some(ws.step) {
            ws.step += 1;
        }
        self.inner.send_wheel_state(&ws)
    }

    fn receive_force(&mut self, step: u64) -> Result<InterfaceForce, CouplingError> {
        if let Some((at, what)) = self.fail_at {
            if step == at {
                return Err(CouplingError::Diverged {
                    step,
                    time: 0.0,
                    what,
                });
            }
        }
        self.inner.receive_force(step)
    }

    fn finish(&mut self, steps: u64) -> Result<(), CouplingError> {
        self.inner.finish(steps)
    }

    fn stop(&mut self, kind: ControlKind, step: u64, reason: &str) {
        self.inner.stop(kind, step, reason);
    }

    fn interrupted(&self) -> bool {
        self.inner.interrupted()
    }
}

/// The in-process transport.
struct InProc;

impl Harness for InProc {
    const MESSAGES: bool = false;

    fn handshake(cfg: &RunConfig, tamper: fn(&mut VehicleHello)) -> Handshake {
        let mut track = TrackNode::new(cfg).unwrap();
        let mut vehicle = VehicleNode::new(cfg);
        let mut hello = vehicle.hello();
        tamper(&mut hello);
        // As `connect`, but on refusal the vehicle is handed the refusing welcome too (as the
        // processes do), so both sides' view is seen.
        let accepted = track.accept(&hello);
        let welcome = match &accepted {
            Ok(w) => *w,
            Err(e) => track.refusal(&hello, &e.to_string()),
        };
        let started = vehicle.start(&welcome).map(|()| welcome);
        Handshake {
            track: accepted,
            vehicle: started,
            steps: (track.n_steps(), vehicle.n_steps()),
        }
    }

    fn run(cfg: &RunConfig, script: Script) -> Outcome {
        let mut track = TrackNode::new(cfg).unwrap();
        let mut vehicle = VehicleNode::new(cfg);
        connect(&mut track, &mut vehicle).unwrap();
        let n_steps = track.n_steps();
        let flag = Arc::new(AtomicBool::new(false));
        let (end, stops) = {
            let mut port = ScriptedTrack::new(InProcess::new(&mut vehicle, &flag));
            match script {
                Script::Honest => {}
                Script::WrongStep { at } => port.wrong_step_at = Some(at),
                // The vehicle's failure in process: the error the transport hands the loop
                // instead of the wheel state.
                Script::Fail { at, what, .. } => port.fail_at = Some((at, what)),
                // One process, one flag.
                Script::Interrupt { at, .. } => port.interrupt_at = Some((at, Arc::clone(&flag))),
            }
            let end = run_track(&mut track, &mut port, |_| {}, |_| {});
            (end, port.stops)
        };
        // Nobody to tell in process, but the loop says what it would tell.
        if let Err(e) = &end {
            assert_eq!(stops.len(), 1, "one stop after {e}");
        }
        Outcome {
            n_steps,
            track: end.into(),
            track_steps: track.step(),
            vehicle: None,
            vehicle_steps: vehicle.step(),
        }
    }
}

/// The iceoryx2 transport over flavour `F`, track and vehicle on two threads.
struct Iox<F>(PhantomData<F>);

fn options(run_id: String) -> IpcOptions {
    IpcOptions {
        run_id,
        wait: WaitStrategy::Hybrid,
        spin: Duration::from_micros(50),
        peer_timeout: Duration::from_secs(20),
        connect_timeout: Duration::from_secs(20),
        yield_while_spinning: false,
    }
}

/// The vehicle's side of a run over flavour `F`: handshake, loop, finish.
fn vehicle_side<F: Flavour>(cfg: &RunConfig, opts: &IpcOptions, script: Script) -> (End, u64) {
    let flag = Arc::new(AtomicBool::new(false));
    let port = IpcVehicle::<F>::open_flavour(opts, Arc::clone(&flag)).unwrap();
    let mut port = ScriptedVehicle {
        inner: port,
        fail_at: None,
        wrong_step_at: None,
    };
    let mut interrupt_at = None;
    match script {
        Script::WrongStep { at } => port.wrong_step_at = Some(at),
        Script::Fail {
            side: Side::Vehicle,
            at,
            what,
        } => port.fail_at = Some((at, what)),
        Script::Interrupt {
            side: Side::Vehicle,
            at,
        } => interrupt_at = Some(at),
        _ => {}
    }
    let mut vehicle = VehicleNode::new(cfg);
    let welcome = port.inner.handshake(vehicle.hello()).unwrap();
    vehicle.start(&welcome).unwrap();
    let end = run_vehicle(&mut vehicle, &mut port, |n, _, _| {
        if interrupt_at == Some(n) {
            flag.store(true, Ordering::Relaxed);
        }
    });
    let end = match end {
        Ok(RunEnd::Completed) => finish_vehicle(&mut port, vehicle.step()),
        other => other,
    };
    (end.into(), vehicle.step())
}

impl<F: Flavour> Harness for Iox<F>
where
    IpcTrack<F>: TrackTransport,
{
    const MESSAGES: bool = true;

    fn handshake(cfg: &RunConfig, tamper: fn(&mut VehicleHello)) -> Handshake {
        let opts = options(run_id(F::NAME));
        std::thread::scope(|s| {
            let vehicle = s.spawn(|| {
                let mut port =
                    IpcVehicle::<F>::open_flavour(&opts, Arc::new(AtomicBool::new(false))).unwrap();
                let mut vehicle = VehicleNode::new(cfg);
                let mut hello = vehicle.hello();
                tamper(&mut hello);
                let started = port
                    .handshake(hello)
                    .and_then(|w| vehicle.start(&w).map(|()| w));
                (started, vehicle.n_steps())
            });
            let mut port =
                IpcTrack::<F>::open_flavour(&opts, Arc::new(AtomicBool::new(false))).unwrap();
            let mut track = TrackNode::new(cfg).unwrap();
            let hello = port.wait_hello().unwrap();
            let accepted = track.accept(&hello);
            match &accepted {
                Ok(w) => port.send_welcome(*w, &hello).unwrap(),
                Err(e) => port
                    .refuse(track.refusal(&hello, &e.to_string()), &hello)
                    .unwrap(),
            }
            let (started, vehicle_steps) = vehicle.join().unwrap();
            Handshake {
                track: accepted,
                vehicle: started,
                steps: (track.n_steps(), vehicle_steps),
            }
        })
    }

    fn run(cfg: &RunConfig, script: Script) -> Outcome {
        let opts = options(run_id(F::NAME));
        std::thread::scope(|s| {
            let vehicle = s.spawn(|| vehicle_side::<F>(cfg, &opts, script));
            let flag = Arc::new(AtomicBool::new(false));
            let port = IpcTrack::<F>::open_flavour(&opts, Arc::clone(&flag)).unwrap();
            let mut track = TrackNode::new(cfg).unwrap();
            let mut port = ScriptedTrack::new(port);
            let hello = port.inner.wait_hello().unwrap();
            let welcome = track.accept(&hello).unwrap();
            port.inner.send_welcome(welcome, &hello).unwrap();
            match script {
                Script::Fail {
                    side: Side::Track,
                    at,
                    what,
                } => port.fail_at = Some((at, what)),
                Script::Interrupt {
                    side: Side::Track,
                    at,
                } => port.interrupt_at = Some((at, Arc::clone(&flag))),
                _ => {}
            }
            let end = run_track(&mut track, &mut port, |_| {}, |_| {});
            // Leave the services before joining: a vehicle that lingers after its stop
            // returns once this side's node is gone.
            drop(port);
            let (vehicle_end, vehicle_steps) = vehicle.join().unwrap();
            Outcome {
                n_steps: track.n_steps(),
                track: end.into(),
                track_steps: track.step(),
                vehicle: Some(vehicle_end),
                vehicle_steps,
            }
        })
    }
}

/// The tests, written once for any [`Harness`].
mod conformance {
    use super::*;

    /// The first step at which a loop checks its interrupt flag after step `at`.
    fn next_check(at: u64) -> u64 {
        (at / 1024 + 1) * 1024
    }

    pub fn handshake_is_accepted<H: Harness>() {
        let h = H::handshake(&case(), |_| {});
        let track = h.track.expect("the track accepts");
        let vehicle = h.vehicle.expect("the vehicle starts");
        assert_eq!(track.accepted, 1);
        assert_eq!(vehicle.accepted, 1);
        assert_eq!(vehicle.dt.to_bits(), track.dt.to_bits(), "same Δt");
        assert_eq!(vehicle.n_steps, track.n_steps);
        assert_eq!(vehicle.static_z, track.static_z, "same static equilibrium");
        assert!(track.n_steps > 2048, "{} steps", track.n_steps);
        assert_eq!(
            h.steps,
            (track.n_steps, track.n_steps),
            "both sides plan them"
        );
    }

    /// The track refuses a hello changed by `tamper` for `why`: the track side has the error,
    /// the vehicle side the refusal with the reason.
    fn refused<H: Harness>(tamper: fn(&mut VehicleHello), why: &str) {
        refused_on::<H>(&case(), tamper, why)
    }

    /// As [`refused`], on the case `cfg`.
    fn refused_on<H: Harness>(cfg: &RunConfig, tamper: fn(&mut VehicleHello), why: &str) {
        let h = H::handshake(cfg, tamper);
        match h.track {
            Err(CouplingError::Handshake(reason)) => assert!(reason.contains(why), "{reason}"),
            other => panic!("the track accepted or failed otherwise: {other:?}"),
        }
        match h.vehicle {
            Err(CouplingError::Handshake(reason)) => {
                assert!(reason.contains(why), "the vehicle got: {reason}")
            }
            other => panic!("the vehicle started: {other:?}"),
        }
        assert_eq!(h.steps.1, 0, "the vehicle plans no steps");
    }

    pub fn wrong_protocol_version_is_refused<H: Harness>() {
        refused::<H>(
            |h| h.protocol_version = 2,
            "protocol version 2 (track speaks 3)",
        );
    }

    pub fn other_communication_step_is_refused<H: Harness>() {
        refused::<H>(
            |h| h.communication_step_ns = 20_000,
            "communication step: vehicle 2e-5 s, track 0 = solver step \
             (coupling.communication_step)",
        );
    }

    pub fn wrong_interface_kind_is_refused<H: Harness>() {
        refused::<H>(
            |h| h.interface_kind = InterfaceKind::Axle as u32,
            "interface: vehicle `axle`, track `contact` (coupling.interface)",
        );
    }

    pub fn wrong_interface_force_size_is_refused<H: Harness>() {
        let ours = std::mem::size_of::<InterfaceForce>();
        refused::<H>(
            |h| h.interface_force_size += 8,
            &format!(
                "InterfaceForce is {} bytes on the vehicle, {ours} on the track",
                ours + 8
            ),
        );
    }

    pub fn zero_wheels_are_refused<H: Harness>() {
        refused::<H>(
            |h| h.n_wheels = 0,
            &format!("0 wheels (1 ..= {MAX_WHEELS})"),
        );
    }

    pub fn more_wheels_than_the_maximum_are_refused<H: Harness>() {
        refused::<H>(
            |h| h.n_wheels = MAX_WHEELS as u32 + 1,
            &format!("{} wheels (1 ..= {MAX_WHEELS})", MAX_WHEELS + 1),
        );
    }

    pub fn a_contact_point_vehicle_is_refused_by_the_plane_track<H: Harness>() {
        // The beam case's vehicle announces its own wheel (contact point) as the interface
        // body; the plane track carries the deformable wheel and needs the axle body.
        refused_on::<H>(
            &plane_case(),
            |h| {
                let beam = VehicleNode::new(&case()).hello();
                h.interface_mass = beam.interface_mass;
            },
            "wheel 0's axle body is",
        );
    }

    pub fn an_axle_mass_other_than_the_plane_wheels_is_refused<H: Harness>() {
        refused_on::<H>(
            &plane_case(),
            |h| h.interface_mass[0] *= 1.01,
            "the plane track needs",
        );
    }

    pub fn both_sides_finish_every_step<H: Harness>() {
        let o = H::run(&case(), Script::Honest);
        assert!(matches!(o.track, End::Completed), "{o:?}");
        if let Some(v) = &o.vehicle {
            assert!(matches!(v, End::Completed), "{o:?}");
        }
        assert!(o.n_steps > 2048);
        assert_eq!(o.track_steps, o.n_steps);
        assert_eq!(o.vehicle_steps, o.n_steps);
    }

    pub fn a_wrong_step_number_is_a_step_mismatch<H: Harness>() {
        let o = H::run(&case(), Script::WrongStep { at: 5 });
        match &o.track {
            End::Failed(CouplingError::StepMismatch { expected, found }) => {
                assert_eq!((*expected, *found), (5, 6), "{o:?}")
            }
            _ => panic!("{o:?}"),
        }
        if let Some(v) = &o.vehicle {
            match v {
                End::Failed(CouplingError::PeerAborted { peer, reason }) => {
                    assert_eq!(*peer, "track");
                    assert!(
                        reason.contains("step mismatch: expected step 5, peer sent step 6"),
                        "{reason}"
                    );
                }
                _ => panic!("{o:?}"),
            }
        }
        assert_eq!((o.track_steps, o.vehicle_steps), (5, 5));
    }

    pub fn a_track_abort_reaches_the_vehicle_with_its_reason<H: Harness>() {
        let what = "the test's rail displacement";
        let o = H::run(
            &case(),
            Script::Fail {
                side: Side::Track,
                at: 7,
                what,
            },
        );
        match &o.track {
            End::Failed(e @ CouplingError::Diverged { step: 7, .. }) => {
                assert!(e.to_string().contains(what), "{e}")
            }
            _ => panic!("{o:?}"),
        }
        if let Some(v) = &o.vehicle {
            match v {
                End::Failed(CouplingError::PeerAborted { peer, reason }) => {
                    assert_eq!(*peer, "track");
                    assert!(reason.contains(what), "{reason}");
                    assert!(reason.contains("diverged at step 7"), "{reason}");
                }
                _ => panic!("{o:?}"),
            }
        }
        assert_eq!((o.track_steps, o.vehicle_steps), (7, 7));
    }

    pub fn a_vehicle_abort_reaches_the_track_with_its_reason<H: Harness>() {
        let what = "the test's wheel displacement";
        let o = H::run(
            &case(),
            Script::Fail {
                side: Side::Vehicle,
                at: 7,
                what,
            },
        );
        match &o.track {
            End::Failed(CouplingError::PeerAborted { peer, reason }) if H::MESSAGES => {
                assert_eq!(*peer, "vehicle");
                assert!(reason.contains(what), "{reason}");
            }
            // In process the vehicle's error is the track loop's error.
            End::Failed(e @ CouplingError::Diverged { step: 7, .. }) if !H::MESSAGES => {
                assert!(e.to_string().contains(what), "{e}")
            }
            _ => panic!("{o:?}"),
        }
        if let Some(v) = &o.vehicle {
            match v {
                End::Failed(e @ CouplingError::Diverged { step: 7, .. }) => {
                    assert!(e.to_string().contains(what), "{e}")
                }
                _ => panic!("{o:?}"),
            }
        }
        // Over messages the vehicle had sent the wheel state of step 7, which the track still
        // answered.
        let lag = if H::MESSAGES { 1 } else { 0 };
        assert_eq!((o.track_steps, o.vehicle_steps), (7 + lag, 7));
    }

    pub fn an_interrupted_track_ends_both_sides_interrupted<H: Harness>() {
        let at = 100;
        let o = H::run(
            &case(),
            Script::Interrupt {
                side: Side::Track,
                at,
            },
        );
        assert!(matches!(o.track, End::Interrupted), "{o:?}");
        if let Some(v) = &o.vehicle {
            assert!(matches!(v, End::Interrupted), "the vehicle: {o:?}");
        }
        // The track stops at its next check; the vehicle waits for that step's force.
        assert_eq!(o.track_steps, next_check(at), "{o:?}");
        assert_eq!(o.vehicle_steps, next_check(at), "{o:?}");
        assert!(o.track_steps < o.n_steps);
    }

    pub fn an_interrupted_vehicle_ends_both_sides_interrupted<H: Harness>() {
        let at = 100;
        let o = H::run(
            &case(),
            Script::Interrupt {
                side: Side::Vehicle,
                at,
            },
        );
        assert!(matches!(o.track, End::Interrupted), "{o:?}");
        if let Some(v) = &o.vehicle {
            assert!(matches!(v, End::Interrupted), "the vehicle: {o:?}");
        }
        // The vehicle stops at its next check; it had sent that step's wheel state, which
        // the track still answers.
        assert_eq!(o.vehicle_steps, next_check(at), "{o:?}");
        let lag = if H::MESSAGES { 1 } else { 0 };
        assert_eq!(o.track_steps, next_check(at) + lag, "{o:?}");
    }
}

/// One `#[test]` per conformance test for harness `$h`.
macro_rules! conformance_tests {
    ($h:ty) => {
        #[test]
        fn handshake_is_accepted() {
            conformance::handshake_is_accepted::<$h>();
        }
        #[test]
        fn wrong_protocol_version_is_refused() {
            conformance::wrong_protocol_version_is_refused::<$h>();
        }
        #[test]
        fn other_communication_step_is_refused() {
            conformance::other_communication_step_is_refused::<$h>();
        }
        #[test]
        fn wrong_interface_kind_is_refused() {
            conformance::wrong_interface_kind_is_refused::<$h>();
        }
        #[test]
        fn wrong_interface_force_size_is_refused() {
            conformance::wrong_interface_force_size_is_refused::<$h>();
        }
        #[test]
        fn zero_wheels_are_refused() {
            conformance::zero_wheels_are_refused::<$h>();
        }
        #[test]
        fn more_wheels_than_the_maximum_are_refused() {
            conformance::more_wheels_than_the_maximum_are_refused::<$h>();
        }
        #[test]
        fn a_contact_point_vehicle_is_refused_by_the_plane_track() {
            conformance::a_contact_point_vehicle_is_refused_by_the_plane_track::<$h>();
        }
        #[test]
        fn an_axle_mass_other_than_the_plane_wheels_is_refused() {
            conformance::an_axle_mass_other_than_the_plane_wheels_is_refused::<$h>();
        }
        #[test]
        fn both_sides_finish_every_step() {
            conformance::both_sides_finish_every_step::<$h>();
        }
        #[test]
        fn a_wrong_step_number_is_a_step_mismatch() {
            conformance::a_wrong_step_number_is_a_step_mismatch::<$h>();
        }
        #[test]
        fn a_track_abort_reaches_the_vehicle_with_its_reason() {
            conformance::a_track_abort_reaches_the_vehicle_with_its_reason::<$h>();
        }
        #[test]
        fn a_vehicle_abort_reaches_the_track_with_its_reason() {
            conformance::a_vehicle_abort_reaches_the_track_with_its_reason::<$h>();
        }
        #[test]
        fn an_interrupted_track_ends_both_sides_interrupted() {
            conformance::an_interrupted_track_ends_both_sides_interrupted::<$h>();
        }
        #[test]
        fn an_interrupted_vehicle_ends_both_sides_interrupted() {
            conformance::an_interrupted_vehicle_ends_both_sides_interrupted::<$h>();
        }
    };
}

mod in_process {
    use super::*;
    conformance_tests!(InProc);
}

mod local {
    use super::*;
    conformance_tests!(Iox<iceoryx2::service::local::Service>);
}

mod ipc {
    use super::*;
    conformance_tests!(Iox<iceoryx2::service::ipc::Service>);
}
