//! Range checks for [`RunConfig`], run once before any model is built.

use super::{RunConfig, SpeedProfile, VehicleModelKind};
use crate::config::ConfigError;

/// Upper bound on the rail element count, to refuse configs that cannot fit in memory.
const MAX_RAIL_ELEMENTS: usize = 20_000_000;

fn positive(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::range(field, v, "a finite value > 0"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::range(field, v, "a finite value >= 0"))
    }
}

/// Number of elements of size `h` in `length`, if it is a whole number (to 1e-6 relative).
pub(crate) fn whole_divisions(length: f64, h: f64) -> Option<usize> {
    let n = length / h;
    let r = n.round();
    if (n - r).abs() <= 1e-6 * n.max(1.0) {
        Some(r as usize)
    } else {
        None
    }
}

impl RunConfig {
    /// Checks every field against its documented range. Returns the first violation.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        {
            return Err(ConfigError::range(
                "name",
                format!("{:?}", self.name),
                "a non-empty name of letters, digits, '_', '-', '.'",
            ));
        }
        let r = &self.track.rail;
        positive("track.rail.youngs_modulus", r.youngs_modulus)?;
        positive("track.rail.shear_modulus", r.shear_modulus)?;
        positive("track.rail.density", r.density)?;
        positive("track.rail.area", r.area)?;
        positive("track.rail.second_moment", r.second_moment)?;
        if !(r.shear_coefficient.is_finite()
            && r.shear_coefficient > 0.0
            && r.shear_coefficient <= 1.0)
        {
            return Err(ConfigError::range(
                "track.rail.shear_coefficient",
                r.shear_coefficient,
                "(0, 1]",
            ));
        }
        non_negative("track.rail.mass_damping", r.mass_damping)?;

        let s = &self.track.support;
        positive("track.support.sleeper_spacing", s.sleeper_spacing)?;
        if !(2..=100_000).contains(&s.bays) {
            return Err(ConfigError::range(
                "track.support.bays",
                s.bays,
                "2 ..= 100000",
            ));
        }
        non_negative("track.support.overhang", s.overhang)?;
        if s.overhang > 10.0 * s.sleeper_spacing {
            return Err(ConfigError::range(
                "track.support.overhang",
                s.overhang,
                format!("0 ..= {} (10 sleeper spacings)", 10.0 * s.sleeper_spacing),
            ));
        }
        positive("track.support.pad_stiffness", s.pad_stiffness)?;
        non_negative("track.support.pad_damping", s.pad_damping)?;
        positive("track.support.sleeper_mass", s.sleeper_mass)?;
        positive("track.support.ballast_stiffness", s.ballast_stiffness)?;
        non_negative("track.support.ballast_damping", s.ballast_damping)?;
        self.track
            .plane
            .validate(s.bays as f64 * s.sleeper_spacing, s.sleeper_spacing)?;

        let h = self.track.mesh.element_size;
        positive("track.mesh.element_size", h)?;
        if h > s.sleeper_spacing {
            return Err(ConfigError::range(
                "track.mesh.element_size",
                h,
                format!("<= track.support.sleeper_spacing = {}", s.sleeper_spacing),
            ));
        }
        let per_bay = whole_divisions(s.sleeper_spacing, h).ok_or_else(|| {
            let n = (s.sleeper_spacing / h).round().max(1.0);
            ConfigError::range(
                "track.mesh.element_size",
                h,
                format!(
                    "a size that divides track.support.sleeper_spacing = {} into whole elements, e.g. {:.6e} ({} per bay)",
                    s.sleeper_spacing,
                    s.sleeper_spacing / n,
                    n
                ),
            )
        })?;
        if s.overhang > 0.0 && whole_divisions(s.overhang, h).is_none() {
            return Err(ConfigError::range(
                "track.support.overhang",
                s.overhang,
                format!("a whole multiple of track.mesh.element_size = {h}"),
            ));
        }
        let n_el = per_bay
            .saturating_mul(s.bays)
            .saturating_add(2 * (s.overhang / h).round() as usize);
        if n_el > MAX_RAIL_ELEMENTS {
            return Err(ConfigError::range(
                "track.mesh.element_size",
                h,
                format!("a size giving at most {MAX_RAIL_ELEMENTS} rail elements (this one gives {n_el})"),
            ));
        }

        positive("contact.hertz_constant", self.contact.hertz_constant)?;
        let patch = self.contact.patch_length;
        if !(patch.is_finite() && (0.0..=0.1).contains(&patch)) {
            return Err(ConfigError::range(
                "contact.patch_length",
                patch,
                "[0, 0.1] m",
            ));
        }

        let v = &self.vehicle;
        positive("vehicle.wheel_mass", v.wheel_mass)?;
        positive("vehicle.primary_stiffness", v.primary_stiffness)?;
        non_negative("vehicle.primary_damping", v.primary_damping)?;
        positive("vehicle.sprung_mass", v.sprung_mass())?;
        non_negative("vehicle.dead_force", v.dead_force())?;
        if v.model != VehicleModelKind::SingleWheel {
            let b = &v.bogie;
            positive("vehicle.bogie.frame_length", b.frame_length)?;
            if b.frame_length > 20.0 {
                return Err(ConfigError::range(
                    "vehicle.bogie.frame_length",
                    b.frame_length,
                    "(0, 20] m",
                ));
            }
            if !(b.wheel_base.is_finite() && b.wheel_base > 0.0 && b.wheel_base < b.frame_length) {
                return Err(ConfigError::range(
                    "vehicle.bogie.wheel_base",
                    b.wheel_base,
                    format!(
                        "(0, vehicle.bogie.frame_length = {}) m: the wheels sit on the frame",
                        b.frame_length
                    ),
                ));
            }
            positive("vehicle.bogie.secondary_stiffness", b.secondary_stiffness)?;
            non_negative("vehicle.bogie.secondary_damping", b.secondary_damping)?;
            positive("vehicle.bogie.frame_radius", b.frame_radius)?;
            if b.frame_radius > 1.0 {
                return Err(ConfigError::range(
                    "vehicle.bogie.frame_radius",
                    b.frame_radius,
                    "(0, 1] m",
                ));
            }
            positive("vehicle.bogie.frame_youngs_modulus", b.frame_youngs_modulus)?;
            let nu = b.frame_poisson_ratio;
            if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
                return Err(ConfigError::range(
                    "vehicle.bogie.frame_poisson_ratio",
                    nu,
                    "(-1, 0.5)",
                ));
            }
            positive("vehicle.bogie.frame_density", b.frame_density)?;
            if !(2..=1024).contains(&b.frame_elements) {
                return Err(ConfigError::range(
                    "vehicle.bogie.frame_elements",
                    b.frame_elements,
                    "2 ..= 1024",
                ));
            }
        }

        let m = &self.motion;
        positive("motion.end_time", m.end_time)?;
        non_negative("motion.speed", m.speed)?;
        if m.profile == SpeedProfile::Study {
            positive("motion.speed", m.speed)?;
            if !(m.ramp_time.is_finite() && m.ramp_time > 0.0 && m.ramp_time < m.end_time) {
                return Err(ConfigError::range(
                    "motion.ramp_time",
                    m.ramp_time,
                    format!("(0, motion.end_time = {})", m.end_time),
                ));
            }
        }
        let length = s.bays as f64 * s.sleeper_spacing;
        let x0 = self.start_x();
        if !(x0.is_finite() && (0.0..=length).contains(&x0)) {
            return Err(ConfigError::range(
                "motion.start_x",
                x0,
                format!("[0, {length}] m (the supported track, first to last sleeper)"),
            ));
        }
        let offsets = self.vehicle.wheel_offsets();
        let lead = offsets.iter().copied().fold(0.0, f64::max);
        let trail = offsets.iter().copied().fold(0.0, f64::min);
        if x0 + trail < 0.0 {
            return Err(ConfigError::range(
                "motion.start_x",
                x0,
                format!(
                    "[{:.4}, {length}] m: the trailing wheel ({trail} m from the reference) must start on the supported track",
                    -trail
                ),
            ));
        }
        let x_end = x0 + self.path_length() + lead;
        if x_end > length {
            return Err(ConfigError::range(
                "motion.start_x",
                x0,
                format!(
                    "[0, {:.4}] m: the path of {:.4} m (plus {lead} m to the leading wheel) must end on the supported track (last sleeper at {length} m); reduce motion.speed or motion.end_time, or add bays",
                    (length - self.path_length() - lead).max(0.0),
                    self.path_length()
                ),
            ));
        }

        let i = &self.integration;
        if !(i.safety_factor.is_finite() && i.safety_factor > 0.0 && i.safety_factor <= 1.0) {
            return Err(ConfigError::range(
                "integration.safety_factor",
                i.safety_factor,
                "(0, 1]",
            ));
        }
        if let Some(dt) = i.time_step {
            positive("integration.time_step", dt)?;
        }
        positive("integration.gravity_acceleration", i.gravity_acceleration)?;
        if !(1..=64).contains(&i.threads) {
            return Err(ConfigError::range(
                "integration.threads",
                i.threads,
                "1 ..= 64",
            ));
        }

        let c = &self.coupling;
        if !(c.spin_time.is_finite() && (0.0..=0.1).contains(&c.spin_time)) {
            return Err(ConfigError::range(
                "coupling.spin_time",
                c.spin_time,
                "[0, 0.1] s",
            ));
        }
        for (field, v) in [
            ("coupling.peer_timeout", c.peer_timeout),
            ("coupling.connect_timeout", c.connect_timeout),
        ] {
            if !(v.is_finite() && (0.1..=3600.0).contains(&v)) {
                return Err(ConfigError::range(field, v, "[0.1, 3600] s"));
            }
        }
        if !(c.shared_core_main_share.is_finite()
            && (0.5..=0.95).contains(&c.shared_core_main_share))
        {
            return Err(ConfigError::range(
                "coupling.shared_core_main_share",
                c.shared_core_main_share,
                "[0.5, 0.95]",
            ));
        }
        if let Some(t) = c.track_threads {
            if !(1..=64).contains(&t) {
                return Err(ConfigError::range("coupling.track_threads", t, "1 ..= 64"));
            }
        }

        self.validate_telemetry()?;

        let a = &self.analysis;
        let (w0, w1) = self.analysis_window();
        if !(w0.is_finite() && w0 >= 0.0 && w0 < m.end_time) {
            return Err(ConfigError::range(
                "analysis.window_start",
                w0,
                format!("[0, motion.end_time = {})", m.end_time),
            ));
        }
        if !(w1.is_finite() && w1 > w0 && w1 <= m.end_time) {
            return Err(ConfigError::range(
                "analysis.window_end",
                w1,
                format!(
                    "(analysis.window_start = {w0}, motion.end_time = {}]",
                    m.end_time
                ),
            ));
        }
        if !(1..=20).contains(&a.harmonics) {
            return Err(ConfigError::range(
                "analysis.harmonics",
                a.harmonics,
                "1 ..= 20",
            ));
        }
        let fc = a.high_pass_frequency;
        if !(fc.is_finite() && fc > 0.0 && fc <= 1.0e5) {
            return Err(ConfigError::range(
                "analysis.high_pass_frequency",
                fc,
                "(0, 100000]",
            ));
        }
        let [lo, hi] = a.band;
        if !(lo.is_finite() && lo >= 0.0) {
            return Err(ConfigError::range("analysis.band[0]", lo, "[0, band[1])"));
        }
        if !(hi.is_finite() && hi > lo) {
            return Err(ConfigError::range(
                "analysis.band[1]",
                hi,
                format!("(band[0] = {lo}, ∞)"),
            ));
        }

        let rc = &self.receptance;
        non_negative("receptance.frequency_min", rc.frequency_min)?;
        if !(rc.frequency_max.is_finite()
            && rc.frequency_max > rc.frequency_min
            && rc.frequency_max <= 1e5)
        {
            return Err(ConfigError::range(
                "receptance.frequency_max",
                rc.frequency_max,
                format!(
                    "(receptance.frequency_min = {}, 100000] Hz",
                    rc.frequency_min
                ),
            ));
        }
        positive("receptance.frequency_step", rc.frequency_step)?;
        let n_freq = (rc.frequency_max - rc.frequency_min) / rc.frequency_step;
        if n_freq > 1e6 {
            return Err(ConfigError::range(
                "receptance.frequency_step",
                rc.frequency_step,
                format!("a step giving at most 10^6 frequencies (this gives {n_freq:.0})"),
            ));
        }
        let length = s.bays as f64 * s.sleeper_spacing;
        for (i, &x) in rc.response_points.iter().enumerate() {
            if !(x.is_finite() && (-s.overhang..=length + s.overhang).contains(&x)) {
                return Err(ConfigError::range(
                    &format!("receptance.response_points[{i}]"),
                    x,
                    format!("[{}, {}] m (on the rail)", -s.overhang, length + s.overhang),
                ));
            }
        }
        if rc.cases.is_empty() {
            return Err(ConfigError::range(
                "receptance.cases",
                "[]",
                "one or more of \"track\", \"wheel_mass\", \"hertz\"",
            ));
        }
        positive("receptance.force_amplitude", rc.force_amplitude)?;
        for (i, &f) in rc.shape_frequencies.iter().enumerate() {
            if !(f.is_finite() && f >= rc.frequency_min && f <= rc.frequency_max) {
                return Err(ConfigError::range(
                    &format!("receptance.shape_frequencies[{i}]"),
                    f,
                    format!("[{}, {}] Hz", rc.frequency_min, rc.frequency_max),
                ));
            }
        }
        if rc.shape_plot_bays == 0 {
            return Err(ConfigError::range("receptance.shape_plot_bays", 0, ">= 1"));
        }

        let o = &self.output;
        positive("output.timeseries_rate", o.timeseries_rate)?;
        positive("output.spectrum_max_frequency", o.spectrum_max_frequency)?;
        Ok(())
    }
}

