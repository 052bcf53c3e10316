//! `railvib run` over processes: starts `railvib track` (and `railvib vehicle`) as children of
//! the same binary, feeds them the resolved config on stdin, forwards SIGINT/SIGTERM, and
//! turns their exit statuses into one.

use std::io::Write;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

use railvib::config::{Placement, RunConfig};
use railvib::coupling::ipc::service_name;
use railvib::output::run_folder::{RunFolder, INCOMPLETE_MARKER};
use railvib::platform::{PARENT_PID_ENV, TRACK_PID_ENV};

/// How long a child may outlive its failed sibling before it is killed: it notices the lost
/// peer within about 0.2 s on its own.
const SIBLING_GRACE: Duration = Duration::from_secs(5);

/// How long children may take to finalise their outputs after an interrupt.
const INTERRUPT_GRACE: Duration = Duration::from_secs(20);

/// What `railvib run` starts.
pub struct Launch<'a> {
    /// The resolved case.
    pub cfg: &'a RunConfig,
    /// Run folder.
    pub dir: &'a Path,
    /// Run id of the services.
    pub run_id: &'a str,
    /// Start only the track.
    pub external_vehicle: bool,
    /// Children print no progress or summary.
    pub quiet: bool,
    /// Raised by SIGINT/SIGTERM to this process.
    pub interrupt: &'a AtomicBool,
}

/// A run id unique on this machine: case name, process id, and the time.
pub fn unique_run_id(name: &str) -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let mut id = format!(
        "{}-{}-{:x}",
        name,
        std::process::id(),
        nanos & 0xffff_ffff_ffff
    );
    id.truncate(railvib::coupling::ipc::MAX_RUN_ID_LEN);
    id
}

struct Node {
    role: &'static str,
    child: Child,
    status: Option<ExitStatus>,
}

impl Node {
    /// Starts `railvib ROLE` for the run; `track_pid` is passed to the vehicle, which then
    /// notices a track that dies before the handshake.
    fn spawn(role: &'static str, l: &Launch<'_>, track_pid: Option<u32>) -> Result<Self> {
        let exe = std::env::current_exe().context("cannot find the railvib executable")?;
        let mut cmd = Command::new(exe);
        cmd.arg(role)
            .args(["--config", "-", "--run-id", l.run_id, "--out"])
            .arg(l.dir)
            // The child gets SIGTERM if this process dies (and fails if it is gone already).
            .env(PARENT_PID_ENV, std::process::id().to_string())
            .stdin(Stdio::piped());
        if let Some(pid) = track_pid {
            cmd.env(TRACK_PID_ENV, pid.to_string());
        }
        if l.quiet || role == "vehicle" {
            cmd.arg("--quiet");
        }
        let mut child = cmd
            .spawn()
            .with_context(|| format!("cannot start the {role} process"))?;
        let toml = l.cfg.to_toml();
        if let Some(mut stdin) = child.stdin.take() {
            stdin
                .write_all(toml.as_bytes())
                .with_context(|| format!("cannot pass the config to the {role} process"))?;
        }
        Ok(Self {
            role,
            child,
            status: None,
        })
    }

    fn poll(&mut self) -> Result<Option<ExitStatus>> {
        if self.status.is_none() {
            self.status = self
                .child
                .try_wait()
                .with_context(|| format!("cannot wait for the {} process", self.role))?;
        }
        Ok(self.status)
    }

    fn signal(&self, sig: libc::c_int) {
        if self.status.is_none() {
            // SAFETY: kill(2) on our own child's pid; no memory is touched.
            unsafe {
                libc::kill(self.child.id() as libc::pid_t, sig);
            }
        }
    }

    fn describe(&self) -> String {
        match self.status {
            Some(s) => match (s.code(), s.signal()) {
                (Some(c), _) => format!("the {} process exited with status {c}", self.role),
                (None, Some(sig)) => {
                    format!("the {} process was killed by signal {sig}", self.role)
                }
                _ => format!("the {} process ended ({s})", self.role),
            },
            None => format!("the {} process is still running", self.role),
        }
    }
}

