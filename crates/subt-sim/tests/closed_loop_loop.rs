//! `subt_simple_tunnel_loop`, the shipped scenario of issue 9: the whole built-in loop of the
//! SubT tile network `subt_simple_tunnel_02` (252.7 m: the entrance drift, left at the 4-way
//! at (40, 0), round the loop and straight on through the T at (80, 0), back to the 4-way),
//! in `planes` mode with the scenario's route hints at the two junctions. Seed 1 in full
//! (about 260 s simulated, 3-5 s of wall time in release): no collision, the true clearance
//! in flight at least `d_s - 0.1 m`, the mission done at the end of the path with at least
//! 95 % of the loop covered; and where the route goes (the hint is what makes it the path:
//! at the 4-way the vehicle turns north, at the T it goes on south, never into the middle
//! drift between them). And a control step with a route hint allocates nothing.

use std::path::Path;

use subt_core::Settings;
use subt_sim::runner::{shipped_scenario, ClosedLoop, EndReason, RunOutcome, Scenario};

mod support;
use support::{assert_steps_do_not_allocate, fly_steps};

const NAME: &str = "subt_simple_tunnel_loop";
/// The issue's tolerance below `d_s`, m.
const CLEARANCE_MARGIN_M: f64 = 0.1;

fn fly(seed: u64) -> RunOutcome {
    let mut scenario = shipped_scenario(NAME).unwrap();
    scenario.run.seed = seed;
    ClosedLoop::new(&scenario).unwrap().finish()
}

/// Round the loop the wall constraint binds (the bends and the T bring a wall row to its
/// bound): flown with `d_s` = 0.5 m the nearest wall comes at least 0.1 m nearer than with
/// the shipped 1 m (measured 1.389 against 1.595 m, seed 1; both without the solver's
/// wall-clock budget, so that the machine's load cannot change them).
#[test]
fn the_loops_nearest_wall_moves_with_d_s() {
    let wall = |d_s_m: f64| {
        let mut scenario = shipped_scenario(NAME).unwrap();
        scenario.controller.navigator.safety_distance_m = d_s_m;
        scenario.controller.solver.sqp.max_time_us = 0;
        let m = ClosedLoop::new(&scenario).unwrap().finish().metrics;
        assert!(
            !m.collided,
            "d_s {d_s_m}: collided at {:?} s",
            m.first_collision_s
        );
        m.min_wall_clearance_m.expect("a wall")
    };
    let (weak, shipped) = (wall(0.5), wall(1.0));
    assert!(
        weak < shipped - 0.1,
        "nearest wall {weak:.3} m with d_s = 0.5 m, {shipped:.3} m with 1 m: the constraint was not active"
    );
}

#[test]
fn the_loop_is_flown_round_in_planes_mode_without_collision() {
    let scenario = shipped_scenario(NAME).unwrap();
    assert_eq!(
        scenario.controller.perception.mode,
        subt_core::perception::PerceptionMode::Planes
    );
    assert_eq!(scenario.mission.route.len(), 2, "the 4-way and the T");
    let ds = scenario.controller.navigator.safety_distance_m;
    let outcome = fly(1);
    let m = &outcome.metrics;
    assert!(!m.collided, "collided at {:?} s", m.first_collision_s);
    assert_eq!(
        outcome.end_reason,
        EndReason::MissionDone,
        "ended {:?}",
        outcome.end_reason
    );
    let clearance = m.min_clearance_m;
    assert!(
        clearance >= ds - CLEARANCE_MARGIN_M,
        "min in-flight clearance {clearance} m"
    );
    let wall = m.min_wall_clearance_m.expect("a wall");
    assert!(wall >= ds - CLEARANCE_MARGIN_M, "min wall clearance {wall} m");
    let coverage = m.path_coverage.expect("a coverage");
    assert!(coverage >= 0.95, "coverage {coverage}");
    assert_eq!(m.fallbacks, 0);

    // the route: north at the 4-way (x stays near 40 while y grows past 10), never east of
    // x = 45 in the middle drift (|y| < 2.7) between the junctions, and back down at the end
    let in_middle_drift = |r: &&subt_sim::runner::LogRow| {
        let [x, y, _] = r.position_world_m;
        x > 45.0 && x < 75.0 && y.abs() < 2.7
    };
    assert!(
        !outcome.rows.iter().any(|r| in_middle_drift(&r)),
        "took the middle drift"
    );
    let first_north = outcome
        .rows
        .iter()
        .position(|r| r.position_world_m[1] > 10.0)
        .expect("went north");
    assert!((outcome.rows[first_north].position_world_m[0] - 40.0).abs() < 2.5);
    let last = outcome.rows.last().unwrap().position_world_m;
    assert!(
        (last[0] - 40.0).abs() < 2.5 && last[1] < 0.0 && last[1] > -5.0,
        "ended at {last:?}"
    );
}

/// The same loop (seed 1, same hints) in the paper's form, `paper-axes`: it passes too, nearer
/// the walls (1.17-1.52 m over 8 seeds against 1.54-1.65 m: README, "All-around planes").
#[test]
fn the_loop_is_flown_round_in_paper_axes_mode_too() {
    let mut scenario = shipped_scenario(NAME).unwrap();
    scenario.controller.perception.mode = subt_core::perception::PerceptionMode::PaperAxes;
    let ds = scenario.controller.navigator.safety_distance_m;
    let outcome = ClosedLoop::new(&scenario).unwrap().finish();
    let m = &outcome.metrics;
    assert!(!m.collided, "collided at {:?} s", m.first_collision_s);
    assert_eq!(
        outcome.end_reason,
        EndReason::MissionDone,
        "ended {:?}",
        outcome.end_reason
    );
    let wall = m.min_wall_clearance_m.expect("a wall");
    eprintln!(
        "paper-axes round the loop: nearest wall {wall:.3} m, nearest surface {:.3} m",
        m.min_clearance_m
    );
    assert!(wall >= ds - CLEARANCE_MARGIN_M, "min wall clearance {wall} m");
    assert!(
        m.min_clearance_m >= ds - CLEARANCE_MARGIN_M,
        "min clearance {} m",
        m.min_clearance_m
    );
    assert!(m.path_coverage.expect("a coverage") >= 0.95);
}

#[test]
fn a_control_step_with_a_route_hint_does_not_allocate() {
    let text = r#"
[world.tunnel]
cross_section = { shape = "rectangular", width_m = 6.0, height_m = 4.0 }
segments = [{ kind = "straight", length_m = 30.0 }]
flight_height_m = 1.0
[start]
position = [2.0, 0.0, 0.0]
[run]
duration = 20.0
[[mission.route]]
from_along_m = 0.0
to_along_m = 30.0
[controller.solver]
backend = "sqp"
[controller.perception]
mode = "planes"
"#;
    let s = Scenario::from_toml_str(text, "t", "t.toml", Path::new("."), &Settings::default()).unwrap();
    let mut closed_loop = ClosedLoop::new(&s).unwrap();
    // the stretch covers the whole path: every cruise step carries a hint
    assert!(!closed_loop.world().path_world_m().is_empty(), "no path, no hint");
    fly_steps(&mut closed_loop, 120);
    assert_eq!(closed_loop.rows().last().unwrap().mission_phase, "cruise");
    assert_steps_do_not_allocate(&mut closed_loop, 100, "control steps");
}
