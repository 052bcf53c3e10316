//! The time-stepping track seam: what the coupling's track node needs from a track model,
//! whichever it is.
//!
//! A run uses it in this order:
//! ```text
//!   check_wheels(wheels)             refuse a vehicle the model cannot carry
//!   prepare(wheels)                  build what depends on the wheels' start (plane: the static contact)
//!   coupled_eigenvalue_bound(..)     → the stable step of track + contact + vehicle
//!   start(wheels, Δt, speed, z)      static equilibrium under the static loads, the solver at Δt
//!   per step n:
//!     contact(x, z, out)             the interface of step n at the wheels, loads applied to the track
//!     begin_advance / finish_advance (or advance_with)   the track to n + 1
//!     rail_velocity_under(i), sample(i, ..)              what the step left, for the node's samples
//! ```
//! [`BeamTimeTrack`](super::beam::time_track::BeamTimeTrack) (the contact point: a Hertz spring
//! between wheel and rail) and [`PlaneTimeTrack`](super::plane::time_track::PlaneTimeTrack)
//! (the axle: deformable wheels with frictional contact inside the track) implement it.

use super::{TrackError, TrackFigures};
use crate::platform::ThreadLayout;

/// A wheel at the start of a run, as the vehicle announces it in the handshake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelStart {
    /// Position along the track at t = 0 [m].
    pub x: f64,
    /// Static load the wheel puts on the rail [N] (downwards positive).
    pub static_load: f64,
    /// Mass of the vehicle body that carries the interface [kg]: the wheel (contact point) or
    /// the axle (axle interface).
    pub interface_mass: f64,
}

/// Where a track model cuts the vehicle–track system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackInterface {
    /// The vehicle owns rigid wheels and sends the contact point's state; the track computes
    /// the contact force (the beam track's Hertz spring).
    ContactPoint,
    /// The deformable wheels live in the track; the vehicle sends the axle's state and gets
    /// the force the wheel disc puts on the axle (the plane track).
    Axle,
}

/// The interface of one wheel at step n.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelContact {
    /// Force on the vehicle's interface body [N] (upwards positive).
    pub force: f64,
    /// Rail running-surface displacement under the wheel [m].
    pub z_rail: f64,
    /// Rail running-surface velocity under the wheel [m/s].
    pub vz_rail: f64,
    /// Whether the wheel is in contact.
    pub in_contact: bool,
}

/// What the track reports of one wheel's contact after a step, for telemetry and outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactSample {
    /// Wheel–rail contact force [N] (compressive positive).
    pub force: f64,
    /// Penetration [m]: the Hertz spring's compression on the beam track, the largest nodal
    /// penetration left by the plane track's kinematic contact.
    pub penetration: f64,
    /// Whether the wheel was in contact, by the same state as `force`.
    pub in_contact: bool,
    /// Contact length [m] (NaN where the model has no contact geometry).
    pub length: f64,
    /// Peak contact pressure [Pa] (NaN without contact geometry).
    pub peak_pressure: f64,
    /// Tangential force the wheel exerts on the rail along +x [N] (NaN for a frictionless,
    /// vertical-only contact).
    pub tangential_force: f64,
    /// Irregularity under the wheel [m]: the rail's and the wheel's height from
    /// `[[excitation]]` that the contact sees (0 on smooth surfaces).
    pub irregularity: f64,
}

impl ContactSample {
    /// The sample of a point Hertz spring (the beam track's contact, whichever its
    /// integrator): the interface force, the spring's compression `z_rail − z_wheel + r`, and
    /// no contact geometry or friction (NaN).
    #[inline]
    pub fn point_spring(c: &WheelContact, z_wheel: f64, irregularity: f64) -> Self {
        Self {
            force: c.force,
            penetration: c.z_rail - z_wheel + irregularity,
            irregularity,
            in_contact: c.in_contact,
            length: f64::NAN,
            peak_pressure: f64::NAN,
            tangential_force: f64::NAN,
        }
    }
}

