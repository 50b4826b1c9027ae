//! `sensor_msgs` and `mavros_msgs` types, fields in the order of their `.msg` files (CDR is
//! positional). `sensor_msgs/Range` differs between distros: Iron and later (Jazzy) append
//! `float32 variance`, Humble lacks it ([`RangeHumble`], [`RangeJazzy`]).

use serde::{Deserialize, Serialize};

use super::common::{Header, Quaternion, Vector3};

/// `sensor_msgs/LaserScan`: counter-clockwise angles from the frame's x [rad], ranges [m]
/// (`+inf`: no return, REP-117).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    /// Header (the lidar's frame).
    pub header: Header,
    /// Angle of the first beam [rad].
    pub angle_min: f32,
    /// Angle of the last beam [rad].
    pub angle_max: f32,
    /// Angle between beams [rad].
    pub angle_increment: f32,
    /// Time between beams [s].
    pub time_increment: f32,
    /// Time between scans [s].
    pub scan_time: f32,
    /// Shortest range [m].
    pub range_min: f32,
    /// Longest range [m].
    pub range_max: f32,
    /// Ranges [m].
    pub ranges: Vec<f32>,
    /// Intensities (device units; may be empty).
    pub intensities: Vec<f32>,
}

/// `sensor_msgs/Range` as Humble has it (no `variance`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RangeHumble {
    /// Header.
    pub header: Header,
    /// 0 ultrasound, 1 infrared.
    pub radiation_type: u8,
    /// Field of view [rad].
    pub field_of_view: f32,
    /// Shortest range [m].
    pub min_range: f32,
    /// Longest range [m].
    pub max_range: f32,
    /// The range [m] (`-inf` too close, `+inf` nothing within `max_range`, REP-117).
    pub range: f32,
}

/// `sensor_msgs/Range` as Iron and later (Jazzy) have it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RangeJazzy {
    /// Header.
    pub header: Header,
    /// 0 ultrasound, 1 infrared.
    pub radiation_type: u8,
    /// Field of view [rad].
    pub field_of_view: f32,
    /// Shortest range [m].
    pub min_range: f32,
    /// Longest range [m].
    pub max_range: f32,
    /// The range [m].
    pub range: f32,
    /// Variance of the range [m^2] (0: unknown).
    pub variance: f32,
}

impl From<RangeJazzy> for RangeHumble {
    fn from(r: RangeJazzy) -> Self {
        RangeHumble {
            header: r.header,
            radiation_type: r.radiation_type,
            field_of_view: r.field_of_view,
            min_range: r.min_range,
            max_range: r.max_range,
            range: r.range,
        }
    }
}

impl From<RangeHumble> for RangeJazzy {
    fn from(r: RangeHumble) -> Self {
        RangeJazzy {
            header: r.header,
            radiation_type: r.radiation_type,
            field_of_view: r.field_of_view,
            min_range: r.min_range,
            max_range: r.max_range,
            range: r.range,
            variance: 0.0,
        }
    }
}

/// `sensor_msgs/Imu` (MAVROS `imu/data`: orientation of base_link (FLU) in ENU).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Imu {
    /// Header.
    pub header: Header,
    /// Orientation; covariance element 0 = -1: no orientation.
    pub orientation: Quaternion,
    /// Row-major 3x3.
    pub orientation_covariance: [f64; 9],
    /// Body rates [rad/s], FLU.
    pub angular_velocity: Vector3,
    /// Row-major 3x3.
    pub angular_velocity_covariance: [f64; 9],
    /// Specific force [m/s^2], FLU (`+g` on z at rest).
    pub linear_acceleration: Vector3,
    /// Row-major 3x3.
    pub linear_acceleration_covariance: [f64; 9],
}

/// `mavros_msgs/State`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MavrosState {
    /// Header.
    pub header: Header,
    /// MAVROS hears the flight controller.
    pub connected: bool,
    /// Armed.
    pub armed: bool,
    /// Guided mode enabled.
    pub guided: bool,
    /// Manual input.
    pub manual_input: bool,
    /// Flight mode (`OFFBOARD`, `GUIDED_NOGPS`, ...).
    pub mode: String,
    /// MAV_STATE.
    pub system_status: u8,
}

/// `mavros_msgs/AttitudeTarget` (`setpoint_raw/attitude`): orientation of base_link (FLU)
/// in ENU; MAVROS converts to NED/FRD and sends SET_ATTITUDE_TARGET.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct AttitudeTarget {
    /// Header.
    pub header: Header,
    /// Bits: 1/2/4 ignore roll/pitch/yaw rate, 64 ignore thrust, 128 ignore attitude.
    pub type_mask: u8,
    /// Attitude setpoint.
    pub orientation: Quaternion,
    /// Body rates [rad/s], FLU (`z`: the yaw rate).
    pub body_rate: Vector3,
    /// Normalized thrust 0..1 (MAVROS multiplies by `thrust_scaling`).
    pub thrust: f32,
}

/// AttitudeTarget `type_mask` bit: ignore the roll rate.
pub const IGNORE_ROLL_RATE: u8 = 1;
/// AttitudeTarget `type_mask` bit: ignore the pitch rate.
pub const IGNORE_PITCH_RATE: u8 = 2;
/// AttitudeTarget `type_mask` bit: ignore the yaw rate.
pub const IGNORE_YAW_RATE: u8 = 4;
/// AttitudeTarget `type_mask` bit: ignore the thrust.
pub const IGNORE_THRUST: u8 = 64;
/// AttitudeTarget `type_mask` bit: ignore the attitude.
pub const IGNORE_ATTITUDE: u8 = 128;
