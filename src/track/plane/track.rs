//! The plane continuum track: the ladder rail in three tied parts (coarse left and right,
//! a graded middle part with the fine contact zone at its running surface), rail pads and
//! sleepers as Q4 blocks, and ballast springs and dashpots under each sleeper.
//!
//! Coordinates: x along the track (the beam model's x; sleeper k at x = k·d), z up with the
//! running surface at z = 0. The rail runs at least half a sleeper width beyond the end
//! sleepers so that their pads sit wholly under it.

use super::constraint::{ConstraintError, ConstraintSet, Reduction};
use super::element::{Integration, JacobianError, Material};
use super::mesh::{Band, GradedPlan, Layer, MeshError, PlaneMesh, QualityReport};
use crate::config::RunConfig;

/// The element integration of every plane model: incompatible modes (Wilson–Taylor), which
/// bends without shear locking on the rail's one-element-deep bands and stays exact on the
/// patch test; see `plane::q4`.
pub const INTEGRATION: Integration = Integration::IncompatibleModes;

/// Parts of the track mesh, one tag per element.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Part {
    /// Coarse rail part left of the middle part.
    RailLeft = 0,
    /// Graded middle part with the contact zone.
    RailMiddle = 1,
    /// Coarse rail part right of the middle part.
    RailRight = 2,
    /// Rail pads.
    Pad = 3,
    /// Sleepers.
    Sleeper = 4,
    /// Wheel disc (wheel meshes only).
    Wheel = 5,
}

impl Part {
    /// Every part, in report order.
    pub const ALL: [Part; 6] = [
        Part::RailLeft,
        Part::RailMiddle,
        Part::RailRight,
        Part::Pad,
        Part::Sleeper,
        Part::Wheel,
    ];

    /// Name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Part::RailLeft => "rail, left part",
            Part::RailMiddle => "rail, middle part",
            Part::RailRight => "rail, right part",
            Part::Pad => "pads",
            Part::Sleeper => "sleepers",
            Part::Wheel => "wheel",
        }
    }
}

/// A linear spring and dashpot from a DOF to the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundSpring {
    /// DOF.
    pub dof: usize,
    /// Stiffness [N/m].
    pub stiffness: f64,
    /// Damping [N·s/m].
    pub damping: f64,
}

