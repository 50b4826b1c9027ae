//! Benchmark of the `sqp` backend on the shared anchors (`data/anchors/`): cold solves from
//! hover on `instances.json`, warm solves of `instances_next.json` from the shifted cold
//! solution (with the solver's shifted multipliers), accuracy against IPOPT's `reference.json`
//! recomputed with `Ocp::cost_and_violation`, and OpEn (`OpenSolver`, default settings) on a
//! subset as the baseline.
//!
//! `cargo run --release -p subt-core --example bench_sqp [-- --reps 5 --open-every 5 --verbose]`
//! Time: `Instant` around `solve` only; per instance the median of `reps` repeats.

use std::time::Instant;

use serde_json::Value;
use subt_core::ocp::{shift_warm_start, Ocp};
use subt_core::solver::{OpenMethod, OpenSolver, SolveReport, SolveStatus, Solver, SolverError, SqpSolver};
use subt_core::stats::quantile;
use subt_core::testing::{anchor_instances, anchors_path};
use subt_core::Settings;

struct Ref {
    feasible: bool,
    j: f64,
    viol: f64,
}

fn load_ref(v: &Value, key: &str) -> Vec<Ref> {
    v[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| Ref {
            feasible: r["status"].as_str() == Some("optimal"),
            j: r["J"].as_f64().unwrap(),
            viol: r["max_viol"].as_f64().unwrap(),
        })
        .collect()
}

/// The `q`-quantile (nearest rank, `subt_core::stats`); NaN when empty.
fn pct(v: &[f64], q: f64) -> f64 {
    quantile(v, q)
}

fn median(v: &[f64]) -> f64 {
    quantile(v, 0.5)
}

/// Status and iterations of a solve (an error counts as not converged, 0 iterations).
fn status_of(rep: &Result<SolveReport, SolverError>) -> (SolveStatus, usize) {
    match rep {
        Ok(r) => (r.status, r.iterations),
        Err(_) => (SolveStatus::NotConverged, 0),
    }
}

struct Row {
    t_ms: f64,
    status: SolveStatus,
    gap: f64,
    viol: f64,
    iters: usize,
}

/// Picks the rows of a group from (category, feasible).
type Selector = fn(&str, bool) -> bool;

