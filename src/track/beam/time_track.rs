//! The beam track behind the time-stepping seam: the contact-point interface, with the Hertz
//! spring between the vehicle's rigid wheel and the rail solved here, on the threaded explicit
//! solver of [`super::explicit`].

use super::explicit::{BeamExplicit, ThreadLayout};
use super::point_contact::static_start;
use super::BeamTrack;
use crate::config::{RunConfig, MAX_WHEELS};
use crate::contact::{Hertz, Surface};
use crate::integrate::SecondOrderSystem;
use crate::track::time::{ContactSample, TimeTrack, TrackInterface, WheelContact, WheelStart};
use crate::track::{TrackError, TrackFigures};

/// Factor on the static wheel load at which the contact stiffness enters the stable-step bound:
/// the Hertz spring stiffens as F^{1/3}, so 4× the static load covers dynamic peaks with a
/// 1.59× stiffer spring.
pub(super) const CONTACT_LOAD_MARGIN: f64 = 4.0;

/// The beam track in the time domain.
pub struct BeamTimeTrack {
    /// The model until [`TimeTrack::start`] hands it to the solver.
    track: Option<BeamTrack>,
    solver: Option<BeamExplicit>,
    layout: ThreadLayout,
    threads: usize,
    gravity: f64,
    hertz: Hertz,
    /// The irregularity term (built at the start, when the wheels' positions are known).
    surface: Surface,
    excitation: Vec<crate::config::excitation::Excitation>,
    excitation_context: crate::config::excitation::ExcitationContext,
    /// Contact patch length [m] (0: point contact).
    patch: f64,
    element_size: f64,
    sleeper_spacing: f64,
    /// Contact weights of each wheel at the current step.
    weights: Vec<Vec<(usize, f64)>>,
    /// Each wheel's position at the current step [m].
    x: [f64; MAX_WHEELS],
}

impl BeamTimeTrack {
    /// The beam track of a validated configuration.
    pub fn new(cfg: &RunConfig) -> Result<Self, TrackError> {
        Ok(Self {
            track: Some(BeamTrack::from_run_config(cfg)?),
            solver: None,
            layout: ThreadLayout::default(),
            threads: cfg.integration.threads,
            gravity: cfg.gravity(),
            hertz: Hertz {
                constant: cfg.contact.hertz_constant,
            },
            surface: Surface::smooth(),
            excitation: cfg.excitation.clone(),
            excitation_context: cfg.excitation_context(),
            patch: cfg.contact.patch_length,
            element_size: cfg.track.mesh.element_size,
            sleeper_spacing: cfg.track.support.sleeper_spacing,
            weights: (0..MAX_WHEELS).map(|_| Vec::with_capacity(256)).collect(),
            x: [0.0; MAX_WHEELS],
        })
    }

    /// Lays the rail ranges out on threads and CPUs (before [`TimeTrack::start`]).
    pub fn set_thread_layout(&mut self, layout: ThreadLayout) {
        self.layout = layout;
    }

    /// The explicit solver (after [`TimeTrack::start`]).
    pub fn solver(&self) -> Option<&BeamExplicit> {
        self.solver.as_ref()
    }

    /// The model, before or after the start.
    fn model(&self) -> Option<&BeamTrack> {
        self.track
            .as_ref()
            .or_else(|| self.solver.as_ref().map(|s| s.track()))
    }
}

impl TimeTrack for BeamTimeTrack {
    fn interface(&self) -> TrackInterface {
        TrackInterface::ContactPoint
    }

    fn model_id(&self) -> String {
        format!(
            "railvib {} beam h={:e}",
            env!("CARGO_PKG_VERSION"),
            self.element_size
        )
    }

    fn set_thread_layout(&mut self, layout: ThreadLayout) {
        BeamTimeTrack::set_thread_layout(self, layout);
    }

    fn prepare(&mut self, _wheels: &[WheelStart]) -> Result<(), TrackError> {
        Ok(())
    }

    /// Weyl's bound on the coupled system: max(track, vehicle) + contact.
    fn coupled_eigenvalue_bound(&self, wheels: &[WheelStart], vehicle: f64) -> f64 {
        let Some(track) = self.model() else {
            return f64::INFINITY;
        };
        let m_rail = (0..track.n_nodes())
            .map(|i| track.lumped_mass()[i])
            .fold(f64::INFINITY, f64::min);
        let mut lambda_contact: f64 = 0.0;
        for w in wheels {
            let load = w.static_load.max(0.0) * CONTACT_LOAD_MARGIN;
            let k = self.hertz.stiffness(self.hertz.penetration(load.max(1.0)));
            let mw = w.interface_mass;
            let cross = k / (m_rail * mw).sqrt();
            lambda_contact = lambda_contact.max((k / m_rail + cross).max(k / mw + cross));
        }
        track.max_eigenvalue_bound().max(vehicle) + lambda_contact
    }

