//! `subt replay` (being written).

use subt_core::Settings;

/// Arguments of `subt replay`.
#[derive(clap::Args, Debug)]
pub struct ReplayArgs {}

/// Runs `subt replay`.
pub fn run(_args: &ReplayArgs, _settings: &Settings) -> anyhow::Result<()> {
    anyhow::bail!("subt replay is not implemented yet")
}
