//! # subt-onboard
//!
//! The adapter core of a real flight, shared by `subt fly` (MAVLink, `crates/subt-mavlink`)
//! and the ROS 2 node: it feeds `Navigator::step` (`crates/subt-core/src/navigator.rs`)
//! with the latest valid sample of each sensor and turns its command into an attitude
//! target. No I/O, no clock, no threads: every time stamp is an input, every input is in
//! the core's FLU frame and SI units (the adapters convert).
//!
//! * [`sensors`]: latest sample per sensor with its stamp, validity checks (NaN, a 0 m
//!   range, a short scan, a point cloud without a valid point are rejected and counted: they
//!   never reach the NMPC as numbers), freshness against per-sensor timeouts; the 3D lidar's
//!   cloud in a buffer made once (`onboard.cloud_max_points`), braking when stale only if
//!   `onboard.cloud_required`;
//! * [`core`]: [`Onboard::step`]: the stale brake (forward reference 0 on a stale scan, a
//!   level hover without a trustworthy state, within one control period; resumes on fresh
//!   data), the yaw setpoint integrated from the heading correction's yaw rate, thrust
//!   `T / g * hover_throttle` clamped to 0..1, event counters;
//! * [`mission`]: idle -> take-off when engaged -> cruise; `return` = 180 deg turn then
//!   cruise back; land; hold;
//! * [`engage`]: armed and in the offboard mode, with the autopilot's timeout;
//! * [`log`]: the log row, in the simulator's `log.csv` columns.
#![deny(missing_docs)]

pub mod core;
pub mod engage;
pub mod log;
pub mod mission;
pub mod sensors;
pub mod settings;

pub use crate::core::{AttitudeTarget, Counters, GuardedStep, Notice, Onboard, OnboardStep};
pub use engage::Engagement;
pub use mission::{Mission, MissionConfig, MissionEvent, MissionOutput, MissionPhase};
pub use sensors::{Attitude, Flow, Imu, Rejection, ScanHeader, Sensor, Velocity};
pub use settings::{OnboardSettings, VelocitySource};
