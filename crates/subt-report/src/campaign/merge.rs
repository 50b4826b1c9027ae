//! Merging campaign directories: every `metrics.json` below them becomes one row of
//! `campaign.csv`; the rows are summarised per scenario in `campaign.md` and drawn in
//! `campaign.png`/`.svg`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use super::faults::{fault_markdown, has_fault_columns, FaultColumns};
use super::faults_figure::ClearanceHistogram;
use super::figure::CampaignFigure;
use super::plan::{Manifest, DEFAULT_CONTROLLER, RANDOM_TUNNEL_SCENARIO};
use super::summary::{summarize, summarize_by, ScenarioSummary, SUCCESS_COVERAGE};
use crate::error::ReportError;
use crate::figures::write_figure;
use crate::run::{read_json, Fields, METRICS_FILE};

/// The merged table's file name.
pub const CAMPAIGN_CSV: &str = "campaign.csv";
/// The markdown summary's file name.
pub const SUMMARY_MD: &str = "campaign.md";

/// One run of a campaign, from its `metrics.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignRow {
    /// Scenario name (`scenario`).
    pub scenario: String,
    /// World name (`world`), e.g. which random tunnel.
    pub world: String,
    /// Seed (`seed`).
    pub seed: u64,
    /// Sensor noise, from the campaign's `campaign.json`; `None` when unknown.
    pub noise: Option<bool>,
    /// Hash of the effective scenario (`settings_hash`), empty when absent.
    pub settings_hash: String,
    /// Whether the body touched the mesh (`collided`).
    pub collided: bool,
    /// First contact [s] (`first_collision_s`).
    pub first_collision_s: Option<f64>,
    /// Smallest true clearance [m] (`min_clearance_m`).
    pub min_clearance_m: f64,
    /// Nearest wall along the horizontal axes, true [m]: the smallest
    /// `axes.{dxp,dxm,dyp,dym}.min_true_m` (what the lidar keeps `d_s` from), if present.
    pub min_wall_true_m: Option<f64>,
    /// Safety distance `d_s` [m] (`safety_distance_m`).
    pub safety_distance_m: Option<f64>,
    /// Fraction of the path covered (`path_coverage`), `None` without a path.
    pub path_coverage: Option<f64>,
    /// Step time median, p99 and max [us] (`solver_us`).
    pub solver_us: [f64; 3],
    /// Steps over the budget (`budget_misses`).
    pub budget_misses: u64,
    /// Steps on the fallback command (`fallbacks`).
    pub fallbacks: Option<u64>,
    /// Length flown [m] (`distance_travelled_m`).
    pub distance_travelled_m: Option<f64>,
    /// Mean speed [m/s] (`mean_speed_mps`).
    pub mean_speed_mps: Option<f64>,
    /// Why the run ended (`end_reason`).
    pub end_reason: String,
    /// The run's directory.
    pub run_dir: PathBuf,
    /// The controller that flew it (`controller`; `nmpc` when absent).
    pub controller: String,
    /// Simulated time of the run [s] (`simulated_s`): the time to traverse of a success.
    pub simulated_s: Option<f64>,
    /// RMS of the commanded tilt `sqrt(phi_d^2 + theta_d^2)` over the run's steps [deg]
    /// (`control_effort.tilt_rms_deg`, written by `subt campaign`).
    pub tilt_rms_deg: Option<f64>,
    /// RMS of the commanded thrust's deviation from hover `T - g` [m/s^2]
    /// (`control_effort.thrust_dev_rms_mps2`).
    pub thrust_dev_rms_mps2: Option<f64>,
    /// The fault campaign's columns (`fault_mix`, `tunnel`, wall clearance, step CPU time).
    pub fault: FaultColumns,
}

impl CampaignRow {
    /// Reads one `metrics.json`; errors name the file and the field.
    pub fn read(path: &Path, noise: Option<bool>) -> Result<Self, ReportError> {
        let root = read_json(path)?;
        Self::from_json(path, &root, noise)
    }

