//! `subt fly`: the control loop on the link. Every control period: drain the received
//! messages into the core, one `Onboard::step`, one SET_ATTITUDE_TARGET; HEARTBEAT at its
//! rate; STATUSTEXT for what the pilot must know. Setpoints stream from the start (PX4 enters
//! OFFBOARD only after > 2 Hz of them for > 1 s); the mission starts only when the
//! autopilot reports armed and in its offboard mode. Without `engage` it never arms or
//! switches mode by itself.

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use mavlink::dialects::common::{MavMessage, MavSeverity};
use subt_core::Settings;
use subt_onboard::log::{write_header, write_row};
use subt_onboard::{MissionEvent, Notice, Onboard, OnboardSettings};

use crate::codec;
use crate::link::Link;
use crate::lockstep;
use crate::settings::MavlinkSettings;

/// What `subt fly` was asked for beyond the settings.
#[derive(Debug, Clone, Default)]
pub struct FlyOptions {
    /// Connection URL.
    pub url: String,
    /// Switch to the offboard mode and arm by ourselves.
    pub engage: bool,
    /// Stop after this long [s] (tests); `None`: until stopped.
    pub duration_s: Option<f64>,
    /// MAVLink 2 signing key.
    pub signing_key: Option<[u8; 32]>,
    /// Run directory for `log.csv` and `metrics.json` (the counters).
    pub log_dir: Option<PathBuf>,
    /// Step on the flight controller's ticks and time stamps instead of the wall clock
    /// (the simulator playing the flight controller, `crate::lockstep`).
    pub lockstep: bool,
}

/// Counters of a flight.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct FlySummary {
    /// Control steps.
    pub steps: u64,
    /// Setpoints sent.
    pub setpoints_sent: u64,
    /// Steps that started later than 1.5 periods after the previous one.
    pub overruns: u64,
    /// Brakes started by a stale sensor.
    pub stale_events: u64,
    /// Samples rejected by the validity checks, per sensor.
    pub rejected: Vec<(String, u64)>,
    /// Incoming messages dropped for a missing or wrong signature.
    pub signing_drops: u64,
    /// Incoming messages dropped because the loop did not keep up.
    pub queue_drops: u64,
    /// Frames that did not parse.
    pub parse_errors: u64,
    /// Messages that could not be sent.
    pub send_errors: u64,
    /// Steps flown with the navigator's fallback command.
    pub fallbacks: u64,
    /// Mission commands accepted.
    pub commands: u64,
    /// The last mission phase.
    pub final_phase: String,
}

fn notice_text(n: Notice) -> (MavSeverity, String) {
    match n {
        Notice::Brake(s) => (
            MavSeverity::MAV_SEVERITY_WARNING,
            format!("subt: {} stale, braking to hover", s.as_str()),
        ),
        Notice::Resume => (
            MavSeverity::MAV_SEVERITY_INFO,
            "subt: sensors fresh, resuming".to_string(),
        ),
        Notice::Phase(p) => (
            MavSeverity::MAV_SEVERITY_INFO,
            format!("subt: mission {}", p.as_str()),
        ),
    }
}

