//! The campaign plan: which runs exist, which shard runs which, and where each run's files go.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::ReportError;

/// The manifest's file name in a campaign directory.
pub const MANIFEST_FILE: &str = "campaign.json";
/// Scenario name of the randomly generated tunnels (their world names tell them apart).
pub const RANDOM_TUNNEL_SCENARIO: &str = "random_tunnel";

/// Shard `index` of `count` (`--shard K/N`, 1-based: `1/4` .. `4/4`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based index, `1..=count`.
    pub index: usize,
    /// Number of shards, >= 1.
    pub count: usize,
}

impl Shard {
    /// The whole campaign as one shard.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` of `count`; errors unless `1 <= index <= count`.
    pub fn new(index: usize, count: usize) -> Result<Self, ReportError> {
        if count == 0 || index == 0 || index > count {
            return Err(ReportError::bad_argument(
                "--shard",
                format!("needs K/N with 1 <= K <= N, got {index}/{count}"),
            ));
        }
        Ok(Shard { index, count })
    }

    /// Whether job number `job` (0-based, in plan order) belongs to this shard. Jobs are dealt
    /// round-robin, so every shard gets a mix of scenarios and seeds.
    pub fn owns(&self, job: usize) -> bool {
        job % self.count == self.index - 1
    }
}

impl FromStr for Shard {
    type Err = ReportError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || ReportError::bad_argument("--shard", format!("expected K/N (e.g. 2/8), got `{s}`"));
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k = k.trim().parse().map_err(|_| bad())?;
        let n = n.trim().parse().map_err(|_| bad())?;
        Shard::new(k, n)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What a job flies.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum JobScenario {
    /// A scenario by name (shipped) or path (scenario file).
    Named(String),
    /// Random tunnel number `index` (its tunnel seed), `TunnelSpec::random(index, ..)`.
    RandomTunnel {
        /// Tunnel seed, `1..=K`.
        index: u64,
    },
}

/// The controller every campaign flies unless told otherwise (`subt_baselines::ControllerKind`).
pub const DEFAULT_CONTROLLER: &str = "nmpc";

/// One run of the campaign: a scenario, a seed and the controller that flies it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Job {
    /// What to fly.
    pub scenario: JobScenario,
    /// Seed of every random stream of the run (sensor noise, gusts).
    pub seed: u64,
    /// Which controller flies it (`nmpc`, `velocity-clamp`, `potential-field`).
    #[serde(default = "default_controller")]
    pub controller: String,
}

fn default_controller() -> String {
    DEFAULT_CONTROLLER.to_string()
}

fn default_controllers() -> Vec<String> {
    vec![default_controller()]
}

impl Job {
    /// Directory name of the scenario: the scenario's file stem for a path,
    /// `random_tunnel_NNN` for a random tunnel.
    pub fn scenario_dir_name(&self) -> String {
        match &self.scenario {
            JobScenario::Named(name) => {
                let stem = Path::new(name)
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned());
                sanitize(&stem.unwrap_or_else(|| name.clone()))
            }
            JobScenario::RandomTunnel { index } => format!("{RANDOM_TUNNEL_SCENARIO}_{index:03}"),
        }
    }

    /// `out/runs/<scenario>/seed-NNNN` for the NMPC, `out/runs/<scenario>/<controller>/seed-NNNN`
    /// for another controller.
    pub fn run_dir(&self, out: &Path) -> PathBuf {
        let mut dir = out.join("runs").join(self.scenario_dir_name());
        if self.controller != DEFAULT_CONTROLLER {
            dir = dir.join(sanitize(&self.controller));
        }
        dir.join(format!("seed-{:04}", self.seed))
    }
}

fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Seeds x scenarios (+ random tunnels), with or without sensor noise.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CampaignPlan {
    /// Scenario names or files, in the order given.
    pub scenarios: Vec<String>,
    /// Number of seeds; the seeds are `1..=seeds`.
    pub seeds: u64,
    /// Number of random tunnels (tunnel seeds `1..=K`), each flown with every seed.
    pub random_tunnels: u64,
    /// Sensor noise on (the scenario's sensors) or off (ideal sensors).
    pub noise: bool,
    /// Controllers, each flying every job (`--controllers`; default `nmpc` alone).
    #[serde(default = "default_controllers")]
    pub controllers: Vec<String>,
    /// First seed (`--first-seed`): the seeds are `first_seed..first_seed + seeds` (e.g. a
    /// tuning campaign on seeds the evaluation does not fly). Default 1.
    #[serde(default = "one")]
    pub first_seed: u64,
    /// First random tunnel (`--first-tunnel`): the tunnels are
    /// `first_tunnel..first_tunnel + random_tunnels`. Default 1.
    #[serde(default = "one")]
    pub first_tunnel: u64,
}

fn one() -> u64 {
    1
}

impl CampaignPlan {
    /// Checks the plan: at least one seed and one scenario or random tunnel, no duplicate
    /// scenario.
    pub fn validate(&self) -> Result<(), ReportError> {
        if self.seeds == 0 {
            return Err(ReportError::bad_argument("--seeds", "needs at least one seed"));
        }
        if self.scenarios.is_empty() && self.random_tunnels == 0 {
            return Err(ReportError::bad_argument(
                "--scenarios",
                "needs at least one scenario or --random-tunnels K >= 1",
            ));
        }
        if self.first_seed == 0 || self.first_tunnel == 0 {
            return Err(ReportError::bad_argument(
                "--first-seed",
                "seeds and tunnels start at 1 or later",
            ));
        }
        if self.controllers.is_empty() {
            return Err(ReportError::bad_argument(
                "--controllers",
                "needs at least one controller",
            ));
        }
        for (i, c) in self.controllers.iter().enumerate() {
            if self.controllers[..i].contains(c) {
                return Err(ReportError::bad_argument(
                    "--controllers",
                    format!("`{c}` is listed twice"),
                ));
            }
        }
        for (i, s) in self.scenarios.iter().enumerate() {
            if s.trim().is_empty() {
                return Err(ReportError::bad_argument("--scenarios", "empty scenario name"));
            }
            if self.scenarios[..i].contains(s) {
                return Err(ReportError::bad_argument(
                    "--scenarios",
                    format!("`{s}` is listed twice"),
                ));
            }
        }
        Ok(())
    }

