//! The bogie on the plane track, as `test_bogie.rs` checks it on the beam: equal static load
//! sharing and a mirror-symmetric static start, the limit in which it is two independent
//! wheels, and the same bytes over one process or two.

mod common;

use std::path::{Path, PathBuf};

use railvib::config::RunConfig;

fn launch(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("launch_configs")
        .join(name)
}

/// The plane smoke bogie (1.75 mm contact zone, 20 bays) with `overrides`.
fn plane_bogie(overrides: &[String]) -> RunConfig {
    let mut o = vec!["output.plots=false".to_string()];
    o.extend_from_slice(overrides);
    RunConfig::from_file_with_overrides(&launch("plane_smoke_bogie.toml"), &o).unwrap()
}

fn strings(a: &[&str]) -> Vec<String> {
    a.iter().map(|s| s.to_string()).collect()
}

#[test]
fn each_plane_wheel_carries_half_the_vehicle_and_the_start_is_mirror_symmetric() {
    // Standing still, the static start (vehicle, deformable wheels, track) must hold.
    let cfg = plane_bogie(&strings(&[
        "motion.profile=\"constant\"",
        "motion.speed=0.0",
        "motion.end_time=2e-4",
        "output.timeseries_rate=1e9",
    ]));
    let sim = common::simulate(&cfg);
    let w = &sim.summary.wheels;
    assert_eq!(w.len(), 2);
    for wheel in w {
        assert!((wheel.static_load / 1.0e5 - 1.0).abs() < 1e-10, "{wheel:?}");
    }
    let (front, back) = (&sim.recorders[0].rows, &sim.recorders[1].rows);
    assert!(front.len() > 10);
    // The frame centre stands over a sleeper, so the wheels at ±1.25 m stand on mirror
    // images of the track (the fine middle part is laid out over the path, symmetric too).
    assert!((front[0].x + back[0].x - 2.0 * cfg.start_x()).abs() < 1e-12);
    let mut worst = (0.0f64, 0.0f64);
    for (f, b) in front.iter().zip(back) {
        worst.0 = worst
            .0
            .max((f.force - 1.0e5).abs().max((b.force - 1.0e5).abs()));
        worst.1 = worst.1.max((f.z_wheel - b.z_wheel).abs() / f.z_wheel.abs());
    }
    eprintln!(
        "plane bogie at rest: largest |F − 100 kN| {:.3e} N, largest front/back wheel z \
         difference {:.3e} (relative)",
        worst.0, worst.1
    );
    // As the single plane wheel at rest: the discrete equilibrium up to the contact's
    // linearisation (1e-4 of the load), and mirror images to the solver's round-off.
    assert!(worst.0 < 1e-4 * 1.0e5, "{worst:?}");
    assert!(worst.1 < 1e-6, "{worst:?}");
    let v = sim.vehicle.as_ref().unwrap();
    let row = v.rows().next().unwrap();
    let col = |n: &str| row[1 + v.names.iter().position(|x| x == n).unwrap()];
    assert!((col("front_primary_force [N]") / 1.0e5 - 1.0).abs() < 1e-10);
    assert!((col("back_primary_force [N]") / 1.0e5 - 1.0).abs() < 1e-10);
    assert!((col("secondary_force [N]") / 2.0e5 - 1.0).abs() < 1e-12);
}

#[test]
fn a_stiff_two_mass_frame_on_a_soft_secondary_runs_like_two_single_plane_wheels() {
    // As on the beam (test_bogie.rs): a rigid frame whose pitch inertia is m·a² moves as two
    // point masses m/2 over the wheels, and on a vanishing secondary the bogie is two
    // independent single wheels with sprung masses m/2, here on the plane track.
    let a = 1.25;
    let (length, mass) = common::two_mass_frame(a, |len: f64| {
        plane_bogie(&[
            "vehicle.bogie.frame_elements=16".into(),
            format!("vehicle.bogie.frame_length={len}"),
        ])
    });
    let frame = |scale: f64| -> Vec<String> {
        vec![
            "motion.end_time=1e-3".into(),
            "vehicle.bogie.frame_elements=16".into(),
            format!("vehicle.bogie.frame_length={length}"),
            format!("vehicle.bogie.frame_youngs_modulus={:e}", 2.0e11 * scale),
            format!("vehicle.bogie.secondary_stiffness={:e}", 3.5e5 / scale),
            "vehicle.bogie.secondary_damping=0.0".into(),
            // One step for all runs, so that the signals compare sample by sample.
            "integration.time_step=2.5e-7".into(),
        ]
    };
    let mut reference = frame(1.0);
    reference.extend([
        "vehicle.model=\"two_single_wheels\"".to_string(),
        format!("vehicle.sprung_mass={mass}"),
    ]);
    let two = common::simulate(&plane_bogie(&reference));
    let mut errors = Vec::new();
    for scale in [1.0, 100.0] {
        let b = common::simulate(&plane_bogie(&frame(scale)));
        let e: Vec<f64> = (0..2)
            .map(|i| {
                common::relative_rms_difference(
                    &b.recorders[i].window_force,
                    &two.recorders[i].window_force,
                )
            })
            .collect();
        errors.push(e);
    }
    eprintln!(
        "plane: two-mass frame ({length:.4} m, {mass:.1} kg) vs two single wheels: contact-force \
         RMS difference / RMS fluctuation, front and back: E×1 {:?}, E×100 {:?}",
        errors[0], errors[1]
    );
    // Over 1 ms the frame's own bending hardly shows (E×1 is already within 1e-4 of two
    // single wheels, where the beam test's 0.03 s shows more); what must hold is that the
    // stiffer frame on the softer secondary comes closer still, and is two single wheels to
    // within 1e-5 of the fluctuation (measured: E×1 2e-5 and 7e-6, E×100 2.4e-6).
    for i in 0..2 {
        assert!(errors[1][i] < 0.5 * errors[0][i], "{errors:?}");
        assert!(errors[1][i] < 1e-5, "{errors:?}");
    }
}

#[test]
fn the_plane_bogie_runs_bit_identically_in_one_process_and_two() {
    let dir = common::temp_dir("plane-bogie");
    let cfg = launch("plane_smoke_bogie.toml");
    let args = [
        cfg.to_str().unwrap(),
        "--no-ros",
        "--set",
        "output.plots=false",
        "--set",
        "motion.end_time=5e-4",
    ];
    let (a, b) = (dir.join("processes"), dir.join("in_process"));
    let mut two = args.to_vec();
    two.extend(["--set", "coupling.transport=\"processes\""]);
    common::run_ok(&two, &a);
    let mut one = args.to_vec();
    one.extend(["--set", "coupling.transport=\"in_process\""]);
    common::run_ok(&one, &b);
    for f in ["timeseries.csv", "vehicle.csv", "spectrum.csv"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        // 0.5 ms: a few spectrum lines and exchanges (vehicle.csv), tens of time-series rows.
        let lines = x.iter().filter(|&&c| c == b'\n').count();
        assert!(
            lines >= if f == "timeseries.csv" { 10 } else { 3 },
            "{f} has data"
        );
        assert!(x == y, "{f} differs between one process and two");
    }
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["wheels"].as_array().unwrap().len(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}
