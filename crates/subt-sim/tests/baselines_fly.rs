//! The reactive baselines fly behind the closed loop's seam (`ClosedLoop::selected`): one
//! short flight each in the paper's tunnel stays finite (commands inside the input box, no
//! NaN anywhere in the log), takes off and moves forward; and a scenario that names no
//! controller flies the NMPC.

use subt_sim::runner::{shipped_scenario, ClosedLoop, ControllerKind};

#[test]
fn one_short_flight_per_baseline_stays_finite_and_moves_forward() {
    for kind in [ControllerKind::VelocityClamp, ControllerKind::PotentialField] {
        let mut scenario = shipped_scenario("paper_tunnel_6x4").unwrap();
        scenario.run.duration = 12.0;
        scenario.run.controller = kind;
        let ocp = scenario.controller.ocp.clone();
        let outcome = ClosedLoop::selected(&scenario).unwrap().finish();
        assert!(!outcome.rows.is_empty(), "{kind}");
        for r in &outcome.rows {
            let c = r.command;
            assert!(
                [c.roll_rad, c.pitch_rad, c.thrust_mps2, c.yaw_rate_rps]
                    .iter()
                    .chain(&r.position_world_m)
                    .chain(&r.estimate)
                    .all(|v| v.is_finite()),
                "{kind}: non-finite at t = {} s",
                r.t_s
            );
            assert!(
                (ocp.roll_min_rad..=ocp.roll_max_rad).contains(&c.roll_rad),
                "{kind}: {c:?}"
            );
            assert!(
                (ocp.pitch_min_rad..=ocp.pitch_max_rad).contains(&c.pitch_rad),
                "{kind}: {c:?}"
            );
            assert!(
                (ocp.thrust_min_mps2..=ocp.thrust_max_mps2).contains(&c.thrust_mps2),
                "{kind}: {c:?}"
            );
        }
        let first = outcome.rows.first().unwrap().position_world_m;
        let last = outcome.rows.last().unwrap().position_world_m;
        let moved = (last[0] - first[0]).hypot(last[1] - first[1]);
        assert!(moved > 1.0, "{kind}: moved only {moved:.2} m in 12 s");
        assert!(
            !outcome.metrics.collided,
            "{kind} collided in the straight tunnel"
        );
    }
}

#[test]
fn a_scenario_without_a_controller_key_flies_the_nmpc() {
    let scenario = shipped_scenario("paper_tunnel_6x4").unwrap();
    assert_eq!(scenario.run.controller, ControllerKind::Nmpc);
    assert!(!scenario.to_toml_string().unwrap().contains("controller = "));
    let mut s = scenario.clone();
    s.run.controller = ControllerKind::PotentialField;
    let text = s.to_toml_string().unwrap();
    assert!(text.contains("controller = \"potential-field\""), "{text}");
    assert_ne!(s.settings_hash(), scenario.settings_hash());
}
