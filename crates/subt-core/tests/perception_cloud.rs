//! Point clouds of an OS0-32-like sensor (32 rings over +-45 deg, 1024 columns) in a box
//! world, reduced by `cloud_to_scan` / `planes_from_cloud`: the walls, roof and floor come out
//! where they are, levelling undoes the tilt (and its sign matters), the band's limits hold,
//! NaN and zero points are ignored, an empty cloud is a clear error, and nothing allocates.

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

use subt_core::perception::{
    cloud_to_scan, planes_from_cloud, CloudError, CloudScan, Levelling, PerceptionSettings, PlaneSet,
    PointCloud,
};

/// A box round the vehicle: distances to the walls `[x+, x-, y+, y-]`, the roof and the floor.
#[derive(Clone, Copy)]
struct BoxWorld {
    walls_m: [f64; 4],
    roof_m: f64,
    floor_m: f64,
}

impl BoxWorld {
    /// Range along a levelled unit direction `d` from the origin.
    fn cast(&self, d: [f64; 3]) -> f64 {
        let [xp, xm, yp, ym] = self.walls_m;
        let t = |dist: f64, c: f64| if c > 1e-12 { dist / c } else { f64::INFINITY };
        [
            t(xp, d[0]),
            t(xm, -d[0]),
            t(yp, d[1]),
            t(ym, -d[1]),
            t(self.roof_m, d[2]),
            t(self.floor_m, -d[2]),
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min)
    }
}

/// A 32 x 1024 cloud of `world` from a sensor at the body origin, tilted by `tilt`, with
/// range limit `range_max_m` (farther: NaN, like a no-return).
fn os0_cloud(world: &BoxWorld, tilt: Levelling, range_max_m: f64) -> Vec<[f32; 3]> {
    let mut pts = Vec::with_capacity(32 * 1024);
    for ring in 0..32 {
        let el = (-45.0 + 90.0 * ring as f64 / 31.0).to_radians();
        for col in 0..1024 {
            let az = (col as f64 + 0.5) * std::f64::consts::TAU / 1024.0;
            // The ray in the sensor (body) frame, and in the levelled frame for the cast.
            let body = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
            let level = tilt.level(body);
            let r = world.cast(level);
            if r < range_max_m {
                pts.push([(r * body[0]) as f32, (r * body[1]) as f32, (r * body[2]) as f32]);
            } else {
                pts.push([f32::NAN; 3]);
            }
        }
    }
    pts
}

const WORLD: BoxWorld = BoxWorld {
    walls_m: [3.0, 2.5, 1.5, 1.2],
    roof_m: 0.4,
    floor_m: 0.45,
};

fn cloud(points: &[[f32; 3]]) -> PointCloud<'_> {
    PointCloud {
        points_m: points,
        sensor_offset_m: [0.0; 3],
        range_max_m: 30.0,
    }
}

fn wall(set: &PlaneSet, normal: [f64; 2]) -> Option<f64> {
    set.iter()
        .find(|p| {
            (p.normal[0] - normal[0]).abs() < 0.01
                && (p.normal[1] - normal[1]).abs() < 0.01
                && p.normal[2] == 0.0
        })
        .map(|p| p.distance_m)
}

fn check_box_planes(set: &PlaneSet, world: &BoxWorld, margin_m: f64) {
    let [xp, xm, yp, ym] = world.walls_m;
    for (n, d) in [
        ([1.0, 0.0], xp),
        ([-1.0, 0.0], xm),
        ([0.0, 1.0], yp),
        ([0.0, -1.0], ym),
    ] {
        let got = wall(set, n).unwrap_or_else(|| panic!("no wall plane {n:?} in {set:?}"));
        assert!((got - (d - margin_m)).abs() < 2e-3, "wall {n:?}: {got} vs {d}");
    }
    let roof = set.iter().find(|p| p.normal == [0.0, 0.0, 1.0]).expect("roof");
    let floor = set.iter().find(|p| p.is_floor()).expect("floor");
    assert!((roof.distance_m - world.roof_m).abs() < 1e-5, "{roof:?}");
    assert!((floor.distance_m - world.floor_m).abs() < 1e-5, "{floor:?}");
}

