//! The DDS side of the ROS 2 processes (feature `ros2`): one participant per
//! process over `ros2-client` (RustDDS), topics by their ROS names and
//! types, the QoS of each topic, and CDR encoding of the message types.

use std::net::IpAddr;
use std::time::Duration;

use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::dds::{Context, Node, Publisher, Subscription};
use ros2_client::names::{MessageTypeName, Name, NodeName};
use ros2_client::node_options::NodeOptions;
use ros2_client::qos::{Durability, History, QosProfile, Reliability, WhenFull};
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::ros::RosError;

/// Where a process meets its DDS peers.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DdsOptions {
    /// DDS domain (ROS_DOMAIN_ID).
    pub domain: u16,
    /// Only these local addresses are used for discovery and traffic (none:
    /// every interface, as ROS 2 does).
    pub networks: Vec<IpAddr>,
}

/// The QoS of a topic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TopicQos {
    /// Reliable, keep-last 1, volatile: hold and goal, republished steadily.
    Latest,
    /// Reliable, keep-last 1, transient-local: the plan, for late joiners.
    Latched,
    /// Best-effort, keep-last 10: what a reader of odometry asks for (it
    /// matches reliable and best-effort writers alike).
    Sensor,
    /// Reliable, keep-last 10, volatile: what the simulated robot writes.
    Stream,
}

impl TopicQos {
    fn profile(self) -> QosProfile {
        let reliable = Reliability::Reliable {
            when_full: WhenFull::Wait(Duration::from_millis(20)),
        };
        let base = QosProfile::publisher_default();
        match self {
            TopicQos::Latest => base
                .reliability(reliable)
                .history(History::KeepLast { depth: 1 })
                .durability(Durability::Volatile),
            TopicQos::Latched => base
                .reliability(reliable)
                .history(History::KeepLast { depth: 1 })
                .durability(Durability::TransientLocal),
            TopicQos::Sensor => base
                .reliability(Reliability::BestEffort)
                .history(History::KeepLast { depth: 10 })
                .durability(Durability::Volatile),
            TopicQos::Stream => base
                .reliability(reliable)
                .history(History::KeepLast { depth: 10 })
                .durability(Durability::Volatile),
        }
    }
}

fn dds(what: impl Into<String>) -> impl FnOnce(String) -> RosError {
    let what = what.into();
    move |problem| RosError::Dds { what, problem }
}

/// One process's DDS participant and ROS 2 node.
pub struct RosNode {
    node: Node,
    _context: Context,
}

impl RosNode {
    /// Joins the domain as node `name` (a ROS name token).
    pub fn new(name: &str, opts: &DdsOptions) -> Result<RosNode, RosError> {
        let mut builder = DomainParticipantBuilder::new(opts.domain);
        if !opts.networks.is_empty() {
            builder = builder.with_only_networks(opts.networks.iter().copied());
        }
        let participant = builder
            .build()
            .map_err(|e| dds(format!("joining DDS domain {}", opts.domain))(format!("{e:?}")))?;
        let context = Context::from_domain_participant(participant)
            .map_err(|e| dds("creating the ROS 2 context")(format!("{e:?}")))?;
        let node_name = NodeName::new("/", name).map_err(|e| RosError::BadName {
            what: "node name".into(),
            name: name.into(),
            problem: format!("{e:?}"),
        })?;
        // No spinner runs: rosout and the parameter services would need one.
        let options = NodeOptions::new()
            .enable_rosout(false)
            .start_parameter_services(false);
        let node = context
            .new_node(node_name, options)
            .map_err(|e| dds(format!("creating ROS 2 node {name}"))(format!("{e:?}")))?;
        Ok(RosNode {
            node,
            _context: context,
        })
    }

    fn topic(
        &mut self,
        name: &str,
        ty: (&str, &str),
        qos: TopicQos,
    ) -> Result<ros2_client::dds::rustdds::Topic, RosError> {
        let ros_name = parse_name(name)?;
        self.node
            .create_topic(&ros_name, MessageTypeName::new(ty.0, ty.1), &qos.profile())
            .map_err(|e| dds(format!("creating topic {name}"))(format!("{e:?}")))
    }

    /// A writer of `ty` (`(package, type)`) on topic `name`.
    pub fn publisher<M: Serialize>(
        &mut self,
        name: &str,
        ty: (&str, &str),
        qos: TopicQos,
    ) -> Result<Publisher<M>, RosError> {
        let topic = self.topic(name, ty, qos)?;
        self.node
            .create_publisher(&topic, Some(qos.profile()))
            .map_err(|e| dds(format!("creating a writer on {name}"))(format!("{e:?}")))
    }

    /// A reader of `ty` on topic `name`.
    pub fn subscription<M: DeserializeOwned + 'static>(
        &mut self,
        name: &str,
        ty: (&str, &str),
        qos: TopicQos,
    ) -> Result<Subscription<M>, RosError> {
        let topic = self.topic(name, ty, qos)?;
        self.node
            .create_subscription(&topic, Some(qos.profile()))
            .map_err(|e| dds(format!("creating a reader on {name}"))(format!("{e:?}")))
    }
}

/// A full ROS name (`/r1/paracord/goal`), checked.
pub fn parse_name(name: &str) -> Result<Name, RosError> {
    Name::parse(name).map_err(|e| RosError::BadName {
        what: "topic".into(),
        name: name.into(),
        problem: format!("{e:?}"),
    })
}

/// Publishes `msg`, naming the topic if it fails.
pub fn publish<M: Serialize>(p: &Publisher<M>, topic: &str, msg: M) -> Result<(), RosError> {
    p.publish(msg)
        .map_err(|e| dds(format!("publishing on {topic}"))(e.to_string()))
}

/// The CDR bytes of `msg` as DDS sends them (little endian, after the
/// 4-byte encapsulation header, which is not included).
pub fn cdr_bytes<M: Serialize>(msg: &M) -> Result<Vec<u8>, RosError> {
    use ros2_client::dds::rustdds::no_key::SerializerAdapter;
    use ros2_client::dds::rustdds::CDRSerializerAdapter;
    CDRSerializerAdapter::<M>::to_bytes(msg)
        .map(|b| b.to_vec())
        .map_err(|e| dds("encoding a message")(format!("{e:?}")))
}

/// Decodes CDR bytes (little endian, without the encapsulation header).
pub fn from_cdr<M: DeserializeOwned + 'static>(bytes: &[u8]) -> Result<M, RosError> {
    use ros2_client::dds::rustdds::no_key::DeserializerAdapter;
    use ros2_client::dds::rustdds::CDRDeserializerAdapter;
    use ros2_client::dds::rustdds::RepresentationIdentifier;
    CDRDeserializerAdapter::<M>::from_bytes(bytes, RepresentationIdentifier::CDR_LE)
        .map_err(|e| dds("decoding a message")(format!("{e:?}")))
}

/// The ROS 2 types the processes use, as `(package, type)`.
pub mod types {
    /// `geometry_msgs/msg/PoseStamped`.
    pub const POSE_STAMPED: (&str, &str) = ("geometry_msgs", "PoseStamped");
    /// `std_msgs/msg/Bool`.
    pub const BOOL: (&str, &str) = ("std_msgs", "Bool");
    /// `nav_msgs/msg/Path`.
    pub const PATH: (&str, &str) = ("nav_msgs", "Path");
    /// `nav_msgs/msg/Odometry`.
    pub const ODOMETRY: (&str, &str) = ("nav_msgs", "Odometry");
}
