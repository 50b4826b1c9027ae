//! Wall planes from a planar scan: the tangent-plane polygon (the safe-flight-corridor
//! decompositions of Liu et al. 2017 and FIRI, reduced to their first step around one point).
//!
//! The paper's five axes (Section 4, `obstacle_distances`) see only the beams within
//! `sector_half_width_deg` of x+, x-, y+, y-: a corner at 45 deg, or a diagonal wall, is seen
//! by none of them. Here every usable return counts: take the nearest, add the plane through
//! it facing the vehicle, drop every return behind that plane, repeat. The free side of all
//! planes is a convex polygon around the vehicle that holds no return.

use super::beam_class::{beam_classes, BeamClass};
use super::laser_scan::{LaserScan, ScanError};
use super::planes::{ConstraintPlane, PlaneSet};
use super::settings::{PerceptionSettings, MAX_WALL_PLANES};

/// Most beams [`planes_from_scan`] takes (its work buffer lives on the stack: 64 KiB).
pub const MAX_SCAN_BEAMS: usize = 4096;

/// A scan that cannot give planes.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PlanesError {
    /// The scan itself is malformed (see [`ScanError`]).
    #[error(transparent)]
    Scan(#[from] ScanError),
    /// More beams than the work buffer holds.
    #[error("scan has {beams} beams, more than the {max} that planes_from_scan holds")]
    TooManyBeams {
        /// Beams of the scan.
        beams: usize,
        /// [`MAX_SCAN_BEAMS`].
        max: usize,
    },
    /// Too few beams say anything (returns or no-returns): the rest is invalid or dropouts.
    #[error(
        "scan has {usable} usable beams (returns and no-returns) of {beams}, fewer than \
         perception.planes_min_valid_fraction = {min_fraction} of them"
    )]
    TooFewUsableBeams {
        /// Returns and no-returns.
        usable: usize,
        /// Beams of the scan.
        beams: usize,
        /// `perception.planes_min_valid_fraction`.
        min_fraction: f64,
    },
    /// The levelling angles are NaN or infinite.
    #[error("levelling roll_rad and pitch_rad must be finite, got ({roll_rad}, {pitch_rad})")]
    BadLevelling {
        /// The estimated roll \[rad\].
        roll_rad: f64,
        /// The estimated pitch \[rad\].
        pitch_rad: f64,
    },
}

/// The estimated roll and pitch that level the body frame (`R_y(theta) R_x(phi)`, the
/// thrust direction's rotation in `crate::model::dynamics`; FLU: pitch > 0 is nose down).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Levelling {
    /// Roll `phi` \[rad\].
    pub roll_rad: f64,
    /// Pitch `theta` \[rad\].
    pub pitch_rad: f64,
}

impl Levelling {
    /// No tilt (a cloud or scan already levelled).
    pub const LEVEL: Levelling = Levelling {
        roll_rad: 0.0,
        pitch_rad: 0.0,
    };

    /// A body-frame vector in the levelled, yaw-free frame: `R_y(theta) R_x(phi) v`.
    #[inline]
    pub fn level(&self, v: [f64; 3]) -> [f64; 3] {
        let (sp, cp) = self.roll_rad.sin_cos();
        let (st, ct) = self.pitch_rad.sin_cos();
        let [x, y, z] = v;
        let y1 = cp * y - sp * z;
        let z1 = sp * y + cp * z;
        [ct * x + st * z1, y1, -st * x + ct * z1]
    }

    /// `cos(phi) cos(theta)`: the levelled vertical component of the body z axis.
    pub fn cos_tilt(&self) -> f64 {
        self.roll_rad.cos() * self.pitch_rad.cos()
    }

    fn check(&self) -> Result<(), PlanesError> {
        if self.roll_rad.is_finite() && self.pitch_rad.is_finite() {
            Ok(())
        } else {
            Err(PlanesError::BadLevelling {
                roll_rad: self.roll_rad,
                pitch_rad: self.pitch_rad,
            })
        }
    }
}

