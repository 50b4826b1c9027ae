//! One run directory as the figures see it: the per-step log (`log.csv`), the summary
//! (`metrics.json`) and, when the simulator wrote it, the tunnel map.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::ReportError;
use crate::table::CsvTable;
use crate::world_map::WorldMap;

/// The per-step log's file name inside a run directory.
pub const LOG_FILE: &str = "log.csv";
/// The run summary's file name inside a run directory.
pub const METRICS_FILE: &str = "metrics.json";

/// The five obstacle axes in the paper's order, as `(column suffix, label)`: body x+
/// (front), x- (back), y+ (left), y- (right), z+ (up).
pub const AXES: [(&str, &str); 5] = [
    ("dxp", "front (x+)"),
    ("dxm", "back (x\u{2212})"),
    ("dyp", "left (y+)"),
    ("dym", "right (y\u{2212})"),
    ("dzp", "up (z+)"),
];

/// The columns of `log.csv` that the figures use (one row per control step; NaN = unknown).
#[derive(Debug, Clone)]
pub struct RunLog {
    /// Time since the start of the run [s] (`t_s`).
    pub t_s: Vec<f64>,
    /// True world position x [m] (`x_m`).
    pub x_m: Vec<f64>,
    /// True world position y [m] (`y_m`).
    pub y_m: Vec<f64>,
    /// True speed, norm of (`vx_body_mps`, `vy_body_mps`, `vz_mps`) [m/s].
    pub speed_mps: Vec<f64>,
    /// Measured distances per axis in [`AXES`] order (`meas_<axis>_m`) [m]; `inf` = nothing in range.
    pub measured_m: [Vec<f64>; 5],
    /// True distances per axis in [`AXES`] order (`true_<axis>_m`) [m].
    pub true_m: [Vec<f64>; 5],
    /// True clearance of the body centre to the mesh [m] (`clearance_m`).
    pub clearance_m: Vec<f64>,
    /// Heading-rate (yaw-rate) command [rad/s] (`cmd_yaw_rate_rps`).
    pub cmd_yaw_rate_rps: Vec<f64>,
    /// True yaw [rad] (`yaw_rad`).
    pub yaw_rad: Vec<f64>,
    /// Free-space direction `psi_k` from the scan, body frame [rad] (`psi_rad`); NaN on steps
    /// without a scan.
    pub psi_rad: Vec<f64>,
    /// Filtered heading `h`, body frame [rad] (`heading_rad`), which the yaw-rate command
    /// steers toward.
    pub heading_rad: Vec<f64>,
    /// Solve time of the step [us] (`solve_us`); NaN when no solve ran.
    pub solve_us: Vec<f64>,
    /// Thread CPU time of the step [us] (`solve_cpu_us`), when the log has the column; a
    /// wall time far above it is the scheduler, not the solver.
    pub solve_cpu_us: Option<Vec<f64>>,
    /// The solver's iterations per step (`solver_iterations`), when the log has the column;
    /// NaN where no solve ran.
    pub solver_iterations: Option<Vec<f64>>,
    /// Solver status word per step (`solver_status`); empty when no solve ran.
    pub solver_status: Vec<String>,
    /// Whether the navigator's fallback command was used (`fallback` non-empty and not
    /// `0`/`false`/`none`).
    pub fallback: Vec<bool>,
    /// Mission phase per step (`mission_phase`), e.g. `takeoff`, `cruise`, `return`.
    pub mission_phase: Vec<String>,
}

impl RunLog {
    /// Reads `log.csv`; errors name the file and the missing or bad column.
    pub fn read(path: &Path) -> Result<Self, ReportError> {
        let table = CsvTable::read(path)?;
        Self::from_table(&table)
    }

