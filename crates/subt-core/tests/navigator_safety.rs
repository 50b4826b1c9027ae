//! Every safety path of `Navigator::step` (crates/subt-core/src/navigator.rs), one at a time and
//! with exact expected values:
//!
//! * an unknown sector (no usable beam) keeps its last distance, dead-reckoned with the
//!   estimated velocity (`d^a' = ddot^a`, the signs of `model::OBSTACLE_RATE`), for
//!   `navigator.unknown_hold_s`, then reads `navigator.unknown_distance_m`; never below 0;
//! * a sector that was never measured reads `unknown_distance_m`;
//! * a non-finite estimate gives the fallback command (brake against the velocity, PD thrust
//!   on the altitude reference, clamped to the OCP's box) and resets the plan to hover;
//! * the altitude reference shaping `b' = k_i (z_r - z)` runs only near a steady state
//!   (`|vz| < altitude_integral_max_vz_mps`) and stays within `altitude_integral_limit_m`.
//! * the descent governor raises the reference by a floor's drop, run out at its rate.
//!
//! The `sqp` backend (fast) is used throughout; the paths tested here do not depend on it.
//! `dt = 0.25 s` is a binary fraction, so that ages and dead-reckoned distances are exact.

use subt_core::model::obstacle;
use subt_core::navigator::{Fallback, Navigator, References, StepInput, StepOutput};
use subt_core::perception::{LaserScan, RangeReading};
use subt_core::solver::SolverBackend;
use subt_core::testing::{box_scan, scan360};
use subt_core::Settings;

const DT_S: f64 = 0.25;
const REFS: References = References {
    altitude_m: 1.0,
    vx_mps: 0.5,
    vy_mps: 0.0,
    direction_hint_rad: None,
};

fn settings() -> Settings {
    let mut s = Settings::default();
    s.solver.backend = SolverBackend::Sqp;
    s
}

fn up(range_m: f64) -> RangeReading {
    RangeReading {
        range_m,
        range_min_m: 0.1,
        range_max_m: 10.0,
    }
}

fn walls(d: [f64; 4]) -> LaserScan {
    let mut scan = scan360();
    box_scan(d, &mut scan);
    scan
}

/// A step's input: the scan, a 2 m upward range, no yaw rate, the estimate, `REFS` at
/// `altitude_m`.
fn input(scan: Option<&LaserScan>, estimate: [f64; 6], altitude_m: f64) -> StepInput<'_> {
    StepInput {
        ages: Default::default(),
        scan,
        cloud: None,
        range_up: Some(up(2.0)),
        yaw_rate_rps: 0.0,
        estimate: Some(estimate),
        references: References { altitude_m, ..REFS },
    }
}

fn step(nav: &mut Navigator, scan: Option<&LaserScan>, estimate: [f64; 6], dt_s: f64) -> StepOutput {
    nav.step(&input(scan, estimate, REFS.altitude_m), dt_s)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12
}

/// x+, x-, y+, y- at 4, 6, 1.5, 2 m, then the scan stops: each horizontal sector is
/// dead-reckoned with its own sign (x+: -vx, x-: +vx, y+: -vy, y-: +vy) while z+ stays measured.
#[test]
fn unknown_sectors_are_dead_reckoned_with_the_velocity() {
    let mut nav = Navigator::new(&settings()).unwrap();
    let (vx, vy) = (0.4, -0.2);
    let est = [1.0, vx, vy, 0.0, 0.0, 0.0];
    let out = step(&mut nav, Some(&walls([4.0, 6.0, 1.5, 2.0])), est, DT_S);
    let d0 = out.distances_m;
    for (a, want) in [4.0, 6.0, 1.5, 2.0, 2.0].into_iter().enumerate() {
        assert!(
            (d0[a] - want).abs() < 0.02,
            "measured sector {a}: {:.4} m, want {want}",
            d0[a]
        );
    }
    for k in 1..=4 {
        let out = step(&mut nav, None, est, DT_S);
        let t = k as f64 * DT_S;
        assert_eq!(
            out.measured_m[..4],
            [None; 4],
            "no scan: nothing measured horizontally"
        );
        let want = [
            d0[0] - vx * t, // approaching the wall ahead
            d0[1] + vx * t,
            d0[2] - vy * t, // vy < 0: moving away from y+
            d0[3] + vy * t,
        ];
        for (a, (got, want)) in out.distances_m.iter().zip(want).enumerate() {
            assert!(
                close(*got, want),
                "after {t} s without a scan, sector {a} is {got:.6} m, want {want:.6} m"
            );
        }
        assert!(
            close(out.distances_m[obstacle::Z_PLUS], 2.0),
            "z+ is still measured"
        );
        assert_eq!(out.fallback, None);
    }
}

