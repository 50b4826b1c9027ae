//! [`RayGrid`]: a uniform grid over a world's triangles that answers ray casts with exactly the
//! result of the BVH path (`World::cast_ray`), bit for bit (`World::cast_ray_grid`).
//!
//! Each cell lists the triangles that touch it (padded bounding box, plane and the nine edge
//! axes of the separating-axis test, all padded by 10 um); each empty cell stores, per octant
//! of the ray direction, the edge of the largest empty cube with the cell at its corner, so a
//! 3D DDA (Amanatides-Woo) leaps over empty space a cube at a time. In non-empty cells a
//! division-free pre-test ([`may_hit`]) drops the triangles the ray surely misses, and the
//! others take the same f64 `ray_triangle_m` the BVH path uses.
//!
//! Why the result is the BVH's: parry's best-first traversal keeps the triangle of least f32
//! distance `key = t as f32` (strictly less than the best so far, starting from the f32 range),
//! among the triangles whose f32 box the f32 ray enters (parry's slab test, replicated in
//! [`parry_box_entry`]). The grid finds every triangle hit within range, keeps only those the
//! slab test passes, and takes the least key. That winner is also the BVH's for any traversal
//! order when (a) no other such triangle has the same key and a different f64 distance and (b)
//! the least box entry among the triangles with the winning key and distance is below the next
//! key (so no tied or nearer best can prune them all). When either fails (rays through shared
//! edges, faces flush with their boxes), the cast reports [`GridCast::Undecided`] and the
//! caller asks the BVH: exact by construction, 0 to 0.1 % of lidar rays.
//!
//! Measured (`examples/bench_raycast.rs`): on the shipped meshes the grid costs 0.8 to 1.1
//! times what the BVH path does (about 300 to 450 ns a ray either way, lidar sweeps), because
//! a lidar ray still visits about six cells, two of them non-empty with a dozen triangles to
//! pre-test, and each step is a few unpredictable branches. So it is not the default.

use super::mesh::TriangleMesh;
use super::world_mesh::BARYCENTRIC_TOLERANCE;

/// Most cells a grid may have (the cell grows until the grid fits): 4 Mi cells are 16 MiB of
/// offsets plus 32 MiB of skip distances.
const MAX_CELLS: usize = 1 << 22;

/// Finest and coarsest cell edge chosen from the mesh, m.
const CELL_MIN_M: f64 = 0.2;
const CELL_MAX_M: f64 = 0.3;

/// Least skip distance at which the DDA leaps instead of stepping.
const LEAP_MIN_SKIP: u8 = 2;

/// Outcome of [`RayGrid::cast`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum GridCast {
    /// The BVH path returns `Some(t)`, m.
    Hit(f64),
    /// The BVH path returns `None`.
    Miss,
    /// Tie or box-flush winner: only the BVH traversal itself knows; ask it.
    Undecided,
}

/// One triangle of a cell: its first corner and its two edges from it (for [`may_hit`]) and
/// its index in the mesh.
#[derive(Debug, Clone, Copy)]
struct Entry {
    edges_m: [[f64; 3]; 3],
    triangle: u32,
}

/// A uniform grid over a mesh's triangles with empty-space skip distances (see module doc).
pub(crate) struct RayGrid {
    /// Lower corner of cell (0, 0, 0), world frame, m.
    origin_m: [f64; 3],
    /// Upper corner of the last cell, m.
    end_m: [f64; 3],
    cell_m: f64,
    inv_cell_m: f64,
    dims: [i64; 3],
    /// CSR offsets into `entries`, one per cell plus one.
    cell_start: Vec<u32>,
    /// The triangles of each cell in turn, with their pre-test data inline (cells are read
    /// front to back, so a cell's triangles sit in a few cache lines).
    entries: Vec<Entry>,
    /// Per cell and per octant of the ray direction (bit k set when the ray moves towards -k):
    /// 0 for a non-empty cell, else the edge in cells (capped at 255) of the largest empty
    /// cube with this cell at its corner and extending along the octant. A ray leaps across
    /// the cube in one go: along a tunnel, the floor below does not stop a level ray.
    skip: Vec<[u8; 8]>,
    /// Triangle corners in f64, exactly as `TriangleMesh::triangle_corners_m` gives them.
    corners_m: Vec<[[f64; 3]; 3]>,
    /// Each triangle's box as parry builds it: min and max of its corners rounded to f32.
    boxes_f32: Vec<[[f32; 3]; 2]>,
}

