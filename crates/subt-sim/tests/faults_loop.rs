//! The loop's faults (`[faults]`: control-period jitter, solver caps), every fault off by
//! default (the unfaulted run bitwise), fault keys validated by name, the fault-mix scenario,
//! and the README's Faults table against the real keys (`crates/subt-sim/README.md`,
//! "Faults"). Seconds.

use std::path::Path;

use subt_core::Settings;
use subt_sim::runner::{ClosedLoop, RunOutcome, Scenario};

const SHORT_FLIGHT: &str = r#"
[world.tunnel]
cross_section = { shape = "rectangular", width_m = 6.0, height_m = 4.0 }
segments = [{ kind = "straight", length_m = 40.0 }]
flight_height_m = 1.0
[start]
position = [2.0, 0.0, 0.0]
[reference]
velocity = [0.5, 0.0]
[run]
duration = 4.0
[controller.solver]
backend = "sqp"
"#;

fn parse(extra: &str) -> Result<Scenario, subt_sim::SimError> {
    let text = format!("{SHORT_FLIGHT}\n{extra}");
    Scenario::from_toml_str(&text, "test", "test.toml", Path::new("."), &Settings::default())
}

fn fly(extra: &str) -> RunOutcome {
    ClosedLoop::new(&parse(extra).unwrap()).unwrap().finish()
}

/// The log without the timing columns.
fn flown(outcome: &RunOutcome) -> Vec<subt_sim::runner::LogRow> {
    outcome
        .rows
        .iter()
        .map(|r| subt_sim::runner::LogRow {
            solve_us: 0.0,
            solve_cpu_us: 0.0,
            ..*r
        })
        .collect()
}

#[test]
fn every_fault_at_its_default_flies_the_unfaulted_run() {
    let plain = fly("");
    let defaults = fly(
        "[faults]\ncontrol_period_jitter_s = 0.0\nsolver_max_iterations = 0\n\
         [plant]\ndrag_mismatch = 1.0\nattitude_time_constant_mismatch = 1.0\n\
         [sensors.lidar]\nspike_probability = 0.0\nwet_patch_count = 0\n\
         [sensors.flow]\ndark_floor_patch_count = 0\n",
    );
    assert_eq!(flown(&plain), flown(&defaults));
    assert_eq!(plain.metrics.faults.faults_injected, 0);
    for (k, row) in plain.rows.iter().enumerate() {
        assert_eq!(row.t_s, k as f64 * 0.05);
    }
}

