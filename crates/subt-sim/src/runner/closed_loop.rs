//! The closed loop: plant and sensors at their rates, the navigator every `Ts` with a
//! zero-order hold on its command, the mission around it, a log row per step.
//!
//! One control step at `t_k = k Ts`, top to bottom:
//! 1. mission: references (and the turn's yaw-rate override) from the estimate and the
//!    progress along the path;
//! 2. the controller's step (`runner/controller.rs`: by default `Navigator::step` behind the
//!    onboard core's freshness checks and stale brake, `subt_onboard::Onboard::guarded_step`)
//!    with the newest scan, 3D lidar sweep (`[sensors.lidar3d] enabled = true`) and upward
//!    range since the last step and the mean gyro z over the
//!    last period (timed with `Instant`: the core has no clock);
//! 3. log row (truth at `t_k`, the estimate the step used, measured and true distances);
//! 4. `Ts` of plant sub-steps (`plant.integration_rate_hz`) with the command held (a jittered
//!    period with `[faults] control_period_jitter_s`, `runner/faults.rs`); after
//!    each, ground contact, collision check, and the sensors: every IMU sample goes to
//!    `on_imu`, every flow sample to `on_flow` (std floored at [`FLOW_STD_FLOOR_MPS`]),
//!    every downward range to `on_range_down`, every 3D sweep to `on_cloud`.
//!
//! The navigator sees only the sensors: its own EKF estimate (`StepInput.estimate: None`),
//! never the plant's state. Deterministic per seed: the solver runs without its wall-clock
//! budget unless `run.wall_clock_budget` is set (then a loaded machine can change a flight). No allocation per
//! step after [`ClosedLoop::new`]: the log is preallocated for `duration / Ts` rows. The
//! budget check counts a step over that budget (the control period `Ts` when it is 0).

use std::time::Instant;

use super::cpu_time::thread_cpu_time_s;

use subt_core::navigator::{Command, InputAges, StepInput};
use subt_core::perception::{LaserScan, RangeReading};

use super::controller::{ControlContext, Controller, InProcess};
use super::faults::{ControlClock, FaultMetrics};
use super::log::LogRow;
use super::metrics::{step_times, wall_clearance_m, MetricsAccumulator, MetricsHeader, RunMetrics};
use super::mission::{Mission, MissionInput};
use super::progress::PathTracker;
use super::scenario::Scenario;
use crate::error::SimError;
use crate::plant::{AttitudeCommand, Plant};
use crate::sensors::SensorSuite;
use crate::world::World;

/// Smallest flow standard deviation handed to the EKF, m/s (an ideal sensor reports 0, which
/// the filter refuses).
pub const FLOW_STD_FLOOR_MPS: f64 = 0.005;

/// How far below the vehicle the floor is searched for ground contact, m.
const FLOOR_SEARCH_M: f64 = 50.0;

/// Range of the true axis distances in the log, m (the lidar's default range).
const TRUE_DISTANCE_RANGE_M: f64 = 15.0;

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndReason {
    /// The mission finished (stopped or landed).
    MissionDone,
    /// `run.duration` elapsed.
    Duration,
    /// The body touched the mesh (and `run.continue_after_collision` is off).
    Collision,
}

impl EndReason {
    /// Name as written in `metrics.json`.
    pub fn as_str(&self) -> &'static str {
        match self {
            EndReason::MissionDone => "mission_done",
            EndReason::Duration => "duration",
            EndReason::Collision => "collision",
        }
    }
}

/// The finished run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// One row per control step.
    pub rows: Vec<LogRow>,
    /// The metrics.
    pub metrics: RunMetrics,
    /// Why it ended.
    pub end_reason: EndReason,
}

/// A scenario being flown; `C` turns the sensor samples into the command (the navigator in
/// process by default, `crates/subt-sim/src/runner/controller.rs`).
pub struct ClosedLoop<C: Controller = InProcess> {
    scenario: Scenario,
    world: World,
    plant: Plant,
    sensors: SensorSuite,
    controller: C,
    mission: Mission,
    progress: Option<PathTracker>,
    /// The newest scan (copied out of the lidar), and whether it is new since the last step.
    scan: LaserScan,
    scan_fresh: bool,
    /// A 3D lidar sweep arrived since the last step (`StepInput::cloud` borrows it).
    cloud_fresh: bool,
    range_up: Option<RangeReading>,
    gyro_z_sum: f64,
    gyro_z_count: u32,
    gyro_z_last: f64,
    last_imu_stamp_s: Option<f64>,
    ts_s: f64,
    /// Step times and held periods (`runner/faults.rs`: `k Ts` unless the period jitters).
    clock: ControlClock,
    step_index: u64,
    step_count: u64,
    budget_us: f64,
    rows: Vec<LogRow>,
    metrics: MetricsAccumulator,
    /// Thread CPU time of each 3D sweep's `Controller::on_cloud`, us (room for the run's).
    cloud_cpu_us: Vec<f64>,
    first_collision_s: Option<f64>,
    end: Option<EndReason>,
    /// The inputs' ages the navigator compensates: each sensor's latency (the EKF's estimate
    /// is as old as its newest IMU sample); all 0 without latency (the paper's trials).
    input_ages: InputAges,
}

