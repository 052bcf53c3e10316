//! The stationary-load beam track (`contact.load = "stationary"`): the comparison model of the
//! study's §2 and Fig. 5, after Wu and Thompson, as an exact time-domain equivalent.
//!
//! In Wu and Thompson's model the contact force does not move along the rail: the track's
//! point receptance is computed at n equally spaced positions within one sleeper span, taken to
//! the time domain, and the wheel, on its Hertz spring, sees the rail response of a force at
//! its current position in the span. Here that is done without the frequency-domain detour:
//!
//! ```text
//!   n copies of the beam track (the same config), copy k loaded by the whole contact force F
//!   at the FIXED rail point x_k = x_s + s_k,  s_k = k·d/n on its nearest node
//!   (k = 0 … n−1, x_s the start sleeper, d spacing)
//!
//!   wheel at x(t):  s = (x − x_s) mod d,  s_k ≤ s < s_{k+1},  β = (s − s_k)/(s_{k+1} − s_k)
//!                   z_rail = (1 − β)·w_k(x_k) + β·w_{k+1}(x_{k+1})   (copy n ≡ copy 0, s_n = d)
//!                   δ = z_rail − z_wheel (+ irregularity at x),  F = C_H δ^{3/2}
//!                   F → every copy at its own x_k; all copies step together
//! ```
//!
//! Copy k's rail displacement at x_k is the convolution of its point Green's function g_k with
//! the force history, so the interpolated displacement is the force history convolved with the
//! Green's function interpolated at the wheel's place: "receptances at n positions in a span,
//! interpolated", for the same finite track as the moving model.
//!
//! # Assumptions (where the study's text does not pin the model down)
//!
//! - **Periodicity.** The track is taken as periodic from span to span: the wheel at
//!   x_s + m·d + s sees the copies' response at x_s + s, and between x_{n−1} and x_s + d the
//!   interpolation uses copy 0 in the place of a copy at x_s + d. On the finite 69-bay track
//!   with the wheel in its central part the spans differ only by the distance to the rail
//!   ends (tens of metres away); the moving model has those differences, this one not.
//! - **Load points on rail nodes.** x_k is k·d/n rounded to the nearest rail node (exact
//!   where n divides the elements of a span, e.g. n = 4, 8, 16, 32 on the default 160; within
//!   h/2 otherwise), and the interpolation uses the points where they are. The FE rail's point
//!   flexibility is not smooth within an element (a load between two nodes is carried by
//!   both: the moving load's mesh-passing ripple at V/h comes from that). Points at different
//!   places in their elements would each see a different local flexibility, a pattern that
//!   repeats every few points and excites the wheel at V over its length: with k·d/n taken
//!   exactly, n = 12 on the default mesh puts the points at thirds of elements in a pattern
//!   of 0.175 m, a 120 Hz line at 21 m/s on the 4th sleeper-passing harmonic (measured: that
//!   harmonic of the contact force 25 % low against the moving load, and n = 24, 48 with
//!   their own lines at 240, 480 Hz). On nodes, every copy sees the mesh alike.
//! - **Linear interpolation** between the two copies that bracket the wheel, of the
//!   displacement and with the same weights of the velocity (and so of the acceleration): the
//!   rail motion under the wheel is that of the rail material at the load point, as in the
//!   moving model (no dβ/dt term). The interpolated displacement is continuous in x but its
//!   slope jumps at each x_k, so at speed the wheel gets a small kick at every load point, at
//!   the frequency n·V/d: an artefact of the interpolation that shrinks as n grows.
//! - **The rail acceleration under the wheel** (`rail_acceleration` in the outputs) is that
//!   of the rail at the fixed load points, interpolated with the wheel's weights: copy k's
//!   point under its own, never-moving load (Wu and Thompson's quantity). The moving load
//!   reports the acceleration of the rail material at the moving contact, which adds the
//!   convective term V²·∂²G/∂ξ²·F (G the influence of a load at ξ); on the Timoshenko rail
//!   the slope jump F/(κGA) under the load makes that term's mean ≈ V²·F/(κGA·h) over an
//!   element h (41 m/s² at 21 m/s and 4.375 mm, 200 m/s² at 0.875 mm), the bulk of the
//!   moving load's rms, at the mesh-passing frequency and above. Below 200 Hz the two agree
//!   in rms within 4 % (beam_single_21), with different sleeper-passing harmonics (the
//!   moving load's 30 Hz line is larger, the stationary load's 90–270 Hz lines are).
//! - **The whole force on every copy.** Each copy carries the full contact force at its own
//!   point (not a share): each is the track's response to the force at one position. The
//!   interpolation is in the response, not in the load.
//! - **The start sleeper x_s.** The wheel's start position when it is over a sleeper (within
//!   1e-9 m; the default start is), so that copy 0 is loaded exactly where the moving model's
//!   static start puts the wheel; otherwise the last sleeper behind the start, and the start
//!   is inside the span [x_s, x_s + d).
//! - **Static start.** Each copy is in static equilibrium under gravity (if configured) and
//!   the static wheel load at its own x_k; the wheel's static position follows from the
//!   interpolated rail displacement at the start position. Over a sleeper that is copy 0's,
//!   exactly the moving model's static start.
//! - **Contact patch** (`contact.patch_length` > 0): each copy's load and read-out use the
//!   patch weights about its x_k. **Irregularities** (`[[excitation]]`): the height under the
//!   wheel at its travel position x, as in the moving model (the surfaces do not depend on how
//!   the track is loaded). Both are supported.
//! - **One wheel.** Two wheels would each need their own copies at points that follow them;
//!   the config refuses the stationary load with two wheels (`contact.load`), and the track
//!   refuses them at the handshake.
//! - **No energy audit.** The interpolated read-out is not the work-conjugate of the loads
//!   (every copy carries F, the wheel sees a mean), so the copies have no energy the coupled
//!   system conserves; [`TimeTrack::energy`] is `None`.
//! - **The rail profile** ([`TimeTrack::rail_z`], for the telemetry's rail view): the
//!   deflection of the two copies that bracket the wheel, each moved along the rail so that
//!   its load point is under the wheel, interpolated with the wheel's weights: the field of
//!   "a force at the wheel's place" in the same approximation, equal under the wheel to the
//!   rail displacement the wheel sees, and moving with it (the sleepers' marks in it move by
//!   up to d/n about their places).
//!
//! # Cost and threads
//!
//! n times the moving model's stepping (and n static solves at the start). Each copy is a
//! single-threaded [`BeamExplicit`]; the copies are split into contiguous groups, one per
//! thread (`integration.threads`, at most n), each group stepped whole by its thread under a
//! go/done protocol. A copy's arithmetic does not depend on the thread that steps it, so the
//! results are bit-identical for every thread count. The stepping and the contact allocate
//! nothing.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use super::explicit::{BeamExplicit, ThreadLayout};
use super::time_track::CONTACT_LOAD_MARGIN;
use super::BeamTrack;
use crate::config::RunConfig;
use crate::contact::{Hertz, Surface};
use crate::integrate::SecondOrderSystem;
use crate::platform::wait_for;
use crate::track::time::{ContactSample, TimeTrack, TrackInterface, WheelContact, WheelStart};
use crate::track::{RailPoint, TrackError, TrackFigures};

