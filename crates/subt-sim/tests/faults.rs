//! The sensors' and the plant's faults are active when set: the samples differ from the
//! unfaulted sensor's exactly where and how the fault says (`crates/subt-sim/README.md`,
//! "Faults"; the loop's faults, defaults and keys: `tests/faults_loop.rs`). Seconds.

use subt_sim::plant::PlantState;
use subt_sim::sensors::{
    FloorPatch, GyroSpike, Imu, ImuBiasStep, ImuSettings, Lidar2d, LidarSettings, OpticalFlow,
    OpticalFlowSettings, RangeFinder, RangeFinderDirection, RangeFinderSettings, SensorSuite,
    SensorSuiteSettings, WallPatch,
};
use subt_sim::world::{CrossSection, TunnelSpec};
use subt_sim::{AttitudeCommand, Plant, PlantSettings, StartPose, World};

/// A straight 4 m wide, 3 m high tunnel along +x from x = 0, 60 m long (walls at y = +-2).
fn tunnel() -> World {
    TunnelSpec::straight(60.0, CrossSection::rectangular(4.0, 3.0))
        .build_world()
        .unwrap()
}

fn plant_at(position_world_m: [f64; 3]) -> Plant {
    let start = StartPose {
        position_world_m,
        yaw_rad: 0.0,
    };
    Plant::new(PlantSettings::default(), &start, 1).unwrap()
}

fn scan(settings: &LidarSettings, seed: u64, plant: &Plant, world: &World) -> (Vec<f64>, Lidar2d) {
    let mut lidar = Lidar2d::new(settings.clone(), seed, 1).unwrap();
    let mut out = Vec::new();
    lidar.scan_now(plant, world, &mut out);
    (out, lidar)
}

/// Beam index of `deg` for the default scan (-180 deg, 1 deg steps).
fn beam(deg: i32) -> usize {
    (deg + 180) as usize
}

#[test]
fn a_wet_patch_blanks_the_beams_that_hit_it_and_stays_on_the_wall() {
    let world = tunnel();
    let wet = LidarSettings {
        wet_patches: vec![WallPatch {
            center_m: [20.0, 2.0, 1.5],
            radius_m: 1.0,
        }],
        ..LidarSettings::default()
    };
    let at_patch = plant_at([20.0, 0.0, 1.5]);
    let (clean, _) = scan(&LidarSettings::default(), 3, &at_patch, &world);
    let (faulted, lidar) = scan(&wet, 3, &at_patch, &world);
    let mut blanked = 0;
    for (i, (c, f)) in clean.iter().zip(&faulted).enumerate() {
        if c == f {
            continue;
        }
        // only beams to the left wall near x = 20 (within 1 m: |angle - 90| < 27 deg)
        assert!(
            f.is_infinite() && (63..=117).contains(&(i as i32 - 180)),
            "beam {i}: {c} -> {f}"
        );
        blanked += 1;
    }
    assert!(faulted[beam(90)].is_infinite() && clean[beam(90)].is_finite());
    assert!(faulted[beam(-90)].is_finite(), "the right wall is dry");
    assert!(blanked >= 40, "{blanked} beams blanked");
    assert_eq!(lidar.fault_counts().wet_beams, blanked);
    // fixed to the world: 10 m on, the left wall answers again
    let (later, _) = scan(&wet, 3, &plant_at([30.0, 0.0, 1.5]), &world);
    assert!(later[beam(90)].is_finite());
}

#[test]
fn random_wet_patches_lie_on_the_walls_and_follow_the_seed() {
    let world = tunnel();
    let settings = LidarSettings {
        wet_patch_count: 6,
        wet_patch_radius_m: 0.8,
        ..LidarSettings::ideal()
    };
    let plant = plant_at([20.0, 0.0, 1.5]);
    let patches = |seed: u64| -> Vec<([f64; 3], f64)> {
        scan(&settings, seed, &plant, &world).1.wet_patches().collect()
    };
    let a = patches(1);
    assert_eq!(a.len(), 6);
    for (c, r) in &a {
        assert_eq!(*r, 0.8);
        assert!(world.distance_to(*c) < 1e-6, "{c:?} is on the mesh");
    }
    assert_eq!(a, patches(1));
    assert_ne!(a, patches(2));
}

