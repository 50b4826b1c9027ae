//! The two SubT caves with the 3D lidar's cloud in the planes mode
//! (`scenarios/subt_indian_tunnel_3d.toml`, `scenarios/subt_cave_straight_3d.toml`: an
//! OS0-32-like lidar, 1.0 m/s at 1.5 m): no collision, in-flight clearance at least
//! `d_s - 0.1 m` (the target), no fallback, and the cloud was what the planes came
//! from (clouds used, none rejected). The lava tube is flown in full (its nearest surface, the
//! floor rising at about 40 s, is what the cloud is for); the straight cave for its first
//! 40 s (the whole flight is in the fingerprint test). And a control step with the cloud
//! allocates nothing.

use subt_core::perception::PerceptionMode;
use subt_sim::runner::{shipped_scenario, ClosedLoop, EndReason};

mod support;
use support::{assert_constraint_never_binds, assert_steps_do_not_allocate, fly_steps};

/// The tolerance below `d_s`, m.
const CLEARANCE_MARGIN_M: f64 = 0.1;

fn fly(name: &str, duration_s: Option<f64>) -> EndReason {
    let mut scenario = shipped_scenario(name).unwrap();
    assert_eq!(
        scenario.controller.perception.mode,
        PerceptionMode::Planes,
        "{name}"
    );
    assert!(scenario.sensors.lidar3d.enabled, "{name}");
    if let Some(d) = duration_s {
        scenario.run.duration = d;
    }
    let mut closed_loop = ClosedLoop::new(&scenario).unwrap();
    closed_loop.run_to_end();
    let nav = closed_loop.navigator();
    let (used, rejected) = (nav.clouds_used(), nav.clouds_rejected());
    let steps = closed_loop.rows().len() as u64;
    let outcome = closed_loop.finish();
    let m = &outcome.metrics;
    assert!(!m.collided, "{name}: collided at {:?} s", m.first_collision_s);
    let floor = m.safety_distance_m - CLEARANCE_MARGIN_M;
    assert!(
        m.min_clearance_m >= floor,
        "{name}: min clearance {:.3} m at {:.2} s < {floor:.2} m",
        m.min_clearance_m,
        m.min_clearance_at_s
    );
    assert_eq!(m.fallbacks, 0, "{name}");
    // 10 Hz sweeps, a 20 Hz loop: one cloud every other step, every one of them used.
    assert_eq!(rejected, 0, "{name}");
    assert!(
        used * 2 + 2 >= steps && used * 2 <= steps + 2,
        "{name}: {used} clouds used in {steps} steps"
    );
    // each sweep is reduced when it arrives, outside the step, and its time reported
    let cloud = m.cloud_cpu_us.expect("a 3D lidar's sweeps are timed");
    assert!(
        cloud.median > 0.0 && cloud.max >= cloud.p99 && cloud.p99 >= cloud.median,
        "{name}: {cloud:?}"
    );
    outcome.end_reason
}

#[test]
fn indian_tunnel_with_the_cloud_keeps_the_safety_distance() {
    assert_eq!(fly("subt_indian_tunnel_3d", None), EndReason::MissionDone);
}

#[test]
fn cave_straight_with_the_cloud_keeps_the_safety_distance() {
    assert_eq!(fly("subt_cave_straight_3d", Some(40.0)), EndReason::Duration);
}

/// The straight cave cannot show `d_s`: 40 s of it flown with `d_s` = 0.5 m give bitwise the
/// log of 1 m: its 4-6 m wide walls never bring the wall rows near their bound.
#[test]
fn the_straight_caves_walls_never_bind() {
    let mut scenario = shipped_scenario("subt_cave_straight_3d").unwrap();
    scenario.run.duration = 40.0;
    assert_constraint_never_binds("subt_cave_straight_3d", &scenario, 0.5, 1.0);
}

#[test]
fn a_control_step_with_the_cloud_does_not_allocate() {
    let mut scenario = shipped_scenario("subt_cave_straight_3d").unwrap();
    scenario.run.duration = 20.0;
    let mut closed_loop = ClosedLoop::new(&scenario).unwrap();
    fly_steps(&mut closed_loop, 60);
    assert_steps_do_not_allocate(&mut closed_loop, 40, "control steps with the 3D lidar");
    assert!(closed_loop.navigator().clouds_used() >= 49);
}

#[test]
fn without_a_3d_lidar_no_sweep_time_is_reported() {
    let mut scenario = shipped_scenario("paper_tunnel_6x4").unwrap();
    assert!(!scenario.sensors.lidar3d.enabled);
    scenario.run.duration = 1.0;
    let m = ClosedLoop::new(&scenario).unwrap().finish().metrics;
    assert_eq!(m.cloud_cpu_us, None);
}
