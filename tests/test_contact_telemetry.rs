//! Contact geometry in the run folder and the telemetry: the plane track's contact length,
//! peak pressure and tangential force in `timeseries.csv`, `summary.json` and the
//! `railvib_msgs/ContactState` messages of `telemetry.mcap`.
//!
//! TEST GOAL: the plane smoke case (`launch_configs/plane_smoke_single.toml`, 1.75 mm contact
//! zone, 100 kN, 21 m/s for 2 ms) writes the three columns with values of the right size and
//! units; the beam track, whose point Hertz spring has no contact geometry, keeps exactly its
//! columns and publishes NaN; the independent MCAP reader (tools/check_mcap.py) agrees with the
//! CSV on both.
//!
//! Reference: 2D Hertz line contact of the wheel (R = 0.46 m) on a flat rail, E* = E/2
//! (E = 210 GPa), contact thickness b = 72 mm, load F = 100 kN, q = F/b: half-width
//! a = √(4qR/(πE*)) = 2.78 mm, so 2a = 5.6 mm, and p₀ = 2q/(πa) = 318 MPa (README, "Static
//! wheel-on-rail contact"). The smoke case starts from the static contact and rings; on its
//! 1.75 mm tread mesh three or four nodes carry the load, so the length is 5.3 or 7.1 mm, and
//! the peak nodal pressure stays at 300–330 MPa (measured). The bounds: each sample's length
//! in [4, 12] mm and pressure in [200, 500] MPa, their means in [4.5, 9] mm and
//! [260, 380] MPa — room for the ringing, but m for mm or Pa for MPa (×1000), a half-width
//! for the length (×0.5) or a pressure per node instead of per area all fail.
//!
//! Tangential force: |τ| ≤ μN (Coulomb, μ = 0.3) at every sample. Its sign and size: a
//! free-rolling wheel (`track.plane.wheel.rolling = "free"`) whose axle accelerates is spun up
//! by friction alone, so the friction impulse times R is the wheel's angular momentum:
//! ∫ F_rail dt = I v / R², with I the polar inertia of disc and axle (annuli of the smoke
//! config's rim, web and hub, ½ m_axle r_axle² for the axle). The friction pushes the wheel
//! backward at its lowest point and the rail forward, so the force on the rail along +x is
//! positive. Measured over 0 → 0.2 m/s in 1.9 ms: 29.77 N s against I v/R² = 29.49 N s
//! (I = 31.2 kg m²); checked to 5 %.
//!
//! These runs use `--no-ros`: they start no DDS participant. They allow the peer a 60 s
//! silence (`coupling.peer_timeout`) so that a busy 2-core machine does not end them.

mod common;

use std::path::{Path, PathBuf};

/// Static wheel load of the smoke cases [N].
const LOAD: f64 = 1.0e5;
/// Friction coefficient of the smoke cases (`track.plane.friction_coefficient`).
const MU: f64 = 0.3;
/// Override: a long peer timeout [s] for a loaded machine.
const PEER_TIMEOUT: &str = "coupling.peer_timeout=60";

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("launch_configs")
        .join(name)
}

/// `timeseries.csv` as its header and its rows of numbers.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("a header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn index(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("column {name:?} missing in {header:?}"))
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Runs the launch config `name` into a fresh folder tagged `tag` (no ROS 2, no plots).
fn run_smoke(name: &str, tag: &str) -> PathBuf {
    let dir = common::temp_dir(tag);
    let cfg = config(name);
    let args = [
        cfg.to_str().unwrap(),
        "--no-ros",
        "--set",
        "output.plots=false",
        "--set",
        PEER_TIMEOUT,
        // Contact messages at the time-series rate, so that every one has its row to be
        // checked against (at other rates the two decimations of the solver step H/m need
        // not share steps).
        "--set",
        "telemetry.contact_rate=20000.0",
    ];
    common::run_ok(&args, &dir);
    dir
}

/// Runs tools/check_mcap.py on a complete run folder; its JSON report.
fn check_mcap(dir: &Path) -> serde_json::Value {
    common::python_check("check_mcap.py", dir, &[])
}

/// min / mean / max of `x`.
fn stats(x: &[f64]) -> (f64, f64, f64) {
    let min = x.iter().copied().fold(f64::INFINITY, f64::min);
    let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (min, x.iter().sum::<f64>() / x.len() as f64, max)
}

