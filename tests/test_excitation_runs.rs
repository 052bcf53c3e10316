//! Excitation end to end through `railvib run`: the same irregularity in one process and in
//! two gives the same bytes; the plane track sees it too; the run folder holds the
//! irregularity column, `roughness.csv`, the impact figures and the plots.

mod common;

use std::path::Path;

/// Writes `base` (a launch config) with `entries` appended into `dir/name.toml`.
fn config_with(base: &str, entries: &str, dir: &Path, name: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("launch_configs")
            .join(base),
    )
    .unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, format!("{text}\n{entries}")).unwrap();
    p
}

/// The CSV's header and rows.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

/// On the short case's path, x = 23.8 … 24.01 m.
const WELD_X: f64 = 23.9;
const WELD_H: f64 = 1.0e-4;
const WELD_L: f64 = 0.05;

fn weld() -> String {
    format!(
        "[[excitation]]\nkind = \"weld\"\nposition = {WELD_X}\nheight = {WELD_H:e}\nlength = {WELD_L}\n"
    )
}

#[test]
fn a_weld_gives_the_same_bytes_in_one_process_and_in_two() {
    let dir = common::temp_dir("excitation-processes");
    let cfg = config_with("beam_single_21.toml", &weld(), &dir, "beam_weld_short");
    let mut outs = Vec::new();
    for transport in ["in_process", "processes"] {
        let out = dir.join(transport);
        let mut args: Vec<&str> = vec![cfg.to_str().unwrap()];
        args.extend_from_slice(common::SHORT);
        let t = format!("coupling.transport=\"{transport}\"");
        args.extend_from_slice(&["--set", &t, "--no-ros"]);
        common::run_ok(&args, &out);
        outs.push(out);
    }
    for f in ["timeseries.csv", "spectrum.csv"] {
        let a = std::fs::read(outs[0].join(f)).unwrap();
        let b = std::fs::read(outs[1].join(f)).unwrap();
        assert!(a == b, "{f} differs between one process and two");
    }
    // The column is the weld's cosine under the wheel, at the recorded positions.
    let (h, rows) = csv(&outs[0].join("timeseries.csv"));
    let (cx, cr) = (column(&h, "wheel_x [m]"), column(&h, "irregularity [m]"));
    let mut seen = 0;
    for r in &rows {
        let u = r[cx] - WELD_X;
        let exact = if u.abs() < 0.5 * WELD_L {
            0.5 * WELD_H * (1.0 + (2.0 * std::f64::consts::PI * u / WELD_L).cos())
        } else {
            0.0
        };
        assert!(
            (r[cr] - exact).abs() < 1e-3 * WELD_H,
            "x = {}: irregularity {} against the weld's {exact}",
            r[cx],
            r[cr]
        );
        if exact > 0.5 * WELD_H {
            seen += 1;
        }
    }
    assert!(
        seen > 10,
        "the wheel crossed the weld's crest in {seen} rows"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(outs[1].join("summary.json")).unwrap())
            .unwrap();
    let w = &s["wheels"][0];
    let feature = &w["impacts"]["features"][0];
    assert_eq!(feature["kind"], "weld");
    assert!((feature["position"].as_f64().unwrap() - WELD_X).abs() < 1e-12);
    // A 0.1 mm weld raises the force well above the static load as the wheel climbs it.
    let peak = feature["peak_force"].as_f64().unwrap();
    assert!(peak > 1.02e5, "peak over the weld {peak} N");
    assert!(!w["band_levels"]["contact_force"]
        .as_array()
        .unwrap()
        .is_empty());
}

