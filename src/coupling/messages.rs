//! Step-protocol messages. Fixed-size `#[repr(C)]` payloads with no heap, so the same bytes can
//! travel through shared memory; `msgs/PROTOCOL.md` documents every field with its unit,
//! `msgs/railvib_protocol.h` and `tools/railvib_protocol.py` mirror the layouts for C and
//! Python peers. Each payload carries an explicit iceoryx2 type name (`railvib::<Type>`), so a
//! peer built against another layout cannot even open the service.

use iceoryx2::prelude::ZeroCopySend;

/// Protocol version; a peer with another version is refused at the handshake. The handshake
/// payloads ([`VehicleHello`], [`TrackWelcome`], [`Control`]) keep their version-2 layout, so
/// that a peer of another version can still open the handshake services and be told; the
/// per-exchange payloads travel on services whose names carry the version
/// ([`STEP_SERVICE_SUFFIX`]).
pub const PROTOCOL_VERSION: u32 = 3;

/// Suffix of the per-exchange service names (`wheel_state.v3`, `interface_force.v3`): a peer
/// of another version never opens them with its own layout.
pub const STEP_SERVICE_SUFFIX: &str = ".v3";

/// Largest number of wheels a message carries (the run's limit, [`crate::config::MAX_WHEELS`]).
pub use crate::config::MAX_WHEELS;

/// Length of the model-identity text fields [bytes], NUL-padded UTF-8.
pub const TEXT_LEN: usize = 64;

/// Length of the reason text fields (refusal, abort) [bytes], NUL-padded UTF-8.
pub const REASON_LEN: usize = 128;

/// Which side owns each wheel's interface body, and so what crosses the cut at an exchange
/// (`coupling.interface`). The body is the rigid wheel on the beam track, the axle body on the
/// plane track (whose deformable wheel disc always lives in the track).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterfaceKind {
    /// The vehicle owns the body and sends its state; the track returns the interface force,
    /// computed at every solver sub-step from a predicted body trajectory.
    Contact = 1,
    /// The body lives in the track process (the stiff contact loop inside one solver); the
    /// vehicle sends the force its suspension and loads put on the body and gets the body's
    /// state back.
    Axle = 2,
}

impl InterfaceKind {
    /// The kind of a raw `u32`, `None` if unknown.
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::Contact),
            2 => Some(Self::Axle),
            _ => None,
        }
    }

    /// The config spelling, `"contact"` or `"axle"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Contact => "contact",
            Self::Axle => "axle",
        }
    }
}

impl From<crate::config::CouplingInterface> for InterfaceKind {
    fn from(i: crate::config::CouplingInterface) -> Self {
        match i {
            crate::config::CouplingInterface::Contact => InterfaceKind::Contact,
            crate::config::CouplingInterface::Axle => InterfaceKind::Axle,
        }
    }
}

/// Name of a raw interface-kind code for messages (`"contact"`, `"axle"` or `"kind N"`).
pub fn interface_kind_name(v: u32) -> String {
    InterfaceKind::from_u32(v).map_or_else(|| format!("kind {v}"), |k| k.name().to_string())
}

/// How a side waits for the peer's next message. Each side announces its own in the handshake;
/// a sender wakes the peer through its event service unless the peer busy-polls.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaitCode {
    /// Spins on the subscriber; never sleeps.
    Busy = 0,
    /// Sleeps on an event listener until notified.
    Event = 1,
    /// Spins for a bounded time, then sleeps on the event listener.
    Hybrid = 2,
}

impl WaitCode {
    /// The code of a raw `u32`, `None` if unknown.
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Busy),
            1 => Some(Self::Event),
            2 => Some(Self::Hybrid),
            _ => None,
        }
    }
}

/// Copies `s` into a NUL-padded fixed field of `N` bytes (truncated at a character boundary,
/// at least one NUL kept).
pub fn text_field<const N: usize>(s: &str) -> [u8; N] {
    let mut out = [0u8; N];
    let mut end = s.len().min(N.saturating_sub(1));
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    out[..end].copy_from_slice(&s.as_bytes()[..end]);
    out
}

