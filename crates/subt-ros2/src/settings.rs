//! `[ros2]`: the node's domain, distro, topic names, QoS per topic and rates.
//!
//! ```toml
//! [ros2]
//! domain_id = 7               # default: ROS_DOMAIN_ID, else 0
//! distro = "humble"           # or "jazzy": the sensor_msgs/Range layouts differ
//! [ros2.topics]
//! scan = "/front_lidar/scan"  # remap
//! [ros2.qos]
//! scan = "reliable"           # best-effort | reliable | transient-local
//! ```
//!
//! The 3D lidar's `sensor_msgs/PointCloud2` (`topics.cloud`, default `/ouster/points`) is
//! taken with its axes as the body's (FLU), its origin at `cloud_offset_m` (default the body
//! origin), its range up to `cloud_range_max_m` (default 50 m): see `crate::cloud`.

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_positive, ConfigError};

use crate::msg::{IGNORE_ATTITUDE, IGNORE_THRUST};

/// The ROS 2 distribution of the peers: it fixes the CDR layout of the types that differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Distro {
    /// Humble: `sensor_msgs/Range` without `variance`.
    Humble,
    /// Jazzy (also Iron, Kilted): `sensor_msgs/Range` with `variance`.
    Jazzy,
}

/// The QoS of one topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Qos {
    /// Best effort, volatile (ROS SensorDataQoS). A best-effort reader also matches
    /// reliable writers, so it suits every input.
    BestEffort,
    /// Reliable, volatile (ROS default).
    Reliable,
    /// Reliable, transient local (latched: late joiners get the last sample).
    TransientLocal,
}

/// Topic names (absolute, or relative to `namespace`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Topics {
    /// In: `sensor_msgs/LaserScan`.
    pub scan: String,
    /// In: `sensor_msgs/PointCloud2` of a 3D lidar (`crate::cloud`; default
    /// `/ouster/points`, the ouster-ros driver's).
    pub cloud: String,
    /// In: `sensor_msgs/Range`, upward (`z+`).
    pub range_up: String,
    /// In: `sensor_msgs/Range`, downward (altitude).
    pub range_down: String,
    /// In: `sensor_msgs/Imu` (orientation base_link in ENU, gyro, acceleration).
    pub imu: String,
    /// In: `geometry_msgs/TwistStamped`, body FLU.
    pub velocity: String,
    /// In: `std_msgs/String`: `cruise`, `return`, `land`, `hover`.
    pub command: String,
    /// In: `mavros_msgs/State`.
    pub state: String,
    /// Out: `mavros_msgs/AttitudeTarget`.
    pub attitude_target: String,
    /// Out: `diagnostic_msgs/DiagnosticArray`.
    pub diagnostics: String,
    /// Out: `visualization_msgs/MarkerArray`.
    pub obstacles: String,
}

impl Default for Topics {
    fn default() -> Self {
        Topics {
            scan: "/scan".into(),
            cloud: "/ouster/points".into(),
            range_up: "/range/up".into(),
            range_down: "/range/down".into(),
            imu: "/mavros/imu/data".into(),
            velocity: "/mavros/local_position/velocity_body".into(),
            command: "/subt/command".into(),
            state: "/mavros/state".into(),
            attitude_target: "/mavros/setpoint_raw/attitude".into(),
            diagnostics: "/subt/diagnostics".into(),
            obstacles: "/subt/obstacles".into(),
        }
    }
}

impl Topics {
    /// `(field, name)` of every topic, in declaration order.
    pub fn all(&self) -> [(&'static str, &str); 11] {
        [
            ("scan", &self.scan),
            ("cloud", &self.cloud),
            ("range_up", &self.range_up),
            ("range_down", &self.range_down),
            ("imu", &self.imu),
            ("velocity", &self.velocity),
            ("command", &self.command),
            ("state", &self.state),
            ("attitude_target", &self.attitude_target),
            ("diagnostics", &self.diagnostics),
            ("obstacles", &self.obstacles),
        ]
    }
}

/// The QoS of each topic (same keys as [`Topics`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TopicQos {
    /// Scan (lidar drivers publish reliable, MAVROS-style ones best effort: best effort
    /// takes both).
    pub scan: Qos,
    /// Point cloud (ouster-ros: best effort, SensorDataQoS).
    pub cloud: Qos,
    /// Upward range.
    pub range_up: Qos,
    /// Downward range.
    pub range_down: Qos,
    /// IMU (MAVROS: best effort; a reliable reader never matches it).
    pub imu: Qos,
    /// Velocity (MAVROS: best effort).
    pub velocity: Qos,
    /// Commands.
    pub command: Qos,
    /// MAVROS state.
    pub state: Qos,
    /// Attitude setpoints (reliable matches MAVROS's default-QoS subscriber).
    pub attitude_target: Qos,
    /// Diagnostics.
    pub diagnostics: Qos,
    /// Markers.
    pub obstacles: Qos,
}

