//! `subt sim`: fly one scenario in closed loop and write its run directory.
//!
//! `--scenario NAME|FILE`: a TOML file, or a name looked up as `scenarios/NAME.toml` in the
//! current directory, then in the repository, then among the scenarios embedded in the
//! binary. `--config` (global) is the base the scenario's `[controller]` overrides.
//!
//! The run directory gets `log.csv` (one row per control step), `metrics.json`,
//! `world_outline.csv` (walls cut at flight height and the centreline, for a top view) and
//! `scenario.toml` (the effective scenario, every default written out: `subt sim --scenario
//! DIR/scenario.toml` flies the same run). Everything is written into a staging folder
//! next to DIR first and moved in only when complete, so an error leaves nothing
//! half-written.
//!
//! `--link mavlink:URL [--lockstep] [--autopilot px4|ardupilot]`: the simulator plays the
//! flight controller over MAVLink and a separate `subt fly` is the navigator
//! (`sim_link.rs`); the run directory is the same, `metrics.json` gets a `link` object with
//! the flight controller's and the link's counters, and the estimate columns of `log.csv`
//! are the flight controller's estimate (the navigator's own is in its `subt fly --log`).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use subt_core::Settings;
use subt_mavlink::autopilot_sim::Personality;
use subt_sim::runner::{
    world_outline, write_log_csv, write_outline_csv, ClosedLoop, Controller, OutlineSegment, RunMetrics,
    RunOutcome, Scenario, AXIS_NAMES, SHIPPED_SCENARIOS,
};

use crate::sim_link::{self, LinkOptions, MavlinkController};

/// Arguments of `subt sim`.
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// Scenario: a shipped name (e.g. `paper_tunnel_6x4`) or a TOML file.
    #[arg(long)]
    pub scenario: String,
    /// Run directory to write (created if missing; its files of the same names are replaced).
    #[arg(long)]
    pub out: PathBuf,
    /// Overrides `[run] seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Overrides `[run] duration` [s].
    #[arg(long)]
    pub duration: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Play the flight controller over MAVLink (`mavlink:udpout:127.0.0.1:14540`); the
    /// navigator is a separate `subt fly --mavlink udpin:...` process.
    #[arg(long)]
    pub link: Option<String>,
    /// With `--link`: tick each control period and wait for the answering setpoint (pair
    /// with `subt fly --lockstep`) instead of running in real time.
    #[arg(long, requires = "link")]
    pub lockstep: bool,
    /// With `--link`: the flight controller's firmware, `px4` (default) or `ardupilot`.
    #[arg(long, requires = "link")]
    pub autopilot: Option<String>,
    /// With `--link`: no simulated pilot (the navigator must switch the mode and arm,
    /// `subt fly --engage`).
    #[arg(long, requires = "link")]
    pub no_pilot: bool,
    /// With `--link` and `ardupilot`: `GUID_OPTIONS` (default 8: thrust is a thrust; 0:
    /// a climb rate).
    #[arg(long, requires = "link")]
    pub guid_options: Option<u32>,
    /// With `--link`: the flight controller's hover throttle (`MPC_THR_HOVER`), default 0.5.
    #[arg(long, requires = "link")]
    pub hover_throttle: Option<f64>,
    /// Also write the run as `run.mcap` (rosbag2 MCAP with ROS 2 messages, `sim_mcap.rs`).
    #[arg(long, conflicts_with = "link")]
    pub mcap: bool,
}

/// Files written into the run directory.
const RUN_FILES: [&str; 4] = ["log.csv", "metrics.json", "world_outline.csv", "scenario.toml"];

/// Finds and parses the scenario: a file, `scenarios/NAME.toml` (current directory, then
/// repository), or an embedded shipped scenario.
pub(crate) fn load_scenario(arg: &str, controller_base: &Settings) -> anyhow::Result<Scenario> {
    let as_path = Path::new(arg);
    let looks_like_file = arg.ends_with(".toml") || arg.contains('/') || arg.contains('\\');
    let candidates: Vec<PathBuf> = if looks_like_file {
        vec![as_path.to_path_buf()]
    } else {
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        vec![
            Path::new("scenarios").join(format!("{arg}.toml")),
            repo.join(format!("{arg}.toml")),
        ]
    };
    for path in &candidates {
        if path.is_file() {
            let text =
                std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or(arg);
            let base = path.parent().unwrap_or(Path::new("."));
            return Ok(Scenario::from_toml_str(
                &text,
                stem,
                &path.display().to_string(),
                base,
                controller_base,
            )?);
        }
    }
    if looks_like_file {
        bail!("scenario file `{arg}` not found");
    }
    let Some((_, text)) = SHIPPED_SCENARIOS.iter().find(|(n, _)| *n == arg) else {
        let known: Vec<&str> = SHIPPED_SCENARIOS.iter().map(|(n, _)| *n).collect();
        bail!(
            "no scenario `{arg}`: not a file, not scenarios/{arg}.toml, not shipped ({})",
            known.join(", ")
        );
    };
    Ok(Scenario::from_toml_str(
        text,
        arg,
        &format!("scenarios/{arg}.toml (embedded)"),
        Path::new("."),
        controller_base,
    )?)
}

