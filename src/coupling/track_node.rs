//! The track side of the step protocol: owns the track model, its explicit solver and the
//! contact law, answers the handshake with the static equilibrium, and turns each
//! [`WheelState`] into an [`InterfaceForce`].

use super::messages::{
    field_text, text_field, Control, InterfaceForce, InterfaceKind, TrackWelcome, VehicleHello,
    WaitCode, WheelState, MAX_WHEELS, PROTOCOL_VERSION,
};
use crate::config::RunConfig;
use crate::config::TrackModelKind;
use crate::contact::Hertz;
use crate::coupling::CouplingError;
use crate::integrate::stability::{choose_step, critical_step};
use crate::integrate::SecondOrderSystem;
use crate::track::beam::explicit::{BeamExplicit, ThreadLayout};
use crate::track::beam::BeamTrack;
use crate::track::plane::rolling::PlaneRolling;
use crate::track::TrackFigures;

/// Factor on the static wheel load at which the contact stiffness enters the stable-step bound:
/// the Hertz spring stiffens as F^{1/3}, so 4× the static load covers dynamic peaks with a
/// 1.59× stiffer spring.
const CONTACT_LOAD_MARGIN: f64 = 4.0;

/// Track process state.
pub struct TrackNode {
    cfg: RunConfig,
    /// Thread layout of the beam solver, built at the handshake.
    layout: ThreadLayout,
    track: Option<BeamTrack>,
    solver: Option<BeamExplicit>,
    /// The plane model (built at the handshake, which fixes the wheels' start).
    plane: Option<PlaneRolling>,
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
    /// Refuses configurations the time-domain track cannot run: a plane model whose fine
    /// middle part does not cover the wheels' path, or with gravity (its static start has no
    /// body weights yet).
    pub fn check_model(cfg: &RunConfig) -> Result<(), crate::config::ConfigError> {
        if cfg.track.model == TrackModelKind::Beam {
            return Ok(());
        }
        if cfg.integration.gravity {
            return Err(crate::config::ConfigError::range(
                "integration.gravity",
                "true",
                "false with track.model = \"plane\" (the plane model's static start carries \
                 the dead loads only)",
            ));
        }
        let ((m0, m1), _) = crate::track::plane::track::middle_layout(cfg);
        let (p0, p1) = crate::track::plane::track::wheel_path(cfg);
        if p0 - 0.05 < m0 || p1 + 0.05 > m1 {
            return Err(crate::config::ConfigError::range(
                "track.plane.middle_placement",
                format!("{:?}", cfg.track.plane.middle_placement),
                format!(
                    "\"path\": the wheels travel over x ∈ [{p0:.3}, {p1:.3}] m, the fine middle \
                     part covers only x ∈ [{m0:.3}, {m1:.3}] m"
                ),
            ));
        }
        Ok(())
    }

