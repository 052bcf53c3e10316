//! Energy conservation and the stability limit of the explicit central-difference scheme on the
//! beam track.
//!
//! TEST GOAL:
//! 1. Undamped and linear, central differences conserve
//!    H = ½ v_{n−½}ᵀ M v_{n+½} + ½ u_nᵀ K u_n exactly (to round-off) — Hughes, *The Finite
//!    Element Method*, 1987, §9.3. Checked on the track alone.
//! 2. Undamped coupled track + wheel + sprung mass with the nonlinear Hertz contact: the
//!    total energy (kinetic + strain + Hertz + suspension + dead-load potential) stays within
//!    a small fraction of the energy put in, without drift.
//! 3. The step computed from the model's eigenvalue bound is the limit: 1 % above it the
//!    solution grows without bound, 1 % below it stays bounded.

mod common;

use railvib::config::TrackConfig;
use railvib::contact::Hertz;
use railvib::integrate::central_difference::{CentralDifference, ExplicitState};
use railvib::integrate::stability::critical_step;
use railvib::track::beam::explicit::BeamExplicit;
use railvib::track::beam::BeamTrack;
use railvib::track::{SecondOrderSystem, TrackModel};
use railvib::vehicle::single_wheel::{SingleWheelVehicle, BODY, WHEEL};

fn undamped_track(bays: usize, h: f64) -> BeamTrack {
    let mut cfg = TrackConfig::default();
    cfg.support.bays = bays;
    cfg.support.pad_damping = 0.0;
    cfg.support.ballast_damping = 0.0;
    cfg.mesh.element_size = h;
    BeamTrack::new(&cfg).unwrap()
}

fn strain_energy(track: &BeamTrack, u: &[f64]) -> f64 {
    let zero = vec![0.0; u.len()];
    let mut ku = vec![0.0; u.len()];
    track.internal_force_into(u, &zero, &mut ku);
    0.5 * u.iter().zip(&ku).map(|(a, b)| a * b).sum::<f64>()
}

fn pseudo_random(n: usize, seed: u64, scale: f64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5) * scale
        })
        .collect()
}

#[test]
fn undamped_track_conserves_the_discrete_energy_to_round_off() {
    let track = undamped_track(10, 8.75e-3);
    let n = track.ndofs();
    let m = track.lumped_mass().to_vec();
    let dt = 0.9 * critical_step(track.max_eigenvalue_bound());
    let mut s = BeamExplicit::new(track.clone(), dt, 2, 0.0);
    let u0 = pseudo_random(n, 7, 1e-4);
    let v0 = pseudo_random(n, 11, 1e-2);
    s.set_state(&u0, &v0);
    let (mut u, mut v_prev) = (vec![0.0; n], vec![0.0; n]);
    let mut v = vec![0.0; n];
    s.state_into(&mut u, &mut v_prev);
    let mut h0 = None;
    let mut worst: f64 = 0.0;
    for step in 0..20_000 {
        let u_n = u.clone();
        s.advance();
        s.state_into(&mut u, &mut v);
        if step % 50 == 0 {
            let kin: f64 = 0.5 * (0..n).map(|i| m[i] * v_prev[i] * v[i]).sum::<f64>();
            let h = kin + strain_energy(&track, &u_n);
            let h0 = *h0.get_or_insert(h);
            worst = worst.max((h / h0 - 1.0).abs());
        }
        std::mem::swap(&mut v_prev, &mut v);
    }
    println!("relative drift of H over 20000 steps: {worst:.3e}");
    assert!(worst < 1e-9, "H not conserved: {worst:e}");
}

#[test]
fn undamped_coupled_system_with_hertz_contact_conserves_energy() {
    // Thrown down at 0.1 m/s: the wheel stays in contact.
    let (worst, energy_in, lost) = coupled_energy_deviation(-0.1);
    assert_eq!(lost, 0);
    assert!(
        worst < 1e-3 * energy_in,
        "energy deviation {worst:e} J of {energy_in:e} J"
    );
}

#[test]
fn energy_is_conserved_through_loss_of_contact_and_re_contact() {
    // Thrown up at 1.5 m/s (it rises ≈ 6 mm against the 100 kN suspension preload, more than the
    // rail rebounds): the wheel leaves the rail (F = 0), flies, and lands again; the
    // Hertz law is conservative and C¹ at δ = 0, so no energy is lost or made at the jumps.
    let (worst, energy_in, lost) = coupled_energy_deviation(1.5);
    assert!(
        lost > 100,
        "the wheel never left the rail ({lost} steps without contact)"
    );
    assert!(
        worst < 1e-4 * energy_in,
        "energy deviation {worst:e} J of {energy_in:e} J"
    );
}

