//! The paper's sensor set on one vehicle: [`SensorSuite`] and its settings
//! [`SensorSuiteSettings`] (`[sensors]`), each sensor on its own random stream; plus an
//! optional 3D lidar (`[sensors.lidar3d] enabled = true`).

use serde::{Deserialize, Serialize};

use super::{
    FlowFaultCounts, Imu, ImuFaultCounts, ImuSettings, Lidar2d, Lidar3d, Lidar3dSettings, LidarFaultCounts,
    LidarSettings, OpticalFlow, OpticalFlowSettings, RangeFaultCounts, RangeFinder, RangeFinderDirection,
    RangeFinderSettings,
};
use crate::error::SimError;
use crate::plant::Plant;
use crate::world::World;

/// All sensor settings (`[sensors]`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorSuiteSettings {
    /// The 2D lidar.
    pub lidar: LidarSettings,
    /// The upward range finder.
    pub range_up: RangeFinderSettings,
    /// The downward range finder.
    pub range_down: RangeFinderSettings,
    /// The IMU.
    pub imu: ImuSettings,
    /// The optical-flow sensor.
    pub flow: OpticalFlowSettings,
    /// The 3D lidar (off by default).
    pub lidar3d: Lidar3dSettings,
}

impl SensorSuiteSettings {
    /// Every sensor without noise, bias, dropouts or latency (rates as default).
    pub fn ideal() -> Self {
        SensorSuiteSettings {
            lidar: LidarSettings::ideal(),
            range_up: RangeFinderSettings::ideal(),
            range_down: RangeFinderSettings::ideal(),
            imu: ImuSettings::ideal(),
            flow: OpticalFlowSettings::ideal(),
            lidar3d: Lidar3dSettings::ideal(),
        }
    }

    /// Checks every field; errors name it as `sensors.<sensor>.<field>`.
    pub fn validate(&self) -> Result<(), SimError> {
        self.lidar.validate()?;
        self.range_up.validate("sensors.range_up")?;
        self.range_down.validate("sensors.range_down")?;
        self.imu.validate()?;
        self.flow.validate()?;
        self.lidar3d.validate()?;
        Ok(())
    }
}

/// Stream numbers of the sensors' random generators (so adding a sensor never changes the
/// noise of another).
mod stream {
    pub const LIDAR: u64 = 1;
    pub const RANGE_UP: u64 = 2;
    pub const RANGE_DOWN: u64 = 3;
    pub const IMU: u64 = 4;
    pub const FLOW: u64 = 5;
    pub const LIDAR3D: u64 = 6;
}

/// What every sensor's faults did in a run (`metrics.json` `faults`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct SensorFaultCounts {
    /// The 2D lidar.
    pub lidar: LidarFaultCounts,
    /// The upward range finder.
    pub range_up: RangeFaultCounts,
    /// The downward range finder.
    pub range_down: RangeFaultCounts,
    /// The IMU.
    pub imu: ImuFaultCounts,
    /// The optical flow.
    pub flow: FlowFaultCounts,
}

impl SensorFaultCounts {
    /// Every event counted.
    pub fn total(&self) -> u64 {
        self.lidar.total()
            + self.range_up.total()
            + self.range_down.total()
            + self.imu.total()
            + self.flow.total()
    }
}

/// The paper's sensor set on one vehicle.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    /// The 2D lidar.
    pub lidar: Lidar2d,
    /// The upward range finder.
    pub range_up: RangeFinder,
    /// The downward range finder.
    pub range_down: RangeFinder,
    /// The IMU.
    pub imu: Imu,
    /// The optical-flow sensor.
    pub flow: OpticalFlow,
    /// The 3D lidar, when `[sensors.lidar3d] enabled = true`.
    pub lidar3d: Option<Lidar3d>,
}

impl SensorSuite {
    /// Builds every sensor (validating the settings) with noise from `seed`.
    pub fn new(settings: &SensorSuiteSettings, seed: u64) -> Result<Self, SimError> {
        settings.validate()?;
        Ok(SensorSuite {
            lidar: Lidar2d::new(settings.lidar.clone(), seed, stream::LIDAR)?,
            range_up: RangeFinder::new(
                settings.range_up.clone(),
                RangeFinderDirection::Up,
                "sensors.range_up",
                seed,
                stream::RANGE_UP,
            )?,
            range_down: RangeFinder::new(
                settings.range_down.clone(),
                RangeFinderDirection::Down,
                "sensors.range_down",
                seed,
                stream::RANGE_DOWN,
            )?,
            imu: Imu::new(settings.imu.clone(), seed, stream::IMU)?,
            flow: OpticalFlow::new(settings.flow.clone(), seed, stream::FLOW)?,
            lidar3d: if settings.lidar3d.enabled {
                Some(Lidar3d::new(settings.lidar3d.clone(), seed, stream::LIDAR3D)?)
            } else {
                None
            },
        })
    }

    /// What every sensor's faults did so far.
    pub fn fault_counts(&self) -> SensorFaultCounts {
        SensorFaultCounts {
            lidar: self.lidar.fault_counts(),
            range_up: self.range_up.fault_counts(),
            range_down: self.range_down.fault_counts(),
            imu: self.imu.fault_counts(),
            flow: self.flow.fault_counts(),
        }
    }

    /// Lets every sensor measure whatever is due at `time_s`.
    pub fn update(&mut self, time_s: f64, plant: &Plant, world: &World) {
        self.lidar.update(time_s, plant, world);
        self.range_up.update(time_s, plant, world);
        self.range_down.update(time_s, plant, world);
        self.imu.update(time_s, plant);
        self.flow.update(time_s, plant, world);
        if let Some(lidar3d) = &mut self.lidar3d {
            lidar3d.update(time_s, plant, world);
        }
    }
}
