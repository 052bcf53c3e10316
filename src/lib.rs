//! # railvib — rail-wheel vibration co-simulator
//!
//! railvib solves the vertical interaction of rolling wheels with a railway track. The track
//! (a Timoshenko beam on discrete supports, or a plane continuum of rail, pads, sleepers and
//! deformable wheels) and the vehicle (wheels, suspensions, bogie frame, car body) are separate
//! models that talk only through the step protocol of [`coupling`], so they run in one process
//! or in two.
//!
//! ## Modules, bottom layer first
//! (`docs/architecture.md` holds the layer table that `tests/test_layering.rs` enforces.)
//! - [`platform`] — CPU sets, thread pinning, the spin-then-yield wait.
//! - [`config`] — the case: [`config::RunConfig`] read from TOML, every section validating
//!   itself before any stepping; [`config::ConfigError`]; the prescribed motion
//!   [`config::motion::Motion`].
//! - [`analytical`] — closed-form references for the tests.
//! - [`integrate`] — the integrator seam [`integrate::SecondOrderSystem`], the
//!   central-difference scheme, its stable step, the static solve.
//! - [`contact`] — the wheel–rail interface: gap functions (point or patch, node-to-segment),
//!   the irregularity term [`contact::Surface`], the Hertz and Coulomb laws.
//! - [`track`] — the two track seams and their models:
//!   - [`track::TimeTrack`], the time-stepping seam, implemented by
//!     [`track::beam::time_track::BeamTimeTrack`] and
//!     [`track::plane::time_track::PlaneTimeTrack`]; [`track::time_track`] picks one;
//!   - the harmonic seam used by `railvib receptance` (in [`track`]);
//!   - [`track::beam`] and [`track::plane`], with the same file names for the same roles
//!     (`element`, `mesh`, `explicit`, `harmonic`, `time_track`).
//! - [`vehicle`] — the vehicle models behind [`vehicle::VehicleModel`].
//! - [`coupling`] — the step protocol ([`coupling::messages`]), the nodes
//!   ([`coupling::TrackNode`] holds one `Box<dyn TimeTrack>`, [`coupling::VehicleNode`] one
//!   vehicle), the samples they hand on ([`coupling::sample`]), the transports (in-process and
//!   iceoryx2) and the lockstep loop.
//! - [`telemetry`] — ROS 2 topics and the MCAP log, fed from the nodes' samples.
//! - [`output`] — every file writer: CSV, JSON, PNG, VTK; spectra, summaries, `compare`.
//! - [`run`] — the commands: [`run::Prepared`] → [`run::Simulated`] for one run, the node
//!   processes ([`run::processes`]), receptance, mesh, contact.
//! - [`error`] — [`error::RunError`], into which every layer's error converts.
//!
//! ## One coupled step n
//! ```text
//!   vehicle node                      track node (TimeTrack)
//!   ────────────                      ──────────────────────
//!   WheelState{n, tₙ, x, z, ż} ─────► contact(x, z): gap (+ irregularity) → force law,
//!                                     reactions applied to the track
//!                              ◄───── InterfaceForce{n, F, z_rail, ż_rail, in_contact}
//!   apply F, advance to n + 1         advance to n + 1 (rail threads), samples of step n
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
pub mod fmi;
pub mod integrate;
pub mod output;
pub mod platform;
pub mod run;
pub mod study;
pub mod telemetry;
pub mod track;
pub mod vehicle;
