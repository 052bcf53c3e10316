//! The bogie frame of the two-wheel vehicle: a Timoshenko beam of circular section (the
//! CW-200 frame of the study's Table 5: 3.2 m, r = 0.109 m, E = 200 GPa, ν = 0.28,
//! ρ = 4540.4 kg/m³, 545 kg), discretised with the same two-node element as the rail (linear
//! deflection and rotation, one-point shear, lumped translational and rotary inertia).
//!
//! This module builds the frame and its modes; the wheels, primary and secondary suspensions
//! and the car body are attached to it by the two-wheel vehicle.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use crate::track::beam::element::TimoshenkoSection;

/// Frame geometry and material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameData {
    /// Length [m].
    pub length: f64,
    /// Radius of the solid circular section [m].
    pub radius: f64,
    /// Young's modulus [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio [-].
    pub poisson_ratio: f64,
    /// Density [kg/m³].
    pub density: f64,
    /// Elements along the frame.
    pub elements: usize,
}

impl Default for FrameData {
    /// The study's CW-200 frame on 64 elements (5 cm).
    fn default() -> Self {
        Self {
            length: 3.2,
            radius: 0.109,
            youngs_modulus: 200e9,
            poisson_ratio: 0.28,
            density: 4540.4,
            elements: 64,
        }
    }
}

impl FrameData {
    /// Shear coefficient of a solid circle, κ = 6(1 + ν)/(7 + 6ν) (Cowper 1966).
    pub fn shear_coefficient(&self) -> f64 {
        let nu = self.poisson_ratio;
        6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)
    }

    /// Section properties: EI, κGA, ρA, ρI.
    pub fn section(&self) -> TimoshenkoSection {
        let r = self.radius;
        let a = std::f64::consts::PI * r * r;
        let i = std::f64::consts::PI * r.powi(4) / 4.0;
        let g = self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio));
        TimoshenkoSection {
            ei: self.youngs_modulus * i,
            kga: self.shear_coefficient() * g * a,
            rho_a: self.density * a,
            rho_i: self.density * i,
        }
    }

    /// Mass ρAL [kg].
    pub fn mass(&self) -> f64 {
        self.section().rho_a * self.length
    }

    /// First bending frequency of the frame simply supported at its ends by Euler–Bernoulli
    /// theory, π/(2L²)·√(EI/ρA) [Hz].
    pub fn euler_bernoulli_pinned_frequency(&self) -> f64 {
        let s = self.section();
        std::f64::consts::PI / (2.0 * self.length.powi(2)) * (s.ei / s.rho_a).sqrt()
    }

    /// First bending frequency of the free-free frame by Euler–Bernoulli theory,
    /// (β₁L)²/(2πL²)·√(EI/ρA) with β₁L = 4.730041 [Hz].
    pub fn euler_bernoulli_free_frequency(&self) -> f64 {
        let s = self.section();
        let bl: f64 = 4.730_040_744_862_704;
        bl * bl / (2.0 * std::f64::consts::PI * self.length.powi(2)) * (s.ei / s.rho_a).sqrt()
    }
}

/// How the frame is held for a modal analysis.
#[derive(Debug, Clone, PartialEq)]
pub enum Support {
    /// Free in space (two rigid-body modes at 0 Hz).
    Free,
    /// Deflection fixed at both ends, rotation free.
    PinnedEnds,
    /// Vertical springs to ground [N/m] at positions [m] from the frame centre (e.g. the primary
    /// suspensions over the wheels at ±1.25 m, the wheels held still).
    Springs(Vec<(f64, f64)>),
}

/// The discretised frame: nodes from −L/2 to L/2, DOFs (w, θ) per node.
#[derive(Debug, Clone)]
pub struct BogieFrame {
    data: FrameData,
    section: TimoshenkoSection,
    h: f64,
}

