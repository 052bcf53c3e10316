//! The run folder: files written atomically (temporary name, then rename), and an `INCOMPLETE`
//! marker that stays until the run has finished and every file is in place.

use std::collections::BTreeMap;
use std::fs;
use std::io::{Seek, Write};
use std::os::unix::io::AsRawFd;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use crate::output::OutputError;

/// Name of the marker file of an unfinished or interrupted run.
pub const INCOMPLETE_MARKER: &str = "INCOMPLETE";

/// Extensions of the files a run writes at the top of its folder (data, plots, logs, meshes);
/// with `--force` they are removed together with [`RUN_FILES`].
pub const RUN_FILE_EXTENSIONS: [&str; 7] = ["csv", "png", "svg", "mcap", "vtu", "pvd", "json"];

/// Files a run writes whatever their extension.
pub const RUN_FILES: [&str; 3] = ["config.toml", INCOMPLETE_MARKER, "metadata.yaml"];

/// True for a top-level file name that a run of railvib writes (or its temporary twin).
pub fn is_run_file(name: &str) -> bool {
    let name = match name.strip_prefix('.').and_then(|n| n.strip_suffix(".tmp")) {
        Some(inner) => inner,
        None => name,
    };
    RUN_FILES.contains(&name)
        || name
            .rsplit_once('.')
            .is_some_and(|(stem, ext)| !stem.is_empty() && RUN_FILE_EXTENSIONS.contains(&ext))
}

/// Makes `dir` ready to be a run folder before any process starts: creates it (and its
/// parents), refuses a path that is not a folder, refuses a folder that holds anything unless
/// `force`, and with `force` removes the files an earlier run wrote there ([`is_run_file`];
/// other entries stay). Ends by creating and removing a probe file, so that an unwritable
/// folder fails here.
pub fn prepare_out_folder(dir: &Path, force: bool) -> Result<(), OutputError> {
    if dir.exists() && !dir.is_dir() {
        return Err(OutputError::NotAFolder {
            path: dir.to_path_buf(),
        });
    }
    fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut names: Vec<String> = fs::read_dir(dir)
        .map_err(io_err(dir))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    if !names.is_empty() && !force {
        return Err(OutputError::NotEmpty {
            path: dir.to_path_buf(),
            entries: names.len(),
            example: names[0].clone(),
        });
    }
    for name in names.iter().filter(|n| is_run_file(n)) {
        let p = dir.join(name);
        if p.is_file() {
            fs::remove_file(&p).map_err(io_err(&p))?;
        }
    }
    let probe = dir.join(".railvib-write-probe");
    fs::write(&probe, b"").map_err(io_err(&probe))?;
    fs::remove_file(&probe).map_err(io_err(&probe))?;
    Ok(())
}

/// A run folder being written.
#[derive(Debug, Clone)]
pub struct RunFolder {
    dir: PathBuf,
    /// Files of the run whose space is set aside ([`RunFolder::reserve`]): name → the
    /// temporary file holding the space.
    reserved: Arc<Mutex<BTreeMap<String, fs::File>>>,
}

