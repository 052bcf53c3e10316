//! The plane model in the time domain: deformable wheels rolling on the plane track with
//! frictional contact, explicit central differences with lumped masses (the scheme of
//! [`crate::integrate::central_difference`], specialised with a contact correction).
//!
//! **Wheel kinematics (one corotational frame per wheel).** A wheel node's inertial position
//! is `y = C₀ + X + d` (reference centre C₀, reference offset X, inertial displacement d). The
//! wheel is linear elastic in the frame that moves with its rigid axle: centre `C₀ + a`,
//! rotation θ, so the body-frame deformation is `q = Rᵀ(θ)(X + d − a) − X` and the internal
//! force `f = R(θ) K q`. The axle circle is rigid: its nodes sit at `q = 0`. Rigid motion of
//! any size gives no strain, so the wheel may turn by many radians; strains stay small
//! (≈ 1e-3), so `K` is the small-strain stiffness. Inertia is integrated in the inertial frame,
//! so centrifugal and Coriolis effects come out of the scheme exactly, with no fictitious
//! forces.
//!
//! **Axle.** The vehicle owns the axle's vertical motion (interface kind "axle"): each step it
//! sends the axle height; the track returns the vertical force the disc exerts on the axle,
//! `F = −Σ_ring (R K q)_z`. The axle's x is the prescribed travel; θ is `−(x − x₀)/R` (rolling
//! without slip) or a degree of freedom driven by the disc's torque (free rolling, rotary
//! inertia `½ m_axle r_axle²` plus the axle circle's nodes). The disc's mass lumped on the
//! axle circle moves with the axle, so the vehicle carries it ([`axle_body_mass`]).
//!
//! **Contact (kinematic, node to segment).** After the predictor (every node advanced without
//! contact) each wheel's tread nodes near its lowest point are checked against the rail's
//! running surface (linear between the deformed surface nodes, normal along z: the surface
//! slope under load stays below 1e-3). Penetrating nodes get the normal forces λ ≥ 0 that
//! close the predicted gaps exactly, solved by projected Gauss–Seidel over the slave node and
//! its two master nodes' lumped masses, then the tangential forces that cancel the predicted
//! slip, capped at μλ (Coulomb, static = dynamic). The forces act as loads of step n, so the
//! corrected positions at n+1 have no penetration beyond [`PENETRATION_BOUND`] (1e-11 m).
//!
//! **Start.** From the static contact solution of [`super::contact::solve_static`] (rail and
//! wheels under the static axle loads), at rest or rolling rigidly at the initial speed.
//!
//! **Threads.** The element loop over track and wheels is one table
//! ([`super::kernel::ElementTable`]); a [`ForcePool`] worker sums the second half. Node
//! updates and contact run on the calling thread. Bit-identical for one or two threads.

use std::f64::consts::PI;
use std::sync::Arc;

use super::contact::solve_static;
use super::kernel::{ElementTable, ElementTableBuilder, ForcePool, SplitPtr};
use super::mesh::MeshError;
use super::track::{PlaneError, PlaneTrack, INTEGRATION};
use super::wheel::PlaneWheel;
use crate::config::excitation::ExcitationContext;
use crate::config::{ConfigError, Rolling, RunConfig};
use crate::contact::friction::{coulomb, sticks};
use crate::contact::gap::{segment_gap, segment_parameter};
use crate::contact::Surface as RailSurface;

/// Convergence tolerance of the contact solver [m]: its Gauss–Seidel sweeps stop when no
/// force changes a gap by more than this.
pub const PENETRATION_TOLERANCE: f64 = 1e-12;

/// The stated bound on the penetration a step leaves behind [m] (ten sweeps' tolerance; the
/// tests check it on rolling runs).
pub const PENETRATION_BOUND: f64 = 1e-11;

/// Largest projected Gauss–Seidel sweeps per step and direction.
const MAX_SWEEPS: usize = 500;

/// Mass of the vehicle's axle body for the plane model [kg]: the rigid axle
/// (`track.plane.wheel.axle_mass`) plus the disc's mass lumped on the axle circle.
pub fn axle_body_mass(cfg: &RunConfig) -> Result<f64, PlaneError> {
    let w = PlaneWheel::build(cfg, [0.0, cfg.track.plane.wheel.radius])?;
    Ok(cfg.track.plane.wheel.axle_mass + w.ring_mass()?)
}

/// The contact of one wheel at the last step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactState {
    /// Total normal force on the wheel [N] (Σ λ).
    pub normal: f64,
    /// Total tangential force on the wheel along +x [N].
    pub tangential: f64,
    /// Tread nodes in contact.
    pub nodes: usize,
    /// Tread nodes sticking.
    pub stick: usize,
    /// Largest nodal pressure λ/(tread spacing × contact thickness) [Pa].
    pub peak_pressure: f64,
    /// Contact length: from the first to the last loaded node, plus one node spacing [m].
    pub length: f64,
    /// x of the force centroid of the contact [m].
    pub centroid: f64,
    /// Largest penetration of a candidate node after the correction [m] (≥ 0).
    pub penetration: f64,
}

/// Energy terms of a rolling run [J].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Energy {
    /// Kinetic energy of track and discs (inertial velocities v_{n−½}).
    pub kinetic: f64,
    /// Kinetic energy of the axles' rotation, ½ I ω² (free rolling only; with rolling without
    /// slip the rotation is prescribed and its work on the discs is external).
    pub axles: f64,
    /// Strain energy of elements and ballast springs.
    pub strain: f64,
    /// Dissipated by the ballast dashpots.
    pub dashpots: f64,
    /// Dissipated by the elements' stiffness-proportional damping (the pads); metered only
    /// after [`PlaneRolling::set_damping_metering`], zero otherwise.
    pub element_damping: f64,
    /// Dissipated by friction (slip work).
    pub friction: f64,
    /// Lost in the contact's normal direction (closing gaps at impact).
    pub contact: f64,
    /// Work done on the discs by the axles (the prescribed motion and the vehicle's force).
    pub external: f64,
}

impl Energy {
    /// kinetic + strain + dissipated − external work: constant for an exact balance.
    pub fn balance(&self) -> f64 {
        self.kinetic
            + self.axles
            + self.strain
            + self.dashpots
            + self.element_damping
            + self.friction
            + self.contact
            - self.external
    }
}

/// A running-surface node of the middle part.
#[derive(Debug, Clone, Copy)]
struct Surface {
    x: f64,
    dof_x: usize,
    dof_z: usize,
}

/// One contact candidate during a step.
#[derive(Debug, Clone, Copy, Default)]
struct Candidate {
    node: usize,
    seg: usize,
    t: f64,
    gap: f64,
    gap_before: f64,
    slip: f64,
    w_n: f64,
    lambda: f64,
    tau: f64,
}

/// One wheel of a rolling run.
#[derive(Debug, Clone)]
struct Wheel {
    off: usize,
    xref: Vec<[f64; 2]>,
    centre0: [f64; 2],
    radius: f64,
    d: Vec<f64>,
    vd: Vec<f64>,
    mass: Vec<f64>,
    /// Δt / mass per node (0 on the axle ring).
    dt_mass: Vec<f64>,
    free: Vec<u32>,
    ring: Vec<u32>,
    tread: Vec<u32>,
    tread_h: f64,
    a: [f64; 2],
    theta: f64,
    omega: f64,
    inertia: f64,
    force: [f64; 2],
    torque: f64,
    static_approach: f64,
    contact: ContactState,
    ring_prev: Vec<[f64; 4]>,
    ring_started: bool,
    a_prev: [f64; 2],
}

