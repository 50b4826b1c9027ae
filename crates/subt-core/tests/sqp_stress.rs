//! Random instances around (and beyond) the anchors' ranges, from hover, random and shifted
//! guesses: the `sqp` backend always returns a finite `u` in the box with a consistent report,
//! and nearly always `Converged` or `Infeasible`.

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

#[test]
fn random_instances_and_guesses() {
    let mut settings = Settings::default();
    settings.solver.sqp.max_time_us = 0;
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let mut ocp = Ocp::new(&settings.model, &settings.ocp);
    let (lo, hi) = (settings.ocp.input_min(), settings.ocp.input_max());
    let mut rng = Rng(11);
    let mut u = vec![0.0; settings.ocp.n_decision()];
    let count = 300;
    let mut solved = 0;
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
        let r = solver.solve(&p, &mut u).unwrap_or_else(|e| panic!("{k}: {e}"));
        assert!(u.iter().all(|v| v.is_finite()), "{k}");
        assert!(
            u.chunks_exact(3)
                .all(|uj| (0..3).all(|i| uj[i] >= lo[i] && uj[i] <= hi[i])),
            "{k}"
        );
        let (j, viol) = ocp.cost_and_violation(&p, &u);
        assert_eq!(viol, r.max_violation_m, "{k}");
        assert!((j - r.cost).abs() <= 1e-12 * j.abs().max(1.0), "{k}");
        match r.status {
            SolveStatus::Converged => {
                assert!(viol <= 1e-6, "{k}: converged with violation {viol}");
                solved += 1;
            }
            SolveStatus::Infeasible => {
                assert!(viol > 1e-6, "{k}");
                solved += 1;
            }
            _ => {}
        }
    }
    assert!(
        solved * 100 >= 99 * count,
        "only {solved} of {count} converged or proved infeasible"
    );
}
