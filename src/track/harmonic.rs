//! The harmonic-track seam: a track in the frequency domain, `(K + iωC − ω²M) u = f` for a
//! unit point force, and the one frequency sweep `railvib receptance` runs over any model
//! behind it.
//!
//! A model ([`HarmonicTrack`]) says where a requested load point lands, which weights read its
//! response at a point, how to make a per-thread [`HarmonicSolve`], and how a wheel attached at
//! the loading point enters ([`WheelCoupling`]):
//!
//! - [`WheelCoupling::InSolve`] (the beam): the wheel's dynamic stiffness `D(ω)` goes into every
//!   solve, one sweep pass per case;
//! - [`WheelCoupling::RankOne`] (the plane): the track alone is solved once per frequency; the
//!   wheel adds the rank-one term `D(ω)·w wᵀ` (w the load weights), so by Sherman–Morrison every
//!   case's response is the track's scaled by `1 / (1 + D α_track)`, exactly.
//!
//! [`sweep`] threads over frequency chunks, reports progress through [`SweepProgress`] and stops
//! with [`TrackError::SweepInterrupted`] when asked. It writes no files: the outputs live in
//! `output::receptance`, which reaches model-specific data through [`HarmonicTrack::as_any`].

use std::any::Any;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use rustfft::num_complex::Complex64 as C;

use super::beam::BeamTrack;
use super::plane::harmonic::PlaneHarmonic;
use super::plane::track::PlaneTrack;
use super::TrackError;
use crate::config::{ReceptanceCase, RunConfig, TrackModelKind};

/// The wheel attached at the loading point in a case: mass [kg] and contact spring [N/m] if
/// any; `None` for the track alone.
pub type Wheel = Option<(f64, Option<f64>)>;

/// How a wheel attached at the loading point enters a model's sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WheelCoupling {
    /// The wheel's dynamic stiffness is added to the system in every solve (one sweep pass per
    /// case).
    InSolve,
    /// The track alone is solved once per frequency; each case is the track's response scaled
    /// by the exact Sherman–Morrison factor `1 / (1 + D(ω) α_track)`.
    RankOne,
}

/// The solver of one thread: the scratch of one frequency at a time, reused across frequencies.
pub trait HarmonicSolve {
    /// Solves for a unit force (1 N, upwards) distributed with `load` weights at angular
    /// frequency `omega` [rad/s], with the dynamic stiffness `attached` [N/m] acting on the
    /// displacement seen through the same weights. The solution is kept for
    /// [`displacement`](Self::displacement).
    fn solve(&mut self, omega: f64, load: &[(usize, f64)], attached: C) -> Result<(), TrackError>;

    /// Displacement per unit force [m/N] of the last solution seen through `weights`.
    fn displacement(&self, weights: &[(usize, f64)]) -> C;
}

/// A track in the frequency domain.
pub trait HarmonicTrack: Send + Sync {
    /// The loading point [m] actually used for a requested `x` (the plane snaps to a node of
    /// its running surface; the beam takes `x` as it is).
    fn load_point(&self, x: f64) -> f64;

    /// Load (and response) weights `(DOF, weight)` of a vertical point force at `x` [m].
    fn weights(&self, x: f64) -> Result<Vec<(usize, f64)>, TrackError>;

    /// A solver for one thread.
    fn solver(&self) -> Box<dyn HarmonicSolve + '_>;

    /// Nodes of the model.
    fn nodes(&self) -> usize;

    /// How an attached wheel enters the sweep.
    fn wheel_coupling(&self) -> WheelCoupling;

    /// The model itself, for model-specific outputs (deflection shapes).
    fn as_any(&self) -> &dyn Any;
}

/// The harmonic model of a validated `cfg`: the beam track or the plane track prepared for
/// harmonic solves.
pub fn build(cfg: &RunConfig) -> Result<Box<dyn HarmonicTrack>, TrackError> {
    Ok(match cfg.track.model {
        TrackModelKind::Beam => Box::new(BeamTrack::from_run_config(cfg)?),
        TrackModelKind::Plane => Box::new(PlaneHarmonic::new(PlaneTrack::build(cfg)?)?),
    })
}

