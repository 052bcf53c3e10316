//! Banded Cholesky factorisation `A = L Lᵀ` of a symmetric positive-definite matrix, factorised
//! once and solved many times for blocks of right-hand sides (the implicit schemes' step
//! matrix).
//!
//! The matrix comes as `(row, col, value)` triplets (duplicates add up) with an ordering of its
//! DOFs that makes it banded (the beam track's node-by-node order has half-bandwidth 4). A
//! solve is allocation-free: the right-hand sides are a row-major block, `n × k` in the
//! ordering's rows, so that the inner loops run over the `k` columns of one row.

/// Failure while factorising a banded matrix.
#[derive(Debug, thiserror::Error)]
pub enum BandedError {
    /// A triplet names a DOF outside the matrix or the ordering is not a permutation.
    #[error("banded matrix: {0}")]
    Structure(String),
    /// A pivot was not positive: the matrix is not positive definite.
    #[error("the step matrix is not positive definite (pivot {pivot:e} at row {row}); check the stiffness, damping and mass parameters")]
    NotPositiveDefinite {
        /// Row (in the ordering) of the failing pivot.
        row: usize,
        /// The pivot's value.
        pivot: f64,
    },
}

/// A banded Cholesky factor in the rows of an ordering.
#[derive(Debug, Clone)]
pub struct BandedCholesky {
    n: usize,
    /// Half-bandwidth.
    b: usize,
    /// Row i holds `L[i][i−b ..= i]` at `l[i·(b+1) ..]`, the diagonal last.
    l: Vec<f64>,
    /// `1 / L[i][i]`.
    inv_diag: Vec<f64>,
    /// Row i holds `L[i][i−b .. i] / L[i][i]` at `lf[i·b ..]` (the forward sweep's
    /// coefficients).
    lf: Vec<f64>,
    /// Row i holds `L[i+1 ..= i+b][i] / L[i][i]` (the column below the diagonal, for the
    /// backward sweep) at `ltf[i·b ..]`, zero past the last row.
    ltf: Vec<f64>,
    /// DOF → row of the ordering.
    row_of: Vec<usize>,
}

impl BandedCholesky {
    /// Factorises the `n × n` matrix of `triplets`, with DOF `d` at row `row_of[d]`.
    pub fn factor(
        n: usize,
        triplets: &[(usize, usize, f64)],
        row_of: &[usize],
    ) -> Result<Self, BandedError> {
        if row_of.len() != n {
            return Err(BandedError::Structure(format!(
                "the ordering has {} rows for {n} DOFs",
                row_of.len()
            )));
        }
        let mut seen = vec![false; n];
        for &r in row_of {
            if r >= n || std::mem::replace(&mut seen[r], true) {
                return Err(BandedError::Structure(
                    "the ordering is not a permutation".into(),
                ));
            }
        }
        let mut b = 0;
        for &(i, j, _) in triplets {
            if i >= n || j >= n {
                return Err(BandedError::Structure(format!(
                    "entry ({i}, {j}) outside the {n} × {n} matrix"
                )));
            }
            b = b.max(row_of[i].abs_diff(row_of[j]));
        }
        let w = b + 1;
        let mut l = vec![0.0; n * w];
        // The lower band of A: A[i][j] (j ≤ i) at l[i·w + j + b − i].
        for &(i, j, v) in triplets {
            let (ri, rj) = (row_of[i], row_of[j]);
            if rj <= ri {
                l[ri * w + rj + b - ri] += v;
            }
        }
        let mut inv_diag = vec![0.0; n];
        for i in 0..n {
            let j0 = i.saturating_sub(b);
            for j in j0..=i {
                // s = A[i][j] − Σ_k L[i][k] L[j][k], k from max(i, j) − b to j − 1.
                let mut s = l[i * w + j + b - i];
                for k in j0.max(j.saturating_sub(b))..j {
                    s -= l[i * w + k + b - i] * l[j * w + k + b - j];
                }
                if j == i {
                    if !(s > 0.0 && s.is_finite()) {
                        return Err(BandedError::NotPositiveDefinite { row: i, pivot: s });
                    }
                    let d = s.sqrt();
                    l[i * w + b] = d;
                    inv_diag[i] = 1.0 / d;
                } else {
                    l[i * w + j + b - i] = s * inv_diag[j];
                }
            }
        }
        let mut lf = vec![0.0; n * b];
        let mut ltf = vec![0.0; n * b];
        for i in 0..n {
            for j in i.saturating_sub(b)..i {
                lf[i * b + j + b - i] = l[i * w + j + b - i] * inv_diag[i];
            }
            for j in i + 1..(i + b + 1).min(n) {
                ltf[i * b + (j - i - 1)] = l[j * w + i + b - j] * inv_diag[i];
            }
        }
        Ok(Self {
            n,
            b,
            l,
            inv_diag,
            lf,
            ltf,
            row_of: row_of.to_vec(),
        })
    }

    /// Matrix size.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Half-bandwidth.
    pub fn half_bandwidth(&self) -> usize {
        self.b
    }

    /// The row of DOF `d` in the ordering (the layout of [`solve_block`](Self::solve_block)).
    #[inline]
    pub fn row_of(&self, d: usize) -> usize {
        self.row_of[d]
    }

