//! CARMEN logs: the `FLASER` (front laser) messages.
//!
//! ```text
//! FLASER n r_0 ... r_{n-1} x y theta odom_x odom_y odom_theta ipc_timestamp hostname logger_timestamp
//! ```
//! Fields are separated by white space; lines starting with `#` are comments; every other
//! message (`ODOM`, `PARAM`, `NEFF`, `RLASER`, ...) is ignored. A `FLASER` line must have
//! exactly `n + 11` fields, each a number where a number belongs.
//!
//! * **Geometry**: the old `FLASER` message implies a 180 deg field of view from the robot's
//!   right to its left: beam `i` at `angle_min + i * increment` with `angle_min = -pi/2` and
//!   `increment = pi / n` for even `n` (180 beams: `-pi/2 + i pi/180`, checked against the
//!   maps of the Radish logs), `pi / (n - 1)` for odd `n` (181, 361: both ends included).
//!   [`CarmenOptions`] can override both.
//! * **Pose**: `x y theta` (world frame, metres and radians, counter-clockwise), the
//!   SLAM-corrected pose in the "-corrected" logs. The odometry fields and time stamps are
//!   checked to be numbers but not used: the time stamps of these logs are unreliable, so
//!   [`LoggedScan::time_s`] is `None` and the message order is the clock.
//! * **No return**: CARMEN writes a missing return as the sensor's maximum (81.83 m in the
//!   Intel log, 50.0 m in ACES). The scans' `range_max_m` is the no-return threshold:
//!   readings at or above it are "no return" for perception. By default it is found per
//!   file ([`RangeMaxSource`]): the largest reading of the file when it occurs at least
//!   [`SENTINEL_MIN_COUNT`] times (a sentinel), else [`DEFAULT_RANGE_MAX_M`] (the MIT
//!   Infinite Corridor log has no sentinel and a few readings just above 50 m).

use std::f64::consts::PI;
use std::path::Path;

use crate::error::{parse_f64, parse_finite};
use crate::{read_text, LaserScan, LogError, LoggedScan, Pose2, ScanLog};

/// No-return threshold when the file has no sentinel \[m\].
pub const DEFAULT_RANGE_MAX_M: f64 = 50.0;

/// How often the largest reading of a file must occur to be taken as its no-return
/// sentinel.
pub const SENTINEL_MIN_COUNT: usize = 10;

/// Fields of a `FLASER` line after the ranges, in order.
const TRAILING_FIELDS: [&str; 9] = [
    "x",
    "y",
    "theta",
    "odom_x",
    "odom_y",
    "odom_theta",
    "ipc_timestamp",
    "hostname",
    "logger_timestamp",
];

/// How to read a CARMEN log.
#[derive(Debug, Clone, PartialEq)]
pub struct CarmenOptions {
    /// No-return threshold = the scans' `range_max_m` \[m\]; `None` (default) finds it per
    /// file (see [`RangeMaxSource`]).
    pub range_max_m: Option<f64>,
    /// The scans' `range_min_m` \[m\]. Default 0 (the logs hold nothing below 0.2 m).
    pub range_min_m: f64,
    /// Angle of beam 0 \[rad\]; `None` (default) = `-pi/2`.
    pub angle_min_rad: Option<f64>,
    /// Angle between beams \[rad\]; `None` (default) = `pi / n` (even `n`) or `pi / (n - 1)`
    /// (odd `n`).
    pub angle_increment_rad: Option<f64>,
}

impl Default for CarmenOptions {
    fn default() -> Self {
        CarmenOptions {
            range_max_m: None,
            range_min_m: 0.0,
            angle_min_rad: None,
            angle_increment_rad: None,
        }
    }
}

/// Where the no-return threshold of a CARMEN log came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RangeMaxSource {
    /// Given in [`CarmenOptions::range_max_m`].
    Option,
    /// The file's largest reading, which occurs at least [`SENTINEL_MIN_COUNT`] times.
    Sentinel,
    /// [`DEFAULT_RANGE_MAX_M`]: the file has no sentinel.
    Default,
}

