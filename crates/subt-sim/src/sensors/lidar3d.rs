//! The 3D lidar: rings x columns of beams round the body's z axis (so the whole head tilts
//! with roll and pitch), each sweep cast at once by `world::SweepRaster` (the triangles
//! rasterized into the rings x columns: the answers of `World::cast_ray` along every beam, see
//! `tests/sweep_raster_exact.rs`, at 9-24x less cost: `examples/bench_sweep.rs`); its depths
//! become noisy ranges in place, then a point cloud in the sensor frame, the input of
//! `subt_core::perception::cloud_to_scan`.
//!
//! Defaults are a Velodyne VLP-16 (Puck) at 10 Hz, from its datasheet: 16 channels over a
//! vertical field of view of +15 to -15 deg (2 deg apart), 360 deg horizontal at 0.1 to 0.4 deg
//! (5 to 20 Hz; 0.2 deg at 10 Hz: 1800 columns), range up to 100 m, typical accuracy +-3 cm
//! (taken as 2 sigma: 0.015 m). Set `rings = 32`, `vertical_fov_min_deg = -45`,
//! `vertical_fov_max_deg = 45`, `columns = 1024` for an Ouster OS0-32 (1024 x 10 mode).
//! Off by default (`enabled = false`): the scenarios that do not ask for it build no 3D
//! lidar, draw nothing from its random stream and fly exactly as before.

use serde::{Deserialize, Serialize};
use subt_core::perception::PointCloud;
use subt_core::validate::{check_finite, check_non_negative, check_positive, check_probability};

use super::timing::{check_latency, check_rate, DelayLine, Schedule};
use crate::error::SimError;
use crate::plant::{mat_vec, Plant};
use crate::rng::{Bits64, SimRng, SplitMix64};
use crate::world::{SweepRaster, World};

/// 3D lidar settings (`[sensors.lidar3d]`). Defaults: a VLP-16 at 10 Hz (see the module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Lidar3dSettings {
    /// Build and run the sensor. Default `false`.
    pub enabled: bool,
    /// Sweeps per second, Hz. Default 10.
    pub rate_hz: f64,
    /// Delay from measurement to delivery, s. Default 0.
    pub latency_s: f64,
    /// Rings (channels), spread evenly over the vertical field of view. Default 16.
    pub rings: usize,
    /// Elevation of the lowest ring, degrees (up positive). Default -15.
    pub vertical_fov_min_deg: f64,
    /// Elevation of the highest ring, degrees. Default 15.
    pub vertical_fov_max_deg: f64,
    /// Columns (azimuth steps) per sweep, 360 deg. Default 1800 (0.2 deg).
    pub columns: usize,
    /// Shortest measurable range, m; closer points read NaN (no point). Default 0.5.
    pub range_min_m: f64,
    /// Longest range, m; no return within it reads NaN. Default 100.
    pub range_max_m: f64,
    /// Gaussian range noise, m (standard deviation; drawn by the Ziggurat,
    /// `Bits64::ziggurat_normal` over a SplitMix64: tens of thousands per sweep). Default
    /// 0.015.
    pub range_noise_std_m: f64,
    /// Probability that a beam returns nothing (NaN point), as on wet or black rock.
    /// Default 0.
    pub dropout_probability: f64,
    /// Sensor origin in the body frame, m. Default at the body centre.
    pub mount_offset_body_m: [f64; 3],
}

impl Default for Lidar3dSettings {
    fn default() -> Self {
        Lidar3dSettings {
            enabled: false,
            rate_hz: 10.0,
            latency_s: 0.0,
            rings: 16,
            vertical_fov_min_deg: -15.0,
            vertical_fov_max_deg: 15.0,
            columns: 1800,
            range_min_m: 0.5,
            range_max_m: 100.0,
            range_noise_std_m: 0.015,
            dropout_probability: 0.0,
            mount_offset_body_m: [0.0; 3],
        }
    }
}

