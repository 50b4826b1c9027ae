//! Random tunnels for campaigns: a seeded [`TunnelSpec`] of straights, bends, S-curves and
//! junctions whose heading stays within 90 deg of the start heading (so the tunnel never
//! folds back onto itself).
//!
//! **Blockages** (off by default: `blockage_probability = 0` keeps every tunnel of a seed as
//! it was). With probability `blockage_probability` a tunnel gets one rock-fall on one of its
//! straight pieces (not the first or the last), drawn on a stream of its own (`"BLOK"`), so
//! the segments, width and roughness of a seed do not change with it. A partial blockage is a
//! slab across the tunnel leaving a full-height gap of `blockage_gap_range_m` (clipped to the
//! width) at a random lateral position within the walls; a fraction `full_blockage_fraction`
//! of them is full (no gap: the paper's blockage trial turns back at one). [`free_width_m`] is
//! the narrowest free width of a tunnel (walls less roughness, and every gap), which tells a
//! passable tunnel (`>= 2 d_s` plus a margin) from one no safe flight can pass.

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_non_negative, check_positive, check_probability};

use super::tunnel::{
    Blockage, CrossSection, CrossSectionShape, JunctionExit, Roughness, Segment, TunnelSpec,
};
use crate::error::SimError;
use crate::rng::SimRng;

/// Ranges the random tunnel is drawn from (`[random_tunnel]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RandomTunnelSettings {
    /// Length of the main centreline at least, m. Default 100.
    pub length_m: f64,
    /// Width range `[min, max]`, m. Default `[3.5, 6]`.
    pub width_range_m: [f64; 2],
    /// Height range `[min, max]`, m. Default `[3, 4]`.
    pub height_range_m: [f64; 2],
    /// Probability of an arched (rather than rectangular) cross-section. Default 0.5.
    pub arched_probability: f64,
    /// Wall roughness amplitude range `[min, max]`, m. Default `[0, 0.15]`.
    pub roughness_range_m: [f64; 2],
    /// Length range of straight pieces, m. Default `[5, 20]`.
    pub straight_range_m: [f64; 2],
    /// Probability that a piece is a bend. Default 0.3.
    pub arc_probability: f64,
    /// Probability that a piece is an S-curve. Default 0.25.
    pub s_curve_probability: f64,
    /// Probability that a piece is a junction. Default 0.1.
    pub junction_probability: f64,
    /// Largest turn of a bend, degrees. Default 60.
    pub max_turn_deg: f64,
    /// Smallest bend radius of the centreline, m (raised to clear the width). Default 6.
    pub min_radius_m: f64,
    /// Length of junction stubs, m. Default 4.
    pub stub_length_m: f64,
    /// Probability that the tunnel gets one blockage (module docs). Default 0.
    pub blockage_probability: f64,
    /// Of the blockages, the fraction that closes the tunnel fully. Default 0.
    pub full_blockage_fraction: f64,
    /// Gap width range of a partial blockage `[min, max]`, m (clipped to the width less
    /// 0.2 m). Default `[1.8, 4]`.
    pub blockage_gap_range_m: [f64; 2],
}

impl Default for RandomTunnelSettings {
    fn default() -> Self {
        RandomTunnelSettings {
            length_m: 100.0,
            width_range_m: [3.5, 6.0],
            height_range_m: [3.0, 4.0],
            arched_probability: 0.5,
            roughness_range_m: [0.0, 0.15],
            straight_range_m: [5.0, 20.0],
            arc_probability: 0.3,
            s_curve_probability: 0.25,
            junction_probability: 0.1,
            max_turn_deg: 60.0,
            min_radius_m: 6.0,
            stub_length_m: 4.0,
            blockage_probability: 0.0,
            full_blockage_fraction: 0.0,
            blockage_gap_range_m: [1.8, 4.0],
        }
    }
}

fn check_range(field: &str, r: [f64; 2], positive: bool) -> Result<(), SimError> {
    if positive {
        check_positive(field, r[0])?;
    } else {
        check_non_negative(field, r[0])?;
    }
    if !(r[1].is_finite() && r[1] >= r[0]) {
        return Err(SimError::bad(field, format!("needs min <= max, got {r:?}")));
    }
    Ok(())
}

