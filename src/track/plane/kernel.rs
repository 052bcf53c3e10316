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
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;

use super::constraint::Reduction;
use super::element::{Integration, JacobianError, Matrix8};
use super::mesh::PlaneMesh;
use super::track::{Part, PlaneTrack, INTEGRATION};
use crate::platform::wait_for;

/// How one mesh DOF maps to the state vector.
#[derive(Debug, Clone, Copy)]
pub enum DofMap<'a> {
    /// State entry `i`.
    Free(usize),
    /// A weighted sum of state entries (a tied DOF); empty for a held DOF.
    Weights(&'a [(usize, f64)]),
}

/// An element whose eight DOFs are the (x, z) pairs at four state positions `at[a]`,
/// `at[a] + 1`: the structured parts of the track.
#[derive(Debug, Clone, Copy)]
struct Paired {
    kind: u32,
    at: [u32; 4],
}

/// An element gathered through tie weights: its entries `lo..hi` of [`ElementTable`]'s
/// `entries`, in the order of the element's DOFs.
#[derive(Debug, Clone, Copy)]
struct General {
    kind: u32,
    lo: u32,
    hi: u32,
}

/// One weight of a general element's gather: element DOF `a` takes `w` × state entry `i`.
#[derive(Debug, Clone, Copy)]
struct Tie {
    i: u32,
    a: u32,
    w: f64,
}

/// An element stored as a rotated copy of a canonical one: `f = Q K₀ Qᵀ u` with Q the
/// rotation by the element's angle (cos, sin) about the body's centre; DOFs paired as in
/// [`Paired`].
#[derive(Debug, Clone, Copy)]
struct Rotated {
    kind: u32,
    at: [u32; 4],
    cs: [f64; 2],
}

/// A half of the elements. With levels ([`ElementTable::with_levels`]) each kind's elements
/// are in ascending level, so that the elements of levels `0..=l` are a prefix of each list.
#[derive(Debug, Clone, Default)]
struct Half {
    /// `ends[l]`: the elements of levels `0..=l` of each kind (undamped, damped, rotated,
    /// general); one entry without levels.
    ends: Vec<[u32; 4]>,
    /// Paired elements without damping (they need no velocities).
    undamped: Vec<Paired>,
    /// Paired elements with stiffness-proportional damping.
    damped: Vec<Paired>,
    general: Vec<General>,
    rotated: Vec<Rotated>,
}

/// Elements of one or more meshes over one state vector.
#[derive(Debug, Clone)]
pub struct ElementTable {
    n: usize,
    /// Whether this CPU runs the AVX build of the loop (same operations, same bits).
    avx: bool,
    /// Whether this CPU runs the AVX-512 build of the paired loop (the same bits again).
    avx512: bool,
    /// Element matrices by columns: `kt[8 c + a] = K[a][c]`.
    kmats: Vec<Kmat>,
    beta: Vec<f64>,
    halves: [Half; 2],
    entries: Vec<Tie>,
    elements: usize,
    /// The elements in the builder's order with their split costs (for
    /// [`with_levels`](Self::with_levels)).
    order: Vec<(Pending, f64)>,
    /// Each element's level (in `order`), all 0 without levels.
    element_level: Vec<u8>,
}

/// How many elements each loop of [`ElementTable`] runs (for profiles).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ElementKinds {
    /// Paired elements without damping.
    pub undamped: usize,
    /// Paired elements with stiffness-proportional damping.
    pub damped: usize,
    /// Rotated copies of canonical elements (the wheel).
    pub rotated: usize,
    /// Elements gathered through tie weights.
    pub general: usize,
    /// Entries of the general elements' gathers (one per DOF and weight).
    pub tie_weights: usize,
}

/// One kind of loop of the element table ([`ElementTable::force_of`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementKind {
    /// Paired elements without damping.
    Undamped,
    /// Paired elements with stiffness-proportional damping.
    Damped,
    /// Rotated copies of canonical elements.
    Rotated,
    /// Elements gathered through tie weights.
    General,
}

impl ElementKind {
    /// Every kind, in the loops' order.
    pub const ALL: [ElementKind; 4] = [
        ElementKind::Undamped,
        ElementKind::Damped,
        ElementKind::Rotated,
        ElementKind::General,
    ];

    fn bit(self) -> u8 {
        1 << self as u8
    }
}

/// Every kind's bit.
const ALL_KINDS: u8 = 0b1111;

/// The cost of a damped paired element in undamped paired ones, for the split into halves
/// (an estimate: it reads the velocities too). The costs are constants, not measured at run
/// time, so that the halves, and with them the bits, are the same on every machine.
const COST_DAMPED: f64 = 1.5;
/// The cost of a rotated element, measured on `plane_single_21` with the AVX-512 loops:
/// 9.7 ns against 4.4 ns (`ElementTable::force_of`, single-threaded).
const COST_ROTATED: f64 = 2.2;
/// The cost of an element gathered through tie weights, measured likewise: 26.6 ns (10.9
/// weights per element).
const COST_GENERAL: f64 = 6.0;

