//! The beam track's modal scheme (`integration.scheme = "modal"`) against the explicit solver
//! and against itself: agreement on the default case, the static start at rest, convergence
//! in the step, and bit-identical reruns in one process and in two.
//!
//! Per-mode energy conservation and the static flexibility of the basis are unit tests
//! (`integrate::modal`, `track::beam::modal`).

mod common;

use common::{case, run_ok_env, simulate, temp_dir};
use railvib::output::summary::WheelSummary;

const MODAL: &str = "integration.scheme=\"modal\"";
const IN_PROCESS: &str = "coupling.transport=\"in_process\"";

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn wheel(overrides: &[&str]) -> WheelSummary {
    let s = simulate(&case(overrides));
    s.summary.wheels[0].clone()
}

/// The default case (0.3 s at 21 m/s): the modal scheme at its default step (25 µs) and modal
/// limit (5 kHz) against the explicit solver at its stable step (0.76 µs).
///
/// The targets, asserted: the mean within 0.01 %, the 30 Hz line and the RMS of the dynamic
/// part within 0.5 %, the wheel's mean within 1e-5 and its peak-to-peak within 0.5 %, and the
/// high-frequency half peak-to-peak without the mesh-passing ripple (200 Hz – V/2h) within 5 %
/// (its band's RMS too). Measured: < 1e-7, −0.05 %, +0.34 %, 1e-6, −0.01 %, +0.03 % (RMS of
/// the band +0.06 %).
#[test]
fn the_default_case_agrees_with_the_explicit_solver() {
    let e = wheel(&[IN_PROCESS]);
    let m = wheel(&[IN_PROCESS, MODAL]);
    let (ec, mc) = (&e.contact_force, &m.contact_force);
    assert!(
        rel(mc.stats.mean, ec.stats.mean) < 1e-4,
        "mean {} vs {}",
        mc.stats.mean,
        ec.stats.mean
    );
    let l30 = |w: &WheelSummary| w.contact_force.sleeper_passing_harmonics[0].amplitude;
    assert!(
        rel(l30(&m), l30(&e)) < 5e-3,
        "30 Hz {} vs {}",
        l30(&m),
        l30(&e)
    );
    assert!(
        rel(mc.stats.rms_dynamic, ec.stats.rms_dynamic) < 5e-3,
        "RMS dynamic {} vs {}",
        mc.stats.rms_dynamic,
        ec.stats.rms_dynamic
    );
    let (ez, mz) = (&e.wheel_displacement, &m.wheel_displacement);
    assert!(
        rel(mz.mean, ez.mean) < 1e-5,
        "wheel z {} vs {}",
        mz.mean,
        ez.mean
    );
    assert!(rel(mz.peak_to_peak, ez.peak_to_peak) < 5e-3);
    let er = ec
        .high_frequency
        .below_mesh_passing
        .expect("ripple-free band");
    let mr = mc
        .high_frequency
        .below_mesh_passing
        .expect("ripple-free band");
    assert!(
        rel(mr.rms, er.rms) < 0.05,
        "band RMS {} vs {}",
        mr.rms,
        er.rms
    );
    assert!(
        rel(mr.amplitude, er.amplitude) < 0.05,
        "½ p-p {} vs {}",
        mr.amplitude,
        er.amplitude
    );
    assert!(rel(mr.rms_dynamic, er.rms_dynamic) < 5e-3);
}

/// A wheel standing still keeps the static start: the full mesh's static deflection is
/// reproduced by modes and static correction, and the complex modes hold their fixed point.
#[test]
fn a_wheel_at_rest_keeps_the_static_start() {
    let s = simulate(&case(&[
        IN_PROCESS,
        MODAL,
        "motion.profile=\"constant\"",
        "motion.speed=0.0",
        "motion.end_time=0.05",
        "output.plots=false",
    ]));
    let load = s.summary.wheels[0].static_load;
    let rows = &s.recorders[0].rows;
    assert!(rows.len() > 100);
    let z0 = rows[0].z_rail;
    for r in rows {
        assert!(
            (r.force - load).abs() < 1e-6 * load,
            "t = {}: F = {}",
            r.t,
            r.force
        );
        assert!(
            (r.z_rail - z0).abs() < 1e-9 * z0.abs(),
            "t = {}: z = {}",
            r.t,
            r.z_rail
        );
        assert!(r.a_rail.abs() < 1e-3, "t = {}: a = {}", r.t, r.a_rail);
    }
}

/// The step converges at second order: the figures at 20 and 10 µs against 5 µs, on 0.1 s.
#[test]
fn the_step_converges() {
    let at = |dt: &str| {
        let step = format!("integration.time_step={dt}");
        wheel(&[
            IN_PROCESS,
            MODAL,
            &step,
            "motion.profile=\"constant\"",
            "motion.end_time=0.1",
            "output.plots=false",
        ])
    };
    let (a, b, c) = (at("2e-5"), at("1e-5"), at("5e-6"));
    let f = |w: &WheelSummary| w.contact_force.stats.rms_dynamic;
    let (e20, e10) = ((f(&a) - f(&c)).abs(), (f(&b) - f(&c)).abs());
    assert!(
        e10 < 0.5 * e20,
        "RMS dynamic: {e20} at 20 µs, {e10} at 10 µs"
    );
    assert!(e20 < 2e-3 * f(&c), "{e20} of {}", f(&c));
}