/// Reads a NUL-padded fixed text field.
pub fn field_text<const N: usize>(f: &[u8; N]) -> String {
    let end = f.iter().position(|&b| b == 0).unwrap_or(N);
    String::from_utf8_lossy(&f[..end]).into_owned()
}

/// Vehicle → track, once before stepping: who the vehicle is and the static wheel loads.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("railvib::VehicleHello")]
pub struct VehicleHello {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub protocol_version: u32,
    /// [`InterfaceKind`] as u32.
    pub interface_kind: u32,
    /// Wheels in use, 1 ..= [`MAX_WHEELS`].
    pub n_wheels: u32,
    /// [`WaitCode`] of the vehicle, as u32.
    pub wait_strategy: u32,
    /// Size of [`WheelState`] on the sender [bytes] (layout check).
    pub wheel_state_size: u32,
    /// Size of [`InterfaceForce`] on the sender [bytes] (layout check).
    pub interface_force_size: u32,
    /// Size of [`Control`] on the sender [bytes] (layout check).
    pub control_size: u32,
    /// Communication step the vehicle asks for [ns] (`coupling.communication_step`); 0: the
    /// solver step, one exchange per track step. The track refuses a value other than its own.
    pub communication_step_ns: u32,
    /// Stable central-difference step of the vehicle alone [s] (`f64::INFINITY` if none).
    pub dt_limit: f64,
    /// Mass of the body that carries each interface point [kg] (for the contact's share of the
    /// stable step).
    pub interface_mass: [f64; MAX_WHEELS],
    /// Static vertical load of each wheel on the rail [N] (compressive).
    pub static_load: [f64; MAX_WHEELS],
    /// Wheel position at t = 0 [m].
    pub start_x: [f64; MAX_WHEELS],
    /// Vehicle model identity, NUL-padded UTF-8.
    pub model_id: [u8; TEXT_LEN],
}

/// Track → vehicle, answer to [`VehicleHello`]: acceptance and the static interface
/// displacement of each wheel.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("railvib::TrackWelcome")]
pub struct TrackWelcome {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub protocol_version: u32,
    /// 1 if the track accepts the vehicle, 0 if it refuses (see `reason`).
    pub accepted: u32,
    /// Wheels in use.
    pub n_wheels: u32,
    /// [`WaitCode`] of the track, as u32.
    pub wait_strategy: u32,
    /// Size of [`InterfaceForce`] on the sender [bytes] (layout check).
    pub interface_force_size: u32,
    /// Track solver steps per exchange m ≥ 1: the communication step is H = m·`dt`.
    pub substeps: u32,
    /// The track's solver step Δt [s], ≤ the vehicle's `dt_limit`; with one sub-step per
    /// exchange, the vehicle's step too.
    pub dt: f64,
    /// Exchanges to run (with one sub-step per exchange: the steps).
    pub n_steps: u64,
    /// Static vertical displacement of each interface point [m] (z up) under the static loads.
    pub static_z: [f64; MAX_WHEELS],
    /// Track model identity, NUL-padded UTF-8.
    pub model_id: [u8; TEXT_LEN],
    /// Why the vehicle was refused (empty when accepted).
    pub reason: [u8; REASON_LEN],
}