#[test]
fn box_world_gives_its_walls_roof_and_floor() {
    let s = PerceptionSettings::default();
    let pts = os0_cloud(&WORLD, Levelling::LEVEL, 30.0);
    let mut red = CloudScan::new(&s);
    let mut set = PlaneSet::new();
    let r = planes_from_cloud(&cloud(&pts), &s, Levelling::LEVEL, &mut red, &mut set).unwrap();
    assert!(r.roof && r.floor);
    check_box_planes(&set, &WORLD, s.planes_margin_m);
    assert_eq!(red.scan.len(), 360);
    assert!(red.band_points > 0 && red.valid_points == pts.len());
}

#[test]
fn levelling_undoes_the_tilt_and_its_sign_matters() {
    let s = PerceptionSettings::default();
    for tilt in [
        Levelling {
            roll_rad: 0.0,
            pitch_rad: 0.25,
        },
        Levelling {
            roll_rad: -0.2,
            pitch_rad: 0.1,
        },
    ] {
        let pts = os0_cloud(&WORLD, tilt, 30.0);
        let mut red = CloudScan::new(&s);
        let mut set = PlaneSet::new();
        planes_from_cloud(&cloud(&pts), &s, tilt, &mut red, &mut set).unwrap();
        check_box_planes(&set, &WORLD, s.planes_margin_m);
        // Unlevelled, or levelled the wrong way, the floor and roof leak into the band.
        for wrong in [
            Levelling::LEVEL,
            Levelling {
                roll_rad: -tilt.roll_rad,
                pitch_rad: -tilt.pitch_rad,
            },
        ] {
            planes_from_cloud(&cloud(&pts), &s, wrong, &mut red, &mut set).unwrap();
            let near = set
                .iter()
                .filter(|p| p.normal[2] == 0.0)
                .map(|p| p.distance_m)
                .fold(f64::INFINITY, f64::min);
            assert!(
                near < 1.0,
                "tilt {tilt:?} levelled by {wrong:?}: nearest wall {near}"
            );
        }
    }
}

#[test]
fn band_limits_and_footprint() {
    let s = PerceptionSettings::default();
    let mut red = CloudScan::new(&s);
    // In the band (z = 0.29), just above it (0.31) beside the vehicle and inside the
    // footprint, just below it (-0.31) inside the footprint.
    let pts = [
        [2.0, 0.0, 0.29],
        [0.0, 1.0, 0.31],
        [0.2, 0.2, 0.31],
        [0.3, 0.0, -0.31],
        [0.0, -1.0, -0.9],
    ];
    cloud_to_scan(&cloud(&pts), &s, Levelling::LEVEL, &mut red).unwrap();
    let returns: Vec<(usize, f64)> = red
        .scan
        .ranges
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, r)| r.is_finite())
        .collect();
    assert_eq!(returns.len(), 1, "{returns:?}");
    let (k, r) = returns[0];
    assert_eq!(k, 180, "azimuth 0 is the bin [0, 1) deg");
    // the scan's beam k is at the centre of bin k: beam 180 at +0.5 deg
    let beam_rad = red.scan.angle_min_rad + k as f64 * red.scan.angle_increment_rad;
    assert!((beam_rad - 0.5_f64.to_radians()).abs() < 1e-12, "{beam_rad}");
    assert!((r - 2.0).abs() < 1e-6);
    assert!((red.roof.unwrap().distance_m - 0.31).abs() < 1e-6);
    assert!((red.floor.unwrap().distance_m - 0.31).abs() < 1e-6);
    assert_eq!((red.valid_points, red.band_points), (5, 1));
    // A sensor mounted 0.35 m up: the band point is now above the band.
    let high = PointCloud {
        sensor_offset_m: [0.0, 0.0, 0.35],
        ..cloud(&pts[..1])
    };
    cloud_to_scan(&high, &s, Levelling::LEVEL, &mut red).unwrap();
    assert!(red.scan.ranges.iter().all(|r| r.is_infinite()) && red.band_points == 0);
}

