//! `[[excitation]]`: irregularities of the running surfaces, on the rail or on a wheel.
//!
//! Every entry adds a height r [m] to the surface it is on (positive: towards the other
//! body, so a weld is `height > 0`, a flat or a dip lowers the surface). The contact sees
//! the sum over all entries of the rail's height under the wheel and the wheel's own, in the
//! penetration as `+ r` (see `contact::Surface`). Rail entries are functions of the track
//! position x; wheel entries of the distance the wheel has rolled, s = x − x(0), and recur
//! every revolution 2πR.
//!
//! ```toml
//! [[excitation]]
//! kind = "roughness"      # harmonic | roughness | wheel_flat | dipped_joint | weld
//! on = "rail"             # or the wheel: "wheel" (one wheel), "front"/"back", "wheel<i>"
//! spectrum = "iso3095"
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::ConfigError;

/// One irregularity (the `kind` key says which).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Excitation {
    /// A sinusoid of one wavelength.
    Harmonic(HarmonicExcitation),
    /// Random roughness with a one-third-octave spectrum, or a measured profile.
    Roughness(RoughnessExcitation),
    /// A flat on a wheel, once per revolution.
    WheelFlat(WheelFlatExcitation),
    /// A dipped rail joint (a V-shaped dip).
    DippedJoint(DippedJointExcitation),
    /// A weld (a raised or dipped cosine bump).
    Weld(WeldExcitation),
}

fn rail() -> String {
    "rail".into()
}
fn wheel() -> String {
    "wheel".into()
}
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}
fn one() -> u64 {
    1
}
fn half_pi_default() -> f64 {
    std::f64::consts::PI
}
fn contact_half_length() -> f64 {
    6.0e-3
}

/// `kind = "harmonic"`: r = amplitude · sin(2π (x − start)/wavelength + phase).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HarmonicExcitation {
    /// `"rail"` (default) or a wheel (see the module doc).
    #[serde(default = "rail")]
    pub on: String,
    /// Amplitude a [m], 0 < a ≤ 0.01 (required).
    pub amplitude: f64,
    /// Wavelength λ [m], ≥ two elements of the contact mesh and ≤ the track length (on a
    /// wheel: a whole fraction of the circumference 2πR, a polygonal wheel of order 2πR/λ)
    /// (required).
    pub wavelength: f64,
    /// Phase φ at `start` [rad], finite (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub phase: f64,
    /// First track position of the sinusoid [m] (rail only; default: where the path starts).
    /// It must lie on the track, before `end`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    /// Last track position of the sinusoid [m] (rail only; default: where the path ends).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<f64>,
    /// Wheel radius R [m] of a wheel entry, 0.2 ≤ R ≤ 1.0 (default: the plane wheel's radius
    /// on the plane track, 0.46 m on the beam track, the wheel of the default Hertz constant).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_radius: Option<f64>,
}

/// Where a roughness spectrum or profile comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoughnessSource {
    /// The ISO 3095 limit spectrum of rail roughness (wavelengths 400 mm … 3.15 mm).
    Iso3095,
    /// A one-third-octave table: `bands` inline, or `file`, a CSV of wavelength [m] and level
    /// [dB re 1 µm].
    Table,
    /// A measured profile: `file`, a CSV of x [m] and z [m], resampled.
    Profile,
}

