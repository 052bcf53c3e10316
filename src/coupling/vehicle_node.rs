//! The vehicle side of the step protocol: owns the vehicle model and the prescribed motion,
//! sends [`WheelState`]s and applies [`InterfaceForce`]s, one pair per exchange.
//!
//! Over an exchange interval [T_k, T_k + H] the vehicle takes s steps of its own Δt_v = H/s
//! (see [`vehicle_substeps`]):
//! * `contact`: under the answer's impulse-averaged interface force, held; its message of
//!   T_{k+1} follows the answer.
//! * `axle`: with each interface body prescribed on the line z_b + ż_b·τ from the body state
//!   the track returned (first order in H); its message of T_{k+1} (the suspension forces with
//!   the body at its predicted place) goes out before the track's answer of T_k arrives.

use super::exchange::{communication_step_ns, vehicle_substeps};
use super::messages::{
    text_field, Control, InterfaceForce, InterfaceKind, TrackWelcome, VehicleHello, WaitCode,
    WheelState, MAX_WHEELS, PROTOCOL_VERSION,
};
use super::sample::{VehicleLayout, VehicleSample, MAX_BODIES};
use crate::config::motion::Motion;
use crate::config::{RunConfig, SchemeKind};
use crate::coupling::CouplingError;
use crate::integrate::central_difference::{CentralDifference, ExplicitState, ExplicitWorkspace};
use crate::integrate::stability::critical_step;
use crate::vehicle::{Observed, VehicleModel};

/// Builds the vehicle of a validated configuration for its track: where the track carries the
/// deformable wheel (the axle interface), the vehicle's wheel is the axle body
/// ([`crate::track::interface_body_mass`]) instead of `vehicle.wheel_mass`.
pub fn build_vehicle(cfg: &RunConfig) -> Box<dyn VehicleModel> {
    if let Some(m) = crate::track::interface_body_mass(cfg) {
        let mut c = cfg.clone();
        c.vehicle.wheel_mass = m;
        return crate::vehicle::build(&c);
    }
    crate::vehicle::build(cfg)
}

/// Vehicle process state.
pub struct VehicleNode {
    vehicle: Box<dyn VehicleModel>,
    motion: Motion,
    scheme: CentralDifference,
    state: ExplicitState,
    workspace: Option<ExplicitWorkspace>,
    f_ext: Vec<f64>,
    n_wheels: usize,
    offsets: [f64; MAX_WHEELS],
    wheel_dofs: [usize; MAX_WHEELS],
    observed: Vec<Observed>,
    n_suspensions: usize,
    step: u64,
    n_steps: u64,
    last_force: [f64; MAX_WHEELS],
    /// u and v at the start of the last interval integrated (telemetry and `vehicle.csv`).
    before: ExplicitState,
    /// Time of `before` [s].
    before_time: f64,
    /// `axle`: the state at the start of the interval before (the vehicle runs one ahead),
    /// which the signals report, and its time [s].
    shown: ExplicitState,
    shown_time: f64,
    /// `coupling.interface`.
    interface_kind: InterfaceKind,
    /// `coupling.communication_step` [ns].
    communication_step_ns: u32,
    /// `integration.safety_factor`, on the vehicle's own stable step.
    safety_factor: f64,
    /// `integration.scheme`: the vehicle's integrator.
    scheme_kind: SchemeKind,
    /// Track sub-steps per exchange (from the welcome).
    track_substeps: u32,
    /// Vehicle steps per exchange.
    substeps: u32,
    /// The communication step H [s].
    h: f64,
    /// Messages to send, oldest first (at most two: `axle` runs one ahead).
    outgoing: std::collections::VecDeque<WheelState>,
    /// `axle`: each interface body's state from the track, (z at the interval start, ż).
    body: [(f64, f64); MAX_WHEELS],
    /// Scratch: the internal forces and the loads without contact.
    f_int: Vec<f64>,
    f_loads: Vec<f64>,
    /// Diagonal stiffness and damping at each wheel's DOF (the suspension's share that moves
    /// with the wheel) [N/m], [N·s/m].
    wheel_stiffness: [f64; MAX_WHEELS],
    wheel_damping: [f64; MAX_WHEELS],
}

