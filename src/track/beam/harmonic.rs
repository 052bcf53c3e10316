//! Harmonic response of the beam track: `(K + iωC − ω²M) u = f` for a point force, with a
//! dynamic stiffness attached at the loading point (a wheel mass, or a wheel on a contact
//! spring).
//!
//! The sleepers are condensed exactly per frequency: a rail node on a support sees
//! `k_s(ω) = k̃_p (k̃_b − ω²M_s) / (k̃_p + k̃_b − ω²M_s)` with `k̃ = k + iωc`. The rail system is
//! then block tridiagonal (2×2 blocks of w, θ per node) and is solved by block LU in O(N) per
//! frequency, exactly (no modal truncation). `tests/test_receptance.rs` checks it against faer's
//! sparse LU of the uncondensed system.

use std::any::Any;

use rustfft::num_complex::Complex64 as C;

use super::BeamTrack;
use crate::integrate::SecondOrderSystem;
use crate::track::harmonic::{HarmonicSolve, HarmonicTrack, WheelCoupling};
use crate::track::TrackError;

/// A complex 2×2 matrix `[[a, b], [c, d]]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct M2 {
    a: C,
    b: C,
    c: C,
    d: C,
}

impl M2 {
    fn real(a: f64, b: f64, c: f64, d: f64) -> Self {
        Self {
            a: C::new(a, 0.0),
            b: C::new(b, 0.0),
            c: C::new(c, 0.0),
            d: C::new(d, 0.0),
        }
    }
    fn inv(self) -> Self {
        let det = self.a * self.d - self.b * self.c;
        let r = C::new(1.0, 0.0) / det;
        Self {
            a: self.d * r,
            b: -self.b * r,
            c: -self.c * r,
            d: self.a * r,
        }
    }
    fn mul(self, o: M2) -> Self {
        Self {
            a: self.a * o.a + self.b * o.c,
            b: self.a * o.b + self.b * o.d,
            c: self.c * o.a + self.d * o.c,
            d: self.c * o.b + self.d * o.d,
        }
    }
    fn sub(self, o: M2) -> Self {
        Self {
            a: self.a - o.a,
            b: self.b - o.b,
            c: self.c - o.c,
            d: self.d - o.d,
        }
    }
    fn transpose(self) -> Self {
        Self {
            a: self.a,
            b: self.c,
            c: self.b,
            d: self.d,
        }
    }
    fn apply(self, v: [C; 2]) -> [C; 2] {
        [self.a * v[0] + self.b * v[1], self.c * v[0] + self.d * v[1]]
    }
}

/// Harmonic solver of one beam track, with its scratch (no allocation per frequency).
pub struct HarmonicSolver<'a> {
    track: &'a BeamTrack,
    /// Element blocks: `[[A, B], [Bᵀ, D]]` of the 4×4 element stiffness.
    ka: M2,
    kb: M2,
    kd: M2,
    /// Support index of each rail node (usize::MAX where there is none).
    support_of: Vec<usize>,
    /// Factored diagonal blocks (inverted) and the forward-substituted right-hand side.
    dinv: Vec<M2>,
    y: Vec<[C; 2]>,
    /// Solution: deflection and rotation per node, sleeper displacement per sleeper.
    w: Vec<C>,
    theta: Vec<C>,
    sleepers: Vec<C>,
}

impl<'a> HarmonicSolver<'a> {
    /// Solver for `track`.
    pub fn new(track: &'a BeamTrack) -> Self {
        let k = track.section().stiffness(track.element_size());
        let n = track.n_nodes();
        let mut support_of = vec![usize::MAX; n];
        for (s, &i) in track.sleeper_nodes().iter().enumerate() {
            support_of[i] = s;
        }
        Self {
            track,
            ka: M2::real(k[(0, 0)], k[(0, 1)], k[(1, 0)], k[(1, 1)]),
            kb: M2::real(k[(0, 2)], k[(0, 3)], k[(1, 2)], k[(1, 3)]),
            kd: M2::real(k[(2, 2)], k[(2, 3)], k[(3, 2)], k[(3, 3)]),
            support_of,
            dinv: vec![M2::default(); n],
            y: vec![[C::default(); 2]; n],
            w: vec![C::default(); n],
            theta: vec![C::default(); n],
            sleepers: vec![C::default(); track.n_sleepers()],
        }
    }

    /// Dynamic stiffness of one support seen by the rail [N/m] at ω [rad/s].
    pub fn support_stiffness(&self, omega: f64) -> C {
        let (kp, cp, ms, kb, cb) = self.track.support_parameters();
        let pad = C::new(kp, omega * cp);
        let below = C::new(kb - omega * omega * ms, omega * cb);
        pad * below / (pad + below)
    }

