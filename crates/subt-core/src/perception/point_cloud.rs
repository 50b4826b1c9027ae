//! A 3D lidar's point cloud and its reduction to what the planes need: a levelled
//! [`LaserScan`] of the vertical band the vehicle sweeps (as ROS `pointcloud_to_laserscan`
//! does with its `min_height` / `max_height`), and the roof and floor planes from the points
//! above and below the body footprint.

use std::f64::consts::{PI, TAU};

use super::laser_scan::LaserScan;
use super::planes::{ConstraintPlane, PlaneSet};
use super::planes_from_scan::{planes_from_scan_cached, BeamDirections, Levelling, PlanesError, ScanPlanes};
use super::settings::PerceptionSettings;

#[path = "point_cloud_bins.rs"]
mod bins;
#[cfg(test)]
use bins::azimuth_bin_exact;
use bins::{azimuth_bin, bin_margin, BinEdges};

/// One sweep of a 3D lidar, borrowed (no copy, no allocation per step).
///
/// `points_m` are in the sensor frame, whose axes are the body's (FLU, REP-103) and whose
/// origin is at `sensor_offset_m` in the body frame. An organized cloud (rings x beams, as an
/// Ouster OS0 or a Velodyne VLP-16 sends it) is the same slice, row after row: the reduction
/// does not need the order. Points may be NaN (no return, as `PointCloud2` writes them) or
/// `(0, 0, 0)` (Ouster's no return): both are ignored, like any point nearer than
/// `perception.cloud_range_min_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointCloud<'a> {
    /// The points `[x, y, z]` \[m\] (`f32`, the precision of `PointCloud2` and Ouster).
    pub points_m: &'a [[f32; 3]],
    /// Where the sensor's origin is in the body frame \[m\].
    pub sensor_offset_m: [f64; 3],
    /// The sensor's longest range \[m\]: an azimuth bin without a point in the band is free up
    /// to there (a no-return of the scan).
    pub range_max_m: f64,
}

/// A cloud that cannot be reduced.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CloudError {
    /// The cloud has no points at all.
    #[error("point cloud is empty")]
    Empty,
    /// Every point is NaN, infinite, nearer than `perception.cloud_range_min_m` or beyond
    /// `range_max_m`.
    #[error(
        "point cloud has no valid point among {points} (NaN, or nearer than \
         perception.cloud_range_min_m, or beyond range_max_m)"
    )]
    NoValidPoints {
        /// Points of the cloud.
        points: usize,
    },
    /// The cloud's `range_max_m` is not finite and above `cloud_range_min_m`.
    #[error("point cloud range_max_m must be finite and above perception.cloud_range_min_m, got {0}")]
    BadRangeMax(f64),
    /// The sensor offset is not finite.
    #[error("point cloud sensor_offset_m must be finite, got {0:?}")]
    BadSensorOffset([f64; 3]),
    /// The levelling angles are NaN or infinite.
    #[error("levelling roll_rad and pitch_rad must be finite, got ({roll_rad}, {pitch_rad})")]
    BadLevelling {
        /// The estimated roll \[rad\].
        roll_rad: f64,
        /// The estimated pitch \[rad\].
        pitch_rad: f64,
    },
    /// The band's scan could not give planes.
    #[error(transparent)]
    Planes(#[from] PlanesError),
}

/// The reduction of one cloud, in buffers made once ([`CloudScan::new`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CloudScan {
    /// The band's scan, levelled and yaw-free: `cloud_bins` beams, beam `k` at the centre of
    /// the bin `[-pi + k 2 pi / bins, -pi + (k + 1) 2 pi / bins)`, each the
    /// horizontal distance of the nearest point in the band in its azimuth bin, `+inf` (no
    /// return) for a bin without one; `range_min_m` 0, `range_max_m` the cloud's.
    pub scan: LaserScan,
    /// The roof `(0, 0, 1)`: the lowest point above the band inside the footprint; `None`
    /// when no point is there (a vertical field of view that does not reach it: use
    /// `roof_from_range`).
    pub roof: Option<ConstraintPlane>,
    /// The floor `(0, 0, -1)`: the highest point below the band inside the footprint; `None`
    /// when no point is there (use `floor_from_range`).
    pub floor: Option<ConstraintPlane>,
    /// Points used (valid and levelled).
    pub valid_points: usize,
    /// Points inside the band (the scan's returns come from them).
    pub band_points: usize,
    /// The bins' edges as unit vectors, `bins + 1` of them (edge `k` at `-pi + k 2 pi /
    /// bins`), for the azimuth test of [`BinEdges::contains`].
    edges: BinEdges,
    /// The band scan's beam directions for [`planes_from_cloud`] (its header only changes
    /// with `cloud_bins`).
    directions: BeamDirections,
}

