//! The run folder is a rosbag2 bag: `metadata.yaml` beside `telemetry.mcap` lists every
//! channel with its type, `cdr`, its `offered_qos_profiles` and count, so rosbag2 readers open
//! the folder (checked with the `rosbags` package, an independent reader, in the test venv):
//! after a two-process run, whose log the track merges with the vehicle's, and after an
//! in-process run.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

/// Opens the folder with rosbags: its report (topics with type, count and QoS profiles;
/// messages decoded per topic; header frames; duration and count of the metadata).
const READ_BAG: &str = r#"
import json, sys
from pathlib import Path
from rosbags.rosbag2 import Reader
from rosbags.highlevel import AnyReader
run = Path(sys.argv[1])
with Reader(run) as r:
    topics = {c.topic: {"type": c.msgtype, "count": c.msgcount,
                        "qos": len(c.ext.offered_qos_profiles)} for c in r.connections}
    info = {"duration": r.duration, "message_count": r.message_count}
decoded, frames = {}, set()
with AnyReader([run]) as r:
    for c, t, raw in r.messages():
        m = r.deserialize(raw, c.msgtype)
        decoded[c.topic] = decoded.get(c.topic, 0) + 1
        h = getattr(m, "header", None)
        if h is not None:
            frames.add(h.frame_id)
print(json.dumps({"topics": topics, "decoded": decoded, "frames": sorted(frames), **info}))
"#;

/// Messages per topic and schema name per topic of an MCAP log, read with the mcap crate.
fn log_counts(path: &Path) -> (BTreeMap<String, u64>, BTreeMap<String, String>) {
    let bytes = std::fs::read(path).unwrap();
    let mut n = BTreeMap::new();
    let mut ty = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        *n.entry(m.channel.topic.clone()).or_insert(0) += 1;
        ty.insert(
            m.channel.topic.clone(),
            m.channel.schema.as_ref().unwrap().name.clone(),
        );
        assert!(
            m.channel.metadata["offered_qos_profiles"].contains("reliability: 2"),
            "{}: best effort offered by default",
            m.channel.topic
        );
    }
    (n, ty)
}

fn check_bag(dir: &Path) {
    assert!(dir.join("metadata.yaml").exists());
    assert!(!dir.join(".metadata.yaml.tmp").exists());
    let (counts, types) = log_counts(&dir.join("telemetry.mcap"));
    assert_eq!(counts.len(), 5, "{counts:?}");
    let o = std::process::Command::new(common::python())
        .args(["-c", READ_BAG])
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "rosbags cannot open {}: {}",
        dir.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let rep: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (topic, n) in &counts {
        let t = &rep["topics"][topic];
        assert_eq!(t["count"], *n, "{topic}: {rep}");
        assert_eq!(t["type"], types[topic].as_str(), "{topic}");
        assert_eq!(t["qos"], 1, "{topic}: one offered QoS profile");
        assert_eq!(rep["decoded"][topic], *n, "{topic}: every message decodes");
    }
    assert_eq!(rep["message_count"], counts.values().sum::<u64>());
    assert_eq!(rep["frames"], serde_json::json!(["", "track"]));
    assert!(rep["duration"].as_u64().unwrap() > 9_000_000, "{rep}");
}

#[test]
fn a_run_folder_opens_as_a_rosbag2_bag() {
    let dir = common::temp_dir("bag");
    // Two processes: the track merges the vehicle's log, then writes the metadata.
    let two = dir.join("two");
    let mut args = vec!["--no-ros"];
    args.extend_from_slice(common::SHORT);
    common::run_ok(&args, &two);
    check_bag(&two);
    // One process: the log's own finish writes it.
    let one = dir.join("one");
    args.extend_from_slice(&["--set", "coupling.transport=\"in_process\""]);
    common::run_ok(&args, &one);
    check_bag(&one);
    std::fs::remove_dir_all(&dir).unwrap();
}