/// A start within this distance of a sleeper [m] is over it (x_s = the start).
const OVER_SLEEPER: f64 = 1e-9;

/// Keeps a flag on its own pair of cache lines (no false sharing between the threads).
#[repr(align(128))]
struct Padded<T>(T);

/// The copies one thread steps, and that thread's done flag.
struct Group {
    copies: Mutex<Vec<BeamExplicit>>,
    /// The number of the last step this group finished (worker groups).
    done: Padded<AtomicU64>,
}

impl Group {
    /// The group's copies. The go/done protocol keeps the lock uncontended: the main thread
    /// takes a worker's group only between steps.
    fn lock(&self) -> MutexGuard<'_, Vec<BeamExplicit>> {
        self.copies.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The step signal of the worker threads.
struct Control {
    /// Set by the main thread to the number of the step to run.
    go: Padded<AtomicU64>,
    stop: AtomicBool,
}

/// The n copies split into groups, group 0 stepped by the calling thread, each other group by
/// a worker thread that lives as long as the pool.
struct CopyPool {
    control: Arc<Control>,
    groups: Vec<Arc<Group>>,
    /// Group g holds copies `first[g] .. first[g + 1]`.
    first: Vec<usize>,
    workers: Vec<std::thread::JoinHandle<()>>,
    step: u64,
    /// CPU to pin the main thread to at its first step (taken, then `None`).
    main_cpu: Option<usize>,
}

/// Pins the calling thread to `cpu`; a refusal is reported, not fatal (as for the moving load).
fn pin_or_warn(cpu: usize, who: &str) {
    if let Err(e) = crate::platform::pin_current_thread(cpu) {
        eprintln!("railvib: cannot pin the {who} thread to CPU {cpu} ({e}); it runs unpinned");
    }
}

impl CopyPool {
    /// The copies split into `threads` contiguous groups (at most one per copy): evenly, or
    /// with `layout.main_share` of them on the calling thread.
    fn new(copies: Vec<BeamExplicit>, threads: usize, layout: ThreadLayout) -> Self {
        let n = copies.len();
        let threads = threads.clamp(1, n.max(1));
        let first: Vec<usize> = match layout.main_share {
            Some(f) if threads > 1 => {
                let main =
                    ((n as f64 * f.clamp(0.0, 1.0)).round() as usize).clamp(1, n - (threads - 1));
                let rest = n - main;
                std::iter::once(0)
                    .chain((0..threads).map(|g| main + g * rest / (threads - 1)))
                    .collect()
            }
            _ => (0..=threads).map(|g| g * n / threads).collect(),
        };
        let mut copies = copies.into_iter();
        let groups: Vec<Arc<Group>> = (0..threads)
            .map(|g| {
                Arc::new(Group {
                    copies: Mutex::new(copies.by_ref().take(first[g + 1] - first[g]).collect()),
                    done: Padded(AtomicU64::new(0)),
                })
            })
            .collect();
        let control = Arc::new(Control {
            go: Padded(AtomicU64::new(0)),
            stop: AtomicBool::new(false),
        });
        let workers = (1..threads)
            .map(|g| {
                let group = Arc::clone(&groups[g]);
                let control = Arc::clone(&control);
                std::thread::Builder::new()
                    .name(format!("railvib-copies-{g}"))
                    .spawn(move || {
                        if let Some((_, cpu)) = layout.cpus {
                            pin_or_warn(cpu, "track copies worker");
                        }
                        let mut step = 0u64;
                        loop {
                            step += 1;
                            wait_for(&control.go.0, step);
                            if control.stop.load(Ordering::Acquire) {
                                return;
                            }
                            for copy in group.lock().iter_mut() {
                                copy.advance();
                            }
                            group.done.0.store(step, Ordering::Release);
                            if layout.yield_after_range {
                                std::thread::yield_now();
                            }
                        }
                    })
                    .expect("cannot spawn a track copies worker thread")
            })
            .collect();
        Self {
            control,
            groups,
            first,
            workers,
            step: 0,
            main_cpu: layout.cpus.map(|c| c.0),
        }
    }