/// `kind = "roughness"`: a one-third-octave spectrum L(λ) in dB re 1 µm (the form of EN 15610
/// and ISO 3095) synthesised as a sum of sinusoids with random phases, or a measured profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughnessExcitation {
    /// `"rail"` (default) or a wheel (see the module doc).
    #[serde(default = "rail")]
    pub on: String,
    /// `"iso3095"` (default), `"table"` or `"profile"`.
    #[serde(default = "iso")]
    pub spectrum: RoughnessSource,
    /// Inline band table of `spectrum = "table"`: `[[wavelength_m, level_dB], …]`, one row per
    /// one-third-octave band (consecutive wavelengths a third of an octave apart, in either
    /// order).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bands: Option<Vec<[f64; 2]>>,
    /// CSV file of `spectrum = "table"` (wavelength [m], level [dB re 1 µm]) or
    /// `spectrum = "profile"` (x [m] along the rail, or along the wheel's circumference from
    /// its contact point at t = 0; z [m], strictly increasing x). A header line is skipped;
    /// `#` starts a comment. A relative path is taken from the config file's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// Level added to every band [dB], −60 ≤ offset ≤ 40 (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub level_offset: f64,
    /// Seed of the random phases (default 1): the same seed gives the same profile, bit for
    /// bit.
    #[serde(default = "one")]
    pub seed: u64,
    /// Shortest wavelength synthesised [m], ≥ two elements of the contact mesh (default: the
    /// shortest band's lower edge, or two elements if that is longer).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_wavelength: Option<f64>,
    /// Longest wavelength synthesised [m], ≤ the track length (a wheel: its circumference)
    /// (default: the longest band's upper edge, or that limit if shorter).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_wavelength: Option<f64>,
    /// Apply the contact filter of a Hertzian patch to the spectrum (default false): each
    /// sinusoid of wavenumber k is scaled by |2 J₁(ka)/(ka)|, the average of the roughness
    /// under the elliptic pressure of a patch of half-length a (roughness fully correlated
    /// across the width).
    #[serde(default)]
    pub contact_filter: bool,
    /// Half-length a of the contact patch along the rail for the filter [m], 0 < a ≤ 0.05
    /// (default 6e-3: the 12 mm patch of a 0.46 m wheel at 100 kN).
    #[serde(default = "contact_half_length")]
    pub contact_half_length: f64,
    /// Wheel radius R [m] of a wheel entry, 0.2 ≤ R ≤ 1.0 (default as for `harmonic`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_radius: Option<f64>,
}

fn iso() -> RoughnessSource {
    RoughnessSource::Iso3095
}

/// Shape of a wheel flat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlatShape {
    /// A worn flat: the radius drops by d/2 (1 + cos(2π s/L)) over |s| < L/2 of arc.
    Rounded,
    /// A fresh, sharp-edged flat: the chord of length L, depth R − √(R² − L²/4).
    New,
}

/// How the wheel's contact follows a flat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlatMethod {
    /// The centre trajectory of a rigid wheel rolling over the flat on a flat rail (the
    /// lowest support of the rotated profile), the geometry the wheel actually follows.
    Trajectory,
    /// The raw radial profile under the wheel centre (the flat's shape taken as the input,
    /// with its sharp kinks).
    Profile,
}

fn rounded() -> FlatShape {
    FlatShape::Rounded
}
fn trajectory() -> FlatMethod {
    FlatMethod::Trajectory
}

/// `kind = "wheel_flat"`: a flat on a wheel, recurring every revolution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelFlatExcitation {
    /// The wheel: `"wheel"` (default; the leading wheel), `"front"`/`"back"`, `"wheel<i>"`.
    #[serde(default = "wheel")]
    pub on: String,
    /// `"rounded"` (default) or `"new"`.
    #[serde(default = "rounded")]
    pub shape: FlatShape,
    /// Length L of the flat along the circumference [m], ≥ two elements of the contact mesh
    /// and < R (required).
    pub length: f64,
    /// Depth d [m], 0 < d < L/2 (required for `rounded`; for `new` it follows from L and R
    /// and, if given, must match that to 1 %).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<f64>,
    /// Angle the wheel turns from t = 0 until the flat's centre reaches the contact [rad],
    /// 0 ≤ angle < 2π (default π: half a revolution).
    #[serde(default = "half_pi_default")]
    pub angle: f64,
    /// `"trajectory"` (default) or `"profile"` (see [`FlatMethod`]).
    #[serde(default = "trajectory")]
    pub method: FlatMethod,
    /// Wheel radius R [m], 0.2 ≤ R ≤ 1.0 (default as for `harmonic`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_radius: Option<f64>,
}

/// `kind = "dipped_joint"`: the rail dips in a V to the joint at `position`: each rail end is
/// inclined by angle/2, so r = −(angle/2)(length/2 − |x − position|) within |x − position| <
/// length/2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DippedJointExcitation {
    /// `"rail"` (the only value allowed).
    #[serde(default = "rail")]
    pub on: String,
    /// Track position of the joint [m], with the dip on the path of a wheel (required).
    pub position: f64,
    /// Total dip angle 2α [rad], 0 < angle ≤ 0.1 (required).
    pub angle: f64,
    /// Total length of the dip [m], ≥ two elements of the contact mesh and ≤ 10 (required).
    pub length: f64,
}

