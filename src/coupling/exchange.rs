//! The communication step: how the interval between two exchanges is cut into solver steps on
//! each side, and the longest interval the coupling may use.
//!
//! ```text
//!   exchange k at T_k = k·H                  exchange k + 1 at T_k + H
//!   track:   |-Δt-|-Δt-|-Δt-| … |-Δt-|       m = ⌈H/Δt_stable⌉ steps of Δt = H/m
//!   vehicle: |---Δt_v---|---Δt_v---|         axle: s = ⌈H/Δt_v,stable⌉ steps of Δt_v = H/s
//!                                            contact: the track's m steps of Δt
//! ```
//!
//! The remainder of H over the stable step is absorbed by shortening the step (no partial
//! steps), so both sides meet exactly at every T_k. H = 0 is the solver step: m = s = 1, which
//! is the per-step lockstep bit for bit.

use crate::config::{ConfigError, CouplingInterface, RunConfig};
use crate::contact::Hertz;

/// Exchanges per period of the wheel's bounce on the contact stiffness that the `contact`
/// interface needs. Measured with `railvib energy` on the undamped default wheel on a 10-bay
/// track (0.4 s): at T/7.8 (0.5 ms) and finer the coupled energy only decays (−17 % at 0.5 ms,
/// −0.7 % at 0.1 ms, drift 3e-5 of the energy put in at 20 µs); at T/3.9 (1 ms) it grows
/// 3.7-fold.
pub const CONTACT_EXCHANGES_PER_PERIOD: f64 = 8.0;

/// The exchange plan of a run, fixed at the handshake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExchangePlan {
    /// The track's solver step Δt [s].
    pub dt: f64,
    /// Track solver steps per exchange m ≥ 1.
    pub substeps: u32,
    /// Exchanges in the run.
    pub exchanges: u64,
}

impl ExchangePlan {
    /// The plan for a communication step of `communication_step_ns` [ns] (0: the solver step)
    /// on a track whose chosen stable step is `dt` [s], over `end_time` [s].
    pub fn new(communication_step_ns: u32, dt: f64, end_time: f64) -> Self {
        if communication_step_ns == 0 {
            return Self {
                dt,
                substeps: 1,
                exchanges: (end_time / dt).round() as u64,
            };
        }
        let h = f64::from(communication_step_ns) * 1e-9;
        let m = (h / dt * (1.0 - 1e-12)).ceil().max(1.0);
        Self {
            dt: h / m,
            substeps: m as u32,
            exchanges: (end_time / h).round() as u64,
        }
    }

    /// The communication step H = m·Δt [s].
    pub fn communication_step(&self) -> f64 {
        f64::from(self.substeps) * self.dt
    }

    /// Solver steps of the run, m × exchanges.
    pub fn solver_steps(&self) -> u64 {
        u64::from(self.substeps) * self.exchanges
    }
}

/// `coupling.communication_step` in whole nanoseconds, as the handshake carries it (the config
/// checks that it is one).
pub fn communication_step_ns(cfg: &RunConfig) -> u32 {
    (cfg.coupling.communication_step * 1e9).round() as u32
}

/// The vehicle's sub-steps per exchange for a track plan of `substeps` × `dt` and a vehicle
/// whose own stable step (with its safety factor) is `dt_vehicle` [s]: one step of Δt when
/// the exchange is the solver step (Δt is inside the vehicle's limit), ⌈H/Δt_v⌉ otherwise.
pub fn vehicle_substeps(substeps: u32, dt: f64, dt_vehicle: f64) -> u32 {
    if substeps <= 1 || !(dt_vehicle.is_finite() && dt_vehicle > 0.0) {
        return substeps.max(1);
    }
    let h = f64::from(substeps) * dt;
    (h / dt_vehicle * (1.0 - 1e-12)).ceil().clamp(1.0, 1e9) as u32
}

