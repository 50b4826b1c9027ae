//! The flight log: one [`LogRow`] per control step, written as CSV with the simulator's
//! `log.csv` columns (`crates/subt-sim/src/runner/log.rs`) so that `subt report` draws a real
//! flight's figures. There is no truth on a real flight: the true-pose, true-distance and
//! clearance columns are empty (`x_m`, `y_m`, `z_m`, `true_*`, `clearance_m`,
//! `wall_clearance_m`); the attitude and velocity columns hold the autopilot's estimate.

use std::io::Write;

use subt_core::navigator::{Command, StepOutput};

/// The CSV header, in order (the simulator's columns).
pub const LOG_COLUMNS: &[&str] = &[
    "t_s",
    "x_m",
    "y_m",
    "z_m",
    "yaw_rad",
    "roll_rad",
    "pitch_rad",
    "vx_body_mps",
    "vy_body_mps",
    "vz_mps",
    "est_z_m",
    "est_vx_mps",
    "est_vy_mps",
    "est_vz_mps",
    "est_roll_rad",
    "est_pitch_rad",
    "meas_dxp_m",
    "meas_dxm_m",
    "meas_dyp_m",
    "meas_dym_m",
    "meas_dzp_m",
    "true_dxp_m",
    "true_dxm_m",
    "true_dyp_m",
    "true_dym_m",
    "true_dzp_m",
    "clearance_m",
    "cmd_roll_rad",
    "cmd_pitch_rad",
    "cmd_thrust_mps2",
    "cmd_yaw_rate_rps",
    "psi_rad",
    "heading_rad",
    "solve_us",
    "solver_status",
    "fallback",
    "mission_phase",
    "solve_cpu_us",
    "wall_clearance_m",
    "solver_iterations",
];

/// One control step of a real flight (NaN: not known, written as an empty field).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRow {
    /// Time of the step [s] (the adapter's clock).
    pub t_s: f64,
    /// The autopilot's roll, pitch, yaw (FLU, yaw CCW) [rad].
    pub attitude_rad: [f64; 3],
    /// The velocity estimate in the heading frame `[vx, vy, vz]` [m/s].
    pub velocity_mps: [f64; 3],
    /// The estimate the step used `[z, vx, vy, vz, phi, theta]`.
    pub estimate: [f64; 6],
    /// The five distances perception measured (x+, x-, y+, y-, z+) [m].
    pub measured_m: [f64; 5],
    /// The command flown (FLU; thrust as `T` [m/s^2]).
    pub command: Command,
    /// Free-space direction `psi_k` [rad].
    pub psi_rad: f64,
    /// Filtered heading `h` [rad].
    pub heading_rad: f64,
    /// Wall time of the step [us] (the adapter measures it).
    pub solve_us: f64,
    /// Solver status, `none` without a solve.
    pub solver_status: &'static str,
    /// Fallback or brake reason (`stale_scan`, ...), empty when the NMPC's answer was flown.
    pub fallback: &'static str,
    /// Mission phase.
    pub mission_phase: &'static str,
    /// The solver's iterations (`SolveReport::iterations`), `None` without a solve.
    pub solver_iterations: Option<usize>,
}

impl LogRow {
    /// A row with nothing known but its time.
    pub fn empty(t_s: f64) -> Self {
        LogRow {
            t_s,
            attitude_rad: [f64::NAN; 3],
            velocity_mps: [f64::NAN; 3],
            estimate: [f64::NAN; 6],
            measured_m: [f64::NAN; 5],
            command: Command {
                roll_rad: f64::NAN,
                pitch_rad: f64::NAN,
                thrust_mps2: f64::NAN,
                yaw_rate_rps: f64::NAN,
            },
            psi_rad: f64::NAN,
            heading_rad: f64::NAN,
            solve_us: f64::NAN,
            solver_status: "none",
            fallback: "",
            mission_phase: "",
            solver_iterations: None,
        }
    }

