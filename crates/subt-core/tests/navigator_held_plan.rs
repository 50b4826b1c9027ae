//! A solve that fails or runs out of time: the navigator flies the last good plan, shifted
//! one stage per step, for `navigator.plan_hold_steps` steps, then the braking fallback; every
//! command finite and inside the OCP's box; the step says which (`held_plan`, `fallback`).
//! The backend is the real `sqp` behind a wrapper that fails on demand
//! (`Navigator::with_solver`).

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;

use subt_core::navigator::{Fallback, Navigator, References, StepInput, StepOutput};
use subt_core::ocp::planes::PlanesParams;
use subt_core::ocp::OcpParams;
use subt_core::solver::{SolveReport, SolveStatus, Solver, SolverError};
use subt_core::testing::{box_scan, scan360};
use subt_core::Settings;

const OK: u8 = 0;
const ERROR: u8 = 1;
const LATE: u8 = 2;
const NAN: u8 = 3;
const UNCONVERGED: u8 = 4;
const UNCONVERGED_FEASIBLE: u8 = 5;

/// The settings' own backend, failing as `mode` says.
struct Flaky {
    inner: Box<dyn Solver + Send>,
    mode: Arc<AtomicU8>,
}

impl Flaky {
    fn outcome(&self, r: Result<SolveReport, SolverError>) -> Result<SolveReport, SolverError> {
        match self.mode.load(Ordering::Relaxed) {
            ERROR => Err(SolverError::Backend {
                backend: "flaky",
                reason: "injected".into(),
            }),
            LATE => r.map(|rep| SolveReport {
                status: SolveStatus::OutOfTime,
                ..rep
            }),
            // the iteration budget spent, the answer 0.3 m inside a constraint
            UNCONVERGED => r.map(|rep| SolveReport {
                status: SolveStatus::NotConverged,
                max_violation_m: 0.3,
                ..rep
            }),
            UNCONVERGED_FEASIBLE => r.map(|rep| SolveReport {
                status: SolveStatus::NotConverged,
                max_violation_m: 0.0,
                ..rep
            }),
            _ => r,
        }
    }
}

impl Flaky {
    /// A backend that breaks its promise of a finite answer (mode `NAN`).
    fn poison(&self, u: &mut [f64]) {
        if self.mode.load(Ordering::Relaxed) == NAN {
            u[4] = f64::NAN;
        }
    }
}

impl Solver for Flaky {
    fn solve(&mut self, p: &OcpParams, u: &mut [f64]) -> Result<SolveReport, SolverError> {
        let r = self.inner.solve(p, u);
        self.poison(u);
        self.outcome(r)
    }
    fn solve_planes(&mut self, p: &PlanesParams, u: &mut [f64]) -> Result<SolveReport, SolverError> {
        let r = self.inner.solve_planes(p, u);
        self.poison(u);
        self.outcome(r)
    }
    fn name(&self) -> &'static str {
        "flaky"
    }
}

fn navigator(settings: &Settings) -> (Navigator, Arc<AtomicU8>) {
    let mode = Arc::new(AtomicU8::new(OK));
    let flaky = Flaky {
        inner: settings.build_solver(),
        mode: mode.clone(),
    };
    (Navigator::with_solver(settings, Box::new(flaky)).unwrap(), mode)
}

fn step(nav: &mut Navigator) -> StepOutput {
    // a 3 m wide tunnel, cruising at 0.8 m/s 1 m above the floor, the wall 1.2 m to the left
    let mut scan = scan360();
    box_scan([20.0, 20.0, 1.2, 1.8], &mut scan);
    let input = StepInput {
        ages: Default::default(),
        scan: Some(&scan),
        cloud: None,
        range_up: None,
        yaw_rate_rps: 0.0,
        estimate: Some([1.0, 0.8, 0.0, 0.0, 0.0, -0.05]),
        references: References {
            altitude_m: 1.0,
            vx_mps: 1.0,
            vy_mps: 0.0,
            direction_hint_rad: None,
        },
    };
    nav.step(&input, 0.05)
}

