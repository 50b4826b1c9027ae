//! Solver settings: backend choice, tolerances and budgets, validated once.

use serde::{Deserialize, Serialize};

use crate::validate::{check_positive, ConfigError};

/// Which solver backend runs the NMPC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverBackend {
    /// The paper's solver: OpEn PANOC inside a quadratic penalty method on
    /// `max(0, g) = 0` (F2 form).
    OpenPenalty,
    /// OpEn PANOC inside the augmented Lagrangian method on `g in (-inf, 0]` (F1 form).
    OpenAlm,
    /// Riccati-based primal-dual interior-point SQP ([`super::SqpSolver`], `[solver.sqp]`).
    Sqp,
}

impl SolverBackend {
    /// Parses a backend name as written in settings and on the command line.
    pub fn parse(name: &str) -> Result<Self, ConfigError> {
        match name {
            "open-penalty" => Ok(SolverBackend::OpenPenalty),
            "open-alm" => Ok(SolverBackend::OpenAlm),
            "sqp" => Ok(SolverBackend::Sqp),
            other => Err(ConfigError::bad(
                "solver.backend",
                format!("unknown backend `{other}` (expected open-penalty, open-alm or sqp)"),
            )),
        }
    }

    /// Every backend, in the order benchmarks list them.
    pub fn all() -> &'static [SolverBackend] {
        &[
            SolverBackend::OpenPenalty,
            SolverBackend::OpenAlm,
            SolverBackend::Sqp,
        ]
    }

    /// The name as written in settings.
    pub fn as_str(&self) -> &'static str {
        match self {
            SolverBackend::OpenPenalty => "open-penalty",
            SolverBackend::OpenAlm => "open-alm",
            SolverBackend::Sqp => "sqp",
        }
    }
}

/// Tolerances and budgets of the solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSettings {
    /// Backend. Default: `sqp` (as accurate as `open-alm` on every anchor instance, ~10x faster).
    pub backend: SolverBackend,
    /// Final inner (PANOC fixed-point residual) tolerance `epsilon`.
    pub tolerance: f64,
    /// Inner tolerance of the first outer iteration.
    pub initial_tolerance: f64,
    /// Factor by which the inner tolerance shrinks per outer iteration, in (0, 1).
    pub tolerance_update_factor: f64,
    /// Constraint tolerance `delta` [m]: `||max(0, g)|| <= delta` (penalty) or the
    /// multiplier change test (ALM).
    pub constraint_tolerance_m: f64,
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
    /// Penalty `rho` of the soft problem `J + (rho/2) sum max(0, g)^2` that the OpEn
    /// backends solve when the start is already inside the safety distance (the anchors'
    /// least-violating reference uses 1e6).
    pub soft_penalty: f64,
    /// Run PANOC in the variables `w` with `u = u_bar + L^{-T} w`, `L L^T` the cost Hessian
    /// at hover; the input box then joins the penalty/ALM terms. Does not change the answer.
    pub preconditioning: bool,
    /// Settings of the `sqp` backend.
    #[serde(default)]
    pub sqp: super::SqpSettings,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            backend: SolverBackend::Sqp,
            tolerance: 1e-8,
            initial_tolerance: 1e-4,
            tolerance_update_factor: 0.1,
            constraint_tolerance_m: 1e-6,
            initial_penalty: 1000.0,
            penalty_update_factor: 5.0,
            sufficient_decrease_coefficient: 0.1,
            max_outer_iterations: 30,
            max_inner_iterations: 5000,
            lbfgs_memory: 40,
            max_time_us: 0,
            constraint_scaling: true,
            constraint_scale_max: 1e4,
            preconditioning: false,
            soft_penalty: 1e6,
            sqp: super::SqpSettings::default(),
        }
    }
}

impl SolverSettings {
    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("solver.tolerance", self.tolerance)?;
        check_positive("solver.initial_tolerance", self.initial_tolerance)?;
        if !(self.tolerance_update_factor > 0.0 && self.tolerance_update_factor < 1.0) {
            return Err(ConfigError::bad(
                "solver.tolerance_update_factor",
                "must be in (0, 1)",
            ));
        }
        check_positive("solver.constraint_tolerance_m", self.constraint_tolerance_m)?;
        if !(self.initial_penalty.is_finite() && self.initial_penalty > 1e-12) {
            return Err(ConfigError::bad(
                "solver.initial_penalty",
                "must be finite and > 1e-12",
            ));
        }
        if !(self.penalty_update_factor.is_finite() && self.penalty_update_factor > 1.0) {
            return Err(ConfigError::bad(
                "solver.penalty_update_factor",
                "must be finite and > 1",
            ));
        }
        if !(self.sufficient_decrease_coefficient > 0.0 && self.sufficient_decrease_coefficient < 1.0) {
            return Err(ConfigError::bad(
                "solver.sufficient_decrease_coefficient",
                "must be in (0, 1)",
            ));
        }
        if self.max_outer_iterations == 0 {
            return Err(ConfigError::bad("solver.max_outer_iterations", "must be >= 1"));
        }
        if self.max_inner_iterations == 0 {
            return Err(ConfigError::bad("solver.max_inner_iterations", "must be >= 1"));
        }
        check_positive("solver.constraint_scale_max", self.constraint_scale_max)?;
        check_positive("solver.soft_penalty", self.soft_penalty)?;
        if self.lbfgs_memory == 0 || self.lbfgs_memory > 100 {
            return Err(ConfigError::bad("solver.lbfgs_memory", "must be in 1..=100"));
        }
        self.sqp.validate()?;
        Ok(())
    }
}
