//! `railvib receptance`: the frequency-domain response of the track (beam or plane model) to a
//! harmonic point force — receptance, mobility and accelerance at the loading point and at listed points, for
//! the track alone, with the wheel mass attached, and with the wheel on the linearised Hertz
//! spring — plus deflection shapes, a summary of peaks, and plots.
//!
//! The command only orchestrates: the model and its sweep are behind the harmonic-track seam
//! ([`crate::track::harmonic`]), the files are written by [`crate::output::receptance`].

use std::path::Path;
use std::sync::atomic::AtomicBool;

use crate::config::{ReceptanceCase, RunConfig};
use crate::contact::Hertz;
use crate::error::RunError;
use crate::output::receptance::ReceptanceOutputError;
use crate::run::Progress;
use crate::track::harmonic::{self, SweepPlan, SweepProgress, Wheel};

pub use crate::output::receptance::{CaseSummary, Extremum, ReceptanceSummary};
pub use crate::track::harmonic::{CaseSweep, Sweep};

/// The attached wheel of a case: mass [kg] and contact spring [N/m] if any.
pub(crate) fn wheel_of(cfg: &RunConfig, case: ReceptanceCase) -> Wheel {
    let m = cfg.vehicle.wheel_mass;
    match case {
        ReceptanceCase::Track => None,
        ReceptanceCase::WheelMass => Some((m, None)),
        ReceptanceCase::Hertz => {
            let load = crate::coupling::vehicle_node::build_vehicle(cfg).static_wheel_loads()[0];
            let h = Hertz {
                constant: cfg.contact.hertz_constant,
            };
            Some((m, Some(h.stiffness(h.penetration(load)))))
        }
    }
}

/// Frequencies of a configuration [Hz].
pub fn frequencies(cfg: &RunConfig) -> Vec<f64> {
    let r = &cfg.receptance;
    let n = ((r.frequency_max - r.frequency_min) / r.frequency_step + 1e-9).floor() as usize;
    (0..=n)
        .map(|k| r.frequency_min + k as f64 * r.frequency_step)
        .collect()
}

/// Runs the sweep of every configured case, over frequency chunks in parallel.
pub fn sweep(cfg: &RunConfig) -> Result<Sweep, RunError> {
    sweep_with(cfg, &(), &AtomicBool::new(false))
}

/// A run [`Progress`] seen as the sweep's.
struct Reporter<'a>(&'a (dyn Progress + Sync));

impl SweepProgress for Reporter<'_> {
    fn start(&self, total: u64) {
        self.0.start(total);
    }
    fn update(&self, done: u64) {
        self.0.update(done);
    }
    fn finish(&self) {
        self.0.finish();
    }
}

/// [`sweep`] reporting solves (frequencies × passes) to `progress` and stopping with an error
/// when `interrupt` is raised.
pub fn sweep_with(
    cfg: &RunConfig,
    progress: &(dyn Progress + Sync),
    interrupt: &AtomicBool,
) -> Result<Sweep, RunError> {
    cfg.validate()?;
    let model = harmonic::build(cfg)?;
    let plan = SweepPlan {
        frequencies: frequencies(cfg),
        load_x: cfg.receptance_load_x(),
        response_points: cfg.receptance.response_points.clone(),
        cases: cfg
            .receptance
            .cases
            .iter()
            .map(|&case| (case, wheel_of(cfg, case)))
            .collect(),
        threads: cfg.integration.threads,
    };
    Ok(harmonic::sweep(
        model,
        plan,
        &Reporter(progress),
        interrupt,
    )?)
}

/// Writes the CSVs, deflection shapes, plots and `summary.json` of a sweep into `dir`.
pub fn write(cfg: &RunConfig, sw: &Sweep, dir: &Path) -> Result<ReceptanceSummary, RunError> {
    crate::output::receptance::write(cfg, sw, dir).map_err(|e| match e {
        ReceptanceOutputError::Output(e) => RunError::from(e),
        ReceptanceOutputError::Track(e) => RunError::from(e),
    })
}
