//! The paper's three field trials and the SubT tile scenario, flown in closed loop (plant,
//! sensors with noise, the navigator's own EKF, the `sqp` backend): no collision, the true
//! clearance to the walls and the roof (`min_wall_clearance_m`, never the floor below) at or
//! above `d_s - 0.15 m` in flight, the height above the floor (`min_clearance_m`, which in
//! these tunnels is the floor) at least 0.8 m, at least 90 % of the path covered (there and
//! back for the blockage), and what each scenario is for:
//!
//! * `paper_s_tunnel_3p5x3` is the constraint scenario: its closest wall approach is within
//!   `d_s` +- 0.1 m, and the constraint was active (flown again with `d_s = 0.5 m`, the wall
//!   clearance drops by more than 0.3 m). A `d_s` halved in the navigator fails it.
//! * `paper_tunnel_6x4`, `paper_blockage_return`, `subt_tile_network`: the constraint never
//!   binds (flown with `d_s = 0.5 m` they fly bitwise the same log), so no test of them can
//!   see `d_s`; they assert that (a change that makes the constraint bind there, or the
//!   vehicle drift toward a wall, fails) and their own purpose: the centreline of the wide
//!   tunnel, the gap there and back, the junction. The walls that a weakened `d_s` must not
//!   reach are tested in crates/subt-sim/tests/closed_loop_walls.rs (a dead end, a low roof).
//!
//! Full scenarios in every build (about 0.3 s each in release, 1-5 s in debug; the
//! constraint checks fly each twice).

use subt_sim::runner::{shipped_scenario, ClosedLoop, EndReason, RunOutcome, SHIPPED_SCENARIOS};

mod support;
use support::assert_constraint_never_binds;

/// Tolerance below `d_s` of the acceptance test, m.
const CLEARANCE_MARGIN_M: f64 = 0.15;
/// The paper's safety distance (Section 6), m: what the shipped scenarios fly.
const PAPER_DS_M: f64 = 1.0;
/// The weakened safety distance of the "was the constraint active" flights, m.
const WEAK_DS_M: f64 = 0.5;

