//! `railvib study`: every case of the source study's comparison, run or reused, and the report
//! (`report.html`, `report.md`) with railvib's version of each figure and table beside the
//! study's values (`docs/study_values.toml`).
//!
//! - [`plan`]: the parts (runs, receptances, mesh, static contact, cantilever), each a launch
//!   config with the study's overrides, and which need `--plane`.
//! - [`config_hash`]: the resolved config without the fields that cannot change a result
//!   (names, transport, threads, telemetry, plots); it decides whether a folder is reused.
//! - [`Study::run`]: reuses `DIR/runs/<part>` or a matching folder of `--runs`, runs the rest
//!   in this process, and keeps `DIR/study.json` up to date after each part, so an interrupted
//!   study resumes where it stopped.
//! - [`report`]: the pages, from the parts' folders and the study values.

pub mod figures;
pub mod report;
pub mod schematic;
pub mod values;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, RunConfig, TrackModelKind};
use crate::coupling::in_process::RunEnd;
use crate::error::RunError;
use crate::output::run_folder::INCOMPLETE_MARKER;
use crate::run::Progress;

/// Errors of `railvib study`.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The study-values file is malformed.
    #[error("study values (docs/study_values.toml): {0}")]
    Values(String),
    /// A part's config does not load.
    #[error("part `{part}`: {source}")]
    Config {
        /// Part id.
        part: String,
        /// Why.
        source: ConfigError,
    },
    /// A part failed while running.
    #[error("part `{part}` failed: {source}")]
    Part {
        /// Part id.
        part: String,
        /// Why.
        source: Box<RunError>,
    },
    /// The output folder cannot be used.
    #[error("{dir}: {message}")]
    Folder {
        /// The folder.
        dir: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The report could not be written.
    #[error("report: {0}")]
    Report(String),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> StudyError + '_ {
    move |source| StudyError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// What a part computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PartKind {
    /// A time-domain run (`railvib run`).
    Run,
    /// A frequency sweep (`railvib receptance`).
    Receptance,
    /// The plane model's mesh and its pictures (`railvib mesh`).
    Mesh,
    /// The static contact at three element sizes (`railvib contact`).
    Contact,
    /// The cantilever on the transition meshes (`railvib cantilever`).
    Cantilever,
}

impl PartKind {
    /// The railvib command that makes such a folder.
    pub fn command(self) -> &'static str {
        match self {
            Self::Run => "run",
            Self::Receptance => "receptance",
            Self::Mesh => "mesh",
            Self::Contact => "contact",
            Self::Cantilever => "cantilever",
        }
    }

    /// The file whose presence (with no `INCOMPLETE`) marks a finished folder.
    pub fn main_file(self) -> &'static str {
        match self {
            Self::Run | Self::Receptance => "summary.json",
            Self::Mesh => "mesh.json",
            Self::Contact => "contact.json",
            Self::Cantilever => "cantilever.json",
        }
    }
}

/// One part of the study.
#[derive(Debug, Clone)]
pub struct Part {
    /// Id, also the folder name under `DIR/runs/`.
    pub id: &'static str,
    /// What it computes.
    pub kind: PartKind,
    /// A plane time-domain run: only with `--plane`.
    pub plane_run: bool,
    /// The launch config it starts from (`launch_configs/<file>`, embedded).
    pub launch_config: &'static str,
    text: &'static str,
    /// The study's overrides of the launch config (`--set` syntax).
    pub overrides: Vec<String>,
    /// The figures and tables it feeds.
    pub feeds: &'static str,
}

macro_rules! launch {
    ($f:literal) => {
        ($f, include_str!(concat!("../../launch_configs/", $f)))
    };
}

/// Overrides every part gets: no ROS 2 participant (the report needs none; MCAP stays), the
/// in-process transport for runs (bit-identical to two processes). Neither enters the hash.
const COMMON: [&str; 1] = ["telemetry.ros.enabled=false"];

