//! Harmonic response of the plane track: `(K + iωC − ω²M) u = f` on the free DOFs, solved
//! directly at each frequency by faer's sparse LU (complex, supernodal: twice as fast here as
//! faer's automatic choice), with one symbolic factorisation (fill-reducing ordering,
//! elimination structure) shared by all frequencies and threads, and the numeric factors and
//! scratch reused from one frequency to the next.
//! Exact for the linear model: no modal truncation, non-proportional damping (pads, ballast)
//! included as is.

use std::any::Any;

use faer::c64;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuSymbolicParams, NumericLu, SymbolicLu};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat, Triplet};
use faer::{Conj, Par};
use rustfft::num_complex::Complex64 as C;

use super::track::{PlaneError, PlaneTrack, ReducedSystem};
use crate::track::harmonic::{HarmonicSolve, HarmonicTrack, WheelCoupling};
use crate::track::TrackError;

/// K, M and C on one sparsity pattern, with the symbolic LU of that pattern.
pub struct HarmonicOperator {
    pattern: SymbolicSparseColMat<usize>,
    k: Vec<f64>,
    m: Vec<f64>,
    c: Vec<f64>,
    diagonal: Vec<usize>,
    symbolic: SymbolicLu<usize>,
}

fn merge(n: usize, sets: [&[(usize, usize, f64)]; 3]) -> Result<HarmonicOperator, PlaneError> {
    let mut all: Vec<(usize, usize, u8, f64)> = Vec::new();
    for (s, t) in sets.iter().enumerate() {
        all.extend(t.iter().map(|&(r, c, v)| (r, c, s as u8, v)));
    }
    for i in 0..n {
        all.push((i, i, 0, 0.0));
    }
    all.sort_unstable_by_key(|a| (a.1, a.0));
    let mut triplets: Vec<Triplet<usize, usize, f64>> = Vec::new();
    let mut vals = [Vec::new(), Vec::new(), Vec::new()];
    for (r, c, s, v) in all {
        if triplets.last().is_none_or(|t| t.row != r || t.col != c) {
            triplets.push(Triplet::new(r, c, 0.0));
            for v in &mut vals {
                v.push(0.0);
            }
        }
        let last = vals[s as usize].len() - 1;
        vals[s as usize][last] += v;
    }
    let mat = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets)
        .map_err(|e| PlaneError::Solve(format!("sparse pattern: {e:?}")))?;
    // try_new_from_triplets keeps column-major sorted order for sorted, unique input.
    let pattern = mat
        .symbolic()
        .to_owned()
        .map_err(|e| PlaneError::Solve(format!("{e:?}")))?;
    let (cp, ri) = (pattern.col_ptr(), pattern.row_idx());
    let mut diagonal = vec![usize::MAX; n];
    for j in 0..n {
        for (p, &i) in ri.iter().enumerate().take(cp[j + 1]).skip(cp[j]) {
            if i == j {
                diagonal[j] = p;
            }
        }
    }
    debug_assert!(diagonal.iter().all(|&d| d != usize::MAX));
    let symbolic = factorize_symbolic_lu(
        pattern.as_ref(),
        LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        },
    )
    .map_err(|e| PlaneError::Solve(format!("symbolic LU: {e:?}")))?;
    let [k, m, c] = vals;
    Ok(HarmonicOperator {
        pattern,
        k,
        m,
        c,
        diagonal,
        symbolic,
    })
}

impl HarmonicOperator {
    /// The operator of a reduced plane system.
    pub fn new(sys: &ReducedSystem) -> Result<Self, PlaneError> {
        merge(
            sys.reduction.n_free(),
            [&sys.stiffness, &sys.mass, &sys.damping],
        )
    }

    /// Order of the system.
    pub fn n(&self) -> usize {
        self.diagonal.len()
    }

    /// Stored entries.
    pub fn nnz(&self) -> usize {
        self.k.len()
    }
}

/// Scratch of one thread: the complex values, the numeric factors, the right-hand side.
pub struct HarmonicSolver<'a> {
    op: &'a HarmonicOperator,
    values: Vec<c64>,
    numeric: NumericLu<usize, c64>,
    scratch: MemBuffer,
    rhs: faer::Mat<c64>,
}

impl<'a> HarmonicSolver<'a> {
    /// Solver over `op`.
    pub fn new(op: &'a HarmonicOperator) -> Self {
        let req = op
            .symbolic
            .factorize_numeric_lu_scratch::<c64>(Par::Seq, Default::default())
            .or(op.symbolic.solve_in_place_scratch::<c64>(1, Par::Seq));
        Self {
            op,
            values: vec![c64::new(0.0, 0.0); op.nnz()],
            numeric: NumericLu::new(),
            scratch: MemBuffer::new(req),
            rhs: faer::Mat::zeros(op.n(), 1),
        }
    }

