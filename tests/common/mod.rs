//! Shared helpers for the integration tests.
#![allow(dead_code)]

use std::sync::atomic::AtomicBool;

use railvib::config::RunConfig;
use railvib::run::{Prepared, Simulated};

/// The embedded default case with overrides.
pub fn case(overrides: &[&str]) -> RunConfig {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    RunConfig::default_case(&o).expect("valid test config")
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
    let o = railvib()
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
