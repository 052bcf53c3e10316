//! The vehicle side of the step protocol: owns the vehicle model and the prescribed motion,
//! sends [`WheelState`]s and applies [`InterfaceForce`]s.

use super::messages::{
    text_field, Control, InterfaceForce, InterfaceKind, TrackWelcome, VehicleHello, WaitCode,
    WheelState, MAX_WHEELS, PROTOCOL_VERSION,
};
use crate::config::RunConfig;
use crate::error::CouplingError;
use crate::integrate::central_difference::{CentralDifference, ExplicitState, ExplicitWorkspace};
use crate::integrate::stability::critical_step;
use crate::telemetry::{VehicleLayout, VehicleSample};
use crate::track::SecondOrderSystem;
use crate::vehicle::motion::Motion;
use crate::vehicle::single_wheel::{SingleWheelVehicle, BODY, WHEEL};

/// Vehicle process state.
pub struct VehicleNode {
    vehicle: SingleWheelVehicle,
    motion: Motion,
    scheme: CentralDifference,
    state: ExplicitState,
    workspace: Option<ExplicitWorkspace>,
    f_ext: [f64; 2],
    step: u64,
    n_steps: u64,
    last_force: f64,
    /// u_n, v_{n−½} and the primary force of the step before the last advance (telemetry).
    before: ([f64; 2], [f64; 2], f64),
}

impl VehicleNode {
    /// Builds the vehicle of a validated configuration.
    pub fn new(cfg: &RunConfig) -> Self {
        let g = cfg.gravity();
        Self {
            vehicle: SingleWheelVehicle::new(&cfg.vehicle, g),
            motion: Motion::from_config(&cfg.motion, cfg.start_x()),
            scheme: CentralDifference { dt: 0.0 },
            state: ExplicitState::zeros(2),
            workspace: None,
            f_ext: [0.0; 2],
            step: 0,
            n_steps: 0,
            last_force: 0.0,
            before: ([0.0; 2], [0.0; 2], 0.0),
        }
    }

    /// The handshake this vehicle opens with.
    pub fn hello(&self) -> VehicleHello {
        let mut static_load = [0.0; MAX_WHEELS];
        let mut start_x = [0.0; MAX_WHEELS];
        let mut interface_mass = [0.0; MAX_WHEELS];
        static_load[0] = self.vehicle.static_wheel_load();
        start_x[0] = self.motion.position(0.0);
        interface_mass[0] = self.vehicle.lumped_mass()[WHEEL];
        VehicleHello {
            protocol_version: PROTOCOL_VERSION,
            interface_kind: InterfaceKind::ContactPoint as u32,
            n_wheels: 1,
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
            model_id: text_field(concat!(
                "railvib ",
                env!("CARGO_PKG_VERSION"),
                " single_wheel"
            )),
        }
    }

    /// Takes the track's welcome: adopts Δt and the step count, and starts from the static
    /// equilibrium on the track's static interface displacement.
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
        self.scheme = CentralDifference { dt: w.dt };
        self.workspace = Some(self.scheme.workspace(&self.vehicle));
        let s = self.vehicle.static_state(w.static_z[0]);
        self.state.u.copy_from_slice(&s);
        self.state.v.fill(0.0);
        self.n_steps = w.n_steps;
        self.last_force = self.vehicle.static_wheel_load();
        Ok(())
    }

    /// Interface kinematics at the current step.
    #[inline]
    pub fn wheel_state(&self) -> WheelState {
        let t = self.step as f64 * self.scheme.dt;
        let mut ws = WheelState {
            step: self.step,
            time: t,
            n_wheels: 1,
            ..WheelState::default()
        };
        ws.x[0] = self.motion.position(t);
        ws.z[0] = self.state.u[WHEEL];
        ws.vz[0] = self.state.v[WHEEL];
        ws
    }

    /// Applies the interface force of the current step and advances to the next.
    #[inline]
    pub fn advance(&mut self, f: &InterfaceForce) -> Result<(), CouplingError> {
        if f.step != self.step {
            return Err(CouplingError::StepMismatch {
                expected: self.step,
                found: f.step,
            });
        }
        self.before = (
            [self.state.u[0], self.state.u[1]],
            [self.state.v[0], self.state.v[1]],
            self.primary_force(),
        );
        let ws = self
            .workspace
            .as_mut()
            .ok_or_else(|| CouplingError::Handshake("step before handshake".into()))?;
        self.f_ext = self.vehicle.external_forces(f.force[0]);
        self.scheme
            .step(&self.vehicle, &mut self.state, &self.f_ext, ws);
        self.last_force = f.force[0];
        self.step += 1;
        Ok(())
    }

    /// Names of the bodies and suspension elements in [`VehicleNode::telemetry_sample`].
    pub fn telemetry_layout(&self) -> VehicleLayout {
        VehicleLayout {
            bodies: vec!["wheel_0".into(), "sprung_mass".into()],
            suspensions: vec!["primary_0".into()],
        }
    }

    /// The state of the step before the last [`advance`](Self::advance), n = step − 1:
    /// displacement u_n, velocity (v_{n−½} + v_{n+½})/2, acceleration (v_{n+½} − v_{n−½})/Δt,
    /// and the primary suspension force at n.
    pub fn telemetry_sample(&self) -> VehicleSample {
        let (u, v, primary) = self.before;
        let dt = self.scheme.dt;
        let mut s = VehicleSample {
            step: self.step.saturating_sub(1),
            time: self.step.saturating_sub(1) as f64 * dt,
            ..VehicleSample::default()
        };
        for k in 0..2 {
            s.displacement[k] = u[k];
            s.velocity[k] = 0.5 * (v[k] + self.state.v[k]);
            s.acceleration[k] = (self.state.v[k] - v[k]) / dt;
        }
        s.suspension_force[0] = primary;
        s
    }

    /// Sprung-mass displacement at the current step [m].
    pub fn body_z(&self) -> f64 {
        self.state.u[BODY]
    }

    /// Wheel displacement at the current step [m].
    pub fn wheel_z(&self) -> f64 {
        self.state.u[WHEEL]
    }

    /// Primary suspension force at the current state [N] (compression positive).
    pub fn primary_force(&self) -> f64 {
        self.vehicle.primary_force(&self.state.u, &self.state.v)
    }

    /// The vehicle model.
    pub fn vehicle(&self) -> &SingleWheelVehicle {
        &self.vehicle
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
