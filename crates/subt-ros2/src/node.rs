//! `subt node`: the navigator as a ROS 2 node (ros2-client over RustDDS, no ROS install).
//! Every control period: drain the subscriptions into the onboard core
//! (`crates/subt-onboard`), one `Onboard::step`, one `mavros_msgs/AttitudeTarget`;
//! diagnostics and obstacle markers at their own rates. Setpoints stream from the start
//! (PX4 needs them before it accepts OFFBOARD); the mission starts only when
//! `mavros_msgs/State` reports armed and in an offboard mode. Samples are stamped with the
//! node's own clock at arrival (as `subt fly`), not the senders' header stamps; the headers
//! the node sends carry the system clock (ROS time).

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use ros2_client::dds::rustdds;
use ros2_client::{Context, Name, Node, NodeName, NodeOptions};
use subt_core::perception::PointCloud;
use subt_core::Settings;
use subt_onboard::log::{write_header, write_row};
use subt_onboard::{Engagement, MissionEvent, Notice, Onboard, OnboardSettings, Sensor};

use crate::cloud::CloudDecoder;
use crate::convert;
use crate::msg::{Header, Imu, LaserScan, MarkerArray, MavrosState, PointCloud2, StringMsg, TwistStamped};
use crate::outputs::{diagnostics, obstacle_markers, DiagContext};
use crate::pubsub::{Pubs, Subs};
use crate::settings::Ros2Settings;

/// What `subt node` was asked for beyond the settings.
#[derive(Debug, Clone, Default)]
pub struct NodeRunOptions {
    /// Stop after this long [s] (tests); `None`: until stopped.
    pub duration_s: Option<f64>,
    /// Run directory for `log.csv` (the simulator's columns) and `node.json`.
    pub log_dir: Option<PathBuf>,
}

/// Counters of a run.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct NodeSummary {
    /// The DDS domain.
    pub domain_id: u16,
    /// Control steps (= setpoints published).
    pub steps: u64,
    /// Messages received per input topic field.
    pub received: Vec<(String, u64)>,
    /// Messages that did not deserialize.
    pub read_errors: u64,
    /// Messages that could not be published.
    pub publish_errors: u64,
    /// Mission commands accepted.
    pub commands: u64,
    /// Commands that were not `cruise`, `return`, `land` or `hover`.
    pub unknown_commands: u64,
    /// Steps that started later than 1.5 periods after the previous one.
    pub overruns: u64,
    /// Brakes started by a stale sensor.
    pub stale_events: u64,
    /// Steps flown with the navigator's fallback command.
    pub fallbacks: u64,
    /// Samples rejected by the validity checks, per sensor.
    pub rejected: Vec<(String, u64)>,
    /// `PointCloud2` messages that did not fit their own layout (`crate::cloud`; not in
    /// `rejected`, which counts the core's checks).
    pub cloud_errors: u64,
    /// The last of those errors (it names the field).
    pub last_cloud_error: Option<String>,
    /// The last mission phase.
    pub final_phase: String,
}

/// `/subt/command` text -> mission event.
pub fn command_event(text: &str) -> Option<MissionEvent> {
    match text.trim().to_ascii_lowercase().as_str() {
        "cruise" => Some(MissionEvent::Cruise),
        "return" => Some(MissionEvent::Return),
        "land" => Some(MissionEvent::Land),
        "hover" | "hold" => Some(MissionEvent::Hold),
        _ => None,
    }
}

/// `mavros_msgs/State` -> engaged (armed and in one of `offboard_modes`).
pub fn state_engaged(s: &MavrosState, offboard_modes: &[String]) -> bool {
    s.armed && offboard_modes.iter().any(|m| m.eq_ignore_ascii_case(&s.mode))
}

/// The sensors the node feeds that are not fresh at `now_s`.
const FED: [Sensor; 6] = [
    Sensor::Scan,
    Sensor::Attitude,
    Sensor::Velocity,
    Sensor::RangeDown,
    Sensor::RangeUp,
    Sensor::Imu,
];

fn open_node(ros: &Ros2Settings, domain_id: u16) -> anyhow::Result<Node> {
    let mut builder = rustdds::DomainParticipantBuilder::new(domain_id);
    if !ros.interfaces.is_empty() {
        let addrs: Vec<std::net::IpAddr> = ros.interfaces.iter().filter_map(|a| a.parse().ok()).collect();
        builder = builder.with_only_networks(addrs);
    }
    let participant = builder
        .build()
        .with_context(|| format!("creating the DDS participant on domain {domain_id}"))?;
    let context = Context::from_domain_participant(participant).context("creating the ROS 2 context")?;
    let name = NodeName::new(&ros.namespace, &ros.node_name)
        .map_err(|e| anyhow::anyhow!("bad value for `ros2.node_name`: {e:?}"))?;
    context
        .new_node(name, NodeOptions::new().enable_rosout(false))
        .map_err(|e| anyhow::anyhow!("creating node {}: {e:?}", ros.node_name))
}

