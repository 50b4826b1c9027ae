//! `subt report DIR...`: regenerate the figures of run directories (and, for a campaign
//! directory, its merged table and figure).

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use subt_report::campaign::{merge, MANIFEST_FILE};
use subt_report::{render_run_to, run::METRICS_FILE};

/// Arguments of `subt report`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// Run directories (with `log.csv` and `metrics.json`, as `subt sim` writes them), or
    /// campaign directories (with `campaign.json`, as `subt campaign` writes them).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Write the figures here instead of into each directory (one directory only).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `subt report`: prints every file written.
pub fn run(args: &ReportArgs) -> anyhow::Result<()> {
    if args.out.is_some() && args.dirs.len() > 1 {
        anyhow::bail!("--out takes one directory, got {}", args.dirs.len());
    }
    for dir in &args.dirs {
        let out = args.out.clone().unwrap_or_else(|| dir.clone());
        let written = if dir.join(MANIFEST_FILE).is_file() && !dir.join(METRICS_FILE).is_file() {
            merge(std::slice::from_ref(dir), &out)
                .with_context(|| format!("campaign {}", dir.display()))?
                .written
        } else {
            render_run_to(dir, &out).with_context(|| format!("run {}", dir.display()))?
        };
        // A closed stdout (`subt report DIR | head`) is not an error: the figures are written.
        let mut stdout = std::io::stdout().lock();
        for path in written {
            if writeln!(stdout, "{}", path.display()).is_err() {
                return Ok(());
            }
        }
    }
    Ok(())
}