fn summary(label: &str, rows: &[(&str, bool, Row)], refs_viol: &[f64]) {
    let groups: [(&str, Selector); 5] = [
        ("all", |_, _| true),
        ("feasible", |_, f| f),
        ("free+tunnel", |c, _| c == "a_free" || c == "b_tunnel"),
        ("c_active", |c, _| c == "c_active"),
        ("d_infeas", |c, _| c == "d_infeas"),
    ];
    for (name, sel) in groups {
        let picked: Vec<(usize, &Row, bool)> = rows
            .iter()
            .enumerate()
            .filter(|(_, (c, f, _))| sel(c, *f))
            .map(|(i, (_, f, r))| (i, r, *f))
            .collect();
        if picked.is_empty() {
            continue;
        }
        let t: Vec<f64> = picked.iter().map(|(_, r, _)| r.t_ms).collect();
        let it: Vec<f64> = picked.iter().map(|(_, r, _)| r.iters as f64).collect();
        let ok = picked
            .iter()
            // `testing::anchor_check`'s criterion: an accurate answer stopped at the acceptable
            // level (a warm solve continuing the shifted answer) counts like a converged one
            .filter(|(_, r, f)| {
                *f && r.gap <= 1e-4
                    && r.viol <= 1e-4
                    && matches!(r.status, SolveStatus::Converged | SolveStatus::Acceptable)
            })
            .count();
        let nf = picked.iter().filter(|(_, _, f)| *f).count();
        let inf_ok = picked
            .iter()
            .filter(|(i, r, f)| !*f && r.status == SolveStatus::Infeasible && r.viol <= refs_viol[*i] + 1e-3)
            .count();
        let gaps: Vec<f64> = picked
            .iter()
            .filter(|(_, _, f)| *f)
            .map(|(_, r, _)| r.gap.abs())
            .collect();
        let gmax = gaps.iter().cloned().fold(0.0, f64::max);
        let vmax = picked
            .iter()
            .filter(|(_, _, f)| *f)
            .map(|(_, r, _)| r.viol)
            .fold(0.0, f64::max);
        println!(
            "{label:<10} {name:<12} n={:>3}  t med {:>7.4}  p90 {:>7.4}  p99 {:>7.4}  max {:>7.4} ms | it med {:>3} max {:>3} | ok {:>3}/{:<3} infeas ok {:>2}/{:<2} | |gap| med {:.1e} max {:.1e} viol max {:.1e}",
            picked.len(),
            median(&t),
            pct(&t, 0.9),
            pct(&t, 0.99),
            pct(&t, 1.0),
            median(&it) as usize,
            pct(&it, 1.0) as usize,
            ok,
            nf,
            inf_ok,
            picked.len() - nf,
            if gaps.is_empty() { 0.0 } else { median(&gaps) },
            gmax,
            vmax
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, def: usize| -> usize {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|s| s.parse().ok())
            .unwrap_or(def)
    };
    let reps = arg("--reps", 5).max(1);
    let open_every = arg("--open-every", 5);
    let verbose = args.iter().any(|a| a == "--verbose");
    let only: Option<String> = args
        .iter()
        .position(|a| a == "--only")
        .map(|i| args[i + 1].clone());
    let insts = anchor_instances("instances.json");
    let nexts = anchor_instances("instances_next.json");
    let refv: Value =
        serde_json::from_str(&std::fs::read_to_string(anchors_path("reference.json")).unwrap()).unwrap();
    let refs = load_ref(&refv, "results");
    let refs_next = load_ref(&refv, "results_next");

    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_default();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("CPU: {cpu}; load before: {}", load.trim());
    println!("reps per instance: {reps} (median kept)");

    let mut settings = Settings::default();
    settings.solver.backend = subt_core::solver::SolverBackend::Sqp;
    let argf = |name: &str| -> Option<f64> {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|s| s.parse().ok())
    };
    if let Some(v) = argf("--warm-barrier") {
        settings.solver.sqp.warm_barrier = v;
    }
    if let Some(v) = argf("--initial-barrier") {
        settings.solver.sqp.initial_barrier = v;
    }
    if let Some(v) = argf("--tol-stat") {
        settings.solver.sqp.tolerance_stationarity = v;
    }
    if let Some(v) = argf("--tol-comp") {
        settings.solver.sqp.tolerance_complementarity = v;
    }
    if let Some(v) = argf("--tol-con") {
        settings.solver.sqp.tolerance_constraint_m = v;
    }
    if args.iter().any(|a| a == "--no-duals") {
        settings.solver.sqp.warm_start_duals = false;
    }
    if args.iter().any(|a| a == "--gauss-newton") {
        settings.solver.sqp.exact_hessian = false;
    }
    println!("settings: {:?}", settings.solver.sqp);
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut ocp = Ocp::new(&settings.model, &settings.ocp);
    let nd = settings.ocp.n_decision();
    let mut u = vec![0.0; nd];
    let mut u_cold = vec![vec![0.0; nd]; insts.len()];
    let dump: Option<String> = args
        .iter()
        .position(|a| a == "--dump")
        .map(|i| args[i + 1].clone());
    let mut dumped: Vec<Value> = Vec::new();
    let mut cold_rows = Vec::new();
    let mut warm_rows = Vec::new();
    let mut refs_viol = Vec::new();
    for (i, inst) in insts.iter().enumerate() {
        if let Some(o) = &only {
            if !inst.id.contains(o.as_str()) {
                continue;
            }
        }
        let mut times = Vec::with_capacity(reps);
        let mut rep = None;
        for _ in 0..reps {
            solver.reset();
            ocp.hover_guess(&mut u);
            let t0 = Instant::now();
            let r = solver.solve(&inst.params, &mut u);
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            rep = Some(r);
        }
        let rep = rep.unwrap();
        u_cold[i].copy_from_slice(&u);
        let (j, viol) = ocp.cost_and_violation(&inst.params, &u);
        let r = &refs[i];
        let gap = (j - r.j) / r.j.abs().max(1.0);
        let (status, iters) = status_of(&rep);
        if verbose {
            println!(
                "cold {:<18} {:?} it {:>3} t {:.4} ms J {:.6} J* {:.6} gap {:+.2e} viol {:.2e} (ref {:.2e}) {}",
                inst.id,
                status,
                iters,
                median(&times),
                j,
                r.j,
                gap,
                viol,
                r.viol,
                rep.as_ref().err().map(|e| e.to_string()).unwrap_or_default()
            );
        }
        refs_viol.push(r.viol);
        let cat = inst.category.as_deref().unwrap_or("");
        cold_rows.push((
            cat_static(cat),
            r.feasible,
            Row {
                t_ms: median(&times),
                status,
                gap,
                viol,
                iters,
            },
        ));

        // warm: successor instance from the shifted cold solution (and shifted multipliers)
        let nx = &nexts[i];
        let rn = &refs_next[i];
        let mut times = Vec::with_capacity(reps);
        let mut rep = None;
        let mut uw = u.clone();
        for _ in 0..reps {
            solver.reset();
            ocp.hover_guess(&mut uw);
            let _ = solver.solve(&inst.params, &mut uw);
            shift_warm_start(&mut uw);
            let t0 = Instant::now();
            let r = solver.solve(&nx.params, &mut uw);
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            rep = Some(r);
        }
        let rep = rep.unwrap();
        let (j, viol) = ocp.cost_and_violation(&nx.params, &uw);
        let gap = (j - rn.j) / rn.j.abs().max(1.0);
        let (status, iters) = status_of(&rep);
        if verbose {
            println!(
                "warm {:<18} {:?} it {:>3} t {:.4} ms J {:.6} J* {:.6} gap {:+.2e} viol {:.2e}",
                nx.id,
                status,
                iters,
                median(&times),
                j,
                rn.j,
                gap,
                viol
            );
        }
        if dump.is_some() {
            let st = |s: SolveStatus| s.as_str();
            dumped.push(serde_json::json!({
                "id": inst.id, "cold_status": st(cold_rows.last().map(|r: &(&str, bool, Row)| r.2.status).unwrap()),
                "cold_t_ms": cold_rows.last().map(|r: &(&str, bool, Row)| r.2.t_ms).unwrap(),
                "u_cold": u_cold[i], "id_next": nx.id, "warm_status": st(status),
                "warm_t_ms": median(&times), "u_warm": uw,
            }));
        }
        warm_rows.push((
            cat_static(cat),
            rn.feasible,
            Row {
                t_ms: median(&times),
                status,
                gap,
                viol,
                iters,
            },
        ));
    }
    if let Some(path) = &dump {
        std::fs::write(path, serde_json::to_string(&dumped).unwrap()).expect("write --dump file");
        println!("wrote {path}");
    }
    println!();
    summary("sqp cold", &cold_rows, &refs_viol);
    summary("sqp warm", &warm_rows, &refs_viol);

    if open_every > 0 {
        let d = Settings::default();
        let mut open = OpenSolver::new(&d.model, &d.ocp, OpenMethod::Penalty, &d.solver.open);
        let mut rows = Vec::new();
        let mut rv = Vec::new();
        for (i, inst) in insts.iter().enumerate().step_by(open_every) {
            if let Some(o) = &only {
                if !inst.id.contains(o.as_str()) {
                    continue;
                }
            }
            ocp.hover_guess(&mut u);
            let t0 = Instant::now();
            let rep = open.solve(&inst.params, &mut u);
            let t_ms = t0.elapsed().as_secs_f64() * 1e3;
            let (j, viol) = ocp.cost_and_violation(&inst.params, &u);
            let r = &refs[i];
            let gap = (j - r.j) / r.j.abs().max(1.0);
            let (status, iters) = status_of(&rep);
            rv.push(r.viol);
            rows.push((
                cat_static(inst.category.as_deref().unwrap_or("")),
                r.feasible,
                Row {
                    t_ms,
                    status,
                    gap,
                    viol,
                    iters,
                },
            ));
        }
        println!();
        println!("OpEn baseline (open-penalty, default Settings), every {open_every}th instance, 1 rep, cold from hover:");
        summary("open cold", &rows, &rv);
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load after: {}", load.trim());
}

fn cat_static(c: &str) -> &'static str {
    match c {
        "a_free" => "a_free",
        "b_tunnel" => "b_tunnel",
        "c_active" => "c_active",
        _ => "d_infeas",
    }
}