#[test]
fn lidar_spikes_replace_a_fraction_of_beams_short_or_long() {
    let world = tunnel();
    let plant = plant_at([20.0, 0.0, 1.5]);
    let (clean, _) = scan(&LidarSettings::ideal(), 5, &plant, &world);
    for short_fraction in [0.0, 1.0] {
        let settings = LidarSettings {
            spike_probability: 0.2,
            spike_short_fraction: short_fraction,
            ..LidarSettings::ideal()
        };
        let mut lidar = Lidar2d::new(settings, 5, 1).unwrap();
        let (mut out, mut changed) = (Vec::new(), 0u64);
        for _ in 0..20 {
            lidar.scan_now(&plant, &world, &mut out);
            for (c, f) in clean.iter().zip(&out) {
                if c != f {
                    changed += 1;
                    if short_fraction == 1.0 {
                        assert!(f < c, "{c} -> {f}: short");
                    } else {
                        assert!(f > c || (c.is_infinite() && f.is_finite()), "{c} -> {f}: long");
                    }
                }
            }
        }
        let spikes = lidar.fault_counts().spike_beams;
        assert!(changed <= spikes && spikes as f64 > 0.15 * 7200.0 && (spikes as f64) < 0.25 * 7200.0);
        assert!(changed as f64 > 0.9 * spikes as f64, "{changed} of {spikes}");
    }
}

#[test]
fn range_finder_spikes_up_and_down() {
    let world = tunnel();
    let plant = plant_at([20.0, 0.0, 1.0]);
    for (direction, truth) in [(RangeFinderDirection::Up, 2.0), (RangeFinderDirection::Down, 1.0)] {
        let settings = RangeFinderSettings {
            spike_probability: 0.3,
            spike_short_fraction: 1.0,
            ..RangeFinderSettings::ideal()
        };
        let mut r = RangeFinder::new(settings, direction, "sensors.range_up", 1, 2).unwrap();
        let readings: Vec<f64> = (0..1000).map(|_| r.measure(&plant, &world)).collect();
        let short = readings.iter().filter(|v| **v < truth - 1e-9).count();
        assert!(
            readings.iter().all(|v| *v <= truth + 1e-9),
            "{direction:?}: no long spikes"
        );
        assert_eq!(short as u64, r.fault_counts().spikes, "{direction:?}");
        assert!((230..370).contains(&short), "{direction:?}: {short} of 1000");
    }
}

/// One IMU sample as `(stamp, gyro, accel)`.
type ImuRow = (f64, [f64; 3], [f64; 3]);

/// Every sample of an IMU on a hovering plant over `[t0, t1)`.
fn imu_samples(settings: ImuSettings, t0_s: f64, t1_s: f64) -> (Vec<ImuRow>, Imu) {
    let plant = plant_at([20.0, 0.0, 1.5]);
    let mut imu = Imu::new(settings, 4, 4).unwrap();
    let mut out = Vec::new();
    let n = ((t1_s - t0_s) / 0.0025).round() as usize;
    for k in 0..n {
        let t = t0_s + k as f64 * 0.0025;
        imu.update(t, &plant);
        while let Some(s) = imu.poll(t) {
            out.push((s.stamp_s, s.angular_velocity_body_rps, s.specific_force_body_mps2));
        }
    }
    (out, imu)
}

