//! The stable step of the central-difference scheme.

use crate::config::ConfigError;

/// Critical step `2/√λ_max` [s] for the eigenvalue bound `lambda_max` [1/s²].
pub fn critical_step(lambda_max: f64) -> f64 {
    2.0 / lambda_max.sqrt()
}

/// The step to use: `time_step` if given (checked against `limit`), else `limit·safety`.
pub fn choose_step(limit: f64, safety: f64, time_step: Option<f64>) -> Result<f64, ConfigError> {
    match time_step {
        Some(dt) if dt > limit => Err(ConfigError::range(
            "integration.time_step",
            format!("{dt:e} s"),
            format!(
                "(0, {limit:.6e}] s, the stable limit of this model (unset it to use {:.6e} s = limit × integration.safety_factor)",
                limit * safety
            ),
        )),
        Some(dt) => Ok(dt),
        None => Ok(limit * safety),
    }
}
