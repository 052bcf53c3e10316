//! `railvib compare`: several run folders side by side — the figures the study compares (mean
//! contact force, sleeper-passing line, the high-frequency oscillation and its strongest line,
//! wheel displacement) as a table, and the contact force, its spectrum and the wheel
//! displacement of every run on common plots.
//!
//! A run folder is read through its files only (`summary.json`, `config.toml`,
//! `timeseries.csv`, `spectrum.csv`), so runs of different railvib builds, tracks (beam or
//! plane) and vehicles compare alike. Wheels are matched by index (0 = the leading wheel).
//!
//! By default each run's figures are its own `summary.json`'s, over its own analysis window.
//! With a window chosen at comparison time ([`write_comparison`]'s `window`, `railvib compare
//! --window`), every figure, plot and spectrum is computed again from each run's
//! `timeseries.csv` over that window, with the run's own `[analysis]` settings: the figures of
//! all runs then come from the same span and the same sampling.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer, Serialize};
use serde_json::Value;

use super::plot::{line_plot, line_plot_log_y, PlotSpec, Series};
use super::spectrum::AmplitudeSpectrum;
use super::summary::{HighFrequencySummary, SignalStats};
use crate::config::wheel_label;
use crate::config::AnalysisConfig;
use crate::output::column as run_column;
use crate::output::OutputError;

/// A number of `summary.json`: the key must be there; `null` (how JSON writes a NaN figure)
/// reads as NaN.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Num(pub f64);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // Through `deserialize_any`: serde answers a missing key with an error here, where
        // `Option::deserialize` would read it as `None`.
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or null")
            }
            fn visit_f64<E>(self, v: f64) -> Result<Num, E> {
                Ok(Num(v))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_unit<E>(self) -> Result<Num, E> {
                Ok(Num(f64::NAN))
            }
            fn visit_none<E>(self) -> Result<Num, E> {
                Ok(Num(f64::NAN))
            }
        }
        d.deserialize_any(V)
    }
}

/// A value that may be `null` but whose key must be present (serde reads a missing
/// `Option` field as `None` unless told otherwise).
fn required_option<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<T>, D::Error> {
    Option::<T>::deserialize(d)
}

/// The part of a run's `summary.json` that `compare` reads, typed: a missing key is an error
/// that names it (see [`SummaryRecord::from_value`]), never a NaN in the table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct SummaryRecord {
    /// Layout version ([`super::summary::SCHEMA_VERSION`]); absent in summaries written
    /// before it existed, which have the same layout as version 1.
    #[serde(default)]
    pub schema_version: Option<u32>,
    /// `railvib_version` of the writer (absent before schema version 1).
    #[serde(default)]
    pub railvib_version: Option<String>,
    /// `git_commit` of the writer (absent before schema version 1).
    #[serde(default)]
    pub git_commit: Option<String>,
    /// Case name.
    pub case: String,
    /// `"complete"` or `"interrupted"`.
    pub status: String,
    /// Analysis window [s].
    pub analysis_window: [Num; 2],
    /// Mean speed in the window [m/s].
    pub speed_in_window: Num,
    /// Time step [s].
    pub time_step: Num,
    /// Wall time of the stepping [s].
    pub wall_time: Num,
    /// Per wheel.
    pub wheels: Vec<WheelRecord>,
}

/// One wheel of [`SummaryRecord`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct WheelRecord {
    /// `"front"` / `"back"`, empty for a single wheel.
    pub label: String,
    /// Contact-force figures.
    pub contact_force: ContactForceRecord,
    /// Wheel displacement statistics [m].
    pub wheel_displacement: StatsRecord,
}

/// The contact-force figures of [`WheelRecord`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ContactForceRecord {
    /// Mean [N].
    pub mean: Num,
    /// Peak-to-peak [N].
    pub peak_to_peak: Num,
    /// Standard deviation [N].
    pub rms_dynamic: Num,
    /// Largest non-DC line [Hz].
    pub dominant_frequency: Num,
    /// Its amplitude [N].
    pub dominant_amplitude: Num,
    /// Lines at V/d and its harmonics.
    pub sleeper_passing_harmonics: Vec<LineRecord>,
    /// The high-frequency figures.
    pub high_frequency: HighFrequencyRecord,
}

