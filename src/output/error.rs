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
    /// The file system lacks the space a file of the run needs, found before stepping.
    #[error("not enough space for `{path}`: the run needs up to {needed} bytes for it ({free} bytes free on its file system); free some space or choose another --out")]
    NoSpace {
        /// The file.
        path: PathBuf,
        /// Bytes set aside for it.
        needed: u64,
        /// Bytes free for this user on its file system.
        free: u64,
    },
    /// `--out` names a folder that holds files already, and `--force` was not given.
    #[error("`{path}` is not empty ({entries} entries, e.g. `{example}`): choose a new folder, or give --force to replace the files an earlier run wrote there")]
    NotEmpty {
        /// The folder.
        path: PathBuf,
        /// Entries found.
        entries: usize,
        /// One of them.
        example: String,
    },
    /// `--out` names something that is not a folder.
    #[error("`{path}` exists and is not a folder: give --out a folder path")]
    NotAFolder {
        /// The path.
        path: PathBuf,
    },
}

impl OutputError {
    /// True for a bad `--out` argument (a usage error), false for a failure of the file system.
    pub fn is_usage(&self) -> bool {
        matches!(self, Self::NotEmpty { .. } | Self::NotAFolder { .. })
    }
}
