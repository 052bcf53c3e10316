//! The plane continuum model (rail, wheel, pads and sleepers as plane-stress Q4 elements).
//! This module holds its element; mesh, assembly and contact build on it.

pub mod q4;
