//! `subt campaign` on a cluster: the shards run as separate `subt` processes that take their
//! shard from a Slurm job array's (`SLURM_ARRAY_TASK_ID`, an array starting at 5) or a
//! Kubernetes Indexed Job's (`JOB_COMPLETION_INDEX`, 0-based) variables, as
//! `deploy/slurm/campaign.sbatch` and `deploy/k8s/campaign-job.yaml` run them; `subt campaign
//! merge` of their directories must give the single-process campaign's table.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

mod support;
use support::{scratch, subt};

/// The cluster variables a test process must not inherit.
const CLUSTER_VARS: [&str; 7] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_STEP",
    "SLURM_ARRAY_TASK_COUNT",
    "JOB_COMPLETION_INDEX",
    "SUBT_CAMPAIGN_SHARDS",
];

/// A tiny campaign (one scenario, three seeds, 2 s each) into `out`, without `--shard`.
fn campaign(out: &Path, env: &[(&str, String)]) -> Command {
    let mut cmd = subt();
    cmd.args([
        "campaign",
        "--seeds",
        "3",
        "--scenarios",
        "paper_s_tunnel_3p5x3",
        "--duration",
        "2",
        "--threads",
        "1",
        "--quiet",
        "--out",
    ])
    .arg(out);
    for v in CLUSTER_VARS {
        cmd.env_remove(v);
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
    cmd
}

fn wait_ok(child: Child, what: &str) -> String {
    let out = child.wait_with_output().expect("wait for subt");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{what} failed: {stderr}");
    stderr
}

/// `campaign.csv` without the wall-clock columns (solver time, budget misses) and the run
/// directory (each shard writes its own), its runs sorted.
fn table(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("campaign.csv")).expect("campaign.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|i| {
            !["solver_", "budget_misses", "run_dir"]
                .iter()
                .any(|t| header[*i].contains(t))
        })
        .collect();
    assert!(keep.len() > 3, "columns: {header:?}");
    let pick = |row: Vec<String>| -> Vec<String> {
        keep.iter()
            .map(|i| row.get(*i).cloned().unwrap_or_default())
            .collect()
    };
    // merge lists the runs shard by shard: the same runs, in another order
    let mut rows: Vec<Vec<String>> = lines
        .map(|l| pick(l.split(',').map(str::to_string).collect()))
        .collect();
    rows.sort();
    std::iter::once(pick(header.iter().map(|s| s.to_string()).collect()))
        .chain(rows)
        .collect()
}

/// Runs the shards as `n` concurrent processes with `env(k)` and merges them.
fn sharded(root: &Path, name: &str, n: usize, env: impl Fn(usize) -> Vec<(&'static str, String)>) -> PathBuf {
    let dirs: Vec<PathBuf> = (0..n).map(|k| root.join(format!("{name}-{k}"))).collect();
    let children: Vec<Child> = dirs
        .iter()
        .enumerate()
        .map(|(k, d)| campaign(d, &env(k)).spawn().expect("spawn subt"))
        .collect();
    let mut logs = Vec::new();
    for (k, c) in children.into_iter().enumerate() {
        logs.push(wait_ok(c, &format!("{name} shard {k}")));
    }
    for (k, log) in logs.iter().enumerate() {
        assert!(
            log.contains(&format!("campaign shard {}/{n}", k + 1)),
            "{name} task {k} did not take shard {}/{n}: {log}",
            k + 1
        );
    }
    let merged = root.join(format!("{name}-merged"));
    let out = subt()
        .args(["campaign", "merge"])
        .args(&dirs)
        .arg("--out")
        .arg(&merged)
        .output()
        .expect("run subt campaign merge");
    assert!(
        out.status.success(),
        "merge failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    merged
}

#[test]
fn slurm_and_kubernetes_shards_merge_to_the_single_process_table() {
    let root = scratch("campaign-cluster");
    let whole = root.join("whole");
    wait_ok(campaign(&whole, &[]).spawn().unwrap(), "single process");
    let expected = table(&whole);
    assert_eq!(expected.len(), 4, "header + 3 runs: {expected:?}");

    // sbatch --array=5-7: the index starts at the array's minimum, not at 0 or 1
    let slurm = sharded(&root, "slurm", 3, |k| {
        vec![
            ("SLURM_ARRAY_TASK_ID", (5 + k).to_string()),
            ("SLURM_ARRAY_TASK_MIN", "5".into()),
            ("SLURM_ARRAY_TASK_MAX", "7".into()),
            ("SLURM_ARRAY_TASK_COUNT", "3".into()),
        ]
    });
    assert_eq!(
        table(&slurm),
        expected,
        "Slurm shards differ from the single process"
    );

    // completionMode: Indexed, completions: 2 -> JOB_COMPLETION_INDEX 0 and 1
    let k8s = sharded(&root, "k8s", 2, |k| {
        vec![
            ("JOB_COMPLETION_INDEX", k.to_string()),
            ("SUBT_CAMPAIGN_SHARDS", "2".into()),
        ]
    });
    assert_eq!(
        table(&k8s),
        expected,
        "Kubernetes shards differ from the single process"
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn malformed_cluster_variables_are_named() {
    let root = scratch("campaign-cluster-bad");
    for (env, needle) in [
        (
            vec![("SLURM_ARRAY_TASK_ID", "x".to_string())],
            "SLURM_ARRAY_TASK_ID",
        ),
        (
            vec![("JOB_COMPLETION_INDEX", "0".to_string())],
            "SUBT_CAMPAIGN_SHARDS",
        ),
        (
            vec![
                ("JOB_COMPLETION_INDEX", "2".to_string()),
                ("SUBT_CAMPAIGN_SHARDS", "2".to_string()),
            ],
            "JOB_COMPLETION_INDEX 2",
        ),
    ] {
        let out = campaign(&root, &env).output().unwrap();
        assert!(!out.status.success(), "{env:?} was accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{env:?}: {err}");
    }
    let out = campaign(&root, &[]).arg("--shard").arg("env").output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("JOB_COMPLETION_INDEX"));
    let _ = std::fs::remove_dir_all(&root);
}