#[test]
fn a_yaw_rate_spike_at_42_s_shows_in_the_gyro_and_nowhere_else() {
    let spike = GyroSpike {
        at_s: 42.0,
        duration_s: 0.3,
        rate_rps: [0.0, 0.0, 1.2],
    };
    let faulted_settings = ImuSettings {
        gyro_spikes: vec![spike],
        ..ImuSettings::default()
    };
    let (clean, _) = imu_samples(ImuSettings::default(), 41.0, 43.0);
    let (faulted, imu) = imu_samples(faulted_settings, 41.0, 43.0);
    assert_eq!(clean.len(), faulted.len());
    let mut spiked = 0;
    for (c, f) in clean.iter().zip(&faulted) {
        assert_eq!(c.0, f.0);
        assert_eq!(c.2, f.2, "the accelerometer is untouched");
        assert_eq!([c.1[0], c.1[1]], [f.1[0], f.1[1]]);
        if (42.0..42.3).contains(&c.0) {
            assert!((f.1[2] - c.1[2] - 1.2).abs() < 1e-12, "at {}", c.0);
            spiked += 1;
        } else {
            assert_eq!(c.1[2], f.1[2], "at {}", c.0);
        }
    }
    assert_eq!(spiked, 60, "0.3 s at 200 Hz");
    assert_eq!(imu.fault_counts().gyro_spike_samples, 60);
}

#[test]
fn imu_bias_steps_jump_and_stay() {
    let step = ImuBiasStep {
        at_s: 1.0,
        gyro_rps: [0.0, 0.0, 0.02],
        accel_mps2: [0.1, 0.0, 0.0],
    };
    let faulted_settings = ImuSettings {
        bias_steps: vec![step],
        ..ImuSettings::default()
    };
    let (clean, _) = imu_samples(ImuSettings::default(), 0.0, 2.0);
    let (faulted, imu) = imu_samples(faulted_settings, 0.0, 2.0);
    for (c, f) in clean.iter().zip(&faulted) {
        let (dg, da) = (f.1[2] - c.1[2], f.2[0] - c.2[0]);
        if c.0 < 1.0 - 1e-9 {
            assert_eq!((dg, da), (0.0, 0.0), "at {}", c.0);
        } else {
            assert!(
                (dg - 0.02).abs() < 1e-12 && (da - 0.1).abs() < 1e-12,
                "at {}: {dg} {da}",
                c.0
            );
        }
    }
    assert_eq!(imu.fault_counts().bias_steps, 1);
}

#[test]
fn no_flow_over_dark_floor() {
    let world = tunnel();
    let settings = OpticalFlowSettings {
        dark_floor: vec![FloorPatch {
            center_m: [20.0, 0.0],
            radius_m: 2.0,
        }],
        ..OpticalFlowSettings::default()
    };
    let count = |x: f64| {
        let plant = plant_at([x, 0.0, 1.0]);
        let mut flow = OpticalFlow::new(settings.clone(), 1, 5).unwrap();
        let mut n = 0;
        for k in 0..400 {
            let t = k as f64 * 0.0025;
            flow.update(t, &plant, &world);
            n += std::iter::from_fn(|| flow.poll(t)).count();
        }
        (n, flow.fault_counts().dark_floor_samples)
    };
    assert_eq!(count(20.0), (0, 20), "over the dark disc: none of 20 samples");
    assert_eq!(count(21.5), (0, 20), "inside its radius");
    assert_eq!(count(23.0), (20, 0), "beyond it: every one");
}

#[test]
fn random_dark_floor_lies_on_the_path() {
    let world = tunnel();
    let settings = OpticalFlowSettings {
        dark_floor_patch_count: 5,
        ..OpticalFlowSettings::default()
    };
    let mut flow = OpticalFlow::new(settings, 9, 5).unwrap();
    flow.update(0.0, &plant_at([20.0, 0.0, 1.0]), &world);
    let discs: Vec<_> = flow.dark_floor().collect();
    assert_eq!(discs.len(), 5);
    for (c, r) in discs {
        assert_eq!(r, 1.5);
        let along = world.project_on_path([c[0], c[1], 1.0]).unwrap();
        assert!(along.off_path_m < 1e-9, "{c:?}");
    }
}

