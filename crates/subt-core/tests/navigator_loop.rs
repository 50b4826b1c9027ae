//! The navigator in closed loop with the NMPC's own prediction model, a simulated 2D scan of
//! a corridor with a wall ahead, and bad input.

use subt_core::model::euler_step;
use subt_core::navigator::{Fallback, Navigator, References, StepInput};
use subt_core::perception::{LaserScan, PerceptionMode, RangeReading};
use subt_core::testing::{box_scan, scan360};
use subt_core::Settings;

/// Flies at 1 m/s reference toward a wall 4 m ahead for `steps` steps of `Ts` with safety
/// distance `d_s`, the plant being the OCP's own model (`euler_step`) and the scan exact
/// (`box_scan`). Returns (closest approach, final distance, final vx).
fn fly_at_wall(safety_distance_m: f64, steps: usize) -> (f64, f64, f64) {
    let mut settings = Settings::default(); // the `sqp` backend
                                            // the paper's five axes (the K-plane mode's stop: navigator_planes.rs)
    settings.perception.mode = PerceptionMode::PaperAxes;
    // geometry, not timing: no wall-clock budget (a loaded CI machine would hit it)
    settings.solver = settings.solver.without_time_budget();
    settings.navigator.safety_distance_m = safety_distance_m;
    let mut nav = Navigator::new(&settings).unwrap();
    let m = settings.model.clone();
    let ts = settings.ocp.sample_time_s;
    // z, vx, vy, vz, phi, theta, dxp, dxm, dyp, dym, dzp
    let mut x = [1.0, 0.8, 0.0, 0.0, 0.0, 0.0, 4.0, 10.0, 1.75, 1.75, 2.0];
    let mut scan = scan360();
    let mut closest = f64::INFINITY;
    for _ in 0..steps {
        box_scan([x[6], x[7], x[8], x[9]], &mut scan);
        let input = StepInput {
            ages: Default::default(),
            scan: Some(&scan),
            cloud: None,
            range_up: Some(RangeReading {
                range_m: x[10],
                range_min_m: 0.1,
                range_max_m: 10.0,
            }),
            yaw_rate_rps: 0.0,
            estimate: Some([x[0], x[1], x[2], x[3], x[4], x[5]]),
            references: References {
                altitude_m: 1.0,
                vx_mps: 1.0,
                vy_mps: 0.0,
                direction_hint_rad: None,
            },
        };
        let out = nav.step(&input, ts);
        assert_eq!(out.fallback, None);
        let c = out.command;
        assert!(c.roll_rad.is_finite() && c.pitch_rad.is_finite() && c.thrust_mps2.is_finite());
        x = euler_step(&m, ts, &x, &[c.roll_rad, c.pitch_rad, c.thrust_mps2]);
        closest = closest.min(x[6]);
    }
    (closest, x[6], x[1])
}

/// The stop in front of the wall is `d_s` plus the receding horizon's standing-off (about
/// 5 cm: the velocity reference pulls, the actuation-rate cost resists the last creep):
/// measured 1.049 m for `d_s = 1`, never inside `d_s`. The band `[d_s - 0.01, d_s + 0.06]`
/// catches a ~4 cm error in the constraint's rate term or the `u_prev` rate term, and a
/// halved `d_s` (the old band, 0.9..1.3 m, caught neither). 300 steps (15 s) of `sqp`, and
/// `d_s` = 0.6 and 1.0 m (the stop moves with `d_s`, not with the wall). The OpEn backends'
/// accuracy is checked on the anchors (crates/subt-cli/tests/anchors_open.rs).
#[test]
fn flying_at_a_wall_stops_at_the_safety_distance() {
    for ds in [0.6, 1.0] {
        let (closest, last, vx) = fly_at_wall(ds, 300);
        eprintln!("d_s {ds}: closest {closest:.4} m, stopped at {last:.4} m, vx {vx:.5} m/s");
        assert!(closest >= ds - 0.01, "d_s {ds}: closest approach {closest:.3} m");
        assert!(last <= ds + 0.06, "d_s {ds}: stopped {last:.3} m from the wall");
        assert!(vx.abs() < 0.005, "d_s {ds}: it should have stopped, vx = {vx:.4}");
    }
}

#[test]
fn bad_input_gives_a_finite_fallback_with_a_reason() {
    let settings = Settings::default();
    let mut nav = Navigator::new(&settings).unwrap();
    let mut scan = scan360();
    box_scan([3.0, 3.0, 2.0, 2.0], &mut scan);
    scan.ranges[10] = f64::NAN;
    let input = StepInput {
        ages: Default::default(),
        scan: Some(&scan),
        cloud: None,
        range_up: None,
        yaw_rate_rps: f64::NAN,
        estimate: Some([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]),
        references: References {
            altitude_m: 1.0,
            vx_mps: 0.5,
            vy_mps: 0.0,
            direction_hint_rad: None,
        },
    };
    let out = nav.step(&input, 0.05);
    assert_eq!(out.fallback, Some(Fallback::NonFiniteEstimate));
    let c = out.command;
    assert!(
        c.roll_rad.is_finite()
            && c.pitch_rad.is_finite()
            && c.thrust_mps2.is_finite()
            && c.yaw_rate_rps.is_finite()
    );
    // A malformed scan is rejected, never a panic; the step still commands.
    let bad = LaserScan {
        angle_increment_rad: 0.0,
        ..scan360()
    };
    let input = StepInput {
        ages: Default::default(),
        scan: Some(&bad),
        estimate: Some([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ..input
    };
    let out = nav.step(&input, 0.05);
    assert!(out.scan_rejected);
    assert!(out.command.thrust_mps2.is_finite());
}