impl VehicleNode {
    /// Builds the vehicle of a validated configuration.
    pub fn new(cfg: &RunConfig) -> Self {
        let vehicle = build_vehicle(cfg);
        let n = vehicle.ndofs();
        let n_wheels = vehicle.n_wheels().min(MAX_WHEELS);
        let mut offsets = [0.0; MAX_WHEELS];
        let mut wheel_dofs = [0; MAX_WHEELS];
        for i in 0..n_wheels {
            offsets[i] = vehicle.wheel_offsets()[i];
            wheel_dofs[i] = vehicle.wheel_dof(i);
        }
        let observed = vehicle.observed();
        let n_suspensions = vehicle.suspensions().len();
        // The diagonal of K and C at each wheel's DOF, from one pass over each triplet list.
        let at_wheels = |triplets: Vec<(usize, usize, f64)>| {
            let mut out = [0.0; MAX_WHEELS];
            let d = crate::vehicle::wheel_diagonals(vehicle.as_ref(), &triplets);
            out[..n_wheels].copy_from_slice(&d[..n_wheels]);
            out
        };
        let wheel_stiffness = at_wheels(vehicle.stiffness_triplets());
        let wheel_damping = at_wheels(vehicle.damping_triplets());
        Self {
            motion: Motion::from_config(&cfg.motion, cfg.start_x()),
            scheme: CentralDifference { dt: 0.0 },
            state: ExplicitState::zeros(n),
            workspace: None,
            f_ext: vec![0.0; n],
            n_wheels,
            offsets,
            wheel_dofs,
            observed,
            n_suspensions,
            step: 0,
            n_steps: 0,
            last_force: [0.0; MAX_WHEELS],
            before: ExplicitState::zeros(n),
            before_time: 0.0,
            shown: ExplicitState::zeros(n),
            shown_time: 0.0,
            vehicle,
            scheme_kind: cfg.integration.scheme,
            interface_kind: InterfaceKind::from(cfg.coupling.interface),
            communication_step_ns: communication_step_ns(cfg),
            safety_factor: cfg.integration.safety_factor,
            track_substeps: 1,
            substeps: 1,
            h: 0.0,
            outgoing: std::collections::VecDeque::with_capacity(2),
            body: [(0.0, 0.0); MAX_WHEELS],
            f_int: vec![0.0; n],
            f_loads: vec![0.0; n],
            wheel_stiffness,
            wheel_damping,
        }
    }

    /// The handshake this vehicle opens with.
    pub fn hello(&self) -> VehicleHello {
        let mut static_load = [0.0; MAX_WHEELS];
        let mut start_x = [0.0; MAX_WHEELS];
        let mut interface_mass = [0.0; MAX_WHEELS];
        let loads = self.vehicle.static_wheel_loads();
        let x0 = self.motion.position(0.0);
        for i in 0..self.n_wheels {
            static_load[i] = loads[i];
            start_x[i] = x0 + self.offsets[i];
            interface_mass[i] = self.vehicle.lumped_mass()[self.wheel_dofs[i]];
        }
        VehicleHello {
            protocol_version: PROTOCOL_VERSION,
            interface_kind: self.interface_kind as u32,
            n_wheels: self.n_wheels as u32,
            // The transport announces its own wait strategy.
            wait_strategy: WaitCode::Busy as u32,
            wheel_state_size: std::mem::size_of::<WheelState>() as u32,
            interface_force_size: std::mem::size_of::<InterfaceForce>() as u32,
            control_size: std::mem::size_of::<Control>() as u32,
            communication_step_ns: self.communication_step_ns,
            dt_limit: critical_step(self.vehicle.max_eigenvalue_bound()),
            interface_mass,
            static_load,
            start_x,
            model_id: text_field(&format!(
                "railvib {} {}",
                env!("CARGO_PKG_VERSION"),
                self.vehicle.model_name()
            )),
        }
    }

