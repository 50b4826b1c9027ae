//! The `sqp` backend: a Riccati-based primal-dual interior-point SQP for the OCP of
//! [`crate::ocp`] (same cost, constraints and bounds as the other backends).
//!
//! * [`linear`]: the Euler step linearized in the reduced stage state
//!   `xi = [z, vx, vy, vz, phi, theta, px, py, u_prev]` (sparse `A = I + E`, `B`);
//! * [`riccati`]: the stagewise Newton system solved by a Riccati recursion (one
//!   factorization, two solves per iteration);
//! * [`ipm`]: the outer loop, [`SqpSolver`] (Mehrotra predictor-corrector on the KKT system of
//!   the single-shooting NLP, re-linearized at every rolled-out iterate; soft problem
//!   `J + (rho/2) sum s^2` when the start is inside the safety distance);
//! * [`settings`]: [`SqpSettings`] (`[solver.sqp]`).

// Index loops over small fixed-size blocks are the clearest form of these kernels.
#![allow(clippy::needless_range_loop)]

pub mod ipm;
pub mod linear;
pub mod riccati;
pub mod settings;

pub use ipm::SqpSolver;
pub use settings::SqpSettings;
