//! The FMU's variables: one table, from which both the model description that `railvib fmu`
//! writes and the value references the FMU library answers to are made, so the two cannot
//! drift apart.

use crate::config::RunConfig;

/// FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// `Real` (FMI 2) / `Float64` (FMI 3).
    Real,
    /// `Integer` (FMI 2) / `Int32` (FMI 3).
    Integer,
    /// `Boolean`.
    Boolean,
    /// `String`.
    String,
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set before initialization, fixed during the run.
    Parameter,
    /// Computed during initialization, fixed during the run.
    CalculatedParameter,
    /// Set by the master before each step.
    Input,
    /// Read by the master after each step.
    Output,
    /// The independent variable (FMI 3 only).
    Independent,
}

/// What a variable means to the FMU (and where its value lives).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The simulation time (FMI 3 independent variable) [s].
    Time,
    /// `coupling.interface`, "axle" or "contact".
    Interface,
    /// `motion.speed` [m/s].
    Speed,
    /// `motion.start_x` [m].
    StartPosition,
    /// The run folder of the track (empty: runs/<name>-<UTC time> under the master's cwd).
    RunFolder,
    /// `telemetry.ros.enabled`.
    Ros,
    /// `coupling.communication_step` [s].
    CommunicationStep,
    /// The track's solver step Δt [s].
    TrackDt,
    /// Track solver steps per exchange m.
    Substeps,
    /// Exchanges of the run (doStep calls to reach `motion.end_time`).
    Exchanges,
    /// Process id of the track.
    TrackPid,
    /// Input of wheel `i`: one of [`WheelInput`].
    In(usize, WheelInput),
    /// Output of wheel `i`: one of [`WheelOutput`].
    Out(usize, WheelOutput),
    /// Static wheel load of wheel `i` [N] (calculated parameter).
    StaticLoad(usize),
    /// Static rail displacement under wheel `i` [m] (calculated parameter).
    StaticZ(usize),
}

/// The inputs of a wheel, in the order of their value references.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WheelInput {
    /// Vertical displacement of the interface body [m]. `contact`: the wheel's state;
    /// `axle`: the state the applied force was taken at, if set for this step (else the
    /// FMU's last `body_z`).
    Z = 0,
    /// Vertical velocity of the interface body [m/s], as [`WheelInput::Z`].
    Vz = 1,
    /// Every force on the interface body but the contact force [N], z up (the primary
    /// suspension force plus the body's weight and dead loads).
    AppliedForce = 2,
    /// Stiffness of the applied force in the body's displacement [N/m].
    AppliedStiffness = 3,
    /// Damping of the applied force in the body's velocity [N·s/m].
    AppliedDamping = 4,
}

/// The outputs of a wheel, in the order of their value references.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WheelOutput {
    /// Contact force, impulse average over the last step [N], compressive ≥ 0.
    Force = 0,
    /// Contact force of the last solver sub-step of the step [N].
    ForceEnd = 1,
    /// Rail displacement under the wheel at the start of the last step [m].
    RailZ = 2,
    /// Rail velocity under the wheel at the start of the last step [m/s].
    RailVz = 3,
    /// Wheel on the rail at the start of the last step.
    InContact = 4,
    /// The track's interface body at the end of the step [m]: `axle`, the wheel itself;
    /// `contact`, the end of the track's predicted trajectory.
    BodyZ = 5,
    /// The interface body's velocity at the end of the step (half a solver step before) [m/s].
    BodyVz = 6,
    /// Wheel position along the track at the end of the step [m].
    X = 7,
}

/// Wheel inputs per wheel.
pub const WHEEL_INPUTS: usize = 5;
/// Wheel outputs per wheel.
pub const WHEEL_OUTPUTS: usize = 8;
/// Value reference of the first wheel's first variable.
pub const WHEEL_BASE: u32 = 100;
/// Value references per wheel.
pub const WHEEL_STRIDE: u32 = 20;

/// Start value of a variable.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// A real.
    Real(f64),
    /// An integer.
    Integer(i32),
    /// A boolean.
    Boolean(bool),
    /// A string.
    String(String),
}

