//! Named built-in worlds: DARPA SubT meshes (osrf/subt, Apache-2.0; provenance and licence in
//! `assets/meshes/SOURCE.md`), embedded in the binary, each with a nominal start pose and a
//! centreline path found from the geometry (ray casts; see the crate's tests).

use std::f64::consts::FRAC_PI_2;
use std::path::Path;

use super::stl::parse_stl;
use super::world_mesh::{StartPose, World};
use crate::error::SimError;

/// Names accepted by [`World::builtin`].
pub const BUILTIN_WORLD_NAMES: &[&str] = &[
    "subt_tunnel_tile_5",
    "subt_tunnel_tile_1",
    "subt_tunnel_tile_2",
    "subt_simple_tunnel_02",
    "subt_cave_straight_80m",
    "subt_indian_tunnel",
];

macro_rules! mesh_bytes {
    ($file:literal) => {
        include_bytes!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/meshes/",
            $file
        ))
    };
}

/// Nominal flight height above the floor of the tile worlds (the roof crown is 3.66 m, the
/// timber sets about 3.5 m), metres.
const TILE_FLIGHT_HEIGHT_M: f64 = 1.5;

/// Points of a horizontal arc at height `z`: centre `(cx, cy)`, radius `r`, angles `a0 -> a1`.
fn arc(points: &mut Vec<[f64; 3]>, c: (f64, f64), r: f64, a0: f64, a1: f64, z: f64, n: usize) {
    for k in 1..=n {
        let a = a0 + (a1 - a0) * k as f64 / n as f64;
        points.push([c.0 + r * a.cos(), c.1 + r * a.sin(), z]);
    }
}

/// simple_tunnel_02: entrance drift x = 10 -> 4-way at (40, 0), then the loop north, east,
/// south and west back to (40, 0) (corners are 10 m radius arcs; the middle drift from
/// (40, 0) to (80, 0) and the blocked east exit are not on the path).
fn simple_tunnel_02_path() -> Vec<[f64; 3]> {
    let z = TILE_FLIGHT_HEIGHT_M;
    let mut p = vec![[10.0, 0.0, z], [40.0, 0.0, z], [40.0, 30.0, z]];
    arc(&mut p, (50.0, 30.0), 10.0, std::f64::consts::PI, FRAC_PI_2, z, 8);
    p.push([70.0, 40.0, z]);
    arc(&mut p, (70.0, 30.0), 10.0, FRAC_PI_2, 0.0, z, 8);
    p.push([80.0, -30.0, z]);
    arc(&mut p, (70.0, -30.0), 10.0, 0.0, -FRAC_PI_2, z, 8);
    p.push([50.0, -40.0, z]);
    arc(
        &mut p,
        (50.0, -30.0),
        10.0,
        -FRAC_PI_2,
        -std::f64::consts::PI,
        z,
        8,
    );
    p.push([40.0, 0.0, z]);
    p
}

/// tunnel_tile_2: from the opening at (0, -10) (facing -y) round a 10 m radius bend centred
/// at (10, -10) to the opening at (10, 0) (facing +x).
fn tile_2_path() -> Vec<[f64; 3]> {
    let z = TILE_FLIGHT_HEIGHT_M;
    let mut p = vec![[0.0, -10.0, z]];
    arc(
        &mut p,
        (10.0, -10.0),
        10.0,
        std::f64::consts::PI,
        FRAC_PI_2,
        z,
        12,
    );
    p
}

/// cave_straight_80m: the passage centre (wall-to-wall midpoint) 1.5 m above the local floor,
/// measured every 8 m along y.
fn cave_straight_80m_path() -> Vec<[f64; 3]> {
    vec![
        [0.0, -40.0, 1.36],
        [-0.04, -32.0, 1.14],
        [-0.06, -24.0, 1.05],
        [-0.16, -16.0, 1.05],
        [-0.2, -8.0, 0.99],
        [-0.17, 0.0, 0.99],
        [-0.11, 8.0, 1.0],
        [-0.06, 16.0, 1.04],
        [0.01, 24.0, 0.96],
        [0.0, 32.0, 1.01],
        [0.01, 39.8, 1.2],
    ]
}

