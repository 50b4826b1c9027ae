//! One beam, one class: return, no return within range, invalid, or dropout.

use super::laser_scan::LaserScan;
use super::settings::{PerceptionSettings, ReadingMeaning};

/// What one beam says, after the rules of [`PerceptionSettings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BeamClass {
    /// An echo at this range [m] (`range_min_m <= r < range_max_m`, or `range_min_m` for a
    /// "too close" reading read as [`ReadingMeaning::ReturnAtRangeMin`]).
    Return(f64),
    /// No echo within range: free along the beam up to the sensor's `range_max_m`.
    NoReturn,
    /// Unusable reading (NaN, 0, below `range_min_m`, ... by the settings): skipped.
    Invalid,
    /// A no-return next to a near return (the dropout guard): skipped like invalid.
    Dropout,
}

impl BeamClass {
    /// True for a return or a no-return (the beam says something about free space).
    pub fn is_usable(&self) -> bool {
        matches!(self, BeamClass::Return(_) | BeamClass::NoReturn)
    }
}

fn from_meaning(meaning: ReadingMeaning, range_min_m: f64) -> BeamClass {
    match meaning {
        ReadingMeaning::Invalid => BeamClass::Invalid,
        ReadingMeaning::NoReturn => BeamClass::NoReturn,
        ReadingMeaning::ReturnAtRangeMin => BeamClass::Return(range_min_m),
    }
}

/// Classifies one reading `r` of a sensor with limits `[range_min_m, range_max_m)` by rules
/// 1 to 8 of [`PerceptionSettings`] (no dropout guard: that needs the neighbours).
pub fn classify_reading(
    range_m: f64,
    range_min_m: f64,
    range_max_m: f64,
    settings: &PerceptionSettings,
) -> BeamClass {
    let r = range_m;
    if r.is_nan() {
        from_meaning(settings.nan_reading, range_min_m)
    } else if r == f64::INFINITY {
        from_meaning(settings.positive_infinity_reading, range_min_m)
    } else if r == f64::NEG_INFINITY {
        from_meaning(settings.negative_infinity_reading, range_min_m)
    } else if r < 0.0 {
        BeamClass::Invalid
    } else if r == 0.0 {
        from_meaning(settings.zero_reading, range_min_m)
    } else if r < range_min_m {
        from_meaning(settings.below_range_min_reading, range_min_m)
    } else if r >= range_max_m {
        from_meaning(settings.at_or_above_range_max_reading, range_min_m)
    } else {
        BeamClass::Return(r)
    }
}

/// Number of neighbours on each side that the dropout guard looks at:
/// `floor(dropout_guard_deg / |increment|)`, at most `n / 2`.
pub(crate) fn dropout_guard_beams(scan: &LaserScan, settings: &PerceptionSettings) -> usize {
    let inc = scan.angle_increment_rad.abs();
    let k = settings.dropout_guard_deg.to_radians() / inc + 1e-9;
    if k.is_finite() && k >= 1.0 {
        (k.floor() as usize).min(scan.ranges.len() / 2)
    } else {
        0
    }
}

/// Classifies beam `i` of `scan` by every rule of [`PerceptionSettings`], including the
/// dropout guard. `guard_beams` is `floor(dropout_guard_deg / |increment|)` (see
/// [`PerceptionSettings::dropout_guard_deg`]); [`classify_beam`] computes it. An index past
/// the end is [`BeamClass::Invalid`]. No allocation.
pub(crate) fn classify_beam_guarded(
    scan: &LaserScan,
    i: usize,
    guard_beams: usize,
    settings: &PerceptionSettings,
) -> BeamClass {
    let n = scan.ranges.len();
    let Some(&r) = scan.ranges.get(i) else {
        return BeamClass::Invalid;
    };
    let class = classify_reading(r, scan.range_min_m, scan.range_max_m, settings);
    if class != BeamClass::NoReturn || guard_beams == 0 {
        return class;
    }
    let near_m = settings.dropout_guard_range_fraction * scan.range_max_m;
    let cyclic = scan.is_full_turn();
    for d in 1..=guard_beams {
        for j in [i.checked_sub(d), i.checked_add(d)] {
            let j = match j {
                Some(j) if j < n => Some(j),
                // Wrap round only when the scan closes on itself.
                _ if cyclic => Some(if i < d { i + n - d } else { (i + d) % n }),
                _ => None,
            };
            let Some(j) = j else { continue };
            if let BeamClass::Return(rj) =
                classify_reading(scan.ranges[j], scan.range_min_m, scan.range_max_m, settings)
            {
                if rj < near_m {
                    return BeamClass::Dropout;
                }
            }
        }
    }
    BeamClass::NoReturn
}

