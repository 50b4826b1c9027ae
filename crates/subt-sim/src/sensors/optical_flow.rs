//! The optical-flow sensor: horizontal velocity in the body frame, with noise growing with the
//! height above the floor (measured along body -z).
//!
//! Faults (off by default, counted in [`FlowFaultCounts`]): random dropouts, and **dark floor**:
//! discs of the world's x-y plane, declared or drawn along the path (`patches.rs`), where the
//! floor has no texture and no sample comes out (the noise stream is drawn as without them).

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_non_negative, check_positive, check_probability};

use super::patches::{check_patch_count, check_patches, FloorPatch, Patches};
use super::timing::{check_latency, check_rate, DelayLine, Schedule};
use crate::error::SimError;
use crate::plant::{mat_vec, Plant};
use crate::rng::SimRng;
use crate::world::World;

/// Optical-flow settings (`[sensors.flow]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OpticalFlowSettings {
    /// Samples per second, Hz. Default 20.
    pub rate_hz: f64,
    /// Delay from measurement to delivery, s. Default 0.
    pub latency_s: f64,
    /// Velocity noise at zero height, m/s (standard deviation per axis). Default 0.02.
    pub noise_std_mps: f64,
    /// Growth of the noise with the height above the floor, (m/s) per m. Default 0.03.
    pub noise_std_per_height_mps_per_m: f64,
    /// Lowest height the sensor works at, m (closer: no sample). Default 0.05.
    pub min_height_m: f64,
    /// Highest height the sensor works at, m (farther, or no floor: no sample). Default 8.
    pub max_height_m: f64,
    /// Probability that a sample is lost. Default 0.
    pub dropout_probability: f64,
    /// Dark floor fixed to the world: no sample while the floor point under the sensor lies
    /// in one of these discs: `dark_floor = [{ center_m = [x, y], radius_m = 2.0 }]`.
    /// Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub dark_floor: Vec<FloorPatch>,
    /// Random dark floor discs, drawn once per run centred on the path. Default 0.
    pub dark_floor_patch_count: usize,
    /// Radius of each random dark floor disc, m. Default 1.5.
    pub dark_floor_patch_radius_m: f64,
}

/// What the flow sensor's faults did in a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct FlowFaultCounts {
    /// Samples lost to `dropout_probability`.
    pub dropouts: u64,
    /// Samples lost over dark floor.
    pub dark_floor_samples: u64,
}

impl FlowFaultCounts {
    /// Every event counted.
    pub fn total(&self) -> u64 {
        self.dropouts + self.dark_floor_samples
    }
}

impl Default for OpticalFlowSettings {
    fn default() -> Self {
        OpticalFlowSettings {
            rate_hz: 20.0,
            latency_s: 0.0,
            noise_std_mps: 0.02,
            noise_std_per_height_mps_per_m: 0.03,
            min_height_m: 0.05,
            max_height_m: 8.0,
            dropout_probability: 0.0,
            dark_floor: Vec::new(),
            dark_floor_patch_count: 0,
            dark_floor_patch_radius_m: 1.5,
        }
    }
}

impl OpticalFlowSettings {
    /// No noise, no dropouts, no latency.
    pub fn ideal() -> Self {
        OpticalFlowSettings {
            latency_s: 0.0,
            noise_std_mps: 0.0,
            noise_std_per_height_mps_per_m: 0.0,
            dropout_probability: 0.0,
            ..OpticalFlowSettings::default()
        }
    }

    /// Checks every field; errors name it as `sensors.flow.<field>`.
    pub fn validate(&self) -> Result<(), SimError> {
        check_rate("sensors.flow.rate_hz", self.rate_hz)?;
        check_latency("sensors.flow.latency_s", self.latency_s)?;
        check_non_negative("sensors.flow.noise_std_mps", self.noise_std_mps)?;
        check_non_negative(
            "sensors.flow.noise_std_per_height_mps_per_m",
            self.noise_std_per_height_mps_per_m,
        )?;
        check_non_negative("sensors.flow.min_height_m", self.min_height_m)?;
        check_positive("sensors.flow.max_height_m", self.max_height_m)?;
        if self.min_height_m >= self.max_height_m {
            return Err(SimError::bad(
                "sensors.flow.max_height_m",
                format!("must exceed min_height_m = {}", self.min_height_m),
            ));
        }
        check_probability("sensors.flow.dropout_probability", self.dropout_probability)?;
        check_patches(
            "sensors.flow.dark_floor",
            self.dark_floor.iter().map(|p| (p.center_m, p.radius_m)),
        )?;
        check_patch_count("sensors.flow.dark_floor_patch_count", self.dark_floor_patch_count)?;
        check_positive(
            "sensors.flow.dark_floor_patch_radius_m",
            self.dark_floor_patch_radius_m,
        )?;
        Ok(())
    }

