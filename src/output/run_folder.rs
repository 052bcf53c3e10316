//! The run folder: files written atomically (temporary name, then rename), and an `INCOMPLETE`
//! marker that stays until the run has finished and every file is in place.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::output::OutputError;

/// Name of the marker file of an unfinished or interrupted run.
pub const INCOMPLETE_MARKER: &str = "INCOMPLETE";

/// A run folder being written.
#[derive(Debug, Clone)]
pub struct RunFolder {
    dir: PathBuf,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl RunFolder {
    /// Creates `dir` (and parents) and marks it incomplete.
    pub fn create(dir: &Path) -> Result<Self, OutputError> {
        fs::create_dir_all(dir).map_err(io_err(dir))?;
        let f = Self {
            dir: dir.to_path_buf(),
        };
        f.write(INCOMPLETE_MARKER, b"run in progress\n")?;
        // A summary from an earlier run in the same folder would look complete.
        let _ = fs::remove_file(dir.join("summary.json"));
        Ok(f)
    }

    /// Opens `dir` (creating it if needed) to add files to a folder another process owns;
    /// leaves its marker alone.
    pub fn open_existing(dir: &Path) -> Result<Self, OutputError> {
        fs::create_dir_all(dir).map_err(io_err(dir))?;
        Ok(Self {
            dir: dir.to_path_buf(),
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Path of `name` inside the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Writes `bytes` to `name` atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), OutputError> {
        let path = self.path(name);
        let tmp = self.path(&format!(".{name}.tmp"));
        let mut f = fs::File::create(&tmp).map_err(io_err(&tmp))?;
        f.write_all(bytes).map_err(io_err(&tmp))?;
        f.sync_all().map_err(io_err(&tmp))?;
        fs::rename(&tmp, &path).map_err(io_err(&path))?;
        Ok(())
    }

    /// Writes `name` atomically through a buffered writer filled by `fill`.
    pub fn write_with(
        &self,
        name: &str,
        fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<(), OutputError> {
        let path = self.path(name);
        let tmp = self.path(&format!(".{name}.tmp"));
        let file = fs::File::create(&tmp).map_err(io_err(&tmp))?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w).map_err(io_err(&tmp))?;
        let file = w.into_inner().map_err(|e| OutputError::Io {
            path: tmp.clone(),
            source: e.into_error(),
        })?;
        file.sync_all().map_err(io_err(&tmp))?;
        fs::rename(&tmp, &path).map_err(io_err(&path))?;
        Ok(())
    }

    /// Marks the run complete (removes the marker) or records why it is not.
    pub fn finish(&self, complete: bool, reason: &str) -> Result<(), OutputError> {
        if complete {
            let p = self.path(INCOMPLETE_MARKER);
            match fs::remove_file(&p) {
                Ok(()) => Ok(()),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
                Err(e) => Err(OutputError::Io { path: p, source: e }),
            }
        } else {
            self.write(INCOMPLETE_MARKER, format!("{reason}\n").as_bytes())
        }
    }
}
