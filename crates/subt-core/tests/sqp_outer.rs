//! The `sqp` backend's outer loop (`solver/sqp/driver.rs`), seen from outside: what a soft
//! run returns when it stops early, and how close the default tolerances bring an answer to
//! the true optimum. Both were blind spots of the mutation run of 2026-12-22
//! (docs/mutation-testing.md).

use subt_core::ocp::{Ocp, OcpParams};
use subt_core::solver::{SolveStatus, Solver, SqpSolver};
use subt_core::testing::{anchor_instances, soft_objective};
use subt_core::Settings;

/// Starts inside `d_s` (soft from the first iteration): a wall `d` ahead, or beside, closing.
fn inside(dxp: f64, dyp: f64, vx: f64) -> OcpParams {
    OcpParams::from_vector(&[
        1.0, vx, 0.1, 0.0, 0.0, 0.0, dxp, 8.0, dyp, 3.0, 4.0, 1.0, 1.2, 0.0, 0.0, 0.0, 9.8, 1.0,
    ])
}

/// The soft objective of the answer after each budget of `1..=max` iterations, from hover
/// and a cold solver each time.
fn soft_by_budget(p: &OcpParams, max: usize) -> Vec<(f64, SolveStatus)> {
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let rho = settings.solver.sqp.soft_penalty;
    let mut ocp = Ocp::new(&settings.model, &settings.ocp);
    let mut u = vec![0.0; settings.ocp.n_decision()];
    ocp.hover_guess(&mut u);
    let mut out = vec![(soft_objective(&mut ocp, p, &u, rho), SolveStatus::NotConverged)];
    for budget in 1..=max {
        if out.last().unwrap().1 != SolveStatus::NotConverged {
            break;
        }
        settings.solver.sqp.max_iterations = budget;
        let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
        ocp.hover_guess(&mut u);
        let r = solver.solve(p, &mut u).unwrap();
        assert!(r.penalty > 0.0, "{p:?}: starts inside d_s, a soft run");
        // the report describes the answer returned (the best iterate), not the last one
        let (cost, violation_m) = ocp.cost_and_violation(p, &u);
        assert!(
            (r.cost - cost).abs() <= 1e-12 * cost.abs().max(1.0),
            "{p:?}, {budget}: {r:?}"
        );
        assert_eq!(r.max_violation_m, violation_m, "{p:?}, {budget}: {r:?}");
        out.push((soft_objective(&mut ocp, p, &u, rho), r.status));
    }
    out
}

/// A soft run (the start inside `d_s`) that stops early returns the best iterate it has
/// seen by the soft objective: so the answer never gets worse with more iterations, and never
/// worse than the hover start. Interior-point iterates themselves are not monotone in it
/// (the barrier is part of each step's objective): returning the last one would break this.
#[test]
fn an_early_stopped_soft_run_returns_its_best_iterate() {
    let mut rises = 0;
    for (dxp, dyp, vx) in [(0.7, 3.0, 0.8), (0.5, 0.9, 1.0), (0.9, 0.6, 0.3), (0.3, 3.0, 1.2)] {
        let p = inside(dxp, dyp, vx);
        let by = soft_by_budget(&p, 100);
        for (k, w) in by.windows(2).enumerate() {
            let (before, after) = (w[0].0, w[1].0);
            assert!(
                after <= before * (1.0 + 1e-12),
                "{p:?}: soft objective {after} after {} iterations, {before} after {k}",
                k + 1
            );
            rises += usize::from(after < before * (1.0 - 1e-9));
        }
        // converged to the soft problem's optimum: inside d_s at the start, a violation stays
        assert_eq!(by.last().unwrap().1, SolveStatus::Infeasible, "{p:?}: {by:?}");
    }
    assert!(rises > 10, "the budgets must change the answer ({rises} changes)");
}

/// The default tolerances bring the answer to the optimum in `u`, not only in cost: on the
/// 188 feasible anchors, the inputs of 95 % of the answers are within 1e-4 of those of a
/// solve at 1000x tighter tolerances, and every cost within 1e-6 (relative). Measured
/// 2026-12-23: 5.9e-5 and 2.4e-7; with the primal test dropped (`&&` -> `||`) 5.1e-4 and
/// 1.4e-5, with the complementarity test loosened to `tol + scale` 2.1e-4 and 1.2e-6. The
/// stationarity test is not the binding one: loosened 1600x it gives 6.4e-5 and 2.4e-7.
#[test]
fn default_tolerances_reach_the_optimum_in_u() {
    let base = anchor_instances("instances.json");
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let mut tight = settings.clone();
    tight.solver.sqp.tolerance_stationarity *= 1e-3;
    tight.solver.sqp.tolerance_complementarity *= 1e-3;
    tight.solver.sqp.tolerance_constraint_m *= 1e-3;
    tight.solver.sqp.max_iterations *= 4;
    let mut a = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut b = SqpSolver::new(&tight.model, &tight.ocp, &tight.solver.sqp);
    let mut ocp = Ocp::new(&settings.model, &settings.ocp);
    let n = settings.ocp.n_decision();
    let (mut du, mut worst_gap) = (Vec::new(), 0.0f64);
    let (mut ua, mut ub) = (vec![0.0; n], vec![0.0; n]);
    for inst in &base {
        ocp.hover_guess(&mut ua);
        ocp.hover_guess(&mut ub);
        let ra = a.solve(&inst.params, &mut ua).unwrap();
        let rb = b.solve(&inst.params, &mut ub).unwrap();
        a.reset();
        b.reset();
        if rb.status != SolveStatus::Converged {
            continue; // the infeasible anchors (soft answers: sqp_anchors checks them)
        }
        assert_eq!(ra.status, SolveStatus::Converged, "{}", inst.id);
        let (ja, _) = ocp.cost_and_violation(&inst.params, &ua);
        let (jb, _) = ocp.cost_and_violation(&inst.params, &ub);
        worst_gap = worst_gap.max(((ja - jb) / jb.abs().max(1.0)).abs());
        du.push(ua.iter().zip(&ub).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max));
    }
    assert_eq!(du.len(), 188);
    du.sort_by(f64::total_cmp);
    let q95 = du[du.len() * 95 / 100];
    assert!(
        q95 <= 1e-4,
        "95 % of the answers within {q95:.2e} of the tight ones in u"
    );
    assert!(worst_gap <= 1e-6, "cost gap {worst_gap:.2e}");
}