/// The quick study's overrides per kind and track model: short runs, coarse sweeps, coarse
/// plane meshes. Its report says it is not the study's cases.
fn quick_overrides(id: &str, kind: PartKind, model: TrackModelKind) -> Vec<&'static str> {
    match (kind, model) {
        // The three meshes of Fig. 4 over a shorter window: the 0.875 mm mesh steps 5× finer.
        (PartKind::Run, TrackModelKind::Beam) if id.starts_with("beam_mesh_") => {
            vec!["motion.end_time=0.012", "motion.ramp_time=0.008"]
        }
        (PartKind::Run, TrackModelKind::Beam) => {
            vec!["motion.end_time=0.03", "motion.ramp_time=0.02"]
        }
        (PartKind::Receptance, TrackModelKind::Beam) => vec!["receptance.frequency_step=10.0"],
        (PartKind::Receptance, TrackModelKind::Plane) => vec![
            "receptance.frequency_step=40.0",
            "track.plane.contact_element_size=1.75e-3",
            "track.support.bays=20",
        ],
        (PartKind::Mesh | PartKind::Contact, TrackModelKind::Plane) => {
            vec!["track.plane.contact_element_size=1.75e-3"]
        }
        _ => vec![],
    }
}

/// The study's parts, cheap ones first. `quick` swaps in the quick overrides and, for the
/// plane runs, the smoke cases.
pub fn plan(quick: bool) -> Vec<Part> {
    let shapes_beam = "receptance.shape_frequencies=[45.0, 55.0, 65.0, 340.0, 935.0]".to_string();
    let shapes_plane =
        "receptance.shape_frequencies=[45.0, 55.0, 65.0, 435.0, 600.0, 700.0, 855.0, 970.0, 1150.0]"
            .to_string();
    let mut parts = vec![
        part(
            "cantilever",
            PartKind::Cantilever,
            launch!("beam_single_21.toml"),
            vec![],
            "Figs. 8, 10, Table 4",
        ),
        part(
            "beam_single_21",
            PartKind::Run,
            launch!("beam_single_21.toml"),
            vec![],
            "Figs. 3, 22, 23, Table 1",
        ),
        part(
            "beam_single_42",
            PartKind::Run,
            launch!("beam_single_42.toml"),
            vec![],
            "Figs. 3, 24, 25",
        ),
        part(
            "beam_single_21_stationary",
            PartKind::Run,
            launch!("beam_single_21_stationary.toml"),
            vec![],
            "Figs. 1, 5",
        ),
        part(
            "beam_bogie_21",
            PartKind::Run,
            launch!("beam_bogie_21.toml"),
            vec![],
            "Figs. 27–29, Table 5",
        ),
        part(
            "beam_mesh_8p75mm",
            PartKind::Run,
            launch!("beam_mesh_8p75mm.toml"),
            vec![],
            "Fig. 4, Table 2",
        ),
        part(
            "beam_mesh_4p375mm",
            PartKind::Run,
            launch!("beam_mesh_4p375mm.toml"),
            vec![],
            "Fig. 4, Table 2",
        ),
        part(
            "beam_mesh_0p875mm",
            PartKind::Run,
            launch!("beam_mesh_0p875mm.toml"),
            vec![],
            "Fig. 4, Table 2",
        ),
        part(
            "beam_receptance",
            PartKind::Receptance,
            launch!("beam_receptance_mid_span.toml"),
            vec![shapes_beam],
            "Figs. 13–16, 18–20",
        ),
        part(
            "plane_mesh",
            PartKind::Mesh,
            launch!("plane_single_21.toml"),
            vec![],
            "Figs. 6, 7, 9, Table 3",
        ),
        part(
            "plane_contact",
            PartKind::Contact,
            launch!("plane_single_21.toml"),
            vec![],
            "Fig. 11",
        ),
        // 3 Hz, not the launch config's 1 Hz: 401 frequencies in about 2 min instead of 6.5.
        part(
            "plane_receptance",
            PartKind::Receptance,
            launch!("plane_receptance_mid_span.toml"),
            vec![shapes_plane, "receptance.frequency_step=3.0".into()],
            "Figs. 13–21",
        ),
    ];
    let plane = if quick {
        [
            (
                "plane_single_21",
                launch!("plane_smoke_single.toml"),
                vec![],
            ),
            (
                "plane_single_42",
                launch!("plane_smoke_single.toml"),
                vec!["motion.speed=42.0".to_string()],
            ),
            ("plane_bogie_21", launch!("plane_smoke_bogie.toml"), vec![]),
        ]
    } else {
        [
            ("plane_single_21", launch!("plane_single_21.toml"), vec![]),
            ("plane_single_42", launch!("plane_single_42.toml"), vec![]),
            ("plane_bogie_21", launch!("plane_bogie_21.toml"), vec![]),
        ]
    };
    let feeds = ["Figs. 22, 23", "Figs. 24, 25", "Figs. 27–29"];
    for ((id, lc, ov), feeds) in plane.into_iter().zip(feeds) {
        let mut p = part(id, PartKind::Run, lc, ov, feeds);
        p.plane_run = true;
        parts.push(p);
    }
    parts
}

