//! The loop under bad input: arbitrary sequences of sensor samples (NaN, inf, huge,
//! negative, zero ranges, short and malformed scans, out-of-order and NaN stamps) and
//! mission events into `subt_onboard::Onboard`, with steps in between: no panic, every
//! setpoint finite, every command inside the OCP's input box; in both velocity sources and
//! both perception modes. Rejected samples are counted, never used. `PROPTEST_CASES` raises
//! the case count.

use std::sync::atomic::{AtomicUsize, Ordering};

use proptest::prelude::*;
use subt_core::perception::{PerceptionMode, RangeReading};
use subt_core::solver::SolverBackend;
use subt_core::Settings;
use subt_onboard::{
    Attitude, Flow, Imu, MissionEvent, Onboard, OnboardSettings, ScanHeader, Sensor, Velocity, VelocitySource,
};

mod prop_support;

/// Steps that ran the NMPC, of all steps (printed with `--nocapture`: the stream must reach it).
static NMPC_STEPS: AtomicUsize = AtomicUsize::new(0);
static ALL_STEPS: AtomicUsize = AtomicUsize::new(0);
use prop_support::{check_step, config, stamps, wild};

#[derive(Debug, Clone)]
enum Sample {
    Attitude(Attitude),
    Velocity(Velocity),
    RangeDown(RangeReading),
    RangeUp(RangeReading),
    Imu(Imu),
    Flow(Flow, f64),
    Scan(ScanHeader, Vec<f64>),
    Event(MissionEvent),
    /// Plausible attitude, velocity, downward range, IMU and flow at once (a healthy state,
    /// so that the hostile samples between meet a running NMPC).
    Healthy(f64),
    Step,
}

/// Each sample is plausible most of the time (so that the NMPC runs) and hostile otherwise:
/// `f(true)` draws every field from [`wild`], `f(false)` from the plausible range only.
fn either<S: Strategy>(f: impl Fn(bool) -> S) -> impl Strategy<Value = S::Value> {
    prop_oneof![3 => f(false), 1 => f(true)]
}

fn num(hostile: bool, lo: f64, hi: f64) -> BoxedStrategy<f64> {
    if hostile {
        wild(lo, hi).boxed()
    } else {
        (lo..hi).boxed()
    }
}

fn reading(hostile: bool, center: f64) -> impl Strategy<Value = RangeReading> {
    (
        num(hostile, 0.3 * center, 2.0 * center),
        num(hostile, 0.0, 0.1),
        num(hostile, 4.0, 12.0),
    )
        .prop_map(|(range_m, range_min_m, range_max_m)| RangeReading {
            range_m,
            range_min_m,
            range_max_m,
        })
}

fn triple(hostile: bool, lo: f64, hi: f64) -> impl Strategy<Value = [f64; 3]> {
    [num(hostile, lo, hi), num(hostile, lo, hi), num(hostile, lo, hi)]
}

fn scan(hostile: bool) -> impl Strategy<Value = Sample> {
    let beams = prop_oneof![0usize..6, Just(72usize), Just(360usize), 6usize..800];
    let (min, inc) = if hostile {
        (-3.2, 0.005)
    } else {
        (-std::f64::consts::PI, 0.0174)
    };
    (
        num(hostile, min, min + 0.01),
        num(hostile, inc, inc + 0.0001),
        num(hostile, 0.0, 0.3),
        num(hostile, 12.0, 30.0),
        // readings may be anything in a real scan: NaN, inf, 0 and negative are classified
        beams.prop_flat_map(|n| prop::collection::vec(wild(0.5, 10.0), n)),
    )
        .prop_map(
            |(angle_min_rad, angle_increment_rad, range_min_m, range_max_m, ranges)| {
                Sample::Scan(
                    ScanHeader {
                        angle_min_rad,
                        angle_increment_rad,
                        range_min_m,
                        range_max_m,
                    },
                    ranges,
                )
            },
        )
}

fn event() -> impl Strategy<Value = MissionEvent> {
    prop_oneof![
        3 => Just(MissionEvent::Engaged(true)),
        1 => Just(MissionEvent::Engaged(false)),
        1 => Just(MissionEvent::Return),
        1 => Just(MissionEvent::Land),
        1 => Just(MissionEvent::Hold),
        1 => Just(MissionEvent::Cruise),
        1 => Just(MissionEvent::Stop),
        1 => any::<bool>().prop_map(MissionEvent::OnGround),
    ]
}

