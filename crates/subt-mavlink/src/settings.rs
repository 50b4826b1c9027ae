//! `[mavlink]`: which autopilot, the link's identities and rates.

use serde::{Deserialize, Serialize};
use subt_core::validate::{check_positive, ConfigError};

/// The flight controller's firmware: it decides the offboard mode, the `type_mask` rules and
/// the commands that engage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Autopilot {
    /// PX4: OFFBOARD (main mode 6); yaw only from `q`, `body_yaw_rate` a feed-forward.
    Px4,
    /// ArduCopter: GUIDED_NOGPS (mode 20); all three rate bits equal; thrust is a thrust
    /// only with `GUID_OPTIONS` bit 3 (8) set.
    Ardupilot,
}

impl Autopilot {
    /// Parses `px4` / `ardupilot`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "px4" => Some(Autopilot::Px4),
            "ardupilot" | "arducopter" => Some(Autopilot::Ardupilot),
            _ => None,
        }
    }

    /// Name as written in settings.
    pub fn as_str(&self) -> &'static str {
        match self {
            Autopilot::Px4 => "px4",
            Autopilot::Ardupilot => "ardupilot",
        }
    }
}

/// Settings of the MAVLink adapter (`[mavlink]` of the settings file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MavlinkSettings {
    /// The flight controller's firmware.
    pub autopilot: Autopilot,
    /// Our system id (a companion computer shares the vehicle's, usually 1).
    pub system_id: u8,
    /// Our component id (191 = MAV_COMP_ID_ONBOARD_COMPUTER).
    pub component_id: u8,
    /// The flight controller's system id.
    pub target_system: u8,
    /// The flight controller's component id (1 = autopilot).
    pub target_component: u8,
    /// Rate of our HEARTBEAT [Hz].
    pub heartbeat_rate_hz: f64,
    /// Without the autopilot's HEARTBEAT for this long the link counts as lost [s]:
    /// the mission goes idle.
    pub autopilot_timeout_s: f64,
    /// Seconds of setpoint streaming before `--engage` asks for the mode and arming (PX4
    /// accepts OFFBOARD only after > 1 s of > 2 Hz setpoints).
    pub engage_after_s: f64,
}

impl Default for MavlinkSettings {
    fn default() -> Self {
        MavlinkSettings {
            autopilot: Autopilot::Px4,
            system_id: 1,
            component_id: 191,
            target_system: 1,
            target_component: 1,
            heartbeat_rate_hz: 1.0,
            autopilot_timeout_s: 3.0,
            engage_after_s: 1.5,
        }
    }
}

impl MavlinkSettings {
    /// Parses a `[mavlink]` table's TOML text and validates it.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let s: MavlinkSettings =
            toml::from_str(text).map_err(|e| ConfigError::Parse(format!("[mavlink]: {e}")))?;
        s.validate()?;
        Ok(s)
    }

    /// Checks every field; errors name it as `mavlink.<field>`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("mavlink.heartbeat_rate_hz", self.heartbeat_rate_hz)?;
        check_positive("mavlink.autopilot_timeout_s", self.autopilot_timeout_s)?;
        check_positive("mavlink.engage_after_s", self.engage_after_s)?;
        if self.system_id == 0 {
            return Err(ConfigError::bad("mavlink.system_id", "must be 1..=255, got 0"));
        }
        if self.component_id == 0 {
            return Err(ConfigError::bad("mavlink.component_id", "must be 1..=255, got 0"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_errors() {
        let s = MavlinkSettings::from_toml_str("autopilot = \"ardupilot\"").unwrap();
        assert_eq!(s.autopilot, Autopilot::Ardupilot);
        let e = MavlinkSettings::from_toml_str("heartbeat_rate_hz = -1.0").unwrap_err();
        assert!(e.to_string().contains("mavlink.heartbeat_rate_hz"), "{e}");
        assert!(MavlinkSettings::from_toml_str("autopilot = \"inav\"").is_err());
    }
}