    /// Builds the track of a validated configuration.
    pub fn new(cfg: &RunConfig) -> Result<Self, CouplingError> {
        Self::check_model(cfg)?;
        let track = match cfg.track.model {
            TrackModelKind::Beam => Some(BeamTrack::from_run_config(cfg)?),
            TrackModelKind::Plane => None,
        };
        let gravity = cfg.gravity();
        Ok(Self {
            cfg: cfg.clone(),
            layout: ThreadLayout::default(),
            track,
            solver: None,
            plane: None,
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

    /// Lays the beam solver's rail ranges out on threads and CPUs (before the handshake, which
    /// builds the solver; the plane track ignores it).
    pub fn set_thread_layout(&mut self, layout: ThreadLayout) {
        self.layout = layout;
    }

    /// Model identity sent in the handshake.
    pub fn model_id(&self) -> String {
        match self.cfg.track.model {
            TrackModelKind::Beam => format!(
                "railvib {} beam h={:e}",
                env!("CARGO_PKG_VERSION"),
                self.cfg.track.mesh.element_size
            ),
            TrackModelKind::Plane => format!(
                "railvib {} plane h={:e}",
                env!("CARGO_PKG_VERSION"),
                self.cfg.track.plane.contact_element_size
            ),
        }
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
        let (kind, what) = match self.cfg.track.model {
            TrackModelKind::Beam => (
                InterfaceKind::ContactPoint,
                "the beam track needs the contact point",
            ),
            TrackModelKind::Plane => (
                InterfaceKind::Axle,
                "the plane track needs the axle: the deformable wheel lives in the track process",
            ),
        };
        if hello.interface_kind != kind as u32 {
            return Err(refuse(
                &mut welcome,
                format!(
                    "interface kind {} ({what}, kind {})",
                    hello.interface_kind, kind as u32
                ),
            )
            .into());
        }
        let n = hello.n_wheels as usize;
        if n == 0 || n > MAX_WHEELS {
            return Err(refuse(&mut welcome, format!("{n} wheels (1 ..= {MAX_WHEELS})")).into());
        }
        if self.cfg.track.model == TrackModelKind::Plane {
            return self.accept_plane(hello, welcome);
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
        let lambda_vehicle = vehicle_eigenvalue(hello);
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
        let mut solver = BeamExplicit::with_layout(
            track,
            self.dt,
            self.cfg.integration.threads,
            self.gravity,
            self.layout,
        );
        solver.set_state(&u, &v);
        self.solver = Some(solver);
        Ok(self.accepted(hello, welcome))
    }

    /// The plane model's part of [`accept`](Self::accept): the axle interface, the wheels in
    /// static contact at their start, Δt from the mesh.
    fn accept_plane(
        &mut self,
        hello: &VehicleHello,
        mut welcome: TrackWelcome,
    ) -> Result<TrackWelcome, CouplingError> {
        let refuse = |w: &mut TrackWelcome, why: String| {
            w.reason = text_field(&why);
            CouplingError::Handshake(why)
        };
        let n = hello.n_wheels as usize;
        if self.plane.is_some() {
            return Err(CouplingError::Handshake("handshake repeated".into()).into());
        }
        let axle = crate::track::plane::rolling::axle_body_mass(&self.cfg)?;
        for i in 0..n {
            let m = hello.interface_mass[i];
            if (m - axle).abs() > 1e-9 * axle {
                return Err(refuse(
                    &mut welcome,
                    format!(
                        "wheel {i}'s axle body is {m} kg; the plane track needs {axle} kg \
                         (track.plane.wheel.axle_mass plus the disc's mass on the axle circle)"
                    ),
                )
                .into());
            }
        }
        let mut plane = PlaneRolling::new(
            &self.cfg,
            &hello.start_x[..n],
            &hello.static_load[..n],
            self.cfg.integration.threads,
        )?;
        let lambda_vehicle = vehicle_eigenvalue(hello);
        let lambda_track = 4.0 / (plane.stable_dt() * plane.stable_dt());
        self.dt_limit = critical_step(lambda_track.max(lambda_vehicle));
        self.dt = choose_step(
            self.dt_limit,
            self.cfg.integration.safety_factor,
            self.cfg.integration.time_step,
        )?;
        self.n_steps = (self.cfg.motion.end_time / self.dt).round() as u64;
        plane.set_dt(self.dt);
        let v0 = crate::config::motion::Motion::from_config(&self.cfg.motion, 0.0).velocity(0.0);
        if v0 != 0.0 {
            plane.set_rolling_speed(v0);
        }
        for i in 0..n {
            welcome.static_z[i] = -plane.static_approach(i);
        }
        self.plane = Some(plane);
        Ok(self.accepted(hello, welcome))
    }

    /// Takes the vehicle's wheels, loads and identity from `hello` and fills the accepting
    /// welcome with Δt and the step count (both models, after their set-up).
    fn accepted(&mut self, hello: &VehicleHello, mut welcome: TrackWelcome) -> TrackWelcome {
        self.n_wheels = hello.n_wheels as usize;
        self.static_load = hello.static_load;
        self.vehicle_model = field_text(&hello.model_id);
        welcome.accepted = 1;
        welcome.dt = self.dt;
        welcome.n_steps = self.n_steps;
        welcome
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
        let mut out = InterfaceForce {
            step: ws.step,
            time: ws.time,
            n_wheels: self.n_wheels as u32,
            ..InterfaceForce::default()
        };
        if let Some(plane) = self.plane.as_mut() {
            if let Some(e) = plane.take_error() {
                return Err(CouplingError::Track(e));
            }
            let n = self.n_wheels;
            plane.forces(&ws.x[..n], &ws.z[..n]);
            for i in 0..n {
                let (z, vz) = plane.rail_point(ws.x[i]);
                out.force[i] = plane.axle_force(i);
                out.z_rail[i] = z;
                out.vz_rail[i] = vz;
                out.in_contact[i] = u32::from(plane.contact_state(i).nodes > 0);
                self.vz_before[i] = vz;
            }
            return Ok(out);
        }
        let solver = self
            .solver
            .as_mut()
            .ok_or_else(|| CouplingError::Handshake("step before handshake".into()))?;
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

    /// Starts the advance to step n + 1 on the beam solver's worker threads; the caller may do
    /// unrelated work (e.g. advance the vehicle, or send it the force) before
    /// [`finish_advance`](Self::finish_advance). The plane track does its whole step in
    /// `finish_advance`, so that work comes before the plane's step there too.
    #[inline]
    pub fn begin_advance(&mut self) {
        if let Some(solver) = self.solver.as_mut() {
            solver.begin_advance();
        }
    }

    /// Advances the track to step n + 1 with `job` run at the start of the step, on the beam
    /// solver's last rail worker thread if it has workers (see
    /// [`BeamExplicit::advance_with`]), otherwise on the calling thread before the step.
    pub fn advance_with(&mut self, job: &mut (dyn FnMut() + Send)) {
        match self.solver.as_mut() {
            Some(solver) => solver.advance_with(job),
            None => job(),
        }
        self.complete();
    }

    /// Completes the advance to step n + 1.
    #[inline]
    pub fn finish_advance(&mut self) {
        if let Some(solver) = self.solver.as_mut() {
            solver.finish_advance();
        }
        self.complete();
    }

    /// The plane track's step, and the rail accelerations after either track's step.
    #[inline]
    fn complete(&mut self) {
        if let Some(plane) = self.plane.as_mut() {
            plane.advance();
        }
        if let Some(solver) = self.solver.as_mut() {
            for i in 0..self.n_wheels {
                let vz = solver.rail_point_weighted(&self.weights[i]).vz;
                self.rail_acc[i] = (vz - self.vz_before[i]) / self.dt;
            }
            self.step += 1;
        }
        if let Some(plane) = self.plane.as_ref() {
            for i in 0..self.n_wheels {
                let vz = plane.rail_point(plane.axle_x(i)).1;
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

    /// The plane model (after the handshake of a plane run).
    pub fn plane(&self) -> Option<&PlaneRolling> {
        self.plane.as_ref()
    }

    /// The wheel-rail contact force of wheel `i` at the last step [N]: the interface force
    /// of the beam track, the sum of the nodal contact forces of the plane track (there the
    /// interface force acts on the axle and includes the disc's inertia).
    pub fn contact_force(&self, i: usize, f: &InterfaceForce) -> f64 {
        match &self.plane {
            Some(p) => p.contact_state(i).normal,
            None => f.force[i],
        }
    }

    /// Penetration of wheel `i` at the last step [m]: rail minus wheel contact point on the
    /// beam track (the Hertz spring's compression), the largest nodal penetration left by the
    /// plane track's kinematic contact.
    pub fn penetration(&self, i: usize, ws: &WheelState, f: &InterfaceForce) -> f64 {
        match &self.plane {
            Some(p) => p.contact_state(i).penetration,
            None => f.z_rail[i] - ws.z[i],
        }
    }

    /// Whether wheel `i` was in contact at the last step, by the same state as
    /// [`contact_force`](Self::contact_force): the interface flag on the beam track; on the
    /// plane track whether a tread node carried a contact force in the last advance (the
    /// interface flag is set before that advance's contact solve, so it is the step before's).
    pub fn in_contact(&self, i: usize, f: &InterfaceForce) -> bool {
        match &self.plane {
            Some(p) => p.contact_state(i).nodes > 0,
            None => f.in_contact[i] != 0,
        }
    }

    /// Contact length of wheel `i` at the last step [m]: on the plane track the span from the
    /// first to the last loaded tread node plus one tread node spacing (0 out of contact).
    /// NaN on the beam track, whose point Hertz spring (F = C_H δ^{3/2}) has no contact
    /// geometry.
    pub fn contact_length(&self, i: usize) -> f64 {
        self.plane
            .as_ref()
            .map_or(f64::NAN, |p| p.contact_state(i).length)
    }

    /// Peak contact pressure of wheel `i` at the last step [Pa]: on the plane track the
    /// largest nodal pressure, nodal normal force / (tread node spacing × contact thickness)
    /// (0 out of contact). NaN on the beam track (point Hertz spring, no contact geometry).
    pub fn peak_pressure(&self, i: usize) -> f64 {
        self.plane
            .as_ref()
            .map_or(f64::NAN, |p| p.contact_state(i).peak_pressure)
    }

    /// Tangential contact force of wheel `i` at the last step [N]: the force the wheel
    /// exerts on the rail along +x (the direction of increasing track position), the sum of
    /// the nodal friction forces of the plane track, i.e. minus
    /// [`ContactState::tangential`](crate::track::plane::rolling::ContactState::tangential) (which
    /// is the force on the wheel). NaN on the beam track, whose contact is frictionless and
    /// vertical only.
    pub fn tangential_force(&self, i: usize) -> f64 {
        self.plane
            .as_ref()
            .map_or(f64::NAN, |p| -p.contact_state(i).tangential)
    }

    /// Size figures of the track model (after the handshake).
    pub fn figures(&self) -> TrackFigures {
        if let Some(p) = &self.plane {
            let t = p.track();
            return TrackFigures {
                nodes: t.mesh.nodes.len(),
                elements: p.elements(),
                sleepers: self.cfg.track.support.bays + 1,
                dofs: p.dofs(),
                element_size: t.contact_element_size,
                threads: p.threads(),
                kernel: "plane Q4 element table".into(),
            };
        }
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
                }
            }
            None => TrackFigures {
                nodes: 0,
                elements: 0,
                sleepers: 0,
                dofs: 0,
                element_size: 0.0,
                threads: 0,
                kernel: String::new(),
            },
        }
    }

    /// Sleeper spacing [m].
    pub fn sleeper_spacing(&self) -> f64 {
        self.cfg.track.support.sleeper_spacing
    }

    /// Span of the rail that [`rail_z`](Self::rail_z) describes [m]: the whole rail of the
    /// beam, the fine middle part of the plane track.
    pub fn rail_extent(&self) -> (f64, f64) {
        if let Some(p) = &self.plane {
            return p.track().middle;
        }
        self.solver
            .as_ref()
            .map_or((0.0, 0.0), |s| s.track().rail_extent())
    }

    /// Rail (running-surface) displacement at `x` [m].
    pub fn rail_z(&self, x: f64) -> f64 {
        if let Some(p) = &self.plane {
            return p.rail_point(x).0;
        }
        self.solver.as_ref().map_or(0.0, |s| s.rail_point(x).z)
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
