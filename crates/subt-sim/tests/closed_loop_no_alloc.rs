//! After set-up, a control step of the closed loop (plant sub-steps, sensors, EKF, navigator
//! with the `sqp` backend, mission, log row into the preallocated log) allocates nothing.

use std::path::Path;

use subt_core::Settings;
use subt_sim::runner::{ClosedLoop, Scenario};

mod support;
use support::{assert_steps_do_not_allocate, fly_steps};

#[test]
fn a_control_step_does_not_allocate() {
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
"#;
    let s = Scenario::from_toml_str(text, "t", "t.toml", Path::new("."), &Settings::default()).unwrap();
    let mut closed_loop = ClosedLoop::new(&s).unwrap();
    // warm up: take-off and the first second of cruise
    fly_steps(&mut closed_loop, 120);
    assert_steps_do_not_allocate(&mut closed_loop, 100, "control steps");
}
