//! The tunnel builder: a [`TunnelSpec`] (cross-section, a list of segments, roughness,
//! blockages) swept into a [`TriangleMesh`] with its centreline path.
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

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_finite, check_non_negative, check_positive};

use super::mesh::TriangleMesh;
use super::world_mesh::{StartPose, World};
use crate::error::SimError;

/// Most cross-section rings a tunnel may have: a guard against a mistyped length or spacing
/// (a million rings of 20 edges are already 40 M triangles).
const MAX_RINGS: f64 = 1e6;

/// Most vertices around a cross-section.
const MAX_PROFILE_POINTS: f64 = 1e4;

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

/// A cross-section ring position: floor centre, heading, distance along its tube.
#[derive(Debug, Clone, Copy)]
struct Frame {
    center: [f64; 2],
    heading_rad: f64,
    /// Distance along the tube (noise coordinate).
    s_m: f64,
}

impl Frame {
    fn tangent(&self) -> [f64; 2] {
        [self.heading_rad.cos(), self.heading_rad.sin()]
    }
    fn left(&self) -> [f64; 2] {
        [-self.heading_rad.sin(), self.heading_rad.cos()]
    }
    fn advanced(&self, d: f64) -> Frame {
        let t = self.tangent();
        Frame {
            center: [self.center[0] + d * t[0], self.center[1] + d * t[1]],
            heading_rad: self.heading_rad,
            s_m: self.s_m + d,
        }
    }
}

/// A tube: frames joined by rings; whether each end touches a junction (roughness fades out)
/// or is capped.
struct Tube {
    frames: Vec<Frame>,
    start_at_junction: bool,
    end_at_junction: bool,
    start_capped: bool,
    end_capped: bool,
    /// Offset of this tube's noise coordinate, so stubs do not repeat the main's walls.
    noise_offset_m: f64,
}

/// A junction chamber: its entry frame and whether forward, left, right are open.
struct Chamber {
    entry: Frame,
    open: [bool; 3],
}

/// A profile vertex: position (lateral y, height z) and its outward displacement direction.
#[derive(Debug, Clone, Copy)]
struct ProfilePoint {
    y: f64,
    z: f64,
    out_y: f64,
    out_z: f64,
    /// Perimeter coordinate (noise).
    u: f64,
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

