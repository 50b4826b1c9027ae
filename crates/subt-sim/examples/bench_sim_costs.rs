//! Prints what the simulator's pieces cost on this machine: BVH build per built-in world, one
//! 360-beam lidar scan, one clearance query, one plant step. Run with
//! `cargo run --release -p subt-sim --example bench_sim_costs`.

use std::time::Instant;

use subt_sim::sensors::{Lidar2d, LidarSettings};
use subt_sim::world::{CrossSection, Roughness, TunnelSpec, BUILTIN_WORLD_NAMES};
use subt_sim::{AttitudeCommand, Plant, PlantSettings, World};

fn best_of<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..n {
        let t = Instant::now();
        let v = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(v);
    }
    (best, out.expect("n > 0"))
}

fn report(world: &World, build_s: f64) {
    let start = world.start_pose().expect("start pose");
    let plant = Plant::new(PlantSettings::default(), &start, 1).expect("plant");
    let mut lidar = Lidar2d::new(LidarSettings::default(), 1, 1).expect("lidar");
    let mut ranges = Vec::new();
    let scans = 2000;
    let t = Instant::now();
    for _ in 0..scans {
        lidar.scan_now(&plant, world, &mut ranges);
    }
    let scan_us = t.elapsed().as_secs_f64() / scans as f64 * 1e6;
    let p = start.position_world_m;
    let queries = 20_000;
    let t = Instant::now();
    let mut acc = 0.0;
    for k in 0..queries {
        acc += world.distance_to([p[0] + 1e-4 * (k % 7) as f64, p[1], p[2]]);
    }
    let clearance_us = t.elapsed().as_secs_f64() / queries as f64 * 1e6;
    println!(
        "| `{}` | {} | {:.1} | {:.1} | {:.1} | {:.2} |",
        world.name(),
        world.triangle_count(),
        build_s * 1e3,
        world.bvh_build_s() * 1e3,
        scan_us,
        clearance_us + 0.0 * acc
    );
}

fn main() {
    println!("| world | triangles | make world (ms) | of which BVH (ms) | 360-beam scan (us) | clearance query (us) |");
    println!("| --- | --- | --- | --- | --- | --- |");
    for name in BUILTIN_WORLD_NAMES {
        let (s, world) = best_of(3, || World::builtin(name).expect("builtin"));
        report(&world, s);
    }
    let specs = [
        TunnelSpec::straight(100.0, CrossSection::rectangular(6.0, 4.0)),
        TunnelSpec {
            name: "s_shaped_rough".into(),
            roughness: Roughness {
                amplitude_m: 0.15,
                seed: 1,
                ..Roughness::default()
            },
            ..TunnelSpec::s_shaped(CrossSection::arched(3.5, 3.0), 10.0, 3, 30.0, 5.0)
        },
    ];
    for spec in specs {
        let (s, world) = best_of(3, || spec.build_world().expect("tunnel"));
        report(&world, s);
    }

    let start = World::builtin("subt_tunnel_tile_5")
        .expect("tile")
        .start_pose()
        .expect("start");
    let mut plant = Plant::new(PlantSettings::default(), &start, 1).expect("plant");
    let cmd = AttitudeCommand {
        pitch_rad: 0.05,
        yaw_rate_rps: 0.1,
        ..AttitudeCommand::hover(9.8)
    };
    let steps = 100_000;
    let t = Instant::now();
    for _ in 0..steps {
        plant.step(&cmd, 0.0025);
    }
    let substep_us = t.elapsed().as_secs_f64() / steps as f64 * 1e6;
    let t = Instant::now();
    for _ in 0..steps / 20 {
        plant.step(&cmd, 0.05);
    }
    let control_step_us = t.elapsed().as_secs_f64() / (steps / 20) as f64 * 1e6;
    println!();
    println!("plant (RK4, 400 Hz): one 2.5 ms sub-step {substep_us:.3} us; one 50 ms control step (20 sub-steps) {control_step_us:.2} us");
}
