//! The tunnel's description: a [`TunnelSpec`] (cross-section, segments, roughness,
//! blockages, capping, flight height and mesh resolution) and the builder's output
//! [`TunnelGeometry`]. Checked by `validate.rs`, laid out by `layout.rs`, meshed by
//! `sweep.rs` (all in `crates/subt-sim/src/world/tunnel/`).

use serde::{Deserialize, Serialize};

use crate::world::{StartPose, TriangleMesh};

/// Shape of the tunnel's cross-section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CrossSectionShape {
    /// Flat floor, vertical walls, flat roof.
    Rectangular,
    /// Flat floor, vertical walls and a semi-elliptical roof (a mine drift's horseshoe): the
    /// roof rises `min(width / 2, height)` above the top of the walls.
    Arched,
}

/// The tunnel's cross-section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossSection {
    /// Rectangular or arched.
    pub shape: CrossSectionShape,
    /// Wall-to-wall width, metres.
    pub width_m: f64,
    /// Floor-to-roof height (at the crown for an arched roof), metres.
    pub height_m: f64,
}

impl CrossSection {
    /// A rectangular cross-section.
    pub fn rectangular(width_m: f64, height_m: f64) -> Self {
        CrossSection {
            shape: CrossSectionShape::Rectangular,
            width_m,
            height_m,
        }
    }

    /// An arched (horseshoe) cross-section.
    pub fn arched(width_m: f64, height_m: f64) -> Self {
        CrossSection {
            shape: CrossSectionShape::Arched,
            width_m,
            height_m,
        }
    }
}

/// Which opening of a junction the main tunnel leaves through.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JunctionExit {
    /// Straight on.
    #[default]
    Straight,
    /// To the left (+90 deg).
    Left,
    /// To the right (-90 deg).
    Right,
}

/// One piece of the tunnel, continuing from the end of the previous one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Segment {
    /// A straight drift.
    Straight {
        /// Length, metres.
        length_m: f64,
    },
    /// A circular bend of the centreline.
    Arc {
        /// Radius of the centreline, metres (more than half the width).
        radius_m: f64,
        /// Turn angle, degrees, positive to the left.
        turn_deg: f64,
    },
    /// An S-bend: two opposite arcs of equal radius that shift the tunnel sideways by
    /// `offset_m` (positive to the left) over `length_m` and end parallel to the start.
    SCurve {
        /// Length along the start heading, metres.
        length_m: f64,
        /// Lateral shift, metres, positive to the left.
        offset_m: f64,
    },
    /// A square chamber (side = tunnel width) with openings: a T if one of the three other
    /// sides is closed, an X if none is.
    Junction {
        /// Which opening the main tunnel continues through.
        #[serde(default)]
        exit: JunctionExit,
        /// A stub branch through the forward opening, length in metres (ignored if `exit` is
        /// straight; `None`: the side is a wall unless it is the exit).
        #[serde(default)]
        forward_branch_m: Option<f64>,
        /// A stub branch through the left opening, metres.
        #[serde(default)]
        left_branch_m: Option<f64>,
        /// A stub branch through the right opening, metres.
        #[serde(default)]
        right_branch_m: Option<f64>,
    },
}

impl Segment {
    /// A straight drift of `length_m`.
    pub fn straight(length_m: f64) -> Self {
        Segment::Straight { length_m }
    }

    /// A bend of `turn_deg` (positive left) with centreline radius `radius_m`.
    pub fn arc(radius_m: f64, turn_deg: f64) -> Self {
        Segment::Arc { radius_m, turn_deg }
    }

    /// An S-bend over `length_m` shifting by `offset_m` (positive left).
    pub fn s_curve(length_m: f64, offset_m: f64) -> Self {
        Segment::SCurve { length_m, offset_m }
    }

    /// A T junction: the main tunnel turns to `exit` (left or right) and a stub of
    /// `branch_m` goes the other way.
    pub fn tee(exit: JunctionExit, branch_m: f64) -> Self {
        let (left, right) = match exit {
            JunctionExit::Left => (None, Some(branch_m)),
            _ => (Some(branch_m), None),
        };
        Segment::Junction {
            exit,
            forward_branch_m: None,
            left_branch_m: left,
            right_branch_m: right,
        }
    }

    /// An X junction passed straight on, with stubs of `branch_m` to both sides.
    pub fn cross(branch_m: f64) -> Self {
        Segment::Junction {
            exit: JunctionExit::Straight,
            forward_branch_m: None,
            left_branch_m: Some(branch_m),
            right_branch_m: Some(branch_m),
        }
    }
}

/// Rough walls: the displacement of wall and roof vertices along the profile's outward
/// direction is `amplitude_m * noise`, `noise` in [-1, 1] smooth over `wavelength_m`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Roughness {
    /// Largest displacement, metres; 0 = smooth walls.
    pub amplitude_m: f64,
    /// Size of the bumps, metres.
    pub wavelength_m: f64,
    /// Noise seed (a given seed always gives the same walls).
    pub seed: u64,
    /// Length over which the roughness fades out next to a junction chamber, metres.
    pub taper_m: f64,
}

impl Default for Roughness {
    fn default() -> Self {
        Roughness {
            amplitude_m: 0.0,
            wavelength_m: 2.0,
            seed: 0,
            taper_m: 2.0,
        }
    }
}

