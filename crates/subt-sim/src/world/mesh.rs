//! A plain triangle soup in metres, world frame (z up): what loaders and the tunnel builder
//! produce and what [`crate::World`] turns into a BVH.

use crate::error::SimError;

/// Vertices and triangles (indices into `vertices_m`); triangles are two-sided walls, their
/// winding carries no meaning.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions, world frame, metres.
    pub vertices_m: Vec<[f64; 3]>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
}

/// `(b - a) x (c - a)`: the normal of triangle `abc` (counter-clockwise seen from its front)
/// scaled by twice its area \[m^2\].
pub fn triangle_cross_m2(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

impl TriangleMesh {
    /// An empty mesh.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Adds a vertex and returns its index.
    pub fn push_vertex(&mut self, p_m: [f64; 3]) -> u32 {
        self.vertices_m.push(p_m);
        (self.vertices_m.len() - 1) as u32
    }

    /// Adds a triangle from three new vertices.
    pub fn push_triangle(&mut self, a: [f64; 3], b: [f64; 3], c: [f64; 3]) {
        let i = self.push_vertex(a);
        let j = self.push_vertex(b);
        let k = self.push_vertex(c);
        self.triangles.push([i, j, k]);
    }

    /// Adds the quad `a b c d` (in order around its boundary) as two triangles over existing
    /// vertex indices.
    pub fn push_quad(&mut self, a: u32, b: u32, c: u32, d: u32) {
        self.triangles.push([a, b, c]);
        self.triangles.push([a, c, d]);
    }

    /// Appends another mesh.
    pub fn append(&mut self, other: &TriangleMesh) {
        let offset = self.vertices_m.len() as u32;
        self.vertices_m.extend_from_slice(&other.vertices_m);
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| [t[0] + offset, t[1] + offset, t[2] + offset]),
        );
    }

    /// Axis-aligned bounds `(min, max)` in metres, `None` for a mesh without vertices.
    pub fn bounds_m(&self) -> Option<([f64; 3], [f64; 3])> {
        let first = *self.vertices_m.first()?;
        let mut lo = first;
        let mut hi = first;
        for v in &self.vertices_m {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        Some((lo, hi))
    }

    /// The three corners of triangle `i`.
    pub fn triangle_corners_m(&self, i: usize) -> [[f64; 3]; 3] {
        let t = self.triangles[i];
        [
            self.vertices_m[t[0] as usize],
            self.vertices_m[t[1] as usize],
            self.vertices_m[t[2] as usize],
        ]
    }

    /// Removes triangles whose area is below `min_area_m2` (vertices are kept).
    pub fn remove_degenerate_triangles(&mut self, min_area_m2: f64) {
        let vertices = &self.vertices_m;
        self.triangles.retain(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            let n = triangle_cross_m2(a, b, c);
            0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() >= min_area_m2
        });
    }

    /// Checks that there is at least one triangle, every index is in range and every vertex is
    /// finite; `name` goes into the error.
    pub fn check(&self, name: &str) -> Result<(), SimError> {
        let bad = |reason: String| SimError::BadMesh {
            name: name.to_string(),
            reason,
        };
        if self.triangles.is_empty() {
            return Err(bad("no triangles".into()));
        }
        if let Some(i) = self
            .vertices_m
            .iter()
            .position(|v| v.iter().any(|x| !x.is_finite()))
        {
            return Err(bad(format!("vertex {i} is not finite: {:?}", self.vertices_m[i])));
        }
        let n = self.vertices_m.len() as u32;
        if let Some(i) = self.triangles.iter().position(|t| t.iter().any(|&k| k >= n)) {
            return Err(bad(format!(
                "triangle {i} indexes vertex {:?}, but there are only {n} vertices",
                self.triangles[i]
            )));
        }
        Ok(())
    }
}
