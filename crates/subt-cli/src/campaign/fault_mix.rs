//! Fault mixes of `subt campaign --faults none|random|issue-mix`.
//!
//! A mix is a set of scenario keys (`crates/subt-sim/README.md`, "Faults") laid over a
//! job's scenario: `[sensors.*]`, `[plant]` and `[faults]` overrides, kept as one TOML table so
//! that the mix is data (written into `metrics.json` `fault_mix`, and into the run's
//! `scenario.toml` with the rest of the scenario, which `subt sim --scenario` flies bitwise the
//! same).
//!
//! - `none`: no fault (the scenario's own keys).
//! - `issue-mix`: issue 11's fixed mix: 20 % lidar dropouts, 10 % lidar bursts, 0.1 s lidar
//!   latency, 30 % optical-flow dropouts, thrust x1.15, gusts of 0.5 m/s.
//! - `random`: each family of [`FAMILIES`] is in the mix with probability [`P_FAMILY`] (at least
//!   one is), with a magnitude uniform in the range the table gives. The draw is seeded by the
//!   job's seed on a stream of its own ([`FAULT_MIX_STREAM`] xor an FNV-1a hash of the job's
//!   scenario directory name, e.g. `random_tunnel_007`): every tunnel x seed gets its own mix,
//!   the same on every machine and every rerun, and the same for every controller of the job.
//!   Times (`at_s`) are fractions of the run's duration.
//!
//! | family | keys | range |
//! | --- | --- | --- |
//! | `lidar-dropouts` | `sensors.lidar.dropout_probability` | 0.02-0.3 |
//! | `lidar-bursts` | `sensors.lidar.burst_probability`, `burst_width_deg` | 0.02-0.2, 10-40 deg |
//! | `wet-patches` | `sensors.lidar.wet_patch_count`, `wet_patch_radius_m` | 1-10, 0.5-1.5 m |
//! | `lidar-outage` | `sensors.lidar.outage` | at 5-60 % of the duration, 0.2-2 s |
//! | `lidar-spikes` | `sensors.lidar.spike_probability` | 0.001-0.01 |
//! | `rangefinder-spikes` | `sensors.range_{up,down}.spike_probability` | 0.001-0.01 each |
//! | `imu-bias-step` | `sensors.imu.bias_steps` | at 5-60 %, gyro z +-0.02 rad/s, accel x, y +-0.2 m/s^2 |
//! | `gyro-spike` | `sensors.imu.gyro_spikes` | at 5-60 %, 0.05-0.3 s, yaw rate +-(0.2-1) rad/s |
//! | `flow-dropouts` | `sensors.flow.dropout_probability` | 0.05-0.4 |
//! | `dark-floor` | `sensors.flow.dark_floor_patch_count`, `dark_floor_patch_radius_m` | 1-5, 0.5-2 m |
//! | `latency` | `sensors.{lidar,imu,flow,range_down,range_up}.latency_s` (one of them) | 0.02-0.15 s |
//! | `gusts` | `plant.wind.gust_std_mps` | 0.1-0.8 m/s |
//! | `thrust-mismatch` | `plant.thrust_mismatch` | 0.7-1.3 |
//! | `drag-mismatch` | `plant.drag_mismatch` | 0.7-1.3 |
//! | `attitude-mismatch` | `plant.attitude_time_constant_mismatch` | 0.7-1.3 |
//! | `solver-budget` | `faults.solver_max_iterations` | 2-10 (deterministic, not the wall clock) |
//! | `period-jitter` | `faults.control_period_jitter_s`, `control_period_jitter` | 0.1-0.4 Ts, uniform or normal |

use anyhow::Context;
use subt_sim::rng::SimRng;
use subt_sim::runner::{merge_onto, Scenario};
use toml::{Table, Value};

/// `--faults`: which fault mix every job flies.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultMode {
    /// No fault beyond the scenario's own keys.
    None,
    /// A random mix per job, drawn from its seed (module docs).
    Random,
    /// Issue 11's fixed mix.
    IssueMix,
}

impl FaultMode {
    /// The name written into `metrics.json` (`none`, `random`, `issue-mix`).
    pub fn as_str(self) -> &'static str {
        match self {
            FaultMode::None => "none",
            FaultMode::Random => "random",
            FaultMode::IssueMix => "issue-mix",
        }
    }
}

/// Stream of the random mixes ("FMIX").
pub const FAULT_MIX_STREAM: u64 = 0x464D_4958;

/// Probability that a family is in a random mix.
pub const P_FAMILY: f64 = 0.25;

/// The families of a random mix, in draw order.
pub const FAMILIES: [&str; 17] = [
    "lidar-dropouts",
    "lidar-bursts",
    "wet-patches",
    "lidar-outage",
    "lidar-spikes",
    "rangefinder-spikes",
    "imu-bias-step",
    "gyro-spike",
    "flow-dropouts",
    "dark-floor",
    "latency",
    "gusts",
    "thrust-mismatch",
    "drag-mismatch",
    "attitude-mismatch",
    "solver-budget",
    "period-jitter",
];

