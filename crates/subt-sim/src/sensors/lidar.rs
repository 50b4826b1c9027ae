//! The 2D lidar: a fan of beams in the body's x-y plane (so it tilts with roll and pitch),
//! ray-cast against the world; produces `subt_core::perception::LaserScan`.
//!
//! Faults (all off by default, counted in [`LidarFaultCounts`]): random dropouts, bursts, outages,
//! wet wall patches fixed to the world and range spikes (`patches.rs`); the wet patches and
//! the spikes draw from streams of their own, so the noise of the other beams stays the same.

use serde::{Deserialize, Serialize};
use subt_core::perception::LaserScan;
use subt_core::validate::{check_finite, check_non_negative, check_positive, check_probability};

use super::patches::{
    check_patch_count, check_patches, check_spikes, fault_stream, spike_range, Patches, WallPatch,
};
use super::timing::{check_latency, check_rate, DelayLine, Schedule};
use crate::error::SimError;
use crate::plant::{mat_vec, Plant};
use crate::rng::SimRng;
use crate::world::World;

/// 2D lidar settings (`[sensors.lidar]`). Defaults: the paper's 360 beams of 1 deg, 15 m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LidarSettings {
    /// Scans per second, Hz. Default 10.
    pub rate_hz: f64,
    /// Delay from measurement to delivery, s. Default 0.
    pub latency_s: f64,
    /// Number of beams. Default 360.
    pub beam_count: usize,
    /// Angle of beam 0, degrees counter-clockwise from body x. Default -180.
    pub angle_min_deg: f64,
    /// Angle between beams, degrees. Default 1.
    pub angle_increment_deg: f64,
    /// Shortest measurable range, m; closer returns read `-inf` (REP-117). Default 0.1.
    pub range_min_m: f64,
    /// Longest range, m; no return within it reads `+inf`. Default 15.
    pub range_max_m: f64,
    /// Gaussian range noise, m (standard deviation). Default 0.02.
    pub range_noise_std_m: f64,
    /// Additional range noise proportional to the range (standard deviation / range).
    /// Default 0.
    pub range_noise_fraction: f64,
    /// Probability that a beam returns nothing (`+inf`), as on wet or black walls. Default 0.
    pub dropout_probability: f64,
    /// Probability per scan of a burst: a contiguous run of beams that all return nothing
    /// (`+inf`), as a wet wall or a dust cloud does. Default 0.
    pub burst_probability: f64,
    /// Angular width of a burst, degrees (placed uniformly at random). Default 20.
    pub burst_width_deg: f64,
    /// Probability that a beam returns a wrong range (a spike), short or long. Default 0.
    pub spike_probability: f64,
    /// Share of the spikes that are short (a phantom obstacle, uniform between `range_min_m`
    /// and the true range); the others are long (uniform up to `range_max_m`). Default 0.5.
    pub spike_short_fraction: f64,
    /// Wet wall patches fixed to the world: a beam whose hit point lies in one returns
    /// nothing (`+inf`): `wet_patches = [{ center_m = [x, y, z], radius_m = 1.0 }]`.
    /// Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wet_patches: Vec<WallPatch>,
    /// Random wet wall patches, drawn once per run on the walls along the path. Default 0.
    pub wet_patch_count: usize,
    /// Radius of each random wet patch, m. Default 1.
    pub wet_patch_radius_m: f64,
    /// Sensor origin in the body frame, m. Default at the body centre.
    pub mount_offset_body_m: [f64; 3],
    /// Times without any scan (a failed or blinded lidar):
    /// `outage = [{ at_s = 20.0, duration_s = 1.0 }]`. Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub outage: Vec<LidarOutage>,
}

/// A time without scans: none is measured in `[at_s, at_s + duration_s)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LidarOutage {
    /// Simulated time the outage starts, s.
    pub at_s: f64,
    /// How long it lasts, s.
    pub duration_s: f64,
}

