//! iceoryx2 shared-memory transport of the step protocol between two processes.
//!
//! Services of a run `R` (all with iceoryx2's default QoS, opened or created by either side):
//!
//! ```text
//!   pub-sub railvib/R/hello            VehicleHello    vehicle → track (resent every 100 ms
//!                                                                       until the welcome)
//!   pub-sub railvib/R/welcome          TrackWelcome    track → vehicle
//!   pub-sub railvib/R/wheel_state.v3      WheelState      vehicle → track, every exchange
//!   pub-sub railvib/R/interface_force.v3  InterfaceForce  track → vehicle, every exchange
//!   pub-sub railvib/R/control          Control         both ways (finish, abort, interrupted)
//!   event   railvib/R/to_track         wakes the track after each vehicle message
//!   event   railvib/R/to_vehicle       wakes the vehicle after each track message
//! ```
//!
//! A waiting side polls its subscribers, then (event or hybrid strategy) sleeps on its event
//! listener. Every [`CHECK_INTERVAL`] of silence it checks its interrupt flag and the peer's
//! iceoryx2 node: a dead peer (its process gone) is reported at once, a silent one after the
//! peer timeout. Stale shared memory of crashed runs is removed by iceoryx2 when the next node
//! starts and when a dead peer is found.
//!
//! The track publishes the interface force (and wakes the vehicle after it) from a second node
//! of its process, `railvib-track-force`, whose ports are of iceoryx2's `ipc_threadsafe`
//! flavour: same shared memory and names, but handles another thread may use. Its rail worker
//! sends the force at the start of each step ([`IpcTrack::force_sender`]).

use std::fmt::Debug;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use super::messages::{
    Control, ControlKind, InterfaceForce, Sender, TrackWelcome, VehicleHello, WaitCode, WheelState,
};
use super::transport::{TrackTransport, VehicleTransport};
use super::TrackNode;
use crate::config::{CouplingConfig, WaitStrategy};
use crate::coupling::CouplingError;

/// Silence after which a waiting side checks its interrupt flag and the peer's liveness.
pub const CHECK_INTERVAL: Duration = Duration::from_millis(100);

/// Interval at which the vehicle repeats its hello until the track answers.
pub const HELLO_INTERVAL: Duration = Duration::from_millis(100);

/// Longest time a side waits for its peer to read an abort or interruption before leaving.
pub const LINGER: Duration = Duration::from_secs(1);

/// Longest run id [characters].
pub const MAX_RUN_ID_LEN: usize = 64;

/// Transport settings of one side.
#[derive(Debug, Clone)]
pub struct IpcOptions {
    /// Run id: the services live under `railvib/<run_id>/`.
    pub run_id: String,
    /// How this side waits.
    pub wait: WaitStrategy,
    /// Spin budget of the hybrid strategy.
    pub spin: Duration,
    /// Longest silence of a live peer during stepping.
    pub peer_timeout: Duration,
    /// Longest wait for the handshake.
    pub connect_timeout: Duration,
    /// Spin with `sched_yield(2)` instead of a pause, so that the other thread pinned to this
    /// CPU runs meanwhile (the vehicle under shared-core placement).
    pub yield_while_spinning: bool,
}

impl IpcOptions {
    /// Options from the coupling config for run `run_id`.
    pub fn from_config(c: &CouplingConfig, run_id: &str) -> Self {
        Self {
            run_id: run_id.to_string(),
            wait: c.wait,
            spin: Duration::from_secs_f64(c.spin_time),
            peer_timeout: Duration::from_secs_f64(c.peer_timeout),
            connect_timeout: Duration::from_secs_f64(c.connect_timeout),
            yield_while_spinning: false,
        }
    }
}

/// Checks a run id: 1 ..= 64 characters of letters, digits, `_`, `-`, `.`.
pub fn check_run_id(id: &str) -> Result<(), CouplingError> {
    if !id.is_empty()
        && id.len() <= MAX_RUN_ID_LEN
        && id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
    {
        Ok(())
    } else {
        Err(CouplingError::Transport(format!(
            "run id {id:?} must be 1 ..= {MAX_RUN_ID_LEN} characters of letters, digits, '_', '-', '.'"
        )))
    }
}

/// Full iceoryx2 service name of `leaf` in run `run_id`.
pub fn service_name(run_id: &str, leaf: &str) -> String {
    format!("railvib/{run_id}/{leaf}")
}

/// Name of a per-exchange service of run `run_id`: the leaf with the protocol version
/// ([`STEP_SERVICE_SUFFIX`](super::messages::STEP_SERVICE_SUFFIX)).
pub fn step_service(run_id: &str, leaf: &str) -> String {
    service_name(
        run_id,
        &format!("{leaf}{}", super::messages::STEP_SERVICE_SUFFIX),
    )
}

