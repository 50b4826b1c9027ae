//! The vehicle plant: the "real" quadrotor the simulator flies, deliberately *not* the NMPC's
//! prediction model (`subt_core::model`).
//!
//! State: world-frame position and velocity, attitude as ZYX Euler angles (roll, pitch, yaw;
//! `R_world_body = Rz(yaw) Ry(pitch) Rx(roll)`, REP-103 body frame x forward, y left, z up) with
//! their rates, and the throttle. Input: an [`AttitudeCommand`] as the NMPC sends it (roll,
//! pitch, yaw rate, mass-normalized thrust in m/s^2).
//!
//! - **Attitude loop**: roll and pitch track `K * command` (clamped to `max_tilt_deg`) as a
//!   first-order lag `tau` (the paper's identified model, eq. for `phi'`) or a second-order
//!   system (`natural_frequency`, `damping`), with the angle rate limited to
//!   `max_tilt_rate_dps`; the yaw rate tracks its command with a first-order lag, limited to
//!   `max_yaw_rate_dps`.
//! - **Thrust**: the command `T` [m/s^2] maps to a throttle `hover_throttle * T / g` in [0, 1]
//!   (the flight controller's map, [`PlantSettings::throttle_from_thrust`]); the motors follow
//!   with a first-order lag; the thrust they give is `thrust_mismatch * g * throttle /
//!   hover_throttle` (mismatch 1: the map is exact; 0.9: a 10 % heavier vehicle).
//! - **Drag**: `-(D_lin v + D_quad |v| v)` per body axis on the air-relative velocity.
//! - **Wind**: mean wind plus gusts, a seeded first-order Gauss-Markov process per world axis.
//! - **Ground**: optional contact with a floor height given by the caller (the world knows it).
//! - Integrated with RK4 (or semi-implicit Euler) at `integration_rate_hz` (>= 200 Hz); a
//!   [`Plant::step`] of any `dt` is split into sub-steps.

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_finite, check_non_negative, check_positive};

use crate::error::SimError;
use crate::rng::SimRng;
use crate::world::{StartPose, World};

/// What the controller sends: the NMPC's input `u = [phi_d, theta_d, T]` plus the heading
/// correction's yaw-rate command.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AttitudeCommand {
    /// Desired roll `phi_d`, rad (positive: right side down, thrust toward -y).
    pub roll_rad: f64,
    /// Desired pitch `theta_d`, rad (positive: nose down, thrust toward +x).
    pub pitch_rad: f64,
    /// Desired yaw rate, rad/s (positive: turn left). Taken as the rate of the yaw angle
    /// (about world z); at the small tilts of this vehicle it equals the body z rate.
    pub yaw_rate_radps: f64,
    /// Mass-normalized thrust `T`, m/s^2 (hover is `g`).
    pub thrust_mps2: f64,
}

impl AttitudeCommand {
    /// Level hover for gravity `g_mps2`.
    pub fn hover(g_mps2: f64) -> Self {
        AttitudeCommand {
            thrust_mps2: g_mps2,
            ..Default::default()
        }
    }

