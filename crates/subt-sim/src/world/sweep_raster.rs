//! Every ray of an organized lidar sweep (rings x columns round the sensor's z axis) cast at
//! once, by *rasterizing* the triangles into the sweep's (ring, column) grid instead of
//! tracing each ray through the BVH: the answers of [`World::cast_ray`] (the same nearest
//! triangle, its distance to ~1e-15 relative), at a fraction of the cost.
//!
//! Per sweep, the world's triangle clusters (`raster_clusters.rs`: runs of at most 16 nearby
//! triangles with their box) are visited group by group (16 neighbouring clusters and their
//! box): the groups within range nearest first (to within one of 256 distance buckets: a
//! counting sort), in each its clusters within range nearest first; a group or a cluster whose
//! every candidate beam (from its box's angular bounds) already hit something nearer than the
//! box is skipped (a group whole: on simple_tunnel_02, where 78 % of the clusters in range were
//! each skipped one by one, 7 % fewer instructions per sweep). The others' corners
//! are moved into the sensor frame (`p = R^T (A - o)`) with their directions, once per
//! cluster (a corner is shared by several of its triangles). Each triangle's conservative
//! elevation bounds pick its rings, then its azimuth bounds (from its corners' azimuths,
//! computed only for corners of triangles with rings) the candidate columns. In a cluster
//! whose box is clear of the sensor's z axis (nearly all), no triangle can hold a pole or
//! pass an edge through the sensor, so its elevation bounds are its corners' widened by the
//! bulge of its widest edge ([`clear_elevation_bounds`]), all of the cluster's first, the
//! triangles with rings listed without a branch (whether a triangle meets a ring is a coin
//! toss), and only then drawn from the list; elsewhere [`elevation_bounds`] tests the poles.
//! (A test of the beams' depths against the triangle's plane culled 0-3 % of the triangles
//! and cost more than it saved; a cluster-wide bulge from its longest edge let too many
//! through.) Each candidate beam `d` is tested against the three planes through the sensor
//! and an edge: with `n_ab = a x b` (and cyclically), `d` goes through the triangle iff
//! `d . n_ab`, `d . n_bc`, `d . n_ca` all have the sign of `det = a . (b x c)`, and then it
//! meets it at
//! `t = det / (d . n_ab + d . n_bc + d . n_ca)` (the sum is `d . n` for the triangle's normal
//! `n = (b - a) x (c - a)`). The three products are the barycentric coordinates up to one
//! factor, so the same tolerance as the ray-triangle test of [`World::cast_ray`]
//! (`BARYCENTRIC_TOLERANCE`) lets a beam through a shared edge hit both sides. The depth
//! buffer keeps the nearest `t` per beam (starting just beyond the range, so one comparison
//! also keeps a hit within range), so the order of the visits and the skips change the cost
//! only, never the answer.

use super::raster_clusters::{BoxM, Group, CLUSTER_VERTICES, GROUP_CLUSTERS, LEAF_TRIANGLES};
use super::world_mesh::BARYCENTRIC_TOLERANCE;
use super::World;
use crate::error::SimError;

/// An organized sweep's beams and its depth buffer, built once per sensor.
#[derive(Debug, Clone)]
pub struct SweepRaster {
    columns: usize,
    /// Beam directions in the sensor frame, ring after ring: `[cos e cos a, cos e sin a,
    /// sin e]` with `a = col * 2 pi / columns`.
    directions_sensor: Vec<[f64; 3]>,
    /// `sin` of each ring's elevation (ascending), and its `cos`.
    ring_sin: Vec<f64>,
    ring_cos: Vec<f64>,
    /// `ring_sin` and one `INFINITY` after it (where [`SweepRaster::rings_within`]'s count
    /// stops without a bounds test).
    ring_sin_stop: Vec<f64>,
    /// Per bucket of the sine's range `[-1, 1]`, the rings whose sine lies below the
    /// bucket's start (less a margin): where [`SweepRaster::rings_within`] starts counting.
    rings_below_bucket: Vec<u32>,
    /// Clusters within range and their distance, nearest first to within a bucket (reused
    /// per sweep), and the unordered list it is built from.
    order: Vec<(f64, u32)>,
    in_range: Vec<(f64, u32)>,
    /// `cos` and `sin` of each column's azimuth.
    column_cos: Vec<f64>,
    column_sin: Vec<f64>,
    /// Nearest hit per beam, m (`INFINITY`: none within range), after [`SweepRaster::cast`].
    depth_m: Vec<f64>,
    /// `columns / 2 pi` and `2 columns` (as f64), for [`SweepRaster::columns_within`].
    columns_per_rad: f64,
    two_turns_columns: f64,
}

impl SweepRaster {
    /// Beams at `ring_elevations_rad` (ascending, within +-pi/2) times `columns` azimuths
    /// spread evenly over the full turn, the first along the sensor's x axis.
    pub fn new(ring_elevations_rad: Vec<f64>, columns: usize) -> Result<Self, SimError> {
        if ring_elevations_rad.is_empty() || columns == 0 {
            return Err(SimError::bad(
                "sweep",
                format!(
                    "needs at least one ring and one column, got {} x {columns}",
                    ring_elevations_rad.len()
                ),
            ));
        }
        if ring_elevations_rad.len() > usize::from(u16::MAX) {
            // a cluster's first pass keeps each triangle's rings as u16
            return Err(SimError::bad(
                "sweep.ring_elevations_rad",
                format!("at most {} rings, got {}", u16::MAX, ring_elevations_rad.len()),
            ));
        }
        let half_pi = std::f64::consts::FRAC_PI_2;
        let ordered = ring_elevations_rad.windows(2).all(|w| w[0] <= w[1]);
        let in_range = ring_elevations_rad
            .iter()
            .all(|e| e.is_finite() && e.abs() <= half_pi + 1e-12);
        if !(ordered && in_range) {
            return Err(SimError::bad(
                "sweep.ring_elevations_rad",
                format!("must be ascending and within +-pi/2, got {ring_elevations_rad:?}"),
            ));
        }
        let (ring_sin, ring_cos): (Vec<f64>, Vec<f64>) =
            ring_elevations_rad.iter().map(|e| e.sin_cos()).unzip();
        let (column_sin, column_cos): (Vec<f64>, Vec<f64>) = (0..columns)
            .map(|col| column_azimuth_rad(col, columns).sin_cos())
            .unzip();
        let directions_sensor: Vec<[f64; 3]> = ring_sin
            .iter()
            .zip(&ring_cos)
            .flat_map(|(&se, &ce)| {
                column_cos
                    .iter()
                    .zip(&column_sin)
                    .map(move |(&ca, &sa)| beam_direction(se, ce, ca, sa))
            })
            .collect();
        let n = directions_sensor.len();
        Ok(SweepRaster {
            rings_below_bucket: rings_below_buckets(&ring_sin),
            ring_sin_stop: ring_sin.iter().copied().chain([f64::INFINITY]).collect(),
            ring_sin,
            ring_cos,
            order: Vec::new(),
            in_range: Vec::new(),
            column_cos,
            column_sin,
            columns,
            directions_sensor,
            depth_m: vec![f64::INFINITY; n],
            columns_per_rad: columns as f64 / std::f64::consts::TAU,
            two_turns_columns: 2.0 * columns as f64,
        })
    }

