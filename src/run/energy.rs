//! `railvib energy`: the energy audit of a coupled run. The wheels are thrown down at a given
//! velocity from the static equilibrium and the case runs in one process; the mechanical
//! energy of track, contacts and vehicle is sampled at the exchanges. Without damping it must
//! stay at its start value: a coupling scheme that makes energy is unstable.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Serialize;

use super::Progress;
use crate::config::RunConfig;
use crate::coupling::in_process::{connect, InProcess};
use crate::coupling::lockstep::{run_track, RunEnd};
use crate::coupling::{CouplingError, TrackNode, VehicleNode};
use crate::error::RunError;

/// What [`audit`] measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergyAudit {
    /// Case name.
    pub case: String,
    /// `coupling.interface`.
    pub interface: String,
    /// Communication step [s].
    pub communication_step: f64,
    /// Track solver steps per exchange.
    pub substeps_per_exchange: u32,
    /// Exchanges taken.
    pub exchanges: u64,
    /// Simulated time [s].
    pub simulated_time: f64,
    /// Energy put in by the throw, ½ Σ m_b dv² [J].
    pub energy_in: f64,
    /// Energy at the start (after the throw) [J].
    pub initial_energy: f64,
    /// Largest |E − E₀| over the samples [J].
    pub max_deviation: f64,
    /// E − E₀ at the end [J].
    pub final_deviation: f64,
    /// `max_deviation / energy_in`.
    pub relative_max_deviation: f64,
    /// `final_deviation / energy_in`: the drift.
    pub relative_drift: f64,
    /// Wall time of the stepping [s].
    pub wall_time: f64,
    /// `"complete"` or `"interrupted"`.
    pub status: String,
    /// `(time [s], E − E₀ [J])` at the samples.
    pub samples: Vec<(f64, f64)>,
}

/// Runs `cfg` in one process with the wheels thrown down at `dv` [m/s] (negative: down) and
/// samples the energy `samples` times over the run (at exchange ends).
pub fn audit(
    cfg: &RunConfig,
    dv: f64,
    samples: u64,
    progress: &dyn Progress,
    interrupt: &AtomicBool,
) -> Result<EnergyAudit, RunError> {
    cfg.validate()?;
    let mut track = TrackNode::new(cfg)?;
    let mut vehicle = VehicleNode::new(cfg);
    connect(&mut track, &mut vehicle)?;
    if track.energy().is_none() {
        return Err(RunError::from(CouplingError::Handshake(format!(
            "the track `{}` does not report its energy; the audit needs the beam track under \
             the moving load (contact.load = \"moving\")",
            track.model_id()
        ))));
    }
    let n = track.n_wheels();
    let energy_in: f64 = (0..n)
        .map(|i| {
            let m = vehicle.vehicle().lumped_mass()[vehicle.vehicle().wheel_dof(i)];
            0.5 * m * dv * dv
        })
        .sum();
    if !track.kick(dv) {
        vehicle.kick(dv);
    }
    let e0 = track.energy().unwrap_or(f64::NAN) + vehicle.energy();
    let every = (track.n_exchanges() / samples.max(1)).max(1);
    let mut out = Vec::with_capacity(samples as usize + 1);
    out.push((0.0, 0.0));
    progress.start(track.n_steps());
    let t0 = Instant::now();
    let mut port = InProcess::new(&mut vehicle, interrupt);
    let end = run_track(
        &mut track,
        &mut port,
        |s| {
            if s.exchange_end && (s.exchange + 1) % every == 0 {
                let e = s.track.energy().unwrap_or(f64::NAN) + s.peer.vehicle().energy();
                out.push((s.wheel.time + s.track.dt(), e - e0));
            }
        },
        |done| progress.update(done),
    )?;
    progress.finish();
    let wall = t0.elapsed().as_secs_f64();
    let max_deviation = out.iter().map(|s| s.1.abs()).fold(0.0, f64::max);
    let final_deviation = out.last().map_or(0.0, |s| s.1);
    let h = track.communication_step();
    Ok(EnergyAudit {
        case: cfg.name.clone(),
        interface: track.interface_kind().name().into(),
        communication_step: h,
        substeps_per_exchange: track.substeps(),
        exchanges: track.exchanges_done(),
        simulated_time: track.step() as f64 * track.dt(),
        energy_in,
        initial_energy: e0,
        max_deviation,
        final_deviation,
        relative_max_deviation: max_deviation / energy_in,
        relative_drift: final_deviation / energy_in,
        wall_time: wall,
        status: match end {
            RunEnd::Completed => "complete".into(),
            RunEnd::Interrupted => "interrupted".into(),
        },
        samples: out,
    })
}
