//! Heading correction (paper Section 5; `docs/ocp.md` "Heading correction").
//!
//! Three plain steps, each a function:
//! 1. [`free_direction`]: the direction of free space in the front half of the scan,
//!    `psi_k = sum r_i xi_i / sum r_i` over the beams with `xi_i in [-90 deg, +90 deg]`
//!    (body frame, counter-clockwise positive: `psi_k > 0` = more room to the left);
//! 2. [`HeadingFilter`]: the complementary filter `h_pred = h_prev + w_z Ts`,
//!    `h = beta h_pred - (1 - beta) psi_k`, `h` = the body's heading relative to the free
//!    direction (hence the minus sign);
//! 3. [`yaw_rate_command`]: `yaw_rate_ref = -k_p h`, saturated (turns toward free space).
//!
//! How beams enter `psi_k` **\[choice\]**: a beam is classified by the perception rules
//! ([`beam_classes`], including the dropout guard); a return enters with its range, a
//! no-return with the sensor's `range_max_m` (it sees at least that far), invalid beams and
//! dropouts are skipped. With no usable beam `psi_k` is unknown and the filter only predicts.
//!
//! **Route hint** **\[extension, not in the paper\]** ([`free_direction_hinted`]): at a
//! junction the paper's law has no route choice (the side it takes is the one with more
//! range, i.e. the noise at a symmetric T). The mission may give a preferred direction `eta`
//! (body frame, counter-clockwise positive; what an operator gives: "take the left branch";
//! the navigator never sees a position). With `eta` clamped to `[-90 deg, +90 deg]` and the
//! window half-width `w = heading.hint_window_deg`, the same range-weighted mean is taken over
//! the beams of the window only:
//!
//! ```text
//! W      = { i : |wrap(xi_i - eta)| <= w }          (any beam of the scan, also behind)
//! xi'_i  = eta + wrap(xi_i - eta)                     (continuous across +-180 deg)
//! psi_k  = sum_{i in W} r_i xi'_i / sum_{i in W} r_i   if some i in W is free
//!        = the unhinted psi_k                          otherwise
//! ```
//!
//! A beam is free when it is a no-return or a return of at least `heading.hint_free_range_m`
//! (a window that only sees walls closer than that points into a wall: the paper's law is
//! used instead, so the hint never turns the vehicle into a wall). Inside the window the mean
//! is still weighted by range: the vehicle turns into the chosen branch and, within it, toward
//! the longer ranges (away from the opening's corners). `psi_k` lies in `[eta - w, eta + w]`,
//! at most `pi` in magnitude (`w <= 90 deg`), so the filter's angles never wrap. Without a
//! hint (`None`) the law is the paper's, bitwise.
//!
//! `h_pred` is wrapped to `[-pi, pi)` **\[choice\]** (`h` is an angle; this only differs from
//! the spec's sum after more than half a turn).
//!
//! No NaN ever comes out: a non-finite gyro rate, increment or `dt` holds the prediction
//! (`h_pred = h_prev`) and is reported; a non-finite `psi_k` is treated as unknown.
//!
//! ```
//! use subt_core::heading::{HeadingFilter, HeadingSettings};
//!
//! let mut filter = HeadingFilter::new(&HeadingSettings::default()).unwrap();
//! // Free space to the left (psi_k > 0): the command turns left (positive yaw rate).
//! let step = filter.update_with_rate(0.0, 0.05, Some(0.3));
//! assert!(step.yaw_rate_ref_rps > 0.0);
//! // A NaN gyro sample holds the prediction; nothing non-finite comes out.
//! let step = filter.update_with_rate(f64::NAN, 0.05, Some(0.3));
//! assert!(step.gyro_rejected && step.yaw_rate_ref_rps.is_finite());
//! ```

use std::f64::consts::FRAC_PI_2;

mod hint;

pub use hint::free_direction_hinted;

use serde::{Deserialize, Serialize};

use crate::perception::{beam_classes, wrap_angle_rad, BeamClass, LaserScan, PerceptionSettings, ScanError};
use crate::settings_doc::{key, Allowed, KeyDoc, OPEN_FRACTION, POSITIVE};
use crate::validate::{check_positive, ConfigError};

/// Half-width of the beams that make `psi_k` \[rad\]: from body `y-` to `y+` (spec, exact).
pub const FREE_DIRECTION_HALF_WIDTH_RAD: f64 = FRAC_PI_2;

