//! The fault campaign's part of `campaign.md` (issue 11) and its clearance histogram
//! (`campaign_clearance.png`/`.svg`), written when the runs carry `fault_mix` or `tunnel`
//! (`subt campaign --faults ...`, `crates/subt-cli/src/campaign/fault_mix.rs`).
//!
//! A run is **clean** when it did not collide, its smallest wall clearance
//! (`min_wall_clearance_m`: walls and roof, never the floor) stayed at or above
//! `d_s - WALL_TOLERANCE_M`, and its mission ended `mission_done`. Every other run is a
//! failure and is listed with its fault mix and directory (replay: `subt sim --scenario
//! RUN/scenario.toml`). Runs in tunnels that are not passable with `d_s` (`tunnel.passable`
//! false: the narrowest free width is below `2 d_s + 0.2 m`, a full blockage included) are
//! counted apart: they cannot be flown with `d_s` kept, so their failures are that limit
//! (unless the run ended well before the blockage that makes them impassable: those count
//! with the passable ones, as `random, impassable, failed before the narrowing`).
//!
//! **Suspects**: the failure list names, per failure, the faults of its mix that are
//! documented limits of the navigator (README, "Fault campaign"): a dark floor (no velocity
//! source: the stale brake hovers, drift goes unseen), wet patches (a wet wall returns
//! nothing, which a 2D lidar cannot tell from an opening) and a solver capped at 3 iterations
//! or fewer (its answers violate the constraints: the held plan, then the brake; the mission
//! is not done). The 344-flight trial also traced failures to a thrust mismatch of 8 % or
//! more and to not-converged answers flown into a wall; the thrust-effectiveness estimate and
//! the not-converged guard of `subt-core` answer those, so they are no suspects: a failure in
//! a passable world with no suspect is a bug to look at, and is listed first.

use std::fmt::Write as _;

use serde_json::Value;

use super::merge::CampaignRow;
use super::summary::quantile;

/// A solver capped at this many iterations or fewer is a suspect (module docs).
pub const SUSPECT_SOLVER_ITERATIONS: u64 = 3;

/// A run that got no closer than this to an impassable blockage did not fail at it, m.
pub const APPROACH_M: f64 = 6.0;

/// How far under `d_s` the wall clearance may go in a clean run, m (issue 11).
pub const WALL_TOLERANCE_M: f64 = 0.1;

/// The fault campaign's columns of a run (all `None` / empty for older `metrics.json`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FaultColumns {
    /// `fault_mix.mode`: `none`, `random`, `issue-mix`.
    pub mode: Option<String>,
    /// `fault_mix.families`.
    pub families: Vec<String>,
    /// `fault_mix.keys`, compact JSON (the scenario keys of the mix).
    pub keys: String,
    /// `fault_mix.keys.plant.thrust_mismatch` (1 when absent).
    pub thrust_mismatch: f64,
    /// `fault_mix.keys.faults.solver_max_iterations` (0 = no cap).
    pub solver_max_iterations: u64,
    /// `perception` (`planes` or `paper-axes`).
    pub perception: Option<String>,
    /// `tunnel.width_m`.
    pub tunnel_width_m: Option<f64>,
    /// `tunnel.free_width_m`: narrowest free width.
    pub free_width_m: Option<f64>,
    /// `tunnel.blockage`: `none`, `partial`, `full`.
    pub blockage: Option<String>,
    /// `tunnel.passable`: passable with `d_s`.
    pub passable: Option<bool>,
    /// `tunnel.narrowest_at_m`: where along the path the narrowest spot (a blockage) is.
    pub narrowest_at_m: Option<f64>,
    /// `coverage.path_length_m`.
    pub path_length_m: Option<f64>,
    /// `min_wall_clearance_m`.
    pub min_wall_clearance_m: Option<f64>,
    /// `solver_cpu_us.p999` and `.max` (thread CPU time of a step), us.
    pub step_cpu_us: Option<[f64; 2]>,
    /// `solver_us.p999` (wall time of a step), us.
    pub step_wall_p999_us: Option<f64>,
}

