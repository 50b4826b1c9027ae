//! The `sqp` backend on every shared anchor instance (`data/anchors/`), checked with the
//! crate's own `Ocp::cost_and_violation` against IPOPT's `reference.json`:
//! * feasible: `(J - J*) / max(1, |J*|) <= 1e-4`, violation <= 1e-4 m, status `Converged`;
//! * infeasible (`d_infeas`): status `Infeasible`, violation and soft objective
//!   `J + (rho/2) sum max(0, g)^2` as the soft reference's;
//! * warm start: the successor instances from the shifted cold solution, same criteria;
//! * the total iteration counts, cold and warm, no more than measured (a ratchet).

use subt_core::ocp::{shift_warm_start, Ocp};
use subt_core::solver::{Solver, SolverBackend, SqpSolver};
use subt_core::testing::{anchor_check as check, anchor_instances, anchor_reference};
use subt_core::Settings;

#[test]
fn every_anchor_instance_cold_and_warm() {
    let base = anchor_instances("instances.json");
    let succ = anchor_instances("instances_next.json");
    let refs = anchor_reference();
    let mut settings = Settings::default();
    settings.solver.backend = SolverBackend::Sqp;
    // no time budget: the test must not depend on the machine's load
    settings.solver.sqp.max_time_us = 0;
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut ocp = Ocp::new(&settings.model, &settings.ocp);
    let mut u = vec![0.0; settings.ocp.n_decision()];
    let mut failures = Vec::new();
    let (mut n_feasible, mut n_infeasible) = (0, 0);
    let (mut iters_cold, mut iters_warm) = (0, 0);
    let res = refs["results"].as_array().unwrap();
    let res_next = refs["results_next"].as_array().unwrap();
    assert_eq!(base.len(), 200);
    for i in 0..base.len() {
        let id = base[i].id.as_str();
        assert_eq!(res[i]["id"].as_str().unwrap(), id);
        let p = base[i].params;
        solver.reset();
        ocp.hover_guess(&mut u);
        let rep = solver.solve(&p, &mut u).unwrap_or_else(|e| panic!("{id}: {e}"));
        if res[i]["status"].as_str() == Some("optimal") {
            n_feasible += 1;
        } else {
            n_infeasible += 1;
        }
        failures.extend(check(&mut ocp, id, &p, &u, rep.status, true, &res[i]));
        let (j, viol) = ocp.cost_and_violation(&p, &u);
        assert!(
            (rep.cost - j).abs() <= 1e-12 * j.abs().max(1.0),
            "{id}: reported cost"
        );
        assert_eq!(rep.max_violation_m, viol, "{id}: reported violation");

        // warm: the successor from the shifted solution (and the solver's shifted multipliers)
        let idn = succ[i].id.as_str();
        assert_eq!(res_next[i]["id"].as_str().unwrap(), idn);
        let pn = succ[i].params;
        shift_warm_start(&mut u);
        let rep_w = solver.solve(&pn, &mut u).unwrap_or_else(|e| panic!("{idn}: {e}"));
        failures.extend(check(&mut ocp, idn, &pn, &u, rep_w.status, true, &res_next[i]));
        assert!(
            rep_w.iterations <= rep.iterations + 3,
            "{idn}: warm start took {} iterations, cold {}",
            rep_w.iterations,
            rep.iterations
        );
        iters_cold += rep.iterations;
        iters_warm += rep_w.iterations;
    }
    assert_eq!((n_feasible, n_infeasible), (188, 12));
    // The slack floors and the dual warm start are tuning: a wrong one costs iterations, not
    // accuracy. Pinned as a ratchet (deterministic counts, measured 2026-12-23: 1283 cold,
    // 526 warm; the mutants of `init_warm`'s floors, its shift and the hover test took
    // 531-583 warm or 1518 cold): a change that needs more must say so here.
    assert!(
        iters_cold <= 1283 && iters_warm <= 526,
        "cold {iters_cold} (was 1283), warm {iters_warm} (was 526) iterations"
    );
    // the warm start pays: far fewer Newton iterations in total
    assert!(
        2 * iters_warm < iters_cold,
        "warm {iters_warm} vs cold {iters_cold} iterations"
    );
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
