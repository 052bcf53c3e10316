//! Static wheel-on-rail contact of the plane model: the deformable wheel pressed onto the
//! plane track by the dead load on its axle, frictionless or with Coulomb friction.
//!
//! Both bodies are linear, so each is condensed exactly onto its candidate contact nodes:
//! the rail by unit loads at the running-surface nodes near the wheel (sparse Cholesky of the
//! reduced track), the wheel by unit loads at its tread nodes with the axle held (the axle's
//! rigid approach δ is an unknown). A wheel node i at x_i meets the rail surface between the
//! two rail nodes around x_i (node-to-segment, linear interpolation), so with the contact
//! forces p (normal, on the wheel upwards) and q (tangential, on the wheel along +x):
//!
//! ```text
//! gap  g = g₀ − δ + (W_zz + R_zz) p + (W_zx + R_zx) q ≥ 0,   p ≥ 0,   p·g = 0,   Σ p = P
//! slip s =          (W_xz + R_xz) p + (W_xx + R_xx) q,   stick: s = 0 and |q| ≤ μ p,
//!                                                       slip:  q = −μ p sign(s)
//! ```
//!
//! with W the wheel's and R = N A Nᵀ the rail's compliance at the contact points. An active-set
//! iteration (normal and stick/slip sets) solves it exactly for this small-deformation model.

use faer::linalg::solvers::Solve;
use faer::Side;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::constraint::Reduction;
use super::track::{PlaneError, PlaneTrack, ReducedSystem, INTEGRATION};
use super::wheel::PlaneWheel;
use crate::config::RunConfig;
use crate::contact::gap::segment_parameter;
use crate::contact::Surface;

/// Result of one static contact solve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticContact {
    /// Contact element size at the running surface [m].
    pub element_size: f64,
    /// Friction coefficient used [-].
    pub friction_coefficient: f64,
    /// Axle load [N].
    pub load: f64,
    /// Position of each candidate wheel node relative to the wheel centre [m].
    pub x: Vec<f64>,
    /// Contact pressure on the rail at each candidate node [Pa] (nodal force over tributary
    /// length and contact thickness).
    pub pressure: Vec<f64>,
    /// Tangential traction on the rail [Pa].
    pub shear: Vec<f64>,
    /// Nodes in contact.
    pub contact_nodes: usize,
    /// Nodes sticking (0 without friction).
    pub stick_nodes: usize,
    /// Half-width of the contact from the outermost loaded nodes [m] (half the distance
    /// between the first unloaded nodes on either side, minus half a node spacing).
    pub half_width: f64,
    /// Largest pressure [Pa].
    pub peak_pressure: f64,
    /// Rigid approach of the axle (rail and wheel deformation together) [m].
    pub approach: f64,
    /// Active-set iterations.
    pub iterations: usize,
    /// 2D Hertz half-width a = √(4qR/(πE*)) [m].
    pub hertz_half_width: f64,
    /// 2D Hertz peak pressure p₀ = 2q/(πa) [Pa].
    pub hertz_peak_pressure: f64,
    /// Contact thickness b (the wheel rim's) [m].
    pub thickness: f64,
}

impl StaticContact {
    /// 2D Hertz pressure at `x` [Pa].
    pub fn hertz_pressure(&self, x: f64) -> f64 {
        let a = self.hertz_half_width;
        if x.abs() >= a {
            0.0
        } else {
            self.hertz_peak_pressure * (1.0 - (x / a).powi(2)).sqrt()
        }
    }
}

pub use crate::contact::hertz_line;

/// A sparse Cholesky factor of a reduced SPD system.
struct Factor {
    n: usize,
    llt: faer::sparse::linalg::solvers::Llt<usize, f64>,
}

impl Factor {
    fn new(n: usize, k: &[(usize, usize, f64)]) -> Result<Self, PlaneError> {
        let mat = crate::integrate::static_solve::sparse_from_triplets(n, k)
            .map_err(|e| PlaneError::Solve(e.to_string()))?;
        let llt = mat
            .sp_cholesky(Side::Lower)
            .map_err(|e| PlaneError::Solve(format!("the body is not held: {e:?}")))?;
        Ok(Self { n, llt })
    }

