//! The element loop of the explicit plane solvers: `f = K (s + β v)` element by element over
//! one state vector, with every element's 8×8 stiffness taken from a table of distinct
//! matrices.
//!
//! Most elements repeat one of a few hundred shapes (structured parts, templates repeated
//! along x, the wheel's rings), so each element stores an index into the table, which stays in
//! cache. Elements whose DOFs all map one-to-one to state entries (the large majority) gather
//! and scatter directly; the others (tied elements: pads, the ends of the middle part) through
//! their tie weights. The elements are split into two fixed halves of about equal work, each
//! summed into its own force buffer, so results are bit-identical with one or two threads.
//!
//! [`ForcePool`] keeps one worker thread for the second half alive for a whole run, so that a
//! solver that must stop after every step (the lockstep coupling) does not spawn threads per
//! step.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, Ordering};
use std::sync::Arc;

use super::constraint::Reduction;
use super::mesh::PlaneMesh;
use super::q4::{Integration, JacobianError};
use super::track::{Part, PlaneTrack, INTEGRATION};
use crate::integrate::wait_for;

/// How one mesh DOF maps to the state vector.
#[derive(Debug, Clone, Copy)]
pub enum DofMap<'a> {
    /// State entry `i`.
    Free(usize),
    /// A weighted sum of state entries (a tied DOF); empty for a held DOF.
    Weights(&'a [(usize, f64)]),
}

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

/// An element stored as a rotated copy of a canonical one: `f = Q K₀ Qᵀ u` with Q the
/// rotation by the element's angle (cos, sin) about the body's centre.
#[derive(Debug, Clone, Copy)]
struct Rotated {
    kind: u32,
    dofs: [u32; 8],
    cs: [f64; 2],
}

/// A half of the elements.
#[derive(Debug, Clone, Default)]
struct Half {
    simple: Vec<Simple>,
    general: Vec<General>,
    rotated: Vec<Rotated>,
}

/// Elements of one or more meshes over one state vector.
#[derive(Debug, Clone)]
pub struct ElementTable {
    n: usize,
    kmats: Vec<[f64; 64]>,
    beta: Vec<f64>,
    halves: [Half; 2],
    entries: Vec<(u32, f64)>,
    elements: usize,
}

/// An element waiting for the split into halves.
enum Pending {
    Simple(Simple),
    General(General),
    Rotated(Rotated),
}

/// Collects the elements of several meshes, then splits them ([`ElementTableBuilder::finish`]).
#[derive(Default)]
pub struct ElementTableBuilder {
    table: HashMap<Vec<u64>, u32>,
    kmats: Vec<[f64; 64]>,
    beta: Vec<f64>,
    pending: Vec<(Pending, f64)>,
    entries: Vec<(u32, f64)>,
}

fn key(mesh: &PlaneMesh, e: usize, beta: f64) -> Vec<u64> {
    let el = &mesh.elements[e];
    shape_key(
        &std::array::from_fn(|i| mesh.nodes[el.nodes[i]]),
        el.thickness,
        el.material,
        beta,
    )
}

fn shape_key(nodes: &[[f64; 2]; 4], thickness: f64, material: usize, beta: f64) -> Vec<u64> {
    let p0 = nodes[0];
    let mut k = Vec::with_capacity(12);
    for p in nodes {
        for c in 0..2 {
            // Relative coordinates to 1e-12 m: equal shapes share one matrix.
            k.push(((p[c] - p0[c]) * 1e12).round() as i64 as u64);
        }
    }
    k.push(thickness.to_bits());
    k.push(material as u64);
    k.push(beta.to_bits());
    k
}

