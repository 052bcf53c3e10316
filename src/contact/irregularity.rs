//! The irregularities of `[[excitation]]` as sampled heights: one profile of the rail and
//! one per wheel, built once before stepping and read by the contact with one linear
//! interpolation per wheel and step.
//!
//! - **Rail** entries live on one uniform grid over the wheels' path (plus a margin for the
//!   patch). Random roughness is periodic over exactly that path, so its sinusoids sit on the
//!   path's own Fourier bins: the band levels the wheels travel over are the input's, with no
//!   leakage between bands.
//! - **Wheel** entries live on a periodic grid over the circumference 2πR, indexed by the
//!   rolled distance s = x − x(0).
//! - **Wheel flats** are built by their [`FlatMethod`]: the centre trajectory of a rigid wheel
//!   rolling over the flat (the support function of the rotated profile, lowest point on a
//!   flat rail), or the raw radial profile.
//! - **A patch contact** (`contact.patch_length` > 0) sees the mean height over the patch, as
//!   it sees the mean rail displacement: a uniform average, i.e. a |sin(kℓ/2)/(kℓ/2)| filter.
//!   An irregularity shorter than the patch is averaged out accordingly; a point contact takes
//!   the height at its point. Roughness can in addition be given the Hertzian contact filter
//!   (`contact_filter`), applied to each sinusoid before synthesis.

use std::f64::consts::PI;

use rustfft::{num_complex::Complex, FftPlanner};

use crate::config::excitation::{
    path_span, read_xy_csv, target, BandTable, Excitation, ExcitationContext, FlatMethod,
    FlatShape, RoughnessExcitation, RoughnessSource, Target, WheelFlatExcitation, THIRD_OCTAVE,
};

pub use crate::config::excitation::{grid_spacing, MAX_GRID_POINTS};

/// A height sampled on a uniform grid, linear in between; periodic (a wheel) or zero outside
/// its span (the rail).
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    x0: f64,
    dx: f64,
    inv_dx: f64,
    /// Heights at x0 + i·dx [m]; a periodic profile has one period of samples.
    z: Vec<f64>,
    /// ∫ z from x0 to x0 + i·dx (trapezoids) [m²], one more than `z` when periodic.
    cum: Vec<f64>,
    periodic: bool,
}

impl Profile {
    fn new(x0: f64, dx: f64, z: Vec<f64>, periodic: bool) -> Self {
        let n = z.len();
        let mut cum = Vec::with_capacity(n + 1);
        cum.push(0.0);
        let last = if periodic { n } else { n.saturating_sub(1) };
        for i in 0..last {
            let b = z[(i + 1) % n];
            cum.push(cum[i] + 0.5 * dx * (z[i] + b));
        }
        Self {
            x0,
            dx,
            inv_dx: 1.0 / dx,
            z,
            cum,
            periodic,
        }
    }

    /// Sample spacing [m].
    pub fn spacing(&self) -> f64 {
        self.dx
    }

    /// The samples [m].
    pub fn samples(&self) -> &[f64] {
        &self.z
    }

    /// Grid index and fraction of `x`, wrapped for a periodic profile; `None` off the span.
    #[inline]
    fn locate(&self, x: f64) -> Option<(usize, f64, f64)> {
        let n = self.z.len();
        let u = (x - self.x0) * self.inv_dx;
        if self.periodic {
            let nf = n as f64;
            let turns = (u / nf).floor();
            let w = u - turns * nf;
            let i = (w as usize).min(n - 1);
            Some((i, w - i as f64, turns))
        } else if u >= 0.0 && u <= (n - 1) as f64 {
            let i = (u as usize).min(n - 2);
            Some((i, u - i as f64, 0.0))
        } else {
            None
        }
    }

    /// Height at `x` [m].
    #[inline]
    pub fn at(&self, x: f64) -> f64 {
        match self.locate(x) {
            Some((i, t, _)) => {
                let n = self.z.len();
                let b = self.z[if i + 1 == n { 0 } else { i + 1 }];
                self.z[i] + t * (b - self.z[i])
            }
            None => 0.0,
        }
    }

