//! Scan -> the five obstacle distances (paper Section 4). STUB: being written.

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;

/// Perception settings (stub).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionSettings {}

impl PerceptionSettings {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        Ok(())
    }
}