    /// Picks the figures' columns out of a parsed table.
    pub fn from_table(table: &CsvTable) -> Result<Self, ReportError> {
        if table.is_empty() {
            return Err(ReportError::NoData {
                file: table.file().to_path_buf(),
                what: "no data rows".into(),
            });
        }
        const DIST: &str = "the distance figure";
        let axis_columns = |prefix: &str| -> Result<[Vec<f64>; 5], ReportError> {
            let mut out: [Vec<f64>; 5] = Default::default();
            for (slot, (axis, _)) in out.iter_mut().zip(AXES) {
                *slot = table.numbers(&format!("{prefix}_{axis}_m"), DIST)?;
            }
            Ok(out)
        };
        let t_s = table.numbers("t_s", "every figure")?;
        if !t_s.iter().any(|t| t.is_finite()) {
            return Err(ReportError::NoData {
                file: table.file().to_path_buf(),
                what: "column `t_s` has no finite value".into(),
            });
        }
        let measured_m = axis_columns("meas")?;
        let true_m = axis_columns("true")?;
        const TOP: &str = "the top view";
        let x_m = table.numbers("x_m", TOP)?;
        let y_m = table.numbers("y_m", TOP)?;
        let vx = table.numbers("vx_body_mps", TOP)?;
        let vy = table.numbers("vy_body_mps", TOP)?;
        let vz = table.numbers("vz_mps", TOP)?;
        let speed_mps = vx
            .iter()
            .zip(&vy)
            .zip(&vz)
            .map(|((a, b), c)| (a * a + b * b + c * c).sqrt())
            .collect();
        let clearance_m = table.numbers("clearance_m", TOP)?;
        const HEADING: &str = "the heading-rate figure";
        let cmd_yaw_rate_rps = table.numbers("cmd_yaw_rate_rps", HEADING)?;
        let yaw_rad = table.numbers("yaw_rad", HEADING)?;
        let psi_rad = table.numbers("psi_rad", HEADING)?;
        let heading_rad = table.numbers("heading_rad", HEADING)?;
        const SOLVER: &str = "the solver-time figure";
        let solve_us = table.numbers("solve_us", SOLVER)?;
        let solve_cpu_us = table.optional_numbers("solve_cpu_us")?;
        let solver_iterations = table.optional_numbers("solver_iterations")?;
        let solver_status = table
            .texts("solver_status", SOLVER)?
            .into_iter()
            .map(str::to_string)
            .collect();
        let fallback = table
            .texts("fallback", SOLVER)?
            .into_iter()
            .map(|c| {
                !matches!(
                    c.to_ascii_lowercase().as_str(),
                    "" | "0" | "false" | "none" | "no"
                )
            })
            .collect();
        let mission_phase = table
            .texts("mission_phase", HEADING)?
            .into_iter()
            .map(str::to_string)
            .collect();
        Ok(RunLog {
            t_s,
            x_m,
            y_m,
            speed_mps,
            measured_m,
            true_m,
            clearance_m,
            cmd_yaw_rate_rps,
            yaw_rad,
            psi_rad,
            heading_rad,
            solve_us,
            solve_cpu_us,
            solver_iterations,
            solver_status,
            fallback,
            mission_phase,
        })
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// True when the log has no step.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// `(first, last)` finite time [s]; `(0, 1)` never happens since reading needs one.
    pub fn time_span_s(&self) -> (f64, f64) {
        let (lo, hi) = finite_span(&self.t_s).unwrap_or((0.0, 1.0));
        if hi > lo {
            (lo, hi)
        } else {
            (lo, lo + 1.0)
        }
    }

    /// Times [s] at which the mission phase changes, with the new phase's name.
    pub fn phase_changes(&self) -> Vec<(f64, &str)> {
        let mut out = Vec::new();
        for k in 1..self.len() {
            let (prev, cur) = (&self.mission_phase[k - 1], &self.mission_phase[k]);
            if cur != prev && !cur.is_empty() && self.t_s[k].is_finite() {
                out.push((self.t_s[k], cur.as_str()));
            }
        }
        out
    }
}

/// `(min, max)` of the finite values, `None` when there is none.
pub fn finite_span(values: &[f64]) -> Option<(f64, f64)> {
    values
        .iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, &v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// What the figures take from `metrics.json`. Settings are looked up by key name anywhere in
/// the file (breadth first), so the layout of the `settings` object may change.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// Scenario name (`scenario`), if present.
    pub scenario: Option<String>,
    /// Seed (`seed`), if present.
    pub seed: Option<u64>,
    /// Safety distance `d_s` [m] (`safety_distance_m`; default 1.0, the paper's).
    pub safety_distance_m: f64,
    /// Solve-time budget [us]: `solve_budget_us`, else the active backend's `max_time_us`
    /// when > 0 (`solver.open.max_time_us` for `open-*`, `solver.sqp.max_time_us` for
    /// `sqp`), else the control period (`control_period_s`, default 0.05 s).
    pub solve_budget_us: f64,
    /// Where the budget came from, for the figure's legend.
    pub budget_source: &'static str,
    /// Body (collision sphere) radius [m] (`body_radius_m`), if present.
    pub body_radius_m: Option<f64>,
    /// Whether the body touched the mesh (`collided`).
    pub collided: bool,
    /// Time of the first contact [s] (`first_collision_s`).
    pub first_collision_s: Option<f64>,
    /// Minimum true clearance [m] (`min_clearance_m`).
    pub min_clearance_m: Option<f64>,
    /// Solve time median, p99 and max [us] (`solver_us`).
    pub solver_us: Option<[f64; 3]>,
    /// Steps whose solve missed its budget (`budget_misses`).
    pub budget_misses: Option<u64>,
    /// Fraction of the tunnel covered, 0..1 (`path_coverage`).
    pub path_coverage: Option<f64>,
}

/// Control period of the navigation loop [s] when `metrics.json` does not say.
pub const DEFAULT_CONTROL_PERIOD_S: f64 = 0.05;
/// Safety distance `d_s` [m] when `metrics.json` does not say (the paper's default).
pub const DEFAULT_SAFETY_DISTANCE_M: f64 = 1.0;

/// The first value under `key` in a breadth-first walk of `value`.
pub fn find_key<'a>(value: &'a Value, key: &str) -> Option<&'a Value> {
    let mut queue = std::collections::VecDeque::from([value]);
    while let Some(v) = queue.pop_front() {
        match v {
            Value::Object(map) => {
                if let Some(found) = map.get(key) {
                    return Some(found);
                }
                queue.extend(map.values());
            }
            Value::Array(items) => queue.extend(items.iter()),
            _ => {}
        }
    }
    None
}

