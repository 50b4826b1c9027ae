//! Perception settings: sector geometry and the meaning of special readings.

use serde::{Deserialize, Serialize};

use super::planes::{K_MAX, RESERVED_VERTICAL_SLOTS};
use crate::settings_doc::{key, Allowed, KeyDoc, NON_NEGATIVE, POSITIVE};
use crate::validate::{check_non_negative, check_positive, ConfigError};

/// What perception gives the OCP: the paper's five axis distances, or constraint planes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PerceptionMode {
    /// The paper's five obstacle distances `[x+, x-, y+, y-, z+]` (Section 4;
    /// `obstacle_distances`).
    PaperAxes,
    /// Up to `K_MAX` half-planes around the vehicle (`planes_from_scan`, `roof_from_range`,
    /// `floor_from_range`, `cloud_to_scan`).
    Planes,
}

/// Largest number of wall planes a scan may give: the slots of `K_MAX` not kept for the
/// roof and the floor.
pub const MAX_WALL_PLANES: usize = K_MAX - RESERVED_VERTICAL_SLOTS;

/// What a special reading (NaN, inf, 0, out of the sensor's limits) stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReadingMeaning {
    /// Unusable: the beam is skipped, it says nothing about the sector.
    Invalid,
    /// No return within range: free space along the beam up to the sensor's `range_max_m`
    /// (subject to the dropout guard, see [`PerceptionSettings::dropout_guard_deg`]).
    NoReturn,
    /// Something closer than the sensor measures: a return at its `range_min_m` (REP-117's
    /// reading of `-inf`). Allowed only for `negative_infinity_reading` and
    /// `below_range_min_reading`.
    ReturnAtRangeMin,
}

impl ReadingMeaning {
    /// The name as written in settings.
    pub fn as_str(&self) -> &'static str {
        match self {
            ReadingMeaning::Invalid => "invalid",
            ReadingMeaning::NoReturn => "no-return",
            ReadingMeaning::ReturnAtRangeMin => "return-at-range-min",
        }
    }
}

/// How a beam's range becomes a distance to the plane of its sector's axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SectorProjection {
    /// `r cos(delta)`, `delta` = the beam's angle from the axis: the exact distance to a wall
    /// perpendicular to the axis, whichever beam hits it (the OCP's obstacle plane).
    Projected,
    /// The raw range `r` (overestimates the plane distance by `1 / cos(delta)`, up to 6 %
    /// at 20 deg).
    Raw,
}