/// Vehicle → track, at every exchange k: the interface at T_k = k·H.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("railvib::WheelState")]
pub struct WheelState {
    /// Exchange index k.
    pub step: u64,
    /// Simulation time T_k = k·H [s].
    pub time: f64,
    /// Wheels in use.
    pub n_wheels: u32,
    /// Reserved, 0.
    pub reserved: u32,
    /// Position of each wheel along the track at T_k [m].
    pub x: [f64; MAX_WHEELS],
    /// Vertical displacement of each interface body at T_k [m] (z up). `axle`: the vehicle's
    /// prediction, which enters only the vehicle's share F_s of `applied_force`.
    pub z: [f64; MAX_WHEELS],
    /// Vertical velocity of each interface body at T_k − ½Δt [m/s]. `axle`: as `z`.
    pub vz: [f64; MAX_WHEELS],
    /// Every force on each interface body but the interface force, at T_k [N] (z up):
    /// suspension forces (with velocities at T_k − ½Δt) and the body's own weight and dead
    /// loads. `axle`: what the track's body carries over the interval; `contact`: what the
    /// track's predictor holds.
    pub applied_force: [f64; MAX_WHEELS],
    /// Stiffness of `applied_force` in its own body's displacement [N/m], k_b = −∂F/∂z_b ≥ 0
    /// (the primary suspension's): the track takes the body's own share of the force at the
    /// body's actual place, F = F_s(τ) − k_b·z_b − c_b·ż_b, and predicts only the vehicle's
    /// share F_s = `applied_force` + k_b·z + c_b·ż.
    pub applied_stiffness: [f64; MAX_WHEELS],
    /// Damping of `applied_force` in its own body's velocity [N·s/m], c_b = −∂F/∂ż_b ≥ 0.
    pub applied_damping: [f64; MAX_WHEELS],
    /// Travel speed of the wheels at T_k [m/s] (positions within the interval:
    /// x + speed·τ + ½·acceleration·τ²).
    pub speed: f64,
    /// Travel acceleration of the wheels at T_k [m/s²].
    pub acceleration: f64,
}

impl WheelState {
    /// True when every used wheel's displacement is finite.
    #[inline]
    pub fn finite(&self) -> bool {
        let n = (self.n_wheels as usize).min(MAX_WHEELS);
        self.z[..n].iter().all(|z| z.is_finite())
    }
}

impl Default for WheelState {
    fn default() -> Self {
        Self {
            step: 0,
            time: 0.0,
            n_wheels: 0,
            reserved: 0,
            x: [0.0; MAX_WHEELS],
            z: [0.0; MAX_WHEELS],
            vz: [0.0; MAX_WHEELS],
            applied_force: [0.0; MAX_WHEELS],
            applied_stiffness: [0.0; MAX_WHEELS],
            applied_damping: [0.0; MAX_WHEELS],
            speed: 0.0,
            acceleration: 0.0,
        }
    }
}

/// Track → vehicle, answer to the [`WheelState`] of exchange k, after the track's sub-steps
/// t_j = T_k + j·Δt, j = 0 … m − 1, of the interval [T_k, T_k + H].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("railvib::InterfaceForce")]
pub struct InterfaceForce {
    /// Exchange index k (must echo the [`WheelState`]).
    pub step: u64,
    /// Simulation time T_k [s].
    pub time: f64,
    /// Wheels in use.
    pub n_wheels: u32,
    /// Reserved, 0.
    pub reserved: u32,
    /// Interface force on each body, impulse-averaged over the interval [N], compressive ≥ 0
    /// (pushes the body up): (1/m) Σⱼ F(t_j), so that F·H is the impulse the track's
    /// central-difference sub-steps applied. With one sub-step: the force at T_k.
    pub force: [f64; MAX_WHEELS],
    /// Rail displacement under each wheel at T_k [m] (z up).
    pub z_rail: [f64; MAX_WHEELS],
    /// Rail velocity under each wheel at T_k − ½Δt [m/s].
    pub vz_rail: [f64; MAX_WHEELS],
    /// 1 where the wheel touches the rail at T_k, 0 where contact is lost.
    pub in_contact: [u32; MAX_WHEELS],
    /// Interface force of the last sub-step, at T_k + H − Δt [N].
    pub force_end: [f64; MAX_WHEELS],
    /// The track's interface body at T_k + H [m]: `axle`, the body itself; `contact`, the
    /// end of the predicted trajectory.
    pub z_body: [f64; MAX_WHEELS],
    /// Velocity of the track's interface body at T_k + H − ½Δt [m/s].
    pub vz_body: [f64; MAX_WHEELS],
}

