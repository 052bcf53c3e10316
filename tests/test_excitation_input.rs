//! `[[excitation]]`: bad entries give one clear error naming the entry (index and kind), the
//! field and the allowed range; valid entries of every kind load and round-trip through
//! `to_toml`; random roughness synthesised on the rail has the one-third-octave levels of its
//! spectrum (measured here with an independent DFT on an independent grid); wheel flats have
//! the depth and the rigid-wheel trajectory their geometry gives.

use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use railvib::config::excitation::{Excitation, ISO_3095_LIMIT, THIRD_OCTAVE};
use railvib::config::{RunConfig, DEFAULT_CONFIG_TOML};
use railvib::contact::Surface;
use rustfft::{num_complex::Complex, FftPlanner};

const ORIGIN: &str = "<test_excitation_input>";

/// The default case with `extra` (`[[excitation]]` tables) appended.
fn with(extra: &str) -> String {
    format!("{DEFAULT_CONFIG_TOML}\n{extra}\n")
}

fn load(extra: &str) -> RunConfig {
    RunConfig::from_toml_with_overrides(&with(extra), ORIGIN, &[])
        .unwrap_or_else(|e| panic!("{extra}\nwas refused: {e}"))
}

fn err(extra: &str) -> String {
    match RunConfig::from_toml_with_overrides(&with(extra), ORIGIN, &[]) {
        Ok(_) => panic!("{extra}\nwas accepted"),
        Err(e) => e.to_string(),
    }
}

fn assert_names(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} does not mention {p:?}");
    }
}

/// A temporary file with a name unique to this process and call; removed on drop.
struct TempFile(PathBuf);

