//! Mesh convergence of the rolling-wheel contact force (study §2.1, Table 2: rail elements of
//! 8.75, 4.375 and 0.875 mm).
//!
//! TEST GOAL: a load moving across linear beam elements sees a stiffness that varies within each
//! element, which excites a ripple at the mesh-passing frequency V/h. The ripple must shrink
//! with h (it is a discretisation error, here of first order: the shear kink under a point
//! load), and the contact-force and wheel statistics must converge towards the finest mesh.
//!
//! To keep the test short the study profile is compressed: 0 → 21 m/s in 0.03 s, then one
//! sleeper period (1/30 s) of constant speed as the window. The three launch configs
//! `beam_mesh_*mm.toml` run the full 0.3 s profile.

mod common;

struct Stats {
    mesh_ripple: f64,
    mean: f64,
    peak_to_peak: f64,
    rms_dynamic: f64,
    wheel_mean: f64,
}

fn run(h: f64) -> Stats {
    let cfg = common::case(&[
        &format!("track.mesh.element_size={h}"),
        "motion.ramp_time=0.03",
        "motion.end_time=0.0633333333333",
        "output.plots=false",
    ]);
    let sim = common::simulate(&cfg);
    let w = &sim.summary.wheels[0];
    let cf = &w.contact_force;
    let ripple = cf
        .mesh_passing
        .expect("mesh-passing line resolved")
        .amplitude;
    println!(
        "h = {:.3} mm: ripple at V/h {:.1} N, mean {:.2} N, p-p {:.1} N, RMS dyn {:.1} N, wheel z {:.6e} m",
        h * 1e3,
        ripple,
        cf.stats.mean,
        cf.stats.peak_to_peak,
        cf.stats.rms_dynamic,
        w.wheel_displacement.mean
    );
    Stats {
        mesh_ripple: ripple,
        mean: cf.stats.mean,
        peak_to_peak: cf.stats.peak_to_peak,
        rms_dynamic: cf.stats.rms_dynamic,
        wheel_mean: w.wheel_displacement.mean,
    }
}

/// The order p for which (8.75ᵖ − 0.875ᵖ)/(4.375ᵖ − 0.875ᵖ) equals `ratio` (the ratio rises
/// with p from ln 10/ln 5 = 1.43 at p → 0), by bisection on [0, 8]; 0 below the range.
fn observed_order(ratio: f64) -> f64 {
    let r = |p: f64| (8.75f64.powf(p) - 0.875f64.powf(p)) / (4.375f64.powf(p) - 0.875f64.powf(p));
    if ratio.is_nan() || ratio <= r(1e-9) {
        return 0.0;
    }
    let (mut lo, mut hi) = (1e-9, 8.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if r(mid) < ratio {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn contact_force_converges_from_8_75_to_4_375_to_0_875_mm() {
    let coarse = run(8.75e-3);
    let default = run(4.375e-3);
    let fine = run(0.875e-3);

    // The mesh-passing ripple shrinks roughly in proportion to h.
    assert!(coarse.mesh_ripple > default.mesh_ripple && default.mesh_ripple > fine.mesh_ripple);
    let r1 = coarse.mesh_ripple / default.mesh_ripple; // h ratio 2
    let r2 = default.mesh_ripple / fine.mesh_ripple; // h ratio 5
    assert!(
        (1.6..=3.0).contains(&r1),
        "ripple ratio 8.75/4.375 mm: {r1}"
    );
    assert!(
        (3.5..=7.0).contains(&r2),
        "ripple ratio 4.375/0.875 mm: {r2}"
    );
    // At the default mesh it is a fraction of a percent of the static load.
    assert!(
        default.mesh_ripple < 3.0e-3 * 1.0e5,
        "ripple {} N",
        default.mesh_ripple
    );

    // Statistics converge towards the finest mesh, and at a rate: with the finest mesh as the
    // reference, an error C·hᵖ gives (c − f)/(d − f) = (8.75ᵖ − 0.875ᵖ)/(4.375ᵖ − 0.875ᵖ). The
    // discretisation error is of first order (the kink under a point load), so each statistic
    // must show p ≥ 0.8 (measured: p-p 1.2, RMS dynamic 2.4, wheel z mean 1.1). The mean force
    // is checked for its direction only: it moves by under 1 N in 10⁵, where the window's own
    // sampling competes with the mesh.
    for (what, c, d, f, rate) in [
        (
            "peak-to-peak",
            coarse.peak_to_peak,
            default.peak_to_peak,
            fine.peak_to_peak,
            true,
        ),
        (
            "RMS dynamic",
            coarse.rms_dynamic,
            default.rms_dynamic,
            fine.rms_dynamic,
            true,
        ),
        ("mean", coarse.mean, default.mean, fine.mean, false),
        (
            "wheel z mean",
            coarse.wheel_mean,
            default.wheel_mean,
            fine.wheel_mean,
            true,
        ),
    ] {
        assert!(
            (d - f).abs() < (c - f).abs(),
            "{what}: {c} {d} {f} does not converge"
        );
        if rate {
            let p = observed_order((c - f) / (d - f));
            println!("{what}: observed order {p:.2}");
            assert!(p >= 0.8, "{what}: {c} {d} {f}, observed order {p:.2}");
        }
    }
    // The mean force is mesh-independent to 1e-5 of the load, the wheel position to 0.1 %.
    assert!(
        (default.mean - fine.mean).abs() < 1.0,
        "mean {} vs {}",
        default.mean,
        fine.mean
    );
    assert!((default.wheel_mean / fine.wheel_mean - 1.0).abs() < 1e-3);
}

#[test]
fn a_contact_patch_of_two_elements_suppresses_the_mesh_passing_ripple() {
    // Spreading the wheel load uniformly over 2h (with the same weights for the rail
    // displacement seen by the wheel) makes the nodal loads C¹ in the wheel position, so the
    // ripple at V/h all but vanishes, while the sleeper-passing response is unchanged.
    let h = 8.75e-3;
    let base = [
        format!("track.mesh.element_size={h}"),
        "motion.ramp_time=0.03".into(),
        "motion.end_time=0.0633333333333".into(),
        "output.plots=false".into(),
    ];
    let run = |patch: f64| {
        let mut o: Vec<&str> = base.iter().map(String::as_str).collect();
        let p = format!("contact.patch_length={patch}");
        o.push(&p);
        common::simulate(&common::case(&o)).summary.wheels[0]
            .contact_force
            .clone()
    };
    let point = run(0.0);
    let patch = run(2.0 * h);
    let (rp, rq) = (
        point.mesh_passing.unwrap().amplitude,
        patch.mesh_passing.unwrap().amplitude,
    );
    println!("ripple at V/h: point {rp:.1} N, 2h patch {rq:.2} N");
    assert!(
        rq < rp / 10.0,
        "ripple {rq} N with the patch vs {rp} N without"
    );
    let (a, b) = (
        point.sleeper_passing_harmonics[0].amplitude,
        patch.sleeper_passing_harmonics[0].amplitude,
    );
    assert!(
        (a / b - 1.0).abs() < 0.01,
        "sleeper-passing line {a} vs {b}"
    );
    assert!((point.stats.mean - patch.stats.mean).abs() < 1e-4 * point.stats.mean);
}