impl InterfaceForce {
    /// True when every used wheel's force is finite.
    #[inline]
    pub fn finite(&self) -> bool {
        let n = (self.n_wheels as usize).min(MAX_WHEELS);
        self.force[..n].iter().all(|f| f.is_finite())
    }
}

impl Default for InterfaceForce {
    fn default() -> Self {
        Self {
            step: 0,
            time: 0.0,
            n_wheels: 0,
            reserved: 0,
            force: [0.0; MAX_WHEELS],
            z_rail: [0.0; MAX_WHEELS],
            vz_rail: [0.0; MAX_WHEELS],
            in_contact: [0; MAX_WHEELS],
            force_end: [0.0; MAX_WHEELS],
            z_body: [0.0; MAX_WHEELS],
            vz_body: [0.0; MAX_WHEELS],
        }
    }
}

/// Who sent a [`Control`] message.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sender {
    /// The track process.
    Track = 1,
    /// The vehicle process.
    Vehicle = 2,
}

/// What a [`Control`] message says.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlKind {
    /// The sender has taken all steps (and, for the vehicle, written its outputs). The track
    /// answers the vehicle's `Finish` with its own.
    Finish = 1,
    /// The sender stops because of an error described in `reason`.
    Abort = 2,
    /// The sender stops because it was asked to (SIGINT/SIGTERM).
    Interrupted = 3,
}

impl ControlKind {
    /// The kind of a raw `u32`, `None` if unknown.
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::Finish),
            2 => Some(Self::Abort),
            3 => Some(Self::Interrupted),
            _ => None,
        }
    }
}

/// Either direction, at the end of a run: finish, abort or interruption, with a reason.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("railvib::Control")]
pub struct Control {
    /// [`Sender`] as u32.
    pub sender: u32,
    /// [`ControlKind`] as u32.
    pub kind: u32,
    /// Steps the sender has completed.
    pub step: u64,
    /// Why (abort, interruption), NUL-padded UTF-8; empty for finish.
    pub reason: [u8; REASON_LEN],
}

impl Control {
    /// A control message.
    pub fn new(sender: Sender, kind: ControlKind, step: u64, reason: &str) -> Self {
        Self {
            sender: sender as u32,
            kind: kind as u32,
            step,
            reason: text_field(reason),
        }
    }

    /// The reason as text.
    pub fn reason_text(&self) -> String {
        field_text(&self.reason)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{align_of, offset_of, size_of};

    #[test]
    fn layouts_match_msgs_protocol_md() {
        assert_eq!(size_of::<WheelState>(), 424);
        assert_eq!(offset_of!(WheelState, applied_force), 24 + 3 * 64);
        assert_eq!(offset_of!(WheelState, applied_damping), 24 + 5 * 64);
        assert_eq!(offset_of!(WheelState, speed), 24 + 6 * 64);
        assert_eq!(size_of::<InterfaceForce>(), 440);
        assert_eq!(offset_of!(InterfaceForce, force_end), 24 + 3 * 64 + 32);
        assert_eq!(offset_of!(InterfaceForce, vz_body), 24 + 5 * 64 + 32);
        assert_eq!(align_of::<WheelState>(), 8);
        assert_eq!(offset_of!(WheelState, x), 24);
        assert_eq!(offset_of!(WheelState, vz), 24 + 2 * 64);
        assert_eq!(offset_of!(InterfaceForce, in_contact), 24 + 3 * 64);
        assert_eq!(offset_of!(VehicleHello, dt_limit), 32);
        assert_eq!(size_of::<VehicleHello>(), 296);
        assert_eq!(offset_of!(TrackWelcome, static_z), 40);
        assert_eq!(size_of::<TrackWelcome>(), 296);
        assert_eq!(size_of::<Control>(), 144);
    }

    #[test]
    fn text_fields_round_trip_and_truncate_on_char_boundaries() {
        assert_eq!(
            field_text(&text_field::<64>("railvib beam")),
            "railvib beam"
        );
        let long = "é".repeat(40);
        let t = field_text(&text_field::<TEXT_LEN>(&long));
        assert!(t.len() < TEXT_LEN && long.starts_with(&t));
    }
}