/// Tolerance on the `+-90 deg` edges \[rad\] (a CARMEN beam at `-pi/2` is inside).
const EDGE_EPS_RAD: f64 = 1e-9;

/// Heading-correction settings (paper Section 5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeadingSettings {
    /// Complementary-filter weight `beta` of the gyro prediction, per update, in (0, 1).
    /// Paper: 0.95 (at `Ts = 0.05 s`, a time constant `Ts beta / (1 - beta)` of 0.95 s).
    pub beta: f64,
    /// Yaw-rate gain `k_p` [(rad/s)/rad]. Paper: 0.03 with angles in degrees, i.e.
    /// `0.03 * 180 / pi = 1.7189` (the spec's reading, from the plotted -0.71 rad/s peak).
    pub yaw_rate_gain_per_s: f64,
    /// Saturation of the command, `|yaw_rate_ref| <= yaw_rate_max_rps` \[rad/s\]. Default 1.0
    /// (above the paper's plotted 0.71 rad/s peak, so the paper's runs are unsaturated).
    pub yaw_rate_max_rps: f64,
    /// Half-width of the window of beams around a route hint that make `psi_k`
    /// ([`free_direction_hinted`]) \[deg\], in (0, 90]. Default 45 (a branch of a 4-way or a T
    /// seen from the junction's centre spans about 70-90 deg).
    pub hint_window_deg: f64,
    /// A beam in the hint's window is free when it is a no-return or a return of at least this
    /// \[m\]; a window with no free beam falls back to the unhinted law. Default 4 (beyond the
    /// 2.8 m half-width of the SubT tiles: a beam that long looks down a drift, not at a wall).
    pub hint_free_range_m: f64,
}

impl Default for HeadingSettings {
    fn default() -> Self {
        HeadingSettings {
            beta: 0.95,
            yaw_rate_gain_per_s: 0.03 * 180.0 / std::f64::consts::PI,
            yaw_rate_max_rps: 1.0,
            hint_window_deg: 45.0,
            hint_free_range_m: 4.0,
        }
    }
}

impl HeadingSettings {
    /// Key table of `[heading]` (see [`crate::settings_doc`]).
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("beta", "-", OPEN_FRACTION, "Complementary-filter weight `beta` of the gyro prediction per update (Section 5: 0.95)"),
        key("yaw_rate_gain_per_s", "(rad/s)/rad", POSITIVE, "Yaw-rate gain `k_p` (Section 5: 0.03 per degree)"),
        key("yaw_rate_max_rps", "rad/s", POSITIVE, "Saturation of the yaw-rate command"),
        key("hint_window_deg", "deg", Allowed::left_open(0.0, 90.0), "Half-width of the window of beams around a route hint that make `psi_k` (extension: route choice at junctions)"),
        key("hint_free_range_m", "m", POSITIVE, "A beam of the hint's window is free from this range (or a no-return); no free beam: the unhinted law"),
    ];

    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.beta.is_finite() && self.beta > 0.0 && self.beta < 1.0) {
            return Err(ConfigError::bad(
                "heading.beta",
                format!("must be in (0, 1), got {}", self.beta),
            ));
        }
        check_positive("heading.yaw_rate_gain_per_s", self.yaw_rate_gain_per_s)?;
        check_positive("heading.yaw_rate_max_rps", self.yaw_rate_max_rps)?;
        let w = self.hint_window_deg;
        if !(w.is_finite() && w > 0.0 && w <= 90.0) {
            return Err(ConfigError::bad(
                "heading.hint_window_deg",
                format!("must be in (0, 90], got {w}"),
            ));
        }
        check_positive("heading.hint_free_range_m", self.hint_free_range_m)?;
        Ok(())
    }
}

/// The direction of free space of one scan, `psi_k`, and the beams it rests on.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FreeDirection {
    /// `psi_k` \[rad\] in `[-pi/2, pi/2]`, body frame, counter-clockwise positive; `None` when
    /// no beam in `[-90 deg, +90 deg]` is usable.
    pub psi_rad: Option<f64>,
    /// Beams in the front half that entered the sum (returns and no-returns).
    pub beams_used: usize,
    /// Beams in the front half that were skipped (invalid and dropouts).
    pub beams_skipped: usize,
    /// True when a route hint chose the beams ([`free_direction_hinted`]); then `beams_used`
    /// and `beams_skipped` count the hint's window instead of the front half.
    pub hinted: bool,
}

