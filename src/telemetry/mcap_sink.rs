//! The run's MCAP log: `ros2msg` schemas (with their dependencies), CDR messages, zstd chunks,
//! and the resolved config stored in the file (attachment `config.toml` and metadata
//! `railvib`). The log is written to a hidden temporary name and renamed into place by
//! [`TelemetrySink::finish`], so an interrupted run's log is finalised and a killed run
//! leaves no file that looks complete. Each channel carries rosbag2's
//! `offered_qos_profiles`, and the finished `telemetry.mcap` gets the rosbag2 `metadata.yaml`
//! beside it ([`super::inspect::write_bag_metadata`]): the run folder is a bag.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use super::msgs::{encode_cdr, Clock, ContactState, MsgType, RailProfile, RunStatus, VehicleState};
use super::{topic_name, Msg, Role, StreamRate, TelemetryError, TelemetrySink, TOPICS};
use crate::config::RunConfig;

/// Name of the MCAP metadata record that describes the run.
pub const METADATA_NAME: &str = "railvib";
/// Name of the MCAP metadata record with the sampling of every topic: `rule` (the
/// [`super::SAMPLING_RULE`]) and, per topic, a JSON object with its `configured_rate`,
/// `actual_rate` [Hz], `step` [s] and `steps_per_sample`.
pub const RATES_METADATA_NAME: &str = "railvib.sample_rates";
/// Name of the attachment that holds the resolved config.
pub const CONFIG_ATTACHMENT: &str = "config.toml";

/// MCAP writer of the telemetry.
pub struct McapSink {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    tmp: PathBuf,
    path: PathBuf,
    namespace: String,
    channels: [Option<u16>; TOPICS.len()],
    sequence: [u32; TOPICS.len()],
    buf: Vec<u8>,
    /// Channel metadata: `offered_qos_profiles`, as rosbag2 writes it.
    channel_meta: BTreeMap<String, String>,
    /// Whether the log is the run's `telemetry.mcap` (not the vehicle process's part), which
    /// gets the rosbag2 `metadata.yaml` beside it when it is finished.
    bag: bool,
}

