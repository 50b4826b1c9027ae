//! The triangles grouped into small spatial clusters for [`super::SweepRaster`]: each cluster
//! has a bounding box, so a sweep can visit the clusters nearest first and skip a whole
//! cluster when every beam that could reach it has already hit something nearer.

/// Triangles per cluster at most.
const LEAF_TRIANGLES: usize = 8;

/// A run of triangles `start..end` of [`RasterClusters::corners_m`] and their box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Cluster {
    pub lo_m: [f64; 3],
    pub hi_m: [f64; 3],
    pub start: u32,
    pub end: u32,
}

impl Cluster {
    /// Distance from `p` to the box, m (0 inside): a lower bound on every beam's distance to
    /// the cluster's triangles.
    pub fn distance_m(&self, p: [f64; 3]) -> f64 {
        let gap = |k: usize| (self.lo_m[k] - p[k]).max(p[k] - self.hi_m[k]).max(0.0);
        let (x, y, z) = (gap(0), gap(1), gap(2));
        (x * x + y * y + z * z).sqrt()
    }
}

/// The triangles (corners in f64, world frame) reordered cluster after cluster.
#[derive(Debug, Clone)]
pub(crate) struct RasterClusters {
    pub corners_m: Vec<[[f64; 3]; 3]>,
    pub clusters: Vec<Cluster>,
}

impl RasterClusters {
    /// Median splits of the centroids along the box's longest axis until at most
    /// `LEAF_TRIANGLES` remain: the leaves, in order, are the clusters.
    pub fn build(corners_m: &[[[f64; 3]; 3]]) -> Self {
        let centroid = |t: &[[f64; 3]; 3]| [0, 1, 2].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0);
        let mut order: Vec<(usize, [f64; 3])> = corners_m.iter().map(centroid).enumerate().collect();
        let mut out = RasterClusters {
            corners_m: Vec::with_capacity(corners_m.len()),
            clusters: Vec::with_capacity(corners_m.len() / LEAF_TRIANGLES + 1),
        };
        split(&mut order, corners_m, &mut out);
        out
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
        let start = out.corners_m.len() as u32;
        let (lo, hi) = aabb_m(items.iter().flat_map(|(i, _)| corners_m[*i]));
        out.corners_m.extend(items.iter().map(|(i, _)| corners_m[*i]));
        if !items.is_empty() {
            out.clusters.push(Cluster {
                lo_m: lo,
                hi_m: hi,
                start,
                end: out.corners_m.len() as u32,
            });
        }
        return;
    }
    let (lo, hi) = aabb_m(items.iter().map(|(_, c)| *c));
    let axis = (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .unwrap_or(0);
    let mid = items.len() / 2;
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
        let c = RasterClusters::build(&corners);
        assert_eq!(c.corners_m.len(), corners.len());
        let mut seen = c.corners_m.clone();
        let mut want = corners.clone();
        let key = |t: &[[f64; 3]; 3]| t.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
        seen.sort_by_key(key);
        want.sort_by_key(key);
        assert_eq!(seen, want, "a permutation of the triangles");
        let mut next = 0;
        for cl in &c.clusters {
            assert_eq!(cl.start, next);
            assert!(cl.end > cl.start && (cl.end - cl.start) as usize <= LEAF_TRIANGLES);
            for t in &c.corners_m[cl.start as usize..cl.end as usize] {
                for p in t {
                    assert!((0..3).all(|k| cl.lo_m[k] <= p[k] && p[k] <= cl.hi_m[k]));
                    assert_eq!(cl.distance_m(*p), 0.0);
                }
            }
            next = cl.end;
        }
        assert_eq!(next as usize, corners.len());
        let cl = c.clusters[0];
        let out = [
            cl.hi_m[0] + 3.0,
            cl.hi_m[1] + 4.0,
            0.5 * (cl.lo_m[2] + cl.hi_m[2]),
        ];
        assert!((cl.distance_m(out) - 5.0).abs() < 1e-12);
    }
}
