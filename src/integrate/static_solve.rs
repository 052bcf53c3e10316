//! Sparse symmetric positive-definite solve (faer sparse Cholesky) for static equilibria.

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::Side;

/// Failure while assembling or solving the static equilibrium.
#[derive(Debug, thiserror::Error)]
pub enum StaticSolveError {
    /// The sparse matrix could not be built.
    #[error("cannot assemble the track stiffness matrix: {0}")]
    Assembly(String),
    /// Cholesky factorisation failed (the matrix is not positive definite: a support is missing
    /// or a stiffness is zero).
    #[error("the track stiffness matrix is not positive definite ({0}); the stiffnesses that set it are track.rail.youngs_modulus, shear_modulus and second_moment, track.support.pad_stiffness and ballast_stiffness (the plane track: its moduli and pad height); check that their ratios are physical")]
    Factorisation(String),
    /// The vehicle's stiffness with its wheels held is singular.
    #[error("the vehicle's static equilibrium cannot be solved ({0}); check vehicle.primary_stiffness, vehicle.bogie.secondary_stiffness and vehicle.bogie.frame_youngs_modulus and their ratios")]
    Vehicle(String),
}

/// The sparse matrix of `(row, col, value)` triplets (duplicates add up, summed here so the
/// matrix is well defined whatever faer's policy).
pub fn sparse_from_triplets(
    n: usize,
    triplets: &[(usize, usize, f64)],
) -> Result<SparseColMat<usize, f64>, StaticSolveError> {
    let mut t: Vec<(usize, usize, f64)> = triplets.to_vec();
    t.sort_unstable_by_key(|a| (a.1, a.0));
    let mut merged: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(t.len());
    for (r, c, v) in t {
        match merged.last_mut() {
            Some(last) if last.row == r && last.col == c => last.val += v,
            _ => merged.push(Triplet::new(r, c, v)),
        }
    }
    SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &merged)
        .map_err(|e| StaticSolveError::Assembly(format!("{e:?}")))
}

/// Solves `K x = f` for a symmetric positive-definite `K` given as `(row, col, value)` triplets
/// (duplicates add up).
pub fn solve_spd(
    n: usize,
    triplets: &[(usize, usize, f64)],
    f: &[f64],
) -> Result<Vec<f64>, StaticSolveError> {
    let k = sparse_from_triplets(n, triplets)?;
    let llt = k
        .sp_cholesky(Side::Lower)
        .map_err(|e| StaticSolveError::Factorisation(format!("{e:?}")))?;
    let mut rhs = faer::Mat::<f64>::from_fn(n, 1, |i, _| f[i]);
    llt.solve_in_place(rhs.as_mut());
    Ok((0..n).map(|i| rhs[(i, 0)]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_spring_chain() {
        // Three unit springs in series from ground, unit load at the end: x = (1, 2, 3).
        let t = vec![
            (0, 0, 2.0),
            (0, 1, -1.0),
            (1, 0, -1.0),
            (1, 1, 1.0),
            (1, 1, 1.0),
            (1, 2, -1.0),
            (2, 1, -1.0),
            (2, 2, 1.0),
        ];
        let x = solve_spd(3, &t, &[0.0, 0.0, 1.0]).unwrap();
        for (a, b) in x.iter().zip([1.0, 2.0, 3.0]) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
