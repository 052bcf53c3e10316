//! Time integration: the seam between models and integrators, the schemes, the stable step
//! and the static solve.
//!
//! - [`SecondOrderSystem`]: what an integrator needs of a model, `M a + C v + K u = f_ext`
//!   with lumped `M` (implemented by the beam track and every vehicle model);
//! - [`central_difference`]: the scheme `integration.scheme = "central_difference"`, its
//!   update formula for any [`SecondOrderSystem`] (the vehicle node steps with it);
//! - [`stability`]: its stable step, 2/√λ_max from a model's eigenvalue bound, and the
//!   configured step checked against it;
//! - [`static_solve`]: the sparse Cholesky solve of the plane track's static start (the beam
//!   track's is banded, [`banded`]);
//! - [`newmark`]: the implicit scheme `integration.scheme = "newmark"` (average acceleration,
//!   optionally HHT-α) on any [`SecondOrderSystem`], on the once-factorised banded step matrix
//!   of [`banded`];
//! - [`modal`]: the exact per-mode step of complex modes under a force linear over the step
//!   (`integration.scheme = "modal"`).
//!
//! Specialisations of the same scheme, bit for bit the same update in a faster form: the beam
//! track's threaded structure-of-arrays solver (`track::beam::explicit`, in displacement form)
//! and the plane track's element-table solvers (`track::plane::explicit` and
//! `track::plane::rolling`, with the contact correction). Their stable steps come from
//! [`stability`]. An implicit or modal integrator is a sibling module here, using only
//! [`SecondOrderSystem`], and a new arm of `track::time_track`.

pub mod banded;
pub mod central_difference;
pub mod modal;
pub mod newmark;
pub mod stability;
pub mod static_solve;

pub use static_solve::StaticSolveError;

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
