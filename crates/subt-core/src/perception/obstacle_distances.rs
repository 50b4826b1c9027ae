//! The five obstacle distances `[x+, x-, y+, y-, z+]` from a scan and an upward reading.

use std::f64::consts::{FRAC_PI_2, PI};

use super::beam_class::{classify_beam_guarded, classify_reading, dropout_guard_beams, BeamClass};
use super::laser_scan::{wrap_angle_rad, LaserScan, RangeReading, ScanError};
use super::settings::{PerceptionSettings, SectorProjection};
use crate::model::N_OBSTACLES;

/// Indices of the four horizontal axes (x+, x-, y+, y-) in the obstacle order of
/// [`crate::model::OBSTACLE_NAMES`]; index 4 (z+) comes from the upward reading.
pub const HORIZONTAL_AXES: [usize; 4] = [0, 1, 2, 3];

/// Index of `z+` in the obstacle order.
const Z_PLUS: usize = 4;

/// Tolerance on a sector's edge [rad], so that a beam at exactly the half-width is inside
/// despite rounding (`-pi/2 + 70 * pi/180` is 20 deg from `+y` up to a few ulps).
const SECTOR_EDGE_EPS_RAD: f64 = 1e-9;

/// Direction of horizontal axis `axis` in the body frame [rad] (x+: 0, x-: pi, y+: pi/2,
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
    /// Distance to each obstacle plane `[x+, x-, y+, y-, z+]` [m] (the OCP's `d^a`), body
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

/// The distances to the five obstacle planes seen by `scan` (x+, x-, y+, y-) and the
/// upward reading `upward` (z+; `None` when there is no upward sensor).
///
/// Each horizontal sector holds the beams within
/// [`sector_half_width_deg`](PerceptionSettings::sector_half_width_deg) of its axis; each beam
/// is classified by [`PerceptionSettings`]' rules (including the dropout guard), and the
/// sector's distance is the minimum over its usable beams of `r cos(delta)` (or `r`, see
/// [`SectorProjection`]), a no-return counting as `r = range_max_m`. Works for any number of
/// beams, any span and any `angle_min`; a sector that the scan does not cover is `None`.
///
/// No allocation; `O(n k)` for `n` beams and a dropout guard of `k` beams.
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
    let half_width_rad = settings.sector_half_width_deg.to_radians() + SECTOR_EDGE_EPS_RAD;
    let guard_beams = dropout_guard_beams(scan, settings);
    for i in 0..scan.ranges.len() {
        let Some((axis, offset_rad)) = sector_of(scan.beam_angle_rad(i), half_width_rad) else {
            continue;
        };
        let count = &mut out.beams[axis];
        let range_m = match classify_beam_guarded(scan, i, guard_beams, settings) {
            BeamClass::Return(r) => {
                count.returns += 1;
                r
            }
            BeamClass::NoReturn => {
                count.no_returns += 1;
                scan.range_max_m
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
        let distance_m = match settings.projection {
            SectorProjection::Projected => range_m * offset_rad.cos(),
            SectorProjection::Raw => range_m,
        };
        let slot = &mut out.distances_m[axis];
        *slot = Some(slot.map_or(distance_m, |d| d.min(distance_m)));
    }
    if let Some(up) = upward {
        let count = &mut out.beams[Z_PLUS];
        out.distances_m[Z_PLUS] = match classify_reading(up.range_m, up.range_min_m, up.range_max_m, settings)
        {
            BeamClass::Return(r) => {
                count.returns += 1;
                Some(r)
            }
            BeamClass::NoReturn => {
                count.no_returns += 1;
                Some(up.range_max_m)
            }
            BeamClass::Invalid | BeamClass::Dropout => {
                count.invalid += 1;
                None
            }
        };
    }
    Ok(out)
}