/// A spectral line of [`ContactForceRecord`].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct LineRecord {
    /// Harmonic order.
    pub order: usize,
    /// Frequency [Hz].
    pub frequency: Num,
    /// Amplitude [N].
    pub amplitude: Num,
}

/// The high-frequency figures of [`ContactForceRecord`].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct HighFrequencyRecord {
    /// Cut-off [Hz].
    pub cutoff: Num,
    /// Half the peak-to-peak above the cut-off [N].
    pub amplitude: Num,
    /// RMS above the cut-off [N].
    pub rms: Num,
    /// The band searched [Hz].
    pub band: [Num; 2],
    /// The band's largest line (`null` when the band holds no bin; the key is required).
    #[serde(deserialize_with = "required_option")]
    pub band_peak: Option<BandPeakRecord>,
}

/// The band peak of [`HighFrequencyRecord`].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct BandPeakRecord {
    /// Frequency [Hz].
    pub frequency: Num,
    /// Amplitude [N].
    pub amplitude: Num,
}

/// Mean and peak-to-peak of a signal.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct StatsRecord {
    /// Mean.
    pub mean: Num,
    /// Peak-to-peak.
    pub peak_to_peak: Num,
}

impl SummaryRecord {
    /// Reads the summary `v` of the file `path`. A missing key or a value of the wrong type
    /// is an error naming the file and the key's path (`wheels[0].contact_force.mean`); a
    /// `schema_version` above [`super::summary::SCHEMA_VERSION`] is refused.
    pub fn from_value(path: &Path, v: &Value) -> Result<Self, OutputError> {
        let r: Self = serde_path_to_error::deserialize(v).map_err(|e| {
            let at = e.path().to_string();
            let inner = e.inner().to_string();
            let key = |name: &str| {
                if at == "." || at.is_empty() {
                    name.to_string()
                } else {
                    format!("{at}.{name}")
                }
            };
            let message = match inner
                .strip_prefix("missing field `")
                .and_then(|r| r.split('`').next())
            {
                Some(name) => format!(
                    "no key `{}`: not the summary of a railvib run, or one of an older layout",
                    key(name)
                ),
                None => format!("`{at}`: {inner}"),
            };
            bad(path, message)
        })?;
        if let Some(v) = r.schema_version {
            let known = super::summary::SCHEMA_VERSION;
            if v > known {
                return Err(bad(
                    path,
                    format!(
                        "schema_version {v} is newer than this railvib reads ({known}): \
                         compare it with the railvib that wrote it"
                    ),
                ));
            }
        }
        if r.wheels.is_empty() {
            return Err(bad(path, "no `wheels`"));
        }
        Ok(r)
    }
}

/// One run folder, read.
#[derive(Debug, Clone)]
pub struct RunData {
    /// Label in tables and legends.
    pub label: String,
    /// The folder.
    pub dir: PathBuf,
    /// `summary.json` as JSON (every key, for readers of figures `compare` does not show).
    pub summary: Value,
    /// The figures of `summary.json` that `compare` reads, typed.
    pub record: SummaryRecord,
    /// `track.model` of the folder's `config.toml` (`"beam"` or `"plane"`).
    pub track_model: String,
    /// `[analysis]` of the folder's `config.toml` (defaults where it is absent).
    pub analysis: AnalysisConfig,
    /// `track.support.sleeper_spacing` of the folder's `config.toml` [m].
    pub sleeper_spacing: f64,
    /// `timeseries.csv`: times [s].
    pub time: Vec<f64>,
    /// Per wheel: contact force [N] and wheel z [m] at `time`.
    pub wheels: Vec<WheelSeries>,
    /// `spectrum.csv`: frequencies [Hz].
    pub frequency: Vec<f64>,
    /// Per wheel: contact-force amplitude [N] at `frequency`.
    pub amplitude: Vec<Vec<f64>>,
}

/// Sampled signals of one wheel.
#[derive(Debug, Clone, Default)]
pub struct WheelSeries {
    /// Wheel position along the track [m].
    pub x: Vec<f64>,
    /// Contact force [N].
    pub force: Vec<f64>,
    /// Wheel displacement [m] (z up).
    pub wheel_z: Vec<f64>,
}

