//! The track side of the step protocol: owns one time-stepping track (any model behind
//! [`TimeTrack`]), answers the handshake with the static equilibrium, and turns each
//! [`WheelState`] into an [`InterfaceForce`] over the sub-steps of an exchange. It branches on
//! no model.
//!
//! One exchange k of m sub-steps t_j = T_k + j·Δt:
//! ```text
//!   begin_exchange(ws_k)        contact: the track's copy of each interface body ← (z, ż) of ws_k
//!   for j in 0..m:
//!     substep_contact()         x_j, z_j predicted; F_j = interface force (applied to the track);
//!                               body: v += Δt (F_j + applied)/m_b, z += Δt v
//!     advance (the last: advance_and_deliver with answer())
//! ```

use super::exchange::{communication_step_ns, ExchangePlan};
use super::messages::{
    field_text, interface_kind_name, text_field, Control, InterfaceForce, InterfaceKind,
    TrackWelcome, VehicleHello, WaitCode, WheelState, MAX_WHEELS, PROTOCOL_VERSION,
};
use crate::config::motion::Motion;
use crate::config::{ConfigError, RunConfig};
use crate::coupling::sample::RailWindow;
use crate::coupling::CouplingError;
use crate::integrate::stability::{choose_step, critical_step};
use crate::platform::ThreadLayout;
use crate::track::{ContactSample, TimeTrack, TrackFigures, WheelContact, WheelStart};

/// Track process state.
pub struct TrackNode {
    cfg: RunConfig,
    track: Box<dyn TimeTrack>,
    /// Whether the handshake set the track up.
    started: bool,
    n_wheels: usize,
    step: u64,
    n_steps: u64,
    dt: f64,
    dt_limit: f64,
    /// The interface of each wheel at the current step.
    contacts: [WheelContact; MAX_WHEELS],
    /// Rail velocity under each wheel at n − ½, for the rail acceleration.
    vz_before: [f64; MAX_WHEELS],
    rail_acc: [f64; MAX_WHEELS],
    /// What the track reported of each wheel's contact after the last step.
    samples: [ContactSample; MAX_WHEELS],
    /// Wheel heights of the current step (for the samples).
    z_wheel: [f64; MAX_WHEELS],
    /// Static wheel loads from the handshake [N].
    static_load: [f64; MAX_WHEELS],
    /// The vehicle's model identity from the handshake.
    vehicle_model: String,
    /// `coupling.interface`.
    kind: InterfaceKind,
    /// `coupling.communication_step` [ns] (0: the solver step).
    communication_step_ns: u32,
    /// The exchange plan (after the handshake).
    plan: ExchangePlan,
    /// Exchanges completed.
    exchange: u64,
    /// Sub-step within the current exchange.
    substep: u32,
    /// The vehicle's message of the current exchange.
    ws: WheelState,
    /// The track's interface bodies: mass [kg], z [m], v [m/s] (`contact`: the predictor's
    /// copy, reset at each exchange; `axle`: the bodies themselves).
    body_mass: [f64; MAX_WHEELS],
    body_z: [f64; MAX_WHEELS],
    body_v: [f64; MAX_WHEELS],
    /// Σⱼ F(t_j) over the current exchange.
    force_sum: [f64; MAX_WHEELS],
    /// The vehicle's share of the force on each body, F_s = applied + k_b·z + c_b·ż, of the
    /// current and the previous exchange [N] (the previous `NaN` before the second exchange).
    sprung_force: [f64; MAX_WHEELS],
    sprung_force_before: [f64; MAX_WHEELS],
    /// The answer of the current exchange (complete after its last sub-step's contact).
    answer: InterfaceForce,
    /// The interface of the current sub-step, as a message pair (for observers).
    sub_ws: WheelState,
    sub_f: InterfaceForce,
}

