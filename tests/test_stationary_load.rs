//! The stationary load (`contact.load = "stationary"`, the study's §2.2 comparison model after
//! Wu and Thompson: n copies of the track, each loaded at a fixed point of one sleeper span, the
//! rail under the wheel interpolated between them) against the moving load: the same static
//! start, the same mean force and close dynamics, second-order convergence in the number of
//! load points, bad input named, bit-identical reruns.
//!
//! The dynamic runs use the 8.75 mm mesh (80 elements per span, a quarter of the default
//! mesh's cost) at a constant 21 m/s over one or two sleeper spans: n copies cost n moving
//! runs.

mod common;

use railvib::config::RunConfig;
use railvib::output::recorder::TimeRow;
use railvib::run::Simulated;

/// Sleeper spacing of the default case [m].
const D: f64 = 0.7;
/// The default start, over sleeper 31 [m].
const START: f64 = 21.7;
/// The coarse mesh of the dynamic runs [m]: 80 elements per span.
const COARSE: &str = "track.mesh.element_size=0.00875";

/// The default case at constant 21 m/s with `extra` overrides, every step recorded, on one
/// solver thread (the tests of this file run side by side; results do not depend on it).
fn cfg(extra: &[&str]) -> RunConfig {
    let mut o = vec![
        "motion.profile=\"constant\"",
        "output.timeseries_rate=1e9",
        "output.plots=false",
        "integration.threads=1",
    ];
    o.extend_from_slice(extra);
    common::case(&o)
}

/// [`cfg`] under the stationary load at `n` points per span.
fn stationary(n: usize, extra: &[&str]) -> RunConfig {
    let points = format!("contact.stationary_points={n}");
    let mut o = vec!["contact.load=\"stationary\"", &points];
    o.extend_from_slice(extra);
    cfg(&o)
}

fn column(sim: &Simulated, f: impl Fn(&TimeRow) -> f64) -> Vec<f64> {
    sim.recorders[0].rows.iter().map(f).collect()
}

fn mean(a: &[f64]) -> f64 {
    a.iter().sum::<f64>() / a.len() as f64
}

fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "the runs have the same steps");
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

/// The first recorded row: the static equilibrium at t = 0.
fn start_row(c: &RunConfig) -> TimeRow {
    common::simulate(c).recorders[0].rows[0]
}

#[test]
fn the_static_start_is_the_moving_models_on_a_load_point_and_interpolated_between() {
    let short = "motion.end_time=0.0005";
    let at = |x: f64| format!("motion.start_x={x}");
    // Over the start sleeper (the default start): copy 0 carries the static load where the
    // moving model does, the same static solve, read out with weight 1: the same bits.
    let mv = start_row(&cfg(&[short]));
    let st = start_row(&stationary(12, &[short]));
    assert!(mv.z_rail < -1e-3 && mv.z_wheel < mv.z_rail, "{mv:?}");
    assert_eq!(st.z_rail.to_bits(), mv.z_rail.to_bits(), "{st:?} {mv:?}");
    assert_eq!(st.z_wheel.to_bits(), mv.z_wheel.to_bits());
    assert_eq!(st.force.to_bits(), mv.force.to_bits());
    // A start at mid-span with n = 4: the start sleeper is the one behind, and load point 2
    // (x_s + d/2, a node) is under the wheel. Equal to round-off (the wheel's place in the
    // span is x − x_s in floating point).
    let mid = at(START + 0.5 * D);
    let mv_mid = start_row(&cfg(&[short, &mid]));
    let st_mid = start_row(&stationary(4, &[short, &mid]));
    let tol = 1e-12 * mv_mid.z_rail.abs();
    assert!(
        (st_mid.z_rail - mv_mid.z_rail).abs() <= tol
            && (st_mid.z_wheel - mv_mid.z_wheel).abs() <= tol,
        "{st_mid:?} {mv_mid:?}"
    );
    // Mid-span deflects more than over the sleeper: the comparison has something to see.
    assert!(mv_mid.z_rail < mv.z_rail - 1e-6, "{mv_mid:?} {mv:?}");
    // Between load points (n = 4: x_s and x_s + d/4), the static rail under the wheel is
    // the moving model's at the two points, interpolated linearly, to round-off. Against the
    // moving model at the start itself it differs by the interpolation error: at most
    // (d/4)²/8·max|w''|, π²/64 ≈ 15 % of the sleeper-to-mid-span difference for a
    // cosine-shaped deflection over the span; measured 0.4 % (the deflection is flat between
    // sleepers, curved near them), bound 1 %.
    let x = START + 0.1;
    let beta = 0.1 / (0.25 * D);
    let quarter = at(START + 0.25 * D);
    let between = at(x);
    let mv_q = start_row(&cfg(&[short, &quarter]));
    let mv_x = start_row(&cfg(&[short, &between]));
    let st_x = start_row(&stationary(4, &[short, &between]));
    let interp = (1.0 - beta) * mv.z_rail + beta * mv_q.z_rail;
    assert!(
        (st_x.z_rail - interp).abs() <= 1e-12 * interp.abs(),
        "{} vs {interp}",
        st_x.z_rail
    );
    let err = (st_x.z_rail - mv_x.z_rail).abs();
    let span = (mv.z_rail - mv_mid.z_rail).abs();
    eprintln!(
        "static: over sleeper {:.6e} m, mid-span {:.6e} m, quarter {:.6e} m; at +0.1 m moving {:.6e}, \
         stationary {:.6e} (interpolation error {err:.3e} m, {:.2} % of the span's variation {span:.3e} m)",
        mv.z_rail,
        mv_mid.z_rail,
        mv_q.z_rail,
        mv_x.z_rail,
        st_x.z_rail,
        100.0 * err / span
    );
    assert!(err > 0.0 && err < 0.01 * span, "{err:e} of {span:e}");
}

