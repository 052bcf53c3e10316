//! The four-node plane-stress quadrilateral (Q4) with a thickness per element, the element of
//! the plane continuum model (rail strip, wheel disc, pads, sleepers).
//!
//! Two integrations:
//! - [`Integration::Full`]: bilinear displacements, 2×2 Gauss. Passes the patch test but locks
//!   in bending (parasitic shear): a rail strip a few elements deep would be far too stiff.
//! - [`Integration::IncompatibleModes`] (the default): the bilinear field plus the two bubble
//!   modes 1 − ξ² and 1 − η² per direction (Wilson), with Taylor's correction (their
//!   derivatives taken with the centre Jacobian, scaled by det J₀/det J) so that the element
//!   passes the patch test on distorted meshes; the four internal DOFs are condensed at element
//!   level. A rectangle then bends exactly under a linearly varying end stress, so a rail or
//!   cantilever strip needs no bending-driven refinement. The condensed 8×8 matrix is what the
//!   explicit solver applies, so the step costs the same as a fully integrated element with no
//!   hourglass modes to control (reduced integration would need hourglass stabilisation, whose
//!   parameter changes the bending stiffness).
//!
//! Node order counter-clockwise; natural coordinates (ξ, η) of the nodes (−1, −1), (1, −1),
//! (1, 1), (−1, 1). DOFs `(u₀, v₀, u₁, v₁, …)`: displacements along x and along the second
//! in-plane axis (z for the track, up).

use nalgebra::{Matrix2, SMatrix, SVector};

/// 8×8 element matrix.
pub type Matrix8 = SMatrix<f64, 8, 8>;

/// Isotropic linear elastic material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio [-].
    pub poisson_ratio: f64,
    /// Density [kg/m³].
    pub density: f64,
}

impl Material {
    /// Plane-stress elasticity matrix for (εx, εz, γxz).
    pub fn plane_stress(&self) -> SMatrix<f64, 3, 3> {
        let (e, nu) = (self.youngs_modulus, self.poisson_ratio);
        let c = e / (1.0 - nu * nu);
        SMatrix::<f64, 3, 3>::new(
            c,
            c * nu,
            0.0,
            c * nu,
            c,
            0.0,
            0.0,
            0.0,
            c * 0.5 * (1.0 - nu),
        )
    }
}

/// How the element stiffness is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integration {
    /// Bilinear, 2×2 Gauss points.
    Full,
    /// Bilinear plus condensed incompatible (bubble) modes with Taylor's correction.
    #[default]
    IncompatibleModes,
}

/// An element whose mapping folds over or degenerates.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("Q4 element with a non-positive Jacobian ({det:e} at ξ = {xi}, η = {eta}): its nodes are not counter-clockwise or it is folded")]
pub struct JacobianError {
    /// det J at the point.
    pub det: f64,
    /// ξ of the point.
    pub xi: f64,
    /// η of the point.
    pub eta: f64,
}

/// Geometry quality of an element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quality {
    /// Longest over shortest edge [-].
    pub aspect_ratio: f64,
    /// Smallest interior angle [deg].
    pub min_angle: f64,
    /// Largest interior angle [deg].
    pub max_angle: f64,
    /// Smallest det J over the nodes, relative to the mean (1 for a parallelogram) [-].
    pub min_jacobian_ratio: f64,
}

const NODES: [(f64, f64); 4] = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
const GAUSS: f64 = 0.577_350_269_189_625_8;

/// A Q4 element: node coordinates [m], thickness [m] and material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Q4 {
    /// Node coordinates (x, z), counter-clockwise.
    pub nodes: [[f64; 2]; 4],
    /// Thickness (out of plane) [m].
    pub thickness: f64,
    /// Material.
    pub material: Material,
}

/// Derivatives of the shape functions with respect to (ξ, η).
fn dn_natural(xi: f64, eta: f64) -> [[f64; 2]; 4] {
    std::array::from_fn(|i| {
        let (a, b) = NODES[i];
        [0.25 * a * (1.0 + b * eta), 0.25 * b * (1.0 + a * xi)]
    })
}

