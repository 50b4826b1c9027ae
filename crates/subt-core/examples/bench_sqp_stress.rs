//! Stress benchmark of the `sqp` backend: random instances around the anchors' ranges and random
//! initial guesses; prints status counts and iteration / time statistics.
//! `cargo run --release -p subt-core --example bench_sqp_stress [-- COUNT]`

use std::time::Instant;

use subt_core::ocp::Ocp;
use subt_core::rng::SplitMix64;
use subt_core::solver::{SolveStatus, Solver, SqpSolver};
use subt_core::stats::{quantile_sorted, sorted_without_nan};
use subt_core::testing::{random_params, stress_guess, ParamRanges};
use subt_core::Settings;

fn main() {
    let count: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let settings = Settings::default();
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut ocp = Ocp::new(&settings.model, &settings.ocp);
    let mut rng = SplitMix64(7);
    let nd = settings.ocp.n_decision();
    let mut u = vec![0.0; nd];
    let mut counts = [0usize; 5];
    let mut errors = 0;
    let mut worst_t: f64 = 0.0;
    let mut its = Vec::new();
    let mut bad = Vec::new();
    for k in 0..count {
        let p = random_params(&mut rng, &ParamRanges::STRESS);
        stress_guess(k, &mut rng, &ocp, &mut solver, &mut u);
        let t0 = Instant::now();
        let r = solver.solve(&p, &mut u);
        let t = t0.elapsed().as_secs_f64() * 1e3;
        worst_t = worst_t.max(t);
        assert!(u.iter().all(|v| v.is_finite()));
        match r {
            Ok(r) => {
                let i = match r.status {
                    SolveStatus::Converged => 0,
                    SolveStatus::Infeasible => 1,
                    SolveStatus::NotConverged => 2,
                    SolveStatus::OutOfTime => 3,
                    SolveStatus::Acceptable => 4,
                };
                counts[i] += 1;
                its.push(r.iterations as f64);
                if (2..=3).contains(&i) && bad.len() < 5 {
                    bad.push(format!("{k}: {r:?} guess {} p {:?}", k % 3, p.to_vector()));
                }
                let (_, viol) = ocp.cost_and_violation(&p, &u);
                assert_eq!(viol, r.max_violation_m);
            }
            Err(e) => {
                errors += 1;
                if bad.len() < 5 {
                    bad.push(format!("{k}: error {e}"));
                }
            }
        }
    }
    let its = sorted_without_nan(its);
    let q = |q: f64| quantile_sorted(&its, q).unwrap_or(f64::NAN);
    println!(
        "{count} solves: converged {} acceptable {} infeasible {} not_converged {} out_of_time {} errors {errors}; iterations median {} p99 {} max {}; worst time {worst_t:.3} ms",
        counts[0],
        counts[4],
        counts[1],
        counts[2],
        counts[3],
        q(0.5),
        q(0.99),
        q(1.0)
    );
    for b in bad {
        println!("  {b}");
    }
}