    /// Checks every field; errors name it as `tunnel.<field>` (segments by index).
    pub fn validate(&self) -> Result<(), SimError> {
        let cs = &self.cross_section;
        check_positive("tunnel.cross_section.width_m", cs.width_m)?;
        check_positive("tunnel.cross_section.height_m", cs.height_m)?;
        for (k, v) in self.origin_world_m.iter().enumerate() {
            check_finite(&format!("tunnel.origin_world_m[{k}]"), *v)?;
        }
        check_finite("tunnel.heading_deg", self.heading_deg)?;
        check_positive("tunnel.ring_spacing_m", self.ring_spacing_m)?;
        check_positive("tunnel.profile_spacing_m", self.profile_spacing_m)?;
        check_non_negative("tunnel.start_offset_m", self.start_offset_m)?;
        check_non_negative("tunnel.roughness.amplitude_m", self.roughness.amplitude_m)?;
        check_positive("tunnel.roughness.wavelength_m", self.roughness.wavelength_m)?;
        check_non_negative("tunnel.roughness.taper_m", self.roughness.taper_m)?;
        if self.roughness.amplitude_m >= 0.25 * cs.width_m.min(cs.height_m) {
            return Err(SimError::bad(
                "tunnel.roughness.amplitude_m",
                format!(
                    "{} m is too rough for a {} x {} m cross-section (must be < a quarter of the smaller side)",
                    self.roughness.amplitude_m, cs.width_m, cs.height_m
                ),
            ));
        }
        let fh = self.effective_flight_height_m();
        if !(fh > 0.0 && fh < cs.height_m) {
            return Err(SimError::bad(
                "tunnel.flight_height_m",
                format!("must be in (0, {}) (the tunnel height), got {fh}", cs.height_m),
            ));
        }
        if self.segments.is_empty() {
            return Err(SimError::bad("tunnel.segments", "needs at least one segment"));
        }
        let half_width = 0.5 * cs.width_m;
        for (i, seg) in self.segments.iter().enumerate() {
            let field = |f: &str| format!("tunnel.segments[{i}].{f}");
            match *seg {
                Segment::Straight { length_m } => check_positive(&field("length_m"), length_m)?,
                Segment::Arc { radius_m, turn_deg } => {
                    check_finite(&field("turn_deg"), turn_deg)?;
                    if turn_deg == 0.0 || turn_deg.abs() > 360.0 {
                        return Err(SimError::bad(
                            field("turn_deg"),
                            format!("must be non-zero and within +-360, got {turn_deg}"),
                        ));
                    }
                    if !(radius_m.is_finite() && radius_m > half_width + self.roughness.amplitude_m) {
                        return Err(SimError::bad(
                            field("radius_m"),
                            format!(
                                "must exceed half the width plus the roughness ({} m), got {radius_m}",
                                half_width + self.roughness.amplitude_m
                            ),
                        ));
                    }
                }
                Segment::SCurve { length_m, offset_m } => {
                    check_positive(&field("length_m"), length_m)?;
                    check_finite(&field("offset_m"), offset_m)?;
                    if offset_m.abs() >= length_m {
                        return Err(SimError::bad(
                            field("offset_m"),
                            format!("|offset| must be below the length {length_m}, got {offset_m}"),
                        ));
                    }
                    if offset_m != 0.0 {
                        let (radius, _) = s_curve_arcs(length_m, offset_m);
                        if radius <= half_width + self.roughness.amplitude_m {
                            return Err(SimError::bad(
                                field("offset_m"),
                                format!(
                                    "the bends' radius {radius:.2} m is not more than half the width plus \
                                     the roughness; lengthen the S-curve or reduce the offset"
                                ),
                            ));
                        }
                    }
                }
                Segment::Junction {
                    exit,
                    forward_branch_m,
                    left_branch_m,
                    right_branch_m,
                } => {
                    let branches = [
                        ("forward_branch_m", forward_branch_m, JunctionExit::Straight),
                        ("left_branch_m", left_branch_m, JunctionExit::Left),
                        ("right_branch_m", right_branch_m, JunctionExit::Right),
                    ];
                    for (name, branch, side) in branches {
                        if let Some(len) = branch {
                            check_positive(&field(name), len)?;
                            if side == exit {
                                return Err(SimError::bad(
                                    field(name),
                                    "is the main tunnel's exit; a stub there is not allowed",
                                ));
                            }
                        }
                    }
                }
            }
        }
        let total_length_m: f64 = self
            .segments
            .iter()
            .map(|seg| match *seg {
                Segment::Straight { length_m } | Segment::SCurve { length_m, .. } => length_m,
                Segment::Arc { radius_m, turn_deg } => radius_m * turn_deg.abs().to_radians(),
                Segment::Junction {
                    forward_branch_m,
                    left_branch_m,
                    right_branch_m,
                    ..
                } => {
                    cs.width_m
                        + forward_branch_m.unwrap_or(0.0)
                        + left_branch_m.unwrap_or(0.0)
                        + right_branch_m.unwrap_or(0.0)
                }
            })
            .sum();
        let rings = total_length_m / self.ring_spacing_m;
        if rings > MAX_RINGS {
            return Err(SimError::bad(
                "tunnel.ring_spacing_m",
                format!("{total_length_m:.0} m of tunnel would need {rings:.0} rings (at most {MAX_RINGS})"),
            ));
        }
        let perimeter_m = 2.0 * (cs.width_m + cs.height_m);
        if perimeter_m / self.profile_spacing_m > MAX_PROFILE_POINTS {
            return Err(SimError::bad(
                "tunnel.profile_spacing_m",
                format!(
                    "a {perimeter_m:.1} m cross-section would need more than {MAX_PROFILE_POINTS} points"
                ),
            ));
        }
        for (i, b) in self.blockages.iter().enumerate() {
            let field = |f: &str| format!("tunnel.blockages[{i}].{f}");
            check_non_negative(&field("at_m"), b.at_m)?;
            check_positive(&field("thickness_m"), b.thickness_m)?;
            check_non_negative(&field("gap_width_m"), b.gap_width_m)?;
            check_non_negative(&field("gap_height_m"), b.gap_height_m)?;
            check_finite(&field("gap_lateral_m"), b.gap_lateral_m)?;
            if let Some(h) = b.gap_center_height_m {
                check_non_negative(&field("gap_center_height_m"), h)?;
            }
        }
        Ok(())
    }

