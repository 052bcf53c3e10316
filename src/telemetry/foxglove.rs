//! A Foxglove 3D view of the deformed rail: `rail_view.mcap` beside the ROS log, one
//! `foxglove.SceneUpdate` (JSON) per rail profile with the rail as a line strip (deflection
//! scaled by `telemetry.rail_view_scale`) and a sphere on the rail under each wheel. Kept out
//! of `telemetry.mcap` so that file holds ROS 2 schemas only (rosbag2 readers refuse files with
//! JSON-schema channels).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::mcap_sink::{err, finish_file, temporary_name, write_options};
use super::msgs::RailProfile;
use super::{Msg, TelemetryError, TelemetrySink};

/// File name of the 3D view in the run folder.
pub const RAIL_VIEW_MCAP: &str = "rail_view.mcap";
/// Topic of the scene updates.
pub const RAIL_VIEW_TOPIC: &str = "/railvib/rail_view";
/// The Foxglove well-known schema the viewer renders in its 3D panel.
pub const SCENE_UPDATE: &str = "foxglove.SceneUpdate";

/// The part of the `foxglove.SceneUpdate` JSON schema railvib fills (viewers select the
/// renderer by the schema name).
const SCHEMA: &str = r#"{"title":"foxglove.SceneUpdate","description":"An update to the entities displayed in a 3D scene (the fields railvib writes)","type":"object","properties":{"deletions":{"type":"array","items":{"type":"object"}},"entities":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"type":"object"},"frame_locked":{"type":"boolean"},"metadata":{"type":"array"},"arrows":{"type":"array"},"cubes":{"type":"array"},"spheres":{"type":"array"},"cylinders":{"type":"array"},"lines":{"type":"array"},"triangles":{"type":"array"},"texts":{"type":"array"},"models":{"type":"array"}}}}}}"#;

/// A JSON number written as an integer or a float, as the scene's constants are.
#[derive(Debug, Clone, Copy, Serialize)]
#[serde(untagged)]
enum N {
    I(u8),
    F(f64),
}

/// `{sec, nsec}`, Foxglove's time.
#[derive(Debug, Clone, Copy, Serialize)]
struct Stamp {
    sec: i32,
    nsec: u32,
}