    /// Beam directions in the sensor frame, ring after ring (unit vectors).
    pub fn directions_sensor(&self) -> &[[f64; 3]] {
        &self.directions_sensor
    }

    /// Calls `f(direction, distance)` for every beam in order with the last
    /// [`SweepRaster::cast`]'s distance; the directions are those of
    /// [`SweepRaster::directions_sensor`] made again from each ring's and column's sine and
    /// cosine (the same bits) instead of read, so a pass over the beams reads a third of the
    /// memory.
    #[inline]
    pub fn for_each_beam(&self, mut f: impl FnMut([f64; 3], f64)) {
        let rows = self.depth_m.chunks_exact(self.columns);
        for ((&se, &ce), depth) in self.ring_sin.iter().zip(&self.ring_cos).zip(rows) {
            for ((&ca, &sa), &t) in self.column_cos.iter().zip(&self.column_sin).zip(depth) {
                f(beam_direction(se, ce, ca, sa), t);
            }
        }
    }

    /// The last [`SweepRaster::cast`]'s distances, ring after ring, to be turned into ranges in
    /// place (a sensor's noise) before [`SweepRaster::for_each_beam`] reads them.
    pub fn depths_mut(&mut self) -> &mut [f64] {
        &mut self.depth_m
    }

    /// Each beam's point `t d` (sensor frame, f32) from its distance `t` of
    /// [`SweepRaster::depths_mut`] (`NaN` where `t` is not finite), ring after ring, into the
    /// first `rings x columns` of `out`: the products of [`SweepRaster::for_each_beam`]'s
    /// directions, in one loop per ring without a call (compiled for AVX2 too, like
    /// [`SweepRaster::cast`]: a third of the instructions, the same bits).
    pub fn points_into(&self, out: &mut [[f32; 3]]) {
        #[cfg(target_arch = "x86_64")]
        if subt_core::cpu::has_avx2_set() {
            // SAFETY: the CPU has every feature the function is compiled for (`has_avx2_set`).
            unsafe { self.points_into_avx2(out) };
            return;
        }
        self.points_into_portable(out);
    }

