//! Scenario files and the closed loop's contract: errors that name the key, mesh files
//! relative to the scenario, timed commands, collisions detected and stopping the run,
//! determinism per seed, the OpEn backend in the loop.

use std::path::{Path, PathBuf};

use subt_core::Settings;
use subt_sim::runner::{ClosedLoop, EndReason, Scenario, LOG_COLUMNS};
use subt_sim::world::{write_stl_binary, CrossSection, TunnelSpec};

fn parse(text: &str) -> Result<Scenario, subt_sim::SimError> {
    Scenario::from_toml_str(text, "test", "test.toml", Path::new("."), &Settings::default())
}

const TUNNEL: &str = r#"
[world.tunnel]
cross_section = { shape = "rectangular", width_m = 6.0, height_m = 4.0 }
segments = [{ kind = "straight", length_m = 30.0 }]
flight_height_m = 1.0
[start]
position = [2.0, 0.0, 0.0]
[reference]
altitude = 1.0
velocity = [0.5, 0.0]
[run]
duration = 12.0
[controller.solver]
backend = "sqp"
"#;

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("subt-sim-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn bad_keys_are_named_with_the_file() {
    let cases = [
        (
            "[world]\nbuiltin = \"subt_tunnel_tile_5\"\n[run]\nduratoin = 3.0\n",
            "duratoin",
        ),
        (
            "[world]\nbuiltin = \"subt_tunnel_tile_5\"\n[controller.ocp]\nhorizonn = 3\n",
            "horizonn",
        ),
        (
            "[world]\nbuiltin = \"subt_tunnel_tile_5\"\n[sensors.lidar]\nbeams = 3\n",
            "beams",
        ),
        (
            "[world]\nbuiltin = \"subt_tunnel_tile_5\"\n[plant]\nhover_throttl = 0.4\n",
            "hover_throttl",
        ),
        (
            "[world]\nbuiltin = \"subt_tunnel_tile_5\"\n[[command]]\nat = 1.0\naction = \"fly\"\n",
            "fly",
        ),
        (
            "[world]\nbuiltin = \"subt_tunnel_tile_5\"\n[controller.ocp]\nhorizon = 0\n",
            "ocp.horizon",
        ),
        (
            "[world]\nbuiltin = \"subt_tunnel_tile_5\"\n[run]\nduration = -1.0\n",
            "run.duration",
        ),
        (
            "[world]\nbuiltin = \"subt_tunnel_tile_5\"\nmesh = \"a.stl\"\n",
            "exactly one",
        ),
        ("[start]\nyaw = 0.0\n", "world"),
        (
            "[world]\nbuiltin = \"subt_tunnel_tile_5\"\n[mission]\ncoverage_bin_m = 0.0\n",
            "mission.coverage_bin_m",
        ),
        (
            "[world]\nbuiltin = \"subt_tunnel_tile_5\"\n[sensors]\nnoise = 3\n",
            "sensors.noise",
        ),
    ];
    for (text, key) in cases {
        let err = parse(text).expect_err(text).to_string();
        assert!(err.contains(key), "`{key}` not in: {err}");
        assert!(err.contains("test.toml"), "file not named: {err}");
    }
}

#[test]
fn partial_sections_keep_the_other_defaults() {
    let s = parse(&format!("{TUNNEL}\n[controller.ocp]\nweight_altitude = 3.0\n[sensors]\nnoise = false\n[sensors.lidar]\nrate_hz = 20.0\n[plant]\nthrust_mismatch = 1.1\n")).unwrap();
    assert_eq!(s.controller.ocp.weight_altitude, 3.0);
    assert_eq!(s.controller.ocp.horizon, Settings::default().ocp.horizon);
    assert_eq!(s.sensors.lidar.rate_hz, 20.0);
    assert_eq!(
        s.sensors.lidar.range_noise_std_m, 0.0,
        "noise = false starts from ideal"
    );
    assert_eq!(s.plant.thrust_mismatch, 1.1);
    assert_eq!(s.plant.body_radius_m, 0.3);
}