impl CloudScan {
    /// Buffers for `settings.cloud_bins` bins (the one allocation).
    pub fn new(settings: &PerceptionSettings) -> Self {
        CloudScan {
            scan: LaserScan {
                angle_min_rad: -PI + 0.5 * TAU / settings.cloud_bins as f64,
                angle_increment_rad: TAU / settings.cloud_bins as f64,
                range_min_m: 0.0,
                range_max_m: 1.0,
                ranges: vec![f64::INFINITY; settings.cloud_bins],
            },
            roof: None,
            floor: None,
            valid_points: 0,
            band_points: 0,
            edges: BinEdges::new(settings.cloud_bins),
            directions: BeamDirections::new(),
        }
    }
}

/// The levelling rotation `R_y(theta) R_x(phi)` as a matrix (rows).
fn levelling_matrix(l: Levelling) -> [[f64; 3]; 3] {
    let e = |v| l.level(v);
    let [c0, c1, c2] = [e([1.0, 0.0, 0.0]), e([0.0, 1.0, 0.0]), e([0.0, 0.0, 1.0])];
    [
        [c0[0], c1[0], c2[0]],
        [c0[1], c1[1], c2[1]],
        [c0[2], c1[2], c2[2]],
    ]
}

/// Reduces `cloud` into `out` (see [`CloudScan`]): each point, offset to the body origin and
/// levelled with `levelling` (`R_y(theta) R_x(phi)`, yaw-free), is
/// * ignored when NaN, nearer than `cloud_range_min_m` to the sensor or beyond `range_max_m`;
/// * a wall point when `cloud_band_min_z_m <= z <= cloud_band_max_z_m`: its azimuth bin of
///   the scan keeps the nearest horizontal distance;
/// * a roof point above the band, a floor point below it, when its horizontal distance is at
///   most `cloud_footprint_radius_m`: the roof plane is at the lowest, the floor at the
///   highest;
/// * otherwise ignored (above or below the band beside the vehicle: not in its way at this
///   height).
///
/// A bin's beam is drawn at the bin's centre, so a wall point at horizontal distance `h` is
/// moved sideways by at most `2 h sin(pi / (2 bins))` (half a bin: 8.7 mm per metre at 360
/// bins); the planes made from the scan keep every band point out of their free region up to
/// that much. `O(points)`, no allocation when `out` was made with the same `cloud_bins`.
///
/// The bins are **exactly** those of `floor((atan2(y, x) + pi) bins / 2 pi)`, without an
/// `atan2` per point: a ring's points come in azimuth order, so a point is first tested
/// against the previous point's bin and the next one (two cross products with the bins'
/// edges, `point_cloud_bins.rs`, each decided only when clear of the edge by 1e-9 of the range),
/// then by a polynomial `atan2` (`azimuth_bin`), and only within 1e-5 rad of an edge by
/// the exact one (tests: `cloud_to_scan_equals_the_exact_binning`). In
/// `examples/bench_cloud.rs` this took the 32 x 1024 cloud from 228 to 139 us (median), the
/// 16 x 1800 one from 350 to 145 us, the 32 x 1024 one shuffled (unorganized) from 507 to
/// 407-459 us. The points go eight at a time, first levelled and classified without a
/// branch (vector code, compiled for AVX2 where the CPU has it), then the chunk's band points
/// into their bins: 188 -> 125 us, 203 -> 143 us and 737 -> 404 us (medians of three
/// alternate runs, same host), the same results to the bit (the same test).
///
/// # Errors
/// [`CloudError`]: an empty cloud, no valid point, a bad `range_max_m`, offset or levelling.
pub fn cloud_to_scan(
    cloud: &PointCloud<'_>,
    settings: &PerceptionSettings,
    levelling: Levelling,
    out: &mut CloudScan,
) -> Result<(), CloudError> {
    if cloud.points_m.is_empty() {
        return Err(CloudError::Empty);
    }
    let range_max_m = cloud.range_max_m;
    if !(range_max_m.is_finite() && range_max_m > settings.cloud_range_min_m) {
        return Err(CloudError::BadRangeMax(range_max_m));
    }
    if !cloud.sensor_offset_m.iter().all(|v| v.is_finite()) {
        return Err(CloudError::BadSensorOffset(cloud.sensor_offset_m));
    }
    if !(levelling.roll_rad.is_finite() && levelling.pitch_rad.is_finite()) {
        return Err(CloudError::BadLevelling {
            roll_rad: levelling.roll_rad,
            pitch_rad: levelling.pitch_rad,
        });
    }
    let bins = settings.cloud_bins;
    let inc = TAU / bins as f64;
    out.scan.angle_min_rad = -PI + 0.5 * inc; // beam k at the centre of bin k
    out.scan.angle_increment_rad = inc;
    out.scan.range_min_m = 0.0;
    out.scan.range_max_m = range_max_m;
    out.scan.ranges.clear();
    out.scan.ranges.resize(bins, f64::INFINITY);
    if out.edges.0.len() != bins + 1 {
        out.edges = BinEdges::new(bins); // only when `out` was made for another cloud_bins
    }
    let frame = Frame::new(cloud, settings, levelling);
    let Reduced {
        valid,
        band,
        roof_m,
        floor_m,
    } = reduce(cloud.points_m, &frame, &out.edges, &mut out.scan.ranges);
    if valid == 0 {
        return Err(CloudError::NoValidPoints {
            points: cloud.points_m.len(),
        });
    }
    for r in out.scan.ranges.iter_mut() {
        *r = r.sqrt(); // inf stays inf: no return in the bin
    }
    let plane = |normal, d: f64| {
        d.is_finite().then_some(ConstraintPlane {
            normal,
            distance_m: d,
        })
    };
    out.roof = plane([0.0, 0.0, 1.0], roof_m);
    out.floor = plane([0.0, 0.0, -1.0], floor_m);
    out.valid_points = valid;
    out.band_points = band;
    Ok(())
}