fn fly_with(name: &str, safety_distance_m: Option<f64>) -> RunOutcome {
    let mut scenario = shipped_scenario(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    if let Some(ds) = safety_distance_m {
        scenario.controller.navigator.safety_distance_m = ds;
    }
    ClosedLoop::new(&scenario)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .finish()
}

fn fly(name: &str) -> RunOutcome {
    fly_with(name, None)
}

fn wall_clearance(name: &str, outcome: &RunOutcome) -> f64 {
    outcome
        .metrics
        .min_wall_clearance_m
        .unwrap_or_else(|| panic!("{name}: no wall within range"))
}

/// The constraint never binds: the same scenario with a weakened `d_s` flies the same log.
fn check_constraint_inactive(name: &str) {
    let scenario = shipped_scenario(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_constraint_never_binds(name, &scenario, WEAK_DS_M, PAPER_DS_M);
}

fn check_safe(name: &str, outcome: &RunOutcome) {
    let m = &outcome.metrics;
    assert!(!m.collided, "{name}: collided at {:?} s", m.first_collision_s);
    assert_ne!(outcome.end_reason, EndReason::Collision, "{name}");
    assert_eq!(m.safety_distance_m, PAPER_DS_M, "{name}");
    let floor = PAPER_DS_M - CLEARANCE_MARGIN_M;
    let wall = wall_clearance(name, outcome);
    assert!(
        wall >= floor,
        "{name}: min wall clearance {wall:.3} m at {:.2} s < {floor:.2} m",
        m.min_wall_clearance_at_s
    );
    assert!(
        m.min_clearance_m >= 0.8,
        "{name}: {:.3} m from the mesh (the floor) at {:.2} s",
        m.min_clearance_m,
        m.min_clearance_at_s
    );
    assert_eq!(m.fallbacks, 0, "{name}: fallback commands flown");
    assert_eq!(m.rejected_commands, 0, "{name}");
    for a in [m.axes.dxp, m.axes.dxm, m.axes.dyp, m.axes.dym, m.axes.dzp] {
        if let Some(d) = a.min_true_m {
            assert!(d >= floor, "{name}: an axis came to {d:.3} m");
        }
    }
}

fn check_complete(name: &str, outcome: &RunOutcome, there_and_back: bool) {
    let m = &outcome.metrics;
    assert_eq!(
        outcome.end_reason,
        EndReason::MissionDone,
        "{name}: ended by {:?} at {:.1} s in phase {}",
        outcome.end_reason,
        m.simulated_s,
        m.final_phase
    );
    let coverage = m.coverage.expect("shipped scenarios have a path");
    assert_eq!(coverage.there_and_back, there_and_back, "{name}");
    let c = m.path_coverage.expect("coverage");
    assert!(c >= 0.9, "{name}: coverage {:.1} % ({coverage:?})", 100.0 * c);
}

#[test]
fn paper_tunnel_6x4_flies_the_tunnel_without_collision() {
    let outcome = fly("paper_tunnel_6x4");
    check_safe("paper_tunnel_6x4", &outcome);
    check_complete("paper_tunnel_6x4", &outcome, false);
    check_constraint_inactive("paper_tunnel_6x4");
    // the wide tunnel is flown near its centreline: the side walls (3 m) stay beyond 2.5 m
    let a = &outcome.metrics.axes;
    for (side, d) in [("y+", a.dyp.min_true_m), ("y-", a.dym.min_true_m)] {
        let d = d.expect("side walls in range");
        assert!(d >= 2.5, "paper_tunnel_6x4: {side} wall came to {d:.3} m");
    }
}

#[test]
fn paper_s_tunnel_3p5x3_flies_the_s_bends_without_collision() {
    let outcome = fly("paper_s_tunnel_3p5x3");
    check_safe("paper_s_tunnel_3p5x3", &outcome);
    check_complete("paper_s_tunnel_3p5x3", &outcome, false);
    // the constraint scenario: the bends bring a wall to d_s, and it is the constraint that
    // keeps it there (with d_s = 0.5 m the wall comes much closer)
    let wall = wall_clearance("paper_s_tunnel_3p5x3", &outcome);
    assert!(
        (wall - PAPER_DS_M).abs() <= 0.1,
        "paper_s_tunnel_3p5x3: closest wall {wall:.3} m, want d_s +- 0.1"
    );
    let weak = wall_clearance("weak d_s", &fly_with("paper_s_tunnel_3p5x3", Some(WEAK_DS_M)));
    assert!(
        weak < wall - 0.3,
        "paper_s_tunnel_3p5x3: with d_s = {WEAK_DS_M} m the closest wall is {weak:.3} m, with 1 m {wall:.3} m: \
         the constraint was not active"
    );
    // the S-bends make the heading correction turn both ways
    let yaw: Vec<f64> = outcome.rows.iter().map(|r| r.yaw_rad).collect();
    let (lo, hi) = yaw
        .iter()
        .fold((0.0_f64, 0.0_f64), |(l, h), y| (l.min(*y), h.max(*y)));
    assert!(lo < -0.2 && hi > 0.2, "yaw stayed in [{lo:.2}, {hi:.2}] rad");
}

#[test]
fn paper_blockage_return_passes_the_gap_there_and_back() {
    let outcome = fly("paper_blockage_return");
    check_safe("paper_blockage_return", &outcome);
    check_complete("paper_blockage_return", &outcome, true);
    check_constraint_inactive("paper_blockage_return");
    // through the gap (the slab spans x = 19..21) both ways, and landed near the start
    let xs: Vec<f64> = outcome.rows.iter().map(|r| r.position_world_m[0]).collect();
    let turn = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!(turn > 30.0, "turned back at x = {turn:.1}");
    let last = outcome.rows.last().unwrap();
    assert!(
        last.position_world_m[0] < 5.0,
        "ended at x = {:.1}",
        last.position_world_m[0]
    );
    assert_eq!(outcome.metrics.final_phase, "landed");
    assert!(outcome.rows.iter().any(|r| r.mission_phase == "turn"));
}

#[test]
fn subt_tile_network_passes_the_junction_without_collision() {
    let outcome = fly("subt_tile_network");
    check_safe("subt_tile_network", &outcome);
    check_complete("subt_tile_network", &outcome, false);
    check_constraint_inactive("subt_tile_network");
}

#[test]
fn every_shipped_scenario_parses_and_round_trips() {
    for (name, _) in SHIPPED_SCENARIOS {
        let s = shipped_scenario(name).unwrap();
        let text = s.to_toml_string().unwrap();
        let back = subt_sim::runner::Scenario::from_toml_str(
            &text,
            "x",
            "effective",
            std::path::Path::new("."),
            &subt_core::Settings::default(),
        )
        .unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
        assert_eq!(s, back, "{name}");
        assert_eq!(s.controller.solver.backend.as_str(), "sqp", "{name}");
        // the paper's controller otherwise
        let mut paper = subt_core::Settings::default();
        paper.solver.backend = s.controller.solver.backend;
        // the loop flies `planes`; the paper trials and the tile network pin the paper's form
        // (`paper-axes`, no spike filter)
        paper.perception.mode = s.controller.perception.mode;
        paper.perception.spike_filter = s.controller.perception.spike_filter;
        if name.ends_with("_3d") {
            // the 3D lidar's scenarios (tests/closed_loop_caves_3d.rs): planes mode, the
            // footprint at 1.5 m, the floor's safety distance at d_s
            paper.perception.mode = subt_core::perception::PerceptionMode::Planes;
            paper.perception.cloud_footprint_radius_m = 1.5;
            paper.perception.floor_safety_distance_m = 1.0;
        }
        assert_eq!(
            s.controller, paper,
            "{name}: controller differs from the paper's defaults"
        );
    }
}
