//! # subt-sim
//!
//! The world around the navigation loop of subt-nmpc: tunnel worlds as triangle meshes
//! (generated, loaded from STL/OBJ, or the built-in DARPA SubT meshes), a vehicle plant that
//! is *not* the NMPC's prediction model, and sensor models with noise, dropouts and latency.
//!
//! Frames: world is right-handed, z up (ENU-like, metres); body is REP-103 (x forward,
//! y left, z up). Names carry frames and units (`position_world_m`, `v_body_mps`).
//!
//! - [`world`]: [`World`] (mesh + parry3d BVH: [`World::cast_ray`], [`World::distance_to`],
//!   [`World::intersects_ball`]), the tunnel builder [`world::TunnelSpec`], STL/OBJ loaders and
//!   the built-in DARPA SubT worlds ([`World::builtin`]).
//! - [`plant`]: the vehicle [`Plant`] driven by an [`AttitudeCommand`].
//! - [`sensors`]: lidar, range finders, IMU and optical flow, bundled in [`SensorSuite`].
//! - [`runner`]: scenario files, missions and the closed loop around the navigator
//!   ([`runner::ClosedLoop`]), with its log, metrics and tunnel map.
//!
//! ```
//! use subt_sim::world::{CrossSection, TunnelSpec};
//! use subt_sim::{AttitudeCommand, Plant, PlantSettings, SensorSuite, SensorSuiteSettings};
//!
//! let world = TunnelSpec::straight(40.0, CrossSection::rectangular(6.0, 4.0)).build_world()?;
//! let start = world.start_pose().expect("builder worlds have a start pose");
//! let mut plant = Plant::new(PlantSettings::default(), &start, 1)?;
//! let mut sensors = SensorSuite::new(&SensorSuiteSettings::default(), 1)?;
//! let dt_s = 1.0 / 400.0;
//! for k in 0..400 {
//!     let t_s = k as f64 * dt_s;
//!     sensors.update(t_s, &plant, &world);
//!     while let Some(scan) = sensors.lidar.poll(t_s) {
//!         assert_eq!(scan.scan.ranges.len(), 360);
//!     }
//!     while let Some(_imu) = sensors.imu.poll(t_s) {}
//!     let command = AttitudeCommand { pitch_rad: 0.05, ..AttitudeCommand::hover(9.8) };
//!     plant.step(&command, dt_s);
//!     assert!(!plant.collides(&world));
//! }
//! assert!(plant.state().position_world_m[0] > start.position_world_m[0]);
//! # Ok::<(), subt_sim::SimError>(())
//! ```
#![deny(missing_docs)]

pub mod error;
pub mod plant;
pub mod rng;
pub mod runner;
pub mod sensors;
pub mod world;

pub use error::SimError;
pub use plant::{AttitudeCommand, Plant, PlantSettings, PlantState};
pub use rng::SimRng;
pub use sensors::{SensorSuite, SensorSuiteSettings};
pub use world::{StartPose, TriangleMesh, World};
