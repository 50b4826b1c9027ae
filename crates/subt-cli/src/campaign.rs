//! `subt campaign`: many seeds x scenarios (and random tunnels) flown in parallel, and
//! `subt campaign merge` of campaign directories into one table and a figure.
//!
//! The job list is the same on every machine ([`CampaignPlan::jobs`]); `--shard K/N` takes
//! every N-th job starting at the K-th, so a job array of N machines covers the campaign
//! once; on a cluster the shard comes from `SLURM_ARRAY_TASK_ID` or `JOB_COMPLETION_INDEX`
//! instead (`--shard env` or no `--shard`, [`shard_env`]). Each run is deterministic for its seed (sensor noise, gusts). Runs write
//! `OUT/runs/<scenario>/seed-NNNN/metrics.json` (plus `log.csv` and `world_outline.csv` with
//! `--log`, for `subt report`; `--figures` also draws them); a run whose `metrics.json`
//! already exists is skipped unless `--force`, so an interrupted shard can be restarted. At the end the shard is merged into
//! `OUT/campaign.csv`, `OUT/campaign.md` and `OUT/campaign.png`/`.svg`.
//!
//! `--controllers nmpc,velocity-clamp,potential-field` flies every job with each controller
//! (`run.controller`, `crates/subt-baselines`; a baseline's runs go to
//! `OUT/runs/<scenario>/<controller>/seed-NNNN`), and `--baseline KEY=VALUE` overrides a
//! `[baseline]` setting of every scenario (e.g. `potential_field.repulsive_gain_m3ps=0.5`,
//! for the tuning sweeps). Each `metrics.json` gets the `controller` and its
//! `control_effort` (RMS commanded tilt and thrust deviation from hover over the steps).
//!
//! Random tunnel `k` (`--random-tunnels K` gives `k = 1..=K`) is
//! `TunnelSpec::random(k, &settings)` flown with the controller, sensors, plant and references
//! of `paper_tunnel_6x4`, to the end of its path; `settings` are `RandomTunnelSettings::default()`
//! (widths 3.5-6 m, no blockage) unless `--tunnel-widths MIN,MAX`, `--blockage-probability P`
//! or `--full-blockage-fraction F` change them (`crates/subt-sim/src/world/random_tunnel.rs`).
//! `--floor-start` makes them take off from the floor at their start with the path at the
//! reference altitude, as the paper's trials do (without it they start hovering at half the
//! tunnel height, 0.5-1 m above the reference: with a thrust mismatch above 1 and no integral
//! action the vehicle then never comes down to within `mission.takeoff_tolerance_m` of it and
//! the take-off never ends). Its duration is `1.6 length_m / v + 30 s` without faults and, with `--faults random` or
//! `issue-mix`, `2 L / v + 60 s` with `L` the tunnel's main path (faults slow a flight down).
//!
//! **The fault campaign** (issue 11): `--faults random` gives every job a fault mix drawn from
//! its seed, `--faults issue-mix` the issue's fixed mix, `--faults none` (default) none
//! ([`fault_mix`] lists the families and ranges). `--perception planes|paper-axes|scenario`
//! sets `controller.perception.mode` of every job (default `planes`, the navigator users fly;
//! `scenario` keeps each scenario's own). Every run also writes `scenario.toml`, the effective
//! scenario with the mix in it (`subt sim --scenario RUN/scenario.toml` flies the run bitwise
//! again), and `metrics.json` gets `fault_mix` (mode, families, keys), `perception` and, for a
//! tunnel world, `tunnel` ([`tunnel_info`]: width, narrowest free width, blockage, whether it is
//! passable with `d_s`). A campaign directory holds one fault mode: fly another mode into
//! another `--out` and merge the two. The 2000-flight campaign of issue 11:
//!
//! ```text
//! subt campaign --random-tunnels 600 --seeds 3 --tunnel-widths 2.5,6 --floor-start \
//!     --blockage-probability 0.3 --full-blockage-fraction 0.2 --faults random --out c_rand
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use subt_core::Settings;
use subt_report::campaign::{merge, CampaignPlan, Job, Manifest, Shard};
use subt_sim::runner::{
    world_outline, write_log_csv, write_outline_csv, ClosedLoop, ControllerKind, LogRow, Scenario,
};

use crate::sim::load_scenario;

pub mod fault_mix;
mod jobs;
mod shard_env;
pub mod tunnel_info;

use fault_mix::FaultMode;
use jobs::{job_scenario, tunnel_settings, JobSetup, RandomTunnels};

/// Scenario whose settings the random tunnels are flown with.
const RANDOM_TUNNEL_TEMPLATE: &str = "paper_tunnel_6x4";

/// `on` or `off`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnOff {
    /// Enabled.
    On,
    /// Disabled.
    Off,
}

