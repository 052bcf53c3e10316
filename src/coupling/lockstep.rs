//! The lockstep loops, written once over the [`transport`](super::transport) seam: the track's
//! ([`run_track`], for an in-process run and for the track process) and the vehicle's
//! ([`run_vehicle`] and [`finish_vehicle`], for the vehicle process).
//!
//! ```text
//!   for n in 0..n_steps:
//!       every 1024 steps: interrupt flag?  → stop(Interrupted), RunEnd::Interrupted
//!       track:   ws = receive_wheel_state(n); F = track.contact(ws);
//!                advance_and_deliver(track, F); diverged?; observe(step view)
//!       vehicle: F = receive_force(n); vehicle.advance(F); send_wheel_state(n + 1); observe
//!   finish handshake
//! ```
//!
//! How a run ends, on either side:
//! * [`CouplingError::Interrupted`] (this side's flag, seen while waiting): the peer is told
//!   (`stop(Interrupted)`) and the run ends [`RunEnd::Interrupted`];
//! * [`CouplingError::PeerInterrupted`]: [`RunEnd::Interrupted`], nothing sent back;
//! * an error the peer caused (it aborted, died or vanished): returned, nothing sent back;
//! * any other error (a step mismatch, a divergence, a transport failure): the peer is told
//!   (`stop(Abort)` with the error's text) and the error is returned.

use super::messages::{ControlKind, InterfaceForce, WheelState};
use super::transport::{TrackTransport, VehicleTransport};
use super::{CouplingError, TrackNode, VehicleNode};

/// Steps between checks of the interrupt flag inside the loops.
pub const INTERRUPT_EVERY: u64 = 1024;

/// Steps between calls of the track loop's progress callback.
pub const PROGRESS_EVERY: u64 = 8192;

/// How a lockstep run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// All steps were taken.
    Completed,
    /// The interrupt flag was raised (on this side or the peer's); the run stopped early.
    Interrupted,
}

/// What the track loop's observer sees after each step n: both messages of the step, the
/// track node after it advanced to n + 1, and the transport (in process: the vehicle node,
/// also after the step).
pub struct StepView<'a, P> {
    /// Vehicle → track message of step n.
    pub wheel: &'a WheelState,
    /// Track → vehicle message of step n.
    pub force: &'a InterfaceForce,
    /// Track node after the step.
    pub track: &'a TrackNode,
    /// The transport to the vehicle.
    pub peer: &'a P,
}

/// True when the error comes from the peer, so this side must not send an abort back.
pub fn peer_caused(e: &CouplingError) -> bool {
    matches!(
        e,
        CouplingError::PeerAborted { .. }
            | CouplingError::PeerDied { .. }
            | CouplingError::PeerGone { .. }
            | CouplingError::PeerInterrupted { .. }
    )
}

/// How an error ends this side's run (see the module docs); `stop` tells the peer.
fn settle(
    e: CouplingError,
    step: u64,
    stop: impl FnOnce(ControlKind, u64, &str),
) -> Result<RunEnd, CouplingError> {
    match e {
        CouplingError::Interrupted { .. } => {
            stop(ControlKind::Interrupted, step, &e.to_string());
            Ok(RunEnd::Interrupted)
        }
        CouplingError::PeerInterrupted { .. } => Ok(RunEnd::Interrupted),
        e if peer_caused(&e) => Err(e),
        e => {
            stop(ControlKind::Abort, step, &e.to_string());
            Err(e)
        }
    }
}

