//! One step of the paper's control loop (Mansouri et al., IFAC 2020, Fig. 1), top to bottom:
//! estimate -> perception -> heading -> OCP parameters -> solve -> fallback -> command.
//!
//! The navigator knows no topics, clocks or threads (PX4 style): the simulator, the ROS 2
//! node and the MAVLink bridge all feed it plain messages and call [`Navigator::step`] every
//! `Ts`. The estimator runs inside it at the IMU rate ([`Navigator::on_imu`], ...), the step
//! reads the latest estimate. Nothing here allocates after [`Navigator::new`].

pub mod latency;
mod planes;
mod recovery;
mod thrust_scale;

use serde::{Deserialize, Serialize};

use crate::config::Settings;
use crate::estimator::{Ekf, PredictOutcome, UpdateOutcome};
use crate::heading::{free_direction_hinted, HeadingFilter};
use crate::model::{hover_input, idx, obstacle, obstacle_rates, NU, NX, N_OBSTACLES};
use crate::ocp::planes::{PlaneRows, PlanesParams};
use crate::ocp::{shift_warm_start, OcpParams};
use crate::perception::{
    obstacle_distances, upward_distance, LaserScan, PerceptionMode, PointCloud, RangeReading, RangeSpikeGate,
    SpikeFilter,
};
use crate::solver::{SolveReport, SolveStatus, Solver, SolverError};
use crate::validate::ConfigError;

pub use crate::navigator_settings::NavigatorSettings;
pub use latency::InputAges;

/// A vanished sector is held only while the vehicle does not move away from it faster than
/// this [m/s] (`navigator.vanished_hold_s`): noise around a hover, not a flight away.
pub const VANISH_MAX_RECEDE_MPS: f64 = 0.1;

/// References of one step, set by the mission layer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct References {
    /// Altitude reference `z_r` [m].
    pub altitude_m: f64,
    /// Body-frame forward velocity reference `vx_r` [m/s].
    pub vx_mps: f64,
    /// Body-frame lateral velocity reference `vy_r` [m/s].
    pub vy_mps: f64,
    /// Route hint: the preferred direction of travel [rad], body frame, counter-clockwise
    /// positive (an operator's "take the left branch"); the heading correction then takes
    /// the free direction over the beams around it (`heading::free_direction_hinted`).
    /// `None`: the paper's law, unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction_hint_rad: Option<f64>,
}

/// Inputs of one control step (the slow-rate sensors; the IMU and flow go to `on_*`).
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a> {
    /// The newest 2D scan, if one arrived since the last step.
    pub scan: Option<&'a LaserScan>,
    /// The newest 3D lidar sweep, if one arrived since the last step. Used in `planes` mode
    /// (walls from the swept band, roof and floor from the footprint: see
    /// `navigator/planes.rs`); ignored in `paper-axes` mode, whose five axes stay the 2D
    /// scan's as in the paper.
    pub cloud: Option<PointCloud<'a>>,
    /// The newest upward range reading (z+), if any.
    pub range_up: Option<RangeReading>,
    /// Gyro z rate `w_z` [rad/s] for the heading filter (body, CCW positive).
    pub yaw_rate_rps: f64,
    /// An external state estimate `[z, vx, vy, vz, phi, theta]` (e.g. the flight
    /// controller's EKF); `None` uses the navigator's own estimator.
    pub estimate: Option<[f64; 6]>,
    /// References.
    pub references: References,
    /// How old each input is [s] (latency compensation, `navigator/latency.rs`); all 0 by
    /// default: used as if measured now.
    pub ages: InputAges,
}

/// The command to the attitude controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// Desired roll `phi_d` [rad].
    pub roll_rad: f64,
    /// Desired pitch `theta_d` [rad].
    pub pitch_rad: f64,
    /// Mass-normalized thrust `T` [m/s^2].
    pub thrust_mps2: f64,
    /// Yaw-rate reference [rad/s] (heading correction).
    pub yaw_rate_rps: f64,
}

impl Command {
    fn is_finite(&self) -> bool {
        self.roll_rad.is_finite()
            && self.pitch_rad.is_finite()
            && self.thrust_mps2.is_finite()
            && self.yaw_rate_rps.is_finite()
    }
}

