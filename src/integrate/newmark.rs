//! The Newmark average-acceleration scheme with Hilber–Hughes–Taylor α-damping
//! (`integration.scheme = "newmark"`), on any [`SecondOrderSystem`], with its step matrix
//! factorised once (banded Cholesky, [`super::banded`]).
//!
//! With `α ∈ [−1/3, 0]`, `β = (1 − α)²/4` and `γ = ½ − α`, a step solves
//! ```text
//!   M a₊ + (1 + α)(C v₊ + K u₊) − α (C v + K u) = (1 + α) f₊ − α f
//!   u₊ = u + h v + h² ((½ − β) a + β a₊),   v₊ = v + h ((1 − γ) a + γ a₊)
//! ```
//! for `u₊`, with the step matrix `A = M/(βh²) + (1 + α) γ/(βh) C + (1 + α) K`. `α = 0` is the
//! trapezoidal rule: unconditionally stable, second order, no numerical damping, and it keeps
//! `½ vᵀ M v + ½ uᵀ K u − fᵀ u` of an undamped system under a constant force to round-off.
//! `α < 0` damps the highest frequencies (the contact's mesh-passing content) and stays second
//! order.
//!
//! A step is split for a contact solved with it: [`Newmark::begin_step`] solves the step with
//! the known loads (`y₀`); with the step's responses `y_d` to unit forces on single DOFs
//! ([`Newmark::unit_response_into`], which depend on the DOF only and can be kept), the new
//! displacement is `u₊ = y₀ + Σ_d F_d y_d` for forces `F_d` still to be found (the contact
//! forces, from the flexibilities `y_d` at the contact DOFs); [`Newmark::finish_step`] takes
//! them.

use super::banded::{BandedCholesky, BandedError};
use super::SecondOrderSystem;

pub use crate::config::ranges::HHT_ALPHA_RANGE;

/// A sparse matrix in compressed rows, for the products with `K` and `C`.
#[derive(Debug, Clone)]
struct Csr {
    start: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
}

impl Csr {
    /// The `n × n` matrix of triplets (duplicates add up).
    fn new(n: usize, triplets: &[(usize, usize, f64)]) -> Self {
        let mut t: Vec<(usize, usize, f64)> = triplets.to_vec();
        t.sort_unstable_by_key(|a| (a.0, a.1));
        let mut start = vec![0; n + 1];
        let (mut col, mut val) = (Vec::with_capacity(t.len()), Vec::with_capacity(t.len()));
        let mut last: Option<(usize, usize)> = None;
        for (i, j, v) in t {
            if last == Some((i, j)) {
                *val.last_mut().expect("an entry before") += v;
                continue;
            }
            last = Some((i, j));
            col.push(j);
            val.push(v);
            start[i + 1] = col.len();
        }
        for i in 0..n {
            start[i + 1] = start[i + 1].max(start[i]);
        }
        Self { start, col, val }
    }

    /// `y += s · A x`.
    #[inline]
    fn mul_add(&self, s: f64, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            let mut acc = 0.0;
            for p in self.start[i]..self.start[i + 1] {
                acc += self.val[p] * x[self.col[p]];
            }
            *yi += s * acc;
        }
    }

    /// `xᵀ A x`.
    fn quadratic(&self, x: &[f64]) -> f64 {
        let mut e = 0.0;
        for (i, &xi) in x.iter().enumerate() {
            let mut acc = 0.0;
            for p in self.start[i]..self.start[i + 1] {
                acc += self.val[p] * x[self.col[p]];
            }
            e += xi * acc;
        }
        e
    }
}

/// The Newmark–HHT integrator of one system at a fixed step.
///
/// Every vector is held in the rows of the banded factor (DOF `d` at `row_of[d]`), so that the
/// products with `K` and `C`, the solves and the updates stream through memory in one order.
#[derive(Debug, Clone)]
pub struct Newmark {
    n: usize,
    h: f64,
    alpha: f64,
    beta: f64,
    gamma: f64,
    /// Lumped masses, `K` and `C`, in rows.
    m: Vec<f64>,
    k: Csr,
    c: Csr,
    factor: BandedCholesky,
    /// Displacement, velocity and acceleration of the last completed step.
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    /// The external force of the last completed step (HHT's −α f term).
    f: Vec<f64>,
    /// The known force of every step (set by [`Newmark::set_base_force`]).
    f_base: Vec<f64>,
    /// The coming step's solve for the known force, `y₀`.
    y0: Vec<f64>,
    /// Scratch of length n.
    tmp: Vec<f64>,
}