impl TrackNode {
    /// Refuses configurations the time-domain track cannot run (see
    /// [`crate::track::check_time_config`]) and a communication step beyond what the coupling
    /// resolves for railvib's own vehicle (see
    /// [`communication_step_limit`](super::exchange::communication_step_limit)).
    pub fn check_model(cfg: &RunConfig) -> Result<(), ConfigError> {
        crate::track::check_time_config(cfg)?;
        if cfg.coupling.communication_step > 0.0 {
            let v = super::vehicle_node::build_vehicle(cfg);
            let mass: Vec<f64> = (0..v.n_wheels())
                .map(|i| v.lumped_mass()[v.wheel_dof(i)])
                .collect();
            super::exchange::check_communication_step(cfg, &mass, &v.static_wheel_loads())?;
        }
        Ok(())
    }

    /// Builds the track of a validated configuration.
    pub fn new(cfg: &RunConfig) -> Result<Self, CouplingError> {
        Self::check_model(cfg)?;
        let track = crate::track::time_track(cfg)?;
        let nan = ContactSample {
            length: f64::NAN,
            peak_pressure: f64::NAN,
            tangential_force: f64::NAN,
            ..ContactSample::default()
        };
        Ok(Self {
            cfg: cfg.clone(),
            track,
            started: false,
            n_wheels: 0,
            step: 0,
            n_steps: 0,
            dt: 0.0,
            dt_limit: 0.0,
            contacts: [WheelContact::default(); MAX_WHEELS],
            vz_before: [0.0; MAX_WHEELS],
            rail_acc: [0.0; MAX_WHEELS],
            samples: [nan; MAX_WHEELS],
            z_wheel: [0.0; MAX_WHEELS],
            static_load: [0.0; MAX_WHEELS],
            vehicle_model: String::new(),
            kind: InterfaceKind::from(cfg.coupling.interface),
            communication_step_ns: communication_step_ns(cfg),
            plan: ExchangePlan {
                dt: 0.0,
                substeps: 1,
                exchanges: 0,
            },
            exchange: 0,
            substep: 0,
            ws: WheelState::default(),
            body_mass: [0.0; MAX_WHEELS],
            body_z: [0.0; MAX_WHEELS],
            body_v: [0.0; MAX_WHEELS],
            force_sum: [0.0; MAX_WHEELS],
            sprung_force: [0.0; MAX_WHEELS],
            sprung_force_before: [f64::NAN; MAX_WHEELS],
            answer: InterfaceForce::default(),
            sub_ws: WheelState::default(),
            sub_f: InterfaceForce::default(),
        })
    }

    /// Lays the track solver's threads out on CPUs (before the handshake, which builds the
    /// solver; a model without worker threads ignores it).
    pub fn set_thread_layout(&mut self, layout: ThreadLayout) {
        self.track.set_thread_layout(layout);
    }

    /// Model identity sent in the handshake.
    pub fn model_id(&self) -> String {
        self.track.model_id()
    }

    /// The interface kind of the run (`coupling.interface`).
    pub fn interface_kind(&self) -> InterfaceKind {
        self.kind
    }

