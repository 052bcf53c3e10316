//! The rolling plane model (deformable wheel on the plane track, kinematic frictional contact):
//! the static start holds, the energy balance closes, the penetration stays within its bound,
//! a free wheel spinning in the air keeps its shape and energy, a slow roll matches the static
//! contact solution, one and two threads give the same bits, and `railvib run` gives the same
//! bits in one process or two.

mod common;

use railvib::config::RunConfig;
use railvib::track::plane::contact::solve_static;
use railvib::track::plane::rolling::{PlaneRolling, PENETRATION_BOUND};
use railvib::track::plane::track::PlaneTrack;
use railvib::track::plane::wheel::PlaneWheel;

/// A coarse rolling case: 1.75 mm contact zone, 20 bays, middle part over the path.
fn cfg(extra: &[&str]) -> RunConfig {
    common::coarse_rolling_case(extra)
}

fn solver(c: &RunConfig, threads: usize) -> (PlaneRolling, f64, f64) {
    let x0 = c.start_x();
    let mut r = PlaneRolling::new(c, &[x0], &[1.0e5], threads).unwrap();
    let dt = 0.9 * r.stable_dt();
    r.set_dt(dt);
    let z = -r.static_approach(0);
    (r, x0, z)
}

#[test]
fn a_wheel_at_rest_stays_in_its_static_equilibrium() {
    let c = cfg(&[]);
    let (mut r, x0, z) = solver(&c, 2);
    eprintln!(
        "{} elements ({} distinct), {} DOFs, stable Δt {:.4e} s, approach {:.4e} m",
        r.elements(),
        r.distinct_elements(),
        r.dofs(),
        r.stable_dt(),
        -z
    );
    let axle = railvib::track::plane::rolling::axle_body_mass(&c).unwrap();
    eprintln!("axle body {axle:.3} kg");
    // The rigid axle plus the disc's share on the axle circle; the masses add up to wheel +
    // axle.
    let wheel = PlaneWheel::build(&c, [x0, c.track.plane.wheel.radius]).unwrap();
    let lumped: f64 = wheel.node_masses().unwrap().iter().sum();
    assert!((lumped - wheel.disc_mass()).abs() < 1e-9 * lumped);
    assert!((axle - 270.0 - wheel.ring_mass().unwrap()).abs() < 1e-9 * axle);
    assert!(wheel.ring_mass().unwrap() < 0.2 * lumped);
    let (mut worst_axle, mut worst_contact, mut pen) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..400 {
        r.forces(&[x0], &[z]);
        worst_axle = worst_axle.max((r.axle_force(0) - 1.0e5).abs());
        r.advance();
        let cs = r.contact_state(0);
        worst_contact = worst_contact.max((cs.normal - 1.0e5).abs());
        pen = pen.max(cs.penetration);
    }
    assert!(r.take_error().is_none());
    eprintln!("largest deviation: axle {worst_axle:.3e} N, contact {worst_contact:.3e} N; penetration {pen:.2e} m");
    // The static solution is the discrete equilibrium up to the contact linearisation.
    assert!(worst_axle < 1e-4 * 1.0e5 && worst_contact < 1e-4 * 1.0e5);
    assert!(pen <= PENETRATION_BOUND);
}