/// What one call of [`planes_from_scan`] rested on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScanPlanes {
    /// Wall planes pushed.
    pub walls: usize,
    /// Beams with a return.
    pub returns: usize,
    /// Beams without a return within range (free space: no point).
    pub no_returns: usize,
    /// Invalid beams (skipped).
    pub invalid: usize,
    /// Dropouts (no-returns next to a near wall), each taken as a return on the chord
    /// between the nearest returns on either side: never free space.
    pub dropouts: usize,
    /// Points left when the planes ran out (`perception.planes_max_walls`), each covered by
    /// moving the plane it is least in front of in to it.
    pub tightened: usize,
    /// The planes are the sector polygon instead: the tightening above would have brought a
    /// plane nearer than it (see [`planes_from_scan`]).
    pub sectors: bool,
}

/// The `(sin, cos)` of every beam's angle of a scan header, made once and kept while the
/// header stays the same: what [`planes_from_scan`] otherwise computes per return (a wrap of
/// the angle and a `sin_cos`, the same values). A workspace of [`planes_from_scan_cached`].
#[derive(Debug, Clone, PartialEq)]
pub struct BeamDirections {
    /// The header they were made for: `angle_min_rad`'s and `angle_increment_rad`'s bits.
    header: Option<(u64, u64)>,
    sin_cos: Vec<(f64, f64)>,
}

impl Default for BeamDirections {
    fn default() -> Self {
        Self::new()
    }
}

impl BeamDirections {
    /// Room for [`MAX_SCAN_BEAMS`] beams (the one allocation).
    pub fn new() -> Self {
        BeamDirections {
            header: None,
            sin_cos: Vec::with_capacity(MAX_SCAN_BEAMS),
        }
    }

    /// The directions of `scan`'s beams (made again only when its header changed).
    fn of(&mut self, scan: &LaserScan) -> &[(f64, f64)] {
        let header = (scan.angle_min_rad.to_bits(), scan.angle_increment_rad.to_bits());
        if self.header != Some(header) || self.sin_cos.len() != scan.len() {
            self.sin_cos.clear();
            self.sin_cos
                .extend((0..scan.len()).map(|i| scan.beam_angle_rad(i).sin_cos()));
            self.header = Some(header);
        }
        &self.sin_cos
    }
}

/// Beam data during the classification: `[range of a return, NaN]`, or for a dropout
/// `[NaN, range filled in from its neighbours]`, or `[NaN, NaN]`.
const NONE: f64 = f64::NAN;

/// The range at which the ray at `angle_rad` crosses the chord between the hit points of
/// returns `a` and `b` (`(range, angle)` each); the nearer of the two ranges when the chord
/// does not cross it ahead (the two span 180 deg or more).
fn chord_range_m(angle_rad: f64, a: (f64, f64), b: (f64, f64)) -> f64 {
    let pa = [a.0 * a.1.cos(), a.0 * a.1.sin()];
    let pb = [b.0 * b.1.cos(), b.0 * b.1.sin()];
    let u = [angle_rad.cos(), angle_rad.sin()];
    let e = [pb[0] - pa[0], pb[1] - pa[1]];
    let den = u[0] * e[1] - u[1] * e[0];
    let t = (pa[0] * e[1] - pa[1] * e[0]) / den;
    let fallback = a.0.min(b.0);
    if t.is_finite() && t > 0.0 && t <= a.0.max(b.0) {
        t
    } else {
        fallback
    }
}

/// Fills in each dropout (`b[i] = [NaN, inf]`) with the range where its ray crosses the chord
/// between the nearest returns before and after it (wrapping round a full-turn scan): a wall
/// seen on both sides of a dark patch is taken as straight across it. With a return on one
/// side only, that return's range.
fn fill_dropouts(scan: &LaserScan, b: &mut [[f64; 2]]) {
    let cyclic = scan.is_full_turn();
    let n = b.len();
    let is_return = |e: &[f64; 2]| !e[0].is_nan();
    // Forward: each dropout's `[1]` becomes the index of the return before it (or -1).
    let mut carry = if cyclic {
        b.iter().rposition(&is_return).map_or(-1.0, |j| j as f64)
    } else {
        -1.0
    };
    for (i, e) in b.iter_mut().enumerate() {
        if is_return(e) {
            carry = i as f64;
        } else if !e[1].is_nan() {
            e[1] = carry;
        }
    }
    // Backward: with the return after it, the chord.
    let mut after = if cyclic {
        b.iter().position(&is_return)
    } else {
        None
    };
    for i in (0..n).rev() {
        if is_return(&b[i]) {
            after = Some(i);
            continue;
        }
        if b[i][1].is_nan() {
            continue;
        }
        let before = (b[i][1] >= 0.0).then_some(b[i][1] as usize);
        let at = |j: usize| (b[j][0], scan.beam_angle_rad(j));
        b[i][1] = match (before, after) {
            (Some(ja), Some(jb)) if ja != jb => chord_range_m(scan.beam_angle_rad(i), at(ja), at(jb)),
            (Some(j), _) | (None, Some(j)) => b[j][0],
            (None, None) => f64::INFINITY,
        };
    }
}

