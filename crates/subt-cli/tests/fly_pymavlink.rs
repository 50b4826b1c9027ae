//! `subt fly` against a flight controller played by pymavlink (`MAVLINK20=1`), the script
//! `crates/subt-mavlink/tests/py/fake_fc.py`: PX4 and ArduCopter personalities, a 2D corridor,
//! a point mass flown by the SET_ATTITUDE_TARGET it receives. On loopback, free ports,
//! bounded by time-outs. Without pymavlink these tests fail under `CI=true` and skip
//! otherwise (`tools/ci_python.sh` installs it).

use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::Value;

/// The flights are timed: one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

const HOVER_THROTTLE: f64 = 0.5;

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../subt-mavlink/tests/py/fake_fc.py")
}

fn pymavlink_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import pymavlink"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("pymavlink is missing under CI=true: tools/ci_python.sh installs it");
        }
        eprintln!("SKIPPED: pymavlink is not installed (run tools/ci_python.sh)");
    }
    ok
}

fn free_udp_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn wait_bounded(child: &mut Child, limit: Duration, what: &str) -> std::process::ExitStatus {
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
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// One flight: the FC's record, `subt fly`'s summary (stdout JSON), its stderr.
struct Flight {
    fc: Value,
    summary: Value,
    stderr: String,
    dir: PathBuf,
}

impl Flight {
    fn setpoints(&self) -> &Vec<Value> {
        self.fc["setpoints"].as_array().unwrap()
    }
    fn states(&self) -> &Vec<Value> {
        self.fc["states"].as_array().unwrap()
    }
    fn t_engaged(&self) -> f64 {
        let a = self.fc["t_armed"].as_f64().expect("armed");
        let o = self.fc["t_offboard"].as_f64().expect("offboard granted");
        a.max(o)
    }
    /// First status text containing `needle` after `after_s`.
    fn text_time(&self, needle: &str, after_s: f64) -> Option<f64> {
        self.fc["statustexts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| (s[0].as_f64().unwrap(), s[1].as_str().unwrap().to_string()))
            .find(|(t, text)| *t >= after_s && text.contains(needle))
            .map(|(t, _)| t)
    }
    /// The state record nearest to `t_s`: `[t, n, e, z, vn, ve, vz, yaw, engaged]`.
    fn state_at(&self, t_s: f64) -> Vec<f64> {
        let s = self
            .states()
            .iter()
            .min_by(|a, b| {
                let da = (a[0].as_f64().unwrap() - t_s).abs();
                let db = (b[0].as_f64().unwrap() - t_s).abs();
                da.total_cmp(&db)
            })
            .unwrap();
        s.as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    }
}

/// Setpoint record: `[t, time_boot_ms, mask, qw, qx, qy, qz, p, q, r, thrust, sys, comp]`.
fn sp(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn euler(s: &[f64]) -> (f64, f64, f64) {
    let (w, x, y, z) = (s[3], s[4], s[5], s[6]);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    (roll, pitch, yaw)
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

fn fly(name: &str, duration_s: f64, fly_args: &[&str], fc_args: &[&str]) -> Flight {
    let port = free_udp_port();
    let dir = std::env::temp_dir().join(format!("subt_fly_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let url = format!("udpin:127.0.0.1:{port}");
    let fly_duration = format!("{}", duration_s + 1.0);
    std::fs::create_dir_all(&dir).unwrap();
    let fc_json = dir.join("fc.json");
    let subt_err = dir.join("subt.stderr");
    // files, not pipes: a full pipe would block a child that the test is not reading yet
    let mut subt = Command::new(env!("CARGO_BIN_EXE_subt"))
        .args(["fly", "--mavlink", &url, "--duration", &fly_duration, "--log"])
        .arg(&dir)
        .args(fly_args)
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(&subt_err).unwrap())
        .spawn()
        .expect("spawn subt fly");
    std::thread::sleep(Duration::from_millis(300));
    let fc = Command::new("python3")
        .arg(script())
        .args([
            "--port",
            &port.to_string(),
            "--duration",
            &duration_s.to_string(),
            "--out",
        ])
        .arg(&fc_json)
        .args(fc_args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn python3 fake_fc.py");
    let limit = Duration::from_secs_f64(duration_s + 30.0);
    {
        let mut fc = fc;
        let status = wait_bounded(&mut fc, limit, "fake_fc.py");
        let out = fc.wait_with_output().unwrap();
        assert!(
            status.success(),
            "fake_fc.py failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let status = wait_bounded(&mut subt, limit, "subt fly");
    let out = subt.wait_with_output().unwrap();
    let stderr = std::fs::read_to_string(&subt_err).unwrap_or_default();
    assert!(status.success(), "subt fly failed: {stderr}");
    let summary: Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("summary: {e}: {stderr}"));
    let fc: Value = serde_json::from_str(&std::fs::read_to_string(&fc_json).unwrap()).expect("FC JSON");
    assert!(fc.get("error").is_none(), "FC: {}", fc["error"]);
    Flight {
        fc,
        summary,
        stderr,
        dir,
    }
}

/// Setpoints per second over `[t0, t1]` (FC receive times), and the longest gap.
fn rate_and_gap(f: &Flight, t0: f64, t1: f64) -> (f64, f64) {
    let ts: Vec<f64> = f
        .setpoints()
        .iter()
        .map(|s| s[0].as_f64().unwrap())
        .filter(|t| (t0..=t1).contains(t))
        .collect();
    let gap = ts.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    ((ts.len() as f64 - 1.0) / (ts.last().unwrap() - ts[0]), gap)
}

#[test]
fn px4_handshake_rate_frames_yaw_and_report() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !pymavlink_available() {
        return;
    }
    let f = fly(
        "px4",
        16.0,
        &["--autopilot", "px4"],
        &[
            "--autopilot",
            "px4",
            "--wall-north-m",
            "4.5",
            "--start-yaw-deg",
            "20",
            "--pilot-offboard-at",
            "1.2",
            "--pilot-arm-at",
            "1.3",
        ],
    );
    let t_eng = f.t_engaged();
    // PX4 granted OFFBOARD only after > 1 s of > 2 Hz setpoints: the stream came first
    let first = sp(&f.setpoints()[0])[0];
    assert!(
        t_eng > first + 1.0,
        "engaged at {t_eng}, first setpoint at {first}"
    );
    // rate before and after the hand-shake: 20 Hz within 10 %, no gap over 0.15 s
    let (r0, g0) = rate_and_gap(&f, first, t_eng);
    let (r1, g1) = rate_and_gap(&f, t_eng + 0.5, 15.5);
    for (r, g, when) in [(r0, g0, "before"), (r1, g1, "after")] {
        assert!(
            (18.0..=22.0).contains(&r),
            "setpoint rate {when} the hand-shake: {r} Hz"
        );
        assert!(g < 0.15, "setpoint gap {when} the hand-shake: {g} s");
    }
    // no mission before armed + offboard: neutral hover setpoints only
    let t_takeoff = f.text_time("mission takeoff", 0.0).expect("takeoff status text");
    assert!(
        t_takeoff >= t_eng,
        "mission started at {t_takeoff} before engagement at {t_eng}"
    );
    for s in f.setpoints().iter().map(sp).filter(|s| s[0] < t_eng) {
        let (roll, pitch, _) = euler(&s);
        assert!(
            roll.abs() < 1e-6 && pitch.abs() < 1e-6,
            "tilted setpoint before engagement: {s:?}"
        );
        assert!(
            (s[10] - HOVER_THROTTLE).abs() < 1e-6,
            "non-hover thrust before engagement: {s:?}"
        );
    }
    // PX4 mask: roll and pitch rates ignored, yaw rate as feed-forward, attitude and thrust used
    for s in f.setpoints().iter().map(sp) {
        assert_eq!(s[2] as u8, 3, "PX4 type_mask");
        let norm = (s[3] * s[3] + s[4] * s[4] + s[5] * s[5] + s[6] * s[6]).sqrt();
        assert!((norm - 1.0).abs() < 1e-3, "|q| = {norm}");
        assert!((0.0..=1.0).contains(&s[10]), "thrust {}", s[10]);
        assert_eq!((s[11], s[12]), (1.0, 1.0), "target system/component");
    }
    // yaw via q: each step's yaw change is the yaw-rate feed-forward times the step
    let sps: Vec<Vec<f64>> = f
        .setpoints()
        .iter()
        .map(sp)
        .filter(|s| s[0] > t_eng + 0.2)
        .collect();
    let (mut turned, mut integral) = (0.0, 0.0);
    for w in sps.windows(2) {
        let dt = (w[1][1] - w[0][1]) / 1000.0;
        let dyaw = wrap(euler(&w[1]).2 - euler(&w[0]).2);
        let expected = w[1][9] * dt;
        assert!(
            (dyaw - expected).abs() < w[1][9].abs() * 0.0015 + 2e-5,
            "yaw step {dyaw} vs rate x dt {expected}"
        );
        turned += dyaw;
        integral += expected;
    }
    assert!(
        integral.abs() > 0.1,
        "the heading correction should turn the vehicle ({integral} rad)"
    );
    assert!(
        (turned - integral).abs() < 0.02,
        "yaw in q {turned} vs integral of the rate {integral}"
    );
    // started 20 deg right of the corridor: it turned left (NED yaw decreases)
    assert!(integral < 0.0, "turned the wrong way: {integral}");
    // it took off, flew north (forward), and stopped short of the wall at 4.5 m
    let states: Vec<Vec<f64>> = f
        .states()
        .iter()
        .map(|s| {
            s.as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        })
        .collect();
    let max_z = states.iter().map(|s| s[3]).fold(0.0, f64::max);
    assert!(max_z > 0.8, "no take-off: max z {max_z}");
    let max_n = states.iter().map(|s| s[1]).fold(f64::MIN, f64::max);
    assert!(max_n > 1.5, "did not fly forward (north): {max_n} m");
    // it keeps about d_s = 1 m (the point mass is not the NMPC's model: some slack)
    assert!(
        max_n < 4.5 - 0.8,
        "came within {:.2} m of the wall ahead",
        4.5 - max_n
    );
    let end = f.state_at(15.8);
    assert!(
        end[4].abs() < 0.15,
        "still moving toward the wall at the end: vn {}",
        end[4]
    );
    // braking before the wall: nose up (FRD pitch > 0) while still moving north near it
    let braking = f.setpoints().iter().map(sp).any(|s| {
        let st = f.state_at(s[0]);
        st[1] > 4.5 - 2.0 && st[4] > 0.1 && euler(&s).1 > 0.01
    });
    assert!(braking, "no nose-up setpoint while approaching the wall");
    assert_eq!(f.summary["signing_drops"], 0);
    // without --engage it never switched mode or armed by itself
    let commands = f.fc["commands_in"].as_array().unwrap();
    assert!(commands.is_empty(), "commands without --engage: {commands:?}");
    // the run directory makes the report's figures
    let out = Command::new(env!("CARGO_BIN_EXE_subt"))
        .arg("report")
        .arg(&f.dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "subt report: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    for fig in [
        "top_view.png",
        "distances.png",
        "heading_rate.png",
        "solver_time.png",
    ] {
        assert!(f.dir.join(fig).exists(), "{fig} missing");
    }
    let _ = std::fs::remove_dir_all(&f.dir);
}

#[test]
fn arducopter_mask_thrust_and_wall_on_the_left() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !pymavlink_available() {
        return;
    }
    let f = fly(
        "ardu",
        11.0,
        &["--autopilot", "ardupilot"],
        &[
            "--autopilot",
            "ardupilot",
            "--start-east-m",
            "-0.9",
            "--pilot-offboard-at",
            "0.8",
            "--pilot-arm-at",
            "0.9",
        ],
    );
    let t_eng = f.t_engaged();
    assert!(f.text_time("mission takeoff", t_eng).is_some(), "{}", f.stderr);
    for s in f.setpoints().iter().map(sp) {
        let mask = s[2] as u8;
        assert_eq!(
            mask & 7,
            7,
            "ArduCopter needs all three rate bits equal (here all ignored): {mask}"
        );
        assert_eq!(
            mask & (32 | 64 | 128),
            0,
            "attitude and thrust must be used: {mask}"
        );
        assert_eq!(
            (s[7], s[8], s[9]),
            (0.0, 0.0, 0.0),
            "rates must be zero when ignored"
        );
        assert!((0.0..=1.0).contains(&s[10]));
    }
    // the wall on the left (west, 0.6 m away, inside d_s = 1 m): it moves right (east)
    let start = f.state_at(t_eng);
    let end = f.state_at(10.8);
    assert!(end[3] > 0.6, "no take-off: z {}", end[3]);
    assert!(
        end[2] > start[2] + 0.25,
        "did not move away from the left wall: east {} -> {}",
        start[2],
        end[2]
    );
    // thrust near the hover throttle once steady
    let late: Vec<f64> = f
        .setpoints()
        .iter()
        .map(sp)
        .filter(|s| s[0] > 9.0)
        .map(|s| s[10])
        .collect();
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    assert!((mean - HOVER_THROTTLE).abs() < 0.08, "mean thrust {mean}");
    let _ = std::fs::remove_dir_all(&f.dir);
}

fn key_file() -> (PathBuf, String) {
    let key = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff".to_string();
    let p = std::env::temp_dir().join(format!("subt_fly_key_{}", std::process::id()));
    std::fs::write(&p, format!("{key}\n")).unwrap();
    (p, key)
}

#[test]
fn signing_drops_a_spoofed_unsigned_scan() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !pymavlink_available() {
        return;
    }
    let (path, key) = key_file();
    let fc = [
        "--pilot-offboard-at",
        "1.2",
        "--pilot-arm-at",
        "1.3",
        "--spoof-from",
        "7.0",
    ];
    let mut fc_signed: Vec<&str> = fc.to_vec();
    fc_signed.extend(["--key", key.as_str()]);
    let f = fly(
        "signed",
        11.0,
        &["--signing-key", path.to_str().unwrap()],
        &fc_signed,
    );
    // the FC accepts only signed setpoints, so a flight at all means ours were signed
    let end = f.state_at(10.8);
    assert!(end[3] > 0.6, "no take-off with signing: {}", f.stderr);
    assert!(
        end[4] > 0.3,
        "the spoofed wall at 0.5 m stopped the vehicle: vn {}",
        end[4]
    );
    assert!(
        f.summary["signing_drops"].as_u64().unwrap() >= 40,
        "drops {}",
        f.summary["signing_drops"]
    );
    // the same spoof without signing does stop it (the test can fail)
    let f = fly("unsigned", 11.0, &[], &fc);
    let end = f.state_at(10.8);
    assert!(
        end[4] < 0.2,
        "without signing the spoofed wall should brake: vn {}",
        end[4]
    );
    assert_eq!(f.summary["signing_drops"], 0);
    let _ = std::fs::remove_file(path);
}

#[test]
fn stale_scan_brakes_then_resumes() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !pymavlink_available() {
        return;
    }
    let f = fly(
        "stale",
        14.0,
        &[],
        &[
            "--pilot-offboard-at",
            "1.2",
            "--pilot-arm-at",
            "1.3",
            "--scan-gap",
            "7.5",
            "10.0",
        ],
    );
    let before = f.state_at(7.4);
    assert!(before[4] > 0.35, "not cruising before the gap: vn {}", before[4]);
    let t_brake = f.text_time("scan stale", 7.0).expect("a brake status text");
    // scan timeout 0.5 s + one control period + a little scheduling
    assert!(t_brake < 7.5 + 0.5 + 0.15, "brake announced at {t_brake}");
    // within one control period the pitch goes nose up (FRD pitch > 0): braking
    // (the step's setpoint goes out just before its status text; the previous one 50 ms earlier)
    let first = f
        .setpoints()
        .iter()
        .map(sp)
        .find(|s| s[0] >= t_brake - 0.03)
        .unwrap();
    assert!(
        euler(&first).1 > 0.05,
        "the brake's first setpoint is not nose up: {first:?}"
    );
    let cruise = f
        .setpoints()
        .iter()
        .map(sp)
        .rfind(|s| s[0] < t_brake - 0.03)
        .unwrap();
    assert!(
        euler(&cruise).1 < 0.01,
        "already braking before the brake: {cruise:?}"
    );
    let during = f.state_at(9.9);
    assert!(
        during[4].abs() < 0.15,
        "still moving at the end of the gap: vn {}",
        during[4]
    );
    let t_resume = f.text_time("resuming", t_brake).expect("a resume status text");
    assert!((10.0..10.4).contains(&t_resume), "resumed at {t_resume}");
    let after = f.state_at(13.8);
    assert!(after[4] > 0.3, "did not resume the cruise: vn {}", after[4]);
    assert!(f.summary["stale_events"].as_u64().unwrap() >= 1, "{}", f.summary);
    let log = std::fs::read_to_string(f.dir.join("log.csv")).unwrap();
    assert!(log.contains("stale_scan"), "the log names the brake");
    let _ = std::fs::remove_dir_all(&f.dir);
}

#[test]
fn engage_then_return_to_launch() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !pymavlink_available() {
        return;
    }
    // no pilot: only --engage switches to OFFBOARD and arms; the FC then sends RTL to comp 191
    let f = fly("rtl", 20.0, &["--engage"], &["--pilot", "no", "--rtl-at", "7.5"]);
    let commands: Vec<u64> = f.fc["commands_in"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c[1].as_u64().unwrap())
        .collect();
    assert!(
        commands.contains(&176) && commands.contains(&400),
        "DO_SET_MODE and ARM expected: {commands:?}"
    );
    let t_eng = f.t_engaged();
    assert!(
        t_eng > 1.0,
        "engaged at {t_eng}: PX4 wants > 1 s of setpoints first"
    );
    let ack = f.fc["acks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a[1].as_u64() == Some(20))
        .expect("RTL ack");
    assert_eq!(ack[2].as_u64(), Some(0), "RTL accepted");
    let t_turn = f.text_time("mission turn", 7.5).expect("turn");
    let t_back = f.text_time("mission return", t_turn).expect("return");
    let (y0, y1) = (f.state_at(t_turn)[7], f.state_at(t_back + 0.5)[7]);
    let turned = wrap(y1 - y0).abs();
    assert!(
        (turned - std::f64::consts::PI).abs() < 0.35,
        "turned {turned} rad"
    );
    let before = f.state_at(7.4);
    let end = f.state_at(19.8);
    assert!(
        before[4] > 0.35,
        "not cruising north before the RTL: {}",
        before[4]
    );
    assert!(end[4] < -0.2, "not flying back south: vn {}", end[4]);
    assert_eq!(f.summary["commands"], 1);
    let _ = std::fs::remove_dir_all(&f.dir);
}

#[test]
fn ekf_velocity_source_flies_on_flow_imu_and_range() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    if !pymavlink_available() {
        return;
    }
    let cfg = std::env::temp_dir().join(format!("subt_fly_ekf_{}.toml", std::process::id()));
    std::fs::write(&cfg, "[onboard]\nvelocity_source = \"ekf\"\n").unwrap();
    let f = fly(
        "ekf",
        11.0,
        &["--config", cfg.to_str().unwrap()],
        &["--pilot-offboard-at", "1.2", "--pilot-arm-at", "1.3"],
    );
    let end = f.state_at(10.8);
    assert!(end[3] > 0.7, "no take-off: z {}", end[3]);
    assert!(
        (end[4] - 0.5).abs() < 0.1,
        "the EKF's velocity should hold vx_r = 0.5: vn {}",
        end[4]
    );
    let log = std::fs::read_to_string(f.dir.join("log.csv")).unwrap();
    let est_vx: Vec<f64> = log
        .lines()
        .skip(1)
        .filter(|l| l.contains(",cruise,"))
        .filter_map(|l| l.split(',').nth(11).and_then(|v| v.parse().ok()))
        .collect();
    let last = *est_vx.last().expect("cruise rows with an estimate");
    assert!((last - end[4]).abs() < 0.1, "EKF vx {last} vs truth {}", end[4]);
    let _ = std::fs::remove_file(cfg);
    let _ = std::fs::remove_dir_all(&f.dir);
}
