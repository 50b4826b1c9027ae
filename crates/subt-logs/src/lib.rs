//! # subt-logs
//!
//! Recorded laser-scan logs, read into [`LoggedScan`]s (a [`LaserScan`] plus the pose, time,
//! gyro rate and upward range when the log has them) for `subt replay` and tests.
//!
//! Two formats:
//! * **CARMEN** ([`parse_carmen`]): the `FLASER` lines of a CARMEN log (Radish datasets
//!   such as the MIT Infinite Corridor, Intel Research Lab and UT ACES logs); every other
//!   message and every comment is ignored. See [`carmen`] for the geometry and the
//!   no-return threshold.
//! * **CSV scans** ([`parse_csv_scans`], [`write_csv_scans`]): subt's own format, one scan
//!   per line, described in [`csv_scans`].
//!
//! Parsing is all or nothing: a malformed line is a [`LogError`] naming the line number
//! (1-based) and the field, and no partial log is returned.

pub mod carmen;
pub mod csv_scans;
mod error;

use std::path::Path;

pub use carmen::{parse_carmen, read_carmen, CarmenLog, CarmenOptions, RangeMaxSource};
pub use csv_scans::{parse_csv_scans, read_csv_scans, write_csv_scans, CSV_HEADER_FIELDS};
pub use error::LogError;
pub use subt_core::perception::{LaserScan, RangeReading};

/// A planar pose in the log's world frame (counter-clockwise positive yaw).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose2 {
    /// x \[m\].
    pub x_m: f64,
    /// y \[m\].
    pub y_m: f64,
    /// Yaw \[rad\], counter-clockwise from world x.
    pub yaw_rad: f64,
}

/// One scan of a log with what the log says about the moment it was taken.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedScan {
    /// Line of the log it came from (1-based).
    pub line: usize,
    /// Time stamp \[s\], when the log has a reliable one (CARMEN's are not: `None`).
    pub time_s: Option<f64>,
    /// Pose of the sensor, when logged.
    pub pose: Option<Pose2>,
    /// Gyro z rate \[rad/s\] at the scan, when logged (may be non-finite: a gyro glitch
    /// that the heading filter must survive).
    pub yaw_rate_rps: Option<f64>,
    /// Upward range reading (for `z+`), when logged.
    pub upward: Option<RangeReading>,
    /// The scan.
    pub scan: LaserScan,
}

/// The scans of one log, in message order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScanLog {
    /// The scans, in the order of the file.
    pub scans: Vec<LoggedScan>,
    /// Non-empty lines that were not scans (comments, other messages, the header).
    pub ignored_lines: usize,
}

fn read_text(path: &Path) -> Result<String, LogError> {
    std::fs::read_to_string(path).map_err(|source| LogError::Io {
        path: path.to_path_buf(),
        source,
    })
}