    /// Takes the track's welcome: adopts Δt and the step count, and starts from the static
    /// equilibrium on the track's static interface displacements.
    pub fn start(&mut self, w: &TrackWelcome) -> Result<(), CouplingError> {
        if w.accepted != 1 {
            return Err(CouplingError::Handshake(super::track_node::refusal_reason(
                w,
            )));
        }
        if w.protocol_version != PROTOCOL_VERSION {
            return Err(CouplingError::Handshake(format!(
                "track speaks protocol {} (vehicle {PROTOCOL_VERSION})",
                w.protocol_version
            )));
        }
        if w.interface_force_size as usize != std::mem::size_of::<InterfaceForce>() {
            return Err(CouplingError::Handshake(format!(
                "InterfaceForce is {} bytes on the track, {} on the vehicle",
                w.interface_force_size,
                std::mem::size_of::<InterfaceForce>()
            )));
        }
        if w.n_wheels as usize != self.n_wheels {
            return Err(CouplingError::Handshake(format!(
                "the track answered for {} wheels, the vehicle has {}",
                w.n_wheels, self.n_wheels
            )));
        }
        let m = w.substeps.max(1);
        let own = critical_step(self.vehicle.max_eigenvalue_bound()) * self.safety_factor;
        // `contact`: the vehicle's wheel steps with the track's Δt, so that the half-step
        // velocity it sends is the one the track's predictor starts from (with its own,
        // longer step it lags by (H − Δt)/2: measured −0.10 % on the 30 Hz line of the
        // default case at 20 µs, against 4e-7 with the track's step). `axle`: its own step.
        let s = match self.interface_kind {
            InterfaceKind::Contact => m,
            InterfaceKind::Axle => vehicle_substeps(m, w.dt, own),
        };
        self.track_substeps = m;
        self.substeps = s;
        self.h = f64::from(m) * w.dt;
        let dt = if s == 1 && m == 1 {
            w.dt
        } else {
            self.h / f64::from(s)
        };
        self.scheme = match self.scheme_kind {
            // The modal and Newmark schemes are the beam track's; the vehicle stays explicit,
            // so that its wheels' positions are known before the track solves the contact
            // forces.
            SchemeKind::CentralDifference | SchemeKind::Modal | SchemeKind::Newmark => {
                CentralDifference { dt }
            }
        };
        self.workspace = Some(self.scheme.workspace(self.vehicle.as_ref()));
        let s = self
            .vehicle
            .static_state(&w.static_z[..self.n_wheels])
            .map_err(|e| CouplingError::Handshake(e.to_string()))?;
        self.state.u.copy_from_slice(&s);
        self.state.v.fill(0.0);
        self.before.u.copy_from_slice(&s);
        self.before.v.fill(0.0);
        self.n_steps = w.n_steps;
        let loads = self.vehicle.static_wheel_loads();
        self.last_force[..self.n_wheels].copy_from_slice(&loads[..self.n_wheels]);
        self.outgoing.clear();
        self.before_time = 0.0;
        if self.n_steps == 0 {
            return Ok(());
        }
        let first = self.message(0);
        self.outgoing.push_back(first);
        if self.interface_kind == InterfaceKind::Axle {
            for i in 0..self.n_wheels {
                self.body[i] = (w.static_z[i], 0.0);
            }
            self.integrate_interval(0)?;
            if self.n_steps > 1 {
                let next = self.message(1);
                self.outgoing.push_back(next);
            }
        }
        Ok(())
    }

