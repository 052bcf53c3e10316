//! `[coupling]`.

use crate::config::{ConfigError, CouplingConfig};

impl CouplingConfig {
    /// Checks every `coupling` field against its documented range (`track_threads` only
    /// when given). Whether `placement = "shared_core"` fits the machine is checked when the
    /// run is placed, by [`CouplingConfig::core_plan`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        let h = self.communication_step;
        if !(h.is_finite() && h >= 0.0) {
            return Err(ConfigError::range(
                "coupling.communication_step",
                h,
                "0 (the solver step) or a positive time in s",
            ));
        }
        let ns = h * 1e9;
        if ns > f64::from(u32::MAX) || (ns - ns.round()).abs() > 1e-6 * ns.max(1.0) {
            return Err(ConfigError::range(
                "coupling.communication_step",
                h,
                "a whole number of nanoseconds up to 4.29 s (the handshake carries it in ns)",
            ));
        }
        if !(self.spin_time.is_finite() && (0.0..=0.1).contains(&self.spin_time)) {
            return Err(ConfigError::range(
                "coupling.spin_time",
                self.spin_time,
                "[0, 0.1] s",
            ));
        }
        for (field, v) in [
            ("coupling.peer_timeout", self.peer_timeout),
            ("coupling.connect_timeout", self.connect_timeout),
        ] {
            if !(v.is_finite() && (0.1..=3600.0).contains(&v)) {
                return Err(ConfigError::range(field, v, "[0.1, 3600] s"));
            }
        }
        let share = self.shared_core_main_share;
        if !(share.is_finite() && (0.5..=0.95).contains(&share)) {
            return Err(ConfigError::range(
                "coupling.shared_core_main_share",
                share,
                "[0.5, 0.95]",
            ));
        }
        if let Some(t) = self.track_threads {
            if !(1..=64).contains(&t) {
                return Err(ConfigError::range("coupling.track_threads", t, "1 ..= 64"));
            }
        }
        Ok(())
    }
}
