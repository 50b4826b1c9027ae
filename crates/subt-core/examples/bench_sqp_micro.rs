//! Micro-benchmark of the `sqp` backend on one instance (the minimum over many repeats, so
//! that machine load matters less): `cargo run --release -p subt-core --example bench_sqp_micro`.

use std::time::Instant;

use subt_core::ocp::{Ocp, OcpParams};
use subt_core::solver::{Solver, SqpSolver};
use subt_core::Settings;

fn main() {
    let settings = Settings::default();
    let mut solver = SqpSolver::new(&settings.model, &settings.ocp, &settings.solver.sqp);
    let ocp = Ocp::new(&settings.model, &settings.ocp);
    // 100_c_side-like: side wall close, moving toward it
    let cases = [
        (
            "free",
            OcpParams::from_vector(&[
                1.55365, 0.548416, -0.47696, 0.49741, 0.135631, -0.135046, 5.311346, 9.557532, 8.069278,
                9.222572, 14.54197, 1.024188, 1.009668, -0.050212, 0.197896, -0.053884, 9.174813, 1.0,
            ]),
        ),
        (
            "wall ahead",
            OcpParams::from_vector(&[
                1.0, 0.8, 0.0, 0.0, 0.0, 0.0, 2.0, 8.0, 3.0, 3.0, 4.0, 1.0, 1.2, 0.0, 0.0, 0.0, 9.8, 1.0,
            ]),
        ),
    ];
    let mut u = vec![0.0; settings.ocp.n_decision()];
    // SQP_P="p0, p1, ..., p17" (the anchors' parameter vector): solve that one from hover
    if let Ok(v) = std::env::var("SQP_P") {
        let x: Vec<f64> = v.split(',').map(|t| t.trim().parse().unwrap()).collect();
        let mut a = [0.0; 18];
        a.copy_from_slice(&x);
        solver.reset();
        ocp.hover_guess(&mut u);
        let r = solver.solve(&OcpParams::from_vector(&a), &mut u);
        println!("{r:?}");
        return;
    }
    for (name, p) in cases.iter() {
        let mut best = f64::INFINITY;
        let mut its = 0;
        for _ in 0..2000 {
            solver.reset();
            ocp.hover_guess(&mut u);
            let t0 = Instant::now();
            let r = solver.solve(p, &mut u).unwrap();
            best = best.min(t0.elapsed().as_secs_f64() * 1e6);
            its = r.iterations;
        }
        println!(
            "{name:<12} min {best:8.2} us  iterations {its}  per iteration {:6.2} us",
            best / its as f64
        );
    }
}
