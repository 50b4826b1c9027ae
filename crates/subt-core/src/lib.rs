//! # subt-core
//!
//! The control loop of Mansouri et al., *Subterranean MAV Navigation based on Nonlinear MPC
//! with Collision Avoidance Constraints* (IFAC 2020): prediction model, OCP, solver
//! backends, lidar perception and heading correction. No I/O, no clock, no threads; the
//! solve loop allocates nothing after set-up.
#![deny(missing_docs)]

pub mod config;
pub mod cpu;
pub mod estimator;
pub mod heading;
pub mod instances;
pub mod model;
pub mod navigator;
mod navigator_settings;
pub mod ocp;
pub mod perception;
pub mod rng;
pub mod settings_doc;
pub mod solver;
pub mod stats;
#[doc(hidden)]
pub mod testing;
pub mod validate;

pub use config::{ConfigError, Settings};