impl RunConfig {
    fn validate_telemetry(&self) -> Result<(), ConfigError> {
        let t = &self.telemetry;
        for (field, v, hi) in [
            ("telemetry.contact_rate", t.contact_rate, 1e7),
            ("telemetry.vehicle_rate", t.vehicle_rate, 1e7),
            ("telemetry.rail_profile_rate", t.rail_profile_rate, 1e6),
            ("telemetry.status_rate", t.status_rate, 1e6),
            ("telemetry.clock_rate", t.clock_rate, 1e7),
        ] {
            if !(v.is_finite() && (1.0..=hi).contains(&v)) {
                return Err(ConfigError::range(field, v, format!("[1, {hi:e}] Hz")));
            }
        }
        let l = t.rail_profile_length;
        if !(l.is_finite() && l > 0.0 && l <= 100.0) {
            return Err(ConfigError::range(
                "telemetry.rail_profile_length",
                l,
                "(0, 100] m",
            ));
        }
        if !(2..=100_000).contains(&t.rail_profile_points) {
            return Err(ConfigError::range(
                "telemetry.rail_profile_points",
                t.rail_profile_points,
                "2 ..= 100000",
            ));
        }
        let sc = t.rail_view_scale;
        if !(sc.is_finite() && (1.0..=1e6).contains(&sc)) {
            return Err(ConfigError::range(
                "telemetry.rail_view_scale",
                sc,
                "[1, 1e6]",
            ));
        }
        if !(16..=1_000_000).contains(&t.channel_capacity) {
            return Err(ConfigError::range(
                "telemetry.channel_capacity",
                t.channel_capacity,
                "16 ..= 1000000",
            ));
        }
        let r = &t.ros;
        if !valid_ros_namespace(&r.namespace) {
            return Err(ConfigError::range(
                "telemetry.ros.namespace",
                format!("{:?}", r.namespace),
                "an absolute ROS name: '/' then tokens of letters, digits and '_' separated by '/', \
                 no token starting with a digit, no trailing '/' (e.g. \"/railvib\")",
            ));
        }
        if r.domain_id > 232 {
            return Err(ConfigError::range(
                "telemetry.ros.domain_id",
                r.domain_id,
                "0 ..= 232",
            ));
        }
        if r.interfaces.is_empty() {
            return Err(ConfigError::range(
                "telemetry.ros.interfaces",
                "[]",
                "a non-empty list of IP addresses, e.g. [\"127.0.0.1\"]",
            ));
        }
        for (k, a) in r.interfaces.iter().enumerate() {
            if a.parse::<std::net::IpAddr>().is_err() {
                return Err(ConfigError::range(
                    format!("telemetry.ros.interfaces[{k}]").as_str(),
                    format!("{a:?}"),
                    "an IPv4 or IPv6 address such as \"127.0.0.1\"",
                ));
            }
        }
        if !(1..=10_000).contains(&r.depth) {
            return Err(ConfigError::range(
                "telemetry.ros.depth",
                r.depth,
                "1 ..= 10000",
            ));
        }
        Ok(())
    }
}

/// True for an absolute ROS 2 namespace such as `/railvib` or `/lab/run_1`.
fn valid_ros_namespace(ns: &str) -> bool {
    let Some(rest) = ns.strip_prefix('/') else {
        return false;
    };
    if rest.is_empty() {
        return true;
    }
    rest.split('/').all(|tok| {
        !tok.is_empty()
            && !tok.starts_with(|c: char| c.is_ascii_digit())
            && tok.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    })
}