    /// ∫ z from x0 to `x` [m²] (constant beyond the ends of a rail profile).
    #[inline]
    fn integral(&self, x: f64) -> f64 {
        match self.locate(x) {
            Some((i, t, turns)) => {
                let n = self.z.len();
                let a = self.z[i];
                let b = self.z[if i + 1 == n { 0 } else { i + 1 }];
                let period = if self.periodic { self.cum[n] } else { 0.0 };
                turns * period + self.cum[i] + self.dx * t * (a + 0.5 * t * (b - a))
            }
            None if (x - self.x0) < 0.0 => 0.0,
            None => self.cum[self.cum.len() - 1],
        }
    }

    /// Mean height over [x − ℓ/2, x + ℓ/2] [m] (the height at x for ℓ = 0).
    #[inline]
    pub fn mean(&self, x: f64, patch: f64) -> f64 {
        if patch > 0.0 {
            (self.integral(x + 0.5 * patch) - self.integral(x - 0.5 * patch)) / patch
        } else {
            self.at(x)
        }
    }
}

/// The running surfaces' irregularity, the term every gap adds (see the module doc).
///
/// [`Surface::smooth`] adds no term at all, so the smooth gap is computed exactly as the plain
/// geometry gives it (bit for bit). Otherwise the height r [m] (positive up on the rail,
/// towards the rail on a wheel) enters the penetration as `+ r` and the gap as `− r`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Surface {
    rail: Option<Profile>,
    wheels: Vec<Option<Profile>>,
    /// Each wheel's position at t = 0 [m] (s = x − origin).
    origin: Vec<f64>,
    patch: f64,
    smooth: bool,
}

/// What one roughness entry synthesised, for `roughness.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct RoughnessReport {
    /// Index of the entry in `[[excitation]]`.
    pub entry: usize,
    /// The surface it is on: `"rail"` or the wheel's `on` name.
    pub on: String,
    /// Period of the synthesis [m]: the wheels' path (rail) or the circumference (wheel).
    pub period: f64,
    /// Per band: centre wavelength [m], input level [dB re 1 µm] (NaN for a measured
    /// profile), level of the synthesised profile (before the contact filter) and of the
    /// profile the contact sees (after it) [dB re 1 µm] (−∞ for a band with no component),
    /// and the number of sinusoids in the band.
    pub bands: Vec<BandRow>,
}

/// One band of a [`RoughnessReport`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandRow {
    /// Centre wavelength [m].
    pub wavelength: f64,
    /// Input level [dB re 1 µm].
    pub input: f64,
    /// Level of the synthesised profile [dB re 1 µm].
    pub synthesised: f64,
    /// Level after the contact filter [dB re 1 µm].
    pub filtered: f64,
    /// Sinusoids in the band.
    pub components: usize,
    /// Wavelengths of the band on the synthesis period.
    pub cycles: f64,
}

impl Surface {
    /// Smooth surfaces: no term in any gap.
    pub fn smooth() -> Self {
        Self {
            smooth: true,
            ..Self::default()
        }
    }

    /// Whether the surfaces are smooth.
    #[inline]
    pub fn is_smooth(&self) -> bool {
        self.smooth
    }

