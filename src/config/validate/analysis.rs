//! `[analysis]`: the window against `[motion]`, harmonics, high-pass cut-off and band.

use crate::config::{AnalysisConfig, ConfigError, MotionConfig};

impl AnalysisConfig {
    /// Checks every `analysis` field against its documented range. The window, after its
    /// defaults ([`AnalysisConfig::window`]), must lie in `[0, motion.end_time]`; `motion`
    /// must have been checked.
    pub fn validate(&self, motion: &MotionConfig) -> Result<(), ConfigError> {
        let end_time = motion.end_time;
        let (w0, w1) = self.window(motion);
        if !(w0.is_finite() && w0 >= 0.0 && w0 < end_time) {
            return Err(ConfigError::range(
                "analysis.window_start",
                w0,
                format!("[0, motion.end_time = {end_time})"),
            ));
        }
        if !(w1.is_finite() && w1 > w0 && w1 <= end_time) {
            return Err(ConfigError::range(
                "analysis.window_end",
                w1,
                format!("(analysis.window_start = {w0}, motion.end_time = {end_time}]"),
            ));
        }
        if !(1..=20).contains(&self.harmonics) {
            return Err(ConfigError::range(
                "analysis.harmonics",
                self.harmonics,
                "1 ..= 20",
            ));
        }
        let fc = self.high_pass_frequency;
        if !(fc.is_finite() && fc > 0.0 && fc <= 1.0e5) {
            return Err(ConfigError::range(
                "analysis.high_pass_frequency",
                fc,
                "(0, 100000]",
            ));
        }
        let [lo, hi] = self.band;
        if !(lo.is_finite() && lo >= 0.0) {
            return Err(ConfigError::range("analysis.band[0]", lo, "[0, band[1])"));
        }
        if !(hi.is_finite() && hi > lo) {
            return Err(ConfigError::range(
                "analysis.band[1]",
                hi,
                format!("(band[0] = {lo}, ∞)"),
            ));
        }
        Ok(())
    }
}
