//! Random tunnels for campaigns: a seeded [`TunnelSpec`] of straights, bends, S-curves and
//! junctions whose heading stays within 90 deg of the start heading (so the tunnel never
//! folds back onto itself).

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_non_negative, check_positive, check_probability};

use super::tunnel::{CrossSection, CrossSectionShape, JunctionExit, Roughness, Segment, TunnelSpec};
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
            ..TunnelSpec::default()
        };
        spec.validate()?;
        Ok(spec)
    }
}