    /// Threads in use.
    fn threads(&self) -> usize {
        self.groups.len()
    }

    /// The group of copy `k` and the copy's index in it.
    #[inline]
    fn place(&self, k: usize) -> (usize, usize) {
        let g = self.first.partition_point(|&f| f <= k) - 1;
        (g, k - self.first[g])
    }

    /// `f` of copy `k` (between steps).
    #[inline]
    fn with_copy<R>(&self, k: usize, f: impl FnOnce(&BeamExplicit) -> R) -> R {
        let (g, i) = self.place(k);
        f(&self.groups[g].lock()[i])
    }

    /// `f(k, copy k)` for every copy in order (between steps).
    #[inline]
    fn for_each_mut(&self, mut f: impl FnMut(usize, &mut BeamExplicit)) {
        for (g, group) in self.groups.iter().enumerate() {
            for (i, copy) in group.lock().iter_mut().enumerate() {
                f(self.first[g] + i, copy);
            }
        }
    }

    /// Starts the step: the workers begin their groups.
    fn begin_advance(&mut self) {
        if let Some(cpu) = self.main_cpu.take() {
            pin_or_warn(cpu, "track main");
        }
        self.control.go.0.store(self.step + 1, Ordering::Release);
    }

    /// Steps group 0 on the calling thread and waits for the workers.
    fn finish_advance(&mut self) {
        let step = self.step + 1;
        for copy in self.groups[0].lock().iter_mut() {
            copy.advance();
        }
        for group in &self.groups[1..] {
            wait_for(&group.done.0, step);
        }
        self.step = step;
    }
}

impl Drop for CopyPool {
    fn drop(&mut self) {
        self.control.stop.store(true, Ordering::Release);
        self.control.go.0.store(u64::MAX, Ordering::Release);
        for h in self.workers.drain(..) {
            let _ = h.join();
        }
    }
}

/// Where the wheel is in the span: the copies `k` and `k1` that bracket it and the weight
/// `beta` of `k1` (`1 − beta` of `k`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Bracket {
    k: usize,
    k1: usize,
    beta: f64,
}

