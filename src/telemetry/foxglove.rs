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

/// Writer of `rail_view.mcap`.
pub struct FoxgloveSink {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    tmp: PathBuf,
    path: PathBuf,
    channel: u16,
    sequence: u32,
    scale: f64,
    json: String,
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
            json: String::with_capacity(32 * 1024),
        })
    }

    /// The SceneUpdate of one profile, into `self.json`.
    fn scene(&mut self, m: &RailProfile) {
        let s = &mut self.json;
        s.clear();
        let _ = write!(
            s,
            r#"{{"deletions":[],"entities":[{{"timestamp":{{"sec":{},"nsec":{}}},"frame_id":"track","id":"rail","lifetime":{{"sec":0,"nsec":0}},"frame_locked":false,"metadata":[{{"key":"z_scale","value":"{}"}}],"arrows":[],"cubes":[],"spheres":["#,
            m.stamp.sec, m.stamp.nanosec, self.scale
        );
        let n = m.displacement.len();
        for (k, &x) in m.wheel_positions.iter().enumerate() {
            // The rail under the wheel, linearly interpolated in the profile.
            let t = ((x - m.x_start) / m.dx).clamp(0.0, (n.max(2) - 1) as f64);
            let i = (t as usize).min(n.saturating_sub(2));
            let w = t - i as f64;
            let z = if n >= 2 {
                (1.0 - w) * m.displacement[i] + w * m.displacement[i + 1]
            } else {
                0.0
            };
            if k > 0 {
                s.push(',');
            }
            let _ = write!(
                s,
                r#"{{"pose":{{"position":{{"x":{x},"y":0,"z":{}}},"orientation":{{"x":0,"y":0,"z":0,"w":1}}}},"size":{{"x":0.05,"y":0.05,"z":0.05}},"color":{{"r":1,"g":0.3,"b":0.1,"a":1}}}}"#,
                z * self.scale
            );
        }
        s.push_str(r#"],"cylinders":[],"lines":[{"type":0,"pose":{"position":{"x":0,"y":0,"z":0},"orientation":{"x":0,"y":0,"z":0,"w":1}},"thickness":0.01,"scale_invariant":false,"points":["#);
        for (k, &z) in m.displacement.iter().enumerate() {
            if k > 0 {
                s.push(',');
            }
            // A picture, not data: 1 µm along the track, 1e-6 scaled units (1 nm of rail
            // deflection at the default scale) vertically.
            let x = m.x_start + k as f64 * m.dx;
            let _ = write!(s, r#"{{"x":{x:.6},"y":0,"z":{:.6}}}"#, z * self.scale);
        }
        s.push_str(r#"],"color":{"r":0.2,"g":0.6,"b":1,"a":1},"colors":[],"indices":[]}],"triangles":[],"texts":[],"models":[]}]}"#);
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
        w.write_to_known_channel(&header, self.json.as_bytes())
            .map_err(|e| err(&self.tmp, e))
    }

    fn finish(&mut self) -> Result<(), TelemetryError> {
        match self.writer.take() {
            Some(w) => finish_file(w, &self.tmp, &self.path),
            None => Ok(()),
        }
    }
}
