//! Run configuration: serde structs read from TOML, defaults, `--set` overrides and validation.
//!
//! Every field is SI. Each field's doc gives unit, valid range and default. Unknown keys are
//! errors. [`RunConfig::validate`] checks every range once, before any stepping, and names the
//! offending field in its error. Each section validates itself: `validate.rs` runs the
//! sections in order, and its module doc lists where each section's checks live (one file per
//! section under `validate/`; `[track.plane]` in `plane.rs`).

pub mod cases;
mod error;
pub mod excitation;
pub mod motion;
mod plane;
pub mod ranges;
mod validate;

pub use plane::{MiddlePlacement, PlaneConfig, PlaneWheelConfig, Rolling, TransitionScheme};

pub(crate) use validate::whole_divisions;

/// The spelling of a config value as the TOML has it: `"mid_span"` for
/// `MiddlePlacement::MidSpan` (quoted, as a string value is written), for error messages.
pub fn config_name<T: Serialize>(v: &T) -> String {
    match toml::Value::try_from(v) {
        Ok(toml::Value::String(s)) => format!("{s:?}"),
        Ok(other) => other.to_string(),
        Err(_) => "(unprintable)".into(),
    }
}

/// Largest number of wheels of a run (and of a step message).
pub const MAX_WHEELS: usize = 8;

/// Label of wheel `i` of `n` in file columns and plots: `""` for a single wheel, `front` and
/// `back` for two, `wheel<i>` otherwise.
pub fn wheel_label(i: usize, n: usize) -> String {
    match (n, i) {
        (1, _) => String::new(),
        (2, 0) => "front".into(),
        (2, _) => "back".into(),
        _ => format!("wheel{i}"),
    }
}

use serde::{Deserialize, Serialize};
use std::path::Path;

pub use error::{ConfigError, ConfigValue};

/// The default case, `launch_configs/beam_single_21.toml`, embedded so that `railvib run` works
/// from any directory.
pub const DEFAULT_CONFIG_TOML: &str = include_str!("../../launch_configs/beam_single_21.toml");

/// Name under which the embedded default is reported.
pub const DEFAULT_CONFIG_ORIGIN: &str = "<embedded launch_configs/beam_single_21.toml>";

/// A complete run: track, contact, vehicle, motion, integration, analysis and output settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Case name, used for the run folder name; letters, digits, `_`, `-`, `.` (default
    /// `"beam_single_21"`).
    pub name: String,
    /// Free text describing the case (default empty).
    pub description: String,
    /// Track model.
    pub track: TrackConfig,
    /// Wheel-rail contact law.
    pub contact: ContactConfig,
    /// Vehicle model.
    pub vehicle: VehicleConfig,
    /// Wheel motion along the track.
    pub motion: MotionConfig,
    /// Time integration.
    pub integration: IntegrationConfig,
    /// Post-processing window and spectral analysis.
    pub analysis: AnalysisConfig,
    /// What is written to the run folder.
    pub output: OutputConfig,
    /// Frequency-domain response of the track (`railvib receptance`).
    pub receptance: ReceptanceConfig,
    /// How track and vehicle are coupled (processes, waiting, timeouts).
    pub coupling: CouplingConfig,
    /// Live telemetry (ROS 2) and the run's MCAP log.
    pub telemetry: TelemetryConfig,
    /// Irregularities of the rail and the wheels (`[[excitation]]`, default none: smooth
    /// surfaces, the sleepers' passing the only excitation); see [`excitation`].
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub excitation: Vec<excitation::Excitation>,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            name: "beam_single_21".into(),
            description: String::new(),
            track: TrackConfig::default(),
            contact: ContactConfig::default(),
            vehicle: VehicleConfig::default(),
            motion: MotionConfig::default(),
            integration: IntegrationConfig::default(),
            analysis: AnalysisConfig::default(),
            output: OutputConfig::default(),
            receptance: ReceptanceConfig::default(),
            coupling: CouplingConfig::default(),
            telemetry: TelemetryConfig::default(),
            excitation: Vec::new(),
        }
    }
}

/// Where track and vehicle run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TransportKind {
    /// Two child processes (`railvib track`, `railvib vehicle`) over iceoryx2 shared memory.
    Processes,
    /// Both nodes in one process, exchanging the same messages by direct calls.
    InProcess,
}

/// How a node waits for its peer's next message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WaitStrategy {
    /// Spin on the subscriber (lowest latency; needs a free core per process).
    Busy,
    /// Sleep on an iceoryx2 event until the peer notifies (no CPU while waiting).
    Event,
    /// Spin for `spin_time`, then sleep on the event.
    Hybrid,
}

/// Where the stepping threads of a two-process run go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// `shared_core` for the beam track with railvib's own vehicle, exchanging every solver
    /// step, when the run may use exactly two CPUs; `separate_cores` otherwise (with a
    /// communication step the vehicle sleeps between exchanges, and pinned to a rail
    /// thread's CPU it would wake late: 1.65× the in-process wall time at 20 µs, against
    /// 1.08× unpinned).
    Auto,
    /// Two rail threads, each pinned to one of the first two CPUs the process may use; the
    /// vehicle process is pinned to the second rail thread's CPU, and the two hand that CPU to
    /// each other once per step (the rail thread yields after its range, the vehicle yields
    /// while it waits). Both rail ranges run and the vehicle keeps no core spinning.
    SharedCore,
    /// No pinning: the vehicle process keeps a core of its own for its wait, the track uses
    /// `track_threads`.
    SeparateCores,
}

/// Which side owns each wheel's interface body at the track–vehicle cut (the rigid wheel on
/// the beam track, the axle body on the plane track).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CouplingInterface {
    /// The vehicle owns the body and sends its state at each exchange; the track computes the
    /// interface force at each of its sub-steps from a predicted trajectory (the body
    /// integrated on the track side with the vehicle's other forces held) and returns the
    /// impulse-averaged force.
    Contact,
    /// The body lives in the track process, so the stiff contact loop is solved inside the
    /// track's solver; the vehicle sends the force its suspension and loads put on the body
    /// and prescribes the body's returned state on its side.
    Axle,
}

