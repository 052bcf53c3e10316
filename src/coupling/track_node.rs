//! The track side of the step protocol: owns the track model, its explicit solver and the
//! contact law, answers the handshake with the static equilibrium, and turns each
//! [`WheelState`] into an [`InterfaceForce`].

use super::messages::{
    field_text, text_field, Control, InterfaceForce, InterfaceKind, TrackWelcome, VehicleHello,
    WaitCode, WheelState, MAX_WHEELS, PROTOCOL_VERSION,
};
use crate::config::RunConfig;
use crate::contact::Hertz;
use crate::error::{CouplingError, RunError};
use crate::integrate::stability::{choose_step, critical_step};
use crate::track::beam::explicit::BeamExplicit;
use crate::track::beam::BeamTrack;
use crate::track::SecondOrderSystem;

/// Factor on the static wheel load at which the contact stiffness enters the stable-step bound:
/// the Hertz spring stiffens as F^{1/3}, so 4× the static load covers dynamic peaks with a
/// 1.59× stiffer spring.
const CONTACT_LOAD_MARGIN: f64 = 4.0;

/// Track process state.
pub struct TrackNode {
    cfg: RunConfig,
    track: Option<BeamTrack>,
    solver: Option<BeamExplicit>,
    hertz: Hertz,
    n_wheels: usize,
    step: u64,
    n_steps: u64,
    dt: f64,
    dt_limit: f64,
    gravity: f64,
    /// Rail velocity under each wheel at n − ½, for the rail acceleration.
    vz_before: [f64; MAX_WHEELS],
    rail_acc: [f64; MAX_WHEELS],
    /// Contact patch length [m] (0: point contact).
    patch: f64,
    /// Contact weights of each wheel at the current step.
    weights: Vec<Vec<(usize, f64)>>,
    /// Static wheel loads from the handshake [N].
    static_load: [f64; MAX_WHEELS],
    /// The vehicle's model identity from the handshake.
    vehicle_model: String,
}

impl TrackNode {
    /// Refuses track models without time-domain stepping (the plane model, until its rolling
    /// dynamics land).
    pub fn check_model(cfg: &RunConfig) -> Result<(), crate::error::ConfigError> {
        if cfg.track.model == crate::config::TrackModelKind::Beam {
            return Ok(());
        }
        Err(crate::error::ConfigError::range(
            "track.model",
            "\"plane\"",
            "\"beam\" for time-domain runs (the plane model's rolling dynamics are not \
             available yet; use `railvib mesh` or `railvib receptance` with it)",
        ))
    }

    /// Builds the track of a validated configuration.
    pub fn new(cfg: &RunConfig) -> Result<Self, RunError> {
        Self::check_model(cfg)?;
        let track = BeamTrack::from_run_config(cfg)?;
        let gravity = cfg.gravity();
        Ok(Self {
            cfg: cfg.clone(),
            track: Some(track),
            solver: None,
            hertz: Hertz {
                constant: cfg.contact.hertz_constant,
            },
            n_wheels: 0,
            step: 0,
            n_steps: 0,
            dt: 0.0,
            dt_limit: 0.0,
            gravity,
            vz_before: [0.0; MAX_WHEELS],
            rail_acc: [0.0; MAX_WHEELS],
            patch: cfg.contact.patch_length,
            weights: (0..MAX_WHEELS).map(|_| Vec::with_capacity(256)).collect(),
            static_load: [0.0; MAX_WHEELS],
            vehicle_model: String::new(),
        })
    }

    /// Model identity sent in the handshake.
    pub fn model_id(&self) -> String {
        format!(
            "railvib {} beam h={:e}",
            env!("CARGO_PKG_VERSION"),
            self.cfg.track.mesh.element_size
        )
    }

