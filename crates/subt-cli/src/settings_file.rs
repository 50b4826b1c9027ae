//! Loading the settings file given by `--config`.

use std::path::Path;

use anyhow::Context;
use subt_core::Settings;

/// Reads and validates `path`, or returns the paper's defaults when there is none.
pub fn load(path: Option<&Path>) -> anyhow::Result<Settings> {
    match path {
        None => Ok(Settings::default()),
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            Settings::from_toml_str(&text).with_context(|| format!("in settings file {}", p.display()))
        }
    }
}