/// Runs the children to their end; returns the exit status of `railvib run`.
pub fn run_processes(l: &Launch<'_>) -> Result<i32> {
    // An outside vehicle is not pinned by railvib: sharing a CPU with it is not planned.
    let mut cfg = l.cfg.clone();
    if l.external_vehicle && cfg.coupling.placement == Placement::Auto {
        cfg.coupling.placement = Placement::SeparateCores;
    }
    // A placement this machine cannot give fails here, once, before any child starts.
    cfg.coupling
        .core_plan(cfg.track.model == railvib::config::TrackModelKind::Plane)?;
    let l = &Launch { cfg: &cfg, ..*l };
    if l.external_vehicle {
        eprintln!(
            "railvib: run id {}: waiting up to {} s for an external vehicle on the iceoryx2 services {}… (see msgs/PROTOCOL.md)",
            l.run_id,
            l.cfg.coupling.connect_timeout,
            service_name(l.run_id, "")
        );
    }
    let mut nodes = vec![Node::spawn("track", l, None)?];
    if !l.external_vehicle {
        let track_pid = nodes[0].child.id();
        match Node::spawn("vehicle", l, Some(track_pid)) {
            Ok(v) => nodes.push(v),
            Err(e) => {
                nodes[0].signal(libc::SIGKILL);
                let _ = nodes[0].child.wait();
                return Err(e);
            }
        }
    }
    let mut interrupted_at: Option<Instant> = None;
    let mut failed_at: Option<Instant> = None;
    loop {
        let mut running = 0;
        for n in nodes.iter_mut() {
            match n.poll()? {
                None => running += 1,
                Some(s) if !s.success() && failed_at.is_none() => failed_at = Some(Instant::now()),
                Some(_) => {}
            }
        }
        if running == 0 {
            break;
        }
        if interrupted_at.is_none() && l.interrupt.load(Ordering::Relaxed) {
            interrupted_at = Some(Instant::now());
            // The children finalise their outputs and exit 130.
            nodes.iter().for_each(|n| n.signal(libc::SIGINT));
        }
        let overdue = |t: Option<Instant>, d: Duration| t.is_some_and(|t| t.elapsed() > d);
        if overdue(failed_at, SIBLING_GRACE) || overdue(interrupted_at, INTERRUPT_GRACE) {
            for n in &nodes {
                if n.status.is_none() {
                    eprintln!(
                        "railvib: the {} process did not stop in time; killing it",
                        n.role
                    );
                    n.signal(libc::SIGKILL);
                }
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let all_ok = nodes.iter().all(|n| n.status.is_some_and(|s| s.success()));
    let track_died = nodes[0].status.is_some_and(|s| s.signal().is_some());
    if let Ok(folder) = RunFolder::open_existing(l.dir) {
        if track_died {
            // Its log stops at the last whole chunk: make it a complete file again.
            salvage_track_log(&folder);
        }
        // A log the vehicle wrote after the track had finished (an interrupted or failed run).
        railvib::run::processes::merge_vehicle_log(&folder);
    }
    if all_ok {
        return Ok(0);
    }
    let interrupted = interrupted_at.is_some()
        || nodes
            .iter()
            .any(|n| n.status.and_then(|s| s.code()) == Some(130));
    let failures: Vec<String> = nodes
        .iter()
        .filter(|n| !n.status.is_some_and(|s| s.success()))
        .map(Node::describe)
        .collect();
    if interrupted
        && nodes.iter().all(|n| {
            n.status
                .and_then(|s| s.code())
                .is_some_and(|c| c == 0 || c == 130)
        })
    {
        return Ok(130);
    }
    mark_failed(l.dir, &failures.join(", "));
    eprintln!(
        "railvib: run {} failed: {}; outputs in {} are marked incomplete",
        l.run_id,
        failures.join(", "),
        l.dir.display()
    );
    Ok(if interrupted {
        130
    } else if nodes
        .iter()
        .any(|n| n.status.and_then(|s| s.code()) == Some(2))
    {
        // A node refused the config or its arguments.
        2
    } else {
        1
    })
}

/// Writes the cause of a failed run into the folder's `INCOMPLETE` marker unless a node has
/// recorded its own (a node killed by a signal leaves "run in progress", or no marker at all
/// if it died before the handshake).
fn mark_failed(dir: &Path, cause: &str) {
    let marker = dir.join(INCOMPLETE_MARKER);
    let own = std::fs::read_to_string(&marker)
        .is_ok_and(|m| !m.trim().is_empty() && !m.starts_with("run in progress"));
    if own {
        return;
    }
    let written = RunFolder::open_existing(dir)
        .and_then(|f| f.finish(false, &format!("run failed: {cause}")));
    if let Err(e) = written {
        eprintln!("railvib: cannot mark {} incomplete: {e}", dir.display());
    }
}

/// Completes the track's MCAP log after the track process was killed: the log it was writing
/// (under its temporary name) becomes `telemetry.mcap`, cut at its last whole chunk.
fn salvage_track_log(folder: &RunFolder) {
    let log = folder.path(railvib::telemetry::TELEMETRY_MCAP);
    let partial = railvib::telemetry::mcap_sink::temporary_name(&log);
    let src = if partial.exists() {
        partial
    } else if log.exists() {
        log.clone()
    } else {
        return;
    };
    match railvib::telemetry::inspect::recover_truncated(&src, &log) {
        Ok(Some(n)) => eprintln!(
            "railvib: recovered {n} messages of the killed track's {} up to its last whole chunk",
            log.display()
        ),
        Ok(None) => {}
        Err(e) => eprintln!("railvib: cannot recover {}: {e}", log.display()),
    }
}
