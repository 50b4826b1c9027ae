//! `subt solve --instances FILE --output FILE [--solver NAME] [--planes]`.
//!
//! `--planes`: the instances are K-plane instances (`data/anchors_planes/instances.json`,
//! docs/ocp_planes.md), solved with `Solver::solve_planes`; `tools/ocp_planes_check.py`
//! re-scores the results with the independent evaluator `tools/ocp_planes_eval.py`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use serde_json::json;
use subt_core::instances::parse_planes;
use subt_core::ocp::planes::PlanesParams;
use subt_core::solver::{Solver, SolverBackend};
use subt_core::stats::quantile_sorted;
use subt_core::Settings;

use crate::atomic_write::write_atomically;
use crate::instances::load;
use crate::runner::{solve_timed, SolveRecord};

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
    /// The instances are K-plane instances (`data/anchors_planes/` format).
    #[arg(long)]
    pub planes: bool,
}

/// Solves the K-plane instance `p` from `u0` `repeats` times (each from a fresh copy of `u0`) and
/// returns the last answer with the median time (as `runner::solve_timed`).
fn solve_planes_timed(
    solver: &mut dyn Solver,
    id: &str,
    p: &PlanesParams,
    u0: &[f64],
    repeats: usize,
) -> SolveRecord {
    let mut times = Vec::with_capacity(repeats.max(1));
    let mut u = u0.to_vec();
    let mut last = None;
    for _ in 0..repeats.max(1) {
        u.copy_from_slice(u0);
        let t0 = Instant::now();
        let r = solver.solve_planes(p, &mut u);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        last = Some(r);
    }
    times.sort_by(f64::total_cmp);
    let solve_time_us = quantile_sorted(&times, 0.5).unwrap_or(f64::NAN);
    let (status, cost, max_violation, iterations, outer_iterations, error) = match last.expect("a repeat") {
        Ok(rep) => (
            rep.status.as_str().to_string(),
            rep.cost,
            rep.max_violation_m,
            rep.iterations,
            rep.outer_iterations,
            None,
        ),
        Err(e) => ("error".to_string(), f64::NAN, f64::NAN, 0, 0, Some(e.to_string())),
    };
    SolveRecord {
        id: id.to_string(),
        status,
        u,
        cost,
        max_violation,
        iterations,
        outer_iterations,
        solve_time_us,
        error,
    }
}

/// Runs `subt solve`.
pub fn run(args: &SolveArgs, settings: &Settings) -> anyhow::Result<()> {
    let mut settings = settings.clone();
    if let Some(name) = &args.solver {
        settings.solver.backend = SolverBackend::parse(name)?;
    }
    let mut solver = settings.build_solver();
    let n = settings.ocp.n_decision();
    let mut u0 = vec![0.0; n];
    for uj in u0.chunks_exact_mut(3) {
        uj.copy_from_slice(&[0.0, 0.0, settings.model.gravity_mps2]);
    }
    let mut results = Vec::new();
    if args.planes {
        let path = &args.instances;
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let instances =
            parse_planes(&text).with_context(|| format!("in K-plane instances file {}", path.display()))?;
        for inst in &instances {
            results.push(solve_planes_timed(
                solver.as_mut(),
                &inst.id,
                &inst.params,
                &u0,
                args.repeats,
            ));
        }
    } else {
        let instances = load(&args.instances)?;
        for inst in &instances {
            results.push(solve_timed(
                solver.as_mut(),
                &inst.id,
                &inst.params,
                &u0,
                args.repeats,
            ));
        }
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
        results.len(),
        solver.name(),
        converged,
        args.output.display()
    );
    Ok(())
}
