//! What a run with `[[excitation]]` adds to its folder and summary: `roughness.csv`, the
//! one-third-octave band levels of the contact force and the rail acceleration, the impacts,
//! and the plots of the irregularity beside the force.

use serde::Serialize;

use super::recorder::Recorder;
use super::spectrum::AmplitudeSpectrum;
use crate::config::excitation::{target, Excitation, Target};
use crate::config::SpectrumWindow;
use crate::contact::irregularity::RoughnessReport;

/// Reference of the contact-force band levels [N].
pub const FORCE_REFERENCE: f64 = 1.0;
/// Reference of the acceleration band levels [m/s²].
pub const ACCELERATION_REFERENCE: f64 = 1.0e-6;
/// Lowest and highest band centre reported [Hz]: 10^(11/10) ≈ 12.6 Hz … 10^(37/10) ≈ 5 kHz.
const BANDS: (i32, i32) = (11, 37);
/// Span after a feature's end in which its impact is sought [m].
const IMPACT_REACH: f64 = 0.1;
/// Time after a re-contact in which its peak is sought [s].
const IMPACT_TIME: f64 = 5.0e-3;

/// The level of one one-third-octave band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BandLevel {
    /// Exact centre frequency 10^(n/10) [Hz].
    pub frequency: f64,
    /// Level [dB re the reference] (null: no power in the band).
    pub level: f64,
}

/// Band levels of one wheel over the analysis window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BandLevels {
    /// Reference of `contact_force` [N].
    pub force_reference: f64,
    /// Contact force, dB re 1 N (the dynamic part: the mean is left out).
    pub contact_force: Vec<BandLevel>,
    /// Reference of `rail_acceleration` [m/s²].
    pub acceleration_reference: f64,
    /// Rail acceleration at the contact, dB re 1 µm/s².
    pub rail_acceleration: Vec<BandLevel>,
}

/// One-third-octave band levels [dB re `reference`] of `x` sampled every `dt` [s]: the power
/// of the signal's Fourier lines (rectangular window, mean excluded) in each band that holds
/// a line and lies above the first line and below the Nyquist frequency.
pub fn third_octave_levels(x: &[f64], dt: f64, reference: f64) -> Vec<BandLevel> {
    let s = AmplitudeSpectrum::of(x, dt, SpectrumWindow::Rectangular);
    if s.amplitude.len() < 2 {
        return Vec::new();
    }
    let edge = 10f64.powf(0.05);
    let nyquist = 0.5 / dt;
    (BANDS.0..=BANDS.1)
        .filter_map(|n| {
            let fc = 10f64.powf(n as f64 / 10.0);
            let (lo, hi) = (fc / edge, fc * edge);
            if lo < s.df || hi > nyquist {
                return None;
            }
            let k0 = (lo / s.df).ceil() as usize;
            let k1 = ((hi / s.df).ceil() as usize).min(s.amplitude.len());
            if k0.max(1) >= k1 {
                return None; // no line in the band at this resolution
            }
            let power: f64 = (k0.max(1)..k1).map(|k| 0.5 * s.amplitude[k].powi(2)).sum();
            Some(BandLevel {
                frequency: fc,
                level: 10.0 * (power / (reference * reference)).log10(),
            })
        })
        .collect()
}

/// The band levels of a recorder's window.
pub fn band_levels(rec: &Recorder, dt: f64) -> BandLevels {
    BandLevels {
        force_reference: FORCE_REFERENCE,
        contact_force: third_octave_levels(&rec.window_force, dt, FORCE_REFERENCE),
        acceleration_reference: ACCELERATION_REFERENCE,
        rail_acceleration: third_octave_levels(&rec.window_rail_acc, dt, ACCELERATION_REFERENCE),
    }
}

/// A loss of contact in the window and the impact that ends it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactLoss {
    /// First step without contact [s].
    pub start_time: f64,
    /// How long the contact stayed open [s] (to the window's end if it did not close).
    pub duration: f64,
    /// Wheel position when the contact opened [m].
    pub start_position: f64,
    /// Wheel position at the re-impact [m] (NaN if the window ended first).
    pub impact_position: f64,
    /// Largest force within 5 ms after the re-impact [N] (NaN if none).
    pub impact_peak_force: f64,
}

/// A discrete irregularity passing under the wheel: a flat's turn, a joint, a weld.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeaturePassage {
    /// Index of the entry in `[[excitation]]`.
    pub entry: usize,
    /// Its kind.
    pub kind: String,
    /// Track position of the feature's centre under the wheel [m].
    pub position: f64,
    /// When the wheel's contact reached that position [s].
    pub time: f64,
    /// Largest contact force from the feature's start to 0.1 m past its end [N].
    pub peak_force: f64,
    /// Time of that peak [s].
    pub peak_time: f64,
    /// Smallest contact force over the same span [N].
    pub min_force: f64,
    /// Steps without contact over the same span, as a time [s].
    pub lost_contact_time: f64,
}

/// Impact figures of one wheel over the analysis window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImpactSummary {
    /// Largest contact force [N], its time [s] and position [m].
    pub peak_force: f64,
    /// Time of the peak [s].
    pub peak_time: f64,
    /// Wheel position at the peak [m].
    pub peak_position: f64,
    /// Smallest contact force [N].
    pub min_force: f64,
    /// Time of the minimum [s].
    pub min_time: f64,
    /// Wheel position at the minimum [m].
    pub min_position: f64,
    /// Every loss of contact.
    pub losses: Vec<ContactLoss>,
    /// Every passage of a wheel flat, dipped joint or weld.
    pub features: Vec<FeaturePassage>,
}