/// `psi_k = sum r_i xi_i / sum r_i` over the beams of `scan` with `xi_i in [-90, +90] deg`
/// (paper Section 5). A no-return enters as `range_max_m`; invalid beams and dropouts are
/// skipped (rules of [`PerceptionSettings`]). Any span and `angle_min` (angles are
/// wrapped). No allocation.
///
/// # Errors
/// [`ScanError`] when the scan cannot be interpreted (see [`LaserScan::validate`]).
pub fn free_direction(scan: &LaserScan, perception: &PerceptionSettings) -> Result<FreeDirection, ScanError> {
    scan.validate()?;
    let mut out = FreeDirection::default();
    let (mut sum_r, mut sum_r_xi) = (0.0_f64, 0.0_f64);
    for (i, class) in beam_classes(scan, perception) {
        let xi = scan.beam_angle_rad(i);
        if xi.abs() > FREE_DIRECTION_HALF_WIDTH_RAD + EDGE_EPS_RAD {
            continue;
        }
        let xi = xi.clamp(-FREE_DIRECTION_HALF_WIDTH_RAD, FREE_DIRECTION_HALF_WIDTH_RAD);
        let r = match class {
            BeamClass::Return(r) => r,
            BeamClass::NoReturn => scan.range_max_m,
            BeamClass::Invalid | BeamClass::Dropout => {
                out.beams_skipped += 1;
                continue;
            }
        };
        out.beams_used += 1;
        sum_r += r;
        sum_r_xi += r * xi;
    }
    let psi = sum_r_xi / sum_r;
    out.psi_rad = (sum_r > 0.0 && psi.is_finite()).then_some(psi);
    Ok(out)
}

/// `yaw_rate_ref = -k_p h`, saturated at `yaw_rate_max_rps` \[rad/s\]; the flag says whether
/// it saturated. A non-finite `h` gives 0 (and no saturation).
pub fn yaw_rate_command(heading_rad: f64, settings: &HeadingSettings) -> (f64, bool) {
    let raw = -settings.yaw_rate_gain_per_s * heading_rad;
    if !raw.is_finite() {
        return (0.0, false);
    }
    let max = settings.yaw_rate_max_rps;
    (raw.clamp(-max, max), raw.abs() > max)
}

/// The outcome of one filter update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingStep {
    /// Prediction `h_pred = h_prev + yaw increment` \[rad\], wrapped to `[-pi, pi)`.
    pub predicted_rad: f64,
    /// Filtered heading relative to the free direction, `h` \[rad\].
    pub heading_rad: f64,
    /// The `psi_k` that corrected the prediction \[rad\]; `None` = prediction only.
    pub free_direction_rad: Option<f64>,
    /// The command `yaw_rate_ref` \[rad/s\], counter-clockwise positive (turns left).
    pub yaw_rate_ref_rps: f64,
    /// True when the command hit `yaw_rate_max_rps`.
    pub saturated: bool,
    /// True when the gyro rate, increment or `dt` was not finite (or `dt < 0`) and the
    /// prediction was held (`h_pred = h_prev`).
    pub gyro_rejected: bool,
}

/// The complementary filter of Section 5 with its state `h`. Starts at `h = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingFilter {
    settings: HeadingSettings,
    heading_rad: f64,
}

impl HeadingFilter {
    /// A filter at `h = 0`, after checking `settings`.
    pub fn new(settings: &HeadingSettings) -> Result<Self, ConfigError> {
        settings.validate()?;
        Ok(HeadingFilter {
            settings: settings.clone(),
            heading_rad: 0.0,
        })
    }

    /// The current `h` \[rad\].
    pub fn heading_rad(&self) -> f64 {
        self.heading_rad
    }

    /// The settings it runs with.
    pub fn settings(&self) -> &HeadingSettings {
        &self.settings
    }

    /// Back to `h = 0` (e.g. after a yaw reset of the estimator).
    pub fn reset(&mut self) {
        self.heading_rad = 0.0;
    }

    /// One update with the gyro's z rate `w_z` \[rad/s\] over `dt_s` \[s\]: the increment is
    /// `w_z dt`. See [`HeadingFilter::update_with_increment`].
    pub fn update_with_rate(&mut self, yaw_rate_rps: f64, dt_s: f64, psi_rad: Option<f64>) -> HeadingStep {
        let increment = if dt_s >= 0.0 {
            yaw_rate_rps * dt_s
        } else {
            f64::NAN
        };
        self.update_with_increment(increment, psi_rad)
    }

