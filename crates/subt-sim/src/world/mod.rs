//! Worlds: triangle meshes with a BVH, loaders, the tunnel builder and the built-in worlds.

mod builtin;
mod mesh;
mod obj;
mod random_tunnel;
mod raster_clusters;
mod stl;
mod sweep_raster;
mod tunnel;
mod world_mesh;

pub use builtin::BUILTIN_WORLD_NAMES;
pub use mesh::{triangle_cross_m2, TriangleMesh};
pub use obj::{parse_obj, read_obj};
pub use random_tunnel::{free_width_m, main_path_length_m, RandomTunnelSettings};
pub use stl::{
    parse_stl, parse_stl_ascii, parse_stl_binary, read_stl, stl_ascii_string, stl_binary_bytes,
    write_stl_ascii, write_stl_binary,
};
pub(crate) use sweep_raster::column_azimuth_rad;
pub use sweep_raster::SweepRaster;
pub use tunnel::{
    Blockage, CrossSection, CrossSectionShape, JunctionExit, Roughness, Segment, TunnelGeometry, TunnelSpec,
};
pub use world_mesh::{read_mesh_file, PathProjection, StartPose, World};
