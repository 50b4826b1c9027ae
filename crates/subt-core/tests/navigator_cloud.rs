//! The navigator with a 3D lidar's cloud (`StepInput::cloud`) in `perception.mode =
//! "planes"`: a rock below the scan plane, which the 2D scan cannot see, constrains the plan
//! with the cloud and not without; the cloud's planes are held between sweeps, then the walls
//! go back to the scan; `paper-axes` mode ignores the cloud; a cloud reduced as it arrives
//! (`Navigator::on_cloud`) gives the step what reducing it in the step gives; a step with a
//! cloud allocates nothing.

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::{counted, counter_is_live};
use subt_core::navigator::{Navigator, References, StepInput, StepOutput};
use subt_core::ocp::planes::FLOOR_NORMAL;
use subt_core::perception::{LaserScan, PerceptionMode, PointCloud, RangeReading};
use subt_core::testing::{box_scan, scan360};
use subt_core::Settings;

/// A corridor 4 m wide, closed 8 m ahead and behind, in the scan plane; roof 3 m up.
const BOX_M: [f64; 4] = [8.0, 8.0, 2.0, 2.0];

fn open_scan() -> LaserScan {
    let mut scan = scan360();
    box_scan(BOX_M, &mut scan);
    scan
}

/// A rock `range_m` away straight ahead at `elevation_deg` (negative: below the scan
/// plane), plus the corridor's walls in the scan plane (every 0.5 deg: each of the
/// reduction's 360 azimuth bins has one), and no-returns (NaN).
fn rock_cloud(range_m: f64, elevation_deg: f64) -> Vec<[f32; 3]> {
    let mut points = vec![[f32::NAN; 3]; 730];
    let mut ranges = scan360();
    ranges.angle_min_rad += 0.25f64.to_radians();
    ranges.angle_increment_rad *= 0.5;
    ranges.ranges.resize(720, f64::INFINITY);
    ranges.range_max_m = 100.0;
    box_scan(BOX_M, &mut ranges);
    for (k, p) in points.iter_mut().enumerate().take(720) {
        let a = ranges.angle_min_rad + k as f64 * ranges.angle_increment_rad;
        let r = ranges.ranges[k];
        *p = [(r * a.cos()) as f32, (r * a.sin()) as f32, 0.0];
    }
    let (s, c) = elevation_deg.to_radians().sin_cos();
    points[725] = [(range_m * c) as f32, 0.0, (range_m * s) as f32];
    points
}

/// The estimate the tests' steps use: 1.5 m up, 0.8 m/s ahead, level.
const LEVEL_ESTIMATE: [f64; 6] = [1.5, 0.8, 0.0, 0.0, 0.0, 0.0];

fn step(nav: &mut Navigator, scan: &LaserScan, cloud: Option<&[[f32; 3]]>) -> StepOutput {
    step_at(nav, scan, cloud, LEVEL_ESTIMATE)
}

fn cloud_of(points_m: &[[f32; 3]]) -> PointCloud<'_> {
    PointCloud {
        points_m,
        sensor_offset_m: [0.0; 3],
        range_max_m: 100.0,
    }
}

fn step_at(
    nav: &mut Navigator,
    scan: &LaserScan,
    cloud: Option<&[[f32; 3]]>,
    estimate: [f64; 6],
) -> StepOutput {
    let input = StepInput {
        ages: Default::default(),
        scan: Some(scan),
        cloud: cloud.map(cloud_of),
        range_up: Some(RangeReading {
            range_m: 3.0,
            range_min_m: 0.1,
            range_max_m: 12.0,
        }),
        yaw_rate_rps: 0.0,
        estimate: Some(estimate),
        references: References {
            altitude_m: 1.5,
            vx_mps: 1.0,
            vy_mps: 0.0,
            direction_hint_rad: None,
        },
    };
    nav.step(&input, 0.05)
}

fn settings(mode: PerceptionMode) -> Settings {
    let mut s = Settings::default();
    s.perception.mode = mode;
    s
}

fn floor_distance_m(out: &StepOutput) -> f64 {
    let rows = out.planes.as_slice();
    let floor = rows
        .iter()
        .find(|r| r.normal == FLOOR_NORMAL)
        .expect("a floor row");
    floor.distance_m
}

