//! The scenarios shipped in `scenarios/` at the repository root, embedded in the binary so
//! `subt sim --scenario NAME` works from any directory.

use std::path::Path;

use subt_core::Settings;

use super::scenario::Scenario;
use crate::error::SimError;

macro_rules! scenario_text {
    ($file:literal) => {
        include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/", $file))
    };
}

/// `(name, TOML text)` of every shipped scenario.
pub const SHIPPED_SCENARIOS: &[(&str, &str)] = &[
    ("paper_tunnel_6x4", scenario_text!("paper_tunnel_6x4.toml")),
    (
        "paper_s_tunnel_3p5x3",
        scenario_text!("paper_s_tunnel_3p5x3.toml"),
    ),
    (
        "paper_blockage_return",
        scenario_text!("paper_blockage_return.toml"),
    ),
    ("subt_tile_network", scenario_text!("subt_tile_network.toml")),
    (
        "subt_simple_tunnel_loop",
        scenario_text!("subt_simple_tunnel_loop.toml"),
    ),
    (
        "subt_indian_tunnel_3d",
        scenario_text!("subt_indian_tunnel_3d.toml"),
    ),
    (
        "subt_cave_straight_3d",
        scenario_text!("subt_cave_straight_3d.toml"),
    ),
];

/// A shipped scenario by name (with the paper's controller defaults under its overrides).
pub fn shipped_scenario(name: &str) -> Result<Scenario, SimError> {
    let (_, text) = SHIPPED_SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| {
            let known: Vec<&str> = SHIPPED_SCENARIOS.iter().map(|(n, _)| *n).collect();
            SimError::bad(
                "scenario",
                format!("unknown scenario `{name}`; shipped: {}", known.join(", ")),
            )
        })?;
    Scenario::from_toml_str(
        text,
        name,
        &format!("scenarios/{name}.toml (embedded)"),
        Path::new("."),
        &Settings::default(),
    )
}
