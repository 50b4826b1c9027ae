//! The triangles grouped into small spatial clusters for [`super::SweepRaster`]: each cluster
//! has a bounding box, so a sweep can visit the clusters nearest first and skip a whole
//! cluster when every beam that could reach it has already hit something nearer. A cluster
//! keeps its corners once each (its triangles index them), so a sweep moves each corner into
//! the sensor frame, and takes its direction, once per cluster instead of once per triangle.
//! Runs of neighbouring clusters form groups with their own box, tested first: far parts of
//! a tunnel network, hidden behind the near walls, are skipped a group at a time.

/// Triangles per cluster at most. 16 by callgrind's count of a sweep's instructions on the
/// SubT meshes (straight cave, lava tube, simple_tunnel_02): 4 cost 13-35 % more, 8 4-12 %
/// more, 24 and 32 within -4..+2 % (better on the tunnel network, worse on the straight cave).
pub(crate) const LEAF_TRIANGLES: usize = 16;

/// Distinct corners per cluster at most.
pub(crate) const CLUSTER_VERTICES: usize = 3 * LEAF_TRIANGLES;

/// Clusters per group at most. 16 by callgrind's count of a sweep's instructions (a VLP-16
/// and an OS0-32 at 60 poses along each path, the calls out of the cast included): against no
/// groups -8.5 % on simple_tunnel_02, +0.4 % on the lava tube, -0.5 % on the straight cave; 8
/// and 32 within 0.6 % of 16.
pub(crate) const GROUP_CLUSTERS: usize = 16;

/// An axis-aligned box, m (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BoxM {
    pub lo_m: [f64; 3],
    pub hi_m: [f64; 3],
}

impl BoxM {
    /// Distance from `p` to the box, m (0 inside): a lower bound on every beam's distance to
    /// what it holds.
    pub fn distance_m(&self, p: [f64; 3]) -> f64 {
        let gap = |k: usize| (self.lo_m[k] - p[k]).max(p[k] - self.hi_m[k]).max(0.0);
        let (x, y, z) = (gap(0), gap(1), gap(2));
        (x * x + y * y + z * z).sqrt()
    }
}

/// A run of triangles `start..end` of [`RasterClusters::triangles`], whose corners are the
/// cluster's vertices `vertices_start..vertices_end` of [`RasterClusters::vertices_m`], and
/// their box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Cluster {
    pub bounds: BoxM,
    pub start: u32,
    pub end: u32,
    pub vertices_start: u32,
    pub vertices_end: u32,
}

/// A run of clusters `start..end` of [`RasterClusters::clusters`] (neighbours in the split's
/// order) and the box round theirs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Group {
    pub bounds: BoxM,
    pub start: u32,
    pub end: u32,
}

/// The triangles reordered cluster after cluster: each a triple of indices into its
/// cluster's vertices (world frame, f64; the same corner twice in a cluster is stored once).
#[derive(Debug, Clone)]
pub(crate) struct RasterClusters {
    pub vertices_m: Vec<[f64; 3]>,
    pub triangles: Vec<[u8; 3]>,
    pub clusters: Vec<Cluster>,
    /// The clusters, `GROUP_CLUSTERS` at a time in order (the last group may hold fewer).
    pub groups: Vec<Group>,
}

impl RasterClusters {
    /// Splits of the centroids along the box's longest axis, at the multiple of
    /// `LEAF_TRIANGLES` nearest above the median (so that the leaves are full: fewer
    /// clusters, more corners shared), until at most `LEAF_TRIANGLES` remain: the leaves, in
    /// order, are the clusters; then every `GROUP_CLUSTERS` of them in order, a group.
    pub fn build(corners_m: &[[[f64; 3]; 3]]) -> Self {
        const _: () = assert!(CLUSTER_VERTICES <= u8::MAX as usize + 1);
        let centroid = |t: &[[f64; 3]; 3]| [0, 1, 2].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0);
        let mut order: Vec<(usize, [f64; 3])> = corners_m.iter().map(centroid).enumerate().collect();
        let mut out = RasterClusters {
            vertices_m: Vec::with_capacity(corners_m.len()),
            triangles: Vec::with_capacity(corners_m.len()),
            clusters: Vec::with_capacity(corners_m.len() / LEAF_TRIANGLES + 1),
            groups: Vec::new(),
        };
        split(&mut order, corners_m, &mut out);
        out.groups = out
            .clusters
            .chunks(GROUP_CLUSTERS)
            .enumerate()
            .map(|(g, run)| {
                let (lo_m, hi_m) = aabb_m(run.iter().flat_map(|c| [c.bounds.lo_m, c.bounds.hi_m]));
                let start = (g * GROUP_CLUSTERS) as u32;
                Group {
                    bounds: BoxM { lo_m, hi_m },
                    start,
                    end: start + run.len() as u32,
                }
            })
            .collect();
        out
    }

    /// The corners of triangle `t` (an index into [`RasterClusters::triangles`]) of cluster
    /// `cl`.
    #[cfg(test)]
    pub fn corners_m(&self, cl: &Cluster, t: usize) -> [[f64; 3]; 3] {
        self.triangles[t].map(|v| self.vertices_m[cl.vertices_start as usize + usize::from(v)])
    }
}