fn code_of(w: WaitStrategy) -> WaitCode {
    match w {
        WaitStrategy::Busy => WaitCode::Busy,
        WaitStrategy::Event => WaitCode::Event,
        WaitStrategy::Hybrid => WaitCode::Hybrid,
    }
}

fn terr(what: impl std::fmt::Display) -> CouplingError {
    CouplingError::Transport(what.to_string())
}

/// An iceoryx2 service flavour the transport runs on, with its thread-safe twin.
///
/// The track's rail worker sends the interface force from another thread than the one that
/// made the track's ports, so those ports come from [`Flavour::Threadsafe`]: the same
/// resources and names as `Self` (the two share their storage), but port handles another
/// thread may use.
///
/// * [`ipc::Service`] (the default, used by the binary): shared memory between processes; the
///   peer's liveness is its node's file lock (`Node::state_of`), so a crashed peer process is
///   reported at once ([`CouplingError::PeerDied`]).
/// * [`local::Service`]: process-local memory, for a track and a vehicle on two threads of one
///   process (tests). Liveness is iceoryx2's process-local node registry: a peer whose node was
///   dropped (its thread ended or unwound) is gone ([`CouplingError::PeerGone`], with this
///   process's pid); a peer cannot die without its process, so `PeerDied` does not occur.
pub trait Flavour: iceoryx2::service::Service {
    /// The thread-safe flavour with the same resources.
    type Threadsafe: iceoryx2::service::Service;
    /// Name for messages and test output.
    const NAME: &'static str;
}

impl Flavour for ipc::Service {
    type Threadsafe = iceoryx2::service::ipc_threadsafe::Service;
    const NAME: &'static str = "ipc";
}

impl Flavour for local::Service {
    type Threadsafe = iceoryx2::service::local_threadsafe::Service;
    const NAME: &'static str = "local";
}

type PubSubOf<S, T> = iceoryx2::service::port_factory::publish_subscribe::PortFactory<S, T, ()>;
type EventServiceOf<S> = iceoryx2::service::port_factory::event::PortFactory<S>;

/// A message or the peer's control message, whichever came first.
enum Got<T> {
    Msg(T),
    Control(Control),
}

/// What both sides share: the node, the control channel and the wake-up events.
struct Link<S: Flavour> {
    run_id: String,
    iox: Config,
    node: Node<S>,
    me: Sender,
    peer_name: &'static str,
    peer: Option<UniqueNodeId>,
    peer_pid: u32,
    wait: WaitStrategy,
    spin: Duration,
    /// The hybrid strategy's current spin budget: `spin` while the peer answers within it,
    /// halved after each wait that outlasted it.
    spin_now: std::cell::Cell<Duration>,
    /// Wall time spent in [`Link::wait_for`] until a message came [s].
    waited: std::cell::Cell<f64>,
    peer_timeout: Duration,
    connect_timeout: Duration,
    /// Notify the peer after each send (false when it busy-polls).
    notify_peer: bool,
    interrupt: Arc<AtomicBool>,
    /// See [`IpcOptions::yield_while_spinning`].
    yield_while_spinning: bool,
    control_pub: Publisher<S, Control, ()>,
    control_sub: Subscriber<S, Control, ()>,
    listener: Listener<S>,
    notifier: Notifier<S>,
    _control: PubSubOf<S, Control>,
    _inbox: EventServiceOf<S>,
    _outbox: EventServiceOf<S>,
}

fn open_pubsub<T: Debug + ZeroCopySend + Copy, S: iceoryx2::service::Service>(
    node: &Node<S>,
    name: &str,
) -> Result<PubSubOf<S, T>, CouplingError> {
    let sn: ServiceName = name
        .try_into()
        .map_err(|e| terr(format!("invalid service name {name}: {e:?}")))?;
    node.service_builder(&sn)
        .publish_subscribe::<T>()
        .open_or_create()
        .map_err(|e| {
            terr(format!(
                "cannot open service {name} ({e:?}); if the error is IncompatibleTypes, the peer \
                 was built against another payload layout of protocol v{}: rebuild it from \
                 msgs/railvib_protocol.h or tools/railvib_protocol.py",
                super::messages::PROTOCOL_VERSION
            ))
        })
}

fn open_event<S: iceoryx2::service::Service>(
    node: &Node<S>,
    name: &str,
) -> Result<EventServiceOf<S>, CouplingError> {
    let sn: ServiceName = name
        .try_into()
        .map_err(|e| terr(format!("invalid service name {name}: {e:?}")))?;
    node.service_builder(&sn)
        .event()
        .open_or_create()
        .map_err(|e| terr(format!("cannot open event service {name}: {e:?}")))
}

