//! The configuration layer's error: a bad value, file or override, named so it can be fixed.

use std::path::PathBuf;

/// A configuration value that is outside its allowed range, or a configuration that cannot be
/// read. Every variant names what to fix.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// A field has a value outside its allowed range.
    #[error("config field `{field}` = {value} is invalid: allowed {allowed}")]
    OutOfRange {
        /// Dotted path of the field, e.g. `track.support.pad_stiffness`.
        field: String,
        /// The offending value as written.
        value: String,
        /// The allowed range or set, in words.
        allowed: String,
    },
    /// The configuration file could not be read.
    #[error("cannot read config file `{path}`: {source}")]
    Io {
        /// Path that was tried.
        path: PathBuf,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The TOML text does not parse or does not match the schema (unknown key, wrong type).
    #[error("config `{origin}` is not valid: {message}")]
    Parse {
        /// Where the text came from (a path or `<embedded default>`).
        origin: String,
        /// Parser message, including the offending key and line where known.
        message: String,
    },
    /// A `--set key=value` override is malformed or names no field.
    #[error("override `{text}` is not valid: {message}")]
    Override {
        /// The override as given on the command line.
        text: String,
        /// What is wrong with it.
        message: String,
    },
}

impl ConfigError {
    /// Shorthand for [`ConfigError::OutOfRange`]. A number is shown compactly (`1e308`, not
    /// 309 digits; see [`ConfigValue`]).
    pub fn range(field: &str, value: impl ConfigValue, allowed: impl Into<String>) -> Self {
        ConfigError::OutOfRange {
            field: field.to_string(),
            value: value.config_text(),
            allowed: allowed.into(),
        }
    }
}

/// A value as a config error shows it.
pub trait ConfigValue {
    /// The text of the value in the error.
    fn config_text(&self) -> String;
}

impl ConfigValue for f64 {
    /// Plain when short, exponent form when plain would be long.
    fn config_text(&self) -> String {
        super::ranges::show(*self)
    }
}

macro_rules! display_value {
    ($($t:ty),*) => {
        $(impl ConfigValue for $t {
            fn config_text(&self) -> String {
                self.to_string()
            }
        })*
    };
}

display_value!(usize, u64, u32, u16, u8, i64, i32, &str, String, &String, bool);

impl ConfigValue for &dyn std::fmt::Display {
    /// Its text, or a long number's compact form.
    fn config_text(&self) -> String {
        let text = self.to_string();
        match text.parse::<f64>() {
            Ok(v) if text.len() > 12 => super::ranges::show(v),
            _ => text,
        }
    }
}
