//! `railvib cantilever`: the Pian–Sumihara cantilever (0 ≤ x ≤ 10, −1 ≤ z ≤ 1, E = 1500,
//! ν = 0.25, parabolic end shear P = 300; exact tip deflection 102.625) on meshes with one
//! transition of each scheme, the study's check of its transition schemes (§3.1, Fig. 10,
//! Table 4). Two families of meshes, each at refinements 1, 2 and 4:
//! - the study's kind: six fine elements along the bottom edge, the transition, a coarse layer;
//! - the rail's orientation: the fine edge on top, six coarse elements along the bottom.
//!
//! Writes `cantilever.json` (every mesh: counts, tip deflections and errors), `cantilever.csv`
//! and pictures of the meshes (`cantilever_meshes.png`, `transition_schemes.png`).

use std::path::Path;

use serde::Serialize;

use crate::config::RunConfig;
use crate::error::RunError;
use crate::output::mesh_plot::{plot_mesh, MeshLayer, View};
use crate::output::run_folder::RunFolder;
use crate::output::OutputError;
use crate::track::plane::element::{Integration, Material};
use crate::track::plane::mesh::{GradedPlan, Layer, PlaneMesh, TransitionScheme};
use crate::track::plane::track::Part;

/// The cantilever's material.
pub const MATERIAL: Material = Material {
    youngs_modulus: 1500.0,
    poisson_ratio: 0.25,
    density: 1.0,
};

/// Exact end deflection of the cantilever.
pub const EXACT_TIP: f64 = 102.625;

/// The three schemes in order.
pub const SCHEMES: [TransitionScheme; 3] = [
    TransitionScheme::Scheme1,
    TransitionScheme::Scheme2,
    TransitionScheme::Scheme3,
];

/// End deflections: mean over the end nodes and at the bottom corner.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Tip {
    /// Mean vertical deflection of the end nodes.
    pub mean: f64,
    /// Vertical deflection of the bottom corner.
    pub corner: f64,
}

/// The cantilever on `mesh` (0 ≤ x ≤ 10, −1 ≤ z ≤ 1): root nodes at the exact displacements,
/// parabolic shear P = 300 on x = 10, incompatible-mode elements.
pub fn tip(mesh: &PlaneMesh) -> Result<Tip, RunError> {
    let (p, l, d, e, nu): (f64, f64, f64, f64, f64) = (300.0, 10.0, 2.0, 1500.0, 0.25);
    let i2 = d.powi(3) / 12.0;
    let exact = |x: f64, z: f64| {
        let u = -p * z / (6.0 * e * i2)
            * ((6.0 * l - 3.0 * x) * x + (2.0 + nu) * (z * z - d * d / 4.0));
        let v = p / (6.0 * e * i2)
            * (3.0 * nu * z * z * (l - x)
                + (4.0 + 5.0 * nu) * d * d * x / 4.0
                + (3.0 * l - x) * x * x);
        [u, v]
    };
    let tau = |z: f64| p / (2.0 * i2) * (d * d / 4.0 - z * z);
    let mut end: Vec<usize> = (0..mesh.nodes.len())
        .filter(|&i| (mesh.nodes[i][0] - l).abs() < 1e-9)
        .collect();
    end.sort_by(|&a, &b| mesh.nodes[a][1].total_cmp(&mesh.nodes[b][1]));
    let mut f = vec![0.0; mesh.ndofs()];
    for w in end.windows(2) {
        let (za, zb) = (mesh.nodes[w[0]][1], mesh.nodes[w[1]][1]);
        let h = zb - za;
        let zm = 0.5 * (za + zb);
        f[2 * w[0] + 1] += h / 6.0 * (tau(za) + 2.0 * tau(zm));
        f[2 * w[1] + 1] += h / 6.0 * (2.0 * tau(zm) + tau(zb));
    }
    let prescribed: Vec<(usize, f64)> = (0..mesh.nodes.len())
        .filter(|&i| mesh.nodes[i][0].abs() < 1e-9)
        .flat_map(|i| {
            let [u, v] = exact(0.0, mesh.nodes[i][1]);
            [(2 * i, u), (2 * i + 1, v)]
        })
        .collect();
    let u = mesh
        .solve_static(Integration::IncompatibleModes, &f, &prescribed)
        .map_err(|e| RunError::Cantilever(format!("cantilever solve: {e}")))?;
    let Some(&corner) = end.first() else {
        return Err(RunError::Cantilever(
            "the cantilever mesh has no end nodes".into(),
        ));
    };
    Ok(Tip {
        mean: end.iter().map(|&i| u[2 * i + 1]).sum::<f64>() / end.len() as f64,
        corner: u[2 * corner + 1],
    })
}

