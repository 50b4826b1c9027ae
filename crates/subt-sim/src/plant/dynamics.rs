//! The [`Plant`]: attitude loop, thrust, drag, wind gusts and ground contact integrated
//! with RK4 or semi-implicit Euler in sub-steps of at most `1 / integration_rate_hz`.

use subt_core::validate::check_finite;

use super::settings::{AttitudeResponse, Integrator, PlantSettings};
use super::state::{mat_t_vec, mat_vec, rotation_zyx, AttitudeCommand, PlantState};
use crate::error::SimError;
use crate::rng::SimRng;
use crate::world::{StartPose, World};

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
            roll_rate_rps: 0.0,
            pitch_rate_rps: 0.0,
            yaw_rate_rps: 0.0,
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
            self.command.yaw_rate_rps.clamp(-yaw_rate, yaw_rate),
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
            s.roll_rate_rps,
            s.pitch_rate_rps,
            s.yaw_rate_rps,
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
        s.roll_rate_rps = x[9];
        s.pitch_rate_rps = x[10];
        s.yaw_rate_rps = x[11];
        s.throttle = x[12];
    }

    /// Roll/pitch angle rates (first order: the lag's rate; second order: the rate state),
    /// rate-limited.
    fn tilt_rates(&self, x: &Vector13, targets: &[f64; 4]) -> [f64; 2] {
        let a = &self.settings.attitude;
        let limit = a.max_tilt_rate_dps.to_radians();
        match a.response {
            AttitudeResponse::FirstOrder => {
                let f = self.settings.attitude_time_constant_mismatch;
                [
                    ((a.roll_gain * targets[0] - x[6]) / (f * a.roll_time_constant_s)).clamp(-limit, limit),
                    ((a.pitch_gain * targets[1] - x[7]) / (f * a.pitch_time_constant_s)).clamp(-limit, limit),
                ]
            }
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
            let (lin, quad) = (
                s.drag_mismatch * s.drag_linear_per_s[k],
                s.drag_mismatch * s.drag_quadratic_per_m[k],
            );
            f_body[k] -= lin * v + quad * v.abs() * v;
        }
        let f_world = mat_vec(&r, f_body);
        let tilt_rates = self.tilt_rates(x, targets);
        let (roll_acc, pitch_acc) = match a.response {
            AttitudeResponse::FirstOrder => (0.0, 0.0),
            AttitudeResponse::SecondOrder => {
                let (wn, zeta) = (
                    a.natural_frequency_rps / s.attitude_time_constant_mismatch,
                    a.damping_ratio,
                );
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
            (targets[2] - x[11]) / (s.attitude_time_constant_mismatch * a.yaw_rate_time_constant_s),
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
