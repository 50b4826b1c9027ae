//! `subt sim --link mavlink:URL`: the simulator as the flight controller. A
//! [`subt_sim::runner::Controller`] (`crates/subt-sim/src/runner/controller.rs`) that sends
//! what PX4 or ArduCopter would send from the simulated vehicle and flies the
//! SET_ATTITUDE_TARGET it receives the way that autopilot does
//! (`crates/subt-mavlink/src/autopilot_sim.rs`); the navigator is a separate `subt fly`
//! process.
//!
//! The glue lives here, in the binary, so that neither library depends on the other:
//! `subt-mavlink` stays free of the simulator (and of parry3d) for `subt fly` users, and
//! `subt-sim` free of MAVLink.
//!
//! What the flight controller sends, each at its sensor's rate and stamped with simulated
//! time: HEARTBEAT (1 Hz), ATTITUDE (50 Hz, the autopilot's estimate = the plant's
//! attitude), HIGHRES_IMU (every IMU sample), DISTANCE_SENSOR down (25) and up (24) (every
//! range sample), LOCAL_POSITION_NED (30 Hz: the true velocity plus white noise of the
//! scenario's optical-flow standard deviation at the current height), OPTICAL_FLOW_RAD
//! (every flow sample, for a navigator on its own EKF), OBSTACLE_DISTANCE (every scan: 72
//! bins of 5 deg, BODY_FRD). The simulator's mission (progress along the tunnel is its
//! truth) is relayed as commands: `return` = NAV_RETURN_TO_LAUNCH, `land` = NAV_LAND,
//! `hover` = NAV_LOITER_UNLIM, `cruise` after a hover = DO_PAUSE_CONTINUE(1).
//!
//! Real time by default (the simulation waits for the wall clock; the latest setpoint is
//! flown at each control step); `--lockstep` (`crates/subt-mavlink/src/lockstep.rs`): after
//! each period's messages a tick, then a bounded wait for the setpoint that answers it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use mavlink::dialects::common::{MavCmd, MavMessage};
use subt_core::navigator::{Command, StepInput, StepOutput};
use subt_core::perception::RangeReading;
use subt_mavlink::autopilot_sim::{AutopilotSim, FcCounters, Personality};
use subt_mavlink::fc_messages as fc;
use subt_mavlink::link::Link;
use subt_mavlink::{codec, lockstep, Autopilot};
use subt_onboard::{Attitude, Imu};
use subt_sim::runner::{ControlContext, Controller, MissionPhase, Scenario};
use subt_sim::sensors::{FlowSample, ImuSample, LidarScanSample, OpticalFlowSettings, RangeSample};
use subt_sim::{Plant, SimRng};

/// Our identity on the link: the autopilot of system 1.
const SYSTEM_ID: u8 = 1;
const COMPONENT_ID: u8 = 1;
/// The navigator's (MAV_COMP_ID_ONBOARD_COMPUTER), for the mission commands.
const NAVIGATOR_COMPONENT: u8 = 191;
const ATTITUDE_RATE_HZ: f64 = 50.0;
const VELOCITY_RATE_HZ: f64 = 30.0;
const HEARTBEAT_RATE_HZ: f64 = 1.0;
/// Random stream of the velocity estimate's noise (the sensors use 1..=5).
const VELOCITY_NOISE_STREAM: u64 = 101;

/// How the link is flown.
#[derive(Debug, Clone)]
pub struct LinkOptions {
    /// The mavlink crate's URL (`udpout:127.0.0.1:14540`, ...).
    pub url: String,
    /// Tick and wait for the answering setpoint instead of running in real time.
    pub lockstep: bool,
    /// The autopilot's parameters.
    pub personality: Personality,
    /// Longest wait for a setpoint in lockstep [s] (then the last one is flown again).
    pub step_timeout_s: f64,
    /// Longest wait for the navigator's first setpoint [s].
    pub connect_timeout_s: f64,
    /// Print the navigator's status texts on stderr.
    pub verbose: bool,
}

/// Counters of the link (next to the flight controller's in `metrics.json`).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct LinkCounters {
    /// Messages sent.
    pub sent: u64,
    /// Messages that could not be sent.
    pub send_errors: u64,
    /// Lockstep ticks that no setpoint answered in time.
    pub lockstep_timeouts: u64,
    /// Mission commands sent to the navigator.
    pub commands_sent: u64,
    /// Status texts from the navigator.
    pub statustexts: u64,
}

