//! An outside vehicle (tools/external_vehicle.py, Python with the PyPI iceoryx2 binding) takes
//! the place of railvib's vehicle process: `railvib run --vehicle external` must give the same
//! contact force as railvib's own vehicle.

mod common;

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

const CASE: &str = r#"
name = "external_check"
[motion]
profile = "constant"
speed = 21.0
end_time = 0.01
[output]
plots = false
"#;

fn python() -> PathBuf {
    PathBuf::from(std::env::var_os("RAILVIB_PYTHON").unwrap_or_else(|| {
        panic!(
            "RAILVIB_PYTHON is not set: run the tests with tools/test.sh, which makes the venv \
             with the pinned iceoryx2 binding (tools/python_env.sh)"
        )
    }))
}

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Column `col` of a CSV with a header line.
fn column(path: &Path, col: usize) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn python_vehicle_matches_railvibs_own_vehicle() {
    let py = python();
    let dir = common::temp_dir("external");
    let cfg = dir.join("case.toml");
    std::fs::write(&cfg, CASE).unwrap();
    let run_id = format!("ext-{}", std::process::id());
    let out = dir.join("external");
    let mut track = common::railvib()
        .arg("run")
        .arg(&cfg)
        .args([
            "--quiet",
            "--vehicle",
            "external",
            "--run-id",
            &run_id,
            "--out",
        ])
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let py_csv = dir.join("python_vehicle.csv");
    let vehicle = std::process::Command::new(&py)
        .arg(repo().join("tools/external_vehicle.py"))
        .arg("--config")
        .arg(&cfg)
        .args(["--run-id", &run_id, "--quiet", "--csv"])
        .arg(&py_csv)
        .output()
        .unwrap();
    assert!(
        vehicle.status.success(),
        "python vehicle failed: {}",
        String::from_utf8_lossy(&vehicle.stderr)
    );
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = track.try_wait().unwrap() {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the track did not finish"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "railvib run --vehicle external failed");

    let reference = dir.join("reference");
    let st = common::railvib()
        .arg("run")
        .arg(&cfg)
        .args([
            "--quiet",
            "--set",
            "coupling.transport=\"in_process\"",
            "--out",
        ])
        .arg(&reference)
        .status()
        .unwrap();
    assert!(st.success());

    // Contact force (column 2 of timeseries.csv) of the run with the Python vehicle against
    // railvib's own vehicle.
    let a = column(&out.join("timeseries.csv"), 2);
    let b = column(&reference.join("timeseries.csv"), 2);
    assert_eq!(a.len(), b.len());
    assert!(a.len() > 100);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max);
    assert!(
        worst <= 1e-9,
        "contact force differs by {worst:e} (relative)"
    );
    // The Python vehicle integrates in railvib's operation order: the files are identical.
    assert_eq!(
        std::fs::read(out.join("timeseries.csv")).unwrap(),
        std::fs::read(reference.join("timeseries.csv")).unwrap(),
        "track-side time series are bit-identical"
    );
    assert_eq!(
        std::fs::read_to_string(&py_csv).unwrap(),
        std::fs::read_to_string(reference.join("vehicle.csv")).unwrap(),
        "the Python vehicle's own signals equal railvib's vehicle.csv"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        summary["vehicle_model"]
            .as_str()
            .unwrap()
            .contains("railvib-py"),
        "the track reports the outside vehicle's identity: {}",
        summary["vehicle_model"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_python_vehicle_refuses_the_bogie_and_says_why() {
    // tools/external_vehicle.py models the single wheel only (the bogie's Timoshenko frame is
    // not mirrored in Python): given the bogie case it must stop with a usage error that names
    // the field, before it opens any shared memory, rather than couple a wrong vehicle.
    let o = std::process::Command::new(python())
        .arg(repo().join("tools/external_vehicle.py"))
        .arg("--config")
        .arg(repo().join("launch_configs/beam_bogie_21.toml"))
        .args(["--run-id", &format!("ext-bogie-{}", std::process::id())])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("vehicle.model = 'bogie'") && err.contains("\"single_wheel\" only"),
        "{err}"
    );
}