/// The wall planes around the vehicle seen by `scan`: clears `out` and pushes at most
/// `settings.planes_max_walls` planes (`<= K_MAX - 2`: the roof and the floor go after, see
/// `roof_from_range` and `floor_from_range`).
///
/// Every beam is classified by [`PerceptionSettings`]' rules (REP-117, the dropout guard).
/// A return at range `r` and angle `a` is the body point `(r cos a, r sin a, 0)`, levelled by
/// `levelling` and projected on the horizontal plane: `p`. A dropout is a return where its ray
/// crosses the chord between the returns on either side of its patch (never free space; a
/// straight wall behind a dark patch comes out exact); no-returns and
/// invalid beams give no point. Then the tangent-plane polygon:
/// 1. take the nearest point `q` still alive;
/// 2. push the plane `n = q / |q|` (horizontal), `d = |q| - planes_margin_m`;
/// 3. drop every alive point with `n . p >= d` (behind the plane, `q` included); repeat.
///
/// When the planes run out before the points, each point left is covered by moving in the
/// plane that needs the smallest move (`d = n . p - planes_margin_m`). When the points are
/// all about equally near (a round room or shaft) the greedy planes bunch on one side and that
/// move can take a plane through the vehicle; so the result is then compared with the
/// *sector polygon* (`K = planes_max_walls` equal sectors, the first centred on the nearest
/// point; each sector's plane faces along its bisector, moved in to its nearest point minus
/// the margin), and the one whose nearest plane is farther is kept (the greedy one on a tie).
/// A point is at most `180 deg / K` off its sector's bisector, so **every plane ends at least
/// `r_min cos(180 deg / K) - planes_margin_m` out**, `r_min` the nearest point's range.
///
/// So every return `p` (and every filled-in dropout) ends with `n . p >= d` for some plane,
/// exactly: the free region `n . p < d` of all planes holds none. A scan without any return
/// gives no plane.
///
/// No allocation (a 64 KiB stack buffer); `O(n k)` for `n` beams and a dropout guard of `k`
/// beams, plus `O(n K)` for `K` planes.
///
/// # Errors
/// [`PlanesError`]: a malformed scan, more than [`MAX_SCAN_BEAMS`] beams, non-finite
/// levelling, or usable beams below `planes_min_valid_fraction` of the scan.
pub fn planes_from_scan(
    scan: &LaserScan,
    settings: &PerceptionSettings,
    levelling: Levelling,
    out: &mut PlaneSet,
) -> Result<ScanPlanes, PlanesError> {
    planes_from_scan_with(scan, settings, levelling, None, out)
}

/// [`planes_from_scan`] with the beams' directions kept in `directions` from one call to the
/// next (for a sensor whose header does not change): the same planes and report, to the bit.
///
/// # Errors
/// As [`planes_from_scan`].
pub fn planes_from_scan_cached(
    scan: &LaserScan,
    settings: &PerceptionSettings,
    levelling: Levelling,
    directions: &mut BeamDirections,
    out: &mut PlaneSet,
) -> Result<ScanPlanes, PlanesError> {
    planes_from_scan_with(scan, settings, levelling, Some(directions), out)
}

