//! Random instances around (and beyond) the anchors' ranges, from hover, random and shifted
//! guesses: the `sqp` backend always returns a finite `u` in the box with a consistent report,
//! and nearly always `Converged` or `Infeasible`.

use subt_core::ocp::Ocp;
use subt_core::rng::SplitMix64;
use subt_core::solver::{SolveStatus, Solver, SqpSolver};
use subt_core::testing::{random_params, stress_guess, ParamRanges};
use subt_core::Settings;

#[test]
fn random_instances_and_guesses() {
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut ocp = Ocp::new(&settings.model, &settings.ocp);
    let (lo, hi) = (settings.ocp.input_min(), settings.ocp.input_max());
    let mut rng = SplitMix64(11);
    let mut u = vec![0.0; settings.ocp.n_decision()];
    let count = 300;
    let mut solved = 0;
    for k in 0..count {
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
        match r.status {
            SolveStatus::Converged => {
                assert!(viol <= 1e-6, "{k}: converged with violation {viol}");
                solved += 1;
            }
            SolveStatus::Infeasible => {
                assert!(viol > 1e-6, "{k}");
                solved += 1;
            }
            _ => {}
        }
    }
    assert!(
        solved * 100 >= 99 * count,
        "only {solved} of {count} converged or proved infeasible"
    );
}
