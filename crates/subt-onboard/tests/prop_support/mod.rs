//! What the onboard loop's property tests share (`tests/prop_loop.rs` here, and through
//! `#[path]` subt-mavlink's and subt-ros2's `tests/prop_*.rs`): hostile numbers and the check
//! every step must pass: a finite setpoint, the command inside the OCP's input box.
#![allow(dead_code)] // each test binary uses what it needs

use proptest::prelude::*;
use subt_core::Settings;
use subt_onboard::{OnboardSettings, OnboardStep};

/// Proptest's defaults with `cases` unless `PROPTEST_CASES` is set.
pub fn config(cases: u32) -> ProptestConfig {
    let mut c = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = cases;
    }
    // failing inputs are kept as named regression cases in the tests, not in files
    c.failure_persistence = None;
    c
}

/// Mostly `lo..hi`, often hostile: NaN, +-inf, zero, negative, huge, tiny, any bits.
pub fn wild(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => lo..hi,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => -1e6..0.0,
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(f64::MIN_POSITIVE), Just(f64::MAX)],
        1 => any::<f64>(),
    ]
}

/// As [`wild`], in `f32` (the wire's precision).
pub fn wild32(lo: f32, hi: f32) -> impl Strategy<Value = f32> {
    prop_oneof![
        6 => lo..hi,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0f32),
        1 => -1e6f32..0.0,
        1 => prop_oneof![Just(f32::MAX), Just(f32::MIN), Just(f32::MIN_POSITIVE)],
        1 => any::<f32>(),
    ]
}

/// Time stamps of a stream: mostly forward by up to a few periods, sometimes back, stuck,
/// NaN or far off.
pub fn stamps(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(
        prop_oneof![
            8 => (0u8..=10).prop_map(|k| 0.01 * f64::from(k)),
            1 => Just(-0.05),
            1 => wild(-10.0, 10.0),
        ],
        n,
    )
    .prop_map(|dts| {
        let mut t = 0.0;
        dts.into_iter()
            .map(|dt| {
                // a NaN or infinite jump is one bad stamp, not the end of the clock
                let next = t + dt;
                if next.is_finite() {
                    t = next;
                    t
                } else {
                    next
                }
            })
            .collect()
    })
}

/// Fails unless the step's setpoint is finite, the normalized thrust in 0..=1, the command
/// inside the OCP's box (roll, pitch, thrust) and the yaw rate within the heading
/// correction's limit (or the mission's turn rate).
pub fn check_step(out: &OnboardStep, s: &Settings, o: &OnboardSettings) -> Result<(), TestCaseError> {
    let t = &out.target;
    for (name, v) in [
        ("roll_rad", t.roll_rad),
        ("pitch_rad", t.pitch_rad),
        ("yaw_rad", t.yaw_rad),
        ("yaw_rate_rps", t.yaw_rate_rps),
        ("thrust", t.thrust),
    ] {
        prop_assert!(v.is_finite(), "target.{} = {}: {:?}", name, v, out);
    }
    prop_assert!((0.0..=1.0).contains(&t.thrust), "thrust {}", t.thrust);
    let c = &out.row.command;
    let ocp = &s.ocp;
    prop_assert!(
        (ocp.roll_min_rad..=ocp.roll_max_rad).contains(&c.roll_rad),
        "roll: {:?}",
        out
    );
    prop_assert!(
        (ocp.pitch_min_rad..=ocp.pitch_max_rad).contains(&c.pitch_rad),
        "pitch: {:?}",
        out
    );
    prop_assert!(
        (ocp.thrust_min_mps2..=ocp.thrust_max_mps2).contains(&c.thrust_mps2),
        "thrust: {:?}",
        out
    );
    let yaw_max = s.heading.yaw_rate_max_rps.max(o.turn_rate_rps.abs());
    prop_assert!(
        c.yaw_rate_rps.abs() <= yaw_max,
        "yaw rate beyond {}: {:?}",
        yaw_max,
        out
    );
    Ok(())
}