/// A parsed CARMEN log: its scans and the no-return threshold they carry.
#[derive(Debug, Clone, PartialEq)]
pub struct CarmenLog {
    /// The scans, with the pose of each.
    pub log: ScanLog,
    /// The no-return threshold = every scan's `range_max_m` \[m\].
    pub range_max_m: f64,
    /// Where it came from.
    pub range_max_source: RangeMaxSource,
}

fn bad_option(option: &str, reason: String) -> LogError {
    LogError::BadOption {
        option: option.to_string(),
        reason,
    }
}

/// The default beam increment for `n` beams over 180 deg.
fn default_increment_rad(n: usize) -> f64 {
    if n % 2 == 1 && n > 1 {
        PI / (n - 1) as f64
    } else {
        PI / n as f64
    }
}

/// Parses the `FLASER` messages of a CARMEN log (see the module docs).
///
/// # Errors
/// The first malformed `FLASER` line (line number and field), or a bad option.
pub fn parse_carmen(text: &str, options: &CarmenOptions) -> Result<CarmenLog, LogError> {
    if !(options.range_min_m.is_finite() && options.range_min_m >= 0.0) {
        return Err(bad_option(
            "range_min_m",
            format!("must be finite and >= 0, got {}", options.range_min_m),
        ));
    }
    let mut log = ScanLog::default();
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() {
            continue;
        }
        let mut tokens = trimmed.split_whitespace();
        if tokens.next() != Some("FLASER") {
            log.ignored_lines += 1;
            continue;
        }
        log.scans.push(parse_flaser(trimmed, line, options)?);
    }
    let (range_max_m, range_max_source) = match options.range_max_m {
        Some(r) => (r, RangeMaxSource::Option),
        None => detect_range_max(&log),
    };
    if !(range_max_m.is_finite() && range_max_m > options.range_min_m) {
        return Err(bad_option(
            "range_max_m",
            format!("must be finite and > range_min_m, got {range_max_m}"),
        ));
    }
    for s in &mut log.scans {
        s.scan.range_max_m = range_max_m;
    }
    Ok(CarmenLog {
        log,
        range_max_m,
        range_max_source,
    })
}

/// Reads and parses a CARMEN log file; see [`parse_carmen`].
pub fn read_carmen(path: &Path, options: &CarmenOptions) -> Result<CarmenLog, LogError> {
    parse_carmen(&read_text(path)?, options)
}

