//! Scenario files: one TOML file says which world, where the vehicle starts, what it is asked
//! to do (references, mission commands), for how long, with which sensors, plant and
//! controller settings. `crates/subt-sim/README.md` ("Scenario files") documents every key.
//!
//! Sections `[sensors]`, `[plant]` and `[controller]` are *partial*: the keys given override
//! the defaults (`SensorSuiteSettings::default()`, `PlantSettings::default()`, the paper's
//! `subt_core::Settings::default()`); unknown keys are errors that name the key. `[sensors]`
//! also takes `noise = false`, which starts from `SensorSuiteSettings::ideal()` instead.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use subt_baselines::{BaselineSettings, ControllerKind};
use subt_core::Settings;

use super::faults::LoopFaults;
use super::mission::{MissionCommand, MissionSettings};
use crate::error::SimError;
use crate::plant::PlantSettings;
use crate::sensors::SensorSuiteSettings;
use crate::world::{StartPose, TunnelSpec, World};

/// Where the world comes from (`[world]`): exactly one of `builtin`, `mesh` or `tunnel`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSource {
    /// A built-in world (`subt_sim::world::BUILTIN_WORLD_NAMES`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub builtin: Option<String>,
    /// An `.stl` or `.obj` file in metres, relative to the scenario file or absolute.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<PathBuf>,
    /// A generated tunnel (`[world.tunnel]`, the fields of [`TunnelSpec`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tunnel: Option<TunnelSpec>,
    /// Centreline path, world frame, metres (replaces the world's own; needed for coverage
    /// on a mesh file, which has none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<[f64; 3]>,
}

/// Start pose (`[start]`); missing keys take the world's nominal start pose.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// Body-centre position, world frame (z up), metres. A z below the landing-gear height
    /// over the floor is raised to it (the vehicle stands on the floor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<[f64; 3]>,
    /// Yaw, rad, counter-clockwise from world +x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw: Option<f64>,
}

/// References (`[reference]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    /// Altitude reference `z_r` above the floor, metres. Default 1.
    #[serde(default = "default_altitude_m")]
    pub altitude: f64,
    /// Cruise velocity reference `[vx_r, vy_r]`, body (heading) frame, m/s. Default [0.5, 0].
    #[serde(default = "default_velocity_mps")]
    pub velocity: [f64; 2],
}

fn default_altitude_m() -> f64 {
    1.0
}

fn default_velocity_mps() -> [f64; 2] {
    [0.5, 0.0]
}

impl Default for ReferenceSpec {
    fn default() -> Self {
        ReferenceSpec {
            altitude: default_altitude_m(),
            velocity: default_velocity_mps(),
        }
    }
}

/// Run length and randomness (`[run]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Longest simulated time, s. Default 60.
    #[serde(default = "default_duration_s")]
    pub duration: f64,
    /// Seed of every random stream (sensor noise, gusts). Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Keep flying after the first collision (default false: the run stops there).
    #[serde(default)]
    pub continue_after_collision: bool,
    /// Let the solver stop at its wall-clock budget (`solver.<backend>.max_time_us`), as on a
    /// vehicle. Default false: the simulated navigator solves without it, so that a run does
    /// not depend on the load of the machine it runs on (bitwise the same per seed); every
    /// step's time is still measured against the budget and counted in the metrics.
    #[serde(default)]
    pub wall_clock_budget: bool,
    /// Which controller flies: `nmpc` (default), `velocity-clamp` or `potential-field`
    /// (`crates/subt-baselines`, settings in `[baseline]`). Not written when `nmpc`, so the
    /// NMPC's scenarios keep their settings hash.
    #[serde(default, skip_serializing_if = "ControllerKind::is_nmpc")]
    pub controller: ControllerKind,
}

fn default_duration_s() -> f64 {
    60.0
}

fn default_seed() -> u64 {
    1
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            duration: default_duration_s(),
            seed: default_seed(),
            continue_after_collision: false,
            wall_clock_budget: false,
            controller: ControllerKind::Nmpc,
        }
    }
}

/// A scenario file as written (the partial sections still as TOML tables).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: String,
    world: WorldSource,
    #[serde(default)]
    start: StartSpec,
    #[serde(default)]
    reference: ReferenceSpec,
    #[serde(default)]
    run: RunSpec,
    #[serde(default, rename = "command")]
    commands: Vec<MissionCommand>,
    #[serde(default)]
    mission: MissionSettings,
    #[serde(default)]
    sensors: toml::Table,
    #[serde(default)]
    plant: toml::Table,
    #[serde(default)]
    faults: LoopFaults,
    #[serde(default)]
    controller: toml::Table,
    #[serde(default)]
    baseline: toml::Table,
}