/// indian_tunnel: the curving middle section of the lava tube (y = 26..74; the entrance
/// chambers at both ends are at another level and not on the path), wall-to-wall midpoints
/// 1.5 m above the local floor.
fn indian_tunnel_path() -> Vec<[f64; 3]> {
    vec![
        [14.79, 26.0, -7.03],
        [15.6, 32.0, -6.9],
        [15.57, 38.0, -7.3],
        [15.59, 41.0, -7.28],
        [12.99, 44.0, -7.16],
        [10.17, 47.0, -7.31],
        [7.22, 50.0, -7.37],
        [5.0, 55.0, -7.3],
        [1.78, 59.0, -7.1],
        [-0.56, 62.0, -7.02],
        [-3.97, 65.0, -7.58],
        [-6.74, 68.0, -7.44],
        [-8.54, 71.0, -7.41],
        [-7.41, 74.0, -7.5],
    ]
}

impl World {
    /// A built-in world by name (see [`BUILTIN_WORLD_NAMES`]):
    ///
    /// | name | content | start (x, y, z; yaw) |
    /// | --- | --- | --- |
    /// | `subt_tunnel_tile_5` | straight 20 m drift along y, 5.6 m wide, arched | (0, -8, 1.5); +90 deg |
    /// | `subt_tunnel_tile_1` | 4-way intersection, arms to +-10 m | (-8, 0, 1.5); 0 |
    /// | `subt_tunnel_tile_2` | 90 deg bend, radius 10 m | (0, -8, 1.5); +90 deg |
    /// | `subt_simple_tunnel_02` | 15-tile network: entrance, two 4-ways, a loop, a blocked exit | (12, 0, 1.5); 0 |
    /// | `subt_cave_straight_80m` | rough-walled 80 m cave passage along y | (-0.04, -36, 1.3); +90 deg |
    /// | `subt_indian_tunnel` | curving lava tube, 10-17 m wide | (15.6, 35, -7.25); +90 deg |
    pub fn builtin(name: &str) -> Result<World, SimError> {
        let z = TILE_FLIGHT_HEIGHT_M;
        let (bytes, start, path): (&[u8], StartPose, Vec<[f64; 3]>) = match name {
            "subt_tunnel_tile_5" => (
                mesh_bytes!("tunnel_tile_5.stl"),
                pose([0.0, -8.0, z], FRAC_PI_2),
                vec![[0.0, -10.0, z], [0.0, 10.0, z]],
            ),
            "subt_tunnel_tile_1" => (
                mesh_bytes!("tunnel_tile_1.stl"),
                pose([-8.0, 0.0, z], 0.0),
                vec![[-10.0, 0.0, z], [10.0, 0.0, z]],
            ),
            "subt_tunnel_tile_2" => (
                mesh_bytes!("tunnel_tile_2.stl"),
                pose([0.0, -8.0, z], FRAC_PI_2),
                tile_2_path(),
            ),
            "subt_simple_tunnel_02" => (
                mesh_bytes!("simple_tunnel_02.stl"),
                pose([12.0, 0.0, z], 0.0),
                simple_tunnel_02_path(),
            ),
            "subt_cave_straight_80m" => (
                mesh_bytes!("cave_straight_80m.stl"),
                pose([-0.04, -36.0, 1.3], FRAC_PI_2),
                cave_straight_80m_path(),
            ),
            "subt_indian_tunnel" => (
                mesh_bytes!("indian_tunnel.stl"),
                pose([15.5, 35.0, -7.25], FRAC_PI_2),
                indian_tunnel_path(),
            ),
            _ => {
                return Err(SimError::UnknownWorld {
                    name: name.to_string(),
                    known: BUILTIN_WORLD_NAMES.join(", "),
                })
            }
        };
        let mesh = parse_stl(bytes, Path::new(name))?;
        World::from_mesh(name, mesh, Some(start), path)
    }
}

fn pose(position_world_m: [f64; 3], yaw_rad: f64) -> StartPose {
    StartPose {
        position_world_m,
        yaw_rad,
    }
}
