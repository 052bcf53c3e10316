//! Explicit central differences for the (linear, small-strain) plane track — the first slice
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

use std::collections::HashMap;
use std::sync::Barrier;

use super::track::{Part, PlaneError, PlaneTrack, ReducedSystem, INTEGRATION};

/// One element's gather/scatter plan.
#[derive(Debug, Clone, Copy)]
struct Simple {
    kind: u32,
    dofs: [u32; 8],
}

#[derive(Debug, Clone)]
struct General {
    kind: u32,
    /// Per element DOF, the range into `entries`.
    ranges: [(u32, u32); 8],
}

/// A half of the elements.
#[derive(Debug, Clone, Default)]
struct Half {
    simple: Vec<Simple>,
    general: Vec<General>,
}

/// The explicit solver of a plane track.
pub struct PlaneExplicit {
    n: usize,
    dt: f64,
    stable_dt: f64,
    /// Distinct element stiffness matrices, row-major, and their damping factor β.
    kmats: Vec<[f64; 64]>,
    beta: Vec<f64>,
    halves: [Half; 2],
    entries: Vec<(u32, f64)>,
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
    elements: usize,
}

fn key(mesh: &super::mesh::PlaneMesh, e: usize, beta: f64) -> Vec<u64> {
    let el = &mesh.elements[e];
    let p0 = mesh.nodes[el.nodes[0]];
    let mut k = Vec::with_capacity(12);
    for &n in &el.nodes {
        let p = mesh.nodes[n];
        for c in 0..2 {
            // Relative coordinates to 1e-12 m: equal shapes share one matrix.
            k.push(((p[c] - p0[c]) * 1e12).round() as i64 as u64);
        }
    }
    k.push(el.thickness.to_bits());
    k.push(el.material as u64);
    k.push(beta.to_bits());
    k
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
        let mut table: HashMap<Vec<u64>, u32> = HashMap::new();
        let mut kmats = Vec::new();
        let mut beta = Vec::new();
        let mut halves = [Half::default(), Half::default()];
        let mut entries: Vec<(u32, f64)> = Vec::new();
        let ne = track.mesh.elements.len();
        // Split the elements where the estimated work is half done (an element gathered
        // through tie weights costs about three plain ones, a damped one one and a half).
        let cost: Vec<f64> = (0..ne)
            .map(|e| {
                let el = &track.mesh.elements[e];
                let tied = el
                    .nodes
                    .iter()
                    .any(|&n| r.free_index(2 * n).is_none() || r.free_index(2 * n + 1).is_none());
                let damped = track.parts[e] == Part::Pad && track.pad_beta > 0.0;
                if tied {
                    3.0
                } else if damped {
                    1.5
                } else {
                    1.0
                }
            })
            .collect();
        let total: f64 = cost.iter().sum();
        let mut acc = 0.0;
        let split = cost
            .iter()
            .position(|&c| {
                acc += c;
                acc >= 0.5 * total
            })
            .map_or(ne, |i| i + 1);
        for e in 0..ne {
            let b = if track.parts[e] == Part::Pad {
                track.pad_beta
            } else {
                0.0
            };
            let k = key(&track.mesh, e, b);
            let kind = match table.get(&k) {
                Some(&i) => i,
                None => {
                    let m = track.mesh.element(e).stiffness(INTEGRATION)?;
                    let mut a = [0.0; 64];
                    for i in 0..8 {
                        for j in 0..8 {
                            a[8 * i + j] = m[(i, j)];
                        }
                    }
                    kmats.push(a);
                    beta.push(b);
                    let i = (kmats.len() - 1) as u32;
                    table.insert(k, i);
                    i
                }
            };
            let el = &track.mesh.elements[e];
            let dof = |a: usize| 2 * el.nodes[a / 2] + a % 2;
            let half = &mut halves[usize::from(e >= split)];
            let free: Option<[u32; 8]> = (0..8)
                .map(|a| r.free_index(dof(a)).map(|i| i as u32))
                .collect::<Option<Vec<u32>>>()
                .map(|v| v.try_into().expect("eight DOFs"));
            match free {
                Some(dofs) => half.simple.push(Simple { kind, dofs }),
                None => {
                    let mut ranges = [(0u32, 0u32); 8];
                    for (a, rg) in ranges.iter_mut().enumerate() {
                        let s = entries.len() as u32;
                        entries.extend(r.weights(dof(a)).iter().map(|&(i, w)| (i as u32, w)));
                        *rg = (s, entries.len() as u32);
                    }
                    half.general.push(General { kind, ranges });
                }
            }
        }
        // Row-summed reduced mass.
        let mut mass = vec![0.0; n];
        for &(i, _, v) in &sys.mass {
            mass[i] += v;
        }
        if let Some(i) = mass.iter().position(|&m| m <= 0.0) {
            return Err(PlaneError::Solve(format!("free DOF {i} has no mass")));
        }
        let mut spring_k = vec![0.0; n];
        let mut spring_c = vec![0.0; n];
        for s in &track.springs {
            for &(i, w) in r.weights(s.dof) {
                spring_k[i] += w * w * s.stiffness;
                spring_c[i] += w * w * s.damping;
            }
        }
        let mut solver = Self {
            n,
            dt: 0.0,
            stable_dt: 0.0,
            kmats,
            beta,
            halves,
            entries,
            dt_over_m: vec![0.0; n],
            spring_k,
            spring_c,
            mass,
            u: vec![0.0; n],
            v: vec![0.0; n],
            f_ext: vec![0.0; n],
            f: [vec![0.0; n], vec![0.0; n]],
            threads: threads.clamp(1, 2),
            elements: ne,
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
        out.iter_mut().for_each(|o| *o = 0.0);
        for h in &self.halves {
            self.half_force(h, u.as_ptr(), v.as_ptr(), out);
        }
        for i in 0..self.n {
            out[i] += self.spring_k[i] * u[i] + self.spring_c[i] * v[i];
        }
    }

    /// Element forces of one half into `out` (not zeroed). `u`, `v` point at n values.
    fn half_force(&self, h: &Half, u: *const f64, v: *const f64, out: &mut [f64]) {
        // SAFETY: `u` and `v` point at `self.n` values that no thread writes during this call.
        let (u, v) = unsafe {
            (
                std::slice::from_raw_parts(u, self.n),
                std::slice::from_raw_parts(v, self.n),
            )
        };
        for el in &h.simple {
            let k = &self.kmats[el.kind as usize];
            let b = self.beta[el.kind as usize];
            let mut ue = [0.0; 8];
            if b == 0.0 {
                // Undamped elements (all but the pads) need no velocities: half the loads.
                for a in 0..8 {
                    ue[a] = u[el.dofs[a] as usize];
                }
            } else {
                for a in 0..8 {
                    let d = el.dofs[a] as usize;
                    ue[a] = u[d] + b * v[d];
                }
            }
            for a in 0..8 {
                let row = &k[8 * a..8 * a + 8];
                let mut s = 0.0;
                for c in 0..8 {
                    s += row[c] * ue[c];
                }
                out[el.dofs[a] as usize] += s;
            }
        }
        for el in &h.general {
            let k = &self.kmats[el.kind as usize];
            let b = self.beta[el.kind as usize];
            let mut ue = [0.0; 8];
            for a in 0..8 {
                let (s, e) = el.ranges[a];
                for &(i, w) in &self.entries[s as usize..e as usize] {
                    ue[a] += w * (u[i as usize] + b * v[i as usize]);
                }
            }
            for a in 0..8 {
                let row = &k[8 * a..8 * a + 8];
                let mut fa = 0.0;
                for c in 0..8 {
                    fa += row[c] * ue[c];
                }
                let (s, e) = el.ranges[a];
                for &(i, w) in &self.entries[s as usize..e as usize] {
                    out[i as usize] += w * fa;
                }
            }
        }
    }

    /// Free DOFs.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Elements.
    pub fn elements(&self) -> usize {
        self.elements
    }

    /// Distinct element matrices.
    pub fn distinct_elements(&self) -> usize {
        self.kmats.len()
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
            this.half_force(&this.halves[h], u.ptr(), v.ptr(), out);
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