/// A point in the track frame (y = 0: the rail's vertical plane).
#[derive(Debug, Clone, Copy, Serialize)]
struct Point {
    x: f64,
    y: u8,
    z: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Position {
    x: u8,
    y: u8,
    z: u8,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Quaternion {
    x: u8,
    y: u8,
    z: u8,
    w: u8,
}

/// The identity orientation.
const IDENTITY: Quaternion = Quaternion {
    x: 0,
    y: 0,
    z: 0,
    w: 1,
};

#[derive(Debug, Clone, Copy, Serialize)]
struct Size {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Color {
    r: N,
    g: N,
    b: N,
    a: N,
}

/// The wheels' markers.
const WHEEL_COLOR: Color = Color {
    r: N::I(1),
    g: N::F(0.3),
    b: N::F(0.1),
    a: N::I(1),
};

/// The rail's line.
const RAIL_COLOR: Color = Color {
    r: N::F(0.2),
    g: N::F(0.6),
    b: N::I(1),
    a: N::I(1),
};

#[derive(Debug, Clone, Copy, Serialize)]
struct SpherePose {
    position: Point,
    orientation: Quaternion,
}

/// `foxglove.SpherePrimitive`.
#[derive(Debug, Clone, Copy, Serialize)]
struct Sphere {
    pose: SpherePose,
    size: Size,
    color: Color,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct LinePose {
    position: Position,
    orientation: Quaternion,
}

/// `foxglove.LinePrimitive`.
#[derive(Debug, Serialize)]
struct Line<'a> {
    /// 0 = LINE_STRIP.
    #[serde(rename = "type")]
    kind: u8,
    pose: LinePose,
    thickness: f64,
    scale_invariant: bool,
    points: &'a [Point],
    color: Color,
    colors: [u8; 0],
    indices: [u8; 0],
}

#[derive(Debug, Serialize)]
struct KeyValue<'a> {
    key: &'a str,
    value: &'a str,
}

/// `foxglove.SceneEntity`.
#[derive(Debug, Serialize)]
struct Entity<'a> {
    timestamp: Stamp,
    frame_id: &'a str,
    id: &'a str,
    lifetime: Stamp,
    frame_locked: bool,
    metadata: [KeyValue<'a>; 1],
    arrows: [u8; 0],
    cubes: [u8; 0],
    spheres: &'a [Sphere],
    cylinders: [u8; 0],
    lines: [Line<'a>; 1],
    triangles: [u8; 0],
    texts: [u8; 0],
    models: [u8; 0],
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Serialize)]
struct SceneUpdate<'a> {
    deletions: [u8; 0],
    entities: [Entity<'a>; 1],
}

/// Writer of `rail_view.mcap`.
pub struct FoxgloveSink {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    tmp: PathBuf,
    path: PathBuf,
    channel: u16,
    sequence: u32,
    scale: f64,
    /// `scale` as text (the entity's `z_scale` metadata).
    scale_text: String,
    json: Vec<u8>,
    spheres: Vec<Sphere>,
    points: Vec<Point>,
    digits: String,
}

/// `v` rounded to 6 decimals as its decimal text reads (a picture, not data: 1 µm along the
/// track, 1e-6 scaled units vertically); `buf` is scratch space.
fn micro(v: f64, buf: &mut String) -> f64 {
    buf.clear();
    let _ = write!(buf, "{v:.6}");
    buf.parse().unwrap_or(v)
}

impl FoxgloveSink {
    /// Creates the view at `path`; deflections are drawn `scale` times enlarged.
    pub fn create(path: &Path, scale: f64) -> Result<Self, TelemetryError> {
        let tmp = temporary_name(path);
        let file = File::create(&tmp).map_err(|e| err(&tmp, e))?;
        let mut w = write_options()
            .profile("")
            .create(BufWriter::new(file))
            .map_err(|e| err(&tmp, e))?;
        let sid = w
            .add_schema(SCENE_UPDATE, "jsonschema", SCHEMA.as_bytes())
            .map_err(|e| err(&tmp, e))?;
        let mut meta = BTreeMap::new();
        meta.insert("z_scale".to_string(), format!("{scale}"));
        let channel = w
            .add_channel(sid, RAIL_VIEW_TOPIC, "json", &meta)
            .map_err(|e| err(&tmp, e))?;
        Ok(Self {
            writer: Some(w),
            tmp,
            path: path.to_path_buf(),
            channel,
            sequence: 0,
            scale,
            scale_text: format!("{scale}"),
            json: Vec::with_capacity(32 * 1024),
            spheres: Vec::new(),
            points: Vec::new(),
            digits: String::with_capacity(32),
        })
    }

    /// The SceneUpdate of one profile, into `self.json`: the rail as a line strip, a sphere on
    /// the rail under each wheel, deflections times `scale`.
    fn scene(&mut self, m: &RailProfile) {
        let n = m.displacement.len();
        self.spheres.clear();
        for &x in &m.wheel_positions {
            // The rail under the wheel, linearly interpolated in the profile.
            let t = ((x - m.x_start) / m.dx).clamp(0.0, (n.max(2) - 1) as f64);
            let i = (t as usize).min(n.saturating_sub(2));
            let w = t - i as f64;
            let z = if n >= 2 {
                (1.0 - w) * m.displacement[i] + w * m.displacement[i + 1]
            } else {
                0.0
            };
            self.spheres.push(Sphere {
                pose: SpherePose {
                    position: Point {
                        x,
                        y: 0,
                        z: z * self.scale,
                    },
                    orientation: IDENTITY,
                },
                size: Size {
                    x: 0.05,
                    y: 0.05,
                    z: 0.05,
                },
                color: WHEEL_COLOR,
            });
        }
        self.points.clear();
        for (k, &z) in m.displacement.iter().enumerate() {
            let x = m.x_start + k as f64 * m.dx;
            let x = micro(x, &mut self.digits);
            let z = micro(z * self.scale, &mut self.digits);
            self.points.push(Point { x, y: 0, z });
        }
        let lifetime = Stamp { sec: 0, nsec: 0 };
        let scene = SceneUpdate {
            deletions: [],
            entities: [Entity {
                timestamp: Stamp {
                    sec: m.header.stamp.sec,
                    nsec: m.header.stamp.nanosec,
                },
                frame_id: m.header.frame_id.as_str(),
                id: "rail",
                lifetime,
                frame_locked: false,
                metadata: [KeyValue {
                    key: "z_scale",
                    value: &self.scale_text,
                }],
                arrows: [],
                cubes: [],
                spheres: &self.spheres,
                cylinders: [],
                lines: [Line {
                    kind: 0,
                    pose: LinePose {
                        position: Position { x: 0, y: 0, z: 0 },
                        orientation: IDENTITY,
                    },
                    thickness: 0.01,
                    scale_invariant: false,
                    points: &self.points,
                    color: RAIL_COLOR,
                    colors: [],
                    indices: [],
                }],
                triangles: [],
                texts: [],
                models: [],
            }],
        };
        self.json.clear();
        // Writing plain structs into a Vec cannot fail (non-finite numbers become null).
        let _ = serde_json::to_writer(&mut self.json, &scene);
    }
}

impl TelemetrySink for FoxgloveSink {
    fn name(&self) -> &'static str {
        "foxglove_view"
    }

    fn wants(&self, msg: &Msg<'_>) -> bool {
        matches!(msg, Msg::Rail(_))
    }

    fn write(&mut self, msg: &Msg<'_>) -> Result<(), TelemetryError> {
        let Msg::Rail(m) = *msg else { return Ok(()) };
        self.scene(m);
        self.sequence = self.sequence.wrapping_add(1);
        let t = msg.stamp_nanos();
        let header = mcap::records::MessageHeader {
            channel_id: self.channel,
            sequence: self.sequence,
            log_time: t,
            publish_time: t,
        };
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| err(&self.tmp, "already finished"))?;
        w.write_to_known_channel(&header, &self.json)
            .map_err(|e| err(&self.tmp, e))
    }