/// `kind = "weld"`: r = (height/2)(1 + cos(2π (x − position)/length)) within |x − position| <
/// length/2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeldExcitation {
    /// `"rail"` (the only value allowed).
    #[serde(default = "rail")]
    pub on: String,
    /// Track position of the weld's centre [m], with the weld on the path of a wheel
    /// (required).
    pub position: f64,
    /// Height [m] (negative: a dipped weld), 0 < |height| ≤ 0.01 (required).
    pub height: f64,
    /// Length [m], ≥ two elements of the contact mesh and ≤ 5 (required).
    pub length: f64,
}

/// The surface an entry is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// The rail: a function of the track position.
    Rail,
    /// Wheel `i` (0 = leading): a function of its rolled distance.
    Wheel(usize),
}

/// What the checks of `[[excitation]]` need from the rest of the configuration.
#[derive(Debug, Clone)]
pub struct ExcitationContext {
    /// Element size of the contact mesh [m] (beam: the rail element; plane: the contact
    /// element).
    pub element_size: f64,
    /// Span of the modelled rail [m].
    pub track: (f64, f64),
    /// Each wheel's path (first and last position) [m], leading wheel first.
    pub paths: Vec<(f64, f64)>,
    /// Wheel radius of wheel entries without their own [m].
    pub wheel_radius: f64,
    /// Whether the track is the plane model (its deformable wheel meets the rail with its
    /// real shape and radius).
    pub plane: bool,
}

/// Most grid points of one surface: ≈ 100 bytes each while a roughness is synthesised (the
/// samples, their integral and two complex spectra), so at most ≈ 400 MB.
pub const MAX_GRID_POINTS: usize = 4_000_000;

/// Grid spacing [m] for one surface's entries: 32 samples over the shortest wavelength, 64
/// over the shortest feature, 128 over a flat, at most 1 mm and a fifth of the contact
/// element.
pub fn grid_spacing(entries: &[(usize, &Excitation)], element: f64) -> f64 {
    let mut s = 1.0e-3f64.min(0.2 * element);
    for &(_, e) in entries {
        let fine = match e {
            Excitation::Harmonic(h) => h.wavelength / 32.0,
            Excitation::Roughness(r) => match r.bands() {
                Ok(Some(b)) => r.wavelength_range(&b, element, f64::INFINITY).0 / 32.0,
                _ => element / 8.0,
            },
            Excitation::WheelFlat(f) => f.length / 128.0,
            Excitation::DippedJoint(j) => j.length / 64.0,
            Excitation::Weld(w) => w.length / 64.0,
        };
        s = s.min(fine);
    }
    s
}

/// The one-third-octave limit spectrum of rail roughness of ISO 3095:2013 (its Figure 2; the
/// same values are EN 15610's 2007 TSI limit and CNOSSOS-EU's rail class E): (wavelength [m],
/// level [dB re 1 µm]), longest wavelength first, 400 mm … 3.15 mm.
pub const ISO_3095_LIMIT: [(f64, f64); 22] = [
    (0.4, 17.1),
    (0.315, 15.0),
    (0.25, 13.0),
    (0.2, 11.0),
    (0.16, 9.0),
    (0.125, 7.0),
    (0.1, 4.9),
    (0.08, 2.9),
    (0.063, 0.9),
    (0.05, -1.1),
    (0.04, -3.2),
    (0.0315, -5.0),
    (0.025, -5.6),
    (0.02, -6.2),
    (0.016, -6.8),
    (0.0125, -7.4),
    (0.01, -8.0),
    (0.008, -8.6),
    (0.0063, -9.2),
    (0.005, -9.8),
    (0.004, -10.4),
    (0.00315, -11.0),
];

/// Ratio of two neighbouring one-third-octave bands, 10^(1/10).
pub const THIRD_OCTAVE: f64 = 1.258_925_411_794_167_2;

impl Excitation {
    /// The `kind` as written in the config.
    pub fn kind(&self) -> &'static str {
        match self {
            Excitation::Harmonic(_) => "harmonic",
            Excitation::Roughness(_) => "roughness",
            Excitation::WheelFlat(_) => "wheel_flat",
            Excitation::DippedJoint(_) => "dipped_joint",
            Excitation::Weld(_) => "weld",
        }
    }

    /// The `on` key.
    pub fn on(&self) -> &str {
        match self {
            Excitation::Harmonic(e) => &e.on,
            Excitation::Roughness(e) => &e.on,
            Excitation::WheelFlat(e) => &e.on,
            Excitation::DippedJoint(e) => &e.on,
            Excitation::Weld(e) => &e.on,
        }
    }

    /// The entry's own wheel radius, if it has one.
    pub fn wheel_radius(&self) -> Option<f64> {
        match self {
            Excitation::Harmonic(e) => e.wheel_radius,
            Excitation::Roughness(e) => e.wheel_radius,
            Excitation::WheelFlat(e) => e.wheel_radius,
            _ => None,
        }
    }

    /// Makes a relative `file` absolute against `base` (the config file's folder).
    pub fn resolve_paths(&mut self, base: &Path) {
        if let Excitation::Roughness(r) = self {
            if let Some(f) = &r.file {
                if f.is_relative() {
                    r.file = Some(base.join(f));
                }
            }
        }
    }
}

