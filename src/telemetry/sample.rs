//! Sampling of the track side: contact per wheel, rail profiles, the clock and the run status,
//! taken after each step at the decimation of [`super::Decimation`]. The same sampler serves
//! the in-process loop and the track process, so both give the same telemetry.
//!
//! The sampler reads only what it is handed: the step's messages, the track node's
//! [`ContactSample`]s, and a rail profile that the caller fills over the window the sampler
//! asks for ([`TrackSampler::rail_window`]). It never sees a node.

use std::time::Instant;

use super::msgs::{Clock, ContactState, Header, RunStatus, Time, NO_FRAME, TRACK_FRAME};
use super::{RailSample, Record, Telemetry};
use crate::config::MAX_WHEELS;
use crate::coupling::messages::{InterfaceForce, WheelState};
use crate::coupling::sample::{ContactSample, RailWindow};

/// Track-side sampler of one run.
pub struct TrackSampler {
    t0: Instant,
    n_steps: u64,
    dt: f64,
}

impl TrackSampler {
    /// Starts the wall clock of the status messages.
    pub fn new(n_steps: u64, dt: f64) -> Self {
        Self {
            t0: Instant::now(),
            n_steps,
            dt,
        }
    }

    /// Samples step n (`ws`, `f`) after the rail advanced to n + 1.
    #[inline]
    pub fn after_step(
        &self,
        tel: &mut Telemetry,
        ws: &WheelState,
        f: &InterfaceForce,
        contacts: &[ContactSample],
    ) {
        if !tel.active() {
            return;
        }
        let n = ws.step;
        let every = tel.every;
        if Telemetry::due(n, every.contact) {
            let header = Header::new(Time::from_seconds(ws.time), TRACK_FRAME);
            for (i, c) in contacts
                .iter()
                .enumerate()
                .take((ws.n_wheels as usize).min(MAX_WHEELS))
            {
                tel.send(Record::Contact(ContactState {
                    header,
                    step: n,
                    wheel_id: i as u32,
                    position: ws.x[i],
                    contact_force: c.force,
                    penetration: c.penetration,
                    rail_z: f.z_rail[i],
                    wheel_z: ws.z[i],
                    in_contact: c.in_contact,
                    tangential_force: c.tangential_force,
                    contact_length: c.length,
                    peak_pressure: c.peak_pressure,
                }));
            }
        }
        if Telemetry::due(n, every.clock) {
            tel.send(Record::Clock(Clock {
                clock: Time::from_seconds(ws.time),
            }));
        }
        let done = n + 1;
        if Telemetry::due(done, every.status) {
            let s = self.status(done, RunStatus::STATE_RUNNING);
            tel.send(Record::Status(s));
        }
    }

    /// The rail window around the wheels of `ws` whose deflection is due after step n (`None`
    /// when no rail profile is due or telemetry is off), within the span `extent` [m] that the
    /// track describes. The caller fills it with [`RailWindow::x`] and hands it to
    /// [`send_rail`](Self::send_rail).
    #[inline]
    pub fn rail_window(
        &self,
        tel: &Telemetry,
        ws: &WheelState,
        extent: (f64, f64),
    ) -> Option<RailWindow> {
        let done = ws.step + 1;
        if !tel.active() || !Telemetry::due(done, tel.every.rail) {
            return None;
        }
        let nw = (ws.n_wheels as usize).clamp(1, MAX_WHEELS);
        let (lo, hi) = extent;
        let (wmin, wmax) = ws.x[..nw]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let half = 0.5 * tel.rail_length;
        let x0 = (wmin - half).max(lo);
        let x1 = (wmax + half).min(hi);
        let m = tel.rail_points;
        Some(RailWindow {
            x_start: x0,
            dx: (x1 - x0) / (m - 1) as f64,
            points: m,
        })
    }

    /// Sends the rail deflection `z` [m] over `window` (from [`rail_window`](Self::rail_window)
    /// for the step of `ws`): `fill` writes one displacement per window point into the
    /// telemetry's pooled buffer (no allocation). Nothing is sent when no buffer is free.
    pub fn send_rail(
        &self,
        tel: &mut Telemetry,
        ws: &WheelState,
        window: &RailWindow,
        fill: impl FnOnce(&mut Vec<f64>),
    ) {
        let done = ws.step + 1;
        let nw = (ws.n_wheels as usize).clamp(1, MAX_WHEELS);
        let Some(mut buf) = tel.rail_buffer() else {
            return;
        };
        fill(&mut buf);
        let mut wheels = [0.0; MAX_WHEELS];
        wheels[..nw].copy_from_slice(&ws.x[..nw]);
        tel.send(Record::Rail(RailSample {
            step: done,
            time: done as f64 * self.dt,
            x_start: window.x_start,
            dx: window.dx,
            wheels,
            n_wheels: nw,
            displacement: buf,
        }));
    }

    fn status(&self, done: u64, state: u8) -> RunStatus {
        let sim = done as f64 * self.dt;
        let wall = self.t0.elapsed().as_secs_f64();
        RunStatus {
            header: Header::new(Time::from_seconds(sim), NO_FRAME),
            step: done,
            steps_planned: self.n_steps,
            simulation_time: sim,
            wall_time: wall,
            real_time_factor: if wall > 0.0 { sim / wall } else { 0.0 },
            progress: if self.n_steps > 0 {
                done as f64 / self.n_steps as f64
            } else {
                1.0
            },
            state,
        }
    }

    /// The last status message: `done` steps taken, ended in `state`.
    pub fn finish(&self, tel: &mut Telemetry, done: u64, state: u8) {
        if tel.active() {
            let s = self.status(done, state);
            tel.send(Record::Status(s));
        }
    }
}