/// Track-vehicle coupling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CouplingConfig {
    /// Communication step H [s]: the simulated time between two exchanges of track and
    /// vehicle (default 1e-4, chosen from `tools/coupling_study.sh`: with `"axle"` the
    /// default case's force statistics stay within 5e-6 of the per-step lockstep and the two
    /// processes cost about what one does). 0: the solver step, one exchange per track step;
    /// with `interface = "contact"` that is the per-step lockstep bit for bit. Otherwise the track takes m = ⌈H/Δt⌉ steps of
    /// H/m per exchange (Δt its stable step; the remainder is absorbed by shortening the
    /// step, never by a partial step). The vehicle steps with the track's Δt under the
    /// `contact` interface and with ⌈H/Δt_v⌉ steps of its own stable step Δt_v under `axle`.
    /// 0 ≤ H ≤ the shortest period the coupling must resolve (`contact`: the wheel on the
    /// contact stiffness over 8 exchanges, ≈ 0.49 ms in the default case; `axle`: the wheel
    /// on its primary suspension or the sleeper-passing period, ≈ 28.6 ms; see
    /// `coupling::exchange::communication_step_limit`), in whole nanoseconds. The run ends at
    /// the exchange nearest `motion.end_time`.
    pub communication_step: f64,
    /// `"axle"` (default) or `"contact"`: which side owns each wheel's interface body (see
    /// [`CouplingInterface`]).
    pub interface: CouplingInterface,
    /// `"processes"` (default: track and vehicle as two child processes over iceoryx2) or
    /// `"in_process"`. Results are bit-identical.
    pub transport: TransportKind,
    /// Waiting strategy of both nodes, `"busy"`, `"event"` or `"hybrid"` (default `"hybrid"`).
    pub wait: WaitStrategy,
    /// Spin budget of the hybrid strategy before sleeping [s], 0 ≤ spin_time ≤ 0.1 (default
    /// 2e-4; a step of the default case takes about 1e-5 s, so a running peer never lets the
    /// other side fall asleep). Adaptive: a side whose waits outlast the budget (the peer's
    /// step is longer, e.g. the plane track's ~1.4 ms) halves it after each such wait, so it
    /// stops taking a core the peer needs, and gets it back when an answer comes in time.
    pub spin_time: f64,
    /// A peer that sends nothing for this long ends the run with a timeout error [s],
    /// 0.1 ≤ peer_timeout ≤ 3600 (default 10). A peer that dies is noticed within 0.2 s
    /// whatever this is.
    pub peer_timeout: f64,
    /// Time the track waits for a vehicle to say hello, and a vehicle for the track's welcome
    /// [s], 0.1 ≤ connect_timeout ≤ 3600 (default 60).
    pub connect_timeout: f64,
    /// Track solver threads when the nodes run as separate processes, 1 ≤ track_threads ≤
    /// 64. Default for the beam track: one core is left to the vehicle process, so
    /// min(integration.threads, available cores − 1), at least 1 (1 on a 2-core machine); for
    /// the plane track, whose element loop dwarfs the vehicle, and with a communication step,
    /// where the vehicle sleeps between its rare exchanges, `integration.threads`. The
    /// in-process transport uses `integration.threads`. Results are bit-identical for every
    /// thread count.
    pub track_threads: Option<usize>,
    /// Where the stepping threads of a two-process run go: `"auto"` (default), `"shared_core"`
    /// or `"separate_cores"` (see [`Placement`]). `railvib run --vehicle external` resolves
    /// `"auto"` to `"separate_cores"`. Results are bit-identical for every placement.
    pub placement: Placement,
    /// Share of the rail nodes the track's main thread sweeps under `shared_core` placement,
    /// 0.5 ≤ shared_core_main_share ≤ 0.95 (default 0.65): the other rail thread shares its
    /// CPU with the vehicle, so it gets the smaller range.
    pub shared_core_main_share: f64,
}

/// A resolved [`Placement`]: the CPUs of the stepping threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CorePlan {
    /// The track's main thread on `main`; the second rail thread and the vehicle on `shared`.
    Shared {
        /// CPU of the track's main thread.
        main: usize,
        /// CPU of the second rail thread and the vehicle's stepping thread.
        shared: usize,
    },
    /// No pinning.
    Separate,
}

impl std::fmt::Display for CorePlan {
    /// `shared core: track on CPUs 0+1, vehicle on CPU 1` or `separate cores`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CorePlan::Shared { main, shared } => write!(
                f,
                "shared core: track on CPUs {main}+{shared}, vehicle on CPU {shared}"
            ),
            CorePlan::Separate => f.write_str("separate cores"),
        }
    }
}

impl CouplingConfig {
    /// The placement of a two-process run on this machine: `auto` resolved for the `plane`
    /// or beam track, the CPUs of `shared_core`. `shared_core` needs two CPUs this process
    /// may use; an explicit `shared_core` with fewer is an error naming the field.
    pub fn core_plan(&self, plane: bool) -> Result<CorePlan, ConfigError> {
        let cpus = crate::platform::allowed_cpus();
        match self.placement {
            Placement::SeparateCores => Ok(CorePlan::Separate),
            Placement::Auto if plane || self.communication_step > 0.0 || cpus.len() != 2 => {
                Ok(CorePlan::Separate)
            }
            Placement::Auto | Placement::SharedCore => match cpus[..] {
                [main, shared, ..] => Ok(CorePlan::Shared { main, shared }),
                _ => Err(ConfigError::range(
                    "coupling.placement",
                    "\"shared_core\"",
                    format!(
                        "\"shared_core\" only where the process may run on two CPUs or more \
                         (this one may run on {}); otherwise \"auto\" or \"separate_cores\"",
                        cpus.len()
                    ),
                )),
            },
        }
    }

    /// Track solver threads of a two-process run (see [`CouplingConfig::track_threads`]):
    /// two under a shared-core `plan`.
    pub fn resolved_track_threads(
        &self,
        integration_threads: usize,
        plane: bool,
        plan: CorePlan,
    ) -> usize {
        self.track_threads.unwrap_or_else(|| {
            if plane || self.communication_step > 0.0 {
                return integration_threads;
            }
            if let CorePlan::Shared { .. } = plan {
                return 2;
            }
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            integration_threads.min(cores.saturating_sub(1)).max(1)
        })
    }
}