    /// The surfaces of `list` for wheels starting at `starts` [m], with a contact patch of
    /// length `patch` [m] (0: point contact). A validated list builds, unless a file changed
    /// since it was checked; the error says what failed.
    pub fn build(
        list: &[Excitation],
        ctx: &ExcitationContext,
        starts: &[f64],
        patch: f64,
    ) -> Result<(Self, Vec<RoughnessReport>), String> {
        if list.is_empty() {
            return Ok((Self::smooth(), Vec::new()));
        }
        let n = starts.len();
        let mut reports = Vec::new();
        let mut rail_entries = Vec::new();
        let mut wheel_entries: Vec<Vec<(usize, &Excitation)>> = vec![Vec::new(); n];
        for (i, e) in list.iter().enumerate() {
            match target(e.on(), n) {
                Some(Target::Rail) => rail_entries.push((i, e)),
                Some(Target::Wheel(w)) => wheel_entries[w].push((i, e)),
                None => return Err(format!("excitation[{i}]: `on` names no wheel of this run")),
            }
        }
        let rail = if rail_entries.is_empty() {
            None
        } else {
            let (p0, p1) = path_span(&ctx.paths);
            // A standing wheel's path has no length: the synthesis then takes 1 m.
            let period = (p1 - p0).max(1.0);
            let spacing = grid_spacing(&rail_entries, ctx.element_size);
            let estimate = (period + patch + 0.02) / spacing + 3.0;
            if estimate.is_nan() || estimate > MAX_GRID_POINTS as f64 {
                return Err(format!(
                    "the rail's irregularity needs {estimate:.3e} grid points, more than \
                     {MAX_GRID_POINTS}"
                ));
            }
            let m = ((period / spacing).ceil() as usize).max(8);
            let dx = period / m as f64;
            let margin = ((0.5 * patch + 0.01) / dx).ceil() as usize;
            let total = m + 2 * margin + 1;
            if total > MAX_GRID_POINTS {
                return Err(format!(
                    "the rail's irregularity needs {total} grid points at {dx:.3e} m over \
                     {period:.3} m, more than {MAX_GRID_POINTS}: shorten the run or use longer \
                     wavelengths and features"
                ));
            }
            let x0 = p0 - margin as f64 * dx;
            let mut z = vec![0.0; total];
            for &(i, e) in &rail_entries {
                add_entry(i, e, &mut z, x0, dx, (p0, m), ctx, &mut reports)?;
            }
            Some(Profile::new(x0, dx, z, false))
        };
        let mut wheels = Vec::with_capacity(n);
        for entries in &wheel_entries {
            if entries.is_empty() {
                wheels.push(None);
                continue;
            }
            let radius = entries[0].1.wheel_radius().unwrap_or(ctx.wheel_radius);
            if let Some(&(i, _)) = entries
                .iter()
                .find(|(_, e)| e.wheel_radius().unwrap_or(ctx.wheel_radius) != radius)
            {
                return Err(format!(
                    "excitation[{i}]: the entries on one wheel must give the same wheel_radius"
                ));
            }
            let c = 2.0 * PI * radius;
            let spacing = grid_spacing(entries, ctx.element_size);
            if (c / spacing).is_nan() || c / spacing > MAX_GRID_POINTS as f64 {
                return Err(format!(
                    "a wheel's irregularity needs {:.3e} grid points, more than {MAX_GRID_POINTS}",
                    c / spacing
                ));
            }
            let m = ((c / spacing).ceil() as usize).max(8);
            if m > MAX_GRID_POINTS {
                return Err(format!("a wheel's irregularity needs {m} grid points"));
            }
            let dx = c / m as f64;
            let mut z = vec![0.0; m];
            for &(i, e) in entries {
                add_entry(i, e, &mut z, 0.0, dx, (0.0, m), ctx, &mut reports)?;
            }
            wheels.push(Some(Profile::new(0.0, dx, z, true)));
        }
        Ok((
            Self {
                rail,
                wheels,
                origin: starts.to_vec(),
                patch,
                smooth: false,
            },
            reports,
        ))
    }

    /// The rail's profile, if it has irregularities.
    pub fn rail(&self) -> Option<&Profile> {
        self.rail.as_ref()
    }

    /// Wheel `i`'s profile over its circumference, if it has irregularities.
    pub fn wheel(&self, i: usize) -> Option<&Profile> {
        self.wheels.get(i).and_then(Option::as_ref)
    }

    /// Irregularity r [m] the contact of wheel `wheel` at track position `x` [m] sees: the
    /// rail's height under it plus the wheel's own at its rolled distance, each averaged
    /// over the patch.
    #[inline]
    pub fn height(&self, wheel: usize, x: f64) -> f64 {
        if self.smooth {
            return 0.0;
        }
        let mut r = 0.0;
        if let Some(p) = &self.rail {
            r += p.mean(x, self.patch);
        }
        if let Some(Some(p)) = self.wheels.get(wheel) {
            r += p.mean(x - self.origin[wheel], self.patch);
        }
        r
    }