    /// [`SweepRaster::points_into`] compiled for AVX2 (and BMI1/2, LZCNT, POPCNT; not FMA).
    ///
    /// # Safety
    /// The CPU must have those features.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    unsafe fn points_into_avx2(&self, out: &mut [[f32; 3]]) {
        self.points_into_portable(out);
    }

    /// The body of [`SweepRaster::points_into`], inlined into each of its compilations.
    #[inline(always)]
    fn points_into_portable(&self, out: &mut [[f32; 3]]) {
        let rows = self.depth_m.chunks_exact(self.columns);
        let out_rows = out.chunks_exact_mut(self.columns);
        for (((&se, &ce), depth), out) in self.ring_sin.iter().zip(&self.ring_cos).zip(rows).zip(out_rows) {
            let n = self.columns;
            let (cos_a, sin_a, depth, out) = (
                &self.column_cos[..n],
                &self.column_sin[..n],
                &depth[..n],
                &mut out[..n],
            );
            for j in 0..n {
                let t = depth[j];
                let d = beam_direction(se, ce, cos_a[j], sin_a[j]);
                out[j] = if t.is_finite() {
                    [(t * d[0]) as f32, (t * d[1]) as f32, (t * d[2]) as f32]
                } else {
                    [f32::NAN; 3]
                };
            }
        }
    }

    /// Casts every beam from `origin_world_m` with the sensor's axes `r_world_sensor` (its
    /// columns are the sensor's x, y, z in the world frame) up to `max_range_m`; returns the
    /// distance per beam, ring after ring, `INFINITY` where nothing is hit within range (the
    /// answers of [`World::cast_ray`] along the rotated directions). Does not allocate.
    ///
    /// On an x86-64 CPU with AVX2 (detected at run time) the same code is compiled for it
    /// (4 lanes instead of 2, bit-manipulation instructions; no FMA, so every result has the
    /// same bits: a test compares the two): 8-11 % less time per sweep on the SubT meshes.
    pub fn cast(
        &mut self,
        world: &World,
        origin_world_m: [f64; 3],
        r_world_sensor: &[[f64; 3]; 3],
        max_range_m: f64,
    ) -> &[f64] {
        #[cfg(target_arch = "x86_64")]
        if subt_core::cpu::has_avx2_set() {
            // SAFETY: the CPU has every feature the function is compiled for (`has_avx2_set`).
            unsafe { self.cast_avx2(world, origin_world_m, r_world_sensor, max_range_m) };
            return &self.depth_m;
        }
        self.cast_portable(world, origin_world_m, r_world_sensor, max_range_m);
        &self.depth_m
    }

    /// [`SweepRaster::cast`] compiled for AVX2 (and BMI1/2, LZCNT, POPCNT; not FMA).
    ///
    /// # Safety
    /// The CPU must have those features.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    unsafe fn cast_avx2(
        &mut self,
        world: &World,
        origin_world_m: [f64; 3],
        r_world_sensor: &[[f64; 3]; 3],
        max_range_m: f64,
    ) {
        self.cast_portable(world, origin_world_m, r_world_sensor, max_range_m);
    }

    /// The body of [`SweepRaster::cast`], inlined into each of its compilations.
    #[inline(always)]
    fn cast_portable(
        &mut self,
        world: &World,
        origin_world_m: [f64; 3],
        r_world_sensor: &[[f64; 3]; 3],
        max_range_m: f64,
    ) {
        if max_range_m.is_nan() || max_range_m <= 0.0 {
            self.depth_m.fill(f64::INFINITY);
            return;
        }
        // the buffer starts just beyond the range, so that a beam's one test `t < best` also
        // keeps it within range; what is left there is turned into INFINITY at the end
        let unset = if max_range_m.is_finite() {
            f64::from_bits(max_range_m.to_bits() + 1)
        } else {
            max_range_m
        };
        self.depth_m.fill(unset);
        let (r, o) = (r_world_sensor, origin_world_m);
        let clusters = world.raster_clusters();
        // a bit per corner of a cluster in a u64, a ring index in a u16
        const _: () = assert!(CLUSTER_VERTICES <= 64);
        let mut corners_seen = [Corner::seen([0.0; 3]); CLUSTER_VERTICES];
        // nearest group first, so that far ones are found hidden behind near walls
        self.order_groups(&clusters.groups, origin_world_m, max_range_m);
        for k in 0..self.order.len() {
            let (group_near_m, g) = self.order[k];
            let group = &clusters.groups[g as usize];
            if self.visible(r, o, &group.bounds, group_near_m).is_none() {
                continue; // every beam that could reach the group already hit nearer
            }
            // its clusters within range, nearest first (at most GROUP_CLUSTERS: a sort in place)
            let mut near = [(0.0, 0); GROUP_CLUSTERS];
            let mut count = 0;
            for i in group.start..group.end {
                let d = clusters.clusters[i as usize].bounds.distance_m(origin_world_m);
                if d <= max_range_m {
                    near[count] = (d, i);
                    count += 1;
                }
            }
            let near = &mut near[..count];
            near.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
            for &(near_m, i) in near.iter() {
                let cl = &clusters.clusters[i as usize];
                let Some(clear_of_axis) = self.visible(r, o, &cl.bounds, near_m) else {
                    continue; // likewise for the cluster
                };
                let world_corners =
                    &clusters.vertices_m[cl.vertices_start as usize..cl.vertices_end as usize];
                for (k, w) in world_corners.iter().enumerate() {
                    corners_seen[k] = Corner::seen(to_sensor(r, o, *w));
                }
                let triangles = &clusters.triangles[cl.start as usize..cl.end as usize];
                self.draw_cluster(triangles, &mut corners_seen[..world_corners.len()], clear_of_axis);
            }
        }
        for d in &mut self.depth_m {
            if *d == unset {
                *d = f64::INFINITY;
            }
        }
    }

    /// The groups within `max_range_m` of `origin_world_m` into [`SweepRaster::order`] with
    /// their distance, nearest first to within one of 256 distance buckets (a counting sort:
    /// the order only changes what is skipped).
    #[inline(always)]
    fn order_groups(&mut self, groups: &[Group], origin_world_m: [f64; 3], max_range_m: f64) {
        self.in_range.clear();
        let mut far_m: f64 = 0.0;
        for (i, g) in groups.iter().enumerate() {
            let d = g.bounds.distance_m(origin_world_m);
            if d <= max_range_m {
                self.in_range.push((d, i as u32));
                far_m = far_m.max(d);
            }
        }
        const BUCKETS: usize = 256;
        let per_m = (BUCKETS - 1) as f64 / far_m.max(1e-9);
        let bucket = |d: f64| (d * per_m) as usize; // d in [0, far]: 0..=BUCKETS - 1
        let mut start = [0u32; BUCKETS + 1];
        for &(d, _) in &self.in_range {
            start[bucket(d) + 1] += 1;
        }
        for b in 0..BUCKETS {
            start[b + 1] += start[b];
        }
        self.order.clear();
        self.order.resize(self.in_range.len(), (0.0, 0));
        for &(d, i) in &self.in_range {
            let b = bucket(d);
            self.order[start[b] as usize] = (d, i);
            start[b] += 1;
        }
    }

    /// `None` if every beam that could reach the box (world frame; `near_m` its distance
    /// from the sensor) already hit something nearer, else whether the box is clear of the
    /// sensor's z axis ([`box_bounds`]).
    #[inline(always)]
    fn visible(&self, r: &[[f64; 3]; 3], o: [f64; 3], b: &BoxM, near_m: f64) -> Option<bool> {
        let (lo, hi) = sensor_box(r, o, b.lo_m, b.hi_m);
        let (bounds, clear_of_axis) = box_bounds(lo, hi);
        let (rings, cols) = self.candidates(bounds);
        self.any_beyond(rings, cols, near_m).then_some(clear_of_axis)
    }

    /// Rasterizes a cluster's `triangles` (indices into `corners_seen`, its corners as seen
    /// from the sensor, azimuths not yet found).
    #[inline(always)]
    fn draw_cluster(&mut self, triangles: &[[u8; 3]], corners_seen: &mut [Corner], clear_of_axis: bool) {
        if !clear_of_axis {
            for c in corners_seen.iter_mut() {
                c.find_azimuth();
            }
            for &tri in triangles {
                self.rasterize_near(tri.map(|k| &corners_seen[usize::from(k)]));
            }
            return;
        }
        // every triangle's rings first (no pole or edge tests: see `clear_elevation_bounds`),
        // the triangles with any listed without a branch (whether a triangle has any is as
        // good as a coin toss: a branch on it was mispredicted half the time); then only their
        // corners get an azimuth, and they are drawn
        let mut drawn = [(0u8, 0u16, 0u16); LEAF_TRIANGLES];
        let mut count = 0;
        let mut used = 0u64;
        for (t, &[i, j, k]) in triangles.iter().enumerate() {
            let seen = [
                &corners_seen[usize::from(i)],
                &corners_seen[usize::from(j)],
                &corners_seen[usize::from(k)],
            ];
            let within = self.rings_within(clear_elevation_bounds(seen));
            let any = !within.is_empty();
            drawn[count] = (t as u8, within.start as u16, within.end as u16);
            count += usize::from(any);
            used |= ((1 << i) | (1 << j) | (1 << k)) & u64::from(any).wrapping_neg();
        }
        while used != 0 {
            let k = used.trailing_zeros() as usize;
            used &= used - 1;
            corners_seen[k].find_azimuth();
        }
        for &(t, first, end) in &drawn[..count] {
            let tri = triangles[usize::from(t)];
            let [i, j, k] = [usize::from(tri[0]), usize::from(tri[1]), usize::from(tri[2])];
            let seen = [&corners_seen[i], &corners_seen[j], &corners_seen[k]];
            self.fill(seen, usize::from(first)..usize::from(end), true);
        }
    }

    /// Rasterizes one triangle (its corners as seen from the sensor) of a cluster whose box
    /// is not clear of the sensor's z axis (see [`box_bounds`]).
    #[inline(always)]
    fn rasterize_near(&mut self, corners: [&Corner; 3]) {
        let [a, b, c] = [corners[0].p, corners[1].p, corners[2].p];
        // elevation first: most triangles that miss the rings are dropped before the edge
        // planes are built
        let det = dot(a, cross(b, c));
        let sg = det.signum();
        let mz = [cross_z(a, b) * sg, cross_z(b, c) * sg, cross_z(c, a) * sg];
        let (sin_elevation, azimuth_known) = elevation_bounds(corners, mz);
        let rings = self.rings_within(sin_elevation);
        if !rings.is_empty() {
            self.fill(corners, rings, azimuth_known);
        }
    }

    /// Rasterizes one triangle into the beams of `rings` (those its elevation bounds allow),
    /// bounding the columns by its corners' azimuths if `azimuth_known`.
    #[inline(always)]
    fn fill(&mut self, corners: [&Corner; 3], rings: std::ops::Range<usize>, azimuth_known: bool) {
        let [a, b, c] = [corners[0].p, corners[1].p, corners[2].p];
        let n_bc = cross(b, c);
        let det = dot(a, n_bc);
        if det.is_nan() || det.abs() <= 1e-300 {
            return; // the sensor lies in the triangle's plane: seen edge-on
        }
        let sg = det.signum();
        let (n_ab, n_ca) = (cross(a, b), cross(c, a));
        let (m1, m2, m3) = (scale(n_ab, sg), scale(n_bc, sg), scale(n_ca, sg));
        let abs_det = det.abs();
        let cols = self.columns_within(if azimuth_known {
            azimuth_of_corners([
                corners[0].azimuth_rad,
                corners[1].azimuth_rad,
                corners[2].azimuth_rad,
            ])
        } else {
            None
        });
        for ring in rings {
            let row = ring * self.columns;
            let (se, ce) = (self.ring_sin[ring], self.ring_cos[ring]);
            // s_i = d . m_i with d = (ce cos a, ce sin a, se): per column two products
            let p = [ce * m1[0], ce * m2[0], ce * m3[0]];
            let q = [ce * m1[1], ce * m2[1], ce * m3[1]];
            let r = [se * m1[2], se * m2[2], se * m3[2]];
            let [(lo, hi), (lo2, hi2)] = cols.ranges(self.columns);
            self.fill_run(row, lo, hi, [p, q, r], abs_det);
            if hi2 > lo2 {
                self.fill_run(row, lo2, hi2, [p, q, r], abs_det);
            }
        }
    }

    /// The beams of ring row `row`, columns `lo..hi`, against one triangle: `pqr` the edge
    /// planes' coefficients for the ring (`s_i = cos a p_i + sin a q_i + r_i`).
    #[inline(always)]
    fn fill_run(&mut self, row: usize, lo: usize, hi: usize, pqr: [[f64; 3]; 3], abs_det: f64) {
        let depth = &mut self.depth_m[row + lo..row + hi];
        fill_beams(
            depth,
            &self.column_cos[lo..hi],
            &self.column_sin[lo..hi],
            pqr,
            abs_det,
        );
    }

    /// Whether any beam of the region has no hit nearer than `near_m` yet.
    #[inline(always)]
    fn any_beyond(&self, rings: std::ops::Range<usize>, cols: ColumnSpan, near_m: f64) -> bool {
        let [(lo, hi), (lo2, hi2)] = cols.ranges(self.columns);
        for ring in rings {
            let row = ring * self.columns;
            if any_at_least(&self.depth_m[row + lo..row + hi], near_m)
                || any_at_least(&self.depth_m[row + lo2..row + hi2], near_m)
            {
                return true;
            }
        }
        false
    }

    /// The rings and the column span whose beams can meet a shape with these bounds.
    #[inline(always)]
    fn candidates(&self, b: AngularBounds) -> (std::ops::Range<usize>, ColumnSpan) {
        (
            self.rings_within(b.sin_elevation),
            self.columns_within(b.azimuth_rad),
        )
    }

    /// The rings whose elevation's sine lies in `[lo, hi]` (with a margin). The sines
    /// ascend, so the counts below each bound are its partition points: from the count below
    /// the bound's bucket, counted on over the ring or two inside it.
    #[inline(always)]
    fn rings_within(&self, (lo, hi): (f64, f64)) -> std::ops::Range<usize> {
        const MARGIN: f64 = 1e-9;
        let (lo, hi) = (lo - MARGIN, hi + MARGIN);
        let start = |x: f64| {
            // clamped into [-1, 1] (NaN: -1), so the bucket is 0..=2048 (the table's length
            // less one); the margin of the buckets covers the rounding here
            let x = if x > -1.0 { x } else { -1.0 };
            let x = if x < 1.0 { x } else { 1.0 };
            let b = (x + 1.0) * RING_BUCKETS_PER_UNIT;
            // SAFETY: `x` is in [-1, 1] (not NaN), so `b` is in [0, 2048]: an exact `u32`
            // (the saturating `as` spent its checks on every triangle's two bounds)
            let b = unsafe { b.to_int_unchecked::<u32>() } as usize;
            self.rings_below_bucket[b] as usize
        };
        // past the last ring only by a bound above every sine (NaN stays NaN: no ring)
        let hi = if hi > 2.0 { 2.0 } else { hi };
        let sines = &self.ring_sin_stop;
        // a bucket holds at most a ring or two: the loops stop at the table's INFINITY
        let mut first = start(lo);
        while sines[first] < lo {
            first += 1;
        }
        let mut end = start(hi);
        while sines[end] <= hi {
            end += 1;
        }
        first..end
    }

    /// The columns whose azimuth lies in the unwrapped span (with a margin), all if `None`.
    #[inline(always)]
    fn columns_within(&self, azimuth_rad: Option<(f64, f64)>) -> ColumnSpan {
        const MARGIN: f64 = 1e-9;
        let Some((lo, hi)) = azimuth_rad else {
            return ColumnSpan::All;
        };
        // lo > -3 pi: shifted by 2 turns, `as` truncates toward zero like floor. The columns
        // `k` with `y_lo - EPS < k <= y_hi + EPS` (`y` the bound in columns): `EPS` is far above
        // the rounding of `y` and of the columns' azimuths, far below a column
        const EPS: f64 = 1e-6;
        let n = self.columns as i64;
        let (per_rad, two_turns) = (self.columns_per_rad, self.two_turns_columns);
        let first = ((lo - MARGIN) * per_rad - EPS + two_turns) as i64 - 2 * n + 1;
        let last = ((hi + MARGIN) * per_rad + EPS + two_turns) as i64 - 2 * n;
        if last - first + 1 >= n {
            ColumnSpan::All
        } else {
            // `first` is within a turn below 0 or above (the azimuths are within [-2 pi, pi]):
            // one turn added without a branch, not `rem_euclid`'s integer division (one per
            // triangle drawn, tens of cycles each), unless it is not
            let wrapped = first + n * i64::from(first < 0);
            let start = if (0..n).contains(&wrapped) {
                wrapped
            } else {
                first.rem_euclid(n)
            };
            ColumnSpan::Span {
                first: start as usize,
                count: (last - first + 1) as usize,
            }
        }
    }
}