/// The rolling plane model: track and wheels.
pub struct PlaneRolling {
    /// The irregularity term in the node-to-segment gap (`[[excitation]]`).
    irregularity: RailSurface,
    track: PlaneTrack,
    nt: usize,
    n: usize,
    table: Arc<ElementTable>,
    pool: ForcePool,
    threads: usize,
    s: Vec<f64>,
    v: Vec<f64>,
    f0: Vec<f64>,
    f1: Vec<f64>,
    mass: Vec<f64>,
    /// Δt / mass per state entry (0 where the mass is 0).
    dt_mass: Vec<f64>,
    spring_k: Vec<f64>,
    spring_c: Vec<f64>,
    damped: Vec<u32>,
    /// Track DOFs with a ballast spring or dashpot, ascending.
    sprung: Vec<u32>,
    /// Whether `f0`, `f1` are all zero (the last `advance` consumed them).
    forces_clear: bool,
    /// Meter the elements' damping power every step (an extra pass over the damped elements).
    meter_damping: bool,
    /// Track DOFs `0..predict_split` are predicted on the calling thread, the rest on the
    /// worker; each wheel's free nodes are split in halves the same way.
    predict_split: usize,
    /// The wheels' views for the two threads' jobs, rebuilt by each job (kept for its
    /// allocation).
    views: Vec<WheelView>,
    surface: Vec<Surface>,
    surface_h: f64,
    wheels: Vec<Wheel>,
    cand: Vec<Candidate>,
    fz: Vec<f64>,
    fx: Vec<f64>,
    dt: f64,
    stable_dt: f64,
    mu: f64,
    rolling: Rolling,
    thickness: f64,
    window: usize,
    energy: Energy,
    step: u64,
    error: Option<String>,
    /// `integration.subcycling_levels`.
    sub_levels: usize,
    /// Each track DOF's own stable step [s]: the smallest of the elements that read it (with
    /// `sub_levels` > 0 only), and the part and own step of the coarsest element.
    entry_step: Vec<f64>,
    coarsest: (super::track::Part, f64),
    /// The multi-rate step's lists, once [`set_subcycling`](PlaneRolling::set_subcycling) ran.
    sub: Option<Subcycling>,
    /// The element table of the multi-rate step (`pool`'s), by level with scaled matrices.
    leveled: Option<Arc<ElementTable>>,
}

/// The margin of a multi-rate level: level l needs 2ˡ Δt ≤ 0.9 × the own stable step of
/// a DOF of it (the smallest of its elements' and its Gershgorin bound's).
const LEVEL_MARGIN: f64 = 0.9;

/// The track DOFs of a multi-rate step (an asynchronous step: each element gives its
/// nodes an impulse of its force times its own step 2ˡ Δt every 2ˡ steps, and each node moves
/// at its velocity between impulses). A DOF at rate r (the lowest level of the elements that
/// read it) takes its impulses and moves on by 2ʳ Δt every 2ʳ steps, so that it is where the
/// elements read it, when they read it.
#[derive(Debug, Default)]
struct Subcycling {
    /// The highest level L: every element is due at steps that are multiples of 2ᴸ.
    top: u32,
    /// `rate[r]`: the DOFs at rate r, without ballast springs (the ballast DOFs are all at
    /// rate 0: `sprung`).
    rate: Vec<Runs>,
    /// DOFs at each rate (the ballast ones at 0).
    dofs: Vec<usize>,
}

impl Subcycling {
    /// The highest level at its own step at step `n`: L at multiples of 2ᴸ, else the
    /// trailing zeros of n.
    fn active(&self, n: u64) -> usize {
        (n.trailing_zeros().min(self.top)) as usize
    }
}

/// Thread `t`'s half of `l`.
#[inline]
fn half_of(l: &[u32], t: usize) -> &[u32] {
    let m = l.len() / 2;
    if t == 0 {
        &l[..m]
    } else {
        &l[m..]
    }
}

/// An ascending list of DOFs as runs of consecutive entries `lo..hi`, in two halves of the
/// list for the two threads (the first and the second half of its DOFs, as [`half_of`]):
/// the loops over a run are over slices, which vectorise, and stream through memory.
#[derive(Debug, Default)]
struct Runs {
    halves: [Vec<(u32, u32)>; 2],
}

impl Runs {
    fn of(list: &[u32]) -> Self {
        let runs = |l: &[u32]| {
            let mut r: Vec<(u32, u32)> = Vec::new();
            for &i in l {
                match r.last_mut() {
                    Some(last) if last.1 == i => last.1 = i + 1,
                    _ => r.push((i, i + 1)),
                }
            }
            r
        };
        Self {
            halves: [runs(half_of(list, 0)), runs(half_of(list, 1))],
        }
    }
}

/// A DOF's own stable step: the element's `2/ω (√(1+ξ²) − ξ)` with ξ = βω/2 for its
/// stiffness-proportional damping β, ω² its own largest eigenvalue `lambda`.
fn damped_stable_step(lambda: f64, beta: f64) -> f64 {
    let w = lambda.sqrt();
    let xi = 0.5 * beta * w;
    2.0 / w * ((1.0 + xi * xi).sqrt() - xi)
}

/// One wheel's state for the two threads of a job ([`PlaneRolling::forces`]'s frame change,
/// [`PlaneRolling::advance`]'s predictor): thread `t` updates the entries of the free nodes
/// of its half [`WheelView::half`] only, so the two write disjoint entries.
#[derive(Clone, Copy)]
struct WheelView {
    /// The wheel's first state entry.
    off: usize,
    free: *const u32,
    nfree: usize,
    xref: *const [f64; 2],
    d: *mut f64,
    vd: *mut f64,
    dt_mass: *const f64,
    /// cos θ, sin θ of the wheel's angle.
    c: f64,
    sn: f64,
    /// The axle's displacement.
    a: [f64; 2],
}

// SAFETY: the two threads of a job write disjoint entries (their halves of the free nodes).
unsafe impl Send for WheelView {}
unsafe impl Sync for WheelView {}

impl WheelView {
    /// The view of `w`; valid while `w` is neither moved nor resized.
    fn of(w: &mut Wheel) -> Self {
        Self {
            off: w.off,
            free: w.free.as_ptr(),
            nfree: w.free.len(),
            xref: w.xref.as_ptr(),
            d: w.d.as_mut_ptr(),
            vd: w.vd.as_mut_ptr(),
            dt_mass: w.dt_mass.as_ptr(),
            c: w.theta.cos(),
            sn: w.theta.sin(),
            a: w.a,
        }
    }

    /// The free nodes of thread `t`'s half (`t` 0 or 1).
    ///
    /// # Safety
    /// The wheel must be alive and unchanged in size since [`WheelView::of`].
    unsafe fn half(&self, t: usize) -> &[u32] {
        let mid = self.nfree / 2;
        let (lo, hi) = if t == 0 { (0, mid) } else { (mid, self.nfree) };
        // SAFETY: the caller's promise; `free` holds `nfree` entries.
        unsafe { std::slice::from_raw_parts(self.free.add(lo), hi - lo) }
    }

    /// The predictor of the free nodes `free` (a half of this wheel's) in the inertial
    /// frame; the forces `f0`, `f1` (state buffers from entry 0) are consumed (zeroed).
    ///
    /// # Safety
    /// As for [`half`](Self::half); `f0`, `f1` hold the whole state; no other thread
    /// touches these nodes' entries.
    unsafe fn predict(&self, free: &[u32], f0: *mut f64, f1: *mut f64, dt: f64) {
        let (c, sn) = (self.c, self.sn);
        for &f in free {
            let i = f as usize;
            let k = 2 * i;
            let g = self.off + k;
            // SAFETY: node `i` is a node of the wheel (`free` ⊂ 0..nodes), its entries
            // `off + 2i`, `off + 2i + 1` inside the state; the caller's promise.
            unsafe {
                let fi = rot(
                    c,
                    sn,
                    [*f0.add(g) + *f1.add(g), *f0.add(g + 1) + *f1.add(g + 1)],
                );
                *f0.add(g) = 0.0;
                *f0.add(g + 1) = 0.0;
                *f1.add(g) = 0.0;
                *f1.add(g + 1) = 0.0;
                let dm = *self.dt_mass.add(i);
                let (vd, d) = (self.vd, self.d);
                *vd.add(k) -= dm * fi[0];
                *vd.add(k + 1) -= dm * fi[1];
                *d.add(k) += dt * *vd.add(k);
                *d.add(k + 1) += dt * *vd.add(k + 1);
            }
        }
    }

