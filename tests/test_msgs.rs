//! The Rust telemetry structs match `msgs/msg/*.msg` field by field (CDR has no names, so the
//! order and the types are the wire format): the `.msg` files are parsed here, and the Rust
//! side is read through serde with a serializer that records each field's name and ROS type.
//! Also checks the ROS 2 package files and the constants of RunStatus.

use std::path::Path;

use railvib::telemetry::msgs::{
    Clock, ContactState, Header, MsgType, RailProfile, RunStatus, Time, VehicleState,
    HEADER_DEFINITION, NO_FRAME, PACKAGE, TRACK_FRAME,
};
use serde::ser::{self, Serialize};

/// A field as (name, ROS type), e.g. ("stamp", "builtin_interfaces/Time"), ("x", "float64[]").
type Field = (String, String);

#[derive(Debug)]
struct Unsupported(String);
impl std::fmt::Display for Unsupported {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Unsupported {}
impl ser::Error for Unsupported {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        Unsupported(msg.to_string())
    }
}

/// Serializes a value into its ROS type name; a struct's fields go to `fields` when it is the
/// top level (depth 0), and nested structs are named by their Rust type name.
struct TypeOf<'a> {
    fields: &'a mut Vec<Field>,
    depth: usize,
}

/// The ROS type of a nested Rust struct, by name.
fn ros_struct(name: &str) -> String {
    match name {
        "Time" => "builtin_interfaces/Time".into(),
        "Header" => "std_msgs/Header".into(),
        other => format!("{PACKAGE}/{other}"),
    }
}

fn type_of<T: Serialize + ?Sized>(v: &T, depth: usize) -> Result<String, Unsupported> {
    let mut sink = Vec::new();
    v.serialize(TypeOf {
        fields: &mut sink,
        depth,
    })
}

struct Seq {
    elem: Option<String>,
    fixed: Option<usize>,
    depth: usize,
}

impl ser::SerializeSeq for Seq {
    type Ok = String;
    type Error = Unsupported;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Unsupported> {
        let t = type_of(v, self.depth + 1)?;
        match &self.elem {
            Some(e) if *e != t => Err(Unsupported(format!("mixed sequence {e} / {t}"))),
            _ => {
                self.elem = Some(t);
                Ok(())
            }
        }
    }
    fn end(self) -> Result<String, Unsupported> {
        let e = self
            .elem
            .ok_or_else(|| Unsupported("empty sequence: give the sample an element".into()))?;
        Ok(match self.fixed {
            Some(n) => format!("{e}[{n}]"),
            None => format!("{e}[]"),
        })
    }
}

impl ser::SerializeTuple for Seq {
    type Ok = String;
    type Error = Unsupported;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Unsupported> {
        ser::SerializeSeq::serialize_element(self, v)
    }
    fn end(self) -> Result<String, Unsupported> {
        ser::SerializeSeq::end(self)
    }
}

struct Struct<'a> {
    name: &'static str,
    fields: &'a mut Vec<Field>,
    depth: usize,
}

impl ser::SerializeStruct for Struct<'_> {
    type Ok = String;
    type Error = Unsupported;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), Unsupported> {
        let t = type_of(v, self.depth + 1)?;
        if self.depth == 0 {
            self.fields.push((key.to_string(), t));
        }
        Ok(())
    }
    fn end(self) -> Result<String, Unsupported> {
        Ok(ros_struct(self.name))
    }
}

macro_rules! prim {
    ($($f:ident: $t:ty => $ros:literal),* $(,)?) => {
        $(fn $f(self, _v: $t) -> Result<String, Unsupported> { Ok($ros.into()) })*
    };
}

impl<'a> ser::Serializer for TypeOf<'a> {
    type Ok = String;
    type Error = Unsupported;
    type SerializeSeq = Seq;
    type SerializeTuple = Seq;
    type SerializeTupleStruct = ser::Impossible<String, Unsupported>;
    type SerializeTupleVariant = ser::Impossible<String, Unsupported>;
    type SerializeMap = ser::Impossible<String, Unsupported>;
    type SerializeStruct = Struct<'a>;
    type SerializeStructVariant = ser::Impossible<String, Unsupported>;