fn parse_flaser(text: &str, line: usize, options: &CarmenOptions) -> Result<LoggedScan, LogError> {
    let tokens: Vec<&str> = text.split_whitespace().collect();
    let n_token = tokens
        .get(1)
        .ok_or_else(|| LogError::line(line, "n", "missing (number of beams)"))?;
    let n: usize = n_token
        .parse()
        .map_err(|_| LogError::line(line, "n", format!("`{n_token}` is not a beam count")))?;
    if n == 0 {
        return Err(LogError::line(line, "n", "must be at least 1"));
    }
    let expected = n.saturating_add(2 + TRAILING_FIELDS.len());
    if tokens.len() != expected {
        // saturating: a beam count near usize::MAX must not overflow (found by the `carmen`
        // fuzz target; with overflow checks off it named the wrong field)
        let field = if tokens.len() < n.saturating_add(2) {
            format!("r_{}", tokens.len() - 2)
        } else if tokens.len() < expected {
            TRAILING_FIELDS[tokens.len() - 2 - n].to_string()
        } else {
            "end of line".to_string()
        };
        return Err(LogError::line(
            line,
            field,
            format!(
                "a FLASER line with n = {n} has {expected} fields, this one has {}",
                tokens.len()
            ),
        ));
    }
    let mut ranges = Vec::with_capacity(n);
    for (i, t) in tokens[2..2 + n].iter().enumerate() {
        ranges.push(parse_f64(t, line, || format!("r_{i}"))?);
    }
    let rest = &tokens[2 + n..];
    let mut values = [0.0; 6];
    for (k, value) in values.iter_mut().enumerate() {
        *value = parse_finite(rest[k], line, TRAILING_FIELDS[k])?;
    }
    // Time stamps: checked, not used (unreliable in these logs). Overflow values such as
    // 4.29497e+09 are numbers and pass.
    parse_f64(rest[6], line, || TRAILING_FIELDS[6].to_string())?;
    parse_f64(rest[8], line, || TRAILING_FIELDS[8].to_string())?;
    let scan = LaserScan {
        angle_min_rad: options.angle_min_rad.unwrap_or(-PI / 2.0),
        angle_increment_rad: options
            .angle_increment_rad
            .unwrap_or_else(|| default_increment_rad(n)),
        range_min_m: options.range_min_m,
        // Set for the whole file once every line is read.
        range_max_m: f64::INFINITY,
        ranges,
    };
    if !(scan.angle_min_rad.is_finite()) {
        return Err(bad_option(
            "angle_min_rad",
            format!("must be finite, got {}", scan.angle_min_rad),
        ));
    }
    if !(scan.angle_increment_rad.is_finite() && scan.angle_increment_rad != 0.0) {
        return Err(bad_option(
            "angle_increment_rad",
            format!("must be finite and non-zero, got {}", scan.angle_increment_rad),
        ));
    }
    Ok(LoggedScan {
        line,
        time_s: None,
        pose: Some(Pose2 {
            x_m: values[0],
            y_m: values[1],
            yaw_rad: values[2],
        }),
        yaw_rate_rps: None,
        upward: None,
        scan,
    })
}

