//! Modal integration of a reduced linear system `q̈ + C_m q̇ + Ω² q = Φᵀ f` with
//! non-proportional damping (`integration.scheme = "modal"`).
//!
//! The undamped modes diagonalise mass and stiffness but not the damping of discrete pads and
//! ballast, so the system is taken to its state space `ẏ = A y + B f`, `y = [q; q̇]`,
//! `A = [[0, I], [−Ω², −C_m]]`, and diagonalised there: `A = V Λ V⁻¹` with complex modes
//! `η = V⁻¹ y`, each obeying `η̇_j = λ_j η_j + u_j(t)`.
//!
//! Each mode is stepped exactly for an input that is linear over the step (first-order hold):
//! `η(t + h) = e^{λh} η(t) + g₀ u(t) + g₁ u(t + h)` with `g₀ = h (φ₁(z) − φ₂(z))`,
//! `g₁ = h φ₂(z)`, `z = λh`, `φ₁(z) = (eᶻ − 1)/z`, `φ₂(z) = (eᶻ − 1 − z)/z²` ([`FohStep`]).
//! The homogeneous part is exact: an undamped mode keeps its amplitude to round-off at any
//! step, and a constant input reaches its static value `−u/λ` exactly.

use faer::c64;
use faer::linalg::solvers::DenseSolveCore;
use faer::Mat;

/// Failure of the complex modal decomposition.
#[derive(Debug, thiserror::Error)]
pub enum ModalError {
    /// The eigen-decomposition of the state matrix did not converge.
    #[error("the complex modal decomposition did not converge ({0})")]
    Eigen(String),
    /// A mode of the state matrix is defective or singular.
    #[error("the state matrix has a mode with eigenvalue {0} that cannot be stepped (a zero or defective mode); check the support stiffnesses")]
    Singular(String),
}

/// The complex modes of a reduced damped system of `n` real modes.
///
/// A real system's complex modes come in conjugate pairs (and real, overdamped ones); with real
/// inputs the partner of a mode is its conjugate, so only one of each pair is kept (Im λ > 0)
/// and its output rows carry a factor 2: `q = Re(V_q η)` over the kept modes.
#[derive(Debug, Clone)]
pub struct ComplexModes {
    /// Eigenvalues λ_j of the kept complex modes [1/s].
    pub lambda: Vec<c64>,
    /// The displacement part of each kept mode (n × kept), the pair factor 2 included.
    pub v_q: Mat<c64>,
    /// The velocity part (n × kept), the pair factor included: `q̇ = Re(V_v η)`.
    pub v_v: Mat<c64>,
    /// `V⁻¹[:, n..]` (kept × n): the input of each mode for a modal force `p`, `u = W p`.
    pub w: Mat<c64>,
    /// `V⁻¹[:, ..n]` (kept × n): the modes of an initial displacement `q₀`, `η = W_q q₀`.
    pub w_q: Mat<c64>,
}

impl ComplexModes {
    /// Number of complex modes kept.
    pub fn len(&self) -> usize {
        self.lambda.len()
    }

    /// Whether there are no modes.
    pub fn is_empty(&self) -> bool {
        self.lambda.is_empty()
    }
}