    /// The message of exchange k from the current state (at T_k): the interface bodies'
    /// state, the other forces on them, the wheels' travel.
    fn message(&mut self, k: u64) -> WheelState {
        let t = k as f64 * self.h;
        let mut ws = WheelState {
            step: k,
            time: t,
            n_wheels: self.n_wheels as u32,
            speed: self.motion.velocity(t),
            acceleration: self.motion.acceleration(t),
            ..WheelState::default()
        };
        let x = self.motion.position(t);
        let zeros = [0.0; MAX_WHEELS];
        self.vehicle
            .external_forces_into(&zeros[..self.n_wheels], &mut self.f_loads);
        self.vehicle
            .internal_force_into(&self.state.u, &self.state.v, &mut self.f_int);
        for i in 0..self.n_wheels {
            let d = self.wheel_dofs[i];
            ws.x[i] = x + self.offsets[i];
            ws.z[i] = self.state.u[d];
            ws.vz[i] = self.state.v[d];
            ws.applied_force[i] = self.f_loads[d] - self.f_int[d];
            ws.applied_stiffness[i] = self.wheel_stiffness[i];
            ws.applied_damping[i] = self.wheel_damping[i];
        }
        ws
    }

    /// The next message to send, if one is due (after [`start`](Self::start) and after each
    /// [`advance`](Self::advance)).
    #[inline]
    pub fn pop_outgoing(&mut self) -> Option<WheelState> {
        self.outgoing.pop_front()
    }

    /// Keeps the state at T_k as the one the signals report; `axle`: with the interface bodies
    /// at the state the track returned.
    fn mark_before(&mut self, k: u64) {
        if self.interface_kind == InterfaceKind::Axle {
            for i in 0..self.n_wheels {
                let (z, v) = self.body[i];
                let d = self.wheel_dofs[i];
                self.state.u[d] = z;
                self.state.v[d] = v;
            }
        }
        self.before.u.copy_from_slice(&self.state.u);
        self.before.v.copy_from_slice(&self.state.v);
        self.before_time = k as f64 * self.h;
    }

    /// Integrates exchange interval k: s steps of Δt_v under the last interface force held
    /// (`contact`), or with the interface bodies prescribed on their predicted line (`axle`).
    fn integrate_interval(&mut self, k: u64) -> Result<(), CouplingError> {
        if self.workspace.is_none() {
            return Err(CouplingError::Handshake("step before handshake".into()));
        }
        self.mark_before(k);
        let Some(ws) = self.workspace.as_mut() else {
            return Err(CouplingError::Handshake("step before handshake".into()));
        };
        let nw = self.n_wheels;
        let axle = self.interface_kind == InterfaceKind::Axle;
        let dt = self.scheme.dt;
        self.vehicle
            .external_forces_into(&self.last_force[..nw], &mut self.f_ext);
        for j in 0..self.substeps {
            if axle {
                let tau = f64::from(j) * dt;
                for i in 0..nw {
                    let (z, v) = self.body[i];
                    let d = self.wheel_dofs[i];
                    self.state.u[d] = z + v * tau;
                    self.state.v[d] = v;
                }
            }
            self.scheme
                .step(self.vehicle.as_ref(), &mut self.state, &self.f_ext, ws);
        }
        if axle {
            for i in 0..nw {
                let (z, v) = self.body[i];
                let d = self.wheel_dofs[i];
                self.state.u[d] = z + v * self.h;
                self.state.v[d] = v;
            }
        }
        Ok(())
    }

    /// Takes the track's answer of the current exchange k and advances: `contact` integrates
    /// interval k under its force; `axle` adopts the bodies' state at T_{k+1} and integrates
    /// interval k + 1. Queues the next message when one is due.
    #[inline]
    pub fn advance(&mut self, f: &InterfaceForce) -> Result<(), CouplingError> {
        if f.step != self.step {
            return Err(CouplingError::StepMismatch {
                expected: self.step,
                found: f.step,
            });
        }
        let nw = self.n_wheels;
        self.last_force[..nw].copy_from_slice(&f.force[..nw]);
        match self.interface_kind {
            InterfaceKind::Contact => {
                self.integrate_interval(self.step)?;
                self.step += 1;
                if self.step < self.n_steps {
                    let next = self.message(self.step);
                    self.outgoing.push_back(next);
                }
            }
            InterfaceKind::Axle => {
                // The signals of exchange k report T_k: the state before this answer's interval.
                self.shown.u.copy_from_slice(&self.before.u);
                self.shown.v.copy_from_slice(&self.before.v);
                self.shown_time = self.before_time;
                for i in 0..nw {
                    self.body[i] = (f.z_body[i], f.vz_body[i]);
                }
                self.step += 1;
                if self.step >= self.n_steps {
                    // The run's end: nothing to integrate; the state at T_n with the bodies
                    // the track returned.
                    self.mark_before(self.step);
                } else {
                    self.integrate_interval(self.step)?;
                    if self.step + 1 < self.n_steps {
                        let next = self.message(self.step + 1);
                        self.outgoing.push_back(next);
                    }
                }
            }
        }
        Ok(())
    }

