//! Cost of a whole 3D lidar sweep: every beam cast with `World::cast_ray` (parry's BVH, one
//! ray at a time: the baseline) against `SweepRaster::cast` (the triangles rasterized into the
//! sweep's rings x columns), in one process, at the same poses, for every built-in mesh:
//! `cargo run --release -p subt-sim --example bench_sweep [NAME ...]`.
//!
//! Heads: an OS0-32 (32 rings over +-45 deg, 1024 columns, 35 m) and a VLP-16 (16 rings over
//! +-15 deg, 1800 columns, 100 m), at poses along the world's path, tilted by a few degrees.
//! Each sweep is timed (thread CPU time) both ways, alternately; the table gives the median
//! and p99 per sweep and the ratio of the medians (above 1: the raster is faster). The
//! answers are compared beam by beam (1e-9 relative, as `tests/sweep_raster_exact.rs`; where
//! they differ, the exact f64 answer over every triangle decides and must be the raster's:
//! the last column counts the beams where it overruled `cast_ray`).

use subt_sim::plant::rotation_zyx;
use subt_sim::runner::thread_cpu_time_s;
use subt_sim::world::{SweepRaster, BUILTIN_WORLD_NAMES};
use subt_sim::World;

/// Poses per world.
const POSES: usize = 30;

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn rings(n: usize, lo_deg: f64, hi_deg: f64) -> Vec<f64> {
    (0..n)
        .map(|k| (lo_deg + (hi_deg - lo_deg) * k as f64 / (n - 1) as f64).to_radians())
        .collect()
}

/// Pose `pose` of `POSES` along the path: origin and world-from-sensor rotation (yaw along
/// the path, roll and pitch of a few degrees).
fn pose_at(world: &World, pose: usize) -> ([f64; 3], [[f64; 3]; 3]) {
    let path = world.path_world_m();
    let (lo, hi) = world.bounds_world_m();
    let f = (pose as f64 + 0.5) / POSES as f64;
    let (origin, yaw) = if path.len() >= 2 {
        let x = f * (path.len() - 1) as f64;
        let i = (x as usize).min(path.len() - 2);
        let g = x - i as f64;
        let (a, b) = (path[i], path[i + 1]);
        (
            [0, 1, 2].map(|k| a[k] + g * (b[k] - a[k])),
            (b[1] - a[1]).atan2(b[0] - a[0]),
        )
    } else {
        ([0, 1, 2].map(|k| lo[k] + (0.2 + 0.6 * f) * (hi[k] - lo[k])), 0.0)
    };
    let (roll, pitch) = (0.05 * (pose as f64).sin(), 0.07 * (pose as f64 * 0.7).cos());
    (origin, rotation_zyx(roll, pitch, yaw))
}

fn main() -> Result<(), subt_sim::SimError> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names: Vec<&str> = if args.is_empty() {
        BUILTIN_WORLD_NAMES.to_vec()
    } else {
        args.iter().map(String::as_str).collect()
    };
    let heads = [
        ("os0-32", rings(32, -45.0, 45.0), 1024, 35.0),
        ("vlp16", rings(16, -15.0, 15.0), 1800, 100.0),
    ];
    println!("| world | triangles | head | cast_ray ms median / p99 | raster ms median / p99 | ratio of medians | cast_ray overruled |");
    println!("|---|--:|---|--:|--:|--:|--:|");
    for name in names {
        let world = World::builtin(name)?;
        for (head, elevations, columns, range_m) in &heads {
            let mut raster = SweepRaster::new(elevations.clone(), *columns)?;
            raster.cast(&world, pose_at(&world, 0).0, &pose_at(&world, 0).1, *range_m); // builds the clusters
            let dirs = raster.directions_sensor().to_vec();
            let mut reference = vec![f64::INFINITY; dirs.len()];
            let (mut t_ray, mut t_raster) = (Vec::new(), Vec::new());
            let mut overruled = 0;
            for pose in 0..POSES {
                let (o, r) = pose_at(&world, pose);
                let t0 = thread_cpu_time_s();
                for (out, d) in reference.iter_mut().zip(&dirs) {
                    let w = [0, 1, 2].map(|i| r[i][0] * d[0] + r[i][1] * d[1] + r[i][2] * d[2]);
                    *out = world.cast_ray(o, w, *range_m).unwrap_or(f64::INFINITY);
                }
                let t1 = thread_cpu_time_s();
                let depth = raster.cast(&world, o, &r, *range_m);
                let t2 = thread_cpu_time_s();
                for (i, (a, b)) in reference.iter().zip(depth).enumerate() {
                    let close = |a: f64, b: f64| {
                        (a.is_infinite() && b.is_infinite()) || (a - b).abs() <= 1e-9 * a.max(1.0)
                    };
                    if !close(*a, *b) {
                        // the exact answer decides (see tests/sweep_raster_exact.rs)
                        let d = dirs[i];
                        let w = [0, 1, 2].map(|k| r[k][0] * d[0] + r[k][1] * d[1] + r[k][2] * d[2]);
                        let exact = world
                            .cast_ray_brute_force(o, w, *range_m)
                            .unwrap_or(f64::INFINITY);
                        assert!(
                            close(exact, *b),
                            "{name} {head} pose {pose} beam {i}: exact {exact}, raster {b}"
                        );
                        overruled += 1;
                    }
                }
                t_ray.push((t1 - t0) * 1e3);
                t_raster.push((t2 - t1) * 1e3);
            }
            t_ray.sort_by(f64::total_cmp);
            t_raster.sort_by(f64::total_cmp);
            let (m1, m2) = (quantile(&t_ray, 0.5), quantile(&t_raster, 0.5));
            println!(
                "| {name} | {} | {head} | {m1:.2} / {:.2} | {m2:.2} / {:.2} | {:.1}x | {overruled} of {} |",
                world.triangle_count(),
                quantile(&t_ray, 0.99),
                quantile(&t_raster, 0.99),
                m1 / m2,
                POSES * dirs.len()
            );
        }
    }
    Ok(())
}