/// What [`reduce`] needs of the cloud's frame and the settings.
struct Frame {
    m: [[f64; 3]; 3],
    offset_m: [f64; 3],
    band_z_m: (f64, f64),
    r2_min: f64,
    r2_max: f64,
    foot2: f64,
    per_rad: f64,
    bins: usize,
}

impl Frame {
    /// The frame of `cloud` levelled with `levelling`, its bins `settings.cloud_bins`.
    fn new(cloud: &PointCloud<'_>, settings: &PerceptionSettings, levelling: Levelling) -> Self {
        let bins = settings.cloud_bins;
        Frame {
            m: levelling_matrix(levelling),
            offset_m: cloud.sensor_offset_m,
            band_z_m: (settings.cloud_band_min_z_m, settings.cloud_band_max_z_m),
            r2_min: settings.cloud_range_min_m * settings.cloud_range_min_m,
            r2_max: cloud.range_max_m * cloud.range_max_m,
            foot2: settings.cloud_footprint_radius_m * settings.cloud_footprint_radius_m,
            per_rad: 1.0 / (TAU / bins as f64), // the scan's increment's inverse
            bins,
        }
    }
}

/// [`reduce`]'s counts and the roof's and the floor's nearest distances (`inf`: none).
struct Reduced {
    valid: usize,
    band: usize,
    roof_m: f64,
    floor_m: f64,
}

/// Points handled together by [`reduce_points`]: first all of them without a branch
/// (levelled, classified; a loop the compiler turns into vector code), then the band's
/// points of the chunk one by one into their bins.
const CHUNK: usize = 8;

