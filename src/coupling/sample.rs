//! What the nodes hand to telemetry and outputs after a step: plain data, so that those layers
//! never call back into a node.

pub use crate::track::ContactSample;

/// Points along the rail at which a rail deflection profile is taken: `points` ≥ 2 points
/// from `x_start` [m] at the spacing `dx` [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RailWindow {
    /// First point [m].
    pub x_start: f64,
    /// Spacing [m].
    pub dx: f64,
    /// Number of points.
    pub points: usize,
}

impl RailWindow {
    /// Position of point `k` [m].
    #[inline]
    pub fn x(&self, k: usize) -> f64 {
        self.x_start + k as f64 * self.dx
    }
}

/// Most bodies and suspension elements a vehicle sample carries.
pub const MAX_BODIES: usize = 16;

/// Vehicle bodies and suspension elements, named once for all samples.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VehicleLayout {
    /// Body names, e.g. `wheel_0`, `car_body` (at most [`MAX_BODIES`]).
    pub bodies: Vec<String>,
    /// Suspension element names, e.g. `primary_0` (at most [`MAX_BODIES`]).
    pub suspensions: Vec<String>,
}

/// One vehicle sample (fixed size, no heap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleSample {
    /// Step.
    pub step: u64,
    /// Simulation time [s].
    pub time: f64,
    /// Body displacements [m] (first `layout.bodies.len()` used).
    pub displacement: [f64; MAX_BODIES],
    /// Body velocities [m/s].
    pub velocity: [f64; MAX_BODIES],
    /// Body accelerations [m/s²].
    pub acceleration: [f64; MAX_BODIES],
    /// Suspension forces [N] (first `layout.suspensions.len()` used).
    pub suspension_force: [f64; MAX_BODIES],
}

impl Default for VehicleSample {
    fn default() -> Self {
        Self {
            step: 0,
            time: 0.0,
            displacement: [0.0; MAX_BODIES],
            velocity: [0.0; MAX_BODIES],
            acceleration: [0.0; MAX_BODIES],
            suspension_force: [0.0; MAX_BODIES],
        }
    }
}