/// The flight controller on a MAVLink link.
pub struct MavlinkController {
    opts: LinkOptions,
    link: Link,
    stop: Arc<AtomicBool>,
    fc: AutopilotSim,
    counters: LinkCounters,
    rng: SimRng,
    flow: OpticalFlowSettings,
    flow_period_s: f64,
    wall_start: Option<Instant>,
    next_attitude_s: f64,
    next_velocity_s: f64,
    next_heartbeat_s: f64,
    range_down: Option<RangeReading>,
    estimate: [f64; 6],
    yaw_rad: f64,
    vz_up_mps: f64,
    last_phase: MissionPhase,
}

impl MavlinkController {
    /// Opens the link for `scenario`.
    pub fn open(opts: LinkOptions, scenario: &Scenario) -> anyhow::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let link = Link::open(&opts.url, None, SYSTEM_ID, COMPONENT_ID, stop.clone())
            .with_context(|| format!("--link mavlink:{}", opts.url))?;
        let g = scenario.controller.model.gravity_mps2;
        let mut controller = MavlinkController {
            fc: AutopilotSim::new(opts.personality.clone(), g),
            opts,
            link,
            stop,
            counters: LinkCounters::default(),
            rng: SimRng::new(scenario.run.seed, VELOCITY_NOISE_STREAM),
            flow: scenario.sensors.flow.clone(),
            flow_period_s: 1.0 / scenario.sensors.flow.rate_hz,
            wall_start: None,
            next_attitude_s: 0.0,
            next_velocity_s: 0.0,
            next_heartbeat_s: 0.0,
            range_down: None,
            estimate: [0.0; 6],
            yaw_rad: 0.0,
            vz_up_mps: 0.0,
            last_phase: MissionPhase::Takeoff,
        };
        controller.connect()?;
        Ok(controller)
    }

    /// Waits for the navigator before the first sample is sent (a sample sent before its
    /// socket is up would be lost, and a lockstep flight would depend on the race): HEARTBEAT
    /// (and, in lockstep, the tick of time 0) every 0.2 s until a setpoint comes back; what
    /// arrives meanwhile is discarded.
    fn connect(&mut self) -> anyhow::Result<()> {
        let started = Instant::now();
        let mut resend = started;
        loop {
            if Instant::now() >= resend {
                self.send(&self.fc.heartbeat());
                if self.opts.lockstep {
                    self.send(&lockstep::tick(0));
                }
                resend += Duration::from_millis(200);
            }
            while let Some(r) = self.link.try_recv() {
                if matches!(r.msg, MavMessage::SET_ATTITUDE_TARGET(_)) {
                    return Ok(());
                }
            }
            if started.elapsed().as_secs_f64() > self.opts.connect_timeout_s {
                anyhow::bail!(
                    "--link mavlink:{}: no setpoint from the navigator within {} s (is `subt fly --mavlink udpin:...{}` running?)",
                    self.opts.url,
                    self.opts.connect_timeout_s,
                    if self.opts.lockstep { " --lockstep" } else { "" }
                );
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// The counters of the flight controller and of the link, for `metrics.json`.
    pub fn report(&self) -> serde_json::Value {
        #[derive(serde::Serialize)]
        struct Report<'a> {
            url: &'a str,
            autopilot: &'a str,
            lockstep: bool,
            flight_controller: FcCounters,
            link: LinkCounters,
        }
        let link = LinkCounters {
            send_errors: self.link.send_errors(),
            ..self.counters
        };
        serde_json::to_value(Report {
            url: &self.opts.url,
            autopilot: self.opts.personality.autopilot.as_str(),
            lockstep: self.opts.lockstep,
            flight_controller: self.fc.counters(),
            link,
        })
        .unwrap_or(serde_json::Value::Null)
    }

    fn send(&mut self, msg: &MavMessage) {
        self.link.send(msg);
        self.counters.sent += 1;
    }

    /// Real time: waits until the wall clock reaches simulated `t_s`.
    fn pace(&mut self, t_s: f64) {
        if self.opts.lockstep {
            return;
        }
        let start = *self.wall_start.get_or_insert_with(Instant::now);
        let due = start + Duration::from_secs_f64(t_s.max(0.0));
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
    }

    /// Handles what the navigator sent; `Some(ms)`: whether a setpoint answered tick `ms`.
    fn drain(&mut self, t_s: f64, tick_ms: Option<u32>) -> bool {
        let mut answered = false;
        while let Some(r) = self.link.try_recv() {
            let to_system = u8::try_from(r.header.system_id).unwrap_or(0);
            match &r.msg {
                MavMessage::SET_ATTITUDE_TARGET(m)
                    if m.target_system == SYSTEM_ID
                        && (m.target_component == COMPONENT_ID || m.target_component == 0) =>
                {
                    self.fc.on_set_attitude_target(m, t_s);
                    if tick_ms.is_some_and(|tick| lockstep::answers(m.time_boot_ms, tick)) {
                        answered = true;
                    }
                }
                MavMessage::COMMAND_LONG(c)
                    if c.target_system == SYSTEM_ID
                        && (c.target_component == COMPONENT_ID || c.target_component == 0) =>
                {
                    if let Some(ack) = self.fc.on_command(c, t_s, to_system, r.header.component_id) {
                        self.send(&ack);
                    }
                }
                MavMessage::STATUSTEXT(s) => {
                    self.counters.statustexts += 1;
                    if self.opts.verbose {
                        eprintln!("navigator: {}", s.text.to_str().unwrap_or("?"));
                    }
                }
                _ => {}
            }
        }
        answered
    }

    /// Lockstep: the tick of `t_s` and the bounded wait for its answer.
    fn tick_and_wait(&mut self, t_s: f64) {
        let tick_ms = fc::boot_ms(t_s);
        let timeout = Duration::from_secs_f64(self.opts.step_timeout_s);
        let started = Instant::now();
        self.send(&lockstep::tick(tick_ms));
        loop {
            if self.drain(t_s, Some(tick_ms)) {
                return;
            }
            if started.elapsed() >= timeout {
                self.counters.lockstep_timeouts += 1;
                return;
            }
            std::thread::sleep(Duration::from_micros(100));
        }
    }

    /// The simulator's mission phase change -> the navigator's mission command.
    fn relay_phase(&mut self, phase: MissionPhase) {
        let previous = std::mem::replace(&mut self.last_phase, phase);
        if phase == previous {
            return;
        }
        let (command, param1) = match phase {
            MissionPhase::Turn => (MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, 0.0),
            MissionPhase::Land => (MavCmd::MAV_CMD_NAV_LAND, 0.0),
            MissionPhase::Hover => (MavCmd::MAV_CMD_NAV_LOITER_UNLIM, 0.0),
            MissionPhase::Cruise if previous == MissionPhase::Hover => {
                (MavCmd::MAV_CMD_DO_PAUSE_CONTINUE, 1.0)
            }
            _ => return,
        };
        let mut params = [0.0f32; 7];
        params[0] = param1;
        self.send(&codec::command(command, params, SYSTEM_ID, NAVIGATOR_COMPONENT));
        self.counters.commands_sent += 1;
    }
}

impl Drop for MavlinkController {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

impl Controller for MavlinkController {
    fn on_imu(&mut self, imu: &ImuSample, _dt_s: Option<f64>) {
        self.pace(imu.stamp_s);
        let m = fc::highres_imu(
            imu.stamp_s,
            &Imu {
                gyro_rps: imu.angular_velocity_body_rps,
                accel_mps2: imu.specific_force_body_mps2,
            },
        );
        self.send(&m);
    }

    fn on_flow(&mut self, flow: &FlowSample, _std_mps: f64) {
        let distance = self
            .range_down
            .map_or(f64::NAN, |r| r.range_m)
            .clamp(self.flow.min_height_m, self.flow.max_height_m);
        if !distance.is_finite() {
            return;
        }
        self.pace(flow.stamp_s);
        let m = fc::optical_flow_rad(flow.stamp_s, self.flow_period_s, flow.v_body_mps, distance);
        self.send(&m);
    }

    fn on_range_down(&mut self, range: &RangeSample) {
        self.pace(range.stamp_s);
        if range.reading.range_m.is_finite() {
            self.range_down = Some(range.reading);
        }
        self.send(&fc::distance_sensor(range.stamp_s, &range.reading, false));
    }

    fn on_range_up(&mut self, range: &RangeSample) {
        self.pace(range.stamp_s);
        self.send(&fc::distance_sensor(range.stamp_s, &range.reading, true));
    }

    fn on_scan(&mut self, scan: &LidarScanSample) {
        self.pace(scan.stamp_s);
        let s = &scan.scan;
        let m = fc::obstacle_distance(
            scan.stamp_s,
            s.angle_min_rad,
            s.angle_increment_rad,
            &s.ranges,
            s.range_min_m,
            s.range_max_m,
        );
        self.send(&m);
    }

    fn on_substep(&mut self, t_s: f64, plant: &Plant) {
        self.pace(t_s);
        let s = plant.state();
        let (sy, cy) = s.yaw_rad.sin_cos();
        let v = s.velocity_world_mps;
        self.yaw_rad = s.yaw_rad;
        self.vz_up_mps = v[2];
        if t_s + 1e-9 >= self.next_attitude_s {
            self.next_attitude_s += 1.0 / ATTITUDE_RATE_HZ;
            let a = Attitude {
                roll_rad: s.roll_rad,
                pitch_rad: s.pitch_rad,
                yaw_rad: s.yaw_rad,
                rates_rps: s.angular_velocity_body_rps(),
            };
            self.send(&fc::attitude(t_s, &a));
        }
        if t_s + 1e-9 >= self.next_velocity_s {
            self.next_velocity_s += 1.0 / VELOCITY_RATE_HZ;
            let height = self
                .range_down
                .map_or(0.0, |r| r.range_m * s.roll_rad.cos() * s.pitch_rad.cos());
            let std = self.flow.noise_std_at_mps(height.max(0.0));
            let noisy = v.map(|c| c + self.rng.normal(std));
            self.estimate = [
                height,
                cy * noisy[0] + sy * noisy[1],
                -sy * noisy[0] + cy * noisy[1],
                noisy[2],
                s.roll_rad,
                s.pitch_rad,
            ];
            self.send(&fc::local_position_ned(t_s, height, noisy));
        }
        if t_s + 1e-9 >= self.next_heartbeat_s {
            self.next_heartbeat_s += 1.0 / HEARTBEAT_RATE_HZ;
            self.send(&self.fc.heartbeat());
        }
    }

    fn estimate(&self) -> [f64; 6] {
        self.estimate
    }

    fn step(&mut self, _input: &StepInput<'_>, ctx: &ControlContext<'_>) -> StepOutput {
        self.relay_phase(ctx.phase);
        if self.opts.lockstep {
            self.tick_and_wait(ctx.t_s);
        } else {
            self.pace(ctx.t_s);
            self.drain(ctx.t_s, None);
        }
        let c = self.fc.command(ctx.t_s, self.yaw_rad, self.vz_up_mps);
        StepOutput {
            command: Command {
                roll_rad: c.roll_rad,
                pitch_rad: c.pitch_rad,
                thrust_mps2: c.thrust_mps2,
                yaw_rate_rps: c.yaw_rate_rps,
            },
            distances_m: [f64::NAN; 5],
            planes: subt_core::ocp::planes::PlaneRows::new(),
            measured_m: [None; 5],
            free_direction_rad: None,
            heading_rad: f64::NAN,
            report: None,
            fallback: None,
            held_plan: false,
            scan_rejected: false,
        }
    }
}

/// Parses `--link mavlink:URL`.
pub fn parse_link(arg: &str) -> anyhow::Result<String> {
    match arg.strip_prefix("mavlink:") {
        Some(url) if !url.is_empty() => Ok(url.to_string()),
        _ => anyhow::bail!(
            "bad value for `--link`: must be mavlink:URL (e.g. mavlink:udpout:127.0.0.1:14540), got `{arg}`"
        ),
    }
}

/// `--autopilot px4|ardupilot`.
pub fn parse_autopilot(arg: &str) -> anyhow::Result<Autopilot> {
    Autopilot::parse(arg)
        .with_context(|| format!("bad value for `--autopilot`: must be px4 or ardupilot, got `{arg}`"))
}
