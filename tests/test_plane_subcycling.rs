//! Multi-rate stepping of the plane track (`integration.subcycling_levels`): the undamped
//! energy balance drifts by less than 0.2 % of the strain energy, the contact force's figures
//! agree with the single-rate run's (mean and RMS within 0.5 %, half peak-to-peak within 2 %),
//! one and two threads give the same bits, and a setting the mesh cannot honour is refused
//! naming the field and the coarsest elements.

mod common;

use railvib::config::RunConfig;
use railvib::track::plane::rolling::PlaneRolling;

/// The coarse rolling case of `test_plane_rolling.rs` (1.75 mm contact zone, 20 bays).
fn cfg(extra: &[&str]) -> RunConfig {
    common::coarse_rolling_case(extra)
}

fn solver(c: &RunConfig, threads: usize) -> (PlaneRolling, f64, f64) {
    let x0 = c.start_x();
    let mut r = PlaneRolling::new(c, &[x0], &[1.0e5], threads).unwrap();
    let dt = 0.9 * r.stable_dt();
    r.set_dt(dt);
    r.set_subcycling().unwrap();
    let z = -r.static_approach(0);
    (r, x0, z)
}

/// The undamped, frictionless roll with the axle driven up and down (20 µm at 700 Hz): the
/// largest drift of the energy balance over `steps` steps, metered every 256 steps (a
/// multiple of every level's step), the largest strain energy, and the contact force of
/// every step.
fn undamped_roll(levels: usize, steps: usize) -> (f64, f64, Vec<f64>) {
    let l = format!("integration.subcycling_levels={levels}");
    let c = cfg(&[
        &l,
        "track.support.pad_damping=0.0",
        "track.support.ballast_damping=0.0",
        "track.plane.friction_coefficient=0.0",
    ]);
    let (mut r, x0, z) = solver(&c, 2);
    if levels > 0 {
        let (dofs, elements, gain) = r.subcycling().expect("multi-rate");
        eprintln!("levels {levels}: DOFs {dofs:?}, elements {elements:?}, gain {gain:.3}");
    }
    let v = 21.0;
    r.set_rolling_speed(v);
    let dt = r.dt();
    let (amp, w) = (20e-6, 2.0 * std::f64::consts::PI * 700.0);
    let (mut e_ref, mut worst, mut strain_max) = (None, 0.0f64, 0.0f64);
    let mut force = Vec::with_capacity(steps);
    for n in 0..steps {
        let t = n as f64 * dt;
        r.forces(&[x0 + v * t], &[z + amp * (w * t).sin()]);
        if n % 256 == 0 {
            let e = r.advance_metered();
            let b = e.balance();
            let b0 = *e_ref.get_or_insert(b);
            worst = worst.max((b - b0).abs());
            strain_max = strain_max.max(e.strain);
        } else {
            r.advance();
        }
        force.push(r.contact_state(0).normal);
    }
    assert!(r.take_error().is_none());
    (worst, strain_max, force)
}

#[test]
fn multi_rate_keeps_the_energy_and_follows_the_single_rate_contact_force() {
    let steps = 6144;
    let (drift1, strain1, f1) = undamped_roll(0, steps);
    let (drift3, strain3, f3) = undamped_roll(3, steps);
    eprintln!(
        "single rate: drift {drift1:.3e} J of {strain1:.4} J strain; 3 levels: drift \
         {drift3:.3e} J of {strain3:.4} J"
    );
    // The balance of the single-rate scheme closes to round-off and the contact's
    // linearisation (3.9e-4 J of 68 J here); the asynchronous step's is not an exact
    // invariant (3.4e-3 J), but its drift stays a small fraction of the energy in the track.
    assert!(drift3 < 2e-3 * strain3, "multi-rate drift {drift3} J");
    // The contact force's figures (mean, RMS of the dynamic part, half peak-to-peak) agree
    // to the tolerances of the single-rate comparison (0.5 %, 0.5 %, 2 %), and the force
    // follows the single-rate one step by step to 2 % of its dynamic RMS.
    let figures = |f: &[f64]| {
        let n = f.len() as f64;
        let mean = f.iter().sum::<f64>() / n;
        let rms = (f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
        let (lo, hi) = f
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        [mean, rms, 0.5 * (hi - lo)]
    };
    let (a, b) = (figures(&f1), figures(&f3));
    let diff = (f1
        .iter()
        .zip(&f3)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / steps as f64)
        .sqrt();
    eprintln!(
        "contact force: mean {:.1} / {:.1} N, dynamic RMS {:.1} / {:.1} N, half p-p {:.1} / \
         {:.1} N (single / multi-rate); difference RMS {diff:.3} N",
        a[0], b[0], a[1], b[1], a[2], b[2]
    );
    assert!(
        a[1] > 100.0,
        "the axle must excite the contact ({} N)",
        a[1]
    );
    for (k, tol) in [(0, 0.005), (1, 0.005), (2, 0.02)] {
        assert!(
            (b[k] - a[k]).abs() <= tol * a[k].abs(),
            "figure {k}: {} against {}",
            b[k],
            a[k]
        );
    }
    assert!(
        diff < 0.02 * a[1],
        "difference RMS {diff} N against {} N",
        a[1]
    );
}

#[test]
fn multi_rate_gives_the_same_bits_with_one_and_two_threads() {
    let c = cfg(&["integration.subcycling_levels=3"]);
    let mut out = Vec::new();
    for threads in [1, 2] {
        let (mut r, x0, z) = solver(&c, threads);
        r.set_rolling_speed(21.0);
        let dt = r.dt();
        let mut h = Vec::new();
        for n in 0..600 {
            r.forces(&[x0 + 21.0 * n as f64 * dt], &[z]);
            h.push(r.axle_force(0).to_bits());
            r.advance();
            h.push(r.contact_state(0).normal.to_bits());
        }
        out.push(h);
    }
    assert_eq!(out[0], out[1]);
}

#[test]
fn a_level_the_mesh_cannot_honour_is_refused_naming_the_field_and_the_elements() {
    let c = cfg(&["integration.subcycling_levels=6"]);
    let x0 = c.start_x();
    let mut r = PlaneRolling::new(&c, &[x0], &[1.0e5], 1).unwrap();
    r.set_dt(0.9 * r.stable_dt());
    let e = r.set_subcycling().unwrap_err().to_string();
    eprintln!("{e}");
    assert!(e.contains("integration.subcycling_levels"), "{e}");
    assert!(e.contains("coarsest elements"), "{e}");
    // On the beam track (the default) the field is a config error before anything is built.
    let out = common::railvib()
        .args(["config", "--set", "integration.subcycling_levels=2"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("integration.subcycling_levels"), "{err}");
}