impl RandomTunnelSettings {
    /// Checks every field; errors name it as `random_tunnel.<field>`.
    pub fn validate(&self) -> Result<(), SimError> {
        check_positive("random_tunnel.length_m", self.length_m)?;
        check_range("random_tunnel.width_range_m", self.width_range_m, true)?;
        check_range("random_tunnel.height_range_m", self.height_range_m, true)?;
        check_probability("random_tunnel.arched_probability", self.arched_probability)?;
        check_range("random_tunnel.roughness_range_m", self.roughness_range_m, false)?;
        if self.roughness_range_m[1] >= 0.25 * self.width_range_m[0].min(self.height_range_m[0]) {
            return Err(SimError::bad(
                "random_tunnel.roughness_range_m",
                "the largest roughness must be below a quarter of the smallest width and height",
            ));
        }
        check_range("random_tunnel.straight_range_m", self.straight_range_m, true)?;
        check_probability("random_tunnel.arc_probability", self.arc_probability)?;
        check_probability("random_tunnel.s_curve_probability", self.s_curve_probability)?;
        check_probability("random_tunnel.junction_probability", self.junction_probability)?;
        if self.arc_probability + self.s_curve_probability + self.junction_probability > 1.0 {
            return Err(SimError::bad(
                "random_tunnel.junction_probability",
                "arc, s-curve and junction probabilities add up to more than 1",
            ));
        }
        if !(self.max_turn_deg >= 15.0 && self.max_turn_deg <= 90.0) {
            return Err(SimError::bad(
                "random_tunnel.max_turn_deg",
                format!("must be in [15, 90], got {}", self.max_turn_deg),
            ));
        }
        check_positive("random_tunnel.min_radius_m", self.min_radius_m)?;
        check_positive("random_tunnel.stub_length_m", self.stub_length_m)?;
        check_probability("random_tunnel.blockage_probability", self.blockage_probability)?;
        check_probability(
            "random_tunnel.full_blockage_fraction",
            self.full_blockage_fraction,
        )?;
        check_range(
            "random_tunnel.blockage_gap_range_m",
            self.blockage_gap_range_m,
            true,
        )?;
        Ok(())
    }
}

fn draw(rng: &mut SimRng, r: [f64; 2]) -> f64 {
    r[0] + (r[1] - r[0]) * rng.uniform()
}