#[test]
fn rolling_closes_the_energy_balance_and_keeps_the_penetration_bound() {
    // Every term metered: the pads' damping (the config's 48 kN s/m), ballast dashpots,
    // friction, contact and the axle's work. The axle is driven up and down (20 µm at 700 Hz)
    // so that the external work is of the order of the vibration energy.
    let c = cfg(&[]);
    assert!(c.track.support.pad_damping > 0.0);
    let (mut r, x0, z) = solver(&c, 2);
    r.set_damping_metering(true);
    let v = 21.0;
    r.set_rolling_speed(v);
    let dt = r.dt();
    let amp = 20e-6;
    let w = 2.0 * std::f64::consts::PI * 700.0;
    let mut e_ref = None;
    let (mut worst, mut strain_max, mut pen, mut sum) = (0.0f64, 0.0f64, 0.0f64, 0.0);
    let steps = 5000;
    let mut last = Default::default();
    for n in 0..steps {
        let t = n as f64 * dt;
        r.forces(&[x0 + v * t], &[z + amp * (w * t).sin()]);
        if n % 250 == 0 {
            let e = r.advance_metered();
            let b = e.balance();
            let b0 = *e_ref.get_or_insert(b);
            worst = worst.max((b - b0).abs());
            strain_max = strain_max.max(e.strain);
            last = e;
        } else {
            r.advance();
        }
        let cs = r.contact_state(0);
        pen = pen.max(cs.penetration);
        sum += cs.normal;
    }
    assert!(r.take_error().is_none());
    eprintln!(
        "energy: strain ≤ {strain_max:.4} J, external {:.4} J, pads {:.3e} J, dashpots {:.3e} J, friction {:.3e} J, contact {:.3e} J; balance drift {worst:.3e} J; penetration ≤ {pen:.2e} m; mean contact {:.1} N",
        last.external,
        last.element_damping,
        last.dashpots,
        last.friction,
        last.contact,
        sum / steps as f64
    );
    assert!(
        last.external.abs() > 0.05 * strain_max,
        "the axle must do work"
    );
    // The pads take a real share of the axle's work, and the balance drifts by less than 1 %
    // of what they dissipate: their metering closes it (unmetered, the drift would be all of
    // it).
    assert!(
        last.element_damping > 0.01 * last.external.abs(),
        "pad dissipation {} J",
        last.element_damping
    );
    assert!(
        worst < 0.01 * last.element_damping,
        "balance drift {worst} J against {} J in the pads",
        last.element_damping
    );
    assert!(worst <= 0.01 * strain_max, "balance drift {worst} J");
    assert!(pen <= PENETRATION_BOUND, "penetration {pen} m");
    assert!((sum / steps as f64 - 1.0e5).abs() < 0.02 * 1.0e5);
}

#[test]
fn a_free_wheel_spinning_in_the_air_keeps_its_shape_and_energy() {
    // A coarse mesh (5 mm tread, fewer transitions), the wheel lifted 5 mm clear of the rail, spinning freely at
    // 200 rad/s for one full turn.
    let c = cfg(&[
        "track.plane.contact_element_size=5e-3",
        "track.plane.rail_transitions=2",
        "track.plane.wheel.transitions=3",
        "track.plane.wheel.rolling=\"free\"",
        // The released track rings on; its pads' dissipation is not metered.
        "track.support.pad_damping=0.0",
    ]);
    let (mut r, x0, z) = solver(&c, 2);
    r.lift_wheel(0, 5e-3);
    let omega = 200.0;
    r.set_spin(0, omega);
    let dt = r.dt();
    let steps = (2.0 * std::f64::consts::PI / omega / dt).ceil() as usize;
    r.forces(&[x0], &[z + 5e-3]);
    let e0 = r.advance_metered();
    let mut qmax = 0.0f64;
    for _ in 1..steps {
        r.forces(&[x0], &[z + 5e-3]);
        // The static contact deformation is released at the start: measure the spin's own
        // deformation against the disc's size.
        qmax = qmax.max(
            r.wheel_deformation(0)
                .iter()
                .fold(0.0f64, |a, &q| a.max(q.abs())),
        );
        r.advance();
        assert_eq!(r.contact_state(0).nodes, 0);
    }
    r.forces(&[x0], &[z + 5e-3]);
    let e1 = r.advance_metered();
    let (theta, w1) = r.wheel_angle(0);
    let rel = (e1.balance() - e0.balance()).abs() / e0.kinetic;
    eprintln!(
        "{steps} steps: turned {theta:.4} rad, ω {w1:.6} rad/s, kinetic {:.6e} → {:.6e} J, axle {:.4e} → {:.4e} J, strain {:.3e} → {:.3e} J, axle work {:.3e} J, relative balance change {rel:.2e}, largest body-frame displacement {qmax:.3e} m",
        e0.kinetic, e1.kinetic, e0.axles, e1.axles, e0.strain, e1.strain, e1.external
    );
    // The axle trades a little torque with the disc's torsional ringing (the released dent).
    let turned = omega * (steps + 1) as f64 * dt;
    assert!(
        (theta - turned).abs() < 2e-3,
        "turned {theta} rad of {turned}"
    );
    assert!(rel < 1e-6, "energy changed by {rel}");
    assert!((w1 - omega).abs() < 1e-3 * omega);
    // A linear (not corotated) wheel turned by 2π would be off by the radius; the corotated
    // one keeps the static contact dent (≈ 0.1 mm) and the spin's small vibration.
    assert!(qmax < 2e-4, "the wheel lost its shape: {qmax} m");
}

