//! `[receptance]`: the frequency sweep, response points on the rail, cases and shapes.

use super::{non_negative, positive};
use crate::config::ranges::FORCE_AMPLITUDE;
use crate::config::{ConfigError, ReceptanceConfig};

impl ReceptanceConfig {
    /// Checks every `receptance` field against its documented range. The response points
    /// must lie on the rail, `[-overhang, track_length + overhang]` [m] (`track_length`
    /// from the first to the last sleeper, `overhang` = `track.support.overhang`).
    pub fn validate(&self, track_length: f64, overhang: f64) -> Result<(), ConfigError> {
        let (f_min, f_max) = (self.frequency_min, self.frequency_max);
        non_negative("receptance.frequency_min", f_min)?;
        if !(f_max.is_finite() && f_max > f_min && f_max <= 1e5) {
            return Err(ConfigError::range(
                "receptance.frequency_max",
                f_max,
                format!("(receptance.frequency_min = {f_min}, 100000] Hz"),
            ));
        }
        positive("receptance.frequency_step", self.frequency_step)?;
        let n_freq = (f_max - f_min) / self.frequency_step;
        if n_freq > 1e6 {
            return Err(ConfigError::range(
                "receptance.frequency_step",
                self.frequency_step,
                format!("a step giving at most 10^6 frequencies (this gives {n_freq:.0})"),
            ));
        }
        let (x_lo, x_hi) = (-overhang, track_length + overhang);
        for (i, &x) in self.response_points.iter().enumerate() {
            if !(x.is_finite() && (x_lo..=x_hi).contains(&x)) {
                return Err(ConfigError::range(
                    &format!("receptance.response_points[{i}]"),
                    x,
                    format!("[{x_lo}, {x_hi}] m (on the rail)"),
                ));
            }
        }
        if self.cases.is_empty() {
            return Err(ConfigError::range(
                "receptance.cases",
                "[]",
                "one or more of \"track\", \"wheel_mass\", \"hertz\"",
            ));
        }
        FORCE_AMPLITUDE.check(self.force_amplitude)?;
        for (i, &f) in self.shape_frequencies.iter().enumerate() {
            if !(f.is_finite() && f >= f_min && f <= f_max) {
                return Err(ConfigError::range(
                    &format!("receptance.shape_frequencies[{i}]"),
                    f,
                    format!("[{f_min}, {f_max}] Hz"),
                ));
            }
        }
        if self.shape_plot_bays == 0 {
            return Err(ConfigError::range("receptance.shape_plot_bays", 0, ">= 1"));
        }
        Ok(())
    }
}
