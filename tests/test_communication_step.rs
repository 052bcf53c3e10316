//! The communication step (`coupling.communication_step`): the exchange decoupled from the
//! solver step.
//!
//! TEST GOAL:
//! 1. Both interface kinds converge to the per-step lockstep as the communication step H
//!    shrinks. The reference is the per-step lockstep at the *same* solver step Δt = H/m, so
//!    the force histories are compared sample by sample and only the coupling's error is
//!    measured. `contact` (the vehicle owns the wheel and steps it with the track's Δt under
//!    the impulse-averaged force; the track predicts it with the other forces held) is second
//!    order in H; `axle` (the wheel in the track; the suspension's share that moves with the
//!    wheel taken at its place, the rest extrapolated) is at least first order, and far
//!    smaller.
//! 2. Two processes give the same bits as one process at a communication step, for both
//!    kinds.
//! 3. An undamped coupled run keeps its energy at the steps declared stable (`railvib
//!    energy`).
//! 4. Bad values are refused before stepping, naming `coupling.communication_step`.

mod common;

use railvib::run::Simulated;

/// A short coarse beam case (0.04 s, first 0.02 s the ramp).
fn short(extra: &[&str]) -> railvib::config::RunConfig {
    let mut o = vec![
        "track.mesh.element_size=0.00875",
        "motion.ramp_time=0.02",
        "motion.end_time=0.04",
        "output.timeseries_rate=1e9",
        "coupling.transport=\"in_process\"",
        // One rail thread: the tests of this file run side by side on two cores.
        "integration.threads=1",
    ];
    o.extend_from_slice(extra);
    common::case(&o)
}

fn forces(sim: &Simulated) -> Vec<f64> {
    sim.recorders[0].rows.iter().map(|r| r.force).collect()
}

/// RMS of `a − b` over the RMS of `b`'s dynamic part.
fn relative_error(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let n = b.len() as f64;
    let mean = b.iter().sum::<f64>() / n;
    let dynamic = (b.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    let diff = (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n).sqrt();
    diff / dynamic
}

/// The coupling's error at communication step `h` [s] for `kind`, against the per-step run
/// at the same solver step.
fn coupling_error(kind: &str, h: f64) -> f64 {
    let interface = format!("coupling.interface=\"{kind}\"");
    let step = format!("coupling.communication_step={h:e}");
    let sim = common::simulate(&short(&[&interface, &step]));
    let dt = sim.summary.run.time_step;
    assert!(sim.summary.run.substeps_per_exchange > 1);
    let time_step = format!("integration.time_step={dt:e}");
    let reference = common::simulate(&short(&[
        &time_step,
        "coupling.communication_step=0.0",
        "coupling.interface=\"contact\"",
    ]));
    assert_eq!(reference.summary.run.time_step.to_bits(), dt.to_bits());
    let e = relative_error(&forces(&sim), &forces(&reference));
    println!(
        "{kind} H = {h:e} s (m = {}): relative error {e:.3e}",
        sim.summary.run.substeps_per_exchange
    );
    e
}

#[test]
fn the_contact_interface_converges_to_the_per_step_lockstep_at_second_order() {
    let e: Vec<f64> = [5e-6, 1e-5, 2e-5]
        .iter()
        .map(|&h| coupling_error("contact", h))
        .collect();
    // Measured: 5.0e-6, 2.1e-5, 8.5e-5 of the dynamic force's RMS.
    assert!(e[0] < 2e-5, "5 µs: {:e}", e[0]);
    for w in e.windows(2) {
        let order = (w[1] / w[0]).log2();
        assert!(order > 1.7, "halving H must quarter the error: {e:?}");
    }
}

#[test]
fn the_axle_interface_converges_to_the_per_step_lockstep_at_first_order() {
    let e: Vec<f64> = [5e-6, 1e-5, 2e-5]
        .iter()
        .map(|&h| coupling_error("axle", h))
        .collect();
    // Measured: 3.4e-7, 7.8e-7, 1.7e-6 of the dynamic force's RMS (with the vehicle's share
    // of the force extrapolated and the body's own suspension share taken at its place).
    assert!(e[0] < 2e-6, "5 µs: {:e}", e[0]);
    for w in e.windows(2) {
        let order = (w[1] / w[0]).log2();
        assert!(order > 0.8, "halving H must halve the error: {e:?}");
    }
}

#[test]
fn two_processes_equal_one_process_at_a_communication_step() {
    let dir = common::temp_dir("comm-step");
    for kind in ["contact", "axle"] {
        let mut outs = Vec::new();
        for transport in ["in_process", "processes"] {
            let out = dir.join(format!("{kind}-{transport}"));
            common::run_ok(
                &[
                    "--no-ros",
                    "--set",
                    "track.mesh.element_size=0.00875",
                    "--set",
                    "motion.ramp_time=0.01",
                    "--set",
                    "motion.end_time=0.02",
                    "--set",
                    "output.timeseries_rate=1e9",
                    "--set",
                    "coupling.communication_step=2e-5",
                    "--set",
                    &format!("coupling.interface=\"{kind}\""),
                    "--set",
                    &format!("coupling.transport=\"{transport}\""),
                ],
                &out,
            );
            outs.push(out);
        }
        for file in ["timeseries.csv", "vehicle.csv"] {
            let a = std::fs::read(outs[0].join(file)).unwrap();
            let b = std::fs::read(outs[1].join(file)).unwrap();
            assert!(a.len() > 1000, "{kind} {file}: {} bytes", a.len());
            assert!(
                a == b,
                "{kind}: {file} differs between one and two processes"
            );
        }
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(outs[1].join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["interface"], kind);
        assert_eq!(s["exchanges"], 1000, "0.02 s in exchanges of 20 µs");
        assert!((s["communication_step"].as_f64().unwrap() - 2e-5).abs() < 1e-15);
        let share = s["transport_wait_share"].as_f64().unwrap();
        assert!((0.0..1.0).contains(&share), "{share}");
        // The vehicle's signals are sampled at the exchanges: 1000 rows and a header.
        let rows = std::fs::read_to_string(outs[1].join("vehicle.csv"))
            .unwrap()
            .lines()
            .count();
        assert_eq!(rows, 1001, "{kind}: vehicle.csv rows");
    }
}

/// Energy drift of an undamped coupled run [-]: the wheel thrown down at 0.1 m/s from the
/// static equilibrium on a 10-bay track, `railvib energy` over `end` s; returns (largest
/// deviation, final drift) relative to the energy put in.
fn energy_drift(kind: &str, h: f64, end: f64) -> (f64, f64) {
    let out = common::railvib()
        .args(["energy", "--quiet", "--throw", "-0.1"])
        .args(
            [
                "track.support.bays=10",
                "track.mesh.element_size=0.00875",
                "track.support.pad_damping=0.0",
                "track.support.ballast_damping=0.0",
                "vehicle.primary_damping=0.0",
                "motion.profile=\"constant\"",
                "motion.speed=1e-9",
                "integration.threads=1",
                &format!("motion.end_time={end}"),
                &format!("coupling.interface=\"{kind}\""),
                &format!("coupling.communication_step={h:e}"),
            ]
            .iter()
            .flat_map(|s| ["--set", s]),
        )
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "railvib energy failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (dev, drift) = (
        v["relative_max_deviation"].as_f64().unwrap(),
        v["relative_drift"].as_f64().unwrap(),
    );
    println!(
        "{kind} H = {h:e}: {} exchanges, max deviation {dev:.3e}, drift {drift:.3e} of {} J",
        v["exchanges"], v["energy_in"]
    );
    (dev, drift)
}

