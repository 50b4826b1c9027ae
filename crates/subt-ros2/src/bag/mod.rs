//! rosbag2 in MCAP storage (the default storage since ROS 2 Iron): the scans of a bag for
//! `subt replay --mcap` ([`read`]), and a simulated run as a bag for `subt sim --mcap`
//! ([`write`]). Messages are CDR with the 4-byte encapsulation header ([`cdr`]), channels
//! carry the `ros2msg` schema of their type ([`schemas`]), as `ros2 bag record` writes them.

pub mod cdr;
mod chunks;
pub mod read;
pub mod schemas;
pub mod write;

pub use read::{read_scans, BagScans, ScanTopics};
pub use write::{BagWriter, Channel};
