//! Explicit central-difference solver specialised for the beam track (the scheme of
//! [`crate::integrate::central_difference`], rewritten): structure-of-arrays
//! state in displacement form, a fused vectorised rail kernel, and the rail split over worker
//! threads that live for the whole run.
//!
//! One step (state `u_n`, `u_{n−1}`, i.e. `v_{n−½} = (u_n − u_{n−1})/Δt`):
//! ```text
//!   main:    pads + sleepers (read u_n, v_{n−½}) → point loads → go ──┐
//!   workers:                                  rail range k ◄──────────┘ → done
//!   main:    rail range 0 → wait for all done → point loads as corrections → swap buffers
//! ```
//! `u_{n+1} = u_n + (1 − αΔt)(u_n − u_{n−1}) + Δt²·M⁻¹(f_ext − K u_n − C v_{n−½})`, the
//! velocity form `v_{n+½} = v_{n−½} + Δt·M⁻¹(…)`, `u_{n+1} = u_n + Δt·v_{n+½}` rewritten.
//! Every node's arithmetic is independent of the thread split: results are bit-identical for
//! any thread count.

use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, Ordering};
use std::sync::Arc;

use super::kernel::{rail_pass, RailRange, RailStep};
use super::BeamTrack;
use crate::integrate::SecondOrderSystem;
use crate::platform::wait_for;
use crate::track::RailPoint;

/// A zeroed `f64` buffer whose first element is 64-byte aligned (a cache line, one AVX-512
/// vector), so the kernel's eight-node blocks never straddle cache lines.
struct AlignedBuf {
    raw: Vec<f64>,
    off: usize,
    len: usize,
}

impl AlignedBuf {
    fn zeros(len: usize) -> Self {
        let raw = vec![0.0; len + 8];
        let misalign = (raw.as_ptr() as usize / std::mem::size_of::<f64>()) % 8;
        let off = (8 - misalign) % 8;
        Self { raw, off, len }
    }
}

impl std::ops::Deref for AlignedBuf {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.raw[self.off..self.off + self.len]
    }
}

impl std::ops::DerefMut for AlignedBuf {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.raw[self.off..self.off + self.len]
    }
}

/// Raw views of the state buffers handed to the workers. The buffers are allocated once and
/// never resized, so the pointers stay valid for the solver's lifetime.
#[derive(Clone, Copy)]
struct Buffers {
    w: [*mut f64; 2],
    t: [*mut f64; 2],
    zs: *mut f64,
    vs: *mut f64,
    n_nodes: usize,
}

/// Support parameters used by the pad/sleeper update.
#[derive(Clone, Copy)]
struct Support {
    kp: f64,
    cp: f64,
    kb: f64,
    cb: f64,
    dt: f64,
    dt_over_ms: f64,
    /// Gravity force on a sleeper [N].
    gravity: f64,
}

/// What one thread owns during a step: rail nodes `[a, b)`, the sleepers on them
/// `[s_lo, s_hi)`, and the point loads that land on them.
struct RangeJob {
    a: usize,
    b: usize,
    s_lo: usize,
    s_hi: usize,
    /// External point loads `(node, force [N])` for the coming step, written by the main
    /// thread between steps.
    loads: UnsafeCell<Vec<(usize, f64)>>,
    /// Pad forces on the rail of this range's sleepers for the current step.
    pads: UnsafeCell<Vec<f64>>,
}

/// Keeps a value on its own pair of cache lines, so that the flags the threads poll do not
/// share a line with data the other threads read (no false sharing).
#[repr(align(128))]
struct Padded<T>(T);

impl<T> std::ops::Deref for Padded<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

/// A job for the last worker to run before its range (see [`BeamExplicit::advance_with`]):
/// a thin pointer to the caller's `&mut dyn FnMut()`, null when there is none.
type JobPtr = AtomicPtr<&'static mut (dyn FnMut() + Send)>;

struct Shared {
    /// Set by the main thread to the number of the step to run.
    go: Padded<AtomicU64>,
    /// The step's job for the last worker; written by the main thread before `go` and after
    /// the step (its own line, like the flags: it changes every step).
    job: Padded<JobPtr>,
    stop: AtomicBool,
    /// Set by worker k to the number of the step it finished.
    done: Vec<Padded<AtomicU64>>,
    buffers: UnsafeCell<Buffers>,
    step: RailStep,
    support: Support,
    sleeper_nodes: Vec<usize>,
    /// Δt²/m of every deflection DOF.
    dt2m_w: Vec<f64>,
    jobs: Vec<RangeJob>,
}

