//! The tunnel builder: a [`TunnelSpec`] (cross-section, a list of segments, roughness,
//! blockages) swept into a [`TriangleMesh`](crate::world::TriangleMesh) with its centreline path.
//!
//! The tunnel starts at `origin_world_m` heading `heading_deg` (counter-clockwise from world
//! +x); the floor is flat at the origin's z. Each segment continues where the previous ended:
//! straights, arcs (positive turn = left), S-curves (two opposite arcs with a given lateral
//! offset) and junctions (a square chamber as wide as the tunnel with openings forward, left
//! and right; the main tunnel leaves through `exit`, every other opening asked for gets a
//! straight stub branch). Cross-sections are rectangular or arched (vertical walls under a
//! semi-elliptical roof, a horseshoe). Rough walls displace the wall and roof vertices along
//! the profile's outward direction by seeded value noise (the floor stays flat, and the
//! roughness fades out over `taper_m` next to junctions, so the chambers fit). A blockage is a
//! slab of rock across the tunnel at a distance along the main path, with a rectangular gap.
//!
//! Files: `spec.rs` (the description and the output), `validate.rs` (the checks), `layout.rs`
//! (segments -> tubes, chambers, main path), `sweep.rs` (the mesh and [`TunnelSpec::build`]),
//! `noise.rs` (the walls' value noise).

mod layout;
mod noise;
mod spec;
mod sweep;
mod validate;

pub use spec::{
    Blockage, CrossSection, CrossSectionShape, JunctionExit, Roughness, Segment, TunnelGeometry, TunnelSpec,
};
