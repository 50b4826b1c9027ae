//! The baselines' settings: which controller flies, and one validated section per part
//! (`velocity_clamp`, `potential_field`, `inner_loop`), each with its key table
//! (`KEY_DOCS`, the project's settings-reference format) naming where every default comes
//! from. PX4 defaults are those of `src/lib/collision_prevention/collisionprevention_params.c`
//! (CP_*) and `src/modules/mc_pos_control/*_params.c` (MPC_*) of PX4-Autopilot v1.12-v1.14.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use subt_core::settings_doc::{key, Allowed, KeyDoc, NON_NEGATIVE, POSITIVE};
use subt_core::validate::{check_non_negative, check_positive, ConfigError};

/// Which law turns the perception into the command (`[run] controller`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The paper's NMPC (`subt_core::navigator::Navigator`), the default.
    #[default]
    Nmpc,
    /// PX4's CollisionPrevention velocity clamp ([`crate::VelocityClamp`]).
    VelocityClamp,
    /// The artificial potential field ([`crate::PotentialField`]).
    PotentialField,
}

impl ControllerKind {
    /// Every controller, in table order.
    pub const ALL: [ControllerKind; 3] = [
        ControllerKind::Nmpc,
        ControllerKind::VelocityClamp,
        ControllerKind::PotentialField,
    ];

    /// The name in scenario files and on the command line.
    pub fn as_str(&self) -> &'static str {
        match self {
            ControllerKind::Nmpc => "nmpc",
            ControllerKind::VelocityClamp => "velocity-clamp",
            ControllerKind::PotentialField => "potential-field",
        }
    }

    /// Whether this is the default (the NMPC).
    pub fn is_nmpc(&self) -> bool {
        *self == ControllerKind::Nmpc
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ControllerKind {
    type Err = ConfigError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ControllerKind::ALL
            .into_iter()
            .find(|k| k.as_str() == s.trim())
            .ok_or_else(|| {
                ConfigError::bad(
                    "controller",
                    format!("must be one of nmpc, velocity-clamp, potential-field; got `{s}`"),
                )
            })
    }
}

/// PX4 CollisionPrevention's parameters, and the position-controller ones it reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VelocityClampSettings {
    /// `CP_DIST` [m]: distance to keep to every obstacle. PX4 default -1 (off); here 1.0 (the
    /// NMPC's `d_s`), the best of the README's tuning sweep together with `CP_GUIDE_ANG` = 0.
    pub cp_dist_m: f64,
    /// `CP_DELAY` [s]: sensor plus tracking delay the stopping distance allows for (PX4: 0.4).
    pub cp_delay_s: f64,
    /// `CP_GUIDE_ANG` [deg]: how far the setpoint may be turned toward a freer bin. PX4: 30;
    /// here 0 (the sweep: 30 and 60 turn the setpoint toward the tunnel's far diagonal and
    /// into the walls, 6-17/20 successes against 20/20 at 0).
    pub cp_guide_ang_deg: f64,
    /// `CP_GO_NO_DATA`: move toward bins without data (PX4: false).
    pub cp_go_no_data: bool,
    /// `MPC_XY_P` [1/s]: the position gain that caps speed by stopping distance (PX4: 0.95).
    pub xy_p_per_s: f64,
    /// `MPC_JERK_MAX` [m/s^3] of the smooth-stop speed limit (PX4: 8).
    pub jerk_max_mps3: f64,
    /// `MPC_ACC_HOR` [m/s^2] of the smooth-stop speed limit (PX4: 3).
    pub acc_hor_mps2: f64,
}

impl Default for VelocityClampSettings {
    fn default() -> Self {
        VelocityClampSettings {
            cp_dist_m: 1.0,
            cp_delay_s: 0.4,
            cp_guide_ang_deg: 0.0,
            cp_go_no_data: false,
            xy_p_per_s: 0.95,
            jerk_max_mps3: 8.0,
            acc_hor_mps2: 3.0,
        }
    }
}

