//! The per-scan functions allocate nothing: `obstacle_distances`, `free_direction`,
//! `beam_classes` and the heading filter's updates, on scans with every kind of reading.
//! A counting global allocator (counting only on the test's own thread while active)
//! must see zero allocations.

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::counted;

use subt_core::heading::{free_direction, HeadingFilter, HeadingSettings};
use subt_core::perception::{
    beam_classes, obstacle_distances, planes_from_scan, LaserScan, Levelling, PerceptionSettings, PlaneSet,
    RangeReading,
};

fn scans() -> Vec<LaserScan> {
    let special = [f64::NAN, f64::INFINITY, 0.0, 0.05, 30.0, f64::NEG_INFINITY];
    [
        (180, -90.0, 1.0),
        (360, -180.0, 1.0),
        (720, 0.0, 0.5),
        (1081, -135.0, 0.25),
    ]
    .iter()
    .map(|&(n, a0, inc)| LaserScan {
        angle_min_rad: f64::to_radians(a0),
        angle_increment_rad: f64::to_radians(inc),
        range_min_m: 0.1,
        range_max_m: 30.0,
        ranges: (0..n)
            .map(|i| {
                if i % 7 == 3 {
                    special[(i / 7) % special.len()]
                } else {
                    1.0 + (i % 13) as f64 * 0.4
                }
            })
            .collect(),
    })
    .collect()
}

#[test]
fn per_scan_functions_do_not_allocate() {
    let perception = PerceptionSettings::default();
    let mut filter = HeadingFilter::new(&HeadingSettings::default()).unwrap();
    let up = RangeReading {
        range_m: 2.0,
        range_min_m: 0.1,
        range_max_m: 8.0,
    };
    let scans = scans();
    let (checksum, allocs) = counted(|| {
        let mut checksum = 0.0;
        for _ in 0..20 {
            for sc in &scans {
                let d = obstacle_distances(sc, Some(&up), &perception).unwrap();
                checksum += d.distances_m.iter().flatten().sum::<f64>();
                let fd = free_direction(sc, &perception).unwrap();
                checksum += beam_classes(sc, &perception).count() as f64;
                let step = filter.update_with_rate(0.1, 0.05, fd.psi_rad);
                checksum += step.yaw_rate_ref_rps;
                checksum += filter.update_with_increment(f64::NAN, None).heading_rad;
            }
        }
        checksum
    });
    assert!(checksum.is_finite());
    assert_eq!(allocs, 0, "per-scan perception and heading must not allocate");
}

#[test]
fn planes_from_scan_does_not_allocate() {
    let perception = PerceptionSettings::default();
    let scans = scans();
    let mut set = PlaneSet::new();
    let tilt = Levelling {
        roll_rad: 0.1,
        pitch_rad: -0.05,
    };
    let (checksum, allocs) = counted(|| {
        let mut checksum = 0.0;
        for _ in 0..20 {
            for sc in &scans {
                let report = planes_from_scan(sc, &perception, tilt, &mut set).unwrap();
                checksum += set.iter().map(|p| p.distance_m).sum::<f64>() + report.walls as f64;
            }
        }
        checksum
    });
    assert!(checksum.is_finite() && checksum > 0.0);
    assert!(counting_alloc::counter_is_live());
    assert_eq!(allocs, 0, "planes_from_scan must not allocate");
}