fn num(v: &Value, path: &[&str]) -> Option<f64> {
    path.iter().try_fold(v, |v, k| v.get(k)).and_then(Value::as_f64)
}

impl FaultColumns {
    /// The columns of one parsed `metrics.json`.
    pub fn from_json(root: &Value) -> Self {
        let mix = root.get("fault_mix");
        let tunnel = root.get("tunnel");
        let text =
            |v: Option<&Value>, k: &str| v.and_then(|v| v.get(k)).and_then(Value::as_str).map(String::from);
        FaultColumns {
            mode: text(mix, "mode"),
            families: mix
                .and_then(|m| m.get("families"))
                .and_then(Value::as_array)
                .map(|a| a.iter().filter_map(Value::as_str).map(String::from).collect())
                .unwrap_or_default(),
            keys: mix
                .and_then(|m| m.get("keys"))
                .map(|k| k.to_string())
                .unwrap_or_default(),
            thrust_mismatch: num(root, &["fault_mix", "keys", "plant", "thrust_mismatch"]).unwrap_or(1.0),
            solver_max_iterations: mix
                .and_then(|m| m.pointer("/keys/faults/solver_max_iterations"))
                .and_then(Value::as_u64)
                .unwrap_or(0),
            perception: root.get("perception").and_then(Value::as_str).map(String::from),
            tunnel_width_m: num(root, &["tunnel", "width_m"]),
            free_width_m: num(root, &["tunnel", "free_width_m"]),
            blockage: text(tunnel, "blockage"),
            passable: tunnel.and_then(|t| t.get("passable")).and_then(Value::as_bool),
            narrowest_at_m: num(root, &["tunnel", "narrowest_at_m"]),
            path_length_m: num(root, &["coverage", "path_length_m"]),
            min_wall_clearance_m: num(root, &["min_wall_clearance_m"]),
            step_cpu_us: num(root, &["solver_cpu_us", "p999"])
                .zip(num(root, &["solver_cpu_us", "max"]))
                .map(|(a, b)| [a, b]),
            step_wall_p999_us: num(root, &["solver_us", "p999"]),
        }
    }
}

impl CampaignRow {
    /// Why the run is not clean (module docs), empty for a clean run.
    pub fn fault_failures(&self) -> Vec<String> {
        let mut why = Vec::new();
        if self.collided {
            why.push(match self.first_collision_s {
                Some(t) => format!("collision at {t:.1} s"),
                None => "collision".into(),
            });
        }
        if let (Some(w), Some(d)) = (self.fault.min_wall_clearance_m, self.safety_distance_m) {
            if w < d - WALL_TOLERANCE_M {
                why.push(format!("wall clearance {w:.3} m < d_s - {WALL_TOLERANCE_M}"));
            }
        }
        if self.end_reason != "mission_done" {
            let cov = self
                .path_coverage
                .map(|c| format!(", coverage {:.0}%", 100.0 * c))
                .unwrap_or_default();
            why.push(format!("mission not done (ended `{}`{cov})", self.end_reason));
        }
        why
    }

    /// The faults of the run's mix that are documented limits (module docs, "Suspects");
    /// empty when none is in the mix.
    pub fn suspects(&self) -> Vec<String> {
        let f = &self.fault;
        let mut s = Vec::new();
        if f.solver_max_iterations > 0 && f.solver_max_iterations <= SUSPECT_SOLVER_ITERATIONS {
            s.push(format!("solver {} iterations", f.solver_max_iterations));
        }
        for family in ["dark-floor", "wet-patches"] {
            if f.families.iter().any(|g| g == family) {
                s.push(family.to_string());
            }
        }
        s
    }

    /// Whether the world is passable with `d_s` as far as the run got (a world without
    /// `tunnel`, e.g. a mesh, is taken as passable): a tunnel whose narrowest spot is a
    /// blockage counts as passable for a run that ended more than [`APPROACH_M`] before it
    /// (path coverage x path length), since its failure cannot be that blockage.
    pub fn passable(&self) -> bool {
        if self.fault.passable != Some(false) {
            return true;
        }
        match (
            self.fault.narrowest_at_m,
            self.path_coverage,
            self.fault.path_length_m,
        ) {
            (Some(at), Some(c), Some(len)) => c * len < at - APPROACH_M,
            _ => false,
        }
    }

