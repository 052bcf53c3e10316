//! Every ready-made case in `launch_configs/` reads, validates and sets up (models built,
//! static equilibrium found, stable step chosen); the receptance command runs end to end.

mod common;

use railvib::config::RunConfig;

#[test]
fn every_launch_config_validates_and_sets_up() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let cfg = RunConfig::from_file_with_overrides(&path, &[])
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(
            path.file_stem().unwrap().to_str().unwrap(),
            cfg.name,
            "file name = case name"
        );
        n += 1;
        if cfg.track.plane.middle_placement == railvib::config::MiddlePlacement::MidSpan
            && cfg.track.model == railvib::config::TrackModelKind::Plane
        {
            // A frequency-domain case: the mesh builds and the reduced operators assemble.
            let (track, _, s) = railvib::run::mesh::build(&cfg)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(s.track_free_dofs > 0 && track.mesh.elements.len() == s.track_elements);
            continue;
        }
        let p =
            railvib::run::Prepared::new(&cfg).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            p.dt() <= p.dt_limit() && p.n_steps() > 1000 && p.dt() > 0.0,
            "{}",
            path.display()
        );
    }
    assert!(n >= 12, "only {n} launch configs");
}

#[test]
fn receptance_command_writes_csv_shapes_plots_and_summary() {
    let dir = common::temp_dir("rec");
    let cfg = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("launch_configs/beam_receptance_sleeper.toml");
    let out = dir.join("rec");
    let o = common::railvib()
        .arg("receptance")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .args([
            "--set",
            "track.mesh.element_size=0.00875",
            "--set",
            "receptance.frequency_max=500",
        ])
        .args([
            "--set",
            "receptance.shape_frequencies=[65.0]",
            "--set",
            "receptance.response_points=[24.15]",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for case in ["track", "wheel_mass", "hertz"] {
        let csv = std::fs::read_to_string(out.join(format!("receptance_{case}.csv"))).unwrap();
        let mut lines = csv.lines();
        let header = lines.next().unwrap();
        for col in [
            "frequency [Hz]",
            "receptance_re [m/N]",
            "mobility_abs",
            "accelerance_phase [deg]",
            "acceleration_re [m/s^2]",
            "receptance_abs_x24.15",
        ] {
            assert!(header.contains(col), "{case}: column {col}");
        }
        assert_eq!(lines.count(), 501, "{case}: 0..=500 Hz at 1 Hz");
        assert!(out.join(format!("acceleration_{case}.png")).is_file());
        assert!(out
            .join(format!("acceleration_{case}_0-400Hz.png"))
            .is_file());
        assert!(out.join(format!("shape_{case}_65Hz.csv")).is_file());
        assert!(out
            .join(format!("shape_{case}_65Hz_sleepers.csv"))
            .is_file());
        assert!(out.join(format!("shape_{case}_65Hz.png")).is_file());
    }
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        (s["load_x"].as_f64().unwrap() - 24.5).abs() < 1e-12,
        "above sleeper 35"
    );
    let track = &s["cases"][0];
    assert_eq!(track["case"], "track");
    // The track alone: the rail bounces on the ballast below 100 Hz (a peak of |a|), and the
    // sleepers move in antiphase on the pads at a few hundred Hz (a minimum of Re a).
    let peaks = track["magnitude_peaks"].as_array().unwrap();
    assert!(
        peaks
            .iter()
            .any(|p| (40.0..100.0).contains(&p["frequency"].as_f64().unwrap())),
        "{peaks:?}"
    );
    let re_min = track["real_minima"].as_array().unwrap();
    assert!(
        re_min
            .iter()
            .any(|p| (250.0..450.0).contains(&p["frequency"].as_f64().unwrap())),
        "{re_min:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