/// The loop of [`cloud_to_scan`] over every point: the squared horizontal distances into
/// `ranges` (each bin's least), the counts and the roof and floor distances.
fn reduce(points: &[[f32; 3]], f: &Frame, edges: &BinEdges, ranges: &mut [f64]) -> Reduced {
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::has_avx2_set() {
        // SAFETY: the CPU has every feature the function is compiled for (`has_avx2_set`).
        return unsafe { reduce_avx2(points, f, edges, ranges) };
    }
    reduce_points(points, f, edges, ranges)
}

/// [`reduce_points`] compiled for AVX2 (and BMI1/2, LZCNT, POPCNT; not FMA: the same bits).
///
/// # Safety
/// The CPU must have those features.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn reduce_avx2(points: &[[f32; 3]], f: &Frame, edges: &BinEdges, ranges: &mut [f64]) -> Reduced {
    reduce_points(points, f, edges, ranges)
}

/// The body of [`reduce`], inlined into each of its compilations. Every value is what the
/// one-point-at-a-time loop computed (the same operations in the same order; a minimum does
/// not depend on the order it is taken in), only the branches are gone from the first pass.
#[inline(always)]
fn reduce_points(points: &[[f32; 3]], f: &Frame, edges: &BinEdges, ranges: &mut [f64]) -> Reduced {
    let (zlo, zhi) = f.band_z_m;
    let [ox, oy, oz] = f.offset_m;
    let m = &f.m;
    let margin_bins = bin_margin(f.per_rad);
    let (mut valid, mut band) = ([0u32; CHUNK], 0usize);
    let (mut roof, mut floor) = ([f64::INFINITY; CHUNK], [f64::INFINITY; CHUNK]);
    let mut last_bin = 0;
    let mut chunks = points.chunks_exact(CHUNK);
    let mut tail = [[f32::NAN; 3]; CHUNK]; // the last points, padded with no-returns
    let rest = chunks.remainder();
    tail[..rest.len()].copy_from_slice(rest);
    for chunk in chunks
        .by_ref()
        .map(|c| <&[[f32; 3]; CHUNK]>::try_from(c).unwrap())
        .chain([&tail])
    {
        let (mut xs, mut ys, mut h2s) = ([0.0; CHUNK], [0.0; CHUNK], [0.0; CHUNK]);
        let mut in_band = [false; CHUNK];
        for j in 0..CHUNK {
            let p = chunk[j];
            let [sx, sy, sz] = [p[0] as f64, p[1] as f64, p[2] as f64];
            let r2 = sx * sx + sy * sy + sz * sz;
            // NaN fails both comparisons.
            let ok = (r2 >= f.r2_min) & (r2 <= f.r2_max);
            let [bx, by, bz] = [sx + ox, sy + oy, sz + oz];
            let x = m[0][0] * bx + m[0][1] * by + m[0][2] * bz;
            let y = m[1][0] * bx + m[1][1] * by + m[1][2] * bz;
            let z = m[2][0] * bx + m[2][1] * by + m[2][2] * bz;
            let h2 = x * x + y * y;
            let within = (z >= zlo) & (z <= zhi);
            let foot = ok & !within & (h2 <= f.foot2);
            // a valid point's coordinates are finite: these minima never meet a NaN
            roof[j] = fast_min(roof[j], if foot & (z > zhi) { z } else { f64::INFINITY });
            floor[j] = fast_min(floor[j], if foot & (z < zlo) { -z } else { f64::INFINITY });
            valid[j] += u32::from(ok);
            in_band[j] = ok & within;
            (xs[j], ys[j], h2s[j]) = (x, y, h2);
        }
        for j in 0..CHUNK {
            if !in_band[j] {
                continue;
            }
            band += 1;
            let (x, y) = (xs[j], ys[j]);
            // A ring's points come in azimuth order: most fall in the previous point's bin
            // or the next one; the others take the fast atan2.
            let k = if edges.contains(last_bin, x, y) {
                last_bin
            } else if edges.contains(last_bin + 1, x, y) {
                last_bin + 1
            } else {
                azimuth_bin(y, x, f.per_rad, margin_bins, f.bins)
            };
            last_bin = k;
            let bin = &mut ranges[k];
            *bin = fast_min(h2s[j], *bin); // a store either way, no branch on the order
        }
    }
    Reduced {
        valid: valid.iter().map(|&v| v as usize).sum(),
        band,
        roof_m: roof.iter().fold(f64::INFINITY, |a, &b| fast_min(a, b)),
        floor_m: floor.iter().fold(f64::INFINITY, |a, &b| fast_min(a, b)),
    }
}

