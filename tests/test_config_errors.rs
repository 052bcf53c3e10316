//! Bad input: each mistake gives one clear error naming the field, the value and the allowed
//! range, a non-zero exit status, and no run folder that looks complete.

mod common;

use railvib::config::RunConfig;

fn err(overrides: &[&str]) -> String {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    match RunConfig::default_case(&o) {
        Ok(cfg) => match railvib::run::Prepared::new(&cfg) {
            Ok(_) => panic!("{overrides:?} was accepted"),
            Err(e) => e.to_string(),
        },
        Err(e) => e.to_string(),
    }
}

fn assert_names(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} does not mention {p:?}");
    }
}

#[test]
fn bad_bogie_values_are_errors_naming_field_value_and_range() {
    let bogie = "vehicle.model=\"bogie\"";
    for (key, val, range) in [
        (
            "vehicle.bogie.wheel_base",
            "3.2",
            "(0, vehicle.bogie.frame_length = 3.2)",
        ),
        (
            "vehicle.bogie.wheel_base",
            "0.0",
            "(0, vehicle.bogie.frame_length",
        ),
        ("vehicle.bogie.frame_poisson_ratio", "0.5", "(-1, 0.5)"),
        ("vehicle.bogie.frame_elements", "1", "2 ..= 1024"),
        ("vehicle.bogie.frame_radius", "1.5", "[0.001, 1] m"),
        (
            "vehicle.bogie.secondary_stiffness",
            "0.0",
            "[1000, 1e10] N/m",
        ),
        (
            "vehicle.bogie.frame_youngs_modulus",
            "-2e11",
            "[1e9, 1e15] Pa",
        ),
        ("vehicle.bogie.secondary_damping", "-1.0", "[0, 1e7] N·s/m"),
    ] {
        let m = err(&[bogie, &format!("{key}={val}")]);
        assert_names(&m, &[key, range]);
    }
    // The trailing wheel must start on the track too.
    let m = err(&[bogie, "motion.start_x=1.0"]);
    assert_names(&m, &["motion.start_x", "trailing wheel"]);
    let m = err(&[bogie, "vehicle.model=\"tandem\""]);
    assert_names(&m, &["tandem", "bogie"]);
}

#[test]
fn unknown_keys_are_errors() {
    let m = err(&["track.rail.youngs_modulos=2.1e11"]);
    assert_names(&m, &["youngs_modulos", "unknown field"]);
    let m = err(&["solver.speed=3"]);
    assert_names(&m, &["solver"]);
}

#[test]
fn non_positive_masses_stiffnesses_and_lengths_are_errors() {
    for (key, val, range) in [
        ("vehicle.wheel_mass", "0.0", "[1, 10000] kg"),
        ("vehicle.sprung_mass", "-1.0", "[1, 1e6] kg"),
        ("track.support.sleeper_mass", "0.0", "[1, 10000] kg"),
        ("track.support.pad_stiffness", "-2e8", "[1e5, 1e11] N/m"),
        ("track.support.ballast_stiffness", "0.0", "[1e5, 1e11] N/m"),
        ("vehicle.primary_stiffness", "0.0", "[1000, 1e10] N/m"),
        ("contact.hertz_constant", "-1.0", "[1e9, 1e13] N/m^1.5"),
        ("track.rail.area", "0.0", "[1e-5, 0.1] m²"),
        ("track.mesh.element_size", "-0.001", "[1e-4, 5] m"),
        ("track.support.sleeper_spacing", "0.0", "[0.1, 5] m"),
        ("track.rail.youngs_modulus", "nan", "[1e9, 1e13] Pa"),
    ] {
        let m = err(&[&format!("{key}={val}")]);
        assert_names(&m, &[key, range]);
    }
    let m = err(&["track.support.pad_damping=-5.0"]);
    assert_names(&m, &["track.support.pad_damping", "-5", "[0, 1e7]"]);
}

#[test]
fn shear_coefficient_outside_its_physical_range_is_an_error() {
    // 4e-31 was accepted once and failed the static solve (the fuzzed configs found it).
    for v in ["0.0", "1.5", "-0.4", "0.01", "4e-31"] {
        let m = err(&[&format!("track.rail.shear_coefficient={v}")]);
        assert_names(&m, &["track.rail.shear_coefficient", "[0.05, 1]"]);
    }
    // The ends of the range that are allowed.
    RunConfig::default_case(&["track.rail.shear_coefficient=1.0".into()]).unwrap();
    RunConfig::default_case(&["track.rail.shear_coefficient=0.05".into()]).unwrap();
}

#[test]
fn a_path_that_leaves_the_supported_track_is_an_error() {
    let m = err(&["motion.start_x=-1.0"]);
    assert_names(&m, &["motion.start_x", "-1", "[0, 48.3]"]);
    let m = err(&["motion.start_x=46.0"]);
    assert_names(&m, &["motion.start_x", "46", "path"]);
    // A path longer than the track: the bays are named.
    let m = err(&["motion.speed=199.0", "motion.end_time=0.4"]);
    assert_names(&m, &["track.support.bays", "at least 86", "59.700 m"]);
    // Faster than the speed range: the speed is named, not the start.
    let m = err(&["motion.speed=300.0"]);
    assert_names(&m, &["motion.speed", "300", "[0, 200] m/s"]);
}