    /// Solves `A x = y` in place for one right-hand side `x` in the ordering's rows.
    ///
    /// The sweeps are latency-bound (each row waits for the last): the rows' coefficients are
    /// pre-divided by their diagonals, so that the chain from one row to the next is one
    /// multiplication and one subtraction, and the nearest row is subtracted last.
    pub fn solve(&self, x: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        debug_assert_eq!(x.len(), n);
        // L y = x: y_i = x_i / L_ii − Σ_j (L_ij / L_ii) y_j.
        for i in 0..b.min(n) {
            let mut s = x[i] * self.inv_diag[i];
            for j in 0..i {
                s -= self.lf[i * b + j + b - i] * x[j];
            }
            x[i] = s;
        }
        for i in b..n {
            let li = &self.lf[i * b..(i + 1) * b];
            let xs = &x[i - b..i];
            let mut s = x[i] * self.inv_diag[i];
            for (c, y) in li.iter().zip(xs) {
                s -= c * y;
            }
            x[i] = s;
        }
        // Lᵀ x = y, the nearest row last as well.
        for i in (0..n).rev() {
            let reach = b.min(n - 1 - i);
            let ci = &self.ltf[i * b..i * b + reach];
            let xs = &x[i + 1..i + 1 + reach];
            let mut s = x[i] * self.inv_diag[i];
            for (c, y) in ci.iter().zip(xs).rev() {
                s -= c * y;
            }
            x[i] = s;
        }
    }

    /// Solves `A X = B` in place for the row-major `n × k` block `x` of right-hand sides in the
    /// ordering's rows (row `row_of(d)` holds DOF d's `k` values).
    pub fn solve_block(&self, x: &mut [f64], k: usize) {
        let (n, b, w) = (self.n, self.b, self.b + 1);
        debug_assert_eq!(x.len(), n * k);
        // L y = x.
        for i in 0..n {
            let j0 = i.saturating_sub(b);
            let (done, rest) = x.split_at_mut(i * k);
            let xi = &mut rest[..k];
            let li = &self.l[i * w..(i + 1) * w];
            for j in j0..i {
                let c = li[j + b - i];
                let xj = &done[j * k..(j + 1) * k];
                for (a, &y) in xi.iter_mut().zip(xj) {
                    *a -= c * y;
                }
            }
            let d = self.inv_diag[i];
            for a in xi.iter_mut() {
                *a *= d;
            }
        }
        // Lᵀ x = y.
        for i in (0..n).rev() {
            let j1 = (i + b).min(n - 1);
            let (head, tail) = x.split_at_mut((i + 1) * k);
            let xi = &mut head[i * k..];
            for j in i + 1..=j1 {
                let c = self.l[j * w + i + b - j];
                let xj = &tail[(j - i - 1) * k..(j - i) * k];
                for (a, &y) in xi.iter_mut().zip(xj) {
                    *a -= c * y;
                }
            }
            let d = self.inv_diag[i];
            for a in xi.iter_mut() {
                *a *= d;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric positive-definite pentadiagonal matrix in a shuffled ordering, solved
    /// against the dense product.
    #[test]
    fn solves_a_shuffled_banded_system() {
        let n = 40;
        let mut t = Vec::new();
        for i in 0..n {
            t.push((i, i, 6.0 + (i % 3) as f64));
            if i + 1 < n {
                t.push((i, i + 1, -1.5));
                t.push((i + 1, i, -1.5));
            }
            if i + 2 < n {
                t.push((i, i + 2, 0.5));
                t.push((i + 2, i, 0.5));
            }
        }
        // Natural order of rows, but DOFs numbered backwards (a permutation with the same band).
        let row_of: Vec<usize> = (0..n).map(|d| n - 1 - d).collect();
        let f = BandedCholesky::factor(n, &t, &row_of).unwrap();
        assert_eq!(f.half_bandwidth(), 2);
        let k = 3;
        let xs: Vec<Vec<f64>> = (0..k)
            .map(|c| {
                (0..n)
                    .map(|i| ((i * 7 + c * 3) % 11) as f64 - 5.0)
                    .collect()
            })
            .collect();
        let mut block = vec![0.0; n * k];
        for (c, xc) in xs.iter().enumerate() {
            // B = A x.
            let mut bx = vec![0.0; n];
            for &(i, j, v) in &t {
                bx[i] += v * xc[j];
            }
            for d in 0..n {
                block[f.row_of(d) * k + c] = bx[d];
            }
        }
        let single: Vec<Vec<f64>> = (0..k)
            .map(|c| {
                let mut x: Vec<f64> = (0..n).map(|r| block[r * k + c]).collect();
                f.solve(&mut x);
                x
            })
            .collect();
        f.solve_block(&mut block, k);
        for (c, xc) in xs.iter().enumerate() {
            for d in 0..n {
                assert!((block[f.row_of(d) * k + c] - xc[d]).abs() < 1e-12);
                assert!((single[c][f.row_of(d)] - xc[d]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn refuses_an_indefinite_matrix_and_a_bad_ordering() {
        let t = vec![(0, 0, 1.0), (0, 1, 2.0), (1, 0, 2.0), (1, 1, 1.0)];
        assert!(matches!(
            BandedCholesky::factor(2, &t, &[0, 1]),
            Err(BandedError::NotPositiveDefinite { row: 1, .. })
        ));
        assert!(BandedCholesky::factor(2, &t, &[0, 0]).is_err());
        assert!(BandedCholesky::factor(2, &[(0, 2, 1.0)], &[0, 1]).is_err());
    }
}
