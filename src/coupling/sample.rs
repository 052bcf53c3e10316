//! What the nodes hand to telemetry and outputs after a step: plain data, so that those layers
//! never call back into a node.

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
