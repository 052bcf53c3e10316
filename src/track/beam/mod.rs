//! The beam track: a Timoshenko rail on discrete supports (rail pad spring and dashpot, sleeper
//! mass, ballast spring and dashpot), meshed with equal two-node elements.
//!
//! - [`element`]: the two-node Timoshenko element;
//! - [`mesh`]: the mesh and its assembly ([`BeamTrack`]);
//! - [`explicit`]: the threaded explicit solver, with its rail kernel in `kernel`;
//! - [`harmonic`]: the frequency-domain solve (`railvib receptance`);
//! - [`modal`]: the reduced modal basis and its time track (`integration.scheme = "modal"`);
//! - [`newmark`]: the full mesh on the implicit Newmark scheme behind the same seam
//!   (`integration.scheme = "newmark"`);
//! - `point_contact`: the static start and the implicit Hertz solve the time tracks share;
//! - [`time_track`]: the beam behind the time-stepping seam [`crate::track::TimeTrack`];
//! - [`stationary`]: the same seam under the stationary load of the study's comparison model
//!   (`contact.load = "stationary"`: n copies of the track, each loaded at a fixed point of one
//!   span, interpolated at the wheel).

pub mod element;
pub mod explicit;
pub mod harmonic;
mod kernel;
pub mod mesh;
pub mod modal;
pub mod newmark;
mod point_contact;
pub mod stationary;
pub mod time_track;

pub use element::TimoshenkoSection;
pub use mesh::{BeamTrack, RailCoefficients};