#[test]
fn points_beside_the_footprint_are_neither_roof_nor_floor() {
    // footprint radius 0.5 m (default): roof and floor from the points over and under it
    // only, however near the ones beside it are
    let s = PerceptionSettings::default();
    assert_eq!(s.cloud_footprint_radius_m, 0.5);
    let mut red = CloudScan::new(&s);
    let pts = [
        [0.2, 0.2, 0.5],
        [0.0, 0.9, 0.31],
        [0.3, 0.0, -0.6],
        [0.9, 0.0, -0.35],
    ];
    cloud_to_scan(&cloud(&pts), &s, Levelling::LEVEL, &mut red).unwrap();
    assert!((red.roof.unwrap().distance_m - 0.5).abs() < 1e-6);
    assert!((red.floor.unwrap().distance_m - 0.6).abs() < 1e-6);
}

#[test]
fn a_sideways_sensor_offset_moves_the_points_into_the_body_frame() {
    // a sensor 0.5 m to the left of the body centre sees a point 1 m ahead of it: in the body
    // frame it is at (1, 0.5), azimuth 26.6 deg (bin 206), 1.118 m away
    let s = PerceptionSettings::default();
    let mut red = CloudScan::new(&s);
    let pts = [[1.0, 0.0, 0.0]];
    let left = PointCloud {
        sensor_offset_m: [0.0, 0.5, 0.0],
        ..cloud(&pts)
    };
    cloud_to_scan(&left, &s, Levelling::LEVEL, &mut red).unwrap();
    let returns: Vec<usize> = (0..360).filter(|&k| red.scan.ranges[k].is_finite()).collect();
    assert_eq!(returns, vec![206]);
    assert!((red.scan.ranges[206] - 1.25_f64.sqrt()).abs() < 1e-6);
}

#[test]
fn nan_zero_and_far_points_are_ignored_and_empty_is_an_error() {
    let s = PerceptionSettings::default();
    let mut red = CloudScan::new(&s);
    let pts = [
        [f32::NAN, 0.0, 0.0],
        [0.0; 3],
        [50.0, 0.0, 0.0],
        [0.0, 1.5, 0.0],
        [f32::INFINITY, 0.0, 0.0],
        [0.0, -25.0, 0.1],
    ];
    cloud_to_scan(&cloud(&pts), &s, Levelling::LEVEL, &mut red).unwrap();
    // beyond range_max_m (30 m) ignored, 25 m kept
    assert_eq!(red.valid_points, 2);
    assert_eq!(red.scan.ranges.iter().filter(|r| r.is_finite()).count(), 2);
    assert!(
        (red.scan.ranges[90] - 25.0).abs() < 1e-5,
        "{}",
        red.scan.ranges[90]
    );
    assert_eq!(
        cloud_to_scan(&cloud(&[]), &s, Levelling::LEVEL, &mut red),
        Err(CloudError::Empty)
    );
    let err = cloud_to_scan(&cloud(&pts[..2]), &s, Levelling::LEVEL, &mut red).unwrap_err();
    assert_eq!(err, CloudError::NoValidPoints { points: 2 });
    assert!(err.to_string().contains("no valid point among 2"), "{err}");
    // range_max_m must be finite and above cloud_range_min_m
    for range_max_m in [
        f64::NAN,
        f64::INFINITY,
        s.cloud_range_min_m,
        0.5 * s.cloud_range_min_m,
    ] {
        let bad = PointCloud {
            range_max_m,
            ..cloud(&pts)
        };
        assert!(
            matches!(
                cloud_to_scan(&bad, &s, Levelling::LEVEL, &mut red),
                Err(CloudError::BadRangeMax(_))
            ),
            "range_max_m = {range_max_m}"
        );
    }
    let nan_tilt = Levelling {
        roll_rad: 0.0,
        pitch_rad: f64::NAN,
    };
    assert!(matches!(
        cloud_to_scan(&cloud(&pts), &s, nan_tilt, &mut red),
        Err(CloudError::BadLevelling { .. })
    ));
}

