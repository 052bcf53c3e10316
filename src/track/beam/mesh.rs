//! The beam track's mesh and assembly: a Timoshenko rail on discrete supports (rail pad spring and dashpot, sleeper
//! mass, ballast spring and dashpot), meshed with equal two-node elements.
//!
//! DOF layout (structure of arrays): `u = [w₀ … w_{N−1}, θ₀ … θ_{N−1}, z_s₀ … z_s_{S−1}]` with
//! `N` rail nodes and `S` sleepers. x runs along the rail, z up; the first sleeper is at x = 0.

pub use super::element::TimoshenkoSection;
use crate::config::whole_divisions as config_whole_divisions;
use crate::config::ConfigError;
use crate::config::{RunConfig, TrackConfig};
use crate::integrate::banded::{BandedCholesky, BandedError};
use crate::integrate::StaticSolveError;

use crate::integrate::SecondOrderSystem;
use crate::track::{RailPoint, TrackModel};

/// Coefficients of the rail stencil, shared by the element loop and the explicit kernel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RailCoefficients {
    /// Element length h [m].
    pub h: f64,
    /// κGA/h [N/m].
    pub kga_over_h: f64,
    /// κGA/2 [N].
    pub kga_half: f64,
    /// EI/h [N·m].
    pub ei_over_h: f64,
    /// h/2 [m].
    pub half_h: f64,
}

/// The discretised beam track.
#[derive(Debug, Clone)]
pub struct BeamTrack {
    section: TimoshenkoSection,
    coeffs: RailCoefficients,
    /// Number of rail nodes.
    n_nodes: usize,
    /// x of rail node 0 [m] (−overhang).
    x_first: f64,
    /// Rail node index of each sleeper.
    sleeper_nodes: Vec<usize>,
    /// Sleeper spacing [m].
    spacing: f64,
    pad_stiffness: f64,
    pad_damping: f64,
    sleeper_mass: f64,
    ballast_stiffness: f64,
    ballast_damping: f64,
    mass_damping: f64,
    /// Lumped mass of every DOF.
    mass: Vec<f64>,
}

impl BeamTrack {
    /// Builds the track of a validated configuration.
    pub fn new(cfg: &TrackConfig) -> Result<Self, ConfigError> {
        let r = &cfg.rail;
        let s = &cfg.support;
        let h = cfg.mesh.element_size;
        let per_bay = config_whole_divisions(s.sleeper_spacing, h).ok_or_else(|| {
            ConfigError::range(
                "track.mesh.element_size",
                h,
                "a size that divides track.support.sleeper_spacing into whole elements",
            )
        })?;
        let h = s.sleeper_spacing / per_bay as f64;
        let over = if s.overhang > 0.0 {
            config_whole_divisions(s.overhang, h).ok_or_else(|| {
                ConfigError::range(
                    "track.support.overhang",
                    s.overhang,
                    "a whole multiple of track.mesh.element_size",
                )
            })?
        } else {
            0
        };
        let n_elements = per_bay * s.bays + 2 * over;
        let n_nodes = n_elements + 1;
        let section = TimoshenkoSection {
            ei: r.youngs_modulus * r.second_moment,
            kga: r.shear_coefficient * r.shear_modulus * r.area,
            rho_a: r.density * r.area,
            rho_i: r.density * r.second_moment,
        };
        let coeffs = RailCoefficients {
            h,
            kga_over_h: section.kga / h,
            kga_half: 0.5 * section.kga,
            ei_over_h: section.ei / h,
            half_h: 0.5 * h,
        };
        let sleeper_nodes: Vec<usize> = (0..=s.bays).map(|k| over + k * per_bay).collect();
        let n_sleepers = sleeper_nodes.len();
        let mut mass = vec![0.0; 2 * n_nodes + n_sleepers];
        let me = section.lumped_mass(h);
        for e in 0..n_elements {
            mass[e] += me[0];
            mass[e + 1] += me[2];
            mass[n_nodes + e] += me[1];
            mass[n_nodes + e + 1] += me[3];
        }
        for k in 0..n_sleepers {
            mass[2 * n_nodes + k] = s.sleeper_mass;
        }
        Ok(Self {
            section,
            coeffs,
            n_nodes,
            x_first: -(over as f64) * h,
            sleeper_nodes,
            spacing: s.sleeper_spacing,
            pad_stiffness: s.pad_stiffness,
            pad_damping: s.pad_damping,
            sleeper_mass: s.sleeper_mass,
            ballast_stiffness: s.ballast_stiffness,
            ballast_damping: s.ballast_damping,
            mass_damping: r.mass_damping,
            mass,
        })
    }

