//! Walls told from the floor: two constraint scenarios (not shipped) in which the closest
//! approach to a wall or the roof is the collision constraint's doing, flown at the paper's
//! `d_s = 1 m` and at a weakened `d_s`. The clearance asserted is `wall_clearance_m` /
//! `min_wall_clearance_m` (crates/subt-sim/src/runner/metrics.rs: walls and roof, never the
//! floor below, which the OCP does not constrain). A `d_s` halved inside the navigator fails
//! both (the stop moves to about `d_s / 2`). Each is flown in both perception modes: the
//! paper's five axes and the K-plane `planes` mode (the default), whose wall planes sit
//! `perception.planes_margin_m` nearer than the return they go through (so the stop is that
//! much further out).
//!
//! * a dead end: flying at 1 m/s into a capped tunnel end, the vehicle stops `d_s` (plus the
//!   receding horizon's few centimetres) in front of it (x+);
//! * a low roof: an altitude reference 0.7 m under the roof, the roof constraint (z+) holds
//!   the vehicle `d_s` below it.

use std::path::Path;

use subt_core::perception::PerceptionMode;
use subt_core::Settings;
use subt_sim::runner::{ClosedLoop, EndReason, RunOutcome, Scenario};

const DEAD_END: &str = r#"
[world.tunnel]
cross_section = { shape = "rectangular", width_m = 4.0, height_m = 3.0 }
segments = [{ kind = "straight", length_m = 12.0 }]
flight_height_m = 1.0
end_capped = true
[start]
position = [2.0, 0.0, 0.0]
[reference]
altitude = 1.0
velocity = [1.0, 0.0]
[mission]
target_along_m = 100.0
[run]
duration = 25.0
[controller.solver]
backend = "sqp"
"#;

const LOW_ROOF: &str = r#"
[world.tunnel]
cross_section = { shape = "rectangular", width_m = 6.0, height_m = 2.2 }
segments = [{ kind = "straight", length_m = 30.0 }]
flight_height_m = 1.0
[start]
position = [2.0, 0.0, 0.0]
[reference]
altitude = 1.5
velocity = [0.5, 0.0]
[run]
duration = 20.0
[controller.solver]
backend = "sqp"
"#;

const MODES: [PerceptionMode; 2] = [PerceptionMode::PaperAxes, PerceptionMode::Planes];

fn fly(text: &str, mode: PerceptionMode, safety_distance_m: f64) -> RunOutcome {
    let mut s = Scenario::from_toml_str(text, "walls", "walls.toml", Path::new("."), &Settings::default())
        .expect("scenario parses");
    s.controller.navigator.safety_distance_m = safety_distance_m;
    s.controller.perception.mode = mode;
    ClosedLoop::new(&s).expect("scenario builds").finish()
}

/// How much further out than `d_s` a wall constraint of `mode` holds the vehicle.
fn wall_margin_m(mode: PerceptionMode) -> f64 {
    match mode {
        PerceptionMode::PaperAxes => 0.0,
        PerceptionMode::Planes => Settings::default().perception.planes_margin_m,
    }
}

/// The smallest wall clearance over every step (take-off included: under a roof lower than
/// `d_s` above the reference the take-off never ends) and the last step's.
fn wall_clearance(name: &str, outcome: &RunOutcome) -> (f64, f64) {
    let m = &outcome.metrics;
    assert!(!m.collided, "{name}: collided at {:?}", m.first_collision_s);
    assert_ne!(outcome.end_reason, EndReason::Collision, "{name}");
    assert_eq!(m.fallbacks, 0, "{name}");
    let min = outcome
        .rows
        .iter()
        .map(|r| r.wall_clearance_m)
        .fold(f64::INFINITY, f64::min);
    let last = outcome.rows.last().expect("rows").wall_clearance_m;
    (min, last)
}

#[test]
fn a_dead_end_stops_the_vehicle_at_the_safety_distance() {
    for (mode, ds) in MODES.into_iter().flat_map(|m| [(m, 1.0), (m, 0.6)]) {
        let outcome = fly(DEAD_END, mode, ds);
        let (min, last) = wall_clearance("dead end", &outcome);
        eprintln!("dead end, {mode:?}, d_s {ds}: min wall clearance {min:.3} m, at the end {last:.3} m");
        let want = ds + wall_margin_m(mode);
        assert!(
            min >= want - 0.1 && min <= want + 0.1,
            "{mode:?}, d_s {ds}: closest to the end wall {min:.3} m, want {want} +- 0.1"
        );
        assert!(
            (last - want).abs() <= 0.1,
            "{mode:?}, d_s {ds}: stopped {last:.3} m from the end wall"
        );
        // it is the end wall (the segment ends at x = 12 m), and the floor is not it
        let x = outcome.rows.last().unwrap().position_world_m[0];
        assert!((x + last - 12.0).abs() < 0.1, "d_s {ds}: stopped at x = {x:.3} m");
        // at d_s = 1 the floor below (flight height 1 m, minus the body) is nearer than the
        // stop: the headline clearance is the floor's, the wall clearance the constraint's
        if ds == 1.0 {
            assert!(
                outcome.metrics.min_clearance_m < min,
                "{mode:?}: the floor is nearer than the wall"
            );
        }
    }
}

#[test]
fn a_low_roof_holds_the_vehicle_the_safety_distance_below_it() {
    for (mode, ds) in MODES.into_iter().flat_map(|m| [(m, 1.0), (m, 0.6)]) {
        let outcome = fly(LOW_ROOF, mode, ds);
        let (min, last) = wall_clearance("low roof", &outcome);
        let row = outcome.rows.last().unwrap();
        eprintln!(
            "low roof, {mode:?}, d_s {ds}: min wall clearance {min:.3} m, at the end {last:.3} m (z+ {:.3}, z {:.3})",
            row.true_m[4], row.position_world_m[2]
        );
        // the reference (1.5 m) is 0.7 m under the roof: only the constraint keeps it lower
        let want = ds.max(0.7);
        assert!(
            min >= want - 0.1 && min <= want + 0.1,
            "{mode:?}, d_s {ds}: closest to the roof {min:.3} m, want {want} +- 0.1"
        );
        assert!(
            (row.true_m[4] - want).abs() <= 0.1,
            "{mode:?}, d_s {ds}: z+ {:.3} m at the end",
            row.true_m[4]
        );
    }
}
