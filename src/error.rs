//! Error types, one enum per layer (configuration, model construction, running, output).

use std::path::PathBuf;

/// A configuration value that is outside its allowed range, or a configuration that cannot be
/// read. Every variant names what to fix.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// A field has a value outside its allowed range.
    #[error("config field `{field}` = {value} is invalid: allowed {allowed}")]
    OutOfRange {
        /// Dotted path of the field, e.g. `track.support.pad_stiffness`.
        field: String,
        /// The offending value as written.
        value: String,
        /// The allowed range or set, in words.
        allowed: String,
    },
    /// The configuration file could not be read.
    #[error("cannot read config file `{path}`: {source}")]
    Io {
        /// Path that was tried.
        path: PathBuf,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The TOML text does not parse or does not match the schema (unknown key, wrong type).
    #[error("config `{origin}` is not valid: {message}")]
    Parse {
        /// Where the text came from (a path or `<embedded default>`).
        origin: String,
        /// Parser message, including the offending key and line where known.
        message: String,
    },
    /// A `--set key=value` override is malformed or names no field.
    #[error("override `{text}` is not valid: {message}")]
    Override {
        /// The override as given on the command line.
        text: String,
        /// What is wrong with it.
        message: String,
    },
}

impl ConfigError {
    /// Shorthand for [`ConfigError::OutOfRange`].
    pub fn range(field: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        ConfigError::OutOfRange {
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Failure while assembling or solving the static equilibrium.
#[derive(Debug, thiserror::Error)]
pub enum StaticSolveError {
    /// The sparse matrix could not be built.
    #[error("cannot assemble the track stiffness matrix: {0}")]
    Assembly(String),
    /// Cholesky factorisation failed (the matrix is not positive definite: a support is missing
    /// or a stiffness is zero).
    #[error("the track stiffness matrix is not positive definite ({0}); check that every support stiffness is > 0")]
    Factorisation(String),
    /// The vehicle's stiffness with its wheels held is singular.
    #[error("the vehicle's static equilibrium cannot be solved ({0}); check that every suspension stiffness and the frame's modulus are > 0")]
    Vehicle(String),
}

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
}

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
    Coupling(#[from] CouplingError),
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
    Plane(#[from] crate::plane::track::PlaneError),
    /// A frequency sweep was interrupted.
    #[error("interrupted after {done} of {total} frequencies; nothing was written")]
    SweepInterrupted {
        /// Frequencies solved.
        done: usize,
        /// Frequencies planned.
        total: usize,
    },
}

/// Failure while writing the run folder.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// File system error on a path.
    #[error("cannot write `{path}`: {source}")]
    Io {
        /// Path being written.
        path: PathBuf,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Plot rendering failed.
    #[error("cannot render plot `{path}`: {message}")]
    Plot {
        /// Path of the image.
        path: PathBuf,
        /// Renderer message.
        message: String,
    },
    /// Serialisation failed.
    #[error("cannot serialise `{path}`: {message}")]
    Serialise {
        /// Path of the file.
        path: PathBuf,
        /// Serialiser message.
        message: String,
    },
    /// An input file (e.g. a run folder's file for `railvib compare`) is missing or malformed.
    #[error("cannot read `{path}`: {message}")]
    Read {
        /// Path of the file.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
}
