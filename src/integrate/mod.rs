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
