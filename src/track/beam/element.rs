//! Two-node Timoshenko beam element (linear interpolation of deflection and rotation, one-point
//! shear integration), the element of the rail.
//!
//! DOFs per node: deflection `w` [m] (z up) and cross-section rotation `θ` [rad]. The strains
//! are the curvature `θ'` and the shear strain `γ = w' − θ`. With linear shape functions and the
//! shear evaluated at the element centre the element is free of shear locking and tends to the
//! Euler–Bernoulli beam as `κGA → ∞`.

use nalgebra::{Matrix4, Vector4};

/// Section and material of a Timoshenko element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimoshenkoSection {
    /// Bending stiffness E·I [N·m²].
    pub ei: f64,
    /// Shear stiffness κ·G·A [N].
    pub kga: f64,
    /// Mass per length ρ·A [kg/m].
    pub rho_a: f64,
    /// Rotary inertia per length ρ·I [kg·m].
    pub rho_i: f64,
}

impl TimoshenkoSection {
    /// Element stiffness matrix for the DOF order `(w₁, θ₁, w₂, θ₂)` and length `l` [m].
    #[allow(non_snake_case)]
    pub fn stiffness(&self, l: f64) -> Matrix4<f64> {
        let mut K = Matrix4::zeros();
        // Bending: EI/l · [θ₁ θ₂] [[1, −1], [−1, 1]].
        let b = self.ei / l;
        K[(1, 1)] += b;
        K[(3, 3)] += b;
        K[(1, 3)] -= b;
        K[(3, 1)] -= b;
        // Shear at the centre: γ = B·u with B = [−1/l, −1/2, 1/l, −1/2]; K_s = κGA·l·BᵀB.
        let B = Vector4::new(-1.0 / l, -0.5, 1.0 / l, -0.5);
        K += B * B.transpose() * (self.kga * l);
        K
    }

    /// Lumped element mass: half the translational mass ρAl and half the rotary inertia ρIl at
    /// each node, DOF order `(w₁, θ₁, w₂, θ₂)`.
    pub fn lumped_mass(&self, l: f64) -> Vector4<f64> {
        let m = 0.5 * self.rho_a * l;
        let j = 0.5 * self.rho_i * l;
        Vector4::new(m, j, m, j)
    }