/// A topic name as ros2-client wants it (`/a/b` absolute, `b` relative to the node).
pub fn topic_name(field: &str, name: &str) -> anyhow::Result<Name> {
    Name::parse(name).map_err(|e| anyhow::anyhow!("bad value for `ros2.topics.{field}` `{name}`: {e:?}"))
}

/// Runs the node until `stop` is set or the duration ends.
pub fn run(
    settings: &Settings,
    onboard_settings: &OnboardSettings,
    ros: &Ros2Settings,
    opts: &NodeRunOptions,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<NodeSummary> {
    ros.validate()?;
    let mut onboard_settings = onboard_settings.clone();
    if let Some(r) = ros.control_rate_hz {
        onboard_settings.control_rate_hz = r;
    }
    let domain_id = ros.resolve_domain_id(std::env::var("ROS_DOMAIN_ID").ok().as_deref())?;
    let mut onboard = Onboard::new(settings, &onboard_settings)?;
    let mut node = open_node(ros, domain_id)?;
    let subs = Subs::create(&mut node, ros)?;
    let pubs = Pubs::create(&mut node, ros)?;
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
    let d_s = settings.navigator.safety_distance_m;
    let period = Duration::from_secs_f64(onboard_settings.control_period_s());
    let diag_period = Duration::from_secs_f64(1.0 / ros.diagnostics_rate_hz);
    let marker_period = Duration::from_secs_f64(1.0 / ros.obstacles_rate_hz);
    let start = Instant::now();
    let epoch_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    let secs = |t: Instant| t.saturating_duration_since(start).as_secs_f64();
    let (mut next_tick, mut next_diag, mut next_marker) = (start, start, start);
    let mut engagement = Engagement::new(ros.state_timeout_s);
    let mut summary = NodeSummary {
        domain_id,
        ..NodeSummary::default()
    };
    let mut received = [0u64; 8];
    let mut clouds = CloudDecoder::new(onboard_settings.cloud_max_points);
    let mut stale = Vec::with_capacity(FED.len());
    eprintln!(
        "subt node: {} on domain {domain_id} ({:?}), {} Hz, setpoints on {}",
        ros.node_name, ros.distro, onboard_settings.control_rate_hz, ros.topics.attitude_target
    );
    loop {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let now = Instant::now();
        if opts.duration_s.is_some_and(|d| secs(now) >= d) {
            break;
        }
        if now < next_tick {
            std::thread::sleep((next_tick - now).min(Duration::from_millis(50)));
            continue;
        }
        // skip missed ticks rather than bursting (the core counts the overrun)
        next_tick += period;
        if next_tick < now {
            next_tick = now + period;
        }
        let t = secs(now);
        drain(
            &subs,
            &mut onboard,
            &mut engagement,
            ros,
            t,
            &mut received,
            &mut summary,
            &mut clouds,
        );
        if let Some(e) = engagement.check(t) {
            eprintln!(
                "subt node: no {} for {} s: disengaged",
                ros.topics.state, ros.state_timeout_s
            );
            onboard.event(e);
        }

        let t_step = Instant::now();
        let mut step = onboard.step(t);
        step.row.solve_us = t_step.elapsed().as_secs_f64() * 1e6;
        // ROS time (the system clock) in the headers, so that rviz finds the TF at that stamp
        let header = Header::new(epoch_s + t, &ros.base_frame);
        let msg = convert::attitude_target_msg(&step.target, ros.type_mask, header.clone());
        if pubs.attitude.publish(msg).is_err() {
            summary.publish_errors += 1;
        }
        summary.steps += 1;
        for n in step.notices.into_iter().flatten() {
            match n {
                Notice::Brake(s) => eprintln!("subt node: {} stale, braking to hover", s.as_str()),
                Notice::Resume => eprintln!("subt node: sensors fresh, resuming"),
                Notice::Phase(p) => eprintln!("subt node: mission {}", p.as_str()),
            }
        }
        if now >= next_diag {
            next_diag = now + diag_period;
            stale.clear();
            let sensors = onboard.sensors();
            stale.extend(
                FED.iter()
                    .copied()
                    .filter(|s| !sensors.is_fresh(*s, t, onboard.settings())),
            );
            let ctx = DiagContext {
                counters: onboard.counters(),
                phase: onboard.phase(),
                stale: &stale,
                rejected: sensors.rejected,
            };
            if pubs
                .diagnostics
                .publish(diagnostics(&step, &ctx, header.clone()))
                .is_err()
            {
                summary.publish_errors += 1;
            }
        }
        if now >= next_marker {
            next_marker = now + marker_period;
            let markers = obstacle_markers(&step.row.measured_m, d_s, &header);
            if pubs.obstacles.publish(MarkerArray { markers }).is_err() {
                summary.publish_errors += 1;
            }
        }
        if let Some(w) = log.as_mut() {
            write_row(w, &step.row)?;
        }
    }

    let c = onboard.counters();
    summary.overruns = c.overruns;
    summary.stale_events = c.stale_events;
    summary.fallbacks = c.fallbacks;
    summary.received = [
        "scan",
        "range_up",
        "range_down",
        "imu",
        "velocity",
        "command",
        "state",
        "cloud",
    ]
    .iter()
    .zip(received)
    .map(|(k, n)| (k.to_string(), n))
    .collect();
    summary.rejected = Sensor::ALL
        .iter()
        .map(|s| (s.as_str().to_string(), onboard.sensors().rejected(*s)))
        .collect();
    summary.final_phase = onboard.phase().as_str().to_string();
    if let Some(mut w) = log {
        w.flush()?;
    }
    if let Some(dir) = &opts.log_dir {
        let path = dir.join("node.json");
        std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(summary)
}

/// Takes everything that arrived since the last tick and hands it to the core.
#[allow(clippy::too_many_arguments)]
fn drain(
    subs: &Subs,
    onboard: &mut Onboard,
    engagement: &mut Engagement,
    ros: &Ros2Settings,
    t: f64,
    received: &mut [u64; 8],
    summary: &mut NodeSummary,
    clouds: &mut CloudDecoder,
) {
    fn each<M>(
        take: impl Fn() -> ros2_client::ReadResult<Option<(M, ros2_client::MessageInfo)>>,
        count: &mut u64,
        errors: &mut u64,
        mut f: impl FnMut(M),
    ) {
        // bounded: at most 1000 messages per topic and tick
        for _ in 0..1000 {
            match take() {
                Ok(Some((m, _))) => {
                    *count += 1;
                    f(m)
                }
                Ok(None) => break,
                Err(_) => *errors += 1,
            }
        }
    }
    let mut errors = 0;
    each(
        || subs.scan.take(),
        &mut received[0],
        &mut errors,
        |m: LaserScan| {
            let _ = onboard.on_scan(
                convert::scan_header(&m),
                m.ranges.iter().map(|r| f64::from(*r)),
                t,
            );
        },
    );
    each(
        || subs.cloud.take(),
        &mut received[7],
        &mut errors,
        |m: PointCloud2| match clouds.decode(&m) {
            Ok(_) => {
                let cloud = PointCloud {
                    points_m: clouds.points_m(),
                    sensor_offset_m: ros.cloud_offset_m,
                    range_max_m: ros.cloud_range_max_m,
                };
                let _ = onboard.on_cloud(&cloud, t);
            }
            Err(e) => {
                summary.cloud_errors += 1;
                if summary.cloud_errors.is_power_of_two() {
                    eprintln!(
                        "subt node: point cloud rejected ({} so far): {e}",
                        summary.cloud_errors
                    );
                }
                summary.last_cloud_error = Some(e.to_string());
            }
        },
    );
    for (i, sub, up) in [(1, &subs.range_up, true), (2, &subs.range_down, false)] {
        for _ in 0..1000 {
            match sub.take() {
                Ok(Some(r)) => {
                    received[i] += 1;
                    let reading = convert::range_reading(r.range, r.min_range, r.max_range);
                    let _ = if up {
                        onboard.on_range_up(reading, t)
                    } else {
                        onboard.on_range_down(reading, t)
                    };
                }
                Ok(None) => break,
                Err(_) => errors += 1,
            }
        }
    }
    each(
        || subs.imu.take(),
        &mut received[3],
        &mut errors,
        |m: Imu| {
            if let Some(a) = convert::attitude_from_imu(&m) {
                let _ = onboard.on_attitude(a, t);
            }
            let _ = onboard.on_imu(convert::imu_sample(&m), t);
        },
    );
    each(
        || subs.velocity.take(),
        &mut received[4],
        &mut errors,
        |m: TwistStamped| {
            // the body velocity needs the attitude: the latest one (MAVROS sends both at 50 Hz+)
            let (roll, pitch) = onboard
                .sensors()
                .attitude
                .as_ref()
                .map_or((f64::NAN, f64::NAN), |a| (a.value.roll_rad, a.value.pitch_rad));
            let v = convert::velocity_heading_from_body(m.twist.linear.to_array(), roll, pitch);
            let _ = onboard.on_velocity(v, t);
        },
    );
    each(
        || subs.command.take(),
        &mut received[5],
        &mut errors,
        |m: StringMsg| match command_event(&m.data) {
            Some(e) => {
                summary.commands += 1;
                if let Some(p) = onboard.event(e) {
                    eprintln!("subt node: command `{}`: mission {}", m.data.trim(), p.as_str());
                }
            }
            None => {
                summary.unknown_commands += 1;
                eprintln!(
                    "subt node: unknown command `{}` (cruise, return, land, hover)",
                    m.data
                );
            }
        },
    );
    each(
        || subs.state.take(),
        &mut received[6],
        &mut errors,
        |m: MavrosState| {
            if let Some(e) = engagement.report(state_engaged(&m, &ros.offboard_modes), t) {
                onboard.event(e);
            }
        },
    );
    summary.read_errors += errors;
}
