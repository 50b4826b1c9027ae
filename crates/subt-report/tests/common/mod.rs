//! A synthetic run directory written by the tests: an S-shaped 4 m tunnel flown along its
//! centre for `steps` control steps. Not simulator output; only the file formats are real.

#![allow(dead_code)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The log columns, in the simulator's order.
pub const COLUMNS: &str = "t_s,x_m,y_m,z_m,yaw_rad,roll_rad,pitch_rad,vx_body_mps,vy_body_mps,vz_mps,\
est_z_m,est_vx_mps,est_vy_mps,est_vz_mps,est_roll_rad,est_pitch_rad,meas_dxp_m,meas_dxm_m,meas_dyp_m,\
meas_dym_m,meas_dzp_m,true_dxp_m,true_dxm_m,true_dyp_m,true_dym_m,true_dzp_m,clearance_m,cmd_roll_rad,\
cmd_pitch_rad,cmd_thrust_mps2,cmd_yaw_rate_rps,psi_rad,heading_rad,solve_us,solver_status,fallback,\
mission_phase";

/// A fresh, empty directory under the system temp dir.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("subt-report-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn centre_y(x: f64) -> f64 {
    3.0 * (std::f64::consts::TAU * x / 60.0).sin()
}

/// A small deterministic "noise" in [-1, 1].
fn wiggle(k: usize, salt: u64) -> f64 {
    let mut z = (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ salt;
    z = (z ^ (z >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

/// Writes `log.csv`, `metrics.json` and `world_outline.csv` into `dir`.
/// With `collide`, the last tenth of the flight scrapes the right wall.
pub fn write_synthetic_run(dir: &Path, steps: usize, collide: bool) {
    let mut log = COLUMNS.replace(char::is_whitespace, "");
    log.push('\n');
    let dt = 0.05;
    let mut min_clearance = f64::INFINITY;
    let mut first_collision = None;
    for k in 0..steps {
        let t = k as f64 * dt;
        let x = 0.6 * t;
        let scrape = if collide && k > steps * 9 / 10 {
            2.4 * (k - steps * 9 / 10) as f64 / (steps / 10) as f64
        } else {
            0.0
        };
        let y = centre_y(x) + 0.3 * (0.7 * t).sin() - scrape;
        let slope = 3.0 * std::f64::consts::TAU / 60.0 * (std::f64::consts::TAU * x / 60.0).cos();
        let yaw = slope.atan();
        let off = y - centre_y(x);
        let (left, right) = (2.0 - off, 2.0 + off);
        let up = 1.5 + 0.05 * (0.3 * t).sin();
        let clearance = left.min(right).min(up).min(1.0 + up) * yaw.cos();
        min_clearance = min_clearance.min(clearance);
        if clearance < 0.3 && first_collision.is_none() {
            first_collision = Some(t);
        }
        let front = if k % 97 == 5 {
            f64::INFINITY
        } else {
            12.0 - 2.0 * (0.1 * t).sin()
        };
        let meas = |v: f64, salt: u64| v + 0.05 * wiggle(k, salt);
        let (status, solve, fallback) = match k % 53 {
            7 => ("", String::new(), "1"),
            11 => (
                "not_converged",
                format!("{:.1}", 9000.0 + 100.0 * wiggle(k, 9)),
                "0",
            ),
            _ => (
                "converged",
                format!("{:.1}", 900.0 + 300.0 * wiggle(k, 8).abs()),
                "0",
            ),
        };
        let phase = if t < 2.0 { "takeoff" } else { "cruise" };
        let yaw_rate = -0.2 * (std::f64::consts::TAU * x / 60.0).sin() + 0.02 * wiggle(k, 3);
        writeln!(
            log,
            "{t:.2},{x:.4},{y:.4},1.0,{yaw:.4},0,0,0.6,0,0,1.0,0.6,0,0,0,0,{},{:.3},{:.3},{:.3},{:.3},{front:.3},15,{left:.3},{right:.3},{up:.3},{clearance:.3},0,0,9.81,{yaw_rate:.4},,{yaw:.4},{solve},{status},{fallback},{phase}",
            if front.is_finite() { format!("{:.3}", meas(front, 1)) } else { "inf".to_string() },
            meas(15.0, 2).min(15.0),
            meas(left, 4),
            meas(right, 5),
            meas(up, 6),
        )
        .unwrap();
    }
    std::fs::write(dir.join("log.csv"), log).unwrap();

    let metrics = serde_json::json!({
        "scenario": "synthetic_s_tunnel",
        "seed": 7,
        "collided": first_collision.is_some(),
        "first_collision_s": first_collision,
        "min_clearance_m": min_clearance,
        "distance_travelled_m": 0.6 * steps as f64 * dt,
        "mean_speed_mps": 0.6,
        "path_coverage": 0.95,
        "solver_us": {"median": 1000.0, "p99": 9000.0, "max": 9100.0},
        "budget_misses": 0,
        "settings": {"navigator": {"safety_distance_m": 1.0}, "plant": {"body_radius_m": 0.3}},
    });
    std::fs::write(
        dir.join("metrics.json"),
        serde_json::to_string_pretty(&metrics).unwrap(),
    )
    .unwrap();

    let mut outline = String::from("kind,x0_m,y0_m,x1_m,y1_m\n");
    let n = 120;
    for i in 0..n {
        let (xa, xb) = (i as f64 * 0.5, (i + 1) as f64 * 0.5);
        for side in [-2.0, 2.0] {
            let (ya, yb) = (centre_y(xa) + side, centre_y(xb) + side);
            writeln!(outline, "wall,{xa},{ya},{xb},{yb}").unwrap();
        }
        writeln!(outline, "path,{xa},{},{xb},{}", centre_y(xa), centre_y(xb)).unwrap();
    }
    writeln!(outline, "wall,0,-2,0,2").unwrap();
    std::fs::write(dir.join("world_outline.csv"), outline).unwrap();
}

/// Removes a test directory, unless `SUBT_REPORT_KEEP` is set (to look at the figures).
pub fn cleanup(dir: &Path) {
    if std::env::var_os("SUBT_REPORT_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(dir);
    } else {
        eprintln!("kept {}", dir.display());
    }
}
