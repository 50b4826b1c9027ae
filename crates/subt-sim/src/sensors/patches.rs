//! Sensor faults that more than one sensor uses: world-fixed patches and range spikes.
//!
//! - **Wall patches** (`[sensors.lidar] wet_patches`, `wet_patch_count`): balls in the world;
//!   a lidar beam whose true hit point lies inside one returns nothing (`+inf`), as a wet or
//!   black wall does. The patches belong to the world, not to the scan: the same stretch of
//!   wall is blind on every pass.
//! - **Floor patches** (`[sensors.flow] dark_floor`, `dark_floor_patch_count`): discs in the
//!   world's x-y plane; an optical-flow sample whose floor point lies inside one is lost (dark
//!   floor, no texture).
//! - Random patches are drawn once, the first time the sensor sees the world, from their own
//!   stream of the run seed: a point uniformly along the world's path (uniformly over the
//!   mesh's triangles when the world has none), and for a wall patch the first wall hit of a
//!   level ray in a random direction from it.
//! - **Spikes** (`spike_probability`, `spike_short_fraction` of the lidar and the range
//!   finders): a reading replaced by a wrong one, short (uniform between `range_min_m` and
//!   the true range: a phantom obstacle) or long (uniform between the true range and
//!   `range_max_m`: a missed one).
//!
//! Every fault draws from a stream of its own ([`fault_stream`], [`patch_stream`]), so that
//! turning one on never changes the noise the sensor draws for its other samples.

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_finite, check_positive};

use crate::error::SimError;
use crate::rng::SimRng;
use crate::world::World;

/// How far a level ray looks for the wall of a random wall patch, m.
const WALL_SEARCH_M: f64 = 50.0;

/// Attempts at a random wall patch before it is left out (a ray may miss every wall).
const WALL_ATTEMPTS: usize = 16;

/// The stream of a sensor's fault draws (spikes), from the sensor's own stream number.
pub(crate) const fn fault_stream(stream: u64) -> u64 {
    stream ^ 0x4641_554C_0000_0000 // "FAUL"
}

/// The stream that places a sensor's random patches.
pub(crate) const fn patch_stream(stream: u64) -> u64 {
    stream ^ 0x5041_5443_0000_0000 // "PATC"
}

/// A ball in the world, m: a wet wall patch (`{ center_m = [x, y, z], radius_m = 1.0 }`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallPatch {
    /// Centre, world frame, m.
    pub center_m: [f64; 3],
    /// Radius, m (> 0).
    pub radius_m: f64,
}

/// A disc in the world's x-y plane, m: a dark floor patch (`{ center_m = [x, y], radius_m }`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorPatch {
    /// Centre, world x-y, m.
    pub center_m: [f64; 2],
    /// Radius, m (> 0).
    pub radius_m: f64,
}

/// Checks a list of patch centres and radii; errors name `<field>[k].center_m` etc.
pub(crate) fn check_patches<const D: usize>(
    field: &str,
    patches: impl Iterator<Item = ([f64; D], f64)>,
) -> Result<(), SimError> {
    for (k, (center, radius)) in patches.enumerate() {
        for (i, v) in center.iter().enumerate() {
            check_finite(&format!("{field}[{k}].center_m[{i}]"), *v)?;
        }
        check_positive(&format!("{field}[{k}].radius_m"), radius)?;
    }
    Ok(())
}

/// Checks `0 <= count <= MAX_RANDOM_PATCHES`.
pub(crate) fn check_patch_count(field: &str, count: usize) -> Result<(), SimError> {
    if count <= MAX_RANDOM_PATCHES {
        Ok(())
    } else {
        Err(SimError::bad(
            field,
            format!("must be in 0..={MAX_RANDOM_PATCHES}, got {count}"),
        ))
    }
}

/// Most random patches a sensor may draw.
pub const MAX_RANDOM_PATCHES: usize = 10_000;

/// The patches of one sensor: the declared ones and, once the world is known, the random
/// ones. Room for all is allocated in [`Patches::new`]; drawing and testing never allocate.
#[derive(Debug, Clone)]
pub(crate) struct Patches<const D: usize> {
    centers: Vec<[f64; D]>,
    radii_sq: Vec<f64>,
    random_count: usize,
    random_radius_m: f64,
    drawn: bool,
    rng: SimRng,
}

impl<const D: usize> Patches<D> {
    /// The declared patches plus `random_count` of `random_radius_m` to draw from `seed`.
    pub(crate) fn new(
        declared: impl Iterator<Item = ([f64; D], f64)>,
        random_count: usize,
        random_radius_m: f64,
        seed: u64,
        stream: u64,
    ) -> Self {
        let mut centers = Vec::new();
        let mut radii_sq = Vec::new();
        for (c, r) in declared {
            centers.push(c);
            radii_sq.push(r * r);
        }
        centers.reserve_exact(random_count);
        radii_sq.reserve_exact(random_count);
        Patches {
            centers,
            radii_sq,
            random_count,
            random_radius_m,
            drawn: random_count == 0,
            rng: SimRng::new(seed, patch_stream(stream)),
        }
    }

    /// Whether there is no patch (and none to draw).
    pub(crate) fn is_empty(&self) -> bool {
        self.centers.is_empty() && self.random_count == 0
    }

