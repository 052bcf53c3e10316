//! Reading railvib's MCAP logs back: `railvib inspect` (channels, message counts, time range,
//! the stored config) and the merge of the vehicle process's log into the run's log.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use super::mcap_sink::{
    err, finish_file, temporary_name, write_options, CONFIG_ATTACHMENT, METADATA_NAME,
};
use super::TelemetryError;

/// Writes message `m` into `w` (writing to `tmp`), adding its schema and channel the first
/// time its source channel id appears in `ids` (source channel id → id in `w`).
fn copy_message(
    w: &mut mcap::Writer<std::io::BufWriter<std::fs::File>>,
    ids: &mut BTreeMap<u16, u16>,
    m: &mcap::Message<'_>,
    tmp: &Path,
) -> Result<(), TelemetryError> {
    let id = match ids.get(&m.channel.id) {
        Some(&id) => id,
        None => {
            let sid = match &m.channel.schema {
                Some(s) => w
                    .add_schema(&s.name, &s.encoding, &s.data)
                    .map_err(|e| err(tmp, e))?,
                None => 0,
            };
            let id = w
                .add_channel(
                    sid,
                    &m.channel.topic,
                    &m.channel.message_encoding,
                    &m.channel.metadata,
                )
                .map_err(|e| err(tmp, e))?;
            ids.insert(m.channel.id, id);
            id
        }
    };
    let header = mcap::records::MessageHeader {
        channel_id: id,
        sequence: m.sequence,
        log_time: m.log_time,
        publish_time: m.publish_time,
    };
    w.write_to_known_channel(&header, &m.data)
        .map_err(|e| err(tmp, e))
}

/// Rewrites the MCAP log `src` of a process that died while writing it (no footer, the last
/// chunk cut off; `src` is then usually the log's temporary name) as the complete file `dst`
/// holding every record up to the damage: metadata, attachments, schemas, channels and the
/// messages of every whole chunk; `src` is removed. Returns the messages kept, or `None` if
/// `src` is `dst` and complete already (it is then left as it is).
pub fn recover_truncated(src: &Path, dst: &Path) -> Result<Option<u64>, TelemetryError> {
    let path = src;
    let buf = std::fs::read(path).map_err(|e| err(path, e))?;
    let complete = buf.len() >= mcap::MAGIC.len() * 2
        && buf.ends_with(mcap::MAGIC)
        && mcap::MessageStream::new(&buf).is_ok_and(|mut s| s.all(|m| m.is_ok()));
    if complete && src == dst {
        return Ok(None);
    }
    if !buf.starts_with(mcap::MAGIC) {
        return Err(err(
            path,
            format!(
                "nothing to recover: {} bytes without an MCAP header (the process died before its first write)",
                buf.len()
            ),
        ));
    }
    let lenient = || mcap::read::Options::IgnoreEndMagic.into();
    let tmp = temporary_name(&dst.with_extension("recovering"));
    let file = std::fs::File::create(&tmp).map_err(|e| err(&tmp, e))?;
    let mut w = write_options()
        .create(std::io::BufWriter::new(file))
        .map_err(|e| err(&tmp, e))?;
    let reader =
        mcap::read::LinearReader::new_with_options(&buf, lenient()).map_err(|e| err(path, e))?;
    for rec in reader.map_while(Result::ok) {
        match rec {
            mcap::records::Record::Metadata(m) => {
                w.write_metadata(&m).map_err(|e| err(&tmp, e))?;
            }
            mcap::records::Record::Attachment { header, data, .. } => {
                w.attach(&mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                })
                .map_err(|e| err(&tmp, e))?;
            }
            _ => {}
        }
    }
    let mut ids: BTreeMap<u16, u16> = BTreeMap::new();
    let mut kept = 0u64;
    let stream =
        mcap::MessageStream::new_with_options(&buf, lenient()).map_err(|e| err(path, e))?;
    for m in stream.map_while(Result::ok) {
        copy_message(&mut w, &mut ids, &m, &tmp)?;
        kept += 1;
    }
    finish_file(w, &tmp, dst)?;
    if src != dst {
        std::fs::remove_file(src).map_err(|e| err(src, e))?;
    }
    Ok(Some(kept))
}

