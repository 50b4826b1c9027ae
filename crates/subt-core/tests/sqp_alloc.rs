//! `SqpSolver::solve` (and `solve_planes` with all `K_MAX` rows) allocates nothing after the first call (a counting global allocator;
//! this file holds only this test, and only the test thread's allocations are counted, so
//! the test harness's own threads cannot make it flaky).

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::{counted, counter_is_live};

use subt_core::ocp::planes::{PlaneRow, PlanesParams, FLOOR_NORMAL, K_MAX};
use subt_core::ocp::{shift_warm_start, Ocp, OcpParams};
use subt_core::solver::{Solver, SqpSolver};
use subt_core::Settings;

#[test]
fn solve_does_not_allocate_after_the_first_call() {
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let ocp = Ocp::new(&settings.model, &settings.ocp);
    let free = OcpParams::from_vector(&[
        1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 8.0, 8.0, 3.0, 3.0, 4.0, 1.2, 0.8, 0.0, 0.0, 0.0, 9.8, 1.0,
    ]);
    let wall = OcpParams::from_vector(&[
        1.0, 0.8, 0.0, 0.0, 0.0, 0.0, 2.0, 8.0, 3.0, 3.0, 4.0, 1.0, 1.2, 0.0, 0.0, 0.0, 9.8, 1.0,
    ]);
    // already inside the safety distance: the soft problem
    let inside = OcpParams::from_vector(&[
        1.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.8, 8.0, 3.0, 3.0, 4.0, 1.0, 1.0, 0.0, 0.0, 0.0, 9.8, 1.0,
    ]);
    // infeasible although outside d_s: the hard run gives up, the soft run takes over
    let too_fast = OcpParams::from_vector(&[
        1.0, 3.0, 0.0, 0.0, 0.0, 0.0, 1.3, 8.0, 3.0, 3.0, 4.0, 1.0, 1.0, 0.0, 0.0, 0.0, 9.8, 1.0,
    ]);
    let mut u = vec![0.0; settings.ocp.n_decision()];
    ocp.hover_guess(&mut u);
    solver.solve(&free, &mut u).unwrap();
    let ((), allocations) = counted(|| {
        for p in [&free, &wall, &inside, &too_fast, &wall] {
            solver.reset();
            ocp.hover_guess(&mut u);
            let r = solver.solve(p, &mut u).unwrap();
            shift_warm_start(&mut u);
            let r2 = solver.solve(p, &mut u).unwrap();
            assert!(r.iterations > 0 && r2.iterations > 0);
            // a guess that is neither hover nor the previous answer (primal warm start)
            for (i, v) in u.iter_mut().enumerate() {
                *v = if i % 3 == 2 { 9.0 } else { 0.05 };
            }
            solver.solve(p, &mut u).unwrap();
        }
        // the K-plane OCP with all K_MAX rows (and one inside its safety distance: soft)
        let mut planes = PlanesParams::from_axes(&wall);
        planes.rows.clear();
        for k in 0..K_MAX - 1 {
            let a = k as f64 * std::f64::consts::TAU / (K_MAX - 1) as f64;
            let normal = [a.cos() * 0.96, a.sin() * 0.96, 0.28];
            planes.rows.push(PlaneRow::new(normal, 1.5 + 0.1 * k as f64, 1.0));
        }
        planes.rows.push(PlaneRow::new(FLOOR_NORMAL, 0.9, 0.5));
        let mut inside_floor = planes;
        inside_floor.rows.clear();
        for r in planes.rows.as_slice() {
            let mut r = *r;
            if r.normal == FLOOR_NORMAL {
                r.distance_m = 0.3;
            }
            inside_floor.rows.push(r);
        }
        for p in [&planes, &inside_floor, &planes] {
            ocp.hover_guess(&mut u);
            let r = solver.solve_planes(p, &mut u).unwrap();
            shift_warm_start(&mut u);
            let r2 = solver.solve_planes(p, &mut u).unwrap();
            assert!(r.iterations > 0 && r2.iterations > 0);
        }
    });
    assert!(counter_is_live(), "the counting allocator is not active");
    assert_eq!(allocations, 0, "solve allocated {allocations} times");
}
