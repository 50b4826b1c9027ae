//! Wall planes from scans (`planes_from_scan`) in hand-made worlds of wall segments: a
//! corridor, a corner pointing at the vehicle, an L bend, a T junction, a diagonal wall; and
//! property checks on random scans (every return behind a plane, at most K planes, no NaN).

use std::f64::consts::{FRAC_1_SQRT_2, PI};

use subt_core::perception::{
    classify_beam, obstacle_distances, planes_from_scan, BeamClass, ConstraintPlane, LaserScan, Levelling,
    PerceptionSettings, PlaneSet, PlanesError, MAX_WALL_PLANES,
};
use subt_core::rng::SimRng;

/// A wall segment `[x0, y0, x1, y1]` \[m\], vehicle at the origin.
type Segment = [f64; 4];

/// Range along the ray at `angle_rad` to the nearest segment (`inf` when none is hit).
fn cast(angle_rad: f64, walls: &[Segment]) -> f64 {
    let (dx, dy) = (angle_rad.cos(), angle_rad.sin());
    let mut best = f64::INFINITY;
    for &[x0, y0, x1, y1] in walls {
        let (ex, ey) = (x1 - x0, y1 - y0);
        let den = dx * ey - dy * ex;
        if den.abs() < 1e-12 {
            continue;
        }
        let t = (x0 * ey - y0 * ex) / den;
        let s = (x0 * dy - y0 * dx) / den;
        if t > 0.0 && (0.0..=1.0).contains(&s) {
            best = best.min(t);
        }
    }
    best
}

/// A full-turn scan of `n` beams from -pi, range limits [0.1, 30) m, of the world `walls`.
fn scan_of(walls: &[Segment], n: usize) -> LaserScan {
    let inc = 2.0 * PI / n as f64;
    LaserScan {
        angle_min_rad: -PI,
        angle_increment_rad: inc,
        range_min_m: 0.1,
        range_max_m: 30.0,
        ranges: (0..n)
            .map(|i| cast(-PI + i as f64 * inc, walls).min(30.0))
            .collect(),
    }
}

fn planes(scan: &LaserScan, s: &PerceptionSettings) -> PlaneSet {
    let mut set = PlaneSet::new();
    planes_from_scan(scan, s, Levelling::LEVEL, &mut set).unwrap();
    set
}

/// Points every 1 cm along every wall: none may lie inside the free region.
fn assert_walls_outside(set: &PlaneSet, walls: &[Segment]) {
    for &[x0, y0, x1, y1] in walls {
        let len = (x1 - x0).hypot(y1 - y0);
        let steps = (len / 0.01).ceil() as usize;
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            let p = [x0 + t * (x1 - x0), y0 + t * (y1 - y0), 0.0];
            assert!(
                set.free_margin_m(p) <= 1e-9,
                "wall point {p:?} is inside the free region of {set:?}"
            );
        }
    }
}

fn has_plane(set: &PlaneSet, normal: [f64; 2], distance_m: f64, tol: f64) -> bool {
    set.iter().any(|p| {
        (p.normal[0] - normal[0]).abs() < tol
            && (p.normal[1] - normal[1]).abs() < tol
            && p.normal[2] == 0.0
            && (p.distance_m - distance_m).abs() < tol
    })
}

fn settings() -> PerceptionSettings {
    PerceptionSettings::default()
}

#[test]
fn corridor_gives_two_parallel_planes() {
    let walls = [[-40.0, 1.0, 40.0, 1.0], [-40.0, -1.2, 40.0, -1.2]];
    let set = planes(&scan_of(&walls, 360), &settings());
    assert_eq!(set.len(), 2, "{set:?}");
    let [a, b] = [set.as_slice()[0], set.as_slice()[1]];
    assert!(
        (a.normal[0] * b.normal[0] + a.normal[1] * b.normal[1] + 1.0).abs() < 1e-12,
        "parallel"
    );
    assert!(has_plane(&set, [0.0, 1.0], 0.95, 1e-9));
    assert!(has_plane(&set, [0.0, -1.0], 1.15, 1e-9));
    assert_walls_outside(&set, &walls);
    // Straight ahead and behind are free (the corridor is open): the vehicle can fly along it.
    assert!(set.free_margin_m([25.0, 0.0, 0.0]) > 0.9 && set.free_margin_m([-25.0, 0.0, 0.0]) > 0.9);
}