/// Classifies beam `i` of `scan` by every rule of [`PerceptionSettings`], including the
/// dropout guard. An index past the end is [`BeamClass::Invalid`]. No allocation.
pub fn classify_beam(scan: &LaserScan, i: usize, settings: &PerceptionSettings) -> BeamClass {
    classify_beam_guarded(scan, i, dropout_guard_beams(scan, settings), settings)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn s() -> PerceptionSettings {
        PerceptionSettings::default()
    }

    #[test]
    fn reading_rules_by_default() {
        let c = |r| classify_reading(r, 0.2, 30.0, &s());
        assert_eq!(c(f64::NAN), BeamClass::Invalid);
        assert_eq!(c(f64::INFINITY), BeamClass::NoReturn);
        assert_eq!(c(f64::NEG_INFINITY), BeamClass::Invalid);
        assert_eq!(c(-1.0), BeamClass::Invalid);
        assert_eq!(c(0.0), BeamClass::Invalid);
        assert_eq!(c(0.1), BeamClass::Invalid);
        assert_eq!(c(0.2), BeamClass::Return(0.2));
        assert_eq!(c(29.99), BeamClass::Return(29.99));
        assert_eq!(c(30.0), BeamClass::NoReturn);
        assert_eq!(c(81.83), BeamClass::NoReturn);
    }

    #[test]
    fn reading_rules_follow_settings() {
        let settings = PerceptionSettings {
            nan_reading: ReadingMeaning::NoReturn,
            zero_reading: ReadingMeaning::NoReturn,
            negative_infinity_reading: ReadingMeaning::ReturnAtRangeMin,
            below_range_min_reading: ReadingMeaning::ReturnAtRangeMin,
            positive_infinity_reading: ReadingMeaning::Invalid,
            at_or_above_range_max_reading: ReadingMeaning::Invalid,
            ..s()
        };
        let c = |r| classify_reading(r, 0.2, 30.0, &settings);
        assert_eq!(c(f64::NAN), BeamClass::NoReturn);
        assert_eq!(c(0.0), BeamClass::NoReturn);
        assert_eq!(c(f64::NEG_INFINITY), BeamClass::Return(0.2));
        assert_eq!(c(0.1), BeamClass::Return(0.2));
        assert_eq!(c(f64::INFINITY), BeamClass::Invalid);
        assert_eq!(c(30.0), BeamClass::Invalid);
        assert_eq!(c(-3.0), BeamClass::Invalid);
    }

    fn scan(ranges: Vec<f64>, inc_deg: f64) -> LaserScan {
        LaserScan {
            angle_min_rad: 0.0,
            angle_increment_rad: inc_deg.to_radians(),
            range_min_m: 0.1,
            range_max_m: 20.0,
            ranges,
        }
    }

    #[test]
    fn dropout_guard_marks_no_returns_next_to_near_walls() {
        let inf = f64::INFINITY;
        // beams:          0    1    2    3    4    5    6    7    8
        let sc = scan(vec![1.2, inf, inf, inf, inf, inf, inf, 15.0, inf], 1.0);
        let c: Vec<BeamClass> = (0..sc.len()).map(|i| classify_beam(&sc, i, &s())).collect();
        assert_eq!(c[0], BeamClass::Return(1.2));
        assert_eq!(c[1], BeamClass::Dropout);
        assert_eq!(c[2], BeamClass::Dropout);
        assert_eq!(
            c[3],
            BeamClass::NoReturn,
            "3 beams from the wall: outside a 2 deg guard"
        );
        // 15 m is beyond 0.5 * 20 m: it does not guard its neighbours.
        assert_eq!(c[6], BeamClass::NoReturn);
        assert_eq!(c[8], BeamClass::NoReturn);
        assert_eq!(classify_beam(&sc, 99, &s()), BeamClass::Invalid);
    }

    #[test]
    fn dropout_guard_scales_with_resolution_and_can_be_off() {
        let inf = f64::INFINITY;
        let sc = scan(vec![1.0, inf, inf, inf, inf, inf, inf, inf, inf, inf], 0.5);
        assert_eq!(
            classify_beam(&sc, 4, &s()),
            BeamClass::Dropout,
            "4 beams of 0.5 deg = 2 deg"
        );
        assert_eq!(classify_beam(&sc, 5, &s()), BeamClass::NoReturn);
        let off = PerceptionSettings {
            dropout_guard_deg: 0.0,
            ..s()
        };
        assert_eq!(classify_beam(&sc, 1, &off), BeamClass::NoReturn);
    }

    #[test]
    fn dropout_guard_wraps_round_a_full_turn_only() {
        let mut ranges = vec![5.0; 360];
        ranges[0] = f64::INFINITY;
        ranges[1] = f64::INFINITY;
        ranges[2] = f64::INFINITY;
        ranges[359] = 1.0;
        let full = LaserScan {
            angle_min_rad: -PI,
            ..scan(ranges.clone(), 1.0)
        };
        assert_eq!(classify_beam(&full, 0, &s()), BeamClass::Dropout);
        assert_eq!(
            classify_beam(&full, 2, &s()),
            BeamClass::Dropout,
            "beam 3 is at 5 m < 10 m"
        );
        let mut half = scan(ranges[..180].to_vec(), 1.0);
        half.ranges[3] = f64::INFINITY;
        half.ranges[4] = f64::INFINITY;
        assert_eq!(classify_beam(&half, 0, &s()), BeamClass::NoReturn);
    }
}
