//! The beam track's full mesh on the implicit Newmark scheme (`integration.scheme =
//! "newmark"`): the implicit reference of the modal scheme, at steps the explicit solver's
//! stability forbids.
//!
//! **Scheme.** [`crate::integrate::newmark`]: average acceleration (optionally HHT-α) with the
//! step matrix `M/(βh²) + (1+α)γ/(βh) C + (1+α) K` factorised once. The DOFs are ordered node by
//! node (`w_i, θ_i`, then the sleeper under node i if there is one), which makes the matrix
//! banded with half-bandwidth 4, so a step costs a few hundred thousand floating-point
//! operations on the default 22 k DOFs, whatever the step.
//!
//! **Contact.** Each step solves the track for the known loads (the weight) and for a unit
//! downward load at each wheel's contact weights, in one block. The rail under wheel a is then
//! `z_a = z_free,a − Σ_b D_ab F_b` with the step's flexibilities `D_ab`, and the Hertz forces
//! solve `F_a = C_H max(δ⁰_a − Σ_b D_ab F_b, 0)^{3/2}` exactly (the solve the modal scheme
//! shares). The vehicle's side is explicit, so the vehicle's one-step flexibility is zero.
//!
//! **Start.** The static equilibrium of the full mesh, the explicit track's. The first step
//! (the contact of step 0) goes from that state to step 0 under the step's forces, so that a
//! wheel at rest on its static load leaves the track where it was.

use super::point_contact::{implicit_track_bound, solve_point_forces, static_start};
use super::BeamTrack;
use crate::config::{RunConfig, MAX_WHEELS};
use crate::contact::{Hertz, Surface};
use crate::integrate::newmark::Newmark;
use crate::integrate::SecondOrderSystem;
use crate::track::time::{ContactSample, TimeTrack, TrackInterface, WheelContact, WheelStart};
use crate::track::{TrackError, TrackFigures};

/// The beam track of `integration.scheme = "newmark"` behind the time-stepping seam.
pub struct NewmarkTimeTrack {
    track: BeamTrack,
    alpha: f64,
    gravity: f64,
    hertz: Hertz,
    surface: Surface,
    excitation: Vec<crate::config::excitation::Excitation>,
    excitation_context: crate::config::excitation::ExcitationContext,
    patch: f64,
    solver: Option<Newmark>,
    /// Each wheel's contact weights at the current step.
    weights: Vec<Vec<(usize, f64)>>,
    /// The kept unit responses of the rail nodes under the wheels.
    responses: Responses,
    /// Each wheel's weights as slots of `responses`.
    slots: Vec<Vec<(usize, f64)>>,
    x: [f64; MAX_WHEELS],
    force: [f64; MAX_WHEELS],
    steps: u64,
}

/// The step's unit responses of the rail nodes the wheels stand on, kept while the wheels
/// stay on them (a wheel crosses an element in several steps at any speed the default steps
/// allow), in slots whose buffers are reused.
#[derive(Default)]
struct Responses {
    node: Vec<usize>,
    last_used: Vec<u64>,
    column: Vec<Vec<f64>>,
}

impl Responses {
    /// The slot of `node`'s response at step `step`, solved if it is not kept.
    fn slot(&mut self, solver: &Newmark, node: usize, step: u64) -> usize {
        if let Some(k) = self.node.iter().position(|&n| n == node) {
            self.last_used[k] = step;
            return k;
        }
        // The least recently used slot not needed by this step, else a new one.
        let k = match (0..self.node.len())
            .filter(|&k| self.last_used[k] < step)
            .min_by_key(|&k| self.last_used[k])
        {
            Some(k) => k,
            None => {
                self.node.push(usize::MAX);
                self.last_used.push(0);
                self.column.push(Vec::new());
                self.node.len() - 1
            }
        };
        solver.unit_response_into(node, &mut self.column[k]);
        self.node[k] = node;
        self.last_used[k] = step;
        k
    }
}

impl NewmarkTimeTrack {
    /// The Newmark beam track of a validated configuration.
    pub fn new(cfg: &RunConfig) -> Result<Self, TrackError> {
        Ok(Self {
            track: BeamTrack::from_run_config(cfg)?,
            alpha: cfg.integration.hht_alpha,
            gravity: cfg.gravity(),
            hertz: Hertz {
                constant: cfg.contact.hertz_constant,
            },
            surface: Surface::smooth(),
            excitation: cfg.excitation.clone(),
            excitation_context: cfg.excitation_context(),
            patch: cfg.contact.patch_length,
            solver: None,
            weights: (0..MAX_WHEELS).map(|_| Vec::with_capacity(256)).collect(),
            responses: Responses::default(),
            slots: (0..MAX_WHEELS).map(|_| Vec::with_capacity(256)).collect(),
            x: [0.0; MAX_WHEELS],
            force: [0.0; MAX_WHEELS],
            steps: 0,
        })
    }

