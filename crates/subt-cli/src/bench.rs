//! `subt bench`: solve time and accuracy of the solver backends over the anchor instances,
//! cold (hover initial guess, `instances.json`) and warm (the backend's own cold solution
//! shifted one stage, on the successor instances `instances_next.json`, each timed warm solve
//! right after an untimed re-solve of its base instance, as in the receding-horizon loop).

use std::path::PathBuf;

use anyhow::Context;
use serde_json::{json, Value};
use subt_core::ocp::{shift_warm_start, Ocp};
use subt_core::solver::SolverBackend;
use subt_core::stats::quantile_sorted;
use subt_core::Settings;

use crate::atomic_write::write_atomically;
use crate::instances::{load, Instance};
use crate::runner::{solve_timed, solve_timed_after, SolveRecord};

/// Arguments of `subt bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Instances (cold mode).
    #[arg(long, default_value = "data/anchors/instances.json")]
    pub instances: PathBuf,
    /// Successor instances (warm mode); their ids are the base ids with `+1`.
    #[arg(long, default_value = "data/anchors/instances_next.json")]
    pub next: PathBuf,
    /// IPOPT reference optima (for the accuracy columns).
    #[arg(long, default_value = "data/anchors/reference.json")]
    pub reference: PathBuf,
    /// Backends to run, comma-separated (default: every backend).
    #[arg(long, value_delimiter = ',')]
    pub backends: Vec<String>,
    /// Repeats per instance (the median time is kept).
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// Output JSON with every record.
    #[arg(long)]
    pub output: Option<PathBuf>,
}

/// Reference optimum of one instance.
struct Reference {
    cost: f64,
    feasible: bool,
}

fn load_reference(path: &PathBuf) -> anyhow::Result<std::collections::HashMap<String, Reference>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let root: Value = serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let mut out = std::collections::HashMap::new();
    for key in ["results", "results_next"] {
        for r in root.get(key).and_then(Value::as_array).into_iter().flatten() {
            if let (Some(id), Some(cost)) = (
                r.get("id").and_then(Value::as_str),
                r.get("J").and_then(Value::as_f64),
            ) {
                let feasible = r.get("status").and_then(Value::as_str) == Some("optimal");
                out.insert(id.to_string(), Reference { cost, feasible });
            }
        }
    }
    Ok(out)
}

/// The `q`-quantile of sorted times (nearest rank, `subt_core::stats`); NaN when empty.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    quantile_sorted(sorted, q).unwrap_or(f64::NAN)
}

/// One table row: accuracy against the reference and time quantiles.
fn summarize(
    name: &str,
    mode: &str,
    records: &[SolveRecord],
    reference: &std::collections::HashMap<String, Reference>,
) -> String {
    let mut times: Vec<f64> = records.iter().map(|r| r.solve_time_us).collect();
    times.sort_by(f64::total_cmp);
    let (mut feasible, mut ok, mut worst_gap, mut worst_viol) = (0, 0, 0.0f64, 0.0f64);
    for r in records {
        if let Some(reference) = reference.get(&r.id).filter(|x| x.feasible) {
            feasible += 1;
            let gap = (r.cost - reference.cost) / reference.cost.abs().max(1.0);
            worst_gap = worst_gap.max(gap);
            worst_viol = worst_viol.max(r.max_violation);
            if gap <= 1e-4 && r.max_violation <= 1e-4 {
                ok += 1;
            }
        }
    }
    format!(
        "| {name} | {mode} | {} | {ok}/{feasible} | {worst_gap:.1e} | {worst_viol:.1e} | {:.3} | {:.3} | {:.3} | {:.3} |",
        records.len(),
        quantile(&times, 0.5) / 1e3,
        quantile(&times, 0.9) / 1e3,
        quantile(&times, 0.99) / 1e3,
        times.last().copied().unwrap_or(f64::NAN) / 1e3,
    )
}

/// The CPU model name, from /proc/cpuinfo where there is one.
pub fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown".to_string())
}

/// Runs `subt bench`.
pub fn run(args: &BenchArgs, settings: &Settings) -> anyhow::Result<()> {
    let cold = load(&args.instances)?;
    let next = load(&args.next)?;
    let reference = load_reference(&args.reference)?;
    let backends: Vec<SolverBackend> = if args.backends.is_empty() {
        SolverBackend::all().to_vec()
    } else {
        args.backends
            .iter()
            .map(|b| SolverBackend::parse(b))
            .collect::<Result<_, _>>()?
    };
    let cpu = cpu_name();
    println!(
        "CPU: {cpu}; load average: {}",
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .trim()
    );
    println!("| backend | mode | n | ok (gap<=1e-4, viol<=1e-4 m) | worst gap | worst viol [m] | median [ms] | p90 [ms] | p99 [ms] | max [ms] |");
    println!("|---|---|--:|--:|--:|--:|--:|--:|--:|--:|");
    let mut out_backends = Vec::new();
    for backend in backends {
        let mut s = settings.clone();
        s.solver.backend = backend;
        let mut solver = s.build_solver();
        let ocp = Ocp::new(&s.model, &s.ocp);
        let mut hover = vec![0.0; s.ocp.n_decision()];
        ocp.hover_guess(&mut hover);
        let (cold_records, warm_records) = run_modes(solver.as_mut(), &cold, &next, &hover, args.repeats);
        println!(
            "{}",
            summarize(backend.as_str(), "cold", &cold_records, &reference)
        );
        println!(
            "{}",
            summarize(backend.as_str(), "warm", &warm_records, &reference)
        );
        out_backends.push(json!({
            "name": backend.as_str(),
            "solver": s.solver,
            "modes": {"cold": cold_records, "warm": warm_records},
        }));
    }
    if let Some(path) = &args.output {
        let text = serde_json::to_string(&json!({"cpu": cpu, "backends": out_backends}))?;
        write_atomically(path, &text)?;
        eprintln!("records -> {}", path.display());
    }
    Ok(())
}

/// Cold solves of `cold`, then warm solves of each successor from the shifted cold answer.
fn run_modes(
    solver: &mut dyn subt_core::solver::Solver,
    cold: &[Instance],
    next: &[Instance],
    hover: &[f64],
    repeats: usize,
) -> (Vec<SolveRecord>, Vec<SolveRecord>) {
    let bar = indicatif::ProgressBar::new((cold.len() + next.len()) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix(solver.name());
    let mut cold_records = Vec::with_capacity(cold.len());
    for inst in cold {
        cold_records.push(solve_timed(solver, &inst.id, &inst.params, hover, repeats));
        bar.inc(1);
    }
    // Each timed warm solve follows, untimed, the cold solve of its own base instance (as in
    // the receding-horizon loop, where the solver has just solved the previous problem).
    let mut warm_records = Vec::with_capacity(next.len());
    let mut scratch = hover.to_vec();
    for inst in next {
        let base_id = inst.id.trim_end_matches("+1");
        let base = cold.iter().zip(&cold_records).find(|(c, _)| c.id == base_id);
        let mut guess = base.map(|(_, r)| r.u.clone()).unwrap_or_else(|| hover.to_vec());
        shift_warm_start(&mut guess);
        let mut prepare = |s: &mut dyn subt_core::solver::Solver| {
            if let Some((c, _)) = base {
                scratch.copy_from_slice(hover);
                let _ = s.solve(&c.params, &mut scratch);
            }
        };
        warm_records.push(solve_timed_after(
            solver,
            &inst.id,
            &inst.params,
            &guess,
            repeats,
            &mut prepare,
        ));
        bar.inc(1);
    }
    bar.finish_and_clear();
    (cold_records, warm_records)
}