#[test]
fn a_mesh_file_resolves_against_the_scenario_folder() {
    let dir = scratch_dir("mesh");
    let geometry = TunnelSpec::straight(30.0, CrossSection::rectangular(6.0, 4.0))
        .build()
        .unwrap();
    write_stl_binary(&geometry.mesh, &dir.join("tunnel.stl")).unwrap();
    let scenario = "[world]\nmesh = \"tunnel.stl\"\npath = [[0.0, 0.0, 1.0], [30.0, 0.0, 1.0]]\n\
                    [start]\nposition = [2.0, 0.0, 0.0]\nyaw = 0.0\n[run]\nduration = 30.0\n\
                    [reference]\nvelocity = [0.8, 0.0]\n[controller.solver]\nbackend = \"sqp\"\n";
    std::fs::write(dir.join("s.toml"), scenario).unwrap();
    let s = Scenario::from_file(&dir.join("s.toml")).unwrap();
    assert_eq!(s.name, "s");
    assert_eq!(s.world.mesh.as_deref(), Some(dir.join("tunnel.stl").as_path()));
    let outcome = ClosedLoop::new(&s).unwrap().finish();
    assert!(!outcome.metrics.collided);
    assert!(
        outcome.metrics.path_coverage.unwrap() > 0.5,
        "{:?}",
        outcome.metrics.coverage
    );
    // without [start] a mesh world has no start pose: an error naming the key
    let no_start = scenario.replace("[start]\nposition = [2.0, 0.0, 0.0]\nyaw = 0.0\n", "");
    std::fs::write(dir.join("s2.toml"), no_start).unwrap();
    let s2 = Scenario::from_file(&dir.join("s2.toml")).unwrap();
    let err = ClosedLoop::new(&s2).err().expect("no start pose").to_string();
    assert!(err.contains("start.position"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn runs_are_deterministic_per_seed() {
    let s = parse(TUNNEL).unwrap();
    let a = ClosedLoop::new(&s).unwrap().finish();
    let b = ClosedLoop::new(&s).unwrap().finish();
    assert_eq!(a.rows.len(), b.rows.len());
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        let (mut ra, mut rb) = (*ra, *rb);
        ra.solve_us = 0.0;
        rb.solve_us = 0.0;
        ra.solve_cpu_us = 0.0;
        rb.solve_cpu_us = 0.0;
        assert_eq!(ra, rb);
    }
    let mut other = s.clone();
    other.run.seed = 2;
    let c = ClosedLoop::new(&other).unwrap().finish();
    assert_ne!(
        a.rows[100].estimate, c.rows[100].estimate,
        "another seed, other noise"
    );
}

#[test]
fn a_hover_then_land_command_ends_on_the_floor() {
    let text = format!(
        "{}\n[[command]]\nat = 10.0\naction = \"land\"\n[[command]]\nat = 6.0\naction = \"hover\"\n",
        TUNNEL.replace("duration = 12.0", "duration = 25.0")
    );
    let s = parse(&text).unwrap();
    assert_eq!(s.commands[0].at, 6.0, "commands are sorted");
    let outcome = ClosedLoop::new(&s).unwrap().finish();
    let m = &outcome.metrics;
    assert_eq!(outcome.end_reason, EndReason::MissionDone, "{m:?}");
    assert_eq!(m.final_phase, "landed");
    assert!(!m.collided);
    let at = |t: f64| outcome.rows.iter().find(|r| r.t_s >= t).unwrap();
    assert_eq!(at(7.0).mission_phase, "hover");
    assert!(at(9.9).v_heading_mps[0].abs() < 0.15, "hovering");
    assert!(outcome.rows.last().unwrap().position_world_m[2] < 0.4);
}

#[test]
fn flying_into_a_capped_end_without_safety_distance_collides_and_stops() {
    // d_s = 0 and a capped end: the constraint no longer keeps the body (0.3 m) off the wall.
    let text = TUNNEL
        .replace(
            "flight_height_m = 1.0",
            "flight_height_m = 1.0\nend_capped = true",
        )
        .replace("duration = 12.0", "duration = 60.0")
        .replace("velocity = [0.5, 0.0]", "velocity = [1.5, 0.0]")
        + "[controller.navigator]\nsafety_distance_m = 0.0\n[mission]\ntarget_along_m = 100.0\n";
    let s = parse(&text).unwrap();
    let outcome = ClosedLoop::new(&s).unwrap().finish();
    let m = &outcome.metrics;
    assert!(m.collided, "{m:?}");
    assert_eq!(outcome.end_reason, EndReason::Collision);
    let t = m.first_collision_s.unwrap();
    assert!(
        outcome.rows.last().unwrap().t_s <= t,
        "the run stops at the collision"
    );
    assert!(m.min_clearance_m < 0.35);
    // with continue_after_collision the run goes on
    let mut s = s;
    s.run.continue_after_collision = true;
    s.run.duration = t + 2.0;
    let outcome = ClosedLoop::new(&s).unwrap().finish();
    assert!(outcome.metrics.collided);
    assert_eq!(outcome.end_reason, EndReason::Duration);
}

#[test]
fn the_log_has_the_agreed_columns() {
    let mut s = parse(TUNNEL).unwrap();
    s.run.duration = 1.0;
    let outcome = ClosedLoop::new(&s).unwrap().finish();
    let mut csv = Vec::new();
    subt_sim::runner::write_log_csv(&mut csv, &outcome.rows).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header, LOG_COLUMNS);
    // the 37 columns the issue asks for, then the step's CPU time, the wall clearance and the
    // solver's iterations
    assert_eq!(header.len(), 40);
    assert_eq!(header[37], "solve_cpu_us");
    assert_eq!(header[38], "wall_clearance_m");
    assert_eq!(header[39], "solver_iterations");
    assert_eq!(lines.clone().count(), 20, "one row per 50 ms step");
    for line in lines {
        assert_eq!(line.split(',').count(), 40, "{line}");
    }
}

#[test]
fn the_open_alm_backend_flies_the_take_off() {
    // The paper's OpEn solver: slow (ms to a second per solve), so only the take-off.
    let mut s = parse(&TUNNEL.replace("backend = \"sqp\"", "backend = \"open-alm\"")).unwrap();
    s.run.duration = if cfg!(debug_assertions) { 0.5 } else { 4.0 };
    let outcome = ClosedLoop::new(&s).unwrap().finish();
    let m = &outcome.metrics;
    assert_eq!(m.solver_backend, "open-alm");
    assert!(!m.collided);
    assert_eq!(m.fallbacks, 0);
    if !cfg!(debug_assertions) {
        let z = outcome.rows.last().unwrap().position_world_m[2];
        assert!(z > 0.8, "climbed to {z:.2} m only");
    }
}

#[test]
fn the_readme_scenario_example_parses() {
    let readme = include_str!("../README.md");
    let section = readme.split("## Scenario files").nth(1).expect("README section");
    let block = section
        .split("```toml\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a toml block");
    let s = parse(block).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.name, "my_run");
    assert_eq!(s.mission.target_along_m, Some(36.0));
    assert_eq!(s.sensors.lidar.dropout_probability, 0.02);
    assert_eq!(s.plant.wind.gust_std_mps, 0.3);
    assert_eq!(s.commands.len(), 1);
}
