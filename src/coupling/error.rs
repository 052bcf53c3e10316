//! The coupling layer's error: the step protocol, its peer and its transport.

/// Failure in the lockstep coupling between track and vehicle.
#[derive(Debug, thiserror::Error)]
pub enum CouplingError {
    /// A message arrived for another step than expected.
    #[error("step mismatch: expected step {expected}, peer sent step {found}")]
    StepMismatch {
        /// The step this side is at.
        expected: u64,
        /// The step in the message.
        found: u64,
    },
    /// The handshake found the two sides incompatible.
    #[error("handshake refused: {0}")]
    Handshake(String),
    /// The track model cannot go on.
    #[error("the track stopped: {0}")]
    Track(String),
    /// The peer aborted the run.
    #[error("the {peer} aborted the run: {reason}")]
    PeerAborted {
        /// "track" or "vehicle".
        peer: &'static str,
        /// The peer's reason.
        reason: String,
    },
    /// The peer stopped because it was interrupted.
    #[error("the {peer} was interrupted (SIGINT/SIGTERM) after {step} steps")]
    PeerInterrupted {
        /// "track" or "vehicle".
        peer: &'static str,
        /// Steps the peer completed.
        step: u64,
    },
    /// The peer's process died (its iceoryx2 node is dead).
    #[error("lost the {peer}: its process (pid {pid}) died while this side waited for {waiting_for} at step {step}; its shared memory has been cleaned up")]
    PeerDied {
        /// "track" or "vehicle".
        peer: &'static str,
        /// Process id of the dead peer.
        pid: u32,
        /// What this side was waiting for.
        waiting_for: &'static str,
        /// Step this side is at.
        step: u64,
    },
    /// The peer left without saying goodbye (its node is gone: it exited, or it died and
    /// another process already removed its resources).
    #[error("lost the {peer}: its process (pid {pid}) ended without a finish or abort message while this side waited for {waiting_for} at step {step}")]
    PeerGone {
        /// "track" or "vehicle".
        peer: &'static str,
        /// Process id of the peer (0 if unknown).
        pid: u32,
        /// What this side was waiting for.
        waiting_for: &'static str,
        /// Step this side is at.
        step: u64,
    },
    /// Nothing arrived from the peer in time.
    #[error("timed out after {seconds} s waiting for {waiting_for} from the {peer} at step {step}{hint}")]
    Timeout {
        /// "track" or "vehicle".
        peer: &'static str,
        /// What this side was waiting for.
        waiting_for: &'static str,
        /// Step this side is at.
        step: u64,
        /// The timeout [s].
        seconds: f64,
        /// What to check.
        hint: String,
    },
    /// This side was interrupted while waiting.
    #[error("interrupted while waiting for {waiting_for} at step {step}")]
    Interrupted {
        /// What this side was waiting for.
        waiting_for: &'static str,
        /// Step this side is at.
        step: u64,
    },
    /// The shared-memory transport failed.
    #[error("iceoryx2 transport: {0}")]
    Transport(String),
    /// The track model failed to build or to start (configuration, static solve, mesh).
    #[error(transparent)]
    Model(#[from] crate::track::TrackError),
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
}

impl From<crate::config::ConfigError> for CouplingError {
    fn from(e: crate::config::ConfigError) -> Self {
        CouplingError::Model(e.into())
    }
}

impl From<crate::integrate::StaticSolveError> for CouplingError {
    fn from(e: crate::integrate::StaticSolveError) -> Self {
        CouplingError::Model(e.into())
    }
}

impl From<crate::track::plane::track::PlaneError> for CouplingError {
    fn from(e: crate::track::plane::track::PlaneError) -> Self {
        CouplingError::Model(e.into())
    }
}