// SAFETY: the buffers and the jobs are accessed under the go/done protocol: during a step,
// thread k writes only what job k owns (its nodes of the step n − 1 buffer, its sleepers, its
// job lists) and reads the step-n buffer, which nobody writes; between steps only the main
// thread touches them.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

impl Shared {
    /// One step of range `k`: pads and sleepers, the rail sweep, then the point loads as
    /// corrections Δt²/m·F (pads first, then external loads in the order they were added, so
    /// the result does not depend on the thread split).
    ///
    /// # Safety
    /// The caller is thread k of the go/done protocol, inside a step.
    unsafe fn run_range(&self, k: usize, step: u64) {
        let bf = *self.buffers.get();
        // Step `step` advances n = step − 1 to n + 1; the step-n buffer alternates.
        let cur = ((step - 1) & 1) as usize;
        let job = &self.jobs[k];
        let n = bf.n_nodes;
        let (a, b) = (job.a, job.b);
        let sp = self.support;
        let w_cur = std::slice::from_raw_parts(bf.w[cur], n);
        let pads = &mut *job.pads.get();
        pads.clear();
        for s in job.s_lo..job.s_hi {
            let i = self.sleeper_nodes[s];
            let zs = &mut *bf.zs.add(s);
            let vs = &mut *bf.vs.add(s);
            let vi = (w_cur[i] - *bf.w[1 - cur].add(i)) / sp.dt;
            let pad = sp.kp * (w_cur[i] - *zs) + sp.cp * (vi - *vs);
            pads.push(-pad);
            let f = sp.gravity + pad - sp.kb * *zs - sp.cb * *vs;
            *vs += sp.dt_over_ms * f;
            *zs += sp.dt * *vs;
        }
        let len = b - a;
        let range = RailRange {
            w_cur,
            t_cur: std::slice::from_raw_parts(bf.t[cur], n),
            a,
            w_prev: std::slice::from_raw_parts_mut(bf.w[1 - cur].add(a), len),
            t_prev: std::slice::from_raw_parts_mut(bf.t[1 - cur].add(a), len),
        };
        rail_pass(&self.step, range, n);
        let new = bf.w[1 - cur];
        for (j, s) in (job.s_lo..job.s_hi).enumerate() {
            let i = self.sleeper_nodes[s];
            *new.add(i) += self.dt2m_w[i] * pads[j];
        }
        let loads = &mut *job.loads.get();
        for &(i, f) in loads.iter() {
            *new.add(i) += self.dt2m_w[i] * f;
        }
        loads.clear();
    }
}

/// Explicit solver of the beam track.
pub struct BeamExplicit {
    track: BeamTrack,
    dt: f64,
    /// Rail deflections: `w[cur]` = step n, `w[1 − cur]` = step n − 1.
    w: [AlignedBuf; 2],
    /// Rail rotations, same roles.
    t: [AlignedBuf; 2],
    cur: usize,
    zs: Vec<f64>,
    vs: Vec<f64>,
    /// Node ranges `[start_k, start_{k+1})`; range 0 is the main thread's.
    bounds: Vec<usize>,
    shared: Arc<Shared>,
    workers: Vec<std::thread::JoinHandle<()>>,
    step: u64,
    /// CPU to pin the main thread to at its first step (taken, then `None`).
    main_cpu: Option<usize>,
}

/// Pins the calling thread to `cpu`; placement is an optimisation, so a refusal (e.g. a CPU
/// taken away by a cgroup since the plan was made) is reported, not fatal.
fn pin_or_warn(cpu: usize, who: &str) {
    if let Err(e) = crate::platform::pin_current_thread(cpu) {
        eprintln!("railvib: cannot pin the {who} thread to CPU {cpu} ({e}); it runs unpinned");
    }
}

pub use crate::platform::ThreadLayout;

impl BeamExplicit {
    /// A solver at rest (zero displacement) with time step `dt` [s], `threads` ≥ 1 rail
    /// ranges, and gravity `g` [m/s²] (0 for none).
    pub fn new(track: BeamTrack, dt: f64, threads: usize, g: f64) -> Self {
        Self::with_layout(track, dt, threads, g, ThreadLayout::default())
    }