/// A parsed, validated scenario with every section complete (defaults merged in).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// Name (the file stem unless `name` is given).
    pub name: String,
    /// Free text.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Where the world comes from (a relative `mesh` is already resolved).
    pub world: WorldSource,
    /// Start pose.
    pub start: StartSpec,
    /// References.
    pub reference: ReferenceSpec,
    /// Duration and seed.
    pub run: RunSpec,
    /// Mission tolerances and end conditions.
    pub mission: MissionSettings,
    /// Timed mission commands, sorted by time (`[[command]]`).
    #[serde(rename = "command", skip_serializing_if = "Vec::is_empty")]
    pub commands: Vec<MissionCommand>,
    /// The sensor suite.
    pub sensors: SensorSuiteSettings,
    /// The vehicle plant (model mismatch lives here).
    pub plant: PlantSettings,
    /// The loop's faults (control-period jitter, solver caps; `runner/faults.rs`).
    pub faults: LoopFaults,
    /// The navigator's settings (the paper's defaults with the file's overrides).
    pub controller: Settings,
    /// The reactive baselines' settings (`[baseline]`, partial; used when `run.controller`
    /// names a baseline; not written when default).
    #[serde(skip_serializing_if = "BaselineSettings::is_default")]
    pub baseline: BaselineSettings,
}

