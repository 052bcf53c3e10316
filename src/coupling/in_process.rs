//! In-process transport: the track and vehicle nodes of one process exchange the step messages
//! by direct calls, in the same order as over shared memory. [`InProcess`] is the track
//! loop's [`TrackTransport`]; the loop itself is [`lockstep::run_track`](super::lockstep).

use std::sync::atomic::{AtomicBool, Ordering};

use super::messages::{ControlKind, InterfaceForce, WheelState};
use super::transport::TrackTransport;
use super::CouplingError;
use super::{TrackNode, VehicleNode};

pub use super::lockstep::RunEnd;

/// Handshakes the two nodes (static equilibrium, Δt), without stepping.
pub fn connect(track: &mut TrackNode, vehicle: &mut VehicleNode) -> Result<(), CouplingError> {
    let hello = vehicle.hello();
    let welcome = track.accept(&hello)?;
    vehicle.start(&welcome)?;
    Ok(())
}

/// The vehicle node of this process as the track loop's peer: the wheel state is read from it
/// and the force applied to it by direct calls. There is nobody to tell about a stop (the
/// vehicle steps only inside the track's loop) and no finish handshake.
pub struct InProcess<'a> {
    vehicle: &'a mut VehicleNode,
    interrupt: &'a AtomicBool,
}

impl<'a> InProcess<'a> {
    /// The transport to `vehicle` (handshaken with the track, see [`connect`]); the run stops
    /// when `interrupt` is raised.
    pub fn new(vehicle: &'a mut VehicleNode, interrupt: &'a AtomicBool) -> Self {
        Self { vehicle, interrupt }
    }

    /// The vehicle node (after an exchange: its [`VehicleNode::signals_into`] gives the state
    /// at [`VehicleNode::record_time`]).
    #[inline]
    pub fn vehicle(&self) -> &VehicleNode {
        self.vehicle
    }
}

impl TrackTransport for InProcess<'_> {
    #[inline]
    fn receive_wheel_state(&mut self, step: u64) -> Result<WheelState, CouplingError> {
        self.vehicle.pop_outgoing().ok_or_else(|| {
            CouplingError::Handshake(format!(
                "the vehicle has no message for exchange {step} (not started, or past its end)"
            ))
        })
    }

    #[inline]
    fn advance_and_deliver(
        &mut self,
        track: &mut TrackNode,
        force: &InterfaceForce,
    ) -> Result<(), CouplingError> {
        // The vehicle advances while the track's worker threads sweep the rail.
        track.begin_advance();
        let advanced = self.vehicle.advance(force);
        track.finish_advance();
        advanced
    }

    fn finish(&mut self, _steps: u64) -> Result<(), CouplingError> {
        Ok(())
    }

    fn stop(&mut self, _kind: ControlKind, _step: u64, _reason: &str) {}

    #[inline]
    fn interrupted(&self) -> bool {
        self.interrupt.load(Ordering::Relaxed)
    }
}
