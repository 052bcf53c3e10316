//! The two-wheel vehicle (bogie frame, primary and secondary suspensions, car body) on the
//! beam track: equal static load sharing, mirror symmetry, the exact limit in which it is two
//! independent wheels, and the same bytes over one process or two with per-wheel outputs.

mod common;

use std::path::{Path, PathBuf};

use railvib::config::RunConfig;
use railvib::integrate::central_difference::{CentralDifference, ExplicitState};
use railvib::integrate::stability::critical_step;
use railvib::track::SecondOrderSystem;
use railvib::vehicle::{BogieVehicle, VehicleModel};

fn launch(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("launch_configs")
        .join(name)
}

/// `beam_bogie_21.toml` with overrides.
fn bogie(overrides: &[&str]) -> RunConfig {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    RunConfig::from_file_with_overrides(&launch("beam_bogie_21.toml"), &o).expect("valid config")
}

/// 21 m/s from t = 0 for 0.06 s on the 8.75 mm mesh, every step recorded; the window is the
/// second half.
const STEADY: &[&str] = &[
    "track.mesh.element_size=0.00875",
    "motion.profile=\"constant\"",
    "motion.end_time=0.06",
    "output.timeseries_rate=1e9",
];

#[test]
fn each_wheel_carries_half_the_vehicle_and_the_start_is_mirror_symmetric() {
    // Standing still: the static equilibrium of vehicle and track must hold step after step.
    let cfg = bogie(&[
        "track.mesh.element_size=0.00875",
        "motion.profile=\"constant\"",
        "motion.speed=0.0",
        "motion.end_time=0.01",
    ]);
    let sim = common::simulate(&cfg);
    let w = &sim.summary.wheels;
    assert_eq!(w.len(), 2);
    assert_eq!(
        (w[0].label.as_str(), w[1].label.as_str()),
        ("front", "back")
    );
    for wheel in w {
        assert!((wheel.static_load / 1.0e5 - 1.0).abs() < 1e-10, "{wheel:?}");
    }
    let (front, back) = (&sim.recorders[0].rows, &sim.recorders[1].rows);
    // The frame centre stands over a sleeper, the wheels at ±1.25 m mirror each other.
    assert!((front[0].x + back[0].x - 2.0 * cfg.start_x()).abs() < 1e-12);
    for (f, b) in front.iter().zip(back) {
        assert!(
            (f.force / 1.0e5 - 1.0).abs() < 1e-8,
            "{} N at {}",
            f.force,
            f.t
        );
        assert!(
            (b.force / 1.0e5 - 1.0).abs() < 1e-8,
            "{} N at {}",
            b.force,
            b.t
        );
        assert!(
            (f.z_wheel - b.z_wheel).abs() < 1e-9 * f.z_wheel.abs(),
            "{} vs {}",
            f.z_wheel,
            b.z_wheel
        );
    }
    // Frame and suspensions: vehicle.csv of the first step.
    let v = sim.vehicle.as_ref().unwrap();
    let names = &v.names;
    let row = v.rows().next().unwrap();
    let col = |n: &str| row[1 + names.iter().position(|x| x == n).unwrap()];
    assert!((col("front_primary_force [N]") / 1.0e5 - 1.0).abs() < 1e-10);
    assert!((col("back_primary_force [N]") / 1.0e5 - 1.0).abs() < 1e-10);
    assert!((col("secondary_force [N]") / 2.0e5 - 1.0).abs() < 1e-12);
    let (ff, fb) = (col("frame_front_z [m]"), col("frame_back_z [m]"));
    assert!((ff - fb).abs() < 1e-9 * ff.abs(), "{ff} vs {fb}");
    // The primary is compressed by 100 kN / 665 kN/m, the secondary by 200 kN / 350 kN/m.
    let stroke1 = col("front_wheel_z [m]") - ff;
    assert!((stroke1 - 1.0e5 / 6.65e5).abs() < 1e-9, "{stroke1}");
    let stroke2 = col("frame_centre_z [m]") - col("car_body_z [m]");
    assert!((stroke2 - 2.0e5 / 3.5e5).abs() < 1e-9, "{stroke2}");
}

/// Steps the vehicle alone under the wheel forces `force(t)` from its static state.
fn drive(v: &BogieVehicle, steps: usize, force: impl Fn(f64) -> [f64; 2]) -> Vec<Vec<f64>> {
    let dt = 0.5 * critical_step(v.max_eigenvalue_bound());
    let cd = CentralDifference { dt };
    let mut ws = cd.workspace(v);
    let mut st = ExplicitState::zeros(v.ndofs());
    st.u = v.static_state(&[0.0, 0.0]).unwrap();
    let mut f = vec![0.0; v.ndofs()];
    let mut out = Vec::new();
    for n in 0..steps {
        v.external_forces_into(&force(n as f64 * dt), &mut f);
        cd.step(v, &mut st, &f, &mut ws);
        out.push(st.u.clone());
    }
    out
}

