//! Walls told from the floor: two constraint scenarios (not shipped) in which the closest
//! approach to a wall or the roof is the collision constraint's doing, flown at the paper's
//! `d_s = 1 m` and at a weakened `d_s`. The clearance asserted is `wall_clearance_m` /
//! `min_wall_clearance_m` (crates/subt-sim/src/runner/metrics.rs: walls and roof, never the
//! floor below, which the OCP does not constrain). A `d_s` halved inside the navigator fails
//! both (the stop moves to about `d_s / 2`).
//!
//! * a dead end: flying at 1 m/s into a capped tunnel end, the vehicle stops `d_s` (plus the
//!   receding horizon's few centimetres) in front of it (x+);
//! * a low roof: an altitude reference 0.7 m under the roof, the roof constraint (z+) holds
//!   the vehicle `d_s` below it.

use std::path::Path;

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

fn fly(text: &str, safety_distance_m: f64) -> RunOutcome {
    let mut s = Scenario::from_toml_str(text, "walls", "walls.toml", Path::new("."), &Settings::default())
        .expect("scenario parses");
    s.controller.navigator.safety_distance_m = safety_distance_m;
    ClosedLoop::new(&s).expect("scenario builds").finish()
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
    for ds in [1.0, 0.6] {
        let outcome = fly(DEAD_END, ds);
        let (min, last) = wall_clearance("dead end", &outcome);
        eprintln!("dead end, d_s {ds}: min wall clearance {min:.3} m, at the end {last:.3} m");
        assert!(
            min >= ds - 0.1 && min <= ds + 0.1,
            "d_s {ds}: closest to the end wall {min:.3} m, want d_s +- 0.1"
        );
        assert!(
            (last - ds).abs() <= 0.1,
            "d_s {ds}: stopped {last:.3} m from the end wall"
        );
        // it is the end wall (the segment ends at x = 12 m), and the floor is not it
        let x = outcome.rows.last().unwrap().position_world_m[0];
        assert!((x + last - 12.0).abs() < 0.1, "d_s {ds}: stopped at x = {x:.3} m");
        assert!(
            outcome.metrics.min_clearance_m < min,
            "the floor is nearer than the wall"
        );
    }
}

#[test]
fn a_low_roof_holds_the_vehicle_the_safety_distance_below_it() {
    for ds in [1.0, 0.6] {
        let outcome = fly(LOW_ROOF, ds);
        let (min, last) = wall_clearance("low roof", &outcome);
        let row = outcome.rows.last().unwrap();
        eprintln!(
            "low roof, d_s {ds}: min wall clearance {min:.3} m, at the end {last:.3} m (z+ {:.3}, z {:.3})",
            row.true_m[4], row.position_world_m[2]
        );
        // the reference (1.5 m) is 0.7 m under the roof: only the constraint keeps it lower
        let want = ds.max(0.7);
        assert!(
            min >= want - 0.1 && min <= want + 0.1,
            "d_s {ds}: closest to the roof {min:.3} m, want {want} +- 0.1"
        );
        assert!(
            (row.true_m[4] - want).abs() <= 0.1,
            "d_s {ds}: z+ {:.3} m at the end",
            row.true_m[4]
        );
    }
}