#[test]
fn stationary_and_moving_agree_in_mean_force_and_closely_in_the_dynamics() {
    // Two sleeper spans at 21 m/s, both models with a 12 mm contact patch: it removes the
    // moving load's mesh-passing ripple at V/h = 2.4 kHz (±0.5 kN at this mesh with a point
    // contact), which the stationary load, whose points do not cross elements, does not have.
    // Measured (8.75 mm mesh, n = 12): mean force 100 008.7 / 100 009.8 N, p-p 2 232 / 2 155 N
    // (−3.4 %), wheel z mean −1.39362 / −1.39208 mm, p-p 59.0 / 58.2 µm (−1.4 %).
    let common = [
        COARSE,
        "motion.end_time=0.06667",
        "analysis.window_start=0.0",
        "contact.patch_length=0.012",
    ];
    let mv = common::simulate(&cfg(&common));
    let st = common::simulate(&stationary(12, &common));
    let (a, b) = (&mv.summary.wheels[0], &st.summary.wheels[0]);
    let load = a.static_load;
    let (fa, fb) = (&a.contact_force.stats, &b.contact_force.stats);
    let (za, zb) = (&a.wheel_displacement, &b.wheel_displacement);
    eprintln!(
        "moving: F mean {:.3} pp {:.3} N, z mean {:.6e} pp {:.4e} m, a_rail mean {:.3}; \
         stationary: F mean {:.3} pp {:.3} N, z mean {:.6e} pp {:.4e} m, a_rail mean {:.4}",
        fa.mean,
        fa.peak_to_peak,
        za.mean,
        za.peak_to_peak,
        a.rail_acceleration.mean,
        fb.mean,
        fb.peak_to_peak,
        zb.mean,
        zb.peak_to_peak,
        b.rail_acceleration.mean
    );
    // The mean force carries the static load in both: over the window it differs from it
    // only by the change of the vehicle's momentum over the window's length (the start
    // transient), 9 N here, alike in both models.
    for f in [fa, fb] {
        assert!((f.mean - load).abs() < 2e-4 * load, "{}", f.mean);
    }
    assert!((fa.mean - fb.mean).abs() < 1e-4 * load);
    // The dynamics: within twice the measured differences. The p-p differ by the model (no
    // convection of the track's waves under the stationary load, the interpolation's kinks
    // at n·V/d), not by round-off.
    assert!((fa.peak_to_peak - fb.peak_to_peak).abs() < 0.07 * fa.peak_to_peak);
    assert!((za.peak_to_peak - zb.peak_to_peak).abs() < 0.03 * za.peak_to_peak);
    // The mean wheel height: the stationary load lacks the moving load's own deepening of
    // the deflection with speed (moving from 2 to 21 m/s it deepens by 1.9 µm, stationary by
    // 0.6 µm); measured 1.5 µm (0.11 %), bound 3 µm.
    assert!((za.mean - zb.mean).abs() < 3e-6);
    // The rail acceleration under the wheel: the stationary load's is that of the rail at a
    // fixed load point, with no mean. The moving load's is that of the rail material at the
    // moving contact, with the convective term V²·∂²G/∂ξ²·F; the Timoshenko rail's shear
    // kink under the load, ΔW' = F/(κGA), makes its mean ≈ V²·ΔW'/ℓ over the length ℓ the
    // contact spreads it on (the element for a point contact: 41 m/s² at 4.375 mm, 200 m/s²
    // at 0.875 mm; here the 12 mm patch over 8.75 mm elements, measured 12.3 m/s²).
    let kink = load / (0.4 * 8.0769e10 * 7.823e-3);
    let convective = 21.0_f64.powi(2) * kink / 0.012;
    assert!(
        b.rail_acceleration.mean.abs() < 0.05,
        "{}",
        b.rail_acceleration.mean
    );
    let ratio = a.rail_acceleration.mean / convective;
    assert!((0.6..1.2).contains(&ratio), "{ratio}");
    assert_eq!(st.summary.run.track.copies, Some(12));
    assert_eq!(mv.summary.run.track.copies, None);
    assert_eq!(st.summary.run.track.dofs, 12 * mv.summary.run.track.dofs);
}

