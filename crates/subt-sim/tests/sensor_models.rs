//! Sensor models: lidar geometry in a known tunnel (level and tilted), range finders, IMU,
//! optical flow, latency, dropouts and seeded noise.

use subt_sim::plant::PlantState;
use subt_sim::sensors::{
    ImuSettings, Lidar2d, LidarSettings, OpticalFlowSettings, RangeFinderSettings, SensorSuite,
    SensorSuiteSettings,
};
use subt_sim::world::{CrossSection, TunnelSpec};
use subt_sim::{AttitudeCommand, Plant, PlantSettings, StartPose, World};

const G: f64 = 9.8;

/// A straight 4 m wide, 3 m high rectangular tunnel along +x, capped at x = 0, 60 m long.
fn tunnel() -> World {
    TunnelSpec::straight(60.0, CrossSection::rectangular(4.0, 3.0))
        .build_world()
        .unwrap()
}

fn plant_at(position_world_m: [f64; 3], roll: f64, pitch: f64, yaw: f64) -> Plant {
    let mut plant = Plant::new(
        PlantSettings::default(),
        &StartPose {
            position_world_m,
            yaw_rad: yaw,
        },
        1,
    )
    .unwrap();
    let s = *plant.state();
    plant.set_state(PlantState {
        roll_rad: roll,
        pitch_rad: pitch,
        ..s
    });
    plant
}

/// Beam index of `deg` for the default scan (-180 deg, 1 deg steps).
fn beam(deg: i32) -> usize {
    (deg + 180) as usize
}

fn ideal_scan(world: &World, plant: &Plant) -> Vec<f64> {
    let mut lidar = Lidar2d::new(LidarSettings::ideal(), 1, 1).unwrap();
    lidar.update(0.0, plant, world);
    let sample = lidar.poll(0.0).expect("a scan at t = 0");
    assert_eq!(sample.scan.ranges.len(), 360);
    sample.scan.ranges.clone()
}

#[test]
fn lidar_centred_in_a_4m_tunnel_sees_2m_left_and_right() {
    let world = tunnel();
    let plant = plant_at([20.0, 0.0, 1.5], 0.0, 0.0, 0.0);
    let r = ideal_scan(&world, &plant);
    assert!((r[beam(90)] - 2.0).abs() < 1e-6, "left {}", r[beam(90)]);
    assert!((r[beam(-90)] - 2.0).abs() < 1e-6, "right {}", r[beam(-90)]);
    // 45 deg: 2 sqrt(2); straight ahead the open end is beyond 15 m: inf; behind, the cap
    // at 20 m is beyond range too.
    assert!((r[beam(45)] - 2.0 * 2f64.sqrt()).abs() < 1e-6);
    assert_eq!(r[beam(0)], f64::INFINITY);
    assert_eq!(r[beam(-180)], f64::INFINITY);
    // Closer to the cap: it is seen.
    let plant = plant_at([10.0, 0.0, 1.5], 0.0, 0.0, 0.0);
    assert!((ideal_scan(&world, &plant)[beam(-180)] - 10.0).abs() < 1e-6);
    // Yawed by 90 deg (nose to the left wall): the wall is ahead.
    let plant = plant_at([20.0, 0.5, 1.5], 0.0, 0.0, std::f64::consts::FRAC_PI_2);
    let r = ideal_scan(&world, &plant);
    assert!((r[beam(0)] - 1.5).abs() < 1e-6, "ahead {}", r[beam(0)]);
    assert!((r[beam(-180)] - 2.5).abs() < 1e-6, "behind {}", r[beam(-180)]);
}

#[test]
fn rolled_lidar_sees_the_ceiling_and_the_floor() {
    let world = tunnel();
    // Positive roll lowers the right side: the left beam climbs, the right one dips.
    let roll: f64 = 0.8;
    let plant = plant_at([20.0, 0.0, 1.5], roll, 0.0, 0.0);
    let r = ideal_scan(&world, &plant);
    let slant = 1.5 / roll.sin();
    assert!(
        (r[beam(90)] - slant).abs() < 1e-6,
        "left (ceiling) {} vs {slant}",
        r[beam(90)]
    );
    assert!(
        (r[beam(-90)] - slant).abs() < 1e-6,
        "right (floor) {} vs {slant}",
        r[beam(-90)]
    );
    // A small roll still sees the walls, a little farther.
    let plant = plant_at([20.0, 0.0, 1.5], 0.3, 0.0, 0.0);
    let r = ideal_scan(&world, &plant);
    assert!((r[beam(90)] - 2.0 / 0.3f64.cos()).abs() < 1e-6);
}