/// Impacts of wheel `wheel` (of `n`) from its recorder (with excitation data), sampled every
/// `dt` [s], for the entries `list`; `start` is the wheel's position at t = 0 [m] and
/// `radius` of entry `i` its wheel radius [m].
pub fn impacts(
    rec: &Recorder,
    dt: f64,
    list: &[Excitation],
    wheel: usize,
    n: usize,
    start: f64,
    radius: &dyn Fn(&Excitation) -> f64,
) -> Option<ImpactSummary> {
    let f = &rec.window_force;
    let x = &rec.window_position;
    if f.is_empty() || x.len() != f.len() {
        return None;
    }
    let t = |k: usize| rec.window_t0 + k as f64 * dt;
    let (kmax, _) =
        f.iter().enumerate().fold(
            (0, f64::NEG_INFINITY),
            |a, (k, &v)| if v > a.1 { (k, v) } else { a },
        );
    let (kmin, _) = f.iter().enumerate().fold(
        (0, f64::INFINITY),
        |a, (k, &v)| if v < a.1 { (k, v) } else { a },
    );
    let contact = &rec.window_in_contact;
    let mut losses = Vec::new();
    let mut k = 0;
    while k < contact.len() {
        if contact[k] != 0 {
            k += 1;
            continue;
        }
        let k0 = k;
        while k < contact.len() && contact[k] == 0 {
            k += 1;
        }
        let (impact_position, impact_peak_force) = if k < contact.len() {
            let reach = ((IMPACT_TIME / dt).ceil() as usize).max(1);
            let peak = f[k..(k + reach).min(f.len())]
                .iter()
                .fold(f64::NEG_INFINITY, |a, &v| a.max(v));
            (x[k], peak)
        } else {
            (f64::NAN, f64::NAN)
        };
        losses.push(ContactLoss {
            start_time: t(k0),
            duration: (k - k0) as f64 * dt,
            start_position: x[k0],
            impact_position,
            impact_peak_force,
        });
    }
    let (x0, x1) = (x[0], x[x.len() - 1]);
    let mut features = Vec::new();
    for (i, e) in list.iter().enumerate() {
        let centres: Vec<(f64, f64)> = match e {
            Excitation::DippedJoint(j) => vec![(j.position, j.length)],
            Excitation::Weld(w) => vec![(w.position, w.length)],
            Excitation::WheelFlat(fl) if target(&fl.on, n) == Some(Target::Wheel(wheel)) => {
                let r = radius(e);
                let c = 2.0 * std::f64::consts::PI * r;
                let first = start + fl.angle * r;
                let mut v = Vec::new();
                let mut p = first;
                while p <= x1 + 0.5 * fl.length {
                    v.push((p, fl.length));
                    p += c;
                }
                v
            }
            _ => Vec::new(),
        };
        for (p, len) in centres {
            let (a, b) = (p - 0.5 * len, p + 0.5 * len + IMPACT_REACH);
            if b < x0 || a > x1 {
                continue;
            }
            let ks: Vec<usize> = (0..x.len()).filter(|&k| x[k] >= a && x[k] <= b).collect();
            let Some(&kc) = ks.iter().find(|&&k| x[k] >= p).or(ks.last()) else {
                continue;
            };
            let (kp, peak) = ks
                .iter()
                .map(|&k| (k, f[k]))
                .fold(
                    (kc, f64::NEG_INFINITY),
                    |a, b| if b.1 > a.1 { b } else { a },
                );
            let min = ks.iter().map(|&k| f[k]).fold(f64::INFINITY, f64::min);
            let lost = ks.iter().filter(|&&k| contact[k] == 0).count();
            features.push(FeaturePassage {
                entry: i,
                kind: e.kind().into(),
                position: p,
                time: t(kc),
                peak_force: peak,
                peak_time: t(kp),
                min_force: min,
                lost_contact_time: lost as f64 * dt,
            });
        }
    }
    Some(ImpactSummary {
        peak_force: f[kmax],
        peak_time: t(kmax),
        peak_position: x[kmax],
        min_force: f[kmin],
        min_time: t(kmin),
        min_position: x[kmin],
        losses,
        features,
    })
}

/// Writes `roughness.csv`: per roughness entry and band, the input and the realised levels.
pub fn write_roughness_csv(
    w: &mut dyn std::io::Write,
    reports: &[RoughnessReport],
) -> std::io::Result<()> {
    writeln!(
        w,
        "entry,on,wavelength [m],input_level [dB re 1um],synthesised_level [dB re 1um],\
         contact_level [dB re 1um],components [-],wavelengths_on_period [-],period [m]"
    )?;
    let db = |v: f64| {
        if v.is_finite() {
            format!("{v:.4}")
        } else {
            String::new()
        }
    };
    for r in reports {
        for b in &r.bands {
            writeln!(
                w,
                "{},{},{:.6e},{},{},{},{},{:.3},{:.6}",
                r.entry,
                r.on,
                b.wavelength,
                db(b.input),
                db(b.synthesised),
                db(b.filtered),
                b.components,
                b.cycles,
                r.period
            )?;
        }
    }
    Ok(())
}