/// An iceoryx2 node named `name` of flavour `S`.
fn create_node<S: iceoryx2::service::Service>(
    name: &str,
    iox: &Config,
) -> Result<Node<S>, CouplingError> {
    let node_name: NodeName = name
        .try_into()
        .map_err(|e| terr(format!("invalid node name: {e:?}")))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(iox)
        // The process handles SIGINT/SIGTERM itself (interrupt flag).
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(|e| terr(format!("cannot create the iceoryx2 node: {e:?}")))
}

impl<S: Flavour> Link<S> {
    fn open(
        me: Sender,
        opts: &IpcOptions,
        interrupt: Arc<AtomicBool>,
    ) -> Result<Self, CouplingError> {
        check_run_id(&opts.run_id)?;
        // An explicit default config: no search for config files, no warning about them.
        let iox = Config::default();
        let (my_name, peer_name, inbox, outbox) = match me {
            Sender::Track => ("railvib-track", "vehicle", "to_track", "to_vehicle"),
            Sender::Vehicle => ("railvib-vehicle", "track", "to_vehicle", "to_track"),
        };
        let node = create_node::<S>(my_name, &iox)?;
        let control = open_pubsub::<Control, _>(&node, &service_name(&opts.run_id, "control"))?;
        let control_pub = control
            .publisher_builder()
            .create()
            .map_err(|e| terr(format!("control publisher: {e:?}")))?;
        let control_sub = control
            .subscriber_builder()
            .create()
            .map_err(|e| terr(format!("control subscriber: {e:?}")))?;
        let inbox_svc = open_event(&node, &service_name(&opts.run_id, inbox))?;
        let outbox_svc = open_event(&node, &service_name(&opts.run_id, outbox))?;
        let listener = inbox_svc
            .listener_builder()
            .create()
            .map_err(|e| terr(format!("event listener: {e:?}")))?;
        let notifier = outbox_svc
            .notifier_builder()
            .create()
            .map_err(|e| terr(format!("event notifier: {e:?}")))?;
        Ok(Self {
            run_id: opts.run_id.clone(),
            iox,
            node,
            me,
            peer_name,
            peer: None,
            peer_pid: 0,
            wait: opts.wait,
            spin: opts.spin,
            spin_now: std::cell::Cell::new(opts.spin),
            waited: std::cell::Cell::new(0.0),
            peer_timeout: opts.peer_timeout,
            connect_timeout: opts.connect_timeout,
            notify_peer: true,
            interrupt,
            yield_while_spinning: opts.yield_while_spinning,
            control_pub,
            control_sub,
            listener,
            notifier,
            _control: control,
            _inbox: inbox_svc,
            _outbox: outbox_svc,
        })
    }

    /// Remembers the peer's node (the first publisher of `svc` that is not this node).
    fn learn_peer<T: Debug + ZeroCopySend + Copy>(&mut self, svc: &PubSubOf<S, T>) {
        let own = *self.node.id();
        let mut peer = None;
        svc.dynamic_config().list_publishers(|d| {
            if d.node_id != own {
                peer = Some(d.node_id);
                CallbackProgression::Stop
            } else {
                CallbackProgression::Continue
            }
        });
        self.peer = peer;
        if let Some(id) = peer {
            if let Ok(Some(NodeState::Alive(view))) = Node::<S>::state_of(&self.iox, id) {
                if let Some(d) = view.details() {
                    self.peer_pid = d.process_id().value() as u32;
                }
            }
        }
    }

    #[inline]
    fn wake_peer(&self) -> Result<(), CouplingError> {
        if self.notify_peer {
            self.notifier
                .notify()
                .map_err(|e| terr(format!("notify the {}: {e:?}", self.peer_name)))?;
        }
        Ok(())
    }

    #[inline]
    fn send<T: Debug + ZeroCopySend + Copy>(
        &self,
        publisher: &Publisher<S, T, ()>,
        value: T,
        what: &str,
    ) -> Result<(), CouplingError> {
        publisher
            .send_copy(value)
            .map_err(|e| terr(format!("send {what} to the {}: {e:?}", self.peer_name)))?;
        self.wake_peer()
    }

    /// Sends an abort or interruption and lingers until the peer has read it: samples of a
    /// publisher whose process has exited are gone, so leaving at once could make the peer
    /// see a vanished node instead of the reason. Ends when the peer's node is no longer
    /// alive, when the peer's own control message arrives, or after [`LINGER`].
    fn send_goodbye(&self, kind: ControlKind, step: u64, reason: &str) {
        if self.send_control(kind, step, reason).is_err() {
            return;
        }
        self.linger();
    }

