//! Progress along the world's centreline path, tracked *locally*: each update searches only
//! the stretch within [`PathTracker::WINDOW_M`] of the last position, so a path that passes
//! the same junction twice (a loop) does not make the progress jump between its visits.

use crate::world::World;

/// Progress along a polyline path (horizontal projection).
#[derive(Debug, Clone)]
pub struct PathTracker {
    points_m: Vec<[f64; 2]>,
    cumulative_m: Vec<f64>,
    along_m: f64,
}

impl PathTracker {
    /// Half-width of the searched stretch, m.
    pub const WINDOW_M: f64 = 10.0;

    /// A tracker for `world`'s path starting at the global projection of
    /// `start_world_m`, or `None` without a path.
    pub fn new(world: &World, start_world_m: [f64; 3]) -> Option<Self> {
        let path = world.path_world_m();
        if path.is_empty() {
            return None;
        }
        let points_m: Vec<[f64; 2]> = path.iter().map(|p| [p[0], p[1]]).collect();
        let mut cumulative_m = Vec::with_capacity(points_m.len());
        let mut total = 0.0;
        for i in 0..points_m.len() {
            if i > 0 {
                let (a, b) = (points_m[i - 1], points_m[i]);
                total += ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            }
            cumulative_m.push(total);
        }
        let mut tracker = PathTracker {
            points_m,
            cumulative_m,
            along_m: 0.0,
        };
        tracker.along_m = tracker.project(start_world_m, None).0;
        Some(tracker)
    }

    /// Length of the path, m.
    pub fn length_m(&self) -> f64 {
        self.cumulative_m.last().copied().unwrap_or(0.0)
    }

    /// The last progress, m along the path.
    pub fn along_m(&self) -> f64 {
        self.along_m
    }

    /// Moves to `position_world_m`: `(along_m, off_path_m)`, searching near the last
    /// progress only. No allocation.
    pub fn update(&mut self, position_world_m: [f64; 3]) -> (f64, f64) {
        let (along, off) = self.project(position_world_m, Some(self.along_m));
        self.along_m = along;
        (along, off)
    }

    fn project(&self, p: [f64; 3], near_m: Option<f64>) -> (f64, f64) {
        let pts = &self.points_m;
        let first = pts[0];
        let mut best = (
            0.0,
            ((p[0] - first[0]).powi(2) + (p[1] - first[1]).powi(2)).sqrt(),
        );
        let mut best_found = near_m.is_none_or(|n| n <= Self::WINDOW_M);
        for i in 1..pts.len() {
            if let Some(n) = near_m {
                if self.cumulative_m[i] < n - Self::WINDOW_M || self.cumulative_m[i - 1] > n + Self::WINDOW_M
                {
                    continue;
                }
            }
            let (a, b) = (pts[i - 1], pts[i]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let t = if len2 > 0.0 {
                (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (qx, qy) = (a[0] + t * dx, a[1] + t * dy);
            let off = ((p[0] - qx).powi(2) + (p[1] - qy).powi(2)).sqrt();
            if !best_found || off < best.1 {
                let along = self.cumulative_m[i - 1] + t * (self.cumulative_m[i] - self.cumulative_m[i - 1]);
                best = (along, off);
                best_found = true;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{CrossSection, TunnelSpec};

    #[test]
    fn a_loop_back_to_a_junction_does_not_jump() {
        let world = TunnelSpec::straight(20.0, CrossSection::rectangular(4.0, 3.0))
            .build_world()
            .unwrap();
        // out along x, then a square loop back to (10, 0)
        let path = vec![
            [0.0, 0.0, 1.0],
            [10.0, 0.0, 1.0],
            [20.0, 0.0, 1.0],
            [20.0, -10.0, 1.0],
            [10.0, -10.0, 1.0],
            [10.0, 0.0, 1.0],
        ];
        let world = World::from_mesh("loop", world.mesh().clone(), None, path).unwrap();
        let mut t = PathTracker::new(&world, [1.0, 0.0, 1.0]).unwrap();
        assert!((t.along_m() - 1.0).abs() < 1e-9);
        for k in 0..=90 {
            t.update([1.0 + 0.1 * k as f64, -0.3, 1.0]);
        }
        // at (10, -0.3): the global nearest is the loop's last leg (along 59.7), the tracker
        // stays on the first leg
        assert!((t.along_m() - 10.0).abs() < 1e-9, "{}", t.along_m());
        assert_eq!(t.length_m(), 50.0);
    }
}
