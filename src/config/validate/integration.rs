//! `[integration]`.

use crate::config::ranges::{
    GRAVITY_ACCELERATION, MAX_SUBCYCLING_LEVELS, MODAL_DEFAULT_TIME_STEP, MODAL_MAX_FREQUENCY,
    MODAL_MAX_TIME_STEP, NEWMARK_DEFAULT_TIME_STEP, NEWMARK_MAX_TIME_STEP, TIME_STEP,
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
            let limit = match self.scheme {
                SchemeKind::Modal => Some(("modal", MODAL_MAX_TIME_STEP, MODAL_DEFAULT_TIME_STEP)),
                SchemeKind::Newmark => {
                    Some(("newmark", NEWMARK_MAX_TIME_STEP, NEWMARK_DEFAULT_TIME_STEP))
                }
                SchemeKind::CentralDifference => None,
            };
            if let Some((name, max, default)) = limit {
                if dt > max && !self.beyond_accuracy_limit {
                    return Err(ConfigError::range(
                        "integration.time_step",
                        format!("{dt:e} s"),
                        format!(
                            "(0, {max:e}] s with integration.scheme = \"{name}\" (its accuracy \
                             limit; unset it for {default:e} s, or set integration.beyond_accuracy_limit = true for an \
                             accuracy study)"
                        ),
                    ));
                }
            }
        }
        MODAL_MAX_FREQUENCY.check(self.modal_max_frequency)?;
        // Hilber–Hughes–Taylor's unconditionally stable, second-order range.
        let (lo, hi) = crate::config::ranges::HHT_ALPHA_RANGE;
        if !(self.hht_alpha >= lo && self.hht_alpha <= hi) {
            return Err(ConfigError::range(
                "integration.hht_alpha",
                self.hht_alpha,
                "[-1/3, 0]",
            ));
        }
        GRAVITY_ACCELERATION.check(self.gravity_acceleration)?;
        if !(1..=64).contains(&self.threads) {
            return Err(ConfigError::range(
                "integration.threads",
                self.threads,
                "1 ..= 64",
            ));
        }
        if self.subcycling_levels > MAX_SUBCYCLING_LEVELS {
            return Err(ConfigError::range(
                "integration.subcycling_levels",
                self.subcycling_levels,
                format!("0 ..= {MAX_SUBCYCLING_LEVELS}"),
            ));
        }
        Ok(())
    }
}
