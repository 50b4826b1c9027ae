//! The five obstacle distances `[x+, x-, y+, y-, z+]` from a scan and an upward reading.

use std::f64::consts::{FRAC_PI_2, PI};

use super::beam_class::{beam_classes, classify_reading, BeamClass};
use super::laser_scan::{wrap_angle_rad, LaserScan, RangeReading, ScanError};
use super::settings::{PerceptionSettings, SectorProjection};
use crate::model::N_OBSTACLES;

/// Indices of the four horizontal axes (x+, x-, y+, y-) in the obstacle order of
/// [`crate::model::OBSTACLE_NAMES`]; index 4 (z+) comes from the upward reading.
pub const HORIZONTAL_AXES: [usize; 4] = [0, 1, 2, 3];

/// Index of `z+` in the obstacle order.
const Z_PLUS: usize = 4;

/// Tolerance on a sector's edge \[rad\], so that a beam at exactly the half-width is inside
/// despite rounding (`-pi/2 + 70 * pi/180` is 20 deg from `+y` up to a few ulps).
const SECTOR_EDGE_EPS_RAD: f64 = 1e-9;

/// Direction of horizontal axis `axis` in the body frame \[rad\] (x+: 0, x-: pi, y+: pi/2,
/// y-: -pi/2); `None` for z+ or an index out of range.
pub fn axis_angle_rad(axis: usize) -> Option<f64> {
    match axis {
        0 => Some(0.0),
        1 => Some(PI),
        2 => Some(FRAC_PI_2),
        3 => Some(-FRAC_PI_2),
        _ => None,
    }
}

/// How many beams of one sector fell in each class (the diagnostic of one distance).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SectorBeams {
    /// Beams with an echo.
    pub returns: usize,
    /// Beams with no echo within range (count as free up to `range_max_m`).
    pub no_returns: usize,
    /// Beams skipped as invalid (NaN, 0, below `range_min_m`, ... by the settings).
    pub invalid: usize,
    /// No-return beams skipped by the dropout guard.
    pub dropouts: usize,
}

impl SectorBeams {
    /// Usable beams: returns and no-returns.
    pub fn valid(&self) -> usize {
        self.returns + self.no_returns
    }

    /// Skipped beams: invalid and dropouts.
    pub fn skipped(&self) -> usize {
        self.invalid + self.dropouts
    }
}

/// The five obstacle distances and what they rest on.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObstacleDistances {
    /// Distance to each obstacle plane `[x+, x-, y+, y-, z+]` \[m\] (the OCP's `d^a`), body
    /// frame; `None` = unknown (the sector has no usable beam, the scan does not cover it,
    /// or there is no upward reading). A sector whose usable beams are all no-returns reads
    /// `range_max_m` (projected): "free at least that far".
    pub distances_m: [Option<f64>; N_OBSTACLES],
    /// Beam counts per sector, same order.
    pub beams: [SectorBeams; N_OBSTACLES],
}

/// The horizontal sector that a beam at `angle_rad` (wrapped) falls in, and its angle from
/// that sector's axis.
fn sector_of(angle_rad: f64, half_width_rad: f64) -> Option<(usize, f64)> {
    HORIZONTAL_AXES.iter().find_map(|&axis| {
        let offset = wrap_angle_rad(angle_rad - axis_angle_rad(axis)?);
        (offset.abs() <= half_width_rad).then_some((axis, offset))
    })
}

/// What one usable beam says about the strip that the vehicle sweeps along its sector's
/// axis (see [`PerceptionSettings::swept_half_width_m`]).
#[derive(Debug, Clone, Copy, PartialEq)]
enum StripEvidence {
    /// A return inside the strip: an obstacle at this distance along the axis \[m\].
    Obstacle(f64),
    /// No obstacle in the strip along this beam, up to this distance along the axis \[m\]:
    /// where the beam leaves the strip, or its range (`range_max_m` for a no-return).
    FreeUpTo(f64),
}

