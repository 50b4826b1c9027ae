//! This machine's shard of a campaign when it runs as one task of a cluster job: a Slurm job
//! array or a Kubernetes Indexed Job.
//!
//! * `--shard K/N` given: that shard, the environment is not read.
//! * `--shard env`, or no `--shard`: from the environment, first match wins:
//!   * Slurm (`sbatch --array=A-B[:S]`): `SLURM_ARRAY_TASK_ID` is the task's array index,
//!     which starts at the array's minimum `SLURM_ARRAY_TASK_MIN` (any value >= 0, not
//!     necessarily 0 or 1) and goes up by `SLURM_ARRAY_TASK_STEP` (1 if unset) to
//!     `SLURM_ARRAY_TASK_MAX`; `SLURM_ARRAY_TASK_COUNT` is the number of tasks. The shard is
//!     `K = (ID - MIN) / STEP + 1` of `N = COUNT` (or `(MAX - MIN) / STEP + 1` without
//!     `COUNT`). An index list that is not one stepped range (`--array=1,4,9`) is refused:
//!     its tasks could not be numbered 1..=N from the variables alone.
//!   * Kubernetes (`completionMode: Indexed`): `JOB_COMPLETION_INDEX` is 0-based, `0..N-1`
//!     for `completions: N`; Kubernetes does not give `N` to the pod, so it is `--shards N`
//!     or [`SHARD_COUNT_VAR`] (set it to `completions` in the job file). `K = INDEX + 1`.
//!   * neither: the whole campaign (`1/1`), or an error for an explicit `--shard env`.
//!
//! `--shards N`, when given, must agree with the count the environment implies. Every
//! malformed or inconsistent value is an error that names the variable.

use anyhow::{bail, Context};
use subt_report::campaign::Shard;

/// The number of shards of a Kubernetes Indexed Job (its `completions`), when `--shards` is not
/// given.
pub const SHARD_COUNT_VAR: &str = "SUBT_CAMPAIGN_SHARDS";

/// The shard from `--shard` (`K/N`, `env` or absent), `--shards` and the environment `env`
/// (a lookup, `std::env::var` in the binary, a map in tests).
pub fn resolve_shard(
    flag: Option<&str>,
    shards: Option<usize>,
    env: impl Fn(&str) -> Option<String>,
) -> anyhow::Result<Shard> {
    let explicit_env = match flag.map(str::trim) {
        Some("env") => true,
        Some(k_n) => {
            let shard: Shard = k_n.parse()?;
            if let Some(n) = shards {
                if n != shard.count {
                    bail!("--shards {n} disagrees with --shard {shard}");
                }
            }
            return Ok(shard);
        }
        None => false,
    };
    let env = |name: &str| env(name).map(|v| v.trim().to_string()).filter(|v| !v.is_empty());
    let shard = if let Some(id) = env("SLURM_ARRAY_TASK_ID") {
        slurm_shard(&id, &env)?
    } else if let Some(index) = env("JOB_COMPLETION_INDEX") {
        kubernetes_shard(&index, shards, &env)?
    } else if explicit_env {
        bail!("--shard env: neither SLURM_ARRAY_TASK_ID (Slurm job array) nor JOB_COMPLETION_INDEX (Kubernetes Indexed Job) is set");
    } else {
        return match shards {
            Some(n) if n != 1 => bail!(
                "--shards {n} needs --shard K/N or a cluster index (SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX)"
            ),
            _ => Ok(Shard::WHOLE),
        };
    };
    if let Some(n) = shards {
        if n != shard.count {
            bail!("--shards {n} disagrees with the cluster's {} tasks", shard.count);
        }
    }
    Ok(shard)
}

/// A non-negative integer from variable `name`.
fn parse_var(name: &str, value: &str) -> anyhow::Result<usize> {
    value
        .parse::<usize>()
        .with_context(|| format!("{name}: expected a non-negative integer, got `{value}`"))
}