#[test]
fn a_rock_below_the_scan_plane_lifts_the_plan_with_the_cloud_and_not_without() {
    // -40 deg, 0.6 m: 0.39 m below and 0.46 m ahead, inside the 0.5 m footprint and below
    // the band (-0.3 m): the cloud's floor. The scan (in the body plane) cannot see it.
    let s = settings(PerceptionMode::Planes);
    let scan = open_scan();
    let cloud = rock_cloud(0.6, -40.0);
    let mut without = Navigator::new(&s).unwrap();
    let mut with = Navigator::new(&s).unwrap();
    let (a, b) = (
        step(&mut without, &scan, None),
        step(&mut with, &scan, Some(&cloud)),
    );
    assert_eq!(with.clouds_used(), 1);
    assert_eq!(without.clouds_used(), 0);
    assert_eq!(
        floor_distance_m(&a),
        1.5,
        "without a cloud the floor is the altitude"
    );
    let rock_below_m = 0.6 * 40f64.to_radians().sin();
    assert!(
        (floor_distance_m(&b) - rock_below_m).abs() < 1e-6,
        "the floor row sits on the rock: {} m",
        floor_distance_m(&b)
    );
    // The rock is nearer than d_s_floor: the plan climbs (more thrust than without it).
    assert!(
        b.command.thrust_mps2 > a.command.thrust_mps2 + 0.5,
        "thrust with the rock {} vs without {}",
        b.command.thrust_mps2,
        a.command.thrust_mps2
    );

    // A band reaching down to 0.5 m below: the same rock is a wall 0.46 m ahead, inside d_s:
    // the plan pitches back (brakes) instead of accelerating toward vx_r.
    let mut s = settings(PerceptionMode::Planes);
    s.perception.cloud_band_min_z_m = -0.5;
    let mut without = Navigator::new(&s).unwrap();
    let mut with = Navigator::new(&s).unwrap();
    let (a, b) = (
        step(&mut without, &scan, None),
        step(&mut with, &scan, Some(&cloud)),
    );
    let ahead = |o: &StepOutput| {
        o.planes
            .as_slice()
            .iter()
            .filter(|r| r.normal[0] > 0.99)
            .map(|r| r.distance_m)
            .fold(f64::INFINITY, f64::min)
    };
    assert!(
        ahead(&a) > 7.0,
        "without the cloud the nearest wall ahead is the scan's: {}",
        ahead(&a)
    );
    assert!(
        (ahead(&b) - 0.41).abs() < 0.01,
        "the rock is a wall 0.41 m ahead: {}",
        ahead(&b)
    );
    assert!(
        a.command.pitch_rad > 0.0,
        "free: accelerates forward ({})",
        a.command.pitch_rad
    );
    assert!(
        b.command.pitch_rad < 0.0,
        "rock: brakes ({})",
        b.command.pitch_rad
    );
}

#[test]
fn the_cloud_is_held_between_sweeps_then_the_walls_go_back_to_the_scan() {
    let mut s = settings(PerceptionMode::Planes);
    s.perception.cloud_band_min_z_m = -0.5;
    let hold_s = s.navigator.unknown_hold_s;
    let scan = open_scan();
    let cloud = rock_cloud(0.6, -40.0);
    let mut nav = Navigator::new(&s).unwrap();
    step(&mut nav, &scan, Some(&cloud));
    let nearest_ahead = |o: &StepOutput| {
        o.planes
            .as_slice()
            .iter()
            .filter(|r| r.normal[0] > 0.99)
            .map(|r| r.distance_m)
            .fold(f64::INFINITY, f64::min)
    };
    // Scans keep coming, no cloud: the rock's wall is held (dead-reckoned at 0.8 m/s).
    let out = step(&mut nav, &scan, None);
    let held = nearest_ahead(&out);
    assert!(held < 0.46 - 0.05 && held > 0.3, "held and dead-reckoned: {held}");
    let steps = (hold_s / 0.05).ceil() as usize + 1;
    let mut last = out;
    for _ in 0..steps {
        last = step(&mut nav, &scan, None);
    }
    assert!(
        nearest_ahead(&last) > 7.0,
        "after the hold the scan's walls again"
    );
    assert_eq!(nav.clouds_used(), 1);
    // A cloud without any valid point is rejected (counted), never a panic.
    let empty = vec![[f32::NAN; 3]; 16];
    let out = step(&mut nav, &scan, Some(&empty));
    assert!(out.command.thrust_mps2.is_finite());
    assert_eq!((nav.clouds_used(), nav.clouds_rejected()), (1, 1));
}

#[test]
fn paper_axes_mode_ignores_the_cloud() {
    let s = settings(PerceptionMode::PaperAxes);
    let scan = open_scan();
    let cloud = rock_cloud(0.6, -20.0);
    let mut without = Navigator::new(&s).unwrap();
    let mut with = Navigator::new(&s).unwrap();
    let (a, b) = (
        step(&mut without, &scan, None),
        step(&mut with, &scan, Some(&cloud)),
    );
    assert_eq!(a.command, b.command);
    assert_eq!(with.clouds_used(), 0);
}

