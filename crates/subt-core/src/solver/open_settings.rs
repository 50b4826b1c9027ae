//! Settings of the OpEn backends `open-penalty` and `open-alm` (TOML table `[solver.open]`),
//! validated with errors that name `solver.open.<field>`.

use serde::{Deserialize, Serialize};

use super::SolverBackend;
use crate::settings_doc::{key, Allowed, KeyDoc, ANY_COUNT, AT_LEAST_ONE, OPEN_FRACTION, POSITIVE};
use crate::validate::{check_positive, ConfigError};

/// Which outer method runs around PANOC.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpenMethod {
    /// Quadratic penalty on `max(0, g) = 0` (OpEn's F2 form, the paper's): backend `open-penalty`.
    Penalty,
    /// Augmented Lagrangian on `g in (-inf, 0]` (OpEn's F1 form): backend `open-alm`.
    Alm,
}

impl OpenMethod {
    /// The backend this method is.
    pub fn backend(self) -> SolverBackend {
        match self {
            OpenMethod::Penalty => SolverBackend::OpenPenalty,
            OpenMethod::Alm => SolverBackend::OpenAlm,
        }
    }
}

/// Tolerances, penalties, iteration limits and budget of the PANOC penalty / ALM solver
/// ([`super::OpenSolver`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OpenSettings {
    /// Final inner (PANOC fixed-point residual) tolerance `epsilon`.
    pub tolerance: f64,
    /// Inner tolerance of the first outer iteration.
    pub initial_tolerance: f64,
    /// Factor by which the inner tolerance shrinks per outer iteration, in (0, 1).
    pub tolerance_update_factor: f64,
    /// Constraint tolerance `delta` [m]: `||max(0, g)|| <= delta` (penalty) or the
    /// multiplier change test (ALM).
    pub tolerance_constraint_m: f64,
    /// Initial penalty parameter `c_0`.
    pub initial_penalty: f64,
    /// Penalty growth factor per outer iteration, > 1.
    pub penalty_update_factor: f64,
    /// Sufficient-decrease coefficient of the infeasibility that keeps the penalty, in (0, 1).
    pub sufficient_decrease_coefficient: f64,
    /// Maximum outer (penalty / ALM) iterations.
    pub max_outer_iterations: usize,
    /// Maximum inner (PANOC) iterations per outer iteration.
    pub max_inner_iterations: usize,
    /// L-BFGS memory of PANOC.
    pub lbfgs_memory: usize,
    /// Time budget of one solve [us]; 0 means none.
    pub max_time_us: u64,
    /// Scale each collision constraint (and box row) by the inverse norm of its gradient at
    /// hover, so that all have unit gradient in the penalty terms. Does not change the answer.
    pub constraint_scaling: bool,
    /// Largest scale factor of `constraint_scaling`.
    pub constraint_scale_max: f64,
    /// Penalty `rho` of the soft problem `J + (rho/2) sum max(0, g)^2` solved when the start
    /// is already inside the safety distance (the anchors' least-violating reference uses 1e6).
    pub soft_penalty: f64,
    /// Run PANOC in the variables `w` with `u = u_bar + L^{-T} w`, `L L^T` the cost Hessian
    /// at hover; the input box then joins the penalty/ALM terms. Does not change the answer.
    pub preconditioning: bool,
}

impl Default for OpenSettings {
    fn default() -> Self {
        OpenSettings {
            tolerance: 1e-8,
            initial_tolerance: 1e-4,
            tolerance_update_factor: 0.1,
            tolerance_constraint_m: 1e-6,
            initial_penalty: 1000.0,
            penalty_update_factor: 5.0,
            sufficient_decrease_coefficient: 0.1,
            max_outer_iterations: 30,
            max_inner_iterations: 5000,
            lbfgs_memory: 40,
            max_time_us: 0,
            constraint_scaling: true,
            constraint_scale_max: 1e4,
            soft_penalty: 1e6,
            preconditioning: false,
        }
    }
}