/// Dynamic stiffness [N/m] of a wheel of mass `m` [kg] at ω [rad/s]: rigidly attached
/// (`spring = None`: −ω²m) or on a contact spring `k` (series: k·(−ω²m)/(k − ω²m)).
pub fn wheel_stiffness(omega: f64, m: f64, spring: Option<f64>) -> C {
    let inertia = -omega * omega * m;
    match spring {
        None => C::new(inertia, 0.0),
        Some(k) => C::new(k * inertia / (k + inertia), 0.0),
    }
}

/// Dynamic stiffness [N/m] of the attached wheel of a case at ω [rad/s] (0 for the track alone).
pub fn attached(wheel: Wheel, omega: f64) -> C {
    match wheel {
        None => C::new(0.0, 0.0),
        Some((m, k)) => wheel_stiffness(omega, m, k),
    }
}

/// Progress of a sweep, counted in solves (frequencies × passes); the default methods report
/// nothing, as does `()`.
pub trait SweepProgress: Sync {
    /// The sweep has `total` solves.
    fn start(&self, _total: u64) {}
    /// `done` solves are finished.
    fn update(&self, _done: u64) {}
    /// The sweep has ended.
    fn finish(&self) {}
}

impl SweepProgress for () {}

/// What to sweep.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    /// Frequencies [Hz].
    pub frequencies: Vec<f64>,
    /// Requested loading point [m] (see [`HarmonicTrack::load_point`]).
    pub load_x: f64,
    /// Further response points [m].
    pub response_points: Vec<f64>,
    /// Cases in order, each with its attached wheel.
    pub cases: Vec<(ReceptanceCase, Wheel)>,
    /// Configured threads (clamped to 1–8).
    pub threads: usize,
}

/// The response of one case over the sweep.
#[derive(Debug, Clone)]
pub struct CaseSweep {
    /// Case.
    pub case: ReceptanceCase,
    /// Attached dynamic stiffness model: wheel mass [kg] and contact spring [N/m] if any.
    pub wheel: Wheel,
    /// Receptance at the loading point per frequency [m/N].
    pub alpha: Vec<C>,
    /// Receptance at each listed response point per frequency [m/N].
    pub points: Vec<Vec<C>>,
}

/// A whole sweep.
pub struct Sweep {
    /// Frequencies [Hz].
    pub frequencies: Vec<f64>,
    /// Loading point [m].
    pub load_x: f64,
    /// Cases in config order.
    pub cases: Vec<CaseSweep>,
    /// Wall time of the sweep [s].
    pub wall_time: f64,
    /// The track that was solved.
    pub model: Box<dyn HarmonicTrack>,
}

impl Sweep {
    /// Acceleration under the force `f0` per frequency for case `k` [m/s²].
    pub fn acceleration(&self, k: usize, f0: f64) -> Vec<C> {
        self.frequencies
            .iter()
            .zip(&self.cases[k].alpha)
            .map(|(&f, &a)| {
                let w = 2.0 * std::f64::consts::PI * f;
                a * (-w * w * f0)
            })
            .collect()
    }
}

/// Receptance at the loading point and at each response point per frequency.
type Curves = (Vec<C>, Vec<Vec<C>>);

/// One pass over all frequencies: what every thread shares.
struct Pass<'a> {
    model: &'a dyn HarmonicTrack,
    frequencies: &'a [f64],
    load: &'a [(usize, f64)],
    points: &'a [Vec<(usize, f64)>],
    threads: usize,
    progress: &'a dyn SweepProgress,
    interrupt: &'a AtomicBool,
    /// Solves finished over the whole sweep, and planned.
    done: &'a AtomicUsize,
    total: usize,
}