#[test]
fn an_element_size_that_does_not_divide_the_bay_is_an_error() {
    let m = err(&["track.mesh.element_size=0.0045"]);
    assert_names(
        &m,
        &["track.mesh.element_size", "0.0045", "divides", "per bay"],
    );
}

#[test]
fn a_time_step_above_the_stable_limit_is_rejected_with_the_limit() {
    let m = err(&["integration.time_step=1e-6"]);
    assert_names(&m, &["integration.time_step", "stable limit", "8.44"]);
    // Just below the limit is accepted (and kept, with one exchange per step: a
    // communication step would shorten it to H/m).
    let cfg = RunConfig::default_case(&[
        "integration.time_step=8.4e-7".into(),
        "coupling.communication_step=0.0".into(),
    ])
    .unwrap();
    let p = railvib::run::Prepared::new(&cfg).unwrap();
    assert_eq!(p.dt(), 8.4e-7);
    assert!(p.dt_limit() > 8.4e-7 && p.dt_limit() < 8.45e-7);
}

#[test]
fn other_ranges_are_checked() {
    assert_names(
        &err(&["integration.safety_factor=1.2"]),
        &["integration.safety_factor", "(0, 1]"],
    );
    assert_names(
        &err(&["integration.threads=0"]),
        &["integration.threads", "1 ..= 64"],
    );
    assert_names(
        &err(&["motion.ramp_time=0.5"]),
        &["motion.ramp_time", "0.5"],
    );
    assert_names(
        &err(&["analysis.window_end=0.4"]),
        &["analysis.window_end", "0.4"],
    );
    assert_names(
        &err(&["track.support.bays=1"]),
        &["track.support.bays", "2 ..= 1000"],
    );
    assert_names(&err(&["name=\"a b\""]), &["name"]);
    assert_names(&err(&["motion.profile=\"sinus\""]), &["sinus"]);
    assert_names(
        &err(&["coupling.shared_core_main_share=0.3"]),
        &["coupling.shared_core_main_share", "0.3", "[0.5, 0.95]"],
    );
    assert_names(
        &err(&["coupling.placement=\"pinned\""]),
        &["pinned", "shared_core", "separate_cores"],
    );
}

#[test]
fn malformed_overrides_are_errors() {
    assert_names(&err(&["motion.speed"]), &["motion.speed", "key=value"]);
    assert_names(&err(&["motion.speed.x=1"]), &["speed", "not a section"]);
}

#[test]
fn the_cli_fails_cleanly_and_leaves_no_complete_run_folder() {
    let dir = common::temp_dir("badcfg");
    // Bad value.
    let out = dir.join("run");
    let o = common::railvib()
        .args(["run", "--out"])
        .arg(&out)
        .args(["--set", "vehicle.wheel_mass=-3"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let msg = String::from_utf8_lossy(&o.stderr);
    assert_names(&msg, &["vehicle.wheel_mass", "-3", "[1, 10000] kg"]);
    assert!(!out.exists(), "a run folder was created for a bad config");
    // Missing file.
    let o = common::railvib()
        .args(["run", "/nonexistent/case.toml", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let msg = String::from_utf8_lossy(&o.stderr);
    assert_names(&msg, &["/nonexistent/case.toml", "cannot read"]);
    assert!(!out.exists());
    // Unknown key in a file, with its line.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "name = \"x\"\n[vehicle]\nwheel_mas = 3.0\n").unwrap();
    let o = common::railvib()
        .args(["run"])
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let msg = String::from_utf8_lossy(&o.stderr);
    assert_names(&msg, &["wheel_mas", "line 3"]);
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_analysis_bands_are_errors_naming_field_value_and_range() {
    for (kv, parts) in [
        (
            "analysis.high_pass_frequency=0.0",
            &["analysis.high_pass_frequency", "0", "(0, 100000]"][..],
        ),
        (
            "analysis.high_pass_frequency=2e5",
            &["analysis.high_pass_frequency", "2e5", "(0, 100000]"][..],
        ),
        (
            "analysis.band=[-1.0, 1200.0]",
            &["analysis.band[0]", "-1", "[0, band[1])"][..],
        ),
        (
            "analysis.band=[900.0, 600.0]",
            &["analysis.band[1]", "600", "(band[0] = 900"][..],
        ),
    ] {
        let m = err(&[kv]);
        assert_names(&m, parts);
    }
    let m = err(&["analysis.band=[600.0]"]);
    assert_names(&m, &["band"]);
}

#[test]
fn a_sleeper_width_below_a_millimetre_or_above_the_spacing_is_an_error() {
    // 2.2e-13 m was accepted once and made the plane's static stiffness singular (the fuzzed
    // configs found it).
    for v in ["0.0", "2.2e-13", "0.0009", "0.7", "0.8"] {
        let m = err(&[&format!("track.plane.sleeper_width={v}")]);
        assert_names(&m, &["track.plane.sleeper_width", "[0.001, 0.7)"]);
    }
}