impl Lidar3dSettings {
    /// No noise, no dropouts, no latency (geometry only); still off unless enabled.
    pub fn ideal() -> Self {
        Lidar3dSettings {
            range_noise_std_m: 0.0,
            dropout_probability: 0.0,
            latency_s: 0.0,
            ..Lidar3dSettings::default()
        }
    }

    /// Checks every field; errors name it as `sensors.lidar3d.<field>`.
    pub fn validate(&self) -> Result<(), SimError> {
        check_rate("sensors.lidar3d.rate_hz", self.rate_hz)?;
        check_latency("sensors.lidar3d.latency_s", self.latency_s)?;
        for (field, n) in [("rings", self.rings), ("columns", self.columns)] {
            if n == 0 || n > 8192 {
                return Err(SimError::bad(
                    format!("sensors.lidar3d.{field}"),
                    format!("must be in 1..=8192, got {n}"),
                ));
            }
        }
        let (lo, hi) = (self.vertical_fov_min_deg, self.vertical_fov_max_deg);
        if !(lo.is_finite() && lo >= -90.0) {
            return Err(SimError::bad(
                "sensors.lidar3d.vertical_fov_min_deg",
                format!("must be finite and >= -90, got {lo}"),
            ));
        }
        if !(hi.is_finite() && hi <= 90.0 && hi >= lo) {
            return Err(SimError::bad(
                "sensors.lidar3d.vertical_fov_max_deg",
                format!("must be in [vertical_fov_min_deg = {lo}, 90], got {hi}"),
            ));
        }
        check_non_negative("sensors.lidar3d.range_min_m", self.range_min_m)?;
        check_positive("sensors.lidar3d.range_max_m", self.range_max_m)?;
        if self.range_min_m >= self.range_max_m {
            return Err(SimError::bad(
                "sensors.lidar3d.range_max_m",
                format!("must exceed range_min_m = {}", self.range_min_m),
            ));
        }
        check_non_negative("sensors.lidar3d.range_noise_std_m", self.range_noise_std_m)?;
        check_probability("sensors.lidar3d.dropout_probability", self.dropout_probability)?;
        for (k, v) in self.mount_offset_body_m.iter().enumerate() {
            check_finite(&format!("sensors.lidar3d.mount_offset_body_m[{k}]"), *v)?;
        }
        Ok(())
    }

    /// Elevation of ring `ring` \[rad\] (ring 0 lowest; one ring sits at the middle).
    pub fn ring_elevation_rad(&self, ring: usize) -> f64 {
        let (lo, hi) = (self.vertical_fov_min_deg, self.vertical_fov_max_deg);
        let el = if self.rings > 1 {
            lo + (hi - lo) * ring as f64 / (self.rings - 1) as f64
        } else {
            0.5 * (lo + hi)
        };
        el.to_radians()
    }

    /// Azimuth of column `col` \[rad\], counter-clockwise from body x.
    pub fn column_azimuth_rad(&self, col: usize) -> f64 {
        crate::world::column_azimuth_rad(col, self.columns)
    }
}

/// One sweep and the time it was measured.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Lidar3dSample {
    /// Simulated time of the measurement, s (delivery is `latency_s` later).
    pub stamp_s: f64,
    /// Points in the sensor frame (axes of the body, origin at `mount_offset_body_m`), m,
    /// ring after ring (`rings x columns`, organized like an Ouster or Velodyne cloud); NaN
    /// for a beam without a return in `[range_min_m, range_max_m)`.
    pub points_sensor_m: Vec<[f32; 3]>,
    /// The sensor's `mount_offset_body_m`.
    pub sensor_offset_m: [f64; 3],
    /// The sensor's `range_max_m`.
    pub range_max_m: f64,
}

impl Lidar3dSample {
    /// The sweep as perception's input (borrowed, no copy).
    pub fn cloud(&self) -> PointCloud<'_> {
        PointCloud {
            points_m: &self.points_sensor_m,
            sensor_offset_m: self.sensor_offset_m,
            range_max_m: self.range_max_m,
        }
    }
}