/// The compared figures of one wheel of one run (NaN where the summary has `null` or no
/// such line, e.g. a band without a bin).
#[derive(Debug, Clone, Serialize)]
pub struct WheelFigures {
    /// Wheel index (0 = leading).
    pub wheel: usize,
    /// `"front"` / `"back"`, empty for a single wheel.
    pub label: String,
    /// Mean contact force over the window [N].
    pub force_mean: f64,
    /// Peak-to-peak contact force [N].
    pub force_peak_to_peak: f64,
    /// Standard deviation of the contact force [N].
    pub force_rms_dynamic: f64,
    /// Frequency [Hz] and amplitude [N] of the largest non-DC line.
    pub dominant: [f64; 2],
    /// Frequency [Hz] and amplitude [N] of the sleeper-passing line V/d.
    pub sleeper_passing: [f64; 2],
    /// Cut-off of the high-frequency figures [Hz].
    pub high_pass_cutoff: f64,
    /// Half the peak-to-peak of the contact force above the cut-off [N].
    pub high_frequency_amplitude: f64,
    /// RMS of the contact force above the cut-off [N].
    pub high_frequency_rms: f64,
    /// The band searched [Hz].
    pub band: [f64; 2],
    /// Frequency [Hz] and amplitude [N] of the band's largest line.
    pub band_peak: [f64; 2],
    /// Mean wheel displacement [m].
    pub wheel_z_mean: f64,
    /// Peak-to-peak wheel displacement [m].
    pub wheel_z_peak_to_peak: f64,
}

/// The compared figures of one run.
#[derive(Debug, Clone, Serialize)]
pub struct RunFiguresRow {
    /// Label.
    pub label: String,
    /// Folder.
    pub dir: PathBuf,
    /// Case name.
    pub case: String,
    /// Track model.
    pub track_model: String,
    /// `"complete"` or `"interrupted"`.
    pub status: String,
    /// Analysis window [s].
    pub analysis_window: [f64; 2],
    /// Where the figures come from: `"summary.json"` (the run's own window) or
    /// `"timeseries.csv"` (a window chosen at comparison time).
    pub source: String,
    /// Sample rate of the figures' signals [Hz]: every step for `summary.json`, the rows of
    /// `timeseries.csv` otherwise (lines above half of it alias into the spectrum).
    pub sample_rate: f64,
    /// Mean speed in the window [m/s].
    pub speed: f64,
    /// Time step [s].
    pub time_step: f64,
    /// Wall time of the stepping [s].
    pub wall_time: f64,
    /// Per-wheel figures.
    pub wheels: Vec<WheelFigures>,
}

fn read_text(path: &Path) -> Result<String, OutputError> {
    std::fs::read_to_string(path).map_err(|e| OutputError::Read {
        path: path.to_path_buf(),
        message: format!(
            "{e}; is {} a railvib run folder (written by `railvib run`)?",
            path.parent().unwrap_or(path).display()
        ),
    })
}

fn bad(path: &Path, message: impl Into<String>) -> OutputError {
    OutputError::Read {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// A CSV file of floats with a header row: the column names and the columns.
pub fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), OutputError> {
    let text = read_text(path)?;
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .ok_or_else(|| bad(path, "empty file"))?
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let mut cols = vec![Vec::new(); header.len()];
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let mut n = 0;
        for (c, field) in line.split(',').enumerate() {
            let v: f64 = field
                .trim()
                .parse()
                .map_err(|_| bad(path, format!("line {}: `{field}` is not a number", i + 2)))?;
            if c < cols.len() {
                cols[c].push(v);
            }
            n += 1;
        }
        if n != header.len() {
            return Err(bad(
                path,
                format!(
                    "line {}: {n} fields, the header has {}",
                    i + 2,
                    header.len()
                ),
            ));
        }
    }
    Ok((header, cols))
}

fn column<'a>(
    path: &Path,
    header: &[String],
    cols: &'a [Vec<f64>],
    name: &str,
) -> Result<&'a [f64], OutputError> {
    header
        .iter()
        .position(|h| h == name)
        .map(|i| &cols[i][..])
        .ok_or_else(|| bad(path, format!("no column `{name}`")))
}

