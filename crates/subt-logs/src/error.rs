//! The one error type of subt-logs.

use std::path::PathBuf;

/// Why a log could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be read (missing, unreadable, not UTF-8).
    #[error("reading {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A malformed line: names the line (1-based) and the field.
    #[error("line {line}, field `{field}`: {reason}")]
    Line {
        /// Line number, 1-based.
        line: usize,
        /// Name of the field (`r_17`, `theta`, `angle_increment_rad`, `header`, ...).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A reader option that cannot be used.
    #[error("option `{option}`: {reason}")]
    BadOption {
        /// Name of the option.
        option: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl LogError {
    /// Shorthand for [`LogError::Line`].
    pub fn line(line: usize, field: impl Into<String>, reason: impl Into<String>) -> Self {
        LogError::Line {
            line,
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Parses one number of field `field` on line `line`.
pub(crate) fn parse_f64(token: &str, line: usize, field: impl FnOnce() -> String) -> Result<f64, LogError> {
    token
        .trim()
        .parse::<f64>()
        .map_err(|_| LogError::line(line, field(), format!("`{token}` is not a number")))
}

/// Parses one finite number of field `field` on line `line`.
pub(crate) fn parse_finite(token: &str, line: usize, field: &str) -> Result<f64, LogError> {
    let v = parse_f64(token, line, || field.to_string())?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(LogError::line(
            line,
            field,
            format!("must be finite, got `{token}`"),
        ))
    }
}