    /// [`new`](Self::new) with the ranges laid out by `layout`. Results are bit-identical for
    /// every layout.
    pub fn with_layout(
        track: BeamTrack,
        dt: f64,
        threads: usize,
        g: f64,
        layout: ThreadLayout,
    ) -> Self {
        let n = track.n_nodes();
        let ns = track.n_sleepers();
        let mass = track.lumped_mass();
        let dt2m_w: Vec<f64> = mass[..n].iter().map(|m| dt * dt / m).collect();
        let step = RailStep {
            c: *track.coefficients(),
            decay: 1.0 - track.mass_damping() * dt,
            dt2m_interior: (dt * dt / mass[1], dt * dt / mass[n + 1]),
            dt2m_end: (dt * dt / mass[0], dt * dt / mass[n]),
            gravity_dd: -g * dt * dt,
        };
        let (kp, cp, ms, kb, cb) = track.support_parameters();
        let support = Support {
            kp,
            cp,
            kb,
            cb,
            dt,
            dt_over_ms: dt / ms,
            gravity: -ms * g,
        };
        let threads = threads.clamp(1, (n / 256).max(1));
        let bounds: Vec<usize> = match layout.main_share {
            Some(f) if threads > 1 => {
                let main = ((n as f64 * f.clamp(0.0, 1.0)) as usize).clamp(1, n - (threads - 1));
                let rest = n - main;
                std::iter::once(0)
                    .chain((0..threads).map(|k| main + k * rest / (threads - 1)))
                    .collect()
            }
            _ => (0..=threads).map(|k| k * n / threads).collect(),
        };
        let sleeper_nodes = track.sleeper_nodes().to_vec();
        let jobs = (0..threads)
            .map(|k| {
                let (a, b) = (bounds[k], bounds[k + 1]);
                RangeJob {
                    a,
                    b,
                    s_lo: sleeper_nodes.partition_point(|&i| i < a),
                    s_hi: sleeper_nodes.partition_point(|&i| i < b),
                    loads: UnsafeCell::new(Vec::with_capacity(64 * crate::config::MAX_WHEELS)),
                    pads: UnsafeCell::new(Vec::with_capacity(ns)),
                }
            })
            .collect();
        let mut s = Self {
            dt,
            w: [AlignedBuf::zeros(n), AlignedBuf::zeros(n)],
            t: [AlignedBuf::zeros(n), AlignedBuf::zeros(n)],
            cur: 0,
            zs: vec![0.0; ns],
            vs: vec![0.0; ns],
            shared: Arc::new(Shared {
                go: Padded(AtomicU64::new(0)),
                job: Padded(AtomicPtr::new(std::ptr::null_mut())),
                stop: AtomicBool::new(false),
                done: (0..threads).map(|_| Padded(AtomicU64::new(0))).collect(),
                buffers: UnsafeCell::new(Buffers {
                    w: [std::ptr::null_mut(); 2],
                    t: [std::ptr::null_mut(); 2],
                    zs: std::ptr::null_mut(),
                    vs: std::ptr::null_mut(),
                    n_nodes: n,
                }),
                step,
                support,
                sleeper_nodes,
                dt2m_w,
                jobs,
            }),
            bounds,
            workers: Vec::new(),
            step: 0,
            main_cpu: layout.cpus.map(|c| c.0),
            track,
        };
        s.publish_buffers();
        s.spawn_workers(layout);
        s
    }

    fn publish_buffers(&mut self) {
        let bf = Buffers {
            w: [self.w[0].as_mut_ptr(), self.w[1].as_mut_ptr()],
            t: [self.t[0].as_mut_ptr(), self.t[1].as_mut_ptr()],
            zs: self.zs.as_mut_ptr(),
            vs: self.vs.as_mut_ptr(),
            n_nodes: self.track.n_nodes(),
        };
        // SAFETY: no worker runs yet.
        unsafe { *self.shared.buffers.get() = bf };
    }

