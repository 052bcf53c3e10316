//! `[track]` and its sub-sections `[track.rail]`, `[track.support]` and `[track.mesh]`
//! (`[track.plane]` checks itself, in `plane.rs`).

use super::{non_negative, positive, whole_divisions};
use crate::config::{ConfigError, MeshConfig, RailConfig, SupportConfig, TrackConfig};

/// Upper bound on the rail element count, to refuse configs that cannot fit in memory.
const MAX_RAIL_ELEMENTS: usize = 20_000_000;

impl TrackConfig {
    /// Checks the sub-sections in this order: rail, support, plane (bounded by the supported
    /// length and the sleeper spacing), mesh (against the support). The plane section is
    /// checked whatever the track model. Returns the first violation.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let s = &self.support;
        self.rail.validate()?;
        s.validate()?;
        self.plane
            .validate(s.supported_length(), s.sleeper_spacing)?;
        self.mesh.validate(s)
    }
}

impl RailConfig {
    /// Checks every `track.rail` field against its documented range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("track.rail.youngs_modulus", self.youngs_modulus)?;
        positive("track.rail.shear_modulus", self.shear_modulus)?;
        positive("track.rail.density", self.density)?;
        positive("track.rail.area", self.area)?;
        positive("track.rail.second_moment", self.second_moment)?;
        let kappa = self.shear_coefficient;
        if !(kappa.is_finite() && kappa > 0.0 && kappa <= 1.0) {
            return Err(ConfigError::range(
                "track.rail.shear_coefficient",
                kappa,
                "(0, 1]",
            ));
        }
        non_negative("track.rail.mass_damping", self.mass_damping)
    }
}

impl SupportConfig {
    /// Checks every `track.support` field against its documented range. That the overhang is
    /// a whole number of rail elements is checked by [`MeshConfig::validate`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("track.support.sleeper_spacing", self.sleeper_spacing)?;
        if !(2..=100_000).contains(&self.bays) {
            return Err(ConfigError::range(
                "track.support.bays",
                self.bays,
                "2 ..= 100000",
            ));
        }
        non_negative("track.support.overhang", self.overhang)?;
        if self.overhang > 10.0 * self.sleeper_spacing {
            return Err(ConfigError::range(
                "track.support.overhang",
                self.overhang,
                format!(
                    "0 ..= {} (10 sleeper spacings)",
                    10.0 * self.sleeper_spacing
                ),
            ));
        }
        positive("track.support.pad_stiffness", self.pad_stiffness)?;
        non_negative("track.support.pad_damping", self.pad_damping)?;
        positive("track.support.sleeper_mass", self.sleeper_mass)?;
        positive("track.support.ballast_stiffness", self.ballast_stiffness)?;
        non_negative("track.support.ballast_damping", self.ballast_damping)
    }
}

impl MeshConfig {
    /// Checks `track.mesh.element_size` against the (already checked) `support`: at most the
    /// sleeper spacing, a whole number of elements per bay and in the overhang (reported as
    /// `track.support.overhang`), at most 20 000 000 rail elements in all.
    pub fn validate(&self, support: &SupportConfig) -> Result<(), ConfigError> {
        let s = support;
        let h = self.element_size;
        positive("track.mesh.element_size", h)?;
        if h > s.sleeper_spacing {
            return Err(ConfigError::range(
                "track.mesh.element_size",
                h,
                format!("<= track.support.sleeper_spacing = {}", s.sleeper_spacing),
            ));
        }
        let per_bay = whole_divisions(s.sleeper_spacing, h).ok_or_else(|| {
            let n = (s.sleeper_spacing / h).round().max(1.0);
            ConfigError::range(
                "track.mesh.element_size",
                h,
                format!(
                    "a size that divides track.support.sleeper_spacing = {} into whole elements, e.g. {:.6e} ({} per bay)",
                    s.sleeper_spacing,
                    s.sleeper_spacing / n,
                    n
                ),
            )
        })?;
        if s.overhang > 0.0 && whole_divisions(s.overhang, h).is_none() {
            return Err(ConfigError::range(
                "track.support.overhang",
                s.overhang,
                format!("a whole multiple of track.mesh.element_size = {h}"),
            ));
        }
        let n_el = per_bay
            .saturating_mul(s.bays)
            .saturating_add(2 * (s.overhang / h).round() as usize);
        if n_el > MAX_RAIL_ELEMENTS {
            return Err(ConfigError::range(
                "track.mesh.element_size",
                h,
                format!("a size giving at most {MAX_RAIL_ELEMENTS} rail elements (this one gives {n_el})"),
            ));
        }
        Ok(())
    }
}