/// Diagonalises the state matrix of `q̈ + C_m q̇ + diag(ω²) q = p` for the undamped squared frequencies `omega2`
/// (n) and the modal damping matrix `c_m` (n × n, not necessarily diagonal).
pub fn complex_modes(omega2: &[f64], c_m: &Mat<f64>) -> Result<ComplexModes, ModalError> {
    let n = omega2.len();
    // The state s = [Ω q; q̇]: ṡ = [[0, Ω], [−Ω, −C_m]] s + [0; p]. The undamped part is then
    // skew-symmetric (normal), so light damping leaves the eigenvectors well conditioned.
    let omega: Vec<f64> = omega2.iter().map(|w2| w2.sqrt()).collect();
    let a = Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            if j == i + n {
                omega[i]
            } else {
                0.0
            }
        } else if j < n {
            if j == i - n {
                -omega[j]
            } else {
                0.0
            }
        } else {
            -c_m[(i - n, j - n)]
        }
    });
    let evd = a.eigen().map_err(|e| ModalError::Eigen(format!("{e:?}")))?;
    let lambda: Vec<c64> = (0..2 * n).map(|j| evd.S()[j]).collect();
    if let Some(l) = lambda
        .iter()
        .find(|l| l.norm().is_nan() || l.norm() <= 0.0 || !l.re.is_finite())
    {
        return Err(ModalError::Singular(format!("{l}")));
    }
    let v = evd.U().to_owned();
    let v_inv = v.partial_piv_lu().inverse();
    if v_inv
        .col_iter()
        .any(|c| c.iter().any(|x| !x.re.is_finite() || !x.im.is_finite()))
    {
        return Err(ModalError::Singular(
            "(eigenvectors not independent)".into(),
        ));
    }
    // One of each conjugate pair (weight 2) and every real mode (weight 1).
    let upper = lambda.iter().filter(|l| l.im > 0.0).count();
    let lower = lambda.iter().filter(|l| l.im < 0.0).count();
    let keep: Vec<(usize, f64)> = if upper == lower {
        (0..2 * n)
            .filter_map(|j| match lambda[j].im {
                im if im > 0.0 => Some((j, 2.0)),
                0.0 => Some((j, 1.0)),
                _ => None,
            })
            .collect()
    } else {
        (0..2 * n).map(|j| (j, 1.0)).collect()
    };
    let m = keep.len();
    Ok(ComplexModes {
        lambda: keep.iter().map(|&(j, _)| lambda[j]).collect(),
        v_q: Mat::from_fn(n, m, |i, k| v[(i, keep[k].0)] * (keep[k].1 / omega[i])),
        v_v: Mat::from_fn(n, m, |i, k| v[(n + i, keep[k].0)] * keep[k].1),
        w: Mat::from_fn(m, n, |k, i| v_inv[(keep[k].0, n + i)]),
        w_q: Mat::from_fn(m, n, |k, i| v_inv[(keep[k].0, i)] * omega[i]),
    })
}

/// `φ₁(z) = (eᶻ − 1)/z` and `φ₂(z) = (eᶻ − 1 − z)/z²`, by their series near 0 (no
/// cancellation) and directly elsewhere.
pub fn phi12(z: c64) -> (c64, c64) {
    if z.norm() < 0.5 {
        // Σ zᵏ/(k+1)! and Σ zᵏ/(k+2)!; 0.5²²/23! < 1e-28.
        let (mut p1, mut p2) = (c64::new(0.0, 0.0), c64::new(0.0, 0.0));
        let mut t = c64::new(1.0, 0.0); // zᵏ/(k+1)!
        for k in 0..22 {
            let d = k as f64 + 2.0;
            p1 += t;
            p2 += t * (1.0 / d);
            t = t * z * (1.0 / d);
        }
        (p1, p2)
    } else {
        let e = z.exp();
        let one = c64::new(1.0, 0.0);
        let p1 = (e - one) / z;
        let p2 = (e - one - z) / (z * z);
        (p1, p2)
    }
}

/// The exact first-order-hold step of complex modes over `h`: `η ← E η + g₀ u₀ + g₁ u₁`,
/// stored as separate real and imaginary arrays for the hot loop.
#[derive(Debug, Clone)]
pub struct FohStep {
    /// Step h [s].
    pub h: f64,
    /// e^{λh}, real and imaginary parts.
    pub e: (Vec<f64>, Vec<f64>),
    /// g₀ (the weight of the input at the step's start).
    pub g0: (Vec<f64>, Vec<f64>),
    /// g₁ (the weight of the input at the step's end).
    pub g1: (Vec<f64>, Vec<f64>),
}

impl FohStep {
    /// The step coefficients of modes `lambda` over `h` [s].
    pub fn new(lambda: &[c64], h: f64) -> Self {
        let n = lambda.len();
        let mut s = Self {
            h,
            e: (vec![0.0; n], vec![0.0; n]),
            g0: (vec![0.0; n], vec![0.0; n]),
            g1: (vec![0.0; n], vec![0.0; n]),
        };
        for (j, &l) in lambda.iter().enumerate() {
            let z = l * h;
            let e = z.exp();
            let (p1, p2) = phi12(z);
            let g1 = p2 * h;
            let g0 = (p1 - p2) * h;
            s.e.0[j] = e.re;
            s.e.1[j] = e.im;
            s.g0.0[j] = g0.re;
            s.g0.1[j] = g0.im;
            s.g1.0[j] = g1.re;
            s.g1.1[j] = g1.im;
        }
        s
    }

