//! Bad input at scan ingestion and the navigator step: arbitrary scans (NaN, inf, huge,
//! negative, empty, short, bad headers) and upward readings into `obstacle_distances`,
//! `planes_from_scan` and `planes_from_cloud` never panic, give finite output when accepted
//! (a plane may lie at a negative distance: a return nearer than `planes_margin_m`) and
//! an error that names the field when not; `Navigator::step` on arbitrary scans, estimates,
//! references and `dt` always returns a finite command inside the OCP's input box.
//! `PROPTEST_CASES` raises the case counts.

use proptest::prelude::*;
use subt_core::navigator::{Navigator, References, StepInput};
use subt_core::perception::{
    obstacle_distances, planes_from_cloud, planes_from_scan, CloudScan, LaserScan, Levelling, PerceptionMode,
    PerceptionSettings, PlaneSet, PointCloud, RangeReading,
};
use subt_core::solver::SolverBackend;
use subt_core::Settings;

fn config(cases: u32) -> ProptestConfig {
    let mut c = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = cases;
    }
    // failing inputs are kept as named regression cases in the tests, not in files
    c.failure_persistence = None;
    c
}

/// Mostly `lo..hi`, often hostile.
fn wild(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => lo..hi,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => -1e6..0.0,
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(f64::MIN_POSITIVE), Just(f64::MAX)],
        1 => any::<f64>(),
    ]
}

fn scan() -> impl Strategy<Value = LaserScan> {
    let beams = prop_oneof![0usize..8, Just(360usize), 8usize..1100];
    (
        wild(-3.2, 0.0),
        wild(0.001, 0.05),
        wild(0.0, 0.3),
        wild(5.0, 40.0),
        beams.prop_flat_map(|n| prop::collection::vec(wild(0.05, 12.0), n)),
    )
        .prop_map(
            |(angle_min_rad, angle_increment_rad, range_min_m, range_max_m, ranges)| LaserScan {
                angle_min_rad,
                angle_increment_rad,
                range_min_m,
                range_max_m,
                ranges,
            },
        )
}

fn reading() -> impl Strategy<Value = RangeReading> {
    (wild(0.05, 5.0), wild(0.0, 0.2), wild(2.0, 12.0)).prop_map(|(range_m, range_min_m, range_max_m)| {
        RangeReading {
            range_m,
            range_min_m,
            range_max_m,
        }
    })
}

/// Which scan field an error names.
const SCAN_FIELDS: [&str; 5] = [
    "beams",
    "angle_min_rad",
    "angle_increment_rad",
    "range_min_m",
    "range_max_m",
];

fn names_a_field(msg: &str) -> bool {
    SCAN_FIELDS.iter().any(|f| msg.contains(f))
        || msg.contains("levelling")
        || msg.contains("roll")
        || msg.contains("usable")
}

