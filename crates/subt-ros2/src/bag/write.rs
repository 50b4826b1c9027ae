//! [`BagWriter`]: a rosbag2 MCAP file (profile `ros2`, CDR messages, `ros2msg` schemas,
//! zstd chunks, as `ros2 bag record` writes it), so that `ros2 bag play` and Foxglove open it.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use anyhow::Context;
use serde::Serialize;

use crate::bag::cdr::encode;
use crate::msg::RosType;

/// The QoS rosbag2 records for a channel (reliable, volatile, keep last), as YAML.
const OFFERED_QOS: &str = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n  avoid_ros_namespace_conventions: false\n";

/// A rosbag2 MCAP being written.
pub struct BagWriter {
    writer: mcap::Writer<BufWriter<File>>,
    sequence: u32,
    count: u64,
}

/// A channel of a [`BagWriter`] (one topic of one type).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channel(u16);

fn nanos(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}

impl BagWriter {
    /// Creates `path`.
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        let f = File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("subt-ros2 ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .create(BufWriter::new(f))
            .with_context(|| format!("starting the MCAP file {}", path.display()))?;
        Ok(BagWriter {
            writer,
            sequence: 0,
            count: 0,
        })
    }

    /// Adds the topic `topic` of type `M` with its `ros2msg` schema text.
    pub fn channel<M: RosType>(&mut self, topic: &str, schema: &str) -> anyhow::Result<Channel> {
        let schema_id = self
            .writer
            .add_schema(&M::ros_name(), "ros2msg", schema.as_bytes())
            .context("adding an MCAP schema")?;
        let metadata = BTreeMap::from([("offered_qos_profiles".to_string(), OFFERED_QOS.to_string())]);
        let id = self
            .writer
            .add_channel(schema_id, topic, "cdr", &metadata)
            .with_context(|| format!("adding the MCAP channel {topic}"))?;
        Ok(Channel(id))
    }

    /// Writes `m` on `channel` at `t_s` (log and publish time).
    pub fn write<M: Serialize>(&mut self, channel: Channel, t_s: f64, m: &M) -> anyhow::Result<()> {
        let data = encode(m)?;
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: channel.0,
                    sequence: self.sequence,
                    log_time: nanos(t_s),
                    publish_time: nanos(t_s),
                },
                &data,
            )
            .context("writing an MCAP message")?;
        self.count += 1;
        Ok(())
    }

    /// Messages written so far.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Writes the summary and closes the file.
    pub fn finish(mut self) -> anyhow::Result<()> {
        self.writer.finish().context("finishing the MCAP file")?;
        Ok(())
    }
}
