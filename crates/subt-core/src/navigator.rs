//! One step of the paper's control loop (Mansouri et al., IFAC 2020, Fig. 1), top to bottom:
//! estimate -> perception -> heading -> OCP parameters -> solve -> fallback -> command.
//!
//! The navigator knows no topics, clocks or threads (PX4 style): the simulator, the ROS 2
//! node and the MAVLink bridge all feed it plain messages and call [`Navigator::step`] every
//! `Ts`. The estimator runs inside it at the IMU rate ([`Navigator::on_imu`], ...), the step
//! reads the latest estimate. Nothing here allocates after [`Navigator::new`].

use serde::{Deserialize, Serialize};

use crate::config::Settings;
use crate::estimator::{Ekf, EstimatorSettings, PredictOutcome, UpdateOutcome};
use crate::heading::{free_direction, HeadingFilter};
use crate::model::{idx, NU, NX, N_OBSTACLES};
use crate::ocp::{shift_warm_start, OcpParams};
use crate::perception::{classify_reading, obstacle_distances, BeamClass, LaserScan, RangeReading};
use crate::settings_doc::{key, KeyDoc, NON_NEGATIVE, POSITIVE};
use crate::solver::{SolveReport, Solver};
use crate::validate::{check_non_negative, check_positive, ConfigError};

/// Navigator settings: the per-solve parameters the paper fixes, and the fallbacks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NavigatorSettings {
    /// Safety distance `d_s` [m] of the collision constraints (paper Section 6: 1 m).
    pub safety_distance_m: f64,
    /// How long a sector whose beams all failed keeps its last distance (dead-reckoned with
    /// the estimated velocity) before it counts as `unknown_distance_m` [s].
    pub unknown_hold_s: f64,
    /// Distance used for a sector with no usable beam and no recent value [m] (free space).
    pub unknown_distance_m: f64,
    /// Fallback velocity gain [rad per m/s]: tilt against the velocity to brake.
    pub fallback_velocity_gain: f64,
    /// Fallback altitude gain [1/s^2] and vertical-velocity gain [1/s] of the thrust law.
    pub fallback_altitude_gain: f64,
    /// See `fallback_altitude_gain`.
    pub fallback_vertical_velocity_gain: f64,
    /// Integral gain `k_i` [1/s] of the altitude reference shaping: the OCP's `z_r` becomes
    /// `z_r + b`, `b' = k_i (z_r - z)`, so that a thrust mismatch (the OCP's hover is `T = g`)
    /// leaves no steady altitude offset; 0 turns it off (the paper's loop).
    pub altitude_integral_gain_per_s: f64,
    /// Largest `|b|` [m] of the altitude reference shaping.
    pub altitude_integral_limit_m: f64,
    /// The integrator runs only while `|vz|` is below this [m/s] (near a steady state), so
    /// that climbs and descents do not wind it up.
    pub altitude_integral_max_vz_mps: f64,
}

impl Default for NavigatorSettings {
    fn default() -> Self {
        NavigatorSettings {
            safety_distance_m: 1.0,
            unknown_hold_s: 1.0,
            unknown_distance_m: 10.0,
            fallback_velocity_gain: 0.3,
            fallback_altitude_gain: 2.0,
            fallback_vertical_velocity_gain: 2.5,
            altitude_integral_gain_per_s: 0.2,
            altitude_integral_limit_m: 1.0,
            altitude_integral_max_vz_mps: 0.2,
        }
    }
}

impl NavigatorSettings {
    /// Key table of `[navigator]` (see [`crate::settings_doc`]).
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("safety_distance_m", "m", NON_NEGATIVE, "Safety distance `d_s` of the collision constraints (Section 6: 1 m)"),
        key("unknown_hold_s", "s", NON_NEGATIVE, "How long a sector with no usable beam keeps its last distance, dead-reckoned"),
        key("unknown_distance_m", "m", POSITIVE, "Distance of a sector with no usable beam and no recent value (free space)"),
        key("fallback_velocity_gain", "rad/(m/s)", NON_NEGATIVE, "Fallback command: tilt against the velocity to brake"),
        key("fallback_altitude_gain", "1/s^2", NON_NEGATIVE, "Fallback command: altitude gain of the thrust law"),
        key("fallback_vertical_velocity_gain", "1/s", NON_NEGATIVE, "Fallback command: vertical-velocity gain of the thrust law"),
        key("altitude_integral_gain_per_s", "1/s", NON_NEGATIVE, "Integral gain `k_i` of the altitude reference shaping `z_r + b`, `b' = k_i (z_r - z)`; 0 = the paper's loop"),
        key("altitude_integral_limit_m", "m", NON_NEGATIVE, "Largest `|b|` of the altitude reference shaping"),
        key("altitude_integral_max_vz_mps", "m/s", NON_NEGATIVE, "The altitude integrator runs only while `|vz|` is below this"),
    ];

    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_non_negative("navigator.safety_distance_m", self.safety_distance_m)?;
        check_non_negative("navigator.unknown_hold_s", self.unknown_hold_s)?;
        check_positive("navigator.unknown_distance_m", self.unknown_distance_m)?;
        check_non_negative("navigator.fallback_velocity_gain", self.fallback_velocity_gain)?;
        check_non_negative("navigator.fallback_altitude_gain", self.fallback_altitude_gain)?;
        check_non_negative(
            "navigator.fallback_vertical_velocity_gain",
            self.fallback_vertical_velocity_gain,
        )?;
        check_non_negative(
            "navigator.altitude_integral_gain_per_s",
            self.altitude_integral_gain_per_s,
        )?;
        check_non_negative(
            "navigator.altitude_integral_limit_m",
            self.altitude_integral_limit_m,
        )?;
        check_non_negative(
            "navigator.altitude_integral_max_vz_mps",
            self.altitude_integral_max_vz_mps,
        )?;
        Ok(())
    }
}

