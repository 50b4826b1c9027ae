//! Settings of the `sqp` backend (TOML section `[solver.sqp]`), validated with errors that
//! name `solver.sqp.<field>`.

use serde::{Deserialize, Serialize};

use crate::settings_doc::{key, Allowed, KeyDoc, ANY_COUNT, AT_LEAST_ONE, OPEN_FRACTION, POSITIVE};
use crate::validate::{check_positive, ConfigError};

/// Tolerances, budgets and options of the Riccati interior-point SQP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SqpSettings {
    /// Maximum Newton (SQP) iterations per solve; each one is one Riccati factorization.
    pub max_iterations: usize,
    /// Iteration budget of the hard problem (the solve's real-time bound; like the acceptable
    /// level, only for a solve whose guess continues the previous answer, as the loop's do): a
    /// hard run that has neither converged nor reached the acceptable level after this many
    /// iterations returns its first iterate from then on that violates no collision row by
    /// more than `acceptable_factor * tolerance_constraint_m` (`NotConverged`; the navigator
    /// flies it when within `navigator.max_unconverged_violation_m`, else holds the plan); a
    /// run without such an iterate goes on to `max_iterations / 2`, then the soft problem
    /// re-solves. 0: no budget.
    pub iteration_budget: usize,
    /// From this iteration on, a hard run that continues the previous answer stops at the
    /// first iterate at the acceptable level (status `Acceptable`); 0: never (every solve runs
    /// to the tolerances).
    pub acceptable_after_iterations: usize,
    /// The acceptable level: stationarity, primal residual and complementarity within this
    /// factor of their tolerances, every collision row within `tolerance_constraint_m`.
    pub acceptable_factor: f64,
    /// Time budget of one solve [us]; 0 means none.
    pub max_time_us: u64,
    /// Stationarity tolerance: `||grad_u L||_inf <= tol * max(1, |J|) / N`.
    pub tolerance_stationarity: f64,
    /// Primal tolerance [m]: `|g + t - s|_inf` of every row (it bounds the violation).
    pub tolerance_constraint_m: f64,
    /// Complementarity tolerance: the average `z t` at most this, relative to `max(1, |J|)`.
    pub tolerance_complementarity: f64,
    /// Exact Hessian of the Lagrangian (the thrust-direction curvature weighted by the costates)
    /// instead of Gauss-Newton; a stage whose exact factorization is not positive definite falls
    /// back to Gauss-Newton for that iteration.
    pub exact_hessian: bool,
    /// Quadratic penalty `rho` of the soft problem `J + (rho/2) sum s^2` solved when the start is
    /// already inside the safety distance (or the hard problem fails).
    pub soft_penalty: f64,
    /// Initial barrier parameter `mu_0` of a cold start from hover (collision slacks
    /// `t >= 1` m, multipliers `mu_0 / t`).
    pub initial_barrier: f64,
    /// Initial barrier parameter of a start from any other guess without matching multipliers
    /// (a primal warm start: collision slacks `t >= 0.01` m, multipliers `mu_0 / t`).
    pub guess_barrier: f64,
    /// Fraction-to-the-boundary factor `tau` of the step lengths, in (0, 1); the iteration uses
    /// `max(tau, 1 - mu)` (as IPOPT), so that it does not cap the barrier decrease near the
    /// solution.
    pub fraction_to_boundary: f64,
    /// Reuse the previous solve's slacks and multipliers, shifted one stage, when the new `u`
    /// is the shifted previous solution (`ocp::shift_warm_start`).
    pub warm_start_duals: bool,
    /// Initial barrier parameter of a warm start.
    pub warm_barrier: f64,
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            max_iterations: 100,
            iteration_budget: 14,
            acceptable_after_iterations: 8,
            acceptable_factor: 1000.0,
            max_time_us: 20_000,
            tolerance_stationarity: 1e-4,
            tolerance_constraint_m: 1e-6,
            tolerance_complementarity: 1e-9,
            exact_hessian: true,
            soft_penalty: 1e6,
            initial_barrier: 1.0,
            guess_barrier: 1e-4,
            fraction_to_boundary: 0.995,
            warm_start_duals: true,
            warm_barrier: 1e-5,
        }
    }
}