    /// Penetration δ [m] of wheel `wheel`'s point or patch contact at `x` [m]: the rail
    /// height under the wheel `z_rail` [m] (the weighted mean over the patch) minus the
    /// wheel's contact point `z_wheel` [m], plus the irregularity.
    #[inline]
    pub fn point_penetration(&self, wheel: usize, x: f64, z_rail: f64, z_wheel: f64) -> f64 {
        if self.smooth {
            z_rail - z_wheel
        } else {
            z_rail - z_wheel + self.height(wheel, x)
        }
    }

    /// Irregularity [m] at a point of wheel `wheel` at track position `x` [m] whose place on
    /// the wheel's circumference is the arc `s_wheel` [m] (measured as the rolled distance: the
    /// point in contact at t = 0 is at 0), without a patch.
    #[inline]
    pub fn point_height(&self, wheel: usize, x: f64, s_wheel: f64) -> f64 {
        if self.smooth {
            return 0.0;
        }
        let mut r = 0.0;
        if let Some(p) = &self.rail {
            r += p.at(x);
        }
        if let Some(Some(p)) = self.wheels.get(wheel) {
            r += p.at(s_wheel);
        }
        r
    }

    /// Gap g [m] of a node of wheel `wheel` at `x_node` [m] against the rail surface, from the
    /// geometric gap `geometric` [m] (e.g. [`super::gap::segment_gap`]), less the rail's height
    /// at the node and the wheel's at the node's place on its circumference, the arc `s_wheel`
    /// [m] (see [`Surface::point_height`]).
    #[inline]
    pub fn node_gap(&self, wheel: usize, x_node: f64, s_wheel: f64, geometric: f64) -> f64 {
        if self.smooth {
            geometric
        } else {
            geometric - self.point_height(wheel, x_node, s_wheel)
        }
    }
}

/// Adds entry `i` to the samples `z` at x0 + k·dx; `(p0, m)` is the synthesis period of
/// random roughness: m samples from p0 (index shift to the grid included).
#[allow(clippy::too_many_arguments)]
fn add_entry(
    i: usize,
    e: &Excitation,
    z: &mut [f64],
    x0: f64,
    dx: f64,
    (p0, m): (f64, usize),
    ctx: &ExcitationContext,
    reports: &mut Vec<RoughnessReport>,
) -> Result<(), String> {
    let x_of = |k: usize| x0 + k as f64 * dx;
    let (pa, pb) = path_span(&ctx.paths);
    match e {
        Excitation::Harmonic(h) => {
            let wheel = target(&h.on, ctx.paths.len()) != Some(Target::Rail);
            let (a, b) = if wheel {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                (h.start.unwrap_or(pa), h.end.unwrap_or(pb))
            };
            let start = if wheel { 0.0 } else { a };
            for (k, v) in z.iter_mut().enumerate() {
                let x = x_of(k);
                if x >= a && x <= b {
                    *v += h.amplitude * (2.0 * PI * (x - start) / h.wavelength + h.phase).sin();
                }
            }
        }
        Excitation::Weld(w) => {
            for (k, v) in z.iter_mut().enumerate() {
                let u = x_of(k) - w.position;
                if u.abs() < 0.5 * w.length {
                    *v += 0.5 * w.height * (1.0 + (2.0 * PI * u / w.length).cos());
                }
            }
        }
        Excitation::DippedJoint(j) => {
            for (k, v) in z.iter_mut().enumerate() {
                let u = (x_of(k) - j.position).abs();
                if u < 0.5 * j.length {
                    *v -= 0.5 * j.angle * (0.5 * j.length - u);
                }
            }
        }
        Excitation::WheelFlat(f) => {
            let radius = f.wheel_radius.unwrap_or(ctx.wheel_radius);
            add_flat(f, radius, z, dx);
        }
        Excitation::Roughness(r) => {
            let shift = ((p0 - x0) / dx).round() as isize;
            let period = m as f64 * dx;
            let (samples, report) = roughness(i, r, period, m, ctx)?;
            if r.spectrum == RoughnessSource::Profile {
                // A measured profile is where it was measured: resampled at every grid point
                // (held at its end values beyond it), not repeated.
                let rows = measured_rows(i, r)?;
                for (k, v) in z.iter_mut().enumerate() {
                    *v += resample(&rows, x_of(k));
                }
            } else {
                for (k, v) in z.iter_mut().enumerate() {
                    let j = (k as isize - shift).rem_euclid(m as isize) as usize;
                    *v += samples[j];
                }
            }
            reports.push(report);
        }
    }
    Ok(())
}