fn slurm_shard(id: &str, env: &impl Fn(&str) -> Option<String>) -> anyhow::Result<Shard> {
    let id = parse_var("SLURM_ARRAY_TASK_ID", id)?;
    let var = |name: &str| env(name).map(|v| parse_var(name, &v)).transpose();
    let min = var("SLURM_ARRAY_TASK_MIN")?.context(
        "SLURM_ARRAY_TASK_MIN is not set (Slurm sets it with SLURM_ARRAY_TASK_ID; or use --shard K/N)",
    )?;
    let step = var("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
    if step == 0 {
        bail!("SLURM_ARRAY_TASK_STEP: must be >= 1, got 0");
    }
    let (max, count) = (var("SLURM_ARRAY_TASK_MAX")?, var("SLURM_ARRAY_TASK_COUNT")?);
    let span = |max: usize| -> anyhow::Result<usize> {
        if max < min || !(max - min).is_multiple_of(step) {
            bail!("SLURM_ARRAY_TASK_MAX {max} is not SLURM_ARRAY_TASK_MIN {min} + a multiple of SLURM_ARRAY_TASK_STEP {step}: submit the array as one range, --array=A-B[:S]");
        }
        Ok((max - min) / step + 1)
    };
    let count = match (max, count) {
        (Some(max), Some(count)) => {
            if span(max)? != count {
                bail!("SLURM_ARRAY_TASK_COUNT {count} is not the number of indices {min}..={max} step {step}: submit the array as one range, --array=A-B[:S]");
            }
            count
        }
        (Some(max), None) => span(max)?,
        (None, Some(count)) => count,
        (None, None) => bail!("neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX is set"),
    };
    if id < min || !(id - min).is_multiple_of(step) || (id - min) / step >= count {
        bail!("SLURM_ARRAY_TASK_ID {id} is not in the array {min}..(step {step}, {count} tasks)");
    }
    Shard::new((id - min) / step + 1, count).context("SLURM_ARRAY_TASK_COUNT")
}

fn kubernetes_shard(
    index: &str,
    shards: Option<usize>,
    env: &impl Fn(&str) -> Option<String>,
) -> anyhow::Result<Shard> {
    let index = parse_var("JOB_COMPLETION_INDEX", index)?;
    let count = match (shards, env(SHARD_COUNT_VAR)) {
        (Some(n), _) => n,
        (None, Some(v)) => parse_var(SHARD_COUNT_VAR, &v)?,
        (None, None) => bail!(
            "JOB_COMPLETION_INDEX is set but the number of shards is not: pass --shards N or set {SHARD_COUNT_VAR} (the Job's completions)"
        ),
    };
    if count == 0 {
        let source = if shards.is_some() {
            "--shards"
        } else {
            SHARD_COUNT_VAR
        };
        bail!("{source}: the number of shards must be >= 1, got 0");
    }
    if index >= count {
        bail!("JOB_COMPLETION_INDEX {index} is not below the shard count {count} (it is 0-based)");
    }
    Shard::new(index + 1, count).context(SHARD_COUNT_VAR)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| vars.iter().find(|(n, _)| *n == name).map(|(_, v)| v.to_string())
    }

    fn shard(
        flag: Option<&str>,
        shards: Option<usize>,
        vars: &[(&str, &str)],
    ) -> anyhow::Result<(usize, usize)> {
        resolve_shard(flag, shards, with(vars)).map(|s| (s.index, s.count))
    }

    fn err(flag: Option<&str>, shards: Option<usize>, vars: &[(&str, &str)]) -> String {
        format!("{:#}", shard(flag, shards, vars).expect_err("accepted"))
    }

    const SLURM_1_TO_4: [(&str, &str); 4] = [
        ("SLURM_ARRAY_TASK_ID", "3"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_MAX", "4"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ];

    #[test]
    fn explicit_shard_wins_over_the_environment() {
        assert_eq!(shard(Some("2/5"), None, &SLURM_1_TO_4).unwrap(), (2, 5));
        assert!(err(Some("2/5"), Some(4), &[]).contains("--shards 4"));
    }

    #[test]
    fn no_flag_and_no_cluster_is_the_whole_campaign() {
        assert_eq!(shard(None, None, &[]).unwrap(), (1, 1));
        assert!(err(Some("env"), None, &[]).contains("SLURM_ARRAY_TASK_ID"));
    }

    #[test]
    fn slurm_index_starts_at_the_array_minimum() {
        assert_eq!(shard(None, None, &SLURM_1_TO_4).unwrap(), (3, 4));
        let zero_based = [
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "7"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ];
        assert_eq!(shard(Some("env"), Some(8), &zero_based).unwrap(), (1, 8));
        // --array=10-18:4 -> 10, 14, 18
        let stepped = [
            ("SLURM_ARRAY_TASK_ID", "14"),
            ("SLURM_ARRAY_TASK_MIN", "10"),
            ("SLURM_ARRAY_TASK_MAX", "18"),
            ("SLURM_ARRAY_TASK_STEP", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        assert_eq!(shard(None, None, &stepped).unwrap(), (2, 3));
        let no_count = [
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "5"),
            ("SLURM_ARRAY_TASK_MAX", "6"),
        ];
        assert_eq!(shard(None, None, &no_count).unwrap(), (1, 2));
    }

    #[test]
    fn bad_slurm_values_name_the_variable() {
        let mut v = SLURM_1_TO_4;
        v[0].1 = "three";
        assert!(
            err(None, None, &v).contains("SLURM_ARRAY_TASK_ID: expected a non-negative integer, got `three`")
        );
        v[0].1 = "9";
        assert!(err(None, None, &v).contains("SLURM_ARRAY_TASK_ID 9 is not in the array"));
        let mut v = SLURM_1_TO_4;
        v[3].1 = "3"; // --array=1,3,4: not one range
        assert!(err(None, None, &v).contains("SLURM_ARRAY_TASK_COUNT 3"));
        assert!(err(None, None, &v[..1]).contains("SLURM_ARRAY_TASK_MIN is not set"));
        assert!(err(None, None, &v[..2]).contains("SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX"));
        assert!(err(None, Some(5), &SLURM_1_TO_4).contains("--shards 5 disagrees"));
        let mut v = SLURM_1_TO_4.to_vec();
        v.push(("SLURM_ARRAY_TASK_STEP", "0"));
        assert!(err(None, None, &v).contains("SLURM_ARRAY_TASK_STEP"));
        let mut v = SLURM_1_TO_4;
        v[1].1 = "-1";
        assert!(err(None, None, &v).contains("SLURM_ARRAY_TASK_MIN: expected a non-negative integer"));
    }

    #[test]
    fn kubernetes_index_is_zero_based_and_needs_a_count() {
        let k8s = [("JOB_COMPLETION_INDEX", "0"), (SHARD_COUNT_VAR, "3")];
        assert_eq!(shard(None, None, &k8s).unwrap(), (1, 3));
        assert_eq!(shard(None, Some(3), &k8s[..1]).unwrap(), (1, 3));
        assert!(err(None, None, &k8s[..1]).contains(SHARD_COUNT_VAR));
        assert!(err(None, Some(3), &[("JOB_COMPLETION_INDEX", "3")])
            .contains("JOB_COMPLETION_INDEX 3 is not below"));
        assert!(
            err(None, Some(3), &[("JOB_COMPLETION_INDEX", "x")]).contains("JOB_COMPLETION_INDEX: expected")
        );
        let bad_count = [("JOB_COMPLETION_INDEX", "0"), (SHARD_COUNT_VAR, "0")];
        assert!(err(None, None, &bad_count).contains(SHARD_COUNT_VAR));
    }
}