impl RunData {
    /// Reads the run folder `dir`, labelled `label`.
    pub fn read(dir: &Path, label: &str) -> Result<Self, OutputError> {
        let sp = dir.join("summary.json");
        let summary: Value = serde_json::from_str(&read_text(&sp)?)
            .map_err(|e| bad(&sp, format!("not JSON: {e}")))?;
        let record = SummaryRecord::from_value(&sp, &summary)?;
        let n = record.wheels.len();
        let cp = dir.join("config.toml");
        let config: toml::Table = read_text(&cp)?
            .parse()
            .map_err(|e| bad(&cp, format!("not TOML: {e}")))?;
        let track_model = config
            .get("track")
            .and_then(|t| t.get("model"))
            .and_then(|m| m.as_str())
            .unwrap_or("beam")
            .to_string();
        let analysis = match config.get("analysis") {
            Some(a) => a
                .clone()
                .try_into::<AnalysisConfig>()
                .map_err(|e| bad(&cp, format!("[analysis]: {e}")))?,
            None => AnalysisConfig::default(),
        };
        let sleeper_spacing = config
            .get("track")
            .and_then(|t| t.get("support"))
            .and_then(|t| t.get("sleeper_spacing"))
            .and_then(|v| v.as_float())
            .unwrap_or(crate::config::SupportConfig::default().sleeper_spacing);
        let tp = dir.join("timeseries.csv");
        let (h, c) = read_csv(&tp)?;
        let time = column(&tp, &h, &c, "time [s]")?.to_vec();
        let mut wheels = Vec::with_capacity(n);
        for i in 0..n {
            let l = wheel_label(i, n);
            wheels.push(WheelSeries {
                x: column(&tp, &h, &c, &run_column(&l, "wheel_x [m]"))?.to_vec(),
                force: column(&tp, &h, &c, &run_column(&l, "contact_force [N]"))?.to_vec(),
                wheel_z: column(&tp, &h, &c, &run_column(&l, "wheel_z [m]"))?.to_vec(),
            });
        }
        let fp = dir.join("spectrum.csv");
        let (h, c) = read_csv(&fp)?;
        let frequency = column(&fp, &h, &c, "frequency [Hz]")?.to_vec();
        let amplitude = (0..n)
            .map(|i| {
                let name = run_column(&wheel_label(i, n), "contact_force_amplitude [N]");
                column(&fp, &h, &c, &name).map(|v| v.to_vec())
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            label: label.to_string(),
            dir: dir.to_path_buf(),
            summary,
            record,
            track_model,
            analysis,
            sleeper_spacing,
            time,
            wheels,
            frequency,
            amplitude,
        })
    }

    /// The run's analysis window [s] from its summary.
    pub fn window(&self) -> [f64; 2] {
        let [a, b] = self.record.analysis_window;
        [a.0, b.0]
    }

    /// The compared figures.
    pub fn figures(&self) -> RunFiguresRow {
        let s = &self.record;
        let wheels = s
            .wheels
            .iter()
            .enumerate()
            .map(|(i, w)| wheel_figures(i, w))
            .collect();
        RunFiguresRow {
            label: self.label.clone(),
            dir: self.dir.clone(),
            case: s.case.clone(),
            track_model: self.track_model.clone(),
            status: s.status.clone(),
            analysis_window: self.window(),
            source: "summary.json".into(),
            sample_rate: 1.0 / s.time_step.0,
            speed: s.speed_in_window.0,
            time_step: s.time_step.0,
            wall_time: s.wall_time.0,
            wheels,
        }
    }

    /// The samples of `timeseries.csv` in `[w0, w1)`: their index range and interval [s].
    fn samples_in(&self, [w0, w1]: [f64; 2]) -> Result<(std::ops::Range<usize>, f64), OutputError> {
        let path = self.dir.join("timeseries.csv");
        let (Some(&t_first), Some(&t_last)) = (self.time.first(), self.time.last()) else {
            return Err(bad(&path, "no samples"));
        };
        let i0 = self.time.partition_point(|&t| t < w0);
        let i1 = self.time.partition_point(|&t| t < w1);
        // The last sample stands for its interval, and the run's last step may follow it by
        // one time step: a window may end that much after it (the run's own window does).
        let dt_run = if self.time.len() > 1 {
            (t_last - t_first) / (self.time.len() - 1) as f64
        } else {
            0.0
        };
        let step = self.record.time_step.0;
        let step = if step.is_finite() { step } else { 0.0 };
        let slack = 1e-9 * t_last.abs().max(1.0);
        if w0 < t_first - slack || w1 > t_last + dt_run + step + slack || i1 < i0 + 16 {
            return Err(bad(
                &path,
                format!(
                    "the window {w0}–{w1} s is not inside the run's {} samples over \
                     {t_first:.6}–{t_last:.6} s: choose --window START,END within them \
                     (at least 16 samples)",
                    self.time.len()
                ),
            ));
        }
        let dt = (self.time[i1 - 1] - self.time[i0]) / (i1 - i0 - 1) as f64;
        Ok((i0..i1, dt))
    }