/// The contact geometry of one wheel (`label` "" for a single wheel) in a plane run folder:
/// checks the columns and their values, returns the rows in contact.
fn check_plane_wheel(header: &[String], rows: &[Vec<f64>], label: &str) -> usize {
    let col = |stem: &str| {
        index(
            header,
            &if label.is_empty() {
                stem.to_string()
            } else {
                format!("{label}_{stem}")
            },
        )
    };
    let (force, contact) = (col("contact_force [N]"), col("in_contact [-]"));
    let (length, pressure, tangential) = (
        col("contact_length [m]"),
        col("peak_pressure [Pa]"),
        col("tangential_force [N]"),
    );
    let mut seen = (Vec::new(), Vec::new(), Vec::new());
    for r in rows {
        if r[contact] == 0.0 {
            // Out of contact the plane track reports an empty patch, not NaN.
            assert_eq!((r[length], r[pressure], r[tangential]), (0.0, 0.0, 0.0));
            continue;
        }
        let (n, l, p, t) = (r[force], r[length], r[pressure], r[tangential]);
        assert!(
            (4e-3..=12e-3).contains(&l),
            "{label} t = {} s: contact length {l} m outside [4, 12] mm",
            r[0]
        );
        assert!(
            (200e6..=500e6).contains(&p),
            "{label} t = {} s: peak pressure {p} Pa outside [200, 500] MPa",
            r[0]
        );
        assert!(
            t.abs() <= MU * n * (1.0 + 1e-12),
            "{label} t = {} s: tangential force {t} N beyond μN = {} N",
            r[0],
            MU * n
        );
        // The peak pressure is at least the mean pressure N/(l·b) over the patch (b = 72 mm);
        // the ratio is 4/π for Hertz, so 1 % slack covers the patch's deformed node spacing.
        let mean_pressure = n / (l * 0.072) * 0.99;
        assert!(
            p >= mean_pressure * (1.0 - 1e-9),
            "{label} t = {} s: peak {p} Pa below the mean pressure {mean_pressure} Pa",
            r[0]
        );
        seen.0.push(l);
        seen.1.push(p);
        seen.2.push(t);
    }
    let (l, p, t) = (stats(&seen.0), stats(&seen.1), stats(&seen.2));
    eprintln!(
        "{label:>5} rows in contact {}: contact length min/mean/max {:.3}/{:.3}/{:.3} mm, peak \
         pressure {:.1}/{:.1}/{:.1} MPa, tangential force {:.1}/{:.1}/{:.1} N",
        seen.0.len(),
        l.0 * 1e3,
        l.1 * 1e3,
        l.2 * 1e3,
        p.0 * 1e-6,
        p.1 * 1e-6,
        p.2 * 1e-6,
        t.0,
        t.1,
        t.2
    );
    // The means over the run are near the static Hertz figures (2a = 5.6 mm, p₀ = 318 MPa).
    assert!(
        (4.5e-3..=9e-3).contains(&l.1),
        "mean contact length {} m",
        l.1
    );
    assert!(
        (260e6..=380e6).contains(&p.1),
        "mean peak pressure {} Pa",
        p.1
    );
    seen.0.len()
}

fn window(s: &serde_json::Value) -> (f64, f64) {
    (
        s["analysis_window"][0].as_f64().unwrap(),
        s["analysis_window"][1].as_f64().unwrap(),
    )
}

/// The summary's window statistics of the contact patch against the CSV rows of the window.
fn check_patch_summary(s: &serde_json::Value, wheel: usize, rows_max_pressure: f64) {
    let patch = &s["wheels"][wheel]["contact_patch"];
    let mean_l = patch["contact_length"]["mean"]
        .as_f64()
        .expect("mean length");
    let max_p = patch["peak_pressure"]["max"]
        .as_f64()
        .expect("max pressure");
    assert!(
        (4.5e-3..=9e-3).contains(&mean_l),
        "summary mean length {mean_l} m"
    );
    assert!(
        (200e6..=500e6).contains(&max_p),
        "summary max pressure {max_p} Pa"
    );
    // The summary sees every step of the window, the CSV every 20 kHz sample of it.
    assert!(
        max_p >= rows_max_pressure * (1.0 - 1e-9),
        "summary max {max_p} Pa below the CSV's {rows_max_pressure} Pa"
    );
}

