//! Reading OCP instance files: the file is read here, parsed by `subt_core::instances`
//! (`crates/subt-core/src/instances.rs`), whose errors name the instance and the field.

use std::path::Path;

use anyhow::Context;
pub use subt_core::instances::Instance;

/// Reads and parses an instances file.
pub fn load(path: &Path) -> anyhow::Result<Vec<Instance>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    subt_core::instances::parse(&text).with_context(|| format!("in instances file {}", path.display()))
}