impl Default for CouplingConfig {
    fn default() -> Self {
        Self {
            communication_step: 1e-4,
            interface: CouplingInterface::Axle,
            transport: TransportKind::Processes,
            wait: WaitStrategy::Hybrid,
            spin_time: 2e-4,
            peer_timeout: 10.0,
            connect_timeout: 60.0,
            track_threads: None,
            placement: Placement::Auto,
            shared_core_main_share: 0.65,
        }
    }
}

/// Which track model is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackModelKind {
    /// Timoshenko rail on discrete pad–sleeper–ballast supports.
    Beam,
    /// Plane continuum (Q4) rail, pads and sleepers on ballast springs; see [`PlaneConfig`].
    /// Mesh, statics and frequency response (`railvib mesh`, `railvib contact`, `railvib
    /// receptance`), and rolling runs (`railvib run`, with `track.plane.middle_placement =
    /// "path"`): the deformable wheel lives in the track process, coupled at the axle.
    Plane,
}

/// Track: rail section and material, supports, mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackConfig {
    /// Track model, `"beam"` or `"plane"` (default `"beam"`).
    pub model: TrackModelKind,
    /// Rail (UIC60) section and material.
    pub rail: RailConfig,
    /// Discrete supports: pads, sleepers, ballast, and the track length.
    pub support: SupportConfig,
    /// Rail discretisation (beam model).
    pub mesh: MeshConfig,
    /// Plane continuum model: geometry, materials, mesh.
    pub plane: PlaneConfig,
}

impl Default for TrackConfig {
    fn default() -> Self {
        Self {
            model: TrackModelKind::Beam,
            rail: RailConfig::default(),
            support: SupportConfig::default(),
            mesh: MeshConfig::default(),
            plane: PlaneConfig::default(),
        }
    }
}

/// Rail as a Timoshenko beam in the vertical plane (UIC60 defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RailConfig {
    /// Young's modulus E [Pa], in [1e9, 1e13] (default 2.1e11).
    pub youngs_modulus: f64,
    /// Shear modulus G [Pa], in [1e8, 1e13] (default 8.0769e10).
    pub shear_modulus: f64,
    /// Density ρ [kg/m³], in [100, 30000] (default 7850).
    pub density: f64,
    /// Cross-section area A [m²], in [1e-5, 0.1] (default 7.823e-3).
    pub area: f64,
    /// Second moment of area for vertical bending I [m⁴], in [1e-9, 0.01] (default 3.155e-5).
    pub second_moment: f64,
    /// Timoshenko shear coefficient κ [-], in [0.05, 1] (default 0.4, the value the railway
    /// literature uses for UIC60 in vertical bending; the study does not state its value).
    /// Sections range from about 0.2 (thin-walled I) to 0.9 (solid); below 0.05 the shear
    /// stiffness κGA is no longer a rail's, and near 1e-20 the stiffness matrix turns
    /// indefinite in double precision.
    pub shear_coefficient: f64,
    /// Mass-proportional rail damping α [1/s] (force −α·m·v on every rail DOF), in [0, 10000] (default 0:
    /// the rail has no material damping).
    pub mass_damping: f64,
}

impl Default for RailConfig {
    fn default() -> Self {
        Self {
            youngs_modulus: 2.1e11,
            shear_modulus: 8.0769e10,
            density: 7850.0,
            area: 7.823e-3,
            second_moment: 3.155e-5,
            shear_coefficient: 0.4,
            mass_damping: 0.0,
        }
    }
}

/// Discrete supports and track length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupportConfig {
    /// Sleeper spacing d [m], in [0.1, 5] (default 0.7).
    pub sleeper_spacing: f64,
    /// Number of sleeper bays, in [2, 1000] (default 69, i.e. 70 sleepers).
    pub bays: usize,
    /// Free rail length beyond each end sleeper [m], 0 ≤ overhang ≤ 10·d (default 0: the rail
    /// ends over the end sleepers, x = 0 … bays·d).
    pub overhang: f64,
    /// Rail pad stiffness k_p [N/m], in [1e5, 1e11] (default 2.0e8).
    pub pad_stiffness: f64,
    /// Rail pad damping c_p [N·s/m], in [0, 1e7] (default 4.8e4).
    pub pad_damping: f64,
    /// Sleeper mass per rail M_s [kg], in [1, 10000] (default 150).
    pub sleeper_mass: f64,
    /// Ballast stiffness k_b per sleeper [N/m], in [1e5, 1e11] (default 4.0e7).
    pub ballast_stiffness: f64,
    /// Ballast damping c_b per sleeper [N·s/m], in [0, 1e7] (default 4.3e4).
    pub ballast_damping: f64,
}

impl Default for SupportConfig {
    fn default() -> Self {
        Self {
            sleeper_spacing: 0.7,
            bays: 69,
            overhang: 0.0,
            pad_stiffness: 2.0e8,
            pad_damping: 4.8e4,
            sleeper_mass: 150.0,
            ballast_stiffness: 4.0e7,
            ballast_damping: 4.3e4,
        }
    }
}

impl SupportConfig {
    /// Length of the supported track, first to last sleeper [m]: `bays · sleeper_spacing`.
    pub fn supported_length(&self) -> f64 {
        self.bays as f64 * self.sleeper_spacing
    }
}

/// Rail mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshConfig {
    /// Rail element length L [m], in [1e-4, 5] and at most the sleeper spacing, must divide the sleeper spacing (and the overhang) into a
    /// whole number of elements (default 4.375e-3, 160 elements per bay).
    pub element_size: f64,
}

impl Default for MeshConfig {
    fn default() -> Self {
        Self {
            element_size: 4.375e-3,
        }
    }
}

