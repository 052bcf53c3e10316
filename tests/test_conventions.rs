//! Conventions a user meets first: `railvib --version` and every `summary.json` name the
//! version and the git commit of the build, and the summary carries its layout version.

mod common;

use std::path::Path;

/// The commit the tests expect: `git rev-parse --short HEAD` of the checkout, or `unknown`
/// where git or the checkout is missing (as `build.rs` decides).
fn expected_commit() -> String {
    if let Ok(c) = std::env::var("RAILVIB_GIT_COMMIT") {
        if !c.is_empty() {
            return c;
        }
    }
    std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

#[test]
fn version_names_the_release_and_the_commit() {
    let o = common::railvib().arg("--version").output().unwrap();
    assert!(o.status.success());
    let line = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        line.trim(),
        format!(
            "railvib {} (git {})",
            env!("CARGO_PKG_VERSION"),
            expected_commit()
        )
    );
}

#[test]
fn summary_carries_schema_version_and_build() {
    let dir = common::temp_dir("conventions-summary");
    let out = dir.join("run");
    let mut args = vec!["--no-ros"];
    args.extend_from_slice(common::SHORT);
    common::run_ok(&args, &out);
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(s["schema_version"], 1);
    assert_eq!(s["railvib_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(s["git_commit"], expected_commit().as_str());
    // They come first, before the run's figures.
    assert!(
        text.trim_start()
            .starts_with("{\n  \"schema_version\": 1,\n  \"railvib_version\""),
        "{}",
        &text[..120]
    );
    assert!(Path::new(&out.join("summary.json")).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Sample k of `rate` [Hz] over steps of `dt` [s] is the step nearest to k/rate: the steps of
/// the samples among `steps`, by walking k.
fn nearest_steps(steps: u64, dt: f64, rate: f64) -> Vec<u64> {
    let mut out = Vec::new();
    for k in 0u64.. {
        let n = ((k as f64 / rate) / dt).round() as u64;
        if n >= steps {
            break;
        }
        out.push(n);
    }
    out
}

#[test]
fn csv_rows_and_topics_keep_their_configured_rates_exactly() {
    // Communication step 0: the solver step Δt (the stable one) does not divide 1/20 kHz, where
    // a whole number of steps per row (66) gave 19 936 Hz.
    let dir = common::temp_dir("conventions-rates");
    let out = dir.join("run");
    let mut args = vec![
        "--no-ros",
        "--set",
        "coupling.communication_step=0",
        "--set",
        "coupling.transport=\"in_process\"",
    ];
    args.extend_from_slice(common::SHORT);
    common::run_ok(&args, &out);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let dt = s["time_step"].as_f64().unwrap();
    let steps = s["steps"].as_u64().unwrap();
    let rate = 20_000.0;
    let q = 1.0 / (rate * dt);
    assert!(
        (q - q.round()).abs() > 0.05,
        "the case must not have a whole number of steps per row: {q}"
    );
    let expect = nearest_steps(steps, dt, rate);
    for name in ["timeseries.csv", "vehicle.csv"] {
        let text = std::fs::read_to_string(out.join(name)).unwrap();
        let times: Vec<f64> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(times.len(), expect.len(), "{name}");
        for (k, (&t, &n)) in times.iter().zip(&expect).enumerate() {
            // The CSV keeps ten digits.
            assert!(
                (t - n as f64 * dt).abs() <= 1e-9 * t.abs() + 1e-15,
                "{name} row {k}: t {t}, step {n}"
            );
            assert!(
                (t - k as f64 / rate).abs() <= 0.5 * dt * (1.0 + 1e-6),
                "{name} row {k} at {t} s is not the step nearest to {} s",
                k as f64 / rate
            );
        }
        // The mean rate over the run is 20 kHz to one row.
        let span = times.last().unwrap() - times[0];
        assert!(
            ((times.len() - 1) as f64 - span * rate).abs() <= 1.0,
            "{name}: {} rows over {span} s",
            times.len()
        );
    }
    let streams = s["sample_rates"]["streams"].as_array().unwrap();
    for st in streams {
        assert_eq!(st["actual_rate"], st["configured_rate"], "{st}");
        assert!(
            (st["step"].as_f64().unwrap() - dt).abs() <= 1e-12 * dt,
            "{st}"
        );
    }
    assert_eq!(streams[0]["configured_rate"], rate);
    assert!((streams[0]["steps_per_sample"].as_f64().unwrap() - q).abs() < 1e-9 * q);
    // The MCAP log: message counts under the same rule and the metadata record of the rates,
    // read by the independent checker.
    let rep = common::python_check("check_mcap.py", &out, &[]);
    assert_eq!(rep["sample_rates_checked"], 5);
    assert_eq!(
        rep["counts"]["/railvib/contact"].as_u64().unwrap(),
        nearest_steps(steps, dt, 1e4).len() as u64
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