/// One sector's beams all fail (NaN) while the others read: only that sector is held, and
/// after `unknown_hold_s` (age > hold, not >=) it reads `unknown_distance_m`.
#[test]
fn one_failed_sector_is_held_then_becomes_unknown_after_the_hold_time() {
    let s = settings();
    assert_eq!(
        s.navigator.unknown_hold_s,
        4.0 * DT_S,
        "the test counts steps of 0.25 s"
    );
    let mut nav = Navigator::new(&s).unwrap();
    let vx = 0.5;
    let est = [1.0, vx, 0.0, 0.0, 0.0, 0.0];
    let out = step(&mut nav, Some(&walls([3.0, 5.0, 1.5, 1.5])), est, DT_S);
    let held0 = out.distances_m[obstacle::X_PLUS];
    let mut blind = walls([3.0, 5.0, 1.5, 1.5]);
    for (i, r) in blind.ranges.iter_mut().enumerate() {
        let a = blind.angle_min_rad + i as f64 * blind.angle_increment_rad;
        if a.cos() > 0.5_f64.sqrt() {
            *r = f64::NAN; // the whole x+ sector (and more)
        }
    }
    for k in 1..=4 {
        let out = step(&mut nav, Some(&blind), est, DT_S);
        assert_eq!(out.measured_m[obstacle::X_PLUS], None, "x+ must be unmeasured");
        assert!(out.measured_m[obstacle::X_MINUS].is_some());
        let want = held0 - vx * k as f64 * DT_S;
        assert!(
            close(out.distances_m[obstacle::X_PLUS], want),
            "age {} s: x+ = {:.6} m, want {want:.6} (held, shrinking while approaching)",
            k as f64 * DT_S,
            out.distances_m[obstacle::X_PLUS]
        );
        assert!((out.distances_m[obstacle::X_MINUS] - 5.0).abs() < 0.02);
    }
    let out = step(&mut nav, Some(&blind), est, DT_S);
    assert_eq!(
        out.distances_m[obstacle::X_PLUS],
        s.navigator.unknown_distance_m,
        "after unknown_hold_s the sector counts as free"
    );
    // A new reading replaces the unknown value at once.
    let out = step(&mut nav, Some(&walls([2.5, 5.0, 1.5, 1.5])), est, DT_S);
    assert!((out.distances_m[obstacle::X_PLUS] - 2.5).abs() < 0.02);
}

/// Never measured: `unknown_distance_m` from the first step; dead-reckoning never goes below
/// 0; a non-finite velocity leaves the held value as it is (and the step falls back).
#[test]
fn held_distances_start_free_never_go_negative_and_ignore_a_nan_velocity() {
    let s = settings();
    let mut nav = Navigator::new(&s).unwrap();
    let out = step(&mut nav, None, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], DT_S);
    assert_eq!(out.distances_m[..4], [s.navigator.unknown_distance_m; 4]);

    let mut nav = Navigator::new(&s).unwrap();
    step(
        &mut nav,
        Some(&walls([1.2, 6.0, 1.5, 1.5])),
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        DT_S,
    );
    let out = step(&mut nav, None, [1.0, f64::NAN, 0.0, 0.0, 0.0, 0.0], DT_S);
    assert_eq!(out.fallback, Some(Fallback::NonFiniteEstimate));
    assert!(
        (out.distances_m[obstacle::X_PLUS] - 1.2).abs() < 0.02,
        "{:?}",
        out.distances_m
    );
    assert!(out.distances_m.iter().all(|d| d.is_finite()));
    // 2 m/s toward a wall 1.2 m ahead for 0.75 s: clamped at 0, not -0.3.
    let mut last = f64::NAN;
    for _ in 0..3 {
        last = step(&mut nav, None, [1.0, 2.0, 0.0, 0.0, 0.0, 0.0], DT_S).distances_m[obstacle::X_PLUS];
    }
    assert_eq!(last, 0.0);
}

