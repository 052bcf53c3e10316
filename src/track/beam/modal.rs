//! The beam track on a reduced modal basis (`integration.scheme = "modal"`): the fast
//! integrator of the beam, exact per mode at any step, with the contact solved implicitly.
//!
//! **Basis.** The rail is condensed statically onto master nodes (the rail ends, every sleeper
//! node and nodes in between no farther apart than an eighth of the shortest bending
//! wavelength the basis keeps; each segment between two masters becomes a super-element of its
//! exact static shapes, with its lumped masses carried through the shapes). The condensed
//! system keeps the full mesh's statics exactly. Its undamped modes up to
//! `integration.modal_max_frequency` are kept; the pad, ballast and rail damping, which is not
//! proportional, couples them, so they are stepped as the complex modes of their state space
//! ([`crate::integrate::modal`]), each exactly for a force linear over the step.
//!
//! **Static correction.** The modes left out and the segments' interior flexibility (the
//! part of the full mesh's flexibility that the condensation misses) answer quasi-statically:
//! the residual flexibility `R(x_a, x_b) = Σ_{k>n} φ_k(x_a) φ_k(x_b)/ω_k² + F_interior(x_a,
//! x_b)`, exact to round-off, so that modes plus residual give the full mesh's static
//! flexibility `K⁻¹` at the wheels. The static start is the full mesh's.
//!
//! **Contact.** The rail under wheel a at step n is `z_a = z_free,a − Σ_b D_ab F_b`: the free
//! motion of the modes, minus the one-step flexibility `D_ab` (the modes' response to the end
//! of a step's linear force, plus `R`). The Hertz forces of all wheels solve
//! `F_a = C_H max(δ⁰_a − Σ_b D_ab F_b, 0)^{3/2}` by Newton in the penetration (monotone from
//! above: the function is convex and increasing), Gauss–Seidel over the wheels for the cross
//! terms. Loss of contact (`δ⁰ ≤ 0` with the other wheels' forces) gives exactly zero force,
//! and re-contact is the same equation. The vehicle's side is explicit (its wheel position is
//! known before the force), so the vehicle's one-step flexibility is zero.
//!
//! The complex modes' deflection and input rows and the residual factor's rows are built at
//! the condensed DOFs with the basis (and cached with it). A rail node's rows are a
//! combination of at most four of them, formed when a wheel reaches the node and kept while
//! it is near, so that a step costs a few thousand floating-point operations and a run needs
//! no tables of the wheels' paths.

use super::point_contact::{implicit_track_bound, solve_point_forces, static_start};
use super::BeamTrack;
use crate::config::{RunConfig, MAX_WHEELS};
use crate::contact::{Hertz, Surface};
use crate::integrate::modal::{complex_modes, ComplexModes, FohStep, ModalError};
use crate::integrate::SecondOrderSystem;
use crate::track::time::{ContactSample, TimeTrack, TrackInterface, WheelContact, WheelStart};
use crate::track::{TrackError, TrackFigures};
use faer::{c64, Mat, Side};
use std::cell::RefCell;

#[path = "modal_cache.rs"]
mod cache;

/// Masters per shortest bending wavelength the basis keeps.
const MASTERS_PER_WAVELENGTH: f64 = 8.0;

/// A rail segment between two master nodes, condensed onto their four DOFs
/// `[w_A, θ_A, w_B, θ_B]`.
#[derive(Debug, Clone)]
struct Segment {
    /// Elements in the segment.
    len: usize,
    /// Condensed stiffness.
    k4: [[f64; 4]; 4],
    /// Condensed mass (the interior lumped masses carried through the static shapes).
    m4: [[f64; 4]; 4],
    /// The deflection w of each interior node (1 ..= len − 1) in the four master DOFs.
    tw: Vec<[f64; 4]>,
    /// The interior flexibility `K_II⁻¹` between interior deflections, (len − 1)², row-major.
    fw: Vec<f64>,
}

/// Condenses a segment of `len` equal elements of `track` onto its end nodes.
fn condense(track: &BeamTrack, len: usize) -> Result<Segment, ModalError> {
    let h = track.element_size();
    let ke = track.section().stiffness(h);
    let me = track.section().lumped_mass(h);
    let nd = 2 * (len + 1);
    let mut k = Mat::<f64>::zeros(nd, nd);
    let mut m = vec![0.0; nd];
    for e in 0..len {
        for a in 0..4 {
            m[2 * e + a] += me[a];
            for b in 0..4 {
                k[(2 * e + a, 2 * e + b)] += ke[(a, b)];
            }
        }
    }
    let master = [0, 1, nd - 2, nd - 1];
    let mut seg = Segment {
        len,
        k4: [[0.0; 4]; 4],
        m4: [[0.0; 4]; 4],
        tw: Vec::new(),
        fw: Vec::new(),
    };
    if len == 1 {
        for a in 0..4 {
            seg.m4[a][a] = m[master[a]];
            for b in 0..4 {
                seg.k4[a][b] = k[(master[a], master[b])];
            }
        }
        return Ok(seg);
    }
    let ni = nd - 4;
    let kii = Mat::<f64>::from_fn(ni, ni, |i, j| k[(i + 2, j + 2)]);
    let llt = kii
        .llt(Side::Lower)
        .map_err(|e| ModalError::Eigen(format!("segment stiffness: {e:?}")))?;
    // X = K_II⁻¹ [K_IM | E_w]: the static shapes and the interior flexibility at once.
    let nw = len - 1;
    let mut x = Mat::<f64>::from_fn(ni, 4 + nw, |i, j| {
        if j < 4 {
            k[(i + 2, master[j])]
        } else if i == 2 * (j - 4) {
            1.0
        } else {
            0.0
        }
    });
    {
        use faer::linalg::solvers::SolveCore;
        llt.solve_in_place_with_conj(faer::Conj::No, x.as_mut());
    }
    // T_I = −K_II⁻¹ K_IM.
    let t = |i: usize, a: usize| -x[(i, a)];
    for a in 0..4 {
        seg.m4[a][a] += m[master[a]];
        for b in 0..4 {
            let mut kab = k[(master[a], master[b])];
            for i in 0..ni {
                kab += k[(master[a], i + 2)] * t(i, b);
            }
            seg.k4[a][b] = kab;
            let mut mab = 0.0;
            for i in 0..ni {
                mab += t(i, a) * m[i + 2] * t(i, b);
            }
            seg.m4[a][b] += mab;
        }
    }
    // Symmetrise the round-off.
    for a in 0..4 {
        for b in 0..a {
            let (s, q) = (
                0.5 * (seg.k4[a][b] + seg.k4[b][a]),
                0.5 * (seg.m4[a][b] + seg.m4[b][a]),
            );
            seg.k4[a][b] = s;
            seg.k4[b][a] = s;
            seg.m4[a][b] = q;
            seg.m4[b][a] = q;
        }
    }
    seg.tw = (1..len)
        .map(|j| {
            let i = 2 * j - 2;
            [t(i, 0), t(i, 1), t(i, 2), t(i, 3)]
        })
        .collect();
    seg.fw = (0..nw * nw)
        .map(|ab| x[(2 * (ab / nw), 4 + ab % nw)])
        .collect();
    Ok(seg)
}

/// The master rail nodes: the ends, every sleeper node, and nodes in between at most
/// `max_len` elements apart.
fn master_nodes(track: &BeamTrack, max_len: usize) -> Vec<usize> {
    let last = track.n_nodes() - 1;
    let mut b: Vec<usize> = std::iter::once(0)
        .chain(track.sleeper_nodes().iter().copied())
        .chain(std::iter::once(last))
        .collect();
    b.sort_unstable();
    b.dedup();
    let mut out = Vec::new();
    for w in b.windows(2) {
        let (a, c) = (w[0], w[1]);
        let l = c - a;
        let k = l.div_ceil(max_len.max(1));
        for i in 0..k {
            out.push(a + (i * l + k / 2) / k);
        }
    }
    out.push(last);
    out.dedup();
    out
}