fn part(
    id: &'static str,
    kind: PartKind,
    (file, text): (&'static str, &'static str),
    overrides: Vec<String>,
    feeds: &'static str,
) -> Part {
    Part {
        id,
        kind,
        plane_run: false,
        launch_config: file,
        text,
        overrides,
        feeds,
    }
}

impl Part {
    /// The part's resolved config: its launch config, the study's overrides, the common ones
    /// and, in a quick study, the quick ones.
    pub fn config(&self, quick: bool) -> Result<RunConfig, StudyError> {
        let err = |source| StudyError::Config {
            part: self.id.to_string(),
            source,
        };
        let origin = format!("launch_configs/{} (embedded)", self.launch_config);
        let base = RunConfig::from_toml_with_overrides(self.text, &origin, &[]).map_err(err)?;
        let mut ov: Vec<String> = self.overrides.clone();
        ov.extend(COMMON.iter().map(|s| s.to_string()));
        if self.kind == PartKind::Run {
            ov.push("coupling.transport=\"in_process\"".into());
        }
        if quick {
            ov.extend(
                quick_overrides(self.id, self.kind, base.track.model)
                    .into_iter()
                    .map(String::from),
            );
        }
        RunConfig::from_toml_with_overrides(self.text, &origin, &ov).map_err(err)
    }

    /// The command that makes this part's folder by hand (the study runs it in-process).
    pub fn command(&self, quick: bool, dir: &Path) -> String {
        let mut s = format!(
            "railvib {} launch_configs/{}",
            self.kind.command(),
            self.launch_config
        );
        if self.kind == PartKind::Cantilever {
            s = "railvib cantilever".into();
        }
        let mut ov = self.overrides.clone();
        if quick {
            if let Ok(c) = RunConfig::from_toml_with_overrides(self.text, "", &[]) {
                ov.extend(
                    quick_overrides(self.id, self.kind, c.track.model)
                        .into_iter()
                        .map(String::from),
                );
            }
        }
        for o in ov {
            s.push_str(&format!(" --set '{o}'"));
        }
        s.push_str(&format!(
            " --out {}",
            dir.join("runs").join(self.id).display()
        ));
        s
    }
}

/// Keys of the resolved config that cannot change a result: names, the transport and its
/// waiting, thread counts and placement (results are bit-identical across them), telemetry
/// and plots.
pub const HASH_EXCLUDED: [&str; 13] = [
    "name",
    "description",
    "coupling.transport",
    "coupling.wait",
    "coupling.spin_time",
    "coupling.peer_timeout",
    "coupling.connect_timeout",
    "coupling.track_threads",
    "coupling.placement",
    "coupling.shared_core_main_share",
    "integration.threads",
    "telemetry",
    "output.plots",
];

/// The config as a TOML table without [`HASH_EXCLUDED`].
pub fn hashed_table(cfg: &RunConfig) -> toml::Table {
    fn remove(t: &mut toml::Table, path: &[&str]) {
        match path {
            [last] => {
                t.remove(*last);
            }
            [first, rest @ ..] => {
                if let Some(sub) = t.get_mut(*first).and_then(|v| v.as_table_mut()) {
                    remove(sub, rest);
                }
            }
            [] => {}
        }
    }
    let mut t: toml::Table = cfg.to_toml().parse().unwrap_or_default();
    for key in HASH_EXCLUDED {
        let path: Vec<&str> = key.split('.').collect();
        remove(&mut t, &path);
    }
    t
}