impl Default for TopicQos {
    fn default() -> Self {
        TopicQos {
            scan: Qos::BestEffort,
            cloud: Qos::BestEffort,
            range_up: Qos::BestEffort,
            range_down: Qos::BestEffort,
            imu: Qos::BestEffort,
            velocity: Qos::BestEffort,
            command: Qos::Reliable,
            state: Qos::BestEffort,
            attitude_target: Qos::Reliable,
            diagnostics: Qos::Reliable,
            obstacles: Qos::Reliable,
        }
    }
}

/// Settings of the ROS 2 node (`[ros2]` of the settings file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ros2Settings {
    /// DDS domain (0..=232); `None`: the `ROS_DOMAIN_ID` environment variable, else 0.
    pub domain_id: Option<u16>,
    /// The peers' distribution.
    pub distro: Distro,
    /// Node name.
    pub node_name: String,
    /// Node namespace (relative topic names resolve in it).
    pub namespace: String,
    /// Only these local IP addresses for DDS (RustDDS `with_only_networks`); empty: all.
    pub interfaces: Vec<String>,
    /// Control rate [Hz]; `None`: `[onboard] control_rate_hz`.
    pub control_rate_hz: Option<f64>,
    /// Rate of `/subt/diagnostics` [Hz].
    pub diagnostics_rate_hz: f64,
    /// Rate of `/subt/obstacles` [Hz].
    pub obstacles_rate_hz: f64,
    /// History depth of every topic.
    pub history_depth: usize,
    /// AttitudeTarget `type_mask`: 3 ignores the roll and pitch rates (PX4: the yaw rate
    /// is a feed-forward); ArduCopter wants 0 or 7 (all rate bits equal).
    pub type_mask: u8,
    /// Flight modes that count as "offboard" when armed (`mavros_msgs/State.mode`).
    pub offboard_modes: Vec<String>,
    /// Without a `State` for this long the mission disengages [s].
    pub state_timeout_s: f64,
    /// Frame of the markers and the setpoint header.
    pub base_frame: String,
    /// Where the point cloud's origin is in the body frame [m] (its axes are the body's,
    /// FLU: `crate::cloud`).
    pub cloud_offset_m: [f64; 3],
    /// The 3D lidar's longest range [m]: farther points are ignored, an azimuth without a
    /// point is free up to there (`PointCloud2` does not carry it).
    pub cloud_range_max_m: f64,
    /// Topic names.
    pub topics: Topics,
    /// QoS per topic.
    pub qos: TopicQos,
}

impl Default for Ros2Settings {
    fn default() -> Self {
        Ros2Settings {
            domain_id: None,
            distro: Distro::Jazzy,
            node_name: "subt_navigator".into(),
            namespace: "/".into(),
            interfaces: Vec::new(),
            control_rate_hz: None,
            diagnostics_rate_hz: 2.0,
            obstacles_rate_hz: 5.0,
            history_depth: 5,
            type_mask: 3,
            offboard_modes: vec!["OFFBOARD".into(), "GUIDED_NOGPS".into()],
            state_timeout_s: 3.0,
            base_frame: "base_link".into(),
            cloud_offset_m: [0.0; 3],
            cloud_range_max_m: 50.0,
            topics: Topics::default(),
            qos: TopicQos::default(),
        }
    }
}