/// The reduced basis of a beam track: condensation, all its modes, the kept ones.
#[derive(Debug)]
pub struct ModalBasis {
    masters: Vec<usize>,
    /// Segment kind (index into `kinds`) of segment r (between masters r and r + 1).
    seg_kind: Vec<usize>,
    kinds: Vec<Segment>,
    /// Reduced DOFs: 2 per master, 1 per sleeper.
    n_r: usize,
    /// ω² of every stepped mode [1/s²]: the kept modes, then the pads' augmentation modes.
    omega2: Vec<f64>,
    /// Columns of the residual factor R (n_r × n_res, in `rows.tr`): the rest of the static
    /// flexibility on the condensed DOFs, K_r⁻¹ = Φ diag(1/ω²) Φᵀ + R Rᵀ over the mass-normalised
    /// stepped modes Φ.
    nt: usize,
    /// Modes kept up to the modal limit.
    n_kept: usize,
    /// Modes stepped: the kept ones and the pads' augmentation modes.
    n_dyn: usize,
    /// Eigenvalues of the stepped modes' complex state-space modes (one of each conjugate
    /// pair, and every real one) [1/s].
    lambda: Vec<c64>,
    /// Highest kept frequency [Hz].
    f_top: f64,
    /// The condensed DOFs' rows of the complex modes and of the residual factor (built with
    /// the basis and cached with it, so that a rail node's rows are combinations of them).
    rows: CondensedRows,
}

/// Row-major tables over the condensed DOFs: a rail node's rows are combinations of at most
/// four of them ([`ModalBasis::node_combination`]). A complex mode's velocity row is its
/// deflection row times its eigenvalue (q̇ = λq in a mode of the state space), so it is not
/// stored.
#[derive(Debug, Clone, PartialEq)]
struct CondensedRows {
    /// Deflection of each complex mode at each condensed DOF, Re and Im, n_r × nc.
    cz: (Vec<f64>, Vec<f64>),
    /// Input of each complex mode for a unit upward force on the DOF.
    b: (Vec<f64>, Vec<f64>),
    /// The residual factor, n_r × n_res.
    tr: Vec<f64>,
}

impl CondensedRows {
    /// The rows of the modes `phi` (n_r × n_dyn) through the complex modes, and of `res`.
    fn new(phi: &Mat<f64>, res: &Mat<f64>, complex: &ComplexModes) -> Self {
        let (nk, nc) = (phi.ncols(), complex.len());
        let cplx = |m: &Mat<c64>, transpose: bool| -> (Vec<f64>, Vec<f64>) {
            // phi (n_r × nk) times m (nk × nc), or times mᵀ when `transpose` (m: nc × nk).
            let part = |re: bool| {
                Mat::<f64>::from_fn(nk, nc, |k, j| {
                    let v = if transpose { m[(j, k)] } else { m[(k, j)] };
                    if re {
                        v.re
                    } else {
                        v.im
                    }
                })
            };
            let (a, b) = (phi * part(true), phi * part(false));
            (row_major(&a), row_major(&b))
        };
        // Two threads: the deflection rows beside the input rows.
        std::thread::scope(|scope| {
            let z = scope.spawn(|| cplx(&complex.v_q, false));
            let b = cplx(&complex.w, true);
            let tr = row_major(res);
            let cz = z.join().expect("table thread");
            Self { cz, b, tr }
        })
    }
}

impl ModalBasis {
    /// The basis of `track` with the modes up to `f_max` [Hz].
    pub fn build(track: &BeamTrack, f_max: f64) -> Result<Self, ModalError> {
        Self::build_with(track, f_max, Self::master_spacing(track, f_max), true)
    }

    /// [`Self::build_with`]'s basis.
    fn build_with(
        track: &BeamTrack,
        f_max: f64,
        max_len: usize,
        augment: bool,
    ) -> Result<Self, ModalError> {
        Self::build_parts(track, f_max, max_len, augment).map(|(basis, _)| basis)
    }

    /// The masters' largest spacing [elements] for the modes up to `f_max`: an eighth of the
    /// shortest kept bending wavelength.
    fn master_spacing(track: &BeamTrack, f_max: f64) -> usize {
        let sec = track.section();
        let omega_max = 2.0 * std::f64::consts::PI * f_max;
        let k_bend = (omega_max * omega_max * sec.rho_a / sec.ei).powf(0.25);
        let spacing = 2.0 * std::f64::consts::PI / k_bend / MASTERS_PER_WAVELENGTH;
        ((spacing / track.element_size()).floor() as usize).max(1)
    }