impl TunnelSpec {
    /// A random tunnel, the same for the same `seed` and settings. It starts and ends with a
    /// straight; its heading stays within +-90 deg of +x, so it never folds back.
    pub fn random(seed: u64, settings: &RandomTunnelSettings) -> Result<TunnelSpec, SimError> {
        settings.validate()?;
        let mut rng = SimRng::new(seed, 0x5455_4e4e); // "TUNN"
        let width = draw(&mut rng, settings.width_range_m);
        let height = draw(&mut rng, settings.height_range_m);
        let shape = if rng.chance(settings.arched_probability) {
            CrossSectionShape::Arched
        } else {
            CrossSectionShape::Rectangular
        };
        let amplitude = draw(&mut rng, settings.roughness_range_m);
        let min_radius = settings.min_radius_m.max(0.5 * width + amplitude + 1.0);
        let mut segments = Vec::new();
        let mut heading_deg: f64 = 0.0;
        let mut length = 0.0;
        let first = draw(&mut rng, settings.straight_range_m).max(8.0);
        segments.push(Segment::straight(first));
        length += first;
        while length < settings.length_m {
            let u = rng.uniform();
            let p_arc = settings.arc_probability;
            let p_s = p_arc + settings.s_curve_probability;
            let p_j = p_s + settings.junction_probability;
            if u < p_arc {
                let radius = draw(&mut rng, [min_radius, 3.0 * min_radius]);
                let magnitude = draw(&mut rng, [15.0, settings.max_turn_deg]);
                // Turn toward +x when far off it; otherwise either way, within +-90.
                let mut sign = if rng.uniform() < 0.5 { 1.0 } else { -1.0 };
                if (heading_deg + sign * magnitude).abs() > 90.0 {
                    sign = -sign;
                }
                let turn = sign * magnitude;
                heading_deg += turn;
                segments.push(Segment::arc(radius, turn));
                length += radius * turn.abs().to_radians();
            } else if u < p_s {
                let bend_length = draw(&mut rng, [15.0, 40.0]);
                // Largest offset whose arcs still clear the width: R = L / (2 sin(2 atan(D/L))).
                let mut offset = draw(&mut rng, [1.0, 0.25 * bend_length]);
                loop {
                    let angle = 2.0 * (offset / bend_length).atan();
                    if bend_length / (2.0 * angle.sin()) > min_radius || offset < 0.2 {
                        break;
                    }
                    offset *= 0.7;
                }
                let sign = if rng.uniform() < 0.5 { 1.0 } else { -1.0 };
                segments.push(Segment::s_curve(bend_length, sign * offset));
                length += bend_length;
            } else if u < p_j {
                let mut exits = vec![JunctionExit::Straight];
                if heading_deg + 90.0 <= 90.0 {
                    exits.push(JunctionExit::Left);
                }
                if heading_deg - 90.0 >= -90.0 {
                    exits.push(JunctionExit::Right);
                }
                let exit = exits[((rng.uniform() * exits.len() as f64) as usize).min(exits.len() - 1)];
                let stub = |rng: &mut SimRng, side: JunctionExit| {
                    (side != exit && rng.chance(0.7)).then_some(settings.stub_length_m)
                };
                let forward = stub(&mut rng, JunctionExit::Straight);
                let mut left = stub(&mut rng, JunctionExit::Left);
                let right = stub(&mut rng, JunctionExit::Right);
                if exit == JunctionExit::Straight && left.is_none() && right.is_none() {
                    // Straight on with no side opening is no junction: open the left.
                    left = Some(settings.stub_length_m);
                }
                heading_deg += match exit {
                    JunctionExit::Straight => 0.0,
                    JunctionExit::Left => 90.0,
                    JunctionExit::Right => -90.0,
                };
                segments.push(Segment::Junction {
                    exit,
                    forward_branch_m: forward,
                    left_branch_m: left,
                    right_branch_m: right,
                });
                length += width;
                // A straight after a junction keeps the next bend out of the chamber.
                let after = draw(&mut rng, settings.straight_range_m);
                segments.push(Segment::straight(after));
                length += after;
            } else {
                let l = draw(&mut rng, settings.straight_range_m);
                segments.push(Segment::straight(l));
                length += l;
            }
        }
        let last = draw(&mut rng, settings.straight_range_m);
        segments.push(Segment::straight(last));
        let blockages = random_blockages(seed, settings, &segments, width, amplitude);
        let spec = TunnelSpec {
            name: format!("random_{seed}"),
            cross_section: CrossSection {
                shape,
                width_m: width,
                height_m: height,
            },
            segments,
            roughness: Roughness {
                amplitude_m: amplitude,
                seed,
                ..Roughness::default()
            },
            blockages,
            ..TunnelSpec::default()
        };
        spec.validate()?;
        Ok(spec)
    }
}

/// Stream of the blockages ("BLOK"), apart from the tunnel's own.
const BLOCKAGE_STREAM: u64 = 0x424C_4F4B;

/// Distance from a straight piece's ends a blockage keeps, m.
const BLOCKAGE_END_MARGIN_M: f64 = 3.0;

/// Length of the main path through a segment, m (a junction chamber counts its width).
fn path_length_m(segment: &Segment, width_m: f64) -> f64 {
    match *segment {
        Segment::Straight { length_m } => length_m,
        Segment::Arc { radius_m, turn_deg } => radius_m * turn_deg.abs().to_radians(),
        Segment::SCurve { length_m, offset_m } => {
            let angle = 2.0 * (offset_m.abs() / length_m).atan();
            if angle < 1e-9 {
                length_m
            } else {
                2.0 * angle * length_m / (2.0 * angle.sin())
            }
        }
        Segment::Junction { .. } => width_m,
    }
}

