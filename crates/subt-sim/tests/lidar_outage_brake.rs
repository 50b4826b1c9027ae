//! A simulated lidar that stops for 1 s mid-cruise exercises the real stale brake of
//! `subt_onboard::Onboard` (`crates/subt-onboard/src/core.rs`), the one `subt fly` runs: the
//! in-process navigator brakes within one control period of the scan's timeout and resumes
//! on the first fresh scan (`crates/subt-sim/src/runner/controller.rs`).

use std::path::Path;

use subt_core::Settings;
use subt_onboard::Sensor;
use subt_sim::runner::{ClosedLoop, Scenario};

const TUNNEL: &str = r#"
[world.tunnel]
cross_section = { shape = "rectangular", width_m = 6.0, height_m = 4.0 }
segments = [{ kind = "straight", length_m = 40.0 }]
flight_height_m = 1.0
[start]
position = [2.0, 0.0, 0.0]
[reference]
altitude = 1.0
velocity = [0.5, 0.0]
[run]
duration = 14.0
[controller.solver]
backend = "sqp"
"#;

const OUTAGE_AT_S: f64 = 8.0;
const OUTAGE_S: f64 = 1.0;

fn parse(text: &str) -> Result<Scenario, subt_sim::SimError> {
    Scenario::from_toml_str(text, "test", "test.toml", Path::new("."), &Settings::default())
}

/// Flies the scenario step by step: `(t_s, brake)` of every step, and the loop.
fn fly(text: &str) -> (Vec<(f64, Option<Sensor>)>, ClosedLoop) {
    let s = parse(text).unwrap();
    let mut closed_loop = ClosedLoop::new(&s).unwrap();
    let mut brakes = Vec::new();
    loop {
        let t_s = closed_loop.time_s();
        let more = closed_loop.step();
        brakes.push((t_s, closed_loop.controller().brake()));
        if !more {
            break;
        }
    }
    (brakes, closed_loop)
}

#[test]
fn a_lidar_outage_brakes_within_one_period_and_resumes() {
    let text =
        format!("{TUNNEL}[sensors.lidar]\noutage = [{{ at_s = {OUTAGE_AT_S}, duration_s = {OUTAGE_S} }}]\n");
    let (brakes, closed_loop) = fly(&text);
    let ts = closed_loop.sample_time_s();
    let timeout = closed_loop.controller().onboard().settings().scan_timeout_s;
    let period = 1.0 / closed_loop.scenario().sensors.lidar.rate_hz;
    let last_scan_s = OUTAGE_AT_S - period;
    let first_scan_after_s = OUTAGE_AT_S + OUTAGE_S;

    let braked: Vec<f64> = brakes
        .iter()
        .filter(|(_, b)| b.is_some())
        .map(|(t, _)| *t)
        .collect();
    assert!(
        brakes.iter().all(|(_, b)| matches!(b, None | Some(Sensor::Scan))),
        "only the scan goes stale"
    );
    let (start_s, end_s) = (braked[0], *braked.last().unwrap());
    assert!(
        start_s - last_scan_s > timeout - 1e-9 && start_s - last_scan_s <= timeout + ts + 1e-9,
        "brake at {start_s} s for the last scan at {last_scan_s} s, timeout {timeout} s"
    );
    assert!(
        end_s < first_scan_after_s + 1e-9,
        "still braking at {end_s} s, the scans are back at {first_scan_after_s} s"
    );
    assert_eq!(
        braked.len() as f64,
        ((end_s - start_s) / ts).round() + 1.0,
        "one brake, without gaps"
    );
    eprintln!("brake {start_s:.2}..{end_s:.2} s, last scan {last_scan_s} s, timeout {timeout} s");
    let onboard = closed_loop.controller().onboard();
    assert_eq!(onboard.counters().stale_events, 1);

    let rows = closed_loop.rows();
    let row_at = |t: f64| rows.iter().find(|r| r.t_s >= t - 1e-9).unwrap();
    let cruise = row_at(start_s - 1.0);
    let first = row_at(start_s);
    assert!(
        first.command.pitch_rad < cruise.command.pitch_rad - 0.02 && first.command.pitch_rad < 0.0,
        "the brake's first command is not nose up: {} (cruise {})",
        first.command.pitch_rad,
        cruise.command.pitch_rad
    );
    let v_cruise = cruise.v_heading_mps[0];
    let v_braked = row_at(end_s).v_heading_mps[0];
    assert!(v_cruise > 0.4, "cruising at {v_cruise} m/s");
    assert!(
        v_braked < 0.6 * v_cruise,
        "slowed to {v_braked} m/s from {v_cruise}"
    );
    let v_after = rows.last().unwrap().v_heading_mps[0];
    eprintln!(
        "pitch {} -> {} rad; v {v_cruise} -> {v_braked} -> {v_after} m/s",
        cruise.command.pitch_rad, first.command.pitch_rad
    );
    assert!(v_after > 0.4, "resumed to {v_after} m/s");
    assert!(rows
        .iter()
        .all(|r| r.command.pitch_rad.is_finite() && r.command.thrust_mps2.is_finite()));
    // the log names each braked step, and the metrics count them as fallbacks
    let logged: Vec<f64> = rows
        .iter()
        .filter(|r| r.fallback == "brake:stale_scan")
        .map(|r| r.t_s)
        .collect();
    assert_eq!(logged, braked, "the log's brake steps");
    assert!(rows
        .iter()
        .all(|r| r.fallback.is_empty() || r.fallback == "brake:stale_scan"));
    let metrics = closed_loop.finish().metrics;
    assert_eq!(metrics.fallbacks, braked.len() as u64);
    assert_eq!(metrics.held_plans, 0);
    assert!(!metrics.collided);
}