/// Deep-merges `overrides` into `base` (tables recursively, everything else replaced).
fn merge_tables(base: &mut toml::Table, overrides: &toml::Table) {
    for (key, value) in overrides {
        match (base.get_mut(key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_tables(b, o),
            _ => {
                base.insert(key.clone(), value.clone());
            }
        }
    }
}

/// `base` with the keys of `overrides` replaced; errors name `section` and the key.
pub fn merge_onto<T: Serialize + DeserializeOwned>(
    base: &T,
    overrides: &toml::Table,
    section: &str,
    file: &str,
) -> Result<T, SimError> {
    let mut table = toml::Table::try_from(base)
        .map_err(|e| SimError::bad(section, format!("{file}: cannot serialize the defaults: {e}")))?;
    merge_tables(&mut table, overrides);
    table
        .try_into()
        .map_err(|e: toml::de::Error| SimError::bad(section, format!("{file}: {}", one_line(&e.to_string()))))
}

fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

impl Scenario {
    /// Reads and validates a scenario file; relative mesh paths resolve against its folder.
    pub fn from_file(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("scenario")
            .to_string();
        let base = path.parent().unwrap_or(Path::new("."));
        Self::from_toml_str(
            &text,
            &stem,
            &path.display().to_string(),
            base,
            &Settings::default(),
        )
    }

    /// Parses scenario text. `default_name` is used without a `name` key, `file` names the
    /// source in errors, relative mesh paths resolve against `base_dir`, and `[controller]`
    /// overrides `controller_base` (usually `Settings::default()`).
    pub fn from_toml_str(
        text: &str,
        default_name: &str,
        file: &str,
        base_dir: &Path,
        controller_base: &Settings,
    ) -> Result<Self, SimError> {
        let raw: ScenarioFile = toml::from_str(text)
            .map_err(|e| SimError::bad("scenario", format!("{file}: {}", one_line(&e.to_string()))))?;
        let mut sensors_table = raw.sensors.clone();
        let noise = match sensors_table.remove("noise") {
            None => true,
            Some(toml::Value::Boolean(b)) => b,
            Some(other) => {
                return Err(SimError::bad(
                    "sensors.noise",
                    format!("{file}: must be true or false, got {other}"),
                ))
            }
        };
        let sensors_base = if noise {
            SensorSuiteSettings::default()
        } else {
            SensorSuiteSettings::ideal()
        };
        let sensors = merge_onto(&sensors_base, &sensors_table, "sensors", file)?;
        let plant = merge_onto(&PlantSettings::default(), &raw.plant, "plant", file)?;
        let mut controller: Settings = merge_onto(controller_base, &raw.controller, "controller", file)?;
        let mut run = raw.run;
        raw.faults.apply_to_solver(&mut controller, &mut run);
        controller
            .validate()
            .map_err(|e| SimError::bad("controller", format!("{file}: {e}")))?;
        let baseline: BaselineSettings =
            merge_onto(&BaselineSettings::default(), &raw.baseline, "baseline", file)?;
        let mut world = raw.world;
        if let Some(mesh) = &world.mesh {
            if mesh.is_relative() {
                world.mesh = Some(base_dir.join(mesh));
            }
        }
        let mut commands = raw.commands;
        commands.sort_by(|a, b| a.at.total_cmp(&b.at));
        let scenario = Scenario {
            name: raw.name.unwrap_or_else(|| default_name.to_string()),
            description: raw.description,
            world,
            start: raw.start,
            reference: raw.reference,
            run,
            mission: raw.mission,
            commands,
            sensors,
            plant,
            faults: raw.faults,
            controller,
            baseline,
        };
        scenario.validate(file)?;
        Ok(scenario)
    }

    /// Checks every field; errors name the file and the key.
    pub fn validate(&self, file: &str) -> Result<(), SimError> {
        let bad = |key: &str, why: String| SimError::bad(key, format!("{file}: {why}"));
        let w = &self.world;
        let sources = [w.builtin.is_some(), w.mesh.is_some(), w.tunnel.is_some()];
        if sources.iter().filter(|s| **s).count() != 1 {
            return Err(bad(
                "world",
                "give exactly one of `builtin`, `mesh` or `[world.tunnel]`".into(),
            ));
        }
        if let Some(tunnel) = &w.tunnel {
            tunnel
                .validate()
                .map_err(|e| bad("world.tunnel", e.to_string()))?;
        }
        if w.path.iter().flatten().any(|v| !v.is_finite()) {
            return Err(bad("world.path", "every coordinate must be finite".into()));
        }
        if let Some(p) = self.start.position {
            if p.iter().any(|v| !v.is_finite()) {
                return Err(bad("start.position", format!("must be finite, got {p:?}")));
            }
        }
        if let Some(yaw) = self.start.yaw {
            if !yaw.is_finite() {
                return Err(bad("start.yaw", format!("must be finite, got {yaw}")));
            }
        }
        let r = &self.reference;
        if !(r.altitude.is_finite() && r.altitude > 0.0) {
            return Err(bad(
                "reference.altitude",
                format!("must be finite and > 0, got {}", r.altitude),
            ));
        }
        if r.velocity.iter().any(|v| !v.is_finite()) {
            return Err(bad(
                "reference.velocity",
                format!("must be finite, got {:?}", r.velocity),
            ));
        }
        let d = self.run.duration;
        if !(d.is_finite() && d > 0.0 && d <= MAX_DURATION_S) {
            return Err(bad(
                "run.duration",
                format!("must be in (0, {MAX_DURATION_S}] s, got {d}"),
            ));
        }
        for (k, c) in self.commands.iter().enumerate() {
            if !(c.at.is_finite() && c.at >= 0.0) {
                return Err(bad(
                    &format!("command[{k}].at"),
                    format!("must be finite and >= 0, got {}", c.at),
                ));
            }
        }
        self.mission.validate().map_err(|e| match e {
            SimError::BadSetting { field, reason } => bad(&field, reason),
            other => other,
        })?;
        self.sensors
            .validate()
            .map_err(|e| bad("sensors", e.to_string()))?;
        self.plant.validate().map_err(|e| bad("plant", e.to_string()))?;
        self.faults
            .validate(self.controller.ocp.sample_time_s)
            .map_err(|e| bad("faults", e.to_string()))?;
        self.baseline
            .validate()
            .map_err(|e| bad("baseline", e.to_string()))?;
        Ok(())
    }

    /// Builds the world (and applies the `path` override).
    pub fn build_world(&self) -> Result<World, SimError> {
        let w = &self.world;
        let mut world = if let Some(name) = &w.builtin {
            World::builtin(name)?
        } else if let Some(mesh) = &w.mesh {
            World::load(mesh)?
        } else if let Some(tunnel) = &w.tunnel {
            tunnel.build_world()?
        } else {
            return Err(SimError::bad("world", "no world source"));
        };
        if !w.path.is_empty() {
            let mesh = world.mesh().clone();
            let start = world.start_pose();
            world = World::from_mesh(world.name().to_string(), mesh, start, w.path.clone())?;
        }
        Ok(world)
    }

    /// The start pose: `[start]` over the world's nominal one.
    pub fn start_pose(&self, world: &World) -> Result<StartPose, SimError> {
        let nominal = world.start_pose();
        let position_world_m = self
            .start
            .position
            .or(nominal.map(|p| p.position_world_m))
            .ok_or_else(|| {
                SimError::bad(
                    "start.position",
                    format!(
                        "world `{}` has no start pose: give [start] position",
                        world.name()
                    ),
                )
            })?;
        let yaw_rad = self.start.yaw.or(nominal.map(|p| p.yaw_rad)).unwrap_or(0.0);
        Ok(StartPose {
            position_world_m,
            yaw_rad,
        })
    }

    /// The scenario as a complete TOML file (every default written out): parsing it gives
    /// this scenario back.
    pub fn to_toml_string(&self) -> Result<String, SimError> {
        toml::to_string_pretty(self).map_err(|e| SimError::bad("scenario", format!("cannot write TOML: {e}")))
    }

    /// FNV-1a hash of [`Scenario::to_toml_string`], hex: equal hashes mean equal runs (for a
    /// given seed, without a solver time budget).
    pub fn settings_hash(&self) -> String {
        let text = self.to_toml_string().unwrap_or_default();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

/// Longest run a scenario may ask for, s (one day; a guard against typos).
pub const MAX_DURATION_S: f64 = 86_400.0;