    prim! {
        serialize_bool: bool => "bool",
        serialize_i8: i8 => "int8", serialize_i16: i16 => "int16",
        serialize_i32: i32 => "int32", serialize_i64: i64 => "int64",
        serialize_u8: u8 => "uint8", serialize_u16: u16 => "uint16",
        serialize_u32: u32 => "uint32", serialize_u64: u64 => "uint64",
        serialize_f32: f32 => "float32", serialize_f64: f64 => "float64",
        serialize_char: char => "char", serialize_str: &str => "string",
    }
    fn serialize_bytes(self, _v: &[u8]) -> Result<String, Unsupported> {
        Err(Unsupported("bytes".into()))
    }
    fn serialize_none(self) -> Result<String, Unsupported> {
        Err(Unsupported("Option has no ROS type".into()))
    }
    fn serialize_some<T: Serialize + ?Sized>(self, _v: &T) -> Result<String, Unsupported> {
        Err(Unsupported("Option has no ROS type".into()))
    }
    fn serialize_unit(self) -> Result<String, Unsupported> {
        Err(Unsupported("unit".into()))
    }
    fn serialize_unit_struct(self, n: &'static str) -> Result<String, Unsupported> {
        Err(Unsupported(format!("unit struct {n}")))
    }
    fn serialize_unit_variant(
        self,
        n: &'static str,
        _i: u32,
        _v: &'static str,
    ) -> Result<String, Unsupported> {
        Err(Unsupported(format!("enum {n}")))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        n: &'static str,
        _v: &T,
    ) -> Result<String, Unsupported> {
        Err(Unsupported(format!("newtype {n}")))
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        n: &'static str,
        _i: u32,
        _variant: &'static str,
        _v: &T,
    ) -> Result<String, Unsupported> {
        Err(Unsupported(format!("enum {n}")))
    }
    fn serialize_seq(self, _len: Option<usize>) -> Result<Seq, Unsupported> {
        Ok(Seq {
            elem: None,
            fixed: None,
            depth: self.depth,
        })
    }
    fn serialize_tuple(self, len: usize) -> Result<Seq, Unsupported> {
        Ok(Seq {
            elem: None,
            fixed: Some(len),
            depth: self.depth,
        })
    }
    fn serialize_tuple_struct(
        self,
        n: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeTupleStruct, Unsupported> {
        Err(Unsupported(format!("tuple struct {n}")))
    }
    fn serialize_tuple_variant(
        self,
        n: &'static str,
        _i: u32,
        _v: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeTupleVariant, Unsupported> {
        Err(Unsupported(format!("enum {n}")))
    }
    fn serialize_map(self, _len: Option<usize>) -> Result<Self::SerializeMap, Unsupported> {
        Err(Unsupported("map".into()))
    }
    fn serialize_struct(self, name: &'static str, _len: usize) -> Result<Struct<'a>, Unsupported> {
        Ok(Struct {
            name,
            fields: self.fields,
            depth: self.depth,
        })
    }
    fn serialize_struct_variant(
        self,
        n: &'static str,
        _i: u32,
        _v: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeStructVariant, Unsupported> {
        Err(Unsupported(format!("enum {n}")))
    }
}

/// The fields of a Rust message as (name, ROS type), from serde.
fn rust_fields<T: Serialize>(sample: &T) -> Vec<Field> {
    let mut fields = Vec::new();
    sample
        .serialize(TypeOf {
            fields: &mut fields,
            depth: 0,
        })
        .expect("serialisable as a ROS message");
    fields
}

/// A parsed `.msg` file: fields (name, type) and constants (type, name, value).
#[derive(Debug, Default)]
struct MsgFile {
    fields: Vec<Field>,
    constants: Vec<(String, String, String)>,
}

/// Parses the `.msg` grammar railvib uses: comments, `type name`, `type NAME=value`.
fn parse_msg(text: &str) -> MsgFile {
    let mut m = MsgFile::default();
    for line in text.lines() {
        let line = line.split('#').next().unwrap().trim();
        if line.is_empty() {
            continue;
        }
        let (ty, rest) = line
            .split_once(char::is_whitespace)
            .unwrap_or_else(|| panic!("not a field: {line:?}"));
        let rest = rest.trim();
        if let Some((name, value)) = rest.split_once('=') {
            m.constants
                .push((ty.into(), name.trim().into(), value.trim().into()));
        } else {
            assert!(
                !rest.contains(char::is_whitespace),
                "default values are not used by railvib: {line:?}"
            );
            m.fields.push((rest.into(), ty.into()));
        }
    }
    m
}

fn msg_file(name: &str) -> MsgFile {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("msgs/msg")
        .join(format!("{name}.msg"));
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    parse_msg(&text)
}

fn time() -> Time {
    Time { sec: 1, nanosec: 2 }
}

fn header() -> Header {
    Header::new(time(), TRACK_FRAME)
}

fn check<M: MsgType>(sample: &M) {
    let file = msg_file(M::NAME);
    let rust = rust_fields(sample);
    assert_eq!(
        rust,
        file.fields,
        "{}: Rust struct (left) and msg/{}.msg (right) differ",
        M::NAME,
        M::NAME
    );
    // The compiled-in definition is the file itself (the MCAP schema).
    let on_disk = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("msgs/msg/{}.msg", M::NAME)),
    )
    .unwrap();
    assert_eq!(M::DEFINITION, on_disk);
}

#[test]
fn contact_state_matches_its_msg_file() {
    check(&ContactState {
        header: header(),
        ..ContactState::default()
    });
}

#[test]
fn vehicle_state_matches_its_msg_file() {
    check(&VehicleState {
        header: header(),
        step: 1,
        body_names: vec!["a".into()],
        displacement: vec![1.0],
        velocity: vec![1.0],
        acceleration: vec![1.0],
        suspension_names: vec!["b".into()],
        suspension_force: vec![1.0],
    });
}

#[test]
fn rail_profile_matches_its_msg_file() {
    check(&RailProfile {
        header: header(),
        step: 1,
        x_start: 0.0,
        dx: 1.0,
        wheel_positions: vec![1.0],
        displacement: vec![1.0],
    });
}

#[test]
fn run_status_matches_its_msg_file_with_its_constants() {
    check(&RunStatus {
        header: Header::new(time(), NO_FRAME),
        ..RunStatus::default()
    });
    let file = msg_file("RunStatus");
    let consts: Vec<(String, String, String)> = [
        ("STATE_RUNNING", RunStatus::STATE_RUNNING),
        ("STATE_COMPLETE", RunStatus::STATE_COMPLETE),
        ("STATE_INTERRUPTED", RunStatus::STATE_INTERRUPTED),
        ("STATE_FAILED", RunStatus::STATE_FAILED),
    ]
    .iter()
    .map(|(n, v)| ("uint8".to_string(), n.to_string(), v.to_string()))
    .collect();
    assert_eq!(file.constants, consts);
}

#[test]
fn standard_types_match_their_ros_definitions() {
    // builtin_interfaces/msg/Time and rosgraph_msgs/msg/Clock as ROS 2 defines them.
    let t = parse_msg(railvib::telemetry::msgs::TIME_DEFINITION);
    assert_eq!(rust_fields(&time()), t.fields);
    assert_eq!(
        t.fields,
        vec![
            ("sec".to_string(), "int32".to_string()),
            ("nanosec".to_string(), "uint32".to_string())
        ]
    );
    // std_msgs/msg/Header: the stamp, then the frame as a string.
    let h = parse_msg(HEADER_DEFINITION);
    assert_eq!(rust_fields(&header()), h.fields);
    assert_eq!(
        h.fields,
        vec![
            ("stamp".to_string(), "builtin_interfaces/Time".to_string()),
            ("frame_id".to_string(), "string".to_string())
        ]
    );
    let c = parse_msg(Clock::DEFINITION);
    assert_eq!(rust_fields(&Clock { clock: time() }), c.fields);
    assert_eq!(Clock::schema_name(), "rosgraph_msgs/msg/Clock");
}

#[test]
fn the_ros_package_declares_every_message() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("msgs");
    let cmake = std::fs::read_to_string(dir.join("CMakeLists.txt")).unwrap();
    let package = std::fs::read_to_string(dir.join("package.xml")).unwrap();
    assert!(package.contains(&format!("<name>{PACKAGE}</name>")));
    assert!(package.contains("<member_of_group>rosidl_interface_packages</member_of_group>"));
    assert!(package.contains("<depend>builtin_interfaces</depend>"));
    assert!(package.contains("<depend>std_msgs</depend>"));
    assert!(cmake.contains("DEPENDENCIES builtin_interfaces std_msgs"));
    assert!(cmake.contains(&format!("project({PACKAGE})")));
    assert!(cmake.contains("rosidl_generate_interfaces("));
    let mut files: Vec<String> = std::fs::read_dir(dir.join("msg"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "ContactState.msg",
            "RailProfile.msg",
            "RunStatus.msg",
            "VehicleState.msg"
        ]
    );
    for f in &files {
        assert!(
            cmake.contains(&format!("\"msg/{f}\"")),
            "CMakeLists.txt does not generate msg/{f}"
        );
    }
}

#[test]
fn the_type_recorder_sees_a_reordered_struct() {
    // The check is only as good as the recorder: a struct with swapped fields must differ.
    #[derive(serde::Serialize)]
    struct Swapped {
        step: u64,
        stamp: Time,
    }
    let f = rust_fields(&Swapped {
        step: 1,
        stamp: time(),
    });
    assert_eq!(
        f,
        vec![
            ("step".to_string(), "uint64".to_string()),
            ("stamp".to_string(), "builtin_interfaces/Time".to_string())
        ]
    );
}