/// Outside `d_s` but too fast to stop short of the wall: the hard problem has no feasible
/// point, its collision multipliers grow past the soft penalty and the soft problem takes over
/// well before the hard run's half of the budget (`max_iterations / 2` = 50): converged to the
/// soft optimum (`Infeasible`) in 38-66 iterations in all (measured 2026-12-23; without the
/// switch two of them run out of iterations and the others take 78-84).
#[test]
fn an_infeasible_start_outside_d_s_switches_to_soft_early() {
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let ocp = Ocp::new(&settings.model, &settings.ocp);
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut u = vec![0.0; settings.ocp.n_decision()];
    for (dxp, vx) in [(1.05, 3.0), (1.2, 4.0), (1.5, 5.0), (1.02, 2.0)] {
        let p = inside(dxp, 3.0, vx);
        assert!(dxp > p.safety_distance_m, "starts outside d_s");
        ocp.hover_guess(&mut u);
        solver.reset();
        let r = solver.solve(&p, &mut u).unwrap();
        assert_eq!(r.status, SolveStatus::Infeasible, "{p:?}: {r:?}");
        assert!(r.penalty > 0.0 && r.iterations <= 70, "{p:?}: {r:?}");
    }
}

/// `reset` forgets the previous solve: given its own answer back (which would warm-start the
/// multipliers), the next solve is bit for bit a fresh solver's from that guess (the same
/// answer in the same number of iterations); without `reset`, the warm start changes both.
#[test]
fn reset_makes_the_next_solve_a_fresh_solvers() {
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let ocp = Ocp::new(&settings.model, &settings.ocp);
    let a = OcpParams::from_vector(&[
        1.0, 0.8, 0.0, 0.0, 0.0, 0.0, 2.0, 8.0, 3.0, 3.0, 4.0, 1.0, 1.2, 0.0, 0.0, 0.0, 9.8, 1.0,
    ]);
    let new = || SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut first = vec![0.0; settings.ocp.n_decision()];
    ocp.hover_guess(&mut first);
    new().solve(&a, &mut first).unwrap();
    // a fresh solver from the answer: cold multipliers
    let mut u_fresh = first.clone();
    let it_fresh = new().solve(&a, &mut u_fresh).unwrap().iterations;
    // a used solver given its answer back, after reset and without
    let again = |reset: bool| {
        let mut solver = new();
        let mut u = vec![0.0; first.len()];
        ocp.hover_guess(&mut u);
        solver.solve(&a, &mut u).unwrap();
        assert_eq!(u, first);
        if reset {
            solver.reset();
        }
        let it = solver.solve(&a, &mut u).unwrap().iterations;
        (it, u)
    };
    assert_eq!(again(true), (it_fresh, u_fresh.clone()), "after reset");
    let (it_warm, _) = again(false);
    assert!(
        it_warm < it_fresh,
        "warm {it_warm} vs cold {it_fresh}: the test must be able to fail"
    );
}

/// Two more starts, pinned as a ratchet of deterministic iteration totals over the 200
/// anchors (measured 2026-12-23): re-solving from the answer itself (its duals as they are,
/// `WarmStart::Unchanged`) 294, and cold from a guess that is not hover (the answer scaled
/// by 1.01: `ColdStart::FromGuess`, its own slack floors) 899. Taking the unchanged answer
/// for a shifted one cost 508; the box rows' cold floor `1e-3 / t_min` 1103; a box margin of
/// `1e-6 / range` 912. A change that needs more must say so here.
#[test]
fn restarts_from_the_answer_and_from_a_guess_cost_no_more_iterations_than_measured() {
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let ocp = Ocp::new(&settings.model, &settings.ocp);
    let mut u = vec![0.0; settings.ocp.n_decision()];
    let (mut again, mut guess) = (0, 0);
    for inst in &anchor_instances("instances.json") {
        ocp.hover_guess(&mut u);
        solver.reset();
        solver.solve(&inst.params, &mut u).unwrap();
        again += solver.solve(&inst.params, &mut u).unwrap().iterations;
        solver.reset();
        u.iter_mut().for_each(|v| *v *= 1.01);
        guess += solver.solve(&inst.params, &mut u).unwrap().iterations;
    }
    assert!(
        again <= 294 && guess <= 899,
        "from the answer {again} (was 294), from a guess {guess} (was 899) iterations"
    );
}