    /// The basis with masters at most `max_len` elements apart, with the pads' augmentation
    /// modes or without them (`augment`), and its mass-normalised stepped modes on the
    /// condensed DOFs (n_r × n_dyn; the basis keeps only their rows through the complex modes).
    fn build_parts(
        track: &BeamTrack,
        f_max: f64,
        max_len: usize,
        augment: bool,
    ) -> Result<(Self, Mat<f64>), ModalError> {
        let omega_max = 2.0 * std::f64::consts::PI * f_max;
        let masters = master_nodes(track, max_len);
        let mut kinds: Vec<Segment> = Vec::new();
        let mut seg_kind = Vec::with_capacity(masters.len() - 1);
        for w in masters.windows(2) {
            let len = w[1] - w[0];
            let idx = match kinds.iter().position(|s| s.len == len) {
                Some(i) => i,
                None => {
                    kinds.push(condense(track, len)?);
                    kinds.len() - 1
                }
            };
            seg_kind.push(idx);
        }
        let nm = masters.len();
        let ns = track.n_sleepers();
        let n_r = 2 * nm + ns;
        let (kp, cp, ms, kb, cb) = track.support_parameters();
        let alpha = track.mass_damping();
        let mut k = Mat::<f64>::zeros(n_r, n_r);
        let mut m = Mat::<f64>::zeros(n_r, n_r);
        let mut c = Mat::<f64>::zeros(n_r, n_r);
        for (r, &kind) in seg_kind.iter().enumerate() {
            let s = &kinds[kind];
            for a in 0..4 {
                for b in 0..4 {
                    k[(2 * r + a, 2 * r + b)] += s.k4[a][b];
                    m[(2 * r + a, 2 * r + b)] += s.m4[a][b];
                    c[(2 * r + a, 2 * r + b)] += alpha * s.m4[a][b];
                }
            }
        }
        for (q, &node) in track.sleeper_nodes().iter().enumerate() {
            let r = masters
                .binary_search(&node)
                .expect("sleeper nodes are masters");
            let (w, s) = (2 * r, 2 * nm + q);
            k[(w, w)] += kp;
            k[(w, s)] -= kp;
            k[(s, w)] -= kp;
            k[(s, s)] += kp + kb;
            c[(w, w)] += cp;
            c[(w, s)] -= cp;
            c[(s, w)] -= cp;
            c[(s, s)] += cp + cb;
            m[(s, s)] += ms;
        }
        // K φ = ω² M φ in its flexibility form, which keeps the low modes and the static
        // flexibility to round-off whatever the stiff condensed rotations do: with M = L Lᵀ and
        // K = L_K L_Kᵀ, B = Lᵀ K⁻¹ L = Xᵀ X (X = L_K⁻¹ L) has the eigenvalues μ = 1/ω² and
        // the eigenvectors u = Lᵀ φ.
        let l = m
            .llt(Side::Lower)
            .map_err(|e| ModalError::Eigen(format!("condensed mass: {e:?}")))?
            .L()
            .to_owned();
        let lk = k
            .llt(Side::Lower)
            .map_err(|e| ModalError::Eigen(format!("condensed stiffness: {e:?}")))?
            .L()
            .to_owned();
        let mut x = l.clone();
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(
            lk.as_ref(),
            x.as_mut(),
            faer::Par::Seq,
        );
        let bm = x.transpose() * &x;
        let bm = Mat::<f64>::from_fn(n_r, n_r, |i, j| 0.5 * (bm[(i, j)] + bm[(j, i)]));
        let evd = bm
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| ModalError::Eigen(format!("{e:?}")))?;
        // Descending μ: ascending frequency.
        let mu: Vec<f64> = (0..n_r).map(|j| evd.S()[n_r - 1 - j].max(0.0)).collect();
        if mu[0].is_nan() || mu[0] <= 0.0 {
            return Err(ModalError::Singular(format!("μ = {}", mu[0])));
        }
        let omega2: Vec<f64> = mu
            .iter()
            .map(|&m| if m > 0.0 { 1.0 / m } else { f64::INFINITY })
            .collect();
        let u = evd.U();
        let mut phi = Mat::<f64>::from_fn(n_r, n_r, |i, j| u[(i, n_r - 1 - j)]);
        faer::linalg::triangular_solve::solve_upper_triangular_in_place(
            l.transpose(),
            phi.as_mut(),
            faer::Par::Seq,
        );
        let n_kept = omega2
            .partition_point(|&w2| w2 <= omega_max * omega_max)
            .max(1);
        let f_top = omega2[n_kept - 1].sqrt() / (2.0 * std::f64::consts::PI);
        // The pads' dampers reach the truncated modes, whose local flexibility under a pad is
        // part of what the damper works against: without it the kept modes are over-damped
        // (the pinned-pinned line by a third). The truncated modes' static responses to unit
        // forces at both ends of every pad span the augmentation: in the truncated modes'
        // coordinates scaled by 1/ω (y = ω q, where K = I and M = diag(μ)), they are the
        // columns Y_kp = φ_k(p)·√μ_k. With Q an orthonormal basis of span(Y), the modes of the
        // augmentation are the eigenvectors of Qᵀ diag(μ) Q (eigenvalues 1/ω²); the rest of
        // the truncated flexibility is R = Φ_t diag(√μ) (I − Q Qᵀ).
        let nt = n_r - n_kept;
        let mut pad_dofs = Vec::with_capacity(2 * ns);
        for (q, &node) in track.sleeper_nodes().iter().enumerate() {
            let r = masters
                .binary_search(&node)
                .expect("sleeper nodes are masters");
            pad_dofs.push(2 * r);
            pad_dofs.push(2 * nm + q);
        }
        let sqrt_mu: Vec<f64> = mu[n_kept..].iter().map(|m| m.sqrt()).collect();
        let phi_t_scaled = Mat::<f64>::from_fn(n_r, nt, |d, k| phi[(d, n_kept + k)] * sqrt_mu[k]);
        let q_aug = if nt == 0 || pad_dofs.is_empty() || !augment {
            Mat::<f64>::zeros(nt, 0)
        } else {
            let y = Mat::<f64>::from_fn(nt, pad_dofs.len(), |k, j| phi_t_scaled[(pad_dofs[j], k)]);
            let qr = y.col_piv_qr();
            let r_diag = qr.R();
            let size = nt.min(pad_dofs.len());
            let top = r_diag[(0, 0)].abs();
            let rank = (0..size)
                .take_while(|&j| r_diag[(j, j)].abs() > 1e-8 * top)
                .count();
            qr.compute_thin_Q().subcols(0, rank).to_owned()
        };
        let n_aug = q_aug.ncols();
        let (omega2_dyn, phi_dyn) = {
            let mut omega2_dyn: Vec<f64> = omega2[..n_kept].to_vec();
            let mut phi_dyn = Mat::<f64>::zeros(n_r, n_kept + n_aug);
            phi_dyn
                .subcols_mut(0, n_kept)
                .copy_from(phi.subcols(0, n_kept));
            if n_aug > 0 {
                let mq = Mat::<f64>::from_fn(n_aug, n_aug, |a, b| {
                    (0..nt)
                        .map(|k| q_aug[(k, a)] * mu[n_kept + k] * q_aug[(k, b)])
                        .sum()
                });
                let evd = mq
                    .self_adjoint_eigen(Side::Lower)
                    .map_err(|e| ModalError::Eigen(format!("augmentation: {e:?}")))?;
                // Descending μ̃: ascending frequency.
                let order: Vec<usize> = (0..n_aug).rev().collect();
                let qc = &q_aug * evd.U();
                let psi = &phi_t_scaled * &qc;
                for (j, &c) in order.iter().enumerate() {
                    let m = evd.S()[c];
                    if m <= 0.0 {
                        return Err(ModalError::Singular(format!(
                            "augmentation mode {j}: μ = {m:e}"
                        )));
                    }
                    omega2_dyn.push(1.0 / m);
                    let scale = 1.0 / m.sqrt();
                    for d in 0..n_r {
                        phi_dyn[(d, n_kept + j)] = psi[(d, c)] * scale;
                    }
                }
            }
            (omega2_dyn, phi_dyn)
        };
        let res = if n_aug > 0 {
            let proj = &phi_t_scaled * &q_aug;
            &phi_t_scaled - proj * q_aug.transpose()
        } else {
            phi_t_scaled
        };
        let n_dyn = n_kept + n_aug;
        // Modal damping Φᵀ C Φ of the stepped modes.
        let cm = phi_dyn.transpose() * &c * &phi_dyn;
        let complex = complex_modes(&omega2_dyn, &cm)?;
        let rows = CondensedRows::new(&phi_dyn, &res, &complex);
        let basis = Self {
            masters,
            seg_kind,
            kinds,
            n_r,
            omega2: omega2_dyn,
            nt: res.ncols(),
            n_kept,
            n_dyn,
            lambda: complex.lambda,
            f_top,
            rows,
        };
        Ok((basis, phi_dyn))
    }

    /// Modes kept.
    pub fn kept(&self) -> usize {
        self.n_kept
    }

    /// Size of the condensed system.
    pub fn condensed_dofs(&self) -> usize {
        self.n_r
    }

    /// Highest kept frequency [Hz].
    pub fn top_frequency(&self) -> f64 {
        self.f_top
    }

    /// The rail deflection at node `i` as a combination of reduced DOFs: `(dof, weight)`
    /// pairs (one at a master, four inside a segment).
    fn node_row(&self, i: usize) -> ([(usize, f64); 4], usize) {
        let r = self.masters.partition_point(|&m| m <= i) - 1;
        let local = i - self.masters[r];
        if local == 0 {
            return ([(2 * r, 1.0), (0, 0.0), (0, 0.0), (0, 0.0)], 1);
        }
        let t = &self.kinds[self.seg_kind[r]].tw[local - 1];
        (
            [
                (2 * r, t[0]),
                (2 * r + 1, t[1]),
                (2 * r + 2, t[2]),
                (2 * r + 3, t[3]),
            ],
            4,
        )
    }

    /// The interior flexibility between the deflections of rail nodes `p` and `q` (zero unless
    /// both lie inside one segment).
    fn interior_flexibility(&self, p: usize, q: usize) -> f64 {
        let r = self.masters.partition_point(|&m| m <= p) - 1;
        let (lp, lq) = (p - self.masters[r], q.wrapping_sub(self.masters[r]));
        let s = &self.kinds[self.seg_kind[r]];
        if lp == 0 || lq == 0 || lq >= s.len {
            return 0.0;
        }
        s.fw[(lp - 1) * (s.len - 1) + (lq - 1)]
    }

    /// Stepped mode `k` of `phi` (the condensed modes of [`Self::build_parts`]): its
    /// deflection at rail node `i`.
    #[cfg(test)]
    fn shape(&self, phi: &Mat<f64>, i: usize, k: usize) -> f64 {
        let (row, n) = self.node_row(i);
        row[..n].iter().map(|&(d, w)| w * phi[(d, k)]).sum()
    }

    /// Row `i` of the residual factor at rail node `i` (the deflection row of `R`).
    #[cfg(test)]
    fn res_row_into(&self, i: usize, out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.nt, 0.0);
        self.node_combination(&self.rows.tr, i, out);
    }

    /// The residual deflection at rail node `node` under a weight with the forces `p_res` on
    /// the residual factor's columns and `f_rail` on the rail nodes: `R Rᵀ` through the node's
    /// row `tr` of R, and the segment's interior response to its own nodes' weight.
    fn weight_residual(&self, node: usize, tr: &[f64], p_res: &[f64], f_rail: &[f64]) -> f64 {
        let mut r: f64 = tr.iter().zip(p_res).map(|(a, b)| a * b).sum();
        let seg = self.masters.partition_point(|&m| m <= node) - 1;
        let m0 = self.masters[seg];
        let len = self.kinds[self.seg_kind[seg]].len;
        for q in m0 + 1..m0 + len {
            r += self.interior_flexibility(node, q) * f_rail[q];
        }
        r
    }

    /// Rail node `node`'s rows into `out` (its `r_gravity` is left to the caller).
    fn node_rows_into(&self, node: usize, out: &mut NodeRows) {
        out.node = node;
        // Zeroed for the combinations; the velocity rows are written whole below.
        for v in [
            &mut out.cz.0,
            &mut out.cz.1,
            &mut out.b.0,
            &mut out.b.1,
            &mut out.tr,
        ] {
            v.fill(0.0);
        }
        let r = &self.rows;
        self.node_combination(&r.cz.0, node, &mut out.cz.0);
        self.node_combination(&r.cz.1, node, &mut out.cz.1);
        self.node_combination(&r.b.0, node, &mut out.b.0);
        self.node_combination(&r.b.1, node, &mut out.b.1);
        if self.nt > 0 {
            self.node_combination(&r.tr, node, &mut out.tr);
        }
        // The velocity rows: λ times the deflection rows.
        for (j, l) in self.lambda.iter().enumerate() {
            let (zr, zi) = (out.cz.0[j], out.cz.1[j]);
            out.cv.0[j] = l.re * zr - l.im * zi;
            out.cv.1[j] = l.re * zi + l.im * zr;
        }
    }

    /// Rail node `i`'s row of a condensed table: `out` (zeroed, `width` long) gets the
    /// combination of the rows of `rows` (row-major, `width` columns) that carries the node's
    /// deflection.
    fn node_combination(&self, rows: &[f64], i: usize, out: &mut [f64]) {
        let width = out.len();
        let (row, n) = self.node_row(i);
        for &(d, w) in &row[..n] {
            for (o, x) in out.iter_mut().zip(&rows[d * width..(d + 1) * width]) {
                *o += w * x;
            }
        }
    }
}

