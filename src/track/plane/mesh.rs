//! Plane meshes of Q4 elements: nodes, elements with a thickness and a material each, sparse
//! assembly (faer) and a static solve with prescribed displacements.
//!
//! This is the container the plane track's mesh generator fills; [`PlaneMesh::grid`] builds the
//! structured blocks (a strip of rows with a thickness per row) that the element and strip
//! checks use, [`PlaneMesh::graded`] the blocks graded by one of three transition templates
//! ([`TransitionScheme`]; definitions and pictures in `docs/transition_schemes.md`).

use super::element::{Integration, JacobianError, Material, Quality, Q4};
use crate::integrate::static_solve::solve_spd;
use crate::integrate::StaticSolveError;

/// Elements by power-of-two level of their own stable step `steps` [s] against the step
/// `dt` [s]: entry `l` counts the elements with `2ˡ Δt ≤ step < 2ˡ⁺¹ Δt` (level 0 also those
/// below Δt), that is, the ones a multi-rate step could advance every `2ˡ` steps.
pub fn step_levels(steps: &[f64], dt: f64) -> Vec<usize> {
    let mut counts = Vec::new();
    for &s in steps {
        let mut l = 0;
        while l < 30 && s >= 2f64.powi(l as i32 + 1) * dt {
            l += 1;
        }
        if counts.len() <= l {
            counts.resize(l + 1, 0);
        }
        counts[l] += 1;
    }
    counts
}

/// One element: four node indices (counter-clockwise), thickness [m], material index.
///
/// A triangle is stored as a collapsed Q4 whose last node repeats the third, `[a, b, c, c]`
/// (see [`PlaneElement::triangle`]): its bilinear field is then the constant-strain triangle's,
/// and det J vanishes only on the collapsed edge η = 1, never at the Gauss points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneElement {
    /// Node indices.
    pub nodes: [usize; 4],
    /// Thickness (out of plane) [m].
    pub thickness: f64,
    /// Index into [`PlaneMesh::materials`].
    pub material: usize,
}

impl PlaneElement {
    /// The three corners, in the element's order (counter-clockwise), if the element is a
    /// collapsed Q4 (exactly one pair of consecutive nodes, cyclically, is the same node), else
    /// `None`: `[a, b, c, c]` and `[a, b, b, c]` give `[a, b, c]`.
    pub fn triangle(&self) -> Option<[usize; 3]> {
        let n = &self.nodes;
        let repeats: Vec<usize> = (0..4).filter(|&i| n[i] == n[(i + 1) % 4]).collect();
        match repeats[..] {
            [i] => Some(std::array::from_fn(|k| n[if k < i { k } else { k + 1 }])),
            _ => None,
        }
    }
}

pub use crate::config::TransitionScheme;

/// Summary of the element quality of a mesh ([`PlaneMesh::element_quality`] per element).
/// Triangles (collapsed Q4, see [`PlaneElement::triangle`]) enter the aspect ratio and the
/// angles as triangles (three edges, three angles) but not the Jacobian ratio, which for the
/// collapsed Q4 is zero on its collapsed edge by construction; [`QualityReport::inverted`]
/// covers them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualityReport {
    /// Elements (triangles included).
    pub elements: usize,
    /// Of which triangles (collapsed Q4 elements).
    pub triangles: usize,
    /// Nodes.
    pub nodes: usize,
    /// Largest aspect ratio (longest over shortest edge) [-].
    pub max_aspect_ratio: f64,
    /// Smallest interior angle [deg].
    pub min_angle: f64,
    /// Largest interior angle [deg].
    pub max_angle: f64,
    /// Smallest Jacobian ratio over the quadrilaterals only (must be > 0; ∞ if there are
    /// none) [-].
    pub min_jacobian_ratio: f64,
    /// Elements that are clockwise, folded or degenerate: a quadrilateral with a non-positive
    /// area or corner Jacobian, a triangle with a non-positive area, or an element with more
    /// than one collapsed edge (must be 0).
    pub inverted: usize,
}

/// One element layer of a [`GradedPlan`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layer {
    /// Layer height (depth increment) [m].
    pub height: f64,
    /// Element thickness (out of plane) [m].
    pub thickness: f64,
    /// Material index.
    pub material: usize,
}

