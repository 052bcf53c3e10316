//! The study's report: `report.md` and `report.html` (the same content; the HTML links the
//! images in `figures/` beside it), one section per figure and table of the study in its
//! order, each with railvib's version, a table of railvib's values against the study's
//! (`docs/study_values.toml`) with the difference and its explanation, and the parts that are
//! missing with the command that makes them.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value as Json;

use super::figures::{nearest_shape, Canvas, Figure, RunSignal};
use super::schematic::Model;
use super::values::{Item, Source, Stated, StudyValues};
use super::{human_time, Part, PartRecord, PartState, StudyError, StudyRecord};
use crate::config::RunConfig;
use crate::output::compare::RunData;

/// railvib's side of one value.
#[derive(Debug, Clone, PartialEq)]
pub enum Got {
    /// A number in the value's unit.
    Number(f64),
    /// A text (a config string).
    Text(String),
    /// The part it needs is missing.
    Missing(String),
    /// The source did not resolve (a missing key or an empty list).
    Unresolved(String),
}

/// One row of a value table.
#[derive(Debug, Clone)]
pub struct Row {
    /// Quantity.
    pub quantity: String,
    /// Unit.
    pub unit: String,
    /// railvib's value.
    pub railvib: Got,
    /// The study's value.
    pub study: Stated,
    /// railvib − study and in per cent of the study, when both are numbers.
    pub difference: Option<(f64, f64)>,
    /// Explanation.
    pub explanation: String,
}

/// One section of the report.
#[derive(Debug, Clone)]
pub struct Section {
    /// The study's item.
    pub item: Item,
    /// railvib's images.
    pub figures: Vec<Figure>,
    /// Parts the section needs that are missing.
    pub missing: Vec<String>,
    /// The value table.
    pub rows: Vec<Row>,
}

/// The parts, their configs and records, and a cache of the JSON files read.
pub struct Ctx<'a> {
    parts: BTreeMap<&'a str, (&'a Part, &'a RunConfig, &'a PartRecord)>,
    json: RefCell<BTreeMap<(String, String), Option<Json>>>,
    runs: RefCell<BTreeMap<String, Option<RunData>>>,
}

impl<'a> Ctx<'a> {
    fn new(parts: &'a [(Part, RunConfig)], record: &'a StudyRecord) -> Self {
        let mut m = BTreeMap::new();
        for ((p, c), r) in parts.iter().zip(&record.parts) {
            m.insert(p.id, (p, c, r));
        }
        Self {
            parts: m,
            json: RefCell::new(BTreeMap::new()),
            runs: RefCell::new(BTreeMap::new()),
        }
    }

    fn folder(&self, id: &str) -> Option<&Path> {
        self.parts.get(id).and_then(|(_, _, r)| r.folder())
    }

    fn config(&self, id: &str) -> Option<&RunConfig> {
        self.parts.get(id).map(|(_, c, _)| *c)
    }

    fn json(&self, id: &str, file: &str) -> Option<Json> {
        let key = (id.to_string(), file.to_string());
        if let Some(v) = self.json.borrow().get(&key) {
            return v.clone();
        }
        let v = self.folder(id).and_then(|d| {
            serde_json::from_str::<Json>(&std::fs::read_to_string(d.join(file)).ok()?).ok()
        });
        self.json.borrow_mut().insert(key, v.clone());
        v
    }

    fn run(&self, id: &str) -> Option<RunData> {
        if let Some(v) = self.runs.borrow().get(id) {
            return v.clone();
        }
        let v = self.folder(id).and_then(|d| RunData::read(d, id).ok());
        self.runs.borrow_mut().insert(id.to_string(), v.clone());
        v
    }

    fn missing(&self, id: &str) -> Got {
        Got::Missing(id.to_string())
    }

    /// railvib's value of `src`, in SI units.
    fn resolve(&self, src: &Source) -> Got {
        if let Some(p) = src.part() {
            if !self.parts.contains_key(p) {
                return Got::Unresolved(format!("no part `{p}` in the plan"));
            }
            if self.folder(p).is_none() && !matches!(src, Source::Config { .. }) {
                return self.missing(p);
            }
        }
        match src {
            Source::Config { part, key } => {
                let Some(c) = self.config(part) else {
                    return self.missing(part);
                };
                let t: toml::Table = c.to_toml().parse().unwrap_or_default();
                let mut cur = toml::Value::Table(t);
                for k in key.split('.') {
                    match cur.get(k) {
                        Some(v) => cur = v.clone(),
                        None => return Got::Unresolved(format!("no config key `{key}`")),
                    }
                }
                match cur {
                    toml::Value::Float(f) => Got::Number(f),
                    toml::Value::Integer(i) => Got::Number(i as f64),
                    toml::Value::String(s) => Got::Text(s),
                    toml::Value::Boolean(b) => Got::Text(b.to_string()),
                    v => Got::Text(v.to_string()),
                }
            }
            Source::Json {
                part,
                file,
                pointer,
            } => match self.json(part, file) {
                None => Got::Unresolved(format!("{file} of `{part}` is unreadable")),
                Some(j) => match j.pointer(pointer).and_then(Json::as_f64) {
                    Some(v) => Got::Number(v),
                    None => Got::Unresolved(format!("no number at {pointer} in {file}")),
                },
            },
            Source::Extremum {
                part,
                case,
                list,
                near,
            } => match self.list(part, case, list) {
                Err(e) => Got::Unresolved(e),
                Ok(fs) => fs
                    .into_iter()
                    .min_by(|a, b| (a - near).abs().total_cmp(&(b - near).abs()))
                    .map(Got::Number)
                    .unwrap_or_else(|| Got::Unresolved(format!("`{list}` of `{case}` is empty"))),
            },
            Source::Count {
                part,
                case,
                list,
                band,
            } => match self.list(part, case, list) {
                Err(e) => Got::Unresolved(e),
                Ok(fs) => Got::Number(
                    fs.iter()
                        .filter(|f| (band[0]..=band[1]).contains(*f))
                        .count() as f64,
                ),
            },
            Source::Metric(name) => self.metric(name),
        }
    }