fn attitude_command(c: &Command) -> AttitudeCommand {
    AttitudeCommand {
        roll_rad: c.roll_rad,
        pitch_rad: c.pitch_rad,
        yaw_rate_rps: c.yaw_rate_rps,
        thrust_mps2: c.thrust_mps2,
    }
}

impl ClosedLoop {
    /// Builds the world, the plant at the start pose (standing on the floor if the start is
    /// below the landing gear), the sensors, the navigator and the mission.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let controller = InProcess::new(scenario).map_err(|e| SimError::bad("controller", e.to_string()))?;
        Self::with_controller(scenario, controller)
    }

    /// The navigator.
    pub fn navigator(&self) -> &subt_core::navigator::Navigator {
        self.controller.navigator()
    }
}

impl<C: Controller> ClosedLoop<C> {
    /// [`ClosedLoop::new`] with another controller in place of the in-process navigator.
    pub fn with_controller(scenario: &Scenario, controller: C) -> Result<Self, SimError> {
        let scenario = scenario.clone();
        let world = scenario.build_world()?;
        let mut start = scenario.start_pose(&world)?;
        let p = &scenario.plant;
        let stand_m = p.body_radius_m + p.landing_gear_m;
        let floor = world.floor_height_below_m(start.position_world_m, FLOOR_SEARCH_M);
        if let Some(floor) = floor {
            start.position_world_m[2] = start.position_world_m[2].max(floor + stand_m);
        }
        let seed = scenario.run.seed;
        let mut plant = Plant::new(scenario.plant.clone(), &start, seed)?;
        plant.set_ground_height(floor);
        let mut sensors = SensorSuite::new(&scenario.sensors, seed)?;
        let ts_s = scenario.controller.ocp.sample_time_s;
        let clock = ControlClock::new(ts_s, p.integration_rate_hz, &scenario.faults, seed);
        let step_count = (scenario.run.duration / ts_s).round().max(1.0) as u64;
        let progress = PathTracker::new(&world, start.position_world_m);
        let start_along = progress.as_ref().map(|p| p.along_m());
        let path_length = progress.as_ref().map(|p| p.length_m());
        let mission = Mission::new(
            &scenario.mission,
            &scenario.commands,
            scenario.reference.altitude,
            scenario.reference.velocity,
            start_along,
            path_length,
            world.path_world_m(),
        );
        let coverage = match (start_along, mission.target_along_m()) {
            (Some(from), Some(to)) => Some((
                from,
                to.min(path_length.unwrap_or(to)),
                scenario.mission.coverage_bin_m,
                scenario.mission.coverage_max_off_path_m,
            )),
            _ => None,
        };
        let max_time_us = scenario.controller.solver.max_time_us();
        let budget_us = if max_time_us > 0 {
            max_time_us as f64
        } else {
            ts_s * 1e6
        };
        let metrics = MetricsAccumulator::new(
            scenario.controller.navigator.safety_distance_m,
            ts_s,
            budget_us,
            coverage,
        );
        let scan = sensors.lidar.last_delivered().scan.clone();
        let latency = &scenario.sensors;
        let input_ages = InputAges {
            scan_s: latency.lidar.latency_s,
            cloud_s: latency.lidar3d.latency_s,
            range_up_s: latency.range_up.latency_s,
            estimate_s: latency.imu.latency_s,
        };
        sensors.update(0.0, &plant, &world);
        let lidar3d = &scenario.sensors.lidar3d;
        let sweeps = if lidar3d.enabled {
            (step_count as f64 * ts_s * lidar3d.rate_hz).ceil() as usize + 2
        } else {
            0
        };
        let mut closed_loop = ClosedLoop {
            rows: Vec::with_capacity(step_count as usize + 1),
            cloud_cpu_us: Vec::with_capacity(sweeps),
            scenario,
            world,
            plant,
            sensors,
            controller,
            mission,
            progress,
            scan,
            scan_fresh: false,
            cloud_fresh: false,
            range_up: None,
            gyro_z_sum: 0.0,
            gyro_z_count: 0,
            gyro_z_last: 0.0,
            last_imu_stamp_s: None,
            ts_s,
            clock,
            step_index: 0,
            step_count,
            budget_us,
            metrics,
            first_collision_s: None,
            end: None,
            input_ages,
        };
        closed_loop.deliver_sensors(0.0);
        Ok(closed_loop)
    }