    /// Time of the state that [`signals_into`](Self::signals_into) and
    /// [`telemetry_sample`](Self::telemetry_sample) report [s]: after the answer of exchange
    /// k, T_k (the start of the interval that answer covers).
    pub fn record_time(&self) -> f64 {
        self.reported().2
    }

    /// The reported state at T_k, the state at T_{k+1}, and T_k.
    fn reported(&self) -> (&ExplicitState, &ExplicitState, f64) {
        match self.interface_kind {
            InterfaceKind::Contact => (&self.before, &self.state, self.before_time),
            InterfaceKind::Axle => (&self.shown, &self.before, self.shown_time),
        }
    }

    /// Adds `dv` [m/s] to the vertical velocity of the wheels (`contact` interface; after the
    /// handshake, before the first exchange): a drop test. Returns false under `axle`, where
    /// the track carries them ([`TrackNode::kick`](super::TrackNode::kick)).
    pub fn kick(&mut self, dv: f64) -> bool {
        if self.interface_kind != InterfaceKind::Contact || self.step > 0 {
            return false;
        }
        for i in 0..self.n_wheels {
            self.state.v[self.wheel_dofs[i]] += dv;
        }
        self.outgoing.clear();
        if self.n_steps > 0 {
            let first = self.message(0);
            self.outgoing.push_back(first);
        }
        true
    }

    /// Mechanical energy of the vehicle [J]: ½ vᵀ M v (half-step velocities) + ½ uᵀ K u −
    /// f₀ᵀ u (f₀ the constant loads), at the time the track reached with the last answer:
    /// the current state under `contact`, the state at [`record_time`](Self::record_time)
    /// under `axle` (whose vehicle runs one interval ahead), with the interface bodies, which
    /// the track carries, left out.
    pub fn energy(&self) -> f64 {
        let axle = self.interface_kind == InterfaceKind::Axle;
        let s = if axle { &self.before } else { &self.state };
        let m = self.vehicle.lumped_mass();
        let n = m.len();
        let mut ku = vec![0.0; n];
        for (r, c, k) in self.vehicle.stiffness_triplets() {
            ku[r] += k * s.u[c];
        }
        let mut f0 = vec![0.0; n];
        self.vehicle
            .external_forces_into(&[0.0; MAX_WHEELS][..self.n_wheels], &mut f0);
        let mut e = 0.0;
        for d in 0..n {
            if axle && self.wheel_dofs[..self.n_wheels].contains(&d) {
                // The body's kinetic energy is the track's; its place still strains the
                // suspension and carries its loads.
                e += 0.5 * s.u[d] * ku[d] - f0[d] * s.u[d];
                continue;
            }
            e += 0.5 * m[d] * s.v[d] * s.v[d] + 0.5 * s.u[d] * ku[d] - f0[d] * s.u[d];
        }
        e
    }

    /// Track solver steps per exchange (after the handshake).
    pub fn track_substeps(&self) -> u32 {
        self.track_substeps
    }

    /// Vehicle steps per exchange (after the handshake).
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// The communication step H [s] (after the handshake).
    pub fn communication_step(&self) -> f64 {
        self.h
    }

    /// The interface kind.
    pub fn interface_kind(&self) -> InterfaceKind {
        self.interface_kind
    }

    /// Names of the bodies and suspension elements in [`VehicleNode::telemetry_sample`].
    pub fn telemetry_layout(&self) -> VehicleLayout {
        VehicleLayout {
            bodies: self.observed.iter().map(|o| o.name.clone()).collect(),
            suspensions: self
                .vehicle
                .suspensions()
                .into_iter()
                .map(|s| s.0)
                .collect(),
        }
    }

