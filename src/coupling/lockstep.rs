//! The lockstep loops, written once over the [`transport`](super::transport) seam: the track's
//! ([`run_track`], for an in-process run and for the track process) and the vehicle's
//! ([`run_vehicle`] and [`finish_vehicle`], for the vehicle process).
//!
//! ```text
//!   for k in 0..n_exchanges:
//!       every 1024 solver steps: interrupt flag?  → stop(Interrupted), RunEnd::Interrupted
//!       track:   ws = receive_wheel_state(k); track.begin_exchange(ws)
//!                for each of the m sub-steps: track.substep_contact()
//!                    last: advance_and_deliver(track, answer) — else track.advance()
//!                    diverged?; observe(sub-step view)
//!       vehicle: F = receive_force(k); vehicle.advance(F); send what it queued; observe
//!   finish handshake
//! ```
//!
//! The vehicle queues its messages itself ([`VehicleNode::pop_outgoing`]): with the `contact`
//! interface one per answer (it needs the answer to integrate the interval), with `axle` one
//! ahead (it integrates the next interval with the body state it was sent, so its message of
//! T_{k+1} is on its way while the track runs interval k).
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

/// What the track loop's observer sees after each solver step n: the interface of the step as
/// a message pair, the track node after it advanced to n + 1, and the transport (in process:
/// the vehicle node, after the exchange when `exchange_end`).
pub struct StepView<'a, P> {
    /// The wheels of solver step n: `step` is n, `time` t_n, positions and body heights as
    /// the track used them.
    pub wheel: &'a WheelState,
    /// The forces and rail of solver step n.
    pub force: &'a InterfaceForce,
    /// Exchange the step belongs to.
    pub exchange: u64,
    /// True after the last sub-step of the exchange (the vehicle has its answer).
    pub exchange_end: bool,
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
    let n_exchanges = track.n_exchanges();
    let m = u64::from(track.substeps());
    let check_every = (INTERRUPT_EVERY / m).max(1);
    for k in 0..n_exchanges {
        if k.is_multiple_of(check_every) && port.interrupted() {
            port.stop(
                ControlKind::Interrupted,
                k,
                "the track was interrupted (SIGINT/SIGTERM)",
            );
            return Ok(RunEnd::Interrupted);
        }
        let ws = port.receive_wheel_state(k)?;
        track.begin_exchange(&ws)?;
        loop {
            track.substep_contact()?;
            let last = track.last_substep();
            if last {
                let answer = *track.answer();
                port.advance_and_deliver(track, &answer)?;
            } else {
                track.advance();
            }
            let (wheel, force) = track.substep_view();
            if !force.finite() || !wheel.finite() {
                return Err(CouplingError::Diverged {
                    step: wheel.step,
                    time: wheel.time,
                    what: "the contact force",
                });
            }
            observe(&StepView {
                wheel,
                force,
                exchange: k,
                exchange_end: last,
                track,
                peer: port,
            });
            let done = track.step();
            if done.is_multiple_of(PROGRESS_EVERY) {
                progress(done);
            }
            if last {
                break;
            }
        }
    }
    port.finish(n_exchanges)?;
    Ok(RunEnd::Completed)
}

/// Runs the vehicle's side of the lockstep over `port`: steps `vehicle` (started by the
/// handshake) through [`VehicleNode::n_steps`] exchanges, calling `observe(k, t, vehicle)`
/// after every exchange k (`t` is [`VehicleNode::record_time`], the time its signals give).
/// Checks the interrupt flag every [`INTERRUPT_EVERY`] solver steps. Does not say finish: the caller completes its outputs first and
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
    let n_exchanges = vehicle.n_steps();
    let check_every = (INTERRUPT_EVERY / u64::from(vehicle.track_substeps())).max(1);
    while let Some(ws) = vehicle.pop_outgoing() {
        port.send_wheel_state(&ws)?;
    }
    for k in 0..n_exchanges {
        if k.is_multiple_of(check_every) && port.interrupted() {
            port.stop(
                ControlKind::Interrupted,
                k,
                "the vehicle was interrupted (SIGINT/SIGTERM)",
            );
            return Ok(RunEnd::Interrupted);
        }
        let f = port.receive_force(k)?;
        vehicle.advance(&f)?;
        // The next message goes out before the bookkeeping: the track waits for it.
        while let Some(ws) = vehicle.pop_outgoing() {
            port.send_wheel_state(&ws)?;
        }
        observe(k, vehicle.record_time(), vehicle);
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