impl Newmark {
    /// The integrator of `sys` at step `h` [s] with HHT parameter `alpha` (in
    /// [`HHT_ALPHA_RANGE`]), its DOF `d` at row `row_of[d]` of the banded factor. The state
    /// starts at rest at zero, with no force.
    pub fn new(
        sys: &dyn SecondOrderSystem,
        row_of: &[usize],
        h: f64,
        alpha: f64,
    ) -> Result<Self, BandedError> {
        let n = sys.ndofs();
        let beta = 0.25 * (1.0 - alpha) * (1.0 - alpha);
        let gamma = 0.5 - alpha;
        let kt = sys.stiffness_triplets();
        let ct = sys.damping_triplets();
        let m_dof = sys.lumped_mass();
        let mut at: Vec<(usize, usize, f64)> = Vec::with_capacity(kt.len() + ct.len() + n);
        at.extend(kt.iter().map(|&(i, j, v)| (i, j, (1.0 + alpha) * v)));
        let cf = (1.0 + alpha) * gamma / (beta * h);
        at.extend(ct.iter().map(|&(i, j, v)| (i, j, cf * v)));
        at.extend(
            m_dof
                .iter()
                .enumerate()
                .map(|(i, &mi)| (i, i, mi / (beta * h * h))),
        );
        let factor = BandedCholesky::factor(n, &at, row_of)?;
        let rows = |t: &[(usize, usize, f64)]| -> Vec<(usize, usize, f64)> {
            t.iter()
                .map(|&(i, j, v)| (row_of[i], row_of[j], v))
                .collect()
        };
        let mut m = vec![0.0; n];
        for (d, &md) in m_dof.iter().enumerate() {
            m[row_of[d]] = md;
        }
        Ok(Self {
            n,
            h,
            alpha,
            beta,
            gamma,
            m,
            k: Csr::new(n, &rows(&kt)),
            c: Csr::new(n, &rows(&ct)),
            factor,
            u: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            f: vec![0.0; n],
            f_base: vec![0.0; n],
            y0: vec![0.0; n],
            tmp: vec![0.0; n],
        })
    }

    /// The row of DOF `d`.
    #[inline]
    pub fn row_of(&self, d: usize) -> usize {
        self.factor.row_of(d)
    }

    /// Sets the known force of every step [N], in DOF order.
    pub fn set_base_force(&mut self, f: &[f64]) {
        for (d, &fd) in f.iter().enumerate() {
            let r = self.row_of(d);
            self.f_base[r] = fd;
        }
    }

    /// Sets the state `u`, `v` (DOF order) under the external force `f` (DOF order), with the
    /// acceleration of the equation of motion, `a = M⁻¹ (f − K u − C v)`.
    pub fn set_state(&mut self, u: &[f64], v: &[f64], f: &[f64]) {
        for d in 0..self.n {
            let r = self.row_of(d);
            self.u[r] = u[d];
            self.v[r] = v[d];
            self.f[r] = f[d];
        }
        self.tmp.copy_from_slice(&self.f);
        self.k.mul_add(-1.0, &self.u, &mut self.tmp);
        self.c.mul_add(-1.0, &self.v, &mut self.tmp);
        for i in 0..self.n {
            self.a[i] = self.tmp[i] / self.m[i];
        }
    }

    /// Half-bandwidth of the factorised step matrix.
    pub fn half_bandwidth(&self) -> usize {
        self.factor.half_bandwidth()
    }

    /// Displacement of DOF `d` at the last completed step.
    #[inline]
    pub fn displacement(&self, d: usize) -> f64 {
        self.u[self.row_of(d)]
    }

    /// Velocity of DOF `d` at the last completed step.
    #[inline]
    pub fn velocity(&self, d: usize) -> f64 {
        self.v[self.row_of(d)]
    }

    /// Solves the coming step for the known force (`y₀`, the step's displacement without the
    /// loads still to be found).
    pub fn begin_step(&mut self) {
        let (n, h, al, be, ga) = (self.n, self.h, self.alpha, self.beta, self.gamma);
        // rhs = (1+α) f_base − α f + α (K u + C v) + M ũ/(βh²) + (1+α) C (γ/(βh) ũ − ṽ),
        // with ũ = u + h v + h²(½ − β) a and ṽ = v + h (1 − γ) a.
        let (c1, c2, c3) = (ga / (be * h), h * (1.0 - ga), h * h * (0.5 - be));
        let inv_bh2 = 1.0 / (be * h * h);
        let (rhs, vel) = (&mut self.y0, &mut self.tmp);
        for i in 0..n {
            let ut = self.u[i] + h * self.v[i] + c3 * self.a[i];
            let vt = self.v[i] + c2 * self.a[i];
            rhs[i] = (1.0 + al) * self.f_base[i] + self.m[i] * ut * inv_bh2;
            vel[i] = c1 * ut - vt;
        }
        self.c.mul_add(1.0 + al, vel, rhs);
        if al != 0.0 {
            for i in 0..n {
                rhs[i] -= al * self.f[i];
            }
            self.k.mul_add(al, &self.u, rhs);
            self.c.mul_add(al, &self.v, rhs);
        }
        self.factor.solve(rhs);
    }

