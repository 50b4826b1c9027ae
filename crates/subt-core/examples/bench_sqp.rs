//! Benchmark of the `sqp` backend on the shared anchors (`data/anchors/`): cold solves from
//! hover on `instances.json`, warm solves of `instances_next.json` from the shifted cold
//! solution (with the solver's shifted multipliers), accuracy against IPOPT's `reference.json`
//! recomputed with `Ocp::cost_and_violation`, and OpEn (`OpenSolver`, default settings) on a
//! subset as the baseline.
//!
//! `cargo run --release -p subt-core --example sqp_bench [-- --reps 5 --open-every 5 --verbose]`
//! Time: `Instant` around `solve` only; per instance the median of `reps` repeats.

use std::time::Instant;

use serde_json::Value;
use subt_core::model::NU;
use subt_core::ocp::{shift_warm_start, Ocp, OcpParams};
use subt_core::solver::{OpenSolver, SolveStatus, Solver, SqpSolver};
use subt_core::Settings;

struct Inst {
    id: String,
    cat: String,
    p: OcpParams,
}

fn load_instances(path: &str) -> Vec<Inst> {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).expect(path)).unwrap();
    v["instances"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let f = |k: &str| r[k].as_f64().unwrap();
            let arr = |k: &str| -> Vec<f64> {
                r[k].as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect()
            };
            let mut x0 = [0.0; 11];
            x0.copy_from_slice(&arr("x0"));
            let up = arr("u_prev");
            Inst {
                id: r["id"].as_str().unwrap().to_string(),
                cat: r["category"].as_str().unwrap().to_string(),
                p: OcpParams {
                    x0,
                    z_ref_m: f("z_r"),
                    vx_ref_mps: f("vx_r"),
                    vy_ref_mps: f("vy_r"),
                    u_prev: [up[0], up[1], up[2]],
                    safety_distance_m: f("d_s"),
                },
            }
        })
        .collect()
}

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

fn pct(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let k = ((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1);
    v[k]
}

fn median(v: &mut [f64]) -> f64 {
    pct(v, 0.5)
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
        let mut t: Vec<f64> = picked.iter().map(|(_, r, _)| r.t_ms).collect();
        let mut it: Vec<f64> = picked.iter().map(|(_, r, _)| r.iters as f64).collect();
        let ok = picked
            .iter()
            .filter(|(_, r, f)| *f && r.gap <= 1e-4 && r.viol <= 1e-4 && r.status == SolveStatus::Converged)
            .count();
        let nf = picked.iter().filter(|(_, _, f)| *f).count();
        let inf_ok = picked
            .iter()
            .filter(|(i, r, f)| !*f && r.status == SolveStatus::Infeasible && r.viol <= refs_viol[*i] + 1e-3)
            .count();
        let mut gaps: Vec<f64> = picked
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
            median(&mut t.clone()),
            pct(&mut t.clone(), 0.9),
            pct(&mut t.clone(), 0.99),
            pct(&mut t, 1.0),
            median(&mut it.clone()) as usize,
            pct(&mut it, 1.0) as usize,
            ok,
            nf,
            inf_ok,
            picked.len() - nf,
            if gaps.is_empty() { 0.0 } else { median(&mut gaps) },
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
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/anchors");
    let insts = load_instances(&format!("{dir}/instances.json"));
    let nexts = load_instances(&format!("{dir}/instances_next.json"));
    let refv: Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{dir}/reference.json")).unwrap()).unwrap();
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
    let mut solver = SqpSolver::new(&settings);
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
            let r = solver.solve(&inst.p, &mut u);
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            rep = Some(r);
        }
        let rep = rep.unwrap();
        u_cold[i].copy_from_slice(&u);
        let (j, viol) = ocp.cost_and_violation(&inst.p, &u);
        let r = &refs[i];
        let gap = (j - r.j) / r.j.abs().max(1.0);
        let (status, iters) = match &rep {
            Ok(r) => (r.status, r.iterations),
            Err(_) => (SolveStatus::NotConverged, 0),
        };
        if verbose {
            println!(
                "cold {:<18} {:?} it {:>3} t {:.4} ms J {:.6} J* {:.6} gap {:+.2e} viol {:.2e} (ref {:.2e}) {}",
                inst.id,
                status,
                iters,
                median(&mut times.clone()),
                j,
                r.j,
                gap,
                viol,
                r.viol,
                rep.as_ref().err().map(|e| e.to_string()).unwrap_or_default()
            );
        }
        refs_viol.push(r.viol);
        let cat: &str = if inst.cat == "b_tunnel" {
            "b_tunnel"
        } else {
            &inst.cat
        };
        cold_rows.push((
            cat_static(cat),
            r.feasible,
            Row {
                t_ms: median(&mut times),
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
            let _ = solver.solve(&inst.p, &mut uw);
            shift_warm_start(&mut uw);
            let t0 = Instant::now();
            let r = solver.solve(&nx.p, &mut uw);
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            rep = Some(r);
        }
        let rep = rep.unwrap();
        let (j, viol) = ocp.cost_and_violation(&nx.p, &uw);
        let gap = (j - rn.j) / rn.j.abs().max(1.0);
        let (status, iters) = match &rep {
            Ok(r) => (r.status, r.iterations),
            Err(_) => (SolveStatus::NotConverged, 0),
        };
        if verbose {
            println!(
                "warm {:<18} {:?} it {:>3} t {:.4} ms J {:.6} J* {:.6} gap {:+.2e} viol {:.2e}",
                nx.id,
                status,
                iters,
                median(&mut times.clone()),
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
                "warm_t_ms": median(&mut times.clone()), "u_warm": uw,
            }));
        }
        warm_rows.push((
            cat_static(cat),
            rn.feasible,
            Row {
                t_ms: median(&mut times),
                status,
                gap,
                viol,
                iters,
            },
        ));
    }
    let _ = NU;
    if let Some(path) = &dump {
        std::fs::write(path, serde_json::to_string(&dumped).unwrap()).expect("write --dump file");
        println!("wrote {path}");
    }
    println!();
    summary("sqp cold", &cold_rows, &refs_viol);
    summary("sqp warm", &warm_rows, &refs_viol);

    if open_every > 0 {
        let mut open = OpenSolver::new(&Settings::default());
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
            let rep = open.solve(&inst.p, &mut u);
            let t_ms = t0.elapsed().as_secs_f64() * 1e3;
            let (j, viol) = ocp.cost_and_violation(&inst.p, &u);
            let r = &refs[i];
            let gap = (j - r.j) / r.j.abs().max(1.0);
            let (status, iters) = match &rep {
                Ok(r) => (r.status, r.iterations),
                Err(_) => (SolveStatus::NotConverged, 0),
            };
            rv.push(r.viol);
            rows.push((
                cat_static(&inst.cat),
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
