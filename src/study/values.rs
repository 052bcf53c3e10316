//! The study's stated values (`docs/study_values.toml`, embedded): one [`Item`] per figure or
//! table, each with the values the study states and where railvib's value comes from.

use serde::Deserialize;

use super::StudyError;

/// The embedded data file.
pub const STUDY_VALUES_TOML: &str = include_str!("../../docs/study_values.toml");

/// The figures and tables of the report, in the study's order: Figs. 1–11, 13–25, 27–29 and
/// Tables 1–5 (Figs. 12 and 26 sketch the load case and the bogie).
pub const ITEM_IDS: [&str; 32] = [
    "fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11",
    "fig13", "fig14", "fig15", "fig16", "fig17", "fig18", "fig19", "fig20", "fig21", "fig22",
    "fig23", "fig24", "fig25", "fig27", "fig28", "fig29", "table1", "table2", "table3", "table4",
    "table5",
];

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyValues {
    /// Figures and tables in the study's order.
    pub item: Vec<Item>,
}

/// One figure or table of the study.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Item {
    /// `fig<N>` or `table<N>`.
    pub id: String,
    /// "Fig. N" or "Table N".
    pub label: String,
    /// The study's section.
    pub section: String,
    /// railvib's caption.
    pub caption: String,
    /// The values the study states for it.
    #[serde(default)]
    pub value: Vec<Value>,
}

/// A number or a statement.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Stated {
    /// A number in the value's unit.
    Number(f64),
    /// The study's statement where it gives no number.
    Text(String),
}

/// One value the study states.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Value {
    /// What it is.
    pub quantity: String,
    /// The study's value.
    pub study: Stated,
    /// Unit of `study` and of railvib's value (after `scale`).
    pub unit: String,
    /// Where railvib's value comes from (see [`Source`]); absent: nothing to compare.
    #[serde(default)]
    pub railvib: Option<String>,
    /// Factor from railvib's SI value to `unit`.
    #[serde(default = "one")]
    pub scale: f64,
    /// Why the two agree or differ.
    #[serde(default)]
    pub explanation: String,
}

fn one() -> f64 {
    1.0
}

/// Where railvib's value of a [`Value`] comes from, parsed from its `railvib` string.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// `config:<part>:<dotted key>`: a field of the part's resolved config.
    Config {
        /// Part id.
        part: String,
        /// Dotted key.
        key: String,
    },
    /// `json:<part>:<file>:<JSON pointer>`: a number in one of the part's files.
    Json {
        /// Part id.
        part: String,
        /// File in the part's folder.
        file: String,
        /// RFC 6901 pointer.
        pointer: String,
    },
    /// `extremum:<part>:<case>:<list>:<near>`: the frequency of the nearest entry of a
    /// receptance summary list.
    Extremum {
        /// Part id.
        part: String,
        /// Receptance case tag.
        case: String,
        /// `magnitude_peaks`, `magnitude_troughs`, `real_maxima` or `real_minima`.
        list: String,
        /// Frequency the entry is looked for near [Hz].
        near: f64,
    },
    /// `count:<part>:<case>:<list>:<lo>:<hi>`: entries of a list in [lo, hi] Hz.
    Count {
        /// Part id.
        part: String,
        /// Receptance case tag.
        case: String,
        /// List name, as for `Extremum`.
        list: String,
        /// Band [Hz].
        band: [f64; 2],
    },
    /// `metric:<name>`: a figure computed from several parts.
    Metric(String),
}

/// The receptance summary lists a source may name.
pub const LISTS: [&str; 4] = [
    "magnitude_peaks",
    "magnitude_troughs",
    "real_maxima",
    "real_minima",
];