/// Whether any of `depth` is at least `near_m`: eight at a time without a branch (vector
/// compares), stopping after the first block that has one.
#[inline(always)]
fn any_at_least(depth: &[f64], near_m: f64) -> bool {
    let mut blocks = depth.chunks_exact(8);
    for b in blocks.by_ref() {
        if b.iter().fold(false, |any, &d| any | (d >= near_m)) {
            return true;
        }
    }
    blocks.remainder().iter().any(|&d| d >= near_m)
}

/// [`SweepRaster::fill_run`]'s loop: the beams of `depth` (their columns' azimuth cosines
/// `cos_a` and sines `sin_a`) against one triangle. Its own slices, so the compiler knows
/// they do not overlap (no test of that per run).
#[inline(always)]
fn fill_beams(depth: &mut [f64], cos_a: &[f64], sin_a: &[f64], [p, q, r]: [[f64; 3]; 3], abs_det: f64) {
    // indexed over three slices of one length: no bounds checks, several lanes a time
    let n = depth.len();
    let (cos_a, sin_a, depth) = (&cos_a[..n], &sin_a[..n], &mut depth[..n]);
    for j in 0..n {
        let (ca, sa) = (cos_a[j], sin_a[j]);
        let s1 = ca * p[0] + sa * q[0] + r[0];
        let s2 = ca * p[1] + sa * q[1] + r[1];
        let s3 = ca * p[2] + sa * q[2] + r[2];
        let sum = s1 + s2 + s3;
        let lim = -BARYCENTRIC_TOLERANCE * sum;
        let t = abs_det / sum;
        // all three at least `lim` (a NaN among them makes `sum` NaN: no hit)
        let least = fast_min(fast_min(s1, s2), s3);
        let hit = (sum > 0.0) & (least >= lim);
        let best = depth[j];
        depth[j] = if hit & (t < best) { t } else { best };
    }
}

/// Buckets of [`SweepRaster::rings_within`]'s table per unit of the sine (2048 over
/// `[-1, 1]`: a bucket is far narrower than the rings' spacing, so a bound's count moves on
/// by a ring or two at most).
const RING_BUCKETS_PER_UNIT: f64 = 1024.0;

/// The table of [`SweepRaster::rings_within`]: per bucket `b`, the number of rings whose sine
/// is below `b / RING_BUCKETS_PER_UNIT - 1 - 1e-9` (ascending sines), so it never counts a
/// ring at or above a bound that falls in the bucket.
fn rings_below_buckets(ring_sin: &[f64]) -> Vec<u32> {
    let buckets = (2.0 * RING_BUCKETS_PER_UNIT) as usize + 1;
    (0..buckets)
        .map(|b| {
            let start = b as f64 / RING_BUCKETS_PER_UNIT - 1.0 - 1e-9;
            ring_sin.partition_point(|&x| x < start) as u32
        })
        .collect()
}

