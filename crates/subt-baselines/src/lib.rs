//! Reactive baselines to fly against the NMPC in the same simulator (issue 12): the same
//! perception input (the 2D scan and the upward range), the same heading correction
//! (`subt_core::heading`), the same estimator (`subt_core::estimator::Ekf`) and the same
//! attitude command out (`subt_core::navigator::Command`); only the step from "where are the
//! walls" to "which attitude" differs.
//!
//! * [`VelocityClamp`] (`clamp.rs`): PX4's CollisionPrevention, the flight stack's own
//!   answer: the scan is binned like MAVLink `OBSTACLE_DISTANCE` (72 bins of 5 deg, minimum
//!   per bin, [`ObstacleBins`]), the commanded velocity is turned by at most `CP_GUIDE_ANG`
//!   toward the freest bin and limited, bin by bin, to the speed that still stops `CP_DIST`
//!   short of the obstacle after `CP_DELAY`.
//! * [`PotentialField`] (`field.rs`): Khatib's artificial potential field: the reference
//!   velocity as the attractive term plus a repulsion from every lidar return inside an
//!   influence distance.
//!
//! Both give a desired body velocity; [`InnerLoop`] (`inner.rs`) turns it into roll, pitch and
//! thrust (P on the velocity error -> tilt, PD on altitude -> thrust, PX4's `MPC_*` gains),
//! and [`BaselineNavigator`] (`navigator.rs`) wraps it all behind the `Navigator::step`
//! signature. Like subt-core: no I/O, no clock, no allocation after construction.

mod bins;
mod clamp;
mod field;
mod inner;
mod navigator;
mod settings;

pub use bins::{ObstacleBins, BIN_COUNT, BIN_SIZE_DEG};
pub use clamp::{max_speed_from_distance, VelocityClamp};
pub use field::PotentialField;
pub use inner::InnerLoop;
pub use navigator::{BaselineNavigator, STALE_SCAN_S};
pub use settings::{
    BaselineSettings, ControllerKind, InnerLoopSettings, PotentialFieldSettings, VelocityClampSettings,
};