/// The entries of `m` row by row.
fn row_major(m: &Mat<f64>) -> Vec<f64> {
    let (r, c) = (m.nrows(), m.ncols());
    let mut v = vec![0.0; r * c];
    for j in 0..c {
        for (i, x) in m.col(j).iter().enumerate() {
            v[i * c + j] = *x;
        }
    }
    v
}

/// A rail node's rows: combinations of at most four condensed rows, formed when a wheel
/// reaches the node and kept while a wheel is near it.
#[derive(Debug, Clone)]
struct NodeRows {
    /// The rail node (`usize::MAX` while unused).
    node: usize,
    /// The last [`ModalTimeTrack::visit`] that used these rows.
    used: u64,
    /// Deflection of each complex mode, Re and Im.
    cz: (Vec<f64>, Vec<f64>),
    /// Velocity of each complex mode.
    cv: (Vec<f64>, Vec<f64>),
    /// Input of each complex mode for a unit upward force at the node.
    b: (Vec<f64>, Vec<f64>),
    /// The residual factor's deflection row (the residual flexibility between two nodes is
    /// the dot product of their rows, plus the segments' interior flexibility).
    tr: Vec<f64>,
    /// The weight's residual deflection at the node [m].
    r_gravity: f64,
}

impl NodeRows {
    fn new(nc: usize, nt: usize) -> Self {
        Self {
            node: usize::MAX,
            used: 0,
            cz: (vec![0.0; nc], vec![0.0; nc]),
            cv: (vec![0.0; nc], vec![0.0; nc]),
            b: (vec![0.0; nc], vec![0.0; nc]),
            tr: vec![0.0; nt],
            r_gravity: 0.0,
        }
    }
}

/// One wheel's interpolated rows at the current step.
#[derive(Debug, Clone)]
struct WheelRows {
    cz: (Vec<f64>, Vec<f64>),
    cv: (Vec<f64>, Vec<f64>),
    b: (Vec<f64>, Vec<f64>),
    tr: Vec<f64>,
}

impl WheelRows {
    fn new(nc: usize, nt: usize) -> Self {
        Self {
            cz: (vec![0.0; nc], vec![0.0; nc]),
            cv: (vec![0.0; nc], vec![0.0; nc]),
            b: (vec![0.0; nc], vec![0.0; nc]),
            tr: vec![0.0; nt],
        }
    }
}

/// `out = Σ w·part(slots[s])` over the weights `(s, w)`.
#[inline]
fn interpolate(
    out: &mut [f64],
    slots: &[NodeRows],
    weights: &[(usize, f64)],
    part: impl Fn(&NodeRows) -> &[f64],
) {
    out.fill(0.0);
    for &(s, w) in weights {
        for (o, x) in out.iter_mut().zip(part(&slots[s])) {
            *o += w * x;
        }
    }
}

/// Re(Σ a_j b_j) of split complex vectors.
#[inline]
fn re_dot(a: &(Vec<f64>, Vec<f64>), br: &[f64], bi: &[f64]) -> f64 {
    dot(&a.0, br) - dot(&a.1, bi)
}

/// Four numbers of `s` from `j` (one bounds check for the four, so that the lanes vectorise).
#[inline(always)]
fn quad(s: &[f64], j: usize) -> &[f64; 4] {
    s[j..j + 4].try_into().expect("four numbers")
}