/// Reruns are bit for bit the same, and so are one process and two (single wheel and bogie).
#[test]
fn reruns_and_two_processes_are_bit_identical() {
    for case_name in [None, Some("beam_bogie_21.toml")] {
        let cfg = |extra: &[&str]| {
            let mut o: Vec<String> = vec![
                MODAL.into(),
                "motion.profile=\"constant\"".into(),
                "motion.end_time=0.02".into(),
                "output.plots=false".into(),
            ];
            o.extend(extra.iter().map(|s| s.to_string()));
            match case_name {
                None => railvib::config::RunConfig::default_case(&o).unwrap(),
                Some(n) => railvib::config::RunConfig::from_file_with_overrides(
                    &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                        .join("launch_configs")
                        .join(n),
                    &o,
                )
                .unwrap(),
            }
        };
        let force = |s: &railvib::run::Simulated| -> Vec<u64> {
            s.recorders
                .iter()
                .flat_map(|r| {
                    r.rows
                        .iter()
                        .map(|x| x.force.to_bits() ^ x.z_rail.to_bits())
                })
                .collect()
        };
        let a = simulate(&cfg(&[IN_PROCESS]));
        let b = simulate(&cfg(&[IN_PROCESS]));
        assert_eq!(force(&a), force(&b), "{case_name:?}: rerun differs");
        // One process and two, through the command line: the same files, byte for byte.
        let files = |transport: Option<&str>| {
            let out = common::temp_dir("modal-processes");
            let mut args: Vec<String> = Vec::new();
            if let Some(n) = case_name {
                args.push(
                    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                        .join("launch_configs")
                        .join(n)
                        .display()
                        .to_string(),
                );
            }
            for s in [
                MODAL,
                "motion.profile=\"constant\"",
                "motion.end_time=0.02",
                "output.plots=false",
            ]
            .into_iter()
            .chain(transport)
            {
                args.push("--set".into());
                args.push(s.into());
            }
            args.push("--no-ros".into());
            let argv: Vec<&str> = args.iter().map(String::as_str).collect();
            common::run_ok(&argv, &out);
            let read = |f: &str| std::fs::read(out.join(f)).unwrap();
            let r = (read("timeseries.csv"), read("vehicle.csv"));
            let _ = std::fs::remove_dir_all(&out);
            r
        };
        let one = files(Some(IN_PROCESS));
        let two = files(None);
        assert!(one == two, "{case_name:?}: one process and two differ");
        let csv = String::from_utf8(one.0).unwrap();
        assert!(
            csv.lines().count() > 100,
            "{case_name:?}: {} rows",
            csv.lines().count()
        );
    }
}

/// The basis cache (`RAILVIB_CACHE_DIR`): the first run builds and stores the basis, the
/// second loads it and gives the same bytes; a damaged file is not used but rebuilt, again
/// with the same bytes; `off` stores nothing.
#[test]
fn the_cached_basis_gives_the_same_bytes_and_a_damaged_cache_is_rebuilt() {
    let dir = temp_dir("modal-cache");
    let cache = dir.join("cache");
    let run = |tag: &str, cache_dir: &std::path::Path| -> (String, Vec<u8>) {
        let out = dir.join(tag);
        run_ok_env(
            &[("RAILVIB_CACHE_DIR", cache_dir.as_os_str())],
            &[
                "--no-ros",
                "--set",
                IN_PROCESS,
                "--set",
                MODAL,
                "--set",
                "motion.profile=\"constant\"",
                "--set",
                "motion.end_time=0.02",
                "--set",
                "output.plots=false",
            ],
            &out,
        );
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
        let kernel = v["track"]["kernel"]
            .as_str()
            .unwrap_or_default()
            .to_string();
        (kernel, std::fs::read(out.join("timeseries.csv")).unwrap())
    };
    let (k1, t1) = run("first", &cache);
    assert!(k1.ends_with("basis built and cached"), "{k1}");
    let files: Vec<_> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let (k2, t2) = run("second", &cache);
    assert!(k2.ends_with("basis loaded from the cache"), "{k2}");
    assert!(t1 == t2, "the cached basis changed the time series");
    // Cut the file: not used, rebuilt and stored again.
    let bytes = std::fs::read(&files[0]).unwrap();
    std::fs::write(&files[0], &bytes[..bytes.len() / 3]).unwrap();
    let (k3, t3) = run("damaged", &cache);
    assert!(k3.ends_with("basis built and cached"), "{k3}");
    assert!(t1 == t3);
    assert_eq!(std::fs::read(&files[0]).unwrap().len(), bytes.len());
    let (k4, t4) = run("off", std::path::Path::new("off"));
    assert!(k4.ends_with("basis built"), "{k4}");
    assert!(t1 == t4);
    let _ = std::fs::remove_dir_all(&dir);
}
