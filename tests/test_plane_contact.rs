//! Static wheel-on-rail contact of the plane model against 2D Hertz line contact, at the
//! study's three contact element sizes, frictionless and with Coulomb friction (μ = 0.3).

mod common;

use railvib::track::plane::contact::{solve, StaticContact, CONVERGENCE_SIZES};

fn contact(h: f64, mu: f64) -> StaticContact {
    let cfg = common::case(&[
        "track.model=\"plane\"",
        &format!("track.plane.contact_element_size={h}"),
    ]);
    solve(&cfg, 1.0e5, mu, 0.01).unwrap()
}

/// Difference of the nodal contact forces to the Hertz pressure's consistent nodal forces
/// (∫ p N_i dx over each node's hat function), in the 1-norm relative to the load.
fn nodal_force_error(c: &StaticContact) -> f64 {
    let s = (c.x[1] - c.x[0]).abs();
    let n = 400;
    let mut err = 0.0;
    let mut total = 0.0;
    for (&xi, &p) in c.x.iter().zip(&c.pressure) {
        let hertz: f64 = (0..n)
            .map(|k| {
                let t = -1.0 + (k as f64 + 0.5) * 2.0 / n as f64;
                c.hertz_pressure(xi + t * s) * (1.0 - t.abs()) * s * 2.0 / n as f64
            })
            .sum();
        err += (p * s - hertz).abs();
        total += hertz;
    }
    err / total
}

#[test]
fn the_contact_pressure_converges_to_2d_hertz_and_friction_leaves_it_unchanged() {
    let solves: Vec<StaticContact> = CONVERGENCE_SIZES.iter().map(|&h| contact(h, 0.0)).collect();
    for c in &solves {
        // Σ nodal force = load: pressure × tributary length × thickness.
        let spacing = (c.x[1] - c.x[0]).abs();
        let total: f64 = c.pressure.iter().sum::<f64>() * spacing * c.thickness;
        eprintln!(
            "{:.4} mm: {} nodes, peak {:.1} MPa (Hertz {:.1}), half-width {:.3} mm (Hertz {:.3}), nodal-force error {:.4}, approach {:.4} mm",
            c.element_size * 1e3,
            c.contact_nodes,
            c.peak_pressure * 1e-6,
            c.hertz_peak_pressure * 1e-6,
            c.half_width * 1e3,
            c.hertz_half_width * 1e3,
            nodal_force_error(c),
            c.approach * 1e3
        );
        assert!((total / 1.0e5 - 1.0).abs() < 2e-3, "{total}");
        assert!(c
            .pressure
            .iter()
            .all(|&p| p >= -1e-6 * c.hertz_peak_pressure));
    }
    // Hertz: a = 2.783 mm, p0 = 317.7 MPa for 100 kN on 72 mm, R = 0.46 m, E* = E/2.
    assert!((solves[0].hertz_half_width - 2.783e-3).abs() < 1e-6);
    assert!((solves[0].hertz_peak_pressure / 317.7e6 - 1.0).abs() < 1e-3);
    for (c, tol) in solves.iter().zip([0.05, 0.02, 0.01]) {
        let e = (c.peak_pressure / c.hertz_peak_pressure - 1.0).abs();
        assert!(e < tol, "{:.4} mm: peak error {e}", c.element_size * 1e3);
    }
    let (e0, e2) = (nodal_force_error(&solves[0]), nodal_force_error(&solves[2]));
    assert!(e2 < 0.5 * e0, "no convergence: {e0} → {e2}");
    assert!(solves[2].contact_nodes > solves[1].contact_nodes);
    // The two finer meshes agree closely (the study's reason to take 0.875 mm).
    let d = (solves[1].peak_pressure / solves[2].peak_pressure - 1.0).abs();
    assert!(d < 0.02, "{d}");

    // Coulomb friction, μ = 0.3: equal materials and thicknesses decouple normal and
    // tangential response, so the pressure stays put; the traction respects the cone.
    let f = contact(CONVERGENCE_SIZES[1], 0.3);
    let c = &solves[1];
    eprintln!(
        "μ = 0.3: {} of {} contact nodes stick, largest |shear| {:.2} MPa",
        f.stick_nodes,
        f.contact_nodes,
        f.shear.iter().fold(0.0f64, |m, s| m.max(s.abs())) * 1e-6
    );
    assert_eq!(f.x, c.x);
    for i in 0..f.x.len() {
        assert!((f.pressure[i] - c.pressure[i]).abs() < 0.01 * c.hertz_peak_pressure);
        assert!(f.shear[i].abs() <= 0.3 * f.pressure[i] * (1.0 + 1e-9) + 1e-6);
    }
    assert!(f.stick_nodes > 0 && f.stick_nodes <= f.contact_nodes);
    assert!(c.stick_nodes == 0 && c.shear.iter().all(|&s| s == 0.0));
}

#[test]
fn railvib_contact_writes_the_pressure_curves_and_a_plot() {
    let dir = common::temp_dir("contact");
    let o = common::railvib()
        .args([
            "contact",
            "--quiet",
            "--set",
            "track.model=\"plane\"",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(common::is_png(&dir.join("contact_pressure.png")));
    let csv = std::fs::read_to_string(dir.join("contact_pressure.csv")).unwrap();
    assert!(csv.starts_with("element_size [m],friction_coefficient [-],x [m],pressure [Pa]"));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("contact.json")).unwrap()).unwrap();
    assert_eq!(json["solves"].as_array().unwrap().len(), 6);
    let bad = common::railvib()
        .args(["contact", "--quiet", "--friction", "1.5", "--out"])
        .arg(dir.join("bad"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("[0, 1]"));
    let _ = std::fs::remove_dir_all(&dir);
}
