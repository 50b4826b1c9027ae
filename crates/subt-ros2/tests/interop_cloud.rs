//! `sensor_msgs/PointCloud2` into `subt node` from an independent DDS: Python `cyclonedds`
//! (the ROS 2 type names, `tests/py/ros2_cloud_peer.py`) publishes an Ouster-like cloud
//! (48-byte points, x y z at offsets 0 4 8 listed after other fields, padded rows, NaN for
//! no return) of a corridor, a LaserScan of the same corridor without the wall ahead, and
//! MAVROS's topics; on loopback only, on a random domain. In planes mode the cloud's walls
//! are the walls: while only the cloud shows a wall 0.6 m ahead (`d_s` = 1 m, at 0.3 m/s)
//! the setpoint must brake (nose-up, negative FLU pitch), and without it not; each of the
//! four malformed clouds sent must be rejected and counted, the last error naming its field,
//! and the node must go on. Without Python `cyclonedds` the test skips (fails under CI=true).

use std::path::Path;
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use serde_json::Value;
#[path = "support/dds_peer.rs"]
mod dds_peer;
use dds_peer::{cyclone_config, domain_id, python_has_cyclonedds, skip_or_fail};
use subt_core::perception::PerceptionMode;
use subt_core::Settings;
use subt_onboard::OnboardSettings;
use subt_ros2::{Distro, NodeRunOptions, Ros2Settings};

fn mean_pitch(v: &Value, phase: &str, from_t: f64, to_t: f64) -> (f64, usize) {
    let xs: Vec<f64> = v["attitude"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["phase"] == phase && (from_t..to_t).contains(&s["t"].as_f64().unwrap()))
        .map(|s| s["pitch"].as_f64().unwrap())
        .collect();
    (xs.iter().sum::<f64>() / xs.len().max(1) as f64, xs.len())
}

#[test]
fn cyclonedds_point_cloud_peer() {
    if !python_has_cyclonedds() {
        skip_or_fail("Python package cyclonedds not installed");
        return;
    }
    let dir = std::env::temp_dir().join(format!("subt_ros2_cloud_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = cyclone_config(&dir);
    let domain = domain_id(Distro::Jazzy);
    let ros = Ros2Settings {
        domain_id: Some(domain),
        interfaces: vec!["127.0.0.1".into()],
        ..Ros2Settings::default()
    };
    assert_eq!(ros.topics.cloud, "/ouster/points");
    let mut settings = Settings::default();
    settings.perception.mode = PerceptionMode::Planes;
    let duration_s = 12.0;
    let stop = Arc::new(AtomicBool::new(false));
    let node = {
        let (ros, stop) = (ros.clone(), stop.clone());
        std::thread::spawn(move || {
            subt_ros2::run(
                &settings,
                &OnboardSettings::default(),
                &ros,
                &NodeRunOptions {
                    duration_s: Some(duration_s + 3.0),
                    log_dir: None,
                },
                stop,
            )
        })
    };
    let py = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py");
    let out = Command::new("timeout")
        .arg("60")
        .arg("python3")
        .arg(py.join("ros2_cloud_peer.py"))
        .args([
            "--domain",
            &domain.to_string(),
            "--duration",
            &duration_s.to_string(),
        ])
        .env("CYCLONEDDS_URI", format!("file://{}", cfg.display()))
        .env("PYTHONPATH", &py)
        .output()
        .expect("running python3");
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let summary = node.join().unwrap().expect("the node ran");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "peer failed: {stderr}");
    let v: Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("peer output: {e}: {stderr}"));
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("node summary: {}", serde_json::to_string(&summary).unwrap());

    let received = |k: &str| {
        summary
            .received
            .iter()
            .find(|(n, _)| n == k)
            .map_or(0, |(_, n)| *n)
    };
    let rejected = |k: &str| {
        summary
            .rejected
            .iter()
            .find(|(n, _)| n == k)
            .map_or(0, |(_, n)| *n)
    };
    let bad: Vec<&str> = v["bad_sent"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert_eq!(bad.len(), 4, "the peer sent its four malformed clouds");
    // 10 Hz for 12 s, reliable: nearly all arrive
    assert!(received("cloud") > 80, "clouds received: {}", received("cloud"));
    assert_eq!(
        summary.cloud_errors, 4,
        "each malformed cloud rejected once, no good one: {summary:?}"
    );
    let last = summary.last_cloud_error.as_deref().unwrap_or("");
    assert!(
        last.contains(bad[3]),
        "the last error must name `{}`: {last}",
        bad[3]
    );
    assert_eq!(rejected("cloud"), 0, "the good clouds pass the core's checks");
    let (wall, n_wall) = mean_pitch(&v, "wall", 2.0, 4.8);
    let (open, n_open) = mean_pitch(&v, "open", 7.0, 12.0);
    eprintln!("mean pitch: wall in the cloud {wall:.4} rad ({n_wall}), open {open:.4} rad ({n_open})");
    assert!(n_wall > 20 && n_open > 20, "too few setpoints: {n_wall} {n_open}");
    assert!(
        wall < -0.02,
        "a wall 0.6 m ahead seen only by the cloud (d_s 1 m) must brake (nose-up), got {wall}"
    );
    assert!(
        open > -0.02,
        "without the wall in the cloud the node must not brake, got {open}"
    );
}