    /// `y₀` of DOF `d`, after [`begin_step`](Self::begin_step).
    #[inline]
    pub fn free(&self, d: usize) -> f64 {
        self.y0[self.row_of(d)]
    }

    /// The step's displacement per unit force on DOF `d` (in rows, for
    /// [`finish_step`](Self::finish_step)), written into `out`: `(1 + α) A⁻¹ e_d`. It depends on
    /// the DOF only, so it can be kept over the steps.
    pub fn unit_response_into(&self, d: usize, out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.n, 0.0);
        out[self.row_of(d)] = 1.0 + self.alpha;
        self.factor.solve(out);
    }

    /// Completes the step begun by [`begin_step`](Self::begin_step) with the found forces
    /// `(dof, force, unit response of dof)`: `u₊ = y₀ + Σ force · response`, the Newmark
    /// velocity and acceleration, and the step's force `f_base + Σ force · e_dof`.
    pub fn finish_step<'a, I>(&mut self, loads: I)
    where
        I: IntoIterator<Item = (usize, f64, &'a [f64])> + Clone,
    {
        let (n, h, be, ga) = (self.n, self.h, self.beta, self.gamma);
        for (_, f, resp) in loads.clone() {
            for (y, r) in self.y0.iter_mut().zip(resp) {
                *y += f * r;
            }
        }
        let (c2, c3) = (h * (1.0 - ga), h * h * (0.5 - be));
        let inv_bh2 = 1.0 / (be * h * h);
        for i in 0..n {
            let un = self.y0[i];
            let ut = self.u[i] + h * self.v[i] + c3 * self.a[i];
            let an = (un - ut) * inv_bh2;
            self.v[i] += c2 * self.a[i] + h * ga * an;
            self.a[i] = an;
            self.u[i] = un;
        }
        if self.alpha != 0.0 {
            self.f.copy_from_slice(&self.f_base);
            for (d, f, _) in loads {
                let r = self.row_of(d);
                self.f[r] += f;
            }
        }
    }

    /// `½ vᵀ M v + ½ uᵀ K u − f_baseᵀ u` of the last completed step (the energy of a system
    /// under its constant base force).
    pub fn energy(&self) -> f64 {
        let kinetic: f64 = self
            .v
            .iter()
            .zip(&self.m)
            .map(|(v, m)| m * v * v)
            .sum::<f64>();
        let work: f64 = self.f_base.iter().zip(&self.u).map(|(f, u)| f * u).sum();
        0.5 * kinetic + 0.5 * self.k.quadratic(&self.u) - work
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of masses and springs, fixed at one end, with dashpots to ground.
    struct Chain {
        m: Vec<f64>,
        k: f64,
        c: f64,
    }

    impl SecondOrderSystem for Chain {
        fn ndofs(&self) -> usize {
            self.m.len()
        }
        fn lumped_mass(&self) -> &[f64] {
            &self.m
        }
        fn internal_force_into(&self, u: &[f64], v: &[f64], f: &mut [f64]) {
            f.fill(0.0);
            for &(i, j, x) in &self.stiffness_triplets() {
                f[i] += x * u[j];
            }
            for &(i, j, x) in &self.damping_triplets() {
                f[i] += x * v[j];
            }
        }
        fn stiffness_triplets(&self) -> Vec<(usize, usize, f64)> {
            let n = self.m.len();
            let mut t = vec![(0, 0, self.k)];
            for i in 0..n - 1 {
                t.extend([
                    (i, i, self.k),
                    (i + 1, i + 1, self.k),
                    (i, i + 1, -self.k),
                    (i + 1, i, -self.k),
                ]);
            }
            t
        }
        fn damping_triplets(&self) -> Vec<(usize, usize, f64)> {
            (0..self.m.len()).map(|i| (i, i, self.c)).collect()
        }
        fn max_eigenvalue_bound(&self) -> f64 {
            4.0 * self.k / self.m.iter().cloned().fold(f64::INFINITY, f64::min)
        }
    }

    fn chain(c: f64) -> Chain {
        Chain {
            m: (0..12).map(|i| 1.0 + 0.1 * i as f64).collect(),
            k: 1.0e4,
            c,
        }
    }

    fn natural(n: usize) -> Vec<usize> {
        (0..n).collect()
    }

    /// Average acceleration keeps the energy of an undamped system under a constant force to
    /// round-off, at a step far above the explicit limit.
    #[test]
    fn average_acceleration_conserves_the_undamped_energy() {
        let sys = chain(0.0);
        let n = sys.ndofs();
        // Reverse order: the factor's ordering must not matter.
        let order: Vec<usize> = (0..n).rev().collect();
        let mut nm = Newmark::new(&sys, &order, 0.05, 0.0).unwrap();
        let f: Vec<f64> = (0..n)
            .map(|i| if i == n - 1 { -3.0 } else { 0.0 })
            .collect();
        let u0: Vec<f64> = (0..n).map(|i| 1e-3 * (i as f64).sin()).collect();
        nm.set_base_force(&f);
        nm.set_state(&u0, &vec![0.0; n], &f);
        let e0 = nm.energy();
        let mut worst: f64 = 0.0;
        for _ in 0..2000 {
            nm.begin_step();
            nm.finish_step([]);
            worst = worst.max((nm.energy() - e0).abs());
        }
        assert!(
            worst <= 1e-12 * e0.abs(),
            "energy drift {worst:e} of {e0:e}"
        );
    }

    /// A load amplitude found after the solve gives the same step as the load applied up front,
    /// with and without HHT damping.
    #[test]
    fn a_load_found_after_the_solve_equals_the_same_load_given() {
        for alpha in [0.0, -0.1, -1.0 / 3.0] {
            let sys = chain(2.0);
            let n = sys.ndofs();
            let load: Vec<(usize, f64)> = vec![(4, -0.3), (5, -0.7)];
            let mut a = Newmark::new(&sys, &natural(n), 1e-3, alpha).unwrap();
            let mut b = a.clone();
            let zero = vec![0.0; n];
            a.set_state(&zero, &zero, &zero);
            b.set_state(&zero, &zero, &zero);
            let resp: Vec<Vec<f64>> = load
                .iter()
                .map(|&(d, _)| {
                    let mut r = Vec::new();
                    a.unit_response_into(d, &mut r);
                    r
                })
                .collect();
            for step in 0..50 {
                let amp = 10.0 * (0.1 * step as f64).cos();
                a.begin_step();
                let loads: Vec<(usize, f64, &[f64])> = load
                    .iter()
                    .zip(&resp)
                    .map(|(&(d, g), r)| (d, amp * g, r.as_slice()))
                    .collect();
                a.finish_step(loads.iter().copied());
                let mut f = zero.clone();
                for &(d, g) in &load {
                    f[d] += amp * g;
                }
                b.set_base_force(&f);
                b.begin_step();
                b.finish_step([]);
            }
            for d in 0..n {
                let (x, y) = (a.displacement(d), b.displacement(d));
                assert!(
                    (x - y).abs() <= 1e-12 * y.abs().max(1e-6),
                    "α {alpha}: {x} vs {y}"
                );
            }
        }
    }

    /// Second order in the step: the error of a free vibration falls 4× when the step halves
    /// (α = 0 and α = −0.1), and α < 0 dissipates.
    #[test]
    fn second_order_in_the_step_and_hht_dissipates() {
        // One mass on one spring: ω = 100 rad/s, u = cos ωt.
        let sys = Chain {
            m: vec![1.0],
            k: 1.0e4,
            c: 0.0,
        };
        let run = |h: f64, alpha: f64| -> (f64, f64) {
            let mut nm = Newmark::new(&sys, &[0], h, alpha).unwrap();
            nm.set_state(&[1.0], &[0.0], &[0.0]);
            let steps = (0.2 / h).round() as usize;
            for _ in 0..steps {
                nm.begin_step();
                nm.finish_step([]);
            }
            (
                (nm.displacement(0) - (100.0_f64 * 0.2).cos()).abs(),
                nm.energy(),
            )
        };
        for alpha in [0.0, -0.1] {
            let (e1, _) = run(1e-3, alpha);
            let (e2, _) = run(5e-4, alpha);
            let rate = (e1 / e2).log2();
            assert!((rate - 2.0).abs() < 0.15, "α {alpha}: rate {rate}");
        }
        let (_, kept) = run(1e-3, 0.0);
        let (_, damped) = run(1e-3, -0.3);
        assert!((kept - 0.5e4).abs() < 1e-9 * 0.5e4);
        assert!(damped < 0.999 * kept, "HHT kept {damped} of {kept}");
    }
}