/// The beam track under a stationary load: n copies, each loaded at its fixed point of one
/// sleeper span (see the [module docs](self)).
pub struct StationaryTimeTrack {
    /// The model until [`TimeTrack::start`] copies it into the solvers.
    track: Option<BeamTrack>,
    pool: Option<CopyPool>,
    /// Number of load points (copies) n.
    n: usize,
    layout: ThreadLayout,
    threads: usize,
    gravity: f64,
    hertz: Hertz,
    surface: Surface,
    excitation: Vec<crate::config::excitation::Excitation>,
    excitation_context: crate::config::excitation::ExcitationContext,
    /// Contact patch length [m] (0: point contact).
    patch: f64,
    element_size: f64,
    sleeper_spacing: f64,
    /// x_s [m], the sleeper the load points start from (after the start).
    origin: f64,
    /// s_k = x_k − x_s [m], one per copy, increasing from 0, on rail nodes (after the start).
    offsets: Vec<f64>,
    /// x_k [m], one per copy (after the start).
    points: Vec<f64>,
    /// Contact weights of each copy at its x_k (after the start).
    weights: Vec<Vec<(usize, f64)>>,
    /// The copies that bracket the wheel at the current step.
    bracket: Bracket,
    /// The wheel's position at the current step [m].
    x: f64,
    /// One copy's DOFs and kernel, for the figures.
    copy_dofs: usize,
}

impl StationaryTimeTrack {
    /// The stationary-load beam track of a validated configuration.
    pub fn new(cfg: &RunConfig) -> Result<Self, TrackError> {
        let n = cfg.contact.stationary_points;
        Ok(Self {
            track: Some(BeamTrack::from_run_config(cfg)?),
            pool: None,
            n,
            layout: ThreadLayout::default(),
            threads: cfg.integration.threads,
            gravity: cfg.gravity(),
            hertz: Hertz {
                constant: cfg.contact.hertz_constant,
            },
            surface: Surface::smooth(),
            excitation: cfg.excitation.clone(),
            excitation_context: cfg.excitation_context(),
            patch: cfg.contact.patch_length,
            element_size: cfg.track.mesh.element_size,
            sleeper_spacing: cfg.track.support.sleeper_spacing,
            origin: f64::NAN,
            offsets: Vec::with_capacity(n),
            points: Vec::with_capacity(n),
            weights: Vec::with_capacity(n),
            bracket: Bracket::default(),
            x: f64::NAN,
            copy_dofs: 0,
        })
    }

    /// Number of load points (copies) n.
    pub fn n_points(&self) -> usize {
        self.n
    }

    /// The sleeper x_s the load points start from [m] (NaN before the start).
    pub fn origin(&self) -> f64 {
        self.origin
    }

