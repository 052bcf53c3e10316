//! The Foxglove layout `tools/foxglove_layout.json` (rail view, contact force, run status):
//! every panel it places is defined, and every topic and field it reads is one railvib
//! publishes — by name (`telemetry::topic_name`, the message definitions) and in the files of
//! a real run (`telemetry.mcap`, `rail_view.mcap`).

mod common;

use std::collections::BTreeSet;
use std::path::Path;

use serde_json::Value;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn layout() -> Value {
    let p = repo().join("tools/foxglove_layout.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The panel ids of a layout tree.
fn panels(node: &Value, out: &mut BTreeSet<String>) {
    match node {
        Value::String(id) => {
            out.insert(id.clone());
        }
        Value::Object(o) => {
            panels(&o["first"], out);
            panels(&o["second"], out);
        }
        _ => panic!("layout node {node}"),
    }
}

/// (topic, fields) a message path reads: `/railvib/contact{wheel_id==0}.contact_force` →
/// (`/railvib/contact`, [`wheel_id`, `contact_force`]).
fn path_parts(path: &str) -> (String, Vec<String>) {
    let end = path.find(['{', '.']).unwrap_or(path.len());
    let topic = path[..end].to_string();
    let mut fields = Vec::new();
    let mut rest = &path[end..];
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix('{') {
            let close = r.find('}').unwrap();
            let filter = &r[..close];
            fields.push(filter.split("==").next().unwrap().trim().to_string());
            rest = &r[close + 1..];
        } else if let Some(r) = rest.strip_prefix('.') {
            let e = r.find(['{', '.']).unwrap_or(r.len());
            fields.push(r[..e].to_string());
            rest = &r[e..];
        } else {
            panic!("message path {path}");
        }
    }
    (topic, fields)
}

/// Field names of a `.msg` file of the interface package.
fn msg_fields(name: &str) -> BTreeSet<String> {
    std::fs::read_to_string(repo().join("msgs/msg").join(name))
        .unwrap()
        .lines()
        .map(|l| l.split('#').next().unwrap().trim())
        .filter(|l| !l.is_empty() && !l.contains('='))
        .map(|l| l.split_whitespace().nth(1).unwrap().to_string())
        .collect()
}

/// Every (topic, fields) the layout reads.
fn layout_reads(l: &Value) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    for (id, cfg) in l["configById"].as_object().unwrap() {
        if id.starts_with("3D!") {
            for t in cfg["topics"].as_object().unwrap().keys() {
                out.push((t.clone(), Vec::new()));
            }
        } else if id.starts_with("Plot!") {
            for p in cfg["paths"].as_array().unwrap() {
                out.push(path_parts(p["value"].as_str().unwrap()));
            }
        } else if id.starts_with("RawMessages!") {
            out.push(path_parts(cfg["topicPath"].as_str().unwrap()));
        } else {
            panic!("panel {id}: the test knows 3D, Plot and RawMessages panels");
        }
    }
    out
}

#[test]
fn the_layout_reads_only_topics_and_fields_railvib_publishes() {
    let l = layout();
    let mut placed = BTreeSet::new();
    panels(&l["layout"], &mut placed);
    let defined: BTreeSet<String> = l["configById"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    assert_eq!(placed, defined, "every panel placed once and defined");

    let ns = railvib::config::RunConfig::default()
        .telemetry
        .ros
        .namespace;
    let mut published: BTreeSet<String> = (0..railvib::telemetry::TOPICS.len())
        .map(|i| railvib::telemetry::topic_name(&ns, i))
        .collect();
    published.insert(railvib::telemetry::foxglove::RAIL_VIEW_TOPIC.to_string());
    let definition = |topic: &str| match topic.rsplit('/').next().unwrap() {
        "contact" => Some("ContactState.msg"),
        "status" => Some("RunStatus.msg"),
        "vehicle_state" => Some("VehicleState.msg"),
        "rail_profile" => Some("RailProfile.msg"),
        _ => None,
    };
    let reads = layout_reads(&l);
    let topics: BTreeSet<&str> = reads.iter().map(|(t, _)| t.as_str()).collect();
    // What the layout is for: the rail view, the contact force and the status.
    for t in ["/railvib/rail_view", "/railvib/contact", "/railvib/status"] {
        assert!(topics.contains(t), "the layout shows {t}");
    }
    for (topic, fields) in &reads {
        assert!(
            published.contains(topic),
            "{topic} is not published: {published:?}"
        );
        if let Some(msg) = definition(topic) {
            let have = msg_fields(msg);
            for f in fields {
                assert!(
                    have.contains(f),
                    "{topic}: {msg} has no field `{f}` ({have:?})"
                );
            }
        }
    }

    // A real run has each of them, the rail view in the frame the 3D panel follows.
    let dir = common::temp_dir("layout");
    let out = dir.join("run");
    let mut args = vec!["--no-ros"];
    args.extend_from_slice(common::SHORT);
    common::run_ok(&args, &out);
    let mut seen = BTreeSet::new();
    let mut frames = BTreeSet::new();
    for file in ["telemetry.mcap", "rail_view.mcap"] {
        let bytes = std::fs::read(out.join(file)).unwrap();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            if m.channel.topic == railvib::telemetry::foxglove::RAIL_VIEW_TOPIC {
                let scene: Value = serde_json::from_slice(&m.data).unwrap();
                frames.insert(
                    scene["entities"][0]["frame_id"]
                        .as_str()
                        .unwrap()
                        .to_string(),
                );
            }
            seen.insert(m.channel.topic.clone());
        }
    }
    for t in &topics {
        assert!(seen.contains(*t), "{t} not in the run's logs: {seen:?}");
    }
    let follow = l["configById"]["3D!railview"]["followTf"].as_str().unwrap();
    assert_eq!(frames, BTreeSet::from([follow.to_string()]));
    std::fs::remove_dir_all(&dir).unwrap();
}