fn in_box(settings: &Settings, o: &StepOutput) {
    let (c, b) = (&o.command, &settings.ocp);
    assert!(c.roll_rad.is_finite() && c.pitch_rad.is_finite() && c.thrust_mps2.is_finite());
    assert!(
        c.roll_rad >= b.roll_min_rad && c.roll_rad <= b.roll_max_rad,
        "{c:?}"
    );
    assert!(
        c.pitch_rad >= b.pitch_min_rad && c.pitch_rad <= b.pitch_max_rad,
        "{c:?}"
    );
    assert!(
        c.thrust_mps2 >= b.thrust_min_mps2 && c.thrust_mps2 <= b.thrust_max_mps2,
        "{c:?}"
    );
}

fn check_hold_then_brake(failure: u8, reason: Fallback) {
    let settings = Settings::default();
    let hold = settings.navigator.plan_hold_steps;
    assert!(hold >= 2);
    let (mut nav, mode) = navigator(&settings);
    for _ in 0..5 {
        let o = step(&mut nav);
        assert_eq!(o.fallback, None);
    }
    let good: Vec<f64> = nav.plan().to_vec();
    mode.store(failure, Ordering::Relaxed);
    for k in 1..=hold {
        let o = step(&mut nav);
        in_box(&settings, &o);
        assert_eq!(o.fallback, Some(reason), "step {k}");
        assert!(o.held_plan, "step {k}: the good plan is flown for {hold} steps");
        // the good plan's input k (shifted k times)
        let c = &o.command;
        assert_eq!(
            [c.roll_rad, c.pitch_rad, c.thrust_mps2],
            [good[3 * k], good[3 * k + 1], good[3 * k + 2]],
            "step {k}"
        );
        assert!(o.fallback_name().starts_with("held_plan:"));
    }
    let o = step(&mut nav);
    in_box(&settings, &o);
    assert_eq!(o.fallback, Some(reason));
    assert!(!o.held_plan, "after {hold} steps: the brake");
    assert_eq!(o.fallback_name(), reason.as_str());
    // the brake tilts against the forward velocity (a positive pitch accelerates toward +x)
    assert!(o.command.pitch_rad < 0.0, "{:?}", o.command);
    // a good solve again: its own answer, and a fresh hold budget
    mode.store(OK, Ordering::Relaxed);
    let o = step(&mut nav);
    assert_eq!((o.fallback, o.held_plan), (None, false));
    mode.store(failure, Ordering::Relaxed);
    assert!(step(&mut nav).held_plan);
}

#[test]
fn a_failed_solve_flies_the_shifted_good_plan_then_brakes() {
    check_hold_then_brake(ERROR, Fallback::SolverError);
}

#[test]
fn a_late_solve_flies_the_shifted_good_plan_then_brakes() {
    check_hold_then_brake(LATE, Fallback::OutOfTime);
}

#[test]
fn an_unconverged_infeasible_answer_flies_the_shifted_good_plan_then_brakes() {
    check_hold_then_brake(UNCONVERGED, Fallback::NotConverged);
}

#[test]
fn an_unconverged_feasible_answer_is_flown() {
    let settings = Settings::default();
    let (mut nav, mode) = navigator(&settings);
    step(&mut nav);
    mode.store(UNCONVERGED_FEASIBLE, Ordering::Relaxed);
    for _ in 0..3 * settings.navigator.plan_hold_steps {
        let o = step(&mut nav);
        assert_eq!((o.fallback, o.held_plan), (None, false));
        assert_eq!(o.command.roll_rad, nav.plan()[0]);
        in_box(&settings, &o);
    }
}

#[test]
fn with_no_hold_a_failure_brakes_at_once() {
    let mut settings = Settings::default();
    settings.navigator.plan_hold_steps = 0;
    let (mut nav, mode) = navigator(&settings);
    step(&mut nav);
    mode.store(ERROR, Ordering::Relaxed);
    let o = step(&mut nav);
    assert_eq!((o.fallback, o.held_plan), (Some(Fallback::SolverError), false));
    in_box(&settings, &o);
}

#[test]
fn before_any_good_plan_a_failure_brakes() {
    let settings = Settings::default();
    let (mut nav, mode) = navigator(&settings);
    mode.store(ERROR, Ordering::Relaxed);
    let o = step(&mut nav);
    assert_eq!((o.fallback, o.held_plan), (Some(Fallback::SolverError), false));
}

#[test]
fn a_non_finite_answer_is_never_flown() {
    check_hold_then_brake(NAN, Fallback::NonFiniteSolution);
}