#[test]
fn the_plane_track_rolls_over_a_weld() {
    let dir = common::temp_dir("excitation-plane");
    // The smoke case rolls 42 mm from x = 7.0 m in 2 ms; a 20 µm weld 14 mm long at 7.02 m.
    let (x, h, l) = (7.02, 2.0e-5, 0.014);
    let entry =
        format!("[[excitation]]\nkind = \"weld\"\nposition = {x}\nheight = {h:e}\nlength = {l}\n");
    let cfg = config_with("plane_smoke_single.toml", &entry, &dir, "plane_weld_smoke");
    let smooth = dir.join("smooth");
    let welded = dir.join("weld");
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs/plane_smoke_single.toml");
    let quick = [
        "--set",
        "output.plots=false",
        "--set",
        "coupling.transport=\"in_process\"",
        "--no-ros",
    ];
    let mut a: Vec<&str> = vec![base.to_str().unwrap()];
    a.extend_from_slice(&quick);
    common::run_ok(&a, &smooth);
    let mut b: Vec<&str> = vec![cfg.to_str().unwrap()];
    b.extend_from_slice(&quick);
    common::run_ok(&b, &welded);
    let (hs, rs) = csv(&smooth.join("timeseries.csv"));
    let (hw, rw) = csv(&welded.join("timeseries.csv"));
    assert!(!hs.iter().any(|c| c.contains("irregularity")));
    let (cx, cr, cf) = (
        column(&hw, "wheel_x [m]"),
        column(&hw, "irregularity [m]"),
        column(&hw, "contact_force [N]"),
    );
    let cfs = column(&hs, "contact_force [N]");
    let (mut over, mut diff) = (0, 0.0f64);
    for (w, s) in rw.iter().zip(&rs) {
        let u = w[cx] - x;
        let exact = if u.abs() < 0.5 * l {
            0.5 * h * (1.0 + (2.0 * std::f64::consts::PI * u / l).cos())
        } else {
            0.0
        };
        assert!(
            (w[cr] - exact).abs() < 1e-3 * h,
            "x = {}: {} against {exact}",
            w[cx],
            w[cr]
        );
        if exact > 0.0 {
            over += 1;
            diff = diff.max(w[cf] - s[cfs]);
        }
    }
    assert!(over > 5, "{over} rows over the weld");
    // The wheel climbs 20 µm in 0.33 ms: the contact force rises above the smooth run's.
    assert!(
        diff > 1.0e3,
        "force over the weld at most {diff} N above the smooth run"
    );
}

#[test]
fn a_roughness_run_writes_its_spectrum_band_levels_and_plots() {
    let dir = common::temp_dir("excitation-roughness");
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs/beam_roughness_21.toml");
    let out = dir.join("run");
    common::run_ok(
        &[
            cfg.to_str().unwrap(),
            "--set",
            "motion.profile=\"constant\"",
            "--set",
            "motion.end_time=0.02",
            "--set",
            "coupling.transport=\"in_process\"",
            "--no-ros",
        ],
        &out,
    );
    let (h, rows) = csv(&out.join("roughness.csv"));
    assert_eq!(h[0], "entry");
    let (cl, ci, cs, cn) = (
        column(&h, "wavelength [m]"),
        column(&h, "input_level [dB re 1um]"),
        column(&h, "synthesised_level [dB re 1um]"),
        column(&h, "wavelengths_on_period [-]"),
    );
    assert_eq!(
        rows.len(),
        railvib::config::excitation::ISO_3095_LIMIT.len()
    );
    let mut checked = 0;
    for r in &rows {
        // Bands of 10 wavelengths or more on the 0.42 m path, above the 8.75 mm cut-off.
        if r[cn] >= 10.0 && r[cl] / 10f64.powf(0.05) >= 8.75e-3 {
            assert!(
                (r[cs] - r[ci]).abs() < 0.5,
                "band {} m: synthesised {} dB, input {} dB",
                r[cl],
                r[cs],
                r[ci]
            );
            checked += 1;
        }
    }
    assert!(checked >= 4, "only {checked} bands checked");
    for png in ["excitation.png", "band_levels.png"] {
        assert!(common::is_png(&out.join(png)), "{png}");
    }
    let (ht, _) = csv(&out.join("timeseries.csv"));
    assert_eq!(ht.last().unwrap(), "irregularity [m]");
}