    /// The tunnel family of the fault tables.
    pub fn tunnel_family(&self) -> String {
        if !self.passable() {
            return if self.fault.blockage.as_deref() == Some("full") {
                "random, full blockage (impassable)".into()
            } else {
                "random, narrower than 2 d_s + 0.2 m (impassable)".into()
            };
        }
        if self.fault.passable == Some(false) {
            return "random, impassable, failed before the narrowing".into();
        }
        if self.fault.blockage.as_deref() == Some("partial") {
            return "random, partial blockage".into();
        }
        match self.fault.tunnel_width_m {
            Some(w) if self.family() == "random tunnels" && w < 3.5 => "random, 2.5-3.5 m wide".into(),
            Some(_) if self.family() == "random tunnels" => "random, 3.5-6 m wide".into(),
            _ => self.family(),
        }
    }
}

/// Whether the rows carry the fault campaign's fields.
pub fn has_fault_columns(rows: &[CampaignRow]) -> bool {
    rows.iter()
        .any(|r| r.fault.mode.is_some() || r.fault.passable.is_some())
}

fn percentiles(v: &[f64]) -> String {
    if v.is_empty() {
        return "-".into();
    }
    format!(
        "{:.3} / {:.3} / {:.3} / {:.3}",
        quantile(v, 0.0),
        quantile(v, 0.01),
        quantile(v, 0.05),
        quantile(v, 0.5)
    )
}

fn table_line(s: &mut String, name: &str, members: &[&CampaignRow]) {
    let n = members.len();
    let clean = members.iter().filter(|r| r.fault_failures().is_empty()).count();
    let collisions = members.iter().filter(|r| r.collided).count();
    let close = members
        .iter()
        .filter(|r| r.fault_failures().iter().any(|w| w.starts_with("wall clearance")))
        .count();
    let undone = members.iter().filter(|r| r.end_reason != "mission_done").count();
    let walls: Vec<f64> = members
        .iter()
        .filter_map(|r| r.fault.min_wall_clearance_m)
        .collect();
    let _ = writeln!(
        s,
        "| {name} | {n} | {clean}/{n} ({:.1}%) | {collisions} | {close} | {undone} | {} |",
        100.0 * clean as f64 / n.max(1) as f64,
        percentiles(&walls)
    );
}

const TABLE_HEAD: &str = "| runs | clean | collisions | wall clearance < d_s - 0.1 | mission not done \
    | wall clearance p0 / p1 / p5 / p50 [m] |\n";

