//! Track models and the narrow traits the integrators and the coupling use.
//!
//! A track model is a linear second-order system `M a + C v + K u = f_ext` with lumped `M`,
//! plus the kinematics of the running surface and the work-consistent load scatter used by the
//! contact.

pub use crate::integrate::SecondOrderSystem;

pub mod beam;
pub mod harmonic;
pub mod plane;

use serde::Serialize;

use crate::config::ConfigError;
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
#[derive(Debug, Clone, PartialEq, Serialize)]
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
}
