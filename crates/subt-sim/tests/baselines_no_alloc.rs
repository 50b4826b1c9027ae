//! After set-up, a control step of the closed loop with a reactive baseline behind the seam
//! (`ClosedLoop::selected`: the PX4 CollisionPrevention velocity clamp and the potential
//! field, each with its velocity-to-attitude loop, the shared EKF and heading correction)
//! allocates nothing, like the NMPC's (`closed_loop_no_alloc.rs`).

use subt_sim::runner::{shipped_scenario, ClosedLoop, ControllerKind};

mod support;
use support::{assert_steps_do_not_allocate, fly_steps};

#[test]
fn a_baseline_control_step_does_not_allocate() {
    for kind in [ControllerKind::VelocityClamp, ControllerKind::PotentialField] {
        let mut scenario = shipped_scenario("paper_tunnel_6x4").unwrap();
        scenario.run.duration = 20.0;
        scenario.run.controller = kind;
        let mut closed_loop = ClosedLoop::selected(&scenario).unwrap();
        // warm up: take-off and the first second of cruise
        fly_steps(&mut closed_loop, 120);
        assert_steps_do_not_allocate(&mut closed_loop, 100, &format!("{kind} control steps"));
    }
}
