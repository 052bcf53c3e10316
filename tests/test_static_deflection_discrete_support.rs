//! Static deflection of the discretely supported beam track under 100 kN.
//!
//! Reference: the exact stiffness method for a Timoshenko beam on discrete elastic supports
//! (`railvib::analytical::discrete_support`). Between supports and load a Timoshenko beam
//! carries constant shear and a linear moment; the two-node element with shear parameter
//! Φ = 12EI/(κGAℓ²) (Przemieniecki 1968, §5.6) is the exact solution of that segment, so one
//! element per segment gives the nodal deflections exactly. Pads and ballast act in series in
//! statics, k = k_p·k_b/(k_p + k_b) = 33.3 MN/m; the sleeper mass plays no role.
//!
//! TEST GOAL: the FE track (many short linear elements with one-point shear, pad and ballast
//! springs with a sleeper DOF, faer sparse Cholesky) reproduces the exact deflection under the
//! load, and its error falls at second order with the element size.
//!
//! ```text
//!        100 kN
//!          ↓
//!   ══╤════╤════╤══ ... ══╤══   rail (Timoshenko), free ends over the end sleepers
//!     ⌇    ⌇    ⌇         ⌇     pad k_p, sleeper, ballast k_b  (70 supports, d = 0.7 m)
//! ```

mod common;

use railvib::analytical::discrete_support::DiscretelySupportedBeam;
use railvib::config::TrackConfig;
use railvib::track::beam::BeamTrack;
use railvib::track::{SecondOrderSystem, TrackModel};

fn fe_deflection(h: f64, x: f64, load: f64) -> f64 {
    let mut cfg = TrackConfig::default();
    cfg.mesh.element_size = h;
    let track = BeamTrack::new(&cfg).unwrap();
    let mut f = vec![0.0; track.ndofs()];
    track.scatter_vertical_load_into(x, load, &mut f);
    let u = track.static_solve(&f).unwrap();
    track.rail_kinematics_at(x, &u, &u).z
}

fn exact(x: f64, load: f64) -> f64 {
    let t = TrackConfig::default();
    let r = &t.rail;
    let s = &t.support;
    DiscretelySupportedBeam {
        ei: r.youngs_modulus * r.second_moment,
        kga: r.shear_coefficient * r.shear_modulus * r.area,
        spacing: s.sleeper_spacing,
        supports: s.bays + 1,
        support_stiffness: s.pad_stiffness * s.ballast_stiffness
            / (s.pad_stiffness + s.ballast_stiffness),
    }
    .deflection_under_load(x, load)
}

#[test]
fn deflection_under_100_kn_matches_the_exact_stiffness_method() {
    let load = -1.0e5;
    for (what, x) in [
        ("above sleeper 35", 24.5),
        ("mid-span of the central bay", 24.15),
    ] {
        let reference = exact(x, load);
        // Sanity: a deflection of about a millimetre, downwards.
        assert!(
            reference < -0.5e-3 && reference > -3e-3,
            "{what}: {reference}"
        );
        let e1 = (fe_deflection(8.75e-3, x, load) / reference - 1.0).abs();
        let e2 = (fe_deflection(4.375e-3, x, load) / reference - 1.0).abs();
        println!(
            "{what}: exact {reference:.6e} m, FE error {e1:.3e} (8.75 mm), {e2:.3e} (4.375 mm)"
        );
        // The default mesh is within 1e-4 of the exact value ...
        assert!(e2 < 1e-4, "{what}: relative error {e2:e} at 4.375 mm");
        // ... and the error is a discretisation error of second order.
        let rate = (e1 / e2).log2();
        assert!(
            (1.8..=2.2).contains(&rate),
            "{what}: convergence rate {rate}"
        );
    }
}

#[test]
fn a_standing_wheel_stays_in_static_equilibrium() {
    // No start-up transient: the coupled static solve is the equilibrium of the explicit model.
    let cfg = common::case(&[
        "motion.profile=\"constant\"",
        "motion.speed=0.0",
        "motion.end_time=0.01",
        "track.mesh.element_size=0.00875",
    ]);
    let sim = common::simulate(&cfg);
    let rows = &sim.recorders[0].rows;
    assert!(rows.len() > 100);
    let z0 = rows[0].z_wheel;
    for r in rows {
        assert!(
            (r.force / 1.0e5 - 1.0).abs() < 1e-9,
            "force {} at t = {}",
            r.force,
            r.t
        );
        assert!((r.z_wheel - z0).abs() < 1e-12, "wheel moved at t = {}", r.t);
    }
    // The wheel sits δ = (W/C_H)^{2/3} below the rail.
    let delta = rows[0].z_rail - rows[0].z_wheel;
    assert!((delta - (1.0e5f64 / 9.37e10).powf(2.0 / 3.0)).abs() < 1e-12);
    // The primary suspension is compressed by W/k₁ = 150.4 mm.
    // vehicle.csv columns: time, wheel_z, sprung_mass_z, primary_force, contact_force.
    let vehicle = sim.vehicle.as_ref().expect("in-process vehicle");
    let body = vehicle.rows().next().expect("a first row");
    let stroke = body[1] - body[2];
    assert!((stroke - 1.0e5 / 6.65e5).abs() < 1e-12);
}