/// A 64-bit FNV-1a hash (hex) of the config's canonical TOML without [`HASH_EXCLUDED`]: equal
/// for configs that give the same results, whatever transport, threads or telemetry ran.
pub fn config_hash(cfg: &RunConfig) -> String {
    let text = toml::to_string(&hashed_table(cfg)).unwrap_or_default();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The dotted keys whose values differ between two configs (hashed fields only).
pub fn differing_keys(a: &RunConfig, b: &RunConfig) -> Vec<String> {
    fn walk(prefix: &str, a: &toml::Value, b: Option<&toml::Value>, out: &mut Vec<String>) {
        match (a, b) {
            (toml::Value::Table(ta), Some(toml::Value::Table(tb))) => {
                for (k, va) in ta {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, va, tb.get(k), out);
                }
                for k in tb.keys().filter(|k| !ta.contains_key(*k)) {
                    out.push(if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    });
                }
            }
            (va, Some(vb)) if va == vb => {}
            _ => out.push(prefix.to_string()),
        }
    }
    let (ta, tb) = (
        toml::Value::Table(hashed_table(a)),
        toml::Value::Table(hashed_table(b)),
    );
    let mut out = Vec::new();
    walk("", &ta, Some(&tb), &mut out);
    out
}

/// Why a folder cannot stand for a part, or `Ok` with its config.
pub fn check_folder(dir: &Path, kind: PartKind, want: &RunConfig) -> Result<RunConfig, String> {
    let cfg_path = dir.join("config.toml");
    let text =
        std::fs::read_to_string(&cfg_path).map_err(|e| format!("no readable config.toml ({e})"))?;
    let cfg = RunConfig::from_toml_in(&text, &cfg_path.display().to_string(), &[], Some(dir))
        .map_err(|e| format!("its config.toml does not load: {e}"))?;
    if config_hash(&cfg) != config_hash(want) {
        let keys = differing_keys(want, &cfg);
        let shown: Vec<&str> = keys.iter().take(6).map(String::as_str).collect();
        return Err(format!(
            "its config differs ({}{})",
            shown.join(", "),
            if keys.len() > 6 { ", …" } else { "" }
        ));
    }
    if dir.join(INCOMPLETE_MARKER).exists() {
        let why = std::fs::read_to_string(dir.join(INCOMPLETE_MARKER)).unwrap_or_default();
        return Err(format!("it is incomplete ({})", why.trim()));
    }
    let main = dir.join(kind.main_file());
    let text =
        std::fs::read_to_string(&main).map_err(|_| format!("it has no {}", kind.main_file()))?;
    if kind == PartKind::Run {
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("summary.json is unreadable: {e}"))?;
        let status = v["status"].as_str().unwrap_or("");
        if status != "complete" {
            return Err(format!("its summary says `{status}`, not complete"));
        }
    }
    Ok(cfg)
}

/// Settings of one study.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// The study's folder.
    pub out: PathBuf,
    /// Also run the plane time-domain cases.
    pub plane: bool,
    /// Folders of earlier runs to reuse when their config matches.
    pub runs: Vec<PathBuf>,
    /// Continue in a folder that holds another study's runs.
    pub resume: bool,
    /// The quick study (short runs, coarse meshes), for CI.
    pub quick: bool,
}

/// How a part stands after the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "state")]
pub enum PartState {
    /// Ran in this study.
    Ran {
        /// Its folder.
        folder: PathBuf,
        /// Wall time [s].
        wall_time: f64,
    },
    /// Reused from an earlier study or run.
    Reused {
        /// Its folder.
        folder: PathBuf,
        /// Wall time it took when it ran [s], if recorded.
        wall_time: Option<f64>,
    },
    /// Not made: needs `--plane`, failed or was interrupted.
    Missing {
        /// Why.
        reason: String,
    },
}

/// One part in `study.json` and the report.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PartRecord {
    /// Part id.
    pub id: String,
    /// What it computes.
    pub kind: PartKind,
    /// Hash of its resolved config ([`config_hash`]).
    pub config_hash: String,
    /// Estimated wall time before it ran [s].
    pub estimate: f64,
    /// Its state.
    #[serde(flatten)]
    pub state: PartState,
    /// Folders looked at and not used, with the reason.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rejected: Vec<(PathBuf, String)>,
    /// The command that makes it by hand.
    pub command: String,
}

impl PartRecord {
    /// The folder holding its outputs, if it has one.
    pub fn folder(&self) -> Option<&Path> {
        match &self.state {
            PartState::Ran { folder, .. } | PartState::Reused { folder, .. } => Some(folder),
            PartState::Missing { .. } => None,
        }
    }
}

/// `DIR/study.json`: the study's settings and the state of every part.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyRecord {
    /// The railvib version that wrote it.
    pub railvib_version: String,
    /// A quick study.
    pub quick: bool,
    /// With the plane time-domain cases.
    pub plane: bool,
    /// Every part in plan order.
    pub parts: Vec<PartRecord>,
    /// True once every planned part ran or was reused and the report is written.
    pub finished: bool,
}