#[test]
fn a_slow_roll_matches_the_static_contact_solution() {
    let c = cfg(&["motion.speed=1.0"]);
    let (mut r, x0, z) = solver(&c, 2);
    let v = 1.0;
    r.set_rolling_speed(v);
    let dt = r.dt();
    let steps = 6000; // 1.7 mm, one element
    let (mut sum, mut peak, mut len) = (0.0, 0.0, 0.0);
    let avg = 2000;
    for n in 0..steps {
        r.forces(&[x0 + v * n as f64 * dt], &[z]);
        r.advance();
        if n >= steps - avg {
            let cs = r.contact_state(0);
            sum += cs.normal;
            peak += cs.peak_pressure;
            len += cs.length;
        }
    }
    assert!(r.take_error().is_none());
    let x_end = x0 + v * (steps - avg / 2) as f64 * dt;
    let track = PlaneTrack::build(&c).unwrap();
    let sys = track.assemble().unwrap();
    let wheel = PlaneWheel::build(&c, [x_end, c.track.plane.wheel.radius]).unwrap();
    let st = solve_static(
        &track,
        &sys,
        std::slice::from_ref(&wheel),
        &[1.0e5],
        0.3,
        0.01,
    )
    .unwrap();
    let w = &st.wheels[0];
    let b = c.track.plane.wheel.rim_thickness;
    let h = wheel.tread_element_size;
    let static_peak = w.normal.iter().fold(0.0f64, |a, &p| a.max(p)) / (h * b);
    let loaded: Vec<f64> = w
        .nodes
        .iter()
        .zip(&w.normal)
        .filter(|(_, &p)| p > 1e-9 * 1.0e5)
        .map(|(&n, _)| wheel.mesh.nodes[n][0])
        .collect();
    let static_len = loaded.last().unwrap() - loaded.first().unwrap() + h;
    let (m, p, l) = (sum / avg as f64, peak / avg as f64, len / avg as f64);
    eprintln!(
        "slow roll (mean of the last {avg} steps): contact {m:.1} N, peak {:.1} MPa, length {:.3} mm; static at x = {x_end:.5} m: peak {:.1} MPa, length {:.3} mm",
        p * 1e-6,
        l * 1e3,
        static_peak * 1e-6,
        static_len * 1e3
    );
    assert!((m - 1.0e5).abs() < 0.005 * 1.0e5);
    assert!((p - static_peak).abs() < 0.05 * static_peak);
    assert!((l - static_len).abs() <= h + 1e-9);
}

#[test]
fn one_and_two_threads_give_the_same_bits() {
    let c = cfg(&[]);
    let mut out = Vec::new();
    for threads in [1, 2] {
        let (mut r, x0, z) = solver(&c, threads);
        r.set_rolling_speed(21.0);
        let dt = r.dt();
        let mut h = Vec::new();
        for n in 0..1500 {
            r.forces(&[x0 + 21.0 * n as f64 * dt], &[z]);
            h.push(r.axle_force(0).to_bits());
            r.advance();
            h.push(r.contact_state(0).normal.to_bits());
        }
        out.push(h);
    }
    assert_eq!(out[0], out[1]);
}

