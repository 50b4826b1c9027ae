//! [`World`]: a triangle mesh with its BVH (parry3d) and the metadata metrics need.

use std::cell::Cell;
use std::path::Path;
use std::sync::OnceLock;
use std::time::Instant;

use parry3d::math::Vector;
use parry3d::query::{PointQuery, Ray};
use parry3d::shape::TriMesh;
use serde::{Deserialize, Serialize};

use super::mesh::TriangleMesh;
use super::raster_clusters::RasterClusters;
use super::{obj, stl};
use crate::error::SimError;

/// A pose to start a flight from: position (world frame, z up, metres) and yaw (rad,
/// counter-clockwise from world +x).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    /// Body-centre position, world frame, metres.
    pub position_world_m: [f64; 3],
    /// Heading, rad, counter-clockwise from world +x.
    pub yaw_rad: f64,
}

/// Where a point lies relative to a [`World`]'s centreline path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathProjection {
    /// Arc length from the path's first point to the closest point on it, metres.
    pub along_m: f64,
    /// Horizontal distance (xy) from the point to the path, metres.
    pub off_path_m: f64,
}

/// A tunnel world: the mesh (two-sided triangles), its bounding-volume hierarchy for ray casts
/// and distance queries, a name, and, when known, a nominal start pose and the centreline
/// path (a polyline at nominal flight height, for progress and coverage metrics).
pub struct World {
    name: String,
    mesh: TriangleMesh,
    trimesh: TriMesh,
    /// Each triangle's corners, copied out of `mesh` for the ray casts (contiguous: one cache
    /// line or two per triangle instead of four scattered loads).
    corners_m: Vec<[[f64; 3]; 3]>,
    bounds_min_world_m: [f64; 3],
    bounds_max_world_m: [f64; 3],
    start: Option<StartPose>,
    path_world_m: Vec<[f64; 3]>,
    path_cumulative_m: Vec<f64>,
    bvh_build_s: f64,
    /// The clusters of [`super::SweepRaster`], built on first use.
    raster_clusters: OnceLock<RasterClusters>,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("name", &self.name)
            .field("triangles", &self.mesh.triangle_count())
            .field("bounds_min_world_m", &self.bounds_min_world_m)
            .field("bounds_max_world_m", &self.bounds_max_world_m)
            .field("start", &self.start)
            .field("path_points", &self.path_world_m.len())
            .finish()
    }
}

