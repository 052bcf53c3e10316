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
fn the_config_command_accepts_every_launch_config() {
    // `railvib config` on every shipped case: exit 0, the resolved config, and either the
    // run's step or, for a plane case whose fine mesh does not cover a wheel path (a case for
    // `mesh`, `contact` and `receptance`), the reason `run` would refuse it.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("toml"))
        .collect();
    names.sort();
    let mut refused = Vec::new();
    for path in &names {
        let out = common::railvib().arg("config").arg(path).output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "railvib config {}: {}\n{}",
            path.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains("name = "), "{}", path.display());
        if stdout.contains("# run: refused: ") {
            assert!(
                stdout.contains("`track.plane.middle_placement`"),
                "{}: {stdout}",
                path.display()
            );
            refused.push(path.file_stem().unwrap().to_string_lossy().to_string());
        } else {
            assert!(
                stdout.contains("# time step "),
                "{}: {stdout}",
                path.display()
            );
        }
    }
    assert_eq!(refused, ["plane_receptance_mid_span"]);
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
    // The build's identity leads, as in a time-domain run's summary.
    assert_eq!(s["schema_version"], 1);
    assert!(s["railvib_version"].is_string() && s["git_commit"].is_string());
    assert!(
        (s["load_x"].as_f64().unwrap() - 24.5).abs() < 1e-12,
        "above sleeper 35"
    );
    let track = &s["cases"][0];
    assert_eq!(track["case"], "track");
    // The track alone, above a sleeper: the rail and sleepers bounce on the ballast (a peak of
    // |a| at 80 Hz, and a minimum of Re a at 64 Hz, the study's 65 Hz feature), and the
    // sleepers move in antiphase on the pads (a minimum of Re a at 328 Hz; 343 Hz at mid-span,
    // README "Shear coefficient"). The figures are this receptance's own at 1 Hz steps, the
    // same on the default 4.375 mm mesh as on this 8.75 mm one; the margins (±4 Hz, ±10 Hz)
    // allow a change of the frequency grid's alignment and the mesh, not of the physics.
    let near = |list: &[serde_json::Value], f: f64, tol: f64| {
        list.iter()
            .any(|p| (p["frequency"].as_f64().unwrap() - f).abs() <= tol)
    };
    let peaks = track["magnitude_peaks"].as_array().unwrap();
    assert!(
        near(peaks, 80.0, 4.0),
        "|a| peaks {peaks:?}, expected 80 ± 4 Hz"
    );
    let re_min = track["real_minima"].as_array().unwrap();
    assert!(
        near(re_min, 64.0, 4.0),
        "Re a minima {re_min:?}, expected 64 ± 4 Hz"
    );
    assert!(
        near(re_min, 328.0, 10.0),
        "Re a minima {re_min:?}, expected 328 ± 10 Hz"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_launch_config_is_embedded_and_runs_by_name() {
    // The embedded list is the folder's, text for text.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs");
    let mut files: Vec<(String, String)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("toml"))
        .map(|p| {
            (
                p.file_stem().unwrap().to_string_lossy().to_string(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    let embedded: Vec<(String, String)> = railvib::config::cases::CASES
        .iter()
        .map(|(n, t)| (n.to_string(), t.to_string()))
        .collect();
    assert_eq!(
        embedded.iter().map(|(n, _)| n).collect::<Vec<_>>(),
        files.iter().map(|(n, _)| n).collect::<Vec<_>>(),
        "src/config/cases.rs lists another set of cases than launch_configs/"
    );
    assert!(embedded == files, "an embedded case differs from its file");
    // `railvib cases` lists each with its description; `cases NAME` prints the file.
    let out = common::railvib().arg("cases").output().unwrap();
    assert!(out.status.success());
    let list = String::from_utf8_lossy(&out.stdout);
    assert_eq!(list.lines().count(), files.len(), "{list}");
    assert!(list.contains("beam_bogie_21") && list.contains("two-wheel bogie vehicle"));
    let out = common::railvib()
        .args(["cases", "plane_smoke_single"])
        .output()
        .unwrap();
    let (_, text) = files
        .iter()
        .find(|(n, _)| n == "plane_smoke_single")
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&out.stdout), *text);
    // `--case NAME` resolves to the same config as the file.
    let by_name = common::railvib()
        .args(["config", "--case", "beam_bogie_21"])
        .output()
        .unwrap();
    let by_file = common::railvib()
        .arg("config")
        .arg(dir.join("beam_bogie_21.toml"))
        .output()
        .unwrap();
    assert!(by_name.status.success(), "{by_name:?}");
    // The resolved TOML, without the `#` lines (they carry the set-up's wall time).
    let toml = |o: &std::process::Output| -> String {
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert!(
        toml(&by_name) == toml(&by_file),
        "--case and the file resolve differently"
    );
    // An unknown name is a usage error that lists the cases.
    let bad = common::railvib()
        .args(["run", "--case", "beam_single_99"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("beam_single_21"));
}

#[test]
fn completions_and_man_pages_come_from_the_command_line_definitions() {
    let out = common::railvib()
        .args(["completions", "bash"])
        .output()
        .unwrap();
    let script = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    for word in ["railvib", "receptance", "--case", "--set", "study"] {
        assert!(script.contains(word), "bash completion lacks {word}");
    }
    let dir = common::temp_dir("man");
    let out = common::railvib()
        .args(["man", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let page = std::fs::read_to_string(dir.join("railvib-run.1")).unwrap();
    assert!(
        page.starts_with(".ie") || page.contains(".TH"),
        "not roff: {page:.200}"
    );
    assert!(
        page.contains("\\-\\-case") || page.contains("--case"),
        "{page:.2000}"
    );
    assert!(dir.join("railvib.1").is_file());
    std::fs::remove_dir_all(&dir).ok();
}