    /// The world being flown.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The plant (the truth).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The controller, mutably (e.g. to shut a link down).
    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.controller
    }

    /// Simulated time of the next control step, s.
    pub fn time_s(&self) -> f64 {
        self.clock.time_s(self.step_index)
    }

    /// Control steps the run lasts at most.
    pub fn step_count(&self) -> u64 {
        self.step_count
    }

    /// The control period `Ts`, s.
    pub fn sample_time_s(&self) -> f64 {
        self.ts_s
    }

    /// The per-step budget, us.
    pub fn budget_us(&self) -> f64 {
        self.budget_us
    }

    /// The rows so far.
    pub fn rows(&self) -> &[LogRow] {
        &self.rows
    }

    /// Whether the run is over (and why).
    pub fn end_reason(&self) -> Option<EndReason> {
        self.end
    }

    /// One control step and its `Ts` of plant and sensor time; `false` once the run is over.
    pub fn step(&mut self) -> bool {
        if self.end.is_some() {
            return false;
        }
        if self.step_index >= self.step_count {
            self.end = Some(EndReason::Duration);
            return false;
        }
        let t_s = self.time_s();
        let state = *self.plant.state();
        let estimate = self.controller.estimate();
        let projection = self.progress.as_mut().map(|p| p.update(state.position_world_m));
        let gyro_z_rps = if self.gyro_z_count > 0 {
            self.gyro_z_sum / f64::from(self.gyro_z_count)
        } else {
            self.gyro_z_last
        };
        self.gyro_z_sum = 0.0;
        self.gyro_z_count = 0;
        let mission = self.mission.update(&MissionInput {
            t_s,
            z_est_m: estimate[0],
            gyro_z_rps,
            dt_s: self.ts_s,
            along_m: projection.map(|q| q.0),
            on_ground: self.plant.on_ground(),
            yaw_rad: state.yaw_rad,
        });
        let input = StepInput {
            scan: self.scan_fresh.then_some(&self.scan),
            cloud: match &self.sensors.lidar3d {
                Some(lidar3d) if self.cloud_fresh => Some(lidar3d.last_delivered().cloud()),
                _ => None,
            },
            range_up: self.range_up.take(),
            yaw_rate_rps: gyro_z_rps,
            estimate: None,
            references: mission.references,
            ages: self.input_ages,
        };
        let started = Instant::now();
        let cpu_started_s = thread_cpu_time_s();
        let context = ControlContext {
            t_s,
            ts_s: self.ts_s,
            yaw_rate_override_rps: mission.yaw_rate_override_rps,
            phase: self.mission.phase(),
            plant: &self.plant,
        };
        let out = self.controller.step(&input, &context);
        let solve_us = started.elapsed().as_secs_f64() * 1e6;
        let solve_cpu_us = (thread_cpu_time_s() - cpu_started_s) * 1e6;
        self.scan_fresh = false;
        self.cloud_fresh = false;
        let command = out.command;
        let floor = self
            .world
            .floor_height_below_m(state.position_world_m, FLOOR_SEARCH_M);
        let (s, c) = state.yaw_rad.sin_cos();
        let v = state.velocity_world_mps;
        let row = LogRow {
            t_s,
            position_world_m: state.position_world_m,
            yaw_rad: state.yaw_rad,
            roll_rad: state.roll_rad,
            pitch_rad: state.pitch_rad,
            v_heading_mps: [c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]],
            estimate,
            measured_m: out.measured_m,
            true_m: self.world.true_axis_distances_m(
                state.position_world_m,
                state.yaw_rad,
                TRUE_DISTANCE_RANGE_M,
            ),
            clearance_m: self.world.distance_to(state.position_world_m),
            command,
            psi_rad: out.free_direction_rad,
            heading_rad: out.heading_rad,
            solve_us,
            solver_status: out.report.map_or("none", |r| r.status.as_str()),
            // a step held in the stale-sensor brake did not fly the NMPC's answer either
            fallback: match (out.fallback, self.controller.brake_name()) {
                (None, Some(brake)) => brake,
                _ => out.fallback_name(),
            },
            mission_phase: self.mission.phase().as_str(),
            solve_cpu_us,
            wall_clearance_m: wall_clearance_m(&self.world, state.position_world_m, TRUE_DISTANCE_RANGE_M),
            solver_iterations: out.report.map(|r| r.iterations),
        };
        self.metrics.add(
            &row,
            projection,
            self.mission.returned(),
            self.mission.phase().is_in_flight(),
            floor.map(|f| state.position_world_m[2] - f),
        );
        self.rows.push(row);
        self.step_index += 1;
        if self.mission.phase().is_final() {
            self.end = Some(EndReason::MissionDone);
            return false;
        }
        self.fly(&attitude_command(&command), t_s);
        if self.end.is_none() && self.step_index >= self.step_count {
            self.end = Some(EndReason::Duration);
        }
        self.end.is_none()
    }

    /// `Ts` (or, with `[faults] control_period_jitter_s`, the jittered period) of plant
    /// sub-steps with `command` held, sensors after each.
    fn fly(&mut self, command: &AttitudeCommand, t0_s: f64) {
        let (substeps, substep_s) = self.clock.next_period();
        for j in 0..substeps {
            let t_s = t0_s + (j + 1) as f64 * substep_s;
            let floor = self
                .world
                .floor_height_below_m(self.plant.state().position_world_m, FLOOR_SEARCH_M);
            self.plant.set_ground_height(floor);
            self.plant.step(command, substep_s);
            if self.first_collision_s.is_none() && self.plant.collides(&self.world) {
                self.first_collision_s = Some(t_s);
                if !self.scenario.run.continue_after_collision {
                    self.end = Some(EndReason::Collision);
                    return;
                }
            }
            self.sensors.update(t_s, &self.plant, &self.world);
            self.deliver_sensors(t_s);
            self.controller.on_substep(t_s, &self.plant);
        }
    }

    /// Hands every sample that has arrived by `t_s` to the navigator (or to the buffers of
    /// the next step).
    fn deliver_sensors(&mut self, t_s: f64) {
        while let Some(imu) = self.sensors.imu.poll(t_s) {
            let dt = self.last_imu_stamp_s.map(|last| imu.stamp_s - last);
            self.controller.on_imu(&imu, dt);
            self.last_imu_stamp_s = Some(imu.stamp_s);
            self.gyro_z_last = imu.angular_velocity_body_rps[2];
            self.gyro_z_sum += self.gyro_z_last;
            self.gyro_z_count += 1;
        }
        while let Some(flow) = self.sensors.flow.poll(t_s) {
            self.controller
                .on_flow(&flow, flow.std_mps.max(FLOW_STD_FLOOR_MPS));
        }
        while let Some(range) = self.sensors.range_down.poll(t_s) {
            self.controller.on_range_down(&range);
        }
        while let Some(range) = self.sensors.range_up.poll(t_s) {
            self.controller.on_range_up(&range);
            self.range_up = Some(range.reading);
        }
        while let Some(scan) = self.sensors.lidar.poll(t_s) {
            self.controller.on_scan(scan);
            self.scan.ranges.copy_from_slice(&scan.scan.ranges);
            self.scan_fresh = true;
        }
        if let Some(lidar3d) = &mut self.sensors.lidar3d {
            while let Some(cloud) = lidar3d.poll(t_s) {
                let started_s = thread_cpu_time_s();
                self.controller.on_cloud(cloud);
                self.cloud_cpu_us.push((thread_cpu_time_s() - started_s) * 1e6);
                self.cloud_fresh = true;
            }
        }
    }

    /// Runs to the end.
    pub fn run_to_end(&mut self) {
        while self.step() {}
    }

    /// The log and the metrics (call after the run; runs to the end first if needed).
    pub fn finish(mut self) -> RunOutcome {
        self.run_to_end();
        let end_reason = self.end.unwrap_or(EndReason::Duration);
        let header = MetricsHeader {
            scenario: self.scenario.name.clone(),
            world: self.world.name().to_string(),
            seed: self.scenario.run.seed,
            settings_hash: self.scenario.settings_hash(),
            solver_backend: self.scenario.controller.solver.backend.as_str().to_string(),
            end_reason: end_reason.as_str().to_string(),
            final_phase: self.mission.phase().as_str().to_string(),
        };
        let path_length = self.progress.as_ref().map(|p| p.length_m());
        let mut metrics = self.metrics.finish(
            &self.rows,
            header,
            self.first_collision_s.is_some(),
            self.first_collision_s,
            self.mission.returned(),
            path_length,
            self.plant.rejected_commands(),
        );
        metrics.faults = FaultMetrics::new(self.sensors.fault_counts(), self.clock.counts());
        metrics.inputs = self.controller.input_metrics();
        if self.sensors.lidar3d.is_some() {
            metrics.cloud_cpu_us = Some(step_times(self.cloud_cpu_us.iter().copied()));
        }
        RunOutcome {
            rows: self.rows,
            metrics,
            end_reason,
        }
    }
}