/// Azimuth of column `col` of `columns`, rad (counter-clockwise from the sensor's x).
pub(crate) fn column_azimuth_rad(col: usize, columns: usize) -> f64 {
    col as f64 * std::f64::consts::TAU / columns as f64
}

/// Columns `first, first + 1, ...` (`count` of them, wrapping past the last), or all.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ColumnSpan {
    All,
    Span { first: usize, count: usize },
}

impl ColumnSpan {
    /// The span as two contiguous index ranges `[lo, hi)`, the second empty unless the span
    /// wraps past the last column.
    #[inline(always)]
    fn ranges(self, columns: usize) -> [(usize, usize); 2] {
        match self {
            ColumnSpan::All => [(0, columns), (0, 0)],
            ColumnSpan::Span { first, count } if first + count <= columns => [(first, first + count), (0, 0)],
            ColumnSpan::Span { first, count } => [(first, columns), (0, first + count - columns)],
        }
    }

    /// The non-empty ones of [`ColumnSpan::ranges`].
    #[cfg(test)]
    fn segments(self, columns: usize) -> impl Iterator<Item = (usize, usize)> {
        self.ranges(columns).into_iter().filter(|(lo, hi)| hi > lo)
    }
}

/// Where a shape can lie as seen from the sensor: the sine of the elevation `(min, max)`
/// and the azimuth `(min, max)` (unwrapped: `min` may be negative, `max - min < 2 pi`;
/// `None` = all round).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AngularBounds {
    pub sin_elevation: (f64, f64),
    pub azimuth_rad: Option<(f64, f64)>,
}

const FULL: AngularBounds = AngularBounds {
    sin_elevation: (-1.0, 1.0),
    azimuth_rad: None,
};

/// The azimuth span `(min, max)` of directions `az` (rad) known to lie within less than half
/// a turn of each other, unwrapped round the first and widened by the error of
/// [`fast_atan2`] that computed them.
#[inline(always)]
fn azimuth_span(az: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0_f64, 0.0_f64);
    for a in &az[1..] {
        let d = wrap_pi(a - az[0]);
        lo = fast_min(lo, d);
        hi = fast_max(hi, d);
    }
    (
        az[0] + lo - 2.0 * FAST_ATAN2_ERROR_RAD,
        az[0] + hi + 2.0 * FAST_ATAN2_ERROR_RAD,
    )
}

/// Bound on `|fast_atan2(y, x) - y.atan2(x)|`, rad (the polynomial's error is below 1e-5;
/// checked by a test).
const FAST_ATAN2_ERROR_RAD: f64 = 2e-5;

/// `atan2` to within [`FAST_ATAN2_ERROR_RAD`] (a degree-11 odd polynomial for the arctangent
/// on [0, 1], then the octant): the bounds only need to be conservative, and libm's `atan2`
/// was a fifth of a sweep's cost.
#[inline(always)]
fn fast_atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = if ay < ax { (ay, ax) } else { (ax, ay) };
    if hi.is_nan() || hi <= 0.0 {
        return 0.0;
    }
    let a = lo / hi;
    let s = a * a;
    let mut r = (((((-0.011_721_20 * s + 0.052_653_32) * s - 0.116_432_87) * s + 0.193_543_46) * s
        - 0.332_623_47)
        * s
        + 0.999_977_26)
        * a;
    if ay > ax {
        r = FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 {
        -r
    } else {
        r
    }
}

/// `x` wrapped into `[-pi, pi]`, for `x` in `[-2 pi, 2 pi]` (a difference of two `atan2`s).
#[inline(always)]
fn wrap_pi(x: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if x > PI {
        x - TAU
    } else if x < -PI {
        x + TAU
    } else {
        x
    }
}

/// The sensor-frame axis-aligned box `(lo, hi)` round the world box `lo_m..hi_m` (centre
/// moved, half-extents through `|R^T|`), widened by a nanometre for the rounding.
#[inline(always)]
fn sensor_box(r: &[[f64; 3]; 3], o: [f64; 3], lo_m: [f64; 3], hi_m: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let mid = |k: usize| 0.5 * (lo_m[k] + hi_m[k]);
    let centre = to_sensor(r, o, [mid(0), mid(1), mid(2)]);
    let h = [
        0.5 * (hi_m[0] - lo_m[0]),
        0.5 * (hi_m[1] - lo_m[1]),
        0.5 * (hi_m[2] - lo_m[2]),
    ];
    let half = |j: usize| r[0][j].abs() * h[0] + r[1][j].abs() * h[1] + r[2][j].abs() * h[2] + 1e-9;
    let half = [half(0), half(1), half(2)];
    (
        [centre[0] - half[0], centre[1] - half[1], centre[2] - half[2]],
        [centre[0] + half[0], centre[1] + half[1], centre[2] + half[2]],
    )
}

/// Conservative angular bounds of the points of a sensor-frame axis-aligned box `lo..hi`,
/// whose elevation extremes lie at its top or bottom face's nearest or farthest horizontal
/// distance; and whether the box holds no point of the sensor's z axis (its horizontal gap
/// from the axis, squared, above 1e-12 of its farthest corner's squared distance: by far more
/// than the corners' on-axis test and the rounding), so that none of its triangles holds a
/// pole or has a corner on the axis or an edge through the sensor, and
/// [`clear_elevation_bounds`] bounds them.
#[inline(always)]
fn box_bounds(lo: [f64; 3], hi: [f64; 3]) -> (AngularBounds, bool) {
    let gap = |l: f64, h: f64| l.max(-h).max(0.0);
    let (gx, gy) = (gap(lo[0], hi[0]), gap(lo[1], hi[1]));
    let near2 = gx * gx + gy * gy;
    let fx = lo[0].abs().max(hi[0].abs());
    let fy = lo[1].abs().max(hi[1].abs());
    let far2 = fx * fx + fy * fy;
    let fz = lo[2].abs().max(hi[2].abs());
    let clear_of_axis = near2 > 1e-12 * (far2 + fz * fz);
    let sin_el = |z: f64, rho2: f64| if z == 0.0 { 0.0 } else { z / (z * z + rho2).sqrt() };
    let top = sin_el(hi[2], if hi[2] >= 0.0 { near2 } else { far2 });
    let bottom = sin_el(lo[2], if lo[2] <= 0.0 { near2 } else { far2 });
    let sin_elevation = (bottom - 1e-12, top + 1e-12);
    if near2.is_nan() || near2 <= 0.0 {
        let bounds = AngularBounds {
            sin_elevation,
            azimuth_rad: None, // the box straddles the z axis
        };
        return (bounds, false);
    }
    // spelt out: `array::map` is not inlined into the AVX2 compilation
    let az = [
        fast_atan2(lo[1], lo[0]),
        fast_atan2(lo[1], hi[0]),
        fast_atan2(hi[1], lo[0]),
        fast_atan2(hi[1], hi[0]),
    ];
    let bounds = AngularBounds {
        sin_elevation,
        azimuth_rad: Some(azimuth_span(&az)),
    };
    (bounds, clear_of_axis)
}