/// A cantilever mesh with one transition of `scheme`: `fine` layers (heights) of `columns`
/// fine elements along the fine edge, the transition layer `t` high, then `coarse` layers of
/// `columns / ratio` elements. With `fine_bottom` the fine edge is the bottom one (the block
/// is built fine edge first and turned by 180°, which keeps the elements counter-clockwise);
/// otherwise the top one, as in the rail.
pub fn one_transition(
    scheme: TransitionScheme,
    columns: usize,
    fine: &[f64],
    t: f64,
    coarse: &[f64],
    fine_bottom: bool,
) -> Result<PlaneMesh, RunError> {
    let layer = |height: f64| Layer {
        height,
        thickness: 1.0,
        material: 0,
    };
    let plan = GradedPlan {
        levels: vec![
            fine.iter().map(|&h| layer(h)).collect(),
            coarse.iter().map(|&h| layer(h)).collect(),
        ],
        transitions: vec![layer(t)],
    };
    let map = move |s: f64, d: f64| {
        if fine_bottom {
            [10.0 * (1.0 - s), -1.0 + d]
        } else {
            [10.0 * s, 1.0 - d]
        }
    };
    PlaneMesh::graded(columns, &plan, scheme, vec![MATERIAL], false, map)
        .map_err(|e| RunError::Cantilever(format!("cantilever mesh: {e}")))
}

/// The study's kind of cantilever mesh (Fig. 10): six elements along the bottom edge, one
/// transition, about equal node counts. The study's counts (14 / 18 / 15 elements, 21 / 22 /
/// 23 nodes) are matched best with the fine edge at the bottom: one layer of 6 fine elements,
/// the transition, one layer of 6 / ratio coarse elements, all three layers 2/3 high (14 / 18
/// / 16 elements, 20 / 22 / 24 nodes). `refine` = r: 6r fine columns, r fine layers, the
/// transition and r coarse layers, all 2 / (2r + 1) high.
pub fn study_mesh(scheme: TransitionScheme, refine: usize) -> Result<PlaneMesh, RunError> {
    let h = 2.0 / (2 * refine + 1) as f64;
    one_transition(
        scheme,
        6 * refine,
        &vec![h; refine],
        h,
        &vec![h; refine],
        true,
    )
}

/// The rail's orientation: the fine edge on top, six coarse elements along the bottom (6 ·
/// ratio fine ones on top), the transition at the scheme's natural height and the rest shared
/// by one fine and one coarse layer; `refine` as in [`study_mesh`].
pub fn rail_like_mesh(scheme: TransitionScheme, refine: usize) -> Result<PlaneMesh, RunError> {
    let columns = 6 * refine * scheme.ratio();
    let t = scheme.transition_height(10.0 / columns as f64);
    let h = (2.0 - t) / (2 * refine) as f64;
    one_transition(
        scheme,
        columns,
        &vec![h; refine],
        t,
        &vec![h; refine],
        false,
    )
}

/// One mesh of the table.
#[derive(Debug, Clone, Serialize)]
pub struct MeshRow {
    /// `scheme1`, `scheme2` or `scheme3`.
    pub scheme: String,
    /// Refinement r.
    pub refine: usize,
    /// Elements.
    pub elements: usize,
    /// Of which collapsed (triangles).
    pub triangles: usize,
    /// Nodes.
    pub nodes: usize,
    /// Elements along the bottom edge.
    pub bottom_elements: usize,
    /// End deflections.
    pub tip: Tip,
    /// Corner deflection / exact − 1.
    pub corner_error: f64,
    /// Mean end deflection / exact − 1.
    pub mean_error: f64,
}

/// `cantilever.json`.
#[derive(Debug, Clone, Serialize)]
pub struct CantileverSummary {
    /// Exact end deflection.
    pub exact: f64,
    /// The study's kind of mesh at refinement 1, schemes 1–3 (Table 4).
    pub study_meshes: Vec<MeshRow>,
    /// Every mesh of both families (scheme-major, refinements 1, 2, 4).
    pub study_family: Vec<MeshRow>,
    /// The rail-orientation family.
    pub rail_family: Vec<MeshRow>,
    /// Wall time [s].
    pub wall_time: f64,
}