impl SqpSettings {
    /// Key table of `[solver.sqp]` (see [`crate::settings_doc`]).
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("max_iterations", "-", AT_LEAST_ONE, "Maximum SQP (Newton) iterations per solve, one Riccati factorization each"),
        key("iteration_budget", "-", ANY_COUNT, "Iterations of a hard solve continuing the previous answer before its first iterate within acceptable_factor x tolerance_constraint_m of every row is returned (not_converged); 0 = none"),
        key("acceptable_after_iterations", "-", ANY_COUNT, "From this iteration on, a hard solve continuing the previous answer stops at the first iterate at the acceptable level (status acceptable); 0 = never"),
        key("acceptable_factor", "-", Allowed::at_least(1.0), "The acceptable level: stationarity, primal residual and complementarity within this factor of their tolerances (collision rows within tolerance_constraint_m)"),
        key("max_time_us", "us", ANY_COUNT, "Time budget of one solve; 0 = none (then the control period is the budget of the simulator's check)"),
        key("tolerance_stationarity", "-", POSITIVE, "Stationarity tolerance: `||grad_u L||_inf <= tol max(1, |J|) / N`"),
        key("tolerance_constraint_m", "m", POSITIVE, "Primal tolerance `|g + t - s|_inf` of every row (bounds the violation)"),
        key("tolerance_complementarity", "-", POSITIVE, "Largest average `z t` at convergence, relative to `max(1, |J|)`"),
        key("exact_hessian", "-", Allowed::Bool, "Exact Lagrangian Hessian (Gauss-Newton where a stage is not positive definite) instead of Gauss-Newton"),
        key("soft_penalty", "-", POSITIVE, "Penalty `rho` of the soft problem `J + (rho/2) sum s^2` solved when the start is inside `d_s` or the hard problem fails"),
        key("initial_barrier", "-", POSITIVE, "Barrier parameter `mu_0` of a cold start from hover"),
        key("guess_barrier", "-", POSITIVE, "Barrier parameter of a start from any other guess without multipliers"),
        key("fraction_to_boundary", "-", OPEN_FRACTION, "Fraction-to-the-boundary factor `tau` of the step lengths (used as `max(tau, 1 - mu)`)"),
        key("warm_start_duals", "-", Allowed::Bool, "Reuse the previous solve's slacks and multipliers, shifted one stage"),
        key("warm_barrier", "-", POSITIVE, "Barrier parameter of a warm start"),
    ];

    /// Checks every field; names the first bad one (`solver.sqp.<field>`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.max_iterations == 0 {
            return Err(ConfigError::bad("solver.sqp.max_iterations", "must be >= 1"));
        }
        if !(self.acceptable_factor.is_finite() && self.acceptable_factor >= 1.0) {
            return Err(ConfigError::bad(
                "solver.sqp.acceptable_factor",
                "must be a finite number >= 1",
            ));
        }
        check_positive("solver.sqp.tolerance_stationarity", self.tolerance_stationarity)?;
        check_positive("solver.sqp.tolerance_constraint_m", self.tolerance_constraint_m)?;
        check_positive(
            "solver.sqp.tolerance_complementarity",
            self.tolerance_complementarity,
        )?;
        check_positive("solver.sqp.soft_penalty", self.soft_penalty)?;
        check_positive("solver.sqp.initial_barrier", self.initial_barrier)?;
        check_positive("solver.sqp.guess_barrier", self.guess_barrier)?;
        check_positive("solver.sqp.warm_barrier", self.warm_barrier)?;
        if !(self.fraction_to_boundary > 0.0 && self.fraction_to_boundary < 1.0) {
            return Err(ConfigError::bad(
                "solver.sqp.fraction_to_boundary",
                "must be in (0, 1)",
            ));
        }
        Ok(())
    }
}
