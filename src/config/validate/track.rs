//! `[track]` and its sub-sections `[track.rail]`, `[track.support]` and `[track.mesh]`
//! (`[track.plane]` checks itself, in `plane.rs`).

use super::{non_negative, whole_divisions};
use crate::config::ranges::{
    BALLAST_DAMPING, BALLAST_STIFFNESS, BAYS, ELEMENT_SIZE, PAD_DAMPING, PAD_STIFFNESS, RAIL_AREA,
    RAIL_DENSITY, RAIL_MASS_DAMPING, RAIL_SECOND_MOMENT, RAIL_SHEAR_COEFFICIENT,
    RAIL_SHEAR_MODULUS, RAIL_YOUNGS_MODULUS, SLEEPER_MASS, SLEEPER_SPACING,
};
use crate::config::{
    ConfigError, MeshConfig, RailConfig, SupportConfig, TrackConfig, TrackModelKind,
};

/// Upper bound on the rail element count, to refuse configs that cannot fit in memory.
const MAX_RAIL_ELEMENTS: usize = 2_000_000;

impl TrackConfig {
    /// Checks the sub-sections in this order: rail, support, plane (bounded by the sleeper
    /// spacing, and with `model = "plane"` by the supported length; `railvib mesh` and
    /// `contact` build the plane model from any config, but a beam run's track length does
    /// not bound a plane section it never reads), mesh (against the support). Returns the
    /// first violation.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let s = &self.support;
        self.rail.validate()?;
        s.validate()?;
        let length = if self.model == TrackModelKind::Plane {
            s.supported_length()
        } else {
            f64::INFINITY
        };
        self.plane.validate(length, s.sleeper_spacing)?;
        self.mesh.validate(s)
    }
}

impl RailConfig {
    /// Checks every `track.rail` field against its documented range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        RAIL_YOUNGS_MODULUS.check(self.youngs_modulus)?;
        RAIL_SHEAR_MODULUS.check(self.shear_modulus)?;
        RAIL_DENSITY.check(self.density)?;
        RAIL_AREA.check(self.area)?;
        RAIL_SECOND_MOMENT.check(self.second_moment)?;
        RAIL_SHEAR_COEFFICIENT.check(self.shear_coefficient)?;
        RAIL_MASS_DAMPING.check(self.mass_damping)
    }
}

impl SupportConfig {
    /// Checks every `track.support` field against its documented range. That the overhang is
    /// a whole number of rail elements is checked by [`MeshConfig::validate`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        SLEEPER_SPACING.check(self.sleeper_spacing)?;
        if !BAYS.contains(self.bays as f64) {
            return Err(ConfigError::range(
                BAYS.field,
                self.bays,
                format!("{} ..= {}", BAYS.lo, BAYS.hi),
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
        PAD_STIFFNESS.check(self.pad_stiffness)?;
        PAD_DAMPING.check(self.pad_damping)?;
        SLEEPER_MASS.check(self.sleeper_mass)?;
        BALLAST_STIFFNESS.check(self.ballast_stiffness)?;
        BALLAST_DAMPING.check(self.ballast_damping)
    }
}

impl MeshConfig {
    /// Checks `track.mesh.element_size` against the (already checked) `support`: at most the
    /// sleeper spacing, a whole number of elements per bay and in the overhang (reported as
    /// `track.support.overhang`), at most 2 000 000 rail elements in all.
    pub fn validate(&self, support: &SupportConfig) -> Result<(), ConfigError> {
        let s = support;
        let h = self.element_size;
        ELEMENT_SIZE.check(h)?;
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