/// Reads a JSON file; errors name it.
pub fn read_json(path: &Path) -> Result<Value, ReportError> {
    let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))?;
    serde_json::from_str(&text).map_err(|source| ReportError::Json {
        file: path.to_path_buf(),
        source,
    })
}

/// Typed field access on a JSON object, with errors that name the file and the field.
pub struct Fields<'a> {
    file: &'a Path,
    root: &'a Value,
}

impl<'a> Fields<'a> {
    /// Wraps `root`, read from `file`.
    pub fn new(file: &'a Path, root: &'a Value) -> Self {
        Fields { file, root }
    }

    fn bad(&self, field: &str, reason: impl Into<String>) -> ReportError {
        ReportError::BadField {
            file: self.file.to_path_buf(),
            field: field.to_string(),
            reason: reason.into(),
        }
    }

    fn get(&self, field: &str) -> Option<&'a Value> {
        let mut v = self.root;
        for part in field.split('.') {
            v = v.get(part)?;
        }
        (!v.is_null()).then_some(v)
    }

    /// A number at a dotted path; `None` when absent or null. `"inf"`-like strings are
    /// accepted since JSON has no infinity.
    pub fn number(&self, field: &str) -> Result<Option<f64>, ReportError> {
        match self.get(field) {
            None => Ok(None),
            Some(v) => value_as_f64(v)
                .map(Some)
                .ok_or_else(|| self.bad(field, format!("expected a number, got {v}"))),
        }
    }

    /// A number searched by key anywhere in the file.
    pub fn number_anywhere(&self, key: &str) -> Result<Option<f64>, ReportError> {
        match find_key(self.root, key) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => value_as_f64(v)
                .map(Some)
                .ok_or_else(|| self.bad(key, format!("expected a number, got {v}"))),
        }
    }

    /// A boolean at a dotted path.
    pub fn boolean(&self, field: &str) -> Result<Option<bool>, ReportError> {
        match self.get(field) {
            None => Ok(None),
            Some(Value::Bool(b)) => Ok(Some(*b)),
            Some(v) => Err(self.bad(field, format!("expected true or false, got {v}"))),
        }
    }

    /// A string at a dotted path.
    pub fn string(&self, field: &str) -> Result<Option<String>, ReportError> {
        match self.get(field) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(self.bad(field, format!("expected a string, got {v}"))),
        }
    }

    /// A non-negative integer at a dotted path.
    pub fn unsigned(&self, field: &str) -> Result<Option<u64>, ReportError> {
        match self.get(field) {
            None => Ok(None),
            Some(v) => v
                .as_u64()
                .map(Some)
                .ok_or_else(|| self.bad(field, format!("expected a non-negative integer, got {v}"))),
        }
    }

    /// A required field's error.
    pub fn missing(&self, field: &str) -> ReportError {
        self.bad(field, "missing")
    }
}

fn value_as_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Number(n) => n.as_f64(),
        Value::String(s) => s.trim().parse::<f64>().ok(),
        _ => None,
    }
}

/// The active backend's `max_time_us` in a settings object anywhere in `root`: the backend
/// (`solver_backend`, else `backend`) names its table under `solver` (`open` for `open-penalty`
/// and `open-alm`, `sqp` for `sqp`), as `SolverSettings::max_time_us` of subt-core reads it.
fn active_backend_budget_us(root: &Value) -> Option<f64> {
    let backend = find_key(root, "solver_backend")
        .or_else(|| find_key(root, "backend"))?
        .as_str()?;
    let table = if backend.starts_with("open-") {
        "open"
    } else {
        backend
    };
    let solver = find_key(root, "solver")?;
    value_as_f64(solver.get(table)?.get("max_time_us")?)
}

