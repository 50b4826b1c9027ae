//! Random instances around (and beyond) the anchors' ranges, from hover, random and shifted
//! guesses: the `sqp` backend always returns a finite `u` in the box with a consistent report,
//! and nearly always `Converged` or `Infeasible` (with the real-time limits, which act on the
//! shifted guesses: or stopped at the acceptable level or the iteration budget).

use subt_core::ocp::Ocp;
use subt_core::rng::SplitMix64;
use subt_core::solver::{SolveStatus, Solver, SqpSolver};
use subt_core::testing::{random_params, stress_guess, ParamRanges};
use subt_core::Settings;

/// Statuses of the 300 solves: `[converged, acceptable, infeasible, at the budget, other]`.
fn stress(settings: &Settings) -> [usize; 5] {
    let sqp = &settings.solver.sqp;
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, sqp);
    let mut ocp = Ocp::new(&settings.model, &settings.ocp);
    let (lo, hi) = (settings.ocp.input_min(), settings.ocp.input_max());
    let mut rng = SplitMix64(11);
    let mut u = vec![0.0; settings.ocp.n_decision()];
    let mut counts = [0; 5];
    for k in 0..300 {
        let p = random_params(&mut rng, &ParamRanges::STRESS);
        stress_guess(k, &mut rng, &ocp, &mut solver, &mut u);
        let r = solver.solve(&p, &mut u).unwrap_or_else(|e| panic!("{k}: {e}"));
        assert!(u.iter().all(|v| v.is_finite()), "{k}");
        assert!(
            u.chunks_exact(3)
                .all(|uj| (0..3).all(|i| uj[i] >= lo[i] && uj[i] <= hi[i])),
            "{k}"
        );
        let (j, viol) = ocp.cost_and_violation(&p, &u);
        assert_eq!(viol, r.max_violation_m, "{k}");
        assert!((j - r.cost).abs() <= 1e-12 * j.abs().max(1.0), "{k}");
        let i = match r.status {
            SolveStatus::Converged => {
                assert!(viol <= 1e-6, "{k}: converged with violation {viol}");
                0
            }
            SolveStatus::Acceptable => {
                assert!(viol <= 1e-6, "{k}: acceptable with violation {viol}");
                assert!(r.iterations >= sqp.acceptable_after_iterations, "{k}: {r:?}");
                1
            }
            SolveStatus::Infeasible => {
                assert!(viol > 1e-6, "{k}");
                2
            }
            // the budget (of the hard run) stops only a (nearly) feasible iterate (the box clamp
            // may add ulps)
            SolveStatus::NotConverged if r.penalty == 0.0 && r.iterations >= sqp.iteration_budget => {
                assert!(
                    viol <= sqp.acceptable_factor * sqp.tolerance_constraint_m + 1e-9,
                    "{k}: {r:?}"
                );
                3
            }
            _ => 4,
        };
        counts[i] += 1;
    }
    counts
}

#[test]
fn random_instances_and_guesses() {
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    // run to the tolerances: nearly always `Converged` or `Infeasible`
    let mut exact = settings.clone();
    exact.solver.sqp.iteration_budget = 0;
    exact.solver.sqp.acceptable_after_iterations = 0;
    let c = stress(&exact);
    eprintln!("to the tolerances [converged, acceptable, infeasible, budget, other]: {c:?}");
    assert_eq!(c[1] + c[3], 0, "{c:?}");
    assert!(
        c[0] + c[2] >= 297,
        "only {} of 300 converged or proved infeasible: {c:?}",
        c[0] + c[2]
    );
    // with the real-time limits (the default; the shifted guesses, a third, are continuations):
    // the same, or stopped at the acceptable level or the budget
    let c = stress(&settings);
    eprintln!("real-time limits: {c:?}");
    assert!(c[1] + c[3] > 0, "the limits never acted: {c:?}");
    assert!(c[4] <= 3, "{c:?}");
}