/// Runs `subt sim`.
pub fn run(args: &SimArgs, settings: &Settings) -> anyhow::Result<()> {
    let mut scenario = load_scenario(&args.scenario, settings)?;
    if let Some(seed) = args.seed {
        scenario.run.seed = seed;
    }
    if let Some(duration) = args.duration {
        scenario.run.duration = duration;
    }
    scenario
        .validate("--seed/--duration")
        .context("after the command-line overrides")?;
    let scenario_toml = scenario.to_toml_string()?;
    let mut bag = None;
    let flown = match &args.link {
        None if args.mcap => {
            let recorder = crate::sim_mcap::Recorder::create(&scenario, &args.out)?;
            let closed_loop =
                ClosedLoop::with_controller(&scenario, recorder).context("setting up the run")?;
            fly(closed_loop, &scenario, args.quiet, |c| {
                bag = Some(c.finish());
                None
            })
        }
        None => fly(
            ClosedLoop::new(&scenario).context("setting up the run")?,
            &scenario,
            args.quiet,
            |_| None,
        ),
        Some(link) => {
            let opts = link_options(args, link)?;
            let controller = MavlinkController::open(opts, &scenario)?;
            let closed_loop =
                ClosedLoop::with_controller(&scenario, controller).context("setting up the run")?;
            fly(closed_loop, &scenario, args.quiet, |c| Some(c.report()))
        }
    };
    let (outcome, outline, wall_s, link_report) = flown;
    write_run_dir(
        &args.out,
        &outcome,
        &outline,
        &scenario_toml,
        link_report.as_ref(),
    )?;
    if let Some(partial) = bag {
        crate::sim_mcap::install(&partial?, &args.out)?;
    }
    subt_report::render_run(&args.out)
        .with_context(|| format!("drawing the figures of {}", args.out.display()))?;
    print_summary(&outcome.metrics, wall_s, &args.out);
    Ok(())
}

/// `--link` and its options.
fn link_options(args: &SimArgs, link: &str) -> anyhow::Result<LinkOptions> {
    let url = sim_link::parse_link(link)?;
    let autopilot = match &args.autopilot {
        Some(a) => sim_link::parse_autopilot(a)?,
        None => subt_mavlink::Autopilot::Px4,
    };
    let hover_throttle = args.hover_throttle.unwrap_or(0.5);
    if !(hover_throttle > 0.0 && hover_throttle <= 1.0) {
        bail!("bad value for `--hover-throttle`: must be in (0, 1], got {hover_throttle}");
    }
    let mut personality = Personality::new(autopilot, hover_throttle);
    personality.pilot_engages = !args.no_pilot;
    if let Some(g) = args.guid_options {
        personality.guid_options = g;
    }
    Ok(LinkOptions {
        url,
        lockstep: args.lockstep,
        personality,
        step_timeout_s: 2.0,
        connect_timeout_s: 30.0,
        verbose: !args.quiet,
    })
}

/// Flies the run to its end: the outcome, the map, the wall time and what `report` makes of
/// the controller.
fn fly<C: Controller>(
    mut closed_loop: ClosedLoop<C>,
    scenario: &Scenario,
    quiet: bool,
    report: impl FnOnce(&C) -> Option<serde_json::Value>,
) -> (RunOutcome, Vec<OutlineSegment>, f64, Option<serde_json::Value>) {
    let outline = {
        let world = closed_loop.world();
        let p = closed_loop.plant().state().position_world_m;
        let floor = world.floor_height_below_m(p, 50.0).unwrap_or(p[2]);
        world_outline(world, floor + scenario.reference.altitude)
    };
    let bar = progress_bar(closed_loop.step_count(), quiet);
    let started = Instant::now();
    let mut k = 0u64;
    while closed_loop.step() {
        k += 1;
        if k.is_multiple_of(20) {
            bar.set_position(k);
            if let Some(row) = closed_loop.rows().last() {
                bar.set_message(format!("t {:6.1} s  {}", row.t_s, row.mission_phase));
            }
        }
    }
    let wall_s = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let extra = report(closed_loop.controller());
    (closed_loop.finish(), outline, wall_s, extra)
}

fn progress_bar(steps: u64, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(steps), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {msg}  [{elapsed}]") {
        bar.set_style(style);
    }
    bar
}

/// Writes every file into a staging folder, then moves them into `out`.
fn write_run_dir(
    out: &Path,
    outcome: &RunOutcome,
    outline: &[OutlineSegment],
    scenario_toml: &str,
    link: Option<&serde_json::Value>,
) -> anyhow::Result<()> {
    let name = out
        .file_name()
        .and_then(|n| n.to_str())
        .filter(|n| !n.is_empty() && *n != "..")
        .unwrap_or("run");
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&parent).with_context(|| format!("creating {}", parent.display()))?;
    let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
    let result = write_files(&staging, outcome, outline, scenario_toml, link).and_then(|()| {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        for file in RUN_FILES {
            std::fs::rename(staging.join(file), out.join(file))
                .with_context(|| format!("moving {file} into {}", out.display()))?;
        }
        Ok(())
    });
    let _ = std::fs::remove_dir_all(&staging);
    result
}

