//! Building a job's scenario: a random tunnel from the template (`--tunnel-widths`,
//! `--blockage-*`, `--floor-start`), then seed, controller, `--baseline`, noise, duration,
//! `--perception` and the fault mix (`fault_mix.rs`) on top, validated.

use anyhow::{bail, Context};
use subt_core::perception::PerceptionMode;
use subt_report::campaign::{Job, JobScenario, RANDOM_TUNNEL_SCENARIO};
use subt_sim::runner::{merge_onto, ControllerKind, Scenario, StartSpec, WorldSource, MAX_DURATION_S};
use subt_sim::world::{main_path_length_m, RandomTunnelSettings, TunnelSpec};
use subt_sim::SensorSuiteSettings;

use super::fault_mix::FaultMix;
use super::{CampaignArgs, OnOff, PerceptionArg};

/// The scenario of random tunnel `index`: the template's settings, the tunnel's world and
/// start, no timed commands, long enough to fly the whole path.
fn random_tunnel_scenario(
    template: &Scenario,
    index: u64,
    tunnels: &RandomTunnels,
) -> anyhow::Result<Scenario> {
    let tunnel_settings = &tunnels.settings;
    let mut spec = TunnelSpec::random(index, tunnel_settings)?;
    if tunnels.floor_start {
        spec.flight_height_m = Some(template.reference.altitude);
    }
    spec.name = format!("{RANDOM_TUNNEL_SCENARIO}_{index:03}");
    let mut s = template.clone();
    s.name = RANDOM_TUNNEL_SCENARIO.to_string();
    s.description = if *tunnel_settings == RandomTunnelSettings::default() {
        format!("random tunnel {index} (TunnelSpec::random, default settings)")
    } else {
        format!("random tunnel {index} (TunnelSpec::random, campaign settings)")
    };
    let path_m = main_path_length_m(&spec);
    s.world = WorldSource {
        tunnel: Some(spec),
        ..WorldSource::default()
    };
    s.start = if tunnels.floor_start {
        // On the floor at the tunnel's start pose (2 m in, on the centreline, heading +x).
        StartSpec {
            position: Some([spec_start_x_m(&s), 0.0, 0.0]),
            yaw: Some(0.0),
        }
    } else {
        StartSpec::default()
    };
    s.commands.clear();
    s.mission.target_along_m = None;
    let speed = s.reference.velocity[0].hypot(s.reference.velocity[1]).max(0.1);
    s.run.duration = if tunnels.faults {
        // Faults slow the flight down (braking for phantom obstacles, held plans): twice the
        // time of the main path at the reference speed, plus take-off and margin.
        (2.0 * path_m / speed + 60.0).min(MAX_DURATION_S)
    } else {
        // The path is at least `length_m`; bends add some. Take-off and margin on top.
        (1.6 * tunnel_settings.length_m / speed + 30.0).min(MAX_DURATION_S)
    };
    Ok(s)
}

/// How the campaign builds its random tunnels.
pub(super) struct RandomTunnels {
    /// `--tunnel-widths`, `--blockage-probability`, `--full-blockage-fraction`.
    pub(super) settings: RandomTunnelSettings,
    /// A fault campaign (longer duration).
    pub(super) faults: bool,
    /// `--floor-start`.
    pub(super) floor_start: bool,
}

/// Distance of a random tunnel's start pose from its origin along +x, m.
fn spec_start_x_m(s: &Scenario) -> f64 {
    s.world
        .tunnel
        .as_ref()
        .map_or(2.0, |t| t.origin_world_m[0] + t.start_offset_m)
}

/// The random tunnels' settings of the campaign (`--tunnel-widths`, `--blockage-*`).
pub(super) fn tunnel_settings(args: &CampaignArgs) -> anyhow::Result<RandomTunnelSettings> {
    let mut t = RandomTunnelSettings::default();
    if let Some(w) = &args.tunnel_widths {
        let [lo, hi] = w[..] else {
            bail!("--tunnel-widths: expected MIN,MAX in m (e.g. 2.5,6), got {w:?}");
        };
        t.width_range_m = [lo, hi];
    }
    t.blockage_probability = args.blockage_probability;
    t.full_blockage_fraction = args.full_blockage_fraction;
    t.validate().map_err(|e| {
        anyhow::anyhow!("--tunnel-widths / --blockage-probability / --full-blockage-fraction: {e}")
    })?;
    Ok(t)
}

/// What a job flies: the scenario (seed, noise, duration, perception and faults applied,
/// validated) and its fault mix.
pub(super) struct JobSetup {
    pub(super) scenario: Scenario,
    pub(super) mix: FaultMix,
}

/// The scenario a job flies (seed, noise, duration, perception and fault mix applied), validated.
pub(super) fn job_scenario(
    job: &Job,
    named: &[(String, Scenario)],
    template: Option<&Scenario>,
    tunnels: &RandomTunnels,
    args: &CampaignArgs,
) -> anyhow::Result<JobSetup> {
    let mut s = match &job.scenario {
        JobScenario::Named(name) => named
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, s)| s.clone())
            .with_context(|| format!("scenario `{name}` was not loaded"))?,
        JobScenario::RandomTunnel { index } => random_tunnel_scenario(
            template.context("random-tunnel template not loaded")?,
            *index,
            tunnels,
        )?,
    };
    s.run.seed = job.seed;
    s.run.controller = job.controller.parse::<ControllerKind>()?;
    if !args.baseline_overrides.is_empty() {
        s.baseline = merge_onto(
            &s.baseline,
            &baseline_overrides(&args.baseline_overrides)?,
            "baseline",
            "--baseline",
        )?;
    }
    if args.noise == OnOff::Off {
        s.sensors = SensorSuiteSettings::ideal();
    }
    if let Some(d) = args.duration {
        s.run.duration = d;
    }
    match args.perception {
        PerceptionArg::Planes => s.controller.perception.mode = PerceptionMode::Planes,
        PerceptionArg::PaperAxes => s.controller.perception.mode = PerceptionMode::PaperAxes,
        PerceptionArg::Scenario => {}
    }
    s.validate("subt campaign (--duration, seed, noise, --perception)")?;
    let mix = FaultMix::draw(
        args.faults,
        &job.scenario_dir_name(),
        job.seed,
        s.run.duration,
        s.controller.ocp.sample_time_s,
    );
    mix.apply(&mut s)?;
    Ok(JobSetup { scenario: s, mix })
}

/// `--baseline SECTION.KEY=VALUE` arguments as one nested TOML table.
fn baseline_overrides(args: &[String]) -> anyhow::Result<toml::Table> {
    let mut root = toml::Table::new();
    for a in args {
        let (path, value) = a
            .split_once('=')
            .with_context(|| format!("--baseline `{a}`: expected SECTION.KEY=VALUE"))?;
        let value: toml::Value = format!("v = {}", value.trim())
            .parse::<toml::Table>()
            .ok()
            .and_then(|mut t| t.remove("v"))
            .with_context(|| format!("--baseline `{a}`: `{value}` is not a TOML value"))?;
        let parts: Vec<&str> = path.trim().split('.').collect();
        let mut table = &mut root;
        for part in &parts[..parts.len() - 1] {
            table = table
                .entry(part.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .with_context(|| format!("--baseline `{a}`: `{part}` is not a section"))?;
        }
        table.insert(parts[parts.len() - 1].to_string(), value);
    }
    Ok(root)
}
