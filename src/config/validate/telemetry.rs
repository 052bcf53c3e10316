//! `[telemetry]` and `[telemetry.ros]`.

use crate::config::{ConfigError, RosConfig, TelemetryConfig};

impl TelemetryConfig {
    /// Checks every `telemetry` field against its documented range, then `telemetry.ros`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (field, v, hi) in [
            ("telemetry.contact_rate", self.contact_rate, 1e7),
            ("telemetry.vehicle_rate", self.vehicle_rate, 1e7),
            ("telemetry.rail_profile_rate", self.rail_profile_rate, 1e6),
            ("telemetry.status_rate", self.status_rate, 1e6),
            ("telemetry.clock_rate", self.clock_rate, 1e7),
        ] {
            if !(v.is_finite() && (1.0..=hi).contains(&v)) {
                return Err(ConfigError::range(field, v, format!("[1, {hi:e}] Hz")));
            }
        }
        let l = self.rail_profile_length;
        if !(l.is_finite() && l > 0.0 && l <= 100.0) {
            return Err(ConfigError::range(
                "telemetry.rail_profile_length",
                l,
                "(0, 100] m",
            ));
        }
        if !(2..=100_000).contains(&self.rail_profile_points) {
            return Err(ConfigError::range(
                "telemetry.rail_profile_points",
                self.rail_profile_points,
                "2 ..= 100000",
            ));
        }
        let sc = self.rail_view_scale;
        if !(sc.is_finite() && (1.0..=1e6).contains(&sc)) {
            return Err(ConfigError::range(
                "telemetry.rail_view_scale",
                sc,
                "[1, 1e6]",
            ));
        }
        if !(16..=1_000_000).contains(&self.channel_capacity) {
            return Err(ConfigError::range(
                "telemetry.channel_capacity",
                self.channel_capacity,
                "16 ..= 1000000",
            ));
        }
        self.ros.validate()
    }
}

impl RosConfig {
    /// Checks every `telemetry.ros` field: the namespace an absolute ROS name, the domain,
    /// a non-empty list of IP addresses, the history depth.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !valid_ros_namespace(&self.namespace) {
            return Err(ConfigError::range(
                "telemetry.ros.namespace",
                format!("{:?}", self.namespace),
                "an absolute ROS name: '/' then tokens of letters, digits and '_' separated by '/', \
                 no token starting with a digit, no trailing '/' (e.g. \"/railvib\")",
            ));
        }
        if self.domain_id > 232 {
            return Err(ConfigError::range(
                "telemetry.ros.domain_id",
                self.domain_id,
                "0 ..= 232",
            ));
        }
        if self.interfaces.is_empty() {
            return Err(ConfigError::range(
                "telemetry.ros.interfaces",
                "[]",
                "a non-empty list of IP addresses, e.g. [\"127.0.0.1\"]",
            ));
        }
        for (k, a) in self.interfaces.iter().enumerate() {
            if a.parse::<std::net::IpAddr>().is_err() {
                return Err(ConfigError::range(
                    format!("telemetry.ros.interfaces[{k}]").as_str(),
                    format!("{a:?}"),
                    "an IPv4 or IPv6 address such as \"127.0.0.1\"",
                ));
            }
        }
        if !(1..=10_000).contains(&self.depth) {
            return Err(ConfigError::range(
                "telemetry.ros.depth",
                self.depth,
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