impl ElementTableBuilder {
    /// Adds every element of `mesh`, with stiffness-proportional damping `beta(e)` [s] and the
    /// state map `map(mesh DOF)`.
    pub fn add_mesh<'a>(
        &mut self,
        mesh: &PlaneMesh,
        integration: Integration,
        beta: impl Fn(usize) -> f64,
        map: impl Fn(usize) -> DofMap<'a>,
    ) -> Result<(), JacobianError> {
        for e in 0..mesh.elements.len() {
            let b = beta(e);
            let k = key(mesh, e, b);
            let kind = match self.table.get(&k) {
                Some(&i) => i,
                None => {
                    let m = mesh.element(e).stiffness(integration)?;
                    let mut a = [0.0; 64];
                    for i in 0..8 {
                        for j in 0..8 {
                            a[8 * i + j] = m[(i, j)];
                        }
                    }
                    self.kmats.push(a);
                    self.beta.push(b);
                    let i = (self.kmats.len() - 1) as u32;
                    self.table.insert(k, i);
                    i
                }
            };
            let el = &mesh.elements[e];
            let dof = |a: usize| 2 * el.nodes[a / 2] + a % 2;
            let maps: [DofMap<'a>; 8] = std::array::from_fn(|a| map(dof(a)));
            let direct: Option<[u32; 8]> = maps
                .iter()
                .map(|m| match m {
                    DofMap::Free(i) => Some(*i as u32),
                    DofMap::Weights(_) => None,
                })
                .collect::<Option<Vec<u32>>>()
                .map(|v| v.try_into().expect("eight DOFs"));
            // An element gathered through tie weights costs about three plain ones, a damped
            // one one and a half.
            match direct {
                Some(dofs) => {
                    let cost = if b == 0.0 { 1.0 } else { 1.5 };
                    self.pending
                        .push((Pending::Simple(Simple { kind, dofs }), cost));
                }
                None => {
                    let mut ranges = [(0u32, 0u32); 8];
                    for (a, rg) in ranges.iter_mut().enumerate() {
                        let s = self.entries.len() as u32;
                        match maps[a] {
                            DofMap::Free(i) => self.entries.push((i as u32, 1.0)),
                            DofMap::Weights(w) => {
                                self.entries.extend(w.iter().map(|&(i, w)| (i as u32, w)))
                            }
                        }
                        *rg = (s, self.entries.len() as u32);
                    }
                    self.pending
                        .push((Pending::General(General { kind, ranges }), 3.0));
                }
            }
        }
        Ok(())
    }

    /// Adds every element of the plane track, over its free DOFs (tied DOFs through their
    /// weights), with the pads' stiffness-proportional damping.
    pub fn add_plane_track(
        &mut self,
        track: &PlaneTrack,
        red: &Reduction,
    ) -> Result<(), JacobianError> {
        self.add_mesh(
            &track.mesh,
            INTEGRATION,
            |e| {
                if track.parts[e] == Part::Pad {
                    track.pad_beta
                } else {
                    0.0
                }
            },
            |d| match red.free_index(d) {
                Some(i) => DofMap::Free(i),
                None => DofMap::Weights(red.weights(d)),
            },
        )
    }

    /// Adds every element of the undamped `mesh` of a body with rotational symmetry about
    /// `centre` (the wheel), each DOF at state entry `offset + mesh DOF`. Each element is
    /// stored as its canonical shape (turned back by the angle of its first node about
    /// `centre`) and that angle, so that the rotated copies of one shape share a matrix: the
    /// wheel's 21 607 elements need a few hundred instead of one each.
    pub fn add_rotational_mesh(
        &mut self,
        mesh: &PlaneMesh,
        integration: Integration,
        centre: [f64; 2],
        offset: usize,
    ) -> Result<(), JacobianError> {
        for e in 0..mesh.elements.len() {
            let el = &mesh.elements[e];
            let p0 = mesh.nodes[el.nodes[0]];
            let phi = (p0[1] - centre[1]).atan2(p0[0] - centre[0]);
            let (sn, c) = phi.sin_cos();
            let canon: [[f64; 2]; 4] = std::array::from_fn(|i| {
                let p = mesh.nodes[el.nodes[i]];
                let (x, z) = (p[0] - centre[0], p[1] - centre[1]);
                [c * x + sn * z, -sn * x + c * z]
            });
            let k = shape_key(&canon, el.thickness, el.material, 0.0);
            let kind = match self.table.get(&k) {
                Some(&i) => i,
                None => {
                    let mut q = mesh.element(e);
                    q.nodes = canon;
                    let m = q.stiffness(integration)?;
                    let mut a = [0.0; 64];
                    for i in 0..8 {
                        for j in 0..8 {
                            a[8 * i + j] = m[(i, j)];
                        }
                    }
                    self.kmats.push(a);
                    self.beta.push(0.0);
                    let i = (self.kmats.len() - 1) as u32;
                    self.table.insert(k, i);
                    i
                }
            };
            let dofs: [u32; 8] =
                std::array::from_fn(|a| (offset + 2 * el.nodes[a / 2] + a % 2) as u32);
            self.pending.push((
                Pending::Rotated(Rotated {
                    kind,
                    dofs,
                    cs: [c, sn],
                }),
                1.2,
            ));
        }
        Ok(())
    }

    /// The table over a state of `n` entries, split where the estimated work is half done.
    pub fn finish(self, n: usize) -> ElementTable {
        let total: f64 = self.pending.iter().map(|(_, c)| c).sum();
        let mut halves = [Half::default(), Half::default()];
        let mut acc = 0.0;
        let elements = self.pending.len();
        for (p, c) in self.pending {
            let h = usize::from(acc >= 0.5 * total);
            acc += c;
            match p {
                Pending::Simple(s) => halves[h].simple.push(s),
                Pending::General(g) => halves[h].general.push(g),
                Pending::Rotated(r) => halves[h].rotated.push(r),
            }
        }
        ElementTable {
            n,
            kmats: self.kmats,
            beta: self.beta,
            halves,
            entries: self.entries,
            elements,
        }
    }
}

