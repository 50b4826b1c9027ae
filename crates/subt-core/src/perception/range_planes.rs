//! The roof (`z+`) and floor (`z-`) planes from single range readings along the body's
//! z axis: the upward range finder of the paper (Section 4) and a downward one (the height
//! sensor). Used when there is no point cloud (`cloud_to_scan` gives both from the cloud).

use super::beam_class::{classify_reading, BeamClass};
use super::laser_scan::{RangeReading, ScanError};
use super::planes::ConstraintPlane;
use super::planes_from_scan::Levelling;
use super::settings::PerceptionSettings;

/// Below this `cos(phi) cos(theta)` (tilt beyond about 84 deg) a beam along body z says
/// nothing about the roof or the floor: no plane.
pub const MIN_COS_TILT: f64 = 0.1;

/// The distance of a horizontal plane seen along body `z` (up for the roof, down for the
/// floor): the reading's class (rules 1 to 8 of [`PerceptionSettings`]), and for a return
/// `r cos(phi) cos(theta)`, for no return within range `range_max_m cos(phi) cos(theta)` (free
/// up to there); `None` for an invalid reading or a tilt past [`MIN_COS_TILT`].
fn vertical_distance_m(
    reading: &RangeReading,
    levelling: Levelling,
    settings: &PerceptionSettings,
) -> Result<(BeamClass, Option<f64>), ScanError> {
    reading.validate()?;
    let class = classify_reading(
        reading.range_m,
        reading.range_min_m,
        reading.range_max_m,
        settings,
    );
    let cos_tilt = levelling.cos_tilt();
    if cos_tilt.is_nan() || cos_tilt < MIN_COS_TILT {
        return Ok((class, None));
    }
    let range_m = match class {
        BeamClass::Return(r) => Some(r),
        BeamClass::NoReturn => Some(reading.range_max_m),
        BeamClass::Invalid | BeamClass::Dropout => None,
    };
    Ok((class, range_m.map(|r| r * cos_tilt)))
}

/// The roof plane `(0, 0, 1)` from the upward reading (along body `+z`): at the range times
/// `cos(phi) cos(theta)` (a horizontal roof, levelled); `None` when the reading is unusable
/// or the vehicle is tilted past [`MIN_COS_TILT`].
///
/// # Errors
/// [`ScanError::BadUpwardRangeLimits`] when the reading's limits cannot be interpreted.
pub fn roof_from_range(
    up: &RangeReading,
    levelling: Levelling,
    settings: &PerceptionSettings,
) -> Result<Option<ConstraintPlane>, ScanError> {
    let (_, d) = vertical_distance_m(up, levelling, settings)?;
    Ok(d.map(|distance_m| ConstraintPlane {
        normal: [0.0, 0.0, 1.0],
        distance_m,
    }))
}

/// The floor plane `(0, 0, -1)` from the downward reading (along body `-z`): at the range
/// times `cos(phi) cos(theta)`; the OCP keeps it at its own safety distance
/// `perception.floor_safety_distance_m` (`d_s_floor`). `None` when the reading is unusable
/// or the tilt is past [`MIN_COS_TILT`].
///
/// # Errors
/// [`ScanError::BadDownwardRangeLimits`] when the reading's limits cannot be interpreted.
pub fn floor_from_range(
    down: &RangeReading,
    levelling: Levelling,
    settings: &PerceptionSettings,
) -> Result<Option<ConstraintPlane>, ScanError> {
    let (_, d) =
        vertical_distance_m(down, levelling, settings).map_err(|_| ScanError::BadDownwardRangeLimits {
            min_m: down.range_min_m,
            max_m: down.range_max_m,
        })?;
    Ok(d.map(|distance_m| ConstraintPlane {
        normal: [0.0, 0.0, -1.0],
        distance_m,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reading(range_m: f64) -> RangeReading {
        RangeReading {
            range_m,
            range_min_m: 0.1,
            range_max_m: 8.0,
        }
    }

    #[test]
    fn floor_is_the_range_times_cos_tilt() {
        let s = PerceptionSettings::default();
        let l = Levelling {
            roll_rad: 0.2,
            pitch_rad: -0.3,
        };
        let floor = floor_from_range(&reading(1.5), l, &s).unwrap().unwrap();
        assert_eq!(floor.normal, [0.0, 0.0, -1.0]);
        assert!(floor.is_floor());
        assert!((floor.distance_m - 1.5 * 0.2f64.cos() * 0.3f64.cos()).abs() < 1e-15);
        // Level: the range itself; no return: free up to range_max.
        let level = floor_from_range(&reading(1.5), Levelling::LEVEL, &s)
            .unwrap()
            .unwrap();
        assert_eq!(level.distance_m, 1.5);
        let free = floor_from_range(&reading(f64::INFINITY), Levelling::LEVEL, &s)
            .unwrap()
            .unwrap();
        assert_eq!(free.distance_m, 8.0);
        // Unusable reading, or on its side: nothing.
        assert_eq!(floor_from_range(&reading(f64::NAN), l, &s).unwrap(), None);
        let side = Levelling {
            roll_rad: 1.5,
            pitch_rad: 0.0,
        };
        assert_eq!(floor_from_range(&reading(1.0), side, &s).unwrap(), None);
        let nan = Levelling {
            roll_rad: f64::NAN,
            pitch_rad: 0.0,
        };
        assert_eq!(floor_from_range(&reading(1.0), nan, &s).unwrap(), None);
        let bad = RangeReading {
            range_max_m: 0.0,
            ..reading(1.0)
        };
        assert!(matches!(
            floor_from_range(&bad, l, &s),
            Err(ScanError::BadDownwardRangeLimits { .. })
        ));
    }

    #[test]
    fn roof_points_up() {
        let s = PerceptionSettings::default();
        let roof = roof_from_range(&reading(2.0), Levelling::LEVEL, &s)
            .unwrap()
            .unwrap();
        assert_eq!((roof.normal, roof.distance_m), ([0.0, 0.0, 1.0], 2.0));
        assert!(!roof.is_floor());
    }
}