/// A rock-fall blocking the main tunnel except for a rectangular gap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Blockage {
    /// Distance of the slab's centre along the main path from the tunnel start, metres.
    pub at_m: f64,
    /// Thickness of the slab along the tunnel, metres.
    #[serde(default = "default_blockage_thickness_m")]
    pub thickness_m: f64,
    /// Width of the gap, metres; 0 = fully blocked.
    #[serde(default)]
    pub gap_width_m: f64,
    /// Height of the gap, metres; 0 = fully blocked.
    #[serde(default)]
    pub gap_height_m: f64,
    /// Lateral position of the gap's centre, metres from the centreline, positive left.
    #[serde(default)]
    pub gap_lateral_m: f64,
    /// Height of the gap's centre above the floor, metres (`None`: the flight height).
    #[serde(default)]
    pub gap_center_height_m: Option<f64>,
}

fn default_blockage_thickness_m() -> f64 {
    2.0
}

impl Blockage {
    /// A full blockage (no gap) at `at_m`.
    pub fn full(at_m: f64) -> Self {
        Blockage {
            at_m,
            thickness_m: default_blockage_thickness_m(),
            gap_width_m: 0.0,
            gap_height_m: 0.0,
            gap_lateral_m: 0.0,
            gap_center_height_m: None,
        }
    }

    /// A blockage at `at_m` leaving a centred gap of `gap_width_m` x `gap_height_m` around the
    /// flight height.
    pub fn with_gap(at_m: f64, gap_width_m: f64, gap_height_m: f64) -> Self {
        Blockage {
            gap_width_m,
            gap_height_m,
            ..Blockage::full(at_m)
        }
    }
}

/// Everything the builder needs; `Default` is a 60 m straight 6 x 4 m rectangular tunnel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TunnelSpec {
    /// Name of the world.
    pub name: String,
    /// The cross-section, the same along the whole tunnel.
    pub cross_section: CrossSection,
    /// The pieces, in order from the start.
    pub segments: Vec<Segment>,
    /// Where the tunnel starts: centre of the floor, world frame, metres.
    pub origin_world_m: [f64; 3],
    /// Initial heading, degrees counter-clockwise from world +x.
    pub heading_deg: f64,
    /// Close the start with a wall.
    pub start_capped: bool,
    /// Close the end with a wall (an open end shows the lidar no return).
    pub end_capped: bool,
    /// Close the far ends of junction stubs.
    pub branches_capped: bool,
    /// Rough walls (amplitude 0: smooth).
    pub roughness: Roughness,
    /// Rock-falls across the main tunnel.
    pub blockages: Vec<Blockage>,
    /// Height of the centreline path and the start pose above the floor, metres (`None`:
    /// half the tunnel height).
    pub flight_height_m: Option<f64>,
    /// Distance of the start pose along the path from the tunnel start, metres.
    pub start_offset_m: f64,
    /// Largest spacing of the cross-section rings along the tunnel, metres.
    pub ring_spacing_m: f64,
    /// Largest edge length around a cross-section, metres (an arched roof gets at least 12
    /// edges).
    pub profile_spacing_m: f64,
}

impl Default for TunnelSpec {
    fn default() -> Self {
        TunnelSpec {
            name: "tunnel".into(),
            cross_section: CrossSection::rectangular(6.0, 4.0),
            segments: vec![Segment::straight(60.0)],
            origin_world_m: [0.0; 3],
            heading_deg: 0.0,
            start_capped: true,
            end_capped: false,
            branches_capped: true,
            roughness: Roughness::default(),
            blockages: Vec::new(),
            flight_height_m: None,
            start_offset_m: 2.0,
            ring_spacing_m: 1.0,
            profile_spacing_m: 1.0,
        }
    }
}

/// The builder's output: the mesh, the main centreline path (at flight height) and the
/// start pose.
#[derive(Debug, Clone)]
pub struct TunnelGeometry {
    /// Triangles in metres, world frame.
    pub mesh: TriangleMesh,
    /// The main tunnel's centreline at flight height, world frame, metres (stubs excluded).
    pub path_world_m: Vec<[f64; 3]>,
    /// `start_offset_m` along the path, heading along it.
    pub start: StartPose,
}

impl TunnelSpec {
    /// A straight tunnel of `length_m` with the given cross-section.
    pub fn straight(length_m: f64, cross_section: CrossSection) -> Self {
        TunnelSpec {
            name: format!("straight_{length_m}m"),
            cross_section,
            segments: vec![Segment::straight(length_m)],
            ..TunnelSpec::default()
        }
    }

    /// An S-shaped tunnel: `lead_m` straight, `bends` S-curves of `bend_length_m` alternating
    /// `+offset_m` / `-offset_m`, then `lead_m` straight.
    pub fn s_shaped(
        cross_section: CrossSection,
        lead_m: f64,
        bends: usize,
        bend_length_m: f64,
        offset_m: f64,
    ) -> Self {
        let mut segments = vec![Segment::straight(lead_m)];
        for k in 0..bends {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            segments.push(Segment::s_curve(bend_length_m, sign * offset_m));
        }
        segments.push(Segment::straight(lead_m));
        TunnelSpec {
            name: "s_shaped".into(),
            cross_section,
            segments,
            ..TunnelSpec::default()
        }
    }

    /// The flight height used for the path and the start pose, metres above the floor.
    pub fn effective_flight_height_m(&self) -> f64 {
        self.flight_height_m.unwrap_or(0.5 * self.cross_section.height_m)
    }
}