/// Wheel-rail contact (beam model): Hertz spring with loss of contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactConfig {
    /// Hertz constant C_H [N/m^1.5] in F = C_H·δ^1.5, in [1e9, 1e13] (default 9.37e10, a 0.46 m wheel on a
    /// 0.30 m rail crown radius).
    pub hertz_constant: f64,
    /// Length along the rail over which the wheel load is spread uniformly [m], 0 ≤ patch ≤
    /// 0.1 (default 0: a point contact). A patch of a few elements (the wheel-rail contact is
    /// ≈ 12 mm long at 100 kN) smooths the mesh-passing ripple at V/h; the interpolation of the
    /// rail displacement uses the same weights, so the coupling stays work-consistent.
    pub patch_length: f64,
    /// How the contact force loads the beam track, `"moving"` (default: the force moves along
    /// the rail with the wheel, the study's model) or `"stationary"` (the comparison model of
    /// the study's §2 and Fig. 5, after Wu and Thompson: the track's response at
    /// `stationary_points` fixed points of one sleeper span, interpolated at the wheel's place
    /// in the span, without the moving load's convection; see [`ContactLoad`]). `"stationary"`
    /// needs the beam track (`track.model = "beam"`) and one wheel (`vehicle.model =
    /// "single_wheel"`), and costs `stationary_points` times the moving model's stepping.
    /// Written to the resolved config only when it is not the default.
    #[serde(skip_serializing_if = "ContactLoad::is_moving")]
    pub load: ContactLoad,
    /// Number n of fixed load points in one sleeper span of the `"stationary"` load [-],
    /// 2 ≤ n ≤ 48 (default 12, the study's "e.g., n = 12") and at most the rail elements of a
    /// span: the points x_k = x_s + k·d/n, k = 0 … n − 1, from the sleeper x_s the wheel
    /// stands over at the start, each on its nearest rail node (exactly k·d/n where n divides
    /// the span's elements, e.g. n = 4, 8, 16, 32 on the default mesh; within half an element
    /// otherwise), so that every copy sees the mesh alike. Ignored by the `"moving"` load.
    /// Written to the resolved config only when it is not the default.
    #[serde(skip_serializing_if = "ContactConfig::is_default_points")]
    pub stationary_points: usize,
}

/// Default of [`ContactConfig::stationary_points`].
pub const DEFAULT_STATIONARY_POINTS: usize = 12;

/// Range of [`ContactConfig::stationary_points`].
pub const STATIONARY_POINTS_RANGE: std::ops::RangeInclusive<usize> = 2..=48;

impl ContactConfig {
    fn is_default_points(n: &usize) -> bool {
        *n == DEFAULT_STATIONARY_POINTS
    }
}

/// How the wheel's contact force loads the beam track (`contact.load`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactLoad {
    /// The force moves along the rail with the wheel, distributed with the element's shape
    /// functions at the wheel's position (the study's beam model).
    #[default]
    Moving,
    /// Wu and Thompson's model as the study compares it (§2, Fig. 5): n copies of the track,
    /// copy k loaded by the whole contact force at the fixed point x_k of one sleeper span;
    /// the wheel sees the copies' rail displacement interpolated linearly at its place in the
    /// span (the track taken as periodic from span to span). Exactly "point receptances at n
    /// positions in a span, interpolated", in the time domain, on the same finite track; no
    /// moving-load (convection, Doppler) effect.
    Stationary,
}

impl ContactLoad {
    fn is_moving(&self) -> bool {
        *self == ContactLoad::Moving
    }

    /// The config spelling, `"moving"` or `"stationary"`.
    pub fn name(self) -> &'static str {
        match self {
            ContactLoad::Moving => "moving",
            ContactLoad::Stationary => "stationary",
        }
    }
}

impl Default for ContactConfig {
    fn default() -> Self {
        Self {
            hertz_constant: 9.37e10,
            patch_length: 0.0,
            load: ContactLoad::Moving,
            stationary_points: DEFAULT_STATIONARY_POINTS,
        }
    }
}

/// Which vehicle model runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VehicleModelKind {
    /// One wheel mass, primary suspension, sprung mass with a dead force.
    SingleWheel,
    /// Two wheels under a Timoshenko-beam bogie frame, a secondary suspension at the frame
    /// centre and the car body (sprung mass with a dead force); see [`BogieConfig`].
    Bogie,
    /// Two independent single wheels at ±`bogie.wheel_base`/2, each with its primary suspension
    /// and half of the sprung mass and dead force, coupled only through the rail: the
    /// bogie's reference without frame and secondary suspension.
    TwoSingleWheels,
}

/// Vehicle: wheels, primary suspension, sprung mass and dead force (and, for the bogie, the
/// frame and the secondary suspension in `[vehicle.bogie]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleConfig {
    /// Vehicle model, `"single_wheel"` (default), `"bogie"` (two wheels under a bogie frame,
    /// study §4.3) or `"two_single_wheels"` (the same two wheels without frame).
    pub model: VehicleModelKind,
    /// Wheel (unsprung) mass M_w of each wheel [kg], in [1, 10000] (default 561).
    pub wheel_mass: f64,
    /// Primary suspension stiffness of each wheel [N/m], in [1000, 1e10] (default 6.65e5).
    pub primary_stiffness: f64,
    /// Primary suspension damping of each wheel [N·s/m], in [0, 1e7] (default 1.5e4).
    pub primary_damping: f64,
    /// Sprung mass M_c [kg], in [1, 1e6]. Default 1.0e4 for `single_wheel`; 2.0e4 for `bogie` and
    /// `two_single_wheels` (the car
    /// body carried by the bogie: twice the single-wheel mass, so that each of the two wheels
    /// carries the single-wheel case's load).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sprung_mass: Option<f64>,
    /// Dead force W on the sprung mass, acting downwards [N], in [0, 1e7]. Default 1.0e5 for
    /// `single_wheel`; 2.0e5 for `bogie` and `two_single_wheels` (each wheel then carries
    /// 100 kN, as the single wheel).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dead_force: Option<f64>,
    /// Bogie frame, wheel base and secondary suspension (used by `model = "bogie"`; the wheel
    /// base also by `"two_single_wheels"`).
    pub bogie: BogieConfig,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            model: VehicleModelKind::SingleWheel,
            wheel_mass: 561.0,
            primary_stiffness: 6.65e5,
            primary_damping: 1.5e4,
            sprung_mass: None,
            dead_force: None,
            bogie: BogieConfig::default(),
        }
    }
}

impl VehicleConfig {
    /// Number of wheels of the model.
    pub fn n_wheels(&self) -> usize {
        match self.model {
            VehicleModelKind::SingleWheel => 1,
            VehicleModelKind::Bogie | VehicleModelKind::TwoSingleWheels => 2,
        }
    }

    /// Sprung mass [kg]: the configured value or the model's default.
    pub fn sprung_mass(&self) -> f64 {
        self.sprung_mass.unwrap_or(match self.model {
            VehicleModelKind::SingleWheel => 1.0e4,
            VehicleModelKind::Bogie | VehicleModelKind::TwoSingleWheels => 2.0e4,
        })
    }