/// One channel of an MCAP file.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    /// Topic.
    pub topic: String,
    /// Schema name (e.g. `railvib_msgs/msg/ContactState`), empty without schema.
    pub schema: String,
    /// Schema encoding (e.g. `ros2msg`).
    pub schema_encoding: String,
    /// Message encoding (e.g. `cdr`).
    pub message_encoding: String,
    /// Messages on the channel.
    pub messages: u64,
    /// First and last log time [ns].
    pub time_range: Option<(u64, u64)>,
}

/// What `railvib inspect` reports about an MCAP file.
#[derive(Debug, Clone, PartialEq)]
pub struct McapInfo {
    /// File size [bytes].
    pub bytes: u64,
    /// Profile from the header.
    pub profile: String,
    /// Writing library from the header.
    pub library: String,
    /// Channels, sorted by topic.
    pub channels: Vec<ChannelInfo>,
    /// Messages in all.
    pub messages: u64,
    /// First and last log time over all messages [ns].
    pub time_range: Option<(u64, u64)>,
    /// Chunk compressions seen (e.g. `zstd`).
    pub compression: Vec<String>,
    /// Metadata records: name → key/value pairs.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Attachment names.
    pub attachments: Vec<String>,
    /// The stored run config (attachment `config.toml`, else the metadata copy).
    pub config: Option<String>,
}

/// Reads `path` and describes it. Every message is visited, so counts hold even for a file
/// without a summary section.
pub fn inspect(path: &Path) -> Result<McapInfo, TelemetryError> {
    let buf = std::fs::read(path).map_err(|e| err(path, e))?;
    if !buf.starts_with(mcap::MAGIC) {
        return Err(err(
            path,
            "not an MCAP file (it does not start with the MCAP magic bytes)",
        ));
    }
    let mut info = McapInfo {
        bytes: buf.len() as u64,
        profile: String::new(),
        library: String::new(),
        channels: Vec::new(),
        messages: 0,
        time_range: None,
        compression: Vec::new(),
        metadata: Vec::new(),
        attachments: Vec::new(),
        config: None,
    };
    let mut meta_config = None;
    let reader = mcap::read::LinearReader::new(&buf)
        .map_err(|e| err(path, format!("not an MCAP file: {e}")))?;
    for rec in reader {
        match rec.map_err(|e| err(path, e))? {
            mcap::records::Record::Header(h) => {
                info.profile = h.profile;
                info.library = h.library;
            }
            mcap::records::Record::Chunk { header, .. } => {
                let c = if header.compression.is_empty() {
                    "none".to_string()
                } else {
                    header.compression
                };
                if !info.compression.contains(&c) {
                    info.compression.push(c);
                }
            }
            mcap::records::Record::Metadata(m) => {
                if m.name == METADATA_NAME {
                    meta_config = m.metadata.get("config_toml").cloned();
                }
                info.metadata.push((m.name, m.metadata));
            }
            mcap::records::Record::Attachment { header, data, .. } => {
                if header.name == CONFIG_ATTACHMENT && info.config.is_none() {
                    info.config = Some(String::from_utf8_lossy(&data).into_owned());
                }
                info.attachments.push(header.name);
            }
            _ => {}
        }
    }
    if info.config.is_none() {
        info.config = meta_config;
    }
    let mut by_channel: BTreeMap<u16, ChannelInfo> = BTreeMap::new();
    let stream = mcap::MessageStream::new(&buf).map_err(|e| err(path, e))?;
    for m in stream {
        let m = m.map_err(|e| err(path, e))?;
        let c = by_channel
            .entry(m.channel.id)
            .or_insert_with(|| ChannelInfo {
                topic: m.channel.topic.clone(),
                schema: m
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default(),
                schema_encoding: m
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| s.encoding.clone())
                    .unwrap_or_default(),
                message_encoding: m.channel.message_encoding.clone(),
                messages: 0,
                time_range: None,
            });
        c.messages += 1;
        c.time_range = Some(widen(c.time_range, m.log_time));
        info.messages += 1;
        info.time_range = Some(widen(info.time_range, m.log_time));
    }
    info.channels = by_channel.into_values().collect();
    info.channels.sort_by(|a, b| a.topic.cmp(&b.topic));
    Ok(info)
}

