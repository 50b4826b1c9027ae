//! One beam, one class: return, no return within range, invalid, or dropout.

use super::laser_scan::LaserScan;
use super::settings::{PerceptionSettings, ReadingMeaning};

/// What one beam says, after the rules of [`PerceptionSettings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BeamClass {
    /// An echo at this range \[m\] (`range_min_m <= r < range_max_m`, or `range_min_m` for a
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
fn dropout_guard_beams(scan: &LaserScan, settings: &PerceptionSettings) -> usize {
    let inc = scan.angle_increment_rad.abs();
    let k = settings.dropout_guard_deg.to_radians() / inc + 1e-9;
    if k.is_finite() && k >= 1.0 {
        (k.floor() as usize).min(scan.ranges.len() / 2)
    } else {
        0
    }
}

fn raw_class(scan: &LaserScan, j: usize, settings: &PerceptionSettings) -> BeamClass {
    classify_reading(scan.ranges[j], scan.range_min_m, scan.range_max_m, settings)
}

/// Rule (a) of the dropout guard: a near return within `guard_beams` of no-return beam `i`.
fn next_to_near_return(
    scan: &LaserScan,
    i: usize,
    guard_beams: usize,
    settings: &PerceptionSettings,
) -> bool {
    let n = scan.ranges.len();
    let near_m = settings.dropout_guard_range_fraction * scan.range_max_m;
    let cyclic = scan.is_full_turn();
    for d in 1..=guard_beams {
        for j in [i.checked_sub(d), i.checked_add(d)] {
            let j = match j {
                Some(j) if j < n => j,
                // Wrap round only when the scan closes on itself (d <= n / 2).
                _ if cyclic => {
                    if i < d {
                        i + n - d
                    } else {
                        (i + d) % n
                    }
                }
                _ => continue,
            };
            if matches!(raw_class(scan, j, settings), BeamClass::Return(r) if r < near_m) {
                return true;
            }
        }
    }
    false
}

/// Rule (b) of the dropout guard, for the run of beams without return (no-returns and
/// invalid) that holds beam `i`: returns the last index of the run at or after `i` (before
/// the end of the array) and whether the run is bridged (bounded on both sides by near
/// returns whose hit points are at most `dropout_max_gap_m` apart, over less than 180 deg).
fn no_return_run(scan: &LaserScan, i: usize, settings: &PerceptionSettings) -> (usize, bool) {
    let n = scan.ranges.len();
    let cyclic = scan.is_full_turn();
    let mut end = i;
    let mut steps = 0; // beams of the run besides `i`
    let mut after = None;
    let mut j = i;
    let mut wrapped = false;
    while steps + 1 < n {
        let next = if j + 1 < n {
            j + 1
        } else if cyclic {
            wrapped = true;
            0
        } else {
            break;
        };
        match raw_class(scan, next, settings) {
            BeamClass::Return(r) => {
                after = Some(r);
                break;
            }
            _ => {
                j = next;
                steps += 1;
                if !wrapped {
                    end = next;
                }
            }
        }
    }
    let mut before = None;
    let mut j = i;
    while steps + 1 < n {
        let prev = if j > 0 {
            j - 1
        } else if cyclic {
            n - 1
        } else {
            break;
        };
        match raw_class(scan, prev, settings) {
            BeamClass::Return(r) => {
                before = Some(r);
                break;
            }
            _ => {
                j = prev;
                steps += 1;
            }
        }
    }
    let bridged = match (before, after) {
        (Some(ra), Some(rb)) => {
            let near_m = settings.dropout_guard_range_fraction * scan.range_max_m;
            let angle = (steps + 2) as f64 * scan.angle_increment_rad.abs();
            let gap_m = (ra * ra + rb * rb - 2.0 * ra * rb * angle.cos()).max(0.0).sqrt();
            ra < near_m && rb < near_m && angle < std::f64::consts::PI && gap_m <= settings.dropout_max_gap_m
        }
        _ => false,
    };
    (end, bridged)
}

