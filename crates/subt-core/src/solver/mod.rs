//! Solver backends behind one trait. The workspace of each backend is built once in its
//! constructor; `solve` allocates nothing.

mod backend;
mod open;
mod open_problem;
mod open_settings;
mod precondition;
mod report;
mod settings;
pub mod sqp;

pub use backend::{build_solver, Solver};
pub use open::OpenSolver;
pub use open_settings::{OpenMethod, OpenSettings};
pub use precondition::Preconditioner;
pub use report::{SolveReport, SolveStatus, SolverError};
pub use settings::{SolverBackend, SolverSettings};
pub use sqp::{SqpSettings, SqpSolver};
