//! Real time over MAVLink, and the navigator dies: `subt sim --link` (PX4 personality,
//! `crates/subt-cli/src/sim_link.rs`) keeps flying, enters the offboard-loss failsafe after
//! `COM_OF_LOSS_T` (a level hold at climb rate 0) and counts it in `metrics.json`; the vehicle
//! does not collide. About 10 s of wall time (the flight is 9 s in real time); loopback, a
//! free port, every process bounded.

use std::net::UdpSocket;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

fn wait_bounded(child: &mut Child, limit: Duration, what: &str) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn killing_the_navigator_in_real_time_is_an_offboard_loss_and_a_hold() {
    let subt = env!("CARGO_BIN_EXE_subt");
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let dir = std::env::temp_dir().join(format!("subt-sim-link-failsafe-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("fly.toml");
    std::fs::write(&config, "[onboard]\nvelocity_source = \"ekf\"\n").unwrap();
    let mut fly = Command::new(subt)
        .arg("--config")
        .arg(&config)
        .args([
            "fly",
            "--mavlink",
            &format!("udpin:127.0.0.1:{port}"),
            "--duration",
            "60",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let sim_dir = dir.join("sim");
    let mut sim = Command::new(subt)
        .args([
            "sim",
            "--scenario",
            "paper_blockage_return",
            "--duration",
            "9",
            "--quiet",
        ])
        .args(["--link", &format!("mavlink:udpout:127.0.0.1:{port}"), "--out"])
        .arg(&sim_dir)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // engaged after ~1 s of setpoints; the navigator dies mid take-off
    std::thread::sleep(Duration::from_secs(5));
    let _ = fly.kill();
    let _ = fly.wait();
    assert!(wait_bounded(&mut sim, Duration::from_secs(60), "subt sim --link").success());

    let m: Value =
        serde_json::from_str(&std::fs::read_to_string(sim_dir.join("metrics.json")).unwrap()).unwrap();
    let link = &m["link"];
    eprintln!("{link:#}");
    assert_eq!(m["collided"], false);
    assert_eq!(link["lockstep"], false);
    let fc = &link["flight_controller"];
    assert_eq!(fc["engagements"], 1, "the simulated pilot engaged once");
    assert!(fc["setpoints"].as_u64().unwrap() > 40, "{fc:#}");
    assert_eq!(fc["offboard_losses"], 1, "{fc:#}");
    // killed at ~5 s, lost at ~6 s, held until 9 s: at least 1 s of 20 Hz periods
    assert!(fc["failsafe_periods"].as_u64().unwrap() >= 20, "{fc:#}");
    // the hold is level at the altitude it had: the last command is level, near hover thrust
    let log = std::fs::read_to_string(sim_dir.join("log.csv")).unwrap();
    let header: Vec<&str> = log.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let last: Vec<f64> = log
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap_or(f64::NAN))
        .collect();
    assert_eq!(last[col("cmd_pitch_rad")], 0.0);
    assert_eq!(last[col("cmd_roll_rad")], 0.0);
    assert!(
        (last[col("cmd_thrust_mps2")] - 9.81).abs() < 0.5,
        "{}",
        last[col("cmd_thrust_mps2")]
    );
    assert!(last[col("z_m")].is_finite());
    let _ = std::fs::remove_dir_all(&dir);
}