fn widen(r: Option<(u64, u64)>, t: u64) -> (u64, u64) {
    match r {
        None => (t, t),
        Some((a, b)) => (a.min(t), b.max(t)),
    }
}

fn seconds(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

impl fmt::Display for McapInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} bytes, profile {:?}, written by {:?}, chunks: {}",
            self.bytes,
            self.profile,
            self.library,
            if self.compression.is_empty() {
                "none".to_string()
            } else {
                self.compression.join(", ")
            }
        )?;
        match self.time_range {
            Some((a, b)) => writeln!(
                f,
                "{} messages from t = {:.6} s to {:.6} s (simulation time)",
                self.messages,
                seconds(a),
                seconds(b)
            )?,
            None => writeln!(f, "no messages")?,
        }
        writeln!(f, "channels:")?;
        let w = self
            .channels
            .iter()
            .map(|c| c.topic.len())
            .max()
            .unwrap_or(5);
        for c in &self.channels {
            let range = c
                .time_range
                .map(|(a, b)| format!("{:.6} .. {:.6} s", seconds(a), seconds(b)))
                .unwrap_or_default();
            writeln!(
                f,
                "  {:<w$}  {:>8} msgs  {}  {} ({}/{})",
                c.topic, c.messages, range, c.schema, c.schema_encoding, c.message_encoding
            )?;
        }
        if !self.attachments.is_empty() {
            writeln!(f, "attachments: {}", self.attachments.join(", "))?;
        }
        for (name, m) in &self.metadata {
            let keys: Vec<String> = m
                .iter()
                .filter(|(k, _)| k.as_str() != "config_toml")
                .map(|(k, v)| format!("{k}={v}"))
                .collect();
            writeln!(f, "metadata {name}: {}", keys.join(", "))?;
        }
        match &self.config {
            Some(c) => write!(f, "stored config:\n{c}"),
            None => writeln!(f, "no stored config"),
        }
    }
}

/// Copies every message of `part` (with its channels and schemas) into `target`, rewriting
/// `target` atomically; metadata and attachments of `target` are kept. `part` is removed
/// afterwards, and the rosbag2 `metadata.yaml` beside `target` is written again. Used to fold the vehicle process's log into the run's `telemetry.mcap`.
pub fn merge_into(target: &Path, part: &Path) -> Result<u64, TelemetryError> {
    let a = std::fs::read(target).map_err(|e| err(target, e))?;
    let b = std::fs::read(part).map_err(|e| err(part, e))?;
    let tmp = temporary_name(target);
    let file = std::fs::File::create(&tmp).map_err(|e| err(&tmp, e))?;
    let mut w = write_options()
        .create(std::io::BufWriter::new(file))
        .map_err(|e| err(&tmp, e))?;
    let reader = mcap::read::LinearReader::new(&a).map_err(|e| err(target, e))?;
    for rec in reader {
        match rec.map_err(|e| err(target, e))? {
            mcap::records::Record::Metadata(m) => {
                w.write_metadata(&m).map_err(|e| err(&tmp, e))?;
            }
            mcap::records::Record::Attachment { header, data, .. } => {
                w.attach(&mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                })
                .map_err(|e| err(&tmp, e))?;
            }
            _ => {}
        }
    }
    let mut copied = 0u64;
    for (src, buf) in [(target, &a), (part, &b)] {
        // Channel ids of this source → ids in the merged file.
        let mut ids: BTreeMap<u16, u16> = BTreeMap::new();
        for m in mcap::MessageStream::new(buf).map_err(|e| err(src, e))? {
            let m = m.map_err(|e| err(src, e))?;
            copy_message(&mut w, &mut ids, &m, &tmp)?;
            if src == part {
                copied += 1;
            }
        }
    }
    finish_file(w, &tmp, target)?;
    std::fs::remove_file(part).map_err(|e| err(part, e))?;
    // The bag's metadata lists the merged channels and counts.
    write_bag_metadata(target)?;
    Ok(copied)
}

/// File name of the rosbag2 metadata beside `telemetry.mcap`: with it the run folder is a
/// rosbag2 bag (`ros2 bag info RUN`, `ros2 bag play RUN`, rosbag2 readers) of that one file.
pub const BAG_METADATA: &str = "metadata.yaml";

