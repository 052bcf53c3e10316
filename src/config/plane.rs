//! `[track.plane]`: geometry, materials and mesh of the plane continuum track and wheel.

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;

/// The plane continuum track: ladder rail in three tied parts, pads and sleepers as Q4
/// blocks, ballast springs; and the deformable wheel it carries. The rail's E and ρ are
/// `track.rail.youngs_modulus` and `track.rail.density`; sleeper spacing, bays, pad damping
/// (as β = c_p/k_p) and the ballast come from `track.support`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlaneConfig {
    /// Size of the square elements at the rail's running surface and the wheel's tread [m],
    /// in [1e-4, 5e-3] (default 8.75e-4).
    pub contact_element_size: f64,
    /// Transition layers in the rail's middle part, in [0, 4] (default 3: with the 3:1 scheme 3
    /// the element size grows 27-fold, 0.875 → 23.6 mm, within the 172 mm rail; 8-fold with the
    /// 2:1 scheme 2).
    pub rail_transitions: usize,
    /// Transition template of the rail's middle part and of the wheel: `"scheme1"` (3:1, a
    /// trapezoid and two triangles per coarse edge), `"scheme2"` (2:1, three triangles) or
    /// `"scheme3"` (3:1, four quadrilaterals, the study's choice) (default `"scheme3"`).
    /// Definitions and pictures in `docs/transition_schemes.md`.
    pub transition_scheme: TransitionScheme,
    /// Length of the rail's finely meshed middle part [m], in [0.05, track length / 2]
    /// (default 1.4, two bays, centred on the mid-span of the central bay). Rounded up to a
    /// whole number of coarsest elements; the generator reports the length it used.
    pub middle_length: f64,
    /// Where the middle part lies: `"mid_span"` (default; `middle_length` long, centred on
    /// the mid-span of the central bay: the frequency response) or `"path"` (from the
    /// mid-span before the first wheel's start, less 0.1 m, to the mid-span after the last
    /// wheel's end of travel, plus 0.1 m; `middle_length` is not used: time-domain runs).
    pub middle_placement: MiddlePlacement,
    /// Coulomb friction coefficient of the wheel-rail contact in time-domain runs
    /// (static = dynamic) [-], in [0, 2] (default 0.3).
    pub friction_coefficient: f64,
    /// Element size of the rail's left and right parts [m], in [2e-3, 0.1] (default 0.0175).
    pub rail_element_size: f64,
    /// Poisson's ratio of rail and wheel steel [-], in (−1, 0.5) (default 0.3).
    pub steel_poisson_ratio: f64,
    /// Railhead band height [m], in [0.001, 0.5] (default 0.0487).
    pub head_height: f64,
    /// Railhead band thickness (width of the head) [m], in [0.001, 0.5] (default 0.072).
    pub head_width: f64,
    /// Web band height [m], in [0.001, 0.5] (default 0.1062).
    pub web_height: f64,
    /// Web band thickness [m], in [0.001, 0.5] (default 0.0165).
    pub web_width: f64,
    /// Foot band height [m], in [0.001, 0.5] (default 0.0171).
    pub foot_height: f64,
    /// Foot band thickness (width of the foot) [m], in [0.001, 0.5] (default 0.150).
    pub foot_width: f64,
    /// Pad height [m], in [1e-3, 0.05], or absent (default) to size it so that the bonded
    /// pad's static vertical stiffness, computed by the FE model, is `track.support.
    /// pad_stiffness`.
    pub pad_height: Option<f64>,
    /// Pad depth (out of plane) [m], in [0.001, 1] (default 0.15).
    pub pad_depth: f64,
    /// Pad Young's modulus [Pa], in [1e5, 1e12] (default 6.0e7).
    pub pad_youngs_modulus: f64,
    /// Pad Poisson's ratio [-], in [0, 0.5] (default 0.5; plane stress allows 0.5).
    pub pad_poisson_ratio: f64,
    /// Pad density [kg/m³], in [10, 30000] (default 1200).
    pub pad_density: f64,
    /// Sleeper (and pad) width along the rail [m], in [0.001, sleeper spacing) (default 0.22).
    pub sleeper_width: f64,
    /// Sleeper height [m], in [0.001, 1] (default 0.198).
    pub sleeper_height: f64,
    /// Sleeper depth (out of plane) [m], in [0.001, 5] (default 1.25; with the defaults a sleeper
    /// weighs 2753 · 0.22 · 0.198 · 1.25 = 149.9 kg).
    pub sleeper_depth: f64,
    /// Sleeper Young's modulus [Pa], in [1e6, 1e12] (default 4.3e10).
    pub sleeper_youngs_modulus: f64,
    /// Sleeper Poisson's ratio [-], in (−1, 0.5) (default 0.15).
    pub sleeper_poisson_ratio: f64,
    /// Sleeper density [kg/m³], in [100, 30000] (default 2753).
    pub sleeper_density: f64,
    /// Element size of pads and sleepers [m], in [2e-3, 0.1] (default 0.0275: 8 elements
    /// across a sleeper).
    pub support_element_size: f64,
    /// The deformable wheel.
    pub wheel: PlaneWheelConfig,
}