    /// Builds the track of a whole run configuration.
    pub fn from_run_config(cfg: &RunConfig) -> Result<Self, ConfigError> {
        Self::new(&cfg.track)
    }

    /// Number of rail nodes.
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }

    /// Number of rail elements.
    pub fn n_elements(&self) -> usize {
        self.n_nodes - 1
    }

    /// Number of sleepers.
    pub fn n_sleepers(&self) -> usize {
        self.sleeper_nodes.len()
    }

    /// Rail node index of each sleeper.
    pub fn sleeper_nodes(&self) -> &[usize] {
        &self.sleeper_nodes
    }

    /// Element length h [m].
    pub fn element_size(&self) -> f64 {
        self.coeffs.h
    }

    /// Sleeper spacing d [m].
    pub fn sleeper_spacing(&self) -> f64 {
        self.spacing
    }

    /// x of rail node `i` [m].
    pub fn node_x(&self, i: usize) -> f64 {
        self.x_first + i as f64 * self.coeffs.h
    }

    /// Rail section data.
    pub fn section(&self) -> &TimoshenkoSection {
        &self.section
    }

    /// Stencil coefficients.
    pub fn coefficients(&self) -> &RailCoefficients {
        &self.coeffs
    }

    /// Pad stiffness, pad damping, sleeper mass, ballast stiffness, ballast damping.
    pub fn support_parameters(&self) -> (f64, f64, f64, f64, f64) {
        (
            self.pad_stiffness,
            self.pad_damping,
            self.sleeper_mass,
            self.ballast_stiffness,
            self.ballast_damping,
        )
    }

    /// Mass-proportional rail damping α [1/s].
    pub fn mass_damping(&self) -> f64 {
        self.mass_damping
    }

    /// Element index and local coordinate ξ ∈ [0, 1] of position `x` (clamped to the rail).
    #[inline]
    pub fn locate(&self, x: f64) -> (usize, f64) {
        let s = (x - self.x_first) / self.coeffs.h;
        let ne = self.n_nodes - 1;
        let e = (s.floor().max(0.0) as usize).min(ne - 1);
        let xi = (s - e as f64).clamp(0.0, 1.0);
        (e, xi)
    }

    /// Contact weights of a wheel at `x` [m] whose load is spread uniformly over a patch of
    /// length `patch` [m] (0 for a point load): pairs `(node, weight)` with weights summing to
    /// 1, such that the rail displacement seen by the wheel is `Σ weight·w_node` and the wheel
    /// load `F` puts `weight·F` on each node (work-consistent). Written into `out` (cleared).
    ///
    /// The weights are integrals of the linear shape functions over the patch, so a point load
    /// gets `(1 − ξ, ξ)` on its element, and a patch spanning elements gets the exact integral
    /// of each node's hat function. A patch reaching past a rail end is cut at the end.
    pub fn contact_weights_into(&self, x: f64, patch: f64, out: &mut Vec<(usize, f64)>) {
        out.clear();
        if patch <= 0.0 {
            let (e, xi) = self.locate(x);
            out.push((e, 1.0 - xi));
            out.push((e + 1, xi));
            return;
        }
        let h = self.coeffs.h;
        let (x_min, x_max) = self.rail_extent();
        let lo = (x - 0.5 * patch).max(x_min);
        let hi = (x + 0.5 * patch).min(x_max);
        if hi <= lo {
            let (e, xi) = self.locate(x);
            out.push((e, 1.0 - xi));
            out.push((e + 1, xi));
            return;
        }
        let scale = h / (hi - lo);
        let (e_lo, _) = self.locate(lo);
        let (e_hi, _) = self.locate(hi);
        for e in e_lo..=e_hi {
            let x0 = self.node_x(e);
            let a = ((lo - x0) / h).clamp(0.0, 1.0);
            let b = ((hi - x0) / h).clamp(0.0, 1.0);
            if b <= a {
                continue;
            }
            // ∫ N₁ dξ = [ξ − ξ²/2], ∫ N₂ dξ = [ξ²/2] over [a, b].
            let n2 = 0.5 * (b * b - a * a);
            let n1 = (b - a) - n2;
            match out.last_mut() {
                Some(last) if last.0 == e => last.1 += n1 * scale,
                _ => out.push((e, n1 * scale)),
            }
            out.push((e + 1, n2 * scale));
        }
    }

    /// Rail extent `[x_min, x_max]` [m].
    pub fn rail_extent(&self) -> (f64, f64) {
        (self.x_first, self.node_x(self.n_nodes - 1))
    }

    /// Gravity load vector [N] for acceleration `g` [m/s²] (downwards on every mass).
    pub fn gravity_load(&self, g: f64) -> Vec<f64> {
        let n = self.n_nodes;
        let mut f = vec![0.0; self.ndofs()];
        for i in 0..n {
            f[i] = -self.mass[i] * g;
        }
        for k in 0..self.n_sleepers() {
            f[2 * n + k] = -self.mass[2 * n + k] * g;
        }
        f
    }

    /// Static displacement `K⁻¹ f` by a banded Cholesky factorisation in the
    /// [`banded_ordering`](Self::banded_ordering) (half-bandwidth 4: about a millisecond on the
    /// default mesh, where a general sparse factorisation with its fill-reducing ordering takes
    /// tens).
    pub fn static_solve(&self, f: &[f64]) -> Result<Vec<f64>, StaticSolveError> {
        let n = self.ndofs();
        if f.len() != n {
            return Err(StaticSolveError::Assembly(format!(
                "{} loads for {n} DOFs",
                f.len()
            )));
        }
        let order = self.banded_ordering();
        let k =
            BandedCholesky::factor(n, &self.stiffness_triplets(), &order).map_err(|e| match e {
                BandedError::Structure(s) => StaticSolveError::Assembly(s),
                e @ BandedError::NotPositiveDefinite { .. } => {
                    StaticSolveError::Factorisation(e.to_string())
                }
            })?;
        let mut x = vec![0.0; n];
        for (d, &fd) in f.iter().enumerate() {
            x[order[d]] = fd;
        }
        k.solve(&mut x);
        Ok(order.iter().map(|&r| x[r]).collect())
    }

    /// The banded ordering of the DOFs: node by node, `w_i`, `θ_i`, then the sleeper under
    /// node i (`row_of[dof]`). Stiffness, damping and mass then have half-bandwidth 4.
    pub fn banded_ordering(&self) -> Vec<usize> {
        let n = self.n_nodes;
        let mut sleeper_at = vec![usize::MAX; n];
        for (q, &i) in self.sleeper_nodes.iter().enumerate() {
            sleeper_at[i] = q;
        }
        let mut row_of = vec![0; self.ndofs()];
        let mut row = 0;
        for i in 0..n {
            row_of[i] = row;
            row_of[n + i] = row + 1;
            row += 2;
            if sleeper_at[i] != usize::MAX {
                row_of[2 * n + sleeper_at[i]] = row;
                row += 1;
            }
        }
        row_of
    }

    /// Static vertical stiffness of one support, pad and ballast in series [N/m].
    pub fn support_series_stiffness(&self) -> f64 {
        let (kp, kb) = (self.pad_stiffness, self.ballast_stiffness);
        kp * kb / (kp + kb)
    }
}