/// The longest communication step [s] the configured coupling may use, and what sets it:
/// the shortest period the coupling must resolve.
///
/// * `contact`: the vehicle's interface body bounces on the contact stiffness, and that loop
///   crosses the cut, so its period T = 2π √(m_b / k_H) must be resolved, with
///   [`CONTACT_EXCHANGES_PER_PERIOD`] exchanges: m_b is the interface body's mass,
///   k_H = 3/2 · C_H^{2/3} · F₀^{1/3} the linearised Hertz stiffness at the static wheel load
///   F₀ (T ≈ 3.9 ms for the default beam case, so H ≤ 0.49 ms).
/// * `axle`: the stiff loop stays inside the track; what crosses the cut is the suspension,
///   so the period of the body on its primary spring 2π √(m_b / k₁) and the sleeper-passing
///   period d / V at the final speed, whichever is shorter (≈ 28.6 ms at 21 m/s).
///
/// `mass` and `static_load` are per wheel (interface body, static load).
pub fn communication_step_limit(
    cfg: &RunConfig,
    mass: &[f64],
    static_load: &[f64],
) -> (f64, String) {
    let tau = std::f64::consts::TAU;
    match cfg.coupling.interface {
        CouplingInterface::Contact => {
            let hertz = Hertz {
                constant: cfg.contact.hertz_constant,
            };
            let mut t = f64::INFINITY;
            for (&m, &f) in mass.iter().zip(static_load) {
                let k = hertz.stiffness(hertz.penetration(f.max(1.0)));
                t = t.min(tau * (m / k).sqrt());
            }
            let limit = t / CONTACT_EXCHANGES_PER_PERIOD;
            (
                limit,
                format!(
                    "the period of the wheel on the linearised contact stiffness, {t:.4e} s, \
                     over {CONTACT_EXCHANGES_PER_PERIOD} exchanges, which the `contact` \
                     interface needs to stay stable (`axle` keeps that loop in the track and \
                     allows longer steps)"
                ),
            )
        }
        CouplingInterface::Axle => {
            let k1 = cfg.vehicle.primary_stiffness;
            let mut t = f64::INFINITY;
            for &m in mass {
                t = t.min(tau * (m / k1).sqrt());
            }
            let passing = cfg.track.support.sleeper_spacing / cfg.motion.speed.max(1e-9);
            let (t, what) = if passing < t {
                (passing, "the sleeper-passing period")
            } else {
                (t, "the period of the wheel on its primary suspension")
            };
            (
                t,
                format!("{what}, {t:.4e} s, which the `axle` interface must resolve"),
            )
        }
    }
}

/// Refuses a communication step beyond [`communication_step_limit`] for the vehicle of `cfg`
/// (interface masses `mass`, static loads `static_load`), with an error naming the field.
pub fn check_communication_step(
    cfg: &RunConfig,
    mass: &[f64],
    static_load: &[f64],
) -> Result<(), ConfigError> {
    let h = cfg.coupling.communication_step;
    if h == 0.0 {
        return Ok(());
    }
    let (limit, what) = communication_step_limit(cfg, mass, static_load);
    if h > limit {
        return Err(ConfigError::range(
            "coupling.communication_step",
            h,
            format!("0 (the solver step) up to {limit:.4e} s: {what}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_is_the_solver_step_and_a_step_absorbs_the_remainder() {
        let p = ExchangePlan::new(0, 7.6e-7, 0.3);
        assert_eq!((p.dt, p.substeps), (7.6e-7, 1));
        assert_eq!(p.exchanges, (0.3f64 / 7.6e-7).round() as u64);
        let p = ExchangePlan::new(20_000, 7.6e-7, 0.3);
        assert_eq!(p.substeps, 27);
        assert!(p.dt <= 7.6e-7 && (p.communication_step() - 2e-5).abs() < 1e-18);
        assert_eq!(p.exchanges, 15_000);
        // A communication step shorter than the stable step: one shorter step.
        let p = ExchangePlan::new(500, 7.6e-7, 1e-3);
        assert_eq!(p.substeps, 1);
        assert!((p.dt - 5e-7).abs() < 1e-20);
    }

    #[test]
    fn the_vehicle_takes_the_solver_step_when_the_exchange_is_one() {
        assert_eq!(vehicle_substeps(1, 7.6e-7, 1e-7), 1);
        assert_eq!(vehicle_substeps(10, 1e-6, 3e-6), 4);
        assert_eq!(vehicle_substeps(10, 1e-6, f64::INFINITY), 10);
    }
}