    fn spawn_workers(&mut self, layout: ThreadLayout) {
        let last = self.bounds.len() - 2;
        for k in 1..self.bounds.len() - 1 {
            let shared = Arc::clone(&self.shared);
            let handle = std::thread::Builder::new()
                .name(format!("railvib-rail-{k}"))
                .spawn(move || {
                    if let Some((_, cpu)) = layout.cpus {
                        pin_or_warn(cpu, "rail worker");
                    }
                    let mut step = 0u64;
                    loop {
                        step += 1;
                        wait_for(&shared.go, step);
                        if shared.stop.load(Ordering::Acquire) {
                            return;
                        }
                        if k == last {
                            let job = shared.job.load(Ordering::Acquire);
                            if !job.is_null() {
                                // SAFETY: `advance_with` stored a pointer to a live
                                // `&mut dyn FnMut` before `go` and keeps it alive (and
                                // untouched) until this worker's `done` of this step.
                                unsafe { (*job)() };
                            }
                        }
                        // SAFETY: this is thread k inside step `step`.
                        unsafe { shared.run_range(k, step) };
                        shared.done[k].store(step, Ordering::Release);
                        if layout.yield_after_range {
                            std::thread::yield_now();
                        }
                    }
                })
                .expect("cannot spawn a rail worker thread");
            self.workers.push(handle);
        }
    }

    /// The track model.
    pub fn track(&self) -> &BeamTrack {
        &self.track
    }

    /// Time step Δt [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Number of rail ranges (threads) in use.
    pub fn threads(&self) -> usize {
        self.bounds.len() - 1
    }

