//! `[output]`.

use crate::config::ranges::{SPECTRUM_MAX_FREQUENCY, TIMESERIES_RATE};
use crate::config::{ConfigError, OutputConfig};

impl OutputConfig {
    /// Checks every `output` field against its documented range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        TIMESERIES_RATE.check(self.timeseries_rate)?;
        SPECTRUM_MAX_FREQUENCY.check(self.spectrum_max_frequency)
    }
}