/// An element waiting for the split into halves.
#[derive(Debug, Clone, Copy)]
enum Pending {
    Paired(Paired),
    General(General),
    Rotated(Rotated),
}

/// Collects the elements of several meshes, then splits them ([`ElementTableBuilder::finish`]).
#[derive(Default)]
pub struct ElementTableBuilder {
    table: HashMap<Vec<u64>, u32>,
    kmats: Vec<Kmat>,
    beta: Vec<f64>,
    pending: Vec<(Pending, f64)>,
    entries: Vec<Tie>,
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
                    self.kmats.push(by_columns(&m));
                    self.beta.push(b);
                    let i = (self.kmats.len() - 1) as u32;
                    self.table.insert(k, i);
                    i
                }
            };
            let el = &mesh.elements[e];
            let dof = |a: usize| 2 * el.nodes[a / 2] + a % 2;
            let maps: [DofMap<'a>; 8] = std::array::from_fn(|a| map(dof(a)));
            // Paired when each node's (x, z) are free and adjacent in the state.
            let paired: Option<[u32; 4]> = (0..4)
                .map(|a| match (maps[2 * a], maps[2 * a + 1]) {
                    (DofMap::Free(i), DofMap::Free(j)) if j == i + 1 => Some(i as u32),
                    _ => None,
                })
                .collect::<Option<Vec<u32>>>()
                .map(|v| v.try_into().expect("four nodes"));
            match paired {
                Some(at) => {
                    let cost = if b == 0.0 { 1.0 } else { COST_DAMPED };
                    self.pending
                        .push((Pending::Paired(Paired { kind, at }), cost));
                }
                None => {
                    let lo = self.entries.len() as u32;
                    for (a, m) in maps.iter().enumerate() {
                        let a = a as u32;
                        match *m {
                            DofMap::Free(i) => self.entries.push(Tie {
                                i: i as u32,
                                a,
                                w: 1.0,
                            }),
                            DofMap::Weights(w) => self
                                .entries
                                .extend(w.iter().map(|&(i, w)| Tie { i: i as u32, a, w })),
                        }
                    }
                    let hi = self.entries.len() as u32;
                    self.pending
                        .push((Pending::General(General { kind, lo, hi }), COST_GENERAL));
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
                    self.kmats.push(by_columns(&m));
                    self.beta.push(0.0);
                    let i = (self.kmats.len() - 1) as u32;
                    self.table.insert(k, i);
                    i
                }
            };
            let at: [u32; 4] = std::array::from_fn(|a| (offset + 2 * el.nodes[a]) as u32);
            self.pending.push((
                Pending::Rotated(Rotated {
                    kind,
                    at,
                    cs: [c, sn],
                }),
                COST_ROTATED,
            ));
        }
        Ok(())
    }

    /// The table over a state of `n` entries, split where the estimated work is half done.
    pub fn finish(self, n: usize) -> ElementTable {
        let levels = vec![0; self.pending.len()];
        split(n, self.kmats, self.beta, self.entries, self.pending, levels)
    }
}

