//! The tunnel's layout: the segments walked from the origin into tubes (cross-section
//! frames along a centreline), junction chambers and the main path.

use std::f64::consts::PI;

use super::spec::{JunctionExit, Segment, TunnelSpec};

/// A cross-section ring position: floor centre, heading, distance along its tube.
#[derive(Debug, Clone, Copy)]
pub(super) struct Frame {
    /// Floor centre, world x-y, m.
    pub(super) center: [f64; 2],
    /// Heading of the centreline, rad counter-clockwise from world +x.
    pub(super) heading_rad: f64,
    /// Distance along the tube (noise coordinate).
    pub(super) s_m: f64,
}

impl Frame {
    /// Unit vector along the centreline.
    pub(super) fn tangent(&self) -> [f64; 2] {
        [self.heading_rad.cos(), self.heading_rad.sin()]
    }

    /// Unit vector to the left of the centreline.
    pub(super) fn left(&self) -> [f64; 2] {
        [-self.heading_rad.sin(), self.heading_rad.cos()]
    }

    /// The frame `d` metres further along the (straight) centreline.
    pub(super) fn advanced(&self, d: f64) -> Frame {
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
pub(super) struct Tube {
    pub(super) frames: Vec<Frame>,
    pub(super) start_at_junction: bool,
    pub(super) end_at_junction: bool,
    pub(super) start_capped: bool,
    pub(super) end_capped: bool,
    /// Offset of this tube's noise coordinate, so stubs do not repeat the main's walls.
    pub(super) noise_offset_m: f64,
}

/// A junction chamber: its entry frame and whether forward, left, right are open.
pub(super) struct Chamber {
    pub(super) entry: Frame,
    pub(super) open: [bool; 3],
}

impl TunnelSpec {
    /// Walks the segments: the tubes to sweep, the junction chambers (their entry frames) and
    /// the main path (frames at ring stations, through the junction centres).
    pub(super) fn lay_out(&self) -> (Vec<Tube>, Vec<Chamber>, Vec<Frame>) {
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
}

/// Radius and angle of each of the two arcs of an S-curve.
pub(super) fn s_curve_arcs(length_m: f64, offset_m: f64) -> (f64, f64) {
    let angle = 2.0 * (offset_m.abs() / length_m).atan();
    (length_m / (2.0 * angle.sin()), angle)
}

/// Appends an arc of `turn` rad (positive left) of centreline radius `radius` from `start`
/// to the tube and the path; returns its end frame.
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

/// Length of the path polyline, m.
pub(super) fn polyline_length(path: &[Frame]) -> f64 {
    path.windows(2)
        .map(|w| {
            ((w[1].center[0] - w[0].center[0]).powi(2) + (w[1].center[1] - w[0].center[1]).powi(2)).sqrt()
        })
        .sum()
}

/// The frame at arc length `s` along the path polyline (heading of the segment it is on).
pub(super) fn frame_at(path: &[Frame], s: f64) -> Frame {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
