//! Perception on hand-made scans: one test per rule of `PerceptionSettings`, and the
//! geometry (beam counts, spans, angle_min, sectors not covered).

use std::f64::consts::PI;

use subt_core::heading::free_direction;
use subt_core::perception::{
    obstacle_distances, LaserScan, ObstacleDistances, PerceptionSettings, RangeReading, ReadingMeaning,
    ScanError, SectorProjection,
};

const X_PLUS: usize = 0;
const X_MINUS: usize = 1;
const Y_PLUS: usize = 2;
const Y_MINUS: usize = 3;
const Z_PLUS: usize = 4;

/// Range along a ray at `angle_rad` from the centre of a box whose walls are `front`,
/// `back`, `left` and `right` metres away.
fn box_range(angle_rad: f64, [front, back, left, right]: [f64; 4]) -> f64 {
    let (c, s) = (angle_rad.cos(), angle_rad.sin());
    let tx = if c > 1e-12 {
        front / c
    } else if c < -1e-12 {
        back / -c
    } else {
        f64::INFINITY
    };
    let ty = if s > 1e-12 {
        left / s
    } else if s < -1e-12 {
        right / -s
    } else {
        f64::INFINITY
    };
    tx.min(ty)
}

/// A scan of `n` beams from `angle_min_deg` every `inc_deg`, range limits [0.1, 30) m.
fn scan_with(n: usize, angle_min_deg: f64, inc_deg: f64, range: impl Fn(f64) -> f64) -> LaserScan {
    let (a0, inc) = (angle_min_deg.to_radians(), inc_deg.to_radians());
    LaserScan {
        angle_min_rad: a0,
        angle_increment_rad: inc,
        range_min_m: 0.1,
        range_max_m: 30.0,
        ranges: (0..n).map(|i| range(a0 + i as f64 * inc)).collect(),
    }
}

const ROOM: [f64; 4] = [4.0, 3.0, 1.5, 2.0];

fn room_scan(n: usize, angle_min_deg: f64, inc_deg: f64) -> LaserScan {
    scan_with(n, angle_min_deg, inc_deg, |a| box_range(a, ROOM))
}

fn distances(scan: &LaserScan) -> ObstacleDistances {
    obstacle_distances(scan, None, &PerceptionSettings::default()).unwrap()
}

fn assert_near(got: Option<f64>, want: f64, what: &str) {
    let got = got.unwrap_or_else(|| panic!("{what}: unknown, expected {want}"));
    assert!((got - want).abs() < 1e-9, "{what}: {got} != {want}");
}

fn assert_room(d: &ObstacleDistances, what: &str) {
    assert_near(d.distances_m[X_PLUS], ROOM[0], &format!("{what} x+"));
    assert_near(d.distances_m[X_MINUS], ROOM[1], &format!("{what} x-"));
    assert_near(d.distances_m[Y_PLUS], ROOM[2], &format!("{what} y+"));
    assert_near(d.distances_m[Y_MINUS], ROOM[3], &format!("{what} y-"));
    assert_eq!(d.distances_m[Z_PLUS], None, "{what}: no upward sensor");
}

#[test]
fn box_room_with_360_beams_gives_the_four_walls() {
    let d = distances(&room_scan(360, -180.0, 1.0));
    assert_room(&d, "360 beams");
    for axis in 0..4 {
        assert_eq!(
            d.beams[axis].valid(),
            41,
            "41 beams within +-20 deg: {:?}",
            d.beams[axis]
        );
        assert_eq!(d.beams[axis].skipped(), 0);
    }
}

