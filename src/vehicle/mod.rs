//! Vehicle models: bodies and suspensions above the wheels, and the prescribed travel.
//!
//! A vehicle is a small lumped system integrated with the same central-difference scheme as the
//! track. It sees the track only through the interface force of the step protocol.

pub mod bogie_frame;
pub mod motion;
pub mod single_wheel;

pub use single_wheel::SingleWheelVehicle;