#[test]
fn the_plane_smoke_case_writes_contact_length_peak_pressure_and_tangential_force() {
    let dir = run_smoke("plane_smoke_single.toml", "contact-plane");
    let (header, rows) = read_csv(&dir.join("timeseries.csv"));
    // The beam's columns first, in their order, then the plane track's three.
    assert_eq!(
        header,
        [
            "time [s]",
            "wheel_x [m]",
            "contact_force [N]",
            "wheel_z [m]",
            "rail_z [m]",
            "rail_acceleration [m/s^2]",
            "in_contact [-]",
            "contact_length [m]",
            "peak_pressure [Pa]",
            "tangential_force [N]",
        ]
    );
    let n = check_plane_wheel(&header, &rows, "");
    assert!(
        n >= rows.len() / 2 && n > 10,
        "{n} of {} rows in contact",
        rows.len()
    );
    let s = summary(&dir);
    let (w0, w1) = window(&s);
    // The contact force: the run starts from the static equilibrium under the static load, so
    // over the window the force averages to that load (the dynamic part is a few per cent
    // p-p about it; 1 % is 3x the mean offset a 6 ms run shows). The CSV samples a subset of
    // the steps the summary's statistics see, so its window p-p lies within the summary's and
    // is most of it (the sampled 20 kHz resolves the 4 kHz line that dominates).
    let f = index(&header, "contact_force [N]");
    let in_window: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] >= w0 && r[0] < w1)
        .map(|r| r[f])
        .collect();
    assert!(
        in_window.len() > 10,
        "{} rows in the window",
        in_window.len()
    );
    let mean = in_window.iter().sum::<f64>() / in_window.len() as f64;
    let cf = &s["wheels"][0]["contact_force"];
    let (s_mean, s_pp) = (
        cf["mean"].as_f64().unwrap(),
        cf["peak_to_peak"].as_f64().unwrap(),
    );
    assert!(
        (mean - LOAD).abs() < 0.01 * LOAD,
        "window mean of the contact force {mean} N, static load {LOAD} N"
    );
    assert!(
        (s_mean - LOAD).abs() < 0.01 * LOAD,
        "summary mean {s_mean} N, static load {LOAD} N"
    );
    let (lo, hi) = in_window
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let pp = hi - lo;
    assert!(
        pp <= s_pp * (1.0 + 1e-12) && pp >= 0.7 * s_pp,
        "CSV window p-p {pp} N against the summary's {s_pp} N"
    );
    assert!(s_pp > 0.0 && s_pp < 0.2 * LOAD, "summary p-p {s_pp} N");
    let p = index(&header, "peak_pressure [Pa]");
    let csv_max = rows
        .iter()
        .filter(|r| r[0] >= w0 && r[0] < w1)
        .map(|r| r[p])
        .fold(0.0, f64::max);
    assert!(csv_max > 0.0, "no CSV row in the window [{w0}, {w1}) s");
    check_patch_summary(&s, 0, csv_max);

    // The independent MCAP reader decodes the new ContactState fields and finds them equal to
    // the CSV columns at every contact sample.
    let rep = check_mcap(&dir);
    let contacts = rep["counts"]["/railvib/contact"].as_u64().unwrap();
    assert!(contacts > 10, "{rep}");
    assert_eq!(rep["contact_rows_matched"].as_u64(), Some(contacts));
    assert_eq!(
        rep["contact_geometry_rows_checked"].as_u64(),
        Some(contacts)
    );
}

/// Polar moment of inertia [kg m²] of the smoke config's wheel (disc of rim, web and hub
/// annuli, each of its thickness) and rigid axle (½ m r²), from the launch config.
fn wheel_polar_inertia(cfg: &Path) -> (f64, f64) {
    let t: toml::Table = std::fs::read_to_string(cfg).unwrap().parse().unwrap();
    let f = |v: &toml::Value, k: &str| v[k].as_float().unwrap_or_else(|| panic!("{k}"));
    let rho = f(&t["track"]["rail"], "density");
    let w = &t["track"]["plane"]["wheel"];
    let (r, rim_in) = (f(w, "radius"), f(w, "radius") - f(w, "rim_depth"));
    let (hub, axle) = (f(w, "hub_radius"), f(w, "axle_radius"));
    let annulus =
        |r1: f64, r0: f64, b: f64| 0.5 * rho * b * std::f64::consts::PI * (r1.powi(4) - r0.powi(4));
    let disc = annulus(r, rim_in, f(w, "rim_thickness"))
        + annulus(rim_in, hub, f(w, "web_thickness"))
        + annulus(hub, axle, f(w, "hub_thickness"));
    (disc + 0.5 * f(w, "axle_mass") * axle * axle, r)
}