    /// Builds the mesh, the centreline path and the start pose.
    pub fn build(&self) -> Result<TunnelGeometry, SimError> {
        self.validate()?;
        let profile = self.profile();
        let (tubes, chambers, main_path) = self.lay_out();
        let mut mesh = TriangleMesh::new();
        let base_z = self.origin_world_m[2];
        for tube in &tubes {
            self.sweep_tube(&mut mesh, tube, &profile, base_z);
        }
        for chamber in &chambers {
            self.add_chamber(&mut mesh, chamber, &profile, base_z);
        }
        let path_length = polyline_length(&main_path);
        for (i, b) in self.blockages.iter().enumerate() {
            if b.at_m > path_length {
                return Err(SimError::bad(
                    format!("tunnel.blockages[{i}].at_m"),
                    format!(
                        "{} m is beyond the end of the tunnel ({path_length:.1} m)",
                        b.at_m
                    ),
                ));
            }
            let frame = frame_at(&main_path, b.at_m);
            self.add_blockage(&mut mesh, b, &frame, base_z);
        }
        let fh = self.effective_flight_height_m();
        let path_world_m: Vec<[f64; 3]> = main_path
            .iter()
            .map(|f| [f.center[0], f.center[1], base_z + fh])
            .collect();
        let start_frame = frame_at(&main_path, self.start_offset_m.min(path_length));
        let start = StartPose {
            position_world_m: [start_frame.center[0], start_frame.center[1], base_z + fh],
            yaw_rad: start_frame.heading_rad,
        };
        mesh.check(&self.name)?;
        Ok(TunnelGeometry {
            mesh,
            path_world_m,
            start,
        })
    }

    /// Builds the tunnel and its BVH as a [`World`] named `self.name`.
    pub fn build_world(&self) -> Result<World, SimError> {
        let geometry = self.build()?;
        World::from_mesh(
            self.name.clone(),
            geometry.mesh,
            Some(geometry.start),
            geometry.path_world_m,
        )
    }