/// The table of the elements `order` at levels `level` (one per element): each level's
/// elements split where the level's estimated work is half done, the levels in ascending
/// order within each kind's list. With every level 0 this is the split of the builder's
/// order.
fn split(
    n: usize,
    kmats: Vec<Kmat>,
    beta: Vec<f64>,
    entries: Vec<Tie>,
    order: Vec<(Pending, f64)>,
    element_level: Vec<u8>,
) -> ElementTable {
    let top = element_level.iter().copied().max().unwrap_or(0) as usize;
    let mut halves = [Half::default(), Half::default()];
    for l in 0..=top {
        let at_level = || {
            order
                .iter()
                .zip(&element_level)
                .filter(move |(_, &e)| e as usize == l)
                .map(|(p, _)| p)
        };
        let total: f64 = at_level().map(|(_, c)| c).sum();
        let mut acc = 0.0;
        for &(p, c) in at_level() {
            let h = usize::from(acc >= 0.5 * total);
            acc += c;
            match p {
                Pending::Paired(e) if beta[e.kind as usize] == 0.0 => halves[h].undamped.push(e),
                Pending::Paired(e) => halves[h].damped.push(e),
                Pending::General(g) => halves[h].general.push(g),
                Pending::Rotated(r) => halves[h].rotated.push(r),
            }
        }
        for h in &mut halves {
            let e = [
                h.undamped.len(),
                h.damped.len(),
                h.rotated.len(),
                h.general.len(),
            ];
            h.ends.push(e.map(|x| x as u32));
        }
    }
    // The element loop indexes without bounds checks: every index must be inside the state.
    let inside = |at: &[u32; 4]| at.iter().all(|&i| (i as usize) + 1 < n);
    for h in &halves {
        assert!(
            h.undamped.iter().chain(&h.damped).all(|e| inside(&e.at))
                && h.rotated.iter().all(|e| inside(&e.at))
                && entries.iter().all(|e| (e.i as usize) < n),
            "element DOF outside the state of {n} entries"
        );
    }
    ElementTable {
        n,
        avx: avx_available(),
        avx512: avx512_available(),
        kmats,
        beta,
        halves,
        entries,
        elements: order.len(),
        order,
        element_level,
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

    /// The state entries element `p` reads, each to `f` (a paired or rotated element's
    /// eight, a general element's tie entries).
    fn each_entry(&self, p: &Pending, mut f: impl FnMut(usize)) {
        match p {
            Pending::Paired(Paired { at, .. }) | Pending::Rotated(Rotated { at, .. }) => {
                for &a in at {
                    f(a as usize);
                    f(a as usize + 1);
                }
            }
            Pending::General(g) => {
                for e in &self.entries[g.lo as usize..g.hi as usize] {
                    f(e.i as usize);
                }
            }
        }
    }

    /// The table of a multi-rate step: each element at the lowest level of the state entries
    /// it reads (`entry_level`, one per state entry), so that an element is summed at least
    /// as often as each of its nodes steps, and its force scaled by 2ˡ, the length of its
    /// step in steps (its matrix stored scaled: a power of two scales every product and sum
    /// exactly). [`half_force_level`](Self::half_force_level) with level `l` then sums the
    /// elements of levels `0..=l` only: the impulses of the elements due at that step.
    pub fn with_levels(&self, entry_level: &[u8]) -> ElementTable {
        assert!(
            entry_level.len() == self.n,
            "{} entry levels",
            entry_level.len()
        );
        let element_level: Vec<u8> = self
            .order
            .iter()
            .map(|(p, _)| {
                let mut l = u8::MAX;
                self.each_entry(p, |i| l = l.min(entry_level[i]));
                l
            })
            .collect();
        let top = element_level.iter().copied().max().unwrap_or(0) as usize;
        let nk = self.kmats.len();
        let mut kmats = Vec::with_capacity(nk * (top + 1));
        let mut beta = Vec::with_capacity(nk * (top + 1));
        for l in 0..=top {
            let scale = (1u64 << l) as f64;
            kmats.extend(self.kmats.iter().map(|k| Kmat(k.0.map(|x| x * scale))));
            beta.extend_from_slice(&self.beta);
        }
        let order = self
            .order
            .iter()
            .zip(&element_level)
            .map(|(&(p, c), &l)| {
                let at = |kind: u32| kind + (l as usize * nk) as u32;
                let p = match p {
                    Pending::Paired(e) => Pending::Paired(Paired {
                        kind: at(e.kind),
                        ..e
                    }),
                    Pending::General(g) => Pending::General(General {
                        kind: at(g.kind),
                        ..g
                    }),
                    Pending::Rotated(r) => Pending::Rotated(Rotated {
                        kind: at(r.kind),
                        ..r
                    }),
                };
                (p, c)
            })
            .collect();
        split(
            self.n,
            kmats,
            beta,
            self.entries.clone(),
            order,
            element_level,
        )
    }

    /// Lowers `level` (one per state entry) until the entries of every element are at most
    /// one level apart: a graded multi-rate step, without jumps of several levels across an
    /// element.
    pub fn grade_levels(&self, level: &mut [u8]) {
        loop {
            let mut changed = false;
            for (p, _) in &self.order {
                let mut m = u8::MAX;
                self.each_entry(p, |i| m = m.min(level[i]));
                let cap = m.saturating_add(1);
                self.each_entry(p, |i| {
                    if level[i] > cap {
                        level[i] = cap;
                        changed = true;
                    }
                });
            }
            if !changed {
                return;
            }
        }
    }

    /// Levels of the table (1 without [`with_levels`](Self::with_levels)).
    pub fn levels(&self) -> usize {
        self.halves[0].ends.len()
    }

    /// Elements at each level.
    pub fn elements_by_level(&self) -> Vec<usize> {
        let mut c = vec![0; self.levels()];
        for &l in &self.element_level {
            c[l as usize] += 1;
        }
        c
    }

    /// For each state entry, the lowest level of the elements that read it (`u8::MAX` for an
    /// entry no element reads): an entry of a higher level than this is an interface entry
    /// of a multi-rate step, read between its own steps.
    pub fn lowest_reader_level(&self) -> Vec<u8> {
        let mut low = vec![u8::MAX; self.n];
        for ((p, _), &l) in self.order.iter().zip(&self.element_level) {
            self.each_entry(p, |i| low[i] = low[i].min(l));
        }
        low
    }

    /// Elements of each kind of loop, over both halves: paired undamped, paired damped,
    /// rotated (the wheel's) and general (gathered through tie weights), and the tie weights
    /// the general ones read.
    pub fn kinds(&self) -> ElementKinds {
        let mut k = ElementKinds::default();
        for h in &self.halves {
            k.undamped += h.undamped.len();
            k.damped += h.damped.len();
            k.rotated += h.rotated.len();
            k.general += h.general.len();
        }
        k.tie_weights = self.entries.len();
        k
    }

    /// Power dissipated by the elements' stiffness-proportional damping at velocities `v`,
    /// `Σₑ βₑ vₑᵀ Kₑ vₑ` [W] (single-threaded; only the damped elements are visited).
    pub fn damping_power(&self, v: &[f64]) -> f64 {
        assert!(v.len() == self.n, "velocity of {} entries", v.len());
        let mut p = 0.0;
        for half in &self.halves {
            for el in &half.damped {
                let kt = &self.kmats[el.kind as usize];
                let ve: [f64; 8] = std::array::from_fn(|d| v[el.at[d / 2] as usize + d % 2]);
                let f = apply(kt, &ve);
                p += self.beta[el.kind as usize] * dot8(&ve, &f);
            }
            for el in &half.general {
                let b = self.beta[el.kind as usize];
                if b == 0.0 {
                    continue;
                }
                let mut ve = [0.0; 8];
                for e in &self.entries[el.lo as usize..el.hi as usize] {
                    ve[e.a as usize] += e.w * v[e.i as usize];
                }
                let f = apply(&self.kmats[el.kind as usize], &ve);
                p += b * dot8(&ve, &f);
            }
        }
        p
    }

    /// `K (s + β v)` of both halves into `out` (zeroed first; single-threaded).
    pub fn force(&self, s: &[f64], v: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        for h in 0..2 {
            // SAFETY: `s` and `v` hold `n` values and nothing writes them during the call.
            unsafe { self.half_force(h, s.as_ptr(), v.as_ptr(), out) };
        }
    }

    /// `K (s + β v)` of the elements of one kind of loop only, into `out` (zeroed first;
    /// single-threaded): the per-kind costs of a profile.
    pub fn force_of(&self, kind: ElementKind, s: &[f64], v: &[f64], out: &mut [f64]) {
        assert!(s.len() == self.n && v.len() == self.n && out.len() == self.n);
        out.fill(0.0);
        for h in 0..2 {
            // SAFETY: `s`, `v` and `out` hold `n` values; single-threaded.
            unsafe {
                #[cfg(target_arch = "x86_64")]
                if self.avx {
                    self.half_force_avx(
                        h,
                        kind.bit(),
                        usize::MAX,
                        s.as_ptr(),
                        v.as_ptr(),
                        out.as_mut_ptr(),
                    );
                    continue;
                }
                self.half_force_any::<false>(
                    h,
                    kind.bit(),
                    usize::MAX,
                    s.as_ptr(),
                    v.as_ptr(),
                    out.as_mut_ptr(),
                );
            }
        }
    }

    /// Element forces of half `h` added into `out`.
    ///
    /// # Safety
    /// `s` and `v` must point at [`n`](Self::n) values that no thread writes during the call.
    pub unsafe fn half_force(&self, h: usize, s: *const f64, v: *const f64, out: &mut [f64]) {
        // SAFETY: the caller's promise.
        unsafe { self.half_force_level(h, usize::MAX, s, v, out) }
    }

    /// Element forces of the elements of levels `0..=level` of half `h` added into `out`
    /// (every element for a `level` at or above the top one).
    ///
    /// # Safety
    /// As for [`half_force`](Self::half_force).
    pub unsafe fn half_force_level(
        &self,
        h: usize,
        level: usize,
        s: *const f64,
        v: *const f64,
        out: &mut [f64],
    ) {
        assert!(out.len() == self.n, "force buffer of {} entries", out.len());
        let level = level.min(self.levels() - 1);
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: AVX is present (checked at build); the caller's promise on `s`, `v`.
            unsafe { self.half_force_avx(h, ALL_KINDS, level, s, v, out.as_mut_ptr()) };
            return;
        }
        // SAFETY: the caller's promise; `out` holds `n` entries.
        unsafe { self.half_force_any::<false>(h, ALL_KINDS, level, s, v, out.as_mut_ptr()) };
    }

    /// [`half_force`](Self::half_force) compiled for AVX. Floating-point operations are the
    /// same as in the portable build (no fused multiply-add), so results are the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn half_force_avx(
        &self,
        h: usize,
        kinds: u8,
        level: usize,
        s: *const f64,
        v: *const f64,
        out: *mut f64,
    ) {
        // SAFETY: as for `half_force_any`; AVX is enabled here.
        unsafe { self.half_force_any::<true>(h, kinds, level, s, v, out) }
    }

    /// The element loop of half `h`; `#[inline(always)]` so that each caller compiles it with
    /// its own target features.
    ///
    /// # Safety
    /// `s`, `v` and `out` must point at [`n`](Self::n) values; no thread writes `s`, `v` or
    /// reads or writes `out` during the call. With `AVX` the CPU must have AVX.
    #[inline(always)]
    unsafe fn half_force_any<const AVX: bool>(
        &self,
        h: usize,
        kinds: u8,
        level: usize,
        s: *const f64,
        v: *const f64,
        out: *mut f64,
    ) {
        let apply = |kt: &Kmat, u: &[f64; 8]| -> [f64; 8] {
            #[cfg(target_arch = "x86_64")]
            if AVX {
                // SAFETY: the caller's promise that AVX is present.
                return unsafe { apply_avx(kt, u) };
            }
            apply(kt, u)
        };
        let half = &self.halves[h];
        let ends = half.ends[level.min(half.ends.len() - 1)].map(|e| e as usize);
        let of = |k: ElementKind| kinds & k.bit() != 0;
        // Every index below was checked against `n` in `ElementTableBuilder::finish`.
        let ld = |p: *const f64, i: u32| unsafe { *p.add(i as usize) };
        let add = |i: u32, f: f64| unsafe { *out.add(i as usize) += f };
        let undamped: &[Paired] = if of(ElementKind::Undamped) {
            &half.undamped[..ends[0]]
        } else {
            &[]
        };
        let rotated: &[Rotated] = if of(ElementKind::Rotated) {
            &half.rotated[..ends[2]]
        } else {
            &[]
        };
        let damped: &[Paired] = if of(ElementKind::Damped) {
            &half.damped[..ends[1]]
        } else {
            &[]
        };
        let general: &[General] = if of(ElementKind::General) {
            &half.general[..ends[3]]
        } else {
            &[]
        };
        #[cfg(target_arch = "x86_64")]
        if AVX {
            // SAFETY: the caller's promises; the indices were checked in `finish`.
            unsafe {
                if self.avx512 {
                    paired_undamped_avx512(&self.kmats, undamped, s, out)
                } else {
                    paired_undamped_avx(&self.kmats, undamped, s, out)
                }
            };
        }
        #[cfg(target_arch = "x86_64")]
        let undamped: &[Paired] = if AVX { &[] } else { undamped };
        for el in undamped {
            let kt = &self.kmats[el.kind as usize];
            let ue: [f64; 8] = std::array::from_fn(|d| ld(s, el.at[d / 2] + (d % 2) as u32));
            let f = apply(kt, &ue);
            for a in 0..4 {
                add(el.at[a], f[2 * a]);
                add(el.at[a] + 1, f[2 * a + 1]);
            }
        }
        for el in damped {
            let kt = &self.kmats[el.kind as usize];
            let b = self.beta[el.kind as usize];
            let ue: [f64; 8] = std::array::from_fn(|d| {
                let i = el.at[d / 2] + (d % 2) as u32;
                ld(s, i) + b * ld(v, i)
            });
            let f = apply(kt, &ue);
            for a in 0..4 {
                add(el.at[a], f[2 * a]);
                add(el.at[a] + 1, f[2 * a + 1]);
            }
        }
        #[cfg(target_arch = "x86_64")]
        if AVX {
            // SAFETY: as above.
            unsafe { rotated_avx(&self.kmats, rotated, s, out) };
        }
        #[cfg(target_arch = "x86_64")]
        let rotated: &[Rotated] = if AVX { &[] } else { rotated };
        for el in rotated {
            let kt = &self.kmats[el.kind as usize];
            let [c, sn] = el.cs;
            let mut ue = [0.0; 8];
            for a in 0..4 {
                let (x, z) = (ld(s, el.at[a]), ld(s, el.at[a] + 1));
                ue[2 * a] = c * x + sn * z;
                ue[2 * a + 1] = -sn * x + c * z;
            }
            let f = apply(kt, &ue);
            for a in 0..4 {
                let (fx, fz) = (f[2 * a], f[2 * a + 1]);
                add(el.at[a], c * fx - sn * fz);
                add(el.at[a] + 1, sn * fx + c * fz);
            }
        }
        for el in general {
            let kt = &self.kmats[el.kind as usize];
            let b = self.beta[el.kind as usize];
            let ties = &self.entries[el.lo as usize..el.hi as usize];
            let mut ue = [0.0; 8];
            for e in ties {
                // `a < 8` by construction.
                ue[e.a as usize & 7] += e.w * (ld(s, e.i) + b * ld(v, e.i));
            }
            let f = apply(kt, &ue);
            for e in ties {
                add(e.i, e.w * f[e.a as usize & 7]);
            }
        }
    }
}