#[test]
fn reduction_and_planes_do_not_allocate() {
    let s = PerceptionSettings::default();
    let pts = os0_cloud(&WORLD, Levelling::LEVEL, 30.0);
    let mut red = CloudScan::new(&s);
    let mut set = PlaneSet::new();
    let tilt = Levelling {
        roll_rad: 0.05,
        pitch_rad: 0.02,
    };
    let (sum, allocs) = counting_alloc::counted(|| {
        let mut sum = 0.0;
        for _ in 0..5 {
            planes_from_cloud(&cloud(&pts), &s, tilt, &mut red, &mut set).unwrap();
            sum += set.iter().map(|p| p.distance_m).sum::<f64>();
        }
        sum
    });
    assert!(sum.is_finite() && counting_alloc::counter_is_live());
    assert_eq!(allocs, 0);
}

#[test]
fn random_clouds_keep_every_band_point_out_of_the_free_region() {
    use subt_core::rng::SimRng;
    let s = PerceptionSettings::default();
    let mut rng = SimRng::new(9, 3);
    let mut red = CloudScan::new(&s);
    let mut set = PlaneSet::new();
    let half_bin = std::f64::consts::PI / s.cloud_bins as f64;
    for case in 0..200 {
        let pts: Vec<[f32; 3]> = (0..2000)
            .map(|_| {
                if rng.chance(0.05) {
                    return [f32::NAN; 3];
                }
                let r = 0.3 + 8.0 * rng.uniform() * rng.uniform();
                let az = std::f64::consts::TAU * rng.uniform();
                let el = 1.4 * (rng.uniform() - 0.5);
                [
                    (r * el.cos() * az.cos()) as f32,
                    (r * el.cos() * az.sin()) as f32,
                    (r * el.sin()) as f32,
                ]
            })
            .collect();
        let tilt = Levelling {
            roll_rad: 0.3 * (rng.uniform() - 0.5),
            pitch_rad: 0.3 * (rng.uniform() - 0.5),
        };
        let c = PointCloud {
            sensor_offset_m: [0.02, 0.0, 0.05 * (case % 3) as f64],
            ..cloud(&pts)
        };
        planes_from_cloud(&c, &s, tilt, &mut red, &mut set).unwrap();
        assert!(set.len() <= subt_core::perception::K_MAX);
        assert!(set
            .iter()
            .all(|p| p.distance_m.is_finite() && p.normal.iter().all(|v| v.is_finite())));
        for p in &pts {
            let b = [
                p[0] as f64 + c.sensor_offset_m[0],
                p[1] as f64,
                p[2] as f64 + c.sensor_offset_m[2],
            ];
            let r_sensor = (p[0] as f64).hypot(p[1] as f64).hypot(p[2] as f64);
            if r_sensor.is_nan() || r_sensor < s.cloud_range_min_m {
                continue;
            }
            let [x, y, z] = tilt.level(b);
            let h = x.hypot(y);
            let in_band = z >= s.cloud_band_min_z_m && z <= s.cloud_band_max_z_m;
            let in_footprint = h <= s.cloud_footprint_radius_m;
            if in_band || in_footprint {
                // A band point sits up to half a bin beside its bin's beam, so up to
                // `2 h sin(half_bin / 2)` inside a plane that dropped the beam (`cloud_to_scan`).
                let tol = if in_band {
                    2.0 * h * (0.5 * half_bin).sin() + 1e-6
                } else {
                    1e-6
                };
                let margin = set.free_margin_m([x, y, z]);
                assert!(
                    margin <= tol,
                    "case {case}: point {:?} inside by {margin}",
                    [x, y, z]
                );
            }
        }
    }
}