    /// The free nodes `free`' state in the wheel's frame: `s` (the whole state) from the
    /// inertial displacements, the angle and the axle's displacement.
    ///
    /// # Safety
    /// As for [`predict`](Self::predict), with `s` for `f0`, `f1`.
    unsafe fn body_frame_state(&self, free: &[u32], s: *mut f64) {
        let (c, sn, [ax, az]) = (self.c, self.sn, self.a);
        for &f in free {
            let i = f as usize;
            // SAFETY: as in `predict`.
            unsafe {
                let x = *self.xref.add(i);
                let p = [
                    x[0] + *self.d.add(2 * i) - ax,
                    x[1] + *self.d.add(2 * i + 1) - az,
                ];
                let q = rot_t(c, sn, p);
                *s.add(self.off + 2 * i) = q[0] - x[0];
                *s.add(self.off + 2 * i + 1) = q[1] - x[1];
            }
        }
    }
}

/// The track predictor over one range of DOFs: `(s, v, f0, f1)` and `(Δt/m, ballast k,
/// ballast c)` of the range, and the range's ballast DOFs (ascending, range-local). The runs
/// between ballast DOFs vectorise; the forces are consumed (zeroed).
fn predict_track(
    (s, v, f0, f1): (&mut [f64], &mut [f64], &mut [f64], &mut [f64]),
    (dm, kb, cb): (&[f64], &[f64], &[f64]),
    sprung: impl Iterator<Item = usize>,
    dt: f64,
) {
    let n = s.len();
    let mut lo = 0;
    for j in sprung.chain([n]) {
        predict(
            &mut s[lo..j],
            &mut v[lo..j],
            &mut f0[lo..j],
            &mut f1[lo..j],
            &dm[lo..j],
            dt,
        );
        if j < n {
            let k = j..j + 1;
            predict_sprung(
                (
                    &mut s[k.clone()],
                    &mut v[k.clone()],
                    &mut f0[k.clone()],
                    &mut f1[k],
                ),
                (dm[j], kb[j], cb[j]),
                dt,
            );
        }
        lo = j + 1;
    }
}

/// The predictor of one track DOF with a ballast spring and dashpot: `(s, v, f0, f1)` its
/// one-entry slices, `(Δt/m, k, c)`; `f = f0 + f1 + k s + c v`, the forces consumed.
#[inline]
fn predict_sprung(
    (s, v, f0, f1): (&mut [f64], &mut [f64], &mut [f64], &mut [f64]),
    (dm, kb, cb): (f64, f64, f64),
    dt: f64,
) {
    let f = f0[0] + f1[0] + kb * s[0] + cb * v[0];
    f0[0] = 0.0;
    f1[0] = 0.0;
    let vn = v[0] - f * dm;
    v[0] = vn;
    s[0] += dt * vn;
}

/// `v ← v − (Δt/m) f`, `s ← s + Δt v` over a run of track DOFs without ballast springs, with
/// `f = f0 + f1` consumed (zeroed); slices of one length, so that it vectorises.
#[inline]
fn predict(s: &mut [f64], v: &mut [f64], f0: &mut [f64], f1: &mut [f64], dm: &[f64], dt: f64) {
    let n = s.len();
    let (v, f0, f1, dm) = (&mut v[..n], &mut f0[..n], &mut f1[..n], &dm[..n]);
    for i in 0..n {
        let f = f0[i] + f1[i];
        f0[i] = 0.0;
        f1[i] = 0.0;
        let vn = v[i] - f * dm[i];
        v[i] = vn;
        s[i] += dt * vn;
    }
}

