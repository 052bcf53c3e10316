//! Rust mirrors of the ROS 2 interface package `railvib_msgs` (`msgs/msg/*.msg`) and the two
//! standard types railvib publishes (`builtin_interfaces/Time`, `rosgraph_msgs/Clock`).
//!
//! CDR carries no field names: every struct lists its fields in the order of its `.msg` file,
//! with `uint64` ↔ `u64`, `float64` ↔ `f64`, `T[]` ↔ `Vec<T>`, `string` ↔ `String`. The test
//! `tests/test_msgs.rs` parses the `.msg` files and checks names, types and order against what
//! serde reports for these structs. The `.msg` texts are compiled in, so the MCAP schemas are
//! the package's own files.

use serde::{Deserialize, Serialize};

/// ROS 2 package of the railvib messages.
pub const PACKAGE: &str = "railvib_msgs";

/// A ROS 2 message type: its package, name and `.msg` definition.
pub trait MsgType: Serialize + ros2_client::Message {
    /// Package, e.g. `railvib_msgs`.
    const PACKAGE: &'static str;
    /// Type name, e.g. `ContactState`.
    const NAME: &'static str;
    /// The `.msg` text.
    const DEFINITION: &'static str;
    /// Nested message types as (`pkg/Type`, definition), each once, dependencies after their
    /// users (the rosbag2 schema layout).
    const DEPENDENCIES: &'static [(&'static str, &'static str)] = &[TIME_DEPENDENCY];

    /// `pkg/msg/Type`, the MCAP schema name.
    fn schema_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }

    /// The MCAP `ros2msg` schema: the definition, then every dependency after a line of 80
    /// `=` and a `MSG: pkg/Type` line.
    fn schema_text() -> String {
        let mut s = Self::DEFINITION.trim_end().to_string();
        s.push('\n');
        for (name, def) in Self::DEPENDENCIES {
            s.push_str(&"=".repeat(80));
            s.push_str("\nMSG: ");
            s.push_str(name);
            s.push('\n');
            s.push_str(def.trim_end());
            s.push('\n');
        }
        s
    }
}

/// `builtin_interfaces/msg/Time` definition.
pub const TIME_DEFINITION: &str = "int32 sec\nuint32 nanosec\n";
const TIME_DEPENDENCY: (&str, &str) = ("builtin_interfaces/Time", TIME_DEFINITION);

/// `builtin_interfaces/Time`: seconds and nanoseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, 0 ..= 999 999 999.
    pub nanosec: u32,
}

impl Time {
    /// The time `t` [s] (t ≥ 0), rounded to the nanosecond.
    pub fn from_seconds(t: f64) -> Self {
        Self::from_nanos(nanos(t))
    }

    /// The time `ns` nanoseconds after zero.
    pub fn from_nanos(ns: u64) -> Self {
        Self {
            sec: (ns / 1_000_000_000).min(i32::MAX as u64) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// Simulation time `t` [s] as whole nanoseconds (negative times are clamped to 0).
pub fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

impl ros2_client::Message for Time {}

/// `rosgraph_msgs/Clock`, published on `/clock` in simulation time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Clock {
    /// Current simulation time.
    pub clock: Time,
}

impl ros2_client::Message for Clock {}

impl MsgType for Clock {
    const PACKAGE: &'static str = "rosgraph_msgs";
    const NAME: &'static str = "Clock";
    const DEFINITION: &'static str = "builtin_interfaces/Time clock\n";
}

/// `railvib_msgs/ContactState`: one wheel's contact at one sample.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactState {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Solver step.
    pub step: u64,
    /// Wheel index (0 = front or only wheel).
    pub wheel_id: u32,
    /// Wheel position along the track [m].
    pub position: f64,
    /// Normal contact force [N], compression positive.
    pub contact_force: f64,
    /// Penetration [m]: the Hertz compression rail_z − wheel_z on the beam track (positive in
    /// contact), the largest nodal penetration left by the contact correction on the plane
    /// track (≥ 0).
    pub penetration: f64,
    /// Rail displacement under the wheel [m].
    pub rail_z: f64,
    /// Wheel displacement [m].
    pub wheel_z: f64,
    /// True when the contact force is positive.
    pub in_contact: bool,
    /// Tangential contact force [N]: the force of the wheel on the rail along +x. Plane track
    /// only, NaN on the beam track.
    pub tangential_force: f64,
    /// Contact length [m] (0 out of contact). Plane track only, NaN on the beam track.
    pub contact_length: f64,
    /// Peak contact pressure [Pa] (0 out of contact). Plane track only, NaN on the beam track.
    pub peak_pressure: f64,
}

impl ros2_client::Message for ContactState {}

impl MsgType for ContactState {
    const PACKAGE: &'static str = PACKAGE;
    const NAME: &'static str = "ContactState";
    const DEFINITION: &'static str = include_str!("../../msgs/msg/ContactState.msg");
}

/// `railvib_msgs/VehicleState`: every body's motion and every suspension force.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct VehicleState {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Solver step.
    pub step: u64,
    /// Body names.
    pub body_names: Vec<String>,
    /// Displacement of each body [m].
    pub displacement: Vec<f64>,
    /// Velocity of each body [m/s].
    pub velocity: Vec<f64>,
    /// Acceleration of each body [m/s²].
    pub acceleration: Vec<f64>,
    /// Suspension element names.
    pub suspension_names: Vec<String>,
    /// Force in each suspension element [N], compression positive.
    pub suspension_force: Vec<f64>,
}

