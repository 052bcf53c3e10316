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

use std::sync::atomic::{AtomicU64, Ordering};

/// Waits until `a` reaches `target`: spins, then yields, then sleeps briefly, so that an idle
/// worker thread does not burn a core while the main thread waits for a peer.
#[inline]
pub(crate) fn wait_for(a: &AtomicU64, target: u64) {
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
