//! # subt-sim
//!
//! The world around the navigation loop of subt-nmpc: tunnel worlds as triangle meshes
//! (generated, loaded from STL/OBJ, or the built-in DARPA SubT meshes), a vehicle plant that
//! is *not* the NMPC's prediction model, and sensor models with noise, dropouts and latency.
//!
//! Frames: world is right-handed, z up (ENU-like, metres); body is REP-103 (x forward,
//! y left, z up). Names carry frames and units (`position_world_m`, `v_body_mps`).
#![deny(missing_docs)]

pub mod error;
pub mod plant;
pub mod rng;
pub mod sensors;
pub mod world;

pub use error::SimError;
pub use plant::{AttitudeCommand, Plant, PlantSettings, PlantState};
pub use rng::SimRng;
pub use sensors::{SensorSuite, SensorSuiteSettings};
pub use world::{StartPose, TriangleMesh, World};