/// References of one step, set by the mission layer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct References {
    /// Altitude reference `z_r` [m].
    pub altitude_m: f64,
    /// Body-frame forward velocity reference `vx_r` [m/s].
    pub vx_mps: f64,
    /// Body-frame lateral velocity reference `vy_r` [m/s].
    pub vy_mps: f64,
}

/// Inputs of one control step (the slow-rate sensors; the IMU and flow go to `on_*`).
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a> {
    /// The newest 2D scan, if one arrived since the last step.
    pub scan: Option<&'a LaserScan>,
    /// The newest upward range reading (z+), if any.
    pub range_up: Option<RangeReading>,
    /// Gyro z rate `w_z` [rad/s] for the heading filter (body, CCW positive).
    pub yaw_rate_rps: f64,
    /// An external state estimate `[z, vx, vy, vz, phi, theta]` (e.g. the flight
    /// controller's EKF); `None` uses the navigator's own estimator.
    pub estimate: Option<[f64; 6]>,
    /// References.
    pub references: References,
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
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    /// The command (always finite).
    pub command: Command,
    /// The five distances the OCP used [m] (x+, x-, y+, y-, z+).
    pub distances_m: [f64; N_OBSTACLES],
    /// The five distances perception measured in this step (`None`: no usable beam).
    pub measured_m: [Option<f64>; N_OBSTACLES],
    /// Free-space direction `psi_k` [rad], when the scan gave one.
    pub free_direction_rad: Option<f64>,
    /// Filtered heading `h` [rad].
    pub heading_rad: f64,
    /// The solver's report, when it returned one.
    pub report: Option<SolveReport>,
    /// Set when the command is the fallback, with the reason.
    pub fallback: Option<Fallback>,
    /// Whether the scan was rejected as uninterpretable.
    pub scan_rejected: bool,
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
}