    fn is_finite(&self) -> bool {
        [
            self.roll_rad,
            self.pitch_rad,
            self.yaw_rate_radps,
            self.thrust_mps2,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// Order of the roll/pitch response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttitudeResponse {
    /// `phi' = (K phi_d - phi) / tau` (the NMPC's own form, with the plant's numbers).
    #[default]
    FirstOrder,
    /// `phi'' = wn^2 (K phi_d - phi) - 2 zeta wn phi'`.
    SecondOrder,
}

/// The attitude loop of the flight controller (`[plant.attitude]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AttitudeLoopSettings {
    /// First- or second-order roll/pitch response.
    pub response: AttitudeResponse,
    /// Roll time constant (first order), s. Default 0.5 (the paper's `tau_phi`).
    pub roll_time_constant_s: f64,
    /// Pitch time constant (first order), s. Default 0.5 (the paper's `tau_theta`).
    pub pitch_time_constant_s: f64,
    /// Natural frequency of the second-order response, rad/s. Default 4.
    pub natural_frequency_radps: f64,
    /// Damping ratio of the second-order response. Default 0.8.
    pub damping_ratio: f64,
    /// Steady-state roll per commanded roll (`K_phi`). Default 1.
    pub roll_gain: f64,
    /// Steady-state pitch per commanded pitch (`K_theta`). Default 1.
    pub pitch_gain: f64,
    /// Largest roll or pitch (commands are clamped to it), degrees. Default 35.
    pub max_tilt_deg: f64,
    /// Largest roll or pitch rate, degrees/s. Default 200.
    pub max_tilt_rate_dps: f64,
    /// Yaw-rate time constant, s. Default 0.1.
    pub yaw_rate_time_constant_s: f64,
    /// Largest yaw rate (commands are clamped to it), degrees/s. Default 90.
    pub max_yaw_rate_dps: f64,
}

impl Default for AttitudeLoopSettings {
    fn default() -> Self {
        AttitudeLoopSettings {
            response: AttitudeResponse::FirstOrder,
            roll_time_constant_s: 0.5,
            pitch_time_constant_s: 0.5,
            natural_frequency_radps: 4.0,
            damping_ratio: 0.8,
            roll_gain: 1.0,
            pitch_gain: 1.0,
            max_tilt_deg: 35.0,
            max_tilt_rate_dps: 200.0,
            yaw_rate_time_constant_s: 0.1,
            max_yaw_rate_dps: 90.0,
        }
    }
}

/// Wind: a mean plus gusts (`[plant.wind]`); gusts are off by default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindSettings {
    /// Mean wind, world frame, m/s. Default 0.
    pub mean_world_mps: [f64; 3],
    /// Standard deviation of the gusts per world axis, m/s. Default 0 (no gusts).
    pub gust_std_mps: f64,
    /// Correlation time of the gusts, s. Default 2.
    pub gust_time_constant_s: f64,
}

impl Default for WindSettings {
    fn default() -> Self {
        WindSettings {
            mean_world_mps: [0.0; 3],
            gust_std_mps: 0.0,
            gust_time_constant_s: 2.0,
        }
    }
}

/// How the plant is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Classic fourth-order Runge-Kutta.
    #[default]
    Rk4,
    /// Semi-implicit (symplectic) Euler: velocities first, then positions with the new ones.
    SemiImplicitEuler,
}

/// The vehicle plant's settings (`[plant]`); model mismatch against the NMPC is set here
/// (`thrust_mismatch`, the drag coefficients, the attitude time constants and gains).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantSettings {
    /// Integration rate, Hz (>= 200). Default 400.
    pub integration_rate_hz: f64,
    /// Integration scheme. Default RK4.
    pub integrator: Integrator,
    /// Gravity, m/s^2. Default 9.8 (the paper's `g`).
    pub gravity_mps2: f64,
    /// Radius of the body sphere used for collisions, m. Default 0.3.
    pub body_radius_m: f64,
    /// Height of the landing gear below the body sphere, m: resting on the ground, the body
    /// centre is `body_radius_m + landing_gear_m` above the floor, so a landed vehicle does
    /// not count as touching the mesh. Default 0.05.
    pub landing_gear_m: f64,
    /// Throttle (0..1) that hovers the nominal vehicle; the command map uses it. Default 0.5.
    pub hover_throttle: f64,
    /// Actual thrust / nominal thrust at the same throttle (1: no mismatch). Default 1.
    pub thrust_mismatch: f64,
    /// Motor (throttle) time constant, s. Default 0.05.
    pub thrust_time_constant_s: f64,
    /// Linear drag per body axis `[x, y, z]`, 1/s. Default `[0.1, 0.1, 0.2]` (the paper's
    /// `A_x, A_y, A_z`).
    pub drag_linear_per_s: [f64; 3],
    /// Quadratic drag per body axis, 1/m. Default `[0.03, 0.03, 0.03]`.
    pub drag_quadratic_per_m: [f64; 3],
    /// The flight controller's attitude loop.
    pub attitude: AttitudeLoopSettings,
    /// Mean wind and gusts.
    pub wind: WindSettings,
}

