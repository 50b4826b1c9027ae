//! With every fault on (patches, spikes, bias steps, gyro spikes, dark floor, latency,
//! mismatch, gusts, control-period jitter, a solver iteration cap), a control step still
//! allocates nothing after set-up (the random patches are drawn into room reserved in `new`).

use std::path::Path;

use subt_core::Settings;
use subt_sim::runner::{ClosedLoop, Scenario};

mod support;
use support::{assert_steps_do_not_allocate, fly_steps};

#[test]
fn a_faulted_control_step_does_not_allocate() {
    let text = r#"
[world.tunnel]
cross_section = { shape = "rectangular", width_m = 6.0, height_m = 4.0 }
segments = [{ kind = "straight", length_m = 30.0 }]
flight_height_m = 1.0
[start]
position = [2.0, 0.0, 0.0]
[run]
duration = 20.0
continue_after_collision = true
[sensors.lidar]
dropout_probability = 0.1
burst_probability = 0.1
latency_s = 0.1
spike_probability = 0.01
wet_patches = [{ center_m = [8.0, 3.0, 1.0], radius_m = 1.0 }]
wet_patch_count = 5
outage = [{ at_s = 9.0, duration_s = 0.3 }]
[sensors.range_up]
spike_probability = 0.05
latency_s = 0.06
[sensors.range_down]
spike_probability = 0.01
[sensors.imu]
latency_s = 0.01
bias_steps = [{ at_s = 7.0, gyro_rps = [0.0, 0.0, 0.01] }]
gyro_spikes = [{ at_s = 8.0, duration_s = 0.2, rate_rps = [0.0, 0.0, 0.5] }]
[sensors.flow]
dropout_probability = 0.2
latency_s = 0.05
dark_floor = [{ center_m = [9.0, 0.0], radius_m = 0.3 }]
dark_floor_patch_count = 3
dark_floor_patch_radius_m = 0.2
[plant]
thrust_mismatch = 1.02
drag_mismatch = 1.2
attitude_time_constant_mismatch = 0.8
[plant.wind]
gust_std_mps = 0.2
[faults]
control_period_jitter_s = 0.005
solver_max_iterations = 20
[controller.solver]
backend = "sqp"
"#;
    let s = Scenario::from_toml_str(text, "t", "t.toml", Path::new("."), &Settings::default()).unwrap();
    let mut closed_loop = ClosedLoop::new(&s).unwrap();
    fly_steps(&mut closed_loop, 120);
    assert_steps_do_not_allocate(&mut closed_loop, 100, "faulted control steps");
    let f = closed_loop.finish().metrics.faults;
    assert!(
        f.sensors.imu.gyro_spike_samples > 0 && f.sensors.imu.bias_steps == 1,
        "{f:?}"
    );
    assert!(
        f.sensors.lidar.outage_scans > 0 && f.sensors.lidar.spike_beams > 0,
        "{f:?}"
    );
    assert!(f.control_period.jittered_steps > 200, "{f:?}");
}