    /// One update with a yaw increment \[rad\] since the last update (counter-clockwise
    /// positive; e.g. the change of a logged pose's yaw when there is no gyro) and this
    /// scan's `psi_k` ([`free_direction`]; `None` = prediction only):
    /// `h_pred = h_prev + increment`, `h = beta h_pred - (1 - beta) psi_k`, then the command.
    /// A non-finite increment holds the prediction and sets `gyro_rejected`; a non-finite
    /// `psi_k` counts as `None`.
    pub fn update_with_increment(&mut self, yaw_increment_rad: f64, psi_rad: Option<f64>) -> HeadingStep {
        let gyro_rejected = !yaw_increment_rad.is_finite();
        let increment = if gyro_rejected { 0.0 } else { yaw_increment_rad };
        let predicted = wrap_angle_rad(self.heading_rad + increment);
        let psi = psi_rad.filter(|p| p.is_finite());
        let beta = self.settings.beta;
        let heading = match psi {
            Some(p) => beta * predicted - (1.0 - beta) * p,
            None => predicted,
        };
        // Guards the state against anything non-finite (cannot happen with finite inputs).
        self.heading_rad = if heading.is_finite() { heading } else { 0.0 };
        let (yaw_rate_ref_rps, saturated) = yaw_rate_command(self.heading_rad, &self.settings);
        HeadingStep {
            predicted_rad: predicted,
            heading_rad: self.heading_rad,
            free_direction_rad: psi,
            yaw_rate_ref_rps,
            saturated,
            gyro_rejected,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Settings;
    use std::f64::consts::PI;

    /// A 180-beam, 1 deg scan from -90 deg; `range(angle_deg)` gives each reading.
    fn scan(range: impl Fn(f64) -> f64) -> LaserScan {
        LaserScan {
            angle_min_rad: -PI / 2.0,
            angle_increment_rad: PI / 180.0,
            range_min_m: 0.1,
            range_max_m: 30.0,
            ranges: (0..=180).map(|i| range(-90.0 + i as f64)).collect(),
        }
    }

    /// Corridor of half-width 1.5 m: the walls seen at 1.5 / |sin|, capped at 30 m.
    fn corridor(angle_deg: f64) -> f64 {
        (1.5 / angle_deg.to_radians().sin().abs()).min(30.0)
    }

    fn filter() -> HeadingFilter {
        HeadingFilter::new(&HeadingSettings::default()).unwrap()
    }

    #[test]
    fn defaults_are_the_papers() {
        let s = HeadingSettings::default();
        s.validate().unwrap();
        assert_eq!(s.beta, 0.95);
        assert!((s.yaw_rate_gain_per_s - 1.7189).abs() < 1e-4);
    }

    #[test]
    fn bad_beta_is_named() {
        for beta in ["0.0", "1.0", "1.5", "-0.2", "nan"] {
            let err = Settings::from_toml_str(&format!("[heading]\nbeta = {beta}\n")).unwrap_err();
            assert!(err.to_string().contains("heading.beta"), "{err}");
        }
        let err = Settings::from_toml_str("[heading]\nyaw_rate_max_rps = 0.0\n").unwrap_err();
        assert!(err.to_string().contains("heading.yaw_rate_max_rps"), "{err}");
    }

    #[test]
    fn symmetric_corridor_gives_zero() {
        let fd = free_direction(&scan(corridor), &PerceptionSettings::default()).unwrap();
        assert!(fd.psi_rad.unwrap().abs() < 1e-12, "{fd:?}");
        assert_eq!(fd.beams_used, 181);
        let mut f = filter();
        for _ in 0..100 {
            let step = f.update_with_increment(0.0, fd.psi_rad);
            assert!(step.yaw_rate_ref_rps.abs() < 1e-12);
        }
    }

    #[test]
    fn open_space_to_the_left_turns_left() {
        // Wall 1 m to the right, nothing within range to the left.
        let sc = scan(|a| if a < 0.0 { corridor(a) / 1.5 } else { f64::INFINITY });
        let fd = free_direction(&sc, &PerceptionSettings::default()).unwrap();
        let psi = fd.psi_rad.unwrap();
        assert!(psi > 0.3, "psi = {psi}");
        let mut f = filter();
        let step = f.update_with_increment(0.0, Some(psi));
        assert!(step.heading_rad < 0.0);
        assert!(step.yaw_rate_ref_rps > 0.0, "{step:?}");
        // And the mirror image turns right.
        let mirrored = scan(|a| if a > 0.0 { corridor(a) / 1.5 } else { f64::INFINITY });
        let psi_m = free_direction(&mirrored, &PerceptionSettings::default())
            .unwrap()
            .psi_rad
            .unwrap();
        assert!((psi_m + psi).abs() < 0.02, "{psi_m} vs {psi}");
        assert!(filter().update_with_increment(0.0, Some(psi_m)).yaw_rate_ref_rps < 0.0);
    }

    #[test]
    fn positive_gyro_rate_raises_h_and_lowers_the_command() {
        let mut f = filter();
        let step = f.update_with_rate(0.2, 0.05, Some(0.0));
        assert!(step.heading_rad > 0.0);
        assert!((step.predicted_rad - 0.01).abs() < 1e-15);
        assert!((step.heading_rad - 0.95 * 0.01).abs() < 1e-15);
        assert!(step.yaw_rate_ref_rps < 0.0);
        assert!(!step.gyro_rejected);
    }

    #[test]
    fn filter_converges_to_minus_psi() {
        let mut f = filter();
        let mut step = f.update_with_increment(0.0, Some(0.1));
        for _ in 0..500 {
            step = f.update_with_increment(0.0, Some(0.1));
        }
        assert!((step.heading_rad + 0.1).abs() < 1e-9, "{step:?}");
        assert!((step.yaw_rate_ref_rps - 0.1 * f.settings().yaw_rate_gain_per_s).abs() < 1e-8);
    }

    #[test]
    fn command_saturates() {
        let s = HeadingSettings::default();
        assert_eq!(yaw_rate_command(-1.0, &s), (1.0, true));
        assert_eq!(yaw_rate_command(1.0, &s), (-1.0, true));
        let (cmd, sat) = yaw_rate_command(0.1, &s);
        assert!(!sat && (cmd + 0.17189).abs() < 1e-4);
        let mut f = filter();
        let step = f.update_with_increment(3.0, None);
        assert!(step.saturated && step.yaw_rate_ref_rps == -1.0, "{step:?}");
    }

    #[test]
    fn nan_in_gives_finite_out() {
        let mut f = filter();
        f.update_with_increment(0.1, None);
        let h = f.heading_rad();
        for step in [
            f.clone().update_with_rate(f64::NAN, 0.05, Some(0.0)),
            f.clone().update_with_rate(0.1, f64::NAN, Some(0.0)),
            f.clone().update_with_rate(0.1, -0.05, Some(0.0)),
            f.clone().update_with_rate(f64::INFINITY, 0.05, Some(0.0)),
            f.clone().update_with_increment(f64::NAN, Some(0.0)),
        ] {
            assert!(step.gyro_rejected);
            assert_eq!(step.predicted_rad, h, "prediction held");
            assert!(step.heading_rad.is_finite() && step.yaw_rate_ref_rps.is_finite());
        }
        let step = f.update_with_increment(0.0, Some(f64::NAN));
        assert_eq!(step.free_direction_rad, None);
        assert!(step.heading_rad.is_finite());
        let all_nan = scan(|_| f64::NAN);
        let fd = free_direction(&all_nan, &PerceptionSettings::default()).unwrap();
        assert_eq!(fd.psi_rad, None);
        assert_eq!(fd.beams_skipped, 181);
        assert_eq!(
            yaw_rate_command(f64::NAN, &HeadingSettings::default()),
            (0.0, false)
        );
    }

    #[test]
    fn any_span_and_angle_min() {
        // 720 beams over 360 deg, starting at 0 (angles up to 2 pi): only the front half counts.
        let full = LaserScan {
            angle_min_rad: 0.0,
            angle_increment_rad: PI / 360.0,
            range_min_m: 0.1,
            range_max_m: 30.0,
            ranges: (0..720)
                .map(|i| {
                    let a = wrap_angle_rad(i as f64 * PI / 360.0).to_degrees();
                    if a > 0.0 && a < 90.0 {
                        10.0
                    } else {
                        1.0
                    }
                })
                .collect(),
        };
        let fd = free_direction(&full, &PerceptionSettings::default()).unwrap();
        assert_eq!(fd.beams_used, 361);
        assert!(fd.psi_rad.unwrap() > 0.5);
    }

    #[test]
    fn malformed_scan_is_an_error() {
        let mut sc = scan(corridor);
        sc.angle_increment_rad = f64::NAN;
        assert!(free_direction(&sc, &PerceptionSettings::default()).is_err());
        sc.ranges.clear();
        assert!(free_direction(&sc, &PerceptionSettings::default()).is_err());
    }
}