impl Q4 {
    /// Jacobian `[[∂x/∂ξ, ∂z/∂ξ], [∂x/∂η, ∂z/∂η]]` at (ξ, η).
    fn jacobian(&self, xi: f64, eta: f64) -> Matrix2<f64> {
        let dn = dn_natural(xi, eta);
        let mut j = Matrix2::zeros();
        for (d, p) in dn.iter().zip(&self.nodes) {
            j[(0, 0)] += d[0] * p[0];
            j[(0, 1)] += d[0] * p[1];
            j[(1, 0)] += d[1] * p[0];
            j[(1, 1)] += d[1] * p[1];
        }
        j
    }

    /// Area [m²].
    pub fn area(&self) -> f64 {
        let p = &self.nodes;
        0.5 * ((p[2][0] - p[0][0]) * (p[3][1] - p[1][1])
            - (p[3][0] - p[1][0]) * (p[2][1] - p[0][1]))
    }

    /// Mass ρ·t·A [kg].
    pub fn mass(&self) -> f64 {
        self.material.density * self.thickness * self.area()
    }

    /// Strain-displacement matrix (3×8) at (ξ, η) and det J.
    fn b_matrix(&self, xi: f64, eta: f64) -> Result<(SMatrix<f64, 3, 8>, f64), JacobianError> {
        let j = self.jacobian(xi, eta);
        let det = j.determinant();
        if det.is_nan() || det <= 0.0 {
            return Err(JacobianError { det, xi, eta });
        }
        let inv = j.try_inverse().ok_or(JacobianError { det, xi, eta })?;
        let dn = dn_natural(xi, eta);
        let mut b = SMatrix::<f64, 3, 8>::zeros();
        for (i, d) in dn.iter().enumerate() {
            let dx = inv[(0, 0)] * d[0] + inv[(0, 1)] * d[1];
            let dz = inv[(1, 0)] * d[0] + inv[(1, 1)] * d[1];
            b[(0, 2 * i)] = dx;
            b[(1, 2 * i + 1)] = dz;
            b[(2, 2 * i)] = dz;
            b[(2, 2 * i + 1)] = dx;
        }
        Ok((b, det))
    }

    /// Strain of the four incompatible modes (3×4) at (ξ, η): derivatives with the centre
    /// Jacobian J₀, scaled by det J₀ / det J (Taylor), so that ∫B_a dA = 0 and constant strain
    /// states are exact.
    fn b_incompatible(&self, xi: f64, eta: f64, det: f64) -> SMatrix<f64, 3, 4> {
        let j0 = self.jacobian(0.0, 0.0);
        let det0 = j0.determinant();
        let inv0 = j0.try_inverse().unwrap_or_else(Matrix2::zeros);
        let s = det0 / det;
        // d/dξ, d/dη of 1 − ξ² and 1 − η².
        let modes = [[-2.0 * xi, 0.0], [0.0, -2.0 * eta]];
        let mut b = SMatrix::<f64, 3, 4>::zeros();
        for (k, d) in modes.iter().enumerate() {
            let dx = s * (inv0[(0, 0)] * d[0] + inv0[(0, 1)] * d[1]);
            let dz = s * (inv0[(1, 0)] * d[0] + inv0[(1, 1)] * d[1]);
            // Mode k in u (column k) and in v (column 2 + k).
            b[(0, k)] = dx;
            b[(2, k)] = dz;
            b[(1, 2 + k)] = dz;
            b[(2, 2 + k)] = dx;
        }
        b
    }

    /// Stiffness matrix [N/m] with the chosen integration.
    pub fn stiffness(&self, integration: Integration) -> Result<Matrix8, JacobianError> {
        let d = self.material.plane_stress();
        let t = self.thickness;
        let mut kcc = Matrix8::zeros();
        let mut kca = SMatrix::<f64, 8, 4>::zeros();
        let mut kaa = SMatrix::<f64, 4, 4>::zeros();
        for (gx, gz) in NODES {
            let (xi, eta) = (gx * GAUSS, gz * GAUSS);
            let (b, det) = self.b_matrix(xi, eta)?;
            let w = t * det;
            let db = d * b;
            kcc += b.transpose() * db * w;
            if integration == Integration::IncompatibleModes {
                let ba = self.b_incompatible(xi, eta, det);
                kca += db.transpose() * ba * w;
                kaa += ba.transpose() * d * ba * w;
            }
        }
        if integration == Integration::IncompatibleModes {
            if let Some(inv) = kaa.try_inverse() {
                kcc -= kca * inv * kca.transpose();
            }
        }
        // Symmetrise the rounding of the condensation.
        Ok((kcc + kcc.transpose()) * 0.5)
    }