#[test]
fn corner_pointing_at_the_vehicle_is_constrained_where_the_axes_see_nothing() {
    // A rock corner at 45 deg (the quadrant x >= 1, y >= 1), a 10 m box round it all.
    let walls = [
        [1.0, 1.0, 8.0, 1.0],
        [1.0, 1.0, 1.0, 8.0],
        [-10.0, -10.0, 10.0, -10.0],
        [10.0, -10.0, 10.0, 10.0],
        [10.0, 10.0, -10.0, 10.0],
        [-10.0, 10.0, -10.0, -10.0],
    ];
    let scan = scan_of(&walls, 360);
    let s = settings();
    let axes = obstacle_distances(&scan, None, &s).unwrap().distances_m;
    assert!(
        axes[0].unwrap() > 5.0 && axes[2].unwrap() > 5.0,
        "the paper's axes: {axes:?}"
    );
    let set = planes(&scan, &s);
    assert!(
        has_plane(&set, [FRAC_1_SQRT_2, FRAC_1_SQRT_2], 2f64.sqrt() - 0.05, 1e-9),
        "{set:?}"
    );
    assert_walls_outside(&set, &walls);
    // The corner is out of reach through every direction: straight at it, and along each axis
    // the vehicle stops before the corner's walls.
    assert!(set.free_margin_m([1.0, 1.0, 0.0]) < 0.0);
    assert!(set.free_margin_m([0.97, 0.97, 0.0]) < 0.0);
    assert!(
        set.free_margin_m([0.9, 0.9, 0.0]) > 0.0,
        "but only just: 5 cm before the tip"
    );
}

#[test]
fn l_bend_keeps_both_outer_walls_and_the_inner_corner() {
    // Corridor along +x (|y| <= 1) turning left at x in [3, 5] (up to y = 20).
    let walls = [
        [-20.0, -1.0, 5.0, -1.0],
        [5.0, -1.0, 5.0, 20.0],
        [-20.0, 1.0, 3.0, 1.0],
        [3.0, 1.0, 3.0, 20.0],
    ];
    let set = planes(&scan_of(&walls, 720), &settings());
    assert_walls_outside(&set, &walls);
    assert!(has_plane(&set, [0.0, -1.0], 0.95, 1e-9));
    assert!(
        has_plane(&set, [1.0, 0.0], 4.95, 1e-9),
        "the bend's end wall: {set:?}"
    );
    // The inner corner (3, 1) is covered, the corridor ahead up to the corner is free.
    assert!(set.free_margin_m([3.0, 1.0, 0.0]) <= 0.0);
    assert!(set.free_margin_m([2.5, 0.0, 0.0]) > 0.5);
}

