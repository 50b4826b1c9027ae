//! Heading correction (paper Section 5). STUB: being written.

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;

/// Heading settings (stub).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct HeadingSettings {}

impl HeadingSettings {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        Ok(())
    }
}