impl Default for PlaneConfig {
    fn default() -> Self {
        Self {
            contact_element_size: 0.875e-3,
            rail_transitions: 3,
            transition_scheme: TransitionScheme::Scheme3,
            middle_length: 1.4,
            middle_placement: MiddlePlacement::MidSpan,
            friction_coefficient: 0.3,
            rail_element_size: 0.0175,
            steel_poisson_ratio: 0.3,
            head_height: 0.0487,
            head_width: 0.072,
            web_height: 0.1062,
            web_width: 0.0165,
            foot_height: 0.0171,
            foot_width: 0.150,
            pad_height: None,
            pad_depth: 0.15,
            pad_youngs_modulus: 6.0e7,
            pad_poisson_ratio: 0.5,
            pad_density: 1200.0,
            sleeper_width: 0.22,
            sleeper_height: 0.198,
            sleeper_depth: 1.25,
            sleeper_youngs_modulus: 4.3e10,
            sleeper_poisson_ratio: 0.15,
            sleeper_density: 2753.0,
            support_element_size: 0.0275,
            wheel: PlaneWheelConfig::default(),
        }
    }
}

/// The wheel disc: radial thickness bands (rim, web, hub) around a rigid axle circle.
/// Steel as the rail. With the defaults disc + axle weigh 561 kg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlaneWheelConfig {
    /// Rolling radius [m], in [0.2, 0.7] (default 0.46).
    pub radius: f64,
    /// Radial depth of the rim band [m], in [0.001, 0.5] (default 0.06).
    pub rim_depth: f64,
    /// Rim band thickness [m], in [0.001, 0.5] (default 0.072, the railhead width, so that the contact
    /// elements of wheel and rail share one thickness).
    pub rim_thickness: f64,
    /// Web band thickness [m], in [0.001, 0.5] (default 0.038).
    pub web_thickness: f64,
    /// Outer radius of the hub band [m], in (axle_radius, radius − rim_depth) (default 0.16).
    pub hub_radius: f64,
    /// Hub band thickness [m], in [0.001, 0.5] (default 0.18).
    pub hub_thickness: f64,
    /// Radius of the rigid axle circle [m], in [0.001, 0.5] and below hub_radius (default 0.095).
    pub axle_radius: f64,
    /// Mass carried by the rigid axle (half an axle) [kg], in [0, 10000] (default 270).
    pub axle_mass: f64,
    /// Transition layers from the tread inwards, in [0, 5] (default 4), of the scheme
    /// `track.plane.transition_scheme`.
    pub transitions: usize,
    /// How the wheel turns in time-domain runs: `"no_slip"` (default; rotation = −distance /
    /// radius, prescribed) or `"free"` (the axle turns freely, driven by the contact friction;
    /// the rigid axle's rotary inertia is ½ · axle_mass · axle_radius²).
    pub rolling: Rolling,
}