#[test]
fn symmetric_and_antisymmetric_wheel_forces_give_mirrored_motion() {
    // The static state is mirror-symmetric to the conditioning of its solve (the frame's shear
    // stiffness against the suspensions'): 1e-10 of the displacements.
    let cfg = bogie(&[]);
    let v = BogieVehicle::new(&cfg.vehicle, 0.0);
    let nodes = v.frame().n_nodes();
    // Frame DOFs start at 3: (w, θ) per node from −L/2 to L/2.
    let frame = |u: &[f64], i: usize| (u[3 + 2 * i], u[3 + 2 * i + 1]);
    let static_u = v.static_state(&[0.0, 0.0]).unwrap();
    let scale = static_u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..nodes {
        let (wa, _) = frame(&static_u, i);
        let (wb, _) = frame(&static_u, nodes - 1 - i);
        assert!(
            (wa - wb).abs() <= 1e-10 * scale,
            "static node {i}: {wa} vs {wb}"
        );
    }
    // The dynamics: without dead force the vehicle rests at u = 0, and wheel forces of equal
    // (opposite) sign must move it mirror-symmetrically (antisymmetrically) to rounding.
    let cfg = bogie(&["vehicle.dead_force=0.0"]);
    let v = BogieVehicle::new(&cfg.vehicle, 0.0);
    let static_u = vec![0.0; v.ndofs()];
    let (amp, w) = (2.0e4, 2.0 * std::f64::consts::PI * 140.0);
    let load = 0.0;
    // The motion about it: d = u − u_static, mirrored (symmetric load) or mirrored with the
    // sign flipped (antisymmetric load) to 1e-9 of its largest value.
    let deviations = |run: &[Vec<f64>]| -> (Vec<Vec<f64>>, f64) {
        let d: Vec<Vec<f64>> = run
            .iter()
            .map(|u| u.iter().zip(&static_u).map(|(a, b)| a - b).collect())
            .collect();
        let big = d.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        (d, big)
    };
    let (sym, big) = deviations(&drive(&v, 20_000, |t| {
        let f = load + amp * (w * t).sin();
        [f, f]
    }));
    assert!(big > 1e-6, "the load moved the vehicle ({big} m)");
    let tol = 1e-9 * big;
    for d in &sym {
        assert!((d[0] - d[1]).abs() <= tol, "wheels {} {}", d[0], d[1]);
        for i in 0..nodes {
            let (wa, ta) = frame(d, i);
            let (wb, tb) = frame(d, nodes - 1 - i);
            assert!((wa - wb).abs() <= tol, "node {i}: {wa} vs {wb}");
            assert!((ta + tb).abs() <= tol, "node {i}: θ {ta} vs {tb}");
        }
    }
    let (anti, big) = deviations(&drive(&v, 20_000, |t| {
        let f = amp * (w * t).sin();
        [load + f, load - f]
    }));
    assert!(big > 1e-6, "the load moved the vehicle ({big} m)");
    let tol = 1e-9 * big;
    let c = (nodes - 1) / 2;
    for d in &anti {
        assert!((d[0] + d[1]).abs() <= tol, "wheels {} {}", d[0], d[1]);
        // Pitch only: the frame centre and the car body stay where they were.
        assert!(d[2].abs() <= tol, "car body {}", d[2]);
        assert!(frame(d, c).0.abs() <= tol, "frame centre {}", frame(d, c).0);
        for i in 0..nodes {
            let (wa, ta) = frame(d, i);
            let (wb, tb) = frame(d, nodes - 1 - i);
            assert!((wa + wb).abs() <= tol, "node {i}: {wa} vs {wb}");
            assert!((ta - tb).abs() <= tol, "node {i}: θ {ta} vs {tb}");
        }
    }
}

