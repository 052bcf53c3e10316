//! `railvib compare`: several run folders side by side — the figures the study compares (mean
//! contact force, sleeper-passing line, the high-frequency oscillation and its strongest line,
//! wheel displacement) as a table, and the contact force, its spectrum and the wheel
//! displacement of every run on common plots.
//!
//! A run folder is read through its files only (`summary.json`, `config.toml`,
//! `timeseries.csv`, `spectrum.csv`), so runs of different railvib builds, tracks (beam or
//! plane) and vehicles compare alike. Wheels are matched by index (0 = the leading wheel).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::Value;

use super::plot::{line_plot, line_plot_log_y, PlotSpec, Series};
use crate::error::OutputError;
use crate::run::column as run_column;
use crate::vehicle::wheel_label;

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
fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), OutputError> {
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
        let tp = dir.join("timeseries.csv");
        let (h, c) = read_csv(&tp)?;
        let time = column(&tp, &h, &c, "time [s]")?.to_vec();
        let mut wheels = Vec::with_capacity(n);
        for i in 0..n {
            let l = wheel_label(i, n);
            wheels.push(WheelSeries {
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
            time,
            wheels,
            frequency,
            amplitude,
        })
    }

    fn window(&self) -> [f64; 2] {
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
            speed: num(&s["speed_in_window"]),
            time_step: num(&s["time_step"]),
            wall_time: num(&s["wall_time"]),
            wheels,
        }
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
/// `wheel_displacement.png`) for `runs` into `out`; returns the table.
pub fn write_comparison(
    runs: &[RunData],
    out: &Path,
    max_frequency: f64,
) -> Result<Comparison, OutputError> {
    std::fs::create_dir_all(out).map_err(|e| OutputError::Io {
        path: out.to_path_buf(),
        source: e,
    })?;
    let rows: Vec<RunFiguresRow> = runs.iter().map(|r| r.figures()).collect();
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
        let [w0, w1] = r.window();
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
    for (r, ls) in runs.iter().zip(&labels) {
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
        for (a, l) in r.amplitude.iter().zip(ls) {
            spec.push(Series {
                label: l,
                points: r
                    .frequency
                    .iter()
                    .zip(a)
                    .skip(1)
                    .filter(|(f, _)| **f <= max_frequency)
                    .map(|(f, v)| (*f, *v))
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
