//! `subt campaign`: runs are deterministic per seed, shards split the campaign without
//! overlap, `merge` of the shards equals the whole, and a finished run is not flown again.

use std::path::Path;

mod support;
use support::{scratch, subt};

/// A short campaign: one shipped scenario and one random tunnel, two seeds, 3 s each.
fn campaign(out: &Path, shard: &str) -> String {
    let result = subt()
        .args([
            "campaign",
            "--seeds",
            "2",
            "--scenarios",
            "paper_s_tunnel_3p5x3",
            "--random-tunnels",
            "1",
            "--duration",
            "3",
            "--threads",
            "2",
            "--quiet",
            "--shard",
            shard,
            "--out",
        ])
        .arg(out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr).into_owned();
    assert!(result.status.success(), "subt campaign failed: {stderr}");
    stderr
}

/// Every `metrics.json` below `dir` by relative path, without the wall-clock fields.
fn metrics(dir: &Path) -> Vec<(String, serde_json::Value)> {
    let mut out = Vec::new();
    for scenario in std::fs::read_dir(dir.join("runs")).unwrap() {
        let scenario = scenario.unwrap().path();
        for run in std::fs::read_dir(&scenario).unwrap() {
            let run = run.unwrap().path();
            let text = std::fs::read_to_string(run.join("metrics.json")).unwrap();
            let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
            let obj = v.as_object_mut().unwrap();
            for timing in ["solver_us", "solver_cpu_us", "budget_misses"] {
                obj.remove(timing);
            }
            let name = run.strip_prefix(dir).unwrap().display().to_string();
            out.push((name, v));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

#[test]
fn shards_merge_to_the_whole_and_runs_are_deterministic() {
    let root = scratch("campaign");
    let whole = root.join("whole");
    campaign(&whole, "1/1");
    let all = metrics(&whole);
    assert_eq!(all.len(), 4, "{:?}", all.iter().map(|m| &m.0).collect::<Vec<_>>());
    for f in [
        "campaign.json",
        "campaign.csv",
        "campaign.md",
        "campaign.png",
        "campaign.svg",
    ] {
        assert!(whole.join(f).is_file(), "{f} missing");
    }

    let (s1, s2) = (root.join("s1"), root.join("s2"));
    campaign(&s1, "1/2");
    campaign(&s2, "2/2");
    let mut split = metrics(&s1);
    split.extend(metrics(&s2));
    split.sort_by(|a, b| a.0.cmp(&b.0));
    assert_eq!(split, all, "shards differ from the whole campaign");

    let merged = root.join("merged");
    let result = subt()
        .args(["campaign", "merge"])
        .arg(&s1)
        .arg(&s2)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(
        result.status.success(),
        "merge failed: {}",
        String::from_utf8_lossy(&result.stderr)
    );
    let table = std::fs::read_to_string(merged.join("campaign.csv")).unwrap();
    assert_eq!(table.lines().count(), 5, "{table}");
    let summary = String::from_utf8_lossy(&result.stdout);
    assert!(
        summary.contains("paper_s_tunnel_3p5x3 (noise on) | 2 |"),
        "{summary}"
    );
    assert!(summary.contains("random_tunnel (noise on) | 2 |"), "{summary}");

    let again = campaign(&whole, "1/1");
    assert!(again.contains("0 to fly, 4 already done"), "{again}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn bad_arguments_are_named() {
    let root = scratch("campaign-bad");
    for (args, needle) in [
        (vec!["--shard", "3/2"], "--shard"),
        (vec!["--seeds", "0"], "--seeds"),
        (vec!["--scenarios", "no_such_scenario"], "no_such_scenario"),
    ] {
        let mut cmd = subt();
        cmd.arg("campaign").arg("--out").arg(&root);
        if !args.contains(&"--scenarios") {
            cmd.args(["--scenarios", "paper_tunnel_6x4"]);
        }
        let result = cmd.args(&args).output().unwrap();
        assert!(!result.status.success(), "{args:?} was accepted");
        let err = String::from_utf8_lossy(&result.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&root);
}

/// `--controllers`: every job flown by each controller, each baseline's runs in their own
/// folder with the controller and its control effort in `metrics.json`, and the summary's
/// table by controller and scenario family.
#[test]
fn controllers_fly_every_job_and_the_summary_compares_them() {
    let root = scratch("campaign_controllers");
    let out = root.join("c");
    let result = subt()
        .args([
            "campaign",
            "--seeds",
            "1",
            "--scenarios",
            "paper_tunnel_6x4",
            "--duration",
            "3",
            "--threads",
            "2",
            "--quiet",
            "--controllers",
            "nmpc,velocity-clamp,potential-field",
            "--baseline",
            "velocity_clamp.cp_dist_m=0.8",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr).into_owned();
    assert!(result.status.success(), "subt campaign failed: {stderr}");
    for (dir, controller) in [
        ("runs/paper_tunnel_6x4/seed-0001", "nmpc"),
        ("runs/paper_tunnel_6x4/velocity-clamp/seed-0001", "velocity-clamp"),
        (
            "runs/paper_tunnel_6x4/potential-field/seed-0001",
            "potential-field",
        ),
    ] {
        let text = std::fs::read_to_string(out.join(dir).join("metrics.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["controller"], controller, "{dir}");
        let tilt = v["control_effort"]["tilt_rms_deg"].as_f64().unwrap();
        assert!(tilt.is_finite() && tilt >= 0.0, "{dir}: {tilt}");
    }
    let md = std::fs::read_to_string(out.join("campaign.md")).unwrap();
    assert!(md.contains("## By controller and scenario family"), "{md}");
    for c in ["nmpc", "velocity-clamp", "potential-field"] {
        assert!(
            md.contains(&format!("| {c} \\| paper trials (noise on) | 1 |")),
            "{c}: {md}"
        );
    }
    let bad = subt()
        .args([
            "campaign",
            "--seeds",
            "1",
            "--scenarios",
            "paper_tunnel_6x4",
            "--controllers",
            "pid",
            "--out",
        ])
        .arg(root.join("bad"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--controllers"));
}
