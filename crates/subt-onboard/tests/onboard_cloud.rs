//! The 3D lidar's cloud in the onboard core: validity (NaN and `(0, 0, 0)` points are legal
//! no-returns; a cloud without any valid point, too many points or a non-finite header is
//! rejected and counted, leaving the previous cloud), the buffer made once, freshness (a
//! stale cloud brakes like a stale scan only when `cloud_required`), and each fresh cloud
//! reaching the navigator once.

use subt_core::navigator::References;
use subt_core::perception::{LaserScan, PerceptionMode, PointCloud, RangeReading};
use subt_core::Settings;
use subt_onboard::{
    Flow, Imu, MissionOutput, Notice, Onboard, OnboardSettings, Rejection, ScanHeader, Sensor, VelocitySource,
};

const TS_S: f64 = 0.05;

const IMU: Imu = Imu {
    gyro_rps: [0.0, 0.0, 0.0],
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

fn scan() -> LaserScan {
    let mut scan = subt_core::testing::scan360();
    subt_core::testing::box_scan([8.0, 8.0, 2.0, 2.0], &mut scan);
    scan
}

/// A ring of points 2 m round the sensor in its plane, every 0.5 deg, some NaN.
fn ring() -> Vec<[f32; 3]> {
    (0..720)
        .map(|k| {
            if k % 7 == 0 {
                return [f32::NAN; 3];
            }
            let a = (k as f64 + 0.25) * std::f64::consts::TAU / 720.0;
            [(2.0 * a.cos()) as f32, (2.0 * a.sin()) as f32, 0.0]
        })
        .collect()
}

fn cloud(points_m: &[[f32; 3]]) -> PointCloud<'_> {
    PointCloud {
        points_m,
        sensor_offset_m: [0.0; 3],
        range_max_m: 100.0,
    }
}

fn onboard(cloud_required: bool) -> Onboard {
    let s = OnboardSettings {
        velocity_source: VelocitySource::Ekf,
        cloud_required,
        ..OnboardSettings::default()
    };
    let mut settings = Settings::default();
    settings.perception.mode = PerceptionMode::Planes;
    let mut o = Onboard::new(&settings, &s).unwrap();
    o.set_attitude_required(false);
    o
}

/// The state sensors and the scan of one period ending at `t_s`.
fn feed(o: &mut Onboard, t_s: f64, scan: &LaserScan) {
    for k in 1..=10 {
        o.on_imu(IMU, t_s - TS_S + k as f64 * TS_S / 10.0).unwrap();
    }
    o.on_flow_with_std(Flow { v_body_mps: [0.0; 2] }, 0.02, t_s)
        .unwrap();
    o.on_range_down(DOWN, t_s).unwrap();
    let header = ScanHeader {
        angle_min_rad: scan.angle_min_rad,
        angle_increment_rad: scan.angle_increment_rad,
        range_min_m: scan.range_min_m,
        range_max_m: scan.range_max_m,
    };
    o.on_scan(header, scan.ranges.iter().copied(), t_s).unwrap();
}