/// Bytes free for this user on the file system of `path` (0 if unknown).
fn free_bytes(path: &Path) -> u64 {
    use std::os::unix::ffi::OsStrExt;
    let Ok(c) = std::ffi::CString::new(path.as_os_str().as_bytes()) else {
        return 0;
    };
    // SAFETY: statvfs(3) reads the NUL-terminated path `c` and writes only into `st`, a
    // zeroed local of the type it expects.
    unsafe {
        let mut st: libc::statvfs = std::mem::zeroed();
        if libc::statvfs(c.as_ptr(), &mut st) != 0 {
            return 0;
        }
        (st.f_bavail as u64).saturating_mul(st.f_frsize as u64)
    }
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
            reserved: Arc::default(),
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
            reserved: Arc::default(),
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

    /// Sets `bytes` of disk space aside for the file `name`, written at the end of the run, so
    /// that a disk too full for it fails now, before any stepping, and not after the run. The
    /// space is held by the file's temporary twin, which [`write_with`](Self::write_with)
    /// fills and trims. A file system that cannot allocate ahead (`EOPNOTSUPP`) gets no
    /// reservation.
    pub fn reserve(&self, name: &str, bytes: u64) -> Result<(), OutputError> {
        let tmp = self.path(&format!(".{name}.tmp"));
        let file = fs::File::create(&tmp).map_err(io_err(&tmp))?;
        let len = libc::off_t::try_from(bytes).unwrap_or(libc::off_t::MAX);
        // SAFETY: posix_fallocate(3) on the open descriptor of `file`; no memory is passed.
        let rc = unsafe { libc::posix_fallocate(file.as_raw_fd(), 0, len) };
        match rc {
            0 => {
                self.reserved
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .insert(name.to_string(), file);
                Ok(())
            }
            libc::EOPNOTSUPP | libc::EINVAL => Ok(()),
            rc => {
                drop(file);
                let _ = fs::remove_file(&tmp);
                if rc == libc::ENOSPC || rc == libc::EFBIG {
                    Err(OutputError::NoSpace {
                        path: self.path(name),
                        needed: bytes,
                        free: free_bytes(&self.dir),
                    })
                } else {
                    Err(OutputError::Io {
                        path: tmp,
                        source: std::io::Error::from_raw_os_error(rc),
                    })
                }
            }
        }
    }

    /// Writes `name` atomically through a buffered writer filled by `fill` (into the space
    /// [`reserve`](Self::reserve) set aside for it, if any, trimmed to what was written).
    pub fn write_with(
        &self,
        name: &str,
        fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<(), OutputError> {
        let path = self.path(name);
        let tmp = self.path(&format!(".{name}.tmp"));
        let reserved = self
            .reserved
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remove(name);
        let file = match reserved {
            Some(mut f) => {
                f.rewind().map_err(io_err(&tmp))?;
                f
            }
            None => fs::File::create(&tmp).map_err(io_err(&tmp))?,
        };
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w).map_err(io_err(&tmp))?;
        let mut file = w.into_inner().map_err(|e| OutputError::Io {
            path: tmp.clone(),
            source: e.into_error(),
        })?;
        let written = file.stream_position().map_err(io_err(&tmp))?;
        file.set_len(written).map_err(io_err(&tmp))?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_files_are_recognised_by_name_and_others_are_not() {
        for n in [
            "config.toml",
            "INCOMPLETE",
            "summary.json",
            "timeseries.csv",
            "contact_force.png",
            "telemetry.mcap",
            "mode_1.vtu",
            "shapes.pvd",
            ".vehicle.csv.tmp",
            "metadata.yaml",
        ] {
            assert!(is_run_file(n), "{n}");
        }
        for n in [
            "notes.txt",
            "my.toml",
            ".csv",
            "data",
            "run.csv.bak",
            ".x.tmp",
        ] {
            assert!(!is_run_file(n), "{n}");
        }
    }

    #[test]
    fn a_reserved_file_is_trimmed_to_what_is_written_and_an_impossible_reservation_fails() {
        let dir = std::env::temp_dir().join(format!("railvib-reserve-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let f = RunFolder::create(&dir).unwrap();
        f.reserve("a.csv", 1 << 20).unwrap();
        assert!(fs::metadata(dir.join(".a.csv.tmp")).unwrap().len() >= 1 << 20);
        f.write_with("a.csv", |w| w.write_all(b"t,x\n0,1\n"))
            .unwrap();
        assert_eq!(fs::read(dir.join("a.csv")).unwrap(), b"t,x\n0,1\n");
        assert!(!dir.join(".a.csv.tmp").exists());
        // More than any disk: refused with the size, and no temporary file is left.
        let e = f.reserve("b.csv", u64::MAX / 4).unwrap_err();
        assert!(matches!(e, OutputError::NoSpace { .. }), "{e}");
        assert!(e.to_string().contains("not enough space"), "{e}");
        assert!(!dir.join(".b.csv.tmp").exists());
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_folder_with_files_is_refused_unless_forced_and_forcing_keeps_foreign_files() {
        let dir = std::env::temp_dir().join(format!("railvib-prepare-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        prepare_out_folder(&dir, false).unwrap();
        assert!(dir.is_dir());
        prepare_out_folder(&dir, false).unwrap();
        fs::write(dir.join("contact_force.png"), b"old").unwrap();
        fs::write(dir.join("notes.txt"), b"mine").unwrap();
        let e = prepare_out_folder(&dir, false).unwrap_err();
        assert!(e.is_usage(), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("2 entries") && text.contains("--force"),
            "{text}"
        );
        prepare_out_folder(&dir, true).unwrap();
        assert!(!dir.join("contact_force.png").exists());
        assert_eq!(fs::read(dir.join("notes.txt")).unwrap(), b"mine");
        let file = dir.join("notes.txt");
        assert!(matches!(
            prepare_out_folder(&file, true),
            Err(OutputError::NotAFolder { .. })
        ));
        let _ = fs::remove_dir_all(&dir);
    }
}
