//! # railvib — rail-wheel vibration co-simulator
//!
//! railvib solves the vertical interaction of a rolling wheel with a railway track. The track
//! (a Timoshenko rail on discrete pad–sleeper–ballast supports) and the vehicle (wheel, primary
//! suspension, sprung mass with a dead force) are separate models that talk only through the
//! step protocol of [`coupling`], so they can run in one process or in two.
//!
//! Principal types:
//! - [`config::RunConfig`] — the whole case, read from TOML, validated before any stepping.
//! - [`track::beam::BeamTrack`] — the beam track model ([`track::SecondOrderSystem`],
//!   [`track::TrackModel`]); [`track::beam::explicit::BeamExplicit`] its threaded explicit solver.
//! - [`vehicle::SingleWheelVehicle`] — the vehicle model; [`vehicle::motion::Motion`] its travel.
//! - [`contact::Hertz`] — the wheel-rail force law.
//! - [`coupling::TrackNode`], [`coupling::VehicleNode`] — the two sides of the step protocol.
//! - [`run::Prepared`] → [`run::Simulated`] — one run, from set-up to the run folder.
//!
//! One step n (explicit central differences, exact coupling):
//! ```text
//!   vehicle                         track
//!   ───────                         ─────
//!   WheelState{n, tₙ, x, z, ż} ───► δ = z_rail(x) − z ; F = C_H·δ^{3/2}
//!                              ◄─── InterfaceForce{n, F, z_rail}
//!   apply +F, advance to n+1        apply −F at x (shape functions), advance to n+1
//! ```
//! Both sides start from the static equilibrium of the coupled system, found in the handshake.

#![warn(missing_docs)]
// Index loops over several arrays read like the equations in numerical kernels.
#![allow(clippy::needless_range_loop)]

pub mod analytical;
pub mod config;
pub mod contact;
pub mod coupling;
pub mod error;
pub mod integrate;
pub mod output;
pub mod platform;
pub mod run;
pub mod telemetry;
pub mod track;
pub mod vehicle;
