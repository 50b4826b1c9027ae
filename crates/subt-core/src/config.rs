//! One settings struct for the whole loop, with the paper's tables as defaults.
//!
//! Settings are data: read from TOML ([`Settings::from_toml_str`]), every section has
//! `Default` = the paper's numbers (Mansouri et al., IFAC 2020, Tables 1 and 2) and a
//! `validate()` that names the offending key (`ocp.horizon`, `heading.beta`, ...).
//! Unknown keys are rejected by serde (`deny_unknown_fields`), also with the key named.

use serde::{Deserialize, Serialize};

pub use crate::validate::ConfigError;

use crate::estimator::EstimatorSettings;
use crate::heading::HeadingSettings;
use crate::model::ModelSettings;
use crate::navigator::NavigatorSettings;
use crate::ocp::OcpSettings;
use crate::perception::PerceptionSettings;
use crate::solver::SolverSettings;

/// Every setting of the navigation loop. `Default` is the paper's configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// The NMPC's prediction model (paper Table 1).
    pub model: ModelSettings,
    /// Horizon, weights and input bounds of the OCP (paper Table 2).
    pub ocp: OcpSettings,
    /// Which solver backend, and its tolerances and budgets.
    pub solver: SolverSettings,
    /// Scan -> obstacle distances (paper Section 4).
    pub perception: PerceptionSettings,
    /// Heading correction (paper Section 5).
    pub heading: HeadingSettings,
    /// State estimator (EKF from IMU, optical flow and downward range).
    pub estimator: EstimatorSettings,
    /// The loop around them: safety distance, unknown sectors, fallback command.
    pub navigator: NavigatorSettings,
}

impl Settings {
    /// Parses TOML text and validates it. Missing keys take the paper's defaults.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let settings: Settings = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        settings.validate()?;
        Ok(settings)
    }

    /// Checks every section; the first bad key is reported.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.model.validate()?;
        self.ocp.validate()?;
        self.solver.validate()?;
        self.perception.validate()?;
        self.heading.validate()?;
        self.navigator.validate()?;
        self.estimator.validate()?;
        Ok(())
    }

    /// The settings as TOML text (round-trips through [`Settings::from_toml_str`]).
    pub fn to_toml_string(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_round_trip() {
        let s = Settings::default();
        s.validate().unwrap();
        let back = Settings::from_toml_str(&s.to_toml_string()).unwrap();
        assert_eq!(s, back);
    }

    #[test]
    fn unknown_key_is_named() {
        let err = Settings::from_toml_str("[ocp]\nhorizonn = 3\n").unwrap_err();
        assert!(err.to_string().contains("horizonn"), "{err}");
    }

    #[test]
    fn negative_horizon_is_named() {
        let err = Settings::from_toml_str("[ocp]\nhorizon = -3\n").unwrap_err();
        assert!(err.to_string().contains("horizon"), "{err}");
        let err = Settings::from_toml_str("[ocp]\nhorizon = 0\n").unwrap_err();
        assert!(err.to_string().contains("ocp.horizon"), "{err}");
    }

    #[test]
    fn upper_below_lower_is_named() {
        let err =
            Settings::from_toml_str("[ocp]\nthrust_min_mps2 = 5.0\nthrust_max_mps2 = 4.0\n").unwrap_err();
        assert!(err.to_string().contains("ocp.thrust_max_mps2"), "{err}");
    }

    #[test]
    fn partial_file_keeps_other_defaults() {
        let s = Settings::from_toml_str("[ocp]\nweight_altitude = 3.0\n").unwrap();
        assert_eq!(s.ocp.weight_altitude, 3.0);
        assert_eq!(s.ocp.horizon, 40);
    }
}
