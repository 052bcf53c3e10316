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
use super::track::{PlaneError, PlaneTrack, INTEGRATION};
use super::wheel::PlaneWheel;
use crate::config::RunConfig;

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

/// 2D Hertz line contact of two equal plane-stress cylinders/half-planes: (a, p₀) for the force
/// `f` [N] over thickness `b` [m], radius `r` [m], Young's modulus `e` [Pa] (E* = E/2).
pub fn hertz_line(f: f64, b: f64, r: f64, e: f64) -> (f64, f64) {
    let q = f / b;
    let e_star = 0.5 * e;
    let a = (4.0 * q * r / (std::f64::consts::PI * e_star)).sqrt();
    (a, 2.0 * q / (std::f64::consts::PI * a))
}

/// Compliance of a reduced SPD system at the listed free DOFs: column j is the response (at
/// the same DOFs) to a unit force at DOF j.
fn compliance(
    n: usize,
    k: &[(usize, usize, f64)],
    dofs: &[usize],
) -> Result<DMatrix<f64>, PlaneError> {
    let mat = crate::integrate::static_solve::sparse_from_triplets(n, k)
        .map_err(|e| PlaneError::Solve(e.to_string()))?;
    let llt = mat
        .sp_cholesky(Side::Lower)
        .map_err(|e| PlaneError::Solve(format!("the body is not held: {e:?}")))?;
    let mut rhs = faer::Mat::<f64>::zeros(n, dofs.len());
    for (j, &d) in dofs.iter().enumerate() {
        rhs[(d, j)] = 1.0;
    }
    llt.solve_in_place(rhs.as_mut());
    Ok(DMatrix::from_fn(dofs.len(), dofs.len(), |i, j| {
        rhs[(dofs[i], j)]
    }))
}

