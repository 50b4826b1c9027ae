//! Built-in worlds load, their start poses are collision-free with > 1 m clearance, and their
//! centreline paths run through free space.

use subt_sim::world::BUILTIN_WORLD_NAMES;
use subt_sim::World;

#[test]
fn every_builtin_world_loads_with_a_clear_start_pose() {
    for name in BUILTIN_WORLD_NAMES {
        let world = World::builtin(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let start = world.start_pose().expect("built-in worlds have a start pose");
        let clearance = world.distance_to(start.position_world_m);
        assert!(clearance > 1.0, "{name}: start clearance {clearance:.2} m");
        assert!(!world.intersects_ball(start.position_world_m, 0.3), "{name}");
        assert!(
            world.path_length_m() > 10.0,
            "{name}: path {:.1} m",
            world.path_length_m()
        );
        println!(
            "{name}: {} triangles, BVH {:.1} ms, start clearance {clearance:.2} m, path {:.1} m",
            world.triangle_count(),
            world.bvh_build_s() * 1e3,
            world.path_length_m()
        );
    }
}

#[test]
fn builtin_paths_stay_in_free_space() {
    // The minimum body clearance along each path, sampled every 0.5 m.
    let min_allowed = [
        ("subt_tunnel_tile_5", 1.0),
        ("subt_tunnel_tile_1", 1.0),
        ("subt_tunnel_tile_2", 1.0),
        ("subt_simple_tunnel_02", 1.0),
        ("subt_cave_straight_80m", 1.2),
        ("subt_indian_tunnel", 0.5),
    ];
    for (name, limit) in min_allowed {
        let world = World::builtin(name).unwrap();
        let path = world.path_world_m();
        let mut worst = f64::INFINITY;
        for w in path.windows(2) {
            let len = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
            let n = (len / 0.5).ceil().max(1.0) as usize;
            for k in 0..=n {
                let t = k as f64 / n as f64;
                let p = [0, 1, 2].map(|i| w[0][i] + t * (w[1][i] - w[0][i]));
                worst = worst.min(world.distance_to(p));
            }
        }
        println!("{name}: min clearance along the path {worst:.2} m");
        assert!(worst >= limit, "{name}: path clearance {worst:.2} m < {limit}");
    }
}

#[test]
fn unknown_builtin_is_a_named_error() {
    let err = World::builtin("no_such_world").unwrap_err().to_string();
    assert!(
        err.contains("no_such_world") && err.contains("subt_simple_tunnel_02"),
        "{err}"
    );
}

#[test]
fn lidar_in_the_straight_tile_sees_both_walls() {
    use subt_sim::sensors::{Lidar2d, LidarSettings};
    use subt_sim::{Plant, PlantSettings};
    let world = World::builtin("subt_tunnel_tile_5").unwrap();
    let plant = Plant::new(PlantSettings::default(), &world.start_pose().unwrap(), 1).unwrap();
    let mut lidar = Lidar2d::new(LidarSettings::ideal(), 1, 1).unwrap();
    let mut ranges = Vec::new();
    lidar.scan_now(&plant, &world, &mut ranges);
    // Facing +y in a drift 5.4-5.6 m wide at 1.5 m: left and right walls at about 2.7 m.
    for beam in [90, 270] {
        assert!(
            (2.5..3.0).contains(&ranges[beam]),
            "beam {beam}: {}",
            ranges[beam]
        );
    }
    // The tile ends 18 m ahead and 2 m behind the start: ahead is open (beyond 15 m).
    assert_eq!(ranges[180], f64::INFINITY);
}
