//! Stress run of the `sqp` backend: random instances around the anchors' ranges and random
//! initial guesses; prints status counts and iteration / time statistics.
//! `cargo run --release -p subt-core --example sqp_stress [-- COUNT]`

use std::time::Instant;

use subt_core::ocp::{shift_warm_start, Ocp, OcpParams};
use subt_core::solver::{SolveStatus, Solver, SqpSolver};
use subt_core::Settings;

struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn main() {
    let count: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let settings = Settings::default();
    let mut solver = SqpSolver::new(&settings);
    let mut ocp = Ocp::new(&settings.model, &settings.ocp);
    let mut rng = Rng(7);
    let nd = settings.ocp.n_decision();
    let mut u = vec![0.0; nd];
    let mut counts = [0usize; 4];
    let mut errors = 0;
    let mut worst_t: f64 = 0.0;
    let mut its = Vec::new();
    let mut bad = Vec::new();
    for k in 0..count {
        let mut x0 = [0.0; 11];
        x0[0] = rng.uniform(0.3, 3.0);
        for v in &mut x0[1..4] {
            *v = rng.uniform(-1.5, 1.5);
        }
        x0[4] = rng.uniform(-0.35, 0.35);
        x0[5] = rng.uniform(-0.35, 0.35);
        for v in &mut x0[6..11] {
            *v = rng.uniform(0.7, 6.0);
        }
        let p = OcpParams {
            x0,
            z_ref_m: rng.uniform(0.3, 4.0),
            vx_ref_mps: rng.uniform(-1.5, 1.5),
            vy_ref_mps: rng.uniform(-1.5, 1.5),
            u_prev: [
                rng.uniform(-0.4, 0.4),
                rng.uniform(-0.4, 0.4),
                rng.uniform(5.0, 15.0),
            ],
            safety_distance_m: 1.0,
        };
        // guess: hover, random, or the previous answer
        match k % 3 {
            0 => ocp.hover_guess(&mut u),
            1 => {
                for (i, v) in u.iter_mut().enumerate() {
                    *v = if i % 3 == 2 {
                        rng.uniform(0.0, 19.6)
                    } else {
                        rng.uniform(-0.4, 0.4)
                    };
                }
            }
            _ => shift_warm_start(&mut u),
        }
        if k % 3 != 2 {
            solver.reset();
        }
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
                };
                counts[i] += 1;
                its.push(r.iterations);
                if i >= 2 && bad.len() < 5 {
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
    its.sort();
    println!(
        "{count} solves: converged {} infeasible {} not_converged {} out_of_time {} errors {errors}; iterations median {} p99 {} max {}; worst time {worst_t:.3} ms",
        counts[0],
        counts[1],
        counts[2],
        counts[3],
        its[its.len() / 2],
        its[its.len() * 99 / 100],
        its[its.len() - 1]
    );
    for b in bad {
        println!("  {b}");
    }
}
