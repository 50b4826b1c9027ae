//! A `Navigator` step by step, the first thing to run:
//! `cargo run --release -p subt-core --example navigator_steps`.
//!
//! The navigator is built from the default `Settings` (the paper's Tables 1 and 2). Each
//! control step (Ts = 50 ms) it gets the step's sensor data, as a flight computer would pass
//! it on: ten IMU samples (200 Hz) and a downward range for its estimator, then a 2D lidar
//! scan and an upward range for the five obstacle distances, and the references. Here the
//! vehicle hovers at 1 m in a 3.5 m wide corridor with a wall 6 m ahead and is asked to fly
//! forward at 1 m/s; it prints the command of each step (desired roll and pitch, thrust, yaw
//! rate), the distances the OCP used and the solver's status. The scene stands still (no
//! vehicle is simulated here): the pitch goes to its limit as the NMPC asks for speed. The
//! closed loop with a vehicle and sensors is `subt sim` (`crates/subt-sim`).

use subt_core::navigator::{Navigator, References, StepInput};
use subt_core::perception::RangeReading;
use subt_core::testing::{box_scan, scan360};
use subt_core::Settings;

fn main() {
    let settings = Settings::default();
    let mut navigator = Navigator::new(&settings).expect("the default settings are valid");
    let ts = settings.ocp.sample_time_s;

    // The synthetic world: walls 6 m ahead, 10 m behind, 1.75 m left and right; ceiling 2 m
    // above the vehicle.
    let mut scan = scan360();
    box_scan([6.0, 10.0, 1.75, 1.75], &mut scan);
    let range_up = RangeReading {
        range_m: 2.0,
        range_min_m: 0.1,
        range_max_m: 10.0,
    };
    let references = References {
        altitude_m: 1.0,
        vx_mps: 1.0,
        vy_mps: 0.0,
        direction_hint_rad: None,
    };

    println!(
        "step  roll [rad]  pitch [rad]  thrust [m/s^2]  yaw rate [rad/s]  d x+ x- y+ y- z+ [m]   status"
    );
    for step in 0..8 {
        // IMU at 200 Hz: level and still, so the accelerometer reads +g along body z.
        let imu_dt_s = ts / 10.0;
        for _ in 0..10 {
            // The outcome says whether the sample was used or rejected (non-finite, bad dt).
            let _ = navigator.on_imu([0.0, 0.0, 0.0], [0.0, 0.0, 9.81], imu_dt_s);
        }
        let _ = navigator.on_range_down(1.0);
        let input = StepInput {
            ages: Default::default(),
            scan: Some(&scan),
            cloud: None,
            range_up: Some(range_up),
            yaw_rate_rps: 0.0,
            estimate: None, // use the navigator's own EKF
            references,
        };
        let out = navigator.step(&input, ts);
        let c = out.command;
        let d = out.distances_m;
        let status = match (&out.fallback, &out.report) {
            (Some(reason), _) => format!("fallback: {reason:?}"),
            (None, Some(report)) => format!("{} ({} iterations)", report.status.as_str(), report.iterations),
            (None, None) => "no solve".to_string(),
        };
        println!(
            "{step:>4}  {:>10.4}  {:>11.4}  {:>14.3}  {:>16.4}  {:.2} {:.2} {:.2} {:.2} {:.2}   {status}",
            c.roll_rad, c.pitch_rad, c.thrust_mps2, c.yaw_rate_rps, d[0], d[1], d[2], d[3], d[4]
        );
    }
}