    /// `Σ weight · value(node)` over wheel `i`'s weights.
    #[inline]
    fn at_wheel(&self, i: usize, value: impl Fn(usize) -> f64) -> f64 {
        self.weights[i]
            .iter()
            .map(|&(node, c)| c * value(node))
            .sum()
    }
}

impl TimeTrack for NewmarkTimeTrack {
    fn interface(&self) -> TrackInterface {
        TrackInterface::ContactPoint
    }

    fn model_id(&self) -> String {
        format!(
            "railvib {} beam h={:e} newmark alpha={:e}",
            env!("CARGO_PKG_VERSION"),
            self.track.element_size(),
            self.alpha
        )
    }

    fn prepare(&mut self, _wheels: &[WheelStart]) -> Result<(), TrackError> {
        Ok(())
    }

    /// The vehicle's bound and the Hertz spring on the wheel mass: the only explicit parts
    /// (the track's scheme is unconditionally stable).
    fn coupled_eigenvalue_bound(&self, wheels: &[WheelStart], vehicle: f64) -> f64 {
        implicit_track_bound(&self.hertz, wheels, vehicle)
    }

    fn start(
        &mut self,
        wheels: &[WheelStart],
        dt: f64,
        _speed: f64,
        static_z: &mut [f64],
    ) -> Result<(), TrackError> {
        let (u, surface) = static_start(
            &self.track,
            self.gravity,
            self.patch,
            &self.hertz,
            &self.excitation,
            &self.excitation_context,
            wheels,
            static_z,
        )?;
        self.surface = surface;
        let order = self.track.banded_ordering();
        let mut solver = Newmark::new(&self.track, &order, dt, self.alpha)?;
        let mut f = self.track.gravity_load(self.gravity);
        solver.set_base_force(&f);
        for (i, w) in wheels.iter().enumerate() {
            self.track
                .contact_weights_into(w.x, self.patch, &mut self.weights[i]);
            for &(node, c) in &self.weights[i] {
                f[node] -= c * w.static_load;
            }
            self.force[i] = w.static_load;
            self.x[i] = w.x;
        }
        solver.set_state(&u, &vec![0.0; u.len()], &f);
        self.solver = Some(solver);
        self.steps = 0;
        Ok(())
    }

    fn contact(&mut self, x: &[f64], z: &[f64], out: &mut [WheelContact]) -> Result<(), String> {
        let n = x.len();
        let Some(solver) = self.solver.as_mut() else {
            return Err("the Newmark track stepped before its start".into());
        };
        let (x_min, x_max) = self.track.rail_extent();
        let step = self.steps + 1;
        for i in 0..n {
            if !(x[i].is_finite() && (x_min..=x_max).contains(&x[i])) {
                return Err(format!(
                    "wheel {i} at x = {} m is off the modelled rail ({x_min:.4} .. {x_max:.4} m)",
                    x[i]
                ));
            }
            self.track
                .contact_weights_into(x[i], self.patch, &mut self.weights[i]);
            self.x[i] = x[i];
            let slots = &mut self.slots[i];
            slots.clear();
            for &(node, c) in &self.weights[i] {
                slots.push((self.responses.slot(solver, node, step), c));
            }
        }
        solver.begin_step();
        let mut delta0 = [0.0; MAX_WHEELS];
        let mut d = [[0.0; MAX_WHEELS]; MAX_WHEELS];
        let columns = &self.responses.column;
        for a in 0..n {
            let free: f64 = self.weights[a]
                .iter()
                .map(|&(node, c)| c * solver.free(node))
                .sum();
            delta0[a] = self.surface.point_penetration(a, x[a], free, z[a]);
            // D_ab: the rail under wheel a per unit downward force at wheel b.
            for b in 0..n {
                let mut s = 0.0;
                for &(k, cb) in &self.slots[b] {
                    for &(node, ca) in &self.weights[a] {
                        s += ca * cb * columns[k][solver.row_of(node)];
                    }
                }
                d[a][b] = s;
            }
        }
        solve_point_forces(&self.hertz, &delta0[..n], &d, &mut self.force);
        let (slots, force, nodes) = (&self.slots, &self.force, &self.responses.node);
        solver.finish_step(slots[..n].iter().enumerate().flat_map(|(a, s)| {
            s.iter()
                .map(move |&(k, c)| (nodes[k], -c * force[a], columns[k].as_slice()))
        }));
        self.steps = step;
        let solver = self.solver.as_ref().expect("set");
        for a in 0..n {
            out[a] = WheelContact {
                force: self.force[a],
                z_rail: self.at_wheel(a, |d| solver.displacement(d)),
                vz_rail: self.at_wheel(a, |d| solver.velocity(d)),
                in_contact: self.force[a] > 0.0,
            };
        }
        Ok(())
    }

    /// The step was solved with its contact.
    fn begin_advance(&mut self) {}

    fn finish_advance(&mut self) {}