impl LidarOutage {
    fn covers(&self, time_s: f64) -> bool {
        time_s >= self.at_s && time_s < self.at_s + self.duration_s
    }
}

impl Default for LidarSettings {
    fn default() -> Self {
        LidarSettings {
            rate_hz: 10.0,
            latency_s: 0.0,
            beam_count: 360,
            angle_min_deg: -180.0,
            angle_increment_deg: 1.0,
            range_min_m: 0.1,
            range_max_m: 15.0,
            range_noise_std_m: 0.02,
            range_noise_fraction: 0.0,
            dropout_probability: 0.0,
            burst_probability: 0.0,
            burst_width_deg: 20.0,
            spike_probability: 0.0,
            spike_short_fraction: 0.5,
            wet_patches: Vec::new(),
            wet_patch_count: 0,
            wet_patch_radius_m: 1.0,
            mount_offset_body_m: [0.0; 3],
            outage: Vec::new(),
        }
    }
}

impl LidarSettings {
    /// No noise, no dropouts, no latency (geometry only).
    pub fn ideal() -> Self {
        LidarSettings {
            range_noise_std_m: 0.0,
            range_noise_fraction: 0.0,
            dropout_probability: 0.0,
            burst_probability: 0.0,
            spike_probability: 0.0,
            latency_s: 0.0,
            ..LidarSettings::default()
        }
    }

    /// Checks every field; errors name it as `sensors.lidar.<field>`.
    pub fn validate(&self) -> Result<(), SimError> {
        check_rate("sensors.lidar.rate_hz", self.rate_hz)?;
        check_latency("sensors.lidar.latency_s", self.latency_s)?;
        if self.beam_count == 0 || self.beam_count > 100_000 {
            return Err(SimError::bad(
                "sensors.lidar.beam_count",
                format!("must be in 1..=100000, got {}", self.beam_count),
            ));
        }
        check_finite("sensors.lidar.angle_min_deg", self.angle_min_deg)?;
        check_finite("sensors.lidar.angle_increment_deg", self.angle_increment_deg)?;
        if self.angle_increment_deg == 0.0 {
            return Err(SimError::bad(
                "sensors.lidar.angle_increment_deg",
                "must not be 0",
            ));
        }
        check_non_negative("sensors.lidar.range_min_m", self.range_min_m)?;
        check_positive("sensors.lidar.range_max_m", self.range_max_m)?;
        if self.range_min_m >= self.range_max_m {
            return Err(SimError::bad(
                "sensors.lidar.range_max_m",
                format!("must exceed range_min_m = {}", self.range_min_m),
            ));
        }
        check_non_negative("sensors.lidar.range_noise_std_m", self.range_noise_std_m)?;
        check_non_negative("sensors.lidar.range_noise_fraction", self.range_noise_fraction)?;
        check_probability("sensors.lidar.dropout_probability", self.dropout_probability)?;
        check_probability("sensors.lidar.burst_probability", self.burst_probability)?;
        check_non_negative("sensors.lidar.burst_width_deg", self.burst_width_deg)?;
        check_spikes("sensors.lidar", self.spike_probability, self.spike_short_fraction)?;
        check_patches(
            "sensors.lidar.wet_patches",
            self.wet_patches.iter().map(|p| (p.center_m, p.radius_m)),
        )?;
        check_patch_count("sensors.lidar.wet_patch_count", self.wet_patch_count)?;
        check_positive("sensors.lidar.wet_patch_radius_m", self.wet_patch_radius_m)?;
        for (k, v) in self.mount_offset_body_m.iter().enumerate() {
            check_finite(&format!("sensors.lidar.mount_offset_body_m[{k}]"), *v)?;
        }
        for (k, o) in self.outage.iter().enumerate() {
            check_non_negative(&format!("sensors.lidar.outage[{k}].at_s"), o.at_s)?;
            check_positive(&format!("sensors.lidar.outage[{k}].duration_s"), o.duration_s)?;
        }
        Ok(())
    }
}

