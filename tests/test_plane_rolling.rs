//! The rolling plane model: static start, contact, rolling, energy.

mod common;

use railvib::config::RunConfig;
use railvib::plane::rolling::PlaneRolling;

/// A coarse rolling case: 1.75 mm contact zone, 20 bays, middle part over the path.
fn cfg(extra: &[&str]) -> RunConfig {
    let mut o = vec![
        "track.model=\"plane\"",
        "track.plane.contact_element_size=1.75e-3",
        "track.plane.middle_placement=\"path\"",
        "track.support.bays=20",
        "motion.profile=\"constant\"",
        "motion.speed=2.0",
        "motion.end_time=0.002",
    ];
    o.extend_from_slice(extra);
    common::case(&o)
}

#[test]
fn a_wheel_at_rest_stays_in_its_static_equilibrium() {
    let c = cfg(&[]);
    let x0 = c.start_x();
    let t0 = std::time::Instant::now();
    let mut r = PlaneRolling::new(&c, &[x0], &[1.0e5], 2).unwrap();
    eprintln!(
        "built in {:.2} s: {} elements ({} distinct), {} dofs, stable dt {:.4e}",
        t0.elapsed().as_secs_f64(),
        r.elements(),
        r.distinct_elements(),
        r.dofs(),
        r.stable_dt()
    );
    let dt = 0.9 * r.stable_dt();
    r.set_dt(dt);
    let z = -r.static_approach(0);
    let t1 = std::time::Instant::now();
    for n in 0..400 {
        r.forces(&[x0], &[z]);
        let f = r.axle_force(0);
        r.advance();
        let cs = r.contact_state(0);
        if n % 50 == 0 {
            eprintln!(
                "n {n}: axle {f:.3} N, contact {:.3} N, nodes {}, stick {}, peak {:.1} MPa, len {:.3} mm, pen {:.2e}",
                cs.normal,
                cs.nodes,
                cs.stick,
                cs.peak_pressure * 1e-6,
                cs.length * 1e3,
                cs.penetration
            );
        }
    }
    eprintln!("400 steps in {:.2} s", t1.elapsed().as_secs_f64());
}

#[test]
fn probe_roll() {
    let c = cfg(&["track.support.pad_damping=0.0"]);
    let x0 = c.start_x();
    let mut r = PlaneRolling::new(&c, &[x0], &[1.0e5], 2).unwrap();
    let dt = 0.9 * r.stable_dt();
    r.set_dt(dt);
    let v = 2.0;
    r.set_rolling_speed(v);
    let z = -r.static_approach(0);
    let e0 = r.energy();
    let t1 = std::time::Instant::now();
    let steps = 6000;
    let mut sum = 0.0;
    let mut pen: f64 = 0.0;
    for n in 0..steps {
        let t = n as f64 * dt;
        r.forces(&[x0 + v * t], &[z]);
        let f = r.axle_force(0);
        r.advance();
        let cs = r.contact_state(0);
        sum += cs.normal;
        pen = pen.max(cs.penetration);
        if n % 500 == 0 {
            let e = r.energy();
            eprintln!(
                "n {n}: axle {f:.1} N, contact {:.1} N, tang {:.1}, nodes {}, stick {}, peak {:.1} MPa, len {:.3} mm, pen {:.2e}; E kin {:.6e} str {:.6e} dash {:.3e} fr {:.3e} ct {:.3e} ext {:.6e} bal {:.4e}",
                cs.normal, cs.tangential, cs.nodes, cs.stick, cs.peak_pressure * 1e-6, cs.length * 1e3, cs.penetration,
                e.kinetic, e.strain, e.dashpots, e.friction, e.contact, e.external, e.balance() - e0.balance()
            );
        }
    }
    if let Some(e) = r.take_error() {
        panic!("{e}");
    }
    eprintln!(
        "mean {:.2} N; max pen {pen:.2e}; {} steps in {:.2} s",
        sum / steps as f64,
        steps,
        t1.elapsed().as_secs_f64()
    );
}