/// Radial deviation ρ(s) − R of a flat centred at arc 0, at arc `s` [m] (0 off the flat).
fn flat_profile(f: &WheelFlatExcitation, radius: f64, s: f64) -> f64 {
    let half = 0.5 * f.length;
    if s.abs() >= half {
        return 0.0;
    }
    match f.shape {
        FlatShape::Rounded => {
            let d = f.resolved_depth(radius);
            -0.5 * d * (1.0 + (2.0 * PI * s / f.length).cos())
        }
        FlatShape::New => {
            // The chord at distance R cos θe from the centre, seen at angle θ = s/R.
            let te = (half / radius).asin();
            let th = s / radius;
            if th.abs() >= te {
                0.0
            } else {
                radius * te.cos() / th.cos() - radius
            }
        }
    }
}

/// Adds the flat of `f` to the periodic wheel samples `z` (spacing `dx`, from s = 0).
fn add_flat(f: &WheelFlatExcitation, radius: f64, z: &mut [f64], dx: f64) {
    let m = z.len();
    let centre = f.angle * radius;
    let half = 0.5 * f.length;
    // Arc of the flat's samples, relative to its centre: the grid's own points.
    let k0 = ((centre - half) / dx).floor() as isize - 1;
    let k1 = ((centre + half) / dx).ceil() as isize + 1;
    let rel = |k: isize| k as f64 * dx - centre;
    match f.method {
        FlatMethod::Profile => {
            for k in k0..=k1 {
                let j = k.rem_euclid(m as isize) as usize;
                z[j] += flat_profile(f, radius, rel(k));
            }
        }
        FlatMethod::Trajectory => {
            // Support function: the centre's height above a flat rail when the arc s is
            // beneath it is max over the profile's points s' of ρ(s') cos((s' − s)/R). Only
            // the flat and its two edges can exceed the intact circle's R cos(..).
            // 2048 points on the flat: the support's error is below (L/2048)²/(8R) (< 1e-9 m
            // for a 50 mm flat), and the work is bounded by 2049 per grid point on the flat.
            let n = 2048;
            let pts: Vec<(f64, f64)> = (0..=n)
                .map(|q| {
                    let s = -half + q as f64 * f.length / n as f64;
                    let rho = if q == 0 || q == n {
                        radius
                    } else {
                        radius + flat_profile(f, radius, s)
                    };
                    (s, rho)
                })
                .collect();
            for k in k0..=k1 {
                let s = rel(k);
                let j = k.rem_euclid(m as isize) as usize;
                if s.abs() >= half {
                    continue;
                }
                let h = pts
                    .iter()
                    .map(|&(sp, rho)| rho * ((sp - s) / radius).cos())
                    .fold(f64::NEG_INFINITY, f64::max);
                z[j] += (h - radius).min(0.0);
            }
        }
    }
}

