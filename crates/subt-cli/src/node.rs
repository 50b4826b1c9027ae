//! `subt node`: the navigator as a ROS 2 node (`crates/subt-ros2`: ros2-client over RustDDS,
//! no ROS install) around the onboard core (`crates/subt-onboard`). The settings file's
//! `[onboard]` and `[ros2]` sections configure them; its other sections are the core's.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::Context;
use clap::Args;
use subt_core::Settings;
use subt_onboard::OnboardSettings;
use subt_ros2::{NodeRunOptions, Ros2Settings};

/// Arguments of `subt node`.
#[derive(Args, Debug)]
pub struct NodeArgs {
    /// DDS domain (default: `[ros2] domain_id`, else `ROS_DOMAIN_ID`, else 0).
    #[arg(long)]
    domain_id: Option<u16>,
    /// The peers' ROS 2 distribution: `humble` or `jazzy` (default: `[ros2] distro`, jazzy).
    #[arg(long)]
    distro: Option<String>,
    /// Altitude reference `z_r` [m] (default: `[onboard] altitude_m`, 1.0).
    #[arg(long)]
    altitude: Option<f64>,
    /// Cruise velocity reference `vx_r` [m/s] (default: `[onboard] velocity_mps`, 0.5).
    #[arg(long)]
    velocity: Option<f64>,
    /// Run directory: `log.csv` (the simulator's columns, for `subt report`) and `node.json`.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Stop after this many seconds.
    #[arg(long)]
    duration: Option<f64>,
}

/// The TOML text of one table of the settings file (empty without it).
fn section(table: &toml::Table, name: &str, p: &Path) -> anyhow::Result<String> {
    match table.get(name) {
        None => Ok(String::new()),
        Some(toml::Value::Table(t)) => Ok(toml::to_string(t)?),
        Some(_) => anyhow::bail!("in settings file {}: `{name}` must be a table", p.display()),
    }
}

/// Reads `[onboard]` and `[ros2]` of the settings file (defaults without one).
fn load_sections(path: Option<&Path>) -> anyhow::Result<(OnboardSettings, Ros2Settings)> {
    let Some(p) = path else {
        return Ok((OnboardSettings::default(), Ros2Settings::default()));
    };
    let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
    let table: toml::Table = toml::from_str(&text).with_context(|| format!("parsing {}", p.display()))?;
    let ctx = || format!("in settings file {}", p.display());
    let onboard = OnboardSettings::from_toml_str(&section(&table, "onboard", p)?).with_context(ctx)?;
    let ros = Ros2Settings::from_toml_str(&section(&table, "ros2", p)?).with_context(ctx)?;
    Ok((onboard, ros))
}

/// Runs `subt node`.
pub fn run(args: &NodeArgs, config: Option<&Path>, settings: &Settings) -> anyhow::Result<()> {
    let (mut onboard, mut ros) = load_sections(config)?;
    if let Some(d) = args.domain_id {
        ros.domain_id = Some(d);
    }
    if let Some(d) = &args.distro {
        ros.distro = match d.as_str() {
            "humble" => subt_ros2::Distro::Humble,
            "jazzy" | "iron" | "kilted" => subt_ros2::Distro::Jazzy,
            _ => anyhow::bail!("bad value for `--distro`: must be humble or jazzy, got `{d}`"),
        };
    }
    if let Some(z) = args.altitude {
        onboard.altitude_m = z;
    }
    if let Some(v) = args.velocity {
        onboard.velocity_mps = v;
    }
    onboard.validate().context("with the command-line references")?;
    ros.validate().context("with the command-line options")?;
    if let Some(d) = args.duration {
        anyhow::ensure!(
            d.is_finite() && d > 0.0,
            "bad value for `--duration`: must be > 0, got {d}"
        );
    }
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
    let opts = NodeRunOptions {
        duration_s: args.duration,
        log_dir: args.log.clone(),
    };
    let summary = subt_ros2::run(settings, &onboard, &ros, &opts, stop)?;
    println!("{}", serde_json::to_string(&summary)?);
    Ok(())
}
