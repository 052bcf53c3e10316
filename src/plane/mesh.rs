//! Plane meshes of Q4 elements: nodes, elements with a thickness and a material each, sparse
//! assembly (faer) and a static solve with prescribed displacements.
//!
//! This is the container the plane track's mesh generator fills; [`PlaneMesh::grid`] builds the
//! structured blocks (a strip of rows with a thickness per row) that the element and strip
//! checks use.

use super::q4::{Integration, JacobianError, Material, Quality, Q4};
use crate::error::StaticSolveError;
use crate::integrate::static_solve::solve_spd;

/// One element: four node indices (counter-clockwise), thickness [m], material index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneElement {
    /// Node indices.
    pub nodes: [usize; 4],
    /// Thickness (out of plane) [m].
    pub thickness: f64,
    /// Index into [`PlaneMesh::materials`].
    pub material: usize,
}

/// Summary of the element quality of a mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualityReport {
    /// Elements.
    pub elements: usize,
    /// Nodes.
    pub nodes: usize,
    /// Largest aspect ratio [-].
    pub max_aspect_ratio: f64,
    /// Smallest interior angle [deg].
    pub min_angle: f64,
    /// Largest interior angle [deg].
    pub max_angle: f64,
    /// Smallest Jacobian ratio (must be > 0) [-].
    pub min_jacobian_ratio: f64,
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

    /// A block from x0 to x0 + length whose top edge (at `z_top`) is finest and whose elements
    /// grow downwards by 3:1 transitions. `levels` lists, top to bottom, the element layers of
    /// each level as `(layers, layer height [m])`; level k has `columns · 3⁻ᵏ` elements along x
    /// (`columns` divisible by 3^(levels − 1)). Between two levels a transition layer of height
    /// `transitions[k]` takes three edges to one through four quadrilaterals: three under the
    /// fine edges, whose lower corners are two interior nodes at mid-height, and one trapezoid
    /// over the coarse edge (the all-quadrilateral "scheme 3" template; see the README).
    /// All elements get `thickness` and `material`.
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
        if levels.is_empty() || transitions.len() + 1 != levels.len() {
            return Err(MeshError::Layout(format!(
                "{} levels need {} transition heights, got {}",
                levels.len(),
                levels.len().saturating_sub(1),
                transitions.len()
            )));
        }
        let factor = 3usize.pow(levels.len() as u32 - 1);
        if columns == 0 || !columns.is_multiple_of(factor) {
            return Err(MeshError::Layout(format!(
                "{columns} columns cannot be coarsened 3:1 {} times (need a multiple of {factor})",
                levels.len() - 1
            )));
        }
        let mut mesh = Self {
            materials: vec![material],
            ..Self::default()
        };
        let el = |nodes: [usize; 4]| PlaneElement {
            nodes,
            thickness,
            material: 0,
        };
        let mut n = columns;
        let mut z = z_top;
        let mut row: Vec<usize> = (0..=n)
            .map(|i| mesh.add_node([x0 + length * i as f64 / n as f64, z]))
            .collect();
        for (k, &(layers, height)) in levels.iter().enumerate() {
            for _ in 0..layers {
                z -= height;
                let below: Vec<usize> = (0..=n)
                    .map(|i| mesh.add_node([x0 + length * i as f64 / n as f64, z]))
                    .collect();
                for i in 0..n {
                    mesh.elements
                        .push(el([below[i], below[i + 1], row[i + 1], row[i]]));
                }
                row = below;
            }
            if let Some(&h) = transitions.get(k) {
                let coarse = n / 3;
                let zm = z - 0.5 * h;
                z -= h;
                let below: Vec<usize> = (0..=coarse)
                    .map(|i| mesh.add_node([x0 + length * i as f64 / coarse as f64, z]))
                    .collect();
                for g in 0..coarse {
                    let f = &row[3 * g..3 * g + 4];
                    let (xa, xb) = (mesh.nodes[f[1]][0], mesh.nodes[f[2]][0]);
                    let p = mesh.add_node([xa, zm]);
                    let q = mesh.add_node([xb, zm]);
                    let (c0, c1) = (below[g], below[g + 1]);
                    mesh.elements.push(el([c0, p, f[1], f[0]]));
                    mesh.elements.push(el([p, q, f[2], f[1]]));
                    mesh.elements.push(el([q, c1, f[3], f[2]]));
                    mesh.elements.push(el([c0, c1, q, p]));
                }
                row = below;
                n = coarse;
            }
        }
        Ok(mesh)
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

    /// Element and node counts and the extremes of element quality.
    pub fn quality(&self) -> QualityReport {
        let mut r = QualityReport {
            elements: self.elements.len(),
            nodes: self.nodes.len(),
            max_aspect_ratio: 0.0,
            min_angle: f64::INFINITY,
            max_angle: 0.0,
            min_jacobian_ratio: f64::INFINITY,
        };
        for e in 0..self.elements.len() {
            let q: Quality = self.element(e).quality();
            r.max_aspect_ratio = r.max_aspect_ratio.max(q.aspect_ratio);
            r.min_angle = r.min_angle.min(q.min_angle);
            r.max_angle = r.max_angle.max(q.max_angle);
            r.min_jacobian_ratio = r.min_jacobian_ratio.min(q.min_jacobian_ratio);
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