fn dot8(a: &[f64; 8], b: &[f64; 8]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// An 8×8 element matrix by columns (`[8 c + a] = K[a][c]`), one column per cache line.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Kmat([f64; 64]);

/// `K u` from the columns of K, each `f[a]` summed over c in order (the same sums as row by
/// row).
#[inline(always)]
fn apply(kt: &Kmat, u: &[f64; 8]) -> [f64; 8] {
    let mut f = [0.0; 8];
    for c in 0..8 {
        let col = &kt.0[8 * c..8 * c + 8];
        for a in 0..8 {
            f[a] += col[a] * u[c];
        }
    }
    f
}

/// [`apply`] on 256-bit vectors: per lane the same multiplications and additions in the same
/// order (no fused multiply-add), so the same bits.
///
/// # Safety
/// The CPU must have AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
unsafe fn apply_avx(kt: &Kmat, u: &[f64; 8]) -> [f64; 8] {
    use std::arch::x86_64::{
        _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd,
        _mm256_storeu_pd,
    };
    let p = kt.0.as_ptr();
    let mut f = [0.0; 8];
    // SAFETY: 64 values at `p`, 8 at `f`; AVX by the caller's promise.
    unsafe {
        let (mut lo, mut hi) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        for (c, &uc) in u.iter().enumerate() {
            let uc = _mm256_set1_pd(uc);
            lo = _mm256_add_pd(lo, _mm256_mul_pd(_mm256_loadu_pd(p.add(8 * c)), uc));
            hi = _mm256_add_pd(hi, _mm256_mul_pd(_mm256_loadu_pd(p.add(8 * c + 4)), uc));
        }
        _mm256_storeu_pd(f.as_mut_ptr(), lo);
        _mm256_storeu_pd(f.as_mut_ptr().add(4), hi);
    }
    f
}

/// The paired undamped elements' loop on 256-bit vectors: each column's multiplier
/// broadcast straight from the state, each node's (x, z) forces added as one 128-bit pair.
/// Per entry the same multiplications and additions in the same order as the portable loop
/// (each `f[a]` from zero over the columns in order, each node's pair added element by
/// element), so the same bits.
///
/// # Safety
/// The CPU must have AVX; `at[a] + 1 < n` for every element, with `s` and `out` pointing at
/// `n` values and `kind` inside `kmats`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn paired_undamped_avx(kmats: &[Kmat], els: &[Paired], s: *const f64, out: *mut f64) {
    use std::arch::x86_64::{
        _mm256_add_pd, _mm256_broadcast_sd, _mm256_castpd256_pd128, _mm256_extractf128_pd,
        _mm256_load_pd, _mm256_mul_pd, _mm256_setzero_pd, _mm_add_pd, _mm_loadu_pd, _mm_storeu_pd,
    };
    for el in els {
        // SAFETY: the caller's promises.
        unsafe {
            let p = kmats.get_unchecked(el.kind as usize).0.as_ptr();
            let (mut lo, mut hi) = (_mm256_setzero_pd(), _mm256_setzero_pd());
            for (a, &at) in el.at.iter().enumerate() {
                let u = s.add(at as usize);
                for k in 0..2 {
                    let c = 2 * a + k;
                    let uc = _mm256_broadcast_sd(&*u.add(k));
                    lo = _mm256_add_pd(lo, _mm256_mul_pd(_mm256_load_pd(p.add(8 * c)), uc));
                    hi = _mm256_add_pd(hi, _mm256_mul_pd(_mm256_load_pd(p.add(8 * c + 4)), uc));
                }
            }
            let f = [
                _mm256_castpd256_pd128(lo),
                _mm256_extractf128_pd::<1>(lo),
                _mm256_castpd256_pd128(hi),
                _mm256_extractf128_pd::<1>(hi),
            ];
            for (&at, f) in el.at.iter().zip(f) {
                let o = out.add(at as usize);
                _mm_storeu_pd(o, _mm_add_pd(_mm_loadu_pd(o), f));
            }
        }
    }
}

