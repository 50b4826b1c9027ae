//! The mesh: the cross-section profile swept along each tube (rough walls displaced by the
//! value noise of `noise.rs`), the junction chambers, the blockages, and
//! [`TunnelSpec::build`] that puts them together.

use std::f64::consts::PI;

use super::layout::{frame_at, polyline_length, Chamber, Frame, Tube};
use super::noise::{smoothstep, value_noise};
use super::spec::{Blockage, CrossSectionShape, TunnelGeometry, TunnelSpec};
use crate::error::SimError;
use crate::world::{StartPose, TriangleMesh, World};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::CrossSection;

    #[test]
    fn straight_tunnel_counts_and_path() {
        let spec = TunnelSpec::straight(100.0, CrossSection::rectangular(6.0, 4.0));
        let g = spec.build().unwrap();
        // 100 rings spaced 1 m, 20 profile edges, 2 triangles each, plus a start cap.
        assert_eq!(g.mesh.triangle_count(), 100 * 20 * 2 + 20);
        assert!((polyline_length_3(&g.path_world_m) - 100.0).abs() < 1e-9);
        assert_eq!(g.start.position_world_m, [2.0, 0.0, 2.0]);
    }

    fn polyline_length_3(p: &[[f64; 3]]) -> f64 {
        p.windows(2)
            .map(|w| crate::world::world_mesh::dist3(w[0], w[1]))
            .sum()
    }
}