    /// The contact-force spectrum of every wheel over `window` [s], from `timeseries.csv`
    /// with the run's `analysis.spectrum_window`.
    pub fn spectra_over(&self, window: [f64; 2]) -> Result<Vec<AmplitudeSpectrum>, OutputError> {
        let (r, dt) = self.samples_in(window)?;
        Ok(self
            .wheels
            .iter()
            .map(|w| AmplitudeSpectrum::of(&w.force[r.clone()], dt, self.analysis.spectrum_window))
            .collect())
    }

    /// The figures over `window` [s], computed from `timeseries.csv` with the run's
    /// `[analysis]` settings (the high-pass cut-off, band, harmonics and spectrum window) and
    /// the mean speed of the leading wheel in the window; `spectra` are the wheels'
    /// [`spectra_over`](Self::spectra_over) the same window.
    pub fn figures_over(
        &self,
        window: [f64; 2],
        spectra: &[AmplitudeSpectrum],
    ) -> Result<RunFiguresRow, OutputError> {
        let (r, dt) = self.samples_in(window)?;
        let x = &self.wheels[0].x;
        let speed = (x[r.end - 1] - x[r.start]) / (self.time[r.end - 1] - self.time[r.start]);
        let n = self.wheels.len();
        let wheels = self
            .wheels
            .iter()
            .zip(spectra)
            .enumerate()
            .map(|(i, (w, spectrum))| {
                let force = &w.force[r.clone()];
                let stats = SignalStats::of(force);
                let line = |k: Option<(usize, f64)>| {
                    k.map(|(k, a)| [spectrum.frequency(k), a])
                        .unwrap_or([f64::NAN; 2])
                };
                // The comparison reports the figures with the ripple; no mesh frequency.
                let hf = HighFrequencySummary::of(force, dt, spectrum, &self.analysis, f64::NAN);
                let z = SignalStats::of(&w.wheel_z[r.clone()]);
                WheelFigures {
                    wheel: i,
                    label: wheel_label(i, n),
                    force_mean: stats.mean,
                    force_peak_to_peak: stats.peak_to_peak,
                    force_rms_dynamic: stats.rms_dynamic,
                    dominant: line(spectrum.dominant()),
                    sleeper_passing: line(spectrum.peak_near(speed / self.sleeper_spacing, 0)),
                    high_pass_cutoff: hf.cutoff,
                    high_frequency_amplitude: hf.amplitude,
                    high_frequency_rms: hf.rms,
                    band: hf.band,
                    band_peak: hf
                        .band_peak
                        .map(|b| [b.frequency, b.amplitude])
                        .unwrap_or([f64::NAN; 2]),
                    wheel_z_mean: z.mean,
                    wheel_z_peak_to_peak: z.peak_to_peak,
                }
            })
            .collect();
        let s = &self.record;
        Ok(RunFiguresRow {
            label: self.label.clone(),
            dir: self.dir.clone(),
            case: s.case.clone(),
            track_model: self.track_model.clone(),
            status: s.status.clone(),
            analysis_window: window,
            source: "timeseries.csv".into(),
            sample_rate: 1.0 / dt,
            speed,
            time_step: s.time_step.0,
            wall_time: s.wall_time.0,
            wheels,
        })
    }
}