    /// Dead force [N]: the configured value or the model's default.
    pub fn dead_force(&self) -> f64 {
        self.dead_force.unwrap_or(match self.model {
            VehicleModelKind::SingleWheel => 1.0e5,
            VehicleModelKind::Bogie | VehicleModelKind::TwoSingleWheels => 2.0e5,
        })
    }

    /// Offsets of the wheels from the point the motion prescribes, leading wheel first [m]:
    /// `[0]` for the single wheel, `[+b/2, −b/2]` about the frame centre for the bogie.
    pub fn wheel_offsets(&self) -> Vec<f64> {
        match self.model {
            VehicleModelKind::SingleWheel => vec![0.0],
            VehicleModelKind::Bogie | VehicleModelKind::TwoSingleWheels => {
                let h = 0.5 * self.bogie.wheel_base;
                vec![h, -h]
            }
        }
    }

    /// Fills the model-dependent defaults in, so that the resolved configuration is explicit.
    pub fn resolve_defaults(&mut self) {
        self.sprung_mass = Some(self.sprung_mass());
        self.dead_force = Some(self.dead_force());
    }
}

/// The two-wheel vehicle's bogie frame (a Timoshenko beam of solid circular section; defaults
/// are the CW-200 frame of the study's Table 5), its wheel base and its secondary suspension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BogieConfig {
    /// Distance between the two wheels [m], > 0 and < `frame_length` (default 2.5). The wheels
    /// and their primary suspensions sit at ±wheel_base/2 from the frame centre.
    pub wheel_base: f64,
    /// Secondary suspension stiffness between the frame centre and the car body [N/m], in
    /// [1000, 1e10] (default 3.5e5).
    pub secondary_stiffness: f64,
    /// Secondary suspension damping [N·s/m], in [0, 1e7] (default 8.0e4).
    pub secondary_damping: f64,
    /// Frame length [m], in (0, 20] (default 3.2).
    pub frame_length: f64,
    /// Radius of the frame's solid circular section [m], in [0.001, 1] (default 0.109).
    pub frame_radius: f64,
    /// Young's modulus of the frame [Pa], in [1e9, 1e15] (default 2.0e11; the top of the
    /// range stands for a rigid frame).
    pub frame_youngs_modulus: f64,
    /// Poisson's ratio of the frame [-], in (−1, 0.5) (default 0.28).
    pub frame_poisson_ratio: f64,
    /// Density of the frame [kg/m³], in [100, 30000] (default 4540.4; the frame then weighs 542 kg, the
    /// study's 545 kg to the three digits of its radius).
    pub frame_density: f64,
    /// Timoshenko elements along the frame, 2 ..= 1024 (default 64: 5 cm, the wheels at
    /// ±1.25 m on nodes).
    pub frame_elements: usize,
}

impl Default for BogieConfig {
    fn default() -> Self {
        Self {
            wheel_base: 2.5,
            secondary_stiffness: 3.5e5,
            secondary_damping: 8.0e4,
            frame_length: 3.2,
            frame_radius: 0.109,
            frame_youngs_modulus: 2.0e11,
            frame_poisson_ratio: 0.28,
            frame_density: 4540.4,
            frame_elements: 64,
        }
    }
}

/// Speed profile of the wheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedProfile {
    /// Uniform acceleration from rest to `speed` over `ramp_time`, then constant to `end_time`.
    Study,
    /// Constant `speed` from t = 0 to `end_time`.
    Constant,
}

/// Wheel motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotionConfig {
    /// Speed profile, `"study"` or `"constant"` (default `"study"`).
    pub profile: SpeedProfile,
    /// Travel speed V [m/s], in [0, 200] (default 21). May be 0 only with `"constant"` (a standing wheel).
    pub speed: f64,
    /// Acceleration time t₁ of the `"study"` profile [s], 0 < t₁ < end_time (default 0.2).
    /// Ignored by `"constant"`.
    pub ramp_time: f64,
    /// End of the run t₂ [s], in (0, 100] (default 0.3); the run may take at most
    /// 2·10⁸ solver steps (`config::ranges::MAX_SOLVER_STEPS`).
    pub end_time: f64,
    /// Wheel position at t = 0 [m], measured from the first sleeper (x = 0). Default: the sleeper
    /// that centres the whole path on the track. The path must stay on the supported track.
    pub start_x: Option<f64>,
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self {
            profile: SpeedProfile::Study,
            speed: 21.0,
            ramp_time: 0.2,
            end_time: 0.3,
            start_x: None,
        }
    }
}

/// Time integration scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SchemeKind {
    /// Explicit central differences with lumped masses.
    CentralDifference,
    /// The beam track on its reduced modal basis: modes to `integration.modal_max_frequency`,
    /// stepped exactly as complex modes, with a static correction and the contact solved
    /// implicitly at each step (the vehicle stays explicit). Beam track only.
    Modal,
    /// The beam track's full mesh on the implicit Newmark average-acceleration scheme
    /// (optionally HHT-α damped, `integration.hht_alpha`), its step matrix factorised once, with
    /// the contact solved implicitly at each step (the vehicle stays explicit): the implicit
    /// reference of the modal scheme. Beam track only.
    Newmark,
}

