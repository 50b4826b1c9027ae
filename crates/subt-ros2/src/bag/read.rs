//! The scans of a rosbag2 MCAP for `subt replay --mcap`: every `sensor_msgs/LaserScan` of the
//! scan topic becomes one `subt_logs::LoggedScan` (`crates/subt-logs/src/lib.rs`), with the
//! scan's f32 fields widened as `crate::convert` does (fractions of pi, shortest decimals), the
//! gyro z rate of the latest `sensor_msgs/Imu` (or, without one, `nav_msgs/Odometry`'s
//! twist) at or before it, the pose of the latest Odometry, and the latest upward
//! `sensor_msgs/Range` when a topic is given. Time stamps: the header stamp when set, else the
//! bag's log time.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;
use subt_logs::{LaserScan as CoreScan, LoggedScan, Pose2};

use crate::bag::cdr::decode;
use crate::convert::{range_reading, rpy_from_quaternion, scan_header, widen_decimal_f32};
use crate::msg::{Imu, LaserScan, Odometry, RangeHumble, RosType};

/// Which topics to read; `None` for the IMU and odometry: the bag's only topic of that type,
/// if it has exactly one.
#[derive(Debug, Clone)]
pub struct ScanTopics {
    /// `sensor_msgs/LaserScan` topic.
    pub scan: String,
    /// `sensor_msgs/Imu` topic (the gyro).
    pub imu: Option<String>,
    /// `nav_msgs/Odometry` topic (pose; the gyro without an IMU).
    pub odom: Option<String>,
    /// Upward `sensor_msgs/Range` topic (`z+`), if any.
    pub range_up: Option<String>,
}

impl Default for ScanTopics {
    fn default() -> Self {
        ScanTopics {
            scan: "/scan".into(),
            imu: None,
            odom: None,
            range_up: None,
        }
    }
}

/// What [`read_scans`] found.
#[derive(Debug, Clone)]
pub struct BagScans {
    /// The scans in log-time order.
    pub scans: Vec<LoggedScan>,
    /// The IMU topic the gyro came from.
    pub imu_topic: Option<String>,
    /// The odometry topic the poses came from.
    pub odom_topic: Option<String>,
    /// Every topic of the bag with its type and message count.
    pub topics: Vec<(String, String, usize)>,
}

fn stamp_s(sec: i32, nanosec: u32, log_time_ns: u64) -> f64 {
    if sec > 0 || nanosec > 0 {
        f64::from(sec) + f64::from(nanosec) * 1e-9
    } else {
        log_time_ns as f64 * 1e-9
    }
}

fn sorted<T>(mut v: Vec<(f64, T)>) -> Vec<(f64, T)> {
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// The latest `(t, value)` at or before `t`, in a time-sorted list.
fn latest<T: Copy>(list: &[(f64, T)], t: f64) -> Option<T> {
    let i = list.partition_point(|(ti, _)| *ti <= t);
    i.checked_sub(1).map(|i| list[i].1)
}

/// Walks every record of an MCAP file (chunks unpacked) with a record-length limit, so that
/// a corrupt length or chunk size is an error instead of an allocation of what the field
/// claims (mcap's `MessageStream` sets no limit: a flipped byte aborted the process). The
/// limit, 64 times the file but within 16 MiB..1 GiB, is far above any real chunk. Run after
/// `chunks::check_uncompressed_chunks` (the reader's own gap).
fn check_record_lengths(bytes: &[u8]) -> anyhow::Result<()> {
    use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let limit = bytes.len().saturating_mul(64).clamp(16 << 20, 1 << 30);
    let mut reader =
        LinearReader::new_with_options(LinearReaderOptions::default().with_record_length_limit(limit));
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        if let LinearReadEvent::ReadRequest(need) = event? {
            let n = need.min(rest.len());
            reader.insert(n).copy_from_slice(&rest[..n]);
            reader.notify_read(n);
            rest = &rest[n..];
        }
    }
    Ok(())
}

