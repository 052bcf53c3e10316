//! Explicit central differences ([`crate::integrate::central_difference`], specialised) for
//! the (linear, small-strain) plane track — the first slice
//! of the plane model's time stepping.
//!
//! `v_{n+½} = v_{n−½} + Δt·M⁻¹(f_ext − f_int(u_n, v_{n−½}))`, `u_{n+1} = u_n + Δt·v_{n+½}` on the
//! free DOFs of the reduced model, with the lumped mass `Tᵀ M T` row-summed to a diagonal
//! (a tied slave's mass goes to its masters). The internal force is assembled element by
//! element every step, `f_e = K_e (u_e + β v_e)` (β: the pads' stiffness-proportional
//! damping), plus the ballast springs and dashpots.
//!
//! Speed: most elements repeat one of a few hundred shapes (structured parts, templates
//! repeated along x), so each element stores an index into a table of distinct 8×8 matrices
//! that stays in cache. Elements whose DOFs are all free (the large majority) gather and scatter
//! directly; the others (pads, the ends of the middle part) through their tie weights. The
//! elements are split into two fixed halves, each summed into its own force buffer, so results
//! are bit-identical with one or two threads. No allocation per step.

use std::sync::Barrier;

use super::kernel::{ElementTable, ElementTableBuilder};
use super::track::{PlaneError, PlaneTrack, ReducedSystem};

/// The explicit solver of a plane track.
pub struct PlaneExplicit {
    n: usize,
    dt: f64,
    stable_dt: f64,
    table: ElementTable,
    dt_over_m: Vec<f64>,
    spring_k: Vec<f64>,
    spring_c: Vec<f64>,
    mass: Vec<f64>,
    /// State: u_n and v_{n−½}; external force; force buffers of the two halves.
    u: Vec<f64>,
    v: Vec<f64>,
    f_ext: Vec<f64>,
    f: [Vec<f64>; 2],
    threads: usize,
}

/// Shared mutable access to a slice by disjoint index ranges from several threads.
#[derive(Clone, Copy)]
struct Shared(*mut f64);
// SAFETY: every use below writes disjoint index ranges per thread between barriers, and reads
// only what no thread writes in the same phase.
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    /// The pointer (a method, so closures capture the whole `Shared`, which is `Sync`).
    fn ptr(self) -> *mut f64 {
        self.0
    }
}

impl PlaneExplicit {
    /// The solver of `track` with its reduced operators `sys`; the step is `safety` times the
    /// stable limit (estimated by power iteration on M⁻¹K, with a 2 % margin), on `threads`
    /// (1 or 2) threads.
    pub fn new(
        track: &PlaneTrack,
        sys: &ReducedSystem,
        safety: f64,
        threads: usize,
    ) -> Result<Self, PlaneError> {
        let r = &sys.reduction;
        let n = r.n_free();
        let mut builder = ElementTableBuilder::default();
        builder.add_plane_track(track, r)?;
        let table = builder.finish(n);
        // Row-summed reduced mass.
        let mut mass = vec![0.0; n];
        for &(i, _, v) in &sys.mass {
            mass[i] += v;
        }
        if let Some(i) = mass.iter().position(|&m| m <= 0.0) {
            return Err(PlaneError::Solve(format!("free DOF {i} has no mass")));
        }
        let (spring_k, spring_c) = track.reduced_springs(r);
        let mut solver = Self {
            n,
            dt: 0.0,
            stable_dt: 0.0,
            table,
            dt_over_m: vec![0.0; n],
            spring_k,
            spring_c,
            mass,
            u: vec![0.0; n],
            v: vec![0.0; n],
            f_ext: vec![0.0; n],
            f: [vec![0.0; n], vec![0.0; n]],
            threads: threads.clamp(1, 2),
        };
        let lambda = solver.max_eigenvalue(80);
        solver.stable_dt = 2.0 / (1.02 * lambda).sqrt();
        solver.dt = safety * solver.stable_dt;
        let dt = solver.dt;
        for (d, m) in solver.dt_over_m.iter_mut().zip(&solver.mass) {
            *d = dt / m;
        }
        Ok(solver)
    }