    fn advance_with(&mut self, job: &mut (dyn FnMut() + Send)) {
        job();
    }

    fn rail_velocity_under(&self, i: usize) -> f64 {
        self.solver
            .as_ref()
            .map_or(0.0, |s| self.at_wheel(i, |d| s.velocity(d)))
    }

    fn sample(&self, i: usize, c: &WheelContact, z_wheel: f64) -> ContactSample {
        let irregularity = self.surface.height(i, self.x[i]);
        ContactSample::point_spring(c, z_wheel, irregularity)
    }

    fn has_contact_geometry(&self) -> bool {
        false
    }

    fn figures(&self) -> TrackFigures {
        TrackFigures {
            nodes: self.track.n_nodes(),
            elements: self.track.n_elements(),
            sleepers: self.track.n_sleepers(),
            dofs: self.track.ndofs(),
            element_size: self.track.element_size(),
            threads: 1,
            kernel: match &self.solver {
                Some(s) => format!(
                    "newmark: α = {}, banded Cholesky of half-bandwidth {}",
                    self.alpha,
                    s.half_bandwidth()
                ),
                None => "newmark".into(),
            },
            copies: None,
        }
    }

    fn rail_extent(&self) -> (f64, f64) {
        self.track.rail_extent()
    }

    fn rail_z(&self, x: f64) -> f64 {
        let Some(s) = &self.solver else {
            return 0.0;
        };
        let (e, xi) = self.track.locate(x);
        (1.0 - xi) * s.displacement(e) + xi * s.displacement(e + 1)
    }

    fn sleeper_spacing(&self) -> f64 {
        self.track.sleeper_spacing()
    }

    /// `½ vᵀ M v + ½ uᵀ K u − f_gᵀ u` plus the Hertz springs' energy, at the last step.
    fn energy(&self, z_body: &[f64]) -> Option<f64> {
        let s = self.solver.as_ref()?;
        let contact: f64 = z_body
            .iter()
            .enumerate()
            .map(|(i, &z)| {
                let rail = self.at_wheel(i, |d| s.displacement(d));
                self.hertz
                    .energy(self.surface.point_penetration(i, self.x[i], rail, z))
            })
            .sum();
        Some(s.energy() + contact)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::TrackConfig;

    /// The real track, undamped (pads, ballast and rail): released from the static deflection
    /// of a point load, the average-acceleration rule keeps `½ vᵀMv + ½ uᵀKu` to round-off at
    /// a step 26× the explicit limit (measured 3.3e-11 of it over 2000 steps, round-off
    /// accumulated over 22 k DOFs and the steps), and HHT α = −0.1 dissipates it (the released
    /// point load excites the whole mesh). The ordering is banded with half-bandwidth 4.
    #[test]
    fn the_undamped_track_keeps_its_energy_to_round_off() {
        let mut cfg = TrackConfig::default();
        cfg.support.bays = 6;
        cfg.support.pad_damping = 0.0;
        cfg.support.ballast_damping = 0.0;
        cfg.rail.mass_damping = 0.0;
        let track = BeamTrack::new(&cfg).expect("valid track");
        let n = track.ndofs();
        let mut f = vec![0.0; n];
        let mid = track.n_nodes() / 2;
        f[mid] = -1e5;
        let u0 = track.static_solve(&f).unwrap();
        let order = track.banded_ordering();
        let mut nm = Newmark::new(&track, &order, 20e-6, 0.0).unwrap();
        assert_eq!(nm.half_bandwidth(), 4);
        // Released: no force.
        nm.set_state(&u0, &vec![0.0; n], &vec![0.0; n]);
        let e0 = nm.energy();
        let mut worst: f64 = 0.0;
        for _ in 0..2000 {
            nm.begin_step();
            nm.finish_step([]);
            worst = worst.max((nm.energy() - e0).abs());
        }
        assert!(worst < 1e-10 * e0, "drift {worst:e} of {e0:e}");
        // It moved: the energy went between strain and motion.
        let kinetic = e0
            - 0.5 * {
                let mut ku = vec![0.0; n];
                track.internal_force_into(
                    &(0..n).map(|d| nm.displacement(d)).collect::<Vec<_>>(),
                    &vec![0.0; n],
                    &mut ku,
                );
                (0..n).map(|d| ku[d] * nm.displacement(d)).sum::<f64>()
            };
        assert!(kinetic > 1e-3 * e0, "kinetic {kinetic:e} of {e0:e}");
        let mut hht = Newmark::new(&track, &order, 20e-6, -0.1).unwrap();
        hht.set_state(&u0, &vec![0.0; n], &vec![0.0; n]);
        for _ in 0..2000 {
            hht.begin_step();
            hht.finish_step([]);
        }
        assert!(
            hht.energy() < (1.0 - 1e-4) * e0,
            "HHT kept {:e} of {e0:e}",
            hht.energy()
        );
    }
}
