//! Shared helpers for the integration tests.
#![allow(dead_code)]

pub mod processes;

use std::sync::atomic::AtomicBool;

use railvib::config::RunConfig;
use railvib::run::{Prepared, Simulated};

/// The embedded default case with overrides.
pub fn case(overrides: &[&str]) -> RunConfig {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    RunConfig::default_case(&o).expect("valid test config")
}

/// The coarse rolling plane case of the plane tests: 1.75 mm contact zone, 20 bays, middle
/// part over the path, constant 21 m/s for 2 ms, with `extra` overrides.
pub fn coarse_rolling_case(extra: &[&str]) -> RunConfig {
    let mut o = vec![
        "track.model=\"plane\"",
        "track.plane.contact_element_size=1.75e-3",
        "track.plane.middle_placement=\"path\"",
        "track.support.bays=20",
        "motion.profile=\"constant\"",
        "motion.speed=21.0",
        "motion.end_time=0.002",
    ];
    o.extend_from_slice(extra);
    case(&o)
}

/// Steps a case in process and returns its signals and summary.
pub fn simulate(cfg: &RunConfig) -> Simulated {
    let never = AtomicBool::new(false);
    Prepared::new(cfg)
        .expect("case prepares")
        .run(&(), &never)
        .expect("case runs")
}

/// The `railvib` binary built for the tests.
pub fn railvib() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_railvib"))
}

/// A fresh empty temporary directory.
pub fn temp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "railvib-test-{tag}-{}-{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `railvib run --quiet --out OUT ARGS…` and fails the test (with the stderr) unless it
/// succeeds.
pub fn run_ok(args: &[&str], out: &std::path::Path) -> std::process::Output {
    run_ok_env(&[], args, out)
}

/// [`run_ok`] with the environment variables `vars` set for the run.
pub fn run_ok_env(
    vars: &[(&str, &std::ffi::OsStr)],
    args: &[&str],
    out: &std::path::Path,
) -> std::process::Output {
    let o = railvib()
        .envs(vars.iter().copied())
        .args(["run", "--quiet", "--out"])
        .arg(out)
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "railvib run {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// A short case: 0.01 s at 21 m/s on the default mesh (13 158 steps).
pub const SHORT: &[&str] = &[
    "--set",
    "motion.profile=\"constant\"",
    "--set",
    "motion.end_time=0.01",
    "--set",
    "output.plots=false",
];

/// A long case for the fault and interruption tests: 1 m/s for 5 s (about 6.6 million steps);
/// it never ends on its own within a test.
pub const LONG: &[&str] = &[
    "--set",
    "motion.end_time=5.0",
    "--set",
    "motion.profile=\"constant\"",
    "--set",
    "motion.speed=1.0",
    "--set",
    "output.plots=false",
];

/// The Python interpreter of the test venv (`RAILVIB_PYTHON`, set by tools/test.sh).
pub fn python() -> std::path::PathBuf {
    std::path::PathBuf::from(std::env::var_os("RAILVIB_PYTHON").unwrap_or_else(|| {
        panic!(
            "RAILVIB_PYTHON is not set: run the tests with tools/test.sh, which makes the venv \
             (tools/python_env.sh) and points RAILVIB_PYTHON at it"
        )
    }))
}

/// Runs the independent reader `tools/<script>` on `path` (with `args` after it) in the test
/// venv; its whole output, whatever its status (for the negative controls: a bad file must fail).
#[allow(dead_code)]
pub fn python_run(script: &str, path: &std::path::Path, args: &[&str]) -> std::process::Output {
    std::process::Command::new(python())
        .arg(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tools")
                .join(script),
        )
        .arg(path)
        .args(args)
        .output()
        .unwrap()
}

/// Runs the independent reader `tools/<script>` on `path` (with `args` after it) in the test
/// venv; fails with its output unless it succeeds; its JSON report.
pub fn python_check(script: &str, path: &std::path::Path, args: &[&str]) -> serde_json::Value {
    let out = python_run(script, path, args);
    assert!(
        out.status.success(),
        "{script} failed on {}:\n{}\n{}",
        path.display(),
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Reads a `.vtu` with the independent reader tools/check_vtu.py; its JSON report.
pub fn check_vtu(path: &std::path::Path) -> serde_json::Value {
    python_check("check_vtu.py", path, &[])
}

/// Whether the file starts with the PNG signature.
pub fn is_png(path: &std::path::Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.len() > 100 && b.starts_with(b"\x89PNG\r\n\x1a\n"))
}

/// The bogie frame length [m] at which the frame of `cfg_for(length)` has the pitch inertia
/// m·a² of two point masses m/2 at ±`a` [m] (bisection on [2.5, 5] m), and the frame's mass
/// [kg]: the rigid frame that, on a vanishing secondary, makes the bogie two single wheels.
pub fn two_mass_frame(a: f64, cfg_for: impl Fn(f64) -> RunConfig) -> (f64, f64) {
    let length_for = |len: f64| {
        let c = cfg_for(len);
        let v = railvib::vehicle::BogieVehicle::new(&c.vehicle, 0.0);
        (
            v.frame().pitch_inertia() / v.frame().mass() - a * a,
            v.frame().mass(),
        )
    };
    let (mut lo, mut hi) = (2.5, 5.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if length_for(mid).0 > 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    let length = 0.5 * (lo + hi);
    (length, length_for(length).1)
}

/// RMS of `a − b` over the RMS of `b`'s fluctuation about its mean.
pub fn relative_rms_difference(a: &[f64], b: &[f64]) -> f64 {
    let n = b.len() as f64;
    let mean = b.iter().sum::<f64>() / n;
    let dyn_rms = (b.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    let diff = (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n).sqrt();
    diff / dyn_rms
}
