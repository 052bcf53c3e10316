//! Linear multi-point constraints of a plane model, eliminated master–slave style.
//!
//! A DOF is free, held at zero, or tied: `u_s = Σ w_m u_m` over other DOFs (a tie of
//! non-matching meshes, a rigid body). Ties to tied DOFs are resolved transitively. The
//! [`Reduction`] maps the free DOFs to all DOFs, `u = T x`, and reduces operators as `Tᵀ K T`
//! and loads as `Tᵀ f`, so the reduced system is symmetric whenever the full one is.

use super::mesh::PlaneMesh;

/// A constraint set that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConstraintError {
    /// A DOF index beyond the model.
    #[error("constraint on DOF {dof} of a model with {n} DOFs")]
    OutOfRange {
        /// Offending DOF.
        dof: usize,
        /// DOFs of the model.
        n: usize,
    },
    /// The DOF is held or tied already.
    #[error("DOF {0} is constrained twice (a node tied to two edges, or held and tied)")]
    Twice(usize),
    /// Ties that refer back to themselves.
    #[error("the ties of DOF {0} form a cycle")]
    Cycle(usize),
    /// A node to tie lies on no segment of the edge.
    #[error("node {node} at ({x:.6}, {z:.6}) m lies on no segment of the edge it is tied to")]
    OffEdge {
        /// Node index.
        node: usize,
        /// x [m].
        x: f64,
        /// z [m].
        z: f64,
    },
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Free,
    Held,
    Tied(Vec<(usize, f64)>),
}

/// Constraints on the DOFs of a model: held DOFs and ties.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintSet {
    kind: Vec<Kind>,
}

impl ConstraintSet {
    /// No constraints on `n` DOFs.
    pub fn new(n: usize) -> Self {
        Self {
            kind: vec![Kind::Free; n],
        }
    }

    /// DOFs of the model.
    pub fn len(&self) -> usize {
        self.kind.len()
    }

    /// Whether the model has no DOFs.
    pub fn is_empty(&self) -> bool {
        self.kind.is_empty()
    }

    fn check(&self, dof: usize) -> Result<(), ConstraintError> {
        match self.kind.get(dof) {
            None => Err(ConstraintError::OutOfRange {
                dof,
                n: self.kind.len(),
            }),
            Some(Kind::Free) => Ok(()),
            Some(_) => Err(ConstraintError::Twice(dof)),
        }
    }

    /// Holds `dof` at zero.
    pub fn hold(&mut self, dof: usize) -> Result<(), ConstraintError> {
        self.check(dof)?;
        self.kind[dof] = Kind::Held;
        Ok(())
    }

    /// Whether `dof` is free (neither held nor tied).
    pub fn is_free(&self, dof: usize) -> bool {
        matches!(self.kind.get(dof), Some(Kind::Free))
    }

    /// Ties `dof` to `Σ w·u_master` over `masters`.
    pub fn tie(&mut self, dof: usize, masters: Vec<(usize, f64)>) -> Result<(), ConstraintError> {
        self.check(dof)?;
        if let Some(&(m, _)) = masters.iter().find(|&&(m, _)| m >= self.kind.len()) {
            return Err(ConstraintError::OutOfRange {
                dof: m,
                n: self.kind.len(),
            });
        }
        if masters.iter().any(|&(m, _)| m == dof) {
            return Err(ConstraintError::Cycle(dof));
        }
        self.kind[dof] = Kind::Tied(masters);
        Ok(())
    }