#[test]
fn an_undamped_coupled_run_keeps_its_energy_at_the_declared_steps() {
    // Per step, the measure's own wobble (energy at half-step velocities): ~4e-4.
    let (dev0, _) = energy_drift("contact", 0.0, 0.1);
    assert!(dev0 < 1e-3, "per step: {dev0:e}");
    // The axle interface keeps the energy at every step up to 1 ms (measured 1.1e-4 over
    // 0.4 s at 20 µs, 0.1 ms and 1 ms): the body's own suspension share is taken at its place
    // and the vehicle's share is extrapolated.
    for h in [2e-5, 1e-4, 1e-3] {
        let (dev, drift) = energy_drift("axle", h, 0.1);
        assert!(dev < 1e-3 && drift.abs() < 1e-3, "axle at {h:e} s");
    }
    // The contact interface: no growth inside its limit (it dissipates a little: −0.7 % at
    // 0.1 ms over 0.4 s), growth beyond it (1 ms is refused by the config).
    let (_, drift) = energy_drift("contact", 2e-5, 0.1);
    assert!(drift.abs() < 1e-3, "contact at 20 µs: {drift:e}");
    let (_, drift) = energy_drift("contact", 1e-4, 0.1);
    assert!(drift < 1e-3, "contact at 0.1 ms grows: {drift:e}");
}

#[test]
fn bad_communication_steps_are_refused_naming_the_field() {
    for (value, why) in [
        ("-1e-5", "0 (the solver step) or a positive time in s"),
        ("1.5e-10", "a whole number of nanoseconds"),
        (
            "1e-2",
            "the period of the wheel on the linearised contact stiffness",
        ),
    ] {
        let out = common::railvib()
            .args([
                "config",
                "--set",
                &format!("coupling.communication_step={value}"),
                "--set",
                "coupling.interface=\"contact\"",
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{value}: {err}");
        assert!(
            err.contains("coupling.communication_step") && err.contains(why),
            "{value}: {err}"
        );
    }
    // The axle interface keeps the stiff loop in the track: 10 ms is inside its limit, 0.1 s
    // is not (the sleeper-passing period at 21 m/s is 28.6 ms). Contact's limit is 0.49 ms.
    let ok = common::railvib()
        .args([
            "config",
            "--set",
            "coupling.communication_step=1e-2",
            "--set",
            "coupling.interface=\"axle\"",
        ])
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let out = common::railvib()
        .args([
            "config",
            "--set",
            "coupling.communication_step=0.1",
            "--set",
            "coupling.interface=\"axle\"",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("the sleeper-passing period"), "{err}");
}