fn wheel_figures(i: usize, w: &WheelRecord) -> WheelFigures {
    let cf = &w.contact_force;
    let hf = &cf.high_frequency;
    // A summary without the V/d line (its window resolves no bin there) shows a dash.
    let sleeper = cf
        .sleeper_passing_harmonics
        .iter()
        .find(|x| x.order == 1)
        .map(|x| [x.frequency.0, x.amplitude.0])
        .unwrap_or([f64::NAN; 2]);
    WheelFigures {
        wheel: i,
        label: w.label.clone(),
        force_mean: cf.mean.0,
        force_peak_to_peak: cf.peak_to_peak.0,
        force_rms_dynamic: cf.rms_dynamic.0,
        dominant: [cf.dominant_frequency.0, cf.dominant_amplitude.0],
        sleeper_passing: sleeper,
        high_pass_cutoff: hf.cutoff.0,
        high_frequency_amplitude: hf.amplitude.0,
        high_frequency_rms: hf.rms.0,
        band: [hf.band[0].0, hf.band[1].0],
        band_peak: hf
            .band_peak
            .map(|b| [b.frequency.0, b.amplitude.0])
            .unwrap_or([f64::NAN; 2]),
        wheel_z_mean: w.wheel_displacement.mean.0,
        wheel_z_peak_to_peak: w.wheel_displacement.peak_to_peak.0,
    }
}

/// The comparison of runs as a Markdown table: one row per run and wheel.
pub fn markdown(rows: &[RunFiguresRow]) -> String {
    let mut s = String::new();
    match rows.first() {
        Some(r) if r.source == "timeseries.csv" => {
            let [w0, w1] = r.analysis_window;
            let rate = rows
                .iter()
                .map(|r| r.sample_rate)
                .fold(f64::INFINITY, f64::min);
            let _ = writeln!(
                s,
                "Figures over {w0}–{w1} s, computed from each run's timeseries.csv (sampled at \
                 {:.1} kHz or more: lines above {:.1} kHz, such as the plane model's mesh \
                 passing, alias into the spectrum; output.timeseries_rate raises the rate).\n",
                rate * 1e-3,
                0.5 * rate * 1e-3
            );
        }
        _ => {
            let _ = writeln!(
                s,
                "Figures over each run's own analysis window, from its summary.json.\n"
            );
        }
    }
    let _ = writeln!(
        s,
        "| run | track | wheel | status | V [m/s] | mean [kN] | p-p [kN] | σ [kN] | V/d line [Hz, N] | \
         dominant [Hz, N] | HF amplitude [N] (> cut-off) | HF RMS [N] | band peak [Hz, N] | \
         wheel z mean [mm] | wheel z p-p [mm] |"
    );
    let _ = writeln!(s, "|{}", "---|".repeat(15));
    let f = |x: f64, p: usize| {
        if x.is_finite() {
            format!("{x:.p$}")
        } else {
            "–".to_string()
        }
    };
    for r in rows {
        for w in &r.wheels {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} Hz, {} N | {} Hz, {} N | {} (> {} Hz) | {} | {} Hz, {} N | {} | {} |",
                r.label,
                r.track_model,
                if w.label.is_empty() { "–" } else { w.label.as_str() },
                r.status,
                f(r.speed, 2),
                f(w.force_mean * 1e-3, 3),
                f(w.force_peak_to_peak * 1e-3, 3),
                f(w.force_rms_dynamic * 1e-3, 3),
                f(w.sleeper_passing[0], 1),
                f(w.sleeper_passing[1], 1),
                f(w.dominant[0], 1),
                f(w.dominant[1], 1),
                f(w.high_frequency_amplitude, 1),
                f(w.high_pass_cutoff, 0),
                f(w.high_frequency_rms, 1),
                f(w.band_peak[0], 1),
                f(w.band_peak[1], 1),
                f(w.wheel_z_mean * 1e3, 4),
                f(w.wheel_z_peak_to_peak * 1e3, 4),
            );
        }
    }
    s
}

/// Everything `railvib compare` writes.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// Per run.
    pub runs: Vec<RunFiguresRow>,
}