    /// The frequencies of a receptance summary list.
    fn list(&self, part: &str, case: &str, list: &str) -> Result<Vec<f64>, String> {
        let j = self
            .json(part, "summary.json")
            .ok_or_else(|| format!("summary.json of `{part}` is unreadable"))?;
        let cases = j["cases"].as_array().cloned().unwrap_or_default();
        let c = cases
            .iter()
            .find(|c| c["case"].as_str() == Some(case))
            .ok_or_else(|| format!("no case `{case}` in `{part}`"))?;
        Ok(c[list]
            .as_array()
            .map(|l| l.iter().filter_map(|e| e["frequency"].as_f64()).collect())
            .unwrap_or_default())
    }

    fn summary_number(&self, part: &str, pointer: &str) -> Result<f64, Got> {
        if self.folder(part).is_none() {
            return Err(self.missing(part));
        }
        self.json(part, "summary.json")
            .and_then(|j| j.pointer(pointer).and_then(Json::as_f64))
            .ok_or_else(|| Got::Unresolved(format!("no {pointer} in `{part}`")))
    }

    /// Figures computed from several parts or from a config (names in docs/study_values.toml,
    /// all of them in [`METRICS`]).
    fn metric(&self, name: &str) -> Got {
        let two = |a: &str, b: &str, pointer: &str, f: &dyn Fn(f64, f64) -> f64| -> Got {
            match (
                self.summary_number(a, pointer),
                self.summary_number(b, pointer),
            ) {
                (Ok(x), Ok(y)) => Got::Number(f(x, y)),
                (Err(e), _) | (_, Err(e)) => e,
            }
        };
        let plane = |part: &str| self.config(part).map(|c| c.track.plane.clone());
        match name {
            "beam_mesh_mean_difference" => two(
                "beam_mesh_4p375mm",
                "beam_mesh_0p875mm",
                "/wheels/0/wheel_displacement/mean",
                &|a, b| a - b,
            ),
            "beam_mesh_p2p_difference" => two(
                "beam_mesh_4p375mm",
                "beam_mesh_0p875mm",
                "/wheels/0/wheel_displacement/peak_to_peak",
                &|a, b| a - b,
            ),
            "stationary_force_p2p_difference" => two(
                "beam_single_21_stationary",
                "beam_single_21",
                "/wheels/0/contact_force/peak_to_peak",
                &|a, b| a - b,
            ),
            // A default the resolved config does not write out.
            "stationary_points" => match self.config("beam_single_21_stationary") {
                Some(c) => Got::Number(c.contact.stationary_points as f64),
                None => self.missing("beam_single_21_stationary"),
            },
            "stationary_wheel_mean_difference" => two(
                "beam_single_21_stationary",
                "beam_single_21",
                "/wheels/0/wheel_displacement/mean",
                &|a, b| a - b,
            ),
            "stationary_rail_acceleration_difference" => two(
                "beam_single_21_stationary",
                "beam_single_21",
                "/wheels/0/rail_acceleration/rms",
                &|a, b| 100.0 * (a / b - 1.0),
            ),
            "stationary_rail_acceleration_low_band_difference" => {
                // RMS from the one-third-octave bands centred at ≤ 160 Hz (upper edge 180 Hz).
                let low = |part: &str| -> Result<f64, Got> {
                    if self.folder(part).is_none() {
                        return Err(self.missing(part));
                    }
                    let j = self.json(part, "summary.json").ok_or_else(|| {
                        Got::Unresolved(format!("summary.json of `{part}` is unreadable"))
                    })?;
                    let bands = j
                        .pointer("/wheels/0/band_levels/rail_acceleration")
                        .and_then(Json::as_array)
                        .ok_or_else(|| {
                            Got::Unresolved(format!("no rail acceleration band levels in `{part}`"))
                        })?;
                    let e: f64 = bands
                        .iter()
                        .filter(|b| b["frequency"].as_f64().is_some_and(|f| f <= 165.0))
                        .filter_map(|b| b["level"].as_f64())
                        .map(|l| 10f64.powf(l / 10.0))
                        .sum();
                    if e > 0.0 {
                        Ok(e.sqrt())
                    } else {
                        Err(Got::Unresolved(format!(
                            "no bands at or below 160 Hz in `{part}` (a short window)"
                        )))
                    }
                };
                match (low("beam_single_21_stationary"), low("beam_single_21")) {
                    (Ok(a), Ok(b)) => Got::Number(100.0 * (a / b - 1.0)),
                    (Err(e), _) | (_, Err(e)) => e,
                }
            }
            "rail_section_area" | "rail_section_second_moment" => {
                let Some(p) = plane("plane_mesh") else {
                    return self.missing("plane_mesh");
                };
                let bands = [
                    (p.head_height, p.head_width),
                    (p.web_height, p.web_width),
                    (p.foot_height, p.foot_width),
                ];
                let area: f64 = bands.iter().map(|(h, w)| h * w).sum();
                if name == "rail_section_area" {
                    return Got::Number(area);
                }
                // Centroid from the top, then the parallel-axis sum.
                let mut z = 0.0;
                let mut first = 0.0;
                for (h, w) in bands {
                    first += h * w * (z + 0.5 * h);
                    z += h;
                }
                let zc = first / area;
                let mut i = 0.0;
                z = 0.0;
                for (h, w) in bands {
                    let zm = z + 0.5 * h;
                    i += w * h.powi(3) / 12.0 + w * h * (zm - zc).powi(2);
                    z += h;
                }
                Got::Number(i)
            }
            "plane_rail_elements" => match self.json("plane_mesh", "mesh.json") {
                None => self.missing("plane_mesh"),
                Some(j) => Got::Number(
                    j["parts"]
                        .as_array()
                        .map(|ps| {
                            ps.iter()
                                .filter(|p| {
                                    p["part"].as_str().is_some_and(|s| s.starts_with("rail"))
                                })
                                .filter_map(|p| p["elements"].as_f64())
                                .sum()
                        })
                        .unwrap_or(f64::NAN),
                ),
            },
            "contact_peak_pressure_difference" => {
                match self.json("plane_contact", "contact.json") {
                    None => self.missing("plane_contact"),
                    Some(j) => {
                        let peak = |h: f64| {
                            j["solves"].as_array().and_then(|s| {
                                s.iter()
                                    .find(|s| {
                                        s["friction_coefficient"].as_f64() == Some(0.0)
                                            && s["element_size"]
                                                .as_f64()
                                                .is_some_and(|e| (e - h).abs() < 1e-9)
                                    })
                                    .and_then(|s| s["peak_pressure"].as_f64())
                            })
                        };
                        match (peak(8.75e-4), peak(4.375e-4)) {
                            (Some(a), Some(b)) => Got::Number(100.0 * (a / b - 1.0)),
                            _ => Got::Unresolved("no frictionless 0.875 / 0.4375 mm solves".into()),
                        }
                    }
                }
            }
            "bogie_frame_mass" | "bogie_frame_bending_frequency" => {
                let Some(c) = self.config("beam_bogie_21") else {
                    return self.missing("beam_bogie_21");
                };
                let b = &c.vehicle.bogie;
                let a = std::f64::consts::PI * b.frame_radius.powi(2);
                if name == "bogie_frame_mass" {
                    return Got::Number(a * b.frame_length * b.frame_density);
                }
                Got::Number(timoshenko_pinned_first(
                    b.frame_youngs_modulus,
                    b.frame_poisson_ratio,
                    b.frame_density,
                    b.frame_radius,
                    b.frame_length,
                ))
            }
            _ => Got::Unresolved(format!("no metric `{name}`")),
        }
    }
}

