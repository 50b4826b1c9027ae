//! Robustness of the `sqp` backend: non-finite parameters and guesses, budgets, selection by
//! settings, validation messages.

use subt_core::ocp::{Ocp, OcpParams};
use subt_core::solver::{SolveStatus, Solver, SolverBackend, SolverError, SqpSolver};
use subt_core::Settings;

fn wall_ahead() -> OcpParams {
    OcpParams::from_vector(&[
        1.0, 0.8, 0.0, 0.0, 0.0, 0.0, 2.0, 8.0, 3.0, 3.0, 4.0, 1.0, 1.2, 0.0, 0.0, 0.0, 9.8, 1.0,
    ])
}

fn in_box(settings: &Settings, u: &[f64]) -> bool {
    let (lo, hi) = (settings.ocp.input_min(), settings.ocp.input_max());
    u.chunks_exact(3)
        .all(|uj| (0..3).all(|i| uj[i] >= lo[i] && uj[i] <= hi[i]))
}

#[test]
fn nan_parameter_is_an_error_with_finite_hover_fallback() {
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let n = settings.ocp.n_decision();
    for field in 0..18 {
        let mut v = wall_ahead().to_vector();
        v[field] = if field % 2 == 0 { f64::NAN } else { f64::INFINITY };
        let mut u = vec![0.3; n];
        let err = solver.solve(&OcpParams::from_vector(&v), &mut u).unwrap_err();
        assert!(matches!(err, SolverError::NonFiniteParameter(_)), "{err}");
        assert!(u.iter().all(|x| x.is_finite()));
        assert_eq!(u[2], settings.model.gravity_mps2, "hover fallback");
    }
    // and the solver still works afterwards
    let mut u = vec![0.0; n];
    Ocp::new(&settings.model, &settings.ocp).hover_guess(&mut u);
    let r = solver.solve(&wall_ahead(), &mut u).unwrap();
    assert_eq!(r.status, SolveStatus::Converged);
}

#[test]
fn nan_or_out_of_box_guess_is_repaired() {
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let n = settings.ocp.n_decision();
    let mut u = vec![f64::NAN; n];
    let r = solver.solve(&wall_ahead(), &mut u).unwrap();
    assert_eq!(r.status, SolveStatus::Converged);
    assert!(r.max_violation_m <= 1e-6);
    let mut u = vec![100.0; n];
    let r = solver.solve(&wall_ahead(), &mut u).unwrap();
    assert_eq!(r.status, SolveStatus::Converged, "{r:?}");
    assert!(in_box(&settings, &u));
}

#[test]
fn wrong_dimension_is_an_error() {
    let settings = Settings::default();
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut u = vec![0.0; 7];
    let err = solver.solve(&wall_ahead(), &mut u).unwrap_err();
    assert!(
        matches!(
            err,
            SolverError::WrongDimension {
                got: 7,
                expected: 120
            }
        ),
        "{err}"
    );
}

#[test]
fn budgets_give_honest_status_and_a_finite_answer() {
    let mut settings = Settings::default();
    settings.solver.sqp.max_iterations = 2;
    settings.solver.sqp.max_time_us = 0;
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let ocp = Ocp::new(&settings.model, &settings.ocp);
    let mut u = vec![0.0; settings.ocp.n_decision()];
    ocp.hover_guess(&mut u);
    let r = solver.solve(&wall_ahead(), &mut u).unwrap();
    assert_eq!(r.status, SolveStatus::NotConverged);
    assert_eq!(r.iterations, 2);
    assert!(u.iter().all(|x| x.is_finite()) && in_box(&settings, &u));

    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 1;
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    ocp.hover_guess(&mut u);
    let r = solver.solve(&wall_ahead(), &mut u).unwrap();
    assert_eq!(r.status, SolveStatus::OutOfTime);
    assert!(u.iter().all(|x| x.is_finite()) && in_box(&settings, &u));
}

#[test]
fn selected_by_settings() {
    let s = Settings::from_toml_str(
        "[solver]\nbackend = \"sqp\"\n[solver.sqp]\nmax_iterations = 30\nmax_time_us = 0\n",
    )
    .unwrap();
    assert_eq!(s.solver.backend, SolverBackend::Sqp);
    assert_eq!(s.solver.sqp.max_iterations, 30);
    assert_eq!(SolverBackend::parse("sqp").unwrap(), SolverBackend::Sqp);
    assert_eq!(SolverBackend::Sqp.as_str(), "sqp");
    let mut solver = s.build_solver();
    assert_eq!(solver.name(), "sqp");
    let mut u = vec![0.0; s.ocp.n_decision()];
    Ocp::new(&s.model, &s.ocp).hover_guess(&mut u);
    let r = solver.solve(&wall_ahead(), &mut u).unwrap();
    assert_eq!(r.status, SolveStatus::Converged);
    // the round trip keeps the section
    let back = Settings::from_toml_str(&s.to_toml_string()).unwrap();
    assert_eq!(back, s);
}