impl SecondOrderSystem for BeamTrack {
    fn ndofs(&self) -> usize {
        2 * self.n_nodes + self.sleeper_nodes.len()
    }

    fn lumped_mass(&self) -> &[f64] {
        &self.mass
    }

    fn internal_force_into(&self, u: &[f64], v: &[f64], f: &mut [f64]) {
        let n = self.n_nodes;
        let c = &self.coeffs;
        f.fill(0.0);
        let (w, rest) = u.split_at(n);
        let (t, zs) = rest.split_at(n);
        for e in 0..n - 1 {
            let q = c.kga_over_h * (w[e + 1] - w[e]) - c.kga_half * (t[e] + t[e + 1]);
            let m = c.ei_over_h * (t[e + 1] - t[e]);
            f[e] -= q;
            f[e + 1] += q;
            f[n + e] -= m + c.half_h * q;
            f[n + e + 1] += m - c.half_h * q;
        }
        for (k, &i) in self.sleeper_nodes.iter().enumerate() {
            let s = 2 * n + k;
            let pad = self.pad_stiffness * (w[i] - zs[k]) + self.pad_damping * (v[i] - v[s]);
            f[i] += pad;
            f[s] += -pad + self.ballast_stiffness * zs[k] + self.ballast_damping * v[s];
        }
        if self.mass_damping > 0.0 {
            for i in 0..2 * n {
                f[i] += self.mass_damping * self.mass[i] * v[i];
            }
        }
    }

