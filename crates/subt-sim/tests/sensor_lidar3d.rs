//! The 3D lidar in a known box world: exact ranges without noise (level, tilted, turned),
//! perception's planes from its cloud at the box's walls, roof and floor; off by default;
//! rate, latency, range limits, dropouts, seeded noise, settings errors; no allocation.

use subt_core::perception::{planes_from_cloud, CloudScan, Levelling, PerceptionSettings, PlaneSet};
use subt_sim::plant::PlantState;
use subt_sim::sensors::{Lidar3d, Lidar3dSettings, SensorSuite, SensorSuiteSettings};
use subt_sim::world::TriangleMesh;
use subt_sim::{Plant, PlantSettings, StartPose, World};

mod support;
use support::counting_alloc::{counted, counter_is_live};

/// The box `[x0, x1] x [y0, y1] x [z0, z1]` (world frame, m), faces inwards or not: the ray
/// cast is two-sided.
const BOX: [[f64; 2]; 3] = [[-2.5, 3.0], [-1.2, 1.5], [0.55, 1.4]];

/// The vehicle's position: 0.45 m above the floor, 0.4 m below the roof.
const AT: [f64; 3] = [0.0, 0.0, 1.0];

fn box_world() -> World {
    let mut mesh = TriangleMesh::new();
    for x in BOX[0] {
        for y in BOX[1] {
            for z in BOX[2] {
                mesh.vertices_m.push([x, y, z]);
            }
        }
    }
    let v = |x: u32, y: u32, z: u32| 4 * x + 2 * y + z;
    let quads = [
        [v(0, 0, 0), v(0, 1, 0), v(0, 1, 1), v(0, 0, 1)],
        [v(1, 0, 0), v(1, 1, 0), v(1, 1, 1), v(1, 0, 1)],
        [v(0, 0, 0), v(1, 0, 0), v(1, 0, 1), v(0, 0, 1)],
        [v(0, 1, 0), v(1, 1, 0), v(1, 1, 1), v(0, 1, 1)],
        [v(0, 0, 0), v(1, 0, 0), v(1, 1, 0), v(0, 1, 0)],
        [v(0, 0, 1), v(1, 0, 1), v(1, 1, 1), v(0, 1, 1)],
    ];
    for [a, b, c, d] in quads {
        mesh.triangles.push([a, b, c]);
        mesh.triangles.push([a, c, d]);
    }
    World::from_mesh("box", mesh, None, Vec::new()).unwrap()
}