/// One scan and the time it was measured.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LidarScanSample {
    /// Simulated time of the measurement, s (delivery is `latency_s` later).
    pub stamp_s: f64,
    /// The scan (ROS `sensor_msgs/LaserScan` shape, body frame).
    pub scan: LaserScan,
}

/// What the lidar's faults did in a run (each beam counted once, under the first fault
/// that blanked it or spiked it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct LidarFaultCounts {
    /// Beams lost to `dropout_probability`.
    pub dropout_beams: u64,
    /// Bursts (`burst_probability`).
    pub bursts: u64,
    /// Scans not measured during an `outage`.
    pub outage_scans: u64,
    /// Beams whose hit point lay in a wet patch.
    pub wet_beams: u64,
    /// Beams that returned a spike.
    pub spike_beams: u64,
}

impl LidarFaultCounts {
    /// Every event counted (beams, bursts and scans).
    pub fn total(&self) -> u64 {
        self.dropout_beams + self.bursts + self.outage_scans + self.wet_beams + self.spike_beams
    }
}

/// The fault state of a lidar: its own generator, the wet patches, the counts.
#[derive(Debug, Clone)]
struct LidarFaults {
    rng: SimRng,
    wet: Patches<3>,
    counts: LidarFaultCounts,
}

/// The 2D lidar. The scan buffers are allocated in [`Lidar2d::new`] and reused.
#[derive(Debug, Clone)]
pub struct Lidar2d {
    settings: LidarSettings,
    schedule: Schedule,
    pending: DelayLine<LidarScanSample>,
    rng: SimRng,
    faults: LidarFaults,
    /// Beam directions in the body frame (cos, sin), precomputed.
    directions_body: Vec<[f64; 2]>,
    delivered: LidarScanSample,
}