/// SplitMix64: a small, fully specified generator, so a seed gives the same phases on every
/// platform and build.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Bessel function J₁(x) (rational approximations, |error| < 1e-8).
pub fn bessel_j1(x: f64) -> f64 {
    let ax = x.abs();
    if ax < 8.0 {
        let y = x * x;
        let a1 = x
            * (72362614232.0
                + y * (-7895059235.0
                    + y * (242396853.1
                        + y * (-2972611.439 + y * (15704.48260 + y * (-30.16036606))))));
        let a2 = 144725228442.0
            + y * (2300535178.0 + y * (18583304.74 + y * (99447.43394 + y * (376.9991397 + y))));
        a1 / a2
    } else {
        let z = 8.0 / ax;
        let y = z * z;
        let xx = ax - 0.75 * PI;
        let p = 1.0
            + y * (0.183105e-2
                + y * (-0.3516396496e-4 + y * (0.2457520174e-5 + y * (-0.240337019e-6))));
        let q = 0.04687499995
            + y * (-0.2002690873e-3
                + y * (0.8449199096e-5 + y * (-0.88228987e-6 + y * 0.105787412e-6)));
        let ans = (std::f64::consts::FRAC_2_PI / ax).sqrt() * (xx.cos() * p - z * xx.sin() * q);
        if x < 0.0 {
            -ans
        } else {
            ans
        }
    }
}

/// The Hertzian contact filter |2 J₁(ka)/(ka)| for wavelength `lambda` and patch half-length
/// `a` [m].
pub fn contact_filter(lambda: f64, a: f64) -> f64 {
    let ka = 2.0 * PI / lambda * a;
    if ka < 1e-6 {
        1.0
    } else {
        (2.0 * bessel_j1(ka) / ka).abs()
    }
}

/// Band edges (lower, upper wavelength) of a table, longest first: geometric means between
/// neighbouring centres, a half band beyond the ends.
fn band_edges(t: &BandTable) -> Vec<(f64, f64)> {
    let half = THIRD_OCTAVE.sqrt();
    (0..t.len())
        .map(|b| {
            let upper = if b == 0 {
                t[0].0 * half
            } else {
                (t[b - 1].0 * t[b].0).sqrt()
            };
            let lower = if b + 1 == t.len() {
                t[b].0 / half
            } else {
                (t[b].0 * t[b + 1].0).sqrt()
            };
            (lower, upper)
        })
        .collect()
}