/// The names a `metric:<name>` source of docs/study_values.toml may use.
pub const METRICS: [&str; 13] = [
    "beam_mesh_mean_difference",
    "beam_mesh_p2p_difference",
    "stationary_points",
    "stationary_force_p2p_difference",
    "stationary_wheel_mean_difference",
    "stationary_rail_acceleration_difference",
    "stationary_rail_acceleration_low_band_difference",
    "rail_section_area",
    "rail_section_second_moment",
    "plane_rail_elements",
    "contact_peak_pressure_difference",
    "bogie_frame_mass",
    "bogie_frame_bending_frequency",
];

/// First bending frequency [Hz] of a pinned-pinned solid circular Timoshenko beam (shear
/// coefficient 6(1+ν)/(7+6ν)): the lower root of the frequency equation for w = W sin kx,
/// k = π/L.
pub fn timoshenko_pinned_first(e: f64, nu: f64, rho: f64, r: f64, len: f64) -> f64 {
    let (a, i) = (
        std::f64::consts::PI * r * r,
        std::f64::consts::PI * r.powi(4) / 4.0,
    );
    let g = e / (2.0 * (1.0 + nu));
    let kappa = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu);
    let k = std::f64::consts::PI / len;
    let s = kappa * g * a;
    // (ρA x − s k²)(ρI x − EI k² − s) − (s k)² = 0 with x = ω².
    let qa = rho * a * rho * i;
    let qb = -(rho * a * (e * i * k * k + s) + s * k * k * rho * i);
    let qc = s * k * k * (e * i * k * k + s) - (s * k).powi(2);
    let x = (-qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
    x.sqrt() / (2.0 * std::f64::consts::PI)
}

