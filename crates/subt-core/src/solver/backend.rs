//! The one trait every solver backend implements, and the constructor that picks a backend
//! from `[solver]` ([`build_solver`]).

use super::{OpenMethod, OpenSolver, SolveReport, SolverBackend, SolverError, SolverSettings, SqpSolver};
use crate::model::ModelSettings;
use crate::ocp::planes::PlanesParams;
use crate::ocp::{OcpParams, OcpSettings};

/// A solver of the OCP of [`crate::ocp`].
pub trait Solver {
    /// Solves for the parameters `p`. `u` (3N numbers) holds the initial guess on entry
    /// (warm start) and the answer on return. `u` is always finite and inside the input box
    /// on return, even on error.
    fn solve(&mut self, p: &OcpParams, u: &mut [f64]) -> Result<SolveReport, SolverError>;

    /// Solves the K-plane OCP of `docs/ocp_planes.md` ([`crate::ocp::planes`]) for `p`, with
    /// `u` as in [`Solver::solve`]. A backend that does not solve it yet returns
    /// [`SolverError::Backend`] (and `u` projected into the input box).
    fn solve_planes(&mut self, p: &PlanesParams, u: &mut [f64]) -> Result<SolveReport, SolverError> {
        let _ = p;
        for v in u.iter_mut().filter(|v| !v.is_finite()) {
            *v = 0.0;
        }
        Err(SolverError::Backend {
            backend: self.name(),
            reason: "the K-plane OCP is not implemented in this backend".to_string(),
        })
    }

    /// Short backend name, e.g. `open-penalty`.
    fn name(&self) -> &'static str;
}

/// Builds the backend named by `solver.backend` for the OCP of `model` and `ocp`, with that
/// backend's own table of `solver` (`crate::config::Settings::build_solver` passes its sections).
pub fn build_solver(
    model: &ModelSettings,
    ocp: &OcpSettings,
    solver: &SolverSettings,
) -> Box<dyn Solver + Send> {
    match solver.backend {
        SolverBackend::OpenPenalty => {
            Box::new(OpenSolver::new(model, ocp, OpenMethod::Penalty, &solver.open))
        }
        SolverBackend::OpenAlm => Box::new(OpenSolver::new(model, ocp, OpenMethod::Alm, &solver.open)),
        SolverBackend::Sqp => Box::new(SqpSolver::new(model, ocp, &solver.sqp)),
    }
}