/// One job's faults: the mode, the families in it and the scenario keys they set.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultMix {
    /// `none`, `random` or `issue-mix`.
    pub mode: FaultMode,
    /// The families in the mix (`issue-mix` for the fixed mix; empty for none).
    pub families: Vec<String>,
    /// The keys, as a scenario file's tables (`sensors`, `plant`, `faults`).
    pub overrides: Table,
}

fn fnv1a(text: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// `value` rounded to 4 decimals (readable TOML; the rounded value is what flies).
fn r4(value: f64) -> Value {
    Value::Float((value * 1e4).round() / 1e4)
}

/// Sets `path` (dotted) in `table`, creating the tables on the way.
fn set(table: &mut Table, path: &str, value: Value) {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop().unwrap_or(path);
    let mut t = table;
    for p in parts {
        t = t
            .entry(p.to_string())
            .or_insert_with(|| Value::Table(Table::new()))
            .as_table_mut()
            .expect("fault-mix paths only nest tables");
    }
    t.insert(last.to_string(), value);
}

fn inline(pairs: &[(&str, Value)]) -> Value {
    Value::Table(pairs.iter().map(|(k, v)| (k.to_string(), v.clone())).collect())
}

fn triple(v: [f64; 3]) -> Value {
    Value::Array(v.iter().map(|x| r4(*x)).collect())
}

impl FaultMix {
    /// The mix of `mode` for the job `(scenario_key, seed)` whose run lasts `duration_s` and
    /// whose control period is `ts_s`.
    pub fn draw(mode: FaultMode, scenario_key: &str, seed: u64, duration_s: f64, ts_s: f64) -> Self {
        match mode {
            FaultMode::None => FaultMix {
                mode,
                families: Vec::new(),
                overrides: Table::new(),
            },
            FaultMode::IssueMix => Self::issue_mix(),
            FaultMode::Random => Self::random(scenario_key, seed, duration_s, ts_s),
        }
    }

    /// Issue 11's fixed mix.
    pub fn issue_mix() -> Self {
        let mut t = Table::new();
        set(&mut t, "sensors.lidar.dropout_probability", Value::Float(0.2));
        set(&mut t, "sensors.lidar.burst_probability", Value::Float(0.1));
        set(&mut t, "sensors.lidar.latency_s", Value::Float(0.1));
        set(&mut t, "sensors.flow.dropout_probability", Value::Float(0.3));
        set(&mut t, "plant.thrust_mismatch", Value::Float(1.15));
        set(&mut t, "plant.wind.gust_std_mps", Value::Float(0.5));
        FaultMix {
            mode: FaultMode::IssueMix,
            families: vec!["issue-mix".into()],
            overrides: t,
        }
    }

    fn random(scenario_key: &str, seed: u64, duration_s: f64, ts_s: f64) -> Self {
        let mut rng = SimRng::new(seed, FAULT_MIX_STREAM ^ fnv1a(scenario_key));
        let mut chosen: Vec<usize> = (0..FAMILIES.len()).filter(|_| rng.chance(P_FAMILY)).collect();
        if chosen.is_empty() {
            chosen.push(((rng.uniform() * FAMILIES.len() as f64) as usize).min(FAMILIES.len() - 1));
        }
        let mut t = Table::new();
        for &k in &chosen {
            add_family(&mut t, FAMILIES[k], &mut rng, duration_s, ts_s);
        }
        FaultMix {
            mode: FaultMode::Random,
            families: chosen.iter().map(|&k| FAMILIES[k].to_string()).collect(),
            overrides: t,
        }
    }

    /// Lays the mix over `scenario` (its sensors, plant and loop faults; the solver caps go
    /// into the controller's settings as when a scenario file is read) and validates it.
    pub fn apply(&self, scenario: &mut Scenario) -> anyhow::Result<()> {
        let empty = Table::new();
        let section = |name: &str| {
            self.overrides
                .get(name)
                .and_then(Value::as_table)
                .unwrap_or(&empty)
        };
        scenario.sensors = merge_onto(&scenario.sensors, section("sensors"), "sensors", "--faults")?;
        scenario.plant = merge_onto(&scenario.plant, section("plant"), "plant", "--faults")?;
        scenario.faults = merge_onto(&scenario.faults, section("faults"), "faults", "--faults")?;
        scenario
            .faults
            .apply_to_solver(&mut scenario.controller, &mut scenario.run);
        scenario
            .validate("--faults")
            .with_context(|| format!("fault mix {:?}", self.families))?;
        Ok(())
    }

    /// `metrics.json` `fault_mix`: `{ mode, families, keys }` (`keys`: the overrides).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "mode": self.mode.as_str(),
            "families": self.families,
            "keys": serde_json::to_value(&self.overrides).unwrap_or(serde_json::Value::Null),
        })
    }
}