#[test]
fn a_jittered_control_period_moves_the_step_times() {
    let extra = "[faults]\ncontrol_period_jitter_s = 0.01\ncontrol_period_jitter = \"normal\"\n";
    let a = fly(extra);
    assert_eq!(flown(&a), flown(&fly(extra)), "seeded: the same run twice");
    let periods: Vec<f64> = a.rows.windows(2).map(|w| w[1].t_s - w[0].t_s).collect();
    assert!(periods.iter().all(|p| (0.02 - 1e-9..=0.08 + 1e-9).contains(p)));
    let off = periods.iter().filter(|p| (*p - 0.05).abs() > 0.005).count();
    assert!(
        off > periods.len() / 3,
        "{off} of {} periods more than 5 ms off",
        periods.len()
    );
    let c = a.metrics.faults.control_period;
    assert_eq!(c.jittered_steps as usize, a.rows.len());
    assert!(c.min_period_s < 0.045 && c.max_period_s > 0.055, "{c:?}");
    let e = parse("[faults]\ncontrol_period_jitter_s = 0.03\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("faults.control_period_jitter_s"), "{e}");
}

#[test]
fn a_solver_given_too_little_time() {
    let capped = parse("[faults]\nsolver_max_iterations = 1\n").unwrap();
    assert_eq!(capped.controller.solver.sqp.max_iterations, 1);
    assert!(!capped.run.wall_clock_budget, "an iteration cap is deterministic");
    let plain = fly("");
    let short = fly("[faults]\nsolver_max_iterations = 1\n");
    let not_converged = |o: &RunOutcome| o.metrics.solver_status.not_converged;
    assert!(
        not_converged(&short) > not_converged(&plain) + 10,
        "{} vs {}",
        not_converged(&short),
        not_converged(&plain)
    );
    let timed = parse("[faults]\nsolver_max_time_us = 200\n").unwrap();
    assert_eq!(timed.controller.solver.sqp.max_time_us, 200);
    assert!(timed.run.wall_clock_budget);
    let again = Scenario::from_toml_str(
        &timed.to_toml_string().unwrap(),
        "again",
        "again.toml",
        Path::new("."),
        &Settings::default(),
    )
    .unwrap();
    assert_eq!(
        again.controller, timed.controller,
        "the effective file reads back the same"
    );
    let e = parse("[faults]\nsolver_max_iterations = 2000000\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("faults.solver_max_iterations"), "{e}");
}

#[test]
fn bad_fault_keys_are_errors_that_name_them() {
    for (extra, key) in [
        (
            "[sensors.lidar]\nspike_probability = 1.5\n",
            "sensors.lidar.spike_probability",
        ),
        (
            "[sensors.lidar]\nwet_patches = [{ center_m = [0.0, 0.0, 0.0], radius_m = 0.0 }]\n",
            "sensors.lidar.wet_patches[0].radius_m",
        ),
        (
            "[sensors.range_up]\nspike_short_fraction = -0.1\n",
            "sensors.range_up.spike_short_fraction",
        ),
        (
            "[sensors.imu]\ngyro_spikes = [{ at_s = 1.0, duration_s = 0.0, rate_rps = [0.0, 0.0, 1.0] }]\n",
            "sensors.imu.gyro_spikes[0].duration_s",
        ),
        (
            "[sensors.imu]\nbias_steps = [{ at_s = -1.0 }]\n",
            "sensors.imu.bias_steps[0].at_s",
        ),
        (
            "[sensors.flow]\ndark_floor_patch_radius_m = 0.0\n",
            "sensors.flow.dark_floor_patch_radius_m",
        ),
        ("[plant]\ndrag_mismatch = 3.0\n", "plant.drag_mismatch"),
        ("[faults]\nsolver_budget = 3\n", "solver_budget"),
    ] {
        let e = parse(extra).unwrap_err().to_string();
        assert!(e.contains(key), "{extra}: {e}");
    }
}

#[test]
fn the_fault_mix_scenario_injects_every_fault_it_lists() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/faults/fault_mix_s_tunnel.toml");
    let mut scenario = Scenario::from_file(&path).unwrap();
    scenario.run.duration = 43.0; // past the yaw spike at 42 s
    let m = ClosedLoop::new(&scenario).unwrap().finish().metrics;
    let f = m.faults;
    assert!(
        f.sensors.lidar.dropout_beams > 0 && f.sensors.lidar.bursts > 0,
        "{f:?}"
    );
    assert!(f.sensors.flow.dropouts > 0, "{f:?}");
    assert!(f.sensors.imu.gyro_spike_samples > 0, "{f:?}");
    assert!(f.faults_injected >= f.sensors.lidar.dropout_beams + f.sensors.imu.gyro_spike_samples);
}

/// The dotted keys of a TOML table (`sensors.lidar.spike_probability`, ...).
fn dotted_keys(prefix: &str, table: &toml::Table, out: &mut Vec<String>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        if let toml::Value::Table(t) = v {
            dotted_keys(&key, t, out);
        }
        out.push(key);
    }
}

#[test]
fn the_readme_faults_table_names_real_keys() {
    let readme = include_str!("../README.md");
    let section = readme.split("## Faults").nth(1).expect("README section");
    let section = section.split("\n## ").next().unwrap();
    let every_list = "[sensors.lidar]\nwet_patches = [{ center_m = [0.0, 0.0, 0.0], radius_m = 1.0 }]\n\
                      outage = [{ at_s = 1.0, duration_s = 1.0 }]\n\
                      [sensors.imu]\nbias_steps = [{ at_s = 1.0 }]\n\
                      gyro_spikes = [{ at_s = 1.0, duration_s = 1.0, rate_rps = [0.0, 0.0, 1.0] }]\n\
                      [sensors.flow]\ndark_floor = [{ center_m = [0.0, 0.0], radius_m = 1.0 }]\n";
    let effective: toml::Table =
        toml::from_str(&parse(every_list).unwrap().to_toml_string().unwrap()).unwrap();
    let mut keys = Vec::new();
    dotted_keys("", &effective, &mut keys);
    let mut checked = 0;
    for row in section
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| fault") && !l.starts_with("| ---"))
    {
        let key_cell = row.split(" | ").nth(1).unwrap_or("");
        for token in key_cell.split('`').skip(1).step_by(2) {
            let token = token.split(" =").next().unwrap();
            let is_path = ["sensors.", "plant.", "faults."]
                .iter()
                .any(|p| token.starts_with(p));
            if !is_path || token.contains(['{', '*']) {
                continue;
            }
            assert!(
                keys.iter().any(|k| k == token),
                "README Faults names `{token}`, not a scenario key"
            );
            checked += 1;
        }
    }
    assert!(checked >= 20, "{checked} keys checked");
}