/// The fault campaign's sections of `campaign.md` (module docs).
pub fn fault_markdown(rows: &[CampaignRow]) -> String {
    let mut s = String::from("\n## Fault campaign\n\n");
    let count = |m: &str| rows.iter().filter(|r| r.fault.mode.as_deref() == Some(m)).count();
    let d_s = rows.iter().filter_map(|r| r.safety_distance_m).reduce(f64::min);
    let mut perceptions: Vec<&str> = rows
        .iter()
        .filter_map(|r| r.fault.perception.as_deref())
        .collect();
    perceptions.sort_unstable();
    perceptions.dedup();
    let _ =
        writeln!(
        s,
        "{} runs: {} with a random fault mix, {} with the issue's mix, {} without faults; perception {}; \
         d_s = {}. Clean = no collision, wall clearance (walls and roof, never the floor) >= d_s - \
         {WALL_TOLERANCE_M} m, mission done. Impassable = narrowest free width (walls less roughness, \
         blockage gaps) below 2 d_s + 0.2 m.\n",
        rows.len(),
        count("random"),
        count("issue-mix"),
        count("none"),
        if perceptions.is_empty() { "-".into() } else { perceptions.join(", ") },
        d_s.map(|d| format!("{d:.2} m")).unwrap_or_else(|| "-".into()),
    );
    s.push_str("### By tunnel family\n\n| tunnel family ");
    s.push_str(TABLE_HEAD);
    s.push_str("|---|---:|---:|---:|---:|---:|---:|\n");
    let mut families: Vec<String> = rows.iter().map(CampaignRow::tunnel_family).collect();
    families.sort();
    families.dedup();
    for f in &families {
        let members: Vec<&CampaignRow> = rows.iter().filter(|r| &r.tunnel_family() == f).collect();
        table_line(&mut s, f, &members);
    }
    let passable: Vec<&CampaignRow> = rows.iter().filter(|r| r.passable()).collect();
    table_line(&mut s, "**all passable**", &passable);
    let unsuspected: Vec<&CampaignRow> = passable
        .iter()
        .copied()
        .filter(|r| r.suspects().is_empty())
        .collect();
    table_line(&mut s, "all passable, no suspect fault in the mix", &unsuspected);
    s.push_str(
        "\n### By fault family (passable worlds; a run counts in every family of its mix)\n\n| fault family ",
    );
    s.push_str(TABLE_HEAD);
    s.push_str("|---|---:|---:|---:|---:|---:|---:|\n");
    let mut fams: Vec<&str> = passable
        .iter()
        .flat_map(|r| r.fault.families.iter().map(String::as_str))
        .collect();
    fams.sort_unstable();
    fams.dedup();
    let none: Vec<&CampaignRow> = passable
        .iter()
        .copied()
        .filter(|r| r.fault.families.is_empty())
        .collect();
    if !none.is_empty() {
        table_line(&mut s, "(no fault)", &none);
    }
    for f in fams {
        let members: Vec<&CampaignRow> = passable
            .iter()
            .copied()
            .filter(|r| r.fault.families.iter().any(|g| g == f))
            .collect();
        table_line(&mut s, f, &members);
    }
    let cpu: Vec<[f64; 2]> = rows.iter().filter_map(|r| r.fault.step_cpu_us).collect();
    let wall: Vec<f64> = rows.iter().filter_map(|r| r.fault.step_wall_p999_us).collect();
    if !cpu.is_empty() {
        let p999: Vec<f64> = cpu.iter().map(|c| c[0]).collect();
        let max = cpu.iter().map(|c| c[1]).fold(f64::NEG_INFINITY, f64::max);
        let wall_max = rows
            .iter()
            .map(|r| r.solver_us[2])
            .fold(f64::NEG_INFINITY, f64::max);
        let _ = writeln!(
            s,
            "\n### Step time (`Navigator::step`)\n\nThread CPU time: p99.9 median over runs {:.0} us, worst run {:.0} us; \
             max over all steps {max:.0} us. Wall time (includes preemption on a shared machine): p99.9 worst \
             run {:.0} us, max {wall_max:.0} us. ({} runs)",
            quantile(&p999, 0.5),
            quantile(&p999, 1.0),
            if wall.is_empty() { f64::NAN } else { quantile(&wall, 1.0) },
            cpu.len()
        );
    }
    let failed: Vec<&CampaignRow> = rows.iter().filter(|r| !r.fault_failures().is_empty()).collect();
    let _ = writeln!(
        s,
        "\n### Every failure ({}: {} in passable worlds, {} of them with no suspect fault, listed first)\n\n\
         Suspects (documented limits): solver <= {SUSPECT_SOLVER_ITERATIONS} iterations, dark floor, wet patches \
         (`crates/subt-report/src/campaign/faults.rs`). \
         Replay one: `subt sim --scenario RUN/scenario.toml --out DIR`.\n",
        failed.len(),
        failed.iter().filter(|r| r.passable()).count(),
        failed.iter().filter(|r| r.passable() && r.suspects().is_empty()).count(),
    );
    if failed.is_empty() {
        s.push_str("None.\n");
    }
    let mut sorted = failed;
    sorted.sort_by_key(|r| (!r.passable(), !r.suspects().is_empty(), r.run_dir.clone()));
    for r in sorted {
        let tunnel = match (r.fault.tunnel_width_m, r.fault.free_width_m) {
            (Some(w), Some(f)) => format!(
                "; {w:.2} m wide, free {f:.2} m, blockage {}{}",
                r.fault.blockage.as_deref().unwrap_or("-"),
                if r.passable() { "" } else { ", IMPASSABLE" }
            ),
            _ => String::new(),
        };
        let faults = if r.fault.families.is_empty() {
            "no fault".to_string()
        } else {
            format!("{} `{}`", r.fault.families.join(", "), r.fault.keys)
        };
        let suspects = r.suspects();
        let suspects = if suspects.is_empty() {
            "**no suspect**".to_string()
        } else {
            format!("suspect: {}", suspects.join(", "))
        };
        let _ = writeln!(
            s,
            "- `{}` ({}, seed {}): {}{tunnel}; {suspects}; faults: {faults}",
            r.run_dir.display(),
            r.world,
            r.seed,
            r.fault_failures().join("; ")
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn row(extra: serde_json::Value) -> CampaignRow {
        let mut v = serde_json::json!({
            "scenario": "random_tunnel", "world": "random_tunnel_001", "seed": 1,
            "collided": false, "min_clearance_m": 0.9, "min_wall_clearance_m": 0.95,
            "safety_distance_m": 1.0, "path_coverage": 0.99, "end_reason": "mission_done",
            "solver_us": { "median": 100.0, "p99": 200.0, "p999": 300.0, "max": 400.0 },
            "solver_cpu_us": { "median": 90.0, "p99": 190.0, "p999": 290.0, "max": 390.0 },
            "budget_misses": 0, "coverage": { "path_length_m": 100.0 },
            "fault_mix": { "mode": "random", "families": ["gusts"], "keys": { "plant": { "wind": { "gust_std_mps": 0.3 } } } },
            "tunnel": { "width_m": 3.0, "free_width_m": 2.8, "blockage": "none", "passable": true, "narrowest_at_m": null },
        });
        for (k, x) in extra.as_object().unwrap() {
            v[k] = x.clone();
        }
        CampaignRow::from_json(Path::new("runs/x/metrics.json"), &v, Some(true)).unwrap()
    }

    #[test]
    fn clean_runs_failures_and_suspects() {
        let clean = row(serde_json::json!({}));
        assert!(clean.fault_failures().is_empty());
        assert!(clean.suspects().is_empty());
        assert_eq!(clean.fault.step_cpu_us, Some([290.0, 390.0]));
        assert_eq!(clean.tunnel_family(), "random, 2.5-3.5 m wide");
        let close = row(serde_json::json!({ "min_wall_clearance_m": 0.85 }));
        assert_eq!(close.fault_failures().len(), 1, "{:?}", close.fault_failures());
        let thrust = row(serde_json::json!({
            "end_reason": "duration",
            "fault_mix": { "mode": "random", "families": ["thrust-mismatch", "solver-budget"],
                "keys": { "plant": { "thrust_mismatch": 0.85 }, "faults": { "solver_max_iterations": 2 } } },
        }));
        // the thrust estimate answers a mismatch: only the capped solver is a documented limit
        assert_eq!(thrust.suspects(), vec!["solver 2 iterations"]);
        assert!(thrust.fault_failures()[0].contains("mission not done"));
    }

    #[test]
    fn an_impassable_tunnel_counts_only_for_runs_that_reached_its_narrowing() {
        let blocked = |coverage: f64| {
            row(serde_json::json!({
                "path_coverage": coverage, "end_reason": "duration",
                "tunnel": { "width_m": 4.0, "free_width_m": 0.0, "blockage": "full", "passable": false, "narrowest_at_m": 60.0 },
            }))
        };
        assert!(!blocked(0.57).passable());
        assert_eq!(
            blocked(0.57).tunnel_family(),
            "random, full blockage (impassable)"
        );
        assert!(blocked(0.2).passable());
        assert_eq!(
            blocked(0.2).tunnel_family(),
            "random, impassable, failed before the narrowing"
        );
        let md = fault_markdown(&[blocked(0.57), row(serde_json::json!({}))]);
        assert!(md.contains("| **all passable** | 1 | 1/1 (100.0%)"), "{md}");
    }
}