/// Time integration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegrationConfig {
    /// Scheme, `"central_difference"` (default), `"modal"` or `"newmark"` (both beam track
    /// only, with the moving load; their steps are at most their accuracy limits, 25 µs for
    /// `"modal"` and 20 µs for `"newmark"`, their defaults).
    pub scheme: SchemeKind,
    /// The HHT α of the `"newmark"` scheme, in [-1/3, 0] (default 0: the average-acceleration
    /// rule, no numerical damping; below 0 the highest frequencies are damped). Unused by the
    /// other schemes.
    pub hht_alpha: f64,
    /// Let the `"modal"` and `"newmark"` schemes run at a `time_step` above their accuracy
    /// limits (default false: refused). For accuracy studies: the results are then outside
    /// the accuracy the README's study establishes.
    pub beyond_accuracy_limit: bool,
    /// Highest undamped frequency the `"modal"` scheme keeps [Hz], in [2000, 20000] (default
    /// 5000), and with the modal scheme at least twice `analysis.band[1]`. The modes above it
    /// answer quasi-statically (the static correction). Unused by the other schemes.
    pub modal_max_frequency: f64,
    /// Fraction of the stable step used when `time_step` is not given, in (0, 1] (default 0.9).
    pub safety_factor: f64,
    /// Fixed time step Δt [s], in [1e-9, 0.001] and ≤ the stable limit the model reports. Default: the stable
    /// limit × `safety_factor`.
    pub time_step: Option<f64>,
    /// Apply gravity to every mass (default false: the dead force stands for the weight).
    pub gravity: bool,
    /// Gravitational acceleration g [m/s²], in (0, 100] (default 9.81). Used only with `gravity = true`.
    pub gravity_acceleration: f64,
    /// Worker threads for the track solver, 1 ≤ threads ≤ 64 (default 2). Results are
    /// bit-identical for every thread count.
    pub threads: usize,
    /// Multi-rate stepping of the plane track (subcycling), in [0, 6] (default 0: every
    /// element and node at the run's step Δt). With L > 0 each track DOF gets the level
    /// l ≤ L whose step 2ˡ Δt is at most 0.9 × the smallest own stable step of the elements
    /// at it and 2/√ of its Gershgorin bound, levels graded so that the DOFs of an element
    /// are at most one level apart; each element steps at the lowest level of its DOFs and
    /// gives them an impulse of its force times 2ˡ Δt every 2ˡ steps (an asynchronous
    /// step), and each DOF moves on at its velocity between impulses. The wheels, the
    /// running surface and the ballast DOFs stay at Δt. L above the level the coarsest
    /// elements reach is refused. Plane track only. Results are bit-identical for every
    /// thread count, and differ from single-rate stepping at the discretisation's order.
    pub subcycling_levels: usize,
}

impl Default for IntegrationConfig {
    fn default() -> Self {
        Self {
            scheme: SchemeKind::CentralDifference,
            modal_max_frequency: 5000.0,
            hht_alpha: 0.0,
            beyond_accuracy_limit: false,
            safety_factor: 0.9,
            time_step: None,
            gravity: false,
            gravity_acceleration: 9.81,
            threads: 2,
            subcycling_levels: 0,
        }
    }
}

/// Spectral window applied before the FFT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpectrumWindow {
    /// No taper (exact amplitudes for periodic signals sampled over whole periods).
    Rectangular,
    /// Hann taper, amplitude-corrected (factor 2).
    Hann,
}

/// Analysis window and spectra.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisConfig {
    /// Start of the analysis window [s], 0 ≤ start < end (default: `ramp_time` for the study
    /// profile, end_time/2 for the constant profile).
    pub window_start: Option<f64>,
    /// End of the analysis window [s], start < end ≤ end_time (default: `end_time`).
    pub window_end: Option<f64>,
    /// Number of sleeper-passing harmonics reported in the summary, 1 ≤ n ≤ 20 (default 3).
    pub harmonics: usize,
    /// Window applied before the FFT, `"rectangular"` or `"hann"` (default `"rectangular"`).
    pub spectrum_window: SpectrumWindow,
    /// Cut-off of the contact force's high-frequency figures in the summary [Hz], 0 < f ≤
    /// 100 000 (default 200: above the sleeper-passing line and its first harmonics at the
    /// study's speeds). Every spectral bin at or below it is removed, so a window shorter than
    /// 1/f loses only its mean.
    pub high_pass_frequency: f64,
    /// Band searched for the contact force's largest high-frequency line [Hz], `[low, high]`
    /// with 0 ≤ low < high (default `[600, 1200]`: the pinned-pinned region).
    pub band: [f64; 2],
}

impl Default for AnalysisConfig {
    fn default() -> Self {
        Self {
            window_start: None,
            window_end: None,
            harmonics: 3,
            spectrum_window: SpectrumWindow::Rectangular,
            high_pass_frequency: 200.0,
            band: [600.0, 1200.0],
        }
    }
}

impl AnalysisConfig {
    /// The window `[start, end]` [s] after defaults: `window_start` or, by default, the ramp
    /// time of the `"study"` profile or half the end time of the `"constant"` one;
    /// `window_end` or, by default, the end time of `motion`.
    pub fn window(&self, motion: &MotionConfig) -> (f64, f64) {
        let start = self.window_start.unwrap_or(match motion.profile {
            SpeedProfile::Study => motion.ramp_time,
            SpeedProfile::Constant => 0.5 * motion.end_time,
        });
        let end = self.window_end.unwrap_or(motion.end_time);
        (start, end)
    }
}

/// Run-folder contents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Sample rate of `timeseries.csv` (and of `vehicle.csv`, over the exchanges) [Hz], in
    /// (0, 1e12] (default 20000; above 1/Δt every step is recorded; the run's recorders may
    /// reserve at most 4 GiB, `config::ranges::MAX_RECORDER_BYTES`). The row of sample k is the
    /// step nearest to k/rate (`telemetry::SAMPLING_RULE`): the mean rate is exact, each row
    /// within Δt/2 of k/rate; `summary.json` → `sample_rates` reports every stream's rate.
    pub timeseries_rate: f64,
    /// Highest frequency written to `spectrum.csv` [Hz], in (0, 1e7] (default 10000). The spectrum is
    /// computed from every step of the window, so there is no aliasing below it.
    pub spectrum_max_frequency: f64,
    /// Render the run's plots (default true).
    pub plots: bool,
    /// Format of the plots: `"png"` (default; 1200×700 bitmaps) or `"svg"` (vector, for
    /// papers and zooming; text stays text).
    pub plot_format: PlotFormat,
}

/// Format of the plots a run writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlotFormat {
    /// PNG bitmaps.
    #[default]
    Png,
    /// SVG vector graphics.
    Svg,
}

impl PlotFormat {
    /// File extension of the format, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Png => "png",
            Self::Svg => "svg",
        }
    }
}

impl OutputConfig {
    /// File name of the plot `stem` in the configured format (`contact_force.svg`).
    pub fn plot_name(&self, stem: &str) -> String {
        format!("{stem}.{}", self.plot_format.extension())
    }
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            timeseries_rate: 20_000.0,
            spectrum_max_frequency: 10_000.0,
            plots: true,
            plot_format: PlotFormat::Png,
        }
    }
}