/// Writes `comparison.md`, `comparison.json` and the overlay plots (`contact_force.png`,
/// `contact_force_spectrum.png` on a log scale up to `max_frequency` [Hz],
/// `wheel_displacement.png`) for `runs` into `out`; returns the table. With `window` [s]
/// every figure, plot and spectrum is computed from the runs' `timeseries.csv` over it;
/// without, the figures are the runs' own summaries over their own analysis windows.
pub fn write_comparison(
    runs: &[RunData],
    out: &Path,
    max_frequency: f64,
    window: Option<[f64; 2]>,
) -> Result<Comparison, OutputError> {
    // Per run: its wheels' spectra over the chosen window (None: the run's own spectra).
    let window_spectra: Vec<Option<Vec<AmplitudeSpectrum>>> = runs
        .iter()
        .map(|r| window.map(|w| r.spectra_over(w)).transpose())
        .collect::<Result<_, _>>()?;
    let rows: Vec<RunFiguresRow> = runs
        .iter()
        .zip(&window_spectra)
        .map(|(r, sp)| match (window, sp) {
            (Some(w), Some(sp)) => r.figures_over(w, sp),
            _ => Ok(r.figures()),
        })
        .collect::<Result<_, _>>()?;
    std::fs::create_dir_all(out).map_err(|e| OutputError::Io {
        path: out.to_path_buf(),
        source: e,
    })?;
    let write = |name: &str, bytes: &[u8]| {
        let p = out.join(name);
        std::fs::write(&p, bytes).map_err(|e| OutputError::Io { path: p, source: e })
    };
    write("comparison.md", markdown(&rows).as_bytes())?;
    let cmp = Comparison { runs: rows };
    let json = serde_json::to_string_pretty(&cmp).map_err(|e| OutputError::Serialise {
        path: out.join("comparison.json"),
        message: e.to_string(),
    })?;
    write("comparison.json", json.as_bytes())?;
    let wheels = runs.iter().map(|r| r.wheels.len()).max().unwrap_or(0);
    let name = |r: &RunData, i: usize| {
        let l = r.record.wheels.get(i).map_or("", |w| w.label.as_str());
        if wheels > 1 && !l.is_empty() {
            format!("{} ({l})", r.label)
        } else {
            r.label.clone()
        }
    };
    let labels: Vec<Vec<String>> = runs
        .iter()
        .map(|r| (0..r.wheels.len()).map(|i| name(r, i)).collect())
        .collect();
    let in_window = |r: &RunData, y: &[f64], scale: f64| -> Vec<(f64, f64)> {
        let [w0, w1] = window.unwrap_or_else(|| r.window());
        r.time
            .iter()
            .zip(y)
            .filter(|(t, _)| **t >= w0 && **t < w1)
            .map(|(t, v)| (*t, v * scale))
            .collect()
    };
    let mut force = Vec::new();
    let mut disp = Vec::new();
    let mut spec = Vec::new();
    for ((r, ls), sp) in runs.iter().zip(&labels).zip(&window_spectra) {
        for (w, l) in r.wheels.iter().zip(ls) {
            force.push(Series {
                label: l,
                points: in_window(r, &w.force, 1e-3),
            });
            disp.push(Series {
                label: l,
                points: in_window(r, &w.wheel_z, 1e3),
            });
        }
        // The run's own spectrum, or that of its samples in the chosen window.
        let lines: Vec<Vec<(f64, f64)>> = match sp {
            Some(sp) => sp
                .iter()
                .map(|s| {
                    s.amplitude
                        .iter()
                        .enumerate()
                        .map(|(k, a)| (s.frequency(k), *a))
                        .collect()
                })
                .collect(),
            None => r
                .amplitude
                .iter()
                .map(|a| r.frequency.iter().copied().zip(a.iter().copied()).collect())
                .collect(),
        };
        for (pts, l) in lines.into_iter().zip(ls) {
            spec.push(Series {
                label: l,
                points: pts
                    .into_iter()
                    .skip(1)
                    .filter(|(f, _)| *f <= max_frequency)
                    .collect(),
            });
        }
    }
    line_plot(
        &out.join("contact_force.png"),
        &PlotSpec {
            title: "contact force over the analysis window",
            x_label: "time [s]",
            y_label: "contact force [kN]",
        },
        &force,
    )?;
    line_plot_log_y(
        &out.join("contact_force_spectrum.png"),
        &PlotSpec {
            title: "contact force spectrum over the analysis window",
            x_label: "frequency [Hz]",
            y_label: "amplitude [N]",
        },
        &spec,
    )?;
    line_plot(
        &out.join("wheel_displacement.png"),
        &PlotSpec {
            title: "wheel displacement over the analysis window",
            x_label: "time [s]",
            y_label: "wheel z [mm]",
        },
        &disp,
    )?;
    Ok(cmp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_malformed_row_is_refused_naming_the_line() {
        let dir = std::env::temp_dir().join(format!("railvib-compare-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("t.csv");
        std::fs::write(&p, "a,b\n1,2\n3\n").unwrap();
        let e = read_csv(&p).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("1 fields"), "{e}");
        std::fs::write(&p, "a,b\n1,x\n").unwrap();
        let e = read_csv(&p).unwrap_err().to_string();
        assert!(e.contains("`x` is not a number"), "{e}");
        std::fs::write(&p, "a,b\n1,2\n4,5\n").unwrap();
        let (h, c) = read_csv(&p).unwrap();
        assert_eq!(h, ["a", "b"]);
        assert_eq!(c, [vec![1.0, 4.0], vec![2.0, 5.0]]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn wheel() -> Value {
        serde_json::json!({
            "label": "",
            "contact_force": {
                "mean": 1e5, "peak_to_peak": 1.0, "rms_dynamic": 0.5,
                "dominant_frequency": 30.0, "dominant_amplitude": 2.0,
                "sleeper_passing_harmonics": [{"order": 1, "frequency": 30.0, "amplitude": 2.0}],
                "high_frequency": {"cutoff": 200.0, "amplitude": 1.0, "rms": 0.3,
                                   "band": [600.0, 1200.0], "band_peak": null}
            },
            "wheel_displacement": {"mean": -1e-3, "peak_to_peak": 1e-6}
        })
    }

    fn summary() -> Value {
        serde_json::json!({
            "schema_version": 1, "railvib_version": "0.1.0", "git_commit": "abc1234",
            "case": "c", "status": "complete", "analysis_window": [0.2, 0.3],
            "speed_in_window": null, "time_step": 7.6e-7, "wall_time": 1.0,
            "wheels": [wheel()]
        })
    }

    #[test]
    fn a_summary_reads_typed_with_null_as_nan_and_a_missing_key_named() {
        let p = Path::new("/runs/x/summary.json");
        let r = SummaryRecord::from_value(p, &summary()).unwrap();
        assert!(r.speed_in_window.0.is_nan());
        assert_eq!(r.wheels[0].contact_force.high_frequency.band_peak, None);
        assert_eq!(r.git_commit.as_deref(), Some("abc1234"));
        let f = wheel_figures(0, &r.wheels[0]);
        assert_eq!(f.sleeper_passing, [30.0, 2.0]);
        assert!(f.band_peak[0].is_nan());

        let mut s = summary();
        s["wheels"][0]["contact_force"]["high_frequency"]
            .as_object_mut()
            .unwrap()
            .remove("cutoff");
        let e = SummaryRecord::from_value(p, &s).unwrap_err().to_string();
        assert!(
            e.contains("/runs/x/summary.json")
                && e.contains("`wheels[0].contact_force.high_frequency.cutoff`"),
            "{e}"
        );
        // `band_peak` may be null, not absent.
        let mut s = summary();
        s["wheels"][0]["contact_force"]["high_frequency"]
            .as_object_mut()
            .unwrap()
            .remove("band_peak");
        let e = SummaryRecord::from_value(p, &s).unwrap_err().to_string();
        assert!(e.contains("high_frequency.band_peak`"), "{e}");
        let mut s = summary();
        s.as_object_mut().unwrap().remove("time_step");
        let e = SummaryRecord::from_value(p, &s).unwrap_err().to_string();
        assert!(e.contains("no key `time_step`"), "{e}");
        let mut s = summary();
        s["wheels"][0]["contact_force"]["mean"] = "x".into();
        let e = SummaryRecord::from_value(p, &s).unwrap_err().to_string();
        assert!(e.contains("wheels[0].contact_force.mean"), "{e}");
        // A summary of a newer layout is refused; one from before schema_version reads.
        let mut s = summary();
        s["schema_version"] = 2.into();
        let e = SummaryRecord::from_value(p, &s).unwrap_err().to_string();
        assert!(e.contains("schema_version 2 is newer"), "{e}");
        let mut s = summary();
        for k in ["schema_version", "railvib_version", "git_commit"] {
            s.as_object_mut().unwrap().remove(k);
        }
        assert_eq!(
            SummaryRecord::from_value(p, &s).unwrap().schema_version,
            None
        );
    }
}
