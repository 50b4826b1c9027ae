//! The constraint half-planes ([`ConstraintPlane`], [`PlaneSet`], [`K_MAX`]) that bound the
//! free space around the vehicle, in a fixed-size set (the OCP keeps a fixed size whatever the
//! scan shows). Made by `planes_from_scan` (walls), `roof_from_range` / `floor_from_range`
//! and the point-cloud reduction.

/// One constraint half-plane in the yaw-free body frame (FLU, levelled): the free side is
/// `n . p < d` for points p relative to the vehicle; `d` = distance of the vehicle to the
/// plane [m] (>= 0 when outside it).
///
/// `normal` is a unit vector pointing from the vehicle towards the obstacle. A wall seen by a
/// scan has a horizontal normal, the roof `(0, 0, 1)`, the floor `(0, 0, -1)` (with its own
/// safety distance, `perception.floor_safety_distance_m`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstraintPlane {
    /// Unit normal, from the vehicle towards the obstacle (levelled body frame).
    pub normal: [f64; 3],
    /// Distance of the vehicle to the plane along `normal` \[m\].
    pub distance_m: f64,
}

impl ConstraintPlane {
    /// An inactive slot: normal zero, distance infinite (no point is ever behind it).
    pub const INACTIVE: ConstraintPlane = ConstraintPlane {
        normal: [0.0; 3],
        distance_m: f64::INFINITY,
    };

    /// `n . p` for a point `p` relative to the vehicle \[m\]: the point is on the obstacle
    /// side (outside the free region) when this is `>= distance_m`.
    #[inline]
    pub fn along_normal_m(&self, p_m: [f64; 3]) -> f64 {
        self.normal[0] * p_m[0] + self.normal[1] * p_m[1] + self.normal[2] * p_m[2]
    }

    /// True for the floor's normal `(0, 0, -1)`.
    pub fn is_floor(&self) -> bool {
        self.normal == [0.0, 0.0, -1.0]
    }
}

/// The number of plane slots of the OCP (`K_max`).
pub const K_MAX: usize = 12;

/// Slots of [`K_MAX`] kept for the roof (`z+`) and the floor (`z-`); the walls from a scan
/// get at most `K_MAX - RESERVED_VERTICAL_SLOTS`.
pub const RESERVED_VERTICAL_SLOTS: usize = 2;

/// A fixed-capacity set of up to K_MAX planes (no allocation); unused slots are inactive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneSet {
    planes: [ConstraintPlane; K_MAX],
    len: usize,
}

impl Default for PlaneSet {
    fn default() -> Self {
        Self::new()
    }
}

impl PlaneSet {
    /// An empty set (every slot [`ConstraintPlane::INACTIVE`]).
    pub const fn new() -> Self {
        PlaneSet {
            planes: [ConstraintPlane::INACTIVE; K_MAX],
            len: 0,
        }
    }

    /// Adds a plane; returns `false` (and changes nothing) when the set is full.
    pub fn push(&mut self, plane: ConstraintPlane) -> bool {
        if self.len == K_MAX {
            return false;
        }
        self.planes[self.len] = plane;
        self.len += 1;
        true
    }

    /// The active planes, in the order they were pushed.
    pub fn iter(&self) -> std::slice::Iter<'_, ConstraintPlane> {
        self.as_slice().iter()
    }

    /// The active planes as a slice.
    pub fn as_slice(&self) -> &[ConstraintPlane] {
        &self.planes[..self.len]
    }

    /// The active planes, mutable (their number cannot change through it).
    pub fn as_mut_slice(&mut self) -> &mut [ConstraintPlane] {
        &mut self.planes[..self.len]
    }

    /// All `K_MAX` slots, active ones first, then inactive ones (what a fixed-size OCP reads).
    pub fn slots(&self) -> &[ConstraintPlane; K_MAX] {
        &self.planes
    }

    /// Number of active planes.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when no plane is active.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// True when every slot is active.
    pub fn is_full(&self) -> bool {
        self.len == K_MAX
    }

    /// Makes every slot inactive.
    pub fn clear(&mut self) {
        self.planes = [ConstraintPlane::INACTIVE; K_MAX];
        self.len = 0;
    }

    /// The smallest `distance_m - n . p` over the active planes for a point `p` relative to
    /// the vehicle \[m\]: `> 0` inside the free region, `<= 0` on or behind some plane;
    /// `inf` for an empty set.
    pub fn free_margin_m(&self, p_m: [f64; 3]) -> f64 {
        self.iter()
            .map(|pl| pl.distance_m - pl.along_normal_m(p_m))
            .fold(f64::INFINITY, f64::min)
    }
}

impl<'a> IntoIterator for &'a PlaneSet {
    type Item = &'a ConstraintPlane;
    type IntoIter = std::slice::Iter<'a, ConstraintPlane>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_until_full_then_refuse() {
        let mut set = PlaneSet::new();
        assert!(set.is_empty() && !set.is_full());
        for k in 0..K_MAX {
            let p = ConstraintPlane {
                normal: [1.0, 0.0, 0.0],
                distance_m: k as f64,
            };
            assert!(set.push(p));
            assert!(!set.is_empty());
            assert_eq!(set.is_full(), k + 1 == K_MAX, "{} planes", k + 1);
            assert_eq!((&set).into_iter().count(), k + 1);
            assert_eq!((&set).into_iter().last(), Some(&p));
        }
        assert!(set.is_full());
        assert!(!set.push(ConstraintPlane::INACTIVE));
        assert_eq!(set.len(), K_MAX);
        assert_eq!(set.iter().map(|p| p.distance_m).sum::<f64>(), 66.0);
        set.clear();
        assert_eq!((set.len(), set.slots()[0]), (0, ConstraintPlane::INACTIVE));
    }

    #[test]
    fn free_margin_of_a_box() {
        let mut set = PlaneSet::new();
        for (n, d) in [
            ([1.0, 0.0, 0.0], 2.0),
            ([0.0, -1.0, 0.0], 1.0),
            ([0.0, 0.0, -1.0], 0.5),
        ] {
            set.push(ConstraintPlane {
                normal: n,
                distance_m: d,
            });
        }
        assert_eq!(set.free_margin_m([0.0; 3]), 0.5);
        assert_eq!(set.free_margin_m([1.5, 0.0, 0.0]), 0.5);
        assert!(set.free_margin_m([0.0, -1.2, 0.0]) < 0.0);
        assert!(set.as_slice()[2].is_floor());
        assert_eq!(PlaneSet::new().free_margin_m([9.0; 3]), f64::INFINITY);
    }
}