/// Telemetry: what is sampled, how often, and where it goes (ROS 2 topics, `telemetry.mcap`).
///
/// Rates are in simulation time: sample k of a signal at rate r is the step nearest to k/r
/// (`telemetry::SAMPLING_RULE`; every step when r·Δt ≥ 1), so the mean rate is r exactly
/// although Δt does not divide 1/r; the vehicle's signals are sampled over the exchanges.
/// `summary.json` → `sample_rates` and the MCAP metadata record `railvib.sample_rates` give
/// each topic's actual rate. The solver hands samples to a telemetry thread through a bounded channel
/// and never waits for it: a full channel drops the sample, and the summary counts the drops.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TelemetryConfig {
    /// Write `telemetry.mcap` into the run folder (default true).
    pub mcap: bool,
    /// Contact signals (`ContactState`, one per wheel) [Hz], 1 ≤ rate ≤ 1e7 (default 10000).
    pub contact_rate: f64,
    /// Vehicle body states (`VehicleState`) [Hz], 1 ≤ rate ≤ 1e7 (default 10000).
    pub vehicle_rate: f64,
    /// Rail deflection profiles (`RailProfile`) [Hz], 1 ≤ rate ≤ 1e6 (default 500).
    pub rail_profile_rate: f64,
    /// Run status (`RunStatus`) [Hz], 1 ≤ rate ≤ 1e6 (default 100; one more at the end).
    pub status_rate: f64,
    /// Simulation clock on `/clock` [Hz], 1 ≤ rate ≤ 1e7 (default 1000).
    pub clock_rate: f64,
    /// Length of the rail profile window, centred on the wheels [m], 0 < length ≤ 100
    /// (default 3); clipped to the rail.
    pub rail_profile_length: f64,
    /// Samples in a rail profile, 2 ≤ points ≤ 100000 (default 301).
    pub rail_profile_points: usize,
    /// Capacity of the channel to the telemetry thread [records], 16 ≤ capacity ≤ 1e6
    /// (default 8192).
    pub channel_capacity: usize,
    /// Write `rail_view.mcap`, a Foxglove 3D view of the deformed rail (`foxglove.SceneUpdate`
    /// line strip per rail profile), when the MCAP log is written (default true).
    pub rail_view: bool,
    /// Vertical scale of the rail view, 1 ≤ scale ≤ 1e6 (default 1000: 0.1 mm shows as 10 cm).
    pub rail_view_scale: f64,
    /// ROS 2 publishing.
    pub ros: RosConfig,
}

impl Default for TelemetryConfig {
    fn default() -> Self {
        Self {
            mcap: true,
            contact_rate: 10_000.0,
            vehicle_rate: 10_000.0,
            rail_profile_rate: 500.0,
            status_rate: 100.0,
            clock_rate: 1000.0,
            rail_profile_length: 3.0,
            rail_profile_points: 301,
            channel_capacity: 8192,
            rail_view: true,
            rail_view_scale: 1000.0,
            ros: RosConfig::default(),
        }
    }
}

/// Reliability of the ROS 2 publishers. Neither can stall the solver: publishing happens on
/// the telemetry thread, and a reliable writer with a full send window drops instead of
/// waiting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RosReliability {
    /// Best effort: lost samples are not resent.
    BestEffort,
    /// Reliable with `WhenFull::Fail`: resent while the window has room, dropped when full.
    Reliable,
}

/// ROS 2 (DDS) publishing of the telemetry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RosConfig {
    /// Publish to ROS 2 (default true; `--no-ros` turns it off).
    pub enabled: bool,
    /// Namespace of the topics, an absolute ROS name (default `"/railvib"`): topics
    /// `<ns>/contact`, `<ns>/vehicle_state`, `<ns>/rail_profile`, `<ns>/status`; the clock is on
    /// `/clock`.
    pub namespace: String,
    /// DDS domain (ROS_DOMAIN_ID), 0 ≤ domain_id ≤ 232 (default 0).
    pub domain_id: u16,
    /// IP addresses of the network interfaces DDS may use for discovery and data (default
    /// `["127.0.0.1"]`: loopback only, nothing leaves the machine). Non-empty.
    pub interfaces: Vec<String>,
    /// `"best_effort"` (default) or `"reliable"`.
    pub reliability: RosReliability,
    /// History depth of each publisher [samples], 1 ≤ depth ≤ 10000 (default 100).
    pub depth: usize,
}

impl Default for RosConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            namespace: "/railvib".into(),
            domain_id: 0,
            interfaces: vec!["127.0.0.1".into()],
            reliability: RosReliability::BestEffort,
            depth: 100,
        }
    }
}

/// Where the harmonic force acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoadPosition {
    /// Mid-span of the central bay.
    MidSpan,
    /// Above the sleeper nearest the track centre.
    Sleeper,
}

/// What is attached at the loading point in a receptance case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReceptanceCase {
    /// The track alone.
    Track,
    /// The wheel mass rigidly attached at the loading point.
    WheelMass,
    /// The wheel mass on the Hertz spring linearised at the static wheel load.
    Hertz,
}

impl ReceptanceCase {
    /// File-name tag of the case.
    pub fn tag(self) -> &'static str {
        match self {
            ReceptanceCase::Track => "track",
            ReceptanceCase::WheelMass => "wheel_mass",
            ReceptanceCase::Hertz => "hertz",
        }
    }
}

/// Frequency-domain analysis of the beam track under a harmonic point force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReceptanceConfig {
    /// Lowest frequency [Hz], ≥ 0 (default 0).
    pub frequency_min: f64,
    /// Highest frequency [Hz], > frequency_min, ≤ 100000 (default 1200).
    pub frequency_max: f64,
    /// Frequency step [Hz], > 0, at most 10⁶ steps (default 1).
    pub frequency_step: f64,
    /// Loading point, `"mid_span"` of the central bay or above the central `"sleeper"` (default
    /// `"mid_span"`).
    pub load_position: LoadPosition,
    /// Further response points x [m] on the rail (default none).
    pub response_points: Vec<f64>,
    /// Cases, any of `"track"`, `"wheel_mass"`, `"hertz"` (default all three). The wheel mass is
    /// `vehicle.wheel_mass`; the Hertz spring is linearised at `vehicle.dead_force` (plus weights
    /// with gravity).
    pub cases: Vec<ReceptanceCase>,
    /// Amplitude of the harmonic force for the "acceleration under a force" output [N], in
    /// (0, 1e7] (default 1e5).
    pub force_amplitude: f64,
    /// Frequencies [Hz] at which deflection shapes are written, each in [frequency_min,
    /// frequency_max] (default 65, 340, 935: the study's peaks of the beam model). Shapes at
    /// every peak of |acceleration| found in the sweep are written as well.
    pub shape_frequencies: Vec<f64>,
    /// Half-width of the plotted window of the deflection shapes, in sleeper bays, ≥ 1
    /// (default 6; the CSV covers the whole rail).
    pub shape_plot_bays: usize,
}