/// Why the step did not use the NMPC's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fallback {
    /// The solver returned an error (non-finite parameter, backend failure).
    SolverError,
    /// The solver's answer was not finite.
    NonFiniteSolution,
    /// The state estimate was not finite.
    NonFiniteEstimate,
    /// The solver spent its time budget (`SolveStatus::OutOfTime`) before its answer was ready.
    OutOfTime,
    /// The solver spent its iteration budget (`SolveStatus::NotConverged`) on an answer that
    /// still violates the constraints by more than `navigator.max_unconverged_violation_m`
    /// (a not-converged but feasible answer is flown).
    NotConverged,
}

impl Fallback {
    /// Name as written in logs (`fallback` column).
    pub fn as_str(&self) -> &'static str {
        match self {
            Fallback::SolverError => "solver_error",
            Fallback::NonFiniteSolution => "non_finite_solution",
            Fallback::NonFiniteEstimate => "non_finite_estimate",
            Fallback::OutOfTime => "out_of_time",
            Fallback::NotConverged => "not_converged",
        }
    }

    /// The log name when the shifted previous plan was flown for this reason.
    pub fn held_plan_str(&self) -> &'static str {
        match self {
            Fallback::SolverError => "held_plan:solver_error",
            Fallback::NonFiniteSolution => "held_plan:non_finite_solution",
            Fallback::NonFiniteEstimate => "held_plan:non_finite_estimate",
            Fallback::OutOfTime => "held_plan:out_of_time",
            Fallback::NotConverged => "held_plan:not_converged",
        }
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    /// The command (always finite).
    pub command: Command,
    /// The five distances [m] (x+, x-, y+, y-, z+): what the OCP used in `paper-axes` mode;
    /// in `planes` mode computed the same way for the log only.
    pub distances_m: [f64; N_OBSTACLES],
    /// The constraint rows the K-plane OCP used (`perception.mode = "planes"`; walls, roof,
    /// floor); empty in `paper-axes` mode.
    pub planes: PlaneRows,
    /// The five distances perception measured in this step (`None`: no usable beam).
    pub measured_m: [Option<f64>; N_OBSTACLES],
    /// Free-space direction `psi_k` [rad], when the scan gave one.
    pub free_direction_rad: Option<f64>,
    /// Filtered heading `h` [rad].
    pub heading_rad: f64,
    /// The solver's report, when it returned one.
    pub report: Option<SolveReport>,
    /// Set when the command is not this step's NMPC answer, with the reason: the shifted
    /// previous plan (`held_plan`) or the braking fallback command.
    pub fallback: Option<Fallback>,
    /// The command is the next input of the last good plan, shifted (a failed or late solve
    /// within `navigator.plan_hold_steps` of it); `false` with a `fallback`: the brake.
    pub held_plan: bool,
    /// Whether the scan was rejected as uninterpretable.
    pub scan_rejected: bool,
}

impl StepOutput {
    /// The `fallback` column of the log: empty, the reason, or `held_plan:<reason>`.
    pub fn fallback_name(&self) -> &'static str {
        match (self.fallback, self.held_plan) {
            (None, _) => "",
            (Some(f), false) => f.as_str(),
            (Some(f), true) => f.held_plan_str(),
        }
    }
}

/// What perception measured in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Perceived {
    /// The five distances measured now (`None`: no usable beam or reading).
    measured_m: [Option<f64>; N_OBSTACLES],
    /// The scan could not be interpreted ([`crate::perception::ScanError`]).
    scan_rejected: bool,
    /// Sectors read far (at least `near_m`) with no-return beams among their usable ones:
    /// free as far as a beam that saw nothing says.
    no_return_only: [bool; N_OBSTACLES],
    /// A return nearer than this is *near* (`dropout_guard_range_fraction * range_max`) [m].
    near_m: f64,
    /// A scan came (and could be read): the sectors' evidence is new.
    scanned: bool,
}

/// The ages one step compensates ([`latency::compensated_age_s`]; `None`: not at all).
#[derive(Debug, Clone, Copy, PartialEq)]
struct CompensatedAges {
    scan_s: Option<f64>,
    cloud_s: Option<f64>,
    range_up_s: Option<f64>,
    estimate_s: Option<f64>,
}

/// The heading correction of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HeadingCommand {
    /// Free-space direction `psi_k` [rad], when the scan gave one.
    free_direction_rad: Option<f64>,
    /// Filtered heading `h` [rad].
    heading_rad: f64,
    /// Yaw-rate command [rad/s].
    yaw_rate_rps: f64,
}

/// How one solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SolveOutcome {
    /// The solver's report, when it returned one.
    report: Option<SolveReport>,
    /// Why the plan cannot be flown, if it cannot.
    fallback: Option<Fallback>,
}

