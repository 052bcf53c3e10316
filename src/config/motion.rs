//! Prescribed wheel travel x(t) along the track.

use crate::config::{MotionConfig, SpeedProfile};

/// A speed profile with its start position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Position at t = 0 [m].
    pub start_x: f64,
    /// Final speed V [m/s].
    pub speed: f64,
    /// Ramp time t₁ [s] (0 for a constant speed).
    pub ramp_time: f64,
}

impl Motion {
    /// Builds the motion of a [`MotionConfig`] starting at `start_x`.
    pub fn from_config(cfg: &MotionConfig, start_x: f64) -> Self {
        let ramp_time = match cfg.profile {
            SpeedProfile::Study => cfg.ramp_time,
            SpeedProfile::Constant => 0.0,
        };
        Self {
            start_x,
            speed: cfg.speed,
            ramp_time,
        }
    }

    /// Wheel position at time `t` [m].
    #[inline]
    pub fn position(&self, t: f64) -> f64 {
        if t < self.ramp_time {
            self.start_x + 0.5 * self.speed / self.ramp_time * t * t
        } else {
            self.start_x + 0.5 * self.speed * self.ramp_time + self.speed * (t - self.ramp_time)
        }
    }

    /// Wheel speed at time `t` [m/s].
    #[inline]
    pub fn velocity(&self, t: f64) -> f64 {
        if t < self.ramp_time {
            self.speed * t / self.ramp_time
        } else {
            self.speed
        }
    }

    /// Wheel acceleration at time `t` [m/s²].
    #[inline]
    pub fn acceleration(&self, t: f64) -> f64 {
        if t < self.ramp_time {
            self.speed / self.ramp_time
        } else {
            0.0
        }
    }
}

impl MotionConfig {
    /// Distance travelled over the run, from t = 0 to `end_time` [m].
    pub fn path_length(&self) -> f64 {
        Motion::from_config(self, 0.0).position(self.end_time)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn study_profile_is_continuous_and_covers_the_expected_distance() {
        let cfg = MotionConfig::default();
        let m = Motion::from_config(&cfg, 10.0);
        // 0.5·21·0.2 + 21·0.1 = 4.2 m.
        assert!((m.position(0.3) - 14.2).abs() < 1e-12);
        let eps = 1e-9;
        assert!((m.position(0.2 - eps) - m.position(0.2 + eps)).abs() < 1e-6);
        assert!((m.velocity(0.1) - 10.5).abs() < 1e-12);
        assert_eq!(m.velocity(0.25), 21.0);
    }
}