fn sample() -> impl Strategy<Value = Sample> {
    prop_oneof![
        3 => either(|h| (num(h, -0.3, 0.3), num(h, -0.3, 0.3), num(h, -3.2, 3.2), triple(h, -1.0, 1.0)).prop_map(
            |(roll_rad, pitch_rad, yaw_rad, rates_rps)| Sample::Attitude(Attitude { roll_rad, pitch_rad, yaw_rad, rates_rps })
        )),
        3 => either(|h| triple(h, -1.0, 1.0).prop_map(|v_mps| Sample::Velocity(Velocity { v_mps }))),
        3 => either(|h| reading(h, 1.0).prop_map(Sample::RangeDown)),
        1 => either(|h| reading(h, 1.5).prop_map(Sample::RangeUp)),
        3 => either(|h| (triple(h, -1.0, 1.0), triple(h, -1.0, 1.0)).prop_map(|(gyro_rps, mut accel_mps2)| {
            accel_mps2[2] += 9.81;
            Sample::Imu(Imu { gyro_rps, accel_mps2 })
        })),
        2 => either(|h| ([num(h, -1.0, 1.0), num(h, -1.0, 1.0)], num(h, 0.01, 0.3)).prop_map(|(v_body_mps, std)| Sample::Flow(Flow { v_body_mps }, std))),
        3 => either(scan),
        1 => event().prop_map(Sample::Event),
        3 => (-0.3f64..0.3).prop_map(Sample::Healthy),
        5 => Just(Sample::Step),
    ]
}

fn stream() -> impl Strategy<Value = (bool, bool, Vec<(Sample, f64)>)> {
    (
        any::<bool>(),
        any::<bool>(),
        prop::collection::vec(sample(), 1..120),
    )
        .prop_flat_map(|(ekf, planes, samples)| {
            let n = samples.len();
            (Just(ekf), Just(planes), Just(samples), stamps(n))
                .prop_map(|(e, p, s, t)| (e, p, s.into_iter().zip(t).collect()))
        })
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn every_command_is_finite_and_in_the_box((ekf, planes, stream) in stream()) {
        let mut s = Settings::default();
        s.solver.backend = SolverBackend::Sqp;
        if planes {
            s.perception.mode = PerceptionMode::Planes;
        }
        let mut o = OnboardSettings::default();
        if ekf {
            o.velocity_source = VelocitySource::Ekf;
        }
        let mut core = Onboard::new(&s, &o).unwrap();
        core.event(MissionEvent::Engaged(true));
        let mut rejected_scans = 0;
        for (sample, t) in stream {
            match sample {
                Sample::Attitude(a) => { let _ = core.on_attitude(a, t); }
                Sample::Velocity(v) => { let _ = core.on_velocity(v, t); }
                Sample::RangeDown(r) => { let _ = core.on_range_down(r, t); }
                Sample::RangeUp(r) => { let _ = core.on_range_up(r, t); }
                Sample::Imu(i) => { let _ = core.on_imu(i, t); }
                Sample::Flow(f, std) => { let _ = core.on_flow_with_std(f, std, t); }
                Sample::Scan(h, r) => {
                    if core.on_scan(h, r.into_iter(), t).is_err() {
                        rejected_scans += 1;
                    }
                }
                Sample::Event(e) => { core.event(e); }
                Sample::Healthy(x) => {
                    let a = Attitude { roll_rad: 0.1 * x, pitch_rad: -0.1 * x, yaw_rad: x, rates_rps: [0.0, 0.0, x] };
                    core.on_attitude(a, t).unwrap_or_else(|e| panic!("{e:?}"));
                    core.on_velocity(Velocity { v_mps: [0.5 + x, x, 0.0] }, t).unwrap();
                    core.on_range_down(RangeReading { range_m: 1.0 + x, range_min_m: 0.05, range_max_m: 12.0 }, t).unwrap();
                    core.on_imu(Imu { gyro_rps: [0.0, 0.0, x], accel_mps2: [0.0, 0.0, 9.81] }, t).unwrap();
                    core.on_flow(Flow { v_body_mps: [0.5 + x, x] }, t).unwrap();
                }
                Sample::Step => {
                    let out = core.step(t);
                    check_step(&out, &s, core.settings())?;
                    if out.row.solver_status != "none" {
                        NMPC_STEPS.fetch_add(1, Ordering::Relaxed);
                    }
                    ALL_STEPS.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
        let out = core.step(f64::NAN);
        check_step(&out, &s, core.settings())?;
        prop_assert_eq!(core.sensors().rejected(Sensor::Scan), rejected_scans);
        println!("NMPC ran in {} of {} steps so far", NMPC_STEPS.load(Ordering::Relaxed), ALL_STEPS.load(Ordering::Relaxed));
    }
}

/// Found by this property test: a step stamped `+inf` after a finite one made the gap
/// infinite and the yaw setpoint `0 * inf = NaN` (fixed in `Onboard::step`).
#[test]
fn a_step_at_infinity_keeps_the_yaw_setpoint_finite() {
    let s = Settings::default();
    let o = OnboardSettings::default();
    let mut core = Onboard::new(&s, &o).unwrap();
    core.event(MissionEvent::Engaged(true));
    for t in [0.0, f64::INFINITY, 0.05, f64::NEG_INFINITY, f64::MAX, -f64::MAX] {
        let out = core.step(t);
        assert!(out.target.yaw_rad.is_finite(), "t = {t}: {out:?}");
        check_step(&out, &s, &o).unwrap();
    }
}