/// Layers of a graded block from the finest edge inwards: `levels[k]` are the element layers
/// of level k, `transitions[k]` the transition layer between levels k and k + 1.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GradedPlan {
    /// Element layers per level.
    pub levels: Vec<Vec<Layer>>,
    /// Transition layers (one fewer than levels).
    pub transitions: Vec<Layer>,
}

/// A band of a graded part, from the finest edge inwards: `(height [m], thickness [m],
/// material)`.
pub type Band = (f64, f64, usize);

impl GradedPlan {
    /// Fits the layers of `transitions` transitions of `scheme` to `bands` (top to bottom):
    /// level k has elements `h0 · ratioᵏ` wide at the edge (ratio 3, or 2 for scheme 2); its
    /// three layers are that high and each transition
    /// [`TransitionScheme::transition_height`] (the fine width for schemes 1 and 2, twice it
    /// for scheme 3), all times `scale(depth)` (1 for a straight edge, r/R for a disc). The
    /// last level fills what is left. In each band the whole number of layers whose natural
    /// heights come closest to the band's height is stretched to fit it, so every band
    /// boundary is a layer boundary.
    pub fn fit(
        h0: f64,
        transitions: usize,
        bands: &[Band],
        scheme: TransitionScheme,
        scale: impl Fn(f64) -> f64,
    ) -> Result<Self, MeshError> {
        let mut plan = GradedPlan {
            levels: vec![Vec::new(); transitions + 1],
            transitions: Vec::new(),
        };
        let ratio = scheme.ratio() as f64;
        // Position in the natural sequence: level and layers taken in it.
        let (mut level, mut in_level) = (0usize, 0usize);
        let mut depth = 0.0;
        for &(height, thickness, material) in bands {
            let mut taken: Vec<(usize, bool, f64)> = Vec::new();
            let mut sum = 0.0;
            loop {
                let transition = level < transitions && in_level == 3;
                let w = h0 * ratio.powi(level as i32) * scale(depth + sum);
                let h = if transition {
                    scheme.transition_height(w)
                } else {
                    w
                };
                if h <= 0.0 || !h.is_finite() {
                    return Err(MeshError::Layout(format!(
                        "natural layer height {h} m at depth {} m",
                        depth + sum
                    )));
                }
                let over = sum + h - height;
                if over > 0.0 && !taken.is_empty() && over >= height - sum {
                    break;
                }
                taken.push((level, transition, h));
                sum += h;
                if transition {
                    level += 1;
                    in_level = 0;
                } else {
                    in_level += 1;
                }
                if over >= 0.0 {
                    break;
                }
            }
            let stretch = height / sum;
            for (k, transition, h) in taken {
                let layer = Layer {
                    height: h * stretch,
                    thickness,
                    material,
                };
                if transition {
                    plan.transitions.push(layer);
                } else {
                    plan.levels[k].push(layer);
                }
            }
            depth += height;
        }
        if plan.transitions.len() != transitions || plan.levels[transitions].is_empty() {
            return Err(MeshError::Layout(format!(
                "{transitions} transitions from {h0} m elements do not fit in {depth} m; use fewer \
                 transitions or a smaller contact element"
            )));
        }
        Ok(plan)
    }

    /// Total depth [m].
    pub fn depth(&self) -> f64 {
        self.levels
            .iter()
            .flatten()
            .chain(&self.transitions)
            .map(|l| l.height)
            .sum()
    }
}

/// A mesh of Q4 elements; DOFs `(u, v)` per node, node-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlaneMesh {
    /// Node coordinates (x, z) [m].
    pub nodes: Vec<[f64; 2]>,
    /// Elements.
    pub elements: Vec<PlaneElement>,
    /// Materials.
    pub materials: Vec<Material>,
}

