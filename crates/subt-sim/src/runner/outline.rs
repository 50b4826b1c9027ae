//! The tunnel map for a top view (`world_outline.csv`): the mesh cut by a horizontal plane at
//! flight height (one segment per triangle that crosses it) and the centreline path.

use std::io::Write;

use crate::world::World;

/// One segment of the map, world frame, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutlineSegment {
    /// `wall` (mesh slice) or `path` (centreline).
    pub kind: &'static str,
    /// First end `(x, y)`, m.
    pub a_m: [f64; 2],
    /// Second end `(x, y)`, m.
    pub b_m: [f64; 2],
}

/// The walls of `world` cut at height `z_world_m`, and its path.
pub fn world_outline(world: &World, z_world_m: f64) -> Vec<OutlineSegment> {
    let mesh = world.mesh();
    let mut out = Vec::new();
    for t in 0..mesh.triangle_count() {
        let corners = mesh.triangle_corners_m(t);
        let mut ends = [[0.0; 2]; 3];
        let mut n = 0;
        for i in 0..3 {
            let (p, q) = (corners[i], corners[(i + 1) % 3]);
            let (dp, dq) = (p[2] - z_world_m, q[2] - z_world_m);
            // edges crossing the plane (a vertex exactly on it belongs to the upper side)
            if (dp < 0.0) != (dq < 0.0) {
                let s = dp / (dp - dq);
                ends[n] = [p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])];
                n += 1;
            }
        }
        if n == 2 {
            out.push(OutlineSegment {
                kind: "wall",
                a_m: ends[0],
                b_m: ends[1],
            });
        }
    }
    for w in world.path_world_m().windows(2) {
        out.push(OutlineSegment {
            kind: "path",
            a_m: [w[0][0], w[0][1]],
            b_m: [w[1][0], w[1][1]],
        });
    }
    out
}

/// Writes `kind,x0_m,y0_m,x1_m,y1_m` rows.
pub fn write_outline_csv(out: &mut impl Write, segments: &[OutlineSegment]) -> std::io::Result<()> {
    writeln!(out, "kind,x0_m,y0_m,x1_m,y1_m")?;
    for s in segments {
        writeln!(
            out,
            "{},{:.4},{:.4},{:.4},{:.4}",
            s.kind, s.a_m[0], s.a_m[1], s.b_m[0], s.b_m[1]
        )?;
    }
    Ok(())
}
