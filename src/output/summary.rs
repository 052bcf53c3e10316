//! The run summary (`summary.json`): key figures per wheel over the analysis window plus the
//! run's own numbers.

use serde::{Serialize, Serializer};

use super::excitation::{band_levels, BandLevels, ImpactSummary};
use super::recorder::{Recorder, Schedule};
use super::spectrum::{band_pass, high_pass, AmplitudeSpectrum};
use crate::config::AnalysisConfig;
pub use crate::track::TrackFigures;

/// Version of the layout of `summary.json`, its `schema_version`: raised whenever a key is
/// renamed, removed or changes its meaning (adding keys keeps it). Readers such as
/// `railvib compare` refuse a summary of a newer schema.
pub const SCHEMA_VERSION: u32 = 1;

/// The railvib version that writes the summary (`railvib_version`).
pub const RAILVIB_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit railvib was built from (`git_commit`; `git rev-parse --short HEAD` at build
/// time, `"unknown"` when built outside a git checkout; see `build.rs`).
pub const GIT_COMMIT: &str = match option_env!("RAILVIB_GIT_COMMIT") {
    Some(c) => c,
    None => "unknown",
};

/// Mean, extremes, peak-to-peak and RMS of a signal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct SignalStats {
    /// Mean.
    pub mean: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
    /// max − min.
    pub peak_to_peak: f64,
    /// Root mean square (including the mean).
    pub rms: f64,
    /// Standard deviation (RMS of the signal minus its mean).
    pub rms_dynamic: f64,
}

impl SignalStats {
    /// Statistics of `x` (zeros if empty).
    pub fn of(x: &[f64]) -> Self {
        if x.is_empty() {
            return Self::default();
        }
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let (min, max) = x
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let ms = x.iter().map(|v| v * v).sum::<f64>() / n;
        let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        Self {
            mean,
            min,
            max,
            peak_to_peak: max - min,
            rms: ms.sqrt(),
            rms_dynamic: var.sqrt(),
        }
    }
}

/// A spectral line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Line {
    /// Order of the harmonic (1 = fundamental), 0 where not applicable.
    pub order: usize,
    /// Target frequency [Hz].
    pub target_frequency: f64,
    /// Frequency of the bin found [Hz].
    pub frequency: f64,
    /// Amplitude [signal unit].
    pub amplitude: f64,
}

/// Contact-force figures of one wheel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactForceSummary {
    /// Statistics over the window [N].
    #[serde(flatten)]
    pub stats: SignalStats,
    /// Mean divided by the static wheel load − 1 [-].
    pub mean_relative_to_static: f64,
    /// Frequency of the largest non-DC spectral line [Hz].
    pub dominant_frequency: f64,
    /// Its amplitude [N].
    pub dominant_amplitude: f64,
    /// Lines at the sleeper-passing frequency V/d and its harmonics (nearest bin) [N].
    pub sleeper_passing_harmonics: Vec<Line>,
    /// Largest line within ±2 bins of the mesh-passing frequency V/h [N].
    pub mesh_passing: Option<Line>,
    /// Steps of the window with lost contact.
    pub lost_contact_steps: u64,
    /// The oscillation above `analysis.high_pass_frequency` and the largest line in
    /// `analysis.band`.
    pub high_frequency: HighFrequencySummary,
}

/// The contact force's high-frequency content over the window: the "local oscillation" on top
/// of the sleeper-passing trend, and the strongest line of a band (by default the
/// pinned-pinned region).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HighFrequencySummary {
    /// Cut-off [Hz]: every component at or below it is removed (`analysis.high_pass_frequency`).
    pub cutoff: f64,
    /// Half the peak-to-peak of the high-passed force [N], over the window without one
    /// cut-off period at each end (where the FFT filter's edge effects sit), and at most a
    /// quarter of the window at each end.
    pub amplitude: f64,
    /// Peak-to-peak of the high-passed force over the same span [N].
    pub peak_to_peak: f64,
    /// RMS of the high-passed force over the same span [N].
    pub rms: f64,
    /// The band searched for `band_peak` [Hz] (`analysis.band`).
    pub band: [f64; 2],
    /// Largest spectral line in the band; absent when the band holds no bin.
    pub band_peak: Option<BandPeak>,
    /// The same figures without the mesh-passing ripple: everything at and above half the
    /// mesh-passing frequency V/h removed as well (the ripple is an artefact of the rail's
    /// element size, and the schemes compared differ in it). Absent when half the
    /// mesh-passing frequency is not above the cut-off.
    pub below_mesh_passing: Option<RippleFree>,
}