/// Which surface `on` names for a vehicle of `n` wheels: `"rail"`; `"wheel"` (the leading
/// wheel); the labels of the output columns (`"front"`, `"back"` for two wheels); `"wheel<i>"`.
pub fn target(on: &str, n: usize) -> Option<Target> {
    match on {
        "rail" => Some(Target::Rail),
        "wheel" => Some(Target::Wheel(0)),
        "front" if n == 2 => Some(Target::Wheel(0)),
        "back" if n == 2 => Some(Target::Wheel(1)),
        _ => on
            .strip_prefix("wheel")
            .and_then(|i| i.parse::<usize>().ok())
            .filter(|&i| i < n)
            .map(Target::Wheel),
    }
}

/// A one-third-octave table: (wavelength [m], level [dB]) with the longest wavelength first.
pub type BandTable = Vec<(f64, f64)>;

/// Reads a two-column numeric CSV: blank lines and `#` comments are skipped, and the first
/// remaining line may be a (non-numeric) header. Errors are the message for the `file` field.
pub fn read_xy_csv(path: &Path) -> Result<Vec<(f64, f64)>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let mut rows = Vec::new();
    // The first line with content may be a header.
    let mut header_seen = false;
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cols: Vec<&str> = line.split([',', ';', '\t']).map(str::trim).collect();
        let parsed: Option<Vec<f64>> = cols.iter().map(|c| c.parse::<f64>().ok()).collect();
        match parsed {
            Some(v) if v.len() >= 2 => {
                if !(v[0].is_finite() && v[1].is_finite()) {
                    return Err(format!(
                        "`{}` line {}: {} is not a finite number",
                        path.display(),
                        n + 1,
                        line
                    ));
                }
                rows.push((v[0], v[1]));
            }
            _ if rows.is_empty() && !header_seen => header_seen = true,
            _ => {
                return Err(format!(
                    "`{}` line {}: expected two numbers, found `{line}`",
                    path.display(),
                    n + 1
                ))
            }
        }
    }
    if rows.len() < 2 {
        return Err(format!(
            "`{}` holds {} data rows; at least 2 are needed",
            path.display(),
            rows.len()
        ));
    }
    Ok(rows)
}

impl RoughnessExcitation {
    /// The band table of a spectrum (longest wavelength first), with `level_offset` applied;
    /// `None` for a measured profile.
    pub fn bands(&self) -> Result<Option<BandTable>, String> {
        let raw: Vec<(f64, f64)> = match self.spectrum {
            RoughnessSource::Profile => return Ok(None),
            RoughnessSource::Iso3095 => ISO_3095_LIMIT.to_vec(),
            RoughnessSource::Table => match (&self.bands, &self.file) {
                (Some(b), None) => b.iter().map(|r| (r[0], r[1])).collect(),
                (None, Some(f)) => read_xy_csv(f)?,
                _ => return Err("give exactly one of `bands` and `file`".into()),
            },
        };
        check_bands(&raw)?;
        let mut t: BandTable = raw
            .into_iter()
            .map(|(l, db)| (l, db + self.level_offset))
            .collect();
        if t[0].0 < t[t.len() - 1].0 {
            t.reverse();
        }
        Ok(Some(t))
    }
}

