//! The `sqp` backend: a Riccati-based primal-dual interior-point SQP for the OCP of
//! [`crate::ocp`] (same cost, constraints and bounds as the other backends; selected by
//! `solver.backend = "sqp"`, tuned in `[solver.sqp]`).
//!
//! Method. The decision variable stays `u` (single shooting: every iterate is an Euler
//! rollout, so the linearized dynamics have no defect), but each Newton step is computed
//! stagewise with the states as variables. One iteration = linearize at the rollout, one
//! Riccati factorization of the KKT system with the inequality rows eliminated (barrier
//! weights `D = z / t`), a Mehrotra predictor and corrector (two cheap vector sweeps), a
//! fraction-to-the-boundary step, a new rollout. That is an SQP whose QP gets exactly one
//! interior-point iteration per linearization (as IPOPT does for an NLP), so the QP and the
//! nonlinearity converge together: median 5 iterations cold from hover, 2 warm.
//!
//! * Hessian: the cost is quadratic in `(x, u)`, so the Gauss-Newton part is exact; the
//!   thrust-direction curvature (`T cos(phi) sin(theta)`, ...) weighted by the costates is
//!   added (`exact_hessian`, default), with a Gauss-Newton refactorization of that
//!   iteration if a stage's `R + B^T P B` is not positive definite. Measured on the anchors:
//!   Gauss-Newton alone needs 8 instead of 5 median iterations cold and fails on 2 feasible
//!   and 4 infeasible instances (the `rho = 1e6` soft problem has costates ~1e5).
//! * State: the five distances are affine in two body-frame positions, so the recursion
//!   carries `xi = [z, vx, vy, vz, phi, theta, px, py, u_prev]` (11); `u_prev` carries the
//!   rate term `Qdu (u_j - u_{j-1})^2`. `A = I + E` and `B` are sparse (16 and 8 entries)
//!   and the products use that.
//! * Collision rows are linear in the states (`g = d_s - d_j - s_a v_{j+1} Ts`), so all rows
//!   of one axis share one linear form `h_c` and add a rank-one term per axis and stage.
//! * Infeasible starts (already inside `d_s`): the anchors' soft problem
//!   `J + (rho/2) sum s^2`, `g <= s`, with `s = z / rho` eliminated from the KKT system;
//!   status `Infeasible`. A hard problem whose multipliers outgrow `rho` (no feasible point
//!   although the start is outside `d_s`) is re-solved soft from the entry guess.
//! * Warm start: when the guess is the previous answer shifted one stage (as
//!   `ocp::shift_warm_start` makes it) or unchanged, the previous slacks and multipliers,
//!   shifted alike, slacks re-fitted to the new rollout, barrier `warm_barrier` (1e-5);
//!   any other guess but hover starts with small slacks and barrier `guess_barrier` (a
//!   primal warm start); hover starts cold (`initial_barrier`). So the call order does not
//!   matter: a stale multiplier set is never applied to an unrelated guess.
//! * Real-time limits (the solves that continue the previous answer, as the loop's do; any
//!   other start runs to the tolerances): from `acceptable_after_iterations` (8) on, an
//!   iterate with every collision row within `tolerance_constraint_m` and the other residuals
//!   within `acceptable_factor` (1000) times their tolerances is the answer (`Acceptable`, as
//!   IPOPT's acceptable level and Clarabel's `AlmostSolved`); after `iteration_budget` (14)
//!   iterations a hard run whose iterate violates no row by more than that factor times
//!   `tolerance_constraint_m` returns it (`NotConverged`). On the lava tube's warm solves,
//!   whose floor row walks its active set along the horizon for up to 23 iterations
//!   (`docs/step-tail.md`), the acceptable answers' cost is within 3e-4 of the converged
//!   one's and their first input within 3e-3.
//! * Step: fraction to the boundary `max(tau, 1 - mu)`; a fixed `tau = 0.995` capped the
//!   barrier decrease at 200x per iteration (warm active instances: 4 instead of 3
//!   iterations). No line search: on the anchors and on 3000 random instances every full
//!   step sequence converged or ended honestly (`NotConverged`, 3 of 3000, all soft).
//!
//! Files: [`settings`] ([`SqpSettings`]); `workspace.rs` ([`SqpSolver`]: row layout, the
//! workspace built once, cold and warm starts of the duals); [`linear`] (the linearized Euler
//! step in `xi`); `linearize.rs` (rollout, Jacobians, gradients, costates, residuals);
//! `newton.rs` (row elimination, stage Hessians, predictor/corrector sweeps); [`riccati`]
//! (factorization and sweeps); `driver.rs` (the interior-point loop, the hard/soft solve).

// Index loops over small fixed-size blocks are the clearest form of these kernels.
#![allow(clippy::needless_range_loop)]

mod driver;
pub mod linear;
mod linearize;
mod newton;
pub mod riccati;
pub mod settings;
mod workspace;

pub use settings::SqpSettings;
pub use workspace::SqpSolver;