fn rows(ctx: &Ctx<'_>, item: &Item) -> (Vec<Row>, Vec<String>) {
    let mut missing = Vec::new();
    let rows = item
        .value
        .iter()
        .map(|v| {
            let got = match &v.railvib {
                None => Got::Unresolved("railvib states nothing here".into()),
                Some(s) => match Source::parse(s) {
                    Ok(src) => match ctx.resolve(&src) {
                        Got::Number(x) => Got::Number(x * v.scale),
                        g => g,
                    },
                    Err(e) => Got::Unresolved(e),
                },
            };
            if let Got::Missing(p) = &got {
                if !missing.contains(p) {
                    missing.push(p.clone());
                }
            }
            let difference = match (&got, &v.study) {
                (Got::Number(r), Stated::Number(s)) => {
                    let d = r - s;
                    Some((
                        d,
                        if *s != 0.0 {
                            100.0 * d / s.abs()
                        } else {
                            f64::NAN
                        },
                    ))
                }
                _ => None,
            };
            Row {
                quantity: v.quantity.clone(),
                unit: v.unit.clone(),
                railvib: got,
                study: v.study.clone(),
                difference,
                explanation: v.explanation.clone(),
            }
        })
        .collect();
    (rows, missing)
}

/// The images of item `id`, and the parts they need that are missing.
fn figures(ctx: &Ctx<'_>, canvas: &Canvas, id: &str) -> (Vec<Figure>, Vec<String>) {
    let mut figs = Vec::new();
    let mut missing = Vec::new();
    let need = |part: &str, missing: &mut Vec<String>| -> Option<PathBuf> {
        match ctx.folder(part) {
            Some(f) => Some(f.to_path_buf()),
            None => {
                if ctx.parts.contains_key(part) && !missing.iter().any(|m| m == part) {
                    missing.push(part.to_string());
                }
                None
            }
        }
    };
    let copy = |part: &str,
                file: &str,
                name: &str,
                caption: &str,
                missing: &mut Vec<String>,
                figs: &mut Vec<Figure>| {
        if let Some(d) = need(part, missing) {
            if let Some(f) = canvas.copy(&d.join(file), name, caption) {
                figs.push(f);
            }
        }
    };
    let runs_fig = |name: &str,
                    what: RunSignal,
                    sel: &[(&str, &str, usize)],
                    caption: &str,
                    missing: &mut Vec<String>,
                    figs: &mut Vec<Figure>| {
        let mut data = Vec::new();
        for (part, label, wheel) in sel {
            match ctx.run(part) {
                Some(r) if *wheel < r.wheels.len() => data.push((label.to_string(), r, *wheel)),
                _ => {
                    if !missing.iter().any(|m| m == part) {
                        missing.push(part.to_string());
                    }
                }
            }
        }
        if data.is_empty() {
            return;
        }
        let refs: Vec<(String, &RunData, usize)> =
            data.iter().map(|(l, r, w)| (l.clone(), r, *w)).collect();
        if let Ok(f) = canvas.runs(name, what, &refs, caption) {
            figs.push(f);
        }
    };
    let rec_fig = |name: &str,
                   case: &str,
                   fmax: f64,
                   caption: &str,
                   missing: &mut Vec<String>,
                   figs: &mut Vec<Figure>| {
        let mut fs = Vec::new();
        for (part, label) in [("beam_receptance", "beam"), ("plane_receptance", "plane")] {
            match ctx.folder(part) {
                Some(d) => fs.push((label, d.to_path_buf())),
                None => missing.push(part.to_string()),
            }
        }
        if fs.is_empty() {
            return;
        }
        let refs: Vec<(&str, &Path)> = fs.iter().map(|(l, d)| (*l, d.as_path())).collect();
        if let Ok(f) = canvas.accelerance(name, case, &refs, fmax, caption) {
            figs.push(f);
        }
    };
    // Deflection shapes at railvib's own frequency of each model's resonance.
    let shape = |part: &str,
                 case: &str,
                 src: &str,
                 label: &str,
                 missing: &mut Vec<String>,
                 figs: &mut Vec<Figure>| {
        let Some(dir) = ctx.folder(part) else {
            if !missing.iter().any(|m| m == part) {
                missing.push(part.to_string());
            }
            return;
        };
        let f = match Source::parse(src).map(|s| ctx.resolve(&s)) {
            Ok(Got::Number(f)) => f,
            _ => return,
        };
        if let Some((path, fs)) = nearest_shape(dir, case, f) {
            let name = format!(
                "{part}_{}",
                path.file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_default()
            );
            if let Some(fig) = canvas.copy(
                &path,
                &name,
                &format!("{label}: deflection shape at {fs} Hz (case `{case}`)"),
            ) {
                figs.push(fig);
            }
        }
    };
    let m = &mut missing;
    let g = &mut figs;
    match id {
        "fig1" | "fig2" => {
            let (part, model, caption) = if id == "fig1" {
                (
                    "beam_single_21_stationary",
                    Model::Stationary,
                    "the stationary-load beam model, with the values of its run",
                )
            } else {
                (
                    "beam_single_21",
                    Model::Moving,
                    "the moving-force beam model, with the values of its run",
                )
            };
            if let Some(c) = ctx.config(part) {
                if let Ok(f) = canvas.schematic(&format!("{id}_model.png"), model, c, caption) {
                    g.push(f);
                }
            }
        }
        "fig3" => {
            let mut cfgs = Vec::new();
            for p in ["beam_single_21", "beam_single_42"] {
                if let Some(c) = ctx.config(p) {
                    cfgs.push((p, c));
                }
            }
            if let Ok(f) = canvas.speed("fig3_speed.png", &cfgs) {
                g.push(f);
            }
        }
        "fig4" => runs_fig(
            "fig4_wheel_z_meshes.png",
            RunSignal::WheelZ,
            &[
                ("beam_mesh_8p75mm", "8.75 mm", 0),
                ("beam_mesh_4p375mm", "4.375 mm", 0),
                ("beam_mesh_0p875mm", "0.875 mm", 0),
            ],
            "wheel displacement on the three rail meshes",
            m,
            g,
        ),
        "fig5" => {
            let sel = [
                ("beam_single_21", "moving force", 0),
                ("beam_single_21_stationary", "stationary load", 0),
            ];
            runs_fig(
                "fig5_force.png",
                RunSignal::Force,
                &sel,
                "contact force: moving and stationary load",
                m,
                g,
            );
            runs_fig(
                "fig5_wheel_z.png",
                RunSignal::WheelZ,
                &sel,
                "wheel displacement: moving and stationary load",
                m,
                g,
            );
        }
        "fig6" => {
            if let Some(c) = ctx.config("plane_mesh") {
                if let Ok(f) = canvas.sections("fig6_sections.png", c) {
                    g.push(f);
                }
            }
        }
        "fig7" => {
            copy(
                "plane_mesh",
                "mesh_track.png",
                "fig7_track.png",
                "the whole plane track: the fine middle part and the coarse ends",
                m,
                g,
            );
            copy(
                "plane_mesh",
                "mesh_rail_transitions.png",
                "fig7_rail_transitions.png",
                "the graded middle part of the rail",
                m,
                g,
            );
            copy(
                "plane_mesh",
                "mesh_part_interface.png",
                "fig7_part_interface.png",
                "the tie between the middle and right rail parts",
                m,
                g,
            );
        }
        "fig8" => {
            for k in 1..=3 {
                copy(
                    "cantilever",
                    &format!("transition_scheme_{k}.png"),
                    &format!("fig8_scheme_{k}.png"),
                    &format!("scheme {k}"),
                    m,
                    g,
                );
            }
        }
        "fig9" => {
            copy(
                "plane_mesh",
                "mesh_model.png",
                "fig9_model.png",
                "the plane model around the wheel",
                m,
                g,
            );
            copy(
                "plane_mesh",
                "mesh_contact_zone.png",
                "fig9_contact_zone.png",
                "the contact zone",
                m,
                g,
            );
            copy(
                "plane_mesh",
                "mesh_wheel.png",
                "fig9_wheel.png",
                "the wheel",
                m,
                g,
            );
        }
        "fig10" => {
            for k in 1..=3 {
                copy(
                    "cantilever",
                    &format!("cantilever_mesh_{k}.png"),
                    &format!("fig10_mesh_{k}.png"),
                    &format!("mesh {k} (scheme {k})"),
                    m,
                    g,
                );
            }
        }
        "fig11" => copy(
            "plane_contact",
            "contact_pressure.png",
            "fig11_contact_pressure.png",
            "contact pressure at three element sizes against 2D Hertz",
            m,
            g,
        ),
        "fig13" => {
            rec_fig(
                "fig13_track.png",
                "track",
                1200.0,
                "track alone, 0–1200 Hz",
                m,
                g,
            );
            rec_fig(
                "fig13_track_0-400Hz.png",
                "track",
                400.0,
                "track alone, 0–400 Hz",
                m,
                g,
            );
        }
        "fig14" => {
            shape(
                "plane_receptance",
                "track",
                "extremum:plane_receptance:track:real_minima:65",
                "plane",
                m,
                g,
            );
            shape(
                "beam_receptance",
                "track",
                "extremum:beam_receptance:track:real_minima:65",
                "beam",
                m,
                g,
            );
        }
        "fig15" => {
            shape(
                "plane_receptance",
                "track",
                "extremum:plane_receptance:track:real_minima:435",
                "plane",
                m,
                g,
            );
            shape(
                "beam_receptance",
                "track",
                "extremum:beam_receptance:track:real_minima:340",
                "beam",
                m,
                g,
            );
        }
        "fig16" => {
            shape(
                "plane_receptance",
                "track",
                "extremum:plane_receptance:track:magnitude_peaks:855",
                "plane",
                m,
                g,
            );
            shape(
                "beam_receptance",
                "track",
                "extremum:beam_receptance:track:magnitude_peaks:900",
                "beam",
                m,
                g,
            );
        }
        "fig17" => {
            for f in [600, 700, 1150] {
                // The study's frequencies: railvib's shapes there (configured shape frequencies).
                if let Some(dir) = ctx.folder("plane_receptance") {
                    if let Some((p, fs)) = nearest_shape(dir, "track", f as f64) {
                        if let Some(fig) = canvas.copy(
                            &p,
                            &format!("fig17_{f}Hz.png"),
                            &format!("plane: deflection shape at {fs} Hz"),
                        ) {
                            g.push(fig);
                        }
                    }
                } else if !m.iter().any(|x| x == "plane_receptance") {
                    m.push("plane_receptance".into());
                }
            }
        }
        "fig18" => rec_fig(
            "fig18_wheel_mass.png",
            "wheel_mass",
            1200.0,
            "with the wheel mass at the load point",
            m,
            g,
        ),
        "fig19" => {
            shape(
                "plane_receptance",
                "wheel_mass",
                "extremum:plane_receptance:wheel_mass:magnitude_peaks:45",
                "plane",
                m,
                g,
            );
            shape(
                "beam_receptance",
                "wheel_mass",
                "extremum:beam_receptance:wheel_mass:magnitude_peaks:45",
                "beam",
                m,
                g,
            );
        }
        "fig20" => {
            shape(
                "plane_receptance",
                "wheel_mass",
                "extremum:plane_receptance:wheel_mass:magnitude_troughs:55",
                "plane",
                m,
                g,
            );
            shape(
                "beam_receptance",
                "wheel_mass",
                "extremum:beam_receptance:wheel_mass:magnitude_troughs:55",
                "beam",
                m,
                g,
            );
        }
        "fig21" => shape(
            "plane_receptance",
            "hertz",
            "extremum:plane_receptance:hertz:magnitude_peaks:970",
            "plane",
            m,
            g,
        ),
        "fig22" | "fig24" => {
            let v = if id == "fig22" { "21" } else { "42" };
            let (b, p) = (format!("beam_single_{v}"), format!("plane_single_{v}"));
            let sel = [(b.as_str(), "beam", 0), (p.as_str(), "plane", 0)];
            runs_fig(
                &format!("{id}_force.png"),
                RunSignal::Force,
                &sel,
                &format!("(a) contact force at {v} m/s"),
                m,
                g,
            );
            runs_fig(
                &format!("{id}_spectrum.png"),
                RunSignal::Spectrum,
                &sel,
                &format!("(b) contact force spectrum at {v} m/s"),
                m,
                g,
            );
        }
        "fig23" | "fig25" => {
            let v = if id == "fig23" { "21" } else { "42" };
            let (b, p) = (format!("beam_single_{v}"), format!("plane_single_{v}"));
            let sel = [(b.as_str(), "beam", 0), (p.as_str(), "plane", 0)];
            runs_fig(
                &format!("{id}_wheel_z.png"),
                RunSignal::WheelZ,
                &sel,
                &format!("wheel displacement at {v} m/s"),
                m,
                g,
            );
        }
        "fig27" | "fig28" => {
            let (w, which) = if id == "fig27" {
                (1, "back")
            } else {
                (0, "front")
            };
            let sel = [("beam_bogie_21", "beam", w), ("plane_bogie_21", "plane", w)];
            runs_fig(
                &format!("{id}_force.png"),
                RunSignal::Force,
                &sel,
                &format!("(a) contact force, {which} wheel"),
                m,
                g,
            );
            runs_fig(
                &format!("{id}_spectrum.png"),
                RunSignal::Spectrum,
                &sel,
                &format!("(b) contact force spectrum, {which} wheel"),
                m,
                g,
            );
        }
        "fig29" => {
            let sel = [
                ("beam_bogie_21", "beam, front", 0),
                ("beam_bogie_21", "beam, back", 1),
                ("plane_bogie_21", "plane, front", 0),
                ("plane_bogie_21", "plane, back", 1),
            ];
            runs_fig(
                "fig29_wheel_z.png",
                RunSignal::WheelZ,
                &sel,
                "wheel displacement, both wheels",
                m,
                g,
            );
        }
        _ => {}
    }
    (figs, missing)
}

