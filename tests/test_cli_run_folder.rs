//! The main job end to end: `railvib run` with the embedded default case (shortened and on the
//! coarse mesh through `--set`) writes a complete run folder that other tools can read.

mod common;

use railvib::config::RunConfig;

#[test]
fn run_writes_a_complete_run_folder_from_any_directory() {
    let dir = common::temp_dir("cli");
    let out = dir.join("case");
    let o = common::railvib()
        .current_dir(&dir)
        .args(["run", "--out", "case"])
        .args(["--set", "track.mesh.element_size=0.00875"])
        .args([
            "--set",
            "motion.ramp_time=0.02",
            "--set",
            "motion.end_time=0.04",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("real-time factor"), "{stdout}");
    for f in [
        "config.toml",
        "summary.json",
        "timeseries.csv",
        "spectrum.csv",
        "contact_force.png",
        "contact_force_spectrum.png",
        "wheel_displacement.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(!out.join("INCOMPLETE").exists());
    for png in [
        "contact_force.png",
        "contact_force_spectrum.png",
        "wheel_displacement.png",
    ] {
        let b = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{png} is not a PNG");
        assert!(b.len() > 10_000, "{png} is suspiciously small");
    }
    // The resolved config reads back as the config that ran.
    let resolved = RunConfig::from_file_with_overrides(&out.join("config.toml"), &[]).unwrap();
    assert_eq!(resolved.track.mesh.element_size, 0.00875);
    assert_eq!(resolved.motion.end_time, 0.04);
    // Summary.
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "complete");
    let steps = s["steps"].as_u64().unwrap();
    let dt = s["time_step"].as_f64().unwrap();
    assert!((steps as f64 * dt - 0.04).abs() < dt);
    for key in ["wall_time", "real_time_factor", "stable_time_step"] {
        assert!(s[key].as_f64().unwrap() > 0.0, "{key}");
    }
    let w = &s["wheels"][0];
    for key in [
        "mean",
        "peak_to_peak",
        "rms",
        "dominant_frequency",
        "dominant_amplitude",
    ] {
        assert!(w["contact_force"][key].is_number(), "contact_force.{key}");
    }
    assert_eq!(
        w["contact_force"]["sleeper_passing_harmonics"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    assert!(w["wheel_displacement"]["peak_to_peak"].is_number());
    // Time series: units in the header, one row per sample, the mean force near the load.
    let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = ts.lines();
    let header = lines.next().unwrap();
    for col in [
        "time [s]",
        "wheel_x [m]",
        "contact_force [N]",
        "wheel_z [m]",
        "rail_z [m]",
    ] {
        assert!(header.contains(col), "column {col}");
    }
    let vehicle = std::fs::read_to_string(out.join("vehicle.csv")).unwrap();
    assert!(vehicle.starts_with("time [s],wheel_z [m],sprung_mass_z [m],primary_force [N]"));
    // The vehicle is sampled at the exchanges (100 µs, inside the 20 kHz time-series rate):
    // one row per exchange, each at the time of a track row.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let exchanges = summary["exchanges"].as_u64().unwrap() as usize;
    assert_eq!(exchanges, 400);
    assert_eq!(vehicle.lines().count(), exchanges + 1, "a row per exchange");
    let track_times: std::collections::HashSet<&str> = ts
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    for l in vehicle.lines().skip(1) {
        let t = l.split(',').next().unwrap();
        assert!(
            track_times.contains(t),
            "vehicle row at {t} s has no track row"
        );
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    assert!(
        rows.len() > 700,
        "{} rows at 20 kHz over 0.04 s",
        rows.len()
    );
    let mean = rows.iter().map(|r| r[2]).sum::<f64>() / rows.len() as f64;
    assert!((mean / 1e5 - 1.0).abs() < 0.02, "mean force {mean}");
    // Spectrum: frequency and amplitude columns, DC = mean of the window.
    let sp = std::fs::read_to_string(out.join("spectrum.csv")).unwrap();
    assert!(sp.starts_with("frequency [Hz],contact_force_amplitude [N]"));
    let dc: f64 = sp
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    assert!((dc - w["contact_force"]["mean"].as_f64().unwrap()).abs() < 1e-6 * dc);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn interrupting_a_run_finalises_outputs_marked_incomplete() {
    use std::time::{Duration, Instant};
    let dir = common::temp_dir("sigint");
    let out = dir.join("case");
    let mut child = common::railvib()
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .args([
            "--set",
            "motion.end_time=5.0",
            "--set",
            "motion.profile=\"constant\"",
            "--set",
            "motion.speed=1.0",
        ])
        .spawn()
        .unwrap();
    // Wait until stepping has begun (the config is written just before).
    let t0 = Instant::now();
    while !out.join("config.toml").exists() && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(500));
    let pid = child.id() as i32;
    // SAFETY: sending SIGINT to our own child.
    unsafe { libc_kill(pid, 2) };
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "interrupted run exits with 130");
    assert!(out.join("INCOMPLETE").is_file(), "marker kept");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "interrupted");
    assert!(s["steps"].as_u64().unwrap() < s["steps_planned"].as_u64().unwrap());
    assert!(out.join("timeseries.csv").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

extern "C" {
    #[link_name = "kill"]
    fn libc_kill(pid: i32, sig: i32) -> i32;
}