impl Source {
    /// Parses a `railvib` string; the error says what is wrong with it.
    pub fn parse(s: &str) -> Result<Self, String> {
        let f: Vec<&str> = s.split(':').collect();
        let num = |t: &str| -> Result<f64, String> {
            t.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("`{t}` is not a number"))
        };
        let list = |t: &str| -> Result<String, String> {
            if LISTS.contains(&t) {
                Ok(t.to_string())
            } else {
                Err(format!("unknown list `{t}` (one of {})", LISTS.join(", ")))
            }
        };
        match f.as_slice() {
            ["config", part, key] => Ok(Self::Config {
                part: part.to_string(),
                key: key.to_string(),
            }),
            ["json", part, file, pointer] if pointer.starts_with('/') => Ok(Self::Json {
                part: part.to_string(),
                file: file.to_string(),
                pointer: pointer.to_string(),
            }),
            ["extremum", part, case, l, near] => Ok(Self::Extremum {
                part: part.to_string(),
                case: case.to_string(),
                list: list(l)?,
                near: num(near)?,
            }),
            ["count", part, case, l, lo, hi] => Ok(Self::Count {
                part: part.to_string(),
                case: case.to_string(),
                list: list(l)?,
                band: [num(lo)?, num(hi)?],
            }),
            ["metric", name] => Ok(Self::Metric(name.to_string())),
            _ => Err(format!(
                "`{s}` is not one of config:<part>:<key>, json:<part>:<file>:</pointer>, \
                 extremum:<part>:<case>:<list>:<Hz>, count:<part>:<case>:<list>:<Hz>:<Hz>, \
                 metric:<name>"
            )),
        }
    }

    /// The part it reads, if one.
    pub fn part(&self) -> Option<&str> {
        match self {
            Self::Config { part, .. }
            | Self::Json { part, .. }
            | Self::Extremum { part, .. }
            | Self::Count { part, .. } => Some(part),
            Self::Metric(_) => None,
        }
    }
}

impl StudyValues {
    /// The embedded file, parsed and checked: the items are [`ITEM_IDS`] in order and every
    /// source parses.
    pub fn embedded() -> Result<Self, StudyError> {
        Self::parse(STUDY_VALUES_TOML)
    }

    /// Parses and checks a study-values file.
    pub fn parse(text: &str) -> Result<Self, StudyError> {
        let v: Self = toml::from_str(text).map_err(|e| StudyError::Values(e.to_string()))?;
        let ids: Vec<&str> = v.item.iter().map(|i| i.id.as_str()).collect();
        if ids != ITEM_IDS {
            return Err(StudyError::Values(format!(
                "the items are [{}], not the study's figures and tables [{}] in order",
                ids.join(", "),
                ITEM_IDS.join(", ")
            )));
        }
        let parts: Vec<&str> = super::plan(false).iter().map(|p| p.id).collect();
        for it in &v.item {
            for val in &it.value {
                if let Some(s) = &val.railvib {
                    let bad = |e: String| {
                        StudyError::Values(format!("{} `{}`: {e}", it.id, val.quantity))
                    };
                    let src = Source::parse(s).map_err(bad)?;
                    if let Some(p) = src.part() {
                        if !parts.contains(&p) {
                            return Err(bad(format!(
                                "no part `{p}` in the study's plan (parts: {})",
                                parts.join(", ")
                            )));
                        }
                    }
                    if let Source::Metric(m) = &src {
                        if !super::report::METRICS.contains(&m.as_str()) {
                            return Err(bad(format!(
                                "no metric `{m}` (metrics: {})",
                                super::report::METRICS.join(", ")
                            )));
                        }
                    }
                }
                if !(val.scale.is_finite() && val.scale != 0.0) {
                    return Err(StudyError::Values(format!(
                        "{} `{}`: scale {} must be finite and not 0",
                        it.id, val.quantity, val.scale
                    )));
                }
            }
        }
        Ok(v)
    }

    /// The item `id`.
    pub fn item(&self, id: &str) -> Option<&Item> {
        self.item.iter().find(|i| i.id == id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sources_parse_and_bad_ones_are_named() {
        assert_eq!(
            Source::parse("extremum:beam_receptance:track:real_minima:65").unwrap(),
            Source::Extremum {
                part: "beam_receptance".into(),
                case: "track".into(),
                list: "real_minima".into(),
                near: 65.0
            }
        );
        assert!(Source::parse("extremum:p:track:peaks:65")
            .unwrap_err()
            .contains("unknown list `peaks`"));
        assert!(Source::parse("json:p:summary.json:wheels").is_err());
        assert!(Source::parse("count:p:c:real_minima:1:x")
            .unwrap_err()
            .contains("`x` is not a number"));
    }
}
