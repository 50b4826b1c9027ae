//! `World::cast_ray` (parry's BVH, the winner's distance kept from its test) answers every
//! ray exactly as the original BVH path (`World::cast_ray_reference`) does: the same f64 bits
//! or the same `None`. Rays from points along each world's path and anywhere inside its
//! bounds, in random, axis-aligned and grazing directions (nearly in a triangle's plane), with
//! short, long and exactly-at-a-hit ranges.

use subt_sim::world::{triangle_cross_m2, CrossSection, RandomTunnelSettings, TunnelSpec};
use subt_sim::World;

/// SplitMix64: a small deterministic generator for the test rays.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    /// A random unit vector (uniform on the sphere).
    fn direction(&mut self) -> [f64; 3] {
        let z = self.range(-1.0, 1.0);
        let a = self.range(0.0, std::f64::consts::TAU);
        let r = (1.0 - z * z).sqrt();
        [r * a.cos(), r * a.sin(), z]
    }
}

/// What one world's rays found.
#[derive(Debug, Default)]
struct Tally {
    rays: usize,
    hits: usize,
}

/// A point along the world's path (or the bounds' centre line without one), jittered.
fn path_point(world: &World, rng: &mut Rng) -> [f64; 3] {
    let path = world.path_world_m();
    let (lo, hi) = world.bounds_world_m();
    let base = if path.len() >= 2 {
        let i = rng.below(path.len() - 1);
        let f = rng.unit();
        [0, 1, 2].map(|k| path[i][k] + f * (path[i + 1][k] - path[i][k]))
    } else {
        [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]))
    };
    [0, 1, 2].map(|k| base[k] + rng.range(-0.5, 0.5))
}

/// A direction nearly in the plane of a random triangle, from a point near that plane.
fn grazing_ray(world: &World, rng: &mut Rng) -> ([f64; 3], [f64; 3]) {
    let mesh = world.mesh();
    let [a, b, c] = mesh.triangle_corners_m(rng.below(mesh.triangle_count()));
    let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = triangle_cross_m2(a, b, c);
    let n_len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let tilt = [0.0, 1e-12, 1e-7, 1e-3][rng.below(4)] * rng.range(-1.0, 1.0);
    let offset = [0.0, 1e-9, 1e-4, 0.05][rng.below(4)] * rng.range(-1.0, 1.0);
    let (u, v) = (rng.unit(), rng.unit());
    let back = rng.range(0.0, 3.0);
    let along = [0, 1, 2].map(|k| u * e1[k] + (1.0 - u) * e2[k] * v);
    let origin =
        [0, 1, 2].map(|k| a[k] + u * e1[k] + v * (1.0 - u) * e2[k] + offset * n[k] / n_len - back * along[k]);
    let dir = [0, 1, 2].map(|k| along[k] + tilt * n[k] / n_len);
    (origin, dir)
}

/// Ray `i` through `cast_ray`: it must give the reference's answer bit for bit (panics
/// otherwise); returns that answer.
fn same_as_reference(
    world: &World,
    i: usize,
    origin: [f64; 3],
    dir: [f64; 3],
    max_range_m: f64,
) -> Option<f64> {
    let reference = world.cast_ray_reference(origin, dir, max_range_m);
    let got = world.cast_ray(origin, dir, max_range_m);
    assert_eq!(
        got.map(f64::to_bits),
        reference.map(f64::to_bits),
        "{}: ray {i} from {origin:?} along {dir:?} within {max_range_m} m: cast_ray {got:?}, reference {reference:?}",
        world.name()
    );
    reference
}

/// Casts `rays` rays of every kind both ways; panics on the first difference.
fn compare(world: &World, seed: u64, rays: usize) -> Tally {
    let mut rng = Rng(seed);
    let (lo, hi) = world.bounds_world_m();
    let axes: [[f64; 3]; 6] = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let mut tally = Tally::default();
    for i in 0..rays {
        let (origin, dir) = match i % 5 {
            0 | 1 => (path_point(world, &mut rng), rng.direction()),
            2 => {
                let inside = [0, 1, 2].map(|k| rng.range(lo[k] - 1.0, hi[k] + 1.0));
                (inside, rng.direction())
            }
            3 => {
                let o = if rng.unit() < 0.5 {
                    path_point(world, &mut rng)
                } else {
                    [0, 1, 2].map(|k| rng.range(lo[k], hi[k]))
                };
                (o, axes[rng.below(6)])
            }
            _ => grazing_ray(world, &mut rng),
        };
        let max_range_m = match rng.below(4) {
            0 => rng.range(0.05, 2.0),
            1 => rng.range(2.0, 40.0),
            2 => 100.0,
            _ => 1000.0,
        };
        let reference = same_as_reference(world, i, origin, dir, max_range_m);
        tally.rays += 1;
        if let Some(t) = reference {
            tally.hits += 1;
            // The range boundary: exactly at the hit, and just short of it.
            for max in [t, t * (1.0 - 1e-12), t * (1.0 - 1e-7)] {
                same_as_reference(world, i, origin, dir, max);
                tally.rays += 1;
            }
        }
    }
    tally
}

fn check(world: &World, seed: u64, rays: usize) {
    let tally = compare(world, seed, rays);
    println!("{}: {tally:?}", world.name());
    assert!(
        tally.hits > rays / 4,
        "{}: too few hits to test much: {tally:?}",
        world.name()
    );
}

#[test]
fn cast_ray_matches_the_reference_on_builtin_meshes() {
    for (k, name) in subt_sim::world::BUILTIN_WORLD_NAMES.iter().enumerate() {
        let world = World::builtin(name).unwrap();
        check(&world, 1000 + k as u64, 20_000);
    }
}

#[test]
fn cast_ray_matches_the_reference_on_builder_tunnels() {
    // Axis-aligned walls and floors: rays along them and through their shared edges.
    let boxy = TunnelSpec::straight(50.0, CrossSection::rectangular(4.0, 3.0))
        .build_world()
        .unwrap();
    check(&boxy, 7, 20_000);
    for seed in 0..3 {
        let world = TunnelSpec::random(seed, &RandomTunnelSettings::default())
            .unwrap()
            .build_world()
            .unwrap();
        check(&world, 100 + seed, 10_000);
    }
}