/// The body of [`planes_from_scan`] and [`planes_from_scan_cached`].
fn planes_from_scan_with(
    scan: &LaserScan,
    settings: &PerceptionSettings,
    levelling: Levelling,
    directions: Option<&mut BeamDirections>,
    out: &mut PlaneSet,
) -> Result<ScanPlanes, PlanesError> {
    out.clear();
    scan.validate()?;
    levelling.check()?;
    let n = scan.len();
    if n > MAX_SCAN_BEAMS {
        return Err(PlanesError::TooManyBeams {
            beams: n,
            max: MAX_SCAN_BEAMS,
        });
    }
    let mut report = ScanPlanes::default();
    let mut buf = [[NONE; 2]; MAX_SCAN_BEAMS];
    for (i, class) in beam_classes(scan, settings) {
        match class {
            BeamClass::Return(r) => {
                report.returns += 1;
                buf[i][0] = r;
            }
            BeamClass::NoReturn => report.no_returns += 1,
            BeamClass::Invalid => report.invalid += 1,
            BeamClass::Dropout => {
                report.dropouts += 1;
                buf[i][1] = f64::INFINITY;
            }
        }
    }
    let usable = report.returns + report.no_returns;
    if (usable as f64) < settings.planes_min_valid_fraction * n as f64 {
        return Err(PlanesError::TooFewUsableBeams {
            usable,
            beams: n,
            min_fraction: settings.planes_min_valid_fraction,
        });
    }
    if report.dropouts > 0 {
        fill_dropouts(scan, &mut buf[..n]);
    }
    // The points, levelled and horizontal, compacted at the front of the buffer.
    let directions = directions.map(|d| d.of(scan));
    let mut alive = 0;
    for i in 0..n {
        let [ret, fill] = buf[i];
        let r = if ret.is_nan() { fill } else { ret };
        if !r.is_finite() {
            continue;
        }
        let (s, c) = match directions {
            Some(d) => d[i],
            None => scan.beam_angle_rad(i).sin_cos(),
        };
        let [x, y, _] = levelling.level([r * c, r * s, 0.0]);
        // a return so far that its square overflows would give a zero normal (found by the
        // `perception` fuzz target: ranges of 1e170 with range_max_m above them)
        let r2 = x * x + y * y;
        if r2 > 1e-18 && r2.is_finite() {
            buf[alive] = [x, y];
            alive += 1;
        }
    }
    let points = alive;
    let margin_m = settings.planes_margin_m;
    let first = out.len();
    while alive > 0 && report.walls < settings.planes_max_walls {
        let (mut best, mut best_r2) = (0, f64::INFINITY);
        for (j, p) in buf[..alive].iter().enumerate() {
            let r2 = p[0] * p[0] + p[1] * p[1];
            if r2 < best_r2 {
                (best, best_r2) = (j, r2);
            }
        }
        let r = best_r2.sqrt();
        let normal = [buf[best][0] / r, buf[best][1] / r];
        let d = r - margin_m;
        if !out.push(ConstraintPlane {
            normal: [normal[0], normal[1], 0.0],
            distance_m: d,
        }) {
            break;
        }
        report.walls += 1;
        let mut j = 0;
        while j < alive {
            let p = buf[j];
            if normal[0] * p[0] + normal[1] * p[1] >= d {
                // kept behind the alive ones: the sector polygon may need every point
                alive -= 1;
                buf.swap(j, alive);
            } else {
                j += 1;
            }
        }
    }
    let walls = &mut out.as_mut_slice()[first..];
    for p in &buf[..alive] {
        let p3 = [p[0], p[1], 0.0];
        let Some(plane) = walls.iter_mut().min_by(|a, b| {
            let ga = a.distance_m - a.along_normal_m(p3);
            let gb = b.distance_m - b.along_normal_m(p3);
            ga.total_cmp(&gb)
        }) else {
            break;
        };
        plane.distance_m = plane.distance_m.min(plane.along_normal_m(p3) - margin_m);
        report.tightened += 1;
    }
    if report.tightened > 0 {
        let nearest = out.as_slice()[first].normal;
        let sectors = SectorPolygon::new(&buf[..points], settings.planes_max_walls, nearest, margin_m);
        let greedy_min_m = out.iter().map(|p| p.distance_m).fold(f64::INFINITY, f64::min);
        if sectors.nearest_m() > greedy_min_m {
            out.clear();
            report.walls = 0;
            for plane in sectors.planes() {
                if out.push(plane) {
                    report.walls += 1;
                }
            }
            report.sectors = true;
        }
    }
    Ok(report)
}

/// `K` equal sectors of the full turn, the first centred on `axis`; per sector, the plane
/// facing along its bisector through its nearest point (minus the margin), `inf` if none.
struct SectorPolygon {
    normals: [[f64; 2]; MAX_WALL_PLANES],
    distances_m: [f64; MAX_WALL_PLANES],
    k: usize,
}

