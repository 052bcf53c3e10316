//! Range checks for [`RunConfig`], run once before any model is built.
//!
//! [`RunConfig::validate`] checks the sections in a fixed order and returns the first
//! violation. Each section checks its own fields in its own `validate`, and is handed, as
//! explicit parameters, what it needs from other sections:
//!
//! | Section | Checks | Context from other sections |
//! |---|---|---|
//! | `name` | [`RunConfig::validate`] (here) | — |
//! | `[track]` | [`TrackConfig::validate`](crate::config::TrackConfig::validate), `validate/track.rs` | — |
//! | `[track.rail]` | [`RailConfig::validate`](crate::config::RailConfig::validate), `validate/track.rs` | — |
//! | `[track.support]` | [`SupportConfig::validate`](crate::config::SupportConfig::validate), `validate/track.rs` | — |
//! | `[track.plane]` | [`PlaneConfig::validate`](crate::config::PlaneConfig::validate), `plane.rs` | track length, sleeper spacing |
//! | `[track.mesh]` | [`MeshConfig::validate`](crate::config::MeshConfig::validate), `validate/track.rs` | `[track.support]` |
//! | `[contact]` | [`ContactConfig::validate`](crate::config::ContactConfig::validate), [`ContactConfig::validate_load`](crate::config::ContactConfig::validate_load), `validate/contact.rs` | `track.model`, the mesh, `vehicle.model` (`contact.load`) |
//! | `[vehicle]`, `[vehicle.bogie]` | [`VehicleConfig::validate`](crate::config::VehicleConfig::validate), [`BogieConfig::validate`](crate::config::BogieConfig::validate), `validate/vehicle.rs` | — |
//! | `[motion]` | [`MotionConfig::validate`](crate::config::MotionConfig::validate), [`MotionConfig::validate_start`](crate::config::MotionConfig::validate_start), `validate/motion.rs` | start position, track length, wheel offsets |
//! | `[integration]` | [`IntegrationConfig::validate`](crate::config::IntegrationConfig::validate), `validate/integration.rs` | — |
//! | `[coupling]` | [`CouplingConfig::validate`](crate::config::CouplingConfig::validate), `validate/coupling.rs` | — |
//! | `[telemetry]`, `[telemetry.ros]` | [`TelemetryConfig::validate`](crate::config::TelemetryConfig::validate), [`RosConfig::validate`](crate::config::RosConfig::validate), `validate/telemetry.rs` | — |
//! | `[analysis]` | [`AnalysisConfig::validate`](crate::config::AnalysisConfig::validate), `validate/analysis.rs` | `[motion]` (window defaults, end time) |
//! | `[receptance]` | [`ReceptanceConfig::validate`](crate::config::ReceptanceConfig::validate), `validate/receptance.rs` | track length, overhang |
//! | `[output]` | [`OutputConfig::validate`](crate::config::OutputConfig::validate), `validate/output.rs` | — |
//! | `[[excitation]]` | [`validate_excitations`](crate::config::excitation::validate_excitations), `excitation.rs` | contact mesh, track span, wheel paths and radius ([`RunConfig::excitation_context`]) |
//!
//! Unknown keys are refused earlier, when the TOML is deserialised (`deny_unknown_fields`).

mod analysis;
mod contact;
mod coupling;
mod integration;
mod motion;
mod output;
mod receptance;
mod telemetry;
mod track;
mod vehicle;

use super::excitation::{validate_excitations, ExcitationContext};
use super::{ContactLoad, RunConfig, SchemeKind, TrackModelKind};
use crate::config::ConfigError;

/// Wheel radius of the beam track's wheel entries without their own [m]: the wheel of the
/// default Hertz constant.
pub const DEFAULT_WHEEL_RADIUS: f64 = 0.46;

fn positive(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::range(field, v, "a finite value > 0"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::range(field, v, "a finite value >= 0"))
    }
}

/// Number of elements of size `h` in `length`, if it is a whole number (to 1e-6 relative).
pub(crate) fn whole_divisions(length: f64, h: f64) -> Option<usize> {
    let n = length / h;
    let r = n.round();
    if (n - r).abs() <= 1e-6 * n.max(1.0) {
        Some(r as usize)
    } else {
        None
    }
}

