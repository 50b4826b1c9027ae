//! What a solve returns: a status (not an error) and the numbers behind it.

use serde::{Deserialize, Serialize};

/// How a solve ended. A status, not an error: `u` always holds a usable, finite answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveStatus {
    /// Converged: tolerances met, constraints satisfied to the constraint tolerance.
    Converged,
    /// Stopped at the acceptable level (IPOPT's "solved to acceptable level", Clarabel's
    /// `AlmostSolved`): past a number of iterations, every collision row satisfied to the
    /// constraint tolerance and the other residuals within a factor of their tolerances
    /// (`sqp`: `acceptable_after_iterations`, `acceptable_factor`). Flown like `Converged`.
    Acceptable,
    /// No feasible point (the start is already inside the safety distance and cannot leave
    /// it in time); `u` is the least-violating answer found.
    Infeasible,
    /// Iteration budget spent before the tolerances were met; `u` is the last iterate.
    NotConverged,
    /// Time budget spent; `u` is the last iterate.
    OutOfTime,
}

impl SolveStatus {
    /// Name as written in JSON output.
    pub fn as_str(&self) -> &'static str {
        match self {
            SolveStatus::Converged => "converged",
            SolveStatus::Acceptable => "acceptable",
            SolveStatus::Infeasible => "infeasible",
            SolveStatus::NotConverged => "not_converged",
            SolveStatus::OutOfTime => "out_of_time",
        }
    }
}

/// The outcome of one solve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// How it ended.
    pub status: SolveStatus,
    /// Cost `J(u)` of the returned `u` (recomputed, without penalty terms).
    pub cost: f64,
    /// Maximum collision-constraint violation `max(0, max g)` [m] of the returned `u`.
    pub max_violation_m: f64,
    /// Inner iterations in total (PANOC iterations, or QP iterations).
    pub iterations: usize,
    /// Outer iterations (penalty / ALM updates, or SQP steps).
    pub outer_iterations: usize,
    /// Final penalty parameter (0 where the backend has none).
    pub penalty: f64,
}

/// A solve that could not produce its answer; `u` then holds a safe finite fallback.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolverError {
    /// A parameter was NaN or infinite.
    #[error("parameter `{0}` is not finite")]
    NonFiniteParameter(String),
    /// `u` has the wrong length.
    #[error("decision vector has {got} entries, expected {expected}")]
    WrongDimension {
        /// Entries given.
        got: usize,
        /// Entries expected (3N).
        expected: usize,
    },
    /// The backend failed (e.g. a non-finite value inside the iteration).
    #[error("backend {backend} failed: {reason}")]
    Backend {
        /// Backend name.
        backend: &'static str,
        /// What happened.
        reason: String,
    },
}
