//! Campaigns: many seeds x scenarios (and random tunnels), split into shards, and the merge
//! of their `metrics.json` files into one table, a markdown summary and a figure.
//!
//! The plan ([`CampaignPlan`], [`Shard`], [`Job`]) is pure data, so every machine of a job
//! array computes the same job list and takes its share; running a job is the caller's
//! (`subt campaign` runs them with subt-sim). A campaign directory holds `campaign.json`
//! ([`Manifest`]) and `runs/<scenario>/seed-NNNN/metrics.json`.
//!
//! A run **succeeds** when the body never touched the mesh and the path coverage is at
//! least [`SUCCESS_COVERAGE`] (a run without coverage, i.e. a world without a path, fails).

mod compare;
mod faults;
mod faults_figure;
mod figure;
mod merge;
mod plan;
mod summary;

pub use compare::ComparisonFigure;
pub use faults::{fault_markdown, has_fault_columns, FaultColumns, WALL_TOLERANCE_M};
pub use faults_figure::ClearanceHistogram;
pub use figure::CampaignFigure;
pub use merge::{
    collect_rows, controllers_markdown, merge, rows_csv, summary_markdown, CampaignRow, MergeOutcome,
    CAMPAIGN_CSV, SUMMARY_MD,
};
pub use plan::{
    CampaignPlan, Job, JobScenario, Manifest, Shard, DEFAULT_CONTROLLER, MANIFEST_FILE,
    RANDOM_TUNNEL_SCENARIO,
};
pub use summary::{quantile, summarize, summarize_by, ScenarioSummary, SUCCESS_COVERAGE};