/// Contact-force figures with the mesh-passing ripple removed (every component at and above
/// half the mesh-passing frequency).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RippleFree {
    /// The band kept for the high-frequency figures [Hz]: (cut-off, V/(2h)).
    pub band: [f64; 2],
    /// Half the peak-to-peak of the force in `band` [N], over the span of `amplitude` above.
    pub amplitude: f64,
    /// RMS of the force in `band` [N].
    pub rms: f64,
    /// RMS of the dynamic part below V/(2h) [N]: the force low-passed, less its mean, over
    /// the whole window.
    pub rms_dynamic: f64,
}

/// The largest line of a band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BandPeak {
    /// Frequency of the bin [Hz].
    pub frequency: f64,
    /// Amplitude [N].
    pub amplitude: f64,
}

impl HighFrequencySummary {
    /// Figures of `force` sampled every `dt` [s] with its `spectrum`.
    pub fn of(
        force: &[f64],
        dt: f64,
        spectrum: &AmplitudeSpectrum,
        analysis: &AnalysisConfig,
        mesh_frequency: f64,
    ) -> Self {
        let cutoff = analysis.high_pass_frequency;
        let y = high_pass(force, dt, cutoff);
        // One cut-off period from each end the filter's edge leakage is down to J/20 of the
        // jump J the endpoint line leaves (see `high_pass`).
        let edge = ((1.0 / (cutoff * dt)).ceil() as usize).min(y.len() / 4);
        let inner = &y[edge..y.len() - edge];
        let st = SignalStats::of(inner);
        let [lo, hi] = analysis.band;
        let top = 0.5 * mesh_frequency;
        let below_mesh_passing =
            (top > cutoff && top.is_finite() && !inner.is_empty()).then(|| {
                let band = band_pass(force, dt, Some(cutoff), Some(top));
                let b = SignalStats::of(&band[edge..band.len() - edge]);
                let low = band_pass(force, dt, None, Some(top));
                let l = SignalStats::of(&low);
                RippleFree {
                    band: [cutoff, top],
                    amplitude: 0.5 * b.peak_to_peak,
                    rms: b.rms,
                    rms_dynamic: l.rms_dynamic,
                }
            });
        Self {
            below_mesh_passing,
            cutoff,
            amplitude: 0.5 * st.peak_to_peak,
            peak_to_peak: st.peak_to_peak,
            rms: st.rms,
            band: analysis.band,
            band_peak: spectrum.peak_in_band(lo, hi).map(|(k, a)| BandPeak {
                frequency: spectrum.frequency(k),
                amplitude: a,
            }),
        }
    }
}

/// Contact-geometry figures of one wheel over the analysis window (tracks that model the
/// contact geometry, i.e. the plane track). Steps without contact count with length and
/// pressure 0, as the contact-force statistics count them with force 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactPatchSummary {
    /// Contact length statistics [m] (the mean is the window's mean contact length).
    pub contact_length: SignalStats,
    /// Peak contact pressure statistics [Pa] (the max is the window's largest pressure).
    pub peak_pressure: SignalStats,
}