/// A band table must have finite positive wavelengths, strictly monotonic, neighbours one
/// third of an octave apart (to 3 %), and finite levels within ±100 dB.
fn check_bands(t: &[(f64, f64)]) -> Result<(), String> {
    if t.is_empty() {
        return Err("the band table is empty".into());
    }
    for (i, &(l, db)) in t.iter().enumerate() {
        if !(l.is_finite() && l > 0.0) {
            return Err(format!(
                "band {i}: wavelength {l} is not a finite value > 0 m"
            ));
        }
        if !(db.is_finite() && (-100.0..=100.0).contains(&db)) {
            return Err(format!("band {i}: level {db} is not within [-100, 100] dB"));
        }
    }
    let up = t.len() > 1 && t[1].0 > t[0].0;
    for i in 1..t.len() {
        let r = if up {
            t[i].0 / t[i - 1].0
        } else {
            t[i - 1].0 / t[i].0
        };
        if r <= 1.0 {
            return Err(format!(
                "bands {} and {i}: wavelengths {} and {} are not strictly monotonic",
                i - 1,
                t[i - 1].0,
                t[i].0
            ));
        }
        if (r / THIRD_OCTAVE - 1.0).abs() > 0.03 {
            return Err(format!(
                "bands {} and {i}: wavelengths {} and {} are not neighbouring one-third-octave \
                 bands (ratio {r:.3}, expected 1.259; is a band missing?)",
                i - 1,
                t[i - 1].0,
                t[i].0
            ));
        }
    }
    Ok(())
}

/// Depth of a fresh flat of chord length `l` on a wheel of radius `r` [m].
pub fn new_flat_depth(l: f64, r: f64) -> f64 {
    r - (r * r - 0.25 * l * l).max(0.0).sqrt()
}

impl WheelFlatExcitation {
    /// Depth [m]: the given one, or the chord's for a new flat.
    pub fn resolved_depth(&self, radius: f64) -> f64 {
        match self.shape {
            FlatShape::New => new_flat_depth(self.length, radius),
            FlatShape::Rounded => self.depth.unwrap_or(f64::NAN),
        }
    }
}

