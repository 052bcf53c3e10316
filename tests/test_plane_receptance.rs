//! The plane track's harmonic response against railvib's beam track (same supports, same
//! loading point) and the exactness of the rank-one wheel update.

mod common;

use std::f64::consts::PI;

use railvib::config::ReceptanceCase;
use railvib::run::receptance::sweep;
use railvib::track::plane::harmonic::{HarmonicSolver, PlaneHarmonic};
use railvib::track::plane::track::PlaneTrack;
use rustfft::num_complex::Complex64 as C;

fn band(model: &str, lo: f64, hi: f64, step: f64) -> railvib::run::receptance::Sweep {
    let cfg = common::case(&[
        &format!("track.model=\"{model}\""),
        &format!("receptance.frequency_min={lo}"),
        &format!("receptance.frequency_max={hi}"),
        &format!("receptance.frequency_step={step}"),
        "receptance.cases=[\"track\", \"wheel_mass\"]",
        "receptance.shape_frequencies=[]",
    ]);
    sweep(&cfg).unwrap()
}

/// Frequency of the largest |accelerance| of case 0.
fn peak(sw: &railvib::run::receptance::Sweep) -> f64 {
    let acc = sw.acceleration(0, 1.0);
    let k = (0..acc.len())
        .max_by(|&a, &b| acc[a].norm().total_cmp(&acc[b].norm()))
        .unwrap();
    sw.frequencies[k]
}

#[test]
fn plane_and_beam_tracks_agree_on_static_compliance_and_the_pinned_pinned_peak() {
    let (p0, b0) = (band("plane", 0.0, 1.0, 1.0), band("beam", 0.0, 1.0, 1.0));
    let (ap, ab) = (p0.cases[0].alpha[0], b0.cases[0].alpha[0]);
    eprintln!(
        "static receptance at mid-span: plane {:.5e} m/N, beam {:.5e} m/N",
        ap.re, ab.re
    );
    assert!(ap.im.abs() < 1e-12 * ap.re && ap.re > 0.0);
    assert!((ap.re / ab.re - 1.0).abs() < 0.02, "{ap} vs {ab}");
    let (pp, bp) = (
        band("plane", 800.0, 900.0, 4.0),
        band("beam", 800.0, 900.0, 1.0),
    );
    let (fp, fb) = (peak(&pp), peak(&bp));
    eprintln!("pinned-pinned peak: plane {fp} Hz, beam {fb} Hz");
    assert!((fp / fb - 1.0).abs() < 0.03, "{fp} vs {fb}");
    assert!(fp > 800.0 && fp < 900.0 && fb > 800.0 && fb < 900.0);
}

#[test]
fn the_wheel_case_by_rank_one_update_equals_a_direct_solve_with_the_mass_attached() {
    let f = 215.0;
    let sw = band("plane", f, f + 1.0, 1.0);
    let wm = &sw.cases[1];
    assert_eq!(wm.case, ReceptanceCase::WheelMass);
    let cfg = common::case(&["track.model=\"plane\""]);
    let plane = PlaneHarmonic::new(PlaneTrack::build(&cfg).unwrap()).unwrap();
    let load = plane.surface_load(sw.load_x).unwrap();
    let mut solver = HarmonicSolver::new(&plane.operator);
    let omega = 2.0 * PI * f;
    let x = solver
        .solve(
            omega,
            &load,
            C::new(-omega * omega * cfg.vehicle.wheel_mass, 0.0),
        )
        .unwrap();
    let direct = PlaneHarmonic::displacement(x, &load);
    let rel = (direct - wm.alpha[0]).norm() / direct.norm();
    eprintln!(
        "wheel mass at {f} Hz: direct {direct:.6e}, rank-one {:.6e}, rel. diff {rel:.1e}",
        wm.alpha[0]
    );
    assert!(rel < 1e-8, "{rel}");
    // The attached mass changes the answer (the check is not vacuous).
    assert!((sw.cases[0].alpha[0] - direct).norm() > 0.1 * direct.norm());
}

#[test]
fn railvib_receptance_with_the_plane_model_writes_curves_shapes_and_vtk() {
    let dir = common::temp_dir("plane-receptance");
    let o = common::railvib()
        .args([
            "receptance",
            "--quiet",
            "--set",
            "track.model=\"plane\"",
            "--set",
            "receptance.frequency_step=100",
            "--set",
            "receptance.shape_frequencies=[100.0]",
            "--set",
            "receptance.cases=[\"track\"]",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.join("receptance_track.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 13);
    for f in ["acceleration_track.png", "shape_track_100Hz.png"] {
        assert!(common::is_png(&dir.join(f)), "{f}");
    }
    let shape = std::fs::read_to_string(dir.join("shape_track_100Hz.csv")).unwrap();
    assert!(shape.starts_with("x [m],rail_re [m]"));
    let rep = common::check_vtu(&dir.join("shape_track_100Hz.vtu"));
    let max = rep["point_fields_max_abs"]["displacement_re"]
        .as_f64()
        .unwrap();
    // 100 kN at 100 Hz: a fraction of a millimetre to a few millimetres.
    assert!(max > 1e-5 && max < 1e-2, "{max}");
    // The shapes' ParaView collection: every .vtu written, in frequency order, each readable.
    let pvd = common::check_vtu(&dir.join("shapes_track.pvd"));
    let vtus: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".vtu"))
        .collect();
    assert_eq!(pvd["datasets"].as_u64(), Some(vtus.len() as u64), "{pvd}");
    assert!(!vtus.is_empty(), "{vtus:?}");
    let times: Vec<f64> = pvd["timesteps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_f64().unwrap())
        .collect();
    assert!(times.contains(&100.0), "{times:?}");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["frequencies"], 13);
    let _ = std::fs::remove_dir_all(&dir);
}
