//! The crate's one error type: every variant names the file, and the column or field where
//! there is one.

use std::path::PathBuf;

/// Why a figure or a table could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file could not be read, created or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A CSV file lacks a column that a figure needs.
    #[error("{}: missing column `{column}` (needed for {needed_for})", file.display())]
    MissingColumn {
        /// The CSV file.
        file: PathBuf,
        /// The column's header name.
        column: String,
        /// Which figure or table needs it.
        needed_for: &'static str,
    },
    /// A cell that is neither empty nor a number.
    #[error("{}:{line}: column `{column}`: `{value}` is not a number", file.display())]
    BadNumber {
        /// The CSV file.
        file: PathBuf,
        /// 1-based line number in the file (the header is line 1).
        line: usize,
        /// The column's header name.
        column: String,
        /// The cell's text.
        value: String,
    },
    /// A row with fewer cells than the header has columns.
    #[error("{}:{line}: {found} cells, the header has {expected} columns", file.display())]
    RaggedRow {
        /// The CSV file.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Columns in the header.
        expected: usize,
        /// Cells in this row.
        found: usize,
    },
    /// A file with a header and no data, or with no usable value in a needed column.
    #[error("{}: {what}", file.display())]
    NoData {
        /// The file.
        file: PathBuf,
        /// What is missing, e.g. "no data rows" or "column `t_s` has no finite value".
        what: String,
    },
    /// A JSON file that does not parse.
    #[error("{}: {source}", file.display())]
    Json {
        /// The JSON file.
        file: PathBuf,
        /// The parser's reason (with line and column).
        source: serde_json::Error,
    },
    /// A JSON field of the wrong type or value.
    #[error("{}: field `{field}`: {reason}", file.display())]
    BadField {
        /// The JSON file.
        file: PathBuf,
        /// Dotted path of the field, e.g. `solver_us.p99`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The embedded font could not be registered with plotters.
    #[error("embedded font `{0}` could not be registered")]
    Font(&'static str),
    /// plotters failed while drawing or encoding a figure.
    #[error("{}: drawing failed: {message}", file.display())]
    Draw {
        /// The figure file being written.
        file: PathBuf,
        /// plotters' message.
        message: String,
    },
    /// A bad argument (campaign plan, shard, scenario list).
    #[error("bad value for `{field}`: {reason}")]
    BadArgument {
        /// The argument or setting.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl ReportError {
    /// Shorthand for [`ReportError::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        ReportError::Io {
            path: path.into(),
            source,
        }
    }

    /// Shorthand for [`ReportError::BadArgument`].
    pub fn bad_argument(field: &str, reason: impl Into<String>) -> Self {
        ReportError::BadArgument {
            field: field.to_string(),
            reason: reason.into(),
        }
    }
}
