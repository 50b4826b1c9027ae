//! Test support of subt-sim's tests (each no-allocation test file has `mod support;`): the
//! workspace's one counting global allocator, `crates/subt-core/tests/support/counting_alloc.rs`,
//! which counts only the allocations of the thread inside [`counting_alloc::counted`].

#[path = "../../../subt-core/tests/support/counting_alloc.rs"]
pub mod counting_alloc;

use subt_sim::runner::{write_log_csv, ClosedLoop, Controller, LogRow, RunOutcome, Scenario};

/// Flies `warm_up` control steps (each must keep the run going).
#[allow(dead_code)] // not every test binary that has `mod support;` flies a closed loop
pub fn fly_steps<C: Controller>(closed_loop: &mut ClosedLoop<C>, warm_up: usize) {
    for _ in 0..warm_up {
        assert!(closed_loop.step());
    }
}

/// Counts the allocations of the next `steps` control steps and asserts there are none (and
/// that the run did not end early); `what` names the flight in the failure message.
#[allow(dead_code)]
pub fn assert_steps_do_not_allocate<C: Controller>(
    closed_loop: &mut ClosedLoop<C>,
    steps: usize,
    what: &str,
) {
    let (flown, n) = counting_alloc::counted(|| (0..steps).filter(|_| closed_loop.step()).count());
    assert_eq!(flown, steps, "the loop ended early");
    assert!(counting_alloc::counter_is_live());
    assert_eq!(n, 0, "{n} allocations in {steps} {what}");
}

/// A flight's log as CSV without the two timing columns (`solve_us`, `solve_cpu_us`: they
/// measure this machine, not the flight) and the solver's iterations (a row that never binds
/// still takes its part in the interior-point iteration: not the flight either).
fn flight_log(outcome: &RunOutcome) -> String {
    let rows: Vec<LogRow> = outcome
        .rows
        .iter()
        .map(|r| LogRow {
            solve_us: 0.0,
            solve_cpu_us: 0.0,
            solver_iterations: None,
            ..*r
        })
        .collect();
    let mut csv = Vec::new();
    write_log_csv(&mut csv, &rows).expect("write to memory");
    String::from_utf8(csv).expect("utf-8")
}

/// The collision constraint never binds in `scenario`: flown with `weak_ds_m` and with
/// `ds_m` it gives the same log (both without the solver's wall-clock budget, so that the
/// machine's load cannot change them). If it fails, the scenario's test must assert the wall
/// clearance against `d_s` instead.
#[allow(dead_code)]
pub fn assert_constraint_never_binds(name: &str, scenario: &Scenario, weak_ds_m: f64, ds_m: f64) {
    let log = |d_s_m: f64| {
        let mut s = scenario.clone();
        s.controller.navigator.safety_distance_m = d_s_m;
        s.controller.solver.sqp.max_time_us = 0;
        let outcome = ClosedLoop::new(&s)
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .finish();
        flight_log(&outcome)
    };
    let (weak, paper) = (log(weak_ds_m), log(ds_m));
    let first_difference = weak
        .lines()
        .zip(paper.lines())
        .find(|(a, b)| a != b)
        .map(|(a, b)| format!("d_s {weak_ds_m}: {a}\nd_s {ds_m}: {b}"));
    assert!(
        first_difference.is_none() && weak.len() == paper.len(),
        "{name}: the collision constraint binds now (d_s = {weak_ds_m} m flies another log); \
         the scenario's test must then assert the wall clearance against d_s\n{}",
        first_difference.unwrap_or_default()
    );
}