#[test]
fn the_stationary_load_converges_at_second_order_in_the_load_points() {
    // One span at 21 m/s; n = 5, 10, 20 against 40, all on nodes at equal spacing (80
    // elements per span). Linear interpolation between points d/n apart errs by O((d/n)^2).
    let common = [COARSE, "motion.end_time=0.0334"];
    let runs: Vec<(usize, Simulated)> = [5usize, 10, 20, 40]
        .into_iter()
        .map(|n| (n, common::simulate(&stationary(n, &common))))
        .collect();
    let reference = &runs[3].1;
    let (z_ref, f_ref) = (
        column(reference, |r| r.z_wheel),
        column(reference, |r| r.force),
    );
    let diffs: Vec<(f64, f64, f64)> = runs[..3]
        .iter()
        .map(|(_, s)| {
            let (z, f) = (column(s, |r| r.z_wheel), column(s, |r| r.force));
            (
                rms_diff(&z, &z_ref),
                (mean(&z) - mean(&z_ref)).abs(),
                rms_diff(&f, &f_ref),
            )
        })
        .collect();
    for ((n, _), d) in runs.iter().zip(&diffs) {
        eprintln!(
            "n = {n}: wheel z rms diff {:.4e} m, mean diff {:.4e} m, force rms diff {:.4e} N",
            d.0, d.1, d.2
        );
    }
    // Second order against the n = 40 reference: the differences go as n⁻² − 40⁻², so the
    // ratios from 5 to 10 and from 10 to 20 are 4.2 and 5.0 (measured 4.17 and 4.99 for both
    // the rms and the mean of the wheel height); ±15 %.
    for (w, expected) in diffs.windows(2).zip([4.2, 5.0]) {
        for ratio in [w[0].0 / w[1].0, w[0].1 / w[1].1] {
            assert!(
                (ratio - expected).abs() < 0.15 * expected,
                "ratio {ratio}, second order gives {expected}"
            );
        }
        // The force converges slower (measured 3.06 and 2.57): its difference carries the
        // interpolation kinks' lines at n·V/d and their dynamics; better than first order,
        // whose ratios would be 2.3 and 3.0, on the whole.
        let ratio = w[0].2 / w[1].2;
        assert!(ratio > 2.0, "force ratio {ratio}");
    }
    // At n = 20 the wheel is within 0.1 µm rms of n = 40 (0.007 % of its deflection).
    assert!(diffs[2].0 < 1e-7, "{}", diffs[2].0);
}

fn config_error(overrides: &[&str]) -> String {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    match RunConfig::default_case(&o) {
        Ok(_) => panic!("{overrides:?} was accepted"),
        Err(e) => e.to_string(),
    }
}

fn assert_names(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} does not mention {p:?}");
    }
}

