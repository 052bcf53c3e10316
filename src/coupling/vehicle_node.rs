//! The vehicle side of the step protocol: owns the vehicle model and the prescribed motion,
//! sends [`WheelState`]s and applies [`InterfaceForce`]s.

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
    /// u_n and v_{n−½} of the step before the last advance (telemetry and `vehicle.csv`).
    before: ExplicitState,
    /// The contact point (beam track) or the axle (plane track).
    interface_kind: InterfaceKind,
    /// `integration.scheme`: the vehicle's integrator.
    scheme_kind: SchemeKind,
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
            vehicle,
            scheme_kind: cfg.integration.scheme,
            interface_kind: InterfaceKind::from(crate::track::interface_of(cfg)),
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
            reserved: 0,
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
        self.scheme = match self.scheme_kind {
            SchemeKind::CentralDifference => CentralDifference { dt: w.dt },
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
        Ok(())
    }

    /// Interface kinematics at the current step.
    #[inline]
    pub fn wheel_state(&self) -> WheelState {
        let t = self.step as f64 * self.scheme.dt;
        let mut ws = WheelState {
            step: self.step,
            time: t,
            n_wheels: self.n_wheels as u32,
            ..WheelState::default()
        };
        let x = self.motion.position(t);
        for i in 0..self.n_wheels {
            let d = self.wheel_dofs[i];
            ws.x[i] = x + self.offsets[i];
            ws.z[i] = self.state.u[d];
            ws.vz[i] = self.state.v[d];
        }
        ws
    }

    /// Applies the interface forces of the current step and advances to the next.
    #[inline]
    pub fn advance(&mut self, f: &InterfaceForce) -> Result<(), CouplingError> {
        if f.step != self.step {
            return Err(CouplingError::StepMismatch {
                expected: self.step,
                found: f.step,
            });
        }
        let ws = self
            .workspace
            .as_mut()
            .ok_or_else(|| CouplingError::Handshake("step before handshake".into()))?;
        self.before.u.copy_from_slice(&self.state.u);
        self.before.v.copy_from_slice(&self.state.v);
        let nw = self.n_wheels;
        self.vehicle
            .external_forces_into(&f.force[..nw], &mut self.f_ext);
        self.scheme
            .step(self.vehicle.as_ref(), &mut self.state, &self.f_ext, ws);
        self.last_force[..nw].copy_from_slice(&f.force[..nw]);
        self.step += 1;
        Ok(())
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

    /// The state of the step before the last [`advance`](Self::advance), n = step − 1:
    /// displacement u_n, velocity (v_{n−½} + v_{n+½})/2, acceleration (v_{n+½} − v_{n−½})/Δt,
    /// and the suspension forces at n (with v_{n−½}, as the integrator uses them).
    pub fn telemetry_sample(&self) -> VehicleSample {
        let dt = self.scheme.dt;
        let mut s = VehicleSample {
            step: self.step.saturating_sub(1),
            time: self.step.saturating_sub(1) as f64 * dt,
            ..VehicleSample::default()
        };
        let (u, v) = (&self.before.u, &self.before.v);
        for (k, o) in self.observed.iter().take(MAX_BODIES).enumerate() {
            let (v0, v1) = (o.of(v), o.of(&self.state.v));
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

    /// The signals of step n = step − 1 (state before the last advance, the contact forces it
    /// applied), in the order of [`signal_names`](Self::signal_names), into `out`.
    #[inline]
    pub fn signals_into(&self, out: &mut [f64]) {
        let (u, v) = (&self.before.u, &self.before.v);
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

    /// Steps taken.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// Steps in the run (after the handshake).
    pub fn n_steps(&self) -> u64 {
        self.n_steps
    }
}