impl RunConfig {
    /// Checks every field against its documented range. Returns the first violation.
    ///
    /// The order of the sections is part of the behaviour (a config with several bad values
    /// reports the first one in this order), and some checks rely on earlier ones:
    /// - `contact.load` (`validate_load`) comes after `[track]` and `[vehicle]`, whose model
    ///   and mesh it needs;
    /// - the start position (`validate_start_position`) comes after `[track]`,
    ///   `[vehicle]` and `[motion]`, from which it is computed;
    /// - `[telemetry]` runs between `[coupling]` and `[analysis]`, not in the order of the
    ///   fields of [`RunConfig`];
    /// - `[analysis]` and `[receptance]` use `[motion]` and `[track.support]`, checked before.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let support = &self.track.support;
        self.validate_name()?;
        self.track.validate()?;
        self.contact.validate()?;
        self.vehicle.validate()?;
        self.contact
            .validate_load(&self.track, self.vehicle.model)?;
        self.motion.validate()?;
        self.validate_start_position()?;
        self.integration.validate()?;
        self.validate_scheme()?;
        self.coupling.validate()?;
        self.telemetry.validate()?;
        self.analysis.validate(&self.motion)?;
        self.receptance
            .validate(support.supported_length(), support.overhang)?;
        self.output.validate()?;
        self.validate_excitation()
    }

    /// `integration.scheme` against the track model and its load: the modal scheme is the
    /// moving-load beam track's.
    fn validate_scheme(&self) -> Result<(), ConfigError> {
        if self.integration.subcycling_levels > 0 && self.track.model != TrackModelKind::Plane {
            return Err(ConfigError::range(
                "integration.subcycling_levels",
                self.integration.subcycling_levels,
                "0 with track.model = \"beam\" (multi-rate stepping is the plane track's)",
            ));
        }
        let name = match self.integration.scheme {
            SchemeKind::CentralDifference => return Ok(()),
            SchemeKind::Modal => "modal",
            SchemeKind::Newmark => "newmark",
        };
        if self.track.model == TrackModelKind::Plane {
            return Err(ConfigError::range(
                "integration.scheme",
                format!("\"{name}\""),
                format!("\"central_difference\" with track.model = \"plane\" (the {name} scheme is the beam track's)"),
            ));
        }
        if self.contact.load == ContactLoad::Stationary {
            return Err(ConfigError::range(
                "integration.scheme",
                format!("\"{name}\""),
                format!("\"central_difference\" with contact.load = \"stationary\" (the {name} scheme moves the load)"),
            ));
        }
        if self.integration.scheme != SchemeKind::Modal {
            return Ok(());
        }
        // The kept modes must reach well past the band the analysis reports: the static
        // correction errs as (f/f_max)², 25 % at half the limit.
        let need = 2.0 * self.analysis.band[1];
        let f_max = self.integration.modal_max_frequency;
        if need.is_finite() && f_max < need {
            return Err(ConfigError::range(
                "integration.modal_max_frequency",
                format!("{f_max} Hz"),
                format!(
                    "[2 × analysis.band[1] = {need}, 20000] Hz with integration.scheme = \"modal\" (the band the analysis reports must lie below half the modal limit)"
                ),
            ));
        }
        Ok(())
    }

    /// `[[excitation]]`, against the contact mesh, the track and the wheels' paths.
    fn validate_excitation(&self) -> Result<(), ConfigError> {
        if self.excitation.is_empty() {
            return Ok(());
        }
        validate_excitations(&self.excitation, &self.excitation_context())
    }

    /// What the `[[excitation]]` entries are checked and built against.
    pub fn excitation_context(&self) -> ExcitationContext {
        let support = &self.track.support;
        let plane = self.track.model == TrackModelKind::Plane;
        let x0 = self.start_x();
        let path = self.path_length();
        ExcitationContext {
            element_size: if plane {
                self.track.plane.contact_element_size
            } else {
                self.track.mesh.element_size
            },
            track: (
                -support.overhang,
                support.supported_length() + support.overhang,
            ),
            paths: self
                .vehicle
                .wheel_offsets()
                .iter()
                .map(|o| (x0 + o, x0 + o + path))
                .collect(),
            wheel_radius: if plane {
                self.track.plane.wheel.radius
            } else {
                DEFAULT_WHEEL_RADIUS
            },
            plane,
        }
    }

    /// `name`: non-empty, letters, digits, `_`, `-`, `.` (it names the run folder).
    fn validate_name(&self) -> Result<(), ConfigError> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        {
            return Err(ConfigError::range(
                "name",
                format!("{:?}", self.name),
                "a non-empty name of letters, digits, '_', '-', '.'",
            ));
        }
        Ok(())
    }

    /// The resolved start position ([`RunConfig::start_x`]) and the path of every wheel on
    /// the supported track: spans `[motion]`, `[vehicle]` (wheel offsets) and `[track]`
    /// (length). Needs those three sections valid.
    fn validate_start_position(&self) -> Result<(), ConfigError> {
        // A path longer than the whole track is the track's fault (too few bays for the run),
        // not the start position's.
        let support = &self.track.support;
        let offsets = self.vehicle.wheel_offsets();
        let spread = offsets.iter().copied().fold(0.0, f64::max)
            - offsets.iter().copied().fold(0.0, f64::min);
        let need = self.path_length() + spread;
        let length = support.supported_length();
        if need > length {
            let bays = (need / support.sleeper_spacing * (1.0 - 1e-12)).ceil();
            let what = format!(
                "the wheels travel {need:.3} m (motion.speed, motion.end_time{}) and the \
                 supported track is {length:.3} m long",
                if spread > 0.0 {
                    ", plus the wheel base"
                } else {
                    ""
                },
            );
            let max = super::ranges::BAYS.hi;
            return Err(if bays <= max {
                ConfigError::range(
                    "track.support.bays",
                    support.bays,
                    format!("at least {bays} here: {what}; add bays or shorten the run"),
                )
            } else {
                ConfigError::range(
                    "motion.end_time",
                    self.motion.end_time,
                    format!(
                        "a run whose path fits on the longest track ({max} bays): {what}; \
                         shorten motion.end_time or lower motion.speed"
                    ),
                )
            });
        }
        self.motion.validate_start(
            self.start_x(),
            self.track.support.supported_length(),
            &self.vehicle.wheel_offsets(),
        )
    }
}
