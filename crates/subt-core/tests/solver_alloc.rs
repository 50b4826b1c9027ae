//! The solve loop allocates nothing after set-up: a counting global allocator.
//!
//! One exception, in the `optimization_engine` crate itself: `PANOCEngine::init` builds a
//! `LipschitzEstimator`, whose constructor allocates one `n`-vector, at the start of every
//! PANOC solve. The OpEn backends therefore allocate exactly once per inner (PANOC) solve,
//! i.e. once per outer iteration, and nothing else; the test pins that count.

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::counted;

use subt_core::ocp::{shift_warm_start, OcpParams};
use subt_core::solver::SolverBackend;
use subt_core::Settings;

#[test]
fn solve_allocates_nothing_after_setup() {
    let p = OcpParams {
        x0: [1.0, 0.9, 0.3, 0.0, 0.05, 0.0, 2.2, 8.0, 1.6, 3.0, 3.0],
        z_ref_m: 1.2,
        vx_ref_mps: 1.2,
        vy_ref_mps: 0.3,
        u_prev: [0.0, 0.0, 9.8],
        safety_distance_m: 1.0,
    };
    for backend in SolverBackend::all() {
        let mut settings = Settings::default();
        settings.solver.backend = *backend;
        let mut solver = settings.build_solver();
        let mut u = vec![0.0; settings.ocp.n_decision()];
        for uj in u.chunks_exact_mut(3) {
            uj[2] = 9.8;
        }
        solver.solve(&p, &mut u).unwrap(); // warm-up (lazy one-time set-up, if any)
        let mut q = p;
        let (inner_solves, allocations) = counted(|| {
            let mut inner_solves = 0;
            for k in 0..5 {
                shift_warm_start(&mut u);
                q.x0[6] -= 0.05 * k as f64; // the wall comes closer: constraints active
                let report = solver.solve(&q, &mut u).unwrap();
                assert!(report.cost.is_finite());
                inner_solves += report.outer_iterations;
            }
            inner_solves
        });
        let expected = match backend {
            SolverBackend::OpenPenalty | SolverBackend::OpenAlm => inner_solves,
            SolverBackend::Sqp => 0,
        };
        assert_eq!(
            allocations,
            expected,
            "{}: {allocations} allocations in 5 solves ({inner_solves} inner solves)",
            backend.as_str()
        );
    }
}
