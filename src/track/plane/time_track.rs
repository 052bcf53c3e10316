//! The plane track behind the time-stepping seam: the axle interface. The deformable wheels
//! roll on the plane track inside [`super::rolling::PlaneRolling`], with their frictional
//! node-to-segment contact; the vehicle sends the axles' state and gets the force each disc
//! puts on its axle.

use super::rolling::{axle_body_mass, PlaneRolling};
use crate::config::ConfigError;
use crate::config::RunConfig;
use crate::track::time::{ContactSample, TimeTrack, TrackInterface, WheelContact, WheelStart};
use crate::track::{TrackError, TrackFigures};

/// The plane track in the time domain.
pub struct PlaneTimeTrack {
    cfg: RunConfig,
    plane: Option<PlaneRolling>,
}

impl PlaneTimeTrack {
    /// Refuses configurations the plane track cannot run in the time domain: a fine middle
    /// part that does not cover the wheels' path, or gravity (its static start has no body
    /// weights yet).
    pub fn check_config(cfg: &RunConfig) -> Result<(), ConfigError> {
        if cfg.integration.gravity {
            return Err(ConfigError::range(
                "integration.gravity",
                "true",
                "false with track.model = \"plane\" (the plane model's static start carries \
                 the dead loads only)",
            ));
        }
        let ((m0, m1), _) = super::track::middle_layout(cfg);
        let (p0, p1) = super::track::wheel_path(cfg);
        if p0 - 0.05 < m0 || p1 + 0.05 > m1 {
            return Err(ConfigError::range(
                "track.plane.middle_placement",
                crate::config::config_name(&cfg.track.plane.middle_placement),
                format!(
                    "\"path\": the wheels travel over x ∈ [{p0:.3}, {p1:.3}] m, the fine middle \
                     part covers only x ∈ [{m0:.3}, {m1:.3}] m"
                ),
            ));
        }
        Ok(())
    }

    /// The plane track of a validated configuration (built at [`TimeTrack::prepare`], which
    /// fixes the wheels' start).
    pub fn new(cfg: &RunConfig) -> Result<Self, TrackError> {
        Self::check_config(cfg)?;
        Ok(Self {
            cfg: cfg.clone(),
            plane: None,
        })
    }

    /// The rolling model (after [`TimeTrack::prepare`]).
    pub fn rolling(&self) -> Option<&PlaneRolling> {
        self.plane.as_ref()
    }
}

impl TimeTrack for PlaneTimeTrack {
    fn interface(&self) -> TrackInterface {
        TrackInterface::Axle
    }

    fn model_id(&self) -> String {
        format!(
            "railvib {} plane h={:e}",
            env!("CARGO_PKG_VERSION"),
            self.cfg.track.plane.contact_element_size
        )
    }

    /// Each axle body must be the one the plane wheel carries: the axle mass plus the disc's
    /// mass on the rigid axle circle.
    fn check_wheels(&self, wheels: &[WheelStart]) -> Result<Option<String>, TrackError> {
        let axle = axle_body_mass(&self.cfg)?;
        for (i, w) in wheels.iter().enumerate() {
            let m = w.interface_mass;
            if (m - axle).abs() > 1e-9 * axle {
                return Ok(Some(format!(
                    "wheel {i}'s axle body is {m} kg; the plane track needs {axle} kg \
                     (track.plane.wheel.axle_mass plus the disc's mass on the axle circle)"
                )));
            }
        }
        Ok(None)
    }

    /// The wheels in static contact at their start.
    fn prepare(&mut self, wheels: &[WheelStart]) -> Result<(), TrackError> {
        let x: Vec<f64> = wheels.iter().map(|w| w.x).collect();
        let loads: Vec<f64> = wheels.iter().map(|w| w.static_load).collect();
        let mut plane = PlaneRolling::new(&self.cfg, &x, &loads, self.cfg.integration.threads)?;
        if !self.cfg.excitation.is_empty() {
            plane
                .set_excitation(&self.cfg, &self.cfg.excitation_context(), &x)
                .map_err(TrackError::Excitation)?;
        }
        self.plane = Some(plane);
        Ok(())
    }

