//! `subt solve` (being written).

use subt_core::Settings;

/// Arguments of `subt solve`.
#[derive(clap::Args, Debug)]
pub struct SolveArgs {}

/// Runs `subt solve`.
pub fn run(_args: &SolveArgs, _settings: &Settings) -> anyhow::Result<()> {
    anyhow::bail!("subt solve is not implemented yet")
}