    fn stiffness_triplets(&self) -> Vec<(usize, usize, f64)> {
        let n = self.n_nodes;
        let ke = self.section.stiffness(self.coeffs.h);
        let mut t = Vec::with_capacity(16 * (n - 1) + 4 * self.n_sleepers());
        for e in 0..n - 1 {
            let dofs = [e, n + e, e + 1, n + e + 1];
            for a in 0..4 {
                for b in 0..4 {
                    t.push((dofs[a], dofs[b], ke[(a, b)]));
                }
            }
        }
        for (k, &i) in self.sleeper_nodes.iter().enumerate() {
            let s = 2 * n + k;
            let kp = self.pad_stiffness;
            t.push((i, i, kp));
            t.push((i, s, -kp));
            t.push((s, i, -kp));
            t.push((s, s, kp + self.ballast_stiffness));
        }
        t
    }

    fn damping_triplets(&self) -> Vec<(usize, usize, f64)> {
        let n = self.n_nodes;
        let mut t = Vec::new();
        for (k, &i) in self.sleeper_nodes.iter().enumerate() {
            let s = 2 * n + k;
            let cp = self.pad_damping;
            t.push((i, i, cp));
            t.push((i, s, -cp));
            t.push((s, i, -cp));
            t.push((s, s, cp + self.ballast_damping));
        }
        if self.mass_damping > 0.0 {
            for i in 0..2 * n {
                t.push((i, i, self.mass_damping * self.mass[i]));
            }
        }
        t
    }

    fn max_eigenvalue_bound(&self) -> f64 {
        // Weyl: λmax(A + B) ≤ λmax(A) + λmax(B) for the mass-scaled beam part A and support
        // springs B. A is bounded by the element eigenvalue theorem; B by Gershgorin rows.
        let beam = self.section.max_eigenvalue(self.coeffs.h);
        let m_rail = self
            .sleeper_nodes
            .iter()
            .map(|&i| self.mass[i])
            .fold(f64::INFINITY, f64::min);
        let ms = self.sleeper_mass;
        let kp = self.pad_stiffness;
        let kb = self.ballast_stiffness;
        let cross = kp / (m_rail * ms).sqrt();
        let rail_row = kp / m_rail + cross;
        let sleeper_row = (kp + kb) / ms + cross;
        beam + rail_row.max(sleeper_row)
    }
}