/// What the caller sees of the study's progress.
pub trait StudyObserver {
    /// The plan is made: parts to run, their estimated total [s].
    fn planned(&self, _to_run: usize, _reused: usize, _estimate: f64) {}
    /// Part `index` (1-based of `count` to run) starts; `size` describes the model.
    fn part_start(&self, _index: usize, _count: usize, _part: &Part, _size: &str, _estimate: f64) {}
    /// The progress of the running part's steps or frequencies.
    fn progress(&self) -> &(dyn Progress + Sync);
    /// A folder of the same case under `--runs` (or the part's own folder) is not reused:
    /// `why` says how its config differs.
    fn rejected(&self, _part: &Part, _folder: &Path, _why: &str) {}
    /// The part ended; `remaining` is the new estimate of the rest [s].
    fn part_end(&self, _part: &Part, _state: &PartState, _remaining: f64) {}
}

fn wheels(cfg: &RunConfig) -> f64 {
    match cfg.vehicle.model {
        crate::config::VehicleModelKind::SingleWheel => 1.0,
        _ => 2.0,
    }
}

/// The estimated wall time of a part [s] on this host, from its model size, and a one-line
/// description of that size.
pub fn estimate(part: &Part, cfg: &RunConfig) -> (f64, String) {
    let beam_dofs = |c: &RunConfig| {
        let len = c.track.support.sleeper_spacing * c.track.support.bays as f64
            + 2.0 * c.track.support.overhang;
        let elements = (len / c.track.mesh.element_size).round();
        (
            elements,
            2.0 * (elements + 1.0) + (c.track.support.bays + 1) as f64,
        )
    };
    let wave = (cfg.track.rail.youngs_modulus / cfg.track.rail.density).sqrt();
    match (part.kind, cfg.track.model) {
        (PartKind::Run, TrackModelKind::Beam) => {
            let (el, dofs) = beam_dofs(cfg);
            let dt = cfg.integration.safety_factor * cfg.track.mesh.element_size / wave;
            let steps = cfg.motion.end_time / dt;
            // 2.6e-10 s per DOF-step: 3 s for the 22 k DOFs and 394 733 steps of the default;
            // the stationary load steps one track per load point.
            let copies = match cfg.contact.load {
                crate::config::ContactLoad::Moving => 1.0,
                crate::config::ContactLoad::Stationary => cfg.contact.stationary_points as f64,
            };
            let what = if copies > 1.0 {
                format!("beam, {copies:.0} tracks of {el:.0} elements, ≈ {steps:.0} steps")
            } else {
                format!("beam, {el:.0} elements, ≈ {steps:.0} steps")
            };
            (0.2 + 2.6e-10 * dofs * steps * wheels(cfg) * copies, what)
        }
        (PartKind::Run, TrackModelKind::Plane) => {
            let h = cfg.track.plane.contact_element_size;
            // 91 119 elements at 0.875 mm over the 6.5 m path; steps at 0.145 µs per 0.875 mm.
            let elements = 91_119.0 * (8.75e-4 / h).powf(1.2) * wheels(cfg)
                / (1.0 + 0.45 * (wheels(cfg) - 1.0));
            let steps = cfg.motion.end_time / (1.45e-7 * h / 8.75e-4);
            (
                20.0 + 1.2e-8 * elements * steps,
                format!("plane, ≈ {elements:.0} elements, ≈ {steps:.0} steps"),
            )
        }
        (PartKind::Receptance, model) => {
            let r = &cfg.receptance;
            let n = ((r.frequency_max - r.frequency_min) / r.frequency_step).floor() + 1.0;
            match model {
                TrackModelKind::Beam => {
                    let (_, dofs) = beam_dofs(cfg);
                    (1.0 + 6e-8 * dofs * n, format!("beam, {n:.0} frequencies"))
                }
                TrackModelKind::Plane => {
                    let h = cfg.track.plane.contact_element_size;
                    let bays = cfg.track.support.bays as f64 / 69.0;
                    let scale = bays * (8.75e-4 / h).powf(0.5);
                    (
                        10.0 + 0.16 * n * scale.powf(1.3),
                        format!("plane, {n:.0} frequencies"),
                    )
                }
            }
        }
        (PartKind::Mesh, _) => (8.0, "plane mesh and pictures".into()),
        (PartKind::Contact, _) => (20.0, "static contact, 5 solves".into()),
        (PartKind::Cantilever, _) => (1.0, "9 cantilever meshes".into()),
    }
}

