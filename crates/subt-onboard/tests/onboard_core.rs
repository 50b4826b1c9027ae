//! The onboard core without any link: hand-shake, yaw setpoint, thrust, stale brake and
//! resume, validity checks, counters (`crates/subt-onboard/src/core.rs`).

use std::f64::consts::PI;

use subt_core::perception::RangeReading;
use subt_core::Settings;
use subt_onboard::{
    Attitude, MissionEvent, MissionPhase, Notice, Onboard, OnboardSettings, OnboardStep, Rejection,
    ScanHeader, Sensor, Velocity,
};

const PERIOD_S: f64 = 0.05;

/// A 72-beam scan (CCW from -pi) of a corridor 3 m wide along body x, a wall `ahead_m` away.
fn corridor(ahead_m: f64) -> (ScanHeader, Vec<f64>) {
    let header = ScanHeader {
        angle_min_rad: -PI,
        angle_increment_rad: 5f64.to_radians(),
        range_min_m: 0.1,
        range_max_m: 12.0,
    };
    let ranges = (0..72)
        .map(|i| {
            let a = -PI + i as f64 * header.angle_increment_rad;
            let (s, c) = a.sin_cos();
            let side = if s.abs() > 1e-9 {
                1.5 / s.abs()
            } else {
                f64::INFINITY
            };
            let front = if c > 1e-9 { ahead_m / c } else { f64::INFINITY };
            let r = side.min(front);
            if r >= 12.0 {
                f64::INFINITY
            } else {
                r
            }
        })
        .collect();
    (header, ranges)
}

struct Rig {
    core: Onboard,
    t_s: f64,
    yaw_rad: f64,
    vx_mps: f64,
    z_m: f64,
}

impl Rig {
    fn new() -> Self {
        Rig {
            core: Onboard::new(&Settings::default(), &OnboardSettings::default()).unwrap(),
            t_s: 0.0,
            yaw_rad: 0.3,
            vx_mps: 0.0,
            z_m: 1.0,
        }
    }

    fn feed(&mut self, scan: bool) {
        let t = self.t_s;
        let c = &mut self.core;
        c.on_attitude(
            Attitude {
                roll_rad: 0.0,
                pitch_rad: 0.0,
                yaw_rad: self.yaw_rad,
                rates_rps: [0.0; 3],
            },
            t,
        )
        .unwrap();
        c.on_velocity(
            Velocity {
                v_mps: [self.vx_mps, 0.0, 0.0],
            },
            t,
        )
        .unwrap();
        c.on_range_down(
            RangeReading {
                range_m: self.z_m,
                range_min_m: 0.05,
                range_max_m: 12.0,
            },
            t,
        )
        .unwrap();
        if scan {
            let (h, r) = corridor(8.0);
            c.on_scan(h, r.into_iter(), t).unwrap();
        }
    }

    fn step(&mut self, scan: bool) -> OnboardStep {
        self.feed(scan);
        let out = self.core.step(self.t_s);
        self.t_s += PERIOD_S;
        out
    }

    fn cruise(&mut self) {
        self.core.event(MissionEvent::Engaged(true));
        for _ in 0..3 {
            self.step(true);
        }
        assert_eq!(self.core.phase(), MissionPhase::Cruise);
    }
}

fn finite(o: &OnboardStep) -> bool {
    let t = &o.target;
    [t.roll_rad, t.pitch_rad, t.yaw_rad, t.yaw_rate_rps, t.thrust]
        .iter()
        .all(|v| v.is_finite())
}