/// The 3D lidar. The point buffers are allocated in [`Lidar3d::new`] and reused.
#[derive(Debug, Clone)]
pub struct Lidar3d {
    settings: Lidar3dSettings,
    schedule: Schedule,
    pending: DelayLine<Lidar3dSample>,
    /// The noise's generator (SplitMix64: its words are independent of each other, where
    /// PCG32's are a chain of multiplications).
    rng: SplitMix64,
    /// The beams (directions in the body frame, ring after ring) and their depth buffer: a
    /// sweep is cast at once (`SweepRaster::cast`, the answers of `World::cast_ray`).
    raster: SweepRaster,
    delivered: Lidar3dSample,
}

impl Lidar3d {
    /// A 3D lidar drawing its noise from `seed` (stream `stream`).
    pub fn new(settings: Lidar3dSettings, seed: u64, stream: u64) -> Result<Self, SimError> {
        settings.validate()?;
        let n = settings.rings * settings.columns;
        let template = Lidar3dSample {
            stamp_s: 0.0,
            points_sensor_m: vec![[f32::NAN; 3]; n],
            sensor_offset_m: settings.mount_offset_body_m,
            range_max_m: settings.range_max_m,
        };
        let elevations = (0..settings.rings)
            .map(|ring| settings.ring_elevation_rad(ring))
            .collect();
        let raster = SweepRaster::new(elevations, settings.columns)?;
        Ok(Lidar3d {
            schedule: Schedule::new(settings.rate_hz),
            pending: DelayLine::new(settings.latency_s, settings.rate_hz, template.clone()),
            rng: SplitMix64(SimRng::new(seed, stream).next_u64()),
            raster,
            delivered: template,
            settings,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &Lidar3dSettings {
        &self.settings
    }

    /// Measures if a sweep is due at `time_s` (the plant's state is the truth at that time;
    /// the whole sweep is taken at once, without the motion during a real head's turn).
    pub fn update(&mut self, time_s: f64, plant: &Plant, world: &World) {
        if !self.schedule.take_due(time_s) {
            return;
        }
        let slot = self.pending.push_slot(time_s);
        slot.stamp_s = time_s;
        sweep_into(
            &self.settings,
            &mut self.raster,
            &mut self.rng,
            plant,
            world,
            &mut slot.points_sensor_m,
        );
    }

    /// The oldest sweep whose latency has passed at `time_s`, if any (call until `None`).
    pub fn poll(&mut self, time_s: f64) -> Option<&Lidar3dSample> {
        let (_, sample) = self.pending.poll(time_s)?;
        self.delivered.stamp_s = sample.stamp_s;
        // the polled slot is free: its buffer takes the old points and the next sweep
        // overwrites every one of them
        std::mem::swap(&mut self.delivered.points_sensor_m, &mut sample.points_sensor_m);
        Some(&self.delivered)
    }

    /// The last sweep [`Lidar3d::poll`] returned.
    pub fn last_delivered(&self) -> &Lidar3dSample {
        &self.delivered
    }

    /// Sweeps dropped because nobody polled in time.
    pub fn overflows(&self) -> u64 {
        self.pending.overflows()
    }

    /// Measures a sweep now, bypassing rate and latency, into `out` (resized only if its
    /// length differs from `rings x columns`).
    pub fn sweep_now(&mut self, plant: &Plant, world: &World, out: &mut Vec<[f32; 3]>) {
        out.resize(self.raster.directions_sensor().len(), [f32::NAN; 3]);
        sweep_into(&self.settings, &mut self.raster, &mut self.rng, plant, world, out);
    }
}

/// Each beam's distance `t` made its noisy range in place (`NaN`: no return, or dropped when
/// `DROPOUTS`), drawing from a SplitMix64 at `state`; returns the state after the draws.
/// The state goes by value: a register (a `&mut` generator lived in memory, its store and
/// load on every draw's dependency chain).
#[inline(always)]
fn noisy_ranges<const DROPOUTS: bool>(s: &Lidar3dSettings, depths: &mut [f64], mut state: u64) -> u64 {
    for t in depths {
        // Draws only what is switched on (a noise-free, dropout-free sweep draws nothing).
        // `t < inf` is `t.is_finite()` here (`t >= range_min_m` already excludes NaN).
        let range = if *t >= s.range_min_m && *t < f64::INFINITY {
            let (noise, next) = SplitMix64::ziggurat_normal_at(state, s.range_noise_std_m);
            state = next;
            let noisy = *t + noise;
            (noisy >= s.range_min_m && noisy < s.range_max_m).then_some(noisy)
        } else {
            None
        };
        let dropped = DROPOUTS && {
            let mut g = SplitMix64(state);
            let dropped = g.chance(s.dropout_probability);
            state = g.0;
            dropped
        };
        *t = match range {
            Some(t) if !dropped => t,
            _ => f64::NAN,
        };
    }
    state
}

fn sweep_into(
    s: &Lidar3dSettings,
    raster: &mut SweepRaster,
    rng: &mut SplitMix64,
    plant: &Plant,
    world: &World,
    points: &mut [[f32; 3]],
) {
    let state = plant.state();
    let r = state.r_world_body();
    let offset = mat_vec(&r, s.mount_offset_body_m);
    let p = state.position_world_m;
    let origin = [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]];
    raster.cast(world, origin, &r, s.range_max_m);
    // First each beam's range in place (NaN: no return), the draws beam after beam; then the
    // points, a loop without draws or calls: one loop for both kept every value it needed
    // across the noise's rare slow path (its calls to `exp` and `ln`) in memory.
    rng.0 = if s.dropout_probability > 0.0 {
        noisy_ranges::<true>(s, raster.depths_mut(), rng.0)
    } else {
        noisy_ranges::<false>(s, raster.depths_mut(), rng.0) // no dropout draws: no test per beam
    };
    raster.points_into(points);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ranges and the generator's state of [`noisy_ranges`] against the one loop over a
    /// `&mut` generator it replaced, bit for bit: with and without dropouts, with misses, NaN
    /// and ranges below the minimum among the depths.
    #[test]
    fn noisy_ranges_draw_as_one_generator_would() {
        for (dropout, std) in [(0.0, 0.015), (0.2, 0.015), (0.2, 0.0), (0.0, 0.0)] {
            let s = Lidar3dSettings {
                dropout_probability: dropout,
                range_noise_std_m: std,
                ..Lidar3dSettings::default()
            };
            let mut src = SplitMix64(0x1234_5678);
            let depths: Vec<f64> = (0..20_000)
                .map(|k| match k % 53 {
                    0 => f64::INFINITY,
                    1 => f64::NAN,
                    2 => 0.3, // below range_min_m
                    _ => 0.5 + 120.0 * src.uniform(),
                })
                .collect();
            let mut reference = depths.clone();
            let mut g = SplitMix64(99);
            for t in &mut reference {
                let range = if *t >= s.range_min_m && *t < f64::INFINITY {
                    let noisy = *t + g.ziggurat_normal(s.range_noise_std_m);
                    (noisy >= s.range_min_m && noisy < s.range_max_m).then_some(noisy)
                } else {
                    None
                };
                let dropped = g.chance(s.dropout_probability);
                *t = match range {
                    Some(t) if !dropped => t,
                    _ => f64::NAN,
                };
            }
            let mut fast = depths.clone();
            let state = if dropout > 0.0 {
                noisy_ranges::<true>(&s, &mut fast, 99)
            } else {
                noisy_ranges::<false>(&s, &mut fast, 99)
            };
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&reference), "dropout {dropout}, std {std}");
            assert_eq!(state, g.0, "dropout {dropout}, std {std}");
            let nan = fast.iter().filter(|t| t.is_nan()).count();
            assert!(nan > 1000 && (dropout == 0.0 || nan > 4000), "NaN {nan}");
        }
    }
}
