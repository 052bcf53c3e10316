//! Rust mirrors of the ROS 2 interface package `railvib_msgs` (`msgs/msg/*.msg`) and the
//! standard types railvib publishes or nests (`builtin_interfaces/Time`, `std_msgs/Header`,
//! `rosgraph_msgs/Clock`). Every railvib message starts with a `std_msgs/Header`: the stamp
//! (simulation time) and the frame (`track`: x along the track, z up; empty for the status).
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
    const DEPENDENCIES: &'static [(&'static str, &'static str)] =
        &[HEADER_DEPENDENCY, TIME_DEPENDENCY];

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

/// `std_msgs/msg/Header` definition (as ROS 2 ships it, without its comments).
pub const HEADER_DEFINITION: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const HEADER_DEPENDENCY: (&str, &str) = ("std_msgs/Header", HEADER_DEFINITION);

/// The frame of railvib's spatial messages: x along the track from the first sleeper, z up
/// (the rail view's frame too).
pub const TRACK_FRAME: FrameId = FrameId("track");
/// The frame of a message without geometry (`RunStatus`).
pub const NO_FRAME: FrameId = FrameId("");

/// A `frame_id` railvib writes: a `string` on the wire, a `&'static str` here, so a message
/// is built in the solver loop without allocating. Decoding accepts the frames railvib
/// writes only.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameId(&'static str);

impl FrameId {
    /// The frame's name.
    pub fn as_str(self) -> &'static str {
        self.0
    }
}

impl Serialize for FrameId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.0)
    }
}

impl<'de> Deserialize<'de> for FrameId {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        [TRACK_FRAME, NO_FRAME]
            .into_iter()
            .find(|f| f.0 == s)
            .ok_or_else(|| {
                serde::de::Error::custom(format!("frame_id `{s}` is not one railvib writes"))
            })
    }
}

/// `std_msgs/Header`: the stamp and the frame of a message.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// Simulation time of the sample.
    pub stamp: Time,
    /// Coordinate frame ([`TRACK_FRAME`], or [`NO_FRAME`] for the status).
    pub frame_id: FrameId,
}

impl Header {
    /// A header at `stamp` in `frame`.
    pub fn new(stamp: Time, frame: FrameId) -> Self {
        Self {
            stamp,
            frame_id: frame,
        }
    }
}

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
    /// Stamp (simulation time of the sample) and frame.
    pub header: Header,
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
    /// Stamp (simulation time of the sample) and frame.
    pub header: Header,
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
    /// Stamp (simulation time of the sample) and frame.
    pub header: Header,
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
    /// Stamp (simulation time of the sample) and frame.
    pub header: Header,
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
            "\n{eq}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
             {eq}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n",
            eq = "=".repeat(80)
        );
        assert!(s.ends_with(&sep), "{s}");
        assert_eq!(ContactState::schema_name(), "railvib_msgs/msg/ContactState");
        assert_eq!(Clock::schema_name(), "rosgraph_msgs/msg/Clock");
    }

    #[test]
    fn cdr_layout_of_contact_state() {
        let m = ContactState {
            header: Header::new(Time { sec: 1, nanosec: 2 }, TRACK_FRAME),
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
        // encapsulation 4, then the body: Header = Time 8 + string (u32 length 6, "track\0")
        // 10, pad 6; u64 8; u32 4, pad 4; 5 f64 40; bool 1, pad 7; 3 f64 24 (CDR aligns each
        // value to its size from the start of the body, which follows the 4 bytes).
        assert_eq!(b.len(), 4 + 8 + 10 + 6 + 8 + 4 + 4 + 40 + 1 + 7 + 24);
        assert_eq!(&b[..4], &[0, 1, 0, 0]);
        assert_eq!(&b[4..8], &1i32.to_le_bytes());
        assert_eq!(&b[8..12], &2u32.to_le_bytes());
        assert_eq!(&b[12..16], &6u32.to_le_bytes());
        assert_eq!(&b[16..22], b"track\0");
        assert_eq!(&b[28..36], &3u64.to_le_bytes());
        assert_eq!(&b[36..40], &4u32.to_le_bytes());
        assert_eq!(&b[44..52], &5.0f64.to_le_bytes());
        assert_eq!(b[84], 1);
        assert_eq!(&b[92..100], &10.0f64.to_le_bytes());
        assert_eq!(&b[100..108], &11.0f64.to_le_bytes());
        assert_eq!(&b[108..116], &12.0f64.to_le_bytes());
        let back: ContactState =
            cdr_encoding::from_bytes::<ContactState, byteorder::LittleEndian>(&b[4..])
                .unwrap()
                .0;
        assert_eq!(back, m);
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