/// Runs the track's side of the lockstep to its end over `port`: steps `track` to
/// [`TrackNode::n_steps`], calling `observe` after every step and `progress(done)` every
/// [`PROGRESS_EVERY`] steps, then performs the finish handshake. Checks the interrupt flag
/// every [`INTERRUPT_EVERY`] steps.
pub fn run_track<T, O, P>(
    track: &mut TrackNode,
    port: &mut T,
    mut observe: O,
    mut progress: P,
) -> Result<RunEnd, CouplingError>
where
    T: TrackTransport,
    O: FnMut(&StepView<'_, T>),
    P: FnMut(u64),
{
    match track_steps(track, port, &mut observe, &mut progress) {
        Ok(end) => Ok(end),
        Err(e) => settle(e, track.step(), |kind, step, reason| {
            port.stop(kind, step, reason)
        }),
    }
}

#[inline]
fn track_steps<T, O, P>(
    track: &mut TrackNode,
    port: &mut T,
    observe: &mut O,
    progress: &mut P,
) -> Result<RunEnd, CouplingError>
where
    T: TrackTransport,
    O: FnMut(&StepView<'_, T>),
    P: FnMut(u64),
{
    let n_steps = track.n_steps();
    for n in 0..n_steps {
        if n % INTERRUPT_EVERY == 0 && port.interrupted() {
            port.stop(
                ControlKind::Interrupted,
                n,
                "the track was interrupted (SIGINT/SIGTERM)",
            );
            return Ok(RunEnd::Interrupted);
        }
        let ws = port.receive_wheel_state(n)?;
        let f = track.contact(&ws)?;
        port.advance_and_deliver(track, &f)?;
        if !f.finite() || !ws.finite() {
            return Err(CouplingError::Diverged {
                step: n,
                time: ws.time,
                what: "the contact force",
            });
        }
        observe(&StepView {
            wheel: &ws,
            force: &f,
            track,
            peer: port,
        });
        if (n + 1) % PROGRESS_EVERY == 0 {
            progress(n + 1);
        }
    }
    port.finish(n_steps)?;
    Ok(RunEnd::Completed)
}

/// Runs the vehicle's side of the lockstep over `port`: steps `vehicle` (started by the
/// handshake) to [`VehicleNode::n_steps`], calling `observe(n, t_n, vehicle)` after every step
/// n (the vehicle then at n + 1; its signals give step n). Checks the interrupt flag every
/// [`INTERRUPT_EVERY`] steps. Does not say finish: the caller completes its outputs first and
/// then calls [`finish_vehicle`] if the run completed.
pub fn run_vehicle<T, O>(
    vehicle: &mut VehicleNode,
    port: &mut T,
    mut observe: O,
) -> Result<RunEnd, CouplingError>
where
    T: VehicleTransport,
    O: FnMut(u64, f64, &VehicleNode),
{
    match vehicle_steps(vehicle, port, &mut observe) {
        Ok(end) => Ok(end),
        Err(e) => settle(e, vehicle.step(), |kind, step, reason| {
            port.stop(kind, step, reason)
        }),
    }
}

#[inline]
fn vehicle_steps<T, O>(
    vehicle: &mut VehicleNode,
    port: &mut T,
    observe: &mut O,
) -> Result<RunEnd, CouplingError>
where
    T: VehicleTransport,
    O: FnMut(u64, f64, &VehicleNode),
{
    let n_steps = vehicle.n_steps();
    let mut ws = vehicle.wheel_state();
    if n_steps > 0 {
        port.send_wheel_state(&ws)?;
    }
    for n in 0..n_steps {
        if n % INTERRUPT_EVERY == 0 && port.interrupted() {
            port.stop(
                ControlKind::Interrupted,
                n,
                "the vehicle was interrupted (SIGINT/SIGTERM)",
            );
            return Ok(RunEnd::Interrupted);
        }
        let f = port.receive_force(n)?;
        vehicle.advance(&f)?;
        // The next state goes out before the bookkeeping: the track waits for it.
        let time = ws.time;
        if n + 1 < n_steps {
            ws = vehicle.wheel_state();
            port.send_wheel_state(&ws)?;
        }
        observe(n, time, vehicle);
    }
    Ok(RunEnd::Completed)
}

/// The vehicle's finish handshake after a completed [`run_vehicle`] of `steps` steps: says
/// finish and waits for the track's answer. An interruption meanwhile ends the run
/// [`RunEnd::Interrupted`]; other errors as in the loop.
pub fn finish_vehicle<T: VehicleTransport>(
    port: &mut T,
    steps: u64,
) -> Result<RunEnd, CouplingError> {
    match port.finish(steps) {
        Ok(()) => Ok(RunEnd::Completed),
        Err(e) => settle(e, steps, |kind, step, reason| port.stop(kind, step, reason)),
    }
}