    /// Whether `point` lies in a patch (only the first `D` coordinates are compared).
    pub(crate) fn contains(&self, point: &[f64; 3]) -> bool {
        self.centers.iter().zip(&self.radii_sq).any(|(c, r2)| {
            let mut d2 = 0.0;
            for i in 0..D {
                d2 += (point[i] - c[i]).powi(2);
            }
            d2 <= *r2
        })
    }

    /// The patches as `(centre, radius)` (the random ones after the first measurement).
    pub(crate) fn list(&self) -> impl Iterator<Item = ([f64; D], f64)> + '_ {
        self.centers
            .iter()
            .zip(&self.radii_sq)
            .map(|(c, r2)| (*c, r2.sqrt()))
    }

    /// Draws the random patches the first time it is called: `place` turns a random point of
    /// the world (and the generator) into a centre, or `None` to try again.
    fn draw_with(
        &mut self,
        world: &World,
        place: impl Fn(&World, [f64; 3], &mut SimRng) -> Option<[f64; D]>,
    ) {
        if self.drawn {
            return;
        }
        self.drawn = true;
        for _ in 0..self.random_count {
            for _ in 0..WALL_ATTEMPTS {
                let point = random_point(world, &mut self.rng);
                if let Some(c) = place(world, point, &mut self.rng) {
                    self.centers.push(c);
                    self.radii_sq.push(self.random_radius_m * self.random_radius_m);
                    break;
                }
            }
        }
    }
}

impl Patches<3> {
    /// Draws the random wall patches (once): the first wall hit of a level ray in a random
    /// direction from a random point of the path.
    pub(crate) fn draw_walls(&mut self, world: &World) {
        self.draw_with(world, |world, p, rng| {
            let (s, c) = (std::f64::consts::TAU * rng.uniform()).sin_cos();
            let t = world.cast_ray(p, [c, s, 0.0], WALL_SEARCH_M)?;
            Some([p[0] + t * c, p[1] + t * s, p[2]])
        });
    }
}

impl Patches<2> {
    /// Draws the random floor patches (once), centred on random points of the path.
    pub(crate) fn draw_floor(&mut self, world: &World) {
        self.draw_with(world, |_, p, _| Some([p[0], p[1]]));
    }
}

/// A point uniformly along the world's path, or on a random triangle without a path.
fn random_point(world: &World, rng: &mut SimRng) -> [f64; 3] {
    let path = world.path_world_m();
    if path.len() >= 2 {
        let mut target = rng.uniform() * world.path_length_m();
        for w in path.windows(2) {
            let d = [w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if target <= len && len > 0.0 {
                let f = target / len;
                return [w[0][0] + f * d[0], w[0][1] + f * d[1], w[0][2] + f * d[2]];
            }
            target -= len;
        }
        return path[path.len() - 1];
    }
    let n = world.triangle_count();
    if n == 0 {
        return path.first().copied().unwrap_or([0.0; 3]);
    }
    let i = ((rng.uniform() * n as f64) as usize).min(n - 1);
    let [a, b, c] = world.mesh().triangle_corners_m(i);
    let (mut u, mut v) = (rng.uniform(), rng.uniform());
    if u + v > 1.0 {
        (u, v) = (1.0 - u, 1.0 - v);
    }
    [0, 1, 2].map(|k| a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]))
}

/// A spike in place of `range` (`+inf` no return, `-inf` closer than `min`): short with
/// probability `short_fraction` (uniform in `[min, range)`), else long (uniform in
/// `(range, max)`); with no finite true range, uniform in `[min, max)`.
pub(crate) fn spike_range(rng: &mut SimRng, range: f64, min: f64, max: f64, short_fraction: f64) -> f64 {
    let short = rng.uniform() < short_fraction;
    let u = rng.uniform();
    if !range.is_finite() {
        return min + u * (max - min);
    }
    let r = range.clamp(min, max);
    if short {
        min + u * (r - min)
    } else {
        r + u * (max - r)
    }
}

/// Checks a spike probability and its short fraction.
pub(crate) fn check_spikes(section: &str, probability: f64, short_fraction: f64) -> Result<(), SimError> {
    use subt_core::validate::check_probability;
    check_probability(&format!("{section}.spike_probability"), probability)?;
    check_probability(&format!("{section}.spike_short_fraction"), short_fraction)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spikes_fall_on_the_asked_side() {
        let mut rng = SimRng::new(1, 2);
        for _ in 0..1000 {
            let s = spike_range(&mut rng, 4.0, 0.1, 15.0, 1.0);
            assert!((0.1..4.0).contains(&s), "{s}");
            let l = spike_range(&mut rng, 4.0, 0.1, 15.0, 0.0);
            assert!((4.0..15.0).contains(&l), "{l}");
            let n = spike_range(&mut rng, f64::INFINITY, 0.1, 15.0, 0.5);
            assert!((0.1..15.0).contains(&n), "{n}");
        }
    }

    #[test]
    fn patches_contain_their_ball() {
        let p = Patches::<3>::new([([1.0, 2.0, 3.0], 0.5)].into_iter(), 0, 1.0, 1, 1);
        assert!(p.contains(&[1.2, 2.2, 3.2]));
        assert!(!p.contains(&[1.5, 2.5, 3.0]));
        let f = Patches::<2>::new([([1.0, 2.0], 0.5)].into_iter(), 0, 1.0, 1, 1);
        assert!(f.contains(&[1.2, 2.2, 100.0]), "a floor patch ignores z");
    }
}
