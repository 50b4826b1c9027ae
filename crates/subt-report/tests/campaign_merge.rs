//! `campaign::merge` over hand-made `metrics.json` files (written by the test; not simulator
//! results): the table, the success rates, the summary and the figure.

mod common;

use std::path::{Path, PathBuf};

use common::{cleanup, temp_dir};
use subt_report::campaign::{merge, CampaignPlan, Manifest, Shard, CAMPAIGN_CSV, SUMMARY_MD};

fn write_metrics(
    dir: &Path,
    scenario: &str,
    seed: u64,
    collided: bool,
    coverage: Option<f64>,
    clearance: f64,
) {
    std::fs::create_dir_all(dir).unwrap();
    let m = serde_json::json!({
        "scenario": scenario,
        "world": format!("{scenario}_world"),
        "seed": seed,
        "settings_hash": "abc",
        "collided": collided,
        "first_collision_s": if collided { Some(12.5) } else { None },
        "safety_distance_m": 1.0,
        "min_clearance_m": clearance,
        "path_coverage": coverage,
        "solver_us": {"median": 800.0 + seed as f64, "p99": 2000.0 + 10.0 * seed as f64, "max": 5000.0},
        "budget_misses": u64::from(collided),
        "fallbacks": 0,
        "distance_travelled_m": 50.0,
        "mean_speed_mps": 0.5,
        "end_reason": if collided { "collision" } else { "mission_done" },
    });
    std::fs::write(
        dir.join("metrics.json"),
        serde_json::to_string_pretty(&m).unwrap(),
    )
    .unwrap();
}

/// Two shards: scenario `a` has 10 runs, 1 collision and 1 short coverage (8/10 succeed);
/// scenario `b` has 4 runs, all fine.
fn two_shards(root: &Path) -> Vec<PathBuf> {
    let plan = CampaignPlan {
        scenarios: vec!["a".into(), "b".into()],
        seeds: 10,
        random_tunnels: 0,
        noise: true,
        controllers: vec!["nmpc".into()],
        first_seed: 1,
        first_tunnel: 1,
    };
    let mut dirs = Vec::new();
    for k in 1..=2 {
        let dir = root.join(format!("shard{k}"));
        let shard = Shard::new(k, 2).unwrap();
        Manifest {
            plan: plan.clone(),
            shard,
            jobs: 0,
            logs: false,
        }
        .write(&dir)
        .unwrap();
        for seed in (1..=10u64).filter(|s| (*s as usize) % 2 == k - 1) {
            let run = dir.join("runs/a").join(format!("seed-{seed:04}"));
            let coverage = if seed == 4 { 0.6 } else { 0.97 };
            write_metrics(
                &run,
                "a",
                seed,
                seed == 7,
                Some(coverage),
                0.9 + 0.01 * seed as f64,
            );
            if seed <= 4 {
                let run = dir.join("runs/b").join(format!("seed-{seed:04}"));
                write_metrics(&run, "b", seed, false, Some(0.95), 1.2 - 0.02 * seed as f64);
            }
        }
        dirs.push(dir);
    }
    dirs
}

#[test]
fn merged_success_rates_and_table() {
    let root = temp_dir("merge");
    let dirs = two_shards(&root);
    let out = root.join("merged");
    let outcome = merge(&dirs, &out).unwrap();
    assert_eq!(outcome.rows.len(), 14);
    assert_eq!(outcome.duplicates, 0);
    let a = outcome
        .summaries
        .iter()
        .find(|g| g.group == "a (noise on)")
        .unwrap();
    assert_eq!((a.runs, a.successes, a.collisions), (10, 8, 1));
    assert!((a.success_rate() - 0.8).abs() < 1e-12);
    assert!((a.clearance_m[0] - 0.91).abs() < 1e-12);
    assert!((a.clearance_m[2] - 0.95).abs() < 1e-12);
    assert_eq!(a.solver_p99_us, [2050.0, 2100.0]);
    let b = outcome
        .summaries
        .iter()
        .find(|g| g.group == "b (noise on)")
        .unwrap();
    assert_eq!((b.runs, b.successes), (4, 4));

    let csv = std::fs::read_to_string(out.join(CAMPAIGN_CSV)).unwrap();
    assert_eq!(csv.lines().count(), 15);
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .starts_with("scenario,world,seed,noise,success,collided"));
    let md = std::fs::read_to_string(out.join(SUMMARY_MD)).unwrap();
    assert!(md.contains("| a (noise on) | 10 | 8/10 (80.0%) | 1 |"), "{md}");
    assert!(md.contains("| b (noise on) | 4 | 4/4 (100.0%) | 0 |"), "{md}");
    assert!(md.contains("## Failed runs (2)"), "{md}");
    assert!(md.contains("(a_world, seed 7): collision at 12.5 s"), "{md}");
    assert!(md.contains("(a_world, seed 4): coverage 60.0%"), "{md}");
    for f in ["campaign.png", "campaign.svg"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
    cleanup(&root);
}

#[test]
fn the_same_run_twice_counts_once() {
    let root = temp_dir("dupes");
    let dirs = two_shards(&root);
    let out = root.join("merged");
    let outcome = merge(&[dirs[0].clone(), dirs[1].clone(), dirs[0].clone()], &out).unwrap();
    assert_eq!(outcome.rows.len(), 14);
    assert_eq!(outcome.duplicates, 7);
    cleanup(&root);
}

#[test]
fn bad_metrics_name_file_and_field() {
    let root = temp_dir("badmetrics");
    let run = root.join("runs/a/seed-0001");
    write_metrics(&run, "a", 1, false, Some(0.95), 1.0);
    let text = std::fs::read_to_string(run.join("metrics.json")).unwrap();
    std::fs::write(
        run.join("metrics.json"),
        text.replace("\"min_clearance_m\"", "\"min_clear\""),
    )
    .unwrap();
    let e = merge(std::slice::from_ref(&root), &root.join("out"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("metrics.json") && e.contains("`min_clearance_m`"),
        "{e}"
    );
    let empty = temp_dir("emptycampaign");
    let e = merge(std::slice::from_ref(&empty), &empty.join("out"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no metrics.json"), "{e}");
    cleanup(&root);
    cleanup(&empty);
}