impl BogieFrame {
    /// Builds the frame of `data` (at least 2 elements).
    pub fn new(data: FrameData) -> Self {
        let n = data.elements.max(2);
        Self {
            data: FrameData {
                elements: n,
                ..data
            },
            section: data.section(),
            h: data.length / n as f64,
        }
    }

    /// Nodes along the frame.
    pub fn n_nodes(&self) -> usize {
        self.data.elements + 1
    }

    /// Position of node `i` from the frame centre [m].
    pub fn node_x(&self, i: usize) -> f64 {
        -0.5 * self.data.length + i as f64 * self.h
    }

    /// The node nearest to `x` [m from the centre].
    pub fn nearest_node(&self, x: f64) -> usize {
        (((x + 0.5 * self.data.length) / self.h).round().max(0.0) as usize).min(self.n_nodes() - 1)
    }

    /// Assembled stiffness matrix, DOFs (w₀, θ₀, w₁, θ₁, …).
    pub fn stiffness(&self) -> DMatrix<f64> {
        let nd = 2 * self.n_nodes();
        let ke = self.section.stiffness(self.h);
        let mut k = DMatrix::zeros(nd, nd);
        for e in 0..self.data.elements {
            for a in 0..4 {
                for b in 0..4 {
                    k[(2 * e + a, 2 * e + b)] += ke[(a, b)];
                }
            }
        }
        k
    }

    /// Lumped mass, one entry per DOF.
    pub fn lumped_mass(&self) -> DVector<f64> {
        let me = self.section.lumped_mass(self.h);
        let mut m = DVector::zeros(2 * self.n_nodes());
        for e in 0..self.data.elements {
            for a in 0..4 {
                m[2 * e + a] += me[a];
            }
        }
        m
    }

