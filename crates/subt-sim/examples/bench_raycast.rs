//! Ray-cast cost of the original BVH path (`World::cast_ray_reference`, the baseline), the
//! BVH path of `World::cast_ray` and the ray grid (`World::cast_ray_grid`), on the same rays in
//! one process, for every built-in mesh (or the named built-in worlds and
//! shipped scenarios' worlds):
//! `cargo run --release -p subt-sim --example bench_raycast [--cell=M] [--tight] [NAME ...]`.
//!
//! The rays are lidar sweeps: an OS0-32-like head (32 rings over +-45 deg, 1024 columns,
//! 35 m) and a VLP-16 (16 rings over +-15 deg, 1800 columns, 100 m) at poses along the world's
//! path, tilted by a few degrees. Each ring (one batch of rays) is timed on each path; the
//! table gives the median and p99 over the batches of the time per ray, and the ratios of the
//! medians (baseline / path: above 1 is faster). Every answer is compared bit for bit; `--cell=M` rebuilds the grid with cells of
//! edge M metres instead of the one chosen from the mesh. `--tight NAME` casts all OS0-32 rays
//! of one world in one loop per path instead (three rounds, thread CPU time per ray).

use std::time::Instant;

use subt_sim::world::BUILTIN_WORLD_NAMES;
use subt_sim::World;

/// One lidar head: rings, their elevation span (deg), columns, range (m).
struct Head {
    name: &'static str,
    rings: usize,
    fov_deg: (f64, f64),
    columns: usize,
    range_m: f64,
}

const HEADS: [Head; 2] = [
    Head {
        name: "os0-32",
        rings: 32,
        fov_deg: (-45.0, 45.0),
        columns: 1024,
        range_m: 35.0,
    },
    Head {
        name: "vlp16",
        rings: 16,
        fov_deg: (-15.0, 15.0),
        columns: 1800,
        range_m: 100.0,
    },
];

/// Poses per world.
const POSES: usize = 40;

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Ring `ring` of `head` at pose `pose` (position, yaw, small roll and pitch): origin and
/// world-frame directions.
fn ring_rays(world: &World, head: &Head, pose: usize, ring: usize, dirs: &mut Vec<[f64; 3]>) -> [f64; 3] {
    let path = world.path_world_m();
    let (lo, hi) = world.bounds_world_m();
    let f = (pose as f64 + 0.5) / POSES as f64;
    let origin = if path.len() >= 2 {
        let x = f * (path.len() - 1) as f64;
        let i = (x as usize).min(path.len() - 2);
        let g = x - i as f64;
        [0, 1, 2].map(|k| path[i][k] + g * (path[i + 1][k] - path[i][k]))
    } else {
        [0, 1, 2].map(|k| lo[k] + (0.3 + 0.4 * f) * (hi[k] - lo[k]))
    };
    let yaw = pose as f64 * 0.7;
    let (roll, pitch) = (0.05 * (pose as f64).sin(), 0.05 * (pose as f64 * 1.3).cos());
    let el = (head.fov_deg.0 + (head.fov_deg.1 - head.fov_deg.0) * ring as f64 / (head.rings - 1) as f64)
        .to_radians();
    let (se, ce) = el.sin_cos();
    dirs.clear();
    for col in 0..head.columns {
        let az = yaw + col as f64 * std::f64::consts::TAU / head.columns as f64;
        let d = [ce * az.cos(), ce * az.sin(), se];
        // Roll about x, then pitch about y: a slightly tilted head.
        let (sr, cr) = roll.sin_cos();
        let d = [d[0], cr * d[1] - sr * d[2], sr * d[1] + cr * d[2]];
        let (sp, cp) = pitch.sin_cos();
        dirs.push([cp * d[0] + sp * d[2], d[1], -sp * d[0] + cp * d[2]]);
    }
    origin
}

