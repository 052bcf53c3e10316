//! The two-wheel vehicle: two wheels, each on its primary suspension under a bogie frame
//! modelled as a Timoshenko beam, and a secondary suspension from the frame centre to the car
//! body (a sprung mass carrying the dead force).
//!
//! ```text
//!                      car body M_c, dead force W
//!                              │ secondary k₂, c₂ (frame centre)
//!     ═══════════════════════════════════════════════  frame (Timoshenko, length L)
//!            │ primary k₁, c₁                 │ primary k₁, c₁
//!            ● back wheel (x − b/2)           ● front wheel (x + b/2)
//! ```
//!
//! DOFs: `[z_front, z_back, z_body, w₀, θ₀, w₁, θ₁, …]`: the wheels' contact points, the car
//! body, then deflection and rotation of each frame node from −L/2 to L/2 (z up, from the
//! unloaded position). Suspension seats off the frame nodes take the frame's deflection by
//! linear interpolation, and their forces go back with the same weights (work-consistent).

use nalgebra::Matrix4;

use super::bogie_frame::{BogieFrame, FrameData};
use super::{gershgorin_bound, Observed, VehicleModel};
use crate::config::VehicleConfig;
use crate::integrate::SecondOrderSystem;

/// DOF of the leading (front) wheel.
pub const FRONT: usize = 0;
/// DOF of the trailing (back) wheel.
pub const BACK: usize = 1;
/// DOF of the car body.
pub const BODY: usize = 2;
/// First frame DOF.
pub const FRAME: usize = 3;

/// A seat on the frame: two frame deflection DOFs and their weights.
type Seat = [(usize, f64); 2];

/// The two-wheel vehicle.
#[derive(Debug, Clone)]
pub struct BogieVehicle {
    frame: BogieFrame,
    ke: Matrix4<f64>,
    mass: Vec<f64>,
    k1: f64,
    c1: f64,
    k2: f64,
    c2: f64,
    dead_force: f64,
    g: f64,
    offsets: [f64; 2],
    /// Seats of the front and back primaries.
    primary: [Seat; 2],
    /// Seat of the secondary.
    secondary: Seat,
    max_eigenvalue: f64,
}

impl BogieVehicle {
    /// Builds the vehicle; `g` [m/s²] is 0 without gravity.
    pub fn new(cfg: &VehicleConfig, g: f64) -> Self {
        let b = &cfg.bogie;
        let frame = BogieFrame::new(FrameData {
            length: b.frame_length,
            radius: b.frame_radius,
            youngs_modulus: b.frame_youngs_modulus,
            poisson_ratio: b.frame_poisson_ratio,
            density: b.frame_density,
            elements: b.frame_elements,
        });
        let n_el = frame.data().elements;
        let h = frame.data().length / n_el as f64;
        let ke = frame.section().stiffness(h);
        let mut mass = vec![cfg.wheel_mass, cfg.wheel_mass, cfg.sprung_mass()];
        mass.extend(frame.lumped_mass().iter());
        let seat = |x: f64| -> Seat {
            let s = ((x + 0.5 * b.frame_length) / h).clamp(0.0, n_el as f64);
            let j = (s.floor() as usize).min(n_el - 1);
            let xi = s - j as f64;
            [(FRAME + 2 * j, 1.0 - xi), (FRAME + 2 * j + 2, xi)]
        };
        let half = 0.5 * b.wheel_base;
        let mut v = Self {
            ke,
            mass,
            k1: cfg.primary_stiffness,
            c1: cfg.primary_damping,
            k2: b.secondary_stiffness,
            c2: b.secondary_damping,
            dead_force: cfg.dead_force(),
            g,
            offsets: [half, -half],
            primary: [seat(half), seat(-half)],
            secondary: seat(0.0),
            max_eigenvalue: 0.0,
            frame,
        };
        v.max_eigenvalue = gershgorin_bound(&v);
        v
    }

    /// The frame.
    pub fn frame(&self) -> &BogieFrame {
        &self.frame
    }

    /// Frame DOFs (two per node).
    fn frame_dofs(&self) -> usize {
        2 * self.frame.n_nodes()
    }

    #[inline]
    fn at(seat: &Seat, x: &[f64]) -> f64 {
        seat[0].1 * x[seat[0].0] + seat[1].1 * x[seat[1].0]
    }

    /// Adds the triplets of a spring (or dashpot) `k` between DOF `a` (weight 1) and `seat`.
    fn link_triplets(out: &mut Vec<(usize, usize, f64)>, a: usize, seat: &Seat, k: f64) {
        let terms = [(a, 1.0), (seat[0].0, -seat[0].1), (seat[1].0, -seat[1].1)];
        for &(r, wr) in &terms {
            for &(c, wc) in &terms {
                if wr != 0.0 && wc != 0.0 {
                    out.push((r, c, k * wr * wc));
                }
            }
        }
    }

