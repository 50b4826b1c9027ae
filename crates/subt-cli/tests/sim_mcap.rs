//! `subt sim --mcap`: the run's `run.mcap` is read back by the Python MCAP reader with its ROS 2
//! decoder (`crates/subt-ros2/tests/py/read_run_mcap.py`): every topic with its ROS 2 type, the
//! `/tf` poses equal to `log.csv`'s true pose, thrust within 0..1, every message type's bytes
//! those of rosbags' ROS 2 Jazzy definitions; and the flight is the one
//! `subt sim` flies without `--mcap` (`log.csv` equal but for the timing columns). Skips
//! without Python `mcap-ros2-support`, except with CI=true.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("subt-sim-mcap-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn sim(out: &Path, mcap: bool) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_subt"));
    cmd.args([
        "sim",
        "--scenario",
        "paper_tunnel_6x4",
        "--duration",
        "6",
        "--quiet",
        "--out",
    ])
    .arg(out);
    if mcap {
        cmd.arg("--mcap");
    }
    let o = cmd.output().expect("run subt");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `log.csv` without the timing columns.
fn log_without_timing(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !matches!(header[i].as_str(), "solve_us" | "solve_cpu_us"))
        .collect();
    let rows = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| f[i].to_string()).collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn run_mcap_reads_back_with_the_python_ros2_decoder() {
    let ok = Command::new("python3")
        .args(["-c", "import mcap_ros2.decoder, mcap.reader"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true and Python mcap-ros2-support is not installed (tools/ci_python.sh)"
        );
        eprintln!("SKIP: Python mcap-ros2-support is not installed");
        return;
    }
    let dir = scratch("run");
    let (with, without) = (dir.join("with"), dir.join("without"));
    sim(&with, true);
    sim(&without, false);
    assert_eq!(
        log_without_timing(&with).1,
        log_without_timing(&without).1,
        "--mcap must not change the flight"
    );
    assert!(!without.join("run.mcap").exists());
    let py = Path::new(env!("CARGO_MANIFEST_DIR")).join("../subt-ros2/tests/py/read_run_mcap.py");
    let o = Command::new("timeout")
        .args(["120", "python3"])
        .arg(py)
        .arg(with.join("run.mcap"))
        .output()
        .expect("run python3");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["profile"], "ros2");
    // the CDR layout of every type is ROS 2 Jazzy's, byte for byte (rosbags' definitions)
    let rt = v["rosbags_roundtrip"].as_object().unwrap();
    assert_eq!(rt.len(), 7, "{rt:?}");
    assert!(rt.values().all(|ok| ok == true), "{rt:?}");
    let steps = 6.0 / 0.05;
    for (topic, schema, at_least) in [
        ("/scan", "sensor_msgs/msg/LaserScan", steps / 2.0 - 2.0),
        ("/range/up", "sensor_msgs/msg/Range", steps),
        ("/range/down", "sensor_msgs/msg/Range", steps),
        ("/mavros/imu/data", "sensor_msgs/msg/Imu", steps * 5.0),
        (
            "/mavros/setpoint_raw/attitude",
            "mavros_msgs/msg/AttitudeTarget",
            steps - 1.0,
        ),
        (
            "/subt/obstacles",
            "visualization_msgs/msg/MarkerArray",
            steps - 1.0,
        ),
        ("/tf", "tf2_msgs/msg/TFMessage", steps - 1.0),
        ("/subt/path", "nav_msgs/msg/Path", 6.0),
    ] {
        let t = &v["topics"][topic];
        assert_eq!(t["schema"], schema, "{topic}: {t}");
        assert_eq!(t["encoding"], "cdr", "{topic}");
        assert!(t["count"].as_f64().unwrap() >= at_least, "{topic}: {t}");
    }
    // the /tf poses are log.csv's true pose at the same step
    let (header, rows) = log_without_timing(&with);
    let col = |n: &str| {
        header
            .iter()
            .filter(|h| !h.starts_with("solve"))
            .position(|h| h == n)
            .unwrap()
    };
    let tf = v["tf"].as_array().unwrap();
    assert_eq!(tf.len(), rows.len(), "one /tf per control step");
    for (p, r) in tf.iter().zip(&rows) {
        assert_eq!(p["frame"], "map");
        assert_eq!(p["child"], "base_link");
        for (k, c) in [("t", "t_s"), ("x", "x_m"), ("y", "y_m"), ("z", "z_m")] {
            let want: f64 = r[col(c)].parse().unwrap();
            let got = p[k].as_f64().unwrap();
            // log.csv has 3 (t) and 4 (x, y, z) decimals
            assert!((want - got).abs() <= 5.1e-5, "{k}: {got} vs log.csv {want}");
        }
    }
    for th in v["thrust"].as_array().unwrap() {
        let th = th.as_f64().unwrap();
        assert!((0.0..=1.0).contains(&th), "thrust {th}");
    }
    for s in v["scans"].as_array().unwrap() {
        assert!(s["n"].as_u64().unwrap() >= 8);
    }
    assert!(v["markers"].as_array().unwrap().iter().all(|n| n == 6));
    assert!(
        v["path_len"].as_u64().unwrap() >= 20,
        "the final path holds the run at 4 Hz"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
