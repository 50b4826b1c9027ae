//! The IMU: gyro (body angular velocity) and accelerometer (specific force, body frame) with
//! white noise and random-walk biases.

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_non_negative, check_probability};

use super::timing::{check_latency, check_rate, DelayLine, Schedule};
use crate::error::SimError;
use crate::plant::Plant;
use crate::rng::SimRng;

/// IMU settings (`[sensors.imu]`). Noise is per sample (standard deviation at `rate_hz`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuSettings {
    /// Samples per second, Hz. Default 200.
    pub rate_hz: f64,
    /// Delay from measurement to delivery, s. Default 0.
    pub latency_s: f64,
    /// Gyro white noise per sample, rad/s. Default 0.003.
    pub gyro_noise_std_rps: f64,
    /// Accelerometer white noise per sample, m/s^2. Default 0.03.
    pub accel_noise_std_mps2: f64,
    /// Standard deviation of the gyro's initial bias per axis, rad/s. Default 0.005.
    pub gyro_bias_initial_std_rps: f64,
    /// Standard deviation of the accelerometer's initial bias per axis, m/s^2. Default 0.05.
    pub accel_bias_initial_std_mps2: f64,
    /// Gyro bias random walk, rad/s per sqrt(s). Default 1e-4.
    pub gyro_bias_walk_rps_per_sqrt_s: f64,
    /// Accelerometer bias random walk, m/s^2 per sqrt(s). Default 1e-3.
    pub accel_bias_walk_mps2_per_sqrt_s: f64,
    /// Probability that a sample is lost. Default 0.
    pub dropout_probability: f64,
}

impl Default for ImuSettings {
    fn default() -> Self {
        ImuSettings {
            rate_hz: 200.0,
            latency_s: 0.0,
            gyro_noise_std_rps: 0.003,
            accel_noise_std_mps2: 0.03,
            gyro_bias_initial_std_rps: 0.005,
            accel_bias_initial_std_mps2: 0.05,
            gyro_bias_walk_rps_per_sqrt_s: 1e-4,
            accel_bias_walk_mps2_per_sqrt_s: 1e-3,
            dropout_probability: 0.0,
        }
    }
}

impl ImuSettings {
    /// No noise, no bias, no dropouts, no latency.
    pub fn ideal() -> Self {
        ImuSettings {
            latency_s: 0.0,
            gyro_noise_std_rps: 0.0,
            accel_noise_std_mps2: 0.0,
            gyro_bias_initial_std_rps: 0.0,
            accel_bias_initial_std_mps2: 0.0,
            gyro_bias_walk_rps_per_sqrt_s: 0.0,
            accel_bias_walk_mps2_per_sqrt_s: 0.0,
            dropout_probability: 0.0,
            ..ImuSettings::default()
        }
    }

    /// Checks every field; errors name it as `sensors.imu.<field>`.
    pub fn validate(&self) -> Result<(), SimError> {
        check_rate("sensors.imu.rate_hz", self.rate_hz)?;
        check_latency("sensors.imu.latency_s", self.latency_s)?;
        check_non_negative("sensors.imu.gyro_noise_std_rps", self.gyro_noise_std_rps)?;
        check_non_negative("sensors.imu.accel_noise_std_mps2", self.accel_noise_std_mps2)?;
        check_non_negative(
            "sensors.imu.gyro_bias_initial_std_rps",
            self.gyro_bias_initial_std_rps,
        )?;
        check_non_negative(
            "sensors.imu.accel_bias_initial_std_mps2",
            self.accel_bias_initial_std_mps2,
        )?;
        check_non_negative(
            "sensors.imu.gyro_bias_walk_rps_per_sqrt_s",
            self.gyro_bias_walk_rps_per_sqrt_s,
        )?;
        check_non_negative(
            "sensors.imu.accel_bias_walk_mps2_per_sqrt_s",
            self.accel_bias_walk_mps2_per_sqrt_s,
        )?;
        check_probability("sensors.imu.dropout_probability", self.dropout_probability)?;
        Ok(())
    }
}

/// One IMU sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuSample {
    /// Simulated time of the measurement, s.
    pub stamp_s: f64,
    /// Gyro: body angular velocity `[p, q, r]` with noise and bias, rad/s.
    pub angular_velocity_body_rps: [f64; 3],
    /// Accelerometer: specific force in the body frame (`+g` on z at hover), m/s^2.
    pub specific_force_body_mps2: [f64; 3],
}

/// The IMU.
#[derive(Debug, Clone)]
pub struct Imu {
    settings: ImuSettings,
    schedule: Schedule,
    pending: DelayLine<ImuSample>,
    rng: SimRng,
    gyro_bias_rps: [f64; 3],
    accel_bias_mps2: [f64; 3],
    last_sample_s: Option<f64>,
}

impl Imu {
    /// An IMU drawing its noise and biases from `seed` (stream `stream`).
    pub fn new(settings: ImuSettings, seed: u64, stream: u64) -> Result<Self, SimError> {
        settings.validate()?;
        let mut rng = SimRng::new(seed, stream);
        let gyro_bias_rps = [0; 3].map(|_| rng.normal(settings.gyro_bias_initial_std_rps));
        let accel_bias_mps2 = [0; 3].map(|_| rng.normal(settings.accel_bias_initial_std_mps2));
        Ok(Imu {
            schedule: Schedule::new(settings.rate_hz),
            pending: DelayLine::new(settings.latency_s, settings.rate_hz, ImuSample::default()),
            rng,
            gyro_bias_rps,
            accel_bias_mps2,
            last_sample_s: None,
            settings,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &ImuSettings {
        &self.settings
    }

    /// The true gyro bias now, rad/s (for tests and metrics).
    pub fn gyro_bias_rps(&self) -> [f64; 3] {
        self.gyro_bias_rps
    }

    /// The true accelerometer bias now, m/s^2.
    pub fn accel_bias_mps2(&self) -> [f64; 3] {
        self.accel_bias_mps2
    }

    /// Measures if a sample is due at `time_s`.
    pub fn update(&mut self, time_s: f64, plant: &Plant) {
        if !self.schedule.take_due(time_s) {
            return;
        }
        let s = &self.settings;
        let dt = self.last_sample_s.map_or(0.0, |t| (time_s - t).max(0.0));
        self.last_sample_s = Some(time_s);
        let (gw, aw) = (
            s.gyro_bias_walk_rps_per_sqrt_s * dt.sqrt(),
            s.accel_bias_walk_mps2_per_sqrt_s * dt.sqrt(),
        );
        for k in 0..3 {
            self.gyro_bias_rps[k] += self.rng.normal(gw);
            self.accel_bias_mps2[k] += self.rng.normal(aw);
        }
        let omega = plant.state().angular_velocity_body_rps();
        let force = plant.specific_force_body_mps2();
        let mut sample = ImuSample {
            stamp_s: time_s,
            ..ImuSample::default()
        };
        for k in 0..3 {
            sample.angular_velocity_body_rps[k] =
                omega[k] + self.gyro_bias_rps[k] + self.rng.normal(s.gyro_noise_std_rps);
            sample.specific_force_body_mps2[k] =
                force[k] + self.accel_bias_mps2[k] + self.rng.normal(s.accel_noise_std_mps2);
        }
        if self.rng.chance(s.dropout_probability) {
            return;
        }
        *self.pending.push_slot(time_s) = sample;
    }

    /// The oldest sample whose latency has passed at `time_s`, if any (call until `None`).
    pub fn poll(&mut self, time_s: f64) -> Option<ImuSample> {
        self.pending.poll(time_s).map(|(_, s)| *s)
    }
}