impl Navigator {
    /// Validates the settings and builds every workspace.
    pub fn new(settings: &Settings) -> Result<Self, ConfigError> {
        settings.validate()?;
        let estimator = EstimatorSettings {
            gravity_mps2: settings.model.gravity_mps2,
            ..settings.estimator.clone()
        };
        let ekf = Ekf::new(&estimator)?;
        let heading = HeadingFilter::new(&settings.heading)?;
        let solver = settings.build_solver();
        let mut u = vec![0.0; settings.ocp.n_decision()];
        let hover = [0.0, 0.0, settings.model.gravity_mps2];
        for uj in u.chunks_exact_mut(NU) {
            uj.copy_from_slice(&hover);
        }
        Ok(Navigator {
            settings: settings.clone(),
            ekf,
            heading,
            solver,
            u,
            last_command: Command {
                roll_rad: 0.0,
                pitch_rad: 0.0,
                thrust_mps2: hover[2],
                yaw_rate_rps: 0.0,
            },
            held_m: [settings.navigator.unknown_distance_m; N_OBSTACLES],
            held_age_s: [f64::INFINITY; N_OBSTACLES],
            altitude_bias_m: 0.0,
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

    /// The last planned input sequence `u_0..u_{N-1}`.
    pub fn plan(&self) -> &[f64] {
        &self.u
    }

    /// IMU sample (prediction of the estimator), at the IMU rate.
    pub fn on_imu(&mut self, gyro_rps: [f64; 3], accel_mps2: [f64; 3], dt_s: f64) -> PredictOutcome {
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
        let dt_s = if dt_s.is_finite() && dt_s > 0.0 {
            dt_s
        } else {
            self.settings.ocp.sample_time_s
        };
        let state = input
            .estimate
            .unwrap_or_else(|| self.ekf.estimate().model_state());
        let (measured_m, scan_rejected) = self.perceive(input);
        let distances_m = self.hold_or_age(&measured_m, &state, dt_s);
        let (free_direction_rad, heading_rad, yaw_rate_rps) = self.correct_heading(input, dt_s);
        let references = self.shape_references(&state, &input.references, dt_s);
        let params = self.ocp_params(&state, &distances_m, &references);
        let (report, fallback) = self.solve(&params);
        let command = match fallback {
            None => Command {
                roll_rad: self.u[0],
                pitch_rad: self.u[1],
                thrust_mps2: self.u[2],
                yaw_rate_rps,
            },
            Some(_) => self.fallback_command(&state, &input.references, yaw_rate_rps),
        };
        self.last_command = command;
        StepOutput {
            command,
            distances_m,
            measured_m,
            free_direction_rad,
            heading_rad,
            report,
            fallback,
            scan_rejected,
        }
    }

    /// Perception: the five distances measured now (paper Section 4).
    fn perceive(&self, input: &StepInput<'_>) -> ([Option<f64>; N_OBSTACLES], bool) {
        let Some(scan) = input.scan else {
            let mut m = [None; N_OBSTACLES];
            if let Some(up) = &input.range_up {
                m[4] = match classify_reading(
                    up.range_m,
                    up.range_min_m,
                    up.range_max_m,
                    &self.settings.perception,
                ) {
                    BeamClass::Return(r) => Some(r),
                    BeamClass::NoReturn if up.range_max_m.is_finite() => Some(up.range_max_m),
                    _ => None,
                };
            }
            return (m, false);
        };
        match obstacle_distances(scan, input.range_up.as_ref(), &self.settings.perception) {
            Ok(d) => (d.distances_m, false),
            Err(_) => ([None; N_OBSTACLES], true),
        }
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
        let v = [state[1], state[2], state[3]];
        let rates = [-v[0], v[0], -v[1], v[1], -v[2]];
        for a in 0..N_OBSTACLES {
            match measured[a] {
                Some(d) if d.is_finite() => {
                    self.held_m[a] = d.max(0.0);
                    self.held_age_s[a] = 0.0;
                }
                _ => {
                    self.held_age_s[a] += dt_s;
                    if self.held_age_s[a] <= nav.unknown_hold_s {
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

    /// Heading correction (paper Section 5): free direction, complementary filter, command.
    fn correct_heading(&mut self, input: &StepInput<'_>, dt_s: f64) -> (Option<f64>, f64, f64) {
        let psi = input
            .scan
            .and_then(|scan| free_direction(scan, &self.settings.perception).ok())
            .and_then(|f| f.psi_rad);
        let step = self.heading.update_with_rate(input.yaw_rate_rps, dt_s, psi);
        (psi, step.heading_rad, step.yaw_rate_ref_rps)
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
    fn solve(&mut self, params: &OcpParams) -> (Option<SolveReport>, Option<Fallback>) {
        if params.first_non_finite().is_some() {
            self.reset_plan();
            return (None, Some(Fallback::NonFiniteEstimate));
        }
        shift_warm_start(&mut self.u);
        match self.solver.solve(params, &mut self.u) {
            Ok(report) if self.u.iter().all(|v| v.is_finite()) => (Some(report), None),
            Ok(report) => {
                self.reset_plan();
                (Some(report), Some(Fallback::NonFiniteSolution))
            }
            Err(_) => {
                self.reset_plan();
                (None, Some(Fallback::SolverError))
            }
        }
    }

    fn reset_plan(&mut self) {
        let hover = [0.0, 0.0, self.settings.model.gravity_mps2];
        for uj in self.u.chunks_exact_mut(NU) {
            uj.copy_from_slice(&hover);
        }
    }

    /// A safe command without the NMPC: tilt against the velocity (brake), hold the
    /// altitude reference with a PD thrust law, keep the heading command.
    fn fallback_command(&self, state: &[f64; 6], r: &References, yaw_rate_rps: f64) -> Command {
        let nav = &self.settings.navigator;
        let ocp = &self.settings.ocp;
        let g = self.settings.model.gravity_mps2;
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let (z, vx, vy, vz) = (
            finite(state[0]),
            finite(state[1]),
            finite(state[2]),
            finite(state[3]),
        );
        let z_err = if state[0].is_finite() {
            r.altitude_m - z
        } else {
            0.0
        };
        let thrust = g + nav.fallback_altitude_gain * z_err - nav.fallback_vertical_velocity_gain * vz;
        let cmd = Command {
            // positive roll accelerates toward -y, positive pitch toward +x
            roll_rad: (nav.fallback_velocity_gain * vy).clamp(ocp.roll_min_rad, ocp.roll_max_rad),
            pitch_rad: (-nav.fallback_velocity_gain * vx).clamp(ocp.pitch_min_rad, ocp.pitch_max_rad),
            thrust_mps2: thrust.clamp(ocp.thrust_min_mps2, ocp.thrust_max_mps2),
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
