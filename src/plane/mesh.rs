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