/// The evidence of a beam at `offset_rad` from the axis: a return at `range_m`, or no
/// return (`None`) from a sensor that sees to `range_max_m`.
fn strip_evidence(
    range_m: Option<f64>,
    range_max_m: f64,
    offset_rad: f64,
    settings: &PerceptionSettings,
) -> StripEvidence {
    let half_m = settings.swept_half_width_m;
    let (along, across) = match settings.projection {
        SectorProjection::Projected => (offset_rad.cos(), offset_rad.sin().abs()),
        SectorProjection::Raw => (1.0, offset_rad.sin().abs()),
    };
    // Range at which the beam leaves the strip (inf for a beam on the axis or no strip).
    let exit_range_m = half_m / offset_rad.sin().abs();
    match range_m {
        Some(r) if r * across <= half_m => StripEvidence::Obstacle(r * along),
        Some(_) => StripEvidence::FreeUpTo(exit_range_m * along),
        None => StripEvidence::FreeUpTo(range_max_m.min(exit_range_m) * along),
    }
}

/// The distances to the five obstacle planes seen by `scan` (x+, x-, y+, y-) and the
/// upward reading `upward` (z+; `None` when there is no upward sensor).
///
/// Each horizontal sector holds the beams within
/// [`sector_half_width_deg`](PerceptionSettings::sector_half_width_deg) of its axis; each beam
/// is classified by [`PerceptionSettings`]' rules (including the dropout guard). A sector's
/// distance is that of the nearest return inside the strip swept along its axis
/// ([`swept_half_width_m`](PerceptionSettings::swept_half_width_m)), `r cos(delta)` (or `r`,
/// see [`SectorProjection`]); with no return in the strip, how far the usable beams show
/// the strip free (the farthest point where one of them leaves the strip, or
/// `range_max_m` along a no-return). Works for any number of beams, any span and any
/// `angle_min`; a sector without usable beams, or that the scan does not cover, is `None`.
///
/// One pass over the beams, no allocation: `O(n k)` for `n` beams and a dropout guard of
/// `k` beams.
///
/// # Errors
/// [`ScanError`] when the scan (no beams, non-finite or zero angles, bad range limits) or
/// the upward reading's limits cannot be interpreted. Bad readings are never an error.
pub fn obstacle_distances(
    scan: &LaserScan,
    upward: Option<&RangeReading>,
    settings: &PerceptionSettings,
) -> Result<ObstacleDistances, ScanError> {
    scan.validate()?;
    if let Some(up) = upward {
        up.validate()?;
    }
    let mut out = ObstacleDistances::default();
    // Per horizontal axis: nearest obstacle in the strip, and how far the strip is seen free.
    let mut nearest_m = [f64::INFINITY; 4];
    let mut free_m = [0.0_f64; 4];
    let half_width_rad = settings.sector_half_width_deg.to_radians() + SECTOR_EDGE_EPS_RAD;
    for (i, class) in beam_classes(scan, settings) {
        let Some((axis, offset_rad)) = sector_of(scan.beam_angle_rad(i), half_width_rad) else {
            continue;
        };
        let count = &mut out.beams[axis];
        let range_m = match class {
            BeamClass::Return(r) => {
                count.returns += 1;
                Some(r)
            }
            BeamClass::NoReturn => {
                count.no_returns += 1;
                None
            }
            BeamClass::Invalid => {
                count.invalid += 1;
                continue;
            }
            BeamClass::Dropout => {
                count.dropouts += 1;
                continue;
            }
        };
        match strip_evidence(range_m, scan.range_max_m, offset_rad, settings) {
            StripEvidence::Obstacle(d) => nearest_m[axis] = nearest_m[axis].min(d),
            StripEvidence::FreeUpTo(d) => free_m[axis] = free_m[axis].max(d),
        }
    }
    for axis in HORIZONTAL_AXES {
        if out.beams[axis].valid() > 0 {
            let d = if nearest_m[axis].is_finite() {
                nearest_m[axis]
            } else {
                free_m[axis]
            };
            out.distances_m[axis] = Some(d);
        }
    }
    if let Some(up) = upward {
        let count = &mut out.beams[Z_PLUS];
        let reading = upward_distance(up, settings);
        match reading.class {
            BeamClass::Return(_) => count.returns += 1,
            BeamClass::NoReturn => count.no_returns += 1,
            BeamClass::Invalid | BeamClass::Dropout => count.invalid += 1,
        }
        out.distances_m[Z_PLUS] = reading.distance_m;
    }
    Ok(out)
}

