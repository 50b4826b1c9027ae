//! `Onboard::guarded_step`, the step of a host with its own mission (the simulator's
//! in-process navigator, `crates/subt-sim/src/runner/controller.rs`): without stale data it is
//! `Navigator::step` with the same input; a stale scan zeroes the velocity references, a stale
//! state sensor holds a level hover without the NMPC; nothing brakes while not flying.

use subt_core::navigator::{Navigator, References, StepInput};
use subt_core::perception::{LaserScan, RangeReading};
use subt_core::Settings;
use subt_onboard::{
    Flow, Imu, MissionOutput, Notice, Onboard, OnboardSettings, ScanHeader, Sensor, VelocitySource,
};

const TS_S: f64 = 0.05;

fn scan() -> LaserScan {
    let n = 360;
    let inc = std::f64::consts::TAU / n as f64;
    let ranges = (0..n)
        .map(|i| {
            let a = -std::f64::consts::PI + i as f64 * inc;
            let (s, c) = a.sin_cos();
            // a 4 m wide corridor, open ahead
            if s.abs() > 1e-9 {
                (2.0 / s.abs()).min(if c > 0.0 { 8.0 / c } else { 1e9 })
            } else {
                8.0
            }
            .min(14.0)
        })
        .collect();
    LaserScan {
        angle_min_rad: -std::f64::consts::PI,
        angle_increment_rad: inc,
        range_min_m: 0.1,
        range_max_m: 15.0,
        ranges,
    }
}

fn header(s: &LaserScan) -> ScanHeader {
    ScanHeader {
        angle_min_rad: s.angle_min_rad,
        angle_increment_rad: s.angle_increment_rad,
        range_min_m: s.range_min_m,
        range_max_m: s.range_max_m,
    }
}

const IMU: Imu = Imu {
    gyro_rps: [0.0, 0.0, 0.01],
    accel_mps2: [0.0, 0.0, 9.81],
};
const DOWN: RangeReading = RangeReading {
    range_m: 1.0,
    range_min_m: 0.1,
    range_max_m: 12.0,
};
const CRUISE: MissionOutput = MissionOutput {
    references: References {
        altitude_m: 1.0,
        vx_mps: 0.5,
        vy_mps: 0.0,
        direction_hint_rad: None,
    },
    yaw_rate_override_rps: None,
};

/// The defaults without the solver's wall-clock budget: the comparisons are bit for bit, and
/// on a loaded machine a budgeted solve may end `out_of_time` in one navigator and not the other.
fn settings() -> Settings {
    let mut s = Settings::default();
    s.solver = s.solver.without_time_budget();
    s
}

fn onboard() -> Onboard {
    let s = OnboardSettings {
        velocity_source: VelocitySource::Ekf,
        ..OnboardSettings::default()
    };
    let mut o = Onboard::new(&settings(), &s).unwrap();
    o.set_attitude_required(false);
    o
}

/// Feeds the sensors of one period ending at `t_s` (the scan only if `with_scan`) to the
/// core and, identically, to a bare navigator.
fn feed(o: &mut Onboard, nav: &mut Navigator, t_s: f64, with_scan: bool, scan: &LaserScan) {
    for k in 1..=10 {
        let t = t_s - TS_S + k as f64 * TS_S / 10.0;
        let dt = o.sensors().imu.as_ref().map(|last| t - last.t_s);
        o.on_imu(IMU, t).unwrap();
        if let Some(dt) = dt {
            let _ = nav.on_imu(IMU.gyro_rps, IMU.accel_mps2, dt);
        }
    }
    o.on_flow_with_std(Flow { v_body_mps: [0.0; 2] }, 0.02, t_s)
        .unwrap();
    let _ = nav.on_flow([0.0; 2], 0.02);
    o.on_range_down(DOWN, t_s).unwrap();
    let _ = nav.on_range_down(DOWN.range_m);
    o.on_range_up(DOWN, t_s).unwrap();
    if with_scan {
        o.on_scan(header(scan), scan.ranges.iter().copied(), t_s).unwrap();
    }
}

#[test]
fn fresh_data_is_a_plain_navigator_step_and_a_stale_scan_brakes() {
    let scan = scan();
    let mut o = onboard();
    let mut nav = Navigator::new(&settings()).unwrap();
    let mut t = 0.0;
    for k in 0..40 {
        t = k as f64 * TS_S;
        feed(&mut o, &mut nav, t, k % 2 == 0, &scan);
        let g = o.guarded_step(t, TS_S, 0.01, &CRUISE, true);
        let input = StepInput {
            ages: Default::default(),
            scan: (k % 2 == 0).then_some(&scan),
            cloud: None,
            range_up: Some(DOWN),
            yaw_rate_rps: 0.01,
            estimate: None,
            references: CRUISE.references,
        };
        let bare = nav.step(&input, TS_S);
        assert_eq!(g.brake, None);
        assert_eq!(g.output, bare, "step {k}");
    }
    // no scan for longer than the timeout: zero velocity references, the NMPC still flies
    let timeout = o.settings().scan_timeout_s;
    let last_scan_s = t - TS_S;
    let mut braked_at = None;
    for k in 40..60 {
        t = k as f64 * TS_S;
        feed(&mut o, &mut nav, t, false, &scan);
        let g = o.guarded_step(t, TS_S, 0.01, &CRUISE, true);
        if g.brake.is_some() && braked_at.is_none() {
            braked_at = Some(t);
            assert_eq!(g.brake, Some(Sensor::Scan));
            assert_eq!(g.notice, Some(Notice::Brake(Sensor::Scan)));
            assert!(g.output.report.is_some(), "the NMPC flies the brake");
        }
    }
    let braked_at = braked_at.expect("never braked");
    assert!(braked_at - last_scan_s > timeout && braked_at - last_scan_s <= timeout + TS_S + 1e-9);
    feed(&mut o, &mut nav, t + TS_S, true, &scan);
    let g = o.guarded_step(t + TS_S, TS_S, 0.01, &CRUISE, true);
    assert_eq!((g.brake, g.notice), (None, Some(Notice::Resume)));
    assert_eq!(o.counters().stale_events, 1);
}

#[test]
fn a_stale_imu_holds_a_level_hover_and_nothing_brakes_on_the_ground() {
    let scan = scan();
    let mut o = onboard();
    let mut nav = Navigator::new(&settings()).unwrap();
    feed(&mut o, &mut nav, 0.0, true, &scan);
    let g = o.guarded_step(0.0, TS_S, 0.0, &CRUISE, true);
    assert_eq!(g.brake, None, "attitude is not required");
    // a second without any sample
    let turn = MissionOutput {
        yaw_rate_override_rps: Some(0.5),
        ..CRUISE
    };
    let g = o.guarded_step(1.0, TS_S, 0.0, &turn, true);
    assert_eq!(g.brake, Some(Sensor::RangeDown));
    assert!(g.output.report.is_none(), "nothing went into the NMPC");
    let c = g.output.command;
    assert_eq!((c.roll_rad, c.pitch_rad), (0.0, 0.0));
    assert_eq!(c.yaw_rate_rps, 0.5, "the mission's override still applies");
    // not flying: no brake, the navigator steps
    let g = o.guarded_step(1.05, TS_S, 0.0, &CRUISE, false);
    assert_eq!((g.brake, g.notice), (None, None));
    assert!(g.output.command.thrust_mps2.is_finite());
}