impl Default for PlantSettings {
    fn default() -> Self {
        PlantSettings {
            integration_rate_hz: 400.0,
            integrator: Integrator::Rk4,
            gravity_mps2: 9.8,
            body_radius_m: 0.3,
            landing_gear_m: 0.05,
            hover_throttle: 0.5,
            thrust_mismatch: 1.0,
            thrust_time_constant_s: 0.05,
            drag_linear_per_s: [0.1, 0.1, 0.2],
            drag_quadratic_per_m: [0.03, 0.03, 0.03],
            attitude: AttitudeLoopSettings::default(),
            wind: WindSettings::default(),
        }
    }
}

impl PlantSettings {
    /// Checks every field; errors name it as `plant.<field>`.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.integration_rate_hz.is_finite() && self.integration_rate_hz >= 200.0) {
            return Err(SimError::bad(
                "plant.integration_rate_hz",
                format!("must be >= 200 Hz, got {}", self.integration_rate_hz),
            ));
        }
        check_positive("plant.gravity_mps2", self.gravity_mps2)?;
        check_positive("plant.body_radius_m", self.body_radius_m)?;
        check_non_negative("plant.landing_gear_m", self.landing_gear_m)?;
        if !(self.hover_throttle > 0.0 && self.hover_throttle < 1.0) {
            return Err(SimError::bad(
                "plant.hover_throttle",
                format!("must be in (0, 1), got {}", self.hover_throttle),
            ));
        }
        check_positive("plant.thrust_mismatch", self.thrust_mismatch)?;
        check_positive("plant.thrust_time_constant_s", self.thrust_time_constant_s)?;
        for k in 0..3 {
            check_non_negative(
                &format!("plant.drag_linear_per_s[{k}]"),
                self.drag_linear_per_s[k],
            )?;
            check_non_negative(
                &format!("plant.drag_quadratic_per_m[{k}]"),
                self.drag_quadratic_per_m[k],
            )?;
        }
        let a = &self.attitude;
        check_positive("plant.attitude.roll_time_constant_s", a.roll_time_constant_s)?;
        check_positive("plant.attitude.pitch_time_constant_s", a.pitch_time_constant_s)?;
        check_positive(
            "plant.attitude.natural_frequency_radps",
            a.natural_frequency_radps,
        )?;
        check_positive("plant.attitude.damping_ratio", a.damping_ratio)?;
        check_positive("plant.attitude.roll_gain", a.roll_gain)?;
        check_positive("plant.attitude.pitch_gain", a.pitch_gain)?;
        if !(a.max_tilt_deg > 0.0 && a.max_tilt_deg < 80.0) {
            return Err(SimError::bad(
                "plant.attitude.max_tilt_deg",
                format!("must be in (0, 80), got {}", a.max_tilt_deg),
            ));
        }
        check_positive("plant.attitude.max_tilt_rate_dps", a.max_tilt_rate_dps)?;
        check_positive(
            "plant.attitude.yaw_rate_time_constant_s",
            a.yaw_rate_time_constant_s,
        )?;
        check_positive("plant.attitude.max_yaw_rate_dps", a.max_yaw_rate_dps)?;
        for k in 0..3 {
            check_finite(
                &format!("plant.wind.mean_world_mps[{k}]"),
                self.wind.mean_world_mps[k],
            )?;
        }
        check_non_negative("plant.wind.gust_std_mps", self.wind.gust_std_mps)?;
        check_positive("plant.wind.gust_time_constant_s", self.wind.gust_time_constant_s)?;
        Ok(())
    }

    /// The flight controller's map from mass-normalized thrust `T` [m/s^2] to throttle in
    /// [0, 1]: `hover_throttle * T / g`, clamped.
    pub fn throttle_from_thrust(&self, thrust_mps2: f64) -> f64 {
        (self.hover_throttle * thrust_mps2 / self.gravity_mps2).clamp(0.0, 1.0)
    }

    /// The nominal inverse map, throttle -> `T` [m/s^2] (what the controller believes).
    pub fn thrust_from_throttle(&self, throttle: f64) -> f64 {
        throttle * self.gravity_mps2 / self.hover_throttle
    }

    /// The thrust the motors really give at `throttle`, m/s^2 (includes the mismatch).
    pub fn actual_thrust_mps2(&self, throttle: f64) -> f64 {
        self.thrust_mismatch * self.thrust_from_throttle(throttle)
    }
}

