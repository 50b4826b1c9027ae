//! The three shared CARMEN logs (MIT Infinite Corridor, Intel Research Lab, UT ACES),
//! read from `../shared/data/carmen_corridor_logs/` next to the workspace (or
//! `$SUBT_SHARED/data/carmen_corridor_logs/`). They have no clear licence: they are never
//! copied into the repository. When the directory is missing the tests print a skip
//! message and pass, except with `CI=true`, where they fail.

use std::path::PathBuf;

use subt_core::heading::{free_direction, HeadingFilter, HeadingSettings};
use subt_core::perception::{obstacle_distances, wrap_angle_rad, PerceptionSettings};
use subt_logs::{parse_csv_scans, read_carmen, write_csv_scans, CarmenLog, CarmenOptions, RangeMaxSource};

const X_PLUS: usize = 0;
const X_MINUS: usize = 1;
const Y_PLUS: usize = 2;
const Y_MINUS: usize = 3;
const Z_PLUS: usize = 4;

/// The logs' directory, or `None` (after a skip message) when it is absent outside CI.
fn logs_dir() -> Option<PathBuf> {
    let shared = match std::env::var_os("SUBT_SHARED") {
        Some(dir) => PathBuf::from(dir),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    };
    let dir = shared.join("data/carmen_corridor_logs");
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!(
            "CI=true and the shared CARMEN logs are missing at {}",
            dir.display()
        );
    }
    eprintln!(
        "SKIP: shared CARMEN logs not found at {} (set SUBT_SHARED)",
        dir.display()
    );
    None
}