    /// A row from parsed `metrics.json` (read from `file`).
    pub fn from_json(file: &Path, root: &Value, noise: Option<bool>) -> Result<Self, ReportError> {
        let f = Fields::new(file, root);
        let need_number = |field: &str| f.number(field)?.ok_or_else(|| f.missing(field));
        let solver_us = [
            need_number("solver_us.median")?,
            need_number("solver_us.p99")?,
            need_number("solver_us.max")?,
        ];
        Ok(CampaignRow {
            scenario: f.string("scenario")?.ok_or_else(|| f.missing("scenario"))?,
            world: f.string("world")?.unwrap_or_default(),
            seed: f.unsigned("seed")?.ok_or_else(|| f.missing("seed"))?,
            noise,
            settings_hash: f.string("settings_hash")?.unwrap_or_default(),
            collided: f.boolean("collided")?.ok_or_else(|| f.missing("collided"))?,
            first_collision_s: f.number("first_collision_s")?,
            min_clearance_m: need_number("min_clearance_m")?,
            min_wall_true_m: {
                let mut m: Option<f64> = None;
                for axis in ["dxp", "dxm", "dyp", "dym"] {
                    if let Some(v) = f.number(&format!("axes.{axis}.min_true_m"))? {
                        m = Some(m.map_or(v, |m| m.min(v)));
                    }
                }
                m
            },
            safety_distance_m: f.number("safety_distance_m")?,
            path_coverage: f.number("path_coverage")?,
            solver_us,
            budget_misses: f
                .unsigned("budget_misses")?
                .ok_or_else(|| f.missing("budget_misses"))?,
            fallbacks: f.unsigned("fallbacks")?,
            distance_travelled_m: f.number("distance_travelled_m")?,
            mean_speed_mps: f.number("mean_speed_mps")?,
            end_reason: f.string("end_reason")?.unwrap_or_default(),
            run_dir: file.parent().map(Path::to_path_buf).unwrap_or_default(),
            controller: f
                .string("controller")?
                .unwrap_or_else(|| DEFAULT_CONTROLLER.to_string()),
            simulated_s: f.number("simulated_s")?,
            tilt_rms_deg: f.number("control_effort.tilt_rms_deg")?,
            thrust_dev_rms_mps2: f.number("control_effort.thrust_dev_rms_mps2")?,
            fault: FaultColumns::from_json(root),
        })
    }

    /// No collision and path coverage >= [`SUCCESS_COVERAGE`].
    pub fn success(&self) -> bool {
        !self.collided && self.path_coverage.is_some_and(|c| c >= SUCCESS_COVERAGE)
    }

    /// The group the summary puts this row in: scenario, the controller unless it is the
    /// NMPC, and the noise setting when known.
    pub fn group(&self) -> String {
        let name = if self.controller == DEFAULT_CONTROLLER {
            self.scenario.clone()
        } else {
            format!("{} [{}]", self.scenario, self.controller)
        };
        with_noise(name, self.noise)
    }

    /// The scenario family: `paper trials` (`paper_*`), `random tunnels`, `SubT meshes`
    /// (`subt_*`), else the scenario's name.
    pub fn family(&self) -> String {
        if self.scenario.starts_with("paper_") {
            "paper trials".into()
        } else if self.scenario.starts_with(RANDOM_TUNNEL_SCENARIO) {
            "random tunnels".into()
        } else if self.scenario.starts_with("subt_") {
            "SubT meshes".into()
        } else {
            self.scenario.clone()
        }
    }

    /// The group of the controllers' table: controller, family and noise.
    pub fn family_group(&self) -> String {
        with_noise(format!("{} | {}", self.controller, self.family()), self.noise)
    }
}

fn with_noise(name: String, noise: Option<bool>) -> String {
    match noise {
        Some(true) => format!("{name} (noise on)"),
        Some(false) => format!("{name} (noise off)"),
        None => name,
    }
}

/// Every `metrics.json` below `dir`, sorted by path.
fn find_metrics(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), ReportError> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| ReportError::io(dir, e))?
        .map(|e| e.map(|e| e.path()).map_err(|e| ReportError::io(dir, e)))
        .collect::<Result<_, _>>()?;
    entries.sort();
    for path in entries {
        if path.is_dir() {
            find_metrics(&path, out)?;
        } else if path.file_name().is_some_and(|n| n == METRICS_FILE) {
            out.push(path);
        }
    }
    Ok(())
}