/// [`paired_undamped_avx`] on 512-bit vectors: the eight rows of a column in one vector, per
/// lane the same operations in the same order, so the same bits.
///
/// # Safety
/// As for [`paired_undamped_avx`], with AVX-512F for AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx")]
unsafe fn paired_undamped_avx512(kmats: &[Kmat], els: &[Paired], s: *const f64, out: *mut f64) {
    use std::arch::x86_64::{
        _mm256_castpd256_pd128, _mm256_extractf128_pd, _mm512_add_pd, _mm512_extractf64x4_pd,
        _mm512_load_pd, _mm512_mul_pd, _mm512_set1_pd, _mm512_setzero_pd, _mm_add_pd, _mm_loadu_pd,
        _mm_storeu_pd,
    };
    for el in els {
        // SAFETY: the caller's promises.
        unsafe {
            let p = kmats.get_unchecked(el.kind as usize).0.as_ptr();
            let mut f = _mm512_setzero_pd();
            for (a, &at) in el.at.iter().enumerate() {
                let u = s.add(at as usize);
                for k in 0..2 {
                    let uc = _mm512_set1_pd(*u.add(k));
                    f = _mm512_add_pd(f, _mm512_mul_pd(_mm512_load_pd(p.add(8 * (2 * a + k))), uc));
                }
            }
            let (lo, hi) = (
                _mm512_extractf64x4_pd::<0>(f),
                _mm512_extractf64x4_pd::<1>(f),
            );
            let f = [
                _mm256_castpd256_pd128(lo),
                _mm256_extractf128_pd::<1>(lo),
                _mm256_castpd256_pd128(hi),
                _mm256_extractf128_pd::<1>(hi),
            ];
            for (&at, f) in el.at.iter().zip(f) {
                let o = out.add(at as usize);
                _mm_storeu_pd(o, _mm_add_pd(_mm_loadu_pd(o), f));
            }
        }
    }
}