/// The paper's navigation loop around one solver backend.
pub struct Navigator {
    settings: Settings,
    ekf: Ekf,
    heading: HeadingFilter,
    solver: Box<dyn Solver + Send>,
    u: Vec<f64>,
    last_command: Command,
    /// Last distances and their age [s].
    held_m: [f64; N_OBSTACLES],
    held_age_s: [f64; N_OBSTACLES],
    /// Altitude reference offset `b` [m] of the reference shaping.
    altitude_bias_m: f64,
    /// The held wall and roof planes (`planes` mode).
    planes: planes::PlaneTracker,
    /// The last good plan, shifted by one stage each step it is flown in place of a solve.
    good_plan: Vec<f64>,
    /// Steps the good plan may still be flown (`navigator.plan_hold_steps` after a good solve).
    good_plan_steps_left: usize,
    /// Thrust-effectiveness estimate; the sent thrust is the OCP's divided by its `s`.
    thrust_scale: thrust_scale::ThrustScale,
    /// The thrust the last step sent [m/s^2] (`last_command` keeps the OCP's).
    last_sent_thrust_mps2: f64,
    /// The commands flown over the last steps (the latency compensation's prediction).
    commands: latency::CommandRing,
    /// Largest input age compensated so far [s] (0: none).
    compensated_age_max_s: f64,
    /// Steps that compensated at least one input's age.
    compensated_steps: u64,
    /// Range-spike rejection (`perception.spike_filter`): the scan's, and the upward range's.
    spikes: SpikeFilter,
    range_up_gate: RangeSpikeGate,
    /// The filtered scan (made once with room for `MAX_SCAN_BEAMS` beams).
    scan_buffer: LaserScan,
    /// Sector-steps held as dropped out (a wet wall) instead of read as free.
    vanished_sector_steps: u64,
    /// The sectors held as dropped out in this step.
    vanished: [bool; N_OBSTACLES],
}

impl Navigator {
    /// Validates the settings and builds every workspace.
    pub fn new(settings: &Settings) -> Result<Self, ConfigError> {
        Self::with_solver(settings, settings.build_solver())
    }

