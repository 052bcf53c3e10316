//! The plane track and wheel generators: counts, masses, pad stiffness, quality, ties.

use railvib::config::RunConfig;
use railvib::plane::track::{Part, PlaneTrack};
use railvib::plane::wheel::PlaneWheel;

fn default_cfg() -> RunConfig {
    RunConfig::default_case(&["track.model=\"plane\"".to_string()]).unwrap()
}

#[test]
fn the_default_plane_track_has_150_kg_sleepers_200_mn_pads_and_sound_elements() {
    let cfg = default_cfg();
    let t0 = std::time::Instant::now();
    let track = PlaneTrack::build(&cfg).unwrap();
    let built = t0.elapsed();
    let sys = track.assemble().unwrap();
    eprintln!(
        "plane track: {} nodes, {} elements, {} free DOFs; built in {:.2?}, assembled in {:.2?}; pad {:.3} mm → {:.2} MN/m",
        track.mesh.nodes.len(),
        track.mesh.elements.len(),
        sys.reduction.n_free(),
        built,
        t0.elapsed() - built,
        track.pad_height * 1e3,
        track.pad_stiffness * 1e-6
    );
    for r in track.report() {
        eprintln!(
            "  {:<18} {:>6} el {:>6} nodes, mass {:>9.2} kg, aspect ≤ {:.2}, angles {:.1}–{:.1}°, J ratio ≥ {:.3}",
            r.part.name(),
            r.quality.elements,
            r.quality.nodes,
            r.mass,
            r.quality.max_aspect_ratio,
            r.quality.min_angle,
            r.quality.max_angle,
            r.quality.min_jacobian_ratio
        );
        assert!(r.quality.min_jacobian_ratio > 0.0, "{r:?}");
    }
    let sleepers = cfg.track.support.bays + 1;
    let sleeper_mass = track
        .report()
        .iter()
        .find(|r| r.part == Part::Sleeper)
        .unwrap()
        .mass
        / sleepers as f64;
    assert!((sleeper_mass / 150.0 - 1.0).abs() < 0.01, "{sleeper_mass}");
    assert!((track.pad_stiffness / 2.0e8 - 1.0).abs() < 1e-6);
}

#[test]
fn the_default_wheel_and_axle_weigh_561_kg() {
    let cfg = default_cfg();
    let wheel = PlaneWheel::build(&cfg, [24.15, 0.46]).unwrap();
    let r = wheel.report();
    let total = wheel.disc_mass() + wheel.axle_mass;
    eprintln!(
        "wheel: {} el {} nodes, tread elements {:.4} mm, disc {:.2} kg + axle {:.1} kg = {:.2} kg; aspect ≤ {:.2}, angles {:.1}–{:.1}°, axle ring {} nodes",
        r.quality.elements,
        r.quality.nodes,
        wheel.tread_element_size * 1e3,
        wheel.disc_mass(),
        wheel.axle_mass,
        total,
        r.quality.max_aspect_ratio,
        r.quality.min_angle,
        r.quality.max_angle,
        wheel.axle_ring.len()
    );
    assert!((total / 561.0 - 1.0).abs() < 0.02, "{total}");
    assert!(r.quality.min_jacobian_ratio > 0.0);
}