/// The rotated elements' loop on vectors: each node's pair turned into the canonical frame
/// and its forces turned back as 128-bit pairs, the product as in [`paired_undamped_avx`].
/// Per entry the same operations as the portable loop (`c x + s z` and `c z + (−s) x`, equal
/// to the portable `−s x + c z` since addition commutes), so the same bits.
///
/// # Safety
/// As for [`paired_undamped_avx`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn rotated_avx(kmats: &[Kmat], els: &[Rotated], s: *const f64, out: *mut f64) {
    use std::arch::x86_64::{
        _mm256_add_pd, _mm256_broadcast_sd, _mm256_castpd256_pd128, _mm256_extractf128_pd,
        _mm256_load_pd, _mm256_mul_pd, _mm256_setzero_pd, _mm_add_pd, _mm_loadu_pd, _mm_mul_pd,
        _mm_set1_pd, _mm_setr_pd, _mm_shuffle_pd, _mm_storeu_pd,
    };
    let mut ue = [0.0f64; 8];
    for el in els {
        // SAFETY: the caller's promises; `ue` holds 8 values.
        unsafe {
            let p = kmats.get_unchecked(el.kind as usize).0.as_ptr();
            let [c, sn] = el.cs;
            let cc = _mm_set1_pd(c);
            let to_canon = _mm_setr_pd(sn, -sn);
            for (a, &at) in el.at.iter().enumerate() {
                let xz = _mm_loadu_pd(s.add(at as usize));
                let zx = _mm_shuffle_pd::<0b01>(xz, xz);
                let r = _mm_add_pd(_mm_mul_pd(cc, xz), _mm_mul_pd(to_canon, zx));
                _mm_storeu_pd(ue.as_mut_ptr().add(2 * a), r);
            }
            let (mut lo, mut hi) = (_mm256_setzero_pd(), _mm256_setzero_pd());
            for (col, uc) in ue.iter().enumerate() {
                let uc = _mm256_broadcast_sd(uc);
                lo = _mm256_add_pd(lo, _mm256_mul_pd(_mm256_load_pd(p.add(8 * col)), uc));
                hi = _mm256_add_pd(hi, _mm256_mul_pd(_mm256_load_pd(p.add(8 * col + 4)), uc));
            }
            let f = [
                _mm256_castpd256_pd128(lo),
                _mm256_extractf128_pd::<1>(lo),
                _mm256_castpd256_pd128(hi),
                _mm256_extractf128_pd::<1>(hi),
            ];
            let back = _mm_setr_pd(-sn, sn);
            for (&at, f) in el.at.iter().zip(f) {
                let fs = _mm_shuffle_pd::<0b01>(f, f);
                let r = _mm_add_pd(_mm_mul_pd(cc, f), _mm_mul_pd(back, fs));
                let o = out.add(at as usize);
                _mm_storeu_pd(o, _mm_add_pd(_mm_loadu_pd(o), r));
            }
        }
    }
}