impl PlaneMesh {
    /// A structured block from x0 to x0 + length in `nx` columns, with rows bottom to top given
    /// as `(height [m], thickness [m])`, all of `material`.
    pub fn grid(
        x0: f64,
        z0: f64,
        length: f64,
        nx: usize,
        rows: &[(f64, f64)],
        material: Material,
    ) -> Self {
        let nz = rows.len();
        let mut z = vec![z0];
        for &(h, _) in rows {
            z.push(z.last().copied().unwrap_or(z0) + h);
        }
        let id = |i: usize, j: usize| j * (nx + 1) + i;
        let nodes = (0..=nz)
            .flat_map(|j| {
                let zj = z[j];
                (0..=nx).map(move |i| [x0 + length * i as f64 / nx as f64, zj])
            })
            .collect();
        let elements = (0..nz)
            .flat_map(|j| {
                let t = rows[j].1;
                (0..nx).map(move |i| PlaneElement {
                    nodes: [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)],
                    thickness: t,
                    material: 0,
                })
            })
            .collect();
        Self {
            nodes,
            elements,
            materials: vec![material],
        }
    }

    /// A structured block from x0 to x0 + length in `nx` columns with `layers` bottom to top
    /// (height, thickness, material index into `materials`).
    pub fn layered(
        x0: f64,
        z0: f64,
        length: f64,
        nx: usize,
        layers: &[Layer],
        materials: Vec<Material>,
    ) -> Self {
        let rows: Vec<(f64, f64)> = layers.iter().map(|l| (l.height, l.thickness)).collect();
        let placeholder = Material {
            youngs_modulus: 1.0,
            poisson_ratio: 0.0,
            density: 0.0,
        };
        let mut mesh = Self::grid(x0, z0, length, nx, &rows, placeholder);
        mesh.materials = materials;
        for (e, el) in mesh.elements.iter_mut().enumerate() {
            el.material = layers[e / nx].material;
        }
        mesh
    }

    /// A block from x0 to x0 + length whose top edge (at `z_top`) is finest and whose elements
    /// grow downwards by 3:1 transitions of [`TransitionScheme::Scheme3`] (see
    /// [`PlaneMesh::graded_block_with`]).
    #[allow(clippy::too_many_arguments)]
    pub fn graded_block(
        x0: f64,
        z_top: f64,
        length: f64,
        columns: usize,
        levels: &[(usize, f64)],
        transitions: &[f64],
        thickness: f64,
        material: Material,
    ) -> Result<Self, MeshError> {
        Self::graded_block_with(
            x0,
            z_top,
            length,
            columns,
            levels,
            transitions,
            thickness,
            material,
            TransitionScheme::Scheme3,
        )
    }

    /// A block from x0 to x0 + length whose top edge (at `z_top`) is finest and whose elements
    /// grow downwards by the transitions of `scheme`. `levels` lists, top to bottom, the
    /// element layers of each level as `(layers, layer height [m])`; level k has
    /// `columns · ratio⁻ᵏ` elements along x (`columns` divisible by ratio^(levels − 1), ratio
    /// = [`TransitionScheme::ratio`]). Between two levels a transition layer of height
    /// `transitions[k]` takes ratio fine edges to one coarse edge by the scheme's template.
    /// All elements get `thickness` and `material`.
    #[allow(clippy::too_many_arguments)]
    pub fn graded_block_with(
        x0: f64,
        z_top: f64,
        length: f64,
        columns: usize,
        levels: &[(usize, f64)],
        transitions: &[f64],
        thickness: f64,
        material: Material,
        scheme: TransitionScheme,
    ) -> Result<Self, MeshError> {
        if levels.is_empty() || transitions.len() + 1 != levels.len() {
            return Err(MeshError::Layout(format!(
                "{} levels need {} transition heights, got {}",
                levels.len(),
                levels.len().saturating_sub(1),
                transitions.len()
            )));
        }
        let layer = |height: f64| Layer {
            height,
            thickness,
            material: 0,
        };
        let plan = GradedPlan {
            levels: levels.iter().map(|&(n, h)| vec![layer(h); n]).collect(),
            transitions: transitions.iter().map(|&h| layer(h)).collect(),
        };
        Self::graded(columns, &plan, scheme, vec![material], false, |s, depth| {
            [x0 + length * s, z_top - depth]
        })
    }

    /// The general graded block: `plan` from the finest edge (depth 0) inwards, `columns`
    /// elements along the finest edge, the template of `scheme` between levels (level k has
    /// `columns · ratio⁻ᵏ` elements; `columns` must be a multiple of ratio^(levels − 1)).
    /// `map(s, depth)` places the point at parameter `s ∈ [0, 1]` along the edge and `depth`
    /// [m] below it; it must keep the elements counter-clockwise (s to the right, depth
    /// downwards). With `periodic` the edge is closed (s = 1 is s = 0), as for a wheel.
    pub fn graded(
        columns: usize,
        plan: &GradedPlan,
        scheme: TransitionScheme,
        materials: Vec<Material>,
        periodic: bool,
        map: impl Fn(f64, f64) -> [f64; 2],
    ) -> Result<Self, MeshError> {
        if plan.levels.is_empty() || plan.transitions.len() + 1 != plan.levels.len() {
            return Err(MeshError::Layout(format!(
                "{} levels need {} transition layers, got {}",
                plan.levels.len(),
                plan.levels.len().saturating_sub(1),
                plan.transitions.len()
            )));
        }
        let ratio = scheme.ratio();
        let factor = ratio.pow(plan.levels.len() as u32 - 1);
        if columns == 0 || !columns.is_multiple_of(factor) || (periodic && columns / factor < 3) {
            return Err(MeshError::Layout(format!(
                "{columns} columns cannot be coarsened {ratio}:1 {} times (need a multiple of \
                 {factor}{})",
                plan.levels.len() - 1,
                if periodic {
                    ", at least three coarse ones"
                } else {
                    ""
                }
            )));
        }
        if let Some(m) = plan
            .levels
            .iter()
            .flatten()
            .chain(&plan.transitions)
            .map(|l| l.material)
            .find(|&m| m >= materials.len())
        {
            return Err(MeshError::Layout(format!(
                "layer material {m} of {} materials",
                materials.len()
            )));
        }
        let mut mesh = Self {
            materials,
            ..Self::default()
        };
        let node_row = |mesh: &mut Self, n: usize, depth: f64| -> Vec<usize> {
            let last = if periodic { n - 1 } else { n };
            let mut row: Vec<usize> = (0..=last)
                .map(|i| mesh.add_node(map(i as f64 / n as f64, depth)))
                .collect();
            if periodic {
                row.push(row[0]);
            }
            row
        };
        let mut n = columns;
        let mut depth = 0.0;
        let mut row = node_row(&mut mesh, n, depth);
        for (k, level) in plan.levels.iter().enumerate() {
            for l in level {
                depth += l.height;
                let below = node_row(&mut mesh, n, depth);
                for i in 0..n {
                    mesh.elements.push(PlaneElement {
                        nodes: [below[i], below[i + 1], row[i + 1], row[i]],
                        thickness: l.thickness,
                        material: l.material,
                    });
                }
                row = below;
            }
            if let Some(t) = plan.transitions.get(k) {
                let coarse = n / ratio;
                let mid = depth + 0.5 * t.height;
                depth += t.height;
                let below = node_row(&mut mesh, coarse, depth);
                let el = |nodes: [usize; 4]| PlaneElement {
                    nodes,
                    thickness: t.thickness,
                    material: t.material,
                };
                for g in 0..coarse {
                    let f = &row[ratio * g..=ratio * (g + 1)];
                    let (c0, c1) = (below[g], below[g + 1]);
                    match scheme {
                        TransitionScheme::Scheme1 => {
                            mesh.elements.push(el([c0, f[1], f[0], f[0]]));
                            mesh.elements.push(el([c0, c1, f[2], f[1]]));
                            mesh.elements.push(el([c1, f[3], f[2], f[2]]));
                        }
                        TransitionScheme::Scheme2 => {
                            mesh.elements.push(el([c0, f[1], f[0], f[0]]));
                            mesh.elements.push(el([c0, c1, f[1], f[1]]));
                            mesh.elements.push(el([c1, f[2], f[1], f[1]]));
                        }
                        TransitionScheme::Scheme3 => {
                            let p = mesh.add_node(map((3 * g + 1) as f64 / n as f64, mid));
                            let q = mesh.add_node(map((3 * g + 2) as f64 / n as f64, mid));
                            mesh.elements.push(el([c0, p, f[1], f[0]]));
                            mesh.elements.push(el([p, q, f[2], f[1]]));
                            mesh.elements.push(el([q, c1, f[3], f[2]]));
                            mesh.elements.push(el([c0, c1, q, p]));
                        }
                    }
                }
                row = below;
                n = coarse;
            }
        }
        Ok(mesh)
    }

    /// Appends `other` (its nodes, elements and materials renumbered after this mesh's) and
    /// returns the offset of its node indices.
    pub fn append(&mut self, other: &PlaneMesh) -> usize {
        let node_offset = self.nodes.len();
        let material_offset = self.materials.len();
        self.nodes.extend_from_slice(&other.nodes);
        self.materials.extend_from_slice(&other.materials);
        self.elements
            .extend(other.elements.iter().map(|e| PlaneElement {
                nodes: e.nodes.map(|n| n + node_offset),
                thickness: e.thickness,
                material: e.material + material_offset,
            }));
        node_offset
    }

    /// The mesh of the listed elements alone, with the original index of each of its nodes.
    pub fn submesh(&self, elements: &[usize]) -> (PlaneMesh, Vec<usize>) {
        let mut sub = PlaneMesh {
            materials: self.materials.clone(),
            ..PlaneMesh::default()
        };
        let mut new_of = vec![usize::MAX; self.nodes.len()];
        let mut original = Vec::new();
        for &e in elements {
            let el = self.elements[e];
            let nodes = el.nodes.map(|n| {
                if new_of[n] == usize::MAX {
                    new_of[n] = original.len();
                    original.push(n);
                    sub.nodes.push(self.nodes[n]);
                }
                new_of[n]
            });
            sub.elements.push(PlaneElement { nodes, ..el });
        }
        (sub, original)
    }

    fn add_node(&mut self, p: [f64; 2]) -> usize {
        self.nodes.push(p);
        self.nodes.len() - 1
    }

    /// DOFs (two per node).
    pub fn ndofs(&self) -> usize {
        2 * self.nodes.len()
    }

    /// The Q4 of element `e`.
    pub fn element(&self, e: usize) -> Q4 {
        let el = &self.elements[e];
        Q4 {
            nodes: std::array::from_fn(|i| self.nodes[el.nodes[i]]),
            thickness: el.thickness,
            material: self.materials[el.material],
        }
    }

    /// Each element's own stable step of central differences with the lumped mass,
    /// `2 / √λₑ` [s] ([`Q4::max_eigenvalue`]): the grouping of a multi-rate step.
    pub fn element_stable_steps(
        &self,
        integration: Integration,
    ) -> Result<Vec<f64>, JacobianError> {
        (0..self.elements.len())
            .map(|e| Ok(2.0 / self.element(e).max_eigenvalue(integration)?.sqrt()))
            .collect()
    }

    /// Stiffness triplets of the whole mesh.
    pub fn stiffness_triplets(
        &self,
        integration: Integration,
    ) -> Result<Vec<(usize, usize, f64)>, JacobianError> {
        let mut t = Vec::with_capacity(64 * self.elements.len());
        for (e, el) in self.elements.iter().enumerate() {
            let k = self.element(e).stiffness(integration)?;
            for a in 0..8 {
                let r = 2 * el.nodes[a / 2] + a % 2;
                for b in 0..8 {
                    t.push((r, 2 * el.nodes[b / 2] + b % 2, k[(a, b)]));
                }
            }
        }
        Ok(t)
    }

    /// Lumped mass per DOF [kg].
    pub fn lumped_mass(&self) -> Result<Vec<f64>, JacobianError> {
        let mut m = vec![0.0; self.ndofs()];
        for (e, el) in self.elements.iter().enumerate() {
            let me = self.element(e).lumped_mass()?;
            for (a, &n) in el.nodes.iter().enumerate() {
                m[2 * n] += me[a];
                m[2 * n + 1] += me[a];
            }
        }
        Ok(m)
    }

    /// Quality of element `e`: [`Q4::quality`] for a quadrilateral; for a triangle (a
    /// collapsed Q4, see [`PlaneElement::triangle`]) that of the triangle it is: longest over
    /// shortest of its three edges, its three angles, and the Jacobian ratio of a linear
    /// triangle, 1 (its Jacobian is constant; −1 if it is clockwise, 0 if degenerate) instead
    /// of the collapsed Q4's 0 at the collapsed corner.
    pub fn element_quality(&self, e: usize) -> Quality {
        match self.elements[e].triangle() {
            Some(t) => triangle_quality(t.map(|n| self.nodes[n])),
            None => self.element(e).quality(),
        }
    }

    /// Element, triangle and node counts and the extremes of element quality (see
    /// [`QualityReport`] for how triangles count).
    pub fn quality(&self) -> QualityReport {
        let mut r = QualityReport {
            elements: self.elements.len(),
            triangles: 0,
            nodes: self.nodes.len(),
            max_aspect_ratio: 0.0,
            min_angle: f64::INFINITY,
            max_angle: 0.0,
            min_jacobian_ratio: f64::INFINITY,
            inverted: 0,
        };
        for (e, el) in self.elements.iter().enumerate() {
            let q = self.element_quality(e);
            r.max_aspect_ratio = r.max_aspect_ratio.max(q.aspect_ratio);
            r.min_angle = r.min_angle.min(q.min_angle);
            r.max_angle = r.max_angle.max(q.max_angle);
            if el.triangle().is_some() {
                r.triangles += 1;
            } else {
                r.min_jacobian_ratio = r.min_jacobian_ratio.min(q.min_jacobian_ratio);
            }
            // A clockwise quadrilateral has a positive Jacobian ratio (det J and the mean
            // both negative): check the area too. Elements with two collapsed edges have none.
            let counter_clockwise = self.element(e).area() > 0.0;
            let unfolded = q.min_jacobian_ratio > 0.0;
            if !(counter_clockwise && unfolded) {
                r.inverted += 1;
            }
        }
        r
    }

    /// Solves K u = f for the displacements with the DOFs of `prescribed` held at their values
    /// (sparse Cholesky of the free block).
    pub fn solve_static(
        &self,
        integration: Integration,
        f: &[f64],
        prescribed: &[(usize, f64)],
    ) -> Result<Vec<f64>, PlaneSolveError> {
        let n = self.ndofs();
        let mut fixed = vec![None; n];
        for &(d, v) in prescribed {
            fixed[d] = Some(v);
        }
        let mut index = vec![usize::MAX; n];
        let mut free = 0;
        for d in 0..n {
            if fixed[d].is_none() {
                index[d] = free;
                free += 1;
            }
        }
        let mut rhs: Vec<f64> = (0..n)
            .filter(|&d| fixed[d].is_none())
            .map(|d| f[d])
            .collect();
        let mut t = Vec::new();
        for (r, c, k) in self.stiffness_triplets(integration)? {
            match (fixed[r], fixed[c]) {
                (None, None) => t.push((index[r], index[c], k)),
                (None, Some(uc)) => rhs[index[r]] -= k * uc,
                _ => {}
            }
        }
        let x = solve_spd(free, &t, &rhs)?;
        Ok((0..n)
            .map(|d| fixed[d].unwrap_or_else(|| x[index[d]]))
            .collect())
    }
}