impl Pass<'_> {
    /// Solves every frequency with `wheel` attached, over frequency chunks in parallel.
    fn run(&self, wheel: Wheel) -> Result<Curves, TrackError> {
        let chunk = self.frequencies.len().div_ceil(self.threads).max(1);
        let parts: Vec<Result<Curves, TrackError>> = std::thread::scope(|s| {
            let handles: Vec<_> = self
                .frequencies
                .chunks(chunk)
                .enumerate()
                .map(|(t, fs)| s.spawn(move || self.chunk(t, fs, wheel)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("a sweep thread panicked"))
                .collect()
        });
        let mut alpha = Vec::with_capacity(self.frequencies.len());
        let mut points = vec![Vec::with_capacity(self.frequencies.len()); self.points.len()];
        for p in parts {
            let (a, pts) = p?;
            alpha.extend(a);
            for (j, v) in pts.into_iter().enumerate() {
                points[j].extend(v);
            }
        }
        Ok((alpha, points))
    }

    /// The frequencies `fs` of thread `t`.
    fn chunk(&self, t: usize, fs: &[f64], wheel: Wheel) -> Result<Curves, TrackError> {
        let mut solver = self.model.solver();
        let mut alpha = Vec::with_capacity(fs.len());
        let mut pts = vec![Vec::with_capacity(fs.len()); self.points.len()];
        for &f in fs {
            if self.interrupt.load(Ordering::Relaxed) {
                return Err(TrackError::SweepInterrupted {
                    done: self.done.load(Ordering::Relaxed),
                    total: self.total,
                });
            }
            let omega = 2.0 * std::f64::consts::PI * f;
            solver.solve(omega, self.load, attached(wheel, omega))?;
            alpha.push(solver.displacement(self.load));
            for (j, w) in self.points.iter().enumerate() {
                pts[j].push(solver.displacement(w));
            }
            let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
            if t == 0 {
                self.progress.update(n as u64);
            }
        }
        Ok((alpha, pts))
    }
}

/// Sweeps `model` over `plan`: every case's receptance at the loading point and at the
/// response points, over `plan.threads` (1–8) threads, each taking one chunk of the
/// frequencies. Reports solves to `progress`; stops with [`TrackError::SweepInterrupted`]
/// (counted in solves) when `interrupt` is raised.
pub fn sweep(
    model: Box<dyn HarmonicTrack>,
    plan: SweepPlan,
    progress: &dyn SweepProgress,
    interrupt: &AtomicBool,
) -> Result<Sweep, TrackError> {
    let freqs = plan.frequencies;
    let load_x = model.load_point(plan.load_x);
    let load = model.weights(load_x)?;
    let points: Vec<Vec<(usize, f64)>> = plan
        .response_points
        .iter()
        .map(|&x| model.weights(x))
        .collect::<Result<_, _>>()?;
    let t0 = Instant::now();
    let coupling = model.wheel_coupling();
    let passes = match coupling {
        WheelCoupling::InSolve => plan.cases.len(),
        WheelCoupling::RankOne => 1,
    };
    let done = AtomicUsize::new(0);
    let pass = Pass {
        model: &*model,
        frequencies: &freqs,
        load: &load,
        points: &points,
        threads: plan.threads.clamp(1, 8),
        progress,
        interrupt,
        done: &done,
        total: freqs.len() * passes,
    };
    progress.start(pass.total as u64);
    let cases = match coupling {
        WheelCoupling::InSolve => in_solve(&pass, &plan.cases),
        WheelCoupling::RankOne => rank_one(&pass, &plan.cases),
    };
    progress.finish();
    Ok(Sweep {
        cases: cases?,
        frequencies: freqs,
        load_x,
        wall_time: t0.elapsed().as_secs_f64(),
        model,
    })
}

/// One pass per case, the wheel in every solve.
fn in_solve(
    pass: &Pass<'_>,
    cases: &[(ReceptanceCase, Wheel)],
) -> Result<Vec<CaseSweep>, TrackError> {
    cases
        .iter()
        .map(|&(case, wheel)| {
            let (alpha, points) = pass.run(wheel)?;
            Ok(CaseSweep {
                case,
                wheel,
                alpha,
                points,
            })
        })
        .collect()
}

/// One pass of the track alone; each case by the Sherman–Morrison scaling.
fn rank_one(
    pass: &Pass<'_>,
    cases: &[(ReceptanceCase, Wheel)],
) -> Result<Vec<CaseSweep>, TrackError> {
    let (alpha_track, points_track) = pass.run(None)?;
    Ok(cases
        .iter()
        .map(|&(case, wheel)| {
            let scale: Vec<C> = pass
                .frequencies
                .iter()
                .zip(&alpha_track)
                .map(|(&f, &a)| {
                    let d = attached(wheel, 2.0 * std::f64::consts::PI * f);
                    C::new(1.0, 0.0) / (C::new(1.0, 0.0) + d * a)
                })
                .collect();
            CaseSweep {
                case,
                wheel,
                alpha: alpha_track.iter().zip(&scale).map(|(a, s)| a * s).collect(),
                points: points_track
                    .iter()
                    .map(|p| p.iter().zip(&scale).map(|(a, s)| a * s).collect())
                    .collect(),
            }
        })
        .collect())
}
