//! Explicit central differences on the plane track: the discrete energy invariant of the
//! undamped scheme, the stable step against the dilatational wave speed, and bit-identical
//! results on one and two threads.

mod common;

use railvib::integrate::static_solve::solve_spd;
use railvib::track::plane::explicit::PlaneExplicit;
use railvib::track::plane::track::PlaneTrack;

/// A coarser plane track (1.75 mm contact zone, 20 bays) so the tests stay quick.
fn track(damped: bool) -> (PlaneTrack, railvib::track::plane::track::ReducedSystem) {
    let mut o = vec![
        "track.model=\"plane\"",
        "track.plane.contact_element_size=1.75e-3",
        "track.support.bays=20",
    ];
    if !damped {
        o.extend([
            "track.support.pad_damping=0.0",
            "track.support.ballast_damping=0.0",
        ]);
    }
    let cfg = common::case(&o);
    let t = PlaneTrack::build(&cfg).unwrap();
    let s = t.assemble().unwrap();
    (t, s)
}

/// Starts from the static deflection under 100 kN at the running surface above mid-span.
fn released(
    t: &PlaneTrack,
    s: &railvib::track::plane::track::ReducedSystem,
    ex: &mut PlaneExplicit,
) {
    let node = t.surface_node_near(0.5 * (t.middle.0 + t.middle.1));
    let mut f = vec![0.0; s.reduction.n_full()];
    f[2 * node + 1] = -1.0e5;
    let rhs = s.reduction.reduce_vector(&f);
    let u0 = solve_spd(s.reduction.n_free(), &s.stiffness, &rhs).unwrap();
    ex.u_mut().copy_from_slice(&u0);
}

#[test]
fn the_undamped_scheme_keeps_its_discrete_energy_and_the_step_respects_the_wave_speed() {
    let (t, s) = track(false);
    let mut ex = PlaneExplicit::new(&t, &s, 0.9, 2).unwrap();
    let h = t.contact_element_size;
    let c = (2.1e11f64 / (7850.0 * (1.0 - 0.09))).sqrt();
    eprintln!(
        "{} elements ({} distinct), {} free DOFs; stable Δt {:.4e} s (h/c = {:.4e} s), Δt {:.4e} s",
        ex.elements(),
        ex.distinct_elements(),
        ex.n(),
        ex.stable_dt(),
        h / c,
        ex.dt()
    );
    // A square Q4 with lumped mass is stable to about h/(c·√2); the estimate must be of that
    // order and never above the 1D limit h/c.
    assert!(ex.stable_dt() < h / c && ex.stable_dt() > 0.4 * h / c);
    released(&t, &s, &mut ex);
    let n = ex.n();
    let mut ku = vec![0.0; n];
    let zero = vec![0.0; n];
    let energy = |ex: &mut PlaneExplicit, ku: &mut Vec<f64>| -> f64 {
        // E_n = ½ v_{n−½}ᵀ M v_{n+½} + ½ u_nᵀ K u_n, conserved exactly by the scheme.
        ex.stiffness_force(ex.u(), &zero, ku);
        let strain: f64 = 0.5
            * ex.u()
                .iter()
                .zip(ku.iter())
                .map(|(a, b)| a * b)
                .sum::<f64>();
        let v_minus = ex.v().to_vec();
        ex.advance(1);
        let kinetic: f64 = 0.5
            * ex.mass()
                .iter()
                .zip(&v_minus)
                .zip(ex.v())
                .map(|((m, a), b)| m * a * b)
                .sum::<f64>();
        strain + kinetic
    };
    let e0 = energy(&mut ex, &mut ku);
    let mut worst = 0.0f64;
    for _ in 0..20 {
        ex.advance(100);
        let e = energy(&mut ex, &mut ku);
        worst = worst.max((e / e0 - 1.0).abs());
    }
    let kin: f64 = 0.5
        * ex.mass()
            .iter()
            .zip(ex.v())
            .map(|(m, v)| m * v * v)
            .sum::<f64>();
    eprintln!("energy {e0:.6e} J, worst relative change over 2 000 steps {worst:.2e}; kinetic now {kin:.3e} J");
    assert!(worst < 1e-9, "{worst}");
    assert!(kin > 1e-3 * e0, "the release set the track in motion");
}

#[test]
fn one_and_two_threads_give_the_same_bits_and_damping_takes_energy_out() {
    let (t, s) = track(true);
    let mut a = PlaneExplicit::new(&t, &s, 0.9, 1).unwrap();
    let mut b = PlaneExplicit::new(&t, &s, 0.9, 2).unwrap();
    released(&t, &s, &mut a);
    released(&t, &s, &mut b);
    a.advance(500);
    b.advance(500);
    assert!(a
        .u()
        .iter()
        .zip(b.u())
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(a
        .v()
        .iter()
        .zip(b.v())
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    let (tu, su) = track(false);
    let mut c = PlaneExplicit::new(&tu, &su, 0.9, 2).unwrap();
    released(&tu, &su, &mut c);
    let e = |ex: &PlaneExplicit| {
        let n = ex.n();
        let mut ku = vec![0.0; n];
        ex.stiffness_force(ex.u(), &vec![0.0; n], &mut ku);
        0.5 * ex.u().iter().zip(&ku).map(|(x, y)| x * y).sum::<f64>()
            + 0.5
                * ex.mass()
                    .iter()
                    .zip(ex.v())
                    .map(|(m, v)| m * v * v)
                    .sum::<f64>()
    };
    let e0 = e(&b);
    b.advance(3000);
    c.advance(3500);
    eprintln!(
        "after 3 500 steps: damped {:.4e} J, undamped {:.4e} J (from {e0:.4e} J)",
        e(&b),
        e(&c)
    );
    assert!(e(&b) < 0.99 * e(&c), "pads and ballast dissipate");
}