    /// Natural frequencies [Hz], ascending, for the frame held by `support`.
    pub fn frequencies(&self, support: &Support) -> Vec<f64> {
        let mut k = self.stiffness();
        let m = self.lumped_mass();
        let mut fixed = Vec::new();
        match support {
            Support::Free => {}
            Support::PinnedEnds => fixed.extend([0, 2 * (self.n_nodes() - 1)]),
            Support::Springs(springs) => {
                for &(x, ks) in springs {
                    let i = self.nearest_node(x);
                    k[(2 * i, 2 * i)] += ks;
                }
            }
        }
        let free: Vec<usize> = (0..m.len()).filter(|d| !fixed.contains(d)).collect();
        let n = free.len();
        // M^{-1/2} K M^{-1/2}: symmetric, same eigenvalues ω².
        let a = DMatrix::from_fn(n, n, |r, c| {
            k[(free[r], free[c])] / (m[free[r]] * m[free[c]]).sqrt()
        });
        let mut w2: Vec<f64> = SymmetricEigen::new(a).eigenvalues.iter().copied().collect();
        w2.sort_by(f64::total_cmp);
        w2.iter()
            .map(|&l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect()
    }

    /// The first bending frequency [Hz] for `support` (the first non-rigid mode: the third of
    /// a free frame, the first otherwise).
    pub fn first_bending_frequency(&self, support: &Support) -> f64 {
        let f = self.frequencies(support);
        match support {
            Support::Free => f[2],
            _ => f[0],
        }
    }

    /// Mass of the discretised frame [kg] (the sum of its lumped translational masses).
    pub fn mass(&self) -> f64 {
        self.lumped_mass().iter().step_by(2).sum()
    }

    /// Pitch inertia of the discretised frame about its centre [kg·m²]: Σ mᵢxᵢ² of the lumped
    /// masses plus their rotary inertia.
    pub fn pitch_inertia(&self) -> f64 {
        let m = self.lumped_mass();
        (0..self.n_nodes())
            .map(|i| m[2 * i] * self.node_x(i).powi(2) + m[2 * i + 1])
            .sum()
    }

    /// The section used.
    pub fn section(&self) -> &TimoshenkoSection {
        &self.section
    }

    /// The frame data (with the element count actually used).
    pub fn data(&self) -> &FrameData {
        &self.data
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytical::timoshenko_span::simply_supported_omega;

    #[test]
    fn the_table_5_frame_weighs_545_kg() {
        let d = FrameData::default();
        assert!((d.mass() - 545.0).abs() < 3.0, "{} kg", d.mass());
        let f = BogieFrame::new(d);
        assert!((f.lumped_mass().iter().step_by(2).sum::<f64>() - d.mass()).abs() < 1e-9);
    }

    #[test]
    fn pinned_frame_converges_to_the_timoshenko_solution_at_second_order() {
        let d = FrameData::default();
        let s = d.section();
        let exact = simply_supported_omega(s.ei, s.kga, s.rho_a, s.rho_i, d.length, 1)
            / (2.0 * std::f64::consts::PI);
        let err = |n: usize| {
            let f = BogieFrame::new(FrameData { elements: n, ..d });
            (f.first_bending_frequency(&Support::PinnedEnds) - exact).abs() / exact
        };
        let (e16, e32, e64) = (err(16), err(32), err(64));
        let p1 = (e16 / e32).log2();
        let p2 = (e32 / e64).log2();
        assert!(
            (p1 - 2.0).abs() < 0.1 && (p2 - 2.0).abs() < 0.1,
            "orders {p1} {p2}"
        );
        assert!(e64 < 1e-3, "64 elements: {e64}");
    }

    #[test]
    fn pinned_and_free_frames_match_the_sizing_frequencies() {
        let d = FrameData::default();
        let f = BogieFrame::new(d);
        let eb_pinned = d.euler_bernoulli_pinned_frequency();
        let eb_free = d.euler_bernoulli_free_frequency();
        assert!((eb_pinned - 55.5).abs() < 0.1, "{eb_pinned}");
        assert!((eb_free - 125.8).abs() < 0.3, "{eb_free}");
        // Shear and rotary inertia lower the slender frame's frequencies by < 2 %.
        let pinned = f.first_bending_frequency(&Support::PinnedEnds);
        let free = f.first_bending_frequency(&Support::Free);
        assert!(pinned < eb_pinned && pinned > 0.99 * eb_pinned, "{pinned}");
        assert!(free < eb_free && free > 0.98 * eb_free, "{free}");
        eprintln!(
            "frame: pinned {pinned:.3} Hz (EB {eb_pinned:.3}), free-free {free:.3} Hz (EB {eb_free:.3})"
        );
        // Two rigid-body modes free-free.
        let all = f.frequencies(&Support::Free);
        assert!(all[0] < 1e-3 && all[1] < 1e-3, "{:?}", &all[..3]);
    }

    #[test]
    fn on_the_primary_suspensions_the_rigid_modes_are_bounce_and_pitch() {
        let d = FrameData::default();
        let f = BogieFrame::new(d);
        let k = 665e3;
        let springs = Support::Springs(vec![(-1.25, k), (1.25, k)]);
        let fr = f.frequencies(&springs);
        let m = d.mass();
        let j = m * d.length * d.length / 12.0;
        let two_pi = 2.0 * std::f64::consts::PI;
        let bounce = (2.0 * k / m).sqrt() / two_pi;
        let pitch = (2.0 * k * 1.25 * 1.25 / j).sqrt() / two_pi;
        assert!((fr[0] / bounce - 1.0).abs() < 0.01, "{} vs {bounce}", fr[0]);
        assert!((fr[1] / pitch - 1.0).abs() < 0.01, "{} vs {pitch}", fr[1]);
        eprintln!(
            "frame on the primary suspensions: bounce {:.3} Hz, pitch {:.3} Hz, bending {:.3} Hz",
            fr[0], fr[1], fr[2]
        );
        // The first bending mode stiffens a little over the free frame's.
        let free = f.first_bending_frequency(&Support::Free);
        assert!(
            fr[2] > free && fr[2] < 1.05 * free,
            "{} vs free {free}",
            fr[2]
        );
    }
}