impl Default for ReceptanceConfig {
    fn default() -> Self {
        Self {
            frequency_min: 0.0,
            frequency_max: 1200.0,
            frequency_step: 1.0,
            load_position: LoadPosition::MidSpan,
            response_points: Vec::new(),
            cases: vec![
                ReceptanceCase::Track,
                ReceptanceCase::WheelMass,
                ReceptanceCase::Hertz,
            ],
            force_amplitude: 1.0e5,
            shape_frequencies: vec![65.0, 340.0, 935.0],
            shape_plot_bays: 6,
        }
    }
}

impl RunConfig {
    /// Gravitational acceleration applied to the masses [m/s²]: `integration.gravity_acceleration`
    /// with `integration.gravity = true`, else 0.
    pub fn gravity(&self) -> f64 {
        if self.integration.gravity {
            self.integration.gravity_acceleration
        } else {
            0.0
        }
    }

    /// Loading point of the receptance analysis [m].
    pub fn receptance_load_x(&self) -> f64 {
        let d = self.track.support.sleeper_spacing;
        let bays = self.track.support.bays;
        match self.receptance.load_position {
            LoadPosition::MidSpan => ((bays / 2) as f64 + 0.5) * d,
            LoadPosition::Sleeper => bays.div_ceil(2) as f64 * d,
        }
    }

    /// Parses TOML text, applies `key=value` overrides (dotted paths, TOML values; a value that
    /// is not valid TOML is taken as a string), and validates the result.
    pub fn from_toml_with_overrides(
        text: &str,
        origin: &str,
        overrides: &[String],
    ) -> Result<Self, ConfigError> {
        Self::from_toml_in(text, origin, overrides, None)
    }

    /// [`RunConfig::from_toml_with_overrides`] with relative file names (the excitation's
    /// CSV files) taken from `base` rather than the working directory.
    pub fn from_toml_in(
        text: &str,
        origin: &str,
        overrides: &[String],
        base: Option<&Path>,
    ) -> Result<Self, ConfigError> {
        let parse_err = |origin: String| {
            move |e: toml::de::Error| ConfigError::Parse {
                origin,
                message: e.to_string(),
            }
        };
        // Parse the text alone first, so that errors in the file carry its line and column.
        let parsed: RunConfig = toml::from_str(text).map_err(parse_err(origin.to_string()))?;
        let mut cfg: RunConfig = if overrides.is_empty() {
            parsed
        } else {
            let mut table: toml::Table = text.parse().map_err(parse_err(origin.to_string()))?;
            for text in overrides {
                apply_override(&mut table, text)?;
            }
            toml::Value::Table(table)
                .try_into()
                .map_err(parse_err(format!("{origin} with --set overrides")))?
        };
        cfg.vehicle.resolve_defaults();
        if let Some(base) = base {
            for e in &mut cfg.excitation {
                e.resolve_paths(base);
            }
        }
        cfg.validate()?;
        Ok(cfg)
    }

    /// Reads a TOML file (see [`RunConfig::from_toml_with_overrides`]).
    pub fn from_file_with_overrides(
        path: &Path,
        overrides: &[String],
    ) -> Result<Self, ConfigError> {
        let bytes = std::fs::read(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
            let start = good.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
            let column = String::from_utf8_lossy(&good[start..]).chars().count() + 1;
            ConfigError::Parse {
                origin: path.display().to_string(),
                message: format!(
                    "not UTF-8 text: invalid byte 0x{:02x} at line {line}, column {column} \
                     (byte offset {}); save the file as UTF-8",
                    e.as_bytes()[good.len()],
                    good.len()
                ),
            }
        })?;
        let base = path.parent().map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        });
        let base = base.and_then(|b| b.canonicalize().ok());
        Self::from_toml_in(
            &text,
            &path.display().to_string(),
            overrides,
            base.as_deref(),
        )
    }

    /// The embedded default case with overrides applied.
    pub fn default_case(overrides: &[String]) -> Result<Self, ConfigError> {
        Self::from_toml_with_overrides(DEFAULT_CONFIG_TOML, DEFAULT_CONFIG_ORIGIN, overrides)
    }

    /// The resolved configuration as TOML, every field explicit.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# cannot serialise: {e}\n"))
    }

    /// Wheel position at t = 0 [m]: `motion.start_x`, or the sleeper that centres the path.
    pub fn start_x(&self) -> f64 {
        if let Some(x) = self.motion.start_x {
            return x;
        }
        let d = self.track.support.sleeper_spacing;
        let length = self.track.support.bays as f64 * d;
        let path = self.path_length();
        let ideal = 0.5 * (length - path);
        let sleeper = (ideal / d).round().max(0.0);
        sleeper * d
    }

    /// Distance travelled by the wheel over the run [m].
    pub fn path_length(&self) -> f64 {
        self.motion.path_length()
    }

    /// The analysis window `[start, end]` [s] after defaults (see [`AnalysisConfig::window`]).
    pub fn analysis_window(&self) -> (f64, f64) {
        self.analysis.window(&self.motion)
    }
}

/// Applies one `a.b.c=value` override to a TOML table.
fn apply_override(table: &mut toml::Table, text: &str) -> Result<(), ConfigError> {
    let err = |message: String| ConfigError::Override {
        text: text.to_string(),
        message,
    };
    let (key, raw) = text
        .split_once('=')
        .ok_or_else(|| err("expected key=value, e.g. motion.speed=42".into()))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(err("empty key".into()));
    }
    let raw = raw.trim();
    let value: toml::Value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = table;
    for (i, part) in parts.iter().enumerate() {
        if part.is_empty() {
            return Err(err(format!("empty segment in key `{key}`")));
        }
        if i + 1 == parts.len() {
            cur.insert(part.to_string(), value);
            return Ok(());
        }
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(err(format!(
                    "`{part}` in `{key}` is a value, not a section"
                )))
            }
        };
    }
    Ok(())
}