impl RunInfo {
    /// Reads `metrics.json`; errors name the file and the field.
    pub fn read(path: &Path) -> Result<Self, ReportError> {
        let root = read_json(path)?;
        Self::from_json(path, &root)
    }

    /// Takes the figures' fields out of a parsed `metrics.json` (read from `file`).
    pub fn from_json(file: &Path, root: &Value) -> Result<Self, ReportError> {
        let f = Fields::new(file, root);
        let safety_distance_m = f
            .number_anywhere("safety_distance_m")?
            .unwrap_or(DEFAULT_SAFETY_DISTANCE_M);
        let period_s = f
            .number_anywhere("control_period_s")?
            .filter(|p| p.is_finite() && *p > 0.0)
            .unwrap_or(DEFAULT_CONTROL_PERIOD_S);
        let (solve_budget_us, budget_source) = match f
            .number_anywhere("solve_budget_us")?
            .filter(|b| b.is_finite() && *b > 0.0)
        {
            Some(b) => (b, "solve budget"),
            None => match active_backend_budget_us(root).filter(|b| b.is_finite() && *b > 0.0) {
                Some(b) => (b, "solver max_time_us"),
                None => (period_s * 1e6, "control period"),
            },
        };
        let solver_us = match (
            f.number("solver_us.median")?,
            f.number("solver_us.p99")?,
            f.number("solver_us.max")?,
        ) {
            (Some(a), Some(b), Some(c)) => Some([a, b, c]),
            _ => None,
        };
        Ok(RunInfo {
            scenario: f.string("scenario")?,
            seed: f.unsigned("seed")?,
            safety_distance_m,
            solve_budget_us,
            budget_source,
            body_radius_m: f.number_anywhere("body_radius_m")?,
            collided: f.boolean("collided")?.unwrap_or(false),
            first_collision_s: f.number("first_collision_s")?,
            min_clearance_m: f.number("min_clearance_m")?,
            solver_us,
            budget_misses: f.unsigned("budget_misses")?,
            path_coverage: f.number("path_coverage")?,
        })
    }

    /// "scenario, seed N" for figure titles.
    pub fn label(&self) -> String {
        match (&self.scenario, self.seed) {
            (Some(s), Some(seed)) => format!("{s}, seed {seed}"),
            (Some(s), None) => s.clone(),
            (None, Some(seed)) => format!("seed {seed}"),
            (None, None) => "run".to_string(),
        }
    }
}

/// Everything read from one run directory.
#[derive(Debug, Clone)]
pub struct RunData {
    /// The run directory.
    pub dir: PathBuf,
    /// `log.csv`.
    pub log: RunLog,
    /// `metrics.json`.
    pub info: RunInfo,
    /// The tunnel map, when the run directory has one.
    pub map: Option<WorldMap>,
}

impl RunData {
    /// Reads `log.csv`, `metrics.json` and the tunnel map (if any) from `dir`.
    pub fn read(dir: &Path) -> Result<Self, ReportError> {
        if !dir.is_dir() {
            return Err(ReportError::io(
                dir,
                std::io::Error::new(std::io::ErrorKind::NotFound, "not a run directory"),
            ));
        }
        Ok(RunData {
            dir: dir.to_path_buf(),
            log: RunLog::read(&dir.join(LOG_FILE))?,
            info: RunInfo::read(&dir.join(METRICS_FILE))?,
            map: WorldMap::read_dir(dir)?,
        })
    }
}

#[cfg(test)]
mod budget_tests {
    use super::*;

    fn budget(json: &str) -> (f64, &'static str) {
        let root: Value = serde_json::from_str(json).unwrap();
        let info = RunInfo::from_json(Path::new("metrics.json"), &root).unwrap();
        (info.solve_budget_us, info.budget_source)
    }

    #[test]
    fn budget_is_the_active_backends() {
        let settings = |backend: &str| {
            format!(
                r#"{{"settings": {{"solver": {{"backend": "{backend}",
                   "open": {{"max_time_us": 3000}}, "sqp": {{"max_time_us": 20000}}}}}}}}"#
            )
        };
        assert_eq!(budget(&settings("sqp")), (20000.0, "solver max_time_us"));
        assert_eq!(budget(&settings("open-alm")), (3000.0, "solver max_time_us"));
        let none = r#"{"solver_backend": "open-penalty", "solver": {"open": {"max_time_us": 0}}}"#;
        assert_eq!(budget(none), (50000.0, "control period"));
        let recorded = r#"{"solve_budget_us": 123.0, "solver": {"sqp": {"max_time_us": 9}}}"#;
        assert_eq!(budget(recorded), (123.0, "solve budget"));
    }
}
