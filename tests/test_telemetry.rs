//! Telemetry end to end, checked with independent readers (pinned Python packages from
//! tools/requirements.txt, installed by tools/test.sh):
//! - `mcap` + `mcap-ros2-support` decode `telemetry.mcap` (tools/check_mcap.py): schemas,
//!   zstd chunks, the stored config, message counts, and values against the run's CSVs;
//! - a Cyclone DDS subscriber (tools/dds_listen.py) receives the live ROS 2 topics and its
//!   samples equal the logged ones bit for bit;
//! - the physics is byte-identical with telemetry on and off;
//! - `railvib inspect`, interrupted runs, config errors.
//!
//! Tests that start a DDS participant insist on a loopback-only network namespace
//! (tools/test.sh runs the suite under `unshare -n` with `lo` up).

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// 0.03 s at 21 m/s on the default mesh (39 474 steps).
const SHORT: &[&str] = &[
    "--set",
    "motion.profile=\"constant\"",
    "--set",
    "motion.end_time=0.03",
    "--set",
    "output.plots=false",
];

/// The tests of this file run one at a time: each couples two processes in lockstep, and on a
/// 2-core machine parallel runs only thrash (and delay DDS discovery).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|p| p.into_inner())
}

fn python() -> PathBuf {
    PathBuf::from(std::env::var_os("RAILVIB_PYTHON").unwrap_or_else(|| {
        panic!(
            "RAILVIB_PYTHON is not set: run the tests with tools/test.sh, which makes the venv \
             with the pinned mcap, mcap-ros2-support and cyclonedds packages"
        )
    }))
}

fn tool(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tools")
        .join(name)
}

/// Fails unless this process sees no network interface but `lo` (a DDS participant must not
/// reach a real network).
fn assert_loopback_only() {
    // /proc/net/dev lists the interfaces of this process's network namespace (/sys/class/net
    // shows the namespace sysfs was mounted in).
    let dev = std::fs::read_to_string("/proc/net/dev").expect("/proc/net/dev");
    let mut ifs: Vec<String> = dev
        .lines()
        .skip(2)
        .filter_map(|l| l.split(':').next())
        .map(|s| s.trim().to_string())
        .collect();
    ifs.sort();
    assert_eq!(
        ifs,
        ["lo"],
        "this test starts DDS participants and must run in a loopback-only network namespace: \
         run the suite with tools/test.sh (it uses `unshare -n` and `ip link set lo up`)"
    );
}

fn json(p: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap()
}

/// Runs tools/check_mcap.py on a run folder; returns its report.
fn check_mcap(dir: &Path, state: &str) -> serde_json::Value {
    common::python_check("check_mcap.py", dir, &["--expect-state", state])
}

/// Samples among the steps 0 … steps − 1 of a signal at `rate` [Hz] over steps of `dt` [s]:
/// sample k is the step nearest to k/rate, so counted here by walking k (independent of the
/// floor formula railvib decides with) while that step is inside the run.
fn samples(steps: u64, dt: f64, rate: f64) -> u64 {
    if rate * dt >= 1.0 {
        return steps;
    }
    let mut k = 0u64;
    while ((k as f64 / rate) / dt).round() < steps as f64 {
        k += 1;
    }
    k
}

fn assert_log_matches_run(dir: &Path) {
    assert_log_matches_run_of(dir, 1);
}