/// At most one blockage (module docs), on a straight piece other than the first and last.
fn random_blockages(
    seed: u64,
    settings: &RandomTunnelSettings,
    segments: &[Segment],
    width_m: f64,
    amplitude_m: f64,
) -> Vec<Blockage> {
    let mut rng = SimRng::new(seed, BLOCKAGE_STREAM);
    if !rng.chance(settings.blockage_probability) {
        return Vec::new();
    }
    let mut along = 0.0;
    let mut spots: Vec<(f64, f64)> = Vec::new(); // (start, length) of eligible straights
    for (i, segment) in segments.iter().enumerate() {
        let len = path_length_m(segment, width_m);
        if let Segment::Straight { length_m } = *segment {
            if i > 0 && i + 1 < segments.len() && length_m >= 2.0 * BLOCKAGE_END_MARGIN_M + 2.0 {
                spots.push((along, length_m));
            }
        }
        along += len;
    }
    if spots.is_empty() {
        return Vec::new();
    }
    let (start, len) = spots[((rng.uniform() * spots.len() as f64) as usize).min(spots.len() - 1)];
    let at_m = start + BLOCKAGE_END_MARGIN_M + (len - 2.0 * BLOCKAGE_END_MARGIN_M) * rng.uniform();
    if rng.chance(settings.full_blockage_fraction) {
        return vec![Blockage::full(at_m)];
    }
    let gap = draw(&mut rng, settings.blockage_gap_range_m).min(width_m - 0.2);
    // The gap lies within the walls (their roughness included).
    let room = (0.5 * (width_m - gap) - amplitude_m).max(0.0);
    let lateral = (2.0 * rng.uniform() - 1.0) * room;
    vec![Blockage {
        at_m,
        gap_width_m: gap,
        // A full-height gap: only the width is narrowed.
        gap_height_m: 4.0 * settings.height_range_m[1],
        gap_lateral_m: lateral,
        gap_center_height_m: Some(0.0),
        ..Blockage::full(at_m)
    }]
}

/// Length of the tunnel's main path from its start to its end, m (bends and S-curves along
/// their arcs, a junction chamber by its width; stubs excluded).
pub fn main_path_length_m(spec: &TunnelSpec) -> f64 {
    spec.segments
        .iter()
        .map(|s| path_length_m(s, spec.cross_section.width_m))
        .sum()
}

/// The narrowest free width of a tunnel, m: the wall-to-wall width less twice the roughness
/// amplitude, and every blockage's gap (the part of it within the walls; 0 for a full one).
pub fn free_width_m(spec: &TunnelSpec) -> f64 {
    let a = spec.roughness.amplitude_m;
    let half = 0.5 * spec.cross_section.width_m - a;
    let mut free = 2.0 * half;
    for b in &spec.blockages {
        let gap = if b.gap_width_m <= 0.0 || b.gap_height_m <= 0.0 {
            0.0
        } else {
            let lo = (b.gap_lateral_m - 0.5 * b.gap_width_m).max(-half);
            let hi = (b.gap_lateral_m + 0.5 * b.gap_width_m).min(half);
            (hi - lo).max(0.0)
        };
        free = free.min(gap);
    }
    free.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_blockages_the_tunnels_are_unchanged_by_the_blockage_keys() {
        let plain = RandomTunnelSettings::default();
        let keys = RandomTunnelSettings {
            full_blockage_fraction: 0.5,
            blockage_gap_range_m: [2.0, 3.0],
            ..plain.clone()
        };
        for seed in 1..20 {
            assert_eq!(
                TunnelSpec::random(seed, &plain).unwrap(),
                TunnelSpec::random(seed, &keys).unwrap()
            );
        }
    }

    #[test]
    fn blockages_keep_the_tunnel_and_leave_a_gap_within_the_walls() {
        let plain = RandomTunnelSettings {
            width_range_m: [2.5, 6.0],
            ..RandomTunnelSettings::default()
        };
        let blocked = RandomTunnelSettings {
            blockage_probability: 1.0,
            full_blockage_fraction: 0.2,
            ..plain.clone()
        };
        let (mut partial, mut full) = (0, 0);
        for seed in 1..60 {
            let a = TunnelSpec::random(seed, &plain).unwrap();
            let b = TunnelSpec::random(seed, &blocked).unwrap();
            assert_eq!(a.segments, b.segments);
            assert_eq!(a.cross_section, b.cross_section);
            assert!(a.blockages.is_empty());
            for k in &b.blockages {
                if k.gap_width_m == 0.0 {
                    full += 1;
                    assert_eq!(free_width_m(&b), 0.0);
                } else {
                    partial += 1;
                    let w = free_width_m(&b);
                    assert!((w - k.gap_width_m).abs() < 1e-9 || w < k.gap_width_m, "{w} {k:?}");
                    assert!(w > 1.0, "seed {seed}: {w}");
                }
            }
            assert!(free_width_m(&b) <= free_width_m(&a));
        }
        assert!(partial > 20 && full > 2, "{partial} partial, {full} full");
    }
}