    /// Compliance at the listed DOFs: column j is the response (at the same DOFs) to a unit
    /// force at DOF j.
    fn compliance(&self, dofs: &[usize]) -> DMatrix<f64> {
        let mut rhs = faer::Mat::<f64>::zeros(self.n, dofs.len());
        for (j, &d) in dofs.iter().enumerate() {
            rhs[(d, j)] = 1.0;
        }
        self.llt.solve_in_place(rhs.as_mut());
        DMatrix::from_fn(dofs.len(), dofs.len(), |i, j| rhs[(dofs[i], j)])
    }

    /// The displacements under the loads `f`.
    fn solve(&self, f: &[f64]) -> Vec<f64> {
        let mut rhs = faer::Mat::<f64>::from_fn(self.n, 1, |i, _| f[i]);
        self.llt.solve_in_place(rhs.as_mut());
        (0..self.n).map(|i| rhs[(i, 0)]).collect()
    }
}

fn free(r: &Reduction, dof: usize) -> Result<usize, PlaneError> {
    r.free_index(dof)
        .ok_or_else(|| PlaneError::Solve(format!("contact DOF {dof} is not free")))
}

/// One wheel's part of a [`StaticSolution`].
#[derive(Debug, Clone, PartialEq)]
pub struct WheelStatic {
    /// Candidate tread nodes of the wheel mesh, by increasing x.
    pub nodes: Vec<usize>,
    /// Normal contact force on each candidate node [N] (on the wheel, upwards).
    pub normal: Vec<f64>,
    /// Tangential contact force on each candidate node [N] (on the wheel, along +x).
    pub tangential: Vec<f64>,
    /// Stick (true) or slip of each node in contact.
    pub stick: Vec<bool>,
    /// Rigid approach of the axle towards the rail [m] (the axle moves by −approach in z).
    pub approach: f64,
    /// Displacements of every wheel mesh DOF with the axle held [m] (`2·node + {0: x, 1: z}`).
    pub displacement: Vec<f64>,
}

/// The static contact of one or more wheels on the plane track: forces and fields.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticSolution {
    /// Per wheel.
    pub wheels: Vec<WheelStatic>,
    /// Track displacements of the free DOFs [m].
    pub track_displacement: Vec<f64>,
    /// Active-set iterations.
    pub iterations: usize,
}