/// The classes of every beam of a scan, in index order, by every rule of
/// [`PerceptionSettings`] including the dropout guard; yields `(index, class)`. One pass:
/// `O(n k)` for a guard of `k` beams, no allocation. Made by [`beam_classes`].
#[derive(Debug, Clone)]
pub struct BeamClasses<'a> {
    scan: &'a LaserScan,
    settings: &'a PerceptionSettings,
    guard_beams: usize,
    next: usize,
    /// The current run of beams without return: its last index and whether it is bridged.
    run: Option<(usize, bool)>,
}

impl Iterator for BeamClasses<'_> {
    type Item = (usize, BeamClass);

    fn next(&mut self) -> Option<Self::Item> {
        let i = self.next;
        if i >= self.scan.ranges.len() {
            return None;
        }
        self.next += 1;
        let class = raw_class(self.scan, i, self.settings);
        if class != BeamClass::NoReturn {
            return Some((i, class));
        }
        let bridged = match self.run {
            Some((end, bridged)) if i <= end => bridged,
            _ => {
                let run = no_return_run(self.scan, i, self.settings);
                self.run = Some(run);
                run.1
            }
        };
        if bridged || next_to_near_return(self.scan, i, self.guard_beams, self.settings) {
            Some((i, BeamClass::Dropout))
        } else {
            Some((i, BeamClass::NoReturn))
        }
    }
}

/// Every beam of `scan` with its class (see [`BeamClasses`]).
pub fn beam_classes<'a>(scan: &'a LaserScan, settings: &'a PerceptionSettings) -> BeamClasses<'a> {
    BeamClasses {
        scan,
        settings,
        guard_beams: dropout_guard_beams(scan, settings),
        next: 0,
        run: None,
    }
}

