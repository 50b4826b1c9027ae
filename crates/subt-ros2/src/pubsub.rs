//! The node's subscriptions and publishers: topic names and QoS from `[ros2]`
//! (`crate::settings`), type names as ROS 2 puts them on the wire (`rt/<topic>`,
//! `pkg::msg::dds_::Type_`, via ros2-client), and the distro-dependent layout of
//! `sensor_msgs/Range` behind one type.

use ros2_client::dds::rustdds::Topic;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{MessageTypeName, Node, Publisher, QosProfile, ReadResult, Subscription};
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::msg::{
    AttitudeTarget, DiagnosticArray, Imu, LaserScan, MarkerArray, MavrosState, PointCloud2, RangeHumble,
    RangeJazzy, RosType, StringMsg, TwistStamped,
};
use crate::node::topic_name;
use crate::settings::{Distro, Qos, Ros2Settings};

/// The ros2-client QoS profile of a `[ros2.qos]` value.
pub fn qos_profile(q: Qos, depth: usize) -> QosProfile {
    let base = QosProfile::subscription_default().history(History::KeepLast { depth });
    match q {
        Qos::BestEffort => base.reliability_best_effort().durability(Durability::Volatile),
        Qos::Reliable => base
            .reliability_reliable(WhenFull::DEFAULT)
            .durability(Durability::Volatile),
        Qos::TransientLocal => base
            .reliability_reliable(WhenFull::DEFAULT)
            .durability(Durability::TransientLocal),
    }
}

/// The topic `name` (settings key `field`) of type `M` with its QoS profile: what a
/// subscription and a publication both start from.
fn ros_topic<M: RosType>(
    node: &mut Node,
    field: &str,
    name: &str,
    qos: Qos,
    depth: usize,
) -> anyhow::Result<(Topic, QosProfile)> {
    let profile = qos_profile(qos, depth);
    let topic = node
        .create_topic(
            &topic_name(field, name)?,
            MessageTypeName::new(M::PACKAGE, M::NAME),
            &profile,
        )
        .map_err(|e| anyhow::anyhow!("creating topic {name}: {e:?}"))?;
    Ok((topic, profile))
}

fn subscribe<M: RosType + DeserializeOwned + 'static>(
    node: &mut Node,
    field: &str,
    name: &str,
    qos: Qos,
    depth: usize,
) -> anyhow::Result<Subscription<M>> {
    let (topic, profile) = ros_topic::<M>(node, field, name, qos, depth)?;
    node.create_subscription::<M>(&topic, Some(profile))
        .map_err(|e| anyhow::anyhow!("subscribing to {name}: {e:?}"))
}

fn advertise<M: RosType + Serialize>(
    node: &mut Node,
    field: &str,
    name: &str,
    qos: Qos,
    depth: usize,
) -> anyhow::Result<Publisher<M>> {
    let (topic, profile) = ros_topic::<M>(node, field, name, qos, depth)?;
    node.create_publisher::<M>(&topic, Some(profile))
        .map_err(|e| anyhow::anyhow!("advertising {name}: {e:?}"))
}

/// A `sensor_msgs/Range` subscription in the distro's layout.
pub enum RangeSub {
    /// Humble (no `variance`).
    Humble(Subscription<RangeHumble>),
    /// Iron and later.
    Jazzy(Subscription<RangeJazzy>),
}

impl RangeSub {
    /// The next reading, as the common (Humble) fields.
    pub fn take(&self) -> ReadResult<Option<RangeHumble>> {
        match self {
            RangeSub::Humble(s) => Ok(s.take()?.map(|(m, _)| m)),
            RangeSub::Jazzy(s) => Ok(s.take()?.map(|(m, _)| m.into())),
        }
    }
}

/// The node's inputs.
pub struct Subs {
    /// `sensor_msgs/LaserScan`.
    pub scan: Subscription<LaserScan>,
    /// `sensor_msgs/PointCloud2` (3D lidar).
    pub cloud: Subscription<PointCloud2>,
    /// Upward `sensor_msgs/Range`.
    pub range_up: RangeSub,
    /// Downward `sensor_msgs/Range`.
    pub range_down: RangeSub,
    /// `sensor_msgs/Imu`.
    pub imu: Subscription<Imu>,
    /// `geometry_msgs/TwistStamped` (body FLU).
    pub velocity: Subscription<TwistStamped>,
    /// `std_msgs/String` commands.
    pub command: Subscription<StringMsg>,
    /// `mavros_msgs/State`.
    pub state: Subscription<MavrosState>,
}

impl Subs {
    /// Subscribes to every input.
    pub fn create(node: &mut Node, ros: &Ros2Settings) -> anyhow::Result<Self> {
        let (t, q, d) = (&ros.topics, &ros.qos, ros.history_depth);
        let mut range = |field: &str, name: &str, qos: Qos| -> anyhow::Result<RangeSub> {
            Ok(match ros.distro {
                Distro::Humble => RangeSub::Humble(subscribe(node, field, name, qos, d)?),
                Distro::Jazzy => RangeSub::Jazzy(subscribe(node, field, name, qos, d)?),
            })
        };
        let range_up = range("range_up", &t.range_up, q.range_up)?;
        let range_down = range("range_down", &t.range_down, q.range_down)?;
        Ok(Subs {
            scan: subscribe(node, "scan", &t.scan, q.scan, d)?,
            cloud: subscribe(node, "cloud", &t.cloud, q.cloud, d)?,
            range_up,
            range_down,
            imu: subscribe(node, "imu", &t.imu, q.imu, d)?,
            velocity: subscribe(node, "velocity", &t.velocity, q.velocity, d)?,
            command: subscribe(node, "command", &t.command, q.command, d.max(10))?,
            state: subscribe(node, "state", &t.state, q.state, d)?,
        })
    }
}

/// The node's outputs.
pub struct Pubs {
    /// `mavros_msgs/AttitudeTarget`.
    pub attitude: Publisher<AttitudeTarget>,
    /// `diagnostic_msgs/DiagnosticArray`.
    pub diagnostics: Publisher<DiagnosticArray>,
    /// `visualization_msgs/MarkerArray`.
    pub obstacles: Publisher<MarkerArray>,
}

impl Pubs {
    /// Advertises every output.
    pub fn create(node: &mut Node, ros: &Ros2Settings) -> anyhow::Result<Self> {
        let (t, q, d) = (&ros.topics, &ros.qos, ros.history_depth);
        Ok(Pubs {
            attitude: advertise(node, "attitude_target", &t.attitude_target, q.attitude_target, d)?,
            diagnostics: advertise(node, "diagnostics", &t.diagnostics, q.diagnostics, d)?,
            obstacles: advertise(node, "obstacles", &t.obstacles, q.obstacles, d)?,
        })
    }
}
