//! Interruption (SIGINT) of every kind of run: in one process, the plane track, the bogie, and
//! inside and before the analysis window. Each ends with exit 130, its folder marked
//! `INCOMPLETE` with the cause, a summary that says `interrupted`, and, inside the window,
//! figures of the part of the window it reached, said to be partial. (The two-process beam
//! case, SIGTERM, and a signal before the handshake are in `test_processes.rs`.)

mod common;

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use common::processes::{signal, stderr_of, wait_within};

/// A beam run far longer than any test waits: 5 s at 1 m/s (6.6 M steps), every step sampled
/// on the contact topic, so that the log fills its first chunk within a few hundred steps.
const LONG_BEAM: &[&str] = &[
    "--set",
    "motion.profile=\"constant\"",
    "--set",
    "motion.end_time=5.0",
    "--set",
    "motion.speed=1.0",
    "--set",
    "telemetry.contact_rate=1e7",
];

/// What an interrupted run left.
struct Interrupted {
    out: PathBuf,
    summary: serde_json::Value,
    marker: String,
    stderr: String,
}

/// Runs `railvib run ARGS` into a fresh folder, sends SIGINT once its streamed log holds a
/// whole chunk (≥ 64 KiB: thousands of steps, whatever the load of the machine), and returns
/// what it left after it exited with 130.
fn interrupt(tag: &str, args: &[&str]) -> Interrupted {
    let out = common::temp_dir(tag).join("run");
    let mut child = common::railvib()
        .args(["run", "--quiet", "--no-ros", "--out"])
        .arg(&out)
        .args(args)
        .args(["--set", "output.plots=false"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let partial = out.join(".telemetry.mcap.tmp");
    let t0 = Instant::now();
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) < 1 << 16 {
        if let Some(st) = child.try_wait().unwrap() {
            panic!(
                "{tag}: the run ended ({st}) before it was interrupted: {}",
                stderr_of(&mut child)
            );
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "{tag}: the log never grew"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    signal(child.id(), libc::SIGINT);
    let (status, _) = wait_within(&mut child, Duration::from_secs(60), tag);
    let stderr = stderr_of(&mut child);
    assert_eq!(status.code(), Some(130), "{tag}: {stderr}");
    let marker = std::fs::read_to_string(out.join("INCOMPLETE"))
        .unwrap_or_else(|e| panic!("{tag}: no INCOMPLETE ({e}): {stderr}"));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted", "{tag}");
    let (steps, planned) = (
        summary["steps"].as_u64().unwrap(),
        summary["steps_planned"].as_u64().unwrap(),
    );
    assert!(steps > 0 && steps < planned, "{tag}: {steps} of {planned}");
    assert!(
        marker.contains(&format!("interrupted after {steps} of {planned} steps")),
        "{tag}: {marker}"
    );
    // The outputs are there, and the log is a complete MCAP file that railvib reads.
    for f in [
        "timeseries.csv",
        "vehicle.csv",
        "spectrum.csv",
        "telemetry.mcap",
    ] {
        assert!(out.join(f).is_file(), "{tag}: {f} missing");
    }
    let o = common::railvib()
        .arg("inspect")
        .arg(out.join("telemetry.mcap"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{tag}: inspect failed");
    Interrupted {
        out,
        summary,
        marker,
        stderr,
    }
}

/// The last time of `timeseries.csv` [s].
fn last_time(out: &Path) -> f64 {
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let last = text
        .lines()
        .rev()
        .find(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .expect("a data row");
    last.split(',').next().unwrap().parse().unwrap()
}

/// An interruption inside the window: the summary's covered window is [start, stop time], the
/// statistics are the part's (finite, about the static load), and the marker says so.
///
/// The beam runs open their window at 0.1 ms: the signal comes once the log holds 64 KB, which
/// on a loaded 2-core machine was as early as 0.7 ms of the bogie's simulated time.
fn check_partial_window(r: &Interrupted, tag: &str, wheels: usize) {
    let s = &r.summary;
    let w = s["analysis_window"].as_array().unwrap();
    let (w0, w1) = (w[0].as_f64().unwrap(), w[1].as_f64().unwrap());
    let stop = s["simulated_time"].as_f64().unwrap();
    assert!(
        stop > w0 && stop < w1,
        "{tag}: stopped at {stop} s, window {w0} … {w1}"
    );
    let covered = s["analysis_window_covered"].as_array().expect("covered");
    assert_eq!(covered[0].as_f64(), Some(w0), "{tag}");
    assert_eq!(covered[1].as_f64(), Some(stop), "{tag}");
    // The CSV ends within a sample interval of the stop.
    let rate = s["sample_rates"]["streams"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["stream"] == "timeseries.csv")
        .expect("the rate of timeseries.csv")["actual_rate"]
        .as_f64()
        .unwrap();
    assert!(
        (stop - last_time(&r.out)) <= 1.0 / rate + s["time_step"].as_f64().unwrap(),
        "{tag}"
    );
    let ws = s["wheels"].as_array().unwrap();
    assert_eq!(ws.len(), wheels, "{tag}");
    for w in ws {
        let cf = &w["contact_force"];
        let (mean, load) = (
            cf["mean"].as_f64().unwrap(),
            w["static_load"].as_f64().unwrap(),
        );
        assert!(
            (mean / load - 1.0).abs() < 0.05,
            "{tag}: partial-window mean {mean} N, static load {load} N"
        );
        assert!(cf["peak_to_peak"].as_f64().unwrap().is_finite(), "{tag}");
    }
    for text in [&r.marker, &r.stderr] {
        assert!(
            text.contains("is covered only to") && text.contains("partial figures"),
            "{tag}: {text}"
        );
    }
}

#[test]
fn an_in_process_run_interrupted_inside_the_window_gives_partial_figures_and_says_so() {
    let r = interrupt(
        "int-inproc",
        &[
            &[
                "--set",
                "coupling.transport=\"in_process\"",
                "--set",
                "analysis.window_start=1e-4",
            ],
            LONG_BEAM,
        ]
        .concat(),
    );
    assert_eq!(r.summary["transport"], "in_process");
    check_partial_window(&r, "in-process", 1);
    let _ = std::fs::remove_dir_all(r.out.parent().unwrap());
}

#[test]
fn a_run_interrupted_before_the_window_says_it_has_no_window_figures() {
    let r = interrupt(
        "int-before",
        &[
            &[
                "--set",
                "coupling.transport=\"in_process\"",
                "--set",
                "analysis.window_start=4.5",
            ],
            LONG_BEAM,
        ]
        .concat(),
    );
    assert!(
        r.summary["analysis_window_covered"].is_null(),
        "{}",
        r.summary
    );
    assert!(
        r.marker
            .contains("stopped before the analysis window 4.5 … 5 s"),
        "{}",
        r.marker
    );
    let _ = std::fs::remove_dir_all(r.out.parent().unwrap());
}

#[test]
fn a_bogie_run_interrupted_in_two_processes_finalises_both_wheels() {
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs/beam_bogie_21.toml");
    let r = interrupt(
        "int-bogie",
        &[
            &[
                cfg.to_str().unwrap(),
                "--set",
                "coupling.transport=\"processes\"",
                "--set",
                "analysis.window_start=1e-4",
            ],
            LONG_BEAM,
        ]
        .concat(),
    );
    check_partial_window(&r, "bogie", 2);
    let _ = std::fs::remove_dir_all(r.out.parent().unwrap());
}

#[test]
fn a_plane_run_interrupted_finalises_its_outputs() {
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs/plane_smoke_single.toml");
    let r = interrupt(
        "int-plane",
        &[
            cfg.to_str().unwrap(),
            "--set",
            "motion.end_time=0.2",
            "--set",
            "motion.speed=1.0",
            "--set",
            "analysis.window_start=1e-5",
            "--set",
            "telemetry.contact_rate=1e7",
        ],
    );
    check_partial_window(&r, "plane", 1);
    // The plane's own columns are finalised too.
    let header = std::fs::read_to_string(r.out.join("timeseries.csv")).unwrap();
    assert!(header.contains("peak_pressure [Pa]"));
    let _ = std::fs::remove_dir_all(r.out.parent().unwrap());
}