/// `--perception`: the perception mode every job flies.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PerceptionArg {
    /// Constraint planes (`controller.perception.mode = "planes"`).
    Planes,
    /// The paper's five axis distances.
    PaperAxes,
    /// Each scenario's own setting.
    Scenario,
}

/// Arguments of `subt campaign`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct CampaignArgs {
    /// `merge`: merge campaign directories.
    #[command(subcommand)]
    pub command: Option<CampaignCommand>,
    /// Number of seeds per scenario; the seeds are 1..=N (see `--first-seed`).
    #[arg(long, default_value_t = 100)]
    pub seeds: u64,
    /// Scenarios, comma-separated: shipped names or TOML files.
    #[arg(long, value_delimiter = ',')]
    pub scenarios: Vec<String>,
    /// Also fly K random tunnels (tunnel seeds 1..=K), each with every seed.
    #[arg(long, default_value_t = 0)]
    pub random_tunnels: u64,
    /// Sensor noise: `on` keeps each scenario's sensors, `off` makes them ideal.
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub noise: OnOff,
    /// This machine's share of the campaign, K/N (1-based); `env` or absent: from a Slurm job
    /// array or Kubernetes Indexed Job's variables, else 1/1 (see `campaign/shard_env.rs`).
    #[arg(long)]
    pub shard: Option<String>,
    /// Number of shards N of a Kubernetes Indexed Job (or `SUBT_CAMPAIGN_SHARDS`).
    #[arg(long)]
    pub shards: Option<usize>,
    /// Campaign directory to write.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Keep each run's `log.csv` and `world_outline.csv` (off by default to save disk).
    #[arg(long)]
    pub log: bool,
    /// Also draw each run's figures (`subt report`), which implies `--log`.
    #[arg(long)]
    pub figures: bool,
    /// Override every scenario's duration [s] (short campaigns for testing).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Re-run jobs whose `metrics.json` already exists.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Controllers, comma-separated, each flying every job: `nmpc`, `velocity-clamp`,
    /// `potential-field`.
    #[arg(long, value_delimiter = ',', default_value = "nmpc")]
    pub controllers: Vec<String>,
    /// First seed: the seeds are `S..S+N` (`--seeds N`), e.g. tuning on seeds the evaluation
    /// does not fly.
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// First random tunnel: the tunnels are `T..T+K` (`--random-tunnels K`).
    #[arg(long, default_value_t = 1)]
    pub first_tunnel: u64,
    /// Override a `[baseline]` setting of every scenario, `SECTION.KEY=VALUE` (TOML value),
    /// e.g. `velocity_clamp.cp_dist_m=0.8`; repeatable.
    #[arg(long = "baseline", value_name = "KEY=VALUE")]
    pub baseline_overrides: Vec<String>,
    /// Fault mix of every job: `none`, `random` (drawn per job from its seed; the families and
    /// ranges: `crates/subt-cli/src/campaign/fault_mix.rs`) or `issue-mix` (issue 11's: 20 %
    /// lidar dropouts, 10 % bursts, 0.1 s lidar latency, 30 % flow dropouts, thrust x1.15,
    /// gusts 0.5 m/s).
    #[arg(long, value_enum, default_value_t = FaultMode::None)]
    pub faults: FaultMode,
    /// Perception mode of every job (`controller.perception.mode`); `scenario` keeps each
    /// scenario's own.
    #[arg(long, value_enum, default_value_t = PerceptionArg::Planes)]
    pub perception: PerceptionArg,
    /// Width range of the random tunnels, `MIN,MAX` in m (default 3.5,6).
    #[arg(long, value_delimiter = ',', value_name = "MIN,MAX")]
    pub tunnel_widths: Option<Vec<f64>>,
    /// Probability that a random tunnel gets one blockage (a rock-fall leaving a gap, or a full
    /// one); default 0.
    #[arg(long, default_value_t = 0.0)]
    pub blockage_probability: f64,
    /// Of the random tunnels' blockages, the fraction that closes the tunnel; default 0.
    #[arg(long, default_value_t = 0.0)]
    pub full_blockage_fraction: f64,
    /// Random tunnels take off from the floor at their start, with the path at the reference
    /// altitude (as the paper's trials); without it they start hovering at half the tunnel
    /// height, above the 1 m reference (the original random tunnels).
    #[arg(long)]
    pub floor_start: bool,
}

/// Subcommands of `subt campaign`.
#[derive(clap::Subcommand, Debug)]
pub enum CampaignCommand {
    /// Merge campaign directories (e.g. one per shard) into one table and figure.
    Merge(MergeArgs),
    /// Draw runs flown on the same tunnel (with `--log`) into one figure, `comparison.png`.
    Compare(CompareArgs),
}

