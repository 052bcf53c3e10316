//! ROS 2 publishing of the telemetry through ros2-client (RustDDS): one ROS node per railvib
//! process (`railvib`, `track` or `vehicle` under the configured namespace), topics
//! `<ns>/contact`, `<ns>/vehicle_state`, `<ns>/rail_profile`, `<ns>/status` and `/clock`.
//!
//! DDS is limited to the configured interfaces (loopback only by default) for discovery and
//! data. QoS never stalls the solver: publishing happens on the telemetry thread, best effort
//! by default, and a reliable writer with a full window fails (the message is counted as
//! failed) instead of waiting. Plain publishing needs no spinner.

use std::net::IpAddr;

use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::dds::{Context, Node, Publisher};
use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions, QosProfile};

use super::msgs::{Clock, ContactState, MsgType, RailProfile, RunStatus, VehicleState};
use super::{Msg, Role, TelemetryError, TelemetrySink};
use crate::config::{RosConfig, RosReliability};

fn ros_err(what: &str, e: impl std::fmt::Display) -> TelemetryError {
    TelemetryError::Ros(format!("{what}: {e}"))
}

/// Publishers of one railvib process.
pub struct RosSink {
    contact: Option<Publisher<ContactState>>,
    vehicle: Option<Publisher<VehicleState>>,
    rail: Option<Publisher<RailProfile>>,
    status: Option<Publisher<RunStatus>>,
    clock: Option<Publisher<Clock>>,
    // Dropped last: the publishers need the node and the context.
    _node: Node,
    _context: Context,
}

fn publisher<M: MsgType + 'static>(
    node: &mut Node,
    namespace: &str,
    topic: &str,
    qos: &QosProfile,
) -> Result<Publisher<M>, TelemetryError> {
    let name = if topic == "clock" {
        Name::new("/", "clock")
    } else {
        Name::new(namespace, topic)
    }
    .map_err(|e| ros_err(&format!("topic name {namespace}/{topic}"), format!("{e:?}")))?;
    let t = node
        .create_topic(&name, MessageTypeName::new(M::PACKAGE, M::NAME), qos)
        .map_err(|e| ros_err(&format!("topic {topic}"), format!("{e:?}")))?;
    node.create_publisher::<M>(&t, None)
        .map_err(|e| ros_err(&format!("publisher {topic}"), format!("{e:?}")))
}

impl RosSink {
    /// Joins DDS domain `cfg.domain_id` on `cfg.interfaces` only and creates the publishers of
    /// `role`.
    pub fn start(cfg: &RosConfig, role: Role) -> Result<Self, TelemetryError> {
        let addrs: Vec<IpAddr> = cfg
            .interfaces
            .iter()
            .map(|a| a.parse::<IpAddr>())
            .collect::<Result<_, _>>()
            .map_err(|e| ros_err("telemetry.ros.interfaces", e))?;
        let dp = DomainParticipantBuilder::new(cfg.domain_id)
            .with_only_networks(addrs)
            .build()
            .map_err(|e| ros_err("cannot join the DDS domain", format!("{e:?}")))?;
        let context = Context::from_domain_participant(dp)
            .map_err(|e| ros_err("cannot create the ROS 2 context", format!("{e:?}")))?;
        let node_name = NodeName::new(&cfg.namespace, role.node_name())
            .map_err(|e| ros_err("node name", format!("{e:?}")))?;
        let mut node = context
            .new_node(node_name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| ros_err("cannot create the ROS 2 node", format!("{e:?}")))?;
        let reliability = match cfg.reliability {
            RosReliability::BestEffort => Reliability::BestEffort,
            RosReliability::Reliable => Reliability::Reliable {
                when_full: WhenFull::Fail,
            },
        };
        let qos = QosProfile::publisher_default()
            .reliability(reliability)
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth: cfg.depth });
        let ns = cfg.namespace.as_str();
        let track = matches!(role, Role::Track | Role::Combined);
        let vehicle = matches!(role, Role::Vehicle | Role::Combined);
        Ok(Self {
            contact: track
                .then(|| publisher(&mut node, ns, "contact", &qos))
                .transpose()?,
            vehicle: vehicle
                .then(|| publisher(&mut node, ns, "vehicle_state", &qos))
                .transpose()?,
            rail: track
                .then(|| publisher(&mut node, ns, "rail_profile", &qos))
                .transpose()?,
            status: track
                .then(|| publisher(&mut node, ns, "status", &qos))
                .transpose()?,
            clock: track
                .then(|| publisher(&mut node, ns, "clock", &qos))
                .transpose()?,
            _node: node,
            _context: context,
        })
    }
}

fn put<M: MsgType>(p: &Option<Publisher<M>>, m: M) -> Result<(), TelemetryError> {
    match p {
        Some(p) => p
            .publish(m)
            .map_err(|e| ros_err(&format!("publish {}", M::NAME), e)),
        None => Ok(()),
    }
}

impl TelemetrySink for RosSink {
    fn name(&self) -> &'static str {
        "ros"
    }

    fn wants(&self, msg: &Msg<'_>) -> bool {
        match msg {
            Msg::Contact(_) => self.contact.is_some(),
            Msg::Vehicle(_) => self.vehicle.is_some(),
            Msg::Rail(_) => self.rail.is_some(),
            Msg::Status(_) => self.status.is_some(),
            Msg::Clock(_) => self.clock.is_some(),
        }
    }

    fn write(&mut self, msg: &Msg<'_>) -> Result<(), TelemetryError> {
        match *msg {
            Msg::Contact(m) => put(&self.contact, *m),
            Msg::Vehicle(m) => put(&self.vehicle, m.clone()),
            Msg::Rail(m) => put(&self.rail, m.clone()),
            Msg::Status(m) => put(&self.status, *m),
            Msg::Clock(m) => put(&self.clock, *m),
        }
    }

    fn finish(&mut self) -> Result<(), TelemetryError> {
        Ok(())
    }
}
