//! `subt replay --mcap BAG`: the scans of a rosbag2 MCAP (`crates/subt-ros2/src/bag/read.rs`)
//! for the replay of `replay.rs`, which writes the same CSV as for `--carmen`.

use std::path::PathBuf;

use anyhow::Context;
use subt_logs::LoggedScan;
use subt_ros2::bag::{read_scans, ScanTopics};

/// The `--mcap` options of `subt replay`.
#[derive(clap::Args, Debug)]
pub struct McapArgs {
    /// rosbag2 MCAP to replay (an `.mcap` file or the bag's directory): its LaserScan messages.
    #[arg(long, value_name = "BAG.mcap")]
    pub mcap: Option<PathBuf>,
    /// MCAP only: the `sensor_msgs/LaserScan` topic.
    #[arg(long, value_name = "TOPIC", default_value = "/scan", requires = "mcap")]
    pub scan_topic: String,
    /// MCAP only: the `sensor_msgs/Imu` topic of the gyro (default: the bag's only Imu topic).
    #[arg(long, value_name = "TOPIC", requires = "mcap")]
    pub imu_topic: Option<String>,
    /// MCAP only: the `nav_msgs/Odometry` topic of the pose, and of the gyro without an Imu
    /// topic (default: the bag's only Odometry topic).
    #[arg(long, value_name = "TOPIC", requires = "mcap")]
    pub odom_topic: Option<String>,
    /// MCAP only: an upward `sensor_msgs/Range` topic (`z+`).
    #[arg(long, value_name = "TOPIC", requires = "mcap")]
    pub range_up_topic: Option<String>,
}

/// The scans of the bag and a description of the source for the summary.
pub fn load(args: &McapArgs) -> anyhow::Result<Option<(Vec<LoggedScan>, String)>> {
    let Some(path) = &args.mcap else {
        return Ok(None);
    };
    let topics = ScanTopics {
        scan: args.scan_topic.clone(),
        imu: args.imu_topic.clone(),
        odom: args.odom_topic.clone(),
        range_up: args.range_up_topic.clone(),
    };
    let bag = read_scans(path, &topics).with_context(|| format!("in rosbag2 MCAP {}", path.display()))?;
    let source = format!(
        "{} (rosbag2 MCAP, {}; gyro from {}, pose from {})",
        path.display(),
        topics.scan,
        bag.imu_topic
            .as_deref()
            .or(bag.odom_topic.as_deref())
            .unwrap_or("nothing"),
        bag.odom_topic.as_deref().unwrap_or("nothing"),
    );
    Ok(Some((bag.scans, source)))
}
