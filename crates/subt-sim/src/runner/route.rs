//! Route hints of the simulator's mission (`[[mission.route]]`, see `mission.rs`): the
//! declared stretches of the world's path and the operator's view of the path ahead.

use serde::{Deserialize, Serialize};
use subt_core::perception::wrap_angle_rad;

use crate::error::SimError;

/// A stretch of the world's path with a route hint (`[[mission.route]]`): between
/// `from_along_m` and `to_along_m` (m along the path) the operator points at the path ahead.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RouteStretch {
    /// Start of the stretch, m along the path.
    pub from_along_m: f64,
    /// End of the stretch, m along the path (> `from_along_m`).
    pub to_along_m: f64,
    /// How far ahead along the path the operator points, m. Default 5.
    #[serde(default = "default_lookahead_m")]
    pub lookahead_m: f64,
}

fn default_lookahead_m() -> f64 {
    5.0
}

impl RouteStretch {
    /// Checks the stretch, the `k`-th of `[[mission.route]]`; errors name it.
    pub fn validate(&self, k: usize) -> Result<(), SimError> {
        let r = self;
        let ok = r.from_along_m.is_finite() && r.to_along_m.is_finite() && r.from_along_m >= 0.0;
        if !(ok && r.to_along_m > r.from_along_m) {
            return Err(SimError::bad(
                format!("mission.route[{k}]"),
                format!(
                    "needs finite 0 <= from_along_m < to_along_m, got {} .. {}",
                    r.from_along_m, r.to_along_m
                ),
            ));
        }
        if !(r.lookahead_m.is_finite() && r.lookahead_m > 0.0) {
            return Err(SimError::bad(
                format!("mission.route[{k}].lookahead_m"),
                format!("must be finite and > 0, got {}", r.lookahead_m),
            ));
        }
        Ok(())
    }
}

/// The world's path as the operator sees it: horizontal points and their arc lengths.
#[derive(Debug, Clone, Default)]
pub(super) struct PathGeometry {
    points_m: Vec<[f64; 2]>,
    cumulative_m: Vec<f64>,
}

impl PathGeometry {
    pub(super) fn new(path_world_m: &[[f64; 3]]) -> Self {
        let points_m: Vec<[f64; 2]> = path_world_m.iter().map(|p| [p[0], p[1]]).collect();
        let mut cumulative_m = Vec::with_capacity(points_m.len());
        let mut total = 0.0;
        for (i, p) in points_m.iter().enumerate() {
            if i > 0 {
                let q = points_m[i - 1];
                total += (p[0] - q[0]).hypot(p[1] - q[1]);
            }
            cumulative_m.push(total);
        }
        PathGeometry {
            points_m,
            cumulative_m,
        }
    }

    /// The point `along_m` along the path (clamped to its ends); `None` without a path.
    fn point_at(&self, along_m: f64) -> Option<[f64; 2]> {
        let last = *self.cumulative_m.last()?;
        let s = along_m.clamp(0.0, last);
        let i = self.cumulative_m.partition_point(|c| *c < s).max(1);
        let Some(b) = self.points_m.get(i) else {
            return self.points_m.last().copied();
        };
        let (a, (ca, cb)) = (
            self.points_m[i - 1],
            (self.cumulative_m[i - 1], self.cumulative_m[i]),
        );
        let t = if cb > ca { (s - ca) / (cb - ca) } else { 0.0 };
        Some([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
    }

    /// World-frame bearing of the chord from `from_m` to `to_m` along the path, rad; `None`
    /// when the chord is shorter than 1 cm (at an end) or there is no path.
    fn chord_bearing_rad(&self, from_m: f64, to_m: f64) -> Option<f64> {
        let (a, b) = (self.point_at(from_m)?, self.point_at(to_m)?);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        (dx.hypot(dy) > 0.01).then(|| dy.atan2(dx))
    }
}

/// The hint at `along_m` \[rad\], body frame: inside one of `route`'s stretches, the bearing
/// of the chord from the path at `along_m` to the path `lookahead_m` further on (back along
/// it when `homebound`), minus the true yaw `yaw_rad`, wrapped; otherwise `None`. No
/// allocation.
pub(super) fn route_hint_rad(
    route: &[RouteStretch],
    path: &PathGeometry,
    along_m: f64,
    homebound: bool,
    yaw_rad: f64,
) -> Option<f64> {
    let along = Some(along_m).filter(|a| a.is_finite())?;
    let stretch = route
        .iter()
        .find(|r| (r.from_along_m..=r.to_along_m).contains(&along))?;
    let ahead = if homebound {
        along - stretch.lookahead_m
    } else {
        along + stretch.lookahead_m
    };
    let bearing = path.chord_bearing_rad(along, ahead)?;
    let hint = wrap_angle_rad(bearing - yaw_rad);
    hint.is_finite().then_some(hint)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::MissionSettings;

    #[test]
    fn bad_route_stretches_are_named() {
        let bad = |r: RouteStretch| {
            MissionSettings {
                route: vec![
                    RouteStretch {
                        from_along_m: 1.0,
                        to_along_m: 2.0,
                        lookahead_m: 5.0,
                    },
                    r,
                ],
                ..MissionSettings::default()
            }
            .validate()
            .unwrap_err()
            .to_string()
        };
        let ok = RouteStretch {
            from_along_m: 10.0,
            to_along_m: 20.0,
            lookahead_m: 5.0,
        };
        assert!(bad(RouteStretch {
            to_along_m: 10.0,
            ..ok
        })
        .contains("mission.route[1]"));
        assert!(bad(RouteStretch {
            from_along_m: f64::NAN,
            ..ok
        })
        .contains("mission.route[1]"));
        assert!(bad(RouteStretch {
            lookahead_m: 0.0,
            ..ok
        })
        .contains("mission.route[1].lookahead_m"));
    }

    #[test]
    fn homebound_points_back_along_the_path() {
        let path = PathGeometry::new(&[[0.0, 0.0, 1.0], [20.0, 0.0, 1.0], [20.0, 20.0, 1.0]]);
        let route = [RouteStretch {
            from_along_m: 15.0,
            to_along_m: 25.0,
            lookahead_m: 5.0,
        }];
        // at (20, 2) heading south (yaw -90 deg) on the way back: the chord to (17, 0)
        let h = route_hint_rad(&route, &path, 22.0, true, -std::f64::consts::FRAC_PI_2).unwrap();
        let want = (-2.0f64).atan2(-3.0) + std::f64::consts::FRAC_PI_2;
        assert!(
            (h - want).abs() < 1e-12,
            "{} vs {}",
            h.to_degrees(),
            want.to_degrees()
        );
        assert_eq!(route_hint_rad(&route, &path, f64::NAN, false, 0.0), None);
    }
}