impl Lidar2d {
    /// A lidar drawing its noise from `seed` (stream `stream`).
    pub fn new(settings: LidarSettings, seed: u64, stream: u64) -> Result<Self, SimError> {
        settings.validate()?;
        let template = LidarScanSample {
            stamp_s: 0.0,
            scan: LaserScan {
                angle_min_rad: settings.angle_min_deg.to_radians(),
                angle_increment_rad: settings.angle_increment_deg.to_radians(),
                range_min_m: settings.range_min_m,
                range_max_m: settings.range_max_m,
                ranges: vec![f64::INFINITY; settings.beam_count],
            },
        };
        let directions_body = (0..settings.beam_count)
            .map(|i| {
                let a = (settings.angle_min_deg + i as f64 * settings.angle_increment_deg).to_radians();
                [a.cos(), a.sin()]
            })
            .collect();
        Ok(Lidar2d {
            schedule: Schedule::new(settings.rate_hz),
            pending: DelayLine::new(settings.latency_s, settings.rate_hz, template.clone()),
            rng: SimRng::new(seed, stream),
            faults: LidarFaults {
                rng: SimRng::new(seed, fault_stream(stream)),
                wet: Patches::new(
                    settings.wet_patches.iter().map(|p| (p.center_m, p.radius_m)),
                    settings.wet_patch_count,
                    settings.wet_patch_radius_m,
                    seed,
                    stream,
                ),
                counts: LidarFaultCounts::default(),
            },
            directions_body,
            delivered: template,
            settings,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &LidarSettings {
        &self.settings
    }

    /// What the faults did so far.
    pub fn fault_counts(&self) -> LidarFaultCounts {
        self.faults.counts
    }

    /// The wet wall patches as `(centre, radius)`, m (the random ones once the lidar has
    /// measured).
    pub fn wet_patches(&self) -> impl Iterator<Item = ([f64; 3], f64)> + '_ {
        self.faults.wet.list()
    }

    /// Measures if a scan is due at `time_s` (the plant's state is the truth at that time).
    pub fn update(&mut self, time_s: f64, plant: &Plant, world: &World) {
        if !self.schedule.take_due(time_s) {
            return;
        }
        if self.settings.outage.iter().any(|o| o.covers(time_s)) {
            self.faults.counts.outage_scans += 1;
            return;
        }
        let slot = self.pending.push_slot(time_s);
        slot.stamp_s = time_s;
        scan_into(
            &self.settings,
            &self.directions_body,
            &mut self.rng,
            &mut self.faults,
            plant,
            world,
            &mut slot.scan.ranges,
        );
    }

    /// The oldest scan whose latency has passed at `time_s`, if any (call until `None`).
    pub fn poll(&mut self, time_s: f64) -> Option<&LidarScanSample> {
        let (_, sample) = self.pending.poll(time_s)?;
        self.delivered.stamp_s = sample.stamp_s;
        self.delivered.scan.ranges.copy_from_slice(&sample.scan.ranges);
        Some(&self.delivered)
    }

    /// The last scan [`Lidar2d::poll`] returned.
    pub fn last_delivered(&self) -> &LidarScanSample {
        &self.delivered
    }

    /// Scans delivered late were dropped because nobody polled in time.
    pub fn overflows(&self) -> u64 {
        self.pending.overflows()
    }

    /// Measures a scan now, bypassing rate and latency, into `out` (resized only if its length
    /// differs from the beam count).
    pub fn scan_now(&mut self, plant: &Plant, world: &World, out: &mut Vec<f64>) {
        out.resize(self.settings.beam_count, f64::INFINITY);
        scan_into(
            &self.settings,
            &self.directions_body,
            &mut self.rng,
            &mut self.faults,
            plant,
            world,
            out,
        );
    }
}

fn scan_into(
    s: &LidarSettings,
    directions_body: &[[f64; 2]],
    rng: &mut SimRng,
    faults: &mut LidarFaults,
    plant: &Plant,
    world: &World,
    ranges: &mut [f64],
) {
    faults.wet.draw_walls(world);
    let state = plant.state();
    let r = state.r_world_body();
    let offset = mat_vec(&r, s.mount_offset_body_m);
    let p = state.position_world_m;
    let origin = [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]];
    for (range, d) in ranges.iter_mut().zip(directions_body) {
        let dir_world = mat_vec(&r, [d[0], d[1], 0.0]);
        let hit = world.cast_ray(origin, dir_world, s.range_max_m);
        *range = match hit {
            None => f64::INFINITY,
            Some(t) if t < s.range_min_m => f64::NEG_INFINITY,
            Some(t) => {
                let std = s.range_noise_std_m + s.range_noise_fraction * t;
                let noisy = (t + rng.normal(std)).max(s.range_min_m);
                if noisy >= s.range_max_m {
                    f64::INFINITY
                } else {
                    noisy
                }
            }
        };
        if rng.chance(s.dropout_probability) {
            *range = f64::INFINITY;
            faults.counts.dropout_beams += 1;
            continue;
        }
        if let Some(t) = hit.filter(|_| !faults.wet.is_empty()) {
            let p = [0, 1, 2].map(|k| origin[k] + t * dir_world[k]);
            if faults.wet.contains(&p) {
                *range = f64::INFINITY;
                faults.counts.wet_beams += 1;
                continue;
            }
        }
        if faults.rng.chance(s.spike_probability) {
            *range = spike_range(
                &mut faults.rng,
                *range,
                s.range_min_m,
                s.range_max_m,
                s.spike_short_fraction,
            );
            faults.counts.spike_beams += 1;
        }
    }
    if rng.chance(s.burst_probability) {
        faults.counts.bursts += 1;
        let n = ranges.len();
        let width = ((s.burst_width_deg / s.angle_increment_deg.abs()).round() as usize).min(n);
        let first = ((rng.uniform() * n as f64) as usize).min(n - 1);
        for k in 0..width {
            ranges[(first + k) % n] = f64::INFINITY;
        }
    }
}
