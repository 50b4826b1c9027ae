//! The navigator in closed loop with the NMPC's own prediction model, a simulated 2D scan of
//! a corridor with a wall ahead, and bad input.

use subt_core::model::{euler_step, NX};
use subt_core::navigator::{Fallback, Navigator, References, StepInput};
use subt_core::perception::LaserScan;
use subt_core::solver::SolverBackend;
use subt_core::testing::{box_scan, scan360};
use subt_core::Settings;

#[test]
fn flying_at_a_wall_stops_at_the_safety_distance() {
    for backend in [SolverBackend::OpenAlm, SolverBackend::Sqp] {
        let mut settings = Settings::default();
        settings.solver.backend = backend;
        let mut nav = Navigator::new(&settings).unwrap();
        let m = settings.model.clone();
        let ts = settings.ocp.sample_time_s;
        // z, vx, vy, vz, phi, theta, dxp, dxm, dyp, dym, dzp
        let mut x = [1.0, 0.8, 0.0, 0.0, 0.0, 0.0, 4.0, 10.0, 1.75, 1.75, 2.0];
        let mut scan = scan360();
        let mut closest = f64::INFINITY;
        for _ in 0..200 {
            box_scan([x[6], x[7], x[8], x[9]], &mut scan);
            let input = StepInput {
                scan: Some(&scan),
                range_up: Some(subt_core::perception::RangeReading {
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
                },
            };
            let out = nav.step(&input, ts);
            assert_eq!(out.fallback, None, "{backend:?}");
            let c = out.command;
            assert!(c.roll_rad.is_finite() && c.pitch_rad.is_finite() && c.thrust_mps2.is_finite());
            let next: [f64; NX] = euler_step(&m, ts, &x, &[c.roll_rad, c.pitch_rad, c.thrust_mps2]);
            x = next;
            closest = closest.min(x[6]);
        }
        // The constraint holds the predicted distance at d_s; the last 10 cm of braking are
        // the one-step lag of the constraint form (d_j + ddot_{j+1} Ts >= d_s).
        assert!(closest > 0.9, "{backend:?}: closest approach {closest:.3} m");
        assert!(
            x[6] < 1.3,
            "{backend:?}: it should have come close, ended at {:.3} m",
            x[6]
        );
        assert!(
            x[1].abs() < 0.05,
            "{backend:?}: it should have stopped, vx = {:.3}",
            x[1]
        );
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
        scan: Some(&scan),
        range_up: None,
        yaw_rate_rps: f64::NAN,
        estimate: Some([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]),
        references: References {
            altitude_m: 1.0,
            vx_mps: 0.5,
            vy_mps: 0.0,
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
        scan: Some(&bad),
        estimate: Some([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ..input
    };
    let out = nav.step(&input, 0.05);
    assert!(out.scan_rejected);
    assert!(out.command.thrust_mps2.is_finite());
}