/// The rows of every `metrics.json` below each of `dirs` (a `dirs` entry may also be a
/// `metrics.json` itself). The noise setting comes from the `campaign.json` of the given
/// directory, when it has one. Rows with the same scenario, world, seed, noise and settings
/// hash are kept once (the first in path order); the second number is how many were dropped.
pub fn collect_rows(dirs: &[PathBuf]) -> Result<(Vec<CampaignRow>, usize), ReportError> {
    let mut rows: Vec<CampaignRow> = Vec::new();
    let mut duplicates = 0;
    for dir in dirs {
        let (files, noise) = if dir.is_file() {
            (vec![dir.clone()], None)
        } else {
            let mut files = Vec::new();
            find_metrics(dir, &mut files)?;
            (files, Manifest::read(dir)?.map(|m| m.plan.noise))
        };
        for file in files {
            let row = CampaignRow::read(&file, noise)?;
            let same = |r: &CampaignRow| {
                r.scenario == row.scenario
                    && r.world == row.world
                    && r.seed == row.seed
                    && r.noise == row.noise
                    && r.controller == row.controller
                    && r.settings_hash == row.settings_hash
            };
            if rows.iter().any(same) {
                duplicates += 1;
            } else {
                rows.push(row);
            }
        }
    }
    Ok((rows, duplicates))
}

/// What [`merge`] wrote.
#[derive(Debug, Clone)]
pub struct MergeOutcome {
    /// Every run.
    pub rows: Vec<CampaignRow>,
    /// Per scenario (and noise setting).
    pub summaries: Vec<ScenarioSummary>,
    /// Runs found twice and kept once.
    pub duplicates: usize,
    /// The files written.
    pub written: Vec<PathBuf>,
}

impl MergeOutcome {
    /// The `campaign.md` text of this merge.
    pub fn markdown(&self) -> String {
        summary_markdown(&self.summaries, &self.rows, self.duplicates)
    }
}

/// Merges the campaign directories `dirs` into `out`: `campaign.csv`, `campaign.md` and the
/// figure `campaign.png`/`.svg`. Errors when no `metrics.json` is found.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<MergeOutcome, ReportError> {
    let (rows, duplicates) = collect_rows(dirs)?;
    if rows.is_empty() {
        let names: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
        return Err(ReportError::NoData {
            file: dirs.first().cloned().unwrap_or_default(),
            what: format!("no {METRICS_FILE} below {}", names.join(", ")),
        });
    }
    let summaries = summarize(&rows);
    let several_controllers = rows.iter().any(|r| r.controller != rows[0].controller);
    std::fs::create_dir_all(out).map_err(|e| ReportError::io(out, e))?;
    let csv = out.join(CAMPAIGN_CSV);
    std::fs::write(&csv, rows_csv(&rows)).map_err(|e| ReportError::io(&csv, e))?;
    let md = out.join(SUMMARY_MD);
    std::fs::write(&md, summary_markdown(&summaries, &rows, duplicates))
        .map_err(|e| ReportError::io(&md, e))?;
    let mut written = vec![csv, md];
    if several_controllers {
        let families = summarize_by(&rows, CampaignRow::family_group);
        written.extend(write_figure(out, &CampaignFigure::new(&rows, &families))?);
    } else {
        written.extend(write_figure(out, &CampaignFigure::new(&rows, &summaries))?);
    }
    if has_fault_columns(&rows) {
        written.extend(write_figure(out, &ClearanceHistogram::new(&rows))?);
    }
    Ok(MergeOutcome {
        rows,
        summaries,
        duplicates,
        written,
    })
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map(|v| format!("{v:.decimals$}")).unwrap_or_default()
}

fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `campaign.csv`: one line per run (empty cell = unknown).
pub fn rows_csv(rows: &[CampaignRow]) -> String {
    let mut s = String::from(
        "scenario,world,seed,noise,success,collided,first_collision_s,min_clearance_m,min_wall_true_m,\
         safety_distance_m,\
         path_coverage,solver_median_us,solver_p99_us,solver_max_us,budget_misses,fallbacks,\
         distance_travelled_m,mean_speed_mps,end_reason,settings_hash,run_dir,controller,simulated_s,\
         tilt_rms_deg,thrust_dev_rms_mps2,fault_mode,fault_families,tunnel_width_m,free_width_m,blockage,\
         passable,min_wall_clearance_m,solver_cpu_p999_us,solver_cpu_max_us\n",
    );
    for r in rows {
        let noise = match r.noise {
            Some(true) => "on",
            Some(false) => "off",
            None => "",
        };
        let _ = writeln!(
            s,
            "{},{},{},{noise},{},{},{},{:.4},{},{},{},{:.1},{:.1},{:.1},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            csv_cell(&r.scenario),
            csv_cell(&r.world),
            r.seed,
            r.success(),
            r.collided,
            opt(r.first_collision_s, 3),
            r.min_clearance_m,
            opt(r.min_wall_true_m, 4),
            opt(r.safety_distance_m, 3),
            opt(r.path_coverage, 4),
            r.solver_us[0],
            r.solver_us[1],
            r.solver_us[2],
            r.budget_misses,
            r.fallbacks.map(|f| f.to_string()).unwrap_or_default(),
            opt(r.distance_travelled_m, 2),
            opt(r.mean_speed_mps, 3),
            csv_cell(&r.end_reason),
            csv_cell(&r.settings_hash),
            csv_cell(&r.run_dir.display().to_string()),
            csv_cell(&r.controller),
            opt(r.simulated_s, 2),
            opt(r.tilt_rms_deg, 3),
            opt(r.thrust_dev_rms_mps2, 4),
            r.fault.mode.as_deref().unwrap_or(""),
            csv_cell(&r.fault.families.join("+")),
            opt(r.fault.tunnel_width_m, 3),
            opt(r.fault.free_width_m, 3),
            r.fault.blockage.as_deref().unwrap_or(""),
            r.fault.passable.map(|p| p.to_string()).unwrap_or_default(),
            opt(r.fault.min_wall_clearance_m, 4),
            opt(r.fault.step_cpu_us.map(|c| c[0]), 1),
            opt(r.fault.step_cpu_us.map(|c| c[1]), 1),
        );
    }
    s
}

/// How many of the closest runs `campaign.md` lists.
const CLOSEST_RUNS: usize = 5;

fn run_line(r: &CampaignRow) -> String {
    let why = match (r.collided, r.first_collision_s, r.path_coverage) {
        (true, Some(t), _) => format!("collision at {t:.1} s"),
        (true, None, _) => "collision".to_string(),
        (false, _, Some(c)) if c < SUCCESS_COVERAGE => format!("coverage {:.1}%", 100.0 * c),
        (false, _, None) => "no coverage (world without a path)".to_string(),
        _ => "success".to_string(),
    };
    let wall = r
        .min_wall_true_m
        .map(|w| format!(", nearest wall {w:.3} m"))
        .unwrap_or_default();
    format!(
        "- `{}`{} ({}, seed {}): {why}; clearance {:.3} m{wall}; ended `{}`; `{}`\n",
        r.scenario,
        if r.controller == DEFAULT_CONTROLLER {
            String::new()
        } else {
            format!(" [{}]", r.controller)
        },
        r.world,
        r.seed,
        r.min_clearance_m,
        r.end_reason,
        r.run_dir.display()
    )
}

/// `campaign.md`: the per-scenario table, the failed runs and the closest runs.
pub fn summary_markdown(summaries: &[ScenarioSummary], rows: &[CampaignRow], duplicates: usize) -> String {
    let runs = rows.len();
    let mut s = String::from("# Campaign summary\n\n");
    let _ = writeln!(
        s,
        "{runs} runs. Success = no collision and path coverage >= {:.0}%. Clearance = smallest true \
         distance from the body centre to the mesh over the run; the columns give its minimum, 5th \
         percentile and median over the runs. Nearest wall = smallest true distance along the four \
         horizontal axes (x+, x-, y+, y-), the distances the lidar keeps d_s from (min / median over runs). \
         Solver p99 = the runs' 99th-percentile step time \
         (median over runs / worst run).\n",
        100.0 * SUCCESS_COVERAGE
    );
    if duplicates > 0 {
        let _ = writeln!(
            s,
            "{duplicates} duplicate runs (same scenario, world, seed, noise, settings) were counted once.\n"
        );
    }
    s.push_str(
        "| scenario | runs | success | collisions | coverage (median) | clearance min [m] | p5 [m] | median [m] \
         | nearest wall min / median [m] | d_s [m] | solver p99 median / worst [us] | budget misses |\n",
    );
    s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for g in summaries {
        let _ =
            writeln!(
            s,
            "| {} | {} | {}/{} ({:.1}%) | {} | {} | {:.3} | {:.3} | {:.3} | {} | {} | {:.0} / {:.0} | {} |",
            g.group,
            g.runs,
            g.successes,
            g.runs,
            100.0 * g.success_rate(),
            g.collisions,
            g.coverage_median
                .map(|c| format!("{:.1}%", 100.0 * c))
                .unwrap_or_else(|| "-".into()),
            g.clearance_m[0],
            g.clearance_m[1],
            g.clearance_m[2],
            g.wall_m.map(|w| format!("{:.3} / {:.3}", w[0], w[1])).unwrap_or_else(|| "-".into()),
            g.safety_distance_m
                .map(|d| format!("{d:.2}"))
                .unwrap_or_else(|| "-".into()),
            g.solver_p99_us[0],
            g.solver_p99_us[1],
            g.budget_misses,
        );
    }
    if rows.iter().any(|r| r.controller != rows[0].controller) {
        s.push_str(&controllers_markdown(&summarize_by(
            rows,
            CampaignRow::family_group,
        )));
    }
    let failed: Vec<&CampaignRow> = rows.iter().filter(|r| !r.success()).collect();
    let _ = writeln!(s, "\n## Failed runs ({})\n", failed.len());
    if failed.is_empty() {
        s.push_str("None.\n");
    }
    for r in failed {
        s.push_str(&run_line(r));
    }
    if has_fault_columns(rows) {
        s.push_str(&fault_markdown(rows));
    }
    let mut closest: Vec<&CampaignRow> = rows.iter().collect();
    closest.sort_by(|a, b| a.min_clearance_m.total_cmp(&b.min_clearance_m));
    let _ = writeln!(s, "\n## Closest runs (smallest clearance)\n");
    for r in closest.into_iter().take(CLOSEST_RUNS) {
        s.push_str(&run_line(r));
    }
    s
}