    fn finish(&mut self) -> Result<(), TelemetryError> {
        match self.writer.take() {
            Some(w) => finish_file(w, &self.tmp, &self.path),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::telemetry::msgs::{Header, Time, TRACK_FRAME};
    use serde_json::Value;

    /// The scene as railvib wrote it by hand before it used serde_json (the reference of the
    /// content: same fields, same values).
    fn hand_written(m: &RailProfile, scale: f64) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            r#"{{"deletions":[],"entities":[{{"timestamp":{{"sec":{},"nsec":{}}},"frame_id":"track","id":"rail","lifetime":{{"sec":0,"nsec":0}},"frame_locked":false,"metadata":[{{"key":"z_scale","value":"{}"}}],"arrows":[],"cubes":[],"spheres":["#,
            m.header.stamp.sec, m.header.stamp.nanosec, scale
        );
        let n = m.displacement.len();
        for (k, &x) in m.wheel_positions.iter().enumerate() {
            let t = ((x - m.x_start) / m.dx).clamp(0.0, (n.max(2) - 1) as f64);
            let i = (t as usize).min(n.saturating_sub(2));
            let w = t - i as f64;
            let z = (1.0 - w) * m.displacement[i] + w * m.displacement[i + 1];
            if k > 0 {
                s.push(',');
            }
            let _ = write!(
                s,
                r#"{{"pose":{{"position":{{"x":{x},"y":0,"z":{}}},"orientation":{{"x":0,"y":0,"z":0,"w":1}}}},"size":{{"x":0.05,"y":0.05,"z":0.05}},"color":{{"r":1,"g":0.3,"b":0.1,"a":1}}}}"#,
                z * scale
            );
        }
        s.push_str(r#"],"cylinders":[],"lines":[{"type":0,"pose":{"position":{"x":0,"y":0,"z":0},"orientation":{"x":0,"y":0,"z":0,"w":1}},"thickness":0.01,"scale_invariant":false,"points":["#);
        for (k, &z) in m.displacement.iter().enumerate() {
            if k > 0 {
                s.push(',');
            }
            let x = m.x_start + k as f64 * m.dx;
            let _ = write!(s, r#"{{"x":{x:.6},"y":0,"z":{:.6}}}"#, z * scale);
        }
        s.push_str(r#"],"color":{"r":0.2,"g":0.6,"b":1,"a":1},"colors":[],"indices":[]}],"triangles":[],"texts":[],"models":[]}]}"#);
        s
    }

    /// `a` and `b` hold the same fields and values: numbers are equal as numbers (the hand
    /// writer printed a whole float as `24`, serde_json prints `24.0`).
    fn same(a: &Value, b: &Value, path: &str) {
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                let kx: Vec<&String> = x.keys().collect();
                let ky: Vec<&String> = y.keys().collect();
                assert_eq!(kx, ky, "{path}");
                for (k, v) in x {
                    same(v, &y[k], &format!("{path}.{k}"));
                }
            }
            (Value::Array(x), Value::Array(y)) => {
                assert_eq!(x.len(), y.len(), "{path}");
                for (i, (u, v)) in x.iter().zip(y).enumerate() {
                    same(u, v, &format!("{path}[{i}]"));
                }
            }
            (Value::Number(x), Value::Number(y)) => {
                assert_eq!(x.as_f64(), y.as_f64(), "{path}: {x} vs {y}");
            }
            _ => assert_eq!(a, b, "{path}"),
        }
    }

    #[test]
    fn the_scene_json_parses_with_the_content_railvib_wrote_by_hand() {
        let dir = std::env::temp_dir().join(format!("railvib-foxglove-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let scale = 1000.0;
        let mut sink = FoxgloveSink::create(&dir.join(RAIL_VIEW_MCAP), scale).unwrap();
        let m = RailProfile {
            header: Header::new(
                Time {
                    sec: 3,
                    nanosec: 141_592_653,
                },
                TRACK_FRAME,
            ),
            step: 7,
            x_start: 22.05,
            dx: 0.01,
            wheel_positions: vec![23.5123, 24.0],
            displacement: (0..301)
                .map(|k| {
                    -1e-4 * (1.0 + (k as f64 * 0.037).sin()) - if k == 5 { 1e-13 } else { 0.0 }
                })
                .collect(),
        };
        sink.scene(&m);
        let new: Value = serde_json::from_slice(&sink.json).unwrap();
        let old: Value = serde_json::from_str(&hand_written(&m, scale)).unwrap();
        same(&new, &old, "");
        // And it is a SceneUpdate as the viewer reads it.
        let e = &new["entities"][0];
        assert_eq!(e["timestamp"]["nsec"], 141_592_653);
        assert_eq!(e["frame_id"], "track");
        assert_eq!(e["metadata"][0]["value"], "1000");
        assert_eq!(e["spheres"].as_array().unwrap().len(), 2);
        let line = &e["lines"][0];
        assert_eq!(line["type"], 0);
        assert_eq!(line["points"].as_array().unwrap().len(), 301);
        assert_eq!(line["points"][0]["x"], 22.05);
        sink.finish().unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
