//! Collects the run's signals: a decimated time series for `timeseries.csv` and every step of
//! the analysis window for spectra and statistics. Buffers are reserved up front; recording
//! does not allocate.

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
}

/// One row of `vehicle.csv`: the vehicle's own signals at t_n, recorded by the vehicle node.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleRow {
    /// Time [s].
    pub t: f64,
    /// Wheel contact-point displacement [m] (z up).
    pub z_wheel: f64,
    /// Sprung-mass displacement [m].
    pub z_body: f64,
    /// Primary suspension force [N] (compression positive).
    pub primary_force: f64,
    /// Contact force applied to the wheel [N].
    pub contact_force: f64,
}

/// Decimated vehicle signals (same sampling as [`Recorder::rows`]).
#[derive(Debug, Clone, Default)]
pub struct VehicleRecorder {
    /// Every `decimation`-th step goes into `rows`.
    pub decimation: u64,
    /// Decimated rows.
    pub rows: Vec<VehicleRow>,
}

impl VehicleRecorder {
    /// A recorder for `n_steps` steps of size `dt` [s], sampling at `rate` [Hz].
    pub fn new(n_steps: u64, dt: f64, rate: f64) -> Self {
        let decimation = decimation(dt, rate);
        Self {
            decimation,
            rows: Vec::with_capacity((n_steps / decimation + 1) as usize),
        }
    }

    /// Records step `n`.
    #[inline]
    pub fn record(&mut self, n: u64, row: VehicleRow) {
        if n.is_multiple_of(self.decimation) {
            self.rows.push(row);
        }
    }

    /// Writes the rows as CSV with units in the header.
    pub fn write_csv(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        writeln!(
            w,
            "time [s],wheel_z [m],sprung_mass_z [m],primary_force [N],contact_force [N]"
        )?;
        for r in &self.rows {
            writeln!(
                w,
                "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
                r.t, r.z_wheel, r.z_body, r.primary_force, r.contact_force
            )?;
        }
        Ok(())
    }
}

/// Steps between samples for `rate` [Hz] at step `dt` [s] (at least 1).
fn decimation(dt: f64, rate: f64) -> u64 {
    ((1.0 / (rate * dt)).round() as u64).max(1)
}

/// Signal store of one wheel.
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// Every `decimation`-th step goes into `rows`.
    pub decimation: u64,
    /// Analysis window [s].
    pub window: (f64, f64),
    /// Decimated rows.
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
}

impl Recorder {
    /// A recorder for `n_steps` steps of size `dt` [s], sampling rows at `rate` [Hz], keeping
    /// every step in `window`.
    pub fn new(n_steps: u64, dt: f64, rate: f64, window: (f64, f64)) -> Self {
        let decimation = decimation(dt, rate);
        let n_rows = (n_steps / decimation + 1) as usize;
        let n_win = (((window.1 - window.0) / dt).ceil() as usize).saturating_add(2);
        Self {
            decimation,
            window,
            rows: Vec::with_capacity(n_rows),
            window_force: Vec::with_capacity(n_win),
            window_wheel_z: Vec::with_capacity(n_win),
            window_rail_acc: Vec::with_capacity(n_win),
            lost_contact_steps: 0,
            window_x: (f64::NAN, f64::NAN),
        }
    }

    /// Records step `n`.
    #[inline]
    pub fn record(&mut self, n: u64, row: TimeRow) {
        if n.is_multiple_of(self.decimation) {
            self.rows.push(row);
        }
        if row.t >= self.window.0 && row.t < self.window.1 {
            if self.window_force.is_empty() {
                self.window_x.0 = row.x;
            }
            self.window_x.1 = row.x;
            self.window_force.push(row.force);
            self.window_wheel_z.push(row.z_wheel);
            self.window_rail_acc.push(row.a_rail);
            if row.in_contact == 0 {
                self.lost_contact_steps += 1;
            }
        }
    }
}