impl OpenSettings {
    /// Key table of `[solver.open]` (see [`crate::settings_doc`]).
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("tolerance", "-", POSITIVE, "Final PANOC fixed-point residual tolerance `epsilon`"),
        key("initial_tolerance", "-", POSITIVE, "PANOC tolerance of the first outer iteration"),
        key("tolerance_update_factor", "-", OPEN_FRACTION, "Factor by which the PANOC tolerance shrinks per outer iteration"),
        key("tolerance_constraint_m", "m", POSITIVE, "Constraint tolerance `delta`: largest violation `max(0, g)` (and ALM multiplier change) at convergence"),
        key("initial_penalty", "-", Allowed::above(1e-12), "Initial penalty parameter `c_0`"),
        key("penalty_update_factor", "-", Allowed::above(1.0), "Penalty growth factor per outer iteration"),
        key("sufficient_decrease_coefficient", "-", OPEN_FRACTION, "Infeasibility decrease per outer iteration that keeps the penalty"),
        key("max_outer_iterations", "-", AT_LEAST_ONE, "Maximum outer (penalty / ALM) iterations"),
        key("max_inner_iterations", "-", AT_LEAST_ONE, "Maximum PANOC iterations per outer iteration"),
        key("lbfgs_memory", "-", Allowed::Integer { min: 1, max: 100 }, "L-BFGS memory of PANOC"),
        key("max_time_us", "us", ANY_COUNT, "Time budget of one solve; 0 = none (then the control period is the budget of the simulator's check)"),
        key("constraint_scaling", "-", Allowed::Bool, "Scale each constraint row to unit gradient norm at hover (does not change the answer)"),
        key("constraint_scale_max", "-", POSITIVE, "Largest scale factor of `constraint_scaling`"),
        key("soft_penalty", "-", POSITIVE, "Penalty `rho` of the soft problem `J + (rho/2) sum max(0, g)^2` solved when the start is inside `d_s`"),
        key("preconditioning", "-", Allowed::Bool, "Run PANOC in `w`, `u = u_bar + L^-T w` (unit cost Hessian at hover; does not change the answer)"),
    ];

    /// Checks every field; names the first bad one (`solver.open.<field>`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("solver.open.tolerance", self.tolerance)?;
        check_positive("solver.open.initial_tolerance", self.initial_tolerance)?;
        if !(self.tolerance_update_factor > 0.0 && self.tolerance_update_factor < 1.0) {
            return Err(ConfigError::bad(
                "solver.open.tolerance_update_factor",
                "must be in (0, 1)",
            ));
        }
        check_positive("solver.open.tolerance_constraint_m", self.tolerance_constraint_m)?;
        if !(self.initial_penalty.is_finite() && self.initial_penalty > 1e-12) {
            return Err(ConfigError::bad(
                "solver.open.initial_penalty",
                "must be finite and > 1e-12",
            ));
        }
        if !(self.penalty_update_factor.is_finite() && self.penalty_update_factor > 1.0) {
            return Err(ConfigError::bad(
                "solver.open.penalty_update_factor",
                "must be finite and > 1",
            ));
        }
        if !(self.sufficient_decrease_coefficient > 0.0 && self.sufficient_decrease_coefficient < 1.0) {
            return Err(ConfigError::bad(
                "solver.open.sufficient_decrease_coefficient",
                "must be in (0, 1)",
            ));
        }
        if self.max_outer_iterations == 0 {
            return Err(ConfigError::bad(
                "solver.open.max_outer_iterations",
                "must be >= 1",
            ));
        }
        if self.max_inner_iterations == 0 {
            return Err(ConfigError::bad(
                "solver.open.max_inner_iterations",
                "must be >= 1",
            ));
        }
        check_positive("solver.open.constraint_scale_max", self.constraint_scale_max)?;
        check_positive("solver.open.soft_penalty", self.soft_penalty)?;
        if self.lbfgs_memory == 0 || self.lbfgs_memory > 100 {
            return Err(ConfigError::bad("solver.open.lbfgs_memory", "must be in 1..=100"));
        }
        Ok(())
    }
}
