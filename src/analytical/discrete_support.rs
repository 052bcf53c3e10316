//! Static deflection of a Timoshenko beam on discrete elastic supports under point loads, by the
//! exact stiffness method.
//!
//! Between two consecutive load or support points a Timoshenko beam without distributed load has
//! a constant shear force and a linear bending moment; its exact solution is reproduced by the
//! two-node stiffness matrix with the shear parameter Φ = 12EI/(κGAℓ²) (Przemieniecki, *Theory
//! of Matrix Structural Analysis*, 1968, §5.6). Assembling one such element per segment, with
//! springs at the supports, gives the nodal deflections exactly (to round-off): an independent
//! reference for the finite-element track, which uses many short linear elements instead.

use nalgebra::{DMatrix, DVector, Matrix4};

/// Beam and supports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscretelySupportedBeam {
    /// Bending stiffness EI [N·m²].
    pub ei: f64,
    /// Shear stiffness κGA [N].
    pub kga: f64,
    /// Support spacing [m].
    pub spacing: f64,
    /// Number of supports (the beam spans from the first to the last, free ends there).
    pub supports: usize,
    /// Vertical stiffness of each support [N/m].
    pub support_stiffness: f64,
}

/// Exact two-node Timoshenko stiffness matrix for `(w₁, θ₁, w₂, θ₂)`, length `l`.
pub fn exact_timoshenko_stiffness(ei: f64, kga: f64, l: f64) -> Matrix4<f64> {
    let phi = 12.0 * ei / (kga * l * l);
    let c = ei / ((1.0 + phi) * l * l * l);
    let l2 = l * l;
    Matrix4::new(
        12.0,
        6.0 * l,
        -12.0,
        6.0 * l, //
        6.0 * l,
        (4.0 + phi) * l2,
        -6.0 * l,
        (2.0 - phi) * l2, //
        -12.0,
        -6.0 * l,
        12.0,
        -6.0 * l, //
        6.0 * l,
        (2.0 - phi) * l2,
        -6.0 * l,
        (4.0 + phi) * l2,
    ) * c
}

impl DiscretelySupportedBeam {
    /// Deflection [m] (z up) at `x_load` under a vertical load `load` [N] (positive up) applied
    /// at `x_load`, with x measured from the first support.
    pub fn deflection_under_load(&self, x_load: f64, load: f64) -> f64 {
        // Nodes: the supports plus the load point (if it is not on a support).
        let mut xs: Vec<f64> = (0..self.supports)
            .map(|k| k as f64 * self.spacing)
            .collect();
        let on_support = xs.iter().position(|&x| (x - x_load).abs() < 1e-12);
        let load_node = match on_support {
            Some(k) => k,
            None => {
                let k = xs.partition_point(|&x| x < x_load);
                xs.insert(k, x_load);
                k
            }
        };
        let n = xs.len();
        let mut k = DMatrix::<f64>::zeros(2 * n, 2 * n);
        for e in 0..n - 1 {
            let ke = exact_timoshenko_stiffness(self.ei, self.kga, xs[e + 1] - xs[e]);
            for a in 0..4 {
                for b in 0..4 {
                    k[(2 * e + a, 2 * e + b)] += ke[(a, b)];
                }
            }
        }
        for (i, &x) in xs.iter().enumerate() {
            let is_support = ((x / self.spacing).round() * self.spacing - x).abs() < 1e-12
                && (on_support.is_some() || i != load_node);
            if is_support {
                k[(2 * i, 2 * i)] += self.support_stiffness;
            }
        }
        let mut f = DVector::<f64>::zeros(2 * n);
        f[2 * load_node] = load;
        let u = k.lu().solve(&f).expect("a beam on springs is not singular");
        u[2 * load_node]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_stiffness_reproduces_a_shear_flexible_cantilever() {
        // One element is exact: tip deflection PL³/(3EI) + PL/(κGA).
        let (ei, kga, l, p) = (6.6e6, 2.5e8, 1.3, 1.0e4);
        let k = exact_timoshenko_stiffness(ei, kga, l);
        let kk = k.fixed_view::<2, 2>(2, 2).into_owned();
        let u = kk.lu().solve(&nalgebra::Vector2::new(p, 0.0)).unwrap();
        let exact = p * l.powi(3) / (3.0 * ei) + p * l / kga;
        assert!((u[0] / exact - 1.0).abs() < 1e-12);
    }
}