impl Ros2Settings {
    /// Parses a `[ros2]` table's TOML text (missing keys keep the defaults) and validates it.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let s: Ros2Settings = toml::from_str(text).map_err(|e| ConfigError::Parse(format!("[ros2]: {e}")))?;
        s.validate()?;
        Ok(s)
    }

    /// The domain: the setting, else `ROS_DOMAIN_ID` (`env`), else 0.
    pub fn resolve_domain_id(&self, env: Option<&str>) -> Result<u16, ConfigError> {
        let id = match (self.domain_id, env.map(str::trim).filter(|s| !s.is_empty())) {
            (Some(id), _) => id,
            (None, Some(text)) => text.parse::<u16>().map_err(|_| {
                ConfigError::bad(
                    "ROS_DOMAIN_ID",
                    format!("must be an integer 0..=232, got `{text}`"),
                )
            })?,
            (None, None) => 0,
        };
        if id > 232 {
            let field = if self.domain_id.is_some() {
                "ros2.domain_id"
            } else {
                "ROS_DOMAIN_ID"
            };
            return Err(ConfigError::bad(field, format!("must be 0..=232, got {id}")));
        }
        Ok(id)
    }

    /// Checks every field; errors name it as `ros2.<field>`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.resolve_domain_id(None)?;
        if let Some(r) = self.control_rate_hz {
            check_positive("ros2.control_rate_hz", r)?;
        }
        check_positive("ros2.diagnostics_rate_hz", self.diagnostics_rate_hz)?;
        check_positive("ros2.obstacles_rate_hz", self.obstacles_rate_hz)?;
        check_positive("ros2.state_timeout_s", self.state_timeout_s)?;
        check_positive("ros2.cloud_range_max_m", self.cloud_range_max_m)?;
        if !self.cloud_range_max_m.is_finite() {
            return Err(ConfigError::bad(
                "ros2.cloud_range_max_m",
                format!("must be finite, got {}", self.cloud_range_max_m),
            ));
        }
        if !self.cloud_offset_m.iter().all(|v| v.is_finite()) {
            return Err(ConfigError::bad(
                "ros2.cloud_offset_m",
                format!("must be finite, got {:?}", self.cloud_offset_m),
            ));
        }
        if self.history_depth == 0 {
            return Err(ConfigError::bad("ros2.history_depth", "must be >= 1, got 0"));
        }
        if self.type_mask & (IGNORE_THRUST | IGNORE_ATTITUDE) != 0 || self.type_mask > 7 {
            return Err(ConfigError::bad(
                "ros2.type_mask",
                format!("only the rate bits 1, 2, 4 may be set, got {}", self.type_mask),
            ));
        }
        for a in &self.interfaces {
            a.parse::<std::net::IpAddr>()
                .map_err(|_| ConfigError::bad("ros2.interfaces", format!("not an IP address: `{a}`")))?;
        }
        check_name("ros2.node_name", &self.node_name, false)?;
        check_name("ros2.namespace", &self.namespace, true)?;
        for (field, name) in self.topics.all() {
            check_name(&format!("ros2.topics.{field}"), name, true)?;
        }
        Ok(())
    }
}

/// A ROS name: `[A-Za-z0-9_/]`, not starting with a digit, no `//`, no trailing `/`
/// (except the root namespace `/`).
fn check_name(field: &str, name: &str, slashes: bool) -> Result<(), ConfigError> {
    let bad = |why: &str| Err(ConfigError::bad(field, format!("{why}, got `{name}`")));
    if name.is_empty() {
        return bad("must not be empty");
    }
    if name == "/" && slashes {
        return Ok(());
    }
    if !name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_' || (slashes && c == '/'))
    {
        return bad("only letters, digits, `_` and `/` are allowed");
    }
    if name.contains("//") || name.ends_with('/') {
        return bad("no empty name parts");
    }
    if name
        .split('/')
        .any(|p| p.starts_with(|c: char| c.is_ascii_digit()))
    {
        return bad("a name part must not start with a digit");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_parse_and_errors_name_the_field() {
        Ros2Settings::default().validate().unwrap();
        let s = Ros2Settings::from_toml_str(
            "distro = \"humble\"\n[topics]\nscan = \"/front/scan\"\n[qos]\nscan = \"reliable\"",
        )
        .unwrap();
        assert_eq!(s.distro, Distro::Humble);
        assert_eq!(s.topics.scan, "/front/scan");
        assert_eq!(s.topics.imu, "/mavros/imu/data");
        assert_eq!(s.topics.cloud, "/ouster/points");
        assert_eq!(s.qos.cloud, Qos::BestEffort);
        assert_eq!(s.qos.scan, Qos::Reliable);
        assert_eq!(s.qos.imu, Qos::BestEffort);
        for (text, field) in [
            ("domain_id = 300", "ros2.domain_id"),
            ("type_mask = 64", "ros2.type_mask"),
            ("[topics]\nscan = \"/bad topic\"", "ros2.topics.scan"),
            ("interfaces = [\"lo\"]", "ros2.interfaces"),
            ("diagnostics_rate_hz = 0.0", "ros2.diagnostics_rate_hz"),
            ("cloud_range_max_m = 0.0", "ros2.cloud_range_max_m"),
            ("cloud_range_max_m = inf", "ros2.cloud_range_max_m"),
            ("cloud_offset_m = [0.0, nan, 0.0]", "ros2.cloud_offset_m"),
            ("[topics]\ncloud = \"bad cloud\"", "ros2.topics.cloud"),
        ] {
            let e = Ros2Settings::from_toml_str(text).unwrap_err().to_string();
            assert!(e.contains(field), "{text}: {e}");
        }
        assert!(Ros2Settings::from_toml_str("distro = \"rolling\"").is_err());
    }

    #[test]
    fn domain_from_env() {
        let s = Ros2Settings::default();
        assert_eq!(s.resolve_domain_id(None).unwrap(), 0);
        assert_eq!(s.resolve_domain_id(Some("42")).unwrap(), 42);
        let e = s.resolve_domain_id(Some("x")).unwrap_err().to_string();
        assert!(e.contains("ROS_DOMAIN_ID"), "{e}");
        let s = Ros2Settings {
            domain_id: Some(3),
            ..Ros2Settings::default()
        };
        assert_eq!(s.resolve_domain_id(Some("42")).unwrap(), 3);
    }
}