    /// The larger of the mesh's bound 4/Δt² and the vehicle's: the contact is kinematic.
    fn coupled_eigenvalue_bound(&self, _wheels: &[WheelStart], vehicle: f64) -> f64 {
        match &self.plane {
            Some(p) => (4.0 / (p.stable_dt() * p.stable_dt())).max(vehicle),
            None => f64::INFINITY,
        }
    }

    fn start(
        &mut self,
        wheels: &[WheelStart],
        dt: f64,
        speed: f64,
        static_z: &mut [f64],
    ) -> Result<(), TrackError> {
        let Some(plane) = self.plane.as_mut() else {
            return Ok(());
        };
        plane.set_dt(dt);
        plane.set_subcycling()?;
        if speed != 0.0 {
            plane.set_rolling_speed(speed);
        }
        for i in 0..wheels.len() {
            static_z[i] = -plane.static_approach(i);
        }
        Ok(())
    }

    #[inline]
    fn contact(&mut self, x: &[f64], z: &[f64], out: &mut [WheelContact]) -> Result<(), String> {
        let Some(plane) = self.plane.as_mut() else {
            return Err("the plane track stepped before its start".into());
        };
        if let Some(e) = plane.take_error() {
            return Err(e);
        }
        plane.forces(x, z);
        for i in 0..x.len() {
            let (z, vz) = plane.rail_point(x[i]);
            out[i] = WheelContact {
                force: plane.axle_force(i),
                z_rail: z,
                vz_rail: vz,
                // Set before this advance's contact solve: the step before's state.
                in_contact: plane.contact_state(i).nodes > 0,
            };
        }
        Ok(())
    }

    /// The plane track does its whole step in [`finish_advance`](TimeTrack::finish_advance),
    /// so work between the two comes before the plane's step.
    #[inline]
    fn begin_advance(&mut self) {}

    #[inline]
    fn finish_advance(&mut self) {
        if let Some(plane) = self.plane.as_mut() {
            plane.advance();
        }
    }

    fn advance_with(&mut self, job: &mut (dyn FnMut() + Send)) {
        job();
        self.finish_advance();
    }

    #[inline]
    fn rail_velocity_under(&self, i: usize) -> f64 {
        self.plane
            .as_ref()
            .map_or(0.0, |p| p.rail_point(p.axle_x(i)).1)
    }

    /// The contact force is the sum of the nodal contact forces (the interface force acts on
    /// the axle and includes the disc's inertia); the tangential force is the one on the rail,
    /// minus [`ContactState::tangential`](super::rolling::ContactState::tangential).
    #[inline]
    fn sample(&self, i: usize, _c: &WheelContact, _z_wheel: f64) -> ContactSample {
        match &self.plane {
            Some(p) => {
                let s = p.contact_state(i);
                ContactSample {
                    force: s.normal,
                    penetration: s.penetration,
                    in_contact: s.nodes > 0,
                    length: s.length,
                    peak_pressure: s.peak_pressure,
                    tangential_force: -s.tangential,
                    irregularity: p.irregularity_under(i),
                }
            }
            None => ContactSample::default(),
        }
    }

    fn has_contact_geometry(&self) -> bool {
        true
    }

    fn figures(&self) -> TrackFigures {
        match &self.plane {
            Some(p) => {
                let t = p.track();
                TrackFigures {
                    nodes: t.mesh.nodes.len(),
                    elements: p.elements(),
                    sleepers: self.cfg.track.support.bays + 1,
                    dofs: p.dofs(),
                    element_size: t.contact_element_size,
                    threads: p.threads(),
                    kernel: match p.subcycling() {
                        None => "plane Q4 element table".into(),
                        Some((dofs, elements, gain)) => format!(
                            "plane Q4 element table, multi-rate: track DOFs {dofs:?} and \
                             elements {elements:?} at steps 2^l Δt from l = 0, {gain:.3} \
                             single-rate element updates per update"
                        ),
                    },
                    copies: None,
                }
            }
            None => TrackFigures::default(),
        }
    }

    fn rail_extent(&self) -> (f64, f64) {
        self.plane.as_ref().map_or((0.0, 0.0), |p| p.track().middle)
    }

    fn rail_z(&self, x: f64) -> f64 {
        self.plane.as_ref().map_or(0.0, |p| p.rail_point(x).0)
    }

    fn sleeper_spacing(&self) -> f64 {
        self.cfg.track.support.sleeper_spacing
    }
}
