//! Every launch config of `launch_configs/`, embedded in the library, so that an installed
//! `railvib` (`cargo install`) has them all: `railvib cases` lists them and `--case NAME`
//! loads one. `tests/test_launch_configs.rs` checks that this list is the folder's.

use super::{ConfigError, RunConfig};

macro_rules! cases {
    ($($name:literal),* $(,)?) => {
        /// `(name, TOML text)` of every launch config, in file-name order.
        pub const CASES: &[(&str, &str)] = &[
            $(($name, include_str!(concat!("../../launch_configs/", $name, ".toml")))),*
        ];
    };
}

cases!(
    "beam_bogie_21",
    "beam_bogie_42",
    "beam_mesh_0p875mm",
    "beam_mesh_4p375mm",
    "beam_mesh_8p75mm",
    "beam_receptance_mid_span",
    "beam_receptance_sleeper",
    "beam_roughness_21",
    "beam_single_21",
    "beam_single_21_stationary",
    "beam_single_42",
    "beam_weld_21",
    "beam_wheel_flat_21",
    "beam_wheel_flat_42",
    "plane_bogie_21",
    "plane_bogie_42",
    "plane_receptance_mid_span",
    "plane_single_21",
    "plane_single_42",
    "plane_smoke_bogie",
    "plane_smoke_single",
    "plane_wheel_flat_21",
);

/// The TOML text of the launch config `name` (the file name without `.toml`).
pub fn text(name: &str) -> Option<&'static str> {
    CASES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The launch config `name` with `overrides`, validated; an unknown name is an error that
/// lists the known ones.
pub fn load(name: &str, overrides: &[String]) -> Result<RunConfig, ConfigError> {
    let text = text(name).ok_or_else(|| ConfigError::Override {
        text: format!("--case {name}"),
        message: format!(
            "no such case; `railvib cases` lists them: {}",
            CASES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
        ),
    })?;
    RunConfig::from_toml_with_overrides(text, &format!("case {name}"), overrides)
}

/// The case's `description` line, without parsing the whole config.
pub fn description(text: &str) -> &str {
    text.lines()
        .find_map(|l| l.strip_prefix("description = "))
        .map(|d| d.trim().trim_matches('"'))
        .unwrap_or("")
}