/// Figures of one wheel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WheelSummary {
    /// Wheel index (0 = the leading wheel).
    pub id: usize,
    /// `"front"`/`"back"` for two wheels, empty for a single wheel.
    pub label: String,
    /// Static wheel load from the handshake [N].
    pub static_load: f64,
    /// Contact force.
    pub contact_force: ContactForceSummary,
    /// Wheel contact-point displacement over the window [m].
    pub wheel_displacement: SignalStats,
    /// Rail acceleration at the contact point over the window [m/s²].
    pub rail_acceleration: SignalStats,
    /// Contact length and peak pressure over the window; absent on the beam track, whose
    /// point contact has no geometry.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_patch: Option<ContactPatchSummary>,
    /// One-third-octave band levels of the contact force and the rail acceleration.
    pub band_levels: BandLevels,
    /// Peaks, losses of contact and the passage of each discrete irregularity (runs with
    /// `[[excitation]]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub impacts: Option<ImpactSummary>,
    /// The rows of `timeseries.csv` (in `summary.json` under `sample_rates`).
    #[serde(skip)]
    pub timeseries: Schedule,
}

/// Numbers of the run itself.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunFigures {
    /// `"complete"` or `"interrupted"`.
    pub status: String,
    /// Case name.
    pub case: String,
    /// Steps taken.
    pub steps: u64,
    /// Steps planned.
    pub steps_planned: u64,
    /// Time step [s].
    pub time_step: f64,
    /// Stable limit of the coupled model [s].
    pub stable_time_step: f64,
    /// Simulated time [s].
    pub simulated_time: f64,
    /// Wall time of the stepping loop [s].
    pub wall_time: f64,
    /// Wall time of set-up (model build and static solve) [s].
    pub setup_time: f64,
    /// Simulated time / wall time [-].
    pub real_time_factor: f64,
    /// Rail nodes, elements, sleepers, DOFs of the track.
    pub track: TrackFigures,
    /// Analysis window [s].
    pub analysis_window: [f64; 2],
    /// The part of `analysis_window` the run reached [s]: all of it for a complete run,
    /// [start, stop time] for a run interrupted inside it, `null` for one interrupted before
    /// it began. The window's figures (statistics, spectrum) are of this part only.
    pub analysis_window_covered: Option<[f64; 2]>,
    /// Mean speed in the window [m/s].
    pub speed_in_window: f64,
    /// Sleeper-passing frequency V/d in the window [Hz].
    pub sleeper_passing_frequency: f64,
    /// Mesh-passing frequency V/h in the window [Hz].
    pub mesh_passing_frequency: f64,
    /// Static load of the leading wheel [N] (each wheel's in `wheels`).
    pub static_wheel_load: f64,
    /// Frequency resolution of the spectra [Hz].
    pub spectrum_resolution: f64,
    /// How track and vehicle were coupled, e.g. `"iceoryx2 processes (hybrid wait)"`.
    pub transport: String,
    /// The vehicle model's identity from the handshake.
    pub vehicle_model: String,
    /// Communication step H between two exchanges [s] (the solver step when
    /// `coupling.communication_step` is 0).
    pub communication_step: f64,
    /// `coupling.interface`: `"contact"` or `"axle"`.
    pub interface: String,
    /// Exchanges between track and vehicle.
    pub exchanges: u64,
    /// Track solver steps per exchange.
    pub substeps_per_exchange: u32,
    /// Share of the stepping loop's wall time the track spent waiting for the vehicle's
    /// messages [-] (0 in process, where the vehicle steps inside the track's loop).
    pub transport_wait_share: f64,
}

/// The whole `summary.json`. It is written with [`SCHEMA_VERSION`], [`RAILVIB_VERSION`] and
/// [`GIT_COMMIT`] first (`schema_version`, `railvib_version`, `git_commit`), then the run
/// figures, `sample_rates` (the rule and each stream's configured and actual rate), the
/// wheels and the telemetry.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Run figures (written flat, at the top level).
    pub run: RunFigures,
    /// Per-wheel figures.
    pub wheels: Vec<WheelSummary>,
    /// What the telemetry wrote and dropped (absent when telemetry was off).
    pub telemetry: Option<crate::telemetry::TelemetryReport>,
}

/// `summary.json` as written: the build's identity, then [`Summary`]'s fields.
#[derive(Serialize)]
struct SummaryFile<'a> {
    schema_version: u32,
    railvib_version: &'a str,
    git_commit: &'a str,
    #[serde(flatten)]
    run: &'a RunFigures,
    sample_rates: SampleRates,
    wheels: &'a [WheelSummary],
    #[serde(skip_serializing_if = "Option::is_none")]
    telemetry: Option<&'a crate::telemetry::TelemetryReport>,
}

