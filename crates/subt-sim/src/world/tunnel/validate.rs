//! [`TunnelSpec::validate`]: every field in range, errors name it as `tunnel.<field>`
//! (segments and blockages by index), and a guard on the mesh size.

use subt_core::validate::{check_finite, check_non_negative, check_positive};

use super::layout::s_curve_arcs;
use super::spec::{JunctionExit, Segment, TunnelSpec};
use crate::error::SimError;

/// Most cross-section rings a tunnel may have: a guard against a mistyped length or spacing
/// (a million rings of 20 edges are already 40 M triangles).
const MAX_RINGS: f64 = 1e6;

/// Most vertices around a cross-section.
const MAX_PROFILE_POINTS: f64 = 1e4;

impl TunnelSpec {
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
                    "{} m is too rough for a {} x {} m cross-section (`cross_section.width_m` x `height_m`; must be < a quarter of the smaller side)",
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
                format!(
                    "{total_length_m:.0} m of tunnel (the `segments`) would need {rings:.0} rings (at most {MAX_RINGS})"
                ),
            ));
        }
        let perimeter_m = 2.0 * (cs.width_m + cs.height_m);
        if perimeter_m / self.profile_spacing_m > MAX_PROFILE_POINTS {
            return Err(SimError::bad(
                "tunnel.profile_spacing_m",
                format!(
                    "a {perimeter_m:.1} m cross-section (`cross_section.width_m`, `height_m`) would need more than {MAX_PROFILE_POINTS} points"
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
}
