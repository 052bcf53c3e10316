//! The output layer's error: a file that cannot be written or read.

use std::path::PathBuf;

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
