//! The hand-written config checks (those outside the range table `config::ranges::ALL`, which
//! `test_config_ranges.rs` covers): one row per field, a bad value, and the field, value and
//! allowed range the error must name. The list of fields is also read from the validation
//! sources themselves, so that a new check without a row fails here.

use railvib::config::ranges::ALL;
use railvib::config::RunConfig;

const PLANE: &str = "plane_receptance_mid_span.toml";
const BOGIE: &str = "beam_bogie_21.toml";
const RECEPTANCE: &str = "beam_receptance_mid_span.toml";

/// (launch config, or the default case; `key=value` (lines of them: the last is the value
/// checked); the field named; the allowed range).
const ROWS: &[(Option<&str>, &str, &str, &str)] = &[
    (
        None,
        "analysis.band=[-1.0, 300.0]",
        "analysis.band[0]",
        "[0, band[1])",
    ),
    (
        None,
        "analysis.band=[300.0, 200.0]",
        "analysis.band[1]",
        "(band[0] = 300, ∞)",
    ),
    (
        None,
        "analysis.harmonics=21",
        "analysis.harmonics",
        "1 ..= 20",
    ),
    (
        None,
        "analysis.high_pass_frequency=0.0",
        "analysis.high_pass_frequency",
        "(0, 100000]",
    ),
    (
        None,
        "analysis.window_end=0.4",
        "analysis.window_end",
        "(analysis.window_start = 0.2, motion.end_time = 0.3]",
    ),
    (
        None,
        "analysis.window_start=0.3",
        "analysis.window_start",
        "[0, motion.end_time = 0.3)",
    ),
    (
        Some(PLANE),
        "contact.load=\"stationary\"",
        "contact.load",
        "\"moving\" with track.model = \"plane\"",
    ),
    (
        Some(BOGIE),
        "contact.load=\"stationary\"",
        "contact.load",
        "\"moving\" with vehicle.model = ",
    ),
    (
        None,
        "contact.patch_length=0.2",
        "contact.patch_length",
        "[0, 0.1] m",
    ),
    (
        None,
        "contact.stationary_points=49",
        "contact.stationary_points",
        "2 ..= 48 load points per sleeper span",
    ),
    (
        None,
        "coupling.communication_step=-1e-4",
        "coupling.communication_step",
        "0 (the solver step) or a positive time in s",
    ),
    (
        None,
        "coupling.connect_timeout=0.05",
        "coupling.connect_timeout",
        "[0.1, 3600] s",
    ),
    (
        None,
        "coupling.peer_timeout=4000.0",
        "coupling.peer_timeout",
        "[0.1, 3600] s",
    ),
    (
        None,
        "coupling.shared_core_main_share=0.99",
        "coupling.shared_core_main_share",
        "[0.5, 0.95]",
    ),
    (
        None,
        "coupling.spin_time=0.2",
        "coupling.spin_time",
        "[0, 0.1] s",
    ),
    (
        None,
        "coupling.track_threads=65",
        "coupling.track_threads",
        "1 ..= 64",
    ),
    (
        None,
        "integration.safety_factor=1.5",
        "integration.safety_factor",
        "(0, 1]",
    ),
    (
        None,
        "integration.threads=0",
        "integration.threads",
        "1 ..= 64",
    ),
    (
        Some(PLANE),
        "integration.subcycling_levels=7",
        "integration.subcycling_levels",
        "0 ..= 6",
    ),
    (
        None,
        "integration.subcycling_levels=2",
        "integration.subcycling_levels",
        "0 with track.model = \"beam\"",
    ),
    (
        Some(PLANE),
        "integration.scheme=\"modal\"",
        "integration.scheme",
        "\"central_difference\" with track.model = \"plane\"",
    ),
    (
        Some("beam_single_21_stationary.toml"),
        "integration.scheme=\"modal\"",
        "integration.scheme",
        "\"central_difference\" with contact.load = \"stationary\"",
    ),
    (
        None,
        "integration.scheme=\"modal\"\nintegration.modal_max_frequency=2000.0",
        "integration.modal_max_frequency",
        "[2 × analysis.band[1] = 2400, 20000] Hz with integration.scheme = \"modal\"",
    ),
    (
        None,
        "integration.scheme=\"modal\"\nintegration.time_step=3e-5",
        "integration.time_step",
        "(0, 2.5e-5] s with integration.scheme = \"modal\"",
    ),
    (
        None,
        "integration.scheme=\"newmark\"\nintegration.time_step=5e-5",
        "integration.time_step",
        "(0, 2e-5] s with integration.scheme = \"newmark\"",
    ),
    (
        None,
        "integration.scheme=\"newmark\"\nintegration.hht_alpha=-0.5",
        "integration.hht_alpha",
        "[-1/3, 0]",
    ),
    (
        Some(PLANE),
        "integration.scheme=\"newmark\"",
        "integration.scheme",
        "\"central_difference\" with track.model = \"plane\" (the newmark scheme",
    ),
    (
        Some("beam_single_21_stationary.toml"),
        "integration.scheme=\"newmark\"",
        "integration.scheme",
        "\"central_difference\" with contact.load = \"stationary\" (the newmark scheme",
    ),
    (
        None,
        "motion.end_time=101.0",
        "motion.end_time",
        "(0, 100] s",
    ),
    (
        None,
        "motion.ramp_time=0.3",
        "motion.ramp_time",
        "(0, motion.end_time = 0.3)",
    ),
    (None, "motion.speed=201.0", "motion.speed", "[0, 200] m/s"),
    (None, "motion.start_x=60.0", "motion.start_x", "[0, 48.3] m"),
    (
        Some(RECEPTANCE),
        "receptance.cases=[]",
        "receptance.cases",
        "one or more of \"track\", \"wheel_mass\", \"hertz\"",
    ),
    (
        Some(RECEPTANCE),
        "receptance.frequency_max=2e5",
        "receptance.frequency_max",
        "(receptance.frequency_min = 0, 100000] Hz",
    ),
    (
        Some(RECEPTANCE),
        "receptance.frequency_min=-1.0",
        "receptance.frequency_min",
        "a finite value >= 0",
    ),
    (
        Some(RECEPTANCE),
        "receptance.frequency_step=0.0",
        "receptance.frequency_step",
        "a finite value > 0",
    ),
    (
        Some(RECEPTANCE),
        "receptance.shape_plot_bays=0",
        "receptance.shape_plot_bays",
        ">= 1",
    ),
    (
        None,
        "telemetry.channel_capacity=15",
        "telemetry.channel_capacity",
        "16 ..= 1000000",
    ),
    (
        None,
        "telemetry.clock_rate=0.5",
        "telemetry.clock_rate",
        "[1, 1e7] Hz",
    ),
    (
        None,
        "telemetry.contact_rate=2e7",
        "telemetry.contact_rate",
        "[1, 1e7] Hz",
    ),
    (
        None,
        "telemetry.rail_profile_length=101.0",
        "telemetry.rail_profile_length",
        "(0, 100] m",
    ),
    (
        None,
        "telemetry.rail_profile_points=1",
        "telemetry.rail_profile_points",
        "2 ..= 100000",
    ),
    (
        None,
        "telemetry.rail_profile_rate=2e6",
        "telemetry.rail_profile_rate",
        "[1, 1e6] Hz",
    ),
    (
        None,
        "telemetry.rail_view_scale=0.5",
        "telemetry.rail_view_scale",
        "[1, 1e6]",
    ),
    (
        None,
        "telemetry.ros.depth=0",
        "telemetry.ros.depth",
        "1 ..= 10000",
    ),
    (
        None,
        "telemetry.ros.domain_id=233",
        "telemetry.ros.domain_id",
        "0 ..= 232",
    ),
    (
        None,
        "telemetry.ros.interfaces=[\"10.0.0.1x\"]",
        "telemetry.ros.interfaces[0]",
        "an IPv4 or IPv6 address",
    ),
    (
        None,
        "telemetry.ros.namespace=\"no slash\"",
        "telemetry.ros.namespace",
        "an absolute ROS name",
    ),
    (
        None,
        "telemetry.status_rate=0.0",
        "telemetry.status_rate",
        "[1, 1e6] Hz",
    ),
    (
        None,
        "telemetry.vehicle_rate=2e7",
        "telemetry.vehicle_rate",
        "[1, 1e7] Hz",
    ),
    (
        None,
        "track.mesh.element_size=6.0",
        "track.mesh.element_size",
        "[1e-4, 5] m",
    ),
    (
        None,
        "track.support.bays=1001",
        "track.support.bays",
        "2 ..= 1000",
    ),
    (
        None,
        "track.support.overhang=-0.1",
        "track.support.overhang",
        "a finite value >= 0",
    ),
    (
        Some(PLANE),
        "track.plane.contact_element_size=0.01",
        "track.plane.contact_element_size",
        "[1e-4, 0.005]",
    ),
    (
        Some(PLANE),
        "track.plane.friction_coefficient=2.5",
        "track.plane.friction_coefficient",
        "[0, 2]",
    ),
    (
        Some(PLANE),
        "track.plane.middle_length=0.01",
        "track.plane.middle_length",
        "[0.05, 24.15]",
    ),
    (
        Some(PLANE),
        "track.plane.pad_height=0.06",
        "track.plane.pad_height",
        "[0.001, 0.05]",
    ),
    (
        Some(PLANE),
        "track.plane.pad_poisson_ratio=0.6",
        "track.plane.pad_poisson_ratio",
        "[0, 0.5]",
    ),
    (
        Some(PLANE),
        "track.plane.rail_element_size=0.2",
        "track.plane.rail_element_size",
        "[0.002, 0.1]",
    ),
    (
        Some(PLANE),
        "track.plane.rail_transitions=9",
        "track.plane.rail_transitions",
        "an integer in [0, 4]",
    ),
    (
        Some(PLANE),
        "track.plane.sleeper_poisson_ratio=0.5",
        "track.plane.sleeper_poisson_ratio",
        "(-1, 0.5)",
    ),
    (
        Some(PLANE),
        "track.plane.sleeper_width=0.7",
        "track.plane.sleeper_width",
        "[0.001, 0.7) (the sleeper spacing)",
    ),
    (
        Some(PLANE),
        "track.plane.steel_poisson_ratio=-1.0",
        "track.plane.steel_poisson_ratio",
        "(-1, 0.5)",
    ),
    (
        Some(PLANE),
        "track.plane.support_element_size=0.001",
        "track.plane.support_element_size",
        "[0.002, 0.1]",
    ),
    (
        Some(BOGIE),
        "vehicle.bogie.frame_elements=1",
        "vehicle.bogie.frame_elements",
        "2 ..= 1024",
    ),
    (
        Some(BOGIE),
        "vehicle.bogie.frame_poisson_ratio=0.5",
        "vehicle.bogie.frame_poisson_ratio",
        "(-1, 0.5)",
    ),
    (
        Some(BOGIE),
        "vehicle.bogie.wheel_base=3.2",
        "vehicle.bogie.wheel_base",
        "(0, vehicle.bogie.frame_length = 3.2) m",
    ),
];