#[test]
fn t_junction_opening_lets_the_vehicle_through_up_to_the_far_wall() {
    // Stem along x (|y| <= 1) from x = -10 to the cross corridor x in [5, 7], |y| <= 20.
    let walls = [
        [-10.0, -1.0, 5.0, -1.0],
        [-10.0, 1.0, 5.0, 1.0],
        [-10.0, -1.0, -10.0, 1.0],
        [5.0, 1.0, 5.0, 20.0],
        [5.0, -1.0, 5.0, -20.0],
        [7.0, -20.0, 7.0, 20.0],
        [5.0, 20.0, 7.0, 20.0],
        [5.0, -20.0, 7.0, -20.0],
    ];
    let s = settings();
    let set = planes(&scan_of(&walls, 360), &s);
    assert_walls_outside(&set, &walls);
    assert!(has_plane(&set, [0.0, 1.0], 0.95, 1e-9) && has_plane(&set, [0.0, -1.0], 0.95, 1e-9));
    assert!(has_plane(&set, [1.0, 0.0], 6.95, 1e-9), "the far wall: {set:?}");
    assert!(set.len() <= s.planes_max_walls);
    // Through the opening along the stem's axis, up to the far wall's margin.
    for x in [1.0, 4.0, 5.5, 6.5] {
        assert!(set.free_margin_m([x, 0.0, 0.0]) > 0.4, "x = {x}");
    }
    // The stem's corners (5, +-1) are not inside.
    assert!(set.free_margin_m([5.0, 1.0, 0.0]) <= 0.0 && set.free_margin_m([5.0, -1.0, 0.0]) <= 0.0);
}

#[test]
fn diagonal_wall_gets_its_own_normal() {
    // The line x + y = 2 (sqrt 2 away at 45 deg), and a second diagonal farther right.
    let walls = [[12.0, -10.0, -10.0, 12.0], [4.0, -20.0, 20.0, 4.0]];
    let set = planes(&scan_of(&walls, 360), &settings());
    assert!(
        has_plane(&set, [FRAC_1_SQRT_2, FRAC_1_SQRT_2], 2f64.sqrt() - 0.05, 1e-9),
        "{set:?}"
    );
    assert_walls_outside(&set, &walls);
}

#[test]
fn tilted_scan_is_levelled_before_the_planes() {
    // Rolled 0.3 rad: the beam to the left at r = 1 / cos(0.3) hits the wall y = 1 (vertical),
    // so the levelled point is at y = 1 exactly.
    let roll = 0.3_f64;
    let n = 360;
    let inc = 2.0 * PI / n as f64;
    let l = Levelling {
        roll_rad: roll,
        pitch_rad: 0.0,
    };
    let scan = LaserScan {
        angle_min_rad: -PI,
        angle_increment_rad: inc,
        range_min_m: 0.1,
        range_max_m: 30.0,
        ranges: (0..n)
            .map(|i| {
                let a = -PI + i as f64 * inc;
                let y_level = a.sin() * roll.cos();
                if y_level > 1e-9 {
                    1.0 / y_level
                } else {
                    f64::INFINITY
                }
            })
            .collect(),
    };
    let mut set = PlaneSet::new();
    planes_from_scan(&scan, &settings(), l, &mut set).unwrap();
    assert!(has_plane(&set, [0.0, 1.0], 0.95, 1e-9), "{set:?}");
    let unlevelled = planes(&scan, &settings());
    assert!(has_plane(&unlevelled, [0.0, 1.0], 1.0 / roll.cos() - 0.05, 1e-9));
}

#[test]
fn dropout_next_to_a_wall_is_never_free_space() {
    // A wet patch 50 deg wide on the wall y = 0.8 straight left: the beams there read no
    // return (the dropout guard bridges it: 0.75 m between its edges). Its edge returns alone
    // would leave the wall 7 cm inside the free region; the filled-in chord keeps it out.
    let walls = [[-20.0, 0.8, 20.0, 0.8]];
    let mut scan = scan_of(&walls, 360);
    for r in &mut scan.ranges[245..296] {
        *r = f64::INFINITY;
    }
    let s = settings();
    let set = planes(&scan, &s);
    assert_walls_outside(&set, &walls);
    assert!(has_plane(&set, [0.0, 1.0], 0.75, 1e-9), "{set:?}");
    // What the edges alone give: the plane through the nearest edge return.
    let mut edges_only = scan.clone();
    for r in &mut edges_only.ranges[245..296] {
        *r = f64::NAN;
    }
    let lax = PerceptionSettings {
        planes_min_valid_fraction: 0.01,
        ..s
    };
    let set = planes(&edges_only, &lax);
    assert!(set.free_margin_m([0.0, 0.8, 0.0]) > 0.05, "{set:?}");
}