/// Checks the `[[excitation]]` list; errors name the entry by index and kind.
pub fn validate_excitations(
    list: &[Excitation],
    ctx: &ExcitationContext,
) -> Result<(), ConfigError> {
    for (i, e) in list.iter().enumerate() {
        validate_one(i, e, ctx)?;
    }
    let n = ctx.paths.len();
    fn finest<'a>(
        entries: &[(usize, &'a Excitation)],
        element: f64,
    ) -> Option<(usize, &'a Excitation, f64)> {
        entries
            .iter()
            .map(|&(i, e)| (i, e, grid_spacing(&[(i, e)], element)))
            .min_by(|a, b| a.2.total_cmp(&b.2))
    }
    // The rail's grid over the path, each wheel's over its circumference.
    let rail: Vec<(usize, &Excitation)> = list
        .iter()
        .enumerate()
        .filter(|(_, e)| target(e.on(), n) == Some(Target::Rail))
        .collect();
    if let Some((i, e, s)) = finest(&rail, ctx.element_size) {
        let (p0, p1) = path_span(&ctx.paths);
        let points = ((p1 - p0).max(1.0) + 0.12) / s;
        if points > MAX_GRID_POINTS as f64 {
            return Err(ConfigError::range(
                &format!("excitation[{i}] ({})", e.kind()),
                format!("a rail grid of {points:.3e} points at {s:.3e} m"),
                format!(
                    "at most {MAX_GRID_POINTS} points over the path ({:.3} m): shorten the run, \
                     or use longer wavelengths and features",
                    p1 - p0
                ),
            ));
        }
    }
    for w in 0..n {
        let on: Vec<(usize, &Excitation)> = list
            .iter()
            .enumerate()
            .filter(|(_, e)| target(e.on(), n) == Some(Target::Wheel(w)))
            .collect();
        let Some(&(i0, e0)) = on.first() else {
            continue;
        };
        let r0 = e0.wheel_radius().unwrap_or(ctx.wheel_radius);
        for &(i, e) in &on[1..] {
            let r = e.wheel_radius().unwrap_or(ctx.wheel_radius);
            if r != r0 {
                return Err(ConfigError::range(
                    &format!("excitation[{i}] ({}).wheel_radius", e.kind()),
                    r,
                    format!(
                        "{r0} m, the radius of excitation[{i0}] ({}) on the same wheel",
                        e0.kind()
                    ),
                ));
            }
        }
        if let Some((i, e, s)) = finest(&on, ctx.element_size) {
            let points = 2.0 * std::f64::consts::PI * r0 / s;
            if points > MAX_GRID_POINTS as f64 {
                return Err(ConfigError::range(
                    &format!("excitation[{i}] ({})", e.kind()),
                    format!("a wheel grid of {points:.3e} points at {s:.3e} m"),
                    format!("at most {MAX_GRID_POINTS} points round the wheel"),
                ));
            }
        }
    }
    Ok(())
}

fn validate_one(i: usize, e: &Excitation, ctx: &ExcitationContext) -> Result<(), ConfigError> {
    let kind = e.kind();
    let field = |f: &str| format!("excitation[{i}] ({kind}).{f}");
    let err = |f: &str, v: &dyn std::fmt::Display, allowed: String| {
        ConfigError::range(&field(f), v, allowed)
    };
    let n = ctx.paths.len();
    let labels = wheel_names(n);
    let target = target(e.on(), n).ok_or_else(|| {
        err(
            "on",
            &format!("{:?}", e.on()),
            format!("\"rail\" or a wheel of this vehicle: {labels}"),
        )
    })?;
    let h2 = 2.0 * ctx.element_size;
    let (t0, t1) = ctx.track;
    let track_len = t1 - t0;
    let radius = e.wheel_radius().unwrap_or(ctx.wheel_radius);
    if let Some(r) = e.wheel_radius() {
        if !(r.is_finite() && (0.2..=1.0).contains(&r)) {
            return Err(err("wheel_radius", &r, "[0.2, 1.0] m".into()));
        }
        if ctx.plane && r != ctx.wheel_radius {
            return Err(err(
                "wheel_radius",
                &r,
                format!(
                    "{} m or no value: on the plane track the wheel is the mesh of \
                     track.plane.wheel.radius",
                    ctx.wheel_radius
                ),
            ));
        }
        if target == Target::Rail {
            return Err(err(
                "wheel_radius",
                &r,
                "only on a wheel entry (this one is on the rail)".into(),
            ));
        }
    }
    let circumference = 2.0 * std::f64::consts::PI * radius;
    let rail_only = |what: &str| -> Result<(), ConfigError> {
        if target != Target::Rail {
            return Err(err(
                "on",
                &format!("{:?}", e.on()),
                format!("\"rail\": a {what} is a feature of the rail"),
            ));
        }
        Ok(())
    };
    // The feature [a, b] must meet the path of a wheel.
    let on_path = |f: &str, v: f64, a: f64, b: f64| -> Result<(), ConfigError> {
        if ctx.paths.iter().any(|&(p0, p1)| b >= p0 && a <= p1) {
            Ok(())
        } else {
            let spans: Vec<String> = ctx
                .paths
                .iter()
                .map(|(p0, p1)| format!("[{p0:.4}, {p1:.4}] m"))
                .collect();
            Err(err(
                f,
                &v,
                format!(
                    "a position whose feature meets the path of a wheel: {}",
                    spans.join(", ")
                ),
            ))
        }
    };
    let length = |f: &str, v: f64, hi: f64| -> Result<(), ConfigError> {
        if v.is_finite() && v >= h2 && v <= hi {
            Ok(())
        } else {
            Err(err(
                f,
                &v,
                format!("[{h2:e}, {hi}] m (at least two elements of the contact mesh)"),
            ))
        }
    };
    match e {
        Excitation::Harmonic(h) => {
            if !(h.amplitude.is_finite() && h.amplitude > 0.0 && h.amplitude <= 0.01) {
                return Err(err("amplitude", &h.amplitude, "(0, 0.01] m".into()));
            }
            if !h.phase.is_finite() {
                return Err(err("phase", &h.phase, "a finite angle [rad]".into()));
            }
            match target {
                Target::Rail => {
                    length("wavelength", h.wavelength, track_len)?;
                    let (p0, p1) = path_span(&ctx.paths);
                    let a = h.start.unwrap_or(p0);
                    let b = h.end.unwrap_or(p1);
                    for (f, v) in [("start", a), ("end", b)] {
                        if !(v.is_finite() && v >= t0 && v <= t1) {
                            return Err(err(
                                f,
                                &v,
                                format!("a position on the track, [{t0}, {t1}] m"),
                            ));
                        }
                    }
                    if b <= a {
                        return Err(err("end", &b, format!("> start = {a} m")));
                    }
                    on_path("start", a, a, b)?;
                }
                Target::Wheel(_) => {
                    for (f, v) in [("start", h.start), ("end", h.end)] {
                        if let Some(v) = v {
                            return Err(err(
                                f,
                                &v,
                                "no value: a wheel's harmonic goes all round the wheel".into(),
                            ));
                        }
                    }
                    length("wavelength", h.wavelength, circumference)?;
                    let order = circumference / h.wavelength;
                    if (order - order.round()).abs() > 1e-6 * order {
                        return Err(err(
                            "wavelength",
                            &h.wavelength,
                            format!(
                                "2πR/n for a whole order n (R = {radius} m: e.g. n = {} gives {:.6} m)",
                                order.round().max(1.0),
                                circumference / order.round().max(1.0)
                            ),
                        ));
                    }
                }
            }
        }
        Excitation::Roughness(r) => {
            if !(r.level_offset.is_finite() && (-60.0..=40.0).contains(&r.level_offset)) {
                return Err(err("level_offset", &r.level_offset, "[-60, 40] dB".into()));
            }
            if !(r.contact_half_length.is_finite()
                && r.contact_half_length > 0.0
                && r.contact_half_length <= 0.05)
            {
                return Err(err(
                    "contact_half_length",
                    &r.contact_half_length,
                    "(0, 0.05] m".into(),
                ));
            }
            let span = match target {
                Target::Rail => track_len,
                Target::Wheel(_) => circumference,
            };
            match r.spectrum {
                RoughnessSource::Profile => {
                    if r.bands.is_some() {
                        return Err(err(
                            "bands",
                            &"[..]",
                            "no value with spectrum = \"profile\" (use `file`)".into(),
                        ));
                    }
                    let Some(f) = &r.file else {
                        return Err(err(
                            "file",
                            &"(none)",
                            "a CSV of x [m], z [m] with spectrum = \"profile\"".into(),
                        ));
                    };
                    let rows = read_xy_csv(f).map_err(|m| err("file", &f.display(), m))?;
                    for w in rows.windows(2) {
                        if w[1].0 <= w[0].0 {
                            return Err(err(
                                "file",
                                &f.display(),
                                format!(
                                    "strictly increasing x (x = {} is followed by {})",
                                    w[0].0, w[1].0
                                ),
                            ));
                        }
                    }
                    if let Some((&(x0, _), &(x1, _))) = rows.first().zip(rows.last()) {
                        if target == Target::Rail {
                            let (p0, p1) = path_span(&ctx.paths);
                            if x0 > p0 || x1 < p1 {
                                return Err(err(
                                    "file",
                                    &f.display(),
                                    format!(
                                        "a profile covering the wheels' path [{p0:.4}, {p1:.4}] m \
                                         (it covers [{x0}, {x1}] m)"
                                    ),
                                ));
                            }
                        } else if x0 > 0.0 || x1 < circumference {
                            return Err(err(
                                "file",
                                &f.display(),
                                format!(
                                    "a profile covering the circumference [0, {circumference:.4}] m \
                                     (it covers [{x0}, {x1}] m)"
                                ),
                            ));
                        }
                    }
                    for (fname, v) in [
                        ("min_wavelength", r.min_wavelength),
                        ("max_wavelength", r.max_wavelength),
                    ] {
                        if let Some(v) = v {
                            return Err(err(
                                fname,
                                &v,
                                "no value with spectrum = \"profile\"".into(),
                            ));
                        }
                    }
                }
                _ => {
                    if r.spectrum == RoughnessSource::Iso3095
                        && (r.bands.is_some() || r.file.is_some())
                    {
                        return Err(err(
                            "spectrum",
                            &"\"iso3095\"",
                            "\"table\" when `bands` or `file` is given".into(),
                        ));
                    }
                    let field_name = if r.file.is_some() { "file" } else { "bands" };
                    let bands = r
                        .bands()
                        .map_err(|m| err(field_name, &"(table)", m))?
                        .unwrap_or_default();
                    let (lo, hi) = r.wavelength_range(&bands, ctx.element_size, span);
                    for (fname, v) in [
                        ("min_wavelength", r.min_wavelength),
                        ("max_wavelength", r.max_wavelength),
                    ] {
                        if let Some(v) = v {
                            length(fname, v, span)?;
                        }
                    }
                    if lo >= hi {
                        return Err(err(
                            "max_wavelength",
                            &hi,
                            format!("> min_wavelength = {lo} m"),
                        ));
                    }
                    let covered = bands.iter().any(|&(l, _)| l >= lo && l <= hi);
                    if !covered {
                        return Err(err(
                            "min_wavelength",
                            &lo,
                            format!(
                                "a range [min, max] that holds a band centre of the table ({} … {} m)",
                                bands.last().map_or(0.0, |b| b.0),
                                bands.first().map_or(0.0, |b| b.0)
                            ),
                        ));
                    }
                }
            }
        }
        Excitation::WheelFlat(w) => {
            if target == Target::Rail {
                return Err(err(
                    "on",
                    &"\"rail\"",
                    format!("a wheel: a flat is on a wheel ({labels})"),
                ));
            }
            if ctx.plane && w.method == FlatMethod::Trajectory {
                return Err(err(
                    "method",
                    &"\"trajectory\"",
                    "\"profile\" on the plane track: its deformable wheel meets the rail with \
                     the flat's real shape (the trajectory is the beam's point-contact model)"
                        .into(),
                ));
            }
            length("length", w.length, radius)?;
            if w.length >= radius {
                return Err(err(
                    "length",
                    &w.length,
                    format!("< the wheel radius {radius} m"),
                ));
            }
            if !(w.angle.is_finite() && (0.0..2.0 * std::f64::consts::PI).contains(&w.angle)) {
                return Err(err("angle", &w.angle, "[0, 2π) rad".into()));
            }
            match w.shape {
                FlatShape::Rounded => {
                    let Some(d) = w.depth else {
                        return Err(err(
                            "depth",
                            &"(none)",
                            "a depth in (0, length/2) m for a rounded flat".into(),
                        ));
                    };
                    if !(d.is_finite() && d > 0.0 && d < 0.5 * w.length && d < radius) {
                        return Err(err(
                            "depth",
                            &d,
                            format!(
                                "(0, {}) m: below half the length and the wheel radius",
                                0.5 * w.length
                            ),
                        ));
                    }
                }
                FlatShape::New => {
                    let dn = new_flat_depth(w.length, radius);
                    if let Some(d) = w.depth {
                        if !(d.is_finite() && (d / dn - 1.0).abs() <= 0.01) {
                            return Err(err(
                                "depth",
                                &d,
                                format!(
                                    "{dn:.4e} m ± 1 % (a new flat's depth is R − √(R² − L²/4)) \
                                     or no value"
                                ),
                            ));
                        }
                    }
                }
            }
        }
        Excitation::DippedJoint(j) => {
            rail_only("dipped joint")?;
            if !(j.angle.is_finite() && j.angle > 0.0 && j.angle <= 0.1) {
                return Err(err("angle", &j.angle, "(0, 0.1] rad".into()));
            }
            length("length", j.length, 10.0)?;
            if !j.position.is_finite() {
                return Err(err("position", &j.position, "a finite position [m]".into()));
            }
            on_path(
                "position",
                j.position,
                j.position - 0.5 * j.length,
                j.position + 0.5 * j.length,
            )?;
        }
        Excitation::Weld(w) => {
            rail_only("weld")?;
            if !(w.height.is_finite() && w.height != 0.0 && w.height.abs() <= 0.01) {
                return Err(err("height", &w.height, "0 < |height| ≤ 0.01 m".into()));
            }
            length("length", w.length, 5.0)?;
            if !w.position.is_finite() {
                return Err(err("position", &w.position, "a finite position [m]".into()));
            }
            on_path(
                "position",
                w.position,
                w.position - 0.5 * w.length,
                w.position + 0.5 * w.length,
            )?;
        }
    }
    Ok(())
}

impl RoughnessExcitation {
    /// The synthesised wavelength range [m] for `bands` on a mesh of `element_size` over a
    /// surface of length `span`: the configured limits, or the table's band edges within
    /// [2 elements, span].
    pub fn wavelength_range(
        &self,
        bands: &[(f64, f64)],
        element_size: f64,
        span: f64,
    ) -> (f64, f64) {
        let edge = THIRD_OCTAVE.sqrt();
        let shortest = bands.last().map_or(0.0, |b| b.0 / edge);
        let longest = bands.first().map_or(span, |b| b.0 * edge);
        let lo = self
            .min_wavelength
            .unwrap_or_else(|| shortest.max(2.0 * element_size));
        let hi = self.max_wavelength.unwrap_or_else(|| longest.min(span));
        (lo, hi)
    }
}

/// The first and last position over every wheel's path [m].
pub fn path_span(paths: &[(f64, f64)]) -> (f64, f64) {
    paths
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(p0, p1)| {
            (a.min(p0), b.max(p1))
        })
}

fn wheel_names(n: usize) -> String {
    match n {
        1 => "\"wheel\"".into(),
        2 => "\"front\", \"back\" (or \"wheel0\", \"wheel1\")".into(),
        _ => (0..n)
            .map(|i| format!("\"wheel{i}\""))
            .collect::<Vec<_>>()
            .join(", "),
    }
}