impl SectorPolygon {
    fn new(points: &[[f64; 2]], k: usize, axis: [f64; 3], margin_m: f64) -> Self {
        let k = k.clamp(1, MAX_WALL_PLANES);
        let width_rad = std::f64::consts::TAU / k as f64;
        let axis_rad = axis[1].atan2(axis[0]);
        let mut normals = [[0.0; 2]; MAX_WALL_PLANES];
        for (s, n) in normals[..k].iter_mut().enumerate() {
            let (sin, cos) = (axis_rad + s as f64 * width_rad).sin_cos();
            *n = [cos, sin];
        }
        let mut distances_m = [f64::INFINITY; MAX_WALL_PLANES];
        for p in points {
            let off_rad = p[1].atan2(p[0]) - axis_rad;
            let s = ((off_rad / width_rad).round() as i64).rem_euclid(k as i64) as usize;
            let n = normals[s];
            distances_m[s] = distances_m[s].min(n[0] * p[0] + n[1] * p[1] - margin_m);
        }
        SectorPolygon {
            normals,
            distances_m,
            k,
        }
    }

    /// The nearest plane's distance (`inf` with no point).
    fn nearest_m(&self) -> f64 {
        self.distances_m[..self.k]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    /// The planes of the sectors that hold points.
    fn planes(&self) -> impl Iterator<Item = ConstraintPlane> + '_ {
        (0..self.k)
            .filter(|&s| self.distances_m[s].is_finite())
            .map(|s| ConstraintPlane {
                normal: [self.normals[s][0], self.normals[s][1], 0.0],
                distance_m: self.distances_m[s],
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The range of the ray at `angle` to the line `n . p = c` (unit `n`).
    fn line_range_m(n: [f64; 2], c: f64, angle_rad: f64) -> f64 {
        c / (n[0] * angle_rad.cos() + n[1] * angle_rad.sin())
    }

    #[test]
    fn a_dropout_is_filled_on_the_chord_between_its_neighbours() {
        let deg = f64::to_radians;
        // a wall across the front (x = 2) and a diagonal one (x + y = 2.1 sqrt 2)
        let diagonal = [std::f64::consts::FRAC_1_SQRT_2; 2];
        for (n, c, a_deg, b_deg) in [([1.0, 0.0], 2.0, -10.0, 10.0), (diagonal, 2.1, -20.0, 70.0)] {
            let at = |d: f64| (line_range_m(n, c, deg(d)), deg(d));
            let (a, b) = (at(a_deg), at(b_deg));
            for k in 1..10 {
                let d = a_deg + (b_deg - a_deg) * k as f64 / 10.0;
                let want = line_range_m(n, c, deg(d));
                let got = chord_range_m(deg(d), a, b);
                assert!(
                    (got - want).abs() < 1e-12,
                    "wall {n:?} {c}, ray at {d} deg: {got} != {want}"
                );
                // the chord does not depend on which side is `a`
                assert!((chord_range_m(deg(d), b, a) - want).abs() < 1e-12);
            }
        }
        // two returns more than 180 deg apart: the chord lies behind the ray, the nearer range
        assert_eq!(chord_range_m(deg(100.0), (1.5, 0.0), (2.5, deg(200.0))), 1.5);
    }

    #[test]
    fn levelling_signs() {
        // Pitch > 0 is nose down: a forward beam points below the horizon.
        let l = Levelling {
            roll_rad: 0.0,
            pitch_rad: 0.2,
        };
        assert!(l.level([1.0, 0.0, 0.0])[2] < 0.0);
        // Roll > 0 is right side down (x forward, rotation about x): a left beam points up.
        let l = Levelling {
            roll_rad: 0.2,
            pitch_rad: 0.0,
        };
        assert!(l.level([0.0, 1.0, 0.0])[2] > 0.0);
        let v = Levelling {
            roll_rad: 0.3,
            pitch_rad: -0.4,
        }
        .level([0.3, -1.2, 0.7]);
        let norm = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        assert!((norm - (0.09f64 + 1.44 + 0.49).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn dropouts_are_filled_on_the_chord() {
        let inf = f64::INFINITY;
        // Beams every 45 deg from 0: a wall y = 1 seen at 45 and 135 deg, dark at 90 deg.
        let r = 2f64.sqrt();
        let scan = LaserScan {
            angle_min_rad: 0.0,
            angle_increment_rad: std::f64::consts::FRAC_PI_4,
            range_min_m: 0.1,
            range_max_m: 30.0,
            ranges: vec![inf; 4],
        };
        let mut b = [[NONE, NONE], [r, NONE], [NONE, inf], [r, NONE]];
        fill_dropouts(&scan, &mut b);
        assert!((b[2][1] - 1.0).abs() < 1e-12, "{}", b[2][1]);
        assert!(b[0][1].is_nan());
        let mut c = [[NONE, inf], [2.0, NONE], [NONE, NONE], [NONE, NONE]];
        fill_dropouts(&scan, &mut c);
        assert_eq!(c[0][1], 2.0, "one side only: its range");
    }

    #[test]
    fn beam_counts_and_the_beam_limit() {
        let level = Levelling {
            roll_rad: 0.0,
            pitch_rad: 0.0,
        };
        let scan = |n: usize| {
            let mut ranges = vec![2.0; n];
            ranges[n / 2] = f64::NAN;
            ranges[n / 4] = f64::INFINITY;
            LaserScan {
                angle_min_rad: -std::f64::consts::PI,
                angle_increment_rad: std::f64::consts::TAU / n as f64,
                range_min_m: 0.1,
                range_max_m: 30.0,
                ranges,
            }
        };
        let mut set = PlaneSet::new();
        let s = PerceptionSettings::default();
        let report = planes_from_scan(&scan(MAX_SCAN_BEAMS), &s, level, &mut set).unwrap();
        assert_eq!(report.returns, MAX_SCAN_BEAMS - 2, "{report:?}");
        assert_eq!(report.invalid, 1, "{report:?}");
        assert_eq!(report.no_returns + report.dropouts, 1, "{report:?}");
        assert_eq!(report.walls, set.len());
        // a round room needs more than planes_max_walls planes: the points left tighten them
        assert!(report.tightened > 0, "{report:?}");
        let err = planes_from_scan(&scan(MAX_SCAN_BEAMS + 1), &s, level, &mut set).unwrap_err();
        assert!(
            matches!(err, PlanesError::TooManyBeams { beams, max } if beams == MAX_SCAN_BEAMS + 1 && max == MAX_SCAN_BEAMS)
        );
    }

    /// A scan of `n` beams over the full turn from `centre_m` (the vehicle at the origin) to
    /// a circle of radius `radius_m`, with a deterministic ripple of `ripple_m`.
    fn round_room(n: usize, radius_m: f64, centre_m: [f64; 2], ripple_m: f64) -> LaserScan {
        let step = std::f64::consts::TAU / n as f64;
        let ranges = (0..n)
            .map(|i| {
                let a = -std::f64::consts::PI + i as f64 * step;
                let (u, c) = ([a.cos(), a.sin()], centre_m);
                // |t u - c| = R: t = u.c + sqrt((u.c)^2 - |c|^2 + R^2)
                let uc = u[0] * c[0] + u[1] * c[1];
                let t = uc + (uc * uc - (c[0] * c[0] + c[1] * c[1]) + radius_m * radius_m).sqrt();
                t + ripple_m * (7.3 * i as f64).sin()
            })
            .collect();
        LaserScan {
            angle_min_rad: -std::f64::consts::PI,
            angle_increment_rad: step,
            range_min_m: 0.1,
            range_max_m: 30.0,
            ranges,
        }
    }

    #[test]
    fn kept_directions_give_the_same_planes() {
        // one workspace over scans whose header changes (beam count, start, increment),
        // tilted, with dropouts and no-returns: the planes and report of the uncached call
        let s = PerceptionSettings::default();
        let mut directions = BeamDirections::new();
        let tilt = Levelling {
            roll_rad: 0.07,
            pitch_rad: -0.04,
        };
        for (k, n) in [360, 360, 720, 720, 360, 1081, 1081, 8].into_iter().enumerate() {
            let mut scan = round_room(n, 3.0, [0.4 * k as f64, -0.3], 0.05);
            if k == 3 {
                scan.angle_min_rad += 0.01; // the same count, another start
            }
            if k == 6 {
                scan.angle_increment_rad *= 0.5; // a half turn
            }
            for i in (0..n).step_by(17) {
                scan.ranges[i] = if i % 2 == 0 { f64::INFINITY } else { f64::NAN };
            }
            for l in [Levelling::LEVEL, tilt] {
                let (mut a, mut b) = (PlaneSet::new(), PlaneSet::new());
                let ra = planes_from_scan(&scan, &s, l, &mut a);
                let rb = planes_from_scan_cached(&scan, &s, l, &mut directions, &mut b);
                assert_eq!(ra, rb, "scan {k}");
                let bits = |p: &PlaneSet| -> Vec<u64> {
                    p.as_slice()
                        .iter()
                        .flat_map(|q| [q.normal[0], q.normal[1], q.normal[2], q.distance_m])
                        .map(f64::to_bits)
                        .collect()
                };
                assert_eq!(bits(&a), bits(&b), "scan {k}");
                assert!(k == 7 || !a.as_slice().is_empty(), "scan {k}: planes");
            }
        }
    }

    #[test]
    fn a_round_room_keeps_every_plane_out_beyond_the_sector_bound() {
        // The greedy polygon bunches its planes when all returns are about equally near; the
        // points left then pulled a plane to -0.50 m (r = 2 m, 360 beams, default settings):
        // the vehicle outside its own free polygon.
        for (n, radius_m, centre_m, ripple_m) in [
            (360, 2.0, [0.0, 0.0], 0.0),
            (360, 2.0, [0.0, 0.0], 0.01),
            (1024, 1.5, [0.4, -0.3], 0.02),
            (720, 3.0, [-1.2, 0.5], 0.0),
            (180, 2.5, [0.0, 1.0], 0.005),
        ] {
            let scan = round_room(n, radius_m, centre_m, ripple_m);
            let r_min = scan.ranges.iter().copied().fold(f64::INFINITY, f64::min);
            for k in 3..=MAX_WALL_PLANES {
                let s = PerceptionSettings {
                    planes_max_walls: k,
                    ..PerceptionSettings::default()
                };
                let mut set = PlaneSet::new();
                let report = planes_from_scan(&scan, &s, Levelling::LEVEL, &mut set).unwrap();
                let what = format!("{n} beams, r {radius_m}, centre {centre_m:?}, K {k}: {report:?}");
                assert!(report.walls <= k && report.walls == set.len(), "{what}");
                let bound_m = r_min * (std::f64::consts::PI / k as f64).cos() - s.planes_margin_m;
                for p in set.iter() {
                    assert!(
                        p.distance_m >= bound_m - 1e-9,
                        "{what}: plane {p:?} below {bound_m}"
                    );
                }
                for (i, &r) in scan.ranges.iter().enumerate() {
                    let a = scan.beam_angle_rad(i);
                    let q = [r * a.cos(), r * a.sin(), 0.0];
                    let behind = set.iter().any(|p| p.along_normal_m(q) >= p.distance_m - 1e-12);
                    assert!(behind, "{what}: return {i} in the free polygon");
                }
            }
        }
    }

    #[test]
    fn the_sector_polygon_is_taken_only_when_its_nearest_plane_is_farther() {
        // centred round room, the default K = 10: the greedy planes cannot cover the turn
        let scan = round_room(360, 2.0, [0.0, 0.0], 0.0);
        let mut set = PlaneSet::new();
        let s = PerceptionSettings::default();
        let report = planes_from_scan(&scan, &s, Levelling::LEVEL, &mut set).unwrap();
        assert!(report.sectors && report.tightened > 0, "{report:?}");
        assert_eq!(set.len(), s.planes_max_walls, "one plane per sector");
        // the regular polygon: every plane at r cos(a) - margin, `a` the sector's farthest
        // beam off its bisector: 17 or 18 deg (beams every degree, sectors 36 deg wide)
        let at_m = |deg: f64| 2.0 * deg.to_radians().cos() - s.planes_margin_m;
        for p in set.iter() {
            let d = p.distance_m;
            assert!(d >= at_m(18.0) - 1e-9 && d <= at_m(17.0) + 1e-9, "{p:?}");
        }
        // and their normals 36 deg apart round the turn
        let ps = set.as_slice();
        for (a, b) in ps.iter().zip(ps.iter().cycle().skip(1)) {
            let dot = a.normal[0] * b.normal[0] + a.normal[1] * b.normal[1];
            assert!((dot - 36f64.to_radians().cos()).abs() < 1e-12, "{a:?} {b:?}");
        }
        // a corridor's two walls: the greedy planes cover it, no sector polygon
        let corridor = LaserScan {
            ranges: (0..360)
                .map(|i| {
                    let a = -std::f64::consts::PI + i as f64 * std::f64::consts::TAU / 360.0;
                    (1.5 / a.sin().abs()).min(40.0)
                })
                .collect(),
            range_max_m: 30.0,
            ..round_room(360, 2.0, [0.0, 0.0], 0.0)
        };
        let report = planes_from_scan(&corridor, &s, Levelling::LEVEL, &mut set).unwrap();
        assert!(
            !report.sectors && report.tightened == 0 && report.walls == 2,
            "{report:?}"
        );
    }

    #[test]
    fn a_point_left_over_moves_the_plane_it_is_least_in_front_of() {
        // Two walls, K = 2: `y = 1.4` (normal +y) and one 150 deg round from it (normal at
        // -60 deg, 1.6 m out), and two rocks left over when the planes run out: one at
        // (2.0, 1.3), 0.05 m in front of the first plane and 1.68 m in front of the second
        // (the first moves in to 1.25 m), one 1.69 m out at -86 deg, 0.03 m in front of the
        // second plane and 3 m in front of the first (the second moves in to 1.47 m). That
        // polygon beats the sector polygon (whose sector of the second wall reaches round to
        // 0 deg: -0.05 m), so it is kept. The rocks are placed so that each wrong measure of
        // "least in front" (`d + n.p`, `d / n.p` on either side) picks the other plane for one
        // of them: for the first it would put the second plane at -0.18 m.
        let nb = [0.5, -(3f64.sqrt()) / 2.0];
        let step = std::f64::consts::TAU / 360.0;
        let mut ranges: Vec<f64> = (0..360)
            .map(|i| {
                let a = -std::f64::consts::PI + i as f64 * step;
                let (c, s) = (a.cos(), a.sin());
                let to_a = if s > 0.0 { 1.4 / s } else { f64::INFINITY };
                let along_b = nb[0] * c + nb[1] * s;
                let to_b = if along_b > 0.0 {
                    1.6 / along_b
                } else {
                    f64::INFINITY
                };
                let r = to_a.min(to_b);
                if r < 30.0 {
                    r
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        ranges[180 + 33] = 1.3 / 33f64.to_radians().sin();
        ranges[180 - 86] = 1.69;
        let rock = {
            let a = (-86f64).to_radians();
            [1.69 * a.cos(), 1.69 * a.sin()]
        };
        let scan = LaserScan {
            angle_min_rad: -std::f64::consts::PI,
            angle_increment_rad: step,
            range_min_m: 0.1,
            range_max_m: 30.0,
            ranges,
        };
        let s = PerceptionSettings {
            planes_max_walls: 2,
            spike_filter: false,
            ..PerceptionSettings::default()
        };
        let mut set = PlaneSet::new();
        let report = planes_from_scan(&scan, &s, Levelling::LEVEL, &mut set).unwrap();
        assert!(
            report.tightened == 2 && !report.sectors && report.walls == 2,
            "{report:?}"
        );
        let [a, b] = [set.as_slice()[0], set.as_slice()[1]];
        assert!(
            (a.normal[1] - 1.0).abs() < 1e-12 && (a.distance_m - 1.25).abs() < 1e-9,
            "{a:?}"
        );
        let want_b = nb[0] * rock[0] + nb[1] * rock[1] - s.planes_margin_m;
        assert!((want_b - 1.469).abs() < 1e-3, "{want_b}");
        assert!(
            (b.normal[0] - nb[0]).abs() < 1e-9 && (b.distance_m - want_b).abs() < 1e-9,
            "{b:?}"
        );
    }

    #[test]
    fn returns_whose_square_overflows_give_no_zero_normal() {
        // the `perception` fuzz target's crash: ranges of 5.9e170 under a range_max above them
        let huge = 5.853637718687906e170;
        let scan = LaserScan {
            angle_min_rad: -1.0,
            angle_increment_rad: 0.5,
            range_min_m: 0.1,
            range_max_m: 1e300,
            ranges: vec![huge; 4],
        };
        let mut set = PlaneSet::new();
        let level = Levelling {
            roll_rad: huge,
            pitch_rad: huge,
        };
        if planes_from_scan(&scan, &PerceptionSettings::default(), level, &mut set).is_ok() {
            for p in set.iter() {
                let n = p.normal;
                let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                assert!((norm - 1.0).abs() < 1e-9, "normal {n:?}");
                assert!(p.distance_m.is_finite());
            }
        }
    }
}