/// Flies until `stop` is set or the duration ends.
pub fn fly(
    settings: &Settings,
    onboard_settings: &OnboardSettings,
    mav: &MavlinkSettings,
    opts: &FlyOptions,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<FlySummary> {
    mav.validate()?;
    let mut onboard = Onboard::new(settings, onboard_settings)?;
    let mut link = Link::open(
        &opts.url,
        opts.signing_key,
        mav.system_id,
        mav.component_id,
        stop.clone(),
    )?;
    let mut log = match &opts.log_dir {
        Some(dir) => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let path = dir.join("log.csv");
            let f = std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
            let mut w = std::io::BufWriter::new(f);
            write_header(&mut w)?;
            Some(w)
        }
        None => None,
    };
    let period = Duration::from_secs_f64(onboard_settings.control_period_s());
    let heartbeat_period = Duration::from_secs_f64(1.0 / mav.heartbeat_rate_hz);
    let start = Instant::now();
    let secs = |t: Instant| t.saturating_duration_since(start).as_secs_f64();
    let mut next_tick = start;
    let mut next_heartbeat = start;
    let mut next_engage = start + Duration::from_secs_f64(mav.engage_after_s);
    let mut last_autopilot: Option<Instant> = None;
    let mut engaged = false;
    let mut yaw_ned = f64::NAN;
    let mut fc_time_s = 0.0;
    let mut summary = FlySummary::default();
    let statustext = |link: &mut Link, severity: MavSeverity, text: &str| {
        eprintln!("subt fly: {text}");
        link.send(&codec::statustext(severity, text));
    };
    statustext(
        &mut link,
        MavSeverity::MAV_SEVERITY_INFO,
        "subt: streaming hover setpoints",
    );
    loop {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let now = Instant::now();
        if let Some(d) = opts.duration_s {
            if secs(now) >= d {
                break;
            }
        }
        if !opts.lockstep {
            if now < next_tick {
                std::thread::sleep((next_tick - now).min(Duration::from_millis(50)));
                continue;
            }
            // skip missed ticks rather than bursting to catch up (the core counts the overrun)
            next_tick += period;
            if next_tick < now {
                next_tick = now + period;
            }
        }

        let mut tick_s = None;
        while let Some(r) = link.try_recv() {
            let t = if opts.lockstep {
                lockstep::message_time_s(&r.msg).unwrap_or(fc_time_s)
            } else {
                secs(r.at)
            };
            let from_autopilot = r.header.system_id == u32::from(mav.target_system)
                && r.header.component_id == mav.target_component;
            if let (true, true, Some(t)) = (opts.lockstep, from_autopilot, lockstep::tick_time_s(&r.msg)) {
                // lockstep: the period ends here; the rest of the queue is the next period's
                last_autopilot = Some(r.at);
                fc_time_s = t;
                tick_s = Some(t);
                break;
            }
            match &r.msg {
                MavMessage::HEARTBEAT(hb) if from_autopilot => {
                    last_autopilot = Some(r.at);
                    let (armed, offboard) = codec::armed_and_offboard(hb, mav.autopilot);
                    let e = armed && offboard;
                    if e != engaged {
                        engaged = e;
                        onboard.event(MissionEvent::Engaged(e));
                    }
                }
                MavMessage::COMMAND_LONG(c)
                    if c.target_component == mav.component_id
                        && (c.target_system == mav.system_id || c.target_system == 0) =>
                {
                    let event = codec::mission_event(c);
                    if let Some(e) = event {
                        summary.commands += 1;
                        onboard.event(e);
                    }
                    let to_sys = u8::try_from(r.header.system_id).unwrap_or(0);
                    link.send(&codec::command_ack(
                        c,
                        event.is_some(),
                        to_sys,
                        r.header.component_id,
                    ));
                }
                msg => {
                    if let MavMessage::ATTITUDE(a) = msg {
                        if from_autopilot && a.yaw.is_finite() {
                            yaw_ned = f64::from(a.yaw);
                        }
                    }
                    let _ = codec::feed(&mut onboard, msg, t, yaw_ned);
                }
            }
        }
        if engaged
            && last_autopilot
                .is_some_and(|t| now.saturating_duration_since(t).as_secs_f64() > mav.autopilot_timeout_s)
        {
            engaged = false;
            onboard.event(MissionEvent::Engaged(false));
            statustext(
                &mut link,
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "subt: autopilot heartbeat lost",
            );
        }

        if opts.lockstep && tick_s.is_none() {
            std::thread::sleep(Duration::from_micros(100));
            continue;
        }
        let now_s = tick_s.unwrap_or_else(|| secs(now));
        let t_step = Instant::now();
        let mut step = onboard.step(now_s);
        step.row.solve_us = t_step.elapsed().as_secs_f64() * 1e6;
        let time_boot_ms = tick_s.map_or((secs(now) * 1000.0) as u32, crate::fc_messages::boot_ms);
        link.send(&codec::set_attitude_target(
            &step.target,
            mav.autopilot,
            time_boot_ms,
            mav.target_system,
            mav.target_component,
        ));
        summary.setpoints_sent += 1;
        summary.steps += 1;
        for n in step.notices.into_iter().flatten() {
            let (sev, text) = notice_text(n);
            statustext(&mut link, sev, &text);
        }
        if let Some(w) = log.as_mut() {
            write_row(w, &step.row)?;
        }
        if now >= next_heartbeat {
            next_heartbeat += heartbeat_period;
            link.send(&codec::heartbeat(onboard.phase().is_flying()));
        }
        if opts.engage && !engaged && now >= next_engage {
            next_engage = now + Duration::from_secs(1);
            for m in codec::engage_commands(mav.autopilot, mav.target_system, mav.target_component) {
                link.send(&m);
            }
        }
    }

    let c = onboard.counters();
    let lc = link.counters();
    summary.overruns = c.overruns;
    summary.stale_events = c.stale_events;
    summary.fallbacks = c.fallbacks;
    summary.signing_drops = lc.signing_drops.load(Ordering::Relaxed);
    summary.queue_drops = lc.queue_drops.load(Ordering::Relaxed);
    summary.parse_errors = lc.parse_errors.load(Ordering::Relaxed);
    summary.send_errors = link.send_errors();
    summary.rejected = subt_onboard::Sensor::ALL
        .iter()
        .map(|s| (s.as_str().to_string(), onboard.sensors().rejected(*s)))
        .collect();
    summary.final_phase = onboard.phase().as_str().to_string();
    if let Some(mut w) = log {
        w.flush()?;
    }
    if let Some(dir) = &opts.log_dir {
        // `subt report` reads the keys it knows (safety distance, control period) anywhere in it
        let path = dir.join("metrics.json");
        let metrics = serde_json::json!({
            "scenario": "flight",
            "safety_distance_m": settings.navigator.safety_distance_m,
            "control_period_s": onboard_settings.control_period_s(),
            "autopilot": mav.autopilot.as_str(),
            "flight": summary,
        });
        std::fs::write(&path, serde_json::to_string_pretty(&metrics)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    stop.store(true, Ordering::Relaxed);
    Ok(summary)
}
