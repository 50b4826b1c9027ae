//! Loading the settings file given by `--config`.

use std::path::Path;

use anyhow::Context;
use subt_core::Settings;

/// Sections of the settings file that belong to the adapters (`subt fly`, `subt node`), not to the core.
const ADAPTER_SECTIONS: [&str; 3] = ["onboard", "mavlink", "ros2"];

/// Reads and validates `path`, or returns the paper's defaults when there is none. The
/// `[onboard]` and `[mavlink]` sections are left to `subt fly` (`fly.rs`).
pub fn load(path: Option<&Path>) -> anyhow::Result<Settings> {
    match path {
        None => Ok(Settings::default()),
        Some(p) => {
            let mut text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            if let Ok(mut table) = text.parse::<toml::Table>() {
                let removed = ADAPTER_SECTIONS
                    .iter()
                    .filter(|s| table.remove(**s).is_some())
                    .count();
                if removed > 0 {
                    text = toml::to_string(&table)?;
                }
            }
            Settings::from_toml_str(&text).with_context(|| format!("in settings file {}", p.display()))
        }
    }
}