/// Scan -> obstacle distances (paper Section 4): which beams make each axis's sector, how a
/// beam's range becomes a distance, and what special readings mean.
///
/// The rules, in the order they are applied to a reading `r` of a sensor with limits
/// `[range_min_m, range_max_m)` (REP-117 conventions as defaults):
/// 1. `NaN` -> [`nan_reading`](Self::nan_reading) (default invalid);
/// 2. `+inf` -> [`positive_infinity_reading`](Self::positive_infinity_reading) (default no return);
/// 3. `-inf` -> [`negative_infinity_reading`](Self::negative_infinity_reading) (default invalid);
/// 4. finite `r < 0` -> always invalid;
/// 5. `r == 0` -> [`zero_reading`](Self::zero_reading) (default invalid; some sensors write 0 for
///    no return, set `no-return` for them);
/// 6. `0 < r < range_min_m` -> [`below_range_min_reading`](Self::below_range_min_reading)
///    (default invalid);
/// 7. `r >= range_max_m` -> [`at_or_above_range_max_reading`](Self::at_or_above_range_max_reading)
///    (default no return; this is how CARMEN's sentinels such as 81.83 m arrive);
/// 8. otherwise a return at `r`.
///
/// Then the **dropout guard** (a dark or wet patch of a wall that its neighbours see). Call
/// a return *near* when it is shorter than `dropout_guard_range_fraction * range_max_m`. A
/// no-return beam is a dropout, skipped like an invalid beam, when
/// * (a) a near return lies within `dropout_guard_deg` of it (counted in whole beams,
///   `k = floor(dropout_guard_deg / |increment|)`), or
/// * (b) it lies in a run of beams without return (no-returns and invalid beams) bounded on
///   both sides by near returns whose hit points are at most `dropout_max_gap_m` apart
///   (and less than 180 deg): a gap too narrow to fly through is not free space.
///
/// Neighbours wrap round for a full-turn scan. So a no-return never reads as a wall at 0 m,
/// and never as free space right next to, or between, beams that see a wall.
///
/// A sector's distance is that of the nearest return inside the **strip** that the vehicle
/// sweeps along the sector's axis (`|r sin(delta)| <= swept_half_width_m`), projected
/// (`r cos(delta)`) or raw. Returns outside the strip (a side wall seen by the `x+` sector)
/// are not obstacles on that axis. With no return in the strip, the distance is how far the
/// usable beams show the strip free: the farthest point where a beam leaves the strip, or
/// `range_max_m` along a no-return. `None` when the sector has no usable beam.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionSettings {
    /// Half-width of each horizontal axis's sector \[deg\], in (0, 45]: the sector of `x+` is
    /// the beams within this angle of body `+x`, and so on for `x-`, `y+`, `y-`. Default 20
    /// (40 deg sectors: tens of beams of a common 0.25 to 1 deg lidar, and at 20 deg off
    /// the axis a beam leaves a 0.5 m strip 1.4 m out, so obstacles nearer than that
    /// beside the path are still seen; beams between sectors are not used).
    pub sector_half_width_deg: f64,
    /// Half-width of the strip swept by the vehicle moving along an axis \[m\], > 0 (`inf`
    /// = no strip: the nearest return of the sector). Default 0.5 (half a small MAV's width
    /// plus margin): a corridor's side walls 1 m away do not shorten `x+`, a wall 0.4 m to
    /// the side does.
    pub swept_half_width_m: f64,
    /// Projected (`r cos(delta)`) or raw ranges. Default `projected`.
    pub projection: SectorProjection,
    /// Meaning of a `NaN` reading. Default `invalid` (REP-117: erroneous measurement).
    pub nan_reading: ReadingMeaning,
    /// Meaning of `+inf`. Default `no-return` (REP-117: no object within range).
    pub positive_infinity_reading: ReadingMeaning,
    /// Meaning of `-inf`. Default `invalid` (REP-117 reads it as "too close to measure";
    /// `return-at-range-min` takes it so).
    pub negative_infinity_reading: ReadingMeaning,
    /// Meaning of a reading of exactly 0. Default `invalid`.
    pub zero_reading: ReadingMeaning,
    /// Meaning of `0 < r < range_min_m`. Default `invalid`.
    pub below_range_min_reading: ReadingMeaning,
    /// Meaning of `r >= range_max_m` (finite). Default `no-return`.
    pub at_or_above_range_max_reading: ReadingMeaning,
    /// Half-width of rule (a) of the dropout guard \[deg\], in [0, 45]; 0 turns rule (a)
    /// off. Default 2 (two beams of a 1 deg scanner, four of a 0.5 deg one).
    pub dropout_guard_deg: f64,
    /// A return guards its neighbours (is *near*) when it is shorter than this fraction of
    /// the sensor's `range_max_m`, in (0, 1]. Default 0.5.
    pub dropout_guard_range_fraction: f64,
    /// Widest gap between two near returns whose no-return beams are all dropouts \[m\], >= 0
    /// (0 turns rule (b) off). Default 1.5 (three times `swept_half_width_m`: narrower than
    /// the vehicle plus a margin on each side, so not an opening to fly through). It must
    /// exceed `2 swept_half_width_m` to catch a dropout that blanks the whole strip ahead;
    /// a 10 deg wet patch on a wall 1.2 m away is 0.21 m wide.
    pub dropout_max_gap_m: f64,
    /// Paper axes or planes. Default `planes` (since issue 9: the five axes miss corners,
    /// junction openings and whatever lies outside the scan plane); `paper-axes` is the
    /// paper's exact form, kept by its three trials.
    pub mode: PerceptionMode,
    /// Most wall planes from one scan, in `1..=K_MAX - 2` (two slots stay for the roof and
    /// the floor). Default 10. When the scan needs more, the last planes are moved in until
    /// every return is behind one (conservative, see `planes_from_scan`).
    pub planes_max_walls: usize,
    /// Each wall plane sits this much nearer the vehicle than the return it goes through
    /// \[m\], >= 0: returns of the same wall up to this much nearer (range noise, beam
    /// spacing) are covered by one plane instead of making extra ones. Default 0.05 (two to
    /// three sigma of a common lidar's range noise).
    pub planes_margin_m: f64,
    /// A scan must have at least this fraction of usable beams (returns and no-returns) to
    /// give planes, in (0, 1]. Default 0.25.
    pub planes_min_valid_fraction: f64,
    /// The floor plane's own safety distance `d_s_floor` \[m\], > 0 (the walls and the roof
    /// keep `d_s`). Default 0.5.
    pub floor_safety_distance_m: f64,
    /// Azimuth bins of the scan made from a point cloud (`cloud_to_scan`), in 8..=4096.
    /// Default 360 (1 deg).
    pub cloud_bins: usize,
    /// Bottom of the vertical band the vehicle sweeps, relative to the vehicle, levelled
    /// \[m\], in [-10, 0): cloud points in the band are walls, points below it inside the
    /// footprint are floor. Default -0.3 (`pointcloud_to_laserscan`'s `min_height`).
    pub cloud_band_min_z_m: f64,
    /// Top of the vertical band \[m\], in (0, 10]: points above it inside the footprint are
    /// roof. Default 0.3 (`max_height`).
    pub cloud_band_max_z_m: f64,
    /// Horizontal radius of the body footprint for the roof and floor points \[m\], > 0.
    /// Default 0.5.
    pub cloud_footprint_radius_m: f64,
    /// Cloud points nearer the sensor than this are the vehicle itself (or the sensor's
    /// "no return" zeros) and are ignored \[m\], >= 0. Default 0.2.
    pub cloud_range_min_m: f64,
    /// Range-spike rejection (`perception/spikes.rs`): a beam (or a range finder's reading)
    /// that jumps from its neighbours (from the previous reading) and is not confirmed by
    /// the previous scan is no reading. Default true (see `crates/subt-sim/README.md`
    /// "Faults" for the numbers behind it).
    pub spike_filter: bool,
    /// A spike differs from both neighbours (a reading from the last one taken) by more
    /// than this \[m\], > 0. Default 0.5.
    pub spike_min_jump_m: f64,
    /// A reading of the previous scan (beams `i-1..=i+1`) within this \[m\] of a beam
    /// confirms it (a real thin obstacle), >= 0. Default 0.3 (1.2 m/s over a 0.1 s scan
    /// period plus noise).
    pub spike_confirm_tolerance_m: f64,
}