#[test]
fn any_beam_count_span_start_and_direction() {
    let cases = [
        (180, -180.0, 2.0),   // 180 beams over 360 deg
        (720, -180.0, 0.5),   // 720 beams over 360 deg
        (720, 0.0, 0.5),      // starting at body x, angles up to 2 pi
        (360, 70.7, 1.0),     // no beam exactly on an axis
        (360, 179.0, -1.0),   // clockwise sweep
        (1440, -720.0, 0.25), // angle_min far outside [-pi, pi)
        (1081, -135.0, 0.25), // a 270 deg Hokuyo: the rear is not covered
    ];
    for (n, a0, inc) in cases {
        let d = distances(&room_scan(n, a0, inc));
        let what = format!("{n} beams from {a0} deg every {inc} deg");
        if n == 1081 {
            assert_near(d.distances_m[X_PLUS], ROOM[0], &what);
            assert_near(d.distances_m[Y_PLUS], ROOM[2], &what);
            assert_near(d.distances_m[Y_MINUS], ROOM[3], &what);
            assert_eq!(d.distances_m[X_MINUS], None, "{what}: the rear is not covered");
        } else {
            assert_room(&d, &what);
        }
    }
}

#[test]
fn a_180_deg_scan_has_no_rear_and_half_side_sectors() {
    // CARMEN/SICK geometry: beam i at -90 + i deg, i = 0..179.
    let d = distances(&room_scan(180, -90.0, 1.0));
    assert_eq!(d.distances_m[X_MINUS], None);
    assert_eq!(d.beams[X_MINUS].valid() + d.beams[X_MINUS].skipped(), 0);
    assert_near(d.distances_m[X_PLUS], ROOM[0], "x+");
    assert_near(d.distances_m[Y_PLUS], ROOM[2], "y+");
    assert_near(d.distances_m[Y_MINUS], ROOM[3], "y-");
    assert_eq!(d.beams[Y_PLUS].valid(), 20, "70..89 deg");
    assert_eq!(d.beams[Y_MINUS].valid(), 21, "-90..-70 deg");
    // A 60 deg field of view covers only x+.
    let d = distances(&room_scan(61, -30.0, 1.0));
    assert_near(d.distances_m[X_PLUS], ROOM[0], "x+");
    assert_eq!(d.distances_m[1..], [None; 4]);
}

#[test]
fn side_walls_do_not_shorten_x_plus_in_a_corridor() {
    // A corridor 2.4 m wide, open ahead within range: x+ is free to range_max.
    let corridor = [f64::INFINITY, f64::INFINITY, 1.2, 1.2];
    let sc = scan_with(360, -180.0, 1.0, |a| box_range(a, corridor).min(f64::INFINITY));
    let d = distances(&sc);
    assert_near(d.distances_m[X_PLUS], 30.0, "x+");
    assert_near(d.distances_m[Y_PLUS], 1.2, "y+");
    // Without the strip (pure sector minimum) the side walls at 20 deg would give
    // 1.2 / tan(20 deg) = 3.3 m.
    let no_strip = PerceptionSettings {
        swept_half_width_m: f64::INFINITY,
        ..PerceptionSettings::default()
    };
    let d = obstacle_distances(&sc, None, &no_strip).unwrap();
    assert_near(
        d.distances_m[X_PLUS],
        1.2 / 20f64.to_radians().tan(),
        "x+ without strip",
    );
    // A wall 0.4 m to the side is in the strip: x+ sees it.
    let hugging = [f64::INFINITY, f64::INFINITY, 2.0, 0.4];
    let d = distances(&scan_with(360, -180.0, 1.0, |a| box_range(a, hugging)));
    assert_near(
        d.distances_m[X_PLUS],
        0.4 / 20f64.to_radians().tan(),
        "x+ hugging the right wall",
    );
}

#[test]
fn inf_is_free_up_to_range_max_never_zero() {
    let sc = scan_with(360, -180.0, 1.0, |_| f64::INFINITY);
    let d = distances(&sc);
    for axis in 0..4 {
        assert_near(d.distances_m[axis], 30.0, "all inf");
        assert_eq!(d.beams[axis].no_returns, 41);
    }
    let psi = free_direction(&sc, &PerceptionSettings::default())
        .unwrap()
        .psi_rad
        .unwrap();
    assert!(psi.abs() < 1e-12, "{psi}");
}