    /// Largest eigenvalue of `M_e⁻¹K_e` [1/s²]. By the element eigenvalue theorem it bounds the
    /// largest eigenvalue of the assembled beam (without supports).
    ///
    /// The modes split into the antisymmetric rotation mode (`θ₁ = −θ₂`, pure bending,
    /// λ = 4E/(ρl²)) and a symmetric pair whose non-zero eigenvalue is the trace
    /// `4κG/(ρl²) + κGA/(ρI)`.
    pub fn max_eigenvalue(&self, l: f64) -> f64 {
        let bending = 4.0 * self.ei / (self.rho_i * l * l);
        let shear = 4.0 * self.kga / (self.rho_a * l * l) + self.kga / self.rho_i;
        bending.max(shear)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uic60(kappa: f64) -> TimoshenkoSection {
        let (e, g, rho, a, i) = (2.1e11, 8.0769e10, 7850.0, 7.823e-3, 3.155e-5);
        TimoshenkoSection {
            ei: e * i,
            kga: kappa * g * a,
            rho_a: rho * a,
            rho_i: rho * i,
        }
    }

    #[test]
    fn stiffness_is_symmetric_and_positive_semidefinite() {
        let k = uic60(0.4).stiffness(4.375e-3);
        assert!((k - k.transpose()).norm() <= 1e-12 * k.norm());
        let eig = k.symmetric_eigen().eigenvalues;
        let max = eig.max();
        for &e in eig.iter() {
            assert!(e >= -1e-9 * max, "negative eigenvalue {e}");
        }
    }

    #[test]
    fn rigid_body_modes_carry_no_energy() {
        let l = 0.05;
        let k = uic60(0.4).stiffness(l);
        let scale = k.norm();
        // Translation: w = 1, θ = 0.
        let t = Vector4::new(1.0, 0.0, 1.0, 0.0);
        // Rotation about the first node: w = x·φ, θ = φ (γ = w' − θ = 0, κ = 0).
        let r = Vector4::new(0.0, 1.0, l, 1.0);
        assert!((k * t).norm() <= 1e-12 * scale);
        assert!((k * r).norm() <= 1e-12 * scale * l.max(1.0));
        // Exactly two zero eigenvalues: bending and shear are both stiff.
        let eig = k.symmetric_eigen().eigenvalues;
        let zeros = eig.iter().filter(|e| e.abs() <= 1e-9 * scale).count();
        assert_eq!(zeros, 2);
    }

    /// Cantilever of length `len` in `n` elements, tip load `p`: tip deflection from the
    /// assembled element matrices (dense solve).
    fn cantilever_tip(sec: TimoshenkoSection, len: f64, n: usize, p: f64) -> f64 {
        let l = len / n as f64;
        let nd = 2 * n; // node 0 clamped
        let mut k = nalgebra::DMatrix::<f64>::zeros(nd, nd);
        let ke = sec.stiffness(l);
        for e in 0..n {
            for a in 0..4 {
                for b in 0..4 {
                    let ga = 2 * e + a;
                    let gb = 2 * e + b;
                    if ga >= 2 && gb >= 2 {
                        k[(ga - 2, gb - 2)] += ke[(a, b)];
                    }
                }
            }
        }
        let mut f = nalgebra::DVector::<f64>::zeros(nd);
        f[nd - 2] = p;
        let u = k.lu().solve(&f).expect("cantilever is not singular");
        u[nd - 2]
    }

    #[test]
    fn euler_bernoulli_limit_of_a_cantilever() {
        // Timoshenko (1921) / Euler–Bernoulli: tip deflection PL³/(3EI) + PL/(κGA).
        // One-point shear integration of the linear element makes the bending part converge at
        // second order; with κGA → ∞ the element must reproduce PL³/(3EI), without locking.
        let len: f64 = 2.0;
        let p = 1.0e4;
        let mut sec = uic60(0.4);
        sec.kga *= 1.0e6; // shear-rigid: Euler–Bernoulli
        let eb = p * len.powi(3) / (3.0 * sec.ei);
        let e20 = (cantilever_tip(sec, len, 20, p) / eb - 1.0).abs();
        let e40 = (cantilever_tip(sec, len, 40, p) / eb - 1.0).abs();
        let e80 = (cantilever_tip(sec, len, 80, p) / eb - 1.0).abs();
        assert!(e80 < 2e-4, "no convergence to the EB limit: {e80}");
        let rate = (e20 / e40).log2();
        assert!((rate - 2.0).abs() < 0.1, "rate {rate}");
        assert!(((e40 / e80).log2() - 2.0).abs() < 0.1);
        // With finite shear stiffness the shear term is added exactly.
        let sec = uic60(0.4);
        let tim = p * len.powi(3) / (3.0 * sec.ei) + p * len / sec.kga;
        let t = cantilever_tip(sec, len, 200, p);
        assert!((t / tim - 1.0).abs() < 2e-5, "{t} vs {tim}");
    }

    #[test]
    fn element_eigenvalue_bound_is_the_largest_eigenvalue() {
        let sec = uic60(0.4);
        let l = 4.375e-3;
        let k = sec.stiffness(l);
        let m = sec.lumped_mass(l);
        let mut a = k;
        for i in 0..4 {
            for j in 0..4 {
                a[(i, j)] /= (m[i] * m[j]).sqrt();
            }
        }
        let lam = a.symmetric_eigen().eigenvalues.max();
        assert!((lam / sec.max_eigenvalue(l) - 1.0).abs() < 1e-9);
        // The bending mode limits: Δt = 2/√λ = l/√(E/ρ).
        let dt = 2.0 / lam.sqrt();
        assert!((dt / (l / (2.1e11f64 / 7850.0).sqrt()) - 1.0).abs() < 1e-9);
    }
}
