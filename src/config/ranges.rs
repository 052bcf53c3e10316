//! The physical range of every scalar field, in one table: what validation checks, what the
//! error names, and what the tests sweep ([`ALL`]).
//!
//! A range is physically sensible rather than merely positive: a rail with a density of
//! 1e-308 kg/m³ or a Hertz constant of 1e308 N/m^1.5 passes `> 0` but gives a stable step of
//! attoseconds and a run that can never finish. The bounds below are wide (one to three
//! decades around any real track, vehicle or material) and close enough that the models stay
//! well conditioned inside them. What a combination of in-range values costs is bounded
//! separately, once the model's step is known ([`check_run_size`]).
//!
//! Integer fields with their own small ranges (bays, threads, harmonics, …) are checked where
//! their section is; the ones with physical meaning are listed here too, as [`Bound`]s with
//! whole-number limits.

use super::ConfigError;

/// The closed or half-open interval a scalar field must lie in, with its unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// Dotted path of the field, e.g. `track.rail.density`.
    pub field: &'static str,
    /// Lower limit.
    pub lo: f64,
    /// Upper limit (inclusive).
    pub hi: f64,
    /// True if the lower limit itself is excluded (`(lo, hi]`).
    pub lo_open: bool,
    /// Unit as written in the error and the docs (`""` for a pure number).
    pub unit: &'static str,
}

impl Bound {
    /// The allowed interval in words, e.g. `[100, 3e4] kg/m³`.
    pub fn allowed(&self) -> String {
        let open = if self.lo_open { "(" } else { "[" };
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!("{open}{}, {}]{unit}", show(self.lo), show(self.hi))
    }

    /// True if `v` lies in the interval (NaN never does).
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        v.is_finite() && above && v <= self.hi
    }

    /// `Ok` if `v` lies in the interval, else the error naming the field, the value and the
    /// interval.
    pub fn check(&self, v: f64) -> Result<(), ConfigError> {
        if self.contains(v) {
            Ok(())
        } else {
            Err(ConfigError::range(self.field, v, self.allowed()))
        }
    }

    /// A value just outside the interval above it (for tests and the config fuzzer).
    pub fn above(&self) -> f64 {
        if self.hi == 0.0 {
            1.0
        } else {
            self.hi * 10.0
        }
    }

    /// A value just outside the interval below it.
    pub fn below(&self) -> f64 {
        if self.lo > 0.0 {
            self.lo / 10.0
        } else if self.lo == 0.0 {
            if self.lo_open {
                0.0
            } else {
                -1.0
            }
        } else {
            self.lo * 10.0
        }
    }
}

/// A number as an error message shows it: plain in [0.001, 1e5), in exponent form otherwise
/// (1e308 is `1e308`, not 309 digits).
pub fn show(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-3..1e5).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

