//! The route hint of the heading correction: the free direction over a window of beams around
//! a preferred direction (the law and why: the parent module's docs, "Route hint").

use super::{free_direction, FreeDirection, HeadingSettings, FREE_DIRECTION_HALF_WIDTH_RAD};
use crate::perception::{beam_classes, wrap_angle_rad, BeamClass, LaserScan, PerceptionSettings, ScanError};

/// Tolerance on the window's edges \[rad\] (a beam exactly on an edge is inside).
const WINDOW_EPS_RAD: f64 = 1e-9;

/// `psi_k` with a route hint `hint_rad` (body frame, counter-clockwise positive): the
/// range-weighted mean of the beam angles within `heading.hint_window_deg` of the hint
/// (clamped to `[-90 deg, +90 deg]`), when one of them is free (a no-return, or a return of
/// at least `heading.hint_free_range_m`); otherwise, and with `None` or a non-finite hint,
/// exactly [`free_direction`]. No allocation.
///
/// # Errors
/// [`ScanError`] when the scan cannot be interpreted (see [`LaserScan::validate`]).
pub fn free_direction_hinted(
    scan: &LaserScan,
    perception: &PerceptionSettings,
    heading: &HeadingSettings,
    hint_rad: Option<f64>,
) -> Result<FreeDirection, ScanError> {
    let Some(eta) = hint_rad.filter(|h| h.is_finite()) else {
        return free_direction(scan, perception);
    };
    scan.validate()?;
    let eta = eta.clamp(-FREE_DIRECTION_HALF_WIDTH_RAD, FREE_DIRECTION_HALF_WIDTH_RAD);
    let window = heading.hint_window_deg.to_radians();
    let mut out = FreeDirection {
        hinted: true,
        ..FreeDirection::default()
    };
    let (mut sum_r, mut sum_r_xi, mut free) = (0.0_f64, 0.0_f64, false);
    for (i, class) in beam_classes(scan, perception) {
        let offset = wrap_angle_rad(scan.beam_angle_rad(i) - eta);
        if offset.abs() > window + WINDOW_EPS_RAD {
            continue;
        }
        let r = match class {
            BeamClass::Return(r) => r,
            BeamClass::NoReturn => scan.range_max_m,
            BeamClass::Invalid | BeamClass::Dropout => {
                out.beams_skipped += 1;
                continue;
            }
        };
        free |= matches!(class, BeamClass::NoReturn) || r >= heading.hint_free_range_m;
        out.beams_used += 1;
        sum_r += r;
        sum_r_xi += r * (eta + offset.clamp(-window, window));
    }
    let psi = sum_r_xi / sum_r;
    if !(free && sum_r > 0.0 && psi.is_finite()) {
        return free_direction(scan, perception);
    }
    out.psi_rad = Some(psi);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A 360-beam, 1 deg scan from -180 deg; `range(angle_deg)` gives each reading.
    fn scan(range: impl Fn(f64) -> f64) -> LaserScan {
        LaserScan {
            angle_min_rad: -PI,
            angle_increment_rad: PI / 180.0,
            range_min_m: 0.1,
            range_max_m: 15.0,
            ranges: (0..360).map(|i| range(-180.0 + i as f64)).collect(),
        }
    }

    /// Range from the origin to the walls of a symmetric T met from its stem: stem of
    /// half-width 2.5 m along -x, cross drift of half-width 2.5 m along y centred at x = 4;
    /// the vehicle in the stem at the origin. Capped at 15 m (no return beyond).
    fn t_junction(angle_deg: f64) -> f64 {
        let (s, c) = angle_deg.to_radians().sin_cos();
        let hw = 2.5;
        let cross_x = 4.0;
        // the ray leaves the stem at x = cross_x - hw unless it hits a stem wall first
        let t_stem_wall = if s.abs() > 1e-12 {
            hw / s.abs()
        } else {
            f64::INFINITY
        };
        let t_stem_end = if c > 1e-12 {
            (cross_x - hw) / c
        } else {
            f64::INFINITY
        };
        let t = if t_stem_wall <= t_stem_end {
            t_stem_wall
        } else {
            // inside the cross drift: the far wall at x = cross_x + hw (its ends are open)
            (cross_x + hw) / c
        };
        if t >= 15.0 {
            f64::INFINITY
        } else {
            t
        }
    }

    fn hinted(sc: &LaserScan, hint: Option<f64>) -> FreeDirection {
        free_direction_hinted(
            sc,
            &PerceptionSettings::default(),
            &HeadingSettings::default(),
            hint,
        )
        .unwrap()
    }

    #[test]
    fn symmetric_t_unhinted_is_straight_hinted_turns_to_the_hint() {
        let sc = scan(t_junction);
        let plain = free_direction(&sc, &PerceptionSettings::default()).unwrap();
        assert!(plain.psi_rad.unwrap().abs() < 1e-9, "{plain:?}");
        let left = hinted(&sc, Some(60f64.to_radians()));
        let psi = left.psi_rad.unwrap();
        assert!(left.hinted && psi > 0.5, "left: {left:?}");
        assert!(psi <= (60f64 + 45.0).to_radians() + 1e-9);
        let right = hinted(&sc, Some(-60f64.to_radians())).psi_rad.unwrap();
        assert!((right + psi).abs() < 1e-9, "mirror image: {right} vs {psi}");
    }

    #[test]
    fn within_the_window_it_still_leans_to_the_longer_ranges() {
        // left branch seen at 70-110 deg (its far wall at 12 m), a wall at 2 m everywhere else
        // (no-returns there would be dropouts: the 1.4 m gap is below `dropout_max_gap_m`)
        let sc = scan(|a| if (70.0..=110.0).contains(&a) { 12.0 } else { 2.0 });
        let psi = hinted(&sc, Some(45f64.to_radians())).psi_rad.unwrap();
        // window 0-90 deg: the free beams 70-90 weigh 6 times a wall beam (64 deg)
        assert!(psi > 60f64.to_radians(), "psi = {}", psi.to_degrees());
    }

    #[test]
    fn no_free_beam_in_the_window_falls_back_to_the_papers_law() {
        // walls at 2 m on the left half, open to the right
        let sc = scan(|a| if a > 0.0 { 2.0 } else { f64::INFINITY });
        let plain = free_direction(&sc, &PerceptionSettings::default()).unwrap();
        let fd = hinted(&sc, Some(80f64.to_radians()));
        assert!(!fd.hinted);
        assert_eq!(fd, plain);
        assert!(fd.psi_rad.unwrap() < 0.0, "turns away from the wall: {fd:?}");
        // every beam of the window invalid: the same
        let sc = scan(|a| if a > 0.0 { f64::NAN } else { 10.0 });
        assert_eq!(
            hinted(&sc, Some(80f64.to_radians())),
            free_direction(&sc, &PerceptionSettings::default()).unwrap()
        );
    }

    #[test]
    fn none_and_non_finite_hints_are_the_papers_law_bitwise() {
        for sc in [scan(t_junction), scan(|a| 1.0 + (a / 7.0).sin().abs() * 9.0)] {
            let plain = free_direction(&sc, &PerceptionSettings::default()).unwrap();
            for hint in [None, Some(f64::NAN), Some(f64::INFINITY)] {
                let fd = hinted(&sc, hint);
                assert_eq!(fd.psi_rad.map(f64::to_bits), plain.psi_rad.map(f64::to_bits));
                assert_eq!(fd, plain);
            }
        }
    }

    /// The window holds the beams within `hint_window_deg` of the hint, both edges included
    /// (`WINDOW_EPS_RAD` covers the beam angles' rounding): with a 1 deg scan, the default
    /// 45 deg window and the hint on a beam, 91 beams; the invalid ones among them are
    /// counted as skipped, the rest as used.
    #[test]
    fn the_window_counts_its_beams_edges_included() {
        let heading = HeadingSettings::default();
        assert_eq!(heading.hint_window_deg, 45.0);
        let mut sc = scan(|_| 6.0);
        for deg in [-3.0, 0.0, 17.0] {
            sc.ranges[(180.0 + 10.0 + deg) as usize] = f64::NAN;
        }
        let fd = free_direction_hinted(
            &sc,
            &PerceptionSettings::default(),
            &heading,
            Some(10f64.to_radians()),
        )
        .unwrap();
        assert!(fd.hinted);
        assert_eq!((fd.beams_used, fd.beams_skipped), (88, 3));
        // all at one range: the mean of the used beams' angles, 10 deg - (-3 + 0 + 17) / 88
        let want = (10.0 - 14.0 / 88.0f64).to_radians();
        assert!((fd.psi_rad.unwrap() - want).abs() < 1e-9, "{:?}", fd.psi_rad);
    }

    #[test]
    fn a_hint_behind_is_clamped_and_the_window_wraps() {
        // open only behind-left (130-180 deg and -180..-170 deg)
        let sc = scan(|a| {
            if a >= 130.0 || a <= -170.0 {
                f64::INFINITY
            } else {
                2.0
            }
        });
        let settings = HeadingSettings {
            hint_window_deg: 90.0,
            ..HeadingSettings::default()
        };
        let fd = free_direction_hinted(&sc, &PerceptionSettings::default(), &settings, Some(3.0)).unwrap();
        let psi = fd.psi_rad.unwrap();
        // hint clamped to +90 deg, window 0-180 deg: turns hard left, never past pi
        assert!(
            fd.hinted && psi > 100f64.to_radians() && psi <= PI,
            "{}",
            psi.to_degrees()
        );
    }
}
