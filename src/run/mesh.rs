//! `railvib mesh`: the plane track and wheel as VTK (`mesh.vtu`), their counts, quality and
//! masses (`mesh.json`), and pictures of the whole model, the contact zone, the graded middle
//! part and a transition between rail parts.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::config::RunConfig;
use crate::error::RunError;
use crate::output::mesh_plot::{plot_mesh, MeshLayer, View};
use crate::output::run_folder::RunFolder;
use crate::output::OutputError;
use crate::track::plane::mesh::PlaneMesh;
use crate::track::plane::track::{Part, PartReport, PlaneTrack};
use crate::track::plane::wheel::PlaneWheel;

/// Counts, quality and mass of one part, as written to `mesh.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartSummary {
    /// Part name.
    pub part: String,
    /// Elements.
    pub elements: usize,
    /// Nodes.
    pub nodes: usize,
    /// Mass [kg].
    pub mass: f64,
    /// Largest aspect ratio [-].
    pub max_aspect_ratio: f64,
    /// Smallest interior angle [deg].
    pub min_angle: f64,
    /// Largest interior angle [deg].
    pub max_angle: f64,
    /// Smallest Jacobian ratio [-] (> 0: no element folded).
    pub min_jacobian_ratio: f64,
}

impl From<&PartReport> for PartSummary {
    fn from(r: &PartReport) -> Self {
        Self {
            part: r.part.name().into(),
            elements: r.quality.elements,
            nodes: r.quality.nodes,
            mass: r.mass,
            max_aspect_ratio: r.quality.max_aspect_ratio,
            min_angle: r.quality.min_angle,
            max_angle: r.quality.max_angle,
            min_jacobian_ratio: r.quality.min_jacobian_ratio,
        }
    }
}

/// `mesh.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshSummary {
    /// Case name.
    pub case: String,
    /// Per part (rail parts, pads, sleepers, wheel).
    pub parts: Vec<PartSummary>,
    /// Track elements.
    pub track_elements: usize,
    /// Track nodes.
    pub track_nodes: usize,
    /// Free DOFs of the track after ties and held DOFs.
    pub track_free_dofs: usize,
    /// Wheel elements.
    pub wheel_elements: usize,
    /// Wheel nodes.
    pub wheel_nodes: usize,
    /// Wheel disc + axle mass [kg].
    pub wheel_and_axle_mass: f64,
    /// Element size at the rail's running surface [m].
    pub rail_contact_element_size: f64,
    /// Element size along the wheel's tread [m].
    pub wheel_contact_element_size: f64,
    /// Middle part [x0, x1] [m].
    pub middle_part: [f64; 2],
    /// Rail [x0, x1] [m].
    pub rail: [f64; 2],
    /// Layer heights of the middle part from the running surface down [m], per level, and
    /// the transition layers.
    pub rail_levels: Vec<Vec<f64>>,
    /// Transition layer heights of the middle part [m].
    pub rail_transitions: Vec<f64>,
    /// Pad height [m].
    pub pad_height: f64,
    /// Bonded pad static stiffness (FE) [N/m].
    pub pad_stiffness: f64,
    /// Time to generate track and wheel [s].
    pub generation_time: f64,
    /// Time to assemble the reduced track operators [s].
    pub assembly_time: f64,
}

/// The track, the wheel standing on it at the middle of the middle part, and the summary.
pub fn build(cfg: &RunConfig) -> Result<(PlaneTrack, PlaneWheel, MeshSummary), RunError> {
    cfg.validate()?;
    let t0 = Instant::now();
    let track = PlaneTrack::build(cfg)?;
    let xc = 0.5 * (track.middle.0 + track.middle.1);
    let wheel = PlaneWheel::build(cfg, [xc, cfg.track.plane.wheel.radius])?;
    let generation_time = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let sys = track.assemble()?;
    let assembly_time = t1.elapsed().as_secs_f64();
    let mut parts: Vec<PartSummary> = track.report().iter().map(PartSummary::from).collect();
    parts.push(PartSummary::from(&wheel.report()));
    let summary = MeshSummary {
        case: cfg.name.clone(),
        parts,
        track_elements: track.mesh.elements.len(),
        track_nodes: track.mesh.nodes.len(),
        track_free_dofs: sys.reduction.n_free(),
        wheel_elements: wheel.mesh.elements.len(),
        wheel_nodes: wheel.mesh.nodes.len(),
        wheel_and_axle_mass: wheel.disc_mass() + wheel.axle_mass,
        rail_contact_element_size: track.contact_element_size,
        wheel_contact_element_size: wheel.tread_element_size,
        middle_part: [track.middle.0, track.middle.1],
        rail: [track.rail.0, track.rail.1],
        rail_levels: track
            .middle_plan
            .levels
            .iter()
            .map(|l| l.iter().map(|x| x.height).collect())
            .collect(),
        rail_transitions: track
            .middle_plan
            .transitions
            .iter()
            .map(|l| l.height)
            .collect(),
        pad_height: track.pad_height,
        pad_stiffness: track.pad_stiffness,
        generation_time,
        assembly_time,
    };
    Ok((track, wheel, summary))
}