/// The plant's state. Euler angles are ZYX (`R_world_body = Rz(yaw) Ry(pitch) Rx(roll)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// Body-centre position, world frame (z up), m.
    pub position_world_m: [f64; 3],
    /// Velocity, world frame, m/s.
    pub velocity_world_mps: [f64; 3],
    /// Roll, rad.
    pub roll_rad: f64,
    /// Pitch, rad.
    pub pitch_rad: f64,
    /// Yaw, rad (not wrapped: it counts turns).
    pub yaw_rad: f64,
    /// Roll angle rate, rad/s.
    pub roll_rate_radps: f64,
    /// Pitch angle rate, rad/s.
    pub pitch_rate_radps: f64,
    /// Yaw angle rate, rad/s.
    pub yaw_rate_radps: f64,
    /// Throttle, 0..1.
    pub throttle: f64,
}

impl PlantState {
    /// The rotation matrix `R_world_body` (rows: world axes; columns: body axes in world).
    pub fn r_world_body(&self) -> [[f64; 3]; 3] {
        rotation_zyx(self.roll_rad, self.pitch_rad, self.yaw_rad)
    }

    /// The attitude as a unit quaternion `q_world_body = [w, x, y, z]`.
    pub fn q_world_body(&self) -> [f64; 4] {
        let (sr, cr) = (0.5 * self.roll_rad).sin_cos();
        let (sp, cp) = (0.5 * self.pitch_rad).sin_cos();
        let (sy, cy) = (0.5 * self.yaw_rad).sin_cos();
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    }

    /// Velocity in the body frame, m/s.
    pub fn v_body_mps(&self) -> [f64; 3] {
        mat_t_vec(&self.r_world_body(), self.velocity_world_mps)
    }

    /// Angular velocity in the body frame `[p, q, r]`, rad/s (what a gyro measures).
    pub fn angular_velocity_body_radps(&self) -> [f64; 3] {
        euler_rates_to_body(
            self.roll_rad,
            self.pitch_rad,
            [self.roll_rate_radps, self.pitch_rate_radps, self.yaw_rate_radps],
        )
    }
}

/// The simulated vehicle. Allocates nothing after [`Plant::new`].
#[derive(Debug, Clone)]
pub struct Plant {
    settings: PlantSettings,
    state: PlantState,
    time_s: f64,
    command: AttitudeCommand,
    rejected_commands: u64,
    gust_world_mps: [f64; 3],
    wind_rng: SimRng,
    ground_height_m: Option<f64>,
    on_ground: bool,
}

/// RK4 state: p(3) v(3) roll pitch yaw, roll' pitch' yaw', throttle.
type Vector13 = [f64; 13];

impl Plant {
    /// Longest `dt_s` one [`Plant::step`] accepts, s.
    pub const MAX_STEP_S: f64 = 10.0;

    /// A plant at rest at `start` (level, throttle at hover), with `seed` for the gusts.
    pub fn new(settings: PlantSettings, start: &StartPose, seed: u64) -> Result<Self, SimError> {
        settings.validate()?;
        for (k, v) in start.position_world_m.iter().enumerate() {
            check_finite(&format!("start.position_world_m[{k}]"), *v)?;
        }
        check_finite("start.yaw_rad", start.yaw_rad)?;
        let state = PlantState {
            position_world_m: start.position_world_m,
            velocity_world_mps: [0.0; 3],
            roll_rad: 0.0,
            pitch_rad: 0.0,
            yaw_rad: start.yaw_rad,
            roll_rate_radps: 0.0,
            pitch_rate_radps: 0.0,
            yaw_rate_radps: 0.0,
            throttle: settings.hover_throttle,
        };
        let command = AttitudeCommand::hover(settings.gravity_mps2);
        Ok(Plant {
            settings,
            state,
            time_s: 0.0,
            command,
            rejected_commands: 0,
            gust_world_mps: [0.0; 3],
            wind_rng: SimRng::new(seed, 0x5749_4e44), // "WIND"
            ground_height_m: None,
            on_ground: false,
        })
    }