/// Band levels [dB re 1 µm] of `samples` (one period of m samples over `period`) in `edges`:
/// the power of the Fourier bins in each band.
pub fn band_levels_of(samples: &[f64], period: f64, edges: &[(f64, f64)]) -> Vec<f64> {
    let m = samples.len();
    let mut buf: Vec<Complex<f64>> = samples.iter().map(|&v| Complex::new(v, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(m).process(&mut buf);
    edges
        .iter()
        .map(|&(lo, hi)| {
            let mut power = 0.0;
            for (q, c) in buf.iter().enumerate().take(m.div_ceil(2)).skip(1) {
                let lambda = period / q as f64;
                if lambda >= lo && lambda < hi {
                    let a = 2.0 * c.norm() / m as f64;
                    power += 0.5 * a * a;
                }
            }
            10.0 * (power / 1e-12).log10()
        })
        .collect()
}

/// The (x, z) rows of a measured profile entry.
fn measured_rows(i: usize, r: &RoughnessExcitation) -> Result<Vec<(f64, f64)>, String> {
    let field = |msg: String| format!("excitation[{i}] (roughness).file: {msg}");
    let file = r.file.as_ref().ok_or_else(|| field("missing".into()))?;
    read_xy_csv(file).map_err(field)
}

/// The profile `rows` (strictly increasing x) at `x`: linear between the rows, held at the
/// end values beyond them.
fn resample(rows: &[(f64, f64)], x: f64) -> f64 {
    let j = rows.partition_point(|p| p.0 <= x).clamp(1, rows.len() - 1);
    let (a, b) = (rows[j - 1], rows[j]);
    if b.0 <= a.0 {
        return a.1; // a file changed since its check; never 0/0
    }
    let t = ((x - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
    a.1 + t * (b.1 - a.1)
}

/// One period (m samples over `period` [m]) of roughness entry `i`, and its report.
fn roughness(
    i: usize,
    r: &RoughnessExcitation,
    period: f64,
    m: usize,
    ctx: &ExcitationContext,
) -> Result<(Vec<f64>, RoughnessReport), String> {
    let field = |f: &str, msg: String| format!("excitation[{i}] (roughness).{f}: {msg}");
    let dx = period / m as f64;
    let Some(table) = r.bands().map_err(|e| field("bands", e))? else {
        // A measured profile over one period of the path, for its band levels.
        let rows = measured_rows(i, r)?;
        let wheel = target(&r.on, ctx.paths.len()) != Some(Target::Rail);
        let p0 = if wheel { 0.0 } else { path_span(&ctx.paths).0 };
        let out: Vec<f64> = (0..m)
            .map(|k| resample(&rows, p0 + k as f64 * dx))
            .collect();
        let table: BandTable = crate::config::excitation::ISO_3095_LIMIT
            .iter()
            .map(|&(l, _)| (l, f64::NAN))
            .collect();
        let edges = band_edges(&table);
        let levels = band_levels_of(&out, period, &edges);
        let bands = table
            .iter()
            .zip(&levels)
            .map(|(&(l, _), &lv)| BandRow {
                wavelength: l,
                input: f64::NAN,
                synthesised: lv,
                filtered: lv,
                components: 0,
                cycles: period / l,
            })
            .collect();
        return Ok((
            out,
            RoughnessReport {
                entry: i,
                on: r.on.clone(),
                period,
                bands,
            },
        ));
    };
    let (lo, hi) = r.wavelength_range(&table, ctx.element_size, period);
    let edges = band_edges(&table);
    // Bins of each band within [lo, hi], and in the whole band: a band cut by the range keeps
    // the spectral density of the whole band on its share of the bins (its level drops).
    let mut bins: Vec<Vec<usize>> = vec![Vec::new(); table.len()];
    let mut whole = vec![0usize; table.len()];
    for q in 1..m.div_ceil(2) {
        let lambda = period / q as f64;
        if let Some(b) = edges.iter().position(|&(l, u)| lambda >= l && lambda < u) {
            whole[b] += 1;
            if lambda >= lo && lambda <= hi {
                bins[b].push(q);
            }
        }
    }
    let mut rng = SplitMix64(r.seed);
    let mut raw = vec![Complex::new(0.0, 0.0); m];
    let mut spec = vec![Complex::new(0.0, 0.0); m];
    for (b, qs) in bins.iter().enumerate() {
        if qs.is_empty() {
            continue;
        }
        let rms = 1e-6 * 10f64.powf(table[b].1 / 20.0);
        let a = rms * (2.0 / whole[b] as f64).sqrt();
        for &q in qs {
            let phase = 2.0 * PI * rng.unit();
            let h = if r.contact_filter {
                contact_filter(period / q as f64, r.contact_half_length)
            } else {
                1.0
            };
            let c = Complex::from_polar(0.5 * a, phase);
            raw[q] = c;
            raw[m - q] = c.conj();
            spec[q] = c * h;
            spec[m - q] = (c * h).conj();
        }
    }
    let mut planner = FftPlanner::new();
    let inverse = planner.plan_fft_inverse(m);
    inverse.process(&mut spec);
    let samples: Vec<f64> = spec.iter().map(|c| c.re).collect();
    let filtered = band_levels_of(&samples, period, &edges);
    let synthesised = if r.contact_filter {
        inverse.process(&mut raw);
        let raw: Vec<f64> = raw.iter().map(|c| c.re).collect();
        band_levels_of(&raw, period, &edges)
    } else {
        filtered.clone()
    };
    let bands = table
        .iter()
        .enumerate()
        .map(|(b, &(l, db))| BandRow {
            wavelength: l,
            input: db,
            synthesised: synthesised[b],
            filtered: filtered[b],
            components: bins[b].len(),
            cycles: period / l,
        })
        .collect();
    Ok((
        samples,
        RoughnessReport {
            entry: i,
            on: r.on.clone(),
            period,
            bands,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn context() -> ExcitationContext {
        ExcitationContext {
            element_size: 4.375e-3,
            track: (0.0, 48.3),
            paths: vec![(21.7, 25.9)],
            wheel_radius: 0.46,
            plane: false,
        }
    }

    #[test]
    fn a_measured_profile_is_resampled_linearly_between_its_points() {
        let path = std::env::temp_dir().join(format!("railvib-profile-{}.csv", std::process::id()));
        // z = 1e-6 (x − 21) on a 7 mm grid: linear, so resampling must reproduce it exactly
        // (to round-off) at any x on the path.
        let mut text = String::from("x [m],z [m]\n");
        for k in 0..=1000 {
            let x = 21.0 + 0.007 * k as f64;
            text.push_str(&format!("{x:.6},{:.12e}\n", 1e-6 * (x - 21.0)));
        }
        std::fs::write(&path, text).unwrap();
        let e: Excitation = toml::from_str(&format!(
            "kind = \"roughness\"\nspectrum = \"profile\"\nfile = \"{}\"",
            path.display()
        ))
        .unwrap();
        let (s, reports) = Surface::build(&[e], &context(), &[21.7], 0.0).unwrap();
        std::fs::remove_file(&path).ok();
        for x in [21.7, 22.123_456, 24.0, 25.9] {
            let want = 1e-6 * (x - 21.0);
            assert!(
                (s.height(0, x) - want).abs() < 1e-12,
                "x = {x}: {} against {want}",
                s.height(0, x)
            );
        }
        assert_eq!(reports.len(), 1);
        assert!(reports[0].bands.iter().all(|b| b.input.is_nan()));
    }

    #[test]
    fn a_wheel_entry_recurs_every_revolution() {
        let e: Excitation = toml::from_str(
            "kind = \"harmonic\"\non = \"wheel\"\namplitude = 1e-5\nwavelength = 0.144513\n",
        )
        .unwrap();
        let c = 2.0 * PI * 0.46;
        let mut e = e;
        if let Excitation::Harmonic(h) = &mut e {
            h.wavelength = c / 20.0; // a 20th-order polygon
        }
        let (s, _) = Surface::build(&[e], &context(), &[21.7], 0.0).unwrap();
        for u in [0.0, 0.01, 0.7, 2.0] {
            let a = s.height(0, 21.7 + u);
            let b = s.height(0, 21.7 + u + c);
            assert!(
                (a - b).abs() < 1e-15,
                "s = {u}: {a} then {b} one turn later"
            );
            let exact = 1e-5 * (2.0 * PI * u / (c / 20.0)).sin();
            assert!(
                (a - exact).abs() < 1e-5 * 0.01,
                "s = {u}: {a} against {exact}"
            );
        }
        assert!(s.rail().is_none());
    }

    #[test]
    fn j1_matches_reference_values() {
        // Abramowitz & Stegun Table 9.1.
        assert!((bessel_j1(1.0) - 0.440_050_585_7).abs() < 1e-8);
        assert!((bessel_j1(5.0) - (-0.327_579_137_6)).abs() < 1e-8);
        assert!((bessel_j1(10.0) - 0.043_472_746_2).abs() < 1e-7);
        assert!((contact_filter(1.0, 1e-9) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn profile_mean_over_a_patch_is_the_exact_average_of_the_linear_samples() {
        let z: Vec<f64> = (0..101).map(|k| (k as f64 * 0.01).powi(2)).collect();
        let p = Profile::new(0.0, 0.01, z, false);
        // ∫ x² over [0.2, 0.6] / 0.4 = (0.216 − 0.008)/(3·0.4), plus the chords' excess.
        let exact = (0.6f64.powi(3) - 0.2f64.powi(3)) / 3.0 / 0.4;
        assert!((p.mean(0.4, 0.4) - exact).abs() < 0.01f64.powi(2));
        assert_eq!(p.at(-1.0), 0.0);
        assert_eq!(p.at(2.0), 0.0);
        let per = Profile::new(0.0, 0.25, vec![1.0, 2.0, 3.0, 4.0], true);
        assert_eq!(per.at(1.0), 1.0);
        assert_eq!(per.at(0.125 + 3.0), 1.5);
        assert!((per.mean(0.5, 1.0) - 2.5).abs() < 1e-12);
        assert!((per.mean(10.5, 1.0) - 2.5).abs() < 1e-12);
    }
}