/// Aspect ratio (longest over shortest edge), angles and Jacobian ratio (1, −1 if clockwise,
/// 0 if degenerate) of a triangle.
fn triangle_quality(p: [[f64; 2]; 3]) -> Quality {
    let edge = |a: usize, b: usize| (p[b][0] - p[a][0]).hypot(p[b][1] - p[a][1]);
    let edges = [edge(0, 1), edge(1, 2), edge(2, 0)];
    let (lo, hi) = edges
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &e| (l.min(e), h.max(e)));
    let angles: [f64; 3] = std::array::from_fn(|i| {
        let (prev, next) = ((i + 2) % 3, (i + 1) % 3);
        let a = [p[prev][0] - p[i][0], p[prev][1] - p[i][1]];
        let b = [p[next][0] - p[i][0], p[next][1] - p[i][1]];
        let cos = (a[0] * b[0] + a[1] * b[1]) / (edge(i, prev) * edge(i, next));
        cos.clamp(-1.0, 1.0).acos().to_degrees()
    });
    let twice_area =
        (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
    Quality {
        aspect_ratio: hi / lo,
        min_angle: angles.iter().copied().fold(f64::INFINITY, f64::min),
        max_angle: angles.iter().copied().fold(0.0, f64::max),
        min_jacobian_ratio: if twice_area > 0.0 {
            1.0
        } else if twice_area < 0.0 {
            -1.0
        } else {
            0.0
        },
    }
}

/// A mesh that cannot be built as asked.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// Inconsistent block layout.
    #[error("mesh layout: {0}")]
    Layout(String),
}

/// Failure of a plane static solve.
#[derive(Debug, thiserror::Error)]
pub enum PlaneSolveError {
    /// An element is folded or inverted.
    #[error(transparent)]
    Element(#[from] JacobianError),
    /// The free block is singular (a rigid-body mode is not held).
    #[error(transparent)]
    Solve(#[from] StaticSolveError),
}
