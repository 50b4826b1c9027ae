//! The vehicle plant: the "real" quadrotor the simulator flies, deliberately *not* the NMPC's
//! prediction model (`subt_core::model`).
//!
//! State: world-frame position and velocity, attitude as ZYX Euler angles (roll, pitch, yaw;
//! `R_world_body = Rz(yaw) Ry(pitch) Rx(roll)`, REP-103 body frame x forward, y left, z up) with
//! their rates, and the throttle. Input: an [`AttitudeCommand`] as the NMPC sends it (roll,
//! pitch, yaw rate, mass-normalized thrust in m/s^2).
//!
//! - **Attitude loop**: roll and pitch track `K * command` (clamped to `max_tilt_deg`) as a
//!   first-order lag `tau` (the paper's identified model, eq. for `phi'`) or a second-order
//!   system (`natural_frequency`, `damping`), with the angle rate limited to
//!   `max_tilt_rate_dps`; the yaw rate tracks its command with a first-order lag, limited to
//!   `max_yaw_rate_dps`.
//! - **Thrust**: the command `T` [m/s^2] maps to a throttle `hover_throttle * T / g` in [0, 1]
//!   (the flight controller's map, [`PlantSettings::throttle_from_thrust`]); the motors follow
//!   with a first-order lag; the thrust they give is `thrust_mismatch * g * throttle /
//!   hover_throttle` (mismatch 1: the map is exact; 0.9: a 10 % heavier vehicle).
//! - **Drag**: `-(D_lin v + D_quad |v| v)` per body axis on the air-relative velocity.
//! - **Wind**: mean wind plus gusts, a seeded first-order Gauss-Markov process per world axis.
//! - **Ground**: optional contact with a floor height given by the caller (the world knows it).
//! - Integrated with RK4 (or semi-implicit Euler) at `integration_rate_hz` (>= 200 Hz); a
//!   [`Plant::step`] of any `dt` is split into sub-steps.
//!
//! Files: `settings.rs` (`[plant]` and its checks), `state.rs` (the state, the command and
//! the rotation helpers), `dynamics.rs` (the [`Plant`] and its integration).

mod dynamics;
mod settings;
mod state;

pub use dynamics::Plant;
pub use settings::{
    AttitudeLoopSettings, AttitudeResponse, Integrator, PlantSettings, WindSettings, MISMATCH_FACTOR_MAX,
    MISMATCH_FACTOR_MIN,
};
pub(crate) use state::mat_vec;
pub use state::{rotation_zyx, AttitudeCommand, PlantState};
