//! The crate's one error type: every variant names the file, line or setting at fault.
//!
//! Settings are range-checked with subt-core's helpers (`subt_core::validate`, in
//! `crates/subt-core/src/validate.rs`); their [`ConfigError`] converts into
//! [`SimError::BadSetting`] with the same field and reason, so `?` works on them directly.

use std::path::PathBuf;

use subt_core::validate::ConfigError;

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

impl From<ConfigError> for SimError {
    /// A bad value keeps its dotted field and reason. subt-core's range checks only give
    /// [`ConfigError::BadFieldValue`]; a TOML parse error (not raised in this crate) becomes a
    /// bad `settings` value with the parser's message.
    fn from(e: ConfigError) -> Self {
        match e {
            ConfigError::BadFieldValue { field, reason } => SimError::BadSetting { field, reason },
            ConfigError::Parse(message) => SimError::BadSetting {
                field: "settings".into(),
                reason: message,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::PlantSettings;

    #[test]
    fn config_errors_keep_field_and_reason() {
        let e: SimError = subt_core::validate::check_positive("plant.gravity_mps2", -1.0)
            .unwrap_err()
            .into();
        assert!(
            matches!(&e, SimError::BadSetting { field, .. } if field == "plant.gravity_mps2"),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "bad value for `plant.gravity_mps2`: must be finite and > 0, got -1"
        );
        let settings = PlantSettings {
            gravity_mps2: f64::NAN,
            ..PlantSettings::default()
        };
        assert_eq!(
            settings.validate().unwrap_err().to_string(),
            "bad value for `plant.gravity_mps2`: must be finite and > 0, got NaN"
        );
    }
}
