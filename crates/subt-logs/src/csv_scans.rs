//! subt's CSV scan format (version 1): one scan per line, with the pose, gyro rate and
//! upward range that the log has.
//!
//! * UTF-8 text, fields separated by `,`, white space around a field ignored; blank lines
//!   and lines starting with `#` are ignored.
//! * The first other line is the header. Its first twelve names must be exactly
//!   [`CSV_HEADER_FIELDS`]:
//!   `t_s,x_m,y_m,yaw_rad,yaw_rate_rps,up_range_m,up_range_min_m,up_range_max_m,angle_min_rad,angle_increment_rad,range_min_m,range_max_m`;
//!   the names after them label the ranges (`r_0,r_1,...` by convention, not checked).
//! * Then one line per scan: those twelve fields, then the `n >= 1` readings
//!   `r_0 ... r_{n-1}` \[m\] (`n` may change from line to line).
//!
//! | field | unit | meaning | empty means |
//! | --- | --- | --- | --- |
//! | `t_s` | s | time stamp (finite) | no time: message order only |
//! | `x_m`, `y_m`, `yaw_rad` | m, m, rad | pose in the world frame, yaw counter-clockwise (finite; all three or none) | no pose |
//! | `yaw_rate_rps` | rad/s | gyro z rate, counter-clockwise positive (`nan` allowed: a glitch) | no gyro |
//! | `up_range_m` | m | upward range reading for `z+` (any value, classified like a beam) | no upward sensor |
//! | `up_range_min_m`, `up_range_max_m` | m | that sensor's limits (required with `up_range_m`) | - |
//! | `angle_min_rad` | rad | angle of beam 0, counter-clockwise from body x (REP-103) | required |
//! | `angle_increment_rad` | rad | angle between beams, non-zero | required |
//! | `range_min_m`, `range_max_m` | m | the lidar's limits, `0 <= min < max`, finite | required |
//! | `r_i` | m | reading of beam `i`; `inf`, `-inf`, `nan`, `0` are allowed (REP-117) | not allowed |
//!
//! Example (a three-beam scan, the middle beam without return):
//! ```text
//! # subt csv scans v1
//! t_s,x_m,y_m,yaw_rad,yaw_rate_rps,up_range_m,up_range_min_m,up_range_max_m,angle_min_rad,angle_increment_rad,range_min_m,range_max_m,r_0,r_1,r_2
//! 0.05,1.0,2.0,0.1,0.02,1.8,0.1,8.0,-1.5707963,1.5707963,0.1,30.0,1.2,inf,1.3
//! ```
//! [`write_csv_scans`] writes this format (numbers in Rust's shortest round-trip form), and
//! [`parse_csv_scans`] reads back exactly what it wrote.

use std::io::Write;
use std::path::Path;

use crate::error::{parse_f64, parse_finite};
use crate::{read_text, LaserScan, LogError, LoggedScan, Pose2, RangeReading, ScanLog};

/// The first twelve header names, in order.
pub const CSV_HEADER_FIELDS: [&str; 12] = [
    "t_s",
    "x_m",
    "y_m",
    "yaw_rad",
    "yaw_rate_rps",
    "up_range_m",
    "up_range_min_m",
    "up_range_max_m",
    "angle_min_rad",
    "angle_increment_rad",
    "range_min_m",
    "range_max_m",
];

const N_FIXED: usize = CSV_HEADER_FIELDS.len();

/// Parses a CSV scan log (see the module docs).
///
/// # Errors
/// The first malformed line, with its number and field; nothing is returned in part.
pub fn parse_csv_scans(text: &str) -> Result<ScanLog, LogError> {
    let mut log = ScanLog::default();
    let mut header_seen = false;
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            if !trimmed.is_empty() {
                log.ignored_lines += 1;
            }
            continue;
        }
        let fields: Vec<&str> = trimmed.split(',').map(str::trim).collect();
        if !header_seen {
            check_header(&fields, line)?;
            header_seen = true;
            log.ignored_lines += 1;
            continue;
        }
        log.scans.push(parse_row(&fields, line)?);
    }
    Ok(log)
}

/// Reads and parses a CSV scan file; see [`parse_csv_scans`].
pub fn read_csv_scans(path: &Path) -> Result<ScanLog, LogError> {
    parse_csv_scans(&read_text(path)?)
}

fn check_header(fields: &[&str], line: usize) -> Result<(), LogError> {
    for (k, name) in CSV_HEADER_FIELDS.iter().enumerate() {
        if fields.get(k) != Some(name) {
            return Err(LogError::line(
                line,
                "header",
                format!(
                    "column {} must be `{name}`, found `{}` (the header starts with {})",
                    k + 1,
                    fields.get(k).unwrap_or(&""),
                    CSV_HEADER_FIELDS.join(",")
                ),
            ));
        }
    }
    if fields.len() <= N_FIXED {
        return Err(LogError::line(
            line,
            "header",
            "no range columns after `range_max_m` (expected r_0,r_1,...)",
        ));
    }
    Ok(())
}