/// A study in a folder.
pub struct Study {
    opts: StudyOptions,
    parts: Vec<(Part, RunConfig)>,
}

impl Study {
    /// Loads every part's config; fails before anything runs if one does not load.
    pub fn new(opts: StudyOptions) -> Result<Self, StudyError> {
        let parts = plan(opts.quick)
            .into_iter()
            .map(|p| {
                let c = p.config(opts.quick)?;
                Ok((p, c))
            })
            .collect::<Result<Vec<_>, StudyError>>()?;
        Ok(Self { opts, parts })
    }

    /// The parts with their configs.
    pub fn parts(&self) -> &[(Part, RunConfig)] {
        &self.parts
    }

    fn record_path(&self) -> PathBuf {
        self.opts.out.join("study.json")
    }

    /// Refuses an `--out` that holds another study (different settings or configs) or other
    /// files, unless `--resume`; returns the earlier record, if any.
    fn check_out(&self) -> Result<Option<StudyRecord>, StudyError> {
        let out = &self.opts.out;
        if !out.exists() {
            return Ok(None);
        }
        if !out.is_dir() {
            return Err(StudyError::Folder {
                dir: out.clone(),
                message: "exists and is not a folder; give another --out".into(),
            });
        }
        let path = self.record_path();
        let earlier: Option<StudyRecord> = match std::fs::read_to_string(&path) {
            Ok(t) => Some(serde_json::from_str(&t).map_err(|e| StudyError::Folder {
                dir: out.clone(),
                message: format!("study.json is unreadable ({e}); remove it or give another --out"),
            })?),
            Err(_) => None,
        };
        let empty = std::fs::read_dir(out).map_err(io(out))?.next().is_none();
        match &earlier {
            None if !empty && !self.opts.resume => Err(StudyError::Folder {
                dir: out.clone(),
                message: "is not empty and holds no study.json: give an empty or new --out, or --resume to work in it".into(),
            }),
            Some(rec) if !self.opts.resume => {
                let mut diffs = Vec::new();
                if rec.quick != self.opts.quick {
                    diffs.push(format!(
                        "it is a {} study",
                        if rec.quick { "quick" } else { "full" }
                    ));
                }
                for (p, c) in &self.parts {
                    if let Some(r) = rec.parts.iter().find(|r| r.id == p.id) {
                        if r.config_hash != config_hash(c) {
                            diffs.push(format!("part `{}` has another config", p.id));
                        }
                    }
                }
                if diffs.is_empty() {
                    Ok(earlier)
                } else {
                    Err(StudyError::Folder {
                        dir: out.clone(),
                        message: format!(
                            "holds a different study's runs ({}): give another --out, or --resume to rerun what differs",
                            diffs.join("; ")
                        ),
                    })
                }
            }
            _ => Ok(earlier),
        }
    }

    /// Candidate folders under each `--runs` folder: itself, its subfolders and their
    /// subfolders (a study's `runs/`), where a `config.toml` is.
    fn candidates(&self) -> Vec<PathBuf> {
        let mut out = Vec::new();
        let visit = |d: &Path, depth: usize, out: &mut Vec<PathBuf>| {
            fn rec(d: &Path, depth: usize, out: &mut Vec<PathBuf>) {
                if d.join("config.toml").is_file() {
                    out.push(d.to_path_buf());
                }
                if depth == 0 {
                    return;
                }
                if let Ok(rd) = std::fs::read_dir(d) {
                    let mut subs: Vec<PathBuf> = rd
                        .filter_map(|e| e.ok().map(|e| e.path()))
                        .filter(|p| p.is_dir())
                        .collect();
                    subs.sort();
                    for s in subs {
                        rec(&s, depth - 1, out);
                    }
                }
            }
            rec(d, depth, out)
        };
        for r in &self.opts.runs {
            visit(r, 2, &mut out);
        }
        out
    }