impl ElementTable {
    /// State entries.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Elements.
    pub fn elements(&self) -> usize {
        self.elements
    }

    /// Distinct element matrices.
    pub fn distinct(&self) -> usize {
        self.kmats.len()
    }

    /// `K (s + β v)` of both halves into `out` (zeroed first; single-threaded).
    pub fn force(&self, s: &[f64], v: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        for h in 0..2 {
            // SAFETY: `s` and `v` hold `n` values and nothing writes them during the call.
            unsafe { self.half_force(h, s.as_ptr(), v.as_ptr(), out) };
        }
    }

    /// Element forces of half `h` added into `out`.
    ///
    /// # Safety
    /// `s` and `v` must point at [`n`](Self::n) values that no thread writes during the call.
    pub unsafe fn half_force(&self, h: usize, s: *const f64, v: *const f64, out: &mut [f64]) {
        // SAFETY: the caller's promise.
        let (s, v) = unsafe {
            (
                std::slice::from_raw_parts(s, self.n),
                std::slice::from_raw_parts(v, self.n),
            )
        };
        let half = &self.halves[h];
        for el in &half.simple {
            let k = &self.kmats[el.kind as usize];
            let b = self.beta[el.kind as usize];
            let mut ue = [0.0; 8];
            if b == 0.0 {
                // Undamped elements (all but the pads) need no velocities: half the loads.
                for a in 0..8 {
                    ue[a] = s[el.dofs[a] as usize];
                }
            } else {
                for a in 0..8 {
                    let d = el.dofs[a] as usize;
                    ue[a] = s[d] + b * v[d];
                }
            }
            for a in 0..8 {
                let row = &k[8 * a..8 * a + 8];
                let mut f = 0.0;
                for c in 0..8 {
                    f += row[c] * ue[c];
                }
                out[el.dofs[a] as usize] += f;
            }
        }
        for el in &half.rotated {
            let k = &self.kmats[el.kind as usize];
            let [c, sn] = el.cs;
            let mut ue = [0.0; 8];
            for a in 0..4 {
                let (x, z) = (s[el.dofs[2 * a] as usize], s[el.dofs[2 * a + 1] as usize]);
                ue[2 * a] = c * x + sn * z;
                ue[2 * a + 1] = -sn * x + c * z;
            }
            for a in 0..4 {
                let (r0, r1) = (&k[16 * a..16 * a + 8], &k[16 * a + 8..16 * a + 16]);
                let (mut fx, mut fz) = (0.0, 0.0);
                for j in 0..8 {
                    fx += r0[j] * ue[j];
                    fz += r1[j] * ue[j];
                }
                out[el.dofs[2 * a] as usize] += c * fx - sn * fz;
                out[el.dofs[2 * a + 1] as usize] += sn * fx + c * fz;
            }
        }
        for el in &half.general {
            let k = &self.kmats[el.kind as usize];
            let b = self.beta[el.kind as usize];
            let mut ue = [0.0; 8];
            for a in 0..8 {
                let (lo, hi) = el.ranges[a];
                for &(i, w) in &self.entries[lo as usize..hi as usize] {
                    ue[a] += w * (s[i as usize] + b * v[i as usize]);
                }
            }
            for a in 0..8 {
                let row = &k[8 * a..8 * a + 8];
                let mut fa = 0.0;
                for c in 0..8 {
                    fa += row[c] * ue[c];
                }
                let (lo, hi) = el.ranges[a];
                for &(i, w) in &self.entries[lo as usize..hi as usize] {
                    out[i as usize] += w * fa;
                }
            }
        }
    }
}

