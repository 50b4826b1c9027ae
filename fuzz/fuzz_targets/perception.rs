//! Perception on arbitrary scans and clouds: `obstacle_distances`, `planes_from_scan`,
//! `planes_from_cloud`: no panic; an accepted input gives finite or +inf distances, unit
//! normals.
#![no_main]

use libfuzzer_sys::arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use subt_core::perception::{
    obstacle_distances, planes_from_cloud, planes_from_scan, CloudScan, Levelling, PerceptionSettings,
    PlaneSet, PointCloud,
};

fn check_planes(set: &PlaneSet) {
    for p in set.iter() {
        let n = p.normal;
        let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!((norm - 1.0).abs() < 1e-6, "normal {n:?}");
        assert!(p.distance_m.is_finite(), "distance {}", p.distance_m);
    }
}

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let settings = PerceptionSettings::default();
    let Ok(scan) = subt_fuzz::scan(&mut u) else { return };
    let up = subt_fuzz::range(&mut u, 1.5).ok();
    if let Ok(d) = obstacle_distances(&scan, up.as_ref(), &settings) {
        for v in d.distances_m.into_iter().flatten() {
            assert!(!v.is_nan() && v >= 0.0, "distance {v}: {d:?}");
        }
    }
    let levelling = Levelling {
        roll_rad: subt_fuzz::wild(&mut u, 0.0, 0.3).unwrap_or(0.0),
        pitch_rad: subt_fuzz::wild(&mut u, 0.0, 0.3).unwrap_or(0.0),
    };
    let mut set = PlaneSet::default();
    if planes_from_scan(&scan, &settings, levelling, &mut set).is_ok() {
        check_planes(&set);
    }
    let mut points = Vec::new();
    while points.len() < 4096 {
        let Ok(p) = (|| -> libfuzzer_sys::arbitrary::Result<[f32; 3]> {
            Ok([
                subt_fuzz::wild(&mut u, 0.0, 5.0)? as f32,
                subt_fuzz::wild(&mut u, 0.0, 5.0)? as f32,
                subt_fuzz::wild(&mut u, 0.0, 2.0)? as f32,
            ])
        })() else {
            break;
        };
        if u.is_empty() {
            break;
        }
        points.push(p);
    }
    let cloud = PointCloud {
        points_m: &points,
        sensor_offset_m: [0.0, 0.0, 0.1],
        range_max_m: scan.range_max_m,
    };
    let mut reduction = CloudScan::new(&settings);
    if planes_from_cloud(&cloud, &settings, levelling, &mut reduction, &mut set).is_ok() {
        check_planes(&set);
    }
});
