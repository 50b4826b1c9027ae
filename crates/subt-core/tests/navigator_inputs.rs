//! Issue 11's input rules in the navigator, `paper-axes` mode set explicitly: late inputs are
//! predicted to now (`StepInput::ages`), a range spike is no reading while a thin obstacle
//! seen twice is kept (`perception.spike_filter`), and a sector whose near wall stops
//! returning (a wet wall) is held, not read as free (`navigator.vanished_hold_s`).

use subt_core::model::obstacle::{X_PLUS, Y_PLUS};
use subt_core::navigator::{InputAges, Navigator, References, StepInput, StepOutput};
use subt_core::perception::{LaserScan, PerceptionMode, RangeReading};
use subt_core::testing::{box_scan, scan360};
use subt_core::Settings;

fn settings() -> Settings {
    let mut s = Settings::default();
    s.perception.mode = PerceptionMode::PaperAxes;
    s
}

fn step(nav: &mut Navigator, scan: &LaserScan, vx_mps: f64, ages: InputAges) -> StepOutput {
    step_with_roof(nav, scan, vx_mps, ages, 2.0)
}

/// [`step`] with the upward range reading `up_m`.
fn step_with_roof(
    nav: &mut Navigator,
    scan: &LaserScan,
    vx_mps: f64,
    ages: InputAges,
    up_m: f64,
) -> StepOutput {
    let input = StepInput {
        scan: Some(scan),
        cloud: None,
        range_up: Some(RangeReading {
            range_m: up_m,
            range_min_m: 0.1,
            range_max_m: 10.0,
        }),
        yaw_rate_rps: 0.0,
        estimate: Some([1.0, vx_mps, 0.0, 0.0, 0.0, 0.0]),
        references: References {
            altitude_m: 1.0,
            vx_mps: 0.0,
            vy_mps: 0.0,
            direction_hint_rad: None,
        },
        ages,
    };
    nav.step(&input, 0.05)
}

