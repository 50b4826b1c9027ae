//! `subt replay --mcap` on a rosbag2 MCAP written by an independent library (Python
//! `rosbags`, the script `crates/subt-ros2/tests/py/carmen_to_mcap.py`) from a shared CARMEN
//! log: the obstacle distances and `psi` must be the same as `subt replay --carmen` on that
//! log (bit for bit: the reader widens the bag's f32 fields back to the logged decimals and
//! fractions of pi). Skips without the shared logs or Python `rosbags`, except with CI=true.

use std::path::{Path, PathBuf};
use std::process::Command;

fn ci() -> bool {
    std::env::var("CI").as_deref() == Ok("true")
}

fn skip(why: &str) {
    assert!(!ci(), "CI=true and {why}");
    eprintln!("SKIP: {why}");
}

fn carmen_log(name: &str) -> Option<PathBuf> {
    let shared = match std::env::var_os("SUBT_SHARED") {
        Some(dir) => PathBuf::from(dir),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    };
    let path = shared.join("data/carmen_corridor_logs").join(name);
    if path.is_file() {
        return Some(path);
    }
    skip(&format!("the shared CARMEN log is missing at {}", path.display()));
    None
}

fn has_rosbags() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import rosbags.rosbag2, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        skip("Python package rosbags is not installed (tools/ci_python.sh)");
    }
    ok
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("subt-replay-mcap-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn subt_replay(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_subt"))
        .arg("replay")
        .args(args)
        .output()
        .expect("run subt");
    assert!(
        out.status.success(),
        "subt replay {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    (
        header,
        lines
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect(),
    )
}

fn same_as_carmen(log: &str, range_max: &str, distro: &str, bag_dir_itself: bool) {
    let (Some(log_path), true) = (carmen_log(log), has_rosbags()) else {
        return;
    };
    let dir = scratch(log);
    let bag = dir.join("bag");
    let py = Path::new(env!("CARGO_MANIFEST_DIR")).join("../subt-ros2/tests/py/carmen_to_mcap.py");
    let out = Command::new("timeout")
        .args(["120", "python3"])
        .arg(&py)
        .arg(&log_path)
        .arg(&bag)
        .args([range_max, distro])
        .output()
        .expect("run python3");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        bag.join("metadata.yaml").is_file(),
        "rosbags wrote a rosbag2 directory"
    );
    let mcap = bag.join("bag.mcap");
    assert!(mcap.is_file());
    let (c_csv, m_csv) = (dir.join("carmen.csv"), dir.join("mcap.csv"));
    let c_out = c_csv.to_str().unwrap();
    subt_replay(&[
        "--carmen",
        log_path.to_str().unwrap(),
        "--range-max-m",
        range_max,
        "--output",
        c_out,
    ]);
    let input = if bag_dir_itself { &bag } else { &mcap };
    subt_replay(&[
        "--mcap",
        input.to_str().unwrap(),
        "--output",
        m_csv.to_str().unwrap(),
    ]);
    let (header, c) = rows(&c_csv);
    let (header_m, m) = rows(&m_csv);
    assert_eq!(header, header_m, "same CSV columns as --carmen");
    assert_eq!(c.len(), m.len(), "one row per scan");
    assert!(c.len() > 100);
    let idx = |name: &str| header.iter().position(|h| h == name).unwrap();
    let compared = [
        "d_x_plus_m",
        "d_x_minus_m",
        "d_y_plus_m",
        "d_y_minus_m",
        "d_z_plus_m",
        "psi_rad",
        "x_m",
        "y_m",
        "valid_beams",
        "skipped_beams",
    ];
    for (k, (rc, rm)) in c.iter().zip(&m).enumerate() {
        for name in compared {
            let i = idx(name);
            assert_eq!(
                rc[i], rm[i],
                "{log} scan {k}: {name} differs (carmen {} vs mcap {})",
                rc[i], rm[i]
            );
        }
        let (hc, hm): (f64, f64) = (
            rc[idx("h_rad")].parse().unwrap(),
            rm[idx("h_rad")].parse().unwrap(),
        );
        assert!((hc - hm).abs() < 1e-9, "{log} scan {k}: h {hc} vs {hm}");
        assert_eq!(rm[idx("gyro_source")], if k == 0 { "none" } else { "rate" });
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn aces_bag_replays_like_the_carmen_log() {
    same_as_carmen("aces-corrected.log", "50.0", "jazzy", true);
}

#[test]
fn intel_bag_replays_like_the_carmen_log() {
    same_as_carmen("intel-corrected.log", "81.83", "humble", false);
}