impl VelocityClampSettings {
    /// Key table of `[baseline.velocity_clamp]`.
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("cp_dist_m", "m", NON_NEGATIVE, "`CP_DIST`: distance kept to every bin (PX4 default -1 = off; tuned, README)"),
        key("cp_delay_s", "s", Allowed::closed(0.0, 1.0), "`CP_DELAY`: sensor + tracking delay in the stopping distance (PX4: 0.4)"),
        key("cp_guide_ang_deg", "deg", Allowed::closed(0.0, 90.0), "`CP_GUIDE_ANG`: largest turn of the setpoint toward a freer bin (PX4: 30; tuned: 0, README)"),
        key("cp_go_no_data", "-", Allowed::Bool, "`CP_GO_NO_DATA`: allow moving into bins without data (PX4: false)"),
        key("xy_p_per_s", "1/s", POSITIVE, "`MPC_XY_P`: speed limit = gain x stopping distance (PX4: 0.95)"),
        key("jerk_max_mps3", "m/s^3", POSITIVE, "`MPC_JERK_MAX` of the smooth-stop speed limit (PX4: 8)"),
        key("acc_hor_mps2", "m/s^2", POSITIVE, "`MPC_ACC_HOR` of the smooth-stop speed limit (PX4: 3)"),
    ];

    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let p = "baseline.velocity_clamp";
        check_non_negative(&format!("{p}.cp_dist_m"), self.cp_dist_m)?;
        check_closed(&format!("{p}.cp_delay_s"), self.cp_delay_s, 0.0, 1.0)?;
        check_closed(&format!("{p}.cp_guide_ang_deg"), self.cp_guide_ang_deg, 0.0, 90.0)?;
        check_positive(&format!("{p}.xy_p_per_s"), self.xy_p_per_s)?;
        check_positive(&format!("{p}.jerk_max_mps3"), self.jerk_max_mps3)?;
        check_positive(&format!("{p}.acc_hor_mps2"), self.acc_hor_mps2)
    }
}

/// The potential field's gains (Khatib 1986, "Real-time obstacle avoidance for manipulators
/// and mobile robots", IJRR 5(1): the FIRAS repulsion `k (1/d - 1/d0) / d^2`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PotentialFieldSettings {
    /// Attractive gain [-]: the reference velocity is scaled by it (1 = the mission's speed).
    pub attractive_gain: f64,
    /// Repulsive gain `k` [m^3/s]: per radian of scan, `k (1/d - 1/d0) / d^2` m/s away from a
    /// return at `d`. Chosen by the sweep in the README.
    pub repulsive_gain_m3ps: f64,
    /// Influence distance `d0` [m]: returns farther away do not repel. Chosen by the sweep.
    pub influence_distance_m: f64,
    /// Returns closer than this count as this close [m] (keeps `1/d^2` finite).
    pub min_distance_m: f64,
    /// Largest horizontal speed of the desired velocity [m/s].
    pub max_speed_mps: f64,
}

impl Default for PotentialFieldSettings {
    fn default() -> Self {
        PotentialFieldSettings {
            attractive_gain: 1.0,
            repulsive_gain_m3ps: 1.0,
            influence_distance_m: 2.5,
            min_distance_m: 0.2,
            max_speed_mps: 1.0,
        }
    }
}

impl PotentialFieldSettings {
    /// Key table of `[baseline.potential_field]`.
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("attractive_gain", "-", NON_NEGATIVE, "Attractive term: gain on the mission's reference velocity"),
        key("repulsive_gain_m3ps", "m^3/s", NON_NEGATIVE, "Khatib repulsion `k (1/d - 1/d0) / d^2` per radian of scan (tuned, README)"),
        key("influence_distance_m", "m", POSITIVE, "Influence distance `d0`: farther returns do not repel (tuned, README)"),
        key("min_distance_m", "m", POSITIVE, "Closer returns count as this close (keeps the repulsion finite)"),
        key("max_speed_mps", "m/s", POSITIVE, "Saturation of the desired horizontal speed"),
    ];

    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let p = "baseline.potential_field";
        check_non_negative(&format!("{p}.attractive_gain"), self.attractive_gain)?;
        check_non_negative(&format!("{p}.repulsive_gain_m3ps"), self.repulsive_gain_m3ps)?;
        check_positive(&format!("{p}.influence_distance_m"), self.influence_distance_m)?;
        check_positive(&format!("{p}.min_distance_m"), self.min_distance_m)?;
        check_positive(&format!("{p}.max_speed_mps"), self.max_speed_mps)
    }
}