impl std::fmt::Debug for RayGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RayGrid")
            .field("cell_m", &self.cell_m)
            .field("dims", &self.dims)
            .field("entries", &self.entries.len())
            .finish()
    }
}

/// The cell edge for `mesh`: the median of the triangles' largest box extents, clamped to
/// [`CELL_MIN_M`, `CELL_MAX_M`], grown until the grid has at most [`MAX_CELLS`] cells.
pub(crate) fn choose_cell_m(mesh: &TriangleMesh) -> f64 {
    let mut extents: Vec<f64> = (0..mesh.triangle_count())
        .map(|i| {
            let [a, b, c] = mesh.triangle_corners_m(i);
            (0..3)
                .map(|k| a[k].max(b[k]).max(c[k]) - a[k].min(b[k]).min(c[k]))
                .fold(0.0, f64::max)
        })
        .collect();
    extents.sort_by(f64::total_cmp);
    let median = extents.get(extents.len() / 2).copied().unwrap_or(CELL_MIN_M);
    let mut cell_m = median.clamp(CELL_MIN_M, CELL_MAX_M);
    let (lo, hi) = mesh.bounds_m().unwrap_or(([0.0; 3], [0.0; 3]));
    let cells = |c: f64| {
        (0..3)
            .map(|k| ((hi[k] - lo[k]) / c).ceil().max(1.0) + 2.0)
            .product::<f64>()
    };
    while cells(cell_m) > MAX_CELLS as f64 {
        cell_m *= 1.25;
    }
    cell_m
}

impl RayGrid {
    /// Bins the triangles of `mesh` (non-empty, finite, degenerate triangles removed) into
    /// cells of edge `cell_m` (> 0; the caller keeps the cell count sane, see
    /// [`choose_cell_m`]) and computes the skip distances.
    pub(crate) fn build(mesh: &TriangleMesh, cell_m: f64) -> Self {
        let (lo, hi) = mesh.bounds_m().unwrap_or(([0.0; 3], [0.0; 3]));
        let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let scale = (0..3)
            .map(|k| lo[k].abs().max(hi[k].abs()))
            .fold(extent, f64::max);
        // Binning pad: covers the barycentric tolerance of the hit test and rounding in the
        // DDA (both far below a micrometre at these scales).
        let pad_m = 1e-5 + 1e-9 * scale;
        let origin_m = [lo[0] - cell_m, lo[1] - cell_m, lo[2] - cell_m];
        let dims = [0, 1, 2].map(|k| (((hi[k] - lo[k]) / cell_m).ceil() as i64).max(1) + 2);
        let end_m = [0, 1, 2].map(|k| origin_m[k] + dims[k] as f64 * cell_m);
        let n_cells = (dims[0] * dims[1] * dims[2]) as usize;
        let corners_m: Vec<[[f64; 3]; 3]> = (0..mesh.triangle_count())
            .map(|i| mesh.triangle_corners_m(i))
            .collect();
        let boxes_f32 = corners_m
            .iter()
            .map(|tri| {
                let f = tri.map(|p| p.map(|x| x as f32));
                let min = [0, 1, 2].map(|k| f[0][k].min(f[1][k]).min(f[2][k]));
                let max = [0, 1, 2].map(|k| f[0][k].max(f[1][k]).max(f[2][k]));
                [min, max]
            })
            .collect();
        let mut grid = RayGrid {
            origin_m,
            end_m,
            cell_m,
            inv_cell_m: 1.0 / cell_m,
            dims,
            cell_start: vec![0; n_cells + 1],
            entries: Vec::new(),
            skip: Vec::new(),
            corners_m,
            boxes_f32,
        };
        // Two passes: count per cell, then fill (CSR).
        let mut counts = vec![0u32; n_cells];
        for tri in 0..grid.corners_m.len() {
            grid.for_each_cell_of(tri, pad_m, |cell| counts[cell] += 1);
        }
        let mut total = 0u32;
        for (start, count) in grid.cell_start.iter_mut().zip(&counts) {
            *start = total;
            total += count;
        }
        grid.cell_start[n_cells] = total;
        let mut entries = vec![
            Entry {
                edges_m: [[0.0; 3]; 3],
                triangle: 0
            };
            total as usize
        ];
        let mut fill: Vec<u32> = grid.cell_start[..n_cells].to_vec();
        for tri in 0..grid.corners_m.len() {
            let [a, b, c] = grid.corners_m[tri];
            let entry = Entry {
                edges_m: [a, [0, 1, 2].map(|k| b[k] - a[k]), [0, 1, 2].map(|k| c[k] - a[k])],
                triangle: tri as u32,
            };
            grid.for_each_cell_of(tri, pad_m, |cell| {
                entries[fill[cell] as usize] = entry;
                fill[cell] += 1;
            });
        }
        grid.entries = entries;
        grid.skip = octant_skip(&counts, dims);
        grid
    }