/// The QoS railvib's publishers offer, as rosbag2 stores `offered_qos_profiles` (a YAML list
/// of one profile; the enum values of rmw: history 1 = keep last, reliability 1 = reliable,
/// 2 = best effort, durability 2 = volatile, liveliness 1 = automatic; infinite durations as
/// Jazzy writes them).
pub fn offered_qos_yaml(ros: &crate::config::RosConfig) -> String {
    let reliability = match ros.reliability {
        crate::config::RosReliability::Reliable => 1,
        crate::config::RosReliability::BestEffort => 2,
    };
    let never = "\n    sec: 9223372036\n    nsec: 854775807";
    format!(
        "- history: 1\n  depth: {}\n  reliability: {reliability}\n  durability: 2\n  deadline:{never}\n  \
         lifespan:{never}\n  liveliness: 1\n  liveliness_lease_duration:{never}\n  \
         avoid_ros_namespace_conventions: false",
        ros.depth
    )
}

/// `s` as a YAML double-quoted scalar.
fn yaml_string(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            c if (c as u32) < 0x20 => q.push_str(&format!("\\x{:02x}", c as u32)),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

/// Writes [`BAG_METADATA`] beside the finished MCAP log `mcap` (rosbag2 format version 8,
/// storage `mcap`, distro `jazzy`): every channel with its type, `cdr`, its
/// `offered_qos_profiles` (the channel's metadata key of that name) and message count, from the
/// log's summary section; the time range of the messages. Written under a temporary name and
/// renamed, like the log.
pub fn write_bag_metadata(mcap: &Path) -> Result<(), TelemetryError> {
    let buf = std::fs::read(mcap).map_err(|e| err(mcap, e))?;
    let summary = mcap::Summary::read(&buf)
        .map_err(|e| err(mcap, e))?
        .ok_or_else(|| err(mcap, "no summary section"))?;
    let stats = summary
        .stats
        .clone()
        .ok_or_else(|| err(mcap, "no statistics record"))?;
    let (start, end) = if stats.message_count > 0 {
        (stats.message_start_time, stats.message_end_time)
    } else {
        (0, 0)
    };
    let file = mcap
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut channels: Vec<_> = summary.channels.values().cloned().collect();
    channels.sort_by(|a, b| a.topic.cmp(&b.topic));
    let mut topics = String::new();
    for c in &channels {
        let ty = c
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        let n = stats
            .channel_message_counts
            .get(&c.id)
            .copied()
            .unwrap_or(0);
        let qos = c
            .metadata
            .get("offered_qos_profiles")
            .cloned()
            .unwrap_or_default();
        topics.push_str(&format!(
            "    - topic_metadata:\n        name: {}\n        type: {}\n        \
             serialization_format: {}\n        offered_qos_profiles: {}\n        \
             type_description_hash: \"\"\n      message_count: {n}\n",
            yaml_string(&c.topic),
            yaml_string(&ty),
            yaml_string(&c.message_encoding),
            yaml_string(&qos),
        ));
    }
    let text = format!(
        "rosbag2_bagfile_information:\n  version: 8\n  storage_identifier: mcap\n  duration:\n    \
         nanoseconds: {d}\n  starting_time:\n    nanoseconds_since_epoch: {start}\n  \
         message_count: {m}\n  topics_with_message_count:\n{topics}  compression_format: \"\"\n  \
         compression_mode: \"\"\n  relative_file_paths:\n    - {f}\n  files:\n    - path: {f}\n      \
         starting_time:\n        nanoseconds_since_epoch: {start}\n      duration:\n        \
         nanoseconds: {d}\n      message_count: {m}\n  custom_data: {{}}\n  ros_distro: jazzy\n",
        d = end - start,
        m = stats.message_count,
        f = yaml_string(&file),
    );
    let path = mcap.with_file_name(BAG_METADATA);
    let tmp = temporary_name(&path);
    std::fs::write(&tmp, text).map_err(|e| err(&tmp, e))?;
    std::fs::rename(&tmp, &path).map_err(|e| err(&path, e))
}