    /// The load points x_k [m], one per copy (empty before the start).
    pub fn load_points(&self) -> &[f64] {
        &self.points
    }

    /// Rail displacement [m] and velocity [m/s] of copy `k` at its load point x_k, seen through
    /// its contact weights (after the start).
    pub fn copy_rail_point(&self, k: usize) -> Option<RailPoint> {
        let pool = self.pool.as_ref()?;
        Some(pool.with_copy(k, |c| c.rail_point_weighted(&self.weights[k])))
    }

    /// Threads stepping the copies (after the start).
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(0, CopyPool::threads)
    }

    /// The copies bracketing the wheel at `x` [m] and the interpolation weight.
    #[inline]
    fn bracket_at(&self, x: f64) -> Bracket {
        let n = self.n;
        let d = self.sleeper_spacing;
        let s = (x - self.origin).rem_euclid(d);
        let k = self.offsets.partition_point(|&o| o <= s).clamp(1, n) - 1;
        let (lo, hi) = (
            self.offsets[k],
            self.offsets.get(k + 1).copied().unwrap_or(d),
        );
        Bracket {
            k,
            k1: (k + 1) % n,
            beta: ((s - lo) / (hi - lo)).clamp(0.0, 1.0),
        }
    }

    /// s_k [m] for `n` load points in a span of `per_span` elements of length `h`: k·d/n
    /// rounded to the nearest node (halves up), distinct for n ≤ `per_span`.
    fn node_offsets(n: usize, per_span: usize, h: f64) -> Vec<f64> {
        (0..n)
            .map(|k| ((2 * k * per_span + n) / (2 * n)) as f64 * h)
            .collect()
    }

    /// Rail point under the wheel with bracket `b`: the two copies at their load points,
    /// interpolated.
    #[inline]
    fn interpolated(&self, pool: &CopyPool, b: Bracket) -> RailPoint {
        let p = pool.with_copy(b.k, |c| c.rail_point_weighted(&self.weights[b.k]));
        let q = pool.with_copy(b.k1, |c| c.rail_point_weighted(&self.weights[b.k1]));
        RailPoint {
            z: (1.0 - b.beta) * p.z + b.beta * q.z,
            vz: (1.0 - b.beta) * p.vz + b.beta * q.vz,
        }
    }

    /// The model, before or after the start.
    fn with_model<R>(&self, f: impl FnOnce(&BeamTrack) -> R) -> Option<R> {
        if let Some(t) = &self.track {
            return Some(f(t));
        }
        self.pool.as_ref().map(|p| p.with_copy(0, |c| f(c.track())))
    }

    /// x_s for a wheel starting at `x` [m]: the start itself over a sleeper, else the last
    /// sleeper behind it (the first sleeper for a start before it).
    fn origin_for(track: &BeamTrack, x: f64) -> f64 {
        let sleepers: Vec<f64> = track
            .sleeper_nodes()
            .iter()
            .map(|&i| track.node_x(i))
            .collect();
        if sleepers.iter().any(|&xs| (xs - x).abs() <= OVER_SLEEPER) {
            return x;
        }
        sleepers
            .iter()
            .copied()
            .filter(|&xs| xs <= x)
            .fold(sleepers[0], f64::max)
    }
}

impl TimeTrack for StationaryTimeTrack {
    fn interface(&self) -> TrackInterface {
        TrackInterface::ContactPoint
    }

    fn model_id(&self) -> String {
        format!(
            "railvib {} beam h={:e} stationary n={}",
            env!("CARGO_PKG_VERSION"),
            self.element_size,
            self.n
        )
    }

    fn check_wheels(&self, wheels: &[WheelStart]) -> Result<Option<String>, TrackError> {
        Ok((wheels.len() != 1).then(|| {
            format!(
                "the stationary-load beam track (contact.load = \"stationary\") carries one \
                 wheel; the vehicle has {}",
                wheels.len()
            )
        }))
    }

    fn set_thread_layout(&mut self, layout: ThreadLayout) {
        self.layout = layout;
    }