#[inline]
fn rot(c: f64, s: f64, v: [f64; 2]) -> [f64; 2] {
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

#[inline]
fn rot_t(c: f64, s: f64, v: [f64; 2]) -> [f64; 2] {
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}

impl PlaneRolling {
    /// The track of `cfg` with one wheel at each of `x_start` [m] in static contact under the
    /// axle loads `loads` [N]; the step is `safety` × the stable limit, or `time_step` [s] when
    /// given; `threads` 1 or 2.
    pub fn new(
        cfg: &RunConfig,
        x_start: &[f64],
        loads: &[f64],
        threads: usize,
    ) -> Result<Self, PlaneError> {
        let track = PlaneTrack::build(cfg)?;
        let radius = cfg.track.plane.wheel.radius;
        let h = track.contact_element_size;
        for &x in x_start {
            let (lo, hi) = (x - 0.05, x + 0.05);
            if lo < track.middle.0 || hi > track.middle.1 {
                return Err(PlaneError::Rolling(format!(
                    "a wheel starts at x = {x} m, outside the middle part x ∈ [{:.4}, {:.4}] m; \
                     set track.plane.middle_placement = \"path\"",
                    track.middle.0, track.middle.1
                )));
            }
        }
        let built: Vec<PlaneWheel> = x_start
            .iter()
            .map(|&x| PlaneWheel::build(cfg, [x, radius]))
            .collect::<Result<_, _>>()?;
        // Track and wheels together within the set-up's element limit, checked on the meshes
        // before anything is assembled.
        let limit = crate::config::ranges::MAX_PLANE_ELEMENTS;
        let wheel_elements = built.first().map_or(0, |w| w.mesh.elements.len());
        let total =
            track.mesh.elements.len() + built.iter().map(|w| w.mesh.elements.len()).sum::<usize>();
        if total > limit {
            return Err(MeshError::Layout(format!(
                "the plane model has {total} elements ({} of the track, {wheel_elements} per \
                 wheel), more than the {limit} a set-up can hold (≈ 11 kB each); coarsen \
                 track.plane.contact_element_size (now {} m), which sets the wheel's tread too, \
                 give the wheel more coarsening steps (track.plane.wheel.transitions, now {}), \
                 or coarsen the rail (track.plane.rail_element_size)",
                track.mesh.elements.len(),
                cfg.track.plane.contact_element_size,
                cfg.track.plane.wheel.transitions
            ))
            .into());
        }
        let sys = track.assemble()?;
        let red = &sys.reduction;
        let nt = red.n_free();
        let mu = cfg.track.plane.friction_coefficient;
        let b = cfg.track.plane.wheel.rim_thickness;
        let (a_hertz, _) = super::contact::hertz_line(
            loads.iter().fold(0.0f64, |a, &l| a.max(l)).max(1.0),
            b,
            radius,
            cfg.track.rail.youngs_modulus,
        );
        let window = (3.0 * a_hertz).max(0.01);
        let stat = solve_static(&track, &sys, &built, loads, mu, window)?;

        // State layout: track free DOFs, then each wheel's mesh DOFs.
        let mut n = nt;
        let mut wheels = Vec::with_capacity(built.len());
        for (w, st) in built.iter().zip(&stat.wheels) {
            let nn = w.mesh.nodes.len();
            let masses = w.node_masses()?;
            let mut is_ring = vec![false; nn];
            for &r in &w.axle_ring {
                is_ring[r] = true;
            }
            let xref: Vec<[f64; 2]> = w
                .mesh
                .nodes
                .iter()
                .map(|p| [p[0] - w.centre[0], p[1] - w.centre[1]])
                .collect();
            let ring_mass: f64 = w.axle_ring.iter().map(|&r| masses[r]).sum();
            let ar = cfg.track.plane.wheel.axle_radius;
            let inertia = 0.5 * cfg.track.plane.wheel.axle_mass * ar * ar + ring_mass * ar * ar;
            let a = [0.0, -st.approach];
            let mut d = vec![0.0; 2 * nn];
            for i in 0..nn {
                if !is_ring[i] {
                    d[2 * i] = st.displacement[2 * i];
                    d[2 * i + 1] = st.displacement[2 * i + 1];
                }
                d[2 * i] += a[0];
                d[2 * i + 1] += a[1];
            }
            wheels.push(Wheel {
                off: n,
                xref,
                centre0: w.centre,
                radius,
                vd: vec![0.0; 2 * nn],
                d,
                mass: (0..nn)
                    .map(|i| if is_ring[i] { 0.0 } else { masses[i] })
                    .collect(),
                dt_mass: vec![0.0; nn],
                free: (0..nn as u32).filter(|&i| !is_ring[i as usize]).collect(),
                ring: w.axle_ring.iter().map(|&r| r as u32).collect(),
                tread: w.tread.iter().map(|&t| t as u32).collect(),
                tread_h: w.tread_element_size,
                a,
                theta: 0.0,
                omega: 0.0,
                inertia,
                force: [0.0; 2],
                torque: 0.0,
                static_approach: st.approach,
                contact: ContactState::default(),
                ring_prev: vec![[0.0; 4]; w.axle_ring.len()],
                ring_started: false,
                a_prev: a,
            });
            n += 2 * nn;
        }

        let mut builder = ElementTableBuilder::default();
        builder.add_plane_track(&track, red)?;
        for (w, wb) in built.iter().zip(&wheels) {
            builder.add_rotational_mesh(&w.mesh, INTEGRATION, w.centre, wb.off)?;
        }
        let table = Arc::new(builder.finish(n));

        // The multi-rate step's grouping: each track DOF's own stable step.
        let sub_levels = cfg.integration.subcycling_levels;
        let mut entry_step = Vec::new();
        let mut coarsest = (super::track::Part::RailMiddle, 0.0);
        if sub_levels > 0 {
            entry_step = vec![f64::INFINITY; nt];
            for e in 0..track.mesh.elements.len() {
                let beta = if track.parts[e] == super::track::Part::Pad {
                    track.pad_beta
                } else {
                    0.0
                };
                let lambda = track.mesh.element(e).max_eigenvalue(INTEGRATION)?;
                let step = damped_stable_step(lambda, beta);
                if step > coarsest.1 {
                    coarsest = (track.parts[e], step);
                }
                let mut set = |i: usize| entry_step[i] = entry_step[i].min(step);
                for &node in &track.mesh.elements[e].nodes {
                    for d in [2 * node, 2 * node + 1] {
                        match red.free_index(d) {
                            Some(i) => set(i),
                            None => red.weights(d).iter().for_each(|&(i, _)| set(i)),
                        }
                    }
                }
            }
        }

        let mut mass = vec![0.0; n];
        for &(i, _, v) in &sys.mass {
            mass[i] += v;
        }
        if let Some(i) = mass[..nt].iter().position(|&m| m <= 0.0) {
            return Err(PlaneError::Solve(format!("free track DOF {i} has no mass")));
        }
        for wb in &wheels {
            for (i, &m) in wb.mass.iter().enumerate() {
                mass[wb.off + 2 * i] = m;
                mass[wb.off + 2 * i + 1] = m;
            }
        }
        let (spring_k, spring_c) = track.reduced_springs(red);
        if sub_levels > 0 {
            // Each DOF's Gershgorin bound on the largest eigenvalue of its rows of the reduced
            // (tied) system, Σⱼ |Kᵢⱼ| / √(mᵢ mⱼ) + kᵢ/mᵢ.
            let mut row = vec![0.0; nt];
            for &(i, j, k) in &sys.stiffness {
                if i < nt && j < nt {
                    row[i] += k.abs() / (mass[i] * mass[j]).sqrt();
                }
            }
            for i in 0..nt {
                let g = row[i] + spring_k[i] / mass[i];
                entry_step[i] = entry_step[i].min(2.0 / g.sqrt());
            }
        }
        let damped = (0..nt as u32)
            .filter(|&i| spring_c[i as usize] != 0.0)
            .collect();
        let sprung = (0..nt as u32)
            .filter(|&i| spring_k[i as usize] != 0.0 || spring_c[i as usize] != 0.0)
            .collect();
        let surface = track
            .running_surface
            .iter()
            .map(|&node| Surface {
                x: track.mesh.nodes[node][0],
                dof_x: red.free_index(2 * node).unwrap_or(usize::MAX),
                dof_z: red.free_index(2 * node + 1).unwrap_or(usize::MAX),
            })
            .collect::<Vec<_>>();
        let n_surface = surface.len();
        let tread_h = wheels.first().map_or(h, |w| w.tread_h);
        let window_nodes = ((window / tread_h).ceil() as usize).max(3) + 2;

        let mut s = vec![0.0; n];
        s[..nt].copy_from_slice(&stat.track_displacement);
        let pool = ForcePool::new(Arc::clone(&table), threads);
        let mut solver = Self {
            irregularity: RailSurface::smooth(),
            track,
            nt,
            n,
            table,
            pool,
            threads: threads.clamp(1, 2),
            s,
            v: vec![0.0; n],
            f0: vec![0.0; n],
            f1: vec![0.0; n],
            dt_mass: vec![0.0; n],
            mass,
            spring_k,
            spring_c,
            damped,
            sprung,
            forces_clear: false,
            meter_damping: false,
            // Each thread also predicts half of every wheel's free nodes.
            predict_split: nt / 2,
            views: Vec::new(),
            surface,
            surface_h: h,
            wheels,
            cand: Vec::with_capacity(4 * window_nodes + 8),
            fz: vec![0.0; n_surface],
            fx: vec![0.0; n_surface],
            dt: 0.0,
            stable_dt: 0.0,
            mu,
            rolling: cfg.track.plane.wheel.rolling,
            thickness: b,
            window: window_nodes,
            energy: Energy::default(),
            step: 0,
            error: None,
            sub_levels,
            entry_step,
            coarsest,
            sub: None,
            leveled: None,
        };
        let lambda = solver.max_eigenvalue(80);
        solver.stable_dt = 2.0 / (1.02 * lambda).sqrt();
        Ok(solver)
    }

    /// Largest eigenvalue of M⁻¹K with the axle circles held [1/s²] (power iteration).
    fn max_eigenvalue(&self, iterations: usize) -> f64 {
        let n = self.n;
        let held = |i: usize| self.mass[i] == 0.0;
        let mut x: Vec<f64> = (0..n)
            .map(|i| {
                if held(i) {
                    0.0
                } else if (i * 2654435761) % 7 < 3 {
                    1.0
                } else {
                    -1.0
                }
            })
            .collect();
        let zero = vec![0.0; n];
        let mut kx = vec![0.0; n];
        let mut lambda = 0.0;
        for _ in 0..iterations {
            self.table.force(&x, &zero, &mut kx);
            for i in 0..self.nt {
                kx[i] += self.spring_k[i] * x[i];
            }
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..n {
                if !held(i) {
                    num += x[i] * kx[i];
                    den += x[i] * self.mass[i] * x[i];
                }
            }
            lambda = num / den;
            let mut norm = 0.0;
            for i in 0..n {
                x[i] = if held(i) { 0.0 } else { kx[i] / self.mass[i] };
                norm += x[i] * x[i] * if held(i) { 0.0 } else { self.mass[i] };
            }
            let s = 1.0 / norm.sqrt();
            x.iter_mut().for_each(|v| *v *= s);
        }
        lambda
    }

    /// Sets the time step [s] (at most the stable limit).
    pub fn set_dt(&mut self, dt: f64) {
        self.dt = dt;
        let over = |m: f64| if m > 0.0 { dt / m } else { 0.0 };
        for (q, &m) in self.dt_mass.iter_mut().zip(&self.mass) {
            *q = over(m);
        }
        for w in &mut self.wheels {
            for (q, &m) in w.dt_mass.iter_mut().zip(&w.mass) {
                *q = over(m);
            }
        }
    }

    /// Groups the track by level for the multi-rate step of `integration.subcycling_levels`
    /// L at the step of [`set_dt`](Self::set_dt) (call it after that; nothing with L = 0):
    /// each track DOF at the highest level l ≤ L with 2ˡ Δt ≤ 0.9 × its own stable step
    /// (the smallest of the elements that read it, and 2/√ of its Gershgorin bound), the
    /// running surface's and the ballast's DOFs and the wheels at level 0, levels graded so
    /// that an element's DOFs are at most one level apart, each element at the lowest level
    /// of its DOFs. An L above the highest level any DOF reaches is refused, naming the
    /// coarsest elements.
    pub fn set_subcycling(&mut self) -> Result<(), ConfigError> {
        let top = self.sub_levels;
        if top == 0 {
            return Ok(());
        }
        let dt = self.dt;
        assert!(dt > 0.0, "set_subcycling before set_dt");
        let mut level = vec![0u8; self.n];
        for (i, &step) in self.entry_step.iter().enumerate() {
            let mut l = 0;
            while l < top && 2f64.powi(l as i32 + 1) * dt <= LEVEL_MARGIN * step {
                l += 1;
            }
            level[i] = l as u8;
        }
        for &i in &self.sprung {
            level[i as usize] = 0;
        }
        for s in &self.surface {
            for d in [s.dof_x, s.dof_z] {
                if d < self.nt {
                    level[d] = 0;
                }
            }
        }
        self.table.grade_levels(&mut level);
        let reached = level.iter().copied().max().unwrap_or(0) as usize;
        if reached < top {
            let (part, step) = self.coarsest;
            return Err(ConfigError::range(
                "integration.subcycling_levels",
                top,
                format!(
                    "0 ..= {reached} on this mesh at Δt = {dt:.4e} s: its coarsest elements \
                     ({}) have an own stable step of {step:.4e} s = {:.1} Δt, and a DOF \
                     at level l needs 2^l Δt ≤ {LEVEL_MARGIN} × its own stable step (its \
                     elements' and its Gershgorin bound's), its elements' DOFs at most one \
                     level apart",
                    part.name(),
                    step / dt
                ),
            ));
        }
        let table = Arc::new(self.table.with_levels(&level));
        let low = table.lowest_reader_level();
        let mut rate = vec![Vec::new(); top + 1];
        let mut dofs = vec![0; top + 1];
        let mut is_sprung = vec![false; self.nt];
        for &i in &self.sprung {
            is_sprung[i as usize] = true;
        }
        for i in 0..self.nt {
            // An entry no element reads steps at its level.
            let r = low[i].min(level[i]) as usize;
            dofs[r] += 1;
            if !is_sprung[i] {
                rate[r].push(i as u32);
            }
        }
        let sub = Subcycling {
            top: top as u32,
            rate: rate.iter().map(|c| Runs::of(c)).collect(),
            dofs,
        };
        // The old pool's worker ends before the new one starts. `table` stays the unscaled
        // one, for the energy meters.
        self.pool = ForcePool::new(Arc::clone(&table), 1);
        self.pool = ForcePool::new(Arc::clone(&table), self.threads);
        self.leveled = Some(table);
        self.sub = Some(sub);
        Ok(())
    }

    /// With multi-rate stepping, the track DOFs and the elements at each level (from level 0),
    /// and the single-rate equivalent element updates per step's actual ones.
    pub fn subcycling(&self) -> Option<(Vec<usize>, Vec<usize>, f64)> {
        let sub = self.sub.as_ref()?;
        let elements = self.leveled.as_ref()?.elements_by_level();
        let per_step: f64 = elements
            .iter()
            .enumerate()
            .map(|(l, &c)| c as f64 / 2f64.powi(l as i32))
            .sum();
        Some((
            sub.dofs.clone(),
            elements,
            self.table.elements() as f64 / per_step,
        ))
    }

    /// Meters the energy the elements' stiffness-proportional damping (the pads) dissipates,
    /// into [`Energy::element_damping`]: `Δt βₑ vᵀ Kₑ v` at v_{n+½} every step, as the ballast
    /// dashpots are metered. Off by default: it costs a pass over the damped elements (pads)
    /// per step, and only the energy balance needs it.
    pub fn set_damping_metering(&mut self, on: bool) {
        self.meter_damping = on;
    }

    /// Starts every wheel rolling rigidly at `speed` [m/s] along +x (no slip: ω = −V/R); the
    /// track at rest in its static deflection.
    pub fn set_rolling_speed(&mut self, speed: f64) {
        for w in &mut self.wheels {
            let omega = -speed / w.radius;
            w.omega = omega;
            for i in 0..w.xref.len() {
                let r = [
                    w.xref[i][0] + w.d[2 * i] - w.a[0],
                    w.xref[i][1] + w.d[2 * i + 1] - w.a[1],
                ];
                w.vd[2 * i] = speed - omega * r[1];
                w.vd[2 * i + 1] = omega * r[0];
            }
        }
    }

    /// Sets wheel `i`'s angular velocity ω_{−½} [rad/s] for free rolling, with the disc
    /// spinning rigidly about its axle.
    pub fn set_spin(&mut self, i: usize, omega: f64) {
        let w = &mut self.wheels[i];
        w.omega = omega;
        for k in 0..w.xref.len() {
            let r = [
                w.xref[k][0] + w.d[2 * k] - w.a[0],
                w.xref[k][1] + w.d[2 * k + 1] - w.a[1],
            ];
            w.vd[2 * k] = -omega * r[1];
            w.vd[2 * k + 1] = omega * r[0];
        }
    }

    /// Lifts wheel `i` and its axle by `dz` [m] (e.g. clear of the rail for a spin test).
    pub fn lift_wheel(&mut self, i: usize, dz: f64) {
        let w = &mut self.wheels[i];
        w.a[1] += dz;
        for k in 0..w.xref.len() {
            w.d[2 * k + 1] += dz;
        }
    }

    /// Moves wheel `i` and its axle along the track by `dx` [m] as a rigid body (as
    /// [`lift_wheel`](Self::lift_wheel) does vertically; e.g. off the fine middle part, for a
    /// test of the contact's failure path).
    pub fn shift_wheel(&mut self, i: usize, dx: f64) {
        let w = &mut self.wheels[i];
        w.a[0] += dx;
        for k in 0..w.xref.len() {
            w.d[2 * k] += dx;
        }
    }

    /// Places the axles and computes the internal forces of step n: `x` [m] the axle centres
    /// along the track, `z` [m] their vertical displacements (z up) from the reference height
    /// (the radius above the undeformed running surface).
    pub fn forces(&mut self, x: &[f64], z: &[f64]) {
        for (k, w) in self.wheels.iter_mut().enumerate() {
            let ax = x
                .get(k)
                .map_or(w.centre0[0] + w.a[0], |&x| x - w.centre0[0]);
            let az = z.get(k).copied().unwrap_or(w.a[1]);
            w.a = [ax, az];
            if self.rolling == Rolling::NoSlip {
                w.theta = -ax / w.radius;
            }
            let (c, sn) = (w.theta.cos(), w.theta.sin());
            for &r in &w.ring {
                let i = r as usize;
                let p = rot(c, sn, w.xref[i]);
                w.d[2 * i] = ax + p[0] - w.xref[i][0];
                w.d[2 * i + 1] = az + p[1] - w.xref[i][1];
                self.s[w.off + 2 * i] = 0.0;
                self.s[w.off + 2 * i + 1] = 0.0;
            }
        }
        // The free nodes into the wheels' frames, half of each wheel's on each thread.
        let mut views = std::mem::take(&mut self.views);
        views.clear();
        views.extend(self.wheels.iter_mut().map(WheelView::of));
        let s = SplitPtr::new(&mut self.s);
        let job = |t: usize| {
            for w in &views {
                // SAFETY: the wheels are alive and unchanged through `run`; the threads take
                // disjoint halves of the free nodes, whose entries of `s` nothing else
                // touches during `run`.
                unsafe { w.body_frame_state(w.half(t), s.ptr()) };
            }
        };
        self.pool.run(&job);
        self.views = views;
        let level = self
            .sub
            .as_ref()
            .map_or(usize::MAX, |sub| sub.active(self.step));
        self.pool.force_level(
            &self.s,
            &self.v,
            &mut self.f0,
            &mut self.f1,
            !self.forces_clear,
            level,
        );
        self.forces_clear = false;
        // Ring reactions: the force and torque the disc exerts on each axle; their work.
        for w in &mut self.wheels {
            let (c, sn) = (w.theta.cos(), w.theta.sin());
            let (mut fx, mut fz, mut tq) = (0.0, 0.0, 0.0);
            for (j, &r) in w.ring.iter().enumerate() {
                let i = r as usize;
                let k = w.off + 2 * i;
                let fi = rot(
                    c,
                    sn,
                    [self.f0[k] + self.f1[k], self.f0[k + 1] + self.f1[k + 1]],
                );
                // Consumed: the next `forces` finds the buffers clear.
                self.f0[k..k + 2].fill(0.0);
                self.f1[k..k + 2].fill(0.0);
                let lever = rot(c, sn, w.xref[i]);
                fx -= fi[0];
                fz -= fi[1];
                tq -= lever[0] * fi[1] - lever[1] * fi[0];
                // The axle pushes the disc with fi: trapezoidal work over the last step. With
                // free rolling the axle's rotation belongs to the system (its kinetic energy
                // is metered), so only the work of its translation is external.
                let y = [w.d[2 * i], w.d[2 * i + 1]];
                let prev = w.ring_prev[j];
                if w.ring_started {
                    let fm = [0.5 * (prev[2] + fi[0]), 0.5 * (prev[3] + fi[1])];
                    let moved = if self.rolling == Rolling::Free {
                        [w.a[0] - w.a_prev[0], w.a[1] - w.a_prev[1]]
                    } else {
                        [y[0] - prev[0], y[1] - prev[1]]
                    };
                    self.energy.external += fm[0] * moved[0] + fm[1] * moved[1];
                }
                w.ring_prev[j] = [y[0], y[1], fi[0], fi[1]];
            }
            w.ring_started = true;
            w.a_prev = w.a;
            if self.rolling == Rolling::Free {
                // The torque is −∂U/∂θ = Σ (X + q) × K q over every node: the ring term above
                // is the Σ X × Kq part (Σ X × Kq = 0 over the whole disc); the second-order
                // Σ q × Kq keeps the exchange between axle and disc energy-consistent.
                for &f in &w.free {
                    let k = w.off + 2 * f as usize;
                    let (q0, q1) = (self.s[k], self.s[k + 1]);
                    tq += q0 * (self.f0[k + 1] + self.f1[k + 1]) - q1 * (self.f0[k] + self.f1[k]);
                }
            }
            w.force = [fx, fz];
            w.torque = tq;
        }
    }

    /// Vertical force the disc of wheel `i` exerts on its axle at the last [`forces`] [N]
    /// (upwards positive).
    ///
    /// [`forces`]: Self::forces
    pub fn axle_force(&self, i: usize) -> f64 {
        self.wheels[i].force[1]
    }

    /// Advances track and wheels from step n to n+1 with the forces of [`forces`] and the
    /// contact forces that keep the wheels on the rail.
    ///
    /// [`forces`]: Self::forces
    pub fn advance(&mut self) {
        let dt = self.dt;
        // Track and wheel predictors on both threads: the caller takes track DOFs 0..mid
        // and the first half of each wheel's free nodes, the worker mid..nt and the second
        // halves. Each DOF's update stands alone: the same bits with one thread or two. The
        // forces are consumed (zeroed) on the way.
        let (nt, mid) = (self.nt, self.predict_split);
        let mut views = std::mem::take(&mut self.views);
        views.clear();
        views.extend(self.wheels.iter_mut().map(WheelView::of));
        let (s, v) = (SplitPtr::new(&mut self.s), SplitPtr::new(&mut self.v));
        let (f0, f1) = (SplitPtr::new(&mut self.f0), SplitPtr::new(&mut self.f1));
        let (dm, kb, cb, sprung) = (
            &self.dt_mass[..nt],
            &self.spring_k[..nt],
            &self.spring_c[..nt],
            &self.sprung[..],
        );
        let views_ref = &views;
        if let Some(sub) = &self.sub {
            let active = sub.active(self.step);
            let job = move |t: usize| {
                // SAFETY (every `range` below): the runs hold track DOFs (< nt) of buffers of
                // n entries that `self` keeps alive and nothing else touches during `run`;
                // the lists are disjoint and the threads take disjoint halves of each.
                let bufs = |lo: u32, hi: u32| unsafe {
                    let (lo, hi) = (lo as usize, hi as usize);
                    (
                        s.range(lo, hi),
                        v.range(lo, hi),
                        f0.range(lo, hi),
                        f1.range(lo, hi),
                    )
                };
                for &(lo, hi) in &sub.rate[0].halves[t] {
                    let (s, v, f0, f1) = bufs(lo, hi);
                    predict(s, v, f0, f1, &dm[lo as usize..hi as usize], dt);
                }
                for &i in half_of(sprung, t) {
                    let (s, v, f0, f1) = bufs(i, i + 1);
                    let i = i as usize;
                    predict_sprung((s, v, f0, f1), (dm[i], kb[i], cb[i]), dt);
                }
                for r in 1..=active {
                    let drift = dt * (1u64 << r) as f64;
                    for &(lo, hi) in &sub.rate[r].halves[t] {
                        // A DOF's step at rate r: the elements' impulses (over Δt) as the
                        // forces, then on by 2ʳ Δt.
                        let (s, v, f0, f1) = bufs(lo, hi);
                        predict(s, v, f0, f1, &dm[lo as usize..hi as usize], drift);
                    }
                }
                for w in views_ref {
                    // SAFETY: as in the single-rate job below.
                    unsafe { w.predict(w.half(t), f0.ptr(), f1.ptr(), dt) };
                }
            };
            self.pool.run(&job);
        } else {
            let job = move |t: usize| {
                let (lo, hi) = if t == 0 { (0, mid) } else { (mid, nt) };
                // SAFETY: the two calls take the disjoint ranges 0..mid and mid..nt of buffers
                // of n entries that `self` keeps alive and nothing else touches during `run`.
                let (s, v, f0t, f1t) = unsafe {
                    (
                        s.range(lo, hi),
                        v.range(lo, hi),
                        f0.range(lo, hi),
                        f1.range(lo, hi),
                    )
                };
                let (a, b) = (
                    sprung.partition_point(|&j| (j as usize) < lo),
                    sprung.partition_point(|&j| (j as usize) < hi),
                );
                predict_track(
                    (s, v, f0t, f1t),
                    (&dm[lo..hi], &kb[lo..hi], &cb[lo..hi]),
                    sprung[a..b].iter().map(|&j| j as usize - lo),
                    dt,
                );
                for w in views_ref {
                    // SAFETY: the wheels' entries (from nt on) lie outside both track ranges; the
                    // threads take disjoint halves of each wheel's free nodes; the wheels are
                    // alive and unchanged through `run`.
                    unsafe { w.predict(w.half(t), f0.ptr(), f1.ptr(), dt) };
                }
            };
            self.pool.run(&job);
        }
        self.views = views;
        // Dashpots: power c·v_{n−½}·v_{n+½} is approximated by c·v_{n+½}² (one step late).
        for &i in &self.damped {
            let i = i as usize;
            self.energy.dashpots += dt * self.spring_c[i] * self.v[i] * self.v[i];
        }
        if self.meter_damping {
            self.energy.element_damping += dt * self.table.damping_power(&self.v);
        }
        for k in 0..self.wheels.len() {
            if let Err(e) = self.contact(k) {
                self.error.get_or_insert(e);
            }
        }
        // Every force entry was consumed: the track's, the free wheel nodes' here, the axle
        // rings' in `forces`.
        self.forces_clear = true;
        debug_assert!(self.f0.iter().chain(&self.f1).all(|&f| f == 0.0));
        // Free rolling: the axle turns under the disc's torque.
        if self.rolling == Rolling::Free {
            for w in &mut self.wheels {
                w.omega += dt * w.torque / w.inertia;
                w.theta += dt * w.omega;
            }
        }
        self.step += 1;
    }

    /// The error that stopped the contact, if any (e.g. a wheel off the middle part).
    pub fn take_error(&mut self) -> Option<String> {
        self.error.take()
    }

    /// Deformed rail surface at surface node `j` (predicted state): (x, z). A constrained
    /// DOF (`usize::MAX`, the track's fixed ends) does not move.
    #[inline]
    fn surface_at(&self, j: usize) -> [f64; 2] {
        let sf = &self.surface[j];
        let at = |d: usize| self.s.get(d).copied().unwrap_or(0.0);
        [sf.x + at(sf.dof_x), at(sf.dof_z)]
    }

    fn contact(&mut self, k: usize) -> Result<(), String> {
        let dt2 = self.dt * self.dt;
        let ns = self.surface.len();
        let h = self.surface_h;
        let x_first = self.surface[0].x;
        let w = &self.wheels[k];
        let nt = w.tread.len();
        let k0 = ((w.theta * nt as f64 / (2.0 * PI)).round() as i64).rem_euclid(nt as i64);
        self.cand.clear();
        for o in -(self.window as i64)..=(self.window as i64) {
            let node = w.tread[(k0 + o).rem_euclid(nt as i64) as usize] as usize;
            let p = [
                w.centre0[0] + w.xref[node][0] + w.d[2 * node],
                w.centre0[1] + w.xref[node][1] + w.d[2 * node + 1],
            ];
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(format!(
                    "wheel {k}'s tread node {node} is at a non-finite position at step {}: the \
                     solution diverged (check the loads and moduli, e.g. vehicle.dead_force)",
                    self.step
                ));
            }
            if p[1] > 0.01 {
                continue;
            }
            let mut j = (((p[0] - x_first) / h).floor().max(0.0) as usize).min(ns - 2);
            while j + 2 < ns && self.surface_at(j + 1)[0] < p[0] {
                j += 1;
            }
            while j > 0 && self.surface_at(j)[0] > p[0] {
                j -= 1;
            }
            let (s0, s1) = (self.surface_at(j), self.surface_at(j + 1));
            if p[0] < s0[0] || p[0] > s1[0] {
                return Err(format!(
                    "wheel {k} at x = {:.4} m has left the rail's middle part x ∈ [{:.4}, {:.4}] m",
                    w.centre0[0] + w.a[0],
                    self.track.middle.0,
                    self.track.middle.1
                ));
            }
            if self.surface[j].dof_z == usize::MAX || self.surface[j + 1].dof_z == usize::MAX {
                return Err(format!(
                    "wheel {k} reached the tied end of the middle part at x = {:.4} m",
                    p[0]
                ));
            }
            let t = segment_parameter(p[0], s0[0], s1[0]);
            // The node's place on the circumference: the arc in contact (−θR, the rolled
            // distance when rolling without slip) plus its offset from the centre.
            let gap = self.irregularity.node_gap(
                k,
                p[0],
                -w.theta * w.radius + (p[0] - w.centre0[0] - w.a[0]),
                segment_gap(p[1], s0[1], s1[1], t),
            );
            if gap >= 0.0 {
                continue;
            }
            let m_s = w.mass[node];
            let (m0, m1) = (
                self.mass[self.surface[j].dof_z],
                self.mass[self.surface[j + 1].dof_z],
            );
            let w_n = dt2 * (1.0 / m_s + (1.0 - t) * (1.0 - t) / m0 + t * t / m1);
            // Gap and slip increment over the step before the correction.
            let (sv0, sv1) = (
                [self.v[self.surface[j].dof_x], self.v[self.surface[j].dof_z]],
                [
                    self.v[self.surface[j + 1].dof_x],
                    self.v[self.surface[j + 1].dof_z],
                ],
            );
            let rel_vz = w.vd[2 * node + 1] - ((1.0 - t) * sv0[1] + t * sv1[1]);
            let rel_vx = w.vd[2 * node] - ((1.0 - t) * sv0[0] + t * sv1[0]);
            self.cand.push(Candidate {
                node,
                seg: j,
                t,
                gap,
                gap_before: gap - self.dt * rel_vz,
                slip: self.dt * rel_vx,
                w_n,
                lambda: 0.0,
                tau: 0.0,
            });
        }
        let mut out = ContactState::default();
        if self.cand.is_empty() {
            self.wheels[k].contact = out;
            return Ok(());
        }
        // Normal: projected Gauss–Seidel on λ ≥ 0 (the rail nodes' loads in fz).
        for sweep in 0..MAX_SWEEPS {
            let mut change = 0.0f64;
            for c in 0..self.cand.len() {
                let cd = self.cand[c];
                let j = cd.seg;
                let (m0, m1) = (
                    self.mass[self.surface[j].dof_z],
                    self.mass[self.surface[j + 1].dof_z],
                );
                let m_s = self.wheels[k].mass[cd.node];
                let gap = cd.gap
                    + dt2
                        * (cd.lambda / m_s
                            + (1.0 - cd.t) * self.fz[j] / m0
                            + cd.t * self.fz[j + 1] / m1);
                let new = (cd.lambda - gap / cd.w_n).max(0.0);
                let dl = new - cd.lambda;
                if dl != 0.0 {
                    self.fz[j] += (1.0 - cd.t) * dl;
                    self.fz[j + 1] += cd.t * dl;
                    self.cand[c].lambda = new;
                    change = change.max((dl * cd.w_n).abs());
                }
            }
            if change <= PENETRATION_TOLERANCE || sweep + 1 == MAX_SWEEPS {
                break;
            }
        }
        // Tangential: cancel the slip, capped at μλ.
        if self.mu > 0.0 {
            for sweep in 0..MAX_SWEEPS {
                let mut change = 0.0f64;
                for c in 0..self.cand.len() {
                    let cd = self.cand[c];
                    if cd.lambda <= 0.0 {
                        continue;
                    }
                    let j = cd.seg;
                    let (m0, m1) = (
                        self.mass[self.surface[j].dof_x],
                        self.mass[self.surface[j + 1].dof_x],
                    );
                    let m_s = self.wheels[k].mass[cd.node];
                    let slip = cd.slip
                        + dt2
                            * (cd.tau / m_s
                                + (1.0 - cd.t) * self.fx[j] / m0
                                + cd.t * self.fx[j + 1] / m1);
                    let w_t = dt2 * (1.0 / m_s + (1.0 - cd.t).powi(2) / m0 + cd.t * cd.t / m1);
                    let new = coulomb(cd.tau - slip / w_t, self.mu, cd.lambda);
                    let dt_ = new - cd.tau;
                    if dt_ != 0.0 {
                        self.fx[j] += (1.0 - cd.t) * dt_;
                        self.fx[j + 1] += cd.t * dt_;
                        self.cand[c].tau = new;
                        change = change.max((dt_ * w_t).abs());
                    }
                }
                if change <= PENETRATION_TOLERANCE || sweep + 1 == MAX_SWEEPS {
                    break;
                }
            }
        }
        // Apply: the wheel nodes get (τ, λ), the rail nodes −(fx, fz), as loads of step n.
        let dt = self.dt;
        let (mut first, mut last) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut moment = 0.0;
        for c in 0..self.cand.len() {
            let cd = self.cand[c];
            let w = &mut self.wheels[k];
            let m_s = w.mass[cd.node];
            let i = cd.node;
            w.vd[2 * i] += dt * cd.tau / m_s;
            w.d[2 * i] += dt2 * cd.tau / m_s;
            w.vd[2 * i + 1] += dt * cd.lambda / m_s;
            w.d[2 * i + 1] += dt2 * cd.lambda / m_s;
            if cd.lambda > 0.0 {
                let x = w.centre0[0] + w.xref[i][0] + w.d[2 * i];
                first = first.min(x);
                last = last.max(x);
                moment += cd.lambda * x;
                out.nodes += 1;
                out.normal += cd.lambda;
                out.tangential += cd.tau;
                if sticks(cd.tau, self.mu, cd.lambda) {
                    out.stick += 1;
                }
                out.peak_pressure = out
                    .peak_pressure
                    .max(cd.lambda / (w.tread_h * self.thickness));
            }
            // Friction: the slip left after the correction does work against τ.
            let j = cd.seg;
            let (m0, m1) = (
                self.mass[self.surface[j].dof_x],
                self.mass[self.surface[j + 1].dof_x],
            );
            let slip = cd.slip
                + dt2
                    * (cd.tau / m_s + (1.0 - cd.t) * self.fx[j] / m0 + cd.t * self.fx[j + 1] / m1);
            self.energy.friction -= cd.tau * slip;
            self.energy.contact -= cd.lambda * cd.gap_before;
        }
        for c in 0..self.cand.len() {
            let j = self.cand[c].seg;
            for jj in [j, j + 1] {
                let (fx, fz) = (self.fx[jj], self.fz[jj]);
                if fx != 0.0 || fz != 0.0 {
                    let sf = self.surface[jj];
                    let (mx, mz) = (self.mass[sf.dof_x], self.mass[sf.dof_z]);
                    self.v[sf.dof_x] -= dt * fx / mx;
                    self.s[sf.dof_x] -= dt2 * fx / mx;
                    self.v[sf.dof_z] -= dt * fz / mz;
                    self.s[sf.dof_z] -= dt2 * fz / mz;
                    self.fx[jj] = 0.0;
                    self.fz[jj] = 0.0;
                }
            }
        }
        // Penetration left after the correction.
        for c in 0..self.cand.len() {
            let cd = self.cand[c];
            let w = &self.wheels[k];
            let px = w.centre0[0] + w.xref[cd.node][0] + w.d[2 * cd.node];
            let pz = w.centre0[1] + w.xref[cd.node][1] + w.d[2 * cd.node + 1];
            let (s0, s1) = (self.surface_at(cd.seg), self.surface_at(cd.seg + 1));
            let gap = self.irregularity.node_gap(
                k,
                px,
                -w.theta * w.radius + (px - w.centre0[0] - w.a[0]),
                segment_gap(pz, s0[1], s1[1], cd.t),
            );
            out.penetration = out.penetration.max(-gap);
        }
        if out.nodes > 0 {
            out.length = last - first + self.wheels[k].tread_h;
            out.centroid = moment / out.normal;
        }
        self.wheels[k].contact = out;
        Ok(())
    }

    /// Contact of wheel `i` at the last step.
    pub fn contact_state(&self, i: usize) -> ContactState {
        self.wheels[i].contact
    }

    /// Static approach of wheel `i`'s axle [m]: its static vertical displacement is −approach.
    pub fn static_approach(&self, i: usize) -> f64 {
        self.wheels[i].static_approach
    }

    /// Builds the irregularity of `cfg`'s `[[excitation]]` for wheels starting at `starts` [m]
    /// (a point contact: the plane's nodes see the heights at their own place).
    pub fn set_excitation(
        &mut self,
        cfg: &crate::config::RunConfig,
        ctx: &ExcitationContext,
        starts: &[f64],
    ) -> Result<Vec<crate::contact::irregularity::RoughnessReport>, String> {
        let (surface, reports) = RailSurface::build(&cfg.excitation, ctx, starts, 0.0)?;
        self.irregularity = surface;
        Ok(reports)
    }

    /// The irregularity under wheel `i` at its centre [m] (at the arc in contact, −θR).
    pub fn irregularity_under(&self, i: usize) -> f64 {
        let w = &self.wheels[i];
        self.irregularity
            .point_height(i, self.axle_x(i), -w.theta * w.radius)
    }

    /// Rail running surface under x [m]: vertical displacement [m] and velocity v_{n−½} [m/s],
    /// linear between the surface nodes.
    pub fn rail_point(&self, x: f64) -> (f64, f64) {
        let ns = self.surface.len();
        let j = (((x - self.surface[0].x) / self.surface_h).floor().max(0.0) as usize).min(ns - 2);
        let (a, b) = (self.surface[j], self.surface[j + 1]);
        let t = ((x - a.x) / (b.x - a.x)).clamp(0.0, 1.0);
        let get = |v: &[f64], d: usize| if d == usize::MAX { 0.0 } else { v[d] };
        (
            (1.0 - t) * get(&self.s, a.dof_z) + t * get(&self.s, b.dof_z),
            (1.0 - t) * get(&self.v, a.dof_z) + t * get(&self.v, b.dof_z),
        )
    }

    /// Advances like [`advance`](Self::advance) and returns the energy terms of step n with
    /// the kinetic energy in the scheme's own discrete form `½ Σ m v_{n−½}·v_{n+½}` (for the
    /// undamped linear scheme `½ v_{n−½}ᵀ M v_{n+½} + ½ uₙᵀ K uₙ` is exactly conserved), the
    /// strain energy of uₙ, and the metered work and dissipation up to step n. Call it after
    /// [`forces`](Self::forces); it copies the velocities, so meter only some steps.
    pub fn advance_metered(&mut self) -> Energy {
        let mut e = self.energy;
        let v_before = self.v[..self.nt].to_vec();
        let vd_before: Vec<Vec<f64>> = self.wheels.iter().map(|w| w.vd.clone()).collect();
        let omega_before: Vec<f64> = self.wheels.iter().map(|w| w.omega).collect();
        let mut ks = vec![0.0; self.n];
        let zero = vec![0.0; self.n];
        self.table.force(&self.s, &zero, &mut ks);
        let mut u = 0.0;
        for i in 0..self.n {
            u += self.s[i] * ks[i];
        }
        for i in 0..self.nt {
            u += self.spring_k[i] * self.s[i] * self.s[i];
        }
        e.strain = 0.5 * u;
        self.advance();
        let mut kin = 0.0;
        for i in 0..self.nt {
            kin += self.mass[i] * v_before[i] * self.v[i];
        }
        for (w, vb) in self.wheels.iter().zip(&vd_before) {
            for &f in &w.free {
                let i = f as usize;
                kin += w.mass[i] * (vb[2 * i] * w.vd[2 * i] + vb[2 * i + 1] * w.vd[2 * i + 1]);
            }
        }
        e.kinetic = 0.5 * kin;
        if self.rolling == Rolling::Free {
            e.axles = self
                .wheels
                .iter()
                .zip(&omega_before)
                .map(|(w, &o)| 0.5 * w.inertia * o * w.omega)
                .sum();
        }
        e
    }

    /// Body-frame deformation of wheel `i`'s nodes at the last [`forces`] (x, z per node) [m].
    ///
    /// [`forces`]: Self::forces
    pub fn wheel_deformation(&self, i: usize) -> &[f64] {
        let w = &self.wheels[i];
        &self.s[w.off..w.off + 2 * w.xref.len()]
    }

    /// Angle of wheel `i` [rad] (counter-clockwise in the x–z plane; rolling along +x turns
    /// it negative) and its angular velocity ω_{n−½} [rad/s] (free rolling).
    pub fn wheel_angle(&self, i: usize) -> (f64, f64) {
        (self.wheels[i].theta, self.wheels[i].omega)
    }

    /// The track model.
    pub fn track(&self) -> &PlaneTrack {
        &self.track
    }

    /// The time step [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The stable limit 2/√λ_max of track and discs with the axle circles held [s].
    pub fn stable_dt(&self) -> f64 {
        self.stable_dt
    }

    /// Elements (track and wheels).
    pub fn elements(&self) -> usize {
        self.table.elements()
    }

    /// Distinct element matrices.
    pub fn distinct_elements(&self) -> usize {
        self.table.distinct()
    }

    /// The element table of track and wheels (for benchmarks of the element loop).
    pub fn element_table(&self) -> &ElementTable {
        &self.table
    }

    /// Elements of each kind of the element loop.
    pub fn element_kinds(&self) -> super::kernel::ElementKinds {
        self.table.kinds()
    }

    /// State entries (track free DOFs and wheel DOFs).
    pub fn dofs(&self) -> usize {
        self.n
    }

    /// Threads of the element loop.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Steps taken.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// Wheels.
    pub fn n_wheels(&self) -> usize {
        self.wheels.len()
    }

    /// Axle x-position [m] of wheel `i` at the last [`forces`].
    ///
    /// [`forces`]: Self::forces
    pub fn axle_x(&self, i: usize) -> f64 {
        self.wheels[i].centre0[0] + self.wheels[i].a[0]
    }
}
