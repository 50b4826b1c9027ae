//! Real-time factor of the closed loop (simulated seconds per wall second, one thread) for
//! every shipped scenario, or the ones named on the command line:
//! `cargo run --release -p subt-sim --example bench_rtf [--lidar3d[=vlp16|os0-32|os0-32-512]] [NAME ...]`.
//! `--lidar3d` turns on the 3D lidar (`[sensors.lidar3d]`, default a VLP-16: 16 x 1800 at
//! 10 Hz; `os0-32`: 32 x 1024, `os0-32-512`: 32 x 512) in every scenario: it sweeps
//! (nobody reads it yet), so the RTF shows what the sensor costs.

use std::time::Instant;

use subt_sim::runner::{shipped_scenario, thread_cpu_time_s, ClosedLoop, SHIPPED_SCENARIOS};
use subt_sim::sensors::Lidar3dSettings;

/// The 3D lidar of `--lidar3d[=MODEL]`.
fn lidar3d(model: &str) -> Result<Lidar3dSettings, subt_sim::SimError> {
    let os0 = |columns| Lidar3dSettings {
        enabled: true,
        rings: 32,
        vertical_fov_min_deg: -45.0,
        vertical_fov_max_deg: 45.0,
        columns,
        range_min_m: 0.3,
        range_max_m: 35.0,
        ..Lidar3dSettings::default()
    };
    match model {
        "vlp16" => Ok(Lidar3dSettings {
            enabled: true,
            ..Lidar3dSettings::default()
        }),
        "os0-32" => Ok(os0(1024)),
        "os0-32-512" => Ok(os0(512)),
        other => Err(subt_sim::SimError::bad(
            "--lidar3d",
            format!("unknown model `{other}` (vlp16, os0-32, os0-32-512)"),
        )),
    }
}

fn main() -> Result<(), subt_sim::SimError> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut with_lidar3d = None;
    if let Some(i) = args.iter().position(|a| a.starts_with("--lidar3d")) {
        let flag = args.remove(i);
        with_lidar3d = Some(lidar3d(flag.strip_prefix("--lidar3d=").unwrap_or("vlp16"))?);
    }
    if let Some(l) = &with_lidar3d {
        println!(
            "3D lidar on: {} rings x {} columns at {} Hz",
            l.rings, l.columns, l.rate_hz
        );
    }
    let names: Vec<String> = if args.is_empty() {
        SHIPPED_SCENARIOS.iter().map(|(n, _)| n.to_string()).collect()
    } else {
        args
    };
    println!(
        "| scenario | simulated s | wall s | RTF | CPU s | RTF (CPU) | end | collided | min clearance m | coverage | step us median / p99 / max |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for name in &names {
        let mut scenario = shipped_scenario(name)?;
        if let Some(l) = &with_lidar3d {
            scenario.sensors.lidar3d = l.clone();
        }
        let started = Instant::now();
        let cpu0_s = thread_cpu_time_s();
        let outcome = ClosedLoop::new(&scenario)?.finish();
        let wall_s = started.elapsed().as_secs_f64();
        let cpu_s = thread_cpu_time_s() - cpu0_s;
        let m = &outcome.metrics;
        println!(
            "| {} | {:.1} | {:.2} | {:.0}x | {:.2} | {:.0}x | {} | {} | {:.3} | {} | {:.0} / {:.0} / {:.0} |",
            name,
            m.simulated_s,
            wall_s,
            m.simulated_s / wall_s,
            cpu_s,
            m.simulated_s / cpu_s,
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
