//! `[motion]`: the speed profile, and the start position against the track and the vehicle.

use super::positive;
use crate::config::ranges::{END_TIME, SPEED};
use crate::config::{ConfigError, MotionConfig, SpeedProfile};

impl MotionConfig {
    /// Checks the speed profile: end time, speed and, for `"study"`, a positive speed and
    /// the ramp time. The start position is checked by [`MotionConfig::validate_start`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        END_TIME.check(self.end_time)?;
        SPEED.check(self.speed)?;
        if self.profile == SpeedProfile::Study {
            positive("motion.speed", self.speed)?;
            let t1 = self.ramp_time;
            if !(t1.is_finite() && t1 > 0.0 && t1 < self.end_time) {
                return Err(ConfigError::range(
                    "motion.ramp_time",
                    t1,
                    format!("(0, motion.end_time = {})", self.end_time),
                ));
            }
        }
        Ok(())
    }

    /// Checks that every wheel travels on the supported track `[0, track_length]` [m]:
    /// `start_x` is the resolved start position (`motion.start_x` or its default, see
    /// `RunConfig::start_x`), `wheel_offsets` the wheels' offsets from it (see
    /// `VehicleConfig::wheel_offsets`). Errors name `motion.start_x`. Call after
    /// [`MotionConfig::validate`].
    pub fn validate_start(
        &self,
        start_x: f64,
        track_length: f64,
        wheel_offsets: &[f64],
    ) -> Result<(), ConfigError> {
        let (x0, length) = (start_x, track_length);
        if !(x0.is_finite() && (0.0..=length).contains(&x0)) {
            return Err(ConfigError::range(
                "motion.start_x",
                x0,
                format!("[0, {length}] m (the supported track, first to last sleeper)"),
            ));
        }
        let lead = wheel_offsets.iter().copied().fold(0.0, f64::max);
        let trail = wheel_offsets.iter().copied().fold(0.0, f64::min);
        if x0 + trail < 0.0 {
            return Err(ConfigError::range(
                "motion.start_x",
                x0,
                format!(
                    "[{:.4}, {length}] m: the trailing wheel ({trail} m from the reference) must start on the supported track",
                    -trail
                ),
            ));
        }
        let path = self.path_length();
        let x_end = x0 + path + lead;
        if x_end > length {
            return Err(ConfigError::range(
                "motion.start_x",
                x0,
                format!(
                    "[0, {:.4}] m: the path of {:.4} m (plus {lead} m to the leading wheel) must end on the supported track (last sleeper at {length} m); reduce motion.speed or motion.end_time, or add bays",
                    (length - path - lead).max(0.0),
                    path
                ),
            ));
        }
        Ok(())
    }
}
