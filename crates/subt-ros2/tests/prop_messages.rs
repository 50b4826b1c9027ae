//! ROS 2 input under bad data: arbitrary bytes into the CDR decoder of every message the node
//! and the bag reader take never panic; hostile `LaserScan`, `Range`, `Imu` and
//! `TwistStamped` messages (NaN, inf, huge, negative, short scans), through CDR and
//! `subt_ros2::convert` into the onboard core as `subt node` hands them over, steps in
//! between, always give a finite setpoint and a command inside the OCP's box; a bag written
//! by `BagWriter` and then corrupted (bytes flipped, truncated) never panics
//! `read_scans` (`subt replay --mcap`). `PROPTEST_CASES` raises the case counts.

use proptest::prelude::*;
use subt_core::solver::SolverBackend;
use subt_core::Settings;
use subt_onboard::{MissionEvent, Onboard, OnboardSettings};
use subt_ros2::bag::cdr::{decode, encode};
use subt_ros2::bag::{read_scans, schemas, BagWriter, ScanTopics};
use subt_ros2::convert;
use subt_ros2::msg::{
    Header, Imu, LaserScan, MavrosState, Odometry, Quaternion, RangeHumble, StringMsg, TwistStamped, Vector3,
};

#[path = "../../subt-onboard/tests/prop_support/mod.rs"]
mod prop_support;
use prop_support::{check_step, config, wild, wild32};

fn scan() -> impl Strategy<Value = LaserScan> {
    (
        (
            wild32(-3.2, 0.0),
            wild32(0.001, 0.1),
            wild32(0.0, 0.3),
            wild32(5.0, 30.0),
        ),
        prop_oneof![0usize..5, Just(360usize), 5usize..800]
            .prop_flat_map(|n| prop::collection::vec(wild32(0.05, 10.0), n)),
    )
        .prop_map(
            |((angle_min, angle_increment, range_min, range_max), ranges)| LaserScan {
                header: Header::new(0.0, "laser"),
                angle_min,
                angle_max: angle_min + angle_increment * ranges.len() as f32,
                angle_increment,
                range_min,
                range_max,
                ranges,
                ..LaserScan::default()
            },
        )
}

fn vector(lo: f64, hi: f64) -> impl Strategy<Value = Vector3> {
    [wild(lo, hi), wild(lo, hi), wild(lo, hi)].prop_map(Vector3::from_array)
}

fn imu() -> impl Strategy<Value = Imu> {
    (
        [wild(-1.0, 1.0), wild(-1.0, 1.0), wild(-1.0, 1.0), wild(-1.0, 1.0)],
        vector(-1.0, 1.0),
        vector(-2.0, 11.0),
        prop_oneof![Just(0.0), Just(-1.0)],
    )
        .prop_map(|([x, y, z, w], angular_velocity, linear_acceleration, cov0)| {
            let mut m = Imu {
                orientation: Quaternion { x, y, z, w },
                angular_velocity,
                linear_acceleration,
                ..Imu::default()
            };
            m.orientation_covariance[0] = cov0;
            m
        })
}

fn range() -> impl Strategy<Value = RangeHumble> {
    (wild32(0.0, 3.0), wild32(0.0, 0.2), wild32(1.0, 12.0)).prop_map(|(range, min_range, max_range)| {
        RangeHumble {
            range,
            min_range,
            max_range,
            ..RangeHumble::default()
        }
    })
}

#[derive(Debug, Clone)]
enum Msg {
    Scan(LaserScan),
    Up(RangeHumble),
    Down(RangeHumble),
    Imu(Box<Imu>),
    Velocity(Vector3),
    Step,
}

fn msg() -> impl Strategy<Value = Msg> {
    prop_oneof![
        2 => scan().prop_map(Msg::Scan),
        1 => range().prop_map(Msg::Up),
        2 => range().prop_map(Msg::Down),
        2 => imu().prop_map(|m| Msg::Imu(Box::new(m))),
        2 => vector(-1.0, 1.0).prop_map(Msg::Velocity),
        3 => Just(Msg::Step),
    ]
}

