//! Solving instances with timing: the shared core of `subt solve` and `subt bench`.

use std::time::Instant;

use serde::Serialize;
use subt_core::ocp::OcpParams;
use subt_core::solver::Solver;
use subt_core::stats::quantile_sorted;

/// One solved instance, as written by `subt solve` and `subt bench`.
#[derive(Debug, Clone, Serialize)]
pub struct SolveRecord {
    /// Instance id.
    pub id: String,
    /// `converged`, `acceptable`, `infeasible`, `not_converged`, `out_of_time`, or `error`.
    pub status: String,
    /// The returned decision vector (3N, stage-major).
    pub u: Vec<f64>,
    /// Cost `J(u)`.
    pub cost: f64,
    /// Maximum constraint violation [m].
    pub max_violation: f64,
    /// Inner iterations.
    pub iterations: usize,
    /// Outer iterations.
    pub outer_iterations: usize,
    /// Solve time [us]: the median over the repeats (nearest rank, `subt_core::stats`: the
    /// lower middle one of an even count), measured around `solve` alone.
    pub solve_time_us: f64,
    /// Error message, when the solver returned an error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// Solves `p` from the initial guess `u0` `repeats` times (each from a fresh copy of `u0`)
/// and returns the last answer with the median time.
pub fn solve_timed(
    solver: &mut dyn Solver,
    id: &str,
    p: &OcpParams,
    u0: &[f64],
    repeats: usize,
) -> SolveRecord {
    solve_timed_after(solver, id, p, u0, repeats, &mut |_| {})
}

/// As [`solve_timed`], with `prepare` run (untimed) before each repeat: e.g. re-solving the
/// previous instance, so that every timed warm solve follows its own predecessor, as in a
/// receding-horizon loop.
pub fn solve_timed_after(
    solver: &mut dyn Solver,
    id: &str,
    p: &OcpParams,
    u0: &[f64],
    repeats: usize,
    prepare: &mut dyn FnMut(&mut dyn Solver),
) -> SolveRecord {
    let mut times = Vec::with_capacity(repeats.max(1));
    let mut u = u0.to_vec();
    let mut last = None;
    for _ in 0..repeats.max(1) {
        prepare(solver);
        u.copy_from_slice(u0);
        let t0 = Instant::now();
        let r = solver.solve(p, &mut u);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        last = Some(r);
    }
    times.sort_by(f64::total_cmp);
    let solve_time_us = quantile_sorted(&times, 0.5).unwrap_or(f64::NAN);
    match last.expect("at least one repeat") {
        Ok(rep) => SolveRecord {
            id: id.to_string(),
            status: rep.status.as_str().to_string(),
            u,
            cost: rep.cost,
            max_violation: rep.max_violation_m,
            iterations: rep.iterations,
            outer_iterations: rep.outer_iterations,
            solve_time_us,
            error: None,
        },
        Err(e) => SolveRecord {
            id: id.to_string(),
            status: "error".to_string(),
            u,
            cost: f64::NAN,
            max_violation: f64::NAN,
            iterations: 0,
            outer_iterations: 0,
            solve_time_us,
            error: Some(e.to_string()),
        },
    }
}
