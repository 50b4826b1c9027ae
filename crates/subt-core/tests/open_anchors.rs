//! The OpEn backends (`open-alm`, `open-penalty`) on a fast subset of the shared anchors
//! where the outer loop matters: feasible instances with collision constraints active at
//! IPOPT's optimum (among them the three where a plain penalty method misses 1e-4) and two
//! infeasible ones; checked with the crate's own cost and violation against IPOPT's
//! `reference.json` (`testing::anchor_check`: gap <= 1e-4, violation <= 1e-4 m; infeasible
//! ones reported infeasible), the README's accuracy claim for them.
//! The whole active set, re-checked by the independent evaluator, is
//! `crates/subt-cli/tests/anchors_open.rs`; this one runs in seconds, so that a mutation of
//! `solver/open.rs` (`tools/mutants.sh open`) is caught without it.

use subt_core::ocp::Ocp;
use subt_core::solver::{OpenMethod, OpenSolver, SolveStatus, Solver};
use subt_core::testing::{anchor_check, anchor_instances, anchor_reference, OPEN_PENALTY_KNOWN_MISSES};
use subt_core::Settings;

/// The subset (chosen for speed: the two slowest of the penalty method's misses, 114 and 115
/// at about 3 s each, are left to anchors_open.rs): a `b` instance with an active constraint,
/// `c_side` ones around the penalty method's first miss, and two infeasible ones.
const IDS: [&str; 7] = [
    "043_b_w3p5_v0p5",
    "100_c_side",
    "110_c_side",
    "111_c_side",
    "116_c_side",
    "188_d_infeas",
    "195_d_infeas",
];

/// Solves the subset cold with `method` (PANOC in the preconditioned variables, the input
/// box then among the penalty / ALM rows, if `preconditioning`); returns the ids that fail
/// `anchor_check`, with why.
fn failures(method: OpenMethod, preconditioning: bool, ids: &[&str]) -> Vec<(String, String)> {
    let mut s = Settings::default();
    s.solver.open.preconditioning = preconditioning;
    s.solver.open.max_time_us = 0; // accuracy, not the budget of a shared machine
    let insts = anchor_instances("instances.json");
    let refs = anchor_reference();
    let refs = refs["results"].as_array().unwrap();
    let mut ocp = Ocp::new(&s.model, &s.ocp);
    let mut u = vec![0.0; s.ocp.n_decision()];
    let mut bad = Vec::new();
    for &id in ids {
        let k = insts.iter().position(|i| i.id == id).expect(id);
        assert_eq!(refs[k]["id"].as_str(), Some(id));
        // cold, as `subt solve` does: a fresh solver (no multipliers from the last instance)
        let mut solver = OpenSolver::new(&s.model, &s.ocp, method, &s.solver.open);
        ocp.hover_guess(&mut u);
        let rep = solver
            .solve(&insts[k].params, &mut u)
            .unwrap_or_else(|e| panic!("{id}: {e}"));
        assert!(rep.iterations > 0, "{id}: no inner iteration reported");
        assert_ne!(
            rep.status,
            SolveStatus::OutOfTime,
            "{id}: out of time without a budget"
        );
        let (j, v) = ocp.cost_and_violation(&insts[k].params, &u);
        assert_eq!(
            (rep.cost, rep.max_violation_m),
            (j, v),
            "{id}: reported cost / violation"
        );
        if let Some(why) = anchor_check(&mut ocp, id, &insts[k].params, &u, rep.status, false, &refs[k]) {
            bad.push((id.to_string(), why));
        }
    }
    bad
}

#[test]
fn open_alm_solves_every_instance_of_the_subset() {
    let bad = failures(OpenMethod::Alm, false, &IDS);
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn open_penalty_misses_only_its_known_three_and_by_the_cost_only() {
    let bad = failures(OpenMethod::Penalty, false, &IDS);
    for (id, why) in &bad {
        assert!(OPEN_PENALTY_KNOWN_MISSES.contains(&id.as_str()), "{why}");
        assert!(
            why.contains(" gap ") && !why.contains("Infeasible"),
            "a miss by the cost gap only: {why}"
        );
    }
}

#[test]
fn open_alm_preconditioned_solves_every_instance_of_the_subset() {
    // the setting "does not change the answer": the same claim as without it, on the subset's
    // quicker half (preconditioned PANOC takes several times longer here)
    let bad = failures(
        OpenMethod::Alm,
        true,
        &["100_c_side", "110_c_side", "116_c_side", "195_d_infeas"],
    );
    assert!(bad.is_empty(), "{bad:#?}");
}