fn check_planes(set: &PlaneSet) -> Result<(), TestCaseError> {
    for p in set.iter() {
        let n = p.normal;
        let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        prop_assert!((norm - 1.0).abs() < 1e-6, "normal {:?}", n);
        prop_assert!(p.distance_m.is_finite(), "distance {}", p.distance_m);
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(96))]

    #[test]
    fn distances_are_sane_or_the_error_names_the_field(s in scan(), up in proptest::option::of(reading())) {
        let settings = PerceptionSettings::default();
        match obstacle_distances(&s, up.as_ref(), &settings) {
            Ok(d) => {
                for v in d.distances_m.into_iter().flatten() {
                    prop_assert!(!v.is_nan() && v >= 0.0, "distance {} of {:?}", v, d);
                }
            }
            Err(e) => prop_assert!(names_a_field(&e.to_string()), "{}", e),
        }
    }

    #[test]
    fn planes_are_unit_and_finite(s in scan(), roll in wild(-0.3, 0.3), pitch in wild(-0.3, 0.3)) {
        let settings = PerceptionSettings::default();
        let mut set = PlaneSet::default();
        let levelling = Levelling { roll_rad: roll, pitch_rad: pitch };
        match planes_from_scan(&s, &settings, levelling, &mut set) {
            Ok(_) => check_planes(&set)?,
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    /// Whatever the scan, every return is behind some plane and no plane is nearer than
    /// `r_min cos(180 deg / K) - planes_margin_m` (the sector polygon's bound, `K` =
    /// `planes_max_walls`): the vehicle stays inside its own free polygon (a round room once
    /// put a plane at -0.5 m).
    #[test]
    fn every_return_is_behind_a_plane_and_no_plane_is_behind_the_vehicle(
        ranges in prop::collection::vec(prop_oneof![4 => 0.3..6.0f64, 1 => 1.9..2.1f64], 8..720),
        k in 3usize..=subt_core::perception::MAX_WALL_PLANES,
        full_turn in any::<bool>(),
    ) {
        let n = ranges.len();
        let span = if full_turn { std::f64::consts::TAU } else { 4.7 };
        let s = LaserScan {
            angle_min_rad: -span / 2.0,
            angle_increment_rad: span / n as f64,
            range_min_m: 0.1,
            range_max_m: 30.0,
            ranges,
        };
        let settings = PerceptionSettings { planes_max_walls: k, spike_filter: false, ..PerceptionSettings::default() };
        let mut set = PlaneSet::default();
        planes_from_scan(&s, &settings, Levelling::LEVEL, &mut set).unwrap();
        let r_min = s.ranges.iter().copied().fold(f64::INFINITY, f64::min);
        let bound_m = r_min * (std::f64::consts::PI / k as f64).cos() - settings.planes_margin_m;
        prop_assert!(!set.is_empty() && set.len() <= k);
        for p in set.iter() {
            prop_assert!(p.distance_m >= bound_m - 1e-9, "plane {:?} below {}", p, bound_m);
        }
        for (i, &r) in s.ranges.iter().enumerate() {
            let a = s.beam_angle_rad(i);
            let q = [r * a.cos(), r * a.sin(), 0.0];
            prop_assert!(set.iter().any(|p| p.along_normal_m(q) >= p.distance_m - 1e-12), "return {} free", i);
        }
    }

    #[test]
    fn cloud_planes_are_unit_and_finite(
        points in prop::collection::vec((wild(-8.0, 8.0), wild(-8.0, 8.0), wild(-2.0, 3.0)), 0..600),
        range_max_m in wild(5.0, 40.0),
    ) {
        let settings = PerceptionSettings::default();
        let pts: Vec<[f32; 3]> = points.iter().map(|(x, y, z)| [*x as f32, *y as f32, *z as f32]).collect();
        let cloud = PointCloud { points_m: &pts, sensor_offset_m: [0.0, 0.0, 0.1], range_max_m };
        let mut reduction = CloudScan::new(&settings);
        let mut set = PlaneSet::default();
        if planes_from_cloud(&cloud, &settings, Levelling::LEVEL, &mut reduction, &mut set).is_ok() {
            check_planes(&set)?;
        }
    }

    #[test]
    fn navigator_commands_are_finite_and_in_the_box(
        planes in any::<bool>(),
        steps in prop::collection::vec(
            (
                proptest::option::of(scan()),
                proptest::option::of(reading()),
                wild(-1.0, 1.0),
                proptest::option::of([wild(0.0, 3.0), wild(-1.0, 1.0), wild(-1.0, 1.0), wild(-1.0, 1.0), wild(-0.4, 0.4), wild(-0.4, 0.4)]),
                (wild(0.0, 3.0), wild(-1.0, 1.0), wild(-1.0, 1.0)),
                wild(0.0, 0.2),
            ),
            1..12,
        ),
    ) {
        let mut s = Settings::default();
        s.solver.backend = SolverBackend::Sqp;
        if planes {
            s.perception.mode = PerceptionMode::Planes;
        }
        let mut nav = Navigator::new(&s).unwrap();
        for (scan, up, yaw_rate, estimate, (z, vx, vy), dt) in &steps {
            let input = StepInput {
                ages: Default::default(),
                scan: scan.as_ref(),
                cloud: None,
                range_up: *up,
                yaw_rate_rps: *yaw_rate,
                estimate: *estimate,
                references: References { altitude_m: *z, vx_mps: *vx, vy_mps: *vy, direction_hint_rad: None },
            };
            let c = nav.step(&input, *dt).command;
            let o = &s.ocp;
            prop_assert!((o.roll_min_rad..=o.roll_max_rad).contains(&c.roll_rad), "{:?}", c);
            prop_assert!((o.pitch_min_rad..=o.pitch_max_rad).contains(&c.pitch_rad), "{:?}", c);
            prop_assert!((o.thrust_min_mps2..=o.thrust_max_mps2).contains(&c.thrust_mps2), "{:?}", c);
            prop_assert!(c.yaw_rate_rps.abs() <= s.heading.yaw_rate_max_rps, "{:?}", c);
        }
    }
}