    fn prepare(&mut self, _wheels: &[WheelStart]) -> Result<(), TrackError> {
        Ok(())
    }

    /// Bauer–Fike on the coupled system. The copies other than the two that bracket the wheel
    /// are driven by the force but do not feed back: the system is block-triangular, and its
    /// eigenvalues are those of the uncoupled copies (≤ the track's bound) and of the wheel
    /// with the two bracketing copies. There the contact is the rank-one term k·a bᵀ (a: the
    /// force on both copies and the wheel, b: the interpolated read-out), non-symmetric; with
    /// M^{-1/2} scaling its norm is at most k·√((2/m_r + 1/m_w)(1/m_r + 1/m_w)), added to
    /// max(track, vehicle), the symmetric part's bound. About 1.4 k/m_r where the moving load
    /// has 1.08 k/m_r: the step is 0.03 % shorter on the default track.
    fn coupled_eigenvalue_bound(&self, wheels: &[WheelStart], vehicle: f64) -> f64 {
        let bound = self.with_model(|track| {
            let m_rail = (0..track.n_nodes())
                .map(|i| track.lumped_mass()[i])
                .fold(f64::INFINITY, f64::min);
            let mut lambda_contact: f64 = 0.0;
            for w in wheels {
                let load = w.static_load.max(0.0) * CONTACT_LOAD_MARGIN;
                let k = self.hertz.stiffness(self.hertz.penetration(load.max(1.0)));
                let mw = w.interface_mass;
                let norm = ((2.0 / m_rail + 1.0 / mw) * (1.0 / m_rail + 1.0 / mw)).sqrt();
                lambda_contact = lambda_contact.max(k * norm);
            }
            track.max_eigenvalue_bound().max(vehicle) + lambda_contact
        });
        bound.unwrap_or(f64::INFINITY)
    }

    /// Static equilibrium of every copy: gravity on the track plus the static wheel load at
    /// the copy's own x_k; the wheel on the interpolated rail at its start.
    fn start(
        &mut self,
        wheels: &[WheelStart],
        dt: f64,
        _speed: f64,
        static_z: &mut [f64],
    ) -> Result<(), TrackError> {
        let Some(track) = self.track.take() else {
            return Ok(());
        };
        let [wheel] = wheels else {
            self.track = Some(track);
            return Err(TrackError::Config(crate::config::ConfigError::range(
                "contact.load",
                "\"stationary\"",
                format!(
                    "\"moving\" for {} wheels: the stationary load carries one",
                    wheels.len()
                ),
            )));
        };
        let n = self.n;
        let d = self.sleeper_spacing;
        self.origin = Self::origin_for(&track, wheel.x);
        let h = track.element_size();
        let per_span = (d / h).round() as usize;
        if n > per_span {
            self.track = Some(track);
            return Err(TrackError::Config(crate::config::ConfigError::range(
                "contact.stationary_points",
                n,
                format!("at most the {per_span} rail elements of a sleeper span"),
            )));
        }
        self.offsets = Self::node_offsets(n, per_span, h);
        self.points = self.offsets.iter().map(|&o| self.origin + o).collect();
        let gravity = track.gravity_load(self.gravity);
        let mut states = Vec::with_capacity(n);
        self.weights.clear();
        for &xk in &self.points {
            let mut weights = Vec::with_capacity(256);
            track.contact_weights_into(xk, self.patch, &mut weights);
            let mut f = gravity.clone();
            for &(node, c) in &weights {
                f[node] -= c * wheel.static_load;
            }
            states.push(track.static_solve(&f)?);
            self.weights.push(weights);
        }
        if !self.excitation.is_empty() {
            self.surface = Surface::build(
                &self.excitation,
                &self.excitation_context,
                &[wheel.x],
                self.patch,
            )
            .map_err(TrackError::Excitation)?
            .0;
        }
        self.copy_dofs = track.ndofs();
        let v = vec![0.0; track.ndofs()];
        let mut copies = Vec::with_capacity(n);
        for u in &states {
            let mut copy = BeamExplicit::with_layout(
                track.clone(),
                dt,
                1,
                self.gravity,
                ThreadLayout::default(),
            );
            copy.set_state(u, &v);
            copies.push(copy);
        }
        let pool = CopyPool::new(copies, self.threads, self.layout);
        self.bracket = self.bracket_at(wheel.x);
        self.x = wheel.x;
        let rail = self.interpolated(&pool, self.bracket).z;
        static_z[0] = if self.surface.is_smooth() {
            rail - self.hertz.penetration(wheel.static_load)
        } else {
            rail + self.surface.height(0, wheel.x) - self.hertz.penetration(wheel.static_load)
        };
        self.pool = Some(pool);
        Ok(())
    }