    /// Every job, scenario-major, then seed, then controller: named scenarios first, then the
    /// random tunnels (with one controller, the order of a plan without controllers).
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        let kinds = self
            .scenarios
            .iter()
            .map(|s| JobScenario::Named(s.clone()))
            .chain(
                (self.first_tunnel..self.first_tunnel + self.random_tunnels)
                    .map(|index| JobScenario::RandomTunnel { index }),
            );
        for scenario in kinds {
            for seed in self.first_seed..self.first_seed + self.seeds {
                for controller in &self.controllers {
                    jobs.push(Job {
                        scenario: scenario.clone(),
                        seed,
                        controller: controller.clone(),
                    });
                }
            }
        }
        jobs
    }

    /// The jobs of one shard, in plan order.
    pub fn shard_jobs(&self, shard: Shard) -> Vec<Job> {
        self.jobs()
            .into_iter()
            .enumerate()
            .filter(|(i, _)| shard.owns(*i))
            .map(|(_, j)| j)
            .collect()
    }
}

/// `campaign.json`: the plan and shard a campaign directory was made with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The whole campaign's plan.
    pub plan: CampaignPlan,
    /// Which shard this directory holds.
    pub shard: Shard,
    /// Jobs in this shard.
    pub jobs: usize,
    /// Whether each run's `log.csv` was kept.
    pub logs: bool,
}

impl Manifest {
    /// Writes `dir/campaign.json`.
    pub fn write(&self, dir: &Path) -> Result<(), ReportError> {
        let path = dir.join(MANIFEST_FILE);
        std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
        let text = serde_json::to_string_pretty(self).map_err(|source| ReportError::Json {
            file: path.clone(),
            source,
        })?;
        std::fs::write(&path, text + "\n").map_err(|e| ReportError::io(&path, e))
    }

    /// Reads `dir/campaign.json`, `None` when there is none.
    pub fn read(dir: &Path) -> Result<Option<Self>, ReportError> {
        let path = dir.join(MANIFEST_FILE);
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path).map_err(|e| ReportError::io(&path, e))?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|source| ReportError::Json { file: path, source })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> CampaignPlan {
        CampaignPlan {
            scenarios: vec!["a".into(), "dir/b.toml".into()],
            seeds: 5,
            random_tunnels: 2,
            noise: true,
            controllers: vec!["nmpc".into()],
            first_seed: 1,
            first_tunnel: 1,
        }
    }

    #[test]
    fn shards_partition_the_jobs() {
        let p = plan();
        let all = p.jobs();
        assert_eq!(all.len(), 20);
        let mut seen = Vec::new();
        for k in 1..=3 {
            seen.extend(p.shard_jobs(Shard::new(k, 3).unwrap()));
        }
        assert_eq!(seen.len(), all.len());
        for j in &all {
            assert_eq!(seen.iter().filter(|s| *s == j).count(), 1);
        }
    }

    #[test]
    fn shard_syntax() {
        assert_eq!("2/8".parse::<Shard>().unwrap(), Shard { index: 2, count: 8 });
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            let e = bad.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains("--shard"), "{e}");
        }
    }

    #[test]
    fn run_dirs_are_unique_and_readable() {
        let p = plan();
        let dirs: Vec<PathBuf> = p.jobs().iter().map(|j| j.run_dir(Path::new("out"))).collect();
        assert_eq!(dirs[0], Path::new("out/runs/a/seed-0001"));
        assert_eq!(dirs[5], Path::new("out/runs/b/seed-0001"));
        assert_eq!(dirs[10], Path::new("out/runs/random_tunnel_001/seed-0001"));
        let mut sorted = dirs.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), dirs.len());
    }

    #[test]
    fn bad_plans_are_named() {
        let mut p = plan();
        p.seeds = 0;
        assert!(p.validate().unwrap_err().to_string().contains("--seeds"));
        let mut p = plan();
        p.scenarios.push("a".into());
        assert!(p.validate().unwrap_err().to_string().contains("twice"));
        let mut p = plan();
        p.controllers.clear();
        assert!(p.validate().unwrap_err().to_string().contains("--controllers"));
    }

    #[test]
    fn every_controller_flies_every_job_in_its_own_folder() {
        let mut p = plan();
        p.controllers = vec!["nmpc".into(), "velocity-clamp".into(), "potential-field".into()];
        let jobs = p.jobs();
        assert_eq!(jobs.len(), 60);
        assert_eq!(
            jobs[1].run_dir(Path::new("out")),
            Path::new("out/runs/a/velocity-clamp/seed-0001")
        );
        assert_eq!(
            jobs[0].run_dir(Path::new("out")),
            Path::new("out/runs/a/seed-0001")
        );
        let mut dirs: Vec<PathBuf> = jobs.iter().map(|j| j.run_dir(Path::new("out"))).collect();
        dirs.sort();
        dirs.dedup();
        assert_eq!(dirs.len(), 60);
    }
}
