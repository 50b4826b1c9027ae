//! One step of the paper's control loop (Mansouri et al., IFAC 2020, Fig. 1), top to bottom:
//! estimate -> perception -> heading -> OCP parameters -> solve -> fallback -> command.
//!
//! The navigator knows no topics, clocks or threads (PX4 style): the simulator, the ROS 2
//! node and the MAVLink bridge all feed it plain messages and call [`Navigator::step`] every
//! `Ts`. The estimator runs inside it at the IMU rate ([`Navigator::on_imu`], ...), the step
//! reads the latest estimate. Nothing here allocates after [`Navigator::new`].

mod descent;
mod fallback;
mod io;
pub mod latency;
mod planes;
mod recovery;
mod sectors;
mod thrust_scale;

use crate::config::Settings;
use crate::estimator::{Ekf, PredictOutcome, UpdateOutcome};
use crate::heading::{free_direction_hinted, HeadingFilter};
use crate::model::{hover_input, idx, NU, NX, N_OBSTACLES};
use crate::ocp::planes::{PlaneRows, PlanesParams};
use crate::ocp::{shift_warm_start, OcpParams};
use crate::perception::{LaserScan, PerceptionMode, RangeSpikeGate, SpikeFilter};
use crate::solver::{SolveReport, SolveStatus, Solver, SolverError};
use crate::validate::ConfigError;

pub use crate::navigator_settings::NavigatorSettings;
pub use io::{Command, Fallback, References, StepInput, StepOutput};
pub use latency::InputAges;
pub use sectors::VANISH_MAX_RECEDE_MPS;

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
    /// The descent governor's state (its last offset: [`Navigator::descent_offset_m`]).
    descent: descent::DescentGovernor,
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
            descent: descent::DescentGovernor::default(),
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

    /// A 3D lidar sweep as it arrives (`planes` mode): reduced to planes now
    /// (`perception::planes_from_cloud`, levelled with the roll and pitch of `estimate`, the
    /// host's estimate as in [`StepInput::estimate`], `None`: the navigator's EKF), as
    /// `pointcloud_to_laserscan` does in its own node, so that the next
    /// [`Navigator::step`] whose `StepInput::cloud` is `Some` (the same sweep) takes the
    /// planes instead of reducing the cloud itself: the step's time is the control law's. A
    /// host that never calls this loses nothing: the step then reduces the cloud as before.
    pub fn on_cloud(&mut self, cloud: &crate::perception::PointCloud<'_>, estimate: Option<[f64; 6]>) {
        if self.settings.perception.mode != PerceptionMode::Planes {
            return;
        }
        let x = estimate.unwrap_or_else(|| self.ekf.estimate().model_state());
        self.planes.reduce_cloud(&self.settings, cloud, &x);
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

    /// Altitude reference shaping (integral action without touching the OCP): `z_r + b + o`,
    /// with the descent governor's offset `o` (`navigator/descent.rs`) and `b' = k_i (z_r + o
    /// - z)` near a steady state, `|b| <= limit`.
    fn shape_references(&mut self, state: &[f64; 6], r: &References, dt_s: f64) -> References {
        let nav = &self.settings.navigator;
        let (z, vz) = (state[idx::Z], state[idx::VZ]);
        let offset_m = self.descent.update(nav.altitude_descent_rate_mps, z, vz, dt_s);
        let usable = z.is_finite() && vz.is_finite() && r.altitude_m.is_finite();
        if nav.altitude_integral_gain_per_s > 0.0 && usable && vz.abs() < nav.altitude_integral_max_vz_mps {
            let error_m = r.altitude_m + offset_m - z;
            let b = self.altitude_bias_m + nav.altitude_integral_gain_per_s * error_m * dt_s;
            self.altitude_bias_m = b.clamp(-nav.altitude_integral_limit_m, nav.altitude_integral_limit_m);
        }
        References {
            altitude_m: r.altitude_m + self.altitude_bias_m + offset_m,
            ..*r
        }
    }

    /// The descent governor's offset `o` [m] of the last step's altitude reference.
    pub fn descent_offset_m(&self) -> f64 {
        self.descent.offset_m()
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
}