#[test]
fn pitched_lidar_sees_the_floor_ahead() {
    let world = tunnel();
    // Positive pitch is nose down: the forward beam hits the floor, the rear one the ceiling.
    let pitch: f64 = 0.3;
    let plant = plant_at([20.0, 0.0, 1.5], 0.0, pitch, 0.0);
    let r = ideal_scan(&world, &plant);
    let slant = 1.5 / pitch.sin();
    assert!(
        (r[beam(0)] - slant).abs() < 1e-6,
        "forward {} vs {slant}",
        r[beam(0)]
    );
    assert!((r[beam(-180)] - slant).abs() < 1e-6, "backward {}", r[beam(-180)]);
}

#[test]
fn range_finders_measure_floor_and_roof() {
    let world = tunnel();
    let plant = plant_at([20.0, 0.3, 1.2], 0.0, 0.0, 0.7);
    let mut suite = SensorSuite::new(&SensorSuiteSettings::ideal(), 3).unwrap();
    suite.update(0.0, &plant, &world);
    let down = suite.range_down.poll(0.0).unwrap();
    let up = suite.range_up.poll(0.0).unwrap();
    assert!((down.reading.range_m - 1.2).abs() < 1e-6);
    assert!((up.reading.range_m - 1.8).abs() < 1e-6);
    assert_eq!(up.reading.range_max_m, 12.0);
    // Out of range: inf.
    let mut settings = SensorSuiteSettings::ideal();
    settings.range_up.range_max_m = 1.0;
    let mut suite = SensorSuite::new(&settings, 3).unwrap();
    suite.update(0.0, &plant, &world);
    assert_eq!(suite.range_up.poll(0.0).unwrap().reading.range_m, f64::INFINITY);
    // Tilted: the downward beam is slanted.
    let plant = plant_at([20.0, 0.0, 1.2], 0.2, 0.1, 0.0);
    let mut suite = SensorSuite::new(&SensorSuiteSettings::ideal(), 3).unwrap();
    suite.update(0.0, &plant, &world);
    let down = suite.range_down.poll(0.0).unwrap().reading.range_m;
    assert!(
        (down - 1.2 / (0.2f64.cos() * 0.1f64.cos())).abs() < 1e-6,
        "{down}"
    );
}

#[test]
fn imu_at_hover_reads_gravity_and_its_biases() {
    let world = tunnel();
    let mut plant = plant_at([20.0, 0.0, 1.5], 0.0, 0.0, 0.0);
    let mut ideal = SensorSuite::new(&SensorSuiteSettings::ideal(), 3).unwrap();
    ideal.update(0.0, &plant, &world);
    let s = ideal.imu.poll(0.0).unwrap();
    assert_eq!(s.angular_velocity_body_rps, [0.0; 3]);
    assert!((s.specific_force_body_mps2[2] - G).abs() < 1e-12);

    let settings = SensorSuiteSettings {
        imu: ImuSettings {
            gyro_bias_walk_rps_per_sqrt_s: 0.0,
            accel_bias_walk_mps2_per_sqrt_s: 0.0,
            ..ImuSettings::default()
        },
        ..SensorSuiteSettings::ideal()
    };
    let mut suite = SensorSuite::new(&settings, 3).unwrap();
    let (mut gyro_sum, mut accel_sum, mut n) = ([0.0; 3], [0.0; 3], 0.0);
    let dt = 1.0 / 400.0;
    for k in 0..4000 {
        let t = k as f64 * dt;
        plant.step(&AttitudeCommand::hover(G), if k == 0 { 0.0 } else { dt });
        suite.update(t, &plant, &world);
        while let Some(s) = suite.imu.poll(t) {
            for i in 0..3 {
                gyro_sum[i] += s.angular_velocity_body_rps[i];
                accel_sum[i] += s.specific_force_body_mps2[i];
            }
            n += 1.0;
        }
    }
    assert_eq!(n, 2000.0, "200 Hz for 10 s");
    let (gb, ab) = (suite.imu.gyro_bias_rps(), suite.imu.accel_bias_mps2());
    for i in 0..3 {
        // Mean = truth + bias, within 4 sigma of the mean's noise.
        assert!((gyro_sum[i] / n - gb[i]).abs() < 4.0 * 0.003 / n.sqrt());
        let truth = if i == 2 { G } else { 0.0 };
        assert!((accel_sum[i] / n - truth - ab[i]).abs() < 4.0 * 0.03 / n.sqrt());
    }
}