fn to_vector(p: [f64; 3]) -> Vector {
    Vector::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

impl World {
    /// Builds the BVH over `mesh` (zero-area triangles are dropped). `start` and
    /// `path_world_m` are metadata (`None` / empty when unknown). Errors if the mesh has no
    /// triangles of non-zero area, a non-finite vertex or a bad index.
    pub fn from_mesh(
        name: impl Into<String>,
        mesh: TriangleMesh,
        start: Option<StartPose>,
        path_world_m: Vec<[f64; 3]>,
    ) -> Result<Self, SimError> {
        let name = name.into();
        let mut mesh = mesh;
        mesh.check(&name)?;
        let before = mesh.triangle_count();
        mesh.remove_degenerate_triangles(1e-12);
        if mesh.triangle_count() == 0 {
            return Err(SimError::BadMesh {
                name,
                reason: format!("all {before} triangles have zero area"),
            });
        }
        let (bounds_min_world_m, bounds_max_world_m) = mesh.bounds_m().unwrap_or(([0.0; 3], [0.0; 3]));
        let started = Instant::now();
        let vertices: Vec<Vector> = mesh.vertices_m.iter().map(|&p| to_vector(p)).collect();
        let trimesh = TriMesh::new(vertices, mesh.triangles.clone()).map_err(|e| SimError::BadMesh {
            name: name.clone(),
            reason: format!("parry3d TriMesh: {e}"),
        })?;
        let bvh_build_s = started.elapsed().as_secs_f64();
        let corners_m = (0..mesh.triangle_count())
            .map(|i| mesh.triangle_corners_m(i))
            .collect();
        let mut path_cumulative_m = Vec::with_capacity(path_world_m.len());
        let mut total = 0.0;
        for (i, p) in path_world_m.iter().enumerate() {
            if i > 0 {
                total += dist3(path_world_m[i - 1], *p);
            }
            path_cumulative_m.push(total);
        }
        Ok(World {
            name,
            mesh,
            trimesh,
            corners_m,
            bounds_min_world_m,
            bounds_max_world_m,
            start,
            path_world_m,
            path_cumulative_m,
            bvh_build_s,
            raster_clusters: OnceLock::new(),
        })
    }

    /// Loads an `.stl` (binary or ASCII) or `.obj` file in metres; the world is named after
    /// the file and has no start pose or path.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let mesh = read_mesh_file(path)?;
        World::from_mesh(path.display().to_string(), mesh, None, Vec::new())
    }

    /// The world's name (built-in name, file path or builder name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The triangle soup the BVH was built from (for maps and plots).
    pub fn mesh(&self) -> &TriangleMesh {
        &self.mesh
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.mesh.triangle_count()
    }

    /// Axis-aligned bounding box `(min, max)`, world frame, metres.
    pub fn bounds_world_m(&self) -> ([f64; 3], [f64; 3]) {
        (self.bounds_min_world_m, self.bounds_max_world_m)
    }

    /// The nominal start pose, if known.
    pub fn start_pose(&self) -> Option<StartPose> {
        self.start
    }

    /// Sets (or replaces) the nominal start pose.
    pub fn set_start_pose(&mut self, start: Option<StartPose>) {
        self.start = start;
    }

    /// The centreline path (world frame, metres), empty if unknown.
    pub fn path_world_m(&self) -> &[[f64; 3]] {
        &self.path_world_m
    }

    /// Length of the centreline path, metres (0 without one).
    pub fn path_length_m(&self) -> f64 {
        self.path_cumulative_m.last().copied().unwrap_or(0.0)
    }

    /// The triangles in clusters for [`super::SweepRaster`], built on first use.
    pub(super) fn raster_clusters(&self) -> &RasterClusters {
        self.raster_clusters
            .get_or_init(|| RasterClusters::build(&self.corners_m))
    }

    /// Wall-clock seconds the BVH took to build.
    pub fn bvh_build_s(&self) -> f64 {
        self.bvh_build_s
    }

    /// Distance along `dir_world` (need not be unit) from `origin_world_m` to the first
    /// triangle, metres, or `None` if nothing is hit within `max_range_m` (or `dir` is zero).
    /// parry's BVH finds the candidate triangles, each tested in f64.
    pub fn cast_ray(&self, origin_world_m: [f64; 3], dir_world: [f64; 3], max_range_m: f64) -> Option<f64> {
        let dir = usable_ray(dir_world, max_range_m)?;
        self.cast_unit_ray_bvh(origin_world_m, dir, max_range_m)
    }

    /// [`World::cast_ray`] where only a hit nearer than `than_m` matters (a minimum over rays):
    /// the same distance whenever it is below `than_m`, else `None` or a distance at least
    /// `than_m`. The BVH's f32 range is set one f32 step beyond `than_m` (parry keeps a hit only
    /// strictly below its f32 range, and a hit nearer in f64 than `than_m` may share its f32
    /// value), so it prunes the nodes beyond: `runner::metrics`' wall clearance, 40 % fewer
    /// instructions, its test compares it with full-range rays bit for bit.
    pub fn cast_ray_nearer(
        &self,
        origin_world_m: [f64; 3],
        dir_world: [f64; 3],
        max_range_m: f64,
        than_m: f64,
    ) -> Option<f64> {
        let reach_m = if than_m < max_range_m {
            f64::from(f32::from_bits((than_m as f32).to_bits() + 1)).min(max_range_m)
        } else {
            max_range_m
        };
        self.cast_ray(origin_world_m, dir_world, reach_m)
    }

    /// [`World::cast_ray`] as it was before the triangle corners were copied out and the
    /// winner's distance kept: the reference of `tests/cast_ray_exact.rs` (bit for bit the
    /// same answers).
    #[doc(hidden)]
    pub fn cast_ray_reference(
        &self,
        origin_world_m: [f64; 3],
        dir_world: [f64; 3],
        max_range_m: f64,
    ) -> Option<f64> {
        let dir = usable_ray(dir_world, max_range_m)?;
        let ray = Ray::new(to_vector(origin_world_m), to_vector(dir));
        let test = |triangle: u32, best: f32| {
            let [a, b, c] = self.mesh.triangle_corners_m(triangle as usize);
            ray_triangle_m(origin_world_m, dir, a, b, c, f64::from(best).min(max_range_m)).map(|t| t as f32)
        };
        let (triangle, _) = self.trimesh.bvh().cast_ray(&ray, max_range_m as f32, test)?;
        let [a, b, c] = self.mesh.triangle_corners_m(triangle as usize);
        ray_triangle_m(origin_world_m, dir, a, b, c, max_range_m * (1.0 + 1e-6)).map(|t| t.min(max_range_m))
    }

    /// [`World::cast_ray`] by testing every triangle in f64 (no BVH): the exact nearest hit of
    /// the f64 ray-triangle test, for tests. The BVH's f32 ray can pass a hair outside the box
    /// of a sliver it grazes (and orders near-ties by f32 distance), so `cast_ray` can miss
    /// such a triangle or keep one 1e-7 relative farther; this cannot.
    #[doc(hidden)]
    pub fn cast_ray_brute_force(
        &self,
        origin_world_m: [f64; 3],
        dir_world: [f64; 3],
        max_range_m: f64,
    ) -> Option<f64> {
        let dir = usable_ray(dir_world, max_range_m)?;
        self.corners_m
            .iter()
            .filter_map(|[a, b, c]| ray_triangle_m(origin_world_m, dir, *a, *b, *c, max_range_m))
            .min_by(f64::total_cmp)
    }

    fn cast_unit_ray_bvh(&self, origin_world_m: [f64; 3], dir: [f64; 3], max_range_m: f64) -> Option<f64> {
        let ray = Ray::new(to_vector(origin_world_m), to_vector(dir));
        // The BVH (f32) finds the candidates; each triangle is tested in f64 with a tiny
        // barycentric tolerance, so a ray through the shared edge of two triangles cannot leak
        // between them (parry's own f32 test rejects both sides of an edge now and then).
        // parry keeps a candidate when its f32 distance is strictly below the best so far
        // (initially the f32 range); `best` repeats that decision, call for call, so it ends
        // holding the f64 distance of parry's winner: the same bits as testing that triangle
        // again (the test is a pure function of the same inputs).
        let best = Cell::new((max_range_m as f32, f64::NAN));
        let test = |triangle: u32, best_key: f32| {
            let [a, b, c] = self.corners_m[triangle as usize];
            let t = ray_triangle_m(origin_world_m, dir, a, b, c, f64::from(best_key).min(max_range_m))?;
            let key = t as f32;
            if key < best.get().0 {
                best.set((key, t));
            }
            Some(key)
        };
        self.trimesh.bvh().cast_ray(&ray, max_range_m as f32, test)?;
        // `t <= max_range_m` already (the test's bound); `min` keeps the old contract visible.
        Some(best.get().1.min(max_range_m))
    }

    /// True clearance: the distance from `point_world_m` to the closest point of the mesh,
    /// metres.
    pub fn distance_to(&self, point_world_m: [f64; 3]) -> f64 {
        let p = to_vector(point_world_m);
        let proj = self.trimesh.project_local_point(p, false);
        f64::from((proj.point - p).length())
    }

    /// Whether a ball of `radius_m` around `center_world_m` touches the mesh (a collision
    /// of a spherical body).
    pub fn intersects_ball(&self, center_world_m: [f64; 3], radius_m: f64) -> bool {
        let p = to_vector(center_world_m);
        self.trimesh
            .project_local_point_with_max_dist(p, false, radius_m.max(0.0) as f32)
            .is_some()
    }

    /// The true distances to the five obstacle directions of the OCP, `[x+, x-, y+, y-, z+]`,
    /// m: rays from `position_world_m` along the heading frame (horizontal, rotated by
    /// `yaw_rad`: x forward, y left) and straight up; `inf` beyond `max_range_m`. What a
    /// perfect, level sensor set would measure (for logs and metrics).
    pub fn true_axis_distances_m(
        &self,
        position_world_m: [f64; 3],
        yaw_rad: f64,
        max_range_m: f64,
    ) -> [f64; 5] {
        let (s, c) = yaw_rad.sin_cos();
        let dirs = [
            [c, s, 0.0],
            [-c, -s, 0.0],
            [-s, c, 0.0],
            [s, -c, 0.0],
            [0.0, 0.0, 1.0],
        ];
        dirs.map(|d| {
            self.cast_ray(position_world_m, d, max_range_m)
                .unwrap_or(f64::INFINITY)
        })
    }

    /// Height (world z, m) of the first surface straight below `point_world_m` within
    /// `max_depth_m`: the floor under the vehicle, for ground contact.
    pub fn floor_height_below_m(&self, point_world_m: [f64; 3], max_depth_m: f64) -> Option<f64> {
        self.cast_ray(point_world_m, [0.0, 0.0, -1.0], max_depth_m)
            .map(|d| point_world_m[2] - d)
    }

    /// Projects a point onto the centreline path (horizontal distance), `None` without a path.
    pub fn project_on_path(&self, point_world_m: [f64; 3]) -> Option<PathProjection> {
        let path = &self.path_world_m;
        if path.is_empty() {
            return None;
        }
        let mut best = PathProjection {
            along_m: 0.0,
            off_path_m: ((point_world_m[0] - path[0][0]).powi(2) + (point_world_m[1] - path[0][1]).powi(2))
                .sqrt(),
        };
        for i in 1..path.len() {
            let (a, b) = (path[i - 1], path[i]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let t = if len2 > 0.0 {
                (((point_world_m[0] - a[0]) * dx + (point_world_m[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (qx, qy) = (a[0] + t * dx, a[1] + t * dy);
            let off = ((point_world_m[0] - qx).powi(2) + (point_world_m[1] - qy).powi(2)).sqrt();
            if off < best.off_path_m {
                let seg_len = self.path_cumulative_m[i] - self.path_cumulative_m[i - 1];
                best = PathProjection {
                    along_m: self.path_cumulative_m[i - 1] + t * seg_len,
                    off_path_m: off,
                };
            }
        }
        Some(best)
    }
}

/// Reads a mesh file by extension: `.stl` (binary or ASCII) or `.obj`.
pub fn read_mesh_file(path: &Path) -> Result<TriangleMesh, SimError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("stl") => stl::read_stl(path),
        Some("obj") => obj::read_obj(path),
        _ => Err(SimError::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// `dir` scaled to unit length, and whether it was usable (non-zero, finite).
/// The unit direction of a ray that can be cast: `None` for a zero or non-finite `dir`, or a
/// range that is not positive (what every `cast_ray*` answers with `None`).
fn usable_ray(dir: [f64; 3], max_range_m: f64) -> Option<[f64; 3]> {
    let norm = (dir[0].powi(2) + dir[1].powi(2) + dir[2].powi(2)).sqrt();
    (norm > 0.0 && norm.is_finite() && max_range_m > 0.0)
        .then(|| [dir[0] / norm, dir[1] / norm, dir[2] / norm])
}

pub(crate) fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Barycentric tolerance of [`ray_triangle_m`]: rays through an edge hit both triangles.
pub(super) const BARYCENTRIC_TOLERANCE: f64 = 1e-9;

/// Two-sided Moller-Trumbore ray-triangle test in f64: the distance along the unit `dir` from
/// `origin` to triangle `abc`, if within `[0, max_m]`.
pub(super) fn ray_triangle_m(
    origin: [f64; 3],
    dir: [f64; 3],
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
    max_m: f64,
) -> Option<f64> {
    let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    let cross = |p: [f64; 3], q: [f64; 3]| {
        [
            p[1] * q[2] - p[2] * q[1],
            p[2] * q[0] - p[0] * q[2],
            p[0] * q[1] - p[1] * q[0],
        ]
    };
    let dot = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    let e1 = sub(b, a);
    let e2 = sub(c, a);
    let pvec = cross(dir, e2);
    let det = dot(e1, pvec);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv_det = 1.0 / det;
    let tvec = sub(origin, a);
    let u = dot(tvec, pvec) * inv_det;
    if !(-BARYCENTRIC_TOLERANCE..=1.0 + BARYCENTRIC_TOLERANCE).contains(&u) {
        return None;
    }
    let qvec = cross(tvec, e1);
    let v = dot(dir, qvec) * inv_det;
    if v < -BARYCENTRIC_TOLERANCE || u + v > 1.0 + BARYCENTRIC_TOLERANCE {
        return None;
    }
    let t = dot(e2, qvec) * inv_det;
    (t >= 0.0 && t <= max_m).then_some(t)
}