/// A non-finite or non-positive `dt` is replaced by `Ts` (the dead-reckoning uses `Ts`).
#[test]
fn a_bad_dt_is_replaced_by_the_sample_time() {
    let s = settings();
    let ts = s.ocp.sample_time_s;
    for bad in [f64::NAN, 0.0, -1.0, f64::INFINITY] {
        let mut nav = Navigator::new(&s).unwrap();
        let est = [1.0, 0.5, 0.0, 0.0, 0.0, 0.0];
        let d0 = step(&mut nav, Some(&walls([3.0, 5.0, 1.5, 1.5])), est, ts).distances_m[0];
        let out = step(&mut nav, None, est, bad);
        assert!(
            close(out.distances_m[0], d0 - 0.5 * ts),
            "dt = {bad}: x+ = {}",
            out.distances_m[0]
        );
    }
}

/// The fallback command, term by term: roll `k_v vy`, pitch `-k_v vx` (brake), thrust
/// `g + k_z (z_r - z) - k_vz vz`, each clamped to the OCP's box; after it the plan is hover.
#[test]
fn the_fallback_brakes_holds_altitude_and_resets_the_plan() {
    let s = settings();
    let nav_s = &s.navigator;
    let g = s.model.gravity_mps2;
    let mut nav = Navigator::new(&s).unwrap();
    let scan = walls([3.0, 5.0, 1.5, 1.5]);
    // A few normal steps first, so that the plan is not hover any more.
    for _ in 0..3 {
        step(&mut nav, Some(&scan), [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.05);
    }
    assert!(
        nav.plan().chunks_exact(3).any(|u| u != [0.0, 0.0, g]),
        "the plan moved"
    );

    let (z, vx, vy, vz) = (0.8, 0.5, -0.2, 0.1);
    let input = StepInput {
        ages: Default::default(),
        scan: Some(&scan),
        cloud: None,
        range_up: None,
        yaw_rate_rps: 0.0,
        estimate: Some([z, vx, vy, vz, f64::NAN, 0.0]),
        references: REFS,
    };
    let out = nav.step(&input, 0.05);
    assert_eq!(out.fallback, Some(Fallback::NonFiniteEstimate));
    assert!(out.report.is_none());
    let c = out.command;
    let kv = nav_s.fallback_velocity_gain_rad_per_mps;
    assert!(close(c.roll_rad, kv * vy), "roll {}", c.roll_rad);
    assert!(close(c.pitch_rad, -kv * vx), "pitch {}", c.pitch_rad);
    let thrust = g + nav_s.fallback_altitude_gain_per_s2 * (REFS.altitude_m - z)
        - nav_s.fallback_vertical_velocity_gain_per_s * vz;
    assert!(
        close(c.thrust_mps2, thrust),
        "thrust {} want {thrust}",
        c.thrust_mps2
    );
    assert!(c.yaw_rate_rps.is_finite());
    assert!(
        nav.plan().chunks_exact(3).all(|u| u == [0.0, 0.0, g]),
        "after a fallback the next solve starts from hover"
    );

    // Fast and high: clamped to the box. Unknown altitude: no altitude term.
    let input = StepInput {
        ages: Default::default(),
        estimate: Some([f64::NAN, 5.0, -5.0, 0.0, 0.0, 0.0]),
        yaw_rate_rps: f64::NAN,
        ..input
    };
    let c = nav.step(&input, 0.05).command;
    assert_eq!(c.pitch_rad, s.ocp.pitch_min_rad);
    assert_eq!(c.roll_rad, s.ocp.roll_min_rad);
    assert!(
        close(c.thrust_mps2, g),
        "no altitude term without an altitude: {}",
        c.thrust_mps2
    );
    assert!(
        c.yaw_rate_rps.is_finite(),
        "a NaN gyro: yaw command {}",
        c.yaw_rate_rps
    );
}

/// `b' = k_i (z_r - z)`: the exact first increments, the `|vz|` gate (strict), the limit, and
/// `k_i = 0` turning it off. The descent governor is off: the estimates here jump at rest,
/// which it would read as the floor moving (tested on its own below).
#[test]
fn altitude_shaping_integrates_only_near_steady_state_and_is_limited() {
    let mut s = settings();
    s.navigator.altitude_descent_rate_mps = 0.0;
    let nav_s = s.navigator.clone();
    let scan = walls([3.0, 5.0, 1.5, 1.5]);
    let mut nav = Navigator::new(&s).unwrap();
    step(&mut nav, Some(&scan), [0.9, 0.0, 0.0, 0.0, 0.0, 0.0], DT_S);
    let b1 = nav_s.altitude_integral_gain_per_s * (1.0 - 0.9) * DT_S;
    assert!(close(nav.altitude_bias_m(), b1), "b = {}", nav.altitude_bias_m());
    step(&mut nav, Some(&scan), [1.1, 0.0, 0.0, 0.0, 0.0, 0.0], DT_S);
    assert!(
        close(nav.altitude_bias_m(), 0.0),
        "above the reference b decreases: {}",
        nav.altitude_bias_m()
    );
    // climbing or descending at the gate speed: no integration
    let gate = nav_s.altitude_integral_max_vz_mps;
    step(&mut nav, Some(&scan), [0.5, 0.0, 0.0, gate, 0.0, 0.0], DT_S);
    step(&mut nav, Some(&scan), [0.5, 0.0, 0.0, -gate, 0.0, 0.0], DT_S);
    assert!(
        close(nav.altitude_bias_m(), 0.0),
        "integrated at |vz| = gate: {}",
        nav.altitude_bias_m()
    );
    // a NaN altitude does not poison b
    step(&mut nav, Some(&scan), [f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], DT_S);
    assert!(close(nav.altitude_bias_m(), 0.0));
    // far below for long: b saturates at the limit
    for _ in 0..200 {
        step(&mut nav, Some(&scan), [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], DT_S);
    }
    assert_eq!(nav.altitude_bias_m(), nav_s.altitude_integral_limit_m);
    for _ in 0..400 {
        step(&mut nav, Some(&scan), [3.0, 0.0, 0.0, 0.0, 0.0, 0.0], DT_S);
    }
    assert_eq!(nav.altitude_bias_m(), -nav_s.altitude_integral_limit_m);

    let mut off = settings();
    off.navigator.altitude_integral_gain_per_s = 0.0;
    let mut nav = Navigator::new(&off).unwrap();
    step(&mut nav, Some(&scan), [0.5, 0.0, 0.0, 0.0, 0.0, 0.0], DT_S);
    assert_eq!(nav.altitude_bias_m(), 0.0);
}

/// The read-only accessors return the navigator's own state: the validated settings as given,
/// the plan of `N` inputs, the estimator it runs.
#[test]
fn accessors_return_the_navigators_own_state() {
    let mut s = settings();
    s.navigator.safety_distance_m = 0.75;
    s.navigator.unknown_hold_s = 0.3;
    let nav = Navigator::new(&s).unwrap();
    assert_eq!(nav.settings(), &s);
    assert_eq!(nav.plan().len(), s.ocp.n_decision());
    assert_eq!(nav.altitude_bias_m(), 0.0);
    let mut bad = settings();
    bad.navigator.safety_distance_m = -1.0;
    let err = Navigator::new(&bad)
        .err()
        .expect("a negative d_s is rejected")
        .to_string();
    assert!(err.contains("navigator.safety_distance_m"), "{err}");
}

/// The shaped reference `z_r + b` is what the OCP gets: one step with `b` saturated at the
/// limit (`k_i (z_r - z) dt` = 0.2 * 0.5 * 10 s = 1 m) commands exactly what a navigator
/// without shaping commands for the reference `z_r + 1 m`, and not what it commands for `z_r`.
#[test]
fn the_ocp_flies_the_shaped_altitude_reference() {
    let scan = walls([3.0, 5.0, 1.5, 1.5]);
    let state = [0.5, 0.0, 0.0, 0.0, 0.0, 0.0];
    let command = |gain: f64, altitude_m: f64| {
        let mut s = settings();
        s.navigator.altitude_integral_gain_per_s = gain;
        let mut nav = Navigator::new(&s).unwrap();
        let out = nav.step(&input(Some(&scan), state, altitude_m), 10.0);
        assert_eq!(out.fallback, None);
        (nav.altitude_bias_m(), out.command)
    };
    let (b, shaped) = command(0.2, 1.0);
    assert_eq!(b, 1.0, "b saturates at altitude_integral_limit_m");
    let (_, plain_2m) = command(0.0, 2.0);
    let (_, plain_1m) = command(0.0, 1.0);
    assert_eq!(shaped, plain_2m, "the OCP must get z_r + b = 2 m");
    assert!(
        shaped.thrust_mps2 > plain_1m.thrust_mps2 + 0.1,
        "z_r + b climbs harder than z_r: {} vs {}",
        shaped.thrust_mps2,
        plain_1m.thrust_mps2
    );
}

/// The descent governor (`navigator.altitude_descent_rate_mps`): the floor drops 1.25 m
/// between two steps (the altitude 1.5 -> 2.75 m at rest); the OCP then gets `z_r + o` with
/// `o = 1.25 - rate dt` less the 5 cm deadband, exactly what a navigator without the governor
/// commands for that reference after the same first step, and it sinks more gently than
/// toward `z_r`; a vehicle at rest on a level floor gets no offset.
#[test]
fn the_descent_governor_follows_a_dropped_floor_down_at_its_rate() {
    let scan = walls([3.0, 5.0, 1.5, 1.5]);
    let fly = |rate_mps: f64, second_ref_m: f64| {
        let mut s = settings();
        s.navigator.altitude_integral_gain_per_s = 0.0;
        s.navigator.altitude_descent_rate_mps = rate_mps;
        let mut nav = Navigator::new(&s).unwrap();
        let mut outs = Vec::new();
        for (z_m, altitude_m) in [(1.5, 1.5), (2.75, second_ref_m)] {
            let out = nav.step(
                &input(Some(&scan), [z_m, 0.0, 0.0, 0.0, 0.0, 0.0], altitude_m),
                DT_S,
            );
            assert_eq!(out.fallback, None);
            outs.push((out.command, nav.descent_offset_m()));
        }
        outs
    };
    let governed = fly(0.5, 1.5);
    assert_eq!(governed[0].1, 0.0, "level floor at rest: no offset");
    let offset_m = governed[1].1;
    assert!(
        (offset_m - (1.25 - 0.5 * DT_S - 0.05)).abs() < 1e-12,
        "offset {offset_m}"
    );
    let plain = fly(0.0, 1.5 + offset_m);
    assert_eq!(plain[1].1, 0.0, "rate 0: off");
    assert_eq!(governed[0].0, plain[0].0);
    assert_eq!(governed[1].0, plain[1].0, "the OCP must get z_r + o");
    // the altitude integrator works on the governed reference: after the drop, at rest, it
    // integrates k_i (z_r + o - z) dt, not k_i (z_r - z) dt
    let mut s = settings();
    let k_i = s.navigator.altitude_integral_gain_per_s;
    s.navigator.altitude_descent_rate_mps = 0.5;
    let mut nav = Navigator::new(&s).unwrap();
    for z_m in [1.5, 2.75] {
        nav.step(&input(Some(&scan), [z_m, 0.0, 0.0, 0.0, 0.0, 0.0], 1.5), DT_S);
    }
    let b = k_i * (1.5 + nav.descent_offset_m() - 2.75) * DT_S;
    assert!(
        close(nav.altitude_bias_m(), b),
        "b = {}, want {b}",
        nav.altitude_bias_m()
    );
    let ungoverned = fly(0.0, 1.5);
    assert!(
        governed[1].0.thrust_mps2 > ungoverned[1].0.thrust_mps2 + 0.1,
        "toward z_r + o the vehicle sinks more gently than toward z_r: {} vs {}",
        governed[1].0.thrust_mps2,
        ungoverned[1].0.thrust_mps2
    );
}