#[test]
fn optical_flow_measures_body_velocity_with_noise_growing_with_height() {
    let world = TunnelSpec::straight(60.0, CrossSection::rectangular(6.0, 8.0))
        .build_world()
        .unwrap();
    let mut plant = plant_at([20.0, 0.0, 1.0], 0.0, 0.0, 0.5);
    let s = *plant.state();
    plant.set_state(PlantState {
        velocity_world_mps: [0.5 * 0.5f64.cos(), 0.5 * 0.5f64.sin(), 0.0],
        ..s
    });
    let mut ideal = SensorSuite::new(&SensorSuiteSettings::ideal(), 3).unwrap();
    ideal.update(0.0, &plant, &world);
    let f = ideal.flow.poll(0.0).unwrap();
    assert!(
        (f.v_body_mps[0] - 0.5).abs() < 1e-12 && f.v_body_mps[1].abs() < 1e-12,
        "{f:?}"
    );

    let settings = SensorSuiteSettings {
        flow: OpticalFlowSettings::default(),
        ..SensorSuiteSettings::ideal()
    };
    let spread = |z: f64| {
        let mut p = plant_at([20.0, 0.0, z], 0.0, 0.0, 0.0);
        p.set_state(PlantState {
            velocity_world_mps: [0.5, 0.0, 0.0],
            ..*p.state()
        });
        let mut suite = SensorSuite::new(&settings, 5).unwrap();
        let mut sq = 0.0;
        let mut n = 0.0;
        let mut reported = 0.0;
        for k in 0..2000 {
            let t = k as f64 * 0.05;
            suite.update(t, &p, &world);
            while let Some(f) = suite.flow.poll(t) {
                sq += (f.v_body_mps[0] - 0.5).powi(2);
                reported = f.std_mps;
                n += 1.0;
            }
        }
        ((sq / n).sqrt(), reported)
    };
    let (low, low_reported) = spread(1.0);
    let (high, high_reported) = spread(6.0);
    assert!((low_reported - (0.02 + 0.03 * 1.0)).abs() < 1e-9);
    assert!((high_reported - (0.02 + 0.03 * 6.0)).abs() < 1e-9);
    assert!((low / low_reported - 1.0).abs() < 0.1, "{low} vs {low_reported}");
    assert!(
        (high / high_reported - 1.0).abs() < 0.1,
        "{high} vs {high_reported}"
    );
}

#[test]
fn latency_delays_delivery_and_rates_are_kept() {
    let world = tunnel();
    let plant = plant_at([20.0, 0.0, 1.5], 0.0, 0.0, 0.0);
    let mut settings = SensorSuiteSettings::ideal();
    settings.lidar.latency_s = 0.1;
    settings.range_down.latency_s = 0.03;
    let mut suite = SensorSuite::new(&settings, 1).unwrap();
    let mut scans = Vec::new();
    let mut ranges = Vec::new();
    for k in 0..=400 {
        let t = k as f64 * 0.0025;
        suite.update(t, &plant, &world);
        while let Some(s) = suite.lidar.poll(t) {
            scans.push((t, s.stamp_s));
        }
        while let Some(s) = suite.range_down.poll(t) {
            ranges.push((t, s.stamp_s));
        }
    }
    // 10 Hz for 1 s, each delivered 0.1 s after its stamp: 0.0 .. 0.9.
    assert_eq!(scans.len(), 10, "{scans:?}");
    for (delivered, stamp) in &scans {
        assert!((delivered - stamp - 0.1).abs() < 1e-6, "{delivered} {stamp}");
    }
    assert_eq!(ranges.len(), 49); // 50 Hz, the last 0.03 s still in flight
    for (delivered, stamp) in &ranges {
        assert!(delivered - stamp >= 0.03 - 1e-9 && delivered - stamp < 0.03 + 0.0025);
    }
}

#[test]
fn lidar_dropouts_return_inf() {
    let world = tunnel();
    let plant = plant_at([20.0, 0.0, 1.5], 0.0, 0.0, 0.0);
    let settings = LidarSettings {
        dropout_probability: 0.5,
        ..LidarSettings::ideal()
    };
    let mut lidar = Lidar2d::new(settings, 7, 1).unwrap();
    let mut out = Vec::new();
    lidar.scan_now(&plant, &world, &mut out);
    // Beams that would hit (the side walls within 15 m) are about half inf.
    let hits: Vec<f64> = (30..150).chain(210..330).map(|i| out[i]).collect();
    let lost = hits.iter().filter(|r| r.is_infinite()).count();
    assert!((90..150).contains(&lost), "{lost} of {}", hits.len());
}