#[test]
fn a_planes_step_with_a_cloud_does_not_allocate() {
    let s = settings(PerceptionMode::Planes);
    let scan = open_scan();
    let cloud = rock_cloud(1.5, -10.0);
    let mut nav = Navigator::new(&s).unwrap();
    for _ in 0..3 {
        step(&mut nav, &scan, Some(&cloud));
    }
    let (_, n) = counted(|| {
        for k in 0..20 {
            step(&mut nav, &scan, (k % 2 == 0).then_some(&cloud[..]));
        }
    });
    assert!(counter_is_live());
    assert_eq!(n, 0, "{n} allocations in 20 steps with clouds");
    assert_eq!((nav.clouds_used(), nav.clouds_rejected()), (13, 0));
}

#[test]
fn a_floor_that_leaves_the_field_of_view_is_held_until_the_hold_is_over() {
    // The rock under the footprint, then sweeps without it (it went into the cone below the
    // lowest ring): the floor row stays on it for `unknown_hold_s`, then the altitude again.
    let s = settings(PerceptionMode::Planes);
    let hold_s = s.navigator.unknown_hold_s;
    let scan = open_scan();
    let rock = rock_cloud(0.6, -40.0);
    let mut walls_only = rock_cloud(0.6, -40.0);
    walls_only[725] = [f32::NAN; 3];
    let mut nav = Navigator::new(&s).unwrap();
    let rock_below_m = 0.6 * 40f64.to_radians().sin();
    assert!((floor_distance_m(&step(&mut nav, &scan, Some(&rock))) - rock_below_m).abs() < 1e-6);
    let mut t = 0.0;
    while t + 0.05 <= hold_s - 1e-9 {
        let out = step(&mut nav, &scan, Some(&walls_only));
        t += 0.05;
        assert!(
            (floor_distance_m(&out) - rock_below_m).abs() < 1e-6,
            "held at {t:.2} s (vz = 0): {}",
            floor_distance_m(&out)
        );
    }
    let out = step(&mut nav, &scan, Some(&walls_only));
    assert_eq!(floor_distance_m(&out), 1.5, "after the hold: the altitude");
    // A nearer floor replaces a held one at once.
    let near = rock_cloud(0.5, -40.0);
    step(&mut nav, &scan, Some(&rock));
    let out = step(&mut nav, &scan, Some(&near));
    assert!((floor_distance_m(&out) - 0.5 * 40f64.to_radians().sin()).abs() < 1e-6);
}

#[test]
fn a_cloud_reduced_as_it_arrives_gives_the_step_what_the_step_would_make_of_it() {
    // Tilted (the levelling is the arrival's estimate's), the rock coming and going, a sweep
    // that is not reduced on arrival, and one reduced but followed by a step without a cloud
    // (dropped: the next cloud step reduces its own cloud)
    let s = settings(PerceptionMode::Planes);
    let scan = open_scan();
    let (rock, far_rock) = (rock_cloud(0.6, -40.0), rock_cloud(0.9, -35.0));
    let tilted = [1.5, 0.8, 0.1, -0.05, 0.08, -0.06];
    let mut in_step = Navigator::new(&s).unwrap();
    let mut on_arrival = Navigator::new(&s).unwrap();
    let sweeps: [(Option<&[[f32; 3]]>, bool); 9] = [
        (None, true), // `rock` arrives, the step has no cloud, none is held yet
        (Some(&far_rock), false),
        (Some(&rock), true),
        (None, false),
        (Some(&far_rock), true),
        (Some(&rock), false),
        (None, true),
        (Some(&far_rock), false), // were the 7th's `rock` kept, this step would take it
        (Some(&rock), true),
    ];
    for (k, (cloud, announce)) in sweeps.into_iter().enumerate() {
        if announce {
            // the 1st and the 7th announce `rock`, then step without a cloud
            let arrived = cloud.unwrap_or(&rock);
            on_arrival.on_cloud(&cloud_of(arrived), Some(tilted));
        }
        let a = step_at(&mut in_step, &scan, cloud, tilted);
        let b = step_at(&mut on_arrival, &scan, cloud, tilted);
        assert_eq!(a, b, "step {k}");
    }
    assert_eq!(in_step.clouds_used(), on_arrival.clouds_used());
    assert_eq!(in_step.clouds_used(), 6);
    // levelled with the estimate handed over, not the EKF's (level, at rest): another answer
    let mut level_arrival = Navigator::new(&s).unwrap();
    let mut fresh = Navigator::new(&s).unwrap();
    level_arrival.on_cloud(&cloud_of(&rock), None);
    let a = step_at(&mut level_arrival, &scan, Some(&rock), tilted);
    let b = step_at(&mut fresh, &scan, Some(&rock), tilted);
    assert_ne!(a.planes, b.planes, "the arrival's levelling is the EKF's here");
    // a cloud that cannot be reduced is counted as rejected by the step, as before
    let empty: Vec<[f32; 3]> = Vec::new();
    let mut nav = Navigator::new(&s).unwrap();
    nav.on_cloud(&cloud_of(&empty), None);
    step(&mut nav, &scan, Some(&empty));
    assert_eq!((nav.clouds_used(), nav.clouds_rejected()), (0, 1));
}
