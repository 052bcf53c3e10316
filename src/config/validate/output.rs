//! `[output]`.

use super::positive;
use crate::config::{ConfigError, OutputConfig};

impl OutputConfig {
    /// Checks every `output` field against its documented range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("output.timeseries_rate", self.timeseries_rate)?;
        positive("output.spectrum_max_frequency", self.spectrum_max_frequency)
    }
}