    /// Instruction set of the rail kernel.
    pub fn kernel_isa(&self) -> &'static str {
        super::kernel::kernel_isa()
    }

    /// Sets displacements `u` (model DOF layout) and half-step velocities `v = v_{n−½}`.
    pub fn set_state(&mut self, u: &[f64], v: &[f64]) {
        let n = self.track.n_nodes();
        let (c, p) = (self.cur, 1 - self.cur);
        for i in 0..n {
            self.w[c][i] = u[i];
            self.t[c][i] = u[n + i];
            self.w[p][i] = u[i] - self.dt * v[i];
            self.t[p][i] = u[n + i] - self.dt * v[n + i];
        }
        self.zs.copy_from_slice(&u[2 * n..]);
        self.vs.copy_from_slice(&v[2 * n..]);
    }

    /// Writes displacements `u_n` and velocities `v_{n−½}` in the model DOF layout.
    pub fn state_into(&self, u: &mut [f64], v: &mut [f64]) {
        let n = self.track.n_nodes();
        let (c, p) = (self.cur, 1 - self.cur);
        for i in 0..n {
            u[i] = self.w[c][i];
            u[n + i] = self.t[c][i];
            v[i] = (self.w[c][i] - self.w[p][i]) / self.dt;
            v[n + i] = (self.t[c][i] - self.t[p][i]) / self.dt;
        }
        u[2 * n..].copy_from_slice(&self.zs);
        v[2 * n..].copy_from_slice(&self.vs);
    }

    /// Deflection velocity v_{n−½} of rail node `i` [m/s].
    #[inline]
    fn node_velocity(&self, i: usize) -> f64 {
        (self.w[self.cur][i] - self.w[1 - self.cur][i]) / self.dt
    }

    /// Rail deflection at step n and velocity at n−½ at `x` [m].
    #[inline]
    pub fn rail_point(&self, x: f64) -> RailPoint {
        let (e, xi) = self.track.locate(x);
        self.rail_point_weighted(&[(e, 1.0 - xi), (e + 1, xi)])
    }

    /// Rail deflection at step n and velocity at n−½ seen through contact weights (see
    /// [`BeamTrack::contact_weights_into`]).
    #[inline]
    pub fn rail_point_weighted(&self, weights: &[(usize, f64)]) -> RailPoint {
        let w = &self.w[self.cur];
        let mut p = RailPoint::default();
        for &(i, c) in weights {
            p.z += c * w[i];
            p.vz += c * self.node_velocity(i);
        }
        p
    }

    /// Adds a vertical load [N] (positive up) distributed with contact weights, for the coming
    /// step.
    #[inline]
    pub fn add_weighted_load(&mut self, weights: &[(usize, f64)], load: f64) {
        for &(i, c) in weights {
            let k = self.owner(i);
            // SAFETY: between steps the main thread owns every job (workers wait for `go`).
            unsafe { (*self.shared.jobs[k].loads.get()).push((i, c * load)) };
        }
    }

    /// Rail deflections at step n [m], one per node.
    pub fn deflection(&self) -> &[f64] {
        &self.w[self.cur]
    }

    /// Sleeper displacements at step n [m].
    pub fn sleeper_displacement(&self) -> &[f64] {
        &self.zs
    }

    /// The range that owns rail node `i`.
    #[inline]
    fn owner(&self, i: usize) -> usize {
        self.bounds.partition_point(|&s| s <= i) - 1
    }

    /// Adds a vertical load [N] (positive up) at `x` for the coming step, distributed with the
    /// element shape functions.
    #[inline]
    pub fn add_vertical_load(&mut self, x: f64, load: f64) {
        let (e, xi) = self.track.locate(x);
        self.add_weighted_load(&[(e, 1.0 - xi), (e + 1, xi)], load);
    }

    /// Advances the track by one step with the loads added since the last step.
    pub fn advance(&mut self) {
        self.begin_advance();
        self.finish_advance();
    }

    /// Starts the step: the worker threads begin their ranges. The caller may do other work
    /// (that does not touch this solver) before [`finish_advance`](Self::finish_advance).
    /// Loads must be added before this call.
    pub fn begin_advance(&mut self) {
        if let Some(cpu) = self.main_cpu.take() {
            pin_or_warn(cpu, "track main");
        }
        let shared = &*self.shared;
        debug_assert_eq!(self.cur as u64, self.step & 1);
        shared.go.store(self.step + 1, Ordering::Release);
    }

    /// Runs the main thread's range and waits for the workers: the step is complete.
    pub fn finish_advance(&mut self) {
        let step = self.step + 1;
        let shared = &*self.shared;
        debug_assert_eq!(
            shared.go.load(Ordering::Relaxed),
            step,
            "begin_advance first"
        );
        // SAFETY: the main thread is thread 0 inside step `step`.
        unsafe { shared.run_range(0, step) };
        self.wait_workers(step);
        self.cur = 1 - self.cur;
        self.step = step;
    }

    /// Waits until every worker has finished step `step`.
    fn wait_workers(&self, step: u64) {
        for k in 1..self.bounds.len() - 1 {
            wait_for(&self.shared.done[k], step);
        }
    }

    /// One whole step, like [`advance`](Self::advance), with `job` run once at its start on
    /// the last worker thread, before that thread's range (on the calling thread before its
    /// range when there are no workers). The caller's own range overlaps the job: the track
    /// node sends the interface force this way, so that the send costs the main thread
    /// nothing and, under shared-core placement, happens on the CPU of the vehicle that
    /// reads it. The loads of the step must have been added before.
    pub fn advance_with(&mut self, job: &mut (dyn FnMut() + Send)) {
        if self.bounds.len() == 2 {
            job();
            self.advance();
            return;
        }
        let mut job: &mut (dyn FnMut() + Send) = job;
        // SAFETY: only the lifetime is erased. The pointer lives in `shared.job` from here
        // until `Finish` below has seen every worker's `done` of this step (also when the
        // main range unwinds), and the last worker dereferences it only inside this step.
        let ptr: *mut &'static mut (dyn FnMut() + Send) =
            (&mut job as *mut &mut (dyn FnMut() + Send)).cast();
        self.shared.job.store(ptr, Ordering::Release);
        /// Waits for the workers and withdraws the job, whatever happens to the main range.
        struct Finish<'a>(&'a BeamExplicit);
        impl Drop for Finish<'_> {
            fn drop(&mut self) {
                let s = self.0;
                s.wait_workers(s.step + 1);
                s.shared.job.store(std::ptr::null_mut(), Ordering::Release);
            }
        }
        self.begin_advance();
        let step = self.step + 1;
        {
            let f = Finish(self);
            // SAFETY: the main thread is thread 0 inside step `step`.
            unsafe { f.0.shared.run_range(0, step) };
        }
        self.cur = 1 - self.cur;
        self.step = step;
    }

    /// Kinetic energy ½·v·M·v with the half-step velocities v_{n−½} [J].
    pub fn kinetic_energy(&self) -> f64 {
        let n = self.track.n_nodes();
        let m = self.track.lumped_mass();
        let (c, p) = (self.cur, 1 - self.cur);
        let mut e = 0.0;
        for i in 0..n {
            let vw = (self.w[c][i] - self.w[p][i]) / self.dt;
            let vt = (self.t[c][i] - self.t[p][i]) / self.dt;
            e += m[i] * vw * vw + m[n + i] * vt * vt;
        }
        for k in 0..self.zs.len() {
            e += m[2 * n + k] * self.vs[k] * self.vs[k];
        }
        0.5 * e
    }
}