    /// `η ← E η + g₀ u₀` (the part of a step known at its start), in place.
    #[inline]
    pub fn propagate(&self, re: &mut [f64], im: &mut [f64], u_re: &[f64], u_im: &[f64]) {
        // Every slice cut to the modes' count, so that the loop runs without bounds checks
        // and vectorises.
        let n = re.len();
        let (im, u_re, u_im) = (&mut im[..n], &u_re[..n], &u_im[..n]);
        let (er, ei) = (&self.e.0[..n], &self.e.1[..n]);
        let (gr, gi) = (&self.g0.0[..n], &self.g0.1[..n]);
        for j in 0..n {
            let (a, b) = (re[j], im[j]);
            let (ur, ui) = (u_re[j], u_im[j]);
            re[j] = er[j] * a - ei[j] * b + gr[j] * ur - gi[j] * ui;
            im[j] = er[j] * b + ei[j] * a + gr[j] * ui + gi[j] * ur;
        }
    }

    /// `η ← η + g₁ u₁` (the end-of-step input, once it is known), in place.
    #[inline]
    pub fn add_end_input(&self, re: &mut [f64], im: &mut [f64], u_re: &[f64], u_im: &[f64]) {
        let n = re.len();
        let (im, u_re, u_im) = (&mut im[..n], &u_re[..n], &u_im[..n]);
        let (gr, gi) = (&self.g1.0[..n], &self.g1.1[..n]);
        for j in 0..n {
            let (ur, ui) = (u_re[j], u_im[j]);
            re[j] += gr[j] * ur - gi[j] * ui;
            im[j] += gr[j] * ui + gi[j] * ur;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi_series_and_direct_agree_at_the_switch() {
        for z in [
            c64::new(0.49, 0.1),
            c64::new(-0.2, 0.45),
            c64::new(0.0, 0.499),
        ] {
            let (a1, a2) = phi12(z);
            let e = z.exp();
            let one = c64::new(1.0, 0.0);
            let b1 = (e - one) / z;
            let b2 = (e - one - z) / (z * z);
            assert!((a1 - b1).norm() < 1e-14, "{a1} {b1}");
            assert!((a2 - b2).norm() < 1e-13, "{a2} {b2}");
        }
        let (p1, p2) = phi12(c64::new(0.0, 0.0));
        assert_eq!((p1.re, p2.re), (1.0, 0.5));
    }

    /// One undamped oscillator: free vibration keeps its energy to round-off over 10⁵ steps at
    /// ωh = 1 (far past any explicit limit), and a constant force settles at F/ω² exactly.
    #[test]
    fn undamped_mode_conserves_energy_and_statics() {
        let w2 = 4.0e6; // ω = 2000 rad/s
        let c = Mat::<f64>::zeros(1, 1);
        let m = complex_modes(&[w2], &c).unwrap();
        let h = 1.0 / 2000.0;
        let s = FohStep::new(&m.lambda, h);
        // y0 = [q = 1e-3, v = 0] → η0 = W_q q0 (one mode of the conjugate pair).
        assert_eq!(m.len(), 1);
        let (mut re, mut im) = (vec![m.w_q[(0, 0)].re * 1e-3], vec![m.w_q[(0, 0)].im * 1e-3]);
        let energy = |re: &[f64], im: &[f64]| {
            let (mut q, mut v) = (0.0, 0.0);
            for j in 0..re.len() {
                let eta = c64::new(re[j], im[j]);
                q += (m.v_q[(0, j)] * eta).re;
                v += (m.v_v[(0, j)] * eta).re;
            }
            0.5 * v * v + 0.5 * w2 * q * q
        };
        let e0 = energy(&re, &im);
        let zero = vec![0.0; 1];
        for _ in 0..100_000 {
            s.propagate(&mut re, &mut im, &zero, &zero);
        }
        let e1 = energy(&re, &im);
        assert!((e1 - e0).abs() <= 1e-11 * e0, "{e0} → {e1}");
        // Constant modal force p = 1 from rest: the FOH step's fixed point is the static value.
        let (mut re, mut im) = (vec![0.0; 1], vec![0.0; 1]);
        let (ur, ui) = (vec![m.w[(0, 0)].re], vec![m.w[(0, 0)].im]);
        // Start at the fixed point −u/λ and check that one step keeps it there.
        for j in 0..1 {
            let e = -m.w[(j, 0)] / m.lambda[j];
            re[j] = e.re;
            im[j] = e.im;
        }
        s.propagate(&mut re, &mut im, &ur, &ui);
        s.add_end_input(&mut re, &mut im, &ur, &ui);
        let q = (m.v_q[(0, 0)] * c64::new(re[0], im[0])).re;
        assert!((q - 1.0 / w2).abs() < 1e-12 / w2, "{q}");
    }
}