#[test]
fn an_accelerating_free_wheel_pushes_the_rail_forward_with_the_friction_its_spin_needs() {
    let dir = common::temp_dir("contact-free");
    let cfg = config("plane_smoke_single.toml");
    // 0 → 0.2 m/s in 1.9 ms (105 m/s²), then 0.1 ms at 0.2 m/s; every step in the CSV.
    let speed = 0.2;
    common::run_ok(
        &[
            cfg.to_str().unwrap(),
            "--no-ros",
            "--set",
            "output.plots=false",
            "--set",
            PEER_TIMEOUT,
            "--set",
            "track.plane.wheel.rolling=\"free\"",
            "--set",
            "motion.profile=\"study\"",
            "--set",
            &format!("motion.speed={speed}"),
            "--set",
            "motion.ramp_time=0.0019",
            "--set",
            "output.timeseries_rate=1e9",
        ],
        &dir,
    );
    let (header, rows) = read_csv(&dir.join("timeseries.csv"));
    let dt = summary(&dir)["time_step"].as_f64().unwrap();
    let steps = summary(&dir)["steps"].as_u64().unwrap() as usize;
    assert_eq!(rows.len(), steps, "one row per step");
    let (n, t) = (
        index(&header, "contact_force [N]"),
        index(&header, "tangential_force [N]"),
    );
    for r in &rows {
        assert!(
            r[t].abs() <= MU * r[n] * (1.0 + 1e-12),
            "t = {} s: {} N",
            r[0],
            r[t]
        );
    }
    // The contact forces are loads of their step: the impulse is Σ F_n Δt.
    let impulse: f64 = rows.iter().map(|r| r[t] * dt).sum();
    let (inertia, radius) = wheel_polar_inertia(&cfg);
    let expect = inertia * speed / (radius * radius);
    let (_, mean, max) = stats(&rows.iter().map(|r| r[t]).collect::<Vec<_>>());
    eprintln!(
        "free wheel: I = {inertia:.2} kg m², friction impulse on the rail {impulse:.3} N s, \
         I v/R² = {expect:.3} N s; tangential force mean {mean:.0} N, max {max:.0} N"
    );
    assert!(
        (impulse - expect).abs() <= 0.05 * expect,
        "friction impulse on the rail {impulse} N s, the wheel's spin needs {expect} N s"
    );
}

#[test]
fn the_plane_bogie_smoke_case_has_the_columns_of_both_wheels() {
    let dir = run_smoke("plane_smoke_bogie.toml", "contact-bogie");
    let (header, rows) = read_csv(&dir.join("timeseries.csv"));
    let mut expect = vec!["time [s]".to_string()];
    for l in ["front", "back"] {
        for stem in [
            "wheel_x [m]",
            "contact_force [N]",
            "wheel_z [m]",
            "rail_z [m]",
            "rail_acceleration [m/s^2]",
            "in_contact [-]",
        ] {
            expect.push(format!("{l}_{stem}"));
        }
    }
    for l in ["front", "back"] {
        for stem in [
            "contact_length [m]",
            "peak_pressure [Pa]",
            "tangential_force [N]",
        ] {
            expect.push(format!("{l}_{stem}"));
        }
    }
    assert_eq!(header, expect);
    let s = summary(&dir);
    for (w, l) in ["front", "back"].iter().enumerate() {
        assert!(check_plane_wheel(&header, &rows, l) > 10);
        assert!(
            s["wheels"][w]["contact_patch"]["peak_pressure"]["max"]
                .as_f64()
                .unwrap()
                > 0.0
        );
    }
    let rep = check_mcap(&dir);
    let contacts = rep["counts"]["/railvib/contact"].as_u64().unwrap();
    assert_eq!(
        rep["contact_geometry_rows_checked"].as_u64(),
        Some(contacts)
    );
}

