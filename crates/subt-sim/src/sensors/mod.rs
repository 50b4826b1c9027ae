//! Sensor models, each at its own rate with noise, dropouts and latency, deterministic per
//! seed (each sensor draws from its own stream of the run seed), allocation-free per sample.
//!
//! Use: call `update(time_s, ...)` at every plant step (at least as often as the fastest
//! sensor), then `poll(time_s)` until it returns `None` to receive what has arrived (samples
//! come out `latency_s` after their `stamp_s`, oldest first). [`SensorSuite`] (`suite.rs`)
//! bundles the paper's vehicle: a 2D lidar, up and down range finders, an IMU and optical flow
//! (and, when enabled, a 3D lidar, `lidar3d.rs`).

mod imu;
mod lidar;
mod lidar3d;
mod optical_flow;
mod patches;
mod range_finder;
mod suite;
mod timing;

pub use imu::{GyroSpike, Imu, ImuBiasStep, ImuFaultCounts, ImuSample, ImuSettings};
pub use lidar::{Lidar2d, LidarFaultCounts, LidarOutage, LidarScanSample, LidarSettings};
pub use lidar3d::{Lidar3d, Lidar3dSample, Lidar3dSettings};
pub use optical_flow::{FlowFaultCounts, FlowSample, OpticalFlow, OpticalFlowSettings};
pub use patches::{FloorPatch, WallPatch, MAX_RANDOM_PATCHES};
pub use range_finder::{
    RangeFaultCounts, RangeFinder, RangeFinderDirection, RangeFinderSettings, RangeSample,
};
pub use suite::{SensorFaultCounts, SensorSuite, SensorSuiteSettings};
