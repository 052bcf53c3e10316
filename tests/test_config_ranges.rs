//! Every physical range of the config, from the table the validation itself uses
//! (`config::ranges::ALL`): a value above and below each range is refused with an error that
//! names the field, the value and the range; the limits themselves pass the field's own
//! check; every range is the one its field's documentation states. And what a run of
//! in-range values costs is bounded before any stepping: the step count and the recorders'
//! memory.

use railvib::config::ranges::{Bound, ALL, MAX_SOLVER_STEPS};
use railvib::config::{ConfigError, RunConfig};

const PLANE: &str = include_str!("../launch_configs/plane_receptance_mid_span.toml");
const BOGIE: &str = include_str!("../launch_configs/beam_bogie_21.toml");

/// The case a field belongs to: the plane receptance case for `track.plane.*`, the beam bogie
/// for `vehicle.bogie.*`, the default beam case otherwise.
fn load(field: &str, value: &str) -> Result<RunConfig, ConfigError> {
    let (text, origin) = if field.starts_with("track.plane.") {
        (PLANE, "plane_receptance_mid_span.toml")
    } else if field.starts_with("vehicle.bogie.") {
        (BOGIE, "beam_bogie_21.toml")
    } else {
        (railvib::config::DEFAULT_CONFIG_TOML, "default")
    };
    RunConfig::from_toml_with_overrides(text, origin, &[format!("{field}={value}")])
}

/// A value as `--set` writes it (an integer field takes an integer).
fn value(b: &Bound, v: f64) -> String {
    if b.field == "track.support.bays" {
        format!("{}", v.round() as i64)
    } else {
        format!("{v:e}")
    }
}

#[test]
fn every_range_refuses_values_outside_it_naming_field_value_and_range() {
    assert!(ALL.len() >= 50, "only {} ranges in the table", ALL.len());
    for b in ALL {
        let outside: Vec<f64> = if b.field == "track.support.bays" {
            vec![b.lo - 1.0, b.hi + 1.0]
        } else {
            vec![b.below(), b.above(), f64::NAN]
        };
        for v in outside {
            if v.is_nan() && b.field == "track.support.bays" {
                continue;
            }
            let text = if v.is_nan() {
                "nan".to_string()
            } else {
                value(b, v)
            };
            let e = match load(b.field, &text) {
                Ok(_) => panic!(
                    "{} = {text} was accepted; the range is {}",
                    b.field,
                    b.allowed()
                ),
                Err(e) => e,
            };
            let m = e.to_string();
            match e {
                ConfigError::OutOfRange { field, .. } => {
                    assert_eq!(field, b.field, "{}={text}: {m}", b.field)
                }
                other => panic!("{}={text}: not a range error: {other}", b.field),
            }
            let allowed = if b.field == "track.support.bays" {
                format!("{} ..= {}", b.lo, b.hi)
            } else {
                b.allowed()
            };
            assert!(
                m.contains(&allowed),
                "{m:?} does not give the range {allowed:?}"
            );
            // The value is shown compactly: no 300-digit numbers.
            assert!(m.len() < 400, "{m}");
        }
    }
}

#[test]
fn every_limit_passes_its_own_field_check() {
    // At a limit the field's own check passes; another check may still refuse the combination
    // (a 5 m element does not divide a 0.7 m bay, a 200 m/s run leaves the track, 2 bays are
    // too short for the path), but then it is not the range that refuses it.
    for b in ALL {
        let mut limits = vec![b.hi];
        if !b.lo_open {
            limits.push(b.lo);
        }
        for v in limits {
            let text = value(b, v);
            if let Err(e @ ConfigError::OutOfRange { .. }) = load(b.field, &text) {
                let m = e.to_string();
                let own = if b.field == "track.support.bays" {
                    format!("{} ..= {}", b.lo, b.hi)
                } else {
                    b.allowed()
                };
                assert!(
                    !(m.contains(&format!("`{}`", b.field)) && m.contains(&own)),
                    "{} = {text} is a limit of its range {own} but was refused: {m}",
                    b.field,
                );
            }
        }
    }
}

/// The doc comments of every `pub <name>:` field in the config sources.
fn field_docs(name: &str) -> Vec<String> {
    let mut out = Vec::new();
    for src in [
        include_str!("../src/config/mod.rs"),
        include_str!("../src/config/plane.rs"),
    ] {
        let lines: Vec<&str> = src.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            if l.trim_start().starts_with(&format!("pub {name}:")) {
                let mut doc = Vec::new();
                let mut j = i;
                while j > 0 {
                    j -= 1;
                    let t = lines[j].trim_start();
                    if let Some(d) = t.strip_prefix("///") {
                        doc.push(d.trim().to_string());
                    } else if !t.starts_with("#[") {
                        break;
                    }
                }
                doc.reverse();
                out.push(doc.join(" "));
            }
        }
    }
    out
}