/// Placement of the rail's finely meshed middle part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MiddlePlacement {
    /// `middle_length` long, centred on the mid-span of the central bay.
    #[default]
    MidSpan,
    /// Covering the wheels' path between two mid-spans.
    Path,
}

/// How the plane wheel turns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rolling {
    /// Rotation prescribed from the distance travelled: θ = −(x − x₀)/R.
    #[default]
    NoSlip,
    /// The axle's rotation is a degree of freedom driven by the contact forces.
    Free,
}

impl Default for PlaneWheelConfig {
    fn default() -> Self {
        Self {
            radius: 0.46,
            rim_depth: 0.06,
            rim_thickness: 0.072,
            web_thickness: 0.038,
            hub_radius: 0.16,
            hub_thickness: 0.18,
            axle_radius: 0.095,
            axle_mass: 270.0,
            transitions: 4,
            rolling: Rolling::NoSlip,
        }
    }
}

fn in_range(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ConfigError::range(
            field,
            v,
            format!(
                "a value in [{}, {}]",
                super::ranges::show(lo),
                super::ranges::show(hi)
            ),
        ))
    }
}

fn poisson(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > -1.0 && v < 0.5 {
        Ok(())
    } else {
        Err(ConfigError::range(field, v, "a value in (-1, 0.5)"))
    }
}

impl PlaneConfig {
    /// Rail height [m] (sum of the three bands).
    pub fn rail_height(&self) -> f64 {
        self.head_height + self.web_height + self.foot_height
    }

    /// Checks every field; `track_length` [m] and `sleeper_spacing` [m] bound the middle
    /// part and the sleeper width.
    pub fn validate(&self, track_length: f64, sleeper_spacing: f64) -> Result<(), ConfigError> {
        let p = "track.plane.";
        let f = |n: &str| format!("{p}{n}");
        in_range(
            &f("contact_element_size"),
            self.contact_element_size,
            1e-4,
            5e-3,
        )?;
        if self.rail_transitions > 4 {
            return Err(ConfigError::range(
                &f("rail_transitions"),
                self.rail_transitions,
                "an integer in [0, 4]",
            ));
        }
        in_range(
            &f("middle_length"),
            self.middle_length,
            0.05,
            0.5 * track_length,
        )?;
        in_range(&f("rail_element_size"), self.rail_element_size, 2e-3, 0.1)?;
        in_range(
            &f("friction_coefficient"),
            self.friction_coefficient,
            0.0,
            2.0,
        )?;
        poisson(&f("steel_poisson_ratio"), self.steel_poisson_ratio)?;
        use super::ranges as r;
        for (bound, v) in [
            (r::PLANE_HEAD_HEIGHT, self.head_height),
            (r::PLANE_HEAD_WIDTH, self.head_width),
            (r::PLANE_WEB_HEIGHT, self.web_height),
            (r::PLANE_WEB_WIDTH, self.web_width),
            (r::PLANE_FOOT_HEIGHT, self.foot_height),
            (r::PLANE_FOOT_WIDTH, self.foot_width),
            (r::PLANE_PAD_DEPTH, self.pad_depth),
            (r::PLANE_PAD_YOUNGS_MODULUS, self.pad_youngs_modulus),
            (r::PLANE_PAD_DENSITY, self.pad_density),
            (r::PLANE_SLEEPER_HEIGHT, self.sleeper_height),
            (r::PLANE_SLEEPER_DEPTH, self.sleeper_depth),
            (r::PLANE_SLEEPER_YOUNGS_MODULUS, self.sleeper_youngs_modulus),
            (r::PLANE_SLEEPER_DENSITY, self.sleeper_density),
        ] {
            bound.check(v)?;
        }
        if let Some(h) = self.pad_height {
            in_range(&f("pad_height"), h, 1e-3, 0.05)?;
        }
        in_range(&f("pad_poisson_ratio"), self.pad_poisson_ratio, 0.0, 0.5)?;
        // From 1 mm, as the plane's other lengths (2.2e-13 m made the static stiffness
        // singular), to below the sleeper spacing.
        if !(self.sleeper_width >= 1e-3 && self.sleeper_width < sleeper_spacing) {
            return Err(ConfigError::range(
                &f("sleeper_width"),
                self.sleeper_width,
                format!("a value in [0.001, {sleeper_spacing}) (the sleeper spacing)"),
            ));
        }
        poisson(&f("sleeper_poisson_ratio"), self.sleeper_poisson_ratio)?;
        in_range(
            &f("support_element_size"),
            self.support_element_size,
            2e-3,
            0.1,
        )?;
        let w = &self.wheel;
        let g = |n: &str| format!("{p}wheel.{n}");
        in_range(&g("radius"), w.radius, 0.2, 0.7)?;
        r::WHEEL_RIM_DEPTH.check(w.rim_depth)?;
        r::WHEEL_RIM_THICKNESS.check(w.rim_thickness)?;
        r::WHEEL_WEB_THICKNESS.check(w.web_thickness)?;
        r::WHEEL_HUB_THICKNESS.check(w.hub_thickness)?;
        r::WHEEL_AXLE_RADIUS.check(w.axle_radius)?;
        let rim_inner = w.radius - w.rim_depth;
        if !(w.hub_radius > w.axle_radius && w.hub_radius < rim_inner) {
            return Err(ConfigError::range(
                &g("hub_radius"),
                w.hub_radius,
                format!(
                    "a value in ({}, {rim_inner}) (axle_radius, radius − rim_depth)",
                    w.axle_radius
                ),
            ));
        }
        r::WHEEL_AXLE_MASS.check(w.axle_mass)?;
        if w.transitions > 5 {
            return Err(ConfigError::range(
                &g("transitions"),
                w.transitions,
                "an integer in [0, 5]",
            ));
        }
        Ok(())
    }
}