/// A triangle corner as seen from the sensor: its position `p` (relative to the sensor,
/// sensor frame), its distance, its direction (unit), its azimuth ([`fast_atan2`]), and
/// whether it lies on the z axis (no azimuth).
#[derive(Debug, Clone, Copy)]
struct Corner {
    p: [f64; 3],
    len: f64,
    u: [f64; 3],
    azimuth_rad: f64,
    on_axis: bool,
}

impl Corner {
    #[inline(always)]
    fn seen(p: [f64; 3]) -> Self {
        let len = norm(p);
        Corner {
            p,
            len,
            u: scale(p, 1.0 / len),
            azimuth_rad: f64::NAN,
            on_axis: p[0] * p[0] + p[1] * p[1] <= 1e-18 * len * len,
        }
    }

    /// Sets the azimuth (left `NaN` by [`Corner::seen`]: only corners of triangles that can
    /// meet a ring need it).
    #[inline(always)]
    fn find_azimuth(&mut self) {
        self.azimuth_rad = fast_atan2(self.p[1], self.p[0]);
    }
}

/// Conservative elevation bounds of the triangle with corners `p` (see [`Corner`]; `mz` the
/// z components of the planes through the sensor and each edge, `p[0] x p[1]`,
/// `p[1] x p[2]`, `p[2] x p[0]`, each times the sign of `det`). Seen from the sensor, the triangle is a
/// spherical triangle whose edges are great-circle arcs, each shorter than pi, inside an open
/// hemisphere.
/// - It holds the pole `+z` iff the beam `+z` passes all three edge tests (`m_i . z >= 0`),
///   `-z` likewise; tested with a margin, so a pole on an edge counts as held.
/// - Elevation: the unit vector's z along an arc of angle `theta` is a sinusoid of amplitude
///   at most 1, so it exceeds the larger endpoint value by at most `1 - cos(theta / 2)`; the
///   z extremes of a spherical triangle lie on its edges except at a pole it holds.
/// - Azimuth: along an arc that does not cross the z axis the azimuth is monotonic (the arc's
///   projection on the xy plane is part of an ellipse centred on the axis), so unless the
///   triangle holds a pole its azimuths lie between its corners' (unwrapped).
///
/// Returns the elevation part (the sine's `(min, max)`) and whether the azimuth can be
/// bounded from the corners ([`azimuth_of_corners`]: no pole held, no corner on the z axis).
#[inline(always)]
fn elevation_bounds(p: [&Corner; 3], mz: [f64; 3]) -> ((f64, f64), bool) {
    if p.iter().any(|k| k.len.is_nan() || k.len <= 1e-12) {
        return (FULL.sin_elevation, false);
    }
    let u = [p[0].u, p[1].u, p[2].u];
    let cos_min = dot(u[0], u[1]).min(dot(u[1], u[2])).min(dot(u[2], u[0]));
    if cos_min.is_nan() || cos_min <= -1.0 + 1e-12 {
        return (FULL.sin_elevation, false); // the sensor is on an edge
    }
    let margin = 1e-9 * (mz[0].abs() + mz[1].abs() + mz[2].abs());
    let holds_up = mz.iter().all(|&z| z >= -margin);
    let holds_down = mz.iter().all(|&z| z <= margin);
    let (z_lo, z_hi) = clear_elevation_bounds(p);
    let z_lo = if holds_down { -1.0 } else { z_lo };
    let z_hi = if holds_up { 1.0 } else { z_hi };
    let on_axis = p.iter().any(|k| k.on_axis);
    ((z_lo, z_hi), !(holds_up || holds_down || on_axis))
}

/// [`elevation_bounds`] of a triangle known to hold no pole, to have no corner on the z axis
/// and no edge through the sensor (a box clear of the axis, [`box_bounds`]): the corners' elevations widened
/// by the widest edge's bulge.
#[inline(always)]
fn clear_elevation_bounds(p: [&Corner; 3]) -> (f64, f64) {
    let u = [p[0].u, p[1].u, p[2].u];
    let cos_min = fast_min(fast_min(dot(u[0], u[1]), dot(u[1], u[2])), dot(u[2], u[0]));
    // the widest edge bulges most; plus the rounding of the unit vectors, generously
    let bulge = 1.0 - (0.5 * (1.0 + cos_min)).sqrt() + 1e-12;
    (
        fast_min(fast_min(u[0][2], u[1][2]), u[2][2]) - bulge,
        fast_max(fast_max(u[0][2], u[1][2]), u[2][2]) + bulge,
    )
}

/// The azimuth span of a triangle that holds no pole and has no corner on the z axis, from
/// its corners' azimuths `az`; `None` (all round) if an edge passes too near the axis to tell.
#[inline(always)]
fn azimuth_of_corners(az: [f64; 3]) -> Option<(f64, f64)> {
    let near_half_turn = |i: usize, j: usize| wrap_pi(az[j] - az[i]).abs() > std::f64::consts::PI - 1e-3;
    if near_half_turn(0, 1) || near_half_turn(1, 2) || near_half_turn(2, 0) {
        return None;
    }
    Some(azimuth_span(&az))
}

/// A beam's unit direction in the sensor frame from its ring's elevation sine and cosine and
/// its column's azimuth cosine and sine: `[cos e cos a, cos e sin a, sin e]` (one formula for
/// [`SweepRaster::directions_sensor`], [`SweepRaster::for_each_beam`] and
/// [`SweepRaster::points_into`], so they agree to the bit).
#[inline(always)]
fn beam_direction(se: f64, ce: f64, ca: f64, sa: f64) -> [f64; 3] {
    [ce * ca, ce * sa, se]
}