    #[inline]
    fn contact(&mut self, x: &[f64], z: &[f64], out: &mut [WheelContact]) -> Result<(), String> {
        let Some(pool) = self.pool.as_ref() else {
            return Err("the beam track stepped before its start".into());
        };
        let (&[x], &[z]) = (x, z) else {
            return Err(format!(
                "the stationary-load beam track carries one wheel, not {}",
                x.len()
            ));
        };
        let bracket = self.bracket_at(x);
        let rail = self.interpolated(pool, bracket);
        let force = self
            .hertz
            .force(self.surface.point_penetration(0, x, rail.z, z));
        let weights = &self.weights;
        pool.for_each_mut(|k, copy| copy.add_weighted_load(&weights[k], -force));
        self.bracket = bracket;
        self.x = x;
        out[0] = WheelContact {
            force,
            z_rail: rail.z,
            vz_rail: rail.vz,
            in_contact: force > 0.0,
        };
        Ok(())
    }

    #[inline]
    fn begin_advance(&mut self) {
        if let Some(pool) = self.pool.as_mut() {
            pool.begin_advance();
        }
    }

    #[inline]
    fn finish_advance(&mut self) {
        if let Some(pool) = self.pool.as_mut() {
            pool.finish_advance();
        }
    }

    /// The job runs on the calling thread before the step (the copies' workers take no jobs).
    fn advance_with(&mut self, job: &mut (dyn FnMut() + Send)) {
        job();
        self.begin_advance();
        self.finish_advance();
    }

    #[inline]
    fn rail_velocity_under(&self, _i: usize) -> f64 {
        self.pool
            .as_ref()
            .map_or(0.0, |p| self.interpolated(p, self.bracket).vz)
    }

    /// As for the moving load: the Hertz force, the spring's compression, no geometry.
    #[inline]
    fn sample(&self, i: usize, c: &WheelContact, z_wheel: f64) -> ContactSample {
        let irregularity = self.surface.height(i, self.x);
        ContactSample::point_spring(c, z_wheel, irregularity)
    }

    fn has_contact_geometry(&self) -> bool {
        false
    }

    fn figures(&self) -> TrackFigures {
        let Some(pool) = &self.pool else {
            return TrackFigures::default();
        };
        pool.with_copy(0, |c| {
            let t = c.track();
            TrackFigures {
                nodes: t.n_nodes(),
                elements: t.n_elements(),
                sleepers: t.n_sleepers(),
                dofs: self.n * self.copy_dofs,
                element_size: t.element_size(),
                threads: pool.threads(),
                kernel: c.kernel_isa().into(),
                copies: Some(self.n),
            }
        })
    }

    fn rail_extent(&self) -> (f64, f64) {
        self.with_model(BeamTrack::rail_extent)
            .unwrap_or((0.0, 0.0))
    }

    /// The two bracketing copies' deflection, each moved along the rail so that its load
    /// point is under the wheel, interpolated (see the module docs): at the wheel, the rail
    /// displacement the wheel sees.
    fn rail_z(&self, x: f64) -> f64 {
        let Some(pool) = &self.pool else {
            return 0.0;
        };
        let b = self.bracket;
        let at = |k: usize| x - self.x + self.points[k];
        let p = pool.with_copy(b.k, |c| c.rail_point(at(b.k)).z);
        let q = pool.with_copy(b.k1, |c| c.rail_point(at(b.k1)).z);
        (1.0 - b.beta) * p + b.beta * q
    }