/// The velocity-to-attitude inner loop of both baselines (PX4's multicopter velocity
/// controller without its integrators: `mc_pos_control`'s `MPC_XY_VEL_P_ACC`, `MPC_Z_P`,
/// `MPC_Z_VEL_P_ACC` defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InnerLoopSettings {
    /// Horizontal velocity gain [1/s]: desired acceleration per m/s of error (`MPC_XY_VEL_P_ACC`: 1.8).
    pub velocity_gain_per_s: f64,
    /// Altitude gain [1/s]: desired climb rate per metre of error (`MPC_Z_P`: 1.0).
    pub altitude_gain_per_s: f64,
    /// Vertical velocity gain [1/s]: desired vertical acceleration per m/s of error (`MPC_Z_VEL_P_ACC`: 4.0).
    pub vertical_velocity_gain_per_s: f64,
}

impl Default for InnerLoopSettings {
    fn default() -> Self {
        InnerLoopSettings {
            velocity_gain_per_s: 1.8,
            altitude_gain_per_s: 1.0,
            vertical_velocity_gain_per_s: 4.0,
        }
    }
}

impl InnerLoopSettings {
    /// Key table of `[baseline.inner_loop]`.
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("velocity_gain_per_s", "1/s", POSITIVE, "Desired acceleration per m/s of horizontal velocity error (PX4 `MPC_XY_VEL_P_ACC`: 1.8)"),
        key("altitude_gain_per_s", "1/s", POSITIVE, "Desired climb rate per metre of altitude error (PX4 `MPC_Z_P`: 1.0)"),
        key("vertical_velocity_gain_per_s", "1/s", POSITIVE, "Desired vertical acceleration per m/s of climb-rate error (PX4 `MPC_Z_VEL_P_ACC`: 4.0)"),
    ];

    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let p = "baseline.inner_loop";
        check_positive(&format!("{p}.velocity_gain_per_s"), self.velocity_gain_per_s)?;
        check_positive(&format!("{p}.altitude_gain_per_s"), self.altitude_gain_per_s)?;
        check_positive(
            &format!("{p}.vertical_velocity_gain_per_s"),
            self.vertical_velocity_gain_per_s,
        )
    }
}

/// `[baseline]`: every baseline's settings (the NMPC ignores them).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BaselineSettings {
    /// PX4 CollisionPrevention.
    pub velocity_clamp: VelocityClampSettings,
    /// The potential field.
    pub potential_field: PotentialFieldSettings,
    /// The velocity-to-attitude loop both use.
    pub inner_loop: InnerLoopSettings,
}

impl BaselineSettings {
    /// Checks every section; names the first bad key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.velocity_clamp.validate()?;
        self.potential_field.validate()?;
        self.inner_loop.validate()
    }

    /// Whether these are the defaults (a scenario then does not write the section).
    pub fn is_default(&self) -> bool {
        *self == BaselineSettings::default()
    }
}

fn check_closed(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::bad(
            field,
            format!("must be in [{lo}, {hi}], got {value}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_name_the_key() {
        BaselineSettings::default().validate().unwrap();
        let mut s = BaselineSettings::default();
        s.velocity_clamp.cp_delay_s = 1.5;
        assert!(s.validate().unwrap_err().to_string().contains("cp_delay_s"));
        let mut s = BaselineSettings::default();
        s.potential_field.influence_distance_m = 0.0;
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("influence_distance_m"));
        let mut s = BaselineSettings::default();
        s.inner_loop.velocity_gain_per_s = f64::NAN;
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("velocity_gain_per_s"));
    }

    #[test]
    fn key_tables_list_exactly_the_keys() {
        let t = toml::Table::try_from(BaselineSettings::default()).unwrap();
        for (section, docs) in [
            ("velocity_clamp", VelocityClampSettings::KEY_DOCS),
            ("potential_field", PotentialFieldSettings::KEY_DOCS),
            ("inner_loop", InnerLoopSettings::KEY_DOCS),
        ] {
            let keys: Vec<&String> = t[section].as_table().unwrap().keys().collect();
            let mut documented: Vec<&str> = docs.iter().map(|d| d.key).collect();
            let mut keys: Vec<&str> = keys.iter().map(|k| k.as_str()).collect();
            keys.sort_unstable();
            documented.sort_unstable();
            assert_eq!(keys, documented, "{section}");
        }
    }

    #[test]
    fn controller_names_round_trip() {
        for k in ControllerKind::ALL {
            assert_eq!(k.as_str().parse::<ControllerKind>().unwrap(), k);
        }
        assert!("mpc"
            .parse::<ControllerKind>()
            .unwrap_err()
            .to_string()
            .contains("controller"));
    }
}
