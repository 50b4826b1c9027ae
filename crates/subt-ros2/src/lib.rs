//! # subt-ros2
//!
//! The ROS 2 adapter of the onboard core (`crates/subt-onboard`, which drives
//! `Navigator::step`): `subt node`, a node on the wire through ros2-client over RustDDS
//! (no ROS install), and rosbag2 MCAP files in and out. It only converts: ROS messages
//! (REP-103 ENU/FLU, REP-117 ranges) <-> the core's plain types ([`convert`], the only
//! place), and moves them ([`node`], [`pubsub`]); freshness, the stale brake, the yaw
//! setpoint, thrust normalization and the mission are the core's.
//!
//! * [`msg`]: the ROS 2 messages as serde structs in `.msg` field order (CDR layout);
//! * [`cloud`]: `sensor_msgs/PointCloud2` -> the core's point cloud (x, y, z `FLOAT32` at any
//!   offsets; malformed clouds rejected naming the field);
//! * [`settings`]: `[ros2]` (domain, distro, topics, QoS, rates);
//! * [`outputs`]: diagnostics and obstacle markers of a step;
//! * [`bag`]: rosbag2 MCAP: the scans of a bag for `subt replay --mcap`, a run as a bag for
//!   `subt sim --mcap`.
#![deny(missing_docs)]

pub mod bag;
pub mod cloud;
pub mod convert;
pub mod msg;
pub mod node;
pub mod outputs;
pub mod pubsub;
pub mod settings;

pub use node::{run, NodeRunOptions, NodeSummary};
pub use settings::{Distro, Qos, Ros2Settings};