#[test]
fn sensor_noise_is_deterministic_per_seed() {
    let world = tunnel();
    let mut settings = SensorSuiteSettings::default();
    settings.lidar.dropout_probability = 0.05;
    settings.range_down.dropout_probability = 0.1;
    let record = |seed: u64| {
        let mut plant = plant_at([20.0, 0.0, 1.5], 0.0, 0.0, 0.0);
        let mut suite = SensorSuite::new(&settings, seed).unwrap();
        let mut log: Vec<f64> = Vec::new();
        let cmd = AttitudeCommand {
            pitch_rad: 0.05,
            ..AttitudeCommand::hover(G)
        };
        for k in 0..400 {
            let t = k as f64 * 0.0025;
            if k > 0 {
                plant.step(&cmd, 0.0025);
            }
            suite.update(t, &plant, &world);
            while let Some(s) = suite.lidar.poll(t) {
                log.extend_from_slice(&s.scan.ranges);
            }
            while let Some(s) = suite.range_down.poll(t) {
                log.push(s.reading.range_m);
            }
            while let Some(s) = suite.imu.poll(t) {
                log.extend_from_slice(&s.angular_velocity_body_rps);
                log.extend_from_slice(&s.specific_force_body_mps2);
            }
            while let Some(s) = suite.flow.poll(t) {
                log.extend_from_slice(&s.v_body_mps);
            }
        }
        log
    };
    let a = record(11);
    let b = record(11);
    let c = record(12);
    assert_eq!(a.len(), b.len());
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_ne!(a, c);
}

#[test]
fn bad_sensor_settings_name_the_field() {
    let settings = SensorSuiteSettings {
        range_down: RangeFinderSettings {
            range_max_m: 0.05,
            ..RangeFinderSettings::default()
        },
        ..SensorSuiteSettings::default()
    };
    let err = SensorSuite::new(&settings, 1).unwrap_err().to_string();
    assert!(err.contains("sensors.range_down.range_max_m"), "{err}");
    let mut settings = SensorSuiteSettings::default();
    settings.lidar.dropout_probability = 1.5;
    let err = settings.validate().unwrap_err().to_string();
    assert!(err.contains("sensors.lidar.dropout_probability"), "{err}");
    let toml_text = "[lidar]\nbeam_count = 720\nangle_increment_deg = 0.5\n[imu]\nrate_hz = 400.0\n";
    let parsed: SensorSuiteSettings = toml::from_str(toml_text).unwrap();
    assert_eq!(parsed.lidar.beam_count, 720);
    assert!(toml::from_str::<SensorSuiteSettings>("[lidar]\nbeams = 3\n").is_err());
}

#[test]
fn lidar_bursts_blank_a_contiguous_sector() {
    let plant = plant_at([10.0, 0.0, 1.5], 0.0, 0.0, 0.0);
    let settings = LidarSettings {
        burst_probability: 1.0,
        burst_width_deg: 30.0,
        range_max_m: 100.0,
        ..LidarSettings::ideal()
    };
    // Capped at both ends so that every beam would hit.
    let world_closed = TunnelSpec {
        end_capped: true,
        ..TunnelSpec::straight(60.0, CrossSection::rectangular(4.0, 3.0))
    }
    .build_world()
    .unwrap();
    let mut lidar = Lidar2d::new(settings, 2, 1).unwrap();
    let mut out = Vec::new();
    lidar.scan_now(&plant, &world_closed, &mut out);
    let blank: Vec<usize> = (0..360).filter(|&i| out[i].is_infinite()).collect();
    assert_eq!(blank.len(), 30, "{blank:?}");
    // Contiguous (modulo the wrap at -180 deg).
    let breaks = (0..360)
        .filter(|&i| out[i].is_infinite() != out[(i + 1) % 360].is_infinite())
        .count();
    assert_eq!(breaks, 2);
}

#[test]
fn floor_height_below_finds_the_floor() {
    let world = tunnel();
    let h = world.floor_height_below_m([20.0, 0.3, 1.7], 10.0).unwrap();
    assert!(h.abs() < 1e-9, "{h}");
    assert_eq!(world.floor_height_below_m([20.0, 0.3, 1.7], 1.0), None);
}