/// Axis-aligned bounds `(min, max)` of `points`, m (`(inf, -inf)` for none).
pub(crate) fn aabb_m(points: impl IntoIterator<Item = [f64; 3]>) -> ([f64; 3], [f64; 3]) {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

fn split(items: &mut [(usize, [f64; 3])], corners_m: &[[[f64; 3]; 3]], out: &mut RasterClusters) {
    if items.len() <= LEAF_TRIANGLES {
        if items.is_empty() {
            return;
        }
        let (start, vertices_start) = (out.triangles.len(), out.vertices_m.len());
        let (lo, hi) = aabb_m(items.iter().flat_map(|(i, _)| corners_m[*i]));
        for (i, _) in items.iter() {
            let triangle = corners_m[*i].map(|p| {
                let bits = p.map(f64::to_bits);
                let local = &out.vertices_m[vertices_start..];
                let k = local.iter().position(|q| q.map(f64::to_bits) == bits);
                let k = k.unwrap_or_else(|| {
                    out.vertices_m.push(p);
                    out.vertices_m.len() - 1 - vertices_start
                });
                k as u8
            });
            out.triangles.push(triangle);
        }
        out.clusters.push(Cluster {
            bounds: BoxM { lo_m: lo, hi_m: hi },
            start: start as u32,
            end: out.triangles.len() as u32,
            vertices_start: vertices_start as u32,
            vertices_end: out.vertices_m.len() as u32,
        });
        return;
    }
    let (lo, hi) = aabb_m(items.iter().map(|(_, c)| *c));
    let axis = (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .unwrap_or(0);
    let mid = (items.len() / 2).div_ceil(LEAF_TRIANGLES) * LEAF_TRIANGLES;
    items.select_nth_unstable_by(mid, |a, b| a.1[axis].total_cmp(&b.1[axis]));
    let (left, right) = items.split_at_mut(mid);
    split(left, corners_m, out);
    split(right, corners_m, out);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_triangle_lands_in_one_cluster_inside_its_box() {
        let corners: Vec<[[f64; 3]; 3]> = (0..1000)
            .map(|i| {
                let x = (i as f64 * 0.37).sin() * 20.0;
                let y = (i as f64 * 0.11).cos() * 5.0;
                [[x, y, 0.0], [x + 0.5, y, 0.1], [x, y + 0.4, 1.0]]
            })
            .collect();
        let c = &RasterClusters::build(&corners);
        assert_eq!(c.triangles.len(), corners.len());
        let mut seen: Vec<[[f64; 3]; 3]> = c
            .clusters
            .iter()
            .flat_map(|cl| (cl.start as usize..cl.end as usize).map(move |t| c.corners_m(cl, t)))
            .collect();
        let mut want = corners.clone();
        let key = |t: &[[f64; 3]; 3]| t.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
        seen.sort_by_key(key);
        want.sort_by_key(key);
        assert_eq!(seen, want, "a permutation of the triangles");
        let (mut next, mut next_vertex) = (0, 0);
        for cl in &c.clusters {
            assert_eq!((cl.start, cl.vertices_start), (next, next_vertex));
            assert!(cl.end > cl.start && (cl.end - cl.start) as usize <= LEAF_TRIANGLES);
            let local = &c.vertices_m[cl.vertices_start as usize..cl.vertices_end as usize];
            assert!(local.len() <= CLUSTER_VERTICES);
            for (k, p) in local.iter().enumerate() {
                assert!(!local[..k].contains(p), "a corner stored twice in a cluster");
            }
            for t in cl.start as usize..cl.end as usize {
                for p in &c.corners_m(cl, t) {
                    let b = &cl.bounds;
                    assert!((0..3).all(|k| b.lo_m[k] <= p[k] && p[k] <= b.hi_m[k]));
                    assert_eq!(b.distance_m(*p), 0.0);
                }
            }
            (next, next_vertex) = (cl.end, cl.vertices_end);
        }
        assert_eq!(next as usize, corners.len());
        let b = c.clusters[0].bounds;
        let out = [b.hi_m[0] + 3.0, b.hi_m[1] + 4.0, 0.5 * (b.lo_m[2] + b.hi_m[2])];
        assert!((b.distance_m(out) - 5.0).abs() < 1e-12);
        // the groups: every GROUP_CLUSTERS clusters in order, each box round its clusters'
        assert_eq!(c.groups.len(), c.clusters.len().div_ceil(GROUP_CLUSTERS));
        let mut next = 0;
        for g in &c.groups {
            assert_eq!(g.start, next);
            assert!(g.end > g.start && (g.end - g.start) as usize <= GROUP_CLUSTERS);
            for cl in &c.clusters[g.start as usize..g.end as usize] {
                let (inner, outer) = (cl.bounds, g.bounds);
                assert!((0..3).all(|k| outer.lo_m[k] <= inner.lo_m[k] && inner.hi_m[k] <= outer.hi_m[k]));
            }
            next = g.end;
        }
        assert_eq!(next as usize, c.clusters.len());
    }

    #[test]
    fn corners_shared_by_a_clusters_triangles_are_stored_once() {
        // a strip of 4 L triangles (L = LEAF_TRIANGLES) over 2 (2 L + 1) grid points: each
        // inner corner is shared by three triangles, so the 4 full clusters of L triangles
        // keep L + 2 corners each, not 3 L
        let p = |i: usize, j: usize| [i as f64 * 0.5, 0.0, j as f64];
        let corners: Vec<[[f64; 3]; 3]> = (0..2 * LEAF_TRIANGLES)
            .flat_map(|i| {
                [
                    [p(i, 0), p(i + 1, 0), p(i, 1)],
                    [p(i + 1, 0), p(i + 1, 1), p(i, 1)],
                ]
            })
            .collect();
        let c = RasterClusters::build(&corners);
        assert_eq!(c.clusters.len(), 4, "full leaves");
        for cl in &c.clusters {
            assert_eq!((cl.end - cl.start) as usize, LEAF_TRIANGLES);
            assert_eq!((cl.vertices_end - cl.vertices_start) as usize, LEAF_TRIANGLES + 2);
        }
    }
}