    /// Answers the vehicle's handshake: checks compatibility, chooses Δt (the stable limit of
    /// track + contact + vehicle, or the configured step checked against it), solves the static
    /// equilibrium under the vehicle's static loads, and returns the welcome. On refusal the
    /// welcome carries the reason and an error is returned as well.
    pub fn accept(&mut self, hello: &VehicleHello) -> Result<TrackWelcome, RunError> {
        // Starts as a refusal without reason; filled in and accepted at the end.
        let mut welcome = self.refusal(hello, "");
        let refuse = |w: &mut TrackWelcome, why: String| {
            w.reason = text_field(&why);
            CouplingError::Handshake(why)
        };
        if hello.protocol_version != PROTOCOL_VERSION {
            return Err(refuse(
                &mut welcome,
                format!(
                    "protocol version {} (track speaks {PROTOCOL_VERSION})",
                    hello.protocol_version
                ),
            )
            .into());
        }
        if hello.wheel_state_size as usize != std::mem::size_of::<WheelState>() {
            return Err(refuse(
                &mut welcome,
                format!(
                    "WheelState is {} bytes on the vehicle, {} on the track",
                    hello.wheel_state_size,
                    std::mem::size_of::<WheelState>()
                ),
            )
            .into());
        }
        let sizes = [
            (
                "InterfaceForce",
                hello.interface_force_size,
                std::mem::size_of::<InterfaceForce>(),
            ),
            (
                "Control",
                hello.control_size,
                std::mem::size_of::<Control>(),
            ),
        ];
        for (name, theirs, ours) in sizes {
            if theirs as usize != ours {
                return Err(refuse(
                    &mut welcome,
                    format!("{name} is {theirs} bytes on the vehicle, {ours} on the track"),
                )
                .into());
            }
        }
        if hello.interface_kind != InterfaceKind::ContactPoint as u32 {
            return Err(refuse(
                &mut welcome,
                format!(
                    "interface kind {} (the beam track needs {} = contact point)",
                    hello.interface_kind,
                    InterfaceKind::ContactPoint as u32
                ),
            )
            .into());
        }
        let n = hello.n_wheels as usize;
        if n == 0 || n > MAX_WHEELS {
            return Err(refuse(&mut welcome, format!("{n} wheels (1 ..= {MAX_WHEELS})")).into());
        }
        let track = self
            .track
            .take()
            .ok_or_else(|| CouplingError::Handshake("handshake repeated".into()))?;

        // Stable step: Weyl's bound on the coupled system, max(track, vehicle) + contact.
        let m_rail = (0..track.n_nodes())
            .map(|i| track.lumped_mass()[i])
            .fold(f64::INFINITY, f64::min);
        let mut lambda_contact: f64 = 0.0;
        for i in 0..n {
            let load = hello.static_load[i].max(0.0) * CONTACT_LOAD_MARGIN;
            let k = self.hertz.stiffness(self.hertz.penetration(load.max(1.0)));
            let mw = hello.interface_mass[i];
            let cross = k / (m_rail * mw).sqrt();
            lambda_contact = lambda_contact.max((k / m_rail + cross).max(k / mw + cross));
        }
        let lambda_vehicle = if hello.dt_limit.is_finite() && hello.dt_limit > 0.0 {
            4.0 / (hello.dt_limit * hello.dt_limit)
        } else {
            0.0
        };
        let lambda = track.max_eigenvalue_bound().max(lambda_vehicle) + lambda_contact;
        self.dt_limit = critical_step(lambda);
        self.dt = choose_step(
            self.dt_limit,
            self.cfg.integration.safety_factor,
            self.cfg.integration.time_step,
        )?;
        self.n_steps = (self.cfg.motion.end_time / self.dt).round() as u64;

        // Static equilibrium: gravity on the track plus the static wheel loads.
        let mut f = track.gravity_load(self.gravity);
        let mut weights = Vec::new();
        for i in 0..n {
            track.contact_weights_into(hello.start_x[i], self.patch, &mut weights);
            for &(node, c) in &weights {
                f[node] -= c * hello.static_load[i];
            }
        }
        let u = track.static_solve(&f)?;
        let v = vec![0.0; u.len()];
        for i in 0..n {
            track.contact_weights_into(hello.start_x[i], self.patch, &mut weights);
            let rail: f64 = weights.iter().map(|&(node, c)| c * u[node]).sum();
            welcome.static_z[i] = rail - self.hertz.penetration(hello.static_load[i]);
        }
        let mut solver =
            BeamExplicit::new(track, self.dt, self.cfg.integration.threads, self.gravity);
        solver.set_state(&u, &v);
        self.solver = Some(solver);
        self.n_wheels = n;
        self.static_load = hello.static_load;
        self.vehicle_model = field_text(&hello.model_id);
        welcome.accepted = 1;
        welcome.dt = self.dt;
        welcome.n_steps = self.n_steps;
        Ok(welcome)
    }