    /// Consistent mass matrix [kg] (2×2 Gauss, exact for a parallelogram).
    pub fn consistent_mass(&self) -> Result<Matrix8, JacobianError> {
        let rho_t = self.material.density * self.thickness;
        let mut m = Matrix8::zeros();
        for (gx, gz) in NODES {
            let (xi, eta) = (gx * GAUSS, gz * GAUSS);
            let det = self.jacobian(xi, eta).determinant();
            if det.is_nan() || det <= 0.0 {
                return Err(JacobianError { det, xi, eta });
            }
            let n: SVector<f64, 4> =
                SVector::from_fn(|i, _| 0.25 * (1.0 + NODES[i].0 * xi) * (1.0 + NODES[i].1 * eta));
            for a in 0..4 {
                for b in 0..4 {
                    let v = rho_t * det * n[a] * n[b];
                    m[(2 * a, 2 * b)] += v;
                    m[(2 * a + 1, 2 * b + 1)] += v;
                }
            }
        }
        Ok(m)
    }

    /// Lumped nodal masses [kg]: the row sums of the consistent mass (positive for a convex
    /// quadrilateral; a quarter of the mass each for a parallelogram).
    pub fn lumped_mass(&self) -> Result<[f64; 4], JacobianError> {
        let m = self.consistent_mass()?;
        Ok(std::array::from_fn(|a| {
            (0..4).map(|b| m[(2 * a, 2 * b)]).sum()
        }))
    }

    /// The largest eigenvalue of `M⁻¹ K` with the lumped mass [1/s²]: the element's own
    /// bound on the squared frequency of an explicit step (the assembled mesh's largest
    /// eigenvalue is at most the largest of its elements').
    pub fn max_eigenvalue(&self, integration: Integration) -> Result<f64, JacobianError> {
        let k = self.stiffness(integration)?;
        let m = self.lumped_mass()?;
        let a = Matrix8::from_fn(|i, j| k[(i, j)] / (m[i / 2] * m[j / 2]).sqrt());
        Ok(a.symmetric_eigenvalues().max())
    }

    /// Aspect ratio, angles and Jacobian ratio.
    pub fn quality(&self) -> Quality {
        let p = &self.nodes;
        let edge =
            |a: usize, b: usize| ((p[b][0] - p[a][0]).powi(2) + (p[b][1] - p[a][1]).powi(2)).sqrt();
        let edges: Vec<f64> = (0..4).map(|i| edge(i, (i + 1) % 4)).collect();
        let (lo, hi) = edges
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &e| (l.min(e), h.max(e)));
        let angles: Vec<f64> = (0..4)
            .map(|i| {
                let (prev, next) = ((i + 3) % 4, (i + 1) % 4);
                let a = [p[prev][0] - p[i][0], p[prev][1] - p[i][1]];
                let b = [p[next][0] - p[i][0], p[next][1] - p[i][1]];
                let cos = (a[0] * b[0] + a[1] * b[1]) / (edge(i, prev) * edge(i, next));
                cos.clamp(-1.0, 1.0).acos().to_degrees()
            })
            .collect();
        let dets: Vec<f64> = NODES
            .iter()
            .map(|&(x, z)| self.jacobian(x, z).determinant())
            .collect();
        let mean = self.area() / 4.0;
        Quality {
            aspect_ratio: hi / lo,
            min_angle: angles.iter().copied().fold(f64::INFINITY, f64::min),
            max_angle: angles.iter().copied().fold(0.0, f64::max),
            min_jacobian_ratio: dets.iter().copied().fold(f64::INFINITY, f64::min) / mean,
        }
    }
}