/// `min(a, b)` as one instruction (`b` if either is NaN; never met here).
#[inline(always)]
fn fast_min(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// What [`planes_from_cloud`] pushed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CloudPlanes {
    /// The band scan's wall planes (see [`planes_from_scan`]).
    pub walls: ScanPlanes,
    /// A roof plane was pushed.
    pub roof: bool,
    /// A floor plane was pushed.
    pub floor: bool,
}

/// The cloud's planes: [`cloud_to_scan`] into `reduction`, the band scan's wall planes
/// (already levelled) into `out` (cleared first), then the roof and the floor when the cloud
/// shows them (walls first, at most `K_MAX - 2` of them, so both always fit).
///
/// # Errors
/// [`CloudError`], including the band scan's [`PlanesError`].
pub fn planes_from_cloud(
    cloud: &PointCloud<'_>,
    settings: &PerceptionSettings,
    levelling: Levelling,
    reduction: &mut CloudScan,
    out: &mut PlaneSet,
) -> Result<CloudPlanes, CloudError> {
    out.clear();
    cloud_to_scan(cloud, settings, levelling, reduction)?;
    let walls = planes_from_scan_cached(
        &reduction.scan,
        settings,
        Levelling::LEVEL,
        &mut reduction.directions,
        out,
    )?;
    let roof = reduction.roof.is_some_and(|p| out.push(p));
    let floor = reduction.floor.is_some_and(|p| out.push(p));
    Ok(CloudPlanes { walls, roof, floor })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SimRng;

    /// The exact reduction (every band point binned by `atan2`, one point at a time as the
    /// reduction was first written), the reference of `cloud_to_scan`'s fast binning and
    /// chunked loop: the scan's ranges, the valid and band counts, the roof and the floor.
    fn exact_reduction(
        cloud: &PointCloud<'_>,
        s: &PerceptionSettings,
        l: Levelling,
    ) -> (Vec<f64>, usize, usize, f64, f64) {
        let bins = s.cloud_bins;
        let per_rad = bins as f64 / TAU;
        let m = levelling_matrix(l);
        let [ox, oy, oz] = cloud.sensor_offset_m;
        let mut ranges = vec![f64::INFINITY; bins];
        let (mut valid, mut band, mut roof, mut floor) = (0, 0, f64::INFINITY, f64::INFINITY);
        for p in cloud.points_m {
            let [sx, sy, sz] = [p[0] as f64, p[1] as f64, p[2] as f64];
            let r2 = sx * sx + sy * sy + sz * sz;
            if !(r2 >= s.cloud_range_min_m.powi(2) && r2 <= cloud.range_max_m.powi(2)) {
                continue;
            }
            valid += 1;
            let [bx, by, bz] = [sx + ox, sy + oy, sz + oz];
            let x = m[0][0] * bx + m[0][1] * by + m[0][2] * bz;
            let y = m[1][0] * bx + m[1][1] * by + m[1][2] * bz;
            let z = m[2][0] * bx + m[2][1] * by + m[2][2] * bz;
            if z >= s.cloud_band_min_z_m && z <= s.cloud_band_max_z_m {
                band += 1;
                let k = azimuth_bin_exact(y, x, per_rad).min(bins - 1);
                ranges[k] = ranges[k].min(x * x + y * y);
            } else if x * x + y * y <= s.cloud_footprint_radius_m.powi(2) {
                if z > s.cloud_band_max_z_m {
                    roof = roof.min(z);
                } else {
                    floor = floor.min(-z);
                }
            }
        }
        (
            ranges.iter().map(|r| r.sqrt()).collect(),
            valid,
            band,
            roof,
            floor,
        )
    }

    /// On random clouds, organized (rings in azimuth order, clockwise or counter-clockwise,
    /// points on the bins' edges included) and shuffled, tilted, at several bin counts, the
    /// fast binning gives exactly the exact scan.
    #[test]
    fn cloud_to_scan_equals_the_exact_binning() {
        let mut rng = SimRng::new(11, 3);
        let (mut roofs, mut floors) = (0, 0);
        for bins in [8, 360, 720, 4096] {
            let s = PerceptionSettings {
                cloud_bins: bins,
                ..PerceptionSettings::default()
            };
            let mut out = CloudScan::new(&PerceptionSettings::default()); // re-made for `bins`
            for trial in 0..20 {
                let (rings, cols) = (8 + trial % 9, 64 + 97 * trial);
                let sign = if trial % 2 == 0 { 1.0 } else { -1.0 };
                let on_edges = trial % 3 == 0;
                let mut pts = Vec::with_capacity(rings * cols + 64);
                for ring in 0..rings {
                    let el = (-0.4 + 0.8 * ring as f64 / rings as f64) + rng.normal(0.01);
                    for col in 0..cols {
                        let az = if on_edges {
                            -PI + (col % bins) as f64 * TAU / bins as f64
                        } else {
                            sign * TAU * col as f64 / cols as f64 + rng.normal(0.002)
                        };
                        let r = 0.1 + 8.0 * rng.uniform();
                        if rng.chance(0.03) {
                            pts.push([f32::NAN; 3]);
                        } else {
                            let p = [r * el.cos() * az.cos(), r * el.cos() * az.sin(), r * el.sin()];
                            pts.push(p.map(|v| v as f32));
                        }
                    }
                }
                // and some above and below the band over the footprint (roof and floor)
                let n = pts.len() % CHUNK + 8 * trial; // every length modulo the chunk
                for _ in 0..n {
                    let p = [rng.normal(0.5), rng.normal(0.5), 4.0 * rng.uniform() - 2.0];
                    pts.push(p.map(|v| v as f32));
                }
                if trial % 4 == 3 {
                    for i in (1..pts.len()).rev() {
                        pts.swap(i, (rng.uniform() * (i + 1) as f64) as usize % (i + 1));
                    }
                }
                let l = Levelling {
                    roll_rad: if on_edges { 0.0 } else { rng.normal(0.1) },
                    pitch_rad: if on_edges { 0.0 } else { rng.normal(0.1) },
                };
                let cloud = PointCloud {
                    points_m: &pts,
                    sensor_offset_m: [0.0; 3],
                    range_max_m: 50.0,
                };
                cloud_to_scan(&cloud, &s, l, &mut out).unwrap();
                let (exact, valid, band, roof, floor) = exact_reduction(&cloud, &s, l);
                assert_eq!(out.scan.ranges, exact, "bins {bins}, trial {trial}");
                assert!(out.scan.ranges.iter().any(|r| r.is_finite()));
                assert_eq!(
                    (out.valid_points, out.band_points),
                    (valid, band),
                    "trial {trial}"
                );
                assert_eq!(out.roof.map(|p| p.distance_m), roof.is_finite().then_some(roof));
                assert_eq!(
                    out.floor.map(|p| p.distance_m),
                    floor.is_finite().then_some(floor)
                );
                roofs += usize::from(roof.is_finite());
                floors += usize::from(floor.is_finite());
                // the portable compilation of the loop gives the same as the one run here
                let mut ranges = vec![f64::INFINITY; bins];
                let frame = Frame::new(&cloud, &s, l);
                let portable = reduce_points(&pts, &frame, &out.edges, &mut ranges);
                let sq: Vec<f64> = ranges.iter().map(|r| r.sqrt()).collect();
                assert_eq!(sq, out.scan.ranges);
                assert_eq!((portable.valid, portable.band), (valid, band));
                assert_eq!((portable.roof_m, portable.floor_m), (roof, floor));
            }
        }
        assert!(
            roofs > 40 && floors > 40,
            "roofs {roofs}, floors {floors} of 80 clouds"
        );
    }
}
