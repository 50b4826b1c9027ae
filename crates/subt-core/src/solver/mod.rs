//! Solver backends behind one trait. The workspace of each backend is built once in its
//! constructor; `solve` allocates nothing.

mod open;
mod precondition;
mod report;
mod settings;
pub mod sqp;

pub use open::OpenSolver;
pub use precondition::Preconditioner;
pub use report::{SolveReport, SolveStatus, SolverError};
pub use settings::{SolverBackend, SolverSettings};
pub use sqp::{SqpSettings, SqpSolver};

use crate::ocp::OcpParams;

/// A solver of the OCP of [`crate::ocp`].
pub trait Solver {
    /// Solves for the parameters `p`. `u` (3N numbers) holds the initial guess on entry
    /// (warm start) and the answer on return. `u` is always finite and inside the input box
    /// on return, even on error.
    fn solve(&mut self, p: &OcpParams, u: &mut [f64]) -> Result<SolveReport, SolverError>;

    /// Short backend name, e.g. `open-penalty`.
    fn name(&self) -> &'static str;
}

/// Builds the backend named by `settings.solver.backend`.
pub fn build_solver(settings: &crate::config::Settings) -> Box<dyn Solver + Send> {
    match settings.solver.backend {
        SolverBackend::OpenPenalty | SolverBackend::OpenAlm => Box::new(OpenSolver::new(settings)),
        SolverBackend::Sqp => Box::new(SqpSolver::new(settings)),
    }
}