fn optional(fields: &[&str], k: usize, line: usize) -> Result<Option<f64>, LogError> {
    if fields[k].is_empty() {
        Ok(None)
    } else {
        parse_finite(fields[k], line, CSV_HEADER_FIELDS[k]).map(Some)
    }
}

fn required(fields: &[&str], k: usize, line: usize) -> Result<f64, LogError> {
    if fields[k].is_empty() {
        return Err(LogError::line(line, CSV_HEADER_FIELDS[k], "missing"));
    }
    parse_finite(fields[k], line, CSV_HEADER_FIELDS[k])
}

fn parse_row(fields: &[&str], line: usize) -> Result<LoggedScan, LogError> {
    if fields.len() <= N_FIXED {
        let field = CSV_HEADER_FIELDS.get(fields.len()).copied().unwrap_or("r_0");
        return Err(LogError::line(
            line,
            field,
            format!(
                "missing: a scan line has {N_FIXED} fields and then at least one range, this one has {}",
                fields.len()
            ),
        ));
    }
    let time_s = optional(fields, 0, line)?;
    let pose_parts = [
        optional(fields, 1, line)?,
        optional(fields, 2, line)?,
        optional(fields, 3, line)?,
    ];
    let pose = match pose_parts {
        [Some(x_m), Some(y_m), Some(yaw_rad)] => Some(Pose2 { x_m, y_m, yaw_rad }),
        [None, None, None] => None,
        _ => {
            let k = 1 + pose_parts.iter().position(Option::is_none).unwrap_or(0);
            return Err(LogError::line(
                line,
                CSV_HEADER_FIELDS[k],
                "missing: a pose needs all of x_m, y_m, yaw_rad (or none)",
            ));
        }
    };
    let yaw_rate_rps = match fields[4] {
        "" => None,
        t => Some(parse_f64(t, line, || CSV_HEADER_FIELDS[4].to_string())?),
    };
    let upward = match fields[5] {
        "" => None,
        t => {
            let reading = RangeReading {
                range_m: parse_f64(t, line, || CSV_HEADER_FIELDS[5].to_string())?,
                range_min_m: required(fields, 6, line)?,
                range_max_m: required(fields, 7, line)?,
            };
            if reading.validate().is_err() {
                return Err(LogError::line(
                    line,
                    CSV_HEADER_FIELDS[7],
                    format!(
                        "upward limits must satisfy 0 <= up_range_min_m < up_range_max_m, got [{}, {}]",
                        reading.range_min_m, reading.range_max_m
                    ),
                ));
            }
            Some(reading)
        }
    };
    let angle_min_rad = required(fields, 8, line)?;
    let angle_increment_rad = required(fields, 9, line)?;
    if angle_increment_rad == 0.0 {
        return Err(LogError::line(line, CSV_HEADER_FIELDS[9], "must be non-zero"));
    }
    let range_min_m = required(fields, 10, line)?;
    if range_min_m < 0.0 {
        return Err(LogError::line(line, CSV_HEADER_FIELDS[10], "must be >= 0"));
    }
    let range_max_m = required(fields, 11, line)?;
    if range_max_m <= range_min_m {
        return Err(LogError::line(
            line,
            CSV_HEADER_FIELDS[11],
            "must be > range_min_m",
        ));
    }
    let mut ranges = Vec::with_capacity(fields.len() - N_FIXED);
    for (i, t) in fields[N_FIXED..].iter().enumerate() {
        if t.is_empty() {
            return Err(LogError::line(
                line,
                format!("r_{i}"),
                "missing (write nan for an invalid beam)",
            ));
        }
        ranges.push(parse_f64(t, line, || format!("r_{i}"))?);
    }
    Ok(LoggedScan {
        line,
        time_s,
        pose,
        yaw_rate_rps,
        upward,
        scan: LaserScan {
            angle_min_rad,
            angle_increment_rad,
            range_min_m,
            range_max_m,
            ranges,
        },
    })
}

fn opt(value: Option<f64>) -> String {
    value.map(|v| v.to_string()).unwrap_or_default()
}