/// Adds one family's keys with magnitudes drawn from `rng` (module docs' table).
fn add_family(t: &mut Table, family: &str, rng: &mut SimRng, duration_s: f64, ts_s: f64) {
    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
    match family {
        "lidar-dropouts" => set(t, "sensors.lidar.dropout_probability", r4(u(0.02, 0.3))),
        "lidar-bursts" => {
            set(t, "sensors.lidar.burst_probability", r4(u(0.02, 0.2)));
            set(t, "sensors.lidar.burst_width_deg", r4(u(10.0, 40.0)));
        }
        "wet-patches" => {
            set(
                t,
                "sensors.lidar.wet_patch_count",
                Value::Integer(u(1.0, 11.0).floor() as i64),
            );
            set(t, "sensors.lidar.wet_patch_radius_m", r4(u(0.5, 1.5)));
        }
        "lidar-outage" => {
            let at = u(0.05, 0.6) * duration_s;
            let d = u(0.2, 2.0);
            let outage = inline(&[("at_s", r4(at)), ("duration_s", r4(d))]);
            set(t, "sensors.lidar.outage", Value::Array(vec![outage]));
        }
        "lidar-spikes" => set(t, "sensors.lidar.spike_probability", r4(u(0.001, 0.01))),
        "rangefinder-spikes" => {
            set(t, "sensors.range_up.spike_probability", r4(u(0.001, 0.01)));
            set(t, "sensors.range_down.spike_probability", r4(u(0.001, 0.01)));
        }
        "imu-bias-step" => {
            let at = u(0.05, 0.6) * duration_s;
            let gyro = [0.0, 0.0, u(-0.02, 0.02)];
            let accel = [u(-0.2, 0.2), u(-0.2, 0.2), 0.0];
            let step = inline(&[
                ("at_s", r4(at)),
                ("gyro_rps", triple(gyro)),
                ("accel_mps2", triple(accel)),
            ]);
            set(t, "sensors.imu.bias_steps", Value::Array(vec![step]));
        }
        "gyro-spike" => {
            let at = u(0.05, 0.6) * duration_s;
            let d = u(0.05, 0.3);
            let sign = if u(0.0, 1.0) < 0.5 { -1.0 } else { 1.0 };
            let rate = [0.0, 0.0, sign * u(0.2, 1.0)];
            let spike = inline(&[
                ("at_s", r4(at)),
                ("duration_s", r4(d)),
                ("rate_rps", triple(rate)),
            ]);
            set(t, "sensors.imu.gyro_spikes", Value::Array(vec![spike]));
        }
        "flow-dropouts" => set(t, "sensors.flow.dropout_probability", r4(u(0.05, 0.4))),
        "dark-floor" => {
            set(
                t,
                "sensors.flow.dark_floor_patch_count",
                Value::Integer(u(1.0, 6.0).floor() as i64),
            );
            set(t, "sensors.flow.dark_floor_patch_radius_m", r4(u(0.5, 2.0)));
        }
        "latency" => {
            let sensors = ["lidar", "imu", "flow", "range_down", "range_up"];
            let k = (u(0.0, sensors.len() as f64) as usize).min(sensors.len() - 1);
            set(t, &format!("sensors.{}.latency_s", sensors[k]), r4(u(0.02, 0.15)));
        }
        "gusts" => set(t, "plant.wind.gust_std_mps", r4(u(0.1, 0.8))),
        "thrust-mismatch" => set(t, "plant.thrust_mismatch", r4(u(0.7, 1.3))),
        "drag-mismatch" => set(t, "plant.drag_mismatch", r4(u(0.7, 1.3))),
        "attitude-mismatch" => set(t, "plant.attitude_time_constant_mismatch", r4(u(0.7, 1.3))),
        "solver-budget" => set(
            t,
            "faults.solver_max_iterations",
            Value::Integer(u(2.0, 11.0).floor() as i64),
        ),
        "period-jitter" => {
            let j = (u(0.1, 0.4) * ts_s * 1e5).round() / 1e5;
            set(t, "faults.control_period_jitter_s", Value::Float(j));
            let dist = if u(0.0, 1.0) < 0.5 { "uniform" } else { "normal" };
            set(t, "faults.control_period_jitter", Value::String(dist.into()));
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_mixes_repeat_per_job_and_differ_between_jobs() {
        let a = FaultMix::draw(FaultMode::Random, "random_tunnel_001", 1, 300.0, 0.05);
        let b = FaultMix::draw(FaultMode::Random, "random_tunnel_001", 1, 300.0, 0.05);
        assert_eq!(a, b);
        assert!(!a.families.is_empty());
        let mut distinct = 0;
        for seed in 1..40 {
            let c = FaultMix::draw(FaultMode::Random, "random_tunnel_002", seed, 300.0, 0.05);
            distinct += usize::from(c != a);
            assert!(!c.families.is_empty());
        }
        assert!(distinct >= 38, "{distinct}");
    }

    #[test]
    fn every_family_is_drawn_and_none_is_empty() {
        let mut seen = std::collections::BTreeSet::new();
        for seed in 1..200 {
            let m = FaultMix::draw(FaultMode::Random, "x", seed, 100.0, 0.05);
            for f in &m.families {
                seen.insert(f.clone());
            }
            assert!(!m.overrides.is_empty(), "{:?}", m.families);
        }
        assert_eq!(seen.len(), FAMILIES.len(), "{seen:?}");
        assert!(FaultMix::draw(FaultMode::None, "x", 1, 100.0, 0.05)
            .overrides
            .is_empty());
    }
}