/// Range from `origin` along the unit `dir` to the inside of the box.
fn box_range(origin: [f64; 3], dir: [f64; 3]) -> f64 {
    (0..3)
        .map(|k| {
            if dir[k] > 1e-12 {
                (BOX[k][1] - origin[k]) / dir[k]
            } else if dir[k] < -1e-12 {
                (BOX[k][0] - origin[k]) / dir[k]
            } else {
                f64::INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min)
}

fn plant_at(roll: f64, pitch: f64, yaw: f64) -> Plant {
    let mut plant = Plant::new(
        PlantSettings::default(),
        &StartPose {
            position_world_m: AT,
            yaw_rad: yaw,
        },
        1,
    )
    .unwrap();
    let s = *plant.state();
    plant.set_state(PlantState {
        roll_rad: roll,
        pitch_rad: pitch,
        yaw_rad: yaw,
        ..s
    });
    plant
}

fn os0_32() -> Lidar3dSettings {
    Lidar3dSettings {
        enabled: true,
        rings: 32,
        vertical_fov_min_deg: -45.0,
        vertical_fov_max_deg: 45.0,
        columns: 1024,
        range_min_m: 0.3,
        range_max_m: 35.0,
        ..Lidar3dSettings::ideal()
    }
}

fn mat_vec(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

#[test]
fn ideal_ranges_are_exact_level_tilted_and_turned() {
    let world = box_world();
    for (roll, pitch, yaw) in [(0.0, 0.0, 0.0), (0.2, -0.15, 0.7), (-0.1, 0.3, -2.0)] {
        let plant = plant_at(roll, pitch, yaw);
        let settings = Lidar3dSettings {
            mount_offset_body_m: [0.05, -0.02, 0.08],
            ..os0_32()
        };
        let mut lidar = Lidar3d::new(settings.clone(), 1, 6).unwrap();
        lidar.update(0.0, &plant, &world);
        let sample = lidar.poll(0.0).expect("a sweep at t = 0");
        assert_eq!(sample.points_sensor_m.len(), 32 * 1024);
        let r = plant.state().r_world_body();
        let off = mat_vec(&r, settings.mount_offset_body_m);
        let origin = [AT[0] + off[0], AT[1] + off[1], AT[2] + off[2]];
        let mut worst = 0.0_f64;
        for (k, p) in sample.points_sensor_m.iter().enumerate() {
            let (ring, col) = (k / 1024, k % 1024);
            let (se, ce) = settings.ring_elevation_rad(ring).sin_cos();
            let (sa, ca) = settings.column_azimuth_rad(col).sin_cos();
            let want = box_range(origin, mat_vec(&r, [ce * ca, ce * sa, se]));
            assert!(p[0].is_finite(), "beam {k}: every beam hits the box");
            let got = (p[0] as f64).hypot(p[1] as f64).hypot(p[2] as f64);
            worst = worst.max((got - want).abs());
        }
        assert!(
            worst < 2e-5,
            "worst range error {worst} m at {roll} {pitch} {yaw}"
        );
    }
}

#[test]
fn perception_finds_the_box_in_the_cloud() {
    let world = box_world();
    let (roll, pitch) = (0.08, -0.05);
    let plant = plant_at(roll, pitch, 0.0);
    let mut lidar = Lidar3d::new(os0_32(), 1, 6).unwrap();
    lidar.update(0.0, &plant, &world);
    let sample = lidar.poll(0.0).unwrap();
    let s = PerceptionSettings::default();
    let mut red = CloudScan::new(&s);
    let mut set = PlaneSet::new();
    let l = Levelling {
        roll_rad: roll,
        pitch_rad: pitch,
    };
    let got = planes_from_cloud(&sample.cloud(), &s, l, &mut red, &mut set).unwrap();
    assert!(got.roof && got.floor, "{got:?}");
    let walls = [
        ([1.0, 0.0], 3.0),
        ([-1.0, 0.0], 2.5),
        ([0.0, 1.0], 1.5),
        ([0.0, -1.0], 1.2),
    ];
    for (n, d) in walls {
        let plane = set
            .iter()
            .find(|p| (p.normal[0] - n[0]).abs() < 0.01 && (p.normal[1] - n[1]).abs() < 0.01)
            .unwrap_or_else(|| panic!("no plane {n:?} in {set:?}"));
        assert!(
            (plane.distance_m - (d - s.planes_margin_m)).abs() < 3e-3,
            "{plane:?} vs {d}"
        );
    }
    let roof = set.iter().find(|p| p.normal == [0.0, 0.0, 1.0]).unwrap();
    let floor = set.iter().find(|p| p.is_floor()).unwrap();
    assert!((roof.distance_m - 0.4).abs() < 1e-4 && (floor.distance_m - 0.45).abs() < 1e-4);
}

#[test]
fn off_by_default_and_built_when_enabled() {
    assert!(!Lidar3dSettings::default().enabled);
    let suite = SensorSuite::new(&SensorSuiteSettings::default(), 1).unwrap();
    assert!(suite.lidar3d.is_none());
    let mut settings = SensorSuiteSettings::default();
    settings.lidar3d.enabled = true;
    let suite = SensorSuite::new(&settings, 1).unwrap();
    assert_eq!(suite.lidar3d.unwrap().settings().rings, 16);
}

#[test]
fn rate_latency_range_limits_dropouts_and_noise() {
    let world = box_world();
    let plant = plant_at(0.0, 0.0, 0.0);
    let mut lidar = Lidar3d::new(
        Lidar3dSettings {
            latency_s: 0.03,
            ..os0_32()
        },
        1,
        6,
    )
    .unwrap();
    let mut stamps = Vec::new();
    for k in 0..=100 {
        let t = k as f64 * 0.0025;
        lidar.update(t, &plant, &world);
        while let Some(s) = lidar.poll(t) {
            stamps.push((s.stamp_s, t));
        }
    }
    let stamps: Vec<(f64, f64)> = stamps
        .iter()
        .map(|&(s, t)| ((s * 1e3).round(), (t * 1e4).round()))
        .collect();
    assert_eq!(stamps, vec![(0.0, 300.0), (100.0, 1300.0), (200.0, 2300.0)]);
    // Farther than range_max, nearer than range_min: NaN.
    for (range_min_m, range_max_m) in [(0.3, 1.3), (1.3, 35.0)] {
        let mut l = Lidar3d::new(
            Lidar3dSettings {
                range_min_m,
                range_max_m,
                ..os0_32()
            },
            1,
            6,
        )
        .unwrap();
        let mut pts = Vec::new();
        l.sweep_now(&plant, &world, &mut pts);
        for p in &pts {
            if p[0].is_finite() {
                let r = (p[0] as f64).hypot(p[1] as f64).hypot(p[2] as f64);
                assert!(r >= range_min_m && r < range_max_m, "{r}");
            }
        }
        assert!(pts.iter().any(|p| p[0].is_nan()) && pts.iter().any(|p| p[0].is_finite()));
    }
    let mut all_dropped = Lidar3d::new(
        Lidar3dSettings {
            dropout_probability: 1.0,
            ..os0_32()
        },
        1,
        6,
    )
    .unwrap();
    let mut pts = Vec::new();
    all_dropped.sweep_now(&plant, &world, &mut pts);
    assert!(pts.iter().all(|p| p[0].is_nan()));
    // Noise: seeded, about its standard deviation.
    let noisy = Lidar3dSettings {
        range_noise_std_m: 0.02,
        ..os0_32()
    };
    let sweep = |seed| {
        let mut l = Lidar3d::new(noisy.clone(), seed, 6).unwrap();
        let mut pts = Vec::new();
        l.sweep_now(&plant, &world, &mut pts);
        pts
    };
    let (a, b, c) = (sweep(1), sweep(1), sweep(2));
    assert!(a.iter().zip(&b).all(|(p, q)| p == q));
    assert!(a.iter().zip(&c).any(|(p, q)| p != q));
    let mut ideal = Vec::new();
    Lidar3d::new(os0_32(), 1, 6)
        .unwrap()
        .sweep_now(&plant, &world, &mut ideal);
    let r = |p: &[f32; 3]| (p[0] as f64).hypot(p[1] as f64).hypot(p[2] as f64);
    let errs: Vec<f64> = a.iter().zip(&ideal).map(|(p, q)| r(p) - r(q)).collect();
    let std = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    assert!((std - 0.02).abs() < 0.001, "noise std {std}");
}

#[test]
fn bad_settings_name_the_field() {
    let bad = |s: Lidar3dSettings, field: &str| {
        let err = Lidar3d::new(s, 1, 6).unwrap_err().to_string();
        assert!(err.contains(field), "{err} does not name {field}");
    };
    bad(Lidar3dSettings { rings: 0, ..os0_32() }, "sensors.lidar3d.rings");
    bad(
        Lidar3dSettings {
            vertical_fov_max_deg: -50.0,
            ..os0_32()
        },
        "sensors.lidar3d.vertical_fov_max_deg",
    );
    bad(
        Lidar3dSettings {
            range_min_m: 40.0,
            ..os0_32()
        },
        "sensors.lidar3d.range_max_m",
    );
    bad(
        Lidar3dSettings {
            dropout_probability: 1.5,
            ..os0_32()
        },
        "sensors.lidar3d.dropout_probability",
    );
}

#[test]
fn sweeping_and_polling_do_not_allocate() {
    let world = box_world();
    let plant = plant_at(0.05, 0.02, 0.3);
    let mut lidar = Lidar3d::new(
        Lidar3dSettings {
            latency_s: 0.05,
            dropout_probability: 0.05,
            columns: 256,
            ..os0_32()
        },
        1,
        6,
    )
    .unwrap();
    // the first sweep in a world builds the world's triangle clusters (once per world) and
    // sizes this sensor's list of them (once per sensor and world); none after it allocates
    let mut warm = Vec::new();
    lidar.sweep_now(&plant, &world, &mut warm);
    let (sum, allocs) = counted(|| {
        let mut sum = 0.0;
        for k in 0..200 {
            let t = k as f64 * 0.0025;
            lidar.update(t, &plant, &world);
            while let Some(s) = lidar.poll(t) {
                sum += s.points_sensor_m.iter().filter(|p| p[0].is_finite()).count() as f64;
            }
        }
        sum
    });
    assert!(sum > 0.0 && counter_is_live());
    assert_eq!(allocs, 0);
}

#[test]
fn scenarios_turn_it_on_with_one_key() {
    use subt_sim::runner::shipped_scenario;
    let text = subt_sim::runner::SHIPPED_SCENARIOS[0].1;
    let on = format!("{text}\n[sensors.lidar3d]\nenabled = true\nrings = 32\n");
    let base = shipped_scenario(subt_sim::runner::SHIPPED_SCENARIOS[0].0).unwrap();
    assert!(!base.sensors.lidar3d.enabled);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let parsed = subt_sim::runner::Scenario::from_toml_str(
        &on,
        "on",
        "on.toml",
        &dir,
        &subt_core::Settings::default(),
    )
    .unwrap();
    assert!(parsed.sensors.lidar3d.enabled);
    assert_eq!(
        (parsed.sensors.lidar3d.rings, parsed.sensors.lidar3d.columns),
        (32, 1800)
    );
    let bad = format!("{text}\n[sensors.lidar3d]\nrngs = 32\n");
    let err = subt_sim::runner::Scenario::from_toml_str(
        &bad,
        "bad",
        "bad.toml",
        &dir,
        &subt_core::Settings::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("rngs"), "{err}");
}