struct PoolShared {
    table: Arc<ElementTable>,
    go: AtomicU64,
    done: AtomicU64,
    stop: AtomicBool,
    s: AtomicPtr<f64>,
    v: AtomicPtr<f64>,
    out: AtomicPtr<f64>,
}

/// A worker thread that sums the second half of an [`ElementTable`] while the caller sums
/// the first; alive until dropped.
pub struct ForcePool {
    shared: Arc<PoolShared>,
    step: u64,
    worker: Option<std::thread::JoinHandle<()>>,
}

impl ForcePool {
    /// A pool for `table`, with its worker thread if `threads` is 2 or more (with one thread
    /// both halves are summed by the caller, into the same two buffers: the same bits).
    pub fn new(table: Arc<ElementTable>, threads: usize) -> Self {
        let shared = Arc::new(PoolShared {
            table,
            go: AtomicU64::new(0),
            done: AtomicU64::new(0),
            stop: AtomicBool::new(false),
            s: AtomicPtr::new(std::ptr::null_mut()),
            v: AtomicPtr::new(std::ptr::null_mut()),
            out: AtomicPtr::new(std::ptr::null_mut()),
        });
        let sh = Arc::clone(&shared);
        if threads < 2 {
            return Self {
                shared,
                step: 0,
                worker: None,
            };
        }
        let worker = std::thread::Builder::new()
            .name("railvib-plane-elements".into())
            .spawn(move || {
                let mut step = 0u64;
                loop {
                    step += 1;
                    wait_for(&sh.go, step);
                    if sh.stop.load(Ordering::Acquire) {
                        return;
                    }
                    let n = sh.table.n();
                    let s = sh.s.load(Ordering::Acquire);
                    let v = sh.v.load(Ordering::Acquire);
                    // SAFETY: `force` published these pointers for this step and waits for
                    // `done` before it touches `out` or writes `s`, `v`.
                    let out = unsafe {
                        std::slice::from_raw_parts_mut(sh.out.load(Ordering::Acquire), n)
                    };
                    out.iter_mut().for_each(|o| *o = 0.0);
                    unsafe { sh.table.half_force(1, s, v, out) };
                    sh.done.store(step, Ordering::Release);
                }
            })
            .ok();
        Self {
            shared,
            step: 0,
            worker,
        }
    }

    /// `K (s + β v)`: the first half into `out0`, the second (on the worker, or here if it
    /// could not be started) into `out1`.
    pub fn force(&mut self, s: &[f64], v: &[f64], out0: &mut [f64], out1: &mut [f64]) {
        let t = &self.shared.table;
        assert!(s.len() == t.n() && v.len() == t.n() && out0.len() == t.n() && out1.len() == t.n());
        if self.worker.is_none() {
            out0.iter_mut().for_each(|o| *o = 0.0);
            out1.iter_mut().for_each(|o| *o = 0.0);
            // SAFETY: single-threaded.
            unsafe {
                t.half_force(0, s.as_ptr(), v.as_ptr(), out0);
                t.half_force(1, s.as_ptr(), v.as_ptr(), out1);
            }
            return;
        }
        self.shared
            .s
            .store(s.as_ptr() as *mut f64, Ordering::Release);
        self.shared
            .v
            .store(v.as_ptr() as *mut f64, Ordering::Release);
        self.shared.out.store(out1.as_mut_ptr(), Ordering::Release);
        self.step += 1;
        self.shared.go.store(self.step, Ordering::Release);
        out0.iter_mut().for_each(|o| *o = 0.0);
        // SAFETY: `s`, `v` are borrowed shared for the whole call; the worker writes only
        // `out1`, which this thread does not touch until `done`.
        unsafe { t.half_force(0, s.as_ptr(), v.as_ptr(), out0) };
        wait_for(&self.shared.done, self.step);
    }
}

impl Drop for ForcePool {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        self.shared.go.store(u64::MAX, Ordering::Release);
        if let Some(h) = self.worker.take() {
            let _ = h.join();
        }
    }
}
