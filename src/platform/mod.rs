//! CPU placement of the stepping threads of a two-process run (`coupling.placement`).
//!
//! On a machine with two CPUs, separate cores leave the track one rail thread: the vehicle
//! process needs the other core for its wait, although its own step takes a fraction of the
//! track's. Shared-core placement pins the track's main thread to the first CPU and its second
//! rail thread together with the vehicle to the second, and the two on that CPU hand it to each
//! other once per step with `sched_yield(2)`: the rail thread after its range, the vehicle
//! while it waits for the next force. A hand-over (two context switches) costs ~2 µs here, far
//! less than the half rail it buys, so both rail ranges run and neither process burns a core
//! waiting. That second rail thread also sends the interface force, before its range: the
//! message is then written on the CPU of the vehicle that reads it, and the main thread, the
//! busier of the two, does not pay for the send.

use std::io;
use std::sync::atomic::{AtomicU64, Ordering};

/// The CPUs this process may run on, in increasing order (empty if the kernel does not say).
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: sched_getaffinity(2) writes at most `size_of::<cpu_set_t>()` bytes into `set`,
    // a zeroed local; CPU_ISSET only reads it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    }
}

/// Pins the calling thread to `cpu`.
pub fn pin_current_thread(cpu: usize) -> io::Result<()> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("CPU {cpu} is beyond the affinity mask"),
        ));
    }
    // SAFETY: `set` is a zeroed local cpu_set_t, CPU_SET writes a bit inside it (cpu checked
    // above), and sched_setaffinity(2) with pid 0 only reads it for the calling thread.
    let rc = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Environment variable by which `railvib run` tells its children its process id.
pub const PARENT_PID_ENV: &str = "RAILVIB_PARENT_PID";

/// Environment variable by which `railvib run` tells the vehicle child the track's process id.
pub const TRACK_PID_ENV: &str = "RAILVIB_TRACK_PID";

/// A process id from the environment variable `name` (None if unset or not a number).
pub fn pid_from_env(name: &str) -> Option<u32> {
    std::env::var(name).ok()?.trim().parse().ok()
}

/// Makes the kernel send SIGTERM to this process when its parent dies (`PR_SET_PDEATHSIG`),
/// then checks that the parent is still `parent`: a parent that died before the call would
/// otherwise go unnoticed. SIGTERM, not SIGKILL, so that the node finalises its outputs as an
/// interrupted run. Returns false if the parent is already gone.
pub fn die_with_parent(parent: u32) -> io::Result<bool> {
    // SAFETY: prctl(2) with PR_SET_PDEATHSIG takes a signal number and touches no memory.
    let rc = unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong) };
    if rc != 0 {
        return Err(io::Error::last_os_error());
    }
    // SAFETY: getppid(2) has no arguments and cannot fail.
    let now = unsafe { libc::getppid() };
    Ok(now as u32 == parent)
}

/// True while process `pid` exists and is not a zombie (`/proc/<pid>/stat`).
pub fn process_alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the parenthesised command name, which may hold spaces.
        Ok(stat) => stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X"),
        Err(_) => false,
    }
}

/// Waits until `a` reaches `target`: spins, then yields, then sleeps briefly, so that an idle
/// worker thread does not burn a core while the main thread waits for a peer.
#[inline]
pub fn wait_for(a: &AtomicU64, target: u64) {
    let mut spins = 0u32;
    while a.load(Ordering::Acquire) < target {
        spins = spins.saturating_add(1);
        if spins < 20_000 {
            std::hint::spin_loop();
        } else if spins < 40_000 {
            std::thread::yield_now();
        } else {
            std::thread::sleep(std::time::Duration::from_micros(50));
        }
    }
}

/// How the rail ranges are laid out on threads and CPUs (the beam track's explicit solver; see `track::beam::explicit`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ThreadLayout {
    /// Share of the rail nodes in the main thread's range, in (0, 1); `None` splits evenly.
    pub main_share: Option<f64>,
    /// CPUs to pin the main thread (at its first step) and the worker threads (at their
    /// start) to; `None` leaves them to the scheduler.
    pub cpus: Option<(usize, usize)>,
    /// Each worker yields its CPU after finishing its range, so that a process sharing that
    /// CPU (the vehicle under shared-core placement) runs then instead of at the scheduler's
    /// next tick.
    pub yield_after_range: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pins_to_an_allowed_cpu_and_refuses_a_bad_one() {
        let cpus = allowed_cpus();
        assert!(!cpus.is_empty(), "the kernel reports no allowed CPU");
        let last = *cpus.last().unwrap();
        std::thread::spawn(move || {
            pin_current_thread(last).unwrap();
            assert_eq!(allowed_cpus(), vec![last]);
        })
        .join()
        .unwrap();
        assert!(pin_current_thread(libc::CPU_SETSIZE as usize).is_err());
    }

    #[test]
    fn this_process_is_alive_and_a_reaped_child_is_not() {
        assert!(process_alive(std::process::id()));
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id();
        child.wait().unwrap();
        assert!(!process_alive(pid));
    }
}