    /// Calls `f` with each cell that the box of triangle `tri` padded by `pad_m` touches and
    /// that the triangle's plane passes through (the cell padded by `pad_m`).
    fn for_each_cell_of(&self, tri: usize, pad_m: f64, mut f: impl FnMut(usize)) {
        let [a, b, c] = self.corners_m[tri];
        let cell_of =
            |x: f64, k: usize| (((x - self.origin_m[k]) * self.inv_cell_m) as i64).clamp(0, self.dims[k] - 1);
        let lo = [0, 1, 2].map(|k| cell_of(a[k].min(b[k]).min(c[k]) - pad_m, k));
        let hi = [0, 1, 2].map(|k| cell_of(a[k].max(b[k]).max(c[k]) + pad_m, k));
        let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let n = super::mesh::triangle_cross_m2(a, b, c);
        let half_m = 0.5 * self.cell_m + pad_m;
        let radius = half_m * (n[0].abs() + n[1].abs() + n[2].abs());
        let edges = [
            e1,
            [c[0] - b[0], c[1] - b[1], c[2] - b[2]],
            [a[0] - c[0], a[1] - c[1], a[2] - c[2]],
        ];
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    let centre = [x, y, z].map(|i| i as f64 + 0.5);
                    let centre = [0, 1, 2].map(|k| self.origin_m[k] + centre[k] * self.cell_m);
                    let d: f64 = (0..3).map(|k| n[k] * (centre[k] - a[k])).sum();
                    // Slack for the rounding of `d` itself: keeps the test conservative.
                    if d.abs() <= radius * (1.0 + 1e-9)
                        && edge_axes_overlap([a, b, c], centre, half_m, &edges)
                    {
                        f(self.index([x, y, z]));
                    }
                }
            }
        }
    }

    fn index(&self, c: [i64; 3]) -> usize {
        ((c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]) as usize
    }

    /// Cell edge, m.
    pub(crate) fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// Cells along x, y, z.
    pub(crate) fn dims(&self) -> [usize; 3] {
        self.dims.map(|d| d as usize)
    }

    /// Heap bytes of the grid.
    pub(crate) fn heap_bytes(&self) -> usize {
        self.cell_start.len() * 4
            + self.entries.len() * std::mem::size_of::<Entry>()
            + self.skip.len() * 8
            + self.corners_m.len() * std::mem::size_of::<[[f64; 3]; 3]>()
            + self.boxes_f32.len() * std::mem::size_of::<[[f32; 3]; 2]>()
    }

    /// The BVH path's answer for the unit `dir` from `origin_m` within `max_range_m` (> 0),
    /// or [`GridCast::Undecided`] (see the module doc). Does not allocate.
    pub(crate) fn cast(&self, origin_m: [f64; 3], dir: [f64; 3], max_range_m: f64) -> GridCast {
        if !origin_m.iter().all(|x| x.is_finite()) {
            return GridCast::Undecided;
        }
        let max_key = max_range_m as f32;
        let o32 = origin_m.map(|x| x as f32);
        let inv32 = dir.map(|x| parry_inv_dir(x as f32));
        let inv = dir.map(|x| 1.0 / x);
        // Clip the ray to the grid (every triangle lies inside it with a cell to spare).
        let (mut t0, mut t1) = (0.0f64, max_range_m);
        for k in 0..3 {
            if dir[k] == 0.0 {
                if origin_m[k] < self.origin_m[k] || origin_m[k] > self.end_m[k] {
                    return GridCast::Miss;
                }
                continue;
            }
            let a = (self.origin_m[k] - origin_m[k]) * inv[k];
            let b = (self.end_m[k] - origin_m[k]) * inv[k];
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        if t0 > t1 {
            return GridCast::Miss;
        }
        let mut cell = [0i64; 3];
        let mut step = [0i64; 3];
        let mut t_next = [f64::INFINITY; 3];
        let mut t_delta = [f64::INFINITY; 3];
        for k in 0..3 {
            let p = origin_m[k] + t0 * dir[k];
            cell[k] = (((p - self.origin_m[k]) * self.inv_cell_m) as i64).clamp(0, self.dims[k] - 1);
            if dir[k] != 0.0 {
                step[k] = if dir[k] > 0.0 { 1 } else { -1 };
                t_delta[k] = self.cell_m * inv[k].abs();
            }
        }
        self.reset_t_next(origin_m, inv, cell, step, &mut t_next);

        let mut best_t = f64::INFINITY;
        let mut best_key = f32::INFINITY;
        let mut best_tri = u32::MAX;
        // Another slab-passing triangle has the best key but a different f64 distance.
        let mut tie_differs = false;
        // Least box entry over the triangles with the best key and distance.
        let mut group_entry = f32::MAX;
        // Least key over the slab-passing triangles outside that group.
        let mut second_key = f32::INFINITY;
        let mut t_limit = t1;
        let octant = usize::from(step[0] < 0) | usize::from(step[1] < 0) << 1 | usize::from(step[2] < 0) << 2;
        let mut guard = 4 * (self.dims[0] + self.dims[1] + self.dims[2]) + 64;
        loop {
            guard -= 1;
            if guard < 0 {
                return GridCast::Undecided;
            }
            let idx = self.index(cell);
            let skip = self.skip[idx][octant];
            if skip == 0 {
                let (s, e) = (self.cell_start[idx] as usize, self.cell_start[idx + 1] as usize);
                for entry in &self.entries[s..e] {
                    if !may_hit(origin_m, dir, &entry.edges_m, t_limit) {
                        continue;
                    }
                    let tri = entry.triangle;
                    let [a, b, c] = self.corners_m[tri as usize];
                    let Some(t) = super::world_mesh::ray_triangle_m(origin_m, dir, a, b, c, max_range_m)
                    else {
                        continue;
                    };
                    let key = t as f32;
                    if !(key < max_key && key < second_key) || tri == best_tri {
                        continue;
                    }
                    let entry = parry_box_entry(o32, inv32, &self.boxes_f32[tri as usize]);
                    if entry == f32::MAX {
                        continue; // the BVH never tests it
                    }
                    if key < best_key {
                        second_key = best_key;
                        best_key = key;
                        best_t = t;
                        best_tri = tri;
                        tie_differs = false;
                        group_entry = entry;
                        t_limit = t1.min(best_t * (1.0 + 1e-6) + 1e-9);
                    } else if key > best_key {
                        second_key = key;
                    } else if t != best_t {
                        tie_differs = true;
                    } else {
                        group_entry = group_entry.min(entry);
                    }
                }
            } else if skip >= LEAP_MIN_SKIP {
                // Leap across the empty cube that starts at this cell and extends along the
                // ray's octant: `near..=far - 1` (moving up) or `far..=near` (moving down).
                let r = i64::from(skip) - 1;
                let mut t_exit = f64::INFINITY;
                let mut axis = 0;
                let mut far = [0i64; 3];
                let mut span = [(0i64, 0i64); 3];
                for k in 0..3 {
                    if step[k] == 0 {
                        continue;
                    }
                    span[k] = if step[k] > 0 {
                        (cell[k], (cell[k] + r).min(self.dims[k] - 1))
                    } else {
                        ((cell[k] - r).max(0), cell[k])
                    };
                    far[k] = if step[k] > 0 { span[k].1 + 1 } else { span[k].0 };
                    let t = (self.origin_m[k] + far[k] as f64 * self.cell_m - origin_m[k]) * inv[k];
                    if t < t_exit {
                        t_exit = t;
                        axis = k;
                    }
                }
                if t_exit > t_limit {
                    break;
                }
                for k in 0..3 {
                    if k == axis {
                        cell[k] = if step[k] > 0 { far[k] } else { far[k] - 1 };
                    } else if step[k] != 0 {
                        let p = origin_m[k] + t_exit * dir[k];
                        let c = ((p - self.origin_m[k]) * self.inv_cell_m) as i64;
                        cell[k] = c.clamp(span[k].0, span[k].1);
                    }
                }
                if cell[axis] < 0 || cell[axis] >= self.dims[axis] {
                    break;
                }
                self.reset_t_next(origin_m, inv, cell, step, &mut t_next);
                continue;
            }
            // One DDA step to the next cell.
            let axis = if t_next[0] < t_next[1] {
                if t_next[0] < t_next[2] {
                    0
                } else {
                    2
                }
            } else if t_next[1] < t_next[2] {
                1
            } else {
                2
            };
            if t_next[axis] > t_limit {
                break;
            }
            cell[axis] += step[axis];
            if cell[axis] < 0 || cell[axis] >= self.dims[axis] {
                break;
            }
            t_next[axis] += t_delta[axis];
        }
        if best_tri == u32::MAX {
            GridCast::Miss
        } else if tie_differs || group_entry >= second_key.min(t_limit as f32) {
            // Unfound triangles lie beyond `t_limit`, so their keys are at least its f32.
            GridCast::Undecided
        } else {
            GridCast::Hit(best_t)
        }
    }

    /// The ray distance at which it leaves `cell` along each axis (infinite along an axis the
    /// ray does not move on).
    fn reset_t_next(
        &self,
        origin_m: [f64; 3],
        inv: [f64; 3],
        cell: [i64; 3],
        step: [i64; 3],
        t_next: &mut [f64; 3],
    ) {
        for k in 0..3 {
            if step[k] != 0 {
                let boundary = cell[k] + i64::from(step[k] > 0);
                t_next[k] = (self.origin_m[k] + boundary as f64 * self.cell_m - origin_m[k]) * inv[k];
            }
        }
    }
}

