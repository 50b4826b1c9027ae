//! Single-beam range finders along the body's +z (up) and -z (down) axes; produce
//! `subt_core::perception::RangeReading`. Faults (off by default, counted in
//! [`RangeFaultCounts`]): dropouts and range spikes (`patches.rs`; the spikes draw from a
//! stream of their own).

use serde::{Deserialize, Serialize};
use subt_core::perception::RangeReading;
use subt_core::validate::{check_finite, check_non_negative, check_positive, check_probability};

use super::patches::{check_spikes, fault_stream, spike_range};
use super::timing::{check_latency, check_rate, DelayLine, Schedule};
use crate::error::SimError;
use crate::plant::{mat_vec, Plant};
use crate::rng::SimRng;
use crate::world::World;

/// Which way the beam points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RangeFinderDirection {
    /// Body +z (to the roof, the `z+` obstacle).
    Up,
    /// Body -z (to the floor, the altitude).
    Down,
}

impl RangeFinderDirection {
    fn body_axis(self) -> [f64; 3] {
        match self {
            RangeFinderDirection::Up => [0.0, 0.0, 1.0],
            RangeFinderDirection::Down => [0.0, 0.0, -1.0],
        }
    }
}

/// Range finder settings (`[sensors.range_up]`, `[sensors.range_down]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RangeFinderSettings {
    /// Readings per second, Hz. Default 50.
    pub rate_hz: f64,
    /// Delay from measurement to delivery, s. Default 0.
    pub latency_s: f64,
    /// Shortest measurable range, m; closer reads `-inf` (REP-117). Default 0.1.
    pub range_min_m: f64,
    /// Longest range, m; no return within it reads `+inf`. Default 12.
    pub range_max_m: f64,
    /// Gaussian range noise, m (standard deviation). Default 0.02.
    pub range_noise_std_m: f64,
    /// Probability that a reading returns nothing (`+inf`). Default 0.
    pub dropout_probability: f64,
    /// Probability that a reading is a wrong range (a spike), short or long. Default 0.
    pub spike_probability: f64,
    /// Share of the spikes that are short (uniform between `range_min_m` and the true range);
    /// the others are long (uniform up to `range_max_m`). Default 0.5.
    pub spike_short_fraction: f64,
    /// Sensor origin in the body frame, m. Default at the body centre.
    pub mount_offset_body_m: [f64; 3],
}

impl Default for RangeFinderSettings {
    fn default() -> Self {
        RangeFinderSettings {
            rate_hz: 50.0,
            latency_s: 0.0,
            range_min_m: 0.1,
            range_max_m: 12.0,
            range_noise_std_m: 0.02,
            dropout_probability: 0.0,
            spike_probability: 0.0,
            spike_short_fraction: 0.5,
            mount_offset_body_m: [0.0; 3],
        }
    }
}

impl RangeFinderSettings {
    /// No noise, no dropouts, no latency.
    pub fn ideal() -> Self {
        RangeFinderSettings {
            range_noise_std_m: 0.0,
            dropout_probability: 0.0,
            spike_probability: 0.0,
            latency_s: 0.0,
            ..RangeFinderSettings::default()
        }
    }

    /// Checks every field; errors name it as `<section>.<field>`.
    pub fn validate(&self, section: &str) -> Result<(), SimError> {
        let f = |name: &str| format!("{section}.{name}");
        check_rate(&f("rate_hz"), self.rate_hz)?;
        check_latency(&f("latency_s"), self.latency_s)?;
        check_non_negative(&f("range_min_m"), self.range_min_m)?;
        check_positive(&f("range_max_m"), self.range_max_m)?;
        if self.range_min_m >= self.range_max_m {
            return Err(SimError::bad(
                f("range_max_m"),
                format!("must exceed range_min_m = {}", self.range_min_m),
            ));
        }
        check_non_negative(&f("range_noise_std_m"), self.range_noise_std_m)?;
        check_probability(&f("dropout_probability"), self.dropout_probability)?;
        check_spikes(section, self.spike_probability, self.spike_short_fraction)?;
        for (k, v) in self.mount_offset_body_m.iter().enumerate() {
            check_finite(&f(&format!("mount_offset_body_m[{k}]")), *v)?;
        }
        Ok(())
    }
}