impl Default for PerceptionSettings {
    fn default() -> Self {
        PerceptionSettings {
            sector_half_width_deg: 20.0,
            swept_half_width_m: 0.5,
            projection: SectorProjection::Projected,
            nan_reading: ReadingMeaning::Invalid,
            positive_infinity_reading: ReadingMeaning::NoReturn,
            negative_infinity_reading: ReadingMeaning::Invalid,
            zero_reading: ReadingMeaning::Invalid,
            below_range_min_reading: ReadingMeaning::Invalid,
            at_or_above_range_max_reading: ReadingMeaning::NoReturn,
            dropout_guard_deg: 2.0,
            dropout_guard_range_fraction: 0.5,
            dropout_max_gap_m: 1.5,
            mode: PerceptionMode::Planes,
            planes_max_walls: MAX_WALL_PLANES,
            planes_margin_m: 0.05,
            planes_min_valid_fraction: 0.25,
            floor_safety_distance_m: 0.5,
            cloud_bins: 360,
            cloud_band_min_z_m: -0.3,
            cloud_band_max_z_m: 0.3,
            cloud_footprint_radius_m: 0.5,
            cloud_range_min_m: 0.2,
            spike_filter: true,
            spike_min_jump_m: 0.5,
            spike_confirm_tolerance_m: 0.3,
        }
    }
}

