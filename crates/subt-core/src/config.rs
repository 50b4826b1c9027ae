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
use crate::navigator_settings::NavigatorSettings;
use crate::ocp::OcpSettings;
use crate::perception::PerceptionSettings;
use crate::settings_doc::{self, SectionDoc};
use crate::solver::SolverSettings;
use crate::solver::{OpenSettings, Solver, SqpSettings};

/// Every setting of the navigation loop. `Default` is the paper's configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// The NMPC's prediction model (paper Table 1).
    pub model: ModelSettings,
    /// Horizon, weights and input bounds of the OCP (paper Table 2).
    pub ocp: OcpSettings,
    /// Which solver backend (`[solver]`), and each backend's own table (`[solver.open]`,
    /// `[solver.sqp]`).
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

    /// Builds the backend named by `solver.backend`, from the sections it uses (model, OCP
    /// and its own solver table; [`crate::solver::build_solver`]).
    pub fn build_solver(&self) -> Box<dyn Solver + Send> {
        crate::solver::build_solver(&self.model, &self.ocp, &self.solver)
    }

    /// The key table of every section, in the order `subt config` prints them.
    pub fn key_docs() -> [SectionDoc; 9] {
        let section = |section, title, keys| SectionDoc { section, title, keys };
        [
            section(
                "model",
                "the NMPC's prediction model (paper Table 1)",
                ModelSettings::KEY_DOCS,
            ),
            section(
                "ocp",
                "horizon, weights and input box of the OCP (paper Table 2)",
                OcpSettings::KEY_DOCS,
            ),
            section("solver", "which backend solves the OCP", SolverSettings::KEY_DOCS),
            section(
                "solver.open",
                "the OpEn backends `open-penalty` and `open-alm`",
                OpenSettings::KEY_DOCS,
            ),
            section("solver.sqp", "the `sqp` backend", SqpSettings::KEY_DOCS),
            section(
                "perception",
                "scan -> five obstacle distances (paper Section 4)",
                PerceptionSettings::KEY_DOCS,
            ),
            section(
                "heading",
                "heading correction (paper Section 5)",
                HeadingSettings::KEY_DOCS,
            ),
            section(
                "estimator",
                "EKF from IMU, optical flow and downward range",
                EstimatorSettings::KEY_DOCS,
            ),
            section(
                "navigator",
                "the loop around them: `d_s`, unknown sectors, fallback, altitude shaping",
                NavigatorSettings::KEY_DOCS,
            ),
        ]
    }

    /// The settings reference (`subt config --doc`, `docs/settings.md`): a Markdown table
    /// per section with each key's unit, default, allowed values and meaning.
    pub fn reference_markdown() -> String {
        let defaults = toml::Value::try_from(Settings::default()).unwrap_or(toml::Value::Boolean(false));
        settings_doc::markdown(&Self::key_docs(), &defaults)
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

    /// Every key of the default settings' TOML (what `subt config` prints), dotted.
    fn printed_keys() -> Vec<String> {
        settings_doc::leaf_keys(&toml::Value::try_from(Settings::default()).unwrap())
    }

    fn documented_keys() -> Vec<String> {
        let mut keys = Vec::new();
        for s in Settings::key_docs() {
            for k in s.keys {
                keys.push(format!("{}.{}", s.section, k.key));
            }
        }
        keys
    }

    #[test]
    fn every_printed_key_is_documented_and_every_documented_key_is_printed() {
        let (printed, documented) = (printed_keys(), documented_keys());
        let missing: Vec<_> = printed.iter().filter(|k| !documented.contains(k)).collect();
        let stale: Vec<_> = documented.iter().filter(|k| !printed.contains(k)).collect();
        assert!(missing.is_empty(), "keys without a KEY_DOCS row: {missing:?}");
        assert!(stale.is_empty(), "KEY_DOCS rows that are no key: {stale:?}");
        assert_eq!(printed.len(), documented.len(), "a key is documented twice");
    }

    #[test]
    fn solver_table_holds_only_the_backend() {
        let printed = printed_keys();
        let at_solver: Vec<_> = printed
            .iter()
            .filter(|k| k.starts_with("solver.") && k.matches('.').count() == 1)
            .collect();
        assert_eq!(at_solver, ["solver.backend"]);
    }

    #[test]
    fn every_default_lies_in_its_documented_range() {
        let defaults = toml::Value::try_from(Settings::default()).unwrap();
        for s in Settings::key_docs() {
            for k in s.keys {
                let path = format!("{}.{}", s.section, k.key);
                let value = settings_doc::lookup(&defaults, &path).unwrap();
                let values = value.as_array().cloned().unwrap_or_else(|| vec![value.clone()]);
                for v in &values {
                    assert_ne!(
                        k.allowed.admits(v),
                        Some(false),
                        "{path} = {v} is outside {}",
                        k.allowed
                    );
                }
            }
        }
    }

    /// The documented range is the validated one: a value just outside it is an error that
    /// names the key, a value at its edge (every documented name) is accepted.
    #[test]
    fn the_documented_range_is_the_validated_one() {
        let defaults = toml::Value::try_from(Settings::default()).unwrap();
        let mut checked = 0;
        for s in Settings::key_docs() {
            for k in s.keys {
                let path = format!("{}.{}", s.section, k.key);
                let default = settings_doc::lookup(&defaults, &path).unwrap();
                let literal = |v: &str| match default.as_array() {
                    Some(items) => format!("[{}]", vec![v; items.len()].join(", ")),
                    None => v.to_string(),
                };
                for bad in k.allowed.outside_values() {
                    let text = format!("[{}]\n{} = {}\n", s.section, k.key, literal(&bad));
                    let err = Settings::from_toml_str(&text)
                        .err()
                        .unwrap_or_else(|| panic!("`{path} = {bad}` was accepted, outside {}", k.allowed));
                    assert!(
                        err.to_string().contains(&path) || err.to_string().contains(k.key),
                        "{path}: {err}"
                    );
                    checked += 1;
                }
                for edge in k.allowed.edge_values() {
                    let text = format!("[{}]\n{} = {}\n", s.section, k.key, literal(&edge));
                    Settings::from_toml_str(&text).unwrap_or_else(|e| {
                        panic!("`{path} = {edge}` is inside {} but rejected: {e}", k.allowed)
                    });
                    checked += 1;
                }
            }
        }
        assert!(checked > 100, "only {checked} out-of-range values tried");
    }

    #[test]
    fn committed_reference_is_the_generated_one() {
        let committed = include_str!("../../../docs/settings.md");
        assert!(
            committed == Settings::reference_markdown(),
            "docs/settings.md is stale: regenerate it with `subt config --doc > docs/settings.md`"
        );
    }

    #[test]
    fn active_backend_answers_for_the_budget() {
        let mut s =
            Settings::from_toml_str("[solver.open]\nmax_time_us = 7\n[solver.sqp]\nmax_time_us = 9\n")
                .unwrap();
        assert_eq!(s.solver.max_time_us(), 9);
        s.solver.backend = crate::solver::SolverBackend::OpenAlm;
        assert_eq!(s.solver.max_time_us(), 7);
        assert_eq!(s.solver.active_table(), "solver.open");
        let err = Settings::from_toml_str("[solver]\nmax_time_us = 7\n").unwrap_err();
        assert!(err.to_string().contains("max_time_us"), "{err}");
    }

    #[test]
    fn partial_file_keeps_other_defaults() {
        let s = Settings::from_toml_str("[ocp]\nweight_altitude = 3.0\n").unwrap();
        assert_eq!(s.ocp.weight_altitude, 3.0);
        assert_eq!(s.ocp.horizon, 40);
    }
}
