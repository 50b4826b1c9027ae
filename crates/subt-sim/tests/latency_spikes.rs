//! Issue 11's input faults on the paper's S-tunnel at 1.2 m/s
//! (`scenarios/paper_s_tunnel_3p5x3.toml`): latency of every sensor flown with and without
//! the navigator's latency compensation (`navigator.max_compensated_age_s`), and 1 % lidar
//! range spikes with and without the spike filter (`perception.spike_filter`). Each side
//! asserts what was measured: the protected flight keeps its walls at `d_s - 0.1` or more,
//! the unprotected one does not (numbers in `crates/subt-sim/README.md`, "Faults").

use std::path::Path;

use subt_core::Settings;
use subt_sim::runner::{ClosedLoop, RunOutcome, Scenario};

fn fly(extra: &str, seed: u64) -> RunOutcome {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let base = std::fs::read_to_string(dir.join("paper_s_tunnel_3p5x3.toml")).unwrap();
    // without the file's own `[controller.perception]` pin (paper-axes, no spike filter):
    // each test names the perception it flies
    let pin = base
        .find("[controller.perception]")
        .expect("the trial pins its perception");
    let (base, pinned) = base.split_at(pin);
    assert!(
        !pinned.trim_start_matches("[controller.perception]").contains('['),
        "the pin is the file's last section"
    );
    let text = format!("{base}\n{extra}");
    let mut scenario =
        Scenario::from_toml_str(&text, "test", "test.toml", &dir, &Settings::default()).unwrap();
    scenario.run.seed = seed;
    ClosedLoop::new(&scenario).unwrap().finish()
}

fn wall_m(outcome: &RunOutcome) -> f64 {
    outcome.metrics.min_wall_clearance_m.unwrap_or(f64::INFINITY)
}

const LATE: &str = "[sensors.lidar]\nlatency_s = 0.3\n[sensors.range_up]\nlatency_s = 0.3\n\
                    [sensors.imu]\nlatency_s = 0.3\n[sensors.flow]\nlatency_s = 0.3\n";

#[test]
fn latency_compensation_keeps_the_walls_that_late_inputs_lose() {
    for seed in [1, 2] {
        let on = fly(
            &format!("{LATE}[controller.perception]\nmode = \"paper-axes\"\n"),
            seed,
        );
        let off = fly(
            &format!(
                "{LATE}[controller.perception]\nmode = \"paper-axes\"\n\
                 [controller.navigator]\nmax_compensated_age_s = 0.0\n"
            ),
            seed,
        );
        let d_s = on.metrics.safety_distance_m;
        assert!(!on.metrics.collided, "seed {seed}: compensated run collided");
        assert!(
            wall_m(&on) >= d_s - 0.1,
            "seed {seed}: compensated wall {}",
            wall_m(&on)
        );
        assert!(
            wall_m(&off) < d_s - 0.1,
            "seed {seed}: uncompensated wall {}",
            wall_m(&off)
        );
        assert_eq!(on.metrics.inputs.compensated_age_max_s, 0.3);
        assert!(on.metrics.inputs.compensated_steps > 0);
        assert_eq!(off.metrics.inputs.compensated_steps, 0);
    }
}

#[test]
fn spike_filter_keeps_the_walls_that_range_spikes_lose() {
    for mode in ["paper-axes", "planes"] {
        for seed in [2, 3] {
            let spikes = format!(
                "[sensors.lidar]\nspike_probability = 0.01\n[controller.perception]\nmode = \"{mode}\"\n"
            );
            let on = fly(&format!("{spikes}spike_filter = true\n"), seed);
            let off = fly(&format!("{spikes}spike_filter = false\n"), seed);
            let d_s = on.metrics.safety_distance_m;
            assert!(
                wall_m(&on) >= d_s - 0.1,
                "{mode} seed {seed}: filtered wall {}",
                wall_m(&on)
            );
            assert!(on.metrics.inputs.spikes_rejected > 0);
            assert_eq!(off.metrics.inputs.spikes_rejected, 0);
            // without the filter the phantom obstacles push the vehicle off its path: the
            // paper-axes walls come closer, the planes mode's floor or roof
            assert!(
                off.metrics.min_clearance_m < on.metrics.min_clearance_m,
                "{mode} seed {seed}: {} vs {}",
                off.metrics.min_clearance_m,
                on.metrics.min_clearance_m
            );
            if mode == "paper-axes" {
                assert!(
                    wall_m(&off) < d_s - 0.1,
                    "seed {seed}: unfiltered wall {}",
                    wall_m(&off)
                );
            }
        }
    }
}
