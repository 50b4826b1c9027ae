//! State estimation: an EKF for the NMPC's measured states
//! `[z, vx, vy, vz, phi, theta]` from an IMU, a downward optical-flow sensor and a downward
//! single-beam lidar, as on the paper's vehicle (Mansouri et al., IFAC 2020, Section 6).
//!
//! - State (9): altitude `z` \[m\] above the floor under the vehicle, velocity `[vx, vy, vz]`
//!   [m/s] in the **yaw-aligned body frame** (x forward and y left in the horizontal plane,
//!   z up: the NMPC model's velocities), roll `phi` and pitch `theta` \[rad\] (ZYX Euler angles,
//!   REP-103, counter-clockwise positive), and the biases `b_p, b_q` [rad/s] of the roll and
//!   pitch rate gyros and `b_az` [m/s^2] of the vertical accelerometer. Yaw is not estimated
//!   (the model is yaw-free; the yaw rate only rotates the velocity frame). The horizontal
//!   accelerometer biases are not states: with flow as the only horizontal aid they cannot be
//!   told apart from tilt (a bias `b` shows as a tilt error `b / g`).
//! - Prediction ([`Ekf::predict`]): the IMU is the input (strapdown), at its own rate.
//! - Updates: flow velocity ([`Ekf::update_flow`], body axes by default, per-measurement std),
//!   downward range ([`Ekf::update_range_down`], tilt-corrected to an altitude, chi-square
//!   gated, re-initializing `z` after a persistent floor step).
//! - Every call returns an outcome; bad input is refused, divergence resets to a safe prior.
//!
//! Model equations: [`kinematics`]. Settings and defaults: [`EstimatorSettings`].
//!
//! Feeding it (a simulator or a flight-controller bridge):
//! - call [`Ekf::predict`] once per IMU sample with the time since the previous sample; a
//!   refused sample's interval is not integrated (pass the summed interval with the next good
//!   sample if the gap is short, at most `estimator.max_dt_s`);
//! - call the updates when a measurement arrives, after the predict that brings the filter to
//!   its time (no latency compensation: measurements are taken as current);
//! - the NMPC reads [`Estimate::model_state`].
//!
//! ```
//! use subt_core::estimator::{Ekf, EstimatorSettings, Prior, UpdateOutcome};
//!
//! let mut ekf = Ekf::new(&EstimatorSettings::default(), 9.8).unwrap();
//! ekf.reset(&Prior { z_m: 1.0, ..Default::default() }).unwrap();
//! for k in 0..400 {
//!     // 200 Hz IMU at hover: no rotation, specific force +g up.
//!     let _ = ekf.predict([0.0, 0.0, 0.0], [0.0, 0.0, 9.8], 0.005);
//!     if k % 4 == 0 {
//!         // 50 Hz flow and downward range.
//!         let std = ekf.default_flow_std_mps();
//!         assert!(ekf.update_flow([0.0, 0.0], std).is_used());
//!         assert!(matches!(ekf.update_range_down(1.0), UpdateOutcome::Fused { .. }));
//!     }
//! }
//! assert!(matches!(ekf.update_range_down(f64::NAN), UpdateOutcome::Rejected(_)));
//! let x = ekf.estimate().model_state(); // [z, vx, vy, vz, phi, theta]
//! assert!((x[0] - 1.0).abs() < 0.01);
//! ```

mod ekf;
mod estimate;
pub mod kinematics;
pub mod linalg;
mod outcome;
mod settings;

pub use ekf::Ekf;
pub use estimate::{Estimate, Prior};
pub use kinematics::N_STATES;
pub use outcome::{PredictOutcome, Rejection, ResetReason, UpdateOutcome};
pub use settings::{EstimatorSettings, FlowFrame};
