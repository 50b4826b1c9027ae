//! `subt bench` (being written).

use subt_core::Settings;

/// Arguments of `subt bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {}

/// Runs `subt bench`.
pub fn run(_args: &BenchArgs, _settings: &Settings) -> anyhow::Result<()> {
    anyhow::bail!("subt bench is not implemented yet")
}