/// The error of `set` (one override, or several on separate lines) on `config`.
fn error_of(config: Option<&str>, set: &str) -> String {
    let o: Vec<String> = set.lines().map(str::to_string).collect();
    let r = match config {
        Some(name) => {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("launch_configs")
                .join(name);
            RunConfig::from_file_with_overrides(&path, &o)
        }
        None => RunConfig::default_case(&o),
    };
    match r {
        Ok(_) => panic!("{set} on {config:?} was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_hand_written_check_refuses_naming_field_value_and_range() {
    for &(config, set, field, range) in ROWS {
        let e = error_of(config, set);
        // The value shown is the last override's.
        let value = set.lines().last().unwrap().split_once('=').unwrap().1;
        assert!(
            e.contains(&format!("config field `{field}` = ")) && e.contains(range),
            "{set}: the error must name `{field}` and the range {range:?}: {e}"
        );
        // The value given (as written, or as the number it parses to).
        let shown = e.split(" = ").nth(1).unwrap_or("");
        let as_number = |s: &str| s.trim_matches(|c| c == '[' || c == ']').parse::<f64>().ok();
        assert!(
            e.contains(value)
                || as_number(value).is_some_and(|v| shown.starts_with(&format!("{v}")))
                || field.ends_with(']'),
            "{set}: the error must show the value: {e}"
        );
        // The limits themselves are documented on the field.
        assert!(!e.contains("panicked"), "{e}");
    }
}

/// The config keys the validation sources check by hand: string literals naming a field in
/// `src/config/validate/*.rs` and `validate.rs`, and `f("name")` (a `track.plane.` field)
/// in `src/config/plane.rs`.
fn checked_fields() -> Vec<String> {
    let sources = [
        include_str!("../src/config/validate.rs"),
        include_str!("../src/config/validate/analysis.rs"),
        include_str!("../src/config/validate/contact.rs"),
        include_str!("../src/config/validate/coupling.rs"),
        include_str!("../src/config/validate/integration.rs"),
        include_str!("../src/config/validate/motion.rs"),
        include_str!("../src/config/validate/output.rs"),
        include_str!("../src/config/validate/receptance.rs"),
        include_str!("../src/config/validate/telemetry.rs"),
        include_str!("../src/config/validate/track.rs"),
        include_str!("../src/config/validate/vehicle.rs"),
    ];
    let sections = [
        "analysis.",
        "contact.",
        "coupling.",
        "integration.",
        "motion.",
        "output.",
        "receptance.",
        "telemetry.",
        "track.",
        "vehicle.",
    ];
    let mut out = Vec::new();
    for src in sources {
        for lit in src.split('"').skip(1).step_by(2) {
            let plain = lit
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || "._[]".contains(c));
            if plain && sections.iter().any(|s| lit.starts_with(s)) && lit.len() > 8 {
                out.push(lit.to_string());
            }
        }
    }
    let plane = include_str!("../src/config/plane.rs");
    for part in plane.split("f(\"").skip(1) {
        if let Some(name) = part.split('"').next() {
            out.push(format!("track.plane.{name}"));
        }
    }
    out.sort();
    out.dedup();
    out
}

#[test]
fn every_field_the_validation_checks_by_hand_has_a_row() {
    let fields = checked_fields();
    assert!(
        fields.len() > 40,
        "{} fields found: {fields:?}",
        fields.len()
    );
    let in_table = |f: &str| ROWS.iter().any(|r| r.2 == f) || ALL.iter().any(|b| b.field == f);
    // A field of the form `name[i]` is covered by a row of `name[0]`.
    let missing: Vec<&String> = fields
        .iter()
        .filter(|f| !in_table(f) && !in_table(&format!("{}[0]", f)))
        .collect();
    assert!(
        missing.is_empty(),
        "checked in the validation but without a row here: {missing:?}"
    );
}