fn main() -> Result<(), subt_sim::SimError> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut cell_m = None;
    if let Some(i) = args.iter().position(|a| a.starts_with("--cell=")) {
        let v = args.remove(i);
        cell_m = Some(
            v["--cell=".len()..]
                .parse::<f64>()
                .map_err(|e| subt_sim::SimError::bad("--cell", e.to_string()))?,
        );
    }
    if let Some(i) = args.iter().position(|a| a == "--tight") {
        args.remove(i);
        let name = args
            .first()
            .map(String::as_str)
            .unwrap_or("subt_cave_straight_80m");
        return tight(name, cell_m);
    }
    let names: Vec<String> = if args.is_empty() {
        BUILTIN_WORLD_NAMES.iter().map(|s| s.to_string()).collect()
    } else {
        args
    };
    println!("| world | head | triangles | reference ns/ray median / p99 | BVH ns/ray median / p99 | ratio | grid ns/ray median / p99 | ratio | cell m | grid cells | grid MiB | grid build ms | hits | left to BVH | mismatches |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    let mut dirs = Vec::new();
    for name in &names {
        let mut world = load_world(name)?;
        let mut build_ms = world.build_ray_grid() * 1e3;
        if let Some(c) = cell_m {
            let started = Instant::now();
            world.rebuild_ray_grid(c)?;
            build_ms = started.elapsed().as_secs_f64() * 1e3;
        }
        let (cell, dims, bytes) = world.ray_grid_shape();
        for head in &HEADS {
            // Per path (reference, BVH, grid): ns per ray of each batch, and the answers.
            let mut ns: [Vec<f64>; 3] = Default::default();
            let mut out = [
                vec![None; head.columns],
                vec![None; head.columns],
                vec![None; head.columns],
            ];
            let (mut rays, mut hits, mut undecided, mut mismatches) = (0usize, 0usize, 0usize, 0usize);
            for pose in 0..POSES {
                for ring in 0..head.rings {
                    let origin = ring_rays(&world, head, pose, ring, &mut dirs);
                    // Rotate which path goes first, so cache warmth favours none.
                    for pass in 0..3 {
                        let path = (pose + ring + pass) % 3;
                        let started = Instant::now();
                        for (o, d) in out[path].iter_mut().zip(&dirs) {
                            *o = match path {
                                0 => world.cast_ray_reference(origin, *d, head.range_m),
                                1 => world.cast_ray(origin, *d, head.range_m),
                                _ => world.cast_ray_grid(origin, *d, head.range_m),
                            };
                        }
                        ns[path].push(started.elapsed().as_secs_f64() * 1e9 / head.columns as f64);
                    }
                    for (i, d) in dirs.iter().enumerate() {
                        let bits = out.each_ref().map(|o| o[i].map(f64::to_bits));
                        rays += 1;
                        hits += usize::from(bits[0].is_some());
                        mismatches += usize::from(bits[1] != bits[0] || bits[2] != bits[0]);
                        undecided += usize::from(world.ray_grid_undecided(origin, *d, head.range_m));
                    }
                }
            }
            for v in &mut ns {
                v.sort_by(f64::total_cmp);
            }
            let median = ns.each_ref().map(|v| quantile(v, 0.5));
            let p99 = ns.each_ref().map(|v| quantile(v, 0.99));
            println!(
                "| {} | {} | {} | {:.0} / {:.0} | {:.0} / {:.0} | {:.2}x | {:.0} / {:.0} | {:.2}x | {:.3} | {}x{}x{} | {:.1} | {:.0} | {:.3} | {:.5} | {} |",
                name,
                head.name,
                world.triangle_count(),
                median[0],
                p99[0],
                median[1],
                p99[1],
                median[0] / median[1],
                median[2],
                p99[2],
                median[0] / median[2],
                cell,
                dims[0],
                dims[1],
                dims[2],
                bytes as f64 / (1 << 20) as f64,
                build_ms,
                hits as f64 / rays as f64,
                undecided as f64 / rays as f64,
                mismatches
            );
        }
    }
    Ok(())
}

/// A built-in world by name, else the world of a shipped scenario of that name.
fn load_world(name: &str) -> Result<World, subt_sim::SimError> {
    if BUILTIN_WORLD_NAMES.contains(&name) {
        World::builtin(name)
    } else {
        subt_sim::runner::shipped_scenario(name)?.build_world()
    }
}

/// `--tight`: every OS0-32 ray of `name` in one loop per path, three alternating rounds,
/// thread CPU time per ray (no per-batch timer in the loop).
fn tight(name: &str, cell_m: Option<f64>) -> Result<(), subt_sim::SimError> {
    let mut world = load_world(name)?;
    match cell_m {
        Some(c) => world.rebuild_ray_grid(c)?,
        None => {
            world.build_ray_grid();
        }
    }
    let head = &HEADS[0];
    let mut rays = Vec::new();
    let mut dirs = Vec::new();
    for pose in 0..POSES {
        for ring in 0..head.rings {
            let origin = ring_rays(&world, head, pose, ring, &mut dirs);
            rays.extend(dirs.iter().map(|d| (origin, *d)));
        }
    }
    let cpu = subt_sim::runner::thread_cpu_time_s;
    for round in 0..3 {
        let mut ns = [0.0; 3];
        let mut hits = [0usize; 3];
        for path in 0..3 {
            let started = cpu();
            for (o, d) in &rays {
                let hit = match path {
                    0 => world.cast_ray_reference(*o, *d, head.range_m),
                    1 => world.cast_ray(*o, *d, head.range_m),
                    _ => world.cast_ray_grid(*o, *d, head.range_m),
                };
                hits[path] += usize::from(hit.is_some());
            }
            ns[path] = (cpu() - started) * 1e9 / rays.len() as f64;
        }
        println!(
            "{name} round {round}: {} rays, ns/ray reference {:.0}, BVH {:.0} ({:.2}x), grid {:.0} ({:.2}x), hits {hits:?}",
            rays.len(),
            ns[0],
            ns[1],
            ns[0] / ns[1],
            ns[2],
            ns[0] / ns[2]
        );
    }
    Ok(())
}