#[test]
fn clouds_without_a_valid_point_or_with_a_bad_header_are_rejected_and_counted() {
    let mut o = onboard(false);
    let good = ring();
    assert_eq!(o.on_cloud(&cloud(&good), 1.0), Ok(()));
    let stored = o.sensors().cloud.as_ref().unwrap();
    assert_eq!((stored.t_s, stored.value.points_m.len()), (1.0, 720));
    assert!(
        stored.value.points_m[0][0].is_nan(),
        "NaN points are kept as no-returns"
    );
    let buffer = stored.value.points_m.as_ptr();
    let capacity = stored.value.points_m.capacity();
    assert_eq!(capacity, o.settings().cloud_max_points);

    let nan = vec![[f32::NAN; 3]; 100];
    let zeros = vec![[0.0f32; 3]; 100];
    let inf = vec![[f32::INFINITY, 0.0, 0.0]; 3];
    for (points, why) in [(&nan, "all NaN"), (&zeros, "all zero"), (&inf, "infinite")] {
        assert_eq!(
            o.on_cloud(&cloud(points), 1.1),
            Err(Rejection::NoValidPoint),
            "{why}"
        );
    }
    assert_eq!(
        o.on_cloud(&cloud(&[]), 1.1),
        Err(Rejection::NoValidPoint),
        "empty"
    );
    let bad_offset = PointCloud {
        sensor_offset_m: [0.0, f64::NAN, 0.0],
        ..cloud(&good)
    };
    assert_eq!(o.on_cloud(&bad_offset, 1.1), Err(Rejection::NonFinite));
    let bad_range = PointCloud {
        range_max_m: 0.0,
        ..cloud(&good)
    };
    assert_eq!(o.on_cloud(&bad_range, 1.1), Err(Rejection::OutOfRange));
    assert_eq!(o.sensors().rejected(Sensor::Cloud), 6);
    let stored = o.sensors().cloud.as_ref().unwrap();
    assert_eq!(stored.t_s, 1.0, "a rejected cloud leaves the previous one");

    // A second valid cloud goes into the same buffer.
    let half = &good[..360];
    assert_eq!(o.on_cloud(&cloud(half), 1.2), Ok(()));
    let stored = o.sensors().cloud.as_ref().unwrap();
    assert_eq!(stored.value.points_m.len(), 360);
    assert_eq!(stored.value.points_m.as_ptr(), buffer, "the buffer is reused");

    // More points than the buffer holds.
    let small = OnboardSettings {
        cloud_max_points: 100,
        ..OnboardSettings::default()
    };
    let mut o = Onboard::new(&Settings::default(), &small).unwrap();
    assert_eq!(o.on_cloud(&cloud(&good), 1.0), Err(Rejection::TooManyPoints));
    assert_eq!(o.sensors().rejected(Sensor::Cloud), 1);
    assert!(o.sensors().cloud.is_none());
}

/// Flies `steps` periods from `t0_s` with a cloud every other step while `with_cloud(k)`;
/// returns the brakes and notices per step.
fn fly(
    o: &mut Onboard,
    t0_s: f64,
    steps: usize,
    with_cloud: impl Fn(usize) -> bool,
) -> Vec<(f64, Option<Sensor>, Option<Notice>)> {
    let scan = scan();
    let points = ring();
    (0..steps)
        .map(|k| {
            let t = t0_s + k as f64 * TS_S;
            feed(o, t, &scan);
            if with_cloud(k) && k % 2 == 0 {
                o.on_cloud(&cloud(&points), t).unwrap();
            }
            let g = o.guarded_step(t, TS_S, 0.0, &CRUISE, true);
            assert!(g.output.command.thrust_mps2.is_finite());
            (t, g.brake, g.notice)
        })
        .collect()
}

#[test]
fn a_stale_cloud_brakes_like_a_stale_scan_when_required_and_each_cloud_is_used_once() {
    let mut o = onboard(true);
    let steps = fly(&mut o, 0.0, 20, |_| true);
    assert!(
        steps.iter().all(|(_, b, _)| b.is_none()),
        "fresh clouds: no brake"
    );
    assert_eq!(o.navigator().clouds_used(), 10, "each of the 10 clouds once");
    // No more clouds: after the timeout the brake, the NMPC still flying.
    let timeout = o.settings().cloud_timeout_s;
    let last_cloud_s = 18.0 * TS_S;
    let steps = fly(&mut o, 20.0 * TS_S, 20, |_| false);
    let (braked_at, _, notice) = steps
        .iter()
        .find(|(_, b, _)| b.is_some())
        .copied()
        .expect("never braked");
    assert_eq!(notice, Some(Notice::Brake(Sensor::Cloud)));
    assert!(braked_at - last_cloud_s > timeout && braked_at - last_cloud_s <= timeout + TS_S + 1e-9);
    assert_eq!(o.counters().stale_events, 1);
    assert_eq!(o.navigator().clouds_used(), 10);
    // Clouds again: resume.
    let steps = fly(&mut o, 40.0 * TS_S, 2, |_| true);
    assert_eq!((steps[0].1, steps[0].2), (None, Some(Notice::Resume)));
    assert_eq!(o.navigator().clouds_used(), 11);
}

#[test]
fn a_stale_cloud_that_is_not_required_is_left_out_without_a_brake() {
    let mut o = onboard(false);
    let steps = fly(&mut o, 0.0, 60, |k| k < 10);
    assert!(steps.iter().all(|(_, b, _)| b.is_none()));
    assert_eq!(o.navigator().clouds_used(), 5);
    assert_eq!(o.counters().stale_events, 0);
}