/// Failure to build or assemble a plane model.
#[derive(Debug, thiserror::Error)]
pub enum PlaneError {
    /// The layout cannot be meshed.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// An element is folded.
    #[error(transparent)]
    Element(#[from] JacobianError),
    /// Inconsistent ties.
    #[error(transparent)]
    Constraint(#[from] ConstraintError),
    /// The pad cannot reach the asked stiffness within the allowed heights.
    #[error("no pad height in [1, 50] mm gives a bonded stiffness of {target:.4e} N/m (from {hi:.4e} to {lo:.4e} N/m); set track.plane.pad_height or change the pad material")]
    PadStiffness {
        /// Asked stiffness [N/m].
        target: f64,
        /// Stiffness at 1 mm [N/m].
        hi: f64,
        /// Stiffness at 50 mm [N/m].
        lo: f64,
    },
    /// A sparse solve failed.
    #[error("{0}")]
    Solve(String),
    /// A rolling run cannot go on (e.g. a wheel left the finely meshed middle part).
    #[error("{0}")]
    Rolling(String),
}

/// Element and node counts and quality of one part.
#[derive(Debug, Clone, PartialEq)]
pub struct PartReport {
    /// Part.
    pub part: Part,
    /// Elements, nodes and quality extremes of the part.
    pub quality: QualityReport,
    /// Mass [kg].
    pub mass: f64,
}

/// The plane track model.
#[derive(Debug, Clone)]
pub struct PlaneTrack {
    /// All elements and nodes.
    pub mesh: PlaneMesh,
    /// Part of each element.
    pub parts: Vec<Part>,
    /// Ties (rail parts, pads) and held DOFs (sleeper bottoms along x).
    pub constraints: ConstraintSet,
    /// Ballast springs and dashpots.
    pub springs: Vec<GroundSpring>,
    /// Pad stiffness-proportional damping β = c_p / k_p [s].
    pub pad_beta: f64,
    /// Running-surface nodes of the middle part, by increasing x.
    pub running_surface: Vec<usize>,
    /// The middle part spans x ∈ [middle.0, middle.1] [m].
    pub middle: (f64, f64),
    /// Rail from x = rail.0 to rail.1 [m].
    pub rail: (f64, f64),
    /// Pad height used [m].
    pub pad_height: f64,
    /// Static vertical stiffness of one bonded pad (FE, rigid faces) [N/m].
    pub pad_stiffness: f64,
    /// Element size along the running surface of the middle part [m].
    pub contact_element_size: f64,
    /// Layers of the middle part, top down.
    pub middle_plan: GradedPlan,
}

/// Material indices of the track mesh.
const STEEL: usize = 0;
const PAD: usize = 1;
const SLEEPER: usize = 2;

fn materials(cfg: &RunConfig) -> Vec<Material> {
    let p = &cfg.track.plane;
    vec![
        Material {
            youngs_modulus: cfg.track.rail.youngs_modulus,
            poisson_ratio: p.steel_poisson_ratio,
            density: cfg.track.rail.density,
        },
        Material {
            youngs_modulus: p.pad_youngs_modulus,
            poisson_ratio: p.pad_poisson_ratio,
            density: p.pad_density,
        },
        Material {
            youngs_modulus: p.sleeper_youngs_modulus,
            poisson_ratio: p.sleeper_poisson_ratio,
            density: p.sleeper_density,
        },
    ]
}

/// Columns of a pad (per sleeper column) and its rows, fine enough to resolve the bonded
/// layer's restrained bulging.
const PAD_COLUMNS_PER_SLEEPER_COLUMN: usize = 4;
const PAD_ROWS: usize = 2;

fn sleeper_columns(cfg: &RunConfig) -> usize {
    let p = &cfg.track.plane;
    ((p.sleeper_width / p.support_element_size).round() as usize).max(2)
}

/// Static vertical stiffness [N/m] of one pad of height `h` [m] bonded between rigid faces,
/// meshed as in the track (`columns` × `rows` Q4).
pub fn bonded_pad_stiffness(
    pad: Material,
    width: f64,
    depth: f64,
    h: f64,
    columns: usize,
    rows: usize,
) -> Result<f64, PlaneError> {
    let mesh = PlaneMesh::grid(
        0.0,
        0.0,
        width,
        columns,
        &vec![(h / rows as f64, depth); rows],
        pad,
    );
    let id = |i: usize, j: usize| j * (columns + 1) + i;
    let delta = -1.0e-5;
    let mut prescribed = Vec::new();
    for i in 0..=columns {
        prescribed.extend([(2 * id(i, 0), 0.0), (2 * id(i, 0) + 1, 0.0)]);
        prescribed.extend([(2 * id(i, rows), 0.0), (2 * id(i, rows) + 1, delta)]);
    }
    let u = mesh
        .solve_static(INTEGRATION, &vec![0.0; mesh.ndofs()], &prescribed)
        .map_err(|e| PlaneError::Solve(e.to_string()))?;
    let mut ku = vec![0.0; mesh.ndofs()];
    for (r, c, k) in mesh.stiffness_triplets(INTEGRATION)? {
        ku[r] += k * u[c];
    }
    let force: f64 = (0..=columns).map(|i| ku[2 * id(i, rows) + 1]).sum();
    Ok(force / delta)
}

/// The pad height whose bonded stiffness is `target` [N/m] (bisection on [1, 50] mm).
fn pad_height_for(cfg: &RunConfig, target: f64) -> Result<(f64, f64), PlaneError> {
    let p = &cfg.track.plane;
    let pad = materials(cfg)[PAD];
    let columns = sleeper_columns(cfg) * PAD_COLUMNS_PER_SLEEPER_COLUMN;
    let k = |h: f64| bonded_pad_stiffness(pad, p.sleeper_width, p.pad_depth, h, columns, PAD_ROWS);
    let (mut lo, mut hi) = (1.0e-3, 0.05);
    let (k_thin, k_thick) = (k(lo)?, k(hi)?);
    if !(target <= k_thin && target >= k_thick) {
        return Err(PlaneError::PadStiffness {
            target,
            hi: k_thin,
            lo: k_thick,
        });
    }
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if k(mid)? > target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-9 {
            break;
        }
    }
    let h = 0.5 * (lo + hi);
    Ok((h, k(h)?))
}

impl PlaneTrack {
    /// Builds the track of `cfg` (validated).
    pub fn build(cfg: &RunConfig) -> Result<Self, PlaneError> {
        let p = &cfg.track.plane;
        let s = &cfg.track.support;
        let d = s.sleeper_spacing;
        let rail_h = p.rail_height();
        let (pad_height, pad_stiffness) = match p.pad_height {
            Some(h) => {
                let pad = materials(cfg)[PAD];
                let columns = sleeper_columns(cfg) * PAD_COLUMNS_PER_SLEEPER_COLUMN;
                let k =
                    bonded_pad_stiffness(pad, p.sleeper_width, p.pad_depth, h, columns, PAD_ROWS)?;
                (h, k)
            }
            None => pad_height_for(cfg, s.pad_stiffness)?,
        };
        let beyond = s.overhang.max(0.5 * p.sleeper_width);
        let rail = (-beyond, s.bays as f64 * d + beyond);

        // Middle part: whole coarsest elements around the placement's centre.
        let h0 = p.contact_element_size;
        let (middle, columns) = middle_layout(cfg);
        let length = middle.1 - middle.0;
        if middle.0 <= rail.0 || middle.1 >= rail.1 {
            return Err(MeshError::Layout(format!(
                "the middle part x ∈ [{:.4}, {:.4}] m does not fit on the rail x ∈ [{:.4}, {:.4}] m; \
                 shorten track.plane.middle_length, or the wheels' path (motion.start_x, \
                 motion.end_time), or lengthen the track (track.support.bays)",
                middle.0, middle.1, rail.0, rail.1
            ))
            .into());
        }
        let bands: [Band; 3] = [
            (p.head_height, p.head_width, STEEL),
            (p.web_height, p.web_width, STEEL),
            (p.foot_height, p.foot_width, STEEL),
        ];
        let middle_plan =
            GradedPlan::fit(h0, p.rail_transitions, &bands, p.transition_scheme, |_| 1.0)?;
        let mut mesh = PlaneMesh {
            materials: materials(cfg),
            ..PlaneMesh::default()
        };
        let mut parts = Vec::new();
        let mut add = |mesh: &mut PlaneMesh, block: PlaneMesh, part: Part| -> usize {
            let off = mesh.nodes.len();
            mesh.nodes.extend_from_slice(&block.nodes);
            mesh.elements
                .extend(block.elements.iter().map(|e| super::mesh::PlaneElement {
                    nodes: e.nodes.map(|n| n + off),
                    ..*e
                }));
            parts.extend(std::iter::repeat_n(part, block.elements.len()));
            off
        };
        let mid_block = PlaneMesh::graded(
            columns,
            &middle_plan,
            p.transition_scheme,
            materials(cfg),
            false,
            |u, depth| [middle.0 + length * u, -depth],
        )?;
        let running_top: Vec<usize> = (0..=columns).collect();
        let mid_off = add(&mut mesh, mid_block, Part::RailMiddle);
        let running_surface: Vec<usize> = running_top.iter().map(|n| n + mid_off).collect();

        // Side parts: structured, rows per band bottom to top.
        let mut side_layers = Vec::new();
        for &(h, t, m) in bands.iter().rev() {
            let n = ((h / p.rail_element_size).round() as usize).max(1);
            side_layers.extend(std::iter::repeat_n(
                Layer {
                    height: h / n as f64,
                    thickness: t,
                    material: m,
                },
                n,
            ));
        }
        let side = |x0: f64, x1: f64| {
            let nx = (((x1 - x0) / p.rail_element_size).round() as usize).max(1);
            (
                PlaneMesh::layered(x0, -rail_h, x1 - x0, nx, &side_layers, materials(cfg)),
                nx,
            )
        };
        let (left, nl) = side(rail.0, middle.0);
        let (right, nr) = side(middle.1, rail.1);
        let left_off = add(&mut mesh, left, Part::RailLeft);
        let right_off = add(&mut mesh, right, Part::RailRight);
        let rows = side_layers.len();
        let side_edge = |off: usize, nx: usize, i: usize| -> Vec<usize> {
            (0..=rows).map(|j| off + j * (nx + 1) + i).collect()
        };
        let side_bottom =
            |off: usize, nx: usize| -> Vec<usize> { (0..=nx).map(|i| off + i).collect() };

        // Pads and sleepers.
        let nsx = sleeper_columns(cfg);
        let npx = nsx * PAD_COLUMNS_PER_SLEEPER_COLUMN;
        let nsz = ((p.sleeper_height / p.support_element_size).round() as usize).max(2);
        let w = p.sleeper_width;
        let z_pad = -rail_h - pad_height;
        let z_sleeper = z_pad - p.sleeper_height;
        let mut pads = Vec::new();
        let mut sleepers = Vec::new();
        for k in 0..=s.bays {
            let xk = k as f64 * d;
            let pad = PlaneMesh::layered(
                xk - 0.5 * w,
                z_pad,
                w,
                npx,
                &[Layer {
                    height: pad_height / PAD_ROWS as f64,
                    thickness: p.pad_depth,
                    material: PAD,
                }; PAD_ROWS],
                materials(cfg),
            );
            let sl = PlaneMesh::layered(
                xk - 0.5 * w,
                z_sleeper,
                w,
                nsx,
                &vec![
                    Layer {
                        height: p.sleeper_height / nsz as f64,
                        thickness: p.sleeper_depth,
                        material: SLEEPER,
                    };
                    nsz
                ],
                materials(cfg),
            );
            pads.push(add(&mut mesh, pad, Part::Pad));
            sleepers.push(add(&mut mesh, sl, Part::Sleeper));
        }

        // Ties: middle part ends onto the side parts; pads onto rail bottom and sleeper top.
        let tol = 1e-7;
        let mut constraints = ConstraintSet::new(mesh.ndofs());
        let on_x = |mesh: &PlaneMesh, range: std::ops::Range<usize>, x: f64| -> Vec<usize> {
            range
                .filter(|&n| (mesh.nodes[n][0] - x).abs() < tol)
                .collect()
        };
        let mid_nodes = mid_off..left_off;
        let left_end = on_x(&mesh, mid_nodes.clone(), middle.0);
        let right_end = on_x(&mesh, mid_nodes.clone(), middle.1);
        constraints.tie_nodes_to_edge(&mesh, &left_end, &side_edge(left_off, nl, nl), tol)?;
        constraints.tie_nodes_to_edge(&mesh, &right_end, &side_edge(right_off, nr, 0), tol)?;
        let mut mid_bottom: Vec<usize> = mid_nodes
            .filter(|&n| (mesh.nodes[n][1] + rail_h).abs() < tol)
            .collect();
        mid_bottom.sort_by(|&a, &b| mesh.nodes[a][0].total_cmp(&mesh.nodes[b][0]));
        let bottoms = [
            side_bottom(left_off, nl),
            mid_bottom,
            side_bottom(right_off, nr),
        ];
        // What the mesh costs is known now, before its ties and its assembly.
        let limit = crate::config::ranges::MAX_PLANE_ELEMENTS;
        if mesh.elements.len() > limit {
            return Err(MeshError::Layout(format!(
                "the plane track's mesh has {} elements, more than the {limit} a set-up can \
                 hold (≈ 11 kB each); coarsen track.plane.contact_element_size (now {} m), \
                 track.plane.rail_element_size ({} m) or track.plane.support_element_size \
                 ({} m), or shorten the fine middle part (track.plane.middle_length, or the \
                 wheels' path) or the track (track.support.bays)",
                mesh.elements.len(),
                p.contact_element_size,
                p.rail_element_size,
                p.support_element_size
            ))
            .into());
        }
        let mut springs = Vec::new();
        let (kb, cb) = (s.ballast_stiffness, s.ballast_damping);
        for (k, (&po, &so)) in pads.iter().zip(&sleepers).enumerate() {
            let xk = k as f64 * d;
            let pad_top: Vec<usize> = (0..=npx).map(|i| po + PAD_ROWS * (npx + 1) + i).collect();
            let edge = bottoms
                .iter()
                .find(|b| {
                    let (x0, x1) = (mesh.nodes[b[0]][0], mesh.nodes[b[b.len() - 1]][0]);
                    x0 <= xk - 0.5 * w + tol && x1 >= xk + 0.5 * w - tol
                })
                .ok_or_else(|| {
                    MeshError::Layout(format!(
                        "the pad of sleeper {k} at x = {xk} m straddles two rail parts; change track.plane.middle_length"
                    ))
                })?;
            constraints.tie_nodes_to_edge(&mesh, &pad_top, edge, tol)?;
            let pad_bottom: Vec<usize> = (0..=npx).map(|i| po + i).collect();
            let sleeper_top: Vec<usize> = (0..=nsx).map(|i| so + nsz * (nsx + 1) + i).collect();
            constraints.tie_nodes_to_edge(&mesh, &pad_bottom, &sleeper_top, tol)?;
            for i in 0..=nsx {
                let n = so + i;
                let share = if i == 0 || i == nsx { 0.5 } else { 1.0 } / nsx as f64;
                constraints.hold(2 * n)?;
                springs.push(GroundSpring {
                    dof: 2 * n + 1,
                    stiffness: kb * share,
                    damping: cb * share,
                });
            }
        }
        Ok(Self {
            mesh,
            parts,
            constraints,
            springs,
            pad_beta: if s.pad_stiffness > 0.0 {
                s.pad_damping / s.pad_stiffness
            } else {
                0.0
            },
            running_surface,
            middle,
            rail,
            pad_height,
            pad_stiffness,
            contact_element_size: h0,
            middle_plan,
        })
    }

