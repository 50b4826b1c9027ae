//! The paper's S-tunnel and blockage trials flown with the navigator in its own process over
//! MAVLink: `subt sim --link mavlink:udpout:127.0.0.1:P --lockstep` plays PX4
//! (`crates/subt-cli/src/sim_link.rs`), `subt fly --mavlink udpin:127.0.0.1:P --lockstep`
//! navigates on its own EKF (`[onboard] velocity_source = "ekf"`: IMU, optical flow and
//! downward range, as in process). Each must end like the in-process run of the same
//! scenario and seed (flown here too): no collision, the mission completed (returned and
//! landed for the blockage), min clearance and nearest wall within 0.1 m. Loopback, free
//! ports, every process bounded by a time-out. The S-tunnel is flown once more with the
//! ArduCopter personality (GUIDED_NOGPS, `GUID_OPTIONS` = 8).

mod support;
use support::{free_udp_port, scratch, wait_bounded};

use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::Value;

/// One pair of processes at a time (the machine is small; lockstep keeps them deterministic
/// anyway).
static SERIAL: Mutex<()> = Mutex::new(());

/// Wall-time bound of one flight (both processes) on a loaded 2-core machine.
const FLIGHT_LIMIT: Duration = Duration::from_secs(60);

const TOLERANCE_M: f64 = 0.1;

fn subt() -> &'static str {
    env!("CARGO_BIN_EXE_subt")
}