/// The nine edge-cross-axis tests of the separating-axis theorem for triangle `tri` and the
/// cube of half-edge `half_m` around `centre` (Akenine-Moller): `false` when one of them
/// separates the two. The cube is already padded, which covers the rounding here.
fn edge_axes_overlap(tri: [[f64; 3]; 3], centre: [f64; 3], half_m: f64, edges: &[[f64; 3]; 3]) -> bool {
    let v = tri.map(|p| [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]]);
    let dot = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    for f in edges {
        // Unit axis e_k cross the edge f.
        for axis in [[0.0, -f[2], f[1]], [f[2], 0.0, -f[0]], [-f[1], f[0], 0.0]] {
            let p = v.map(|q| dot(axis, q));
            let r = half_m * (axis[0].abs() + axis[1].abs() + axis[2].abs()) * (1.0 + 1e-9);
            if p[0].min(p[1]).min(p[2]) > r || p[0].max(p[1]).max(p[2]) < -r {
                return false;
            }
        }
    }
    true
}

/// Margin of [`may_hit`] on the barycentric coordinates: far above the rounding of the
/// divisions it skips (relative 1e-16), far below anything that matters.
const MAY_HIT_MARGIN: f64 = 1e-6;

/// A division-free, branch-free pre-test: `false` only when `ray_triangle_m` surely returns `None` or a
/// distance beyond `t_max_m` for the triangle `[a, b - a, c - a]`. It compares the numerators
/// of Moller-Trumbore's `u`, `v` and `t` with the determinant, widened by
/// [`MAY_HIT_MARGIN`]; survivors take the exact test.
#[inline(always)]
fn may_hit(origin: [f64; 3], dir: [f64; 3], tri: &[[f64; 3]; 3], t_max_m: f64) -> bool {
    let [a, e1, e2] = *tri;
    let pvec = [
        dir[1] * e2[2] - dir[2] * e2[1],
        dir[2] * e2[0] - dir[0] * e2[2],
        dir[0] * e2[1] - dir[1] * e2[0],
    ];
    let det = e1[0] * pvec[0] + e1[1] * pvec[1] + e1[2] * pvec[2];
    let (sign, abs_det) = if det < 0.0 { (-1.0, -det) } else { (1.0, det) };
    let lo = -(BARYCENTRIC_TOLERANCE + MAY_HIT_MARGIN) * abs_det;
    let hi = (1.0 + BARYCENTRIC_TOLERANCE + MAY_HIT_MARGIN) * abs_det;
    let tvec = [origin[0] - a[0], origin[1] - a[1], origin[2] - a[2]];
    let u = sign * (tvec[0] * pvec[0] + tvec[1] * pvec[1] + tvec[2] * pvec[2]);
    let qvec = [
        tvec[1] * e1[2] - tvec[2] * e1[1],
        tvec[2] * e1[0] - tvec[0] * e1[2],
        tvec[0] * e1[1] - tvec[1] * e1[0],
    ];
    let v = sign * (dir[0] * qvec[0] + dir[1] * qvec[1] + dir[2] * qvec[2]);
    let t = sign * (e2[0] * qvec[0] + e2[1] * qvec[1] + e2[2] * qvec[2]);
    // One comparison of the least slack (a tree of `minsd`, no branches): the six tests'
    // outcomes are random, the combined one is nearly always `false`, so it predicts well.
    // (`fmin` drops `f64::min`'s NaN handling; finite inputs give no NaN.)
    let fmin = |x: f64, y: f64| if x < y { x } else { y };
    let barycentric = fmin(fmin(u - lo, hi - u), fmin(v - lo, hi - (u + v)));
    let range = fmin(
        t + MAY_HIT_MARGIN * abs_det,
        t_max_m * (1.0 + MAY_HIT_MARGIN) * abs_det - t,
    );
    fmin(barycentric, range) >= 0.0
}

