//! The plane track and wheel generators: counts, masses, pad stiffness, quality, ties.

mod common;

use railvib::config::RunConfig;
use railvib::track::plane::track::{Part, PlaneTrack};
use railvib::track::plane::wheel::PlaneWheel;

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
    // That the bisection hit its target says nothing of the pad model. Independently: a bonded
    // pad lies between the frictionless one (uniaxial stress, E·A/t) and one held from any
    // lateral strain (plane stress, E·A/((1 − ν²)t)); both are exact on the Q4 mesh, so the FE
    // stiffness at the height found must lie between them.
    let p = &cfg.track.plane;
    let ea_t = p.pad_youngs_modulus * p.sleeper_width * p.pad_depth / track.pad_height;
    let upper = ea_t / (1.0 - p.pad_poisson_ratio * p.pad_poisson_ratio);
    assert!(
        track.pad_stiffness > ea_t && track.pad_stiffness < upper,
        "pad {} mm: {} N/m outside [{ea_t}, {upper}]",
        track.pad_height * 1e3,
        track.pad_stiffness
    );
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

#[test]
fn the_ties_pass_a_rigid_vertical_translation_without_elastic_force() {
    // Every tie interpolates with weights that sum to one, so lifting all free vertical DOFs
    // by 1 m lifts every node by 1 m; the only forces are then the ballast springs'.
    let track = PlaneTrack::build(&default_cfg()).unwrap();
    let sys = track.assemble().unwrap();
    let r = &sys.reduction;
    let mut x = vec![0.0; r.n_free()];
    for d in (1..r.n_full()).step_by(2) {
        if let Some(i) = r.free_index(d) {
            x[i] = 1.0;
        }
    }
    let u = r.expand(&x);
    let lifted = (1..u.len())
        .step_by(2)
        .filter(|&d| (u[d] - 1.0).abs() < 1e-12)
        .count();
    assert_eq!(lifted, track.mesh.nodes.len(), "every node follows");
    assert!((0..u.len()).step_by(2).all(|d| u[d] == 0.0));
    let mut f = vec![0.0; r.n_free()];
    for &(i, j, v) in &sys.stiffness {
        f[i] += v * x[j];
    }
    let mut springs = vec![0.0; r.n_full()];
    for s in &track.springs {
        springs[s.dof] += s.stiffness;
    }
    let expected = r.reduce_vector(&springs);
    let scale = track
        .springs
        .iter()
        .map(|s| s.stiffness)
        .fold(0.0, f64::max);
    let worst = f
        .iter()
        .zip(&expected)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-6 * scale,
        "residual {worst:e} N vs springs {scale:e} N/m"
    );
    let total: f64 = f.iter().sum();
    let ballast = cfg_ballast(&default_cfg());
    assert!((total / ballast - 1.0).abs() < 1e-9, "{total} vs {ballast}");
}

fn cfg_ballast(cfg: &RunConfig) -> f64 {
    cfg.track.support.ballast_stiffness * (cfg.track.support.bays + 1) as f64
}

#[test]
fn railvib_mesh_writes_the_model_as_vtu_json_and_pictures() {
    let dir = common::temp_dir("mesh");
    let o = common::railvib()
        .args(["mesh", "--quiet", "--set", "track.model=\"plane\"", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("mesh.json")).unwrap()).unwrap();
    let (tn, wn) = (
        summary["track_nodes"].as_u64().unwrap(),
        summary["wheel_nodes"].as_u64().unwrap(),
    );
    let (te, we) = (
        summary["track_elements"].as_u64().unwrap(),
        summary["wheel_elements"].as_u64().unwrap(),
    );
    let rep = common::check_vtu(&dir.join("mesh.vtu"));
    assert_eq!(rep["points"].as_u64(), Some(tn + wn));
    assert_eq!(rep["cells"].as_u64(), Some(te + we));
    assert_eq!(
        rep["cell_fields"],
        serde_json::json!([
            "thickness",
            "material",
            "part",
            "aspect_ratio",
            "min_angle",
            "max_angle",
            "jacobian_ratio"
        ])
    );
    let mass = summary["wheel_and_axle_mass"].as_f64().unwrap();
    assert!((mass / 561.0 - 1.0).abs() < 0.02, "{mass}");
    for p in summary["parts"].as_array().unwrap() {
        assert!(p["min_jacobian_ratio"].as_f64().unwrap() > 0.0, "{p}");
    }
    for png in [
        "mesh_model.png",
        "mesh_track.png",
        "mesh_contact_zone.png",
        "mesh_rail_transitions.png",
        "mesh_part_interface.png",
        "mesh_wheel.png",
    ] {
        assert!(common::is_png(&dir.join(png)), "{png}");
    }
    let bad = common::railvib()
        .args([
            "mesh",
            "--quiet",
            "--set",
            "track.plane.contact_element_size=0.02",
            "--out",
        ])
        .arg(dir.join("bad"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("track.plane.contact_element_size") && err.contains("[1e-4, 0.005]"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