impl ros2_client::Message for VehicleState {}

impl MsgType for VehicleState {
    const PACKAGE: &'static str = PACKAGE;
    const NAME: &'static str = "VehicleState";
    const DEFINITION: &'static str = include_str!("../../msgs/msg/VehicleState.msg");
}

/// `railvib_msgs/RailProfile`: rail deflection over a window around the wheels.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RailProfile {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Solver step.
    pub step: u64,
    /// Position of the first sample [m].
    pub x_start: f64,
    /// Sample spacing [m].
    pub dx: f64,
    /// Wheel positions [m].
    pub wheel_positions: Vec<f64>,
    /// Rail displacement at each sample [m].
    pub displacement: Vec<f64>,
}

impl ros2_client::Message for RailProfile {}

impl MsgType for RailProfile {
    const PACKAGE: &'static str = PACKAGE;
    const NAME: &'static str = "RailProfile";
    const DEFINITION: &'static str = include_str!("../../msgs/msg/RailProfile.msg");
}

/// `railvib_msgs/RunStatus`: progress of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RunStatus {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Steps taken.
    pub step: u64,
    /// Steps planned.
    pub steps_planned: u64,
    /// Simulated time [s].
    pub simulation_time: f64,
    /// Wall time since the first step [s].
    pub wall_time: f64,
    /// Simulated time per wall time.
    pub real_time_factor: f64,
    /// Fraction done, 0 to 1.
    pub progress: f64,
    /// One of the `STATE_*` constants.
    pub state: u8,
}

impl RunStatus {
    /// The run is stepping.
    pub const STATE_RUNNING: u8 = 0;
    /// The run reached its last step.
    pub const STATE_COMPLETE: u8 = 1;
    /// The run was interrupted (SIGINT/SIGTERM or the peer's interruption).
    pub const STATE_INTERRUPTED: u8 = 2;
    /// The run ended with an error.
    pub const STATE_FAILED: u8 = 3;
}

impl ros2_client::Message for RunStatus {}

impl MsgType for RunStatus {
    const PACKAGE: &'static str = PACKAGE;
    const NAME: &'static str = "RunStatus";
    const DEFINITION: &'static str = include_str!("../../msgs/msg/RunStatus.msg");
}

/// The CDR encoding of `msg` as ROS 2 sends it and MCAP stores it: the 4-byte encapsulation
/// header `00 01 00 00` (CDR, little endian), then the body.
pub fn encode_cdr<M: Serialize>(msg: &M, out: &mut Vec<u8>) -> Result<(), String> {
    out.clear();
    out.extend_from_slice(&[0, 1, 0, 0]);
    cdr_encoding::to_writer::<M, byteorder::LittleEndian, _>(&mut *out, msg)
        .map_err(|e| format!("CDR encoding failed: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schema_text_appends_dependencies_after_80_equals() {
        let s = ContactState::schema_text();
        assert!(s.starts_with("# Wheel-rail contact"));
        let sep = format!(
            "\n{}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n",
            "=".repeat(80)
        );
        assert!(s.ends_with(&sep), "{s}");
        assert_eq!(ContactState::schema_name(), "railvib_msgs/msg/ContactState");
        assert_eq!(Clock::schema_name(), "rosgraph_msgs/msg/Clock");
    }

    #[test]
    fn cdr_layout_of_contact_state() {
        let m = ContactState {
            stamp: Time { sec: 1, nanosec: 2 },
            step: 3,
            wheel_id: 4,
            position: 5.0,
            contact_force: 6.0,
            penetration: 7.0,
            rail_z: 8.0,
            wheel_z: 9.0,
            in_contact: true,
            tangential_force: 10.0,
            contact_length: 11.0,
            peak_pressure: 12.0,
        };
        let mut b = Vec::new();
        encode_cdr(&m, &mut b).unwrap();
        // header 4 + Time 8 + u64 8 + u32 4 + pad 4 + 5 f64 40 + bool 1 + pad 7 + 3 f64 24
        // (CDR aligns each f64 to 8 bytes of the body, which starts after the header).
        assert_eq!(b.len(), 4 + 8 + 8 + 4 + 4 + 40 + 1 + 7 + 24);
        assert_eq!(&b[..4], &[0, 1, 0, 0]);
        assert_eq!(&b[4..8], &1i32.to_le_bytes());
        assert_eq!(&b[12..20], &3u64.to_le_bytes());
        assert_eq!(&b[28..36], &5.0f64.to_le_bytes());
        assert_eq!(b[68], 1);
        assert_eq!(&b[76..84], &10.0f64.to_le_bytes());
        assert_eq!(&b[84..92], &11.0f64.to_le_bytes());
        assert_eq!(&b[92..100], &12.0f64.to_le_bytes());
    }

    #[test]
    fn time_from_seconds_rounds_to_the_nanosecond() {
        assert_eq!(
            Time::from_seconds(1.5),
            Time {
                sec: 1,
                nanosec: 500_000_000
            }
        );
        assert_eq!(
            Time::from_seconds(7.6e-7),
            Time {
                sec: 0,
                nanosec: 760
            }
        );
        assert_eq!(Time::from_seconds(-1.0), Time::default());
    }
}
