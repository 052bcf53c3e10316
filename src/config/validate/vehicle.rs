//! `[vehicle]` and `[vehicle.bogie]`.

use crate::config::ranges::{
    DEAD_FORCE, FRAME_DENSITY, FRAME_LENGTH, FRAME_RADIUS, FRAME_YOUNGS_MODULUS, PRIMARY_DAMPING,
    PRIMARY_STIFFNESS, SECONDARY_DAMPING, SECONDARY_STIFFNESS, SPRUNG_MASS, WHEEL_MASS,
};
use crate::config::{BogieConfig, ConfigError, VehicleConfig, VehicleModelKind};

impl VehicleConfig {
    /// Checks every `vehicle` field against its documented range (sprung mass and dead force
    /// after the model's defaults), then `vehicle.bogie` for every model but the single
    /// wheel.
    pub fn validate(&self) -> Result<(), ConfigError> {
        WHEEL_MASS.check(self.wheel_mass)?;
        PRIMARY_STIFFNESS.check(self.primary_stiffness)?;
        PRIMARY_DAMPING.check(self.primary_damping)?;
        SPRUNG_MASS.check(self.sprung_mass())?;
        DEAD_FORCE.check(self.dead_force())?;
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
        FRAME_LENGTH.check(self.frame_length)?;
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
        SECONDARY_STIFFNESS.check(self.secondary_stiffness)?;
        SECONDARY_DAMPING.check(self.secondary_damping)?;
        FRAME_RADIUS.check(self.frame_radius)?;
        FRAME_YOUNGS_MODULUS.check(self.frame_youngs_modulus)?;
        let nu = self.frame_poisson_ratio;
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return Err(ConfigError::range(
                "vehicle.bogie.frame_poisson_ratio",
                nu,
                "(-1, 0.5)",
            ));
        }
        FRAME_DENSITY.check(self.frame_density)?;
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