/// Reads the scans of `path` (an `.mcap` file, or a rosbag2 directory holding one).
pub fn read_scans(path: &Path, topics: &ScanTopics) -> anyhow::Result<BagScans> {
    let file = if path.is_dir() {
        let mut found: Vec<_> = std::fs::read_dir(path)
            .with_context(|| format!("listing {}", path.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
            .collect();
        found.sort();
        anyhow::ensure!(
            found.len() == 1,
            "{} must hold exactly one .mcap file, it has {}",
            path.display(),
            found.len()
        );
        found.remove(0)
    } else {
        path.to_path_buf()
    };
    let bytes = std::fs::read(&file).with_context(|| format!("reading {}", file.display()))?;
    super::chunks::check_uncompressed_chunks(&bytes)
        .and_then(|()| check_record_lengths(&bytes))
        .with_context(|| format!("{} is not a readable MCAP file", file.display()))?;
    let stream = mcap::MessageStream::new(&bytes)
        .with_context(|| format!("{} is not an MCAP file", file.display()))?;

    // topic -> (type, count); the payloads of the topics read, by time
    let mut seen: BTreeMap<String, (String, usize)> = BTreeMap::new();
    let mut raw: BTreeMap<String, Vec<(u64, usize, Vec<u8>)>> = BTreeMap::new();
    for (k, m) in stream.enumerate() {
        let m = m.with_context(|| format!("message {} of {}", k + 1, file.display()))?;
        let ty = m
            .channel
            .schema
            .as_ref()
            .map_or(String::new(), |s| s.name.clone());
        anyhow::ensure!(
            m.channel.message_encoding == "cdr",
            "topic {} of {} is encoded as `{}`, not cdr (not a rosbag2 bag?)",
            m.channel.topic,
            file.display(),
            m.channel.message_encoding
        );
        seen.entry(m.channel.topic.clone()).or_insert((ty, 0)).1 += 1;
        raw.entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, k + 1, m.data.into_owned()));
    }
    let only = |ty: String| -> Option<String> {
        let of: Vec<&String> = seen
            .iter()
            .filter(|(_, (t, _))| *t == ty)
            .map(|(n, _)| n)
            .collect();
        (of.len() == 1).then(|| of[0].clone())
    };
    let check_type = |topic: &str, ty: String| -> anyhow::Result<()> {
        match seen.get(topic) {
            None => anyhow::bail!(
                "{} has no topic {topic}; it has: {}",
                file.display(),
                seen.iter()
                    .map(|(n, (t, _))| format!("{n} ({t})"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Some((t, _)) if *t != ty => anyhow::bail!("topic {topic} of {} is {t}, not {ty}", file.display()),
            _ => Ok(()),
        }
    };
    check_type(&topics.scan, LaserScan::ros_name())?;
    let imu_topic = match &topics.imu {
        Some(t) => {
            check_type(t, Imu::ros_name())?;
            Some(t.clone())
        }
        None => only(Imu::ros_name()),
    };
    let odom_topic = match &topics.odom {
        Some(t) => {
            check_type(t, Odometry::ros_name())?;
            Some(t.clone())
        }
        None => only(Odometry::ros_name()),
    };
    if let Some(t) = &topics.range_up {
        check_type(t, RangeHumble::ros_name())?;
    }
    let mut take = |t: &Option<String>| t.as_ref().and_then(|t| raw.remove(t)).unwrap_or_default();
    let (imu_raw, odom_raw, up_raw) = (take(&imu_topic), take(&odom_topic), take(&topics.range_up));
    let scan_raw = raw.remove(&topics.scan).unwrap_or_default();
    let ctx = |topic: &str, k: usize| format!("message {k} of {} (topic {topic})", file.display());

    let mut gyro: Vec<(f64, f64)> = Vec::new();
    for (lt, k, d) in &imu_raw {
        let m: Imu = decode(d).with_context(|| ctx(imu_topic.as_deref().unwrap_or(""), *k))?;
        gyro.push((
            stamp_s(m.header.stamp.sec, m.header.stamp.nanosec, *lt),
            m.angular_velocity.z,
        ));
    }
    let mut poses: Vec<(f64, Pose2)> = Vec::new();
    for (lt, k, d) in &odom_raw {
        let m: Odometry = decode(d).with_context(|| ctx(odom_topic.as_deref().unwrap_or(""), *k))?;
        let t = stamp_s(m.header.stamp.sec, m.header.stamp.nanosec, *lt);
        if imu_topic.is_none() {
            gyro.push((t, m.twist.0.angular.z));
        }
        if let Some((_, _, yaw)) = rpy_from_quaternion(&m.pose.0.orientation) {
            let p = m.pose.0.position;
            poses.push((
                t,
                Pose2 {
                    x_m: p.x,
                    y_m: p.y,
                    yaw_rad: yaw,
                },
            ));
        }
    }
    let mut ups = Vec::new();
    for (lt, k, d) in &up_raw {
        let m: RangeHumble = decode(d).with_context(|| ctx(topics.range_up.as_deref().unwrap_or(""), *k))?;
        let t = stamp_s(m.header.stamp.sec, m.header.stamp.nanosec, *lt);
        ups.push((t, range_reading(m.range, m.min_range, m.max_range)));
    }
    let (gyro, poses, ups) = (sorted(gyro), sorted(poses), sorted(ups));

    let mut scans = Vec::with_capacity(scan_raw.len());
    for (lt, k, d) in &scan_raw {
        let m: LaserScan = decode(d).with_context(|| ctx(&topics.scan, *k))?;
        let t = stamp_s(m.header.stamp.sec, m.header.stamp.nanosec, *lt);
        let h = scan_header(&m);
        scans.push(LoggedScan {
            line: *k,
            time_s: Some(t),
            pose: latest(&poses, t),
            yaw_rate_rps: latest(&gyro, t),
            upward: latest(&ups, t),
            scan: CoreScan {
                angle_min_rad: h.angle_min_rad,
                angle_increment_rad: h.angle_increment_rad,
                range_min_m: h.range_min_m,
                range_max_m: h.range_max_m,
                ranges: m.ranges.iter().map(|r| widen_decimal_f32(*r)).collect(),
            },
        });
    }
    scans.sort_by(|a, b| a.time_s.unwrap_or(0.0).total_cmp(&b.time_s.unwrap_or(0.0)));
    Ok(BagScans {
        scans,
        imu_topic,
        odom_topic,
        topics: seen.into_iter().map(|(n, (t, c))| (n, t, c)).collect(),
    })
}