#[test]
fn bad_values_are_named() {
    for (key, value) in [
        ("max_iterations", "0"),
        ("fraction_to_boundary", "1.5"),
        ("soft_penalty", "-1.0"),
        ("tolerance_stationarity", "0.0"),
    ] {
        let err = Settings::from_toml_str(&format!("[solver.sqp]\n{key} = {value}\n")).unwrap_err();
        assert!(err.to_string().contains(&format!("solver.sqp.{key}")), "{err}");
    }
    let err = Settings::from_toml_str("[solver.sqp]\nmax_iteration = 3\n").unwrap_err();
    assert!(err.to_string().contains("max_iteration"), "{err}");
}

#[test]
fn infeasible_although_outside_the_safety_distance() {
    // 3 m/s toward a wall 1.3 m ahead: braking to d_s = 1 m is impossible, yet x0 is outside d_s
    let p = OcpParams::from_vector(&[
        1.0, 3.0, 0.0, 0.0, 0.0, 0.0, 1.3, 8.0, 3.0, 3.0, 4.0, 1.0, 1.0, 0.0, 0.0, 0.0, 9.8, 1.0,
    ]);
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut u = vec![0.0; settings.ocp.n_decision()];
    Ocp::new(&settings.model, &settings.ocp).hover_guess(&mut u);
    let r = solver.solve(&p, &mut u).unwrap();
    assert_eq!(r.status, SolveStatus::Infeasible, "{r:?}");
    assert!(r.max_violation_m > 1e-3 && r.max_violation_m < 2.0, "{r:?}");
    assert!(u.iter().all(|x| x.is_finite()) && in_box(&settings, &u));
    // it brakes as hard as it can: full pitch back at the start
    assert!(u[1] < -0.39, "theta_d_0 = {}", u[1]);
}

#[test]
fn previous_multipliers_are_used_only_for_the_shifted_previous_answer() {
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let ocp = Ocp::new(&settings.model, &settings.ocp);
    let other = OcpParams::from_vector(&[
        1.5, -0.3, 0.4, 0.1, 0.1, -0.1, 6.0, 2.5, 1.8, 5.0, 3.0, 1.2, -0.5, 0.3, 0.1, -0.1, 9.0, 1.0,
    ]);
    let n = settings.ocp.n_decision();
    // reference: a fresh solver, cold from hover
    let mut fresh = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut u_ref = vec![0.0; n];
    ocp.hover_guess(&mut u_ref);
    let r_ref = fresh.solve(&wall_ahead(), &mut u_ref).unwrap();
    // the same after an unrelated solve, without reset: identical iterations and answer
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut u = vec![0.0; n];
    ocp.hover_guess(&mut u);
    solver.solve(&other, &mut u).unwrap();
    ocp.hover_guess(&mut u);
    let r = solver.solve(&wall_ahead(), &mut u).unwrap();
    assert_eq!(r.iterations, r_ref.iterations);
    assert_eq!(u, u_ref);
    // the shifted answer warm-starts: fewer iterations than cold
    subt_core::ocp::shift_warm_start(&mut u);
    let r_warm = solver.solve(&wall_ahead(), &mut u).unwrap();
    assert!(r_warm.iterations < r_ref.iterations, "{r_warm:?} vs {r_ref:?}");
}

#[test]
fn other_horizons_and_weights() {
    for (horizon, rate_weight) in [(1, 20.0), (2, 20.0), (10, 0.0), (80, 5.0)] {
        let mut settings = Settings::default();
        settings.ocp.horizon = horizon;
        settings.ocp.weight_input_rate = [rate_weight; 3];
        settings.solver.sqp.max_time_us = 0;
        settings.validate().unwrap();
        let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
        let mut ocp = Ocp::new(&settings.model, &settings.ocp);
        let mut u = vec![0.0; settings.ocp.n_decision()];
        ocp.hover_guess(&mut u);
        let r = solver.solve(&wall_ahead(), &mut u).unwrap();
        assert_eq!(r.status, SolveStatus::Converged, "N = {horizon}: {r:?}");
        let (j, viol) = ocp.cost_and_violation(&wall_ahead(), &u);
        assert!(
            viol <= 1e-6 && (j - r.cost).abs() <= 1e-9 * j.max(1.0),
            "N = {horizon}"
        );
        subt_core::ocp::shift_warm_start(&mut u);
        let r = solver.solve(&wall_ahead(), &mut u).unwrap();
        assert_eq!(r.status, SolveStatus::Converged, "N = {horizon} warm: {r:?}");
    }
}
