//! After set-up, a control step of the closed loop (plant sub-steps, sensors, EKF, navigator
//! with the `sqp` backend, mission, log row into the preallocated log) allocates nothing.

use std::path::Path;

use subt_core::Settings;
use subt_sim::runner::{ClosedLoop, Scenario};

mod support;
use support::counting_alloc::{counted, counter_is_live};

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
    for _ in 0..120 {
        assert!(closed_loop.step());
    }
    let (steps, n) = counted(|| (0..100).filter(|_| closed_loop.step()).count());
    assert_eq!(steps, 100, "the loop ended early");
    assert!(counter_is_live());
    assert_eq!(n, 0, "{n} allocations in 100 control steps");
}
