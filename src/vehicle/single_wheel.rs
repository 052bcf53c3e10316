//! Single-wheel vehicle: wheel (unsprung) mass, primary suspension (spring + dashpot), sprung
//! mass carrying a dead force.
//!
//! DOFs `[z_w, z_c]`: vertical displacement of the wheel's contact point and of the sprung mass
//! [m], z up, measured from the undeformed position of the unloaded system.

use super::{Observed, VehicleModel};
use crate::config::VehicleConfig;
use crate::integrate::SecondOrderSystem;
use crate::integrate::StaticSolveError;

/// Index of the wheel DOF.
pub const WHEEL: usize = 0;
/// Index of the sprung-mass DOF.
pub const BODY: usize = 1;

/// The single-wheel vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct SingleWheelVehicle {
    mass: [f64; 2],
    k1: f64,
    c1: f64,
    dead_force: f64,
    g: f64,
    offsets: [f64; 1],
}

impl SingleWheelVehicle {
    /// Builds the vehicle; `g` [m/s²] is 0 without gravity.
    pub fn new(cfg: &VehicleConfig, g: f64) -> Self {
        Self {
            mass: [cfg.wheel_mass, cfg.sprung_mass()],
            k1: cfg.primary_stiffness,
            c1: cfg.primary_damping,
            dead_force: cfg.dead_force(),
            g,
            offsets: [0.0],
        }
    }

    /// Number of wheels.
    pub fn n_wheels(&self) -> usize {
        1
    }

    /// Static wheel load [N]: dead force plus the weight of all masses when gravity is on.
    pub fn static_wheel_load(&self) -> f64 {
        self.dead_force + (self.mass[0] + self.mass[1]) * self.g
    }

    /// External forces [N] on `[z_w, z_c]` for the contact force `contact` [N] (compressive,
    /// pushing the wheel up).
    #[inline]
    pub fn external_forces(&self, contact: f64) -> [f64; 2] {
        [
            contact - self.mass[0] * self.g,
            -self.dead_force - self.mass[1] * self.g,
        ]
    }

    /// Static displacements `[z_w, z_c]` given the static rail-contact point displacement
    /// `z_contact` [m] (wheel contact point) under the static load.
    pub fn static_state(&self, z_contact: f64) -> [f64; 2] {
        let body_load = self.dead_force + self.mass[1] * self.g;
        [z_contact, z_contact - body_load / self.k1]
    }

    /// Primary suspension force [N] (positive in compression) for displacements `u` and
    /// velocities `v`.
    pub fn primary_force(&self, u: &[f64], v: &[f64]) -> f64 {
        -(self.k1 * (u[BODY] - u[WHEEL]) + self.c1 * (v[BODY] - v[WHEEL]))
    }

    /// Potential energy of the suspension spring and the constant loads [J] (dead force and
    /// gravity as conservative loads).
    pub fn potential_energy(&self, u: &[f64]) -> f64 {
        let d = u[BODY] - u[WHEEL];
        0.5 * self.k1 * d * d
            + (self.dead_force + self.mass[1] * self.g) * u[BODY]
            + self.mass[0] * self.g * u[WHEEL]
    }

    /// Largest eigenvalue of M⁻¹K of the suspension [1/s²].
    pub fn max_eigenvalue(&self) -> f64 {
        self.k1 * (1.0 / self.mass[0] + 1.0 / self.mass[1])
    }
}

impl SecondOrderSystem for SingleWheelVehicle {
    fn ndofs(&self) -> usize {
        2
    }

    fn lumped_mass(&self) -> &[f64] {
        &self.mass
    }

    fn internal_force_into(&self, u: &[f64], v: &[f64], f: &mut [f64]) {
        let s = self.k1 * (u[WHEEL] - u[BODY]) + self.c1 * (v[WHEEL] - v[BODY]);
        f[WHEEL] = s;
        f[BODY] = -s;
    }

    fn stiffness_triplets(&self) -> Vec<(usize, usize, f64)> {
        let k = self.k1;
        vec![(0, 0, k), (0, 1, -k), (1, 0, -k), (1, 1, k)]
    }

    fn damping_triplets(&self) -> Vec<(usize, usize, f64)> {
        let c = self.c1;
        vec![(0, 0, c), (0, 1, -c), (1, 0, -c), (1, 1, c)]
    }

    fn max_eigenvalue_bound(&self) -> f64 {
        self.max_eigenvalue()
    }
}

impl VehicleModel for SingleWheelVehicle {
    fn model_name(&self) -> &'static str {
        "single_wheel"
    }

    fn n_wheels(&self) -> usize {
        1
    }

    fn wheel_offsets(&self) -> &[f64] {
        &self.offsets
    }

    fn wheel_dof(&self, _i: usize) -> usize {
        WHEEL
    }

    #[inline]
    fn external_forces_into(&self, contact: &[f64], f: &mut [f64]) {
        f.copy_from_slice(&self.external_forces(contact[0]));
    }

    fn static_wheel_loads(&self) -> Vec<f64> {
        vec![self.static_wheel_load()]
    }

    fn static_state(&self, z_contact: &[f64]) -> Result<Vec<f64>, StaticSolveError> {
        Ok(SingleWheelVehicle::static_state(self, z_contact[0]).to_vec())
    }

    fn observed(&self) -> Vec<Observed> {
        vec![
            Observed {
                name: "wheel_0".into(),
                label: "wheel".into(),
                weights: vec![(WHEEL, 1.0)],
            },
            Observed {
                name: "sprung_mass".into(),
                label: "sprung_mass".into(),
                weights: vec![(BODY, 1.0)],
            },
        ]
    }

    fn suspensions(&self) -> Vec<(String, String)> {
        vec![("primary_0".into(), "primary".into())]
    }

    #[inline]
    fn suspension_forces_into(&self, u: &[f64], v: &[f64], out: &mut [f64]) {
        out[0] = self.primary_force(u, v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RunConfig;

    #[test]
    fn the_generic_static_solution_agrees_with_the_closed_form() {
        let mut cfg = RunConfig::default();
        cfg.integration.gravity = true;
        let v = SingleWheelVehicle::new(&cfg.vehicle, cfg.gravity());
        let generic = super::super::static_wheel_loads(&v);
        assert!((generic[0] / v.static_wheel_load() - 1.0).abs() < 1e-12);
        let z = -1.3e-3;
        let a = super::super::static_state(&v, &[z]).unwrap();
        let b = SingleWheelVehicle::static_state(&v, z);
        for (p, q) in a.iter().zip(b) {
            assert!((p - q).abs() < 1e-12, "{p} vs {q}");
        }
    }
}