    /// The welcome that refuses `hello` for `reason`. The transport fills in its own wait
    /// strategy.
    pub fn refusal(&self, hello: &VehicleHello, reason: &str) -> TrackWelcome {
        TrackWelcome {
            protocol_version: PROTOCOL_VERSION,
            accepted: 0,
            n_wheels: hello.n_wheels,
            wait_strategy: WaitCode::Busy as u32,
            interface_force_size: std::mem::size_of::<InterfaceForce>() as u32,
            reserved: 0,
            dt: 0.0,
            n_steps: 0,
            static_z: [0.0; MAX_WHEELS],
            model_id: text_field(&self.model_id()),
            reason: text_field(reason),
        }
    }

    /// Wheels of the handshake.
    pub fn n_wheels(&self) -> usize {
        self.n_wheels
    }

    /// Static load of wheel `i` from the handshake [N].
    pub fn static_load(&self, i: usize) -> f64 {
        self.static_load[i]
    }

    /// The vehicle's model identity from the handshake.
    pub fn vehicle_model(&self) -> &str {
        &self.vehicle_model
    }

    /// Computes the interface forces of step n from the track state at t_n and applies them to
    /// the track for the coming advance.
    #[inline]
    pub fn contact(&mut self, ws: &WheelState) -> Result<InterfaceForce, CouplingError> {
        if ws.step != self.step {
            return Err(CouplingError::StepMismatch {
                expected: self.step,
                found: ws.step,
            });
        }
        let solver = self
            .solver
            .as_mut()
            .ok_or_else(|| CouplingError::Handshake("step before handshake".into()))?;
        let mut out = InterfaceForce {
            step: ws.step,
            time: ws.time,
            n_wheels: self.n_wheels as u32,
            ..InterfaceForce::default()
        };
        for i in 0..self.n_wheels {
            let weights = &mut self.weights[i];
            solver
                .track()
                .contact_weights_into(ws.x[i], self.patch, weights);
            let rail = solver.rail_point_weighted(weights);
            let force = self.hertz.force(rail.z - ws.z[i]);
            solver.add_weighted_load(weights, -force);
            out.force[i] = force;
            out.z_rail[i] = rail.z;
            out.vz_rail[i] = rail.vz;
            out.in_contact[i] = u32::from(force > 0.0);
            self.vz_before[i] = rail.vz;
        }
        Ok(out)
    }

    /// Advances the track to step n + 1.
    #[inline]
    pub fn advance(&mut self) {
        self.begin_advance();
        self.finish_advance();
    }

    /// Starts the advance to step n + 1 on the worker threads; the caller may do unrelated
    /// work (e.g. advance the vehicle) before [`finish_advance`](Self::finish_advance).
    #[inline]
    pub fn begin_advance(&mut self) {
        if let Some(solver) = self.solver.as_mut() {
            solver.begin_advance();
        }
    }

    /// Completes the advance to step n + 1.
    #[inline]
    pub fn finish_advance(&mut self) {
        if let Some(solver) = self.solver.as_mut() {
            solver.finish_advance();
            for i in 0..self.n_wheels {
                let vz = solver.rail_point_weighted(&self.weights[i]).vz;
                self.rail_acc[i] = (vz - self.vz_before[i]) / self.dt;
            }
            self.step += 1;
        }
    }

    /// Rail acceleration a_n = (v_{n+½} − v_{n−½})/Δt under wheel `i` at the last step [m/s²].
    pub fn rail_acceleration(&self, i: usize) -> f64 {
        self.rail_acc[i]
    }

    /// Chosen time step [s] (after the handshake).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Stable limit of the coupled system [s] (after the handshake).
    pub fn dt_limit(&self) -> f64 {
        self.dt_limit
    }

    /// Steps in the run (after the handshake).
    pub fn n_steps(&self) -> u64 {
        self.n_steps
    }

    /// Steps taken.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// The explicit solver (after the handshake).
    pub fn solver(&self) -> Option<&BeamExplicit> {
        self.solver.as_ref()
    }

    /// Contact law.
    pub fn hertz(&self) -> &Hertz {
        &self.hertz
    }
}

/// Human-readable reason of a refused welcome.
pub fn refusal_reason(w: &TrackWelcome) -> String {
    field_text(&w.reason)
}
