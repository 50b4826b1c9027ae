//! The paper's three field trials and `subt_tile_network` (which pin `paper-axes` in their
//! scenario files) flown with `perception.mode = "planes"`, the default (wall planes from
//! the scan, roof, floor; the K-plane OCP of `docs/ocp_planes.md` through `solve_planes`),
//! everything else as shipped: no collision, the true clearance at or above `d_s - 0.15 m`
//! in flight (the same bound `closed_loop_paper.rs` holds the paper's five axes to), no
//! fallback, the mission completed. And a planes-mode control step allocates nothing.

use std::path::Path;

use subt_core::perception::PerceptionMode;
use subt_core::Settings;
use subt_sim::runner::{shipped_scenario, ClosedLoop, EndReason, RunOutcome, Scenario};

mod support;
use support::{assert_steps_do_not_allocate, fly_steps};

/// Tolerance below `d_s` of the issue's acceptance test, m (as in `closed_loop_paper.rs`).
const CLEARANCE_MARGIN_M: f64 = 0.15;

fn fly_planes(name: &str) -> RunOutcome {
    let mut scenario = shipped_scenario(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    scenario.controller.perception.mode = PerceptionMode::Planes;
    ClosedLoop::new(&scenario)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .finish()
}

fn check(name: &str, outcome: &RunOutcome) {
    let m = &outcome.metrics;
    assert!(!m.collided, "{name}: collided at {:?} s", m.first_collision_s);
    let floor = m.safety_distance_m - CLEARANCE_MARGIN_M;
    assert!(
        m.min_clearance_m >= floor,
        "{name}: min clearance {:.3} m at {:.2} s < {floor:.2} m",
        m.min_clearance_m,
        m.min_clearance_at_s
    );
    assert_eq!(m.fallbacks, 0, "{name}: fallback commands flown");
    assert_eq!(m.rejected_commands, 0, "{name}");
    assert_eq!(
        outcome.end_reason,
        EndReason::MissionDone,
        "{name}: ended by {:?} at {:.1} s in phase {}",
        outcome.end_reason,
        m.simulated_s,
        m.final_phase
    );
    let c = m.path_coverage.expect("shipped scenarios have a path");
    assert!(c >= 0.9, "{name}: coverage {:.1} %", 100.0 * c);
}

#[test]
fn paper_tunnel_6x4_with_planes() {
    check("paper_tunnel_6x4", &fly_planes("paper_tunnel_6x4"));
}

#[test]
fn paper_s_tunnel_3p5x3_with_planes() {
    check("paper_s_tunnel_3p5x3", &fly_planes("paper_s_tunnel_3p5x3"));
}

#[test]
fn paper_blockage_return_with_planes() {
    let outcome = fly_planes("paper_blockage_return");
    check("paper_blockage_return", &outcome);
    assert_eq!(outcome.metrics.final_phase, "landed");
}

#[test]
fn subt_tile_network_with_planes() {
    check("subt_tile_network", &fly_planes("subt_tile_network"));
}

#[test]
fn a_planes_control_step_does_not_allocate() {
    let text = r#"
[world.tunnel]
cross_section = { shape = "rectangular", width_m = 6.0, height_m = 4.0 }
segments = [{ kind = "straight", length_m = 30.0 }]
flight_height_m = 1.0
[start]
position = [2.0, 0.0, 0.0]
[run]
duration = 20.0
[controller.solver]
backend = "sqp"
[controller.perception]
mode = "planes"
"#;
    let s = Scenario::from_toml_str(text, "t", "t.toml", Path::new("."), &Settings::default()).unwrap();
    assert_eq!(s.controller.perception.mode, PerceptionMode::Planes);
    let mut closed_loop = ClosedLoop::new(&s).unwrap();
    fly_steps(&mut closed_loop, 120);
    assert_steps_do_not_allocate(&mut closed_loop, 100, "planes-mode control steps");
}
