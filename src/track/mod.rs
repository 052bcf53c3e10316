//! Track models and the narrow traits the integrators and the coupling use.
//!
//! A track model is a linear second-order system `M a + C v + K u = f_ext` with lumped `M`,
//! plus the kinematics of the running surface and the work-consistent load scatter used by the
//! contact.

pub mod beam;
pub mod receptance;

/// A semi-discrete second-order system `M a + C v + K u = f_ext` with lumped (diagonal) `M`.
///
/// This is the seam for integrators: an explicit scheme needs [`lumped_mass`] and
/// [`internal_force_into`]; an implicit or modal scheme assembles [`stiffness_triplets`] and
/// [`damping_triplets`] once. Models never know which integrator drives them.
///
/// [`lumped_mass`]: SecondOrderSystem::lumped_mass
/// [`internal_force_into`]: SecondOrderSystem::internal_force_into
/// [`stiffness_triplets`]: SecondOrderSystem::stiffness_triplets
/// [`damping_triplets`]: SecondOrderSystem::damping_triplets
pub trait SecondOrderSystem {
    /// Number of degrees of freedom.
    fn ndofs(&self) -> usize;
    /// Diagonal of the lumped mass matrix [kg or kg·m²], length [`ndofs`](Self::ndofs).
    fn lumped_mass(&self) -> &[f64];
    /// Writes `f_int = K u + C v` into `f_int` (overwriting it).
    fn internal_force_into(&self, u: &[f64], v: &[f64], f_int: &mut [f64]);
    /// Non-zero entries `(row, col, value)` of the stiffness matrix `K` (duplicates add up).
    fn stiffness_triplets(&self) -> Vec<(usize, usize, f64)>;
    /// Non-zero entries `(row, col, value)` of the damping matrix `C` (duplicates add up).
    fn damping_triplets(&self) -> Vec<(usize, usize, f64)>;
    /// An upper bound of the largest eigenvalue of `M⁻¹K` [1/s²]; the central-difference step
    /// is stable for `Δt ≤ 2/√λ`.
    fn max_eigenvalue_bound(&self) -> f64;
}

/// The running surface seen by a wheel at one point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RailPoint {
    /// Vertical rail displacement at the point [m] (z up).
    pub z: f64,
    /// Vertical rail velocity at the point [m/s].
    pub vz: f64,
}

/// A track: a second-order system with a running surface.
pub trait TrackModel: SecondOrderSystem {
    /// Rail kinematics at position `x` [m] interpolated with the element shape functions.
    fn rail_kinematics_at(&self, x: f64, u: &[f64], v: &[f64]) -> RailPoint;
    /// Adds the vertical load `load` [N] (positive up) at `x` to `f_ext`, distributed with the
    /// same shape functions as [`rail_kinematics_at`](Self::rail_kinematics_at) (work-consistent).
    fn scatter_vertical_load_into(&self, x: f64, load: f64, f_ext: &mut [f64]);
}