impl Drop for BeamExplicit {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        self.shared.go.store(u64::MAX, Ordering::Release);
        for h in self.workers.drain(..) {
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::TrackConfig;
    use crate::integrate::central_difference::{CentralDifference, ExplicitState};

    fn track(bays: usize, h: f64) -> BeamTrack {
        let mut cfg = TrackConfig::default();
        cfg.support.bays = bays;
        cfg.mesh.element_size = h;
        BeamTrack::new(&cfg).unwrap()
    }

    fn initial(n: usize) -> (Vec<f64>, Vec<f64>) {
        let u: Vec<f64> = (0..n).map(|i| 1e-4 * ((i as f64) * 0.013).sin()).collect();
        let v: Vec<f64> = (0..n).map(|i| 1e-3 * ((i as f64) * 0.029).cos()).collect();
        (u, v)
    }

    #[test]
    fn fused_kernel_agrees_with_the_generic_central_difference() {
        let tr = track(6, 0.00875);
        let n = tr.ndofs();
        let dt = 0.9 * 2.0 / tr.max_eigenvalue_bound().sqrt();
        let (u0, v0) = initial(n);
        let mut fast = BeamExplicit::new(tr.clone(), dt, 2, 0.0);
        fast.set_state(&u0, &v0);
        let cd = CentralDifference { dt };
        let mut st = ExplicitState {
            u: u0.clone(),
            v: v0.clone(),
        };
        let mut ws = cd.workspace(&tr);
        let x = 2.0 * 0.7 + 0.123;
        let mut f = vec![0.0; n];
        for _ in 0..2000 {
            fast.add_vertical_load(x, -1000.0);
            fast.advance();
            f.fill(0.0);
            crate::track::TrackModel::scatter_vertical_load_into(&tr, x, -1000.0, &mut f);
            cd.step(&tr, &mut st, &f, &mut ws);
        }
        let mut u = vec![0.0; n];
        let mut v = vec![0.0; n];
        fast.state_into(&mut u, &mut v);
        let su = st.u.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let sv = st.v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        for i in 0..n {
            assert!((u[i] - st.u[i]).abs() <= 1e-9 * su, "u[{i}]");
            assert!((v[i] - st.v[i]).abs() <= 1e-9 * sv, "v[{i}]");
        }
    }

    #[test]
    fn thread_count_does_not_change_a_single_bit() {
        let tr = track(6, 0.004375);
        let n = tr.ndofs();
        let dt = 0.9 * 2.0 / tr.max_eigenvalue_bound().sqrt();
        let (u0, v0) = initial(n);
        let mut out = Vec::new();
        let cpus = crate::platform::allowed_cpus();
        let pinned = ThreadLayout {
            main_share: Some(0.8),
            cpus: Some((cpus[0], *cpus.last().unwrap())),
            yield_after_range: true,
        };
        let uneven = ThreadLayout {
            main_share: Some(0.65),
            ..ThreadLayout::default()
        };
        for (threads, layout) in [
            (1, ThreadLayout::default()),
            (2, ThreadLayout::default()),
            (3, ThreadLayout::default()),
            (2, pinned),
            (3, uneven),
        ] {
            let mut s = BeamExplicit::with_layout(tr.clone(), dt, threads, 9.81, layout);
            assert_eq!(s.threads(), threads);
            if let Some(f) = layout.main_share {
                let main = s.bounds[1] as f64 / tr.n_nodes() as f64;
                assert!((main - f).abs() < 0.01, "main range {main} for {f}");
            }
            for with_job in [false, true] {
                s.set_state(&u0, &v0);
                let main_thread = std::thread::current().id();
                let mut jobs = 0u32;
                let mut off_main = 0u32;
                for k in 0..3000 {
                    s.add_vertical_load(1.0 + 1e-4 * k as f64, -5.0e4);
                    if with_job {
                        s.advance_with(&mut || {
                            jobs += 1;
                            off_main += u32::from(std::thread::current().id() != main_thread);
                        });
                    } else {
                        s.advance();
                    }
                }
                if with_job {
                    // Once per step, on the last worker whenever there is one.
                    assert_eq!(jobs, 3000);
                    assert_eq!(off_main, if threads > 1 { 3000 } else { 0 });
                }
                let mut u = vec![0.0; n];
                let mut v = vec![0.0; n];
                s.state_into(&mut u, &mut v);
                out.push((u, v));
            }
        }
        for k in 1..out.len() {
            assert!(out[k]
                .0
                .iter()
                .zip(&out[0].0)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
            assert!(out[k]
                .1
                .iter()
                .zip(&out[0].1)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
        }
    }
}