/// Largest energy deviation [J], energy put in [J], and steps without contact when the wheel
/// starts from static equilibrium with vertical velocity `v0` [m/s].
fn coupled_energy_deviation(v0: f64) -> (f64, f64, usize) {
    let track = undamped_track(10, 8.75e-3);
    let n = track.ndofs();
    let m = track.lumped_mass().to_vec();
    let vcfg = railvib::config::VehicleConfig {
        primary_damping: 0.0,
        ..Default::default()
    };
    let veh = SingleWheelVehicle::new(&vcfg, 0.0);
    let hertz = Hertz { constant: 9.37e10 };
    let x = 3.5 + 0.2; // inside bay 5 of 10, off the nodes' symmetry
    let w = veh.static_wheel_load();
    // Static equilibrium, then the wheel is thrown down at 0.1 m/s.
    let mut f = vec![0.0; n];
    track.scatter_vertical_load_into(x, -w, &mut f);
    let u_static = track.static_solve(&f).unwrap();
    let zero = vec![0.0; n];
    let z_rail = track.rail_kinematics_at(x, &u_static, &zero).z;
    let dt = 0.9 * critical_step(track.max_eigenvalue_bound() + 2.0e10);
    let mut s = BeamExplicit::new(track.clone(), dt, 1, 0.0);
    s.set_state(&u_static, &zero);
    let cd = CentralDifference { dt };
    let mut ws = cd.workspace(&veh);
    let mut st = ExplicitState::zeros(2);
    st.u.copy_from_slice(&veh.static_state(z_rail - hertz.penetration(w)));
    st.v[WHEEL] = v0;
    let energy_in = 0.5 * veh.lumped_mass()[WHEEL] * v0 * v0;

    let (mut u, mut v_prev, mut v) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    s.state_into(&mut u, &mut v_prev);
    let mut e0 = None;
    let (mut worst, mut lost): (f64, usize) = (0.0, 0);
    for step in 0..40_000 {
        let u_n = u.clone();
        let (zw_n, zc_n) = (st.u[WHEEL], st.u[BODY]);
        let vveh_prev = st.v.clone();
        let rail = s.rail_point(x);
        let delta = rail.z - st.u[WHEEL];
        let force = hertz.force(delta);
        if force == 0.0 {
            lost += 1;
        }
        s.add_vertical_load(x, -force);
        let fe = veh.external_forces(force);
        cd.step(&veh, &mut st, &fe, &mut ws);
        s.advance();
        s.state_into(&mut u, &mut v);
        if step % 20 == 0 {
            let kin_track: f64 = 0.5 * (0..n).map(|i| m[i] * v_prev[i] * v[i]).sum::<f64>();
            let mv = veh.lumped_mass();
            let kin_veh = 0.5
                * (mv[WHEEL] * vveh_prev[WHEEL] * st.v[WHEEL]
                    + mv[BODY] * vveh_prev[BODY] * st.v[BODY]);
            let pot = strain_energy(&track, &u_n)
                + hertz.energy(delta)
                + veh.potential_energy(&[zw_n, zc_n]);
            let e = kin_track + kin_veh + pot;
            let e0 = *e0.get_or_insert(e);
            worst = worst.max((e - e0).abs());
        }
        std::mem::swap(&mut v_prev, &mut v);
    }
    println!("v0 = {v0} m/s: energy in {energy_in:.4e} J, largest deviation {worst:.3e} J, steps without contact {lost}");
    (worst, energy_in, lost)
}

fn grows(track: &BeamTrack, dt: f64, steps: usize) -> f64 {
    let n = track.ndofs();
    let m = track.lumped_mass();
    let mut s = BeamExplicit::new(track.clone(), dt, 1, 0.0);
    let v0 = pseudo_random(n, 3, 1e-3);
    s.set_state(&vec![0.0; n], &v0);
    let e0: f64 = 0.5 * (0..n).map(|i| m[i] * v0[i] * v0[i]).sum::<f64>();
    for _ in 0..steps {
        s.advance();
    }
    let e = s.kinetic_energy();
    if e.is_finite() {
        e / e0
    } else {
        f64::INFINITY
    }
}

#[test]
fn the_computed_step_is_the_stability_limit() {
    let track = undamped_track(4, 4.375e-3);
    let limit = critical_step(track.max_eigenvalue_bound());
    // The limit is that of the 2-node Timoshenko element with lumped rotary inertia,
    // L/√(E/ρ), lowered slightly by the support springs.
    let element = 4.375e-3 / (2.1e11f64 / 7850.0).sqrt();
    assert!(
        limit < element && limit > 0.999 * element,
        "{limit} vs {element}"
    );
    let above = grows(&track, 1.01 * limit, 3000);
    let below = grows(&track, 0.99 * limit, 3000);
    println!("kinetic energy ratio after 3000 steps: {above:.3e} at 1.01·Δt_crit, {below:.3e} at 0.99·Δt_crit");
    assert!(
        above > 1e12,
        "1 % above the limit did not blow up: {above:e}"
    );
    assert!(below < 10.0, "1 % below the limit grew: {below:e}");
}
