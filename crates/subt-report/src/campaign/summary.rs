//! Per-scenario statistics of a campaign.

use super::merge::CampaignRow;

/// Path coverage a run needs to count as a success (with no collision).
pub const SUCCESS_COVERAGE: f64 = 0.9;

/// The workspace's one quantile rule (nearest rank, `crates/subt-core/src/stats.rs`).
pub use subt_core::stats::quantile;

/// One scenario (and noise setting) of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioSummary {
    /// Scenario name, with the noise setting when known ([`CampaignRow::group`]).
    pub group: String,
    /// Runs.
    pub runs: usize,
    /// Runs with no collision and coverage >= [`SUCCESS_COVERAGE`].
    pub successes: usize,
    /// Runs that touched the mesh.
    pub collisions: usize,
    /// Median path coverage over the runs that have one.
    pub coverage_median: Option<f64>,
    /// Minimum true clearance over the runs: min, 5th percentile, median [m].
    pub clearance_m: [f64; 3],
    /// Nearest wall along the horizontal axes over the runs: min and median [m].
    pub wall_m: Option<[f64; 2]>,
    /// Safety distance `d_s` [m] of the group (the smallest if runs differ).
    pub safety_distance_m: Option<f64>,
    /// The runs' p99 step time: median over runs and worst run [us].
    pub solver_p99_us: [f64; 2],
    /// Steps over budget, summed over the runs.
    pub budget_misses: u64,
    /// Every run's minimum clearance [m] with its success, for the figure.
    pub clearances: Vec<(f64, bool)>,
    /// Every run's nearest horizontal wall [m] with its success, for the figure.
    pub walls: Vec<(f64, bool)>,
    /// Median over the runs of the mean speed [m/s].
    pub mean_speed_median_mps: Option<f64>,
    /// Median simulated time of the successful runs [s] (time to traverse).
    pub traverse_time_median_s: Option<f64>,
    /// Median over the runs of the RMS commanded tilt [deg].
    pub tilt_rms_median_deg: Option<f64>,
    /// Median over the runs of the RMS thrust deviation from hover [m/s^2].
    pub thrust_dev_rms_median_mps2: Option<f64>,
}

impl ScenarioSummary {
    /// `successes / runs`.
    pub fn success_rate(&self) -> f64 {
        if self.runs == 0 {
            0.0
        } else {
            self.successes as f64 / self.runs as f64
        }
    }
}

/// Groups `rows` by [`CampaignRow::group`], in order of first appearance.
pub fn summarize(rows: &[CampaignRow]) -> Vec<ScenarioSummary> {
    summarize_by(rows, CampaignRow::group)
}

fn median_of(values: impl Iterator<Item = f64>) -> Option<f64> {
    let v: Vec<f64> = values.collect();
    (!v.is_empty()).then(|| quantile(&v, 0.5))
}

/// Groups `rows` by `key` (e.g. [`CampaignRow::family_group`]), in order of first appearance.
pub fn summarize_by(rows: &[CampaignRow], key: impl Fn(&CampaignRow) -> String) -> Vec<ScenarioSummary> {
    let mut groups: Vec<String> = Vec::new();
    for r in rows {
        let g = key(r);
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    groups
        .into_iter()
        .map(|group| {
            let members: Vec<&CampaignRow> = rows.iter().filter(|r| key(r) == group).collect();
            let clearance: Vec<f64> = members.iter().map(|r| r.min_clearance_m).collect();
            let walls: Vec<(f64, bool)> = members
                .iter()
                .filter_map(|r| r.min_wall_true_m.map(|w| (w, r.success())))
                .collect();
            let wall_values: Vec<f64> = walls.iter().map(|w| w.0).collect();
            let coverage: Vec<f64> = members.iter().filter_map(|r| r.path_coverage).collect();
            let p99: Vec<f64> = members.iter().map(|r| r.solver_us[1]).collect();
            ScenarioSummary {
                runs: members.len(),
                successes: members.iter().filter(|r| r.success()).count(),
                collisions: members.iter().filter(|r| r.collided).count(),
                coverage_median: (!coverage.is_empty()).then(|| quantile(&coverage, 0.5)),
                clearance_m: [
                    quantile(&clearance, 0.0),
                    quantile(&clearance, 0.05),
                    quantile(&clearance, 0.5),
                ],
                wall_m: (!wall_values.is_empty())
                    .then(|| [quantile(&wall_values, 0.0), quantile(&wall_values, 0.5)]),
                walls,
                safety_distance_m: members
                    .iter()
                    .filter_map(|r| r.safety_distance_m)
                    .reduce(f64::min),
                solver_p99_us: [quantile(&p99, 0.5), quantile(&p99, 1.0)],
                budget_misses: members.iter().map(|r| r.budget_misses).sum(),
                clearances: members.iter().map(|r| (r.min_clearance_m, r.success())).collect(),
                mean_speed_median_mps: median_of(members.iter().filter_map(|r| r.mean_speed_mps)),
                traverse_time_median_s: median_of(
                    members
                        .iter()
                        .filter(|r| r.success())
                        .filter_map(|r| r.simulated_s),
                ),
                tilt_rms_median_deg: median_of(members.iter().filter_map(|r| r.tilt_rms_deg)),
                thrust_dev_rms_median_mps2: median_of(members.iter().filter_map(|r| r.thrust_dev_rms_mps2)),
                group,
            }
        })
        .collect()
}
