//! The step protocol between the track and the vehicle, and its transports.
//!
//! Track and vehicle are separate models that exchange only [`messages`]: a handshake that fixes
//! Δt, the communication step, the exchange count and the static equilibrium, then per exchange
//! a [`WheelState`] (vehicle → track) and an [`InterfaceForce`] (track → vehicle), with the
//! track's sub-steps between them ([`exchange`]). Exchanging every solver step with the
//! `contact` interface, central differences make the exchange exact: both sides apply the force
//! of step n and advance to n+1, which is the monolithic algorithm.
//!
//! [`WheelState`]: messages::WheelState
//! [`InterfaceForce`]: messages::InterfaceForce

pub mod error;
pub mod exchange;
pub mod in_process;
pub mod ipc;
pub mod lockstep;
pub mod messages;
pub mod sample;
pub mod track_node;
pub mod transport;
pub mod vehicle_node;

pub use error::CouplingError;
pub use lockstep::RunEnd;
pub use track_node::TrackNode;
pub use vehicle_node::VehicleNode;