    /// The settings it was built with.
    pub fn settings(&self) -> &PlantSettings {
        &self.settings
    }

    /// The current state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// Replaces the state (e.g. to start a scenario moving).
    pub fn set_state(&mut self, state: PlantState) {
        self.state = state;
    }

    /// Simulated time since start, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The command in force.
    pub fn command(&self) -> &AttitudeCommand {
        &self.command
    }

    /// How many commands were refused (a non-finite field) and replaced by the previous one.
    pub fn rejected_commands(&self) -> u64 {
        self.rejected_commands
    }

    /// The current wind (mean plus gust), world frame, m/s.
    pub fn wind_world_mps(&self) -> [f64; 3] {
        let m = self.settings.wind.mean_world_mps;
        [
            m[0] + self.gust_world_mps[0],
            m[1] + self.gust_world_mps[1],
            m[2] + self.gust_world_mps[2],
        ]
    }

    /// Sets the floor height under the vehicle (world z, m) for ground contact, or `None` for
    /// free flight. The body centre does not go below `floor + body_radius_m +
    /// landing_gear_m`.
    pub fn set_ground_height(&mut self, ground_height_m: Option<f64>) {
        self.ground_height_m = ground_height_m.filter(|h| h.is_finite());
    }

    /// Whether the vehicle rests on the ground (see [`Plant::set_ground_height`]).
    pub fn on_ground(&self) -> bool {
        self.on_ground
    }