#[test]
fn every_range_is_the_one_its_field_documents() {
    for b in ALL {
        let name = b.field.rsplit('.').next().unwrap();
        let docs = field_docs(name);
        assert!(
            !docs.is_empty(),
            "no documented field `{name}` for {}",
            b.field
        );
        let text = b.allowed();
        // The interval without its unit (the docs give the unit in brackets after the name).
        let interval = text.split_whitespace().next().unwrap_or(&text).to_string();
        assert!(
            docs.iter().any(|d| d.contains(&interval)),
            "{}: no doc of `{name}` states the range {interval}: {docs:?}",
            b.field
        );
    }
}

#[test]
fn the_reported_crashes_are_config_errors() {
    // Each of these once passed `config` and aborted `run` (capacity overflow, a huge
    // allocation, an index out of bounds).
    for (set, field) in [
        ("integration.time_step=1e-20", "integration.time_step"),
        ("integration.time_step=1e-13", "integration.time_step"),
        ("track.rail.density=1e-308", "track.rail.density"),
        ("contact.hertz_constant=1e308", "contact.hertz_constant"),
        ("vehicle.dead_force=1e308", "vehicle.dead_force"),
        ("track.support.bays=100000", "track.support.bays"),
        (
            "track.rail.youngs_modulus=1e308",
            "track.rail.youngs_modulus",
        ),
        ("motion.speed=1e9", "motion.speed"),
    ] {
        let e = RunConfig::default_case(&[set.to_string()]).unwrap_err();
        let m = e.to_string();
        assert!(m.contains(&format!("`{field}`")), "{set}: {m}");
        assert!(!m.contains("00000000000"), "{set}: a long number in {m}");
    }
    // Too few bays for the path names the bays, not a plane field the beam never reads.
    let m = RunConfig::default_case(&["track.support.bays=2".into()])
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("`track.support.bays`") && m.contains("at least 6 here"),
        "{m}"
    );
}

fn prepared_error(overrides: &[&str]) -> String {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let cfg = RunConfig::default_case(&o).expect("the config is in range");
    match railvib::run::Prepared::new(&cfg) {
        Ok(p) => panic!("{overrides:?} was accepted: {} steps", p.n_steps()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn runs_beyond_the_step_and_memory_limits_are_refused_before_stepping() {
    // 0.3 s in steps of 1 ns: 3e8 steps, over the limit; the fix is named.
    let m = prepared_error(&["integration.time_step=1e-9"]);
    assert!(
        m.contains("`motion.end_time`")
            && m.contains(&MAX_SOLVER_STEPS.to_string())
            && m.contains("300000000 steps")
            && m.contains("integration.time_step"),
        "{m}"
    );
    // A standing wheel for 20 s recorded at 10 MHz: 26 M rows, ~5 GiB of recorders.
    let m = prepared_error(&[
        "motion.profile=\"constant\"",
        "motion.speed=0.0",
        "motion.end_time=20.0",
        "output.timeseries_rate=1e7",
    ]);
    assert!(
        m.contains("`output.timeseries_rate`") && m.contains("GiB"),
        "{m}"
    );
    // The same run at the default rate fits: its step count and memory are in range.
    let cfg = RunConfig::default_case(&[
        "motion.profile=\"constant\"".into(),
        "motion.speed=0.0".into(),
        "motion.end_time=20.0".into(),
    ])
    .unwrap();
    let p = railvib::run::Prepared::new(&cfg).expect("20 s at 20 kHz fits");
    assert!(p.n_steps() > 20_000_000 && p.n_steps() < MAX_SOLVER_STEPS);
}

#[test]
fn a_config_that_is_not_utf8_gives_line_and_column() {
    let dir = std::env::temp_dir().join(format!("railvib-test-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    let mut bytes = b"name = \"x\"\n[motion]\nspeed = 2".to_vec();
    bytes.push(0xff);
    bytes.extend_from_slice(b"1.0\n");
    std::fs::write(&path, bytes).unwrap();
    let m = RunConfig::from_file_with_overrides(&path, &[])
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("line 3, column 10") && m.contains("0xff") && m.contains("UTF-8"),
        "{m}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
