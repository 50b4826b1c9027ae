//! The raster's sweeps alone, for comparing two builds: `SweepRaster::cast` of a VLP-16 and an
//! OS0-32 at 60 poses along each of four SubT meshes' paths (tilted by a few degrees), each
//! pose's best thread CPU time over `ROUNDS` rounds, and a hash of every depth of the first
//! round: `cargo run --release -p subt-sim --example sweep_ab [ROUNDS] [WORLD]`.
//!
//! Run the two builds' binaries alternately (the host's speed moves within minutes): their
//! times compare the builds, equal hashes say their depths are the same bits. Session 14 took
//! its raster changes' timings from it (`simple_tunnel_02`, VLP-16: 1.15 -> 0.91-0.98 ms).

use subt_sim::plant::rotation_zyx;
use subt_sim::runner::thread_cpu_time_s;
use subt_sim::world::SweepRaster;
use subt_sim::World;

/// Poses per world.
const POSES: usize = 60;

/// The worlds: the tunnel network (54 k triangles), the two caves and a tile.
const WORLDS: [&str; 4] = [
    "subt_simple_tunnel_02",
    "subt_indian_tunnel",
    "subt_cave_straight_80m",
    "subt_tunnel_tile_1",
];

/// Heads: name, rings, lowest and highest ring (deg), columns, range (m).
const HEADS: [(&str, usize, f64, f64, usize, f64); 2] = [
    ("vlp16", 16, -15.0, 15.0, 1800, 100.0),
    ("os0-32", 32, -45.0, 45.0, 1024, 35.0),
];

/// Pose `k` of [`POSES`]: on the world's path, facing along it, rolled and pitched a little.
fn pose_at(world: &World, k: usize) -> ([f64; 3], [[f64; 3]; 3]) {
    let path = world.path_world_m();
    let x = (k as f64 + 0.5) / POSES as f64 * (path.len() - 1) as f64;
    let i = (x as usize).min(path.len() - 2);
    let f = x - i as f64;
    let (a, b) = (path[i], path[i + 1]);
    let origin = [0, 1, 2].map(|j| a[j] + f * (b[j] - a[j]));
    let yaw = (b[1] - a[1]).atan2(b[0] - a[0]);
    let (roll, pitch) = (0.05 * (k as f64).sin(), 0.07 * (k as f64 * 0.7).cos());
    (origin, rotation_zyx(roll, pitch, yaw))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let rounds: usize = match args.next() {
        Some(a) => a
            .parse()
            .map_err(|e| format!("ROUNDS must be a count, got {a:?}: {e}"))?,
        None => 5,
    };
    let only = args.next();
    if let Some(o) = &only {
        if !WORLDS.contains(&o.as_str()) {
            return Err(format!("WORLD must be one of {WORLDS:?}, got {o:?}").into());
        }
    }
    for name in WORLDS.iter().filter(|w| only.as_deref().is_none_or(|o| o == **w)) {
        let world = World::builtin(name)?;
        for (head, rings, lo_deg, hi_deg, columns, range_m) in HEADS {
            let elevations: Vec<f64> = (0..rings)
                .map(|k| (lo_deg + (hi_deg - lo_deg) * k as f64 / (rings - 1) as f64).to_radians())
                .collect();
            let mut raster = SweepRaster::new(elevations, columns)?;
            let (o, r) = pose_at(&world, 0);
            raster.cast(&world, o, &r, range_m); // the clusters are built on the first cast
            let mut best_s = [f64::INFINITY; POSES];
            let mut hash = 0u64;
            for round in 0..rounds.max(1) {
                for (k, best) in best_s.iter_mut().enumerate() {
                    let (o, r) = pose_at(&world, k);
                    let t0 = thread_cpu_time_s();
                    let depths = raster.cast(&world, o, &r, range_m);
                    *best = best.min(thread_cpu_time_s() - t0);
                    if round == 0 {
                        hash = depths.iter().fold(hash, |h, d| h.rotate_left(5) ^ d.to_bits());
                    }
                }
            }
            let mean_ms = best_s.iter().sum::<f64>() * 1e3 / POSES as f64;
            println!("{name} {head}: {mean_ms:.3} ms per sweep (best of {rounds} per pose), depths hash {hash:016x}");
        }
    }
    Ok(())
}