fn check_meaning(field: &str, value: ReadingMeaning, allowed: &[ReadingMeaning]) -> Result<(), ConfigError> {
    if allowed.contains(&value) {
        Ok(())
    } else {
        let names: Vec<&str> = allowed.iter().map(|m| m.as_str()).collect();
        Err(ConfigError::bad(
            field,
            format!(
                "`{}` is not allowed here (expected {})",
                value.as_str(),
                names.join(" or ")
            ),
        ))
    }
}

const MEANING_FREE_OR_INVALID: Allowed = Allowed::OneOf(&["invalid", "no-return"]);
const MEANING_CLOSE_OR_INVALID: Allowed = Allowed::OneOf(&["invalid", "return-at-range-min"]);

impl PerceptionSettings {
    /// Key table of `[perception]` (see [`crate::settings_doc`]).
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("sector_half_width_deg", "deg", Allowed::left_open(0.0, 45.0), "Half-width of each horizontal axis's sector of beams (Section 4)"),
        key("swept_half_width_m", "m", Allowed::Interval { lo: 0.0, hi: f64::INFINITY, lo_open: true, hi_open: false }, "Half-width of the strip the vehicle sweeps along an axis; `inf` = no strip"),
        key("projection", "-", Allowed::OneOf(&["projected", "raw"]), "A beam's distance to the axis plane: `r cos(delta)` (projected) or `r` (raw)"),
        key("nan_reading", "-", MEANING_FREE_OR_INVALID, "Meaning of a NaN reading (REP-117: erroneous)"),
        key("positive_infinity_reading", "-", MEANING_FREE_OR_INVALID, "Meaning of `+inf` (REP-117: no object within range)"),
        key("negative_infinity_reading", "-", MEANING_CLOSE_OR_INVALID, "Meaning of `-inf` (REP-117: too close to measure)"),
        key("zero_reading", "-", MEANING_FREE_OR_INVALID, "Meaning of a reading of exactly 0"),
        key("below_range_min_reading", "-", MEANING_CLOSE_OR_INVALID, "Meaning of `0 < r < range_min`"),
        key("at_or_above_range_max_reading", "-", MEANING_FREE_OR_INVALID, "Meaning of a finite `r >= range_max` (CARMEN's sentinels)"),
        key("dropout_guard_deg", "deg", Allowed::closed(0.0, 45.0), "Dropout guard rule (a): a no-return within this angle of a near return is a dropout; 0 = off"),
        key("dropout_guard_range_fraction", "-", Allowed::left_open(0.0, 1.0), "A return is near (guards its neighbours) below this fraction of `range_max`"),
        key("dropout_max_gap_m", "m", NON_NEGATIVE, "Dropout guard rule (b): widest gap between near returns whose no-returns are dropouts; 0 = off"),
        key("mode", "-", Allowed::OneOf(&["paper-axes", "planes"]), "What the OCP gets: the paper's five axis distances, or up to `K_MAX` = 12 constraint planes"),
        key("planes_max_walls", "-", Allowed::Integer { min: 1, max: MAX_WALL_PLANES as u64 }, "Most wall planes from one scan (two of the `K_MAX` slots stay for roof and floor)"),
        key("planes_margin_m", "m", NON_NEGATIVE, "A wall plane sits this much nearer than its return (covers range noise along one wall)"),
        key("planes_min_valid_fraction", "-", Allowed::left_open(0.0, 1.0), "Fewer usable beams than this fraction of the scan: no planes, an error"),
        key("floor_safety_distance_m", "m", POSITIVE, "The floor plane's own safety distance `d_s_floor`"),
        key("cloud_bins", "-", Allowed::Integer { min: 8, max: 4096 }, "Azimuth bins of the scan made from a point cloud"),
        key("cloud_band_min_z_m", "m", Allowed::Interval { lo: -10.0, hi: 0.0, lo_open: false, hi_open: true }, "Bottom of the vertical band swept by the vehicle (levelled, relative to it): cloud points below are floor"),
        key("cloud_band_max_z_m", "m", Allowed::left_open(0.0, 10.0), "Top of the vertical band: cloud points above are roof"),
        key("cloud_footprint_radius_m", "m", POSITIVE, "Horizontal radius of the footprint for the roof and floor points"),
        key("cloud_range_min_m", "m", NON_NEGATIVE, "Cloud points nearer than this are the vehicle itself or no-return zeros: ignored"),
        key("spike_filter", "-", Allowed::Bool, "Range-spike rejection: an isolated beam (range reading) not confirmed by the previous scan (reading) is no reading"),
        key("spike_min_jump_m", "m", POSITIVE, "A spike differs from both neighbours (from the last reading taken) by more than this"),
        key("spike_confirm_tolerance_m", "m", NON_NEGATIVE, "A previous-scan reading this close to a beam confirms it (a real thin obstacle)"),
    ];

    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use ReadingMeaning::{Invalid, NoReturn, ReturnAtRangeMin};
        let w = self.sector_half_width_deg;
        if !(w.is_finite() && w > 0.0 && w <= 45.0) {
            return Err(ConfigError::bad(
                "perception.sector_half_width_deg",
                format!("must be in (0, 45] so that sectors do not overlap, got {w}"),
            ));
        }
        let strip = self.swept_half_width_m;
        if strip.is_nan() || strip <= 0.0 {
            return Err(ConfigError::bad(
                "perception.swept_half_width_m",
                format!("must be > 0 (inf for no strip), got {strip}"),
            ));
        }
        check_meaning("perception.nan_reading", self.nan_reading, &[Invalid, NoReturn])?;
        check_meaning(
            "perception.positive_infinity_reading",
            self.positive_infinity_reading,
            &[NoReturn, Invalid],
        )?;
        check_meaning(
            "perception.negative_infinity_reading",
            self.negative_infinity_reading,
            &[Invalid, ReturnAtRangeMin],
        )?;
        check_meaning("perception.zero_reading", self.zero_reading, &[Invalid, NoReturn])?;
        check_meaning(
            "perception.below_range_min_reading",
            self.below_range_min_reading,
            &[Invalid, ReturnAtRangeMin],
        )?;
        check_meaning(
            "perception.at_or_above_range_max_reading",
            self.at_or_above_range_max_reading,
            &[NoReturn, Invalid],
        )?;
        let g = self.dropout_guard_deg;
        if !(g.is_finite() && (0.0..=45.0).contains(&g)) {
            return Err(ConfigError::bad(
                "perception.dropout_guard_deg",
                format!("must be in [0, 45], got {g}"),
            ));
        }
        let f = self.dropout_guard_range_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(ConfigError::bad(
                "perception.dropout_guard_range_fraction",
                format!("must be in (0, 1], got {f}"),
            ));
        }
        let gap = self.dropout_max_gap_m;
        if !(gap.is_finite() && gap >= 0.0) {
            return Err(ConfigError::bad(
                "perception.dropout_max_gap_m",
                format!("must be finite and >= 0, got {gap}"),
            ));
        }
        check_positive("perception.spike_min_jump_m", self.spike_min_jump_m)?;
        check_non_negative(
            "perception.spike_confirm_tolerance_m",
            self.spike_confirm_tolerance_m,
        )?;
        self.validate_planes()
    }

    /// Checks the keys of the planes mode and of the point-cloud reduction.
    fn validate_planes(&self) -> Result<(), ConfigError> {
        let k = self.planes_max_walls;
        if !(1..=MAX_WALL_PLANES).contains(&k) {
            return Err(ConfigError::bad(
                "perception.planes_max_walls",
                format!("must be in 1..={MAX_WALL_PLANES} (K_MAX = {K_MAX} less the roof and floor slots), got {k}"),
            ));
        }
        check_non_negative("perception.planes_margin_m", self.planes_margin_m)?;
        let f = self.planes_min_valid_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(ConfigError::bad(
                "perception.planes_min_valid_fraction",
                format!("must be in (0, 1], got {f}"),
            ));
        }
        check_positive("perception.floor_safety_distance_m", self.floor_safety_distance_m)?;
        let bins = self.cloud_bins;
        if !(8..=4096).contains(&bins) {
            return Err(ConfigError::bad(
                "perception.cloud_bins",
                format!("must be in 8..=4096, got {bins}"),
            ));
        }
        let lo = self.cloud_band_min_z_m;
        if !(lo.is_finite() && (-10.0..0.0).contains(&lo)) {
            return Err(ConfigError::bad(
                "perception.cloud_band_min_z_m",
                format!("must be in [-10, 0) (below the vehicle), got {lo}"),
            ));
        }
        let hi = self.cloud_band_max_z_m;
        if !(hi.is_finite() && hi > 0.0 && hi <= 10.0) {
            return Err(ConfigError::bad(
                "perception.cloud_band_max_z_m",
                format!("must be in (0, 10] (above the vehicle), got {hi}"),
            ));
        }
        check_positive(
            "perception.cloud_footprint_radius_m",
            self.cloud_footprint_radius_m,
        )?;
        check_non_negative("perception.cloud_range_min_m", self.cloud_range_min_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Settings;

    #[test]
    fn reading_meanings_print_as_they_are_written_in_settings() {
        for m in [
            ReadingMeaning::Invalid,
            ReadingMeaning::NoReturn,
            ReadingMeaning::ReturnAtRangeMin,
        ] {
            assert_eq!(serde_json::to_string(&m).unwrap(), format!("\"{}\"", m.as_str()));
        }
        assert_eq!(ReadingMeaning::NoReturn.as_str(), "no-return");
    }

    #[test]
    fn defaults_are_valid() {
        PerceptionSettings::default().validate().unwrap();
    }

    #[test]
    fn bad_keys_are_named() {
        let bad = |text: &str, key: &str| {
            let err = Settings::from_toml_str(text).unwrap_err().to_string();
            assert!(err.contains(key), "{err} does not name {key}");
        };
        bad(
            "[perception]\nsector_half_width_deg = 0.0\n",
            "perception.sector_half_width_deg",
        );
        bad(
            "[perception]\nsector_half_width_deg = 60.0\n",
            "perception.sector_half_width_deg",
        );
        bad(
            "[perception]\ndropout_guard_deg = -1.0\n",
            "perception.dropout_guard_deg",
        );
        bad(
            "[perception]\ndropout_guard_range_fraction = 1.5\n",
            "perception.dropout_guard_range_fraction",
        );
        bad(
            "[perception]\npositive_infinity_reading = \"return-at-range-min\"\n",
            "perception.positive_infinity_reading",
        );
        bad(
            "[perception]\nzero_reading = \"return-at-range-min\"\n",
            "perception.zero_reading",
        );
        bad("[perception]\nprojection = \"sideways\"\n", "projection");
        bad("[perception]\nsector_width = 3.0\n", "sector_width");
        bad(
            "[perception]\nplanes_max_walls = 11\n",
            "perception.planes_max_walls",
        );
        bad(
            "[perception]\nplanes_max_walls = 0\n",
            "perception.planes_max_walls",
        );
        bad(
            "[perception]\ncloud_band_min_z_m = 0.0\n",
            "perception.cloud_band_min_z_m",
        );
        bad(
            "[perception]\nfloor_safety_distance_m = 0.0\n",
            "perception.floor_safety_distance_m",
        );
        bad("[perception]\nmode = \"lidar\"\n", "mode");
    }

    #[test]
    fn meanings_parse_from_toml() {
        let s = Settings::from_toml_str(
            "[perception]\nzero_reading = \"no-return\"\nnegative_infinity_reading = \"return-at-range-min\"\nprojection = \"raw\"\n",
        )
        .unwrap();
        assert_eq!(s.perception.zero_reading, ReadingMeaning::NoReturn);
        assert_eq!(
            s.perception.negative_infinity_reading,
            ReadingMeaning::ReturnAtRangeMin
        );
        assert_eq!(s.perception.projection, SectorProjection::Raw);
        assert_eq!(PerceptionSettings::default().mode, PerceptionMode::Planes);
        let p = Settings::from_toml_str("[perception]\nmode = \"paper-axes\"\n").unwrap();
        assert_eq!(p.perception.mode, PerceptionMode::PaperAxes);
        let s = Settings::from_toml_str("[perception]\nswept_half_width_m = inf\n").unwrap();
        assert_eq!(s.perception.swept_half_width_m, f64::INFINITY);
        Settings::from_toml_str(&s.to_toml_string()).unwrap();
    }
}