    /// The state at the start of the last interval integrated, T = [`record_time`]:
    /// displacement u(T), velocity (v(T − ½Δt_v) + v_end)/2, the mean acceleration over the
    /// interval (v_end − v(T − ½Δt_v))/H, and the suspension forces at T (with v(T − ½Δt_v),
    /// as the integrator uses them). With one step per exchange: u_n, (v_{n−½} + v_{n+½})/2,
    /// (v_{n+½} − v_{n−½})/Δt. `step` is the exchange.
    ///
    /// [`record_time`]: Self::record_time
    pub fn telemetry_sample(&self) -> VehicleSample {
        let dt = self.h;
        let (start, end, time) = self.reported();
        let mut s = VehicleSample {
            step: self.step.saturating_sub(1),
            time,
            ..VehicleSample::default()
        };
        let (u, v) = (&start.u, &start.v);
        for (k, o) in self.observed.iter().take(MAX_BODIES).enumerate() {
            let (v0, v1) = (o.of(v), o.of(&end.v));
            s.displacement[k] = o.of(u);
            s.velocity[k] = 0.5 * (v0 + v1);
            s.acceleration[k] = (v1 - v0) / dt;
        }
        let ns = self.n_suspensions.min(MAX_BODIES);
        self.vehicle
            .suspension_forces_into(u, v, &mut s.suspension_force[..ns]);
        s
    }

    /// Column headers of `vehicle.csv` after the time: each observed point's displacement,
    /// each suspension force, each wheel's contact force.
    pub fn signal_names(&self) -> Vec<String> {
        let mut h: Vec<String> = self
            .observed
            .iter()
            .map(|o| format!("{}_z [m]", o.label))
            .collect();
        h.extend(
            self.vehicle
                .suspensions()
                .into_iter()
                .map(|s| format!("{}_force [N]", s.1)),
        );
        for i in 0..self.n_wheels {
            let l = crate::config::wheel_label(i, self.n_wheels);
            h.push(if l.is_empty() {
                "contact_force [N]".into()
            } else {
                format!("{l}_contact_force [N]")
            });
        }
        h
    }

    /// Number of [`signal_names`](Self::signal_names).
    pub fn n_signals(&self) -> usize {
        self.observed.len() + self.n_suspensions + self.n_wheels
    }

    /// The signals at [`record_time`](Self::record_time) (the state at the start of the last
    /// interval integrated, the last interface forces received), in the order of
    /// [`signal_names`](Self::signal_names), into `out`.
    #[inline]
    pub fn signals_into(&self, out: &mut [f64]) {
        let start = self.reported().0;
        let (u, v) = (&start.u, &start.v);
        let nb = self.observed.len();
        for (k, o) in self.observed.iter().enumerate() {
            out[k] = o.of(u);
        }
        let ns = self.n_suspensions;
        self.vehicle
            .suspension_forces_into(u, v, &mut out[nb..nb + ns]);
        out[nb + ns..nb + ns + self.n_wheels].copy_from_slice(&self.last_force[..self.n_wheels]);
    }

    /// Displacement of observed point `k` (see [`VehicleModel::observed`]) at the current
    /// step [m].
    pub fn observed_z(&self, k: usize) -> f64 {
        self.observed[k].of(&self.state.u)
    }

    /// Number of wheels.
    pub fn n_wheels(&self) -> usize {
        self.n_wheels
    }

    /// The vehicle model.
    pub fn vehicle(&self) -> &dyn VehicleModel {
        self.vehicle.as_ref()
    }

    /// Displacements and half-step velocities.
    pub fn state(&self) -> &ExplicitState {
        &self.state
    }

    /// The prescribed motion.
    pub fn motion(&self) -> &Motion {
        &self.motion
    }

    /// Exchanges completed.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// Exchanges in the run (after the handshake).
    pub fn n_steps(&self) -> u64 {
        self.n_steps
    }
}