/// `railvib run` on the CI smoke configs: one process or two give the same bits, and the run
/// folder has what the beam model's has.
#[test]
fn railvib_run_smoke_cases_are_bit_identical_in_one_process_or_two() {
    let dir = common::temp_dir("plane-run");
    let cfg = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("launch_configs/plane_smoke_single.toml");
    let a = dir.join("two");
    let b = dir.join("one");
    common::run_ok(&[cfg.to_str().unwrap()], &a);
    common::run_ok(
        &[
            cfg.to_str().unwrap(),
            "--set",
            "coupling.transport=\"in_process\"",
        ],
        &b,
    );
    for f in ["timeseries.csv", "vehicle.csv", "spectrum.csv"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs between one process and two");
    }
    for f in [
        "contact_force.png",
        "contact_force_spectrum.png",
        "wheel_displacement.png",
    ] {
        assert!(common::is_png(&a.join(f)), "{f}");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    let mean = s["wheels"][0]["contact_force"]["mean"].as_f64().unwrap();
    assert!(
        (mean - 1.0e5).abs() < 0.01 * 1.0e5,
        "mean contact force {mean} N"
    );

    let bogie = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("launch_configs/plane_smoke_bogie.toml");
    let c = dir.join("bogie");
    common::run_ok(&[bogie.to_str().unwrap()], &c);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(c.join("summary.json")).unwrap()).unwrap();
    for w in 0..2 {
        let mean = s["wheels"][w]["contact_force"]["mean"].as_f64().unwrap();
        assert!((mean - 1.0e5).abs() < 0.02 * 1.0e5, "wheel {w}: {mean} N");
    }
}

#[test]
fn a_plane_run_whose_fine_part_misses_the_path_or_with_gravity_is_refused_naming_the_field() {
    // 2.1 m of travel: more than the 1.4 m mid-span part covers.
    let c = cfg(&[
        "track.plane.middle_placement=\"mid_span\"",
        "motion.end_time=0.1",
    ]);
    let e = railvib::run::Prepared::new(&c)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("track.plane.middle_placement") && e.contains("path"),
        "{e}"
    );
    let c = cfg(&["integration.gravity=true"]);
    let e = railvib::run::Prepared::new(&c)
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("integration.gravity"), "{e}");
}

#[test]
fn the_contact_stops_with_a_reason_when_a_wheel_leaves_the_middle_part_or_diverges() {
    // The config check keeps the path inside the fine middle part, so these failures come
    // from the solver itself: a wheel moved past the middle part's end, and a non-finite
    // axle position (a diverged solution). Each stops the contact with its reason, which
    // the run reports as a runtime failure; the solver does not panic.
    let c = cfg(&[]);
    let (mut r, x0, z) = solver(&c, 1);
    let (_, m1) = r.track().middle;
    r.forces(&[x0], &[z]);
    r.advance();
    assert!(r.take_error().is_none(), "the start holds");
    // The whole wheel moved past the end of the fine part (an axle alone, pulled there, would
    // take many steps to drag its disc along) by one whole turn of rolling, so that the tread
    // nodes the contact looks at are again the ones at the bottom.
    let dx = 2.0 * std::f64::consts::PI * c.track.plane.wheel.radius;
    assert!(x0 + dx > m1 + 0.05, "one turn must leave the middle part");
    r.shift_wheel(0, dx);
    r.forces(&[x0 + dx], &[z]);
    r.advance();
    let e = r
        .take_error()
        .expect("an axle beyond the middle part stops the contact");
    assert!(e.contains("has left the rail's middle part"), "{e}");

    let (mut r, x0, _) = solver(&c, 1);
    r.forces(&[x0], &[f64::NAN]);
    r.advance();
    let e = r.take_error().expect("a non-finite axle stops the contact");
    assert!(
        e.contains("non-finite position") && e.contains("diverged"),
        "{e}"
    );
}
