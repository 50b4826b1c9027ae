//! Scan -> the five obstacle distances `[x+, x-, y+, y-, z+]` (paper Section 4).
//!
//! A 2D laser scan ([`LaserScan`], the shape of ROS `sensor_msgs/LaserScan`) and one upward
//! range reading ([`RangeReading`], the shape of `sensor_msgs/Range`) become the distances to
//! the five obstacle planes of the OCP ([`obstacle_distances`]). Every beam is first put in
//! one class ([`classify_beam`]): a return, "no return within range" or invalid; the rules
//! are settings ([`PerceptionSettings`]), written down there. Absence is not failure: a
//! sector without a usable beam has distance `None`; a malformed scan is a [`ScanError`].

mod beam_class;
mod laser_scan;
mod obstacle_distances;
mod settings;

pub use beam_class::{classify_beam, classify_reading, BeamClass};
pub use laser_scan::{wrap_angle_rad, LaserScan, RangeReading, ScanError};
pub use obstacle_distances::{
    axis_angle_rad, obstacle_distances, ObstacleDistances, SectorBeams, HORIZONTAL_AXES,
};
pub use settings::{PerceptionSettings, ReadingMeaning, SectorProjection};