    /// Waits until the peer has had the chance to read what was just sent: until its node is
    /// no longer alive, its own control message arrives, or [`LINGER`] has passed.
    fn linger(&self) {
        let Some(id) = self.peer else {
            return;
        };
        let t0 = Instant::now();
        while t0.elapsed() < LINGER {
            if matches!(self.poll_control(), Ok(Some(_))) {
                return;
            }
            match Node::<S>::state_of(&self.iox, id) {
                Ok(Some(NodeState::Alive(_))) => {}
                _ => return,
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn send_control(
        &self,
        kind: ControlKind,
        step: u64,
        reason: &str,
    ) -> Result<(), CouplingError> {
        self.send(
            &self.control_pub,
            Control::new(self.me, kind, step, reason),
            "a control message",
        )
    }

    /// The peer's control message, if one is waiting (own messages are skipped).
    #[inline]
    fn poll_control(&self) -> Result<Option<Control>, CouplingError> {
        while let Some(s) = self
            .control_sub
            .receive()
            .map_err(|e| terr(format!("receive control: {e:?}")))?
        {
            if s.sender != self.me as u32 {
                return Ok(Some(*s));
            }
        }
        Ok(None)
    }

    /// Checks the interrupt flag and the peer's node.
    fn check(&self, waiting_for: &'static str, step: u64) -> Result<(), CouplingError> {
        if self.interrupt.load(Ordering::Relaxed) {
            return Err(CouplingError::Interrupted { waiting_for, step });
        }
        let Some(id) = self.peer else {
            return Ok(());
        };
        match Node::<S>::state_of(&self.iox, id) {
            Ok(Some(NodeState::Dead(view))) => {
                let pid = view
                    .details()
                    .as_ref()
                    .map(|d| d.process_id().value() as u32)
                    .unwrap_or(self.peer_pid);
                // Frees the dead peer's shared memory now rather than at the next start.
                let _ = view.try_remove_stale_resources();
                Err(CouplingError::PeerDied {
                    peer: self.peer_name,
                    pid,
                    waiting_for,
                    step,
                })
            }
            Ok(None) => Err(CouplingError::PeerGone {
                peer: self.peer_name,
                pid: self.peer_pid,
                waiting_for,
                step,
            }),
            _ => Ok(()),
        }
    }

    /// Waits for the next sample of `sub` or a control message from the peer. `tick` runs at
    /// every check interval (the vehicle resends its hello there).
    fn wait_for<T, F>(
        &self,
        sub: &Subscriber<S, T, ()>,
        waiting_for: &'static str,
        step: u64,
        timeout: Duration,
        mut tick: F,
    ) -> Result<Got<T>, CouplingError>
    where
        T: Debug + ZeroCopySend + Copy,
        F: FnMut() -> Result<(), CouplingError>,
    {
        let start = Instant::now();
        let mut next_check = start + CHECK_INTERVAL;
        let mut spins: u32 = 0;
        let mut slept = false;
        loop {
            if let Some(s) = sub
                .receive()
                .map_err(|e| terr(format!("receive {waiting_for}: {e:?}")))?
            {
                // Adaptive hybrid spin: a peer whose answers come while spinning keeps the
                // full budget; one that always outlasts it (a long step on the other side)
                // halves it each time, so this side stops taking a core the peer needs.
                let now = self.spin_now.get();
                self.spin_now.set(if slept { now / 2 } else { self.spin });
                self.waited
                    .set(self.waited.get() + start.elapsed().as_secs_f64());
                return Ok(Got::Msg(*s));
            }
            if let Some(c) = self.poll_control()? {
                return Ok(Got::Control(c));
            }
            spins = spins.wrapping_add(1);
            let sleep = match self.wait {
                WaitStrategy::Busy => false,
                WaitStrategy::Event => true,
                // Reading the clock costs ~20 ns: only every 16th spin.
                WaitStrategy::Hybrid => {
                    spins.is_multiple_of(16) && start.elapsed() >= self.spin_now.get()
                }
            };
            if sleep {
                slept = true;
                let now = Instant::now();
                let slice = next_check
                    .saturating_duration_since(now)
                    .max(Duration::from_micros(50));
                // A signal ends the wait early (InterruptSignal); the check below sees the flag.
                match self.listener.timed_wait(|_| {}, slice) {
                    Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                    Err(e) => return Err(terr(format!("event wait: {e:?}"))),
                }
            } else {
                if self.yield_while_spinning {
                    std::thread::yield_now();
                } else {
                    std::hint::spin_loop();
                }
                if !spins.is_multiple_of(1024) {
                    continue;
                }
            }
            let now = Instant::now();
            if now >= next_check {
                next_check = now + CHECK_INTERVAL;
                self.check(waiting_for, step)?;
                tick()?;
                if now.duration_since(start) >= timeout {
                    let hint = if self.peer.is_some() {
                        format!(
                            "; the {} process is alive but silent (stopped or stuck?); \
                             coupling.peer_timeout sets this limit",
                            self.peer_name
                        )
                    } else {
                        format!(
                            "; no {} connected to the services {}* (coupling.connect_timeout sets this limit)",
                            self.peer_name,
                            service_name(&self.run_id, "")
                        )
                    };
                    return Err(CouplingError::Timeout {
                        peer: self.peer_name,
                        waiting_for,
                        step,
                        seconds: timeout.as_secs_f64(),
                        hint,
                    });
                }
            }
        }
    }

    /// Waits (up to the peer timeout) for the peer's finish; `poll` runs on every round and
    /// may end the wait with an error.
    fn wait_finish<F>(
        &self,
        waiting_for: &'static str,
        steps: u64,
        mut poll: F,
    ) -> Result<(), CouplingError>
    where
        F: FnMut() -> Result<(), CouplingError>,
    {
        let deadline = Instant::now() + self.peer_timeout;
        loop {
            if let Some(c) = self.poll_control()? {
                if c.kind == ControlKind::Finish as u32 {
                    return Ok(());
                }
                return Err(self.control_error(&c, "the finish", steps));
            }
            poll()?;
            if Instant::now() >= deadline {
                return Err(CouplingError::Timeout {
                    peer: self.peer_name,
                    waiting_for,
                    step: steps,
                    seconds: self.peer_timeout.as_secs_f64(),
                    hint: String::new(),
                });
            }
            self.check(waiting_for, steps)?;
            let _ = self.listener.timed_wait(|_| {}, Duration::from_millis(5));
        }
    }

    /// Maps a peer's control message that arrived instead of a step message.
    fn control_error(&self, c: &Control, expected: &'static str, step: u64) -> CouplingError {
        match ControlKind::from_u32(c.kind) {
            Some(ControlKind::Interrupted) => CouplingError::PeerInterrupted {
                peer: self.peer_name,
                step: c.step,
            },
            Some(ControlKind::Abort) => CouplingError::PeerAborted {
                peer: self.peer_name,
                reason: c.reason_text(),
            },
            Some(ControlKind::Finish) => CouplingError::PeerAborted {
                peer: self.peer_name,
                reason: format!(
                    "it finished after {} steps while this side expected {expected} at step {step}",
                    c.step
                ),
            },
            None => CouplingError::PeerAborted {
                peer: self.peer_name,
                reason: format!("unknown control kind {}", c.kind),
            },
        }
    }
}

/// The four step-protocol services of a run, opened (or created) by either side.
struct StepServices<S: Flavour> {
    hello: PubSubOf<S, VehicleHello>,
    welcome: PubSubOf<S, TrackWelcome>,
    ws: PubSubOf<S, WheelState>,
    force: PubSubOf<S, InterfaceForce>,
}

impl<S: Flavour> StepServices<S> {
    fn open(link: &Link<S>) -> Result<Self, CouplingError> {
        let (node, id) = (&link.node, &link.run_id);
        Ok(Self {
            hello: open_pubsub(node, &service_name(id, "hello"))?,
            welcome: open_pubsub(node, &service_name(id, "welcome"))?,
            ws: open_pubsub(node, &step_service(id, "wheel_state"))?,
            force: open_pubsub(node, &step_service(id, "interface_force"))?,
        })
    }
}

/// The track's end of the transport (the server side of the lockstep).
pub struct IpcTrack<S: Flavour = ipc::Service> {
    link: Link<S>,
    services: StepServices<S>,
    hello_sub: Subscriber<S, VehicleHello, ()>,
    welcome_pub: Publisher<S, TrackWelcome, ()>,
    ws_sub: Subscriber<S, WheelState, ()>,
    force: ForcePorts<S>,
}

/// The track's interface-force publisher and a notifier of the vehicle's wake-up event, on a
/// node of their own with thread-safe handles: [`IpcTrack::force_sender`] lends them to the
/// rail worker that sends the force. (Fields drop in order: ports, services, node.)
struct ForcePorts<S: Flavour> {
    publisher: Publisher<S::Threadsafe, InterfaceForce, ()>,
    notifier: Notifier<S::Threadsafe>,
    _service: PubSubOf<S::Threadsafe, InterfaceForce>,
    _event: EventServiceOf<S::Threadsafe>,
    _node: Node<S::Threadsafe>,
}

impl<S: Flavour> ForcePorts<S> {
    fn open(link: &Link<S>) -> Result<Self, CouplingError> {
        let node = create_node::<S::Threadsafe>("railvib-track-force", &link.iox)?;
        let service = open_pubsub::<InterfaceForce, S::Threadsafe>(
            &node,
            &step_service(&link.run_id, "interface_force"),
        )?;
        let event = open_event(&node, &service_name(&link.run_id, "to_vehicle"))?;
        let port = |e: &dyn Debug| terr(format!("cannot create a track port: {e:?}"));
        Ok(Self {
            publisher: service.publisher_builder().create().map_err(|e| port(&e))?,
            notifier: event.notifier_builder().create().map_err(|e| port(&e))?,
            _service: service,
            _event: event,
            _node: node,
        })
    }
}

/// Sends the interface force; may be used from another thread than the one that owns the
/// [`IpcTrack`] (see [`IpcTrack::force_sender`]).
pub struct ForceSender<'a, S: Flavour = ipc::Service> {
    publisher: &'a Publisher<S::Threadsafe, InterfaceForce, ()>,
    notifier: &'a Notifier<S::Threadsafe>,
    notify: bool,
}

impl<S: Flavour> ForceSender<'_, S> {
    /// Sends the interface force of a step and wakes the vehicle (unless it busy-polls).
    #[inline]
    pub fn send(&self, f: &InterfaceForce) -> Result<(), CouplingError> {
        self.publisher
            .send_copy(*f)
            .map_err(|e| terr(format!("send the interface force to the vehicle: {e:?}")))?;
        if self.notify {
            self.notifier
                .notify()
                .map_err(|e| terr(format!("notify the vehicle: {e:?}")))?;
        }
        Ok(())
    }
}

impl IpcTrack {
    /// Opens (or creates) the run's services and all track-side ports, over shared memory
    /// between processes ([`ipc::Service`]); [`IpcTrack::open_flavour`] for another flavour.
    pub fn open(opts: &IpcOptions, interrupt: Arc<AtomicBool>) -> Result<Self, CouplingError> {
        Self::open_flavour(opts, interrupt)
    }
}

impl<S: Flavour> IpcTrack<S> {
    /// Opens (or creates) the run's services and all track-side ports on flavour `S`.
    pub fn open_flavour(
        opts: &IpcOptions,
        interrupt: Arc<AtomicBool>,
    ) -> Result<Self, CouplingError> {
        let link = Link::open(Sender::Track, opts, interrupt)?;
        let sv = StepServices::open(&link)?;
        let port = |e: &dyn Debug| terr(format!("cannot create a track port: {e:?}"));
        Ok(Self {
            hello_sub: sv
                .hello
                .subscriber_builder()
                .create()
                .map_err(|e| port(&e))?,
            welcome_pub: sv
                .welcome
                .publisher_builder()
                .create()
                .map_err(|e| port(&e))?,
            ws_sub: sv.ws.subscriber_builder().create().map_err(|e| port(&e))?,
            force: ForcePorts::open(&link)?,
            services: sv,
            link,
        })
    }