/// Builds every section of the report.
pub fn sections(
    out: &Path,
    parts: &[(Part, RunConfig)],
    record: &StudyRecord,
) -> Result<Vec<Section>, StudyError> {
    let values = StudyValues::embedded()?;
    let ctx = Ctx::new(parts, record);
    let canvas = Canvas::new(out).map_err(|e| StudyError::Report(e.to_string()))?;
    let mut out = Vec::new();
    for item in &values.item {
        let (rows, mut missing) = rows(&ctx, item);
        let (figs, more) = figures(&ctx, &canvas, &item.id);
        for p in more {
            if !missing.contains(&p) {
                missing.push(p);
            }
        }
        out.push(Section {
            item: item.clone(),
            figures: figs,
            missing,
            rows,
        });
    }
    Ok(out)
}

fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e6).contains(&a) {
        format!("{x:.4e}")
    } else if a >= 1000.0 {
        format!("{x:.0}")
    } else if a >= 100.0 {
        format!("{x:.1}")
    } else if a >= 1.0 {
        format!("{x:.3}")
    } else {
        format!("{x:.4}")
    }
}

fn got_text(g: &Got) -> String {
    match g {
        Got::Number(x) => fmt_num(*x),
        Got::Text(s) => s.clone(),
        Got::Missing(p) => format!("missing (part `{p}`)"),
        Got::Unresolved(why) => format!("— ({why})"),
    }
}