/// An 8×8 element matrix stored by columns.
fn by_columns(m: &Matrix8) -> Kmat {
    Kmat(std::array::from_fn(|i| m[(i % 8, i / 8)]))
}

/// Whether the AVX-512 build of the paired loop can run here.
fn avx512_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f") && avx_available()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether the AVX build of the element loop can run here.
fn avx_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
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
    clear: AtomicBool,
    /// The highest level of elements summed this round.
    level: AtomicUsize,
    /// The job of [`ForcePool::run`] for this round, if any (else the element forces).
    job: JobSlot,
}

/// A job run on both threads: `job(0)` on the caller, `job(1)` on the worker.
pub type Job<'a> = &'a (dyn Fn(usize) + Sync);

/// Holds the job of the current round. The caller writes it before publishing `go` and
/// clears it after `done`; the worker reads it between the two.
struct JobSlot(std::cell::UnsafeCell<Option<Job<'static>>>);

// SAFETY: accesses are ordered by the `go` / `done` handshake (see `ForcePool::run`).
unsafe impl Sync for JobSlot {}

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
            clear: AtomicBool::new(true),
            level: AtomicUsize::new(usize::MAX),
            job: JobSlot(std::cell::UnsafeCell::new(None)),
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
                    // SAFETY: written before `go`, cleared only after `done`.
                    if let Some(job) = unsafe { *sh.job.0.get() } {
                        job(1);
                        sh.done.store(step, Ordering::Release);
                        continue;
                    }
                    let n = sh.table.n();
                    let s = sh.s.load(Ordering::Acquire);
                    let v = sh.v.load(Ordering::Acquire);
                    // SAFETY: `force` published these pointers for this step and waits for
                    // `done` before it touches `out` or writes `s`, `v`.
                    let out = unsafe {
                        std::slice::from_raw_parts_mut(sh.out.load(Ordering::Acquire), n)
                    };
                    if sh.clear.load(Ordering::Acquire) {
                        out.fill(0.0);
                    }
                    let level = sh.level.load(Ordering::Acquire);
                    unsafe { sh.table.half_force_level(1, level, s, v, out) };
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
    /// could not be started) into `out1`; with `clear` the buffers are zeroed first, without
    /// it the caller promises they are zero already (it consumed them).
    pub fn force(&mut self, s: &[f64], v: &[f64], out0: &mut [f64], out1: &mut [f64], clear: bool) {
        self.force_level(s, v, out0, out1, clear, usize::MAX);
    }

    /// [`force`](Self::force) of the elements of levels `0..=level` only (of a table
    /// [`with_levels`](ElementTable::with_levels)).
    pub fn force_level(
        &mut self,
        s: &[f64],
        v: &[f64],
        out0: &mut [f64],
        out1: &mut [f64],
        clear: bool,
        level: usize,
    ) {
        let t = &self.shared.table;
        assert!(s.len() == t.n() && v.len() == t.n() && out0.len() == t.n() && out1.len() == t.n());
        if self.worker.is_none() {
            if clear {
                out0.fill(0.0);
                out1.fill(0.0);
            }
            // SAFETY: single-threaded.
            unsafe {
                t.half_force_level(0, level, s.as_ptr(), v.as_ptr(), out0);
                t.half_force_level(1, level, s.as_ptr(), v.as_ptr(), out1);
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
        self.shared.clear.store(clear, Ordering::Release);
        self.shared.level.store(level, Ordering::Release);
        self.step += 1;
        self.shared.go.store(self.step, Ordering::Release);
        if clear {
            out0.fill(0.0);
        }
        // SAFETY: `s`, `v` are borrowed shared for the whole call; the worker writes only
        // `out1`, which this thread does not touch until `done`.
        unsafe { t.half_force_level(0, level, s.as_ptr(), v.as_ptr(), out0) };
        wait_for(&self.shared.done, self.step);
    }
}

impl ForcePool {
    /// Runs `job(0)` here and `job(1)` on the worker (both here, in that order, without one)
    /// and returns when both are done.
    pub fn run(&mut self, job: Job<'_>) {
        if self.worker.is_none() {
            job(0);
            job(1);
            return;
        }
        // SAFETY: the worker reads the slot only between `go` and `done` of this round, and
        // the job outlives the round: it is cleared below before `job`'s borrow ends.
        unsafe {
            *self.shared.job.0.get() = Some(std::mem::transmute::<Job<'_>, Job<'static>>(job));
        }
        self.step += 1;
        self.shared.go.store(self.step, Ordering::Release);
        job(0);
        wait_for(&self.shared.done, self.step);
        // SAFETY: the worker is done with this round.
        unsafe { *self.shared.job.0.get() = None };
    }
}

/// A raw pointer to a buffer that the two threads of a [`Job`] write in disjoint ranges.
#[derive(Clone, Copy)]
pub struct SplitPtr(*mut f64);

// SAFETY: the jobs that share it touch disjoint ranges (each `range` call's promise).
unsafe impl Send for SplitPtr {}
unsafe impl Sync for SplitPtr {}

impl SplitPtr {
    /// The pointer of `buf`.
    pub fn new(buf: &mut [f64]) -> Self {
        Self(buf.as_mut_ptr())
    }

    /// The buffer's first entry, for jobs that write single entries of their own.
    pub fn ptr(&self) -> *mut f64 {
        self.0
    }

    /// Entries `lo..hi`.
    ///
    /// # Safety
    /// The buffer must hold at least `hi` entries and outlive the slice, and no other live
    /// slice may overlap `lo..hi`.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn range(&self, lo: usize, hi: usize) -> &mut [f64] {
        // SAFETY: the caller's promise.
        unsafe { std::slice::from_raw_parts_mut(self.0.add(lo), hi - lo) }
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