/// Classifies beam `i` of `scan` by every rule of [`PerceptionSettings`], including the
/// dropout guard (which looks at the neighbours: `O(n)` at worst; to classify a whole scan
/// use [`beam_classes`]). An index past the end is [`BeamClass::Invalid`]. No allocation.
pub fn classify_beam(scan: &LaserScan, i: usize, settings: &PerceptionSettings) -> BeamClass {
    let Some(&r) = scan.ranges.get(i) else {
        return BeamClass::Invalid;
    };
    let class = classify_reading(r, scan.range_min_m, scan.range_max_m, settings);
    if class != BeamClass::NoReturn {
        return class;
    }
    if no_return_run(scan, i, settings).1
        || next_to_near_return(scan, i, dropout_guard_beams(scan, settings), settings)
    {
        BeamClass::Dropout
    } else {
        BeamClass::NoReturn
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn s() -> PerceptionSettings {
        PerceptionSettings::default()
    }

    #[test]
    fn returns_and_no_returns_are_usable_invalid_and_dropouts_are_not() {
        assert!(BeamClass::Return(1.0).is_usable());
        assert!(BeamClass::NoReturn.is_usable());
        assert!(!BeamClass::Invalid.is_usable());
        assert!(!BeamClass::Dropout.is_usable());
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

    /// The other way round the turn: the last beam's forward neighbours are beams 0 and 1.
    #[test]
    fn dropout_guard_wraps_forward_past_the_last_beam() {
        let mut ranges = vec![15.0; 360];
        ranges[357..].fill(f64::INFINITY);
        ranges[0] = 1.0;
        let full = LaserScan {
            angle_min_rad: -PI,
            ..scan(ranges, 1.0)
        };
        assert_eq!(
            classify_beam(&full, 359, &s()),
            BeamClass::Dropout,
            "beam 0 is a near return"
        );
        assert_eq!(
            classify_beam(&full, 357, &s()),
            BeamClass::NoReturn,
            "beam 0 is 3 beams away"
        );
        let classes: Vec<_> = beam_classes(&full, &s()).map(|(_, c)| c).collect();
        assert_eq!(classes[359], BeamClass::Dropout);
        assert_eq!(classes[357], BeamClass::NoReturn);
    }

    /// The run's last index (the walker's cache) stops at the end of the array, also when
    /// the run wraps round a full turn.
    #[test]
    fn a_no_return_run_ends_at_its_last_beam_before_the_array_ends() {
        let mut ranges = vec![5.0; 360];
        ranges[100..110].fill(f64::INFINITY);
        ranges[355..].fill(f64::INFINITY);
        ranges[..4].fill(f64::INFINITY);
        let full = LaserScan {
            angle_min_rad: -PI,
            ..scan(ranges, 1.0)
        };
        assert_eq!(no_return_run(&full, 100, &s()).0, 109);
        assert_eq!(no_return_run(&full, 105, &s()).0, 109);
        assert_eq!(no_return_run(&full, 356, &s()).0, 359);
        assert_eq!(no_return_run(&full, 1, &s()).0, 3);
    }

    #[test]
    fn gaps_between_near_returns_are_bridged() {
        let inf = f64::INFINITY;
        // A wet patch of 10 beams (1 deg) on a wall at 1.2 m: 0.21 m wide, bridged whole.
        let mut ranges = vec![1.2; 40];
        for r in &mut ranges[15..25] {
            *r = inf;
        }
        ranges[20] = f64::NAN; // an invalid beam inside does not split the run
        let sc = scan(ranges, 1.0);
        for i in 15..25 {
            let want = if i == 20 {
                BeamClass::Invalid
            } else {
                BeamClass::Dropout
            };
            assert_eq!(classify_beam(&sc, i, &s()), want, "beam {i}");
        }
        // A 90 deg opening at 1.2 m is 1.7 m wide: a real opening, only its edges guarded.
        let mut ranges = vec![1.2; 130];
        for r in &mut ranges[20..109] {
            *r = inf;
        }
        let sc = scan(ranges, 1.0);
        assert_eq!(classify_beam(&sc, 21, &s()), BeamClass::Dropout);
        assert_eq!(classify_beam(&sc, 22, &s()), BeamClass::NoReturn);
        assert_eq!(classify_beam(&sc, 50, &s()), BeamClass::NoReturn);
        // Between walls at 3 m the gap is the chord 2 r sin(angle / 2) of the run and its two
        // bounds: 30 deg (28 beams) is 1.553 m, above dropout_max_gap_m = 1.5 (an opening);
        // 27 deg (25 beams) is 1.401 m, bridged.
        for (run, want) in [(28, BeamClass::NoReturn), (25, BeamClass::Dropout)] {
            let mut ranges = vec![3.0; 60];
            ranges[15..15 + run].fill(inf);
            let sc = scan(ranges, 1.0);
            assert_eq!(classify_beam(&sc, 15 + run / 2, &s()), want, "run of {run} beams");
        }
        // Far bounds (beyond half of range_max) do not bridge.
        let mut ranges = vec![12.0; 40];
        for r in &mut ranges[15..17] {
            *r = inf;
        }
        assert_eq!(classify_beam(&scan(ranges, 1.0), 15, &s()), BeamClass::NoReturn);
        // A scan without any return: nothing to bridge.
        assert_eq!(
            classify_beam(&scan(vec![inf; 10], 1.0), 5, &s()),
            BeamClass::NoReturn
        );
    }

    #[test]
    fn walker_agrees_with_single_beam_classification() {
        let inf = f64::INFINITY;
        let nan = f64::NAN;
        let patterns: [&[f64]; 3] = [
            &[
                inf, inf, 1.0, inf, nan, inf, 1.1, 30.0, inf, inf, inf, inf, inf, 2.0, 0.0, inf,
            ],
            &[inf; 12],
            &[1.0, inf, 1.0, inf, inf, 15.0, inf, nan, nan, 0.5],
        ];
        for ranges in patterns {
            for inc in [1.0, 30.0] {
                let mut sc = scan(ranges.to_vec(), inc);
                sc.angle_min_rad = -PI;
                let walked: Vec<(usize, BeamClass)> = beam_classes(&sc, &s()).collect();
                assert_eq!(walked.len(), sc.len());
                for (i, c) in walked {
                    let single = classify_beam(&sc, i, &s());
                    assert!(
                        format!("{c:?}") == format!("{single:?}"),
                        "beam {i} inc {inc}: {c:?} vs {single:?}"
                    );
                }
            }
        }
    }
}