#[test]
fn bad_input_is_an_error_naming_the_field_the_value_and_what_is_allowed() {
    let st = "contact.load=\"stationary\"";
    for n in ["1", "0", "49"] {
        let m = config_error(&[st, &format!("contact.stationary_points={n}")]);
        assert_names(
            &m,
            &["contact.stationary_points", &format!("= {n} "), "2 ..= 48"],
        );
    }
    let m = config_error(&[st, "track.model=\"plane\""]);
    assert_names(
        &m,
        &["contact.load", "\"stationary\"", "\"moving\"", "plane"],
    );
    for v in ["bogie", "two_single_wheels"] {
        let m = config_error(&[st, &format!("vehicle.model=\"{v}\"")]);
        assert_names(
            &m,
            &["contact.load", "\"stationary\"", v, "\"single_wheel\""],
        );
    }
    let m = config_error(&["contact.load=\"fixed\""]);
    assert_names(&m, &["fixed", "moving", "stationary"]);
    // The load points sit on distinct nodes: at most one per element of a span.
    let coarse = "track.mesh.element_size=0.0175";
    let m = config_error(&[st, coarse, "contact.stationary_points=48"]);
    assert_names(
        &m,
        &[
            "contact.stationary_points",
            "= 48 ",
            "at most the 40 rail elements",
        ],
    );
    common::case(&[st, coarse, "contact.stationary_points=40"]);
    // The moving load ignores the points, but they must still be in range.
    let m = config_error(&["contact.stationary_points=49"]);
    assert_names(&m, &["contact.stationary_points", "2 ..= 48"]);
    // The CLI refuses it before any run folder is made.
    let dir = common::temp_dir("stationary-bad");
    let out = dir.join("run");
    let o = common::railvib()
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .args(["--set", st, "--set", "contact.stationary_points=1"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert_names(
        &String::from_utf8_lossy(&o.stderr),
        &["contact.stationary_points", "2 ..= 48"],
    );
    assert!(!out.join("summary.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_resolved_config_carries_the_fields_only_when_not_default() {
    let moving = common::case(&[]).to_toml();
    assert!(
        !moving.contains("stationary_points") && !moving.contains("load ="),
        "{moving}"
    );
    // Twelve points are the default: only the load is written.
    let twelve = common::case(&["contact.load=\"stationary\""]).to_toml();
    assert!(twelve.contains("load = \"stationary\"") && !twelve.contains("stationary_points"));
    let c = common::case(&["contact.load=\"stationary\"", "contact.stationary_points=7"]);
    let text = c.to_toml();
    assert!(text.contains("stationary_points = 7"), "{text}");
    let back = RunConfig::from_toml_with_overrides(&text, "resolved", &[]).unwrap();
    assert_eq!(back.to_toml(), text);
    assert_eq!(back.contact.stationary_points, 7);
}

fn bits(sim: &Simulated) -> Vec<u64> {
    let vehicle = sim.vehicle.as_ref().expect("in-process vehicle");
    sim.recorders[0]
        .rows
        .iter()
        .flat_map(|r| [r.t, r.x, r.force, r.z_wheel, r.z_rail, r.a_rail])
        .chain(vehicle.rows().flat_map(|v| v.iter().copied()))
        .map(f64::to_bits)
        .collect()
}

#[test]
fn reruns_thread_counts_and_two_processes_are_bit_identical() {
    let short = [COARSE, "motion.end_time=0.005"];
    let run = |threads: usize| {
        let t = format!("integration.threads={threads}");
        let mut o = short.to_vec();
        o.push(&t);
        common::simulate(&stationary(5, &o))
    };
    let (a, b, c) = (run(2), run(2), run(1));
    assert!(a.recorders[0].rows.len() > 3000, "every step is recorded");
    assert_eq!(a.summary.run.track.threads, 2);
    assert_eq!(c.summary.run.track.threads, 1);
    assert_eq!(bits(&a), bits(&b), "two runs differ");
    assert_eq!(bits(&a), bits(&c), "1 and 2 threads differ");
    // `railvib run`: two processes (the default transport) and one write the same bytes, and
    // the run folder has every file and column the moving load's has.
    let dir = common::temp_dir("stationary-cli");
    let args = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut v = vec![
            "--set",
            "motion.profile=\"constant\"",
            "--set",
            "track.mesh.element_size=0.00875",
            "--set",
            "motion.end_time=0.01",
        ];
        v.extend_from_slice(extra);
        v
    };
    let st = [
        "--set",
        "contact.load=\"stationary\"",
        "--set",
        "contact.stationary_points=5",
    ];
    let (p, i, m) = (
        dir.join("processes"),
        dir.join("in_process"),
        dir.join("moving"),
    );
    common::run_ok(&args(&st), &p);
    let mut in_process = st.to_vec();
    in_process.extend(["--set", "coupling.transport=\"in_process\""]);
    common::run_ok(&args(&in_process), &i);
    common::run_ok(&args(&[]), &m);
    let read = |d: &std::path::Path, f: &str| std::fs::read(d.join(f)).unwrap();
    for f in ["timeseries.csv", "vehicle.csv", "spectrum.csv"] {
        assert!(read(&p, f).len() > 1000, "{f} has data");
        assert!(
            read(&p, f) == read(&i, f),
            "{f} differs between two processes and one"
        );
    }
    let files = |d: &std::path::Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        files(&p),
        files(&m),
        "the same run files as the moving load"
    );
    let header = |d: &std::path::Path| {
        String::from_utf8(read(d, "timeseries.csv"))
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string()
    };
    assert_eq!(header(&p), header(&m));
    let summary: serde_json::Value = serde_json::from_slice(&read(&p, "summary.json")).unwrap();
    assert_eq!(summary["track"]["copies"], 5);
    assert!(summary["transport"]
        .as_str()
        .unwrap()
        .starts_with("iceoryx2 processes"));
    let moving: serde_json::Value = serde_json::from_slice(&read(&m, "summary.json")).unwrap();
    assert!(moving["track"].get("copies").is_none());
    let _ = std::fs::remove_dir_all(&dir);
}