#[test]
fn idle_streams_neutral_hover_until_engaged() {
    let mut rig = Rig::new();
    for _ in 0..40 {
        let o = rig.step(true);
        assert_eq!(o.target.roll_rad, 0.0);
        assert_eq!(o.target.pitch_rad, 0.0);
        assert_eq!(o.target.thrust, 0.5, "hover throttle");
        assert_eq!(o.target.yaw_rad, 0.3, "holds the current yaw");
        assert_eq!(o.row.mission_phase, "idle");
    }
    assert_eq!(
        rig.core.event(MissionEvent::Engaged(true)),
        Some(MissionPhase::Takeoff)
    );
    rig.z_m = 0.1;
    let o = rig.step(true);
    assert!(o.target.thrust > 0.5, "take-off climbs: {}", o.target.thrust);
    assert_eq!(
        o.notices[0],
        Some(Notice::Phase(MissionPhase::Takeoff)),
        "the step reports the phase change"
    );
}

#[test]
fn yaw_setpoint_is_the_integral_of_the_yaw_rate_and_thrust_is_normalized() {
    let mut rig = Rig::new();
    rig.cruise();
    // an asymmetric scan makes the heading correction turn
    let mut yaw = rig.step(true).target.yaw_rad;
    let mut turned = 0.0;
    for _ in 0..40 {
        rig.feed(false);
        let (h, mut r) = corridor(8.0);
        for v in r.iter_mut().take(30) {
            *v = v.min(0.8);
        }
        rig.core.on_scan(h, r.into_iter(), rig.t_s).unwrap();
        let o = rig.core.step(rig.t_s);
        rig.t_s += PERIOD_S;
        let expected = yaw + o.target.yaw_rate_rps * PERIOD_S;
        assert!(
            (o.target.yaw_rad - expected).abs() < 1e-12,
            "{} vs {}",
            o.target.yaw_rad,
            expected
        );
        turned += o.target.yaw_rate_rps * PERIOD_S;
        yaw = o.target.yaw_rad;
        let g = Settings::default().model.gravity_mps2;
        let thrust = (o.row.command.thrust_mps2 / g * 0.5).clamp(0.0, 1.0);
        assert!((o.target.thrust - thrust).abs() < 1e-12);
        assert!(finite(&o));
    }
    assert!(turned.abs() > 0.01, "no turn: {turned}");
}

#[test]
fn a_stale_scan_brakes_within_one_period_and_resumes() {
    let mut rig = Rig::new();
    rig.cruise();
    rig.vx_mps = 0.5;
    for _ in 0..10 {
        let o = rig.step(true);
        assert_eq!(o.brake, None);
    }
    let last_scan_s = rig.t_s - PERIOD_S;
    let timeout = OnboardSettings::default().scan_timeout_s;
    let mut braked_at = None;
    for _ in 0..30 {
        let t = rig.t_s;
        let o = rig.step(false);
        if let Some(s) = o.brake {
            assert_eq!(s, Sensor::Scan);
            if braked_at.is_none() {
                braked_at = Some(t);
                assert_eq!(o.notices[1], Some(Notice::Brake(Sensor::Scan)));
                // nose up in the model's sign (positive = accelerate forward)
                assert!(
                    o.target.pitch_rad < -0.01,
                    "no brake: pitch {}",
                    o.target.pitch_rad
                );
                assert_eq!(o.row.fallback, "stale_scan");
            }
        }
    }
    let braked_at = braked_at.expect("never braked");
    assert!(braked_at - last_scan_s > timeout && braked_at - last_scan_s <= timeout + PERIOD_S + 1e-9);
    let o = rig.step(true);
    assert_eq!(o.brake, None);
    assert_eq!(o.notices[1], Some(Notice::Resume));
    assert_eq!(rig.core.counters().stale_events, 1);
}

#[test]
fn a_stale_attitude_holds_a_level_hover_without_the_nmpc() {
    let mut rig = Rig::new();
    rig.cruise();
    let t = rig.t_s + 1.0; // nothing fed for a second
    let o = rig.core.step(t);
    assert_eq!(o.brake, Some(Sensor::Attitude));
    assert_eq!(
        (o.target.roll_rad, o.target.pitch_rad, o.target.thrust),
        (0.0, 0.0, 0.5)
    );
    assert_eq!(o.row.fallback, "stale_attitude");
    assert_eq!(o.row.solver_status, "none");
    assert_eq!(
        rig.core.counters().overruns,
        1,
        "a 1 s gap between steps is an overrun"
    );
}