    fn triplets(&self, frame: bool, primary: f64, secondary: f64) -> Vec<(usize, usize, f64)> {
        let mut t = Vec::new();
        if frame {
            for e in 0..self.frame.data().elements {
                let base = FRAME + 2 * e;
                for a in 0..4 {
                    for b in 0..4 {
                        t.push((base + a, base + b, self.ke[(a, b)]));
                    }
                }
            }
        }
        for (w, seat) in [FRONT, BACK].into_iter().zip(&self.primary) {
            Self::link_triplets(&mut t, w, seat, primary);
        }
        Self::link_triplets(&mut t, BODY, &self.secondary, secondary);
        t
    }
}

impl SecondOrderSystem for BogieVehicle {
    fn ndofs(&self) -> usize {
        FRAME + self.frame_dofs()
    }

    fn lumped_mass(&self) -> &[f64] {
        &self.mass
    }

    #[inline]
    fn internal_force_into(&self, u: &[f64], v: &[f64], f: &mut [f64]) {
        f.fill(0.0);
        // Frame: K_e u_e per element, elements overlapping by one node.
        let k = &self.ke;
        let frame_u = &u[FRAME..];
        let frame_f = &mut f[FRAME..];
        for e in 0..self.frame.data().elements {
            let b = 2 * e;
            let ue = [frame_u[b], frame_u[b + 1], frame_u[b + 2], frame_u[b + 3]];
            for a in 0..4 {
                frame_f[b + a] +=
                    k[(a, 0)] * ue[0] + k[(a, 1)] * ue[1] + k[(a, 2)] * ue[2] + k[(a, 3)] * ue[3];
            }
        }
        for (w, seat) in [FRONT, BACK].into_iter().zip(&self.primary) {
            let s = self.k1 * (u[w] - Self::at(seat, u)) + self.c1 * (v[w] - Self::at(seat, v));
            f[w] += s;
            f[seat[0].0] -= seat[0].1 * s;
            f[seat[1].0] -= seat[1].1 * s;
        }
        let seat = &self.secondary;
        let s = self.k2 * (u[BODY] - Self::at(seat, u)) + self.c2 * (v[BODY] - Self::at(seat, v));
        f[BODY] += s;
        f[seat[0].0] -= seat[0].1 * s;
        f[seat[1].0] -= seat[1].1 * s;
    }

    fn stiffness_triplets(&self) -> Vec<(usize, usize, f64)> {
        self.triplets(true, self.k1, self.k2)
    }

    fn damping_triplets(&self) -> Vec<(usize, usize, f64)> {
        self.triplets(false, self.c1, self.c2)
    }

    fn max_eigenvalue_bound(&self) -> f64 {
        self.max_eigenvalue
    }
}