/// [`assert_log_matches_run`] for a vehicle of `wheels` wheels (one contact message each).
fn assert_log_matches_run_of(dir: &Path, wheels: u64) {
    let rep = check_mcap(dir, "complete");
    let summary = json(&dir.join("summary.json"));
    let steps = summary["steps"].as_u64().unwrap();
    let dt = summary["time_step"].as_f64().unwrap();
    let counts = &rep["counts"];
    // Independent of the checker's own arithmetic: the default rates 10 kHz and 1 kHz.
    assert_eq!(counts["/railvib/contact"], wheels * samples(steps, dt, 1e4));
    assert_eq!(counts["/railvib/vehicle_state"], samples(steps, dt, 1e4));
    assert_eq!(counts["/clock"], samples(steps, dt, 1e3));
    assert!(counts["/railvib/rail_profile"].as_u64().unwrap() >= 10);
    assert_eq!(rep["compression"], serde_json::json!(["zstd"]));
    // Every contact sample falls on a timeseries.csv row (20 kHz) and agrees to its digits.
    assert_eq!(rep["contact_rows_matched"], counts["/railvib/contact"]);
    assert!(rep["contact_worst_relative_difference"].as_f64().unwrap() < 1e-9);
    assert_eq!(
        rep["vehicle_rows_matched"],
        counts["/railvib/vehicle_state"]
    );
    // The Foxglove view: one scene per rail profile, its line strip equal to the profile.
    assert_eq!(
        rep["rail_view_scenes_checked"],
        counts["/railvib/rail_profile"]
    );
    // The metadata record railvib.sample_rates agrees with the config (check_mcap.py).
    assert_eq!(rep["sample_rates_checked"], 5);
    // summary.json names the rule and each stream's rate: the CSVs and every topic, each at
    // its configured rate exactly (all are below 1/Δt).
    let rates = &summary["sample_rates"];
    assert!(rates["rule"]
        .as_str()
        .unwrap()
        .contains("nearest to each k/rate"));
    let streams: Vec<&str> = rates["streams"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["stream"].as_str().unwrap())
        .collect();
    assert_eq!(
        streams,
        [
            "timeseries.csv",
            "vehicle.csv",
            "/railvib/contact",
            "/railvib/vehicle_state",
            "/railvib/rail_profile",
            "/railvib/status",
            "/clock"
        ]
    );
    // Each at its configured rate, or 1/step where that is lower: vehicle.csv at 20 kHz over
    // exchanges of 0.1 ms is one row per exchange, 10 kHz.
    for s in rates["streams"].as_array().unwrap() {
        let (rate, step) = (
            s["configured_rate"].as_f64().unwrap(),
            s["step"].as_f64().unwrap(),
        );
        assert_eq!(
            s["actual_rate"].as_f64().unwrap(),
            rate.min(1.0 / step),
            "{s}"
        );
        if s["stream"] != "vehicle.csv" && s["stream"] != "/railvib/vehicle_state" {
            assert_eq!(step, dt, "{s}");
        }
    }
    // Nothing dropped at the default rates.
    let t = &summary["telemetry"];
    assert_eq!(t["dropped"], 0, "{t}");
    assert!(!dir.join(".telemetry.mcap.tmp").exists());
    assert!(
        !dir.join("vehicle_telemetry.mcap").exists(),
        "merged and removed"
    );
}