    /// The run id.
    pub fn run_id(&self) -> &str {
        &self.link.run_id
    }

    /// Wall time this side has waited for the vehicle's messages so far [s].
    pub fn waited(&self) -> f64 {
        self.link.waited.get()
    }

    /// Waits (up to the connect timeout) for a vehicle's hello.
    pub fn wait_hello(&mut self) -> Result<VehicleHello, CouplingError> {
        match self.link.wait_for(
            &self.hello_sub,
            "a vehicle hello",
            0,
            self.link.connect_timeout,
            || Ok(()),
        )? {
            Got::Msg(h) => {
                self.link.learn_peer(&self.services.hello);
                Ok(h)
            }
            Got::Control(c) => Err(self.link.control_error(&c, "a hello", 0)),
        }
    }

    /// Sends the welcome (accepted or refused), announcing this side's wait strategy.
    pub fn send_welcome(
        &mut self,
        mut w: TrackWelcome,
        hello: &VehicleHello,
    ) -> Result<(), CouplingError> {
        w.wait_strategy = code_of(self.link.wait) as u32;
        self.link.notify_peer = hello.wait_strategy != WaitCode::Busy as u32;
        self.link.send(&self.welcome_pub, w, "the welcome")
    }

    /// Sends a refusing welcome and lingers (up to [`LINGER`], while the vehicle lives) so the
    /// vehicle can read the reason: the samples of a publisher whose process has exited are
    /// gone.
    pub fn refuse(&mut self, w: TrackWelcome, hello: &VehicleHello) -> Result<(), CouplingError> {
        self.send_welcome(w, hello)?;
        self.link.linger();
        Ok(())
    }