fn free(r: &Reduction, dof: usize) -> Result<usize, PlaneError> {
    r.free_index(dof)
        .ok_or_else(|| PlaneError::Solve(format!("contact DOF {dof} is not free")))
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

    // Rail: compliance at the running-surface nodes within the window (+ one node margin).
    let h = track.contact_element_size;
    let rail_nodes: Vec<usize> = track
        .running_surface
        .iter()
        .copied()
        .filter(|&n| (track.mesh.nodes[n][0] - xc).abs() <= window + 1.5 * h)
        .collect();
    let sys = track.assemble()?;
    let r = &sys.reduction;
    let mut rail_dofs = Vec::new();
    for &n in &rail_nodes {
        rail_dofs.push(free(r, 2 * n)?);
    }
    for &n in &rail_nodes {
        rail_dofs.push(free(r, 2 * n + 1)?);
    }
    let a_rail = compliance(r.n_free(), &sys.stiffness, &rail_dofs)?;

    // Wheel: axle held, compliance at the tread nodes within the window.
    let mut wc = wheel.constraints()?;
    let a = wheel.axle_dof();
    for d in a..a + 3 {
        wc.hold(d)?;
    }
    let wr = wc.reduce()?;
    let kw = wr.reduce_triplets(&wheel.mesh.stiffness_triplets(INTEGRATION)?);
    let mut tread: Vec<usize> = wheel
        .tread
        .iter()
        .copied()
        .filter(|&n| {
            let [x, z] = wheel.mesh.nodes[n];
            (x - xc).abs() <= window && z < radius
        })
        .collect();
    tread.sort_by(|&p, &q| wheel.mesh.nodes[p][0].total_cmp(&wheel.mesh.nodes[q][0]));
    let m = tread.len();
    let mut wheel_dofs = Vec::new();
    for &n in &tread {
        wheel_dofs.push(free(&wr, 2 * n)?);
    }
    for &n in &tread {
        wheel_dofs.push(free(&wr, 2 * n + 1)?);
    }
    let a_wheel = compliance(wr.n_free(), &kw, &wheel_dofs)?;

    // Interpolation N (m × rail nodes) of the rail surface at the wheel nodes' x.
    let nr = rail_nodes.len();
    let mut interp = DMatrix::<f64>::zeros(m, nr);
    for (i, &n) in tread.iter().enumerate() {
        let x = wheel.mesh.nodes[n][0];
        let k = (0..nr - 1)
            .find(|&k| track.mesh.nodes[rail_nodes[k + 1]][0] >= x)
            .ok_or_else(|| {
                PlaneError::Solve(format!("wheel node at x = {x} m is off the rail window"))
            })?;
        let (x0, x1) = (
            track.mesh.nodes[rail_nodes[k]][0],
            track.mesh.nodes[rail_nodes[k + 1]][0],
        );
        let t = ((x - x0) / (x1 - x0)).clamp(0.0, 1.0);
        interp[(i, k)] = 1.0 - t;
        interp[(i, k + 1)] = t;
    }
    // Blocks: [x; z] ordering in both compliances.
    let blk = |a: &DMatrix<f64>, n: usize, r0: usize, c0: usize| {
        a.view((r0 * n, c0 * n), (n, n)).into_owned()
    };
    let rail_block = |r0, c0| &interp * blk(&a_rail, nr, r0, c0) * interp.transpose();
    let (rxx, rxz, rzx, rzz) = (
        rail_block(0, 0),
        rail_block(0, 1),
        rail_block(1, 0),
        rail_block(1, 1),
    );
    let (wxx, wxz, wzx, wzz) = (
        blk(&a_wheel, m, 0, 0),
        blk(&a_wheel, m, 0, 1),
        blk(&a_wheel, m, 1, 0),
        blk(&a_wheel, m, 1, 1),
    );
    let czz = wzz + rzz;
    let czx = wzx + rzx;
    let cxz = wxz + rxz;
    let cxx = wxx + rxx;
    let g0: Vec<f64> = tread.iter().map(|&n| wheel.mesh.nodes[n][1]).collect();

    // Active-set iteration. State per node: 0 open, 1 stick, 2 slip +x traction, 3 slip −x.
    let mut state: Vec<u8> = g0.iter().map(|&g| if g < 1e-9 { 1 } else { 0 }).collect();
    let mut p = vec![0.0; m];
    let mut q = vec![0.0; m];
    let mut delta = 0.0;
    let mut iterations = 0;
    let mut converged = false;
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
        // Unknowns: p_act (na), q_stick (ns), δ. Slip nodes: q = σ μ p.
        let sigma = |i: usize| -> f64 {
            match state[i] {
                2 => mu,
                3 => -mu,
                _ => 0.0,
            }
        };
        let dim = na + ns + 1;
        let mut k = DMatrix::<f64>::zeros(dim, dim);
        let mut rhs = DVector::<f64>::zeros(dim);
        for (ri, &i) in act.iter().enumerate() {
            for (cj, &j) in act.iter().enumerate() {
                k[(ri, cj)] = czz[(i, j)] + czx[(i, j)] * sigma(j);
            }
            for (cj, &j) in stick.iter().enumerate() {
                k[(ri, na + cj)] = czx[(i, j)];
            }
            k[(ri, na + ns)] = -1.0;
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
        for cj in 0..na {
            k[(dim - 1, cj)] = 1.0;
        }
        rhs[dim - 1] = load;
        let sol = k
            .lu()
            .solve(&rhs)
            .ok_or_else(|| PlaneError::Solve("singular contact system".into()))?;
        p.iter_mut().for_each(|v| *v = 0.0);
        q.iter_mut().for_each(|v| *v = 0.0);
        for (ri, &i) in act.iter().enumerate() {
            p[i] = sol[ri];
            q[i] = sigma(i) * p[i];
        }
        for (ri, &i) in stick.iter().enumerate() {
            q[i] = sol[na + ri];
        }
        delta = sol[dim - 1];
        // Gaps and slips of the solution.
        let mut changed = false;
        let gap: Vec<f64> = (0..m)
            .map(|i| {
                g0[i] - delta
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
        let tol_p = 1e-9 * load;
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
    let b = cfg.track.plane.wheel.rim_thickness;
    let spacing = wheel.tread_element_size;
    let pressure: Vec<f64> = p.iter().map(|v| v / (spacing * b)).collect();
    let shear: Vec<f64> = q.iter().map(|v| -v / (spacing * b)).collect();
    let x: Vec<f64> = tread.iter().map(|&n| wheel.mesh.nodes[n][0] - xc).collect();
    let loaded: Vec<usize> = (0..m).filter(|&i| p[i] > 1e-9 * load).collect();
    let half_width = match (loaded.first(), loaded.last()) {
        (Some(&i0), Some(&i1)) => 0.5 * (x[i1] - x[i0]) + 0.5 * spacing,
        _ => 0.0,
    };
    let (ha, hp) = hertz_line(load, b, radius, cfg.track.rail.youngs_modulus);
    Ok(StaticContact {
        element_size: h,
        friction_coefficient: mu,
        load,
        peak_pressure: pressure.iter().copied().fold(0.0, f64::max),
        x,
        pressure,
        shear,
        contact_nodes: loaded.len(),
        stick_nodes: if mu > 0.0 {
            (0..m)
                .filter(|&i| state[i] == 1 && p[i] > 1e-9 * load)
                .count()
        } else {
            0
        },
        half_width,
        approach: delta,
        iterations,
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

/// Solves the static contact at the three sizes of [`CONVERGENCE_SIZES`], frictionless and
/// with `mu`, under the single wheel's dead load, and writes `contact_pressure.csv`,
/// `contact_pressure.png` (with the 2D Hertz curve) and `contact.json` into `dir`.
pub fn write_study(
    cfg: &RunConfig,
    mu: f64,
    dir: &std::path::Path,
) -> Result<ContactStudy, crate::error::RunError> {
    use crate::error::OutputError;
    use crate::output::plot::{line_plot, PlotSpec, Series};
    cfg.validate()?;
    let t0 = std::time::Instant::now();
    let load = cfg.vehicle.dead_force();
    let (a, _) = hertz_line(
        load,
        cfg.track.plane.wheel.rim_thickness,
        cfg.track.plane.wheel.radius,
        cfg.track.rail.youngs_modulus,
    );
    let window = (3.0 * a).max(0.01);
    let mut solves = Vec::new();
    for &h in &CONVERGENCE_SIZES {
        for m in [0.0, mu] {
            let mut c = cfg.clone();
            c.track.plane.contact_element_size = h;
            solves.push(solve(&c, load, m, window)?);
            if mu == 0.0 {
                break;
            }
        }
    }
    let folder = crate::output::run_folder::RunFolder::create(dir)?;
    folder.write("config.toml", cfg.to_toml().as_bytes())?;
    folder.write_with("contact_pressure.csv", |w| {
        writeln!(
            w,
            "element_size [m],friction_coefficient [-],x [m],pressure [Pa],shear [Pa],hertz_pressure [Pa]"
        )?;
        for s in &solves {
            for i in 0..s.x.len() {
                writeln!(
                    w,
                    "{:e},{},{:.9e},{:.9e},{:.9e},{:.9e}",
                    s.element_size,
                    s.friction_coefficient,
                    s.x[i],
                    s.pressure[i],
                    s.shear[i],
                    s.hertz_pressure(s.x[i])
                )?;
            }
        }
        Ok(())
    })?;
    // Frictionless at every size, and friction at the default size (the curves coincide for
    // elastically similar bodies, so more would only hide each other).
    let mut series: Vec<(String, Vec<(f64, f64)>)> = solves
        .iter()
        .filter(|s| {
            s.friction_coefficient == 0.0 || (s.element_size - CONVERGENCE_SIZES[1]).abs() < 1e-12
        })
        .map(|s| {
            (
                format!(
                    "{:.4} mm{}",
                    s.element_size * 1e3,
                    if s.friction_coefficient > 0.0 {
                        format!(", μ = {}", s.friction_coefficient)
                    } else {
                        ", frictionless".into()
                    }
                ),
                s.x.iter()
                    .zip(&s.pressure)
                    .map(|(&x, &p)| (x * 1e3, p * 1e-6))
                    .collect(),
            )
        })
        .collect();
    if let Some(s) = solves.first() {
        let n = 400;
        let hertz = (0..=n)
            .map(|k| {
                let x = -window + 2.0 * window * k as f64 / n as f64;
                (x * 1e3, s.hertz_pressure(x) * 1e-6)
            })
            .collect();
        series.push(("2D Hertz".into(), hertz));
    }
    let plotted: Vec<Series<'_>> = series
        .iter()
        .map(|(label, points)| Series {
            label,
            points: points.clone(),
        })
        .collect();
    let title = format!(
        "{} — static contact pressure on the rail under {:.0} kN",
        cfg.name,
        load * 1e-3
    );
    line_plot(
        &folder.path("contact_pressure.png"),
        &PlotSpec {
            title: &title,
            x_label: "x − x_wheel [mm]",
            y_label: "contact pressure [MPa]",
        },
        &plotted,
    )?;
    let study = ContactStudy {
        case: cfg.name.clone(),
        solves,
        wall_time: t0.elapsed().as_secs_f64(),
    };
    let json = serde_json::to_string_pretty(&study).map_err(|e| OutputError::Serialise {
        path: folder.path("contact.json"),
        message: e.to_string(),
    })?;
    folder.write("contact.json", json.as_bytes())?;
    folder.finish(true, "")?;
    Ok(study)
}