fn load(name: &str) -> Option<CarmenLog> {
    let path = logs_dir()?.join(format!("{name}-corrected.log"));
    Some(read_carmen(&path, &CarmenOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

#[test]
fn logs_parse_with_their_scan_counts_and_no_return_thresholds() {
    let cases = [
        ("aces", 440, 50.0, RangeMaxSource::Sentinel),
        ("intel", 910, 81.83, RangeMaxSource::Sentinel),
        ("infinite-corridor", 1941, 50.0, RangeMaxSource::Default),
    ];
    for (name, n_scans, range_max, source) in cases {
        let Some(log) = load(name) else { return };
        assert_eq!(log.log.scans.len(), n_scans, "{name}");
        assert_eq!(
            (log.range_max_m, log.range_max_source),
            (range_max, source),
            "{name}"
        );
        for s in &log.log.scans {
            assert_eq!(s.scan.ranges.len(), 180);
            assert_eq!(s.scan.range_max_m, range_max);
            s.scan.validate().unwrap();
            let pose = s.pose.expect("FLASER carries a pose");
            assert!(pose.x_m.is_finite() && pose.y_m.is_finite() && pose.yaw_rad.is_finite());
            assert_eq!(s.time_s, None, "CARMEN time stamps are not trusted");
        }
        assert!(
            log.log.ignored_lines > n_scans,
            "{name}: ODOM and NEFF lines are ignored"
        );
    }
}

/// Scans in a straight corridor: walls within 2 m at both +-90 deg (beams 0..5 and
/// 175..180) and more than 15 m free straight ahead (beams 88..93).
fn straight_corridor(ranges: &[f64]) -> bool {
    let max = |s: &[f64]| s.iter().copied().fold(f64::MIN, f64::max);
    let min = |s: &[f64]| s.iter().copied().fold(f64::MAX, f64::min);
    max(&ranges[0..5]) < 2.0 && max(&ranges[175..180]) < 2.0 && min(&ranges[88..93]) > 15.0
}

#[test]
fn long_straight_corridors_have_near_side_walls_and_a_long_x_plus() {
    let settings = PerceptionSettings::default();
    for (name, min_scans) in [("aces", 30), ("infinite-corridor", 300)] {
        let Some(log) = load(name) else { return };
        let mut n = 0;
        let (mut sides_ok, mut long_ahead) = (0, 0);
        for s in log.log.scans.iter().filter(|s| straight_corridor(&s.scan.ranges)) {
            let d = obstacle_distances(&s.scan, None, &settings).unwrap().distances_m;
            n += 1;
            let side = |a: usize| d[a].is_some_and(|v| (0.5..=3.0).contains(&v));
            sides_ok += usize::from(side(Y_PLUS) && side(Y_MINUS));
            long_ahead += usize::from(d[X_PLUS].unwrap() > 5.0);
        }
        assert!(n >= min_scans, "{name}: only {n} straight-corridor scans");
        let frac = |k: usize| k as f64 / n as f64;
        assert!(
            frac(sides_ok) >= 0.9,
            "{name}: side walls in 0.5..3 m in {sides_ok} of {n}"
        );
        assert!(
            frac(long_ahead) >= 0.85,
            "{name}: x+ > 5 m in {long_ahead} of {n}"
        );
    }
}

#[test]
fn no_rear_beams_and_no_upward_sensor_leave_x_minus_and_z_plus_unknown() {
    let settings = PerceptionSettings::default();
    for name in ["aces", "intel", "infinite-corridor"] {
        let Some(log) = load(name) else { return };
        for s in &log.log.scans {
            let d = obstacle_distances(&s.scan, s.upward.as_ref(), &settings).unwrap();
            assert_eq!(d.distances_m[X_MINUS], None);
            assert_eq!(d.distances_m[Z_PLUS], None);
            for a in [X_PLUS, Y_PLUS, Y_MINUS] {
                let v = d.distances_m[a].expect("the front half is always seen in these logs");
                assert!(v > 0.2 && v <= log.range_max_m, "{name} line {}: {v}", s.line);
            }
        }
    }
}

#[test]
fn free_direction_points_to_the_open_side_on_hand_picked_scans() {
    // (log, scan index in message order, open side: +1 left, -1 right)
    let picks = [
        ("aces", 397, 1.0),
        ("aces", 386, -1.0),
        ("infinite-corridor", 419, 1.0),
        ("infinite-corridor", 595, -1.0),
        ("intel", 14, 1.0),
        ("intel", 98, -1.0),
    ];
    for (name, k, side) in picks {
        let Some(log) = load(name) else { return };
        let r = &log.log.scans[k].scan.ranges;
        let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
        let (left, right) = (mean(&r[91..180]), mean(&r[0..90]));
        assert!(
            side * (left - right) > 0.0,
            "{name} #{k}: the pick is wrong ({left} vs {right})"
        );
        let psi = free_direction(&log.log.scans[k].scan, &PerceptionSettings::default())
            .unwrap()
            .psi_rad
            .unwrap();
        assert!(side * psi > 0.3, "{name} #{k}: psi = {psi}, open side {side}");
    }
}

#[test]
fn the_robot_turns_toward_the_free_direction() {
    // Sign check on real data: psi_k > 0 (free space left) goes with a left turn next.
    for name in ["aces", "intel", "infinite-corridor"] {
        let Some(log) = load(name) else { return };
        let scans = &log.log.scans;
        let psi: Vec<f64> = scans
            .iter()
            .map(|s| {
                free_direction(&s.scan, &PerceptionSettings::default())
                    .unwrap()
                    .psi_rad
                    .unwrap()
            })
            .collect();
        let turn: Vec<f64> = scans
            .windows(2)
            .map(|w| wrap_angle_rad(w[1].pose.unwrap().yaw_rad - w[0].pose.unwrap().yaw_rad))
            .collect();
        let a = &psi[..turn.len()];
        let n = a.len() as f64;
        let (ma, mb) = (a.iter().sum::<f64>() / n, turn.iter().sum::<f64>() / n);
        let cov: f64 = a.iter().zip(&turn).map(|(x, y)| (x - ma) * (y - mb)).sum::<f64>() / n;
        let sd = |v: &[f64], m: f64| (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt();
        let corr = cov / (sd(a, ma) * sd(&turn, mb));
        assert!(corr > 0.15, "{name}: corr(psi_k, next yaw change) = {corr}");
    }
}

#[test]
fn whole_logs_replay_without_nan() {
    let perception = PerceptionSettings::default();
    for name in ["aces", "intel", "infinite-corridor"] {
        let Some(log) = load(name) else { return };
        let heading = HeadingSettings::default();
        let mut filter = HeadingFilter::new(&heading).unwrap();
        let mut previous_yaw = None;
        for s in &log.log.scans {
            let d = obstacle_distances(&s.scan, None, &perception).unwrap();
            assert!(d.distances_m.iter().flatten().all(|v| v.is_finite()));
            let psi = free_direction(&s.scan, &perception).unwrap().psi_rad;
            assert!(psi.is_some_and(f64::is_finite));
            let yaw = s.pose.unwrap().yaw_rad;
            let increment = previous_yaw.map_or(0.0, |p| wrap_angle_rad(yaw - p));
            previous_yaw = Some(yaw);
            let step = filter.update_with_increment(increment, psi);
            assert!(step.heading_rad.is_finite() && step.yaw_rate_ref_rps.is_finite());
            assert!(step.yaw_rate_ref_rps.abs() <= heading.yaw_rate_max_rps);
            assert!(!step.gyro_rejected);
        }
    }
}

#[test]
fn a_real_log_round_trips_through_the_csv_scan_format() {
    let Some(log) = load("aces") else { return };
    let mut text = Vec::new();
    write_csv_scans(&log.log.scans, &mut text).unwrap();
    let back = parse_csv_scans(std::str::from_utf8(&text).unwrap()).unwrap();
    assert_eq!(back.scans.len(), log.log.scans.len());
    for (a, b) in log.log.scans.iter().zip(&back.scans) {
        assert_eq!(
            (a.pose, a.time_s, a.upward, a.yaw_rate_rps),
            (b.pose, b.time_s, b.upward, b.yaw_rate_rps)
        );
        assert_eq!(a.scan, b.scan);
    }
}
