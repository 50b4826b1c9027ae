//! The IMU: gyro (body angular velocity) and accelerometer (specific force, body frame) with
//! white noise and random-walk biases.
//!
//! Faults (off by default, counted in [`ImuFaultCounts`]): dropouts; **bias steps** (the
//! gyro and accelerometer biases jump by given amounts at given times and stay, as after a
//! knock or a temperature jump); **gyro spikes** (a rate added to the gyro reading for a while,
//! as the paper's yaw-rate spike from a magnetic disturbance at 42 s). Neither draws a random
//! number: the noise is the same with and without them.

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_finite, check_non_negative, check_positive, check_probability};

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
    /// Bias jumps: `bias_steps = [{ at_s = 30.0, gyro_rps = [0.0, 0.0, 0.02] }]` (either of
    /// `gyro_rps`, `accel_mps2`, default zero), added to the biases from the first sample at
    /// or after `at_s` on. Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub bias_steps: Vec<ImuBiasStep>,
    /// Gyro pulses: `gyro_spikes = [{ at_s = 42.0, duration_s = 0.5, rate_rps = [0.0, 0.0,
    /// 1.0] }]` adds `rate_rps` to every gyro sample stamped in `[at_s, at_s + duration_s)`.
    /// Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub gyro_spikes: Vec<GyroSpike>,
}

/// A jump of the IMU biases at `at_s` (`[sensors.imu] bias_steps`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuBiasStep {
    /// Simulated time of the jump, s.
    pub at_s: f64,
    /// Added to the gyro bias `[p, q, r]`, rad/s. Default zero.
    #[serde(default)]
    pub gyro_rps: [f64; 3],
    /// Added to the accelerometer bias, m/s^2. Default zero.
    #[serde(default)]
    pub accel_mps2: [f64; 3],
}

/// A rate added to the gyro for a while (`[sensors.imu] gyro_spikes`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroSpike {
    /// Start, s.
    pub at_s: f64,
    /// Length, s (> 0).
    pub duration_s: f64,
    /// Added to the gyro reading `[p, q, r]`, rad/s.
    pub rate_rps: [f64; 3],
}

impl GyroSpike {
    fn covers(&self, time_s: f64) -> bool {
        time_s >= self.at_s && time_s < self.at_s + self.duration_s
    }
}

/// What the IMU's faults did in a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct ImuFaultCounts {
    /// Samples lost to `dropout_probability`.
    pub dropouts: u64,
    /// Bias steps applied.
    pub bias_steps: u64,
    /// Samples with a gyro spike added.
    pub gyro_spike_samples: u64,
}

impl ImuFaultCounts {
    /// Every event counted.
    pub fn total(&self) -> u64 {
        self.dropouts + self.bias_steps + self.gyro_spike_samples
    }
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
            bias_steps: Vec::new(),
            gyro_spikes: Vec::new(),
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
        for (k, b) in self.bias_steps.iter().enumerate() {
            let f = |name: &str| format!("sensors.imu.bias_steps[{k}].{name}");
            check_non_negative(&f("at_s"), b.at_s)?;
            for i in 0..3 {
                check_finite(&f(&format!("gyro_rps[{i}]")), b.gyro_rps[i])?;
                check_finite(&f(&format!("accel_mps2[{i}]")), b.accel_mps2[i])?;
            }
        }
        for (k, g) in self.gyro_spikes.iter().enumerate() {
            let f = |name: &str| format!("sensors.imu.gyro_spikes[{k}].{name}");
            check_non_negative(&f("at_s"), g.at_s)?;
            check_positive(&f("duration_s"), g.duration_s)?;
            for i in 0..3 {
                check_finite(&f(&format!("rate_rps[{i}]")), g.rate_rps[i])?;
            }
        }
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
    /// Whether each bias step has been applied.
    steps_applied: Vec<bool>,
    counts: ImuFaultCounts,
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
            steps_applied: vec![false; settings.bias_steps.len()],
            counts: ImuFaultCounts::default(),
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

    /// What the faults did so far.
    pub fn fault_counts(&self) -> ImuFaultCounts {
        self.counts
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
        for (step, applied) in s.bias_steps.iter().zip(&mut self.steps_applied) {
            if !*applied && time_s + 1e-9 >= step.at_s {
                *applied = true;
                self.counts.bias_steps += 1;
                for k in 0..3 {
                    self.gyro_bias_rps[k] += step.gyro_rps[k];
                    self.accel_bias_mps2[k] += step.accel_mps2[k];
                }
            }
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
        let mut spiked = false;
        for spike in s.gyro_spikes.iter().filter(|g| g.covers(time_s)) {
            spiked = true;
            for k in 0..3 {
                sample.angular_velocity_body_rps[k] += spike.rate_rps[k];
            }
        }
        if self.rng.chance(s.dropout_probability) {
            self.counts.dropouts += 1;
            return;
        }
        self.counts.gyro_spike_samples += u64::from(spiked);
        *self.pending.push_slot(time_s) = sample;
    }

    /// The oldest sample whose latency has passed at `time_s`, if any (call until `None`).
    pub fn poll(&mut self, time_s: f64) -> Option<ImuSample> {
        self.pending.poll(time_s).map(|(_, s)| *s)
    }
}
