//! In-process transport: the track and vehicle nodes of one process exchange the step messages
//! by direct calls, in the same order as over shared memory.

use std::sync::atomic::{AtomicBool, Ordering};

use super::messages::{InterfaceForce, WheelState};
use super::CouplingError;
use super::{TrackNode, VehicleNode};

/// What an observer sees after each step n: both messages of the step and the two nodes after
/// they advanced to n + 1.
pub struct StepView<'a> {
    /// Vehicle → track message of step n.
    pub wheel: &'a WheelState,
    /// Track → vehicle message of step n.
    pub force: &'a InterfaceForce,
    /// Track node after the step.
    pub track: &'a TrackNode,
    /// Vehicle node after the step (its [`VehicleNode::signals_into`] gives step n).
    pub vehicle: &'a VehicleNode,
}

/// How a lockstep run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// All steps were taken.
    Completed,
    /// The interrupt flag was raised; the run stopped after the given number of steps.
    Interrupted,
}

/// Handshakes the two nodes (static equilibrium, Δt), without stepping.
pub fn connect(track: &mut TrackNode, vehicle: &mut VehicleNode) -> Result<(), CouplingError> {
    let hello = vehicle.hello();
    let welcome = track.accept(&hello)?;
    vehicle.start(&welcome)?;
    Ok(())
}

/// Runs the lockstep loop to the end, calling `observe` after every step. Checks `interrupt`
/// every 1024 steps.
pub fn run_lockstep<F>(
    track: &mut TrackNode,
    vehicle: &mut VehicleNode,
    interrupt: &AtomicBool,
    mut observe: F,
) -> Result<RunEnd, CouplingError>
where
    F: FnMut(&StepView<'_>),
{
    let n_steps = track.n_steps();
    for n in 0..n_steps {
        if n % 1024 == 0 && interrupt.load(Ordering::Relaxed) {
            return Ok(RunEnd::Interrupted);
        }
        let ws = vehicle.wheel_state();
        let f = track.contact(&ws)?;
        // The vehicle advances while the track's worker threads sweep the rail.
        track.begin_advance();
        let advanced = vehicle.advance(&f);
        track.finish_advance();
        advanced?;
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
            vehicle,
        });
    }
    Ok(RunEnd::Completed)
}