/// Writes `scans` in the CSV scan format, with a header naming `r_0 .. r_{n-1}` for the
/// longest scan. `line` of the scans is not written.
pub fn write_csv_scans<W: Write>(scans: &[LoggedScan], mut out: W) -> std::io::Result<()> {
    writeln!(out, "# subt csv scans v1")?;
    let n_max = scans
        .iter()
        .map(|s| s.scan.ranges.len())
        .max()
        .unwrap_or(1)
        .max(1);
    write!(out, "{}", CSV_HEADER_FIELDS.join(","))?;
    for i in 0..n_max {
        write!(out, ",r_{i}")?;
    }
    writeln!(out)?;
    for s in scans {
        let (x, y, yaw) = match s.pose {
            Some(p) => (Some(p.x_m), Some(p.y_m), Some(p.yaw_rad)),
            None => (None, None, None),
        };
        let up = s.upward;
        write!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            opt(s.time_s),
            opt(x),
            opt(y),
            opt(yaw),
            opt(s.yaw_rate_rps),
            opt(up.map(|u| u.range_m)),
            opt(up.map(|u| u.range_min_m)),
            opt(up.map(|u| u.range_max_m)),
            s.scan.angle_min_rad,
            s.scan.angle_increment_rad,
            s.scan.range_min_m,
            s.scan.range_max_m
        )?;
        for r in &s.scan.ranges {
            write!(out, ",{r}")?;
        }
        writeln!(out)?;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "t_s,x_m,y_m,yaw_rad,yaw_rate_rps,up_range_m,up_range_min_m,up_range_max_m,angle_min_rad,angle_increment_rad,range_min_m,range_max_m,r_0,r_1,r_2";

    fn parse(rows: &str) -> Result<ScanLog, LogError> {
        parse_csv_scans(&format!("# comment\n{HEADER}\n{rows}"))
    }

    #[test]
    fn parses_the_documented_example() {
        let log =
            parse("0.05,1.0,2.0,0.1,0.02,1.8,0.1,8.0,-1.5707963,1.5707963,0.1,30.0,1.2,inf,1.3\n").unwrap();
        assert_eq!(log.scans.len(), 1);
        assert_eq!(log.ignored_lines, 2);
        let s = &log.scans[0];
        assert_eq!(s.line, 3);
        assert_eq!(s.time_s, Some(0.05));
        assert_eq!(s.pose.unwrap().yaw_rad, 0.1);
        assert_eq!(s.yaw_rate_rps, Some(0.02));
        assert_eq!(s.upward.unwrap().range_m, 1.8);
        assert_eq!(s.scan.ranges[1], f64::INFINITY);
        s.scan.validate().unwrap();
    }

    #[test]
    fn optional_fields_may_be_empty_and_rows_may_differ_in_length() {
        let log = parse(",,,,,,,,0,0.1,0.1,30,1,2,3,4,5\n , , , , , , , ,0,0.1,0.1,30,NaN\n").unwrap();
        let s = &log.scans[0];
        assert_eq!(
            (s.time_s, s.pose, s.yaw_rate_rps, s.upward),
            (None, None, None, None)
        );
        assert_eq!(s.scan.ranges.len(), 5);
        assert!(log.scans[1].scan.ranges[0].is_nan());
    }

    fn err(rows: &str) -> String {
        parse(rows).unwrap_err().to_string()
    }

    #[test]
    fn malformed_lines_name_line_and_field() {
        let ok = "1,0,0,0,,,,,0,0.1,0.1,30,1,2,3\n";
        let e = err(&format!("{ok}1,0,0,0,,,,,0,0.1,0.1,30,1,2x,3\n"));
        assert!(e.contains("line 4") && e.contains("`r_1`"), "{e}");
        assert!(err("1,0,,0,,,,,0,0.1,0.1,30,1\n").contains("`y_m`"));
        assert!(err("nan,,,,,,,,0,0.1,0.1,30,1\n").contains("`t_s`"));
        assert!(err(",,,,,,,,0,0,0.1,30,1\n").contains("`angle_increment_rad`"));
        assert!(err(",,,,,,,,0,nan,0.1,30,1\n").contains("`angle_increment_rad`"));
        assert!(err(",,,,,,,,,0.1,0.1,30,1\n").contains("`angle_min_rad`"));
        assert!(err(",,,,,,,,0,0.1,0.1,0.05,1\n").contains("`range_max_m`"));
        assert!(err(",,,,,,,,0,0.1,-1,30,1\n").contains("`range_min_m`"));
        assert!(err(",,,,,,,,0,0.1,0.1,30\n").contains("`r_0`"));
        assert!(err(",,,,,,,,0,0.1\n").contains("`range_min_m`"));
        assert!(err(",,,,,,,,0,0.1,0.1,30,1,,3\n").contains("`r_1`"));
        assert!(err(",,,,,2.0,0.1,,0,0.1,0.1,30,1\n").contains("`up_range_max_m`"));
        assert!(err(",,,,,2.0,0.5,0.1,0,0.1,0.1,30,1\n").contains("`up_range_max_m`"));
        assert!(err(",,,,x,,,,0,0.1,0.1,30,1\n").contains("`yaw_rate_rps`"));
        let e = parse_csv_scans("t_s,x,y\n").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("header"), "{e}");
        let e = parse_csv_scans(&CSV_HEADER_FIELDS.join(","))
            .unwrap_err()
            .to_string();
        assert!(e.contains("header"), "{e}");
    }

    #[test]
    fn round_trip_is_exact() {
        let log = parse(
            "0.05,1.0,2.0,0.1,nan,inf,0.1,8.0,-1.5707963267948966,0.017453292519943295,0.1,30.0,1.2,inf,-inf\n\
             ,,,,,,,,3,0.1,0,30,0,nan,29.999999999\n",
        )
        .unwrap();
        let mut text = Vec::new();
        write_csv_scans(&log.scans, &mut text).unwrap();
        let back = parse_csv_scans(std::str::from_utf8(&text).unwrap()).unwrap();
        assert_eq!(back.scans.len(), 2);
        for (a, b) in log.scans.iter().zip(&back.scans) {
            let fmt = |s: &LoggedScan| format!("{:?}", LoggedScan { line: 0, ..s.clone() });
            assert_eq!(fmt(a), fmt(b));
        }
    }
}
