//! Collects the run's signals: a sampled time series for `timeseries.csv` and every step of
//! the analysis window for spectra and statistics. Buffers are reserved up front; recording
//! does not allocate.
//!
//! Rows are taken on a [`Schedule`] of `output.timeseries_rate`: the step nearest to each
//! k/rate ([`crate::telemetry::SAMPLING_RULE`]), so the rate is exact on average whatever the
//! step; `summary.json` → `sample_rates` reports it.

pub use crate::telemetry::Schedule;

/// One row of `timeseries.csv`, all at t_n.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TimeRow {
    /// Time [s].
    pub t: f64,
    /// Wheel position along the track [m].
    pub x: f64,
    /// Contact force [N] (compressive).
    pub force: f64,
    /// Wheel contact-point displacement [m] (z up).
    pub z_wheel: f64,
    /// Rail displacement at the contact point [m].
    pub z_rail: f64,
    /// Rail acceleration at the contact point [m/s²].
    pub a_rail: f64,
    /// 1 in contact, 0 if contact is lost.
    pub in_contact: u8,
    /// Contact length [m] (plane track; NaN on the beam track, which has a point contact).
    pub contact_length: f64,
    /// Peak contact pressure [Pa] (plane track; NaN on the beam track).
    pub peak_pressure: f64,
    /// Tangential contact force on the rail along +x [N] (plane track; NaN on the beam track).
    pub tangential_force: f64,
    /// Irregularity under the wheel [m] (`[[excitation]]`; 0 on smooth surfaces).
    pub irregularity: f64,
}

/// Sampled vehicle signals (the rate of [`Recorder::rows`], over the exchanges): the time and
/// a fixed set of named signals per row, stored flat.
#[derive(Debug, Clone, Default)]
pub struct VehicleRecorder {
    /// The exchanges that go into `rows`.
    pub schedule: Schedule,
    /// Column headers after the time, with units.
    pub names: Vec<String>,
    /// Rows of `1 + names.len()` values: time [s], then the signals.
    pub data: Vec<f64>,
    row: Vec<f64>,
}

impl VehicleRecorder {
    /// A recorder for `n_steps` steps of size `dt` [s], sampling at `rate` [Hz], of the signals
    /// `names`.
    pub fn new(n_steps: u64, dt: f64, rate: f64, names: Vec<String>) -> Self {
        let schedule = Schedule::new(rate, dt);
        let width = names.len() + 1;
        Self {
            schedule,
            data: Vec::with_capacity(schedule.count(n_steps) as usize * width),
            row: vec![0.0; names.len()],
            names,
        }
    }

    /// Values per row (time included).
    pub fn width(&self) -> usize {
        self.names.len() + 1
    }

    /// Recorded rows.
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> {
        self.data.chunks_exact(self.width())
    }

    /// Number of recorded rows.
    pub fn len(&self) -> usize {
        self.data.len() / self.width()
    }

    /// True when nothing is recorded.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Records step `n` at time `t` [s] if it is due, with `fill` writing the signals.
    #[inline]
    pub fn record(&mut self, n: u64, t: f64, fill: impl FnOnce(&mut [f64])) {
        if self.schedule.due(n) {
            fill(&mut self.row);
            self.data.push(t);
            self.data.extend_from_slice(&self.row);
        }
    }

    /// Writes the rows as CSV with units in the header.
    pub fn write_csv(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        write!(w, "time [s]")?;
        for n in &self.names {
            write!(w, ",{n}")?;
        }
        writeln!(w)?;
        for r in self.rows() {
            for (k, v) in r.iter().enumerate() {
                if k > 0 {
                    write!(w, ",")?;
                }
                write!(w, "{v:.9e}")?;
            }
            writeln!(w)?;
        }
        Ok(())
    }
}

