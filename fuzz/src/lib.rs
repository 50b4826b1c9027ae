//! What the fuzz targets share: hostile numbers from the fuzzer's bytes, the onboard loop
//! driven by a stream of sensor samples and steps, and the check every step must pass (a
//! finite command inside the OCP's input box). The property tests in
//! `crates/subt-onboard/tests/prop_loop.rs` check the same with proptest's strategies.

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use subt_core::perception::{LaserScan, PerceptionMode, RangeReading};
use subt_core::Settings;
use subt_onboard::{
    Attitude, Flow, Imu, MissionEvent, Onboard, OnboardSettings, OnboardStep, ScanHeader, Velocity,
    VelocitySource,
};

/// Most beams a generated scan has (real 2D lidars: 360..2000; `MAX_SCAN_BEAMS` is beyond).
pub const MAX_BEAMS: usize = 2500;

/// A number that is mostly plausible (`center +- spread`) and often hostile: NaN, +-inf,
/// huge, tiny, zero, negative, or any bit pattern.
pub fn wild(u: &mut Unstructured<'_>, center: f64, spread: f64) -> Result<f64> {
    Ok(match u.int_in_range(0u8..=15)? {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => f64::from_bits(u.arbitrary()?),
        4 => 0.0,
        5 => -center,
        6 => 1e300 * sign(u)?,
        7 => f64::MIN_POSITIVE * sign(u)?,
        _ => center + spread * (2.0 * unit(u)? - 1.0),
    })
}

fn sign(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(if u.arbitrary::<bool>()? { 1.0 } else { -1.0 })
}

/// Uniform in `[0, 1]` from 16 bits.
pub fn unit(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(f64::from(u.arbitrary::<u16>()?) / f64::from(u16::MAX))
}

/// An arbitrary scan: header fields and readings from [`wild`], 0..=`MAX_BEAMS` beams.
pub fn scan(u: &mut Unstructured<'_>) -> Result<LaserScan> {
    let n = match u.int_in_range(0u8..=3)? {
        0 => u.int_in_range(0..=8)?,
        1 => u.int_in_range(0..=MAX_BEAMS)?,
        _ => 360,
    };
    let header = scan_header(u, n)?;
    let mut ranges = Vec::with_capacity(n);
    let typical = u.int_in_range(1u8..=30)? as f64;
    for _ in 0..n {
        ranges.push(if u.is_empty() {
            typical
        } else {
            wild(u, typical, typical)?
        });
    }
    Ok(LaserScan {
        angle_min_rad: header.angle_min_rad,
        angle_increment_rad: header.angle_increment_rad,
        range_min_m: header.range_min_m,
        range_max_m: header.range_max_m,
        ranges,
    })
}

/// An arbitrary scan header for `n` beams (mostly a full or half turn).
pub fn scan_header(u: &mut Unstructured<'_>, n: usize) -> Result<ScanHeader> {
    let turn = if u.arbitrary()? {
        std::f64::consts::TAU
    } else {
        std::f64::consts::PI
    };
    let n = n.max(1) as f64;
    Ok(ScanHeader {
        angle_min_rad: wild(u, -turn / 2.0, 0.5)?,
        angle_increment_rad: wild(u, turn / n, 0.1 * turn / n)?,
        range_min_m: wild(u, 0.1, 0.1)?,
        range_max_m: wild(u, 30.0, 29.0)?,
    })
}

/// An arbitrary range reading.
pub fn range(u: &mut Unstructured<'_>, center_m: f64) -> Result<RangeReading> {
    Ok(RangeReading {
        range_m: wild(u, center_m, center_m)?,
        range_min_m: wild(u, 0.05, 0.05)?,
        range_max_m: wild(u, 12.0, 10.0)?,
    })
}

fn triple(u: &mut Unstructured<'_>, center: [f64; 3], spread: f64) -> Result<[f64; 3]> {
    Ok([
        wild(u, center[0], spread)?,
        wild(u, center[1], spread)?,
        wild(u, center[2], spread)?,
    ])
}

/// The settings of a run: defaults, `paper-axes` or `planes` perception.
pub fn settings(u: &mut Unstructured<'_>) -> Result<(Settings, OnboardSettings)> {
    let mut s = Settings::default();
    if u.arbitrary()? {
        s.perception.mode = PerceptionMode::Planes;
    }
    let mut o = OnboardSettings::default();
    if u.arbitrary()? {
        o.velocity_source = VelocitySource::Ekf;
    }
    Ok((s, o))
}