    /// Runs or reuses every part, writing `study.json` after each, then the report. An
    /// interruption stops after the running part (its folder stays incomplete) and still
    /// writes the report. Returns the record and whether it was interrupted.
    pub fn run(
        &self,
        observer: &dyn StudyObserver,
        interrupt: &AtomicBool,
    ) -> Result<(StudyRecord, bool), StudyError> {
        let _earlier = self.check_out()?;
        let out = &self.opts.out;
        let runs_dir = out.join("runs");
        std::fs::create_dir_all(&runs_dir).map_err(io(&runs_dir))?;
        let candidates = self.candidates();
        let mut records = Vec::new();
        let mut to_run = Vec::new();
        for (i, (p, c)) in self.parts.iter().enumerate() {
            let hash = config_hash(c);
            let (est, _) = estimate(p, c);
            let mut rec = PartRecord {
                id: p.id.to_string(),
                kind: p.kind,
                config_hash: hash.clone(),
                estimate: est,
                state: PartState::Missing {
                    reason: String::new(),
                },
                rejected: Vec::new(),
                command: p.command(self.opts.quick, out),
            };
            let own = runs_dir.join(p.id);
            let mut found = None;
            if own.exists() {
                match check_folder(&own, p.kind, c) {
                    Ok(_) => found = Some(own.clone()),
                    Err(why) => rec.rejected.push((own.clone(), why)),
                }
            }
            if found.is_none() {
                for cand in &candidates {
                    let same_case = std::fs::read_to_string(cand.join("config.toml"))
                        .ok()
                        .and_then(|t| t.parse::<toml::Table>().ok())
                        .and_then(|t| t.get("name").and_then(|n| n.as_str()).map(String::from))
                        .map(|n| n == c.name)
                        .unwrap_or(false)
                        && cand.join(p.kind.main_file()).is_file();
                    match check_folder(cand, p.kind, c) {
                        Ok(_) => {
                            found = Some(cand.clone());
                            break;
                        }
                        Err(why) if same_case => rec.rejected.push((cand.clone(), why)),
                        Err(_) => {}
                    }
                }
            }
            for (folder, why) in &rec.rejected {
                observer.rejected(p, folder, why);
            }
            if let Some(f) = found {
                let wall = read_wall_time(&f, p.kind);
                rec.state = PartState::Reused {
                    folder: std::fs::canonicalize(&f).unwrap_or(f),
                    wall_time: wall,
                };
            } else if p.plane_run && !self.opts.plane {
                rec.state = PartState::Missing {
                    reason: format!(
                        "a plane time-domain case (about {}): run the study with --plane",
                        human_time(est)
                    ),
                };
            } else {
                to_run.push(i);
            }
            records.push(rec);
        }
        let mut record = StudyRecord {
            railvib_version: env!("CARGO_PKG_VERSION").to_string(),
            quick: self.opts.quick,
            plane: self.opts.plane,
            parts: records,
            finished: false,
        };
        self.save(&record)?;
        let planned: f64 = to_run.iter().map(|&i| record.parts[i].estimate).sum();
        observer.planned(to_run.len(), record.parts.len() - to_run.len(), planned);
        // Measured over estimated wall time, per kind and model, as parts finish.
        let mut factor: BTreeMap<(u8, bool), f64> = BTreeMap::new();
        let mut interrupted = false;
        for (k, &i) in to_run.iter().enumerate() {
            let (p, c) = &self.parts[i];
            let key = (p.kind as u8, c.track.model == TrackModelKind::Plane);
            let (est0, size) = estimate(p, c);
            let est = est0 * factor.get(&key).copied().unwrap_or(1.0);
            observer.part_start(k + 1, to_run.len(), p, &size, est);
            let dir = runs_dir.join(p.id);
            if dir.exists() {
                std::fs::remove_dir_all(&dir).map_err(io(&dir))?;
            }
            let t0 = Instant::now();
            let result = run_part(p, c, &dir, observer.progress(), interrupt);
            let wall = t0.elapsed().as_secs_f64();
            let state = match result {
                Ok(true) => {
                    factor.insert(key, (wall / est0).clamp(0.05, 20.0));
                    write_marker(&dir, p, c, wall, est)?;
                    PartState::Ran {
                        folder: std::fs::canonicalize(&dir).unwrap_or(dir),
                        wall_time: wall,
                    }
                }
                Ok(false) => {
                    interrupted = true;
                    PartState::Missing {
                        reason: "interrupted; rerun the same command to resume".into(),
                    }
                }
                Err(e) => PartState::Missing {
                    reason: format!("failed: {e}"),
                },
            };
            // Later parts of a kind already measured are rescaled.
            let rest: f64 = to_run[k + 1..]
                .iter()
                .map(|&j| {
                    let (q, qc) = &self.parts[j];
                    let kk = (q.kind as u8, qc.track.model == TrackModelKind::Plane);
                    estimate(q, qc).0 * factor.get(&kk).copied().unwrap_or(1.0)
                })
                .sum();
            observer.part_end(p, &state, rest);
            record.parts[i].state = state;
            self.save(&record)?;
            if interrupted {
                break;
            }
        }
        record.finished = record
            .parts
            .iter()
            .all(|r| !matches!(r.state, PartState::Missing { .. }));
        report::write(out, &self.parts, &record)?;
        self.save(&record)?;
        Ok((record, interrupted))
    }