    /// Receives the wheel state of step `step`.
    #[inline]
    pub fn receive_wheel_state(&mut self, step: u64) -> Result<WheelState, CouplingError> {
        match self.link.wait_for(
            &self.ws_sub,
            "the wheel state",
            step,
            self.link.peer_timeout,
            || Ok(()),
        )? {
            Got::Msg(ws) => Ok(ws),
            Got::Control(c) => Err(self.link.control_error(&c, "a wheel state", step)),
        }
    }

    /// Sends the interface force of a step.
    #[inline]
    pub fn send_force(&mut self, f: &InterfaceForce) -> Result<(), CouplingError> {
        self.force_sender().send(f)
    }

    /// The interface-force sender, which another thread may use while this one waits: the
    /// track node lends it to its rail worker for the step.
    #[inline]
    pub fn force_sender(&self) -> ForceSender<'_, S> {
        ForceSender {
            publisher: &self.force.publisher,
            notifier: &self.force.notifier,
            notify: self.link.notify_peer,
        }
    }

    /// After the last step: waits for the vehicle's finish and answers it.
    pub fn finish(&mut self, steps: u64) -> Result<(), CouplingError> {
        let ws_sub = &self.ws_sub;
        self.link.wait_finish("the finish message", steps, || {
            // A wheel state beyond the last step is a protocol error.
            match ws_sub
                .receive()
                .map_err(|e| terr(format!("receive: {e:?}")))?
            {
                Some(ws) => Err(CouplingError::StepMismatch {
                    expected: steps,
                    found: ws.step,
                }),
                None => Ok(()),
            }
        })?;
        self.link.send_control(ControlKind::Finish, steps, "")
    }

