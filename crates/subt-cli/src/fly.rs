//! `subt fly`: fly a real vehicle over MAVLink (PX4 or ArduCopter) with the onboard core
//! (`crates/subt-onboard`) and the MAVLink adapter (`crates/subt-mavlink`). The settings file's
//! `[onboard]` and `[mavlink]` sections configure them; its other sections are the core's.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::Context;
use clap::Args;
use subt_core::Settings;
use subt_mavlink::{Autopilot, FlyOptions, MavlinkSettings};
use subt_onboard::OnboardSettings;

/// Arguments of `subt fly`.
#[derive(Args, Debug)]
pub struct FlyArgs {
    /// Connection URL as the mavlink crate writes it: `udpin:0.0.0.0:14540`,
    /// `udpout:127.0.0.1:14580`, `tcpout:127.0.0.1:5760`, `serial:/dev/ttyACM0:921600`.
    #[arg(long)]
    mavlink: String,
    /// Flight-controller firmware: `px4` or `ardupilot` (default: `[mavlink] autopilot`, px4).
    #[arg(long)]
    autopilot: Option<String>,
    /// Altitude reference `z_r` [m] (default: `[onboard] altitude_m`, 1.0).
    #[arg(long)]
    altitude: Option<f64>,
    /// Cruise velocity reference `vx_r` [m/s] (default: `[onboard] velocity_mps`, 0.5).
    #[arg(long)]
    velocity: Option<f64>,
    /// File with a 64-hex-character MAVLink 2 signing key: sign everything sent, drop (and
    /// count) every unsigned or wrongly signed message received.
    #[arg(long)]
    signing_key: Option<PathBuf>,
    /// Run directory: `log.csv` (the simulator's columns, for `subt report`) and `metrics.json` (counters).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Switch the autopilot to its offboard mode and arm it (otherwise the pilot does).
    #[arg(long)]
    engage: bool,
    /// Stop after this many seconds.
    #[arg(long)]
    duration: Option<f64>,
    /// Step on the flight controller's ticks and time stamps, not the wall clock: only with
    /// the simulator as the flight controller (`subt sim --link ... --lockstep`).
    #[arg(long)]
    lockstep: bool,
}

/// Reads `[onboard]` and `[mavlink]` of the settings file (defaults without one).
fn load_sections(path: Option<&Path>) -> anyhow::Result<(OnboardSettings, MavlinkSettings)> {
    let Some(p) = path else {
        return Ok((OnboardSettings::default(), MavlinkSettings::default()));
    };
    let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
    let table: toml::Table = toml::from_str(&text).with_context(|| format!("parsing {}", p.display()))?;
    let section = |name: &str| -> anyhow::Result<String> {
        match table.get(name) {
            None => Ok(String::new()),
            Some(toml::Value::Table(t)) => Ok(toml::to_string(t)?),
            Some(_) => anyhow::bail!("in settings file {}: `{name}` must be a table", p.display()),
        }
    };
    let onboard = OnboardSettings::from_toml_str(&section("onboard")?)
        .with_context(|| format!("in settings file {}", p.display()))?;
    let mav = MavlinkSettings::from_toml_str(&section("mavlink")?)
        .with_context(|| format!("in settings file {}", p.display()))?;
    Ok((onboard, mav))
}

/// Runs `subt fly`.
pub fn run(args: &FlyArgs, config: Option<&Path>, settings: &Settings) -> anyhow::Result<()> {
    let (mut onboard, mut mav) = load_sections(config)?;
    if let Some(a) = &args.autopilot {
        mav.autopilot = Autopilot::parse(a)
            .with_context(|| format!("bad value for `--autopilot`: must be px4 or ardupilot, got `{a}`"))?;
    }
    if let Some(z) = args.altitude {
        onboard.altitude_m = z;
    }
    if let Some(v) = args.velocity {
        onboard.velocity_mps = v;
    }
    onboard.validate().context("with the command-line references")?;
    if let Some(d) = args.duration {
        anyhow::ensure!(
            d.is_finite() && d > 0.0,
            "bad value for `--duration`: must be > 0, got {d}"
        );
    }
    let signing_key = match &args.signing_key {
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            Some(subt_mavlink::link::parse_key(&text).with_context(|| format!("in {}", p.display()))?)
        }
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
    let opts = FlyOptions {
        url: args.mavlink.clone(),
        engage: args.engage,
        duration_s: args.duration,
        signing_key,
        log_dir: args.log.clone(),
        lockstep: args.lockstep,
    };
    eprintln!(
        "subt fly: {} on {} (z_r {} m, vx_r {} m/s, hover throttle {}{})",
        mav.autopilot.as_str(),
        opts.url,
        onboard.altitude_m,
        onboard.velocity_mps,
        onboard.hover_throttle,
        if opts.signing_key.is_some() {
            ", signed"
        } else {
            ""
        }
    );
    let summary = subt_mavlink::fly(settings, &onboard, &mav, &opts, stop)?;
    println!("{}", serde_json::to_string(&summary)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flight_log_has_the_simulators_columns() {
        assert_eq!(subt_onboard::log::LOG_COLUMNS, subt_sim::runner::LOG_COLUMNS);
    }

    #[test]
    fn adapter_sections_load_and_errors_name_the_key() {
        let dir = std::env::temp_dir().join(format!("subt_fly_cfg_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("fly.toml");
        let text = "[navigator]\nsafety_distance_m = 0.8\n[onboard]\nhover_throttle = 0.35\n[mavlink]\nautopilot = \"ardupilot\"\n";
        std::fs::write(&p, text).unwrap();
        let (onboard, mav) = load_sections(Some(&p)).unwrap();
        assert_eq!(onboard.hover_throttle, 0.35);
        assert_eq!(mav.autopilot, Autopilot::Ardupilot);
        let core = crate::settings_file::load(Some(&p)).unwrap();
        assert_eq!(core.navigator.safety_distance_m, 0.8);
        std::fs::write(&p, "[onboard]\nhover_throttle = 1.5\n").unwrap();
        let e = format!("{:#}", load_sections(Some(&p)).unwrap_err());
        assert!(e.contains("onboard.hover_throttle"), "{e}");
        std::fs::write(&p, "[mavlink]\nrate = 3\n").unwrap();
        let e = format!("{:#}", load_sections(Some(&p)).unwrap_err());
        assert!(e.contains("rate"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