#[test]
fn nan_is_invalid_unknown_not_zero_not_free() {
    let d = distances(&scan_with(360, -180.0, 1.0, |_| f64::NAN));
    assert_eq!(d.distances_m, [None; 5]);
    for axis in 0..4 {
        assert_eq!(d.beams[axis].invalid, 41);
    }
    // NaN beams among returns change nothing.
    let sc = scan_with(360, -180.0, 1.0, |a| {
        if (a.to_degrees().round() as i64) % 2 == 0 {
            f64::NAN
        } else {
            box_range(a, ROOM)
        }
    });
    let d = distances(&sc);
    assert_near(d.distances_m[X_PLUS], ROOM[0], "x+ with NaN every other beam");
}

#[test]
fn zero_is_invalid_by_default_or_no_return_when_set() {
    // The front sector reads 0 everywhere: unknown, not a wall at 0 m.
    let sc = scan_with(360, -180.0, 1.0, |a| {
        if a.cos() > 0.9 {
            0.0
        } else {
            box_range(a, ROOM)
        }
    });
    let d = distances(&sc);
    assert_eq!(d.distances_m[X_PLUS], None);
    assert_eq!(d.beams[X_PLUS].invalid, 41);
    // A sensor that writes 0 for no return.
    let zero_free = PerceptionSettings {
        zero_reading: ReadingMeaning::NoReturn,
        ..PerceptionSettings::default()
    };
    let d = obstacle_distances(&sc, None, &zero_free).unwrap();
    assert_near(d.distances_m[X_PLUS], 30.0, "0 = no return");
    // Negative readings are always invalid.
    let d = distances(&scan_with(360, -180.0, 1.0, |_| -1.0));
    assert_eq!(d.distances_m, [None; 5]);
}

#[test]
fn below_range_min_is_invalid_or_a_return_at_range_min() {
    let sc = scan_with(360, -180.0, 1.0, |_| 0.05);
    assert_eq!(distances(&sc).distances_m, [None; 5]);
    let too_close = PerceptionSettings {
        below_range_min_reading: ReadingMeaning::ReturnAtRangeMin,
        negative_infinity_reading: ReadingMeaning::ReturnAtRangeMin,
        ..PerceptionSettings::default()
    };
    let d = obstacle_distances(&sc, None, &too_close).unwrap();
    // The nearest in the strip: 0.1 m at 20 deg off the axis, projected.
    assert_near(
        d.distances_m[X_PLUS],
        0.1 * 20f64.to_radians().cos(),
        "too close = at range_min",
    );
    let sc = scan_with(360, -180.0, 1.0, |_| f64::NEG_INFINITY);
    assert_eq!(distances(&sc).distances_m, [None; 5], "-inf invalid by default");
    let d = obstacle_distances(&sc, None, &too_close).unwrap();
    assert_near(
        d.distances_m[Y_MINUS],
        0.1 * 20f64.to_radians().cos(),
        "-inf = too close",
    );
}

#[test]
fn at_or_above_range_max_is_no_return() {
    for r in [30.0, 30.5, 81.83, 1e9] {
        let d = distances(&scan_with(360, -180.0, 1.0, |_| r));
        assert_near(d.distances_m[X_PLUS], 30.0, &format!("reading {r}"));
        assert_eq!(d.beams[X_PLUS].no_returns, 41);
    }
    let strict = PerceptionSettings {
        at_or_above_range_max_reading: ReadingMeaning::Invalid,
        ..PerceptionSettings::default()
    };
    let d = obstacle_distances(&scan_with(360, -180.0, 1.0, |_| 30.0), None, &strict).unwrap();
    assert_eq!(d.distances_m, [None; 5]);
}

