//! The plane continuum model (rail, wheel, pads and sleepers as plane-stress Q4 elements).
//! So far: the element ([`q4`]) and the mesh container with assembly and static solve
//! ([`mesh`]); the mesh generator, contact and dynamics build on them.

pub mod mesh;
pub mod q4;
pub mod vtk;