#[test]
fn malformed_samples_are_rejected_and_counted() {
    let mut rig = Rig::new();
    rig.cruise();
    let c = &mut rig.core;
    let bad = Attitude {
        roll_rad: f64::NAN,
        pitch_rad: 0.0,
        yaw_rad: 0.0,
        rates_rps: [0.0; 3],
    };
    assert_eq!(c.on_attitude(bad, 0.2), Err(Rejection::NonFinite));
    let tilted = Attitude { roll_rad: 2.0, ..bad };
    assert_eq!(c.on_attitude(tilted, 0.2), Err(Rejection::OutOfRange));
    let zero = RangeReading {
        range_m: 0.0,
        range_min_m: 0.05,
        range_max_m: 12.0,
    };
    assert_eq!(c.on_range_down(zero, 0.2), Err(Rejection::OutOfRange));
    let (h, r) = corridor(8.0);
    assert_eq!(
        c.on_scan(h, r[..3].iter().copied(), 0.2),
        Err(Rejection::ShortScan)
    );
    let unknown = vec![f64::NAN; 72];
    assert_eq!(c.on_scan(h, unknown.into_iter(), 0.2), Err(Rejection::ShortScan));
    assert_eq!(
        c.on_velocity(
            Velocity {
                v_mps: [f64::INFINITY, 0.0, 0.0]
            },
            0.2
        ),
        Err(Rejection::NonFinite)
    );
    let s = c.sensors();
    assert_eq!(s.rejected(Sensor::Attitude), 2);
    assert_eq!(s.rejected(Sensor::RangeDown), 1);
    assert_eq!(s.rejected(Sensor::Scan), 2);
    assert_eq!(s.rejected(Sensor::Velocity), 1);
    // the last good samples stay: yaw 0.3, a full scan
    assert_eq!(s.attitude.as_ref().unwrap().value.yaw_rad, 0.3);
    assert_eq!(s.scan.as_ref().unwrap().value.ranges.len(), 72);
    let o = rig.step(true);
    assert!(finite(&o));
    assert_eq!(o.brake, None);
}

#[test]
fn a_stale_velocity_hover_still_holds_the_altitude() {
    // only the velocity goes stale (the flow over a dark floor, or the autopilot's): the
    // downward range is fresh, so the level hover's thrust pulls toward z_r instead of
    // flying the nominal hover throttle (which, with a thrust mismatch, climbs)
    for (z_m, above) in [(0.3, false), (3.0, true)] {
        let mut rig = Rig::new();
        rig.cruise();
        let mut last = None;
        for _ in 0..40 {
            let t = rig.t_s;
            rig.core
                .on_attitude(
                    Attitude {
                        roll_rad: 0.0,
                        pitch_rad: 0.0,
                        yaw_rad: rig.yaw_rad,
                        rates_rps: [0.0; 3],
                    },
                    t,
                )
                .unwrap();
            rig.core
                .on_range_down(
                    RangeReading {
                        range_m: z_m,
                        range_min_m: 0.05,
                        range_max_m: 12.0,
                    },
                    t,
                )
                .unwrap();
            last = Some(rig.core.step(t));
            rig.t_s += PERIOD_S;
        }
        let o = last.unwrap();
        assert_eq!(o.brake, Some(Sensor::Velocity), "z {z_m}");
        assert_eq!((o.target.roll_rad, o.target.pitch_rad), (0.0, 0.0));
        assert!(finite(&o));
        if above {
            assert!(
                o.target.thrust < 0.5,
                "z {z_m} m above z_r: thrust {}",
                o.target.thrust
            );
        } else {
            assert!(
                o.target.thrust > 0.5,
                "z {z_m} m below z_r: thrust {}",
                o.target.thrust
            );
        }
    }
}