    /// Ties both DOFs of each node of `slaves` to the polyline `edge` (node indices in order)
    /// by linear interpolation along the segment that holds it (within `tol` [m] of the
    /// segment). A slave on an edge node takes that node's motion; a slave that is itself an
    /// edge node is skipped.
    pub fn tie_nodes_to_edge(
        &mut self,
        mesh: &PlaneMesh,
        slaves: &[usize],
        edge: &[usize],
        tol: f64,
    ) -> Result<(), ConstraintError> {
        for &s in slaves {
            if edge.contains(&s) {
                continue;
            }
            let p = mesh.nodes[s];
            let mut found = None;
            for w in edge.windows(2) {
                let (a, b) = (mesh.nodes[w[0]], mesh.nodes[w[1]]);
                let d = [b[0] - a[0], b[1] - a[1]];
                let len2 = d[0] * d[0] + d[1] * d[1];
                if len2 == 0.0 {
                    continue;
                }
                let t = ((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2;
                let len = len2.sqrt();
                if t * len < -tol || (t - 1.0) * len > tol {
                    continue;
                }
                let t = t.clamp(0.0, 1.0);
                let q = [a[0] + t * d[0], a[1] + t * d[1]];
                if (q[0] - p[0]).hypot(q[1] - p[1]) <= tol {
                    found = Some((w[0], w[1], t, (t * len).min((1.0 - t) * len)));
                    if found.is_some_and(|f| f.3 <= tol) {
                        break;
                    }
                }
            }
            let Some((a, b, t, _)) = found else {
                return Err(ConstraintError::OffEdge {
                    node: s,
                    x: p[0],
                    z: p[1],
                });
            };
            let near = tol
                / (mesh.nodes[a][0] - mesh.nodes[b][0]).hypot(mesh.nodes[a][1] - mesh.nodes[b][1]);
            for c in 0..2 {
                let masters = if t <= near {
                    vec![(2 * a + c, 1.0)]
                } else if t >= 1.0 - near {
                    vec![(2 * b + c, 1.0)]
                } else {
                    vec![(2 * a + c, 1.0 - t), (2 * b + c, t)]
                };
                self.tie(2 * s + c, masters)?;
            }
        }
        Ok(())
    }

    /// Resolves the ties and numbers the free DOFs in DOF order.
    pub fn reduce(&self) -> Result<Reduction, ConstraintError> {
        let n = self.kind.len();
        let mut free_index = vec![usize::MAX; n];
        let mut free_dofs = Vec::new();
        for (d, k) in self.kind.iter().enumerate() {
            if *k == Kind::Free {
                free_index[d] = free_dofs.len();
                free_dofs.push(d);
            }
        }
        let mut offsets = Vec::with_capacity(n + 1);
        let mut entries = Vec::new();
        offsets.push(0);
        let mut acc: Vec<(usize, f64)> = Vec::new();
        for d in 0..n {
            acc.clear();
            self.expand_into(d, 1.0, &free_index, &mut acc, 0, d)?;
            acc.sort_by_key(|e| e.0);
            let start = entries.len();
            for &(i, w) in &acc {
                let len = entries.len();
                match entries.last_mut() {
                    Some((j, v)) if len > start && *j == i => *v += w,
                    _ => entries.push((i, w)),
                }
            }
            offsets.push(entries.len());
        }
        Ok(Reduction {
            offsets,
            entries,
            free_dofs,
        })
    }

    fn expand_into(
        &self,
        d: usize,
        w: f64,
        free_index: &[usize],
        out: &mut Vec<(usize, f64)>,
        depth: usize,
        root: usize,
    ) -> Result<(), ConstraintError> {
        if depth > 32 {
            return Err(ConstraintError::Cycle(root));
        }
        match &self.kind[d] {
            Kind::Free => out.push((free_index[d], w)),
            Kind::Held => {}
            Kind::Tied(m) => {
                for &(md, mw) in m {
                    self.expand_into(md, w * mw, free_index, out, depth + 1, root)?;
                }
            }
        }
        Ok(())
    }
}

/// The map `u = T x` from the free DOFs `x` to all DOFs `u`.
#[derive(Debug, Clone, PartialEq)]
pub struct Reduction {
    offsets: Vec<usize>,
    entries: Vec<(usize, f64)>,
    free_dofs: Vec<usize>,
}

impl Reduction {
    /// DOFs of the full model.
    pub fn n_full(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Free DOFs.
    pub fn n_free(&self) -> usize {
        self.free_dofs.len()
    }

    /// The free DOF that DOF `d` is (None if held or tied).
    pub fn free_index(&self, d: usize) -> Option<usize> {
        let w = self.weights(d);
        (w.len() == 1 && self.free_dofs[w[0].0] == d).then(|| w[0].0)
    }

    /// Row `d` of T: `(free index, weight)`.
    pub fn weights(&self, d: usize) -> &[(usize, f64)] {
        &self.entries[self.offsets[d]..self.offsets[d + 1]]
    }

    /// `Tᵀ A T` of the triplets of A (duplicates are summed by the sparse assembly).
    pub fn reduce_triplets(&self, t: &[(usize, usize, f64)]) -> Vec<(usize, usize, f64)> {
        let mut out = Vec::with_capacity(t.len() + t.len() / 8);
        for &(r, c, v) in t {
            for &(i, wi) in self.weights(r) {
                for &(j, wj) in self.weights(c) {
                    out.push((i, j, wi * wj * v));
                }
            }
        }
        out
    }

    /// `Tᵀ f`.
    pub fn reduce_vector(&self, f: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n_free()];
        for (d, &fd) in f.iter().enumerate() {
            if fd != 0.0 {
                for &(i, w) in self.weights(d) {
                    out[i] += w * fd;
                }
            }
        }
        out
    }

    /// `u = T x` (generic over the scalar so complex responses expand too).
    pub fn expand<T>(&self, x: &[T]) -> Vec<T>
    where
        T: Copy + Default + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
    {
        (0..self.n_full())
            .map(|d| {
                self.weights(d)
                    .iter()
                    .fold(T::default(), |acc, &(i, w)| acc + x[i] * w)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chained_ties_resolve_and_held_masters_drop_out() {
        let mut c = ConstraintSet::new(5);
        c.hold(4).unwrap();
        c.tie(2, vec![(0, 0.5), (3, 0.5)]).unwrap();
        c.tie(3, vec![(1, 1.0), (4, 2.0)]).unwrap();
        let r = c.reduce().unwrap();
        assert_eq!(r.n_free(), 2);
        assert_eq!(r.weights(2), &[(0, 0.5), (1, 0.5)]);
        assert_eq!(r.weights(3), &[(1, 1.0)]);
        assert_eq!(r.free_index(1), Some(1));
        assert_eq!(r.free_index(2), None);
        assert_eq!(r.free_index(4), None, "held");
        let u = r.expand(&[2.0, 4.0]);
        assert_eq!(u, vec![2.0, 4.0, 3.0, 4.0, 0.0]);
        assert_eq!(c.tie(2, vec![(0, 1.0)]), Err(ConstraintError::Twice(2)));
        let mut cyc = ConstraintSet::new(2);
        cyc.tie(0, vec![(1, 1.0)]).unwrap();
        cyc.tie(1, vec![(0, 1.0)]).unwrap();
        assert!(matches!(cyc.reduce(), Err(ConstraintError::Cycle(_))));
    }
}