/// `min(a, b)` as one instruction (`b` if either is NaN; `f64::min` also orders NaNs).
#[inline(always)]
fn fast_min(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// `max(a, b)` as one instruction (`b` if either is NaN).
#[inline(always)]
fn fast_max(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// `R^T (p - o)`: a world point in the frame with axes `r` (columns) at `o`.
#[inline(always)]
fn to_sensor(r: &[[f64; 3]; 3], o: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    let q = sub(p, o);
    [
        r[0][0] * q[0] + r[1][0] * q[1] + r[2][0] * q[2],
        r[0][1] * q[0] + r[1][1] * q[1] + r[2][1] * q[2],
        r[0][2] * q[0] + r[1][2] * q[1] + r[2][2] * q[2],
    ]
}

#[inline(always)]
fn sub(p: [f64; 3], q: [f64; 3]) -> [f64; 3] {
    [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
}

#[inline(always)]
fn cross(p: [f64; 3], q: [f64; 3]) -> [f64; 3] {
    [
        p[1] * q[2] - p[2] * q[1],
        p[2] * q[0] - p[0] * q[2],
        p[0] * q[1] - p[1] * q[0],
    ]
}

/// The z component of `p x q`.
#[inline(always)]
fn cross_z(p: [f64; 3], q: [f64; 3]) -> f64 {
    p[0] * q[1] - p[1] * q[0]
}

#[inline(always)]
fn dot(p: [f64; 3], q: [f64; 3]) -> f64 {
    p[0] * q[0] + p[1] * q[1] + p[2] * q[2]
}

#[inline(always)]
fn norm(p: [f64; 3]) -> f64 {
    dot(p, p).sqrt()
}

#[inline(always)]
fn scale(p: [f64; 3], k: f64) -> [f64; 3] {
    [p[0] * k, p[1] * k, p[2] * k]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform samples in [0, 1) from a xorshift64 stream.
    fn xorshift(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Both bounds of a triangle, as `rasterize` takes them.
    fn angular_bounds(p: [[f64; 3]; 3], m: [[f64; 3]; 3]) -> AngularBounds {
        let seen = p.map(|p| {
            let mut c = Corner::seen(p);
            c.find_azimuth();
            c
        });
        let corners = [&seen[0], &seen[1], &seen[2]];
        let (sin_elevation, azimuth_known) = elevation_bounds(corners, m.map(|mi| mi[2]));
        AngularBounds {
            sin_elevation,
            azimuth_rad: if azimuth_known {
                azimuth_of_corners(seen.map(|k| k.azimuth_rad))
            } else {
                None
            },
        }
    }

    #[test]
    fn fast_atan2_is_within_its_bound() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let a = i as f64 * 0.000_031_415_9 - 3.2;
            let r = 1.0 + (i % 7) as f64;
            let (y, x) = (r * a.sin(), r * a.cos());
            worst = worst.max((fast_atan2(y, x) - y.atan2(x)).abs());
        }
        for (y, x) in [
            (0.0, 1.0),
            (0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-2.0, -2.0),
        ] {
            worst = worst.max((fast_atan2(y, x) - f64::atan2(y, x)).abs());
        }
        assert!(worst < 1e-5, "worst error {worst}");
        assert!(worst > 1e-7, "a polynomial this short cannot be exact: {worst}");
        assert_eq!(fast_atan2(0.0, 0.0), 0.0);
    }

    #[test]
    fn rings_within_counts_as_a_scan_of_every_ring_would() {
        // the table's start plus the walk over the bucket against the plain count, on bounds
        // anywhere (ring sines exactly, a hair either side, outside [-1, 1], NaN)
        let evenly = |n: usize, lo: f64, hi: f64| -> Vec<f64> {
            (0..n)
                .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
                .collect()
        };
        let heads = [
            evenly(16, -15.0, 15.0),
            evenly(32, -45.0, 45.0),
            vec![-90.0, -89.999_999, 0.0, 0.0, 90.0],
        ];
        let mut unit = xorshift(0x2545_f491_4f6c_dd1d);
        let mut rnd = move || unit() * 2.4 - 1.2;
        for deg in heads {
            let raster = SweepRaster::new(deg.iter().map(|d| d.to_radians()).collect(), 4).expect("valid");
            let count = |(lo, hi): (f64, f64)| {
                let (lo, hi) = (lo - 1e-9, hi + 1e-9);
                let first = raster.ring_sin.iter().filter(|&&x| x < lo).count();
                let end = raster.ring_sin.iter().filter(|&&x| x <= hi).count();
                first..end
            };
            let mut bounds: Vec<f64> = raster
                .ring_sin
                .iter()
                .flat_map(|&x| [x, x - 1e-9, x + 1e-9, x - 2e-9])
                .collect();
            bounds.extend((0..2000).map(|_| rnd()));
            bounds.extend([f64::NAN, -1.0, 1.0, -2.0, 2.0, f64::INFINITY, f64::NEG_INFINITY]);
            for &lo in &bounds {
                for hi in [lo, lo + 0.03, lo + 0.3, 1.0, f64::NAN] {
                    assert_eq!(
                        raster.rings_within((lo, hi)),
                        count((lo, hi)),
                        "bounds {lo}, {hi}"
                    );
                }
            }
        }
    }

    #[test]
    fn columns_within_are_the_columns_inside_the_span_and_no_more() {
        // random spans (unwrapped, lo in (-3 pi, pi)): every column whose azimuth lies in the
        // span (modulo a turn) is taken, and none more than a micro-column outside it
        let mut unit = xorshift(0x1234_5678_9abc_def1);
        for columns in [16, 1024, 1800] {
            let raster = SweepRaster::new(vec![0.0], columns).expect("valid");
            let per_col = std::f64::consts::TAU / columns as f64;
            for _ in 0..20_000 {
                let lo = -3.0 * std::f64::consts::PI + 3.99 * std::f64::consts::PI * unit();
                // spans of a few columns mostly, some ending exactly on a column
                let mut hi = lo + per_col * 8.0 * unit();
                if unit() < 0.2 {
                    hi = (hi / per_col).round() * per_col;
                }
                let taken: Vec<usize> = match raster.columns_within(Some((lo, hi))) {
                    ColumnSpan::All => (0..columns).collect(),
                    span => span.segments(columns).flat_map(|(a, b)| a..b).collect(),
                };
                for k in 0..columns {
                    let az = column_azimuth_rad(k, columns);
                    // the turn of `az` at or above lo
                    let az = az + ((lo - az) / std::f64::consts::TAU).ceil() * std::f64::consts::TAU;
                    let inside = az <= hi;
                    let near = az <= hi + 1e-6 * per_col || az - std::f64::consts::TAU >= lo - 1e-6 * per_col;
                    let is_taken = taken.contains(&k);
                    assert!(
                        !inside || is_taken,
                        "{columns}: column {k} ({az}) in [{lo}, {hi}] not taken"
                    );
                    assert!(
                        !is_taken || near,
                        "{columns}: column {k} ({az}) taken, outside [{lo}, {hi}]"
                    );
                }
            }
        }
    }

    #[test]
    fn more_rings_than_a_u16_holds_are_refused_by_name() {
        let e = SweepRaster::new(vec![0.0; 65_536], 2).unwrap_err().to_string();
        assert!(
            e.contains("sweep.ring_elevations_rad") && e.contains("65535"),
            "{e}"
        );
        assert!(SweepRaster::new(vec![0.0; 65_535], 2).is_ok());
    }

    #[test]
    fn column_spans_wrap_into_two_segments() {
        let segs: Vec<_> = ColumnSpan::Span { first: 8, count: 4 }.segments(10).collect();
        assert_eq!(segs, vec![(8, 10), (0, 2)]);
        let segs: Vec<_> = ColumnSpan::Span { first: 2, count: 3 }.segments(10).collect();
        assert_eq!(segs, vec![(2, 5)]);
        let segs: Vec<_> = ColumnSpan::All.segments(10).collect();
        assert_eq!(segs, vec![(0, 10)]);
    }

    #[test]
    fn bounds_hold_every_point_of_random_triangles() {
        // sample points inside random triangles round the sensor: each must lie inside the
        // bounds (azimuth modulo a full turn)
        let mut unit = xorshift(0x9e37_79b9_7f4a_7c15);
        let mut rnd = move || unit() * 2.0 - 1.0;
        let mut bounded = 0;
        for _ in 0..4000 {
            let p = [0; 3].map(|_| [rnd() * 3.0, rnd() * 3.0, rnd() * 3.0]);
            let det = dot(p[0], cross(p[1], p[2]));
            let m = [cross(p[0], p[1]), cross(p[1], p[2]), cross(p[2], p[0])].map(|n| scale(n, det.signum()));
            let b = angular_bounds(p, m);
            if b.azimuth_rad.is_some() {
                bounded += 1;
            }
            for _ in 0..50 {
                let (mut w1, mut w2) = ((rnd() + 1.0) / 2.0, (rnd() + 1.0) / 2.0);
                if w1 + w2 > 1.0 {
                    (w1, w2) = (1.0 - w1, 1.0 - w2);
                }
                let q = [0, 1, 2].map(|k| p[0][k] + w1 * (p[1][k] - p[0][k]) + w2 * (p[2][k] - p[0][k]));
                let z = q[2] / norm(q);
                assert!(
                    z >= b.sin_elevation.0 - 1e-12 && z <= b.sin_elevation.1 + 1e-12,
                    "{p:?}: sin elevation {z} outside {:?}",
                    b.sin_elevation
                );
                if let Some((lo, hi)) = b.azimuth_rad {
                    let az = q[1].atan2(q[0]);
                    let k = ((lo - az) / std::f64::consts::TAU).ceil();
                    let az = az + k * std::f64::consts::TAU; // the first turn at or above lo
                    assert!(az <= hi + 1e-12, "{p:?}: azimuth {az} outside [{lo}, {hi}]");
                }
            }
        }
        // most random triangles do not wind round the axis: the azimuth bound is exercised
        assert!(bounded > 2000, "only {bounded} of 4000 had an azimuth bound");
    }

    #[test]
    fn triangles_clear_of_the_axis_lie_within_their_corners_and_bulge() {
        // random triangles with edges up to 2 m round the sensor: where the box is clear of
        // the z axis, every point lies within `clear_elevation_bounds` and the corners'
        // azimuth span (the bounds of `cast`'s first pass)
        let mut unit = xorshift(0x2545_f491_4f6c_dd1d);
        let (mut clear, mut bulging) = (0, 0);
        for _ in 0..20_000 {
            let centre = [0; 3].map(|_| (unit() * 2.0 - 1.0) * 6.0);
            let size = 2.0 * unit();
            let p = [0; 3].map(|_| [0, 1, 2].map(|k| centre[k] + (unit() - 0.5) * size));
            let (lo, hi) = super::super::raster_clusters::aabb_m(p);
            if !box_bounds(lo, hi).1 {
                continue;
            }
            clear += 1;
            let seen = p.map(|q| {
                let mut c = Corner::seen(q);
                c.find_azimuth();
                c
            });
            let (z_lo, z_hi) = clear_elevation_bounds([&seen[0], &seen[1], &seen[2]]);
            let corner_z = seen.map(|c| c.u[2]);
            let lo_c = corner_z[0].min(corner_z[1]).min(corner_z[2]);
            let hi_c = corner_z[0].max(corner_z[1]).max(corner_z[2]);
            let az = azimuth_of_corners(seen.map(|c| c.azimuth_rad));
            for _ in 0..50 {
                let (mut w1, mut w2) = (unit(), unit());
                if w1 + w2 > 1.0 {
                    (w1, w2) = (1.0 - w1, 1.0 - w2);
                }
                let q = [0, 1, 2].map(|k| p[0][k] + w1 * (p[1][k] - p[0][k]) + w2 * (p[2][k] - p[0][k]));
                let z = q[2] / norm(q);
                assert!(
                    z >= z_lo && z <= z_hi,
                    "{p:?}: sin elevation {z} outside [{z_lo}, {z_hi}]"
                );
                if z > hi_c + 1e-9 || z < lo_c - 1e-9 {
                    bulging += 1;
                }
                if let Some((a_lo, a_hi)) = az {
                    let a = q[1].atan2(q[0]);
                    let a = a + ((a_lo - a) / std::f64::consts::TAU).ceil() * std::f64::consts::TAU;
                    assert!(a <= a_hi + 1e-12, "{p:?}: azimuth {a} outside [{a_lo}, {a_hi}]");
                }
            }
        }
        // most are clear, and points do lie beyond their corners' elevations: the bulge is
        // exercised (half of it fails)
        assert!(clear > 15_000, "only {clear} clear views");
        assert!(
            bulging > 1000,
            "only {bulging} points beyond their corners' elevations"
        );
    }

    #[test]
    fn the_dispatched_cast_has_the_bits_of_the_portable_one() {
        // whichever compilation `cast` picks on this CPU (AVX2 or not), every depth is the
        // portable body's to the bit, over the SubT meshes at tilted poses
        let mut unit = xorshift(0x0bad_cafe_f00d_d00d);
        for name in [
            "subt_cave_straight_80m",
            "subt_indian_tunnel",
            "subt_tunnel_tile_1",
        ] {
            let world = World::builtin(name).expect("a built-in world");
            let (lo, hi) = world.bounds_world_m();
            let rings: Vec<f64> = (0..32)
                .map(|k| (-45.0 + 90.0 * k as f64 / 31.0_f64).to_radians())
                .collect();
            let mut raster = SweepRaster::new(rings, 1024).expect("valid");
            for _ in 0..6 {
                let o = [0, 1, 2].map(|k| lo[k] + (0.3 + 0.4 * unit()) * (hi[k] - lo[k]));
                let (roll, pitch, yaw) = (0.2 * unit() - 0.1, 0.2 * unit() - 0.1, 6.0 * unit());
                let r = crate::plant::rotation_zyx(roll, pitch, yaw);
                let dispatched: Vec<u64> = raster
                    .cast(&world, o, &r, 35.0)
                    .iter()
                    .map(|d| d.to_bits())
                    .collect();
                raster.cast_portable(&world, o, &r, 35.0);
                let portable: Vec<u64> = raster.depth_m.iter().map(|d| d.to_bits()).collect();
                assert!(
                    portable.iter().any(|&b| f64::from_bits(b).is_finite()),
                    "{name}: nothing hit"
                );
                assert_eq!(dispatched, portable, "{name} from {o:?}");
            }
        }
    }

    #[test]
    fn points_are_the_distances_times_the_beams_directions() {
        // `points_into` against `for_each_beam`'s direction times distance, bit for bit, with
        // misses (infinite), NaN and negative distances among the hits
        let world = World::builtin("subt_indian_tunnel").expect("a built-in world");
        let (lo, hi) = world.bounds_world_m();
        let rings: Vec<f64> = (0..16).map(|k| (-15.0 + 2.0 * k as f64).to_radians()).collect();
        let mut raster = SweepRaster::new(rings, 1800).expect("valid");
        let o = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
        raster.cast(&world, o, &crate::plant::rotation_zyx(0.05, -0.03, 1.0), 100.0);
        for (k, t) in raster.depths_mut().iter_mut().enumerate() {
            match k % 97 {
                0 => *t = f64::NAN,
                1 => *t = f64::INFINITY,
                2 => *t = -1.5,
                _ => {}
            }
        }
        let mut expected = Vec::new();
        raster.for_each_beam(|d, t| {
            expected.push(if t.is_finite() {
                [(t * d[0]) as f32, (t * d[1]) as f32, (t * d[2]) as f32]
            } else {
                [f32::NAN; 3]
            })
        });
        let mut points = vec![[0.0f32; 3]; expected.len()];
        raster.points_into(&mut points);
        let bits = |p: &[[f32; 3]]| p.iter().flat_map(|q| q.map(f32::to_bits)).collect::<Vec<u32>>();
        assert_eq!(bits(&points), bits(&expected));
        // the portable compilation too (the dispatch above takes AVX2 where the CPU has it)
        let mut portable = vec![[0.0f32; 3]; expected.len()];
        raster.points_into_portable(&mut portable);
        assert_eq!(bits(&portable), bits(&expected));
        assert!(
            points.iter().filter(|p| p[0].is_finite()).count() > points.len() / 2,
            "mostly hits"
        );
        assert!(points[0][0].is_nan() && points[1][2].is_nan() && points[2][2].is_finite());
    }
}