    /// Static equilibrium: gravity on the track plus the static wheel loads.
    fn start(
        &mut self,
        wheels: &[WheelStart],
        dt: f64,
        _speed: f64,
        static_z: &mut [f64],
    ) -> Result<(), TrackError> {
        let Some(track) = self.track.take() else {
            return Ok(());
        };
        let (u, surface) = static_start(
            &track,
            self.gravity,
            self.patch,
            &self.hertz,
            &self.excitation,
            &self.excitation_context,
            wheels,
            static_z,
        )?;
        self.surface = surface;
        let v = vec![0.0; u.len()];
        for (i, w) in wheels.iter().enumerate() {
            // The contact of the start, until the first step's (for the energy audit).
            track.contact_weights_into(w.x, self.patch, &mut self.weights[i]);
            self.x[i] = w.x;
        }
        let mut solver =
            BeamExplicit::with_layout(track, dt, self.threads, self.gravity, self.layout);
        solver.set_state(&u, &v);
        self.solver = Some(solver);
        Ok(())
    }

    #[inline]
    fn contact(&mut self, x: &[f64], z: &[f64], out: &mut [WheelContact]) -> Result<(), String> {
        let Some(solver) = self.solver.as_mut() else {
            return Err("the beam track stepped before its start".into());
        };
        for i in 0..x.len() {
            let weights = &mut self.weights[i];
            solver
                .track()
                .contact_weights_into(x[i], self.patch, weights);
            let rail = solver.rail_point_weighted(weights);
            self.x[i] = x[i];
            let force = self
                .hertz
                .force(self.surface.point_penetration(i, x[i], rail.z, z[i]));
            solver.add_weighted_load(weights, -force);
            out[i] = WheelContact {
                force,
                z_rail: rail.z,
                vz_rail: rail.vz,
                in_contact: force > 0.0,
            };
        }
        Ok(())
    }

    #[inline]
    fn begin_advance(&mut self) {
        if let Some(solver) = self.solver.as_mut() {
            solver.begin_advance();
        }
    }

    #[inline]
    fn finish_advance(&mut self) {
        if let Some(solver) = self.solver.as_mut() {
            solver.finish_advance();
        }
    }

    fn advance_with(&mut self, job: &mut (dyn FnMut() + Send)) {
        match self.solver.as_mut() {
            Some(solver) => solver.advance_with(job),
            None => job(),
        }
    }

    #[inline]
    fn rail_velocity_under(&self, i: usize) -> f64 {
        self.solver
            .as_ref()
            .map_or(0.0, |s| s.rail_point_weighted(&self.weights[i]).vz)
    }

    /// The interface force is the Hertz force; the penetration the spring's compression. The
    /// point spring (F = C_H δ^{3/2}) has no contact geometry and no friction: NaN.
    #[inline]
    fn sample(&self, i: usize, c: &WheelContact, z_wheel: f64) -> ContactSample {
        let irregularity = self.surface.height(i, self.x[i]);
        ContactSample::point_spring(c, z_wheel, irregularity)
    }

    fn has_contact_geometry(&self) -> bool {
        false
    }

    fn figures(&self) -> TrackFigures {
        match &self.solver {
            Some(s) => {
                let t = s.track();
                TrackFigures {
                    nodes: t.n_nodes(),
                    elements: t.n_elements(),
                    sleepers: t.n_sleepers(),
                    dofs: t.ndofs(),
                    element_size: t.element_size(),
                    threads: s.threads(),
                    kernel: s.kernel_isa().into(),
                    copies: None,
                }
            }
            None => TrackFigures::default(),
        }
    }

    fn rail_extent(&self) -> (f64, f64) {
        self.solver
            .as_ref()
            .map_or((0.0, 0.0), |s| s.track().rail_extent())
    }

    fn rail_z(&self, x: f64) -> f64 {
        self.solver.as_ref().map_or(0.0, |s| s.rail_point(x).z)
    }

    fn sleeper_spacing(&self) -> f64 {
        self.sleeper_spacing
    }

    /// ½ v_{n+½}ᵀ M v_{n+½} + ½ uᵀ K u − f_gᵀ u + Σ Hertz energy, at the rail state after the
    /// last advance.
    fn energy(&self, z_body: &[f64]) -> Option<f64> {
        let solver = self.solver.as_ref()?;
        let track = solver.track();
        let n = track.ndofs();
        let (mut u, mut v) = (vec![0.0; n], vec![0.0; n]);
        solver.state_into(&mut u, &mut v);
        let mut ku = vec![0.0; n];
        track.internal_force_into(&u, &vec![0.0; n], &mut ku);
        let fg = track.gravity_load(self.gravity);
        let strain: f64 = 0.5 * u.iter().zip(&ku).map(|(a, b)| a * b).sum::<f64>();
        let gravity: f64 = fg.iter().zip(&u).map(|(f, a)| f * a).sum();
        let contact: f64 = z_body
            .iter()
            .enumerate()
            .map(|(i, &z)| {
                let rail = solver.rail_point_weighted(&self.weights[i]);
                self.hertz
                    .energy(self.surface.point_penetration(i, self.x[i], rail.z, z))
            })
            .sum();
        Some(solver.kinetic_energy() + strain - gravity + contact)
    }
}
