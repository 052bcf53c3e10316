//! The run-level error, at the top of the layers: every layer's own error converts into it.
//!
//! Each layer keeps its error beside its code: [`ConfigError`] in `config`,
//! [`StaticSolveError`] in `integrate`, [`TrackError`] in `track`, [`CouplingError`] in
//! `coupling`, [`TelemetryError`] in `telemetry`, [`OutputError`] in `output`. They are
//! re-exported here so that a binary can name them all from one place.

pub use crate::config::ConfigError;
pub use crate::coupling::CouplingError;
pub use crate::integrate::StaticSolveError;
pub use crate::output::OutputError;
pub use crate::telemetry::TelemetryError;
pub use crate::track::plane::track::PlaneError;
pub use crate::track::TrackError;

/// Failure of a whole run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Configuration problem found before stepping.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Static equilibrium could not be found.
    #[error(transparent)]
    Static(#[from] StaticSolveError),
    /// Coupling protocol failure.
    #[error(transparent)]
    Coupling(CouplingError),
    /// The `[[excitation]]` surfaces could not be built.
    #[error("the excitation cannot be built: {0}")]
    Excitation(String),
    /// The solution became non-finite (unstable step or unphysical input).
    #[error("the solution diverged at step {step} (t = {time:.6e} s): {what} is not finite; reduce integration.safety_factor or check the inputs")]
    Diverged {
        /// Step index at which the non-finite value was found.
        step: u64,
        /// Simulation time [s].
        time: f64,
        /// Which quantity.
        what: &'static str,
    },
    /// Output files could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Telemetry could not start.
    #[error(transparent)]
    Telemetry(#[from] crate::telemetry::TelemetryError),
    /// The plane model could not be built or solved.
    #[error(transparent)]
    Plane(#[from] crate::track::plane::track::PlaneError),
    /// The beam track's modal basis cannot be built.
    #[error("the modal basis of the beam track cannot be built: {0}")]
    Modal(#[from] crate::integrate::modal::ModalError),
    /// The Newmark scheme's step matrix cannot be factorised.
    #[error("the Newmark step matrix of the beam track cannot be factorised: {0}")]
    Newmark(#[from] crate::integrate::banded::BandedError),
    /// The cantilever check of `railvib cantilever` could not be built or solved.
    #[error("{0}")]
    Cantilever(String),
    /// A frequency sweep was interrupted.
    #[error("interrupted after {done} of {total} frequencies; nothing was written")]
    SweepInterrupted {
        /// Frequencies solved.
        done: usize,
        /// Frequencies planned.
        total: usize,
    },
}

impl From<TrackError> for RunError {
    /// A track error becomes the run error of its cause, with the same message.
    fn from(e: TrackError) -> Self {
        match e {
            TrackError::Config(e) => RunError::Config(e),
            TrackError::Static(e) => RunError::Static(e),
            TrackError::Plane(e) => RunError::Plane(e),
            TrackError::Modal(e) => RunError::Modal(e),
            TrackError::Newmark(e) => RunError::Newmark(e),
            TrackError::Excitation(e) => RunError::Excitation(e),
            TrackError::SweepInterrupted { done, total } => {
                RunError::SweepInterrupted { done, total }
            }
        }
    }
}

impl From<CouplingError> for RunError {
    /// A coupling error becomes the run error of its cause: a model error stays what it was,
    /// a divergence is a [`RunError::Diverged`], the rest is [`RunError::Coupling`].
    fn from(e: CouplingError) -> Self {
        match e {
            CouplingError::Model(e) => RunError::from(e),
            CouplingError::Diverged { step, time, what } => RunError::Diverged { step, time, what },
            e => RunError::Coupling(e),
        }
    }
}
