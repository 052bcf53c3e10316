//! Round-trip latency of one lockstep step over the iceoryx2 transport, per waiting strategy:
//! the vehicle side (this process) sends `WheelState{n}` and waits for `InterfaceForce{n}`; the
//! track side (a child process of this binary) answers at once. No physics: this is the pure
//! cost the transport adds to a step. `shared` pins both sides to one CPU and spins with
//! `sched_yield` (shared-core placement): its round trip is two iceoryx2 hand-overs of that
//! CPU.
//!
//! `cargo bench --bench ipc_latency [-- STEPS]` (default 200 000 steps per strategy).

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use railvib::config::WaitStrategy;
use railvib::coupling::ipc::{IpcOptions, IpcTrack, IpcVehicle};
use railvib::coupling::messages::{
    Control, InterfaceForce, InterfaceKind, TrackWelcome, VehicleHello, WaitCode, WheelState,
    MAX_WHEELS, PROTOCOL_VERSION, REASON_LEN, TEXT_LEN,
};

const PEER_ENV: &str = "RAILVIB_BENCH_TRACK";

/// Options of variant `v`; `shared` also pins the calling thread to the last allowed CPU.
fn options(run_id: &str, v: &str) -> IpcOptions {
    let shared = v == "shared";
    if shared {
        let cpu = *railvib::platform::allowed_cpus().last().unwrap();
        railvib::platform::pin_current_thread(cpu).unwrap();
    }
    IpcOptions {
        run_id: run_id.into(),
        wait: parse_wait(v),
        spin: Duration::from_micros(200),
        peer_timeout: Duration::from_secs(10),
        connect_timeout: Duration::from_secs(20),
        yield_while_spinning: shared,
    }
}

fn parse_wait(s: &str) -> WaitStrategy {
    match s {
        "busy" | "shared" => WaitStrategy::Busy,
        "event" => WaitStrategy::Event,
        _ => WaitStrategy::Hybrid,
    }
}

/// The echoing track side.
fn track_side(spec: &str) {
    let mut it = spec.split(':');
    let run_id = it.next().unwrap();
    let variant = it.next().unwrap();
    let steps: u64 = it.next().unwrap().parse().unwrap();
    let mut port =
        IpcTrack::open(&options(run_id, variant), Arc::new(AtomicBool::new(false))).unwrap();
    let hello = port.wait_hello().unwrap();
    let welcome = TrackWelcome {
        protocol_version: PROTOCOL_VERSION,
        accepted: 1,
        n_wheels: 1,
        wait_strategy: WaitCode::Busy as u32,
        interface_force_size: std::mem::size_of::<InterfaceForce>() as u32,
        substeps: 1,
        dt: 1e-6,
        n_steps: steps,
        static_z: [0.0; MAX_WHEELS],
        model_id: [0; TEXT_LEN],
        reason: [0; REASON_LEN],
    };
    port.send_welcome(welcome, &hello).unwrap();
    for n in 0..steps {
        let ws = port.receive_wheel_state(n).unwrap();
        let f = InterfaceForce {
            step: ws.step,
            time: ws.time,
            n_wheels: 1,
            ..InterfaceForce::default()
        };
        port.send_force(&f).unwrap();
    }
    port.finish(steps).unwrap();
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    if let Ok(spec) = std::env::var(PEER_ENV) {
        track_side(&spec);
        return;
    }
    let steps: u64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(200_000);
    let exe = std::env::current_exe().unwrap();
    println!("round trip WheelState → InterfaceForce over iceoryx2, {steps} steps per strategy (first 1000 skipped)");
    println!(
        "{:<8} {:>10} {:>10} {:>10} {:>10} {:>12}",
        "wait", "median", "p99", "p99.9", "max", "steps/s"
    );
    for wait in ["busy", "hybrid", "event", "shared"] {
        let run_id = format!("bench-{}-{wait}", std::process::id());
        let mut child = std::process::Command::new(&exe)
            .env(PEER_ENV, format!("{run_id}:{wait}:{steps}"))
            .spawn()
            .unwrap();
        let mut port =
            IpcVehicle::open(&options(&run_id, wait), Arc::new(AtomicBool::new(false))).unwrap();
        let hello = VehicleHello {
            protocol_version: PROTOCOL_VERSION,
            interface_kind: InterfaceKind::Contact as u32,
            n_wheels: 1,
            wait_strategy: 0,
            wheel_state_size: std::mem::size_of::<WheelState>() as u32,
            interface_force_size: std::mem::size_of::<InterfaceForce>() as u32,
            control_size: std::mem::size_of::<Control>() as u32,
            communication_step_ns: 0,
            dt_limit: f64::INFINITY,
            interface_mass: [1.0; MAX_WHEELS],
            static_load: [0.0; MAX_WHEELS],
            start_x: [0.0; MAX_WHEELS],
            model_id: [0; TEXT_LEN],
        };
        port.handshake(hello).unwrap();
        let mut rtt = Vec::with_capacity(steps as usize);
        let t_all = Instant::now();
        for n in 0..steps {
            let ws = WheelState {
                step: n,
                time: n as f64 * 1e-6,
                n_wheels: 1,
                ..WheelState::default()
            };
            let t0 = Instant::now();
            port.send_wheel_state(&ws).unwrap();
            let f = port.receive_force(n).unwrap();
            rtt.push(t0.elapsed().as_secs_f64() * 1e6);
            assert_eq!(f.step, n, "lost or duplicated step");
        }
        let total = t_all.elapsed().as_secs_f64();
        port.finish(steps).unwrap();
        assert!(child.wait().unwrap().success());
        let mut s: Vec<f64> = rtt[1000.min(rtt.len())..].to_vec();
        s.sort_by(f64::total_cmp);
        println!(
            "{:<8} {:>8.2}µs {:>8.2}µs {:>8.2}µs {:>8.0}µs {:>12.0}",
            wait,
            percentile(&s, 0.5),
            percentile(&s, 0.99),
            percentile(&s, 0.999),
            s[s.len() - 1],
            steps as f64 / total
        );
    }
}