impl TempFile {
    fn new(tag: &str, text: &str) -> Self {
        static N: AtomicUsize = AtomicUsize::new(0);
        let n = N.fetch_add(1, Ordering::SeqCst);
        let p = std::env::temp_dir().join(format!(
            "railvib_test_excitation_input_{}_{n}_{tag}.csv",
            std::process::id()
        ));
        std::fs::write(&p, text).unwrap();
        Self(p)
    }
    /// The path as a TOML string (absolute).
    fn toml(&self) -> String {
        let s = self.0.display().to_string();
        assert!(self.0.is_absolute(), "{s} is not absolute");
        format!("{s:?}")
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

// ---------------------------------------------------------------------------------------------
// 1. Bad input, valid input, round trip
// ---------------------------------------------------------------------------------------------

#[test]
fn non_positive_lengths_are_errors_naming_entry_field_and_range() {
    for (kind, body) in [
        ("weld", "position = 23.0\nheight = 1e-3\nlength = 0.0"),
        ("weld", "position = 23.0\nheight = 1e-3\nlength = -0.1"),
        (
            "dipped_joint",
            "position = 23.0\nangle = 0.01\nlength = -0.2",
        ),
        (
            "dipped_joint",
            "position = 23.0\nangle = 0.01\nlength = 0.0",
        ),
        ("wheel_flat", "length = 0.0\ndepth = 1e-4"),
        ("wheel_flat", "length = -0.05\ndepth = 1e-4"),
    ] {
        let m = err(&format!("[[excitation]]\nkind = \"{kind}\"\n{body}"));
        assert_names(
            &m,
            &[
                &format!("excitation[0] ({kind}).length"),
                // The allowed range starts at two elements of the contact mesh (2 · 4.375 mm).
                "[8.75e-3, ",
                "two elements",
            ],
        );
    }
    // The index is the entry's: a bad second entry is excitation[1].
    let m = err(
        "[[excitation]]\nkind = \"weld\"\nposition = 23.0\nheight = 1e-3\nlength = 0.1\n\
                 [[excitation]]\nkind = \"weld\"\nposition = 23.5\nheight = 1e-3\nlength = -1.0",
    );
    assert_names(
        &m,
        &["excitation[1] (weld).length", "= -1", "[8.75e-3, 5] m"],
    );
}

#[test]
fn bad_wheel_flat_depths_are_errors() {
    // Rounded: 0 < d < L/2 (and < R, which L ≤ R already implies).
    for depth in ["0.03", "0.5", "0.0", "-1e-4"] {
        let m = err(&format!(
            "[[excitation]]\nkind = \"wheel_flat\"\nshape = \"rounded\"\nlength = 0.05\ndepth = {depth}"
        ));
        assert_names(
            &m,
            &[
                "excitation[0] (wheel_flat).depth",
                "(0, 0.025) m",
                "half the length",
                "wheel radius",
            ],
        );
    }
    // A rounded flat needs a depth.
    let m = err("[[excitation]]\nkind = \"wheel_flat\"\nlength = 0.05");
    assert_names(&m, &["excitation[0] (wheel_flat).depth", "rounded"]);
    // New: the depth follows from L and R = 0.46 m: 0.46 − √(0.46² − 0.025²) = 6.7985e-4 m.
    let m =
        err("[[excitation]]\nkind = \"wheel_flat\"\nshape = \"new\"\nlength = 0.05\ndepth = 1e-3");
    assert_names(
        &m,
        &[
            "excitation[0] (wheel_flat).depth",
            "6.7985e-4 m ± 1 %",
            "R − √(R² − L²/4)",
        ],
    );
    // A flat longer than the wheel radius.
    let m = err("[[excitation]]\nkind = \"wheel_flat\"\nlength = 0.5\ndepth = 1e-3");
    assert_names(&m, &["excitation[0] (wheel_flat).length", "0.46] m"]);
}

#[test]
fn wavelengths_outside_two_elements_and_the_track_are_errors() {
    // Two elements: 8.75e-3 m; the track: 48.3 m.
    for wl in ["8.7e-3", "1e-3", "50.0", "0.0"] {
        let m = err(&format!(
            "[[excitation]]\nkind = \"harmonic\"\namplitude = 1e-5\nwavelength = {wl}"
        ));
        assert_names(
            &m,
            &[
                "excitation[0] (harmonic).wavelength",
                "[8.75e-3, 48.",
                "two elements",
            ],
        );
    }
    // Roughness limits likewise.
    let m = err("[[excitation]]\nkind = \"roughness\"\nmin_wavelength = 5e-3");
    assert_names(
        &m,
        &["excitation[0] (roughness).min_wavelength", "[8.75e-3, 48."],
    );
    let m = err("[[excitation]]\nkind = \"roughness\"\nmax_wavelength = 60.0");
    assert_names(
        &m,
        &["excitation[0] (roughness).max_wavelength", "[8.75e-3, 48."],
    );
    // A wheel's harmonic must be a whole fraction of the circumference.
    let m = err(
        "[[excitation]]\nkind = \"harmonic\"\non = \"wheel\"\namplitude = 1e-5\nwavelength = 0.1",
    );
    assert_names(&m, &["excitation[0] (harmonic).wavelength", "2πR/n"]);
}

#[test]
fn bad_band_tables_are_errors() {
    // 0.08 m is missing between 0.1 and 0.063.
    let m = err(
        "[[excitation]]\nkind = \"roughness\"\nspectrum = \"table\"\n\
                 bands = [[0.1, 5.0], [0.063, 1.0]]",
    );
    assert_names(
        &m,
        &[
            "excitation[0] (roughness).bands",
            "0.1 and 0.063",
            "1.259",
            "missing",
        ],
    );
    // Not monotonic.
    let m = err(
        "[[excitation]]\nkind = \"roughness\"\nspectrum = \"table\"\n\
                 bands = [[0.1, 5.0], [0.08, 3.0], [0.1, 4.0]]",
    );
    assert_names(
        &m,
        &["excitation[0] (roughness).bands", "strictly monotonic"],
    );
    // A CSV table with a NaN.
    let f = TempFile::new(
        "nan_table",
        "wavelength,level\n0.1,5.0\nNaN,3.0\n0.063,1.0\n",
    );
    let m = err(&format!(
        "[[excitation]]\nkind = \"roughness\"\nspectrum = \"table\"\nfile = {}",
        f.toml()
    ));
    assert_names(
        &m,
        &[
            "excitation[0] (roughness).file",
            "line 3",
            "not a finite number",
        ],
    );
    // A profile CSV with x not increasing.
    let f = TempFile::new(
        "unsorted_profile",
        "x,z\n20.0,0.0\n23.0,1e-6\n22.0,0.0\n30.0,0.0\n",
    );
    let m = err(&format!(
        "[[excitation]]\nkind = \"roughness\"\nspectrum = \"profile\"\nfile = {}",
        f.toml()
    ));
    assert_names(
        &m,
        &[
            "excitation[0] (roughness).file",
            "strictly increasing x",
            "x = 23 is followed by 22",
        ],
    );
    // A profile that does not cover the path [21.7, 25.9] m.
    let f = TempFile::new("short_profile", "x,z\n22.0,0.0\n30.0,0.0\n");
    let m = err(&format!(
        "[[excitation]]\nkind = \"roughness\"\nspectrum = \"profile\"\nfile = {}",
        f.toml()
    ));
    assert_names(
        &m,
        &["excitation[0] (roughness).file", "[21.7000, 25.9000] m"],
    );
}

#[test]
fn features_off_the_path_and_on_the_wrong_surface_are_errors() {
    // The default path is x = 21.7 … 25.9 m.
    let m = err("[[excitation]]\nkind = \"weld\"\nposition = 5.0\nheight = 1e-3\nlength = 0.1");
    assert_names(
        &m,
        &[
            "excitation[0] (weld).position",
            "= 5",
            "[21.7000, 25.9000] m",
        ],
    );
    let m =
        err("[[excitation]]\nkind = \"dipped_joint\"\nposition = 5.0\nangle = 0.01\nlength = 1.0");
    assert_names(
        &m,
        &[
            "excitation[0] (dipped_joint).position",
            "= 5",
            "[21.7000, 25.9000] m",
        ],
    );
    // A single wheel has no "back".
    let m =
        err("[[excitation]]\nkind = \"wheel_flat\"\non = \"back\"\nlength = 0.05\ndepth = 1e-4");
    assert_names(
        &m,
        &["excitation[0] (wheel_flat).on", "\"back\"", "\"wheel\""],
    );
    // A flat is on a wheel.
    let m =
        err("[[excitation]]\nkind = \"wheel_flat\"\non = \"rail\"\nlength = 0.05\ndepth = 1e-4");
    assert_names(
        &m,
        &["excitation[0] (wheel_flat).on", "a flat is on a wheel"],
    );
    // A joint is on the rail.
    let m = err(
        "[[excitation]]\nkind = \"dipped_joint\"\non = \"wheel\"\nposition = 23.0\n\
                 angle = 0.01\nlength = 1.0",
    );
    assert_names(
        &m,
        &["excitation[0] (dipped_joint).on", "feature of the rail"],
    );
}

#[test]
fn unknown_keys_and_zero_amplitude_are_errors() {
    let m = err(
        "[[excitation]]\nkind = \"weld\"\nposition = 23.0\nhieght = 1e-3\nheight = 1e-3\n\
                 length = 0.1",
    );
    assert_names(&m, &["hieght", "unknown field"]);
    let m = err("[[excitation]]\nkind = \"ripple\"\namplitude = 1e-5");
    assert_names(&m, &["ripple"]);
    let m = err("[[excitation]]\nkind = \"harmonic\"\namplitude = 0.0\nwavelength = 0.05");
    assert_names(
        &m,
        &["excitation[0] (harmonic).amplitude", "= 0", "(0, 0.01] m"],
    );
}

/// One valid entry of every kind (and of every roughness source).
fn valid_entries(table: &TempFile, profile: &TempFile) -> String {
    let c = 2.0 * PI * 0.46;
    format!(
        "[[excitation]]\nkind = \"harmonic\"\namplitude = 1e-5\nwavelength = 0.05\nphase = 0.3\n\
         start = 22.0\nend = 25.0\n\
         [[excitation]]\nkind = \"harmonic\"\non = \"wheel\"\namplitude = 2e-6\nwavelength = {}\n\
         [[excitation]]\nkind = \"roughness\"\nseed = 7\nlevel_offset = -3.0\ncontact_filter = true\n\
         [[excitation]]\nkind = \"roughness\"\nspectrum = \"table\"\n\
         bands = [[0.1, 5.0], [0.08, 3.0], [0.063, 1.0]]\n\
         [[excitation]]\nkind = \"roughness\"\non = \"wheel\"\nspectrum = \"table\"\nfile = {}\n\
         [[excitation]]\nkind = \"roughness\"\nspectrum = \"profile\"\nfile = {}\n\
         [[excitation]]\nkind = \"wheel_flat\"\nlength = 0.05\ndepth = 1e-4\n\
         [[excitation]]\nkind = \"wheel_flat\"\nshape = \"new\"\nlength = 0.04\nmethod = \"profile\"\n\
         angle = 1.0\nwheel_radius = 0.46\n\
         [[excitation]]\nkind = \"dipped_joint\"\nposition = 23.0\nangle = 0.01\nlength = 1.0\n\
         [[excitation]]\nkind = \"weld\"\nposition = 24.0\nheight = -5e-4\nlength = 0.2\n",
        c / 20.0,
        table.toml(),
        profile.toml()
    )
}

fn valid_files() -> (TempFile, TempFile) {
    let table = TempFile::new(
        "valid_table",
        "wavelength,level\n# [m], [dB re 1 um]\n0.063,1.0\n\n0.05,-1.0 # a comment\n0.04;-3.0\n",
    );
    let profile = TempFile::new(
        "valid_profile",
        "x,z\n20.0,0.0\n23.0,1e-6\n24.0,-1e-6\n30.0,0.0\n",
    );
    (table, profile)
}

#[test]
fn a_valid_entry_of_each_kind_is_accepted_and_builds() {
    let (table, profile) = valid_files();
    let text = valid_entries(&table, &profile);
    // Each entry alone …
    for block in text
        .split("[[excitation]]")
        .filter(|b| !b.trim().is_empty())
    {
        let cfg = load(&format!("[[excitation]]{block}"));
        assert_eq!(cfg.excitation.len(), 1);
    }
    // … and all together, kinds in order, building one surface.
    let cfg = load(&text);
    let kinds: Vec<&str> = cfg.excitation.iter().map(Excitation::kind).collect();
    assert_eq!(
        kinds,
        [
            "harmonic",
            "harmonic",
            "roughness",
            "roughness",
            "roughness",
            "roughness",
            "wheel_flat",
            "wheel_flat",
            "dipped_joint",
            "weld"
        ]
    );
    let ctx = cfg.excitation_context();
    let starts: Vec<f64> = ctx.paths.iter().map(|p| p.0).collect();
    let (surface, reports) = Surface::build(&cfg.excitation, &ctx, &starts, 0.0).unwrap();
    assert!(!surface.is_smooth());
    assert!(surface.rail().is_some() && surface.wheel(0).is_some());
    assert_eq!(
        reports.iter().map(|r| r.entry).collect::<Vec<_>>(),
        [2, 3, 5, 4]
    );
    // The weld's crest (−0.5 mm at x = 24) dominates the rail there; heights are finite.
    for k in 0..=4200 {
        let x = 21.7 + k as f64 * 1e-3;
        assert!(surface.height(0, x).is_finite());
    }
}

#[test]
fn a_header_after_a_leading_comment_is_skipped() {
    // `file`'s doc: "A header line is skipped; `#` starts a comment." A table whose header
    // follows a comment line (or a blank line) must read like one whose header comes first.
    let f = TempFile::new(
        "comment_then_header",
        "# wavelength [m], level [dB re 1 um]\nwavelength,level\n0.063,1.0\n0.05,-1.0\n",
    );
    let cfg = RunConfig::from_toml_with_overrides(
        &with(&format!(
            "[[excitation]]\nkind = \"roughness\"\nspectrum = \"table\"\nfile = {}",
            f.toml()
        )),
        ORIGIN,
        &[],
    );
    if let Err(e) = cfg {
        panic!("a header after a comment line was refused: {e}");
    }
}

#[test]
fn to_toml_of_a_config_with_excitations_round_trips() {
    let (table, profile) = valid_files();
    let cfg = load(&valid_entries(&table, &profile));
    let text = cfg.to_toml();
    assert!(text.contains("[[excitation]]"), "{text}");
    let again = RunConfig::from_toml_with_overrides(&text, "<to_toml>", &[])
        .unwrap_or_else(|e| panic!("to_toml output was refused: {e}\n{text}"));
    assert_eq!(again, cfg);
    assert_eq!(again.to_toml(), text);
}

#[test]
fn a_relative_file_is_taken_from_the_config_files_folder() {
    let dir = std::env::temp_dir().join(format!(
        "railvib_test_excitation_input_{}_relative",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("bands.csv"), "0.1,5.0\n0.08,3.0\n").unwrap();
    let path = dir.join("case.toml");
    std::fs::write(
        &path,
        with("[[excitation]]\nkind = \"roughness\"\nspectrum = \"table\"\nfile = \"bands.csv\""),
    )
    .unwrap();
    let cfg = RunConfig::from_file_with_overrides(&path, &[]);
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = cfg.unwrap();
    let Excitation::Roughness(r) = &cfg.excitation[0] else {
        panic!("{:?}", cfg.excitation[0])
    };
    let f = r.file.as_ref().unwrap();
    assert!(
        f.is_absolute() && f.ends_with("bands.csv"),
        "{}",
        f.display()
    );
}

// ---------------------------------------------------------------------------------------------
// 2. Roughness synthesis
// ---------------------------------------------------------------------------------------------

/// Samples per period of the test's own grid: not the library's, and finer than 1e-4 m over
/// the 4.2 m path.
const N: usize = (1 << 16) + 7;

/// The default case with one roughness entry on the rail; `extra` adds keys to it.
fn rough(extra: &str) -> (Vec<f64>, f64) {
    let (z, period, _) = rough_report(extra);
    (z, period)
}

fn rough_report(
    extra: &str,
) -> (
    Vec<f64>,
    f64,
    railvib::contact::irregularity::RoughnessReport,
) {
    let cfg = load(&format!("[[excitation]]\nkind = \"roughness\"\n{extra}"));
    let ctx = cfg.excitation_context();
    let starts: Vec<f64> = ctx.paths.iter().map(|p| p.0).collect();
    let (surface, reports) = Surface::build(&cfg.excitation, &ctx, &starts, 0.0).unwrap();
    let (p0, p1) = ctx
        .paths
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(q0, q1)| {
            (a.min(q0), b.max(q1))
        });
    assert!(
        (p0 - 21.7).abs() < 1e-9 && (p1 - 25.9).abs() < 1e-9,
        "path {p0} … {p1}"
    );
    let period = p1 - p0;
    assert!(period / N as f64 <= 1e-4);
    assert_eq!(reports.len(), 1);
    assert!((reports[0].period - period).abs() < 1e-9 * period);
    let z: Vec<f64> = (0..N)
        .map(|k| surface.height(0, p0 + k as f64 * period / N as f64))
        .collect();
    (z, period, reports.into_iter().next().unwrap())
}

/// Band edges (lower, upper) of the ISO table: geometric means of neighbouring centres, half
/// a band beyond the ends.
fn iso_edges() -> Vec<(f64, f64)> {
    let t = &ISO_3095_LIMIT;
    let half = THIRD_OCTAVE.sqrt();
    (0..t.len())
        .map(|b| {
            let upper = if b == 0 {
                t[0].0 * half
            } else {
                (t[b - 1].0 * t[b].0).sqrt()
            };
            let lower = if b + 1 == t.len() {
                t[b].0 / half
            } else {
                (t[b].0 * t[b + 1].0).sqrt()
            };
            (lower, upper)
        })
        .collect()
}

/// Power per DFT bin q = 1 … N/2 (a_q²/2, a_q the amplitude of bin q) of one period.
fn bin_powers(z: &[f64]) -> Vec<f64> {
    let n = z.len();
    let mut buf: Vec<Complex<f64>> = z.iter().map(|&v| Complex::new(v, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let mut p = vec![0.0; n / 2 + 1];
    for q in 1..=(n - 1) / 2 {
        let a = 2.0 * buf[q].norm() / n as f64;
        p[q] = 0.5 * a * a;
    }
    p
}

/// Power in each band [m²].
fn band_powers(p: &[f64], period: f64, edges: &[(f64, f64)]) -> Vec<f64> {
    edges
        .iter()
        .map(|&(lo, hi)| {
            (1..p.len())
                .filter(|&q| {
                    let l = period / q as f64;
                    l >= lo && l < hi
                })
                .map(|q| p[q])
                .sum()
        })
        .collect()
}

fn db(power: f64) -> f64 {
    10.0 * (power / 1e-12).log10()
}

/// Bands checked: at least 10 wavelengths on the path and wholly inside the synthesised range
/// (default min_wavelength = max(lower edge of the 3.15 mm band, two elements = 8.75 mm);
/// max_wavelength = upper edge of the 400 mm band, below the 4.2 m path).
fn checked_bands(period: f64) -> Vec<usize> {
    let edges = iso_edges();
    let half = THIRD_OCTAVE.sqrt();
    let lo = (ISO_3095_LIMIT[21].0 / half).max(2.0 * 4.375e-3);
    let hi = (ISO_3095_LIMIT[0].0 * half).min(period);
    (0..ISO_3095_LIMIT.len())
        .filter(|&b| period / ISO_3095_LIMIT[b].0 >= 10.0 && edges[b].0 >= lo && edges[b].1 <= hi)
        .collect()
}

fn levels(z: &[f64], period: f64) -> Vec<f64> {
    band_powers(&bin_powers(z), period, &iso_edges())
        .into_iter()
        .map(db)
        .collect()
}

#[test]
fn iso3095_roughness_has_the_limit_spectrum_in_every_resolved_band() {
    let (z, period, report) = rough_report("");
    let bands = checked_bands(period);
    let l = levels(&z, period);
    // The library's own report (`roughness.csv`) says the same of the checked bands.
    assert_eq!(report.bands.len(), ISO_3095_LIMIT.len());
    for &b in &bands {
        let row = &report.bands[b];
        assert_eq!(row.wavelength, ISO_3095_LIMIT[b].0);
        assert_eq!(row.input, ISO_3095_LIMIT[b].1);
        assert!(row.components > 0 && (row.cycles - period / row.wavelength).abs() < 1e-9);
        assert!(
            (row.synthesised - l[b]).abs() <= 0.1 && row.filtered == row.synthesised,
            "band {} m: report {} dB, measured {} dB",
            row.wavelength,
            row.synthesised,
            l[b]
        );
    }
    println!(
        "not checked (partly or wholly below min_wavelength 8.75 mm): {:?}",
        (17..ISO_3095_LIMIT.len())
            .map(|b| (ISO_3095_LIMIT[b].0, (l[b] * 100.0).round() / 100.0))
            .collect::<Vec<_>>()
    );
    println!("band λ [m]   ISO [dB]   synthesised [dB]");
    for &b in &bands {
        println!(
            "{:9.5} {:9.2} {:12.3}",
            ISO_3095_LIMIT[b].0, ISO_3095_LIMIT[b].1, l[b]
        );
    }
    // 400 mm … 10 mm: the 8 mm band's lower edge (7.1 mm) is below two elements (8.75 mm).
    let centres: Vec<f64> = bands.iter().map(|&b| ISO_3095_LIMIT[b].0).collect();
    println!("checked bands: {centres:?}");
    assert_eq!(bands, (0..=16).collect::<Vec<_>>(), "{centres:?}");
    for &b in &bands {
        assert!(
            (l[b] - ISO_3095_LIMIT[b].1).abs() <= 0.5,
            "band {} m: {:.3} dB against ISO 3095's {} dB",
            ISO_3095_LIMIT[b].0,
            l[b],
            ISO_3095_LIMIT[b].1
        );
    }
    // Nothing is synthesised beyond the range: the bands below 7.1 mm are empty (the test
    // grid resolves them; only linear-interpolation images reach there, far below the input).
    for b in 18..ISO_3095_LIMIT.len() {
        assert!(
            l[b] < ISO_3095_LIMIT[b].1 - 20.0,
            "band {}: {} dB",
            ISO_3095_LIMIT[b].0,
            l[b]
        );
    }
}

#[test]
fn the_seed_fixes_the_profile_and_not_the_spectrum() {
    let (a, period) = rough("seed = 1");
    let (b, _) = rough("");
    let (c, _) = rough("seed = 2");
    assert!(
        a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
        "seed 1 (explicit and default) gave different samples"
    );
    let (again, _) = rough("seed = 2");
    assert!(c
        .iter()
        .zip(&again)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    let rms = (a.iter().map(|v| v * v).sum::<f64>() / a.len() as f64).sqrt();
    let diff =
        (a.iter().zip(&c).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
    // Independent phases: the difference has about √2 times the rms of either.
    assert!(
        diff > 0.5 * rms,
        "seeds 1 and 2: rms difference {diff:e} against rms {rms:e}"
    );
    let (la, lc) = (levels(&a, period), levels(&c, period));
    for b in checked_bands(period) {
        assert!(
            (la[b] - lc[b]).abs() <= 0.5 && (lc[b] - ISO_3095_LIMIT[b].1).abs() <= 0.5,
            "band {} m: seed 1 {:.3} dB, seed 2 {:.3} dB",
            ISO_3095_LIMIT[b].0,
            la[b],
            lc[b]
        );
    }
}

#[test]
fn level_offset_shifts_every_band() {
    let (a, period) = rough("");
    let (b, _) = rough("level_offset = -10.0");
    let (la, lb) = (levels(&a, period), levels(&b, period));
    for k in checked_bands(period) {
        assert!(
            (lb[k] - la[k] + 10.0).abs() <= 0.5
                && (lb[k] - ISO_3095_LIMIT[k].1 + 10.0).abs() <= 0.5,
            "band {} m: {:.3} dB with the offset, {:.3} dB without",
            ISO_3095_LIMIT[k].0,
            lb[k],
            la[k]
        );
    }
}

/// J₁(x) by its power series Σ (−1)^k (x/2)^{2k+1} / (k! (k+1)!) (accurate for the x < 10
/// used here).
fn j1_series(x: f64) -> f64 {
    let h = 0.5 * x;
    let mut term = h;
    let mut sum = term;
    for k in 1..60 {
        term *= -h * h / (k as f64 * (k + 1) as f64);
        sum += term;
        if term.abs() < 1e-18 * sum.abs() {
            break;
        }
    }
    sum
}

fn hertz_filter(lambda: f64, a: f64) -> f64 {
    let ka = 2.0 * PI * a / lambda;
    (2.0 * j1_series(ka) / ka).abs()
}

#[test]
fn the_contact_filter_lowers_the_short_wavelengths_by_the_hertzian_average() {
    // Own J₁ against tabulated values (Abramowitz & Stegun 9.1).
    assert!((j1_series(1.0) - 0.440_050_585_7).abs() < 1e-9);
    assert!((j1_series(3.831_705_970_2)).abs() < 1e-9);
    let a = 6.0e-3; // the default contact_half_length
    let (raw, period) = rough("");
    let (filt, _) = rough("contact_filter = true");
    let edges = iso_edges();
    let (pr, pf) = (bin_powers(&raw), bin_powers(&filt));
    let (br, bf) = (
        band_powers(&pr, period, &edges),
        band_powers(&pf, period, &edges),
    );
    println!("band λ [m]  measured [dB]  filter at centre [dB]  band-mean filter [dB]");
    let mut centre_checked = Vec::new();
    for b in checked_bands(period) {
        let (lo, hi) = edges[b];
        let measured = 10.0 * (bf[b] / br[b]).log10();
        let centre = 20.0 * hertz_filter(ISO_3095_LIMIT[b].0, a).log10();
        // Every sinusoid of a band has the same amplitude, so the band's power ratio is the
        // mean of the filter's square over the band's Fourier bins of the period.
        let qs: Vec<usize> = (1..pr.len())
            .filter(|&q| {
                let l = period / q as f64;
                l >= lo && l < hi
            })
            .collect();
        let mean = qs
            .iter()
            .map(|&q| hertz_filter(period / q as f64, a).powi(2))
            .sum::<f64>()
            / qs.len() as f64;
        let mean_db = 10.0 * mean.log10();
        println!(
            "{:9.5} {:12.3} {:18.3} {:20.3}",
            ISO_3095_LIMIT[b].0, measured, centre, mean_db
        );
        assert!(
            (measured - mean_db).abs() <= 0.1,
            "band {} m: filtered by {measured:.3} dB, the band mean of |2J1(ka)/ka|² is {mean_db:.3} dB",
            ISO_3095_LIMIT[b].0
        );
        // The band-centre value represents the band where the filter is smooth across it; the
        // 10 mm band holds the filter's first zero (ka = 3.83: λ = 9.84 mm for a = 6 mm), its
        // centre value (−37 dB) is no measure of the band's power (−25 dB), and it is checked
        // against the band mean only.
        if centre > -20.0 {
            centre_checked.push(ISO_3095_LIMIT[b].0);
            assert!(
                (measured - centre).abs() <= 1.0,
                "band {} m: filtered by {measured:.3} dB, |2J1(ka)/ka|² at the centre is {centre:.3} dB",
                ISO_3095_LIMIT[b].0
            );
        }
    }
    println!("bands checked against the filter at their centre: {centre_checked:?}");
    // The filter acts: 400 … 12.5 mm are checked at their centres (the 16 mm band lowered by
    // about 7 dB, the 12.5 mm band by about 13 dB), the 10 mm band by more than 15 dB.
    assert_eq!(centre_checked.len(), 16, "{centre_checked:?}");
    let b10 = ISO_3095_LIMIT.iter().position(|b| b.0 == 0.01).unwrap();
    assert!(10.0 * (bf[b10] / br[b10]).log10() < -15.0);
}

// ---------------------------------------------------------------------------------------------
// 3. Wheel flat geometry
// ---------------------------------------------------------------------------------------------

const R: f64 = 0.46;

/// The wheel's samples (spacing, heights over one circumference) for one flat entry.
fn flat(body: &str) -> (f64, Vec<f64>, railvib::contact::irregularity::Profile) {
    let cfg = load(&format!("[[excitation]]\nkind = \"wheel_flat\"\n{body}"));
    let ctx = cfg.excitation_context();
    assert_eq!(ctx.wheel_radius, R);
    let starts: Vec<f64> = ctx.paths.iter().map(|p| p.0).collect();
    let (surface, _) = Surface::build(&cfg.excitation, &ctx, &starts, 0.0).unwrap();
    assert!(surface.rail().is_none());
    let p = surface.wheel(0).expect("a wheel profile").clone();
    let c = 2.0 * PI * R;
    assert!((p.spacing() * p.samples().len() as f64 - c).abs() < 1e-9);
    // The surface is the profile at the rolled distance s = x − x(0).
    for k in 0..1000 {
        let s = k as f64 * c / 1000.0 + 1e-4;
        let h = surface.height(0, starts[0] + s);
        assert!(
            (h - p.at(s)).abs() <= 1e-12,
            "s = {s}: height {h:e}, profile {:e}",
            p.at(s)
        );
    }
    (p.spacing(), p.samples().to_vec(), p)
}

/// min over the test's own fine grid of the profile's `at`, and where.
fn min_at(p: &railvib::contact::irregularity::Profile) -> (f64, f64) {
    let c = 2.0 * PI * R;
    let n = 400_000;
    (0..n)
        .map(|k| {
            let s = k as f64 * c / n as f64;
            (p.at(s), s)
        })
        .fold((f64::INFINITY, 0.0), |m, v| if v.0 < m.0 { v } else { m })
}

/// The centre of the flat (arc from s = 0): angle π by default.
const CENTRE: f64 = PI * R;

#[test]
fn a_new_flat_has_the_chords_depth_and_a_trajectory_above_its_profile() {
    let l = 0.05;
    let depth = R - (R * R - 0.25 * l * l).sqrt(); // 6.7985e-4 m
    let (dx, prof, pp) = flat("shape = \"new\"\nlength = 0.05\nmethod = \"profile\"");
    let (dx2, traj, pt) = flat("shape = \"new\"\nlength = 0.05\nmethod = \"trajectory\"");
    assert_eq!(dx, dx2);
    let (pmin, at) = min_at(&pp);
    assert!(
        (pmin / -depth - 1.0).abs() < 0.01,
        "profile minimum {pmin:e} m, expected −{depth:e} m"
    );
    assert!(
        (at - CENTRE).abs() < 0.5 * l,
        "the minimum is at s = {at}, the flat at {CENTRE}"
    );
    // Nothing off the flat.
    for (k, &z) in prof.iter().enumerate() {
        if (k as f64 * dx - CENTRE).abs() > 0.5 * l + dx {
            assert_eq!(z, 0.0, "profile at s = {}", k as f64 * dx);
        }
    }
    // A rigid wheel's centre drops at most what the profile under it does: its height over a
    // flat rail is the highest of ρ(s′) cos((s′ − s)/R), which includes s′ = s. On the common
    // grid (and so, linear in between, everywhere) trajectory ≥ profile.
    for (k, (&t, &p)) in traj.iter().zip(&prof).enumerate() {
        assert!(
            t >= p - 1e-5 * depth,
            "s = {}: trajectory {t:e} below profile {p:e}",
            k as f64 * dx
        );
        assert!(t <= 0.0);
    }
    // At the flat's centre the wheel sits on the chord: the centre drops by the full depth.
    let (tmin, at) = min_at(&pt);
    assert!(
        (tmin / -depth - 1.0).abs() < 0.02,
        "trajectory minimum {tmin:e} m, expected −{depth:e} m"
    );
    assert!((at - CENTRE).abs() < 2.0 * dx);
    // Elsewhere it pivots on the nearer edge of the flat: z = R cos((L/2 − |u|)/R) − R for
    // |u| < L/2 from the centre; zero off the flat.
    let mut worst: f64 = 0.0;
    for (k, &t) in traj.iter().enumerate() {
        let u = k as f64 * dx - CENTRE;
        let expect = if u.abs() < 0.5 * l {
            R * ((0.5 * l - u.abs()) / R).cos() - R
        } else {
            0.0
        };
        worst = worst.max((t - expect).abs());
    }
    assert!(
        worst < 0.01 * depth,
        "trajectory off the pivot geometry by {worst:e} m"
    );
    // Smooth at the edges: it leaves zero with zero slope, so no step between neighbouring
    // samples exceeds the largest slope sin(L/2R) times the spacing (the profile's own edge
    // slope is the same, tan θe ≈ L/2R; both start continuously at 0).
    let max_step = (0.5 * l / R).sin() * dx * (1.0 + 1e-6) + 1e-15;
    for w in 0..traj.len() {
        let next = (w + 1) % traj.len();
        let step = (traj[next] - traj[w]).abs();
        assert!(
            step <= max_step,
            "trajectory step {step:e} at s = {} (limit {max_step:e})",
            w as f64 * dx
        );
    }
    let first_in = ((CENTRE - 0.5 * l) / dx).ceil() as usize;
    let u = first_in as f64 * dx - (CENTRE - 0.5 * l);
    assert!(
        traj[first_in].abs() <= 0.5 * u * u / R * 1.01 + 1e-15,
        "{:e}",
        traj[first_in]
    );
}

/// The height of the centre of a wheel of radius R whose radial deviation is `rho_dev(s′)`,
/// rotated so that arc `s` is at the bottom, above a flat rail, less R: brute force over a fine
/// grid of s′ including a length of intact wheel either side.
fn support(s: f64, l: f64, rho_dev: &dyn Fn(f64) -> f64) -> f64 {
    let n = 40_000;
    (0..=n)
        .map(|q| {
            let sp = -l + 2.0 * l * q as f64 / n as f64;
            (R + rho_dev(sp)) * ((sp - s) / R).cos()
        })
        .fold(f64::NEG_INFINITY, f64::max)
        - R
}

#[test]
fn a_rounded_flat_has_its_depth_and_the_rigid_wheels_trajectory() {
    let l = 0.05;
    for depth in [1e-4, 5e-4] {
        let rounded = |s: f64| {
            if s.abs() < 0.5 * l {
                -0.5 * depth * (1.0 + (2.0 * PI * s / l).cos())
            } else {
                0.0
            }
        };
        let (dx, prof, pp) = flat(&format!(
            "length = 0.05\ndepth = {depth}\nmethod = \"profile\""
        ));
        let (_, traj, pt) = flat(&format!("length = 0.05\ndepth = {depth}"));
        let (pmin, _) = min_at(&pp);
        assert!(
            (pmin / -depth - 1.0).abs() < 0.01,
            "profile minimum {pmin:e}, depth {depth:e}"
        );
        for (k, (&t, &p)) in traj.iter().zip(&prof).enumerate() {
            let u = k as f64 * dx - CENTRE;
            assert!((p - rounded(u)).abs() < 1e-12, "profile at u = {u}");
            // (1e-5 d: the library's support is a maximum over a finite set of points.)
            assert!(
                t >= p - 1e-5 * depth,
                "u = {u}: trajectory {t:e} below profile {p:e}"
            );
        }
        // The trajectory's lowest point is never below the dip (−depth). Whether it reaches it
        // depends on the dip's curvature at its centre, d/2 (2π/L)², against the wheel's 1/R =
        // 2.17 1/m: for d = 0.1 mm it is 0.79 1/m, the worn wheel stays convex, its lowest
        // point at the flat's centre is the centre itself, and the trajectory reaches −d; for
        // d = 0.5 mm it is 3.95 1/m, the dip is concave, the wheel bridges it on two points
        // and its centre drops less than d.
        let (tmin, _) = min_at(&pt);
        assert!(
            tmin >= -depth * (1.0 + 1e-5),
            "trajectory minimum {tmin:e} below −{depth:e}"
        );
        let convex = 0.5 * depth * (2.0 * PI / l).powi(2) < 1.0 / R;
        if convex {
            assert!(
                (tmin / -depth - 1.0).abs() < 0.01,
                "trajectory minimum {tmin:e}"
            );
        } else {
            assert!(
                tmin > -0.95 * depth,
                "trajectory minimum {tmin:e} bridges nothing"
            );
        }
        // The whole trajectory against a brute-force support function of the profile.
        let mut worst: f64 = 0.0;
        for (k, &t) in traj.iter().enumerate() {
            let u = k as f64 * dx - CENTRE;
            if u.abs() < l {
                worst = worst.max((t - support(u, l, &rounded)).abs());
            } else {
                assert_eq!(t, 0.0);
            }
        }
        assert!(
            worst < 0.01 * depth,
            "depth {depth:e}: trajectory off the rigid wheel's support by {worst:e} m"
        );
        println!("rounded flat L = {l} m, d = {depth:e} m: profile min {pmin:e}, trajectory min {tmin:e}");
    }
}

/// The default case with `entries` appended and `overrides` applied: the error text.
fn refused(entries: &str, overrides: &[&str]) -> String {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let text = format!("{}\n{entries}", railvib::config::DEFAULT_CONFIG_TOML);
    match railvib::config::RunConfig::from_toml_with_overrides(&text, "test", &o) {
        Ok(_) => panic!("accepted: {entries} with {overrides:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_plane_track_refuses_the_flat_trajectory_and_a_radius_other_than_its_mesh() {
    let plane = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("launch_configs/plane_single_21.toml"),
    )
    .unwrap();
    let load = |entries: &str| {
        railvib::config::RunConfig::from_toml_with_overrides(
            &format!("{plane}\n{entries}"),
            "plane",
            &[],
        )
    };
    let flat = "[[excitation]]\nkind = \"wheel_flat\"\nshape = \"new\"\nlength = 0.05\n";
    let e = load(&format!("{flat}method = \"trajectory\"\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("excitation[0] (wheel_flat).method"), "{e}");
    assert!(e.contains("\"profile\" on the plane track"), "{e}");
    assert!(load(&format!("{flat}method = \"profile\"\n")).is_ok());
    let e = load(&format!("{flat}method = \"profile\"\nwheel_radius = 0.5\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("excitation[0] (wheel_flat).wheel_radius"), "{e}");
    assert!(e.contains("track.plane.wheel.radius"), "{e}");
}

#[test]
fn entries_on_one_wheel_share_its_radius() {
    let e = refused(
        "[[excitation]]\nkind = \"wheel_flat\"\nshape = \"new\"\nlength = 0.05\nwheel_radius = 0.46\n\n\
         [[excitation]]\nkind = \"wheel_flat\"\nshape = \"new\"\nlength = 0.03\nwheel_radius = 0.5\nangle = 1.0\n",
        &[],
    );
    assert!(e.contains("excitation[1] (wheel_flat).wheel_radius"), "{e}");
    assert!(e.contains("radius of excitation[0]"), "{e}");
}

#[test]
fn a_grid_beyond_the_memory_limit_is_refused_when_the_config_is_checked() {
    // 0.1 mm elements (the finest the mesh allows) allow a 0.2 mm wavelength: 32 samples each
    // over the 40 m path at 200 m/s would be 6.4 M points, above the 4 M limit.
    let e = refused(
        "[[excitation]]\nkind = \"harmonic\"\namplitude = 1e-7\nwavelength = 2e-4\n",
        &["track.mesh.element_size=1e-4", "motion.speed=200.0"],
    );
    assert!(e.contains("excitation[0] (harmonic)"), "{e}");
    assert!(e.contains("at most 4000000 points"), "{e}");
}

#[test]
fn a_standing_wheel_builds_its_surfaces() {
    // Speed 0: the path has no length; the weld under the wheel still builds and is seen.
    let text = format!(
        "{}\n[[excitation]]\nkind = \"weld\"\nposition = 24.5\nheight = 1e-4\nlength = 0.1\n",
        railvib::config::DEFAULT_CONFIG_TOML
    );
    let o: Vec<String> = ["motion.profile=\"constant\"", "motion.speed=0.0"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let cfg = railvib::config::RunConfig::from_toml_with_overrides(&text, "test", &o).unwrap();
    let ctx = cfg.excitation_context();
    let (s, _) = railvib::contact::Surface::build(&cfg.excitation, &ctx, &[24.5], 0.0).unwrap();
    assert!((s.height(0, 24.5) - 1e-4).abs() < 1e-12);
}