    /// [`Navigator::new`] around a backend of the caller's (another solver, or a wrapper that
    /// measures or injects failures); `settings.solver` is then not used to build one.
    pub fn with_solver(settings: &Settings, solver: Box<dyn Solver + Send>) -> Result<Self, ConfigError> {
        settings.validate()?;
        let ekf = Ekf::new(&settings.estimator, settings.model.gravity_mps2)?;
        let heading = HeadingFilter::new(&settings.heading)?;
        let mut u = vec![0.0; settings.ocp.n_decision()];
        let hover = hover_input(&settings.model);
        for uj in u.chunks_exact_mut(NU) {
            uj.copy_from_slice(&hover);
        }
        Ok(Navigator {
            settings: settings.clone(),
            ekf,
            heading,
            solver,
            last_command: Command {
                roll_rad: 0.0,
                pitch_rad: 0.0,
                thrust_mps2: hover[2],
                yaw_rate_rps: 0.0,
            },
            held_m: [settings.navigator.unknown_distance_m; N_OBSTACLES],
            held_age_s: [f64::INFINITY; N_OBSTACLES],
            altitude_bias_m: 0.0,
            planes: planes::PlaneTracker::new(settings),
            good_plan: u.clone(),
            good_plan_steps_left: 0,
            thrust_scale: thrust_scale::ThrustScale::new(),
            last_sent_thrust_mps2: hover[2],
            commands: latency::CommandRing::default(),
            compensated_age_max_s: 0.0,
            compensated_steps: 0,
            spikes: SpikeFilter::new(),
            range_up_gate: RangeSpikeGate::default(),
            scan_buffer: SpikeFilter::buffer(),
            vanished_sector_steps: 0,
            vanished: [false; N_OBSTACLES],
            u,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The estimator (read-only).
    pub fn estimator(&self) -> &Ekf {
        &self.ekf
    }

    /// Point clouds whose planes a step used (`planes` mode; a rejected cloud is not
    /// counted).
    pub fn clouds_used(&self) -> u64 {
        self.planes.clouds_used()
    }

    /// Point clouds a step could not reduce to planes (no valid point, bad geometry).
    pub fn clouds_rejected(&self) -> u64 {
        self.planes.clouds_rejected()
    }

    /// The thrust-effectiveness estimate `k_hat` (1 = the OCP's model; `navigator/thrust_scale.rs`).
    pub fn thrust_scale_estimate(&self) -> f64 {
        self.thrust_scale.estimate()
    }

    /// Largest input age [s] a step predicted over so far (latency compensation; 0: none).
    pub fn compensated_age_max_s(&self) -> f64 {
        self.compensated_age_max_s
    }

    /// Steps that predicted at least one input to now (latency compensation).
    pub fn compensated_steps(&self) -> u64 {
        self.compensated_steps
    }

    /// Scan beams rejected as range spikes so far (`perception.spike_filter`).
    pub fn scan_spikes_rejected(&self) -> u64 {
        self.spikes.rejected()
    }

    /// Upward range readings rejected as spikes so far (`perception.spike_filter`).
    pub fn range_spikes_rejected(&self) -> u64 {
        self.range_up_gate.rejected()
    }

    /// The last planned input sequence `u_0..u_{N-1}`.
    pub fn plan(&self) -> &[f64] {
        &self.u
    }

    /// IMU sample (prediction of the estimator), at the IMU rate.
    pub fn on_imu(&mut self, gyro_rps: [f64; 3], accel_mps2: [f64; 3], dt_s: f64) -> PredictOutcome {
        self.thrust_scale.on_imu(accel_mps2[2]);
        self.ekf.predict(gyro_rps, accel_mps2, dt_s)
    }

    /// Optical-flow velocity (body horizontal) with its standard deviation.
    pub fn on_flow(&mut self, v_body_mps: [f64; 2], std_mps: f64) -> UpdateOutcome {
        self.ekf.update_flow(v_body_mps, std_mps)
    }

    /// Downward range reading (altitude).
    pub fn on_range_down(&mut self, range_m: f64) -> UpdateOutcome {
        self.ekf.update_range_down(range_m)
    }

    /// One control step, every `Ts` (`dt_s` is the time since the previous step).
    pub fn step(&mut self, input: &StepInput<'_>, dt_s: f64) -> StepOutput {
        if !self.settings.perception.spike_filter {
            return self.step_filtered(input, dt_s);
        }
        let mut input = *input;
        let perception = &self.settings.perception;
        if let Some(up) = &input.range_up {
            if !self.range_up_gate.accept(up, perception) {
                input.range_up = None;
            }
        }
        let Some(scan) = input.scan else {
            return self.step_filtered(&input, dt_s);
        };
        let mut buffer = std::mem::take(&mut self.scan_buffer);
        self.spikes.filter(scan, perception, &mut buffer);
        let out = self.step_filtered(
            &StepInput {
                scan: Some(&buffer),
                ..input
            },
            dt_s,
        );
        self.scan_buffer = buffer;
        out
    }

    /// [`Navigator::step`] after the spike rejection.
    fn step_filtered(&mut self, input: &StepInput<'_>, dt_s: f64) -> StepOutput {
        let dt_s = if dt_s.is_finite() && dt_s > 0.0 {
            dt_s
        } else {
            self.settings.ocp.sample_time_s
        };
        let c = &self.last_command;
        self.commands.push([c.roll_rad, c.pitch_rad, c.thrust_mps2], dt_s);
        let ages = self.compensated_ages(&input.ages);
        let state = input
            .estimate
            .unwrap_or_else(|| self.ekf.estimate().model_state());
        self.thrust_scale.update(
            &self.settings.navigator,
            state[idx::Z],
            self.ekf.estimate().accel_bias_z_mps2,
            self.last_sent_thrust_mps2,
            dt_s,
        );
        let state = match ages.estimate_s {
            Some(age_s) => {
                let hover = hover_input(&self.settings.model);
                self.commands.predict(&self.settings.model, &state, age_s, hover)
            }
            None => state,
        };
        let perceived = self.perceive(input);
        let mut measured_now = perceived.measured_m;
        latency::compensate_distances(&mut measured_now, &state, ages.scan_s, ages.range_up_s);
        self.hold_vanished_sectors(&mut measured_now, &perceived, &state);
        let distances_m = self.hold_or_age(&measured_now, &state, dt_s);
        let heading = self.correct_heading(input, dt_s);
        let references = self.shape_references(&state, &input.references, dt_s);
        let params = self.ocp_params(&state, &distances_m, &references);
        let (outcome, rows, scan_rejected) = match self.settings.perception.mode {
            PerceptionMode::PaperAxes => (self.solve(&params), PlaneRows::new(), perceived.scan_rejected),
            PerceptionMode::Planes => {
                let step = self.planes.update(
                    &self.settings,
                    input.scan,
                    input.cloud.as_ref(),
                    input.range_up.as_ref(),
                    &state,
                    input.yaw_rate_rps,
                    input.references.altitude_m,
                    [ages.scan_s, ages.cloud_s, ages.range_up_s],
                    dt_s,
                );
                let mut rows = step.rows;
                let v_mps = [state[idx::VX], state[idx::VY], state[idx::VZ]];
                recovery::ramp_rows(&mut rows, v_mps, &self.settings);
                let p = PlanesParams {
                    x0: state,
                    z_ref_m: params.z_ref_m,
                    vx_ref_mps: params.vx_ref_mps,
                    vy_ref_mps: params.vy_ref_mps,
                    u_prev: params.u_prev,
                    rows,
                };
                (self.solve_planes(&p), rows, step.scan_rejected)
            }
        };
        let (command, held_plan) =
            self.command_of(outcome.fallback, &state, &input.references, heading.yaw_rate_rps);
        self.last_command = command;
        let command = self.sent(command);
        StepOutput {
            command,
            distances_m,
            planes: rows,
            measured_m: perceived.measured_m,
            free_direction_rad: heading.free_direction_rad,
            heading_rad: heading.heading_rad,
            report: outcome.report,
            fallback: outcome.fallback,
            held_plan,
            scan_rejected,
        }
    }

    /// The command as sent: the OCP's thrust divided by the thrust-effectiveness divisor
    /// (1 when the estimate is inside its deadband), kept inside the OCP's thrust box.
    fn sent(&mut self, mut command: Command) -> Command {
        let s = self.thrust_scale.divisor(&self.settings.navigator);
        if s != 1.0 {
            let ocp = &self.settings.ocp;
            command.thrust_mps2 = (command.thrust_mps2 / s).clamp(ocp.thrust_min_mps2, ocp.thrust_max_mps2);
        }
        self.last_sent_thrust_mps2 = command.thrust_mps2;
        command
    }

    /// The step's command: the plan's first input after a good solve (which becomes the good
    /// plan); after a failed or late one, the good plan's next input, shifted, for up to
    /// `navigator.plan_hold_steps` steps; then (or with no usable estimate) the brake.
    fn command_of(
        &mut self,
        fallback: Option<Fallback>,
        state: &[f64; 6],
        r: &References,
        yaw_rate_rps: f64,
    ) -> (Command, bool) {
        let from_plan = |u: &[f64]| Command {
            roll_rad: u[0],
            pitch_rad: u[1],
            thrust_mps2: u[2],
            yaw_rate_rps,
        };
        match fallback {
            None => {
                self.good_plan.copy_from_slice(&self.u);
                self.good_plan_steps_left = self.settings.navigator.plan_hold_steps;
                (from_plan(&self.u), false)
            }
            Some(f) if f != Fallback::NonFiniteEstimate && self.good_plan_steps_left > 0 => {
                shift_warm_start(&mut self.good_plan);
                self.good_plan_steps_left -= 1;
                (from_plan(&self.good_plan), true)
            }
            Some(_) => {
                self.good_plan_steps_left = 0;
                (self.fallback_command(state, r, yaw_rate_rps), false)
            }
        }
    }

    /// The ages this step compensates (`None`: not at all), and the counts of them.
    fn compensated_ages(&mut self, ages: &InputAges) -> CompensatedAges {
        let max_s = self.settings.navigator.max_compensated_age_s;
        let out = CompensatedAges {
            scan_s: latency::compensated_age_s(ages.scan_s, max_s),
            cloud_s: latency::compensated_age_s(ages.cloud_s, max_s),
            range_up_s: latency::compensated_age_s(ages.range_up_s, max_s),
            estimate_s: latency::compensated_age_s(ages.estimate_s, max_s),
        };
        let largest = [out.scan_s, out.cloud_s, out.range_up_s, out.estimate_s]
            .into_iter()
            .flatten()
            .fold(0.0, f64::max);
        if largest > 0.0 {
            self.compensated_steps += 1;
            self.compensated_age_max_s = self.compensated_age_max_s.max(largest);
        }
        out
    }

    /// Perception: the five distances measured now (paper Section 4); without a scan only
    /// `z+`, from the upward reading.
    fn perceive(&self, input: &StepInput<'_>) -> Perceived {
        let settings = &self.settings.perception;
        let Some(scan) = input.scan else {
            let mut measured_m = [None; N_OBSTACLES];
            if let Some(up) = &input.range_up {
                measured_m[obstacle::Z_PLUS] = upward_distance(up, settings).distance_m;
            }
            return Perceived {
                measured_m,
                scan_rejected: false,
                no_return_only: [false; N_OBSTACLES],
                near_m: 0.0,
                scanned: false,
            };
        };
        let near_m = settings.dropout_guard_range_fraction * scan.range_max_m;
        match obstacle_distances(scan, input.range_up.as_ref(), settings) {
            Ok(d) => Perceived {
                measured_m: d.distances_m,
                scan_rejected: false,
                no_return_only: std::array::from_fn(|a| {
                    d.beams[a].no_returns > 0 && d.distances_m[a].is_some_and(|m| m >= near_m)
                }),
                near_m,
                scanned: true,
            },
            Err(_) => Perceived {
                measured_m: [None; N_OBSTACLES],
                scan_rejected: true,
                no_return_only: [false; N_OBSTACLES],
                near_m,
                scanned: false,
            },
        }
    }

    /// Wet walls (`navigator.vanished_hold_s`): a horizontal sector that saw a near return
    /// (held, dead-reckoned nearer than `near_m`) and now reads far on the word of beams
    /// that saw nothing (no-returns; at least `near_m`) has dropped out: it is measured `None` and held, dead-reckoned with
    /// the velocity like an unknown sector, not read as free space; for `vanished_hold_s`
    /// (instead of `unknown_hold_s`) while it keeps seeing nothing: a vehicle that braked in
    /// front of a wet wall must not fly into it once `unknown_hold_s` is over. Once the hold
    /// is over, or the vehicle moves away from it (faster than [`VANISH_MAX_RECEDE_MPS`]: the
    /// wall behind a vehicle flying on leaves the lidar's range), the no-returns count as
    /// free again; any return ends it.
    fn hold_vanished_sectors(
        &mut self,
        measured: &mut [Option<f64>; N_OBSTACLES],
        p: &Perceived,
        state: &[f64; 6],
    ) {
        let nav = &self.settings.navigator;
        let rates = obstacle_rates(state);
        if !p.scanned {
            // between scans a held sector stays as it is (vanished or not)
            return;
        }
        for (a, m) in measured.iter_mut().enumerate().take(N_OBSTACLES - 1) {
            let limit_s = if self.vanished[a] {
                nav.vanished_hold_s.max(nav.unknown_hold_s)
            } else {
                nav.unknown_hold_s
            };
            // the vehicle has not moved away from it (`ddot^a` below VANISH_MAX_RECEDE_MPS)
            let not_receding = rates[a] < VANISH_MAX_RECEDE_MPS;
            let was_near = self.held_age_s[a] <= limit_s && self.held_m[a] < p.near_m && not_receding;
            self.vanished[a] = nav.vanished_hold_s > 0.0 && p.no_return_only[a] && m.is_some() && was_near;
            if self.vanished[a] {
                *m = None;
                self.vanished_sector_steps += 1;
            }
        }
    }

    /// Sector-steps held as dropped out instead of free (`navigator.vanished_hold_s`).
    pub fn vanished_sector_steps(&self) -> u64 {
        self.vanished_sector_steps
    }

    /// A sector without a measurement keeps its last distance, dead-reckoned with the
    /// estimated velocity (`d^a' = ddot^a`), for `unknown_hold_s`; then it counts as free.
    fn hold_or_age(
        &mut self,
        measured: &[Option<f64>; N_OBSTACLES],
        state: &[f64; 6],
        dt_s: f64,
    ) -> [f64; N_OBSTACLES] {
        let nav = &self.settings.navigator;
        let rates = obstacle_rates(state);
        for a in 0..N_OBSTACLES {
            match measured[a] {
                Some(d) if d.is_finite() => {
                    self.held_m[a] = d.max(0.0);
                    self.held_age_s[a] = 0.0;
                }
                _ => {
                    self.held_age_s[a] += dt_s;
                    let hold_s = if self.vanished[a] {
                        nav.vanished_hold_s.max(nav.unknown_hold_s)
                    } else {
                        nav.unknown_hold_s
                    };
                    if self.held_age_s[a] <= hold_s {
                        let rate = if rates[a].is_finite() { rates[a] } else { 0.0 };
                        self.held_m[a] = (self.held_m[a] + rate * dt_s).max(0.0);
                    } else {
                        self.held_m[a] = nav.unknown_distance_m;
                    }
                }
            }
        }
        self.held_m
    }

    /// Heading correction (paper Section 5): free direction (over the beams around the route
    /// hint, if the references carry one), complementary filter, command.
    fn correct_heading(&mut self, input: &StepInput<'_>, dt_s: f64) -> HeadingCommand {
        let hint = input.references.direction_hint_rad;
        let psi = input
            .scan
            .and_then(|scan| {
                free_direction_hinted(scan, &self.settings.perception, &self.settings.heading, hint).ok()
            })
            .and_then(|f| f.psi_rad);
        let step = self.heading.update_with_rate(input.yaw_rate_rps, dt_s, psi);
        HeadingCommand {
            free_direction_rad: psi,
            heading_rad: step.heading_rad,
            yaw_rate_rps: step.yaw_rate_ref_rps,
        }
    }

    /// Altitude reference shaping (integral action without touching the OCP): `z_r + b`,
    /// `b' = k_i (z_r - z)` near a steady state, `|b| <= limit`.
    fn shape_references(&mut self, state: &[f64; 6], r: &References, dt_s: f64) -> References {
        let nav = &self.settings.navigator;
        let (z, vz) = (state[idx::Z], state[idx::VZ]);
        let usable = z.is_finite() && vz.is_finite() && r.altitude_m.is_finite();
        if nav.altitude_integral_gain_per_s > 0.0 && usable && vz.abs() < nav.altitude_integral_max_vz_mps {
            let b = self.altitude_bias_m + nav.altitude_integral_gain_per_s * (r.altitude_m - z) * dt_s;
            self.altitude_bias_m = b.clamp(-nav.altitude_integral_limit_m, nav.altitude_integral_limit_m);
        }
        References {
            altitude_m: r.altitude_m + self.altitude_bias_m,
            ..*r
        }
    }

    /// The altitude reference offset `b` [m] of the reference shaping.
    pub fn altitude_bias_m(&self) -> f64 {
        self.altitude_bias_m
    }

    /// The OCP's parameter vector `p = [x0, z_r, vx_r, vy_r, u_prev, d_s]`.
    fn ocp_params(&self, state: &[f64; 6], distances_m: &[f64; N_OBSTACLES], r: &References) -> OcpParams {
        let mut x0 = [0.0; NX];
        x0[..6].copy_from_slice(state);
        x0[idx::D0..].copy_from_slice(distances_m);
        let c = &self.last_command;
        OcpParams {
            x0,
            z_ref_m: r.altitude_m,
            vx_ref_mps: r.vx_mps,
            vy_ref_mps: r.vy_mps,
            u_prev: [c.roll_rad, c.pitch_rad, c.thrust_mps2],
            safety_distance_m: self.settings.navigator.safety_distance_m,
        }
    }

    /// Warm-started solve; decides whether the answer can be flown.
    fn solve(&mut self, params: &OcpParams) -> SolveOutcome {
        let finite = params.first_non_finite().is_none();
        self.solve_checked(finite, |solver, u| solver.solve(params, u))
    }

    /// [`Navigator::solve`] for the K-plane OCP (`planes` mode); a non-finite parameter is
    /// found without allocating.
    fn solve_planes(&mut self, p: &PlanesParams) -> SolveOutcome {
        let finite = p.x0.iter().chain(&p.u_prev).all(|v| v.is_finite())
            && [p.z_ref_m, p.vx_ref_mps, p.vy_ref_mps]
                .iter()
                .all(|v| v.is_finite())
            && p.rows.as_slice().iter().all(|r| r.distance_m.is_finite());
        self.solve_checked(finite, |solver, u| solver.solve_planes(p, u))
    }

    /// The shared part of both solves: a non-finite parameter is the fallback
    /// `NonFiniteEstimate`; otherwise the shifted plan is the warm start, and an error or a
    /// non-finite answer is a fallback too (the plan then goes back to hover).
    fn solve_checked(
        &mut self,
        params_finite: bool,
        solve: impl FnOnce(&mut (dyn Solver + Send), &mut [f64]) -> Result<SolveReport, SolverError>,
    ) -> SolveOutcome {
        let (report, fallback) = if !params_finite {
            (None, Some(Fallback::NonFiniteEstimate))
        } else {
            shift_warm_start(&mut self.u);
            match solve(self.solver.as_mut(), &mut self.u) {
                Ok(report) if !self.u.iter().all(|v| v.is_finite()) => {
                    (Some(report), Some(Fallback::NonFiniteSolution))
                }
                Ok(report) if report.status == SolveStatus::OutOfTime => {
                    (Some(report), Some(Fallback::OutOfTime))
                }
                Ok(report)
                    if report.status == SolveStatus::NotConverged
                        && Self::violates(
                            report.max_violation_m,
                            self.settings.navigator.max_unconverged_violation_m,
                        ) =>
                {
                    (Some(report), Some(Fallback::NotConverged))
                }
                Ok(report) => (Some(report), None),
                Err(_) => (None, Some(Fallback::SolverError)),
            }
        };
        // a failed solve starts the next one cold; a late or unconverged one keeps its finite
        // iterate as the warm start (a cold start would need more iterations still)
        if fallback.is_some() && !matches!(fallback, Some(Fallback::OutOfTime | Fallback::NotConverged)) {
            self.reset_plan();
        }
        SolveOutcome { report, fallback }
    }

    /// Whether a violation `v_m` exceeds `limit_m` (a NaN violation does).
    fn violates(v_m: f64, limit_m: f64) -> bool {
        v_m.is_nan() || v_m > limit_m
    }

    /// Back to the hover plan (the next solve starts cold).
    fn reset_plan(&mut self) {
        let hover = hover_input(&self.settings.model);
        for uj in self.u.chunks_exact_mut(NU) {
            uj.copy_from_slice(&hover);
        }
    }

    /// A level hover without the NMPC for a host whose state is partly stale (the onboard
    /// core's brake): roll and pitch 0, yaw rate 0, and the fallback's thrust law
    /// `g + k_z (z_r - z) - k_vz vz` with whatever is known (`None` or non-finite: that term
    /// is left out; nothing known: `T = g`), clamped to the OCP's thrust box. Without the
    /// altitude term a thrust mismatch climbs (or sinks) for as long as the brake lasts.
    pub fn hover_command(&self, z_m: Option<f64>, vz_mps: Option<f64>, z_ref_m: f64) -> Command {
        let z_err_m = match z_m {
            Some(z) if z.is_finite() && z_ref_m.is_finite() => z_ref_m - z,
            _ => 0.0,
        };
        let vz_mps = vz_mps.filter(|v| v.is_finite()).unwrap_or(0.0);
        Command {
            roll_rad: 0.0,
            pitch_rad: 0.0,
            thrust_mps2: self.fallback_thrust(z_err_m, vz_mps),
            yaw_rate_rps: 0.0,
        }
    }

    /// The fallbacks' thrust law `g + k_z e_z - k_vz vz`, clamped to the OCP's thrust box.
    fn fallback_thrust(&self, z_err_m: f64, vz_mps: f64) -> f64 {
        let nav = &self.settings.navigator;
        let ocp = &self.settings.ocp;
        let thrust = self.settings.model.gravity_mps2 + nav.fallback_altitude_gain_per_s2 * z_err_m
            - nav.fallback_vertical_velocity_gain_per_s * vz_mps;
        thrust.clamp(ocp.thrust_min_mps2, ocp.thrust_max_mps2)
    }

    /// A safe command without the NMPC: tilt against the velocity (brake), hold the
    /// altitude reference with a PD thrust law, keep the heading command.
    fn fallback_command(&self, state: &[f64; 6], r: &References, yaw_rate_rps: f64) -> Command {
        let nav = &self.settings.navigator;
        let ocp = &self.settings.ocp;
        let g = self.settings.model.gravity_mps2;
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let (z, vx, vy, vz) = (
            finite(state[idx::Z]),
            finite(state[idx::VX]),
            finite(state[idx::VY]),
            finite(state[idx::VZ]),
        );
        let z_err = if state[idx::Z].is_finite() {
            r.altitude_m - z
        } else {
            0.0
        };
        let cmd = Command {
            // positive roll accelerates toward -y, positive pitch toward +x
            roll_rad: (nav.fallback_velocity_gain_rad_per_mps * vy).clamp(ocp.roll_min_rad, ocp.roll_max_rad),
            pitch_rad: (-nav.fallback_velocity_gain_rad_per_mps * vx)
                .clamp(ocp.pitch_min_rad, ocp.pitch_max_rad),
            thrust_mps2: self.fallback_thrust(z_err, vz),
            yaw_rate_rps: finite(yaw_rate_rps),
        };
        if cmd.is_finite() {
            cmd
        } else {
            Command {
                roll_rad: 0.0,
                pitch_rad: 0.0,
                thrust_mps2: g,
                yaw_rate_rps: 0.0,
            }
        }
    }
}