    /// The noise standard deviation at `height_m`, m/s.
    pub fn noise_std_at_mps(&self, height_m: f64) -> f64 {
        self.noise_std_mps + self.noise_std_per_height_mps_per_m * height_m
    }
}

/// One optical-flow sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlowSample {
    /// Simulated time of the measurement, s.
    pub stamp_s: f64,
    /// Velocity `[vx, vy]` in the body frame (x forward, y left, tilted with the body), m/s.
    pub v_body_mps: [f64; 2],
    /// The noise standard deviation of this sample (what the sensor's quality reports), m/s.
    pub std_mps: f64,
}

/// The optical-flow sensor.
#[derive(Debug, Clone)]
pub struct OpticalFlow {
    settings: OpticalFlowSettings,
    schedule: Schedule,
    pending: DelayLine<FlowSample>,
    rng: SimRng,
    dark: Patches<2>,
    counts: FlowFaultCounts,
}

impl OpticalFlow {
    /// A flow sensor drawing its noise from `seed` (stream `stream`).
    pub fn new(settings: OpticalFlowSettings, seed: u64, stream: u64) -> Result<Self, SimError> {
        settings.validate()?;
        Ok(OpticalFlow {
            schedule: Schedule::new(settings.rate_hz),
            pending: DelayLine::new(settings.latency_s, settings.rate_hz, FlowSample::default()),
            rng: SimRng::new(seed, stream),
            dark: Patches::new(
                settings.dark_floor.iter().map(|p| (p.center_m, p.radius_m)),
                settings.dark_floor_patch_count,
                settings.dark_floor_patch_radius_m,
                seed,
                stream,
            ),
            counts: FlowFaultCounts::default(),
            settings,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &OpticalFlowSettings {
        &self.settings
    }

    /// What the faults did so far.
    pub fn fault_counts(&self) -> FlowFaultCounts {
        self.counts
    }

    /// The dark floor discs as `(centre, radius)`, m (the random ones once the sensor has
    /// measured).
    pub fn dark_floor(&self) -> impl Iterator<Item = ([f64; 2], f64)> + '_ {
        self.dark.list()
    }

    /// Measures if a sample is due at `time_s` (none if the floor is out of the sensor's
    /// height range, or on a dropout).
    pub fn update(&mut self, time_s: f64, plant: &Plant, world: &World) {
        if !self.schedule.take_due(time_s) {
            return;
        }
        let s = &self.settings;
        let state = plant.state();
        let down_world = mat_vec(&state.r_world_body(), [0.0, 0.0, -1.0]);
        let Some(height) = world.cast_ray(state.position_world_m, down_world, s.max_height_m) else {
            return;
        };
        if height < s.min_height_m {
            return;
        }
        let std = s.noise_std_at_mps(height);
        let v = state.v_body_mps();
        let sample = FlowSample {
            stamp_s: time_s,
            v_body_mps: [v[0] + self.rng.normal(std), v[1] + self.rng.normal(std)],
            std_mps: std,
        };
        if self.rng.chance(s.dropout_probability) {
            self.counts.dropouts += 1;
            return;
        }
        if !self.dark.is_empty() {
            self.dark.draw_floor(world);
            let p = state.position_world_m;
            let floor = [0, 1, 2].map(|k| p[k] + height * down_world[k]);
            if self.dark.contains(&floor) {
                self.counts.dark_floor_samples += 1;
                return;
            }
        }
        *self.pending.push_slot(time_s) = sample;
    }

    /// The oldest sample whose latency has passed at `time_s`, if any.
    pub fn poll(&mut self, time_s: f64) -> Option<FlowSample> {
        self.pending.poll(time_s).map(|(_, s)| *s)
    }
}
