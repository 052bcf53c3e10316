//! `[integration]`.

use crate::config::ranges::{
    GRAVITY_ACCELERATION, MODAL_DEFAULT_TIME_STEP, MODAL_MAX_FREQUENCY, MODAL_MAX_TIME_STEP,
    TIME_STEP,
};
use crate::config::{ConfigError, IntegrationConfig, SchemeKind};

impl IntegrationConfig {
    /// Checks every `integration` field against its documented range (the time step only
    /// when given; its stable limit is the model's, checked when the model is built).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let sf = self.safety_factor;
        if !(sf.is_finite() && sf > 0.0 && sf <= 1.0) {
            return Err(ConfigError::range(
                "integration.safety_factor",
                sf,
                "(0, 1]",
            ));
        }
        if let Some(dt) = self.time_step {
            TIME_STEP.check(dt)?;
            if self.scheme == SchemeKind::Modal && dt > MODAL_MAX_TIME_STEP {
                return Err(ConfigError::range(
                    "integration.time_step",
                    format!("{dt:e} s"),
                    format!(
                        "(0, {MODAL_MAX_TIME_STEP:e}] s with integration.scheme = \"modal\" (its \
                         accuracy limit; unset it for {MODAL_DEFAULT_TIME_STEP:e} s)"
                    ),
                ));
            }
        }
        MODAL_MAX_FREQUENCY.check(self.modal_max_frequency)?;
        GRAVITY_ACCELERATION.check(self.gravity_acceleration)?;
        if !(1..=64).contains(&self.threads) {
            return Err(ConfigError::range(
                "integration.threads",
                self.threads,
                "1 ..= 64",
            ));
        }
        Ok(())
    }
}
