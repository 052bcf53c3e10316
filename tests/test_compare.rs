//! `railvib compare` and the summary's high-frequency figures: the mesh-passing ripple of the
//! beam's point contact is what the high-frequency figures of a beam run measure (a contact
//! patch removes it), the comparison of a beam and a plane run carries each run's own figures
//! and draws its plots, a window chosen at comparison time recomputes every figure from the
//! runs' time series, and bad input is refused with a message that names the file.

mod common;

use std::path::Path;

use serde_json::Value;

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn compare(args: &[&str]) -> std::process::Output {
    common::railvib()
        .arg("compare")
        .args(args)
        .output()
        .unwrap()
}

/// The short beam case (`common::SHORT`, ROS 2 off) with `extra` arguments into `out`.
fn short_beam(out: &Path, extra: &[&str]) {
    let mut args = vec!["--no-ros"];
    args.extend_from_slice(common::SHORT);
    args.extend_from_slice(extra);
    common::run_ok(&args, out);
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

#[test]
fn the_high_frequency_figures_of_a_beam_run_are_its_mesh_passing_ripple() {
    let dir = common::temp_dir("compare-ripple");
    let point = dir.join("point");
    let patch = dir.join("patch");
    short_beam(&point, &[]);
    short_beam(&patch, &["--set", "contact.patch_length=8.75e-3"]);
    let hf = |d: &Path| {
        let s = summary(d);
        let cf = s["wheels"][0]["contact_force"].clone();
        (
            cf["high_frequency"].clone(),
            f(&cf["mesh_passing"]["amplitude"]),
        )
    };
    let (hp, mesh_p) = hf(&point);
    let (hq, mesh_q) = hf(&patch);
    eprintln!(
        "point contact: mesh line {mesh_p:.1} N, HF rms {:.1} N, amplitude {:.1} N; patch: mesh line {mesh_q:.1} N, HF rms {:.1} N, amplitude {:.1} N",
        f(&hp["rms"]),
        f(&hp["amplitude"]),
        f(&hq["rms"]),
        f(&hq["amplitude"])
    );
    assert_eq!(f(&hp["cutoff"]), 200.0);
    // The mesh-passing line (V/h = 4.8 kHz) lies above the cut-off: the high-passed force holds
    // at least its RMS, A/√2 (up to the ends trimmed off the window).
    assert!(mesh_p > 100.0, "mesh-passing line {mesh_p} N");
    assert!(f(&hp["rms"]) >= 0.9 * mesh_p / 2f64.sqrt());
    assert!(f(&hp["amplitude"]) >= 0.9 * mesh_p);
    // A two-element patch makes the nodal loads smooth in the wheel position: the ripple
    // falls by an order of magnitude, and the high-frequency power it takes away is the
    // ripple's: its line, A²/2, plus its harmonics (2V/h, …), which add a little more.
    assert!(mesh_q < 0.1 * mesh_p);
    let removed = f(&hp["rms"]).powi(2) - f(&hq["rms"]).powi(2);
    let line = 0.5 * (mesh_p * mesh_p - mesh_q * mesh_q);
    eprintln!("HF power removed by the patch {removed:.0} N², mesh line {line:.0} N²");
    assert!(
        (1.0..1.3).contains(&(removed / line)),
        "removed HF power {removed} N² against the mesh line's {line} N²"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_puts_a_beam_and_a_plane_run_side_by_side() {
    let dir = common::temp_dir("compare-models");
    let beam = dir.join("beam");
    let plane = dir.join("plane");
    short_beam(&beam, &[]);
    let smoke = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/launch_configs/plane_smoke_single.toml"
    );
    common::run_ok(
        &[
            smoke,
            "--no-ros",
            "--set",
            "output.plots=false",
            "--set",
            "coupling.peer_timeout=60",
        ],
        &plane,
    );
    let out = dir.join("cmp");
    let o = compare(&[
        beam.to_str().unwrap(),
        plane.to_str().unwrap(),
        "--labels",
        "beam,plane",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "compare failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let table = String::from_utf8_lossy(&o.stdout);
    let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    assert!(table.contains(&md), "stdout holds the table");
    let rows: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("| beam") || l.starts_with("| plane"))
        .collect();
    assert_eq!(rows.len(), 2, "{md}");
    assert!(rows[0].contains("| beam | beam |") && rows[1].contains("| plane | plane |"));
    let cmp: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("comparison.json")).unwrap())
            .unwrap();
    for (i, (d, model)) in [(&beam, "beam"), (&plane, "plane")].into_iter().enumerate() {
        let r = &cmp["runs"][i];
        let s = summary(d);
        let (w, cf) = (&r["wheels"][0], &s["wheels"][0]["contact_force"]);
        assert_eq!(r["track_model"], model);
        assert_eq!(r["case"], s["case"]);
        assert_eq!(r["status"], "complete");
        assert_eq!(w["force_mean"], cf["mean"]);
        assert_eq!(w["force_peak_to_peak"], cf["peak_to_peak"]);
        assert_eq!(
            w["high_frequency_amplitude"],
            cf["high_frequency"]["amplitude"]
        );
        assert_eq!(
            w["band_peak"][0],
            cf["high_frequency"]["band_peak"]["frequency"]
        );
        assert_eq!(
            w["wheel_z_peak_to_peak"],
            s["wheels"][0]["wheel_displacement"]["peak_to_peak"]
        );
        // Both carry the 100 kN wheel load.
        assert!(
            (f(&w["force_mean"]) - 1.0e5).abs() < 0.02e5,
            "{model}: {}",
            w["force_mean"]
        );
    }
    for png in [
        "contact_force.png",
        "contact_force_spectrum.png",
        "wheel_displacement.png",
    ] {
        assert!(common::is_png(&out.join(png)), "{png}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_refuses_what_is_not_a_run_folder_naming_the_file() {
    let dir = common::temp_dir("compare-bad");
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = empty.to_str().unwrap();
    let o = compare(&[e, e, "--out", dir.join("cmp").to_str().unwrap()]);
    assert!(!o.status.success());
    let msg = String::from_utf8_lossy(&o.stderr);
    assert!(
        msg.contains("summary.json") && msg.contains("run folder"),
        "{msg}"
    );
    let o = compare(&[e, e, "--labels", "a,b,c"]);
    assert!(!o.status.success());
    let msg = String::from_utf8_lossy(&o.stderr);
    assert!(msg.contains("--labels has 3 labels for 2 runs"), "{msg}");
    let o = compare(&[e]);
    assert!(!o.status.success(), "one run is not a comparison");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_refuses_a_summary_without_a_key_naming_the_key_and_the_file() {
    let dir = common::temp_dir("compare-key");
    let run = dir.join("run");
    short_beam(&run, &[]);
    let broken = dir.join("broken");
    std::fs::create_dir_all(&broken).unwrap();
    for f in ["config.toml", "timeseries.csv", "spectrum.csv"] {
        std::fs::copy(run.join(f), broken.join(f)).unwrap();
    }
    let mut s = summary(&run);
    s["wheels"][0]["contact_force"]
        .as_object_mut()
        .unwrap()
        .remove("rms_dynamic");
    std::fs::write(broken.join("summary.json"), s.to_string()).unwrap();
    let (r, b) = (run.to_str().unwrap(), broken.to_str().unwrap());
    let o = compare(&[r, b, "--out", dir.join("cmp").to_str().unwrap()]);
    assert!(!o.status.success());
    assert_eq!(o.status.code(), Some(1));
    let msg = String::from_utf8_lossy(&o.stderr);
    assert!(
        msg.contains(&format!("{}", broken.join("summary.json").display()))
            && msg.contains("`wheels[0].contact_force.rms_dynamic`"),
        "{msg}"
    );
    // The intact run compares with itself, and its table has no NaN dash in the σ column.
    let o = compare(&[r, r, "--out", dir.join("ok").to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cmp: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("ok").join("comparison.json")).unwrap(),
    )
    .unwrap();
    assert!(f(&cmp["runs"][0]["wheels"][0]["force_rms_dynamic"]) > 0.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `railvib compare RUN RUN --window WINDOW` into `out`, which must succeed: its
/// `comparison.json`.
fn compare_over(run: &str, out: &Path, window: &str) -> Value {
    let o = compare(&[run, run, "--out", out.to_str().unwrap(), "--window", window]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out.join("comparison.json")).unwrap()).unwrap()
}

/// Rows of `timeseries.csv` in `[w0, w1)`: the mean of column `name`.
fn column_mean(dir: &Path, name: &str, [w0, w1]: [f64; 2]) -> f64 {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = header.iter().position(|h| *h == name).unwrap();
    let (mut sum, mut n) = (0.0, 0usize);
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        if v[0] >= w0 && v[0] < w1 {
            sum += v[c];
            n += 1;
        }
    }
    assert!(n > 100, "{n} samples in the window");
    sum / n as f64
}

#[test]
fn compare_over_a_chosen_window_recomputes_every_figure_from_the_time_series() {
    let dir = common::temp_dir("compare-window");
    let run = dir.join("run");
    // 0.04 s at 21 m/s: the run's own window is 0.02–0.04 s, 400 samples at 20 kHz. The
    // high-pass cut-off sits between the 500 and 550 Hz bins of both samplings (the 50 Hz
    // resolution of a 20 ms window): at the default 200 Hz this short run's strong 200 Hz line
    // falls on either side of the cut-off, as the window holds 26 316 steps or 399 samples.
    short_beam(
        &run,
        &[
            "--set",
            "motion.end_time=0.04",
            "--set",
            "analysis.high_pass_frequency=525",
        ],
    );
    let s = summary(&run);
    let cf = &s["wheels"][0]["contact_force"];
    let r = run.to_str().unwrap();
    let out = dir.join("cmp");
    let cmp = compare_over(r, &out, "0.02,0.04");
    let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    assert!(md.starts_with("Figures over 0.02–0.04 s, computed from each run's timeseries.csv"));
    let w = &cmp["runs"][0]["wheels"][0];
    assert_eq!(cmp["runs"][0]["source"], "timeseries.csv");
    assert_eq!(cmp["runs"][0]["analysis_window"][1], 0.04);
    // Over the run's own window, the 20 kHz samples give the figures of every step: the mean
    // and σ of a signal whose fastest line (the 4.8 kHz mesh passing) is below their Nyquist
    // frequency, and a peak-to-peak that a subset of the steps can only undershoot.
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    eprintln!(
        "window vs summary: mean {} / {}, σ {} / {}, p-p {} / {}, HF RMS {} / {}",
        w["force_mean"],
        cf["mean"],
        w["force_rms_dynamic"],
        cf["rms_dynamic"],
        w["force_peak_to_peak"],
        cf["peak_to_peak"],
        w["high_frequency_rms"],
        cf["high_frequency"]["rms"]
    );
    assert!(rel(f(&w["force_mean"]), f(&cf["mean"])) < 1e-4);
    assert!(rel(f(&w["force_rms_dynamic"]), f(&cf["rms_dynamic"])) < 0.05);
    let (pp, pp_steps) = (f(&w["force_peak_to_peak"]), f(&cf["peak_to_peak"]));
    assert!(pp <= pp_steps && pp > 0.8 * pp_steps, "{pp} vs {pp_steps}");
    assert!(rel(f(&w["high_frequency_rms"]), f(&cf["high_frequency"]["rms"])) < 0.03);
    let z = &s["wheels"][0]["wheel_displacement"];
    assert!(rel(f(&w["wheel_z_mean"]), f(&z["mean"])) < 1e-4);
    assert!((f(&cmp["runs"][0]["speed"]) - 21.0).abs() < 1e-6);
    // A window of the caller's choosing is exactly the samples inside it.
    let sub = [0.025, 0.035];
    let cmp = compare_over(r, &out, "0.025,0.035");
    let w = &cmp["runs"][1]["wheels"][0];
    let mean = column_mean(&run, "contact_force [N]", sub);
    assert!(
        rel(f(&w["force_mean"]), mean) < 1e-12,
        "{} vs {mean}",
        w["force_mean"]
    );
    let zmean = column_mean(&run, "wheel_z [m]", sub);
    assert!(rel(f(&w["wheel_z_mean"]), zmean) < 1e-12);
    for png in [
        "contact_force.png",
        "contact_force_spectrum.png",
        "wheel_displacement.png",
    ] {
        assert!(common::is_png(&out.join(png)), "{png}");
    }
    // Bad windows are refused before anything is written, naming what to change.
    for (bad, what) in [
        ("0.03,0.02", "--window"),
        ("0.02", "--window"),
        ("0.02,0.5", "timeseries.csv"),
    ] {
        let o = compare(&[
            r,
            r,
            "--out",
            dir.join("bad").to_str().unwrap(),
            "--window",
            bad,
        ]);
        assert!(!o.status.success(), "--window {bad} accepted");
        let msg = String::from_utf8_lossy(&o.stderr);
        assert!(
            msg.contains(what) && msg.contains("START,END"),
            "{bad}: {msg}"
        );
    }
    assert!(
        !dir.join("bad").exists(),
        "a refused comparison wrote its folder"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