/// A track model in the time domain, driven one explicit step at a time by the track node.
///
/// The node holds one `Box<dyn TimeTrack>` and branches on no model. The methods of one step
/// are called once per step (not per DOF), so the dynamic dispatch costs nothing measurable.
pub trait TimeTrack: Send {
    /// The cut between track and vehicle this model needs.
    fn interface(&self) -> TrackInterface;

    /// Model identity sent in the handshake, e.g. `railvib 0.1.0 beam h=4.375e-3`.
    fn model_id(&self) -> String;

    /// Checks that the wheels as announced can run on this track: `Ok(Some(reason))` refuses
    /// them, `Err` is a model that cannot be built.
    fn check_wheels(&self, _wheels: &[WheelStart]) -> Result<Option<String>, TrackError> {
        Ok(None)
    }

    /// Lays the solver's threads out on CPUs (before [`start`](Self::start)); models without
    /// worker threads to place ignore it.
    fn set_thread_layout(&mut self, _layout: ThreadLayout) {}

    /// Builds what depends on the wheels' start (before the stable step is known).
    fn prepare(&mut self, wheels: &[WheelStart]) -> Result<(), TrackError>;

    /// An upper bound of the largest eigenvalue [1/s²] of the coupled system of this track,
    /// its contact and a vehicle whose own bound is `vehicle` (after [`prepare`]).
    ///
    /// [`prepare`]: Self::prepare
    fn coupled_eigenvalue_bound(&self, wheels: &[WheelStart], vehicle: f64) -> f64;

    /// Solves the static equilibrium under the wheels' static loads, sets up the explicit
    /// solver at the step `dt` [s] for a start at `speed` [m/s], and writes each wheel's static
    /// vertical position [m] (contact point or axle) into `static_z`.
    fn start(
        &mut self,
        wheels: &[WheelStart],
        dt: f64,
        speed: f64,
        static_z: &mut [f64],
    ) -> Result<(), TrackError>;

    /// The interface of step n for wheels at `x` [m] with interface heights `z` [m]: writes
    /// one [`WheelContact`] per wheel into `out` and applies the reactions to the track for
    /// the coming advance. `Err` is a model failure (e.g. a wheel left the modelled rail).
    fn contact(&mut self, x: &[f64], z: &[f64], out: &mut [WheelContact]) -> Result<(), String>;

    /// Starts the advance to step n + 1 (the beam's rail threads); the caller may do other
    /// work before [`finish_advance`](Self::finish_advance).
    fn begin_advance(&mut self);

    /// Completes the advance to step n + 1.
    fn finish_advance(&mut self);

    /// Advances to step n + 1 with `job` run at the start of the step (on a worker thread
    /// where the model has one, e.g. to send the force off the main thread).
    fn advance_with(&mut self, job: &mut (dyn FnMut() + Send));

    /// Rail velocity under wheel `i` after the last advance [m/s] (v_{n+½}).
    fn rail_velocity_under(&self, i: usize) -> f64;

    /// The contact sample of wheel `i` after the last advance, from the interface `c` of the
    /// step and the wheel's interface height `z_wheel` [m].
    fn sample(&self, i: usize, c: &WheelContact, z_wheel: f64) -> ContactSample;

    /// Whether [`sample`](Self::sample) carries contact geometry (length, pressure,
    /// tangential force).
    fn has_contact_geometry(&self) -> bool;

    /// Size figures of the model (after [`start`](Self::start)).
    fn figures(&self) -> TrackFigures;

    /// Span of the rail that [`rail_z`](Self::rail_z) describes [m].
    fn rail_extent(&self) -> (f64, f64);

    /// Rail running-surface displacement at `x` [m].
    fn rail_z(&self, x: f64) -> f64;

    /// Sleeper spacing [m].
    fn sleeper_spacing(&self) -> f64;

    /// Mechanical energy of the track and its contacts after the last advance [J], with the
    /// interface bodies at `z_body` [m] (one per wheel): kinetic (half-step velocities),
    /// strain, the contact springs' stored energy, minus the work potential of gravity on
    /// the track. `None` where the model does not report it. For energy audits (an undamped
    /// coupled run must not gain energy), not for the hot loop.
    fn energy(&self, _z_body: &[f64]) -> Option<f64> {
        None
    }
}
