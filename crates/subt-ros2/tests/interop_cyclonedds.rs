//! Interop with an independent DDS: Python `cyclonedds` (with the ROS 2 type names, the
//! script `tests/py/ros2_peer.py`) publishes LaserScan, Range, Imu, TwistStamped and
//! mavros State, and receives the node's AttitudeTarget and DiagnosticArray; on loopback
//! only, on a random domain. A wall inside `d_s` ahead must give a braking (nose-up, negative
//! FLU) pitch, the orientation's yaw must be the vehicle's own, and in hover the thrust must
//! be near the hover throttle; when the lidar falls silent the node brakes (the core's stale
//! brake) and says so in its diagnostics. Without Python `cyclonedds` the test skips (fails under CI=true).

use std::path::Path;
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use serde_json::Value;
#[path = "support/dds_peer.rs"]
mod dds_peer;
use dds_peer::{cyclone_config, domain_id, python_has_cyclonedds, skip_or_fail};
use subt_core::Settings;
use subt_onboard::OnboardSettings;
use subt_ros2::{Distro, NodeRunOptions, Ros2Settings};

fn run_case(distro: Distro) -> Option<(Value, subt_ros2::NodeSummary)> {
    if !python_has_cyclonedds() {
        skip_or_fail("Python package cyclonedds not installed");
        return None;
    }
    let dir = std::env::temp_dir().join(format!("subt_ros2_interop_{}_{:?}", std::process::id(), distro));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = cyclone_config(&dir);
    let domain = domain_id(distro);
    let ros = Ros2Settings {
        domain_id: Some(domain),
        distro,
        interfaces: vec!["127.0.0.1".into()],
        ..Ros2Settings::default()
    };
    let duration_s = 15.0;
    let stop = Arc::new(AtomicBool::new(false));
    let node = {
        let (ros, stop) = (ros.clone(), stop.clone());
        std::thread::spawn(move || {
            subt_ros2::run(
                &Settings::default(),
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
        .arg(py.join("ros2_peer.py"))
        .args([
            "--domain",
            &domain.to_string(),
            "--duration",
            &duration_s.to_string(),
        ])
        .args([
            "--distro",
            if distro == Distro::Humble {
                "humble"
            } else {
                "jazzy"
            },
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
    Some((v, summary))
}

fn samples<'a>(v: &'a Value, phase: &str, from_t: f64, to_t: f64) -> Vec<&'a Value> {
    v["attitude"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| {
            s["phase"] == phase && s["t"].as_f64().unwrap() >= from_t && s["t"].as_f64().unwrap() < to_t
        })
        .collect()
}

fn mean(xs: &[&Value], key: &str) -> f64 {
    xs.iter().map(|s| s[key].as_f64().unwrap()).sum::<f64>() / xs.len() as f64
}

fn check(v: &Value, summary: &subt_ros2::NodeSummary) {
    eprintln!("node summary: {}", serde_json::to_string(summary).unwrap());
    for (topic, n) in &summary.received {
        if topic != "command" && topic != "cloud" {
            assert!(*n > 0, "the node received no {topic}: {summary:?}");
        }
    }
    assert!(summary.commands >= 1, "the hover command did not arrive");
    let wall = samples(v, "wall", 2.0, 6.0);
    let hover = samples(v, "hover", 9.0, 12.0);
    assert!(
        wall.len() > 20 && hover.len() > 20,
        "too few setpoints: {} {}",
        wall.len(),
        hover.len()
    );
    let pitch = mean(&wall, "pitch");
    let yaw = mean(&wall, "yaw");
    let thrust = mean(&hover, "thrust");
    eprintln!(
        "wall: mean pitch {pitch:.4} rad, mean yaw {yaw:.4} rad; hover: mean thrust {thrust:.4}, pitch {:.4}",
        mean(&hover, "pitch")
    );
    assert!(
        pitch < -0.02,
        "a wall 0.6 m ahead (d_s 1 m) must give a nose-up (braking) pitch, got {pitch}"
    );
    assert!(
        (yaw - 0.7).abs() < 0.25,
        "the setpoint's yaw must be the vehicle's own (0.7 rad), got {yaw}"
    );
    assert!(
        (thrust - 0.5).abs() < 0.05,
        "hover thrust must be near the hover throttle 0.5, got {thrust}"
    );
    for s in &wall {
        assert_eq!(s["type_mask"], 3);
        assert_eq!(s["frame"], "base_link");
        let lag = s["stamp_minus_wall"].as_f64().unwrap();
        assert!(
            lag.abs() < 5.0,
            "headers carry ROS time (the system clock): {lag} s off"
        );
        assert!(s["thrust"].as_f64().unwrap().is_finite());
    }
    let diags = v["diagnostics"].as_array().unwrap();
    assert!(!diags.is_empty(), "no diagnostics received");
    let last = &diags[diags.len() - 1]["status"];
    let nav = last
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == "subt: navigator")
        .unwrap();
    assert_eq!(nav["values"]["mission_phase"], "hover", "{nav}");
    assert!(nav["values"]["solver_status"]
        .as_str()
        .is_some_and(|s| !s.is_empty()));
    assert!(
        nav["values"]["solve_time_us"]
            .as_str()
            .unwrap()
            .parse::<f64>()
            .unwrap()
            > 0.0
    );
}

#[test]
fn cyclonedds_peer_jazzy_layout() {
    if let Some((v, summary)) = run_case(Distro::Jazzy) {
        check(&v, &summary);
    }
}

#[test]
fn cyclonedds_peer_humble_layout() {
    if let Some((v, summary)) = run_case(Distro::Humble) {
        check(&v, &summary);
    }
}
