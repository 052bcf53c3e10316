//! `[vehicle]` and `[vehicle.bogie]`.

use super::{non_negative, positive};
use crate::config::{BogieConfig, ConfigError, VehicleConfig, VehicleModelKind};

impl VehicleConfig {
    /// Checks every `vehicle` field against its documented range (sprung mass and dead force
    /// after the model's defaults), then `vehicle.bogie` for every model but the single
    /// wheel.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("vehicle.wheel_mass", self.wheel_mass)?;
        positive("vehicle.primary_stiffness", self.primary_stiffness)?;
        non_negative("vehicle.primary_damping", self.primary_damping)?;
        positive("vehicle.sprung_mass", self.sprung_mass())?;
        non_negative("vehicle.dead_force", self.dead_force())?;
        if self.model != VehicleModelKind::SingleWheel {
            self.bogie.validate()?;
        }
        Ok(())
    }
}

impl BogieConfig {
    /// Checks every `vehicle.bogie` field against its documented range (the wheel base
    /// against the frame length).
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("vehicle.bogie.frame_length", self.frame_length)?;
        if self.frame_length > 20.0 {
            return Err(ConfigError::range(
                "vehicle.bogie.frame_length",
                self.frame_length,
                "(0, 20] m",
            ));
        }
        let b = self.wheel_base;
        if !(b.is_finite() && b > 0.0 && b < self.frame_length) {
            return Err(ConfigError::range(
                "vehicle.bogie.wheel_base",
                b,
                format!(
                    "(0, vehicle.bogie.frame_length = {}) m: the wheels sit on the frame",
                    self.frame_length
                ),
            ));
        }
        positive(
            "vehicle.bogie.secondary_stiffness",
            self.secondary_stiffness,
        )?;
        non_negative("vehicle.bogie.secondary_damping", self.secondary_damping)?;
        positive("vehicle.bogie.frame_radius", self.frame_radius)?;
        if self.frame_radius > 1.0 {
            return Err(ConfigError::range(
                "vehicle.bogie.frame_radius",
                self.frame_radius,
                "(0, 1] m",
            ));
        }
        positive(
            "vehicle.bogie.frame_youngs_modulus",
            self.frame_youngs_modulus,
        )?;
        let nu = self.frame_poisson_ratio;
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return Err(ConfigError::range(
                "vehicle.bogie.frame_poisson_ratio",
                nu,
                "(-1, 0.5)",
            ));
        }
        positive("vehicle.bogie.frame_density", self.frame_density)?;
        if !(2..=1024).contains(&self.frame_elements) {
            return Err(ConfigError::range(
                "vehicle.bogie.frame_elements",
                self.frame_elements,
                "2 ..= 1024",
            ));
        }
        Ok(())
    }
}