macro_rules! bounds {
    ($($(#[$doc:meta])* $name:ident = $field:literal, $open:tt $lo:expr, $hi:expr, $unit:literal;)*) => {
        $(
            $(#[$doc])*
            pub const $name: Bound = Bound {
                field: $field,
                lo: $lo,
                hi: $hi,
                lo_open: bounds!(@open $open),
                unit: $unit,
            };
        )*
        /// Every bound of this table, in the order of the config's sections.
        pub const ALL: &[Bound] = &[$($name),*];
    };
    (@open open) => { true };
    (@open closed) => { false };
}

bounds! {
    /// `track.rail.youngs_modulus` [Pa]: polymers to beyond any steel.
    RAIL_YOUNGS_MODULUS = "track.rail.youngs_modulus", closed 1e9, 1e13, "Pa";
    /// `track.rail.shear_modulus` [Pa].
    RAIL_SHEAR_MODULUS = "track.rail.shear_modulus", closed 1e8, 1e13, "Pa";
    /// `track.rail.density` [kg/m³]: foams to beyond the densest metals.
    RAIL_DENSITY = "track.rail.density", closed 100.0, 3e4, "kg/m³";
    /// `track.rail.area` [m²]: 10 cm² … 0.1 m² (UIC60: 76.7 cm²).
    RAIL_AREA = "track.rail.area", closed 1e-5, 0.1, "m²";
    /// `track.rail.second_moment` [m⁴] (UIC60: 3.06e-5).
    RAIL_SECOND_MOMENT = "track.rail.second_moment", closed 1e-9, 1e-2, "m⁴";
    /// `track.rail.shear_coefficient` [-].
    RAIL_SHEAR_COEFFICIENT = "track.rail.shear_coefficient", closed 0.05, 1.0, "";
    /// `track.rail.mass_damping` [1/s].
    RAIL_MASS_DAMPING = "track.rail.mass_damping", closed 0.0, 1e4, "1/s";
    /// `track.support.sleeper_spacing` [m].
    SLEEPER_SPACING = "track.support.sleeper_spacing", closed 0.1, 5.0, "m";
    /// `track.support.bays` [-]: a kilometre of track at most (the wheel travels a few metres;
    /// the model's cost and memory grow with the bays).
    BAYS = "track.support.bays", closed 2.0, 1000.0, "";
    /// `track.support.pad_stiffness` [N/m].
    PAD_STIFFNESS = "track.support.pad_stiffness", closed 1e5, 1e11, "N/m";
    /// `track.support.pad_damping` [N·s/m].
    PAD_DAMPING = "track.support.pad_damping", closed 0.0, 1e7, "N·s/m";
    /// `track.support.sleeper_mass` [kg].
    SLEEPER_MASS = "track.support.sleeper_mass", closed 1.0, 1e4, "kg";
    /// `track.support.ballast_stiffness` [N/m].
    BALLAST_STIFFNESS = "track.support.ballast_stiffness", closed 1e5, 1e11, "N/m";
    /// `track.support.ballast_damping` [N·s/m].
    BALLAST_DAMPING = "track.support.ballast_damping", closed 0.0, 1e7, "N·s/m";
    /// `track.mesh.element_size` [m]: 0.1 mm … the sleeper spacing's upper bound (it must also
    /// divide the spacing).
    ELEMENT_SIZE = "track.mesh.element_size", closed 1e-4, 5.0, "m";
    /// `contact.hertz_constant` [N/m^1.5] (0.46 m wheel on UIC60: 9.37e10).
    HERTZ_CONSTANT = "contact.hertz_constant", closed 1e9, 1e13, "N/m^1.5";
    /// `vehicle.wheel_mass` [kg].
    WHEEL_MASS = "vehicle.wheel_mass", closed 1.0, 1e4, "kg";
    /// `vehicle.primary_stiffness` [N/m].
    PRIMARY_STIFFNESS = "vehicle.primary_stiffness", closed 1e3, 1e10, "N/m";
    /// `vehicle.primary_damping` [N·s/m].
    PRIMARY_DAMPING = "vehicle.primary_damping", closed 0.0, 1e7, "N·s/m";
    /// `vehicle.sprung_mass` [kg].
    SPRUNG_MASS = "vehicle.sprung_mass", closed 1.0, 1e6, "kg";
    /// `vehicle.dead_force` [N]: up to 10 MN (a hundred times a heavy-haul wheel load).
    DEAD_FORCE = "vehicle.dead_force", closed 0.0, 1e7, "N";
    /// `vehicle.bogie.secondary_stiffness` [N/m].
    SECONDARY_STIFFNESS = "vehicle.bogie.secondary_stiffness", closed 1e3, 1e10, "N/m";
    /// `vehicle.bogie.secondary_damping` [N·s/m].
    SECONDARY_DAMPING = "vehicle.bogie.secondary_damping", closed 0.0, 1e7, "N·s/m";
    /// `vehicle.bogie.frame_length` [m].
    FRAME_LENGTH = "vehicle.bogie.frame_length", open 0.0, 20.0, "m";
    /// `vehicle.bogie.frame_radius` [m].
    FRAME_RADIUS = "vehicle.bogie.frame_radius", closed 1e-3, 1.0, "m";
    /// `vehicle.bogie.frame_youngs_modulus` [Pa]: up to 1e15, far beyond steel, so that a frame
    /// can stand for a rigid one in comparisons.
    FRAME_YOUNGS_MODULUS = "vehicle.bogie.frame_youngs_modulus", closed 1e9, 1e15, "Pa";
    /// `vehicle.bogie.frame_density` [kg/m³].
    FRAME_DENSITY = "vehicle.bogie.frame_density", closed 100.0, 3e4, "kg/m³";
    /// `motion.speed` [m/s]: standing to 200 m/s (720 km/h, beyond the rail speed record).
    SPEED = "motion.speed", closed 0.0, 200.0, "m/s";
    /// `motion.end_time` [s].
    END_TIME = "motion.end_time", open 0.0, 100.0, "s";
    /// `integration.time_step` [s] (and at most the model's stable limit).
    TIME_STEP = "integration.time_step", closed 1e-9, 1e-3, "s";
    /// `integration.modal_max_frequency` [Hz]: from 2 kHz, above the 600–1200 Hz band the
    /// analysis reports (with room for the contact resonance), to 20 kHz.
    MODAL_MAX_FREQUENCY = "integration.modal_max_frequency", closed 2000.0, 20000.0, "Hz";
    /// `integration.gravity_acceleration` [m/s²].
    GRAVITY_ACCELERATION = "integration.gravity_acceleration", open 0.0, 100.0, "m/s²";
    /// `output.timeseries_rate` [Hz]: any rate above 1/Δt records every step (the recorders'
    /// memory is bounded by [`check_run_size`]).
    TIMESERIES_RATE = "output.timeseries_rate", open 0.0, 1e12, "Hz";
    /// `output.spectrum_max_frequency` [Hz].
    SPECTRUM_MAX_FREQUENCY = "output.spectrum_max_frequency", open 0.0, 1e7, "Hz";
    /// `receptance.force_amplitude` [N].
    FORCE_AMPLITUDE = "receptance.force_amplitude", open 0.0, 1e7, "N";
    /// `track.plane.head_height` [m]. The plane's lengths start at 1 mm: thinner parts are
    /// not a rail, pad, sleeper or wheel, and below ~1e-13 m the fuzzed configs made the
    /// static stiffness singular.
    PLANE_HEAD_HEIGHT = "track.plane.head_height", closed 1e-3, 0.5, "m";
    /// `track.plane.head_width` [m].
    PLANE_HEAD_WIDTH = "track.plane.head_width", closed 1e-3, 0.5, "m";
    /// `track.plane.web_height` [m].
    PLANE_WEB_HEIGHT = "track.plane.web_height", closed 1e-3, 0.5, "m";
    /// `track.plane.web_width` [m].
    PLANE_WEB_WIDTH = "track.plane.web_width", closed 1e-3, 0.5, "m";
    /// `track.plane.foot_height` [m].
    PLANE_FOOT_HEIGHT = "track.plane.foot_height", closed 1e-3, 0.5, "m";
    /// `track.plane.foot_width` [m].
    PLANE_FOOT_WIDTH = "track.plane.foot_width", closed 1e-3, 0.5, "m";
    /// `track.plane.pad_depth` [m].
    PLANE_PAD_DEPTH = "track.plane.pad_depth", closed 1e-3, 1.0, "m";
    /// `track.plane.pad_youngs_modulus` [Pa].
    PLANE_PAD_YOUNGS_MODULUS = "track.plane.pad_youngs_modulus", closed 1e5, 1e12, "Pa";
    /// `track.plane.pad_density` [kg/m³].
    PLANE_PAD_DENSITY = "track.plane.pad_density", closed 10.0, 3e4, "kg/m³";
    /// `track.plane.sleeper_height` [m].
    PLANE_SLEEPER_HEIGHT = "track.plane.sleeper_height", closed 1e-3, 1.0, "m";
    /// `track.plane.sleeper_depth` [m].
    PLANE_SLEEPER_DEPTH = "track.plane.sleeper_depth", closed 1e-3, 5.0, "m";
    /// `track.plane.sleeper_youngs_modulus` [Pa].
    PLANE_SLEEPER_YOUNGS_MODULUS = "track.plane.sleeper_youngs_modulus", closed 1e6, 1e12, "Pa";
    /// `track.plane.sleeper_density` [kg/m³].
    PLANE_SLEEPER_DENSITY = "track.plane.sleeper_density", closed 100.0, 3e4, "kg/m³";
    /// `track.plane.wheel.rim_depth` [m].
    WHEEL_RIM_DEPTH = "track.plane.wheel.rim_depth", closed 1e-3, 0.5, "m";
    /// `track.plane.wheel.rim_thickness` [m].
    WHEEL_RIM_THICKNESS = "track.plane.wheel.rim_thickness", closed 1e-3, 0.5, "m";
    /// `track.plane.wheel.web_thickness` [m].
    WHEEL_WEB_THICKNESS = "track.plane.wheel.web_thickness", closed 1e-3, 0.5, "m";
    /// `track.plane.wheel.hub_thickness` [m].
    WHEEL_HUB_THICKNESS = "track.plane.wheel.hub_thickness", closed 1e-3, 0.5, "m";
    /// `track.plane.wheel.axle_radius` [m].
    WHEEL_AXLE_RADIUS = "track.plane.wheel.axle_radius", closed 1e-3, 0.5, "m";
    /// `track.plane.wheel.axle_mass` [kg].
    WHEEL_AXLE_MASS = "track.plane.wheel.axle_mass", closed 0.0, 1e4, "kg";
}

/// Most solver steps a run may take: 2·10⁸, 500 times the default beam case and 100 times the
/// plane's (a beam run of this length takes about ten minutes, a plane run days).
pub const MAX_SOLVER_STEPS: u64 = 200_000_000;

/// Most elements of the plane model, track and wheels together: 500 000, 5.5 times the
/// study's single-wheel model (91 119). Its set-up (assembly, static solve) takes about 11 kB
/// and 30–45 µs per element on the 2-core machine, so this is ≈ 5.5 GB and 20 s before the
/// first step; a finer mesh is refused, naming the element sizes, before it is assembled.
pub const MAX_PLANE_ELEMENTS: usize = 500_000;

/// The highest `integration.subcycling_levels`: elements at up to 2⁶ = 64 Δt.
pub const MAX_SUBCYCLING_LEVELS: usize = 6;

/// Most memory a run's recorders may reserve up front [bytes]: 4 GiB.
pub const MAX_RECORDER_BYTES: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;

/// Bytes per recorded row of `timeseries.csv` and per step of the analysis window, per wheel:
/// the recorder's row (11 values) and the vehicle recorder's columns (up to 16 per wheel); the
/// window's per-step signals (force, wheel, rail, contact length, pressure, position,
/// irregularity, contact state).
const ROW_BYTES_PER_WHEEL: f64 = 8.0 * (11.0 + 16.0);
const WINDOW_BYTES_PER_WHEEL: f64 = 8.0 * 7.0 + 1.0;

/// What a run of `n_steps` solver steps of `dt` [s] for `n_wheels` wheels costs, checked
/// against [`MAX_SOLVER_STEPS`] and [`MAX_RECORDER_BYTES`] before any stepping. The step
/// count's error blames `integration.time_step` when it is given, else the fields that set the
/// model's stable step.
pub fn check_run_size(
    cfg: &super::RunConfig,
    dt: f64,
    n_steps: u64,
    n_wheels: usize,
) -> Result<(), ConfigError> {
    let end = cfg.motion.end_time;
    let cause = if cfg.integration.time_step.is_some() {
        "integration.time_step".to_string()
    } else {
        format!(
            "the model's stable step {} s, which the stiffest and lightest parts set (rail \
             density and moduli, track.mesh.element_size, contact.hertz_constant, the plane \
             mesh)",
            show(dt)
        )
    };
    if !(dt.is_finite() && dt > 0.0) || n_steps > MAX_SOLVER_STEPS {
        return Err(ConfigError::range(
            "motion.end_time",
            end,
            format!(
                "a run of at most {MAX_SOLVER_STEPS} solver steps: {} s over steps of {} s is \
                 {n_steps} steps; shorten motion.end_time or lengthen the step ({cause})",
                show(end),
                show(dt)
            ),
        ));
    }
    let rows = (end * cfg.output.timeseries_rate).min(n_steps as f64) + 1.0;
    let window = {
        let (w0, w1) = cfg.analysis.window(&cfg.motion);
        ((w1 - w0) / dt).ceil() + 2.0
    };
    let wheels = n_wheels.max(1) as f64;
    let bytes = wheels * (rows * ROW_BYTES_PER_WHEEL + window * WINDOW_BYTES_PER_WHEEL);
    if bytes > MAX_RECORDER_BYTES {
        let gib = |b: f64| b / (1024.0 * 1024.0 * 1024.0);
        let (field, value, fix) = if rows * ROW_BYTES_PER_WHEEL > window * WINDOW_BYTES_PER_WHEEL {
            (
                "output.timeseries_rate",
                cfg.output.timeseries_rate,
                "lower output.timeseries_rate or shorten motion.end_time",
            )
        } else {
            (
                "analysis.window_start",
                cfg.analysis.window(&cfg.motion).0,
                "shorten the analysis window (analysis.window_start, window_end) or lengthen the step",
            )
        };
        return Err(ConfigError::range(
            field,
            show(value),
            format!(
                "a run whose recorders fit in {:.0} GiB: {:.0} rows of timeseries.csv and \
                 {:.0} window steps for {n_wheels} wheel(s) need {:.1} GiB; {fix}",
                gib(MAX_RECORDER_BYTES),
                rows,
                window,
                gib(bytes)
            ),
        ));
    }
    Ok(())
}

/// The longest step of the `"modal"` scheme [s]: its accuracy limit (the accuracy study in the
/// README: at 25 µs the contact force's figures are within their targets of the explicit run
/// at 21 and 42 m/s; at 50 µs the high-frequency ½ p-p at 42 m/s is 6.4 % off).
pub const MODAL_MAX_TIME_STEP: f64 = 25e-6;

/// The range of `integration.hht_alpha`: Hilber, Hughes and Taylor's unconditionally stable,
/// second-order range.
pub const HHT_ALPHA_RANGE: (f64, f64) = (-1.0 / 3.0, 0.0);

/// The longest step of the `"newmark"` scheme [s]: its accuracy limit (the accuracy study in
/// the README).
pub const NEWMARK_MAX_TIME_STEP: f64 = 20e-6;

/// The `"newmark"` scheme's step when `integration.time_step` is not given [s].
pub const NEWMARK_DEFAULT_TIME_STEP: f64 = 20e-6;

/// The `"modal"` scheme's step when `integration.time_step` is not given [s]: two steps per
/// sample of the default 20 kHz time series, and within 0.5 % of the 5 µs figures.
pub const MODAL_DEFAULT_TIME_STEP: f64 = 25e-6;
