//! The run log: one [`LogRow`] per control step, written as CSV with the fixed columns of
//! [`LOG_COLUMNS`] (the figure scripts read them by name).

use std::io::Write;

/// The CSV header, in order: the one column list of the workspace's run logs, shared with a
/// real flight's log (`crates/subt-onboard/src/log.rs`) so that `subt report` reads both.
pub use subt_onboard::log::LOG_COLUMNS;

/// One control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRow {
    /// Simulated time of the step, s.
    pub t_s: f64,
    /// True body-centre position, world frame (z up), m.
    pub position_world_m: [f64; 3],
    /// True yaw (unwrapped), roll and pitch, rad.
    pub yaw_rad: f64,
    /// True roll, rad.
    pub roll_rad: f64,
    /// True pitch, rad.
    pub pitch_rad: f64,
    /// True velocity in the heading frame (yaw-aligned, horizontal: the frame of the NMPC's
    /// `vx, vy` and of the estimate) `[vx, vy]`, and the world vertical velocity `vz`, m/s.
    pub v_heading_mps: [f64; 3],
    /// The estimate the step used `[z, vx, vy, vz, phi, theta]` (m, m/s, rad).
    pub estimate: [f64; 6],
    /// The five distances perception measured `[x+, x-, y+, y-, z+]`, m (`None`: unknown).
    pub measured_m: [Option<f64>; 5],
    /// The five true distances of a perfect level sensor set, m (`inf`: beyond range).
    pub true_m: [f64; 5],
    /// True clearance: distance from the body centre to the mesh, m.
    pub clearance_m: f64,
    /// The command sent to the plant (after the mission's yaw-rate override).
    pub command: subt_core::navigator::Command,
    /// Free-space direction `psi_k`, rad, when the step had a scan.
    pub psi_rad: Option<f64>,
    /// Filtered heading `h`, rad.
    pub heading_rad: f64,
    /// Wall time of `Navigator::step`, us.
    pub solve_us: f64,
    /// Solver status (`converged`, ..., or `none` without a report).
    pub solver_status: &'static str,
    /// Fallback reason, `""` if the NMPC's answer was flown.
    pub fallback: &'static str,
    /// Mission phase.
    pub mission_phase: &'static str,
    /// CPU time of the calling thread during `Navigator::step`, us (no preemption in it).
    pub solve_cpu_us: f64,
    /// True clearance to the walls and the roof, never the floor below, m
    /// (the rays of `runner::metrics::wall_clearance_m`); `inf` when none is within range.
    pub wall_clearance_m: f64,
    /// The solver's iterations (`SolveReport::iterations`), `None` (an empty field) without a
    /// report.
    pub solver_iterations: Option<usize>,
}

fn float(out: &mut impl Write, v: f64, decimals: usize) -> std::io::Result<()> {
    if v.is_finite() {
        write!(out, "{v:.decimals$}")
    } else if v.is_nan() {
        write!(out, "nan")
    } else if v > 0.0 {
        write!(out, "inf")
    } else {
        write!(out, "-inf")
    }
}

/// Writes the header and every row as CSV (unknown measured distances and missing `psi`
/// are empty fields; infinite true distances are `inf`).
pub fn write_log_csv(out: &mut impl Write, rows: &[LogRow]) -> std::io::Result<()> {
    writeln!(out, "{}", LOG_COLUMNS.join(","))?;
    for r in rows {
        float(out, r.t_s, 3)?;
        for v in r.position_world_m {
            out.write_all(b",")?;
            float(out, v, 4)?;
        }
        for v in [r.yaw_rad, r.roll_rad, r.pitch_rad] {
            out.write_all(b",")?;
            float(out, v, 5)?;
        }
        for v in r.v_heading_mps {
            out.write_all(b",")?;
            float(out, v, 4)?;
        }
        for v in r.estimate {
            out.write_all(b",")?;
            float(out, v, 5)?;
        }
        for v in r.measured_m {
            out.write_all(b",")?;
            if let Some(v) = v {
                float(out, v, 4)?;
            }
        }
        for v in r.true_m {
            out.write_all(b",")?;
            float(out, v, 4)?;
        }
        out.write_all(b",")?;
        float(out, r.clearance_m, 4)?;
        let c = &r.command;
        for v in [c.roll_rad, c.pitch_rad, c.thrust_mps2, c.yaw_rate_rps] {
            out.write_all(b",")?;
            float(out, v, 5)?;
        }
        out.write_all(b",")?;
        if let Some(psi) = r.psi_rad {
            float(out, psi, 5)?;
        }
        out.write_all(b",")?;
        float(out, r.heading_rad, 5)?;
        out.write_all(b",")?;
        float(out, r.solve_us, 1)?;
        write!(out, ",{},{},{},", r.solver_status, r.fallback, r.mission_phase)?;
        float(out, r.solve_cpu_us, 1)?;
        out.write_all(b",")?;
        float(out, r.wall_clearance_m, 4)?;
        out.write_all(b",")?;
        if let Some(k) = r.solver_iterations {
            write!(out, "{k}")?;
        }
        writeln!(out)?;
    }
    Ok(())
}