/// Signal store of one wheel.
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// The steps that go into `rows`.
    pub schedule: Schedule,
    /// Analysis window [s].
    pub window: (f64, f64),
    /// Sampled rows.
    pub rows: Vec<TimeRow>,
    /// Contact force at every step of the window [N].
    pub window_force: Vec<f64>,
    /// Wheel displacement at every step of the window [m].
    pub window_wheel_z: Vec<f64>,
    /// Rail acceleration at the contact point at every step of the window [m/s²].
    pub window_rail_acc: Vec<f64>,
    /// Steps of the window with lost contact.
    pub lost_contact_steps: u64,
    /// First and last wheel position inside the window [m].
    pub window_x: (f64, f64),
    /// Whether the track models the contact geometry (the plane track): then the window
    /// keeps the contact length and peak pressure too.
    pub contact_geometry: bool,
    /// Contact length at every step of the window [m] (empty without contact geometry).
    pub window_contact_length: Vec<f64>,
    /// Peak contact pressure at every step of the window [Pa] (empty without contact
    /// geometry).
    pub window_peak_pressure: Vec<f64>,
    /// Whether the run has irregularities: then the window keeps the wheel position, the
    /// irregularity and the contact state of every step too.
    pub excitation: bool,
    /// Time of the window's first step [s] (NaN before it).
    pub window_t0: f64,
    /// Wheel position at every step of the window [m] (empty without excitation).
    pub window_position: Vec<f64>,
    /// Irregularity under the wheel at every step of the window [m] (empty without
    /// excitation).
    pub window_irregularity: Vec<f64>,
    /// Contact state at every step of the window, 1 in contact (empty without excitation).
    pub window_in_contact: Vec<u8>,
}

impl Recorder {
    /// A recorder for `n_steps` steps of size `dt` [s], sampling rows at `rate` [Hz], keeping
    /// every step in `window`.
    pub fn new(n_steps: u64, dt: f64, rate: f64, window: (f64, f64)) -> Self {
        let schedule = Schedule::new(rate, dt);
        let n_rows = schedule.count(n_steps) as usize;
        let n_win = (((window.1 - window.0) / dt).ceil() as usize).saturating_add(2);
        Self {
            schedule,
            window,
            rows: Vec::with_capacity(n_rows),
            window_force: Vec::with_capacity(n_win),
            window_wheel_z: Vec::with_capacity(n_win),
            window_rail_acc: Vec::with_capacity(n_win),
            lost_contact_steps: 0,
            window_x: (f64::NAN, f64::NAN),
            contact_geometry: false,
            window_contact_length: Vec::new(),
            window_peak_pressure: Vec::new(),
            excitation: false,
            window_t0: f64::NAN,
            window_position: Vec::new(),
            window_irregularity: Vec::new(),
            window_in_contact: Vec::new(),
        }
    }

    /// The same recorder keeping the wheel position, irregularity and contact state of every
    /// step of the window as well (a run with `[[excitation]]`); reserves their buffers.
    pub fn with_excitation(mut self) -> Self {
        let n_win = self.window_force.capacity();
        self.excitation = true;
        self.window_position = Vec::with_capacity(n_win);
        self.window_irregularity = Vec::with_capacity(n_win);
        self.window_in_contact = Vec::with_capacity(n_win);
        self
    }

    /// The same recorder keeping the contact length and peak pressure of every step of the
    /// window as well (for a track that models the contact geometry); reserves their buffers.
    pub fn with_contact_geometry(mut self) -> Self {
        let n_win = self.window_force.capacity();
        self.contact_geometry = true;
        self.window_contact_length = Vec::with_capacity(n_win);
        self.window_peak_pressure = Vec::with_capacity(n_win);
        self
    }

    /// Records step `n`.
    #[inline]
    pub fn record(&mut self, n: u64, row: TimeRow) {
        if self.schedule.due(n) {
            self.rows.push(row);
        }
        if row.t >= self.window.0 && row.t < self.window.1 {
            if self.window_force.is_empty() {
                self.window_x.0 = row.x;
                self.window_t0 = row.t;
            }
            self.window_x.1 = row.x;
            self.window_force.push(row.force);
            self.window_wheel_z.push(row.z_wheel);
            self.window_rail_acc.push(row.a_rail);
            if self.contact_geometry {
                self.window_contact_length.push(row.contact_length);
                self.window_peak_pressure.push(row.peak_pressure);
            }
            if self.excitation {
                self.window_position.push(row.x);
                self.window_irregularity.push(row.irregularity);
                self.window_in_contact.push(row.in_contact);
            }
            if row.in_contact == 0 {
                self.lost_contact_steps += 1;
            }
        }
    }
}
