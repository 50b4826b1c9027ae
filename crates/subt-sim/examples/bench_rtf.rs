//! Real-time factor of the closed loop (simulated seconds per wall second, one thread) for
//! every shipped scenario, or the ones named on the command line:
//! `cargo run --release -p subt-sim --example bench_rtf [NAME ...]`.

use std::time::Instant;

use subt_sim::runner::{shipped_scenario, ClosedLoop, SHIPPED_SCENARIOS};

fn main() -> Result<(), subt_sim::SimError> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names: Vec<String> = if args.is_empty() {
        SHIPPED_SCENARIOS.iter().map(|(n, _)| n.to_string()).collect()
    } else {
        args
    };
    println!(
        "| scenario | simulated s | wall s | RTF | end | collided | min clearance m | coverage | step us median / p99 / max |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for name in &names {
        let scenario = shipped_scenario(name)?;
        let started = Instant::now();
        let outcome = ClosedLoop::new(&scenario)?.finish();
        let wall_s = started.elapsed().as_secs_f64();
        let m = &outcome.metrics;
        println!(
            "| {} | {:.1} | {:.2} | {:.0}x | {} | {} | {:.3} | {} | {:.0} / {:.0} / {:.0} |",
            name,
            m.simulated_s,
            wall_s,
            m.simulated_s / wall_s,
            m.end_reason,
            m.collided,
            m.min_clearance_m,
            m.path_coverage
                .map_or("-".to_string(), |c| format!("{:.1}%", 100.0 * c)),
            m.solver_us.median,
            m.solver_us.p99,
            m.solver_us.max,
        );
    }
    Ok(())
}