/// An MCAP error about `path`.
pub(crate) fn err(path: &Path, e: impl std::fmt::Display) -> TelemetryError {
    TelemetryError::Mcap {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Finishes an MCAP file written to `tmp` (summary, CRCs, flush, fsync) and renames it to
/// `path`.
pub(crate) fn finish_file(
    mut w: mcap::Writer<BufWriter<File>>,
    tmp: &Path,
    path: &Path,
) -> Result<(), TelemetryError> {
    w.finish().map_err(|e| err(tmp, e))?;
    let file = w
        .into_inner()
        .into_inner()
        .map_err(|e| err(tmp, e.error()))?;
    file.sync_all().map_err(|e| err(tmp, e))?;
    std::fs::rename(tmp, path).map_err(|e| err(path, e))
}

/// The hidden temporary name of `path` while it is written.
pub fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

/// MCAP writer options railvib uses: ros2 profile, zstd chunks at level 1, compression on the
/// writing thread only (no extra threads competing with the solver).
pub fn write_options() -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .profile("ros2")
        .library(format!("railvib {}", env!("CARGO_PKG_VERSION")))
        .compression(Some(mcap::Compression::Zstd))
        // Level 1 (zstd's fastest): half the CPU of the default level 3 for a few % more bytes.
        .compression_level(1)
        .compression_threads(0)
        .chunk_size(Some(1 << 20))
}

impl McapSink {
    /// Creates the log at `path` (written as a temporary until finished), with the resolved
    /// config of `cfg` and the sampling of its topics (`rates`) stored in it.
    pub fn create(
        path: &Path,
        cfg: &RunConfig,
        role: Role,
        rates: &[StreamRate],
    ) -> Result<Self, TelemetryError> {
        let tmp = temporary_name(path);
        let file = File::create(&tmp).map_err(|e| err(&tmp, e))?;
        let mut w = write_options()
            .create(BufWriter::new(file))
            .map_err(|e| err(&tmp, e))?;
        let toml = cfg.to_toml();
        let mut meta = BTreeMap::new();
        meta.insert("case".to_string(), cfg.name.clone());
        meta.insert("railvib_version".into(), env!("CARGO_PKG_VERSION").into());
        meta.insert("role".into(), role.node_name().into());
        meta.insert("namespace".into(), cfg.telemetry.ros.namespace.clone());
        meta.insert("config_toml".into(), toml.clone());
        w.write_metadata(&mcap::records::Metadata {
            name: METADATA_NAME.into(),
            metadata: meta,
        })
        .map_err(|e| err(&tmp, e))?;
        let mut sampling = BTreeMap::new();
        sampling.insert("rule".to_string(), super::SAMPLING_RULE.to_string());
        for r in rates {
            let v = serde_json::json!({
                "configured_rate": r.configured_rate,
                "actual_rate": r.actual_rate,
                "step": r.step,
                "steps_per_sample": r.steps_per_sample,
            });
            sampling.insert(r.stream.clone(), v.to_string());
        }
        w.write_metadata(&mcap::records::Metadata {
            name: RATES_METADATA_NAME.into(),
            metadata: sampling,
        })
        .map_err(|e| err(&tmp, e))?;
        w.attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: CONFIG_ATTACHMENT.into(),
            media_type: "application/toml".into(),
            data: toml.into_bytes().into(),
        })
        .map_err(|e| err(&tmp, e))?;
        Ok(Self {
            writer: Some(w),
            tmp,
            path: path.to_path_buf(),
            namespace: cfg.telemetry.ros.namespace.clone(),
            channels: [None; TOPICS.len()],
            sequence: [0; TOPICS.len()],
            buf: Vec::with_capacity(4096),
            channel_meta: BTreeMap::from([(
                "offered_qos_profiles".to_string(),
                super::inspect::offered_qos_yaml(&cfg.telemetry.ros),
            )]),
            bag: role != Role::Vehicle,
        })
    }

    fn channel<M: MsgType>(&mut self, k: usize) -> Result<u16, TelemetryError> {
        if let Some(c) = self.channels[k] {
            return Ok(c);
        }
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| err(&self.tmp, "already finished"))?;
        let sid = w
            .add_schema(&M::schema_name(), "ros2msg", M::schema_text().as_bytes())
            .map_err(|e| err(&self.tmp, e))?;
        let c = w
            .add_channel(
                sid,
                &topic_name(&self.namespace, k),
                "cdr",
                &self.channel_meta,
            )
            .map_err(|e| err(&self.tmp, e))?;
        self.channels[k] = Some(c);
        Ok(c)
    }

    fn put<M: MsgType>(&mut self, k: usize, m: &M, t: u64) -> Result<(), TelemetryError> {
        let ch = self.channel::<M>(k)?;
        encode_cdr(m, &mut self.buf).map_err(|e| err(&self.tmp, e))?;
        self.sequence[k] = self.sequence[k].wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: self.sequence[k],
            log_time: t,
            publish_time: t,
        };
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| err(&self.tmp, "already finished"))?;
        w.write_to_known_channel(&header, &self.buf)
            .map_err(|e| err(&self.tmp, e))
    }
}

impl TelemetrySink for McapSink {
    fn name(&self) -> &'static str {
        "mcap"
    }

    fn write(&mut self, msg: &Msg<'_>) -> Result<(), TelemetryError> {
        let t = msg.stamp_nanos();
        let k = msg.topic_index();
        match *msg {
            Msg::Contact(m) => self.put::<ContactState>(k, m, t),
            Msg::Vehicle(m) => self.put::<VehicleState>(k, m, t),
            Msg::Rail(m) => self.put::<RailProfile>(k, m, t),
            Msg::Status(m) => self.put::<RunStatus>(k, m, t),
            Msg::Clock(m) => self.put::<Clock>(k, m, t),
        }
    }

    fn finish(&mut self) -> Result<(), TelemetryError> {
        match self.writer.take() {
            Some(w) => {
                finish_file(w, &self.tmp, &self.path)?;
                if self.bag {
                    super::inspect::write_bag_metadata(&self.path)?;
                }
                Ok(())
            }
            None => Ok(()),
        }
    }
}
