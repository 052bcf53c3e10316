//! Explicit central differences with a lumped mass matrix:
//! `v_{n+½} = v_{n−½} + Δt·M⁻¹(f_ext,n − f_int(u_n, v_{n−½}))`, `u_{n+1} = u_n + Δt·v_{n+½}`.
//!
//! Velocity-dependent forces use the half-step velocity `v_{n−½}`, which keeps the scheme
//! explicit. Without damping the scheme conserves `½ v_{n−½}ᵀ M v_{n+½} + ½ u_nᵀ K u_n` exactly
//! for a linear system.

use crate::integrate::SecondOrderSystem;

/// The central-difference scheme with a fixed step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentralDifference {
    /// Time step Δt [s].
    pub dt: f64,
}

/// Displacements `u_n` and half-step velocities `v_{n−½}`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExplicitState {
    /// Displacements at step n.
    pub u: Vec<f64>,
    /// Velocities at step n − ½.
    pub v: Vec<f64>,
}

impl ExplicitState {
    /// A state at rest with `n` DOFs.
    pub fn zeros(n: usize) -> Self {
        Self {
            u: vec![0.0; n],
            v: vec![0.0; n],
        }
    }
}

/// Scratch for [`CentralDifference::step`]: no allocation per step.
#[derive(Debug, Clone)]
pub struct ExplicitWorkspace {
    f_int: Vec<f64>,
    dt_over_m: Vec<f64>,
}

impl CentralDifference {
    /// Scratch sized for `sys`.
    pub fn workspace<S: SecondOrderSystem + ?Sized>(&self, sys: &S) -> ExplicitWorkspace {
        ExplicitWorkspace {
            f_int: vec![0.0; sys.ndofs()],
            dt_over_m: sys.lumped_mass().iter().map(|m| self.dt / m).collect(),
        }
    }

    /// Advances `state` by one step under the external forces `f_ext` [N].
    pub fn step<S: SecondOrderSystem + ?Sized>(
        &self,
        sys: &S,
        state: &mut ExplicitState,
        f_ext: &[f64],
        ws: &mut ExplicitWorkspace,
    ) {
        sys.internal_force_into(&state.u, &state.v, &mut ws.f_int);
        for i in 0..state.u.len() {
            state.v[i] += ws.dt_over_m[i] * (f_ext[i] - ws.f_int[i]);
            state.u[i] += self.dt * state.v[i];
        }
    }
}