    /// Solves for the unit force `load` (free DOF, weight) at ω [rad/s] with the dynamic
    /// stiffness `attached` [N/m] on the load DOFs; returns the response of all free DOFs.
    pub fn solve(
        &mut self,
        omega: f64,
        load: &[(usize, f64)],
        attached: C,
    ) -> Result<&[c64], PlaneError> {
        let op = self.op;
        let w2 = omega * omega;
        for (i, v) in self.values.iter_mut().enumerate() {
            *v = c64::new(op.k[i] - w2 * op.m[i], omega * op.c[i]);
        }
        for &(d, w) in load {
            let p = op.diagonal[d];
            self.values[p] += c64::new(attached.re * w * w, attached.im * w * w);
        }
        let a = SparseColMatRef::new(op.pattern.as_ref(), &self.values);
        let lu = op
            .symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                a,
                Par::Seq,
                MemStack::new(&mut self.scratch),
                Default::default(),
            )
            .map_err(|e| PlaneError::Solve(format!("LU at {omega} rad/s: {e:?}")))?;
        self.rhs.fill(c64::new(0.0, 0.0));
        for &(d, w) in load {
            self.rhs[(d, 0)] = c64::new(w, 0.0);
        }
        lu.solve_in_place_with_conj(
            Conj::No,
            self.rhs.as_mut(),
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
        Ok(self.solution())
    }

    /// The response of all free DOFs of the last [`solve`](Self::solve).
    pub fn solution(&self) -> &[c64] {
        self.rhs
            .col(0)
            .try_as_col_major()
            .expect("contiguous")
            .as_slice()
    }
}

impl HarmonicSolve for HarmonicSolver<'_> {
    fn solve(&mut self, omega: f64, load: &[(usize, f64)], attached: C) -> Result<(), TrackError> {
        HarmonicSolver::solve(self, omega, load, attached)?;
        Ok(())
    }

    fn displacement(&self, weights: &[(usize, f64)]) -> C {
        PlaneHarmonic::displacement(self.solution(), weights)
    }
}

/// The plane track prepared for harmonic solves.
pub struct PlaneHarmonic {
    /// The track.
    pub track: PlaneTrack,
    /// Its reduced operators.
    pub system: ReducedSystem,
    /// K, M, C on one pattern with the symbolic LU.
    pub operator: HarmonicOperator,
}

impl PlaneHarmonic {
    /// Builds, assembles and analyses the track of a validated `cfg`.
    pub fn new(track: PlaneTrack) -> Result<Self, PlaneError> {
        let system = track.assemble()?;
        let operator = HarmonicOperator::new(&system)?;
        Ok(Self {
            track,
            system,
            operator,
        })
    }

    /// The free vertical DOF of the running-surface node nearest `x` [m], as load weights.
    pub fn surface_load(&self, x: f64) -> Result<Vec<(usize, f64)>, PlaneError> {
        let n = self.track.surface_node_near(x);
        let w = self.system.reduction.weights(2 * n + 1);
        if w.is_empty() {
            return Err(PlaneError::Solve(format!(
                "the running-surface node at x = {} m is held",
                self.track.mesh.nodes[n][0]
            )));
        }
        Ok(w.to_vec())
    }

    /// Displacement seen through `weights` (free DOF, weight) of a solution `x`.
    pub fn displacement(x: &[c64], weights: &[(usize, f64)]) -> C {
        weights.iter().fold(C::new(0.0, 0.0), |acc, &(i, w)| {
            acc + C::new(x[i].re * w, x[i].im * w)
        })
    }

    /// The nodal displacements (all DOFs) of a solution of the free DOFs.
    pub fn expand(&self, x: &[c64]) -> Vec<C> {
        let xs: Vec<C> = x.iter().map(|v| C::new(v.re, v.im)).collect();
        self.system.reduction.expand(&xs)
    }
}

/// The plane track in the frequency domain: the load point snapped to the running surface, the
/// track alone in every solve and the wheel by the Sherman–Morrison scaling.
impl HarmonicTrack for PlaneHarmonic {
    fn load_point(&self, x: f64) -> f64 {
        self.track.mesh.nodes[self.track.surface_node_near(x)][0]
    }

    fn weights(&self, x: f64) -> Result<Vec<(usize, f64)>, TrackError> {
        Ok(self.surface_load(x)?)
    }

    fn solver(&self) -> Box<dyn HarmonicSolve + '_> {
        Box::new(HarmonicSolver::new(&self.operator))
    }

    fn nodes(&self) -> usize {
        self.track.mesh.nodes.len()
    }

    fn wheel_coupling(&self) -> WheelCoupling {
        WheelCoupling::RankOne
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}