    /// Answers the vehicle's handshake: checks compatibility, chooses Δt (the stable limit of
    /// track + contact + vehicle, or the configured step checked against it), solves the static
    /// equilibrium under the vehicle's static loads, and returns the welcome. On refusal the
    /// welcome carries the reason and an error is returned as well.
    pub fn accept(&mut self, hello: &VehicleHello) -> Result<TrackWelcome, CouplingError> {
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
            ));
        }
        if hello.wheel_state_size as usize != std::mem::size_of::<WheelState>() {
            return Err(refuse(
                &mut welcome,
                format!(
                    "WheelState is {} bytes on the vehicle, {} on the track",
                    hello.wheel_state_size,
                    std::mem::size_of::<WheelState>()
                ),
            ));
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
                ));
            }
        }
        let kind = self.kind;
        if hello.interface_kind != kind as u32 {
            return Err(refuse(
                &mut welcome,
                format!(
                    "interface: vehicle `{}`, track `{}` (coupling.interface)",
                    interface_kind_name(hello.interface_kind),
                    kind.name()
                ),
            ));
        }
        if hello.communication_step_ns != self.communication_step_ns {
            let show = |ns: u32| {
                if ns == 0 {
                    "0 = solver step".to_string()
                } else {
                    format!("{:e} s", f64::from(ns) * 1e-9)
                }
            };
            return Err(refuse(
                &mut welcome,
                format!(
                    "communication step: vehicle {}, track {} (coupling.communication_step)",
                    show(hello.communication_step_ns),
                    show(self.communication_step_ns)
                ),
            ));
        }
        let n = hello.n_wheels as usize;
        if n == 0 || n > MAX_WHEELS {
            return Err(refuse(
                &mut welcome,
                format!("{n} wheels (1 ..= {MAX_WHEELS})"),
            ));
        }
        if self.started {
            return Err(CouplingError::Handshake("handshake repeated".into()));
        }
        let wheels: Vec<WheelStart> = (0..n)
            .map(|i| WheelStart {
                x: hello.start_x[i],
                static_load: hello.static_load[i],
                interface_mass: hello.interface_mass[i],
            })
            .collect();
        if let Some(why) = self.track.check_wheels(&wheels)? {
            return Err(refuse(&mut welcome, why));
        }
        self.track.prepare(&wheels)?;
        let lambda = self
            .track
            .coupled_eigenvalue_bound(&wheels, vehicle_eigenvalue(hello));
        self.dt_limit = critical_step(lambda);
        if self.communication_step_ns > 0 {
            let mass: Vec<f64> = wheels.iter().map(|w| w.interface_mass).collect();
            let load: Vec<f64> = wheels.iter().map(|w| w.static_load).collect();
            if let Err(e) = super::exchange::check_communication_step(&self.cfg, &mass, &load) {
                return Err(refuse(&mut welcome, e.to_string()));
            }
        }
        let dt = choose_step(
            self.dt_limit,
            self.cfg.integration.safety_factor,
            self.cfg.integration.time_step,
        )?;
        // The modal and Newmark schemes' own defaults: their accuracy steps, unless stability
        // asks for less.
        let own = match self.cfg.integration.scheme {
            crate::config::SchemeKind::Modal => {
                Some(crate::config::ranges::MODAL_DEFAULT_TIME_STEP)
            }
            crate::config::SchemeKind::Newmark => {
                Some(crate::config::ranges::NEWMARK_DEFAULT_TIME_STEP)
            }
            crate::config::SchemeKind::CentralDifference => None,
        };
        let dt = match own {
            Some(own) if self.cfg.integration.time_step.is_none() => dt.min(own),
            _ => dt,
        };
        self.plan = ExchangePlan::new(self.communication_step_ns, dt, self.cfg.motion.end_time);
        // What the run costs, now that its step is known: refused before any stepping or any
        // recorder reserves its buffers.
        crate::config::ranges::check_run_size(
            &self.cfg,
            self.plan.dt,
            self.plan.solver_steps(),
            n,
        )?;
        if self.plan.substeps > 1 || self.kind == InterfaceKind::Axle {
            if let Some(i) = (0..n).find(|&i| {
                let m = hello.interface_mass[i];
                !(m.is_finite() && m > 0.0)
            }) {
                return Err(refuse(
                    &mut welcome,
                    format!(
                        "wheel {i}'s interface mass is {} kg: the track integrates the interface \
                         body, so it must be positive",
                        hello.interface_mass[i]
                    ),
                ));
            }
        }
        self.dt = self.plan.dt;
        self.n_steps = self.plan.solver_steps();
        let speed = Motion::from_config(&self.cfg.motion, 0.0).velocity(0.0);
        self.track
            .start(&wheels, self.dt, speed, &mut welcome.static_z[..n])?;
        self.started = true;
        for i in 0..n {
            self.samples[i] = self.track.sample(i, &self.contacts[i], 0.0);
        }
        self.n_wheels = n;
        self.static_load = hello.static_load;
        self.vehicle_model = field_text(&hello.model_id);
        for i in 0..n {
            self.body_mass[i] = hello.interface_mass[i];
            self.body_z[i] = welcome.static_z[i];
            self.body_v[i] = 0.0;
        }
        welcome.accepted = 1;
        welcome.dt = self.dt;
        welcome.substeps = self.plan.substeps;
        welcome.n_steps = self.plan.exchanges;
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
            substeps: 0,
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

    /// Starts exchange k with the vehicle's message `ws` of T_k: checks the exchange number
    /// and, for the `contact` interface, sets the track's copy of each interface body to the
    /// vehicle's state.
    #[inline]
    pub fn begin_exchange(&mut self, ws: &WheelState) -> Result<(), CouplingError> {
        if ws.step != self.exchange {
            return Err(CouplingError::StepMismatch {
                expected: self.exchange,
                found: ws.step,
            });
        }
        if !self.started {
            return Err(CouplingError::Handshake("step before handshake".into()));
        }
        let n = self.n_wheels;
        if self.kind == InterfaceKind::Contact {
            self.body_z[..n].copy_from_slice(&ws.z[..n]);
            self.body_v[..n].copy_from_slice(&ws.vz[..n]);
        }
        for i in 0..n {
            self.sprung_force_before[i] = if ws.step == 0 {
                f64::NAN
            } else {
                self.sprung_force[i]
            };
            self.sprung_force[i] = ws.applied_force[i]
                + ws.applied_stiffness[i] * ws.z[i]
                + ws.applied_damping[i] * ws.vz[i];
        }
        self.ws = *ws;
        self.substep = 0;
        self.force_sum = [0.0; MAX_WHEELS];
        self.answer = InterfaceForce {
            step: ws.step,
            time: ws.time,
            n_wheels: n as u32,
            ..InterfaceForce::default()
        };
        self.sub_ws = WheelState {
            n_wheels: n as u32,
            ..*ws
        };
        self.sub_f = InterfaceForce {
            n_wheels: n as u32,
            ..InterfaceForce::default()
        };
        Ok(())
    }

    /// The interface of the current sub-step t_j = T_k + j·Δt: the wheels at the predicted
    /// positions, the bodies at their current heights; applies the forces to the track for the
    /// coming advance and steps the track's interface bodies (central difference, the
    /// vehicle's other forces held). After the last sub-step's call, [`answer`](Self::answer)
    /// is complete.
    #[inline]
    pub fn substep_contact(&mut self) -> Result<(), CouplingError> {
        let n = self.n_wheels;
        let j = self.substep;
        let tau = f64::from(j) * self.dt;
        let ws = &self.ws;
        let drift = (ws.speed + 0.5 * ws.acceleration * tau) * tau;
        let mut x = [0.0; MAX_WHEELS];
        for i in 0..n {
            x[i] = ws.x[i] + drift;
        }
        self.track
            .contact(&x[..n], &self.body_z[..n], &mut self.contacts[..n])
            .map_err(CouplingError::Track)?;
        let step = self.step;
        let time = ws.time + tau;
        let last = self.last_substep();
        self.sub_ws.step = step;
        self.sub_ws.time = time;
        self.sub_f.step = step;
        self.sub_f.time = time;
        for i in 0..n {
            let c = self.contacts[i];
            self.sub_ws.x[i] = x[i];
            self.sub_ws.z[i] = self.body_z[i];
            self.sub_ws.vz[i] = self.body_v[i];
            self.sub_f.force[i] = c.force;
            self.sub_f.z_rail[i] = c.z_rail;
            self.sub_f.vz_rail[i] = c.vz_rail;
            self.sub_f.in_contact[i] = u32::from(c.in_contact);
            self.vz_before[i] = c.vz_rail;
            self.z_wheel[i] = self.body_z[i];
            if j == 0 {
                self.answer.z_rail[i] = c.z_rail;
                self.answer.vz_rail[i] = c.vz_rail;
                self.answer.in_contact[i] = u32::from(c.in_contact);
            }
            self.force_sum[i] += c.force;
            let applied = self.applied_force(i, tau);
            let a = (c.force + applied) / self.body_mass[i];
            self.body_v[i] += self.dt * a;
            self.body_z[i] += self.dt * self.body_v[i];
            if last {
                let m = f64::from(self.plan.substeps);
                self.answer.force[i] = self.force_sum[i] / m;
                self.answer.force_end[i] = c.force;
                self.answer.z_body[i] = self.body_z[i];
                self.answer.vz_body[i] = self.body_v[i];
            }
        }
        Ok(())
    }

    /// The vehicle's force on body `i` at τ into the interval [N]: its own share at the
    /// body's place, −k_b·z_b − c_b·ż_b, and the vehicle's share F_s extrapolated linearly
    /// from the last two exchanges (held at the first): first order in H where F_s is held,
    /// second where it is extrapolated. Without stiffness and damping in the message (an
    /// outside vehicle that sends none) this is the message's force, held.
    #[inline]
    fn applied_force(&self, i: usize, tau: f64) -> f64 {
        let (k, c) = (self.ws.applied_stiffness[i], self.ws.applied_damping[i]);
        let now = self.sprung_force[i];
        let before = self.sprung_force_before[i];
        let h = self.communication_step();
        let sprung = if before.is_nan() {
            now
        } else {
            now + (now - before) * (tau / h)
        };
        sprung - k * self.body_z[i] - c * self.body_v[i]
    }

    /// True when the current sub-step is the last of its exchange.
    #[inline]
    pub fn last_substep(&self) -> bool {
        self.substep + 1 >= self.plan.substeps
    }

    /// The answer of the current exchange (complete after the last sub-step's
    /// [`substep_contact`](Self::substep_contact)).
    #[inline]
    pub fn answer(&self) -> &InterfaceForce {
        &self.answer
    }

    /// The interface of the last sub-step as a message pair: the wheels (solver step number,
    /// time, positions, body heights and velocities used) and the forces and rail under them.
    #[inline]
    pub fn substep_view(&self) -> (&WheelState, &InterfaceForce) {
        (&self.sub_ws, &self.sub_f)
    }

    /// Advances the track to step n + 1.
    #[inline]
    pub fn advance(&mut self) {
        self.begin_advance();
        self.finish_advance();
    }

    /// Starts the advance to step n + 1 (on the track solver's worker threads where it has
    /// them); the caller may do unrelated work (e.g. advance the vehicle, or send it the
    /// force) before [`finish_advance`](Self::finish_advance). A model that steps as a whole
    /// does its step in `finish_advance`, so that work comes before its step.
    #[inline]
    pub fn begin_advance(&mut self) {
        self.track.begin_advance();
    }

    /// Advances the track to step n + 1 with `job` run at the start of the step, on a worker
    /// thread of the track solver where it has one, otherwise on the calling thread before the
    /// step.
    pub fn advance_with(&mut self, job: &mut (dyn FnMut() + Send)) {
        self.track.advance_with(job);
        self.complete();
    }

    /// Completes the advance to step n + 1.
    #[inline]
    pub fn finish_advance(&mut self) {
        self.track.finish_advance();
        self.complete();
    }

    /// After the step: the rail accelerations and the contact samples.
    #[inline]
    fn complete(&mut self) {
        for i in 0..self.n_wheels {
            let vz = self.track.rail_velocity_under(i);
            self.rail_acc[i] = (vz - self.vz_before[i]) / self.dt;
            self.samples[i] = self.track.sample(i, &self.contacts[i], self.z_wheel[i]);
        }
        self.step += 1;
        self.substep += 1;
        if self.substep >= self.plan.substeps {
            self.substep = 0;
            self.exchange += 1;
        }
    }

    /// What the track reported of each wheel's contact after the last step (one per wheel of
    /// the handshake).
    pub fn samples(&self) -> &[ContactSample] {
        &self.samples[..self.n_wheels]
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

    /// Solver steps in the run (after the handshake): exchanges × sub-steps.
    pub fn n_steps(&self) -> u64 {
        self.n_steps
    }

    /// Solver steps taken.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// The exchange plan (after the handshake).
    pub fn plan(&self) -> ExchangePlan {
        self.plan
    }

    /// Exchanges in the run (after the handshake).
    pub fn n_exchanges(&self) -> u64 {
        self.plan.exchanges
    }

    /// Exchanges completed.
    pub fn exchanges_done(&self) -> u64 {
        self.exchange
    }

    /// Track solver steps per exchange.
    pub fn substeps(&self) -> u32 {
        self.plan.substeps
    }

    /// The communication step H [s] (after the handshake; the solver step when it is 0 in
    /// the config).
    pub fn communication_step(&self) -> f64 {
        self.plan.communication_step()
    }

    /// Mechanical energy of the track, its contacts and, under the `axle` interface, the
    /// interface bodies it carries [J] (see [`TimeTrack::energy`]; `None` where the model does
    /// not report it). With the rail after the last advance and the bodies where they were
    /// used in the last sub-step's contact.
    pub fn energy(&self) -> Option<f64> {
        let n = self.n_wheels;
        let e = self.track.energy(&self.body_z[..n])?;
        if self.kind != InterfaceKind::Axle {
            return Some(e);
        }
        let bodies: f64 = (0..n)
            .map(|i| 0.5 * self.body_mass[i] * self.body_v[i] * self.body_v[i])
            .sum();
        Some(e + bodies)
    }

    /// Adds `dv` [m/s] to the vertical velocity of the interface bodies the track carries
    /// (`axle` interface; after the handshake, before the first exchange): a drop test.
    /// Returns false under `contact`, where the vehicle carries them
    /// ([`VehicleNode::kick`](super::VehicleNode::kick)).
    pub fn kick(&mut self, dv: f64) -> bool {
        if self.kind != InterfaceKind::Axle {
            return false;
        }
        for v in &mut self.body_v[..self.n_wheels] {
            *v += dv;
        }
        true
    }

    /// The track model.
    pub fn model(&self) -> &dyn TimeTrack {
        self.track.as_ref()
    }

    /// Whether the samples carry contact geometry (contact length, pressure, friction).
    pub fn has_contact_geometry(&self) -> bool {
        self.track.has_contact_geometry()
    }

    /// Contact length of wheel `i` at the last step [m] (NaN without contact geometry).
    pub fn contact_length(&self, i: usize) -> f64 {
        self.samples[i].length
    }

    /// Peak contact pressure of wheel `i` at the last step [Pa] (NaN without contact
    /// geometry).
    pub fn peak_pressure(&self, i: usize) -> f64 {
        self.samples[i].peak_pressure
    }

    /// Tangential contact force wheel `i` exerts on the rail along +x at the last step [N]
    /// (NaN for a frictionless contact).
    pub fn tangential_force(&self, i: usize) -> f64 {
        self.samples[i].tangential_force
    }

    /// Size figures of the track model (after the handshake).
    pub fn figures(&self) -> TrackFigures {
        self.track.figures()
    }

    /// Sleeper spacing [m].
    pub fn sleeper_spacing(&self) -> f64 {
        self.track.sleeper_spacing()
    }

    /// Span of the rail that [`rail_z`](Self::rail_z) describes [m].
    pub fn rail_extent(&self) -> (f64, f64) {
        self.track.rail_extent()
    }

    /// Rail (running-surface) displacement at `x` [m].
    pub fn rail_z(&self, x: f64) -> f64 {
        self.track.rail_z(x)
    }

    /// Appends the rail (running-surface) displacement [m] at every point of `window` to
    /// `out`: the rail profile the node hands to telemetry.
    pub fn rail_profile_into(&self, window: &RailWindow, out: &mut Vec<f64>) {
        out.extend((0..window.points).map(|k| self.track.rail_z(window.x(k))));
    }
}

/// The largest eigenvalue bound 4/Δt² [1/s²] of the vehicle alone from its stable step in the
/// handshake (0 if it has none).
fn vehicle_eigenvalue(hello: &VehicleHello) -> f64 {
    if hello.dt_limit.is_finite() && hello.dt_limit > 0.0 {
        4.0 / (hello.dt_limit * hello.dt_limit)
    } else {
        0.0
    }
}

/// Human-readable reason of a refused welcome.
pub fn refusal_reason(w: &TrackWelcome) -> String {
    field_text(&w.reason)
}
