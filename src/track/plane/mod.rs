//! The plane continuum model: rail, wheel, pads and sleepers as plane-stress Q4 elements.
//!
//! - [`q4`]: the element (incompatible modes by default; full 2×2 Gauss for comparison);
//! - [`mesh`]: the mesh container, structured and graded blocks (three transition schemes),
//!   assembly;
//! - [`constraint`]: ties and held DOFs by master–slave elimination;
//! - [`track`], [`wheel`]: the generators of the track and the wheel;
//! - [`harmonic`], [`receptance`]: the frequency response (`railvib receptance`);
//! - [`contact`]: the static wheel-on-rail contact (`railvib contact`);
//! - [`export`]: `railvib mesh`; [`vtk`]: `.vtu` output.

pub mod constraint;
pub mod contact;
pub mod element;
pub mod explicit;
pub mod harmonic;
pub mod kernel;
pub mod mesh;
pub mod rolling;
pub mod time_track;
pub mod track;
pub mod wheel;
