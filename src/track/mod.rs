//! Track models and the narrow traits the integrators and the coupling use.
//!
//! A track model is a linear second-order system `M a + C v + K u = f_ext` with lumped `M`,
//! plus the kinematics of the running surface and the work-consistent load scatter used by the
//! contact.

pub use crate::integrate::SecondOrderSystem;

pub mod beam;
pub mod harmonic;
pub mod plane;
pub mod time;

pub use time::{ContactSample, TimeTrack, TrackInterface, WheelContact, WheelStart};

use serde::Serialize;

use crate::config::{ConfigError, ContactLoad, RunConfig, SchemeKind, TrackModelKind};
use crate::integrate::StaticSolveError;
use plane::track::PlaneError;

/// Failure of a track model: its configuration, its static solve, its mesh, or an
/// interrupted frequency sweep.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    /// Configuration problem found while building the model.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The static equilibrium could not be found.
    #[error(transparent)]
    Static(#[from] StaticSolveError),
    /// The plane model could not be built or solved.
    #[error(transparent)]
    Plane(#[from] PlaneError),
    /// The modal basis of the beam track cannot be built.
    #[error("the modal basis of the beam track cannot be built: {0}")]
    Modal(#[from] crate::integrate::modal::ModalError),
    /// The Newmark scheme's step matrix cannot be factorised.
    #[error("the Newmark step matrix of the beam track cannot be factorised: {0}")]
    Newmark(#[from] crate::integrate::banded::BandedError),
    /// The `[[excitation]]` surfaces could not be built (e.g. a CSV changed since the check).
    #[error("the excitation cannot be built: {0}")]
    Excitation(String),
    /// A frequency sweep was interrupted.
    #[error("interrupted after {done} of {total} frequencies; nothing was written")]
    SweepInterrupted {
        /// Frequencies solved.
        done: usize,
        /// Frequencies planned.
        total: usize,
    },
}

/// The running surface seen by a wheel at one point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RailPoint {
    /// Vertical rail displacement at the point [m] (z up).
    pub z: f64,
    /// Vertical rail velocity at the point [m/s].
    pub vz: f64,
}

/// A track: a second-order system with a running surface.
pub trait TrackModel: SecondOrderSystem {
    /// Rail kinematics at position `x` [m] interpolated with the element shape functions.
    fn rail_kinematics_at(&self, x: f64, u: &[f64], v: &[f64]) -> RailPoint;
    /// Adds the vertical load `load` [N] (positive up) at `x` to `f_ext`, distributed with the
    /// same shape functions as [`rail_kinematics_at`](Self::rail_kinematics_at) (work-consistent).
    fn scatter_vertical_load_into(&self, x: f64, load: f64, f_ext: &mut [f64]);
}

/// Size of the track model.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct TrackFigures {
    /// Rail nodes.
    pub nodes: usize,
    /// Rail elements.
    pub elements: usize,
    /// Sleepers.
    pub sleepers: usize,
    /// Degrees of freedom.
    pub dofs: usize,
    /// Element size [m].
    pub element_size: f64,
    /// Solver threads.
    pub threads: usize,
    /// Instruction set of the rail kernel.
    pub kernel: String,
    /// Copies of the track stepped together: one per load point of the stationary load
    /// (`contact.load = "stationary"`), absent for the moving load. `nodes`, `elements` and
    /// `sleepers` are then one copy's, `dofs` all copies' together.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub copies: Option<usize>,
}

/// The time-domain track of a validated configuration: the one place that picks the model
/// (`track.model`, and for the beam `contact.load`) and its integrator (`integration.scheme`).
/// A new integrator of a track is a new arm here.
pub fn time_track(cfg: &RunConfig) -> Result<Box<dyn TimeTrack>, TrackError> {
    Ok(match (cfg.track.model, cfg.integration.scheme) {
        (TrackModelKind::Beam, SchemeKind::CentralDifference) => match cfg.contact.load {
            ContactLoad::Moving => Box::new(beam::time_track::BeamTimeTrack::new(cfg)?),
            ContactLoad::Stationary => Box::new(beam::stationary::StationaryTimeTrack::new(cfg)?),
        },
        (TrackModelKind::Beam, SchemeKind::Modal) => {
            Box::new(beam::modal::ModalTimeTrack::new(cfg)?)
        }
        (TrackModelKind::Plane, SchemeKind::CentralDifference) => {
            Box::new(plane::time_track::PlaneTimeTrack::new(cfg)?)
        }
        (TrackModelKind::Beam, SchemeKind::Newmark) => {
            Box::new(beam::newmark::NewmarkTimeTrack::new(cfg)?)
        }
        (TrackModelKind::Plane, SchemeKind::Modal | SchemeKind::Newmark) => {
            return Err(TrackError::Config(crate::config::ConfigError::range(
                "integration.scheme",
                format!("{:?}", cfg.integration.scheme).to_lowercase(),
                "\"central_difference\" on the plane track (the modal and Newmark schemes are the beam track's)",
            )))
        }
    })
}

/// Refuses configurations the time-domain track cannot run (checked before any set-up).
pub fn check_time_config(cfg: &RunConfig) -> Result<(), ConfigError> {
    match cfg.track.model {
        TrackModelKind::Beam => Ok(()),
        TrackModelKind::Plane => plane::time_track::PlaneTimeTrack::check_config(cfg),
    }
}

/// The cut between track and vehicle the configured track model needs (known before the model
/// is built, so that the vehicle can announce the matching interface).
pub fn interface_of(cfg: &RunConfig) -> TrackInterface {
    match cfg.track.model {
        TrackModelKind::Beam => TrackInterface::ContactPoint,
        TrackModelKind::Plane => TrackInterface::Axle,
    }
}

/// The mass [kg] of the vehicle's interface body when the track carries the deformable wheel
/// (the axle interface): the plane wheel's axle body, the axle mass plus the disc's mass on the
/// rigid axle circle. `None` where the vehicle's own wheel mass stands (the contact point).
/// Should the wheel mesh not build, the axle mass alone (the track reports why at the
/// handshake).
pub fn interface_body_mass(cfg: &RunConfig) -> Option<f64> {
    match interface_of(cfg) {
        TrackInterface::ContactPoint => None,
        TrackInterface::Axle => {
            Some(plane::rolling::axle_body_mass(cfg).unwrap_or(cfg.track.plane.wheel.axle_mass))
        }
    }
}

/// Whether the configured track steps as a whole on its own threads (the plane track) rather
/// than in rail ranges that a shared-core placement can hand over between two processes (the
/// beam track): `coupling.placement = "auto"` keeps separate cores for it.
pub fn steps_as_a_whole(cfg: &RunConfig) -> bool {
    match cfg.track.model {
        TrackModelKind::Beam => false,
        TrackModelKind::Plane => true,
    }
}