/// RMS of the difference of two signals relative to the RMS of `b`'s fluctuation.
#[test]
fn a_stiff_two_mass_frame_on_a_soft_secondary_runs_like_two_independent_wheels() {
    // A rigid frame whose pitch inertia is m·a² (a = half the wheel base) moves as two point
    // masses m/2 over the wheels; on a vanishing secondary it is two independent single wheels
    // with sprung masses m/2. The frame length that makes J = m·a² on 16 elements:
    let a = 1.25;
    let (length, mass) = common::two_mass_frame(a, |len: f64| {
        bogie(&[
            "vehicle.bogie.frame_elements=16",
            &format!("vehicle.bogie.frame_length={len}"),
        ])
    });
    let frame = |scale: f64| -> Vec<String> {
        let mut o: Vec<String> = STEADY.iter().map(|s| s.to_string()).collect();
        o.extend([
            "vehicle.bogie.frame_elements=16".into(),
            format!("vehicle.bogie.frame_length={length}"),
            format!("vehicle.bogie.frame_youngs_modulus={:e}", 2.0e11 * scale),
            format!("vehicle.bogie.secondary_stiffness={:e}", 3.5e5 / scale),
            "vehicle.bogie.secondary_damping=0.0".into(),
            // One step for all runs (the stiff frame would shorten the chosen one), so the
            // signals compare sample by sample.
            "integration.time_step=8.0e-7".into(),
        ]);
        o
    };
    let run = |o: Vec<String>| {
        let cfg = RunConfig::from_file_with_overrides(&launch("beam_bogie_21.toml"), &o).unwrap();
        common::simulate(&cfg)
    };
    let mut reference = frame(1.0);
    reference.extend([
        "vehicle.model=\"two_single_wheels\"".to_string(),
        format!("vehicle.sprung_mass={mass}"),
    ]);
    let two = run(reference);
    let mut errors = Vec::new();
    for scale in [1.0, 100.0] {
        let b = run(frame(scale));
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
        "two-mass frame ({length:.4} m, {mass:.1} kg) vs two single wheels: contact-force RMS difference / RMS fluctuation, front and back: E×1 {:?}, E×100 {:?}",
        errors[0], errors[1]
    );
    for i in 0..2 {
        assert!(errors[1][i] < 0.05 * errors[0][i], "{errors:?}");
        assert!(errors[1][i] < 1e-4, "{errors:?}");
    }
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn the_bogie_runs_bit_identically_in_one_process_and_two_with_per_wheel_outputs() {
    let dir = common::temp_dir("bogie");
    let cfg = launch("beam_bogie_21.toml");
    let cfg = cfg.to_str().unwrap();
    let args = [
        cfg,
        "--no-ros",
        "--set",
        "motion.profile=\"constant\"",
        "--set",
        "motion.end_time=0.01",
    ];
    let (a, b) = (dir.join("processes"), dir.join("in_process"));
    common::run_ok(&args, &a);
    let mut inproc = args.to_vec();
    inproc.extend(["--set", "coupling.transport=\"in_process\""]);
    common::run_ok(&inproc, &b);
    for f in ["timeseries.csv", "vehicle.csv", "spectrum.csv"] {
        let (x, y) = (read(&a.join(f)), read(&b.join(f)));
        assert!(x.len() > 1000, "{f} has data");
        assert!(x == y, "{f} differs between one process and two");
    }
    let ts = String::from_utf8(read(&a.join("timeseries.csv"))).unwrap();
    let header = ts.lines().next().unwrap();
    assert!(
        header.starts_with("time [s],front_wheel_x [m],front_contact_force [N]")
            && header.contains(",back_wheel_x [m],back_contact_force [N]"),
        "{header}"
    );
    let sp = String::from_utf8(read(&a.join("spectrum.csv"))).unwrap();
    assert_eq!(
        sp.lines().next().unwrap(),
        "frequency [Hz],front_contact_force_amplitude [N],back_contact_force_amplitude [N]"
    );
    let v = String::from_utf8(read(&a.join("vehicle.csv"))).unwrap();
    assert!(v.starts_with("time [s],front_wheel_z [m],back_wheel_z [m],frame_front_z [m],frame_centre_z [m],frame_back_z [m],car_body_z [m],front_primary_force [N],back_primary_force [N],secondary_force [N],front_contact_force [N],back_contact_force [N]\n"));
    let s: serde_json::Value = serde_json::from_slice(&read(&a.join("summary.json"))).unwrap();
    let wheels = s["wheels"].as_array().unwrap();
    assert_eq!(wheels.len(), 2);
    assert_eq!(wheels[0]["label"], "front");
    assert_eq!(wheels[1]["label"], "back");
    assert!(s["vehicle_model"].as_str().unwrap().ends_with(" bogie"));
    // Front and back each have their own signals: the back wheel trails by 2.5 m.
    let x0: Vec<f64> = ts
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((x0[1] - x0[7] - 2.5).abs() < 1e-12, "{x0:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