/// Encodes and decodes `m` as the wire does (CDR, little endian).
fn wire<T: serde::Serialize + serde::de::DeserializeOwned>(m: &T) -> T {
    decode(&encode(m).expect("encode")).expect("a message we encoded decodes")
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn arbitrary_bytes_never_panic_the_decoder(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let _ = decode::<LaserScan>(&bytes);
        let _ = decode::<RangeHumble>(&bytes);
        let _ = decode::<Imu>(&bytes);
        let _ = decode::<TwistStamped>(&bytes);
        let _ = decode::<Odometry>(&bytes);
        let _ = decode::<StringMsg>(&bytes);
        let _ = decode::<MavrosState>(&bytes);
    }

    #[test]
    fn every_command_is_finite_and_in_the_box(stream in prop::collection::vec((msg(), 0u8..10), 1..80)) {
        let mut s = Settings::default();
        s.solver.backend = SolverBackend::Sqp;
        let o = OnboardSettings::default();
        let mut core = Onboard::new(&s, &o).unwrap();
        core.event(MissionEvent::Engaged(true));
        let mut t = 0.0;
        for (m, dt) in &stream {
            t += 0.01 * f64::from(*dt);
            match m {
                Msg::Scan(m) => {
                    let m = wire(m);
                    let _ = core.on_scan(convert::scan_header(&m), m.ranges.iter().map(|r| f64::from(*r)), t);
                }
                Msg::Up(r) | Msg::Down(r) => {
                    let r = wire(r);
                    let reading = convert::range_reading(r.range, r.min_range, r.max_range);
                    let _ = if matches!(m, Msg::Up(_)) { core.on_range_up(reading, t) } else { core.on_range_down(reading, t) };
                }
                Msg::Imu(m) => {
                    let m = wire(m);
                    if let Some(a) = convert::attitude_from_imu(&m) {
                        let _ = core.on_attitude(a, t);
                    }
                    let _ = core.on_imu(convert::imu_sample(&m), t);
                }
                Msg::Velocity(v) => {
                    let (roll, pitch) = core.sensors().attitude.as_ref()
                        .map_or((f64::NAN, f64::NAN), |a| (a.value.roll_rad, a.value.pitch_rad));
                    let _ = core.on_velocity(convert::velocity_heading_from_body(v.to_array(), roll, pitch), t);
                }
                Msg::Step => {
                    let out = core.step(t);
                    check_step(&out, &s, core.settings())?;
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(config(24))]

    #[test]
    fn corrupted_bags_never_panic_the_reader(
        scans in prop::collection::vec(scan(), 1..4),
        flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6),
        cut in proptest::option::of(any::<prop::sample::Index>()),
    ) {
        let dir = std::env::temp_dir().join(format!("subt-prop-mcap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bag.mcap");
        let mut w = BagWriter::create(&path).unwrap();
        let ch = w.channel::<LaserScan>("/scan", &schemas::laser_scan()).unwrap();
        for (k, m) in scans.iter().enumerate() {
            w.write(ch, 0.1 * (k + 1) as f64, m).unwrap();
        }
        w.finish().unwrap();
        let good = read_scans(&path, &ScanTopics::default()).expect("the writer's bag reads");
        prop_assert_eq!(good.scans.len(), scans.len());
        let mut bytes = std::fs::read(&path).unwrap();
        for (i, b) in &flips {
            let i = i.index(bytes.len());
            bytes[i] ^= b;
        }
        if let Some(c) = cut {
            bytes.truncate(c.index(bytes.len()));
        }
        std::fs::write(&path, &bytes).unwrap();
        if let Ok(bag) = read_scans(&path, &ScanTopics::default()) {
            for s in &bag.scans {
                prop_assert!(s.time_s.is_some_and(f64::is_finite));
            }
        }
        let _ = std::fs::remove_file(&path);
    }
}

/// Found by `corrupted_bags_never_panic_the_reader`: a flipped byte in a compressed chunk
/// gave a record length of ~6.5e18, which mcap's `MessageStream` tried to allocate (an
/// abort, not even a panic). `read_scans` now refuses such a file with an error.
#[test]
fn a_corrupt_record_length_is_an_error_not_an_abort() {
    let dir = std::env::temp_dir().join(format!("subt-prop-mcap-len-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bag.mcap");
    let mut w = BagWriter::create(&path).unwrap();
    let ch = w.channel::<LaserScan>("/scan", &schemas::laser_scan()).unwrap();
    let scan = LaserScan {
        angle_increment: 0.01,
        range_max: 10.0,
        ranges: vec![1.0; 360],
        ..LaserScan::default()
    };
    w.write(ch, 0.1, &scan).unwrap();
    w.finish().unwrap();
    let good = std::fs::read(&path).unwrap();
    // every single-byte corruption of the file reads or fails, never aborts
    let mut errors = 0;
    for i in 0..good.len() {
        for x in [0x80u8, 0xff] {
            let mut bytes = good.clone();
            bytes[i] ^= x;
            std::fs::write(&path, &bytes).unwrap();
            errors += usize::from(read_scans(&path, &ScanTopics::default()).is_err());
        }
    }
    assert!(errors > 0);
    let _ = std::fs::remove_dir_all(&dir);
}
