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

use serde::Serialize;
use serde_json::Value;

use super::plot::{line_plot, line_plot_log_y, PlotSpec, Series};
use super::spectrum::AmplitudeSpectrum;
use super::summary::{HighFrequencySummary, SignalStats};
use crate::config::wheel_label;
use crate::config::AnalysisConfig;
use crate::output::column as run_column;
use crate::output::OutputError;

/// One run folder, read.
#[derive(Debug, Clone)]
pub struct RunData {
    /// Label in tables and legends.
    pub label: String,
    /// The folder.
    pub dir: PathBuf,
    /// `summary.json`.
    pub summary: Value,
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

/// The compared figures of one wheel of one run (NaN where the summary lacks a figure).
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
        let n = summary["wheels"]
            .as_array()
            .map(|w| w.len())
            .filter(|&n| n > 0)
            .ok_or_else(|| bad(&sp, "no `wheels`"))?;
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
        let w = &self.summary["analysis_window"];
        [num(&w[0]), num(&w[1])]
    }

    /// The compared figures.
    pub fn figures(&self) -> RunFiguresRow {
        let s = &self.summary;
        let wheels = s["wheels"]
            .as_array()
            .map(|ws| {
                ws.iter()
                    .enumerate()
                    .map(|(i, w)| wheel_figures(i, w))
                    .collect()
            })
            .unwrap_or_default();
        RunFiguresRow {
            label: self.label.clone(),
            dir: self.dir.clone(),
            case: s["case"].as_str().unwrap_or("").to_string(),
            track_model: self.track_model.clone(),
            status: s["status"].as_str().unwrap_or("").to_string(),
            analysis_window: self.window(),
            source: "summary.json".into(),
            sample_rate: 1.0 / num(&s["time_step"]),
            speed: num(&s["speed_in_window"]),
            time_step: num(&s["time_step"]),
            wall_time: num(&s["wall_time"]),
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
        let step = num(&self.summary["time_step"]);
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
                let hf = HighFrequencySummary::of(force, dt, spectrum, &self.analysis);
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
        let s = &self.summary;
        Ok(RunFiguresRow {
            label: self.label.clone(),
            dir: self.dir.clone(),
            case: s["case"].as_str().unwrap_or("").to_string(),
            track_model: self.track_model.clone(),
            status: s["status"].as_str().unwrap_or("").to_string(),
            analysis_window: window,
            source: "timeseries.csv".into(),
            sample_rate: 1.0 / dt,
            speed,
            time_step: num(&s["time_step"]),
            wall_time: num(&s["wall_time"]),
            wheels,
        })
    }
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn pair(v: &Value, a: &str, b: &str) -> [f64; 2] {
    [num(&v[a]), num(&v[b])]
}

fn wheel_figures(i: usize, w: &Value) -> WheelFigures {
    let cf = &w["contact_force"];
    let hf = &cf["high_frequency"];
    let sleeper = cf["sleeper_passing_harmonics"]
        .as_array()
        .and_then(|l| l.iter().find(|x| x["order"].as_u64() == Some(1)))
        .map(|x| pair(x, "frequency", "amplitude"))
        .unwrap_or([f64::NAN; 2]);
    let band = &hf["band"];
    WheelFigures {
        wheel: i,
        label: w["label"].as_str().unwrap_or("").to_string(),
        force_mean: num(&cf["mean"]),
        force_peak_to_peak: num(&cf["peak_to_peak"]),
        force_rms_dynamic: num(&cf["rms_dynamic"]),
        dominant: pair(cf, "dominant_frequency", "dominant_amplitude"),
        sleeper_passing: sleeper,
        high_pass_cutoff: num(&hf["cutoff"]),
        high_frequency_amplitude: num(&hf["amplitude"]),
        high_frequency_rms: num(&hf["rms"]),
        band: [num(&band[0]), num(&band[1])],
        band_peak: pair(&hf["band_peak"], "frequency", "amplitude"),
        wheel_z_mean: num(&w["wheel_displacement"]["mean"]),
        wheel_z_peak_to_peak: num(&w["wheel_displacement"]["peak_to_peak"]),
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
        let l = r.summary["wheels"][i]["label"].as_str().unwrap_or("");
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
}