#[test]
fn without_the_outage_nothing_brakes() {
    let (brakes, closed_loop) = fly(TUNNEL);
    assert!(brakes.iter().all(|(_, b)| b.is_none()));
    assert!(closed_loop.rows().iter().all(|r| r.fallback.is_empty()));
    assert_eq!(closed_loop.controller().onboard().counters().stale_events, 0);
}

#[test]
fn a_bad_outage_is_named() {
    let text = format!("{TUNNEL}[sensors.lidar]\noutage = [{{ at_s = 1.0, duration_s = 0.0 }}]\n");
    let e = match parse(&text).and_then(|s| ClosedLoop::new(&s).map(|_| ())) {
        Ok(()) => panic!("a 0 s outage was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("sensors.lidar.outage[0].duration_s"), "{e}");
}

/// A baseline stops for a stale scan by itself (`subt_baselines` `STALE_SCAN_S`): those steps
/// are logged as `brake:stale_scan` and counted in `metrics.fallbacks`, as the NMPC's are; a
/// flight without the outage logs none after the first scan.
#[test]
fn a_baselines_stale_scan_stop_is_logged_as_a_brake() {
    use subt_sim::runner::ControllerKind;
    for kind in [ControllerKind::VelocityClamp, ControllerKind::PotentialField] {
        for outage in [true, false] {
            let mut text = TUNNEL.to_string();
            if outage {
                text += &format!(
                    "[sensors.lidar]\noutage = [{{ at_s = {OUTAGE_AT_S}, duration_s = {OUTAGE_S} }}]\n"
                );
            }
            let mut s = parse(&text).unwrap();
            s.run.controller = kind;
            let outcome = ClosedLoop::selected(&s).unwrap().finish();
            let period = 1.0 / s.sensors.lidar.rate_hz;
            let braked: Vec<f64> = outcome
                .rows
                .iter()
                .filter(|r| r.fallback == "brake:stale_scan")
                .map(|r| r.t_s)
                .collect();
            // before the first scan the baseline has nothing to fly on either
            let in_flight: Vec<f64> = braked.iter().copied().filter(|t| *t > 2.0 * period).collect();
            if outage {
                let stale_s = subt_baselines::STALE_SCAN_S;
                let (first, last) = (in_flight[0], *in_flight.last().unwrap());
                assert!(
                    first > OUTAGE_AT_S - period + stale_s - 1e-9 && first < OUTAGE_AT_S + stale_s + 0.1,
                    "{kind}: stopped at {first} s"
                );
                assert!(
                    last < OUTAGE_AT_S + OUTAGE_S + 1e-9,
                    "{kind}: still stopped at {last} s"
                );
            } else {
                assert!(in_flight.is_empty(), "{kind}: {in_flight:?}");
            }
            assert_eq!(outcome.metrics.fallbacks, braked.len() as u64, "{kind}");
        }
    }
}