/// One range reading and the time it was measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeSample {
    /// Simulated time of the measurement, s.
    pub stamp_s: f64,
    /// The reading (ROS `sensor_msgs/Range` shape).
    pub reading: RangeReading,
}

/// What a range finder's faults did in a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct RangeFaultCounts {
    /// Readings lost to `dropout_probability`.
    pub dropouts: u64,
    /// Readings that were spikes.
    pub spikes: u64,
}

impl RangeFaultCounts {
    /// Every event counted.
    pub fn total(&self) -> u64 {
        self.dropouts + self.spikes
    }
}

/// A single-beam range finder.
#[derive(Debug, Clone)]
pub struct RangeFinder {
    settings: RangeFinderSettings,
    direction: RangeFinderDirection,
    schedule: Schedule,
    pending: DelayLine<f64>,
    rng: SimRng,
    fault_rng: SimRng,
    counts: RangeFaultCounts,
}

impl RangeFinder {
    /// A range finder pointing `direction`; `section` names it in errors
    /// (`sensors.range_up`).
    pub fn new(
        settings: RangeFinderSettings,
        direction: RangeFinderDirection,
        section: &str,
        seed: u64,
        stream: u64,
    ) -> Result<Self, SimError> {
        settings.validate(section)?;
        Ok(RangeFinder {
            schedule: Schedule::new(settings.rate_hz),
            pending: DelayLine::new(settings.latency_s, settings.rate_hz, f64::INFINITY),
            rng: SimRng::new(seed, stream),
            fault_rng: SimRng::new(seed, fault_stream(stream)),
            counts: RangeFaultCounts::default(),
            direction,
            settings,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &RangeFinderSettings {
        &self.settings
    }

    /// What the faults did so far.
    pub fn fault_counts(&self) -> RangeFaultCounts {
        self.counts
    }

    /// Measures if a reading is due at `time_s`.
    pub fn update(&mut self, time_s: f64, plant: &Plant, world: &World) {
        if !self.schedule.take_due(time_s) {
            return;
        }
        let range = self.measure(plant, world);
        *self.pending.push_slot(time_s) = range;
    }

    /// The oldest reading whose latency has passed at `time_s`, if any.
    pub fn poll(&mut self, time_s: f64) -> Option<RangeSample> {
        let (stamp_s, range) = self.pending.poll(time_s)?;
        Some(RangeSample {
            stamp_s,
            reading: RangeReading {
                range_m: *range,
                range_min_m: self.settings.range_min_m,
                range_max_m: self.settings.range_max_m,
            },
        })
    }

    /// One noisy reading now (bypassing rate and latency), m, or `inf` / `-inf`.
    pub fn measure(&mut self, plant: &Plant, world: &World) -> f64 {
        let s = &self.settings;
        let state = plant.state();
        let r = state.r_world_body();
        let offset = mat_vec(&r, s.mount_offset_body_m);
        let p = state.position_world_m;
        let origin = [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]];
        let dir = mat_vec(&r, self.direction.body_axis());
        let mut range = match world.cast_ray(origin, dir, s.range_max_m) {
            None => f64::INFINITY,
            Some(t) if t < s.range_min_m => f64::NEG_INFINITY,
            Some(t) => {
                let noisy = (t + self.rng.normal(s.range_noise_std_m)).max(s.range_min_m);
                if noisy >= s.range_max_m {
                    f64::INFINITY
                } else {
                    noisy
                }
            }
        };
        if self.rng.chance(s.dropout_probability) {
            self.counts.dropouts += 1;
            return f64::INFINITY;
        }
        if self.fault_rng.chance(s.spike_probability) {
            self.counts.spikes += 1;
            range = spike_range(
                &mut self.fault_rng,
                range,
                s.range_min_m,
                s.range_max_m,
                s.spike_short_fraction,
            );
        }
        range
    }
}
