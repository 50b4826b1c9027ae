//! Scan -> the five obstacle distances `[x+, x-, y+, y-, z+]` (paper Section 4).
//!
//! A 2D laser scan ([`LaserScan`], the shape of ROS `sensor_msgs/LaserScan`) and one upward
//! range reading ([`RangeReading`], the shape of `sensor_msgs/Range`) become the distances to
//! the five obstacle planes of the OCP ([`obstacle_distances`]). Every beam is first put in
//! one class ([`classify_beam`]): a return, "no return within range" or invalid; the rules
//! are settings ([`PerceptionSettings`]), written down there. Absence is not failure: a
//! sector without a usable beam has distance `None`; a malformed scan is a [`ScanError`].
//!
//! The planes mode ([`PerceptionMode::Planes`]; the paper's axes stay the default) sees all
//! round instead: [`planes_from_scan`] bounds the free space by up to `K_MAX - 2` wall
//! half-planes ([`ConstraintPlane`] in a [`PlaneSet`]) through the nearest returns (the
//! tangent-plane polygon), [`roof_from_range`] and [`floor_from_range`] add `z+` and `z-`.
//!
//! ```
//! use std::f64::consts::{FRAC_PI_2, PI};
//! use subt_core::perception::{obstacle_distances, LaserScan, PerceptionSettings, RangeReading};
//!
//! // A 180-beam SICK-style scan (right to left) in a corridor 2 m wide, a wet patch ahead.
//! let mut ranges: Vec<f64> = (0..180)
//!     .map(|i| {
//!         let a = -FRAC_PI_2 + i as f64 * PI / 180.0;
//!         (1.0 / a.sin().abs()).min(25.0)
//!     })
//!     .collect();
//! ranges[90] = f64::NAN;
//! let scan = LaserScan {
//!     angle_min_rad: -FRAC_PI_2,
//!     angle_increment_rad: PI / 180.0,
//!     range_min_m: 0.1,
//!     range_max_m: 30.0,
//!     ranges,
//! };
//! let up = RangeReading { range_m: 1.8, range_min_m: 0.1, range_max_m: 8.0 };
//! let d = obstacle_distances(&scan, Some(&up), &PerceptionSettings::default()).unwrap();
//! let [x_plus, x_minus, y_plus, y_minus, z_plus] = d.distances_m;
//! assert!(x_plus.unwrap() > 20.0); // the side walls are outside the swept strip
//! assert_eq!(x_minus, None); // no beam looks back
//! assert!((y_plus.unwrap() - 1.0).abs() < 1e-9 && (y_minus.unwrap() - 1.0).abs() < 1e-9);
//! assert_eq!(z_plus, Some(1.8));
//! assert_eq!(d.beams[0].invalid, 1);
//! ```

mod beam_class;
mod laser_scan;
mod obstacle_distances;
mod planes;
mod planes_from_scan;
mod point_cloud;
mod range_planes;
mod settings;
mod spikes;

pub use beam_class::{beam_classes, classify_beam, classify_reading, BeamClass, BeamClasses};
pub use laser_scan::{wrap_angle_rad, LaserScan, RangeReading, ScanError};
pub use obstacle_distances::{
    axis_angle_rad, obstacle_distances, upward_distance, ObstacleDistances, SectorBeams, UpwardDistance,
    HORIZONTAL_AXES,
};
pub use planes::{ConstraintPlane, PlaneSet, K_MAX, RESERVED_VERTICAL_SLOTS};
pub use planes_from_scan::{
    planes_from_scan, planes_from_scan_cached, BeamDirections, Levelling, PlanesError, ScanPlanes,
    MAX_SCAN_BEAMS,
};
pub use point_cloud::{cloud_to_scan, planes_from_cloud, CloudError, CloudPlanes, CloudScan, PointCloud};
pub use range_planes::{floor_from_range, roof_from_range, MIN_COS_TILT};
pub use settings::{PerceptionMode, PerceptionSettings, ReadingMeaning, SectorProjection, MAX_WALL_PLANES};
pub use spikes::{RangeSpikeGate, SpikeFilter, SPIKE_READING_M};
