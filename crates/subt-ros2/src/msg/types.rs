//! [`RosType`]: each message's ROS 2 package and type name.

use super::cloud::PointCloud2;
use super::common::{Odometry, PathMsg, StringMsg, TfMessage, TwistStamped};
use super::diag::{DiagnosticArray, MarkerArray};
use super::sensor::{AttitudeTarget, Imu, LaserScan, MavrosState, RangeHumble, RangeJazzy};

/// A ROS 2 message type: `PACKAGE/msg/NAME`.
pub trait RosType {
    /// The package (`sensor_msgs`).
    const PACKAGE: &'static str;
    /// The type (`LaserScan`).
    const NAME: &'static str;

    /// `pkg/msg/Type`, as rosbag2 and MCAP name it.
    fn ros_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }

    /// `pkg::msg::dds_::Type_`, the DDS type name on the wire.
    fn dds_name() -> String {
        format!("{}::msg::dds_::{}_", Self::PACKAGE, Self::NAME)
    }
}

macro_rules! ros_type {
    ($t:ty, $pkg:literal, $name:literal) => {
        impl RosType for $t {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
        }
    };
}

ros_type!(LaserScan, "sensor_msgs", "LaserScan");
ros_type!(PointCloud2, "sensor_msgs", "PointCloud2");
ros_type!(RangeHumble, "sensor_msgs", "Range");
ros_type!(RangeJazzy, "sensor_msgs", "Range");
ros_type!(Imu, "sensor_msgs", "Imu");
ros_type!(TwistStamped, "geometry_msgs", "TwistStamped");
ros_type!(StringMsg, "std_msgs", "String");
ros_type!(MavrosState, "mavros_msgs", "State");
ros_type!(AttitudeTarget, "mavros_msgs", "AttitudeTarget");
ros_type!(DiagnosticArray, "diagnostic_msgs", "DiagnosticArray");
ros_type!(MarkerArray, "visualization_msgs", "MarkerArray");
ros_type!(TfMessage, "tf2_msgs", "TFMessage");
ros_type!(PathMsg, "nav_msgs", "Path");
ros_type!(Odometry, "nav_msgs", "Odometry");
