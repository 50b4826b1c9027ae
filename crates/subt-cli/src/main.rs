//! `subt`: the command-line front of subt-nmpc.
//!
//! * `subt solve`: solve OCP instances (anchors format) and write JSON results;
//! * `subt replay`: perception and heading correction over a recorded scan log;
//! * `subt bench`: solve-time and accuracy benchmark over the anchor instances;
//! * `subt sim`: fly a scenario in closed loop and write its run directory.

mod atomic_write;
mod bench;
mod campaign;
mod fly;
mod instances;
mod node;
mod replay;
mod replay_mcap;
mod report;
mod runner;
mod settings_file;
mod sim;
mod sim_link;
mod sim_mcap;
mod solve;

use clap::{Parser, Subcommand};
use subt_core::Settings;

/// subt-nmpc: NMPC navigation for MAVs in subterranean tunnels (Mansouri et al., IFAC 2020).
#[derive(Parser, Debug)]
#[command(name = "subt", version, about)]
struct Cli {
    /// TOML settings file (missing keys take the paper's defaults).
    #[arg(long, global = true)]
    config: Option<std::path::PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Solve every instance of an instances file and write the results as JSON.
    Solve(solve::SolveArgs),
    /// Run perception and heading correction over a recorded scan log; write CSV.
    Replay(replay::ReplayArgs),
    /// Benchmark solve time and accuracy over the anchor instances (cold and warm).
    Bench(bench::BenchArgs),
    /// Fly a scenario in closed loop (plant, sensors, EKF, NMPC); write log, metrics, map.
    Sim(sim::SimArgs),
    /// Regenerate the figures of run directories (PNG + SVG), or a campaign's table and figure.
    Report(report::ReportArgs),
    /// Fly seeds x scenarios (+ random tunnels) in parallel, by shard; or `merge` campaign dirs.
    Campaign(campaign::CampaignArgs),
    /// Fly a real vehicle over MAVLink (PX4, ArduCopter) with the onboard NMPC loop.
    Fly(fly::FlyArgs),
    /// Run the onboard NMPC loop as a ROS 2 node (MAVROS topics; no ROS install needed).
    Node(node::NodeArgs),
    /// Print the effective settings (defaults merged with --config) as TOML, or with `--doc`
    /// the reference of every key (unit, default, allowed values) as Markdown.
    Config(ConfigArgs),
}

/// Arguments of `subt config`.
#[derive(clap::Args, Debug)]
struct ConfigArgs {
    /// Print the settings reference (a Markdown table per section; `docs/settings.md`)
    /// instead of the effective settings.
    #[arg(long)]
    doc: bool,
}

fn main() {
    let cli = Cli::parse();
    let result = settings_file::load(cli.config.as_deref()).and_then(|settings| match &cli.command {
        Command::Solve(args) => solve::run(args, &settings),
        Command::Replay(args) => replay::run(args, &settings),
        Command::Bench(args) => bench::run(args, &settings),
        Command::Sim(args) => sim::run(args, &settings),
        Command::Report(args) => report::run(args),
        Command::Campaign(args) => campaign::run(args, &settings),
        Command::Fly(args) => fly::run(args, cli.config.as_deref(), &settings),
        Command::Node(args) => node::run(args, cli.config.as_deref(), &settings),
        Command::Config(args) if args.doc => {
            print!("{}", Settings::reference_markdown());
            Ok(())
        }
        Command::Config(_) => {
            print!("{}", settings.to_toml_string());
            Ok(())
        }
    });
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