/// Arguments of `subt campaign compare`.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// Run directories (each with `log.csv`, `metrics.json`, `world_outline.csv`).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Figure title.
    #[arg(long, default_value = "Two flights on one tunnel")]
    pub title: String,
    /// Where to write `comparison.png`/`.svg`.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `subt campaign merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Campaign directories (every `metrics.json` below them is read).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write `campaign.csv`, `campaign.md` and `campaign.png`/`.svg`.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `subt campaign` or `subt campaign merge`.
pub fn run(args: &CampaignArgs, settings: &Settings) -> anyhow::Result<()> {
    match &args.command {
        Some(CampaignCommand::Merge(m)) => run_merge(&m.dirs, &m.out),
        Some(CampaignCommand::Compare(c)) => {
            let figure = subt_report::campaign::ComparisonFigure::read(&c.runs, &c.title)?;
            for p in subt_report::figures::write_figure(&c.out, &figure)? {
                eprintln!("wrote {}", p.display());
            }
            Ok(())
        }
        None => run_campaign(args, settings),
    }
}

fn run_merge(dirs: &[PathBuf], out: &Path) -> anyhow::Result<()> {
    let outcome = merge(dirs, out)?;
    // A closed stdout (`... | head`) is not an error: the files are written.
    let _ = std::io::stdout().lock().write_all(outcome.markdown().as_bytes());
    for p in &outcome.written {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

/// The control effort of a run: RMS commanded tilt `sqrt(phi_d^2 + theta_d^2)` [deg] and RMS
/// thrust deviation from hover `T - g` [m/s^2] over its steps.
fn control_effort(rows: &[LogRow], gravity_mps2: f64) -> serde_json::Value {
    let n = rows.len().max(1) as f64;
    let tilt2: f64 = rows
        .iter()
        .map(|r| r.command.roll_rad.powi(2) + r.command.pitch_rad.powi(2))
        .sum();
    let thrust2: f64 = rows
        .iter()
        .map(|r| (r.command.thrust_mps2 - gravity_mps2).powi(2))
        .sum();
    serde_json::json!({
        "tilt_rms_deg": (tilt2 / n).sqrt().to_degrees(),
        "thrust_dev_rms_mps2": (thrust2 / n).sqrt(),
    })
}

/// Flies one job and writes its files into a staging folder, then moves them into place.
fn fly(job: &Job, setup: &JobSetup, out: &Path, log: bool, figures: bool) -> anyhow::Result<bool> {
    let scenario = &setup.scenario;
    let scenario_toml = scenario
        .to_toml_string()
        .context("writing the effective scenario")?;
    let dir = job.run_dir(out);
    let mut closed_loop = ClosedLoop::selected(scenario).context("setting up the run")?;
    let outline = log.then(|| {
        let world = closed_loop.world();
        let p = closed_loop.plant().state().position_world_m;
        let floor = world.floor_height_below_m(p, 50.0).unwrap_or(p[2]);
        world_outline(world, floor + scenario.reference.altitude)
    });
    closed_loop.run_to_end();
    let outcome = closed_loop.finish();
    let parent = dir.parent().context("run directory has no parent")?;
    std::fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
    let staging = parent.join(format!(".seed-{:04}.partial-{}", job.seed, std::process::id()));
    std::fs::create_dir_all(&staging).with_context(|| format!("creating {}", staging.display()))?;
    let write = || -> anyhow::Result<Vec<&'static str>> {
        let mut files = vec!["metrics.json", "scenario.toml"];
        std::fs::write(staging.join("scenario.toml"), &scenario_toml).context("writing scenario.toml")?;
        let mut metrics = serde_json::to_value(&outcome.metrics).context("serializing metrics")?;
        if let Some(m) = metrics.as_object_mut() {
            m.insert("controller".into(), scenario.run.controller.as_str().into());
            m.insert(
                "control_effort".into(),
                control_effort(&outcome.rows, scenario.controller.model.gravity_mps2),
            );
            m.insert("fault_mix".into(), setup.mix.to_json());
            let mode = serde_json::to_value(scenario.controller.perception.mode).unwrap_or_default();
            m.insert("perception".into(), mode);
            if let Some(t) = tunnel_info::of(scenario) {
                m.insert("tunnel".into(), t);
            }
        }
        let text = serde_json::to_string_pretty(&metrics).context("serializing metrics")?;
        std::fs::write(staging.join("metrics.json"), text + "\n").context("writing metrics.json")?;
        if let Some(outline) = &outline {
            let mut f = std::io::BufWriter::new(std::fs::File::create(staging.join("log.csv"))?);
            write_log_csv(&mut f, &outcome.rows).context("writing log.csv")?;
            f.flush().context("writing log.csv")?;
            let mut f = std::io::BufWriter::new(std::fs::File::create(staging.join("world_outline.csv"))?);
            write_outline_csv(&mut f, outline).context("writing world_outline.csv")?;
            f.flush().context("writing world_outline.csv")?;
            files.extend(["log.csv", "world_outline.csv"]);
        }
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        // metrics.json last: its presence marks a finished run.
        for file in files.iter().rev() {
            std::fs::rename(staging.join(file), dir.join(file))
                .with_context(|| format!("moving {file} into {}", dir.display()))?;
        }
        Ok(files)
    };
    let result = write();
    let _ = std::fs::remove_dir_all(&staging);
    result?;
    if figures {
        subt_report::render_run(&dir).with_context(|| format!("drawing the figures of {}", dir.display()))?;
    }
    Ok(outcome.metrics.collided)
}

fn run_campaign(args: &CampaignArgs, settings: &Settings) -> anyhow::Result<()> {
    let Some(out) = &args.out else {
        bail!("--out DIR is required (or use `subt campaign merge`)");
    };
    let shard: Shard =
        shard_env::resolve_shard(args.shard.as_deref(), args.shards, |v| std::env::var(v).ok())?;
    let plan = CampaignPlan {
        scenarios: args.scenarios.iter().map(|s| s.trim().to_string()).collect(),
        seeds: args.seeds,
        random_tunnels: args.random_tunnels,
        noise: args.noise == OnOff::On,
        controllers: args.controllers.iter().map(|c| c.trim().to_string()).collect(),
        first_seed: args.first_seed,
        first_tunnel: args.first_tunnel,
    };
    plan.validate()?;
    for c in &plan.controllers {
        c.parse::<ControllerKind>()
            .map_err(|e| anyhow::anyhow!("--controllers: {e}"))?;
    }
    // Load every scenario once, before any run, so a typo fails fast.
    let named: Vec<(String, Scenario)> = plan
        .scenarios
        .iter()
        .map(|name| load_scenario(name, settings).map(|s| (name.clone(), s)))
        .collect::<anyhow::Result<_>>()?;
    let template = if plan.random_tunnels > 0 {
        Some(load_scenario(RANDOM_TUNNEL_TEMPLATE, settings)?)
    } else {
        None
    };
    let tunnels = RandomTunnels {
        settings: tunnel_settings(args)?,
        faults: args.faults != FaultMode::None,
        floor_start: args.floor_start,
    };
    let jobs = plan.shard_jobs(shard);
    // Build every job's scenario up front too (validation errors name the job).
    let work: Vec<(Job, JobSetup)> = jobs
        .into_iter()
        .map(|job| {
            let s = job_scenario(&job, &named, template.as_ref(), &tunnels, args)
                .with_context(|| format!("{} seed {}", job.scenario_dir_name(), job.seed))?;
            Ok((job, s))
        })
        .collect::<anyhow::Result<_>>()?;
    Manifest {
        plan: plan.clone(),
        shard,
        jobs: work.len(),
        logs: args.log || args.figures,
    }
    .write(out)?;

    let todo: Vec<&(Job, JobSetup)> = work
        .iter()
        .filter(|(job, _)| args.force || !job.run_dir(out).join("metrics.json").is_file())
        .collect();
    let skipped = work.len() - todo.len();
    eprintln!(
        "campaign shard {shard}: {} jobs ({} to fly, {skipped} already done) into {}",
        work.len(),
        todo.len(),
        out.display()
    );
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(todo.len() as u64), ProgressDrawTarget::stderr())
    };
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {msg}  [{elapsed} / ~{eta}]")
    {
        bar.set_style(style);
    }
    let collisions = AtomicUsize::new(0);
    let started = Instant::now();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .context("starting the worker threads")?;
    let failures: Vec<String> = pool.install(|| {
        todo.par_iter()
            .filter_map(|(job, scenario)| {
                let result = fly(job, scenario, out, args.log || args.figures, args.figures);
                bar.inc(1);
                match result {
                    Ok(collided) => {
                        if collided {
                            collisions.fetch_add(1, Ordering::Relaxed);
                        }
                        bar.set_message(format!("{} collisions", collisions.load(Ordering::Relaxed)));
                        None
                    }
                    Err(e) => Some(format!("{} seed {}: {e:#}", job.scenario_dir_name(), job.seed)),
                }
            })
            .collect()
    });
    bar.finish_and_clear();
    eprintln!(
        "flew {} runs in {:.1} s wall ({} collisions, {} errors)",
        todo.len() - failures.len(),
        started.elapsed().as_secs_f64(),
        collisions.load(Ordering::Relaxed),
        failures.len()
    );
    for f in &failures {
        eprintln!("error: {f}");
    }
    if work.len() - failures.len() > 0 {
        run_merge(std::slice::from_ref(out), out)?;
    }
    if !failures.is_empty() {
        bail!("{} of {} runs failed", failures.len(), work.len());
    }
    Ok(())
}