/// Drives `core` with samples and steps taken from `u` until it runs dry or `max_steps`
/// steps were made; every step goes through [`check_step`].
pub fn drive(
    u: &mut Unstructured<'_>,
    core: &mut Onboard,
    settings: &Settings,
    max_steps: usize,
) -> Result<()> {
    let mut t_s = 0.0;
    let mut steps = 0;
    let mut ranges = Vec::new();
    while !u.is_empty() && steps < max_steps {
        // stamps: mostly forward by a period, sometimes back, stuck, NaN or far away
        t_s = match u.int_in_range(0u8..=11)? {
            0 => wild(u, t_s, 10.0)?,
            1 => t_s - 0.05,
            _ => t_s + 0.01 * f64::from(u.int_in_range(0u8..=10)?),
        };
        match u.int_in_range(0u8..=10)? {
            10 => healthy(core, t_s),
            0 => {
                let a = Attitude {
                    roll_rad: wild(u, 0.0, 0.5)?,
                    pitch_rad: wild(u, 0.0, 0.5)?,
                    yaw_rad: wild(u, 0.0, 4.0)?,
                    rates_rps: triple(u, [0.0; 3], 2.0)?,
                };
                let _ = core.on_attitude(a, t_s);
            }
            1 => {
                let v = Velocity {
                    v_mps: triple(u, [0.5, 0.0, 0.0], 1.0)?,
                };
                let _ = core.on_velocity(v, t_s);
            }
            2 => {
                let _ = core.on_range_down(range(u, 1.0)?, t_s);
            }
            3 => {
                let _ = core.on_range_up(range(u, 1.5)?, t_s);
            }
            4 => {
                let imu = Imu {
                    gyro_rps: triple(u, [0.0; 3], 1.0)?,
                    accel_mps2: triple(u, [0.0, 0.0, 9.81], 2.0)?,
                };
                let _ = core.on_imu(imu, t_s);
            }
            5 => {
                let f = Flow {
                    v_body_mps: [wild(u, 0.5, 1.0)?, wild(u, 0.0, 1.0)?],
                };
                let _ = core.on_flow_with_std(f, wild(u, 0.1, 0.1)?, t_s);
            }
            6 => {
                let s = scan(u)?;
                ranges.clear();
                ranges.extend_from_slice(&s.ranges);
                let header = ScanHeader {
                    angle_min_rad: s.angle_min_rad,
                    angle_increment_rad: s.angle_increment_rad,
                    range_min_m: s.range_min_m,
                    range_max_m: s.range_max_m,
                };
                let _ = core.on_scan(header, ranges.iter().copied(), t_s);
            }
            7 => {
                let e = match u.int_in_range(0u8..=7)? {
                    0 => MissionEvent::Engaged(false),
                    1 => MissionEvent::Return,
                    2 => MissionEvent::Land,
                    3 => MissionEvent::Hold,
                    4 => MissionEvent::Cruise,
                    5 => MissionEvent::Stop,
                    6 => MissionEvent::OnGround(u.arbitrary()?),
                    _ => MissionEvent::Engaged(true),
                };
                core.event(e);
            }
            _ => {
                let out = core.step(t_s);
                check_step(&out, settings, core.settings());
                steps += 1;
            }
        }
    }
    Ok(())
}

/// A plausible attitude, velocity, downward range, IMU and flow at `t_s` (a healthy state, so
/// that the hostile samples between meet a running NMPC).
pub fn healthy(core: &mut Onboard, t_s: f64) {
    let a = Attitude {
        roll_rad: 0.02,
        pitch_rad: -0.02,
        yaw_rad: 0.3,
        rates_rps: [0.0; 3],
    };
    let _ = core.on_attitude(a, t_s);
    let _ = core.on_velocity(
        Velocity {
            v_mps: [0.4, 0.0, 0.0],
        },
        t_s,
    );
    let down = RangeReading {
        range_m: 1.0,
        range_min_m: 0.05,
        range_max_m: 12.0,
    };
    let _ = core.on_range_down(down, t_s);
    let imu = Imu {
        gyro_rps: [0.0; 3],
        accel_mps2: [0.0, 0.0, 9.81],
    };
    let _ = core.on_imu(imu, t_s);
    let _ = core.on_flow(
        Flow {
            v_body_mps: [0.4, 0.0],
        },
        t_s,
    );
}

/// Panics unless the step's setpoint and command are finite and inside the OCP's input box
/// (roll, pitch, thrust), the yaw rate within the heading correction's limit (or the
/// mission's turn rate) and the normalized thrust in 0..=1.
pub fn check_step(out: &OnboardStep, s: &Settings, o: &OnboardSettings) {
    let t = &out.target;
    for (name, v) in [
        ("roll_rad", t.roll_rad),
        ("pitch_rad", t.pitch_rad),
        ("yaw_rad", t.yaw_rad),
        ("yaw_rate_rps", t.yaw_rate_rps),
        ("thrust", t.thrust),
    ] {
        assert!(v.is_finite(), "target.{name} = {v}: {out:?}");
    }
    assert!((0.0..=1.0).contains(&t.thrust), "thrust {}", t.thrust);
    let c = &out.row.command;
    let ocp = &s.ocp;
    assert!(
        (ocp.roll_min_rad..=ocp.roll_max_rad).contains(&c.roll_rad),
        "roll {} outside the box: {out:?}",
        c.roll_rad
    );
    assert!(
        (ocp.pitch_min_rad..=ocp.pitch_max_rad).contains(&c.pitch_rad),
        "pitch {} outside the box: {out:?}",
        c.pitch_rad
    );
    assert!(
        (ocp.thrust_min_mps2..=ocp.thrust_max_mps2).contains(&c.thrust_mps2),
        "thrust {} outside the box: {out:?}",
        c.thrust_mps2
    );
    let yaw_max = s.heading.yaw_rate_max_rps.max(o.turn_rate_rps.abs());
    assert!(
        c.yaw_rate_rps.abs() <= yaw_max,
        "yaw rate {} beyond {yaw_max}: {out:?}",
        c.yaw_rate_rps
    );
}
