//! End to end: `subt sim` writes a complete run directory (log with the agreed columns,
//! metrics, world outline, effective scenario that flies the same run again), resolves
//! shipped names from any directory, and leaves nothing behind on error.

mod support;
use support::{run_in, scratch};

const COLUMNS: &str = "t_s,x_m,y_m,z_m,yaw_rad,roll_rad,pitch_rad,vx_body_mps,vy_body_mps,vz_mps,est_z_m,est_vx_mps,est_vy_mps,est_vz_mps,est_roll_rad,est_pitch_rad,meas_dxp_m,meas_dxm_m,meas_dyp_m,meas_dym_m,meas_dzp_m,true_dxp_m,true_dxm_m,true_dyp_m,true_dym_m,true_dzp_m,clearance_m,cmd_roll_rad,cmd_pitch_rad,cmd_thrust_mps2,cmd_yaw_rate_rps,psi_rad,heading_rad,solve_us,solver_status,fallback,mission_phase,solve_cpu_us,wall_clearance_m,solver_iterations";

#[test]
fn sim_writes_a_complete_run_directory() {
    let dir = scratch("run");
    let out = run_in(
        &dir,
        &[
            "sim",
            "--scenario",
            "paper_tunnel_6x4",
            "--out",
            "run",
            "--duration",
            "8",
            "--seed",
            "3",
            "--quiet",
        ],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("min clearance"), "{stdout}");
    let run = dir.join("run");
    let log = std::fs::read_to_string(run.join("log.csv")).unwrap();
    let mut lines = log.lines();
    assert_eq!(lines.next().unwrap(), COLUMNS);
    assert_eq!(lines.count(), 160, "8 s at Ts = 0.05 s");
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("metrics.json")).unwrap()).unwrap();
    for key in [
        "collided",
        "first_collision_s",
        "min_clearance_m",
        "min_wall_clearance_m",
        "distance_travelled_m",
        "mean_speed_mps",
        "path_coverage",
        "budget_misses",
        "fallbacks",
        "scenario",
        "seed",
        "settings_hash",
    ] {
        assert!(metrics.get(key).is_some(), "metrics.json lacks {key}");
    }
    assert_eq!(metrics["seed"], 3);
    assert_eq!(metrics["collided"], false);
    for axis in ["dxp", "dxm", "dyp", "dym", "dzp"] {
        assert!(metrics["axes"][axis].get("min_measured_m").is_some());
        assert!(metrics["axes"][axis].get("time_closer_than_ds_s").is_some());
    }
    for q in ["median", "p99", "max"] {
        assert!(metrics["solver_us"][q].as_f64().unwrap() > 0.0);
    }
    let outline = std::fs::read_to_string(run.join("world_outline.csv")).unwrap();
    assert!(outline.starts_with("kind,x0_m,y0_m,x1_m,y1_m\n"));
    assert!(outline.lines().filter(|l| l.starts_with("wall,")).count() > 50);
    assert!(outline.lines().any(|l| l.starts_with("path,")));
    // the effective scenario flies the same run
    let again = run_in(
        &dir,
        &[
            "sim",
            "--scenario",
            "run/scenario.toml",
            "--out",
            "again",
            "--quiet",
        ],
    );
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let strip = |text: String| -> Vec<String> {
        // everything but the timings (solve_us, and solve_cpu_us before wall_clearance_m)
        text.lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                f.remove(37);
                f.remove(33);
                f.join(",")
            })
            .collect()
    };
    assert_eq!(
        strip(log),
        strip(std::fs::read_to_string(dir.join("again/log.csv")).unwrap())
    );
    let again_metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("again/metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["settings_hash"], again_metrics["settings_hash"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn errors_leave_no_run_directory() {
    let dir = scratch("errors");
    let out = run_in(&dir, &["sim", "--scenario", "no_such_scenario", "--out", "run"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no_such_scenario"));
    std::fs::write(
        dir.join("bad.toml"),
        "[world]\nbuiltin = \"subt_tunnel_tile_5\"\n[controller.ocp]\nhorizonn = 3\n",
    )
    .unwrap();
    let out = run_in(&dir, &["sim", "--scenario", "bad.toml", "--out", "run"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("horizonn") && err.contains("bad.toml"), "{err}");
    let out = run_in(
        &dir,
        &[
            "sim",
            "--scenario",
            "paper_tunnel_6x4",
            "--out",
            "run",
            "--duration",
            "0",
        ],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("run.duration"));
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("bad.toml")], "{left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_scenario_controller_overrides_the_config_file() {
    let dir = scratch("config");
    std::fs::write(
        dir.join("base.toml"),
        "[navigator]\nsafety_distance_m = 0.9\n[ocp]\nweight_altitude = 7.0\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("s.toml"),
        "[world]\nbuiltin = \"subt_tunnel_tile_5\"\n[run]\nduration = 1.0\n\
         [controller.solver]\nbackend = \"sqp\"\n[controller.ocp]\nweight_altitude = 3.0\n",
    )
    .unwrap();
    let out = run_in(
        &dir,
        &[
            "--config",
            "base.toml",
            "sim",
            "--scenario",
            "s.toml",
            "--out",
            "run",
            "--quiet",
        ],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let effective = std::fs::read_to_string(dir.join("run/scenario.toml")).unwrap();
    let has = |line: &str| effective.lines().any(|l| l.trim() == line);
    assert!(has("safety_distance_m = 0.9"), "from --config:\n{effective}");
    assert!(has("weight_altitude = 3.0"), "the scenario wins:\n{effective}");
    assert!(has("backend = \"sqp\""));
    let _ = std::fs::remove_dir_all(&dir);
}