/// `Re Σ_j c_j g_j b_j` of split complex vectors with four partial sums (j mod 4), in a fixed
/// order: the one-step flexibility's modal part.
#[inline]
fn re_triple(c: (&[f64], &[f64]), g: (&[f64], &[f64]), b: (&[f64], &[f64])) -> f64 {
    #[inline(always)]
    fn term(cr: f64, ci: f64, gr: f64, gi: f64, br: f64, bi: f64) -> f64 {
        let (pr, pi) = (gr * br - gi * bi, gr * bi + gi * br);
        cr * pr - ci * pi
    }
    let n = g.0.len();
    let whole = n - n % 4;
    let mut acc = [0.0; 4];
    let mut j = 0;
    while j < whole {
        let (cr, ci, gr, gi) = (quad(c.0, j), quad(c.1, j), quad(g.0, j), quad(g.1, j));
        let (br, bi) = (quad(b.0, j), quad(b.1, j));
        for k in 0..4 {
            acc[k] += term(cr[k], ci[k], gr[k], gi[k], br[k], bi[k]);
        }
        j += 4;
    }
    let mut tail = 0.0;
    for j in whole..n {
        tail += term(c.0[j], c.1[j], g.0[j], g.1[j], b.0[j], b.1[j]);
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `Re Σ_j c_j (η_j + g_j u_j)` of split complex vectors with four partial sums (j mod 4), in a
/// fixed order: an output of the state with the end input `u` added.
#[inline]
fn re_dot_ahead(
    c: (&[f64], &[f64]),
    eta: (&[f64], &[f64]),
    g: (&[f64], &[f64]),
    u: (&[f64], &[f64]),
) -> f64 {
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn term(cr: f64, ci: f64, er: f64, ei: f64, gr: f64, gi: f64, ur: f64, ui: f64) -> f64 {
        let r = er + gr * ur - gi * ui;
        let m = ei + gr * ui + gi * ur;
        cr * r - ci * m
    }
    let n = eta.0.len();
    let whole = n - n % 4;
    let mut acc = [0.0; 4];
    let mut j = 0;
    while j < whole {
        let (cr, ci, er, ei) = (quad(c.0, j), quad(c.1, j), quad(eta.0, j), quad(eta.1, j));
        let (gr, gi, ur, ui) = (quad(g.0, j), quad(g.1, j), quad(u.0, j), quad(u.1, j));
        for k in 0..4 {
            acc[k] += term(cr[k], ci[k], er[k], ei[k], gr[k], gi[k], ur[k], ui[k]);
        }
        j += 4;
    }
    let mut tail = 0.0;
    for j in whole..n {
        tail += term(
            c.0[j], c.1[j], eta.0[j], eta.1[j], g.0[j], g.1[j], u.0[j], u.1[j],
        );
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `Σ a_j b_j` with four partial sums (the sums are latency-bound otherwise), in a fixed order.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// The beam track of `integration.scheme = "modal"` behind the time-stepping seam.
pub struct ModalTimeTrack {
    track: BeamTrack,
    f_max: f64,
    gravity: f64,
    hertz: Hertz,
    surface: Surface,
    excitation: Vec<crate::config::excitation::Excitation>,
    excitation_context: crate::config::excitation::ExcitationContext,
    patch: f64,
    basis: Option<ModalBasis>,
    foh: Option<FohStep>,
    /// Complex modal state.
    eta: (Vec<f64>, Vec<f64>),
    /// The input of the current step (wheels and gravity), for the advance.
    u: (Vec<f64>, Vec<f64>),
    /// The constant input of the track's weight.
    u_gravity: (Vec<f64>, Vec<f64>),
    /// The weight's forces on the residual factor's columns (empty without gravity).
    p_gravity_res: Vec<f64>,
    /// The weight's force on each rail node's deflection [N] (empty without gravity).
    f_gravity: Vec<f64>,
    rows: Vec<WheelRows>,
    weights: Vec<Vec<(usize, f64)>>,
    /// The rows of the rail nodes near the wheels.
    slots: Vec<NodeRows>,
    /// Each wheel's weights on `slots`.
    slot_weights: Vec<Vec<(usize, f64)>>,
    /// Counts the wheels' visits to `slots`: a slot used in the current visit is kept.
    visit: u64,
    x: [f64; MAX_WHEELS],
    force: [f64; MAX_WHEELS],
    n_wheels: usize,
    steps: u64,
    /// The stepped modes' deflection at the condensed DOFs at a step, for the rail profile:
    /// `(step, stamp per DOF, value per DOF)`, each DOF computed when first asked for.
    profile: RefCell<(u64, Vec<u64>, Vec<f64>)>,
    /// Where the basis came from (after [`TimeTrack::prepare`]).
    origin: Option<cache::Origin>,
}

impl ModalTimeTrack {
    /// The modal beam track of a validated configuration.
    pub fn new(cfg: &RunConfig) -> Result<Self, TrackError> {
        Ok(Self {
            track: BeamTrack::from_run_config(cfg)?,
            f_max: cfg.integration.modal_max_frequency,
            gravity: cfg.gravity(),
            hertz: Hertz {
                constant: cfg.contact.hertz_constant,
            },
            surface: Surface::smooth(),
            excitation: cfg.excitation.clone(),
            excitation_context: cfg.excitation_context(),
            patch: cfg.contact.patch_length,
            basis: None,
            foh: None,
            eta: (Vec::new(), Vec::new()),
            u: (Vec::new(), Vec::new()),
            u_gravity: (Vec::new(), Vec::new()),
            p_gravity_res: Vec::new(),
            f_gravity: Vec::new(),
            rows: Vec::new(),
            weights: (0..MAX_WHEELS).map(|_| Vec::with_capacity(64)).collect(),
            slots: Vec::new(),
            slot_weights: (0..MAX_WHEELS).map(|_| Vec::with_capacity(64)).collect(),
            visit: 0,
            x: [0.0; MAX_WHEELS],
            force: [0.0; MAX_WHEELS],
            n_wheels: 0,
            steps: 0,
            profile: RefCell::new((0, Vec::new(), Vec::new())),
            origin: None,
        })
    }

    /// The reduced basis (after [`TimeTrack::prepare`]).
    pub fn basis(&self) -> Option<&ModalBasis> {
        self.basis.as_ref()
    }

    /// Wheel `i`'s weights at `x` and their nodes' rows (formed for a node not in `slots`, in
    /// a slot no wheel used in this visit; each visit over the wheels begins with
    /// `self.visit += 1`).
    fn locate_wheel(&mut self, i: usize, x: f64) -> Result<(), String> {
        let basis = self
            .basis
            .as_ref()
            .ok_or("the modal track stepped before its start")?;
        self.track
            .contact_weights_into(x, self.patch, &mut self.weights[i]);
        let visit = self.visit;
        let sw = &mut self.slot_weights[i];
        sw.clear();
        for &(node, w) in &self.weights[i] {
            let s = match self.slots.iter().position(|s| s.node == node) {
                Some(s) => s,
                None => {
                    // The least recently used slot not used in this visit, else a new one.
                    let free = self
                        .slots
                        .iter()
                        .enumerate()
                        .filter(|(_, s)| s.used < visit)
                        .min_by_key(|(_, s)| s.used)
                        .map(|(k, _)| k);
                    let s = free.unwrap_or_else(|| {
                        self.slots.push(NodeRows::new(basis.lambda.len(), basis.nt));
                        self.slots.len() - 1
                    });
                    let slot = &mut self.slots[s];
                    basis.node_rows_into(node, slot);
                    slot.r_gravity = if self.f_gravity.is_empty() {
                        0.0
                    } else {
                        basis.weight_residual(node, &slot.tr, &self.p_gravity_res, &self.f_gravity)
                    };
                    s
                }
            };
            self.slots[s].used = visit;
            sw.push((s, w));
        }
        Ok(())
    }

    /// Interpolates wheel `i`'s rows from its nodes' rows.
    fn fill_rows(&mut self, i: usize) {
        let rows = &mut self.rows[i];
        let (sl, sw) = (&self.slots, &self.slot_weights[i]);
        interpolate(&mut rows.cz.0, sl, sw, |s| &s.cz.0);
        interpolate(&mut rows.cz.1, sl, sw, |s| &s.cz.1);
        interpolate(&mut rows.cv.0, sl, sw, |s| &s.cv.0);
        interpolate(&mut rows.cv.1, sl, sw, |s| &s.cv.1);
        interpolate(&mut rows.b.0, sl, sw, |s| &s.b.0);
        interpolate(&mut rows.b.1, sl, sw, |s| &s.b.1);
        interpolate(&mut rows.tr, sl, sw, |s| &s.tr);
    }

    /// The residual (static) flexibility between wheels a and b at their current rows [m/N].
    fn residual(&self, a: usize, b: usize) -> f64 {
        let basis = self.basis.as_ref().expect("basis after the start");
        let (ra, rb) = (&self.rows[a].tr, &self.rows[b].tr);
        let mut r = dot(ra, rb);
        for &(p, wp) in &self.weights[a] {
            for &(q, wq) in &self.weights[b] {
                r += wp * wq * basis.interior_flexibility(p, q);
            }
        }
        r
    }

    /// The one-step flexibility D_ab [m/N]: the rail deflection under wheel a for a unit
    /// downward force at wheel b held at the step's end.
    fn one_step_flexibility(&self, a: usize, b: usize) -> f64 {
        let g1 = &self.foh.as_ref().expect("step after the start").g1;
        let (ca, bb) = (&self.rows[a].cz, &self.rows[b].b);
        let s = re_triple((&ca.0, &ca.1), (&g1.0, &g1.1), (&bb.0, &bb.1));
        s + self.residual(a, b)
    }

    /// Free rail deflection under wheel a (the modes as they stand, and the weight's residual).
    fn free_deflection(&self, a: usize) -> f64 {
        let mut z = re_dot(&self.rows[a].cz, &self.eta.0, &self.eta.1);
        if !self.f_gravity.is_empty() {
            for &(s, w) in &self.slot_weights[a] {
                z += w * self.slots[s].r_gravity;
            }
        }
        z
    }

    /// Takes `basis` for the wheels `wheels`.
    fn prepare_on(&mut self, basis: ModalBasis, wheels: &[WheelStart]) {
        self.rows = (0..wheels.len())
            .map(|_| WheelRows::new(basis.lambda.len(), basis.nt))
            .collect();
        self.slots.clear();
        self.basis = Some(basis);
    }

    /// The stepped modes' deflection at rail node `node` now: a combination of at most four
    /// condensed DOFs' deflections `Re(c_d · η)`, each computed once per step.
    fn node_deflection(&self, node: usize) -> f64 {
        let Some(basis) = &self.basis else {
            return 0.0;
        };
        let nc = basis.lambda.len();
        let mut p = self.profile.borrow_mut();
        let (step, stamp, value) = &mut *p;
        if stamp.len() != basis.n_r {
            stamp.clear();
            stamp.resize(basis.n_r, u64::MAX);
            value.clear();
            value.resize(basis.n_r, 0.0);
        }
        *step = self.steps;
        let (row, len) = basis.node_row(node);
        let mut z = 0.0;
        for &(d, w) in &row[..len] {
            if stamp[d] != self.steps {
                let r = &basis.rows.cz;
                value[d] = dot(&r.0[d * nc..(d + 1) * nc], &self.eta.0)
                    - dot(&r.1[d * nc..(d + 1) * nc], &self.eta.1);
                stamp[d] = self.steps;
            }
            z += w * value[d];
        }
        z
    }
}

impl TimeTrack for ModalTimeTrack {
    fn interface(&self) -> TrackInterface {
        TrackInterface::ContactPoint
    }

    fn model_id(&self) -> String {
        format!(
            "railvib {} beam h={:e} modal f_max={:e}",
            env!("CARGO_PKG_VERSION"),
            self.track.element_size(),
            self.f_max
        )
    }

    /// The basis (from the cache, or built and stored).
    fn prepare(&mut self, wheels: &[WheelStart]) -> Result<(), TrackError> {
        let max_len = ModalBasis::master_spacing(&self.track, self.f_max);
        let key = cache::key(&self.track, self.f_max, max_len, true);
        let (basis, origin) = cache::load_or_build(key, || {
            ModalBasis::build_with(&self.track, self.f_max, max_len, true)
        })
        .map_err(TrackError::Modal)?;
        self.origin = Some(origin);
        self.prepare_on(basis, wheels);
        Ok(())
    }

    /// The vehicle's bound and the Hertz spring on the wheel mass: the only explicit parts (the
    /// track's modes are exact at any step).
    fn coupled_eigenvalue_bound(&self, wheels: &[WheelStart], vehicle: f64) -> f64 {
        implicit_track_bound(&self.hertz, wheels, vehicle)
    }

    fn start(
        &mut self,
        wheels: &[WheelStart],
        dt: f64,
        _speed: f64,
        static_z: &mut [f64],
    ) -> Result<(), TrackError> {
        if self.basis.is_none() {
            self.prepare(wheels)?;
        }
        // The full mesh's static start, as the explicit track's.
        let (_, surface) = static_start(
            &self.track,
            self.gravity,
            self.patch,
            &self.hertz,
            &self.excitation,
            &self.excitation_context,
            wheels,
            static_z,
        )?;
        self.surface = surface;
        let (u_gravity, p_gravity_res, f_gravity, nc, foh) = {
            let basis = self.basis.as_ref().expect("prepared");
            let nc = basis.lambda.len();
            // The weight: its constant input, and its forces on the residual factor's columns
            // and on the rail nodes (for the residual deflection at a node).
            let mut u_gravity = (vec![0.0; nc], vec![0.0; nc]);
            let (mut p_res, mut f_rail) = (Vec::new(), Vec::new());
            if self.gravity != 0.0 {
                let fg = self.track.gravity_load(self.gravity);
                let n = self.track.n_nodes();
                let mut fr = vec![0.0; basis.n_r];
                for (i, &fi) in fg[..n].iter().enumerate() {
                    let (row, len) = basis.node_row(i);
                    for &(d, w) in &row[..len] {
                        fr[d] += w * fi;
                    }
                }
                let nm = basis.masters.len();
                for q in 0..self.track.n_sleepers() {
                    fr[2 * nm + q] += fg[2 * n + q];
                }
                // The complex modes' input: Σ_d f_d b_d over the condensed DOFs' input rows.
                let rows = &basis.rows;
                for (d, &f) in fr.iter().enumerate() {
                    let (br, bi) = (
                        &rows.b.0[d * nc..(d + 1) * nc],
                        &rows.b.1[d * nc..(d + 1) * nc],
                    );
                    for j in 0..nc {
                        u_gravity.0[j] += br[j] * f;
                        u_gravity.1[j] += bi[j] * f;
                    }
                }
                let nt = basis.nt;
                p_res = (0..nt)
                    .map(|k| (0..basis.n_r).map(|d| rows.tr[d * nt + k] * fr[d]).sum())
                    .collect();
                f_rail = fg[..n].to_vec();
            }
            (
                u_gravity,
                p_res,
                f_rail,
                nc,
                FohStep::new(&basis.lambda, dt),
            )
        };
        self.u_gravity = u_gravity;
        self.p_gravity_res = p_gravity_res;
        self.f_gravity = f_gravity;
        // Rows formed before hold the previous weight.
        self.slots.clear();
        self.foh = Some(foh);
        // The static modal state: the fixed point −u/λ of the constant loads.
        self.n_wheels = wheels.len();
        let mut u = self.u_gravity.clone();
        self.visit += 1;
        for (i, w) in wheels.iter().enumerate() {
            self.locate_wheel(i, w.x).map_err(TrackError::Excitation)?;
            self.fill_rows(i);
            let b = &self.rows[i].b;
            for j in 0..nc {
                u.0[j] -= b.0[j] * w.static_load;
                u.1[j] -= b.1[j] * w.static_load;
            }
            self.force[i] = w.static_load;
            self.x[i] = w.x;
        }
        let foh = self.foh.as_ref().expect("set above");
        let basis = self.basis.as_ref().expect("prepared");
        self.eta = (vec![0.0; nc], vec![0.0; nc]);
        for (j, l) in basis.lambda.iter().enumerate() {
            let e = -c64::new(u.0[j], u.1[j]) / *l;
            // The state before the step's end input: η⁻ = η* − g₁ u.
            let g1 = c64::new(foh.g1.0[j], foh.g1.1[j]);
            let pre = e - g1 * c64::new(u.0[j], u.1[j]);
            self.eta.0[j] = pre.re;
            self.eta.1[j] = pre.im;
        }
        self.u = u;
        self.steps = 0;
        Ok(())
    }

    fn contact(&mut self, x: &[f64], z: &[f64], out: &mut [WheelContact]) -> Result<(), String> {
        let n = x.len();
        let mut delta0 = [0.0; MAX_WHEELS];
        let mut free = [0.0; MAX_WHEELS];
        self.visit += 1;
        for i in 0..n {
            if !x[i].is_finite() {
                return Err(format!("wheel {i}'s position is {}", x[i]));
            }
            self.locate_wheel(i, x[i])?;
            self.fill_rows(i);
            self.x[i] = x[i];
            free[i] = self.free_deflection(i);
            delta0[i] = self.surface.point_penetration(i, x[i], free[i], z[i]);
        }
        let mut d = [[0.0; MAX_WHEELS]; MAX_WHEELS];
        for a in 0..n {
            for b in 0..n {
                d[a][b] = self.one_step_flexibility(a, b);
            }
        }
        solve_point_forces(&self.hertz, &delta0[..n], &d, &mut self.force);
        // The step's input: the weight and the wheels' forces on the rail (downwards).
        let (ur, ui) = (&mut self.u.0, &mut self.u.1);
        ur.copy_from_slice(&self.u_gravity.0);
        ui.copy_from_slice(&self.u_gravity.1);
        for a in 0..n {
            let f = self.force[a];
            let b = &self.rows[a].b;
            for (u, b) in ur.iter_mut().zip(&b.0) {
                *u -= b * f;
            }
            for (u, b) in ui.iter_mut().zip(&b.1) {
                *u -= b * f;
            }
        }
        let foh = self
            .foh
            .as_ref()
            .ok_or("the modal track stepped before its start")?;
        foh.add_end_input(&mut self.eta.0, &mut self.eta.1, &self.u.0, &self.u.1);
        for a in 0..n {
            let mut z_rail = free[a];
            for b in 0..n {
                z_rail -= d[a][b] * self.force[b];
            }
            let vz = re_dot(&self.rows[a].cv, &self.eta.0, &self.eta.1);
            out[a] = WheelContact {
                force: self.force[a],
                z_rail,
                vz_rail: vz,
                in_contact: self.force[a] > 0.0,
            };
        }
        Ok(())
    }

    fn begin_advance(&mut self) {}

    fn finish_advance(&mut self) {
        if let Some(foh) = &self.foh {
            foh.propagate(&mut self.eta.0, &mut self.eta.1, &self.u.0, &self.u.1);
            self.steps += 1;
        }
    }

    fn advance_with(&mut self, job: &mut (dyn FnMut() + Send)) {
        job();
        self.finish_advance();
    }

    /// The rail velocity at the step's end with the last force held (the end input of the
    /// coming step predicted by the present one), so that a load at rest gives none.
    fn rail_velocity_under(&self, i: usize) -> f64 {
        let Some(foh) = &self.foh else {
            return 0.0;
        };
        let (cv, eta, u, g1) = (&self.rows[i].cv, &self.eta, &self.u, &foh.g1);
        re_dot_ahead(
            (&cv.0, &cv.1),
            (&eta.0, &eta.1),
            (&g1.0, &g1.1),
            (&u.0, &u.1),
        )
    }

    fn sample(&self, i: usize, c: &WheelContact, z_wheel: f64) -> ContactSample {
        let irregularity = self.surface.height(i, self.x[i]);
        ContactSample::point_spring(c, z_wheel, irregularity)
    }

    fn has_contact_geometry(&self) -> bool {
        false
    }

    fn figures(&self) -> TrackFigures {
        TrackFigures {
            nodes: self.track.n_nodes(),
            elements: self.track.n_elements(),
            sleepers: self.track.n_sleepers(),
            dofs: self.track.ndofs(),
            element_size: self.track.element_size(),
            threads: 1,
            kernel: match &self.basis {
                Some(b) => format!(
                    "modal: {} modes to {:.0} Hz and {} pad modes to {:.0} Hz of {} condensed DOFs{}",
                    b.n_kept,
                    b.f_top,
                    b.n_dyn - b.n_kept,
                    b.omega2[b.n_kept..]
                        .iter()
                        .fold(0.0_f64, |a, &w2| a.max(w2.sqrt()))
                        / (2.0 * std::f64::consts::PI),
                    b.n_r,
                    match self.origin {
                        Some(cache::Origin::Loaded) => ", basis loaded from the cache",
                        Some(cache::Origin::BuiltAndStored) => ", basis built and cached",
                        _ => ", basis built",
                    }
                ),
                None => "modal".into(),
            },
            copies: None,
        }
    }

    fn rail_extent(&self) -> (f64, f64) {
        self.track.rail_extent()
    }

    /// The stepped modes' deflection at `x` (the static correction under the wheels is in
    /// each step's `z_rail`, not in this profile).
    fn rail_z(&self, x: f64) -> f64 {
        let (e, xi) = self.track.locate(x);
        (1.0 - xi) * self.node_deflection(e) + xi * self.node_deflection(e + 1)
    }

    fn sleeper_spacing(&self) -> f64 {
        self.track.sleeper_spacing()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::TrackConfig;

    fn track(bays: usize, h: f64) -> BeamTrack {
        let mut cfg = TrackConfig::default();
        cfg.support.bays = bays;
        cfg.mesh.element_size = h;
        BeamTrack::new(&cfg).expect("valid track")
    }

    /// A wheel (600 kg, 75 kN) rolling at 21 m/s on its Hertz spring from the static start:
    /// the contact force at each step of `dt` over `t_end`.
    fn rolling_wheel(track: &mut dyn TimeTrack, dt: f64, t_end: f64, x0: f64) -> Vec<f64> {
        let (v, load, m) = (21.0, 75_000.0, 600.0);
        let start = [WheelStart {
            x: x0,
            static_load: load,
            interface_mass: m,
        }];
        let mut z = [0.0];
        track.start(&start, dt, v, &mut z).unwrap();
        let mut z_prev = z[0];
        let n = (t_end / dt).round() as usize;
        let mut out = [WheelContact {
            force: 0.0,
            z_rail: 0.0,
            vz_rail: 0.0,
            in_contact: true,
        }];
        let mut f = Vec::with_capacity(n);
        for k in 0..n {
            track
                .contact(&[x0 + v * k as f64 * dt], &z, &mut out)
                .unwrap();
            f.push(out[0].force);
            let next = 2.0 * z[0] - z_prev + dt * dt * (out[0].force - load) / m;
            z_prev = z[0];
            z[0] = next;
            track.begin_advance();
            track.finish_advance();
        }
        f
    }

    /// The RMS of `x`'s components in (lo, hi) Hz by Parseval, sampled every `dt`, under a
    /// Hann window (power-normalised), after the mean is taken off.
    fn band_of(x: &[f64], dt: f64, lo: f64, hi: f64) -> f64 {
        use rustfft::{num_complex::Complex, FftPlanner};
        let n = x.len();
        let mean = x.iter().sum::<f64>() / n as f64;
        let w = |i: usize| {
            (std::f64::consts::PI * i as f64 / (n - 1) as f64)
                .sin()
                .powi(2)
        };
        let w2 = (0..n).map(|i| w(i) * w(i)).sum::<f64>() / n as f64;
        let mut buf: Vec<Complex<f64>> = x
            .iter()
            .enumerate()
            .map(|(i, &v)| Complex::new((v - mean) * w(i), 0.0))
            .collect();
        FftPlanner::new().plan_fft_forward(n).process(&mut buf);
        let df = 1.0 / (n as f64 * dt);
        let e: f64 = (1..n / 2)
            .filter(|&k| k as f64 * df > lo && (k as f64 * df) < hi)
            .map(|k| 2.0 * buf[k].norm_sqr())
            .sum();
        (e / ((n * n) as f64 * w2)).sqrt()
    }

    /// The band RMS of `a` and of `a − b` on a common grid (`a` every `stride_a` steps, `b`
    /// every `stride_b`), the first fifth (the start) left out.
    fn band_rms(
        a: &[f64],
        stride_a: usize,
        b: &[f64],
        stride_b: usize,
        grid: f64,
        lo: f64,
        hi: f64,
    ) -> (f64, f64) {
        let k = (a.len() / stride_a).min(b.len() / stride_b);
        let x: Vec<f64> = a.iter().step_by(stride_a).take(k).copied().collect();
        let d: Vec<f64> = x
            .iter()
            .zip(b.iter().step_by(stride_b))
            .map(|(p, q)| p - q)
            .collect();
        let skip = k / 5;
        (
            band_of(&x[skip..], grid, lo, hi),
            band_of(&d[skip..], grid, lo, hi),
        )
    }

    /// The pads' augmentation modes. On a 4-bay track with every node a master (no
    /// condensation), modes to 5 kHz at 25 µs against the explicit solver (25/66 µs), a wheel
    /// rolling for 0.06 s: the difference of the contact forces in 200–2400 Hz and in the
    /// pinned-pinned band 600–1200 Hz. With the augmentation it is within 2 % of the band
    /// (measured 0.37 % and 0.32 %); without it the truncated modes' share of the rail's
    /// flexibility under the pads is lost to their dampers, the kept modes are over-damped and
    /// the difference is over 20 % (measured 25 % and 33 %; with the pads' damping set to zero
    /// the truncated basis agrees without augmentation).
    #[test]
    fn pad_modes_keep_the_pinned_pinned_band_of_the_full_mesh() {
        let mut cfg = RunConfig::default();
        cfg.track.support.bays = 4;
        let t = BeamTrack::from_run_config(&cfg).unwrap();
        let x0 = t.node_x(t.sleeper_nodes()[1]) + 0.1;
        let (grid, t_end) = (25e-6, 0.06);
        let mut e = crate::track::beam::time_track::BeamTimeTrack::new(&cfg).unwrap();
        let fe = rolling_wheel(&mut e, grid / 66.0, t_end, x0);
        let start = [WheelStart {
            x: x0,
            static_load: 75_000.0,
            interface_mass: 600.0,
        }];
        for augment in [true, false] {
            let mut m = ModalTimeTrack::new(&cfg).unwrap();
            m.prepare_on(
                ModalBasis::build_with(&t, 5000.0, 1, augment).unwrap(),
                &start,
            );
            let fm = rolling_wheel(&mut m, grid, t_end, x0);
            for (lo, hi) in [(200.0, 2400.0), (600.0, 1200.0)] {
                let (band, diff) = band_rms(&fe, 66, &fm, 1, grid, lo, hi);
                eprintln!(
                    "augment {augment}: {lo}-{hi} Hz: band {band:.2} N, difference {diff:.3} N"
                );
                if augment {
                    assert!(diff < 0.02 * band, "{lo}-{hi} Hz: {diff} of {band}");
                } else {
                    assert!(diff > 0.2 * band, "{lo}-{hi} Hz without: {diff} of {band}");
                }
            }
        }
    }

    /// Modes, truncated modes and the segments' interior flexibility give the full mesh's
    /// static flexibility `K⁻¹` at every rail node pair, to round-off.
    #[test]
    fn condensed_modes_and_residual_reproduce_the_static_flexibility() {
        let t = track(8, 0.004375);
        let max_len = ModalBasis::master_spacing(&t, 5000.0);
        let (basis, phi) = ModalBasis::build_parts(&t, 5000.0, max_len, true).unwrap();
        let n = t.ndofs();
        for &p in &[0usize, 37, 160, 333, 640, 641] {
            let mut f = vec![0.0; n];
            f[p] = 1.0;
            let col = t.static_solve(&f).unwrap();
            for &q in &[p, p + 1, p + 5, 700] {
                let mut g = 0.0;
                for k in 0..basis.n_dyn {
                    g += basis.shape(&phi, p, k) * basis.shape(&phi, q, k) / basis.omega2[k];
                }
                let (mut rp, mut rq) = (Vec::new(), Vec::new());
                basis.res_row_into(p, &mut rp);
                basis.res_row_into(q, &mut rq);
                g += rp.iter().zip(&rq).map(|(a, b)| a * b).sum::<f64>();
                g += basis.interior_flexibility(p, q);
                let err = (g - col[q]).abs() / col[p].abs();
                assert!(err < 1e-9, "p {p} q {q}: {g:e} vs {:e} ({err:e})", col[q]);
            }
        }
    }
}

#[cfg(test)]
mod receptance_check {
    use super::*;
    use crate::config::TrackConfig;
    use crate::track::beam::harmonic::HarmonicSolver;

    /// The point receptance of the modal model (its complex modes and the static correction)
    /// at mid-span of the central bay against the full mesh's frequency-domain solve, for two
    /// modal limits: the largest relative error up to 500 Hz and from 800 Hz to 2 kHz.
    fn errors(f_max: f64) -> (f64, f64) {
        let t = BeamTrack::new(&TrackConfig::default()).unwrap();
        let basis = ModalBasis::build(&t, f_max).unwrap();
        let p = t.sleeper_nodes()[34] + 80;
        let mut rows = NodeRows::new(basis.lambda.len(), basis.nt);
        basis.node_rows_into(p, &mut rows);
        let mut h = HarmonicSolver::new(&t);
        let r: f64 = rows.tr.iter().map(|x| x * x).sum::<f64>() + basis.interior_flexibility(p, p);
        let (mut low, mut high): (f64, f64) = (0.0, 0.0);
        for f in [
            50.0, 100.0, 300.0, 500.0, 800.0, 900.0, 1000.0, 1100.0, 1500.0, 2000.0,
        ] {
            let w = 2.0 * std::f64::consts::PI * f;
            h.solve(w, &[(p, 1.0)], c64::new(0.0, 0.0));
            let fe = h.displacement(&[(p, 1.0)]);
            let fe = c64::new(fe.re, fe.im);
            let mut m = c64::new(r, 0.0);
            let iw = c64::new(0.0, w);
            for (j, &l) in basis.lambda.iter().enumerate() {
                let c = c64::new(rows.cz.0[j], rows.cz.1[j]);
                let b = c64::new(rows.b.0[j], rows.b.1[j]);
                // A kept mode of a conjugate pair carries the factor 2 in its output row.
                m += if l.im > 0.0 {
                    0.5 * (c * b / (iw - l) + c.conj() * b.conj() / (iw - l.conj()))
                } else {
                    c * b / (iw - l)
                };
            }
            let e = (m - fe).norm() / fe.norm();
            if f <= 500.0 {
                low = low.max(e);
            } else {
                high = high.max(e);
            }
        }
        (low, high)
    }

    /// Measured (with the pads' augmentation modes): 5 kHz, 0.28 % to 500 Hz and 4.7 % from
    /// 800 Hz to 2 kHz; 10 kHz, 0.049 % and 0.81 %. Both fall with the modal limit about as
    /// (f/f_max)², the quasi-static correction's error, and with the masters' spacing (which
    /// the limit sets): on a 14-bay track at 5 kHz, the error above 800 Hz at a sleeper is
    /// 3.7 % with the default spacing (18 elements), 0.16 % with masters every 4 elements and
    /// 5e-6 with every node a master. The largest errors are at the pinned-pinned dip, where
    /// the receptance is smallest.
    #[test]
    fn point_receptance_matches_the_full_mesh_and_converges_with_the_modal_limit() {
        let (l5, h5) = errors(5000.0);
        let (l10, h10) = errors(10000.0);
        eprintln!("5 kHz: {l5:e} {h5:e}; 10 kHz: {l10:e} {h10:e}");
        assert!(l5 < 4e-3 && l10 < 0.3 * l5, "to 500 Hz: {l5:e}, {l10:e}");
        assert!(
            h5 < 6e-2 && h10 < 0.3 * h5,
            "800 Hz – 2 kHz: {h5:e}, {h10:e}"
        );
    }
}