#[test]
fn the_two_process_log_decodes_with_mcap_ros2_support_and_matches_the_csvs() {
    let _serial = serial();
    let dir = common::temp_dir("mcap-proc");
    let mut args = SHORT.to_vec();
    args.push("--no-ros");
    common::run_ok(&args, &dir);
    assert_log_matches_run(&dir);
    let t = json(&dir.join("summary.json"))["telemetry"].clone();
    // The vehicle's messages came from the vehicle process's own log.
    assert!(t["merged_vehicle_messages"].as_u64().unwrap() > 100, "{t}");
    let sinks: Vec<&str> = t["sinks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["sink"].as_str().unwrap())
        .collect();
    assert_eq!(
        sinks,
        ["mcap", "foxglove_view"],
        "no ROS sink with --no-ros"
    );
}

#[test]
fn the_bogie_log_has_both_wheels_and_every_vehicle_body_and_matches_the_csvs() {
    let _serial = serial();
    let dir = common::temp_dir("mcap-bogie");
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs/beam_bogie_21.toml");
    let mut args = vec![cfg.to_str().unwrap()];
    args.extend(SHORT);
    args.push("--no-ros");
    common::run_ok(&args, &dir);
    assert_log_matches_run_of(&dir, 2);
}

#[test]
fn the_in_process_log_decodes_and_matches_the_csvs() {
    let _serial = serial();
    let dir = common::temp_dir("mcap-inproc");
    let mut args = SHORT.to_vec();
    args.extend(["--no-ros", "--set", "coupling.transport=\"in_process\""]);
    common::run_ok(&args, &dir);
    assert_log_matches_run(&dir);
}

#[test]
fn physics_is_identical_with_telemetry_on_and_off() {
    let _serial = serial();
    assert_loopback_only();
    let on = common::temp_dir("tel-on");
    let off = common::temp_dir("tel-off");
    let mut a = SHORT.to_vec();
    // Telemetry at every step, ROS on: the heaviest load the loop can see.
    a.extend([
        "--set",
        "telemetry.contact_rate=1e7",
        "--set",
        "telemetry.vehicle_rate=1e7",
        "--set",
        "telemetry.rail_profile_rate=1e5",
        "--set",
        "telemetry.ros.namespace=\"/tel_on_off\"",
        "--set",
        "telemetry.ros.domain_id=3",
    ]);
    common::run_ok(&a, &on);
    let mut b = SHORT.to_vec();
    b.extend(["--no-ros", "--set", "telemetry.mcap=false"]);
    common::run_ok(&b, &off);
    assert!(on.join("telemetry.mcap").exists());
    assert!(!off.join("telemetry.mcap").exists());
    for f in ["timeseries.csv", "vehicle.csv", "spectrum.csv"] {
        let x = std::fs::read(on.join(f)).unwrap();
        let y = std::fs::read(off.join(f)).unwrap();
        assert!(x.len() > 1000);
        assert!(x == y, "{f} differs with telemetry on and off");
    }
    let s_on = json(&on.join("summary.json"));
    let s_off = json(&off.join("summary.json"));
    assert_eq!(s_on["wheels"], s_off["wheels"]);
    assert!(s_off.get("telemetry").is_none());
    // Whatever was dropped under this load is counted, per record.
    let t = &s_on["telemetry"];
    let written = t["sinks"][0]["messages"].as_u64().unwrap();
    assert_eq!(
        written + t["dropped"].as_u64().unwrap(),
        t["records"].as_u64().unwrap()
    );
}

#[test]
fn a_cyclone_dds_subscriber_receives_the_live_topics() {
    dds_listener_matches_the_log(None, "dds", 1);
}

#[test]
fn a_cyclone_dds_subscriber_receives_both_wheels_of_the_bogie() {
    // Two wheels publish on one contact topic at the same steps: the listener must tell them
    // apart by wheel_id (keyed by step alone, the second wheel's message would be compared
    // with the first's and fail).
    dds_listener_matches_the_log(Some("beam_bogie_21.toml"), "dds-bogie", 2);
}

/// Runs `config` (the default case if None) with a Cyclone DDS subscriber (tools/dds_listen.py)
/// listening, and checks that what it received equals the run's MCAP log, message for
/// message, for every one of `wheels` wheels.
fn dds_listener_matches_the_log(config: Option<&str>, tag: &str, wheels: u64) {
    let _serial = serial();
    assert_loopback_only();
    let dir = common::temp_dir(tag);
    let ns = format!("/rv_{}_{}", tag.replace('-', "_"), std::process::id());
    let dump_dir = common::temp_dir(&format!("{tag}-dump"));
    let dump = dump_dir.join("received.json");
    let domain = "42";
    let mut listener = Command::new(python())
        .arg(tool("dds_listen.py"))
        .args(["--namespace", &ns, "--domain", domain, "--timeout", "120"])
        .arg("--run-dir")
        .arg(&dir)
        .arg("--dump")
        .arg(&dump)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(listener.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    assert_eq!(line.trim(), "ready", "listener did not start");
    // Long enough for discovery to settle while it runs (0.1 s of simulation).
    let t0 = Instant::now();
    let config_path = config.map(|c| {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("launch_configs")
            .join(c)
            .to_string_lossy()
            .into_owned()
    });
    let (ns_set, domain_set) = (
        format!("telemetry.ros.namespace=\"{ns}\""),
        format!("telemetry.ros.domain_id={domain}"),
    );
    let mut args: Vec<&str> = config_path.as_deref().into_iter().collect();
    args.extend([
        "--set",
        "motion.profile=\"constant\"",
        "--set",
        "motion.end_time=0.1",
        "--set",
        "output.plots=false",
        "--set",
        &ns_set,
        "--set",
        &domain_set,
    ]);
    common::run_ok(&args, &dir);
    let run_time = t0.elapsed();
    let mut report = String::new();
    out.read_line(&mut report).unwrap();
    let status = listener.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(&mut listener.stderr.take().unwrap(), &mut err).unwrap();
    assert!(
        status.success(),
        "dds_listen.py failed ({status}): {report}\n{err}"
    );
    let rep: serde_json::Value = serde_json::from_str(&report).unwrap();
    let logged = &rep["logged"];
    // Discovery takes a moment: most, not all, of the run arrives; everything that arrives
    // equals the log.
    let got = rep["contact"].as_u64().unwrap();
    let all = logged["contact"].as_u64().unwrap();
    assert!(
        got * 2 >= all,
        "received {got} of {all} contact samples in a {run_time:?} run: {report}"
    );
    for topic in ["contact", "vehicle_state", "rail_profile", "clock"] {
        assert!(rep[topic].as_u64().unwrap() > 0, "no {topic}: {report}");
        assert_eq!(
            rep["compared_with_mcap"][topic], rep[topic],
            "{topic}: {report}"
        );
    }
    assert_eq!(
        rep["contact_wheels"].as_array().map(|w| w.len() as u64),
        Some(wheels),
        "contacts of every wheel received: {report}"
    );
    assert!(rep["status"].as_u64().unwrap() >= 2);
    assert_eq!(
        rep["final_state"], 1,
        "the last status says complete: {report}"
    );
    // The negative control: the same comparison on the received samples as dumped passes, and
    // fails once one contact sample of the last wheel is altered (its force in the 10th digit,
    // or its wheel id).
    let offline = |file: &std::path::Path| {
        Command::new(python())
            .arg(tool("dds_listen.py"))
            .args(["--namespace", &ns, "--received"])
            .arg(file)
            .arg("--run-dir")
            .arg(&dir)
            .output()
            .unwrap()
    };
    let o = offline(&dump);
    assert!(
        o.status.success(),
        "the dump as received fails: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    let received: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&dump).unwrap()).unwrap();
    let last = wheels - 1;
    let k = received["contact"]
        .as_array()
        .unwrap()
        .iter()
        .position(|c| c["wheel_id"] == last)
        .expect("a contact sample of the last wheel");
    type Alter = fn(&mut serde_json::Value);
    let alterations: [(&str, Alter, &str); 2] = [
        (
            "force",
            |c| {
                let f = c["contact_force"].as_f64().unwrap();
                c["contact_force"] = (f * (1.0 + 1e-9)).into();
            },
            "contact_force",
        ),
        (
            "wheel",
            |c| {
                let w = c["wheel_id"].as_u64().unwrap();
                c["wheel_id"] = (if w == 0 { 1 } else { 0 }).into();
            },
            "contact step",
        ),
    ];
    for (what, alter, expect) in alterations {
        let mut bad = received.clone();
        alter(&mut bad["contact"][k]);
        let file = dump_dir.join(format!("altered-{what}.json"));
        std::fs::write(&file, serde_json::to_vec(&bad).unwrap()).unwrap();
        let o = offline(&file);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(!o.status.success(), "an altered {what} passed: {text}");
        assert!(text.contains(expect), "altered {what}: {text}");
    }
    let _ = std::fs::remove_dir_all(&dump_dir);
}

#[test]
fn inspect_lists_channels_counts_range_and_the_stored_config() {
    let _serial = serial();
    let dir = common::temp_dir("inspect");
    let mut args = SHORT.to_vec();
    args.push("--no-ros");
    common::run_ok(&args, &dir);
    let o = common::railvib()
        .arg("inspect")
        .arg(dir.join("telemetry.mcap"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    let info = railvib::telemetry::inspect::inspect(&dir.join("telemetry.mcap")).unwrap();
    for c in &info.channels {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(&c.topic))
            .unwrap_or_else(|| panic!("{} not listed:\n{text}", c.topic));
        assert!(line.contains(&format!("{} msgs", c.messages)), "{line}");
        assert!(line.contains(&c.schema), "{line}");
    }
    assert_eq!(info.channels.len(), 5, "{text}");
    assert!(text.contains("chunks: zstd"), "{text}");
    assert!(text.contains("from t = 0.000000 s to 0.030"), "{text}");
    let cfg = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(text.contains(&format!("stored config:\n{cfg}")), "{text}");
    let bad = common::railvib()
        .arg("inspect")
        .arg(dir.join("config.toml"))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("not an MCAP file"));
}

#[test]
fn an_interrupted_run_finalises_its_log() {
    let _serial = serial();
    let dir = common::temp_dir("tel-int");
    let mut child = common::railvib()
        .args(["run", "--quiet", "--no-ros", "--out"])
        .arg(&dir)
        .args(common::LONG)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(2500));
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert!(dir.join("INCOMPLETE").exists());
    let rep = check_mcap(&dir, "interrupted");
    assert!(rep["counts"]["/railvib/contact"].as_u64().unwrap() > 10);
    assert!(rep["counts"]["/railvib/vehicle_state"].as_u64().unwrap() > 10);
}

#[test]
fn bad_telemetry_settings_are_refused_before_stepping() {
    let _serial = serial();
    for (set, field) in [
        (
            "telemetry.ros.interfaces=[\"eth0\"]",
            "telemetry.ros.interfaces[0]",
        ),
        ("telemetry.ros.interfaces=[]", "telemetry.ros.interfaces"),
        ("telemetry.contact_rate=0", "telemetry.contact_rate"),
        (
            "telemetry.ros.namespace=\"railvib\"",
            "telemetry.ros.namespace",
        ),
        ("telemetry.ros.domain_id=300", "telemetry.ros.domain_id"),
        ("telemetry.channel_capacity=1", "telemetry.channel_capacity"),
        (
            "telemetry.rail_profile_points=1",
            "telemetry.rail_profile_points",
        ),
    ] {
        let dir = common::temp_dir("tel-bad");
        let o = common::railvib()
            .args(["run", "--quiet", "--out"])
            .arg(dir.join("run"))
            .args(["--set", set])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(field), "{set}: {err}");
        assert!(
            !dir.join("run").exists(),
            "{set}: no run folder before stepping"
        );
    }
    let o = common::railvib()
        .args(["config", "--set", "telemetry.rate=1"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("rate"));
}
