//! `metrics.json` `tunnel` of a run in a generated tunnel: its size, its narrowest free width
//! and whether a flight keeping the safety distance `d_s` from both walls can pass it.
//!
//! **Passable with the safety distance**: the narrowest free width (`free_width_m`: wall to
//! wall less twice the roughness amplitude, and every blockage's gap; 0 at a full blockage)
//! is at least `2 d_s + PASSABLE_MARGIN_M`. A tunnel that is not passable cannot be flown
//! with `d_s` kept on both sides, so a failure in one is the documented limit, not a bug. The
//! roof is not part of it: the random tunnels are 3-4 m high and flown at 1 m, so the roof is
//! more than `d_s` away. Worlds from meshes (the SubT ones) have no `tunnel` entry.

use subt_sim::runner::Scenario;
use subt_sim::world::free_width_m;

/// Margin on `2 d_s` for a tunnel to count as passable, m (the roughness is already taken
/// off the width).
pub const PASSABLE_MARGIN_M: f64 = 0.2;

/// `{ width_m, height_m, roughness_m, free_width_m, required_width_m, blockage, passable,
/// narrowest_at_m }` of the scenario's tunnel (`blockage`: `none`, `partial` or `full`;
/// `narrowest_at_m`: the blockage's distance along the path when it is the narrowest spot,
/// `null` when the walls are), `None` for a world that is not a generated tunnel.
pub fn of(scenario: &Scenario) -> Option<serde_json::Value> {
    let spec = scenario.world.tunnel.as_ref()?;
    let free = free_width_m(spec);
    let required = 2.0 * scenario.controller.navigator.safety_distance_m + PASSABLE_MARGIN_M;
    let blockage = if spec.blockages.is_empty() {
        "none"
    } else if spec
        .blockages
        .iter()
        .any(|b| b.gap_width_m <= 0.0 || b.gap_height_m <= 0.0)
    {
        "full"
    } else {
        "partial"
    };
    // Where the narrowest spot is: a blockage's place along the path, or `null` when it is
    // the tunnel's own width (everywhere).
    let wall_free = free_width_m(&subt_sim::world::TunnelSpec {
        blockages: Vec::new(),
        ..spec.clone()
    });
    let narrowest_at_m = (free < wall_free)
        .then(|| spec.blockages.iter().map(|b| b.at_m).reduce(f64::min))
        .flatten();
    Some(serde_json::json!({
        "width_m": spec.cross_section.width_m,
        "height_m": spec.cross_section.height_m,
        "roughness_m": spec.roughness.amplitude_m,
        "free_width_m": free,
        "required_width_m": required,
        "blockage": blockage,
        "passable": free >= required,
        "narrowest_at_m": narrowest_at_m,
    }))
}