    fn save(&self, record: &StudyRecord) -> Result<(), StudyError> {
        let path = self.record_path();
        let text =
            serde_json::to_string_pretty(record).map_err(|e| StudyError::Report(e.to_string()))?;
        let tmp = self.opts.out.join(".study.json.tmp");
        std::fs::write(&tmp, text).map_err(io(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(io(&path))
    }
}

/// `study_part.json` in a folder the study made: which part, its hash, how long it took.
fn write_marker(
    dir: &Path,
    p: &Part,
    c: &RunConfig,
    wall: f64,
    est: f64,
) -> Result<(), StudyError> {
    let v = serde_json::json!({
        "part": p.id,
        "kind": p.kind,
        "config_hash": config_hash(c),
        "railvib_version": env!("CARGO_PKG_VERSION"),
        "wall_time": wall,
        "estimate": est,
    });
    let path = dir.join("study_part.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap_or_default()).map_err(io(&path))
}

/// The wall time a reused folder records: the study's marker, else the run's summary.
fn read_wall_time(dir: &Path, kind: PartKind) -> Option<f64> {
    let read = |f: &str| -> Option<serde_json::Value> {
        serde_json::from_str(&std::fs::read_to_string(dir.join(f)).ok()?).ok()
    };
    if let Some(v) = read("study_part.json") {
        return v["wall_time"].as_f64();
    }
    match kind {
        PartKind::Run => read("summary.json")
            .and_then(|v| Some(v["wall_time"].as_f64()? + v["setup_time"].as_f64()?)),
        PartKind::Receptance => read("summary.json").and_then(|v| v["wall_time"].as_f64()),
        _ => None,
    }
}

/// Runs one part into `dir`: `Ok(true)` when it finished, `Ok(false)` when interrupted.
fn run_part(
    p: &Part,
    c: &RunConfig,
    dir: &Path,
    progress: &(dyn Progress + Sync),
    interrupt: &AtomicBool,
) -> Result<bool, StudyError> {
    let err = |e: RunError| StudyError::Part {
        part: p.id.to_string(),
        source: Box::new(e),
    };
    match p.kind {
        PartKind::Run => {
            let sim = crate::run::execute(c, dir, progress, interrupt).map_err(err)?;
            Ok(sim.end == RunEnd::Completed)
        }
        PartKind::Receptance => {
            let sweep = match crate::run::receptance::sweep_with(c, progress, interrupt) {
                Err(RunError::SweepInterrupted { .. }) => return Ok(false),
                r => r.map_err(err)?,
            };
            crate::run::receptance::write(c, &sweep, dir).map_err(err)?;
            Ok(true)
        }
        PartKind::Mesh => {
            crate::run::mesh::write(c, dir).map_err(err)?;
            Ok(true)
        }
        PartKind::Contact => {
            crate::run::contact::write_study(c, c.track.plane.friction_coefficient, dir)
                .map_err(err)?;
            Ok(true)
        }
        PartKind::Cantilever => {
            crate::run::cantilever::write(c, dir).map_err(err)?;
            Ok(true)
        }
    }
}

/// "3 s", "4 min 20 s", "1 h 05 min".
pub fn human_time(s: f64) -> String {
    let s = s.max(0.0);
    if s < 9.95 {
        return format!("{s:.1} s");
    }
    let s = s.round() as u64;
    if s < 60 {
        format!("{s} s")
    } else if s < 3600 {
        format!("{} min {:02} s", s / 60, s % 60)
    } else {
        format!("{} h {:02} min", s / 3600, (s % 3600) / 60)
    }
}
