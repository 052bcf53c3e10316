//! The transport seam: what each side's lockstep loop needs from its peer.
//!
//! The loops in [`lockstep`](super::lockstep) are written once against these two traits:
//!
//! ```text
//!   track loop (TrackTransport)                 vehicle loop (VehicleTransport)
//!   receive_wheel_state(n)        ◄─WheelState{n}──  send_wheel_state
//!   track.contact
//!   advance_and_deliver(track, F) ──InterfaceForce{n}►  receive_force(n), vehicle.advance
//!   …
//!   finish(n_steps)               ◄──finish──►       finish(n_steps)
//!   stop(Abort | Interrupted, step, reason)          stop(Abort | Interrupted, step, reason)
//! ```
//!
//! Implementations: [`InProcess`](super::in_process::InProcess) (the vehicle node of the same
//! process, called directly; track side only) and the iceoryx2 ends
//! [`IpcTrack`](super::ipc::IpcTrack) / [`IpcVehicle`](super::ipc::IpcVehicle) (both sides, over
//! `ipc` or `local` services).
//!
//! Handshakes are not part of the seam: they interleave with each side's set-up (run folder,
//! telemetry) and differ per transport; the seam starts once both sides have agreed on Δt and
//! the step count.

use super::messages::{ControlKind, InterfaceForce, WheelState};
use super::{CouplingError, TrackNode};

/// The track loop's peer: the vehicle, wherever it runs.
pub trait TrackTransport {
    /// The wheel state of step `step` (the step is also used in error messages; the track node
    /// checks the step number the message carries).
    ///
    /// A peer that stopped instead ends the wait with [`CouplingError::PeerAborted`] or
    /// [`CouplingError::PeerInterrupted`]; this side's interrupt flag, seen while waiting, with
    /// [`CouplingError::Interrupted`].
    fn receive_wheel_state(&mut self, step: u64) -> Result<WheelState, CouplingError>;

    /// Advances `track` to step n + 1 and delivers `force` (of step n) to the vehicle *during*
    /// that advance, in the order that suits the transport: in process, the vehicle steps
    /// while the rail worker threads sweep (`begin_advance`, vehicle, `finish_advance`); over
    /// iceoryx2 the beam's last rail worker sends the force at the start of its range
    /// (`advance_with`), so the vehicle's step overlaps the track's.
    fn advance_and_deliver(
        &mut self,
        track: &mut TrackNode,
        force: &InterfaceForce,
    ) -> Result<(), CouplingError>;

    /// After the last of `steps` steps: the finish handshake (waits for the vehicle's finish
    /// and answers it).
    fn finish(&mut self, steps: u64) -> Result<(), CouplingError>;

    /// Tells the vehicle that the track stops at `step` (`kind` is [`ControlKind::Abort`] or
    /// [`ControlKind::Interrupted`]), best effort; may wait briefly until the vehicle has read
    /// it.
    fn stop(&mut self, kind: ControlKind, step: u64, reason: &str);

    /// True once this side has been asked to stop (SIGINT/SIGTERM: the interrupt flag).
    fn interrupted(&self) -> bool;
}

/// The vehicle loop's peer: the track, in another process or thread.
pub trait VehicleTransport {
    /// Sends the wheel state of a step.
    fn send_wheel_state(&mut self, ws: &WheelState) -> Result<(), CouplingError>;

    /// The interface force of step `step`, or how the wait ended (as
    /// [`TrackTransport::receive_wheel_state`]).
    fn receive_force(&mut self, step: u64) -> Result<InterfaceForce, CouplingError>;

    /// After the last of `steps` steps: sends the finish and waits for the track's answer.
    fn finish(&mut self, steps: u64) -> Result<(), CouplingError>;

    /// Tells the track that the vehicle stops at `step` (`kind` is [`ControlKind::Abort`] or
    /// [`ControlKind::Interrupted`]), best effort; may wait briefly until the track has read
    /// it.
    fn stop(&mut self, kind: ControlKind, step: u64, reason: &str);

    /// True once this side has been asked to stop (SIGINT/SIGTERM: the interrupt flag).
    fn interrupted(&self) -> bool;
}