/// `sample_rates` of `summary.json`: how every stream of the run was sampled.
#[derive(Serialize)]
struct SampleRates {
    /// [`crate::telemetry::SAMPLING_RULE`].
    rule: &'static str,
    /// `timeseries.csv`, `vehicle.csv` (over the exchanges), then the telemetry's topics.
    streams: Vec<crate::telemetry::StreamRate>,
}

impl Summary {
    /// How `timeseries.csv`, `vehicle.csv` and each telemetry topic were sampled.
    fn sample_rates(&self) -> SampleRates {
        let mut streams = Vec::new();
        if let Some(w) = self.wheels.first() {
            let ts = w.timeseries;
            streams.push(ts.stream("timeseries.csv"));
            // The vehicle records at its exchanges, at the same configured rate.
            streams
                .push(Schedule::new(ts.rate(), self.run.communication_step).stream("vehicle.csv"));
        }
        if let Some(t) = &self.telemetry {
            streams.extend(t.streams.iter().cloned());
        }
        SampleRates {
            rule: crate::telemetry::SAMPLING_RULE,
            streams,
        }
    }
}

impl Serialize for Summary {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        SummaryFile {
            schema_version: SCHEMA_VERSION,
            railvib_version: RAILVIB_VERSION,
            git_commit: GIT_COMMIT,
            run: &self.run,
            sample_rates: self.sample_rates(),
            wheels: &self.wheels,
            telemetry: self.telemetry.as_ref(),
        }
        .serialize(s)
    }
}

/// Per-wheel figures from a recorder and the window's spectrum.
#[allow(clippy::too_many_arguments)]
pub fn wheel_summary(
    id: usize,
    label: &str,
    rec: &Recorder,
    spectrum: &AmplitudeSpectrum,
    static_load: f64,
    sleeper_frequency: f64,
    mesh_frequency: f64,
    dt: f64,
    analysis: &AnalysisConfig,
) -> WheelSummary {
    let harmonics = analysis.harmonics;
    let stats = SignalStats::of(&rec.window_force);
    let (kd, ad) = spectrum.dominant().unwrap_or((0, 0.0));
    let lines = (1..=harmonics)
        .filter_map(|h| {
            let f = h as f64 * sleeper_frequency;
            spectrum.peak_near(f, 0).map(|(k, a)| Line {
                order: h,
                target_frequency: f,
                frequency: spectrum.frequency(k),
                amplitude: a,
            })
        })
        .collect();
    let mesh = spectrum.peak_near(mesh_frequency, 2).map(|(k, a)| Line {
        order: 0,
        target_frequency: mesh_frequency,
        frequency: spectrum.frequency(k),
        amplitude: a,
    });
    WheelSummary {
        id,
        label: label.to_string(),
        static_load,
        contact_force: ContactForceSummary {
            stats,
            mean_relative_to_static: if static_load > 0.0 {
                stats.mean / static_load - 1.0
            } else {
                f64::NAN
            },
            dominant_frequency: spectrum.frequency(kd),
            dominant_amplitude: ad,
            sleeper_passing_harmonics: lines,
            mesh_passing: mesh,
            lost_contact_steps: rec.lost_contact_steps,
            high_frequency: HighFrequencySummary::of(
                &rec.window_force,
                dt,
                spectrum,
                analysis,
                mesh_frequency,
            ),
        },
        wheel_displacement: SignalStats::of(&rec.window_wheel_z),
        rail_acceleration: SignalStats::of(&rec.window_rail_acc),
        contact_patch: rec.contact_geometry.then(|| ContactPatchSummary {
            contact_length: SignalStats::of(&rec.window_contact_length),
            peak_pressure: SignalStats::of(&rec.window_peak_pressure),
        }),
        band_levels: band_levels(rec, dt),
        impacts: None,
        timeseries: rec.schedule,
    }
}