    /// Tells the vehicle that the track stops (abort or interruption), best effort, and
    /// waits (up to [`LINGER`]) until it has read it.
    pub fn stop(&self, kind: ControlKind, step: u64, reason: &str) {
        self.link.send_goodbye(kind, step, reason);
    }
}

/// The vehicle's end of the transport (the client side of the lockstep).
pub struct IpcVehicle<S: Flavour = ipc::Service> {
    link: Link<S>,
    services: StepServices<S>,
    hello_pub: Publisher<S, VehicleHello, ()>,
    welcome_sub: Subscriber<S, TrackWelcome, ()>,
    ws_pub: Publisher<S, WheelState, ()>,
    force_sub: Subscriber<S, InterfaceForce, ()>,
}

impl IpcVehicle {
    /// Opens (or creates) the run's services and all vehicle-side ports, over shared memory
    /// between processes ([`ipc::Service`]); [`IpcVehicle::open_flavour`] for another flavour.
    pub fn open(opts: &IpcOptions, interrupt: Arc<AtomicBool>) -> Result<Self, CouplingError> {
        Self::open_flavour(opts, interrupt)
    }
}

impl<S: Flavour> IpcVehicle<S> {
    /// Opens (or creates) the run's services and all vehicle-side ports on flavour `S`.
    pub fn open_flavour(
        opts: &IpcOptions,
        interrupt: Arc<AtomicBool>,
    ) -> Result<Self, CouplingError> {
        let link = Link::open(Sender::Vehicle, opts, interrupt)?;
        let sv = StepServices::open(&link)?;
        let port = |e: &dyn Debug| terr(format!("cannot create a vehicle port: {e:?}"));
        Ok(Self {
            hello_pub: sv
                .hello
                .publisher_builder()
                .create()
                .map_err(|e| port(&e))?,
            welcome_sub: sv
                .welcome
                .subscriber_builder()
                .create()
                .map_err(|e| port(&e))?,
            ws_pub: sv.ws.publisher_builder().create().map_err(|e| port(&e))?,
            force_sub: sv
                .force
                .subscriber_builder()
                .create()
                .map_err(|e| port(&e))?,
            services: sv,
            link,
        })
    }

    /// Sends the hello (repeated every 100 ms) until the track's welcome arrives, up to the
    /// connect timeout.
    pub fn handshake(&mut self, hello: VehicleHello) -> Result<TrackWelcome, CouplingError> {
        self.handshake_with(hello, || Ok(()))
    }

    /// [`handshake`](Self::handshake), calling `check` whenever the hello is resent: an error
    /// from it (say, the track's process has exited) ends the wait at once.
    pub fn handshake_with(
        &mut self,
        mut hello: VehicleHello,
        mut check: impl FnMut() -> Result<(), CouplingError>,
    ) -> Result<TrackWelcome, CouplingError> {
        hello.wait_strategy = code_of(self.link.wait) as u32;
        self.link.send(&self.hello_pub, hello, "the hello")?;
        let mut last = Instant::now();
        let got = {
            let link = &self.link;
            let hello_pub = &self.hello_pub;
            link.wait_for(
                &self.welcome_sub,
                "the track's welcome",
                0,
                link.connect_timeout,
                || {
                    if last.elapsed() >= HELLO_INTERVAL {
                        last = Instant::now();
                        check()?;
                        link.send(hello_pub, hello, "the hello")?;
                    }
                    Ok(())
                },
            )?
        };
        match got {
            Got::Msg(w) => {
                self.link.learn_peer(&self.services.welcome);
                self.link.notify_peer = w.wait_strategy != WaitCode::Busy as u32;
                Ok(w)
            }
            Got::Control(c) => Err(self.link.control_error(&c, "the welcome", 0)),
        }
    }