/// A step between scans.
fn step_without_scan(nav: &mut Navigator) -> StepOutput {
    let input = StepInput {
        scan: None,
        cloud: None,
        range_up: None,
        yaw_rate_rps: 0.0,
        estimate: Some([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        references: References {
            altitude_m: 1.0,
            vx_mps: 0.0,
            vy_mps: 0.0,
            direction_hint_rad: None,
        },
        ages: InputAges::default(),
    };
    nav.step(&input, 0.05)
}

/// A corridor: 6 m ahead, 8 behind, the left wall at 1.2 m, the right at 1.5 m.
fn corridor() -> LaserScan {
    let mut scan = scan360();
    box_scan([6.0, 8.0, 1.2, 1.5], &mut scan);
    scan
}

#[test]
fn a_late_scan_is_moved_by_the_velocity_over_its_age() {
    let scan = corridor();
    let mut nav = Navigator::new(&settings()).unwrap();
    let now = step(&mut nav, &scan, 1.0, InputAges::default());
    assert!((now.distances_m[X_PLUS] - 6.0).abs() < 1e-6);
    let late = InputAges {
        scan_s: 0.2,
        ..InputAges::default()
    };
    let out = step(&mut nav, &scan, 1.0, late);
    assert!(
        (out.distances_m[X_PLUS] - 5.8).abs() < 1e-6,
        "{:?}",
        out.distances_m
    );
    assert_eq!(
        out.measured_m[X_PLUS], now.measured_m[X_PLUS],
        "the log keeps what was measured"
    );
    // older than navigator.max_compensated_age_s: compensated over that age only
    let old = InputAges {
        scan_s: 2.0,
        ..InputAges::default()
    };
    let out = step(&mut nav, &scan, 1.0, old);
    assert!(
        (out.distances_m[X_PLUS] - 5.7).abs() < 1e-6,
        "{:?}",
        out.distances_m
    );
    assert_eq!(nav.compensated_age_max_s(), 0.3);
    assert_eq!(nav.compensated_steps(), 2, "the late and the old scan's steps");
    // switched off: used as if measured now
    let mut s = settings();
    s.navigator.max_compensated_age_s = 0.0;
    let mut nav = Navigator::new(&s).unwrap();
    let out = step(&mut nav, &scan, 1.0, late);
    assert!((out.distances_m[X_PLUS] - 6.0).abs() < 1e-6);
    assert_eq!(nav.compensated_steps(), 0);
}

#[test]
fn a_spike_is_no_reading_and_a_thin_obstacle_seen_twice_is_kept() {
    let mut nav = Navigator::new(&settings()).unwrap();
    assert!(nav.settings().perception.spike_filter, "the default");
    let clean = corridor();
    step(&mut nav, &clean, 0.0, InputAges::default());
    // one beam at +90 deg (index 270) reads 0.3 m: a phantom obstacle beside the vehicle
    let mut spiked = corridor();
    spiked.ranges[270] = 0.3;
    let out = step(&mut nav, &spiked, 0.0, InputAges::default());
    assert!(
        (out.distances_m[Y_PLUS] - 1.2).abs() < 1e-6,
        "{:?}",
        out.distances_m
    );
    assert_eq!(nav.scan_spikes_rejected(), 1);
    // a thin pole at 0.6 m on the left, in two consecutive scans: rejected once, then kept
    let mut pole = corridor();
    pole.ranges[275] = 0.6;
    step(&mut nav, &pole, 0.0, InputAges::default());
    let out = step(&mut nav, &pole, 0.0, InputAges::default());
    assert_eq!(
        nav.scan_spikes_rejected(),
        2,
        "the spike, and the pole's first scan"
    );
    let expected = 0.6 * 5f64.to_radians().cos();
    assert!(
        (out.distances_m[Y_PLUS] - expected).abs() < 1e-6,
        "{:?}",
        out.distances_m
    );
    // without the filter the spike is an obstacle at once
    let mut s = settings();
    s.perception.spike_filter = false;
    let mut nav = Navigator::new(&s).unwrap();
    step(&mut nav, &clean, 0.0, InputAges::default());
    let out = step(&mut nav, &spiked, 0.0, InputAges::default());
    assert!(
        (out.distances_m[Y_PLUS] - 0.3).abs() < 1e-6,
        "{:?}",
        out.distances_m
    );
}

#[test]
fn an_upward_range_spike_is_no_reading_and_each_is_counted() {
    let mut nav = Navigator::new(&settings()).unwrap();
    let scan = corridor();
    let roof = |nav: &mut Navigator, up_m| step_with_roof(nav, &scan, 0.0, InputAges::default(), up_m);
    roof(&mut nav, 2.0);
    // two lone readings of 0.3 m (a bird, a drip): neither reaches the roof's distance
    for _ in 0..2 {
        let out = roof(&mut nav, 0.3);
        assert!((out.distances_m[4] - 2.0).abs() < 1e-6, "{:?}", out.distances_m);
        roof(&mut nav, 2.0);
    }
    assert_eq!(nav.range_spikes_rejected(), 2, "two spikes");
    assert_eq!(nav.scan_spikes_rejected(), 0, "the scans were clean");
}

/// Hovering with a plant whose thrust is 0.85 times the command (a heavy vehicle): the
/// accelerometer reads `0.85 T_sent`, the estimate converges to 0.85, and the thrust sent is
/// the OCP's divided by `1 + dead(k_hat - 1)`, inside the OCP's thrust box.
#[test]
fn a_weak_thrust_is_learnt_and_the_ocp_thrust_is_sent_divided() {
    let s = settings();
    let mut nav = Navigator::new(&s).unwrap();
    let scan = corridor();
    let k_true = 0.85;
    let mut sent_mps2 = 9.8;
    let mut out = step(&mut nav, &scan, 0.0, InputAges::default());
    for _ in 0..200 {
        for _ in 0..4 {
            let _ = nav.on_imu([0.0; 3], [0.0, 0.0, k_true * sent_mps2], 0.0125);
        }
        out = step(&mut nav, &scan, 0.0, InputAges::default());
        sent_mps2 = out.command.thrust_mps2;
    }
    let k_hat = nav.thrust_scale_estimate();
    assert!((k_hat - k_true).abs() < 0.01, "k_hat {k_hat}");
    let nav_s = &s.navigator;
    let divisor = 1.0 + (k_hat - 1.0 + nav_s.thrust_scale_deadband).max(-nav_s.thrust_scale_max_error);
    let ocp_mps2 = nav.plan()[2];
    let want = (ocp_mps2 / divisor).clamp(s.ocp.thrust_min_mps2, s.ocp.thrust_max_mps2);
    assert!(
        divisor < 0.9 && want > ocp_mps2 + 0.5,
        "the correction is not a no-op here"
    );
    assert!(
        (out.command.thrust_mps2 - want).abs() < 1e-9,
        "sent {} want {want} (OCP {ocp_mps2}, divisor {divisor})",
        out.command.thrust_mps2
    );
}

/// The left wall returning nothing over 40 deg either side of +y: 2 m of wall, wider than
/// the dropout guard's `dropout_max_gap_m` (1.5 m), so perception reads the sector free.
fn wet_left(scan: &mut LaserScan) {
    for r in &mut scan.ranges[230..=310] {
        *r = f64::INFINITY;
    }
}

#[test]
fn a_wall_that_stops_returning_is_held_not_free() {
    for hold in [true, false] {
        let mut s = settings();
        s.navigator.vanished_hold_s = if hold { 5.0 } else { 0.0 };
        let mut nav = Navigator::new(&s).unwrap();
        let clean = corridor();
        for _ in 0..5 {
            step(&mut nav, &clean, 0.0, InputAges::default());
        }
        let mut wet = corridor();
        wet_left(&mut wet);
        let out = step(&mut nav, &wet, 0.0, InputAges::default());
        assert!(
            out.measured_m[Y_PLUS].is_some_and(|d| d > 5.0),
            "perception reads it free"
        );
        if hold {
            assert!(
                (out.distances_m[Y_PLUS] - 1.2).abs() < 1e-6,
                "{:?}",
                out.distances_m
            );
            assert_eq!(nav.vanished_sector_steps(), 1);
            // held past unknown_hold_s (1 s) for vanished_hold_s (5 s = 100 steps), then free
            // a 10 Hz lidar at the 20 Hz control rate: every other step has no scan
            for _ in 0..15 {
                step_without_scan(&mut nav);
                step(&mut nav, &wet, 0.0, InputAges::default());
            }
            let out = step(&mut nav, &wet, 0.0, InputAges::default());
            assert!(
                (out.distances_m[Y_PLUS] - 1.2).abs() < 1e-6,
                "{:?}",
                out.distances_m
            );
            for _ in 0..72 {
                step(&mut nav, &wet, 0.0, InputAges::default());
            }
            let out = step(&mut nav, &wet, 0.0, InputAges::default());
            assert!(out.distances_m[Y_PLUS] > 5.0, "{:?}", out.distances_m);
        } else {
            assert!(out.distances_m[Y_PLUS] > 5.0, "{:?}", out.distances_m);
            assert_eq!(nav.vanished_sector_steps(), 0);
        }
    }
}

/// Only a *near* wall that stops returning is held: a far one (beyond `near_m` =
/// `dropout_guard_range_fraction * range_max`, 7.5 m here) that goes dark reads free, and a
/// near wall replaced by a far wall that does return reads that far wall: neither is a
/// vanished sector, even with the hold on.
#[test]
fn a_far_wall_going_dark_and_a_wall_moving_away_are_not_vanished() {
    let mut s = settings();
    s.navigator.vanished_hold_s = 5.0;
    let scan_with_left = |left_m: f64| {
        let mut scan = scan360();
        box_scan([6.0, 8.0, left_m, 1.5], &mut scan);
        scan
    };
    // a far left wall, then dark
    let mut nav = Navigator::new(&s).unwrap();
    let far = scan_with_left(8.0);
    for _ in 0..5 {
        step(&mut nav, &far, 0.0, InputAges::default());
    }
    let mut dark = far.clone();
    wet_left(&mut dark);
    let out = step(&mut nav, &dark, 0.0, InputAges::default());
    assert!(out.distances_m[Y_PLUS] > 8.5, "{:?}", out.distances_m);
    assert_eq!(nav.vanished_sector_steps(), 0);
    // a near left wall, then a far one that returns
    let mut nav = Navigator::new(&s).unwrap();
    let near = scan_with_left(1.2);
    for _ in 0..5 {
        step(&mut nav, &near, 0.0, InputAges::default());
    }
    let out = step(&mut nav, &scan_with_left(9.0), 0.0, InputAges::default());
    assert!(
        (out.distances_m[Y_PLUS] - 9.0).abs() < 1e-6,
        "{:?}",
        out.distances_m
    );
    assert_eq!(nav.vanished_sector_steps(), 0);
}

/// The vanished hold is for the horizontal sectors: a roof that stops returning (the upward
/// range reads nothing, twice) is free up to the range's limit, as without the hold.
#[test]
fn the_roof_going_dark_is_not_a_vanished_sector() {
    use subt_core::model::obstacle::Z_PLUS;
    let mut s = settings();
    s.navigator.vanished_hold_s = 5.0;
    let mut nav = Navigator::new(&s).unwrap();
    let scan = corridor();
    let with_up =
        |nav: &mut Navigator, up_m: f64| step_with_roof(nav, &scan, 0.0, InputAges::default(), up_m);
    for _ in 0..5 {
        with_up(&mut nav, 1.0);
    }
    // the first no-return is a jump the range's spike gate holds for a reading; the
    // second confirms it
    with_up(&mut nav, f64::INFINITY);
    let out = with_up(&mut nav, f64::INFINITY);
    assert!(out.distances_m[Z_PLUS] > 9.0, "{:?}", out.distances_m);
    assert_eq!(nav.vanished_sector_steps(), 0);
}