/// Solves the static contact of `wheels` (built at their axle positions over the running
/// surface z = 0) on `track` (operators `sys`) under the axle loads `loads` [N], with friction
/// coefficient `mu`; candidate nodes within `window` [m] of each wheel centre. The rail is
/// condensed onto its running-surface nodes near the wheels (sparse Cholesky of the reduced
/// track: the wheels interact through it), each wheel onto its tread nodes with the axle held.
pub fn solve_static(
    track: &PlaneTrack,
    sys: &ReducedSystem,
    wheels: &[PlaneWheel],
    loads: &[f64],
    mu: f64,
    window: f64,
) -> Result<StaticSolution, PlaneError> {
    let nw = wheels.len();
    let h = track.contact_element_size;
    let r = &sys.reduction;
    // Rail: compliance at the running-surface nodes within the windows (+ one node margin).
    let rail_nodes: Vec<usize> = track
        .running_surface
        .iter()
        .copied()
        .filter(|&n| {
            wheels
                .iter()
                .any(|w| (track.mesh.nodes[n][0] - w.centre[0]).abs() <= window + 1.5 * h)
        })
        .collect();
    let rail = Factor::new(r.n_free(), &sys.stiffness)?;
    let mut rail_dofs = Vec::new();
    for &n in &rail_nodes {
        rail_dofs.push(free(r, 2 * n)?);
    }
    for &n in &rail_nodes {
        rail_dofs.push(free(r, 2 * n + 1)?);
    }
    let a_rail = rail.compliance(&rail_dofs);
    let nr = rail_nodes.len();

    // Wheels: axle held; all wheels have the same mesh, so one factor serves them all.
    let mut wc = wheels[0].constraints()?;
    let ax = wheels[0].axle_dof();
    for d in ax..ax + 3 {
        wc.hold(d)?;
    }
    let wr = wc.reduce()?;
    let kw = wr.reduce_triplets(&wheels[0].mesh.stiffness_triplets(INTEGRATION)?);
    let wheel_factor = Factor::new(wr.n_free(), &kw)?;
    let mut cand: Vec<(usize, usize)> = Vec::new(); // (wheel, mesh node)
    let mut per_wheel: Vec<Vec<usize>> = Vec::new();
    let mut a_wheel = None;
    for (w, wheel) in wheels.iter().enumerate() {
        let [xc, zc] = wheel.centre;
        let mut tread: Vec<usize> = wheel
            .tread
            .iter()
            .copied()
            .filter(|&n| {
                let [x, z] = wheel.mesh.nodes[n];
                (x - xc).abs() <= window && z < zc
            })
            .collect();
        tread.sort_by(|&p, &q| wheel.mesh.nodes[p][0].total_cmp(&wheel.mesh.nodes[q][0]));
        if a_wheel.is_none() {
            let mut dofs = Vec::new();
            for &n in &tread {
                dofs.push(free(&wr, 2 * n)?);
            }
            for &n in &tread {
                dofs.push(free(&wr, 2 * n + 1)?);
            }
            a_wheel = Some(wheel_factor.compliance(&dofs));
        }
        cand.extend(tread.iter().map(|&n| (w, n)));
        per_wheel.push(tread);
    }
    let a_wheel = a_wheel.ok_or_else(|| PlaneError::Solve("no wheel".into()))?;
    let mw = per_wheel[0].len();
    if per_wheel.iter().any(|t| t.len() != mw) {
        return Err(PlaneError::Solve(
            "the wheels' candidate nodes differ; place every wheel centre at the same height"
                .into(),
        ));
    }
    let m = cand.len();
    // Interpolation N (m × rail nodes) of the rail surface at the wheel nodes' x.
    let mut interp = DMatrix::<f64>::zeros(m, nr);
    for (i, &(w, n)) in cand.iter().enumerate() {
        let x = wheels[w].mesh.nodes[n][0];
        let k = (0..nr - 1)
            .find(|&k| {
                let (x0, x1) = (
                    track.mesh.nodes[rail_nodes[k]][0],
                    track.mesh.nodes[rail_nodes[k + 1]][0],
                );
                x0 <= x + 1e-12 && x1 >= x - 1e-12 && x1 - x0 < 1.5 * h
            })
            .ok_or_else(|| {
                PlaneError::Solve(format!("wheel node at x = {x} m is off the rail window"))
            })?;
        let (x0, x1) = (
            track.mesh.nodes[rail_nodes[k]][0],
            track.mesh.nodes[rail_nodes[k + 1]][0],
        );
        let t = segment_parameter(x, x0, x1).clamp(0.0, 1.0);
        interp[(i, k)] = 1.0 - t;
        interp[(i, k + 1)] = t;
    }
    // Blocks: [x; z] ordering in both compliances.
    let blk = |a: &DMatrix<f64>, n: usize, r0: usize, c0: usize| {
        a.view((r0 * n, c0 * n), (n, n)).into_owned()
    };
    let rail_block = |r0, c0| &interp * blk(&a_rail, nr, r0, c0) * interp.transpose();
    let wheel_block = |r0, c0| {
        let b = blk(&a_wheel, mw, r0, c0);
        DMatrix::from_fn(m, m, |i, j| {
            if cand[i].0 == cand[j].0 {
                b[(i % mw, j % mw)]
            } else {
                0.0
            }
        })
    };
    let cxx = wheel_block(0, 0) + rail_block(0, 0);
    let cxz = wheel_block(0, 1) + rail_block(0, 1);
    let czx = wheel_block(1, 0) + rail_block(1, 0);
    let czz = wheel_block(1, 1) + rail_block(1, 1);
    // Initial gaps: the wheel nodes above the undeformed (flat, z = 0) running surface.
    let smooth = Surface::smooth();
    let g0: Vec<f64> = cand
        .iter()
        .map(|&(w, n)| {
            let [x, z] = wheels[w].mesh.nodes[n];
            smooth.node_gap(w, x, 0.0, z)
        })
        .collect();

    // Active-set iteration. State per node: 0 open, 1 stick, 2 slip +x traction, 3 slip −x.
    let mut state: Vec<u8> = g0.iter().map(|&g| if g < 1e-9 { 1 } else { 0 }).collect();
    let mut p = vec![0.0; m];
    let mut q = vec![0.0; m];
    let mut delta = vec![0.0; nw];
    let mut iterations = 0;
    let mut converged = false;
    let load_scale = loads.iter().fold(0.0f64, |a, &l| a.max(l.abs())).max(1.0);
    while iterations < 200 {
        iterations += 1;
        let act: Vec<usize> = (0..m).filter(|&i| state[i] != 0).collect();
        let stick: Vec<usize> = act
            .iter()
            .copied()
            .filter(|&i| state[i] == 1 && mu > 0.0)
            .collect();
        let na = act.len();
        let ns = stick.len();
        // Unknowns: p_act (na), q_stick (ns), δ per wheel. Slip nodes: q = σ μ p.
        let sigma = |i: usize| -> f64 {
            match state[i] {
                2 => mu,
                3 => -mu,
                _ => 0.0,
            }
        };
        let dim = na + ns + nw;
        let mut k = DMatrix::<f64>::zeros(dim, dim);
        let mut rhs = DVector::<f64>::zeros(dim);
        for (ri, &i) in act.iter().enumerate() {
            for (cj, &j) in act.iter().enumerate() {
                k[(ri, cj)] = czz[(i, j)] + czx[(i, j)] * sigma(j);
            }
            for (cj, &j) in stick.iter().enumerate() {
                k[(ri, na + cj)] = czx[(i, j)];
            }
            k[(ri, na + ns + cand[i].0)] = -1.0;
            rhs[ri] = -g0[i];
        }
        for (ri, &i) in stick.iter().enumerate() {
            for (cj, &j) in act.iter().enumerate() {
                k[(na + ri, cj)] = cxz[(i, j)] + cxx[(i, j)] * sigma(j);
            }
            for (cj, &j) in stick.iter().enumerate() {
                k[(na + ri, na + cj)] = cxx[(i, j)];
            }
        }
        for (cj, &j) in act.iter().enumerate() {
            k[(na + ns + cand[j].0, cj)] = 1.0;
        }
        for w in 0..nw {
            rhs[na + ns + w] = loads[w];
        }
        let sol = k.lu().solve(&rhs).ok_or_else(|| {
            PlaneError::Solve("singular contact system (is a wheel off the rail?)".into())
        })?;
        p.iter_mut().for_each(|v| *v = 0.0);
        q.iter_mut().for_each(|v| *v = 0.0);
        for (ri, &i) in act.iter().enumerate() {
            p[i] = sol[ri];
            q[i] = sigma(i) * p[i];
        }
        for (ri, &i) in stick.iter().enumerate() {
            q[i] = sol[na + ri];
        }
        for w in 0..nw {
            delta[w] = sol[na + ns + w];
        }
        // Gaps and slips of the solution.
        let mut changed = false;
        let gap: Vec<f64> = (0..m)
            .map(|i| {
                g0[i] - delta[cand[i].0]
                    + (0..m)
                        .map(|j| czz[(i, j)] * p[j] + czx[(i, j)] * q[j])
                        .sum::<f64>()
            })
            .collect();
        let slip: Vec<f64> = (0..m)
            .map(|i| {
                (0..m)
                    .map(|j| cxz[(i, j)] * p[j] + cxx[(i, j)] * q[j])
                    .sum::<f64>()
            })
            .collect();
        let tol_p = 1e-9 * load_scale;
        let tol_g = 1e-12;
        for i in 0..m {
            match state[i] {
                0 if gap[i] < -tol_g => {
                    state[i] = 1;
                    changed = true;
                }
                s if s != 0 && p[i] < -tol_p => {
                    state[i] = 0;
                    changed = true;
                }
                1 if mu > 0.0 && q[i].abs() > mu * p[i] + tol_p => {
                    state[i] = if q[i] > 0.0 { 2 } else { 3 };
                    changed = true;
                }
                // A slipping node whose slip runs with its traction sticks again.
                2 if slip[i] > tol_g => {
                    state[i] = 1;
                    changed = true;
                }
                3 if slip[i] < -tol_g => {
                    state[i] = 1;
                    changed = true;
                }
                _ => {}
            }
        }
        if !changed {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(PlaneError::Solve(format!(
            "the contact active set did not settle in {iterations} iterations"
        )));
    }
    // Fields: the rail under all contact forces, each wheel under its own.
    let mut f_rail = vec![0.0; r.n_free()];
    for i in 0..m {
        for k in 0..nr {
            let c = interp[(i, k)];
            if c != 0.0 {
                f_rail[rail_dofs[k]] -= c * q[i];
                f_rail[rail_dofs[nr + k]] -= c * p[i];
            }
        }
    }
    let track_displacement = rail.solve(&f_rail);
    let mut out = Vec::with_capacity(nw);
    for (w, tread) in per_wheel.into_iter().enumerate() {
        let idx: Vec<usize> = (0..m).filter(|&i| cand[i].0 == w).collect();
        let mut f = vec![0.0; wr.n_free()];
        for (j, &i) in idx.iter().enumerate() {
            let n = tread[j];
            f[free(&wr, 2 * n)?] += q[i];
            f[free(&wr, 2 * n + 1)?] += p[i];
        }
        let x = wheel_factor.solve(&f);
        let full = wr.expand(&x);
        out.push(WheelStatic {
            normal: idx.iter().map(|&i| p[i]).collect(),
            tangential: idx.iter().map(|&i| q[i]).collect(),
            stick: idx.iter().map(|&i| state[i] == 1).collect(),
            approach: delta[w],
            displacement: full[..wheels[w].mesh.ndofs()].to_vec(),
            nodes: tread,
        });
    }
    Ok(StaticSolution {
        wheels: out,
        track_displacement,
        iterations,
    })
}

/// Solves the static contact of the wheel of `cfg` on its track under the axle load `load` [N]
/// with friction coefficient `mu`; candidate nodes within `window` [m] of the wheel centre.
pub fn solve(
    cfg: &RunConfig,
    load: f64,
    mu: f64,
    window: f64,
) -> Result<StaticContact, PlaneError> {
    let track = PlaneTrack::build(cfg)?;
    let xc = 0.5 * (track.middle.0 + track.middle.1);
    let radius = cfg.track.plane.wheel.radius;
    let wheel = PlaneWheel::build(cfg, [xc, radius])?;
    let sys = track.assemble()?;
    let sol = solve_static(
        &track,
        &sys,
        std::slice::from_ref(&wheel),
        &[load],
        mu,
        window,
    )?;
    let w = &sol.wheels[0];
    let b = cfg.track.plane.wheel.rim_thickness;
    let spacing = wheel.tread_element_size;
    let pressure: Vec<f64> = w.normal.iter().map(|v| v / (spacing * b)).collect();
    let shear: Vec<f64> = w.tangential.iter().map(|v| -v / (spacing * b)).collect();
    let x: Vec<f64> = w
        .nodes
        .iter()
        .map(|&n| wheel.mesh.nodes[n][0] - xc)
        .collect();
    let m = x.len();
    let loaded: Vec<usize> = (0..m).filter(|&i| w.normal[i] > 1e-9 * load).collect();
    let half_width = match (loaded.first(), loaded.last()) {
        (Some(&i0), Some(&i1)) => 0.5 * (x[i1] - x[i0]) + 0.5 * spacing,
        _ => 0.0,
    };
    let (ha, hp) = hertz_line(load, b, radius, cfg.track.rail.youngs_modulus);
    Ok(StaticContact {
        element_size: track.contact_element_size,
        friction_coefficient: mu,
        load,
        peak_pressure: pressure.iter().copied().fold(0.0, f64::max),
        x,
        pressure,
        shear,
        contact_nodes: loaded.len(),
        stick_nodes: if mu > 0.0 {
            loaded.iter().filter(|&&i| w.stick[i]).count()
        } else {
            0
        },
        half_width,
        approach: w.approach,
        iterations: sol.iterations,
        hertz_half_width: ha,
        hertz_peak_pressure: hp,
        thickness: b,
    })
}

/// Contact element sizes of the convergence set [m].
pub const CONVERGENCE_SIZES: [f64; 3] = [1.75e-3, 0.875e-3, 0.4375e-3];

/// `contact.json` of `railvib contact`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactStudy {
    /// Case name.
    pub case: String,
    /// Every solve: sizes × friction coefficients.
    pub solves: Vec<StaticContact>,
    /// Wall time [s].
    pub wall_time: f64,
}
