//! Track and vehicle as separate processes over iceoryx2: bit-identical results, concurrent
//! runs, and the faults of a co-simulation (killed, interrupted, stopped and incompatible
//! peers, stale shared memory).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use railvib::config::WaitStrategy;
use railvib::coupling::ipc::{IpcOptions, IpcVehicle};
use railvib::coupling::messages::{field_text, PROTOCOL_VERSION};
use railvib::coupling::VehicleNode;
use railvib::platform::{allowed_cpus, pin_current_thread};

use common::SHORT;

use common::processes::{
    node, pids_with, signal, stderr_of, unique, wait_until_stepping, wait_within,
};
use common::LONG;

fn read(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn assert_same_outputs(a: &Path, b: &Path) {
    for f in ["timeseries.csv", "vehicle.csv", "spectrum.csv"] {
        let (x, y) = (read(a.join(f)), read(b.join(f)));
        assert!(x.len() > 1000, "{f} has data");
        assert!(
            x == y,
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn two_processes_give_results_bit_identical_to_one_process() {
    let dir = common::temp_dir("bitident");
    let (a, b) = (dir.join("processes"), dir.join("in_process"));
    common::run_ok(SHORT, &a);
    let mut args = SHORT.to_vec();
    args.extend(["--set", "coupling.transport=\"in_process\""]);
    common::run_ok(&args, &b);
    assert_same_outputs(&a, &b);
    let transport = |d: &Path| {
        let s: serde_json::Value = serde_json::from_slice(&read(d.join("summary.json"))).unwrap();
        s["transport"].as_str().unwrap().to_string()
    };
    // `auto` placement with a communication step (the default): separate cores, the vehicle
    // sleeps between exchanges.
    assert!(
        transport(&a).starts_with("iceoryx2 processes (hybrid wait, separate cores)"),
        "{}",
        transport(&a)
    );
    // Exchanging every step, the track's two rail threads share the second CPU with the
    // vehicle where the run may use exactly two CPUs.
    let per_step = dir.join("per_step");
    let mut args = SHORT.to_vec();
    args.extend(["--set", "coupling.communication_step=0.0"]);
    common::run_ok(&args, &per_step);
    let auto = if allowed_cpus().len() == 2 {
        "iceoryx2 processes (hybrid wait, shared core: track on cpus"
    } else {
        "iceoryx2 processes (hybrid wait, separate cores)"
    };
    assert!(
        transport(&per_step).starts_with(auto),
        "{}",
        transport(&per_step)
    );
    assert!(!a.join("INCOMPLETE").exists());
    // Every waiting strategy and placement moves the same bytes.
    for (tag, set) in [
        ("busy", "coupling.wait=\"busy\""),
        ("event", "coupling.wait=\"event\""),
        ("separate", "coupling.placement=\"separate_cores\""),
        ("shared", "coupling.placement=\"shared_core\""),
    ] {
        let c = dir.join(tag);
        let mut args = SHORT.to_vec();
        args.extend(["--set", set]);
        common::run_ok(&args, &c);
        assert_same_outputs(&a, &c);
    }
    assert!(transport(&dir.join("shared")).contains("shared core"));
    assert!(transport(&dir.join("separate")).contains("separate cores"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `railvib run ARGS…` from a thread pinned to one CPU: the run may use only that CPU.
fn run_on_one_cpu(args: &[&str], out: &Path) -> std::process::Output {
    let cpu = allowed_cpus()[0];
    let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    let out = out.to_path_buf();
    std::thread::spawn(move || {
        pin_current_thread(cpu).unwrap();
        common::railvib()
            .args(["run", "--quiet", "--no-ros", "--out"])
            .arg(&out)
            .args(&args)
            .output()
            .unwrap()
    })
    .join()
    .unwrap()
}

#[test]
fn shared_core_placement_on_one_cpu_is_refused_and_auto_falls_back() {
    let dir = common::temp_dir("placement");
    let mut args = SHORT.to_vec();
    args.extend(["--set", "coupling.placement=\"shared_core\""]);
    let o = run_on_one_cpu(&args, &dir.join("shared"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("coupling.placement") && err.contains("may run on 1"),
        "{err}"
    );
    let o = run_on_one_cpu(SHORT, &dir.join("auto"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_slice(&read(dir.join("auto").join("summary.json"))).unwrap();
    assert_eq!(
        s["transport"],
        "iceoryx2 processes (hybrid wait, separate cores)"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_runs_at_the_same_time_do_not_interfere() {
    let dir = common::temp_dir("concurrent");
    let speeds = ["21.0", "42.0"];
    let mut children: Vec<(Child, PathBuf)> = speeds
        .iter()
        .map(|v| {
            let out = dir.join(format!("v{v}"));
            let set = format!("motion.speed={v}");
            let child = common::railvib()
                .args(["run", "--quiet", "--out"])
                .arg(&out)
                .args(SHORT)
                .args(["--set", &set])
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            (child, out)
        })
        .collect();
    for (child, _) in children.iter_mut() {
        let (status, _) = wait_within(child, Duration::from_secs(300), "a concurrent run");
        assert!(status.success(), "{}", stderr_of(child));
    }
    // Each matches its own in-process reference: nothing crossed between the runs.
    for (v, (_, out)) in speeds.iter().zip(&children) {
        let reference = dir.join(format!("ref{v}"));
        let set = format!("motion.speed={v}");
        let mut args = SHORT.to_vec();
        args.extend(["--set", &set, "--set", "coupling.transport=\"in_process\""]);
        common::run_ok(&args, &reference);
        assert_same_outputs(out, &reference);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_vehicle_is_noticed_by_the_track_within_two_seconds() {
    let dir = common::temp_dir("killveh");
    let out = dir.join("run");
    let id = unique("kv");
    let mut track = node("track", &id, &out, LONG);
    let mut vehicle = node("vehicle", &id, &out, LONG);
    wait_until_stepping(&out);
    signal(vehicle.id(), libc::SIGKILL);
    let (status, took) = wait_within(&mut track, Duration::from_secs(10), "the track");
    let _ = vehicle.wait();
    let err = stderr_of(&mut track);
    assert!(!status.success(), "the track fails");
    // A waiting side checks the peer's liveness after every 100 ms of silence
    // (coupling::ipc::CHECK_INTERVAL): ≈ 0.1–0.2 s on an idle machine. The 2 s bound is ten
    // times that, for a loaded 2-core host; it is not a benchmark (tools/bench_processes.sh
    // times the exchange), it only tells "noticed by the liveness check" from "waited out the
    // 10 s peer timeout".
    assert!(took < Duration::from_secs(2), "noticed after {took:?}");
    assert!(
        err.contains("lost the vehicle: its process (pid")
            && (err.contains("died") || err.contains("ended")),
        "message names the lost peer: {err}"
    );
    let marker = std::fs::read_to_string(out.join("INCOMPLETE")).unwrap();
    assert!(marker.contains("lost the vehicle"), "{marker}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_track_is_noticed_by_the_vehicle_within_two_seconds() {
    let dir = common::temp_dir("killtrack");
    let out = dir.join("run");
    let id = unique("kt");
    let mut track = node("track", &id, &out, LONG);
    let mut vehicle = node("vehicle", &id, &out, LONG);
    wait_until_stepping(&out);
    signal(track.id(), libc::SIGKILL);
    let (status, took) = wait_within(&mut vehicle, Duration::from_secs(10), "the vehicle");
    let _ = track.wait();
    let err = stderr_of(&mut vehicle);
    assert!(!status.success());
    // As above: the liveness check (every 100 ms of silence) against the 10 s peer timeout.
    assert!(took < Duration::from_secs(2), "noticed after {took:?}");
    // "died" if this side finds the dead node, "ended" if another process cleaned it first.
    assert!(
        err.contains("lost the track: its process (pid")
            && (err.contains("died") || err.contains("ended")),
        "message names the lost peer: {err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn railvib_run_fails_naming_the_vehicle_when_its_child_is_killed() {
    let dir = common::temp_dir("runkill");
    let out = dir.join("run");
    let id = unique("rk");
    let mut run = common::railvib()
        .args(["run", "--quiet", "--run-id", &id, "--out"])
        .arg(&out)
        .args(LONG)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_until_stepping(&out);
    let vehicles = pids_with(&["vehicle", &id]);
    assert_eq!(vehicles.len(), 1, "one vehicle child");
    signal(vehicles[0], libc::SIGKILL);
    let (status, took) = wait_within(&mut run, Duration::from_secs(10), "railvib run");
    let err = stderr_of(&mut run);
    // A killed child is a runtime failure (1), not a usage error.
    assert_eq!(status.code(), Some(1), "{err}");
    // The track notices the lost vehicle itself (within about 0.2 s) and writes its outputs;
    // the launcher would kill it only after its 5 s grace.
    assert!(
        took < Duration::from_secs(4),
        "run ended {took:?} after the kill"
    );
    assert!(
        err.contains("the vehicle process was killed by signal 9"),
        "{err}"
    );
    assert!(err.contains("lost the vehicle"), "{err}");
    assert!(out.join("INCOMPLETE").exists());
    assert!(
        pids_with(&[&id]).is_empty(),
        "no process of the run is left"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigint_and_sigterm_stop_both_children_and_finalise_the_outputs() {
    for (sig, name) in [(libc::SIGINT, "sigint"), (libc::SIGTERM, "sigterm")] {
        let dir = common::temp_dir(name);
        let out = dir.join("run");
        let id = unique(name);
        let mut run = common::railvib()
            .args(["run", "--quiet", "--run-id", &id, "--out"])
            .arg(&out)
            .args(LONG)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        wait_until_stepping(&out);
        signal(run.id(), sig);
        let (status, _) = wait_within(&mut run, Duration::from_secs(30), "railvib run");
        let err = stderr_of(&mut run);
        assert_eq!(status.code(), Some(130), "{name}: {err}");
        assert!(pids_with(&[&id]).is_empty(), "{name}: children are gone");
        let marker = std::fs::read_to_string(out.join("INCOMPLETE")).unwrap();
        assert!(marker.contains("interrupted"), "{name}: {marker}");
        let s: serde_json::Value = serde_json::from_slice(&read(out.join("summary.json"))).unwrap();
        assert_eq!(s["status"], "interrupted", "{name}");
        let steps = s["steps"].as_u64().unwrap();
        assert!(steps > 0 && steps < s["steps_planned"].as_u64().unwrap());
        // Both sides' signals up to the interruption are in place: each file's samples run
        // from the start to within one of its sample intervals of the last step run, and a
        // few exchanges more for the vehicle, which sees the interrupt at its own step while
        // the track finishes the exchange in flight (3 exchanges behind in the one case measured; 4 allowed). How far the run got before the
        // signal depends on the host's load (a few hundred exchanges on a loaded 2-CPU host),
        // so no count is asserted.
        let dt = s["time_step"].as_f64().unwrap();
        let h = s["communication_step"].as_f64().unwrap_or(dt);
        let end = steps as f64 * dt;
        for f in ["timeseries.csv", "vehicle.csv"] {
            let t: Vec<f64> = std::fs::read_to_string(out.join(f))
                .unwrap()
                .lines()
                .skip(1)
                .map(|l| l.split(',').next().unwrap().parse::<f64>().unwrap())
                .collect();
            assert!(t.len() >= 2, "{name}: {f} has {} samples", t.len());
            let interval = t[1] - t[0];
            let last = *t.last().unwrap();
            assert!(
                t[0] == 0.0 && interval > 0.0,
                "{name}: {f} starts {:?}",
                &t[..2]
            );
            assert!(
                last <= end * (1.0 + 1e-12) && end - last <= interval + 4.0 * h,
                "{name}: {f} ends at {last} s, the run at {end} s (interval {interval} s, exchange {h} s)"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn stale_shared_memory_of_a_killed_run_does_not_break_the_next_run() {
    let dir = common::temp_dir("stale");
    let id = unique("st");
    let first = dir.join("first");
    let mut track = node("track", &id, &first, LONG);
    let mut vehicle = node("vehicle", &id, &first, LONG);
    wait_until_stepping(&first);
    // Both sides die at once: nobody cleans up.
    signal(track.id(), libc::SIGKILL);
    signal(vehicle.id(), libc::SIGKILL);
    let _ = (track.wait(), vehicle.wait());
    // Same run id, same services: the new nodes find the dead ones and remove their resources.
    let second = dir.join("second");
    let mut args = SHORT.to_vec();
    args.extend(["--run-id", &id]);
    common::run_ok(&args, &second);
    let reference = dir.join("reference");
    let mut args = SHORT.to_vec();
    args.extend(["--set", "coupling.transport=\"in_process\""]);
    common::run_ok(&args, &reference);
    assert_same_outputs(&second, &reference);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Opens the vehicle side of run `id` in this process and sends `hello`; returns the reason
/// the track gave.
fn refused_hello(
    tamper: impl Fn(&mut railvib::coupling::messages::VehicleHello),
) -> (String, String) {
    let dir = common::temp_dir("refuse");
    let out = dir.join("run");
    let id = unique("rf");
    let mut track = node("track", &id, &out, SHORT);
    let cfg = common::case(&[]);
    let opts = IpcOptions {
        run_id: id.clone(),
        wait: WaitStrategy::Hybrid,
        spin: Duration::from_micros(100),
        peer_timeout: Duration::from_secs(10),
        connect_timeout: Duration::from_secs(30),
        yield_while_spinning: false,
    };
    let mut port = IpcVehicle::open(&opts, Arc::new(AtomicBool::new(false))).unwrap();
    let mut hello = VehicleNode::new(&cfg).hello();
    tamper(&mut hello);
    let welcome = port.handshake(hello).unwrap();
    assert_eq!(welcome.accepted, 0, "refused");
    assert_eq!(welcome.protocol_version, PROTOCOL_VERSION);
    let (status, _) = wait_within(&mut track, Duration::from_secs(10), "the refusing track");
    assert!(!status.success());
    let err = stderr_of(&mut track);
    let _ = std::fs::remove_dir_all(&dir);
    (field_text(&welcome.reason), err)
}

#[test]
fn a_peer_with_another_protocol_version_is_refused_at_the_handshake() {
    // A version-2 peer: the handshake layouts are the same in both versions, so it is told.
    let (reason, err) = refused_hello(|h| h.protocol_version = 2);
    assert!(
        reason.contains("protocol version 2 (track speaks 3)"),
        "{reason}"
    );
    assert!(
        err.contains("handshake refused: protocol version 2"),
        "{err}"
    );
}

#[test]
fn a_peer_with_another_payload_layout_is_refused_at_the_handshake() {
    let (reason, err) = refused_hello(|h| h.wheel_state_size = 200);
    assert!(
        reason.contains("WheelState is 200 bytes on the vehicle, 424 on the track"),
        "{reason}"
    );
    assert!(err.contains("WheelState is 200 bytes"), "{err}");
    let (reason, _) = refused_hello(|h| h.control_size = 80);
    assert!(
        reason.contains("Control is 80 bytes on the vehicle, 144 on the track"),
        "{reason}"
    );
}

#[test]
fn a_stopped_peer_ends_the_run_with_a_timeout_after_the_configured_time() {
    let dir = common::temp_dir("sigstop");
    let out = dir.join("run");
    let id = unique("ss");
    let mut args = LONG.to_vec();
    args.extend(["--set", "coupling.peer_timeout=1.0"]);
    let mut track = node("track", &id, &out, &args);
    let mut vehicle = node("vehicle", &id, &out, &args);
    wait_until_stepping(&out);
    signal(vehicle.id(), libc::SIGSTOP);
    let (status, took) = wait_within(&mut track, Duration::from_secs(20), "the track");
    signal(vehicle.id(), libc::SIGKILL);
    signal(vehicle.id(), libc::SIGCONT);
    let _ = vehicle.wait();
    let err = stderr_of(&mut track);
    assert!(!status.success());
    // The track gives up after the 1 s timeout, then waits up to LINGER for the stopped
    // vehicle to read its abort (it cannot) and writes its outputs (measured 0.05 s alone,
    // 0.62 s beside the other process tests, over 2 s on a CI host building beside it). The
    // message below names the 1 s, so the configured timeout is the one that acted; the bound
    // only has to stay below the default 10 s timeout, which must not have been waited for.
    let bound = Duration::from_secs(10);
    println!("the track ended {took:?} after the vehicle stopped");
    assert!(
        took >= Duration::from_millis(1000) && took < bound,
        "timed out after {took:?} with peer_timeout = 1 s (bound {bound:?})"
    );
    assert!(
        err.contains("timed out after 1 s waiting for the wheel state from the vehicle"),
        "{err}"
    );
    assert!(err.contains("alive but silent"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_million_steps_pass_without_a_lost_or_duplicated_step() {
    // Both sides check the step number of every message (a gap or a repeat is a
    // StepMismatch error); a complete run of 10^6 steps is the proof. A coarse mesh keeps the
    // wall time short.
    let dir = common::temp_dir("million");
    let out = dir.join("run");
    let o = common::run_ok(
        &[
            "--set",
            "track.mesh.element_size=0.0875",
            "--set",
            "integration.time_step=1e-7",
            "--set",
            "coupling.communication_step=0.0",
            "--set",
            "coupling.interface=\"contact\"",
            "--set",
            "motion.profile=\"constant\"",
            "--set",
            "motion.end_time=0.1",
            "--set",
            "output.plots=false",
        ],
        &out,
    );
    drop(o);
    let s: serde_json::Value = serde_json::from_slice(&read(out.join("summary.json"))).unwrap();
    assert_eq!(s["steps"].as_u64(), Some(1_000_000));
    assert_eq!(s["status"], "complete");
    // Vehicle and track recorded the same steps.
    let t = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let v = std::fs::read_to_string(out.join("vehicle.csv")).unwrap();
    assert_eq!(t.lines().count(), v.lines().count());
    for (a, b) in t.lines().zip(v.lines()).skip(1) {
        assert_eq!(a.split(',').next(), b.split(',').next(), "same time stamps");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_vehicle_abort_reaches_the_track_with_its_reason() {
    let dir = common::temp_dir("abort");
    let out = dir.join("run");
    let id = unique("ab");
    let mut track = node("track", &id, &out, SHORT);
    let cfg = common::case(&[]);
    let opts = IpcOptions {
        run_id: id.clone(),
        wait: WaitStrategy::Hybrid,
        spin: Duration::from_micros(100),
        peer_timeout: Duration::from_secs(10),
        connect_timeout: Duration::from_secs(30),
        yield_while_spinning: false,
    };
    let mut port = IpcVehicle::open(&opts, Arc::new(AtomicBool::new(false))).unwrap();
    let mut vehicle = VehicleNode::new(&cfg);
    let welcome = port.handshake(vehicle.hello()).unwrap();
    vehicle.start(&welcome).unwrap();
    // Three honest steps, then an abort.
    for n in 0..3 {
        port.send_wheel_state(&vehicle.pop_outgoing().unwrap())
            .unwrap();
        let f = port.receive_force(n).unwrap();
        vehicle.advance(&f).unwrap();
    }
    port.stop(
        railvib::coupling::messages::ControlKind::Abort,
        3,
        "wheel flat detected by the outside model",
    );
    let (status, _) = wait_within(&mut track, Duration::from_secs(10), "the track");
    let err = stderr_of(&mut track);
    // An abort by the peer is a runtime failure: exit 1.
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(
        err.contains("the vehicle aborted the run: wheel flat detected by the outside model"),
        "{err}"
    );
    let marker = std::fs::read_to_string(out.join("INCOMPLETE")).unwrap();
    assert!(marker.contains("wheel flat"), "{marker}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigint_while_the_track_waits_for_a_vehicle_exits_130() {
    let dir = common::temp_dir("waitint");
    let out = dir.join("run");
    let id = unique("wi");
    let mut track = node("track", &id, &out, SHORT);
    // No vehicle comes; the track waits for a hello.
    std::thread::sleep(Duration::from_millis(500));
    signal(track.id(), libc::SIGINT);
    let (status, took) = wait_within(&mut track, Duration::from_secs(5), "the waiting track");
    let err = stderr_of(&mut track);
    assert_eq!(status.code(), Some(130), "{err}");
    // The waiting track checks its interrupt flag after every 100 ms of silence
    // (coupling::ipc::CHECK_INTERVAL); 2 s is a bound for a loaded host that still tells a
    // prompt stop from waiting out the 60 s connect timeout.
    assert!(
        took < Duration::from_secs(2),
        "stopped {took:?} after SIGINT"
    );
    assert!(
        err.contains("interrupted before a vehicle connected"),
        "{err}"
    );
    assert!(!out.exists(), "no run folder without a vehicle");
    let _ = std::fs::remove_dir_all(&dir);
}
