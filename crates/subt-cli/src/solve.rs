//! `subt solve --instances FILE --output FILE [--solver NAME]`.

use std::path::PathBuf;

use anyhow::Context;
use serde_json::json;
use subt_core::solver::SolverBackend;
use subt_core::Settings;

use crate::atomic_write::write_atomically;
use crate::instances::load;
use crate::runner::solve_timed;

/// Arguments of `subt solve`.
#[derive(clap::Args, Debug)]
pub struct SolveArgs {
    /// Instances file (the anchors' `instances.json` format).
    #[arg(long)]
    pub instances: PathBuf,
    /// Output JSON file.
    #[arg(long)]
    pub output: PathBuf,
    /// Solver backend (overrides `solver.backend` of the settings).
    #[arg(long)]
    pub solver: Option<String>,
    /// Repeats per instance for the timing (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
}

/// Runs `subt solve`.
pub fn run(args: &SolveArgs, settings: &Settings) -> anyhow::Result<()> {
    let mut settings = settings.clone();
    if let Some(name) = &args.solver {
        settings.solver.backend = SolverBackend::parse(name)?;
    }
    let instances = load(&args.instances)?;
    let mut solver = settings.build_solver();
    let n = settings.ocp.n_decision();
    let mut u0 = vec![0.0; n];
    for uj in u0.chunks_exact_mut(3) {
        uj.copy_from_slice(&[0.0, 0.0, settings.model.gravity_mps2]);
    }
    let mut results = Vec::with_capacity(instances.len());
    for inst in &instances {
        results.push(solve_timed(
            solver.as_mut(),
            &inst.id,
            &inst.params,
            &u0,
            args.repeats,
        ));
    }
    let converged = results.iter().filter(|r| r.status == "converged").count();
    let out = json!({
        "solver": {"backend": solver.name(), "settings": settings.solver, "ocp": settings.ocp, "model": settings.model},
        "results": results,
    });
    let text = serde_json::to_string(&out).context("serializing results")?;
    write_atomically(&args.output, &text)?;
    eprintln!(
        "solved {} instances with {} ({} converged) -> {}",
        instances.len(),
        solver.name(),
        converged,
        args.output.display()
    );
    Ok(())
}