/// parry's inverse ray direction for its SIMD slab test (`SimdInvRay::from`).
fn parry_inv_dir(d: f32) -> f32 {
    if d.abs() < f32::EPSILON {
        d.signum() / f32::EPSILON
    } else {
        1.0 / d
    }
}

/// parry's f32 slab test of a BVH leaf (`BvhNode::cast_inv_ray_simd`): the ray's entry
/// distance into `aabb`, or `f32::MAX` when it misses. All inputs are finite, so no NaN arises
/// and SSE min/max agree with these comparisons.
fn parry_box_entry(o: [f32; 3], inv: [f32; 3], aabb: &[[f32; 3]; 2]) -> f32 {
    let mut t_in = f32::NEG_INFINITY;
    let mut t_out = f32::INFINITY;
    for k in 0..3 {
        let t1 = (aabb[0][k] - o[k]) * inv[k];
        let t2 = (aabb[1][k] - o[k]) * inv[k];
        let (lo, hi) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
        t_in = t_in.max(lo);
        t_out = t_out.min(hi);
    }
    if t_out >= t_in && t_out >= 0.0 {
        t_in
    } else {
        f32::MAX
    }
}

/// Per cell and octant, the edge in cells (capped at 255) of the largest cube of cells with
/// zero count that has the cell at its corner and extends along the octant (bit k of the
/// octant: towards -k); 0 for a cell with triangles. The classic largest-square recurrence in
/// 3D, `1 + min` over the 7 neighbours along the octant, cells outside the grid counting as
/// empty (no triangle lies there).
// `octant` indexes the inner arrays of cells found by coordinates, not one slice in order.
#[allow(clippy::needless_range_loop)]
fn octant_skip(counts: &[u32], dims: [i64; 3]) -> Vec<[u8; 8]> {
    let [nx, ny, nz] = dims;
    let mut d = vec![[0u8; 8]; counts.len()];
    let at = |x: i64, y: i64, z: i64| ((z * ny + y) * nx + x) as usize;
    for octant in 0..8 {
        let s = [0, 1, 2].map(|k| if octant >> k & 1 == 1 { -1i64 } else { 1 });
        // Visit the neighbours along the octant first.
        let order = |n: i64, s: i64| -> Box<dyn Iterator<Item = i64>> {
            if s > 0 {
                Box::new((0..n).rev())
            } else {
                Box::new(0..n)
            }
        };
        for z in order(nz, s[2]) {
            for y in order(ny, s[1]) {
                for x in order(nx, s[0]) {
                    let i = at(x, y, z);
                    if counts[i] > 0 {
                        d[i][octant] = 0;
                        continue;
                    }
                    let mut least = 255u8;
                    for mask in 1..8 {
                        let q = [x, y, z];
                        let q = [0, 1, 2].map(|k| q[k] + if mask >> k & 1 == 1 { s[k] } else { 0 });
                        let inside = (0..3).all(|k| q[k] >= 0 && q[k] < dims[k]);
                        if inside {
                            least = least.min(d[at(q[0], q[1], q[2])][octant]);
                        }
                    }
                    d[i][octant] = least.saturating_add(1);
                }
            }
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The octant skip equals the brute-force largest empty cube on a random grid.
    #[test]
    #[allow(clippy::needless_range_loop)] // cells and octants are indexed by coordinates
    fn octant_skip_matches_brute_force() {
        let dims = [9i64, 7, 6];
        let n = (dims[0] * dims[1] * dims[2]) as usize;
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let counts: Vec<u32> = (0..n)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                u32::from((state >> 33).is_multiple_of(23))
            })
            .collect();
        assert!(counts.iter().any(|&c| c > 0));
        let d = octant_skip(&counts, dims);
        let index = |c: [i64; 3]| ((c[2] * dims[1] + c[1]) * dims[0] + c[0]) as usize;
        let mut leaps = 0;
        for i in 0..n {
            let p = [
                i as i64 % dims[0],
                (i as i64 / dims[0]) % dims[1],
                i as i64 / (dims[0] * dims[1]),
            ];
            for octant in 0..8 {
                let s = [0, 1, 2].map(|k| if octant >> k & 1 == 1 { -1i64 } else { 1 });
                // Largest e such that the cube of edge e from p along s (clipped to the grid)
                // holds no triangle; 255 if it reaches past every boundary.
                let empty = |e: i64| {
                    (0..e).all(|dz| {
                        (0..e).all(|dy| {
                            (0..e).all(|dx| {
                                let q = [p[0] + s[0] * dx, p[1] + s[1] * dy, p[2] + s[2] * dz];
                                (0..3).any(|k| q[k] < 0 || q[k] >= dims[k]) || counts[index(q)] == 0
                            })
                        })
                    })
                };
                let mut e = 0;
                while e < 12 && empty(e + 1) {
                    e += 1;
                }
                let got = i64::from(d[i][octant]);
                if e == 12 {
                    assert!(got >= 12, "cell {p:?} octant {octant}: {got}");
                } else {
                    assert_eq!(got, e, "cell {p:?} octant {octant}");
                }
                leaps += usize::from(got >= 2);
            }
        }
        assert!(leaps > n, "too few leaps to test much: {leaps}");
    }

    /// parry's slab test as replicated: a ray along x enters a unit box at x = 5.
    #[test]
    fn box_entry_matches_parry_example() {
        let inv = [1.0f32, 0.0, 0.0].map(parry_inv_dir);
        let aabb = [[5.0, -1.0, -1.0], [6.0, 1.0, 1.0]];
        assert_eq!(parry_box_entry([0.0; 3], inv, &aabb), 5.0);
        assert_eq!(parry_box_entry([0.0, 2.0, 0.0], inv, &aabb), f32::MAX);
    }
}
