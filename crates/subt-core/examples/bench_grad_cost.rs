//! Micro-benchmark: one augmented cost + gradient evaluation at N = 40.
//! `cargo run --release -p subt-core --example bench_grad_cost`
use std::time::Instant;
use subt_core::ocp::{Ocp, OcpParams};
use subt_core::Settings;

fn main() {
    let s = Settings::default();
    let mut ocp = Ocp::new(&s.model, &s.ocp);
    let p = OcpParams {
        x0: [1.0, 0.8, 0.1, 0.0, 0.1, 0.05, 2.0, 8.0, 1.5, 3.0, 4.0],
        z_ref_m: 1.2,
        vx_ref_mps: 1.0,
        vy_ref_mps: 0.2,
        u_prev: [0.0, 0.0, 9.8],
        safety_distance_m: 1.0,
    };
    let mut u = vec![0.0; 120];
    ocp.hover_guess(&mut u);
    let mut g = vec![0.0; 120];
    let n = 200_000;
    let t0 = Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        u[2] = 9.8 + (k % 7) as f64 * 1e-3;
        acc += ocp.augmented_cost_grad(&p, &u, 100.0, None, &mut g);
    }
    let t = t0.elapsed().as_secs_f64() / n as f64;
    let t1 = Instant::now();
    for k in 0..n {
        u[2] = 9.8 + (k % 7) as f64 * 1e-3;
        acc += ocp.augmented_cost(&p, &u, 100.0, None);
    }
    let tc = t1.elapsed().as_secs_f64() / n as f64;
    println!("cost+grad {:.2} us, cost {:.2} us ({acc:.1})", t * 1e6, tc * 1e6);
}