fn write_files(
    dir: &Path,
    outcome: &RunOutcome,
    outline: &[OutlineSegment],
    scenario_toml: &str,
    link: Option<&serde_json::Value>,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let create = |file: &str| -> anyhow::Result<std::io::BufWriter<std::fs::File>> {
        let path = dir.join(file);
        let f = std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        Ok(std::io::BufWriter::new(f))
    };
    let mut log = create("log.csv")?;
    write_log_csv(&mut log, &outcome.rows).context("writing log.csv")?;
    log.flush().context("writing log.csv")?;
    let mut metrics = create("metrics.json")?;
    match link {
        None => serde_json::to_writer_pretty(&mut metrics, &outcome.metrics),
        Some(link) => {
            let mut value = serde_json::to_value(&outcome.metrics).context("writing metrics.json")?;
            if let Some(m) = value.as_object_mut() {
                m.insert("link".to_string(), link.clone());
            }
            serde_json::to_writer_pretty(&mut metrics, &value)
        }
    }
    .context("writing metrics.json")?;
    writeln!(metrics).context("writing metrics.json")?;
    metrics.flush().context("writing metrics.json")?;
    let mut map = create("world_outline.csv")?;
    write_outline_csv(&mut map, outline).context("writing world_outline.csv")?;
    map.flush().context("writing world_outline.csv")?;
    std::fs::write(dir.join("scenario.toml"), scenario_toml).context("writing scenario.toml")?;
    Ok(())
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or("-".to_string(), |v| format!("{v:.decimals$}"))
}

fn print_summary(m: &RunMetrics, wall_s: f64, out: &Path) {
    let mut rows: Vec<(String, String)> = vec![
        ("scenario".into(), format!("{} (seed {})", m.scenario, m.seed)),
        ("world".into(), m.world.clone()),
        ("solver backend".into(), m.solver_backend.clone()),
        (
            "ended".into(),
            format!("{} at {:.1} s ({})", m.end_reason, m.simulated_s, m.final_phase),
        ),
        (
            "collided".into(),
            match m.first_collision_s {
                Some(t) => format!("YES, first at {t:.2} s"),
                None => "no".into(),
            },
        ),
        (
            "min clearance (in flight)".into(),
            format!(
                "{:.3} m at {:.1} s (d_s = {} m)",
                m.min_clearance_m, m.min_clearance_at_s, m.safety_distance_m
            ),
        ),
        (
            "path coverage".into(),
            m.path_coverage
                .map_or("-".into(), |c| format!("{:.1} %", 100.0 * c)),
        ),
        (
            "distance, mean speed".into(),
            format!("{:.1} m, {:.2} m/s", m.distance_travelled_m, m.mean_speed_mps),
        ),
        (
            "step wall time median / p99 / p99.9 / max".into(),
            format!(
                "{:.0} / {:.0} / {:.0} / {:.0} us",
                m.solver_us.median, m.solver_us.p99, m.solver_us.p999, m.solver_us.max
            ),
        ),
        (
            "step CPU time median / p99 / p99.9 / max".into(),
            format!(
                "{:.0} / {:.0} / {:.0} / {:.0} us",
                m.solver_cpu_us.median, m.solver_cpu_us.p99, m.solver_cpu_us.p999, m.solver_cpu_us.max
            ),
        ),
        (
            "solver iterations median / p99 / p99.9 / max".into(),
            format!(
                "{:.0} / {:.0} / {:.0} / {:.0}",
                m.solver_iterations.median,
                m.solver_iterations.p99,
                m.solver_iterations.p999,
                m.solver_iterations.max
            ),
        ),
    ];
    if let Some(c) = &m.cloud_cpu_us {
        rows.push((
            "3D sweep on arrival CPU median / p99 / max".into(),
            format!(
                "{:.0} / {:.0} / {:.0} us (not in the step)",
                c.median, c.p99, c.max
            ),
        ));
    }
    rows.extend([
        (
            "budget misses, fallbacks (held plan)".into(),
            format!(
                "{} (budget {:.0} us), {} ({})",
                m.budget_misses, m.solve_budget_us, m.fallbacks, m.held_plans
            ),
        ),
        (
            "real-time factor".into(),
            format!("{:.0}x ({wall_s:.2} s wall)", m.simulated_s / wall_s.max(1e-9)),
        ),
    ]);
    let axes = [m.axes.dxp, m.axes.dxm, m.axes.dyp, m.axes.dym, m.axes.dzp];
    let width = rows.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
    println!("run written to {}", out.display());
    for (k, v) in &rows {
        println!("  {k:<width$}  {v}");
    }
    println!(
        "  {:<6} {:>14} {:>10} {:>16}",
        "axis", "min measured m", "min true m", "true < d_s (s)"
    );
    for (name, a) in AXIS_NAMES.iter().zip(axes) {
        println!(
            "  {:<6} {:>14} {:>10} {:>16.2}",
            name,
            opt(a.min_measured_m, 3),
            opt(a.min_true_m, 3),
            a.time_closer_than_ds_s
        );
    }
}