    /// Solves for a unit force (1 N, upwards) distributed with `load` weights at angular
    /// frequency `omega` [rad/s], with the dynamic stiffness `attached` [N/m] (complex) acting
    /// on the displacement seen through the same weights (a wheel sitting at the loading point).
    /// The solution is kept; read it with [`displacement`](Self::displacement) and friends.
    ///
    /// `load` must touch at most two neighbouring nodes (a point load), which keeps the system
    /// block tridiagonal.
    pub fn solve(&mut self, omega: f64, load: &[(usize, f64)], attached: C) {
        let n = self.track.n_nodes();
        let mass = self.track.lumped_mass();
        let alpha = self.track.mass_damping();
        let ks = self.support_stiffness(omega);
        let w2 = omega * omega;
        debug_assert!(load.len() <= 2);
        let weight_of = |i: usize| load.iter().find(|p| p.0 == i).map_or(0.0, |p| p.1);
        let diag = |i: usize| -> M2 {
            let mut m = M2::default();
            if i > 0 {
                m = M2 {
                    a: m.a + self.kd.a,
                    b: m.b + self.kd.b,
                    c: m.c + self.kd.c,
                    d: m.d + self.kd.d,
                };
            }
            if i + 1 < n {
                m = M2 {
                    a: m.a + self.ka.a,
                    b: m.b + self.ka.b,
                    c: m.c + self.ka.c,
                    d: m.d + self.ka.d,
                };
            }
            let inertia = |mm: f64| C::new(-w2 * mm, omega * alpha * mm);
            m.a += inertia(mass[i]);
            m.d += inertia(mass[n + i]);
            if self.support_of[i] != usize::MAX {
                m.a += ks;
            }
            let c = weight_of(i);
            if c != 0.0 {
                m.a += attached * (c * c);
            }
            m
        };
        // Upper block between nodes i and i + 1.
        let upper = |i: usize| -> M2 {
            let mut u = self.kb;
            let (ci, cj) = (weight_of(i), weight_of(i + 1));
            if ci != 0.0 && cj != 0.0 {
                u.a += attached * (ci * cj);
            }
            u
        };
        // Forward elimination.
        let mut dp = diag(0);
        self.dinv[0] = dp.inv();
        self.y[0] = [C::new(weight_of(0), 0.0), C::default()];
        for i in 1..n {
            let u = upper(i - 1);
            let l = u.transpose();
            let m = l.mul(self.dinv[i - 1]);
            dp = diag(i).sub(m.mul(u));
            self.dinv[i] = dp.inv();
            let my = m.apply(self.y[i - 1]);
            self.y[i] = [C::new(weight_of(i), 0.0) - my[0], -my[1]];
        }
        // Back substitution.
        let mut x = self.dinv[n - 1].apply(self.y[n - 1]);
        self.w[n - 1] = x[0];
        self.theta[n - 1] = x[1];
        for i in (0..n - 1).rev() {
            let ux = upper(i).apply(x);
            x = self.dinv[i].apply([self.y[i][0] - ux[0], self.y[i][1] - ux[1]]);
            self.w[i] = x[0];
            self.theta[i] = x[1];
        }
        // Sleepers: z_s = k̃_p w / (k̃_p + k̃_b − ω²M_s).
        let (kp, cp, ms, kb, cb) = self.track.support_parameters();
        let pad = C::new(kp, omega * cp);
        let below = C::new(kb - w2 * ms, omega * cb);
        for (s, &i) in self.track.sleeper_nodes().iter().enumerate() {
            self.sleepers[s] = pad * self.w[i] / (pad + below);
        }
    }

    /// Rail deflection per unit force [m/N] seen through `weights`.
    pub fn displacement(&self, weights: &[(usize, f64)]) -> C {
        weights.iter().map(|&(i, c)| self.w[i] * c).sum()
    }

    /// Rail deflection per unit force of every node [m/N].
    pub fn rail_deflection(&self) -> &[C] {
        &self.w
    }

    /// Rail rotation per unit force of every node [rad/N].
    pub fn rail_rotation(&self) -> &[C] {
        &self.theta
    }

    /// Sleeper displacement per unit force [m/N].
    pub fn sleeper_displacement(&self) -> &[C] {
        &self.sleepers
    }
}

impl HarmonicSolve for HarmonicSolver<'_> {
    fn solve(&mut self, omega: f64, load: &[(usize, f64)], attached: C) -> Result<(), TrackError> {
        HarmonicSolver::solve(self, omega, load, attached);
        Ok(())
    }

    fn displacement(&self, weights: &[(usize, f64)]) -> C {
        HarmonicSolver::displacement(self, weights)
    }
}

/// The beam in the frequency domain: the load point as requested, the point-load contact
/// weights, the wheel's dynamic stiffness in every solve.
impl HarmonicTrack for BeamTrack {
    fn load_point(&self, x: f64) -> f64 {
        x
    }

    fn weights(&self, x: f64) -> Result<Vec<(usize, f64)>, TrackError> {
        let mut w = Vec::new();
        self.contact_weights_into(x, 0.0, &mut w);
        Ok(w)
    }

    fn solver(&self) -> Box<dyn HarmonicSolve + '_> {
        Box::new(HarmonicSolver::new(self))
    }

    fn nodes(&self) -> usize {
        self.n_nodes()
    }

    fn wheel_coupling(&self) -> WheelCoupling {
        WheelCoupling::InSolve
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}