impl TrackModel for BeamTrack {
    fn rail_kinematics_at(&self, x: f64, u: &[f64], v: &[f64]) -> RailPoint {
        let (e, xi) = self.locate(x);
        RailPoint {
            z: (1.0 - xi) * u[e] + xi * u[e + 1],
            vz: (1.0 - xi) * v[e] + xi * v[e + 1],
        }
    }

    fn scatter_vertical_load_into(&self, x: f64, load: f64, f_ext: &mut [f64]) {
        let (e, xi) = self.locate(x);
        f_ext[e] += (1.0 - xi) * load;
        f_ext[e + 1] += xi * load;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_track(h: f64) -> BeamTrack {
        let mut cfg = TrackConfig::default();
        cfg.support.bays = 8;
        cfg.mesh.element_size = h;
        BeamTrack::new(&cfg).expect("valid track")
    }

    #[test]
    fn stencil_internal_force_matches_assembled_stiffness() {
        let track = small_track(0.0875);
        let n = track.ndofs();
        // Deterministic pseudo-random displacements.
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let u: Vec<f64> = (0..n).map(|_| rnd() * 1e-3).collect();
        let v = vec![0.0; n];
        let mut f = vec![0.0; n];
        track.internal_force_into(&u, &v, &mut f);
        let mut g = vec![0.0; n];
        for (i, j, k) in track.stiffness_triplets() {
            g[i] += k * u[j];
        }
        let scale = g.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        for i in 0..n {
            assert!(
                (f[i] - g[i]).abs() <= 1e-10 * scale,
                "dof {i}: {} vs {}",
                f[i],
                g[i]
            );
        }
    }

    #[test]
    fn geometry_of_the_default_track() {
        let track = BeamTrack::new(&TrackConfig::default()).unwrap();
        assert_eq!(track.n_sleepers(), 70);
        assert_eq!(track.n_elements(), 69 * 160);
        assert!((track.node_x(track.n_nodes() - 1) - 48.3).abs() < 1e-9);
        assert_eq!(track.sleeper_nodes()[1], 160);
        let total: f64 = track.lumped_mass()[..track.n_nodes()].iter().sum();
        assert!((total - 7850.0 * 7.823e-3 * 48.3).abs() < 1e-9 * total);
    }

    #[test]
    fn patch_weights_sum_to_one_and_reproduce_linear_fields() {
        let track = small_track(0.004375);
        let mut w = Vec::new();
        for (x, patch) in [
            (1.4, 0.0),
            (1.4013, 0.0),
            (1.4013, 0.012),
            (2.1, 0.0131),
            (0.001, 0.01),
        ] {
            track.contact_weights_into(x, patch, &mut w);
            let sum: f64 = w.iter().map(|p| p.1).sum();
            assert!((sum - 1.0).abs() < 1e-12, "weights sum to {sum}");
            assert!(w.iter().all(|p| p.1 >= -1e-15));
            // A linear field z = x is averaged over the (cut) patch: its centre.
            let mean: f64 = w.iter().map(|&(i, c)| c * track.node_x(i)).sum();
            let (lo, hi) = ((x - 0.5 * patch).max(0.0), x + 0.5 * patch);
            let centre = if patch > 0.0 { 0.5 * (lo + hi) } else { x };
            assert!((mean - centre).abs() < 1e-12, "{mean} vs {centre}");
        }
        // A 12 mm patch on 4.375 mm elements touches 4 or 5 nodes.
        track.contact_weights_into(1.4013, 0.012, &mut w);
        assert!((4..=5).contains(&w.len()), "{w:?}");
    }

    #[test]
    fn load_scatter_is_work_consistent_with_interpolation() {
        let track = small_track(0.0875);
        let n = track.ndofs();
        let u: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let x = 2.0 * 0.7 + 0.03;
        let mut f = vec![0.0; n];
        track.scatter_vertical_load_into(x, 2.5, &mut f);
        let work: f64 = f.iter().zip(&u).map(|(a, b)| a * b).sum();
        let z = track.rail_kinematics_at(x, &u, &u).z;
        assert!((work - 2.5 * z).abs() < 1e-12);
    }
}