fn metrics(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("metrics.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The smallest true distance along the four horizontal axes, m.
fn nearest_wall_m(m: &Value) -> f64 {
    ["dxp", "dxm", "dyp", "dym"]
        .iter()
        .map(|a| m["axes"][a]["min_true_m"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min)
}

fn in_process(scenario: &str, dir: &Path) -> Value {
    let mut child = Command::new(subt())
        .args(["sim", "--scenario", scenario, "--quiet", "--out"])
        .arg(dir)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    assert!(wait_bounded(&mut child, FLIGHT_LIMIT, "in-process subt sim").success());
    metrics(dir)
}

/// Flies `scenario` with `subt fly` as the navigator; the simulator's metrics and the
/// navigator's flight summary.
fn over_mavlink(scenario: &str, velocity_mps: f64, autopilot: &str, dir: &Path) -> (Value, Value) {
    let port = free_udp_port();
    let config = dir.join("fly.toml");
    // the paper trials pin `paper-axes` and no spike filter in their scenario files: the same
    // navigator on board
    std::fs::write(
        &config,
        "[onboard]\nvelocity_source = \"ekf\"\n[perception]\nmode = \"paper-axes\"\nspike_filter = false\n",
    )
    .unwrap();
    let fly_dir = dir.join("fly");
    let sim_dir = dir.join("sim");
    let mut fly = Command::new(subt())
        .arg("--config")
        .arg(&config)
        .args([
            "fly",
            "--mavlink",
            &format!("udpin:127.0.0.1:{port}"),
            "--lockstep",
        ])
        .args([
            "--velocity",
            &velocity_mps.to_string(),
            "--autopilot",
            autopilot,
            "--duration",
            "120",
            "--log",
        ])
        .arg(&fly_dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut sim = Command::new(subt())
        .args([
            "sim",
            "--scenario",
            scenario,
            "--quiet",
            "--lockstep",
            "--autopilot",
            autopilot,
        ])
        .args(["--link", &format!("mavlink:udpout:127.0.0.1:{port}"), "--out"])
        .arg(&sim_dir)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let sim_status = wait_bounded(&mut sim, FLIGHT_LIMIT, "subt sim --link");
    // Ctrl-C: the navigator writes its metrics.json and ends
    let _ = Command::new("kill")
        .args(["-INT", &fly.id().to_string()])
        .status();
    let fly_status = wait_bounded(&mut fly, Duration::from_secs(10), "subt fly --lockstep");
    assert!(sim_status.success(), "subt sim --link failed");
    assert!(fly_status.success(), "subt fly failed");
    let flight: Value =
        serde_json::from_str(&std::fs::read_to_string(fly_dir.join("metrics.json")).unwrap()).unwrap();
    (metrics(&sim_dir), flight["flight"].clone())
}

fn check(scenario: &str, velocity_mps: f64, autopilot: &str, final_phase: &str) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch(&format!("{scenario}-{autopilot}"));
    let started = Instant::now();
    let reference = in_process(scenario, &dir.join("in_process"));
    let (remote, flight) = over_mavlink(scenario, velocity_mps, autopilot, &dir);
    let wall_s = started.elapsed().as_secs_f64();

    let (c0, c1) = (
        reference["min_clearance_m"].as_f64().unwrap(),
        remote["min_clearance_m"].as_f64().unwrap(),
    );
    let (w0, w1) = (nearest_wall_m(&reference), nearest_wall_m(&remote));
    eprintln!(
        "{scenario} ({autopilot}): min clearance {c0:.3} m in process, {c1:.3} m over MAVLink; nearest wall \
         {w0:.3} / {w1:.3} m; ended {} / {} ({} / {}); {wall_s:.1} s wall",
        reference["end_reason"], remote["end_reason"], reference["final_phase"], remote["final_phase"]
    );
    assert_eq!(reference["collided"], false);
    assert_eq!(remote["collided"], false, "collided over MAVLink");
    assert_eq!(remote["end_reason"], "mission_done", "{remote:#}");
    assert_eq!(remote["final_phase"], final_phase);
    assert_eq!(remote["final_phase"], reference["final_phase"]);
    assert_eq!(remote["returned"], reference["returned"]);
    assert!(
        (c1 - c0).abs() <= TOLERANCE_M,
        "min clearance {c1} vs {c0} in process"
    );
    assert!(
        (w1 - w0).abs() <= TOLERANCE_M,
        "nearest wall {w1} vs {w0} in process"
    );

    // the link itself: every tick answered, offboard entered once by the simulated pilot and
    // never lost, every setpoint usable; the navigator flew without fallbacks or brakes
    let link = &remote["link"];
    assert_eq!(link["lockstep"], true);
    assert_eq!(link["link"]["lockstep_timeouts"], 0, "{link:#}");
    let fc = &link["flight_controller"];
    assert_eq!(fc["engagements"], 1, "{link:#}");
    assert_eq!(fc["offboard_losses"], 0, "{link:#}");
    assert_eq!(fc["rejected_setpoints"], 0, "{link:#}");
    assert!(fc["setpoints"].as_u64().unwrap() > 500, "{link:#}");
    assert_eq!(flight["fallbacks"], 0, "{flight:#}");
    assert_eq!(flight["stale_events"], 0, "{flight:#}");
    // the simulator's mission reached the navigator: `return` and `land` for the blockage
    assert_eq!(
        flight["commands"], link["link"]["commands_sent"],
        "{flight:#} {link:#}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn s_tunnel_over_mavlink_ends_like_in_process() {
    check("paper_s_tunnel_3p5x3", 1.2, "px4", "done");
}

#[test]
fn s_tunnel_with_ardupilot_over_mavlink_ends_like_in_process() {
    check("paper_s_tunnel_3p5x3", 1.2, "ardupilot", "done");
}

#[test]
fn blockage_return_over_mavlink_ends_like_in_process() {
    check("paper_blockage_return", 0.5, "px4", "landed");
}

/// `log.csv` without its timing columns (wall and CPU time of each step).
fn log_without_timing(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<bool> = header.iter().map(|c| !c.starts_with("solve_")).collect();
    assert!(keep.iter().any(|k| !k), "no timing column in {header:?}");
    text.lines()
        .map(|l| {
            l.split(',')
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(v, _)| v)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

#[test]
fn lockstep_flights_are_deterministic() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let logs: Vec<Vec<String>> = (0..2)
        .map(|k| {
            let dir = scratch(&format!("repeat-{k}"));
            over_mavlink("paper_s_tunnel_3p5x3", 1.2, "px4", &dir);
            let log = log_without_timing(&dir.join("sim"));
            let _ = std::fs::remove_dir_all(&dir);
            log
        })
        .collect();
    assert!(logs[0].len() > 1000, "{} rows", logs[0].len());
    assert_eq!(logs[0].len(), logs[1].len());
    for (k, (a, b)) in logs[0].iter().zip(&logs[1]).enumerate() {
        assert_eq!(a, b, "row {k} differs between two lockstep flights");
    }
}