#[test]
fn latency_of_several_control_steps_on_every_sensor() {
    let world = tunnel();
    let plant = plant_at([20.0, 0.0, 1.0]);
    let latency_s = 0.15; // three control periods of 0.05 s
    let mut settings = SensorSuiteSettings::ideal();
    settings.lidar.latency_s = latency_s;
    settings.range_up.latency_s = latency_s;
    settings.range_down.latency_s = latency_s;
    settings.imu.latency_s = latency_s;
    settings.flow.latency_s = latency_s;
    let mut suite = SensorSuite::new(&settings, 1).unwrap();
    let mut first = [None; 5];
    let mut ages = Vec::new();
    for k in 0..=200 {
        let t = k as f64 * 0.0025;
        suite.update(t, &plant, &world);
        let mut seen = |i: usize, stamp: f64| {
            first[i].get_or_insert(t);
            ages.push(t - stamp);
        };
        while let Some(s) = suite.lidar.poll(t) {
            seen(0, s.stamp_s);
        }
        while let Some(s) = suite.range_up.poll(t) {
            seen(1, s.stamp_s);
        }
        while let Some(s) = suite.range_down.poll(t) {
            seen(2, s.stamp_s);
        }
        while let Some(s) = suite.imu.poll(t) {
            seen(3, s.stamp_s);
        }
        while let Some(s) = suite.flow.poll(t) {
            seen(4, s.stamp_s);
        }
    }
    for (i, t) in first.iter().enumerate() {
        let t = t.expect("every sensor delivers");
        assert!((t - latency_s).abs() < 1e-9, "sensor {i}: first at {t}");
    }
    assert!(ages.iter().all(|a| (a - latency_s).abs() < 1e-9));
}

#[test]
fn drag_and_attitude_mismatch_change_the_plant() {
    let coast = |drag_mismatch: f64| {
        let mut plant = Plant::new(
            PlantSettings {
                drag_mismatch,
                ..PlantSettings::default()
            },
            &StartPose {
                position_world_m: [0.0, 0.0, 10.0],
                yaw_rad: 0.0,
            },
            1,
        )
        .unwrap();
        let s = *plant.state();
        plant.set_state(PlantState {
            velocity_world_mps: [2.0, 0.0, 0.0],
            ..s
        });
        plant.step(&AttitudeCommand::hover(9.8), 2.0);
        plant.state().velocity_world_mps[0]
    };
    let (nominal, more, less) = (coast(1.0), coast(1.3), coast(0.7));
    assert!(
        more < nominal - 0.05 && less > nominal + 0.05,
        "{less} {nominal} {more}"
    );
    let roll_after = |f: f64| {
        let settings = PlantSettings {
            attitude_time_constant_mismatch: f,
            ..PlantSettings::default()
        };
        let mut plant = Plant::new(
            settings,
            &StartPose {
                position_world_m: [0.0; 3],
                yaw_rad: 0.0,
            },
            1,
        )
        .unwrap();
        let command = AttitudeCommand {
            roll_rad: 0.2,
            ..AttitudeCommand::hover(9.8)
        };
        plant.step(&command, 0.5); // one nominal time constant
        plant.state().roll_rad
    };
    let tau = 0.2 * (1.0 - (-1.0f64).exp());
    assert!((roll_after(1.0) - tau).abs() < 0.005, "{}", roll_after(1.0));
    assert!((roll_after(0.7) - 0.2 * (1.0 - (-1.0f64 / 0.7).exp())).abs() < 0.005);
    assert!((roll_after(1.3) - 0.2 * (1.0 - (-1.0f64 / 1.3).exp())).abs() < 0.005);
    for (key, text) in [
        ("plant.drag_mismatch", "drag_mismatch = 0.4"),
        (
            "plant.attitude_time_constant_mismatch",
            "attitude_time_constant_mismatch = 2.5",
        ),
    ] {
        let s: PlantSettings = toml::from_str(text).unwrap();
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains(key), "{e}");
    }
}