fn detect_range_max(log: &ScanLog) -> (f64, RangeMaxSource) {
    let readings = || {
        log.scans
            .iter()
            .flat_map(|s| s.scan.ranges.iter().copied())
            .filter(|r| r.is_finite())
    };
    let Some(max) = readings().reduce(f64::max) else {
        return (DEFAULT_RANGE_MAX_M, RangeMaxSource::Default);
    };
    if readings().filter(|&r| r == max).count() >= SENTINEL_MIN_COUNT {
        (max, RangeMaxSource::Sentinel)
    } else {
        (DEFAULT_RANGE_MAX_M, RangeMaxSource::Default)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flaser(ranges: &[&str]) -> String {
        format!(
            "FLASER {} {} 1.5 -2.0 0.25 1.5 -2.0 0.25 12.5 host 12.6",
            ranges.len(),
            ranges.join(" ")
        )
    }

    #[test]
    fn parses_geometry_pose_and_ignores_the_rest() {
        let mut ranges = vec!["2.0"; 180];
        ranges[90] = "7.5";
        let text = format!(
            "# comment\nPARAM robot_frontlaser_offset 0.0 nohost 0\nODOM 0 0 0 0 0 0 1 h 1\n\n{}\nNEFF 30\n",
            flaser(&ranges)
        );
        let log = parse_carmen(&text, &CarmenOptions::default()).unwrap();
        assert_eq!(log.log.scans.len(), 1);
        assert_eq!(log.log.ignored_lines, 4);
        let s = &log.log.scans[0];
        assert_eq!(s.line, 5);
        assert_eq!(s.time_s, None);
        assert_eq!(
            s.pose,
            Some(Pose2 {
                x_m: 1.5,
                y_m: -2.0,
                yaw_rad: 0.25
            })
        );
        assert_eq!(s.scan.ranges.len(), 180);
        assert!((s.scan.angle_min_rad + PI / 2.0).abs() < 1e-15);
        assert!((s.scan.angle_increment_rad - PI / 180.0).abs() < 1e-15);
        assert!((s.scan.beam_angle_rad(90)).abs() < 1e-12, "r_90 straight ahead");
        assert_eq!(s.scan.ranges[90], 7.5);
        // No sentinel in one scan: the default threshold.
        assert_eq!(log.range_max_m, DEFAULT_RANGE_MAX_M);
        assert_eq!(log.range_max_source, RangeMaxSource::Default);
        s.scan.validate().unwrap();
    }

    #[test]
    fn a_beam_count_near_usize_max_names_the_first_missing_range() {
        let line = format!("FLASER {} 15\n", usize::MAX);
        let err = parse_carmen(&line, &CarmenOptions::default())
            .unwrap_err()
            .to_string();
        assert!(err.contains("r_1"), "{err}");
    }

    #[test]
    fn odd_beam_counts_include_both_ends() {
        let log = parse_carmen(&flaser(&["1"; 181]), &CarmenOptions::default()).unwrap();
        let s = &log.log.scans[0].scan;
        assert!((s.beam_angle_rad(180) - PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn sentinel_is_detected_and_option_wins() {
        let mut ranges = vec!["3.0"; 180];
        for r in ranges.iter_mut().take(12) {
            *r = "81.83";
        }
        let text = flaser(&ranges);
        let log = parse_carmen(&text, &CarmenOptions::default()).unwrap();
        assert_eq!(
            (log.range_max_m, log.range_max_source),
            (81.83, RangeMaxSource::Sentinel)
        );
        assert_eq!(log.log.scans[0].scan.range_max_m, 81.83);
        let opts = CarmenOptions {
            range_max_m: Some(20.0),
            ..CarmenOptions::default()
        };
        let log = parse_carmen(&text, &opts).unwrap();
        assert_eq!(
            (log.range_max_m, log.range_max_source),
            (20.0, RangeMaxSource::Option)
        );
        let bad = CarmenOptions {
            range_max_m: Some(f64::NAN),
            ..CarmenOptions::default()
        };
        assert!(parse_carmen(&text, &bad)
            .unwrap_err()
            .to_string()
            .contains("range_max_m"));
    }

    fn err(text: &str) -> String {
        parse_carmen(text, &CarmenOptions::default())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn malformed_lines_name_line_and_field() {
        let good = flaser(&["1.0"; 4]);
        let e = err(&format!(
            "{good}\n{}",
            good.replace(" 1.0 1.0 1.0 1.0 ", " 1.0 1.x 1.0 1.0 ")
        ));
        assert!(e.contains("line 2") && e.contains("`r_1`"), "{e}");
        let e = err(&good.replace("FLASER 4", "FLASER four"));
        assert!(e.contains("line 1") && e.contains("`n`"), "{e}");
        let e = err(&good.replace("FLASER 4", "FLASER 0"));
        assert!(e.contains("`n`"), "{e}");
        let e = err("FLASER");
        assert!(e.contains("`n`"), "{e}");
        let e = err(&good.replace("1.5 -2.0 0.25 1.5", "1.5 -2.0 nan 1.5"));
        assert!(e.contains("`theta`"), "{e}");
        let e = err(&good.replace(" 12.5 host 12.6", " 12.5"));
        assert!(e.contains("`hostname`"), "{e}");
        let e = err(&good.replace("FLASER 4 1.0 1.0 1.0 1.0 1.5", "FLASER 4 1.0 1.0 1.5"));
        assert!(e.contains("line 1"), "{e}");
        let e = err(&format!("{good} extra"));
        assert!(e.contains("end of line"), "{e}");
        let e = err(&good.replace(" 12.5 host", " t12 host"));
        assert!(e.contains("`ipc_timestamp`"), "{e}");
        let e = err(&good.replace("FLASER 4", "FLASER 99999999999999999999"));
        assert!(e.contains("`n`"), "{e}");
    }

    #[test]
    fn special_readings_pass_through() {
        let log = parse_carmen(&flaser(&["inf", "nan", "0", "-1"]), &CarmenOptions::default()).unwrap();
        let r = &log.log.scans[0].scan.ranges;
        assert!(r[0].is_infinite() && r[1].is_nan() && r[2] == 0.0 && r[3] == -1.0);
    }
}
