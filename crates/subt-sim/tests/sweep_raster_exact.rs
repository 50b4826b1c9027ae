//! `SweepRaster` (every beam of an organized sweep cast at once by rasterizing the triangles)
//! answers each beam as `World::cast_ray` does along the same rotated direction: the same
//! hit or miss, the distance within 1e-9 relative (1 nm at 1 m: the two tests round
//! differently, and at grazing incidence on a wall 50 m away that shows in the 10th digit).
//! Where they differ by more, the exact answer decides: every triangle tested in f64
//! (`World::cast_ray_brute_force`), which the raster must match; `cast_ray`'s BVH casts an
//! f32 ray and orders near-ties by f32 distance, so it can miss a sliver it grazes or keep a
//! hit 1e-7 relative farther (both seen on `subt_simple_tunnel_02`). Sweeps from points along
//! every built-in world's path and of builder tunnels, with random attitudes, in the geometries of a VLP-16, an OS0-32
//! and a head that sees both poles; short and long ranges.

use subt_sim::plant::rotation_zyx;
use subt_sim::rng::SplitMix64;
use subt_sim::world::{CrossSection, RandomTunnelSettings, SweepRaster, TunnelSpec, BUILTIN_WORLD_NAMES};
use subt_sim::World;

/// Rings evenly from `lo_deg` to `hi_deg`.
fn rings(n: usize, lo_deg: f64, hi_deg: f64) -> Vec<f64> {
    (0..n)
        .map(|k| (lo_deg + (hi_deg - lo_deg) * k as f64 / (n - 1) as f64).to_radians())
        .collect()
}

fn mat_vec(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

/// A point along the world's path (the bounds' centre without one), jittered.
fn path_point(world: &World, rng: &mut SplitMix64) -> [f64; 3] {
    let path = world.path_world_m();
    let (lo, hi) = world.bounds_world_m();
    let base = if path.len() >= 2 {
        let i = ((path.len() - 1) as f64 * rng.uniform()) as usize;
        let f = rng.uniform();
        [0, 1, 2].map(|k| path[i][k] + f * (path[i + 1][k] - path[i][k]))
    } else {
        [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]))
    };
    [0, 1, 2].map(|k| base[k] + rng.uniform_in(-0.4, 0.4))
}

/// Sweeps `poses` times in `world`; panics on the first beam that disagrees with the exact
/// answer, and unless more than a quarter of the beams hit and `cast_ray` was overruled by the
/// exact answer on fewer than 1 in 10 000.
fn check(world: &World, raster: &mut SweepRaster, seed: u64, poses: usize) {
    let mut rng = SplitMix64(seed);
    let (mut beams, mut hits, mut overruled) = (0, 0, 0);
    for pose in 0..poses {
        let origin = path_point(world, &mut rng);
        let r = rotation_zyx(
            rng.uniform_in(-0.6, 0.6),
            rng.uniform_in(-0.6, 0.6),
            rng.uniform_in(-3.2, 3.2),
        );
        let range_m = if pose % 3 == 2 {
            rng.uniform_in(0.5, 3.0)
        } else {
            100.0
        };
        let depth = raster.cast(world, origin, &r, range_m).to_vec();
        for (i, (d, got)) in raster.directions_sensor().iter().zip(&depth).enumerate() {
            let got = got.is_finite().then_some(*got);
            let dir = mat_vec(&r, *d);
            let close = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => (a - b).abs() <= 1e-9 * a.max(1.0),
                (None, None) => true,
                _ => false,
            };
            if !close(world.cast_ray(origin, dir, range_m), got) {
                let exact = world.cast_ray_brute_force(origin, dir, range_m);
                assert!(
                    close(exact, got),
                    "{}: pose {pose} at {origin:?}, beam {i} {d:?}, range {range_m}: exact {exact:?}, raster {got:?}",
                    world.name()
                );
                overruled += 1;
            }
            beams += 1;
            hits += usize::from(got.is_some());
        }
    }
    // the sweeps saw walls (a test of misses only would prove little), and cast_ray's
    // near-misses stay rare
    let what = format!(
        "{} ({} beams a sweep)",
        world.name(),
        raster.directions_sensor().len()
    );
    assert!(hits * 4 > beams, "{what}: {hits} hits of {beams} beams");
    assert!(
        overruled * 10_000 < beams,
        "{what}: {overruled} of {beams} beams overruled"
    );
}

#[test]
fn raster_matches_cast_ray_on_every_builtin_world() {
    let heads = [
        (rings(16, -15.0, 15.0), 1800), // a VLP-16
        (rings(32, -45.0, 45.0), 1024), // an OS0-32
        (rings(19, -90.0, 90.0), 360),  // rings at both poles
    ];
    for (w, name) in BUILTIN_WORLD_NAMES.iter().enumerate() {
        let world = World::builtin(name).unwrap();
        for (h, (elevations, columns)) in heads.iter().enumerate() {
            let mut raster = SweepRaster::new(elevations.clone(), *columns).unwrap();
            check(&world, &mut raster, (w * 10 + h) as u64, 8);
        }
    }
}

#[test]
fn raster_matches_cast_ray_in_builder_tunnels() {
    // axis-aligned walls and floors (beams along them, through their shared edges, and the
    // level rings of a level head), and random tunnels with junctions and rough walls
    let mut worlds = vec![TunnelSpec::straight(50.0, CrossSection::rectangular(4.0, 3.0))
        .build_world()
        .unwrap()];
    for seed in 0..3 {
        worlds.push(
            TunnelSpec::random(seed, &RandomTunnelSettings::default())
                .unwrap()
                .build_world()
                .unwrap(),
        );
    }
    let mut raster = SweepRaster::new(rings(16, -15.0, 15.0), 1800).unwrap();
    for (w, world) in worlds.iter().enumerate() {
        check(world, &mut raster, 1000 + w as u64, 6);
    }
}

#[test]
fn bad_sweeps_are_refused_with_the_field() {
    let e = SweepRaster::new(vec![0.2, 0.1], 8).unwrap_err().to_string();
    assert!(e.contains("ring_elevations_rad"), "{e}");
    let e = SweepRaster::new(vec![2.0], 8).unwrap_err().to_string();
    assert!(e.contains("ring_elevations_rad"), "{e}");
    assert!(SweepRaster::new(vec![], 8).is_err());
    assert!(SweepRaster::new(vec![0.0], 0).is_err());
}