#[test]
fn a_beam_run_keeps_its_columns_and_publishes_nan_geometry() {
    let dir = common::temp_dir("contact-beam");
    let args = [common::SHORT, &["--no-ros", "--set", PEER_TIMEOUT]].concat();
    common::run_ok(&args, &dir);
    let (header, rows) = read_csv(&dir.join("timeseries.csv"));
    assert_eq!(
        header,
        [
            "time [s]",
            "wheel_x [m]",
            "contact_force [N]",
            "wheel_z [m]",
            "rail_z [m]",
            "rail_acceleration [m/s^2]",
            "in_contact [-]",
        ],
        "the beam track's timeseries.csv gained or lost columns"
    );
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let s = summary(&dir);
    assert!(
        s["wheels"][0].get("contact_patch").is_none(),
        "a beam summary has no contact patch: {}",
        s["wheels"][0]
    );
    // check_mcap.py insists on NaN in the three fields when the CSV has no geometry columns.
    let rep = check_mcap(&dir);
    assert_eq!(rep["contact_geometry_rows_checked"].as_u64(), Some(0));
    assert!(rep["contact_rows_matched"].as_u64().unwrap() > 10);
    check_mcap_rejects_altered_copies(&dir);
}

/// The negative controls of tools/check_mcap.py: copies of the good run folder `good`, each
/// altered in one way, must fail, and say why.
fn check_mcap_rejects_altered_copies(good: &Path) {
    let copy = |tag: &str| {
        let d = common::temp_dir(tag);
        for e in std::fs::read_dir(good).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                std::fs::copy(&p, d.join(p.file_name().unwrap())).unwrap();
            }
        }
        d
    };
    let fails = |d: &Path, why: &str| {
        let o = common::python_run("check_mcap.py", d, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success(),
            "check_mcap.py passed an altered folder ({why})"
        );
        err.to_string()
    };
    // A contact force of the CSV changed in its 7th digit, on the first row of contact data:
    // the MCAP's message of that step no longer matches.
    let d = copy("mcap-neg-csv");
    let ts = std::fs::read_to_string(d.join("timeseries.csv")).unwrap();
    let mut lines: Vec<String> = ts.lines().map(str::to_string).collect();
    let row = lines
        .iter()
        .position(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .expect("a data row");
    let mut cells: Vec<String> = lines[row].split(',').map(str::to_string).collect();
    let f: f64 = cells[2].parse().unwrap();
    cells[2] = format!("{:.9e}", f * (1.0 + 1e-6));
    lines[row] = cells.join(",");
    std::fs::write(d.join("timeseries.csv"), lines.join("\n") + "\n").unwrap();
    let err = fails(&d, "a contact force changed");
    assert!(err.contains("contact_force"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
    // The folder's config.toml no longer the one stored in the log.
    let d = copy("mcap-neg-config");
    let mut cfg = std::fs::read_to_string(d.join("config.toml")).unwrap();
    cfg.push_str("# edited\n");
    std::fs::write(d.join("config.toml"), cfg).unwrap();
    let err = fails(&d, "config.toml edited");
    assert!(err.contains("config.toml differs"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
    // Bytes of the log itself overwritten in the middle (a compressed chunk).
    let d = copy("mcap-neg-bytes");
    let mut log = std::fs::read(d.join("telemetry.mcap")).unwrap();
    let mid = log.len() / 2;
    for b in &mut log[mid..mid + 64] {
        *b ^= 0x5a;
    }
    std::fs::write(d.join("telemetry.mcap"), log).unwrap();
    fails(&d, "telemetry.mcap corrupted");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_track_node_reports_nan_geometry_on_the_beam_track() {
    let cfg = common::case(&[
        "motion.profile=\"constant\"",
        "motion.end_time=1e-4",
        "output.plots=false",
    ]);
    let p = railvib::run::Prepared::new(&cfg).expect("prepares");
    let t = p.track();
    assert!(!t.has_contact_geometry());
    assert!(t.contact_length(0).is_nan());
    assert!(t.peak_pressure(0).is_nan());
    assert!(t.tangential_force(0).is_nan());
}