fn quality_fields(mesh: &PlaneMesh) -> [Vec<f64>; 4] {
    let mut out: [Vec<f64>; 4] = Default::default();
    for e in 0..mesh.elements.len() {
        let q = mesh.element_quality(e);
        out[0].push(q.aspect_ratio);
        out[1].push(q.min_angle);
        out[2].push(q.max_angle);
        out[3].push(q.min_jacobian_ratio);
    }
    out
}

/// Writes `mesh.vtu`, `mesh.json` and the pictures of the plane model of `cfg` into `dir`.
pub fn write(cfg: &RunConfig, dir: &Path) -> Result<MeshSummary, RunError> {
    let (track, wheel, summary) = build(cfg)?;
    let folder = RunFolder::create(dir)?;
    folder.write("config.toml", cfg.to_toml().as_bytes())?;
    let mut all = track.mesh.clone();
    let wheel_offset = all.append(&wheel.mesh);
    debug_assert_eq!(wheel_offset, track.mesh.nodes.len());
    let mut parts: Vec<Part> = track.parts.clone();
    parts.extend(std::iter::repeat_n(Part::Wheel, wheel.mesh.elements.len()));
    let part_field: Vec<f64> = parts.iter().map(|&p| p as u8 as f64).collect();
    let [aspect, min_angle, max_angle, jac] = quality_fields(&all);
    folder.write_with("mesh.vtu", |w| {
        crate::output::vtk::write_vtu(
            &all,
            &[],
            &[
                ("part", &part_field),
                ("aspect_ratio", &aspect),
                ("min_angle", &min_angle),
                ("max_angle", &max_angle),
                ("jacobian_ratio", &jac),
            ],
            w,
        )
    })?;
    let json = serde_json::to_string_pretty(&summary).map_err(|e| OutputError::Serialise {
        path: folder.path("mesh.json"),
        message: e.to_string(),
    })?;
    folder.write("mesh.json", json.as_bytes())?;

    let p = &cfg.track.plane;
    let d = cfg.track.support.sleeper_spacing;
    let xc = wheel.centre[0];
    let r = wheel.radius;
    let bottom = -p.rail_height() - track.pad_height - p.sleeper_height;
    let layers = [
        MeshLayer {
            mesh: &track.mesh,
            parts: &track.parts,
            displacement: None,
        },
        MeshLayer {
            mesh: &wheel.mesh,
            parts: &parts[track.parts.len()..],
            displacement: None,
        },
    ];
    let h = track.contact_element_size;
    let views = [
        (
            "mesh_model.png",
            format!("{} — plane model around the wheel", cfg.name),
            (xc - 1.5 * d, xc + 1.5 * d),
            (bottom - 0.02, 2.0 * r + 0.02),
            1600,
        ),
        (
            "mesh_track.png",
            format!("{} — whole plane track", cfg.name),
            (track.rail.0, track.rail.1),
            (bottom - 0.02, 0.02),
            2400,
        ),
        (
            "mesh_contact_zone.png",
            format!("{} — contact zone ({:.4} mm elements)", cfg.name, h * 1e3),
            (xc - 24.0 * h, xc + 24.0 * h),
            (-30.0 * h, 24.0 * h),
            1200,
        ),
        (
            "mesh_rail_transitions.png",
            format!("{} — graded middle part of the rail", cfg.name),
            (xc - 0.12, xc + 0.12),
            (-p.rail_height() - 0.01, 0.03),
            1600,
        ),
        (
            "mesh_part_interface.png",
            format!("{} — tie between the middle and right rail parts", cfg.name),
            (track.middle.1 - 0.08, track.middle.1 + 0.08),
            (-p.rail_height() - 0.01, 0.01),
            1400,
        ),
        (
            "mesh_wheel.png",
            format!("{} — wheel", cfg.name),
            (xc - r - 0.02, xc + r + 0.02),
            (-0.02, 2.0 * r + 0.02),
            1400,
        ),
    ];
    for (name, title, x, z, width_px) in &views {
        plot_mesh(
            &folder.path(name),
            &layers,
            &View {
                title,
                x: *x,
                z: *z,
                width_px: *width_px,
                scale: 1.0,
            },
        )?;
    }
    folder.finish(true, "")?;
    Ok(summary)
}