#[test]
fn dropout_on_a_wall_ahead_does_not_free_the_sector() {
    // Wall 2 m ahead; a wet patch (no return) over +-14 deg, the strip's whole width there
    // (at 15 deg a beam hits the wall 2 tan(15 deg) = 0.54 m off the axis, outside it).
    let sc = scan_with(360, -180.0, 1.0, |a| {
        if a.to_degrees().abs() < 14.5 {
            f64::INFINITY
        } else {
            box_range(a, [2.0, 3.0, 5.0, 5.0])
        }
    });
    let d = distances(&sc);
    let x_plus = d.distances_m[X_PLUS].unwrap();
    assert!(
        x_plus > 1.0 && x_plus < 2.0,
        "x+ = {x_plus}: a safe lower bound, not free"
    );
    assert_near(
        Some(x_plus),
        0.5 / 15f64.to_radians().tan(),
        "where the 15 deg beam leaves the strip",
    );
    assert_eq!(d.beams[X_PLUS].dropouts, 29);
    // Without the guard the same scan would read free space ahead.
    let no_guard = PerceptionSettings {
        dropout_guard_deg: 0.0,
        dropout_max_gap_m: 0.0,
        ..PerceptionSettings::default()
    };
    let d = obstacle_distances(&sc, None, &no_guard).unwrap();
    assert_near(d.distances_m[X_PLUS], 30.0, "x+ without the guard");
}

#[test]
fn dropout_between_beams_that_see_a_side_wall_at_1_2_m() {
    let sc = scan_with(360, -180.0, 1.0, |a| {
        let off_left = (a.to_degrees() - 90.0).abs();
        if off_left < 5.5 || (a.to_degrees() - 100.0).abs() < 0.5 {
            f64::INFINITY
        } else {
            box_range(a, [10.0, 10.0, 1.2, 1.5])
        }
    });
    let d = distances(&sc);
    assert_near(d.distances_m[Y_PLUS], 1.2, "y+");
    assert_eq!(d.beams[Y_PLUS].dropouts, 12, "{:?}", d.beams[Y_PLUS]);
    assert_eq!(d.beams[Y_PLUS].no_returns, 0);
    // Left free direction is not inflated by the dropouts: same as a scan without them.
    let clean = scan_with(360, -180.0, 1.0, |a| box_range(a, [10.0, 10.0, 1.2, 1.5]));
    let psi = |s: &LaserScan| {
        free_direction(s, &PerceptionSettings::default())
            .unwrap()
            .psi_rad
            .unwrap()
    };
    assert!(psi(&sc) <= psi(&clean) + 1e-12);
}

#[test]
fn a_real_side_opening_stays_free() {
    // Corridor with walls at 1.2 m and a 2 m wide opening on the left (x in [-1, 1]).
    let sc = scan_with(360, -180.0, 1.0, |a| {
        let r = box_range(a, [30.0, 30.0, 1.2, 1.2]);
        let (x, y) = (r * a.cos(), r * a.sin());
        if y > 0.0 && x.abs() < 1.0 {
            f64::INFINITY
        } else {
            r
        }
    });
    let d = distances(&sc);
    assert_near(d.distances_m[Y_PLUS], 30.0, "y+ through the opening");
    assert_near(d.distances_m[Y_MINUS], 1.2, "y-");
    assert!(
        free_direction(&sc, &PerceptionSettings::default())
            .unwrap()
            .psi_rad
            .unwrap()
            > 0.0
    );
}

#[test]
fn raw_ranges_are_never_shorter_than_projected() {
    let sc = room_scan(360, 70.7, 1.0);
    let raw = PerceptionSettings {
        projection: SectorProjection::Raw,
        ..PerceptionSettings::default()
    };
    let p = distances(&sc);
    let r = obstacle_distances(&sc, None, &raw).unwrap();
    for axis in 0..4 {
        let (p, r) = (p.distances_m[axis].unwrap(), r.distances_m[axis].unwrap());
        assert!(
            r >= p && r < p / 20f64.to_radians().cos() + 1e-9,
            "axis {axis}: raw {r}, projected {p}"
        );
    }
}