fn scheme_tag(s: TransitionScheme) -> String {
    match s {
        TransitionScheme::Scheme1 => "scheme1",
        TransitionScheme::Scheme2 => "scheme2",
        TransitionScheme::Scheme3 => "scheme3",
    }
    .to_string()
}

/// The row of one mesh.
pub fn row(scheme: TransitionScheme, refine: usize, m: &PlaneMesh) -> Result<MeshRow, RunError> {
    let q = m.quality();
    let bottom = m
        .nodes
        .iter()
        .filter(|p| (p[1] + 1.0).abs() < 1e-12)
        .count()
        .saturating_sub(1);
    let t = tip(m)?;
    Ok(MeshRow {
        scheme: scheme_tag(scheme),
        refine,
        elements: q.elements,
        triangles: q.triangles,
        nodes: q.nodes,
        bottom_elements: bottom,
        tip: t,
        corner_error: t.corner / EXACT_TIP - 1.0,
        mean_error: t.mean / EXACT_TIP - 1.0,
    })
}

/// Every mesh of one family at refinements 1, 2, 4, scheme-major.
pub fn family(
    mesh: impl Fn(TransitionScheme, usize) -> Result<PlaneMesh, RunError>,
) -> Result<Vec<MeshRow>, RunError> {
    let mut rows = Vec::new();
    for scheme in SCHEMES {
        for refine in [1, 2, 4] {
            rows.push(row(scheme, refine, &mesh(scheme, refine)?)?);
        }
    }
    Ok(rows)
}

/// Solves both families and writes `cantilever.json`, `cantilever.csv` and the pictures into
/// `dir` (`cfg` is recorded as the folder's `config.toml`; the cantilever has no parameters).
pub fn write(cfg: &RunConfig, dir: &Path) -> Result<CantileverSummary, RunError> {
    let t0 = std::time::Instant::now();
    let study_family = family(study_mesh)?;
    let rail_family = family(rail_like_mesh)?;
    let study_meshes = study_family
        .iter()
        .filter(|r| r.refine == 1)
        .cloned()
        .collect();
    let folder = RunFolder::create(dir)?;
    folder.write("config.toml", cfg.to_toml().as_bytes())?;
    folder.write_with("cantilever.csv", |w| {
        writeln!(w, "family,scheme,refine,elements,triangles,nodes,bottom_elements,corner [-],corner_error [-],mean [-],mean_error [-]")?;
        for (fam, rows) in [("study", &study_family), ("rail", &rail_family)] {
            for r in rows {
                writeln!(
                    w,
                    "{fam},{},{},{},{},{},{},{:.9e},{:.9e},{:.9e},{:.9e}",
                    r.scheme,
                    r.refine,
                    r.elements,
                    r.triangles,
                    r.nodes,
                    r.bottom_elements,
                    r.tip.corner,
                    r.corner_error,
                    r.tip.mean,
                    r.mean_error
                )?;
            }
        }
        Ok(())
    })?;
    // Pictures: the three study meshes (Fig. 10) and the rail-orientation meshes (Fig. 8's
    // schemes in the rail's orientation), each scheme in its own image.
    for (name, mesh, title) in [
        (
            "cantilever_mesh",
            study_mesh as fn(_, _) -> _,
            "cantilever, study's kind of mesh",
        ),
        (
            "transition_scheme",
            rail_like_mesh,
            "one transition in the rail's orientation",
        ),
    ] {
        for (k, scheme) in SCHEMES.into_iter().enumerate() {
            let m = mesh(scheme, 1)?;
            let parts = vec![Part::RailMiddle; m.elements.len()];
            let title = format!("{} {} — {title}", "scheme", k + 1);
            plot_mesh(
                &folder.path(&format!("{name}_{}.png", k + 1)),
                &[MeshLayer {
                    mesh: &m,
                    parts: &parts,
                    displacement: None,
                }],
                &View {
                    title: &title,
                    x: (-0.3, 10.3),
                    z: (-1.3, 1.3),
                    width_px: 1000,
                    scale: 0.0,
                },
            )
            .map_err(RunError::from)?;
        }
    }
    let summary = CantileverSummary {
        exact: EXACT_TIP,
        study_meshes,
        study_family,
        rail_family,
        wall_time: t0.elapsed().as_secs_f64(),
    };
    let json = serde_json::to_string_pretty(&summary).map_err(|e| OutputError::Serialise {
        path: folder.path("cantilever.json"),
        message: e.to_string(),
    })?;
    folder.write("cantilever.json", json.as_bytes())?;
    folder.finish(true, "")?;
    Ok(summary)
}