    /// Sets the command and integrates `dt_s` seconds (split into sub-steps of at most
    /// `1 / integration_rate_hz`). A command with a non-finite field is refused: the previous
    /// one stays in force (counted in [`Plant::rejected_commands`]). A `dt_s` that is not
    /// finite and positive, or longer than [`Plant::MAX_STEP_S`], does nothing.
    pub fn step(&mut self, command: &AttitudeCommand, dt_s: f64) {
        if command.is_finite() {
            self.command = *command;
        } else {
            self.rejected_commands += 1;
        }
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= Self::MAX_STEP_S) {
            return;
        }
        let h_max = 1.0 / self.settings.integration_rate_hz;
        let n = (dt_s / h_max).ceil().max(1.0) as usize;
        let h = dt_s / n as f64;
        for _ in 0..n {
            self.update_gusts(h);
            self.substep(h);
            self.time_s += h;
        }
    }

    /// Whether the body sphere touches the world's mesh.
    pub fn collides(&self, world: &World) -> bool {
        world.intersects_ball(self.state.position_world_m, self.settings.body_radius_m)
    }

    /// Acceleration (world frame, m/s^2) in the current state: zero while resting on the
    /// ground.
    pub fn acceleration_world_mps2(&self) -> [f64; 3] {
        if self.on_ground {
            return [0.0; 3];
        }
        let d = self.derivative(&self.pack(), &self.targets());
        [d[3], d[4], d[5]]
    }

    /// Specific force in the body frame, m/s^2 (what an accelerometer measures: `+g` on z at
    /// hover): `R^T (a - g_world)`.
    pub fn specific_force_body_mps2(&self) -> [f64; 3] {
        let a = self.acceleration_world_mps2();
        let g = self.settings.gravity_mps2;
        mat_t_vec(&self.state.r_world_body(), [a[0], a[1], a[2] + g])
    }

    fn update_gusts(&mut self, h: f64) {
        let w = &self.settings.wind;
        if w.gust_std_mps <= 0.0 {
            return;
        }
        let decay = (-h / w.gust_time_constant_s).exp();
        let drive = w.gust_std_mps * (1.0 - decay * decay).sqrt();
        for g in &mut self.gust_world_mps {
            *g = *g * decay + drive * self.wind_rng.standard_normal();
        }
    }

    /// Clamped targets: roll, pitch, yaw rate, throttle.
    fn targets(&self) -> [f64; 4] {
        let a = &self.settings.attitude;
        let tilt = a.max_tilt_deg.to_radians();
        let yaw_rate = a.max_yaw_rate_dps.to_radians();
        [
            self.command.roll_rad.clamp(-tilt, tilt),
            self.command.pitch_rad.clamp(-tilt, tilt),
            self.command.yaw_rate_radps.clamp(-yaw_rate, yaw_rate),
            self.settings.throttle_from_thrust(self.command.thrust_mps2),
        ]
    }

    fn pack(&self) -> Vector13 {
        let s = &self.state;
        [
            s.position_world_m[0],
            s.position_world_m[1],
            s.position_world_m[2],
            s.velocity_world_mps[0],
            s.velocity_world_mps[1],
            s.velocity_world_mps[2],
            s.roll_rad,
            s.pitch_rad,
            s.yaw_rad,
            s.roll_rate_radps,
            s.pitch_rate_radps,
            s.yaw_rate_radps,
            s.throttle,
        ]
    }

    fn unpack(&mut self, x: &Vector13) {
        let s = &mut self.state;
        s.position_world_m = [x[0], x[1], x[2]];
        s.velocity_world_mps = [x[3], x[4], x[5]];
        s.roll_rad = x[6];
        s.pitch_rad = x[7];
        s.yaw_rad = x[8];
        s.roll_rate_radps = x[9];
        s.pitch_rate_radps = x[10];
        s.yaw_rate_radps = x[11];
        s.throttle = x[12];
    }

    /// Roll/pitch angle rates (first order: the lag's rate; second order: the rate state),
    /// rate-limited.
    fn tilt_rates(&self, x: &Vector13, targets: &[f64; 4]) -> [f64; 2] {
        let a = &self.settings.attitude;
        let limit = a.max_tilt_rate_dps.to_radians();
        match a.response {
            AttitudeResponse::FirstOrder => [
                ((a.roll_gain * targets[0] - x[6]) / a.roll_time_constant_s).clamp(-limit, limit),
                ((a.pitch_gain * targets[1] - x[7]) / a.pitch_time_constant_s).clamp(-limit, limit),
            ],
            AttitudeResponse::SecondOrder => [x[9].clamp(-limit, limit), x[10].clamp(-limit, limit)],
        }
    }

    fn derivative(&self, x: &Vector13, targets: &[f64; 4]) -> Vector13 {
        let s = &self.settings;
        let a = &s.attitude;
        let r = rotation_zyx(x[6], x[7], x[8]);
        let thrust = s.actual_thrust_mps2(x[12]);
        let wind = self.wind_world_mps();
        let v_air_body = mat_t_vec(&r, [x[3] - wind[0], x[4] - wind[1], x[5] - wind[2]]);
        let mut f_body = [0.0, 0.0, thrust];
        for k in 0..3 {
            let v = v_air_body[k];
            f_body[k] -= s.drag_linear_per_s[k] * v + s.drag_quadratic_per_m[k] * v.abs() * v;
        }
        let f_world = mat_vec(&r, f_body);
        let tilt_rates = self.tilt_rates(x, targets);
        let (roll_acc, pitch_acc) = match a.response {
            AttitudeResponse::FirstOrder => (0.0, 0.0),
            AttitudeResponse::SecondOrder => {
                let (wn, zeta) = (a.natural_frequency_radps, a.damping_ratio);
                (
                    wn * wn * (a.roll_gain * targets[0] - x[6]) - 2.0 * zeta * wn * x[9],
                    wn * wn * (a.pitch_gain * targets[1] - x[7]) - 2.0 * zeta * wn * x[10],
                )
            }
        };
        [
            x[3],
            x[4],
            x[5],
            f_world[0],
            f_world[1],
            f_world[2] - s.gravity_mps2,
            tilt_rates[0],
            tilt_rates[1],
            x[11],
            roll_acc,
            pitch_acc,
            (targets[2] - x[11]) / a.yaw_rate_time_constant_s,
            (targets[3] - x[12]) / s.thrust_time_constant_s,
        ]
    }

    fn substep(&mut self, h: f64) {
        let targets = self.targets();
        let x = self.pack();
        let mut next = match self.settings.integrator {
            Integrator::Rk4 => {
                let k1 = self.derivative(&x, &targets);
                let k2 = self.derivative(&axpy(&x, 0.5 * h, &k1), &targets);
                let k3 = self.derivative(&axpy(&x, 0.5 * h, &k2), &targets);
                let k4 = self.derivative(&axpy(&x, h, &k3), &targets);
                let mut n = x;
                for i in 0..13 {
                    n[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
                n
            }
            Integrator::SemiImplicitEuler => {
                let d = self.derivative(&x, &targets);
                let mut n = x;
                for i in 3..13 {
                    n[i] += h * d[i];
                }
                for i in 0..3 {
                    n[i] += h * n[i + 3];
                }
                n
            }
        };
        // Limits: the tilt rate and the tilt itself; the first-order rate is reported as-is.
        let a = &self.settings.attitude;
        let tilt = a.max_tilt_deg.to_radians();
        let rate_limit = a.max_tilt_rate_dps.to_radians();
        if a.response == AttitudeResponse::FirstOrder {
            let rates = self.tilt_rates(&next, &targets);
            next[9] = rates[0];
            next[10] = rates[1];
        }
        for (angle, rate) in [(6, 9), (7, 10)] {
            next[rate] = next[rate].clamp(-rate_limit, rate_limit);
            if next[angle].abs() > tilt {
                next[angle] = next[angle].clamp(-tilt, tilt);
                next[rate] = 0.0;
            }
        }
        next[12] = next[12].clamp(0.0, 1.0);
        self.on_ground = false;
        if let Some(floor) = self.ground_height_m {
            let lowest = floor + self.settings.body_radius_m + self.settings.landing_gear_m;
            if next[2] <= lowest {
                next[2] = lowest;
                if next[5] <= 0.0 {
                    // Resting: no sliding, no sinking.
                    next[3] = 0.0;
                    next[4] = 0.0;
                    next[5] = 0.0;
                    self.on_ground = true;
                }
            }
        }
        self.unpack(&next);
    }
}

fn axpy(x: &Vector13, h: f64, d: &Vector13) -> Vector13 {
    let mut y = *x;
    for i in 0..13 {
        y[i] += h * d[i];
    }
    y
}

/// `R_world_body = Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rotation_zyx(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> [[f64; 3]; 3] {
    let (sr, cr) = roll_rad.sin_cos();
    let (sp, cp) = pitch_rad.sin_cos();
    let (sy, cy) = yaw_rad.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// Body angular velocity `[p, q, r]` from ZYX Euler angle rates.
fn euler_rates_to_body(roll: f64, pitch: f64, rates: [f64; 3]) -> [f64; 3] {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    [
        rates[0] - rates[2] * sp,
        rates[1] * cr + rates[2] * cp * sr,
        -rates[1] * sr + rates[2] * cp * cr,
    ]
}

/// `R v`.
pub(crate) fn mat_vec(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
        r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
        r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
    ]
}