#[test]
fn upward_reading_gives_z_plus() {
    let sc = room_scan(360, -180.0, 1.0);
    let up = |range_m| RangeReading {
        range_m,
        range_min_m: 0.1,
        range_max_m: 8.0,
    };
    let z = |r: f64| {
        obstacle_distances(&sc, Some(&up(r)), &PerceptionSettings::default())
            .unwrap()
            .distances_m[Z_PLUS]
    };
    assert_eq!(z(2.5), Some(2.5));
    assert_eq!(z(f64::INFINITY), Some(8.0));
    assert_eq!(z(8.0), Some(8.0));
    assert_eq!(z(f64::NAN), None);
    assert_eq!(z(0.0), None);
    assert_eq!(z(0.05), None);
    let bad = RangeReading {
        range_min_m: 1.0,
        ..up(2.0)
    };
    assert!(matches!(
        obstacle_distances(
            &sc,
            Some(&RangeReading {
                range_max_m: 0.5,
                ..bad
            }),
            &PerceptionSettings::default()
        ),
        Err(ScanError::BadUpwardRangeLimits { .. })
    ));
}

#[test]
fn malformed_scans_are_errors_not_panics() {
    let good = room_scan(360, -180.0, 1.0);
    let s = PerceptionSettings::default();
    let cases = [
        LaserScan {
            ranges: vec![],
            ..good.clone()
        },
        LaserScan {
            angle_increment_rad: f64::NAN,
            ..good.clone()
        },
        LaserScan {
            angle_increment_rad: 0.0,
            ..good.clone()
        },
        LaserScan {
            angle_min_rad: f64::INFINITY,
            ..good.clone()
        },
        LaserScan {
            range_max_m: f64::NAN,
            ..good.clone()
        },
        LaserScan {
            range_max_m: 0.1,
            ..good.clone()
        },
        LaserScan {
            range_min_m: -1.0,
            ..good.clone()
        },
    ];
    for sc in &cases {
        assert!(obstacle_distances(sc, None, &s).is_err(), "{sc:?}");
        assert!(free_direction(sc, &s).is_err());
    }
    assert_eq!(obstacle_distances(&cases[0], None, &s), Err(ScanError::NoBeams));
}

#[test]
fn random_scans_never_panic_and_stay_in_range() {
    // A small LCG: reproducible, no dependency.
    let mut seed: u64 = 0x2545_F491_4F6C_DD1D;
    let mut next = move || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let s = PerceptionSettings::default();
    for _ in 0..300 {
        let n = 1 + (next() * 800.0) as usize;
        let inc = (next() - 0.5) * 2.0 * (2.0 * PI / n as f64) * 1.5;
        let inc = if inc == 0.0 { 0.01 } else { inc };
        let mut sc = LaserScan {
            angle_min_rad: (next() - 0.5) * 20.0,
            angle_increment_rad: inc,
            range_min_m: next() * 0.3,
            range_max_m: 1.0 + next() * 50.0,
            ranges: Vec::with_capacity(n),
        };
        for _ in 0..n {
            let u = next();
            sc.ranges.push(match (u * 10.0) as u32 {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => 0.0,
                3 => sc.range_max_m,
                4 => f64::NEG_INFINITY,
                _ => next() * sc.range_max_m * 1.1,
            });
        }
        let d = obstacle_distances(&sc, None, &s).unwrap();
        for dist in d.distances_m.iter().flatten() {
            assert!(
                dist.is_finite() && *dist >= 0.0 && *dist <= sc.range_max_m,
                "{dist} in {sc:?}"
            );
        }
        let fd = free_direction(&sc, &s).unwrap();
        if let Some(psi) = fd.psi_rad {
            assert!(psi.abs() <= PI / 2.0 + 1e-12);
        }
    }
}
