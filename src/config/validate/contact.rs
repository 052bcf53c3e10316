//! `[contact]`.

use super::whole_divisions;
use crate::config::ranges::HERTZ_CONSTANT;
use crate::config::{
    ConfigError, ContactConfig, ContactLoad, TrackConfig, TrackModelKind, VehicleModelKind,
    STATIONARY_POINTS_RANGE,
};

impl ContactConfig {
    /// Checks every `contact` field against its documented range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        HERTZ_CONSTANT.check(self.hertz_constant)?;
        let patch = self.patch_length;
        if !(patch.is_finite() && (0.0..=0.1).contains(&patch)) {
            return Err(ConfigError::range(
                "contact.patch_length",
                patch,
                "[0, 0.1] m",
            ));
        }
        let n = self.stationary_points;
        if !STATIONARY_POINTS_RANGE.contains(&n) {
            return Err(ConfigError::range(
                "contact.stationary_points",
                n,
                format!(
                    "{} ..= {} load points per sleeper span",
                    STATIONARY_POINTS_RANGE.start(),
                    STATIONARY_POINTS_RANGE.end()
                ),
            ));
        }
        Ok(())
    }

    /// `contact.load` against the track and the vehicle it needs (after both are checked):
    /// the `"stationary"` load is a model of the beam track under one wheel, and its load
    /// points sit on distinct rail nodes, so a span needs at least `stationary_points`
    /// elements.
    pub fn validate_load(
        &self,
        track: &TrackConfig,
        vehicle: VehicleModelKind,
    ) -> Result<(), ConfigError> {
        if self.load != ContactLoad::Stationary {
            return Ok(());
        }
        let value = "\"stationary\"";
        if track.model != TrackModelKind::Beam {
            return Err(ConfigError::range(
                "contact.load",
                value,
                "\"moving\" with track.model = \"plane\" (the stationary load is a model of the \
                 beam track's point contact; the plane track's wheel rolls in its mesh)",
            ));
        }
        if vehicle != VehicleModelKind::SingleWheel {
            return Err(ConfigError::range(
                "contact.load",
                value,
                format!(
                    "\"moving\" with vehicle.model = {:?}: the stationary load carries one wheel \
                     (vehicle.model = \"single_wheel\"); two wheels would each load the other's \
                     copies at points that do not follow them",
                    vehicle_name(vehicle)
                ),
            ));
        }
        let n = self.stationary_points;
        let per_span =
            whole_divisions(track.support.sleeper_spacing, track.mesh.element_size).unwrap_or(0);
        if n > per_span {
            return Err(ConfigError::range(
                "contact.stationary_points",
                n,
                format!(
                    "at most the {per_span} rail elements of a sleeper span \
                     (track.support.sleeper_spacing / track.mesh.element_size) with \
                     contact.load = \"stationary\": the load points sit on distinct rail nodes"
                ),
            ));
        }
        Ok(())
    }
}

fn vehicle_name(v: VehicleModelKind) -> &'static str {
    match v {
        VehicleModelKind::SingleWheel => "single_wheel",
        VehicleModelKind::Bogie => "bogie",
        VehicleModelKind::TwoSingleWheels => "two_single_wheels",
    }
}
