//! `[contact]`.

use super::positive;
use crate::config::{ConfigError, ContactConfig};

impl ContactConfig {
    /// Checks every `contact` field against its documented range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("contact.hertz_constant", self.hertz_constant)?;
        let patch = self.patch_length;
        if !(patch.is_finite() && (0.0..=0.1).contains(&patch)) {
            return Err(ConfigError::range(
                "contact.patch_length",
                patch,
                "[0, 0.1] m",
            ));
        }
        Ok(())
    }
}