/// `R^T v`.
pub(crate) fn mat_t_vec(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_matches_rotation_matrix() {
        let s = PlantState {
            position_world_m: [0.0; 3],
            velocity_world_mps: [0.0; 3],
            roll_rad: 0.3,
            pitch_rad: -0.2,
            yaw_rad: 1.1,
            roll_rate_radps: 0.0,
            pitch_rate_radps: 0.0,
            yaw_rate_radps: 0.0,
            throttle: 0.5,
        };
        let [w, x, y, z] = s.q_world_body();
        let q = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        let r = s.r_world_body();
        for i in 0..3 {
            for j in 0..3 {
                assert!((q[i][j] - r[i][j]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn throttle_map_round_trips_and_clamps() {
        let s = PlantSettings::default();
        assert_eq!(s.throttle_from_thrust(9.8), 0.5);
        assert!((s.thrust_from_throttle(s.throttle_from_thrust(7.0)) - 7.0).abs() < 1e-12);
        assert_eq!(s.throttle_from_thrust(100.0), 1.0);
        assert_eq!(s.throttle_from_thrust(-1.0), 0.0);
    }

    #[test]
    fn bad_settings_name_the_field() {
        let s = PlantSettings {
            integration_rate_hz: 100.0,
            ..PlantSettings::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("plant.integration_rate_hz"));
        let mut s = PlantSettings::default();
        s.attitude.max_tilt_deg = 0.0;
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("plant.attitude.max_tilt_deg"));
    }
}
