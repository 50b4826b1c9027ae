//! The crate's one error type: every variant names the file, line or setting at fault.

use std::path::PathBuf;

/// Everything that can go wrong while loading worlds, building tunnels or checking settings.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The file could not be read at all.
    #[error("cannot read `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A binary STL whose size does not match its triangle count.
    #[error(
        "`{path}`: truncated binary STL: header says {declared} triangles ({expected_bytes} bytes), \
         the file has {actual_bytes} bytes"
    )]
    StlTruncated {
        /// The file.
        path: PathBuf,
        /// Triangle count in the header.
        declared: u64,
        /// File size the header implies (84 + 50 N).
        expected_bytes: u64,
        /// Actual file size.
        actual_bytes: u64,
    },
    /// A text mesh (ASCII STL, OBJ) with a bad line.
    #[error("`{path}`: line {line}: {reason}")]
    MeshParse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong there.
        reason: String,
    },
    /// A mesh that parsed but cannot be used (no triangles, NaN vertices, bad index...).
    #[error("`{name}`: bad mesh: {reason}")]
    BadMesh {
        /// File or world name.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A file extension the loader does not know.
    #[error("`{path}`: unknown mesh format (expected .stl or .obj)")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// `World::builtin` with a name that is not built in.
    #[error("unknown built-in world `{name}`; known: {known}")]
    UnknownWorld {
        /// The name asked for.
        name: String,
        /// The names that exist, comma-separated.
        known: String,
    },
    /// A setting (or tunnel-spec field) out of its allowed range; `field` is its dotted path.
    #[error("bad value for `{field}`: {reason}")]
    BadSetting {
        /// Dotted path, e.g. `plant.hover_throttle` or `tunnel.segments[2].radius_m`.
        field: String,
        /// Why.
        reason: String,
    },
}

impl SimError {
    /// Shorthand for [`SimError::BadSetting`].
    pub fn bad(field: impl Into<String>, reason: impl Into<String>) -> Self {
        SimError::BadSetting {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn check_positive(field: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SimError::bad(
            field,
            format!("must be finite and > 0, got {value}"),
        ))
    }
}

/// Checks that `value` is finite and >= 0.
pub(crate) fn check_non_negative(field: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SimError::bad(
            field,
            format!("must be finite and >= 0, got {value}"),
        ))
    }
}

/// Checks that `value` is finite.
pub(crate) fn check_finite(field: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SimError::bad(field, format!("must be finite, got {value}")))
    }
}

/// Checks `0 <= value <= 1`.
pub(crate) fn check_probability(field: &str, value: f64) -> Result<(), SimError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(SimError::bad(field, format!("must be in [0, 1], got {value}")))
    }
}

/// Longest latency a sensor may have, s (the delay line holds `latency * rate` samples).
pub(crate) const MAX_LATENCY_S: f64 = 10.0;

/// Checks `0 <= latency <= MAX_LATENCY_S`.
pub(crate) fn check_latency(field: &str, value: f64) -> Result<(), SimError> {
    if (0.0..=MAX_LATENCY_S).contains(&value) {
        Ok(())
    } else {
        Err(SimError::bad(
            field,
            format!("must be in [0, {MAX_LATENCY_S}] s, got {value}"),
        ))
    }
}

/// Checks `0 < rate <= 100 kHz`.
pub(crate) fn check_rate(field: &str, value: f64) -> Result<(), SimError> {
    if value > 0.0 && value <= 1e5 {
        Ok(())
    } else {
        Err(SimError::bad(
            field,
            format!("must be in (0, 100000] Hz, got {value}"),
        ))
    }
}
