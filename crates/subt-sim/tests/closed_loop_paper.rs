//! The paper's three field trials and the SubT tile scenario, flown in closed loop (plant,
//! sensors with noise, the navigator's own EKF, the `sqp` backend): no collision, the true
//! clearance at or above `d_s - 0.15 m` in flight, at least 90 % of the path covered (there
//! and back for the blockage). Full scenarios in every build (about 0.3 s each in release,
//! 1-5 s in debug).

use subt_sim::runner::{shipped_scenario, ClosedLoop, EndReason, RunOutcome, SHIPPED_SCENARIOS};

/// Tolerance below `d_s` of the acceptance test, m.
const CLEARANCE_MARGIN_M: f64 = 0.15;

fn fly(name: &str) -> RunOutcome {
    let scenario = shipped_scenario(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    ClosedLoop::new(&scenario)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .finish()
}

fn check_safe(name: &str, outcome: &RunOutcome) {
    let m = &outcome.metrics;
    assert!(!m.collided, "{name}: collided at {:?} s", m.first_collision_s);
    assert_ne!(outcome.end_reason, EndReason::Collision, "{name}");
    let floor = m.safety_distance_m - CLEARANCE_MARGIN_M;
    assert!(
        m.min_clearance_m >= floor,
        "{name}: min clearance {:.3} m at {:.2} s < {floor:.2} m",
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
}

#[test]
fn paper_s_tunnel_3p5x3_flies_the_s_bends_without_collision() {
    let outcome = fly("paper_s_tunnel_3p5x3");
    check_safe("paper_s_tunnel_3p5x3", &outcome);
    check_complete("paper_s_tunnel_3p5x3", &outcome, false);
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
        assert_eq!(
            s.controller, paper,
            "{name}: controller differs from the paper's defaults"
        );
    }
}