fn opt_cell(v: Option<f64>, decimals: usize) -> String {
    v.map(|v| format!("{v:.decimals$}")).unwrap_or_else(|| "-".into())
}

/// The controllers' table: one line per controller, scenario family and noise setting.
/// Time to traverse = simulated time of the successful runs (median); mean speed = distance
/// flown over flight time (median over runs); control effort = RMS commanded tilt
/// `sqrt(phi_d^2 + theta_d^2)` [deg] and RMS thrust deviation from hover `T - g` [m/s^2]
/// over the run's steps (medians over runs).
pub fn controllers_markdown(families: &[ScenarioSummary]) -> String {
    // Family (and noise) first, then the controllers in their usual order.
    let rank = |g: &str| {
        let (controller, family) = g.split_once(" | ").unwrap_or((g, ""));
        let c = ["nmpc", "velocity-clamp", "potential-field"]
            .iter()
            .position(|k| *k == controller)
            .unwrap_or(3);
        (family.to_string(), c, controller.to_string())
    };
    let mut families: Vec<&ScenarioSummary> = families.iter().collect();
    families.sort_by_key(|g| rank(&g.group));
    let mut s = String::from(
        "\n## By controller and scenario family\n\n\
         Success = no collision and coverage >= 90%. Clearance = the runs' minimum true body clearance \
         (min / median over runs; the minimum is often the floor at take-off). Nearest wall = smallest true \
         distance along the horizontal axes (min / median over runs). Time to traverse = simulated time of the successful runs (median). \
         Mean speed = distance flown / flight time (median over runs). Control effort = RMS commanded \
         tilt sqrt(phi_d^2 + theta_d^2) and RMS thrust deviation from hover |T - g| over each run's \
         steps (medians over runs).\n\n\
         | controller \\| family | runs | success | collisions | clearance min / median [m] | nearest wall min / median [m] \
         | mean speed [m/s] | time to traverse [s] | tilt RMS [deg] | thrust dev. RMS [m/s^2] |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for g in families {
        let _ = writeln!(
            s,
            "| {} | {} | {}/{} ({:.1}%) | {} | {:.3} / {:.3} | {} | {} | {} | {} | {} |",
            g.group.replace('|', "\\|"),
            g.runs,
            g.successes,
            g.runs,
            100.0 * g.success_rate(),
            g.collisions,
            g.clearance_m[0],
            g.clearance_m[2],
            g.wall_m
                .map(|w| format!("{:.3} / {:.3}", w[0], w[1]))
                .unwrap_or_else(|| "-".into()),
            opt_cell(g.mean_speed_median_mps, 3),
            opt_cell(g.traverse_time_median_s, 1),
            opt_cell(g.tilt_rms_median_deg, 2),
            opt_cell(g.thrust_dev_rms_median_mps2, 3),
        );
    }
    s
}
