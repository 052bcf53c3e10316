//! The wheel–rail interface of both track models: where the gap is measured, which force
//! law closes it, and the surface term that a rail or wheel irregularity adds to it.
//!
//! - [`gap`]: the gap functions, one per contact kind — the beam track's point or patch
//!   contact (rail height under the wheel, as weighted by the rail's shape functions, minus the
//!   wheel's contact point) and the plane model's node-to-segment contact (a wheel node against
//!   the linear rail surface between two rail nodes);
//! - [`irregularity`]: [`Surface`], the irregularity term in both gaps: the rail's and each
//!   wheel's height from `[[excitation]]`, sampled once before stepping (smooth: no term);
//! - [`hertz`]: the force laws — the Hertz point contact of the beam track, the 2D Hertz line
//!   contact the plane model is checked against;
//! - [`friction`]: Coulomb's law, the cap on the plane contact's tangential force.
//!
//! Everything here is stateless while stepping: geometry and parameters in, gap or force out. The models call
//! it from their hot loops, so every function is `#[inline]` and allocation-free.

pub mod friction;
pub mod gap;
pub mod hertz;
pub mod irregularity;

pub use hertz::{hertz_line, Hertz};
pub use irregularity::Surface;