    /// Largest eigenvalue of M⁻¹K [1/s²] by power iteration (Rayleigh quotient).
    fn max_eigenvalue(&mut self, iterations: usize) -> f64 {
        // A fixed, mesh-independent start vector (deterministic).
        let mut x: Vec<f64> = (0..self.n)
            .map(|i| if (i * 2654435761) % 7 < 3 { 1.0 } else { -1.0 })
            .collect();
        let zero = vec![0.0; self.n];
        let mut kx = vec![0.0; self.n];
        let mut lambda = 0.0;
        for _ in 0..iterations {
            self.stiffness_force(&x, &zero, &mut kx);
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..self.n {
                num += x[i] * kx[i];
                den += x[i] * self.mass[i] * x[i];
            }
            lambda = num / den;
            let mut norm = 0.0;
            for i in 0..self.n {
                x[i] = kx[i] / self.mass[i];
                norm += x[i] * x[i] * self.mass[i];
            }
            let s = 1.0 / norm.sqrt();
            x.iter_mut().for_each(|v| *v *= s);
        }
        lambda
    }

    /// K(u + βv) + springs into `out` (single-threaded; for set-up and checks).
    pub fn stiffness_force(&self, u: &[f64], v: &[f64], out: &mut [f64]) {
        self.table.force(u, v, out);
        for i in 0..self.n {
            out[i] += self.spring_k[i] * u[i] + self.spring_c[i] * v[i];
        }
    }

    /// Free DOFs.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Elements.
    pub fn elements(&self) -> usize {
        self.table.elements()
    }

    /// Distinct element matrices.
    pub fn distinct_elements(&self) -> usize {
        self.table.distinct()
    }

    /// The time step [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The stable limit 2/√λ_max [s].
    pub fn stable_dt(&self) -> f64 {
        self.stable_dt
    }

    /// Row-summed lumped mass per free DOF [kg].
    pub fn mass(&self) -> &[f64] {
        &self.mass
    }

    /// Displacements u_n of the free DOFs [m] (writable: initial conditions).
    pub fn u_mut(&mut self) -> &mut [f64] {
        &mut self.u
    }

    /// Velocities v_{n−½} [m/s] (writable: initial conditions).
    pub fn v_mut(&mut self) -> &mut [f64] {
        &mut self.v
    }

    /// Displacements u_n [m].
    pub fn u(&self) -> &[f64] {
        &self.u
    }

    /// Velocities v_{n−½} [m/s].
    pub fn v(&self) -> &[f64] {
        &self.v
    }

    /// External force per free DOF [N], held until changed.
    pub fn f_ext_mut(&mut self) -> &mut [f64] {
        &mut self.f_ext
    }

    /// Advances `steps` steps.
    pub fn advance(&mut self, steps: usize) {
        if steps == 0 {
            return;
        }
        let n = self.n;
        let split = n / 2;
        let u = Shared(self.u.as_mut_ptr());
        let v = Shared(self.v.as_mut_ptr());
        let [f0, f1] = &mut self.f;
        let f = [Shared(f0.as_mut_ptr()), Shared(f1.as_mut_ptr())];
        let this: &Self = &*self;
        let update = |range: std::ops::Range<usize>| {
            // SAFETY: each caller passes a disjoint range; the force buffers are complete and
            // nobody writes them in this phase; u, v at these indices are written by this
            // caller only.
            unsafe {
                for i in range {
                    let ui = *u.ptr().add(i);
                    let vi = *v.ptr().add(i);
                    let fi = *f[0].ptr().add(i)
                        + *f[1].ptr().add(i)
                        + this.spring_k[i] * ui
                        + this.spring_c[i] * vi;
                    let vn = vi + this.dt_over_m[i] * (this.f_ext[i] - fi);
                    *v.ptr().add(i) = vn;
                    *u.ptr().add(i) = ui + this.dt * vn;
                }
            }
        };
        let forces = |h: usize| {
            // SAFETY: buffer h is written by this caller only, in this phase.
            let out = unsafe { std::slice::from_raw_parts_mut(f[h].ptr(), n) };
            out.iter_mut().for_each(|o| *o = 0.0);
            // SAFETY: u and v are not written in this phase.
            unsafe { this.table.half_force(h, u.ptr(), v.ptr(), out) };
        };
        if self.threads == 1 {
            for _ in 0..steps {
                forces(0);
                forces(1);
                update(0..n);
            }
            return;
        }
        let barrier = Barrier::new(2);
        std::thread::scope(|s| {
            let (forces, update, barrier) = (&forces, &update, &barrier);
            s.spawn(move || {
                for _ in 0..steps {
                    forces(1);
                    barrier.wait();
                    update(split..n);
                    barrier.wait();
                }
            });
            for _ in 0..steps {
                forces(0);
                barrier.wait();
                update(0..split);
                barrier.wait();
            }
        });
    }
}