/// The transition template that takes the element size from one level of a graded block to
/// the next (fine edges on top, one coarse edge below; corners `c0`, `c1` of the coarse edge,
/// `f0, f1, …` of the fine edges, left to right). Triangles are collapsed Q4 elements
/// (`[a, b, c, c]`). The pictures are in `docs/transition_schemes.md`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TransitionScheme {
    /// "Trapezoids", 3:1: per coarse edge (c0, c1) under three fine edges (f0 … f3), one
    /// central trapezoid (c0, c1, f2, f1) and two triangles (c0, f1, f0) and (c1, f3, f2);
    /// no interior nodes. Layer height: the fine width (trapezoid angles 45°–135°, right
    /// isosceles triangles; the trapezoid's aspect ratio is at least 3 whatever the height).
    Scheme1,
    /// "Triangles", 2:1: per coarse edge (c0, c1) under two fine edges (f0, f1, f2), three
    /// triangles (c0, f1, f0), (c0, c1, f1) and (c1, f2, f1); no interior nodes. Layer
    /// height: the fine width (all three are right isosceles triangles).
    Scheme2,
    /// All quadrilaterals, 3:1 (the default, the study's choice): per coarse edge (c0, c1)
    /// under three fine edges (f0 … f3), two interior nodes p, q at mid-height under f1, f2
    /// and four quadrilaterals (c0, p, f1, f0), (p, q, f2, f1), (q, c1, f3, f2) and the
    /// trapezoid (c0, c1, q, p). Layer height: twice the fine width (angles 45°–135°,
    /// Jacobian ratio ≥ 0.5).
    #[default]
    Scheme3,
}

impl TransitionScheme {
    /// Fine edges per coarse edge: 3, 2, 3.
    pub fn ratio(self) -> usize {
        match self {
            Self::Scheme1 | Self::Scheme3 => 3,
            Self::Scheme2 => 2,
        }
    }

    /// Natural height [m] of a transition layer under fine elements `fine_width` [m] wide:
    /// `fine_width` for schemes 1 and 2, `2 · fine_width` for scheme 3 (the heights with the
    /// best template angles).
    pub fn transition_height(self, fine_width: f64) -> f64 {
        match self {
            Self::Scheme1 | Self::Scheme2 => fine_width,
            Self::Scheme3 => 2.0 * fine_width,
        }
    }
}
