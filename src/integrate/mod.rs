//! Time integration and the static solve.
//!
//! [`central_difference`] is the explicit scheme for any [`SecondOrderSystem`]; the beam track
//! has a specialised, threaded implementation of the same scheme in
//! [`crate::track::beam::explicit`]. [`stability`] turns a model's eigenvalue bound into the
//! stable step. An implicit or modal integrator would be a sibling module here, using only
//! [`SecondOrderSystem`].
//!
//! [`SecondOrderSystem`]: crate::track::SecondOrderSystem

pub mod central_difference;
pub mod stability;
pub mod static_solve;

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

/// Spins of a waiting thread before it sleeps in the kernel: ~0.5–1 ms, far longer than a
/// step's hand-over on an idle machine, so that sleeping costs a step nothing there.
const SPINS: u32 = 20_000;

/// Longest sleep of a waiter before it checks again [ms]: a safety net only, every
/// [`StepSignal::set`] wakes the sleepers.
const SLEEP_MS: i64 = 10;

/// A step counter one thread sets and others wait on, for the per-step hand-over of the
/// threaded solvers. A waiter spins a while, then sleeps in the kernel (futex) until the
/// counter reaches its target; a set wakes sleepers only when there are some, so the
/// hand-over of an idle machine stays a store and a load.
///
/// A long wait (a worker while the track waits for a slow peer) costs no CPU and ends when
/// the counter is set. Yielding instead would hand the CPU to any other runnable task for its
/// time slice; polling with short sleeps would wake the thread thousands of times a second.
#[derive(Debug, Default)]
pub(crate) struct StepSignal {
    value: AtomicU64,
    /// Futex word, bumped by every set that finds a sleeper.
    seq: AtomicU32,
    /// Waiters inside their sleeping phase.
    sleepers: AtomicU32,
    /// Sleeps begun, and those that ended by the safety timeout rather than a wake-up.
    naps: AtomicU32,
    timeouts: AtomicU32,
}

impl StepSignal {
    /// The counter.
    #[inline]
    pub(crate) fn load(&self) -> u64 {
        self.value.load(Ordering::Acquire)
    }

    /// Sets the counter to `v` and wakes the waiters that sleep.
    #[inline]
    pub(crate) fn set(&self, v: u64) {
        // SeqCst on the three atomics: either a waiter going to sleep sees `v`, or this set
        // sees the waiter and changes the futex word before waking it (so a waiter that read
        // the old word returns from its futex wait at once).
        self.value.store(v, Ordering::SeqCst);
        if self.sleepers.load(Ordering::SeqCst) != 0 {
            self.seq.fetch_add(1, Ordering::SeqCst);
            futex_wake_all(&self.seq);
        }
    }

    /// Waits until the counter reaches `target`.
    #[inline]
    pub(crate) fn wait(&self, target: u64) {
        let mut spins = 0u32;
        while self.value.load(Ordering::Acquire) < target {
            spins += 1;
            if spins < SPINS {
                std::hint::spin_loop();
            } else {
                self.sleep_until(target);
                return;
            }
        }
    }

    #[cold]
    fn sleep_until(&self, target: u64) {
        loop {
            self.sleepers.fetch_add(1, Ordering::SeqCst);
            let seq = self.seq.load(Ordering::SeqCst);
            if self.value.load(Ordering::SeqCst) >= target {
                self.sleepers.fetch_sub(1, Ordering::SeqCst);
                return;
            }
            self.naps.fetch_add(1, Ordering::Relaxed);
            if futex_wait(&self.seq, seq, SLEEP_MS) {
                self.timeouts.fetch_add(1, Ordering::Relaxed);
            }
            self.sleepers.fetch_sub(1, Ordering::SeqCst);
            if self.value.load(Ordering::Acquire) >= target {
                return;
            }
        }
    }
}

/// Sleeps while `word` holds `expected`, at most `ms` milliseconds (or until woken); true if
/// the time ran out.
fn futex_wait(word: &AtomicU32, expected: u32, ms: i64) -> bool {
    let timeout = libc::timespec {
        tv_sec: ms / 1000,
        tv_nsec: (ms % 1000) * 1_000_000,
    };
    // SAFETY: FUTEX_WAIT reads the u32 at `word` (a live atomic of this process) and
    // `timeout` (a local); it writes nothing. A spurious or early return is handled by the
    // caller, which checks its condition again.
    let rc = unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAIT | libc::FUTEX_PRIVATE_FLAG,
            expected,
            &timeout as *const libc::timespec,
        )
    };
    rc != 0 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ETIMEDOUT)
}

/// Wakes every thread sleeping on `word`.
fn futex_wake_all(word: &AtomicU32) {
    // SAFETY: FUTEX_WAKE only uses the address of `word` as a key; no memory is accessed.
    unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAKE | libc::FUTEX_PRIVATE_FLAG,
            i32::MAX,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;
    use std::time::Duration;

    #[test]
    fn a_sleeping_waiter_is_woken_by_the_set_and_no_step_is_missed() {
        let s = Arc::new(StepSignal::default());
        let back = Arc::new(StepSignal::default());
        let (a, b) = (Arc::clone(&s), Arc::clone(&back));
        // Ping-pong: every other round the setter pauses past the waiter's spin phase
        // (~0.5–1 ms), so the waiter sleeps; every round must come through, in order, and
        // each sleep must end by the set's wake-up, not by the 10 ms safety timeout.
        let h = std::thread::spawn(move || {
            for n in 1..=200u64 {
                a.wait(n);
                assert!(a.load() >= n);
                b.set(n);
            }
        });
        for n in 1..=200u64 {
            if n % 2 == 0 {
                std::thread::sleep(Duration::from_millis(3));
            }
            s.set(n);
            back.wait(n);
            assert_eq!(back.load(), n);
        }
        h.join().unwrap();
        let naps = s.naps.load(Ordering::Relaxed);
        assert!(
            naps >= 50,
            "the waiter slept {naps} times in 100 paused rounds"
        );
        assert_eq!(
            s.timeouts.load(Ordering::Relaxed),
            0,
            "a sleep missed its wake-up"
        );
        assert_eq!(s.sleepers.load(Ordering::SeqCst), 0);
        // A set far ahead releases every later wait at once (the solvers' stop).
        s.set(u64::MAX);
        s.wait(1_000_000);
    }
}
