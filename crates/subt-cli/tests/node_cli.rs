//! `subt node` from the command line, on loopback only: the settings file's `[ros2]` and
//! `[onboard]` sections reach the node (and not the core's settings), a run with no ROS
//! peers streams hover setpoints and stays idle, and a bad `[ros2]` value is an error that
//! names the field.

use std::process::Command;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("subt-node-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn node_runs_idle_without_peers_and_names_bad_fields() {
    let dir = scratch("cfg");
    let domain = 201 + std::process::id() % 30;
    let cfg = dir.join("node.toml");
    std::fs::write(
        &cfg,
        format!(
            "[ros2]\ndomain_id = {domain}\ninterfaces = [\"127.0.0.1\"]\ndistro = \"humble\"\n\
             [ros2.topics]\nscan = \"/front/scan\"\n[onboard]\nhover_throttle = 0.4\n\
             [navigator]\nsafety_distance_m = 0.8\n"
        ),
    )
    .unwrap();
    let log = dir.join("run");
    let out = Command::new("timeout")
        .arg("60")
        .arg(env!("CARGO_BIN_EXE_subt"))
        .arg("--config")
        .arg(&cfg)
        .args(["node", "--duration", "1.5", "--log"])
        .arg(&log)
        .output()
        .expect("run subt");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains(&format!("domain {domain}")), "{stderr}");
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let steps = summary["steps"].as_u64().unwrap();
    assert!((20..=32).contains(&steps), "about 1.5 s at 20 Hz: {summary}");
    assert_eq!(summary["final_phase"], "idle");
    assert_eq!(summary["domain_id"], domain);
    let csv = std::fs::read_to_string(log.join("log.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, steps + 1, "a log row per step");
    assert!(log.join("node.json").is_file());

    std::fs::write(&cfg, "[ros2]\ntype_mask = 128\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_subt"))
        .arg("--config")
        .arg(&cfg)
        .args(["node", "--duration", "1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("ros2.type_mask"), "{stderr}");
    let out = Command::new(env!("CARGO_BIN_EXE_subt"))
        .args(["node", "--distro", "rolling", "--duration", "1"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("--distro"));
    let _ = std::fs::remove_dir_all(&dir);
}