fn study_text(s: &Stated) -> String {
    match s {
        Stated::Number(x) => fmt_num(*x),
        Stated::Text(t) => t.clone(),
    }
}

fn diff_text(d: Option<(f64, f64)>) -> String {
    match d {
        Some((d, pct)) if pct.is_finite() => format!("{} ({:+.1} %)", fmt_num(d), pct),
        Some((d, _)) => fmt_num(d),
        None => String::new(),
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The parts table: model sizes and wall times from the parts' own files.
fn part_rows(parts: &[(Part, RunConfig)], record: &StudyRecord) -> Vec<[String; 7]> {
    parts
        .iter()
        .zip(&record.parts)
        .map(|((p, c), r)| {
            let (state, folder, wall) = match &r.state {
                PartState::Ran { folder, wall_time } => (
                    "ran".to_string(),
                    folder.display().to_string(),
                    human_time(*wall_time),
                ),
                PartState::Reused { folder, wall_time } => (
                    "reused".to_string(),
                    folder.display().to_string(),
                    wall_time.map(human_time).unwrap_or_else(|| "—".into()),
                ),
                PartState::Missing { reason } => {
                    (format!("missing: {reason}"), String::new(), "—".into())
                }
            };
            let size = r
                .folder()
                .and_then(|d| model_size(d, p))
                .unwrap_or_else(|| super::estimate(p, c).1);
            [
                p.id.to_string(),
                format!("{:?}", p.kind).to_lowercase(),
                size,
                wall,
                human_time(r.estimate),
                state,
                folder,
            ]
        })
        .collect()
}

/// The model size a finished folder records.
fn model_size(dir: &Path, p: &Part) -> Option<String> {
    let j: Json =
        serde_json::from_str(&std::fs::read_to_string(dir.join(p.kind.main_file())).ok()?).ok()?;
    Some(match p.kind {
        super::PartKind::Run => {
            let r = &j;
            let copies = r["track"]["copies"]
                .as_u64()
                .map(|n| format!("{n} tracks × "))
                .unwrap_or_default();
            format!(
                "{copies}{} elements, {} DOFs, {} steps of {:.3e} s",
                r["track"]["elements"].as_u64()?,
                r["track"]["dofs"].as_u64()?,
                r["steps"].as_u64()?,
                r["time_step"].as_f64()?
            )
        }
        super::PartKind::Receptance => format!(
            "{} frequencies, {} nodes",
            j["frequencies"].as_u64()?,
            j["nodes"].as_u64()?
        ),
        super::PartKind::Mesh => format!(
            "track {} elements, wheel {} elements",
            j["track_elements"].as_u64()?,
            j["wheel_elements"].as_u64()?
        ),
        super::PartKind::Contact => format!("{} static solves", j["solves"].as_array()?.len()),
        super::PartKind::Cantilever => format!(
            "{} meshes",
            j["study_family"].as_array()?.len() + j["rail_family"].as_array()?.len()
        ),
    })
}

const PART_HEADER: [&str; 7] = [
    "part",
    "kind",
    "model size",
    "wall time",
    "estimate",
    "state",
    "folder",
];
const VALUE_HEADER: [&str; 5] = [
    "quantity",
    "railvib",
    "study",
    "railvib − study",
    "explanation",
];

/// Writes `report.md` and `report.html` into `out`.
pub fn write(
    out: &Path,
    parts: &[(Part, RunConfig)],
    record: &StudyRecord,
) -> Result<(), StudyError> {
    let secs = sections(out, parts, record)?;
    let prows = part_rows(parts, record);
    // What the report says of a missing part: why, and the command that makes it.
    let missing = |id: &str| -> (String, String) {
        match record.parts.iter().find(|r| r.id == id) {
            Some(r) => {
                let why = match &r.state {
                    PartState::Missing { reason } => reason.clone(),
                    _ => "present".into(),
                };
                (why, r.command.clone())
            }
            None => (
                "not in this railvib's study plan".into(),
                "railvib study --out DIR".into(),
            ),
        }
    };
    let title = "railvib — the beam and plane rail-wheel models compared, figure by figure";
    let setting = format!(
        "railvib {}; {} study{}; {} of {} parts present.",
        record.railvib_version,
        if record.quick {
            "a QUICK (short runs, coarse meshes: not the study's cases)"
        } else {
            "the full"
        },
        if record.plane {
            ", with the plane time-domain cases"
        } else {
            ", without the plane time-domain cases (--plane)"
        },
        record.parts.iter().filter(|r| r.folder().is_some()).count(),
        record.parts.len()
    );
    // Folders of the study's cases that were not reused, and why.
    let rejected: Vec<String> = record
        .parts
        .iter()
        .flat_map(|r| {
            r.rejected
                .iter()
                .map(move |(f, why)| format!("{}: {} not reused: {why}", r.id, f.display()))
        })
        .collect();
    // Markdown.
    let mut md = format!("# {title}\n\n{setting}\n\n## Parts\n\n");
    let _ = writeln!(
        md,
        "| {} |\n|{}",
        PART_HEADER.join(" | "),
        "---|".repeat(PART_HEADER.len())
    );
    for r in &prows {
        let cells: Vec<String> = r.iter().map(|c| md_cell(c)).collect();
        let _ = writeln!(md, "| {} |", cells.join(" | "));
    }
    if !rejected.is_empty() {
        md.push_str("\nRun folders of the same cases with other configs, not used:\n\n");
        for r in &rejected {
            let _ = writeln!(md, "- {}", md_cell(r));
        }
    }
    for s in &secs {
        let _ = write!(
            md,
            "\n## {} — {} (study §{})\n\n",
            s.item.label, s.item.caption, s.item.section
        );
        for f in &s.figures {
            let _ = writeln!(md, "![{}]({})\n", md_cell(&f.caption), f.file);
        }
        for p in &s.missing {
            let (why, command) = missing(p);
            let _ = writeln!(md, "**Missing:** part `{p}` ({why}). Make it with `{command}` and rerun the study with `--runs` on its folder, or run the study with the options it needs.\n");
        }
        if !s.rows.is_empty() {
            let _ = writeln!(
                md,
                "| {} |\n|{}",
                VALUE_HEADER.join(" | "),
                "---|".repeat(VALUE_HEADER.len())
            );
            for r in &s.rows {
                let unit = if r.unit.is_empty() || r.unit == "-" {
                    String::new()
                } else {
                    format!(" [{}]", r.unit)
                };
                let _ = writeln!(
                    md,
                    "| {}{} | {} | {} | {} | {} |",
                    md_cell(&r.quantity),
                    md_cell(&unit),
                    md_cell(&got_text(&r.railvib)),
                    md_cell(&study_text(&r.study)),
                    diff_text(r.difference),
                    md_cell(&r.explanation)
                );
            }
        }
    }
    write_file(&out.join("report.md"), &md)?;
    // HTML.
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>\nbody{{font-family:sans-serif;max-width:1250px;margin:auto;padding:0 1em;color:#222}}\ntable{{border-collapse:collapse;margin:0.5em 0 1.5em 0;font-size:0.92em}}\nth,td{{border:1px solid #bbb;padding:3px 6px;vertical-align:top;text-align:left}}\nth{{background:#eef}}\nfigure{{display:inline-block;margin:0.5em;max-width:600px;vertical-align:top}}\nfigure img{{max-width:100%;border:1px solid #ddd}}\n.missing{{background:#fee;border:1px solid #d99;padding:0.4em}}\ncode{{background:#f4f4f4}}\n</style>\n</head>\n<body>\n<h1>{}</h1>\n<p>{}</p>\n<h2 id=\"parts\">Parts</h2>\n<table id=\"parts-table\">\n<tr>",
        esc(title),
        esc(title),
        esc(&setting)
    );
    for c in PART_HEADER {
        let _ = write!(h, "<th>{}</th>", esc(c));
    }
    h.push_str("</tr>\n");
    for r in &prows {
        h.push_str("<tr>");
        for c in r {
            let _ = write!(h, "<td>{}</td>", esc(c));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    if !rejected.is_empty() {
        h.push_str("<p>Run folders of the same cases with other configs, not used:</p>\n<ul id=\"rejected\">\n");
        for r in &rejected {
            let _ = writeln!(h, "<li>{}</li>", esc(r));
        }
        h.push_str("</ul>\n");
    }
    for s in &secs {
        let _ = write!(
            h,
            "<section id=\"{}\">\n<h2>{} — {} <small>(study §{})</small></h2>\n",
            esc(&s.item.id),
            esc(&s.item.label),
            esc(&s.item.caption),
            esc(&s.item.section)
        );
        for f in &s.figures {
            let _ = writeln!(
                h,
                "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
                esc(&f.file),
                esc(&f.caption),
                esc(&f.caption)
            );
        }
        for p in &s.missing {
            let _ = writeln!(
                h,
                "<p class=\"missing\" data-part=\"{}\">Missing: part <code>{}</code> ({}). Make it with <code>{}</code> and rerun the study with <code>--runs</code> on its folder, or run the study with the options it needs.</p>",
                esc(p),
                esc(p),
                esc(&missing(p).0),
                esc(&missing(p).1)
            );
        }
        if !s.rows.is_empty() {
            let _ = write!(
                h,
                "<table class=\"values\" data-item=\"{}\" data-rows=\"{}\">\n<tr>",
                esc(&s.item.id),
                s.rows.len()
            );
            for c in VALUE_HEADER {
                let _ = write!(h, "<th>{}</th>", esc(c));
            }
            h.push_str("</tr>\n");
            for r in &s.rows {
                let unit = if r.unit.is_empty() || r.unit == "-" {
                    String::new()
                } else {
                    format!(" [{}]", r.unit)
                };
                let _ = writeln!(
                    h,
                    "<tr><td>{}{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    esc(&r.quantity),
                    esc(&unit),
                    esc(&got_text(&r.railvib)),
                    esc(&study_text(&r.study)),
                    esc(&diff_text(r.difference)),
                    esc(&r.explanation)
                );
            }
            h.push_str("</table>\n");
        }
        h.push_str("</section>\n");
    }
    h.push_str("</body>\n</html>\n");
    write_file(&out.join("report.html"), &h)?;
    Ok(())
}

fn write_file(path: &Path, text: &str) -> Result<(), StudyError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(|source| StudyError::Io {
        path: tmp.clone(),
        source,
    })?;
    std::fs::rename(&tmp, path).map_err(|source| StudyError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_frequency_is_below_euler_bernoulli_and_close_to_it() {
        // Euler–Bernoulli pinned-pinned: (π/L)² √(EI/ρA) / 2π.
        let (e, nu, rho, r, l): (f64, f64, f64, f64, f64) = (2.0e11, 0.28, 4540.4, 0.109, 3.2);
        let eb = (std::f64::consts::PI / l).powi(2) * (e * r * r / (4.0 * rho)).sqrt()
            / (2.0 * std::f64::consts::PI);
        let t = timoshenko_pinned_first(e, nu, rho, r, l);
        assert!(t < eb && t > 0.97 * eb, "{t} vs {eb}");
    }
}