/// One variable of the FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Name (flat naming: `wheel1.force`).
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Base type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Role.
    pub role: Role,
    /// Unit (SI), if any.
    pub unit: Option<&'static str>,
    /// Start value (parameters and inputs; outputs of FMI 2 `calculated` have none).
    pub start: Option<Start>,
    /// Description.
    pub description: String,
}

/// The units the variables use, for the model description: (name, kg, m, s exponents).
pub const UNITS: &[(&str, i32, i32, i32)] = &[
    ("s", 0, 0, 1),
    ("m", 0, 1, 0),
    ("m/s", 0, 1, -1),
    ("N", 1, 1, -2),
    ("N/m", 1, 0, -2),
    ("N.s/m", 1, 0, -1),
];

/// Value reference of wheel `i`'s input `w`.
pub fn input_vr(i: usize, w: WheelInput) -> u32 {
    WHEEL_BASE + WHEEL_STRIDE * i as u32 + w as u32
}

/// Value reference of wheel `i`'s output `w`.
pub fn output_vr(i: usize, w: WheelOutput) -> u32 {
    WHEEL_BASE + WHEEL_STRIDE * i as u32 + WHEEL_INPUTS as u32 + w as u32
}

/// The variable table of the FMU of `cfg` (its wheels, static loads and parameter defaults).
pub fn variables(cfg: &RunConfig) -> Vec<Variable> {
    let vehicle = crate::vehicle::build(cfg);
    let loads = vehicle.static_wheel_loads();
    let n = vehicle.n_wheels();
    let stiff = crate::vehicle::wheel_diagonals(vehicle.as_ref(), &vehicle.stiffness_triplets());
    let damp = crate::vehicle::wheel_diagonals(vehicle.as_ref(), &vehicle.damping_triplets());
    let mut v = Vec::new();
    let mut push = |name: String,
                    vr: u32,
                    ty: VarType,
                    causality: Causality,
                    role: Role,
                    unit: Option<&'static str>,
                    start: Option<Start>,
                    description: String| {
        v.push(Variable {
            name,
            vr,
            ty,
            causality,
            role,
            unit,
            start,
            description,
        })
    };
    use Causality::*;
    use VarType::{Boolean, Integer, Real};
    push(
        "time".into(),
        0,
        Real,
        Independent,
        Role::Time,
        Some("s"),
        None,
        "Simulation time".into(),
    );
    push(
        "interface".into(),
        1,
        VarType::String,
        Parameter,
        Role::Interface,
        None,
        Some(Start::String(
            crate::coupling::messages::InterfaceKind::from(cfg.coupling.interface)
                .name()
                .to_string(),
        )),
        "Interface kind: \"axle\" (the wheel lives in the track; inputs are the forces on it) or \"contact\" (the master owns the wheel; inputs are its z and vz)".into(),
    );
    push(
        "speed".into(),
        2,
        Real,
        Parameter,
        Role::Speed,
        Some("m/s"),
        Some(Start::Real(cfg.motion.speed)),
        "Travel speed V (motion.speed), 0 < V <= 200".into(),
    );
    push(
        "start_position".into(),
        3,
        Real,
        Parameter,
        Role::StartPosition,
        Some("m"),
        Some(Start::Real(cfg.start_x())),
        "Position of the first wheel at t = 0 along the track (motion.start_x)".into(),
    );
    push(
        "run_folder".into(),
        4,
        VarType::String,
        Parameter,
        Role::RunFolder,
        None,
        Some(Start::String(String::new())),
        "Run folder of the track process (empty: runs/<name>-<UTC time> under the master's working directory)".into(),
    );
    push(
        "ros".into(),
        5,
        Boolean,
        Parameter,
        Role::Ros,
        None,
        Some(Start::Boolean(cfg.telemetry.ros.enabled)),
        "Publish the track's telemetry to ROS 2 (telemetry.ros.enabled); the MCAP log is written either way".into(),
    );
    push(
        "communication_step".into(),
        6,
        Real,
        Parameter,
        Role::CommunicationStep,
        Some("s"),
        Some(Start::Real(cfg.coupling.communication_step)),
        "Communication step H (coupling.communication_step): every doStep must be this long".into(),
    );
    push(
        "track_dt".into(),
        10,
        Real,
        CalculatedParameter,
        Role::TrackDt,
        Some("s"),
        None,
        "The track's solver step".into(),
    );
    push(
        "substeps".into(),
        11,
        Integer,
        CalculatedParameter,
        Role::Substeps,
        None,
        None,
        "Track solver steps per communication step".into(),
    );
    push(
        "exchanges".into(),
        12,
        Integer,
        CalculatedParameter,
        Role::Exchanges,
        None,
        None,
        "Communication steps of the run (to the stop time)".into(),
    );
    push(
        "track_pid".into(),
        13,
        Integer,
        CalculatedParameter,
        Role::TrackPid,
        None,
        None,
        "Process id of the railvib track process".into(),
    );
    let ins = [
        (WheelInput::Z, "z", "m", "Vertical displacement of the wheel at the step's start, z up (contact: the wheel's state; axle: the wheel state applied_force was taken at, if set for this step, else the last body_z)"),
        (WheelInput::Vz, "vz", "m/s", "Vertical velocity of the wheel half a solver step before the step's start (as z; axle: else the last body_vz)"),
        (WheelInput::AppliedForce, "applied_force", "N", "Every force on the wheel but the contact force, z up: primary suspension, the wheel's weight and dead loads"),
        (WheelInput::AppliedStiffness, "applied_stiffness", "N/m", "Stiffness of applied_force in the wheel's displacement, -dF/dz >= 0"),
        (WheelInput::AppliedDamping, "applied_damping", "N.s/m", "Damping of applied_force in the wheel's velocity, -dF/dvz >= 0"),
    ];
    let outs = [
        (WheelOutput::Force, "force", Real, Some("N"), "Contact force, impulse average over the step, compressive >= 0"),
        (WheelOutput::ForceEnd, "force_end", Real, Some("N"), "Contact force of the step's last solver sub-step"),
        (WheelOutput::RailZ, "rail_z", Real, Some("m"), "Rail displacement under the wheel at the step's start, z up"),
        (WheelOutput::RailVz, "rail_vz", Real, Some("m/s"), "Rail velocity under the wheel half a solver step before the step's start"),
        (WheelOutput::InContact, "in_contact", Boolean, None, "Wheel on the rail at the step's start"),
        (WheelOutput::BodyZ, "body_z", Real, Some("m"), "Wheel displacement at the step's end as the track integrated it (axle: the wheel state; contact: the track's prediction)"),
        (WheelOutput::BodyVz, "body_vz", Real, Some("m/s"), "Wheel velocity half a solver step before the step's end, as body_z"),
        (WheelOutput::X, "x", Real, Some("m"), "Wheel position along the track at the step's end"),
    ];
    for i in 0..n {
        let w = format!("wheel{}", i + 1);
        for (k, name, unit, d) in ins {
            let start = match k {
                WheelInput::AppliedForce => -loads[i],
                WheelInput::AppliedStiffness => stiff[i],
                WheelInput::AppliedDamping => damp[i],
                _ => 0.0,
            };
            push(
                format!("{w}.{name}"),
                input_vr(i, k),
                Real,
                Input,
                Role::In(i, k),
                Some(unit),
                Some(Start::Real(start)),
                d.to_string(),
            );
        }
        for (k, name, ty, unit, d) in outs {
            push(
                format!("{w}.{name}"),
                output_vr(i, k),
                ty,
                Output,
                Role::Out(i, k),
                unit,
                None,
                d.to_string(),
            );
        }
        push(
            format!("{w}.static_load"),
            output_vr(i, WheelOutput::X) + 1,
            Real,
            CalculatedParameter,
            Role::StaticLoad(i),
            Some("N"),
            None,
            "Static wheel load on the rail, compressive".into(),
        );
        push(
            format!("{w}.static_z"),
            output_vr(i, WheelOutput::X) + 2,
            Real,
            CalculatedParameter,
            Role::StaticZ(i),
            Some("m"),
            None,
            "Static rail displacement under the wheel, z up".into(),
        );
    }
    v
}