    /// Counts, quality and mass of each part.
    pub fn report(&self) -> Vec<PartReport> {
        part_reports(&self.mesh, &self.parts)
    }

    /// The running-surface node nearest to `x` [m].
    pub fn surface_node_near(&self, x: f64) -> usize {
        *self
            .running_surface
            .iter()
            .min_by(|&&a, &&b| {
                (self.mesh.nodes[a][0] - x)
                    .abs()
                    .total_cmp(&(self.mesh.nodes[b][0] - x).abs())
            })
            .expect("the running surface has nodes")
    }

    /// The ballast springs' stiffness and damping on the free DOFs of `red` (tied DOFs
    /// through their weights): `(k, c)`, one value per free DOF.
    pub fn reduced_springs(&self, red: &Reduction) -> (Vec<f64>, Vec<f64>) {
        let mut k = vec![0.0; red.n_free()];
        let mut c = vec![0.0; red.n_free()];
        for sp in &self.springs {
            for &(i, w) in red.weights(sp.dof) {
                k[i] += w * w * sp.stiffness;
                c[i] += w * w * sp.damping;
            }
        }
        (k, c)
    }

    /// The reduced operators `Tᵀ K T`, `Tᵀ M T` (lumped M), `Tᵀ C T` with C = β·K_pads plus the
    /// ballast dashpots.
    pub fn assemble(&self) -> Result<ReducedSystem, PlaneError> {
        let reduction = self.constraints.reduce()?;
        let mut k = Vec::with_capacity(64 * self.mesh.elements.len() + self.springs.len());
        let mut c = Vec::new();
        for (e, el) in self.mesh.elements.iter().enumerate() {
            let ke = self.mesh.element(e).stiffness(INTEGRATION)?;
            let pad = self.parts[e] == Part::Pad && self.pad_beta > 0.0;
            for a in 0..8 {
                let r = 2 * el.nodes[a / 2] + a % 2;
                for b in 0..8 {
                    let col = 2 * el.nodes[b / 2] + b % 2;
                    k.push((r, col, ke[(a, b)]));
                    if pad {
                        c.push((r, col, self.pad_beta * ke[(a, b)]));
                    }
                }
            }
        }
        for sp in &self.springs {
            k.push((sp.dof, sp.dof, sp.stiffness));
            if sp.damping > 0.0 {
                c.push((sp.dof, sp.dof, sp.damping));
            }
        }
        let m: Vec<(usize, usize, f64)> = self
            .mesh
            .lumped_mass()?
            .into_iter()
            .enumerate()
            .filter(|&(_, v)| v != 0.0)
            .map(|(d, v)| (d, d, v))
            .collect();
        Ok(ReducedSystem {
            stiffness: reduction.reduce_triplets(&k),
            mass: reduction.reduce_triplets(&m),
            damping: reduction.reduce_triplets(&c),
            reduction,
        })
    }
}

/// Margin of the middle part beyond the wheels' path for `middle_placement = "path"` [m].
pub const PATH_MARGIN: f64 = 0.1;

/// The middle part `(x₀, x₁)` [m] of `cfg` and its columns of contact-size elements: whole
/// coarsest elements around the centre of the placement (`track.plane.middle_placement`).
pub fn middle_layout(cfg: &RunConfig) -> ((f64, f64), usize) {
    use crate::config::MiddlePlacement;
    let p = &cfg.track.plane;
    let d = cfg.track.support.sleeper_spacing;
    let h0 = p.contact_element_size;
    let factor = p.transition_scheme.ratio().pow(p.rail_transitions as u32);
    let coarse = h0 * factor as f64;
    let (centre, wanted) = match p.middle_placement {
        MiddlePlacement::MidSpan => (
            ((cfg.track.support.bays / 2) as f64 + 0.5) * d,
            p.middle_length,
        ),
        MiddlePlacement::Path => {
            let (lo, hi) = wheel_path(cfg);
            let lo = ((lo - PATH_MARGIN - 0.5 * d) / d).floor() * d + 0.5 * d;
            let hi = ((hi + PATH_MARGIN - 0.5 * d) / d).ceil() * d + 0.5 * d;
            (0.5 * (lo + hi), hi - lo)
        }
    };
    let n_coarse = (wanted / coarse).ceil().max(1.0) as usize;
    let columns = n_coarse * factor;
    let length = columns as f64 * h0;
    ((centre - 0.5 * length, centre + 0.5 * length), columns)
}

/// The span `[x_min, x_max]` [m] that the wheels' contact points of `cfg` cover over the run.
pub fn wheel_path(cfg: &RunConfig) -> (f64, f64) {
    let x0 = cfg.start_x();
    let travel = cfg.path_length();
    cfg.vehicle
        .wheel_offsets()
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &o| {
            (lo.min(x0 + o), hi.max(x0 + o + travel))
        })
}

/// Reduced (free-DOF) operators of a plane model as triplets (duplicates add up).
#[derive(Debug, Clone)]
pub struct ReducedSystem {
    /// `Tᵀ K T`.
    pub stiffness: Vec<(usize, usize, f64)>,
    /// `Tᵀ M T`.
    pub mass: Vec<(usize, usize, f64)>,
    /// `Tᵀ C T`.
    pub damping: Vec<(usize, usize, f64)>,
    /// The map from the free DOFs to all DOFs.
    pub reduction: Reduction,
}

/// Per-part counts, quality and mass of a tagged mesh.
pub fn part_reports(mesh: &PlaneMesh, parts: &[Part]) -> Vec<PartReport> {
    let mut out: Vec<PartReport> = Vec::new();
    for part in Part::ALL {
        let elements: Vec<usize> = (0..mesh.elements.len())
            .filter(|&e| parts[e] == part)
            .collect();
        if elements.is_empty() {
            continue;
        }
        let (sub, _) = mesh.submesh(&elements);
        let mass = (0..sub.elements.len()).map(|e| sub.element(e).mass()).sum();
        out.push(PartReport {
            part,
            quality: sub.quality(),
            mass,
        });
    }
    out
}
