//! Independent single wheels: each wheel with its own primary suspension and its own share of
//! the sprung mass and dead force, with nothing connecting them but the rail. With two wheels at
//! the bogie's wheel base this is the uncoupled reference of the two-wheel vehicle.
//!
//! DOFs `[z_w0, z_w1, …, z_c0, z_c1, …]`: the wheels' contact points, then their sprung masses.

use super::single_wheel::{SingleWheelVehicle, BODY, WHEEL};
use super::{Observed, VehicleModel};
use crate::config::VehicleConfig;
use crate::integrate::SecondOrderSystem;

/// Single wheels at fixed offsets, each carrying `1/n` of the sprung mass and dead force.
#[derive(Debug, Clone, PartialEq)]
pub struct IndependentWheels {
    wheels: Vec<SingleWheelVehicle>,
    mass: Vec<f64>,
    offsets: Vec<f64>,
}

impl IndependentWheels {
    /// Wheels at `offsets` (leading first) sharing `cfg`'s sprung mass and dead force equally;
    /// `g` [m/s²] is 0 without gravity.
    pub fn new(cfg: &VehicleConfig, offsets: Vec<f64>, g: f64) -> Self {
        let n = offsets.len().max(1);
        let share = VehicleConfig {
            sprung_mass: Some(cfg.sprung_mass() / n as f64),
            dead_force: Some(cfg.dead_force() / n as f64),
            ..cfg.clone()
        };
        let wheels: Vec<SingleWheelVehicle> =
            (0..n).map(|_| SingleWheelVehicle::new(&share, g)).collect();
        let mut mass: Vec<f64> = wheels.iter().map(|w| w.lumped_mass()[WHEEL]).collect();
        mass.extend(wheels.iter().map(|w| w.lumped_mass()[BODY]));
        Self {
            wheels,
            mass,
            offsets,
        }
    }

    fn n(&self) -> usize {
        self.wheels.len()
    }

    /// Each wheel's `[wheel, body]` triplets from `of`, renumbered into this vehicle's DOFs.
    fn gather(
        &self,
        of: impl Fn(&SingleWheelVehicle) -> Vec<(usize, usize, f64)>,
    ) -> Vec<(usize, usize, f64)> {
        let n = self.n();
        let map = |i: usize, d: usize| if d == WHEEL { i } else { n + i };
        self.wheels
            .iter()
            .enumerate()
            .flat_map(|(i, w)| {
                of(w)
                    .into_iter()
                    .map(move |(r, c, k)| (map(i, r), map(i, c), k))
            })
            .collect()
    }
}

impl SecondOrderSystem for IndependentWheels {
    fn ndofs(&self) -> usize {
        2 * self.n()
    }

    fn lumped_mass(&self) -> &[f64] {
        &self.mass
    }

    #[inline]
    fn internal_force_into(&self, u: &[f64], v: &[f64], f: &mut [f64]) {
        let n = self.n();
        for (i, w) in self.wheels.iter().enumerate() {
            let mut fi = [0.0; 2];
            w.internal_force_into(&[u[i], u[n + i]], &[v[i], v[n + i]], &mut fi);
            f[i] = fi[WHEEL];
            f[n + i] = fi[BODY];
        }
    }

    fn stiffness_triplets(&self) -> Vec<(usize, usize, f64)> {
        self.gather(SingleWheelVehicle::stiffness_triplets)
    }

    fn damping_triplets(&self) -> Vec<(usize, usize, f64)> {
        self.gather(SingleWheelVehicle::damping_triplets)
    }

    fn max_eigenvalue_bound(&self) -> f64 {
        self.wheels
            .iter()
            .map(|w| w.max_eigenvalue())
            .fold(0.0, f64::max)
    }
}

impl VehicleModel for IndependentWheels {
    fn model_name(&self) -> &'static str {
        "two_single_wheels"
    }

    fn n_wheels(&self) -> usize {
        self.n()
    }

    fn wheel_offsets(&self) -> &[f64] {
        &self.offsets
    }

    fn wheel_dof(&self, i: usize) -> usize {
        i
    }

    #[inline]
    fn external_forces_into(&self, contact: &[f64], f: &mut [f64]) {
        let n = self.n();
        for (i, w) in self.wheels.iter().enumerate() {
            let fi = w.external_forces(contact[i]);
            f[i] = fi[WHEEL];
            f[n + i] = fi[BODY];
        }
    }

    fn static_wheel_loads(&self) -> Vec<f64> {
        self.wheels.iter().map(|w| w.static_wheel_load()).collect()
    }

    fn static_state(
        &self,
        z_contact: &[f64],
    ) -> Result<Vec<f64>, crate::integrate::StaticSolveError> {
        let n = self.n();
        let mut u = vec![0.0; 2 * n];
        for (i, w) in self.wheels.iter().enumerate() {
            let s = w.static_state(z_contact[i]);
            u[i] = s[WHEEL];
            u[n + i] = s[BODY];
        }
        Ok(u)
    }

    fn observed(&self) -> Vec<Observed> {
        let n = self.n();
        let label = |i: usize| crate::config::wheel_label(i, n);
        let mut o: Vec<Observed> = (0..n)
            .map(|i| Observed {
                name: format!("{}_wheel", label(i)),
                label: format!("{}_wheel", label(i)),
                weights: vec![(i, 1.0)],
            })
            .collect();
        o.extend((0..n).map(|i| Observed {
            name: format!("{}_sprung_mass", label(i)),
            label: format!("{}_sprung_mass", label(i)),
            weights: vec![(n + i, 1.0)],
        }));
        o
    }

    fn suspensions(&self) -> Vec<(String, String)> {
        let n = self.n();
        (0..n)
            .map(|i| {
                let s = format!("{}_primary", crate::config::wheel_label(i, n));
                (s.clone(), s)
            })
            .collect()
    }

    #[inline]
    fn suspension_forces_into(&self, u: &[f64], v: &[f64], out: &mut [f64]) {
        let n = self.n();
        for (i, w) in self.wheels.iter().enumerate() {
            out[i] = w.primary_force(&[u[i], u[n + i]], &[v[i], v[n + i]]);
        }
    }
}
