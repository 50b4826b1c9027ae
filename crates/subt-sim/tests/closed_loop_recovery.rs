//! The gentle recovery (`perception.mode = "planes"`, `navigator.recovery_*`,
//! docs/ocp_planes.md "Recovery"): the vehicle stands on the floor of a 4 m wide tunnel 0.6 m
//! from its left wall (inside `d_s = 1 m`) and takes off. With the recovery it backs out of
//! `d_s` at a bounded speed and tilt, without a jump in altitude and without going toward the
//! other wall; without it (`recovery_speed_mps = 0`, and the paper's axes) the OCP is
//! infeasible and its least-violating answer (full tilt) throws the vehicle across the tunnel
//! and up (measured: |vy| 1.6 m/s, 2 m altitude for z_r = 1 m).

use std::path::Path;

use subt_core::perception::PerceptionMode;
use subt_core::Settings;
use subt_sim::runner::{ClosedLoop, RunOutcome, Scenario};

/// Walls at y = +-2 m; the start is at y = 1.4 m.
const NEAR_WALL: &str = r#"
[world.tunnel]
cross_section = { shape = "rectangular", width_m = 4.0, height_m = 3.0 }
segments = [{ kind = "straight", length_m = 30.0 }]
flight_height_m = 1.0
[start]
position = [2.0, 1.4, 0.0]
[reference]
altitude = 1.0
velocity = [0.5, 0.0]
[run]
duration = 12.0
[controller.solver]
backend = "sqp"
[controller.perception]
mode = "planes"
"#;

fn fly(recovery_speed_mps: f64, mode: PerceptionMode) -> RunOutcome {
    let mut s = Scenario::from_toml_str(
        NEAR_WALL,
        "near_wall",
        "near_wall.toml",
        Path::new("."),
        &Settings::default(),
    )
    .expect("scenario parses");
    s.controller.navigator.recovery_speed_mps = recovery_speed_mps;
    s.controller.perception.mode = mode;
    ClosedLoop::new(&s).expect("scenario builds").finish()
}

/// (max |vy| body, max |roll|, max z, min y, time at which y <= 1.0 m).
fn summary(outcome: &RunOutcome) -> (f64, f64, f64, f64, Option<f64>) {
    let rows = &outcome.rows;
    let max =
        |f: &dyn Fn(&subt_sim::runner::LogRow) -> f64| rows.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    let vy = max(&|r| r.v_heading_mps[1].abs());
    let roll = max(&|r| r.roll_rad.abs());
    let z = max(&|r| r.position_world_m[2]);
    let y_min = rows
        .iter()
        .map(|r| r.position_world_m[1])
        .fold(f64::INFINITY, f64::min);
    let out = rows.iter().find(|r| r.position_world_m[1] <= 1.0).map(|r| r.t_s);
    (vy, roll, z, y_min, out)
}

#[test]
fn inside_the_safety_distance_the_vehicle_backs_out_gently() {
    let s = Settings::default();
    let outcome = fly(s.navigator.recovery_speed_mps, PerceptionMode::Planes);
    assert!(!outcome.metrics.collided);
    assert_eq!(outcome.metrics.fallbacks, 0);
    let (vy, roll, z, y_min, out) = summary(&outcome);
    eprintln!("recovery on: max |vy| {vy:.2} m/s, max |roll| {roll:.3} rad, max z {z:.2} m, min y {y_min:.2} m, out at {out:?} s");
    let w = s.navigator.recovery_speed_mps;
    assert!(vy <= w + 0.1, "backed out at {vy:.2} m/s (recovery speed {w})");
    assert!(
        roll <= s.navigator.recovery_tilt_rad + 0.05,
        "rolled {roll:.3} rad"
    );
    assert!(z <= 1.0 + 0.2, "climbed to {z:.2} m for z_r = 1 m");
    assert!(
        y_min >= -1.0,
        "went to y = {y_min:.2} m, within d_s of the other wall (y = -2)"
    );
    let out = out.expect("never got d_s from the wall");
    assert!(out <= 6.0, "out of d_s only at {out:.1} s");
    // and it stays out: the last second is at d_s from both walls
    let last = outcome.rows.iter().rev().take(20);
    for r in last {
        assert!(
            r.wall_clearance_m >= 0.9,
            "{:.2} m at {:.1} s",
            r.wall_clearance_m,
            r.t_s
        );
    }
}

#[test]
fn without_the_recovery_the_least_violating_answer_jumps() {
    // what the recovery replaces: the scenario really is the infeasible start it is about
    for mode in [PerceptionMode::Planes, PerceptionMode::PaperAxes] {
        let (vy, roll, z, y_min, _) = summary(&fly(0.0, mode));
        eprintln!("recovery off ({mode:?}): max |vy| {vy:.2} m/s, max |roll| {roll:.3} rad, max z {z:.2} m, min y {y_min:.2} m");
        assert!(vy > 1.0 && z > 1.5, "{mode:?}: |vy| {vy:.2} m/s, z {z:.2} m");
    }
}