#[test]
fn too_few_usable_beams_is_an_error_that_says_so() {
    let mut scan = scan_of(&[[-20.0, 1.0, 20.0, 1.0]], 100);
    for r in &mut scan.ranges[..80] {
        *r = f64::NAN;
    }
    let mut set = PlaneSet::new();
    let err = planes_from_scan(&scan, &settings(), Levelling::LEVEL, &mut set).unwrap_err();
    assert!(matches!(
        err,
        PlanesError::TooFewUsableBeams {
            usable: 20,
            beams: 100,
            ..
        }
    ));
    assert!(
        err.to_string().contains("perception.planes_min_valid_fraction"),
        "{err}"
    );
    let bad = Levelling {
        roll_rad: f64::NAN,
        pitch_rad: 0.0,
    };
    assert!(matches!(
        planes_from_scan(&scan, &settings(), bad, &mut set),
        Err(PlanesError::BadLevelling { .. })
    ));
    // Open space: no return at all is no plane, not an error.
    scan.ranges.iter_mut().for_each(|r| *r = f64::INFINITY);
    planes_from_scan(&scan, &settings(), Levelling::LEVEL, &mut set).unwrap();
    assert!(set.is_empty());
}

/// Every return of `scan` is behind some plane (exactly: `n . p >= d - 1e-9`).
fn assert_returns_covered(scan: &LaserScan, s: &PerceptionSettings, l: Levelling, set: &PlaneSet) {
    for i in 0..scan.len() {
        if let BeamClass::Return(r) = classify_beam(scan, i, s) {
            let a = scan.beam_angle_rad(i);
            let [x, y, _] = l.level([r * a.cos(), r * a.sin(), 0.0]);
            let p = [x, y, 0.0];
            assert!(set.free_margin_m(p) <= 1e-9, "beam {i} at {p:?} inside {set:?}");
        }
    }
}

#[test]
fn random_scans_have_every_return_behind_a_plane() {
    let mut rng = SimRng::new(9, 1);
    let special = [f64::NAN, f64::INFINITY, 0.0, 0.05, 30.0, f64::NEG_INFINITY];
    for case in 0..400 {
        let n = [90, 180, 360, 720, 1081][case % 5];
        let span = if case % 3 == 0 { 1.5 * PI } else { 2.0 * PI };
        let ranges: Vec<f64> = (0..n)
            .map(|_| {
                if rng.chance(0.1) {
                    special[(rng.next_u32() as usize) % special.len()]
                } else {
                    0.15 + 12.0 * rng.uniform() * rng.uniform()
                }
            })
            .collect();
        let scan = LaserScan {
            angle_min_rad: -PI + rng.uniform(),
            angle_increment_rad: span / n as f64,
            range_min_m: 0.1,
            range_max_m: 30.0,
            ranges,
        };
        let s = PerceptionSettings {
            planes_max_walls: 1 + case % MAX_WALL_PLANES,
            planes_margin_m: [0.0, 0.05, 0.3][case % 3],
            ..settings()
        };
        let l = Levelling {
            roll_rad: 0.4 * (rng.uniform() - 0.5),
            pitch_rad: 0.4 * (rng.uniform() - 0.5),
        };
        let mut set = PlaneSet::new();
        let report = planes_from_scan(&scan, &s, l, &mut set).unwrap();
        assert!(set.len() <= s.planes_max_walls && set.len() == report.walls);
        for p in &set {
            let ConstraintPlane { normal, distance_m } = *p;
            assert!(
                normal.iter().all(|v| v.is_finite()) && distance_m.is_finite(),
                "{p:?}"
            );
            assert!((normal[0].hypot(normal[1]) - 1.0).abs() < 1e-12 && normal[2] == 0.0);
        }
        assert_returns_covered(&scan, &s, l, &set);
    }
}