/// What one upward reading says about `z+`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpwardDistance {
    /// The reading's class (rules 1 to 8 of [`PerceptionSettings`]).
    pub class: BeamClass,
    /// The `z+` distance \[m\]: the range of a return, the sensor's `range_max_m` for no
    /// return within range (free up to there; `None` if that limit is not finite), `None` for
    /// an unusable reading.
    pub distance_m: Option<f64>,
}

/// Classifies the upward range reading (`sensor_msgs/Range`) and gives its `z+` distance;
/// [`obstacle_distances`] uses it for the scan's `z+`, the navigator for a step without a scan.
pub fn upward_distance(up: &RangeReading, settings: &PerceptionSettings) -> UpwardDistance {
    let class = classify_reading(up.range_m, up.range_min_m, up.range_max_m, settings);
    let distance_m = match class {
        BeamClass::Return(r) => Some(r),
        BeamClass::NoReturn if up.range_max_m.is_finite() => Some(up.range_max_m),
        BeamClass::NoReturn | BeamClass::Invalid | BeamClass::Dropout => None,
    };
    UpwardDistance { class, distance_m }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sector_beam_counts_add_up() {
        let b = SectorBeams {
            returns: 1,
            no_returns: 2,
            invalid: 3,
            dropouts: 5,
        };
        assert_eq!(b.valid(), 3);
        assert_eq!(b.skipped(), 8);
    }

    #[test]
    fn upward_reading_gives_its_range_the_free_limit_or_nothing() {
        let s = PerceptionSettings::default();
        let up = |range_m, range_max_m| RangeReading {
            range_m,
            range_min_m: 0.1,
            range_max_m,
        };
        assert_eq!(upward_distance(&up(1.8, 8.0), &s).distance_m, Some(1.8));
        let free = upward_distance(&up(f64::INFINITY, 8.0), &s);
        assert_eq!((free.class, free.distance_m), (BeamClass::NoReturn, Some(8.0)));
        // a no-return of a sensor without a finite limit says nothing about z+
        assert_eq!(
            upward_distance(&up(f64::INFINITY, f64::INFINITY), &s).distance_m,
            None
        );
        assert_eq!(upward_distance(&up(f64::NAN, 8.0), &s).distance_m, None);
    }

    #[test]
    fn the_upward_reading_is_counted_in_the_z_plus_beams() {
        let s = PerceptionSettings::default();
        let scan = LaserScan {
            angle_min_rad: -PI,
            angle_increment_rad: PI / 180.0,
            range_min_m: 0.1,
            range_max_m: 30.0,
            ranges: vec![2.0; 360],
        };
        let count = |range_m| {
            let up = RangeReading {
                range_m,
                range_min_m: 0.1,
                range_max_m: 8.0,
            };
            obstacle_distances(&scan, Some(&up), &s).unwrap().beams[Z_PLUS]
        };
        let one = |returns, no_returns, invalid| SectorBeams {
            returns,
            no_returns,
            invalid,
            dropouts: 0,
        };
        assert_eq!(count(1.8), one(1, 0, 0));
        assert_eq!(count(f64::INFINITY), one(0, 1, 0));
        assert_eq!(count(f64::NAN), one(0, 0, 1));
        let none = obstacle_distances(&scan, None, &s).unwrap().beams[Z_PLUS];
        assert_eq!(none, SectorBeams::default());
    }
}