impl VehicleModel for BogieVehicle {
    fn model_name(&self) -> &'static str {
        "bogie"
    }

    fn n_wheels(&self) -> usize {
        2
    }

    fn wheel_offsets(&self) -> &[f64] {
        &self.offsets
    }

    fn wheel_dof(&self, i: usize) -> usize {
        i
    }

    #[inline]
    fn external_forces_into(&self, contact: &[f64], f: &mut [f64]) {
        let g = self.g;
        f[FRONT] = contact[0] - self.mass[FRONT] * g;
        f[BACK] = contact[1] - self.mass[BACK] * g;
        f[BODY] = -self.dead_force - self.mass[BODY] * g;
        for (d, (fd, m)) in f[FRAME..].iter_mut().zip(&self.mass[FRAME..]).enumerate() {
            // Weight on the deflections; none on the rotations.
            *fd = if d % 2 == 0 { -m * g } else { 0.0 };
        }
    }

    fn observed(&self) -> Vec<Observed> {
        let seat = |name: &str, s: &Seat| Observed {
            name: name.into(),
            label: name.into(),
            weights: s.to_vec(),
        };
        let body = |name: &str, d: usize| Observed {
            name: name.into(),
            label: name.into(),
            weights: vec![(d, 1.0)],
        };
        vec![
            body("front_wheel", FRONT),
            body("back_wheel", BACK),
            seat("frame_front", &self.primary[0]),
            seat("frame_centre", &self.secondary),
            seat("frame_back", &self.primary[1]),
            body("car_body", BODY),
        ]
    }

    fn suspensions(&self) -> Vec<(String, String)> {
        ["front_primary", "back_primary", "secondary"]
            .iter()
            .map(|s| (s.to_string(), s.to_string()))
            .collect()
    }

    #[inline]
    fn suspension_forces_into(&self, u: &[f64], v: &[f64], out: &mut [f64]) {
        for (k, (w, seat)) in [FRONT, BACK].into_iter().zip(&self.primary).enumerate() {
            out[k] = -(self.k1 * (Self::at(seat, u) - u[w]) + self.c1 * (Self::at(seat, v) - v[w]));
        }
        let seat = &self.secondary;
        out[2] =
            -(self.k2 * (u[BODY] - Self::at(seat, u)) + self.c2 * (v[BODY] - Self::at(seat, v)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{VehicleConfig, VehicleModelKind};
    use crate::vehicle::wheel_dynamic_stiffness;
    use nalgebra::Complex;

    /// A frame whose pitch inertia about its centre equals m·a² (a = half the wheel base) is
    /// dynamically two point masses m/2 over the wheels; returns the config of such a frame with
    /// `e_scale`× the modulus and `k2_scale`× the secondary suspension, and m.
    fn two_mass_frame(e_scale: f64, k2_scale: f64) -> (VehicleConfig, f64) {
        let mut cfg = VehicleConfig {
            model: VehicleModelKind::Bogie,
            ..Default::default()
        };
        cfg.bogie.frame_youngs_modulus *= e_scale;
        cfg.bogie.secondary_stiffness *= k2_scale;
        cfg.bogie.secondary_damping = 0.0;
        cfg.bogie.frame_elements = 16;
        let a = 0.5 * cfg.bogie.wheel_base;
        // J(L)/m − a² by bisection on the discretised frame (lumped masses and rotary inertia).
        let base = cfg.clone();
        let excess = |len: f64| {
            let mut c = base.clone();
            c.bogie.frame_length = len;
            let v = BogieVehicle::new(&c, 0.0);
            let mass = v.frame.mass();
            (v.frame.pitch_inertia() / mass - a * a, mass)
        };
        let (mut lo, mut hi) = (2.0 * a, 4.0 * a);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if excess(mid).0 > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        cfg.bogie.frame_length = 0.5 * (lo + hi);
        let m = excess(cfg.bogie.frame_length).1;
        (cfg, m)
    }

    /// Condensed dynamic stiffness of one single wheel with sprung mass `mc` [N/m].
    fn single_wheel(cfg: &VehicleConfig, mc: f64, w: f64) -> Complex<f64> {
        let s = Complex::new(cfg.primary_stiffness, w * cfg.primary_damping);
        let m2 = Complex::new(w * w * mc, 0.0);
        -Complex::new(w * w * cfg.wheel_mass, 0.0) + s - s * s / (s - m2)
    }

    /// Largest error of the bogie's condensed dynamic stiffness against two independent
    /// wheels with sprung masses m/2, relative to the diagonal, over 2–2000 Hz.
    fn two_mass_error(e_scale: f64, k2_scale: f64) -> f64 {
        let (cfg, m) = two_mass_frame(e_scale, k2_scale);
        let v = BogieVehicle::new(&cfg, 0.0);
        let mut worst: f64 = 0.0;
        for k in 0..=60 {
            let f = 2.0 * 1000f64.powf(k as f64 / 60.0);
            let w = 2.0 * std::f64::consts::PI * f;
            let d = wheel_dynamic_stiffness(&v, w).expect("damped, regular");
            let reference = single_wheel(&cfg, 0.5 * m, w);
            for (r, c) in [(0, 0), (1, 1), (0, 1), (1, 0)] {
                let target = if r == c {
                    reference
                } else {
                    Complex::new(0.0, 0.0)
                };
                worst = worst.max((d[(r, c)] - target).norm() / reference.norm());
            }
        }
        worst
    }

    #[test]
    fn a_stiff_two_mass_frame_on_a_soft_secondary_is_two_independent_wheels() {
        // Each step: 100× stiffer frame, 100× softer secondary; the errors fall as 1/E·k₂.
        let errs: Vec<f64> = [(1.0, 1.0), (1e2, 1e-2), (1e4, 1e-4)]
            .iter()
            .map(|&(e, k)| two_mass_error(e, k))
            .collect();
        eprintln!(
            "two-mass frame: largest relative error of the wheels' dynamic stiffness {errs:?}"
        );
        for w in errs.windows(2) {
            assert!(w[1] < 0.02 * w[0], "no convergence: {errs:?}");
        }
        assert!(errs[2] < 1e-4, "{errs:?}");
    }

    #[test]
    fn wheels_held_the_vehicle_has_the_rigid_modes_and_the_frame_bending() {
        let cfg = VehicleConfig {
            model: VehicleModelKind::Bogie,
            ..Default::default()
        };
        let v = BogieVehicle::new(&cfg, 0.0);
        // Modes with both wheels fixed: K and M without the wheel rows.
        let k = {
            let n = v.ndofs();
            let mut k = nalgebra::DMatrix::<f64>::zeros(n, n);
            for (r, c, x) in v.stiffness_triplets() {
                k[(r, c)] += x;
            }
            k
        };
        let free: Vec<usize> = (BODY..v.ndofs()).collect();
        let m = &v.mass;
        let a = nalgebra::DMatrix::<f64>::from_fn(free.len(), free.len(), |r, c| {
            k[(free[r], free[c])] / (m[free[r]] * m[free[c]]).sqrt()
        });
        let mut f: Vec<f64> = a
            .symmetric_eigen()
            .eigenvalues
            .iter()
            .map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect();
        f.sort_by(f64::total_cmp);
        // Bounce of car body and frame: two masses, the secondary k₂ (in series with the
        // frame's bending flexibility between its centre and the wheels, 48EI/b³) between them
        // and 2k₁ below; pitch of the frame's lumped masses on the two primaries.
        let (mc, mb) = (cfg.sprung_mass(), v.frame.data().mass());
        let ei = v.frame.section().ei;
        let b = cfg.bogie.wheel_base;
        let k_frame = 48.0 * ei / b.powi(3);
        let k1 = 2.0 * cfg.primary_stiffness;
        let k2 = 1.0 / (1.0 / cfg.bogie.secondary_stiffness + 1.0 / k_frame);
        let tr = k2 / mc + (k1 + k2) / mb;
        let det = k1 * k2 / (mc * mb);
        let disc = (tr * tr - 4.0 * det).sqrt();
        let two_pi = 2.0 * std::f64::consts::PI;
        let body = (0.5 * (tr - disc)).sqrt() / two_pi;
        let bounce = (0.5 * (tr + disc)).sqrt() / two_pi;
        let j: f64 = (0..v.frame.n_nodes())
            .map(|i| m[FRAME + 2 * i] * v.frame.node_x(i).powi(2) + m[FRAME + 2 * i + 1])
            .sum();
        let pitch = (2.0 * cfg.primary_stiffness * 0.25 * b * b / j).sqrt() / two_pi;
        eprintln!(
            "wheels held: {:.3} Hz (body; 2-DOF {body:.3}), {:.3} Hz (bounce; {bounce:.3}), {:.3} Hz (pitch; {pitch:.3}), {:.3} Hz (first bending)",
            f[0], f[1], f[2], f[3]
        );
        assert!((f[0] / body - 1.0).abs() < 1e-3, "{} vs {body}", f[0]);
        assert!((f[1] / bounce - 1.0).abs() < 2e-3, "{} vs {bounce}", f[1]);
        assert!((f[2] / pitch - 1.0).abs() < 2e-3, "{} vs {pitch}", f[2]);
        // The frame on the primaries alone bends at 124.4 Hz; the secondary adds a little.
        let alone = v
            .frame
            .frequencies(&super::super::bogie_frame::Support::Springs(vec![
                (-1.25, cfg.primary_stiffness),
                (1.25, cfg.primary_stiffness),
            ]))[2];
        assert!((f[3] / alone - 1.0).abs() < 0.01, "{} vs {alone}", f[3]);
    }

    #[test]
    fn static_loads_are_shared_equally_and_sum_to_the_weight() {
        for g in [0.0, 9.81] {
            let cfg = VehicleConfig {
                model: VehicleModelKind::Bogie,
                ..Default::default()
            };
            let v = BogieVehicle::new(&cfg, g);
            let loads = v.static_wheel_loads();
            // Dead force plus the weight of wheels, body and frame (the rotary inertia entries
            // carry no weight).
            let weight: f64 = v
                .mass
                .iter()
                .enumerate()
                .filter(|&(d, _)| d < FRAME || (d - FRAME).is_multiple_of(2))
                .map(|(_, m)| *m)
                .sum();
            let total = cfg.dead_force() + g * weight;
            // Statics share the load exactly; the solve carries the frame's conditioning (its
            // shear stiffness κGA/h ≈ 5e10 N/m against the primaries' 6.65e5 N/m): 1e-10.
            assert!((loads[0] - loads[1]).abs() <= 1e-10 * loads[0], "{loads:?}");
            assert!(
                ((loads[0] + loads[1]) / total - 1.0).abs() < 1e-10,
                "{loads:?} vs {total}"
            );
            if g == 0.0 {
                // Each wheel carries the single-wheel case's 100 kN.
                assert!((loads[0] / 1.0e5 - 1.0).abs() < 1e-10, "{loads:?}");
            }
        }
    }
}