    /// Copies what a navigator step reports.
    pub fn fill_from_step(&mut self, out: &StepOutput, estimate: [f64; 6]) {
        self.estimate = estimate;
        for (m, d) in self.measured_m.iter_mut().zip(out.measured_m) {
            *m = d.unwrap_or(f64::NAN);
        }
        self.psi_rad = out.free_direction_rad.unwrap_or(f64::NAN);
        self.heading_rad = out.heading_rad;
        self.solver_status = out.report.map_or("none", |r| r.status.as_str());
        self.solver_iterations = out.report.map(|r| r.iterations);
    }
}

fn field(out: &mut impl Write, v: f64, decimals: usize) -> std::io::Result<()> {
    out.write_all(b",")?;
    if v.is_finite() {
        write!(out, "{v:.decimals$}")
    } else if v == f64::INFINITY {
        write!(out, "inf")
    } else if v == f64::NEG_INFINITY {
        write!(out, "-inf")
    } else {
        Ok(())
    }
}

/// Writes the header line.
pub fn write_header(out: &mut impl Write) -> std::io::Result<()> {
    writeln!(out, "{}", LOG_COLUMNS.join(","))
}

/// Writes one row (no allocation).
pub fn write_row(out: &mut impl Write, r: &LogRow) -> std::io::Result<()> {
    write!(out, "{:.3}", r.t_s)?;
    for _ in 0..3 {
        out.write_all(b",")?; // x_m, y_m, z_m: no truth
    }
    let [roll, pitch, yaw] = r.attitude_rad;
    for v in [yaw, roll, pitch] {
        field(out, v, 5)?;
    }
    for v in r.velocity_mps {
        field(out, v, 4)?;
    }
    for v in r.estimate {
        field(out, v, 5)?;
    }
    for v in r.measured_m {
        field(out, v, 4)?;
    }
    for _ in 0..6 {
        out.write_all(b",")?; // true_*_m, clearance_m: no truth
    }
    let c = &r.command;
    for v in [c.roll_rad, c.pitch_rad, c.thrust_mps2, c.yaw_rate_rps] {
        field(out, v, 5)?;
    }
    field(out, r.psi_rad, 5)?;
    field(out, r.heading_rad, 5)?;
    field(out, r.solve_us, 1)?;
    // solve_cpu_us, wall_clearance_m: not measured, no truth
    write!(out, ",{},{},{},,,", r.solver_status, r.fallback, r.mission_phase)?;
    if let Some(k) = r.solver_iterations {
        write!(out, "{k}")?;
    }
    writeln!(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_has_as_many_fields_as_the_header() {
        let mut buf = Vec::new();
        write_header(&mut buf).unwrap();
        let mut row = LogRow::empty(1.25);
        row.measured_m[0] = f64::INFINITY;
        row.fallback = "stale_scan";
        write_row(&mut buf, &row).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2);
        assert_eq!(lines[1].split(',').count(), LOG_COLUMNS.len());
        let fields: Vec<&str> = lines[1].split(',').collect();
        let col = |name: &str| fields[LOG_COLUMNS.iter().position(|c| *c == name).unwrap()];
        assert_eq!(col("t_s"), "1.250");
        assert_eq!(col("meas_dxp_m"), "inf");
        assert_eq!(col("x_m"), "");
        assert_eq!(col("fallback"), "stale_scan");
        assert_eq!(col("solver_status"), "none");
        assert_eq!(col("solver_iterations"), "");
        assert_eq!(col("wall_clearance_m"), "");
        row.solver_iterations = Some(7);
        let mut buf = Vec::new();
        write_row(&mut buf, &row).unwrap();
        let line = String::from_utf8(buf).unwrap();
        assert_eq!(line.trim_end().split(',').count(), LOG_COLUMNS.len());
        assert!(line.trim_end().ends_with(",,,7"), "{line}");
    }
}