    /// The closed cross-section polyline (floor first), with outward directions.
    fn profile(&self) -> Vec<ProfilePoint> {
        let cs = &self.cross_section;
        let (hw, h) = (0.5 * cs.width_m, cs.height_m);
        let spacing = self.profile_spacing_m;
        // Corner polyline, counter-clockwise seen from behind (y left, z up): floor from right
        // to left, left wall up, roof, right wall down.
        let mut outline: Vec<[f64; 2]> = Vec::new();
        let push_edge = |outline: &mut Vec<[f64; 2]>, a: [f64; 2], b: [f64; 2]| {
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            let n = (len / spacing).ceil().max(1.0) as usize;
            for k in 0..n {
                let t = k as f64 / n as f64;
                outline.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        };
        match cs.shape {
            CrossSectionShape::Rectangular => {
                push_edge(&mut outline, [-hw, 0.0], [hw, 0.0]);
                push_edge(&mut outline, [hw, 0.0], [hw, h]);
                push_edge(&mut outline, [hw, h], [-hw, h]);
                push_edge(&mut outline, [-hw, h], [-hw, 0.0]);
            }
            CrossSectionShape::Arched => {
                let rise = hw.min(h);
                let wall = h - rise;
                push_edge(&mut outline, [-hw, 0.0], [hw, 0.0]);
                if wall > 1e-9 {
                    push_edge(&mut outline, [hw, 0.0], [hw, wall]);
                }
                // Ramanujan's perimeter of the half ellipse.
                let (a, b) = (hw, rise);
                let perimeter = 0.5 * PI * (3.0 * (a + b) - ((3.0 * a + b) * (a + 3.0 * b)).sqrt());
                let n = ((perimeter / spacing).ceil() as usize).max(12);
                for k in 0..n {
                    let t = PI * k as f64 / n as f64;
                    outline.push([hw * t.cos(), wall + rise * t.sin()]);
                }
                if wall > 1e-9 {
                    push_edge(&mut outline, [-hw, wall], [-hw, 0.0]);
                }
            }
        }
        let mut u = 0.0;
        let mut points = Vec::with_capacity(outline.len());
        for (k, p) in outline.iter().enumerate() {
            if k > 0 {
                let q = outline[k - 1];
                u += ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
            }
            // Outward: away from the point (0, h/2); none on the floor, horizontal at the
            // floor corners so the floor stays flat.
            let (mut oy, mut oz) = if p[1] <= 1e-9 {
                if (p[0].abs() - hw).abs() <= 1e-9 {
                    (p[0].signum(), 0.0)
                } else {
                    (0.0, 0.0)
                }
            } else {
                (p[0], p[1] - 0.5 * h)
            };
            let norm = (oy * oy + oz * oz).sqrt();
            if norm > 0.0 {
                oy /= norm;
                oz /= norm;
            }
            points.push(ProfilePoint {
                y: p[0],
                z: p[1],
                out_y: oy,
                out_z: oz,
                u,
            });
        }
        points
    }

    /// Walks the segments: the tubes to sweep, the junction chambers (their entry frames) and
    /// the main path (frames at ring stations, through the junction centres).
    fn lay_out(&self) -> (Vec<Tube>, Vec<Chamber>, Vec<Frame>) {
        let w = self.cross_section.width_m;
        let spacing = self.ring_spacing_m;
        let mut tubes = Vec::new();
        let mut chambers = Vec::new();
        let mut path: Vec<Frame> = Vec::new();
        let mut frame = Frame {
            center: [self.origin_world_m[0], self.origin_world_m[1]],
            heading_rad: self.heading_deg.to_radians(),
            s_m: 0.0,
        };
        let mut current = Tube {
            frames: vec![frame],
            start_at_junction: false,
            end_at_junction: false,
            start_capped: self.start_capped,
            end_capped: false,
            noise_offset_m: 0.0,
        };
        path.push(frame);
        let mut stub_count = 0usize;
        for seg in &self.segments {
            match *seg {
                Segment::Straight { length_m } => {
                    let n = (length_m / spacing).ceil().max(1.0) as usize;
                    let start = frame;
                    for k in 1..=n {
                        frame = start.advanced(length_m * k as f64 / n as f64);
                        current.frames.push(frame);
                        path.push(frame);
                    }
                }
                Segment::Arc { radius_m, turn_deg } => {
                    frame = push_arc(
                        &mut current,
                        &mut path,
                        frame,
                        radius_m,
                        turn_deg.to_radians(),
                        spacing,
                    );
                }
                Segment::SCurve { length_m, offset_m } => {
                    if offset_m == 0.0 {
                        let n = (length_m / spacing).ceil().max(1.0) as usize;
                        let start = frame;
                        for k in 1..=n {
                            frame = start.advanced(length_m * k as f64 / n as f64);
                            current.frames.push(frame);
                            path.push(frame);
                        }
                    } else {
                        let (radius, angle) = s_curve_arcs(length_m, offset_m);
                        let sign = offset_m.signum();
                        frame = push_arc(&mut current, &mut path, frame, radius, sign * angle, spacing);
                        frame = push_arc(&mut current, &mut path, frame, radius, -sign * angle, spacing);
                    }
                }
                Segment::Junction {
                    exit,
                    forward_branch_m,
                    left_branch_m,
                    right_branch_m,
                } => {
                    current.end_at_junction = true;
                    tubes.push(std::mem::replace(
                        &mut current,
                        Tube {
                            frames: Vec::new(),
                            start_at_junction: true,
                            end_at_junction: false,
                            start_capped: false,
                            end_capped: false,
                            noise_offset_m: 0.0,
                        },
                    ));
                    chambers.push(Chamber {
                        entry: frame,
                        open: [
                            exit == JunctionExit::Straight || forward_branch_m.is_some(),
                            exit == JunctionExit::Left || left_branch_m.is_some(),
                            exit == JunctionExit::Right || right_branch_m.is_some(),
                        ],
                    });
                    let centre = frame.advanced(0.5 * w);
                    path.push(centre);
                    let face = |turn: f64| {
                        let mut f = centre;
                        f.heading_rad += turn;
                        f.advanced(0.5 * w)
                    };
                    let sides = [
                        (JunctionExit::Straight, forward_branch_m, 0.0),
                        (JunctionExit::Left, left_branch_m, 0.5 * PI),
                        (JunctionExit::Right, right_branch_m, -0.5 * PI),
                    ];
                    for (side, branch, turn) in sides {
                        if side == exit {
                            frame = face(turn);
                            current.frames.push(frame);
                            path.push(frame);
                        } else if let Some(len) = branch {
                            stub_count += 1;
                            let f0 = face(turn);
                            let n = (len / spacing).ceil().max(1.0) as usize;
                            let frames = (0..=n).map(|k| f0.advanced(len * k as f64 / n as f64)).collect();
                            tubes.push(Tube {
                                frames,
                                start_at_junction: true,
                                end_at_junction: false,
                                start_capped: false,
                                end_capped: self.branches_capped,
                                noise_offset_m: 10_000.0 * stub_count as f64,
                            });
                        }
                    }
                }
            }
        }
        current.end_capped = self.end_capped;
        tubes.push(current);
        tubes.retain(|t| t.frames.len() >= 2);
        (tubes, chambers, path)
    }

    fn displacement_m(&self, tube: &Tube, frame_index: usize, p: &ProfilePoint) -> f64 {
        let r = &self.roughness;
        if r.amplitude_m <= 0.0 || (p.out_y == 0.0 && p.out_z == 0.0) {
            return 0.0;
        }
        let s = tube.frames[frame_index].s_m;
        let s0 = tube.frames[0].s_m;
        let s1 = tube.frames[tube.frames.len() - 1].s_m;
        let mut weight: f64 = 1.0;
        if r.taper_m > 0.0 {
            if tube.start_at_junction {
                weight = weight.min(smoothstep((s - s0) / r.taper_m));
            }
            if tube.end_at_junction {
                weight = weight.min(smoothstep((s1 - s) / r.taper_m));
            }
        } else if (tube.start_at_junction && frame_index == 0)
            || (tube.end_at_junction && frame_index + 1 == tube.frames.len())
        {
            weight = 0.0;
        }
        let x = (s + tube.noise_offset_m) / r.wavelength_m;
        let y = p.u / r.wavelength_m;
        let noise =
            0.67 * value_noise(r.seed, x, y) + 0.33 * value_noise(r.seed ^ 0x9e37_79b9, 2.0 * x, 2.0 * y);
        r.amplitude_m * weight * noise.clamp(-1.0, 1.0)
    }

    fn sweep_tube(&self, mesh: &mut TriangleMesh, tube: &Tube, profile: &[ProfilePoint], base_z: f64) {
        let m = profile.len() as u32;
        let first = mesh.vertices_m.len() as u32;
        for (i, f) in tube.frames.iter().enumerate() {
            let l = f.left();
            for p in profile {
                let d = self.displacement_m(tube, i, p);
                let y = p.y + d * p.out_y;
                let z = p.z + d * p.out_z;
                mesh.push_vertex([f.center[0] + y * l[0], f.center[1] + y * l[1], base_z + z]);
            }
        }
        for i in 0..tube.frames.len() as u32 - 1 {
            let a = first + i * m;
            let b = a + m;
            for k in 0..m {
                let k1 = (k + 1) % m;
                mesh.push_quad(a + k, a + k1, b + k1, b + k);
            }
        }
        let caps = [
            (tube.start_capped, first),
            (tube.end_capped, first + (tube.frames.len() as u32 - 1) * m),
        ];
        for (capped, ring) in caps {
            if !capped {
                continue;
            }
            let mut c = [0.0; 3];
            for k in 0..m {
                let v = mesh.vertices_m[(ring + k) as usize];
                for j in 0..3 {
                    c[j] += v[j] / m as f64;
                }
            }
            let ci = mesh.push_vertex(c);
            for k in 0..m {
                mesh.triangles.push([ci, ring + k, ring + (k + 1) % m]);
            }
        }
    }

    /// A square chamber entered through `entry`: floor, flat roof at the tunnel height, and
    /// on each side a wall (closed) or the fill between the profile and the roof (open).
    fn add_chamber(&self, mesh: &mut TriangleMesh, chamber: &Chamber, profile: &[ProfilePoint], base_z: f64) {
        let (entry, open) = (&chamber.entry, chamber.open);
        let w = self.cross_section.width_m;
        let h = self.cross_section.height_m;
        let hw = 0.5 * w;
        let centre = entry.advanced(hw);
        let t = centre.tangent();
        let l = centre.left();
        let at = |a: f64, b: f64, z: f64| {
            [
                centre.center[0] + a * t[0] + b * l[0],
                centre.center[1] + a * t[1] + b * l[1],
                base_z + z,
            ]
        };
        for z in [0.0, h] {
            let q = [at(-hw, -hw, z), at(hw, -hw, z), at(hw, hw, z), at(-hw, hw, z)];
            let i = mesh.push_vertex(q[0]);
            for v in &q[1..] {
                mesh.push_vertex(*v);
            }
            mesh.push_quad(i, i + 1, i + 2, i + 3);
        }
        // The four sides, as (outward heading offset, open?).
        for (turn, is_open) in [
            (PI, true),
            (0.0, open[0]),
            (0.5 * PI, open[1]),
            (-0.5 * PI, open[2]),
        ] {
            let heading = centre.heading_rad + turn;
            let (o, lf) = ([heading.cos(), heading.sin()], [-heading.sin(), heading.cos()]);
            let face = [centre.center[0] + hw * o[0], centre.center[1] + hw * o[1]];
            let pt = |y: f64, z: f64| [face[0] + y * lf[0], face[1] + y * lf[1], base_z + z];
            if !is_open {
                let i = mesh.push_vertex(pt(-hw, 0.0));
                mesh.push_vertex(pt(hw, 0.0));
                mesh.push_vertex(pt(hw, h));
                mesh.push_vertex(pt(-hw, h));
                mesh.push_quad(i, i + 1, i + 2, i + 3);
                continue;
            }
            // Fill between the (smooth) profile above the floor and the roof line.
            let m = profile.len();
            for k in 0..m {
                let (p, q) = (profile[k], profile[(k + 1) % m]);
                if p.z <= 1e-9 && q.z <= 1e-9 {
                    continue;
                }
                let (tp, tq) = (h - p.z > 1e-6, h - q.z > 1e-6);
                match (tp, tq) {
                    (false, false) => {}
                    (true, true) => {
                        let i = mesh.push_vertex(pt(p.y, p.z));
                        mesh.push_vertex(pt(q.y, q.z));
                        mesh.push_vertex(pt(q.y, h));
                        mesh.push_vertex(pt(p.y, h));
                        mesh.push_quad(i, i + 1, i + 2, i + 3);
                    }
                    (true, false) => mesh.push_triangle(pt(p.y, p.z), pt(q.y, q.z), pt(p.y, h)),
                    (false, true) => mesh.push_triangle(pt(p.y, p.z), pt(q.y, q.z), pt(q.y, h)),
                }
            }
        }
    }

    fn add_blockage(&self, mesh: &mut TriangleMesh, b: &Blockage, frame: &Frame, base_z: f64) {
        let cs = &self.cross_section;
        let margin = self.roughness.amplitude_m + 0.3;
        let (y_lo, y_hi) = (-0.5 * cs.width_m - margin, 0.5 * cs.width_m + margin);
        let z_hi = cs.height_m + margin;
        let t_half = 0.5 * b.thickness_m;
        let mut boxes: Vec<[f64; 4]> = Vec::new(); // [y0, y1, z0, z1]
        if b.gap_width_m <= 0.0 || b.gap_height_m <= 0.0 {
            boxes.push([y_lo, y_hi, 0.0, z_hi]);
        } else {
            let zc = b.gap_center_height_m.unwrap_or(self.effective_flight_height_m());
            let (gy0, gy1) = (
                b.gap_lateral_m - 0.5 * b.gap_width_m,
                b.gap_lateral_m + 0.5 * b.gap_width_m,
            );
            let (gz0, gz1) = ((zc - 0.5 * b.gap_height_m).max(0.0), zc + 0.5 * b.gap_height_m);
            let candidates = [
                [y_lo, y_hi, 0.0, gz0],
                [y_lo, y_hi, gz1, z_hi],
                [y_lo, gy0, gz0, gz1],
                [gy1, y_hi, gz0, gz1],
            ];
            for c in candidates {
                let c = [c[0].max(y_lo), c[1].min(y_hi), c[2].max(0.0), c[3].min(z_hi)];
                if c[1] - c[0] > 1e-6 && c[3] - c[2] > 1e-6 {
                    boxes.push(c);
                }
            }
        }
        let t = frame.tangent();
        let l = frame.left();
        for [y0, y1, z0, z1] in boxes {
            let corner = |a: f64, y: f64, z: f64| {
                [
                    frame.center[0] + a * t[0] + y * l[0],
                    frame.center[1] + a * t[1] + y * l[1],
                    base_z + z,
                ]
            };
            let i = mesh.vertices_m.len() as u32;
            for a in [-t_half, t_half] {
                for (y, z) in [(y0, z0), (y1, z0), (y1, z1), (y0, z1)] {
                    mesh.push_vertex(corner(a, y, z));
                }
            }
            // 0..3 the near face, 4..7 the far face.
            mesh.push_quad(i, i + 1, i + 2, i + 3);
            mesh.push_quad(i + 4, i + 7, i + 6, i + 5);
            for k in 0..4 {
                let k1 = (k + 1) % 4;
                mesh.push_quad(i + k, i + 4 + k, i + 4 + k1, i + k1);
            }
        }
    }
}

/// Radius and angle of each of the two arcs of an S-curve.
fn s_curve_arcs(length_m: f64, offset_m: f64) -> (f64, f64) {
    let angle = 2.0 * (offset_m.abs() / length_m).atan();
    (length_m / (2.0 * angle.sin()), angle)
}

fn push_arc(
    tube: &mut Tube,
    path: &mut Vec<Frame>,
    start: Frame,
    radius: f64,
    turn: f64,
    spacing: f64,
) -> Frame {
    let arc_len = radius * turn.abs();
    let n = ((arc_len / spacing).ceil() as usize)
        .max((turn.abs() / 10f64.to_radians()).ceil() as usize)
        .max(1);
    let sign = turn.signum();
    let l = start.left();
    // Centre of the turn: to the left for a left turn.
    let c = [
        start.center[0] + sign * radius * l[0],
        start.center[1] + sign * radius * l[1],
    ];
    let mut frame = start;
    for k in 1..=n {
        let a = turn * k as f64 / n as f64;
        let heading = start.heading_rad + a;
        // Position: centre minus sign * radius * left(heading).
        let lh = [-heading.sin(), heading.cos()];
        frame = Frame {
            center: [c[0] - sign * radius * lh[0], c[1] - sign * radius * lh[1]],
            heading_rad: heading,
            s_m: start.s_m + arc_len * k as f64 / n as f64,
        };
        tube.frames.push(frame);
        path.push(frame);
    }
    frame
}

fn polyline_length(path: &[Frame]) -> f64 {
    path.windows(2)
        .map(|w| {
            ((w[1].center[0] - w[0].center[0]).powi(2) + (w[1].center[1] - w[0].center[1]).powi(2)).sqrt()
        })
        .sum()
}

/// The frame at arc length `s` along the path polyline (heading of the segment it is on).
fn frame_at(path: &[Frame], s: f64) -> Frame {
    let mut acc = 0.0;
    for w in path.windows(2) {
        let d = [w[1].center[0] - w[0].center[0], w[1].center[1] - w[0].center[1]];
        let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if len > 0.0 && acc + len >= s {
            let t = (s - acc) / len;
            return Frame {
                center: [w[0].center[0] + t * d[0], w[0].center[1] + t * d[1]],
                heading_rad: d[1].atan2(d[0]),
                s_m: s,
            };
        }
        acc += len;
    }
    *path.last().unwrap_or(&Frame {
        center: [0.0; 2],
        heading_rad: 0.0,
        s_m: 0.0,
    })
}

fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

fn hash_unit(seed: u64, i: i64, j: i64) -> f64 {
    // SplitMix64 of the lattice point: uniform in [-1, 1].
    let mut z = seed
        ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Smooth 2D value noise in [-1, 1] on a unit lattice.
fn value_noise(seed: u64, x: f64, y: f64) -> f64 {
    let (xi, yi) = (x.floor(), y.floor());
    let (fx, fy) = (smoothstep(x - xi), smoothstep(y - yi));
    let (i, j) = (xi as i64, yi as i64);
    let a = hash_unit(seed, i, j);
    let b = hash_unit(seed, i + 1, j);
    let c = hash_unit(seed, i, j + 1);
    let d = hash_unit(seed, i + 1, j + 1);
    let top = a + fx * (b - a);
    let bottom = c + fx * (d - c);
    top + fy * (bottom - top)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_tunnel_counts_and_path() {
        let spec = TunnelSpec::straight(100.0, CrossSection::rectangular(6.0, 4.0));
        let g = spec.build().unwrap();
        // 100 rings spaced 1 m, 20 profile edges, 2 triangles each, plus a start cap.
        assert_eq!(g.mesh.triangle_count(), 100 * 20 * 2 + 20);
        assert!((polyline_length_3(&g.path_world_m) - 100.0).abs() < 1e-9);
        assert_eq!(g.start.position_world_m, [2.0, 0.0, 2.0]);
    }

    #[test]
    fn value_noise_is_bounded_and_seeded() {
        for k in 0..1000 {
            let (x, y) = (k as f64 * 0.173, k as f64 * 0.091);
            let v = value_noise(3, x, y);
            assert!((-1.0..=1.0).contains(&v));
            assert_eq!(v, value_noise(3, x, y));
        }
        assert_ne!(value_noise(1, 0.5, 0.5), value_noise(2, 0.5, 0.5));
    }

    #[test]
    fn s_curve_ends_offset_and_parallel() {
        let spec = TunnelSpec {
            segments: vec![Segment::s_curve(30.0, 6.0)],
            ..TunnelSpec::default()
        };
        let (_, _, path) = spec.lay_out();
        let end = path.last().unwrap();
        assert!((end.center[0] - 30.0).abs() < 1e-9 && (end.center[1] - 6.0).abs() < 1e-9);
        assert!(end.heading_rad.abs() < 1e-12);
    }

    fn polyline_length_3(p: &[[f64; 3]]) -> f64 {
        p.windows(2)
            .map(|w| super::super::world_mesh::dist3(w[0], w[1]))
            .sum()
    }
}