    fn sleeper_spacing(&self) -> f64 {
        self.sleeper_spacing
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_points_are_the_nearest_nodes_to_equal_spacing() {
        let h = 0.7 / 160.0;
        let nodes = |n| -> Vec<usize> {
            StationaryTimeTrack::node_offsets(n, 160, h)
                .iter()
                .map(|o| (o / h).round() as usize)
                .collect()
        };
        assert_eq!(nodes(4), [0, 40, 80, 120]);
        assert_eq!(nodes(12)[..5], [0, 13, 27, 40, 53]);
        for n in 2..=48 {
            let s = nodes(n);
            assert!(s.windows(2).all(|w| w[1] > w[0]), "n = {n}: {s:?}");
            for (k, &m) in s.iter().enumerate() {
                assert!((m as f64 - (k * 160) as f64 / n as f64).abs() <= 0.5);
            }
        }
        // As many points as elements: every node.
        assert_eq!(nodes(160).iter().sum::<usize>(), (0..160).sum::<usize>());
    }

    /// A started stationary track of 20 bays under 100 kN at the default start.
    fn started(n: usize) -> (StationaryTimeTrack, f64, f64) {
        let o = [
            "contact.load=\"stationary\"".to_string(),
            format!("contact.stationary_points={n}"),
            "track.support.bays=20".to_string(),
        ];
        let cfg = RunConfig::default_case(&o).unwrap();
        let mut t = StationaryTimeTrack::new(&cfg).unwrap();
        let x0 = cfg.start_x();
        let wheels = [WheelStart {
            x: x0,
            static_load: 1e5,
            interface_mass: 561.0,
        }];
        t.prepare(&wheels).unwrap();
        let mut z = [0.0];
        t.start(&wheels, 5e-7, 0.0, &mut z).unwrap();
        (t, x0, z[0])
    }

    #[test]
    fn the_interpolated_rail_is_continuous_and_periodic_over_the_span() {
        let (t, x0, _) = started(12);
        assert_eq!(t.origin(), x0, "the default start is over a sleeper");
        let pool = t.pool.as_ref().unwrap();
        let z = |x: f64| t.interpolated(pool, t.bracket_at(x)).z;
        let d = 0.7;
        // On each load point the copy's own static deflection; across it, no jump.
        for (k, &xk) in t.load_points().iter().enumerate() {
            let own = t.copy_rail_point(k).unwrap().z;
            assert!((z(xk) - own).abs() <= 1e-15, "copy {k}");
            assert!((z(xk - 1e-9) - own).abs() < 1e-12 && (z(xk + 1e-9) - own).abs() < 1e-12);
        }
        // Span to span: the next sleeper is copy 0 again.
        assert_eq!(z(x0 + d).to_bits(), z(x0).to_bits());
        assert!((z(x0 + 2.5 * d) - z(x0 + 0.5 * d)).abs() < 1e-15);
        // Mid-span deflects more than over the sleeper.
        assert!(z(x0 + 0.5 * d) < z(x0) - 1e-6);
    }

    #[test]
    fn the_rail_profile_under_the_wheel_is_the_rail_the_wheel_sees() {
        let (mut t, x0, z0) = started(12);
        let mut out = [WheelContact::default()];
        // The wheel at its static height, moved through two spans in 7 mm steps.
        for i in 0..200 {
            let x = x0 + 0.007 * i as f64;
            t.contact(&[x], &[z0], &mut out).unwrap();
            let c = out[0];
            assert!(c.in_contact && c.force > 0.0);
            let profile = t.rail_z(x);
            assert!(
                (profile - c.z_rail).abs() <= 1e-15,
                "x = {x}: {profile} vs {}",
                c.z_rail
            );
            // Next to the wheel the profile is the rail near it, not a jump.
            assert!((t.rail_z(x + 0.01) - c.z_rail).abs() < 2e-5);
            t.advance_with(&mut || {});
        }
    }
}