    /// Sends the wheel state of a step.
    #[inline]
    pub fn send_wheel_state(&mut self, ws: &WheelState) -> Result<(), CouplingError> {
        self.link.send(&self.ws_pub, *ws, "the wheel state")
    }

    /// Sets the hybrid strategy's spin budget (0: sleep on the event at once). The vehicle of
    /// a run with a communication step waits a whole interval of track steps for each answer:
    /// spinning through it would take the CPU a rail thread needs.
    pub fn set_spin(&mut self, spin: Duration) {
        self.link.spin = spin;
        self.link.spin_now.set(spin);
    }

    /// Receives the interface force of step `step`.
    #[inline]
    pub fn receive_force(&mut self, step: u64) -> Result<InterfaceForce, CouplingError> {
        match self.link.wait_for(
            &self.force_sub,
            "the interface force",
            step,
            self.link.peer_timeout,
            || Ok(()),
        )? {
            Got::Msg(f) => Ok(f),
            Got::Control(c) => Err(self.link.control_error(&c, "an interface force", step)),
        }
    }

    /// After the last step: sends the finish and waits (up to the peer timeout) for the
    /// track's answer, so the track has read it before this process leaves.
    pub fn finish(&mut self, steps: u64) -> Result<(), CouplingError> {
        self.link.send_control(ControlKind::Finish, steps, "")?;
        self.link.wait_finish("the finish answer", steps, || Ok(()))
    }

    /// Tells the track that the vehicle stops (abort or interruption), best effort, and
    /// waits (up to [`LINGER`]) until it has read it.
    pub fn stop(&self, kind: ControlKind, step: u64, reason: &str) {
        self.link.send_goodbye(kind, step, reason);
    }
}

impl<S: Flavour> TrackTransport for IpcTrack<S>
where
    Publisher<S::Threadsafe, InterfaceForce, ()>: Sync,
    Notifier<S::Threadsafe>: Sync,
{
    #[inline]
    fn receive_wheel_state(&mut self, step: u64) -> Result<WheelState, CouplingError> {
        IpcTrack::receive_wheel_state(self, step)
    }

    /// The force goes out from the beam's last rail thread at the start of its range (under
    /// shared-core placement: on the vehicle's CPU, which reads it next), so the send is off
    /// the main thread. The plane track sends first and then steps, so the vehicle's step
    /// overlaps the plane's.
    #[inline]
    fn advance_and_deliver(
        &mut self,
        track: &mut TrackNode,
        force: &InterfaceForce,
    ) -> Result<(), CouplingError> {
        let mut sent = Ok(());
        let sender = self.force_sender();
        track.advance_with(&mut || sent = sender.send(force));
        sent
    }

    fn finish(&mut self, steps: u64) -> Result<(), CouplingError> {
        IpcTrack::finish(self, steps)
    }

    fn stop(&mut self, kind: ControlKind, step: u64, reason: &str) {
        IpcTrack::stop(self, kind, step, reason);
    }

    #[inline]
    fn interrupted(&self) -> bool {
        self.link.interrupt.load(Ordering::Relaxed)
    }
}

impl<S: Flavour> VehicleTransport for IpcVehicle<S> {
    #[inline]
    fn send_wheel_state(&mut self, ws: &WheelState) -> Result<(), CouplingError> {
        IpcVehicle::send_wheel_state(self, ws)
    }

    #[inline]
    fn receive_force(&mut self, step: u64) -> Result<InterfaceForce, CouplingError> {
        IpcVehicle::receive_force(self, step)
    }

    fn finish(&mut self, steps: u64) -> Result<(), CouplingError> {
        IpcVehicle::finish(self, steps)
    }

    fn stop(&mut self, kind: ControlKind, step: u64, reason: &str) {
        IpcVehicle::stop(self, kind, step, reason);
    }

    #[inline]
    fn interrupted(&self) -> bool {
        self.link.interrupt.load(Ordering::Relaxed)
    }
}

/// Removes the shared memory of every iceoryx2 node on this machine whose process is gone
/// (best effort): what a side calls after it had to kill its peer.
pub fn remove_dead_nodes() {
    let cfg = Config::default();
    let _ = Node::<ipc::Service>::list(&cfg, |state| {
        if let NodeState::Dead(view) = state {
            let _ = view.try_remove_stale_resources();
        }
        CallbackProgression::Continue
    });
}
